/*
 * cors: the CORS headers of an answer (and of a preflight) when the
 * request's Origin is one --cors-origin allows.
 */
#include "server/http_internal.h"

#include <string.h>

void cors_add(const struct ph_service *svc, struct MHD_Connection *c,
              struct MHD_Response *r, const struct ph_http_reply *rep,
              bool preflight)
{
    const char *origin =
        MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Origin");

    if (!config_cors_allows(&svc->cfg, origin))
        return;
    if (strcmp(svc->cfg.cors_origin, "*") == 0) {
        MHD_add_response_header(r, "Access-Control-Allow-Origin", "*");
    } else {
        MHD_add_response_header(r, "Access-Control-Allow-Origin", origin);
        MHD_add_response_header(r, "Vary", "Origin");
    }
    /* A dashboard reads WWW-Authenticate to tell a missing token from a
     * wrong one, and sends Authorization, which is not a CORS-safelisted
     * header: the preflight must allow it or the browser never sends the
     * request. */
    MHD_add_response_header(r, "Access-Control-Expose-Headers",
                            "Location, WWW-Authenticate");
    if (preflight) {
        MHD_add_response_header(r, "Access-Control-Allow-Methods", rep->allow);
        MHD_add_response_header(r, "Access-Control-Allow-Headers",
                                "Content-Type, Authorization");
        MHD_add_response_header(r, "Access-Control-Max-Age", "600");
    }
}

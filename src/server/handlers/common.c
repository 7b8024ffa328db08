/*
 * handlers/common: what the handlers share: the media type check and the
 * content negotiation of the routes that answer JSON or CSV, and the
 * entity-tags and 304s of the GET routes whose content never changes
 * under a name.
 */
#include <string.h>
#include <strings.h>

#include "server/handlers.h"
#include "server/negotiate.h"

bool handlers_json_body(const struct ph_http_request *req,
                        struct ph_http_reply *reply)
{
    const char *ct = req->content_type;
    size_t len = strlen("application/json");

    /* The media type, case-insensitively, with optional parameters. */
    if (ct != NULL && strncasecmp(ct, "application/json", len) == 0 &&
        (ct[len] == '\0' || ct[len] == ';' || ct[len] == ' '))
        return true;
    service_refuse(reply, PH_E_MEDIA_TYPE,
                   "the body must be JSON: send Content-Type: "
                   "application/json");
    return false;
}

bool handlers_negotiate(const struct ph_http_request *req,
                        struct ph_http_reply *reply, bool *csv)
{
    static const char *const OFFERED[] = {"application/json", "text/csv"};
    size_t chosen;

    if (!negotiate_media(req->accept, OFFERED, 2, &chosen)) {
        /* RFC 9110 lets a server ignore an Accept it cannot meet; a
         * pipeline that asks for a type it cannot parse is better told. */
        service_refuse(reply, PH_E_NOT_ACCEPTABLE,
                       "this route answers application/json or text/csv: "
                       "send an Accept that takes one of them");
        return false;
    }
    *csv = chosen == 1;
    return true;
}

bool handlers_not_modified(const struct ph_http_request *req,
                           struct ph_http_reply *reply, const char *etag,
                           const char *cache_control)
{
    service_add_header(reply, "ETag", etag);
    service_add_header(reply, "Cache-Control", cache_control);
    /* RFC 9110 section 13.1.2: GET and HEAD answer 304 to a match (weak
     * comparison: a W/ tag matches too). */
    return negotiate_etag_matches(req->if_none_match, etag);
}

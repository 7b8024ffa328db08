/*
 * handlers: one function per endpoint, each a few dozen lines of glue
 * between the service's structs, the codec, the engine and the cache.
 */
#ifndef POTHOLED_HANDLERS_H
#define POTHOLED_HANDLERS_H

#include "server/service.h"

typedef void ph_handler(struct ph_service *svc,
                        const struct ph_http_request *req,
                        struct ph_http_reply *reply);

ph_handler handle_coefficients;  /* POST /coefficients   */
ph_handler handle_simulate;      /* POST /simulate       */
ph_handler handle_vehicles_post; /* POST /vehicles      */
ph_handler handle_vehicle_get;   /* GET /vehicles/{id}   */
ph_handler handle_livez;         /* GET /livez           */
ph_handler handle_readyz;        /* GET /readyz          */
ph_handler handle_metrics;       /* GET /metrics         */
ph_handler handle_openapi;       /* GET /openapi.yaml    */
ph_handler handle_dashboard;     /* GET /                */
ph_handler handle_asset;         /* GET /assets/{name}   */

/*
 * Shared by the POST handlers: refuses (415) a body that is not JSON.
 * Returns true when the request may go on.
 */
bool handlers_json_body(const struct ph_http_request *req,
                        struct ph_http_reply *reply);

/*
 * Content negotiation of the routes that answer JSON or CSV (RFC 9110
 * section 12.5.1): sets *csv when Accept prefers text/csv, and refuses
 * (406, with the types on offer) an Accept that takes neither.  Returns
 * true when the request may go on.
 */
bool handlers_negotiate(const struct ph_http_request *req,
                        struct ph_http_reply *reply, bool *csv);

#endif

/*
 * handlers: one function per endpoint, each a few dozen lines of glue
 * between the service's structs, the codec, the engine and the cache.
 */
#ifndef POTHOLED_HANDLERS_H
#define POTHOLED_HANDLERS_H

#include "server/message.h"
#include "server/routes.h"
#include "server/service.h"

/* The handlers themselves, ph_handler handle_coefficients and the others,
 * are declared from the route table (server/routes.h). */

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

/*
 * The decomposition of a decoded vehicle from the cache, or computed and
 * cached on a miss.  Returns a referenced entry (cache_unref it) and sets
 * *hit, and *kept (whether the cache holds it now: false only when the
 * decomposition alone exceeds --cache-bytes), or NULL with pb filled.  A
 * hit never calls LAPACK.
 */
struct ph_cache_entry *handlers_decomposition(struct ph_service *svc,
                                              const struct ph_vehicle *v,
                                              bool *hit, bool *kept,
                                              struct ph_problem *pb);

/* A cost check of the engine's (engine_check_cost, engine_check_simulate). */
typedef ph_status (*ph_cost_check)(size_t n, size_t m,
                                   const struct ph_request *req,
                                   const struct ph_limits *lim,
                                   struct ph_problem *pb);

/*
 * The referenced cache entry a decoded POST /coefficients or /simulate
 * names: its vehicle, checked by check before any decomposition, or its
 * vehicle_id (404 unknown-vehicle when not cached).  Sets *hit and the
 * reply's vehicle_id and cache; NULL with pb filled on failure.
 */
struct ph_cache_entry *handlers_request_entry(struct ph_service *svc,
                                              const struct ph_request *rq,
                                              ph_cost_check check,
                                              struct ph_http_reply *reply,
                                              struct ph_problem *pb);

#endif

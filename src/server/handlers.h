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

/* Answers estimated past this many bytes are streamed from the result
 * (json/stream.h, chunked on the wire) rather than formatted into one
 * text first: a client that reads slowly then holds the result and a
 * small buffer, not the text beside them. */
#define PH_STREAM_ABOVE ((size_t)1 << 20)

/*
 * What the daemon computes where it read the request, on its I/O thread,
 * rather than in its pool: a handoff to the pool and back costs more than
 * such a request, and one of them delays the other connections of that
 * thread by a millisecond at most.  A body of at most PH_INLINE_BODY
 * bytes whose vehicle has at most PH_INLINE_DOFS degrees of freedom (or is
 * cached) and whose cost passes PH_INLINE_WORK (--max-work's unit: 5e6 is
 * about half a second of a core) and PH_INLINE_VALUES curve values.
 */
#define PH_INLINE_BODY   ((size_t)16384)
#define PH_INLINE_DOFS   12
#define PH_INLINE_WORK   5e3
#define PH_INLINE_VALUES 2e4

/* Whether req, a POST to /coefficients or /simulate, is that cheap.  A
 * POST to /bridges never is: the cost of a crossing (bridge_cost) needs
 * the vehicle's decomposition, so every bridge goes to the pool. */
bool handlers_cheap(struct ph_service *svc, const struct ph_http_request *req);

/*
 * Whether the Content-Type ct is the media type type (lower case, e.g.
 * "application/json") with parameters that RFC 9110 section 8.3.1 parses
 * (OWS ";" OWS name=value, the value a token or a quoted string) and a
 * charset, if one is given, of utf-8 (RFC 8259 section 8.1: JSON exchanged
 * between systems is UTF-8).  False for NULL.
 */
bool handlers_media_type(const char *ct, const char *type);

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
 * Adds the ETag etag (a quoted strong entity-tag that outlives the reply)
 * and the Cache-Control cache_control, and when the request's
 * If-None-Match matches etag ("*", or a list holding it, compared weakly
 * as RFC 9110 section 13.1.2 says) returns true: the handler then fills
 * the reply as for the 200 but with status 304 and no Content-Type, so
 * that the 304's Content-Length is the 200's (RFC 9110 section 8.6; the
 * HTTP layer never sends a 304's body).  Else returns false.
 */
bool handlers_not_modified(const struct ph_http_request *req,
                           struct ph_http_reply *reply, const char *etag,
                           const char *cache_control);

#endif

/*
 * http: the libmicrohttpd daemon (STYLE.md: the request lifecycle of its
 * simplepost.c): per-request state on the first call, each body piece
 * appended into a buffer bounded at --max-body-bytes, the answer on the
 * last call, and the state freed in the completion callback and nowhere
 * else.  It also refuses what libmicrohttpd 0.9.75 lets through: request
 * smuggling framings, requests a proxy could read otherwise (two Hosts, a
 * bare CR in a value), bodies over the limit, and the wrong media type;
 * and it keeps two rules libmicrohttpd cannot: a request must arrive
 * within --timeout however slowly it trickles, and a connection past
 * --connection-limit is closed at once (a reaper thread, http.c).
 */
#ifndef POTHOLED_HTTP_H
#define POTHOLED_HTTP_H

#include "potholed/service.h"

struct ph_http;

/*
 * Starts listening on svc->cfg's address and port with its thread pool and
 * limits.  Returns the daemon and writes the port actually bound (useful
 * with --port 0), or NULL after printing the reason on stderr.
 */
struct ph_http *http_start(struct ph_service *svc, unsigned *port);

/* Stops accepting connections (the listening socket is closed); requests
 * already accepted go on. */
void http_quiesce(struct ph_http *h);

/* Stops the daemon, closing every connection, and frees it. */
void http_stop(struct ph_http *h);

#endif

/*
 * http: the libmicrohttpd daemon: its request lifecycle (http.c), its
 * framing guards (framing.c), CORS (cors.c), the connection registry
 * (connections.c) and its start and stop (daemon.c).  It refuses what
 * libmicrohttpd 0.9.75 lets through: request smuggling framings, requests
 * a proxy could read otherwise (two Hosts, a bare CR in a value), bodies
 * over the limit, and the wrong media type; and it keeps two rules
 * libmicrohttpd cannot: a request must arrive within --timeout however
 * slowly it trickles, and a connection past --connection-limit is closed
 * at once (a reaper thread, connections.c).
 */
#ifndef POTHOLED_HTTP_H
#define POTHOLED_HTTP_H

#include <sys/socket.h>

#include "server/service.h"

struct ph_http;

/*
 * Starts listening on svc->cfg's address and port with its thread pool and
 * limits.  Returns the daemon and writes the port actually bound (useful
 * with --port 0), or NULL after logging the reason (server/log.h, in
 * svc->cfg's --log-format).
 */
struct ph_http *http_start(struct ph_service *svc, unsigned *port);

/* Stops accepting connections: the acceptor thread stops, what waits in
 * the backlog is taken over, and the listening socket is shut down (it is
 * closed in http_stop).  Requests already accepted go on. */
void http_quiesce(struct ph_http *h);

/*
 * Hands the daemon a connection it did not accept itself: fd (an open
 * stream socket, which the daemon owns from this call on, even when the
 * call fails) as if it came from addr.  For the fuzzer (tests/fuzz), which
 * feeds raw bytes through a socketpair without a TCP port.  Returns 0, or
 * -1 when the daemon refused it (it has then closed fd).
 */
int http_add_connection(struct ph_http *h, int fd, const struct sockaddr *addr,
                        socklen_t addrlen);

/* The connections the daemon holds open now (the fuzzer waits for 0). */
unsigned http_open_connections(struct ph_http *h);

/* Stops the daemon, closing every connection, and frees it. */
void http_stop(struct ph_http *h);

#endif

/*
 * acceptor: the listening socket, and one thread that accepts on it and
 * hands each connection to libmicrohttpd with MHD_add_connection.
 *
 * Why not libmicrohttpd's own accept: in a thread pool every worker polls
 * the listening socket and the first to wake accepts up to ten
 * connections in a row, so a burst of new connections (a load balancer's
 * or a pipeline's pool opening at once) lands mostly on one worker, which
 * keeps them for their whole life.  16 connections split 11 to 5 give the
 * busy worker's requests twice the latency of the other's.  A connection
 * added with MHD_add_connection goes to the worker its descriptor number
 * selects (the number modulo the pool), and consecutive descriptors
 * alternate, so a burst is spread evenly.  The daemon must be started with
 * MHD_USE_NO_LISTEN_SOCKET and MHD_USE_ITC.
 *
 * Used by src/server/http.c and by bench/bare.c, so that the bare server the
 * benchmark compares with is started the same way.
 */
#ifndef POTHOLED_ACCEPTOR_H
#define POTHOLED_ACCEPTOR_H

#include <microhttpd.h>
#include <netinet/in.h>
#include <stddef.h>

struct acceptor;

/*
 * What is done with each accepted connection: fd (non-blocking,
 * close-on-exec, now the callee's) from the peer at sa.  potholed's daemon
 * passes its admission (src/server/connections.c), which enforces the
 * connection limits before libmicrohttpd sees the connection; the plain
 * forms below hand every connection to libmicrohttpd as it is.
 */
typedef void acceptor_hand(void *cls, int fd, const struct sockaddr *sa,
                           socklen_t len);

/*
 * A non-blocking, close-on-exec TCP socket bound to addr (SO_REUSEADDR)
 * and listening with the given backlog, or -1 with errno set.  *port is
 * the port it got (addr's, or the kernel's choice for port 0).
 */
int acceptor_listen(const struct sockaddr_in *addr, int backlog,
                    unsigned *port);

/*
 * Accepts up to max connections waiting on the non-blocking socket fd and
 * hands each to d.  Returns the errno that ended it (EAGAIN: nothing left
 * waiting), or 0 when max were taken.  The acceptor thread calls it in
 * batches; http_quiesce calls it once more, after acceptor_stop, to take
 * over the backlog.
 */
int acceptor_take(int fd, struct MHD_Daemon *d, size_t max);
/* The same, giving each connection to hand(cls, ...). */
int acceptor_take_to(int fd, acceptor_hand *hand, void *cls, size_t max);

/* Starts the thread that accepts on fd for d; NULL when it cannot. */
struct acceptor *acceptor_start(int fd, struct MHD_Daemon *d);
/* The same, giving each connection to hand(cls, ...). */
struct acceptor *acceptor_start_to(int fd, acceptor_hand *hand, void *cls);

/*
 * Stops and joins the thread; the socket stays open and listening (what
 * is in its backlog stays there).  NULL is a no-op.
 */
void acceptor_stop(struct acceptor *a);

#endif

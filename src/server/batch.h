/*
 * server/batch: NDJSON batches over HTTP.  A POST of Content-Type
 * application/x-ndjson to a route that takes a request document
 * (routes_batch) is one request document a line; it is answered
 * application/x-ndjson, one answer a line in input order
 * (pipeline/batch.h), as the lines are computed.
 *
 * libmicrohttpd 0.9.75 sends an answer only once the whole request has
 * arrived (MHD_queue_response refuses one while a body is being received),
 * so it cannot answer a batch while the batch still arrives.  A batch
 * therefore answers on its own: libmicrohttpd reads and de-chunks the body
 * and hands it to batch_piece, as for any request; a thread of the batch
 * splits it into lines, computes each, and writes the status line, the
 * headers and the answer lines itself, chunked, on a duplicate of the
 * connection's socket.  libmicrohttpd never writes on that connection:
 * once the batch is answered, the access handler returns MHD_NO and
 * libmicrohttpd closes it (the answer says Connection: close).
 *
 * Bounded: the body waits in an inbox of at most BATCH_INBOX bytes (plus
 * one piece of libmicrohttpd's); past it the connection is suspended, so
 * the client's sends wait for the lines to be computed and written, and a
 * client that stops reading its answer stops being read.  A write that
 * makes no progress for --timeout seconds cuts the connection.
 */
#ifndef POTHOLED_SERVER_BATCH_H
#define POTHOLED_SERVER_BATCH_H

#include <stdbool.h>

#include "server/http_internal.h"
#include "server/routes.h"

struct batch;

/* The bytes of body a batch holds before its connection is suspended. */
#define BATCH_INBOX ((size_t)256 * 1024)

/* Whether a request is a batch: a POST to a routes_batch route with a
 * Content-Type of application/x-ndjson; sets *route. */
bool batch_wanted(const char *method, const char *url, const char *content_type,
                  enum ph_route *route);

/*
 * Starts the batch of the request on c (its first call, before its body):
 * its thread waits for the first lines.  accept is the request's Accept
 * (borrowed, may be NULL).  Returns the batch (freed by batch_free, from
 * the completion callback), or NULL with rep filled with the refusal: 406
 * for an Accept that takes no application/x-ndjson, 503 with Retry-After
 * past --max-batches, 500 when out of resources.
 */
struct batch *batch_start(struct ph_http *h, struct MHD_Connection *c,
                          enum ph_route route, const char *method,
                          const char *url, const char *version,
                          const char *accept, const char *accept_encoding,
                          struct ph_http_reply *rep);

/* A piece of the body (decoded), taken whole.  Returns false when the
 * batch has ended (answered, cut off or stopped) and the connection must
 * close (the access handler returns MHD_NO). */
bool batch_piece(struct batch *b, const char *data, size_t n);

/* The body has arrived (the final call of the access handler, again after
 * each resume).  Returns true when the batch is answered and the
 * connection must close; false when it still computes (the connection is
 * then suspended until it is done). */
bool batch_end(struct batch *b);

/* Ends the batch because its body's framing is broken (why, a static
 * phrase, is logged): its answer is cut, the chunked body never ended, so
 * that the client sees a failed answer, not a whole one. */
void batch_cut(struct batch *b, const char *why);

/* Whether the batch stopped before reading all of its body (the rest then
 * lingers at the close: connections.c). */
bool batch_left_body(const struct batch *b);

/* Stops the batch if it still runs (its answer is cut), waits for its
 * thread and frees it.  NULL is ignored. */
void batch_free(struct batch *b);

/* Before libmicrohttpd stops: every running batch is stopped (its answer
 * cut) and its connection resumed. */
void batch_stop_all(struct ph_http *h);

#endif

/*
 * metrics: lock-free counters and latency histograms of the daemon, and
 * their Prometheus text exposition (format 0.0.4).
 */
#ifndef POTHOLED_METRICS_H
#define POTHOLED_METRICS_H

#include <stddef.h>

#include "pipeline/cache.h"
#include "server/routes.h"

struct ph_metrics;

struct ph_metrics *metrics_new(void);
void metrics_free(struct ph_metrics *m);

/* One answered request; seconds is its duration. */
void metrics_observe(struct ph_metrics *m, enum ph_route r, int status,
                     double seconds);
/* Requests in flight: +1 when one starts, -1 when it completes. */
void metrics_inflight(struct ph_metrics *m, int delta);
long metrics_inflight_now(struct ph_metrics *m);
/* Requests begun since start (each +1 of metrics_inflight): the drain
 * tells from it whether anything arrived between two looks. */
unsigned long long metrics_begun_now(struct ph_metrics *m);

/* Why a request or connection was shed (answered 503 overloaded). */
enum ph_shed {
    PH_SHED_CONNECTIONS, /* --connection-limit, --per-ip-connection-limit */
    PH_SHED_QUEUE,       /* --queue-limit                               */
    PH_SHED_MEMORY,      /* --max-pending-bytes                         */
    PH_SHED_COUNT
};
void metrics_shed(struct ph_metrics *m, enum ph_shed why);

/* An answer sent in gzip: in bytes of it compressed into out bytes (as
 * far as it went: a client that left early counts what was sent). */
void metrics_gzip(struct ph_metrics *m, size_t in, size_t out);

/* The bytes of answers not yet taken by their clients and of bodies being
 * received: add (delta > 0) or release (delta < 0).  Returns the total
 * after the change. */
long long metrics_pending(struct ph_metrics *m, long long delta);
long long metrics_pending_now(struct ph_metrics *m);
/* Computations waiting for a worker of the pool. */
void metrics_queued(struct ph_metrics *m, int delta);
/* Connections libmicrohttpd holds (admitted and not yet closed). */
void metrics_connections(struct ph_metrics *m, int delta);
/* An NDJSON batch on route r begins (delta 1, counted) or ends (-1);
 * returns the batches running after the change. */
long metrics_batch(struct ph_metrics *m, enum ph_route r, int delta);
/* Lines of a batch on route r answered: results and problems. */
void metrics_batch_lines(struct ph_metrics *m, enum ph_route r, size_t results,
                         size_t problems);

/*
 * The exposition text: new, NUL-terminated, caller frees; NULL when out of
 * memory.  cache may be NULL.  draining is 0 or 1.
 */
char *metrics_render(struct ph_metrics *m, struct ph_cache *cache, int draining,
                     size_t *len);

#endif

/*
 * pool: the bounded compute pool.  The POST routes are computed here, off
 * libmicrohttpd's threads, so that those threads only read and write and
 * the probes, /metrics and every other connection keep being answered
 * while the CPUs are busy (a flood of costly requests would otherwise
 * queue /livez behind them).  The queue is bounded (--queue-limit): past
 * it, pool_submit refuses and the caller sheds the request with a 503.
 */
#ifndef POTHOLED_POOL_H
#define POTHOLED_POOL_H

#include <stdbool.h>
#include <stddef.h>

struct pool;

/* One unit of work: run(job) is called once, on a pool thread (or with
 * cancelled true, on the thread of pool_stop, for a job that never ran). */
struct pool_job {
    struct pool_job *next; /* the pool's */
    void (*run)(struct pool_job *job, bool cancelled);
};

/* Starts workers threads with room for queue_limit waiting jobs; NULL
 * when no thread can be started. */
struct pool *pool_start(size_t workers, size_t queue_limit);

/* Queues job, or returns false at once when queue_limit jobs already wait
 * (or the pool is stopping): the job is then untouched and the caller's. */
bool pool_submit(struct pool *p, struct pool_job *job);

/* Jobs waiting for a thread, for /metrics. */
size_t pool_queued(struct pool *p);

/* Lets the running jobs finish, cancels the waiting ones (their run is
 * called with cancelled true), joins the threads and frees the pool.
 * NULL is a no-op. */
void pool_stop(struct pool *p);

#endif

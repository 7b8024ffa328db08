/*
 * metrics: every counter is a C11 atomic, so the request path never takes a
 * lock to count; rendering reads them without stopping the world (each
 * value is exact, a scrape is not a snapshot across values, which
 * Prometheus does not ask for).
 */
#include "server/metrics.h"

#include <stdarg.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const int STATUSES[] = {200, 201, 204, 400, 401, 404, 405, 408,
                               413, 414, 415, 422, 431, 500, 503};
#define NSTATUS      (sizeof(STATUSES) / sizeof(STATUSES[0]))
#define OTHER_STATUS NSTATUS /* one more slot for any other status */

/* Upper bounds of the latency buckets, seconds. */
static const double BUCKETS[] = {0.0005, 0.001, 0.0025, 0.005, 0.01,
                                 0.025,  0.05,  0.1,    0.25,  0.5,
                                 1.0,    2.5,   5.0,    10.0};
#define NBUCKET (sizeof(BUCKETS) / sizeof(BUCKETS[0]))

struct ph_metrics {
    atomic_uint_fast64_t requests[PH_ROUTE_COUNT][NSTATUS + 1];
    atomic_uint_fast64_t buckets[PH_ROUTE_COUNT][NBUCKET + 1];
    atomic_uint_fast64_t micros[PH_ROUTE_COUNT]; /* sum of durations */
    atomic_long inflight;
    atomic_ullong begun;
    atomic_llong pending;
    atomic_long queued, connections;
    atomic_uint_fast64_t shed[PH_SHED_COUNT];
    /* NDJSON batches by route: begun, and their lines answered with a
     * result and with a problem; batches now running. */
    atomic_uint_fast64_t batches[PH_ROUTE_COUNT];
    atomic_uint_fast64_t lines[PH_ROUTE_COUNT][2];
    atomic_long batches_now;
    atomic_uint_fast64_t gzip_answers, gzip_in, gzip_out;
};

struct ph_metrics *metrics_new(void)
{
    struct ph_metrics *m = malloc(sizeof(*m));

    if (m == NULL)
        return NULL;
    for (size_t r = 0; r < PH_ROUTE_COUNT; r++) {
        for (size_t s = 0; s <= NSTATUS; s++)
            atomic_init(&m->requests[r][s], 0);
        for (size_t b = 0; b <= NBUCKET; b++)
            atomic_init(&m->buckets[r][b], 0);
        atomic_init(&m->micros[r], 0);
    }
    atomic_init(&m->inflight, 0);
    atomic_init(&m->begun, 0);
    atomic_init(&m->pending, 0);
    atomic_init(&m->queued, 0);
    atomic_init(&m->connections, 0);
    for (size_t i = 0; i < PH_SHED_COUNT; i++)
        atomic_init(&m->shed[i], 0);
    for (size_t r = 0; r < PH_ROUTE_COUNT; r++) {
        atomic_init(&m->batches[r], 0);
        atomic_init(&m->lines[r][0], 0);
        atomic_init(&m->lines[r][1], 0);
    }
    atomic_init(&m->batches_now, 0);
    atomic_init(&m->gzip_answers, 0);
    atomic_init(&m->gzip_in, 0);
    atomic_init(&m->gzip_out, 0);
    return m;
}

void metrics_free(struct ph_metrics *m)
{
    free(m);
}

void metrics_observe(struct ph_metrics *m, enum ph_route r, int status,
                     double seconds)
{
    size_t s = OTHER_STATUS, b = NBUCKET;

    if ((unsigned)r >= PH_ROUTE_COUNT)
        r = PH_ROUTE_NONE;
    for (size_t i = 0; i < NSTATUS; i++)
        if (STATUSES[i] == status)
            s = i;
    for (size_t i = 0; i < NBUCKET; i++)
        if (seconds <= BUCKETS[i]) {
            b = i;
            break;
        }
    atomic_fetch_add_explicit(&m->requests[r][s], 1, memory_order_relaxed);
    atomic_fetch_add_explicit(&m->buckets[r][b], 1, memory_order_relaxed);
    atomic_fetch_add_explicit(&m->micros[r],
                              (uint_fast64_t)(seconds > 0 ? seconds * 1e6 : 0),
                              memory_order_relaxed);
}

void metrics_inflight(struct ph_metrics *m, int delta)
{
    if (delta > 0)
        atomic_fetch_add(&m->begun, (unsigned long long)delta);
    atomic_fetch_add(&m->inflight, delta);
}

long metrics_inflight_now(struct ph_metrics *m)
{
    return atomic_load(&m->inflight);
}

unsigned long long metrics_begun_now(struct ph_metrics *m)
{
    return atomic_load(&m->begun);
}

/* A growing text buffer; ok turns false on allocation failure. */
struct text {
    char *buf;
    size_t len, cap;
    int ok;
};

static void put(struct text *t, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

static void put(struct text *t, const char *fmt, ...)
{
    va_list ap;
    int n;

    if (!t->ok)
        return;
    for (;;) {
        va_start(ap, fmt);
        n = vsnprintf(t->buf + t->len, t->cap - t->len, fmt, ap);
        va_end(ap);
        if (n < 0) {
            t->ok = 0;
            return;
        }
        if ((size_t)n < t->cap - t->len) {
            t->len += (size_t)n;
            return;
        }
        {
            size_t cap = t->cap * 2 + (size_t)n;
            char *nb = realloc(t->buf, cap);

            if (nb == NULL) {
                t->ok = 0;
                return;
            }
            t->buf = nb;
            t->cap = cap;
        }
    }
}

void metrics_shed(struct ph_metrics *m, enum ph_shed why)
{
    atomic_fetch_add_explicit(&m->shed[why], 1, memory_order_relaxed);
}

void metrics_gzip(struct ph_metrics *m, size_t in, size_t out)
{
    atomic_fetch_add_explicit(&m->gzip_answers, 1, memory_order_relaxed);
    atomic_fetch_add_explicit(&m->gzip_in, in, memory_order_relaxed);
    atomic_fetch_add_explicit(&m->gzip_out, out, memory_order_relaxed);
}

long long metrics_pending(struct ph_metrics *m, long long delta)
{
    return atomic_fetch_add(&m->pending, delta) + delta;
}

long long metrics_pending_now(struct ph_metrics *m)
{
    return atomic_load(&m->pending);
}

void metrics_queued(struct ph_metrics *m, int delta)
{
    atomic_fetch_add_explicit(&m->queued, delta, memory_order_relaxed);
}

void metrics_connections(struct ph_metrics *m, int delta)
{
    atomic_fetch_add_explicit(&m->connections, delta, memory_order_relaxed);
}

long metrics_batch(struct ph_metrics *m, enum ph_route r, int delta)
{
    if ((unsigned)r >= PH_ROUTE_COUNT)
        r = PH_ROUTE_NONE;
    if (delta > 0)
        atomic_fetch_add_explicit(&m->batches[r], 1, memory_order_relaxed);
    return atomic_fetch_add(&m->batches_now, delta) + delta;
}

void metrics_batch_lines(struct ph_metrics *m, enum ph_route r, size_t results,
                         size_t problems)
{
    if ((unsigned)r >= PH_ROUTE_COUNT)
        r = PH_ROUTE_NONE;
    atomic_fetch_add_explicit(&m->lines[r][0], results, memory_order_relaxed);
    atomic_fetch_add_explicit(&m->lines[r][1], problems, memory_order_relaxed);
}

static uint64_t load(atomic_uint_fast64_t *a)
{
    return (uint64_t)atomic_load_explicit(a, memory_order_relaxed);
}

char *metrics_render(struct ph_metrics *m, struct ph_cache *cache, int draining,
                     size_t *len)
{
    struct text t = {malloc(8192), 0, 8192, 1};

    if (t.buf == NULL)
        return NULL;
    put(&t, "# HELP potholed_requests_total HTTP requests answered, by route "
            "and status.\n# TYPE potholed_requests_total counter\n");
    for (size_t r = 0; r < PH_ROUTE_COUNT; r++)
        for (size_t s = 0; s <= NSTATUS; s++) {
            uint64_t v = load(&m->requests[r][s]);

            if (v == 0 && s == OTHER_STATUS)
                continue;
            if (s == OTHER_STATUS)
                put(&t,
                    "potholed_requests_total{route=\"%s\",status=\"other\"} "
                    "%llu\n",
                    routes_label((enum ph_route)r), (unsigned long long)v);
            else
                put(&t,
                    "potholed_requests_total{route=\"%s\",status=\"%d\"} "
                    "%llu\n",
                    routes_label((enum ph_route)r), STATUSES[s],
                    (unsigned long long)v);
        }
    put(&t, "# HELP potholed_request_duration_seconds Time from the request's "
            "headers to its answer, by route.\n# TYPE "
            "potholed_request_duration_seconds histogram\n");
    for (size_t r = 0; r < PH_ROUTE_COUNT; r++) {
        const char *label = routes_label((enum ph_route)r);
        uint64_t cum = 0;

        for (size_t b = 0; b <= NBUCKET; b++) {
            cum += load(&m->buckets[r][b]);
            if (b < NBUCKET)
                put(&t,
                    "potholed_request_duration_seconds_bucket{route=\"%s\","
                    "le=\"%g\"} %llu\n",
                    label, BUCKETS[b], (unsigned long long)cum);
            else
                put(&t,
                    "potholed_request_duration_seconds_bucket{route=\"%s\","
                    "le=\"+Inf\"} %llu\n",
                    label, (unsigned long long)cum);
        }
        put(&t,
            "potholed_request_duration_seconds_sum{route=\"%s\"} %.6f\n"
            "potholed_request_duration_seconds_count{route=\"%s\"} %llu\n",
            label, (double)load(&m->micros[r]) * 1e-6, label,
            (unsigned long long)cum);
    }
    put(&t,
        "# HELP potholed_inflight_requests Requests being answered.\n"
        "# TYPE potholed_inflight_requests gauge\n"
        "potholed_inflight_requests %ld\n",
        metrics_inflight_now(m));
    put(&t,
        "# HELP potholed_draining 1 while the daemon drains after SIGTERM "
        "or SIGINT.\n# TYPE potholed_draining gauge\n"
        "potholed_draining %d\n",
        draining);
    put(&t,
        "# HELP potholed_pending_bytes Bytes of answers not yet taken by "
        "their clients and of bodies being received (--max-pending-bytes)."
        "\n# TYPE potholed_pending_bytes gauge\npotholed_pending_bytes %lld\n"
        "# HELP potholed_queue_depth Computations waiting for a worker "
        "(--queue-limit).\n# TYPE potholed_queue_depth gauge\n"
        "potholed_queue_depth %ld\n"
        "# HELP potholed_connections Connections open "
        "(--connection-limit).\n# TYPE potholed_connections gauge\n"
        "potholed_connections %ld\n"
        "# HELP potholed_shed_total Requests and connections answered 503 "
        "overloaded, by the bound they met.\n"
        "# TYPE potholed_shed_total counter\n"
        "potholed_shed_total{reason=\"connections\"} %llu\n"
        "potholed_shed_total{reason=\"queue\"} %llu\n"
        "potholed_shed_total{reason=\"memory\"} %llu\n",
        atomic_load(&m->pending), atomic_load(&m->queued),
        atomic_load(&m->connections),
        (unsigned long long)load(&m->shed[PH_SHED_CONNECTIONS]),
        (unsigned long long)load(&m->shed[PH_SHED_QUEUE]),
        (unsigned long long)load(&m->shed[PH_SHED_MEMORY]));
    put(&t, "# HELP potholed_batches_total NDJSON batches begun, by route."
            "\n# TYPE potholed_batches_total counter\n");
    for (size_t r = 0; r < PH_ROUTE_COUNT; r++)
        if (routes_batch((enum ph_route)r))
            put(&t, "potholed_batches_total{route=\"%s\"} %llu\n",
                routes_label((enum ph_route)r),
                (unsigned long long)load(&m->batches[r]));
    put(&t, "# HELP potholed_batch_lines_total Lines of NDJSON batches "
            "answered, by route and\n# outcome (a result, or a problem "
            "document).\n# TYPE potholed_batch_lines_total counter\n");
    for (size_t r = 0; r < PH_ROUTE_COUNT; r++)
        if (routes_batch((enum ph_route)r))
            put(&t,
                "potholed_batch_lines_total{route=\"%s\",outcome=\"result\"}"
                " %llu\npotholed_batch_lines_total{route=\"%s\",outcome="
                "\"problem\"} %llu\n",
                routes_label((enum ph_route)r),
                (unsigned long long)load(&m->lines[r][0]),
                routes_label((enum ph_route)r),
                (unsigned long long)load(&m->lines[r][1]));
    put(&t,
        "# HELP potholed_batches NDJSON batches running (--max-batches).\n"
        "# TYPE potholed_batches gauge\npotholed_batches %ld\n",
        atomic_load(&m->batches_now));
    put(&t,
        "# HELP potholed_gzip_answers_total Answers sent in gzip "
        "(Accept-Encoding).\n# TYPE potholed_gzip_answers_total counter\n"
        "potholed_gzip_answers_total %llu\n"
        "# HELP potholed_gzip_in_bytes_total Bytes of those answers before "
        "compression.\n# TYPE potholed_gzip_in_bytes_total counter\n"
        "potholed_gzip_in_bytes_total %llu\n"
        "# HELP potholed_gzip_out_bytes_total Bytes of gzip they were sent "
        "as.\n# TYPE potholed_gzip_out_bytes_total counter\n"
        "potholed_gzip_out_bytes_total %llu\n",
        (unsigned long long)load(&m->gzip_answers),
        (unsigned long long)load(&m->gzip_in),
        (unsigned long long)load(&m->gzip_out));
    if (cache != NULL) {
        struct ph_cache_stats st;

        cache_stats(cache, &st);
        put(&t,
            "# HELP potholed_cache_hits_total Lookups that found the "
            "vehicle's decomposition.\n# TYPE potholed_cache_hits_total "
            "counter\npotholed_cache_hits_total %llu\n"
            "# HELP potholed_cache_misses_total Lookups that did not.\n"
            "# TYPE potholed_cache_misses_total counter\n"
            "potholed_cache_misses_total %llu\n"
            "# HELP potholed_cache_evictions_total Entries evicted to keep "
            "within the bounds.\n# TYPE potholed_cache_evictions_total "
            "counter\npotholed_cache_evictions_total %llu\n"
            "# HELP potholed_cache_entries Decompositions cached.\n"
            "# TYPE potholed_cache_entries gauge\n"
            "potholed_cache_entries %zu\n"
            "# HELP potholed_cache_bytes Bytes the cached decompositions "
            "hold.\n# TYPE potholed_cache_bytes gauge\n"
            "potholed_cache_bytes %zu\n"
            "# HELP potholed_cache_max_entries The entry bound.\n"
            "# TYPE potholed_cache_max_entries gauge\n"
            "potholed_cache_max_entries %zu\n"
            "# HELP potholed_cache_max_bytes The byte bound.\n"
            "# TYPE potholed_cache_max_bytes gauge\n"
            "potholed_cache_max_bytes %zu\n",
            (unsigned long long)st.hits, (unsigned long long)st.misses,
            (unsigned long long)st.evictions, st.entries, st.bytes,
            st.max_entries, st.max_bytes);
    }
    if (!t.ok) {
        free(t.buf);
        return NULL;
    }
    if (len != NULL)
        *len = t.len;
    return t.buf;
}

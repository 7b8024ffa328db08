/*
 * test_concurrency: the real daemon under concurrent clients.  Eight
 * threads, each with its own keep-alive libcurl handle, send 200 POST
 * /coefficients each over a mix of vehicles (the paper's quarter car, the
 * same car written as matrices, the half car and five random rigid bodies
 * on 2 to 4 axles), and every answer is compared with the engine called
 * directly in this process on the same request: the vehicle_id, each
 * harmonic's frequency and coefficients and peak_bound, to 1e-12
 * relative.  Once with a cache of 3 entries, so that entries are evicted
 * while other threads read them, and once with every vehicle cached
 * beforehand and half the requests naming it by vehicle_id.
 */
#include <criterion/criterion.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"

#define THREADS  8
#define REQUESTS 200
#define NDOCS    8
#define REL      1e-12

struct mix {
    char *doc[NDOCS];     /* the request with its vehicle        */
    char *by_id[NDOCS];   /* the same request by vehicle_id       */
    char *vehicle[NDOCS]; /* {"vehicle": ...} for POST /vehicles */
    struct hx_expect ex[NDOCS];
};

/* A request of vehicle v with a road and speed of its own. */
static void add(struct mix *m, size_t i, json_t *v)
{
    double depth = 0.005 + 0.004 * (double)i, width = 0.6 + 0.3 * (double)i;
    double speed = 8.0 + 3.0 * (double)i;
    json_t *doc = hx_request(json_deep_copy(v), depth, width, speed);

    /* Some ask for a small speed curve too. */
    if (i % 3 == 1)
        json_object_set_new(doc, "curves",
                            json_pack("{s:{s:f, s:f, s:i}}", "speed", "min",
                                      2.0, "max", 40.0, "points", 16));
    m->doc[i] = hx_dump(doc);
    m->vehicle[i] = hx_dump_free(hx_vehicle_doc(v));
    hx_expect_compute(m->doc[i], &m->ex[i]);
    json_object_del(doc, "vehicle");
    json_object_set_new(doc, "vehicle_id", json_string(m->ex[i].vehicle_id));
    m->by_id[i] = hx_dump_free(doc);
}

static void mix_build(struct mix *m)
{
    memset(m, 0, sizeof(*m));
    add(m, 0, hx_quarter_car(36000, 4000, 8e6, 2.4e7));
    add(m, 1, hx_matrices_quarter_car(36000, 4000, 8e6, 2.4e7));
    add(m, 2, hx_half_car());
    for (size_t i = 3; i < NDOCS; i++)
        add(m, i, hx_random_rigid_body((unsigned)(7 * i + 1)));
}

static void mix_free(struct mix *m)
{
    for (size_t i = 0; i < NDOCS; i++) {
        free(m->doc[i]);
        free(m->by_id[i]);
        free(m->vehicle[i]);
        hx_expect_free(&m->ex[i]);
    }
}

struct worker {
    pthread_t thread;
    unsigned index, port;
    const struct mix *mix;
    bool use_ids; /* every other request by vehicle_id */
    /* Results, read after the join. */
    size_t ok, hits, misses;
    char failure[512]; /* the first failure, "" if none */
};

static void *work(void *arg)
{
    struct worker *w = arg;
    CURL *curl = curl_easy_init();
    unsigned state = w->index * 977u + 13u;

    if (curl == NULL) {
        snprintf(w->failure, sizeof(w->failure), "curl_easy_init failed");
        return NULL;
    }
    for (size_t k = 0; k < REQUESTS; k++) {
        size_t i;
        bool by_id;
        const char *body, *cache;
        char why[256];
        struct hx_resp r;
        struct hx_req rq = {.method = "POST",
                            .path = "/coefficients",
                            .headers =
                                HX_FLAGS("Content-Type: application/json")};

        state = state * 1103515245u + 12345u;
        i = (state >> 16) % NDOCS;
        by_id = w->use_ids && (k % 2 == 1);
        body = by_id ? w->mix->by_id[i] : w->mix->doc[i];
        rq.body = body;
        rq.len = strlen(body);
        if (!hx_http(curl, w->port, &rq, &r)) {
            snprintf(w->failure, sizeof(w->failure),
                     "thread %u request %zu: %s", w->index, k, r.error);
            hx_resp_free(&r);
            break;
        }
        cache = json_string_value(json_object_get(r.json, "cache"));
        if (r.status != 200 || r.json == NULL || cache == NULL ||
            r.content_type == NULL ||
            strcmp(r.content_type, "application/json") != 0) {
            snprintf(w->failure, sizeof(w->failure),
                     "thread %u request %zu (doc %zu%s): %ld %.300s", w->index,
                     k, i, by_id ? " by id" : "", r.status, r.body);
            hx_resp_free(&r);
            break;
        }
        if (!hx_expect_check(&w->mix->ex[i], r.json, REL, why, sizeof(why))) {
            snprintf(w->failure, sizeof(w->failure),
                     "thread %u request %zu (doc %zu%s): %s", w->index, k, i,
                     by_id ? " by id" : "", why);
            hx_resp_free(&r);
            break;
        }
        if (strcmp(cache, "hit") == 0) {
            w->hits++;
        } else if (strcmp(cache, "miss") == 0) {
            w->misses++;
        } else {
            snprintf(w->failure, sizeof(w->failure), "cache \"%s\"", cache);
            hx_resp_free(&r);
            break;
        }
        w->ok++;
        hx_resp_free(&r);
    }
    curl_easy_cleanup(curl);
    return NULL;
}

/* Runs the workers against d; returns the hits and misses they saw. */
static void run(const struct hx_daemon *d, const struct mix *m, bool use_ids,
                size_t *hits, size_t *misses)
{
    static struct worker w[THREADS];
    double t0 = hx_now();

    *hits = *misses = 0;
    memset(w, 0, sizeof(w));
    for (unsigned t = 0; t < THREADS; t++) {
        w[t].index = t;
        w[t].port = d->port;
        w[t].mix = m;
        w[t].use_ids = use_ids;
        cr_assert_eq(pthread_create(&w[t].thread, NULL, work, &w[t]), 0);
    }
    for (unsigned t = 0; t < THREADS; t++)
        pthread_join(w[t].thread, NULL);
    for (unsigned t = 0; t < THREADS; t++) {
        cr_assert_str_empty(w[t].failure, "%s", w[t].failure);
        cr_assert_eq(w[t].ok, REQUESTS);
        *hits += w[t].hits;
        *misses += w[t].misses;
    }
    cr_log_info("%d x %d requests in %.2f s", THREADS, REQUESTS, hx_now() - t0);
}

Test(http_concurrency, eight_threads_mixed_vehicles_evicting_cache,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct mix m;
    size_t hits, misses;
    struct hx_resp r;

    mix_build(&m);
    hx_start(&d, HX_FLAGS("--threads", "4", "--cache-entries", "3"));
    run(&d, &m, false, &hits, &misses);
    cr_assert_eq(hits + misses, (size_t)THREADS * REQUESTS);

    hx_get(&d, "/metrics", &r);
    cr_assert_eq(hx_metric(r.body,
                           "potholed_requests_total{route=\"/coefficients\","
                           "status=\"200\"}"),
                 THREADS * REQUESTS);
    /* One lookup per request: the answers and the counters agree. */
    cr_assert_eq(hx_metric(r.body, "potholed_cache_hits_total"), hits);
    cr_assert_eq(hx_metric(r.body, "potholed_cache_misses_total"), misses);
    cr_assert_leq(hx_metric(r.body, "potholed_cache_entries"), 3);
    cr_assert_gt(hx_metric(r.body, "potholed_cache_evictions_total"), 0,
                 "seven vehicles in three entries must evict");
    cr_assert_eq(hx_metric(r.body, "potholed_inflight_requests"), 1);
    hx_resp_free(&r);
    mix_free(&m);
    hx_stop(&d, 10.0);
}

Test(http_concurrency, eight_threads_by_vehicle_id_all_hits, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct mix m;
    size_t hits, misses;
    struct hx_resp r;

    mix_build(&m);
    hx_start(&d, HX_FLAGS("--threads", "4"));
    for (size_t i = 0; i < NDOCS; i++) {
        hx_post_json(&d, "/vehicles", m.vehicle[i], &r);
        /* Doc 1 is doc 0's vehicle written as matrices. */
        cr_assert_eq(r.status, i == 1 ? 200 : 201, "vehicle %zu: %.300s", i,
                     r.body);
        hx_resp_free(&r);
    }
    run(&d, &m, true, &hits, &misses);
    cr_assert_eq(misses, 0, "every vehicle was cached beforehand");
    cr_assert_eq(hits, (size_t)THREADS * REQUESTS);

    hx_get(&d, "/metrics", &r);
    cr_assert_eq(hx_metric(r.body, "potholed_cache_entries"), NDOCS - 1);
    cr_assert_eq(hx_metric(r.body, "potholed_cache_misses_total"), NDOCS - 1);
    cr_assert_eq(hx_metric(r.body, "potholed_cache_hits_total"),
                 1 + THREADS * REQUESTS);
    cr_assert_eq(hx_metric(r.body, "potholed_cache_evictions_total"), 0);
    hx_resp_free(&r);
    mix_free(&m);
    hx_stop(&d, 10.0);
}

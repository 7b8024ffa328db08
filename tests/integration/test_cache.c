/*
 * test_cache: the daemon's vehicle cache seen from outside.  A vehicle is a
 * miss, then a hit (in the answers, the access log and /metrics); the same
 * vehicle written as a quarter_car and as matrices has one vehicle_id and
 * one entry; the entry bound (--cache-entries 2) evicts the least recently
 * used vehicle and the byte bound (--cache-bytes) keeps
 * potholed_cache_bytes under it, even for a vehicle larger than the bound;
 * and a vehicle_id request after its vehicle's eviction is 404
 * unknown-vehicle.  The articulated example and its matrices are one entry
 * too, and POST /coefficients with it answers what the engine computes.
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "potholed/engine.h"
#include "json/codec.h"

/* Distinct quarter cars: the paper's with a sprung mass of its own. */
static json_t *car(int k)
{
    return hx_quarter_car(30000.0 + 1000.0 * k, 4000, 8e6, 2.4e7);
}

static char *car_vehicle_doc(int k)
{
    return hx_dump_free(hx_vehicle_doc(car(k)));
}

static char *by_id_request(const char *id)
{
    json_t *doc = json_pack("{s:s, s:{s:s, s:f, s:f}, s:f}", "vehicle_id", id,
                            "irregularity", "shape", "cosine", "depth", 0.01,
                            "width", 1.2, "speed", 20.0);

    cr_assert_not_null(doc);
    return hx_dump_free(doc);
}

/* POSTs car k to /vehicles; asserts status; writes its id. */
static void post_car(const struct hx_daemon *d, int k, long status, char id[65])
{
    struct hx_resp r;
    char *doc = car_vehicle_doc(k);

    hx_post_json(d, "/vehicles", doc, &r);
    cr_assert_eq(r.status, status, "POST /vehicles car %d: %ld %.300s", k,
                 r.status, r.body);
    snprintf(id, 65, "%s", json_string_value(hx_member(&r, "vehicle_id")));
    hx_resp_free(&r);
    free(doc);
}

/* Whether the daemon still holds id: GET /vehicles/{id} and a vehicle_id
 * request agree (200 and a hit, or 404 unknown-vehicle both). */
static bool cached(const struct hx_daemon *d, const char *id)
{
    struct hx_resp g, c;
    char path[128], *req = by_id_request(id);
    bool held;

    snprintf(path, sizeof(path), "/vehicles/%s", id);
    hx_get(d, path, &g);
    hx_post_json(d, "/coefficients", req, &c);
    held = g.status == 200;
    if (held) {
        cr_assert_eq(c.status, 200, "GET has %s, /coefficients: %.300s", id,
                     c.body);
        cr_assert_str_eq(json_string_value(hx_member(&c, "cache")), "hit");
        cr_assert_str_eq(json_string_value(hx_member(&c, "vehicle_id")), id);
    } else {
        hx_assert_problem(&g, 404, "unknown-vehicle");
        hx_assert_problem(&c, 404, "unknown-vehicle");
    }
    hx_resp_free(&g);
    hx_resp_free(&c);
    free(req);
    return held;
}

struct cache_sample {
    double entries, bytes, evictions, hits, misses;
};

static void sample(const struct hx_daemon *d, struct cache_sample *s)
{
    struct hx_resp r;

    hx_get(d, "/metrics", &r);
    cr_assert_eq(r.status, 200);
    s->entries = hx_metric(r.body, "potholed_cache_entries");
    s->bytes = hx_metric(r.body, "potholed_cache_bytes");
    s->evictions = hx_metric(r.body, "potholed_cache_evictions_total");
    s->hits = hx_metric(r.body, "potholed_cache_hits_total");
    s->misses = hx_metric(r.body, "potholed_cache_misses_total");
    hx_resp_free(&r);
}

Test(http_cache, miss_then_hit_in_answers_and_metrics, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct cache_sample s;
    char *req = hx_dump_free(hx_request(car(0), 0.01, 1.2, 20));
    static const char *const OUTCOME[] = {"miss", "hit", "hit"};

    hx_start(&d, NULL);
    for (int i = 0; i < 3; i++) {
        hx_post_json(&d, "/coefficients", req, &r);
        cr_assert_eq(r.status, 200, "%.300s", r.body);
        cr_assert_str_eq(json_string_value(hx_member(&r, "cache")), OUTCOME[i]);
        hx_resp_free(&r);
    }
    sample(&d, &s);
    cr_assert_eq(s.misses, 1);
    cr_assert_eq(s.hits, 2);
    cr_assert_eq(s.entries, 1);
    cr_assert_gt(s.bytes, 0);
    cr_assert_eq(s.evictions, 0);
    free(req);
    hx_stop(&d, 10.0);
}

Test(http_cache, quarter_car_and_its_matrices_share_one_id_and_entry,
     .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp qv, mv, qc, mc;
    struct cache_sample s;
    struct hx_expect ex;
    char *qdoc =
        hx_dump_free(hx_vehicle_doc(hx_quarter_car(36000, 4000, 8e6, 2.4e7)));
    char *mdoc = hx_dump_free(
        hx_vehicle_doc(hx_matrices_quarter_car(36000, 4000, 8e6, 2.4e7)));
    char *qreq = hx_dump_free(
        hx_request(hx_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20));
    char *mreq = hx_dump_free(hx_request(
        hx_matrices_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20));
    char why[256];
    json_t *a, *b;

    hx_start(&d, NULL);
    hx_expect_compute(qreq, &ex);
    hx_post_json(&d, "/vehicles", qdoc, &qv);
    cr_assert_eq(qv.status, 201);
    hx_post_json(&d, "/vehicles", mdoc, &mv);
    cr_assert_eq(mv.status, 200,
                 "the matrices form is the cached vehicle: "
                 "%ld %.300s",
                 mv.status, mv.body);
    cr_assert_str_eq(json_string_value(hx_member(&qv, "vehicle_id")),
                     json_string_value(hx_member(&mv, "vehicle_id")));
    cr_assert_str_eq(json_string_value(hx_member(&qv, "vehicle_id")),
                     ex.vehicle_id);
    cr_assert_str_eq(hx_header(&qv, "Location"), hx_header(&mv, "Location"));
    cr_assert(json_equal(qv.json, mv.json));

    hx_post_json(&d, "/coefficients", mreq, &mc);
    hx_post_json(&d, "/coefficients", qreq, &qc);
    cr_assert_eq(mc.status, 200);
    cr_assert_eq(qc.status, 200);
    cr_assert_str_eq(json_string_value(hx_member(&mc, "cache")), "hit");
    cr_assert_str_eq(json_string_value(hx_member(&qc, "cache")), "hit");
    cr_assert(hx_expect_check(&ex, mc.json, 1e-12, why, sizeof(why)), "%s",
              why);
    a = json_deep_copy(mc.json);
    b = json_deep_copy(qc.json);
    cr_assert(json_equal(a, b), "the two forms answer differently");
    json_decref(a);
    json_decref(b);

    sample(&d, &s);
    cr_assert_eq(s.entries, 1);
    cr_assert_eq(s.misses, 1);
    cr_assert_eq(s.hits, 3);

    hx_resp_free(&qv);
    hx_resp_free(&mv);
    hx_resp_free(&qc);
    hx_resp_free(&mc);
    hx_expect_free(&ex);
    free(qdoc);
    free(mdoc);
    free(qreq);
    free(mreq);
    hx_stop(&d, 10.0);
}

/* A JSON array of rows of a row-major matrix (new reference). */
static json_t *rows_of(const double *a, size_t rows, size_t cols)
{
    json_t *m = json_array();

    cr_assert_not_null(m);
    for (size_t r = 0; r < rows; r++) {
        json_t *row = json_array();

        cr_assert_not_null(row);
        for (size_t c = 0; c < cols; c++)
            cr_assert_eq(json_array_append_new(row, json_real(a[r * cols + c])),
                         0);
        cr_assert_eq(json_array_append_new(m, row), 0);
    }
    return m;
}

/* The vehicle of the articulated example as the engine builds it, written
 * out as a matrices vehicle (new reference). */
static json_t *articulated_as_matrices(const char *doc)
{
    struct ph_problem pb;
    struct ph_limits lim;
    struct ph_request req;
    const struct ph_vehicle *v = &req.vehicle;
    json_t *l, *g, *out;

    error_problem_init(&pb);
    engine_default_limits(&lim);
    cr_assert_eq(codec_decode_request(doc, strlen(doc), &lim, false, &req, &pb),
                 PH_OK, "%s", pb.detail);
    cr_assert_not_null(v->gravity);
    l = json_array();
    g = json_array();
    cr_assert(l && g);
    for (size_t p = 0; p < v->m; p++)
        cr_assert_eq(json_array_append_new(l, json_real(v->l[p])), 0);
    for (size_t i = 0; i < v->n; i++)
        cr_assert_eq(json_array_append_new(g, json_integer(v->gravity[i])), 0);
    out = json_pack("{s:s, s:o, s:o, s:o, s:o, s:o, s:o}", "model", "matrices",
                    "mass", rows_of(v->M, v->n, v->n), "free_stiffness",
                    rows_of(v->Kbar, v->n, v->n), "sensor",
                    rows_of(v->Sv, v->m, v->n), "contact_stiffness",
                    rows_of(v->Kint, v->m, v->m), "contact_positions", l,
                    "gravity_dofs", g);
    cr_assert_not_null(out);
    engine_request_free(&req);
    return out;
}

/*
 * examples/tractor-semitrailer.json, the articulated model: POST /vehicles
 * caches it (201), the same vehicle as matrices is the cached one (200, the
 * same id), and POST /coefficients with the example is a hit that answers
 * what the engine computes in-process, as does the request by vehicle_id.
 */
Test(http_cache, articulated_example_and_its_matrices_share_one_entry,
     .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp av, mv, ac, ic;
    struct cache_sample s;
    struct hx_expect ex;
    char *req = hx_read_file("examples/tractor-semitrailer.json", NULL);
    json_t *doc = hx_parse(req);
    char *adoc = hx_dump_free(
        hx_vehicle_doc(json_incref(json_object_get(doc, "vehicle"))));
    char *mdoc = hx_dump_free(hx_vehicle_doc(articulated_as_matrices(req)));
    char *idreq, why[256];

    hx_start(&d, NULL);
    hx_expect_compute(req, &ex);
    hx_post_json(&d, "/vehicles", adoc, &av);
    cr_assert_eq(av.status, 201, "%ld %.300s", av.status, av.body);
    cr_assert_str_eq(json_string_value(hx_member(&av, "vehicle_id")),
                     ex.vehicle_id);
    cr_assert_eq(json_integer_value(hx_member(&av, "dofs")), 8);
    cr_assert_eq(json_integer_value(hx_member(&av, "contacts")), 5);
    hx_post_json(&d, "/vehicles", mdoc, &mv);
    cr_assert_eq(mv.status, 200,
                 "the matrices form is the cached vehicle: "
                 "%ld %.300s",
                 mv.status, mv.body);
    cr_assert_str_eq(json_string_value(hx_member(&mv, "vehicle_id")),
                     ex.vehicle_id);
    cr_assert(json_equal(av.json, mv.json));

    hx_post_json(&d, "/coefficients", req, &ac);
    cr_assert_eq(ac.status, 200, "%.300s", ac.body);
    cr_assert_str_eq(json_string_value(hx_member(&ac, "cache")), "hit");
    cr_assert(hx_expect_check(&ex, ac.json, 1e-12, why, sizeof(why)), "%s",
              why);
    idreq = by_id_request(ex.vehicle_id);
    hx_post_json(&d, "/coefficients", idreq, &ic);
    cr_assert_eq(ic.status, 200, "%.300s", ic.body);
    cr_assert_str_eq(json_string_value(hx_member(&ic, "cache")), "hit");
    cr_assert_eq(json_array_size(hx_member(&ic, "static_contact_forces")), 5);

    sample(&d, &s);
    cr_assert_eq(s.entries, 1);
    cr_assert_eq(s.misses, 1);

    hx_resp_free(&av);
    hx_resp_free(&mv);
    hx_resp_free(&ac);
    hx_resp_free(&ic);
    hx_expect_free(&ex);
    json_decref(doc);
    free(req);
    free(adoc);
    free(mdoc);
    free(idreq);
    hx_stop(&d, 10.0);
}

Test(http_cache, entry_bound_evicts_the_least_recently_used, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct cache_sample s;
    char a[65], b[65], c[65], e[65];

    hx_start(&d, HX_FLAGS("--cache-entries", "2"));
    cr_assert_eq(hx_scrape(&d, "potholed_cache_max_entries"), 2);
    post_car(&d, 0, 201, a);
    post_car(&d, 1, 201, b);
    sample(&d, &s);
    cr_assert_eq(s.entries, 2);
    cr_assert_eq(s.evictions, 0);
    /* Touch a: b becomes the least recently used, and goes first. */
    cr_assert(cached(&d, a));
    post_car(&d, 2, 201, c);
    sample(&d, &s);
    cr_assert_eq(s.entries, 2);
    cr_assert_eq(s.evictions, 1);
    cr_assert(!cached(&d, b), "b was the least recently used");
    cr_assert(cached(&d, a));
    cr_assert(cached(&d, c));
    /* a then c were used last: a goes now. */
    post_car(&d, 3, 201, e);
    sample(&d, &s);
    cr_assert_eq(s.entries, 2);
    cr_assert_eq(s.evictions, 2);
    cr_assert(!cached(&d, a));
    cr_assert(cached(&d, c));
    cr_assert(cached(&d, e));
    /* An evicted vehicle sent again is a miss, cached anew. */
    post_car(&d, 1, 201, b);
    sample(&d, &s);
    cr_assert_eq(s.entries, 2);
    cr_assert_eq(s.evictions, 3);
    cr_assert(cached(&d, b));
    hx_stop(&d, 10.0);
}

/* A chain of n masses on springs, two contacts at its ends: n DOFs. */
static json_t *chain(size_t n)
{
    json_t *mass = json_array(), *kbar = json_array(), *sensor = json_array();
    json_t *s0 = json_array(), *s1 = json_array(), *v;

    cr_assert(n >= 2);
    for (size_t i = 0; i < n; i++) {
        json_t *mr = json_array(), *kr = json_array();

        for (size_t j = 0; j < n; j++) {
            double k = 0.0;

            if (i == j)
                k = (i == 0 || i == n - 1) ? 1e6 : 2e6;
            else if (i == j + 1 || j == i + 1)
                k = -1e6;
            json_array_append_new(mr,
                                  json_real(i == j ? 500.0 + 10.0 * i : 0.0));
            json_array_append_new(kr, json_real(k));
        }
        json_array_append_new(mass, mr);
        json_array_append_new(kbar, kr);
        json_array_append_new(s0, json_real(i == 0 ? 1.0 : 0.0));
        json_array_append_new(s1, json_real(i == n - 1 ? 1.0 : 0.0));
    }
    json_array_append_new(sensor, s0);
    json_array_append_new(sensor, s1);
    v = json_pack("{s:s, s:o, s:o, s:o, s:[[f,f],[f,f]], s:[f,f]}", "model",
                  "matrices", "mass", mass, "free_stiffness", kbar, "sensor",
                  sensor, "contact_stiffness", 5e6, 0.0, 0.0, 5e6,
                  "contact_positions", 0.0, 6.0);
    cr_assert_not_null(v);
    return v;
}

Test(http_cache, byte_bound_holds_and_evicted_ids_are_404, .fini = hx_cleanup,
     .timeout = 30)
{
    enum { CARS = 6, BOUND = 2500 };
    struct hx_daemon d;
    struct cache_sample s;
    struct hx_resp r;
    char ids[CARS][65], *big;
    double one = 0.0;

    hx_start(&d, HX_FLAGS("--cache-bytes", "2500"));
    cr_assert_eq(hx_scrape(&d, "potholed_cache_max_bytes"), BOUND);
    for (int k = 0; k < CARS; k++) {
        post_car(&d, k, 201, ids[k]);
        sample(&d, &s);
        cr_assert_leq(s.bytes, BOUND, "after car %d: %g bytes cached", k,
                      s.bytes);
        cr_assert_geq(s.entries, 1, "after car %d: nothing cached", k);
        if (k == 0)
            one = s.bytes;
        /* Every car is about the same size (their matrices are; the
         * cached text of their modes differs by a few digits), and the
         * only evictions are those that make room. */
        cr_assert_leq(fabs(s.bytes - s.entries * one), s.entries * 32.0,
                      "after car %d: %g bytes for %g entries of ~%g", k,
                      s.bytes, s.entries, one);
        cr_assert_eq(s.evictions, (double)(k + 1) - s.entries);
    }
    cr_assert_gt(one * CARS, BOUND, "the test needs the bound to bite");
    cr_assert_lt(s.entries, CARS, "the entry bound (1024) did not bind");
    cr_assert_geq(s.evictions, 1);
    /* The first cars went first; the last one is there. */
    cr_assert(!cached(&d, ids[0]), "the oldest car survived");
    cr_assert(cached(&d, ids[CARS - 1]), "the newest car was evicted");

    /* A vehicle larger than the whole bound is answered, never kept. */
    big = hx_dump_free(hx_request(chain(24), 0.01, 1.2, 20));
    for (int i = 0; i < 2; i++) {
        hx_post_json(&d, "/coefficients", big, &r);
        cr_assert_eq(r.status, 200, "%.300s", r.body);
        cr_assert_str_eq(json_string_value(hx_member(&r, "cache")), "miss");
        hx_resp_free(&r);
        sample(&d, &s);
        cr_assert_leq(s.bytes, BOUND);
    }
    cr_assert(cached(&d, ids[CARS - 1]),
              "an uncacheable vehicle must not evict what fits");
    free(big);
    hx_stop(&d, 10.0);
}

/* GET /vehicles/{id}: the id is the content's hash, so the document is
 * immutable under it: a strong ETag (the quoted id), a year's
 * Cache-Control, and 304 to an If-None-Match that matches it (weakly, as
 * RFC 9110 says); an id not cached is 404 whatever the tag. */
Test(http_cache, vehicle_get_has_an_etag_and_answers_304, .fini = hx_cleanup,
     .timeout = 60)
{
    static const char *const prefixes[] = {"", "W/", "\"x\", ", NULL};
    struct hx_daemon d;
    struct hx_resp r;
    char id[65], path[128], etag[80], inm[160];

    hx_start(&d, NULL);
    post_car(&d, 0, 201, id);
    snprintf(path, sizeof(path), "/vehicles/%s", id);
    snprintf(etag, sizeof(etag), "\"%s\"", id);
    hx_get(&d, path, &r);
    cr_assert_eq(r.status, 200);
    cr_assert_not_null(hx_header(&r, "ETag"));
    cr_expect_str_eq(hx_header(&r, "ETag"), etag);
    cr_expect_str_eq(hx_header(&r, "Cache-Control"),
                     "public, max-age=31536000, immutable");
    hx_resp_free(&r);
    for (size_t i = 0; i < 4; i++) {
        struct hx_req rq = {.method = "GET", .path = path};

        if (prefixes[i] != NULL)
            snprintf(inm, sizeof(inm), "If-None-Match: %s%s", prefixes[i],
                     etag);
        else
            snprintf(inm, sizeof(inm), "If-None-Match: *");
        rq.headers = HX_FLAGS(inm);
        hx_do(&d, &rq, &r);
        cr_expect_eq(r.status, 304, "%s: %ld", inm, r.status);
        cr_expect_eq(r.len, 0);
        cr_expect_str_eq(hx_header(&r, "ETag"), etag);
        hx_resp_free(&r);
    }
    {
        struct hx_req rq = {.method = "GET",
                            .path = path,
                            .headers = HX_FLAGS("If-None-Match: \"stale\"")};

        hx_do(&d, &rq, &r);
        cr_expect_eq(r.status, 200);
        cr_expect_str_eq(json_string_value(hx_member(&r, "vehicle_id")), id);
        hx_resp_free(&r);
    }
    {
        /* Not cached: 404, even to "*". */
        struct hx_req rq = {.method = "GET",
                            .path = "/vehicles/"
                                    "0000000000000000000000000000000000000000"
                                    "000000000000000000000000",
                            .headers = HX_FLAGS("If-None-Match: *")};

        hx_do(&d, &rq, &r);
        hx_assert_problem(&r, 404, "unknown-vehicle");
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

/* GET /openapi.yaml: a strong ETag of the embedded spec, and 304. */
Test(http_cache, openapi_has_an_etag_and_answers_304, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    char etag[80], inm[120];

    hx_start(&d, NULL);
    hx_get(&d, "/openapi.yaml", &r);
    cr_assert_eq(r.status, 200);
    cr_assert_not_null(hx_header(&r, "ETag"));
    snprintf(etag, sizeof(etag), "%s", hx_header(&r, "ETag"));
    cr_expect_eq(strlen(etag), 34, "%s", etag);
    cr_expect(etag[0] == '"' && etag[33] == '"', "%s", etag);
    cr_expect_str_eq(hx_header(&r, "Cache-Control"), "no-cache");
    cr_expect_gt(r.len, 1000);
    hx_resp_free(&r);
    /* The same tag every time (computed once, from the content). */
    hx_get(&d, "/openapi.yaml", &r);
    cr_expect_str_eq(hx_header(&r, "ETag"), etag);
    hx_resp_free(&r);
    snprintf(inm, sizeof(inm), "If-None-Match: %s", etag);
    {
        struct hx_req rq = {
            .method = "GET", .path = "/openapi.yaml", .headers = HX_FLAGS(inm)};

        hx_do(&d, &rq, &r);
        cr_expect_eq(r.status, 304);
        cr_expect_eq(r.len, 0);
        cr_expect_str_eq(hx_header(&r, "ETag"), etag);
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

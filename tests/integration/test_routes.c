/*
 * test_routes: every route of the real daemon (potholed serve) over HTTP
 * with libcurl, and every error status a client can cause: POST
 * /coefficients (miss then hit, by vehicle_id, unknown vehicle_id), POST
 * and GET /vehicles, /livez, /readyz, /metrics (through promtool),
 * /openapi.yaml, OPTIONS on every route, and 400, 404, 405, 413 (by
 * Content-Length and by a chunked body), 415 and 422, each with its RFC
 * 9457 problem document.  503 is in test_drain.c, CORS in test_cors.c.
 * Suite http_server: the text access log, the idle-connection timeout
 * and the per-client connection limit.
 */
#include <criterion/criterion.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "harness.h"

#define QC_MS 36000.0
#define QC_MU 4000.0
#define QC_KS 8e6
#define QC_KT 2.4e7

/* The paper's quarter car over the 1 cm, 1.2 m cosine pothole at 20 m/s
 * (examples/quarter-car.json). */
static char *quarter_car_request(void)
{
    return hx_dump_free(
        hx_request(hx_quarter_car(QC_MS, QC_MU, QC_KS, QC_KT), 0.01, 1.2, 20));
}

static char *quarter_car_vehicle_doc(void)
{
    return hx_dump_free(
        hx_vehicle_doc(hx_quarter_car(QC_MS, QC_MU, QC_KS, QC_KT)));
}

static bool is_vehicle_id(const char *s)
{
    if (s == NULL || strlen(s) != 64)
        return false;
    for (size_t i = 0; i < 64; i++)
        if (!((s[i] >= '0' && s[i] <= '9') || (s[i] >= 'a' && s[i] <= 'f')))
            return false;
    return true;
}

/* A copy of a response document without its "cache" member. */
static json_t *without_cache(const json_t *doc)
{
    json_t *c = json_deep_copy(doc);

    cr_assert_not_null(c);
    json_object_del(c, "cache");
    return c;
}

/* The sum of every potholed_requests_total sample of a scrape. */
static double requests_total(const char *text)
{
    static const char NAME[] = "potholed_requests_total{";
    double sum = 0.0;

    for (const char *line = text; line != NULL && *line;) {
        const char *next = strchr(line, '\n'), *sp;

        if (strncmp(line, NAME, sizeof(NAME) - 1) == 0) {
            sp = strchr(line, ' ');
            if (sp != NULL && (next == NULL || sp < next))
                sum += strtod(sp + 1, NULL);
        }
        line = next != NULL ? next + 1 : NULL;
    }
    return sum;
}

static void assert_rel(double got, double want, double rel, const char *what)
{
    cr_assert(fabs(got - want) <= rel * fabs(want),
              "%s = %.17g, expected %.17g", what, got, want);
}

/* Asserts that problem r has an item whose pointer is pointer. */
static void assert_pointer(const struct hx_resp *r, const char *pointer)
{
    json_t *errors = hx_member(r, "errors"), *item;
    size_t i;

    json_array_foreach(errors, i, item)
    {
        const char *p = json_string_value(json_object_get(item, "pointer"));

        if (p != NULL && strcmp(p, pointer) == 0)
            return;
    }
    cr_assert_fail("no error at pointer \"%s\" in %.400s", pointer, r->body);
}

/* ---- the operational routes --------------------------------------------- */

Test(http_routes, livez_answers_ok_to_get_and_head, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct hx_req head = {.method = "HEAD", .path = "/livez"};
    json_t *line;

    hx_start(&d, NULL);
    hx_get(&d, "/livez", &r);
    cr_assert_eq(r.status, 200);
    cr_assert_str_eq(r.content_type, "application/json");
    cr_assert_str_eq(json_string_value(hx_member(&r, "status")), "ok");
    hx_resp_free(&r);

    hx_do(&d, &head, &r);
    cr_assert_eq(r.status, 200);
    cr_assert_eq(r.len, 0, "a HEAD answer carries no body: %s", r.body);
    cr_assert_str_eq(r.content_type, "application/json");
    hx_resp_free(&r);

    /* One access-log line per request, as JSON. */
    line = hx_access_log(&d, "GET", "/livez", 200, 0, 5.0);
    cr_assert_not_null(line, "no access-log line for GET /livez");
    cr_assert(json_is_null(json_object_get(line, "vehicle_id")));
    cr_assert(json_is_null(json_object_get(line, "cache")));
    cr_assert_eq(json_integer_value(json_object_get(line, "bytes")), 15);
    cr_assert(json_is_number(json_object_get(line, "duration_ms")));
    cr_assert(json_is_string(json_object_get(line, "time")));
    json_decref(line);
    line = hx_access_log(&d, "HEAD", "/livez", 200, 0, 5.0);
    cr_assert_not_null(line, "no access-log line for HEAD /livez");
    json_decref(line);
    hx_stop(&d, 10.0);
}

Test(http_routes, readyz_is_ready, .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;

    hx_start(&d, NULL);
    hx_get(&d, "/readyz", &r);
    cr_assert_eq(r.status, 200);
    cr_assert_str_eq(r.content_type, "application/json");
    cr_assert_str_eq(json_string_value(hx_member(&r, "status")), "ready");
    hx_resp_free(&r);
    hx_stop(&d, 10.0);
}

Test(http_routes, openapi_yaml_is_the_spec_of_the_tree, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    size_t len;
    char *spec = hx_read_file("openapi.yaml", &len);

    hx_start(&d, NULL);
    hx_get(&d, "/openapi.yaml", &r);
    cr_assert_eq(r.status, 200);
    cr_assert_str_eq(r.content_type, "application/yaml");
    cr_assert(strncmp(r.body, "openapi: 3.1", 12) == 0, "%.60s", r.body);
    cr_assert_eq(r.len, len, "served %zu bytes, openapi.yaml has %zu", r.len,
                 len);
    cr_assert(memcmp(r.body, spec, len) == 0,
              "GET /openapi.yaml differs from openapi.yaml");
    hx_resp_free(&r);
    free(spec);
    hx_stop(&d, 10.0);
}

Test(http_routes, metrics_count_every_answer_and_pass_promtool,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct hx_req del = {.method = "DELETE", .path = "/livez"};
    char *qc = quarter_car_request(), *out, *first;
    int rc;

    hx_start(&d, NULL);
    for (int i = 0; i < 3; i++) {
        hx_get(&d, "/livez", &r);
        cr_assert_eq(r.status, 200);
        hx_resp_free(&r);
    }
    hx_get(&d, "/no-such-route", &r);
    cr_assert_eq(r.status, 404);
    hx_resp_free(&r);
    hx_do(&d, &del, &r);
    cr_assert_eq(r.status, 405);
    hx_resp_free(&r);
    hx_post_json(&d, "/coefficients", qc, &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    hx_post_json(&d, "/coefficients", "{", &r);
    cr_assert_eq(r.status, 400);
    hx_resp_free(&r);
    {
        /* Over --max-body-bytes (1 MiB): refused from Content-Length. */
        size_t n = ((size_t)1 << 20) + 1;
        char *big = malloc(n + 1);
        struct hx_req rq = {.method = "POST",
                            .path = "/coefficients",
                            .headers =
                                HX_FLAGS("Content-Type: application/json",
                                         "Expect: 100-continue"),
                            .body = big,
                            .len = n};

        cr_assert_not_null(big);
        memset(big, ' ', n);
        big[n] = '\0';
        hx_do(&d, &rq, &r);
        cr_assert_eq(r.status, 413);
        hx_resp_free(&r);
        free(big);
    }

    hx_get(&d, "/metrics", &r);
    cr_assert_eq(r.status, 200);
    cr_assert_str_eq(r.content_type,
                     "text/plain; version=0.0.4; charset=utf-8");
    rc = hx_promtool(r.body, r.len, &out);
    cr_assert_eq(rc, 0, "promtool check metrics: exit %d:\n%s", rc, out);
    free(out);

    first = strdup(r.body);
    cr_assert_not_null(first);
#define SAMPLE(name, want)                                                     \
    cr_assert_eq(hx_metric(r.body, name), want, "%s = %g, expected %g", name,  \
                 hx_metric(r.body, name), (double)(want))
    SAMPLE("potholed_requests_total{route=\"/livez\",status=\"200\"}", 3);
    SAMPLE("potholed_requests_total{route=\"/livez\",status=\"405\"}", 1);
    SAMPLE("potholed_requests_total{route=\"/coefficients\",status=\"200\"}",
           1);
    SAMPLE("potholed_requests_total{route=\"/coefficients\",status=\"400\"}",
           1);
    SAMPLE("potholed_requests_total{route=\"/metrics\",status=\"200\"}", 0);
    SAMPLE("potholed_request_duration_seconds_count{route=\"/livez\"}", 4);
    SAMPLE("potholed_request_duration_seconds_bucket{route=\"/livez\","
           "le=\"+Inf\"}",
           4);
    SAMPLE("potholed_inflight_requests", 1); /* the scrape itself */
    SAMPLE("potholed_draining", 0);
    SAMPLE("potholed_cache_misses_total", 1);
    SAMPLE("potholed_cache_hits_total", 0);
    SAMPLE("potholed_cache_entries", 1);
    SAMPLE("potholed_cache_evictions_total", 0);
    SAMPLE("potholed_cache_max_entries", 1024);
    SAMPLE("potholed_cache_max_bytes", 67108864);
#undef SAMPLE
    cr_assert_gt(hx_metric(r.body, "potholed_cache_bytes"), 0);
    hx_resp_free(&r);

    /* The scrape is counted once it is answered; promtool still agrees. */
    hx_get(&d, "/metrics", &r);
    cr_assert_eq(
        hx_metric(r.body,
                  "potholed_requests_total{route=\"/metrics\",status=\"200\"}"),
        1);
    rc = hx_promtool(r.body, r.len, &out);
    cr_assert_eq(rc, 0, "promtool check metrics: exit %d:\n%s", rc, out);
    free(out);
    hx_resp_free(&r);

    /* Every request answered before the first scrape is counted once,
     * whatever answered it (3 + 1 + 1 + 1 + 1 + 1), an unknown path under
     * the route label "unknown" (routes_label). */
    cr_assert_eq(requests_total(first), 8,
                 "potholed_requests_total sums to %g after 8 answers",
                 requests_total(first));
    cr_assert_eq(
        hx_metric(first,
                  "potholed_requests_total{route=\"unknown\",status=\"404\"}"),
        1, "the 404 of an unknown path is not in /metrics");
    free(first);
    free(qc);
    hx_stop(&d, 10.0);
}

/* ---- POST /coefficients -------------------------------------------------- */

Test(http_routes, coefficients_paper_quarter_car_miss_then_hit,
     .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r1, r2;
    struct hx_expect ex;
    char *qc = quarter_car_request(), why[256];
    json_t *modes, *a, *b, *line;
    const char *id;

    hx_start(&d, NULL);
    hx_expect_compute(qc, &ex);
    hx_post_json(&d, "/coefficients", qc, &r1);
    cr_assert_eq(r1.status, 200, "%.400s", r1.body);
    cr_assert_str_eq(r1.content_type, "application/json");
    cr_assert_str_eq(json_string_value(hx_member(&r1, "cache")), "miss");
    id = json_string_value(hx_member(&r1, "vehicle_id"));
    cr_assert(is_vehicle_id(id), "vehicle_id %s", id);
    cr_assert(hx_expect_check(&ex, r1.json, 1e-12, why, sizeof(why)), "%s",
              why);
    /* The paper's modes (README.md, worked example). */
    modes = hx_member(&r1, "modes");
    cr_assert_eq(json_array_size(modes), 2);
    assert_rel(json_number_value(
                   json_object_get(json_array_get(modes, 0), "frequency_hz")),
               2.0474349837805916, 1e-12, "body bounce");
    assert_rel(json_number_value(
                   json_object_get(json_array_get(modes, 1), "frequency_hz")),
               14.285633759783408, 1e-12, "axle hop");
    cr_assert_eq(json_integer_value(hx_member(&r1, "dofs")), 2);
    cr_assert_eq(json_integer_value(hx_member(&r1, "contacts")), 1);

    hx_post_json(&d, "/coefficients", qc, &r2);
    cr_assert_eq(r2.status, 200, "%.400s", r2.body);
    cr_assert_str_eq(json_string_value(hx_member(&r2, "cache")), "hit");
    a = without_cache(r1.json);
    b = without_cache(r2.json);
    cr_assert(json_equal(a, b), "a hit answers differently from the miss");
    json_decref(a);
    json_decref(b);

    /* The access log names the vehicle and the cache outcome. */
    line = hx_access_log(&d, "POST", "/coefficients", 200, 0, 5.0);
    cr_assert_not_null(line);
    cr_assert_str_eq(json_string_value(json_object_get(line, "vehicle_id")),
                     id);
    cr_assert_str_eq(json_string_value(json_object_get(line, "cache")), "miss");
    json_decref(line);
    line = hx_access_log(&d, "POST", "/coefficients", 200, 1, 5.0);
    cr_assert_not_null(line);
    cr_assert_str_eq(json_string_value(json_object_get(line, "vehicle_id")),
                     id);
    cr_assert_str_eq(json_string_value(json_object_get(line, "cache")), "hit");
    cr_assert_eq((size_t)json_integer_value(json_object_get(line, "bytes")),
                 r2.len);
    json_decref(line);

    hx_resp_free(&r1);
    hx_resp_free(&r2);
    hx_expect_free(&ex);
    free(qc);
    hx_stop(&d, 10.0);
}

Test(http_routes, coefficients_by_vehicle_id_of_a_cached_vehicle,
     .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp rv, rc, rfull;
    struct hx_expect ex;
    char *qc = quarter_car_request(), *vdoc = quarter_car_vehicle_doc();
    char *byid, why[256];
    json_t *doc, *a, *b, *line;
    const char *id;

    hx_start(&d, NULL);
    hx_expect_compute(qc, &ex);
    hx_post_json(&d, "/vehicles", vdoc, &rv);
    cr_assert_eq(rv.status, 201, "%.400s", rv.body);
    id = json_string_value(hx_member(&rv, "vehicle_id"));
    cr_assert_str_eq(id, ex.vehicle_id);

    doc = hx_parse(qc);
    json_object_del(doc, "vehicle");
    json_object_set_new(doc, "vehicle_id", json_string(id));
    byid = hx_dump_free(doc);
    hx_post_json(&d, "/coefficients", byid, &rc);
    cr_assert_eq(rc.status, 200, "%.400s", rc.body);
    cr_assert_str_eq(json_string_value(hx_member(&rc, "cache")), "hit");
    cr_assert(hx_expect_check(&ex, rc.json, 1e-12, why, sizeof(why)), "%s",
              why);

    /* The same document as when the vehicle itself is sent. */
    hx_post_json(&d, "/coefficients", qc, &rfull);
    cr_assert_eq(rfull.status, 200);
    a = without_cache(rc.json);
    b = without_cache(rfull.json);
    cr_assert(json_equal(a, b), "by vehicle_id differs from by vehicle");
    json_decref(a);
    json_decref(b);

    line = hx_access_log(&d, "POST", "/coefficients", 200, 0, 5.0);
    cr_assert_not_null(line);
    cr_assert_str_eq(json_string_value(json_object_get(line, "vehicle_id")),
                     id);
    cr_assert_str_eq(json_string_value(json_object_get(line, "cache")), "hit");
    json_decref(line);

    hx_resp_free(&rv);
    hx_resp_free(&rc);
    hx_resp_free(&rfull);
    hx_expect_free(&ex);
    free(byid);
    free(qc);
    free(vdoc);
    hx_stop(&d, 10.0);
}

Test(http_routes, coefficients_unknown_vehicle_id_is_404, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    static const char UNKNOWN[] =
        "{\"vehicle_id\":\"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
        "aaaaaaaaaaaa\",\"irregularity\":{\"shape\":\"cosine\",\"depth\":0.01,"
        "\"width\":1.2},\"speed\":20}";
    static const char MALFORMED[] =
        "{\"vehicle_id\":\"xyz\",\"irregularity\":{\"shape\":\"cosine\","
        "\"depth\":0.01,\"width\":1.2},\"speed\":20}";
    char *both;
    json_t *doc, *line;

    hx_start(&d, NULL);
    hx_post_json(&d, "/coefficients", UNKNOWN, &r);
    hx_assert_problem(&r, 404, "unknown-vehicle");
    assert_pointer(&r, "/vehicle_id");
    cr_assert(strstr(json_string_value(hx_member(&r, "detail")),
                     "send the vehicle") != NULL,
              "the detail should say to send the vehicle: %s", r.body);
    hx_resp_free(&r);
    line = hx_access_log(&d, "POST", "/coefficients", 404, 0, 5.0);
    cr_assert_not_null(line);
    cr_assert_str_eq(json_string_value(json_object_get(line, "vehicle_id")),
                     "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
                     "aaaaaaaa");
    json_decref(line);

    /* Not an id at all, or both an id and a vehicle: the request's fault. */
    hx_post_json(&d, "/coefficients", MALFORMED, &r);
    hx_assert_problem(&r, 422, "invalid-request");
    assert_pointer(&r, "/vehicle_id");
    hx_resp_free(&r);
    doc = hx_parse(UNKNOWN);
    json_object_set_new(doc, "vehicle",
                        hx_quarter_car(QC_MS, QC_MU, QC_KS, QC_KT));
    both = hx_dump_free(doc);
    hx_post_json(&d, "/coefficients", both, &r);
    hx_assert_problem(&r, 422, "invalid-request");
    assert_pointer(&r, "/vehicle_id");
    hx_resp_free(&r);
    free(both);
    hx_stop(&d, 10.0);
}

/* ---- POST and GET /vehicles ------------------------------------------------
 */

Test(http_routes, vehicles_post_201_then_200_with_location_and_get,
     .fini = hx_cleanup, .timeout = 30)
{
    static const char *const MEMBERS[] = {"vehicle_id",
                                          "dofs",
                                          "contacts",
                                          "contact_positions",
                                          "modes",
                                          "lemma_residual",
                                          "statically_determinate",
                                          "static_contact_forces",
                                          "equivalent_oscillators"};
    struct hx_daemon d;
    struct hx_resp r1, r2, g;
    struct hx_expect ex;
    char *vdoc = quarter_car_vehicle_doc(), *qc = quarter_car_request();
    char location[128];
    const char *id;
    json_t *line;

    hx_start(&d, NULL);
    hx_expect_compute(qc, &ex);
    hx_post_json(&d, "/vehicles", vdoc, &r1);
    cr_assert_eq(r1.status, 201, "%.400s", r1.body);
    cr_assert_str_eq(r1.content_type, "application/json");
    id = json_string_value(hx_member(&r1, "vehicle_id"));
    cr_assert_str_eq(id, ex.vehicle_id);
    snprintf(location, sizeof(location), "/vehicles/%s", id);
    cr_assert_not_null(hx_header(&r1, "Location"), "201 without Location");
    cr_assert_str_eq(hx_header(&r1, "Location"), location);
    /* Exactly the vehicle document's members. */
    cr_assert_eq(json_object_size(r1.json),
                 sizeof(MEMBERS) / sizeof(MEMBERS[0]), "%.400s", r1.body);
    for (size_t i = 0; i < sizeof(MEMBERS) / sizeof(MEMBERS[0]); i++)
        hx_member(&r1, MEMBERS[i]);
    cr_assert_eq(json_integer_value(hx_member(&r1, "dofs")), 2);
    cr_assert_eq(json_integer_value(hx_member(&r1, "contacts")), 1);
    cr_assert(json_is_true(hx_member(&r1, "statically_determinate")));
    assert_rel(json_number_value(
                   json_array_get(hx_member(&r1, "static_contact_forces"), 0)),
               9.80665 * 40000, 1e-12, "static load");
    line = hx_access_log(&d, "POST", "/vehicles", 201, 0, 5.0);
    cr_assert_not_null(line);
    cr_assert_str_eq(json_string_value(json_object_get(line, "vehicle_id")),
                     id);
    cr_assert_str_eq(json_string_value(json_object_get(line, "cache")), "miss");
    json_decref(line);

    /* Already cached: 200, the same document and Location. */
    hx_post_json(&d, "/vehicles", vdoc, &r2);
    cr_assert_eq(r2.status, 200, "%.400s", r2.body);
    cr_assert_str_eq(hx_header(&r2, "Location"), location);
    cr_assert(json_equal(r1.json, r2.json));

    hx_get(&d, location, &g);
    cr_assert_eq(g.status, 200, "%.400s", g.body);
    cr_assert_str_eq(g.content_type, "application/json");
    cr_assert(json_equal(r1.json, g.json), "GET %s differs from the POST",
              location);
    hx_resp_free(&g);
    {
        struct hx_req head = {.method = "HEAD", .path = location};

        hx_do(&d, &head, &g);
        cr_assert_eq(g.status, 200);
        cr_assert_eq(g.len, 0);
        hx_resp_free(&g);
    }

    hx_resp_free(&r1);
    hx_resp_free(&r2);
    hx_expect_free(&ex);
    free(vdoc);
    free(qc);
    hx_stop(&d, 10.0);
}

Test(http_routes, vehicle_get_of_an_unknown_id_is_404, .fini = hx_cleanup,
     .timeout = 30)
{
    static const char *const PATHS[] = {
        "/vehicles/"
        "0000000000000000000000000000000000000000000000000000000000000000",
        "/vehicles/"
        "9B1A103AB388CE75D749D308C74202F2D40769E4F8088313B883BDF029F32987",
        "/vehicles/not-an-id"};
    struct hx_daemon d;
    struct hx_resp r;

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(PATHS) / sizeof(PATHS[0]); i++) {
        hx_get(&d, PATHS[i], &r);
        hx_assert_problem(&r, 404, "unknown-vehicle");
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

/* ---- OPTIONS, 404 and 405 ------------------------------------------------ */

Test(http_routes, options_on_every_route_is_204_with_allow, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;

    hx_start(&d, NULL);
    for (size_t i = 0; i < HX_NROUTES; i++) {
        /* An Origin, but no --cors-origin: no CORS headers. */
        struct hx_req rq = {
            .method = "OPTIONS",
            .path = HX_ROUTES[i].path,
            .headers = HX_FLAGS("Origin: https://dashboard.example",
                                "Access-Control-Request-Method: POST")};

        hx_do(&d, &rq, &r);
        cr_assert_eq(r.status, 204, "OPTIONS %s: %ld", HX_ROUTES[i].path,
                     r.status);
        cr_assert_eq(r.len, 0, "OPTIONS %s has a body", HX_ROUTES[i].path);
        cr_assert_not_null(hx_header(&r, "Allow"), "OPTIONS %s: no Allow",
                           HX_ROUTES[i].path);
        cr_assert_str_eq(hx_header(&r, "Allow"), HX_ROUTES[i].allow);
        cr_assert_null(hx_header(&r, "Access-Control-Allow-Origin"),
                       "CORS is off by default");
        cr_assert_null(hx_header(&r, "Access-Control-Allow-Methods"));
        hx_resp_free(&r);
    }
    {
        struct hx_req rq = {.method = "OPTIONS", .path = "/nowhere"};

        hx_do(&d, &rq, &r);
        hx_assert_problem(&r, 404, "not-found");
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

Test(http_routes, unknown_route_is_404, .fini = hx_cleanup, .timeout = 30)
{
    static const struct {
        const char *method, *path;
    } CASES[] = {
        {"GET", "/assets/"}, /* "/" is the dashboard */
        {"GET", "/nowhere"},   {"POST", "/coefficients/extra"},
        {"GET", "/vehicles/"}, {"GET", "/vehicles/a/b"},
        {"GET", "/LIVEZ"},
    };
    struct hx_daemon d;
    struct hx_resp r;

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(CASES) / sizeof(CASES[0]); i++) {
        struct hx_req rq = {
            .method = CASES[i].method,
            .path = CASES[i].path,
            .headers = HX_FLAGS("Content-Type: application/json"),
            .body = strcmp(CASES[i].method, "POST") == 0 ? "{}" : NULL,
            .len = 2};

        hx_do(&d, &rq, &r);
        hx_assert_problem(&r, 404, "not-found");
        cr_assert_null(hx_header(&r, "Allow"));
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

Test(http_routes, known_route_with_another_method_is_405_with_allow,
     .fini = hx_cleanup, .timeout = 30)
{
    static const struct {
        const char *method;
        size_t route;
    } CASES[] = {
        {"GET", 0},  {"PUT", 0},    {"DELETE", 1}, {"GET", 1},   {"PUT", 2},
        {"POST", 2}, {"DELETE", 2}, {"POST", 3},   {"PATCH", 4}, {"DELETE", 5},
        {"POST", 6}, {"POST", 7},   {"GET", 9},    {"PUT", 9},
    };
    struct hx_daemon d;
    struct hx_resp r;

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(CASES) / sizeof(CASES[0]); i++) {
        const char *path = HX_ROUTES[CASES[i].route].path;
        bool body = strcmp(CASES[i].method, "POST") == 0 ||
                    strcmp(CASES[i].method, "PUT") == 0 ||
                    strcmp(CASES[i].method, "PATCH") == 0;
        struct hx_req rq = {.method = CASES[i].method,
                            .path = path,
                            .headers =
                                HX_FLAGS("Content-Type: application/json"),
                            .body = body ? "{}" : NULL,
                            .len = 2};

        hx_do(&d, &rq, &r);
        hx_assert_problem(&r, 405, "method-not-allowed");
        cr_assert_not_null(hx_header(&r, "Allow"), "%s %s: 405 without Allow",
                           CASES[i].method, path);
        cr_assert_str_eq(hx_header(&r, "Allow"),
                         HX_ROUTES[CASES[i].route].allow);
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

/* ---- 400 ----------------------------------------------------------------- */

Test(http_routes, malformed_json_is_400, .fini = hx_cleanup, .timeout = 30)
{
    static const struct {
        const char *path, *body;
    } CASES[] = {
        {"/coefficients", "{"},
        {"/coefficients", "{\"speed\": 20, \"speed\": 20}"},
        {"/coefficients", "{\"speed\": 20,}"},
        {"/coefficients", "\xff\xfe{}"},
        {"/vehicles", "[1"},
        {"/vehicles", "{\"vehicle\": nul}"},
    };
    struct hx_daemon d;
    struct hx_resp r;

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(CASES) / sizeof(CASES[0]); i++) {
        hx_post_json(&d, CASES[i].path, CASES[i].body, &r);
        hx_assert_problem(&r, 400, "malformed-json");
        cr_assert(strstr(json_string_value(hx_member(&r, "detail")), "line") !=
                      NULL,
                  "the detail gives no line: %s", r.body);
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

/*
 * An empty body is malformed JSON like any other, and its detail gives a
 * real position (docs/api.md: "the detail gives line and column"), not
 * jansson's complaint about its own arguments.
 */
Test(http_routes, empty_body_is_400_with_a_real_position, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    const char *detail;

    hx_start(&d, NULL);
    for (int route = 0; route < 2; route++) {
        hx_post_json(&d, route == 0 ? "/coefficients" : "/vehicles", "", &r);
        hx_assert_problem(&r, 400, "malformed-json");
        detail = json_string_value(hx_member(&r, "detail"));
        cr_assert(strstr(detail, "line -1") == NULL &&
                      strstr(detail, "wrong arguments") == NULL,
                  "an empty body is described as \"%s\"", detail);
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

/* ---- 413 ----------------------------------------------------------------- */

/* The quarter-car request padded with spaces to exactly len bytes. */
static char *padded_request(size_t len)
{
    char *qc = quarter_car_request(), *p;
    size_t n = strlen(qc);

    cr_assert_leq(n, len);
    p = malloc(len + 1);
    cr_assert_not_null(p);
    memcpy(p, qc, n);
    memset(p + n, ' ', len - n);
    p[len] = '\0';
    free(qc);
    return p;
}

Test(http_routes, body_over_the_limit_by_content_length_is_413,
     .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    char *at = padded_request(1024), *over = padded_request(1025);
    char *big = padded_request(5000), *raw;
    size_t len;
    bool closed;
    int fd;
    double t0;

    hx_start(&d, HX_FLAGS("--max-body-bytes", "1024"));
    /* At the limit: answered. */
    hx_post_json(&d, "/coefficients", at, &r);
    cr_assert_eq(r.status, 200, "a body of exactly the limit: %.300s", r.body);
    hx_resp_free(&r);
    hx_post_json(&d, "/coefficients", over, &r);
    hx_assert_problem(&r, 413, "body-too-large");
    hx_resp_free(&r);

    /* Decided from Content-Length before the body is sent. */
    {
        struct hx_req rq = {.method = "POST",
                            .path = "/vehicles",
                            .headers =
                                HX_FLAGS("Content-Type: application/json",
                                         "Expect: 100-continue"),
                            .body = big,
                            .len = strlen(big)};

        hx_do(&d, &rq, &r);
        hx_assert_problem(&r, 413, "body-too-large");
        hx_resp_free(&r);
    }
    fd = hx_connect(d.port);
    cr_assert_geq(fd, 0);
    t0 = hx_now();
    hx_send_str(fd, "POST /coefficients HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                    "Content-Type: application/json\r\n"
                    "Content-Length: 1000000000\r\n\r\n");
    raw = hx_raw_read(fd, 5.0, 0, &len, &closed);
    cr_assert(closed, "the connection stays open after a 413");
    cr_assert_lt(hx_now() - t0, 4.0, "the 413 waited for the body");
    cr_assert_eq(hx_parse_response(raw, len, true, &r), len, "%s", raw);
    hx_contract_log("POST", "/coefficients", &r);
    hx_assert_problem(&r, 413, "body-too-large");
    hx_resp_free(&r);
    free(raw);
    close(fd);

    hx_get(&d, "/livez", &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    free(at);
    free(over);
    free(big);
    hx_stop(&d, 10.0);
}

Test(http_routes, chunked_body_growing_past_the_limit_is_413,
     .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct hx_expect ex;
    char *qc = quarter_car_request(), *big = padded_request(4096), why[256];

    hx_start(&d, HX_FLAGS("--max-body-bytes", "1024"));
    /* Under the limit, chunked: answered like any body. */
    {
        struct hx_req rq = {.method = "POST",
                            .path = "/coefficients",
                            .headers =
                                HX_FLAGS("Content-Type: application/json"),
                            .body = qc,
                            .len = strlen(qc),
                            .chunked = true,
                            .chunk = 37};

        hx_expect_compute(qc, &ex);
        hx_do(&d, &rq, &r);
        cr_assert_eq(r.status, 200, "%.300s", r.body);
        cr_assert(hx_expect_check(&ex, r.json, 1e-12, why, sizeof(why)), "%s",
                  why);
        hx_expect_free(&ex);
        hx_resp_free(&r);
    }
    /* Past it, with no Content-Length to decide from. */
    for (size_t chunk = 100; chunk <= 4096; chunk *= 40) {
        struct hx_req rq = {.method = "POST",
                            .path = "/coefficients",
                            .headers =
                                HX_FLAGS("Content-Type: application/json"),
                            .body = big,
                            .len = strlen(big),
                            .chunked = true,
                            .chunk = chunk};

        hx_do(&d, &rq, &r);
        hx_assert_problem(&r, 413, "body-too-large");
        hx_resp_free(&r);
    }
    /* A body that runs on far past the limit is never answered 2xx: a
     * 413 at its end, or the connection cut off before. */
    {
        size_t n = (size_t)2 << 20;
        char *endless = malloc(n + 1);
        struct hx_req rq = {.method = "POST",
                            .path = "/coefficients",
                            .headers =
                                HX_FLAGS("Content-Type: application/json"),
                            .body = endless,
                            .len = n,
                            .chunked = true,
                            .chunk = 16384};

        cr_assert_not_null(endless);
        memset(endless, ' ', n);
        endless[n] = '\0';
        if (hx_http(NULL, d.port, &rq, &r))
            hx_assert_problem(&r, 413, "body-too-large");
        hx_resp_free(&r);
        free(endless);
    }
    hx_get(&d, "/livez", &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    free(qc);
    free(big);
    hx_stop(&d, 10.0);
}

/* ---- 415 ----------------------------------------------------------------- */

Test(http_routes, body_that_is_not_json_is_415, .fini = hx_cleanup,
     .timeout = 30)
{
    static const char *const REFUSED[] = {
        "Content-Type:", /* none at all */
        "Content-Type: text/plain",
        "Content-Type: application/x-www-form-urlencoded",
        "Content-Type: application/jsonx",
        "Content-Type: application/json-seq",
        "Content-Type: application/problem+json",
    };
    static const char *const ACCEPTED[] = {
        "Content-Type: application/json; charset=utf-8",
        "Content-Type: Application/JSON",
    };
    struct hx_daemon d;
    struct hx_resp r;
    char *qc = quarter_car_request(), *vdoc = quarter_car_vehicle_doc();

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(REFUSED) / sizeof(REFUSED[0]); i++)
        for (int route = 0; route < 2; route++) {
            const char *body = route == 0 ? qc : vdoc;
            struct hx_req rq = {.method = "POST",
                                .path =
                                    route == 0 ? "/coefficients" : "/vehicles",
                                .headers = HX_FLAGS(REFUSED[i]),
                                .body = body,
                                .len = strlen(body)};

            hx_do(&d, &rq, &r);
            hx_assert_problem(&r, 415, "unsupported-media-type");
            hx_resp_free(&r);
        }
    for (size_t i = 0; i < sizeof(ACCEPTED) / sizeof(ACCEPTED[0]); i++) {
        struct hx_req rq = {.method = "POST",
                            .path = "/coefficients",
                            .headers = HX_FLAGS(ACCEPTED[i]),
                            .body = qc,
                            .len = strlen(qc)};

        hx_do(&d, &rq, &r);
        cr_assert_eq(r.status, 200, "%s: %.300s", ACCEPTED[i], r.body);
        hx_resp_free(&r);
    }
    free(qc);
    free(vdoc);
    hx_stop(&d, 10.0);
}

/* ---- 422 ----------------------------------------------------------------- */

Test(http_routes, invalid_requests_are_422_at_their_member, .fini = hx_cleanup,
     .timeout = 30)
{
#define QC_JSON                                                                \
    "\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":36000,"            \
    "\"unsprung_mass\":4000,\"suspension_stiffness\":8e6,"                     \
    "\"tire_stiffness\":2.4e7}"
#define ROAD                                                                   \
    "\"irregularity\":{\"shape\":\"cosine\",\"depth\":0.01,\"width\":1.2}"
#define MATRICES(mass, kbar, sensor)                                           \
    "{\"vehicle\":{\"model\":\"matrices\",\"mass\":" mass                      \
    ",\"free_stiffness\":" kbar ",\"sensor\":" sensor                          \
    ",\"contact_stiffness\":[[1e6]],\"contact_positions\":[0]}," ROAD          \
    ",\"speed\":20}"
    static const struct {
        const char *path, *body, *slug, *pointer;
    } CASES[] = {
        {"/coefficients", "{" QC_JSON "," ROAD "}", "invalid-request",
         "/speed"},
        {"/coefficients", "{" QC_JSON "," ROAD ",\"speed\":20,\"sped\":1}",
         "invalid-request", "/sped"},
        {"/coefficients", "{" QC_JSON "," ROAD ",\"speed\":-1}",
         "invalid-request", "/speed"},
        {"/coefficients", "{" QC_JSON "," ROAD ",\"speed\":\"fast\"}",
         "invalid-request", "/speed"},
        {"/coefficients", "{" ROAD ",\"speed\":20}", "invalid-request",
         "/vehicle"},
        {"/coefficients", "42", "invalid-request", ""},
        {"/coefficients",
         MATRICES("[[1000,2],[1,1000]]", "[[1e6,0],[0,1e6]]", "[[0,1]]"),
         "not-symmetric", "/vehicle/mass"},
        {"/coefficients",
         MATRICES("[[1000,0],[0,-1000]]", "[[1e6,0],[0,1e6]]", "[[0,1]]"),
         "mass-not-positive-definite", "/vehicle/mass"},
        {"/coefficients",
         MATRICES("[[1000,0],[0,1000]]", "[[0,0],[0,0]]", "[[0,1]]"),
         "stiffness-not-positive-definite", "/vehicle"},
        {"/coefficients",
         MATRICES("[[1000,0],[0,1000]]", "[[1e6,0],[0,1e6]]", "[[0,1,0]]"),
         "dimension-mismatch", "/vehicle/sensor/0"},
        {"/coefficients",
         "{" QC_JSON "," ROAD ",\"speed\":20,\"curves\":{\"speed\":{\"min\":"
         "1,\"max\":2,\"points\":200000}}}",
         "limit-exceeded", "/curves/speed/points"},
        {"/vehicles", "{\"vehicle\":{\"model\":\"quarter_car\"}}",
         "invalid-request", "/vehicle/sprung_mass"},
        {"/vehicles", "{" QC_JSON ",\"speed\":20}", "invalid-request",
         "/speed"},
        {"/vehicles",
         "{\"vehicle\":{\"model\":\"rigid_body\",\"mass\":1e4,"
         "\"pitch_inertia\":1e4,\"axles\":[{\"position\":0,"
         "\"unsprung_mass\":500,\"suspension_stiffness\":1e6,"
         "\"tire_stiffness\":1e7}]}}",
         "stiffness-not-positive-definite", "/vehicle"},
    };
#undef MATRICES
#undef ROAD
#undef QC_JSON
    struct hx_daemon d;
    struct hx_resp r;

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(CASES) / sizeof(CASES[0]); i++) {
        hx_post_json(&d, CASES[i].path, CASES[i].body, &r);
        hx_assert_problem(&r, 422, CASES[i].slug);
        assert_pointer(&r, CASES[i].pointer);
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

Test(http_routes, work_over_max_work_is_422_limit_exceeded, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    json_t *doc =
        hx_request(hx_quarter_car(QC_MS, QC_MU, QC_KS, QC_KT), 0.01, 1.2, 20);
    char *body;

    json_object_set_new(doc, "curves",
                        json_pack("{s:{s:f, s:f, s:i}}", "b_over_v", "min",
                                  0.01, "max", 1.0, "points", 5000));
    body = hx_dump_free(doc);
    hx_start(&d, HX_FLAGS("--max-work", "1000"));
    hx_post_json(&d, "/coefficients", body, &r);
    hx_assert_problem(&r, 422, "limit-exceeded");
    hx_resp_free(&r);
    /* Refused before any work: nothing was decomposed or cached. */
    cr_assert_eq(hx_scrape(&d, "potholed_cache_entries"), 0);
    free(body);
    hx_stop(&d, 10.0);
}

/* ---- the server's own settings ------------------------------------------ */

Test(http_server, text_log_format_writes_one_line_a_request, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    char *log;

    hx_start(&d, HX_FLAGS("--log-format", "text"));
    hx_get(&d, "/livez", &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    /* "time method path status bytes duration_ms vehicle_id cache" */
    cr_assert(hx_log_wait(&d, " GET /livez 200 15 ", 5.0));
    log = hx_log(&d);
    cr_assert(strstr(log, " - -\n") != NULL, "%s", log);
    cr_assert_null(strstr(log, "{\""), "a JSON line in text format:\n%s", log);
    free(log);
    hx_stop(&d, 10.0);
}

Test(http_server, idle_and_slow_connections_are_closed_after_timeout,
     .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    int idle, slow;
    size_t len;
    bool closed;
    double t0;
    char *raw;

    hx_start(&d, HX_FLAGS("--timeout", "1"));
    idle = hx_connect(d.port);
    slow = hx_connect(d.port);
    cr_assert(idle >= 0 && slow >= 0);
    t0 = hx_now();
    hx_send_str(slow, "GET /livez HTTP/1.1\r\nHost: 127.0.0.1\r\n");
    raw = hx_raw_read(idle, 6.0, 0, &len, &closed);
    cr_assert(closed, "an idle connection was kept %.1f s", hx_now() - t0);
    cr_assert_eq(len, 0);
    free(raw);
    raw = hx_raw_read(slow, 6.0, 0, &len, &closed);
    cr_assert(closed, "a slow request was kept %.1f s", hx_now() - t0);
    free(raw);
    cr_assert_lt(hx_now() - t0, 4.0, "--timeout 1 took %.1f s", hx_now() - t0);
    close(idle);
    close(slow);
    hx_get(&d, "/livez", &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    hx_stop(&d, 10.0);
}

Test(http_server, per_client_connection_limit_holds, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    int a, b, c;
    size_t len;
    bool closed;
    char *raw;

    hx_start(&d, HX_FLAGS("--per-ip-connection-limit", "2"));
    a = hx_connect(d.port);
    b = hx_connect(d.port);
    cr_assert(a >= 0 && b >= 0);
    /* Both are served, one request each, and stay open. */
    hx_send_str(a, "GET /livez HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
    hx_send_str(b, "GET /livez HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
    raw = hx_raw_read(a, 5.0, 1, &len, &closed);
    cr_assert(!closed && strncmp(raw, "HTTP/1.1 200", 12) == 0, "%s", raw);
    free(raw);
    raw = hx_raw_read(b, 5.0, 1, &len, &closed);
    cr_assert(!closed && strncmp(raw, "HTTP/1.1 200", 12) == 0, "%s", raw);
    free(raw);
    /* A third from the same address is answered 503 and closed. */
    c = hx_connect(d.port);
    cr_assert_geq(c, 0);
    raw = hx_raw_read(c, 5.0, 1, &len, &closed);
    cr_assert(strncmp(raw, "HTTP/1.1 503 ", 13) == 0 &&
                  strstr(raw, "--per-ip-connection-limit") != NULL &&
                  strstr(raw, "\r\nRetry-After: 1\r\n") != NULL,
              "the third connection got: %s", raw);
    free(raw);
    raw = hx_raw_read(c, 5.0, 1, &len, &closed);
    cr_assert(closed && len == 0, "the third connection was kept: %s", raw);
    free(raw);
    close(c);
    cr_assert(hx_log_wait(&d, "--per-ip-connection-limit reached", 5.0));
    /* One closed: room for one more. */
    close(a);
    hx_sleep_ms(100);
    hx_get(&d, "/livez", &r);
    cr_assert_eq(r.status, 200, "%s", r.error);
    hx_resp_free(&r);
    close(b);
    hx_stop(&d, 10.0);
}

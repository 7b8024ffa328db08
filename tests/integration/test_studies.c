/*
 * test_studies: POST /studies through the real daemon (libcurl): the
 * answer's shape, every value equal to a separate POST /coefficients for
 * it to the last bit, the cache serving those requests and a repeated
 * study, the CSV table, each 422 with its pointer, --max-work, 401
 * without the token and the metrics label; and the statuses the route
 * shares with the others, for the contract suite.
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"

#define TOKEN "studies-3b9d1f7a5c2e4068ace13579bdf02468"

/* examples/study-air-steel.json: Fig. 12, k_s from 2e6 to 8e6 N/m. */
static json_t *example(void)
{
    char *text = hx_read_file("examples/study-air-steel.json", NULL);
    json_t *doc = hx_parse(text);

    free(text);
    return doc;
}

static void post(const struct hx_daemon *d, const char *body,
                 const char *accept, struct hx_resp *r)
{
    const char *hdrs[] = {"Content-Type: application/json", accept, NULL};
    struct hx_req rq = {.method = "POST",
                        .path = "/studies",
                        .headers = hdrs,
                        .body = body,
                        .len = strlen(body)};

    hx_do(d, &rq, r);
}

static double num(const json_t *v)
{
    cr_assert(json_is_number(v), "not a number");
    return json_number_value(v);
}

/* Element [i][j] (and [k] when k >= 0) of member key. */
static double cell(const json_t *doc, const char *key, size_t i, size_t j,
                   int k)
{
    json_t *v = json_array_get(json_array_get(json_object_get(doc, key), i), j);

    return num(k >= 0 ? json_array_get(v, (size_t)k) : v);
}

Test(studies, each_value_is_a_coefficients_request, .fini = hx_cleanup,
     .timeout = 120)
{
    struct hx_daemon d;
    struct hx_resp s, c;
    json_t *doc = example(), *vals, *ids, *cache;
    char *body = hx_dump(doc);
    double hits;

    hx_start(&d, NULL);
    post(&d, body, NULL, &s);
    cr_assert_eq(s.status, 200, "%.400s", s.body);
    cr_assert_str_eq(s.content_type, "application/json");
    vals = hx_member(&s, "values");
    ids = hx_member(&s, "vehicle_ids");
    cache = hx_member(&s, "cache");
    cr_assert_eq(json_array_size(vals), 7);
    cr_assert_eq(json_integer_value(hx_member(&s, "contacts")), 1);
    cr_assert_str_eq(
        json_string_value(json_array_get(hx_member(&s, "pointers"), 0)),
        "/vehicle/suspension_stiffness");
    for (size_t k = 0; k < 7; k++) {
        json_t *q = json_deep_copy(doc), *res, *modes, *harm;
        char *qbody;

        cr_expect_eq(num(json_array_get(vals, k)), 2e6 + 1e6 * (double)k);
        cr_expect_str_eq(json_string_value(json_array_get(cache, k)), "miss");
        cr_assert_eq(json_array_size(
                         json_array_get(hx_member(&s, "mode_coefficients"), k)),
                     2);
        json_object_del(q, "study");
        json_object_set_new(json_object_get(q, "vehicle"),
                            "suspension_stiffness",
                            json_real(num(json_array_get(vals, k))));
        json_object_set_new(q, "frequency_tolerance", json_real(0));
        qbody = hx_dump_free(q);
        hx_post_json(&d, "/coefficients", qbody, &c);
        cr_assert_eq(c.status, 200, "%.300s", c.body);
        res = c.json;
        /* The study decomposed and cached this very vehicle. */
        cr_expect_str_eq(json_string_value(json_object_get(res, "cache")),
                         "hit");
        cr_expect_str_eq(json_string_value(json_object_get(res, "vehicle_id")),
                         json_string_value(json_array_get(ids, k)));
        modes = json_object_get(res, "modes");
        harm = json_object_get(res, "harmonics");
        cr_assert_eq(json_array_size(harm), 2);
        for (size_t j = 0; j < 2; j++) {
            /* The same doubles: one code path, one machine. */
            cr_expect_eq(
                num(json_object_get(json_array_get(modes, j), "frequency_hz")),
                cell(s.json, "frequencies_hz", k, j, -1));
            cr_expect_eq(
                num(json_array_get(
                    json_object_get(json_array_get(harm, j), "coefficients"),
                    0)),
                cell(s.json, "mode_coefficients", k, j, 0));
        }
        cr_expect_eq(num(json_array_get(json_object_get(res, "peak_bound"), 0)),
                     cell(s.json, "peak_bound", k, 0, -1));
        cr_expect_eq(num(json_array_get(json_object_get(res, "rms"), 0)),
                     cell(s.json, "rms", k, 0, -1));
        cr_expect_eq(num(json_array_get(
                         json_object_get(res, "static_contact_forces"), 0)),
                     cell(s.json, "static_contact_forces", k, 0, -1));
        hx_resp_free(&c);
        free(qbody);
    }
    /* The same study again: every value from the cache. */
    hits = hx_scrape(&d, "potholed_cache_hits_total");
    post(&d, body, NULL, &c);
    cr_assert_eq(c.status, 200, "%.300s", c.body);
    for (size_t k = 0; k < 7; k++)
        cr_expect_str_eq(
            json_string_value(json_array_get(hx_member(&c, "cache"), k)),
            "hit");
    cr_expect(json_equal(hx_member(&c, "mode_coefficients"),
                         hx_member(&s, "mode_coefficients")));
    cr_expect_eq(hx_scrape(&d, "potholed_cache_hits_total"), hits + 7);
    cr_expect_eq(hx_scrape(&d, "potholed_requests_total{route=\"/studies\","
                               "status=\"200\"}"),
                 2);
    hx_resp_free(&c);
    hx_resp_free(&s);
    json_decref(doc);
    free(body);
    hx_stop(&d, 10.0);
}

/* A study's base may carry a reduction for a bridge: every value's is the
 * one /coefficients gives for it (the same JSON, member for member). */
Test(studies, each_value_carries_the_reduction_of_its_request,
     .fini = hx_cleanup, .timeout = 120)
{
    struct hx_daemon d;
    struct hx_resp s, c;
    json_t *doc = example(), *vals, *red;
    char *body;

    json_object_set_new(doc, "reduction",
                        json_pack("{s:f}", "bridge_frequency_hz", 12.0));
    body = hx_dump(doc);
    hx_start(&d, NULL);
    post(&d, body, NULL, &s);
    cr_assert_eq(s.status, 200, "%.400s", s.body);
    vals = hx_member(&s, "values");
    red = hx_member(&s, "reduction");
    cr_assert_eq(json_array_size(red), json_array_size(vals));
    for (size_t k = 0; k < json_array_size(vals); k++) {
        json_t *q = json_deep_copy(doc), *mine;
        char *qbody;

        json_object_del(q, "study");
        json_object_set_new(json_object_get(q, "vehicle"),
                            "suspension_stiffness",
                            json_real(num(json_array_get(vals, k))));
        json_object_set_new(q, "frequency_tolerance", json_real(0));
        qbody = hx_dump_free(q);
        hx_post_json(&d, "/coefficients", qbody, &c);
        cr_assert_eq(c.status, 200, "%.300s", c.body);
        mine = json_object_get(c.json, "reduction");
        cr_assert_not_null(mine);
        cr_assert(json_array_size(json_object_get(mine, "modes")) > 0);
        cr_expect(json_equal(json_array_get(red, k), mine),
                  "value %zu: the study's reduction is not the request's", k);
        hx_resp_free(&c);
        free(qbody);
    }
    hx_resp_free(&s);
    /* A bad reduction is refused at its own pointer. */
    json_object_set_new(doc, "reduction",
                        json_pack("{s:f}", "bridge_frequency_hz", -1.0));
    free(body);
    body = hx_dump(doc);
    post(&d, body, NULL, &s);
    hx_assert_problem(&s, 422, "invalid-request");
    cr_expect_str_eq(
        json_string_value(json_object_get(
            json_array_get(hx_member(&s, "errors"), 0), "pointer")),
        "/reduction/bridge_frequency_hz");
    hx_resp_free(&s);
    json_decref(doc);
    free(body);
    hx_stop(&d, 10.0);
}

/* A value repeated within one study is decomposed once: its second
 * occurrence is a hit of the entry its first made. */
Test(studies, a_repeated_value_hits_the_cache, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    json_t *doc = example(), *study = json_object_get(doc, "study"), *c;
    char *body;

    json_object_del(study, "min");
    json_object_del(study, "max");
    json_object_del(study, "points");
    json_object_set_new(study, "values", json_pack("[f,f,f]", 3e6, 5e6, 3e6));
    body = hx_dump_free(doc);
    hx_start(&d, NULL);
    post(&d, body, NULL, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    c = hx_member(&r, "cache");
    cr_expect_str_eq(json_string_value(json_array_get(c, 0)), "miss");
    cr_expect_str_eq(json_string_value(json_array_get(c, 1)), "miss");
    cr_expect_str_eq(json_string_value(json_array_get(c, 2)), "hit");
    cr_expect(
        json_equal(json_array_get(hx_member(&r, "mode_coefficients"), 0),
                   json_array_get(hx_member(&r, "mode_coefficients"), 2)));
    cr_expect_eq(hx_scrape(&d, "potholed_cache_misses_total"), 2);
    hx_resp_free(&r);
    free(body);
    hx_stop(&d, 10.0);
}

Test(studies, the_csv_table, .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r, j;
    char *body = hx_dump_free(example()), *line, *save = NULL;
    size_t rows = 0;

    hx_start(&d, NULL);
    post(&d, body, "Accept: text/csv", &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    cr_assert(strncmp(r.content_type, "text/csv", 8) == 0, "%s",
              r.content_type);
    post(&d, body, NULL, &j);
    cr_assert_eq(j.status, 200);
    line = strtok_r(r.body, "\n", &save);
    cr_assert_str_eq(line, "value [SI],frequency h1 [Hz],frequency h2 [Hz],"
                           "peak_bound c1 [N],rms c1 [N]\r");
    while ((line = strtok_r(NULL, "\n", &save)) != NULL) {
        double v, f1, f2, pk, rms;

        cr_assert_eq(
            sscanf(line, "%lf,%lf,%lf,%lf,%lf", &v, &f1, &f2, &pk, &rms), 5,
            "%s", line);
        /* The JSON's numbers, written the same way. */
        cr_expect_eq(v, num(json_array_get(hx_member(&j, "values"), rows)));
        cr_expect_eq(f2, cell(j.json, "frequencies_hz", rows, 1, -1));
        cr_expect_eq(pk, cell(j.json, "peak_bound", rows, 0, -1));
        cr_expect_eq(rms, cell(j.json, "rms", rows, 0, -1));
        rows++;
    }
    cr_expect_eq(rows, 7);
    hx_resp_free(&r);
    hx_resp_free(&j);
    free(body);
    hx_stop(&d, 10.0);
}

/* A refusal through HTTP: a pointer that names nothing, a value that
 * makes the vehicle invalid (its member's pointer, the value in the
 * detail), vehicle_id; --max-work over the sum of the values. */
Test(studies, refusals_and_max_work, .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    json_t *doc = example(), *study = json_object_get(doc, "study");
    char *good = hx_dump(doc), *bad_ptr, *bad_val, *by_id;
    const char *detail;

    json_object_set_new(study, "pointers",
                        json_pack("[s]", "/vehicle/suspension_stifness"));
    bad_ptr = hx_dump(doc);
    json_object_set_new(study, "pointers",
                        json_pack("[s]", "/vehicle/suspension_stiffness"));
    json_object_set_new(study, "min", json_real(-2e6));
    bad_val = hx_dump(doc);
    json_object_del(doc, "vehicle");
    json_object_set_new(doc, "vehicle_id",
                        json_string("00000000000000000000000000000000"
                                    "00000000000000000000000000000000"));
    by_id = hx_dump_free(doc);
    hx_start(&d, NULL);
    post(&d, bad_ptr, NULL, &r);
    hx_assert_problem(&r, 422, "invalid-request");
    cr_expect(strstr(r.body, "\"/study/pointers/0\"") != NULL, "%s", r.body);
    hx_resp_free(&r);
    post(&d, bad_val, NULL, &r);
    hx_assert_problem(&r, 422, "invalid-request");
    cr_expect(strstr(r.body, "\"/vehicle/suspension_stiffness\"") != NULL, "%s",
              r.body);
    detail = json_string_value(hx_member(&r, "detail"));
    cr_expect(strstr(detail, "study value 0 (-2000000)") != NULL, "%s", detail);
    /* And the value itself, beside the member it breaks: a grid's value
     * at /study (a given one's at /study/values/K: test_study.c). */
    cr_expect(strstr(r.body, "\"/study\"") != NULL, "%s", r.body);
    hx_resp_free(&r);
    post(&d, by_id, NULL, &r);
    hx_assert_problem(&r, 422, "invalid-request");
    cr_expect(strstr(r.body, "\"/vehicle_id\"") != NULL, "%s", r.body);
    hx_resp_free(&r);
    hx_stop(&d, 10.0);

    hx_start(&d, HX_FLAGS("--max-work", "1000"));
    post(&d, good, NULL, &r);
    hx_assert_problem(&r, 422, "limit-exceeded");
    cr_expect(strstr(r.body, "7 values") != NULL, "%s", r.body);
    hx_resp_free(&r);
    cr_expect_eq(hx_scrape(&d, "potholed_cache_misses_total"), 0,
                 "refused before any value was decomposed");
    cr_expect_eq(hx_scrape(&d, "potholed_requests_total{route=\"/studies\","
                               "status=\"422\"}"),
                 1);
    hx_stop(&d, 10.0);
    free(good);
    free(bad_ptr);
    free(bad_val);
    free(by_id);
}

Test(studies, needs_the_token_when_the_daemon_has_one, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    char *body = hx_dump_free(example());
    const char *hdrs[] = {"Content-Type: application/json",
                          "Authorization: Bearer " TOKEN, NULL};
    struct hx_req rq = {.method = "POST",
                        .path = "/studies",
                        .headers = hdrs,
                        .body = body,
                        .len = strlen(body)};

    hx_start(&d, HX_FLAGS("--auth-token-file", hx_token_file(TOKEN)));
    hx_post_json(&d, "/studies", body, &r);
    hx_assert_problem(&r, 401, "unauthorized");
    cr_assert_not_null(hx_header(&r, "WWW-Authenticate"));
    hx_resp_free(&r);
    hx_do(&d, &rq, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    hx_resp_free(&r);
    free(body);
    hx_stop(&d, 10.0);
}

/* The statuses the route shares with the others, for the contract. */
Test(studies, the_shared_statuses, .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    char *body = hx_dump_free(example());
    const char *plain[] = {"Content-Type: text/plain", NULL};
    const char *xml[] = {"Content-Type: application/json", "Accept: text/xml",
                         NULL};
    struct hx_req rq = {.method = "POST",
                        .path = "/studies",
                        .body = body,
                        .len = strlen(body)};

    hx_start(&d, HX_FLAGS("--max-body-bytes", "4096"));
    hx_post_json(&d, "/studies", "{\"study\":", &r);
    hx_assert_problem(&r, 400, "malformed-json");
    hx_resp_free(&r);
    hx_get(&d, "/studies", &r);
    hx_assert_problem(&r, 405, "method-not-allowed");
    cr_assert_str_eq(hx_header(&r, "Allow"), "POST, OPTIONS");
    hx_resp_free(&r);
    rq.headers = plain;
    hx_do(&d, &rq, &r);
    hx_assert_problem(&r, 415, "unsupported-media-type");
    hx_resp_free(&r);
    rq.headers = xml;
    hx_do(&d, &rq, &r);
    hx_assert_problem(&r, 406, "not-acceptable");
    hx_resp_free(&r);
    {
        char big[8192];

        memset(big, ' ', sizeof(big) - 1);
        big[sizeof(big) - 1] = '\0';
        big[0] = '{';
        big[sizeof(big) - 2] = '}';
        hx_post_json(&d, "/studies", big, &r);
        hx_assert_problem(&r, 413, "body-too-large");
        hx_resp_free(&r);
    }
    rq.method = "OPTIONS";
    rq.headers = NULL;
    rq.body = NULL;
    rq.len = 0;
    hx_do(&d, &rq, &r);
    cr_assert_eq(r.status, 204);
    hx_resp_free(&r);
    free(body);
    hx_stop(&d, 10.0);
}

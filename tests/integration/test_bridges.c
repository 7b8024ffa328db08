/*
 * test_bridges: POST /bridges through the real daemon (libcurl): the
 * answer's shape and the paper's row of MATH.md section 8, the numbers
 * equal to the command line's (the pipeline without a cache, in process),
 * the resonances equal to POST /coefficients' harmonics, each 422 with its
 * JSON Pointer, 401 without the token, the CSV tables, a vehicle_id by the
 * cache, the curves, --max-work and the metrics label; and every status
 * the route documents, for the contract suite.
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"
#include "pipeline/pipeline.h"
#include "potholed/engine.h"

#define TOKEN "bridges-7f3a9c1e0b2d4f6a8c0e2b4d6f8a0c1e"

/* examples/bridge-half-car.json: MATH.md section 8, row 1. */
static json_t *row1(void)
{
    char *text = hx_read_file("examples/bridge-half-car.json", NULL);
    json_t *doc = hx_parse(text);

    free(text);
    return doc;
}

/* Row 1 made cheap for the tests that look at the plumbing, not the
 * physics: the uncoupled crossing alone at 500 Hz. */
static json_t *cheap(void)
{
    json_t *doc = row1(), *b = json_object_get(doc, "bridge");

    json_object_set_new(b, "interaction", json_string("uncoupled"));
    json_object_set_new(b, "sample_rate", json_real(500));
    return doc;
}

/* The answer of the command line to doc: the pipeline without a cache. */
static json_t *cli_answer(const char *doc)
{
    struct ph_limits lim;
    struct ph_problem pb;
    struct ph_pipeline_out out;
    struct ph_pipeline_in in = {
        .job = PH_JOB_BRIDGE, .body = doc, .len = strlen(doc), .limits = &lim};
    json_t *j;

    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_assert_eq(pipeline_run(&in, &out, &pb), PH_OK, "%s", pb.detail);
    cr_assert_not_null(out.body);
    j = hx_parse(out.body);
    free(out.body);
    return j;
}

static double num(const json_t *o, const char *key)
{
    json_t *v = json_object_get(o, key);

    cr_assert(json_is_number(v), "member %s is not a number", key);
    return json_number_value(v);
}

static json_t *obj(const json_t *o, const char *key)
{
    json_t *v = json_object_get(o, key);

    cr_assert_not_null(v, "member %s is missing", key);
    return v;
}

static void post(const struct hx_daemon *d, const char *body,
                 const char *accept, struct hx_resp *r)
{
    const char *hdrs[] = {"Content-Type: application/json", accept, NULL};
    struct hx_req rq = {.method = "POST",
                        .path = "/bridges",
                        .headers = hdrs,
                        .body = body,
                        .len = strlen(body)};

    hx_do(d, &rq, r);
}

/* The interaction objects of two answers hold the same numbers (the
 * same doubles: one code path, one machine). */
static void same_interaction(const json_t *a, const json_t *b)
{
    static const char *const KEYS[] = {"midspan_deflection",
                                       "static_midspan_deflection",
                                       "dynamic_increment", "peak_time"};

    for (size_t k = 0; k < 4; k++)
        cr_assert_eq(num(a, KEYS[k]), num(b, KEYS[k]), "%s", KEYS[k]);
    cr_assert_eq(num(obj(a, "smooth_road"), "dynamic_increment"),
                 num(obj(b, "smooth_road"), "dynamic_increment"));
}

Test(bridges, row1_shape_and_values_as_the_command_line, .fini = hx_cleanup,
     .timeout = 300)
{
    struct hx_daemon d;
    struct hx_resp r, c;
    char *body = hx_dump_free(row1());
    json_t *want = cli_answer(body), *br, *un, *co, *fr, *res, *harm;
    double delta;

    hx_start(&d, NULL);
    post(&d, body, NULL, &r);
    cr_assert_eq(r.status, 200, "%.400s", r.body);
    cr_assert_str_eq(r.content_type, "application/json");
    cr_assert_str_eq(json_string_value(hx_member(&r, "cache")), "miss");
    cr_assert_eq(json_array_size(hx_member(&r, "static_contact_forces")), 2);
    cr_assert(json_is_array(hx_member(&r, "warnings")));
    br = hx_member(&r, "bridge");
    fr = obj(br, "frequencies_hz");
    cr_assert_eq(json_array_size(fr), 5);
    for (size_t n = 1; n <= 5; n++) /* w_n = n^2 w_1 */
        cr_assert_float_eq(json_number_value(json_array_get(fr, n - 1)),
                           14.0 * (double)(n * n), 1e-9 * (double)(n * n));
    un = obj(br, "uncoupled");
    co = obj(br, "coupled");
    /* MATH.md section 8's independent integration, to its three decimals
     * (so within 1e-3: half a unit of the last digit and the rest). */
    cr_assert_float_eq(num(un, "dynamic_increment"), 1.742, 1e-3);
    cr_assert_float_eq(num(co, "dynamic_increment"), 1.062, 1e-3);
    cr_assert_float_eq(num(obj(un, "smooth_road"), "dynamic_increment"), 0.047,
                       1e-3);
    cr_assert_float_eq(num(obj(co, "smooth_road"), "dynamic_increment"), 0.013,
                       1e-3);
    /* DI is eq. (1) of its own peaks. */
    delta = num(un, "static_midspan_deflection");
    cr_assert_gt(delta, 0);
    cr_assert_float_eq(num(un, "dynamic_increment"),
                       (num(un, "midspan_deflection") - delta) / delta, 1e-12);
    cr_assert_gt(num(co, "steps"), 0);
    cr_assert_null(json_object_get(un, "time"), "history was not asked");
    /* The command line's numbers, exactly. */
    same_interaction(un, obj(obj(want, "bridge"), "uncoupled"));
    same_interaction(co, obj(obj(want, "bridge"), "coupled"));

    /* The resonances are /coefficients' harmonics within the band (the
     * same document without its span). */
    {
        json_t *cdoc = row1();
        char *cbody;

        json_object_del(cdoc, "bridge");
        cbody = hx_dump_free(cdoc);
        hx_post_json(&d, "/coefficients", cbody, &c);
        free(cbody);
    }
    cr_assert_eq(c.status, 200, "%.300s", c.body);
    harm = hx_member(&c, "harmonics");
    res = obj(br, "resonances");
    cr_assert_eq(json_array_size(res), 5);
    {
        size_t found = 0;

        for (size_t n = 0; n < 5; n++) {
            json_t *rn = json_array_get(res, n), *hs = obj(rn, "harmonics");
            double fn = num(rn, "frequency_hz");

            cr_assert_eq(num(rn, "mode"), (double)(n + 1));
            for (size_t k = 0; k < json_array_size(hs); k++) {
                json_t *h = json_array_get(hs, k);
                json_t *ch = json_array_get(
                    harm, (size_t)json_integer_value(obj(h, "harmonic")));

                cr_assert_not_null(ch);
                cr_assert_leq(fabs(num(h, "frequency_hz") - fn), 0.1 * fn);
                cr_assert_eq(num(h, "frequency_hz"), num(ch, "frequency_hz"));
                cr_assert(json_equal(obj(h, "coefficients"),
                                     obj(ch, "coefficients")));
                cr_assert(json_is_number(obj(h, "decay_rate")),
                          "a damped vehicle's harmonic decays");
                found++;
            }
        }
        /* Axle hop, near 14 Hz: the match the example is about. */
        cr_assert_gt(found, 0, "no harmonic within 10 %% of a bridge mode");
    }
    hx_resp_free(&c);
    hx_resp_free(&r);
    json_decref(want);
    free(body);
    hx_stop(&d, 10.0);
}

/* A member of row 1 changed (value stolen; NULL deletes it), at the
 * pointer where the 422 must point. */
struct bad {
    const char *what, *object, *key;
    json_t *value;
    const char *pointer;
};

Test(bridges, each_refusal_points_at_its_member, .fini = hx_cleanup,
     .timeout = 120)
{
    struct bad cases[] = {
        {"a negative span", "bridge", "span", json_real(-10), "/bridge/span"},
        {"a zero mass", "bridge", "mass_per_length", json_real(0),
         "/bridge/mass_per_length"},
        {"both frequency and rigidity", "bridge", "flexural_rigidity",
         json_real(1e10), "/bridge/flexural_rigidity"},
        {"neither frequency nor rigidity", "bridge", "frequency_hz", NULL,
         "/bridge/frequency_hz"},
        {"damping of 1", "bridge", "damping_ratio", json_real(1),
         "/bridge/damping_ratio"},
        {"damping below 0", "bridge", "damping_ratio", json_real(-0.1),
         "/bridge/damping_ratio"},
        {"no modes", "bridge", "modes", json_integer(0), "/bridge/modes"},
        {"51 modes", "bridge", "modes", json_integer(51), "/bridge/modes"},
        {"modes not an integer", "bridge", "modes", json_real(2.5),
         "/bridge/modes"},
        {"an unknown bridge member", "bridge", "colour", json_string("red"),
         "/bridge/colour"},
        {"an unknown member", NULL, "duration", json_real(2), "/duration"},
        {"a span not a number", "bridge", "span", json_string("ten"),
         "/bridge/span"},
        {"history not a boolean", "bridge", "history", json_string("yes"),
         "/bridge/history"},
        {"another interaction", "bridge", "interaction", json_string("full"),
         "/bridge/interaction"},
        {"no bridge", NULL, "bridge", NULL, "/bridge"},
        {"bridge not an object", NULL, "bridge", json_integer(3), "/bridge"},
        {"a start curve backwards", NULL, "curves",
         json_pack("{s:{s:f, s:f, s:i}}", "start", "min", 4.0, "max", -4.0,
                   "points", 3),
         "/curves/start/max"},
        {"a b/v curve", NULL, "curves",
         json_pack("{s:{s:f, s:f, s:i}}", "b_over_v", "min", 0.01, "max", 0.1,
                   "points", 3),
         "/curves/b_over_v"},
    };
    struct hx_daemon d;

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        json_t *doc = cheap(), *o = cases[i].object
                                        ? json_object_get(doc, cases[i].object)
                                        : doc;
        struct hx_resp r;
        json_t *errs;
        bool seen = false;
        char *body;

        if (cases[i].value != NULL)
            json_object_set_new(o, cases[i].key, cases[i].value);
        else
            json_object_del(o, cases[i].key);
        body = hx_dump_free(doc);
        hx_post_json(&d, "/bridges", body, &r);
        cr_assert_eq(r.status, 422, "%s: %ld %.300s", cases[i].what, r.status,
                     r.body);
        hx_assert_problem(&r, 422, "invalid-request");
        errs = hx_member(&r, "errors");
        for (size_t k = 0; k < json_array_size(errs); k++)
            seen |= strcmp(json_string_value(json_object_get(
                               json_array_get(errs, k), "pointer")),
                           cases[i].pointer) == 0;
        cr_assert(seen, "%s: no error at %s: %s", cases[i].what,
                  cases[i].pointer, r.body);
        hx_resp_free(&r);
        free(body);
    }
    hx_stop(&d, 10.0);
}

/* A matrices vehicle without gravity_dofs has no static loads: refused
 * before it is decomposed, and by vehicle_id once it is cached. */
Test(bridges, a_vehicle_without_static_loads_is_refused, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    json_t *doc = cheap(),
           *v = hx_matrices_quarter_car(36000, 4000, 8e6, 2.4e7);
    char *body, *vdoc, *by_id;
    const char *id;

    json_object_del(v, "gravity_dofs");
    vdoc = hx_dump_free(hx_vehicle_doc(json_deep_copy(v)));
    json_object_set_new(doc, "vehicle", v);
    body = hx_dump(doc);
    hx_start(&d, NULL);
    hx_post_json(&d, "/bridges", body, &r);
    hx_assert_problem(&r, 422, "invalid-request");
    cr_assert(strstr(r.body, "\"/vehicle/gravity_dofs\"") != NULL, "%s",
              r.body);
    hx_resp_free(&r);
    hx_post_json(&d, "/vehicles", vdoc, &r);
    cr_assert_eq(r.status, 201, "%.300s", r.body);
    id = json_string_value(hx_member(&r, "vehicle_id"));
    json_object_del(doc, "vehicle");
    json_object_set_new(doc, "vehicle_id", json_string(id));
    hx_resp_free(&r);
    by_id = hx_dump_free(doc);
    hx_post_json(&d, "/bridges", by_id, &r);
    hx_assert_problem(&r, 422, "invalid-request");
    cr_assert(strstr(r.body, "\"/vehicle_id\"") != NULL, "%s", r.body);
    hx_resp_free(&r);
    free(body);
    free(vdoc);
    free(by_id);
    hx_stop(&d, 10.0);
}

Test(bridges, needs_the_token_when_the_daemon_has_one, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    char *body = hx_dump_free(cheap());
    const char *hdrs[] = {"Content-Type: application/json",
                          "Authorization: Bearer " TOKEN, NULL};
    struct hx_req rq = {.method = "POST",
                        .path = "/bridges",
                        .headers = hdrs,
                        .body = body,
                        .len = strlen(body)};

    hx_start(&d, HX_FLAGS("--auth-token-file", hx_token_file(TOKEN)));
    hx_post_json(&d, "/bridges", body, &r);
    hx_assert_problem(&r, 401, "unauthorized");
    cr_assert_not_null(hx_header(&r, "WWW-Authenticate"));
    hx_resp_free(&r);
    hx_do(&d, &rq, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    hx_resp_free(&r);
    free(body);
    hx_stop(&d, 10.0);
}

/* The CSV tables: the history's columns as computed, the JSON's numbers;
 * the curves' table when curves are asked. */
Test(bridges, csv_history_and_curves, .fini = hx_cleanup, .timeout = 120)
{
    struct hx_daemon d;
    struct hx_resp r, j;
    json_t *doc = cheap(), *un;
    char *body, *line, *save = NULL, want[64];
    size_t rows = 0;

    json_object_set_new(json_object_get(doc, "bridge"), "history", json_true());
    body = hx_dump(doc);
    hx_start(&d, NULL);
    post(&d, body, "Accept: text/csv", &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    cr_assert_str_eq(r.content_type, "text/csv; charset=utf-8; header=present");
    cr_assert_eq(
        strncmp(r.body, "time [s],quasi_static [m],uncoupled [m]\r\n", 41), 0,
        "%.80s", r.body);
    hx_post_json(&d, "/bridges", body, &j);
    cr_assert_eq(j.status, 200);
    un = obj(hx_member(&j, "bridge"), "uncoupled");
    for (line = strtok_r(r.body, "\r\n", &save); line != NULL;
         line = strtok_r(NULL, "\r\n", &save))
        rows++;
    cr_assert_eq(rows - 1, json_array_size(obj(un, "time")));
    cr_assert_eq(rows - 1, num(hx_member(&j, "bridge"), "samples"));
    /* The JSON's sample 1 is the table's second row, as written. */
    hx_resp_free(&r);
    post(&d, body, "Accept: text/csv", &r);
    {
        char *row2 = strstr(r.body, "\r\n") + 2;

        row2 = strstr(row2, "\r\n") + 2;
        snprintf(want, sizeof(want), "%.17g",
                 json_number_value(json_array_get(obj(un, "time"), 1)));
        cr_assert_eq(strtod(row2, NULL), strtod(want, NULL), "%.60s", row2);
    }
    hx_resp_free(&r);
    hx_resp_free(&j);
    free(body);

    json_object_set_new(doc, "curves",
                        json_pack("{s:{s:f, s:f, s:i}}", "start", "min", 0.0,
                                  "max", 4.0, "points", 3));
    body = hx_dump_free(doc);
    post(&d, body, "Accept: text/csv", &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    cr_assert_eq(
        strncmp(r.body,
                "sweep,speed [m/s],start [m],uncoupled [1]\r\npoint,20.0,2.0,",
                56),
        0, "%.120s", r.body);
    cr_assert(strstr(r.body, "\r\nstart,20.0,0.0,") != NULL, "%s", r.body);
    cr_assert(strstr(r.body, "\r\nstart,20.0,4.0,") != NULL, "%s", r.body);
    hx_resp_free(&r);
    free(body);
    hx_stop(&d, 10.0);
}

/* A vehicle cached by POST /vehicles is named by its id: a hit, the same
 * numbers. */
Test(bridges, vehicle_id_through_the_cache, .fini = hx_cleanup, .timeout = 120)
{
    struct hx_daemon d;
    struct hx_resp r, v;
    json_t *doc = cheap(), *first;
    char *body = hx_dump(doc), *vdoc, *by_id;

    vdoc = hx_dump_free(
        hx_vehicle_doc(json_deep_copy(json_object_get(doc, "vehicle"))));
    hx_start(&d, NULL);
    post(&d, body, NULL, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    first = json_incref(hx_member(&r, "bridge"));
    hx_post_json(&d, "/vehicles", vdoc, &v);
    cr_assert_eq(v.status, 200, "cached by the bridge: %.300s", v.body);
    cr_assert_str_eq(json_string_value(hx_member(&v, "vehicle_id")),
                     json_string_value(hx_member(&r, "vehicle_id")));
    json_object_del(doc, "vehicle");
    json_object_set(doc, "vehicle_id", hx_member(&v, "vehicle_id"));
    by_id = hx_dump_free(doc);
    hx_resp_free(&r);
    post(&d, by_id, NULL, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    cr_assert_str_eq(json_string_value(hx_member(&r, "cache")), "hit");
    cr_assert(json_equal(first, hx_member(&r, "bridge")));
    hx_resp_free(&r);
    /* An id never cached: 404. */
    hx_post_json(&d, "/bridges",
                 "{\"vehicle_id\":\"00000000000000000000000000000000000000000"
                 "00000000000000000000000\",\"irregularity\":{\"shape\":"
                 "\"cosine\",\"depth\":0.02,\"width\":0.6},\"speed\":20,"
                 "\"bridge\":{\"span\":10,\"frequency_hz\":14,"
                 "\"mass_per_length\":1e4}}",
                 &r);
    hx_assert_problem(&r, 404, "unknown-vehicle");
    hx_resp_free(&r);
    hx_resp_free(&v);
    json_decref(first);
    free(body);
    free(vdoc);
    free(by_id);
    hx_stop(&d, 10.0);
}

/* The curves: one DI a point and interaction, and the point of a curve
 * that is the request's own gives the request's DI exactly. */
Test(bridges, curves_against_speed_and_start, .fini = hx_cleanup,
     .timeout = 300)
{
    struct hx_daemon d;
    struct hx_resp r;
    json_t *doc = cheap(), *br, *cv, *sp, *st;
    char *body;
    double di;

    json_object_set_new(json_object_get(doc, "bridge"), "interaction",
                        json_string("both"));
    json_object_set_new(json_object_get(doc, "bridge"), "history", json_true());
    json_object_set_new(doc, "curves",
                        json_pack("{s:{s:f, s:f, s:i}, s:{s:f, s:f, s:i}}",
                                  "speed", "min", 10.0, "max", 30.0, "points",
                                  3, "start", "min", 0.0, "max", 4.0, "points",
                                  3));
    body = hx_dump_free(doc);
    /* Seven crossings of both interactions: about 6e6 of work, over the
     * default --max-work. */
    hx_start(&d, HX_FLAGS("--max-work", "2e7"));
    post(&d, body, NULL, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    br = hx_member(&r, "bridge");
    cr_assert(json_is_array(obj(obj(br, "uncoupled"), "midspan")));
    cr_assert(json_is_array(obj(obj(br, "uncoupled"), "quasi_static")));
    cv = obj(br, "curves");
    sp = obj(cv, "speed");
    st = obj(cv, "start");
    for (size_t i = 0; i < 2; i++) {
        const char *which = i == 0 ? "uncoupled" : "coupled";

        di = num(obj(br, which), "dynamic_increment");
        cr_assert_eq(json_array_size(obj(sp, which)), 3);
        cr_assert_eq(json_array_size(obj(st, which)), 3);
        /* The same crossing; a curve's point finds its peak without the
         * history (by blocks of samples), which rounds differently. */
        cr_assert_float_eq(json_number_value(json_array_get(obj(sp, which), 1)),
                           di, 1e-10 * (1.0 + fabs(di)),
                           "%s at the request's speed", which);
        cr_assert_float_eq(json_number_value(json_array_get(obj(st, which), 1)),
                           di, 1e-10 * (1.0 + fabs(di)),
                           "%s at the request's start", which);
    }
    cr_assert_eq(json_number_value(json_array_get(obj(sp, "values"), 0)), 10);
    cr_assert_eq(json_number_value(json_array_get(obj(st, "values"), 2)), 4);
    hx_resp_free(&r);
    free(body);
    hx_stop(&d, 10.0);
}

/* --max-work refuses a crossing before it is computed, and counts the
 * curves' crossings; the route is labelled in the metrics. */
Test(bridges, max_work_and_metrics, .fini = hx_cleanup, .timeout = 120)
{
    struct hx_daemon d;
    struct hx_resp r;
    json_t *doc = cheap();
    char *body = hx_dump(doc), *curves;

    json_object_set_new(doc, "curves",
                        json_pack("{s:{s:f, s:f, s:i}}", "speed", "min", 5.0,
                                  "max", 30.0, "points", 100000));
    curves = hx_dump_free(doc);
    hx_start(&d, NULL);
    post(&d, body, NULL, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    hx_resp_free(&r);
    post(&d, curves, NULL, &r);
    hx_assert_problem(&r, 422, "limit-exceeded");
    cr_assert(strstr(r.body, "--max-work") != NULL ||
                  strstr(r.body, "limit") != NULL,
              "%s", r.body);
    hx_resp_free(&r);
    hx_stop(&d, 10.0);

    hx_start(&d, HX_FLAGS("--max-work", "1000"));
    post(&d, body, NULL, &r);
    hx_assert_problem(&r, 422, "limit-exceeded");
    hx_resp_free(&r);
    cr_assert_eq(hx_scrape(&d, "potholed_requests_total{route=\"/bridges\","
                               "status=\"422\"}"),
                 1);
    hx_stop(&d, 10.0);
    free(body);
    free(curves);
}

/* The statuses the route shares with the others, for the contract. */
Test(bridges, the_shared_statuses, .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    char *body = hx_dump_free(cheap());
    const char *plain[] = {"Content-Type: text/plain", NULL};
    const char *xml[] = {"Content-Type: application/json", "Accept: text/xml",
                         NULL};
    struct hx_req rq = {.method = "POST",
                        .path = "/bridges",
                        .body = body,
                        .len = strlen(body)};

    hx_start(&d, HX_FLAGS("--max-body-bytes", "4096"));
    hx_post_json(&d, "/bridges", "{\"bridge\":", &r);
    hx_assert_problem(&r, 400, "malformed-json");
    hx_resp_free(&r);
    hx_get(&d, "/bridges", &r);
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
        hx_post_json(&d, "/bridges", big, &r);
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

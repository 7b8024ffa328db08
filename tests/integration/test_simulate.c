/*
 * test_simulate: POST /simulate and damped vehicles through the real
 * daemon (libcurl), so that the contract suite sees every status the
 * route documents: 200 (a miss, a hit, by vehicle_id; damped and
 * undamped), 400, 404 (unknown vehicle_id), 405, 413, 415 and 422 (too
 * many samples, too much work, a bad member, an ill-conditioned vehicle);
 * and damped vehicles on POST /vehicles, GET /vehicles/{id} and POST
 * /coefficients.  Every answer is compared with the engine called in
 * process on the same document.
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
#include "json/codec.h"

/* The paper's quarter car with dampers. */
static json_t *damped_quarter_car(void)
{
    json_t *v = hx_quarter_car(36000, 4000, 8e6, 2.4e7);

    json_object_set_new(v, "suspension_damping", json_real(3e5));
    json_object_set_new(v, "tire_damping", json_real(2e4));
    return v;
}

/* {"vehicle", "irregularity": a half sine, "speed", "duration",
 * "sample_rate"}, vehicle stolen. */
static json_t *sim_request(json_t *vehicle, double duration, double rate)
{
    json_t *doc = json_pack("{s:o, s:{s:s, s:f, s:f}, s:f, s:f, s:f}",
                            "vehicle", vehicle, "irregularity", "shape",
                            "half_sine", "depth", -0.03, "width", 0.6, "speed",
                            15.0, "duration", duration, "sample_rate", rate);

    cr_assert_not_null(doc);
    return doc;
}

/* The same document computed in process: its forces. */
static void expect_simulate(const char *doc, struct ph_sim_result *res,
                            char id[PH_VEHICLE_ID_LEN + 1])
{
    struct ph_limits lim;
    struct ph_problem pb;
    struct ph_request rq;
    struct ph_modal md;

    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_simulate(doc, strlen(doc), &lim, true, &rq, &pb),
                 PH_OK, "%s", pb.detail);
    cr_assert_eq(pipeline_decompose(&rq.vehicle, id, &md, &pb), PH_OK);
    cr_assert_eq(engine_simulate(&md, &rq, &lim, res, &pb), PH_OK);
    modal_free(&md);
    engine_request_free(&rq);
}

/* The response's forces against the engine's, exactly (the same doubles
 * printed in a form that reads back the same). */
static void check_forces(const struct hx_resp *r,
                         const struct ph_sim_result *want, const char *id)
{
    json_t *t = hx_member(r, "time"), *f = hx_member(r, "contact_forces");

    cr_assert_str_eq(json_string_value(hx_member(r, "vehicle_id")), id);
    cr_assert_eq(json_array_size(t), want->samples);
    cr_assert_eq(json_array_size(f), want->m);
    for (size_t p = 0; p < want->m; p++) {
        json_t *fp = json_array_get(f, p);

        cr_assert_eq(json_array_size(fp), want->samples);
        for (size_t i = 0; i < want->samples; i++)
            cr_assert_eq(json_number_value(json_array_get(fp, i)),
                         want->force[p * want->samples + i],
                         "contact %zu sample %zu", p, i);
        cr_assert_eq(
            json_number_value(json_array_get(hx_member(r, "peak_force"), p)),
            want->peak_force[p]);
        cr_assert_eq(
            json_number_value(json_array_get(hx_member(r, "peak_time"), p)),
            want->peak_time[p]);
    }
    for (size_t i = 0; i < want->samples; i++)
        cr_assert_eq(json_number_value(json_array_get(t, i)), want->time[i]);
}

Test(http_simulate, damped_miss_then_hit_then_by_vehicle_id, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct ph_sim_result want;
    char id[PH_VEHICLE_ID_LEN + 1], *body, *by_id;
    json_t *doc;

    body = hx_dump_free(sim_request(damped_quarter_car(), 0.5, 997.0));
    expect_simulate(body, &want, id);
    hx_start(&d, NULL);
    hx_post_json(&d, "/simulate", body, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    cr_assert_str_eq(r.content_type, "application/json");
    cr_assert_str_eq(json_string_value(hx_member(&r, "cache")), "miss");
    check_forces(&r, &want, id);
    hx_resp_free(&r);
    hx_post_json(&d, "/simulate", body, &r);
    cr_assert_eq(r.status, 200);
    cr_assert_str_eq(json_string_value(hx_member(&r, "cache")), "hit");
    check_forces(&r, &want, id);
    hx_resp_free(&r);
    doc = hx_parse(body);
    json_object_del(doc, "vehicle");
    json_object_set_new(doc, "vehicle_id", json_string(id));
    by_id = hx_dump_free(doc);
    hx_post_json(&d, "/simulate", by_id, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    cr_assert_str_eq(json_string_value(hx_member(&r, "cache")), "hit");
    check_forces(&r, &want, id);
    hx_resp_free(&r);
    cr_assert_eq(hx_scrape(&d, "potholed_requests_total{route=\"/simulate\","
                               "status=\"200\"}"),
                 3);
    simulate_free(&want);
    free(body);
    free(by_id);
    hx_stop(&d, 10.0);
}

Test(http_simulate, undamped_half_car, .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct ph_sim_result want;
    char id[PH_VEHICLE_ID_LEN + 1];
    char *body = hx_dump_free(sim_request(hx_half_car(), 2.0, 500.0));

    expect_simulate(body, &want, id);
    hx_start(&d, NULL);
    hx_post_json(&d, "/simulate", body, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    check_forces(&r, &want, id);
    cr_assert_eq(json_integer_value(hx_member(&r, "contacts")), 2);
    hx_resp_free(&r);
    simulate_free(&want);
    free(body);
    hx_stop(&d, 10.0);
}

Test(http_simulate, unknown_vehicle_id_is_404, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    json_t *doc = sim_request(damped_quarter_car(), 1.0, 100.0);

    json_object_del(doc, "vehicle");
    json_object_set_new(doc, "vehicle_id",
                        json_string("00000000000000000000000000000000000000"
                                    "00000000000000000000000000"));
    hx_start(&d, NULL);
    {
        char *body = hx_dump_free(doc);

        hx_post_json(&d, "/simulate", body, &r);
        hx_assert_problem(&r, 404, "unknown-vehicle");
        hx_resp_free(&r);
        free(body);
    }
    hx_stop(&d, 10.0);
}

Test(http_simulate, framing_and_media_errors, .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    char *body = hx_dump_free(sim_request(damped_quarter_car(), 1.0, 100.0));
    struct hx_req text = {.method = "POST",
                          .path = "/simulate",
                          .headers = HX_FLAGS("Content-Type: text/plain"),
                          .body = body,
                          .len = strlen(body)};
    struct hx_req get = {.method = "GET", .path = "/simulate"};
    char big[3000];

    hx_start(&d, HX_FLAGS("--max-body-bytes", "2048"));
    hx_post_json(&d, "/simulate", "{\"vehicle\": ", &r);
    hx_assert_problem(&r, 400, "malformed-json");
    hx_resp_free(&r);
    hx_do(&d, &text, &r);
    hx_assert_problem(&r, 415, "unsupported-media-type");
    hx_resp_free(&r);
    hx_do(&d, &get, &r);
    hx_assert_problem(&r, 405, "method-not-allowed");
    cr_assert_str_eq(hx_header(&r, "Allow"), "POST, OPTIONS");
    hx_resp_free(&r);
    memset(big, ' ', sizeof(big) - 1);
    big[sizeof(big) - 1] = '\0';
    memcpy(big, body, strlen(body));
    hx_post_json(&d, "/simulate", big, &r);
    hx_assert_problem(&r, 413, "body-too-large");
    hx_resp_free(&r);
    free(body);
    hx_stop(&d, 10.0);
}

/* The pointer of the first error of problem r. */
static const char *first_pointer(const struct hx_resp *r)
{
    json_t *e = json_array_get(hx_member(r, "errors"), 0);

    return json_string_value(json_object_get(e, "pointer"));
}

Test(http_simulate, refusals_are_422_before_any_work, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    char *many = hx_dump_free(sim_request(hx_half_car(), 1000.0, 1000.0));
    char *bad = hx_dump_free(sim_request(damped_quarter_car(), -1.0, 100.0));
    char *work = hx_dump_free(sim_request(damped_quarter_car(), 10.0, 1e4));
    /* One DOF, m = 1, k = 4, c = 4: critically damped. */
    json_t *crit =
        json_pack("{s:s, s:[[f]], s:[[f]], s:[[f]], s:[[f]], s:[f], s:[[f]]}",
                  "model", "matrices", "mass", 1.0, "free_stiffness", 0.0,
                  "sensor", 1.0, "contact_stiffness", 4.0, "contact_positions",
                  0.0, "contact_damping", 4.0);
    char *critical = hx_dump_free(sim_request(crit, 1.0, 100.0));

    hx_start(&d, HX_FLAGS("--max-work", "1e6"));
    /* 1000 s x 1000 Hz x 2 contacts: 2e6 numbers. */
    hx_post_json(&d, "/simulate", many, &r);
    hx_assert_problem(&r, 422, "limit-exceeded");
    cr_assert_str_eq(first_pointer(&r), "/sample_rate");
    hx_resp_free(&r);
    hx_post_json(&d, "/simulate", bad, &r);
    hx_assert_problem(&r, 422, "invalid-request");
    cr_assert_str_eq(first_pointer(&r), "/duration");
    hx_resp_free(&r);
    /* 1e5 samples x (4 modes x 3 + 1): 1.3e6, over --max-work 1e6. */
    hx_post_json(&d, "/simulate", work, &r);
    hx_assert_problem(&r, 422, "limit-exceeded");
    hx_resp_free(&r);
    cr_assert_eq(hx_scrape(&d, "potholed_cache_entries"), 0,
                 "refused before any decomposition");
    hx_post_json(&d, "/simulate", critical, &r);
    hx_assert_problem(&r, 422, "ill-conditioned");
    cr_assert_str_eq(first_pointer(&r), "/vehicle");
    hx_resp_free(&r);
    free(many);
    free(bad);
    free(work);
    free(critical);
    hx_stop(&d, 10.0);
}

/* A damped vehicle through POST /vehicles, GET /vehicles/{id} and POST
 * /coefficients by its id: its damped members and decaying harmonics, the
 * same as the engine's in process. */
Test(http_simulate, damped_vehicle_documents_and_coefficients,
     .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct hx_expect ex;
    char *vdoc = hx_dump_free(hx_vehicle_doc(damped_quarter_car()));
    json_t *req = hx_request(damped_quarter_car(), 0.01, 1.2, 20);
    char *full, *by_id, path[128], why[256];
    const char *id;

    json_object_set_new(req, "curves",
                        json_pack("{s:{s:f, s:f, s:i}, s:{s:f, s:f, s:i}}",
                                  "b_over_v", "min", 0.02, "max", 0.2, "points",
                                  4, "speed", "min", 5.0, "max", 30.0, "points",
                                  4));
    full = hx_dump(req);
    hx_expect_compute(full, &ex);
    hx_start(&d, NULL);
    hx_post_json(&d, "/vehicles", vdoc, &r);
    cr_assert_eq(r.status, 201, "%.300s", r.body);
    id = json_string_value(hx_member(&r, "vehicle_id"));
    cr_assert_str_eq(id, ex.vehicle_id);
    cr_assert_str_eq(json_string_value(hx_member(&r, "damping_method")),
                     "exact");
    cr_assert_eq(json_array_size(hx_member(&r, "damped_modes")), 2);
    snprintf(path, sizeof(path), "/vehicles/%s", id);
    hx_resp_free(&r);
    hx_get(&d, path, &r);
    cr_assert_eq(r.status, 200);
    cr_assert_eq(json_array_size(hx_member(&r, "damped_modes")), 2);
    hx_resp_free(&r);
    json_object_del(req, "vehicle");
    json_object_set_new(req, "vehicle_id", json_string(ex.vehicle_id));
    by_id = hx_dump_free(req);
    hx_post_json(&d, "/coefficients", by_id, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    cr_assert(hx_expect_check(&ex, r.json, 0.0, why, sizeof(why)), "%s", why);
    {
        json_t *h = json_array_get(hx_member(&r, "harmonics"), 0);

        cr_assert_gt(json_number_value(json_object_get(h, "decay_rate")), 0);
        cr_assert(json_is_null(json_object_get(h, "phi")));
        cr_assert(
            json_is_null(json_object_get(hx_member(&r, "curves"), "alpha")));
    }
    hx_resp_free(&r);
    hx_expect_free(&ex);
    free(vdoc);
    free(full);
    free(by_id);
    hx_stop(&d, 10.0);
}

/* The CSV of a time history: `Accept: text/csv` gets a header row and one
 * row a sample, the numbers the JSON answer has; an Accept that takes
 * neither representation is 406; both vary by Accept. */
Test(http_simulate, csv_when_accept_prefers_it, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp j, c, n;
    char *body = hx_dump_free(sim_request(hx_half_car(), 0.5, 100.0));
    const char *csv_hdrs[] = {"Content-Type: application/json",
                              "Accept: text/csv", NULL};
    const char *bad_hdrs[] = {"Content-Type: application/json",
                              "Accept: image/png", NULL};
    struct hx_req rq = {.method = "POST",
                        .path = "/simulate",
                        .headers = csv_hdrs,
                        .body = body,
                        .len = strlen(body)};
    json_t *time, *forces;
    char *line, *next;
    size_t rows = 0;

    hx_start(&d, NULL);
    hx_post_json(&d, "/simulate", body, &j);
    cr_assert_eq(j.status, 200, "%.300s", j.body);
    time = hx_member(&j, "time");
    forces = hx_member(&j, "contact_forces");
    cr_assert(json_array_size(time) > 10);
    cr_assert_eq(json_array_size(forces), 2);

    hx_do(&d, &rq, &c);
    cr_assert_eq(c.status, 200, "%.300s", c.body);
    cr_assert_not_null(c.content_type);
    cr_expect_eq(strncmp(c.content_type, "text/csv", 8), 0, "%s",
                 c.content_type);
    cr_expect_str_eq(hx_header(&c, "Vary"), "Accept");
    for (line = c.body; *line; line = next, rows++) {
        next = strstr(line, "\r\n");
        cr_assert_not_null(next, "a row without CRLF");
        *next = '\0';
        next += 2;
        if (rows == 0) {
            cr_expect_str_eq(
                line, "time [s],dynamic load c1 [N],dynamic load c2 [N]");
            continue;
        }
        {
            size_t i = rows - 1;
            double t, f1, f2;

            cr_assert_eq(sscanf(line, "%lf,%lf,%lf", &t, &f1, &f2), 3, "%s",
                         line);
            cr_assert_lt(i, json_array_size(time));
            cr_expect_eq(t, json_number_value(json_array_get(time, i)));
            cr_expect_eq(f1, json_number_value(
                                 json_array_get(json_array_get(forces, 0), i)));
            cr_expect_eq(f2, json_number_value(
                                 json_array_get(json_array_get(forces, 1), i)));
        }
    }
    cr_expect_eq(rows, json_array_size(time) + 1);

    rq.headers = bad_hdrs;
    hx_do(&d, &rq, &n);
    hx_assert_problem(&n, 406, "not-acceptable");
    cr_expect_str_eq(hx_header(&n, "Vary"), "Accept");
    hx_resp_free(&j);
    hx_resp_free(&c);
    hx_resp_free(&n);
    free(body);
    hx_stop(&d, 10.0);
}

/* With --auth-token-file, /simulate is protected like /coefficients. */
Test(http_simulate, a_token_is_needed_when_one_is_set, .fini = hx_cleanup,
     .timeout = 30)
{
    char path[] = "/tmp/potholed-sim-token-XXXXXX";
    int fd = mkstemp(path);
    struct hx_daemon d;
    struct hx_resp r;
    char *body = hx_dump_free(sim_request(hx_half_car(), 0.5, 100.0));

    cr_assert_geq(fd, 0);
    cr_assert_eq(write(fd, "s3cret-token-0123456789\n", 24), 24);
    close(fd);
    hx_start(&d, HX_FLAGS("--auth-token-file", path));
    hx_post_json(&d, "/simulate", body, &r);
    hx_assert_problem(&r, 401, "unauthorized");
    cr_expect_not_null(hx_header(&r, "WWW-Authenticate"));
    hx_resp_free(&r);
    free(body);
    hx_stop(&d, 10.0);
    unlink(path);
}

/* "loads" over HTTP: "total" is what the answer and its CSV say they
 * hold, anything else is 422 at /loads; the same document is a valid
 * POST /coefficients (which ignores the simulate members). */
Test(http_simulate, loads_member_and_one_scenario_document, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    json_t *doc = sim_request(damped_quarter_car(), 0.05, 100);
    char *body, header[64], loads[16];

    json_object_set_new(doc, "loads", json_string("total"));
    body = hx_dump_free(json_incref(doc));
    hx_start(&d, NULL);
    hx_post_json(&d, "/simulate", body, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    /* contact_forces holds the totals: static + the dynamic load of the
     * same document asked with "dynamic", sample by sample; and the CSV
     * agrees. */
    snprintf(loads, sizeof(loads), "%s",
             json_string_value(hx_member(&r, "loads")));
    cr_expect_str_eq(loads, "total");
    {
        json_t *tot = json_incref(
                   json_array_get(hx_member(&r, "contact_forces"), 0)),
               *dyn;
        double st = json_number_value(
            json_array_get(hx_member(&r, "static_contact_forces"), 0));
        char *dbody;
        size_t n = json_array_size(tot);

        cr_expect(json_is_array(hx_member(&r, "warnings")));
        hx_resp_free(&r);
        json_object_set_new(doc, "loads", json_string("dynamic"));
        dbody = hx_dump_free(json_incref(doc));
        hx_post_json(&d, "/simulate", dbody, &r);
        free(dbody);
        cr_assert_eq(r.status, 200, "%.300s", r.body);
        cr_expect_str_eq(json_string_value(hx_member(&r, "loads")), "dynamic");
        dyn = json_array_get(hx_member(&r, "contact_forces"), 0);
        cr_assert_eq(json_array_size(dyn), n);
        cr_assert_gt(n, 2);
        for (size_t k = 0; k < n; k += n / 3)
            cr_expect_eq(json_number_value(json_array_get(tot, k)),
                         st + json_number_value(json_array_get(dyn, k)),
                         "sample %zu", k);
        json_decref(tot);
        hx_resp_free(&r);
    }
    snprintf(header, sizeof(header), "time [s],%s load c1 [N]\r\n", loads);
    {
        struct hx_req rq = {
            .method = "POST",
            .path = "/simulate",
            .body = body,
            .len = strlen(body),
            .headers =
                HX_FLAGS("Content-Type: application/json", "Accept: text/csv")};

        hx_do(&d, &rq, &r);
        cr_assert_eq(r.status, 200, "%.300s", r.body);
        cr_expect_eq(strncmp(r.body, header, strlen(header)), 0, "%.60s",
                     r.body);
        hx_resp_free(&r);
    }
    hx_post_json(&d, "/coefficients", body, &r);
    cr_expect_eq(r.status, 200, "%.300s", r.body);
    hx_resp_free(&r);
    free(body);
    json_object_set_new(doc, "loads", json_string("peak"));
    body = hx_dump_free(json_incref(doc));
    hx_post_json(&d, "/simulate", body, &r);
    hx_assert_problem(&r, 422, "invalid-request");
    cr_expect_str_eq(
        json_string_value(json_object_get(
            json_array_get(hx_member(&r, "errors"), 0), "pointer")),
        "/loads");
    hx_resp_free(&r);
    free(body);
    json_decref(doc);
    hx_stop(&d, 10.0);
}

/*
 * The peak bound over HTTP, as a user would check it: a steer axle and a
 * tandem whose two axle hops (10.68 and 10.71 Hz) are 0.31 % apart, so
 * the default frequency_tolerance groups them into one harmonic.  A 60 s
 * undamped history from POST /simulate stays below /coefficients'
 * peak_bound after the passage and comes within 5 % of it at every
 * contact; the sum of the harmonics' coefficients at t_free (what
 * peak_bound once was) is exceeded by the history at the rear tyre.
 */
Test(http_simulate, a_long_history_reaches_but_never_passes_peak_bound,
     .fini = hx_cleanup, .timeout = 120)
{
    static const double ax[3][4] = {{4.0, 600, 6e5, 2e6},
                                    {-2.0, 1000, 5e5, 4e6},
                                    {-3.3, 1000, 5e5, 4.02e6}};
    struct hx_daemon d;
    struct hx_resp rc, rs;
    json_t *axles = json_array(), *doc, *bound, *harm, *forces, *time;
    double t_free;
    char *body;

    for (size_t i = 0; i < 3; i++)
        json_array_append_new(
            axles, json_pack("{s:f, s:f, s:f, s:f}", "position", ax[i][0],
                             "unsprung_mass", ax[i][1], "suspension_stiffness",
                             ax[i][2], "tire_stiffness", ax[i][3]));
    doc = hx_request(json_pack("{s:s, s:f, s:f, s:o}", "model", "rigid_body",
                               "mass", 20000.0, "pitch_inertia", 1e5, "axles",
                               axles),
                     0.01, 0.5, 15.0);
    /* 50 samples a period of the fastest mode (10.71 Hz) and more. */
    json_object_set_new(doc, "duration", json_real(60.0));
    json_object_set_new(doc, "sample_rate", json_real(600.0));
    body = hx_dump_free(doc);
    hx_start(&d, NULL);
    hx_post_json(&d, "/coefficients", body, &rc);
    cr_assert_eq(rc.status, 200, "%.300s", rc.body);
    hx_post_json(&d, "/simulate", body, &rs);
    cr_assert_eq(rs.status, 200, "%.300s", rs.body);
    free(body);
    bound = hx_member(&rc, "peak_bound");
    harm = hx_member(&rc, "harmonics");
    t_free = json_number_value(hx_member(&rc, "reference_time"));
    forces = hx_member(&rs, "contact_forces");
    time = hx_member(&rs, "time");
    cr_assert_eq(json_array_size(forces), 3);
    for (size_t p = 0; p < 3; p++) {
        json_t *f = json_array_get(forces, p);
        double b = json_number_value(json_array_get(bound, p)), mx = 0.0,
               old = 0.0;

        for (size_t i = 0; i < json_array_size(f); i++)
            if (json_number_value(json_array_get(time, i)) > t_free)
                mx = fmax(mx, fabs(json_number_value(json_array_get(f, i))));
        for (size_t h = 0; h < json_array_size(harm); h++)
            old += json_number_value(json_array_get(
                json_object_get(json_array_get(harm, h), "coefficients"), p));
        cr_expect_leq(mx, b * (1 + 1e-9), "contact %zu: history %g > bound %g",
                      p + 1, mx, b);
        cr_expect_geq(mx, 0.95 * b, "contact %zu: history %g < 0.95 x %g",
                      p + 1, mx, b);
        if (p == 2)
            cr_expect_gt(mx, old * 1.2,
                         "rear: the history %g should pass the old sum %g", mx,
                         old);
    }
    hx_resp_free(&rc);
    hx_resp_free(&rs);
    hx_stop(&d, 10.0);
}

/*
 * test_study: the parameter study (codec_decode_study, pipeline_run_study)
 * in process: Fig. 12 of the paper (the quarter car's suspension from 2e6
 * to 8e6 N/m) against an independent closed form of MATH.md section 4, a
 * repeated frequency reported per group, the grid, and every refusal with
 * its JSON Pointer (a value that makes the vehicle invalid names the
 * member and, in the detail, the value), --max-work and --max-points.
 */
#define _GNU_SOURCE
#include <criterion/criterion.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pipeline/pipeline.h"
#include "json/codec.h"

#define MS 36000.0
#define MU 4000.0
#define KT 2.4e7
#define A  0.01 /* depth, m */
#define B  1.2  /* width, m */
#define V  20.0 /* speed, m/s */
#define ROAD                                                                   \
    "\"irregularity\":{\"shape\":\"cosine\",\"depth\":0.01,\"width\":1.2}"
#define QUARTER                                                                \
    "\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":36000,"            \
    "\"unsprung_mass\":4000,\"suspension_stiffness\":8e6,"                     \
    "\"tire_stiffness\":2.4e7}"

/* The pipeline's answer to doc with lim (defaults when NULL): PH_OK and
 * the parsed document, or the failure with *pb. */
static ph_status run(const char *doc, const struct ph_limits *lim, bool csv,
                     char **text, struct ph_problem *pb)
{
    struct ph_limits def;
    struct ph_pipeline_out out;
    struct ph_pipeline_in in = {.job = PH_JOB_STUDY,
                                .body = doc,
                                .len = strlen(doc),
                                .csv = csv,
                                .limits = lim};
    ph_status st;

    if (lim == NULL) {
        engine_default_limits(&def);
        in.limits = &def;
    }
    error_problem_init(pb);
    st = pipeline_run(&in, &out, pb);
    *text = out.body;
    if (st == PH_OK)
        cr_assert_not_null(out.body);
    else
        cr_assert_null(out.body);
    return st;
}

static json_t *answer(const char *doc)
{
    struct ph_problem pb;
    char *text;
    json_t *j;
    json_error_t e;

    cr_assert_eq(run(doc, NULL, false, &text, &pb), PH_OK, "%s", pb.detail);
    j = json_loads(text, JSON_REJECT_DUPLICATES, &e);
    cr_assert_not_null(j, "not JSON: %s", e.text);
    free(text);
    return j;
}

static double at(const json_t *doc, const char *key, size_t i, size_t j,
                 size_t k)
{
    json_t *v = json_array_get(json_array_get(json_object_get(doc, key), i), j);

    if (json_is_array(v))
        v = json_array_get(v, k);
    cr_assert(json_is_number(v), "%s[%zu][%zu] is not a number", key, i, j);
    return json_number_value(v);
}

/* Phi of the cosine (eq. 20). */
static double phi_cosine(double g)
{
    return fabs(sin(M_PI * g)) / fabs(g * g - 1.0);
}

/*
 * The quarter car's mode coefficients in closed form, independent of the
 * engine: the roots w^2 of ms mu w^4 - (ks mu + (ks + kt) ms) w^2 + ks kt
 * = 0, the shape (x, 1) with x = ks / (ks - w^2 ms), k~ = phi^T K phi =
 * ks (x - 1)^2 + kt and a = kt / k~ (eq. 7, the unsprung mass the contact),
 * so abs(c_j) = abs(a_j) abs(a~_j) k~_j Phi(gamma_j) with a~_j = a_j |A|
 * for one contact (MATH.md section 4): kt^2 / k~_j |A| Phi(f_j b / v).
 * f[0], c[0]: body bounce; f[1], c[1]: axle hop.
 */
static void closed_form_of(double ms, double mu, double kt, double ks,
                           double f[2], double c[2])
{
    double qa = ms * mu, qb = -(ks * mu + (ks + kt) * ms), qc = ks * kt;
    double disc = sqrt(qb * qb - 4.0 * qa * qc);
    double w2[2] = {2.0 * qc / (-qb + disc), (-qb + disc) / (2.0 * qa)};

    for (int j = 0; j < 2; j++) {
        double x = ks / (ks - w2[j] * ms), kk = ks * (x - 1) * (x - 1) + kt;

        f[j] = sqrt(w2[j]) / (2.0 * M_PI);
        c[j] = kt * kt / kk * A * phi_cosine(f[j] * B / V);
    }
}

/* The paper's quarter car. */
static void closed_form(double ks, double f[2], double c[2])
{
    closed_form_of(MS, MU, KT, ks, f, c);
}

Test(study, fig12_soft_suspension_raises_axle_hop_and_lowers_bounce)
{
    char *doc = NULL;
    json_t *j;
    double ratio_study, ratio_closed, c4[2], c8[2], f[2];

    cr_assert_geq(asprintf(&doc,
                           "{" QUARTER "," ROAD ",\"speed\":20,\"study\":{"
                           "\"pointers\":[\"/vehicle/suspension_stiffness\"],"
                           "\"min\":2e6,\"max\":8e6,\"points\":7}}"),
                  0);
    j = answer(doc);
    cr_assert_eq(json_array_size(json_object_get(j, "values")), 7);
    for (size_t k = 0; k < 7; k++) {
        double ks = 2e6 + 1e6 * (double)k, c[2];

        cr_assert_eq(
            json_number_value(json_array_get(json_object_get(j, "values"), k)),
            ks);
        closed_form(ks, f, c);
        /* Both are a 2 x 2 eigenproblem and one product: agree to rounding
         * (1e-9 relative leaves room for LAPACK's eigenvector). */
        for (size_t m = 0; m < 2; m++) {
            cr_expect_float_eq(at(j, "frequencies_hz", k, m, 0), f[m],
                               1e-9 * f[m], "f%zu at %g", m, ks);
            cr_expect_float_eq(at(j, "mode_coefficients", k, m, 0), c[m],
                               1e-9 * c[m], "c%zu at %g", m, ks);
        }
        if (k > 0) {
            /* Softer (lower k) means a larger axle-hop load and a smaller
             * body-bounce load: Fig. 12. */
            cr_expect_lt(at(j, "mode_coefficients", k, 1, 0),
                         at(j, "mode_coefficients", k - 1, 1, 0));
            cr_expect_gt(at(j, "mode_coefficients", k, 0, 0),
                         at(j, "mode_coefficients", k - 1, 0, 0));
        }
    }
    /* The air suspension (k_s halved, 4e6, value 2) against the steel
     * (8e6, value 6): the paper's "about 15 %" more axle-hop load. */
    ratio_study = at(j, "mode_coefficients", 2, 1, 0) /
                  at(j, "mode_coefficients", 6, 1, 0);
    closed_form(4e6, f, c4);
    closed_form(8e6, f, c8);
    ratio_closed = c4[1] / c8[1];
    cr_expect_float_eq(ratio_study, ratio_closed, 1e-9);
    cr_expect(ratio_study > 1.14 && ratio_study < 1.16, "ratio %.6f",
              ratio_study);
    json_decref(j);
    free(doc);
}

/* Two identical quarter cars side by side, uncoupled: every frequency
 * twice.  The group's row carries abs(c_gp), the other row 0, and
 * "groups" says which is which. */
Test(study, a_repeated_frequency_is_reported_per_group)
{
    const char *doc =
        "{\"vehicle\":{\"model\":\"matrices\","
        "\"mass\":[[36000,0,0,0],[0,4000,0,0],[0,0,36000,0],[0,0,0,4000]],"
        "\"free_stiffness\":[[8e6,-8e6,0,0],[-8e6,8e6,0,0],[0,0,8e6,-8e6],"
        "[0,0,-8e6,8e6]],"
        "\"sensor\":[[0,1,0,0],[0,0,0,1]],"
        "\"contact_stiffness\":[[2.4e7,0],[0,2.4e7]],"
        "\"contact_positions\":[0,0],\"gravity_dofs\":[1,1,1,1]}," ROAD
        ",\"speed\":20,\"study\":{\"pointers\":[\"/vehicle/mass/1/1\","
        "\"/vehicle/mass/3/3\"],\"values\":[4000,2000]}}";
    json_t *j;
    double f[2], c[2];

    j = answer(doc);
    closed_form(8e6, f, c);
    for (size_t k = 0; k < 2; k++) {
        json_t *g = json_array_get(json_object_get(j, "groups"), k);

        cr_assert_eq(json_array_size(g), 4);
        cr_expect_eq(json_integer_value(json_array_get(g, 0)), 0);
        cr_expect_eq(json_integer_value(json_array_get(g, 1)), 0);
        cr_expect_eq(json_integer_value(json_array_get(g, 2)), 2);
        cr_expect_eq(json_integer_value(json_array_get(g, 3)), 2);
        for (size_t p = 0; p < 2; p++) {
            double lo = at(j, "mode_coefficients", k, 0, p);
            double hi = at(j, "mode_coefficients", k, 2, p);

            /* The other rows of a group are 0; the group's row is the
             * whole group's, basis-free: each car's own coefficient. */
            cr_expect_eq(at(j, "mode_coefficients", k, 1, p), 0.0);
            cr_expect_eq(at(j, "mode_coefficients", k, 3, p), 0.0);
            if (k == 0) {
                cr_expect_float_eq(lo, c[0], 1e-9 * c[0]);
                cr_expect_float_eq(hi, c[1], 1e-9 * c[1]);
            }
            cr_expect_float_eq(at(j, "peak_bound", k, p, 0), lo + hi,
                               1e-12 * (lo + hi));
        }
        cr_expect_float_eq(at(j, "frequencies_hz", k, 0, 0),
                           at(j, "frequencies_hz", k, 1, 0),
                           1e-9 * at(j, "frequencies_hz", k, 0, 0));
    }
    json_decref(j);
}

/*
 * A symmetric rigid body whose pitch inertia is m a^2 (36000 kg at +-1.5 m:
 * 81000 kg m^2) is two independent quarter cars of 18000 kg on its axles:
 * bounce and pitch share a frequency, and so do the two axle hops.  Both
 * axles' suspensions varied together; every value reports per group, and
 * each group's load at each contact is that quarter car's (the contact's
 * own oscillator, whatever the basis LAPACK chose in the eigenspace).
 */
Test(study, a_symmetric_vehicle_reports_per_group)
{
    const char *doc =
        "{\"vehicle\":{\"model\":\"rigid_body\",\"mass\":36000,"
        "\"pitch_inertia\":81000,\"axles\":["
        "{\"position\":1.5,\"unsprung_mass\":2000,"
        "\"suspension_stiffness\":4e6,\"tire_stiffness\":1.2e7},"
        "{\"position\":-1.5,\"unsprung_mass\":2000,"
        "\"suspension_stiffness\":4e6,\"tire_stiffness\":1.2e7}]}," ROAD
        ",\"speed\":20,\"study\":{\"pointers\":["
        "\"/vehicle/axles/0/suspension_stiffness\","
        "\"/vehicle/axles/1/suspension_stiffness\"],"
        "\"min\":1e6,\"max\":4e6,\"points\":4}}";
    json_t *j = answer(doc);

    for (size_t k = 0; k < 4; k++) {
        json_t *g = json_array_get(json_object_get(j, "groups"), k);
        double f[2], c[2];

        closed_form_of(18000, 2000, 1.2e7, 1e6 * (double)(k + 1), f, c);
        cr_assert_eq(json_array_size(g), 4);
        cr_expect_eq(json_integer_value(json_array_get(g, 1)), 0, "value %zu",
                     k);
        cr_expect_eq(json_integer_value(json_array_get(g, 3)), 2, "value %zu",
                     k);
        for (size_t p = 0; p < 2; p++) {
            cr_expect_eq(at(j, "mode_coefficients", k, 1, p), 0.0);
            cr_expect_eq(at(j, "mode_coefficients", k, 3, p), 0.0);
            /* 1e-8: a repeated eigenvalue's vectors, and their sum. */
            cr_expect_float_eq(at(j, "mode_coefficients", k, 0, p), c[0],
                               1e-8 * c[0], "value %zu contact %zu", k, p);
            cr_expect_float_eq(at(j, "mode_coefficients", k, 2, p), c[1],
                               1e-8 * c[1], "value %zu contact %zu", k, p);
        }
        cr_expect_float_eq(at(j, "frequencies_hz", k, 0, 0), f[0], 1e-9 * f[0]);
        cr_expect_float_eq(at(j, "frequencies_hz", k, 2, 0), f[1], 1e-9 * f[1]);
    }
    json_decref(j);
}

Test(study, a_log_grid_and_the_csv_table)
{
    const char *doc =
        "{" QUARTER "," ROAD ",\"speed\":20,\"study\":{"
        "\"pointers\":[\"/vehicle/tire_stiffness\"],"
        "\"min\":1e6,\"max\":1e8,\"points\":3,\"scale\":\"log\"}}";
    struct ph_problem pb;
    json_t *j = answer(doc), *vals = json_object_get(j, "values");
    char *csv;

    cr_expect_eq(json_number_value(json_array_get(vals, 0)), 1e6);
    cr_expect_float_eq(json_number_value(json_array_get(vals, 1)), 1e7, 1e-8);
    cr_expect_eq(json_number_value(json_array_get(vals, 2)), 1e8);
    cr_assert_eq(run(doc, NULL, true, &csv, &pb), PH_OK);
    cr_expect(strncmp(csv,
                      "value [SI],frequency h1 [Hz],frequency h2 [Hz],"
                      "peak_bound c1 [N],rms c1 [N]\r\n1000000.0,",
                      81) == 0,
              "%s", csv);
    json_decref(j);
    free(csv);
}

struct bad {
    const char *what, *study, *pointer, *detail;
    const char *extra; /* members added to the document, or NULL */
    ph_status code;
};

Test(study, each_refusal_points_at_its_member)
{
    static const struct bad cases[] = {
        {"no study", NULL, "/study", NULL, NULL, PH_E_INVALID},
        {"study not an object", "3", "/study", NULL, NULL, PH_E_INVALID},
        {"no pointers", "{\"values\":[1]}", "/study/pointers", NULL, NULL,
         PH_E_INVALID},
        {"a pointer not a string", "{\"pointers\":[3],\"values\":[1]}",
         "/study/pointers/0", NULL, NULL, PH_E_INVALID},
        {"a pointer naming nothing",
         "{\"pointers\":[\"/vehicle/suspension_stiffness\",\"/vehicle/nope\"],"
         "\"values\":[1]}",
         "/study/pointers/1", "names nothing", NULL, PH_E_INVALID},
        {"a pointer naming a string",
         "{\"pointers\":[\"/vehicle/model\"],\"values\":[1]}",
         "/study/pointers/0", "number", NULL, PH_E_INVALID},
        {"a pointer outside the vehicle",
         "{\"pointers\":[\"/speed\"],\"values\":[1]}", "/study/pointers/0",
         "inside", NULL, PH_E_INVALID},
        {"a pointer too long",
         "{\"pointers\":[\"/vehicle/"
         "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
         "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
         "\"],\"values\":[1]}",
         "/study/pointers/0", "longer", NULL, PH_E_LIMIT},
        {"a malformed escape",
         "{\"pointers\":[\"/vehicle/a~2b\"],\"values\":[1]}",
         "/study/pointers/0", "names nothing", NULL, PH_E_INVALID},
        {"a value not a number",
         "{\"pointers\":[\"/vehicle/sprung_mass\"],\"values\":[1,\"x\"]}",
         "/study/values/1", NULL, NULL, PH_E_INVALID},
        {"no values", "{\"pointers\":[\"/vehicle/sprung_mass\"],\"values\":[]}",
         "/study/values", NULL, NULL, PH_E_INVALID},
        {"values and a grid",
         "{\"pointers\":[\"/vehicle/sprung_mass\"],\"values\":[1],\"min\":1}",
         "/study/values", NULL, NULL, PH_E_INVALID},
        {"a grid of one point",
         "{\"pointers\":[\"/vehicle/sprung_mass\"],\"min\":1,\"max\":2,"
         "\"points\":1}",
         "/study/points", NULL, NULL, PH_E_INVALID},
        {"a grid backwards",
         "{\"pointers\":[\"/vehicle/sprung_mass\"],\"min\":2,\"max\":1,"
         "\"points\":3}",
         "/study/max", NULL, NULL, PH_E_INVALID},
        {"a log grid from 0",
         "{\"pointers\":[\"/vehicle/sprung_mass\"],\"min\":0,\"max\":1,"
         "\"points\":3,\"scale\":\"log\"}",
         "/study/min", NULL, NULL, PH_E_INVALID},
        {"another scale",
         "{\"pointers\":[\"/vehicle/sprung_mass\"],\"min\":1,\"max\":2,"
         "\"points\":3,\"scale\":\"cubic\"}",
         "/study/scale", NULL, NULL, PH_E_INVALID},
        {"an unknown study member",
         "{\"pointers\":[\"/vehicle/sprung_mass\"],\"values\":[1],\"step\":1}",
         "/study/step", NULL, NULL, PH_E_INVALID},
        {"a value that makes the vehicle invalid",
         "{\"pointers\":[\"/vehicle/suspension_stiffness\"],"
         "\"values\":[8e6,4e6,-1]}",
         "/vehicle/suspension_stiffness", "study value 2 (-1)", NULL,
         PH_E_INVALID},
        {"a value that makes the vehicle invalid, at the value",
         "{\"pointers\":[\"/vehicle/suspension_stiffness\"],"
         "\"values\":[8e6,4e6,-1]}",
         "/study/values/2", "study value 2 (-1)", NULL, PH_E_INVALID},
        {"curves", "{\"pointers\":[\"/vehicle/sprung_mass\"],\"values\":[1]}",
         "/curves", NULL, ",\"curves\":{}", PH_E_INVALID},
        {"an unknown member",
         "{\"pointers\":[\"/vehicle/sprung_mass\"],\"values\":[1]}",
         "/duration", NULL, ",\"duration\":2", PH_E_INVALID},
        {"a damped vehicle given a damper",
         "{\"pointers\":[\"/vehicle/sprung_mass\"],\"values\":[1]}", "/vehicle",
         "undamped", NULL, PH_E_INVALID},
    };

    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        const struct bad *c = &cases[i];
        struct ph_problem pb;
        char *doc = NULL, *text;
        bool seen = false;
        const char *veh = QUARTER;

        if (strstr(c->what, "damped") != NULL)
            veh = "\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":"
                  "36000,\"unsprung_mass\":4000,\"suspension_stiffness\":8e6,"
                  "\"tire_stiffness\":2.4e7,\"suspension_damping\":1e4}";
        if (c->study != NULL)
            cr_assert_geq(asprintf(&doc,
                                   "{%s," ROAD ",\"speed\":20%s,"
                                   "\"study\":%s}",
                                   veh, c->extra ? c->extra : "", c->study),
                          0);
        else
            cr_assert_geq(asprintf(&doc, "{%s," ROAD ",\"speed\":20}", veh), 0);
        cr_assert_eq(run(doc, NULL, false, &text, &pb), c->code, "%s: %s",
                     c->what, pb.detail);
        for (size_t k = 0; k < pb.nerrors; k++)
            seen |= strcmp(pb.items[k].pointer, c->pointer) == 0;
        cr_expect(seen, "%s: no error at %s (%s)", c->what, c->pointer,
                  pb.detail);
        if (c->detail != NULL)
            cr_expect(strstr(pb.detail, c->detail) != NULL, "%s: %s", c->what,
                      pb.detail);
        free(doc);
    }
}

/* A value whose vehicle decodes but does not decompose (a mass matrix
 * that is not positive definite) is refused at the member, the detail
 * naming the value: the fault the pipeline finds, not the decoder. */
Test(study, a_value_the_decomposition_refuses)
{
    const char *doc =
        "{\"vehicle\":{\"model\":\"matrices\",\"mass\":[[36000,0],[0,4000]],"
        "\"free_stiffness\":[[8e6,-8e6],[-8e6,8e6]],\"sensor\":[[0,1]],"
        "\"contact_stiffness\":[[2.4e7]],\"contact_positions\":[0],"
        "\"gravity_dofs\":[1,1]}," ROAD ",\"speed\":20,\"study\":{"
        "\"pointers\":[\"/vehicle/mass/1/1\"],\"values\":[4000,-4000]}}";
    struct ph_problem pb;
    char *text;

    cr_assert_eq(run(doc, NULL, false, &text, &pb), PH_E_MASS_NOT_SPD, "%s",
                 pb.detail);
    cr_expect(strstr(pb.detail, "study value 1 (-4000)") != NULL, "%s",
              pb.detail);
    cr_expect(pb.nerrors >= 1 &&
                  strncmp(pb.items[0].pointer, "/vehicle/mass", 13) == 0,
              "%s", pb.nerrors ? pb.items[0].pointer : "");
    /* The value too, beside the member. */
    cr_expect(pb.nerrors >= 2 && strcmp(pb.items[pb.nerrors - 1].pointer,
                                        "/study/values/1") == 0,
              "%s", pb.nerrors ? pb.items[pb.nerrors - 1].pointer : "");
}

/* --max-work weighs the sum of the values' work before any is computed;
 * --max-points bounds the values. */
Test(study, max_work_and_max_points)
{
    const char *doc = "{" QUARTER "," ROAD ",\"speed\":20,\"study\":{"
                      "\"pointers\":[\"/vehicle/sprung_mass\"],"
                      "\"min\":1e4,\"max\":4e4,\"points\":100}}";
    struct ph_limits lim;
    struct ph_problem pb;
    struct ph_study_request r;
    double one, work = 0.0;
    char *text;

    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_study(doc, strlen(doc), &lim, &r, &pb), PH_OK);
    for (size_t k = 0; k < r.count; k++) {
        struct ph_request q = r.req;

        q.has_vehicle = true;
        q.vehicle = r.vehicles[k];
        one = engine_request_work(2, 1, &q);
        work += one;
    }
    codec_study_free(&r);
    /* Each value alone passes what the whole study does not. */
    lim.max_work = work * 0.99;
    cr_assert_lt(one, lim.max_work);
    cr_assert_eq(run(doc, &lim, false, &text, &pb), PH_E_LIMIT, "%s",
                 pb.detail);
    cr_expect(strstr(pb.detail, "100 values") != NULL, "%s", pb.detail);
    lim.max_work = work * 1.01;
    cr_assert_eq(run(doc, &lim, false, &text, &pb), PH_OK, "%s", pb.detail);
    free(text);
    engine_default_limits(&lim);
    lim.max_points = 99;
    cr_assert_eq(run(doc, &lim, false, &text, &pb), PH_E_LIMIT, "%s",
                 pb.detail);
    cr_expect_str_eq(pb.items[0].pointer, "/study/points");
}

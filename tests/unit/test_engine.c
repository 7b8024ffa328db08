/*
 * test_engine: the glue every request goes through: the cost bounds that
 * refuse a request before any work, and the guards that turn an overflow
 * caused by extreme input into a 422 rather than a NaN or a 500.
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "pipeline/pipeline.h"
#include "json/pointer.h"

static struct ph_request request(const char *doc, const struct ph_limits *lim)
{
    struct ph_request req;
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(codec_decode_request(doc, strlen(doc), lim, false, &req, &pb),
                 PH_OK, "%s", pb.detail);
    return req;
}

#define QC                                                                     \
    "{\"vehicle\": {\"model\": \"quarter_car\", \"sprung_mass\": 36000, "      \
    "\"unsprung_mass\": 4000, \"suspension_stiffness\": 8e6, "                 \
    "\"tire_stiffness\": 2.4e7}, \"irregularity\": {\"shape\": \"cosine\", "   \
    "\"depth\": 0.01, \"width\": 1.2}, \"speed\": 20"

Test(engine, default_limits_are_the_documented_ones)
{
    struct ph_limits lim;

    engine_default_limits(&lim);
    cr_expect_eq(lim.max_dofs, 200);
    cr_expect_eq(lim.max_contacts, 64);
    cr_expect_eq(lim.max_points, 100000);
    cr_expect_eq(lim.max_profile_points, 100000);
    cr_expect_eq(lim.max_irregularities, 1000);
    cr_expect_eq(lim.max_curve_values, 2e6);
    cr_expect_eq(lim.max_work, 5e6);
}

/* Curves count as if every mode were its own harmonic: for the quarter car
 * a b/v grid of k points holds k (1 + 2 + 2) numbers. */
Test(engine, curve_values_are_bounded_before_any_work)
{
    struct ph_limits lim;
    struct ph_request req;
    struct ph_problem pb;

    engine_default_limits(&lim);
    lim.max_curve_values = 5000;
    req = request(QC ", \"curves\": {\"b_over_v\": {\"min\": 0.01, \"max\": "
                     "1, \"points\": 1000}}}",
                  &lim);
    error_problem_init(&pb);
    cr_expect_eq(engine_check_cost(2, 1, &req, &lim, &pb), PH_OK, "%s",
                 pb.detail);
    engine_request_free(&req);
    req = request(QC ", \"curves\": {\"b_over_v\": {\"min\": 0.01, \"max\": "
                     "1, \"points\": 1001}}}",
                  &lim);
    cr_expect_eq(engine_check_cost(2, 1, &req, &lim, &pb), PH_E_LIMIT);
    pointer_resolve(&pb, false);
    cr_expect_str_eq(pb.items[0].pointer, "/curves");
    cr_expect_eq(error_http_status(pb.code), 422);
    engine_request_free(&req);
}

Test(engine, work_is_bounded_before_any_work)
{
    struct ph_limits lim;
    struct ph_request req;
    struct ph_problem pb;
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_result res;
    char id[65];
    double cost;

    engine_default_limits(&lim);
    req = request(QC ", \"curves\": {\"speed\": {\"min\": 1, \"max\": 40, "
                     "\"points\": 5000}}}",
                  &lim);
    /* The curves, and the passage's lift-off check (docs/model.md section
     * 5): before the decomposition its rate is 200 samples across the
     * 1.2 m at 20 m/s, over t_free = 1.2 / 20 s. */
    cost = coefficients_cost(2, 1, &req.road, &req.query) +
           simulate_cost(2, 1, &req.road,
                         simulate_samples(1.2 / 20, 200 * 20 / 1.2));
    cr_assert_gt(cost, coefficients_cost(2, 1, &req.road, &req.query));
    lim.max_work = cost;
    error_problem_init(&pb);
    cr_expect_eq(engine_check_cost(2, 1, &req, &lim, &pb), PH_OK);
    lim.max_work = cost * (1 - 1e-12);
    cr_expect_eq(engine_check_cost(2, 1, &req, &lim, &pb), PH_E_LIMIT);
    cr_expect_str_eq(pb.items[0].pointer, "");

    /* engine_compute applies the same bound. */
    fx_quarter_car(&v, 8e6);
    error_problem_init(&pb);
    cr_assert_eq(pipeline_decompose(&v, id, &md, &pb), PH_OK);
    cr_expect_eq(engine_compute(&md, &req, &lim, &res, &pb), PH_E_LIMIT);
    cr_expect_null(res.harmonics);
    modal_free(&md);
    vehicle_free(&v);
    engine_request_free(&req);
}

/* A cost that grows with the profile's samples and the grid's points. */
Test(engine, cost_grows_with_profile_and_grid)
{
    struct ph_limits lim;
    struct ph_request a, b;

    engine_default_limits(&lim);
    a = request(QC "}", &lim);
    b = request(QC ", \"curves\": {\"speed\": {\"min\": 1, \"max\": 40, "
                   "\"points\": 10}}}",
                &lim);
    cr_expect_gt(coefficients_cost(2, 1, &b.road, &b.query),
                 10 * coefficients_cost(2, 1, &a.road, &a.query));
    cr_expect_gt(coefficients_cost(4, 1, &a.road, &a.query),
                 coefficients_cost(2, 1, &a.road, &a.query));
    engine_request_free(&a);
    engine_request_free(&b);
}

/* Masses and stiffnesses in range, but w^2 = k / m = 1e330 overflows. */
Test(engine, an_overflowing_frequency_is_the_clients_error)
{
    struct ph_limits lim;
    struct ph_request req;
    struct ph_problem pb;
    struct ph_modal md;
    char id[65];

    engine_default_limits(&lim);
    req = request("{\"vehicle\": {\"model\": \"matrices\", \"mass\": "
                  "[[1e-300]], \"free_stiffness\": [[0]], \"sensor\": [[1]], "
                  "\"contact_stiffness\": [[1e30]], \"contact_positions\": "
                  "[0]}, \"irregularity\": {\"shape\": \"cosine\", "
                  "\"depth\": 0.01, \"width\": 1}, \"speed\": 10}",
                  &lim);
    error_problem_init(&pb);
    cr_expect_eq(pipeline_decompose(&req.vehicle, id, &md, &pb), PH_E_LIMIT);
    cr_expect_eq(error_http_status(pb.code), 422);
    cr_expect_null(md.omega);
    engine_request_free(&req);
}

/* A decomposition whose A k~ is at the edge of double precision (built by
 * hand: no vehicle in range produces it) makes the sum of two harmonics
 * overflow: engine_compute must refuse it, never hand on an Inf. */
Test(engine, an_overflowing_result_is_refused)
{
    struct ph_limits lim;
    struct ph_request req;
    struct ph_problem pb;
    struct ph_modal md = {0};
    struct ph_result res;
    double omega[2] = {10, 100}, f[2], one[2] = {1, 1}, big[2] = {1e308, 1e308};
    double shape[4] = {1, 0, 0, 1}, l[1] = {0};

    engine_default_limits(&lim);
    req = request(QC "}", &lim);
    f[0] = omega[0] / (2 * M_PI);
    f[1] = omega[1] / (2 * M_PI);
    md.n = 2;
    md.m = 1;
    md.omega = omega;
    md.frequency_hz = f;
    md.modal_mass = one;
    md.modal_stiffness = big;
    md.shape = shape;
    md.scaling = one;
    md.ak = big;
    md.l = l;
    error_problem_init(&pb);
    cr_expect_eq(engine_compute(&md, &req, &lim, &res, &pb), PH_E_LIMIT);
    cr_expect_eq(error_http_status(pb.code), 422);
    cr_expect_null(res.harmonics);
    engine_request_free(&req);
}

Test(engine, decompose_validates_and_hashes)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_problem pb;
    char id[65], direct[65];

    fx_tridem(&v);
    error_problem_init(&pb);
    cr_assert_eq(pipeline_decompose(&v, id, &md, &pb), PH_OK);
    cr_assert_eq(hash_vehicle(&v, direct), PH_OK);
    cr_expect_str_eq(id, direct);
    modal_free(&md);
    v.M[1] = 5.0; /* not symmetric */
    memcpy(id, "untouched", 10);
    cr_expect_eq(pipeline_decompose(&v, id, &md, &pb), PH_E_NOT_SYMMETRIC);
    cr_expect_str_eq(id, "untouched");
    vehicle_free(&v);
}

/* The passage's lift-off check is sampled 200 times across the
 * irregularity over t_free = (b + l_max) / v: a 1 mm pothole under a 30 m
 * vehicle at 50 m/s is 6e6 samples, refused before any work, though its
 * coefficients alone would cost little.  A 0.5 m one is not. */
Test(engine, the_passage_check_is_counted_before_any_work)
{
    static const char head[] =
        "{\"vehicle\": {\"model\": \"rigid_body\", \"mass\": 20000, "
        "\"pitch_inertia\": 5e5, \"axles\": [{\"position\": 15, "
        "\"unsprung_mass\": 500, \"suspension_stiffness\": 1e6, "
        "\"tire_stiffness\": 3e6}, {\"position\": -15, \"unsprung_mass\": "
        "500, \"suspension_stiffness\": 1e6, \"tire_stiffness\": 3e6}]}, "
        "\"irregularity\": {\"shape\": \"cosine\", \"depth\": 0.01, "
        "\"width\": ";
    char doc[1024];
    struct ph_limits lim;
    struct ph_request req;
    struct ph_problem pb;

    engine_default_limits(&lim);
    snprintf(doc, sizeof(doc), "%s0.001}, \"speed\": 50}", head);
    req = request(doc, &lim);
    cr_expect_lt(coefficients_cost(6, 2, &req.road, &req.query),
                 lim.max_work / 100);
    error_problem_init(&pb);
    cr_expect_eq(engine_check_cost(6, 2, &req, &lim, &pb), PH_E_LIMIT);
    engine_request_free(&req);
    snprintf(doc, sizeof(doc), "%s0.5}, \"speed\": 50}", head);
    req = request(doc, &lim);
    error_problem_init(&pb);
    cr_expect_eq(engine_check_cost(6, 2, &req, &lim, &pb), PH_OK, "%s",
                 pb.detail);
    engine_request_free(&req);
}

/*
 * test_reduction: the reduction for a bridge on POST /coefficients and the
 * equivalent oscillators of the vehicle document, through the real daemon
 * (so that the contract suite sees them): the kept modes and the shares of
 * the paper's half car against sums of the same answer's harmonics, the
 * same reduction by vehicle_id, a bad member refused at its pointer, and
 * the quarter car's oscillators on GET /vehicles/{id} summing to its tyre
 * stiffness and its total mass.
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"

/* {"vehicle" (stolen), a 2 cm, 0.5 m cosine pothole, 20 m/s,
 * "frequency_tolerance": 0, "reduction": reduction (stolen, or NULL)}. */
static char *request(json_t *vehicle, json_t *reduction)
{
    json_t *doc =
        json_pack("{s:o, s:{s:s, s:f, s:f}, s:f, s:f}", "vehicle", vehicle,
                  "irregularity", "shape", "cosine", "depth", 0.02, "width",
                  0.5, "speed", 20.0, "frequency_tolerance", 0.0);

    cr_assert_not_null(doc);
    if (reduction != NULL)
        json_object_set_new(doc, "reduction", reduction);
    return hx_dump_free(doc);
}

static double rel(double a, double b)
{
    return fabs(a - b) / fmax(fabs(b), 1e-300);
}

/* The reduction of answer r against its own harmonics (tolerance 0: one a
 * mode of the half car, its coefficients abs(c_jp)) for f_b, band and
 * threshold; expects the kept modes. */
static void expect_reduction(const struct hx_resp *r, double f_b, double band,
                             double threshold, const int *modes, size_t nmodes)
{
    json_t *red = hx_member(r, "reduction");
    json_t *harm = hx_member(r, "harmonics"),
           *peak = hx_member(r, "peak_bound");
    json_t *kept = json_object_get(red, "modes");
    size_t H = json_array_size(harm), m = json_array_size(peak);
    double share[16] = {0}, largest = 0.0;

    cr_assert_leq(H, 16);
    cr_assert_eq(json_array_size(kept), nmodes, "%.400s", r->body);
    for (size_t k = 0; k < nmodes; k++)
        cr_expect_eq(json_integer_value(json_array_get(kept, k)), modes[k]);
    for (size_t h = 0; h < H; h++) {
        json_t *c = json_object_get(json_array_get(harm, h), "coefficients");

        for (size_t p = 0; p < m; p++)
            share[h] += json_real_value(json_array_get(c, p));
        largest = fmax(largest, share[h]);
    }
    for (size_t p = 0; p < m; p++) {
        double sum = 0, sq = 0, ksum = 0, ksq = 0;

        for (size_t h = 0; h < H; h++) {
            json_t *x = json_array_get(harm, h);
            double c = json_real_value(
                json_array_get(json_object_get(x, "coefficients"), p));
            double f = json_real_value(json_object_get(x, "frequency_hz"));

            sum += c;
            sq += c * c;
            if (fabs(f - f_b) <= band * f_b ||
                share[h] >= threshold * largest) {
                ksum += c;
                ksq += c * c;
            }
        }
        /* Sums of the printed (shortest round-trip) values: a few ulps. */
        cr_expect_leq(rel(json_real_value(json_array_get(
                              json_object_get(red, "peak_share"), p)),
                          ksum / sum),
                      1e-12);
        cr_expect_leq(rel(json_real_value(json_array_get(
                              json_object_get(red, "mean_square_share"), p)),
                          ksq / sq),
                      1e-12);
    }
    cr_expect_eq(json_array_size(json_object_get(red, "equivalent")),
                 nmodes * m);
}

Test(http_reduction, coefficients_answer_the_reduction, .fini = hx_cleanup,
     .timeout = 60)
{
    static const int hops[] = {2, 3}, three[] = {1, 2, 3};
    struct hx_daemon d;
    struct hx_resp r;
    char *doc =
        request(hx_half_car(), json_pack("{s:f}", "bridge_frequency_hz", 14.0));
    char *doc3 = request(hx_half_car(),
                         json_pack("{s:f, s:f, s:f}", "bridge_frequency_hz",
                                   14.0, "band", 0.1, "threshold", 0.032));
    char *bad =
        request(hx_half_car(), json_pack("{s:f, s:f}", "bridge_frequency_hz",
                                         14.0, "band", 1.0));
    char byid[256], id[65];

    hx_start(&d, NULL);
    hx_post_json(&d, "/coefficients", doc, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    expect_reduction(&r, 14.0, 0.1, 0.05, hops, 2);
    snprintf(id, sizeof(id), "%s",
             json_string_value(hx_member(&r, "vehicle_id")));
    hx_resp_free(&r);
    hx_post_json(&d, "/coefficients", doc3, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    expect_reduction(&r, 14.0, 0.1, 0.032, three, 3);
    hx_resp_free(&r);
    /* By vehicle_id, from the cache: the same reduction. */
    snprintf(byid, sizeof(byid),
             "{\"vehicle_id\":\"%s\",\"irregularity\":{\"shape\":\"cosine\","
             "\"depth\":0.02,\"width\":0.5},\"speed\":20,"
             "\"frequency_tolerance\":0,\"reduction\":{\"bridge_frequency_"
             "hz\":14}}",
             id);
    hx_post_json(&d, "/coefficients", byid, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    cr_expect_str_eq(json_string_value(hx_member(&r, "cache")), "hit");
    expect_reduction(&r, 14.0, 0.1, 0.05, hops, 2);
    hx_resp_free(&r);
    hx_post_json(&d, "/coefficients", bad, &r);
    hx_assert_problem(&r, 422, "invalid-request");
    cr_expect_str_eq(
        json_string_value(json_object_get(
            json_array_get(hx_member(&r, "errors"), 0), "pointer")),
        "/reduction/band");
    hx_resp_free(&r);
    free(doc);
    free(doc3);
    free(bad);
    hx_stop(&d, 10.0);
}

Test(http_reduction, vehicle_document_has_the_equivalent_oscillators,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    json_t *v =
        json_pack("{s:o}", "vehicle", hx_quarter_car(36000, 4000, 8e6, 2.4e7));
    char *doc = hx_dump_free(v), path[128];
    json_t *eo;
    double k = 0, mass = 0;

    hx_start(&d, NULL);
    hx_post_json(&d, "/vehicles", doc, &r);
    cr_assert_eq(r.status, 201, "%.300s", r.body);
    snprintf(path, sizeof(path), "/vehicles/%s",
             json_string_value(hx_member(&r, "vehicle_id")));
    hx_resp_free(&r);
    hx_get(&d, path, &r);
    cr_assert_eq(r.status, 200);
    eo = hx_member(&r, "equivalent_oscillators");
    cr_assert_eq(json_array_size(eo), 2);
    for (size_t g = 0; g < 2; g++) {
        json_t *x = json_array_get(eo, g);
        json_t *mode = json_array_get(hx_member(&r, "modes"), g);
        double a = json_real_value(
            json_array_get(json_object_get(mode, "scaling"), 0));
        double mg =
            json_real_value(json_array_get(json_object_get(x, "mass"), 0));
        double kg =
            json_real_value(json_array_get(json_object_get(x, "stiffness"), 0));

        cr_expect_eq(json_real_value(json_object_get(x, "frequency_hz")),
                     json_real_value(json_object_get(mode, "frequency_hz")));
        cr_expect_leq(
            rel(mg,
                json_real_value(json_object_get(mode, "modal_mass")) * a * a),
            1e-15);
        cr_expect_leq(
            rel(kg, json_real_value(json_object_get(mode, "modal_stiffness")) *
                        a * a),
            1e-15);
        mass += mg;
        k += kg;
    }
    /* The quarter car is exactly its two oscillators in parallel. */
    cr_expect_leq(rel(k, 2.4e7), 1e-12, "%.17g", k);
    cr_expect_leq(rel(mass, 40000.0), 1e-12, "%.17g", mass);
    hx_resp_free(&r);
    free(doc);
    hx_stop(&d, 10.0);
}

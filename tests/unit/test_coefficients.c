/*
 * test_coefficients: harmonics, grouping, alpha, Phi, bounds, warnings and
 * curves (docs/model.md section 4 and 5) by the identities that tie them
 * together; the values themselves are checked against the oracle (test_oracle)
 * and the paper (test_paper).
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "potholed/coefficients.h"
#include "json/pointer.h"

static void road_of(struct ph_road *road, struct ph_irregularity *items,
                    size_t count)
{
    struct ph_problem pb;

    road->count = count;
    road->items = items;
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(road, &pb), PH_OK, "%s", pb.detail);
}

static struct ph_irregularity cosine(double a, double b, double o)
{
    return fx_shaped(PH_SHAPE_COSINE, a, b, o);
}

static void compute(const struct ph_modal *md, const struct ph_road *road,
                    const struct ph_query *q, struct ph_result *r)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(coefficients_compute(md, road, q, r, &pb), PH_OK, "%s",
                 pb.detail);
}

Test(coefficients, grouping_follows_the_tolerance)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_grouping g;
    double gap;

    fx_half_car(&v);
    fx_modal(&v, &md);
    cr_assert_eq(coefficients_group(&md, 0.01, &g), PH_OK);
    cr_expect_eq(g.count, 3);
    cr_expect_eq(g.first[2], 2);
    cr_expect_eq(g.nmodes[2], 2);
    cr_expect_leq(fx_rel(g.frequency_hz[2], 14.274494239913405), 1e-12);
    coefficients_grouping_free(&g);

    cr_assert_eq(coefficients_group(&md, 0.0, &g), PH_OK);
    cr_expect_eq(g.count, 4);
    coefficients_grouping_free(&g);

    cr_assert_eq(coefficients_group(&md, 100.0, &g), PH_OK);
    cr_expect_eq(g.count, 1);
    cr_expect_eq(g.nmodes[0], 4);
    coefficients_grouping_free(&g);

    /* The tolerance is relative to the harmonic's first mode, and
     * inclusive: just above the gap groups, just below does not. */
    gap = (md.frequency_hz[3] - md.frequency_hz[2]) / md.frequency_hz[2];
    cr_assert_eq(coefficients_group(&md, gap * (1 + 1e-9), &g), PH_OK);
    cr_expect_eq(g.count, 3);
    coefficients_grouping_free(&g);
    cr_assert_eq(coefficients_group(&md, gap * (1 - 1e-9), &g), PH_OK);
    cr_expect_eq(g.count, 4);
    coefficients_grouping_free(&g);
    modal_free(&md);
    vehicle_free(&v);
}

/* One mode per harmonic: C = alpha Phi exactly (eqs. 23, 33), and the
 * bounds are what docs/model.md defines, over a sweep of widths and speeds. */
Test(coefficients, single_mode_harmonics_are_alpha_times_phi)
{
    struct ph_vehicle v;
    struct ph_modal md;

    fx_tridem(&v);
    fx_modal(&v, &md);
    for (double b = 0.2; b < 12; b *= 1.7)
        for (double speed = 3; speed < 40; speed *= 1.6) {
            struct ph_irregularity irr = cosine(0.015, b, 0.0);
            struct ph_road road;
            struct ph_query q = {0};
            struct ph_result r;

            road_of(&road, &irr, 1);
            q.speed = speed;
            q.tolerance = 0.0;
            compute(&md, &road, &q, &r);
            cr_assert_eq(r.nharm, md.n);
            for (size_t p = 0; p < r.m; p++) {
                double sum = 0, sq = 0;

                for (size_t h = 0; h < r.nharm; h++) {
                    const struct ph_harmonic *hm = &r.harmonics[h];

                    cr_expect_leq(
                        fx_rel(hm->gamma, hm->frequency_hz * b / speed), 1e-15);
                    /* Products of rounded factors (1e-13), plus Phi's
                     * sensitivity to the rounding of gamma, which the
                     * spectrum and Phi compute in different orders: a
                     * few ulps of gamma times |dPhi/dgamma| <= pi gamma /
                     * (gamma^2 - 1). */
                    double g = hm->gamma;
                    double tol = 1e-13 * hm->coefficients[p] +
                                 1e-15 * hm->alpha[p] * M_PI * g /
                                     fmax(1.0, g * g - 1.0);

                    cr_expect_leq(
                        fabs(hm->coefficients[p] - hm->alpha[p] * hm->phi), tol,
                        "b %g v %g h %zu p %zu: C %.17g "
                        "alpha phi %.17g",
                        b, speed, h, p, hm->coefficients[p],
                        hm->alpha[p] * hm->phi);
                    cr_expect_eq(hm->envelope[p], hm->coefficients[p]);
                    sum += hm->coefficients[p];
                    sq += hm->coefficients[p] * hm->coefficients[p];
                }
                cr_expect_leq(fx_rel(r.peak_bound[p], sum), 1e-15);
                cr_expect_leq(fx_rel(r.rms[p], sqrt(sq / 2)), 1e-15);
            }
            cr_expect_leq(fx_rel(r.reference_time, (b + md.l_max) / speed),
                          1e-15);
            coefficients_free(&r);
        }
    modal_free(&md);
    vehicle_free(&v);
}

/* The phase and the envelope of a grouped harmonic from its modes. */
Test(coefficients, grouped_harmonic_sums_its_modes)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_irregularity irr = cosine(0.01, 1.0, 0.0);
    struct ph_road road;
    struct ph_query q = {0};
    struct ph_result r;
    double complex c[8];

    fx_half_car(&v);
    fx_modal(&v, &md);
    road_of(&road, &irr, 1);
    q.speed = 10;
    q.tolerance = 0.01;
    compute(&md, &road, &q, &r);
    coefficients_modal(&md, &road, 10, 0.0, c, NULL);
    for (size_t p = 0; p < 2; p++) {
        double complex s = c[2 * 2 + p] + c[3 * 2 + p];
        const struct ph_harmonic *hm = &r.harmonics[2];

        cr_expect_leq(fx_rel(hm->coefficients[p], cabs(s)), 1e-15);
        cr_expect_leq(fabs(hm->phase[p] - carg(s)), 1e-15);
        cr_expect_leq(
            fx_rel(hm->envelope[p], cabs(c[2 * 2 + p]) + cabs(c[3 * 2 + p])),
            1e-15);
        /* Beating: the envelope exceeds the amplitude at t_free. */
        cr_expect_gt(hm->envelope[p], hm->coefficients[p]);
    }
    coefficients_free(&r);
    modal_free(&md);
    vehicle_free(&v);
}

/* An offset shifts the passage and t_free alike: the coefficients at
 * t_free do not change. */
Test(coefficients, an_offset_only_shifts_time)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_irregularity a = cosine(0.01, 1.3, 0.0),
                           b = cosine(0.01, 1.3, 7.5);
    struct ph_road ra, rb;
    double complex ca[8], cb[8];
    double ta, tb;

    fx_half_car(&v);
    fx_modal(&v, &md);
    road_of(&ra, &a, 1);
    road_of(&rb, &b, 1);
    coefficients_modal(&md, &ra, 12, 0.0, ca, &ta);
    coefficients_modal(&md, &rb, 12, 0.0, cb, &tb);
    cr_expect_leq(fabs(tb - ta - 7.5 / 12), 1e-14);
    for (size_t i = 0; i < 8; i++)
        /* Phases w t of up to ~60 rad: 1e-12. */
        cr_expect_leq(cabs(ca[i] - cb[i]), 1e-12 * cabs(ca[i]));
    modal_free(&md);
    vehicle_free(&v);
}

Test(coefficients, curves_agree_with_point_evaluations)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_irregularity irr = cosine(0.01, 1.0, 0.0);
    struct ph_road road;
    struct ph_query q = {0};
    struct ph_result r;
    size_t H, m, kb = 37, ks = 23;

    fx_half_car(&v);
    fx_modal(&v, &md);
    road_of(&road, &irr, 1);
    q.speed = 10;
    q.tolerance = 0.01;
    q.want_b_over_v = q.want_speed = true;
    q.b_over_v = (struct ph_grid){0.005, 1.0, kb};
    q.speeds = (struct ph_grid){2.0, 40.0, ks};
    compute(&md, &road, &q, &r);
    H = r.nharm;
    m = r.m;
    cr_assert(r.has_b_over_v && r.has_speed);
    cr_expect_eq(r.curves.nbv, kb);
    cr_expect_eq(r.curves.b_over_v[0], 0.005);
    cr_expect_eq(r.curves.b_over_v[kb - 1], 1.0);
    for (size_t i = 0; i < kb; i += 6) {
        double bv = r.curves.b_over_v[i];
        struct ph_irregularity w = cosine(0.01, bv * q.speed, 0.0);
        struct ph_road rw;
        struct ph_query qw = {0};
        struct ph_result pw;

        road_of(&rw, &w, 1);
        qw.speed = q.speed;
        qw.tolerance = 0.01;
        compute(&md, &rw, &qw, &pw);
        for (size_t h = 0; h < H; h++) {
            cr_expect_leq(fx_rel(r.curves.phi[h * kb + i], pw.harmonics[h].phi),
                          1e-13);
            for (size_t p = 0; p < m; p++)
                cr_expect_leq(fx_rel(r.curves.coef_bv[(h * m + p) * kb + i],
                                     pw.harmonics[h].coefficients[p]),
                              1e-12, "b/v %g h %zu p %zu", bv, h, p);
        }
        coefficients_free(&pw);
    }
    for (size_t i = 0; i < ks; i += 5) {
        struct ph_query qv = {0};
        struct ph_result pv;

        qv.speed = r.curves.speed[i];
        qv.tolerance = 0.01;
        compute(&md, &road, &qv, &pv);
        for (size_t h = 0; h < H; h++)
            for (size_t p = 0; p < m; p++) {
                cr_expect_leq(fx_rel(r.curves.alpha[(h * m + p) * ks + i],
                                     pv.harmonics[h].alpha[p]),
                              1e-13);
                cr_expect_leq(fx_rel(r.curves.coef_speed[(h * m + p) * ks + i],
                                     pv.harmonics[h].coefficients[p]),
                              1e-13);
            }
        coefficients_free(&pv);
    }
    coefficients_free(&r);
    modal_free(&md);
    vehicle_free(&v);
}

/* The paper's observation (section 3.5): for the half car the axle-hop
 * modes' alpha barely depends on speed, the body modes' strongly does. */
Test(coefficients, half_car_alpha_versus_speed)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_irregularity irr = cosine(0.01, 1.0, 0.0);
    struct ph_road road;
    struct ph_query q = {0};
    struct ph_result r;

    fx_half_car(&v);
    fx_modal(&v, &md);
    road_of(&road, &irr, 1);
    q.speed = 10;
    q.tolerance = 0.0;
    q.want_speed = true;
    q.speeds = (struct ph_grid){5.0, 40.0, 8};
    compute(&md, &road, &q, &r);
    for (size_t h = 0; h < r.nharm; h++) {
        double lo = INFINITY, hi = 0;

        for (size_t i = 0; i < 8; i++) {
            lo = fmin(lo, r.curves.alpha[(h * 2) * 8 + i]);
            hi = fmax(hi, r.curves.alpha[(h * 2) * 8 + i]);
        }
        cr_expect(hi > lo, "alpha of harmonic %zu must vary", h);
    }
    coefficients_free(&r);
    modal_free(&md);
    vehicle_free(&v);
}

Test(coefficients, several_irregularities_have_no_phi_nor_b_over_v)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_irregularity items[2] = {cosine(0.01, 1.0, 0.0),
                                       cosine(-0.01, 0.5, 3.0)};
    struct ph_road road;
    struct ph_query q = {0};
    struct ph_result r;
    struct ph_problem pb;

    fx_quarter_car(&v, 8e6);
    fx_modal(&v, &md);
    road_of(&road, items, 2);
    cr_expect_eq(road.extent, 3.5);
    q.speed = 20;
    q.want_speed = true;
    q.speeds = (struct ph_grid){5, 30, 4};
    compute(&md, &road, &q, &r);
    cr_expect_null(r.curves.alpha);
    cr_expect_not_null(r.curves.coef_speed);
    for (size_t h = 0; h < r.nharm; h++) {
        cr_expect(!r.harmonics[h].has_phi);
        cr_expect_null(r.harmonics[h].alpha);
        cr_expect_leq(fx_rel(r.harmonics[h].gamma,
                             r.harmonics[h].frequency_hz * 3.5 / 20),
                      1e-15);
    }
    cr_expect_leq(fx_rel(r.reference_time, 3.5 / 20), 1e-15);
    coefficients_free(&r);

    q.want_b_over_v = true;
    q.b_over_v = (struct ph_grid){0.01, 1, 4};
    error_problem_init(&pb);
    cr_expect_eq(coefficients_compute(&md, &road, &q, &r, &pb), PH_E_INVALID);
    pointer_resolve(&pb, false);
    cr_expect_str_eq(pb.items[0].pointer, "/curves/b_over_v");
    cr_expect_null(r.harmonics);
    modal_free(&md);
    vehicle_free(&v);
}

/* Section 5: a deep, short pothole at speed makes the peak bound exceed
 * the static load; a shallow one does not. */
Test(coefficients, a_lifting_tyre_is_warned_about)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_irregularity deep = cosine(0.15, 1.0, 0.0),
                           shallow = cosine(0.002, 1.0, 0.0);
    struct ph_road rd, rs;
    struct ph_query q = {0};
    struct ph_result r;

    fx_quarter_car(&v, 8e6);
    fx_modal(&v, &md);
    road_of(&rd, &deep, 1);
    road_of(&rs, &shallow, 1);
    q.speed = 25;
    q.tolerance = 0.01;
    compute(&md, &rd, &q, &r);
    cr_assert_gt(r.peak_bound[0], md.static_forces[0]);
    /* After the passage, and (a 15 cm hole) during it too. */
    cr_assert_eq(r.warnings.count, 2);
    cr_expect_eq(r.warnings.items[0].code, PH_W_LIFT_OFF_AFTER);
    cr_expect_eq(r.warnings.items[0].contact, 0);
    cr_expect_eq(r.warnings.items[0].value, r.peak_bound[0]);
    cr_expect_eq(r.warnings.items[1].code, PH_W_LIFT_OFF_DURING);
    /* Messages count contacts from 1. */
    cr_expect(strstr(r.warnings.items[0].message, "contact 1:") != NULL, "%s",
              r.warnings.items[0].message);
    coefficients_free(&r);
    compute(&md, &rs, &q, &r);
    cr_expect_lt(r.peak_bound[0], md.static_forces[0]);
    cr_expect_eq(r.warnings.count, 0);
    coefficients_free(&r);
    modal_free(&md);
    vehicle_free(&v);
}

/* A pothole (a > 0) and the bump of the same size (a < 0) give the same
 * amplitudes and opposite phases. */
Test(coefficients, a_bump_mirrors_a_pothole)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_irregularity p = cosine(0.01, 0.9, 0.0),
                           b = cosine(-0.01, 0.9, 0.0);
    struct ph_road rp, rb;
    double complex cp[15], cb[15]; /* n = 5, m = 3 */

    fx_tridem(&v);
    fx_modal(&v, &md);
    road_of(&rp, &p, 1);
    road_of(&rb, &b, 1);
    coefficients_modal(&md, &rp, 14, 0.0, cp, NULL);
    coefficients_modal(&md, &rb, 14, 0.0, cb, NULL);
    for (size_t i = 0; i < md.n * md.m; i++)
        cr_expect_eq(cp[i], -cb[i]);
    modal_free(&md);
    vehicle_free(&v);
}

Test(coefficients, grid_points_are_even_and_inclusive)
{
    struct ph_grid g = {0.1, 0.7, 4};

    cr_expect_eq(coefficients_grid_point(&g, 0), 0.1);
    cr_expect_leq(fabs(coefficients_grid_point(&g, 1) - 0.3), 1e-16);
    cr_expect_leq(fabs(coefficients_grid_point(&g, 2) - 0.5), 1e-16);
    cr_expect_eq(coefficients_grid_point(&g, 3), 0.7);
}

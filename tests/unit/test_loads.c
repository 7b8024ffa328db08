/*
 * test_loads: the tyre loads of docs/model.md sections 1, 4 and 5: the sign
 * of every reported force (the tyre's load on the road, compression
 * positive), peak_bound and rms over numerically equal frequencies, the
 * grouping of repeated frequencies, a vehicle that must stand on its
 * contacts, lift-off after and during the passage, the plausibility
 * warnings, and the static and total loads of a time history.
 */
#include <complex.h>
#include <criterion/criterion.h>
#include <criterion/logging.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "potholed/coefficients.h"
#include "potholed/damping.h"
#include "potholed/engine.h"
#include "potholed/simulate.h"

static void sim(const struct ph_modal *md, const struct ph_road *road,
                double speed, double duration, double rate, bool total,
                struct ph_sim_result *res)
{
    struct ph_sim_query q = {speed, duration, rate, total};
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(simulate_run(md, road, &q, res, &pb), PH_OK, "%s", pb.detail);
}

/* The first sample of contact p whose load is not zero. */
static double first_nonzero(const struct ph_sim_result *s, size_t p)
{
    for (size_t i = 0; i < s->samples; i++)
        if (s->force[p * s->samples + i] != 0.0)
            return s->force[p * s->samples + i];
    return 0.0;
}

/* A bump presses the tyre harder on entry (F > 0), a pothole unloads it
 * (F < 0): the reported force is the tyre's load on the road. */
Test(loads, a_bump_presses_the_tyre_a_pothole_unloads_it)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road bump, hole;
    struct ph_sim_result sb, sh;

    fx_quarter_car(&v, 8e6);
    fx_decompose(&v, &md);
    fx_road(&bump, PH_SHAPE_COSINE, -0.01, 1.0);
    fx_road(&hole, PH_SHAPE_COSINE, 0.01, 1.0);
    sim(&md, &bump, 10.0, 0.02, 2000.0, false, &sb);
    sim(&md, &hole, 10.0, 0.02, 2000.0, false, &sh);
    /* The first samples: about k_t times the road's rise, 2.4e7 x r. */
    cr_expect_gt(first_nonzero(&sb, 0), 0.0, "bump %g", first_nonzero(&sb, 0));
    cr_expect_lt(first_nonzero(&sh, 0), 0.0, "hole %g", first_nonzero(&sh, 0));
    /* At t = 1 ms the cosine has risen by (a/2)(1 - cos(2 pi 0.01)) =
     * 1.97e-5 m; the tyre nearly all of it (the axle has barely moved). */
    cr_expect_gt(sb.force[2], 0.9 * 2.4e7 * 0.005 * (1 - cos(2 * M_PI * 0.01)));
    cr_expect_lt(sb.force[2], 2.4e7 * 0.005 * (1 - cos(2 * M_PI * 0.01)));
    cr_expect_eq(sh.force[2], -sb.force[2]);
    simulate_free(&sb);
    simulate_free(&sh);
    irregularity_road_free(&bump);
    irregularity_road_free(&hole);
    modal_free(&md);
    vehicle_free(&v);
}

/* ------------------------------------------------------------------ */
/* A vehicle must stand (docs/model.md section 5)                       */

static ph_status rigid_decompose(double mass, double inertia,
                                 const struct ph_axle *ax, size_t k,
                                 struct ph_modal *md, struct ph_problem *pb)
{
    struct ph_vehicle_limits lim = {200, 64};
    struct ph_vehicle v;
    ph_status st;

    error_problem_init(pb);
    cr_assert_eq(vehicle_rigid_body(mass, inertia, ax, k, &lim, &v, pb), PH_OK,
                 "%s", pb->detail);
    st = engine_validate_decompose(&v, md, pb);
    vehicle_free(&v);
    return st;
}

static const struct ph_warning *
find_warning(const struct ph_warnings *l, enum ph_warning_code code, size_t nth)
{
    for (size_t i = 0; i < l->count; i++)
        if (l->items[i].code == code && nth-- == 0)
            return &l->items[i];
    return NULL;
}

/* The centre of mass ahead of... behind every axle: the front axle (listed
 * first, at +3 m) would carry -W/2 and the rear one 3W/2. */
Test(loads, a_centre_of_mass_behind_every_axle_is_refused)
{
    const struct ph_axle ax[2] = {{3.0, 500, 1e6, 3e6}, {1.0, 500, 1e6, 3e6}};
    struct ph_modal md;
    struct ph_problem pb;

    cr_assert_eq(rigid_decompose(20000, 5e4, ax, 2, &md, &pb), PH_E_INVALID);
    cr_assert_eq(pb.nerrors, 1);
    cr_expect_eq(pb.items[0].field, PH_FIELD_AXLE_POSITION);
    cr_expect_eq(pb.items[0].index[0], 0);
    cr_expect_not_null(strstr(pb.items[0].message, "contact 1 would be -"),
                       "%s", pb.items[0].message);
    cr_expect_not_null(strstr(pb.items[0].message, "cannot stand"));
}

/* docs/model.md section 5: the paper's half-car body on three axles gets
 * 192.5, 172.9 and -3.5 kN; refused at the third axle. */
Test(loads, the_paper_body_on_three_axles_cannot_stand)
{
    const struct ph_axle ax[3] = {{0.3, 300, 4e6, 1.2e7},
                                  {-0.7, 300, 4e6, 1.2e7},
                                  {-9.7, 300, 4e6, 1.2e7}};
    struct ph_modal md;
    struct ph_problem pb;
    double f;

    cr_assert_eq(rigid_decompose(3.6e4, 1.44e5, ax, 3, &md, &pb), PH_E_INVALID);
    cr_expect_eq(pb.items[0].field, PH_FIELD_AXLE_POSITION);
    cr_expect_eq(pb.items[0].index[0], 2);
    cr_assert_not_null(strstr(pb.items[0].message, "contact 3 would be "), "%s",
                       pb.items[0].message);
    f = strtod(strstr(pb.items[0].message, "would be ") + 9, NULL);
    cr_expect_lt(fabs(f + 3.5e3), 0.05e3, "%g", f);
}

/* The centre of mass 5 cm ahead of the front axle: the body pulls the rear
 * axle up by 20000 g 0.05 / 2 = 500 g, its own weight, so the rear tyre's
 * static load is 0 to rounding, a warning; the weight is g e^T M e. */
Test(loads, a_tyre_that_barely_touches_is_a_warning)
{
    const struct ph_axle ax[2] = {{-0.05, 500, 1e6, 3e6},
                                  {-2.05, 500, 1e6, 3e6}};
    struct ph_modal md;
    struct ph_problem pb;
    const struct ph_warning *w;

    cr_assert_eq(rigid_decompose(20000, 5e4, ax, 2, &md, &pb), PH_OK, "%s",
                 pb.detail);
    cr_expect_leq(fx_rel(md.weight, PH_GRAVITY * 21000), 1e-15);
    cr_expect_leq(fabs(md.static_forces[1]), 1e-9 * md.weight);
    w = find_warning(&md.warnings, PH_W_BARELY_TOUCHES, 0);
    cr_assert_not_null(w);
    cr_expect(w->has_contact);
    cr_expect_eq(w->contact, 1);
    cr_expect_eq(w->field, PH_FIELD_AXLE_POSITION);
    cr_expect_eq(w->index[0], 1);
    cr_expect_not_null(strstr(w->message, "contact 2"), "%s", w->message);
    cr_expect_null(find_warning(&md.warnings, PH_W_BARELY_TOUCHES, 1));
    modal_free(&md);
}

/* matrices: gravity DOFs that are not a rigid vertical translation are
 * refused at /vehicle/gravity_dofs (here an axle is left out: S_v e = 0
 * for its contact, and Kbar e != 0); a contact that would pull is refused
 * at its contact position. */
Test(loads, matrices_gravity_dofs_must_be_a_rigid_translation)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_problem pb;

    fx_matrices8(&v);
    error_problem_init(&pb);
    cr_assert_eq(engine_validate_decompose(&v, &md, &pb), PH_OK, "%s",
                 pb.detail);
    /* The static loads sum to the weight for a rigid translation. */
    cr_expect_leq(fx_rel(md.static_forces[0] + md.static_forces[1] +
                             md.static_forces[2] + md.static_forces[3],
                         md.weight),
                  1e-12);
    modal_free(&md);
    v.gravity[7] = 0;
    error_problem_init(&pb);
    cr_assert_eq(engine_validate_decompose(&v, &md, &pb), PH_E_INVALID);
    cr_expect_eq(pb.items[0].field, PH_FIELD_VEHICLE_GRAVITY_DOFS);
    vehicle_free(&v);
}

Test(loads, a_matrices_contact_that_would_pull_is_refused_at_its_position)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_problem pb;

    /* The quarter car's numbers with the body pulled up off the tyre: a
     * gravity load only on the sprung mass cannot make a contact pull, so
     * use a two-contact beam: DOFs [heave, pitch], contacts at +1 and +3
     * m from the centre of mass (l = 2 and 0). */
    cr_assert_eq(vehicle_alloc(&v, 2, 2, true), PH_OK);
    v.M[0] = 1000;
    v.M[3] = 500;
    v.Sv[0] = 1.0; /* contact 0 at +1: z + 1 t */
    v.Sv[1] = 1.0;
    v.Sv[2] = 1.0; /* contact 1 at +3 */
    v.Sv[3] = 3.0;
    v.Kint[0] = 1e6;
    v.Kint[3] = 1e6;
    v.l[0] = 2.0;
    v.l[1] = 0.0;
    v.gravity[0] = 1;
    error_problem_init(&pb);
    cr_assert_eq(engine_validate_decompose(&v, &md, &pb), PH_E_INVALID, "%s",
                 pb.detail);
    cr_expect_eq(pb.items[0].field, PH_FIELD_VEHICLE_CONTACT_POSITION);
    cr_expect_eq(pb.items[0].index[0], 1);
    vehicle_free(&v);
}

/* ------------------------------------------------------------------ */
/* peak_bound, rms, grouping and phases (docs/model.md section 4)        */

static void coefficients(const struct ph_modal *md, const struct ph_road *road,
                         double speed, double tolerance, struct ph_result *r)
{
    struct ph_query q = {0};
    struct ph_problem pb;

    q.speed = speed;
    q.tolerance = tolerance;
    error_problem_init(&pb);
    cr_assert_eq(coefficients_compute(md, road, &q, r, &pb), PH_OK, "%s",
                 pb.detail);
}

/* A steer axle and a tandem whose two axle-hop modes are 0.31 % apart
 * (10.6805 and 10.7133 Hz), so the default tolerance groups them into one
 * harmonic; the steer's hop (10.512 Hz) stays apart. */
static void steer_and_tandem(struct ph_modal *md)
{
    const struct ph_axle ax[3] = {{4.0, 600, 6e5, 2e6},
                                  {-2.0, 1000, 5e5, 4e6},
                                  {-3.3, 1000, 5e5, 4.02e6}};
    struct ph_problem pb;

    cr_assert_eq(rigid_decompose(20000, 1e5, ax, 3, md, &pb), PH_OK, "%s",
                 pb.detail);
}

/* The issue: a long undamped history after the passage reaches
 * peak_bound (within 5 %) and never exceeds it, while the old bound, the
 * sum of the harmonics' amplitudes at t_free, is 24 % below what the
 * rear tandem tyre actually reaches. */
Test(loads, peak_bound_bounds_the_beat_of_close_modes, .timeout = 60)
{
    struct ph_modal md;
    struct ph_road road;
    struct ph_result r;
    struct ph_sim_result s;
    size_t close = SIZE_MAX;

    steer_and_tandem(&md);
    cr_assert_lt((md.frequency_hz[4] - md.frequency_hz[3]) / md.frequency_hz[3],
                 0.004);
    fx_road(&road, PH_SHAPE_COSINE, 0.01, 0.5);
    coefficients(&md, &road, 15.0, 0.01, &r);
    for (size_t h = 0; h < r.nharm; h++)
        if (r.harmonics[h].nmodes == 2)
            close = h;
    cr_assert_neq(close, SIZE_MAX, "the two tandem modes are one harmonic");
    /* 60 s at 50 samples per shortest period: 32140 x 3 numbers. */
    sim(&md, &road, 15.0, 60.0, 50.0 * md.frequency_hz[md.n - 1], false, &s);
    for (size_t p = 0; p < 3; p++) {
        double mx = 0.0, old = 0.0, sq = 0.0;

        for (size_t i = 0; i < s.samples; i++)
            if (s.time[i] > r.reference_time)
                mx = fmax(mx, fabs(s.force[p * s.samples + i]));
        for (size_t h = 0; h < r.nharm; h++) {
            old += r.harmonics[h].coefficients[p];
            sq +=
                r.harmonics[h].coefficients[p] * r.harmonics[h].coefficients[p];
        }
        cr_expect_leq(mx, r.peak_bound[p] * (1 + 1e-9), "contact %zu: %g > %g",
                      p, mx, r.peak_bound[p]);
        cr_expect_geq(mx, 0.95 * r.peak_bound[p], "contact %zu: %g < 0.95 %g",
                      p, mx, r.peak_bound[p]);
        /* With every frequency apart the rms is that of the modes. */
        cr_expect_gt(r.rms[p], 0.0);
        if (p == 2) {
            /* 50326 N reached, the new bound 50998 N, the old 38136 N. */
            cr_expect_lt(old, 0.8 * mx, "old %g, max %g", old, mx);
            cr_expect_lt(fabs(mx - 50326) / 50326, 1e-3, "%g", mx);
            cr_expect_lt(fabs(r.peak_bound[p] - 50998) / 50998, 1e-3, "%g",
                         r.peak_bound[p]);
            /* The groups are the modes here: rms_p^2 = sum |c_jp|^2 / 2,
             * above the harmonics' sqrt(sum C_hp^2 / 2) (the close pair
             * counted as its sum at t_free). */
            cr_expect_gt(r.rms[p], sqrt(sq / 2.0));
        }
    }
    simulate_free(&s);
    coefficients_free(&r);
    irregularity_road_free(&road);
    modal_free(&md);
}

/* A half car with I = m a^2 is two identical quarter cars: its frequencies
 * repeat (2e-15 apart).  With frequency_tolerance 0 they are still one
 * harmonic each, since their split is arbitrary. */
Test(loads, repeated_frequencies_are_one_harmonic_at_tolerance_zero)
{
    const struct ph_axle ax[2] = {{1.5, 2000, 4e6, 1.2e7},
                                  {-1.5, 2000, 4e6, 1.2e7}};
    struct ph_modal md;
    struct ph_problem pb;
    struct ph_road road;
    struct ph_result r;

    cr_assert_eq(rigid_decompose(36000, 81000, ax, 2, &md, &pb), PH_OK);
    cr_assert_neq(md.frequency_hz[0], md.frequency_hz[1]);
    cr_assert_lt(fabs(md.frequency_hz[1] - md.frequency_hz[0]),
                 1e-12 * md.frequency_hz[0]);
    fx_road(&road, PH_SHAPE_COSINE, 0.01, 0.5);
    coefficients(&md, &road, 10.0, 0.0, &r);
    cr_assert_eq(r.nharm, 2);
    cr_expect_eq(r.harmonics[0].nmodes, 2);
    cr_expect_eq(r.harmonics[1].nmodes, 2);
    /* Each harmonic is one group: the bound is the sum of the amplitudes
     * and both (identical) tyres get the same. */
    for (size_t p = 0; p < 2; p++)
        cr_expect_leq(
            fx_rel(r.peak_bound[p], r.harmonics[0].coefficients[p] +
                                        r.harmonics[1].coefficients[p]),
            1e-14);
    cr_expect_leq(fx_rel(r.peak_bound[0], r.peak_bound[1]), 1e-9);
    cr_expect_leq(fx_rel(r.harmonics[1].coefficients[0], 141624), 1e-5, "%g",
                  r.harmonics[1].coefficients[0]);
    coefficients_free(&r);
    irregularity_road_free(&road);
    modal_free(&md);
}

/* gamma = f_1 b / v = 2 puts mode 1 at a zero of the cosine's Phi: its
 * amplitude is rounding noise (3e-11 N beside 130 N), and its phase 0. */
Test(loads, the_phase_of_rounding_noise_is_zero)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct ph_result r;

    fx_quarter_car(&v, 8e6);
    fx_decompose(&v, &md);
    fx_road(&road, PH_SHAPE_COSINE, 0.01, 2.0 * 10.0 / md.frequency_hz[0]);
    coefficients(&md, &road, 10.0, 0.01, &r);
    cr_assert_eq(r.nharm, 2);
    cr_assert_lt(r.harmonics[0].coefficients[0],
                 1e-12 * r.harmonics[1].coefficients[0]);
    cr_expect_eq(r.harmonics[0].phase[0], 0.0);
    cr_expect_neq(r.harmonics[1].phase[0], 0.0);
    coefficients_free(&r);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/* ------------------------------------------------------------------ */
/* Lift-off during the passage (docs/model.md section 5)                */

/* The paper's quarter car over a 2 cm deep, 0.1 m wide cosine at 20 m/s:
 * peak_bound 83 kN is far below the static 392 kN, yet the tyre leaves the
 * road during the passage: the total falls to -85 kN at t = 1.8 ms. */
Test(loads, the_quarter_car_lifts_off_during_a_short_pothole)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct ph_result r;
    const struct ph_warning *w;

    fx_quarter_car(&v, 8e6);
    fx_decompose(&v, &md);
    fx_road(&road, PH_SHAPE_COSINE, 0.02, 0.1);
    coefficients(&md, &road, 20.0, 0.01, &r);
    cr_expect_lt(fabs(r.peak_bound[0] - 83.4e3), 0.5e3, "%g", r.peak_bound[0]);
    cr_expect_lt(r.peak_bound[0], md.static_forces[0]);
    cr_expect_null(find_warning(&r.warnings, PH_W_LIFT_OFF_AFTER, 0));
    w = find_warning(&r.warnings, PH_W_LIFT_OFF_DURING, 0);
    cr_assert_not_null(w);
    cr_expect(w->has_contact);
    cr_expect_eq(w->contact, 0);
    cr_expect(w->has_time);
    cr_expect_lt(fabs(w->value + 85e3), 0.03 * 85e3, "%g", w->value);
    /* 40000 samples a second (200 across 5 ms): the first negative one. */
    cr_expect_lt(fabs(w->time - 1.825e-3), 1e-9, "%.17g", w->time);
    cr_expect_lt(w->time, r.reference_time);
    cr_expect_not_null(strstr(w->message, "contact 1:"), "%s", w->message);
    coefficients_free(&r);
    irregularity_road_free(&road);
    /* A shallow, wide one: no lift-off at all. */
    fx_road(&road, PH_SHAPE_COSINE, 0.005, 1.0);
    coefficients(&md, &road, 20.0, 0.01, &r);
    cr_expect_eq(r.warnings.count, 0);
    coefficients_free(&r);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/* The history agrees: the smallest total load over the same samples. */
Test(loads, the_passage_check_agrees_with_the_history)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct ph_result r;
    struct ph_sim_result s;
    const struct ph_warning *w;
    double mn = INFINITY;

    fx_quarter_car(&v, 8e6);
    fx_decompose(&v, &md);
    fx_road(&road, PH_SHAPE_COSINE, 0.02, 0.1);
    coefficients(&md, &road, 20.0, 0.01, &r);
    w = find_warning(&r.warnings, PH_W_LIFT_OFF_DURING, 0);
    cr_assert_not_null(w);
    sim(&md, &road, 20.0, r.reference_time, 40000.0, false, &s);
    for (size_t i = 0; i < s.samples; i++)
        mn = fmin(mn, md.static_forces[0] + s.force[i]);
    cr_expect_leq(fx_rel(w->value, mn), 1e-12, "%g %g", w->value, mn);
    simulate_free(&s);
    coefficients_free(&r);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/* ------------------------------------------------------------------ */
/* Plausibility warnings                                                */

static void quarter(double ms, double mu, double ks, double kt,
                    struct ph_modal *md)
{
    struct ph_vehicle v;
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(vehicle_quarter_car(ms, mu, ks, kt, &v, &pb), PH_OK);
    error_problem_init(&pb);
    cr_assert_eq(engine_validate_decompose(&v, md, &pb), PH_OK, "%s",
                 pb.detail);
    vehicle_free(&v);
}

/* Masses in tonnes: 64.7 and 451.7 Hz, both above 50 Hz; stiffnesses in
 * kN/m: 0.065 Hz below 0.3 Hz (the other, 0.45 Hz, is not).  One warning
 * per mode, counted from 1. */
Test(loads, implausible_frequencies_are_warned_about)
{
    struct ph_modal md;

    quarter(36, 4, 8e6, 2.4e7, &md);
    cr_assert_eq(md.warnings.count, 2);
    for (size_t j = 0; j < 2; j++) {
        cr_expect_eq(md.warnings.items[j].code, PH_W_FREQUENCY_HIGH);
        cr_expect_eq(md.warnings.items[j].value, md.frequency_hz[j]);
        cr_expect_not_null(strstr(md.warnings.items[j].message, "kg"));
    }
    cr_expect_lt(fabs(md.warnings.items[0].value - 64.74), 0.01, "%g",
                 md.warnings.items[0].value);
    cr_expect_not_null(strstr(md.warnings.items[1].message, "mode 2 "));
    modal_free(&md);
    quarter(36000, 4000, 8e3, 2.4e4, &md);
    cr_assert_eq(md.warnings.count, 1);
    cr_expect_eq(md.warnings.items[0].code, PH_W_FREQUENCY_LOW);
    cr_expect_lt(fabs(md.warnings.items[0].value - 0.0647), 0.001, "%g",
                 md.warnings.items[0].value);
    cr_expect_not_null(strstr(md.warnings.items[0].message, "mode 1 "));
    modal_free(&md);
    /* The paper's quarter car (2.05, 14.3 Hz): none. */
    quarter(36000, 4000, 8e6, 2.4e7, &md);
    cr_expect_eq(md.warnings.count, 0);
    modal_free(&md);
}

/* An axle 25 m behind the centre of mass. */
Test(loads, a_far_axle_is_warned_about)
{
    const struct ph_axle ax[2] = {{1.0, 500, 1e6, 3e6}, {-25.0, 500, 1e6, 3e6}};
    struct ph_vehicle_limits lim = {200, 64};
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_problem pb;
    const struct ph_warning *w;

    error_problem_init(&pb);
    cr_assert_eq(vehicle_rigid_body(20000, 5e5, ax, 2, &lim, &v, &pb), PH_OK);
    cr_expect_eq(v.model, PH_MODEL_RIGID_BODY);
    cr_expect_eq(v.far_axle, 1);
    cr_expect_eq(v.far_axle_distance, 25.0);
    cr_assert_eq(engine_validate_decompose(&v, &md, &pb), PH_OK, "%s",
                 pb.detail);
    w = find_warning(&md.warnings, PH_W_AXLE_DISTANCE, 0);
    cr_assert_not_null(w);
    cr_expect_eq(w->field, PH_FIELD_AXLE_POSITION);
    cr_expect_eq(w->index[0], 1);
    cr_expect_eq(w->value, 25.0);
    cr_expect_not_null(strstr(w->message, "axle 2 "), "%s", w->message);
    modal_free(&md);
    vehicle_free(&v);
}

/* A 0.5 m deep pothole at 70 m/s, on a vehicle in tonnes: the vehicle's
 * warnings first, then the road's, then the speed's (then lift-off), in
 * the coefficients and in a time history alike. */
Test(loads, warnings_come_in_order)
{
    struct ph_modal md;
    struct ph_road road;
    struct ph_result r;
    struct ph_sim_result s;

    quarter(36, 4, 8e6, 2.4e7, &md);
    fx_road(&road, PH_SHAPE_COSINE, 0.5, 1.0);
    coefficients(&md, &road, 70.0, 0.01, &r);
    cr_assert_geq(r.warnings.count, 4);
    cr_expect_eq(r.warnings.items[0].code, PH_W_FREQUENCY_HIGH);
    cr_expect_eq(r.warnings.items[1].code, PH_W_FREQUENCY_HIGH);
    cr_expect_eq(r.warnings.items[2].code, PH_W_DEPTH);
    cr_expect_eq(r.warnings.items[2].field, PH_FIELD_IRREGULARITY_DEPTH);
    cr_expect_eq(r.warnings.items[2].index[0], 0);
    cr_expect_eq(r.warnings.items[2].value, 0.5);
    cr_expect_eq(r.warnings.items[3].code, PH_W_SPEED);
    cr_expect_eq(r.warnings.items[3].field, PH_FIELD_SPEED);
    cr_expect_eq(r.warnings.items[3].value, 70.0);
    cr_expect_not_null(strstr(r.warnings.items[3].message, "m/s"));
    for (size_t i = 4; i < r.warnings.count; i++)
        cr_expect(r.warnings.items[i].code == PH_W_LIFT_OFF_AFTER ||
                  r.warnings.items[i].code == PH_W_LIFT_OFF_DURING);
    cr_expect_eq(r.warnings.dropped, 0);
    sim(&md, &road, 70.0, 0.1, 5000.0, false, &s);
    cr_assert_geq(s.warnings.count, 4);
    cr_expect_eq(s.warnings.items[0].code, PH_W_FREQUENCY_HIGH);
    cr_expect_eq(s.warnings.items[2].code, PH_W_DEPTH);
    cr_expect_eq(s.warnings.items[3].code, PH_W_SPEED);
    simulate_free(&s);
    coefficients_free(&r);
    irregularity_road_free(&road);
    modal_free(&md);
}

/* A profile 40 cm deep at its second sample. */
Test(loads, a_deep_profile_is_warned_about_at_its_sample)
{
    struct ph_modal md;
    struct ph_road road = {0};
    struct ph_problem pb;
    struct ph_result r;
    const struct ph_warning *w;

    quarter(36000, 4000, 8e6, 2.4e7, &md);
    road.count = 1;
    road.items = calloc(1, sizeof(*road.items));
    cr_assert_not_null(road.items);
    road.items[0].shape = PH_SHAPE_PROFILE;
    road.items[0].npoints = 4;
    road.items[0].x = malloc(4 * sizeof(double));
    road.items[0].r = malloc(4 * sizeof(double));
    cr_assert(road.items[0].x && road.items[0].r);
    memcpy(road.items[0].x, (double[]){0, 0.5, 1.0, 1.5}, 4 * sizeof(double));
    memcpy(road.items[0].r, (double[]){0, -0.2, -0.4, 0}, 4 * sizeof(double));
    road.items[0].width = 1.5;
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(&road, &pb), PH_OK, "%s", pb.detail);
    coefficients(&md, &road, 20.0, 0.01, &r);
    w = find_warning(&r.warnings, PH_W_DEPTH, 0);
    cr_assert_not_null(w);
    cr_expect_eq(w->field, PH_FIELD_IRREGULARITY_ELEVATION_AT);
    cr_expect_eq(w->index[0], 0);
    cr_expect_eq(w->index[1], 2);
    cr_expect_eq(w->value, -0.4);
    coefficients_free(&r);
    irregularity_road_free(&road);
    modal_free(&md);
}

/* ------------------------------------------------------------------ */
/* A time history's static and total loads                              */

Test(loads, a_history_reports_static_and_total_loads)
{
    struct ph_modal md;
    struct ph_road road;
    struct ph_sim_result s, t;
    const struct ph_warning *w;
    double mn = INFINITY, sq = 0.0, first = -1.0, st;

    quarter(36000, 4000, 8e6, 2.4e7, &md);
    fx_road(&road, PH_SHAPE_COSINE, 0.02, 0.1);
    sim(&md, &road, 20.0, 0.5, 40000.0, false, &s);
    cr_assert_not_null(s.static_forces);
    cr_assert_not_null(s.min_total_load);
    cr_assert_not_null(s.dynamic_load_coefficient);
    cr_expect(!s.total_loads);
    st = s.static_forces[0];
    cr_expect_eq(st, md.static_forces[0]);
    for (size_t i = 0; i < s.samples; i++) {
        double f = s.force[i];

        mn = fmin(mn, st + f);
        sq += f * f;
        if (st + f < 0 && first < 0)
            first = s.time[i];
    }
    cr_expect_eq(s.min_total_load[0], mn);
    cr_expect_lt(fabs(mn + 85e3), 0.03 * 85e3, "%g", mn);
    cr_expect_leq(fx_rel(s.dynamic_load_coefficient[0],
                         sqrt(sq / (double)s.samples) / st),
                  1e-12);
    cr_expect_gt(s.dynamic_load_coefficient[0], 0.0);
    w = find_warning(&s.warnings, PH_W_LIFT_OFF, 0);
    cr_assert_not_null(w);
    cr_expect_eq(w->contact, 0);
    cr_expect(w->has_time);
    cr_expect_eq(w->time, first);
    cr_expect_eq(w->value, mn);
    cr_expect_not_null(strstr(w->message, "contact 1:"), "%s", w->message);

    /* Total loads: static + dynamic; the peaks stay the dynamic load's. */
    sim(&md, &road, 20.0, 0.5, 40000.0, true, &t);
    cr_expect(t.total_loads);
    for (size_t i = 0; i < s.samples; i++)
        cr_assert_eq(t.force[i], st + s.force[i], "sample %zu", i);
    cr_expect_eq(t.peak_force[0], s.peak_force[0]);
    cr_expect_eq(t.peak_time[0], s.peak_time[0]);
    cr_expect_eq(t.min_total_load[0], mn);
    simulate_free(&s);
    simulate_free(&t);
    irregularity_road_free(&road);
    modal_free(&md);
}

/* matrices without gravity DOFs: no static loads, so none of the three,
 * the forces stay dynamic, and no lift-off is judged. */
Test(loads, without_gravity_dofs_there_are_no_static_loads)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_problem pb;
    struct ph_road road;
    struct ph_sim_result s;
    struct ph_result r;

    fx_matrices8(&v);
    v.gravity = NULL;
    error_problem_init(&pb);
    cr_assert_eq(engine_validate_decompose(&v, &md, &pb), PH_OK, "%s",
                 pb.detail);
    cr_expect_null(md.static_forces);
    cr_expect_eq(md.weight, 0.0);
    fx_road(&road, PH_SHAPE_COSINE, 0.1, 0.1);
    sim(&md, &road, 20.0, 0.5, 2000.0, true, &s);
    cr_expect_null(s.static_forces);
    cr_expect_null(s.min_total_load);
    cr_expect_null(s.dynamic_load_coefficient);
    cr_expect(!s.total_loads);
    cr_expect_null(find_warning(&s.warnings, PH_W_LIFT_OFF, 0));
    coefficients(&md, &road, 20.0, 0.01, &r);
    cr_expect_null(find_warning(&r.warnings, PH_W_LIFT_OFF_DURING, 0));
    cr_expect_null(find_warning(&r.warnings, PH_W_LIFT_OFF_AFTER, 0));
    coefficients_free(&r);
    simulate_free(&s);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/* A damped quarter car: the lift-off after the passage compares the sum of
 * the decaying amplitudes at t_free; during it the same exact history. */
Test(loads, a_damped_vehicle_lifts_off_too)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct ph_result r;
    struct ph_sim_result s;
    const struct ph_warning *w;
    double sum = 0.0, mn = INFINITY;

    fx_damped_quarter_car(&v);
    fx_decompose(&v, &md);
    cr_assert_not_null(md.damped);
    fx_road(&road, PH_SHAPE_COSINE, 0.15, 1.0);
    coefficients(&md, &road, 25.0, 0.01, &r);
    for (size_t h = 0; h < r.nharm; h++)
        sum += r.harmonics[h].coefficients[0];
    cr_expect_leq(fx_rel(r.peak_bound[0], sum), 1e-15);
    w = find_warning(&r.warnings, PH_W_LIFT_OFF_AFTER, 0);
    cr_assert_not_null(w, "%g vs %g", r.peak_bound[0], md.static_forces[0]);
    cr_expect_eq(w->value, r.peak_bound[0]);
    w = find_warning(&r.warnings, PH_W_LIFT_OFF_DURING, 0);
    cr_assert_not_null(w);
    /* The same minimum from a history at 200 samples across 40 ms. */
    sim(&md, &road, 25.0, r.reference_time, 200.0 * 25.0, false, &s);
    for (size_t i = 0; i < s.samples; i++)
        mn = fmin(mn, md.static_forces[0] + s.force[i]);
    cr_expect_leq(fx_rel(w->value, mn), 0.01, "%g %g", w->value, mn);
    simulate_free(&s);
    coefficients_free(&r);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/*
 * The bridge engine (src/engine/bridge.c) on its own: what bridge_validate
 * refuses and completes, and the uncoupled closed form against the classical
 * solution of a constant force crossing a simply supported beam (Fryba),
 * undamped, away from, at and within 1e-9 of the resonance Omega_1 = w_1,
 * where the closed form takes its confluent divided differences.  The
 * time-domain oracle checks the rest (tests/oracle/test_bridge.c).
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "potholed/bridge.h"

static struct ph_bridge valid_bridge(void)
{
    return (struct ph_bridge){.span = 10,
                              .mass_per_length = 1e4,
                              .frequency_hz = 14,
                              .damping_ratio = 0.02,
                              .modes = 5,
                              .start = 2,
                              .after = 0,
                              .sample_rate = 2000,
                              .band = 0.1};
}

static void expect_fault(struct ph_bridge b, enum ph_field field)
{
    struct ph_problem pb;
    struct ph_bridge before = b;

    error_problem_init(&pb);
    cr_assert_eq(bridge_validate(&b, &pb), PH_E_INVALID);
    cr_assert_geq(pb.nerrors, 1);
    cr_assert_eq(pb.items[0].field, field, "field %d, not %d: %s",
                 (int)pb.items[0].field, (int)field, pb.items[0].message);
    cr_assert_eq(memcmp(&b, &before, sizeof(b)), 0, "changed on failure");
}

Test(bridge_engine, validate_refuses_each_bad_member)
{
    struct ph_bridge b;

    b = valid_bridge(), b.span = 0;
    expect_fault(b, PH_FIELD_BRIDGE_SPAN);
    b = valid_bridge(), b.span = NAN;
    expect_fault(b, PH_FIELD_BRIDGE_SPAN);
    b = valid_bridge(), b.mass_per_length = -1;
    expect_fault(b, PH_FIELD_BRIDGE_MASS_PER_LENGTH);
    b = valid_bridge(), b.flexural_rigidity = 1e9;
    expect_fault(b, PH_FIELD_BRIDGE_FLEXURAL_RIGIDITY); /* both */
    b = valid_bridge(), b.frequency_hz = 0;
    expect_fault(b, PH_FIELD_BRIDGE); /* neither */
    b = valid_bridge(), b.frequency_hz = -3;
    expect_fault(b, PH_FIELD_BRIDGE_FREQUENCY_HZ);
    b = valid_bridge(), b.damping_ratio = 1;
    expect_fault(b, PH_FIELD_BRIDGE_DAMPING_RATIO);
    b = valid_bridge(), b.damping_ratio = -0.01;
    expect_fault(b, PH_FIELD_BRIDGE_DAMPING_RATIO);
    b = valid_bridge(), b.modes = 0;
    expect_fault(b, PH_FIELD_BRIDGE_MODES);
    b = valid_bridge(), b.modes = PH_BRIDGE_MAX_MODES + 1;
    expect_fault(b, PH_FIELD_BRIDGE_MODES);
    b = valid_bridge(), b.after = -1;
    expect_fault(b, PH_FIELD_BRIDGE_AFTER);
    b = valid_bridge(), b.sample_rate = 0;
    expect_fault(b, PH_FIELD_BRIDGE_SAMPLE_RATE);
    b = valid_bridge(), b.band = 1;
    expect_fault(b, PH_FIELD_BRIDGE_BAND);
    b = valid_bridge(), b.start = INFINITY;
    expect_fault(b, PH_FIELD_BRIDGE_START);
}

Test(bridge_engine, validate_completes_frequency_and_rigidity)
{
    struct ph_problem pb;
    struct ph_bridge b = valid_bridge(), c = valid_bridge();

    error_problem_init(&pb);
    cr_assert_eq(bridge_validate(&b, &pb), PH_OK, "%s", pb.detail);
    /* w_1 = (pi / L)^2 sqrt(EI / mu) */
    cr_assert_float_eq(b.flexural_rigidity,
                       1e4 * pow(2 * M_PI * 14 * 100 / (M_PI * M_PI), 2),
                       1e-6 * b.flexural_rigidity);
    c.frequency_hz = 0;
    c.flexural_rigidity = b.flexural_rigidity;
    cr_assert_eq(bridge_validate(&c, &pb), PH_OK, "%s", pb.detail);
    cr_assert_float_eq(c.frequency_hz, 14.0, 1e-12);
}

/*
 * The midspan deflection under a constant force P entering an undamped
 * simply supported beam at t = 0 at speed v, from rest (Fryba's moving
 * force), in N modes, while it is on the span:
 *
 *   q_n(t) = (2 P / (mu L w_n^2)) (sin W t - a sin w_n t) / (1 - a^2),
 *   W = n pi v / L, a = W / w_n,
 *
 * and at a = 1, (P / (mu L w_n^2)) (sin w t - w t cos w t).  Near a = 1 the
 * numerator is written without cancellation: with d = W - w,
 *
 *   sin W t - a sin w t = 2 cos(w t + d t / 2) sin(d t / 2) - (d / w) sin w t,
 *   1 - a^2 = -(d / w)(1 + a),
 *
 * from the same W and w the engine forms.
 */
static double moving_force(double P, const struct ph_bridge *b, double v,
                           double t)
{
    double y = 0.0, muL = b->mass_per_length * b->span;

    for (size_t n = 1; n <= b->modes; n += 2) {
        double w = 2.0 * M_PI * b->frequency_hz * (double)(n * n);
        double W = (double)n * M_PI * v / b->span, d = W - w, a = W / w;
        double s = (n / 2) % 2 == 0 ? 1.0 : -1.0, q;

        if (d == 0.0)
            q = P / (muL * w * w) * (sin(w * t) - w * t * cos(w * t));
        else
            q = 2.0 * P / (muL * w * w) *
                (2.0 * cos(w * t + 0.5 * d * t) * sin(0.5 * d * t) -
                 d / w * sin(w * t)) /
                (-(d / w) * (1.0 + a));
        y += s * q;
    }
    return y;
}

/* The crossing of a quarter car (one contact, its weight P) on a road whose
 * only irregularity lies past the crossing: the uncoupled history is the
 * moving force's; the largest error over the samples on the span, relative
 * to the largest deflection. */
static double moving_force_error(double v)
{
    struct ph_vehicle veh;
    struct ph_modal md;
    struct ph_road road = {0};
    struct ph_problem pb;
    struct ph_bridge b = valid_bridge();
    struct ph_bridge_result r;
    double P, err = 0.0, big = 0.0;

    fx_quarter_car(&veh, 8e6);
    fx_decompose(&veh, &md);
    P = md.static_forces[0];
    cr_assert_float_eq(P, 40000 * PH_GRAVITY, 1e-6 * P);
    road.count = 1;
    road.items = calloc(1, sizeof(*road.items));
    cr_assert_not_null(road.items);
    road.items[0] = fx_shaped(PH_SHAPE_COSINE, 0.01, 1.0, 1e4);
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(&road, &pb), PH_OK);
    b.damping_ratio = 0;
    b.start = 0;
    b.modes = 7;
    b.sample_rate = 5000;
    cr_assert_eq(bridge_validate(&b, &pb), PH_OK, "%s", pb.detail);
    cr_assert_eq(
        bridge_run(&md, &road, &b, v, PH_BRIDGE_UNCOUPLED, true, 0, &r, &pb),
        PH_OK, "%s", pb.detail);
    cr_assert_float_eq(r.t_start, 0.0, 0.0);
    for (size_t i = 0; i < r.samples; i++) {
        double t = r.time[i];

        if (t * v > b.span)
            break;
        err = fmax(err, fabs(r.resp[0].midspan[i] - moving_force(P, &b, v, t)));
        big = fmax(big, fabs(r.resp[0].midspan[i]));
    }
    cr_assert_gt(big, 0.0);
    /* The dynamic vehicle stays at rest: the irregularity is never reached,
     * and the smooth road is the same crossing. */
    cr_assert_float_eq(r.resp[0].smooth_midspan_deflection,
                       r.resp[0].midspan_deflection,
                       1e-12 * r.resp[0].midspan_deflection);
    bridge_free(&r);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&veh);
    cr_log_info("moving force at %.12g m/s: relative error %.3g", v, err / big);
    return err / big;
}

Test(bridge_engine, uncoupled_is_the_moving_force_away_from_resonance)
{
    double e = moving_force_error(20.0);

    cr_assert_lt(e, 1e-12, "relative error %.3g", e);
}

Test(bridge_engine, uncoupled_is_the_moving_force_at_and_near_resonance)
{
    /* Omega_1 = w_1: v = 2 f_1 L = 280 m/s (a thought experiment: the
     * formula's confluent case), then within 1e-9 of it either side. */
    double vres = 2.0 * 14.0 * 10.0;
    double e0 = moving_force_error(vres),
           e1 = moving_force_error(vres * (1 + 1e-9)),
           e2 = moving_force_error(vres * (1 - 1e-9));

    cr_assert_lt(e0, 1e-12, "at resonance: relative error %.3g", e0);
    cr_assert_lt(e1, 1e-12, "1e-9 above: relative error %.3g", e1);
    cr_assert_lt(e2, 1e-12, "1e-9 below: relative error %.3g", e2);
}

Test(bridge_engine, a_vehicle_without_static_loads_is_refused)
{
    struct ph_modal md = {0};
    struct ph_road road = {0};
    struct ph_problem pb;
    struct ph_bridge b = valid_bridge();
    struct ph_bridge_result r;

    md.m = 1;
    md.l_max = 0;
    error_problem_init(&pb);
    cr_assert_eq(bridge_validate(&b, &pb), PH_OK);
    cr_assert_eq(
        bridge_run(&md, &road, &b, 20, PH_BRIDGE_BOTH, false, 0, &r, &pb),
        PH_E_INVALID);
    cr_assert_eq(pb.items[0].field, PH_FIELD_VEHICLE_GRAVITY_DOFS);
}

/*
 * Without a history the uncoupled peak is found by blocks of samples, most
 * crossed in one step and bounded (bridge.c, uncoupled_peak): the same
 * sample, at the same time, as walking every sample (to 1e-11: the sums
 * of other steps round differently), over 60 speeds, for a
 * pothole before the span and a bump on the deck, the vehicle damped.
 */
Test(bridge_engine, the_peak_by_blocks_is_the_peak_of_every_sample)
{
    struct ph_vehicle veh;
    struct ph_modal md;
    struct ph_road road = {0};
    struct ph_problem pb;
    size_t refined = 0;

    fx_damped_half_car(&veh);
    fx_decompose(&veh, &md);
    road.count = 1;
    road.items = calloc(1, sizeof(*road.items));
    cr_assert_not_null(road.items);
    road.items[0] = fx_shaped(PH_SHAPE_COSINE, 0.02, 0.6, 0.0);
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(&road, &pb), PH_OK);
    for (int geometry = 0; geometry < 2; geometry++)
        for (int k = 0; k < 60; k++) {
            struct ph_bridge b = valid_bridge();
            struct ph_bridge_result all, blocks;
            double v = 5.0 + 0.6 * k;

            b.start = geometry == 0 ? 2.0 : -4.0;
            cr_assert_eq(bridge_validate(&b, &pb), PH_OK);
            cr_assert_eq(bridge_run(&md, &road, &b, v, PH_BRIDGE_UNCOUPLED,
                                    true, 0, &all, &pb),
                         PH_OK, "%s", pb.detail);
            cr_assert_eq(bridge_run(&md, &road, &b, v, PH_BRIDGE_UNCOUPLED,
                                    false, 0, &blocks, &pb),
                         PH_OK, "%s", pb.detail);
            cr_assert_float_eq(blocks.resp[0].midspan_deflection,
                               all.resp[0].midspan_deflection,
                               1e-11 * all.resp[0].midspan_deflection,
                               "%g m/s: %.17g, not %.17g", v,
                               blocks.resp[0].midspan_deflection,
                               all.resp[0].midspan_deflection);
            cr_assert_float_eq(blocks.resp[0].peak_time, all.resp[0].peak_time,
                               1e-12, "%g m/s: at %.17g s, not %.17g", v,
                               blocks.resp[0].peak_time, all.resp[0].peak_time);
            cr_assert_float_eq(blocks.resp[0].smooth_midspan_deflection,
                               all.resp[0].smooth_midspan_deflection,
                               1e-11 * all.resp[0].smooth_midspan_deflection);
            refined += blocks.resp[0].midspan_deflection ==
                       all.resp[0].midspan_deflection;
            bridge_free(&all);
            bridge_free(&blocks);
        }
    cr_log_info("the blocks' peak is bit for bit the walk's in %zu of 120",
                refined);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&veh);
}

/*
 * test_bridge: bridges (MATH.md section 8) against the independent
 * time-domain oracle of tests/oracle/bridge_oracle.c (RK4 on the vehicle's
 * physical co-ordinates and the beam's modal equations, every event on a
 * step boundary, Richardson extrapolation).
 *
 *   - The oracle itself: MATH.md section 8's table (the paper's half car
 *     with dampers, a cosine pothole, four spans), every printed value to
 *     its printed digits, and its convergence (a run at a quarter of the
 *     step).
 *   - The engine (bridge_run) against the oracle, on the same samples:
 *     peaks, static peaks and increments of the road and of the smooth
 *     road, and the largest difference of the histories relative to their
 *     peak, 1e-8 uncoupled (a closed form against an oracle at 1e-12) and
 *     1e-6 coupled (the engine's adaptive rk8pd at PH_BRIDGE_RTOL 1e-11 has
 *     that to spare over a crossing of thousands of steps); the quasi-static
 *     history, a formula on both sides, to 1e-12.  Cases: a damped half car
 *     before a resonant 10 m span; an undamped quarter car over a bump on
 *     the deck (start < 0); a tridem truck on a piecewise-linear profile
 *     with free vibration after; a damped quarter car on a span given by its
 *     flexural rigidity.
 *   - The table through the engine: DI within 1e-6 of the oracle and to its
 *     printed digits, both interactions, every row.
 *   - VBI-2D's verification case (V01_Analytical_Verification_Examples.m,
 *     DanielCanteroNTNU/VBI-2D): a 1-DOF sprung mass on a spring riding a
 *     25 m undamped beam, coupled, smooth road; its midspan peak 0.41855 mm
 *     (100 modes, Newmark, g = 9.81) to 0.1 %.
 */
#include <criterion/criterion.h>
#include <criterion/logging.h>
#include <criterion/parameterized.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../oracle/bridge_oracle.h"
#include "fixtures.h"
#include "potholed/bridge.h"
#include "potholed/engine.h"
#include "potholed/irregularity.h"
#include "potholed/vehicle.h"

/* ---- vehicles ------------------------------------------------------------ */

/* The oracle's view of a vehicle: K and C assembled by fixtures.c, not by
 * the engine.  Owns K and C (free_oracle_vehicle). */
static struct oracle_vehicle oracle_view(const struct ph_vehicle *v)
{
    struct oracle_vehicle o = {0};

    o.n = v->n;
    o.m = v->m;
    o.M = v->M;
    o.K = fx_supported(v, false);
    o.Sv = v->Sv;
    o.Kint = v->Kint;
    o.l = v->l;
    if (vehicle_is_damped(v)) {
        o.C = fx_supported(v, true);
        o.Cint = v->Cint;
    }
    return o;
}

static void free_oracle_vehicle(struct oracle_vehicle *o)
{
    free((double *)o->K);
    free((double *)o->C);
}

/* MATH.md section 8's vehicle: the paper's half car with c_s = 2e4 and
 * c_t = 1e3 N s/m on each axle. */
static void table_half_car(struct ph_vehicle *v)
{
    const struct ph_axle ax[2] = {{1.5, 2000, 4e6, 1.2e7},
                                  {-1.5, 2000, 4e6, 1.2e7}};
    const struct ph_axle_damping dm[2] = {{2e4, 1e3}, {2e4, 1e3}};
    struct ph_vehicle_limits lim = {200, 64};
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(
        vehicle_rigid_body_damped(36000, 144000, ax, dm, 2, &lim, v, &pb),
        PH_OK, "%s", pb.detail);
}

/* ---- MATH.md section 8's table ------------------------------------------- */

struct table_row {
    double span, f1, mu;
    /* The printed values: DI uncoupled, coupled, smooth road uncoupled. */
    double di_unc, di_cou, di_smooth;
};

static const struct table_row TABLE[4] = {
    {10, 14, 1e4, 1.742, 1.062, 0.047},
    {10, 8, 1e4, 0.108, 0.090, 0.086},
    {15, 14, 2e4, 1.469, 1.089, 0.018},
    {25, 4, 1.2e4, 0.054, 0.061, 0.023},
};

static struct oracle_bridge table_bridge(const struct table_row *r)
{
    struct oracle_bridge b = {0};

    b.span = r->span;
    b.mass_per_length = r->mu;
    b.frequency_hz = r->f1;
    b.damping_ratio = 0.02;
    b.modes = 5;
    b.start = 2.0;
    b.after = 0.0;
    b.sample_rate = 2000.0;
    return b;
}

static const struct oracle_irregularity TABLE_POTHOLE = {
    ORACLE_COSINE, 0.02, 0.6, 0.0, 0, NULL, NULL};

/* The printed value, to its printed digits (`digits` after the point). */
static void assert_printed(double value, double printed, int digits,
                           const char *what, size_t row)
{
    double scale = pow(10.0, digits);

    cr_expect_eq(lround(value * scale), lround(printed * scale),
                 "row %zu %s: %.6f does not print as %.*f", row + 1, what,
                 value, digits, printed);
}

Test(bridge, oracle_reproduces_the_table, .timeout = 120)
{
    struct ph_vehicle v;
    struct oracle_vehicle ov;

    table_half_car(&v);
    ov = oracle_view(&v);
    for (size_t r = 0; r < 4; r++) {
        struct oracle_bridge b = table_bridge(&TABLE[r]);
        struct oracle_bridge_result unc, cou;

        cr_assert_eq(oracle_bridge_run(&ov, v.gravity, &TABLE_POTHOLE, 1, &b,
                                       20.0, ORACLE_UNCOUPLED, 0.0, &unc),
                     0);
        cr_assert_eq(oracle_bridge_run(&ov, v.gravity, &TABLE_POTHOLE, 1, &b,
                                       20.0, ORACLE_COUPLED, 0.0, &cou),
                     0);
        cr_log_info("table row %zu: DI uncoupled %.6f coupled %.6f, smooth "
                    "road uncoupled %.6f coupled %.6f",
                    r + 1, unc.dynamic_increment, cou.dynamic_increment,
                    unc.smooth_dynamic_increment, cou.smooth_dynamic_increment);
        assert_printed(unc.dynamic_increment, TABLE[r].di_unc, 3, "uncoupled",
                       r);
        assert_printed(cou.dynamic_increment, TABLE[r].di_cou, 3, "coupled", r);
        assert_printed(unc.smooth_dynamic_increment, TABLE[r].di_smooth, 3,
                       "smooth road", r);
        /* Both interactions share the quasi-static deflection. */
        cr_expect_eq(unc.static_midspan_deflection,
                     cou.static_midspan_deflection);
        if (r == 0) {
            /* The text beside the table: 0.0475 and 0.0132, and 1.06171
             * with the convective term of the tyre damper's input. */
            assert_printed(unc.smooth_dynamic_increment, 0.0475, 4,
                           "smooth road uncoupled", r);
            assert_printed(cou.smooth_dynamic_increment, 0.0132, 4,
                           "smooth road coupled", r);
            assert_printed(cou.dynamic_increment, 1.06171, 5, "coupled", r);
        }
        oracle_bridge_free(&unc);
        oracle_bridge_free(&cou);
    }
    free_oracle_vehicle(&ov);
    vehicle_free(&v);
}

/*
 * The oracle's accuracy: the default step against a quarter of it, every
 * sample of both crossings, relative to the peak.  1e-9 is the accuracy
 * the engine is held to below (1e-8 uncoupled) with a factor 10 to spare.
 */
Test(bridge, oracle_converges, .timeout = 120)
{
    struct ph_vehicle v;
    struct oracle_vehicle ov;
    struct oracle_bridge b = table_bridge(&TABLE[0]);
    /* The default step of row 1: 1/50 of the fifth mode's period. */
    double h = 1.0 / (25.0 * 14.0) / 50.0;

    table_half_car(&v);
    ov = oracle_view(&v);
    for (int w = 0; w < 2; w++) {
        enum oracle_interaction which = w ? ORACLE_COUPLED : ORACLE_UNCOUPLED;
        struct oracle_bridge_result a, c;
        double diff = 0.0, sdiff = 0.0;

        cr_assert_eq(oracle_bridge_run(&ov, v.gravity, &TABLE_POTHOLE, 1, &b,
                                       20.0, which, 0.0, &a),
                     0);
        cr_assert_eq(oracle_bridge_run(&ov, v.gravity, &TABLE_POTHOLE, 1, &b,
                                       20.0, which, h / 4.0, &c),
                     0);
        cr_assert_eq(a.samples, c.samples);
        cr_assert_gt(c.steps, 3 * a.steps);
        for (size_t i = 0; i < a.samples; i++) {
            diff = fmax(diff, fabs(a.midspan[i] - c.midspan[i]));
            sdiff =
                fmax(sdiff, fabs(a.smooth_midspan[i] - c.smooth_midspan[i]));
        }
        cr_log_info("oracle %s: default step vs a quarter of it, %.2e and "
                    "%.2e of the peak",
                    w ? "coupled" : "uncoupled", diff / c.midspan_deflection,
                    sdiff / c.smooth_midspan_deflection);
        cr_expect_lt(diff, 1e-9 * c.midspan_deflection);
        cr_expect_lt(sdiff, 1e-9 * c.smooth_midspan_deflection);
        oracle_bridge_free(&a);
        oracle_bridge_free(&c);
    }
    free_oracle_vehicle(&ov);
    vehicle_free(&v);
}

/* ---- the engine against the oracle --------------------------------------- */

enum road_kind { POTHOLE, BUMP, PROFILE, SEQUENCE };

static const double PX[] = {0.0, 0.2, 0.5, 0.8, 1.1, 1.4};
static const double PR[] = {0.0, -0.01, -0.025, -0.02, -0.008, 0.0};
#define NP (sizeof(PX) / sizeof(PX[0]))

/* A validated road and its oracle twins (borrowing its arrays, orc[2]);
 * the count of items. */
static size_t build_road(enum road_kind k, struct ph_road *road,
                         struct oracle_irregularity *orc)
{
    struct ph_problem pb;
    struct ph_irregularity *it;

    memset(road, 0, sizeof(*road));
    road->count = k == SEQUENCE ? 2 : 1;
    road->items = calloc(road->count, sizeof(*road->items));
    cr_assert_not_null(road->items);
    it = &road->items[0];
    switch (k) {
    case SEQUENCE:
        /* A pothole before the span, then a bump 6 m on, on the deck. */
        road->items[0] = fx_shaped(PH_SHAPE_COSINE, 0.02, 0.6, 0.0);
        road->items[1] = fx_shaped(PH_SHAPE_HALF_SINE, -0.015, 0.4, 6.0);
        break;
    case POTHOLE:
        *it = fx_shaped(PH_SHAPE_COSINE, 0.02, 0.6, 0.0);
        break;
    case BUMP:
        *it = fx_shaped(PH_SHAPE_HALF_SINE, -0.03, 0.5, 0.0);
        break;
    case PROFILE:
        it->shape = PH_SHAPE_PROFILE;
        it->npoints = NP;
        it->x = malloc(sizeof(PX));
        it->r = malloc(sizeof(PR));
        cr_assert(it->x && it->r);
        memcpy(it->x, PX, sizeof(PX));
        memcpy(it->r, PR, sizeof(PR));
        break;
    }
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(road, &pb), PH_OK, "%s", pb.detail);
    for (size_t i = 0; i < road->count; i++) {
        it = &road->items[i];
        memset(&orc[i], 0, sizeof(orc[i]));
        orc[i].shape = it->shape == PH_SHAPE_COSINE      ? ORACLE_COSINE
                       : it->shape == PH_SHAPE_HALF_SINE ? ORACLE_HALF_SINE
                                                         : ORACLE_PROFILE;
        orc[i].depth = it->depth;
        orc[i].width = it->width;
        orc[i].offset = it->offset;
        orc[i].npoints = it->npoints;
        orc[i].x = it->x;
        orc[i].r = it->r;
    }
    return road->count;
}

/* The oracle's bridge for an engine bridge as the request gives it. */
static struct oracle_bridge oracle_bridge_of(const struct ph_bridge *b)
{
    struct oracle_bridge o = {0};

    o.span = b->span;
    o.mass_per_length = b->mass_per_length;
    o.frequency_hz = b->frequency_hz;
    o.flexural_rigidity = b->flexural_rigidity;
    o.damping_ratio = b->damping_ratio;
    o.modes = b->modes;
    o.start = b->start;
    o.after = b->after;
    o.sample_rate = b->sample_rate;
    return o;
}

static struct ph_bridge engine_bridge(double span, double mu, double f1,
                                      double EI, double zeta, size_t modes,
                                      double start, double after, double fs)
{
    struct ph_bridge b = {0};

    b.span = span;
    b.mass_per_length = mu;
    b.frequency_hz = f1;
    b.flexural_rigidity = EI;
    b.damping_ratio = zeta;
    b.modes = modes;
    b.start = start;
    b.after = after;
    b.sample_rate = fs;
    b.band = PH_BRIDGE_DEFAULT_BAND;
    return b;
}

/* Largest |a - b| over n samples relative to the largest |b|. */
static double history_error(const double *a, const double *b, size_t n)
{
    double d = 0.0, peak = 0.0;

    for (size_t i = 0; i < n; i++) {
        d = fmax(d, fabs(a[i] - b[i]));
        peak = fmax(peak, fabs(b[i]));
    }
    return d / peak;
}

static void expect_response(const char *name, const char *which,
                            const struct ph_bridge_response *e,
                            const struct oracle_bridge_result *o, double tol,
                            double fs)
{
    double err[6] = {
        fx_rel(e->midspan_deflection, o->midspan_deflection),
        fx_rel(e->static_midspan_deflection, o->static_midspan_deflection),
        fx_rel(e->dynamic_increment, o->dynamic_increment),
        fx_rel(e->smooth_midspan_deflection, o->smooth_midspan_deflection),
        fx_rel(e->smooth_dynamic_increment, o->smooth_dynamic_increment),
        history_error(e->midspan, o->midspan, o->samples)};

    cr_log_info("%s, %s: DI %.9f (oracle %.9f), smooth %.9f (%.9f); "
                "relative errors: peak %.1e static %.1e DI %.1e smooth peak "
                "%.1e smooth DI %.1e history %.1e",
                name, which, e->dynamic_increment, o->dynamic_increment,
                e->smooth_dynamic_increment, o->smooth_dynamic_increment,
                err[0], err[1], err[2], err[3], err[4], err[5]);
    cr_expect_lt(err[0], tol, "%s %s: midspan_deflection %.12e vs %.12e", name,
                 which, e->midspan_deflection, o->midspan_deflection);
    cr_expect_lt(err[1], tol, "%s %s: static_midspan_deflection", name, which);
    cr_expect_lt(err[2], tol, "%s %s: dynamic_increment %.12f vs %.12f", name,
                 which, e->dynamic_increment, o->dynamic_increment);
    cr_expect_lt(err[3], tol, "%s %s: smooth_midspan_deflection", name, which);
    cr_expect_lt(err[4], tol, "%s %s: smooth_dynamic_increment %.12f vs %.12f",
                 name, which, e->smooth_dynamic_increment,
                 o->smooth_dynamic_increment);
    cr_expect_lt(err[5], tol, "%s %s: midspan history", name, which);
    /* The same sample holds the peak, unless two are within rounding. */
    cr_expect_leq(fabs(e->peak_time - o->peak_time), 1.0 / fs + 1e-12,
                  "%s %s: peak at %.6f s, oracle %.6f s", name, which,
                  e->peak_time, o->peak_time);
}

/*
 * Runs one crossing through the engine (both interactions, histories) and
 * the oracle, and compares them.  The road is omitted (nirr = 0) only by
 * the VBI-2D test, which does not come here.
 */
static void compare(const char *name, struct ph_vehicle *v, enum road_kind rk,
                    struct ph_bridge b, double speed)
{
    struct ph_modal md;
    struct ph_road road;
    struct oracle_irregularity orc[2];
    struct oracle_vehicle ov;
    struct oracle_bridge ob = oracle_bridge_of(&b);
    struct oracle_bridge_result ou, oc;
    struct ph_bridge_result er, eb;
    struct ph_problem pb;
    size_t nirr;

    fx_decompose(v, &md);
    cr_assert_not_null(md.static_forces);
    nirr = build_road(rk, &road, orc);
    error_problem_init(&pb);
    cr_assert_eq(bridge_validate(&b, &pb), PH_OK, "%s", pb.detail);
    memset(&er, 0, sizeof(er));
    cr_assert_eq(
        bridge_run(&md, &road, &b, speed, PH_BRIDGE_BOTH, true, 0, &er, &pb),
        PH_OK, "%s", pb.detail);
    ov = oracle_view(v);
    cr_assert_eq(oracle_bridge_run(&ov, v->gravity, orc, nirr, &ob, speed,
                                   ORACLE_UNCOUPLED, 0.0, &ou),
                 0);
    cr_assert_eq(oracle_bridge_run(&ov, v->gravity, orc, nirr, &ob, speed,
                                   ORACLE_COUPLED, 0.0, &oc),
                 0);

    cr_assert(er.has[0] && er.has[1]);
    cr_assert_eq(er.samples, ou.samples, "%s: %zu samples, oracle %zu", name,
                 er.samples, ou.samples);
    cr_expect_leq(fabs(er.t_start - ou.t_start), 1e-12);
    cr_expect_leq(fabs(er.t_end - ou.t_end), 1e-12);
    cr_assert_not_null(er.time);
    cr_assert_not_null(er.quasi_static);
    cr_assert_not_null(er.resp[0].midspan);
    cr_assert_not_null(er.resp[1].midspan);
    cr_expect_lt(history_error(er.time, ou.time, ou.samples), 1e-12);
    cr_expect_lt(history_error(er.quasi_static, ou.quasi_static, ou.samples),
                 1e-12, "%s: quasi-static history", name);
    cr_log_info("%s: %zu samples, %zu coupled steps (engine), %zu RK4 steps "
                "(oracle, coupled)",
                name, er.samples, er.resp[1].steps, oc.steps);
    expect_response(name, "uncoupled", &er.resp[0], &ou, 1e-8, b.sample_rate);
    expect_response(name, "coupled", &er.resp[1], &oc, 1e-6, b.sample_rate);
    /* Without the history, the uncoupled peaks come by blocks of samples:
     * the same against the oracle. */
    memset(&eb, 0, sizeof(eb));
    cr_assert_eq(bridge_run(&md, &road, &b, speed, PH_BRIDGE_UNCOUPLED, false,
                            0, &eb, &pb),
                 PH_OK, "%s", pb.detail);
    cr_expect_lt(fx_rel(eb.resp[0].midspan_deflection, ou.midspan_deflection),
                 1e-8, "%s: the peak by blocks", name);
    cr_expect_lt(fx_rel(eb.resp[0].dynamic_increment, ou.dynamic_increment),
                 1e-8, "%s: DI by blocks", name);
    cr_expect_lt(fx_rel(eb.resp[0].smooth_midspan_deflection,
                        ou.smooth_midspan_deflection),
                 1e-8, "%s: the smooth road's peak by blocks", name);
    cr_expect_eq(eb.resp[0].peak_time, er.resp[0].peak_time,
                 "%s: the peak by blocks at %.9g s, not %.9g", name,
                 eb.resp[0].peak_time, er.resp[0].peak_time);
    bridge_free(&eb);
    /* The interactions differ on these cases (the vehicle is heavy). */
    cr_expect_gt(
        fabs(er.resp[0].dynamic_increment - er.resp[1].dynamic_increment), 1e-4,
        "%s: coupled and uncoupled agree suspiciously", name);

    bridge_free(&er);
    oracle_bridge_free(&ou);
    oracle_bridge_free(&oc);
    free_oracle_vehicle(&ov);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(v);
}

/* Axle hop at about 14 Hz meets the 14 Hz span (row 1 of the table, with
 * fixtures.c's unequal dampers). */
Test(bridge, damped_half_car_before_a_resonant_span, .timeout = 120)
{
    struct ph_vehicle v;

    fx_damped_half_car(&v);
    compare("damped half car, 10 m at 14 Hz", &v, POTHOLE,
            engine_bridge(10, 1e4, 14, 0, 0.02, 5, 2.0, 0.0, 2000), 20.0);
}

/* The bump lies 4 m into the span: t_start = -4 / 15 s. */
Test(bridge, undamped_quarter_car_bump_on_the_deck, .timeout = 120)
{
    struct ph_vehicle v;

    fx_quarter_car(&v, 8e6);
    compare("quarter car, bump on a 12 m deck", &v, BUMP,
            engine_bridge(12, 8e3, 6, 0, 0.02, 5, -4.0, 0.0, 2000), 15.0);
}

/* Three axles (statically indeterminate) over a profile, and 0.3 s of
 * free vibration of the span after the last axle leaves. */
Test(bridge, tridem_truck_on_a_profile, .timeout = 120)
{
    struct ph_vehicle v;

    fx_tridem(&v);
    compare("tridem on a profile, 20 m at 5 Hz", &v, PROFILE,
            engine_bridge(20, 1.5e4, 5, 0, 0.03, 6, 3.0, 0.3, 2000), 18.0);
}

/* EI = 2e10 N m^2 on 16 m at 1.2e4 kg/m: f_1 = 5.03 Hz. */
Test(bridge, span_given_by_flexural_rigidity, .timeout = 120)
{
    struct ph_vehicle v;

    fx_damped_quarter_car(&v);
    compare("damped quarter car, 16 m by EI", &v, POTHOLE,
            engine_bridge(16, 1.2e4, 0, 2e10, 0.01, 4, 1.0, 0.5, 1500), 12.0);
}

/* A pothole before the span and a bump on the deck, the damped half car:
 * the road's input meets contacts on the span, both shapes. */
Test(bridge, damped_half_car_over_a_sequence, .timeout = 120)
{
    struct ph_vehicle v;

    fx_damped_half_car(&v);
    compare("damped half car, pothole then a bump on the deck", &v, SEQUENCE,
            engine_bridge(10, 1e4, 14, 0, 0.02, 5, 2.0, 0.2, 2000), 16.0);
}

/* bridge_validate fills the frequency from EI as MATH.md says. */
Test(bridge, validate_fills_the_frequency)
{
    struct ph_bridge b =
        engine_bridge(16, 1.2e4, 0, 2e10, 0.01, 4, 1.0, 0, 1500);
    struct ph_problem pb;
    double w1 = (M_PI / 16.0) * (M_PI / 16.0) * sqrt(2e10 / 1.2e4);

    error_problem_init(&pb);
    cr_assert_eq(bridge_validate(&b, &pb), PH_OK, "%s", pb.detail);
    cr_expect_lt(fx_rel(b.frequency_hz, w1 / (2.0 * M_PI)), 1e-14);
    cr_expect_eq(b.flexural_rigidity, 2e10);
}

/* ---- the table through the engine ---------------------------------------- */

Test(bridge, engine_reproduces_the_table, .timeout = 120)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct oracle_irregularity orc;
    struct oracle_vehicle ov;

    table_half_car(&v);
    fx_decompose(&v, &md);
    build_road(POTHOLE, &road, &orc);
    ov = oracle_view(&v);
    for (size_t r = 0; r < 4; r++) {
        struct ph_bridge b =
            engine_bridge(TABLE[r].span, TABLE[r].mu, TABLE[r].f1, 0, 0.02, 5,
                          2.0, 0.0, 2000);
        struct oracle_bridge ob = table_bridge(&TABLE[r]);
        struct oracle_bridge_result ou, oc;
        struct ph_bridge_result er;
        struct ph_problem pb;

        error_problem_init(&pb);
        cr_assert_eq(bridge_validate(&b, &pb), PH_OK, "%s", pb.detail);
        memset(&er, 0, sizeof(er));
        cr_assert_eq(bridge_run(&md, &road, &b, 20.0, PH_BRIDGE_BOTH, false, 0,
                                &er, &pb),
                     PH_OK, "%s", pb.detail);
        cr_assert_eq(oracle_bridge_run(&ov, v.gravity, &orc, 1, &ob, 20.0,
                                       ORACLE_UNCOUPLED, 0.0, &ou),
                     0);
        cr_assert_eq(oracle_bridge_run(&ov, v.gravity, &orc, 1, &ob, 20.0,
                                       ORACLE_COUPLED, 0.0, &oc),
                     0);
        cr_log_info(
            "engine, table row %zu: DI uncoupled %.6f (oracle %+.1e) "
            "coupled %.6f (%+.1e), smooth uncoupled %.6f (%+.1e) "
            "coupled %.6f (%+.1e)",
            r + 1, er.resp[0].dynamic_increment,
            er.resp[0].dynamic_increment - ou.dynamic_increment,
            er.resp[1].dynamic_increment,
            er.resp[1].dynamic_increment - oc.dynamic_increment,
            er.resp[0].smooth_dynamic_increment,
            er.resp[0].smooth_dynamic_increment - ou.smooth_dynamic_increment,
            er.resp[1].smooth_dynamic_increment,
            er.resp[1].smooth_dynamic_increment - oc.smooth_dynamic_increment);
        cr_expect_leq(fabs(er.resp[0].dynamic_increment - ou.dynamic_increment),
                      1e-6, "row %zu uncoupled", r + 1);
        cr_expect_leq(fabs(er.resp[1].dynamic_increment - oc.dynamic_increment),
                      1e-6, "row %zu coupled", r + 1);
        cr_expect_leq(fabs(er.resp[0].smooth_dynamic_increment -
                           ou.smooth_dynamic_increment),
                      1e-6, "row %zu smooth uncoupled", r + 1);
        cr_expect_leq(fabs(er.resp[1].smooth_dynamic_increment -
                           oc.smooth_dynamic_increment),
                      1e-6, "row %zu smooth coupled", r + 1);
        assert_printed(er.resp[0].dynamic_increment, TABLE[r].di_unc, 3,
                       "engine uncoupled", r);
        assert_printed(er.resp[1].dynamic_increment, TABLE[r].di_cou, 3,
                       "engine coupled", r);
        assert_printed(er.resp[0].smooth_dynamic_increment, TABLE[r].di_smooth,
                       3, "engine smooth road", r);
        if (r == 0)
            assert_printed(er.resp[1].smooth_dynamic_increment, 0.0132, 4,
                           "engine smooth road coupled", r);
        bridge_free(&er);
        oracle_bridge_free(&ou);
        oracle_bridge_free(&oc);
    }
    free_oracle_vehicle(&ov);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/* ---- VBI-2D's verification case ------------------------------------------ */

/*
 * What VBI-2D computes (V01_Analytical_Verification_Examples.m, case
 * 'SprungVeh': ramp, damping and acceleration off): a 5750 kg mass on a
 * 1595 kN/m spring, no unsprung mass, whose spring stands directly on a
 * 25 m pinned beam, EI = 3.5e10 x 1.3901 N m^2, 18358 kg/m, undamped, 100
 * modes sqrt(2/L) sin(i pi x / L); the mass enters at the first support at
 * t = 0 at 25 m/s, and t runs 0:0.001:L/v, so the window ends as it leaves
 * the span.  All states start at 0, the mass's weight (g = -9.81 m/s^2,
 * upward positive) is applied to the beam as a constant force at the
 * contact, and the mass's own equation has no gravity term: its DOF is
 * measured from static equilibrium on a rigid road, which is potholed's
 * z = 0 with a static load m g.  The midspan history is therefore the total
 * deflection, static part included, and its peak is 4.185451e-4 m at t =
 * 0.436 s (Verification/Verification_Analytical_SprungVeh.mat;
 * Verification_Numerical_SprungVeh.mat, the 60-element finite-element
 * run, has 4.185303e-4 m).  potholed's model: `matrices` with M = [5750],
 * Kbar = [0], S_v = [1], K_int = [1.595e6], l = [0], gravity DOF 0,
 * start 0, after 0, zeta_b 0, fs = 1000 Hz (VBI-2D's samples).  Its g is
 * 9.80665, so its peak is 9.80665 / 9.81 of VBI-2D's (0.034 % lower) on
 * top of the 50-against-100 modes and Newmark-with-1-ms differences.
 */
static void vbi_vehicle(struct ph_vehicle *v)
{
    cr_assert_eq(vehicle_alloc(v, 1, 1, true), PH_OK);
    v->model = PH_MODEL_MATRICES;
    v->M[0] = 5750.0;
    v->Kbar[0] = 0.0;
    v->Sv[0] = 1.0;
    v->Kint[0] = 1595e3;
    v->l[0] = 0.0;
    v->gravity[0] = 1;
}

#define VBI_PEAK      0.41855e-3 /* m, 100-mode analytical, g = 9.81 */
#define VBI_PEAK_FE   0.41853e-3 /* m, VBI-2D's finite elements       */
#define VBI_PEAK_TIME 0.436      /* s                                 */

Test(bridge, vbi2d_verification_case, .timeout = 120)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road = {0};
    struct ph_bridge b = engine_bridge(25, 18358, 0, 3.5e10 * 1.3901, 0.0,
                                       PH_BRIDGE_MAX_MODES, 0.0, 0.0, 1000);
    struct ph_bridge_result er;
    struct ph_problem pb;
    double peak, unc, rel;

    vbi_vehicle(&v);
    fx_decompose(&v, &md);
    cr_assert_not_null(md.static_forces);
    cr_expect_lt(fx_rel(md.static_forces[0], 5750.0 * 9.80665), 1e-12);
    /* A road is required; a bump far beyond the span leaves the crossing
     * smooth, and the smooth-road answer is the one compared. */
    road.count = 1;
    road.items = calloc(1, sizeof(*road.items));
    cr_assert_not_null(road.items);
    road.items[0] = fx_shaped(PH_SHAPE_COSINE, 0.01, 0.5, 100.0);
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(&road, &pb), PH_OK, "%s", pb.detail);
    cr_assert_eq(bridge_validate(&b, &pb), PH_OK, "%s", pb.detail);
    memset(&er, 0, sizeof(er));
    cr_assert_eq(
        bridge_run(&md, &road, &b, 25.0, PH_BRIDGE_BOTH, false, 0, &er, &pb),
        PH_OK, "%s", pb.detail);
    cr_assert_eq(er.samples, 1001);
    peak = er.resp[1].smooth_midspan_deflection;
    unc = er.resp[0].smooth_midspan_deflection;
    rel = (peak - VBI_PEAK) / VBI_PEAK;
    cr_log_info("VBI-2D case, %d modes: coupled smooth-road peak %.6f mm "
                "(VBI-2D 0.41855 analytical, 0.41853 FE; %+.3f %%; %.6f mm "
                "at VBI-2D's g = 9.81, %+.3f %%), uncoupled %.6f mm, static "
                "%.6f mm, coupled DI %.5f, uncoupled DI %.5f, %zu steps",
                PH_BRIDGE_MAX_MODES, peak * 1e3, 100.0 * rel,
                peak * 9.81 / 9.80665 * 1e3,
                100.0 * (peak * 9.81 / 9.80665 - VBI_PEAK) / VBI_PEAK,
                unc * 1e3, er.resp[1].static_midspan_deflection * 1e3,
                er.resp[1].smooth_dynamic_increment,
                er.resp[0].smooth_dynamic_increment, er.resp[1].steps);
    cr_expect_lt(fabs(rel), 1e-3, "coupled peak %.6f mm, VBI-2D 0.41855 mm",
                 peak * 1e3);
    cr_expect_lt(fabs(peak - VBI_PEAK_FE) / VBI_PEAK_FE, 1e-3);
    /* The static deflection of the weight at midspan, P L^3 / (48 EI),
     * which 50 modes reach to 1e-5. */
    cr_expect_lt(
        fx_rel(er.resp[1].static_midspan_deflection,
               5750.0 * 9.80665 * pow(25.0, 3) / (48.0 * 3.5e10 * 1.3901)),
        1e-5);
    cr_expect_leq(fabs(er.resp[1].peak_time - VBI_PEAK_TIME), 1e-3 + 1e-9,
                  "coupled peak at %.4f s, VBI-2D %.3f s", er.resp[1].peak_time,
                  VBI_PEAK_TIME);
    /* The uncoupled peak overstates the interaction's (0.15 % here: the
     * mass is 1.3 % of the span's). */
    cr_expect_gt(unc, peak);
    bridge_free(&er);

    /*
     * The same case against the oracle in 10 modes (an undamped beam: the
     * closed form's confluent and near-confluent exponents), smooth road.
     */
    {
        struct oracle_vehicle ov = oracle_view(&v);
        struct oracle_bridge_result ou, oc;
        struct oracle_bridge ob;

        b.modes = 10;
        ob = oracle_bridge_of(&b);
        /* The request gave EI; bridge_validate has filled f_1 beside it,
         * and the oracle takes exactly one of them (its own w_1 from EI). */
        ob.frequency_hz = 0.0;
        memset(&er, 0, sizeof(er));
        cr_assert_eq(
            bridge_run(&md, &road, &b, 25.0, PH_BRIDGE_BOTH, true, 0, &er, &pb),
            PH_OK, "%s", pb.detail);
        cr_assert_eq(oracle_bridge_run(&ov, v.gravity, NULL, 0, &ob, 25.0,
                                       ORACLE_UNCOUPLED, 0.0, &ou),
                     0);
        cr_assert_eq(oracle_bridge_run(&ov, v.gravity, NULL, 0, &ob, 25.0,
                                       ORACLE_COUPLED, 0.0, &oc),
                     0);
        cr_log_info("VBI-2D case, 10 modes: smooth peak uncoupled %.9f mm "
                    "(oracle %.9f), coupled %.9f mm (oracle %.9f)",
                    er.resp[0].smooth_midspan_deflection * 1e3,
                    ou.smooth_midspan_deflection * 1e3,
                    er.resp[1].smooth_midspan_deflection * 1e3,
                    oc.smooth_midspan_deflection * 1e3);
        cr_expect_lt(fx_rel(er.resp[0].smooth_midspan_deflection,
                            ou.smooth_midspan_deflection),
                     1e-8);
        cr_expect_lt(fx_rel(er.resp[0].smooth_dynamic_increment,
                            ou.smooth_dynamic_increment),
                     1e-8);
        cr_expect_lt(fx_rel(er.resp[1].smooth_midspan_deflection,
                            oc.smooth_midspan_deflection),
                     1e-6);
        cr_expect_lt(fx_rel(er.resp[1].smooth_dynamic_increment,
                            oc.smooth_dynamic_increment),
                     1e-6);
        bridge_free(&er);
        oracle_bridge_free(&ou);
        oracle_bridge_free(&oc);
        free_oracle_vehicle(&ov);
    }
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/*
 * test_bridge: bridges (MATH.md section 8) against the independent
 * time-domain oracle of tests/oracle/bridge_oracle.c (RK4 on the vehicle's
 * physical co-ordinates and the beam's modal equations, every event on a
 * step boundary, Richardson extrapolation).
 *
 *   - The oracle itself: MATH.md section 8's table (the paper's half car
 *     with dampers, a cosine pothole, four spans), every printed value to
 *     its printed digits, and its convergence (a run at half the step).
 */
#include <criterion/criterion.h>
#include <criterion/logging.h>
#include <criterion/parameterized.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../oracle/bridge_oracle.h"
#include "fixtures.h"
#include "potholed/engine.h"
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

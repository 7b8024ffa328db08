/*
 * test_oracle_articulated: the articulated model (VBI-2D's 5-axle tractor
 * and semitrailer, examples/tractor-semitrailer.json) against the
 * independent time-domain oracle of tests/oracle, as every model is: the
 * undamped coefficients c_jp (docs/model.md section 4) fitted on the
 * engine's frequencies (oracle_fit), and with VBI-2D's dampers (1e3 N s/m
 * beside each suspension, 1e4 beside each tyre) the exact method's
 * decaying coefficients d_kp (section 6) fitted on its eigenvalues
 * (oracle_fit_decaying), over a cosine pothole and a half-sine bump.
 * Amplitude and phase agree to 1e-6 relative, and the fit residual is below
 * 1e-8 (a wrong frequency leaves one of order 1).
 */
#include <criterion/criterion.h>
#include <criterion/logging.h>
#include <criterion/parameterized.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../oracle/oracle.h"
#include "fixtures.h"
#include "potholed/coefficients.h"
#include "potholed/damping.h"
#include "potholed/engine.h"
#include "potholed/irregularity.h"

#define NAXLES 5

/* The truck through the engine's builder, damped or not. */
static void truck(bool damped, struct ph_vehicle *v)
{
    static const struct ph_articulated body = {4500,  4604,  31450,
                                               16302, -2.15, 6.15};
    static const struct ph_axle ax[NAXLES] = {{0.5, 700, 400e3, 1750e3},
                                              {-2.5, 1100, 1000e3, 3500e3},
                                              {-1.8, 750, 750e3, 3500e3},
                                              {-2.9, 750, 750e3, 3500e3},
                                              {-4.0, 750, 750e3, 3500e3}};
    static const enum ph_body on[NAXLES] = {PH_BODY_TRACTOR, PH_BODY_TRACTOR,
                                            PH_BODY_TRAILER, PH_BODY_TRAILER,
                                            PH_BODY_TRAILER};
    static const struct ph_axle_damping dm[NAXLES] = {
        {1e3, 1e4}, {1e3, 1e4}, {1e3, 1e4}, {1e3, 1e4}, {1e3, 1e4}};
    struct ph_vehicle_limits lim = {64, 32};
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(vehicle_articulated(&body, ax, on, damped ? dm : NULL, NAXLES,
                                     &lim, v, &pb),
                 PH_OK, "%s", pb.detail);
    cr_assert_eq(vehicle_is_damped(v), damped);
}

enum road_kind { POTHOLE, BUMP, NROADS };

static void build_road(enum road_kind k, struct ph_road *road,
                       struct oracle_irregularity *orc)
{
    struct ph_problem pb;

    memset(road, 0, sizeof(*road));
    road->count = 1;
    road->items = calloc(1, sizeof(*road->items));
    cr_assert_not_null(road->items);
    road->items[0] = k == POTHOLE
                         ? fx_shaped(PH_SHAPE_COSINE, 0.02, 1.0, 0.0)
                         : fx_shaped(PH_SHAPE_HALF_SINE, -0.03, 0.6, 0.0);
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(road, &pb), PH_OK, "%s", pb.detail);
    orc->shape = k == POTHOLE ? ORACLE_COSINE : ORACLE_HALF_SINE;
    orc->depth = road->items[0].depth;
    orc->width = road->items[0].width;
    orc->offset = 0.0;
    orc->npoints = 0;
    orc->x = NULL;
    orc->r = NULL;
}

struct artic_case {
    enum road_kind road;
    bool damped;
};

ParameterizedTestParameters(oracle_articulated, coefficients)
{
    static struct artic_case cases[] = {
        {POTHOLE, false}, {BUMP, false}, {POTHOLE, true}, {BUMP, true}};

    return cr_make_param_array(struct artic_case, cases,
                               sizeof(cases) / sizeof(cases[0]));
}

ParameterizedTest(struct artic_case *tc, oracle_articulated, coefficients,
                  .timeout = 300)
{
    static const char *rname[] = {"cosine pothole", "half-sine bump"};
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct oracle_irregularity orc;
    const double speed = 15.0;
    double t_free, resid = -1, cmax = 0.0, worst = 0.0, worst_small = 0.0;
    double *Ks, *Cs = NULL;
    double complex *e, *o;
    size_t count, m;
    /*
     * The trailer's axles hop at 11.9807 and 11.9817 Hz: undamped, the fit
     * needs a window of a large part of their beat (1000 s) to tell them
     * apart to 1e-6; 60 s leave the basis conditioned well enough for the
     * oracle's 1e-11.  Damped, the slowest decay (trailer bounce) is about
     * 0.1/s and the axles' terms have decayed by e^-30 after 4 s, so
     * 20 s hold every term.  The damped fit starts 1 ms after t_free, where
     * the half sine's slope ends (see test_oracle_damped.c).
     */
    struct oracle_options opt = {tc->damped ? 20.0 : 60.0, 0.0};
    const double shift = tc->damped ? 1e-3 : 0.0;

    truck(tc->damped, &v);
    fx_decompose(&v, &md);
    build_road(tc->road, &road, &orc);
    m = md.m;
    count = tc->damped ? md.damped->count : md.n;
    e = malloc(count * m * sizeof(*e));
    o = malloc(count * m * sizeof(*o));
    cr_assert(e && o);
    Ks = fx_supported(&v, false);
    if (tc->damped) {
        Cs = fx_supported(&v, true);
        damping_coefficients(&md, &road, speed, 0.0, e, &t_free);
    } else {
        coefficients_modal(&md, &road, speed, 0.0, e, &t_free);
    }
    {
        struct oracle_vehicle ov = {
            v.n, m, v.M, Ks, v.Sv, v.Kint, v.l, Cs, Cs ? v.Cint : NULL};
        int rc =
            tc->damped
                ? oracle_fit_decaying(&ov, &orc, 1, speed, md.damped->lambda,
                                      count, t_free + shift, &opt, o, &resid)
                : oracle_fit(&ov, &orc, 1, speed, md.omega, md.n, t_free, &opt,
                             o, &resid);

        cr_assert_eq(rc, 0, "%s: oracle failed", rname[tc->road]);
    }
    cr_assert_lt(resid, 1e-8, "%s: fit residual %g", rname[tc->road], resid);
    if (tc->damped)
        for (size_t k = 0; k < count; k++)
            for (size_t p = 0; p < m; p++)
                e[k * m + p] *= cexp(md.damped->lambda[k] * shift);
    for (size_t i = 0; i < count * m; i++)
        cmax = fmax(cmax, cabs(e[i]));
    cr_assert_gt(cmax, 0.0);
    for (size_t k = 0; k < count; k++)
        for (size_t p = 0; p < m; p++) {
            double complex a = e[k * m + p], b = o[k * m + p];
            /* 1e-6 of |c|; a term the road barely excites (below 1e-3 of
             * the largest) is held to 1e-9 of the largest instead. */
            double tol = cabs(a) >= 1e-3 * cmax ? 1e-6 * cabs(a) : 1e-9 * cmax;

            if (cabs(a) >= 1e-3 * cmax)
                worst = fmax(worst, cabs(b - a) / cabs(a));
            else
                worst_small = fmax(worst_small, cabs(b - a) / cmax);
            cr_expect_leq(cabs(b - a), tol,
                          "%s, %s: term %zu contact %zu: engine "
                          "%.12g%+.12gi oracle %.12g%+.12gi",
                          tc->damped ? "damped" : "undamped", rname[tc->road],
                          k, p, creal(a), cimag(a), creal(b), cimag(b));
        }
    /* The worst terms, damped, are the trailer axles' two hop modes 0.001
     * Hz apart at the tractor's axles (3e-3 of the largest term, and 0 but
     * for rounding): the fit splits such a pair no better than about 1e-10
     * of the largest term, about 1e-7 of theirs. */
    cr_log_info("articulated, %s, %s: fit residual %.2e, largest relative "
                "difference %.2e, terms below 1e-3 of the largest within "
                "%.2e of it",
                tc->damped ? "damped" : "undamped", rname[tc->road], resid,
                worst, worst_small);
    free(Ks);
    free(Cs);
    free(e);
    free(o);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

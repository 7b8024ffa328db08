/*
 * test_oracle: the engine's closed-form coefficients c_jp (docs/model.md
 * section 4) against the independent time-domain oracle of tests/oracle (RK4 on
 * eq. 5 with Richardson extrapolation, then a least-squares fit of the free
 * vibration after t_free), for four vehicles (two statically determinate,
 * two not) over four roads: a cosine pothole, a half-sine bump, a sampled
 * profile and a two-irregularity sequence.  Amplitude and phase must agree
 * to 1e-6 relative (the brief's tolerance; the oracle itself is good to
 * about 1e-11).
 */
#include <criterion/criterion.h>
#include <criterion/parameterized.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../oracle/oracle.h"
#include "fixtures.h"
#include "potholed/coefficients.h"
#include "potholed/irregularity.h"

enum road_kind { POTHOLE, BUMP, PROFILE, SEQUENCE, NROADS };

static const double PX[] = {0.0, 0.2, 0.5, 0.8, 1.1, 1.4};
static const double PR[] = {0.0, -0.01, -0.025, -0.02, -0.008, 0.0};
#define NP (sizeof(PX) / sizeof(PX[0]))

/* The engine's road and the same road for the oracle (which borrows the
 * profile arrays of the engine's copy). */
static void build_road(enum road_kind k, struct ph_road *road,
                       struct oracle_irregularity *orc, size_t *norc)
{
    struct ph_problem pb;

    memset(road, 0, sizeof(*road));
    road->count = k == SEQUENCE ? 2 : 1;
    road->items = calloc(road->count, sizeof(*road->items));
    cr_assert_not_null(road->items);
    switch (k) {
    case POTHOLE:
        road->items[0] = fx_shaped(PH_SHAPE_COSINE, 0.02, 1.0, 0.0);
        break;
    case BUMP:
        road->items[0] = fx_shaped(PH_SHAPE_HALF_SINE, -0.03, 0.6, 0.0);
        break;
    case PROFILE:
        road->items[0].shape = PH_SHAPE_PROFILE;
        road->items[0].npoints = NP;
        road->items[0].x = malloc(sizeof(PX));
        road->items[0].r = malloc(sizeof(PR));
        memcpy(road->items[0].x, PX, sizeof(PX));
        memcpy(road->items[0].r, PR, sizeof(PR));
        break;
    case SEQUENCE:
    case NROADS:
        road->items[0] = fx_shaped(PH_SHAPE_COSINE, 0.01, 0.8, 0.0);
        road->items[1] = fx_shaped(PH_SHAPE_HALF_SINE, -0.02, 0.5, 2.5);
        break;
    }
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(road, &pb), PH_OK, "%s", pb.detail);
    *norc = road->count;
    for (size_t i = 0; i < road->count; i++) {
        const struct ph_irregularity *it = &road->items[i];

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
}

/* K = Kbar + Sv^T Kint Sv, written out here rather than taken from the
 * engine, so the oracle's system shares nothing with it. */
static double *supported(const struct ph_vehicle *v)
{
    size_t n = v->n, m = v->m;
    double *K = malloc(n * n * sizeof(double));

    cr_assert_not_null(K);
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < n; j++) {
            double s = v->Kbar[i * n + j];

            for (size_t p = 0; p < m; p++)
                for (size_t q = 0; q < m; q++)
                    s += v->Sv[p * n + i] * v->Kint[p * m + q] *
                         v->Sv[q * n + j];
            K[i * n + j] = s;
        }
    return K;
}

struct oracle_case {
    enum fx_kind vehicle;
    enum road_kind road;
};

ParameterizedTestParameters(oracle, coefficients)
{
    static struct oracle_case cases[FX_NKINDS * NROADS];

    for (int v = 0; v < FX_NKINDS; v++)
        for (int r = 0; r < NROADS; r++)
            cases[v * NROADS + r] =
                (struct oracle_case){(enum fx_kind)v, (enum road_kind)r};
    return cr_make_param_array(struct oracle_case, cases,
                               sizeof(cases) / sizeof(cases[0]));
}

ParameterizedTest(struct oracle_case *tc, oracle, coefficients, .timeout = 120)
{
    static const char *vname[] = {"quarter car", "half car", "tridem",
                                  "8-DOF matrices"};
    static const char *rname[] = {"cosine pothole", "half-sine bump", "profile",
                                  "sequence"};
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct oracle_irregularity orc[2];
    size_t norc, n, m;
    double speed = tc->vehicle == FX_HALF ? 10.0 : 15.0, t_free, resid = -1;
    /* Two half-car axle-hop modes are 0.022 Hz apart: the fit needs about
     * one beat period to tell them apart. */
    struct oracle_options opt = {tc->vehicle == FX_HALF ? 50.0 : 20.0, 0.0};
    double complex *ce, *co;
    double *K, cmax = 0.0;

    fx_vehicle(tc->vehicle, &v);
    fx_modal(&v, &md);
    build_road(tc->road, &road, orc, &norc);
    n = md.n;
    m = md.m;
    ce = malloc(n * m * sizeof(*ce));
    co = malloc(n * m * sizeof(*co));
    cr_assert(ce && co);
    coefficients_modal(&md, &road, speed, 0.0, ce, &t_free);

    K = supported(&v);
    {
        struct oracle_vehicle ov = {n,      m,   v.M,  K,   v.Sv,
                                    v.Kint, v.l, NULL, NULL};

        cr_assert_eq(oracle_fit(&ov, orc, norc, speed, md.omega, n, t_free,
                                &opt, co, &resid),
                     0, "%s, %s: oracle failed", vname[tc->vehicle],
                     rname[tc->road]);
    }
    /* The basis (the engine's frequencies) must explain the free vibration
     * of the oracle: a wrong frequency leaves a residual of order 1. */
    cr_assert_lt(resid, 1e-8, "%s, %s: fit residual %g", vname[tc->vehicle],
                 rname[tc->road], resid);

    for (size_t i = 0; i < n * m; i++)
        cmax = fmax(cmax, cabs(ce[i]));
    cr_assert_gt(cmax, 0.0);
    for (size_t j = 0; j < n; j++)
        for (size_t p = 0; p < m; p++) {
            double complex e = ce[j * m + p], o = co[j * m + p];
            /* 1e-6 of |c_jp|; a mode the road barely excites (below 1e-3
             * of the largest) is held to 1e-9 of the largest instead. */
            double tol = cabs(e) >= 1e-3 * cmax ? 1e-6 * cabs(e) : 1e-9 * cmax;

            cr_expect_leq(cabs(o - e), tol,
                          "%s, %s: mode %zu contact %zu: engine %.12g%+.12gi "
                          "oracle %.12g%+.12gi (|diff| %.3g, tol %.3g)",
                          vname[tc->vehicle], rname[tc->road], j, p, creal(e),
                          cimag(e), creal(o), cimag(o), cabs(o - e), tol);
            if (cabs(e) >= 1e-3 * cmax) {
                cr_expect_leq(fx_rel(cabs(o), cabs(e)), 1e-6);
                cr_expect_leq(fabs(carg(o / e)), 1e-6);
            }
        }
    free(K);
    free(ce);
    free(co);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

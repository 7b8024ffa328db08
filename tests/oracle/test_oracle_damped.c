/*
 * test_oracle_damped: damped vehicles and time histories against the
 * independent time-domain oracle of tests/oracle (RK4 with Richardson
 * extrapolation on M z'' + C z' + K z = S_v^T (K_int u + C_int u'), the
 * damper's velocity input included, every kink of the road on a step
 * boundary).
 *
 *   - Harmonics: the exact method's decaying coefficients d_kp (docs/model.md
 *     section 6) against a least-squares fit of the oracle's free vibration
 *     after t_free on the engine's eigenvalues (oracle_fit_decaying): 1e-6
 *     relative in amplitude and phase, and the fit residual below 1e-8
 *     (a wrong eigenvalue leaves a residual of order 1).
 *   - Time histories: simulate_run against oracle_forces at the same
 *     sample times, during and after the passage: the largest difference
 *     at most 1e-6 of the largest force of the contact (pointwise relative
 *     differences mean nothing at a zero crossing).
 *
 * Vehicles: the damped quarter car, the damped half car (front and rear
 * dampers differ) and the 8-DOF tractor and semi-trailer as matrices with
 * dampers in no proportion to its springs; roads: a cosine pothole, a
 * half-sine bump (whose slope jumps at both ends, so the tyre damper's
 * force jumps), a sampled profile (slope jumps at every knot) and a
 * two-irregularity sequence.  The undamped vehicles' time histories are
 * checked the same way.  The sample rate, 997 Hz, puts no sample on a kink
 * of the road but the first, t = 0, where both take the value just after.
 */
#include <criterion/criterion.h>
#include <criterion/logging.h>
#include <criterion/parameterized.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../oracle/oracle.h"
#include "fixtures.h"
#include "potholed/damping.h"
#include "potholed/engine.h"
#include "potholed/simulate.h"

enum road_kind { POTHOLE, BUMP, PROFILE, SEQUENCE, NROADS };

static const double PX[] = {0.0, 0.2, 0.5, 0.8, 1.1, 1.4};
static const double PR[] = {0.0, -0.01, -0.025, -0.02, -0.008, 0.0};
#define NP (sizeof(PX) / sizeof(PX[0]))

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
        cr_assert(road->items[0].x && road->items[0].r);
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
    cr_assert_eq(irregularity_validate(road, &pb), PH_OK);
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

static const char *const VNAME[] = {"quarter car", "half car", "matrices8",
                                    "matrices8"};
static const char *const RNAME[] = {"pothole", "bump", "profile", "sequence"};

struct damped_case {
    enum fx_kind vehicle; /* FX_QUARTER, FX_HALF, FX_MATRICES8 */
    enum road_kind road;
};

static struct damped_case *all_cases(size_t *count)
{
    static struct damped_case cases[3 * NROADS];
    static const enum fx_kind kinds[3] = {FX_QUARTER, FX_HALF, FX_MATRICES8};
    size_t c = 0;

    for (int v = 0; v < 3; v++)
        for (int r = 0; r < NROADS; r++)
            cases[c++] = (struct damped_case){kinds[v], (enum road_kind)r};
    *count = c;
    return cases;
}

ParameterizedTestParameters(oracle_damped, exact_harmonics)
{
    size_t c;
    struct damped_case *cases = all_cases(&c);

    return cr_make_param_array(struct damped_case, cases, c);
}

ParameterizedTest(struct damped_case *tc, oracle_damped, exact_harmonics,
                  .timeout = 120)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct oracle_irregularity orc[2];
    size_t norc, K, m;
    double speed = tc->vehicle == FX_HALF ? 10.0 : 15.0, t_free, resid = -1;
    double *Ks, *Cs, cmax = 0.0, worst = 0.0;
    double complex *d, *co;
    /* The slowest decay is about 0.5/s (matrices8): 4 s leave e^-2 of it. */
    struct oracle_options opt = {4.0, 0.0};
    /*
     * The fit starts 1 ms after t_free: at t_free itself the tyre damper's
     * force jumps for a half sine (its slope ends at -a pi / b), and
     * whether a sample there falls before or after the jump is decided by
     * the last bit of two sums computed differently.  The engine's d at
     * t_free is carried to t_fit by e^{lambda 1 ms}.
     */
    const double shift = 1e-3;

    fx_damped_vehicle(tc->vehicle, &v);
    fx_decompose(&v, &md);
    cr_assert_not_null(md.damped);
    cr_assert_eq(md.damped->method, PH_DAMPING_EXACT);
    build_road(tc->road, &road, orc, &norc);
    K = md.damped->count;
    m = md.m;
    d = malloc(K * m * sizeof(*d));
    co = malloc(K * m * sizeof(*co));
    cr_assert(d && co);
    damping_coefficients(&md, &road, speed, 0.0, d, &t_free);
    Ks = fx_supported(&v, false);
    Cs = fx_supported(&v, true);
    {
        struct oracle_vehicle ov = {v.n,    m,   v.M, Ks,    v.Sv,
                                    v.Kint, v.l, Cs,  v.Cint};

        cr_assert_eq(
            oracle_fit_decaying(&ov, orc, norc, speed, md.damped->lambda, K,
                                t_free + shift, &opt, co, &resid),
            0, "%s, %s: oracle failed", VNAME[tc->vehicle], RNAME[tc->road]);
    }
    cr_assert_lt(resid, 1e-8, "%s, %s: fit residual %g", VNAME[tc->vehicle],
                 RNAME[tc->road], resid);
    for (size_t k = 0; k < K; k++)
        for (size_t p = 0; p < m; p++)
            d[k * m + p] *= cexp(md.damped->lambda[k] * shift);
    for (size_t i = 0; i < K * m; i++)
        cmax = fmax(cmax, cabs(d[i]));
    cr_assert_gt(cmax, 0.0);
    for (size_t k = 0; k < K; k++)
        for (size_t p = 0; p < m; p++) {
            double complex e = d[k * m + p], o = co[k * m + p];
            /* 1e-6 of |d_kp|; a term the road barely excites (below 1e-3
             * of the largest) is held to 1e-9 of the largest instead. */
            double tol = cabs(e) >= 1e-3 * cmax ? 1e-6 * cabs(e) : 1e-9 * cmax;

            worst = fmax(worst, cabs(o - e) / fmax(cabs(e), 1e-3 * cmax));
            cr_expect_leq(cabs(o - e), tol,
                          "%s, %s: mode %zu contact %zu: engine %.12g%+.12gi "
                          "oracle %.12g%+.12gi",
                          VNAME[tc->vehicle], RNAME[tc->road], k, p, creal(e),
                          cimag(e), creal(o), cimag(o));
            if (cabs(e) >= 1e-3 * cmax) {
                cr_expect_leq(fx_rel(cabs(o), cabs(e)), 1e-6);
                cr_expect_leq(fabs(carg(o / e)), 1e-6);
            }
        }
    cr_log_info("%s, %s: fit residual %.2e, largest relative difference "
                "%.2e",
                VNAME[tc->vehicle], RNAME[tc->road], resid, worst);
    free(Ks);
    free(Cs);
    free(d);
    free(co);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/* ---- time histories ------------------------------------------------------ */

struct history_case {
    enum fx_kind vehicle;
    enum road_kind road;
    int damped; /* 0 undamped, 1 exact, 2 modal */
};

ParameterizedTestParameters(oracle_damped, time_history)
{
    static struct history_case cases[3 * NROADS * 3];
    static const enum fx_kind kinds[3] = {FX_QUARTER, FX_HALF, FX_MATRICES8};
    size_t c = 0;

    for (int v = 0; v < 3; v++)
        for (int r = 0; r < NROADS; r++)
            for (int dmp = 0; dmp < 3; dmp++)
                cases[c++] =
                    (struct history_case){kinds[v], (enum road_kind)r, dmp};
    return cr_make_param_array(struct history_case, cases, c);
}

/*
 * simulate_run against oracle_forces over [0, t_free + 1.5 s] at 997 Hz.
 * For the modal method the oracle integrates the vehicle the modal method
 * describes, C replaced by M Phi diag(Phi^T C Phi) Phi^T M (the dropped
 * coupling dropped in the physical co-ordinates), so that its time
 * history too is checked exactly.
 */
ParameterizedTest(struct history_case *tc, oracle_damped, time_history,
                  .timeout = 120)
{
    static const char *const DNAME[] = {"undamped", "exact", "modal"};
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct oracle_irregularity orc[2];
    struct ph_sim_query q = {0};
    struct ph_sim_result res;
    struct ph_problem pb;
    size_t norc, n, m, N;
    double speed = tc->vehicle == FX_HALF ? 10.0 : 15.0, *Ks, *Cs = NULL;
    double *of, *Cint = NULL;

    if (tc->damped) {
        fx_damped_vehicle(tc->vehicle, &v);
        v.method = tc->damped == 2 ? PH_DAMPING_MODAL : PH_DAMPING_EXACT;
    } else {
        fx_vehicle(tc->vehicle, &v);
    }
    fx_decompose(&v, &md);
    build_road(tc->road, &road, orc, &norc);
    n = md.n;
    m = md.m;
    Ks = fx_supported(&v, false);
    if (tc->damped)
        Cs = fx_supported(&v, true);
    if (tc->damped == 2) {
        /* The vehicle the modal method describes: with the unit-norm
         * modes phi_j, C_modal = M (sum_j c~_j phi_j phi_j^T / m~_j^2) M,
         * c~_j = phi_j^T C phi_j, whose modal damping is diag(c~) and
         * nothing off the diagonal. */
        double *Cm = calloc(n * n, sizeof(double));
        double *MP = malloc(n * n * sizeof(double));

        cr_assert(Cm && MP);
        for (size_t j = 0; j < n; j++) {
            const double *phi = md.shape + j * n;
            double cj = 0.0, mj = md.modal_mass[j];

            for (size_t i = 0; i < n; i++)
                for (size_t k = 0; k < n; k++)
                    cj += phi[i] * Cs[i * n + k] * phi[k];
            for (size_t i = 0; i < n; i++) {
                double s = 0.0;

                for (size_t k = 0; k < n; k++)
                    s += v.M[i * n + k] * phi[k];
                MP[j * n + i] = s; /* (M phi_j)_i */
            }
            for (size_t i = 0; i < n; i++)
                for (size_t k = 0; k < n; k++)
                    Cm[i * n + k] +=
                        cj / (mj * mj) * MP[j * n + i] * MP[j * n + k];
        }
        free(MP);
        free(Cs);
        Cs = Cm;
        /* The road's damper input enters as S_v^T C_int u' whatever the
         * method: the oracle keeps C_int; only the coupling C makes
         * between modes is dropped. */
        Cint = v.Cint;
    } else if (tc->damped == 1) {
        Cint = v.Cint;
    }
    q.speed = speed;
    q.sample_rate = 997.0;
    q.duration = (road.extent + md.l_max) / speed + 1.5;
    error_problem_init(&pb);
    cr_assert_eq(simulate_run(&md, &road, &q, &res, &pb), PH_OK, "%s",
                 pb.detail);
    N = res.samples;
    cr_assert_eq(N, (size_t)floor(q.duration * 997.0) + 1);
    of = malloc(N * m * sizeof(double));
    cr_assert_not_null(of);
    {
        struct oracle_vehicle ov = {
            n, m, v.M, Ks, v.Sv, v.Kint, v.l, tc->damped ? Cs : NULL, Cint};

        cr_assert_eq(oracle_forces(&ov, orc, norc, speed, res.time, N, 0.0, of),
                     0);
    }
    for (size_t p = 0; p < m; p++) {
        double gap = 0.0, peak = 0.0, epeak = 0.0;

        for (size_t i = 0; i < N; i++) {
            double fo = of[i * m + p], fe = res.force[p * N + i];

            gap = fmax(gap, fabs(fo - fe));
            peak = fmax(peak, fabs(fo));
            epeak = fmax(epeak, fabs(fe));
        }
        cr_assert_gt(peak, 0.0);
        cr_expect_leq(gap, 1e-6 * peak,
                      "%s %s, %s, contact %zu: gap %.3g of peak %.3g",
                      DNAME[tc->damped], VNAME[tc->vehicle], RNAME[tc->road], p,
                      gap, peak);
        cr_expect_eq(res.peak_force[p], epeak);
        cr_log_info("%s %s, %s, contact %zu: largest difference %.2e of the "
                    "peak %.6g N",
                    DNAME[tc->damped], VNAME[tc->vehicle], RNAME[tc->road], p,
                    gap / peak, peak);
    }
    free(of);
    free(Ks);
    free(Cs);
    simulate_free(&res);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

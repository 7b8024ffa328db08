/*
 * oracle.c: the independent time-domain reference for the engine's
 * closed-form Fourier coefficients (see oracle.h for the interface).
 *
 * What it does
 *
 *   It integrates, from rest at t = 0,
 *
 *       M z'' + C z' + K z = S_v^T (K_int u(t) + C_int u'(t)),
 *       u_s(t) = r(v t - l_s),
 *
 *   with r(x) and its slope r'(x) evaluated directly from the definition of
 *   each irregularity (never a spectrum, never a modal decomposition), and
 *   returns the tyre loads F = -(K_int (S_v z - u) + C_int (S_v z' - u'))
 *   at sample times (oracle_forces), or fits them over [t_free, t_free +
 *   window] with the caller's frequencies (oracle_fit) or decaying modes
 *   (oracle_fit_decaying).  C = C_int = 0 (NULL) is the undamped vehicle.
 *   Nothing here is shared with the engine under src/.
 *
 * Why it is built this way
 *
 *   - First-order form x = [z; z'], x' = [z'; -A z - D z' + B u + E u'] with
 *     A = M^{-1} K, D = M^{-1} C, B = M^{-1} S_v^T K_int and E = M^{-1} S_v^T
 *     C_int, all formed once from one Cholesky factorisation of M (LAPACKE
 *     dpotrf/dpotrs).  Forming them once keeps each right-hand side
 *     evaluation a few small dense matrix-vector products.
 *
 *   - The damper's input u'(t) jumps where the slope of the road does (a
 *     profile knot, the ends of a half sine).  Those are break points, and
 *     within a segment between break points every RK4 stage takes the
 *     slope of the piece the segment's midpoint lies on (the continuous
 *     extension up to its ends), so each segment sees a smooth input.
 *
 *   - Classical RK4, segment by segment.  u(t) is continuous but its
 *     derivative jumps where a contact enters or leaves an irregularity and
 *     at every profile knot, so all those times (and every sample time) are
 *     step boundaries, and each segment between consecutive boundaries is cut
 *     into equal steps no longer than max_step.  No RK4 step straddles a
 *     kink, so the method keeps its full order.  After the last break point
 *     the input is zero and RK4 simply keeps stepping (no analytic shortcut,
 *     which would amount to trusting a modal solution).
 *
 *   - Richardson extrapolation (ORACLE_RICHARDSON, on by default).  Every
 *     integration is run twice, with the step plan above (h) and with every
 *     segment cut into twice as many steps (h/2), and the forces at the
 *     sample times are combined as (16 F_{h/2} - F_h) / 15.  Since every
 *     segment keeps its own equal steps, the global error of each run has an
 *     expansion in powers of h starting at h^4, and the combination removes
 *     that term.  Measured reason: at the default step (2 pi / omega / 1000)
 *     RK4 loses about (omega h)^5 / 120 = 8e-14 rad of phase per step, i.e.
 *     ~6e-8 rad over a 50 s window of a 14.3 Hz wheel hop (7e5 steps).  Plain
 *     RK4 then misses the exact coefficients by 1.4e-8 (quarter car, 50 s)
 *     and 2.4e-8 to 3.4e-8 (half car, 50 s; already 1.4e-8 at 5 s, where
 *     the two axle-hop modes 0.022 Hz apart amplify the error through the
 *     conditioning of the fit), above the 1e-8 the tests need.  With the
 *     extrapolation the same cases are at 2e-12 to 6e-12, for three times
 *     the cost of one run (0.17 s for a 50 s half-car window).  Compile with
 *     -DORACLE_RICHARDSON=0 to get plain RK4 for comparison.
 *
 *   - The fit samples F at N + 1 uniform times spanning the window, with a
 *     spacing of at most 1/40 of the shortest basis period and at least
 *     4 nfreq samples, and solves the linear least-squares problem by QR
 *     with column pivoting (LAPACKE dgelsy), which copes with the badly
 *     conditioned bases of two modes only ~0.02 Hz apart and reports rank
 *     deficiency (returned as a singular fit, -1).
 *
 *   - Defaults for max_step (0 means default): oracle_fit uses the rule of
 *     oracle.h.  oracle_forces has no basis, so it takes 2 pi / omega_max /
 *     1000 with omega_max^2 bounded from above by the infinity norm of
 *     M^{-1} K (a bound on its spectral radius, no eigen-solve), together
 *     with the same shortest-passage rule.  Note that the passage rule
 *     applies to the whole integration, free window included: a profile with
 *     short segments makes every step short (pass max_step to override).
 *
 * Contract details oracle.h leaves open
 *
 *   - max_step < 0, omega <= 0, non-finite inputs, offsets or l_s < 0, a
 *     profile whose end elevations are not exactly 0 or whose abscissae are
 *     not strictly increasing, and an M that is not SPD are bad arguments.
 *   - nirr == 0 (irr may then be NULL) is allowed: the forces are zero.
 *   - t_free before the end of the passage is not refused: F is computed
 *     with the input included and the residual shows the misfit.
 *   - Link with -llapacke -llapack -lblas -lm.
 */
#include "oracle.h"

#include <complex.h>
#include <lapacke.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#ifndef ORACLE_RICHARDSON
#define ORACLE_RICHARDSON 1
#endif

/* Steps per shortest period or passage for the default max_step.          */
#define STEPS_PER_SCALE 1000.0
/* Fit samples per shortest period of the basis (at least).                */
#define SAMPLES_PER_PERIOD 40.0
/* Relative condition threshold of the pivoted QR in the fit.              */
#define FIT_RCOND 1e-13
/* Refuse integrations that would need more RK4 steps than this (per run). */
#define MAX_TOTAL_STEPS 2e10

static const double two_pi = 6.283185307179586476925286766559;
static const double pi = 3.141592653589793238462643383279;

/* Everything the right-hand side needs, built once per call.               */
struct system {
    size_t n, m;
    double *A;          /* n x n, M^{-1} K, row-major                       */
    double *B;          /* n x m, M^{-1} S_v^T K_int, row-major             */
    double *D;          /* n x n, M^{-1} C, or NULL (undamped)              */
    double *E;          /* n x m, M^{-1} S_v^T C_int, or NULL               */
    const double *Sv;   /* m x n                                            */
    const double *Kint; /* m x m                                            */
    const double *Cint; /* m x m, or NULL                                   */
    const double *l;    /* m                                                */
    double *work;       /* m scratch values, for forces_at                  */
    const struct oracle_irregularity *irr;
    size_t nirr;
    double speed;
};

/* ---- road ---------------------------------------------------------------- */

/* Profile elevation at local abscissa s = x - o + x_0, zero outside.       */
static double profile_at(const struct oracle_irregularity *q, double s)
{
    size_t lo = 0, hi = q->npoints - 1;

    if (!(s > q->x[0] && s < q->x[hi]))
        return 0.0;
    /* Invariant: x[lo] <= s < x[hi]. */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;

        if (q->x[mid] <= s)
            lo = mid;
        else
            hi = mid;
    }
    return q->r[lo] +
           (q->r[hi] - q->r[lo]) * (s - q->x[lo]) / (q->x[hi] - q->x[lo]);
}

/* Total irregularity r(x), straight from the definitions in oracle.h.     */
static double road(const struct oracle_irregularity *irr, size_t nirr, double x)
{
    double r = 0.0;
    size_t k;

    for (k = 0; k < nirr; k++) {
        const struct oracle_irregularity *q = &irr[k];
        double xi = x - q->offset;
        double sn;

        switch (q->shape) {
        case ORACLE_COSINE:
            /* (a/2)(1 - cos(2 pi xi/b)) = a sin^2(pi xi/b), no cancellation */
            if (xi > 0.0 && xi < q->width) {
                sn = sin(pi * xi / q->width);
                r -= q->depth * sn * sn;
            }
            break;
        case ORACLE_HALF_SINE:
            if (xi > 0.0 && xi < q->width)
                r -= q->depth * sin(pi * xi / q->width);
            break;
        case ORACLE_PROFILE:
            r += profile_at(q, xi + q->x[0]);
            break;
        }
    }
    return r;
}

/*
 * dr/dx at x of the piece that xref lies on (xref in [start, end) of a
 * shaped irregularity, or in [x_k, x_k+1) of a profile segment), the
 * piece's formula extended continuously to x; 0 when xref is on none.
 */
static double road_slope(const struct oracle_irregularity *irr, size_t nirr,
                         double x, double xref)
{
    double g = 0.0;
    size_t k;

    for (k = 0; k < nirr; k++) {
        const struct oracle_irregularity *q = &irr[k];
        double xi = x - q->offset, xr = xref - q->offset;

        switch (q->shape) {
        case ORACLE_COSINE:
            /* d/dx [-a sin^2(pi x/b)] = -a (pi/b) sin(2 pi x/b) */
            if (xr >= 0.0 && xr < q->width)
                g -= q->depth * (pi / q->width) * sin(two_pi * xi / q->width);
            break;
        case ORACLE_HALF_SINE:
            if (xr >= 0.0 && xr < q->width)
                g -= q->depth * (pi / q->width) * cos(pi * xi / q->width);
            break;
        case ORACLE_PROFILE: {
            double s = xr + q->x[0];
            size_t lo = 0, hi = q->npoints - 1;

            if (!(s >= q->x[0] && s < q->x[hi]))
                break;
            while (hi - lo > 1) {
                size_t mid = lo + (hi - lo) / 2;

                if (q->x[mid] <= s)
                    lo = mid;
                else
                    hi = mid;
            }
            g += (q->r[hi] - q->r[lo]) / (q->x[hi] - q->x[lo]);
            break;
        }
        }
    }
    return g;
}

/*
 * bu = B u(t) + E u'(t), with u_s(t) = r(v t - l_s) and u' its slope on the
 * piece of time tref (the segment's midpoint); u (2m) is scratch.
 */
static void input(const struct system *sys, double t, double tref, double *u,
                  double *bu)
{
    size_t i, s, m = sys->m;
    double *du = u + m;

    for (s = 0; s < m; s++) {
        u[s] = road(sys->irr, sys->nirr, sys->speed * t - sys->l[s]);
        du[s] = sys->E == NULL
                    ? 0.0
                    : sys->speed * road_slope(sys->irr, sys->nirr,
                                              sys->speed * t - sys->l[s],
                                              sys->speed * tref - sys->l[s]);
    }
    for (i = 0; i < sys->n; i++) {
        double acc = 0.0;

        for (s = 0; s < m; s++) {
            acc += sys->B[i * m + s] * u[s];
            if (sys->E != NULL)
                acc += sys->E[i * m + s] * du[s];
        }
        bu[i] = acc;
    }
}

/* F = -K_int (S_v z - u(t)) - C_int (S_v z' - u'(t+)) into f (m); sys->work
 * (2m) is used as scratch.                                                 */
static void forces_at(const struct system *sys, const double *x, double t,
                      double *f)
{
    size_t n = sys->n, m = sys->m, p, q, i;
    double *d = sys->work, *dv = sys->work + m;

    for (q = 0; q < m; q++) {
        double acc = 0.0, accv = 0.0, xq = sys->speed * t - sys->l[q];

        for (i = 0; i < n; i++) {
            acc += sys->Sv[q * n + i] * x[i];
            accv += sys->Sv[q * n + i] * x[n + i];
        }
        d[q] = acc - road(sys->irr, sys->nirr, xq);
        dv[q] =
            sys->Cint == NULL
                ? 0.0
                : accv - sys->speed * road_slope(sys->irr, sys->nirr, xq, xq);
    }
    for (p = 0; p < m; p++) {
        double acc = 0.0;

        for (q = 0; q < m; q++) {
            acc += sys->Kint[p * m + q] * d[q];
            if (sys->Cint != NULL)
                acc += sys->Cint[p * m + q] * dv[q];
        }
        f[p] = -acc; /* the tyre's load on the road: -F_c */
    }
}

/* ---- integrator ---------------------------------------------------------- */

/* xd = [z'; -A z - D z' + bu] for x = [z; z'].                             */
static void rhs(const struct system *sys, const double *x, const double *bu,
                double *xd)
{
    size_t n = sys->n, i, j;

    for (i = 0; i < n; i++) {
        const double *a = &sys->A[i * n];
        double acc = 0.0;

        for (j = 0; j < n; j++)
            acc += a[j] * x[j];
        if (sys->D != NULL) {
            const double *dd = &sys->D[i * n];

            for (j = 0; j < n; j++)
                acc += dd[j] * x[n + j];
        }
        xd[i] = x[n + i];
        xd[n + i] = bu[i] - acc;
    }
}

/*
 * One classical RK4 step of length h from x, where bu0, bum, bu1 are B u at
 * the start, middle and end of the step.  k is scratch of 5 * 2n.
 */
static void rk4_step(const struct system *sys, double *x, double h,
                     const double *bu0, const double *bum, const double *bu1,
                     double *k)
{
    size_t dim = 2 * sys->n, i;
    double *k1 = k, *k2 = k + dim, *k3 = k + 2 * dim, *k4 = k + 3 * dim;
    double *y = k + 4 * dim;

    rhs(sys, x, bu0, k1);
    for (i = 0; i < dim; i++)
        y[i] = x[i] + 0.5 * h * k1[i];
    rhs(sys, y, bum, k2);
    for (i = 0; i < dim; i++)
        y[i] = x[i] + 0.5 * h * k2[i];
    rhs(sys, y, bum, k3);
    for (i = 0; i < dim; i++)
        y[i] = x[i] + h * k3[i];
    rhs(sys, y, bu1, k4);
    for (i = 0; i < dim; i++)
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/*
 * Integrates from rest at t = 0 and writes F at ts[0..nt-1] (ascending, >= 0)
 * into f[k * m + p].  The step boundaries are the break points brk[0..nb-1]
 * (sorted) and the sample times; each segment between consecutive boundaries
 * gets refine * ceil(length / max_step) equal steps.
 */
static int integrate(const struct system *sys, const double *brk, size_t nb,
                     const double *ts, size_t nt, double max_step,
                     unsigned refine, double *f)
{
    size_t n = sys->n, m = sys->m, dim = 2 * n, ib = 0, is = 0;
    double *x, *k, *u, *bu0, *bum, *bu1, *tmp;
    double tc = 0.0;

    x = calloc(dim * 6 + 3 * n + 2 * m, sizeof(*x));
    if (!x)
        return -1;
    k = x + dim;
    bu0 = k + 5 * dim;
    bum = bu0 + n;
    bu1 = bum + n;
    u = bu1 + n;

    for (;;) {
        double tn, len, steps, tm;
        size_t ns, j;

        while (is < nt && ts[is] <= tc) {
            forces_at(sys, x, tc, &f[is * m]);
            is++;
        }
        if (is == nt)
            break;
        tn = ts[is];
        while (ib < nb && brk[ib] <= tc)
            ib++;
        if (ib < nb && brk[ib] < tn)
            tn = brk[ib];

        len = tn - tc;
        steps = ceil(len / max_step);
        if (steps < 1.0)
            steps = 1.0;
        ns = (size_t)steps * refine;
        /* The slope of the pieces this segment lies on: its midpoint's. */
        tm = 0.5 * (tc + tn);
        input(sys, tc, tm, u, bu0);
        for (j = 0; j < ns; j++) {
            /* Times from the segment start, so no drift accumulates. */
            double t0 = tc + len * (double)j / (double)ns;
            double t1 =
                j + 1 == ns ? tn : tc + len * (double)(j + 1) / (double)ns;

            input(sys, 0.5 * (t0 + t1), tm, u, bum);
            input(sys, t1, tm, u, bu1);
            rk4_step(sys, x, t1 - t0, bu0, bum, bu1, k);
            tmp = bu0;
            bu0 = bu1;
            bu1 = tmp;
        }
        tc = tn;
    }
    free(x);
    return 0;
}

/*
 * The integration the oracle trusts: plain RK4, or (by default) Richardson
 * extrapolation of the runs at max_step and max_step / 2.
 */
static int integrate_best(const struct system *sys, const double *brk,
                          size_t nb, const double *ts, size_t nt,
                          double max_step, double *f)
{
#if ORACLE_RICHARDSON
    double *fh;
    size_t i;

    if (integrate(sys, brk, nb, ts, nt, max_step, 2, f))
        return -1;
    fh = malloc(nt * sys->m * sizeof(*fh));
    if (!fh)
        return -1;
    if (integrate(sys, brk, nb, ts, nt, max_step, 1, fh)) {
        free(fh);
        return -1;
    }
    for (i = 0; i < nt * sys->m; i++)
        f[i] = (16.0 * f[i] - fh[i]) / 15.0;
    free(fh);
    return 0;
#else
    return integrate(sys, brk, nb, ts, nt, max_step, 1, f);
#endif
}

/* ---- set-up -------------------------------------------------------------- */

static int is_finite(double a)
{
    return isfinite(a) != 0;
}

static int check_vehicle(const struct oracle_vehicle *veh)
{
    size_t s, i;

    if (!veh || veh->n == 0 || veh->m == 0 || !veh->M || !veh->K || !veh->Sv ||
        !veh->Kint || !veh->l)
        return -1;
    for (i = 0; i < veh->n * veh->n; i++)
        if (!is_finite(veh->M[i]) || !is_finite(veh->K[i]))
            return -1;
    for (i = 0; i < veh->m * veh->n; i++)
        if (!is_finite(veh->Sv[i]))
            return -1;
    for (i = 0; i < veh->m * veh->m; i++)
        if (!is_finite(veh->Kint[i]))
            return -1;
    for (s = 0; s < veh->m; s++)
        if (!is_finite(veh->l[s]) || veh->l[s] < 0.0)
            return -1;
    if ((veh->C == NULL) != (veh->Cint == NULL))
        return -1;
    for (i = 0; veh->C != NULL && i < veh->n * veh->n; i++)
        if (!is_finite(veh->C[i]))
            return -1;
    for (i = 0; veh->Cint != NULL && i < veh->m * veh->m; i++)
        if (!is_finite(veh->Cint[i]))
            return -1;
    return 0;
}

static int check_irregularities(const struct oracle_irregularity *irr,
                                size_t nirr)
{
    size_t k, i;

    if (nirr > 0 && !irr)
        return -1;
    for (k = 0; k < nirr; k++) {
        const struct oracle_irregularity *q = &irr[k];

        if (!is_finite(q->offset) || q->offset < 0.0)
            return -1;
        switch (q->shape) {
        case ORACLE_COSINE:
        case ORACLE_HALF_SINE:
            if (!is_finite(q->depth) || !is_finite(q->width) || q->width <= 0.0)
                return -1;
            break;
        case ORACLE_PROFILE:
            if (q->npoints < 2 || !q->x || !q->r)
                return -1;
            /* Ends must be zero: r is continuous, so are the RK4 inputs. */
            if (q->r[0] != 0.0 || q->r[q->npoints - 1] != 0.0)
                return -1;
            for (i = 0; i < q->npoints; i++)
                if (!is_finite(q->x[i]) || !is_finite(q->r[i]) ||
                    (i > 0 && !(q->x[i] > q->x[i - 1])))
                    return -1;
            break;
        default:
            return -1;
        }
    }
    return 0;
}

/* Shortest passage of one contact over one irregularity or segment, s.     */
static double shortest_passage(const struct oracle_irregularity *irr,
                               size_t nirr, double speed)
{
    double dx = INFINITY;
    size_t k, i;

    for (k = 0; k < nirr; k++) {
        const struct oracle_irregularity *q = &irr[k];

        if (q->shape != ORACLE_PROFILE) {
            dx = fmin(dx, q->width);
            continue;
        }
        dx = fmin(dx, q->x[q->npoints - 1] - q->x[0]);
        for (i = 0; i + 1 < q->npoints; i++)
            dx = fmin(dx, q->x[i + 1] - q->x[i]);
    }
    return dx / speed;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;

    return (x > y) - (x < y);
}

/* All break points of u(t), sorted; *brk is malloc'ed (NULL if none).      */
static int break_points(const struct oracle_vehicle *veh,
                        const struct oracle_irregularity *irr, size_t nirr,
                        double speed, double **brk, size_t *nb)
{
    size_t per = 0, k, s, i, c = 0;
    double *b;

    *brk = NULL;
    *nb = 0;
    for (k = 0; k < nirr; k++)
        per += irr[k].shape == ORACLE_PROFILE ? irr[k].npoints : 2;
    if (per == 0)
        return 0;
    b = malloc(per * veh->m * sizeof(*b));
    if (!b)
        return -1;
    for (s = 0; s < veh->m; s++) {
        for (k = 0; k < nirr; k++) {
            const struct oracle_irregularity *q = &irr[k];
            double o = q->offset + veh->l[s];

            if (q->shape != ORACLE_PROFILE) {
                b[c++] = o / speed;
                b[c++] = (o + q->width) / speed;
                continue;
            }
            for (i = 0; i < q->npoints; i++)
                b[c++] = (o + q->x[i] - q->x[0]) / speed;
        }
    }
    qsort(b, c, sizeof(*b), cmp_double);
    *brk = b;
    *nb = c;
    return 0;
}

static void system_free(struct system *sys)
{
    free(sys->A);
    free(sys->B);
    free(sys->D);
    free(sys->E);
    free(sys->work);
}

/* A = M^{-1} K and B = M^{-1} S_v^T K_int from one Cholesky of M.          */
static int system_init(struct system *sys, const struct oracle_vehicle *veh,
                       const struct oracle_irregularity *irr, size_t nirr,
                       double speed)
{
    size_t n = veh->n, m = veh->m, i, j, s;
    double *L;
    int ok = -1;

    memset(sys, 0, sizeof(*sys));
    sys->n = n;
    sys->m = m;
    sys->Sv = veh->Sv;
    sys->Kint = veh->Kint;
    sys->Cint = veh->Cint;
    sys->l = veh->l;
    sys->irr = irr;
    sys->nirr = nirr;
    sys->speed = speed;

    L = malloc(n * n * sizeof(*L));
    sys->A = malloc(n * n * sizeof(*sys->A));
    sys->B = calloc(n * m, sizeof(*sys->B));
    sys->work = malloc(2 * m * sizeof(*sys->work));
    if (veh->C != NULL) {
        sys->D = malloc(n * n * sizeof(*sys->D));
        sys->E = calloc(n * m, sizeof(*sys->E));
    }
    if (!L || !sys->A || !sys->B || !sys->work ||
        (veh->C != NULL && (!sys->D || !sys->E)))
        goto out;
    if (veh->C != NULL) {
        memcpy(sys->D, veh->C, n * n * sizeof(*sys->D));
        for (i = 0; i < n; i++)
            for (j = 0; j < m; j++)
                for (s = 0; s < m; s++)
                    sys->E[i * m + j] +=
                        veh->Sv[s * n + i] * veh->Cint[s * m + j];
    }
    memcpy(L, veh->M, n * n * sizeof(*L));
    memcpy(sys->A, veh->K, n * n * sizeof(*sys->A));
    /* B = S_v^T K_int before the solve. */
    for (i = 0; i < n; i++)
        for (j = 0; j < m; j++)
            for (s = 0; s < m; s++)
                sys->B[i * m + j] += veh->Sv[s * n + i] * veh->Kint[s * m + j];

    if (LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'L', (lapack_int)n, L,
                       (lapack_int)n) != 0)
        goto out; /* M not SPD */
    if (LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', (lapack_int)n, (lapack_int)n, L,
                       (lapack_int)n, sys->A, (lapack_int)n) != 0)
        goto out;
    if (LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', (lapack_int)n, (lapack_int)m, L,
                       (lapack_int)n, sys->B, (lapack_int)m) != 0)
        goto out;
    if (sys->D != NULL &&
        (LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', (lapack_int)n, (lapack_int)n, L,
                        (lapack_int)n, sys->D, (lapack_int)n) != 0 ||
         LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', (lapack_int)n, (lapack_int)m, L,
                        (lapack_int)n, sys->E, (lapack_int)m) != 0))
        goto out;
    ok = 0;
out:
    free(L);
    if (ok)
        system_free(sys);
    return ok;
}

/* ||M^{-1} C||_inf, or 0 for an undamped vehicle.                          */
static double damping_rate(const struct system *sys)
{
    double norm = 0.0;
    size_t i, j, n = sys->n;

    for (i = 0; sys->D != NULL && i < n; i++) {
        double row = 0.0;

        for (j = 0; j < n; j++)
            row += fabs(sys->D[i * n + j]);
        norm = fmax(norm, row);
    }
    return norm;
}

/* Guards against plans that would run for hours (or overflow size_t).      */
static int plan_ok(double t_end, double max_step, size_t nbounds)
{
    double steps = t_end / max_step + (double)nbounds;

    return is_finite(steps) && steps * 2.0 <= MAX_TOTAL_STEPS ? 0 : -1;
}

/* ---- public -------------------------------------------------------------- */

int oracle_forces(const struct oracle_vehicle *veh,
                  const struct oracle_irregularity *irr, size_t nirr,
                  double speed, const double *t, size_t nt, double max_step,
                  double *f)
{
    struct system sys;
    double *brk = NULL;
    size_t nb, k, i, j;
    int ret = -1;

    if (check_vehicle(veh) || check_irregularities(irr, nirr) ||
        !is_finite(speed) || speed <= 0.0 || !t || !f || nt == 0 ||
        !is_finite(max_step) || max_step < 0.0)
        return -1;
    for (k = 0; k < nt; k++)
        if (!is_finite(t[k]) || t[k] < 0.0 || (k > 0 && t[k] < t[k - 1]))
            return -1;
    if (system_init(&sys, veh, irr, nirr, speed))
        return -1;

    if (max_step == 0.0) {
        /* omega_max^2 <= ||M^{-1} K||_inf: a bound, not an eigen-solve. */
        double norm = 0.0;

        for (i = 0; i < veh->n; i++) {
            double row = 0.0;

            for (j = 0; j < veh->n; j++)
                row += fabs(sys.A[i * veh->n + j]);
            norm = fmax(norm, row);
        }
        max_step = shortest_passage(irr, nirr, speed) / STEPS_PER_SCALE;
        if (norm > 0.0)
            max_step = fmin(max_step, two_pi / sqrt(norm) / STEPS_PER_SCALE);
        if (damping_rate(&sys) > 0.0)
            max_step =
                fmin(max_step, 1.0 / damping_rate(&sys) / STEPS_PER_SCALE);
        if (!is_finite(max_step)) /* no input, no stiffness: any step will do */
            max_step = fmax(t[nt - 1], 1.0);
    }

    if (break_points(veh, irr, nirr, speed, &brk, &nb) ||
        plan_ok(t[nt - 1], max_step, nb + nt))
        goto out;
    ret = integrate_best(&sys, brk, nb, t, nt, max_step, f);
out:
    free(brk);
    system_free(&sys);
    return ret;
}

int oracle_fit(const struct oracle_vehicle *veh,
               const struct oracle_irregularity *irr, size_t nirr, double speed,
               const double *omega, size_t nfreq, double t_free,
               const struct oracle_options *opt, double complex *c,
               double *residual)
{
    struct system sys;
    double *brk = NULL, *ts = NULL, *fs = NULL, *a = NULL, *b = NULL;
    lapack_int *jpvt = NULL, rank = 0;
    size_t nb, ns, nc = 2 * nfreq, m, k, j, p;
    double wmax = 0.0, max_step, window, steps, fpeak, rmax;
    int ret = -1;

    if (check_vehicle(veh) || check_irregularities(irr, nirr) ||
        !is_finite(speed) || speed <= 0.0 || !omega || nfreq == 0 ||
        !is_finite(t_free) || t_free < 0.0 || !opt || !c ||
        !is_finite(opt->window) || opt->window <= 0.0 ||
        !is_finite(opt->max_step) || opt->max_step < 0.0)
        return -1;
    for (j = 0; j < nfreq; j++) {
        if (!is_finite(omega[j]) || omega[j] <= 0.0)
            return -1;
        wmax = fmax(wmax, omega[j]);
    }
    m = veh->m;
    window = opt->window;

    max_step = opt->max_step;
    if (max_step == 0.0)
        max_step = fmin(two_pi / wmax, shortest_passage(irr, nirr, speed)) /
                   STEPS_PER_SCALE;

    /* Uniform samples t_free + window * k / (ns - 1), k = 0..ns-1. */
    steps = ceil(window / (two_pi / wmax / SAMPLES_PER_PERIOD));
    if (!is_finite(steps) || steps > 1e9)
        return -1;
    ns = (size_t)steps + 1;
    if (ns < 4 * nfreq)
        ns = 4 * nfreq;

    if (system_init(&sys, veh, irr, nirr, speed))
        return -1;
    ts = malloc(ns * sizeof(*ts));
    fs = malloc(ns * m * sizeof(*fs));
    a = malloc(ns * nc * sizeof(*a));
    b = malloc(ns * m * sizeof(*b));
    jpvt = calloc(nc, sizeof(*jpvt));
    if (!ts || !fs || !a || !b || !jpvt)
        goto out;
    for (k = 0; k < ns; k++)
        ts[k] = t_free + window * (double)k / (double)(ns - 1);
    ts[ns - 1] = t_free + window;

    if (break_points(veh, irr, nirr, speed, &brk, &nb) ||
        plan_ok(t_free + window, max_step, nb + ns) ||
        integrate_best(&sys, brk, nb, ts, ns, max_step, fs))
        goto out;

    /*
     * Column-major design matrix: column 2j is cos(w_j tau), column 2j+1 is
     * -sin(w_j tau), tau = t - t_free, so that the solution rows 2j, 2j+1 of
     * contact p are A_jp and B_jp.
     */
    for (j = 0; j < nfreq; j++) {
        for (k = 0; k < ns; k++) {
            double ph = omega[j] * (ts[k] - t_free);

            a[2 * j * ns + k] = cos(ph);
            a[(2 * j + 1) * ns + k] = -sin(ph);
        }
    }
    fpeak = 0.0;
    for (p = 0; p < m; p++) {
        for (k = 0; k < ns; k++) {
            b[p * ns + k] = fs[k * m + p];
            fpeak = fmax(fpeak, fabs(fs[k * m + p]));
        }
    }
    if (LAPACKE_dgelsy(LAPACK_COL_MAJOR, (lapack_int)ns, (lapack_int)nc,
                       (lapack_int)m, a, (lapack_int)ns, b, (lapack_int)ns,
                       jpvt, FIT_RCOND, &rank) != 0 ||
        rank < (lapack_int)nc)
        goto out; /* singular fit: frequencies not resolved */

    /* Residual, re-evaluating the basis (a was overwritten by the QR). */
    rmax = 0.0;
    for (p = 0; p < m; p++) {
        for (k = 0; k < ns; k++) {
            double model = 0.0, tau = ts[k] - t_free;

            for (j = 0; j < nfreq; j++)
                model += b[p * ns + 2 * j] * cos(omega[j] * tau) -
                         b[p * ns + 2 * j + 1] * sin(omega[j] * tau);
            rmax = fmax(rmax, fabs(fs[k * m + p] - model));
        }
    }
    for (j = 0; j < nfreq; j++)
        for (p = 0; p < m; p++)
            c[j * m + p] = b[p * ns + 2 * j] + I * b[p * ns + 2 * j + 1];
    if (residual)
        *residual = fpeak > 0.0 ? rmax / fpeak : (rmax > 0.0 ? INFINITY : 0.0);
    ret = 0;
out:
    free(brk);
    free(ts);
    free(fs);
    free(a);
    free(b);
    free(jpvt);
    system_free(&sys);
    return ret;
}

/*
 * Column j0 (and j0 + 1 for a pair) of the decaying basis at tau:
 * e^{s tau} cos(w tau) and -e^{s tau} sin(w tau) for lambda = s + i w, w > 0,
 * or e^{s tau} alone for a real lambda, so that Re[c e^{lambda tau}] is
 * Re(c) col0 + Im(c) col1.
 */
static void decaying_basis(double complex lambda, double tau, double *c0,
                           double *c1)
{
    double e = exp(creal(lambda) * tau), w = cimag(lambda);

    *c0 = e * cos(w * tau);
    *c1 = -e * sin(w * tau);
}

int oracle_fit_decaying(const struct oracle_vehicle *veh,
                        const struct oracle_irregularity *irr, size_t nirr,
                        double speed, const double complex *lambda, size_t nlam,
                        double t_free, const struct oracle_options *opt,
                        double complex *c, double *residual)
{
    struct system sys;
    double *brk = NULL, *ts = NULL, *fs = NULL, *a = NULL, *b = NULL;
    lapack_int *jpvt = NULL, rank = 0;
    size_t *col = NULL, nb, ns, nc = 0, m, k, j, p;
    double scale = INFINITY, max_step, window, steps, fpeak, rmax;
    int ret = -1;

    if (check_vehicle(veh) || check_irregularities(irr, nirr) ||
        !is_finite(speed) || speed <= 0.0 || !lambda || nlam == 0 ||
        !is_finite(t_free) || t_free < 0.0 || !opt || !c ||
        !is_finite(opt->window) || opt->window <= 0.0 ||
        !is_finite(opt->max_step) || opt->max_step < 0.0)
        return -1;
    for (j = 0; j < nlam; j++) {
        double s = creal(lambda[j]), w = cimag(lambda[j]);

        if (!is_finite(s) || !is_finite(w) || w < 0.0 || s > 0.0 ||
            (s == 0.0 && w == 0.0))
            return -1;
        if (w > 0.0)
            scale = fmin(scale, two_pi / w);
        if (s < 0.0)
            scale = fmin(scale, -1.0 / s);
        nc += w > 0.0 ? 2 : 1;
    }
    m = veh->m;
    window = opt->window;
    if (system_init(&sys, veh, irr, nirr, speed))
        return -1;

    max_step = opt->max_step;
    if (max_step == 0.0) {
        max_step = fmin(scale, shortest_passage(irr, nirr, speed));
        if (damping_rate(&sys) > 0.0)
            max_step = fmin(max_step, 1.0 / damping_rate(&sys));
        max_step /= STEPS_PER_SCALE;
    }

    /* Uniform samples t_free + window * k / (ns - 1), k = 0..ns-1. */
    steps = ceil(window / (scale / SAMPLES_PER_PERIOD));
    if (!is_finite(steps) || steps > 1e9) {
        system_free(&sys);
        return -1;
    }
    ns = (size_t)steps + 1;
    if (ns < 4 * nc)
        ns = 4 * nc;

    ts = malloc(ns * sizeof(*ts));
    fs = malloc(ns * m * sizeof(*fs));
    a = malloc(ns * nc * sizeof(*a));
    b = malloc(ns * m * sizeof(*b));
    jpvt = calloc(nc, sizeof(*jpvt));
    col = malloc(nlam * sizeof(*col));
    if (!ts || !fs || !a || !b || !jpvt || !col)
        goto out;
    for (k = 0; k < ns; k++)
        ts[k] = t_free + window * (double)k / (double)(ns - 1);
    ts[ns - 1] = t_free + window;

    if (break_points(veh, irr, nirr, speed, &brk, &nb) ||
        plan_ok(t_free + window, max_step, nb + ns) ||
        integrate_best(&sys, brk, nb, ts, ns, max_step, fs))
        goto out;

    /* Column-major design matrix, one or two columns per lambda. */
    for (j = 0, nc = 0; j < nlam; j++) {
        bool pair = cimag(lambda[j]) > 0.0;

        col[j] = nc;
        for (k = 0; k < ns; k++) {
            double c0, c1;

            decaying_basis(lambda[j], ts[k] - t_free, &c0, &c1);
            a[nc * ns + k] = c0;
            if (pair)
                a[(nc + 1) * ns + k] = c1;
        }
        nc += pair ? 2 : 1;
    }
    fpeak = 0.0;
    for (p = 0; p < m; p++) {
        for (k = 0; k < ns; k++) {
            b[p * ns + k] = fs[k * m + p];
            fpeak = fmax(fpeak, fabs(fs[k * m + p]));
        }
    }
    if (LAPACKE_dgelsy(LAPACK_COL_MAJOR, (lapack_int)ns, (lapack_int)nc,
                       (lapack_int)m, a, (lapack_int)ns, b, (lapack_int)ns,
                       jpvt, FIT_RCOND, &rank) != 0 ||
        rank < (lapack_int)nc)
        goto out; /* singular fit: the modes are not resolved */

    rmax = 0.0;
    for (p = 0; p < m; p++) {
        for (k = 0; k < ns; k++) {
            double model = 0.0, tau = ts[k] - t_free;

            for (j = 0; j < nlam; j++) {
                double c0, c1;

                decaying_basis(lambda[j], tau, &c0, &c1);
                model += b[p * ns + col[j]] * c0;
                if (cimag(lambda[j]) > 0.0)
                    model += b[p * ns + col[j] + 1] * c1;
            }
            rmax = fmax(rmax, fabs(fs[k * m + p] - model));
        }
    }
    for (j = 0; j < nlam; j++)
        for (p = 0; p < m; p++)
            c[j * m + p] =
                b[p * ns + col[j]] +
                (cimag(lambda[j]) > 0.0 ? I * b[p * ns + col[j] + 1] : 0.0);
    if (residual)
        *residual = fpeak > 0.0 ? rmax / fpeak : (rmax > 0.0 ? INFINITY : 0.0);
    ret = 0;
out:
    free(brk);
    free(ts);
    free(fs);
    free(a);
    free(b);
    free(jpvt);
    free(col);
    system_free(&sys);
    return ret;
}

/* ---- the road, for the other integrators of tests/oracle ----------------- */

double oracle_road(const struct oracle_irregularity *irr, size_t nirr, double x)
{
    return road(irr, nirr, x);
}

double oracle_road_slope(const struct oracle_irregularity *irr, size_t nirr,
                         double x, double xref)
{
    return road_slope(irr, nirr, x, xref);
}

int oracle_check_irregularities(const struct oracle_irregularity *irr,
                                size_t nirr)
{
    return check_irregularities(irr, nirr);
}

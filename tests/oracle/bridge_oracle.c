/*
 * bridge_oracle.c: the independent time-domain reference for bridges (see
 * bridge_oracle.h for the interface and the equations).
 *
 * Why it is built this way
 *
 *   - One first-order system x = [z; z'; q; q'] (2n + 2N), vehicle and
 *     beam together, in both interactions: uncoupled, the vehicle's road
 *     does not see q and the beam is merely forced by P(t); coupled, the
 *     road under a contact on the span is r - w.  The vehicle's matrices
 *     A = M^{-1} K, D = M^{-1} C, B = M^{-1} S_v^T K_int and E = M^{-1} S_v^T
 *     C_int come from one Cholesky factorisation of M, as in oracle.c.
 *
 *   - Events.  The right-hand side is smooth between: a contact entering or
 *     leaving the span (the forcing switches on or off, and coupled, the
 *     road's slope jumps by the deck's slope at the support), entering or
 *     leaving an irregularity, a profile knot.  Every event and every sample
 *     is a step boundary; each piece between two boundaries gets refine x
 *     ceil(length / max_step) equal steps, and every stage of every step in
 *     the piece takes the pieces (on the span or not, which segment of the
 *     road) that the piece's midpoint lies on, continued smoothly to its
 *     ends.  So no step straddles a kink and RK4 keeps its order.
 *
 *   - Richardson extrapolation: the crossing is run at refine 1 and 2 (the
 *     same boundaries), and the samples are combined as (16 y_{h/2} - y_h) /
 *     15, which removes the h^4 term of the global error.  Measured on
 *     MATH.md's rows 1 and 4 (half car, 10 m at 14 Hz and 25 m at 4 Hz, 5
 *     modes), largest midspan difference over the samples relative to the
 *     peak, against a run at 2.5e-5 s: 8e-12 at a step of 1e-4 s (1/28 of
 *     the 350 Hz fifth mode's period), 6e-10 at 2.5e-4 s, 4e-13 at 5e-5 s;
 *     the default (1/50 of the shortest scale) is 1e-12 or better.
 *
 *   - The static loads by one Cholesky solve with K (LAPACKE dposv), from
 *     the caller's gravity flags: nothing from the engine.
 *
 *   - A sample that coincides with an event (within 1e-12 s) is the event;
 *     the state is continuous, so the midspan deflection there is the same
 *     on both sides.
 */
#include "bridge_oracle.h"

#include <lapacke.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

static const double pi = 3.141592653589793238462643383279;
static const double two_pi = 6.283185307179586476925286766559;

/* Steps per shortest period or passage for the default max_step. */
#define STEPS_PER_SCALE 50.0
/* Refuse plans beyond this many RK4 steps (both runs, both crossings). */
#define MAX_STEPS 2e9
/* Boundaries closer than this (s) are one. */
#define EVENT_EPS 1e-12

struct bsys {
    size_t n, m, N;
    double *A, *B, *D, *E; /* n x n, n x m, n x n or NULL, n x m or NULL */
    const double *Sv, *Kint, *Cint, *l;
    double *fst; /* m static loads */
    const struct oracle_irregularity *irr;
    size_t nirr;
    double v, x0, L, mu, zeta, w1;
    bool coupled;
    /* scratch */
    double *u, *ud, *P, *sn, *cs; /* m, m, m, m x N, m x N */
    bool *on;                     /* m                      */
};

static int is_finite(double a)
{
    return isfinite(a) != 0;
}

static void bsys_free(struct bsys *s)
{
    free(s->A);
    free(s->B);
    free(s->D);
    free(s->E);
    free(s->fst);
    free(s->u);
    free(s->on);
    memset(s, 0, sizeof(*s));
}

/* K z = g M e solved by Cholesky, then F = K_int S_v z. */
int oracle_static_loads(const struct oracle_vehicle *veh,
                        const unsigned char *gravity, double *f)
{
    size_t n, m, i, j, p, q;
    double *K, *rhs, *sz;
    int ret = -1;

    if (!veh || !gravity || !f || !veh->M || !veh->K || !veh->Sv ||
        !veh->Kint || veh->n == 0 || veh->m == 0)
        return -1;
    n = veh->n;
    m = veh->m;
    K = malloc(n * n * sizeof(*K));
    rhs = calloc(n, sizeof(*rhs));
    sz = calloc(m, sizeof(*sz));
    if (!K || !rhs || !sz)
        goto out;
    memcpy(K, veh->K, n * n * sizeof(*K));
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            if (gravity[j])
                rhs[i] += ORACLE_GRAVITY * veh->M[i * n + j];
    if (LAPACKE_dposv(LAPACK_ROW_MAJOR, 'L', (lapack_int)n, 1, K, (lapack_int)n,
                      rhs, 1) != 0)
        goto out;
    for (p = 0; p < m; p++)
        for (i = 0; i < n; i++)
            sz[p] += veh->Sv[p * n + i] * rhs[i];
    for (p = 0; p < m; p++) {
        double acc = 0.0;

        for (q = 0; q < m; q++)
            acc += veh->Kint[p * m + q] * sz[q];
        f[p] = acc;
    }
    ret = 0;
out:
    free(K);
    free(rhs);
    free(sz);
    return ret;
}

static int bsys_init(struct bsys *s, const struct oracle_vehicle *veh,
                     const unsigned char *gravity,
                     const struct oracle_irregularity *irr, size_t nirr,
                     const struct oracle_bridge *b, double speed,
                     enum oracle_interaction which)
{
    size_t n = veh->n, m = veh->m, N = b->modes, i, j, k;
    double *Lc = NULL;
    int ok = -1;

    memset(s, 0, sizeof(*s));
    s->n = n;
    s->m = m;
    s->N = N;
    s->Sv = veh->Sv;
    s->Kint = veh->Kint;
    s->Cint = veh->Cint;
    s->l = veh->l;
    s->irr = irr;
    s->nirr = nirr;
    s->v = speed;
    s->x0 = b->start;
    s->L = b->span;
    s->mu = b->mass_per_length;
    s->zeta = b->damping_ratio;
    s->w1 = b->frequency_hz > 0.0
                ? two_pi * b->frequency_hz
                : (pi / b->span) * (pi / b->span) *
                      sqrt(b->flexural_rigidity / b->mass_per_length);
    s->coupled = which == ORACLE_COUPLED;

    Lc = malloc(n * n * sizeof(*Lc));
    s->A = malloc(n * n * sizeof(*s->A));
    s->B = calloc(n * m, sizeof(*s->B));
    s->fst = malloc(m * sizeof(*s->fst));
    s->u = malloc((3 * m + 2 * m * N) * sizeof(*s->u));
    s->on = calloc(m, sizeof(*s->on));
    if (veh->C) {
        s->D = malloc(n * n * sizeof(*s->D));
        s->E = calloc(n * m, sizeof(*s->E));
    }
    if (!Lc || !s->A || !s->B || !s->fst || !s->u || !s->on ||
        (veh->C && (!s->D || !s->E)))
        goto out;
    s->ud = s->u + m;
    s->P = s->ud + m;
    s->sn = s->P + m;
    s->cs = s->sn + m * N;
    if (oracle_static_loads(veh, gravity, s->fst))
        goto out;
    memcpy(Lc, veh->M, n * n * sizeof(*Lc));
    memcpy(s->A, veh->K, n * n * sizeof(*s->A));
    for (i = 0; i < n; i++)
        for (j = 0; j < m; j++)
            for (k = 0; k < m; k++) {
                s->B[i * m + j] += veh->Sv[k * n + i] * veh->Kint[k * m + j];
                if (veh->C)
                    s->E[i * m + j] +=
                        veh->Sv[k * n + i] * veh->Cint[k * m + j];
            }
    if (veh->C)
        memcpy(s->D, veh->C, n * n * sizeof(*s->D));
    if (LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'L', (lapack_int)n, Lc,
                       (lapack_int)n) != 0 ||
        LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', (lapack_int)n, (lapack_int)n, Lc,
                       (lapack_int)n, s->A, (lapack_int)n) != 0 ||
        LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', (lapack_int)n, (lapack_int)m, Lc,
                       (lapack_int)n, s->B, (lapack_int)m) != 0)
        goto out;
    if (veh->C &&
        (LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', (lapack_int)n, (lapack_int)n, Lc,
                        (lapack_int)n, s->D, (lapack_int)n) != 0 ||
         LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', (lapack_int)n, (lapack_int)m, Lc,
                        (lapack_int)n, s->E, (lapack_int)m) != 0))
        goto out;
    ok = 0;
out:
    free(Lc);
    if (ok)
        bsys_free(s);
    return ok;
}

/*
 * xd = f(t, x) for x = [z; z'; q; q'], with the pieces (on the span, road
 * segment) of time tm.
 */
static void rhs(struct bsys *s, double t, double tm, const double *x,
                double *xd)
{
    size_t n = s->n, m = s->m, N = s->N, i, j, p, q, k;
    const double *z = x, *zd = x + n, *qq = x + 2 * n, *qd = x + 2 * n + N;
    double *zdd = xd + n, *qdd = xd + 2 * n + N;
    double kL = pi / s->L, scale = 2.0 / (s->mu * s->L);

    for (p = 0; p < m; p++) {
        double xp = s->v * t - s->l[p], xm = s->v * tm - s->l[p];
        double xi = xp - s->x0, xim = xm - s->x0;

        s->on[p] = xim >= 0.0 && xim <= s->L;
        s->u[p] = oracle_road(s->irr, s->nirr, xp);
        s->ud[p] = s->v * oracle_road_slope(s->irr, s->nirr, xp, xm);
        if (!s->on[p])
            continue;
        for (k = 0; k < N; k++) {
            double a = (double)(k + 1) * kL * xi;

            s->sn[p * N + k] = sin(a);
            s->cs[p * N + k] = cos(a);
        }
        if (s->coupled) {
            double w = 0.0, wd = 0.0;

            for (k = 0; k < N; k++) {
                w += qq[k] * s->sn[p * N + k];
                wd += qd[k] * s->sn[p * N + k] +
                      s->v * qq[k] * (double)(k + 1) * kL * s->cs[p * N + k];
            }
            s->u[p] -= w;
            s->ud[p] -= wd;
        }
    }
    /* P = F_static + K_int (u - S_v z) + C_int (u' - S_v z'). */
    for (p = 0; p < m; p++) {
        double acc = s->fst[p];

        for (q = 0; q < m; q++) {
            double sz = 0.0, szd = 0.0;

            for (i = 0; i < n; i++) {
                sz += s->Sv[q * n + i] * z[i];
                szd += s->Sv[q * n + i] * zd[i];
            }
            acc += s->Kint[p * m + q] * (s->u[q] - sz);
            if (s->Cint)
                acc += s->Cint[p * m + q] * (s->ud[q] - szd);
        }
        s->P[p] = acc;
    }
    for (i = 0; i < n; i++) {
        double acc = 0.0;

        for (j = 0; j < n; j++) {
            acc -= s->A[i * n + j] * z[j];
            if (s->D)
                acc -= s->D[i * n + j] * zd[j];
        }
        for (p = 0; p < m; p++) {
            acc += s->B[i * m + p] * s->u[p];
            if (s->E)
                acc += s->E[i * m + p] * s->ud[p];
        }
        xd[i] = zd[i];
        zdd[i] = acc;
    }
    for (k = 0; k < N; k++) {
        double wn = (double)((k + 1) * (k + 1)) * s->w1, f = 0.0;

        for (p = 0; p < m; p++)
            if (s->on[p])
                f += s->P[p] * s->sn[p * N + k];
        xd[2 * n + k] = qd[k];
        qdd[k] = scale * f - 2.0 * s->zeta * wn * qd[k] - wn * wn * qq[k];
    }
}

/* w(L/2) = sum_n q_n sin(n pi / 2). */
static double midspan(const struct bsys *s, const double *x)
{
    double w = 0.0;
    size_t k;

    for (k = 0; k < s->N; k += 2)
        w += (k % 4 == 0 ? 1.0 : -1.0) * x[2 * s->n + k];
    return w;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;

    return (x > y) - (x < y);
}

/* Every event time, sorted (malloc'ed). */
static double *events(const struct bsys *s, size_t *ne)
{
    size_t per = 2, k, p, i, c = 0;
    double *e;

    for (k = 0; k < s->nirr; k++)
        per += s->irr[k].shape == ORACLE_PROFILE ? s->irr[k].npoints : 2;
    e = malloc(per * s->m * sizeof(*e));
    if (!e)
        return NULL;
    for (p = 0; p < s->m; p++) {
        e[c++] = (s->x0 + s->l[p]) / s->v;
        e[c++] = (s->x0 + s->L + s->l[p]) / s->v;
        for (k = 0; k < s->nirr; k++) {
            const struct oracle_irregularity *q = &s->irr[k];
            double o = q->offset + s->l[p];

            if (q->shape != ORACLE_PROFILE) {
                e[c++] = o / s->v;
                e[c++] = (o + q->width) / s->v;
                continue;
            }
            for (i = 0; i < q->npoints; i++)
                e[c++] = (o + q->x[i] - q->x[0]) / s->v;
        }
    }
    qsort(e, c, sizeof(*e), cmp_double);
    *ne = c;
    return e;
}

/* One RK4 step of length h from (t, x); k is scratch of 5 dim. */
static void rk4(struct bsys *s, double t, double h, double tm, double *x,
                double *k, size_t dim)
{
    double *k1 = k, *k2 = k + dim, *k3 = k + 2 * dim, *k4 = k + 3 * dim;
    double *y = k + 4 * dim;
    size_t i;

    rhs(s, t, tm, x, k1);
    for (i = 0; i < dim; i++)
        y[i] = x[i] + 0.5 * h * k1[i];
    rhs(s, t + 0.5 * h, tm, y, k2);
    for (i = 0; i < dim; i++)
        y[i] = x[i] + 0.5 * h * k2[i];
    rhs(s, t + 0.5 * h, tm, y, k3);
    for (i = 0; i < dim; i++)
        y[i] = x[i] + h * k3[i];
    rhs(s, t + h, tm, y, k4);
    for (i = 0; i < dim; i++)
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* Integrates one piece [ta, tb] in refine * ceil(len / max_step) steps. */
static size_t piece(struct bsys *s, double ta, double tb, double max_step,
                    unsigned refine, double *x, double *k, size_t dim)
{
    double len = tb - ta, tm = 0.5 * (ta + tb), steps = ceil(len / max_step);
    size_t ns, j;

    if (!(len > 0.0))
        return 0;
    if (steps < 1.0)
        steps = 1.0;
    ns = (size_t)steps * refine;
    for (j = 0; j < ns; j++) {
        double t0 = ta + len * (double)j / (double)ns;
        double t1 = j + 1 == ns ? tb : ta + len * (double)(j + 1) / (double)ns;

        rk4(s, t0, t1 - t0, tm, x, k, dim);
    }
    return ns;
}

/* From rest at ts[0]: w(L/2) at ts[0..nt-1] into w. */
static int integrate(struct bsys *s, const double *ev, size_t ne,
                     const double *ts, size_t nt, double max_step,
                     unsigned refine, double *w, size_t *steps)
{
    size_t dim = 2 * s->n + 2 * s->N, ie = 0, i;
    double *x = calloc(6 * dim, sizeof(*x));

    if (!x)
        return -1;
    w[0] = 0.0;
    for (i = 0; i + 1 < nt; i++) {
        double tc = ts[i], tn = ts[i + 1];

        while (ie < ne && ev[ie] <= tc + EVENT_EPS)
            ie++;
        while (ie < ne && ev[ie] < tn - EVENT_EPS) {
            *steps += piece(s, tc, ev[ie], max_step, refine, x, x + dim, dim);
            tc = ev[ie++];
        }
        *steps += piece(s, tc, tn, max_step, refine, x, x + dim, dim);
        w[i + 1] = midspan(s, x);
    }
    free(x);
    return 0;
}

/* Richardson-extrapolated midspan samples of one road into w. */
static int crossing(struct bsys *s, const double *ts, size_t nt,
                    double max_step, double *w, size_t *steps)
{
    double *ev, *wh = malloc(nt * sizeof(*wh));
    size_t ne = 0, i;
    int ret = -1;

    ev = events(s, &ne);
    if (!ev || !wh)
        goto out;
    if (integrate(s, ev, ne, ts, nt, max_step, 2, w, steps) ||
        integrate(s, ev, ne, ts, nt, max_step, 1, wh, steps))
        goto out;
    for (i = 0; i < nt; i++)
        w[i] = (16.0 * w[i] - wh[i]) / 15.0;
    ret = 0;
out:
    free(ev);
    free(wh);
    return ret;
}

/* The quasi-static midspan deflection of the static loads at time t. */
static double quasi_static(const struct bsys *s, double t)
{
    double w = 0.0;
    size_t p, k;

    for (p = 0; p < s->m; p++) {
        double xi = s->v * t - s->l[p] - s->x0;

        if (!(xi >= 0.0 && xi <= s->L))
            continue;
        for (k = 0; k < s->N; k += 2) {
            double n = (double)(k + 1), wn = n * n * s->w1;

            w += (k % 4 == 0 ? 1.0 : -1.0) * 2.0 * s->fst[p] *
                 sin(n * pi * xi / s->L) / (s->mu * s->L * wn * wn);
        }
    }
    return w;
}

static double vehicle_scale(const struct bsys *s)
{
    double norm = 0.0;
    size_t i, j;

    for (i = 0; i < s->n; i++) {
        double row = 0.0;

        for (j = 0; j < s->n; j++)
            row += fabs(s->A[i * s->n + j]);
        norm = fmax(norm, row);
    }
    return norm > 0.0 ? two_pi / sqrt(norm) : INFINITY;
}

static double passage(const struct oracle_irregularity *irr, size_t nirr,
                      double v)
{
    double dx = INFINITY;
    size_t k, i;

    for (k = 0; k < nirr; k++) {
        if (irr[k].shape != ORACLE_PROFILE) {
            dx = fmin(dx, irr[k].width);
            continue;
        }
        for (i = 0; i + 1 < irr[k].npoints; i++)
            dx = fmin(dx, irr[k].x[i + 1] - irr[k].x[i]);
    }
    return dx / v;
}

static void peak(const double *w, const double *ts, size_t nt, double *max,
                 double *at)
{
    size_t i, best = 0;

    for (i = 1; i < nt; i++)
        if (w[i] > w[best])
            best = i;
    *max = w[best];
    if (at)
        *at = ts[best];
}

void oracle_bridge_free(struct oracle_bridge_result *r)
{
    free(r->time);
    free(r->midspan);
    free(r->quasi_static);
    free(r->smooth_midspan);
    memset(r, 0, sizeof(*r));
}

int oracle_bridge_run(const struct oracle_vehicle *veh,
                      const unsigned char *gravity,
                      const struct oracle_irregularity *irr, size_t nirr,
                      const struct oracle_bridge *b, double speed,
                      enum oracle_interaction which, double max_step,
                      struct oracle_bridge_result *out)
{
    struct oracle_bridge_result r;
    struct bsys s;
    double span, wN, lmax = 0.0, plan;
    size_t p, i, nt;

    if (!out)
        return -1;
    memset(out, 0, sizeof(*out));
    if (!veh || !gravity || !b || veh->n == 0 || veh->m == 0 || !veh->l ||
        (veh->C == NULL) != (veh->Cint == NULL) ||
        oracle_check_irregularities(irr, nirr) || !is_finite(speed) ||
        speed <= 0.0 || !is_finite(max_step) || max_step < 0.0 ||
        !is_finite(b->span) || b->span <= 0.0 ||
        !is_finite(b->mass_per_length) || b->mass_per_length <= 0.0 ||
        b->modes == 0 ||
        (b->frequency_hz > 0.0) == (b->flexural_rigidity > 0.0) ||
        !is_finite(b->damping_ratio) || b->damping_ratio < 0.0 ||
        b->damping_ratio >= 1.0 || !is_finite(b->start) ||
        !is_finite(b->after) || b->after < 0.0 || !is_finite(b->sample_rate) ||
        b->sample_rate <= 0.0)
        return -1;
    for (p = 0; p < veh->m; p++)
        lmax = fmax(lmax, veh->l[p]);
    memset(&r, 0, sizeof(r));
    r.t_start = fmin(0.0, b->start / speed);
    r.t_end = (b->start + b->span + lmax) / speed + b->after;
    span = floor((r.t_end - r.t_start) * b->sample_rate + 1e-9);
    if (!is_finite(span) || span > 1e8)
        return -1;
    nt = (size_t)span + 1;
    if (bsys_init(&s, veh, gravity, irr, nirr, b, speed, which))
        return -1;
    wN = (double)(b->modes * b->modes) * s.w1;
    if (max_step == 0.0)
        max_step = fmin(fmin(two_pi / wN, vehicle_scale(&s)),
                        passage(irr, nirr, speed)) /
                   STEPS_PER_SCALE;
    plan = 3.0 * ((r.t_end - r.t_start) / max_step + (double)nt) * 2.0;
    if (!is_finite(plan) || plan > MAX_STEPS) {
        bsys_free(&s);
        return -1;
    }
    r.samples = nt;
    r.time = malloc(nt * sizeof(*r.time));
    r.midspan = malloc(nt * sizeof(*r.midspan));
    r.quasi_static = malloc(nt * sizeof(*r.quasi_static));
    r.smooth_midspan = malloc(nt * sizeof(*r.smooth_midspan));
    if (!r.time || !r.midspan || !r.quasi_static || !r.smooth_midspan)
        goto fail;
    for (i = 0; i < nt; i++) {
        r.time[i] = r.t_start + (double)i / b->sample_rate;
        r.quasi_static[i] = quasi_static(&s, r.time[i]);
    }
    if (crossing(&s, r.time, nt, max_step, r.midspan, &r.steps))
        goto fail;
    s.nirr = 0;
    if (crossing(&s, r.time, nt, max_step, r.smooth_midspan, &r.steps))
        goto fail;
    peak(r.quasi_static, r.time, nt, &r.static_midspan_deflection, NULL);
    peak(r.midspan, r.time, nt, &r.midspan_deflection, &r.peak_time);
    peak(r.smooth_midspan, r.time, nt, &r.smooth_midspan_deflection, NULL);
    r.dynamic_increment = (r.midspan_deflection - r.static_midspan_deflection) /
                          r.static_midspan_deflection;
    r.smooth_dynamic_increment =
        (r.smooth_midspan_deflection - r.static_midspan_deflection) /
        r.static_midspan_deflection;
    bsys_free(&s);
    *out = r;
    return 0;
fail:
    bsys_free(&s);
    oracle_bridge_free(&r);
    return -1;
}

/*
 * simulate: the exact state transition of the decaying modes for the road
 * input, piece by piece (see simulate.h for the method).
 */
#include "potholed/simulate.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "engine/internal.h"
#include "potholed/damping.h"

/* Below this |z| the phi functions are summed as series (16 terms leave
 * 0.5^16 / 16! = 7e-19 out). */
#define PHI_SERIES 0.5
#define PHI_TERMS  16
/* The passage's samples: per shortest modal period, across the narrowest
 * irregularity (docs/model.md section 5). */
#define PASSAGE_PER_PERIOD 50.0
#define PASSAGE_PER_WIDTH  200.0

void simulate_free(struct ph_sim_result *r)
{
    free(r->time);
    free(r->force);
    free(r->peak_force);
    free(r->peak_time);
    free(r->static_forces);
    free(r->min_total_load);
    free(r->dynamic_load_coefficient);
    free(r->warnings.items);
    memset(r, 0, sizeof(*r));
}

size_t simulate_samples(double duration, double sample_rate)
{
    double x = duration * sample_rate;

    if (!isfinite(x) || x < 0 || x > 1e15)
        return 0;
    /* 0.29 s at 100 Hz is 28.999999999999996: forgive the rounding. */
    return (size_t)floor(x * (1.0 + 1e-12)) + 1;
}

/* Pieces per contact: one per shaped irregularity, segments of profiles. */
size_t pieces_per_contact(const struct ph_road *road)
{
    size_t c = 0;

    for (size_t k = 0; k < road->count; k++)
        c += road->items[k].shape == PH_SHAPE_PROFILE
                 ? road->items[k].npoints - 1
                 : 1;
    return c;
}

double simulate_cost(size_t modes, size_t m, const struct ph_road *road,
                     size_t samples)
{
    double breaks = 2.0 * (double)m * (double)pieces_per_contact(road);

    /* Every interval costs each mode an exponential and each active
     * contact a term (one more exponential for a sinusoid); every sample
     * a sum over the modes. */
    return ((double)samples + breaks) * (double)modes * (2.0 + (double)m) +
           (double)samples * (double)m * (double)m;
}

static int piece_order(const void *a, const void *b)
{
    double x = ((const struct piece *)a)->t0, y = ((const struct piece *)b)->t0;

    return (x > y) - (x < y);
}

int double_order(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;

    return (x > y) - (x < y);
}

/* The pieces of contact at lag l_s / v (sorted), into ci; false when out of
 * memory. */
bool contact_pieces(const struct ph_road *road, double v, double lag,
                    struct contact_input *ci)
{
    size_t c = 0, cap = pieces_per_contact(road);

    ci->p = malloc(cap * sizeof(*ci->p));
    ci->first = 0;
    if (ci->p == NULL)
        return false;
    for (size_t k = 0; k < road->count; k++) {
        const struct ph_irregularity *irr = &road->items[k];
        double ts = irr->offset / v + lag, T = irr->width / v;

        if (irr->shape == PH_SHAPE_COSINE) {
            /* -(a/2)(1 - cos(2 pi (t - ts) / T)) */
            ci->p[c++] = (struct piece){.t0 = ts,
                                        .t1 = ts + T,
                                        .kind = PIECE_SINUSOID,
                                        .c0 = -0.5 * irr->depth,
                                        .W = 2.0 * M_PI / T,
                                        .A = 0.5 * irr->depth};
        } else if (irr->shape == PH_SHAPE_HALF_SINE) {
            /* -a sin(pi (t - ts) / T) = Re[i a e^{i pi (t - ts) / T}] */
            ci->p[c++] = (struct piece){.t0 = ts,
                                        .t1 = ts + T,
                                        .kind = PIECE_SINUSOID,
                                        .c0 = 0.0,
                                        .W = M_PI / T,
                                        .A = I * irr->depth};
        } else {
            for (size_t i = 0; i + 1 < irr->npoints; i++) {
                double a = ts + irr->x[i] / v, b = ts + irr->x[i + 1] / v;

                if (irr->r[i] == 0.0 && irr->r[i + 1] == 0.0)
                    continue;
                ci->p[c++] =
                    (struct piece){.t0 = a,
                                   .t1 = b,
                                   .kind = PIECE_LINEAR,
                                   .u0 = irr->r[i],
                                   .g = (irr->r[i + 1] - irr->r[i]) / (b - a)};
            }
        }
    }
    ci->count = c;
    qsort(ci->p, c, sizeof(*ci->p), piece_order);
    return true;
}

/* u(t) and u'(t) of one piece, t in [t0, t1]. */
void piece_value(const struct piece *pc, double t, double *u, double *du)
{
    if (pc->kind == PIECE_LINEAR) {
        *u = pc->u0 + pc->g * (t - pc->t0);
        *du = pc->g;
    } else {
        double complex e = pc->A * expi(pc->W * (t - pc->t0));

        *u = pc->c0 + creal(e);
        *du = creal(I * pc->W * e);
    }
}

/* u_s(t) and u_s'(t+) of a contact: the pieces with t0 <= t < t1. */
void contact_value(const struct contact_input *ci, double t, double *u,
                   double *du)
{
    *u = *du = 0.0;
    for (size_t i = ci->first; i < ci->count && ci->p[i].t0 <= t; i++)
        if (t < ci->p[i].t1) {
            double a, b;

            piece_value(&ci->p[i], t, &a, &b);
            *u += a;
            *du += b;
        }
}

/* (e^z - 1) / z and (e^z - 1 - z) / z^2. */
static void phi12(double complex z, double complex *p1, double complex *p2)
{
    if (cabs(z) < PHI_SERIES) {
        double complex t1 = 1.0, t2 = 0.5, s1 = 0.0, s2 = 0.0;

        /* t1 = z^k / (k+1)!, t2 = z^k / (k+2)!. */
        for (int k = 0; k < PHI_TERMS; k++) {
            s1 += t1;
            s2 += t2;
            t1 *= z / (double)(k + 2);
            t2 *= z / (double)(k + 3);
        }
        *p1 = s1;
        *p2 = s2;
        return;
    }
    {
        double complex e = cexp(z);

        *p1 = (e - 1.0) / z;
        *p2 = (e - 1.0 - z) / (z * z);
    }
}

/* integral_0^h e^{l (h - s)} e^{i W s} ds, E = e^{l h}. */
static double complex sinusoid_integral(double complex l, double W, double h,
                                        double complex E)
{
    double complex mu = I * W - l, p1, p2;

    if (cabs(mu * h) < PHI_SERIES) {
        phi12(mu * h, &p1, &p2);
        return h * E * p1;
    }
    return (cexp(I * W * h) - E) / mu;
}

/* An active input term on the current interval, for all modes. */
struct term {
    size_t s;
    enum piece_kind kind;
    double ua, g;     /* linear: u at t_a, slope          */
    double c0, W;     /* sinusoid                         */
    double complex A; /* sinusoid: amplitude at t_a       */
};

/*
 * Advances q (dd->count modes) from ta to tb with the pieces of every
 * contact; terms is scratch for m x pieces entries.
 */
/*
 * One mode's propagators for the last step length h, and its sinusoid
 * integrals for the last (h, W): the samples of a history are evenly
 * spaced, so most steps repeat them, and each costs complex exponentials.
 * A step within STEP_SAME of the cached h reuses them (the difference is
 * rounding of the sample times, a few ulps of t).
 */
struct step_cache {
    double h;
    double complex E, p1, p2;
    double W;
    double complex Jp, Jm;
};

#define STEP_SAME 1e-12

static bool same_step(double a, double b)
{
    return fabs(a - b) <= STEP_SAME * fabs(b);
}

static void advance(const struct ph_damped *dd, struct contact_input *ci,
                    size_t m, double ta, double tb, double complex *q,
                    struct term *terms, struct step_cache *cache)
{
    double h = tb - ta, mid = 0.5 * (ta + tb);
    size_t nt = 0;
    /* Without tyre dampers (cint 0, so every wc is 0) the u' terms add
     * nothing: an undamped vehicle's step skips them. */
    bool tyre_damped = false;

    for (size_t i = 0; i < m * m && !tyre_damped; i++)
        tyre_damped = dd->cint[i] != 0.0;

    for (size_t s = 0; s < m; s++) {
        struct contact_input *c = &ci[s];

        /* Pieces that ended are never needed again. */
        while (c->first < c->count && c->p[c->first].t1 <= ta)
            c->first++;
        for (size_t i = c->first; i < c->count && c->p[i].t0 <= mid; i++) {
            const struct piece *pc = &c->p[i];
            struct term *t;

            if (!(mid < pc->t1))
                continue;
            t = &terms[nt++];
            t->s = s;
            t->kind = pc->kind;
            if (pc->kind == PIECE_LINEAR) {
                t->ua = pc->u0 + pc->g * (ta - pc->t0);
                t->g = pc->g;
            } else {
                t->c0 = pc->c0;
                t->W = pc->W;
                t->A = pc->A * expi(pc->W * (ta - pc->t0));
            }
        }
    }
    for (size_t k = 0; k < dd->count; k++) {
        struct step_cache *c = &cache[k];
        double complex l = dd->lambda[k], E, p1, p2;
        double complex acc = 0.0;
        const double complex *wk = dd->wk + k * m, *wc = dd->wc + k * m;

        if (!same_step(h, c->h)) {
            c->h = h;
            c->E = cexp(l * h);
            phi12(l * h, &c->p1, &c->p2);
            c->W = NAN; /* the sinusoid integrals are of the old h */
        }
        E = c->E;
        p1 = c->p1;
        p2 = c->p2;
        for (size_t j = 0; j < nt; j++) {
            const struct term *t = &terms[j];
            double complex U, dU;

            if (t->kind == PIECE_LINEAR) {
                double complex I0 = h * p1, I1 = h * h * p2;

                U = t->ua * I0 + t->g * I1;
                dU = t->g * I0;
            } else {
                double complex Jp, Jm;

                if (!(c->W == t->W)) {
                    c->W = t->W;
                    c->Jp = sinusoid_integral(l, t->W, h, E);
                    c->Jm = sinusoid_integral(l, -t->W, h, E);
                }
                Jp = c->Jp;
                Jm = c->Jm;

                U = t->c0 * h * p1 + 0.5 * (t->A * Jp + conj(t->A) * Jm);
                if (tyre_damped) {
                    double complex B = I * t->W * t->A;

                    dU = 0.5 * (B * Jp + conj(B) * Jm);
                } else {
                    dU = 0.0;
                }
            }
            acc += wk[t->s] * U;
            if (tyre_damped)
                acc += wc[t->s] * dU;
        }
        q[k] = E * q[k] + acc;
    }
}

/* The forces at t from q (the modes' state at t) and the road's direct
 * term; f has m entries. */
static void forces(const struct ph_modal *md, const struct ph_damped *dd,
                   const struct contact_input *ci, double t, bool road_on,
                   const double complex *q, double *u, double *du, double *f)
{
    size_t m = md->m;

    for (size_t p = 0; p < m; p++) {
        double s = 0.0;

        for (size_t k = 0; k < dd->count; k++)
            s += creal(dd->gv[k * m + p] * q[k]);
        f[p] = s;
    }
    if (road_on) {
        for (size_t s = 0; s < m; s++)
            contact_value(&ci[s], t, &u[s], &du[s]);
        for (size_t p = 0; p < m; p++)
            for (size_t s = 0; s < m; s++)
                f[p] -=
                    md->kint[p * m + s] * u[s] + dd->cint[p * m + s] * du[s];
    }
    /* The tyre's load on the road, compression positive: F = -F_c. */
    for (size_t p = 0; p < m; p++)
        f[p] = -f[p];
}

/* What is done with each sample: f holds the m dynamic loads at t_i. */
typedef void (*sample_sink)(void *ctx, size_t i, double t, const double *f);

/*
 * The time history at t_i = i / rate, i < N, each sample handed to sink.
 * False when out of memory.
 */
static bool history(const struct ph_modal *md, const struct ph_road *road,
                    double speed, size_t N, double rate, sample_sink sink,
                    void *ctx)
{
    size_t m = md->m, per = pieces_per_contact(road), nb = 0, e = 0;
    struct ph_damped *own = NULL;
    const struct ph_damped *dd = md->damped;
    struct contact_input *ci = calloc(m, sizeof(*ci));
    struct term *terms = malloc((m * per + 1) * sizeof(*terms));
    double *brk = malloc((2 * m * per + 1) * sizeof(double));
    double complex *st = NULL, *qf = NULL;
    struct step_cache *cache = NULL;
    double *u = malloc(m * sizeof(double)), *du = malloc(m * sizeof(double));
    double *f = malloc(m * sizeof(double));
    double tc = 0.0, t_end = 0.0;
    bool ok = ci && terms && brk && u && du && f;

    if (ok && dd == NULL)
        ok = (dd = own = damping_undamped(md)) != NULL;
    if (ok) {
        st = calloc(dd->count, sizeof(*st));
        qf = calloc(dd->count, sizeof(*qf));
        cache = malloc(dd->count * sizeof(*cache));
        ok = st && qf && cache;
        for (size_t k = 0; ok && k < dd->count; k++)
            cache[k].h = NAN; /* nothing cached: no h is the same as NaN */
    }
    for (size_t s = 0; ok && s < m; s++) {
        ok = contact_pieces(road, speed, md->l[s] / speed, &ci[s]);
        for (size_t i = 0; ok && i < ci[s].count; i++) {
            brk[nb++] = ci[s].p[i].t0;
            brk[nb++] = ci[s].p[i].t1;
            t_end = fmax(t_end, ci[s].p[i].t1);
        }
    }
    if (ok)
        qsort(brk, nb, sizeof(double), double_order);
    for (size_t i = 0; ok && i < N; i++) {
        double ti = (double)i / rate;
        bool road_on = ti < t_end;
        const double complex *qs = st;

        if (road_on) {
            for (; e < nb && brk[e] <= ti; e++)
                if (brk[e] > tc) {
                    advance(dd, ci, m, tc, brk[e], st, terms, cache);
                    tc = brk[e];
                }
            if (ti > tc) {
                advance(dd, ci, m, tc, ti, st, terms, cache);
                tc = ti;
            }
        } else {
            /* Free vibration from t_end: reach it once, then each sample
             * from there (no error accumulates). */
            for (; e < nb; e++)
                if (brk[e] > tc) {
                    advance(dd, ci, m, tc, brk[e], st, terms, cache);
                    tc = brk[e];
                }
            for (size_t k = 0; k < dd->count; k++)
                qf[k] = st[k] * cexp(dd->lambda[k] * (ti - tc));
            qs = qf;
        }
        forces(md, dd, ci, ti, road_on, qs, u, du, f);
        sink(ctx, i, ti, f);
    }
    for (size_t s = 0; ci != NULL && s < m; s++)
        free(ci[s].p);
    free(ci);
    free(terms);
    free(brk);
    free(st);
    free(qf);
    free(cache);
    free(u);
    free(du);
    free(f);
    damping_free(own);
    return ok;
}

/* The smallest total load of each contact and the first instant it is
 * negative (lift-off), over the samples; static loads known. */
struct lift_off {
    const double *static_forces;
    size_t m;
    double *min_total; /* m */
    double *first;     /* m: the first t with a negative total, or -1 */
};

static void lift_off_init(struct lift_off *lo)
{
    for (size_t p = 0; p < lo->m; p++) {
        lo->min_total[p] = INFINITY;
        lo->first[p] = -1.0;
    }
}

static void lift_off_sample(struct lift_off *lo, double t, const double *f)
{
    for (size_t p = 0; p < lo->m; p++) {
        double total = lo->static_forces[p] + f[p];

        if (total < lo->min_total[p])
            lo->min_total[p] = total;
        if (total < 0.0 && lo->first[p] < 0.0)
            lo->first[p] = t;
    }
}

static void lift_off_sink(void *ctx, size_t i, double t, const double *f)
{
    (void)i;
    lift_off_sample(ctx, t, f);
}

struct store {
    struct ph_sim_result *r;
    struct lift_off lo; /* static_forces NULL when unknown */
    double *sq;         /* m: sum of F^2                    */
};

static void store_sink(void *ctx, size_t i, double t, const double *f)
{
    struct store *s = ctx;
    struct ph_sim_result *r = s->r;
    size_t N = r->samples;

    r->time[i] = t;
    for (size_t p = 0; p < r->m; p++) {
        r->force[p * N + i] = f[p];
        if (fabs(f[p]) > r->peak_force[p]) {
            r->peak_force[p] = fabs(f[p]);
            r->peak_time[p] = t;
        }
    }
    if (s->lo.static_forces != NULL) {
        lift_off_sample(&s->lo, t, f);
        for (size_t p = 0; p < r->m; p++)
            s->sq[p] += f[p] * f[p];
    }
}

bool simulate_lift_off(const struct ph_modal *md, const struct ph_road *road,
                       double speed, double t_end, double rate,
                       double *min_total, double *first)
{
    struct lift_off lo = {md->static_forces, md->m, min_total, first};
    size_t N = simulate_samples(t_end, rate);

    lift_off_init(&lo);
    return history(md, road, speed, N, rate, lift_off_sink, &lo);
}

/* ---- the passage's lift-off, proved where it can be ------------------- */

/*
 * Why a bound can stand in for the samples.  With q_k' = lambda_k q_k +
 * sum_s (wk_ks u_s + wc_ks u_s'), q_k(0) = 0, the history's dynamic load
 * is F_p = -sum_k Re(gv_kp q_k) + sum_s (kint_ps u_s + cint_ps u_s').
 * Every contact's input u_s is continuous, piecewise smooth and 0 at t = 0
 * (every shape starts and ends at 0, a profile's first and last elevations
 * are 0: docs/model.md section 3), and lambda_k != 0 (K is positive
 * definite), so integrating by parts,
 *
 *   q_k(t) = sum_s [ -(wk_ks / lambda_k) u_s(t) + B_ks J_ks(t) ],
 *   B_ks = wk_ks / lambda_k + wc_ks,
 *   J_ks(t) = integral_0^t e^{lambda_k (t - tau)} u_s'(tau) dtau,
 *
 * and |J_ks(t)| <= e_k V, with V the total variation of the road (any
 * contact's u_s runs through the same road; a sum over the irregularities
 * bounds it when they overlap) and e_k = exp(max(0, Re lambda_k) t) (1 for
 * every passive vehicle; kept so that rounding cannot break the proof).
 * Where Re lambda_k <= 0 a sharper bound J_k holds, piece by piece (J is
 * linear in u', and a piece's share after it ends is its value at the end
 * times e^{lambda_k (t - t_1)}, no larger): on a piece of duration T where
 * u' = Re[B e^{i W tau}] (a cosine, B = i W A; a half sine), the share is
 * (B P(W) + conj(B) P(-W)) / 2 with P(nu) = (e^{i nu tau} - e^{lambda
 * tau}) / (i nu - lambda), a divided difference of exponentials whose
 * exponents have Re <= 0, so |P| <= min(tau, 2 / |i nu - lambda|); for an
 * undamped mode |P| = 2 |sin((nu - w) tau / 2)| / |nu - w| exactly, whose
 * largest value over tau <= T is taken.  On a profile segment u' = g and
 * the share is g (e^{lambda tau} - 1) / lambda, |.| <= |g| min(T, 2 /
 * |lambda|).  J_k is the smaller of V and the sum of these over the pieces;
 * below, V stands for it.
 * Hence, with D_ps = sum_k Re(-gv_kp wk_ks / lambda_k) - kint_ps (the
 * quasi-static part, 0 to rounding for a statically determinate vehicle:
 * the whole vehicle follows a slow road), for every t of the passage
 *
 *   |F_p(t)| <= S_p = sum_s |D_ps| U + sum_s |cint_ps| U'
 *                     + V sum_k e_k |gv_kp| sum_s |B_ks|,
 *
 * U and U' the largest |u| and |u'| (sums over the irregularities).  When
 * S_p is below the static load no sample of contact p can be negative.
 *
 * Without tyre dampers (cint = 0, so wc = 0 and B = wk / lambda) F_p is
 * continuous and its derivative is, from the same form (lambda_k q_k +
 * sum_s wk_ks u_s = sum_s wk_ks J_ks),
 *
 *   F_p'(t) = sum_s kint_ps u_s'(t) - Re sum_k gv_kp sum_s wk_ks J_ks(t),
 *   |F_p'| <= L_p = sum_s |kint_ps| U' + V sum_k e_k |gv_kp| sum_s |wk_ks|.
 *
 * Then the exact total loads T_i (static plus dynamic) at a few evenly
 * spaced knots t_0 < ... < t_K bound every instant between them: on
 * [t_i, t_i+1] of length h the total is at least max(T_i - L_p (t - t_i),
 * T_i+1 - L_p (t_i+1 - t)) >= (T_i + T_i+1 - L_p h) / 2.  When that is positive
 * (with a margin for rounding) on every block, no sample is negative either.
 * Only when neither proves it is the passage sampled, so the warning and its
 * first instant are always those of the samples.
 */

/* The margin a proof keeps, relative to the static load: far above the
 * rounding of the history (1e-12 of its terms) and of the bounds. */
#define PROOF_MARGIN 1e-6
/* Knots per proof attempt: the first tries for a slack of half the
 * static load; a retry for half the least total its knots saw, and at
 * least twice as many, while all the attempts together stay below a
 * third of the samples. */
#define KNOT_SLACK 0.5
#define KNOT_RETRY 2

/* The road's bounds: the largest |u|, |u'| and its total variation. */
static void road_bounds(const struct ph_road *road, double v, double *U,
                        double *dU, double *V)
{
    *U = *dU = *V = 0.0;
    for (size_t k = 0; k < road->count; k++) {
        const struct ph_irregularity *irr = &road->items[k];

        if (irr->shape == PH_SHAPE_PROFILE) {
            double mx = 0.0, slope = 0.0, tv = 0.0;

            for (size_t i = 0; i + 1 < irr->npoints; i++) {
                double d = irr->r[i + 1] - irr->r[i];

                mx = fmax(mx, fabs(irr->r[i + 1]));
                slope = fmax(slope, fabs(d) / (irr->x[i + 1] - irr->x[i]));
                tv += fabs(d);
            }
            *U += mx;
            *dU += slope * v;
            *V += tv;
        } else {
            double a = fabs(irr->depth);

            /* Both shapes reach |a| once, slope pi a / b, there and back. */
            *U += a;
            *dU += M_PI * a * v / irr->width;
            *V += 2.0 * a;
        }
    }
}

/* The largest |P(nu)| over 0 <= tau <= T (see above) for lambda. */
static double divided_bound(double complex l, double nu, double T)
{
    if (creal(l) == 0.0) {
        double d = fabs(nu - cimag(l));

        if (d * T <= 1e-300)
            return T;
        return d * T >= M_PI ? 2.0 / d : 2.0 * sin(0.5 * d * T) / d;
    }
    return fmin(T, 2.0 / cabs(I * nu - l));
}

/* J_k of the comment above: the bound on |J_ks(t)| of a mode with
 * eigenvalue l (Re l <= 0) over the road at speed v; V when smaller. */
static double mode_input_bound(const struct ph_road *road, double v,
                               double complex l, double V)
{
    double J = 0.0;

    for (size_t k = 0; k < road->count; k++) {
        const struct ph_irregularity *irr = &road->items[k];
        double T = irr->width / v, a = fabs(irr->depth);

        if (irr->shape == PH_SHAPE_PROFILE) {
            double cap = 2.0 / cabs(l);

            for (size_t i = 0; i + 1 < irr->npoints; i++) {
                double dt = (irr->x[i + 1] - irr->x[i]) / v;

                J += fabs(irr->r[i + 1] - irr->r[i]) / dt * fmin(dt, cap);
            }
        } else {
            /* |B| = W a / 2 for the cosine (W = 2 pi / T), W a for the
             * half sine (W = pi / T): pi a / T either way. */
            double W = (irr->shape == PH_SHAPE_COSINE ? 2.0 : 1.0) * M_PI / T;
            double B = M_PI * a / T;

            J += 0.5 * B * (divided_bound(l, W, T) + divided_bound(l, -W, T));
        }
    }
    return fmin(J, V);
}

/* Mode k's lambda, gv_kp, wk_ks and wc_ks, from the damped part or, for an
 * undamped vehicle, the closed forms of damping_undamped (no allocation). */
struct mode_view {
    const struct ph_modal *md;
    const struct ph_damped *dd;
};

static size_t view_count(const struct mode_view *mv)
{
    return mv->dd != NULL ? mv->dd->count : mv->md->n;
}

static double complex view_lambda(const struct mode_view *mv, size_t k)
{
    return mv->dd != NULL ? mv->dd->lambda[k] : I * mv->md->omega[k];
}

static double complex view_gv(const struct mode_view *mv, size_t k, size_t p)
{
    const struct ph_modal *md = mv->md;

    if (mv->dd != NULL)
        return mv->dd->gv[k * md->m + p];
    return 2.0 * md->ak[k * md->m + p] / sqrt(md->modal_mass[k]);
}

static double complex view_wk(const struct mode_view *mv, size_t k, size_t s)
{
    const struct ph_modal *md = mv->md;

    if (mv->dd != NULL)
        return mv->dd->wk[k * md->m + s];
    return md->ak[k * md->m + s] / sqrt(md->modal_mass[k]) /
           (2.0 * I * md->omega[k]);
}

static double complex view_wc(const struct mode_view *mv, size_t k, size_t s)
{
    return mv->dd != NULL ? mv->dd->wc[k * mv->md->m + s] : 0.0;
}

static bool tyre_damped(const struct ph_modal *md)
{
    const struct ph_damped *dd = md->damped;

    for (size_t i = 0; dd != NULL && i < md->m * md->m; i++)
        if (dd->cint[i] != 0.0)
            return true;
    return false;
}

/*
 * S (m) and, without tyre dampers, L (m) of the comment above, for the
 * passage of t_end seconds.
 */
static void passage_bounds(const struct ph_modal *md,
                           const struct ph_road *road, double speed,
                           double t_end, bool damped_tyres, double *S,
                           double *L)
{
    struct mode_view mv = {md, md->damped};
    size_t m = md->m, K = view_count(&mv);
    double U, dU, V;

    road_bounds(road, speed, &U, &dU, &V);
    for (size_t p = 0; p < m; p++) {
        double direct = 0.0, osc = 0.0, slope = 0.0;

        for (size_t s = 0; s < m; s++) {
            double d = -md->kint[p * m + s];

            for (size_t k = 0; k < K; k++)
                d += creal(-view_gv(&mv, k, p) * view_wk(&mv, k, s) /
                           view_lambda(&mv, k));
            direct += fabs(d) * U;
            slope += fabs(md->kint[p * m + s]) * dU;
            if (damped_tyres)
                direct += fabs(md->damped->cint[p * m + s]) * dU;
        }
        for (size_t k = 0; k < K; k++) {
            double complex l = view_lambda(&mv, k);
            double g = cabs(view_gv(&mv, k, p)), e = 1.0, sb = 0.0, sw = 0.0;
            double J = V;

            if (creal(l) > 0.0)
                e = exp(creal(l) * t_end);
            else
                J = mode_input_bound(road, speed, l, V);
            for (size_t s = 0; s < m; s++) {
                double complex w = view_wk(&mv, k, s);

                sb += cabs(w / l + view_wc(&mv, k, s));
                sw += cabs(w);
            }
            osc += e * g * sb * J;
            slope += e * g * sw * J;
        }
        S[p] = direct + osc;
        L[p] = slope;
    }
}

/* The loads at the knots, kept: f[i * m + p]. */
struct knots {
    size_t m;
    double *f;
};

static void knot_sink(void *ctx, size_t i, double t, const double *f)
{
    struct knots *kn = ctx;

    (void)t;
    memcpy(kn->f + i * kn->m, f, kn->m * sizeof(double));
}

/*
 * Whether K + 1 evenly spaced knots on [0, t_last] prove every total load
 * positive: 1 when they do, each contact's least lower bound into low (m);
 * 2 when a knot's total is itself negative (more knots cannot prove it),
 * 0 otherwise, with *next the knots that would leave a slack of
 * KNOT_SLACK of the least total seen at a knot; -1 when out of memory.
 */
static int knots_prove(const struct ph_modal *md, const struct ph_road *road,
                       double speed, double t_last, size_t K, const double *L,
                       double *low, double *next)
{
    size_t m = md->m;
    struct knots kn = {m, malloc((K + 1) * m * sizeof(double))};
    double rate = (double)K / t_last, h = t_last / (double)K;
    bool proved = true, negative = false;

    if (kn.f == NULL ||
        !history(md, road, speed, K + 1, rate, knot_sink, &kn)) {
        free(kn.f);
        return -1;
    }
    /* The knots are at i / rate, within rounding of i h: the blocks are
     * taken a part in 1e-9 longer, and the last reaches past t_last. */
    h *= 1.0 + 1e-9;
    *next = 0.0;
    for (size_t p = 0; p < m; p++) {
        double st = md->static_forces[p], least = INFINITY;

        low[p] = INFINITY;
        for (size_t i = 0; i < K; i++) {
            double a = st + kn.f[i * m + p], b = st + kn.f[(i + 1) * m + p];

            low[p] = fmin(low[p], 0.5 * (a + b - L[p] * h));
            least = fmin(least, a);
            negative = negative || a < 0.0;
        }
        *next = fmax(*next, L[p] * t_last / (2.0 * KNOT_SLACK * least));
        low[p] = fmin(low[p], st + kn.f[K * m + p] - L[p] * 1e-9 * t_last);
        if (!(st > 0.0 && low[p] > PROOF_MARGIN * st))
            proved = false;
    }
    free(kn.f);
    return proved ? 1 : negative ? 2 : 0;
}

bool simulate_passage_lift_off(const struct ph_modal *md,
                               const struct ph_road *road, double speed,
                               double t_end, double rate, double *min_total,
                               double *first)
{
    size_t m = md->m, N = simulate_samples(t_end, rate);
    double t_last = N > 0 ? (double)(N - 1) / rate : 0.0, need = 0.0;
    bool damped_tyres = tyre_damped(md), proved = true;
    double *S = malloc(2 * m * sizeof(double)), *L = S + m;

    if (S == NULL)
        return false;
    passage_bounds(md, road, speed, fmax(t_end, t_last), damped_tyres, S, L);
    for (size_t p = 0; p < m; p++) {
        double st = md->static_forces[p];

        if (!(st > 0.0 && S[p] < (1.0 - PROOF_MARGIN) * st))
            proved = false;
        /* Knots for a slack L h / 2 of KNOT_SLACK of the static load. */
        need = fmax(need, L[p] * t_last / (2.0 * KNOT_SLACK * st));
    }
    if (proved) {
        for (size_t p = 0; p < m; p++) {
            min_total[p] = md->static_forces[p] - S[p]; /* a lower bound */
            first[p] = -1.0;
        }
        free(S);
        return true;
    }
    if (!damped_tyres && t_last > 0.0 && isfinite(need)) {
        /* All the attempts together sample at most a third of what the
         * full check would, so a failed proof costs little. */
        double spent = 0.0;

        double next = 0.0;

        for (double K = fmax(2.0, ceil(need));
             3.0 * (spent + K + 1.0) <= (double)N;
             K = fmax(KNOT_RETRY * K, ceil(next))) {
            int r = knots_prove(md, road, speed, t_last, (size_t)K, L,
                                min_total, &next);

            spent += K + 1.0;
            if (r < 0) {
                free(S);
                return false;
            }
            if (r == 2)
                break;
            if (r == 1) {
                for (size_t p = 0; p < m; p++)
                    first[p] = -1.0;
                free(S);
                return true;
            }
        }
    }
    free(S);
    return simulate_lift_off(md, road, speed, t_end, rate, min_total, first);
}

double simulate_passage_rate(const struct ph_modal *md,
                             const struct ph_road *road, double speed)
{
    double w = 0.0, rate = 0.0;

    if (md->damped != NULL)
        for (size_t k = 0; k < md->damped->count; k++)
            w = fmax(w, cabs(md->damped->lambda[k]));
    else if (md->n > 0)
        w = md->omega[md->n - 1];
    rate = PASSAGE_PER_PERIOD * w / (2.0 * M_PI);
    for (size_t k = 0; k < road->count; k++)
        rate = fmax(rate, PASSAGE_PER_WIDTH * speed / road->items[k].width);
    return rate;
}

ph_status simulate_run(const struct ph_modal *md, const struct ph_road *road,
                       const struct ph_sim_query *q, struct ph_sim_result *out,
                       struct ph_problem *pb)
{
    size_t m = md->m, N = simulate_samples(q->duration, q->sample_rate);
    bool known = md->static_forces != NULL;
    struct ph_sim_result r = {0};
    struct store s = {.r = &r};
    bool ok = N > 0;

    memset(out, 0, sizeof(*out));
    r.m = m;
    r.samples = N;
    r.speed = q->speed;
    r.reference_time = (road->extent + md->l_max) / q->speed;
    r.total_loads = q->total_loads && known;
    r.warnings.cap = md->warnings.count + road->count + 1 + m;
    if (ok) {
        r.time = malloc(N * sizeof(double));
        r.force = malloc(N * m * sizeof(double));
        r.peak_force = calloc(m, sizeof(double));
        r.peak_time = calloc(m, sizeof(double));
        r.warnings.items = calloc(r.warnings.cap, sizeof(struct ph_warning));
        ok = r.time && r.force && r.peak_force && r.peak_time &&
             r.warnings.items;
    }
    if (ok && known) {
        r.static_forces = malloc(m * sizeof(double));
        r.min_total_load = malloc(m * sizeof(double));
        r.dynamic_load_coefficient = malloc(m * sizeof(double));
        s.lo = (struct lift_off){md->static_forces, m, r.min_total_load,
                                 malloc(m * sizeof(double))};
        s.sq = calloc(m, sizeof(double));
        ok = r.static_forces && r.min_total_load &&
             r.dynamic_load_coefficient && s.lo.first && s.sq;
        if (ok) {
            memcpy(r.static_forces, md->static_forces, m * sizeof(double));
            lift_off_init(&s.lo);
        }
    }
    if (ok)
        ok = history(md, road, q->speed, N, q->sample_rate, store_sink, &s);
    if (ok) {
        warnings_common(md, road, q->speed, &r.warnings);
        for (size_t p = 0; known && p < m; p++) {
            double st = md->static_forces[p];
            double rms = sqrt(s.sq[p] / (double)N);

            r.dynamic_load_coefficient[p] = st > 0.0 ? rms / st : 0.0;
            if (s.lo.first[p] >= 0.0) {
                struct ph_warning w = {.code = PH_W_LIFT_OFF,
                                       .has_contact = true,
                                       .contact = p,
                                       .has_time = true,
                                       .time = s.lo.first[p],
                                       .value = r.min_total_load[p]};

                warnings_add(&r.warnings, &w,
                             "contact %zu: the total tyre load falls below "
                             "0 at t = %.6g s (its smallest is %.6g N): the "
                             "tyre leaves the road, where the linear model "
                             "stops holding",
                             p + 1, s.lo.first[p], r.min_total_load[p]);
            }
        }
        if (r.total_loads)
            for (size_t p = 0; p < m; p++)
                for (size_t i = 0; i < N; i++)
                    r.force[p * N + i] += md->static_forces[p];
    }
    free((void *)s.lo.first);
    free(s.sq);
    if (!ok) {
        simulate_free(&r);
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    }
    *out = r;
    return PH_OK;
}

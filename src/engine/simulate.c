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

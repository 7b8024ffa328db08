/*
 * coefficients: Theorem 1 and 2 of the paper in the conventions of
 * docs/model.md section 4.  Oscillator j passes every contact's copy of the
 * road (eq. 15):
 *
 *   S_j = sum_s a_js e^{-i w_j l_s / v},   E_j = S_j w_j R(w_j),
 *   c_jp = i a_jp k~_j E_j e^{i w_j t_free},   t_free = (b + l_max) / v,
 *
 * so that after the passage the reported load (the tyre's on the road,
 * compression positive: F = -F_c, docs/model.md section 1) is F_p(t) =
 * sum_j Re[c_jp e^{i w_j (t - t_free)}] (eq. 13, exact for every vehicle
 * once r = 0 at all contacts).
 */
#include "potholed/coefficients.h"

#include "engine/internal.h"
#include "potholed/damping.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Frequencies within this relative distance are numerically equal. */
#define EQUAL_FREQUENCY 1e-9
/* A phase is 0 where C_hp is below this fraction of the contact's largest. */
#define PHASE_NOISE 1e-12

void coefficients_grouping_free(struct ph_grouping *g)
{
    free(g->first);
    free(g->nmodes);
    free(g->frequency_hz);
    memset(g, 0, sizeof(*g));
}

ph_status coefficients_group(const struct ph_modal *md, double tolerance,
                             struct ph_grouping *out)
{
    size_t n = md->n;
    struct ph_grouping g = {0};

    memset(out, 0, sizeof(*out));
    /* Never below 1e-9: numerically equal frequencies (a repeated
     * eigenvalue) are one harmonic whatever the tolerance (docs/model.md
     * section 4). */
    if (!(tolerance >= EQUAL_FREQUENCY))
        tolerance = EQUAL_FREQUENCY;
    g.first = malloc(n * sizeof(size_t));
    g.nmodes = malloc(n * sizeof(size_t));
    g.frequency_hz = malloc(n * sizeof(double));
    if (!g.first || !g.nmodes || !g.frequency_hz) {
        coefficients_grouping_free(&g);
        return PH_E_NOMEM;
    }
    for (size_t j = 0; j < n; j++) {
        double f = md->frequency_hz[j];

        if (g.count > 0) {
            size_t h = g.count - 1;
            double f0 = md->frequency_hz[g.first[h]];

            if (f - f0 <= tolerance * f0) {
                g.nmodes[h]++;
                continue;
            }
        }
        g.first[g.count] = j;
        g.nmodes[g.count] = 1;
        g.count++;
    }
    for (size_t h = 0; h < g.count; h++) {
        double s = 0.0;

        for (size_t j = 0; j < g.nmodes[h]; j++)
            s += md->frequency_hz[g.first[h] + j];
        g.frequency_hz[h] = s / (double)g.nmodes[h];
    }
    *out = g;
    return PH_OK;
}

/* |z| by one square root, which costs a third of hypot (cabs); hypot is
 * kept where the squares could overflow or lose digits to underflow.  The
 * result is within an ulp or so of hypot's, far inside docs/model.md's
 * tolerances, and every modulus of this file goes through it, so a curve
 * and the single-point answer at the same point still agree to the bit. */
static inline double modulus(double complex z)
{
    double x = fabs(creal(z)), y = fabs(cimag(z)), big = x > y ? x : y;

    if (big > 0x1p-450 && big < 0x1p450)
        return sqrt(x * x + y * y);
    return hypot(x, y);
}

/* S_j = sum_s a_js e^{-i w_j l_s / v}  (Theorem 1). */
static double complex passage_sum(const struct ph_modal *md, size_t j, double v)
{
    size_t m = md->m;
    double complex s = 0.0;

    for (size_t p = 0; p < m; p++) {
        double a = md->scaling[j * m + p];

        s += md->l[p] == 0.0 ? a : a * expi(-md->omega[j] * md->l[p] / v);
    }
    return s;
}

/* S[j] = passage_sum(md, j, v) for every mode. */
static void passage_sums(const struct ph_modal *md, double v, double complex *S)
{
    for (size_t j = 0; j < md->n; j++)
        S[j] = passage_sum(md, j, v);
}

/* coefficients_modal with the passage sums S at v given: along a curve
 * against b/v the speed, hence S, is the same at every point, and along a
 * speed curve alpha needs the same S (eq. 33) as the coefficients. */
static void modal_from_sums(const struct ph_modal *md,
                            const struct ph_road *road, double v, double width,
                            const double complex *S, double complex *c,
                            double *t_free)
{
    size_t n = md->n, m = md->m;
    double tf = (road_extent(road, width) + md->l_max) / v;

    for (size_t j = 0; j < n; j++) {
        double w = md->omega[j];
        /* i S_j w R(w) e^{i w t_free}, the last two in one factor. */
        double complex base =
            I * S[j] * irregularity_road_spectrum_at(road, w, v, width, tf);

        for (size_t p = 0; p < m; p++)
            c[j * m + p] = md->ak[j * m + p] * base;
    }
    if (t_free != NULL)
        *t_free = tf;
}

void coefficients_modal(const struct ph_modal *md, const struct ph_road *road,
                        double v, double width, double complex *c,
                        double *t_free)
{
    size_t n = md->n, m = md->m;
    double tf = (road_extent(road, width) + md->l_max) / v;

    for (size_t j = 0; j < n; j++) {
        double w = md->omega[j];
        /* i S_j w R(w) e^{i w t_free}, the last two in one factor. */
        double complex base =
            I * passage_sum(md, j, v) *
            irregularity_road_spectrum_at(road, w, v, width, tf);

        for (size_t p = 0; p < m; p++)
            c[j * m + p] = md->ak[j * m + p] * base;
    }
    if (t_free != NULL)
        *t_free = tf;
}

void coefficients_amplitudes(const struct ph_grouping *g, size_t m,
                             const double complex *c, double *C)
{
    for (size_t h = 0; h < g->count; h++) {
        size_t j0 = g->first[h], j1 = j0 + g->nmodes[h];

        for (size_t p = 0; p < m; p++) {
            double complex s = 0.0;

            for (size_t j = j0; j < j1; j++)
                s += c[j * m + p];
            C[h * m + p] = modulus(s);
        }
    }
}

/* alpha_hp(v) = a_ref abs(sum_{j in h} a_jp k~_j S_j)  (eq. 33), from the
 * passage sums S at v. */
static void alphas(const struct ph_modal *md, const struct ph_grouping *g,
                   double a_ref, const double complex *S, double *out,
                   size_t stride)
{
    size_t m = md->m;

    for (size_t h = 0; h < g->count; h++) {
        size_t j0 = g->first[h], j1 = j0 + g->nmodes[h];

        for (size_t p = 0; p < m; p++) {
            double complex s = 0.0;

            for (size_t j = j0; j < j1; j++)
                s += md->ak[j * m + p] * S[j];
            out[(h * m + p) * stride] = a_ref * modulus(s);
        }
    }
}

double coefficients_grid_point(const struct ph_grid *g, size_t k)
{
    if (k + 1 >= g->points)
        return g->max;
    return g->min + (g->max - g->min) * ((double)k / (double)(g->points - 1));
}

double coefficients_cost(size_t n, size_t m, const struct ph_road *road,
                         const struct ph_query *q)
{
    /* A damped vehicle's kernel costs the same per decaying mode (the
     * complex spectrum's terms are one or two exponentials each too); the
     * caller passes the count of decaying modes as n. */
    double per_mode = (double)m + 1.0, evals = 1.0;

    for (size_t k = 0; k < road->count; k++)
        per_mode += road->items[k].shape == PH_SHAPE_PROFILE
                        ? 2.0 * (double)road->items[k].npoints
                        : 2.0;
    if (q->want_b_over_v)
        evals += 2.0 * (double)q->b_over_v.points;
    if (q->want_speed)
        evals += 2.0 * (double)q->speeds.points;
    return (double)n * per_mode * evals;
}

void coefficients_free(struct ph_result *r)
{
    free(r->block);
    free(r->curves.b_over_v);
    free(r->curves.phi);
    free(r->curves.coef_bv);
    free(r->curves.speed);
    free(r->curves.alpha);
    free(r->curves.coef_speed);
    reduction_free(&r->reduction);
    memset(r, 0, sizeof(*r));
}

static ph_status curves_b_over_v(const struct ph_modal *md,
                                 const struct ph_road *road,
                                 const struct ph_grouping *g,
                                 const struct ph_query *q, double complex *c,
                                 double complex *S, double *C,
                                 struct ph_curves *cv)
{
    size_t H = g->count, m = md->m, k = q->b_over_v.points;
    const struct ph_irregularity *irr = &road->items[0];

    cv->nbv = k;
    cv->b_over_v = malloc(k * sizeof(double));
    cv->phi = malloc(H * k * sizeof(double));
    cv->coef_bv = malloc(H * m * k * sizeof(double));
    if (!cv->b_over_v || !cv->phi || !cv->coef_bv)
        return PH_E_NOMEM;
    passage_sums(md, q->speed, S); /* the speed is the curve's throughout */
    for (size_t i = 0; i < k; i++) {
        double bv = coefficients_grid_point(&q->b_over_v, i);

        cv->b_over_v[i] = bv;
        for (size_t h = 0; h < H; h++)
            cv->phi[h * k + i] = irregularity_phi(irr, g->frequency_hz[h] * bv);
        /* The width varies, the depth and shape stay (Figs. 6, 7). */
        modal_from_sums(md, road, q->speed, bv * q->speed, S, c, NULL);
        coefficients_amplitudes(g, m, c, C);
        for (size_t hp = 0; hp < H * m; hp++)
            cv->coef_bv[hp * k + i] = C[hp];
    }
    return PH_OK;
}

static ph_status curves_speed(const struct ph_modal *md,
                              const struct ph_road *road,
                              const struct ph_grouping *g,
                              const struct ph_query *q, double complex *c,
                              double complex *S, double *C,
                              struct ph_curves *cv)
{
    size_t H = g->count, m = md->m, k = q->speeds.points;
    bool single = road->count == 1;

    cv->nspeed = k;
    cv->speed = malloc(k * sizeof(double));
    cv->coef_speed = malloc(H * m * k * sizeof(double));
    if (single)
        cv->alpha = malloc(H * m * k * sizeof(double));
    if (!cv->speed || !cv->coef_speed || (single && !cv->alpha))
        return PH_E_NOMEM;
    for (size_t i = 0; i < k; i++) {
        double v = coefficients_grid_point(&q->speeds, i);

        cv->speed[i] = v;
        /* alpha (Fig. 11) and the coefficients share S_j at v. */
        passage_sums(md, v, S);
        if (single)
            alphas(md, g, road->items[0].amplitude, S, cv->alpha + i, k);
        modal_from_sums(md, road, v, 0.0, S, c, NULL);
        coefficients_amplitudes(g, m, c, C);
        for (size_t hp = 0; hp < H * m; hp++)
            cv->coef_speed[hp * k + i] = C[hp];
    }
    return PH_OK;
}

/*
 * The harmonics of *r (nharm of them, for m contacts), its peak_bound, rms
 * and warnings, and each harmonic's coefficients, phase, envelope and,
 * with_alpha, alpha: all zeroed, in one allocation, r->block.  They were
 * some twenty small allocations for a few contacts, enough to overflow
 * glibc's tcache of their size on every request.  PH_E_NOMEM leaves *r
 * without them.
 */
static ph_status result_alloc(struct ph_result *r, bool with_alpha, size_t wcap)
{
    size_t K = r->nharm, m = r->m, per = with_alpha ? 4 : 3, nd, at_d, at_w;
    unsigned char *b;
    double *d;

    if (K > SIZE_MAX / sizeof(struct ph_harmonic) ||
        m > (SIZE_MAX / sizeof(double) - 2) / (per * K + 2) ||
        wcap > SIZE_MAX / 4 / sizeof(struct ph_warning))
        return PH_E_NOMEM;
    nd = 2 * m + per * K * m;
    at_d = K * sizeof(struct ph_harmonic); /* a multiple of 8 */
    at_w = at_d + nd * sizeof(double);
    if (at_w > SIZE_MAX / 2 ||
        (b = calloc(1, at_w + wcap * sizeof(struct ph_warning))) == NULL)
        return PH_E_NOMEM;
    r->block = b;
    r->harmonics = (struct ph_harmonic *)(void *)b;
    d = (double *)(void *)(b + at_d);
    r->peak_bound = d;
    r->rms = d + m;
    d += 2 * m;
    for (size_t h = 0; h < K; h++, d += per * m) {
        r->harmonics[h].coefficients = d;
        r->harmonics[h].phase = d + m;
        r->harmonics[h].envelope = d + 2 * m;
        r->harmonics[h].alpha = with_alpha ? d + 3 * m : NULL;
    }
    r->warnings.items = (struct ph_warning *)(void *)(b + at_w);
    r->warnings.cap = wcap;
    return PH_OK;
}

/* Fills the harmonics of *r (result_alloc made their arrays) at the
 * query's speed from c and g. */
static void fill_harmonics(const struct ph_modal *md,
                           const struct ph_road *road,
                           const struct ph_grouping *g,
                           const struct ph_query *q, const double complex *c,
                           double complex *S, double *alpha_all,
                           struct ph_result *r)
{
    size_t m = md->m;
    bool single = road->count == 1;

    if (single) {
        passage_sums(md, q->speed, S);
        alphas(md, g, road->items[0].amplitude, S, alpha_all, 1);
    }
    for (size_t h = 0; h < g->count; h++) {
        struct ph_harmonic *hm = &r->harmonics[h];

        hm->frequency_hz = g->frequency_hz[h];
        hm->first = g->first[h];
        hm->nmodes = g->nmodes[h];
        hm->gamma = hm->frequency_hz * road->extent / q->speed;
        hm->has_phi = single;
        if (single) {
            /* gamma of a single irregularity is f b / v with its own
             * width b; the offset only shifts time. */
            hm->gamma = hm->frequency_hz * road->items[0].width / q->speed;
            hm->phi = irregularity_phi(&road->items[0], hm->gamma);
        }
        for (size_t p = 0; p < m; p++) {
            double complex s = 0.0;
            double env = 0.0;

            for (size_t j = hm->first; j < hm->first + hm->nmodes; j++) {
                s += c[j * m + p];
                env += modulus(c[j * m + p]);
            }
            hm->coefficients[p] = modulus(s);
            hm->phase[p] = carg(s);
            hm->envelope[p] = env;
            if (single)
                hm->alpha[p] = alpha_all[h * m + p];
        }
    }
}

/* The capacity of a result's warnings: the common ones, then lift-off
 * after and during the passage for each contact. */
static size_t warning_capacity(const struct ph_modal *md,
                               const struct ph_road *road)
{
    return md->warnings.count + road->count + 1 + 2 * md->m;
}

/*
 * r's warnings (docs/model.md section 5): the decomposition's, the road's
 * and the speed's, then lift-off after the passage (peak_bound above the
 * static load) and during it (a total load below 0 at a sample of the
 * exact history over 0 <= t <= t_free).  PH_E_NOMEM when the passage's
 * scratch cannot be had.
 */
static ph_status add_warnings(const struct ph_modal *md,
                              const struct ph_road *road, double speed,
                              struct ph_result *r)
{
    size_t m = md->m;
    double *min_total, *first;
    bool ok;

    warnings_common(md, road, speed, &r->warnings);
    if (md->static_forces == NULL)
        return PH_OK;
    for (size_t p = 0; p < m; p++)
        if (r->peak_bound[p] > md->static_forces[p]) {
            struct ph_warning w = {.code = PH_W_LIFT_OFF_AFTER,
                                   .has_contact = true,
                                   .contact = p,
                                   .value = r->peak_bound[p]};

            warnings_add(&r->warnings, &w,
                         "contact %zu: the peak bound of the dynamic load "
                         "after the passage (%.6g N) exceeds the static load "
                         "(%.6g N): the tyre can leave the road, where the "
                         "linear model stops holding",
                         p + 1, r->peak_bound[p], md->static_forces[p]);
        }
    min_total = malloc(2 * m * sizeof(double));
    if (min_total == NULL)
        return PH_E_NOMEM;
    first = min_total + m;
    ok = simulate_passage_lift_off(md, road, speed, r->reference_time,
                                   simulate_passage_rate(md, road, speed),
                                   min_total, first);
    for (size_t p = 0; ok && p < m; p++)
        if (first[p] >= 0.0) {
            struct ph_warning w = {.code = PH_W_LIFT_OFF_DURING,
                                   .has_contact = true,
                                   .contact = p,
                                   .has_time = true,
                                   .time = first[p],
                                   .value = min_total[p]};

            warnings_add(&r->warnings, &w,
                         "contact %zu: during the passage the total tyre "
                         "load falls below 0 at t = %.6g s (its smallest is "
                         "%.6g N, the static load %.6g N): the tyre leaves "
                         "the road, where the linear model stops holding",
                         p + 1, first[p], min_total[p], md->static_forces[p]);
        }
    free(min_total);
    return ok ? PH_OK : PH_E_NOMEM;
}

/* Phases of rounding noise mean nothing: 0 where C_hp is below 1e-12 of
 * the largest C of contact p over the harmonics. */
static void zero_phases(struct ph_result *r)
{
    for (size_t p = 0; p < r->m; p++) {
        double big = 0.0;

        for (size_t h = 0; h < r->nharm; h++)
            big = fmax(big, r->harmonics[h].coefficients[p]);
        for (size_t h = 0; h < r->nharm; h++)
            if (r->harmonics[h].coefficients[p] < PHASE_NOISE * big)
                r->harmonics[h].phase[p] = 0.0;
    }
}

/* A damped vehicle's peak bound (the sum of the decaying amplitudes at
 * t_free, coinciding eigenvalues being one term already) and rms. */
static void bounds(struct ph_result *r)
{
    for (size_t p = 0; p < r->m; p++) {
        double sum = 0.0, sq = 0.0;

        for (size_t h = 0; h < r->nharm; h++) {
            double ch = r->harmonics[h].coefficients[p];

            sum += ch;
            sq += ch * ch;
        }
        r->peak_bound[p] = sum;
        r->rms[p] = sqrt(sq / 2.0);
    }
}

/*
 * An undamped vehicle's peak bound and rms over the groups g of
 * numerically equal frequencies (relative 1e-9, whatever the tolerance),
 * c_gp = sum_{j in g} c_jp: peak_bound_p = sum_g |c_gp|, rms_p =
 * sqrt(sum_g |c_gp|^2 / 2) (docs/model.md section 4).  Not sum_h C_hp:
 * close but unequal frequencies of one harmonic beat up to their envelope.
 */
static void undamped_bounds(const struct ph_modal *md, const double complex *c,
                            struct ph_result *r)
{
    size_t n = md->n, m = md->m;

    for (size_t p = 0; p < m; p++) {
        double sum = 0.0, sq = 0.0;

        for (size_t j = 0; j < n;) {
            double f0 = md->frequency_hz[j], a;
            double complex cg = 0.0;

            for (; j < n && md->frequency_hz[j] - f0 <= EQUAL_FREQUENCY * f0;
                 j++)
                cg += c[j * m + p];
            a = modulus(cg);
            sum += a;
            sq += a * a;
        }
        r->peak_bound[p] = sum;
        r->rms[p] = sqrt(sq / 2.0);
    }
}

/* Amplitudes |d_kp| of a damped vehicle, at speed v and width. */
static void damped_amplitudes(const struct ph_modal *md,
                              const struct ph_road *road, double v,
                              double width, double complex *d, double *C)
{
    size_t cm = md->damped->count * md->m;

    damping_coefficients(md, road, v, width, d, NULL);
    for (size_t i = 0; i < cm; i++)
        C[i] = modulus(d[i]);
}

/*
 * One curve of the decaying amplitudes over grid g into *x (the grid's
 * points) and *coef (Km x points): against b/v at speed v, or with
 * by_speed against speed at the road's own widths.  d and C are the
 * caller's scratch.  False when out of memory (what was allocated is in
 * *x and *coef, for the caller to free).
 */
static bool damped_curve(const struct ph_modal *md, const struct ph_road *road,
                         const struct ph_grid *g, double v, bool by_speed,
                         size_t Km, double complex *d, double *C, double **x,
                         double **coef)
{
    size_t np = g->points;

    *x = malloc(np * sizeof(double));
    *coef = malloc(Km * np * sizeof(double));
    if (!*x || !*coef)
        return false;
    for (size_t i = 0; i < np; i++) {
        double t = coefficients_grid_point(g, i);

        (*x)[i] = t;
        if (by_speed)
            damped_amplitudes(md, road, t, 0.0, d, C);
        else
            damped_amplitudes(md, road, v, t * v, d, C);
        for (size_t hp = 0; hp < Km; hp++)
            (*coef)[hp * np + i] = C[hp];
    }
    return true;
}

/*
 * coefficients_compute for a damped vehicle: one decaying harmonic per
 * decaying mode (docs/model.md section 6), no phi or alpha, and the curves of
 * its amplitudes against b/v and speed.
 */
static ph_status compute_damped(const struct ph_modal *md,
                                const struct ph_road *road,
                                const struct ph_query *q, struct ph_result *out)
{
    const struct ph_damped *dd = md->damped;
    size_t K = dd->count, m = md->m;
    struct ph_result r = {0};
    struct ph_curves *cv = &r.curves;
    double complex *d = malloc(K * m * sizeof(*d));
    double *C = malloc(K * m * sizeof(double));
    bool single = road->count == 1;
    ph_status st = PH_E_NOMEM;

    r.m = m;
    r.damped = true;
    r.speed = q->speed;
    r.nharm = K;
    if (!d || !C ||
        result_alloc(&r, false, warning_capacity(md, road)) != PH_OK)
        goto done;
    damping_coefficients(md, road, q->speed, 0.0, d, &r.reference_time);
    for (size_t k = 0; k < K; k++) {
        struct ph_harmonic *hm = &r.harmonics[k];
        double complex l = dd->lambda[k];

        hm->damped = true;
        hm->frequency_hz = cimag(l) / (2.0 * M_PI);
        hm->decay_rate = -creal(l);
        hm->damping_ratio = -creal(l) / cabs(l);
        hm->first = k;
        hm->nmodes = 1;
        hm->gamma = hm->frequency_hz *
                    (single ? road->items[0].width : road->extent) / q->speed;
        for (size_t p = 0; p < m; p++) {
            hm->coefficients[p] = modulus(d[k * m + p]);
            hm->phase[p] = carg(d[k * m + p]);
            hm->envelope[p] = hm->coefficients[p];
        }
    }
    bounds(&r);
    zero_phases(&r);
    if (add_warnings(md, road, q->speed, &r) != PH_OK)
        goto done;
    if (q->want_b_over_v) {
        r.has_b_over_v = true;
        cv->nbv = q->b_over_v.points;
        if (!damped_curve(md, road, &q->b_over_v, q->speed, false, K * m, d, C,
                          &cv->b_over_v, &cv->coef_bv))
            goto done;
    }
    if (q->want_speed) {
        r.has_speed = true;
        cv->nspeed = q->speeds.points;
        if (!damped_curve(md, road, &q->speeds, q->speed, true, K * m, d, C,
                          &cv->speed, &cv->coef_speed))
            goto done;
    }
    st = PH_OK;
done:
    free(d);
    free(C);
    if (st != PH_OK) {
        coefficients_free(&r);
        return st;
    }
    *out = r;
    return PH_OK;
}

ph_status coefficients_compute(const struct ph_modal *md,
                               const struct ph_road *road,
                               const struct ph_query *q, struct ph_result *out,
                               struct ph_problem *pb)
{
    size_t n = md->n, m = md->m;
    struct ph_grouping g = {0};
    struct ph_result r = {0};
    double complex *c = NULL, *S = NULL;
    double *C = NULL;
    ph_status st = PH_OK;

    memset(out, 0, sizeof(*out));
    if (q->want_b_over_v && road->count != 1)
        return error_fault(pb, PH_E_INVALID, PH_FIELD_CURVES_B_OVER_V, 0, 0,
                           "curves against b/v are defined for a single "
                           "irregularity; for several only the speed curves "
                           "exist");
    if (md->damped != NULL) {
        if (compute_damped(md, road, q, out) != PH_OK)
            return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
        return PH_OK;
    }
    if (coefficients_group(md, q->tolerance, &g) != PH_OK)
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");

    r.m = m;
    r.speed = q->speed;
    r.nharm = g.count;
    c = malloc(n * m * sizeof(*c));
    S = malloc(n * sizeof(*S));
    C = malloc(g.count * m * sizeof(double));
    if (result_alloc(&r, road->count == 1, warning_capacity(md, road)) !=
            PH_OK ||
        !c || !S || !C) {
        st = PH_E_NOMEM;
        goto done;
    }

    coefficients_modal(md, road, q->speed, 0.0, c, &r.reference_time);
    fill_harmonics(md, road, &g, q, c, S, C, &r);
    undamped_bounds(md, c, &r);
    zero_phases(&r);
    st = add_warnings(md, road, q->speed, &r);
    if (st != PH_OK)
        goto done;

    if (q->want_b_over_v) {
        r.has_b_over_v = true;
        st = curves_b_over_v(md, road, &g, q, c, S, C, &r.curves);
        if (st != PH_OK)
            goto done;
    }
    if (q->want_speed) {
        r.has_speed = true;
        st = curves_speed(md, road, &g, q, c, S, C, &r.curves);
    }

done:
    free(c);
    free(S);
    free(C);
    coefficients_grouping_free(&g);
    if (st != PH_OK) {
        coefficients_free(&r);
        return error_fail(pb, st, NULL, "out of memory");
    }
    *out = r;
    return PH_OK;
}

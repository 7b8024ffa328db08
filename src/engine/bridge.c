/*
 * bridge: a simply supported span crossed by the vehicle, uncoupled in
 * closed form and coupled by GSL's rk8pd (see bridge.h for the method).
 */
#include "potholed/bridge.h"

#include <complex.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "engine/internal.h"
#include "potholed/damping.h"
#include "potholed/simulate.h"

/* Below this |z| the phi functions are summed as series. */
#define PHI_SERIES 0.5
#define PHI_TERMS  18
/* A divided difference of more than two nodes: the exponential of the
 * bidiagonal matrix, scaled to this norm, summed to this many terms. */
#define DD_MAX   4
#define DD_NORM  0.5
#define DD_TERMS 18
#define DD_SPLIT 0.05
/* Distinct input terms (sigma, j) whose divided differences are kept for
 * the step length: a cosine's three, a profile's two. */
#define DD_KEYS 6
/* The peak alone (no history): samples in blocks of BLOCK, a block's
 * samples computed only when a bound says one may exceed the largest of
 * the blocks' ends. */
#define BLOCK          8
#define BLOCK_CONTACTS 64
/* A step within this of the cached one reuses its exponentials. */
#define STEP_SAME 1e-12
/* The coupled integration: steps per shortest period, for the estimate. */
#define STEPS_PER_PERIOD 12.0
#define RHS_PER_STEP     13.0

void bridge_free(struct ph_bridge_result *r)
{
    free(r->frequencies_hz);
    free(r->time);
    free(r->quasi_static);
    for (int k = 0; k < 2; k++)
        free(r->resp[k].midspan);
    free(r->warnings.items);
    memset(r, 0, sizeof(*r));
}

/* ---- the bridge as given ------------------------------------------------ */

ph_status bridge_validate(struct ph_bridge *b, struct ph_problem *pb)
{
    struct ph_bridge c = *b;
    bool has_f = c.frequency_hz > 0, has_ei = c.flexural_rigidity > 0;
    ph_status st = PH_OK;

    if (!(isfinite(c.span) && c.span > 0 && c.span <= 1e4))
        st = error_fault(pb, PH_E_INVALID, PH_FIELD_BRIDGE_SPAN, 0, 0,
                         "must be a length in m above 0 and at most 10000");
    if (!(isfinite(c.mass_per_length) && c.mass_per_length > 0 &&
          c.mass_per_length <= 1e9))
        st = error_fault(pb, PH_E_INVALID, PH_FIELD_BRIDGE_MASS_PER_LENGTH, 0,
                         0, "must be a mass per length in kg/m above 0");
    if (!isfinite(c.frequency_hz) || c.frequency_hz < 0 || c.frequency_hz > 1e4)
        st = error_fault(pb, PH_E_INVALID, PH_FIELD_BRIDGE_FREQUENCY_HZ, 0, 0,
                         "must be a frequency in Hz above 0 and at most "
                         "10000");
    else if (!isfinite(c.flexural_rigidity) || c.flexural_rigidity < 0 ||
             c.flexural_rigidity > 1e16)
        st = error_fault(pb, PH_E_INVALID, PH_FIELD_BRIDGE_FLEXURAL_RIGIDITY, 0,
                         0,
                         "must be a flexural rigidity in N m^2 above 0 and "
                         "at most 1e16");
    else if (has_f && has_ei)
        st = error_fault(pb, PH_E_INVALID, PH_FIELD_BRIDGE_FLEXURAL_RIGIDITY, 0,
                         0,
                         "give exactly one of frequency_hz and "
                         "flexural_rigidity, not both");
    else if (!has_f && !has_ei)
        st = error_fault(pb, PH_E_INVALID, PH_FIELD_BRIDGE, 0, 0,
                         "give exactly one of frequency_hz (the first "
                         "mode's, above 0) and flexural_rigidity (above 0)");
    if (!(isfinite(c.damping_ratio) && c.damping_ratio >= 0 &&
          c.damping_ratio < 1))
        st = error_fault(pb, PH_E_INVALID, PH_FIELD_BRIDGE_DAMPING_RATIO, 0, 0,
                         "must be at least 0 and below 1");
    if (c.modes < 1 || c.modes > PH_BRIDGE_MAX_MODES)
        st =
            error_fault(pb, PH_E_INVALID, PH_FIELD_BRIDGE_MODES, 0, 0,
                        "must be an integer from 1 to %d", PH_BRIDGE_MAX_MODES);
    if (!(isfinite(c.start) && fabs(c.start) <= 1e5))
        st = error_fault(pb, PH_E_INVALID, PH_FIELD_BRIDGE_START, 0, 0,
                         "must be a road position in m, at most 100000 from "
                         "0");
    if (!(isfinite(c.after) && c.after >= 0 && c.after <= PH_MAX_DURATION))
        st = error_fault(pb, PH_E_INVALID, PH_FIELD_BRIDGE_AFTER, 0, 0,
                         "must be a duration in s, at least 0");
    if (!(isfinite(c.sample_rate) && c.sample_rate > 0 &&
          c.sample_rate <= PH_MAX_SAMPLE_RATE))
        st = error_fault(pb, PH_E_INVALID, PH_FIELD_BRIDGE_SAMPLE_RATE, 0, 0,
                         "must be a rate in Hz above 0 and at most 1e9");
    if (!(isfinite(c.band) && c.band >= 0 && c.band < 1))
        st = error_fault(pb, PH_E_INVALID, PH_FIELD_BRIDGE_BAND, 0, 0,
                         "must be a relative band, at least 0 and below 1");
    if (st != PH_OK)
        return st;
    {
        double k2 = (M_PI / c.span) * (M_PI / c.span);

        if (has_f) {
            double w1 = 2.0 * M_PI * c.frequency_hz, r = w1 / k2;

            c.flexural_rigidity = c.mass_per_length * r * r;
        } else {
            c.frequency_hz = k2 *
                             sqrt(c.flexural_rigidity / c.mass_per_length) /
                             (2.0 * M_PI);
        }
    }
    *b = c;
    return PH_OK;
}

/* The crossing's time span: t_start = min(0, x_0 / v), t_end. */
static void crossing(const struct ph_bridge *b, double l_max, double v,
                     double *t0, double *t1)
{
    *t0 = fmin(0.0, b->start / v);
    *t1 = (b->start + b->span + l_max) / v + b->after;
}

size_t bridge_samples(const struct ph_bridge *b, double l_max, double speed)
{
    double t0, t1;
    size_t n;

    if (!(speed > 0) || !(b->sample_rate > 0))
        return 0;
    crossing(b, l_max, speed, &t0, &t1);
    n = simulate_samples(t1 - t0, b->sample_rate);
    return n > PH_MAX_SAMPLES ? 0 : n;
}

/* The vehicle's decaying modes (its own for an undamped one). */
static size_t vehicle_modes(const struct ph_modal *md)
{
    return md->damped != NULL ? md->damped->count : md->n;
}

/* The highest frequency of the coupled system, rad/s. */
static double fastest(const struct ph_modal *md, const struct ph_bridge *b)
{
    double w = 2.0 * M_PI * b->frequency_hz * (double)(b->modes * b->modes);

    if (md->damped != NULL)
        for (size_t k = 0; k < md->damped->count; k++)
            w = fmax(w, cabs(md->damped->lambda[k]));
    else if (md->n > 0)
        w = fmax(w, md->omega[md->n - 1]);
    return w;
}

/* The work of `crossings` crossings (the road's, and the smooth road's
 * when 2) of each interaction in which. */
static double crossings_cost(const struct ph_modal *md,
                             const struct ph_road *road,
                             const struct ph_bridge *b, double speed,
                             enum ph_interaction which, double crossings)
{
    size_t N = bridge_samples(b, md->l_max, speed), m = md->m;
    double K = (double)vehicle_modes(md), nodd = (double)((b->modes + 1) / 2);
    double events = 2.0 * (double)m * ((double)pieces_per_contact(road) + 1);
    double cost = 0.0, t0, t1;

    if (N == 0)
        return INFINITY;
    crossing(b, md->l_max, speed, &t0, &t1);
    if (which & PH_BRIDGE_UNCOUPLED) {
        /* Every step: each odd mode's sums over the contacts and the
         * vehicle's modes (both crossings); every event's step its own
         * exponentials, and the input's terms their divided differences. */
        double per = nodd * 2.0 * ((double)m * (2.0 * K + 1.0) + 2.0 * K);

        cost += crossings * (((double)N + 2.0 * events) * (per / 4.0 + K) +
                             events * nodd * 2.0 * K * 8.0);
    }
    if (which & PH_BRIDGE_COUPLED) {
        double steps = fmax((double)N, STEPS_PER_PERIOD * (t1 - t0) *
                                           fastest(md, b) / (2.0 * M_PI));

        cost += crossings * (steps + 4.0 * events) * bridge_step_cost(md, b);
    }
    return cost;
}

double bridge_cost(const struct ph_modal *md, const struct ph_road *road,
                   const struct ph_bridge *b, double speed,
                   enum ph_interaction which)
{
    return crossings_cost(md, road, b, speed, which, 2.0);
}

double bridge_increment_cost(const struct ph_modal *md,
                             const struct ph_road *road,
                             const struct ph_bridge *b, double speed,
                             enum ph_interaction which)
{
    return crossings_cost(md, road, b, speed, which, 1.0);
}

double bridge_step_cost(const struct ph_modal *md, const struct ph_bridge *b)
{
    double K = (double)vehicle_modes(md), n = (double)b->modes;
    double m = (double)md->m;

    /* Each right-hand side: the modes' shapes at every contact, the
     * vehicle's modes and the loads, each bridge mode's sum. */
    return RHS_PER_STEP * (m * n + K * (m + 1.0) + n * (m + 1.0)) / 4.0;
}

/* ---- divided differences of the exponential ------------------------------ */

/* (e^z - 1) / z and (e^z - 1 - z) / z^2. */
static void phi12(double complex z, double complex *p1, double complex *p2)
{
    if (cabs(z) < PHI_SERIES) {
        double complex t1 = 1.0, t2 = 0.5, s1 = 0.0, s2 = 0.0;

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

/* integral_0^h e^{a (h - s)} e^{b s} ds, from the node of larger real part
 * (no overflow): h e^{b h} phi1((a - b) h). */
/* (e^z - 1) / z, by Horner's rule on its series below PHI_SERIES. */
static double complex phi1(double complex z)
{
    if (fabs(creal(z)) + fabs(cimag(z)) < PHI_SERIES) {
        /* sum_{k < 16} z^k / (k + 1)!: 0.5^16 / 17! is 4e-20. */
        double complex y = 1.0 / 17.0;

        for (int k = 16; k >= 2; k--)
            y = 1.0 + z * y / (double)k;
        return y;
    }
    return (cexp(z) - 1.0) / z;
}

static double complex dd2(double complex a, double complex b, double h)
{
    if (creal(a) > creal(b)) {
        double complex t = a;

        a = b;
        b = t;
    }
    return h * cexp(b * h) * phi1((a - b) * h);
}

/*
 * The divided difference of e^{h z} at the n nodes z (2 <= n <= DD_MAX)
 * times h^{n-1}: the corner (0, n-1) of exp(h J), J bidiagonal with z on
 * its diagonal and ones above, which is the iterated integral of the
 * nodes' exponentials.  Taylor series of the scaled matrix, then
 * squarings: exact to rounding at and near every coincidence.
 */
static double complex dd_exp(const double complex *z, int n, double h)
{
    double complex A[DD_MAX][DD_MAX] = {{0}}, E[DD_MAX][DD_MAX] = {{0}};
    double complex T[DD_MAX][DD_MAX], P[DD_MAX][DD_MAX];
    double complex c = 0.0;
    double norm = 0.0, scale = h;
    int sq = 0;

    /* exp(h J) = e^{h c} exp(h (J - c)): about the nodes' mean, the
     * series needs as few squarings as the nodes' spread asks. */
    for (int i = 0; i < n; i++)
        c += z[i] / (double)n;
    for (int i = 0; i < n; i++)
        norm = fmax(norm, cabs(z[i] - c) * h + h);
    while (norm > DD_NORM) {
        norm *= 0.5;
        scale *= 0.5;
        sq++;
    }
    for (int i = 0; i < n; i++) {
        A[i][i] = scale * (z[i] - c);
        if (i + 1 < n)
            A[i][i + 1] = scale;
        E[i][i] = 1.0;
    }
    memcpy(T, E, sizeof(T));
    /* E = sum_k A^k / k!; T the current term (upper triangular), until
     * it no longer changes E (||A|| <= 1/2: each term is half the last). */
    for (int k = 1; k <= DD_TERMS; k++) {
        double big = 0.0, small = 0.0;

        for (int i = 0; i < n; i++)
            for (int j = i; j < n; j++) {
                double complex s = 0.0;

                for (int l = i; l <= j; l++)
                    s += T[i][l] * A[l][j];
                P[i][j] = s / (double)k;
            }
        for (int i = 0; i < n; i++)
            for (int j = i; j < n; j++) {
                T[i][j] = P[i][j];
                E[i][j] += P[i][j];
                small =
                    fmax(small, fabs(creal(P[i][j])) + fabs(cimag(P[i][j])));
                big = fmax(big, fabs(creal(E[i][j])) + fabs(cimag(E[i][j])));
            }
        if (small <= 1e-18 * big)
            break;
    }
    while (sq-- > 0) {
        for (int i = 0; i < n; i++)
            for (int j = i; j < n; j++) {
                double complex s = 0.0;

                for (int l = i; l <= j; l++)
                    s += E[i][l] * E[l][j];
                P[i][j] = s;
            }
        for (int i = 0; i < n; i++)
            for (int j = i; j < n; j++)
                E[i][j] = P[i][j];
    }
    return cexp(h * c) * E[0][n - 1];
}

/*
 * The divided difference of e^{h z} at the n nodes z (n <= DD_MAX): by the
 * recurrence g[Z] = (g[Z - z_j] - g[Z - z_i]) / (z_i - z_j) over the two
 * nodes farthest apart while they are at least DD_SPLIT / h apart (which
 * loses at most about 2 / DD_SPLIT ulps), and by dd_exp once every node is
 * closer than that (where the series about their mean needs no squaring).
 */
static double complex dd_any(const double complex *z, int n, double h)
{
    double far = -1.0;
    int a = 0, b = 0;

    if (n == 2)
        return dd2(z[0], z[1], h);
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            double d = cabs(z[i] - z[j]);

            if (d > far) {
                far = d;
                a = i;
                b = j;
            }
        }
    if (far * h < DD_SPLIT)
        return dd_exp(z, n, h);
    {
        double complex za[DD_MAX], zb[DD_MAX];
        int na = 0, nb = 0;

        for (int i = 0; i < n; i++) {
            if (i != b)
                za[na++] = z[i];
            if (i != a)
                zb[nb++] = z[i];
        }
        return (dd_any(za, na, h) - dd_any(zb, nb, h)) / (z[a] - z[b]);
    }
}

/* ---- what both interactions share ---------------------------------------- */

/* An event (a contact entering or leaving the span or a piece), sorted. */
struct setup {
    const struct ph_modal *md;
    const struct ph_damped *dd; /* the decaying modes (own if undamped) */
    struct ph_damped *own;
    const struct ph_bridge *b;
    size_t m, K, N;
    double v, t0, t1, muL;
    double *tau; /* m: the time contact p reaches the first support */
    double *w;   /* N: w_n, rad/s                                  */
    struct contact_input *ci; /* m, NULL pieces for the smooth road */
    double *events;
    size_t nevents;
};

static void setup_free(struct setup *s)
{
    for (size_t p = 0; s->ci != NULL && p < s->m; p++)
        free(s->ci[p].p);
    free(s->ci);
    free(s->tau);
    free(s->w);
    free(s->events);
    damping_free(s->own);
    memset(s, 0, sizeof(*s));
}

/* Fills s for the crossing over road (NULL: the smooth road); false when
 * out of memory. */
static bool setup_init(struct setup *s, const struct ph_modal *md,
                       const struct ph_road *road, const struct ph_bridge *b,
                       double v)
{
    size_t m = md->m, per = road != NULL ? pieces_per_contact(road) : 0;
    bool ok;

    memset(s, 0, sizeof(*s));
    s->md = md;
    s->b = b;
    s->m = m;
    s->N = b->modes;
    s->v = v;
    s->muL = b->mass_per_length * b->span;
    crossing(b, md->l_max, v, &s->t0, &s->t1);
    s->dd = md->damped;
    if (s->dd == NULL)
        s->dd = s->own = damping_undamped(md);
    s->tau = malloc(m * sizeof(double));
    s->w = malloc(s->N * sizeof(double));
    s->ci = calloc(m, sizeof(*s->ci));
    s->events = malloc((2 * m * (per + 1) + 2) * sizeof(double));
    ok = s->dd != NULL && s->tau && s->w && s->ci && s->events;
    if (ok)
        s->K = s->dd->count;
    for (size_t n = 0; ok && n < s->N; n++)
        s->w[n] = 2.0 * M_PI * b->frequency_hz * (double)((n + 1) * (n + 1));
    for (size_t p = 0; ok && p < m; p++) {
        s->tau[p] = (md->l[p] + b->start) / v;
        s->events[s->nevents++] = s->tau[p];
        s->events[s->nevents++] = s->tau[p] + b->span / v;
        if (road != NULL) {
            ok = contact_pieces(road, v, md->l[p] / v, &s->ci[p]);
            for (size_t i = 0; ok && i < s->ci[p].count; i++) {
                s->events[s->nevents++] = s->ci[p].p[i].t0;
                s->events[s->nevents++] = s->ci[p].p[i].t1;
            }
        }
    }
    if (ok)
        qsort(s->events, s->nevents, sizeof(double), double_order);
    if (!ok)
        setup_free(s);
    return ok;
}

/* Whether contact p is on the span over the interval whose middle is t. */
static bool on_span(const struct setup *s, size_t p, double t)
{
    double xi = s->v * (t - s->tau[p]);

    return xi > 0.0 && xi < s->b->span;
}

/*
 * Walks the samples t_i = t_0 + i / fs, i < N: before each, `advance`
 * takes the state over every interval between events up to it; then
 * `sample` records it.
 */
typedef bool (*advance_fn)(void *ctx, double ta, double tb);
typedef void (*sample_fn)(void *ctx, size_t i, double t);

static bool walk(const struct setup *s, size_t N, advance_fn advance,
                 sample_fn sample, void *ctx)
{
    double tc = s->t0;
    size_t e = 0;

    for (size_t i = 0; i < N; i++) {
        double ti = s->t0 + (double)i / s->b->sample_rate;

        for (; e < s->nevents && s->events[e] <= ti; e++)
            if (s->events[e] > tc) {
                if (!advance(ctx, tc, s->events[e]))
                    return false;
                tc = s->events[e];
            }
        if (ti > tc) {
            if (!advance(ctx, tc, ti))
                return false;
            tc = ti;
        }
        sample(ctx, i, ti);
    }
    return true;
}

/*
 * The quasi-static midspan deflection (the static loads alone) at every
 * sample, into out (when not NULL), its largest into *peak: sum over the odd
 * modes of (2 / (mu L w_n^2)) sin(n pi / 2) sum_p F_static,p sin(n Omega_1
 * (t - tau_p)), Omega_1 = pi v / L, each sine the imaginary part of
 * e^{i n Omega_1 t} e^{-i n Omega_1 tau_p}.  False when out of memory.
 */
static bool quasi_static_all(const struct setup *s, size_t N, double *out,
                             double *peak)
{
    size_t m = s->m, nb = (s->N + 1) / 2;
    double L = s->b->span, Om1 = M_PI * s->v / L;
    double *cn = malloc(nb * sizeof(double));
    double complex *ph = malloc(nb * m * sizeof(double complex));
    double complex *sum = calloc(nb, sizeof(double complex));
    bool *on = calloc(m, sizeof(bool)), *was = calloc(m, sizeof(bool));
    bool ok = cn && ph && sum && on && was, have = false;

    *peak = -INFINITY;
    for (size_t k = 0; ok && k < nb; k++) {
        size_t n = 2 * k + 1;

        cn[k] =
            (k % 2 == 0 ? 2.0 : -2.0) / (s->muL * s->w[n - 1] * s->w[n - 1]);
        for (size_t p = 0; p < m; p++)
            ph[k * m + p] =
                s->md->static_forces[p] * expi(-(double)n * Om1 * s->tau[p]);
    }
    for (size_t i = 0; ok && i < N; i++) {
        double t = s->t0 + (double)i / s->b->sample_rate, y = 0.0;
        double complex e1, e2, e;

        /* At either support the sine is 0: in or out is the same. */
        for (size_t p = 0; p < m; p++) {
            double xi = s->v * (t - s->tau[p]);

            on[p] = xi > 0.0 && xi < L;
        }
        if (!have || memcmp(on, was, m * sizeof(bool)) != 0) {
            for (size_t k = 0; k < nb; k++) {
                sum[k] = 0.0;
                for (size_t p = 0; p < m; p++)
                    if (on[p])
                        sum[k] += ph[k * m + p];
            }
            memcpy(was, on, m * sizeof(bool));
            have = true;
        }
        e1 = expi(Om1 * t);
        e2 = e1 * e1;
        e = e1;
        for (size_t k = 0; k < nb; k++) {
            y += cn[k] * cimag(e * sum[k]);
            e *= e2;
        }
        if (out != NULL)
            out[i] = y;
        *peak = fmax(*peak, y);
    }
    free(cn);
    free(ph);
    free(sum);
    free(on);
    free(was);
    return ok;
}

/* ---- uncoupled: the closed form ------------------------------------------ */

/* One input term of a contact on the current interval: c s^j / j! e^{sigma
 * s} in u_s and cd the same in u_s' (s = t - t_a). */
struct term {
    size_t s;
    double complex sigma, c, cd;
    int j;
};

/* The exponentials of one step length h (the samples' repeat it). */
struct unc_cache {
    double h;
    double complex *El;      /* K: e^{lambda_k h}                       */
    double complex *I0;      /* K: integral of e^{lambda (h - s)}        */
    double complex *I1;      /* K: integral of e^{lambda (h - s)} s      */
    double complex *Ep;      /* nb: e^{p_n h}                             */
    double complex *Es;      /* nb x 2: dd2(p_n, i e Omega_n)             */
    double complex *Eh;      /* nb x 2 x K x 2: dd2(p_n, lambda' + i e W) */
    double W;                /* the sinusoid integrals' W                 */
    double complex *Jp, *Jm; /* K: dd2(lambda, +- i W)                */
    /* The input terms' divided differences for this h, by the term's
     * (sigma, j): DD_KEYS of them at a time, each nb x 2 x (2 K + 1)
     * values (the vehicle's modes, both branches, then the road's direct
     * term), NaN until computed. */
    unsigned gen; /* bumped at every refill */
    bool forced;  /* Es and Eh are of this h */
    size_t nkeys;
    double complex key_sigma[DD_KEYS];
    int key_j[DD_KEYS];
    double complex *kv; /* DD_KEYS x nb x 2 x (2 K + 1) */
};

static void cache_free(struct unc_cache *c)
{
    free(c->El);
    free(c->I0);
    free(c->I1);
    free(c->Ep);
    free(c->Es);
    free(c->Eh);
    free(c->Jp);
    free(c->Jm);
    free(c->kv);
}

static bool cache_init(struct unc_cache *c, size_t K, size_t nb)
{
    c->El = malloc((K + 1) * sizeof(double complex));
    c->I0 = malloc((K + 1) * sizeof(double complex));
    c->I1 = malloc((K + 1) * sizeof(double complex));
    c->Jp = malloc((K + 1) * sizeof(double complex));
    c->Jm = malloc((K + 1) * sizeof(double complex));
    c->Ep = malloc(nb * sizeof(double complex));
    c->Es = malloc(nb * 2 * sizeof(double complex));
    c->Eh = malloc(nb * 4 * (K + 1) * sizeof(double complex));
    c->kv = malloc(DD_KEYS * nb * 2 * (2 * K + 1) * sizeof(double complex));
    c->h = NAN;
    c->W = NAN;
    c->nkeys = 0;
    c->forced = false;
    return c->El && c->I0 && c->I1 && c->Jp && c->Jm && c->Ep && c->Es &&
           c->Eh && c->kv;
}

struct unc {
    const struct setup *s;
    bool dynamic;          /* the vehicle's dynamic loads (not smooth) */
    size_t nb;             /* odd bridge modes                         */
    double complex *p;     /* nb: the mode's exponent                  */
    double complex *kappa; /* nb: (2 / mu L) / (2 i Delta_n)           */
    double *Om;            /* nb: n pi v / L                           */
    double complex *eta;   /* nb                                       */
    double complex *q;     /* K: the vehicle's modes                   */
    double complex *qn;    /* K: scratch                               */
    double complex *b;     /* K x terms: the modes' input coefficients  */
    /* Over the contacts on the span (nb x 2 [x K]), for the set in on:
     * sum_p ph_p gv_kp, sum_p ph_p conj(gv_kp), sum_p ph_p F_static,p, with
     * ph_p = e^{-i e Omega_n tau_p} (nb x 2 x m). */
    double complex *G, *Gc, *GF, *ph;
    bool *on;      /* m: the set the sums are of          */
    bool sums;     /* whether they are of any set yet      */
    unsigned sgen; /* bumped at every new set            */
    /* From G x Eh[0] and Gc x Eh[1], the factors of Re q_k and Im q_k
     * (nb x 2 x K x 2), of the cache mc at its generation mcg and of the
     * sums at msg. */
    double complex *M;
    const struct unc_cache *mc;
    unsigned mcg, msg;
    struct term *terms;
    double complex **tslot; /* cap: each term's cached values (or NULL) */
    size_t cap;
    /* The samples' step length's, and any other's (an event's). */
    struct unc_cache cc[3]; /* the sample step's, the block's, others' */
    bool saw_input;         /* an input term was active since it was cleared */
    struct unc_cache *c;
    double *out; /* the midspan samples, or NULL */
    double peak, peak_t, qs_peak;
};

static void unc_free(struct unc *u)
{
    free(u->p);
    free(u->kappa);
    free(u->Om);
    free(u->eta);
    free(u->q);
    free(u->qn);
    free(u->b);
    free(u->G);
    free(u->Gc);
    free(u->GF);
    free(u->ph);
    free(u->on);
    free(u->M);
    free(u->terms);
    free(u->tslot);
    for (int i = 0; i < 3; i++)
        cache_free(&u->cc[i]);
}

static bool unc_init(struct unc *u, const struct setup *s, bool dynamic)
{
    size_t K = s->K, nb = (s->N + 1) / 2, per = 0;
    double zb = s->b->damping_ratio;
    bool ok;

    memset(u, 0, sizeof(*u));
    u->s = s;
    u->dynamic = dynamic;
    u->nb = nb;
    for (size_t p = 0; p < s->m; p++)
        per += s->ci[p].count;
    u->cap = 3 * per + 3;
    u->p = malloc(nb * sizeof(*u->p));
    u->kappa = malloc(nb * sizeof(*u->kappa));
    u->Om = malloc(nb * sizeof(double));
    u->eta = calloc(nb, sizeof(*u->eta));
    u->q = calloc(K + 1, sizeof(*u->q));
    u->qn = calloc(K + 1, sizeof(*u->qn));
    u->b = calloc((K + 1) * u->cap, sizeof(*u->b));
    u->G = calloc(nb * 2 * (K + 1), sizeof(*u->G));
    u->Gc = calloc(nb * 2 * (K + 1), sizeof(*u->Gc));
    u->GF = calloc(nb * 2, sizeof(*u->GF));
    u->ph = calloc(nb * 2 * s->m, sizeof(*u->ph));
    u->on = calloc(s->m, sizeof(bool));
    u->M = calloc(nb * 4 * (K + 1), sizeof(*u->M));
    u->terms = malloc(u->cap * sizeof(*u->terms));
    u->tslot = malloc(u->cap * sizeof(*u->tslot));
    ok = cache_init(&u->cc[0], K, nb) && cache_init(&u->cc[1], K, nb) &&
         cache_init(&u->cc[2], K, nb) && u->p && u->kappa && u->Om && u->eta &&
         u->q && u->qn && u->b && u->G && u->Gc && u->GF && u->ph && u->on &&
         u->terms && u->M && u->tslot;
    u->c = &u->cc[0];
    for (size_t k = 0; ok && k < nb; k++) {
        size_t n = 2 * k; /* mode n + 1, odd */
        double w = s->w[n], wd = w * sqrt(1.0 - zb * zb);

        u->p[k] = -zb * w + I * wd;
        /* Delta = p - conj(p) = 2 i w_d. */
        u->kappa[k] = (2.0 / s->muL) / (2.0 * I * (2.0 * I * wd));
        u->Om[k] = (double)(n + 1) * M_PI * s->v / s->b->span;
        for (size_t p = 0; p < s->m; p++) {
            u->ph[(k * 2) * s->m + p] = expi(-u->Om[k] * s->tau[p]);
            u->ph[(k * 2 + 1) * s->m + p] = expi(u->Om[k] * s->tau[p]);
        }
    }
    u->peak = -INFINITY;
    u->qs_peak = -INFINITY;
    if (!ok)
        unc_free(u);
    return ok;
}

/* The cached exponentials for step h. */
static void unc_cache_at(struct unc *u, double h)
{
    const struct setup *s = u->s;
    struct unc_cache *c;
    size_t K = s->K;

    /* The samples' step in the first cache, any other in the second. */
    {
        double k = h * s->b->sample_rate;

        u->c = c = &u->cc[fabs(k - 1.0) <= STEP_SAME                     ? 0
                          : fabs(k - (double)BLOCK) <= STEP_SAME * BLOCK ? 1
                                                                         : 2];
    }
    if (fabs(h - c->h) <= STEP_SAME * h)
        return;
    c->h = h;
    c->W = NAN;
    c->nkeys = 0;
    c->gen++;
    for (size_t k = 0; k < K; k++) {
        double complex l = s->dd->lambda[k], p1, p2;

        c->El[k] = cexp(l * h);
        phi12(l * h, &p1, &p2);
        c->I0[k] = h * p1;
        c->I1[k] = h * h * p2;
    }
    for (size_t b = 0; b < u->nb; b++)
        c->Ep[b] = cexp(u->p[b] * h);
    c->forced = false;
}

/* The cache's divided differences of the forced bridge modes, once a step
 * of its length has a contact on the span. */
static void unc_cache_forced(struct unc *u)
{
    const struct setup *s = u->s;
    struct unc_cache *c = u->c;
    size_t K = s->K;
    double h = c->h;

    if (c->forced)
        return;
    c->forced = true;
    c->gen++;
    for (size_t b = 0; b < u->nb; b++) {
        double complex p = u->p[b];

        for (int e = 0; e < 2; e++) {
            double complex iO = (e == 0 ? I : -I) * u->Om[b];

            c->Es[b * 2 + e] = dd2(p, iO, h);
            for (size_t k = 0; u->dynamic && k < K; k++) {
                double complex l = s->dd->lambda[k];
                double complex *E = &c->Eh[((b * 2 + e) * K + k) * 2];

                E[0] = dd2(p, l + iO, h);
                E[1] = dd2(p, conj(l) + iO, h);
            }
        }
    }
}

/* The input terms of the interval [ta, ...) whose middle is mid. */
static size_t unc_terms(struct unc *u, double ta, double mid)
{
    const struct setup *s = u->s;
    size_t nt = 0;

    for (size_t p = 0; p < s->m; p++) {
        const struct contact_input *ci = &s->ci[p];

        for (size_t i = 0; i < ci->count && ci->p[i].t0 <= mid; i++) {
            const struct piece *pc = &ci->p[i];

            if (!(mid < pc->t1))
                continue;
            if (pc->kind == PIECE_LINEAR) {
                double ua = pc->u0 + pc->g * (ta - pc->t0);

                u->terms[nt++] = (struct term){p, 0.0, ua, pc->g, 0};
                u->terms[nt++] = (struct term){p, 0.0, pc->g, 0.0, 1};
            } else {
                double complex A = pc->A * expi(pc->W * (ta - pc->t0));
                double complex iW = I * pc->W;

                u->terms[nt++] = (struct term){p, 0.0, pc->c0, 0.0, 0};
                u->terms[nt++] = (struct term){p, iW, 0.5 * A, 0.5 * iW * A, 0};
                u->terms[nt++] =
                    (struct term){p, -iW, 0.5 * conj(A), 0.5 * conj(iW * A), 0};
            }
        }
    }
    return nt;
}

/* integral_0^h e^{l (h - s)} s^j / j! e^{sigma s} ds, the cached ones for
 * the common nodes. */
static double complex vehicle_dd(struct unc *u, size_t k, const struct term *t,
                                 double h)
{
    double complex l = u->s->dd->lambda[k];

    if (t->sigma == 0.0)
        return t->j == 0 ? u->c->I0[k] : u->c->I1[k];
    {
        double W = cimag(t->sigma);

        if (!(u->c->W == fabs(W))) {
            u->c->W = fabs(W);
            for (size_t kk = 0; kk < u->s->K; kk++) {
                double complex ll = u->s->dd->lambda[kk];

                u->c->Jp[kk] = dd2(ll, I * u->c->W, h);
                u->c->Jm[kk] = dd2(ll, -I * u->c->W, h);
            }
        }
        (void)l;
        return W > 0 ? u->c->Jp[k] : u->c->Jm[k];
    }
}

/* The nodes [first, second?, (sigma)^(j+1)]: their divided difference. */
static double complex term_dd(double complex first, const double complex *mid,
                              double complex sigma, int j, double h)
{
    double complex z[DD_MAX];
    int n = 0;

    z[n++] = first;
    if (mid != NULL)
        z[n++] = *mid;
    for (int r = 0; r <= j; r++)
        z[n++] = sigma;
    return dd_any(z, n, h);
}

/* The sums over the contacts on the span, when that set is not the last
 * one's. */
static void unc_sums(struct unc *u, const bool *on)
{
    const struct setup *s = u->s;
    const struct ph_damped *dd = s->dd;
    size_t K = s->K, m = s->m;

    if (u->sums && memcmp(on, u->on, m * sizeof(bool)) == 0)
        return;
    memcpy(u->on, on, m * sizeof(bool));
    u->sums = true;
    u->sgen++;
    for (size_t be = 0; be < u->nb * 2; be++) {
        u->GF[be] = 0.0;
        for (size_t k = 0; k < K; k++)
            u->G[be * K + k] = u->Gc[be * K + k] = 0.0;
        for (size_t p = 0; p < m; p++) {
            double complex ph = u->ph[be * m + p];

            if (!on[p])
                continue;
            u->GF[be] += ph * s->md->static_forces[p];
            for (size_t k = 0; u->dynamic && k < K; k++) {
                u->G[be * K + k] += ph * dd->gv[k * m + p];
                u->Gc[be * K + k] += ph * conj(dd->gv[k * m + p]);
            }
        }
    }
}

/* The cached values of term t's (sigma, j) for this h, or NULL when
 * DD_KEYS others hold the cache. */
static double complex *term_values(struct unc *u, const struct term *t)
{
    struct unc_cache *c = u->c;
    size_t per = u->nb * 2 * (2 * u->s->K + 1);

    for (size_t k = 0; k < c->nkeys; k++)
        if (c->key_sigma[k] == t->sigma && c->key_j[k] == t->j)
            return c->kv + k * per;
    if (c->nkeys == DD_KEYS)
        return NULL;
    c->key_sigma[c->nkeys] = t->sigma;
    c->key_j[c->nkeys] = t->j;
    for (size_t i = 0; i < per; i++)
        c->kv[c->nkeys * per + i] = NAN;
    return c->kv + c->nkeys++ * per;
}

/* term_dd through the cache: slot (of term_values, or NULL) index i. */
static double complex cached_dd(double complex *slot, size_t i,
                                double complex first, const double complex *mid,
                                double complex sigma, int j, double h)
{
    double complex v;

    if (slot != NULL && !isnan(creal(slot[i])))
        return slot[i];
    v = term_dd(first, mid, sigma, j, h);
    if (slot != NULL)
        slot[i] = v;
    return v;
}

static bool unc_advance(void *ctx, double ta, double tb)
{
    struct unc *u = ctx;
    const struct setup *s = u->s;
    const struct ph_damped *dd = s->dd;
    const double *kint = s->md->kint;
    size_t K = s->K, m = s->m, nt = 0;
    double h = tb - ta, mid = 0.5 * (ta + tb);
    bool any_on = false, on[64];
    bool *onp = m <= 64 ? on : NULL;
    bool *heap = NULL;

    if (onp == NULL) {
        heap = malloc(m * sizeof(bool));
        if (heap == NULL)
            return false;
        onp = heap;
    }
    for (size_t p = 0; p < m; p++)
        any_on |= onp[p] = on_span(s, p, mid);
    unc_cache_at(u, h);
    if (u->dynamic) {
        nt = unc_terms(u, ta, mid);
        u->saw_input |= nt > 0;
        for (size_t k = 0; k < K; k++)
            for (size_t t = 0; t < nt; t++) {
                const struct term *tm = &u->terms[t];

                u->b[k * u->cap + t] = dd->wk[k * m + tm->s] * tm->c +
                                       dd->wc[k * m + tm->s] * tm->cd;
            }
    }
    if (any_on) {
        unc_cache_forced(u);
        unc_sums(u, onp);
        for (size_t t = 0; t < nt; t++)
            u->tslot[t] = term_values(u, &u->terms[t]);
        if (u->dynamic &&
            (u->mc != u->c || u->mcg != u->c->gen || u->msg != u->sgen)) {
            for (size_t be = 0; be < u->nb * 2; be++)
                for (size_t k = 0; k < K; k++) {
                    const double complex *E = &u->c->Eh[(be * K + k) * 2];

                    double complex m0 = u->G[be * K + k] * E[0];
                    double complex m1 = u->Gc[be * K + k] * E[1];

                    /* m0 q + m1 conj(q) = (m0 + m1) Re q + i (m0 - m1)
                     * Im q, halved as the loads' Re is. */
                    u->M[(be * K + k) * 2] = 0.5 * (m0 + m1);
                    u->M[(be * K + k) * 2 + 1] = 0.5 * I * (m0 - m1);
                }
            u->mc = u->c;
            u->mcg = u->c->gen;
            u->msg = u->sgen;
        }
    }
    for (size_t bi = 0; any_on && bi < u->nb; bi++) {
        double complex pn = u->p[bi], acc = 0.0, rot = expi(u->Om[bi] * ta);

        for (int e = 0; e < 2; e++) {
            double sgn = e == 0 ? 1.0 : -1.0;
            size_t be = bi * 2 + (size_t)e;
            double complex iO = sgn * I * u->Om[bi];
            /* A_p = sgn e^{i sgn Omega (t_a - tau_p)} = R ph_p. */
            double complex R = sgn * (e == 0 ? rot : conj(rot));
            double complex part = u->GF[be] * u->c->Es[be];
            const double complex *G = u->G + be * K, *Gc = u->Gc + be * K;

            for (size_t k = 0; u->dynamic && nt == 0 && k < K; k++) {
                const double complex *Mk = &u->M[(be * K + k) * 2];

                part -= Mk[0] * creal(u->q[k]) + Mk[1] * cimag(u->q[k]);
            }
            for (size_t k = 0; u->dynamic && nt > 0 && k < K; k++) {
                const double complex *E = &u->c->Eh[(be * K + k) * 2];
                double complex x = u->q[k] * E[0], xc = conj(u->q[k]) * E[1];
                double complex l = dd->lambda[k];
                double complex lm = l + iO, lc = conj(l) + iO;

                for (size_t t = 0; t < nt; t++) {
                    const struct term *tm = &u->terms[t];
                    double complex bk = u->b[k * u->cap + t];
                    double complex *slot;
                    size_t at = be * (2 * K + 1) + 2 * k;

                    if (bk == 0.0)
                        continue;
                    slot = u->tslot[t];
                    x += bk *
                         cached_dd(slot, at, pn, &lm, tm->sigma + iO, tm->j, h);
                    xc += conj(bk) * cached_dd(slot, at + 1, pn, &lc,
                                               conj(tm->sigma) + iO, tm->j, h);
                }
                part -= 0.5 * (G[k] * x + Gc[k] * xc);
            }
            /* The road's direct term, K_int u + C_int u', of each contact
             * on the span. */
            for (size_t p = 0; p < m && nt > 0; p++) {
                if (!onp[p])
                    continue;
                for (size_t t = 0; t < nt; t++) {
                    const struct term *tm = &u->terms[t];
                    double complex d = kint[p * m + tm->s] * tm->c +
                                       dd->cint[p * m + tm->s] * tm->cd;

                    if (d != 0.0)
                        part += u->ph[be * m + p] * d *
                                cached_dd(u->tslot[t], be * (2 * K + 1) + 2 * K,
                                          pn, NULL, tm->sigma + iO, tm->j, h);
                }
            }
            acc += R * part;
        }
        u->eta[bi] = u->c->Ep[bi] * u->eta[bi] + u->kappa[bi] * acc;
    }
    if (!any_on)
        for (size_t bi = 0; bi < u->nb; bi++)
            u->eta[bi] *= u->c->Ep[bi];
    if (u->dynamic) {
        for (size_t k = 0; k < K; k++) {
            double complex x = u->c->El[k] * u->q[k];

            for (size_t t = 0; t < nt; t++)
                x += u->b[k * u->cap + t] * vehicle_dd(u, k, &u->terms[t], h);
            u->qn[k] = x;
        }
        memcpy(u->q, u->qn, K * sizeof(*u->q));
    }
    free(heap);
    return true;
}

static double unc_midspan(const struct unc *u)
{
    double y = 0.0;

    for (size_t bi = 0; bi < u->nb; bi++)
        y += (bi % 2 == 0 ? 2.0 : -2.0) * creal(u->eta[bi]);
    return y;
}

static void unc_sample(void *ctx, size_t i, double t)
{
    struct unc *u = ctx;
    double y = unc_midspan(u);

    if (u->out != NULL)
        u->out[i] = y;
    if (y > u->peak) {
        u->peak = y;
        u->peak_t = t;
    }
}

/* ---- the peak alone: blocks of samples and a bound on each -------------- */

/* The state at a block's first sample. */
struct node {
    size_t i;   /* the sample                                      */
    double w;   /* the midspan deflection                          */
    bool dirty; /* the block after it had an event or input inside */
};

/* The contacts on the span over the block from t (its middle mid). */
static void block_on(const struct setup *s, double mid, bool *on)
{
    for (size_t p = 0; p < s->m; p++)
        on[p] = on_span(s, p, mid);
}

/* The road's input over a block: per contact, bounds on |u|, |u'| and
 * |u''| over it, and the pieces under the contact in it (first..last of
 * its sorted pieces; none when first == last). */
struct block_input {
    double *U, *U1, *U2;  /* m */
    size_t *first, *last; /* m */
};

/* The pieces under each contact in the block whose middle is mid; *from
 * (m) the first piece of each not yet over, for blocks in time order. */
static void block_pieces(const struct setup *s, double mid, size_t *from,
                         struct block_input *in)
{
    for (size_t p = 0; p < s->m; p++) {
        const struct contact_input *ci = &s->ci[p];
        size_t i;

        while (from[p] < ci->count && ci->p[from[p]].t1 <= mid)
            from[p]++;
        in->U[p] = in->U1[p] = in->U2[p] = 0.0;
        in->first[p] = in->last[p] = from[p];
        for (i = from[p]; i < ci->count && ci->p[i].t0 <= mid; i++) {
            const struct piece *pc = &ci->p[i];

            if (!(mid < pc->t1))
                continue;
            if (pc->kind == PIECE_LINEAR) {
                in->U[p] += fmax(fabs(pc->u0),
                                 fabs(pc->u0 + pc->g * (pc->t1 - pc->t0)));
                in->U1[p] += fabs(pc->g);
            } else {
                double a = cabs(pc->A);

                in->U[p] += fabs(pc->c0) + a;
                in->U1[p] += pc->W * a;
                in->U2[p] += pc->W * pc->W * a;
            }
        }
        in->last[p] = i;
    }
}

/*
 * At t, the start or the end of a block of length H with no event inside,
 * the midspan deflection's rate w'(t) (the tyre loads with the pieces of
 * the block, in); and, from the state at the block's start, a bound W2 H^2
 * / 8 past the slope over half the block, W2 >= |w''| over all of it.
 * Over the block, with the input's bounds U, U', U'' (in): |q_k| <= Q_k =
 * |q_k(t)| + H sum_s (|wk_ks| U_s + |wc_ks| U'_s) (Re lambda <= 0), |q_k'|
 * <= |lambda_k| Q_k + sum_s (...), so the tyre loads |P_p| <= Pm_p =
 * F_static,p + sum_k |gv_kp| Q_k + sum_s (|K_int| U + |C_int| U')_ps and
 * |P_p'| <= sum_k |gv_kp| |q_k'| + sum_s (|K_int| U' + |C_int| U'')_ps;
 * each mode's forcing |g_n| <= Gm_n = (2 / mu L) sum_p Pm_p and |g_n'| <=
 * (2 / mu L) sum_p (|P_p'| + Omega_n Pm_p); |eta_n| <= |eta_n(t)| + H Gm_n
 * / |Delta_n|, |eta_n'| <= |p_n| |eta_n| + Gm_n / |Delta_n|, |eta_n''| <=
 * |p_n| |eta_n'| + |g_n'| / |Delta_n|; and w'' = sum 2 Re eta_n'' sin(n pi
 * / 2).  Moduli are bounded by |Re| + |Im|.
 */
static void block_slope(const struct unc *u, double t, double H, const bool *on,
                        const struct block_input *in, double *dw, double *bump)
{
    const struct setup *s = u->s;
    const struct ph_damped *dd = s->dd;
    const double *kint = s->md->kint;
    size_t m = s->m, K = s->K;
    double pm = 0.0, dpm = 0.0, w2 = 0.0, d = 0.0;
    double P[BLOCK_CONTACTS], r[BLOCK_CONTACTS], dr[BLOCK_CONTACTS];

#define MOD(z) (fabs(creal(z)) + fabs(cimag(z)))
    for (size_t p = 0; p < m; p++) {
        r[p] = dr[p] = 0.0;
        for (size_t i = in->first[p]; i < in->last[p]; i++) {
            double a, b;

            piece_value(&s->ci[p].p[i], t, &a, &b);
            r[p] += a;
            dr[p] += b;
        }
    }
    for (size_t p = 0; p < m; p++) {
        double a = fabs(s->md->static_forces[p]), da = 0.0;

        P[p] = s->md->static_forces[p];
        for (size_t q = 0; q < m; q++)
            P[p] += kint[p * m + q] * r[q] + dd->cint[p * m + q] * dr[q];
        if (!on[p] || bump == NULL) {
            for (size_t k = 0; u->dynamic && k < K; k++)
                P[p] -= creal(dd->gv[k * m + p] * u->q[k]);
            continue;
        }
        for (size_t k = 0; u->dynamic && k < K; k++) {
            double complex gq = dd->gv[k * m + p] * u->q[k];
            double g = MOD(dd->gv[k * m + p]), Q = MOD(u->q[k]), f = 0.0;

            for (size_t q = 0; q < m; q++)
                f += MOD(dd->wk[k * m + q]) * in->U[q] +
                     MOD(dd->wc[k * m + q]) * in->U1[q];
            Q += H * f;
            P[p] -= creal(gq);
            a += g * Q;
            da += g * (MOD(dd->lambda[k]) * Q + f);
        }
        for (size_t q = 0; q < m; q++) {
            a += fabs(kint[p * m + q]) * in->U[q] +
                 fabs(dd->cint[p * m + q]) * in->U1[q];
            da += fabs(kint[p * m + q]) * in->U1[q] +
                  fabs(dd->cint[p * m + q]) * in->U2[q];
        }
        pm += a;
        dpm += da;
    }
    for (size_t bi = 0; bi < u->nb; bi++) {
        double complex pn = u->p[bi], g = 0.0, rot = expi(u->Om[bi] * t);
        double delta = 2.0 * cimag(pn), Om = u->Om[bi];
        double sg = bi % 2 == 0 ? 2.0 : -2.0;

        /* sin(Omega (t - tau_p)) = Im e^{i Omega t} e^{-i Omega tau_p}. */
        for (size_t p = 0; p < m; p++)
            if (on[p])
                g += P[p] * cimag(rot * u->ph[(bi * 2) * m + p]);
        g *= 2.0 / s->muL;
        /* eta' = p eta + g / Delta, Delta = 2 i w_d. */
        d += sg * creal(pn * u->eta[bi] + g / (I * delta));
        if (bump != NULL) {
            double Gm = 2.0 / s->muL * pm, dG = 2.0 / s->muL * (dpm + Om * pm);
            double eta = MOD(u->eta[bi]) + H * Gm / delta;
            double d1 = MOD(pn) * eta + Gm / delta;

            w2 += 2.0 * (MOD(pn) * d1 + dG / delta);
        }
    }
#undef MOD
    *dw = d;
    if (bump != NULL)
        *bump = w2 * H * H / 8.0;
}

static void best(double y, double t, double *peak, double *peak_t)
{
    if (y > *peak || (y == *peak && t < *peak_t)) {
        *peak = y;
        *peak_t = t;
    }
}

/* Steps u from sample ia (state at tc, events from *e) to sample ib,
 * sampling each into *peak; false when out of memory. */
static bool fine_walk(struct unc *u, size_t ia, size_t ib, double tc, size_t *e,
                      double *peak, double *peak_t)
{
    const struct setup *s = u->s;

    for (size_t i = ia + 1; i <= ib; i++) {
        double ti = s->t0 + (double)i / s->b->sample_rate;

        for (; *e < s->nevents && s->events[*e] <= ti; (*e)++)
            if (s->events[*e] > tc) {
                if (!unc_advance(u, tc, s->events[*e]))
                    return false;
                tc = s->events[*e];
            }
        if (ti > tc) {
            if (!unc_advance(u, tc, ti))
                return false;
            tc = ti;
        }
        best(unc_midspan(u), ti, peak, peak_t);
    }
    return true;
}

/* Whether the block (ta, tb) has no event inside; *e the first event not
 * before ta, for blocks in time order. */
static bool block_quiet(const struct setup *s, double ta, double tb, size_t *e)
{
    for (; *e < s->nevents && s->events[*e] <= ta; (*e)++)
        ;
    return !(*e < s->nevents && s->events[*e] < tb);
}

/*
 * The uncoupled peak without the history.  The samples go in blocks of
 * BLOCK: a block with an event inside is walked sample by sample; any
 * other is crossed in one exact step (the closed form has no step length),
 * and its ends kept.  Then a quiet block's inner samples
 * are computed from its start only where its bound, max(w_a, w_b, w_a +
 * w'_a H / 2 + W2 H^2 / 8, w_b - w'_b H / 2 + W2 H^2 / 8) (block_slope),
 * reaches the largest sample so far.  The peak is the sample walking them
 * all finds, and its first time.
 */
static bool uncoupled_peak(struct unc *u, size_t N, double *peak,
                           double *peak_t)
{
    const struct setup *s = u->s;
    size_t K = s->K, nb = u->nb, nn = (N - 1) / BLOCK + 1, e = 0, eq = 0;
    size_t stride = K + nb;
    double fs = s->b->sample_rate, tc = s->t0;
    struct node *nd;
    double complex *st;
    bool *on = calloc(s->m + 1, sizeof(bool)), ok = true;
    size_t *first = calloc(s->m + 1, sizeof(size_t));

    if (N - 1 > (nn - 1) * BLOCK)
        nn++;
    struct block_input in;
    double *ub = calloc(3 * (s->m + 1), sizeof(double));
    size_t *pr = calloc(2 * (s->m + 1), sizeof(size_t));

    in = (struct block_input){ub, ub + s->m + 1, ub + 2 * (s->m + 1), pr,
                              pr + s->m + 1};
    nd = calloc(nn, sizeof(*nd));
    st = malloc(nn * stride * sizeof(double complex));
    ok = nd && st && on && first && ub && pr;
    *peak = -INFINITY;
    *peak_t = s->t0;
    for (size_t j = 0; ok && j < nn; j++) {
        size_t i = j * BLOCK < N - 1 ? j * BLOCK : N - 1;
        double ti = s->t0 + (double)i / fs;

        if (j > 0) {
            size_t ip = nd[j - 1].i;
            double tp = s->t0 + (double)ip / fs;

            nd[j - 1].dirty = !block_quiet(s, tp, ti, &eq);
            if (nd[j - 1].dirty) {
                ok = fine_walk(u, ip, i, tc, &e, peak, peak_t);
            } else {
                for (; e < s->nevents && s->events[e] <= ti; e++)
                    ;
                ok = unc_advance(u, tc, ti);
                best(unc_midspan(u), ti, peak, peak_t);
            }
            tc = ti;
        } else {
            best(unc_midspan(u), ti, peak, peak_t);
        }
        nd[j].i = i;
        nd[j].w = unc_midspan(u);
        memcpy(st + j * stride, u->q, K * sizeof(double complex));
        memcpy(st + j * stride + K, u->eta, nb * sizeof(double complex));
    }
    for (size_t j = 0; ok && j + 1 < nn; j++) {
        size_t ia = nd[j].i, ib = nd[j + 1].i, ev = 0;
        double ta = s->t0 + (double)ia / fs, tb = s->t0 + (double)ib / fs;
        double H = tb - ta, dwa, dwb, ba, U;

        if (nd[j].dirty || ib - ia < 2)
            continue; /* walked already, or no sample inside */
        block_on(s, 0.5 * (ta + tb), on);
        block_pieces(s, 0.5 * (ta + tb), first, &in);
        memcpy(u->q, st + (j + 1) * stride, K * sizeof(double complex));
        memcpy(u->eta, st + (j + 1) * stride + K, nb * sizeof(double complex));
        block_slope(u, tb, H, on, &in, &dwb, NULL);
        memcpy(u->q, st + j * stride, K * sizeof(double complex));
        memcpy(u->eta, st + j * stride + K, nb * sizeof(double complex));
        block_slope(u, ta, H, on, &in, &dwa, &ba);
        U = fmax(fmax(nd[j].w, nd[j + 1].w),
                 fmax(nd[j].w + 0.5 * H * dwa + ba,
                      nd[j + 1].w - 0.5 * H * dwb + ba));
        /* Rounding's margin: what is within it is computed. */
        if (U + 1e-12 * (fabs(U) + fabs(*peak)) < *peak)
            continue;
        while (ev < s->nevents && s->events[ev] <= ta)
            ev++;
        ok = fine_walk(u, ia, ib - 1, ta, &ev, peak, peak_t);
    }
    free(nd);
    free(st);
    free(on);
    free(first);
    free(ub);
    free(pr);
    return ok;
}

/* The uncoupled crossing: peak and time into *peak, *peak_t; the history
 * into out (NULL: none, and the peak by blocks).  False when out of
 * memory. */
static bool uncoupled(const struct setup *s, bool dynamic, size_t N,
                      double *out, double *peak, double *peak_t)
{
    struct unc u;
    bool ok;

    if (!unc_init(&u, s, dynamic))
        return false;
    /* block_slope's loads are on its stack: BLOCK_CONTACTS at most. */
    if (out == NULL && s->m <= BLOCK_CONTACTS) {
        ok = uncoupled_peak(&u, N, peak, peak_t);
        unc_free(&u);
        return ok;
    }
    u.out = out;
    ok = walk(s, N, unc_advance, unc_sample, &u);
    *peak = u.peak;
    *peak_t = u.peak_t;
    unc_free(&u);
    return ok;
}

/* ---- coupled: GSL's rk8pd -------------------------------------------------
 */

struct cpl {
    const struct setup *s;
    bool road;            /* the irregularity (false: the smooth road) */
    size_t dim;           /* 2 K + 2 N                                  */
    bool *on;             /* m: on the span over the current interval   */
    size_t *first, *last; /* m: the current interval's active pieces   */
    double *phi, *dphi;   /* m x N: the shapes and slopes at xi_p       */
    double *u, *du, *F;   /* m                                          */
    double *y, *scale;    /* dim                                        */
    double *out;
    double peak, peak_t;
    size_t steps, max_steps;
    int gsl_status;
};

static int cpl_rhs(double t, const double y[], double dy[], void *params)
{
    struct cpl *c = params;
    const struct setup *s = c->s;
    const struct ph_damped *dd = s->dd;
    size_t K = s->K, N = s->N, m = s->m;
    const double *wq = y + 2 * K;
    double L = s->b->span, v = s->v, zb = s->b->damping_ratio;

    for (size_t p = 0; p < m; p++) {
        double r = 0.0, dr = 0.0;

        if (c->road)
            for (size_t i = c->first[p]; i < c->last[p]; i++) {
                double a, b;

                piece_value(&s->ci[p].p[i], t, &a, &b);
                r += a;
                dr += b;
            }
        if (c->on[p]) {
            double xi = v * (t - s->tau[p]), th = M_PI * xi / L;
            double sn = sin(th), cs = cos(th), s0 = 0.0, s1 = sn, c0 = 1.0,
                   c1 = cs, w = 0.0, dw = 0.0;
            double *ph = c->phi + p * N, *dph = c->dphi + p * N;

            /* sin(n th), cos(n th) by the recurrence of Chebyshev. */
            for (size_t n = 0; n < N; n++) {
                double sn2, cn2;

                ph[n] = s1;
                dph[n] = (double)(n + 1) * M_PI / L * c1;
                w += wq[2 * n] * s1;
                dw += wq[2 * n + 1] * s1 + v * wq[2 * n] * dph[n];
                sn2 = 2.0 * cs * s1 - s0;
                cn2 = 2.0 * cs * c1 - c0;
                s0 = s1;
                s1 = sn2;
                c0 = c1;
                c1 = cn2;
            }
            r -= w;
            dr -= dw;
        }
        c->u[p] = r;
        c->du[p] = dr;
    }
    for (size_t p = 0; p < m; p++) {
        double f = 0.0;

        for (size_t k = 0; k < K; k++)
            f -= creal(dd->gv[k * m + p] * (y[2 * k] + I * y[2 * k + 1]));
        for (size_t q = 0; q < m; q++)
            f += s->md->kint[p * m + q] * c->u[q] +
                 dd->cint[p * m + q] * c->du[q];
        c->F[p] = s->md->static_forces[p] + f;
    }
    for (size_t k = 0; k < K; k++) {
        double complex x = dd->lambda[k] * (y[2 * k] + I * y[2 * k + 1]);

        for (size_t q = 0; q < m; q++)
            x += dd->wk[k * m + q] * c->u[q] + dd->wc[k * m + q] * c->du[q];
        dy[2 * k] = creal(x);
        dy[2 * k + 1] = cimag(x);
    }
    for (size_t n = 0; n < N; n++) {
        double w = s->w[n], g = 0.0;

        for (size_t p = 0; p < m; p++)
            if (c->on[p])
                g += c->F[p] * c->phi[p * N + n];
        dy[2 * K + 2 * n] = wq[2 * n + 1];
        dy[2 * K + 2 * n + 1] = -2.0 * zb * w * wq[2 * n + 1] -
                                w * w * wq[2 * n] + 2.0 / s->muL * g;
    }
    return GSL_SUCCESS;
}

static void cpl_free(struct cpl *c)
{
    free(c->on);
    free(c->first);
    free(c->last);
    free(c->phi);
    free(c->dphi);
    free(c->u);
    free(c->du);
    free(c->F);
    free(c->y);
    free(c->scale);
}

struct cpl_walk {
    struct cpl *c;
    gsl_odeiv2_driver *d;
};

/* The interval whose middle is mid: which contacts are on the span and
 * which pieces are active. */
static void cpl_interval(struct cpl *c, double mid)
{
    const struct setup *s = c->s;

    for (size_t p = 0; p < s->m; p++) {
        const struct contact_input *ci = &s->ci[p];
        size_t i = 0;

        c->on[p] = on_span(s, p, mid);
        c->first[p] = c->last[p] = 0;
        if (!c->road)
            continue;
        while (i < ci->count && !(ci->p[i].t0 <= mid && mid < ci->p[i].t1))
            i++;
        c->first[p] = i;
        while (i < ci->count && ci->p[i].t0 <= mid && mid < ci->p[i].t1)
            i++;
        c->last[p] = i;
    }
}

static bool cpl_advance(void *ctx, double ta, double tb)
{
    struct cpl_walk *w = ctx;
    struct cpl *c = w->c;
    double t = ta;
    int st;

    cpl_interval(c, 0.5 * (ta + tb));
    if (c->max_steps > 0) {
        if (c->steps >= c->max_steps) {
            c->gsl_status = GSL_EMAXITER;
            return false;
        }
        gsl_odeiv2_driver_set_nmax(w->d, c->max_steps - c->steps);
    }
    st = gsl_odeiv2_driver_apply(w->d, &t, tb, c->y);
    c->steps += w->d->n;
    if (st != GSL_SUCCESS) {
        c->gsl_status = st;
        return false;
    }
    /* The next interval's right-hand side may jump: start afresh. */
    gsl_odeiv2_driver_reset(w->d);
    return true;
}

static void cpl_sample(void *ctx, size_t i, double t)
{
    struct cpl *c = ((struct cpl_walk *)ctx)->c;
    const struct setup *s = c->s;
    double y = 0.0;

    for (size_t n = 0; n < s->N; n += 2)
        y += ((n / 2) % 2 == 0 ? 1.0 : -1.0) * c->y[2 * s->K + 2 * n];
    if (c->out != NULL)
        c->out[i] = y;
    if (y > c->peak) {
        c->peak = y;
        c->peak_t = t;
    }
}

static pthread_once_t gsl_once = PTHREAD_ONCE_INIT;

/* GSL's default handler aborts the process: errors are return codes. */
static void gsl_quiet(void)
{
    gsl_set_error_handler_off();
}

/* The coupled crossing; PH_OK, PH_E_NOMEM or PH_E_LIMIT (in pb). */
static ph_status coupled(const struct setup *s, bool road, size_t N,
                         size_t max_steps, double *out, double *peak,
                         double *peak_t, size_t *steps, struct ph_problem *pb)
{
    struct cpl c = {0};
    struct cpl_walk w = {&c, NULL};
    size_t K = s->K, m = s->m, Nb = s->N;
    gsl_odeiv2_system sys;
    double fs = 0.0, Q, U = 0.0, wmax;
    bool ok;

    pthread_once(&gsl_once, gsl_quiet);
    c.steps = *steps; /* the budget counts both crossings */
    c.s = s;
    c.road = road;
    c.dim = 2 * K + 2 * Nb;
    c.max_steps = max_steps;
    c.out = out;
    c.peak = -INFINITY;
    c.on = calloc(m, sizeof(bool));
    c.first = calloc(m, sizeof(size_t));
    c.last = calloc(m, sizeof(size_t));
    c.phi = calloc(m * Nb, sizeof(double));
    c.dphi = calloc(m * Nb, sizeof(double));
    c.u = calloc(m, sizeof(double));
    c.du = calloc(m, sizeof(double));
    c.F = calloc(m, sizeof(double));
    c.y = calloc(c.dim, sizeof(double));
    c.scale = calloc(c.dim, sizeof(double));
    ok = c.on && c.first && c.last && c.phi && c.dphi && c.u && c.du && c.F &&
         c.y && c.scale;
    if (!ok) {
        cpl_free(&c);
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    }
    /* The absolute tolerance on each component's scale: the first mode's
     * static deflection under all the static loads for the deck (and its
     * rate), the road's or the deck's amplitude through each vehicle
     * mode. */
    for (size_t p = 0; p < m; p++)
        fs += fabs(s->md->static_forces[p]);
    Q = 2.0 * fs / (s->muL * s->w[0] * s->w[0]);
    for (size_t p = 0; road && p < m; p++)
        for (size_t i = 0; i < s->ci[p].count; i++) {
            const struct piece *pc = &s->ci[p].p[i];

            U = fmax(U, pc->kind == PIECE_LINEAR
                            ? fmax(fabs(pc->u0),
                                   fabs(pc->u0 + pc->g * (pc->t1 - pc->t0)))
                            : fabs(pc->c0) + cabs(pc->A));
        }
    U = fmax(U, Q);
    wmax = fastest(s->md, s->b);
    for (size_t k = 0; k < K; k++) {
        double g = 0.0, a = fmax(cabs(s->dd->lambda[k]), 1e-3 * wmax);

        for (size_t q = 0; q < m; q++)
            g += cabs(s->dd->wk[k * m + q]) + cabs(s->dd->wc[k * m + q]) * a;
        c.scale[2 * k] = c.scale[2 * k + 1] = fmax(U * g / a, 1e-300);
    }
    for (size_t n = 0; n < Nb; n++) {
        c.scale[2 * K + 2 * n] = Q;
        c.scale[2 * K + 2 * n + 1] = Q * s->w[0];
    }
    sys = (gsl_odeiv2_system){cpl_rhs, NULL, c.dim, &c};
    w.d = gsl_odeiv2_driver_alloc_scaled_new(
        &sys, gsl_odeiv2_step_rk8pd, fmin(1.0 / s->b->sample_rate, 0.1 / wmax),
        PH_BRIDGE_RTOL, PH_BRIDGE_RTOL, 1.0, 0.0, c.scale);
    if (w.d == NULL) {
        cpl_free(&c);
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    }
    gsl_odeiv2_driver_set_hmin(w.d, 0.0);
    ok = walk(s, N, cpl_advance, cpl_sample, &w);
    gsl_odeiv2_driver_free(w.d);
    *peak = c.peak;
    *peak_t = c.peak_t;
    *steps = c.steps;
    cpl_free(&c);
    if (ok)
        return PH_OK;
    if (c.gsl_status == GSL_EMAXITER)
        return error_fail(pb, PH_E_LIMIT, NULL,
                          "the coupled integration needs more than %zu "
                          "steps, the most --max-work allows: fewer modes, "
                          "a shorter crossing or interaction \"uncoupled\"",
                          max_steps);
    return error_fail(pb, PH_E_LIMIT, NULL,
                      "the coupled integration did not reach its tolerance "
                      "(GSL status %d): fewer modes or a lower sample rate",
                      c.gsl_status);
}

/* ---- the answer -----------------------------------------------------------
 */

/* PH_W_BRIDGE_RESONANCE for each bridge mode within band of a vehicle
 * frequency, when the vehicle is heavy enough for interaction to matter. */
static void resonance_warnings(const struct ph_modal *md,
                               const struct ph_bridge *b,
                               struct ph_warnings *ws)
{
    double mass = md->weight / PH_GRAVITY,
           share = mass / (b->mass_per_length * b->span);

    if (!(share > PH_BRIDGE_MASS_SHARE))
        return;
    for (size_t n = 0; n < b->modes; n++) {
        double fn = b->frequency_hz * (double)((n + 1) * (n + 1));
        double best = INFINITY, fv = 0.0;
        size_t count = md->damped != NULL ? md->damped->count : md->n;

        for (size_t j = 0; j < count; j++) {
            double f = md->damped != NULL
                           ? cimag(md->damped->lambda[j]) / (2.0 * M_PI)
                           : md->frequency_hz[j];

            if (f > 0 && fabs(f - fn) <= b->band * fn && fabs(f - fn) < best) {
                best = fabs(f - fn);
                fv = f;
            }
        }
        if (isfinite(best)) {
            struct ph_warning w = {.code = PH_W_BRIDGE_RESONANCE,
                                   .field = PH_FIELD_BRIDGE,
                                   .value = fn};

            warnings_add(ws, &w,
                         "bridge mode %zu (%.4g Hz) lies within the band of "
                         "the vehicle's %.4g Hz harmonic, and the vehicle is "
                         "%.0f %% of the span's mass: the uncoupled answer "
                         "can overstate the response (by 18 to 33 %% at "
                         "resonance); the coupled one holds",
                         n + 1, fn, fv, 100.0 * share);
        }
    }
}

static double increment(double dyn, double st)
{
    return st > 0 ? (dyn - st) / st : 0.0;
}

ph_status bridge_run(const struct ph_modal *md, const struct ph_road *road,
                     const struct ph_bridge *b, double speed,
                     enum ph_interaction which, bool history, size_t max_steps,
                     struct ph_bridge_result *out, struct ph_problem *pb)
{
    struct ph_bridge_result r = {0};
    struct setup rough, smooth;
    size_t N = bridge_samples(b, md->l_max, speed);
    bool ok;
    ph_status st = PH_OK;

    memset(out, 0, sizeof(*out));
    if (N == 0)
        return error_fault(pb, PH_E_LIMIT, PH_FIELD_BRIDGE_SAMPLE_RATE, 0, 0,
                           "the crossing would take more than %d samples",
                           PH_MAX_SAMPLES);
    if (md->static_forces == NULL)
        return error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_GRAVITY_DOFS, 0,
                           0,
                           "a bridge needs the vehicle's static loads: give "
                           "its gravity_dofs");
    r.modes = b->modes;
    r.samples = N;
    r.speed = speed;
    crossing(b, md->l_max, speed, &r.t_start, &r.t_end);
    r.frequencies_hz = malloc(b->modes * sizeof(double));
    r.warnings.cap = md->warnings.count + road->count + 1 + b->modes;
    r.warnings.items = calloc(r.warnings.cap, sizeof(struct ph_warning));
    ok = r.frequencies_hz && r.warnings.items;
    if (ok && history) {
        r.time = malloc(N * sizeof(double));
        r.quasi_static = malloc(N * sizeof(double));
        ok = r.time && r.quasi_static;
    }
    if (!ok) {
        bridge_free(&r);
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    }
    for (size_t n = 0; n < b->modes; n++)
        r.frequencies_hz[n] = b->frequency_hz * (double)((n + 1) * (n + 1));
    if (!setup_init(&rough, md, road, b, speed)) {
        bridge_free(&r);
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    }
    if (!setup_init(&smooth, md, NULL, b, speed)) {
        setup_free(&rough);
        bridge_free(&r);
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    }
    {
        double qs;

        if (history)
            for (size_t i = 0; i < N; i++)
                r.time[i] = r.t_start + (double)i / b->sample_rate;
        if (!quasi_static_all(&rough, N, r.quasi_static, &qs)) {
            setup_free(&rough);
            setup_free(&smooth);
            bridge_free(&r);
            return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
        }
        for (int k = 0; k < 2; k++)
            r.resp[k].static_midspan_deflection = qs;
    }
    for (int k = 0; k < 2 && st == PH_OK; k++) {
        struct ph_bridge_response *x = &r.resp[k];
        double sp, spt;

        if (!(which & (k == 0 ? PH_BRIDGE_UNCOUPLED : PH_BRIDGE_COUPLED)))
            continue;
        r.has[k] = true;
        if (history && (x->midspan = malloc(N * sizeof(double))) == NULL) {
            st = error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
            break;
        }
        if (k == 0) {
            if (!uncoupled(&rough, true, N, x->midspan, &x->midspan_deflection,
                           &x->peak_time) ||
                !uncoupled(&smooth, false, N, NULL, &sp, &spt))
                st = error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
        } else {
            st = coupled(&rough, true, N, max_steps, x->midspan,
                         &x->midspan_deflection, &x->peak_time, &x->steps, pb);
            if (st == PH_OK)
                st = coupled(&smooth, false, N, max_steps, NULL, &sp, &spt,
                             &x->steps, pb);
        }
        if (st != PH_OK)
            break;
        x->smooth_midspan_deflection = sp;
        x->dynamic_increment =
            increment(x->midspan_deflection, x->static_midspan_deflection);
        x->smooth_dynamic_increment =
            increment(sp, x->static_midspan_deflection);
    }
    setup_free(&rough);
    setup_free(&smooth);
    if (st != PH_OK) {
        bridge_free(&r);
        return st;
    }
    warnings_common(md, road, speed, &r.warnings);
    resonance_warnings(md, b, &r.warnings);
    *out = r;
    return PH_OK;
}

ph_status bridge_increment(const struct ph_modal *md,
                           const struct ph_road *road,
                           const struct ph_bridge *b, double speed,
                           enum ph_interaction which, size_t max_steps,
                           double di[2], size_t *steps, struct ph_problem *pb)
{
    struct setup rough;
    size_t N = bridge_samples(b, md->l_max, speed), used = 0;
    double qs = -INFINITY;
    ph_status st = PH_OK;

    di[0] = di[1] = NAN;
    if (N == 0)
        return error_fault(pb, PH_E_LIMIT, PH_FIELD_BRIDGE_SAMPLE_RATE, 0, 0,
                           "the crossing would take more than %d samples",
                           PH_MAX_SAMPLES);
    if (md->static_forces == NULL)
        return error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_GRAVITY_DOFS, 0,
                           0,
                           "a bridge needs the vehicle's static loads: give "
                           "its gravity_dofs");
    if (!setup_init(&rough, md, road, b, speed))
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    if (!quasi_static_all(&rough, N, NULL, &qs)) {
        setup_free(&rough);
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    }
    if (which & PH_BRIDGE_UNCOUPLED) {
        double peak, t;

        if (uncoupled(&rough, true, N, NULL, &peak, &t))
            di[0] = increment(peak, qs);
        else
            st = error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    }
    if (st == PH_OK && (which & PH_BRIDGE_COUPLED)) {
        double peak, t;

        st = coupled(&rough, true, N, max_steps, NULL, &peak, &t, &used, pb);
        if (st == PH_OK)
            di[1] = increment(peak, qs);
    }
    if (steps != NULL)
        *steps = used;
    setup_free(&rough);
    return st;
}

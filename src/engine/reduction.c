/*
 * reduction: the equivalent oscillators of a vehicle and the groups of them
 * a bridge of frequency f_b needs (reduction.h; docs/model.md section 8;
 * the paper's section 5.3).
 *
 * With q_j = eta_j / a_jp for a vehicle of one contact, eq. (15) reads
 * m~_j a_j^2 q_j'' + k~_j a_j^2 q_j = k~_j a_j^2 r: oscillator j is a mass
 * m~_j a_j^2 on a spring k~_j a_j^2 standing on the road, and its contact
 * force is k~_j a_j^2 (q_j - r).  For a statically determinate vehicle
 * sum_j k~_j a_j^2 = K_int (Lemma 1), so the vehicle's contact force
 * K_int (z_c - r) = sum_j a_j k~_j eta_j - K_int r is the sum of theirs:
 * the vehicle is exactly those oscillators in parallel, for any road.
 *
 * The groups, the c_gp and peak_bound are those of coefficients.c: the
 * undamped groups of numerically equal frequencies (coefficients_group at
 * tolerance 0), the damped vehicle's decaying modes (coinciding
 * eigenvalues already one term), so the shares below are shares of the
 * peak_bound the answer reports.
 */
#include "potholed/reduction.h"

#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "potholed/coefficients.h"
#include "potholed/damping.h"

void reduction_equivalents_free(struct ph_equivalents *e)
{
    free(e->first);
    free(e->nmodes);
    free(e->frequency_hz);
    free(e->mass);
    free(e->stiffness);
    memset(e, 0, sizeof(*e));
}

ph_status reduction_equivalents(const struct ph_modal *md,
                                struct ph_equivalents *out)
{
    size_t m = md->m;
    struct ph_grouping g;
    struct ph_equivalents e = {0};

    memset(out, 0, sizeof(*out));
    /* Tolerance 0 is 1e-9 there: the groups of numerically equal
     * frequencies, the same as peak_bound's. */
    if (coefficients_group(md, 0.0, &g) != PH_OK)
        return PH_E_NOMEM;
    e.count = g.count;
    e.m = m;
    e.mass = calloc(g.count * m, sizeof(double));
    e.stiffness = calloc(g.count * m, sizeof(double));
    if (!e.mass || !e.stiffness) {
        coefficients_grouping_free(&g);
        reduction_equivalents_free(&e);
        return PH_E_NOMEM;
    }
    /* The grouping's arrays become ours. */
    e.first = g.first;
    e.nmodes = g.nmodes;
    e.frequency_hz = g.frequency_hz;
    for (size_t h = 0; h < e.count; h++)
        for (size_t j = e.first[h]; j < e.first[h] + e.nmodes[h]; j++)
            for (size_t p = 0; p < m; p++) {
                double a = md->scaling[j * m + p];

                e.mass[h * m + p] += md->modal_mass[j] * a * a;
                e.stiffness[h * m + p] += md->modal_stiffness[j] * a * a;
            }
    *out = e;
    return PH_OK;
}

void reduction_free(struct ph_reduction *r)
{
    free(r->groups_kept);
    free(r->peak_share);
    reduction_equivalents_free(&r->equivalents);
    memset(r, 0, sizeof(*r));
}

/* The undamped group whose frequency is nearest f (by ratio), for a
 * decaying mode of natural frequency f. */
static size_t nearest_group(const struct ph_equivalents *e, double f)
{
    size_t best = 0;
    double bd = INFINITY;

    for (size_t g = 0; g < e->count; g++) {
        double d = f > 0 ? fabs(log(e->frequency_hz[g] / f)) : (double)g;

        if (d < bd) {
            bd = d;
            best = g;
        }
    }
    return best;
}

/*
 * The groups' complex coefficients cg[g * m + p] (G of them) and each
 * group's frequency f[g], first mode first[g] and size nmodes[g]: the
 * undamped groups of e, or md's decaying modes.  c is scratch of n x m.
 */
static void group_coefficients(const struct ph_modal *md,
                               const struct ph_equivalents *e,
                               const struct ph_road *road, double v,
                               double complex *c, double complex *cg)
{
    size_t m = md->m;

    if (md->damped != NULL) {
        damping_coefficients(md, road, v, 0.0, cg, NULL);
        return;
    }
    coefficients_modal(md, road, v, 0.0, c, NULL);
    for (size_t h = 0; h < e->count; h++)
        for (size_t p = 0; p < m; p++) {
            double complex s = 0.0;

            for (size_t j = e->first[h]; j < e->first[h] + e->nmodes[h]; j++)
                s += c[j * m + p];
            cg[h * m + p] = s;
        }
}

ph_status reduction_compute(const struct ph_modal *md,
                            const struct ph_road *road, double v,
                            const struct ph_reduction_query *q,
                            struct ph_reduction *out, struct ph_problem *pb)
{
    const struct ph_damped *dd = md->damped;
    size_t n = md->n, m = md->m, G;
    struct ph_reduction r = {0};
    double complex *c = NULL, *cg = NULL;
    double *share = NULL, *peak = NULL, *square = NULL, largest = 0.0;
    ph_status st = PH_E_NOMEM;

    memset(out, 0, sizeof(*out));
    r.query = *q;
    r.m = m;
    r.damped = dd != NULL;
    if (reduction_equivalents(md, &r.equivalents) != PH_OK)
        goto done;
    G = dd != NULL ? dd->count : r.equivalents.count;
    r.groups = G;
    c = malloc(n * m * sizeof(*c));
    cg = malloc(G * m * sizeof(*cg));
    share = calloc(G, sizeof(double));
    peak = calloc(3 * m, sizeof(double));
    r.groups_kept = malloc(G * sizeof(*r.groups_kept));
    r.peak_share = calloc(2 * m, sizeof(double));
    if (!c || !cg || !share || !peak || !r.groups_kept || !r.peak_share)
        goto done;
    r.mean_square_share = r.peak_share + m;
    square = peak + m;
    group_coefficients(md, &r.equivalents, road, v, c, cg);
    for (size_t g = 0; g < G; g++) {
        for (size_t p = 0; p < m; p++) {
            double a = cabs(cg[g * m + p]);

            share[g] += a;
            peak[p] += a;
            square[p] += a * a;
        }
        largest = fmax(largest, share[g]);
    }
    for (size_t g = 0; g < G; g++) {
        struct ph_kept_group *k = &r.groups_kept[r.kept];
        double f = dd != NULL ? cimag(dd->lambda[g]) / (2.0 * M_PI)
                              : r.equivalents.frequency_hz[g];
        bool band = fabs(f - q->bridge_frequency_hz) <=
                    q->band * q->bridge_frequency_hz;

        if (!band && !(share[g] >= q->threshold * largest))
            continue;
        k->mode = dd != NULL ? g : r.equivalents.first[g];
        k->nmodes = dd != NULL ? 1 : r.equivalents.nmodes[g];
        k->frequency_hz = f;
        k->share = share[g];
        k->band = band;
        k->equivalent = dd != NULL
                            ? nearest_group(&r.equivalents,
                                            cabs(dd->lambda[g]) / (2.0 * M_PI))
                            : g;
        r.kept++;
        for (size_t p = 0; p < m; p++) {
            double a = cabs(cg[g * m + p]);

            peak[2 * m + p] += a;
            r.mean_square_share[p] += a * a;
        }
    }
    for (size_t p = 0; p < m; p++) {
        /* Nothing to lose where no mode reaches the contact. */
        r.peak_share[p] = peak[p] > 0 ? peak[2 * m + p] / peak[p] : 1.0;
        r.mean_square_share[p] =
            square[p] > 0 ? r.mean_square_share[p] / square[p] : 1.0;
    }
    st = PH_OK;
done:
    free(c);
    free(cg);
    free(share);
    free(peak);
    if (st != PH_OK) {
        reduction_free(&r);
        return error_fail(pb, st, NULL, "out of memory");
    }
    *out = r;
    return PH_OK;
}

/*
 * internal: the small helpers several engine files share, inline because
 * most of them sit in inner loops (the curve loops, damping_coefficients).
 * Private to src/engine; nothing outside includes it.
 */
#ifndef POTHOLED_ENGINE_INTERNAL_H
#define POTHOLED_ENGINE_INTERNAL_H

#include <complex.h>
#include <math.h>
#include <stdbool.h>
#include <stddef.h>

#include "engine/trig.h"
#include "potholed/irregularity.h"
#include "potholed/modal.h"
#include "potholed/warning.h"

/* e^{i x}, one sincos (src/engine/trig.h). */
static inline double complex expi(double x)
{
    double sn, cs;

    trig_sincos(x, &sn, &cs);
    return cs + I * sn;
}

/* The road's extent, with the single irregularity's width replaced. */
static inline double road_extent(const struct ph_road *road, double width)
{
    if (width > 0 && road->count == 1)
        return road->items[0].offset + width;
    return road->extent;
}

/* Every one of a[0..count-1] finite (count 0: true). */
static inline bool all_finite(const double *a, size_t count)
{
    for (size_t i = 0; i < count; i++)
        if (!isfinite(a[i]))
            return false;
    return true;
}

/* The largest |a[i]| of a[0..count-1], 0 for none. */
static inline double max_abs(const double *a, size_t count)
{
    double mx = 0.0;

    for (size_t i = 0; i < count; i++)
        if (fabs(a[i]) > mx)
            mx = fabs(a[i]);
    return mx;
}

/*
 * The warnings every answer about md on road at speed starts with, into
 * out: md's own, then the road's (a depth or elevation above 0.3 m, one per
 * irregularity) and the speed's (above 60 m/s).  At most md->warnings.count
 * + road->count + 1 of them (warning.c).
 */
void warnings_common(const struct ph_modal *md, const struct ph_road *road,
                     double speed, struct ph_warnings *out);

/*
 * The passage's sample rate, Hz: 50 per shortest modal period (1 / f_max
 * undamped, 2 pi / max|lambda| damped) and 200 across each irregularity
 * (b_k / v), whichever is more (simulate.c).
 */
double simulate_passage_rate(const struct ph_modal *md,
                             const struct ph_road *road, double speed);

/*
 * The smallest total load (static + dynamic) of each contact over the
 * samples t_i = i / rate, 0 <= t_i <= t_end, into min_total (m), and the
 * first t_i where it is negative into first (m; -1 where it never is).
 * md->static_forces must be known.  False when out of memory.
 */
bool simulate_lift_off(const struct ph_modal *md, const struct ph_road *road,
                       double speed, double t_end, double rate,
                       double *min_total, double *first);

/*
 * What the passage's lift-off check reports (docs/model.md section 5): the
 * same first instants as simulate_lift_off over the same samples, but
 * computed only when a bound does not prove every total load positive
 * (simulate.c says how): first[p] is -1 where no sample is negative, and
 * then min_total[p] is only a lower bound on the smallest total (positive);
 * where a sample is negative both are those of the samples.  False when out
 * of memory.
 */
bool simulate_passage_lift_off(const struct ph_modal *md,
                               const struct ph_road *road, double speed,
                               double t_end, double rate, double *min_total,
                               double *first);

/* ---- a contact's road input, piece by piece (simulate.c) ---------------- */

enum piece_kind { PIECE_LINEAR, PIECE_SINUSOID };

/*
 * One piece of one contact's input u_s on [t0, t1): linear, u = u0 + g (t -
 * t0), or a sinusoid, u = c0 + Re[A e^{i W (t - t0)}].
 */
struct piece {
    double t0, t1;
    enum piece_kind kind;
    double u0, g;     /* linear                       */
    double c0, W;     /* sinusoid                     */
    double complex A; /* sinusoid, at t0              */
};

struct contact_input {
    struct piece *p; /* sorted by t0 */
    size_t count, first;
};

/* Pieces per contact: one per shaped irregularity, segments of profiles. */
size_t pieces_per_contact(const struct ph_road *road);

/* The pieces of the contact at lag l_s / v, sorted by t0, into ci (ci->p
 * owned by the caller: free); false when out of memory. */
bool contact_pieces(const struct ph_road *road, double v, double lag,
                    struct contact_input *ci);

/* u(t) and u'(t) of one piece, t in [t0, t1]. */
void piece_value(const struct piece *pc, double t, double *u, double *du);

/* u_s(t) and u_s'(t+) of a contact: the pieces with t0 <= t < t1, from
 * ci->first on. */
void contact_value(const struct contact_input *ci, double t, double *u,
                   double *du);

/* qsort's order of doubles. */
int double_order(const void *a, const void *b);

#endif

/*
 * reduction: the vehicle as a set of equivalent oscillators, and which of
 * them a bridge needs (docs/model.md section 8; the paper's section 5.3).
 *
 * Oscillator j of the modal decomposition, seen from contact p, is a mass
 * m~_j a_jp^2 on a spring k~_j a_jp^2 standing on the road, of frequency
 * f_j; after the passage its share of the load at p is c_jp.  Where
 * frequencies repeat (relative 1e-9) a single mode's a_jp depends on the
 * basis chosen in the eigenspace, so everything here works on the groups
 * g of numerically equal frequencies: the sums of m~_j a_jp^2 and
 * k~_j a_jp^2 over a group's modes, and c_gp = sum_{j in g} c_jp, are
 * invariant.
 *
 * A damped vehicle keeps its undamped decomposition, so its equivalent
 * oscillators are the undamped ones; its reduction works on the decaying
 * modes (c_gp = d_kp, the amplitudes peak_bound sums) and names, for each
 * kept decaying mode, the undamped group nearest to its natural frequency
 * |lambda_k| / (2 pi).
 */
#ifndef POTHOLED_REDUCTION_H
#define POTHOLED_REDUCTION_H

#include <stdbool.h>
#include <stddef.h>

#include "potholed/decomposition.h"
#include "potholed/error.h"
#include "potholed/irregularity.h"

#define PH_DEFAULT_REDUCTION_BAND      0.1
#define PH_DEFAULT_REDUCTION_THRESHOLD 0.05
/* The largest bridge frequency accepted, Hz. */
#define PH_MAX_BRIDGE_FREQUENCY 1e6

/* What a request asks of a reduction ("reduction" in docs/api.md). */
struct ph_reduction_query {
    bool want;
    double bridge_frequency_hz; /* f_b > 0                                */
    double band;                /* [0, 1): keep abs(f_g - f_b) <= band f_b */
    double threshold; /* [0, 1]: keep sum_p abs(c_gp) >= threshold x max */
};

/*
 * The equivalent oscillators of every group of numerically equal undamped
 * frequencies: group g holds modes first[g] .. first[g] + nmodes[g] - 1,
 * of frequency frequency_hz[g] (their mean), and mass[g * m + p] =
 * sum_{j in g} m~_j a_jp^2, stiffness[g * m + p] = sum_{j in g} k~_j a_jp^2.
 */
struct ph_equivalents {
    size_t count, m;
    size_t *first, *nmodes;
    double *frequency_hz;
    double *mass, *stiffness;
};

/*
 * Fills *out (owned by the caller: reduction_equivalents_free) with the
 * equivalent oscillators of md (borrowed, not changed; a damped vehicle's
 * undamped ones).  Returns PH_OK or PH_E_NOMEM (then *out is zeroed).
 */
ph_status reduction_equivalents(const struct ph_modal *md,
                                struct ph_equivalents *out);
/* Frees the arrays of *e and zeroes it; safe on a zeroed struct. */
void reduction_equivalents_free(struct ph_equivalents *e);

/*
 * One kept group.  mode is the index of its first mode in the answer's
 * numbering (the decomposition's modes, or for a damped vehicle its
 * decaying modes, from 0 as every JSON array); nmodes its modes (1 for a
 * decaying mode); frequency_hz its frequency (undamped, or the damped
 * frequency Im(lambda) / (2 pi)); share sum_p abs(c_gp); band whether
 * it lies in the bridge's band; equivalent the index of its equivalent
 * oscillator in equivalents (the group itself when undamped).
 */
struct ph_kept_group {
    size_t mode, nmodes;
    double frequency_hz;
    double share;
    bool band;
    size_t equivalent;
};

struct ph_reduction {
    struct ph_reduction_query query; /* the request's (copy)           */
    size_t m;
    bool damped;   /* the groups are decaying modes        */
    size_t groups; /* all groups                           */
    size_t kept;   /* kept groups, in ascending frequency  */
    struct ph_kept_group *groups_kept; /* kept                            */
    struct ph_equivalents equivalents; /* every group's, undamped         */
    double *peak_share;                /* m                               */
    double *mean_square_share;         /* m                               */
};

/*
 * The reduction of md for a bridge of q (validated: f_b > 0, 0 <= band <
 * 1, 0 <= threshold <= 1) after road at speed v: the groups with
 * abs(f_g - f_b) <= band f_b and those whose sum_p abs(c_gp) reaches
 * threshold x the largest, and per contact the part of peak_bound and of
 * the mean square the kept groups carry (1 where peak_bound is 0: nothing
 * is lost).  Returns PH_OK with *out filled (owned by the caller:
 * reduction_free), or PH_E_NOMEM with *out zeroed and the fault in *pb.
 * md, road and q are borrowed.
 */
ph_status reduction_compute(const struct ph_modal *md,
                            const struct ph_road *road, double v,
                            const struct ph_reduction_query *q,
                            struct ph_reduction *out, struct ph_problem *pb);

/* Frees everything *r owns and zeroes it; safe on a zeroed struct. */
void reduction_free(struct ph_reduction *r);

#endif

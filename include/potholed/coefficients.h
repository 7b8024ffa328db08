/*
 * coefficients: the Fourier coefficients of the contact forces after the
 * passage (docs/model.md section 4; the paper's section 3, Theorems 1 and 2),
 * their grouping into harmonics, alpha (eq. 33), Phi (eqs. 20, 23, 31),
 * the bounds, the warnings of section 5 and the curves of Figs. 6 to 11.
 *
 * Everything here reads a struct ph_modal and a struct ph_road and writes a
 * struct ph_result, which owns its arrays (coefficients_free).
 */
#ifndef POTHOLED_COEFFICIENTS_H
#define POTHOLED_COEFFICIENTS_H

#include <complex.h>
#include <stdbool.h>
#include <stddef.h>

#include "potholed/error.h"
#include "potholed/irregularity.h"
#include "potholed/modal.h"
#include "potholed/reduction.h"
#include "potholed/warning.h"

#define PH_DEFAULT_TOLERANCE 0.01
/* Speeds accepted, m/s, and the longest b/v of a curve, s. */
#define PH_MIN_SPEED    1e-3
#define PH_MAX_SPEED    1e4
#define PH_MAX_B_OVER_V 1e6

/* Evenly spaced, both ends included. */
struct ph_grid {
    double min, max;
    size_t points;
};

struct ph_query {
    double speed;     /* v > 0, m/s                                   */
    double tolerance; /* frequency_tolerance >= 0                     */
    bool want_b_over_v, want_speed;
    struct ph_grid b_over_v, speeds;
};

/* Which modes form each harmonic (Theorem 2, section 3.4.3). */
struct ph_grouping {
    size_t count;         /* harmonics                                   */
    size_t *first;        /* count: index of the harmonic's first mode   */
    size_t *nmodes;       /* count: modes first .. first + nmodes - 1    */
    double *frequency_hz; /* count: mean frequency of its modes          */
};

/*
 * One harmonic.  For a damped vehicle (docs/model.md section 6) it is one
 * decaying mode k of md->damped (first = k, nmodes = 1): frequency_hz the
 * damped frequency Im(lambda) / (2 pi) (0 for a real eigenvalue),
 * decay_rate -Re(lambda), damping_ratio -Re(lambda) / |lambda|, no phi and
 * no alpha, and F_p(t) ~ sum_h C_hp e^{-decay (t - t_free)}
 * cos(2 pi f_h (t - t_free) + phase_hp).
 */
struct ph_harmonic {
    double frequency_hz;
    size_t first, nmodes;
    bool damped;          /* a decaying harmonic                       */
    double decay_rate;    /* 1/s, when damped                          */
    double damping_ratio; /* when damped                               */
    double gamma;         /* f b / v, b the overall extent             */
    double phi;           /* Phi(gamma); valid when has_phi            */
    bool has_phi;         /* one irregularity only, undamped           */
    double *alpha;        /* m, or NULL for several irregularities     */
    double *coefficients; /* m, C_hp                                   */
    /* m, rad: arg(sum_{j in h} c_jp), of the tyre load on the road
     * (compression positive); 0 where C_hp is below 1e-12 of the largest C
     * of contact p (rounding noise has no angle). */
    double *phase;
    double *envelope; /* m, sum of abs(c_jp)                       */
};

struct ph_curves {
    size_t nbv, nspeed;
    double *b_over_v;   /* nbv, s                                       */
    double *phi;        /* H x nbv: phi[h * nbv + k]                    */
    double *coef_bv;    /* H x m x nbv: [(h * m + p) * nbv + k]         */
    double *speed;      /* nspeed, m/s                                  */
    double *alpha;      /* H x m x nspeed, or NULL for several irregs.  */
                        /* phi and alpha are NULL for a damped vehicle  */
    double *coef_speed; /* H x m x nspeed                               */
};

struct ph_result {
    size_t m, nharm;
    bool damped; /* the harmonics are decaying ones (md->damped)    */
    double speed;
    double reference_time;         /* t_free = (b + l_max) / v         */
    struct ph_harmonic *harmonics; /* nharm                            */
    /* m: sum over the groups g of numerically equal frequencies (relative
     * 1e-9, whatever the tolerance) of abs(c_gp) (docs/model.md section
     * 4); for a damped vehicle the sum of the decaying amplitudes. */
    double *peak_bound;
    double *rms; /* m, sqrt(sum_g abs(c_gp)^2 / 2)                    */
    /* The decomposition's, the road's and the speed's plausibility
     * warnings, then lift-off after and during the passage (section 5). */
    struct ph_warnings warnings;
    bool has_b_over_v, has_speed;
    struct ph_curves curves;
    /* The reduction for a bridge (reduction.h), when the request asked for
     * one (has_reduction); engine_compute fills it, coefficients_free
     * releases it. */
    bool has_reduction;
    struct ph_reduction reduction;
    void *block; /* the one allocation behind harmonics, peak_bound, rms,
                    warnings and the harmonics' arrays */
};

/*
 * Groups the modes of md: a mode joins the current harmonic when its
 * frequency is within tolerance x the frequency of the harmonic's first
 * mode, the tolerance never below 1e-9 (so that numerically equal
 * frequencies, a repeated eigenvalue, are one harmonic even at 0).
 * Returns PH_OK or PH_E_NOMEM (then *out is zeroed).
 */
ph_status coefficients_group(const struct ph_modal *md, double tolerance,
                             struct ph_grouping *out);
/* Frees the arrays of *g and zeroes it; safe on a zeroed struct. */
void coefficients_grouping_free(struct ph_grouping *g);

/*
 * The hot kernel: the complex coefficients c[j * m + p] of every mode j and
 * contact p at t_free, for speed v and, when width > 0 and the road has one
 * irregularity, that irregularity's width replaced by width, into c (the
 * caller's, n x m).  No allocation, cannot fail; md and road are borrowed.
 * Writes *t_free when it is not NULL.
 */
void coefficients_modal(const struct ph_modal *md, const struct ph_road *road,
                        double v, double width, double complex *c,
                        double *t_free);

/* C[h * m + p] = abs(sum over the modes of harmonic h of c[j * m + p]), into
 * the caller's C (count x m).  No allocation, cannot fail. */
void coefficients_amplitudes(const struct ph_grouping *g, size_t m,
                             const double complex *c, double *C);

/*
 * An estimate of the work a query's coefficients and curves cost, in
 * complex exponentials, for a vehicle of n modes and m contacts, so that a
 * caller can refuse a request before doing it.  The passage's lift-off
 * check is a time history (simulate_cost), which engine_check_cost adds.
 * Pure: no allocation, no failure.
 */
double coefficients_cost(size_t n, size_t m, const struct ph_road *road,
                         const struct ph_query *q);

/*
 * Computes everything for one query.  Returns PH_OK and fills *out (owned by
 * the caller: coefficients_free), PH_E_INVALID (at PH_FIELD_CURVES_B_OVER_V)
 * when b/v curves are asked for several irregularities, or PH_E_NOMEM; on
 * failure *out is zeroed.  md, road and q are borrowed and not changed.  For a
 * damped vehicle (md->damped) the harmonics are its decaying modes, one each
 * (frequency_tolerance does not group them), from damping_coefficients.
 * When md's static loads are known it also evaluates the passage, 0 <= t
 * <= t_free, with simulate's exact history on samples at least 50 per
 * shortest modal period and 200 across each irregularity, for the
 * lift-off warnings (docs/model.md section 5); only at q's point, never
 * along the curves.
 */
ph_status coefficients_compute(const struct ph_modal *md,
                               const struct ph_road *road,
                               const struct ph_query *q, struct ph_result *out,
                               struct ph_problem *pb);

/* Frees everything *r owns and zeroes it; safe on a zeroed struct. */
void coefficients_free(struct ph_result *r);

/* The k-th of the grid's points (max for the last, and for a grid of one
 * point).  Pure. */
double coefficients_grid_point(const struct ph_grid *g, size_t k);

#endif

/*
 * bridge: the midspan deflection of a simply supported span crossed by the
 * vehicle after (or over) an irregularity, and its dynamic increment
 * (POST /bridges, `potholed bridge`; docs/bridges.md and MATH.md section 8).
 *
 * The span is an Euler-Bernoulli beam in N modes phi_n = sin(n pi xi / L),
 * w_n = n^2 w_1, modal damping zeta_b.  Contact p, at xi_p(t) = v t - l_p -
 * x_0, loads it while 0 <= xi_p <= L with its total tyre load P_p = F_static,p
 * + F_p(t).  Time runs from t_start = min(0, x_0 / v) to t_end = (x_0 + L +
 * l_max) / v + after, sampled at t_i = t_start + i / fs.
 *
 * - Uncoupled: F_p is the vehicle's dynamic load on the rigid road (the
 *   decaying modes of damping.h, as simulate.h).  On every interval between
 *   events (a contact entering or leaving the span, an irregularity or a
 *   profile knot, a sample) each bridge mode's forcing is a sum of terms
 *   (polynomial) x e^{s t}, and the response is exact: divided differences
 *   of the exponential at the exponents of the bridge mode, the vehicle
 *   mode, the modulation sin(n pi xi_p / L) and the road's input, each the
 *   corner of the exponential of a small bidiagonal matrix (stable at and
 *   near every coincidence).  No time step.
 * - Coupled: the road under a contact on the span is r - w(xi_p, t); the
 *   vehicle's decaying modes and the bridge modes are integrated together
 *   by GSL's gsl_odeiv2 Runge-Kutta Prince-Dormand 8(9) (rk8pd), adaptive,
 *   relative tolerance PH_BRIDGE_RTOL, piece by piece between the events
 *   and onto every sample.
 *
 * Deflections are positive downward; the quasi-static deflection is that of
 * the static loads alone at their positions, delta_static its largest
 * sample, and DI = (delta_dyn - delta_static) / delta_static.
 */
#ifndef POTHOLED_BRIDGE_H
#define POTHOLED_BRIDGE_H

#include <stdbool.h>
#include <stddef.h>

#include "potholed/decomposition.h"
#include "potholed/error.h"
#include "potholed/irregularity.h"
#include "potholed/warning.h"

#define PH_BRIDGE_MAX_MODES           50
#define PH_BRIDGE_DEFAULT_MODES       5
#define PH_BRIDGE_DEFAULT_DAMPING     0.02
#define PH_BRIDGE_DEFAULT_SAMPLE_RATE 2000.0
#define PH_BRIDGE_DEFAULT_BAND        0.1
/* The coupled integration's relative (and, on the state's scale, absolute)
 * tolerance. */
#define PH_BRIDGE_RTOL 1e-11
/* A resonance warning needs the vehicle above this share of mu L. */
#define PH_BRIDGE_MASS_SHARE 0.05

enum ph_interaction {
    PH_BRIDGE_UNCOUPLED = 1,
    PH_BRIDGE_COUPLED = 2,
    PH_BRIDGE_BOTH = 3
};

struct ph_bridge {
    double span;            /* L, m, > 0                                   */
    double mass_per_length; /* mu, kg/m, > 0                               */
    /* Exactly one is given (> 0), the other 0; bridge_validate fills it. */
    double frequency_hz;      /* f_1, Hz                                     */
    double flexural_rigidity; /* EI, N m^2                                   */
    double damping_ratio;     /* zeta_b, 0 <= zeta_b < 1                     */
    size_t modes;             /* N, 1..PH_BRIDGE_MAX_MODES                   */
    double start;             /* x_0, m: the first support's road position   */
    double after;             /* s >= 0 past the last contact's leaving      */
    double sample_rate;       /* fs, Hz > 0                                  */
    double band;              /* relative band of a resonance, 0 <= band < 1 */
};

/* One interaction's answer. */
struct ph_bridge_response {
    double midspan_deflection;        /* delta_dyn, m                      */
    double static_midspan_deflection; /* delta_static, m                   */
    double dynamic_increment;         /* DI                                */
    double peak_time;                 /* s: the first sample of delta_dyn  */
    double smooth_midspan_deflection; /* the same crossing, r = 0          */
    double smooth_dynamic_increment;
    double *midspan; /* samples, m, when history was asked; else NULL   */
    size_t steps;    /* coupled: the integrator's steps (both crossings) */
};

struct ph_bridge_result {
    size_t modes, samples;
    double speed;
    double t_start, t_end;
    double *frequencies_hz; /* modes: n^2 f_1                             */
    /* When history was asked, else NULL: the sample times and the
     * quasi-static midspan deflection of the static loads. */
    double *time;
    double *quasi_static;
    bool has[2]; /* [0] uncoupled, [1] coupled: computed                */
    struct ph_bridge_response resp[2];
    /* The decomposition's, the road's and the speed's warnings, then one
     * PH_W_BRIDGE_RESONANCE per bridge mode within band of a vehicle
     * frequency when the vehicle's mass is above PH_BRIDGE_MASS_SHARE of
     * mu L.  Owned, freed by bridge_free. */
    struct ph_warnings warnings;
};

/*
 * Checks a bridge as decoded and completes it: span and mass positive and
 * finite, exactly one of frequency_hz and flexural_rigidity positive (the
 * other is filled, w_1 = (pi / L)^2 sqrt(EI / mu)), damping_ratio in
 * [0, 1), modes in 1..PH_BRIDGE_MAX_MODES, start finite, after >= 0,
 * sample_rate > 0, band in [0, 1).  Returns PH_OK or PH_E_INVALID with the
 * fault as a PH_FIELD_BRIDGE_* field.  *b is left as it was on failure.
 */
ph_status bridge_validate(struct ph_bridge *b, struct ph_problem *pb);

/* The samples of a crossing at speed v (0 when not finite or too many). */
size_t bridge_samples(const struct ph_bridge *b, double l_max, double speed);

/*
 * An estimate of the work, in the units of --max-work, of bridge_run with
 * these arguments.  The coupled part counts the integrator's steps as the
 * largest of the samples and a fixed number per shortest period (vehicle
 * or bridge) over the crossing, each step 13 evaluations of the right-hand
 * side, each (modes + N) x (m + N).  Pure.
 */
double bridge_cost(const struct ph_modal *md, const struct ph_road *road,
                   const struct ph_bridge *b, double speed,
                   enum ph_interaction which);

/* bridge_cost of bridge_increment: one crossing, no smooth road. */
double bridge_increment_cost(const struct ph_modal *md,
                             const struct ph_road *road,
                             const struct ph_bridge *b, double speed,
                             enum ph_interaction which);

/* The work of one step of the coupled integration, in the units of
 * --max-work: a caller's budget of steps is its work over this. */
double bridge_step_cost(const struct ph_modal *md, const struct ph_bridge *b);

/*
 * Computes the crossing at speed (> 0) for the interactions in `which`,
 * the histories when `history`.  md must have static loads (the caller
 * refuses a vehicle without: 422).  Returns PH_OK and fills *out (owned:
 * bridge_free), PH_E_NOMEM, or PH_E_LIMIT when the coupled integration
 * would take more than max_steps steps over both its crossings (the
 * irregular and the smooth road; 0: no limit) or fails.  md, road
 * and b are borrowed.
 */
ph_status bridge_run(const struct ph_modal *md, const struct ph_road *road,
                     const struct ph_bridge *b, double speed,
                     enum ph_interaction which, bool history, size_t max_steps,
                     struct ph_bridge_result *out, struct ph_problem *pb);

/*
 * The dynamic increments alone, for a curve's point: di[0] uncoupled and
 * di[1] coupled, NaN where not in `which`; no smooth road, no history, no
 * warnings.  *steps (when not NULL) gets the coupled integration's steps.
 * Returns as bridge_run.
 */
ph_status bridge_increment(const struct ph_modal *md,
                           const struct ph_road *road,
                           const struct ph_bridge *b, double speed,
                           enum ph_interaction which, size_t max_steps,
                           double di[2], size_t *steps, struct ph_problem *pb);

/* Frees the arrays of *r and zeroes it; safe on a zeroed struct. */
void bridge_free(struct ph_bridge_result *r);

#endif

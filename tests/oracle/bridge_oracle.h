/*
 * bridge_oracle: the independent time-domain reference for a vehicle
 * crossing a simply supported span (MATH.md section 8), the one the bridge
 * tests and the benchmark trust.
 *
 * It integrates, in the vehicle's physical co-ordinates z (z = 0 is static
 * equilibrium on the flat road) and the beam's modal co-ordinates q_n,
 *
 *     M z'' + C z' + K z = S_v^T (K_int u + C_int u'),
 *     q_n'' + 2 zeta_b w_n q_n' + w_n^2 q_n
 *         = (2 / (mu L)) sum_{p on the span} P_p(t) sin(n pi xi_p / L),
 *
 * with xi_p = v t - l_p - x_0, w_n = n^2 w_1, the total tyre load
 * (compression positive, MATH.md section 1)
 *
 *     P = F_static + K_int (u - S_v z) + C_int (u' - S_v z'),
 *     F_static = K_int S_v K^{-1} (g M e),  g = 9.80665,
 *
 * e the caller's 0/1 gravity flags, and the road under contact p
 *
 *     uncoupled: u_p = r(v t - l_p)            (the rigid road),
 *     coupled:   u_p = r(v t - l_p) - w(xi_p, t) on the span, where
 *                u_p' = v r_x - sum_n (q_n' phi_n + v q_n phi_n'(xi_p)).
 *
 * Time runs from t_start = min(0, x_0 / v), vehicle and beam at rest, to
 * t_end = (x_0 + L + l_max) / v + after; the samples are t_i = t_start +
 * i / fs, i = 0 .. floor((t_end - t_start) fs + 1e-9).  Classical RK4 with
 * every event (a contact entering or leaving the span or an irregularity, a
 * profile knot) and every sample on a step boundary, run at the step h and
 * h/2 and combined by Richardson extrapolation (16 y_{h/2} - y_h) / 15.
 *
 * It shares no code with the engine under src/: no modal decomposition of
 * the vehicle, no spectrum, no closed form; the road comes from oracle.c.
 * Matrices are dense, row-major, double.  Link with -llapacke -llapack
 * -lblas -lm.
 */
#ifndef POTHOLED_BRIDGE_ORACLE_H
#define POTHOLED_BRIDGE_ORACLE_H

#include <stddef.h>

#include "oracle.h"

#define ORACLE_GRAVITY 9.80665

struct oracle_bridge {
    double span;            /* L, m                                      */
    double mass_per_length; /* mu, kg/m                                  */
    /* Exactly one > 0: f_1, or EI with w_1 = (pi / L)^2 sqrt(EI / mu).  */
    double frequency_hz;
    double flexural_rigidity;
    double damping_ratio; /* zeta_b, every mode                          */
    size_t modes;         /* N >= 1                                      */
    double start;         /* x_0, m: the first support's road position   */
    double after;         /* s >= 0 past the last contact's leaving      */
    double sample_rate;   /* fs, Hz > 0                                  */
};

enum oracle_interaction { ORACLE_UNCOUPLED, ORACLE_COUPLED };

/* One crossing.  Arrays owned, freed by oracle_bridge_free. */
struct oracle_bridge_result {
    size_t samples;
    double t_start, t_end;
    double *time;              /* t_i                                      */
    double *midspan;           /* w(L/2, t_i), m, positive downward        */
    double *quasi_static;      /* the static loads alone at their places   */
    double midspan_deflection; /* delta_dyn = max_i midspan    */
    double static_midspan_deflection; /* delta_static                 */
    double dynamic_increment;         /* (dyn - static) / static      */
    double peak_time;                 /* first sample of delta_dyn    */
    /* The same crossing with no irregularity (nirr = 0). */
    double *smooth_midspan;
    double smooth_midspan_deflection;
    double smooth_dynamic_increment;
    size_t steps; /* RK4 steps taken, all runs of both crossings      */
};

/*
 * F_static = K_int S_v K^{-1} (g M e) into f (m), with K the supported
 * stiffness of veh and e = gravity[0..n-1] (0/1).  Returns 0, or -1 (bad
 * arguments, K not positive definite) leaving f as it was.
 */
int oracle_static_loads(const struct oracle_vehicle *veh,
                        const unsigned char *gravity, double *f);

/*
 * Integrates the crossing at speed (> 0) over the road irr[0..nirr-1] and
 * over the smooth road, for one interaction.  max_step (s) is the largest
 * RK4 step of the h run; 0 means the default: 1/50 of the shortest of the
 * bridge's highest modal period, 2 pi / sqrt(||M^{-1} K||_inf) and the
 * shortest passage over an irregularity or profile segment (measured on
 * MATH.md's table: within 1e-12 of the peak of a run at a quarter of that
 * step, coupled and uncoupled).
 * Returns 0 and fills *out, or -1 (bad arguments, allocation, more than
 * 2e9 steps) leaving *out zeroed.  veh, gravity, irr and b are borrowed.
 */
int oracle_bridge_run(const struct oracle_vehicle *veh,
                      const unsigned char *gravity,
                      const struct oracle_irregularity *irr, size_t nirr,
                      const struct oracle_bridge *b, double speed,
                      enum oracle_interaction which, double max_step,
                      struct oracle_bridge_result *out);

/* Frees the arrays of *r and zeroes it; safe on a zeroed struct. */
void oracle_bridge_free(struct oracle_bridge_result *r);

#endif

/*
 * simulate: time histories of the dynamic contact forces (POST /simulate,
 * `potholed simulate`), during and after the passage, for damped and
 * undamped vehicles alike, without time-stepping error.
 *
 * The vehicle is taken in its decaying modes (damping.h; an undamped
 * vehicle's are lambda = +- i w_j), each an independent first-order
 * equation q_k' = lambda_k q_k + sum_s (wk_ks u_s + wc_ks u_s'), u_s(t) =
 * r(v t - l_s).  Between consecutive events (sample times, and the times a
 * contact enters or leaves an irregularity or passes a profile knot) every
 * u_s is a linear function (a profile segment) or a constant plus a
 * sinusoid (a cosine pothole or a half sine), and the variation-of-
 * constants integral
 *
 *   q(t_b) = e^{lambda h} q(t_a) + integral_{t_a}^{t_b} e^{lambda (t_b - t)}
 *            (wk u(t) + wc u'(t)) dt,   h = t_b - t_a,
 *
 * has a closed form: h phi1(lambda h) and h^2 phi2(lambda h) for the
 * constant and linear parts, (e^{i W h} - e^{lambda h}) / (i W - lambda)
 * for a sinusoid of circular frequency W (through phi1 near resonance).
 * That is the exact state transition of the linear system for this input,
 * so the only error is rounding (and that of the eigen-decomposition).
 * After the last contact has left the road the forces are evaluated from
 * q at that time, e^{lambda (t - t_end)}: the sum of the harmonics.
 *
 * The force is F_p(t) = (K_int u(t) + C_int u'(t))_p - Re sum_k gv_kp
 * q_k(t), the dynamic tyre load on the road, compression positive: -F_c,
 * F_c = K_int (S_v z - u) + C_int (S_v z' - u') (docs/model.md section 1).
 * Where u' jumps (a profile knot, the ends of a half sine) with tyre damping, F
 * jumps too; a sample at that instant takes the value just after it (u' of the
 * piece that starts there).
 */
#ifndef POTHOLED_SIMULATE_H
#define POTHOLED_SIMULATE_H

#include <stddef.h>

#include "potholed/error.h"
#include "potholed/irregularity.h"
#include "potholed/modal.h"
#include "potholed/warning.h"

/* Numbers in all the forces of one time history (samples x contacts). */
#define PH_MAX_SAMPLES 1000000
/* The longest duration, s, and the largest sample rate, Hz. */
#define PH_MAX_DURATION    1e6
#define PH_MAX_SAMPLE_RATE 1e9

struct ph_sim_query {
    double speed;       /* m/s                                         */
    double duration;    /* s after the leading contact reaches x = 0   */
    double sample_rate; /* Hz: samples at t_i = i / sample_rate        */
    bool total_loads;   /* force holds static + dynamic ("loads": "total") */
};

struct ph_sim_result {
    size_t m, samples;
    double speed;
    double reference_time; /* t_free = (b + l_max) / v                 */
    double *time;          /* samples, s                               */
    /* m x samples: force[p * samples + i], N, the dynamic tyre load
     * (compression positive, docs/model.md section 1), or with
     * total_loads the total: static + dynamic. */
    double *force;
    bool total_loads;   /* what force holds                          */
    double *peak_force; /* m: max_i |F_p(t_i)| of the dynamic load    */
    double *peak_time;  /* m: the first t_i where it is reached       */
    /* m each, or all three NULL when the vehicle's static loads are not
     * known (matrices without gravity_dofs): the static loads, the
     * smallest total load over the samples, and the dynamic load
     * coefficient (the rms of the dynamic load over the samples over the
     * static load; 0 where the static load is not positive). */
    double *static_forces;
    double *min_total_load;
    double *dynamic_load_coefficient;
    /* The decomposition's, the road's and the speed's plausibility
     * warnings, then lift-off (PH_W_LIFT_OFF per contact whose total load
     * is below 0 at a sample: time the first such sample, value the
     * smallest total load).  Items owned, freed by simulate_free. */
    struct ph_warnings warnings;
};

/* The number of samples, floor(duration x rate) + 1 (t = 0 included,
 * rounding of the product forgiven), or 0 when it is not finite. */
size_t simulate_samples(double duration, double sample_rate);

/*
 * An estimate of the work, in the units of --max-work (one complex
 * exponential), of a time history of `samples` samples over road for a
 * vehicle of `modes` decaying modes and m contacts.  Pure: no allocation,
 * no failure.
 */
double simulate_cost(size_t modes, size_t m, const struct ph_road *road,
                     size_t samples);

/*
 * Computes the time history.  Returns PH_OK and fills *out (owned by the
 * caller: simulate_free), or PH_E_NOMEM (then *out is zeroed).  md, road
 * and q are borrowed and not changed.
 */
ph_status simulate_run(const struct ph_modal *md, const struct ph_road *road,
                       const struct ph_sim_query *q, struct ph_sim_result *out,
                       struct ph_problem *pb);

/* Frees the arrays of *r and zeroes it; safe on a zeroed struct. */
void simulate_free(struct ph_sim_result *r);

#endif

/*
 * oracle: the independent time-domain reference the tests trust.
 *
 * It integrates the equation of motion of a linear vehicle on a road
 * irregularity (Pesterev, Bergman & Tan 2003, eq. 5; with damping, section
 * 5.2 and docs/model.md section 6)
 *
 *     M z'' + C z' + K z = S_v^T (K_int S_r r + C_int S_r r'),
 *     (S_r r)(t)_s = r(v t - l_s),  r' its time derivative,
 *
 * from rest at t = 0 (the leading contact reaches x = 0 of the road), by
 * classical RK4 with every break point of the input (each contact entering and
 * leaving each irregularity, each profile knot) on a step boundary, and then
 * fits, by linear least squares, the free vibration of the tyre loads on
 * the road (compression positive, docs/model.md section 1)
 *
 *     F(t) = -F_c(t) = K_int (S_r r - S_v z) + C_int (S_r r' - S_v z')
 *
 * after t_free with the model  F_p(t) = sum_j Re[c_jp e^{i w_j (t - t_free)}]
 * (oracle_fit), or sum_j Re[c_jp e^{lambda_j (t - t_free)}] for a damped
 * vehicle's decaying modes (oracle_fit_decaying).
 *
 * It shares no code with the engine under src/: it evaluates r(x) directly
 * from its definition (never a spectrum) and uses no modal decomposition.
 * The frequencies w_j of the fit basis are the caller's; the fit residual
 * tells whether they are the frequencies of the free vibration.
 *
 * Matrices are dense, row-major, double.
 */
#ifndef POTHOLED_ORACLE_H
#define POTHOLED_ORACLE_H

#include <complex.h>
#include <stddef.h>

enum oracle_shape {
    ORACLE_COSINE,    /* r(x) = -(a/2)(1 - cos(2 pi x / b)) on [0, b]      */
    ORACLE_HALF_SINE, /* r(x) = -a sin(pi x / b) on [0, b]                  */
    ORACLE_PROFILE    /* piecewise linear through (x_k - x_0, r_k)          */
};

struct oracle_irregularity {
    enum oracle_shape shape;
    double depth;    /* a, cosine and half_sine                              */
    double width;    /* b, cosine and half_sine                              */
    double offset;   /* o >= 0: the irregularity occupies [o, o + b]         */
    size_t npoints;  /* profile: number of samples (>= 2)                    */
    const double *x; /* profile: strictly increasing abscissae (borrowed)    */
    const double *r; /* profile: elevations, r[0] = r[npoints-1] = 0         */
};

struct oracle_vehicle {
    size_t n, m;
    const double *M;    /* n x n mass                                        */
    const double *K;    /* n x n supported stiffness Kbar + S_v^T K_int S_v  */
    const double *Sv;   /* m x n sensor                                      */
    const double *Kint; /* m x m contact stiffness                           */
    const double *l;    /* m contact positions behind the leading one        */
    /* Damping, or both NULL for an undamped vehicle: */
    const double *C;    /* n x n supported damping Cbar + S_v^T C_int S_v    */
    const double *Cint; /* m x m contact damping                             */
};

struct oracle_options {
    double window;   /* length of the fitted free vibration, s         */
    double max_step; /* largest RK4 step, s; 0 means the smaller of
                        (shortest 2 pi / omega of the basis) / 1000 and
                        (shortest passage time of one contact over one
                        irregularity, or profile segment) / 1000       */
};

/*
 * Integrates and fits.  omega[0..nfreq-1] (rad/s, distinct) is the fit basis;
 * t_free is where the free vibration is taken to start (it must be at or after
 * the last contact leaving the last irregularity).  On success returns 0 and
 * writes c[j * m + p] (nfreq x m) and, if residual is not NULL, the largest
 * absolute fit residual over all contacts and samples divided by the largest
 * absolute force sampled.  On failure (bad arguments, allocation, a singular
 * fit) returns -1 and leaves c as it was.
 */
int oracle_fit(const struct oracle_vehicle *veh,
               const struct oracle_irregularity *irr, size_t nirr, double speed,
               const double *omega, size_t nfreq, double t_free,
               const struct oracle_options *opt, double complex *c,
               double *residual);

/*
 * oracle_fit for a damped vehicle: the basis is the decaying modes
 * lambda[0..nlam-1] (Im >= 0; distinct), the model F_p(t) = sum_j
 * Re[c_jp e^{lambda_j (t - t_free)}] (c_jp real for a real lambda_j), and the
 * samples are spaced by at most 1/40 of the shortest period and of the
 * shortest decay time of the basis.  The default max_step (0) is 1/1000 of
 * the shortest of those, of the shortest passage, and of 1 / ||M^-1 C||_inf.
 * Returns 0 or -1 as oracle_fit.
 */
int oracle_fit_decaying(const struct oracle_vehicle *veh,
                        const struct oracle_irregularity *irr, size_t nirr,
                        double speed, const double complex *lambda, size_t nlam,
                        double t_free, const struct oracle_options *opt,
                        double complex *c, double *residual);

/*
 * The tyre loads F(t) = -F_c(t) at the sample times t[0..nt-1] (ascending,
 * >= 0), from the same integration; f[k * m + p].  Returns 0, or -1 on
 * failure.  Used by tests that look at the passage itself.
 * max_step = 0 means a default: the shortest-passage rule of oracle_options
 * and 2 pi / omega_max / 1000 with omega_max^2 <= ||M^{-1} K||_inf, and for a
 * damped vehicle 1 / ||M^{-1} C||_inf / 1000.  Where the road's slope jumps
 * (a profile knot, the ends of a half sine) the damper force jumps with it:
 * a sample at that instant takes the value just after it.
 */
int oracle_forces(const struct oracle_vehicle *veh,
                  const struct oracle_irregularity *irr, size_t nirr,
                  double speed, const double *t, size_t nt, double max_step,
                  double *f);

/*
 * The road itself, as the integrators above see it (for tests/oracle's
 * other integrators, such as bridge_oracle.c): r(x) of all irregularities
 * from their definitions, and dr/dx at x of the piece that xref lies on
 * (the piece's formula continued to x; 0 when xref is on none), so that a
 * step that ends on a kink sees one smooth piece.  Pure; irr is borrowed.
 */
double oracle_road(const struct oracle_irregularity *irr, size_t nirr,
                   double x);
double oracle_road_slope(const struct oracle_irregularity *irr, size_t nirr,
                         double x, double xref);
/* 0 when the irregularities are as oracle.h requires, else -1.  Pure. */
int oracle_check_irregularities(const struct oracle_irregularity *irr,
                                size_t nirr);

#endif

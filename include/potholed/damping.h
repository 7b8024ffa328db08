/*
 * damping: the damped vehicle of docs/model.md section 6 (the paper's section
 * 5.2), decomposed into decaying modes, exactly (the state-space
 * eigenproblem, 5.2.2) or approximately (the undamped modes with the
 * off-diagonal modal damping dropped, 5.2.1), and the coefficients of the
 * contact forces after the passage that follow from either.
 *
 * Both methods work in the undamped modal co-ordinates of struct ph_modal:
 * with z = Phi eta (Phi mass-normalised: Phi^T M Phi = I, Phi^T K Phi =
 * Omega^2) and the state y = [Omega eta; eta'],
 *
 *   y' = Q' y + [0; B_K u + B_C u'],   Q' = [[0, Omega], [-Omega, -D]],
 *   D = Phi^T C Phi,  B_K = Phi^T S_v^T K_int,  B_C = Phi^T S_v^T C_int,
 *   F_c = G' y - K_int u - C_int u',   G' = [B_K^T Omega^-1, B_C^T],
 *
 * u_s(t) = r(v t - l_s).  Q' is similar to docs/model.md's Q = [[0, I], [-M^-1
 * K, -M^-1 C]] (x = T y, T = diag(Phi Omega^-1, Phi)), so it has the same
 * eigenvalues and gives the same forces, but it is well scaled: with D = 0
 * it is skew-symmetric, its eigenvectors orthogonal, and the conditioning
 * of its eigenvectors measures only what the damping does.  The exact
 * method diagonalises Q' = V diag(lambda) V^-1 (LAPACK dgeev, then zgetrf
 * and zgetrs for V^-1 applied to the inputs, zgecon for its conditioning);
 * the modal method keeps the diagonal of D, so Q' falls apart into one 2 x 2
 * block per mode, diagonalised in closed form.  Either way the result is a
 * list of decaying modes k, each with
 *
 *   lambda_k (Im >= 0: one entry per conjugate pair, or a real eigenvalue),
 *   gv_kp = mult_k (G' V_k)_p,  wk_ks = (V^-1 [0; B_K])_ks,
 *   wc_ks = (V^-1 [0; B_C])_ks,  mult_k = 2 for a pair, 1 for a real one,
 *
 * and the contact force is F_c,p(t) = Re sum_k gv_kp q_k(t) - (K_int u +
 * C_int u')_p with q_k' = lambda_k q_k + sum_s (wk_ks u_s + wc_ks u_s');
 * every force reported is the tyre's load on the road, F = -F_c.
 *
 * struct ph_damped is declared in decomposition.h: immutable once built,
 * owned by the struct ph_modal it is attached to (md->damped, released by
 * modal_free), so the cache shares it with its undamped part.
 */
#ifndef POTHOLED_DAMPING_H
#define POTHOLED_DAMPING_H

#include <complex.h>
#include <stdbool.h>
#include <stddef.h>

#include "potholed/decomposition.h"
#include "potholed/error.h"
#include "potholed/irregularity.h"
#include "potholed/vehicle.h"

/*
 * The largest condition number of the eigenvectors accepted.  Near
 * critical damping two eigenvalues meet and their eigenvectors become
 * parallel; the force is then a difference of two large decaying terms,
 * which loses about cond^2 x 1e-16 of its relative accuracy, so beyond this
 * the vehicle is refused (PH_E_ILL_CONDITIONED) rather than answered with
 * less than 1e-6.
 */
#define PH_DAMPING_MAX_CONDITION 1e5

/*
 * Decomposes the damped vehicle v (validated, vehicle_is_damped) whose
 * undamped decomposition is md, by v->method.  Returns PH_OK with *out (a
 * new struct the caller owns: damping_free), or PH_E_ILL_CONDITIONED (a
 * mode damped too near critically, see PH_DAMPING_MAX_CONDITION),
 * PH_E_NO_CONVERGENCE (dgeev), PH_E_LIMIT (a value overflows), PH_E_NOMEM,
 * PH_E_INTERNAL; *out is then NULL.  Neither v nor md is changed.
 */
ph_status damping_decompose(const struct ph_vehicle *v,
                            const struct ph_modal *md, struct ph_damped **out,
                            struct ph_problem *pb);

/*
 * The same with the damping matrices given: C (n x n, the assembled Cbar +
 * S_v^T C_int S_v) and cint (m x m); for the undamped limit tests, which
 * need the damped path with C = 0.  md must be of the vehicle v.  Returns,
 * owns and fails as damping_decompose; C and cint are borrowed.
 */
ph_status damping_decompose_with(const struct ph_vehicle *v,
                                 const struct ph_modal *md, const double *C,
                                 const double *cint,
                                 enum ph_damping_method method,
                                 struct ph_damped **out, struct ph_problem *pb);

/*
 * The decaying modes of the undamped vehicle md (lambda = i w_j, wc = 0,
 * cint = 0), so that one time-history code serves both; a new struct, or
 * NULL when out of memory (owned by the caller: damping_free).
 */
struct ph_damped *damping_undamped(const struct ph_modal *md);

/*
 * The hot kernel of a damped vehicle: the complex amplitude d[k * m + p] of
 * every decaying mode k and contact p at t_free, so that after the passage
 * F_p(t) = sum_k Re[d_kp e^{lambda_k (t - t_free)}] (docs/model.md section 6):
 *
 *   d_kp = -gv_kp P(lambda_k) e^{lambda_k t_free}
 *          sum_s e^{-lambda_k l_s / v} (wk_ks + lambda_k wc_ks),
 *
 * evaluated as Y(lambda) / lambda (irregularity_road_laplace_at, referred
 * to the end of the road) times sum_s e^{lambda (l_max - l_s) / v} (...),
 * so that no exponential grows.  width as coefficients_modal.  No
 * allocation, cannot fail (md and road borrowed, d the caller's, count x m);
 * writes *t_free when not NULL.
 */
void damping_coefficients(const struct ph_modal *md, const struct ph_road *road,
                          double v, double width, double complex *d,
                          double *t_free);

/* Cost of damping_decompose for n DOFs, in the units of --max-work (one
 * complex exponential): dgeev of 2n x 2n takes about (2n)^3 of them.
 * Pure. */
double damping_decompose_cost(size_t n, enum ph_damping_method method);

#endif

/*
 * modal: the modal decomposition of MATH.md section 2 (the paper's section
 * 2): K phi = w^2 M phi by LAPACK dsygvd, the normalisation and sign
 * convention, modal masses and stiffnesses, the model scaling matrix A
 * (eq. 7), the Lemma 1 residual and the static contact forces (section 5).
 *
 * A struct ph_modal is immutable once built and owns its arrays, so the
 * cache can share one among threads; modal_free releases it.
 */
#ifndef POTHOLED_MODAL_H
#define POTHOLED_MODAL_H

#include <stdbool.h>
#include <stddef.h>

#include "potholed/error.h"
#include "potholed/vehicle.h"

#define PH_GRAVITY 9.80665 /* m/s^2 */
/* Below this Lemma 1 residual a vehicle is statically determinate. */
#define PH_DETERMINATE_TOL 1e-9

struct ph_damped; /* damping.h */

struct ph_modal {
    size_t n, m;
    double *omega;               /* n circular frequencies, rad/s, ascending  */
    double *frequency_hz;        /* n, omega / (2 pi)                         */
    double *modal_mass;          /* n, phi_j^T M phi_j                        */
    double *modal_stiffness;     /* n, phi_j^T K phi_j                        */
    double *shape;               /* n x n: shape[j * n + i], unit 2-norm      */
    double *scaling;             /* n x m: A[j * m + p] (eq. 7)               */
    double *ak;                  /* n x m: A[j * m + p] * modal_stiffness[j]  */
    double *l;                   /* m contact positions (copy)                */
    double l_max;                /* largest l_s                               */
    double *static_forces;       /* m, or NULL when gravity DOFs are unknown  */
    double lemma_residual;       /* max|A^T K~ A - K_int| / max|K_int|        */
    double lemma_direct;         /* max|K_int S_v K^-1 S_v^T K_int - K_int| / */
                                 /* max|K_int|, by a linear solve with K      */
    bool statically_determinate; /* lemma_residual < PH_DETERMINATE_TOL   */
    double *kint;                /* m x m contact stiffness (copy), for the  */
                                 /* road's direct term in a time history     */
    /* The damped decomposition (damping.h), owned, or NULL for an undamped
     * vehicle: then every result is that of MATH.md section 4. */
    struct ph_damped *damped;
    size_t bytes; /* heap bytes held (the damped part too), for the cache */
};

/*
 * Decomposes a validated vehicle.  Returns PH_OK and fills *out (owned by the
 * caller, release with modal_free).  PH_E_MASS_NOT_SPD when M is not positive
 * definite (dsygvd info > n), PH_E_STIFFNESS_NOT_SPD when K is not (a
 * mechanism, or a vehicle not resting on the ground), PH_E_NO_CONVERGENCE
 * when dsygvd fails to converge (0 < info <= n), PH_E_NOMEM.  On failure
 * *out is left zeroed and nothing is allocated.  The vehicle is not changed.
 */
ph_status modal_decompose(const struct ph_vehicle *v, struct ph_modal *out,
                          struct ph_problem *pb);

/* Frees the arrays of *md (and its damped part) and zeroes it; safe on a
 * zeroed struct. */
void modal_free(struct ph_modal *md);

#endif

/*
 * decomposition: the decomposed vehicle, the one object the engine builds
 * once per vehicle and the cache shares.  struct ph_modal is the undamped
 * decomposition of docs/model.md section 2 (modal.h builds it) and owns its
 * optional damped part, struct ph_damped, the decaying modes of docs/model.md
 * section 6 (damping.h builds it).  Both are immutable once built, so
 * threads share them; modal_free releases the whole object, damped part
 * included.  This header only declares the types and their release, so
 * that modal.h and damping.h each include it and neither the other.
 */
#ifndef POTHOLED_DECOMPOSITION_H
#define POTHOLED_DECOMPOSITION_H

#include <complex.h>
#include <stdbool.h>
#include <stddef.h>

#include "potholed/vehicle.h"
#include "potholed/warning.h"

#define PH_GRAVITY 9.80665 /* m/s^2 */
/* Below this Lemma 1 residual a vehicle is statically determinate. */
#define PH_DETERMINATE_TOL 1e-9

/* The decaying modes of a damped vehicle (damping.h says what each is). */
struct ph_damped {
    enum ph_damping_method method;
    size_t n, m;
    size_t count;              /* decaying modes, <= 2n                     */
    double complex *lambda;    /* count: Im >= 0; by frequency, then decay  */
    double *mult;              /* count: 2 for a conjugate pair, 1 if real  */
    double complex *gv;        /* count x m: mult_k (G' V_k)_p              */
    double complex *wk;        /* count x m: (V^-1 [0; B_K])_ks             */
    double complex *wc;        /* count x m: (V^-1 [0; B_C])_ks             */
    double *cint;              /* m x m contact damping C_int (copy)        */
    double nonproportionality; /* max_{j != k} |D_jk| / sqrt(D_jj D_kk)     */
    double condition;          /* cond_1(V) (estimate), columns unit-norm   */
    size_t bytes;              /* heap bytes held                           */
};

/* The undamped decomposition; it owns every array and its damped part. */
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
    double weight;               /* N, g e^T M e, or 0 when they are unknown  */
    double lemma_residual;       /* max|A^T K~ A - K_int| / max|K_int|        */
    double lemma_direct;         /* max|K_int S_v K^-1 S_v^T K_int - K_int| / */
                                 /* max|K_int|, by a linear solve with K      */
    bool statically_determinate; /* lemma_residual < PH_DETERMINATE_TOL   */
    double *kint;                /* m x m contact stiffness (copy), for the  */
                                 /* road's direct term in a time history     */
    /* The damped decomposition (damping.h), owned: released by
     * modal_free.  NULL for an undamped vehicle: then every result is that
     * of docs/model.md section 4. */
    struct ph_damped *damped;
    /* The vehicle's own warnings, found when it is decomposed, so that a
     * request by vehicle_id gets them too: a natural frequency outside
     * the plausible range (one per such mode), an axle far from its body,
     * a static load within 1e-9 W of 0 (warning.h).  Owned, freed by
     * modal_free, counted in bytes. */
    struct ph_warnings warnings;
    size_t bytes; /* heap bytes held (the damped part too), for the cache */
};

/* Frees the arrays of *md (borrowed) and its damped part, and zeroes it;
 * safe on a zeroed struct.  The only release of a decomposition. */
void modal_free(struct ph_modal *md);

/* Frees dd (owned by the caller: one not yet given to a struct ph_modal,
 * such as damping_undamped's); safe on NULL.  A ph_modal's damped part is
 * released by modal_free, never by this. */
void damping_free(struct ph_damped *dd);

#endif

/*
 * vehicle: the linear vehicle model of MATH.md section 1 in the paper's
 * notation, built from each input model and checked for physical sense.
 *
 * All matrices are dense and row-major: M[i * n + j].  A struct ph_vehicle
 * owns its arrays; vehicle_free releases them.  No function here knows JSON:
 * pointers passed to error_fail name request members because the models'
 * member names are part of the request contract (README).
 */
#ifndef POTHOLED_VEHICLE_H
#define POTHOLED_VEHICLE_H

#include <stdbool.h>
#include <stddef.h>

#include "potholed/error.h"

/*
 * Physical inputs beyond these magnitudes are refused: they are far past any
 * vehicle, and below them no product the engine forms can overflow.
 */
#define PH_MAX_PARAMETER 1e30 /* mass, inertia, stiffness, matrix entry  */
#define PH_MAX_LENGTH    1e6  /* position, width, offset, distance: m    */

struct ph_vehicle {
    size_t n;               /* degrees of freedom                      */
    size_t m;               /* contact points                          */
    double *M;              /* n x n mass, symmetric positive definite */
    double *Kbar;           /* n x n free-free stiffness, symmetric    */
    double *Sv;             /* m x n sensor: z_cont = Sv z             */
    double *Kint;           /* m x m interaction (tyre) stiffness      */
    double *l;              /* m distances behind the leading contact  */
    unsigned char *gravity; /* n 0/1 flags, or NULL when not known     */
};

struct ph_axle {
    double position;             /* x_i from the centre of mass, m, fwd + */
    double unsprung_mass;        /* kg                                   */
    double suspension_stiffness; /* N/m                                  */
    double tire_stiffness;       /* N/m                                  */
};

/* Limits every vehicle must fit, checked before any work. */
struct ph_vehicle_limits {
    size_t max_dofs;
    size_t max_contacts;
};

/*
 * Allocates zeroed arrays for an n-DOF, m-contact vehicle (gravity flags too
 * when with_gravity).  Returns PH_OK, or PH_E_NOMEM leaving *v zeroed.
 */
ph_status vehicle_alloc(struct ph_vehicle *v, size_t n, size_t m,
                        bool with_gravity);

/* Frees the arrays of *v and zeroes it; safe on a zeroed struct. */
void vehicle_free(struct ph_vehicle *v);

/*
 * The built-in models of MATH.md section 1.  Each validates its parameters
 * (every mass and stiffness finite and > 0, positions finite), builds *out
 * (which it owns on success) and returns PH_OK; on failure it records the
 * problem with pointers under "/vehicle" and leaves *out zeroed.
 */
ph_status vehicle_quarter_car(double sprung_mass, double unsprung_mass,
                              double suspension_stiffness,
                              double tire_stiffness, struct ph_vehicle *out,
                              struct ph_problem *pb);
ph_status vehicle_rigid_body(double mass, double pitch_inertia,
                             const struct ph_axle *axles, size_t naxles,
                             const struct ph_vehicle_limits *lim,
                             struct ph_vehicle *out, struct ph_problem *pb);

/*
 * Checks a vehicle given as matrices (model "matrices") or built above:
 * finite entries, M, Kbar and Kint symmetric to 1e-9 of their largest entry,
 * M and Kint positive definite, every l_s in [0, PH_MAX_LENGTH] and the
 * smallest 0 (the leading contact; it need not be the first).  Whether the
 * supported stiffness K is positive definite is decided by modal_decompose,
 * which factors it anyway.  Returns PH_OK or the first failure's code.
 */
ph_status vehicle_validate(const struct ph_vehicle *v, struct ph_problem *pb);

/* K = Kbar + Sv^T Kint Sv (eq. 2) into K (n x n, caller's buffer). */
void vehicle_supported_stiffness(const struct ph_vehicle *v, double *K);

/* Largest l_s. */
double vehicle_max_position(const struct ph_vehicle *v);

#endif

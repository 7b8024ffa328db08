/*
 * vehicle: the linear vehicle model of docs/model.md section 1 in the paper's
 * notation, built from each input model and checked for physical sense.
 *
 * All matrices are dense and row-major: M[i * n + j].  A struct ph_vehicle
 * owns its arrays; vehicle_free releases them.  No function here knows JSON:
 * a fault names the request member at fault as data (error_fault with a
 * PH_FIELD_VEHICLE_* or PH_FIELD_AXLE_* field and the axle or contact
 * index), because the models' member names are part of the request contract
 * (docs/api.md); the JSON layer writes the pointer.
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

/*
 * How a damped vehicle is decomposed (docs/model.md section 6): the state-space
 * eigenproblem (exact) or the undamped modes with the off-diagonal modal
 * damping dropped (modal).  Irrelevant, and not part of the vehicle_id,
 * when the vehicle is undamped.
 */
enum ph_damping_method { PH_DAMPING_EXACT, PH_DAMPING_MODAL };

/* The input models (docs/model.md section 1). */
enum ph_model {
    PH_MODEL_MATRICES,
    PH_MODEL_QUARTER_CAR,
    PH_MODEL_RIGID_BODY,
    PH_MODEL_ARTICULATED
};

struct ph_vehicle {
    size_t n;               /* degrees of freedom                      */
    size_t m;               /* contact points                          */
    double *M;              /* n x n mass, symmetric positive definite */
    double *Kbar;           /* n x n free-free stiffness, symmetric    */
    double *Sv;             /* m x n sensor: z_cont = Sv z             */
    double *Kint;           /* m x m interaction (tyre) stiffness      */
    double *l;              /* m distances behind the leading contact  */
    unsigned char *gravity; /* n 0/1 flags, or NULL when not known     */
    /*
     * Damping, N s/m (docs/model.md section 6): both NULL for an undamped
     * vehicle, both set (n x n and m x m, symmetric) for a damped one.  A
     * builder given only zero damping leaves them NULL, so that such a
     * vehicle is the undamped one in every respect (its id too).
     */
    double *Cbar;                  /* n x n free-free damping            */
    double *Cint;                  /* m x m interaction (tyre) damping   */
    enum ph_damping_method method; /* for a damped vehicle               */
    /*
     * Where it came from, for the faults and warnings that name a member
     * (a vehicle that cannot stand is refused at the member that places
     * its contacts).  Neither is part of the vehicle_id: the same vehicle
     * written as two models is one vehicle.
     */
    enum ph_model model;
    /* The axle farthest from its body's centre of mass and that distance,
     * m (rigid_body and articulated; 0 for the other models), for the
     * plausibility warning. */
    size_t far_axle;
    double far_axle_distance;
};

struct ph_axle {
    double position;             /* x_i from the centre of mass, m, fwd + */
    double unsprung_mass;        /* kg                                   */
    double suspension_stiffness; /* N/m                                  */
    double tire_stiffness;       /* N/m                                  */
};

/* The dampers of one axle, N s/m, >= 0 (0 when not given). */
struct ph_axle_damping {
    double suspension; /* in parallel with the suspension spring */
    double tire;       /* in parallel with the tyre              */
};

/* The body an axle of the articulated model hangs from. */
enum ph_body { PH_BODY_TRACTOR, PH_BODY_TRAILER };

/*
 * The two bodies of the articulated model and their kingpin (docs/model.md
 * section 1): masses in kg, pitch inertias about each body's centre of mass
 * in kg m^2, and the kingpin at x = p_1 (tractor_position) from the
 * tractor's centre of mass and x = p_2 (trailer_position, > 0: ahead of it)
 * from the trailer's, in m, forward positive.
 */
struct ph_articulated {
    double tractor_mass;
    double tractor_pitch_inertia;
    double trailer_mass;
    double trailer_pitch_inertia;
    double kingpin_tractor_position; /* p_1 */
    double kingpin_trailer_position; /* p_2 */
};

/* Limits every vehicle must fit, checked before any work. */
struct ph_vehicle_limits {
    size_t max_dofs;
    size_t max_contacts;
};

/*
 * Allocates zeroed arrays for an n-DOF, m-contact vehicle (gravity flags too
 * when with_gravity), all in one block that v->M points to: they are
 * filled in place, never replaced.  Returns PH_OK, or PH_E_NOMEM (also for
 * n or m above 2^20) leaving *v zeroed.
 */
ph_status vehicle_alloc(struct ph_vehicle *v, size_t n, size_t m,
                        bool with_gravity);

/* Frees the arrays of *v and zeroes it; safe on a zeroed struct. */
void vehicle_free(struct ph_vehicle *v);

/*
 * Allocates zeroed Cbar and Cint for a vehicle of vehicle_alloc.  Returns
 * PH_OK, or PH_E_NOMEM leaving v as it was.
 */
ph_status vehicle_alloc_damping(struct ph_vehicle *v);

/* True when the vehicle has damping (Cbar and Cint set).  Pure. */
bool vehicle_is_damped(const struct ph_vehicle *v);

/*
 * Frees Cbar and Cint (setting them NULL) when every entry of both is zero,
 * so that a vehicle given zero damping is the undamped vehicle.  Cannot
 * fail.
 */
void vehicle_drop_zero_damping(struct ph_vehicle *v);

/*
 * The built-in models of docs/model.md section 1.  Each validates its
 * parameters (every mass and stiffness finite and > 0, positions finite),
 * builds *out (which it owns on success) and returns PH_OK; on failure it
 * records the problem (fields PH_FIELD_VEHICLE_*, PH_FIELD_AXLE_* with the axle
 * index) and leaves *out zeroed.  vehicle_rigid_body refuses more axles than
 * lim allows (PH_E_LIMIT); axles (naxles of them) and lim are borrowed.
 */
ph_status vehicle_quarter_car(double sprung_mass, double unsprung_mass,
                              double suspension_stiffness,
                              double tire_stiffness, struct ph_vehicle *out,
                              struct ph_problem *pb);
/*
 * The quarter car with a suspension damper c_s (Cbar = c_s [[1,-1],[-1,1]])
 * and a tyre damper c_t (Cint = [c_t]), both N s/m, finite and >= 0; zero
 * for both gives the undamped vehicle of vehicle_quarter_car.
 */
ph_status
vehicle_quarter_car_damped(double sprung_mass, double unsprung_mass,
                           double suspension_stiffness, double tire_stiffness,
                           double suspension_damping, double tire_damping,
                           struct ph_vehicle *out, struct ph_problem *pb);
ph_status vehicle_rigid_body(double mass, double pitch_inertia,
                             const struct ph_axle *axles, size_t naxles,
                             const struct ph_vehicle_limits *lim,
                             struct ph_vehicle *out, struct ph_problem *pb);
/*
 * The rigid body with dampers: damping[i] (or NULL: none) for axle i.  The
 * suspension damper acts along the suspension spring (Cbar += c_s u u^T),
 * the tyre damper beside the tyre (Cint = diag(c_t)).
 */
ph_status vehicle_rigid_body_damped(double mass, double pitch_inertia,
                                    const struct ph_axle *axles,
                                    const struct ph_axle_damping *damping,
                                    size_t naxles,
                                    const struct ph_vehicle_limits *lim,
                                    struct ph_vehicle *out,
                                    struct ph_problem *pb);

/*
 * The articulated model: a tractor and a semitrailer joined by a pinned
 * kingpin (no heave of the trailer of its own), DOFs [tractor heave,
 * tractor pitch, trailer pitch, axle_1 .. axle_k].  Axle i hangs from
 * bodies[i] and sits at axles[i].position from that body's centre of mass;
 * damping (NULL: none) as in vehicle_rigid_body_damped.  Refuses, besides
 * what vehicle_rigid_body refuses, a body that is neither (PH_FIELD_AXLE_BODY),
 * a kingpin at or behind the trailer's centre of mass
 * (PH_FIELD_VEHICLE_KINGPIN_TRAILER_POSITION), and no axle on either body
 * (PH_FIELD_VEHICLE_AXLES); more than lim allows is PH_E_LIMIT.  body,
 * axles, bodies, damping and lim are borrowed; *out is owned by the caller on
 * success and left zeroed on failure.
 */
ph_status vehicle_articulated(const struct ph_articulated *body,
                              const struct ph_axle *axles,
                              const enum ph_body *bodies,
                              const struct ph_axle_damping *damping,
                              size_t naxles,
                              const struct ph_vehicle_limits *lim,
                              struct ph_vehicle *out, struct ph_problem *pb);

/*
 * Checks a vehicle given as matrices (model "matrices") or built above:
 * finite entries, M, Kbar and Kint symmetric to 1e-9 of their largest entry,
 * M and Kint positive definite, every l_s in [0, PH_MAX_LENGTH] and the
 * smallest 0 (the leading contact; it need not be the first).  Whether the
 * supported stiffness K is positive definite is decided by modal_decompose,
 * which factors it anyway.  A damped vehicle's Cbar and Cint must be finite
 * and symmetric, and C = Cbar + Sv^T Cint Sv positive semidefinite (dampers
 * dissipate: an eigenvalue of C below -1e-9 of its largest magnitude is
 * refused).  Returns PH_OK or the first failure's code, the fault in *pb at
 * a PH_FIELD_VEHICLE_* field (PH_FIELD_VEHICLE_CONTACT_POSITION with the
 * contact index).  v is borrowed and not changed; nothing is allocated
 * past the call.
 */
ph_status vehicle_validate(const struct ph_vehicle *v, struct ph_problem *pb);

/* K = Kbar + Sv^T Kint Sv (eq. 2) into K (n x n, caller's buffer).  Cannot
 * fail. */
void vehicle_supported_stiffness(const struct ph_vehicle *v, double *K);

/* C = Cbar + Sv^T Cint Sv (docs/model.md section 6) into C (n x n, caller's
 * buffer) for a damped vehicle.  Cannot fail. */
void vehicle_damping(const struct ph_vehicle *v, double *C);

/* Largest l_s.  Pure. */
double vehicle_max_position(const struct ph_vehicle *v);

#endif

/*
 * modal: the modal decomposition of docs/model.md section 2 (the paper's
 * section 2): K phi = w^2 M phi by LAPACK dsygvd, the normalisation and sign
 * convention, modal masses and stiffnesses, the model scaling matrix A
 * (eq. 7), the Lemma 1 residual and the static contact forces (section 5).
 *
 * struct ph_modal itself, and modal_free, are in decomposition.h: it is
 * immutable once built and owns its arrays and its damped part, so the
 * cache can share one among threads; modal_free releases it all.
 */
#ifndef POTHOLED_MODAL_H
#define POTHOLED_MODAL_H

#include <stdbool.h>
#include <stddef.h>

#include "potholed/decomposition.h"
#include "potholed/error.h"
#include "potholed/vehicle.h"

/*
 * Decomposes a validated vehicle.  Returns PH_OK and fills *out (owned by the
 * caller, release with modal_free).  PH_E_MASS_NOT_SPD when M is not positive
 * definite (dsygvd info > n), PH_E_STIFFNESS_NOT_SPD when K is not (a
 * mechanism, or a vehicle not resting on the ground), PH_E_NO_CONVERGENCE
 * when dsygvd fails to converge (0 < info <= n), PH_E_INVALID when the
 * gravity DOFs are not a rigid vertical translation (Kbar e = 0, S_v e = 1
 * to 1e-9: PH_FIELD_VEHICLE_GRAVITY_DOFS) or a static load is below -1e-9
 * W (the vehicle cannot stand: at the axle's position for rigid_body and
 * articulated, the contact position for matrices), PH_E_NOMEM.  On failure
 * *out is left zeroed and nothing is allocated.  The vehicle is not changed.
 */
ph_status modal_decompose(const struct ph_vehicle *v, struct ph_modal *out,
                          struct ph_problem *pb);

#endif

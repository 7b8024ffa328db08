/*
 * vehicle: builds M, Kbar, S_v, K_int and l from the built-in models
 * (docs/model.md section 1) and checks any vehicle for physical sense.  Inputs
 * that are not physical are refused, never repaired.
 */
#include "potholed/vehicle.h"
#include "engine/internal.h"

#include <lapacke.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SYMMETRY_TOL 1e-9

ph_status vehicle_alloc(struct ph_vehicle *v, size_t n, size_t m,
                        bool with_gravity)
{
    size_t nd, bytes;
    double *d;

    memset(v, 0, sizeof(*v));
    /* One allocation (M, Kbar, Sv, Kint, l, then gravity's bytes): a cached
     * request builds its vehicle only to hash it, and six small callocs
     * were a tenth of that. */
    if (n > (1u << 20) || m > (1u << 20)) /* then nd cannot overflow */
        return PH_E_NOMEM;
    nd = 2 * n * n + m * n + m * m + m;
    if (nd > (SIZE_MAX - n) / sizeof(double))
        return PH_E_NOMEM;
    bytes = nd * sizeof(double) + (with_gravity ? n : 0);
    if ((d = calloc(1, bytes > 0 ? bytes : 1)) == NULL)
        return PH_E_NOMEM;
    v->n = n;
    v->m = m;
    v->M = d;
    v->Kbar = v->M + n * n;
    v->Sv = v->Kbar + n * n;
    v->Kint = v->Sv + m * n;
    v->l = v->Kint + m * m;
    if (with_gravity)
        v->gravity = (unsigned char *)(v->l + m);
    return PH_OK;
}

void vehicle_free(struct ph_vehicle *v)
{
    free(v->M); /* the block of vehicle_alloc */
    free(v->Cbar);
    free(v->Cint);
    memset(v, 0, sizeof(*v));
}

ph_status vehicle_alloc_damping(struct ph_vehicle *v)
{
    double *cb = calloc(v->n * v->n, sizeof(double));
    double *ci = calloc(v->m * v->m, sizeof(double));

    if (cb == NULL || ci == NULL) {
        free(cb);
        free(ci);
        return PH_E_NOMEM;
    }
    free(v->Cbar);
    free(v->Cint);
    v->Cbar = cb;
    v->Cint = ci;
    return PH_OK;
}

bool vehicle_is_damped(const struct ph_vehicle *v)
{
    return v->Cbar != NULL && v->Cint != NULL;
}

static bool all_zero(const double *a, size_t count)
{
    for (size_t i = 0; i < count; i++)
        if (a[i] != 0.0)
            return false;
    return true;
}

void vehicle_drop_zero_damping(struct ph_vehicle *v)
{
    if ((v->Cbar == NULL || all_zero(v->Cbar, v->n * v->n)) &&
        (v->Cint == NULL || all_zero(v->Cint, v->m * v->m))) {
        free(v->Cbar);
        free(v->Cint);
        v->Cbar = NULL;
        v->Cint = NULL;
    }
}

/* Records a problem unless 0 < x <= PH_MAX_PARAMETER; true when it is. */
static bool positive(struct ph_problem *pb, enum ph_field field, size_t i,
                     double x)
{
    if (x > 0 && x <= PH_MAX_PARAMETER)
        return true;
    error_fault(pb, PH_E_INVALID, field, i, 0, "must be a number > 0 and <= %g",
                PH_MAX_PARAMETER);
    return false;
}

/* Records a problem unless 0 <= x <= PH_MAX_PARAMETER; true when it is. */
static bool non_negative(struct ph_problem *pb, enum ph_field field, size_t i,
                         double x)
{
    if (x >= 0 && x <= PH_MAX_PARAMETER)
        return true;
    error_fault(pb, PH_E_INVALID, field, i, 0,
                "must be a number >= 0 and <= %g", PH_MAX_PARAMETER);
    return false;
}

/*
 * Axle i of a built-in model into v, its heave the DOF a: its mass and
 * gravity, its suspension along u (len entries at the DOFs idx: Kbar +=
 * k_s u u^T, and Cbar += c_s u u^T for the damper beside it when damping
 * is given), its tyre as contact i, and whether it is the farthest from
 * its body's centre yet.
 */
static void add_axle(struct ph_vehicle *v, size_t i, size_t a, const double *u,
                     const size_t *idx, int len, const struct ph_axle *axles,
                     const struct ph_axle_damping *damping)
{
    size_t n = v->n, k = v->m;
    double ks = axles[i].suspension_stiffness;

    v->M[a * n + a] = axles[i].unsprung_mass;
    v->gravity[a] = 1;
    for (int r = 0; r < len; r++)
        for (int c = 0; c < len; c++) {
            v->Kbar[idx[r] * n + idx[c]] += ks * u[r] * u[c];
            if (damping != NULL)
                v->Cbar[idx[r] * n + idx[c]] +=
                    damping[i].suspension * u[r] * u[c];
        }
    v->Sv[i * n + a] = 1.0;
    v->Kint[i * k + i] = axles[i].tire_stiffness;
    if (damping != NULL)
        v->Cint[i * k + i] = damping[i].tire;
    if (fabs(axles[i].position) > v->far_axle_distance) {
        v->far_axle = i;
        v->far_axle_distance = fabs(axles[i].position);
    }
}

/* Checks axle i of a built-in model (its position, masses and springs, and
 * dampers when given), its faults into pb; *damped is set when it has a
 * damper.  Whether it is valid. */
static bool axle_valid(struct ph_problem *pb, const struct ph_axle *axles,
                       const struct ph_axle_damping *damping, size_t i,
                       bool *damped)
{
    bool ok = true;

    if (!(fabs(axles[i].position) <= PH_MAX_LENGTH)) {
        error_fault(pb, PH_E_INVALID, PH_FIELD_AXLE_POSITION, i, 0,
                    "must be a number of magnitude <= %g m", PH_MAX_LENGTH);
        ok = false;
    }
    ok &= positive(pb, PH_FIELD_AXLE_UNSPRUNG_MASS, i, axles[i].unsprung_mass);
    ok &= positive(pb, PH_FIELD_AXLE_SUSPENSION_STIFFNESS, i,
                   axles[i].suspension_stiffness);
    ok &=
        positive(pb, PH_FIELD_AXLE_TIRE_STIFFNESS, i, axles[i].tire_stiffness);
    if (damping != NULL) {
        ok &= non_negative(pb, PH_FIELD_AXLE_SUSPENSION_DAMPING, i,
                           damping[i].suspension);
        ok &= non_negative(pb, PH_FIELD_AXLE_TIRE_DAMPING, i, damping[i].tire);
        *damped |= damping[i].suspension != 0.0 || damping[i].tire != 0.0;
    }
    return ok;
}

ph_status vehicle_quarter_car(double sprung_mass, double unsprung_mass,
                              double suspension_stiffness,
                              double tire_stiffness, struct ph_vehicle *out,
                              struct ph_problem *pb)
{
    return vehicle_quarter_car_damped(sprung_mass, unsprung_mass,
                                      suspension_stiffness, tire_stiffness, 0.0,
                                      0.0, out, pb);
}

ph_status
vehicle_quarter_car_damped(double sprung_mass, double unsprung_mass,
                           double suspension_stiffness, double tire_stiffness,
                           double suspension_damping, double tire_damping,
                           struct ph_vehicle *out, struct ph_problem *pb)
{
    bool ok = true;
    struct ph_vehicle v;

    memset(out, 0, sizeof(*out));
    ok &= positive(pb, PH_FIELD_VEHICLE_SPRUNG_MASS, 0, sprung_mass);
    ok &= positive(pb, PH_FIELD_VEHICLE_UNSPRUNG_MASS, 0, unsprung_mass);
    ok &= positive(pb, PH_FIELD_VEHICLE_SUSPENSION_STIFFNESS, 0,
                   suspension_stiffness);
    ok &= positive(pb, PH_FIELD_VEHICLE_TIRE_STIFFNESS, 0, tire_stiffness);
    ok &= non_negative(pb, PH_FIELD_VEHICLE_SUSPENSION_DAMPING, 0,
                       suspension_damping);
    ok &= non_negative(pb, PH_FIELD_VEHICLE_TIRE_DAMPING, 0, tire_damping);
    if (!ok)
        return pb->code;
    if (vehicle_alloc(&v, 2, 1, true) != PH_OK)
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    if ((suspension_damping != 0.0 || tire_damping != 0.0) &&
        vehicle_alloc_damping(&v) != PH_OK) {
        vehicle_free(&v);
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    }
    if (v.Cbar != NULL) {
        v.Cbar[0] = suspension_damping;
        v.Cbar[1] = -suspension_damping;
        v.Cbar[2] = -suspension_damping;
        v.Cbar[3] = suspension_damping;
        v.Cint[0] = tire_damping;
    }
    /* DOFs [sprung, unsprung]. */
    v.M[0] = sprung_mass;
    v.M[3] = unsprung_mass;
    v.Kbar[0] = suspension_stiffness;
    v.Kbar[1] = -suspension_stiffness;
    v.Kbar[2] = -suspension_stiffness;
    v.Kbar[3] = suspension_stiffness;
    v.Sv[1] = 1.0;
    v.Kint[0] = tire_stiffness;
    v.l[0] = 0.0;
    v.gravity[0] = 1;
    v.gravity[1] = 1;
    v.model = PH_MODEL_QUARTER_CAR;
    *out = v;
    return PH_OK;
}

ph_status vehicle_rigid_body(double mass, double pitch_inertia,
                             const struct ph_axle *axles, size_t naxles,
                             const struct ph_vehicle_limits *lim,
                             struct ph_vehicle *out, struct ph_problem *pb)
{
    return vehicle_rigid_body_damped(mass, pitch_inertia, axles, NULL, naxles,
                                     lim, out, pb);
}

ph_status vehicle_rigid_body_damped(double mass, double pitch_inertia,
                                    const struct ph_axle *axles,
                                    const struct ph_axle_damping *damping,
                                    size_t naxles,
                                    const struct ph_vehicle_limits *lim,
                                    struct ph_vehicle *out,
                                    struct ph_problem *pb)
{
    bool ok = true;
    struct ph_vehicle v;
    size_t n, k = naxles;
    double xmax = -INFINITY;
    bool damped = false;

    memset(out, 0, sizeof(*out));
    ok &= positive(pb, PH_FIELD_VEHICLE_MASS, 0, mass);
    ok &= positive(pb, PH_FIELD_VEHICLE_PITCH_INERTIA, 0, pitch_inertia);
    if (k == 0)
        return error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_AXLES, 0, 0,
                           "must have at least one axle");
    if (k > lim->max_contacts || k + 2 > lim->max_dofs)
        return error_fault(pb, PH_E_LIMIT, PH_FIELD_VEHICLE_AXLES, 0, 0,
                           "%zu axles exceed the limit of %zu contacts and "
                           "%zu degrees of freedom",
                           k, lim->max_contacts, lim->max_dofs);
    for (size_t i = 0; i < k; i++) {
        ok &= axle_valid(pb, axles, damping, i, &damped);
        if (fabs(axles[i].position) <= PH_MAX_LENGTH &&
            axles[i].position > xmax)
            xmax = axles[i].position;
    }
    if (!ok)
        return pb->code;

    n = k + 2;
    if (vehicle_alloc(&v, n, k, true) != PH_OK)
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    if (damped && vehicle_alloc_damping(&v) != PH_OK) {
        vehicle_free(&v);
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    }
    /* DOFs [heave, pitch, axle_1 .. axle_k]. */
    v.M[0] = mass;
    v.M[n + 1] = pitch_inertia;
    v.gravity[0] = 1;
    for (size_t i = 0; i < k; i++) {
        size_t a = i + 2;
        double u[3] = {1.0, axles[i].position, -1.0};
        size_t idx[3] = {0, 1, a};

        /* u = e_heave + x_i e_pitch - e_axle_i. */
        add_axle(&v, i, a, u, idx, 3, axles, damped ? damping : NULL);
        v.l[i] = xmax - axles[i].position;
    }
    v.model = PH_MODEL_RIGID_BODY;
    *out = v;
    return PH_OK;
}

/*
 * The articulated model of docs/model.md section 1 (MATH.md section 1).  The
 * kingpin is a pin: the trailer's centre of mass rises by
 * z_2 = z_1 + p_1 t_1 - p_2 t_2 = t^T z, t = e_z1 + p_1 e_t1 - p_2 e_t2, so
 * the trailer's mass enters M as m_2 t t^T and a trailer axle's suspension
 * joins the point t + x_i e_t2 to the axle.
 */
ph_status vehicle_articulated(const struct ph_articulated *body,
                              const struct ph_axle *axles,
                              const enum ph_body *bodies,
                              const struct ph_axle_damping *damping,
                              size_t naxles,
                              const struct ph_vehicle_limits *lim,
                              struct ph_vehicle *out, struct ph_problem *pb)
{
    bool ok = true, damped = false;
    struct ph_vehicle v;
    size_t n, k = naxles, on[2] = {0, 0};
    double p1 = body->kingpin_tractor_position,
           p2 = body->kingpin_trailer_position;
    double xmax = -INFINITY;

    memset(out, 0, sizeof(*out));
    ok &= positive(pb, PH_FIELD_VEHICLE_TRACTOR_MASS, 0, body->tractor_mass);
    ok &= positive(pb, PH_FIELD_VEHICLE_TRACTOR_PITCH_INERTIA, 0,
                   body->tractor_pitch_inertia);
    ok &= positive(pb, PH_FIELD_VEHICLE_TRAILER_MASS, 0, body->trailer_mass);
    ok &= positive(pb, PH_FIELD_VEHICLE_TRAILER_PITCH_INERTIA, 0,
                   body->trailer_pitch_inertia);
    if (!(fabs(p1) <= PH_MAX_LENGTH)) {
        error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_KINGPIN_TRACTOR_POSITION,
                    0, 0, "must be a number of magnitude <= %g m",
                    PH_MAX_LENGTH);
        ok = false;
    }
    if (!(p2 > 0 && p2 <= PH_MAX_LENGTH)) {
        error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_KINGPIN_TRAILER_POSITION,
                    0, 0,
                    "must be a distance > 0 and <= %g m: the kingpin lies "
                    "ahead of the trailer's centre of mass",
                    PH_MAX_LENGTH);
        ok = false;
    }
    if (k > lim->max_contacts || k + 3 > lim->max_dofs)
        return error_fault(pb, PH_E_LIMIT, PH_FIELD_VEHICLE_AXLES, 0, 0,
                           "%zu axles exceed the limit of %zu contacts and "
                           "%zu degrees of freedom",
                           k, lim->max_contacts, lim->max_dofs);
    for (size_t i = 0; i < k; i++) {
        if (bodies[i] != PH_BODY_TRACTOR && bodies[i] != PH_BODY_TRAILER) {
            error_fault(pb, PH_E_INVALID, PH_FIELD_AXLE_BODY, i, 0,
                        "must be the tractor or the trailer");
            ok = false;
        } else {
            on[bodies[i]]++;
        }
        ok &= axle_valid(pb, axles, damping, i, &damped);
    }
    if (ok && on[PH_BODY_TRACTOR] == 0)
        return error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_AXLES, 0, 0,
                           "must have at least one axle on the tractor");
    if (ok && on[PH_BODY_TRAILER] == 0)
        return error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_AXLES, 0, 0,
                           "must have at least one axle on the trailer");
    if (!ok)
        return pb->code;

    /* Every axle in one frame, the tractor's centre of mass at 0. */
    for (size_t i = 0; i < k; i++) {
        double x =
            axles[i].position + (bodies[i] == PH_BODY_TRAILER ? p1 - p2 : 0.0);

        if (x > xmax)
            xmax = x;
    }
    n = k + 3;
    if (vehicle_alloc(&v, n, k, true) != PH_OK)
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    if (damped && vehicle_alloc_damping(&v) != PH_OK) {
        vehicle_free(&v);
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    }
    /* DOFs [z_1, t_1, t_2, axle_1 .. axle_k]; M = diag(m_1, I_1, I_2, m_u)
     * + m_2 t t^T. */
    {
        double t[3] = {1.0, p1, -p2};

        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                v.M[r * n + c] = body->trailer_mass * t[r] * t[c];
        v.M[0] += body->tractor_mass;
        v.M[n + 1] += body->tractor_pitch_inertia;
        v.M[2 * n + 2] += body->trailer_pitch_inertia;
    }
    /* Gravity through e = e_z1 + sum e_axle: g M e is the weight, m_2
     * included through t (t^T e = 1). */
    v.gravity[0] = 1;
    for (size_t i = 0; i < k; i++) {
        size_t a = i + 3;
        bool trailer = bodies[i] == PH_BODY_TRAILER;
        double x = axles[i].position;
        /* u = e_z1 + x e_t1 - e_axle (tractor) or t + x e_t2 - e_axle
         * (trailer); the damper acts along the same u. */
        double u[4] = {1.0, trailer ? p1 : x, trailer ? x - p2 : 0.0, -1.0};
        size_t idx[4] = {0, 1, 2, a};

        add_axle(&v, i, a, u, idx, 4, axles, damped ? damping : NULL);
        v.l[i] = xmax - (x + (trailer ? p1 - p2 : 0.0));
    }
    v.model = PH_MODEL_ARTICULATED;
    *out = v;
    return PH_OK;
}

/* Symmetric to SYMMETRY_TOL of the largest entry? Records the first pair. */
static bool symmetric(struct ph_problem *pb, enum ph_field field,
                      const double *a, size_t n)
{
    double tol = SYMMETRY_TOL * max_abs(a, n * n);

    for (size_t i = 0; i < n; i++)
        for (size_t j = i + 1; j < n; j++)
            if (fabs(a[i * n + j] - a[j * n + i]) > tol) {
                error_fault(pb, PH_E_NOT_SYMMETRIC, field, 0, 0,
                            "entries (%zu,%zu) = %.17g and (%zu,%zu) = %.17g "
                            "differ by more than 1e-9 of the largest entry",
                            i, j, a[i * n + j], j, i, a[j * n + i]);
                return false;
            }
    return true;
}

/* Cholesky of a copy: true when a (n x n, symmetric) is positive definite. */
static bool cholesky_ok(const double *a, size_t n, bool *nomem)
{
    double *w = malloc(n * n * sizeof(double));
    lapack_int info;

    if (w == NULL) {
        *nomem = true;
        return false;
    }
    memcpy(w, a, n * n * sizeof(double));
    info =
        LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'U', (lapack_int)n, w, (lapack_int)n);
    free(w);
    return info == 0;
}

/*
 * Positive semidefinite to rounding: the smallest eigenvalue (LAPACK dsyev
 * of a copy) at least -PSD_TOL of the largest magnitude.  PH_OK, PH_E_INVALID
 * (recorded at field), PH_E_NOMEM or PH_E_NO_CONVERGENCE.
 */
#define PSD_TOL 1e-9
static ph_status semidefinite(const double *a, size_t n, enum ph_field field,
                              const char *what, struct ph_problem *pb)
{
    double *w = malloc(n * n * sizeof(double)),
           *ev = malloc(n * sizeof(double));
    lapack_int info;
    double lo, hi;

    if (w == NULL || ev == NULL) {
        free(w);
        free(ev);
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    }
    memcpy(w, a, n * n * sizeof(double));
    info = LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'N', 'U', (lapack_int)n, w,
                         (lapack_int)n, ev);
    lo = ev[0];
    hi = fmax(fabs(ev[0]), fabs(ev[n - 1]));
    free(w);
    free(ev);
    if (info != 0)
        return error_fail(pb, info > 0 ? PH_E_NO_CONVERGENCE : PH_E_INTERNAL,
                          NULL, "dsyev failed (info %d)", (int)info);
    if (lo < -PSD_TOL * hi)
        return error_fault(pb, PH_E_INVALID, field, 0, 0,
                           "%s must be positive semidefinite (dampers "
                           "dissipate): it has the eigenvalue %.6g",
                           what, lo);
    return PH_OK;
}

static ph_status validate_damping(const struct ph_vehicle *v,
                                  struct ph_problem *pb)
{
    size_t n = v->n, m = v->m;
    double *C;
    ph_status st;

    if (!all_finite(v->Cbar, n * n))
        return error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_FREE_DAMPING, 0,
                           0, "every entry must be finite");
    if (!all_finite(v->Cint, m * m))
        return error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_CONTACT_DAMPING,
                           0, 0, "every entry must be finite");
    if (!symmetric(pb, PH_FIELD_VEHICLE_FREE_DAMPING, v->Cbar, n) ||
        !symmetric(pb, PH_FIELD_VEHICLE_CONTACT_DAMPING, v->Cint, m))
        return pb->code;
    st = semidefinite(v->Cint, m, PH_FIELD_VEHICLE_CONTACT_DAMPING,
                      "the contact damping", pb);
    if (st != PH_OK)
        return st;
    C = malloc(n * n * sizeof(double));
    if (C == NULL)
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    vehicle_damping(v, C);
    if (!all_finite(C, n * n))
        st = error_fault(pb, PH_E_LIMIT, PH_FIELD_VEHICLE, 0, 0,
                         "the damping matrix C = Cbar + Sv^T Cint Sv overflows "
                         "double precision");
    else
        st = semidefinite(C, n, PH_FIELD_VEHICLE_FREE_DAMPING,
                          "the damping C = Cbar + Sv^T Cint Sv", pb);
    free(C);
    return st;
}

ph_status vehicle_validate(const struct ph_vehicle *v, struct ph_problem *pb)
{
    size_t n = v->n, m = v->m;
    bool nomem = false;

    /* Every entry finite.  The range of a matrices model's entries is the
     * codec's to check (it can name the entry); a built-in model's products,
     * such as k_s x^2 of a far axle, may exceed PH_MAX_PARAMETER
     * legitimately. */
    if (!all_finite(v->M, n * n))
        return error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_MASS, 0, 0,
                           "every entry must be finite");
    if (!all_finite(v->Kbar, n * n))
        return error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_FREE_STIFFNESS, 0,
                           0, "every entry must be finite");
    if (!all_finite(v->Sv, m * n))
        return error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_SENSOR, 0, 0,
                           "every entry must be finite");
    if (!all_finite(v->Kint, m * m))
        return error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_CONTACT_STIFFNESS,
                           0, 0, "every entry must be finite");
    for (size_t s = 0; s < m; s++) {
        if (!(v->l[s] >= 0 && v->l[s] <= PH_MAX_LENGTH))
            return error_fault(pb, PH_E_INVALID,
                               PH_FIELD_VEHICLE_CONTACT_POSITION, s, 0,
                               "must be a distance >= 0 behind the leading "
                               "contact, at most %g m",
                               PH_MAX_LENGTH);
    }
    {
        double lmin = v->l[0];

        for (size_t s = 1; s < m; s++)
            if (v->l[s] < lmin)
                lmin = v->l[s];
        if (lmin != 0.0)
            return error_fault(pb, PH_E_INVALID,
                               PH_FIELD_VEHICLE_CONTACT_POSITIONS, 0, 0,
                               "positions are measured behind the leading "
                               "contact: the smallest must be 0");
    }
    if (!symmetric(pb, PH_FIELD_VEHICLE_MASS, v->M, n) ||
        !symmetric(pb, PH_FIELD_VEHICLE_FREE_STIFFNESS, v->Kbar, n) ||
        !symmetric(pb, PH_FIELD_VEHICLE_CONTACT_STIFFNESS, v->Kint, m))
        return pb->code;
    if (!cholesky_ok(v->M, n, &nomem))
        return nomem ? error_fail(pb, PH_E_NOMEM, NULL, "out of memory")
                     : error_fault(pb, PH_E_MASS_NOT_SPD, PH_FIELD_VEHICLE_MASS,
                                   0, 0,
                                   "the mass matrix must be positive definite");
    if (!cholesky_ok(v->Kint, m, &nomem))
        return nomem ? error_fail(pb, PH_E_NOMEM, NULL, "out of memory")
                     : error_fault(pb, PH_E_INVALID,
                                   PH_FIELD_VEHICLE_CONTACT_STIFFNESS, 0, 0,
                                   "the contact stiffness must be positive "
                                   "definite: every contact needs a tyre");
    if (vehicle_is_damped(v))
        return validate_damping(v, pb);
    return PH_OK;
}

void vehicle_supported_stiffness(const struct ph_vehicle *v, double *K)
{
    size_t n = v->n, m = v->m;

    memcpy(K, v->Kbar, n * n * sizeof(double));
    /* K += Sv^T Kint Sv, skipping the zeros of a sparse sensor. */
    for (size_t p = 0; p < m; p++)
        for (size_t q = 0; q < m; q++) {
            double kpq = v->Kint[p * m + q];

            if (kpq == 0.0)
                continue;
            for (size_t i = 0; i < n; i++) {
                double spi = v->Sv[p * n + i] * kpq;

                if (spi == 0.0)
                    continue;
                for (size_t j = 0; j < n; j++)
                    K[i * n + j] += spi * v->Sv[q * n + j];
            }
        }
}

/* Kbar + Sv^T Kint Sv or Cbar + Sv^T Cint Sv into out. */
static void assemble(const struct ph_vehicle *v, const double *bar,
                     const double *cint, double *out)
{
    size_t n = v->n, m = v->m;

    memcpy(out, bar, n * n * sizeof(double));
    /* out += Sv^T X Sv, skipping the zeros of a sparse sensor. */
    for (size_t p = 0; p < m; p++)
        for (size_t q = 0; q < m; q++) {
            double xpq = cint[p * m + q];

            if (xpq == 0.0)
                continue;
            for (size_t i = 0; i < n; i++) {
                double spi = v->Sv[p * n + i] * xpq;

                if (spi == 0.0)
                    continue;
                for (size_t j = 0; j < n; j++)
                    out[i * n + j] += spi * v->Sv[q * n + j];
            }
        }
}

void vehicle_damping(const struct ph_vehicle *v, double *C)
{
    assemble(v, v->Cbar, v->Cint, C);
}

double vehicle_max_position(const struct ph_vehicle *v)
{
    double mx = 0.0;

    for (size_t s = 0; s < v->m; s++)
        if (v->l[s] > mx)
            mx = v->l[s];
    return mx;
}

/*
 * modal: LAPACKE wrapper for the modal decomposition (docs/model.md section 2).
 *
 * dsygvd solves K phi = w^2 M phi with phi^T M phi = I; the eigenvectors are
 * then rescaled to unit Euclidean norm with the sign convention of
 * docs/model.md, which reproduces the paper's modal masses and its matrix A.
 */
#include "potholed/modal.h"

#include "engine/internal.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Components within this relative distance of the largest count as ties. */
#define SIGN_TIE_TOL 1e-6
/*
 * A smallest eigenvalue w^2 at or below this fraction of the largest is a
 * mechanism that rounding has made look positive (a true mechanism gives
 * about 1e-16): K is refused as not positive definite.
 */
#define MECHANISM_TOL 1e-12
/* A static load below -STAND_TOL x the weight cannot stand; within it of 0
 * the tyre barely touches (docs/model.md section 5). */
#define STAND_TOL 1e-9

void damping_free(struct ph_damped *dd)
{
    if (dd == NULL)
        return;
    free(dd->lambda);
    free(dd->mult);
    free(dd->gv);
    free(dd->wk);
    free(dd->wc);
    free(dd->cint);
    free(dd);
}

/* The owner of md->damped: the only place it is released. */
void modal_free(struct ph_modal *md)
{
    free(md->omega);
    free(md->frequency_hz);
    free(md->modal_mass);
    free(md->modal_stiffness);
    free(md->shape);
    free(md->scaling);
    free(md->ak);
    free(md->l);
    free(md->static_forces);
    free(md->kint);
    free(md->warnings.items);
    damping_free(md->damped);
    memset(md, 0, sizeof(*md));
}

static ph_status modal_alloc(struct ph_modal *md, size_t n, size_t m,
                             bool with_static)
{
    memset(md, 0, sizeof(*md));
    md->n = n;
    md->m = m;
    md->omega = malloc(n * sizeof(double));
    md->frequency_hz = malloc(n * sizeof(double));
    md->modal_mass = malloc(n * sizeof(double));
    md->modal_stiffness = malloc(n * sizeof(double));
    md->shape = malloc(n * n * sizeof(double));
    md->scaling = malloc(n * m * sizeof(double));
    md->ak = malloc(n * m * sizeof(double));
    md->l = malloc(m * sizeof(double));
    md->kint = malloc(m * m * sizeof(double));
    if (with_static)
        md->static_forces = malloc(m * sizeof(double));
    /* At most one warning per mode (its frequency), per contact (barely
     * touching) and one for a far axle. */
    md->warnings.cap = n + m + 1;
    md->warnings.items = calloc(md->warnings.cap, sizeof(struct ph_warning));
    if (!md->warnings.items || !md->omega || !md->frequency_hz ||
        !md->modal_mass || !md->modal_stiffness || !md->shape || !md->scaling ||
        !md->ak || !md->l || !md->kint || (with_static && !md->static_forces)) {
        modal_free(md);
        return PH_E_NOMEM;
    }
    md->bytes = sizeof(*md) +
                sizeof(double) * (4 * n + n * n + 2 * n * m + m + m * m +
                                  (with_static ? m : 0)) +
                md->warnings.cap * sizeof(struct ph_warning);
    return PH_OK;
}

/* y = A x for a row-major n x n matrix. */
static double quad_form(const double *A, const double *x, size_t n)
{
    double s = 0.0;

    for (size_t i = 0; i < n; i++) {
        double r = 0.0;

        for (size_t j = 0; j < n; j++)
            r += A[i * n + j] * x[j];
        s += x[i] * r;
    }
    return s;
}

/* Unit 2-norm, and the first component of largest magnitude positive. */
static void normalise(double *phi, size_t n)
{
    double norm = 0.0, big = 0.0;

    for (size_t i = 0; i < n; i++)
        norm += phi[i] * phi[i];
    norm = sqrt(norm);
    for (size_t i = 0; i < n; i++) {
        phi[i] /= norm;
        if (fabs(phi[i]) > big)
            big = fabs(phi[i]);
    }
    for (size_t i = 0; i < n; i++)
        if (fabs(phi[i]) >= big * (1.0 - SIGN_TIE_TOL)) {
            if (phi[i] < 0)
                for (size_t k = 0; k < n; k++)
                    phi[k] = -phi[k];
            break;
        }
}

/* max|R - Kint| / max|Kint| over m x m matrices. */
static double lemma_gap(const double *R, const double *Kint, size_t m)
{
    double num = 0.0, den = 0.0;

    for (size_t i = 0; i < m * m; i++) {
        if (fabs(R[i] - Kint[i]) > num)
            num = fabs(R[i] - Kint[i]);
        if (fabs(Kint[i]) > den)
            den = fabs(Kint[i]);
    }
    return num / den;
}

/* Kbar e = 0 and S_v e = 1 to this fraction of the largest entry. */
#define GRAVITY_TOL 1e-9

/*
 * The gravity DOFs e must be a rigid vertical translation (docs/model.md
 * section 5): Kbar e = 0 (no spring strained) and S_v e = 1 (every contact
 * moves with it), each to 1e-9 of the largest entry of Kbar or S_v.  Else
 * g M e is not the weight and the static loads mean nothing.
 */
static bool gravity_ok(const struct ph_vehicle *v, struct ph_problem *pb)
{
    size_t n = v->n, m = v->m;
    double kt = GRAVITY_TOL * max_abs(v->Kbar, n * n);
    double st = GRAVITY_TOL * max_abs(v->Sv, m * n);

    for (size_t i = 0; i < n; i++) {
        double s = 0.0;

        for (size_t k = 0; k < n; k++)
            if (v->gravity[k])
                s += v->Kbar[i * n + k];
        if (fabs(s) > kt) {
            error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_GRAVITY_DOFS, 0, 0,
                        "these DOFs are not a rigid vertical translation: "
                        "moving them together strains the free-free "
                        "stiffness (row %zu of Kbar e is %.6g), so g M e "
                        "is not the weight",
                        i + 1, s);
            return false;
        }
    }
    for (size_t p = 0; p < m; p++) {
        double s = 0.0;

        for (size_t k = 0; k < n; k++)
            if (v->gravity[k])
                s += v->Sv[p * n + k];
        if (fabs(s - 1.0) > st) {
            error_fault(pb, PH_E_INVALID, PH_FIELD_VEHICLE_GRAVITY_DOFS, 0, 0,
                        "these DOFs are not a rigid vertical translation: "
                        "contact %zu moves by %.6g, not 1, when they all "
                        "rise by 1",
                        p + 1, s);
            return false;
        }
    }
    return true;
}

/* The member that places contact p, for a fault or warning about it. */
static enum ph_field contact_field(const struct ph_vehicle *v)
{
    switch (v->model) {
    case PH_MODEL_RIGID_BODY:
    case PH_MODEL_ARTICULATED:
        return PH_FIELD_AXLE_POSITION;
    case PH_MODEL_QUARTER_CAR:
        return PH_FIELD_VEHICLE;
    case PH_MODEL_MATRICES:
        break;
    }
    return PH_FIELD_VEHICLE_CONTACT_POSITION;
}

/*
 * A vehicle must stand on its contacts (docs/model.md section 5): a static
 * load below -1e-9 W would need a tyre to pull on the road, and is refused
 * at the member that places that contact; one within 1e-9 W of 0 is a
 * warning.
 */
static ph_status stands(const struct ph_vehicle *v, struct ph_modal *md,
                        struct ph_problem *pb)
{
    double tol = STAND_TOL * md->weight;
    enum ph_field field = contact_field(v);

    for (size_t p = 0; p < md->m; p++) {
        double f = md->static_forces[p];

        if (f < -tol)
            return error_fault(pb, PH_E_INVALID, field, p, 0,
                               "the static load of contact %zu would be %.6g "
                               "N (the tyre would have to pull on the road): "
                               "the vehicle cannot stand on its contacts as "
                               "placed",
                               p + 1, f);
    }
    for (size_t p = 0; p < md->m; p++) {
        double f = md->static_forces[p];

        if (fabs(f) <= tol) {
            struct ph_warning w = {.code = PH_W_BARELY_TOUCHES,
                                   .has_contact = true,
                                   .contact = p,
                                   .field = field,
                                   .index = {p, 0},
                                   .value = f};

            warnings_add(&md->warnings, &w,
                         "the static load of contact %zu is %.6g N, within "
                         "1e-9 of the weight (%.6g N) of 0: the tyre barely "
                         "touches the road",
                         p + 1, f, md->weight);
        }
    }
    return PH_OK;
}

/* The vehicle's plausibility warnings (warning.h): a natural frequency
 * outside [0.3, 50] Hz, one per such mode; an axle far from its body. */
static void plausibility(const struct ph_vehicle *v, struct ph_modal *md)
{
    for (size_t j = 0; j < md->n; j++) {
        double f = md->frequency_hz[j];
        struct ph_warning w = {.value = f};

        if (f < PH_PLAUSIBLE_MIN_HZ) {
            w.code = PH_W_FREQUENCY_LOW;
            warnings_add(&md->warnings, &w,
                         "mode %zu has a natural frequency of %.6g Hz, "
                         "below %g Hz: check the units: masses in kg, "
                         "stiffnesses in N/m",
                         j + 1, f, PH_PLAUSIBLE_MIN_HZ);
        } else if (f > PH_PLAUSIBLE_MAX_HZ) {
            w.code = PH_W_FREQUENCY_HIGH;
            warnings_add(&md->warnings, &w,
                         "mode %zu has a natural frequency of %.6g Hz, "
                         "above %g Hz: check the units: masses in kg, "
                         "stiffnesses in N/m",
                         j + 1, f, PH_PLAUSIBLE_MAX_HZ);
        }
    }
    if (v->far_axle_distance > PH_PLAUSIBLE_MAX_DISTANCE) {
        struct ph_warning w = {.code = PH_W_AXLE_DISTANCE,
                               .has_contact = true,
                               .contact = v->far_axle,
                               .field = PH_FIELD_AXLE_POSITION,
                               .index = {v->far_axle, 0},
                               .value = v->far_axle_distance};

        warnings_add(&md->warnings, &w,
                     "axle %zu is %.6g m from the centre of mass, more than "
                     "%g m: check the units: positions in m",
                     v->far_axle + 1, v->far_axle_distance,
                     PH_PLAUSIBLE_MAX_DISTANCE);
    }
}

/* The smallest reciprocal condition number of M accepted: 1e13 leaves
 * the eigenvectors about three digits above rounding; the paper's vehicles
 * are near 1e2. */
#define MASS_RCOND_MIN 1e-13

ph_status modal_decompose(const struct ph_vehicle *v, struct ph_modal *out,
                          struct ph_problem *pb)
{
    size_t n = v->n, m = v->m;
    lapack_int info, ln = (lapack_int)n;
    struct ph_modal md;
    double *K = NULL, *Kchol = NULL, *Ka = NULL, *Mb = NULL, *w2 = NULL;
    double *SvTK = NULL, *X = NULL, *R = NULL, *f = NULL;
    ph_status st = PH_OK;

    memset(out, 0, sizeof(*out));
    if (modal_alloc(&md, n, m, v->gravity != NULL) != PH_OK)
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    K = malloc(n * n * sizeof(double));
    Kchol = malloc(n * n * sizeof(double));
    Ka = malloc(n * n * sizeof(double));
    Mb = malloc(n * n * sizeof(double));
    w2 = malloc(n * sizeof(double));
    SvTK = malloc(n * m * sizeof(double));
    X = malloc(n * (m > 1 ? m : 1) * sizeof(double));
    R = malloc(m * m * sizeof(double));
    f = malloc(n * sizeof(double));
    if (!K || !Kchol || !Ka || !Mb || !w2 || !SvTK || !X || !R || !f) {
        st = error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
        goto done;
    }

    vehicle_supported_stiffness(v, K);
    memcpy(Kchol, K, n * n * sizeof(double));
    info = LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'U', ln, Kchol, ln);
    if (info != 0) {
        st = error_fault(pb, PH_E_STIFFNESS_NOT_SPD, PH_FIELD_VEHICLE, 0, 0,
                         "the supported stiffness K = Kbar + Sv^T Kint Sv is "
                         "not positive definite: the vehicle is a mechanism "
                         "or does not rest on the ground");
        goto done;
    }

    /* After K (a vehicle off the ground is that, not bad gravity DOFs). */
    if (v->gravity != NULL && !gravity_ok(v, pb)) {
        st = pb->code;
        goto done;
    }

    /* M's condition: masses out of proportion (a subnormal mass beside a
     * tonne) leave dsygvd without convergence, which is the client's to
     * fix, not a 500.  The Cholesky factor and dpocon's estimate first;
     * a matrix that is not positive definite falls through to dsygvd's
     * own verdict below. */
    memcpy(Mb, v->M, n * n * sizeof(double));
    if (LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'U', ln, Mb, ln) == 0) {
        double anorm = 0.0, rcond = 0.0;

        for (size_t c = 0; c < n; c++) {
            double sum = 0.0;

            for (size_t r = 0; r < n; r++)
                sum += fabs(v->M[r * n + c]);
            if (sum > anorm)
                anorm = sum;
        }
        if (LAPACKE_dpocon(LAPACK_ROW_MAJOR, 'U', ln, Mb, ln, anorm, &rcond) !=
                0 ||
            !(rcond >= MASS_RCOND_MIN)) {
            st = error_fault(pb, PH_E_LIMIT, PH_FIELD_VEHICLE_MASS, 0, 0,
                             "the masses are out of proportion: the mass "
                             "matrix's condition number is about %.2g, above "
                             "%.0e",
                             rcond > 0 ? 1.0 / rcond : INFINITY,
                             1.0 / MASS_RCOND_MIN);
            goto done;
        }
    }

    /* dsygvd overwrites both matrices: Ka with the M-orthonormal
     * eigenvectors (column j of the column-major result is mode j, which is
     * row j of shape[]), Mb with the Cholesky factor of M. */
    memcpy(Ka, K, n * n * sizeof(double));
    memcpy(Mb, v->M, n * n * sizeof(double));
    info =
        LAPACKE_dsygvd(LAPACK_COL_MAJOR, 1, 'V', 'U', ln, Ka, ln, Mb, ln, w2);
    if (info > ln) {
        st = error_fault(pb, PH_E_MASS_NOT_SPD, PH_FIELD_VEHICLE_MASS, 0, 0,
                         "the mass matrix must be positive definite");
        goto done;
    }
    if (info != 0) {
        st = error_fail(pb, info > 0 ? PH_E_NO_CONVERGENCE : PH_E_INTERNAL,
                        NULL, "the eigensolver failed (code %d)", (int)info);
        goto done;
    }
    if (!isfinite(w2[n - 1])) {
        st = error_fault(pb, PH_E_LIMIT, PH_FIELD_VEHICLE, 0, 0,
                         "a natural frequency overflows double precision: "
                         "the masses and stiffnesses are out of proportion");
        goto done;
    }
    if (!(w2[0] > MECHANISM_TOL * w2[n - 1])) {
        st = error_fault(pb, PH_E_STIFFNESS_NOT_SPD, PH_FIELD_VEHICLE, 0, 0,
                         "the lowest natural frequency is zero to rounding: "
                         "the vehicle is a mechanism or does not rest on the "
                         "ground");
        goto done;
    }

    memcpy(md.shape, Ka, n * n * sizeof(double));
    for (size_t j = 0; j < n; j++) {
        double *phi = md.shape + j * n;

        normalise(phi, n);
        md.omega[j] = sqrt(w2[j]);
        md.frequency_hz[j] = md.omega[j] / (2.0 * M_PI);
        md.modal_mass[j] = quad_form(v->M, phi, n);
        md.modal_stiffness[j] = quad_form(K, phi, n);
    }

    /* SvTK = Sv^T Kint (n x m); A = K~^-1 phi^T Sv^T Kint (eq. 7). */
    for (size_t i = 0; i < n; i++)
        for (size_t p = 0; p < m; p++) {
            double s = 0.0;

            for (size_t q = 0; q < m; q++)
                s += v->Sv[q * n + i] * v->Kint[q * m + p];
            SvTK[i * m + p] = s;
        }
    for (size_t j = 0; j < n; j++)
        for (size_t p = 0; p < m; p++) {
            double s = 0.0;

            for (size_t i = 0; i < n; i++)
                s += md.shape[j * n + i] * SvTK[i * m + p];
            md.ak[j * m + p] = s;
            md.scaling[j * m + p] = s / md.modal_stiffness[j];
        }

    /* Lemma 1 (eq. 12) from the decomposition: R = A^T K~ A. */
    for (size_t p = 0; p < m; p++)
        for (size_t q = 0; q < m; q++) {
            double s = 0.0;

            for (size_t j = 0; j < n; j++)
                s += md.ak[j * m + p] * md.scaling[j * m + q];
            R[p * m + q] = s;
        }
    md.lemma_residual = lemma_gap(R, v->Kint, m);
    md.statically_determinate = md.lemma_residual < PH_DETERMINATE_TOL;

    /* The same independently: Kint Sv K^-1 Sv^T Kint = SvTK^T K^-1 SvTK. */
    memcpy(X, SvTK, n * m * sizeof(double));
    info = LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'U', ln, (lapack_int)m, Kchol, ln,
                          X, (lapack_int)m);
    if (info != 0) {
        st = error_fail(pb, PH_E_INTERNAL, NULL, "dpotrs failed");
        goto done;
    }
    for (size_t p = 0; p < m; p++)
        for (size_t q = 0; q < m; q++) {
            double s = 0.0;

            for (size_t i = 0; i < n; i++)
                s += SvTK[i * m + p] * X[i * m + q];
            R[p * m + q] = s;
        }
    md.lemma_direct = lemma_gap(R, v->Kint, m);

    /* Static contact forces (section 5): Kint Sv K^-1 (g M e). */
    if (v->gravity != NULL) {
        for (size_t i = 0; i < n; i++) {
            double s = 0.0;

            for (size_t k = 0; k < n; k++)
                if (v->gravity[k])
                    s += v->M[i * n + k];
            f[i] = PH_GRAVITY * s;
        }
        info = LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'U', ln, 1, Kchol, ln, f, 1);
        if (info != 0) {
            st = error_fail(pb, PH_E_INTERNAL, NULL, "dpotrs failed");
            goto done;
        }
        /* Kint Sv y = SvTK^T y, Kint being symmetric. */
        for (size_t p = 0; p < m; p++) {
            double s = 0.0;

            for (size_t i = 0; i < n; i++)
                s += SvTK[i * m + p] * f[i];
            md.static_forces[p] = s;
        }
        for (size_t k = 0; k < n; k++)
            if (v->gravity[k])
                for (size_t i = 0; i < n; i++)
                    if (v->gravity[i])
                        md.weight += v->M[i * n + k];
        md.weight *= PH_GRAVITY;
        st = stands(v, &md, pb);
        if (st != PH_OK)
            goto done;
    }
    plausibility(v, &md);

    memcpy(md.l, v->l, m * sizeof(double));
    memcpy(md.kint, v->Kint, m * m * sizeof(double));
    md.l_max = vehicle_max_position(v);

done:
    free(K);
    free(Kchol);
    free(Ka);
    free(Mb);
    free(w2);
    free(SvTK);
    free(X);
    free(R);
    free(f);
    if (st != PH_OK) {
        modal_free(&md);
        return st;
    }
    *out = md;
    return PH_OK;
}

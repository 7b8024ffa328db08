/*
 * damping: the decaying modes of a damped vehicle (docs/model.md section 6) in
 * the undamped modal co-ordinates of damping.h, by LAPACK dgeev on the
 * 2n x 2n state matrix Q' (exact) or by the closed form of each mode's
 * 2 x 2 block (modal), and the coefficients of the contact forces after the
 * passage.
 */
#include "potholed/damping.h"
#include "engine/internal.h"

#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/*
 * A computed eigenvalue whose real part is positive but below this fraction
 * of the largest magnitude of Q' is rounding (C is positive semidefinite,
 * so Re lambda <= 0): it is set to 0, which keeps an undamped mode exactly
 * undamped.
 */
#define REAL_PART_ROUNDING 1e-10
/* Below this fraction of the largest diagonal modal damping, a diagonal
 * entry counts as zero in the nonproportionality ratio. */
#define NONPROP_FLOOR 1e-12

struct damped_mode {
    double complex lambda;
    size_t index; /* where its columns are in the unsorted arrays */
};

static struct ph_damped *damped_alloc(size_t count, size_t m)
{
    struct ph_damped *dd = calloc(1, sizeof(*dd));

    if (dd == NULL)
        return NULL;
    dd->count = count;
    dd->m = m;
    dd->lambda = malloc(count * sizeof(*dd->lambda));
    dd->mult = malloc(count * sizeof(*dd->mult));
    dd->gv = malloc(count * m * sizeof(*dd->gv));
    dd->wk = malloc(count * m * sizeof(*dd->wk));
    dd->wc = malloc(count * m * sizeof(*dd->wc));
    dd->cint = calloc(m * m, sizeof(*dd->cint));
    if (!dd->lambda || !dd->mult || !dd->gv || !dd->wk || !dd->wc ||
        !dd->cint) {
        damping_free(dd);
        return NULL;
    }
    dd->bytes = sizeof(*dd) +
                count * (sizeof(double complex) + sizeof(double) +
                         3 * m * sizeof(double complex)) +
                m * m * sizeof(double);
    return dd;
}

/* By damped frequency, then by decay rate: the order of the harmonics. */
static int mode_order(const void *a, const void *b)
{
    double complex x = ((const struct damped_mode *)a)->lambda;
    double complex y = ((const struct damped_mode *)b)->lambda;

    if (cimag(x) != cimag(y))
        return cimag(x) < cimag(y) ? -1 : 1;
    if (creal(x) != creal(y))
        return creal(x) > creal(y) ? -1 : 1;
    return 0;
}

/*
 * The inputs of both methods: D = Phi^T C Phi (symmetrised), B_K and B_C,
 * Phi mass-normalised (rows of md->shape over sqrt(modal mass)).
 */
struct modal_inputs {
    size_t n, m;
    double *D;  /* n x n */
    double *BK; /* n x m */
    double *BC; /* n x m */
};

static void inputs_free(struct modal_inputs *in)
{
    free(in->D);
    free(in->BK);
    free(in->BC);
}

static ph_status inputs_build(const struct ph_vehicle *v,
                              const struct ph_modal *md, const double *C,
                              const double *cint, struct modal_inputs *in)
{
    size_t n = md->n, m = md->m;
    double *phi = malloc(n * n * sizeof(double));
    double *T = malloc(n * n * sizeof(double));
    double *SvTC = malloc(n * m * sizeof(double));

    memset(in, 0, sizeof(*in));
    in->n = n;
    in->m = m;
    in->D = malloc(n * n * sizeof(double));
    in->BK = malloc(n * m * sizeof(double));
    in->BC = malloc(n * m * sizeof(double));
    if (!phi || !T || !SvTC || !in->D || !in->BK || !in->BC) {
        free(phi);
        free(T);
        free(SvTC);
        inputs_free(in);
        return PH_E_NOMEM;
    }
    for (size_t j = 0; j < n; j++) {
        double s = 1.0 / sqrt(md->modal_mass[j]);

        for (size_t i = 0; i < n; i++)
            phi[j * n + i] = md->shape[j * n + i] * s;
        for (size_t p = 0; p < m; p++)
            in->BK[j * m + p] = md->ak[j * m + p] * s;
    }
    /* T = C Phi^T (column k of T is C phi_k), then D = Phi T. */
    for (size_t i = 0; i < n; i++)
        for (size_t k = 0; k < n; k++) {
            double s = 0.0;

            for (size_t l = 0; l < n; l++)
                s += C[i * n + l] * phi[k * n + l];
            T[i * n + k] = s;
        }
    for (size_t j = 0; j < n; j++)
        for (size_t k = 0; k < n; k++) {
            double s = 0.0;

            for (size_t i = 0; i < n; i++)
                s += phi[j * n + i] * T[i * n + k];
            in->D[j * n + k] = s;
        }
    for (size_t j = 0; j < n; j++)
        for (size_t k = j + 1; k < n; k++) {
            double a = 0.5 * (in->D[j * n + k] + in->D[k * n + j]);

            in->D[j * n + k] = in->D[k * n + j] = a;
        }
    /* B_C = Phi S_v^T C_int. */
    for (size_t i = 0; i < n; i++)
        for (size_t p = 0; p < m; p++) {
            double s = 0.0;

            for (size_t q = 0; q < m; q++)
                s += v->Sv[q * n + i] * cint[q * m + p];
            SvTC[i * m + p] = s;
        }
    for (size_t j = 0; j < n; j++)
        for (size_t p = 0; p < m; p++) {
            double s = 0.0;

            for (size_t i = 0; i < n; i++)
                s += phi[j * n + i] * SvTC[i * m + p];
            in->BC[j * m + p] = s;
        }
    free(phi);
    free(T);
    free(SvTC);
    return PH_OK;
}

/* max_{j != k} |D_jk| / sqrt(D_jj D_kk): 0 for proportional damping, at
 * most 1 for a positive semidefinite D. */
static double nonproportionality(const struct modal_inputs *in)
{
    size_t n = in->n;
    double dmax = 0.0, r = 0.0;

    for (size_t j = 0; j < n; j++)
        dmax = fmax(dmax, in->D[j * n + j]);
    if (dmax <= 0.0)
        return 0.0;
    for (size_t j = 0; j < n; j++)
        for (size_t k = j + 1; k < n; k++) {
            double den =
                sqrt(fmax(in->D[j * n + j], 0.0) * fmax(in->D[k * n + k], 0.0));

            r = fmax(r,
                     fabs(in->D[j * n + k]) / fmax(den, NONPROP_FLOOR * dmax));
        }
    return r;
}

/*
 * The sorted decaying modes from unsorted arrays (count of them, index i
 * with lambda[i], mult[i] and rows i of gv, wk, wc) into a new struct.
 */
static struct ph_damped *sorted(size_t count, size_t m,
                                const double complex *lambda,
                                const double *mult, const double complex *gv,
                                const double complex *wk,
                                const double complex *wc)
{
    struct damped_mode *order = malloc(count * sizeof(*order));
    struct ph_damped *dd = damped_alloc(count, m);

    if (order == NULL || dd == NULL) {
        free(order);
        damping_free(dd);
        return NULL;
    }
    for (size_t i = 0; i < count; i++)
        order[i] = (struct damped_mode){lambda[i], i};
    qsort(order, count, sizeof(*order), mode_order);
    for (size_t k = 0; k < count; k++) {
        size_t i = order[k].index;
        bool real = cimag(lambda[i]) == 0.0;

        dd->lambda[k] = lambda[i];
        dd->mult[k] = mult[i];
        for (size_t p = 0; p < m; p++) {
            /* A real eigenvalue's vectors are real: drop the rounding. */
            dd->gv[k * m + p] = real ? creal(gv[i * m + p]) : gv[i * m + p];
            dd->wk[k * m + p] = real ? creal(wk[i * m + p]) : wk[i * m + p];
            dd->wc[k * m + p] = real ? creal(wc[i * m + p]) : wc[i * m + p];
        }
    }
    free(order);
    return dd;
}

/*
 * The modal method: mode j alone, eta'' + D_jj eta' + w^2 eta = B_K u +
 * B_C u', in y = [w eta; eta'] is the block [[0, w], [-w, -c]] with
 * eigenvalues lambda^2 + c lambda + w^2 = 0 and eigenvectors [w; lambda],
 * so with V = [[w, w], [l1, l2]], V^-1 = [[l2, -w], [-l1, w]] / (w (l2 -
 * l1)): wk_1 = -B_K / (l2 - l1), wk_2 = B_K / (l2 - l1), gv = B_K + l B_C.
 */
static ph_status modal_method(const struct ph_modal *md,
                              const struct modal_inputs *in,
                              struct ph_damped **out, struct ph_problem *pb)
{
    size_t n = md->n, m = md->m, count = 0;
    double complex *lambda = malloc(2 * n * sizeof(*lambda));
    double *mult = malloc(2 * n * sizeof(*mult));
    double complex *gv = malloc(2 * n * m * sizeof(*gv));
    double complex *wk = malloc(2 * n * m * sizeof(*wk));
    double complex *wc = malloc(2 * n * m * sizeof(*wc));
    double cond = 1.0;
    ph_status st = PH_OK;

    if (!lambda || !mult || !gv || !wk || !wc) {
        st = error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
        goto done;
    }
    for (size_t j = 0; j < n; j++) {
        double w = md->omega[j], c = in->D[j * n + j], half = 0.5 * c;
        double complex l[2], diff;
        size_t nl;
        double cj;

        if (half < w) {
            /* Under-damped (or undamped): one conjugate pair. */
            double wd = sqrt((w - half) * (w + half));

            l[0] = -half + I * wd;
            diff = -2.0 * I * wd;
            nl = 1;
            cj = w / wd;
        } else if (half > w) {
            /* Over-damped: two real eigenvalues, the small one from the
             * product w^2 (no cancellation). */
            double sq = sqrt((half - w) * (half + w));
            double big = -(half + sq), small = w * w / big;
            double na = hypot(w, big), nb = hypot(w, small);
            double cosang = (w * w + big * small) / (na * nb);

            l[0] = big;
            l[1] = small;
            diff = small - big;
            nl = 2;
            cj = sqrt((1.0 + fabs(cosang)) / fmax(1.0 - fabs(cosang), 0.0));
        } else {
            cj = INFINITY;
            nl = 0;
            diff = 0;
        }
        cond = fmax(cond, cj);
        if (!(cj <= PH_DAMPING_MAX_CONDITION)) {
            st = error_fault(pb, PH_E_ILL_CONDITIONED, PH_FIELD_VEHICLE, 0, 0,
                             "mode %zu (%.6g Hz) is damped at %.9g of "
                             "critical: its two eigenvalues nearly coincide "
                             "and the decaying harmonics cannot represent "
                             "its response accurately",
                             j, w / (2.0 * M_PI), half / w);
            goto done;
        }
        for (size_t a = 0; a < nl; a++, count++) {
            double sign = a == 0 ? -1.0 : 1.0;

            lambda[count] = l[a];
            mult[count] = nl == 1 ? 2.0 : 1.0;
            for (size_t p = 0; p < m; p++) {
                double bk = in->BK[j * m + p], bc = in->BC[j * m + p];

                gv[count * m + p] = mult[count] * (bk + l[a] * bc);
                wk[count * m + p] = sign * bk / diff;
                wc[count * m + p] = sign * bc / diff;
            }
        }
    }
    *out = sorted(count, m, lambda, mult, gv, wk, wc);
    if (*out == NULL)
        st = error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    else
        (*out)->condition = cond;
done:
    free(lambda);
    free(mult);
    free(gv);
    free(wk);
    free(wc);
    return st;
}

/* The exact method: dgeev on Q', V^-1 applied to the inputs by zgetrs. */
static ph_status exact_method(const struct ph_modal *md,
                              const struct modal_inputs *in,
                              struct ph_damped **out, struct ph_problem *pb)
{
    size_t n = md->n, m = md->m, N = 2 * n, count = 0;
    lapack_int ln = (lapack_int)N, info, *ipiv = NULL;
    double *Q = calloc(N * N, sizeof(double)), *wr = malloc(N * sizeof(double));
    double *wi = malloc(N * sizeof(double)),
           *vr = malloc(N * N * sizeof(double));
    double complex *V = malloc(N * N * sizeof(*V));
    double complex *X = calloc(N * 2 * m, sizeof(*X));
    double complex *lambda = malloc(N * sizeof(*lambda));
    double *mult = malloc(N * sizeof(*mult));
    double complex *gv = malloc(N * m * sizeof(*gv));
    double complex *wk = malloc(N * m * sizeof(*wk));
    double complex *wc = malloc(N * m * sizeof(*wc));
    double qnorm = 0.0, anorm = 0.0, rcond = 0.0;
    size_t *col = malloc(N * sizeof(size_t));
    ph_status st = PH_OK;

    ipiv = malloc(N * sizeof(*ipiv));
    if (!Q || !wr || !wi || !vr || !V || !X || !lambda || !mult || !gv || !wk ||
        !wc || !ipiv || !col) {
        st = error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
        goto done;
    }
    /* Q' column-major: Q[r + c N]. */
    for (size_t j = 0; j < n; j++) {
        Q[j + (n + j) * N] = md->omega[j];
        Q[(n + j) + j * N] = -md->omega[j];
        for (size_t k = 0; k < n; k++)
            Q[(n + j) + (n + k) * N] = -in->D[j * n + k];
    }
    for (size_t i = 0; i < N * N; i++)
        qnorm = fmax(qnorm, fabs(Q[i]));
    if (!isfinite(qnorm)) {
        st = error_fault(pb, PH_E_LIMIT, PH_FIELD_VEHICLE, 0, 0,
                         "the modal damping overflows double precision");
        goto done;
    }
    info = LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'V', ln, Q, ln, wr, wi, NULL,
                         ln, vr, ln);
    if (info != 0) {
        st = error_fail(pb, info > 0 ? PH_E_NO_CONVERGENCE : PH_E_INTERNAL,
                        NULL, "dgeev failed (info %d)", (int)info);
        goto done;
    }
    /* The complex eigenvectors: a pair is stored as (Re, Im) columns. */
    for (size_t c = 0; c < N; c++) {
        if (wi[c] != 0.0 && c + 1 < N) {
            for (size_t r = 0; r < N; r++) {
                V[r + c * N] = vr[r + c * N] + I * vr[r + (c + 1) * N];
                V[r + (c + 1) * N] = vr[r + c * N] - I * vr[r + (c + 1) * N];
            }
            c++;
        } else {
            for (size_t r = 0; r < N; r++)
                V[r + c * N] = vr[r + c * N];
        }
    }
    for (size_t c = 0; c < N; c++) {
        double s = 0.0;

        for (size_t r = 0; r < N; r++)
            s += cabs(V[r + c * N]);
        anorm = fmax(anorm, s);
    }
    /* One decaying mode per eigenvalue of Im >= 0; gv before V is
     * overwritten by its LU factors. */
    for (size_t c = 0; c < N; c++) {
        double complex l = wr[c] + I * wi[c];

        if (wi[c] < 0.0)
            continue;
        if (creal(l) > 0.0) {
            if (creal(l) > REAL_PART_ROUNDING * qnorm) {
                st = error_fault(pb, PH_E_ILL_CONDITIONED, PH_FIELD_VEHICLE, 0,
                                 0,
                                 "the state-space eigenvalue %.6g%+.6gi has a "
                                 "positive real part: the eigenproblem is too "
                                 "ill-conditioned to be trusted",
                                 creal(l), cimag(l));
                goto done;
            }
            l = I * cimag(l);
        }
        lambda[count] = l;
        mult[count] = wi[c] > 0.0 ? 2.0 : 1.0;
        for (size_t p = 0; p < m; p++) {
            double complex s = 0.0;

            for (size_t j = 0; j < n; j++)
                s += in->BK[j * m + p] / md->omega[j] * V[j + c * N] +
                     in->BC[j * m + p] * V[(n + j) + c * N];
            gv[count * m + p] = mult[count] * s;
        }
        col[count++] = c; /* wk, wc come from row c of V^-1 */
    }
    info = LAPACKE_zgetrf(LAPACK_COL_MAJOR, ln, ln, V, ln, ipiv);
    if (info < 0) {
        st = error_fail(pb, PH_E_INTERNAL, NULL, "zgetrf failed (info %d)",
                        (int)info);
        goto done;
    }
    if (info == 0)
        info = LAPACKE_zgecon(LAPACK_COL_MAJOR, '1', ln, V, ln, anorm, &rcond);
    if (info != 0 || !(rcond * PH_DAMPING_MAX_CONDITION >= 1.0)) {
        st = error_fault(pb, PH_E_ILL_CONDITIONED, PH_FIELD_VEHICLE, 0, 0,
                         "the eigenvectors of the damped vehicle have the "
                         "condition number %.3g (at most %g is accepted): a "
                         "mode is damped too near critically for decaying "
                         "harmonics to represent it accurately",
                         rcond > 0 ? 1.0 / rcond : INFINITY,
                         PH_DAMPING_MAX_CONDITION);
        goto done;
    }
    for (size_t s = 0; s < m; s++)
        for (size_t j = 0; j < n; j++) {
            X[(n + j) + s * N] = in->BK[j * m + s];
            X[(n + j) + (m + s) * N] = in->BC[j * m + s];
        }
    info = LAPACKE_zgetrs(LAPACK_COL_MAJOR, 'N', ln, (lapack_int)(2 * m), V, ln,
                          ipiv, X, ln);
    if (info != 0) {
        st = error_fail(pb, PH_E_INTERNAL, NULL, "zgetrs failed (info %d)",
                        (int)info);
        goto done;
    }
    for (size_t k = 0; k < count; k++) {
        size_t c = col[k];

        for (size_t s = 0; s < m; s++) {
            wk[k * m + s] = X[c + s * N];
            wc[k * m + s] = X[c + (m + s) * N];
        }
    }
    *out = sorted(count, m, lambda, mult, gv, wk, wc);
    if (*out == NULL)
        st = error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    else
        (*out)->condition = 1.0 / rcond;
done:
    free(Q);
    free(wr);
    free(wi);
    free(vr);
    free(V);
    free(X);
    free(lambda);
    free(mult);
    free(gv);
    free(wk);
    free(wc);
    free(ipiv);
    free(col);
    return st;
}

static bool damped_finite(const struct ph_damped *dd)
{
    size_t cm = dd->count * dd->m;

    for (size_t k = 0; k < dd->count; k++)
        if (!isfinite(creal(dd->lambda[k])) || !isfinite(cimag(dd->lambda[k])))
            return false;
    for (size_t i = 0; i < cm; i++)
        if (!isfinite(creal(dd->gv[i])) || !isfinite(cimag(dd->gv[i])) ||
            !isfinite(creal(dd->wk[i])) || !isfinite(cimag(dd->wk[i])) ||
            !isfinite(creal(dd->wc[i])) || !isfinite(cimag(dd->wc[i])))
            return false;
    return isfinite(dd->nonproportionality);
}

ph_status damping_decompose_with(const struct ph_vehicle *v,
                                 const struct ph_modal *md, const double *C,
                                 const double *cint,
                                 enum ph_damping_method method,
                                 struct ph_damped **out, struct ph_problem *pb)
{
    struct modal_inputs in;
    struct ph_damped *dd = NULL;
    ph_status st;

    *out = NULL;
    if (inputs_build(v, md, C, cint, &in) != PH_OK)
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    st = method == PH_DAMPING_MODAL ? modal_method(md, &in, &dd, pb)
                                    : exact_method(md, &in, &dd, pb);
    if (st == PH_OK) {
        dd->method = method;
        dd->n = md->n;
        dd->nonproportionality = nonproportionality(&in);
        memcpy(dd->cint, cint, md->m * md->m * sizeof(double));
        if (!damped_finite(dd)) {
            damping_free(dd);
            dd = NULL;
            st = error_fault(pb, PH_E_LIMIT, PH_FIELD_VEHICLE, 0, 0,
                             "the damped modes overflow double precision: the "
                             "masses, stiffnesses and dampings are out of "
                             "proportion");
        }
    }
    inputs_free(&in);
    *out = dd;
    return st;
}

ph_status damping_decompose(const struct ph_vehicle *v,
                            const struct ph_modal *md, struct ph_damped **out,
                            struct ph_problem *pb)
{
    double *C = malloc(v->n * v->n * sizeof(double));
    ph_status st;

    *out = NULL;
    if (C == NULL)
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    vehicle_damping(v, C);
    st = damping_decompose_with(v, md, C, v->Cint, v->method, out, pb);
    free(C);
    return st;
}

struct ph_damped *damping_undamped(const struct ph_modal *md)
{
    size_t n = md->n, m = md->m;
    struct ph_damped *dd = damped_alloc(n, m);

    if (dd == NULL)
        return NULL;
    dd->method = PH_DAMPING_EXACT;
    dd->n = n;
    dd->condition = 1.0;
    for (size_t j = 0; j < n; j++) {
        double w = md->omega[j], s = 1.0 / sqrt(md->modal_mass[j]);

        dd->lambda[j] = I * w;
        dd->mult[j] = 2.0;
        for (size_t p = 0; p < m; p++) {
            double bk = md->ak[j * m + p] * s;

            dd->gv[j * m + p] = 2.0 * bk;
            dd->wk[j * m + p] = bk / (2.0 * I * w);
            dd->wc[j * m + p] = 0.0;
        }
    }
    return dd;
}

void damping_coefficients(const struct ph_modal *md, const struct ph_road *road,
                          double v, double width, double complex *d,
                          double *t_free)
{
    const struct ph_damped *dd = md->damped;
    size_t m = md->m;
    double ext = road_extent(road, width), t0 = ext / v;

    for (size_t k = 0; k < dd->count; k++) {
        double complex l = dd->lambda[k], sum = 0.0, q;
        const double complex *wk = dd->wk + k * m, *wc = dd->wc + k * m;

        for (size_t s = 0; s < m; s++) {
            double lag = (md->l_max - md->l[s]) / v;
            double complex w = wk[s] + l * wc[s];

            sum += lag == 0.0 ? w : w * cexp(l * lag);
        }
        q = irregularity_road_laplace_at(road, l, v, width, t0) / l * sum;
        if (cimag(l) == 0.0)
            q = creal(q);
        for (size_t p = 0; p < m; p++)
            d[k * m + p] = -dd->gv[k * m + p] * q; /* F = -F_c */
    }
    if (t_free != NULL)
        *t_free = (ext + md->l_max) / v;
}

double damping_decompose_cost(size_t n, enum ph_damping_method method)
{
    double N = 2.0 * (double)n;

    /* The modal method's work is that of the undamped decomposition, which
     * is not counted either. */
    return method == PH_DAMPING_EXACT ? N * N * N : 0.0;
}

/*
 * test_modal: the modal decomposition (docs/model.md section 2) by its defining
 * properties on every test vehicle, Lemma 1 as docs/model.md corrects it, the
 * static loads (section 5), repeated frequencies, and the refusals.
 */
#include <criterion/criterion.h>
#include <criterion/parameterized.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "potholed/coefficients.h"
#include "potholed/modal.h"
#include "json/pointer.h"

static double *supported(const struct ph_vehicle *v)
{
    size_t n = v->n;
    double *K = malloc(n * n * sizeof(double));

    cr_assert_not_null(K);
    vehicle_supported_stiffness(v, K);
    return K;
}

static double mat_max(const double *a, size_t count)
{
    double mx = 0.0;

    for (size_t i = 0; i < count; i++)
        mx = fmax(mx, fabs(a[i]));
    return mx;
}

ParameterizedTestParameters(modal, properties)
{
    static enum fx_kind kinds[] = {FX_QUARTER, FX_HALF, FX_TRIDEM,
                                   FX_MATRICES8};

    return cr_make_param_array(enum fx_kind, kinds, 4);
}

/* K phi = w^2 M phi, unit norm, the sign convention, M- and
 * K-orthogonality, ascending order, the definitions of m~, k~ and A. */
ParameterizedTest(enum fx_kind *k, modal, properties)
{
    struct ph_vehicle v;
    struct ph_modal md;
    double *K;
    size_t n, m;
    double kmax, mmax;

    fx_vehicle(*k, &v);
    fx_modal(&v, &md);
    K = supported(&v);
    n = md.n;
    m = md.m;
    kmax = mat_max(K, n * n);
    mmax = mat_max(v.M, n * n);
    for (size_t j = 0; j < n; j++) {
        const double *phi = md.shape + j * n;
        double norm = 0.0, big = 0.0, w2 = md.omega[j] * md.omega[j];
        size_t first = 0;

        if (j > 0)
            cr_expect_geq(md.omega[j], md.omega[j - 1]);
        cr_expect_gt(md.omega[j], 0.0);
        cr_expect_leq(fx_rel(md.frequency_hz[j], md.omega[j] / (2 * M_PI)),
                      1e-15);
        for (size_t i = 0; i < n; i++) {
            double r = 0.0;

            for (size_t c = 0; c < n; c++)
                r += (K[i * n + c] - w2 * v.M[i * n + c]) * phi[c];
            /* Backward error of dsygvd: a few ulps of ||K|| + w^2 ||M||. */
            cr_expect_leq(fabs(r), 1e-12 * (kmax + w2 * mmax) * (double)n,
                          "mode %zu row %zu residual %g", j, i, r);
            norm += phi[i] * phi[i];
            big = fmax(big, fabs(phi[i]));
        }
        cr_expect_leq(fabs(sqrt(norm) - 1.0), 1e-14);
        while (fabs(phi[first]) < big * (1 - 1e-6))
            first++;
        cr_expect_gt(phi[first], 0.0, "mode %zu: sign convention", j);
        for (size_t l = 0; l < n; l++) {
            const double *psi = md.shape + l * n;
            double mjl = 0.0, kjl = 0.0;

            for (size_t a = 0; a < n; a++)
                for (size_t b = 0; b < n; b++) {
                    mjl += phi[a] * v.M[a * n + b] * psi[b];
                    kjl += phi[a] * K[a * n + b] * psi[b];
                }
            if (l == j) {
                cr_expect_leq(fx_rel(mjl, md.modal_mass[j]), 1e-13);
                cr_expect_leq(fx_rel(kjl, md.modal_stiffness[j]), 1e-13);
                cr_expect_leq(fx_rel(kjl / mjl, w2), 1e-12);
            } else {
                cr_expect_leq(fabs(mjl), 1e-12 * mmax);
                cr_expect_leq(fabs(kjl), 1e-11 * kmax);
            }
        }
        /* A = K~^-1 phi^T Sv^T Kint (eq. 7). */
        for (size_t p = 0; p < m; p++) {
            double s = 0.0;

            for (size_t i = 0; i < n; i++)
                for (size_t q = 0; q < m; q++)
                    s += phi[i] * v.Sv[q * n + i] * v.Kint[q * m + p];
            cr_expect_leq(
                fabs(md.scaling[j * m + p] - s / md.modal_stiffness[j]),
                1e-14 * mat_max(md.scaling, n * m));
            cr_expect_leq(fabs(md.ak[j * m + p] - s),
                          1e-14 * mat_max(md.ak, n * m));
        }
    }
    free(K);
    modal_free(&md);
    vehicle_free(&v);
}

/* Kint Sv K^-1 Sv^T Kint by LU (dgesv), not the engine's Cholesky. */
static double lemma_by_lu(const struct ph_vehicle *v)
{
    size_t n = v->n, m = v->m;
    double *K = supported(v), *B = calloc(n * m, sizeof(double));
    double *R = calloc(m * m, sizeof(double)), num = 0, den = 0;
    lapack_int *piv = malloc(n * sizeof(lapack_int));

    cr_assert(B && R && piv);
    for (size_t i = 0; i < n; i++)
        for (size_t p = 0; p < m; p++)
            for (size_t q = 0; q < m; q++)
                B[i * m + p] += v->Sv[q * n + i] * v->Kint[q * m + p];
    {
        double *X = malloc(n * m * sizeof(double));

        cr_assert_not_null(X);
        memcpy(X, B, n * m * sizeof(double));
        cr_assert_eq(LAPACKE_dgesv(LAPACK_ROW_MAJOR, (lapack_int)n,
                                   (lapack_int)m, K, (lapack_int)n, piv, X,
                                   (lapack_int)m),
                     0);
        for (size_t p = 0; p < m; p++)
            for (size_t q = 0; q < m; q++)
                for (size_t i = 0; i < n; i++)
                    R[p * m + q] += B[i * m + p] * X[i * m + q];
        free(X);
    }
    for (size_t i = 0; i < m * m; i++) {
        num = fmax(num, fabs(R[i] - v->Kint[i]));
        den = fmax(den, fabs(v->Kint[i]));
    }
    free(K);
    free(B);
    free(R);
    free(piv);
    return num / den;
}

Test(modal, lemma_holds_for_statically_determinate_vehicles)
{
    enum fx_kind kinds[] = {FX_QUARTER, FX_HALF};

    for (size_t i = 0; i < 2; i++) {
        struct ph_vehicle v;
        struct ph_modal md;

        fx_vehicle(kinds[i], &v);
        fx_modal(&v, &md);
        /* A check of the whole decomposition: near machine precision. */
        cr_expect_lt(md.lemma_residual, 1e-12, "%g", md.lemma_residual);
        cr_expect_lt(md.lemma_direct, 1e-12);
        cr_expect_lt(lemma_by_lu(&v), 1e-12);
        cr_expect(md.statically_determinate);
        modal_free(&md);
        vehicle_free(&v);
    }
}

Test(modal, lemma_fails_as_predicted_for_the_others)
{
    enum fx_kind kinds[] = {FX_TRIDEM, FX_MATRICES8};

    for (size_t i = 0; i < 2; i++) {
        struct ph_vehicle v;
        struct ph_modal md;
        double lu;

        fx_vehicle(kinds[i], &v);
        fx_modal(&v, &md);
        lu = lemma_by_lu(&v);
        /* A property of the vehicle, not a rounding error. */
        cr_expect_gt(md.lemma_residual, 1e-3, "%g", md.lemma_residual);
        cr_expect(!md.statically_determinate);
        cr_expect_leq(fx_rel(md.lemma_residual, lu), 1e-9,
                      "decomposition %.17g, LU solve %.17g", md.lemma_residual,
                      lu);
        cr_expect_leq(fx_rel(md.lemma_direct, lu), 1e-9);
        modal_free(&md);
        vehicle_free(&v);
    }
}

Test(modal, static_loads_carry_the_weight)
{
    for (int k = 0; k < FX_NKINDS; k++) {
        struct ph_vehicle v;
        struct ph_modal md;
        double weight = 0.0, sum = 0.0;

        fx_vehicle((enum fx_kind)k, &v);
        fx_modal(&v, &md);
        for (size_t i = 0; i < v.n; i++)
            if (v.gravity[i])
                weight += PH_GRAVITY * v.M[i * v.n + i];
        cr_assert_not_null(md.static_forces);
        for (size_t p = 0; p < md.m; p++) {
            cr_expect_gt(md.static_forces[p], 0.0);
            sum += md.static_forces[p];
        }
        cr_expect_leq(fx_rel(sum, weight), 1e-12, "kind %d: %g vs %g", k, sum,
                      weight);
        modal_free(&md);
        vehicle_free(&v);
    }
}

Test(modal, half_car_static_loads_split_evenly)
{
    struct ph_vehicle v;
    struct ph_modal md;

    fx_half_car(&v);
    fx_modal(&v, &md);
    for (size_t p = 0; p < 2; p++)
        cr_expect_leq(fx_rel(md.static_forces[p], PH_GRAVITY * 20000), 1e-12);
    modal_free(&md);
    vehicle_free(&v);
}

/*
 * Two identical, uncoupled quarter cars: every frequency is repeated
 * exactly, the individual modes are any rotation in their eigenspace, but
 * a harmonic's sum is unique: each contact sees the single quarter car's
 * coefficients.
 */
Test(modal, repeated_frequencies_give_unique_harmonics)
{
    struct ph_vehicle q, two;
    struct ph_modal mq, m2;
    struct ph_road road = {0};
    struct ph_irregularity irr = {0};
    struct ph_problem pb;
    struct ph_query query = {0};
    struct ph_result rq, r2;

    fx_quarter_car(&q, 8e6);
    cr_assert_eq(vehicle_alloc(&two, 4, 2, true), PH_OK);
    for (size_t b = 0; b < 2; b++)
        for (size_t i = 0; i < 2; i++) {
            for (size_t j = 0; j < 2; j++) {
                two.M[(2 * b + i) * 4 + 2 * b + j] = q.M[i * 2 + j];
                two.Kbar[(2 * b + i) * 4 + 2 * b + j] = q.Kbar[i * 2 + j];
            }
            two.gravity[2 * b + i] = 1;
        }
    two.Sv[0 * 4 + 1] = 1;
    two.Sv[1 * 4 + 3] = 1;
    two.Kint[0] = two.Kint[3] = q.Kint[0];
    two.l[1] = 2.5;
    fx_modal(&q, &mq);
    fx_modal(&two, &m2);
    cr_assert_eq(m2.frequency_hz[0], m2.frequency_hz[1]);

    irr.shape = PH_SHAPE_COSINE;
    irr.depth = 0.01;
    irr.width = 1.2;
    road.count = 1;
    road.items = &irr;
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(&road, &pb), PH_OK);
    query.speed = 20;
    query.tolerance = 0.0; /* only identical frequencies group */
    cr_assert_eq(coefficients_compute(&mq, &road, &query, &rq, &pb), PH_OK);
    cr_assert_eq(coefficients_compute(&m2, &road, &query, &r2, &pb), PH_OK);
    cr_assert_eq(r2.nharm, 2);
    for (size_t h = 0; h < 2; h++) {
        cr_expect_eq(r2.harmonics[h].nmodes, 2);
        for (size_t p = 0; p < 2; p++)
            /* Rounding in the rotated eigenspace: 1e-10. */
            cr_expect_leq(fx_rel(r2.harmonics[h].coefficients[p],
                                 rq.harmonics[h].coefficients[0]),
                          1e-10, "harmonic %zu contact %zu", h, p);
    }
    coefficients_free(&rq);
    coefficients_free(&r2);
    modal_free(&mq);
    modal_free(&m2);
    vehicle_free(&q);
    vehicle_free(&two);
}

static ph_status decompose(struct ph_vehicle *v, struct ph_problem *pb)
{
    struct ph_modal md = {0};
    ph_status st;

    error_problem_init(pb);
    st = vehicle_validate(v, pb);
    if (st == PH_OK)
        st = modal_decompose(v, &md, pb);
    if (st == PH_OK)
        modal_free(&md);
    else
        cr_expect_null(md.omega, "failure must leave the output zeroed");
    return st;
}

Test(modal, a_single_axle_rigid_body_is_a_mechanism)
{
    const struct ph_axle ax = {0.5, 2000, 4e6, 1.2e7};
    struct ph_vehicle_limits lim = {200, 64};
    struct ph_vehicle v;
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(vehicle_rigid_body(36000, 144000, &ax, 1, &lim, &v, &pb),
                 PH_OK);
    cr_expect_eq(decompose(&v, &pb), PH_E_STIFFNESS_NOT_SPD);
    pointer_resolve(&pb, false);
    cr_expect_str_eq(pb.items[0].pointer, "/vehicle");
    vehicle_free(&v);
}

Test(modal, a_vehicle_off_the_ground_is_refused)
{
    struct ph_vehicle v;
    struct ph_problem pb;

    /* A tyre under nothing: the two masses are joined by the suspension
     * spring but the contact sees neither, so K = Kbar is singular. */
    fx_quarter_car(&v, 8e6);
    v.Sv[1] = 0.0;
    cr_expect_eq(decompose(&v, &pb), PH_E_STIFFNESS_NOT_SPD);
    vehicle_free(&v);
}

Test(modal, mass_not_positive_definite_is_refused)
{
    struct ph_vehicle v;
    struct ph_problem pb;

    fx_quarter_car(&v, 8e6);
    v.M[0] = v.M[3] = 1000;
    v.M[1] = v.M[2] = 2000; /* symmetric, indefinite */
    cr_expect_eq(decompose(&v, &pb), PH_E_MASS_NOT_SPD);
    pointer_resolve(&pb, false);
    cr_expect_str_eq(pb.items[0].pointer, "/vehicle/mass");
    vehicle_free(&v);
}

/* modal_decompose itself maps dsygvd's info > n (M not positive definite)
 * to the caller's error even when vehicle_validate was skipped. */
Test(modal, dsygvd_info_above_n_is_the_callers_error)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_problem pb;

    fx_quarter_car(&v, 8e6);
    v.M[3] = -4000;
    error_problem_init(&pb);
    cr_expect_eq(modal_decompose(&v, &md, &pb), PH_E_MASS_NOT_SPD);
    cr_expect_eq(error_http_status(pb.code), 422);
    vehicle_free(&v);
}

Test(modal, decomposition_does_not_touch_the_vehicle)
{
    struct ph_vehicle v, w;
    struct ph_modal md;

    fx_matrices8(&v);
    fx_matrices8(&w);
    fx_modal(&v, &md);
    cr_expect_eq(memcmp(v.M, w.M, 64 * sizeof(double)), 0);
    cr_expect_eq(memcmp(v.Kbar, w.Kbar, 64 * sizeof(double)), 0);
    cr_expect_eq(memcmp(v.Kint, w.Kint, 16 * sizeof(double)), 0);
    cr_expect_gt(md.bytes, 8 * 8 * sizeof(double));
    modal_free(&md);
    vehicle_free(&v);
    vehicle_free(&w);
}

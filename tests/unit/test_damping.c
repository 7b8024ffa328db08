/*
 * test_damping: the damped decomposition and its coefficients (docs/model.md
 * section 6, src/engine/damping.c), checked by properties that need no oracle:
 *
 *   - the undamped limit: C = 0 through the damped code path, both methods,
 *     gives the undamped eigenvalues i w_j and the undamped c_jp of
 * docs/model.md section 4 to 1e-12; a tiny damping moves them continuously (the
 *     difference shrinks in proportion to the damping);
 *   - proportional damping, C = a M + b K: the modal method equals the
 *     exact one to 1e-9 and the nonproportionality is zero to rounding;
 *   - non-proportional damping: the modal method's error against the exact
 *     one is reported, and it grows with the nonproportionality;
 *   - the eigenvalues solve det(lambda^2 M + lambda C + K) = 0;
 *   - a critically damped mode is refused as ill-conditioned, an
 *     over-damped one gives two real eigenvalues (frequency 0).
 *
 * The agreement with the time-domain oracle is in test_oracle_damped.c.
 */
#include <criterion/criterion.h>
#include <criterion/logging.h>
#include <criterion/parameterized.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "potholed/coefficients.h"
#include "potholed/damping.h"
#include "potholed/engine.h"

static const double PX[] = {0.0, 0.2, 0.5, 0.8, 1.1, 1.4};
static const double PR[] = {0.0, -0.01, -0.025, -0.02, -0.008, 0.0};

enum road_kind { POTHOLE, BUMP, PROFILE, SEQUENCE, NROADS };

static void build_road(enum road_kind k, struct ph_road *road)
{
    struct ph_problem pb;

    memset(road, 0, sizeof(*road));
    road->count = k == SEQUENCE ? 2 : 1;
    road->items = calloc(road->count, sizeof(*road->items));
    cr_assert_not_null(road->items);
    switch (k) {
    case POTHOLE:
        road->items[0] = fx_shaped(PH_SHAPE_COSINE, 0.02, 1.0, 0.0);
        break;
    case BUMP:
        road->items[0] = fx_shaped(PH_SHAPE_HALF_SINE, -0.03, 0.6, 0.0);
        break;
    case PROFILE:
        road->items[0].shape = PH_SHAPE_PROFILE;
        road->items[0].npoints = 6;
        road->items[0].x = malloc(sizeof(PX));
        road->items[0].r = malloc(sizeof(PR));
        cr_assert(road->items[0].x && road->items[0].r);
        memcpy(road->items[0].x, PX, sizeof(PX));
        memcpy(road->items[0].r, PR, sizeof(PR));
        break;
    case SEQUENCE:
    case NROADS:
        road->items[0] = fx_shaped(PH_SHAPE_COSINE, 0.01, 0.8, 0.0);
        road->items[1] = fx_shaped(PH_SHAPE_HALF_SINE, -0.02, 0.5, 2.5);
        break;
    }
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(road, &pb), PH_OK);
}

/* The damped decomposition of v with the damping C, cint given. */
static struct ph_damped *decompose_with(const struct ph_vehicle *v,
                                        const struct ph_modal *md,
                                        const double *C, const double *cint,
                                        enum ph_damping_method method)
{
    struct ph_problem pb;
    struct ph_damped *dd = NULL;

    error_problem_init(&pb);
    cr_assert_eq(damping_decompose_with(v, md, C, cint, method, &dd, &pb),
                 PH_OK, "%s", pb.detail);
    return dd;
}

/* d of md with the damped part dd (a shallow copy of md carries it). */
static double complex *damped_coefficients(const struct ph_modal *md,
                                           struct ph_damped *dd,
                                           const struct ph_road *road, double v,
                                           double *t_free)
{
    struct ph_modal view = *md;
    double complex *d = malloc(dd->count * md->m * sizeof(*d));

    cr_assert_not_null(d);
    view.damped = dd;
    damping_coefficients(&view, road, v, 0.0, d, t_free);
    return d;
}

/* F_p(t_free + tau) = sum_k Re[d_kp e^{lambda_k tau}]. */
static double force_after(const struct ph_damped *dd, const double complex *d,
                          size_t m, size_t p, double tau)
{
    double f = 0.0;

    for (size_t k = 0; k < dd->count; k++)
        f += creal(d[k * m + p] * cexp(dd->lambda[k] * tau));
    return f;
}

/*
 * The largest difference of the forces of two damped decompositions over
 * [t_free, t_free + window] (400 samples), relative to the largest force of
 * the first.
 */
static double force_gap(const struct ph_damped *a, const double complex *da,
                        const struct ph_damped *b, const double complex *db,
                        size_t m, double window)
{
    double gap = 0.0, peak = 0.0;

    for (size_t p = 0; p < m; p++)
        for (int i = 0; i <= 400; i++) {
            double tau = window * i / 400.0;
            double fa = force_after(a, da, m, p, tau);
            double fb = force_after(b, db, m, p, tau);

            gap = fmax(gap, fabs(fa - fb));
            peak = fmax(peak, fabs(fa));
        }
    return gap / peak;
}

/* ---- the undamped limit -------------------------------------------------- */

struct limit_case {
    enum fx_kind vehicle;
    enum road_kind road;
    enum ph_damping_method method;
};

ParameterizedTestParameters(damping, zero_damping_is_the_undamped_vehicle)
{
    static struct limit_case cases[FX_NKINDS * NROADS * 2];
    size_t c = 0;

    for (int v = 0; v < FX_NKINDS; v++)
        for (int r = 0; r < NROADS; r++)
            for (int k = 0; k < 2; k++)
                cases[c++] =
                    (struct limit_case){(enum fx_kind)v, (enum road_kind)r,
                                        (enum ph_damping_method)k};
    return cr_make_param_array(struct limit_case, cases, c);
}

/*
 * C = 0 through the damped path: lambda_k = i w_k and d_k = c_k (the
 * conjugate pair counted twice is the undamped mode's cos form) to 1e-12
 * of the largest coefficient of the contact, and to 1e-10 of each one
 * above 1e-3 of it (a coefficient the road barely excites has only the
 * absolute accuracy of the others).
 */
ParameterizedTest(struct limit_case *tc, damping,
                  zero_damping_is_the_undamped_vehicle)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct ph_damped *dd;
    double *C, *cint, tf_u, tf_d, speed = 15.0;
    double complex *c, *d;
    size_t n, m;

    fx_vehicle(tc->vehicle, &v);
    fx_modal(&v, &md);
    build_road(tc->road, &road);
    n = md.n;
    m = md.m;
    C = calloc(n * n, sizeof(double));
    cint = calloc(m * m, sizeof(double));
    c = malloc(n * m * sizeof(*c));
    cr_assert(C && cint && c);
    dd = decompose_with(&v, &md, C, cint, tc->method);
    cr_assert_eq(dd->count, n, "C = 0 has n conjugate pairs");
    cr_expect_eq(dd->nonproportionality, 0.0);
    coefficients_modal(&md, &road, speed, 0.0, c, &tf_u);
    d = damped_coefficients(&md, dd, &road, speed, &tf_d);
    cr_assert_eq(tf_u, tf_d);
    for (size_t p = 0; p < m; p++) {
        double cmax = 0.0, worst = 0.0;

        for (size_t j = 0; j < n; j++)
            cmax = fmax(cmax, cabs(c[j * m + p]));
        for (size_t j = 0; j < n; j++)
            worst = fmax(worst, cabs(d[j * m + p] - c[j * m + p]) / cmax);
        cr_log_info("vehicle %d road %d method %d contact %zu: largest "
                    "difference %.2e of the largest coefficient",
                    tc->vehicle, tc->road, tc->method, p, worst);
        for (size_t j = 0; j < n; j++) {
            double complex e = c[j * m + p], g = d[j * m + p];

            cr_expect_eq(creal(dd->lambda[j]), 0.0);
            cr_expect_leq(fabs(cimag(dd->lambda[j]) - md.omega[j]),
                          1e-13 * md.omega[j], "mode %zu: %.17g vs %.17g", j,
                          cimag(dd->lambda[j]), md.omega[j]);
            cr_expect_leq(cabs(g - e), 1e-12 * cmax,
                          "method %d mode %zu contact %zu: %.17g%+.17gi vs "
                          "%.17g%+.17gi",
                          tc->method, j, p, creal(g), cimag(g), creal(e),
                          cimag(e));
            if (cabs(e) >= 1e-3 * cmax)
                cr_expect_leq(cabs(g - e), 1e-10 * cabs(e));
        }
    }
    free(C);
    free(cint);
    free(c);
    free(d);
    damping_free(dd);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/*
 * A damping eps times the realistic one moves the coefficients by O(eps):
 * the force after the passage differs from the undamped one by a gap that
 * shrinks in proportion (by 3 to 30 per decade), gap / eps settles (the
 * last two within 5 %), and at eps = 1e-6 the gap is below 1e-4.
 */
Test(damping, tiny_damping_is_continuous)
{
    static const double eps[] = {1e-2, 1e-3, 1e-4, 1e-5, 1e-6};
    struct ph_vehicle v, vd;
    struct ph_modal md;
    struct ph_road road;
    struct ph_damped *zero, *dd;
    double *C0, *Cd, *C, *cint, tf, prev = -1, ratio = -1;
    double complex *d0, *d;
    size_t n, m;

    fx_half_car(&v);
    fx_damped_half_car(&vd);
    fx_modal(&v, &md);
    build_road(BUMP, &road);
    n = md.n;
    m = md.m;
    C0 = calloc(n * n, sizeof(double));
    cint = calloc(m * m, sizeof(double));
    C = malloc(n * n * sizeof(double));
    cr_assert(C0 && cint && C);
    Cd = fx_supported(&vd, true);
    zero = decompose_with(&v, &md, C0, cint, PH_DAMPING_EXACT);
    d0 = damped_coefficients(&md, zero, &road, 10.0, &tf);
    for (size_t e = 0; e < sizeof(eps) / sizeof(eps[0]); e++) {
        double gap;

        for (size_t i = 0; i < n * n; i++)
            C[i] = eps[e] * Cd[i];
        for (size_t i = 0; i < m * m; i++)
            cint[i] = eps[e] * vd.Cint[i];
        dd = decompose_with(&v, &md, C, cint, PH_DAMPING_EXACT);
        d = damped_coefficients(&md, dd, &road, 10.0, &tf);
        /* One second: the half car's slowest decay at full damping is
         * about 1/s, so eps of it changes the force linearly. */
        gap = force_gap(zero, d0, dd, d, m, 1.0);
        cr_log_info("damping x %g: force gap %.3e", eps[e], gap);
        if (prev > 0) {
            cr_expect_lt(gap, prev / 3.0, "eps %g: %g, previous %g", eps[e],
                         gap, prev);
            cr_expect_gt(gap, prev / 30.0, "eps %g: %g, previous %g", eps[e],
                         gap, prev);
        }
        if (e + 1 == sizeof(eps) / sizeof(eps[0]))
            cr_expect_leq(fabs(gap / eps[e] - ratio), 0.05 * ratio,
                          "gap / eps %g, before %g", gap / eps[e], ratio);
        ratio = gap / eps[e];
        prev = gap;
        free(d);
        damping_free(dd);
    }
    cr_expect_lt(prev, 1e-4);
    free(C0);
    free(Cd);
    free(C);
    free(cint);
    free(d0);
    damping_free(zero);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
    vehicle_free(&vd);
}

/* ---- proportional and non-proportional damping ----------------------- */

ParameterizedTestParameters(damping, proportional_modal_equals_exact)
{
    static enum fx_kind kinds[] = {FX_QUARTER, FX_HALF, FX_TRIDEM,
                                   FX_MATRICES8};

    return cr_make_param_array(enum fx_kind, kinds, 4);
}

/*
 * C = a M + b K (a = 0.8 /s, b = 2e-3 s: damping ratios of some 0.05 to
 * 0.3): the modal damping is diagonal, so the modal method is exact; its
 * eigenvalues and forces equal the exact method's to 1e-9.
 */
ParameterizedTest(enum fx_kind *kind, damping, proportional_modal_equals_exact)
{
    const double a = 0.8, b = 2e-3;
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct ph_damped *ex, *mo;
    double *K, *C, *cint, tf;
    double complex *de, *dm;
    size_t n, m;

    fx_vehicle(*kind, &v);
    fx_modal(&v, &md);
    build_road(PROFILE, &road);
    n = md.n;
    m = md.m;
    K = fx_supported(&v, false);
    C = malloc(n * n * sizeof(double));
    cint = malloc(m * m * sizeof(double));
    cr_assert(C && cint);
    /* Cbar = a M + b Kbar and C_int = b K_int assemble to a M + b K. */
    for (size_t i = 0; i < n * n; i++)
        C[i] = a * v.M[i] + b * K[i];
    for (size_t i = 0; i < m * m; i++)
        cint[i] = b * v.Kint[i];
    ex = decompose_with(&v, &md, C, cint, PH_DAMPING_EXACT);
    mo = decompose_with(&v, &md, C, cint, PH_DAMPING_MODAL);
    cr_log_info("vehicle %d: nonproportionality %.3e, exact cond %.3g",
                (int)*kind, ex->nonproportionality, ex->condition);
    cr_expect_lt(ex->nonproportionality, 1e-9);
    cr_assert_eq(ex->count, mo->count);
    for (size_t k = 0; k < ex->count; k++)
        cr_expect_leq(
            cabs(ex->lambda[k] - mo->lambda[k]), 1e-9 * cabs(mo->lambda[k]),
            "lambda %zu: %g%+gi vs %g%+gi", k, creal(ex->lambda[k]),
            cimag(ex->lambda[k]), creal(mo->lambda[k]), cimag(mo->lambda[k]));
    de = damped_coefficients(&md, ex, &road, 12.0, &tf);
    dm = damped_coefficients(&md, mo, &road, 12.0, &tf);
    cr_log_info("vehicle %d: modal against exact, force gap %.2e of the peak",
                (int)*kind, force_gap(ex, de, mo, dm, m, 2.0));
    cr_expect_leq(force_gap(ex, de, mo, dm, m, 2.0), 1e-9);
    for (size_t i = 0; i < ex->count * m; i++) {
        double big = 0.0;

        for (size_t j = 0; j < ex->count * m; j++)
            big = fmax(big, cabs(de[j]));
        cr_expect_leq(cabs(de[i] - dm[i]), 1e-9 * big, "coefficient %zu", i);
    }
    free(K);
    free(C);
    free(cint);
    free(de);
    free(dm);
    damping_free(ex);
    damping_free(mo);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/*
 * C = C_p + s C_n on the half car, C_p proportional and C_n one damper at
 * the front axle only: as s grows the nonproportionality grows, and with
 * it the modal method's error against the exact one (the force after the
 * passage over 2 s, relative to its peak), which the test reports.
 */
Test(damping, modal_error_grows_with_nonproportionality)
{
    static const double scale[] = {0.0, 0.01, 0.03, 0.1, 0.3, 1.0};
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    double *K, *C, *cint, prev_err = -1, prev_np = -1, tf;
    size_t n, m;

    fx_half_car(&v);
    fx_modal(&v, &md);
    build_road(POTHOLE, &road);
    n = md.n;
    m = md.m;
    K = fx_supported(&v, false);
    C = malloc(n * n * sizeof(double));
    cint = malloc(m * m * sizeof(double));
    cr_assert(C && cint);
    for (size_t s = 0; s < sizeof(scale) / sizeof(scale[0]); s++) {
        struct ph_damped *ex, *mo;
        double complex *de, *dm;
        double err, np;
        /* The front suspension damper, along u = e_heave + 1.5 e_pitch -
         * e_axle1 (DOFs heave, pitch, axle 1, axle 2). */
        const double u[4] = {1.0, 1.5, -1.0, 0.0}, cf = 1.2e5 * scale[s];

        for (size_t i = 0; i < n; i++)
            for (size_t j = 0; j < n; j++)
                C[i * n + j] = 0.3 * v.M[i * n + j] + 1e-3 * K[i * n + j] +
                               cf * u[i] * u[j];
        for (size_t i = 0; i < m * m; i++)
            cint[i] = 1e-3 * v.Kint[i];
        ex = decompose_with(&v, &md, C, cint, PH_DAMPING_EXACT);
        mo = decompose_with(&v, &md, C, cint, PH_DAMPING_MODAL);
        de = damped_coefficients(&md, ex, &road, 10.0, &tf);
        dm = damped_coefficients(&md, mo, &road, 10.0, &tf);
        err = force_gap(ex, de, mo, dm, m, 2.0);
        np = ex->nonproportionality;
        cr_expect_eq(np, mo->nonproportionality);
        cr_log_info("front damper %8.0f N s/m: nonproportionality %.4f, "
                    "modal error %.3e",
                    cf, np, err);
        if (s == 0) {
            cr_expect_lt(np, 1e-9);
            cr_expect_lt(err, 1e-9);
        } else {
            cr_expect_gt(np, prev_np);
            cr_expect_gt(err, prev_err, "error %g after %g", err, prev_err);
        }
        prev_np = np;
        prev_err = err;
        free(de);
        free(dm);
        damping_free(ex);
        damping_free(mo);
    }
    cr_expect_gt(prev_err, 1e-3, "the strongest case must show the error");
    free(K);
    free(C);
    free(cint);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/* ---- the eigenvalues ------------------------------------------------------
 */

/* |det(l^2 M + l C + K)| over the product of its row norms (Hadamard's
 * bound), by complex LU; near zero at an eigenvalue. */
static double det_ratio(const struct ph_vehicle *v, const double *K,
                        const double *C, double complex l)
{
    size_t n = v->n;
    double complex *A = malloc(n * n * sizeof(*A)), det = 1.0;
    double bound = 1.0;

    cr_assert_not_null(A);
    for (size_t i = 0; i < n * n; i++)
        A[i] = l * l * v->M[i] + l * C[i] + K[i];
    for (size_t i = 0; i < n; i++) {
        double r = 0.0;

        for (size_t j = 0; j < n; j++)
            r += creal(A[i * n + j] * conj(A[i * n + j]));
        bound *= sqrt(r);
    }
    /* Gaussian elimination with partial pivoting. */
    for (size_t k = 0; k < n; k++) {
        size_t piv = k;

        for (size_t i = k + 1; i < n; i++)
            if (cabs(A[i * n + k]) > cabs(A[piv * n + k]))
                piv = i;
        if (piv != k) {
            for (size_t j = 0; j < n; j++) {
                double complex t = A[k * n + j];

                A[k * n + j] = A[piv * n + j];
                A[piv * n + j] = t;
            }
            det = -det;
        }
        det *= A[k * n + k];
        for (size_t i = k + 1; i < n && A[k * n + k] != 0.0; i++) {
            double complex f = A[i * n + k] / A[k * n + k];

            for (size_t j = k; j < n; j++)
                A[i * n + j] -= f * A[k * n + j];
        }
    }
    free(A);
    return cabs(det) / bound;
}

ParameterizedTestParameters(damping, eigenvalues_solve_the_quadratic_problem)
{
    static enum fx_kind kinds[] = {FX_QUARTER, FX_HALF, FX_MATRICES8};

    return cr_make_param_array(enum fx_kind, kinds, 3);
}

/* Every exact eigenvalue makes lambda^2 M + lambda C + K singular: its
 * determinant ratio is below 1e-8 of the ratio at a point 1e-3 away
 * (which is of the order of 1e-3, the determinant having a simple zero);
 * there are 2n of them counting pairs twice, their real parts negative. */
ParameterizedTest(enum fx_kind *kind, damping,
                  eigenvalues_solve_the_quadratic_problem)
{
    struct ph_vehicle v;
    struct ph_modal md;
    double *K, *C;
    size_t total = 0;

    fx_damped_vehicle(*kind, &v);
    fx_decompose(&v, &md);
    cr_assert_not_null(md.damped);
    K = fx_supported(&v, false);
    C = fx_supported(&v, true);
    for (size_t k = 0; k < md.damped->count; k++) {
        double complex l = md.damped->lambda[k];
        double r = det_ratio(&v, K, C, l);
        double off = det_ratio(&v, K, C, l * (1.0 + 1e-3));

        cr_log_info("lambda %g%+gi: ratio %.3g, 1e-3 away %.3g", creal(l),
                    cimag(l), r, off);
        cr_expect_lt(r, 1e-8 * off, "lambda %g%+gi: %g (near: %g)", creal(l),
                     cimag(l), r, off);
        cr_expect_lt(creal(l), 0.0);
        total += md.damped->mult[k] == 2.0 ? 2 : 1;
    }
    cr_expect_eq(total, 2 * v.n);
    free(K);
    free(C);
    modal_free(&md);
    vehicle_free(&v);
}

/* ---- one DOF: critical and over-damping --------------------------------- */

/* m z'' + c z' + k z on one tyre, as matrices: M = [1], Kbar = [0]. */
static void one_dof(struct ph_vehicle *v, double k, double c)
{
    cr_assert_eq(vehicle_alloc(v, 1, 1, false), PH_OK);
    cr_assert_eq(vehicle_alloc_damping(v), PH_OK);
    v->M[0] = 1.0;
    v->Sv[0] = 1.0;
    v->Kint[0] = k;
    v->Cint[0] = c;
}

Test(damping, critical_damping_is_refused_by_both_methods)
{
    for (int method = 0; method < 2; method++) {
        struct ph_vehicle v;
        struct ph_modal md;
        struct ph_problem pb;

        one_dof(&v, 4.0, 4.0); /* w = 2, c = 2 w: zeta = 1 exactly */
        v.method = (enum ph_damping_method)method;
        error_problem_init(&pb);
        cr_expect_eq(engine_validate_decompose(&v, &md, &pb),
                     PH_E_ILL_CONDITIONED, "method %d: %s", method, pb.detail);
        cr_expect_eq(error_http_status(pb.code), 422);
        cr_expect_null(md.damped);
        vehicle_free(&v);
    }
}

/*
 * zeta = 2.5 (w = 2, c = 10): the eigenvalues are the two real roots of
 * l^2 + 10 l + 4, -5 +- sqrt(21), each a harmonic of frequency 0 and
 * damping ratio 1; both methods agree (one DOF: the modal damping is the
 * damping), and the force after the passage is their sum.
 */
Test(damping, over_damping_gives_real_eigenvalues)
{
    const double l1 = -5.0 - sqrt(21.0), l2 = 4.0 / l1;
    struct ph_damped *dd[2];
    struct ph_modal md[2];
    struct ph_road road;
    double complex *d[2];
    double tf;

    build_road(BUMP, &road);
    for (int method = 0; method < 2; method++) {
        struct ph_vehicle v;

        one_dof(&v, 4.0, 10.0);
        v.method = (enum ph_damping_method)method;
        fx_decompose(&v, &md[method]);
        dd[method] = md[method].damped;
        cr_assert_eq(dd[method]->count, 2);
        /* Sorted by decay rate at frequency 0: the slow one first. */
        cr_expect_leq(cabs(dd[method]->lambda[0] - l2), 1e-14 * fabs(l2));
        cr_expect_leq(cabs(dd[method]->lambda[1] - l1), 1e-14 * fabs(l1));
        cr_expect_eq(cimag(dd[method]->lambda[0]), 0.0);
        cr_expect_eq(dd[method]->mult[0], 1.0);
        d[method] = malloc(2 * sizeof(double complex));
        cr_assert_not_null(d[method]);
        damping_coefficients(&md[method], &road, 5.0, 0.0, d[method], &tf);
        cr_expect_eq(cimag(d[method][0]), 0.0);
        vehicle_free(&v);
    }
    for (int k = 0; k < 2; k++)
        cr_expect_leq(cabs(d[0][k] - d[1][k]), 1e-12 * cabs(d[1][k]),
                      "term %d: %g vs %g", k, creal(d[0][k]), creal(d[1][k]));
    for (int method = 0; method < 2; method++) {
        free(d[method]);
        modal_free(&md[method]);
    }
    irregularity_road_free(&road);
}

/* The decomposition is cached: its bytes are counted in md.bytes. */
Test(damping, damped_bytes_are_counted)
{
    struct ph_vehicle v, u;
    struct ph_modal md, mu;

    fx_damped_matrices8(&v);
    fx_matrices8(&u);
    fx_decompose(&v, &md);
    fx_decompose(&u, &mu);
    cr_assert_not_null(md.damped);
    cr_assert_null(mu.damped);
    cr_expect_eq(md.bytes, mu.bytes + md.damped->bytes);
    cr_expect_geq(md.damped->bytes,
                  md.damped->count * 3 * md.m * sizeof(double complex));
    modal_free(&md);
    modal_free(&mu);
    vehicle_free(&v);
    vehicle_free(&u);
}

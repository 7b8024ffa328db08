/*
 * test_vehicle: the linear vehicle models of docs/model.md section 1
 * (src/engine/vehicle.c).
 *
 * The built-in models (quarter_car, rigid_body) must produce exactly the
 * matrices M, Kbar, S_v, K_int, l and the gravity flags of the contract; the
 * expected rigid-body matrices are written here entry by entry from the sums
 * over the axles, independently of the builder's outer products.  Every
 * refusal is checked for its code, its JSON pointer and a zeroed *out.
 * vehicle_validate is checked on both sides of its symmetry tolerance and
 * for every refusal it makes; vehicle_supported_stiffness against
 * Kbar + S_v^T K_int S_v summed here in long double.
 */
#include <criterion/criterion.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "potholed/vehicle.h"
#include "json/pointer.h"

static const struct ph_vehicle_limits LIM = {200, 64};

static void assert_zeroed(const struct ph_vehicle *v)
{
    struct ph_vehicle zero;

    memset(&zero, 0, sizeof(zero));
    cr_assert(memcmp(v, &zero, sizeof(zero)) == 0, "*out is not zeroed");
}

/* ------------------------------------------------------------------ */
/* quarter_car                                                          */

Test(vehicle, quarter_car_matrices)
{
    struct ph_vehicle v;
    struct ph_problem pb;
    const double ms = 36000, mu = 4000, ks = 8e6, kt = 2.4e7;
    const double M[4] = {ms, 0, 0, mu}, K[4] = {ks, -ks, -ks, ks};

    error_problem_init(&pb);
    cr_assert_eq(vehicle_quarter_car(ms, mu, ks, kt, &v, &pb), PH_OK);
    cr_assert_eq(pb.code, PH_OK);
    cr_assert_eq(pb.nerrors, 0);
    cr_assert_eq(v.n, 2);
    cr_assert_eq(v.m, 1);
    /* Copies of the inputs: exact. */
    for (int i = 0; i < 4; i++) {
        cr_assert_eq(v.M[i], M[i], "M[%d]", i);
        cr_assert_eq(v.Kbar[i], K[i], "Kbar[%d]", i);
    }
    cr_assert_eq(v.Sv[0], 0.0);
    cr_assert_eq(v.Sv[1], 1.0);
    cr_assert_eq(v.Kint[0], kt);
    cr_assert_eq(v.l[0], 0.0);
    cr_assert_not_null(v.gravity);
    cr_assert_eq(v.gravity[0], 1);
    cr_assert_eq(v.gravity[1], 1);
    cr_assert_eq(vehicle_validate(&v, &pb), PH_OK, "%s", pb.detail);
    cr_assert_eq(vehicle_max_position(&v), 0.0);
    vehicle_free(&v);
    assert_zeroed(&v);
}

static void refuse_quarter(double ms, double mu, double ks, double kt,
                           const char *pointer)
{
    struct ph_vehicle v;
    struct ph_problem pb;

    memset(&v, 0xA5, sizeof(v)); /* garbage: must come back zeroed */
    error_problem_init(&pb);
    if (vehicle_quarter_car(ms, mu, ks, kt, &v, &pb) == PH_OK) {
        vehicle_free(&v);
        cr_assert_fail("accepted, expected a refusal at %s", pointer);
    }
    cr_assert_eq(pb.code, PH_E_INVALID);
    cr_assert_eq(pb.nerrors, 1);
    pointer_resolve(&pb, false);
    cr_assert_str_eq(pb.items[0].pointer, pointer);
    assert_zeroed(&v);
}

Test(vehicle, quarter_car_refusals)
{
    static const double bad[] = {0.0, -1.0, NAN, INFINITY, -INFINITY};

    for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
        double x = bad[k];

        refuse_quarter(x, 4000, 8e6, 2.4e7, "/vehicle/sprung_mass");
        refuse_quarter(36000, x, 8e6, 2.4e7, "/vehicle/unsprung_mass");
        refuse_quarter(36000, 4000, x, 2.4e7, "/vehicle/suspension_stiffness");
        refuse_quarter(36000, 4000, 8e6, x, "/vehicle/tire_stiffness");
    }
}

Test(vehicle, quarter_car_magnitude_limit)
{
    struct ph_vehicle v;
    struct ph_problem pb;
    double big = PH_MAX_PARAMETER * (1 + 1e-15);

    /* At the limit: accepted (not physical, but finite products). */
    error_problem_init(&pb);
    cr_assert_eq(
        vehicle_quarter_car(PH_MAX_PARAMETER, 1, 1, PH_MAX_PARAMETER, &v, &pb),
        PH_OK, "%s", pb.detail);
    vehicle_free(&v);
    refuse_quarter(big, 4000, 8e6, 2.4e7, "/vehicle/sprung_mass");
    refuse_quarter(36000, 4000, 8e6, big, "/vehicle/tire_stiffness");
}

Test(vehicle, quarter_car_reports_every_bad_parameter)
{
    struct ph_vehicle v;
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(vehicle_quarter_car(36000, NAN, 8e6, -3, &v, &pb),
                 PH_E_INVALID);
    cr_assert_eq(pb.nerrors, 2);
    pointer_resolve(&pb, false);
    cr_assert_str_eq(pb.items[0].pointer, "/vehicle/unsprung_mass");
    cr_assert_str_eq(pb.items[1].pointer, "/vehicle/tire_stiffness");
    assert_zeroed(&v);
}

/* ------------------------------------------------------------------ */
/* rigid_body                                                           */

/*
 * The expected rigid-body matrices, entry by entry:
 *   Kbar[h][h] = sum ks_i, Kbar[h][p] = sum ks_i x_i,
 *   Kbar[p][p] = sum ks_i x_i^2, Kbar[h][a_i] = -ks_i,
 *   Kbar[p][a_i] = -ks_i x_i, Kbar[a_i][a_i] = ks_i, zero between axles.
 */
static void expect_rigid(const struct ph_vehicle *v, double mass,
                         double inertia, const struct ph_axle *ax, size_t k)
{
    size_t n = k + 2;
    double *E = calloc(n * n, sizeof(double));
    long double s0 = 0, s1 = 0, s2 = 0;
    double xmax = -INFINITY, kmax = 0.0;

    cr_assert_not_null(E);
    cr_assert_eq(v->n, n);
    cr_assert_eq(v->m, k);
    for (size_t i = 0; i < k; i++) {
        long double ks = ax[i].suspension_stiffness, x = ax[i].position;
        size_t a = i + 2;

        s0 += ks;
        s1 += ks * x;
        s2 += ks * x * x;
        E[0 * n + a] = E[a * n + 0] = (double)-ks;
        E[1 * n + a] = E[a * n + 1] = (double)(-ks * x);
        E[a * n + a] = (double)ks;
        xmax = fmax(xmax, ax[i].position);
    }
    E[0] = (double)s0;
    E[1] = E[n] = (double)s1;
    E[n + 1] = (double)s2;
    for (size_t i = 0; i < n * n; i++)
        kmax = fmax(kmax, fabs(E[i]));
    for (size_t r = 0; r < n; r++)
        for (size_t c = 0; c < n; c++) {
            double m = 0.0;

            if (r == c)
                m = r == 0 ? mass : r == 1 ? inertia : ax[r - 2].unsprung_mass;
            cr_assert_eq(v->M[r * n + c], m, "M[%zu][%zu]", r, c);
            /* Sums of k products in another order: 8 eps of the largest. */
            cr_assert(fabs(v->Kbar[r * n + c] - E[r * n + c]) <=
                          8 * DBL_EPSILON * kmax,
                      "Kbar[%zu][%zu] = %.17g, expected %.17g", r, c,
                      v->Kbar[r * n + c], E[r * n + c]);
        }
    for (size_t s = 0; s < k; s++) {
        for (size_t c = 0; c < n; c++)
            cr_assert_eq(v->Sv[s * n + c], c == s + 2 ? 1.0 : 0.0,
                         "Sv[%zu][%zu]", s, c);
        for (size_t c = 0; c < k; c++)
            cr_assert_eq(v->Kint[s * k + c],
                         c == s ? ax[s].tire_stiffness : 0.0, "Kint[%zu][%zu]",
                         s, c);
        /* l_s = max_j x_j - x_s, one subtraction: exact comparison. */
        cr_assert_eq(v->l[s], xmax - ax[s].position, "l[%zu]", s);
    }
    cr_assert_not_null(v->gravity);
    for (size_t c = 0; c < n; c++)
        cr_assert_eq(v->gravity[c], c == 1 ? 0 : 1, "gravity[%zu]", c);
    free(E);
}

static void build_rigid(double mass, double inertia, const struct ph_axle *ax,
                        size_t k, struct ph_vehicle *v)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(vehicle_rigid_body(mass, inertia, ax, k, &LIM, v, &pb), PH_OK,
                 "%s", pb.detail);
    cr_assert_eq(pb.nerrors, 0);
}

Test(vehicle, rigid_body_paper_half_car)
{
    const struct ph_axle ax[2] = {{1.5, 2000, 4e6, 1.2e7},
                                  {-1.5, 2000, 4e6, 1.2e7}};
    struct ph_vehicle v;
    struct ph_problem pb;

    build_rigid(36000, 144000, ax, 2, &v);
    expect_rigid(&v, 36000, 144000, ax, 2);
    /* The paper's numbers, written out: Kbar[p][p] = 2 * 4e6 * 1.5^2. */
    cr_assert_eq(v.Kbar[0], 8e6);
    cr_assert_eq(v.Kbar[1], 0.0);
    cr_assert_eq(v.Kbar[5], 1.8e7);
    cr_assert_eq(v.Kbar[1 * 4 + 2], -6e6);
    cr_assert_eq(v.Kbar[1 * 4 + 3], 6e6);
    cr_assert_eq(v.l[0], 0.0);
    cr_assert_eq(v.l[1], 3.0);
    cr_assert_eq(vehicle_max_position(&v), 3.0);
    error_problem_init(&pb);
    cr_assert_eq(vehicle_validate(&v, &pb), PH_OK, "%s", pb.detail);
    vehicle_free(&v);
}

Test(vehicle, rigid_body_three_axles)
{
    const struct ph_axle ax[3] = {{3.0, 700, 6e5, 2e6},
                                  {-1.0, 1100, 1.5e6, 3.5e6},
                                  {-2.3, 900, 1.3e6, 4.5e6}};
    struct ph_vehicle v;

    build_rigid(20000, 8e4, ax, 3, &v);
    expect_rigid(&v, 20000, 8e4, ax, 3);
    cr_assert_eq(v.l[0], 0.0);
    cr_assert_eq(v.l[1], 4.0);
    cr_assert_eq(v.l[2], 3.0 - -2.3);
    vehicle_free(&v);
}

Test(vehicle, rigid_body_unsorted_axles_measure_from_the_foremost)
{
    /* The foremost axle (x = 3) is given second. */
    const struct ph_axle ax[4] = {{-1.0, 1100, 1.5e6, 3.5e6},
                                  {3.0, 700, 6e5, 2e6},
                                  {-2.3, 900, 1.3e6, 4.5e6},
                                  {0.4, 650, 9e5, 2.8e6}};
    struct ph_vehicle v;

    build_rigid(21000, 9e4, ax, 4, &v);
    expect_rigid(&v, 21000, 9e4, ax, 4);
    cr_assert_eq(v.l[0], 4.0);
    cr_assert_eq(v.l[1], 0.0);
    cr_assert_eq(v.l[2], 3.0 - -2.3);
    cr_assert_eq(v.l[3], 3.0 - 0.4);
    cr_assert_eq(vehicle_max_position(&v), 3.0 - -2.3);
    vehicle_free(&v);
}

Test(vehicle, rigid_body_one_axle)
{
    const struct ph_axle ax[1] = {{0.7, 500, 2e5, 1e6}};
    struct ph_vehicle v;

    build_rigid(800, 300, ax, 1, &v);
    expect_rigid(&v, 800, 300, ax, 1);
    vehicle_free(&v);
}

static void refuse_rigid(double mass, double inertia, const struct ph_axle *ax,
                         size_t k, const struct ph_vehicle_limits *lim,
                         ph_status code, const char *pointer)
{
    struct ph_vehicle v;
    struct ph_problem pb;

    memset(&v, 0xA5, sizeof(v)); /* garbage: must come back zeroed */
    error_problem_init(&pb);
    if (vehicle_rigid_body(mass, inertia, ax, k, lim, &v, &pb) == PH_OK) {
        vehicle_free(&v);
        cr_assert_fail("accepted, expected code %d at %s", (int)code, pointer);
    }
    cr_assert_eq(pb.code, code, "expected code %d at %s", (int)code, pointer);
    cr_assert_geq(pb.nerrors, 1);
    pointer_resolve(&pb, false);
    cr_assert_str_eq(pb.items[0].pointer, pointer);
    assert_zeroed(&v);
}

Test(vehicle, rigid_body_refusals)
{
    static const double bad[] = {0.0, -2.0, NAN, INFINITY, -INFINITY};
    const struct ph_axle good[3] = {{1.5, 2000, 4e6, 1.2e7},
                                    {-1.5, 2000, 4e6, 1.2e7},
                                    {-2.8, 1800, 3e6, 1.1e7}};

    for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
        struct ph_axle ax[3];

        refuse_rigid(bad[k], 1e5, good, 3, &LIM, PH_E_INVALID, "/vehicle/mass");
        refuse_rigid(3e4, bad[k], good, 3, &LIM, PH_E_INVALID,
                     "/vehicle/pitch_inertia");
        memcpy(ax, good, sizeof(ax));
        ax[1].unsprung_mass = bad[k];
        refuse_rigid(3e4, 1e5, ax, 3, &LIM, PH_E_INVALID,
                     "/vehicle/axles/1/unsprung_mass");
        memcpy(ax, good, sizeof(ax));
        ax[2].suspension_stiffness = bad[k];
        refuse_rigid(3e4, 1e5, ax, 3, &LIM, PH_E_INVALID,
                     "/vehicle/axles/2/suspension_stiffness");
        memcpy(ax, good, sizeof(ax));
        ax[1].tire_stiffness = bad[k];
        refuse_rigid(3e4, 1e5, ax, 3, &LIM, PH_E_INVALID,
                     "/vehicle/axles/1/tire_stiffness");
        if (!isfinite(bad[k])) {
            memcpy(ax, good, sizeof(ax));
            ax[0].position = bad[k];
            refuse_rigid(3e4, 1e5, ax, 3, &LIM, PH_E_INVALID,
                         "/vehicle/axles/0/position");
        }
    }
}

Test(vehicle, rigid_body_magnitude_limits)
{
    const struct ph_axle lim[2] = {{PH_MAX_LENGTH, 2000, PH_MAX_PARAMETER, 1},
                                   {-PH_MAX_LENGTH, 2000, 4e6, 1.2e7}};
    struct ph_axle ax[2];
    struct ph_vehicle v;

    build_rigid(PH_MAX_PARAMETER, 1.0, lim, 2, &v);
    expect_rigid(&v, PH_MAX_PARAMETER, 1.0, lim, 2);
    cr_assert_eq(v.l[1], 2 * PH_MAX_LENGTH);
    vehicle_free(&v);
    memcpy(ax, lim, sizeof(ax));
    ax[1].position = -PH_MAX_LENGTH * (1 + 1e-15);
    refuse_rigid(3e4, 1e5, ax, 2, &LIM, PH_E_INVALID,
                 "/vehicle/axles/1/position");
    memcpy(ax, lim, sizeof(ax));
    ax[0].suspension_stiffness = PH_MAX_PARAMETER * (1 + 1e-15);
    refuse_rigid(3e4, 1e5, ax, 2, &LIM, PH_E_INVALID,
                 "/vehicle/axles/0/suspension_stiffness");
    refuse_rigid(3e4, PH_MAX_PARAMETER * (1 + 1e-15), lim, 2, &LIM,
                 PH_E_INVALID, "/vehicle/pitch_inertia");
}

Test(vehicle, rigid_body_negative_and_zero_positions_are_fine)
{
    const struct ph_axle ax[2] = {{0.0, 2000, 4e6, 1.2e7},
                                  {-3.0, 2000, 4e6, 1.2e7}};
    struct ph_vehicle v;

    build_rigid(36000, 144000, ax, 2, &v);
    expect_rigid(&v, 36000, 144000, ax, 2);
    vehicle_free(&v);
}

Test(vehicle, rigid_body_no_axles)
{
    refuse_rigid(3e4, 1e5, NULL, 0, &LIM, PH_E_INVALID, "/vehicle/axles");
}

Test(vehicle, rigid_body_limits)
{
    struct ph_axle ax[5];
    const struct ph_vehicle_limits few_contacts = {200, 4};
    const struct ph_vehicle_limits few_dofs = {6, 64};
    struct ph_vehicle v;
    struct ph_problem pb;

    for (size_t i = 0; i < 5; i++) {
        ax[i].position = 2.0 - (double)i;
        ax[i].unsprung_mass = 900;
        ax[i].suspension_stiffness = 1e6;
        ax[i].tire_stiffness = 3e6;
    }
    /* 5 contacts > 4; 5 + 2 DOFs > 6. */
    refuse_rigid(3e4, 1e5, ax, 5, &few_contacts, PH_E_LIMIT, "/vehicle/axles");
    refuse_rigid(3e4, 1e5, ax, 5, &few_dofs, PH_E_LIMIT, "/vehicle/axles");
    /* Exactly at both limits is allowed. */
    error_problem_init(&pb);
    cr_assert_eq(vehicle_rigid_body(3e4, 1e5, ax, 4, &few_dofs, &v, &pb),
                 PH_OK);
    vehicle_free(&v);
    error_problem_init(&pb);
    cr_assert_eq(vehicle_rigid_body(3e4, 1e5, ax, 4, &few_contacts, &v, &pb),
                 PH_OK);
    vehicle_free(&v);
}

/* ------------------------------------------------------------------ */
/* articulated (its matrices: test_articulated.c)                       */

static const struct ph_articulated TRUCK = {4500,  4604,  31450,
                                            16302, -2.15, 6.15};

static void truck_axles(struct ph_axle *ax, enum ph_body *on, size_t k)
{
    for (size_t i = 0; i < k; i++) {
        ax[i] = (struct ph_axle){i < 2 ? 0.5 - 3.0 * (double)i : -1.8, 750,
                                 7.5e5, 3.5e6};
        on[i] = i < 2 ? PH_BODY_TRACTOR : PH_BODY_TRAILER;
    }
}

/* The engine's own refusal (the decoder never passes a body that is
 * neither), and the limits counted as 3 + k DOFs. */
Test(vehicle, articulated_body_and_limits)
{
    struct ph_axle ax[5];
    enum ph_body on[5];
    const struct ph_vehicle_limits few_dofs = {7, 64};
    const struct ph_vehicle_limits few_contacts = {200, 4};
    struct ph_vehicle v;
    struct ph_problem pb;
    const struct ph_axle_damping none[4] = {{0, 0}, {0, 0}, {0, 0}, {0, 0}};
    char ptr[64];

    truck_axles(ax, on, 5);
    on[3] = (enum ph_body)7;
    error_problem_init(&pb);
    cr_assert_eq(vehicle_articulated(&TRUCK, ax, on, NULL, 5, &LIM, &v, &pb),
                 PH_E_INVALID);
    cr_assert_eq(pb.items[0].field, PH_FIELD_AXLE_BODY);
    cr_assert_eq(pb.items[0].index[0], 3);
    cr_assert(v.M == NULL && v.n == 0, "*out not left zeroed");
    pointer_field(PH_FIELD_AXLE_BODY, pb.items[0].index, false, ptr,
                  sizeof(ptr));
    cr_expect_str_eq(ptr, "/vehicle/axles/3/body");
    on[3] = PH_BODY_TRAILER;

    /* 5 + 3 DOFs > 7; 5 contacts > 4; 4 + 3 = 7 is allowed. */
    error_problem_init(&pb);
    cr_assert_eq(
        vehicle_articulated(&TRUCK, ax, on, NULL, 5, &few_dofs, &v, &pb),
        PH_E_LIMIT);
    cr_assert_eq(pb.items[0].field, PH_FIELD_VEHICLE_AXLES);
    error_problem_init(&pb);
    cr_assert_eq(
        vehicle_articulated(&TRUCK, ax, on, NULL, 5, &few_contacts, &v, &pb),
        PH_E_LIMIT);
    error_problem_init(&pb);
    cr_assert_eq(
        vehicle_articulated(&TRUCK, ax, on, none, 4, &few_dofs, &v, &pb), PH_OK,
        "%s", pb.detail);
    cr_expect_eq(v.n, 7);
    cr_expect_eq(v.m, 4);
    cr_expect_eq(v.model, PH_MODEL_ARTICULATED);
    /* Gravity on the tractor's heave and the axles, not the pitches. */
    cr_expect_eq(v.gravity[0], 1);
    cr_expect_eq(v.gravity[1], 0);
    cr_expect_eq(v.gravity[2], 0);
    for (size_t i = 3; i < 7; i++)
        cr_expect_eq(v.gravity[i], 1);
    /* Zero dampers are the undamped vehicle. */
    cr_expect(!vehicle_is_damped(&v));
    vehicle_free(&v);
}

/* ------------------------------------------------------------------ */
/* vehicle_validate                                                     */

static void expect_valid(const struct ph_vehicle *v)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(vehicle_validate(v, &pb), PH_OK, "%s", pb.detail);
    cr_assert_eq(pb.nerrors, 0);
}

/* Validates and frees *v, expecting `code` at `pointer`. */
static void expect_invalid(struct ph_vehicle *v, ph_status code,
                           const char *pointer)
{
    struct ph_problem pb;

    /* Non-fatal, so that *v is freed whatever happens. */
    error_problem_init(&pb);
    cr_expect_eq(vehicle_validate(v, &pb), code, "expected %d at %s: %s",
                 (int)code, pointer, pb.detail);
    cr_expect_eq(pb.code, code);
    cr_expect_eq(pb.nerrors, 1);
    pointer_resolve(&pb, false);
    cr_expect_str_eq(pb.items[0].pointer, pointer);
    vehicle_free(v);
}

static double largest(const double *a, size_t count)
{
    double mx = 0.0;

    for (size_t i = 0; i < count; i++)
        mx = fmax(mx, fabs(a[i]));
    return mx;
}

Test(vehicle, validate_accepts_the_fixtures)
{
    struct ph_vehicle v;

    fx_quarter_car(&v, 4e6);
    expect_valid(&v);
    vehicle_free(&v);
    fx_half_car(&v);
    expect_valid(&v);
    vehicle_free(&v);
    fx_tridem(&v);
    expect_valid(&v);
    vehicle_free(&v);
    fx_matrices8(&v);
    expect_valid(&v);
    vehicle_free(&v);
}

/*
 * One off-diagonal entry of each matrix moved by rel * (largest entry):
 * 1e-11 and 5e-10 are within the 1e-9 tolerance, 2e-9 and 1e-6 beyond it.
 */
Test(vehicle, validate_symmetry_tolerance)
{
    static const double inside[] = {1e-11, 5e-10};
    static const double outside[] = {2e-9, 1e-6};
    struct ph_vehicle v;

    for (size_t k = 0; k < 2; k++) {
        fx_half_car(&v);
        v.M[0 * 4 + 1] += inside[k] * largest(v.M, 16);
        expect_valid(&v);
        vehicle_free(&v);

        fx_half_car(&v);
        v.Kbar[1 * 4 + 2] += inside[k] * largest(v.Kbar, 16);
        expect_valid(&v);
        vehicle_free(&v);

        fx_half_car(&v);
        v.Kint[1 * 2 + 0] -= inside[k] * largest(v.Kint, 4);
        expect_valid(&v);
        vehicle_free(&v);
    }
    for (size_t k = 0; k < 2; k++) {
        fx_half_car(&v);
        v.M[3 * 4 + 0] += outside[k] * largest(v.M, 16);
        expect_invalid(&v, PH_E_NOT_SYMMETRIC, "/vehicle/mass");

        fx_half_car(&v);
        v.Kbar[1 * 4 + 2] += outside[k] * largest(v.Kbar, 16);
        expect_invalid(&v, PH_E_NOT_SYMMETRIC, "/vehicle/free_stiffness");

        fx_half_car(&v);
        v.Kint[0 * 2 + 1] += outside[k] * largest(v.Kint, 4);
        expect_invalid(&v, PH_E_NOT_SYMMETRIC, "/vehicle/contact_stiffness");
    }
}

Test(vehicle, validate_refuses_non_finite_entries)
{
    struct ph_vehicle v;

    fx_half_car(&v);
    v.M[5] = NAN;
    expect_invalid(&v, PH_E_INVALID, "/vehicle/mass");
    fx_half_car(&v);
    v.Kbar[3] = INFINITY;
    expect_invalid(&v, PH_E_INVALID, "/vehicle/free_stiffness");
    fx_half_car(&v);
    v.Sv[1] = NAN;
    expect_invalid(&v, PH_E_INVALID, "/vehicle/sensor");
    fx_half_car(&v);
    v.Kint[3] = -INFINITY;
    expect_invalid(&v, PH_E_INVALID, "/vehicle/contact_stiffness");
    fx_half_car(&v);
    v.l[1] = NAN;
    expect_invalid(&v, PH_E_INVALID, "/vehicle/contact_positions/1");
    fx_half_car(&v);
    v.l[1] = INFINITY;
    expect_invalid(&v, PH_E_INVALID, "/vehicle/contact_positions/1");
    /* Finite entries past PH_MAX_PARAMETER are the codec's to refuse (it
     * names the entry): a built-in model may form them, k_s x^2 of a far
     * axle, so validate accepts them. */
    fx_half_car(&v);
    v.Kbar[0] = v.Kbar[0] * 1e35;
    v.Kbar[1] = v.Kbar[4] = 0;
    expect_valid(&v);
    vehicle_free(&v);
    fx_half_car(&v);
    v.l[1] = PH_MAX_LENGTH * (1 + 1e-15);
    expect_invalid(&v, PH_E_INVALID, "/vehicle/contact_positions/1");
    fx_half_car(&v);
    v.l[1] = PH_MAX_LENGTH;
    expect_valid(&v);
    vehicle_free(&v);
}

Test(vehicle, validate_refuses_mass_not_positive_definite)
{
    struct ph_vehicle v;

    fx_half_car(&v);
    v.M[2 * 4 + 2] = -2000;
    expect_invalid(&v, PH_E_MASS_NOT_SPD, "/vehicle/mass");
    fx_half_car(&v);
    v.M[3 * 4 + 3] = 0.0;
    expect_invalid(&v, PH_E_MASS_NOT_SPD, "/vehicle/mass");
    /* Positive diagonal, but m01^2 > m00 m11 = 36000 * 144000. */
    fx_half_car(&v);
    v.M[0 * 4 + 1] = v.M[1 * 4 + 0] = 8e4;
    expect_invalid(&v, PH_E_MASS_NOT_SPD, "/vehicle/mass");
}

Test(vehicle, validate_refuses_contact_stiffness_not_positive_definite)
{
    struct ph_vehicle v;

    fx_half_car(&v);
    v.Kint[1 * 2 + 1] = 0.0; /* a contact without a tyre */
    expect_invalid(&v, PH_E_INVALID, "/vehicle/contact_stiffness");
    fx_half_car(&v);
    v.Kint[0 * 2 + 1] = v.Kint[1 * 2 + 0] = 1.3e7; /* > 1.2e7 = k_t */
    expect_invalid(&v, PH_E_INVALID, "/vehicle/contact_stiffness");
}

Test(vehicle, validate_refuses_bad_contact_positions)
{
    struct ph_vehicle v;

    /* The leading contact (l = 0) need not be the first... */
    fx_half_car(&v);
    v.l[0] = 3.0;
    v.l[1] = 0.0;
    expect_valid(&v);
    vehicle_free(&v);
    /* ...but one contact must lead. */
    fx_half_car(&v);
    v.l[0] = 0.25;
    expect_invalid(&v, PH_E_INVALID, "/vehicle/contact_positions");
    fx_half_car(&v);
    v.l[1] = -1e-3;
    expect_invalid(&v, PH_E_INVALID, "/vehicle/contact_positions/1");
    fx_matrices8(&v);
    v.l[3] = -0.5;
    expect_invalid(&v, PH_E_INVALID, "/vehicle/contact_positions/3");
}

/* ------------------------------------------------------------------ */
/* vehicle_supported_stiffness                                          */

/* K = Kbar + Sv^T Kint Sv summed here in long double; each entry must
 * match to 16 eps of the sum of the magnitudes of its terms. */
static void check_supported(const struct ph_vehicle *v)
{
    size_t n = v->n, m = v->m;
    double *K = malloc(n * n * sizeof(double));

    cr_assert_not_null(K);
    vehicle_supported_stiffness(v, K);
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < n; j++) {
            long double e = v->Kbar[i * n + j], scale = fabsl(e);

            for (size_t p = 0; p < m; p++)
                for (size_t q = 0; q < m; q++) {
                    long double t = (long double)v->Sv[p * n + i] *
                                    v->Kint[p * m + q] * v->Sv[q * n + j];

                    e += t;
                    scale += fabsl(t);
                }
            cr_assert(fabsl(K[i * n + j] - e) <= 16 * DBL_EPSILON * scale,
                      "K[%zu][%zu] = %.17g, expected %.17Lg", i, j,
                      K[i * n + j], e);
        }
    free(K);
}

Test(vehicle, supported_stiffness_matrices8)
{
    struct ph_vehicle v;

    fx_matrices8(&v);
    check_supported(&v);
    vehicle_free(&v);
}

Test(vehicle, supported_stiffness_half_car_by_hand)
{
    struct ph_vehicle v;
    double K[16];

    fx_half_car(&v);
    vehicle_supported_stiffness(&v, K);
    /* Only the axle diagonal gains k_t; the rest is Kbar. */
    for (size_t i = 0; i < 16; i++) {
        double e = v.Kbar[i] + (i == 10 || i == 15 ? 1.2e7 : 0.0);

        cr_assert_eq(K[i], e, "K[%zu]", i);
    }
    vehicle_free(&v);
}

/* Deterministic values in [-1, 1). */
static double lcg(unsigned long *s)
{
    *s = *s * 6364136223846793005UL + 1442695040888963407UL;
    return (double)(*s >> 11) / 4503599627370496.0 - 1.0;
}

Test(vehicle, supported_stiffness_dense_sensor)
{
    const size_t n = 5, m = 3;
    struct ph_vehicle v;
    unsigned long seed = 12345;

    cr_assert_eq(vehicle_alloc(&v, n, m, false), PH_OK);
    cr_assert_null(v.gravity);
    for (size_t i = 0; i < n; i++)
        for (size_t j = i; j < n; j++) {
            v.Kbar[i * n + j] = v.Kbar[j * n + i] = 1e6 * lcg(&seed);
            v.M[i * n + j] = v.M[j * n + i] = i == j ? 1e3 : 0.0;
        }
    for (size_t i = 0; i < m * n; i++)
        v.Sv[i] = lcg(&seed) + (i % 2 ? 0.0 : 0.25);
    for (size_t p = 0; p < m; p++)
        for (size_t q = p; q < m; q++)
            v.Kint[p * m + q] = v.Kint[q * m + p] =
                p == q ? 3e7 + 1e6 * lcg(&seed) : 2e6 * lcg(&seed);
    check_supported(&v);
    vehicle_free(&v);
    assert_zeroed(&v);
}

Test(vehicle, alloc_zeroes_and_free_is_idempotent)
{
    struct ph_vehicle v;

    cr_assert_eq(vehicle_alloc(&v, 3, 2, true), PH_OK);
    cr_assert_eq(v.n, 3);
    cr_assert_eq(v.m, 2);
    for (size_t i = 0; i < 9; i++)
        cr_assert(v.M[i] == 0.0 && v.Kbar[i] == 0.0);
    for (size_t i = 0; i < 6; i++)
        cr_assert_eq(v.Sv[i], 0.0);
    for (size_t i = 0; i < 4; i++)
        cr_assert_eq(v.Kint[i], 0.0);
    cr_assert(v.l[0] == 0.0 && v.l[1] == 0.0);
    cr_assert(v.gravity[0] == 0 && v.gravity[2] == 0);
    vehicle_free(&v);
    assert_zeroed(&v);
    vehicle_free(&v); /* safe on a zeroed struct */
    assert_zeroed(&v);
}

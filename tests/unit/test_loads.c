/*
 * test_loads: the tyre loads of docs/model.md sections 1, 4 and 5: the sign
 * of every reported force (the tyre's load on the road, compression
 * positive), peak_bound and rms over numerically equal frequencies, the
 * grouping of repeated frequencies, a vehicle that must stand on its
 * contacts, lift-off after and during the passage, the plausibility
 * warnings, and the static and total loads of a time history.
 */
#include <criterion/criterion.h>
#include <criterion/logging.h>
#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "potholed/coefficients.h"
#include "potholed/damping.h"
#include "potholed/engine.h"
#include "potholed/simulate.h"

static void one_road(struct ph_road *road, enum ph_shape shape, double depth,
                     double width)
{
    struct ph_problem pb;

    memset(road, 0, sizeof(*road));
    road->count = 1;
    road->items = calloc(1, sizeof(*road->items));
    cr_assert_not_null(road->items);
    road->items[0] = fx_shaped(shape, depth, width, 0.0);
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(road, &pb), PH_OK);
}

static void sim(const struct ph_modal *md, const struct ph_road *road,
                double speed, double duration, double rate, bool total,
                struct ph_sim_result *res)
{
    struct ph_sim_query q = {speed, duration, rate, total};
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(simulate_run(md, road, &q, res, &pb), PH_OK, "%s", pb.detail);
}

/* The first sample of contact p whose load is not zero. */
static double first_nonzero(const struct ph_sim_result *s, size_t p)
{
    for (size_t i = 0; i < s->samples; i++)
        if (s->force[p * s->samples + i] != 0.0)
            return s->force[p * s->samples + i];
    return 0.0;
}

/* A bump presses the tyre harder on entry (F > 0), a pothole unloads it
 * (F < 0): the reported force is the tyre's load on the road. */
Test(loads, a_bump_presses_the_tyre_a_pothole_unloads_it)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road bump, hole;
    struct ph_sim_result sb, sh;

    fx_quarter_car(&v, 8e6);
    fx_decompose(&v, &md);
    one_road(&bump, PH_SHAPE_COSINE, -0.01, 1.0);
    one_road(&hole, PH_SHAPE_COSINE, 0.01, 1.0);
    sim(&md, &bump, 10.0, 0.02, 2000.0, false, &sb);
    sim(&md, &hole, 10.0, 0.02, 2000.0, false, &sh);
    /* The first samples: about k_t times the road's rise, 2.4e7 x r. */
    cr_expect_gt(first_nonzero(&sb, 0), 0.0, "bump %g", first_nonzero(&sb, 0));
    cr_expect_lt(first_nonzero(&sh, 0), 0.0, "hole %g", first_nonzero(&sh, 0));
    /* At t = 1 ms the cosine has risen by (a/2)(1 - cos(2 pi 0.01)) =
     * 1.97e-5 m; the tyre nearly all of it (the axle has barely moved). */
    cr_expect_gt(sb.force[2], 0.9 * 2.4e7 * 0.005 * (1 - cos(2 * M_PI * 0.01)));
    cr_expect_lt(sb.force[2], 2.4e7 * 0.005 * (1 - cos(2 * M_PI * 0.01)));
    cr_expect_eq(sh.force[2], -sb.force[2]);
    simulate_free(&sb);
    simulate_free(&sh);
    irregularity_road_free(&bump);
    irregularity_road_free(&hole);
    modal_free(&md);
    vehicle_free(&v);
}

/* ------------------------------------------------------------------ */
/* A vehicle must stand (docs/model.md section 5)                       */

static ph_status rigid_decompose(double mass, double inertia,
                                 const struct ph_axle *ax, size_t k,
                                 struct ph_modal *md, struct ph_problem *pb)
{
    struct ph_vehicle_limits lim = {200, 64};
    struct ph_vehicle v;
    ph_status st;

    error_problem_init(pb);
    cr_assert_eq(vehicle_rigid_body(mass, inertia, ax, k, &lim, &v, pb), PH_OK,
                 "%s", pb->detail);
    st = engine_validate_decompose(&v, md, pb);
    vehicle_free(&v);
    return st;
}

static const struct ph_warning *find_warning(const struct ph_warnings *l,
                                             enum ph_warning_code code,
                                             size_t nth)
{
    for (size_t i = 0; i < l->count; i++)
        if (l->items[i].code == code && nth-- == 0)
            return &l->items[i];
    return NULL;
}

/* The centre of mass ahead of... behind every axle: the front axle (listed
 * first, at +3 m) would carry -W/2 and the rear one 3W/2. */
Test(loads, a_centre_of_mass_behind_every_axle_is_refused)
{
    const struct ph_axle ax[2] = {{3.0, 500, 1e6, 3e6}, {1.0, 500, 1e6, 3e6}};
    struct ph_modal md;
    struct ph_problem pb;

    cr_assert_eq(rigid_decompose(20000, 5e4, ax, 2, &md, &pb), PH_E_INVALID);
    cr_assert_eq(pb.nerrors, 1);
    cr_expect_eq(pb.items[0].field, PH_FIELD_AXLE_POSITION);
    cr_expect_eq(pb.items[0].index[0], 0);
    cr_expect_not_null(strstr(pb.items[0].message, "contact 1 would be -"),
                       "%s", pb.items[0].message);
    cr_expect_not_null(strstr(pb.items[0].message, "cannot stand"));
}

/* docs/model.md section 5: the paper's half-car body on three axles gets
 * 192.5, 172.9 and -3.5 kN; refused at the third axle. */
Test(loads, the_paper_body_on_three_axles_cannot_stand)
{
    const struct ph_axle ax[3] = {{0.3, 300, 4e6, 1.2e7},
                                  {-0.7, 300, 4e6, 1.2e7},
                                  {-9.7, 300, 4e6, 1.2e7}};
    struct ph_modal md;
    struct ph_problem pb;
    double f;

    cr_assert_eq(rigid_decompose(3.6e4, 1.44e5, ax, 3, &md, &pb),
                 PH_E_INVALID);
    cr_expect_eq(pb.items[0].field, PH_FIELD_AXLE_POSITION);
    cr_expect_eq(pb.items[0].index[0], 2);
    cr_assert_not_null(strstr(pb.items[0].message, "contact 3 would be "),
                       "%s", pb.items[0].message);
    f = strtod(strstr(pb.items[0].message, "would be ") + 9, NULL);
    cr_expect_lt(fabs(f + 3.5e3), 0.05e3, "%g", f);
}

/* The centre of mass 5 cm ahead of the front axle: the body pulls the rear
 * axle up by 20000 g 0.05 / 2 = 500 g, its own weight, so the rear tyre's
 * static load is 0 to rounding, a warning; the weight is g e^T M e. */
Test(loads, a_tyre_that_barely_touches_is_a_warning)
{
    const struct ph_axle ax[2] = {{-0.05, 500, 1e6, 3e6},
                                  {-2.05, 500, 1e6, 3e6}};
    struct ph_modal md;
    struct ph_problem pb;
    const struct ph_warning *w;

    cr_assert_eq(rigid_decompose(20000, 5e4, ax, 2, &md, &pb), PH_OK, "%s",
                 pb.detail);
    cr_expect_leq(fx_rel(md.weight, PH_GRAVITY * 21000), 1e-15);
    cr_expect_leq(fabs(md.static_forces[1]), 1e-9 * md.weight);
    w = find_warning(&md.warnings, PH_W_BARELY_TOUCHES, 0);
    cr_assert_not_null(w);
    cr_expect(w->has_contact);
    cr_expect_eq(w->contact, 1);
    cr_expect_eq(w->field, PH_FIELD_AXLE_POSITION);
    cr_expect_eq(w->index[0], 1);
    cr_expect_not_null(strstr(w->message, "contact 2"), "%s", w->message);
    cr_expect_null(find_warning(&md.warnings, PH_W_BARELY_TOUCHES, 1));
    modal_free(&md);
}

/* matrices: gravity DOFs that are not a rigid vertical translation are
 * refused at /vehicle/gravity_dofs (here an axle is left out: S_v e = 0
 * for its contact, and Kbar e != 0); a contact that would pull is refused
 * at its contact position. */
Test(loads, matrices_gravity_dofs_must_be_a_rigid_translation)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_problem pb;

    fx_matrices8(&v);
    error_problem_init(&pb);
    cr_assert_eq(engine_validate_decompose(&v, &md, &pb), PH_OK, "%s",
                 pb.detail);
    /* The static loads sum to the weight for a rigid translation. */
    cr_expect_leq(fx_rel(md.static_forces[0] + md.static_forces[1] +
                             md.static_forces[2] + md.static_forces[3],
                         md.weight),
                  1e-12);
    modal_free(&md);
    v.gravity[7] = 0;
    error_problem_init(&pb);
    cr_assert_eq(engine_validate_decompose(&v, &md, &pb), PH_E_INVALID);
    cr_expect_eq(pb.items[0].field, PH_FIELD_VEHICLE_GRAVITY_DOFS);
    vehicle_free(&v);
}

Test(loads, a_matrices_contact_that_would_pull_is_refused_at_its_position)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_problem pb;

    /* The quarter car's numbers with the body pulled up off the tyre: a
     * gravity load only on the sprung mass cannot make a contact pull, so
     * use a two-contact beam: DOFs [heave, pitch], contacts at +1 and +3
     * m from the centre of mass (l = 2 and 0). */
    cr_assert_eq(vehicle_alloc(&v, 2, 2, true), PH_OK);
    v.M[0] = 1000;
    v.M[3] = 500;
    v.Sv[0] = 1.0; /* contact 0 at +1: z + 1 t */
    v.Sv[1] = 1.0;
    v.Sv[2] = 1.0; /* contact 1 at +3 */
    v.Sv[3] = 3.0;
    v.Kint[0] = 1e6;
    v.Kint[3] = 1e6;
    v.l[0] = 2.0;
    v.l[1] = 0.0;
    v.gravity[0] = 1;
    error_problem_init(&pb);
    cr_assert_eq(engine_validate_decompose(&v, &md, &pb), PH_E_INVALID, "%s",
                 pb.detail);
    cr_expect_eq(pb.items[0].field, PH_FIELD_VEHICLE_CONTACT_POSITION);
    cr_expect_eq(pb.items[0].index[0], 1);
    vehicle_free(&v);
}

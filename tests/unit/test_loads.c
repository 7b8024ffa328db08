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

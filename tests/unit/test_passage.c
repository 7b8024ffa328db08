/*
 * test_passage: the passage's lift-off check of docs/model.md section 5
 * takes a short cut (simulate.c: a bound on the dynamic load over the
 * passage, then a Lipschitz bound between a few exact knots) and samples
 * the passage only when neither proves every total load positive.  These
 * tests sweep depths, widths, speeds, shapes and vehicles (statically
 * determinate and not, undamped, with suspension dampers only, with tyre
 * dampers) across the boundary between lifting off and not, and require
 * the short cut to agree with the full sampling exactly: the same
 * warning, the same first instant, the same smallest total where one is
 * negative, and a positive lower bound on the smallest total where none is.
 */
#include <criterion/criterion.h>
#include <criterion/logging.h>
#include <math.h>
#include <stdlib.h>

#include "engine/internal.h"
#include "fixtures.h"
#include "potholed/modal.h"

/* A validated road of one piecewise linear profile: a pothole of depth
 * `depth` and width `width` with a flat bottom (the middle third), so its
 * slope jumps at the knots. */
static void profile_road(struct ph_road *road, double depth, double width)
{
    static const double xs[4] = {0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0};
    static const double rs[4] = {0.0, -1.0, -1.0, 0.0};
    struct ph_irregularity *irr = calloc(1, sizeof(*irr));
    struct ph_problem pb;

    cr_assert_not_null(irr);
    irr->shape = PH_SHAPE_PROFILE;
    irr->npoints = 4;
    irr->x = malloc(4 * sizeof(double));
    irr->r = malloc(4 * sizeof(double));
    cr_assert(irr->x != NULL && irr->r != NULL);
    for (size_t i = 0; i < 4; i++) {
        irr->x[i] = xs[i] * width;
        irr->r[i] = rs[i] * depth;
    }
    road->count = 1;
    road->items = irr;
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(road, &pb), PH_OK, "%s", pb.detail);
}

struct tally {
    int cases, warned, quiet;
};

/* Both checks of md over road at speed, compared contact by contact. */
static void agree(const struct ph_modal *md, const struct ph_road *road,
                  double speed, const char *what, struct tally *t)
{
    size_t m = md->m;
    double t_end = (road->extent + md->l_max) / speed;
    double rate = simulate_passage_rate(md, road, speed);
    double *mf = malloc(4 * m * sizeof(double)), *ff = mf + m, *ms = ff + m,
           *fs = ms + m;

    cr_assert_not_null(mf);
    cr_assert(simulate_lift_off(md, road, speed, t_end, rate, mf, ff));
    cr_assert(simulate_passage_lift_off(md, road, speed, t_end, rate, ms, fs));
    for (size_t p = 0; p < m; p++) {
        t->cases++;
        cr_assert_eq(ff[p] >= 0.0, fs[p] >= 0.0,
                     "%s, v %g, contact %zu: sampled first %g (min %g), "
                     "short cut %g (min %g)",
                     what, speed, p, ff[p], mf[p], fs[p], ms[p]);
        if (ff[p] >= 0.0) {
            t->warned++;
            /* The same samples: the same numbers, bit for bit. */
            cr_assert_eq(ff[p], fs[p], "%s: %.17g %.17g", what, ff[p], fs[p]);
            cr_assert_eq(mf[p], ms[p], "%s: %.17g %.17g", what, mf[p], ms[p]);
        } else {
            t->quiet++;
            /* A lower bound of the sampled minimum, and positive. */
            cr_assert_gt(ms[p], 0.0, "%s: %g", what, ms[p]);
            cr_assert_leq(ms[p], mf[p] * (1.0 + 1e-12), "%s: %g above %g", what,
                          ms[p], mf[p]);
        }
    }
    free(mf);
}

/* Depths from a millimetre to 20 cm, widths from 5 cm to 3 m, speeds from
 * 5 to 40 m/s, for both shapes and a profile, potholes and bumps. */
static void sweep(const struct ph_modal *md, const char *name, struct tally *t)
{
    static const double depths[] = {0.001, 0.004, 0.01, 0.02, 0.05, 0.2};
    static const double widths[] = {0.05, 0.1, 0.3, 1.0, 3.0};
    static const double speeds[] = {5.0, 12.0, 20.0, 40.0};

    for (size_t a = 0; a < sizeof(depths) / sizeof(*depths); a++)
        for (size_t b = 0; b < sizeof(widths) / sizeof(*widths); b++)
            for (size_t c = 0; c < sizeof(speeds) / sizeof(*speeds); c++)
                for (int shape = 0; shape < 5; shape++) {
                    struct ph_road road;
                    char what[160];
                    double d = depths[a];

                    if (shape == 4)
                        profile_road(&road, d, widths[b]);
                    else
                        fx_road(&road,
                                shape % 2 ? PH_SHAPE_HALF_SINE
                                          : PH_SHAPE_COSINE,
                                shape >= 2 ? -d : d, widths[b]);
                    snprintf(what, sizeof(what), "%s, shape %d, a %g, b %g",
                             name, shape, d, widths[b]);
                    agree(md, &road, speeds[c], what, t);
                    irregularity_road_free(&road);
                }
}

static void sweep_vehicle(struct ph_vehicle *v, const char *name)
{
    struct ph_modal md;
    struct tally t = {0};

    fx_decompose(v, &md);
    sweep(&md, name, &t);
    cr_log_info("%s: %d contact cases, %d lift off, %d do not", name, t.cases,
                t.warned, t.quiet);
    /* The sweep crosses the boundary: both answers occur. */
    cr_expect_gt(t.warned, 0, "%s", name);
    cr_expect_gt(t.quiet, 0, "%s", name);
    modal_free(&md);
    vehicle_free(v);
}

Test(passage, the_short_cut_agrees_with_the_samples_undamped)
{
    struct ph_vehicle v;

    for (enum fx_kind k = 0; k < FX_NKINDS; k++) {
        fx_vehicle(k, &v);
        sweep_vehicle(&v, k == FX_QUARTER  ? "quarter car"
                          : k == FX_HALF   ? "half car"
                          : k == FX_TRIDEM ? "tridem"
                                           : "matrices8");
    }
}

Test(passage, the_short_cut_agrees_with_the_samples_damped)
{
    struct ph_vehicle v;
    struct ph_problem pb;

    fx_damped_quarter_car(&v);
    sweep_vehicle(&v, "damped quarter car");
    fx_damped_half_car(&v);
    sweep_vehicle(&v, "damped half car");
    fx_damped_matrices8(&v);
    sweep_vehicle(&v, "damped matrices8");
    /* Suspension dampers only: the knots' bound applies to a damped
     * vehicle too. */
    error_problem_init(&pb);
    cr_assert_eq(
        vehicle_quarter_car_damped(36000, 4000, 8e6, 2.4e7, 3e5, 0.0, &v, &pb),
        PH_OK, "%s", pb.detail);
    sweep_vehicle(&v, "quarter car, suspension damper only");
}

/*
 * Near the boundary: the quarter car over a 0.1 m cosine at 20 m/s lifts
 * off during the passage from some depth below the contract's 2 cm on.
 * Bisect that depth on the samples, then check both sides of it closely.
 */
Test(passage, the_short_cut_agrees_at_the_boundary)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct tally t = {0};
    double lo = 1e-4, hi = 0.02;

    fx_quarter_car(&v, 8e6);
    fx_decompose(&v, &md);
    for (int i = 0; i < 40; i++) {
        double mid = 0.5 * (lo + hi), mn, first;
        struct ph_road road;

        fx_road(&road, PH_SHAPE_COSINE, mid, 0.1);
        cr_assert(simulate_lift_off(&md, &road, 20.0, road.extent / 20.0,
                                    simulate_passage_rate(&md, &road, 20.0),
                                    &mn, &first));
        *(first >= 0.0 ? &hi : &lo) = mid;
        irregularity_road_free(&road);
    }
    for (int i = -20; i <= 20; i++) {
        struct ph_road road;

        fx_road(&road, PH_SHAPE_COSINE, (i < 0 ? lo : hi) * (1.0 + 1e-3 * i),
                0.1);
        agree(&md, &road, 20.0, "boundary", &t);
        irregularity_road_free(&road);
    }
    cr_expect_gt(t.warned, 0);
    cr_expect_gt(t.quiet, 0);
    /* The contract's own case: 2 cm lifts off, at t = 1.825 ms. */
    {
        struct ph_road road;
        double mn, first;

        fx_road(&road, PH_SHAPE_COSINE, 0.02, 0.1);
        cr_assert(simulate_passage_lift_off(
            &md, &road, 20.0, road.extent / 20.0,
            simulate_passage_rate(&md, &road, 20.0), &mn, &first));
        cr_expect_lt(fabs(first - 1.825e-3), 1e-9, "%.17g", first);
        cr_expect_lt(mn, -80e3, "%g", mn);
        irregularity_road_free(&road);
    }
    modal_free(&md);
    vehicle_free(&v);
}

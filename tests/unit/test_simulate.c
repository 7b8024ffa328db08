/*
 * test_simulate: time histories (src/engine/simulate.c) checked against the
 * engine's own closed forms and by their defining properties; the
 * comparison with the time-domain oracle is in test_oracle_damped.c.
 *
 *   - after reference_time the simulated force is the sum of the harmonics
 *     of coefficients_compute (decaying ones for a damped vehicle), to 1e-9
 *     of the peak force, for undamped, exact and modal vehicles: the two
 *     share the eigen-decomposition but nothing else (the spectra of the
 *     road against its pieces stepped through exactly);
 *   - the samples: their number and times, the value at t = 0 (the tyre
 *     damper's force on the half sine's initial slope, taken just after),
 *     the peaks;
 *   - linearity: two irregularities on top of each other give the sum of
 *     their histories; a depth twice as large, twice the forces;
 *   - the limits: more than PH_MAX_SAMPLES numbers, or more work than
 *     --max-work, is refused before any work; the decoder's refusals name
 *     their member.
 */
#include <criterion/criterion.h>
#include <criterion/logging.h>
#include <criterion/parameterized.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "potholed/damping.h"
#include "potholed/engine.h"
#include "potholed/simulate.h"
#include "json/codec.h"
#include "json/csv.h"
#include "json/pointer.h"

static void run(const struct ph_modal *md, const struct ph_road *road,
                double speed, double duration, double rate,
                struct ph_sim_result *res)
{
    struct ph_sim_query q = {speed, duration, rate, false};
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(simulate_run(md, road, &q, res, &pb), PH_OK, "%s", pb.detail);
}

struct after_case {
    enum fx_kind vehicle;
    int damped; /* 0 undamped, 1 exact, 2 modal */
    enum ph_shape shape;
};

ParameterizedTestParameters(simulate, equals_the_harmonics_after_t_free)
{
    static struct after_case cases[3 * 3 * 2];
    static const enum fx_kind kinds[3] = {FX_QUARTER, FX_HALF, FX_MATRICES8};
    size_t c = 0;

    for (int v = 0; v < 3; v++)
        for (int d = 0; d < 3; d++)
            for (int s = 0; s < 2; s++)
                cases[c++] = (struct after_case){
                    kinds[v], d, s ? PH_SHAPE_HALF_SINE : PH_SHAPE_COSINE};
    return cr_make_param_array(struct after_case, cases, c);
}

/*
 * F_p(t) = sum_h C_hp e^{-decay_h (t - t_free)} cos(2 pi f_h (t - t_free)
 * + phase_hp) for t >= t_free, with frequency_tolerance 0 (an undamped
 * harmonic of one mode is then exact) against the history at 1 kHz over
 * 3 s: within 1e-9 of the contact's peak force.
 */
ParameterizedTest(struct after_case *tc, simulate,
                  equals_the_harmonics_after_t_free)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct ph_query q = {0};
    struct ph_result r;
    struct ph_sim_result s;
    struct ph_problem pb;
    size_t m, N, after = 0;

    if (tc->damped) {
        fx_damped_vehicle(tc->vehicle, &v);
        v.method = tc->damped == 2 ? PH_DAMPING_MODAL : PH_DAMPING_EXACT;
    } else {
        fx_vehicle(tc->vehicle, &v);
    }
    fx_decompose(&v, &md);
    fx_road(&road, tc->shape, 0.02, 0.9);
    q.speed = 12.0;
    q.tolerance = 0.0;
    error_problem_init(&pb);
    cr_assert_eq(coefficients_compute(&md, &road, &q, &r, &pb), PH_OK);
    run(&md, &road, 12.0, 3.0, 1000.0, &s);
    cr_assert_eq(s.reference_time, r.reference_time);
    m = md.m;
    N = s.samples;
    for (size_t p = 0; p < m; p++) {
        double gap = 0.0, peak = s.peak_force[p];

        for (size_t i = 0; i < N; i++) {
            double tau = s.time[i] - r.reference_time, f = 0.0;

            if (tau < 0)
                continue;
            after++;
            for (size_t h = 0; h < r.nharm; h++) {
                const struct ph_harmonic *hm = &r.harmonics[h];

                f += hm->coefficients[p] * exp(-hm->decay_rate * tau) *
                     cos(2.0 * M_PI * hm->frequency_hz * tau + hm->phase[p]);
            }
            gap = fmax(gap, fabs(f - s.force[p * N + i]));
        }
        cr_expect_leq(gap, 1e-9 * peak, "vehicle %d damped %d contact %zu: %g",
                      tc->vehicle, tc->damped, p, gap / peak);
        cr_log_info("vehicle %d damped %d shape %d contact %zu: %.2e of the "
                    "peak",
                    tc->vehicle, tc->damped, tc->shape, p, gap / peak);
    }
    cr_assert_gt(after, 2000);
    simulate_free(&s);
    coefficients_free(&r);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

Test(simulate, samples_times_and_peaks)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct ph_sim_result s;

    fx_damped_half_car(&v);
    fx_decompose(&v, &md);
    fx_road(&road, PH_SHAPE_COSINE, 0.01, 1.0);
    /* 0.29 s at 100 Hz is 28.999999999999996 samples after 0: 30 in all. */
    cr_expect_eq(simulate_samples(0.29, 100.0), 30);
    cr_expect_eq(simulate_samples(10.0, 1000.0), 10001);
    cr_expect_eq(simulate_samples(0.0099, 100.0), 1);
    cr_expect_eq(simulate_samples(INFINITY, 1.0), 0);
    run(&md, &road, 10.0, 0.29, 100.0, &s);
    cr_assert_eq(s.samples, 30);
    cr_assert_eq(s.m, 2);
    for (size_t i = 0; i < s.samples; i++)
        cr_expect_eq(s.time[i], (double)i / 100.0);
    for (size_t p = 0; p < 2; p++) {
        double peak = 0.0, when = -1.0;

        for (size_t i = 0; i < s.samples; i++)
            if (fabs(s.force[p * s.samples + i]) > peak) {
                peak = fabs(s.force[p * s.samples + i]);
                when = s.time[i];
            }
        cr_expect_eq(s.peak_force[p], peak);
        cr_expect_eq(s.peak_time[p], when);
        cr_expect_gt(peak, 0.0);
    }
    /* At rest and on a cosine of zero slope at t = 0: no force. */
    cr_expect_eq(s.force[0], 0.0);
    cr_expect_eq(s.force[s.samples], 0.0);
    simulate_free(&s);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/* On a half sine the road's slope at t = 0 is -a pi v / b: the tyre damper
 * unloads the tyre at once, F(0) = c_t u'(0+) = -c_t a pi v / b (the value
 * just after the jump; F = -F_c is the tyre's load on the road). */
Test(simulate, tyre_damper_force_at_the_first_instant)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road road;
    struct ph_sim_result s;
    const double a = 0.03, b = 0.6, speed = 15.0, ct = 2e4;

    fx_damped_quarter_car(&v);
    fx_decompose(&v, &md);
    fx_road(&road, PH_SHAPE_HALF_SINE, a, b);
    run(&md, &road, speed, 0.1, 1000.0, &s);
    cr_expect_leq(fx_rel(s.force[0], -ct * a * M_PI * speed / b), 1e-14,
                  "F(0) = %.17g", s.force[0]);
    simulate_free(&s);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/* Two irregularities on top of each other (offsets equal) give the sum of
 * their histories; doubling a depth doubles the forces. */
Test(simulate, linear_in_the_road)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_road both = {0}, one, two, deep;
    struct ph_sim_result sb, s1, s2, sd;
    struct ph_problem pb;
    double peak = 0.0, gap = 0.0, gap2 = 0.0;

    fx_damped_matrices8(&v);
    fx_decompose(&v, &md);
    fx_road(&one, PH_SHAPE_COSINE, 0.02, 1.3);
    fx_road(&two, PH_SHAPE_HALF_SINE, -0.01, 0.7);
    fx_road(&deep, PH_SHAPE_COSINE, 0.04, 1.3);
    both.count = 2;
    both.items = calloc(2, sizeof(*both.items));
    cr_assert_not_null(both.items);
    both.items[0] = fx_shaped(PH_SHAPE_COSINE, 0.02, 1.3, 0.4);
    both.items[1] = fx_shaped(PH_SHAPE_HALF_SINE, -0.01, 0.7, 0.4);
    one.items[0].offset = two.items[0].offset = deep.items[0].offset = 0.4;
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(&both, &pb), PH_OK);
    run(&md, &both, 8.0, 3.0, 613.0, &sb);
    run(&md, &one, 8.0, 3.0, 613.0, &s1);
    run(&md, &two, 8.0, 3.0, 613.0, &s2);
    run(&md, &deep, 8.0, 3.0, 613.0, &sd);
    for (size_t i = 0; i < sb.samples * sb.m; i++) {
        peak = fmax(peak, fabs(sb.force[i]));
        gap = fmax(gap, fabs(sb.force[i] - s1.force[i] - s2.force[i]));
        gap2 = fmax(gap2, fabs(sd.force[i] - 2.0 * s1.force[i]));
    }
    cr_expect_leq(gap, 1e-12 * peak, "superposition: %g of %g", gap, peak);
    cr_expect_leq(gap2, 1e-12 * peak, "scaling: %g of %g", gap2, peak);
    simulate_free(&sb);
    simulate_free(&s1);
    simulate_free(&s2);
    simulate_free(&sd);
    irregularity_road_free(&both);
    irregularity_road_free(&one);
    irregularity_road_free(&two);
    irregularity_road_free(&deep);
    modal_free(&md);
    vehicle_free(&v);
}

/* ---- limits and refusals ------------------------------------------------- */

static const char QC[] =
    "{\"model\":\"quarter_car\",\"sprung_mass\":36000,\"unsprung_mass\":4000,"
    "\"suspension_stiffness\":8e6,\"tire_stiffness\":2.4e7,"
    "\"suspension_damping\":3e5}";

static ph_status decode(const char *rest, struct ph_request *rq,
                        struct ph_problem *pb)
{
    struct ph_limits lim;
    char doc[1024];

    engine_default_limits(&lim);
    snprintf(doc, sizeof(doc),
             "{\"vehicle\":%s,\"irregularity\":{\"shape\":\"cosine\","
             "\"depth\":0.01,\"width\":1.2},\"speed\":20%s}",
             QC, rest);
    error_problem_init(pb);
    return codec_decode_simulate(doc, strlen(doc), &lim, false, rq, pb);
}

Test(simulate, too_many_samples_are_refused_before_any_work)
{
    struct ph_request rq;
    struct ph_problem pb;
    struct ph_limits lim;

    engine_default_limits(&lim);
    /* The sample limit alone: at the default --max-work (5e6) the work
     * estimate binds first for a million samples (about 0.25 s here). */
    lim.max_work = 1e9;
    /* 1000000 numbers for one contact: the limit itself is accepted. */
    cr_assert_eq(decode(",\"duration\":999.999,\"sample_rate\":1000", &rq, &pb),
                 PH_OK, "%s", pb.detail);
    cr_expect_eq(simulate_samples(rq.sim.duration, rq.sim.sample_rate),
                 1000000);
    error_problem_init(&pb);
    cr_expect_eq(
        engine_check_simulate(rq.vehicle.n, rq.vehicle.m, &rq, &lim, &pb),
        PH_OK, "%s", pb.detail);
    engine_request_free(&rq);
    /* One more sample is one too many. */
    cr_assert_eq(decode(",\"duration\":1000,\"sample_rate\":1000", &rq, &pb),
                 PH_OK);
    error_problem_init(&pb);
    cr_expect_eq(
        engine_check_simulate(rq.vehicle.n, rq.vehicle.m, &rq, &lim, &pb),
        PH_E_LIMIT);
    pointer_resolve(&pb, false);
    cr_expect_str_eq(pb.items[0].pointer, "/sample_rate");
    /* The work bound applies as well. */
    lim.max_work = 1e4;
    error_problem_init(&pb);
    rq.sim.duration = 1.0;
    cr_expect_eq(
        engine_check_simulate(rq.vehicle.n, rq.vehicle.m, &rq, &lim, &pb),
        PH_E_LIMIT, "%s", pb.detail);
    engine_request_free(&rq);
}

Test(simulate, the_decoder_names_the_member_at_fault)
{
    static const struct {
        const char *rest, *pointer;
    } bad[] = {
        {",\"sample_rate\":100", "/duration"},
        {",\"duration\":1", "/sample_rate"},
        {",\"duration\":0,\"sample_rate\":100", "/duration"},
        {",\"duration\":-1,\"sample_rate\":100", "/duration"},
        {",\"duration\":2e6,\"sample_rate\":100", "/duration"},
        {",\"duration\":1,\"sample_rate\":0", "/sample_rate"},
        {",\"duration\":1,\"sample_rate\":2e9", "/sample_rate"},
        {",\"duration\":\"1\",\"sample_rate\":100", "/duration"},
        /* The compute members are taken, but checked as compute checks
         * them. */
        {",\"duration\":1,\"sample_rate\":100,\"curves\":1", "/curves"},
        {",\"duration\":1,\"sample_rate\":100,\"frequency_tolerance\":-1",
         "/frequency_tolerance"},
        {",\"duration\":1,\"sample_rate\":100,\"loads\":\"peak\"", "/loads"},
        {",\"duration\":1,\"sample_rate\":100,\"loads\":1", "/loads"},
        {",\"duration\":1,\"sample_rate\":100,\"nonsense\":1", "/nonsense"},
    };

    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        struct ph_request rq;
        struct ph_problem pb;

        cr_expect_eq(decode(bad[i].rest, &rq, &pb), PH_E_INVALID, "case %zu",
                     i);
        cr_expect_geq(pb.nerrors, 1);
        cr_expect_str_eq(pb.items[0].pointer, bad[i].pointer, "case %zu: %s", i,
                         pb.detail);
    }
}

/* A vehicle_id is a request member of the daemon's document only. */
Test(simulate, vehicle_id_only_where_allowed)
{
    struct ph_limits lim;
    struct ph_problem pb;
    struct ph_request rq;
    const char *doc =
        "{\"vehicle_id\":\"9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b"
        "883bdf029f32987\",\"irregularity\":{\"shape\":\"cosine\",\"depth\":"
        "0.01,\"width\":1.2},\"speed\":20,\"duration\":1,\"sample_rate\":10}";

    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_expect_eq(codec_decode_simulate(doc, strlen(doc), &lim, false, &rq, &pb),
                 PH_E_INVALID);
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_simulate(doc, strlen(doc), &lim, true, &rq, &pb),
                 PH_OK, "%s", pb.detail);
    cr_expect(!rq.has_vehicle);
    cr_expect_eq(rq.sim.speed, 20.0);
    cr_expect_eq(rq.sim.duration, 1.0);
    cr_expect_eq(rq.sim.sample_rate, 10.0);
    engine_request_free(&rq);
}

/* One scenario document feeds both commands: each decoder takes the other's
 * members (checked, then ignored), and "loads" picks what the forces hold. */
Test(simulate, one_scenario_document_feeds_both_decoders)
{
    static const char *const both =
        ",\"duration\":2,\"sample_rate\":1000,"
        "\"loads\":\"total\",\"frequency_tolerance\""
        ":0.01,\"curves\":{\"speed\":{\"min\":5,"
        "\"max\":30,\"points\":4}}";
    struct ph_request rq;
    struct ph_problem pb;
    struct ph_limits lim;
    char doc[1024];

    cr_assert_eq(decode(both, &rq, &pb), PH_OK, "%s", pb.detail);
    cr_expect(rq.sim.total_loads);
    cr_expect_eq(rq.sim.duration, 2.0);
    cr_expect_eq(rq.sim.sample_rate, 1000.0);
    /* The compute members leave the simulate request as it was. */
    cr_expect_eq(rq.query.tolerance, PH_DEFAULT_TOLERANCE);
    cr_expect(!rq.query.want_speed);
    engine_request_free(&rq);
    cr_assert_eq(decode(",\"duration\":2,\"sample_rate\":1000,\"loads\":"
                        "\"dynamic\"",
                        &rq, &pb),
                 PH_OK);
    cr_expect(!rq.sim.total_loads);
    engine_request_free(&rq);

    /* The compute decoder takes the simulate members too. */
    engine_default_limits(&lim);
    snprintf(doc, sizeof(doc),
             "{\"vehicle\":%s,\"irregularity\":{\"shape\":\"cosine\","
             "\"depth\":0.01,\"width\":1.2},\"speed\":20%s}",
             QC, both);
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_request(doc, strlen(doc), &lim, false, &rq, &pb),
                 PH_OK, "%s", pb.detail);
    cr_expect_eq(rq.query.tolerance, 0.01);
    cr_expect(rq.query.want_speed);
    cr_expect_eq(rq.query.speeds.points, 4);
    engine_request_free(&rq);

    /* ... checked as simulate checks them. */
    static const struct {
        const char *rest, *pointer;
    } bad[] = {
        {",\"duration\":\"2\"", "/duration"},
        {",\"duration\":-1", "/duration"},
        {",\"sample_rate\":0", "/sample_rate"},
        {",\"loads\":\"peak\"", "/loads"},
        {",\"unknown\":true", "/unknown"},
    };
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        snprintf(doc, sizeof(doc),
                 "{\"vehicle\":%s,\"irregularity\":{\"shape\":\"cosine\","
                 "\"depth\":0.01,\"width\":1.2},\"speed\":20%s}",
                 QC, bad[i].rest);
        error_problem_init(&pb);
        cr_expect_eq(
            codec_decode_request(doc, strlen(doc), &lim, false, &rq, &pb),
            PH_E_INVALID, "case %zu", i);
        cr_expect_geq(pb.nerrors, 1);
        cr_expect_str_eq(pb.items[0].pointer, bad[i].pointer, "case %zu: %s", i,
                         pb.detail);
    }
}

/* The simulate answer from a hand-filled history (the engine fills the
 * static loads, the smallest totals and the DLC after its change). */
static void hand_filled(struct ph_sim_result *r, struct ph_warning *w,
                        double *time, double *force, double *stat, double *mint,
                        double *dlc, double *peak, double *pt)
{
    memset(r, 0, sizeof(*r));
    r->m = 2;
    r->samples = 2;
    r->speed = 20;
    r->reference_time = 0.15;
    time[0] = 0;
    time[1] = 0.5;
    force[0] = 100;
    force[1] = -250.5;
    force[2] = 3;
    force[3] = 4;
    r->time = time;
    r->force = force;
    peak[0] = 250.5;
    peak[1] = 4;
    pt[0] = 0.5;
    pt[1] = 0.5;
    r->peak_force = peak;
    r->peak_time = pt;
    stat[0] = 1000;
    stat[1] = 2000;
    mint[0] = 749.5;
    mint[1] = 2003;
    dlc[0] = 0.25;
    dlc[1] = 0.5;
    r->static_forces = stat;
    r->min_total_load = mint;
    r->dynamic_load_coefficient = dlc;
    memset(w, 0, sizeof(*w));
    w->code = PH_W_LIFT_OFF;
    w->has_contact = true;
    w->contact = 0;
    w->has_time = true;
    w->time = 0.5;
    w->value = -250.5;
    snprintf(w->message, PH_WARNING_LEN, "contact 1 leaves the road");
    r->warnings.items = w;
    r->warnings.count = r->warnings.cap = 1;
}

Test(simulate, the_answer_carries_the_loads_and_the_warnings)
{
    struct ph_sim_result r;
    struct ph_sim_query q = {20, 0.5, 2, false};
    struct ph_warning w;
    double time[2], force[4], stat[2], mint[2], dlc[2], peak[2], pt[2];
    size_t len = 0;
    char *s;

    hand_filled(&r, &w, time, force, stat, mint, dlc, peak, pt);
    s = codec_encode_simulate("ab", &r, &q, false, NULL, &len);
    cr_assert_not_null(s);
    cr_expect_str_eq(
        s, "{\"vehicle_id\":\"ab\",\"contacts\":2,\"speed\":20.0,"
           "\"duration\":0.5,\"sample_rate\":2.0,\"reference_time\":0.15,"
           "\"time\":[0.0,0.5],\"loads\":\"dynamic\","
           "\"contact_forces\":[[100.0,-250.5],[3.0,4.0]],"
           "\"peak_force\":[250.5,4.0],\"peak_time\":[0.5,0.5],"
           "\"static_contact_forces\":[1000.0,2000.0],"
           "\"min_total_load\":[749.5,2003.0],"
           "\"dynamic_load_coefficient\":[0.25,0.5],"
           "\"warnings\":[{\"code\":\"lift-off\",\"message\":\"contact 1 "
           "leaves the road\",\"contact\":0,\"time\":0.5,\"value\":-250.5}]}");
    free(s);
    s = csv_encode_simulate(&r, &len);
    cr_assert_not_null(s);
    cr_expect(strncmp(s, "time [s],dynamic load c1 [N],dynamic load c2 [N]\r\n",
                      50) == 0,
              "%s", s);
    free(s);

    /* Without static loads (matrices without gravity DOFs) the three are
     * absent, and the warnings are an empty array; "total" loads. */
    r.total_loads = true;
    r.static_forces = r.min_total_load = r.dynamic_load_coefficient = NULL;
    r.warnings.count = 0;
    s = codec_encode_simulate("ab", &r, &q, false, "hit", &len);
    cr_assert_not_null(s);
    cr_expect_not_null(strstr(s, "\"loads\":\"total\""), "%s", s);
    cr_expect_null(strstr(s, "static_contact_forces"), "%s", s);
    cr_expect_null(strstr(s, "min_total_load"), "%s", s);
    cr_expect_null(strstr(s, "dynamic_load_coefficient"), "%s", s);
    cr_expect_not_null(strstr(s, "\"warnings\":[],\"cache\":\"hit\"}"), "%s",
                       s);
    free(s);
    s = csv_encode_simulate(&r, &len);
    cr_assert_not_null(s);
    cr_expect(
        strncmp(s, "time [s],total load c1 [N],total load c2 [N]\r\n", 46) == 0,
        "%s", s);
    free(s);
}

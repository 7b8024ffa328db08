/*
 * test_reduction: the equivalent oscillators and the reduction for a
 * bridge (src/engine/reduction.c, docs/model.md "Equivalent oscillators").
 *
 *   - the quarter car's oscillators sum to the vehicle: sum_j k~_j a_j^2 =
 *     K_int and sum_j m~_j a_j^2 = the total mass, to 1e-12;
 *   - those oscillators, each a mass on a spring standing on the road and
 *     integrated here by RK4, give the contact load simulate_run gives for
 *     the vehicle over the same pothole, during and after the passage;
 *   - the reduction of the paper's half car keeps the groups in the band
 *     and those above the threshold, and its shares equal the sums of the
 *     harmonics of the answer at frequency_tolerance 0 (one harmonic a
 *     group), for undamped and damped vehicles;
 *   - two identical quarter cars side by side repeat every frequency: the
 *     reduction and the oscillators work on the groups, whose sums are the
 *     single quarter car's whatever basis dsygvd chose;
 *   - the decoder refuses every bad member of "reduction" at its pointer,
 *     and the answer and the vehicle document carry the new members.
 */
#include <criterion/criterion.h>
#include <criterion/parameterized.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "pipeline/pipeline.h"
#include "potholed/engine.h"
#include "potholed/reduction.h"
#include "potholed/simulate.h"
#include "json/codec.h"
#include "json/pointer.h"

/* The paper's quarter car: 36000 kg on 4000 kg, k_s 8e6, k_t 2.4e7. */
#define QC_MS 36000.0
#define QC_MU 4000.0
#define QC_KT 2.4e7

Test(reduction, quarter_car_oscillators_sum_to_the_vehicle)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_equivalents e;
    double k = 0.0, mass = 0.0;

    fx_quarter_car(&v, 8e6);
    fx_decompose(&v, &md);
    cr_assert_eq(reduction_equivalents(&md, &e), PH_OK);
    cr_assert_eq(e.count, 2);
    cr_assert_eq(e.m, 1);
    for (size_t g = 0; g < e.count; g++) {
        cr_expect_eq(e.nmodes[g], 1);
        cr_expect_eq(e.frequency_hz[g], md.frequency_hz[e.first[g]]);
        k += e.stiffness[g];
        mass += e.mass[g];
        /* Each oscillator's own frequency is the mode's. */
        cr_expect_leq(fx_rel(sqrt(e.stiffness[g] / e.mass[g]) / (2 * M_PI),
                             e.frequency_hz[g]),
                      1e-12);
    }
    /* Lemma 1 and K^-1 S_v^T K_int = the rigid translation: both sums are
     * exact identities, so only rounding (a few ulps of the decomposition)
     * separates them. */
    cr_expect_leq(fx_rel(k, QC_KT), 1e-12, "sum k a^2 = %.17g", k);
    cr_expect_leq(fx_rel(mass, QC_MS + QC_MU), 1e-12, "sum m a^2 = %.17g",
                  mass);
    reduction_equivalents_free(&e);
    modal_free(&md);
    vehicle_free(&v);
}

/* The cosine pothole of depth a and width b at x, independently. */
static double cosine_road(double x, double a, double b)
{
    if (x <= 0 || x >= b)
        return 0.0;
    return -0.5 * a * (1.0 - cos(2.0 * M_PI * x / b));
}

/* y = [x_1, x_1', x_2, x_2', ...]: mass mj on spring kj standing on r. */
static void oscillators_rate(size_t G, const double *mass, const double *k,
                             double r, const double *y, double *dy)
{
    for (size_t g = 0; g < G; g++) {
        dy[2 * g] = y[2 * g + 1];
        dy[2 * g + 1] = -k[g] / mass[g] * (y[2 * g] - r);
    }
}

/*
 * The contact load of the quarter car simulated by the engine (the exact
 * state transition of the vehicle) against its equivalent oscillators in
 * parallel, integrated here by RK4 with a step of 1e-5 s (w dt < 1e-3 for
 * the 13 Hz axle hop: a global error near 1e-11 of the peak; the step
 * divides b/v, so r'' jumps only at step ends).  Reported load: -sum_j
 * k_j (x_j - r), compression positive.
 */
Test(reduction, one_contact_oscillators_reproduce_the_contact_load)
{
    const double a = 0.02, b = 0.5, speed = 20.0, rate = 1000.0, T = 1.5;
    const size_t per = 100; /* RK4 steps a sample */
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_equivalents e;
    struct ph_road road;
    struct ph_sim_query q = {speed, T, rate, false};
    struct ph_sim_result res;
    struct ph_problem pb;
    double y[4] = {0}, k1[4], k2[4], k3[4], k4[4], t[4];
    double dt = 1.0 / (rate * (double)per), worst = 0.0, peak = 0.0;

    fx_quarter_car(&v, 8e6);
    fx_decompose(&v, &md);
    fx_road(&road, PH_SHAPE_COSINE, a, b);
    error_problem_init(&pb);
    cr_assert_eq(simulate_run(&md, &road, &q, &res, &pb), PH_OK, "%s",
                 pb.detail);
    cr_assert_eq(reduction_equivalents(&md, &e), PH_OK);
    cr_assert_eq(e.count, 2);
    for (size_t i = 0; i < res.samples; i++) {
        double time = (double)i / rate, r = cosine_road(speed * time, a, b);
        double load = 0.0;

        if (i > 0)
            for (size_t s = 0; s < per; s++) {
                double t0 = time - 1.0 / rate + (double)s * dt;
                double r0 = cosine_road(speed * t0, a, b);
                double rh = cosine_road(speed * (t0 + dt / 2), a, b);
                double r1 = cosine_road(speed * (t0 + dt), a, b);

                oscillators_rate(2, e.mass, e.stiffness, r0, y, k1);
                for (int c = 0; c < 4; c++)
                    t[c] = y[c] + dt / 2 * k1[c];
                oscillators_rate(2, e.mass, e.stiffness, rh, t, k2);
                for (int c = 0; c < 4; c++)
                    t[c] = y[c] + dt / 2 * k2[c];
                oscillators_rate(2, e.mass, e.stiffness, rh, t, k3);
                for (int c = 0; c < 4; c++)
                    t[c] = y[c] + dt * k3[c];
                oscillators_rate(2, e.mass, e.stiffness, r1, t, k4);
                for (int c = 0; c < 4; c++)
                    y[c] += dt / 6 * (k1[c] + 2 * k2[c] + 2 * k3[c] + k4[c]);
            }
        for (size_t g = 0; g < 2; g++)
            load -= e.stiffness[g] * (y[2 * g] - r);
        worst = fmax(worst, fabs(load - res.force[i]));
        peak = fmax(peak, fabs(res.force[i]));
    }
    cr_assert_gt(peak, 1e4, "the pothole loads the tyre: %g N", peak);
    fprintf(stderr,
            "reduction: oscillators vs vehicle, %zu samples over %g s: "
            "max |diff| %.3g N of a peak %.6g N (%.3g)\n",
            res.samples, T, worst, peak, worst / peak);
    cr_expect_leq(worst, 1e-9 * peak, "max diff %g N, peak %g N", worst, peak);
    simulate_free(&res);
    reduction_equivalents_free(&e);
    irregularity_road_free(&road);
    modal_free(&md);
    vehicle_free(&v);
}

/* ---- the reduction against the harmonics ------------------------------- */

/* The answer of md on a 2 cm, 0.5 m cosine pothole at 20 m/s, at
 * frequency_tolerance 0, with the reduction of q when want. */
static void compute(const struct ph_modal *md,
                    const struct ph_reduction_query *q, struct ph_result *res)
{
    struct ph_request rq;
    struct ph_limits lim;
    struct ph_problem pb;

    memset(&rq, 0, sizeof(rq));
    fx_road(&rq.road, PH_SHAPE_COSINE, 0.02, 0.5);
    rq.query.speed = 20.0;
    rq.query.tolerance = 0.0;
    if (q != NULL)
        rq.reduction = *q;
    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_assert_eq(engine_compute(md, &rq, &lim, res, &pb), PH_OK, "%s",
                 pb.detail);
    irregularity_road_free(&rq.road);
}

/*
 * The expected reduction from the harmonics of res (tolerance 0: one
 * harmonic a group of numerically equal frequencies, its coefficients
 * abs(c_gp); damped, one harmonic a decaying mode): which harmonics are
 * kept, and the shares, summed here.
 */
static void expect_reduction(const struct ph_result *res,
                             const struct ph_reduction_query *q)
{
    const struct ph_reduction *r = &res->reduction;
    size_t m = res->m, H = res->nharm, kept = 0;
    double largest = 0.0, *share = calloc(H, sizeof(double));

    cr_assert(res->has_reduction);
    cr_assert_eq(r->groups, H);
    for (size_t h = 0; h < H; h++) {
        for (size_t p = 0; p < m; p++)
            share[h] += res->harmonics[h].coefficients[p];
        largest = fmax(largest, share[h]);
    }
    for (size_t p = 0; p < m; p++) {
        double sum = 0.0, sq = 0.0, ksum = 0.0, ksq = 0.0;

        for (size_t h = 0; h < H; h++) {
            double c = res->harmonics[h].coefficients[p];
            double f = res->harmonics[h].frequency_hz;
            bool keep = fabs(f - q->bridge_frequency_hz) <=
                            q->band * q->bridge_frequency_hz ||
                        share[h] >= q->threshold * largest;

            sum += c;
            sq += c * c;
            if (keep) {
                ksum += c;
                ksq += c * c;
            }
        }
        /* The bound the answer reports is the same sum. */
        cr_expect_leq(fx_rel(sum, res->peak_bound[p]), 1e-12);
        cr_expect_leq(fx_rel(r->peak_share[p], ksum / sum), 1e-12,
                      "contact %zu: peak share %.17g, expected %.17g", p,
                      r->peak_share[p], ksum / sum);
        cr_expect_leq(fx_rel(r->mean_square_share[p], ksq / sq), 1e-12,
                      "contact %zu: mean square share %.17g, expected %.17g", p,
                      r->mean_square_share[p], ksq / sq);
    }
    for (size_t h = 0; h < H; h++) {
        const struct ph_harmonic *hm = &res->harmonics[h];
        bool band = fabs(hm->frequency_hz - q->bridge_frequency_hz) <=
                    q->band * q->bridge_frequency_hz;

        if (!band && !(share[h] >= q->threshold * largest))
            continue;
        cr_assert_lt(kept, r->kept, "harmonic %zu not kept", h);
        cr_expect_eq(r->groups_kept[kept].mode, hm->first);
        cr_expect_eq(r->groups_kept[kept].nmodes, hm->nmodes);
        cr_expect_eq(r->groups_kept[kept].band, band);
        cr_expect_leq(fx_rel(r->groups_kept[kept].share, share[h]), 1e-12);
        kept++;
    }
    cr_expect_eq(kept, r->kept);
    free(share);
}

struct half_case {
    double f_b, band, threshold;
    size_t kept; /* modes 0..3 as bits: 1 pitch, 2 bounce, 4 and 8 hops */
};

/* The paper's half car: pitch 1.538, bounce 2.047, hops 14.263 and 14.286
 * Hz; on this road the shares sum_p abs(c_gp) are 9828, 11439, 156315
 * and 330207 N. */
ParameterizedTestParameters(reduction, half_car_keeps_band_and_threshold)
{
    static struct half_case cases[] = {
        /* Near the axle hop: both hops in the band, the body's modes below
         * 5 % of the largest share. */
        {14.0, 0.1, 0.05, 4 | 8},
        /* The bounce (3.5 % of the largest) above a threshold of 3.2 %. */
        {14.0, 0.1, 0.032, 2 | 4 | 8},
        /* A narrow band between the hops keeps neither; the threshold the
         * larger only. */
        {14.27, 0.0001, 0.5, 8},
        /* A bridge near the body's bounce: the bounce by the band. */
        {2.0, 0.1, 0.05, 2 | 4 | 8},
        /* Threshold 0 keeps everything, 1 the largest share only. */
        {30.0, 0.0, 0.0, 1 | 2 | 4 | 8},
        {30.0, 0.0, 1.0, 8},
    };
    return cr_make_param_array(struct half_case, cases,
                               sizeof(cases) / sizeof(cases[0]));
}

ParameterizedTest(struct half_case *c, reduction,
                  half_car_keeps_band_and_threshold)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_result res;
    struct ph_reduction_query q = {true, c->f_b, c->band, c->threshold};
    unsigned got = 0;

    fx_half_car(&v);
    fx_decompose(&v, &md);
    compute(&md, &q, &res);
    expect_reduction(&res, &q);
    for (size_t k = 0; k < res.reduction.kept; k++)
        got |= 1u << res.reduction.groups_kept[k].mode;
    cr_expect_eq(got, c->kept, "f_b %g band %g threshold %g: kept %#x", c->f_b,
                 c->band, c->threshold, got);
    if (c->f_b == 14.0 && c->threshold == 0.05)
        fprintf(stderr,
                "reduction: half car, f_b 14 Hz: peak share %.6f %.6f, mean "
                "square share %.6f %.6f\n",
                res.reduction.peak_share[0], res.reduction.peak_share[1],
                res.reduction.mean_square_share[0],
                res.reduction.mean_square_share[1]);
    coefficients_free(&res);
    modal_free(&md);
    vehicle_free(&v);
}

/* A damped vehicle: the groups are its decaying modes, their c the
 * amplitudes peak_bound sums; each kept one names the undamped oscillator
 * nearest its natural frequency. */
Test(reduction, damped_half_car_works_on_the_decaying_modes)
{
    struct ph_vehicle v;
    struct ph_modal md;
    struct ph_result res;
    struct ph_reduction_query q = {true, 14.0, 0.1, 0.05};

    fx_damped_half_car(&v);
    fx_decompose(&v, &md);
    cr_assert_not_null(md.damped);
    compute(&md, &q, &res);
    cr_assert(res.reduction.damped);
    expect_reduction(&res, &q);
    cr_assert_gt(res.reduction.kept, 0);
    for (size_t k = 0; k < res.reduction.kept; k++) {
        const struct ph_kept_group *g = &res.reduction.groups_kept[k];
        const struct ph_equivalents *e = &res.reduction.equivalents;
        double fn = cabs(md.damped->lambda[g->mode]) / (2 * M_PI);

        cr_expect_eq(g->nmodes, 1);
        cr_assert_lt(g->equivalent, e->count);
        /* The hops' decaying modes sit on the undamped hops. */
        cr_expect_lt(fabs(log(e->frequency_hz[g->equivalent] / fn)), 0.1,
                     "decaying mode %zu at %g Hz paired with %g Hz", g->mode,
                     fn, e->frequency_hz[g->equivalent]);
    }
    coefficients_free(&res);
    modal_free(&md);
    vehicle_free(&v);
}

/* ---- a repeated frequency: groups -------------------------------------- */

/* Two of the paper's quarter cars side by side on one matrices vehicle,
 * not coupled: every frequency twice, exactly. */
static const char TWIN[] =
    "{\"model\":\"matrices\","
    "\"mass\":[[36000,0,0,0],[0,4000,0,0],[0,0,36000,0],[0,0,0,4000]],"
    "\"free_stiffness\":[[8e6,-8e6,0,0],[-8e6,8e6,0,0],[0,0,8e6,-8e6],"
    "[0,0,-8e6,8e6]],"
    "\"sensor\":[[0,1,0,0],[0,0,0,1]],"
    "\"contact_stiffness\":[[2.4e7,0],[0,2.4e7]],\"contact_positions\":[0,3]}";

static void twin(struct ph_modal *md)
{
    char doc[1024];
    struct ph_request rq;
    struct ph_limits lim;
    struct ph_problem pb;

    snprintf(doc, sizeof(doc),
             "{\"vehicle\":%s,\"irregularity\":{\"shape\":\"cosine\","
             "\"depth\":0.02,\"width\":0.5},\"speed\":20}",
             TWIN);
    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_request(doc, strlen(doc), &lim, false, &rq, &pb),
                 PH_OK, "%s", pb.detail);
    fx_decompose(&rq.vehicle, md);
    engine_request_free(&rq);
}

Test(reduction, a_repeated_frequency_is_one_group)
{
    struct ph_vehicle qc;
    struct ph_modal md, one;
    struct ph_equivalents e, e1;
    struct ph_result res;
    struct ph_reduction_query q = {true, 13.0, 0.1, 0.1};

    twin(&md);
    cr_assert_eq(md.n, 4);
    fx_quarter_car(&qc, 8e6);
    fx_decompose(&qc, &one);
    cr_assert_eq(reduction_equivalents(&md, &e), PH_OK);
    cr_assert_eq(reduction_equivalents(&one, &e1), PH_OK);
    cr_assert_eq(e.count, 2, "%zu groups", e.count);
    for (size_t g = 0; g < 2; g++) {
        cr_expect_eq(e.first[g], 2 * g);
        cr_expect_eq(e.nmodes[g], 2);
        /* Seen from either contact the group is the single quarter car's
         * oscillator, however the eigenspace's basis was chosen. */
        for (size_t p = 0; p < 2; p++) {
            cr_expect_leq(fx_rel(e.mass[g * 2 + p], e1.mass[g]), 1e-9,
                          "group %zu contact %zu: %.17g vs %.17g", g, p,
                          e.mass[g * 2 + p], e1.mass[g]);
            cr_expect_leq(fx_rel(e.stiffness[g * 2 + p], e1.stiffness[g]),
                          1e-9);
        }
    }
    compute(&md, &q, &res);
    expect_reduction(&res, &q);
    /* The axle hop (14.3 Hz) by the band; the body (2 Hz, 5.5 % of the
     * hop's share) below the threshold of 10 %. */
    cr_assert_eq(res.reduction.kept, 1, "kept %zu, first mode %zu",
                 res.reduction.kept, res.reduction.groups_kept[0].mode);
    cr_expect_eq(res.reduction.groups_kept[0].mode, 2);
    cr_expect_eq(res.reduction.groups_kept[0].nmodes, 2);
    coefficients_free(&res);
    reduction_equivalents_free(&e);
    reduction_equivalents_free(&e1);
    modal_free(&md);
    modal_free(&one);
    vehicle_free(&qc);
}

/* ---- the decoder --------------------------------------------------------- */

#define HALF                                                                   \
    "{\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":36000,"           \
    "\"unsprung_mass\":4000,\"suspension_stiffness\":8e6,"                     \
    "\"tire_stiffness\":2.4e7},\"irregularity\":{\"shape\":\"cosine\","        \
    "\"depth\":0.02,\"width\":0.5},\"speed\":20"

/* Each bad "reduction", and the pointer its refusal must name. */
static const struct {
    const char *reduction;
    const char *pointer;
} BAD[] = {
    {"{}", "/reduction/bridge_frequency_hz"},
    {"{\"bridge_frequency_hz\":0}", "/reduction/bridge_frequency_hz"},
    {"{\"bridge_frequency_hz\":-3}", "/reduction/bridge_frequency_hz"},
    {"{\"bridge_frequency_hz\":2e6}", "/reduction/bridge_frequency_hz"},
    {"{\"bridge_frequency_hz\":\"3\"}", "/reduction/bridge_frequency_hz"},
    {"{\"bridge_frequency_hz\":3,\"band\":1}", "/reduction/band"},
    {"{\"bridge_frequency_hz\":3,\"band\":-0.1}", "/reduction/band"},
    {"{\"bridge_frequency_hz\":3,\"band\":null}", "/reduction/band"},
    {"{\"bridge_frequency_hz\":3,\"threshold\":1.5}", "/reduction/threshold"},
    {"{\"bridge_frequency_hz\":3,\"threshold\":-0.01}", "/reduction/threshold"},
    {"{\"bridge_frequency_hz\":3,\"threshold\":true}", "/reduction/threshold"},
    {"{\"bridge_frequency_hz\":3,\"bandwidth\":0.1}", "/reduction/bandwidth"},
    {"14", "/reduction"},
    {"[14]", "/reduction"},
};

/* The compute request, and the simulate request, which checks the
 * compute members as compute does. */
Test(reduction, bad_members_are_refused_at_their_pointer)
{
    struct ph_limits lim;

    engine_default_limits(&lim);
    for (size_t i = 0; i < sizeof(BAD) / sizeof(BAD[0]); i++)
        for (int simulate = 0; simulate < 2; simulate++) {
            char doc[1024];
            struct ph_request rq;
            struct ph_problem pb;

            snprintf(doc, sizeof(doc), "%s%s,\"reduction\":%s}", HALF,
                     simulate ? ",\"duration\":1,\"sample_rate\":100" : "",
                     BAD[i].reduction);
            error_problem_init(&pb);
            cr_expect_eq(codec_decode_job(simulate, doc, strlen(doc), &lim,
                                          false, &rq, NULL, &pb),
                         PH_E_INVALID, "%s", doc);
            pointer_resolve(&pb, false);
            cr_assert_geq(pb.nerrors, 1, "%s: no pointer", doc);
            cr_expect_str_eq(pb.items[0].pointer, BAD[i].pointer, "%s: %s", doc,
                             pb.detail);
        }
}

Test(reduction, defaults_and_the_request)
{
    char doc[1024];
    struct ph_limits lim;
    struct ph_request rq;
    struct ph_problem pb;

    engine_default_limits(&lim);
    error_problem_init(&pb);
    snprintf(doc, sizeof(doc), "%s,\"reduction\":{\"bridge_frequency_hz\":3}}",
             HALF);
    cr_assert_eq(codec_decode_request(doc, strlen(doc), &lim, false, &rq, &pb),
                 PH_OK, "%s", pb.detail);
    cr_expect(rq.reduction.want);
    cr_expect_eq(rq.reduction.bridge_frequency_hz, 3.0);
    cr_expect_eq(rq.reduction.band, PH_DEFAULT_REDUCTION_BAND);
    cr_expect_eq(rq.reduction.threshold, PH_DEFAULT_REDUCTION_THRESHOLD);
    engine_request_free(&rq);
    snprintf(doc, sizeof(doc),
             "%s,\"reduction\":{\"bridge_frequency_hz\":3,\"band\":0,"
             "\"threshold\":1}}",
             HALF);
    cr_assert_eq(codec_decode_request(doc, strlen(doc), &lim, false, &rq, &pb),
                 PH_OK, "%s", pb.detail);
    cr_expect_eq(rq.reduction.band, 0.0);
    cr_expect_eq(rq.reduction.threshold, 1.0);
    engine_request_free(&rq);
    /* No member, no reduction; a simulate request ignores it. */
    snprintf(doc, sizeof(doc), "%s}", HALF);
    cr_assert_eq(codec_decode_request(doc, strlen(doc), &lim, false, &rq, &pb),
                 PH_OK);
    cr_expect(!rq.reduction.want);
    engine_request_free(&rq);
    snprintf(doc, sizeof(doc),
             "%s,\"duration\":1,\"sample_rate\":100,\"reduction\":{\"bridge_"
             "frequency_hz\":3}}",
             HALF);
    cr_assert_eq(codec_decode_simulate(doc, strlen(doc), &lim, false, &rq, &pb),
                 PH_OK, "%s", pb.detail);
    cr_expect(!rq.reduction.want);
    engine_request_free(&rq);
}

/* ---- the documents ------------------------------------------------------ */

static json_t *parsed(char *text)
{
    json_error_t err;
    json_t *j;

    cr_assert_not_null(text);
    j = json_loads(text, 0, &err);
    cr_assert_not_null(j, "%s: %s", err.text, text);
    free(text);
    return j;
}

Test(reduction, the_answer_and_the_vehicle_document_carry_them)
{
    const char *doc =
        "{\"vehicle\":{\"model\":\"rigid_body\",\"mass\":36000,"
        "\"pitch_inertia\":144000,\"axles\":[{\"position\":1.5,"
        "\"unsprung_mass\":2000,\"suspension_stiffness\":4e6,"
        "\"tire_stiffness\":1.2e7},{\"position\":-1.5,\"unsprung_mass\":2000,"
        "\"suspension_stiffness\":4e6,\"tire_stiffness\":1.2e7}]},"
        "\"irregularity\":{\"shape\":\"cosine\",\"depth\":0.02,\"width\":0.5},"
        "\"speed\":20,\"reduction\":{\"bridge_frequency_hz\":14,"
        "\"threshold\":0.032}}";
    char id[PH_VEHICLE_ID_LEN + 1];
    struct ph_limits lim;
    struct ph_request rq;
    struct ph_problem pb;
    struct ph_modal md;
    struct ph_result res;
    json_t *j, *red, *eq, *veh, *eo;
    size_t len;

    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_request(doc, strlen(doc), &lim, false, &rq, &pb),
                 PH_OK, "%s", pb.detail);
    cr_assert_eq(pipeline_decompose(&rq.vehicle, id, &md, &pb), PH_OK);
    cr_assert_eq(engine_compute(&md, &rq, &lim, &res, &pb), PH_OK);
    j = parsed(
        codec_encode_response(id, &md, NULL, 0, &res, false, NULL, &len));
    red = json_object_get(j, "reduction");
    cr_assert(json_is_object(red));
    cr_expect_eq(json_real_value(json_object_get(red, "bridge_frequency_hz")),
                 14.0);
    cr_expect_eq(json_real_value(json_object_get(red, "band")), 0.1);
    cr_expect_eq(json_real_value(json_object_get(red, "threshold")), 0.032);
    cr_assert_eq(json_array_size(json_object_get(red, "modes")), 3);
    for (size_t k = 0; k < 3; k++)
        cr_expect_eq(json_integer_value(
                         json_array_get(json_object_get(red, "modes"), k)),
                     (json_int_t)k + 1);
    eq = json_object_get(red, "equivalent");
    cr_assert_eq(json_array_size(eq), 3 * 2);
    for (size_t i = 0; i < 6; i++) {
        json_t *x = json_array_get(eq, i);
        size_t mode = (size_t)json_integer_value(json_object_get(x, "mode"));
        size_t p = (size_t)json_integer_value(json_object_get(x, "contact"));
        double a = md.scaling[mode * 2 + p];

        cr_expect_eq(mode, i / 2 + 1);
        cr_expect_eq(p, i % 2);
        cr_expect_eq(json_real_value(json_object_get(x, "frequency_hz")),
                     md.frequency_hz[mode]);
        cr_expect_leq(fx_rel(json_real_value(json_object_get(x, "mass")),
                             md.modal_mass[mode] * a * a),
                      1e-15);
        cr_expect_leq(fx_rel(json_real_value(json_object_get(x, "stiffness")),
                             md.modal_stiffness[mode] * a * a),
                      1e-15);
    }
    for (size_t p = 0; p < 2; p++) {
        cr_expect_eq(json_real_value(
                         json_array_get(json_object_get(red, "peak_share"), p)),
                     res.reduction.peak_share[p]);
        cr_expect_eq(json_real_value(json_array_get(
                         json_object_get(red, "mean_square_share"), p)),
                     res.reduction.mean_square_share[p]);
    }
    cr_expect_eq(json_array_size(json_object_get(red, "groups")), 3);
    json_decref(j);

    /* The vehicle document: every group's oscillator at every contact. */
    veh = parsed(codec_encode_vehicle(id, &md, NULL, 0, &len));
    eo = json_object_get(veh, "equivalent_oscillators");
    cr_assert_eq(json_array_size(eo), 4);
    for (size_t g = 0; g < 4; g++) {
        json_t *x = json_array_get(eo, g);

        cr_expect_eq(json_array_size(json_object_get(x, "modes")), 1);
        cr_expect_eq(
            json_integer_value(json_array_get(json_object_get(x, "modes"), 0)),
            (json_int_t)g);
        for (size_t p = 0; p < 2; p++) {
            double a = md.scaling[g * 2 + p];

            cr_expect_leq(fx_rel(json_real_value(json_array_get(
                                     json_object_get(x, "mass"), p)),
                                 md.modal_mass[g] * a * a),
                          1e-15);
            cr_expect_leq(fx_rel(json_real_value(json_array_get(
                                     json_object_get(x, "stiffness"), p)),
                                 md.modal_stiffness[g] * a * a),
                          1e-15);
        }
    }
    json_decref(veh);
    coefficients_free(&res);
    modal_free(&md);
    engine_request_free(&rq);
}

/*
 * engine: the entry points between a decoded request and the numerical
 * modules: validation and decomposition, the cost checks, computation.  It
 * holds no state; the pipeline puts its cache between them.
 */
#include "potholed/engine.h"

#include "engine/internal.h"
#include "potholed/damping.h"

#include <math.h>
#include <string.h>

/*
 * max_work bounds the CPU time of one request.  A complex exponential
 * costs about 20 ns, but 90 ns when its phase is past 1e8 rad (glibc's
 * slow argument reduction), which a stiff, light vehicle at the slowest
 * speed reaches for every one; at 5e6 the costliest request the other
 * defaults admit takes about half a second of one core (docs/operations.md,
 * "The compute-cost bound"; 5e7 took four).
 */
void engine_default_limits(struct ph_limits *lim)
{
    lim->max_dofs = 200;
    lim->max_contacts = 64;
    lim->max_points = 100000;
    lim->max_profile_points = 100000;
    lim->max_irregularities = 1000;
    lim->max_curve_values = 2e6;
    lim->max_work = 5e6;
}

void engine_request_free(struct ph_request *req)
{
    vehicle_free(&req->vehicle);
    irregularity_road_free(&req->road);
    memset(req, 0, sizeof(*req));
}

/*
 * The ranges the decoder enforces keep every product finite for any
 * physical vehicle; these checks catch a combination of extremes that still
 * overflows, which is the client's input, not a fault of the service.
 */
static bool modal_finite(const struct ph_modal *md)
{
    size_t n = md->n, m = md->m;

    return all_finite(md->omega, n) && all_finite(md->modal_mass, n) &&
           all_finite(md->modal_stiffness, n) && all_finite(md->shape, n * n) &&
           all_finite(md->scaling, n * m) && all_finite(md->ak, n * m) &&
           isfinite(md->lemma_residual) &&
           (md->static_forces == NULL || all_finite(md->static_forces, m));
}

static bool result_finite(const struct ph_result *r)
{
    size_t m = r->m, H = r->nharm;
    const struct ph_curves *c = &r->curves;

    if (!isfinite(r->reference_time) || !all_finite(r->peak_bound, m) ||
        !all_finite(r->rms, m))
        return false;
    for (size_t h = 0; h < H; h++) {
        const struct ph_harmonic *hm = &r->harmonics[h];

        if (!isfinite(hm->gamma) || (hm->has_phi && !isfinite(hm->phi)) ||
            (hm->alpha && !all_finite(hm->alpha, m)) ||
            !all_finite(hm->coefficients, m) || !all_finite(hm->phase, m) ||
            !all_finite(hm->envelope, m))
            return false;
    }
    for (size_t h = 0; r->damped && h < H; h++)
        if (!isfinite(r->harmonics[h].decay_rate) ||
            !isfinite(r->harmonics[h].damping_ratio))
            return false;
    if (r->has_b_over_v &&
        ((c->phi != NULL && !all_finite(c->phi, H * c->nbv)) ||
         !all_finite(c->coef_bv, H * m * c->nbv)))
        return false;
    if (r->has_speed &&
        ((c->alpha && !all_finite(c->alpha, H * m * c->nspeed)) ||
         !all_finite(c->coef_speed, H * m * c->nspeed)))
        return false;
    return true;
}

static ph_status overflow(struct ph_problem *pb)
{
    return error_fault(pb, PH_E_LIMIT, PH_FIELD_ROOT, 0, 0,
                       "the result overflows double precision: the "
                       "magnitudes of the request are out of range");
}

ph_status engine_validate_decompose(const struct ph_vehicle *v,
                                    struct ph_modal *md, struct ph_problem *pb)
{
    ph_status st;

    memset(md, 0, sizeof(*md));
    st = vehicle_validate(v, pb);
    if (st != PH_OK)
        return st;
    st = modal_decompose(v, md, pb);
    if (st != PH_OK)
        return st;
    if (!modal_finite(md)) {
        modal_free(md);
        return overflow(pb);
    }
    if (vehicle_is_damped(v)) {
        st = damping_decompose(v, md, &md->damped, pb);
        if (st != PH_OK) {
            modal_free(md);
            return st;
        }
        md->bytes += md->damped->bytes;
    }
    return PH_OK;
}

/* The decaying modes a damped vehicle the request carries may have (2n),
 * or n; and the cost of its decomposition. */
static size_t request_modes(size_t n, const struct ph_request *req,
                            double *decompose)
{
    *decompose = 0.0;
    if (!req->has_vehicle || !vehicle_is_damped(&req->vehicle))
        return n;
    *decompose = damping_decompose_cost(n, req->vehicle.method);
    return 2 * n;
}

static ph_status too_much_work(double work, const struct ph_limits *lim,
                               const char *hint, struct ph_problem *pb)
{
    return error_fault(pb, PH_E_LIMIT, PH_FIELD_ROOT, 0, 0,
                       "the request would cost about %.3g complex "
                       "exponentials; the limit is %.3g: %s",
                       work, lim->max_work, hint);
}

ph_status engine_check_vehicle(const struct ph_vehicle *v,
                               const struct ph_limits *lim,
                               struct ph_problem *pb)
{
    double work;

    if (!vehicle_is_damped(v))
        return PH_OK;
    work = damping_decompose_cost(v->n, v->method);
    if (work > lim->max_work)
        return too_much_work(work, lim,
                             "the exact decomposition of a damped vehicle "
                             "costs (2n)^3: fewer DOFs, or the modal method",
                             pb);
    return PH_OK;
}

/*
 * The samples of the passage's lift-off check (docs/model.md section 5),
 * 0 <= t <= t_free at `rate`, or 0 when the static loads are unknown.
 */
static size_t passage_samples(const struct ph_road *road, double speed,
                              double l_max, double rate)
{
    double t_free = (road->extent + l_max) / speed;

    return simulate_samples(t_free, rate);
}

/* engine_check_cost with the modes counted: n harmonics at most; the
 * passage's `passage` samples. */
static ph_status check_cost(size_t modes, size_t m, double decompose,
                            size_t passage, const struct ph_request *req,
                            const struct ph_limits *lim, struct ph_problem *pb)
{
    const struct ph_query *q = &req->query;
    double H = (double)modes, values = 0.0, work;

    /* At most n harmonics: the bound holds whatever the grouping. */
    if (q->want_b_over_v)
        values += (double)q->b_over_v.points * (1.0 + H + H * (double)m);
    if (q->want_speed)
        values += (double)q->speeds.points * (1.0 + 2.0 * H * (double)m);
    if (values > lim->max_curve_values)
        return error_fault(pb, PH_E_LIMIT, PH_FIELD_CURVES, 0, 0,
                           "the curves would hold up to %.0f numbers for %zu "
                           "modes and %zu contacts; the limit is %.0f: ask "
                           "for fewer points",
                           values, modes, m, lim->max_curve_values);
    work = coefficients_cost(modes, m, &req->road, q) + decompose;
    if (req->reduction.want) {
        /* The reduction evaluates the coefficients at the request's point
         * once more (reduction_compute). */
        struct ph_query point = {.speed = q->speed};

        work += coefficients_cost(modes, m, &req->road, &point);
    }
    if (passage > 0)
        work += simulate_cost(modes, m, &req->road, passage);
    if (work > lim->max_work)
        return too_much_work(work, lim,
                             "ask for fewer curve points or a shorter "
                             "profile, or a wider irregularity or a higher "
                             "speed (the passage is sampled 200 times "
                             "across each irregularity)",
                             pb);
    return PH_OK;
}

ph_status engine_check_cost(size_t n, size_t m, const struct ph_request *req,
                            const struct ph_limits *lim, struct ph_problem *pb)
{
    double decompose;
    size_t modes = request_modes(n, req, &decompose), passage = 0;

    /* Before the decomposition only the irregularities' part of the
     * passage's rate is known; engine_compute checks it all. */
    if (req->has_vehicle && req->vehicle.gravity != NULL) {
        double rate = 0.0;

        for (size_t k = 0; k < req->road.count; k++)
            rate =
                fmax(rate, 200.0 * req->query.speed / req->road.items[k].width);
        passage = passage_samples(&req->road, req->query.speed,
                                  vehicle_max_position(&req->vehicle), rate);
    }
    return check_cost(modes, m, decompose, passage, req, lim, pb);
}

double engine_request_work(size_t n, size_t m, const struct ph_request *req)
{
    double decompose, work, rate = 0.0;
    size_t modes = request_modes(n, req, &decompose), passage = 0;

    work = coefficients_cost(modes, m, &req->road, &req->query) + decompose +
           (double)n * (double)n * (double)n;
    if (req->has_vehicle && req->vehicle.gravity != NULL) {
        for (size_t k = 0; k < req->road.count; k++)
            rate =
                fmax(rate, 200.0 * req->query.speed / req->road.items[k].width);
        passage = passage_samples(&req->road, req->query.speed,
                                  vehicle_max_position(&req->vehicle), rate);
    }
    if (passage > 0)
        work += simulate_cost(modes, m, &req->road, passage);
    return work;
}

/* The decaying modes of a decomposition (n for an undamped vehicle). */
static size_t modes_of(const struct ph_modal *md)
{
    return md->damped != NULL ? md->damped->count : md->n;
}

static ph_status check_simulate(size_t modes, size_t m, double decompose,
                                const struct ph_request *req,
                                const struct ph_limits *lim,
                                struct ph_problem *pb)
{
    const struct ph_sim_query *q = &req->sim;
    size_t N = simulate_samples(q->duration, q->sample_rate);
    double values = (double)N * (double)m, work;

    if (N == 0 || values > PH_MAX_SAMPLES)
        return error_fault(pb, PH_E_LIMIT, PH_FIELD_SAMPLE_RATE, 0, 0,
                           "%.6g s at %.6g Hz for %zu contacts is %.4g "
                           "samples in all; the limit is %d: ask for a "
                           "shorter duration or a lower sample rate",
                           q->duration, q->sample_rate, m,
                           N == 0 ? INFINITY : values, PH_MAX_SAMPLES);
    work = simulate_cost(modes, m, &req->road, N) + decompose;
    if (work > lim->max_work)
        return too_much_work(work, lim,
                             "ask for fewer samples or a shorter profile", pb);
    return PH_OK;
}

ph_status engine_check_simulate(size_t n, size_t m,
                                const struct ph_request *req,
                                const struct ph_limits *lim,
                                struct ph_problem *pb)
{
    double decompose;
    size_t modes = request_modes(n, req, &decompose);

    return check_simulate(modes, m, decompose, req, lim, pb);
}

static bool sim_finite(const struct ph_sim_result *r)
{
    return all_finite(r->force, r->m * r->samples) &&
           all_finite(r->peak_force, r->m) && isfinite(r->reference_time) &&
           (r->static_forces == NULL ||
            (all_finite(r->min_total_load, r->m) &&
             all_finite(r->dynamic_load_coefficient, r->m)));
}

ph_status engine_simulate(const struct ph_modal *md,
                          const struct ph_request *req,
                          const struct ph_limits *lim,
                          struct ph_sim_result *out, struct ph_problem *pb)
{
    ph_status st = check_simulate(modes_of(md), md->m, 0.0, req, lim, pb);

    memset(out, 0, sizeof(*out));
    if (st != PH_OK)
        return st;
    st = simulate_run(md, &req->road, &req->sim, out, pb);
    if (st == PH_OK && !sim_finite(out)) {
        simulate_free(out);
        return overflow(pb);
    }
    return st;
}

/* The reduction of req into out->reduction (docs/model.md section 8); on
 * failure out is freed. */
static ph_status compute_reduction(const struct ph_modal *md,
                                   const struct ph_request *req,
                                   struct ph_result *out, struct ph_problem *pb)
{
    const struct ph_reduction *r = &out->reduction;
    const struct ph_equivalents *e = &r->equivalents;
    ph_status st = reduction_compute(md, &req->road, req->query.speed,
                                     &req->reduction, &out->reduction, pb);

    if (st != PH_OK) {
        coefficients_free(out);
        return st;
    }
    out->has_reduction = true;
    if (!all_finite(r->peak_share, r->m) ||
        !all_finite(r->mean_square_share, r->m) ||
        !all_finite(e->mass, e->count * e->m) ||
        !all_finite(e->stiffness, e->count * e->m)) {
        coefficients_free(out);
        return overflow(pb);
    }
    return PH_OK;
}

ph_status engine_compute(const struct ph_modal *md,
                         const struct ph_request *req,
                         const struct ph_limits *lim, struct ph_result *out,
                         struct ph_problem *pb)
{
    size_t passage = 0;
    ph_status st;

    if (md->static_forces != NULL)
        passage = passage_samples(
            &req->road, req->query.speed, md->l_max,
            simulate_passage_rate(md, &req->road, req->query.speed));
    st = check_cost(modes_of(md), md->m, 0.0, passage, req, lim, pb);
    memset(out, 0, sizeof(*out));
    if (st != PH_OK)
        return st;
    st = coefficients_compute(md, &req->road, &req->query, out, pb);
    if (st == PH_OK && !result_finite(out)) {
        coefficients_free(out);
        return overflow(pb);
    }
    if (st == PH_OK && req->reduction.want)
        st = compute_reduction(md, req, out, pb);
    return st;
}

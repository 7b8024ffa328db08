/*
 * bridge: the bridge job of the pipeline (pipeline.h): a request document
 * through decode, the cost checks, the decomposition (from the cache or
 * made), the coefficients at the request's speed, the crossing and its
 * curves (potholed/bridge.h), and the answer's encoding.
 */
#include "pipeline/pipeline.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "json/codec.h"
#include "json/csv.h"

size_t pipeline_bridge_steps(const struct ph_modal *md,
                             const struct ph_bridge *b, double max_work)
{
    double steps = floor(max_work / bridge_step_cost(md, b));

    if (!(steps >= 1.0))
        return 1;
    return steps >= (double)SIZE_MAX ? SIZE_MAX : (size_t)steps;
}

/* The bridge of curve point k of c (speed or start), into *b and *v. */
static void curve_point(const struct ph_bridge_request *r, bool speed_curve,
                        size_t k, struct ph_bridge *b, double *v)
{
    *b = r->bridge;
    *v = r->req.query.speed;
    if (speed_curve)
        *v = coefficients_grid_point(&r->speeds, k);
    else
        b->start = coefficients_grid_point(&r->starts, k);
}

/* The work of every crossing the request asks (its own, each curve
 * point's), in --max-work's unit; *runs gets how many. */
static double crossings_cost(const struct ph_modal *md,
                             const struct ph_bridge_request *r, size_t *runs)
{
    double work =
        bridge_cost(md, &r->req.road, &r->bridge, r->req.query.speed, r->which);

    *runs = 1;
    for (int c = 0; c < 2; c++) {
        bool speed_curve = c == 0;
        size_t n = speed_curve ? (r->want_speed ? r->speeds.points : 0)
                               : (r->want_start ? r->starts.points : 0);

        for (size_t k = 0; k < n; k++) {
            struct ph_bridge b;
            double v;

            curve_point(r, speed_curve, k, &b, &v);
            work += bridge_increment_cost(md, &r->req.road, &b, v, r->which);
        }
        *runs += n;
    }
    return work;
}

/* The crossings' cost and size checks, before any of them is computed. */
static ph_status check_crossings(const struct ph_pipeline_in *in,
                                 const struct ph_modal *md,
                                 const struct ph_bridge_request *r,
                                 bool history, size_t *runs, double *work,
                                 struct ph_problem *pb)
{
    size_t N = bridge_samples(&r->bridge, md->l_max, r->req.query.speed);
    double columns = 2.0 + (r->which == PH_BRIDGE_BOTH ? 2.0 : 1.0);

    if (N == 0 || (history && (double)N * columns > PH_MAX_SAMPLES))
        return error_fault(pb, PH_E_LIMIT, PH_FIELD_BRIDGE_SAMPLE_RATE, 0, 0,
                           "the crossing at %.6g Hz is %.4g samples; its "
                           "history may hold %d numbers: ask for a lower "
                           "sample rate or a shorter \"after\"",
                           r->bridge.sample_rate, N == 0 ? INFINITY : (double)N,
                           PH_MAX_SAMPLES);
    *work = crossings_cost(md, r, runs);
    if (!(*work <= in->limits->max_work))
        return error_fault(pb, PH_E_LIMIT, PH_FIELD_ROOT, 0, 0,
                           "the crossings would cost about %.3g (%zu of "
                           "them, the curves' points included); the limit "
                           "is %.3g: ask for fewer curve points, a lower "
                           "sample rate, fewer modes or one interaction",
                           *work, *runs, in->limits->max_work);
    return PH_OK;
}

/* What a crossing's coupled integration took from *budget (its steps,
 * never below 1 left: max_steps 0 would mean no bound). */
static void spend(size_t *budget, size_t used)
{
    *budget = used < *budget ? *budget - used : 1;
}

/* One curve: a crossing at each point, history-less, its DIs kept; each
 * crossing's steps bounded by what is left of *budget. */
static ph_status run_curve(const struct ph_modal *md,
                           const struct ph_bridge_request *r, bool speed_curve,
                           size_t *budget, struct ph_bridge_curve *c,
                           struct ph_problem *pb)
{
    const struct ph_grid *g = speed_curve ? &r->speeds : &r->starts;

    c->points = g->points;
    c->values = malloc(g->points * sizeof(double));
    c->di[0] = malloc(g->points * sizeof(double));
    c->di[1] = malloc(g->points * sizeof(double));
    if (c->values == NULL || c->di[0] == NULL || c->di[1] == NULL)
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    for (size_t k = 0; k < g->points; k++) {
        struct ph_bridge b;
        double v, di[2];
        size_t steps = 0;
        ph_status st;

        curve_point(r, speed_curve, k, &b, &v);
        c->values[k] = speed_curve ? v : b.start;
        st = bridge_increment(md, &r->req.road, &b, v, r->which, *budget, di,
                              &steps, pb);
        if (st != PH_OK)
            return st;
        spend(budget, steps);
        /* NaN where the interaction was not asked: never written. */
        for (size_t i = 0; i < 2; i++)
            c->di[i][k] = isfinite(di[i]) ? di[i] : 0.0;
    }
    return PH_OK;
}

/* Whether every number of the answer can be written. */
static bool answer_finite(const struct ph_bridge_answer *a)
{
    const struct ph_bridge_result *r = &a->run;

    for (size_t i = 0; i < 2; i++) {
        const struct ph_bridge_response *x = &r->resp[i];

        if (!r->has[i])
            continue;
        if (!isfinite(x->midspan_deflection) ||
            !isfinite(x->static_midspan_deflection) ||
            !isfinite(x->dynamic_increment) || !isfinite(x->peak_time) ||
            !isfinite(x->smooth_midspan_deflection) ||
            !isfinite(x->smooth_dynamic_increment))
            return false;
        for (size_t k = 0; x->midspan != NULL && k < r->samples; k++)
            if (!isfinite(x->midspan[k]))
                return false;
        for (int c = 0; c < 2; c++) {
            const struct ph_bridge_curve *cv = c == 0 ? &a->speed : &a->start;

            for (size_t k = 0; cv->values != NULL && k < cv->points; k++)
                if (!isfinite(cv->di[i][k]))
                    return false;
        }
    }
    return true;
}

/* The crossings and the coefficients of r on md into *a. */
static ph_status compute(const struct ph_pipeline_in *in,
                         const struct ph_modal *md,
                         const struct ph_bridge_request *r,
                         struct ph_bridge_answer *a, struct ph_problem *pb)
{
    /* A CSV answer without curves is the midspan history. */
    bool history = r->history || (in->csv && !r->want_speed && !r->want_start);
    struct ph_limits lim = *in->limits;
    size_t runs = 1, budget;
    double work = 0.0;
    ph_status st;

    memset(a, 0, sizeof(*a));
    st = check_crossings(in, md, r, history, &runs, &work, pb);
    if (st != PH_OK)
        return st;
    /* The coefficients share --max-work with the crossings. */
    lim.max_work = in->limits->max_work - work;
    st = engine_compute(md, &r->req, &lim, &a->coef, pb);
    if (st != PH_OK)
        return st;
    a->bridge = r->bridge;
    a->want_speed = r->want_speed;
    a->want_start = r->want_start;
    /* The steps of all the coupled crossings together are what --max-work
     * pays for, so that their wall time is bounded as the estimate's. */
    budget = pipeline_bridge_steps(md, &r->bridge, in->limits->max_work);
    st = bridge_run(md, &r->req.road, &r->bridge, r->req.query.speed, r->which,
                    history, budget, &a->run, pb);
    if (st == PH_OK) {
        spend(&budget, a->run.has[1] ? a->run.resp[1].steps : 0);
        if (r->want_speed)
            st = run_curve(md, r, true, &budget, &a->speed, pb);
    }
    if (st == PH_OK && r->want_start)
        st = run_curve(md, r, false, &budget, &a->start, pb);
    if (st == PH_OK && !answer_finite(a))
        st = error_fault(pb, PH_E_LIMIT, PH_FIELD_ROOT, 0, 0,
                         "the crossing overflows double precision: the "
                         "magnitudes of the request are out of range");
    if (st != PH_OK)
        codec_bridge_answer_free(a);
    return st;
}

/* The answer of a as out->body or out->stream; a is freed or stolen. */
static void encode(const struct ph_pipeline_in *in, const char *id,
                   const struct ph_modal *md, bool road_is_array,
                   struct ph_bridge_answer *a, struct ph_pipeline_out *out)
{
    size_t hint = in->csv ? csv_bridge_size_hint(a) : codec_bridge_size_hint(a);

    if (in->stream_above == 0 || hint <= in->stream_above) {
        out->body = in->csv ? csv_encode_bridge(a, &out->len)
                            : codec_encode_bridge(id, md, a, road_is_array,
                                                  out->cache, &out->len);
        codec_bridge_answer_free(a);
        return;
    }
    /* The bridge answer holds no text of the cache entry's. */
    out->stream =
        in->csv ? csv_stream_bridge(a)
                : codec_stream_bridge(id, md, a, road_is_array, out->cache);
}

ph_status pipeline_run_bridge(const struct ph_pipeline_in *in,
                              struct ph_pipeline_out *out,
                              struct ph_problem *pb)
{
    struct ph_bridge_request r;
    struct ph_bridge_answer a;
    struct ph_cache_entry *e = NULL;
    const struct ph_modal *md;
    bool hit = false, kept, road_is_array;
    ph_status st;

    memset(out, 0, sizeof(*out));
    st = codec_decode_bridge(in->body, in->len, in->limits,
                             pipeline_shared_cache(in), &r, &road_is_array, pb);
    if (st != PH_OK)
        return st;
    if (r.req.has_vehicle) {
        /* A vehicle without static loads cannot load a span; refused
         * before anything is decomposed, as an excessive request is. */
        if (r.req.vehicle.gravity == NULL)
            error_fail(pb, PH_E_INVALID, "/vehicle/gravity_dofs",
                       "a bridge needs the static loads: give the "
                       "\"gravity_dofs\" of the matrices vehicle");
        else if (engine_check_vehicle(&r.req.vehicle, in->limits, pb) ==
                     PH_OK &&
                 engine_check_cost(r.req.vehicle.n, r.req.vehicle.m, &r.req,
                                   in->limits, pb) == PH_OK)
            e = pipeline_decomposition(in->cache, &r.req.vehicle, &hit, &kept,
                                       pb);
    } else {
        e = cache_get(in->cache, r.req.vehicle_id);
        hit = e != NULL;
        memcpy(out->vehicle_id, r.req.vehicle_id, sizeof(out->vehicle_id));
        if (e == NULL)
            error_fail(pb, PH_E_UNKNOWN_VEHICLE, "/vehicle_id",
                       "this vehicle is not in the cache (never sent, or "
                       "evicted): send the vehicle itself");
    }
    if (e == NULL) {
        codec_bridge_free(&r);
        return pb->code;
    }
    memcpy(out->vehicle_id, cache_entry_id(e), sizeof(out->vehicle_id));
    if (pipeline_shared_cache(in))
        out->cache = hit ? "hit" : "miss";
    md = cache_entry_modal(e);
    if (md->static_forces == NULL)
        st = error_fail(pb, PH_E_INVALID, "/vehicle_id",
                        "a bridge needs the static loads, which this "
                        "vehicle lacks (a matrices vehicle without "
                        "\"gravity_dofs\")");
    else
        st = compute(in, md, &r, &a, pb);
    if (st == PH_OK) {
        encode(in, cache_entry_id(e), md, road_is_array, &a, out);
        if (out->body == NULL && out->stream == NULL)
            st = error_fail(pb, PH_E_NOMEM, NULL,
                            "out of memory while encoding the response");
        else
            out->held =
                out->stream != NULL ? stream_held_bytes(out->stream) : out->len;
    }
    cache_unref(e);
    codec_bridge_free(&r);
    return st;
}

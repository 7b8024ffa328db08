/*
 * pipeline: decode, check, decompose or take from the cache, compute and
 * encode (pipeline.h).  The job decides the decoder, the cost check, the
 * computation and the encoders; everything between is the same for both.
 */
#include "pipeline/pipeline.h"

#include <string.h>

#include "json/codec.h"
#include "json/csv.h"

ph_status pipeline_decompose(const struct ph_vehicle *v,
                             char id[PH_VEHICLE_ID_LEN + 1],
                             struct ph_modal *md, struct ph_problem *pb)
{
    char tmp[PH_VEHICLE_ID_LEN + 1];
    ph_status st;

    memset(md, 0, sizeof(*md));
    if (hash_vehicle(v, tmp) != PH_OK)
        return error_fail(pb, PH_E_INTERNAL, NULL, "hashing failed");
    st = engine_validate_decompose(v, md, pb);
    if (st == PH_OK)
        memcpy(id, tmp, sizeof(tmp));
    return st;
}

struct ph_cache_entry *pipeline_decomposition(struct ph_cache *cache,
                                              const struct ph_vehicle *v,
                                              bool *hit, bool *kept,
                                              struct ph_problem *pb)
{
    char id[PH_VEHICLE_ID_LEN + 1];
    struct ph_cache_entry *e;
    struct ph_modal md;
    char *text;
    size_t text_len = 0;
    bool inserted;

    /* The same bytes hash to the same id: a cached id was a valid vehicle
     * when it was decomposed, so a hit needs no validation and no LAPACK. */
    if (hash_vehicle(v, id) != PH_OK) {
        error_fail(pb, PH_E_INTERNAL, NULL, "hashing failed");
        return NULL;
    }
    e = cache != NULL ? cache_get(cache, id) : NULL;
    if (e != NULL) {
        *hit = *kept = true;
        return e;
    }
    *hit = false;
    if (engine_validate_decompose(v, &md, pb) != PH_OK)
        return NULL;
    /* The modal members of every answer about this vehicle, once (without
     * them, when out of memory, the answers are formatted each time). */
    text = codec_encode_modal(id, &md, &text_len);
    e = cache_put_text(cache, id, &md, text, text_len, &inserted);
    if (e == NULL) {
        error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
        return NULL;
    }
    /* Not inserted but found: another request inserted it meanwhile. */
    *kept = cache != NULL && (inserted || cache_holds(cache, id));
    return e;
}

/* The decoder, the cost check, the computation and the encoder of a job. */
static ph_status decode(const struct ph_pipeline_in *in, struct ph_request *rq,
                        bool *road_is_array, struct ph_problem *pb)
{
    return codec_decode_job(in->job == PH_JOB_SIMULATE, in->body, in->len,
                            in->limits, pipeline_shared_cache(in), rq,
                            road_is_array, pb);
}

static ph_status check(const struct ph_pipeline_in *in,
                       const struct ph_request *rq, struct ph_problem *pb)
{
    size_t n = rq->vehicle.n, m = rq->vehicle.m;

    if (in->job == PH_JOB_SIMULATE)
        return engine_check_simulate(n, m, rq, in->limits, pb);
    return engine_check_cost(n, m, rq, in->limits, pb);
}

/* cache_unref for stream_hold. */
static void entry_release(void *e)
{
    cache_unref(e);
}

/*
 * The answer of a computed result as out->body, or as out->stream when its
 * estimate passes in->stream_above.  Frees *res or gives it to the stream.
 * A stream takes the caller's reference *e (then *e is NULL): the cached
 * text of its modal members is one of its parts.
 */
static void encode_coefficients(const struct ph_pipeline_in *in,
                                const struct ph_request *rq, bool road_is_array,
                                struct ph_cache_entry **e,
                                struct ph_result *res,
                                struct ph_pipeline_out *out)
{
    const struct ph_modal *md = cache_entry_modal(*e);
    const char *id = cache_entry_id(*e);
    size_t tl, hint = in->csv ? csv_coefficients_size_hint(res)
                              : codec_response_size_hint(res);
    const char *text = cache_entry_text(*e, &tl);

    if (in->stream_above == 0 || hint <= in->stream_above) {
        out->body = in->csv ? csv_encode_coefficients(rq, res, &out->len)
                            : codec_encode_response(id, md, text, tl, res,
                                                    road_is_array, out->cache,
                                                    &out->len);
        coefficients_free(res);
        return;
    }
    if (in->csv) {
        out->stream = csv_stream_coefficients(rq, res);
        return; /* the table holds no text of the entry's */
    }
    out->stream =
        codec_stream_response(id, md, text, tl, res, road_is_array, out->cache);
    if (out->stream != NULL) {
        /* The entry's bytes are the cache's while it holds the entry. */
        size_t bytes = in->cache != NULL && cache_holds(in->cache, id)
                           ? 0
                           : cache_entry_bytes(*e);

        stream_hold(out->stream, entry_release, *e, bytes);
        *e = NULL;
    }
}

static void encode_simulate(const struct ph_pipeline_in *in,
                            const struct ph_request *rq, bool road_is_array,
                            const char *id, struct ph_sim_result *res,
                            struct ph_pipeline_out *out)
{
    size_t hint =
        in->csv ? csv_simulate_size_hint(res) : codec_simulate_size_hint(res);

    if (in->stream_above == 0 || hint <= in->stream_above) {
        out->body =
            in->csv ? csv_encode_simulate(res, &out->len)
                    : codec_encode_simulate(id, res, &rq->sim, road_is_array,
                                            out->cache, &out->len);
        simulate_free(res);
        return;
    }
    /* The simulate answer holds no text of the entry's. */
    out->stream = in->csv ? csv_stream_simulate(res)
                          : codec_stream_simulate(id, res, &rq->sim,
                                                  road_is_array, out->cache);
}

static ph_status compute_encode(const struct ph_pipeline_in *in,
                                const struct ph_request *rq, bool road_is_array,
                                struct ph_cache_entry **e,
                                struct ph_pipeline_out *out,
                                struct ph_problem *pb)
{
    const struct ph_modal *md = cache_entry_modal(*e);
    ph_status st;

    if (in->job == PH_JOB_SIMULATE) {
        struct ph_sim_result res;

        st = engine_simulate(md, rq, in->limits, &res, pb);
        if (st != PH_OK)
            return st;
        encode_simulate(in, rq, road_is_array, cache_entry_id(*e), &res, out);
    } else {
        struct ph_result res;

        st = engine_compute(md, rq, in->limits, &res, pb);
        if (st != PH_OK)
            return st;
        encode_coefficients(in, rq, road_is_array, e, &res, out);
    }
    /* The engine hands over finite numbers only, so a failed encoding (or
     * a stream that could not be built) is a failed allocation. */
    if (out->body == NULL && out->stream == NULL)
        return error_fail(pb, PH_E_NOMEM, NULL,
                          "out of memory while encoding the response");
    out->held = out->stream != NULL ? stream_held_bytes(out->stream) : out->len;
    return PH_OK;
}

void pipeline_prepared_free(struct ph_prepared *p)
{
    if (p != NULL && p->ready) {
        engine_request_free(&p->rq);
        p->ready = false;
    }
}

bool pipeline_cheap(const struct ph_pipeline_in *in, double max_work,
                    size_t max_dofs, struct ph_prepared *keep)
{
    struct ph_limits lim = *in->limits;
    struct ph_request rq;
    struct ph_problem pb;
    size_t n = 0, m = 0;
    bool road_is_array, cheap = false;

    if (in->job == PH_JOB_BRIDGE || in->job == PH_JOB_STUDY)
        return false; /* see pipeline.h */
    error_problem_init(&pb);
    if (decode(in, &rq, &road_is_array, &pb) != PH_OK)
        return false;
    if (rq.has_vehicle) {
        n = rq.vehicle.n;
        m = rq.vehicle.m;
    } else if (!cache_dimensions(in->cache, rq.vehicle_id, &n, &m)) {
        n = 0; /* not cached: a 404 the pipeline gives */
    }
    if (n > 0 && n <= max_dofs) {
        if (max_work < lim.max_work)
            lim.max_work = max_work;
        cheap = (in->job == PH_JOB_SIMULATE
                     ? engine_check_simulate(n, m, &rq, &lim, &pb)
                     : engine_check_cost(n, m, &rq, &lim, &pb)) == PH_OK;
    }
    if (cheap && keep != NULL) {
        /* The limits only refuse: what decoded under the lowered ones is
         * what pipeline_run would decode. */
        pipeline_prepared_free(keep);
        keep->rq = rq;
        keep->road_is_array = road_is_array;
        keep->ready = true;
    } else
        engine_request_free(&rq);
    return cheap;
}

ph_status pipeline_run(const struct ph_pipeline_in *in,
                       struct ph_pipeline_out *out, struct ph_problem *pb)
{
    struct ph_request rq;
    struct ph_cache_entry *e = NULL;
    bool hit = false, kept, road_is_array;
    ph_status st;

    if (in->job == PH_JOB_BRIDGE)
        return pipeline_run_bridge(in, out, pb);
    if (in->job == PH_JOB_STUDY)
        return pipeline_run_study(in, out, pb);
    memset(out, 0, sizeof(*out));
    if (in->prepared != NULL && in->prepared->ready) {
        rq = in->prepared->rq;
        road_is_array = in->prepared->road_is_array;
        in->prepared->ready = false;
    } else {
        st = decode(in, &rq, &road_is_array, pb);
        if (st != PH_OK)
            return st;
    }
    if (rq.has_vehicle) {
        /* Refuse an excessive request before decomposing anything. */
        if (check(in, &rq, pb) == PH_OK)
            e = pipeline_decomposition(in->cache, &rq.vehicle, &hit, &kept, pb);
    } else {
        e = cache_get(in->cache, rq.vehicle_id);
        hit = e != NULL;
        memcpy(out->vehicle_id, rq.vehicle_id, sizeof(out->vehicle_id));
        if (e == NULL)
            error_fail(pb, PH_E_UNKNOWN_VEHICLE, "/vehicle_id",
                       "this vehicle is not in the cache (never sent, or "
                       "evicted): send the vehicle itself");
    }
    if (e == NULL) {
        engine_request_free(&rq);
        return pb->code;
    }
    memcpy(out->vehicle_id, cache_entry_id(e), sizeof(out->vehicle_id));
    if (pipeline_shared_cache(in))
        out->cache = hit ? "hit" : "miss";
    st = compute_encode(in, &rq, road_is_array, &e, out, pb);
    cache_unref(e); /* NULL when a stream took it */
    engine_request_free(&rq);
    return st;
}

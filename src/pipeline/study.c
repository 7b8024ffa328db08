/*
 * study: the parameter-study job of the pipeline (pipeline.h; MATH.md
 * section 9, the paper's section 4 and Fig. 12): a request document whose
 * "study" varies members of the vehicle, through decode (one vehicle a
 * value), the cost of every value checked together before any is
 * computed, then at each value the decomposition (from the cache or made
 * and cached, as /coefficients does) and the coefficients, and the
 * answer's encoding.
 */
#include "pipeline/pipeline.h"

#include <stdlib.h>
#include <string.h>

#include "json/codec.h"
#include "json/csv.h"

/* The compute request of value k: the study's road and query, value k's
 * vehicle (borrowed: the copy is never freed), groups of numerically
 * equal frequencies for harmonics (tolerance 0, which the engine raises
 * to 1e-9), no curves. */
static struct ph_request value_request(const struct ph_study_request *r,
                                       size_t k)
{
    struct ph_request q = r->req;

    q.has_vehicle = true;
    q.vehicle = r->vehicles[k];
    q.query.tolerance = 0.0;
    q.query.want_b_over_v = q.query.want_speed = false;
    return q;
}

/* The sum of every value's work against --max-work, before any. */
static ph_status check_study(const struct ph_pipeline_in *in,
                             const struct ph_study_request *r,
                             struct ph_problem *pb)
{
    double work = 0.0;

    for (size_t k = 0; k < r->count; k++) {
        struct ph_request q = value_request(r, k);

        work += engine_request_work(q.vehicle.n, q.vehicle.m, &q);
    }
    if (!(work <= in->limits->max_work))
        return error_fault(pb, PH_E_LIMIT, PH_FIELD_ROOT, 0, 0,
                           "the study would cost about %.3g (%zu values, "
                           "each decomposed and computed); the limit is "
                           "%.3g: ask for fewer values",
                           work, r->count, in->limits->max_work);
    return PH_OK;
}

/* The per-mode members of value x from its decomposition md and result:
 * each harmonic is a group (value_request), its coefficient in its first
 * mode's row, 0 in its others. */
static ph_status fill_modes(const struct ph_modal *md, struct ph_study_value *x,
                            struct ph_problem *pb)
{
    size_t n = md->n, m = md->m;

    x->modes = n;
    x->frequency_hz = malloc(n * sizeof(double));
    x->group = malloc(n * sizeof(size_t));
    x->coefficients = calloc(n * m, sizeof(double));
    if (md->static_forces != NULL &&
        (x->static_forces = malloc(m * sizeof(double))) != NULL)
        memcpy(x->static_forces, md->static_forces, m * sizeof(double));
    if (x->frequency_hz == NULL || x->group == NULL ||
        x->coefficients == NULL ||
        (md->static_forces != NULL && x->static_forces == NULL))
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    memcpy(x->frequency_hz, md->frequency_hz, n * sizeof(double));
    for (size_t h = 0; h < x->res.nharm; h++) {
        const struct ph_harmonic *hm = &x->res.harmonics[h];

        for (size_t j = hm->first; j < hm->first + hm->nmodes && j < n; j++)
            x->group[j] = hm->first;
        memcpy(x->coefficients + hm->first * m, hm->coefficients,
               m * sizeof(double));
    }
    return PH_OK;
}

/* Value k of r into a->at[k]. */
static ph_status run_value(const struct ph_pipeline_in *in,
                           const struct ph_study_request *r, size_t k,
                           struct ph_study_answer *a, struct ph_problem *pb)
{
    struct ph_study_value *x = &a->at[k];
    struct ph_request q = value_request(r, k);
    struct ph_cache_entry *e;
    bool hit = false, kept;
    ph_status st;

    e = pipeline_decomposition(in->cache, &q.vehicle, &hit, &kept, pb);
    if (e == NULL)
        return pb->code;
    memcpy(x->vehicle_id, cache_entry_id(e), sizeof(x->vehicle_id));
    if (pipeline_shared_cache(in))
        x->cache = hit ? "hit" : "miss";
    st = engine_compute(cache_entry_modal(e), &q, in->limits, &x->res, pb);
    if (st == PH_OK)
        st = fill_modes(cache_entry_modal(e), x, pb);
    cache_unref(e);
    return st;
}

ph_status pipeline_run_study(const struct ph_pipeline_in *in,
                             struct ph_pipeline_out *out, struct ph_problem *pb)
{
    struct ph_study_request r;
    struct ph_study_answer a;
    bool all_hits = true;
    ph_status st;

    memset(out, 0, sizeof(*out));
    memset(&a, 0, sizeof(a));
    st = codec_decode_study(in->body, in->len, in->limits, &r, pb);
    if (st != PH_OK)
        return st;
    st = check_study(in, &r, pb);
    a.req = &r;
    a.m = r.vehicles[0].m;
    if (st == PH_OK && (a.at = calloc(r.count, sizeof(*a.at))) == NULL)
        st = error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    for (size_t k = 0; st == PH_OK && k < r.count; k++) {
        st = run_value(in, &r, k, &a, pb);
        if (st != PH_OK && pb->code != PH_E_NOMEM)
            codec_study_fault(pb, &r, k);
        else if (st == PH_OK)
            all_hits &=
                a.at[k].cache != NULL && strcmp(a.at[k].cache, "hit") == 0;
    }
    if (pipeline_shared_cache(in))
        out->cache = all_hits ? "hit" : "miss";
    if (st == PH_OK) {
        out->body = in->csv ? csv_encode_study(&a, &out->len)
                            : codec_encode_study(&a, &out->len);
        if (out->body == NULL)
            st = error_fail(pb, PH_E_NOMEM, NULL,
                            "out of memory while encoding the response");
        out->held = out->len;
    }
    codec_study_answer_free(&a);
    codec_study_free(&r);
    return st;
}

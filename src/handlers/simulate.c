/*
 * POST /simulate: the time history of the contact forces (README "Time
 * histories"); the vehicle may be named by the vehicle_id of a cached one,
 * as for POST /coefficients.
 */
#include <string.h>

#include "potholed/codec.h"
#include "potholed/csv.h"
#include "potholed/engine.h"
#include "potholed/handlers.h"

void handle_simulate(struct ph_service *svc, const struct ph_http_request *req,
                     struct ph_http_reply *reply)
{
    const struct ph_limits *lim = &svc->cfg.limits;
    struct ph_problem pb;
    struct ph_request rq;
    struct ph_cache_entry *e = NULL;
    struct ph_sim_result res;
    bool hit = false, kept, csv;

    /* Two representations (JSON, CSV), so every answer varies by Accept. */
    service_add_header(reply, "Vary", "Accept");
    if (!handlers_json_body(req, reply) ||
        !handlers_negotiate(req, reply, &csv))
        return;
    error_problem_init(&pb);
    if (codec_decode_simulate(req->body, req->body_len, lim, true, &rq, &pb) !=
        PH_OK) {
        service_problem(reply, &pb);
        return;
    }
    if (rq.has_vehicle) {
        /* Refuse an excessive request before decomposing anything. */
        if (engine_check_simulate(rq.vehicle.n, rq.vehicle.m, &rq, lim, &pb) ==
            PH_OK)
            e = handlers_decomposition(svc, &rq.vehicle, &hit, &kept, &pb);
    } else {
        e = cache_get(svc->cache, rq.vehicle_id);
        hit = e != NULL;
        memcpy(reply->vehicle_id, rq.vehicle_id, sizeof(reply->vehicle_id));
        if (e == NULL)
            error_fail(&pb, PH_E_UNKNOWN_VEHICLE, "/vehicle_id",
                       "this vehicle is not in the cache (never sent, or "
                       "evicted): send the vehicle itself");
    }
    if (e == NULL) {
        service_problem(reply, &pb);
        engine_request_free(&rq);
        return;
    }
    memcpy(reply->vehicle_id, cache_entry_id(e), sizeof(reply->vehicle_id));
    reply->cache = hit ? "hit" : "miss";
    if (engine_simulate(cache_entry_modal(e), &rq, lim, &res, &pb) == PH_OK) {
        if (csv)
            reply->body = csv_encode_simulate(&res, &reply->len);
        else
            reply->body = codec_encode_simulate(cache_entry_id(e), &res,
                                                &rq.sim, reply->cache,
                                                &reply->len);
        simulate_free(&res);
        if (reply->body == NULL)
            error_fail(&pb, PH_E_NOMEM, NULL,
                       "out of memory while encoding the response");
    }
    if (reply->body != NULL) {
        reply->status = 200;
        reply->content_type = csv ? PH_CSV_MEDIA_TYPE : "application/json";
    } else {
        service_problem(reply, &pb);
    }
    cache_unref(e);
    engine_request_free(&rq);
}

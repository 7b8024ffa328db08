/*
 * POST /simulate: the time history of the contact forces (README "Time
 * histories"); the vehicle may be named by the vehicle_id of a cached one,
 * as for POST /coefficients.
 */
#include <string.h>

#include "potholed/engine.h"
#include "server/handlers.h"
#include "json/codec.h"
#include "json/csv.h"

void handle_simulate(struct ph_service *svc, const struct ph_http_request *req,
                     struct ph_http_reply *reply)
{
    const struct ph_limits *lim = &svc->cfg.limits;
    struct ph_problem pb;
    struct ph_request rq;
    struct ph_cache_entry *e = NULL;
    struct ph_sim_result res;
    bool csv;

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
    e = handlers_request_entry(svc, &rq, engine_check_simulate, reply, &pb);
    if (e == NULL) {
        service_problem(reply, &pb);
        engine_request_free(&rq);
        return;
    }
    if (engine_simulate(cache_entry_modal(e), &rq, lim, &res, &pb) == PH_OK) {
        if (csv)
            reply->body = csv_encode_simulate(&res, &reply->len);
        else
            reply->body = codec_encode_simulate(
                cache_entry_id(e), &res, &rq.sim, reply->cache, &reply->len);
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

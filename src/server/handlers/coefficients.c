/*
 * POST /coefficients: the compute request of the command line, where the
 * vehicle may instead be named by the vehicle_id of a cached one.
 */
#include <stdio.h>
#include <string.h>

#include "potholed/engine.h"
#include "server/handlers.h"
#include "json/codec.h"
#include "json/csv.h"

void handle_coefficients(struct ph_service *svc,
                         const struct ph_http_request *req,
                         struct ph_http_reply *reply)
{
    const struct ph_limits *lim = &svc->cfg.limits;
    struct ph_problem pb;
    struct ph_request rq;
    struct ph_cache_entry *e = NULL;
    struct ph_result res;
    bool csv;

    /* The answer depends on Accept, whatever it turns out to be. */
    service_add_header(reply, "Vary", "Accept");
    if (!handlers_json_body(req, reply) ||
        !handlers_negotiate(req, reply, &csv))
        return;
    error_problem_init(&pb);
    if (codec_decode_request(req->body, req->body_len, lim, true, &rq, &pb) !=
        PH_OK) {
        service_problem(reply, &pb);
        return;
    }
    e = handlers_request_entry(svc, &rq, engine_check_cost, reply, &pb);
    if (e == NULL) {
        service_problem(reply, &pb);
        engine_request_free(&rq);
        return;
    }
    if (engine_compute(cache_entry_modal(e), &rq, lim, &res, &pb) == PH_OK) {
        size_t tl;
        const char *text = cache_entry_text(e, &tl);

        if (csv)
            reply->body = csv_encode_coefficients(&rq, &res, &reply->len);
        else
            reply->body = codec_encode_response(
                cache_entry_id(e), cache_entry_modal(e), text, tl, &res,
                reply->cache, &reply->len);
        coefficients_free(&res);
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

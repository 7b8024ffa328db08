/*
 * POST /coefficients, POST /simulate, POST /bridges and POST /studies: a
 * request document
 * through the pipeline, answered as JSON or CSV; the vehicle may instead
 * be named by the vehicle_id of a cached one.
 */
#include <string.h>

#include "pipeline/pipeline.h"
#include "server/handlers.h"
#include "json/csv.h"

/* Every route: the media type, Accept, then the pipeline. */
static void run(struct ph_service *svc, const struct ph_http_request *req,
                struct ph_http_reply *reply, enum ph_job job)
{
    struct ph_pipeline_in in = {.job = job,
                                .body = req->body,
                                .len = req->body_len,
                                .limits = &svc->cfg.limits,
                                .cache = svc->cache,
                                .prepared = req->prepared,
                                .stream_above = PH_STREAM_ABOVE};
    struct ph_pipeline_out out;
    struct ph_problem pb;

    /* Two representations (JSON, CSV), so every answer varies by Accept. */
    service_add_header(reply, "Vary", "Accept");
    if (!handlers_json_body(req, reply) ||
        !handlers_negotiate(req, reply, &in.csv))
        return;
    error_problem_init(&pb);
    if (pipeline_run(&in, &out, &pb) == PH_OK) {
        reply->status = 200;
        reply->body = out.body;
        reply->len = out.len;
        reply->stream = out.stream;
        reply->held = out.held;
        reply->content_type = in.csv ? PH_CSV_MEDIA_TYPE : "application/json";
    } else {
        service_problem(reply, &pb);
    }
    memcpy(reply->vehicle_id, out.vehicle_id, sizeof(reply->vehicle_id));
    reply->cache = out.cache;
}

bool handlers_cheap(struct ph_service *svc, const struct ph_http_request *req)
{
    struct ph_limits lim = svc->cfg.limits;
    struct ph_pipeline_in in = {.body = req->body,
                                .len = req->body_len,
                                .limits = &lim,
                                .cache = svc->cache};

    if (req->body == NULL || req->body_len > PH_INLINE_BODY)
        return false;
    if (strcmp(req->path, routes_path(PH_ROUTE_COEFFICIENTS)) == 0)
        in.job = PH_JOB_COEFFICIENTS;
    else if (strcmp(req->path, routes_path(PH_ROUTE_SIMULATE)) == 0)
        in.job = PH_JOB_SIMULATE;
    else
        return false; /* a bridge too: its cost needs the decomposition */
    if (lim.max_curve_values > PH_INLINE_VALUES)
        lim.max_curve_values = PH_INLINE_VALUES;
    return pipeline_cheap(&in, PH_INLINE_WORK, PH_INLINE_DOFS, req->prepared);
}

void handle_coefficients(struct ph_service *svc,
                         const struct ph_http_request *req,
                         struct ph_http_reply *reply)
{
    run(svc, req, reply, PH_JOB_COEFFICIENTS);
}

void handle_simulate(struct ph_service *svc, const struct ph_http_request *req,
                     struct ph_http_reply *reply)
{
    run(svc, req, reply, PH_JOB_SIMULATE);
}

void handle_bridges(struct ph_service *svc, const struct ph_http_request *req,
                    struct ph_http_reply *reply)
{
    run(svc, req, reply, PH_JOB_BRIDGE);
}

void handle_studies(struct ph_service *svc, const struct ph_http_request *req,
                    struct ph_http_reply *reply)
{
    run(svc, req, reply, PH_JOB_STUDY);
}

/*
 * POST /vehicles decomposes and caches a vehicle; GET /vehicles/{id} shows
 * a cached one.  Both answer the vehicle document (docs/api.md).
 */
#include <stdio.h>
#include <string.h>

#include "pipeline/pipeline.h"
#include "potholed/engine.h"
#include "server/handlers.h"
#include "json/codec.h"

/* The vehicle document of a referenced entry into reply. */
static void vehicle_reply(struct ph_http_reply *reply, struct ph_cache_entry *e,
                          int status)
{
    struct ph_problem pb;
    size_t tl;
    const char *text = cache_entry_text(e, &tl);

    reply->body = codec_encode_vehicle(cache_entry_id(e), cache_entry_modal(e),
                                       text, tl, &reply->len);
    memcpy(reply->vehicle_id, cache_entry_id(e), sizeof(reply->vehicle_id));
    if (reply->body == NULL) {
        error_problem_init(&pb);
        error_fail(&pb, PH_E_NOMEM, NULL,
                   "out of memory while encoding the response");
        service_problem(reply, &pb);
        return;
    }
    reply->status = status;
    reply->content_type = "application/json";
}

void handle_vehicles_post(struct ph_service *svc,
                          const struct ph_http_request *req,
                          struct ph_http_reply *reply)
{
    struct ph_problem pb;
    struct ph_vehicle v;
    struct ph_cache_entry *e;
    bool hit = false, kept = false;

    if (!handlers_json_body(req, reply))
        return;
    error_problem_init(&pb);
    if (codec_decode_vehicle_document(req->body, req->body_len,
                                      &svc->cfg.limits, &v, &pb) != PH_OK) {
        service_problem(reply, &pb);
        return;
    }
    /* A damped vehicle's exact decomposition has a cost of its own. */
    if (engine_check_vehicle(&v, &svc->cfg.limits, &pb) == PH_OK)
        e = pipeline_decomposition(svc->cache, &v, &hit, &kept, &pb);
    else
        e = NULL;
    vehicle_free(&v);
    if (e != NULL && !kept) {
        /* A Location that would 404 at once is no answer. */
        error_fail(&pb, PH_E_LIMIT, "/vehicle",
                   "its decomposition (%zu bytes) is larger than the whole "
                   "cache (--cache-bytes %zu): it cannot be kept; send it "
                   "with each POST /coefficients instead",
                   cache_entry_bytes(e), svc->cfg.cache_bytes);
        cache_unref(e);
        e = NULL;
    }
    if (e == NULL) {
        service_problem(reply, &pb);
        return;
    }
    reply->cache = hit ? "hit" : "miss";
    vehicle_reply(reply, e, hit ? 200 : 201);
    if (reply->status < 300)
        snprintf(reply->location, sizeof(reply->location), "%s%s",
                 routes_path(PH_ROUTE_VEHICLE), cache_entry_id(e));
    cache_unref(e);
}

void handle_vehicle_get(struct ph_service *svc,
                        const struct ph_http_request *req,
                        struct ph_http_reply *reply)
{
    const char *id = req->path + strlen(routes_path(PH_ROUTE_VEHICLE));
    struct ph_cache_entry *e = NULL;

    if (codec_is_vehicle_id(id))
        e = cache_get(svc->cache, id);
    if (e == NULL) {
        service_refuse(reply, PH_E_UNKNOWN_VEHICLE,
                       "no such vehicle in the cache (never sent, or "
                       "evicted): POST it to /vehicles");
        return;
    }
    reply->cache = "hit";
    /* The id is the hash of the vehicle's content: the document under it
     * never changes (only its presence in the cache does). */
    snprintf(reply->etag, sizeof(reply->etag), "\"%s\"", cache_entry_id(e));
    if (handlers_not_modified(req, reply, reply->etag,
                              "public, max-age=31536000, immutable")) {
        vehicle_reply(reply, e, 304);
        if (reply->status == 304)
            reply->content_type = NULL;
    } else {
        vehicle_reply(reply, e, 200);
    }
    cache_unref(e);
}

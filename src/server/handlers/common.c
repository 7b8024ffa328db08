/*
 * handlers/common: what the POST handlers share: the media type check and
 * the cache-or-decompose step.
 */
#include <string.h>
#include <strings.h>

#include "potholed/engine.h"
#include "server/handlers.h"
#include "server/negotiate.h"
#include "json/codec.h"

bool handlers_json_body(const struct ph_http_request *req,
                        struct ph_http_reply *reply)
{
    const char *ct = req->content_type;
    size_t len = strlen("application/json");

    /* The media type, case-insensitively, with optional parameters. */
    if (ct != NULL && strncasecmp(ct, "application/json", len) == 0 &&
        (ct[len] == '\0' || ct[len] == ';' || ct[len] == ' '))
        return true;
    service_refuse(reply, PH_E_MEDIA_TYPE,
                   "the body must be JSON: send Content-Type: "
                   "application/json");
    return false;
}

bool handlers_negotiate(const struct ph_http_request *req,
                        struct ph_http_reply *reply, bool *csv)
{
    static const char *const OFFERED[] = {"application/json", "text/csv"};
    size_t chosen;

    if (!negotiate_media(req->accept, OFFERED, 2, &chosen)) {
        /* RFC 9110 lets a server ignore an Accept it cannot meet; a
         * pipeline that asks for a type it cannot parse is better told. */
        service_refuse(reply, PH_E_NOT_ACCEPTABLE,
                       "this route answers application/json or text/csv: "
                       "send an Accept that takes one of them");
        return false;
    }
    *csv = chosen == 1;
    return true;
}

struct ph_cache_entry *handlers_decomposition(struct ph_service *svc,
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
    e = cache_get(svc->cache, id);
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
    e = cache_put_text(svc->cache, id, &md, text, text_len, &inserted);
    if (e == NULL) {
        error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
        return NULL;
    }
    /* Not inserted but found: another request inserted it meanwhile. */
    *kept = inserted || cache_holds(svc->cache, id);
    return e;
}

struct ph_cache_entry *handlers_request_entry(struct ph_service *svc,
                                              const struct ph_request *rq,
                                              ph_cost_check check,
                                              struct ph_http_reply *reply,
                                              struct ph_problem *pb)
{
    struct ph_cache_entry *e = NULL;
    bool hit = false, kept;

    if (rq->has_vehicle) {
        /* Refuse an excessive request before decomposing anything. */
        if (check(rq->vehicle.n, rq->vehicle.m, rq, &svc->cfg.limits, pb) ==
            PH_OK)
            e = handlers_decomposition(svc, &rq->vehicle, &hit, &kept, pb);
    } else {
        e = cache_get(svc->cache, rq->vehicle_id);
        hit = e != NULL;
        memcpy(reply->vehicle_id, rq->vehicle_id, sizeof(reply->vehicle_id));
        if (e == NULL)
            error_fail(pb, PH_E_UNKNOWN_VEHICLE, "/vehicle_id",
                       "this vehicle is not in the cache (never sent, or "
                       "evicted): send the vehicle itself");
    }
    if (e != NULL) {
        memcpy(reply->vehicle_id, cache_entry_id(e), sizeof(reply->vehicle_id));
        reply->cache = hit ? "hit" : "miss";
    }
    return e;
}

/*
 * service: the shared state of the daemon and the problem replies every
 * layer uses.
 */
#include "server/service.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json/codec.h"

ph_status service_init(struct ph_service *svc, const struct ph_config *cfg,
                       const char *openapi, size_t openapi_len)
{
    memset(svc, 0, sizeof(*svc));
    svc->cfg = *cfg;
    svc->cache = cache_new(cfg->cache_entries, cfg->cache_bytes);
    svc->metrics = metrics_new();
    if (svc->cache == NULL || svc->metrics == NULL) {
        service_free(svc);
        return PH_E_NOMEM;
    }
    atomic_init(&svc->draining, false);
    atomic_init(&svc->stopping, false);
    svc->openapi = openapi;
    svc->openapi_len = openapi_len;
    return PH_OK;
}

void service_free(struct ph_service *svc)
{
    cache_free(svc->cache);
    metrics_free(svc->metrics);
    memset(svc, 0, sizeof(*svc));
}

/* The document of last resort, when even a problem cannot be encoded. */
static const char OOM_PROBLEM[] =
    "{\"type\":\"/problems/out-of-memory\",\"title\":\"Out of memory\","
    "\"status\":500,\"detail\":\"out of memory\",\"errors\":[]}";

void service_problem(struct ph_http_reply *reply, const struct ph_problem *pb)
{
    ph_status code = pb->code == PH_OK ? PH_E_INTERNAL : pb->code;

    free(reply->body);
    reply->body = codec_encode_problem(pb, &reply->len);
    reply->static_body = NULL;
    reply->content_type = "application/problem+json";
    reply->status = error_http_status(code);
    if (reply->body == NULL) {
        reply->static_body = OOM_PROBLEM;
        reply->len = sizeof(OOM_PROBLEM) - 1;
        reply->status = 500;
    }
}

void service_refuse(struct ph_http_reply *reply, ph_status code,
                    const char *detail)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    error_fail(&pb, code, NULL, "%s", detail);
    service_problem(reply, &pb);
}

void service_add_header(struct ph_http_reply *reply, const char *name,
                        const char *value)
{
    if (reply->nheaders < PH_REPLY_HEADERS) {
        reply->headers[reply->nheaders].name = name;
        reply->headers[reply->nheaders].value = value;
        reply->nheaders++;
    }
}

void service_reply_free(struct ph_http_reply *reply)
{
    free(reply->body);
    memset(reply, 0, sizeof(*reply));
}

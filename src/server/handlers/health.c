/*
 * GET /livez, /readyz, /metrics and /openapi.yaml: the operational routes.
 */
#include <stdatomic.h>

#include "server/handlers.h"

static void fixed(struct ph_http_reply *reply, int status, const char *type,
                  const char *body, size_t len)
{
    reply->status = status;
    reply->content_type = type;
    reply->static_body = body;
    reply->len = len;
}

void handle_livez(struct ph_service *svc, const struct ph_http_request *req,
                  struct ph_http_reply *reply)
{
    static const char OK[] = "{\"status\":\"ok\"}";

    (void)svc;
    (void)req;
    fixed(reply, 200, "application/json", OK, sizeof(OK) - 1);
}

void handle_readyz(struct ph_service *svc, const struct ph_http_request *req,
                   struct ph_http_reply *reply)
{
    static const char READY[] = "{\"status\":\"ready\"}";

    (void)req;
    if (atomic_load(&svc->draining)) {
        service_refuse(reply, PH_E_DRAINING,
                       "draining after SIGTERM: send new requests elsewhere");
        return;
    }
    fixed(reply, 200, "application/json", READY, sizeof(READY) - 1);
}

void handle_metrics(struct ph_service *svc, const struct ph_http_request *req,
                    struct ph_http_reply *reply)
{
    (void)req;
    reply->body =
        metrics_render(svc->metrics, svc->cache,
                       atomic_load(&svc->draining) ? 1 : 0, &reply->len);
    if (reply->body == NULL) {
        service_refuse(reply, PH_E_NOMEM, "out of memory");
        return;
    }
    reply->status = 200;
    reply->content_type = "text/plain; version=0.0.4; charset=utf-8";
}

void handle_openapi(struct ph_service *svc, const struct ph_http_request *req,
                    struct ph_http_reply *reply)
{
    /* The spec is built into the binary: it changes with the binary
     * only, so a client revalidates (cheaply: a 304). */
    if (handlers_not_modified(req, reply, svc->openapi_etag, "no-cache"))
        fixed(reply, 304, NULL, svc->openapi, svc->openapi_len);
    else
        fixed(reply, 200, "application/yaml", svc->openapi, svc->openapi_len);
}

/*
 * GET / and GET /assets/{name}: the dashboard, served from the files built
 * into the binary (assets.h).  The page is revalidated on every load
 * (no-cache with an ETag, 304 when it has not changed); the files it names
 * carry a hash of their content in their names, so they are cached for a
 * year and never revalidated.  The page runs under a Content-Security-Policy
 * that allows this origin only and no inline script or style, so the
 * dashboard makes no request to any other origin and works offline.
 */
#include <string.h>

#include "server/handlers.h"

/* Every file of the dashboard is same-origin; the API calls are fetches
 * to this origin (connect-src), and nothing may frame the page. */
static const char CSP[] =
    "default-src 'self'; script-src 'self'; style-src 'self'; "
    "img-src 'self'; connect-src 'self'; object-src 'none'; "
    "base-uri 'none'; form-action 'self'; frame-ancestors 'none'";

static const struct ph_asset *find(const struct ph_service *svc,
                                   const char *path)
{
    for (size_t i = 0; i < svc->nassets; i++)
        if (strcmp(svc->assets[i].path, path) == 0)
            return &svc->assets[i];
    return NULL;
}

static void serve(const struct ph_asset *a, const struct ph_http_request *req,
                  struct ph_http_reply *reply, const char *cache_control)
{
    service_add_header(reply, "X-Content-Type-Options", "nosniff");
    if (strcmp(a->path, "/") == 0) {
        service_add_header(reply, "Content-Security-Policy", CSP);
        service_add_header(reply, "Referrer-Policy", "no-referrer");
    }
    if (handlers_not_modified(req, reply, a->etag, cache_control)) {
        reply->status = 304;
        reply->content_type = NULL;
    } else {
        reply->status = 200;
        reply->content_type = a->content_type;
    }
    reply->static_body = a->body;
    reply->len = a->len;
}

void handle_dashboard(struct ph_service *svc, const struct ph_http_request *req,
                      struct ph_http_reply *reply)
{
    const struct ph_asset *a = find(svc, "/");

    if (a == NULL) {
        service_refuse(reply, PH_E_NOT_FOUND,
                       "this build of potholed has no dashboard");
        return;
    }
    serve(a, req, reply, "no-cache");
}

void handle_asset(struct ph_service *svc, const struct ph_http_request *req,
                  struct ph_http_reply *reply)
{
    const struct ph_asset *a = find(svc, req->path);

    if (a == NULL || strcmp(req->path, "/") == 0) {
        service_refuse(reply, PH_E_NOT_FOUND,
                       "no such dashboard file; GET / names the current ones");
        return;
    }
    serve(a, req, reply, "public, max-age=31536000, immutable");
}

/*
 * routes: the static route table (GNU Taler's exchange does the same):
 * each path with the methods it answers.  An unknown path is 404; a known
 * path with another method is 405 with Allow; OPTIONS answers 204 with
 * Allow (the HTTP layer adds the CORS headers of a preflight).  When the
 * daemon has a bearer token, a protected route asked without it is 401.
 */
#include <stdio.h>
#include <string.h>

#include "pipeline/hash.h"
#include "server/auth.h"
#include "server/handlers.h"
#include "server/service.h"

struct route {
    const char *method;
    const char *path; /* exact, or a prefix when prefix is set */
    bool prefix;      /* "/vehicles/" followed by one segment   */
    enum ph_route id;
    ph_handler *handler;
};

static const struct route ROUTES[] = {
    {.method = "POST",
     .path = "/coefficients",
     .id = PH_ROUTE_COEFFICIENTS,
     .handler = handle_coefficients},
    {.method = "POST",
     .path = "/simulate",
     .id = PH_ROUTE_SIMULATE,
     .handler = handle_simulate},
    {.method = "POST",
     .path = "/vehicles",
     .id = PH_ROUTE_VEHICLES,
     .handler = handle_vehicles_post},
    {.method = "GET",
     .path = "/vehicles/",
     .prefix = true,
     .id = PH_ROUTE_VEHICLE,
     .handler = handle_vehicle_get},
    {.method = "GET",
     .path = "/livez",
     .id = PH_ROUTE_LIVEZ,
     .handler = handle_livez},
    {.method = "GET",
     .path = "/readyz",
     .id = PH_ROUTE_READYZ,
     .handler = handle_readyz},
    {.method = "GET",
     .path = "/metrics",
     .id = PH_ROUTE_METRICS,
     .handler = handle_metrics},
    {.method = "GET",
     .path = "/openapi.yaml",
     .id = PH_ROUTE_OPENAPI,
     .handler = handle_openapi},
    {.method = "GET",
     .path = "/",
     .id = PH_ROUTE_DASHBOARD,
     .handler = handle_dashboard},
    {.method = "GET",
     .path = "/assets/",
     .prefix = true,
     .id = PH_ROUTE_ASSET,
     .handler = handle_asset},
};

#define NROUTES (sizeof(ROUTES) / sizeof(ROUTES[0]))

static bool path_matches(const struct route *r, const char *path)
{
    size_t len = strlen(r->path);

    if (!r->prefix)
        return strcmp(path, r->path) == 0;
    /* One non-empty segment after the prefix. */
    return strncmp(path, r->path, len) == 0 && path[len] != '\0' &&
           strchr(path + len, '/') == NULL;
}

/* GET routes answer HEAD too (libmicrohttpd drops the body). */
static bool method_matches(const struct route *r, const char *method)
{
    return strcmp(method, r->method) == 0 ||
           (strcmp(r->method, "GET") == 0 && strcmp(method, "HEAD") == 0);
}

static const struct route *lookup(const char *path)
{
    for (size_t i = 0; i < NROUTES; i++)
        if (path_matches(&ROUTES[i], path))
            return &ROUTES[i];
    return NULL;
}

/*
 * Open without a token: liveness and readiness probes (a kubelet, a load
 * balancer) and Prometheus scrapers seldom carry credentials, and these
 * routes tell nothing but health and counters.  The dashboard's page and
 * files are open too: a browser cannot send a bearer token when it
 * navigates, they are the same for everyone (the source tree's web/), and
 * the page asks for the token before it calls a protected route.
 */
static bool open_route(enum ph_route id)
{
    return id == PH_ROUTE_LIVEZ || id == PH_ROUTE_READYZ ||
           id == PH_ROUTE_METRICS || id == PH_ROUTE_DASHBOARD ||
           id == PH_ROUTE_ASSET;
}

bool routes_authorize(const struct ph_service *svc,
                      const struct ph_http_request *req,
                      struct ph_http_reply *reply)
{
    const struct route *r;
    enum ph_auth_verdict v;

    if (!svc->cfg.auth)
        return true;
    r = lookup(req->path);
    /* A CORS preflight is sent by the browser itself, and the Fetch
     * standard never lets it carry credentials: refusing it would make
     * every cross-origin call fail before it is made, so OPTIONS stays
     * open (it answers only Allow and the CORS headers). */
    if (r == NULL || strcmp(req->method, "OPTIONS") == 0 ||
        !method_matches(r, req->method) || open_route(r->id))
        return true;
    v = auth_check(svc->cfg.auth_digest, req->authorization,
                   req->authorizations);
    if (v == PH_AUTH_OK)
        return true;
    reply->route = r->id;
    reply->allow[0] = '\0';
    /* RFC 6750 section 3: a challenge always, an error code only when a
     * bearer credential was sent and refused. */
    if (v == PH_AUTH_MISSING) {
        service_refuse(reply, PH_E_UNAUTHORIZED,
                       "this route needs a bearer token: send "
                       "Authorization: Bearer <token>");
        reply->www_authenticate = "Bearer realm=\"potholed\"";
    } else {
        service_refuse(reply, PH_E_UNAUTHORIZED,
                       "the bearer token was not accepted");
        reply->www_authenticate =
            "Bearer realm=\"potholed\", error=\"invalid_token\"";
    }
    return false;
}

bool routes_takes_body(const struct ph_http_request *req)
{
    const struct route *r = lookup(req->path);

    return r != NULL && strcmp(r->method, "POST") == 0 &&
           strcmp(req->method, "POST") == 0;
}

const char *routes_allow(const char *path)
{
    for (size_t i = 0; i < NROUTES; i++)
        if (path_matches(&ROUTES[i], path))
            return strcmp(ROUTES[i].method, "GET") == 0 ? "GET, HEAD, OPTIONS"
                                                        : "POST, OPTIONS";
    return "";
}

void routes_dispatch(struct ph_service *svc, const struct ph_http_request *req,
                     struct ph_http_reply *reply)
{
    const struct route *found = lookup(req->path);

    reply->route = PH_ROUTE_NONE;
    if (found == NULL) {
        struct ph_problem pb;

        error_problem_init(&pb);
        error_fail(&pb, PH_E_NOT_FOUND, NULL,
                   "no route %s; see GET /openapi.yaml for the routes",
                   strlen(req->path) < 100 ? req->path : "of that name");
        service_problem(reply, &pb);
        return;
    }
    reply->route = found->id;
    {
        const char *allow = routes_allow(req->path); /* a short constant */
        size_t n = strlen(allow);

        if (n >= sizeof(reply->allow))
            n = sizeof(reply->allow) - 1;
        memcpy(reply->allow, allow, n);
        reply->allow[n] = '\0';
    }
    if (strcmp(req->method, "OPTIONS") == 0) {
        reply->status = 204;
        reply->content_type = NULL;
        return;
    }
    if (!method_matches(found, req->method)) {
        struct ph_problem pb;

        error_problem_init(&pb);
        error_fail(&pb, PH_E_METHOD, NULL, "%s answers %s only",
                   metrics_route_label(found->id), reply->allow);
        service_problem(reply, &pb);
        return;
    }
    reply->allow[0] = '\0';
    if (!routes_authorize(svc, req, reply))
        return;
    found->handler(svc, req, reply);
}

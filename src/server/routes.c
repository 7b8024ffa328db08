/*
 * routes: the static route table (GNU Taler's exchange does the same):
 * each path with the methods it answers.  An unknown path is 404; a known
 * path with another method is 405 with Allow; OPTIONS answers 204 with
 * Allow (the HTTP layer adds the CORS headers of a preflight).  When the
 * daemon has a bearer token, a protected route asked without it is 401.
 */
#include "server/routes.h"

#include <string.h>

#include "server/auth.h"
#include "server/message.h"
#include "server/service.h"

struct route {
    const char *method;
    const char *path; /* exact, or a prefix when prefix is set */
    size_t path_len;
    bool prefix; /* "/vehicles/" followed by one segment   */
    bool open;   /* answered without a bearer token        */
    const char *allow;
    enum ph_route id;
    ph_handler *handler;
};

/* The Allow text of a route, from its METHOD column. */
#define ROUTE_ALLOW_GET  "GET, HEAD, OPTIONS"
#define ROUTE_ALLOW_POST "POST, OPTIONS"
/* The methods of the server as a whole (OPTIONS *, CONNECT). */
#define ROUTES_SERVER_ALLOW  "GET, HEAD, POST, OPTIONS"
#define ROUTE_OPEN_OPEN      true
#define ROUTE_OPEN_PROTECTED false

static const struct route ROUTES[] = {
#define ROUTE_ROW(rid, rmethod, rpath, rsegment, rhandler, rauth)              \
    {.method = #rmethod,                                                       \
     .path = rpath,                                                            \
     .path_len = sizeof(rpath) - 1,                                            \
     .prefix = sizeof(rsegment) > 1,                                           \
     .open = ROUTE_OPEN_##rauth,                                               \
     .allow = ROUTE_ALLOW_##rmethod,                                           \
     .id = PH_ROUTE_##rid,                                                     \
     .handler = rhandler},
    PH_ROUTES(ROUTE_ROW)
#undef ROUTE_ROW
};

#define NROUTES (sizeof(ROUTES) / sizeof(ROUTES[0]))

/* Each route's PATH column and its metrics label (PATH SEGMENT). */
static const struct {
    const char *path, *label;
} NAMES[PH_ROUTE_COUNT] = {
#define ROUTE_NAMES(rid, rmethod, rpath, rsegment, rhandler, rauth)            \
    [PH_ROUTE_##rid] = {rpath, rpath rsegment},
    PH_ROUTES(ROUTE_NAMES)
#undef ROUTE_NAMES
};

const char *routes_label(enum ph_route r)
{
    if ((unsigned)r >= PH_ROUTE_COUNT || NAMES[r].label == NULL)
        return "unknown";
    return NAMES[r].label;
}

bool routes_batch(enum ph_route r)
{
    return r == PH_ROUTE_COEFFICIENTS || r == PH_ROUTE_SIMULATE ||
           r == PH_ROUTE_BRIDGES || r == PH_ROUTE_STUDIES;
}

const char *routes_path(enum ph_route r)
{
    if ((unsigned)r >= PH_ROUTE_COUNT || NAMES[r].path == NULL)
        return "";
    return NAMES[r].path;
}

static bool path_matches(const struct route *r, const char *path)
{
    size_t len = r->path_len;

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
        !method_matches(r, req->method) || r->open)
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
            return ROUTES[i].allow;
    return "";
}

void routes_dispatch(struct ph_service *svc, const struct ph_http_request *req,
                     struct ph_http_reply *reply)
{
    const struct route *found = lookup(req->path);

    reply->route = PH_ROUTE_NONE;
    if (strcmp(req->method, "CONNECT") == 0 ||
        (strcmp(req->path, "*") == 0 && strcmp(req->method, "OPTIONS") == 0)) {
        /* RFC 9110 sections 9.3.6 and 9.3.7: CONNECT asks for a tunnel,
         * which no resource here opens (405), and OPTIONS * asks about
         * the server as a whole (204).  Allow names the methods of the
         * server. */
        memcpy(reply->allow, ROUTES_SERVER_ALLOW, sizeof(ROUTES_SERVER_ALLOW));
        if (strcmp(req->method, "OPTIONS") == 0) {
            reply->status = 204;
            reply->content_type = NULL;
        } else {
            service_refuse(reply, PH_E_METHOD,
                           "CONNECT is not supported: this server opens no "
                           "tunnels");
        }
        return;
    }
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
        const char *allow = found->allow; /* a short constant */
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
                   routes_label(found->id), reply->allow);
        service_problem(reply, &pb);
        return;
    }
    reply->allow[0] = '\0';
    if (!routes_authorize(svc, req, reply))
        return;
    found->handler(svc, req, reply);
}

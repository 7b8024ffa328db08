/*
 * routes: the one route table of the daemon, and the dispatcher's API.
 *
 * PH_ROUTES is an X-macro: each row X(ID, METHOD, PATH, SEGMENT, HANDLER,
 * AUTH) is one route.  ID names PH_ROUTE_<ID>; METHOD is GET (which
 * answers HEAD too) or POST; PATH is the exact path, or with SEGMENT
 * non-empty the prefix that one more non-empty segment follows; the
 * metrics label is PATH SEGMENT ("/vehicles/{id}"); HANDLER is the
 * ph_handler that answers; AUTH is OPEN or PROTECTED (a bearer token is
 * needed when the daemon has one).  The enum ph_route, the handler
 * prototypes (server/handlers.h), the metrics labels (server/metrics.c),
 * the dispatcher, its 405 Allow and OPTIONS (server/routes.c) all come
 * from it.  The rows' order is the order of the metrics exposition.
 *
 * Open without a token: liveness and readiness probes (a kubelet, a load
 * balancer) and Prometheus scrapers seldom carry credentials, and these
 * routes tell nothing but health and counters.  The dashboard's page and
 * files are open too: a browser cannot send a bearer token when it
 * navigates, they are the same for everyone (the source tree's web/), and
 * the page asks for the token before it calls a protected route.
 */
#ifndef POTHOLED_ROUTES_H
#define POTHOLED_ROUTES_H

#include <stdbool.h>

/* clang-format off */
#define PH_ROUTES(X)                                                          \
    X(COEFFICIENTS, POST, "/coefficients", "",       handle_coefficients,  PROTECTED) \
    X(VEHICLES,     POST, "/vehicles",     "",       handle_vehicles_post, PROTECTED) \
    X(VEHICLE,      GET,  "/vehicles/",    "{id}",   handle_vehicle_get,   PROTECTED) \
    X(LIVEZ,        GET,  "/livez",        "",       handle_livez,         OPEN)      \
    X(READYZ,       GET,  "/readyz",       "",       handle_readyz,        OPEN)      \
    X(METRICS,      GET,  "/metrics",      "",       handle_metrics,       OPEN)      \
    X(OPENAPI,      GET,  "/openapi.yaml", "",       handle_openapi,       PROTECTED) \
    X(DASHBOARD,    GET,  "/",             "",       handle_dashboard,     OPEN)      \
    X(ASSET,        GET,  "/assets/",      "{name}", handle_asset,         OPEN)      \
    X(SIMULATE,     POST, "/simulate",     "",       handle_simulate,      PROTECTED) \
    X(BRIDGES,      POST, "/bridges",      "",       handle_bridges,       PROTECTED) \
    X(STUDIES,      POST, "/studies",      "",       handle_studies,       PROTECTED)
/* clang-format on */

/* The routes, for labels; PH_ROUTE_NONE is an unknown path. */
enum ph_route {
#define PH_ROUTE_ENUM(id, method, path, segment, handler, auth) PH_ROUTE_##id,
    PH_ROUTES(PH_ROUTE_ENUM)
#undef PH_ROUTE_ENUM
        PH_ROUTE_NONE,
    PH_ROUTE_COUNT
};

struct ph_service;
struct ph_http_request;
struct ph_http_reply;

/* What every route's handler is: it fills reply from req. */
typedef void ph_handler(struct ph_service *svc,
                        const struct ph_http_request *req,
                        struct ph_http_reply *reply);

#define PH_ROUTE_HANDLER(id, method, path, segment, handler, auth)             \
    ph_handler handler;
PH_ROUTES(PH_ROUTE_HANDLER)
#undef PH_ROUTE_HANDLER

/* The route's label ("/vehicles/{id}" for PH_ROUTE_VEHICLE, "unknown" for
 * PH_ROUTE_NONE). */
const char *routes_label(enum ph_route r);

/* The route's PATH column ("/vehicles/" for PH_ROUTE_VEHICLE: its prefix),
 * a static string, or "" for PH_ROUTE_NONE. */
const char *routes_path(enum ph_route r);

/* Whether route r takes NDJSON batches (Content-Type: application/x-ndjson,
 * server/batch.h): the four POST routes of a request document. */
bool routes_batch(enum ph_route r);

/*
 * Routes a request (STYLE.md: a table, not an if-chain): an unknown path is
 * 404, a known path with another method 405 with Allow, OPTIONS 204 with
 * Allow, a protected route without the right token 401 (routes_authorize);
 * otherwise the route's handler fills reply.  Never fails: every failure
 * becomes a problem reply.
 */
void routes_dispatch(struct ph_service *svc, const struct ph_http_request *req,
                     struct ph_http_reply *reply);

/*
 * The bearer-token check of routes_dispatch on its own, so that the HTTP
 * layer can refuse a request from its headers before it reads a body.
 * Returns true when the request may go on: the daemon has no token, the
 * credentials are right, or the route is open (GET and HEAD of /livez,
 * /readyz and /metrics, OPTIONS everywhere), unknown or asked with a
 * method it does not answer (routes_dispatch answers 404 or 405 then).
 * Otherwise fills reply with the 401 and its WWW-Authenticate and returns
 * false.
 */
bool routes_authorize(const struct ph_service *svc,
                      const struct ph_http_request *req,
                      struct ph_http_reply *reply);

/*
 * True when the request's answer depends on its body: a POST to a route
 * that answers POST.  Every other answer (404, 405, OPTIONS, the GET
 * routes) is the same whatever body comes, so the HTTP layer may give it
 * without reading one.
 */
bool routes_takes_body(const struct ph_http_request *req);

/* The Allow header of a path ("" when the path is unknown). */
const char *routes_allow(const char *path);

#endif

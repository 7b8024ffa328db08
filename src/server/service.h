/*
 * service: what every handler shares: the configuration, the cache, the
 * metrics and the draining flag, and the network-free request and reply
 * that the HTTP layer translates from and to libmicrohttpd.  Handlers see
 * only these structs, so the Criterion suites call them without a socket.
 */
#ifndef POTHOLED_SERVICE_H
#define POTHOLED_SERVICE_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stddef.h>

#include "pipeline/cache.h"
#include "potholed/error.h"
#include "server/assets.h"
#include "server/config.h"
#include "server/metrics.h"

struct ph_service {
    struct ph_config cfg;
    struct ph_cache *cache;
    struct ph_metrics *metrics;
    atomic_bool draining;
    /* Set when the drain is over, just before the daemon stops: a request
     * begun after it is refused without an answer (its connection
     * closed), since libmicrohttpd would not send one any more. */
    atomic_bool stopping;
    const char *openapi; /* the spec, embedded at build time (borrowed) */
    size_t openapi_len;
    /* The dashboard's files (borrowed; NULL and 0 serve no dashboard):
     * main sets them after service_init. */
    const struct ph_asset *assets;
    size_t nassets;
};

/* One request as the handlers see it; every pointer is borrowed. */
struct ph_http_request {
    const char *method;       /* "GET", "POST", ...                  */
    const char *path;         /* without the query                   */
    const char *content_type; /* NULL when absent                    */
    const char *body;         /* NULL when there is none             */
    size_t body_len;
    const char *authorization; /* the first Authorization, or NULL    */
    size_t authorizations;     /* how many Authorization headers came */
    const char *accept;        /* every Accept, comma-joined, or NULL */
    const char *if_none_match; /* the first If-None-Match, or NULL    */
};

/* Headers a reply adds beside the ones it has members for. */
#define PH_REPLY_HEADERS 6
struct ph_reply_header {
    const char *name, *value; /* static or borrowed for the reply's life */
};

/* One reply.  body is owned (free) unless static_body is set. */
struct ph_http_reply {
    int status;
    const char *content_type; /* a static string                    */
    char *body;               /* malloc'd, or NULL                  */
    const char *static_body;  /* a borrowed body, never freed       */
    size_t len;
    char location[96];   /* "" or the Location header          */
    char allow[64];      /* "" or the Allow header             */
    enum ph_route route; /* for metrics and the access log     */
    char vehicle_id[PH_VEHICLE_ID_LEN + 1]; /* "" or the vehicle      */
    const char *cache;            /* "hit", "miss" or NULL              */
    const char *www_authenticate; /* a static string, or NULL    */
    struct ph_reply_header headers[PH_REPLY_HEADERS];
    size_t nheaders;
};

/*
 * Builds a service from cfg: the cache with its bounds and the metrics.
 * Returns PH_OK or PH_E_NOMEM (then nothing is left allocated).
 */
ph_status service_init(struct ph_service *svc, const struct ph_config *cfg,
                       const char *openapi, size_t openapi_len);
void service_free(struct ph_service *svc);

/* Fills reply with the problem document of pb (its status and type). */
void service_problem(struct ph_http_reply *reply, const struct ph_problem *pb);

/* A problem of one code and detail, for the HTTP layer's own refusals. */
void service_refuse(struct ph_http_reply *reply, ph_status code,
                    const char *detail);

/* Adds a header to the reply (name and value must outlive it); past
 * PH_REPLY_HEADERS, a programming error, the header is dropped. */
void service_add_header(struct ph_http_reply *reply, const char *name,
                        const char *value);

/* Frees the reply's body and zeroes it. */
void service_reply_free(struct ph_http_reply *reply);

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

/*
 * admin: see src/server/admin.h.
 */
#include "server/admin.h"

#include <stdio.h>
#include <string.h>
#include <time.h>

#include "server/log.h"
#include "server/message.h"
#include "server/routes.h"

/* Its few connections: probes and scrapers, a handful at a time.  At its
 * limit libmicrohttpd stops accepting on the socket it listens on (the
 * deadlock of an added connection is not reachable here). */
#define ADMIN_CONNECTIONS 64
#define ADMIN_TIMEOUT_S   10

static double seconds(void)
{
    struct timespec ts;

    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static enum MHD_Result admin_request(void *cls, struct MHD_Connection *c,
                                     const char *url, const char *method,
                                     const char *version,
                                     const char *upload_data,
                                     size_t *upload_data_size, void **con_cls)
{
    struct ph_service *svc = cls;
    struct ph_http_request req = {.method = method, .path = url, .body = ""};
    struct ph_http_reply rep = {0};
    struct MHD_Response *r;
    enum MHD_Result ok;
    bool get = strcmp(method, "GET") == 0 || strcmp(method, "HEAD") == 0;
    double t0 = seconds();

    (void)version;
    (void)upload_data;
    (void)upload_data_size;
    (void)con_cls;
    /* Answered from the headers: no route here takes a body. */
    if (strcmp(url, "/livez") == 0 || strcmp(url, "/readyz") == 0 ||
        strcmp(url, "/metrics") == 0) {
        rep.route = url[1] == 'l'   ? PH_ROUTE_LIVEZ
                    : url[1] == 'r' ? PH_ROUTE_READYZ
                                    : PH_ROUTE_METRICS;
        if (!get) {
            service_refuse(&rep, PH_E_METHOD,
                           "this route answers GET and HEAD only");
            snprintf(rep.allow, sizeof(rep.allow), "GET, HEAD");
        } else if (rep.route == PH_ROUTE_LIVEZ)
            handle_livez(svc, &req, &rep);
        else if (rep.route == PH_ROUTE_READYZ)
            handle_readyz(svc, &req, &rep);
        else
            handle_metrics(svc, &req, &rep);
    } else {
        rep.route = PH_ROUTE_NONE;
        service_refuse(&rep, PH_E_NOT_FOUND,
                       "the admin port serves /livez, /readyz and /metrics "
                       "only");
    }
    if (rep.static_body != NULL)
        r = MHD_create_response_from_buffer(rep.len, (void *)rep.static_body,
                                            MHD_RESPMEM_PERSISTENT);
    else {
        r = MHD_create_response_from_buffer(rep.len, rep.body,
                                            MHD_RESPMEM_MUST_FREE);
        if (r != NULL)
            rep.body = NULL;
    }
    if (r == NULL) {
        service_reply_free(&rep);
        return MHD_NO;
    }
    if (rep.content_type != NULL)
        MHD_add_response_header(r, "Content-Type", rep.content_type);
    if (rep.allow[0])
        MHD_add_response_header(r, "Allow", rep.allow);
    MHD_add_response_header(r, "Cache-Control", "no-store");
    ok = MHD_queue_response(c, (unsigned)rep.status, r);
    MHD_destroy_response(r);
    metrics_observe(svc->metrics, rep.route, rep.status, seconds() - t0);
    log_access(method, url, rep.status, rep.len, seconds() - t0, NULL, NULL);
    service_reply_free(&rep);
    return ok;
}

struct MHD_Daemon *admin_start(struct ph_service *svc,
                               const struct in_addr *addr)
{
    struct sockaddr_in sa;
    struct MHD_Daemon *d;

    memset(&sa, 0, sizeof(sa));
    sa.sin_family = AF_INET;
    sa.sin_port = htons((uint16_t)svc->cfg.admin_port);
    sa.sin_addr = *addr;
    d = MHD_start_daemon(
        MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_EPOLL | MHD_USE_ERROR_LOG,
        (uint16_t)svc->cfg.admin_port, NULL, NULL, admin_request, svc,
        /* First, or libmicrohttpd logs the options before it through its
         * own logger. */
        MHD_OPTION_EXTERNAL_LOGGER, log_mhd, svc, MHD_OPTION_SOCK_ADDR,
        (struct sockaddr *)&sa, MHD_OPTION_CONNECTION_LIMIT,
        (unsigned int)ADMIN_CONNECTIONS, MHD_OPTION_CONNECTION_TIMEOUT,
        (unsigned int)ADMIN_TIMEOUT_S, MHD_OPTION_END);
    if (d == NULL)
        log_message("error",
                    "cannot listen on the admin port %zu (in use, or the "
                    "same as --port?)",
                    svc->cfg.admin_port);
    else
        log_message("info",
                    "admin port listening on %zu (/livez, /readyz, "
                    "/metrics)",
                    svc->cfg.admin_port);
    return d;
}

void admin_stop(struct MHD_Daemon *d)
{
    if (d != NULL)
        MHD_stop_daemon(d);
}

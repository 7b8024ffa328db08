/*
 * http: libmicrohttpd glue.  Everything a handler needs is copied into a
 * struct ph_http_request; everything it answers comes back in a struct
 * ph_http_reply, which this file turns into headers, CORS, the access log
 * and the metrics.
 */
#include "potholed/http.h"

#include <arpa/inet.h>
#include <microhttpd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "potholed/codec.h"

struct ph_http {
    struct MHD_Daemon *d;
    struct ph_service *svc;
    MHD_socket quiesced; /* the listening socket after http_quiesce */
};

/* Per-request state, from the first call to the completion callback. */
struct request_state {
    double start;
    char *body;
    size_t len, cap, max; /* cap <= max: bounded at creation */
    bool too_large;
    size_t discarded; /* bytes dropped after the limit was crossed */
};

/* How much past --max-body-bytes is read and dropped before a body that
 * will be refused anyway is cut off by closing the connection. */
#define DISCARD_FACTOR 16

static double now(void)
{
    struct timespec ts;

    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Counts the framing headers that libmicrohttpd would otherwise trust. */
struct framing {
    int content_length, transfer_encoding;
    bool te_chunked_only;
    bool bad_name; /* a header name that is not an RFC 9110 token */
};

/* RFC 9110 tchar. */
static bool token_char(unsigned char ch)
{
    return (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'z') ||
           (ch >= 'A' && ch <= 'Z') ||
           (ch != '\0' && strchr("!#$%&'*+-.^_`|~", ch) != NULL);
}

static enum MHD_Result count_framing(void *cls, enum MHD_ValueKind kind,
                                     const char *key, const char *value)
{
    struct framing *f = cls;

    (void)kind;
    /* libmicrohttpd 0.9.75 keeps "Transfer-Encoding : chunked" under the
     * name "Transfer-Encoding " and a folded line under a merged name: a
     * proxy may read either as framing, so any name that is not a token,
     * or that merely starts with a framing header's name, is refused. */
    for (const char *k = key; *k; k++)
        if (!token_char((unsigned char)*k))
            f->bad_name = true;
    if (*key == '\0' ||
        (strncasecmp(key, "Content-Length", 14) == 0 && key[14] != '\0') ||
        (strncasecmp(key, "Transfer-Encoding", 17) == 0 && key[17] != '\0'))
        f->bad_name = true;
    if (strcasecmp(key, "Content-Length") == 0)
        f->content_length++;
    if (strcasecmp(key, "Transfer-Encoding") == 0) {
        f->transfer_encoding++;
        if (value == NULL || strcasecmp(value, "chunked") != 0)
            f->te_chunked_only = false;
    }
    return MHD_YES;
}

/* PH_OK, or the refusal of a framing that smuggling relies on. */
static ph_status check_framing(struct MHD_Connection *c, const char *version,
                               const char **why)
{
    struct framing f = {0, 0, true, false};

    MHD_get_connection_values(c, MHD_HEADER_KIND, count_framing, &f);
    if (f.bad_name) {
        *why = "a header name is not a token (whitespace before the colon, "
               "or a folded line)";
        return PH_E_BAD_REQUEST;
    }
    if (f.content_length > 0 && f.transfer_encoding > 0) {
        *why = "a request must not carry both Content-Length and "
               "Transfer-Encoding";
        return PH_E_BAD_REQUEST;
    }
    if (f.content_length > 1) {
        *why = "a request must carry at most one Content-Length";
        return PH_E_BAD_REQUEST;
    }
    if (f.transfer_encoding > 1 || !f.te_chunked_only) {
        *why = "the only Transfer-Encoding accepted is a single chunked";
        return PH_E_BAD_REQUEST;
    }
    if (f.transfer_encoding > 0 && strcmp(version, "HTTP/1.1") != 0) {
        /* RFC 9112 section 6.1: faulty framing before HTTP/1.1. */
        *why = "Transfer-Encoding needs HTTP/1.1";
        return PH_E_BAD_REQUEST;
    }
    return PH_OK;
}

/* The declared body size, or -1 when absent (chunked) or unreadable. */
static long long declared_length(struct MHD_Connection *c)
{
    const char *v =
        MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Length");
    char *end;
    unsigned long long n;

    if (v == NULL || *v < '0' || *v > '9')
        return -1;
    n = strtoull(v, &end, 10);
    if (*end != '\0' || n > (1ULL << 62))
        return (long long)(1ULL << 62);
    return (long long)n;
}

static void add_cors(const struct ph_service *svc, struct MHD_Connection *c,
                     struct MHD_Response *r, const struct ph_http_reply *rep,
                     bool preflight)
{
    const char *origin =
        MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Origin");

    if (!config_cors_allows(&svc->cfg, origin))
        return;
    if (strcmp(svc->cfg.cors_origin, "*") == 0) {
        MHD_add_response_header(r, "Access-Control-Allow-Origin", "*");
    } else {
        MHD_add_response_header(r, "Access-Control-Allow-Origin", origin);
        MHD_add_response_header(r, "Vary", "Origin");
    }
    MHD_add_response_header(r, "Access-Control-Expose-Headers", "Location");
    if (preflight) {
        MHD_add_response_header(r, "Access-Control-Allow-Methods", rep->allow);
        MHD_add_response_header(r, "Access-Control-Allow-Headers",
                                "Content-Type");
        MHD_add_response_header(r, "Access-Control-Max-Age", "600");
    }
}

static void access_log(const struct ph_service *svc, const char *method,
                       const char *url, const struct ph_http_reply *rep,
                       double seconds)
{
    char *line = codec_encode_access_log(
        svc->cfg.log_format == PH_LOG_JSON, method, url, rep->status, rep->len,
        seconds, rep->vehicle_id[0] ? rep->vehicle_id : NULL, rep->cache);

    if (line != NULL) {
        fputs(line, stderr); /* stderr is unbuffered: one write a line */
        free(line);
    }
}

/* Turns rep into a libmicrohttpd response, queues it, logs and counts. */
static enum MHD_Result answer(struct ph_service *svc, struct MHD_Connection *c,
                              const char *method, const char *url,
                              struct request_state *st,
                              struct ph_http_reply *rep, bool close)
{
    struct MHD_Response *r;
    enum MHD_Result ok;
    bool preflight = strcmp(method, "OPTIONS") == 0 && rep->status == 204;

    if (rep->static_body != NULL)
        r = MHD_create_response_from_buffer(rep->len, (void *)rep->static_body,
                                            MHD_RESPMEM_PERSISTENT);
    else {
        r = MHD_create_response_from_buffer(rep->len, rep->body,
                                            MHD_RESPMEM_MUST_FREE);
        if (r != NULL)
            rep->body = NULL; /* libmicrohttpd frees it */
    }
    if (r == NULL) {
        service_reply_free(rep);
        return MHD_NO; /* closes the connection */
    }
    if (rep->content_type != NULL)
        MHD_add_response_header(r, "Content-Type", rep->content_type);
    if (rep->location[0])
        MHD_add_response_header(r, "Location", rep->location);
    if (rep->allow[0])
        MHD_add_response_header(r, "Allow", rep->allow);
    add_cors(svc, c, r, rep, preflight);
    if (close || atomic_load(&svc->draining))
        MHD_add_response_header(r, "Connection", "close");
    ok = MHD_queue_response(c, (unsigned)rep->status, r);
    MHD_destroy_response(r);
    {
        double dt = now() - st->start;

        metrics_observe(svc->metrics, rep->route, rep->status, dt);
        access_log(svc, method, url, rep, dt);
    }
    service_reply_free(rep);
    return ok;
}

static enum MHD_Result refuse(struct ph_service *svc, struct MHD_Connection *c,
                              const char *method, const char *url,
                              struct request_state *st, ph_status code,
                              const char *why)
{
    struct ph_http_reply rep = {0};

    rep.route = PH_ROUTE_NONE;
    service_refuse(&rep, code, why);
    /* The rest of the stream cannot be trusted to frame a next request. */
    return answer(svc, c, method, url, st, &rep, true);
}

static enum MHD_Result too_large(struct ph_service *svc,
                                 struct MHD_Connection *c, const char *method,
                                 const char *url, struct request_state *st)
{
    char msg[128];

    snprintf(msg, sizeof(msg),
             "the body is larger than the limit of %zu bytes "
             "(--max-body-bytes)",
             st->max);
    return refuse(svc, c, method, url, st, PH_E_TOO_LARGE, msg);
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c,
                                  const char *url, const char *method,
                                  const char *version, const char *upload_data,
                                  size_t *upload_data_size, void **con_cls)
{
    struct ph_service *svc = cls;
    struct request_state *st = *con_cls;

    if (st == NULL) {
        const char *why = NULL;
        long long declared;
        ph_status code;

        st = calloc(1, sizeof(*st));
        if (st == NULL)
            return MHD_NO;
        st->start = now();
        st->max = svc->cfg.max_body_bytes;
        *con_cls = st;
        metrics_inflight(svc->metrics, 1);
        code = check_framing(c, version, &why);
        if (code != PH_OK)
            return refuse(svc, c, method, url, st, code, why);
        declared = declared_length(c);
        if (declared > (long long)st->max) {
            char msg[128];

            snprintf(msg, sizeof(msg),
                     "the body is larger than the limit of %zu bytes", st->max);
            return refuse(svc, c, method, url, st, PH_E_TOO_LARGE, msg);
        }
        return MHD_YES; /* the body, if any, comes in the next calls */
    }
    if (*upload_data_size > 0) {
        size_t n = *upload_data_size;

        if (!st->too_large && st->len + n > st->max) {
            /* Never buffer past the limit: drop what came and what comes,
             * and refuse at the end of the body (libmicrohttpd 0.9.75
             * cannot queue an answer in the middle of an upload). */
            st->too_large = true;
            free(st->body);
            st->body = NULL;
            st->len = st->cap = 0;
        }
        if (st->too_large) {
            st->discarded += n;
            *upload_data_size = 0;
            /* A body that goes on and on is cut off without an answer. */
            return st->discarded > DISCARD_FACTOR * st->max + (1u << 20)
                       ? MHD_NO
                       : MHD_YES;
        }
        if (st->len + n > st->cap) {
            /* Grow geometrically, never past the limit (checked above). */
            size_t cap = st->cap ? st->cap : 16384;
            char *nb;

            while (cap < st->len + n)
                cap *= 2;
            if (cap > st->max)
                cap = st->max;
            nb = realloc(st->body, cap);
            if (nb == NULL)
                return MHD_NO;
            st->body = nb;
            st->cap = cap;
        }
        memcpy(st->body + st->len, upload_data, n);
        st->len += n;
        *upload_data_size = 0;
        return MHD_YES;
    }
    if (st->too_large)
        return too_large(svc, c, method, url, st);
    {
        struct ph_http_request req = {
            .method = method,
            .path = url,
            .content_type =
                MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Type"),
            .body = st->body != NULL ? st->body : "",
            .body_len = st->len};
        struct ph_http_reply rep = {0};

        routes_dispatch(svc, &req, &rep);
        return answer(svc, c, method, url, st, &rep, false);
    }
}

/* The only place a request's state is freed. */
static void on_completed(void *cls, struct MHD_Connection *c, void **con_cls,
                         enum MHD_RequestTerminationCode toe)
{
    struct ph_service *svc = cls;
    struct request_state *st = *con_cls;

    (void)c;
    (void)toe;
    if (st == NULL)
        return;
    metrics_inflight(svc->metrics, -1);
    free(st->body);
    free(st);
    *con_cls = NULL;
}

static void mhd_log(void *cls, const char *fmt, va_list ap)
{
    const struct ph_service *svc = cls;
    char msg[512];
    char *line;

    vsnprintf(msg, sizeof(msg), fmt, ap);
    msg[strcspn(msg, "\n")] = '\0';
    line = codec_encode_log(svc->cfg.log_format == PH_LOG_JSON, "warning", msg);
    if (line != NULL) {
        fputs(line, stderr);
        free(line);
    }
}

struct ph_http *http_start(struct ph_service *svc, unsigned *port)
{
    const struct ph_config *cfg = &svc->cfg;
    struct ph_http *h = calloc(1, sizeof(*h));
    struct sockaddr_in addr;
    const union MHD_DaemonInfo *info;
    unsigned int flags =
        MHD_USE_EPOLL_INTERNAL_THREAD | MHD_USE_ITC | MHD_USE_ERROR_LOG;

    if (h == NULL)
        return NULL;
    memset(&addr, 0, sizeof(addr));
    addr.sin_family = AF_INET;
    addr.sin_port = htons((uint16_t)cfg->port);
    if (inet_pton(AF_INET, cfg->bind, &addr.sin_addr) != 1) {
        fprintf(stderr, "potholed: bad --bind address '%s'\n", cfg->bind);
        free(h);
        return NULL;
    }
    h->svc = svc;
    h->quiesced = MHD_INVALID_SOCKET;
    h->d = MHD_start_daemon(
        flags, (uint16_t)cfg->port, NULL, NULL, on_request, svc,
        MHD_OPTION_EXTERNAL_LOGGER, mhd_log, svc, MHD_OPTION_SOCK_ADDR,
        (struct sockaddr *)&addr, MHD_OPTION_THREAD_POOL_SIZE,
        (unsigned int)cfg->threads, MHD_OPTION_CONNECTION_LIMIT,
        (unsigned int)cfg->connection_limit, MHD_OPTION_PER_IP_CONNECTION_LIMIT,
        (unsigned int)cfg->per_ip_limit, MHD_OPTION_CONNECTION_TIMEOUT,
        (unsigned int)cfg->timeout, MHD_OPTION_LISTEN_BACKLOG_SIZE,
        (unsigned int)cfg->listen_backlog, MHD_OPTION_STRICT_FOR_CLIENT, (int)1,
        MHD_OPTION_NOTIFY_COMPLETED, on_completed, svc, MHD_OPTION_END);
    if (h->d == NULL) {
        fprintf(stderr,
                "potholed: cannot listen on %s:%zu (in use, or not an "
                "address of this machine?)\n",
                cfg->bind, cfg->port);
        free(h);
        return NULL;
    }
    info = MHD_get_daemon_info(h->d, MHD_DAEMON_INFO_BIND_PORT);
    *port = info != NULL ? info->port : (unsigned)cfg->port;
    return h;
}

void http_quiesce(struct ph_http *h)
{
    /* libmicrohttpd's threads may still hold the socket, so it is closed
     * only after MHD_stop_daemon; shutting it down now takes it out of the
     * listening state on Linux, so new connections are refused at once
     * instead of waiting in the backlog. */
    h->quiesced = MHD_quiesce_daemon(h->d);
    if (h->quiesced != MHD_INVALID_SOCKET)
        shutdown(h->quiesced, SHUT_RDWR);
}

int http_add_connection(struct ph_http *h, int fd, const struct sockaddr *addr,
                        socklen_t addrlen)
{
    /* libmicrohttpd closes fd itself when it refuses it. */
    return MHD_add_connection(h->d, fd, addr, addrlen) == MHD_YES ? 0 : -1;
}

unsigned http_open_connections(struct ph_http *h)
{
    const union MHD_DaemonInfo *info =
        MHD_get_daemon_info(h->d, MHD_DAEMON_INFO_CURRENT_CONNECTIONS);

    return info != NULL ? info->num_connections : 0;
}

void http_stop(struct ph_http *h)
{
    if (h == NULL)
        return;
    MHD_stop_daemon(h->d);
    if (h->quiesced != MHD_INVALID_SOCKET)
        close(h->quiesced);
    free(h);
}

/*
 * http: libmicrohttpd glue.  Everything a handler needs is copied into a
 * struct ph_http_request; everything it answers comes back in a struct
 * ph_http_reply, which this file turns into headers, CORS, the access log
 * and the metrics.
 */
#include "server/http.h"
#include "server/acceptor.h"
#include "server/logsink.h"

#include <arpa/inet.h>
#include <ctype.h>
#include <errno.h>
#include <microhttpd.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "json/logline.h"

/*
 * The connections, for two rules libmicrohttpd 0.9.75 cannot keep alone.
 * Its timeout is an idle timeout, which a client that trickles a byte a
 * second resets for ever; and at its connection limit it refuses new
 * connections (it stopped accepting when it had its own listening socket;
 * MHD_add_connection, which src/server/acceptor.c calls, closes them) without a
 * word of HTTP, its limit being shared among the pool's threads.  So
 * every connection is registered from its start to its close: one past
 * --connection-limit is shut down as it starts, and the
 * reaper thread shuts down one whose request has taken longer than
 * --timeout to arrive.  shutdown() from here is safe: libmicrohttpd gives
 * the close notice before it closes the descriptor, and the entry leaves
 * the registry under the lock at that notice, so a registered descriptor
 * is always its connection's own.
 */
struct conn {
    struct conn *prev, *next;
    MHD_socket fd;
    /* Monotonic ms at which the request now arriving began (the
     * connection's start, or the end of the request before), or 0 while
     * one is being answered. */
    _Atomic long long since_ms;
    bool cut; /* shut down by the reaper (under the lock) */
};

struct ph_http {
    struct MHD_Daemon *d;
    struct ph_service *svc;
    int listen_fd; /* ours: libmicrohttpd has none (src/server/acceptor.c) */
    struct acceptor *acceptor; /* NULL once quiesced */
    pthread_mutex_t lock;      /* guards conns, nconns, stopping */
    pthread_cond_t wake;
    pthread_t reaper;
    bool reaper_started, stopping;
    struct conn *conns;
    size_t nconns;
};

/* How often the reaper looks, in ms. */
#define REAPER_PERIOD_MS 100

/* Per-request state, from the first call to the completion callback. */
struct request_state {
    double start;
    char *body;
    size_t len, cap, max; /* cap <= max: bounded at creation */
    bool too_large;
    size_t discarded; /* bytes dropped after the limit was crossed */
    char *accept;     /* several Accept headers joined, or NULL     */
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

/* Never 0, which marks a connection being answered. */
static long long now_ms(void)
{
    return (long long)(now() * 1e3) + 1;
}

static void log_warning(const struct ph_service *svc, const char *msg)
{
    char *line =
        logline_message(svc->cfg.log_format == PH_LOG_JSON, "warning", msg);

    if (line != NULL) {
        logsink_write(line, strlen(line));
        free(line);
    }
}

/* The registry entry of c, or NULL (not registered: out of memory). */
static struct conn *conn_of(struct MHD_Connection *c)
{
    const union MHD_ConnectionInfo *info =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_SOCKET_CONTEXT);

    return info != NULL ? info->socket_context : NULL;
}

/* The request on c has arrived (answering it), or a next one may start. */
static void conn_mark(struct MHD_Connection *c, bool answering)
{
    struct conn *k = conn_of(c);

    if (k != NULL)
        atomic_store(&k->since_ms, answering ? 0 : now_ms());
}

static void on_connection(void *cls, struct MHD_Connection *c,
                          void **socket_context,
                          enum MHD_ConnectionNotificationCode toe)
{
    struct ph_http *h = cls;
    struct conn *k = *socket_context;

    if (toe == MHD_CONNECTION_NOTIFY_CLOSED) {
        if (k == NULL)
            return;
        pthread_mutex_lock(&h->lock);
        if (k->prev != NULL)
            k->prev->next = k->next;
        else
            h->conns = k->next;
        if (k->next != NULL)
            k->next->prev = k->prev;
        h->nconns--;
        pthread_mutex_unlock(&h->lock);
        free(k);
        *socket_context = NULL;
        return;
    }
    {
        const union MHD_ConnectionInfo *info =
            MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
        bool over;

        if (info == NULL || (k = calloc(1, sizeof(*k))) == NULL)
            return; /* unregistered: only libmicrohttpd's limits apply */
        k->fd = info->connect_fd;
        atomic_init(&k->since_ms, now_ms());
        pthread_mutex_lock(&h->lock);
        over = h->nconns >= h->svc->cfg.connection_limit;
        if (!over) {
            k->next = h->conns;
            if (h->conns != NULL)
                h->conns->prev = k;
            h->conns = k;
            h->nconns++;
        }
        pthread_mutex_unlock(&h->lock);
        if (over) {
            /* libmicrohttpd sees the end of the stream and closes it,
             * unanswered, before reading anything. */
            shutdown(k->fd, SHUT_RDWR);
            free(k);
            log_warning(h->svc, "connection limit (--connection-limit) "
                                "reached: a new connection is closed");
            return;
        }
        *socket_context = k;
    }
}

static void *reaper_main(void *arg)
{
    struct ph_http *h = arg;
    long long limit_ms = (long long)h->svc->cfg.timeout * 1000;

    pthread_mutex_lock(&h->lock);
    while (!h->stopping) {
        long long t = now_ms();
        struct timespec until;
        size_t cut = 0;

        for (struct conn *k = h->conns; k != NULL; k = k->next) {
            long long since = atomic_load(&k->since_ms);

            if (!k->cut && since != 0 && t - since > limit_ms) {
                shutdown(k->fd, SHUT_RDWR);
                k->cut = true;
                cut++;
            }
        }
        if (cut > 0) {
            char msg[160];

            snprintf(msg, sizeof(msg),
                     "closed %zu connection(s) whose request took longer "
                     "than --timeout (%zu s) to arrive",
                     cut, h->svc->cfg.timeout);
            pthread_mutex_unlock(&h->lock);
            log_warning(h->svc, msg);
            pthread_mutex_lock(&h->lock);
        }
        clock_gettime(CLOCK_MONOTONIC, &until);
        until.tv_nsec += REAPER_PERIOD_MS * 1000000L;
        if (until.tv_nsec >= 1000000000L) {
            until.tv_sec++;
            until.tv_nsec -= 1000000000L;
        }
        if (!h->stopping)
            pthread_cond_timedwait(&h->wake, &h->lock, &until);
    }
    pthread_mutex_unlock(&h->lock);
    return NULL;
}

/*
 * libmicrohttpd's unescaping of the target, except that %00 stays as it
 * is: a decoded NUL would end the path early, so that "/livez%00x" would
 * reach /livez.  Returns the new length.
 */
static int hex_digit(char ch)
{
    return ch <= '9' ? ch - '0' : (tolower((unsigned char)ch) - 'a') + 10;
}

static size_t unescape(void *cls, struct MHD_Connection *c, char *s)
{
    char *out = s;
    const char *in = s;

    (void)cls;
    (void)c;
    while (*in != '\0') {
        if (in[0] == '%' && isxdigit((unsigned char)in[1]) &&
            isxdigit((unsigned char)in[2]) && !(in[1] == '0' && in[2] == '0')) {
            *out++ = (char)(hex_digit(in[1]) * 16 + hex_digit(in[2]));
            in += 3;
        } else {
            *out++ = *in++;
        }
    }
    *out = '\0';
    return (size_t)(out - s);
}

/* Counts the framing headers that libmicrohttpd would otherwise trust. */
struct framing {
    int content_length, transfer_encoding, host;
    bool te_chunked_only;
    bool bad_name;  /* a header name that is not an RFC 9110 token */
    bool bad_value; /* a value with NUL, CR, LF or another control */
    bool bad_host;  /* a Host that is not host[:port] */
};

/* RFC 9110 tchar. */
static bool token_char(unsigned char ch)
{
    return (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'z') ||
           (ch >= 'A' && ch <= 'Z') ||
           (ch != '\0' && strchr("!#$%&'*+-.^_`|~", ch) != NULL);
}

/* RFC 9110 section 5.5: field-content is visible characters, spaces and
 * tabs.  (libmicrohttpd 0.9.75 ends a value at a NUL itself and drops
 * the rest of its line, so a NUL never reaches this.) */
static bool value_ok(const char *v)
{
    for (; *v; v++)
        if (((unsigned char)*v < 0x20 && *v != '\t') || *v == 0x7f)
            return false;
    return true;
}

/* RFC 9112 section 3.2 and RFC 3986 section 3.2: uri-host [":" port], or
 * empty. */
static bool host_ok(const char *v)
{
    for (; *v; v++)
        if (!isalnum((unsigned char)*v) &&
            strchr("-._~!$&'()*+,;=:[]%", *v) == NULL)
            return false;
    return true;
}

static enum MHD_Result count_framing(void *cls, enum MHD_ValueKind kind,
                                     const char *key, size_t key_size,
                                     const char *value, size_t value_size)
{
    struct framing *f = cls;
    const char *k = key;
    size_t n;
    bool cl, te;

    (void)kind;
    (void)value_size;
    /* libmicrohttpd 0.9.75 keeps "Transfer-Encoding : chunked" under the
     * name "Transfer-Encoding " and a folded line under a merged name: a
     * proxy may read either as framing, so any name that is not a token,
     * or that merely starts with a framing header's name, is refused. */
    for (; *k; k++)
        if (!token_char((unsigned char)*k))
            f->bad_name = true;
    n = (size_t)(k - key);
    /* Each name compared only where its length allows (this runs for
     * every header of every request). */
    cl = n >= 14 && strncasecmp(key, "Content-Length", 14) == 0;
    te = n >= 17 && strncasecmp(key, "Transfer-Encoding", 17) == 0;
    if (n == 0 || n != key_size || (cl && n != 14) || (te && n != 17))
        f->bad_name = true;
    /* A bare CR reads as a line end to some proxies, which would then see
     * a field that libmicrohttpd does not. */
    if (value != NULL && !value_ok(value))
        f->bad_value = true;
    if (cl && n == 14)
        f->content_length++;
    if (te && n == 17) {
        f->transfer_encoding++;
        if (value == NULL || strcasecmp(value, "chunked") != 0)
            f->te_chunked_only = false;
    }
    if (n == 4 && strncasecmp(key, "Host", 4) == 0) {
        f->host++;
        if (value != NULL && !host_ok(value))
            f->bad_host = true;
    }
    return MHD_YES;
}

/* PH_OK, or the refusal of a request line or header that smuggling, or a
 * proxy reading it otherwise, relies on. */
static ph_status check_framing(struct MHD_Connection *c, const char *method,
                               const char *version, const char **why)
{
    struct framing f = {0, 0, 0, true, false, false, false};

    for (const char *m = method; *m; m++)
        if (!token_char((unsigned char)*m)) {
            *why = "the method is not a token (RFC 9110 section 9.1)";
            return PH_E_BAD_REQUEST;
        }
    MHD_get_connection_values_n(c, MHD_HEADER_KIND, count_framing, &f);
    if (f.bad_name) {
        *why = "a header name is not a token (whitespace before the colon, "
               "or a folded line)";
        return PH_E_BAD_REQUEST;
    }
    if (f.bad_value) {
        *why = "a header value holds a control character (such as a bare "
               "CR)";
        return PH_E_BAD_REQUEST;
    }
    if (f.host > 1 || f.bad_host) {
        /* RFC 9112 section 3.2. */
        *why = f.host > 1 ? "a request must carry at most one Host"
                          : "the Host is not a host name and port";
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

/* The origin form of a target: RFC 9112 section 3.2.2 has a server accept
 * the absolute form "http://authority/path" too, routed by its path. */
static const char *origin_form(const char *url)
{
    size_t skip = strncasecmp(url, "http://", 7) == 0    ? 7
                  : strncasecmp(url, "https://", 8) == 0 ? 8
                                                         : 0;
    const char *slash;

    if (skip == 0)
        return url;
    slash = strchr(url + skip, '/');
    return slash != NULL ? slash : "/";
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

/* How many Authorization headers a request carries: two could name two
 * tokens, so routes_authorize refuses more than one. */
static enum MHD_Result count_authorization(void *cls, enum MHD_ValueKind kind,
                                           const char *key, const char *value)
{
    (void)kind;
    (void)value;
    if (strcasecmp(key, "Authorization") == 0)
        ++*(size_t *)cls;
    return MHD_YES;
}

/* Joins the values of every Accept header: RFC 9110 section 5.3 makes
 * several field lines one comma list. */
struct joined {
    char *text;
    size_t len, count;
    bool failed;
};

static enum MHD_Result join_accept(void *cls, enum MHD_ValueKind kind,
                                   const char *key, const char *value)
{
    struct joined *j = cls;
    size_t n = value != NULL ? strlen(value) : 0;
    char *t;

    (void)kind;
    if (strcasecmp(key, "Accept") != 0 || j->failed)
        return MHD_YES;
    /* Bounded: the headers fit in the connection's memory pool. */
    t = realloc(j->text, j->len + n + 3);
    if (t == NULL) {
        j->failed = true;
        return MHD_YES;
    }
    j->text = t;
    if (j->count++ > 0) {
        memcpy(j->text + j->len, ", ", 2);
        j->len += 2;
    }
    memcpy(j->text + j->len, value != NULL ? value : "", n);
    j->len += n;
    j->text[j->len] = '\0';
    return MHD_YES;
}

/* The Accept of a request: the header itself when there is one, the
 * joined list (kept in st until the request completes) when several. */
static const char *accept_of(struct MHD_Connection *c, struct request_state *st)
{
    struct joined j = {NULL, 0, 0, false};

    if (st->accept != NULL)
        return st->accept;
    MHD_get_connection_values(c, MHD_HEADER_KIND, join_accept, &j);
    if (j.count <= 1 || j.failed) {
        free(j.text);
        return MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Accept");
    }
    st->accept = j.text;
    return st->accept;
}

/* The request as the handlers see it, without its body. */
static struct ph_http_request request_of(const struct ph_service *svc,
                                         struct MHD_Connection *c,
                                         struct request_state *st,
                                         const char *method, const char *url)
{
    struct ph_http_request req = {
        .method = method,
        .path = url,
        .content_type =
            MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Type"),
        .body = "",
        .authorization =
            MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Authorization"),
        .accept = accept_of(c, st),
        .if_none_match =
            MHD_lookup_connection_value(c, MHD_HEADER_KIND, "If-None-Match")};

    if (svc->cfg.auth)
        MHD_get_connection_values(c, MHD_HEADER_KIND, count_authorization,
                                  &req.authorizations);
    return req;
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
    /* A dashboard reads WWW-Authenticate to tell a missing token from a
     * wrong one, and sends Authorization, which is not a CORS-safelisted
     * header: the preflight must allow it or the browser never sends the
     * request. */
    MHD_add_response_header(r, "Access-Control-Expose-Headers",
                            "Location, WWW-Authenticate");
    if (preflight) {
        MHD_add_response_header(r, "Access-Control-Allow-Methods", rep->allow);
        MHD_add_response_header(r, "Access-Control-Allow-Headers",
                                "Content-Type, Authorization");
        MHD_add_response_header(r, "Access-Control-Max-Age", "600");
    }
}

static void access_log(const struct ph_service *svc, const char *method,
                       const char *url, const struct ph_http_reply *rep,
                       double seconds)
{
    char *line = logline_access(
        svc->cfg.log_format == PH_LOG_JSON, method, url, rep->status, rep->len,
        seconds, rep->vehicle_id[0] ? rep->vehicle_id : NULL, rep->cache);

    if (line != NULL) {
        logsink_write(line, strlen(line));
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
    if (rep->www_authenticate != NULL)
        MHD_add_response_header(r, "WWW-Authenticate", rep->www_authenticate);
    for (size_t i = 0; i < rep->nheaders; i++)
        MHD_add_response_header(r, rep->headers[i].name, rep->headers[i].value);
    add_cors(svc, c, r, rep, preflight);
    if (close || atomic_load(&svc->draining))
        MHD_add_response_header(r, "Connection", "close");
    conn_mark(c, true);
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

    url = origin_form(url);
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
        /* Counted first, tested second, so that the drain either waits
         * for this request or this request sees that it is over. */
        if (atomic_load(&svc->stopping))
            return MHD_NO;
        code = check_framing(c, method, version, &why);
        if (code != PH_OK)
            return refuse(svc, c, method, url, st, code, why);
        declared = declared_length(c);
        if (svc->cfg.auth &&
            (declared > 0 || MHD_lookup_connection_value(
                                 c, MHD_HEADER_KIND, "Transfer-Encoding"))) {
            /* Only a client with the token can make the daemon buffer a
             * body: a 401, and any answer that does not depend on the body
             * (404, 405, OPTIONS, the GET routes), goes out before the body
             * is read, and the connection closes after it (libmicrohttpd
             * closes after any answer queued this early).  A request
             * without a body is answered as usual and keeps its
             * connection. */
            struct ph_http_request req = request_of(svc, c, st, method, url);
            struct ph_http_reply rep = {0};

            if (!routes_authorize(svc, &req, &rep))
                return answer(svc, c, method, url, st, &rep, true);
            if (!routes_takes_body(&req)) {
                routes_dispatch(svc, &req, &rep);
                return answer(svc, c, method, url, st, &rep, true);
            }
        }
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
    /* The request has arrived: --timeout no longer runs while it is
     * computed and answered. */
    conn_mark(c, true);
    if (st->too_large)
        return too_large(svc, c, method, url, st);
    {
        struct ph_http_request req = request_of(svc, c, st, method, url);
        struct ph_http_reply rep = {0};

        if (st->body != NULL) {
            req.body = st->body;
            req.body_len = st->len;
        }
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

    (void)toe;
    conn_mark(c, false); /* the next request's time starts now */
    if (st == NULL)
        return;
    metrics_inflight(svc->metrics, -1);
    free(st->body);
    free(st->accept);
    free(st);
    *con_cls = NULL;
}

static void mhd_log(void *cls, const char *fmt, va_list ap)
{
    const struct ph_service *svc = cls;
    char msg[512];

    vsnprintf(msg, sizeof(msg), fmt, ap);
    msg[strcspn(msg, "\n")] = '\0';
    log_warning(svc, msg);
}

/* Frees what http_start made besides the daemon. */
static void registry_free(struct ph_http *h)
{
    pthread_cond_destroy(&h->wake);
    pthread_mutex_destroy(&h->lock);
    free(h);
}

struct ph_http *http_start(struct ph_service *svc, unsigned *port)
{
    const struct ph_config *cfg = &svc->cfg;
    struct ph_http *h = calloc(1, sizeof(*h));
    struct sockaddr_in addr;
    pthread_condattr_t ca;
    /* No listening socket of libmicrohttpd's: the acceptor thread spreads
     * the connections over the pool (src/server/acceptor.h). */
    unsigned int flags = MHD_USE_EPOLL_INTERNAL_THREAD | MHD_USE_ITC |
                         MHD_USE_ERROR_LOG | MHD_USE_NO_LISTEN_SOCKET;
    /* Room above --connection-limit for the connections turned away in
     * on_connection, which count until they close: libmicrohttpd's own
     * limit would refuse connections before the registry saw them. */
    size_t mhd_limit = cfg->connection_limit + cfg->connection_limit / 8 + 8;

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
    h->listen_fd = acceptor_listen(&addr, (int)cfg->listen_backlog, port);
    if (h->listen_fd < 0) {
        fprintf(stderr,
                "potholed: cannot listen on %s:%zu (in use, or not an "
                "address of this machine?): %s\n",
                cfg->bind, cfg->port, strerror(errno));
        free(h);
        return NULL;
    }
    pthread_mutex_init(&h->lock, NULL);
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&h->wake, &ca);
    pthread_condattr_destroy(&ca);
    h->d = MHD_start_daemon(
        flags, 0, NULL, NULL, on_request, svc, MHD_OPTION_EXTERNAL_LOGGER,
        mhd_log, svc, MHD_OPTION_THREAD_POOL_SIZE, (unsigned int)cfg->threads,
        MHD_OPTION_CONNECTION_LIMIT, (unsigned int)mhd_limit,
        MHD_OPTION_PER_IP_CONNECTION_LIMIT, (unsigned int)cfg->per_ip_limit,
        MHD_OPTION_CONNECTION_TIMEOUT, (unsigned int)cfg->timeout,
        MHD_OPTION_STRICT_FOR_CLIENT, (int)1, MHD_OPTION_NOTIFY_COMPLETED,
        on_completed, svc, MHD_OPTION_NOTIFY_CONNECTION, on_connection, h,
        MHD_OPTION_UNESCAPE_CALLBACK, unescape, NULL, MHD_OPTION_END);
    if (h->d == NULL) {
        fprintf(stderr, "potholed: cannot start libmicrohttpd\n");
        close(h->listen_fd);
        registry_free(h);
        return NULL;
    }
    if (pthread_create(&h->reaper, NULL, reaper_main, h) != 0) {
        fprintf(stderr, "potholed: cannot start the reaper thread\n");
        MHD_stop_daemon(h->d);
        close(h->listen_fd);
        registry_free(h);
        return NULL;
    }
    h->reaper_started = true;
    h->acceptor = acceptor_start(h->listen_fd, h->d);
    if (h->acceptor == NULL) {
        fprintf(stderr, "potholed: cannot start the acceptor thread\n");
        http_stop(h);
        return NULL;
    }
    return h;
}

/* More than any listen backlog Linux grants (somaxconn is 4096). */
#define ADOPT_MAX 65536

void http_quiesce(struct ph_http *h)
{
    /* Once the acceptor has stopped, shutting the socket down takes it out
     * of the listening state on Linux, so new connections are refused at
     * once; it is closed in http_stop.  What already waits in the backlog
     * is taken over first. */
    if (h->acceptor == NULL)
        return;
    acceptor_stop(h->acceptor);
    h->acceptor = NULL;
    /* The kernel completed these connections before the quiesce: their
     * clients' connect() succeeded and their requests may be sent, so
     * shutting the socket down with them inside would reset them
     * unanswered.  They are served like the others. */
    acceptor_take(h->listen_fd, h->d, ADOPT_MAX);
    shutdown(h->listen_fd, SHUT_RDWR);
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
    acceptor_stop(h->acceptor);
    h->acceptor = NULL;
    if (h->reaper_started) {
        pthread_mutex_lock(&h->lock);
        h->stopping = true;
        pthread_cond_signal(&h->wake);
        pthread_mutex_unlock(&h->lock);
        pthread_join(h->reaper, NULL);
    }
    /* Its close notices still take the lock: destroyed after it. */
    MHD_stop_daemon(h->d);
    close(h->listen_fd);
    registry_free(h);
}

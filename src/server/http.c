/*
 * http: the request lifecycle of libmicrohttpd's access handler (STYLE.md:
 * its simplepost.c): per-request state on the first call, each body piece
 * appended into a buffer bounded at --max-body-bytes, the answer on the
 * last call, and the state freed in the completion callback and nowhere
 * else.  Everything a handler needs is copied into a struct
 * ph_http_request; everything it answers comes back in a struct
 * ph_http_reply, which this file turns into headers, the access log and
 * the metrics.
 */
#include "server/http_internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "server/log.h"
#include "server/routes.h"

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

/* Turns rep into a libmicrohttpd response, queues it, logs and counts. */
static enum MHD_Result answer(struct ph_service *svc, struct MHD_Connection *c,
                              const char *method, const char *url,
                              struct request_state *st,
                              struct ph_http_reply *rep, bool close)
{
    struct MHD_Response *r;
    enum MHD_Result ok;
    bool preflight = strcmp(method, "OPTIONS") == 0 && rep->status == 204;

    /* A 304 holds the body its 200 would have: libmicrohttpd 0.9.75 then
     * writes that body's Content-Length (RFC 9110 section 8.6 allows no
     * other) and never sends the body of a 304; an empty one would get
     * "Content-Length: 0". */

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
    cors_add(svc, c, r, rep, preflight);
    if (close || atomic_load(&svc->draining))
        MHD_add_response_header(r, "Connection", "close");
    conn_mark(c, true);
    ok = MHD_queue_response(c, (unsigned)rep->status, r);
    MHD_destroy_response(r);
    {
        double dt = now() - st->start;

        metrics_observe(svc->metrics, rep->route, rep->status, dt);
        log_access(method, url, rep->status, rep->status == 304 ? 0 : rep->len,
                   dt, rep->vehicle_id[0] ? rep->vehicle_id : NULL, rep->cache);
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

enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url,
                           const char *method, const char *version,
                           const char *upload_data, size_t *upload_data_size,
                           void **con_cls)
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
        if (code != PH_OK) {
            conn_linger(c); /* a body may be on its way */
            return refuse(svc, c, method, url, st, code, why);
        }
        declared = declared_length(c);
        if (svc->cfg.auth &&
            (declared > 0 || MHD_lookup_connection_value(
                                 c, MHD_HEADER_KIND, "Transfer-Encoding"))) {
            /* Only a client with the token can make the daemon buffer a
             * body: a 401, and any answer that does not depend on the body
             * (404, 405, OPTIONS, the GET routes), goes out before the body
             * is read, and the connection closes after it (libmicrohttpd
             * closes after any answer queued this early), by lingering
             * (http_internal.h) so that the client reads the answer.  A request
             * without a body is answered as usual and keeps its
             * connection. */
            struct ph_http_request req = request_of(svc, c, st, method, url);
            struct ph_http_reply rep = {0};

            if (!routes_authorize(svc, &req, &rep)) {
                conn_linger(c);
                return answer(svc, c, method, url, st, &rep, true);
            }
            if (!routes_takes_body(&req)) {
                routes_dispatch(svc, &req, &rep);
                conn_linger(c);
                return answer(svc, c, method, url, st, &rep, true);
            }
        }
        if ((declared > 0 || MHD_lookup_connection_value(
                                 c, MHD_HEADER_KIND, "Transfer-Encoding")) &&
            !identity_encoded(c))
            /* A gzip body read as it is would be a 400 and a plain one
             * labelled gzip a 200: refused before the body is read. */
            return refuse(svc, c, method, url, st, PH_E_MEDIA_TYPE,
                          "the body has a Content-Encoding: this server "
                          "decodes none (send the body as it is, without "
                          "Content-Encoding, or with identity)");
        if (declared > (long long)st->max) {
            char msg[128];

            snprintf(msg, sizeof(msg),
                     "the body is larger than the limit of %zu bytes", st->max);
            conn_linger(c);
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
void on_completed(void *cls, struct MHD_Connection *c, void **con_cls,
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

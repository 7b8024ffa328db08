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

#include "pipeline/pipeline.h"
#include "server/batch.h"
#include "server/encoding.h"
#include "server/handlers.h"
#include "server/log.h"
#include "server/pool.h"
#include "server/routes.h"
#include "json/stream.h"

/*
 * Compression of answers (docs/api.md, "Compression"): an answer of at
 * least GZIP_ABOVE bytes, and every streamed one, goes out in gzip to a
 * client whose Accept-Encoding takes gzip, and a smaller one too when it
 * refuses identity.  Never a 304 or a 204, never an answer to HEAD (it
 * keeps the identity's headers: simple, and no Content-Length can be
 * wrong), never an answer with an ETag (its validator names the identity
 * bytes; a gzip representation would need a tag and a 304 of its own, and
 * those answers, the dashboard's files, /openapi.yaml and the vehicle
 * documents, are cached by their clients anyway).  zlib's fastest level:
 * on the answers' numbers it compresses nearly as well as its default, at
 * a fraction of the CPU.
 */
#define GZIP_ABOVE 8192
#define GZIP_LEVEL 1

/*
 * An owned answer, a body or a stream, counted in --max-pending-bytes from
 * the time it is computed until libmicrohttpd lets go of it, and read out
 * through a callback so that the bytes a client takes are known
 * (--min-send-rate, connections.c).  Compressed, its encoder reads the
 * body or stream as libmicrohttpd asks for gzip bytes, so no compressed
 * copy exists beyond the buffer libmicrohttpd hands the callback; the
 * encoder's memory counts in held, and sent counts the gzip bytes.
 */
struct held {
    struct ph_metrics *metrics;
    struct conn *k; /* NULL when unregistered; valid while it is read */
    char *body;     /* len bytes, or NULL for the stream */
    struct ph_stream *stream;
    size_t len, held;
    struct encoding_gzip *z; /* the gzip encoder, or NULL: identity */
    size_t src_pos;          /* the body's bytes the encoder has read */
};

/* The encoder's source (encoding.h): the body or the stream. */
static long held_source(void *cls, char *buf, size_t max)
{
    struct held *a = cls;
    size_t n;

    if (a->stream != NULL) {
        n = stream_read(a->stream, buf, max);
        if (n == 0)
            return stream_failed(a->stream) ? -1 : 0;
        return (long)n;
    }
    n = a->len - a->src_pos < max ? a->len - a->src_pos : max;
    memcpy(buf, a->body + a->src_pos, n);
    a->src_pos += n;
    return (long)n;
}

static ssize_t held_read(void *cls, uint64_t pos, char *buf, size_t max)
{
    struct held *a = cls;
    size_t n;

    if (a->z != NULL) {
        long got = encoding_gzip_read(a->z, held_source, a, buf, max);

        if (got <= 0)
            /* As below: a failed stream cuts the connection. */
            return got < 0 ? MHD_CONTENT_READER_END_WITH_ERROR
                           : MHD_CONTENT_READER_END_OF_STREAM;
        n = (size_t)got;
    } else if (a->stream != NULL) {
        n = stream_read(a->stream, buf, max);
        if (n == 0)
            /* A failure after the status line: the connection is cut,
             * so the client sees a truncated answer, not a whole one. */
            return stream_failed(a->stream) ? MHD_CONTENT_READER_END_WITH_ERROR
                                            : MHD_CONTENT_READER_END_OF_STREAM;
    } else {
        if (pos >= a->len)
            return MHD_CONTENT_READER_END_OF_STREAM;
        n = a->len - (size_t)pos < max ? a->len - (size_t)pos : max;
        memcpy(buf, a->body + pos, n);
    }
    if (a->k != NULL)
        atomic_fetch_add(&a->k->sent, n);
    return (ssize_t)n;
}

static void held_free(void *cls)
{
    struct held *a = cls;

    metrics_pending(a->metrics, -(long long)a->held);
    if (a->z != NULL)
        metrics_gzip(a->metrics, encoding_gzip_total_in(a->z),
                     encoding_gzip_total_out(a->z));
    free(a->body);
    stream_free(a->stream);
    encoding_gzip_free(a->z);
    free(a);
}

/*
 * Whether an answer goes out from its buffer rather than through
 * held_read: a body (not a stream, not compressed) small enough to fit in
 * the socket's send buffer at once, so that --min-send-rate, which counts
 * the bytes held_read hands over, has nothing to watch.
 */
#define HELD_SMALL ((size_t)64 * 1024)

static bool held_small(bool stream, size_t len, bool gzip)
{
    return !stream && !gzip && len <= HELD_SMALL;
}

/* The response of rep's owned body or stream, which it takes from rep
 * (NULL: out of memory, and they are freed), compressed when *gzip; when
 * the encoder cannot be had, *gzip is cleared and the answer goes out as
 * it is. */
static struct MHD_Response *held_response(struct ph_service *svc,
                                          struct MHD_Connection *c,
                                          struct ph_http_reply *rep, bool *gzip)
{
    struct held *a = malloc(sizeof(*a));
    struct MHD_Response *r;
    size_t held = rep->stream != NULL ? rep->held : rep->len;
    struct encoding_gzip *z = NULL;

    if (a == NULL) {
        if (rep->counted)
            metrics_pending(svc->metrics, -(long long)held);
        rep->counted = false;
        return NULL; /* the reply, freed by the caller, frees them */
    }
    if (*gzip && (z = encoding_gzip_new(GZIP_LEVEL)) == NULL)
        *gzip = false;
    *a = (struct held){svc->metrics, conn_of(c), rep->body, rep->stream,
                       rep->len,     held,       z,         0};
    rep->body = NULL;
    rep->stream = NULL;
    if (!rep->counted)
        metrics_pending(svc->metrics, (long long)held);
    rep->counted = false;
    if (z != NULL) {
        size_t extra = encoding_gzip_held_bytes(GZIP_LEVEL);

        metrics_pending(svc->metrics, (long long)extra);
        a->held += extra;
    }
    if (held_small(a->stream != NULL, a->len, z != NULL))
        /* Sent from the buffer itself, head and body in one write, with
         * no callback block for libmicrohttpd to clear. */
        r = MHD_create_response_from_buffer_with_free_callback_cls(
            a->len, a->body, held_free, a);
    else
        r = MHD_create_response_from_callback(
            a->stream != NULL || z != NULL ? MHD_SIZE_UNKNOWN : a->len,
            64 * 1024, held_read, a, held_free);
    if (r == NULL)
        held_free(a);
    return r;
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

/* Joins the values of every header of one name (Accept,
 * Accept-Encoding): RFC 9110 section 5.3 makes several field lines one
 * comma list. */
struct joined {
    const char *name;
    char *text;
    size_t len, count;
    bool failed;
};

static enum MHD_Result join_header(void *cls, enum MHD_ValueKind kind,
                                   const char *key, const char *value)
{
    struct joined *j = cls;
    size_t n = value != NULL ? strlen(value) : 0;
    char *t;

    (void)kind;
    if (strcasecmp(key, j->name) != 0 || j->failed)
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

/* The header name of a request: the header itself when there is one,
 * the joined list (kept in *kept until the request completes) when
 * several. */
static const char *joined_of(struct MHD_Connection *c, const char *name,
                             char **kept)
{
    struct joined j = {name, NULL, 0, 0, false};

    if (*kept != NULL)
        return *kept;
    MHD_get_connection_values(c, MHD_HEADER_KIND, join_header, &j);
    if (j.count <= 1 || j.failed) {
        free(j.text);
        return MHD_lookup_connection_value(c, MHD_HEADER_KIND, name);
    }
    *kept = j.text;
    return *kept;
}

static const char *accept_of(struct MHD_Connection *c, struct request_state *st)
{
    return joined_of(c, "Accept", &st->accept);
}

/* Whether the answer rep goes out in gzip (*gzip), and whether that was
 * the request's Accept-Encoding's to decide (*varies: Vary names it). */
static void choose_coding(struct MHD_Connection *c, struct request_state *st,
                          const char *method, const struct ph_http_reply *rep,
                          bool *gzip, bool *varies)
{
    struct encoding_accept acc;

    *gzip = *varies = false;
    if ((rep->body == NULL && rep->stream == NULL) ||
        (rep->stream == NULL && rep->len == 0) || rep->status == 304 ||
        rep->status == 204 || strcmp(method, "HEAD") == 0)
        return;
    for (size_t i = 0; i < rep->nheaders; i++)
        if (strcasecmp(rep->headers[i].name, "ETag") == 0 ||
            strcasecmp(rep->headers[i].name, "Content-Encoding") == 0)
            return;
    acc = encoding_parse_accept(
        joined_of(c, "Accept-Encoding", &st->accept_encoding));
    if (rep->stream == NULL && rep->len < GZIP_ABOVE && !acc.identity_refused)
        return;
    /* RFC 9110 section 12.5.3 lets identity go out when the client
     * refuses it but takes no coding this server has. */
    *varies = true;
    *gzip = acc.gzip;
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
static enum MHD_Result answer(struct ph_http *h, struct MHD_Connection *c,
                              const char *method, const char *url,
                              struct request_state *st,
                              struct ph_http_reply *rep, bool close)
{
    struct ph_service *svc = h->svc;
    struct MHD_Response *r;
    enum MHD_Result ok;
    bool preflight = strcmp(method, "OPTIONS") == 0 && rep->status == 204;
    bool tracked = false, streamed = false, gzip, varies, vary_added = false;
    bool was_stream = false;
    char vary[96];

    /* A 304 holds the body its 200 would have: libmicrohttpd 0.9.75 then
     * writes that body's Content-Length (RFC 9110 section 8.6 allows no
     * other) and never sends the body of a 304; an empty one would get
     * "Content-Length: 0". */

    choose_coding(c, st, method, rep, &gzip, &varies);
    if (rep->static_body != NULL)
        r = MHD_create_response_from_buffer(rep->len, (void *)rep->static_body,
                                            MHD_RESPMEM_PERSISTENT);
    else if (rep->body != NULL || rep->stream != NULL) {
        streamed = rep->stream != NULL;
        was_stream = streamed;
        tracked = (rep->len > 0 || streamed) && rep->status != 304 &&
                  strcmp(method, "HEAD") != 0;
        r = held_response(svc, c, rep, &gzip);
        /* Compressed, its length is known only once it is sent. */
        streamed = streamed || gzip;
        tracked = tracked && !held_small(was_stream, rep->len, gzip);
    } else
        r = MHD_create_response_from_buffer(0, (void *)"",
                                            MHD_RESPMEM_PERSISTENT);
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
    for (size_t i = 0; i < rep->nheaders; i++) {
        const char *value = rep->headers[i].value;

        /* One Vary: Accept-Encoding joins the reply's own. */
        if (varies && !vary_added &&
            strcasecmp(rep->headers[i].name, "Vary") == 0) {
            snprintf(vary, sizeof(vary), "%s, Accept-Encoding", value);
            value = vary;
            vary_added = true;
        }
        MHD_add_response_header(r, rep->headers[i].name, value);
    }
    if (varies && !vary_added)
        MHD_add_response_header(r, "Vary", "Accept-Encoding");
    if (gzip)
        MHD_add_response_header(r, "Content-Encoding", "gzip");
    cors_add(svc, c, r, rep, preflight);
    if (close || atomic_load(&svc->draining))
        MHD_add_response_header(r, "Connection", "close");
    conn_mark(c, true);
    if (tracked)
        conn_sending(h, c, true);
    ok = MHD_queue_response(c, (unsigned)rep->status, r);
    MHD_destroy_response(r);
    {
        double dt = now() - st->start;

        metrics_observe(svc->metrics, rep->route, rep->status, dt);
        if (streamed && st->end_log == NULL &&
            (st->end_log = malloc(sizeof(*st->end_log) + strlen(url) + 1)) !=
                NULL) {
            struct end_log *e = st->end_log;

            e->status = rep->status;
            e->seconds = dt;
            e->cache = rep->cache;
            memcpy(e->vehicle_id, rep->vehicle_id, sizeof(e->vehicle_id));
            snprintf(e->method, sizeof(e->method), "%s", method);
            strcpy(e->path, url);
        } else
            log_access(method, url, rep->status,
                       rep->status == 304 ? 0 : rep->len, dt,
                       rep->vehicle_id[0] ? rep->vehicle_id : NULL, rep->cache);
    }
    service_reply_free(rep);
    return ok;
}

static enum MHD_Result refuse(struct ph_http *h, struct MHD_Connection *c,
                              const char *method, const char *url,
                              struct request_state *st, ph_status code,
                              const char *why)
{
    struct ph_http_reply rep = {0};

    rep.route = PH_ROUTE_NONE;
    service_refuse(&rep, code, why);
    /* The rest of the stream cannot be trusted to frame a next request. */
    return answer(h, c, method, url, st, &rep, true);
}

/* Fills rep with the 503 overloaded, with Retry-After, of the bound why
 * names, and counts it. */
static void shed_reply(struct ph_http *h, struct ph_http_reply *rep,
                       enum ph_shed why)
{
    char detail[200];

    if (why == PH_SHED_QUEUE)
        snprintf(detail, sizeof(detail),
                 "every worker is busy and %zu computations wait "
                 "(--queue-limit): retry later",
                 h->svc->cfg.queue_limit);
    else
        snprintf(detail, sizeof(detail),
                 "the server holds as many bytes of unsent answers and "
                 "unread bodies as it may (--max-pending-bytes, %zu): "
                 "retry later",
                 h->svc->cfg.max_pending_bytes);
    service_refuse(rep, PH_E_OVERLOADED, detail);
    service_add_header(rep, "Retry-After", "1");
    metrics_shed(h->svc->metrics, why);
}

/* Answers the 503 of shed_reply. */
static enum MHD_Result shed(struct ph_http *h, struct MHD_Connection *c,
                            const char *method, const char *url,
                            struct request_state *st, enum ph_shed why,
                            bool close)
{
    struct ph_http_reply rep = {0};

    rep.route = PH_ROUTE_NONE;
    shed_reply(h, &rep, why);
    return answer(h, c, method, url, st, &rep, close);
}

/* Whether the held bytes are at --max-pending-bytes. */
static bool over_pending(const struct ph_http *h)
{
    return metrics_pending_now(h->svc->metrics) >=
           (long long)h->svc->cfg.max_pending_bytes;
}

/* The 415 of a body in a content coding this server does not decode,
 * with the Accept-Encoding that says which it does (RFC 9110 section
 * 15.5.16). */
static enum MHD_Result refuse_coding(struct ph_http *h,
                                     struct MHD_Connection *c,
                                     const char *method, const char *url,
                                     struct request_state *st)
{
    struct ph_http_reply rep = {0};

    rep.route = PH_ROUTE_NONE;
    service_refuse(&rep, PH_E_MEDIA_TYPE,
                   "the body's Content-Encoding is not one this server "
                   "decodes: it accepts a body in gzip (or x-gzip), or as it "
                   "is (no Content-Encoding, or identity), and no other "
                   "coding nor more than one");
    service_add_header(&rep, "Accept-Encoding", "gzip");
    conn_linger(c); /* the body may be on its way */
    return answer(h, c, method, url, st, &rep, true);
}

static enum MHD_Result too_large(struct ph_http *h, struct MHD_Connection *c,
                                 const char *method, const char *url,
                                 struct request_state *st)
{
    char msg[128];

    snprintf(msg, sizeof(msg),
             "the body%s is larger than the limit of %zu bytes "
             "(--max-body-bytes)",
             st->gzip ? ", decoded," : "", st->max);
    return refuse(h, c, method, url, st, PH_E_TOO_LARGE, msg);
}

/* The body's bytes are dropped as they come (it will be refused). */
static bool dropping(const struct request_state *st)
{
    return st->too_large || st->shed || st->corrupt;
}

/* Frees the body buffer, uncounted from --max-pending-bytes: a body that
 * will be refused keeps nothing. */
static void drop_body(struct ph_http *h, struct request_state *st)
{
    metrics_pending(h->svc->metrics, -(long long)st->cap);
    free(st->body);
    st->body = NULL;
    st->len = st->cap = 0;
}

/* Frees a gzip body's decoder (at the end of the body, or of the
 * request), uncounted from --max-pending-bytes. */
static void drop_decoder(struct ph_http *h, struct request_state *st)
{
    encoding_gunzip_free(st->gunzip);
    st->gunzip = NULL;
    metrics_pending(h->svc->metrics, -(long long)st->gunzip_held);
    st->gunzip_held = 0;
}

/*
 * The one way into the body buffer: n bytes of the body as the handlers
 * will read it (decoded, for a gzip body), appended into a buffer bounded
 * at --max-body-bytes, that grows geometrically and counts in
 * --max-pending-bytes.  Past the limit the body is dropped and st->too_large
 * set (a 413 at its end: libmicrohttpd 0.9.75 cannot queue an answer in the
 * middle of an upload); past --max-pending-bytes it is dropped and st->shed
 * set (a 503).  Does nothing once either is set.  MHD_NO when memory runs
 * out (the connection closes).
 */
static enum MHD_Result body_piece(struct ph_http *h, struct MHD_Connection *c,
                                  struct request_state *st, const char *data,
                                  size_t n)
{
    struct ph_service *svc = h->svc;

    (void)c;
    if (dropping(st))
        return MHD_YES;
    if (st->len + n > st->max) {
        /* Never buffer past the limit. */
        st->too_large = true;
        drop_body(h, st);
        return MHD_YES;
    }
    if (st->len + n > st->cap) {
        /* Grow geometrically, never past the limit (checked above). */
        size_t cap = st->cap ? st->cap : 16384;
        char *nb;

        while (cap < st->len + n)
            cap *= 2;
        if (cap > st->max)
            cap = st->max;
        /* The body's buffer counts in --max-pending-bytes. */
        if (metrics_pending(svc->metrics, (long long)(cap - st->cap)) >
            (long long)svc->cfg.max_pending_bytes) {
            metrics_pending(svc->metrics, -(long long)(cap - st->cap));
            st->shed = true;
            drop_body(h, st);
            return MHD_YES;
        }
        nb = realloc(st->body, cap);
        if (nb == NULL) {
            metrics_pending(svc->metrics, -(long long)(cap - st->cap));
            return MHD_NO;
        }
        st->body = nb;
        st->cap = cap;
    }
    memcpy(st->body + st->len, data, n);
    st->len += n;
    return MHD_YES;
}

/* The decoder's sink (encoding.h): each decoded piece into body_piece,
 * stopping the decoder once the body is dropped or memory ran out. */
struct decoded {
    struct ph_http *h;
    struct MHD_Connection *c;
    struct request_state *st;
    enum MHD_Result ok;
};

static bool decoded_piece(void *cls, const char *data, size_t n)
{
    struct decoded *d = cls;

    d->ok = body_piece(d->h, d->c, d->st, data, n);
    return d->ok == MHD_YES && !dropping(d->st);
}

/* n bytes of the body as they came: decoded when it is gzip, and into
 * body_piece.  MHD_NO when memory runs out. */
static enum MHD_Result upload_piece(struct ph_http *h, struct MHD_Connection *c,
                                    struct request_state *st, const char *data,
                                    size_t n)
{
    struct decoded d = {h, c, st, MHD_YES};

    if (st->gunzip == NULL)
        return body_piece(h, c, st, data, n);
    if (st->raw > st->max) {
        /* The body as sent is bounded too: gzip is never more than a
         * few bytes larger than what it decodes to. */
        st->too_large = true;
        drop_body(h, st);
        return MHD_YES;
    }
    switch (encoding_gunzip_feed(st->gunzip, data, n, decoded_piece, &d)) {
    case ENCODING_OK:
    case ENCODING_STOPPED: /* body_piece has said why */
        break;
    case ENCODING_TOO_LARGE:
        st->too_large = true;
        drop_body(h, st);
        break;
    case ENCODING_CORRUPT:
        st->corrupt = true;
        drop_body(h, st);
        break;
    case ENCODING_NO_MEMORY:
        return MHD_NO;
    }
    return d.ok;
}

/*
 * A request computed in the pool (pool.h): its connection is suspended
 * from the end of its body until the job is done, so libmicrohttpd's
 * threads go on reading and writing the other connections meanwhile.  The
 * request's strings point into the connection (its headers, st->body),
 * which a suspended connection keeps.  The job is its request state's,
 * freed in on_completed.
 */
struct job {
    struct pool_job base; /* first: the pool hands this back */
    struct ph_http *h;
    struct MHD_Connection *c;
    struct ph_http_request req;
    struct ph_http_reply rep;
    pthread_mutex_t lock;
    bool done; /* rep is filled in */
};

static void job_run(struct pool_job *pj, bool cancelled)
{
    struct job *j = (struct job *)pj;
    struct MHD_Connection *c = j->c;

    metrics_queued(j->h->svc->metrics, -1);
    if (cancelled)
        service_refuse(&j->rep, PH_E_DRAINING,
                       "the server stopped before this request was "
                       "computed: send it again elsewhere");
    else if (over_pending(j->h))
        /* Checked again as it starts: the answers computed while it
         * waited may have filled the bound, and past this point only the
         * workers' own answers can add to it. */
        shed_reply(j->h, &j->rep, PH_SHED_MEMORY);
    else
        routes_dispatch(j->h->svc, &j->req, &j->rep);
    /* Counted from now, not from when libmicrohttpd's thread queues it:
     * the next job's check above must see it. */
    if (j->rep.stream == NULL)
        j->rep.held = j->rep.len;
    if (j->rep.body != NULL || j->rep.stream != NULL) {
        metrics_pending(j->h->svc->metrics, (long long)j->rep.held);
        j->rep.counted = true;
    }
    /* The submitter suspends the connection under the lock, so by now it
     * is suspended; once resumed, the job may be freed at any moment. */
    pthread_mutex_lock(&j->lock);
    j->done = true;
    pthread_mutex_unlock(&j->lock);
    MHD_resume_connection(c);
}

static void job_free(struct job *j)
{
    if (j == NULL)
        return;
    /* Never answered (the connection closed while it was computed). */
    if (j->rep.counted)
        metrics_pending(j->h->svc->metrics, -(long long)j->rep.held);
    service_reply_free(&j->rep);
    pthread_mutex_destroy(&j->lock);
    free(j);
}

/* Queues the request in the pool, suspending its connection, or sheds it
 * when the queue is full. */
static enum MHD_Result compute(struct ph_http *h, struct MHD_Connection *c,
                               const char *method, const char *url,
                               struct request_state *st,
                               const struct ph_http_request *req)
{
    struct job *j = calloc(1, sizeof(*j));

    if (j == NULL)
        return MHD_NO;
    j->base.run = job_run;
    j->h = h;
    j->c = c;
    j->req = *req;
    pthread_mutex_init(&j->lock, NULL);
    metrics_queued(h->svc->metrics, 1);
    /* Under the job's lock, so that it cannot resume the connection
     * before this suspends it. */
    pthread_mutex_lock(&j->lock);
    if (!pool_submit(h->pool, &j->base)) {
        pthread_mutex_unlock(&j->lock);
        metrics_queued(h->svc->metrics, -1);
        job_free(j);
        return shed(h, c, method, url, st, PH_SHED_QUEUE, false);
    }
    st->job = j;
    MHD_suspend_connection(c);
    pthread_mutex_unlock(&j->lock);
    return MHD_YES;
}

/*
 * The first call of an NDJSON batch (server/batch.h): the token, the held
 * bytes' bound, then the batch and its thread.  The body's size is the
 * batch's, not bounded by --max-body-bytes (each line is); --timeout's
 * rule on a request's arrival does not apply to it (it arrives as it is
 * answered), libmicrohttpd's idle timeout does.
 */
static enum MHD_Result start_batch(struct ph_http *h, struct MHD_Connection *c,
                                   const char *method, const char *url,
                                   const char *version,
                                   struct request_state *st,
                                   enum ph_route route)
{
    struct ph_service *svc = h->svc;
    struct ph_http_request req = request_of(svc, c, st, method, url);
    struct ph_http_reply rep = {0};

    if (svc->cfg.auth && !routes_authorize(svc, &req, &rep)) {
        conn_linger(c);
        return answer(h, c, method, url, st, &rep, true);
    }
    if (over_pending(h)) {
        conn_linger(c);
        return shed(h, c, method, url, st, PH_SHED_MEMORY, true);
    }
    if (st->gzip) {
        /* A batch is bounded line by line (--max-body-bytes) and by its
         * lines (--max-batch-lines), not as a whole: so is its decoder. */
        st->gunzip = encoding_gunzip_new(SIZE_MAX / 2);
        if (st->gunzip == NULL)
            return MHD_NO;
        st->gunzip_held = encoding_gunzip_held_bytes();
        metrics_pending(svc->metrics, (long long)st->gunzip_held);
    }
    st->batch = batch_start(
        h, c, route, method, url, version, req.accept,
        joined_of(c, "Accept-Encoding", &st->accept_encoding), &rep);
    if (st->batch == NULL) {
        conn_linger(c);
        return answer(h, c, method, url, st, &rep, true);
    }
    conn_mark(c, true);
    return MHD_YES;
}

/* The decoder's sink for a batch: each decoded piece into the batch. */
static bool batch_sink(void *cls, const char *data, size_t n)
{
    return batch_piece(cls, data, n);
}

/*
 * A call of the access handler for a batch: its body's pieces (decoded
 * when it is gzip) into the batch, and its end.  Returns MHD_NO once the
 * batch is answered (or cut): the connection then closes.  A gzip body
 * that does not decode is a malformed framing: the answer is cut, its
 * lines so far sent, the chunked body never ended.
 */
static enum MHD_Result batch_call(struct MHD_Connection *c,
                                  struct request_state *st, const char *data,
                                  size_t n)
{
    bool go;

    if (n > 0 && st->gunzip != NULL) {
        enum encoding_result r =
            encoding_gunzip_feed(st->gunzip, data, n, batch_sink, st->batch);

        go = r == ENCODING_OK;
        if (r == ENCODING_CORRUPT || r == ENCODING_TOO_LARGE)
            batch_cut(st->batch, "does not decode");
    } else if (n > 0)
        go = batch_piece(st->batch, data, n);
    else if (st->gunzip != NULL &&
             encoding_gunzip_finish(st->gunzip) != ENCODING_OK) {
        batch_cut(st->batch, "is truncated");
        go = false;
    } else
        go = !batch_end(st->batch);
    if (go)
        return MHD_YES;
    if (batch_left_body(st->batch))
        conn_linger(c);
    log_mhd_quiet_close();
    return MHD_NO; /* answered: the connection closes */
}

enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url,
                           const char *method, const char *version,
                           const char *upload_data, size_t *upload_data_size,
                           void **con_cls)
{
    struct ph_http *h = cls;
    struct ph_service *svc = h->svc;
    struct request_state *st = *con_cls;

    url = origin_form(url);
    if (st == NULL) {
        const char *why = NULL;
        long long declared;
        ph_status code;
        enum ph_route route;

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
            return refuse(h, c, method, url, st, code, why);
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
                return answer(h, c, method, url, st, &rep, true);
            }
            if (!routes_takes_body(&req)) {
                routes_dispatch(svc, &req, &rep);
                conn_linger(c);
                return answer(h, c, method, url, st, &rep, true);
            }
        }
        if (declared > 0 || MHD_lookup_connection_value(c, MHD_HEADER_KIND,
                                                        "Transfer-Encoding")) {
            enum body_coding coding = body_coding(c);

            if (coding == BODY_UNSUPPORTED)
                /* A body in a coding read as it is would be a 400, or a
                 * 200 of the wrong document: refused before it is
                 * read. */
                return refuse_coding(h, c, method, url, st);
            st->gzip = coding == BODY_GZIP;
        }
        if (batch_wanted(
                method, url,
                MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Type"),
                &route))
            return start_batch(h, c, method, url, version, st, route);
        if (declared > (long long)st->max) {
            char msg[128];

            snprintf(msg, sizeof(msg),
                     "the body is larger than the limit of %zu bytes", st->max);
            conn_linger(c);
            return refuse(h, c, method, url, st, PH_E_TOO_LARGE, msg);
        }
        if ((declared > 0 || MHD_lookup_connection_value(
                                 c, MHD_HEADER_KIND, "Transfer-Encoding")) &&
            over_pending(h)) {
            /* No body is read while the held bytes are at the bound. */
            conn_linger(c);
            return shed(h, c, method, url, st, PH_SHED_MEMORY, true);
        }
        if (st->gzip) {
            /* Decoded as it comes, bounded at the same limit. */
            st->gunzip = encoding_gunzip_new(st->max);
            if (st->gunzip == NULL)
                return MHD_NO;
            st->gunzip_held = encoding_gunzip_held_bytes();
            metrics_pending(svc->metrics, (long long)st->gunzip_held);
        }
        return MHD_YES; /* the body, if any, comes in the next calls */
    }
    if (st->batch != NULL) {
        /* Its thread answers it; libmicrohttpd only reads it. */
        size_t n = *upload_data_size;

        *upload_data_size = 0;
        return batch_call(c, st, upload_data, n);
    }
    if (*upload_data_size > 0) {
        size_t n = *upload_data_size;

        *upload_data_size = 0;
        st->raw += n;
        if (!dropping(st) && upload_piece(h, c, st, upload_data, n) == MHD_NO)
            return MHD_NO;
        if (dropping(st)) {
            /* Raw bytes: what the client makes the daemon read. */
            st->discarded += n;
            /* A body that goes on and on is cut off without an answer. */
            return st->discarded > DISCARD_FACTOR * st->max + (1u << 20)
                       ? MHD_NO
                       : MHD_YES;
        }
        return MHD_YES;
    }
    /* The request has arrived: --timeout no longer runs while it is
     * computed and answered. */
    conn_mark(c, true);
    if (st->job != NULL)
        /* Resumed: the pool has computed it (a resume comes only then). */
        return answer(h, c, method, url, st, &st->job->rep, false);
    if (st->gunzip != NULL && !dropping(st) &&
        encoding_gunzip_finish(st->gunzip) != ENCODING_OK)
        st->corrupt = true; /* it stopped in a member, or none came */
    drop_decoder(h, st);
    if (st->too_large)
        return too_large(h, c, method, url, st);
    if (st->shed)
        return shed(h, c, method, url, st, PH_SHED_MEMORY, true);
    if (st->corrupt)
        return refuse(h, c, method, url, st, PH_E_BAD_REQUEST,
                      "the body is labelled gzip (Content-Encoding) but is "
                      "not whole gzip: corrupt, truncated, or followed by "
                      "bytes that are not another gzip member");
    {
        struct ph_http_request req = request_of(svc, c, st, method, url);
        struct ph_http_reply rep = {0};
        struct ph_prepared prep = {0};

        if (st->body != NULL) {
            req.body = st->body;
            req.body_len = st->len;
        }
        if (h->pool != NULL && routes_takes_body(&req)) {
            /* Every computation: none starts while the answers already
             * computed hold the bytes. */
            if (over_pending(h))
                return shed(h, c, method, url, st, PH_SHED_MEMORY, false);
            /* A cheap body is decoded once: the handler takes what
             * handlers_cheap decoded. */
            req.prepared = &prep;
            if (!handlers_cheap(svc, &req)) {
                req.prepared = NULL; /* decoded again on a worker */
                return compute(h, c, method, url, st, &req);
            }
        }
        routes_dispatch(svc, &req, &rep);
        pipeline_prepared_free(&prep); /* a refusal before the handler */
        return answer(h, c, method, url, st, &rep, false);
    }
}

/* The only place a request's state is freed. */
void on_completed(void *cls, struct MHD_Connection *c, void **con_cls,
                  enum MHD_RequestTerminationCode toe)
{
    struct ph_http *h = cls;
    struct ph_service *svc = h->svc;
    struct request_state *st = *con_cls;

    (void)toe;
    if (st != NULL && st->end_log != NULL) {
        /* The bytes handed to libmicrohttpd: all of them when the answer
         * went out whole, fewer when the client went or was cut. */
        struct end_log *e = st->end_log;
        struct conn *k = conn_of(c);

        log_access(e->method, e->path, e->status,
                   k != NULL ? atomic_load(&k->sent) : 0, e->seconds,
                   e->vehicle_id[0] ? e->vehicle_id : NULL, e->cache);
        free(e);
        st->end_log = NULL;
    }
    conn_sending(h, c, false);
    conn_mark(c, false); /* the next request's time starts now */
    if (st == NULL)
        return;
    metrics_inflight(svc->metrics, -1);
    metrics_pending(svc->metrics, -(long long)st->cap);
    drop_decoder(h, st);
    job_free(st->job);
    batch_free(st->batch);
    free(st->body);
    free(st->accept);
    free(st->accept_encoding);
    free(st);
    *con_cls = NULL;
}

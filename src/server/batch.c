/*
 * server/batch: NDJSON batches over HTTP, answered by a thread of their own
 * on a duplicate of the connection's socket while libmicrohttpd reads the
 * body (batch.h says why).
 *
 * The threads' shared state is under the batch's lock: the inbox (body
 * bytes not yet taken by the thread), and the flags ended (the body has
 * arrived), suspended (the connection is, by this file), stopped (end now:
 * the completion callback or the daemon's stop) and done (the thread has
 * finished).  Whoever clears suspended under the lock resumes the
 * connection, once, after unlocking; the access handler suspends it under
 * the lock, so a resume always follows its suspend.
 */
#include "server/batch.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#include "pipeline/batch.h"
#include "server/encoding.h"
#include "server/handlers.h"
#include "server/log.h"
#include "server/metrics.h"
#include "server/negotiate.h"
#include "json/codec.h"
#include "json/stream.h"

/* The answer bytes gathered before they are written as one chunk. */
#define OUT_CAP   ((size_t)64 * 1024)
#define OUT_FLUSH ((size_t)32 * 1024)
/* Answers put out this long after the last flush are flushed: the
 * client sees answers while a slow line is computed. */
#define FLUSH_AFTER_S 0.05
/* Lines in flight at once (read, computed or waiting to be put out), and
 * the most bytes of answers computed ahead of the one being put out: past
 * it only the oldest line is computed.  So a batch holds at most RING
 * lines of --max-body-bytes, AHEAD_MAX bytes of answers and one answer a
 * computing thread. */
#define RING      64
#define AHEAD_MAX ((size_t)8 << 20)
/* Threads of one batch that compute its lines, the batch's own included:
 * --workers, at most this. */
#define LANES_MAX 8

/* A line in flight: [head, claim) of the ring are being computed or done,
 * [claim, tail) wait for a thread. */
struct slot {
    size_t lineno;
    char *text; /* the line's copy, cap bytes */
    size_t len, cap;
    bool too_long;
    bool done, failed; /* computed; batch_answer ran out of memory */
    size_t held;       /* the answer's bytes, counted in ahead */
    struct ph_batch_answer a;
};

struct batch {
    struct batch *prev, *next; /* h->batches, under h->lock */
    struct ph_http *h;
    struct MHD_Connection *c;
    enum ph_route route;
    struct ph_pipeline_in in;
    size_t max_line, max_lines;
    int fd; /* the duplicate the thread writes on */
    bool chunked, gzip;
    char headers[1024]; /* the status line and headers */
    size_t headers_len;
    char method[8], path[32];
    double start;
    pthread_t thread;
    pthread_mutex_t lock;
    pthread_cond_t cond;
    /* Under the lock. */
    char *inbox;
    size_t inlen, incap;
    bool ended, suspended, stopped, done;
    /* The thread's own. */
    char *work;
    size_t workcap;
    struct ph_lines *lines;
    char out[OUT_CAP];
    size_t olen;
    struct encoding_gzip *gz; /* when gzip */
    size_t gz_held;           /* its bytes, in --max-pending-bytes */
    const char *cut_why;      /* a framing fault that cut it, or NULL */
    bool head_sent, cut, left_body;
    size_t results, problems;
    size_t sent;
    double flushed;
    /* The ring, under rlock; head, claim and tail count lines. */
    pthread_mutex_t rlock;
    pthread_cond_t rwork; /* a line to compute, or rstop */
    pthread_cond_t rdone; /* a line computed */
    struct slot ring[RING];
    size_t head, claim, tail, ahead;
    bool rstop;
    pthread_t lanes[LANES_MAX - 1];
    size_t nlanes;
};

bool batch_wanted(const char *method, const char *url, const char *content_type,
                  enum ph_route *route)
{
    static const enum ph_route R[] = {PH_ROUTE_COEFFICIENTS, PH_ROUTE_SIMULATE,
                                      PH_ROUTE_BRIDGES, PH_ROUTE_STUDIES};

    if (strcmp(method, "POST") != 0 ||
        !handlers_media_type(content_type, PH_NDJSON_MEDIA_TYPE))
        return false;
    for (size_t i = 0; i < sizeof(R) / sizeof(R[0]); i++)
        if (strcmp(url, routes_path(R[i])) == 0) {
            *route = R[i];
            return true;
        }
    return false;
}

static enum ph_job job_of(enum ph_route r)
{
    switch (r) {
    case PH_ROUTE_SIMULATE:
        return PH_JOB_SIMULATE;
    case PH_ROUTE_BRIDGES:
        return PH_JOB_BRIDGE;
    case PH_ROUTE_STUDIES:
        return PH_JOB_STUDY;
    default:
        return PH_JOB_COEFFICIENTS;
    }
}

/* Whether the thread is to stop (read without the lock: a hint; the
 * thread checks it again under the lock before it waits). */
static bool stopping(struct batch *b)
{
    bool s;

    pthread_mutex_lock(&b->lock);
    s = b->stopped;
    pthread_mutex_unlock(&b->lock);
    return s;
}

/*
 * Writes every byte of the iovs on the socket, waiting for room; false
 * when the connection failed, the batch was stopped, or no byte could be
 * written for --timeout seconds (a client that stopped reading: cut).
 */
static bool send_all(struct batch *b, struct iovec *iov, int n)
{
    double idle_since = now();
    double limit = (double)b->h->svc->cfg.timeout;

    while (n > 0) {
        struct msghdr msg = {.msg_iov = iov, .msg_iovlen = (size_t)n};
        ssize_t w = sendmsg(b->fd, &msg, MSG_NOSIGNAL);

        if (w < 0) {
            struct pollfd p = {.fd = b->fd, .events = POLLOUT};

            if (errno == EINTR)
                continue;
            if (errno != EAGAIN && errno != EWOULDBLOCK)
                return false;
            if (stopping(b))
                return false;
            if (now() - idle_since > limit) {
                log_message("warning",
                            "cut an NDJSON answer whose client took nothing "
                            "for --timeout (%zu s)",
                            b->h->svc->cfg.timeout);
                return false;
            }
            (void)poll(&p, 1, 100);
            continue;
        }
        idle_since = now();
        b->sent += (size_t)w;
        while (n > 0 && (size_t)w >= iov->iov_len) {
            w -= (ssize_t)iov->iov_len;
            iov++;
            n--;
        }
        if (n > 0) {
            iov->iov_base = (char *)iov->iov_base + w;
            iov->iov_len -= (size_t)w;
        }
    }
    return true;
}

/* Writes n bytes of answer as one chunk (as they are over HTTP/1.0),
 * after the head if it has not gone yet.  Marks the batch cut on
 * failure. */
static bool send_chunk(struct batch *b, const void *data, size_t n)
{
    struct iovec iov[4];
    char size[24];
    int k = 0;

    if (b->cut)
        return false;
    if (!b->head_sent) {
        iov[k++] = (struct iovec){b->headers, b->headers_len};
        b->head_sent = true;
    }
    if (n > 0 && b->chunked) {
        int len = snprintf(size, sizeof(size), "%zx\r\n", n);

        iov[k++] = (struct iovec){size, (size_t)len};
    }
    if (n > 0)
        iov[k++] = (struct iovec){(void *)data, n};
    if (n > 0 && b->chunked)
        iov[k++] = (struct iovec){"\r\n", 2};
    if (k > 0 && !send_all(b, iov, k))
        b->cut = true;
    return !b->cut;
}

/* The gzip encoder's sink: its bytes as chunks. */
static bool gzip_sink(void *cls, const char *data, size_t n)
{
    return send_chunk(cls, data, n);
}

/* Writes the gathered answer bytes (compressed when gzip); sync: so that
 * the client can read them now (a gzip answer is flushed to a byte
 * boundary). */
static bool flush_out(struct batch *b, bool sync)
{
    bool ok = !b->cut;

    if (ok && b->gz != NULL) {
        ok = encoding_gzip_write(b->gz, b->out, b->olen, gzip_sink, b) ==
                 ENCODING_OK &&
             (!sync || encoding_gzip_flush(b->gz, gzip_sink, b) == ENCODING_OK);
    } else if (ok && b->olen > 0)
        ok = send_chunk(b, b->out, b->olen);
    b->olen = 0;
    b->flushed = now();
    if (!ok)
        b->cut = true;
    return ok;
}

static bool out_put(struct batch *b, const char *data, size_t n)
{
    while (n > 0) {
        size_t k = OUT_CAP - b->olen < n ? OUT_CAP - b->olen : n;

        memcpy(b->out + b->olen, data, k);
        b->olen += k;
        data += k;
        n -= k;
        if (b->olen == OUT_CAP && !flush_out(b, false))
            return false;
    }
    return !b->cut;
}

/* An answer line into the output; false when the connection failed. */
static bool put_answer(struct batch *b, struct ph_batch_answer *a)
{
    bool ok = out_put(b, a->text, a->len);

    if (ok && a->stream != NULL) {
        for (;;) {
            size_t n;

            if (b->olen == OUT_CAP && !flush_out(b, false)) {
                ok = false;
                break;
            }
            n = stream_read(a->stream, b->out + b->olen, OUT_CAP - b->olen);
            if (n == 0)
                break;
            b->olen += n;
        }
        /* A stream that fails has lost its line's end: the answer is cut
         * rather than given a broken line. */
        if (stream_failed(a->stream)) {
            b->cut = true;
            ok = false;
        }
        if (ok)
            ok = out_put(b, "\n", 1);
    }
    if (a->ok)
        b->results++;
    else
        b->problems++;
    batch_answer_free(a);
    return ok;
}

/* The problem line of the line past --max-batch-lines. */
static bool too_many_lines(struct batch *b, size_t lineno)
{
    char detail[160];
    struct ph_problem pb;
    struct ph_batch_answer a;
    char *doc;
    size_t len = 0;

    snprintf(detail, sizeof(detail),
             "the batch has more than %zu lines (--max-batch-lines): "
             "it ends here, unread",
             b->max_lines);
    error_problem_init(&pb);
    error_fail(&pb, PH_E_TOO_LARGE, NULL, "%s", detail);
    doc = codec_encode_problem(&pb, &len);
    b->left_body = true;
    if (doc == NULL || len < 2)
        return free(doc), b->cut = true, false;
    memset(&a, 0, sizeof(a));
    a.len = (size_t)snprintf(NULL, 0, "{\"line\":%zu,", lineno) + len;
    a.text = malloc(a.len + 1);
    if (a.text == NULL)
        return free(doc), b->cut = true, false;
    snprintf(a.text, a.len + 1, "{\"line\":%zu,%s", lineno, doc + 1);
    a.text[a.len - 1] = '\n';
    free(doc);
    (void)put_answer(b, &a);
    return false; /* the batch ends here */
}

/* Whether a line before slot k (claimed, so in [head, claim)) is still
 * being computed; under rlock. */
static bool earlier_pending(const struct batch *b, const struct slot *k)
{
    for (size_t i = b->head; &b->ring[i % RING] != k; i++)
        if (!b->ring[i % RING].done)
            return true;
    return false;
}

/* Computes the line of slot k (claimed): its answer, and done. */
static void compute(struct batch *b, struct slot *k)
{
    bool failed = batch_answer(&b->in, k->lineno, k->text, k->len, k->too_long,
                               b->max_line, &k->a) != PH_OK;
    size_t held;

    /* A vehicle_id not in the cache may be one an earlier line, computed
     * by another thread meanwhile, is caching: the line is answered again
     * once every earlier line is, as if the lines ran one by one (only
     * the lines before it are waited for, so this never waits in a
     * circle). */
    if (!failed && !k->a.ok && k->a.status == 404) {
        bool again;

        pthread_mutex_lock(&b->rlock);
        again = earlier_pending(b, k);
        while (earlier_pending(b, k))
            pthread_cond_wait(&b->rdone, &b->rlock);
        pthread_mutex_unlock(&b->rlock);
        if (again) {
            batch_answer_free(&k->a);
            failed = batch_answer(&b->in, k->lineno, k->text, k->len,
                                  k->too_long, b->max_line, &k->a) != PH_OK;
        }
    }
    held =
        k->a.len + (k->a.stream != NULL ? stream_held_bytes(k->a.stream) : 0);
    pthread_mutex_lock(&b->rlock);
    k->done = true;
    k->failed = failed;
    k->held = held;
    b->ahead += held;
    pthread_cond_broadcast(&b->rdone);
    pthread_mutex_unlock(&b->rlock);
}

/* A computing thread of the batch besides its own: takes the oldest line
 * waiting while the answers computed ahead are under AHEAD_MAX. */
static void *lane_main(void *arg)
{
    struct batch *b = arg;

    pthread_mutex_lock(&b->rlock);
    for (;;) {
        struct slot *k;

        while (!b->rstop && !(b->claim < b->tail && b->ahead < AHEAD_MAX))
            pthread_cond_wait(&b->rwork, &b->rlock);
        if (b->rstop)
            break;
        k = &b->ring[b->claim++ % RING];
        pthread_mutex_unlock(&b->rlock);
        compute(b, k);
        pthread_mutex_lock(&b->rlock);
    }
    pthread_mutex_unlock(&b->rlock);
    return NULL;
}

/*
 * One step of the batch's own thread, under rlock: puts out the oldest line
 * if it is computed, else computes the oldest line waiting, else waits for
 * a line to be computed.  Returns false when the connection failed (the
 * line is then dropped).
 */
static bool step(struct batch *b)
{
    struct slot *k = &b->ring[b->head % RING];
    bool ok = true;

    if (k->done) {
        pthread_mutex_unlock(&b->rlock);
        if (k->failed)
            b->cut = true, ok = false;
        else
            ok = put_answer(b, &k->a);
        batch_answer_free(&k->a);
        if (ok && (b->olen >= OUT_FLUSH || now() - b->flushed > FLUSH_AFTER_S))
            ok = flush_out(b, now() - b->flushed > FLUSH_AFTER_S);
        pthread_mutex_lock(&b->rlock);
        b->ahead -= k->held;
        k->done = false;
        b->head++;
        pthread_cond_broadcast(&b->rwork); /* room ahead */
    } else if (b->claim < b->tail) {
        struct slot *c = &b->ring[b->claim++ % RING];

        pthread_mutex_unlock(&b->rlock);
        compute(b, c);
        pthread_mutex_lock(&b->rlock);
    } else
        pthread_cond_wait(&b->rdone, &b->rlock);
    return ok;
}

/* Puts out every line in flight, in order.  False when the connection
 * failed. */
static bool drain(struct batch *b)
{
    bool ok = true;

    pthread_mutex_lock(&b->rlock);
    while (ok && b->head < b->tail)
        ok = step(b);
    pthread_mutex_unlock(&b->rlock);
    return ok && !b->cut;
}

/* The splitter's callback: the line into the ring (its answer is put out
 * in order as it is computed).  False ends the batch. */
static bool on_line(void *cls, size_t lineno, const char *text, size_t len,
                    bool too_long)
{
    struct batch *b = cls;
    struct slot *k;
    bool ok = true;

    if (lineno > b->max_lines)
        return drain(b) && too_many_lines(b, b->max_lines + 1);
    if (stopping(b))
        return b->cut = true, false;
    pthread_mutex_lock(&b->rlock);
    while (ok && b->tail - b->head == RING)
        ok = step(b);
    pthread_mutex_unlock(&b->rlock);
    if (!ok || b->cut)
        return false;
    /* Past tail: no other thread looks at it. */
    k = &b->ring[b->tail % RING];
    if (!too_long && len > k->cap) {
        char *t = realloc(k->text, len);

        if (t == NULL)
            return b->cut = true, false;
        k->text = t;
        k->cap = len;
    }
    if (!too_long)
        memcpy(k->text, text, len);
    k->lineno = lineno;
    k->len = len;
    k->too_long = too_long;
    pthread_mutex_lock(&b->rlock);
    b->tail++;
    pthread_cond_signal(&b->rwork);
    /* What is computed already goes out. */
    while (ok && b->head < b->claim && b->ring[b->head % RING].done)
        ok = step(b);
    pthread_mutex_unlock(&b->rlock);
    return ok && !b->cut;
}

/* Stops the computing threads and frees what the ring holds. */
static void lanes_stop(struct batch *b)
{
    pthread_mutex_lock(&b->rlock);
    b->rstop = true;
    pthread_cond_broadcast(&b->rwork);
    pthread_mutex_unlock(&b->rlock);
    for (size_t i = 0; i < b->nlanes; i++)
        pthread_join(b->lanes[i], NULL);
    b->nlanes = 0;
    /* Claimed lines are computed by now (the lanes finish theirs). */
    for (size_t i = 0; i < RING; i++) {
        batch_answer_free(&b->ring[i].a);
        free(b->ring[i].text);
        b->ring[i] = (struct slot){0};
    }
}

/* Resumes the connection if this file suspended it; under the lock, and
 * the caller resumes after unlocking when it returns true. */
static bool take_suspended(struct batch *b)
{
    bool was = b->suspended;

    b->suspended = false;
    return was;
}

/* The Date header's value, now (RFC 9110 section 5.6.7). */
static void http_date(char *buf, size_t len)
{
    struct tm tm;
    time_t t = time(NULL);

    gmtime_r(&t, &tm);
    strftime(buf, len, "%a, %d %b %Y %H:%M:%S GMT", &tm);
}

/*
 * The answer of a batch whose body's framing broke before any line went
 * out: a whole 400 problem instead of the 200.  Returns the status sent.
 */
static int send_problem(struct batch *b, const char *why)
{
    struct ph_problem pb;
    char head[320], date[64], *doc;
    size_t len = 0;
    int n;

    error_problem_init(&pb);
    error_fail(&pb, PH_E_BAD_REQUEST, NULL,
               "the batch's body is labelled gzip (Content-Encoding) but %s: "
               "send whole gzip",
               why);
    doc = codec_encode_problem(&pb, &len);
    if (doc == NULL)
        return 500;
    http_date(date, sizeof(date));
    n = snprintf(head, sizeof(head),
                 "HTTP/1.%c 400 Bad Request\r\nDate: %s\r\nContent-Type: "
                 "application/problem+json\r\nContent-Length: %zu\r\n"
                 "Vary: Accept, Accept-Encoding\r\nConnection: close\r\n\r\n",
                 b->chunked ? '1' : '0', date, len);
    {
        struct iovec iov[2] = {{head, (size_t)n}, {doc, len}};

        b->head_sent = true;
        (void)send_all(b, iov, 2);
    }
    free(doc);
    return 400;
}

/* The monotonic time ms from now, for a timed wait. */
static struct timespec deadline_in(long ms)
{
    struct timespec t;

    clock_gettime(CLOCK_MONOTONIC, &t);
    t.tv_nsec += ms * 1000000L;
    if (t.tv_nsec >= 1000000000L) {
        t.tv_sec++;
        t.tv_nsec -= 1000000000L;
    }
    return t;
}

/* How long the batch's thread waits for more body, with lines in flight,
 * before it puts them all out: a batch that arrives steadily keeps its
 * computing threads busy, one that pauses gets its answers. */
#define IDLE_DRAIN_MS 2

static void *batch_main(void *arg)
{
    struct batch *b = arg;
    size_t want = b->h->svc->cfg.workers;
    bool go = true;
    const char *why;
    int status = 200;

    /* Its computing threads; with fewer (no thread), it computes alone. */
    want = want > LANES_MAX ? LANES_MAX : want;
    while (b->nlanes + 1 < want &&
           pthread_create(&b->lanes[b->nlanes], NULL, lane_main, b) == 0)
        b->nlanes++;
    pthread_mutex_lock(&b->lock);
    while (go) {
        char *work;
        size_t n, wcap;
        bool resume, last;

        while (go && b->inlen == 0 && !b->ended && !b->stopped) {
            struct timespec until;

            if (b->head == b->tail && b->olen == 0) {
                pthread_cond_wait(&b->cond, &b->lock);
                continue;
            }
            until = deadline_in(IDLE_DRAIN_MS);
            if (pthread_cond_timedwait(&b->cond, &b->lock, &until) !=
                    ETIMEDOUT ||
                b->inlen > 0 || b->ended || b->stopped)
                continue;
            pthread_mutex_unlock(&b->lock);
            go = drain(b) && flush_out(b, true);
            pthread_mutex_lock(&b->lock);
        }
        if (!go)
            break;
        if (b->stopped) {
            b->cut = true;
            break;
        }
        last = b->ended;
        /* Take the inbox whole; the handler fills the other buffer. */
        work = b->inbox;
        n = b->inlen;
        wcap = b->incap;
        b->inbox = b->work;
        b->incap = b->workcap;
        b->inlen = 0;
        b->work = work;
        b->workcap = wcap;
        resume = !last && take_suspended(b);
        pthread_mutex_unlock(&b->lock);
        if (resume)
            MHD_resume_connection(b->c);
        if (n > 0) {
            size_t used = lines_feed(b->lines, work, n, on_line, b);

            if (used != n || b->cut)
                go = false;
            else if (lines_count(b->lines) > b->max_lines) {
                /* Blank lines past the bound (no callback for them). */
                if (drain(b))
                    (void)too_many_lines(b, b->max_lines + 1);
                go = false;
            }
        }
        if (go && last) {
            go = false;
            if (lines_finish(b->lines, on_line, b))
                (void)drain(b);
        }
        pthread_mutex_lock(&b->lock);
    }
    if (!b->ended)
        b->left_body = true; /* stopped before the body's end */
    pthread_mutex_unlock(&b->lock);
    lanes_stop(b);
    if (!b->cut && !stopping(b)) {
        (void)flush_out(b, false);
        if (b->gz != NULL && !b->cut &&
            encoding_gzip_end(b->gz, gzip_sink, b) != ENCODING_OK)
            b->cut = true;
        if (!b->cut)
            (void)send_chunk(b, NULL, 0); /* the head, if nothing else went */
        if (b->chunked && !b->cut) {
            struct iovec last = {"0\r\n\r\n", 5};

            b->cut = !send_all(b, &last, 1);
        }
    }
    pthread_mutex_lock(&b->lock);
    why = b->cut_why;
    pthread_mutex_unlock(&b->lock);
    if (why != NULL && !b->head_sent)
        /* Nothing went yet: the whole answer is the problem. */
        status = send_problem(b, why);
    else if (why != NULL)
        log_message("warning", "cut an NDJSON answer whose gzip body %s", why);
    {
        double dt = now() - b->start;
        struct ph_service *svc = b->h->svc;

        metrics_batch_lines(svc->metrics, b->route, b->results, b->problems);
        metrics_observe(svc->metrics, b->route, status, dt);
        log_access(b->method, b->path, status, b->sent, dt, NULL, NULL);
    }
    /* A cut answer: libmicrohttpd sees the connection end at once rather
     * than wait for the client's next bytes or its idle timeout. */
    if (b->cut)
        shutdown(b->fd, SHUT_RDWR);
    close(b->fd);
    b->fd = -1;
    pthread_mutex_lock(&b->lock);
    b->done = true;
    {
        bool resume = take_suspended(b);

        pthread_mutex_unlock(&b->lock);
        if (resume)
            MHD_resume_connection(b->c);
    }
    return NULL;
}

/* The head of the answer: status line and headers. */
static bool make_head(struct batch *b, struct ph_service *svc,
                      struct MHD_Connection *c, const char *version)
{
    const char *origin =
        MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Origin");
    char date[64], cors[1400] = "";
    bool vary_origin = false;
    int n;

    b->chunked = strcmp(version, MHD_HTTP_VERSION_1_0) != 0;
    http_date(date, sizeof(date));
    if (config_cors_allows(&svc->cfg, origin)) {
        /* As cors_add words it for the other answers. */
        bool any = strcmp(svc->cfg.cors_origin, "*") == 0;

        n = snprintf(cors, sizeof(cors),
                     "Access-Control-Allow-Origin: %s\r\n"
                     "Access-Control-Expose-Headers: Location, "
                     "WWW-Authenticate\r\n",
                     any ? "*" : origin);
        if (n < 0 || (size_t)n >= sizeof(cors))
            return false;
        vary_origin = !any;
    }
    n = snprintf(b->headers, sizeof(b->headers),
                 "HTTP/1.%c 200 OK\r\nDate: %s\r\nContent-Type: %s\r\n"
                 "Vary: Accept, Accept-Encoding%s\r\n%s%s%s"
                 "Connection: close\r\n\r\n",
                 b->chunked ? '1' : '0', date, PH_NDJSON_MEDIA_TYPE,
                 vary_origin ? ", Origin" : "",
                 b->gzip ? "Content-Encoding: gzip\r\n" : "",
                 b->chunked ? "Transfer-Encoding: chunked\r\n" : "", cors);
    if (n < 0 || (size_t)n >= sizeof(b->headers))
        return false;
    b->headers_len = (size_t)n;
    return true;
}

static void batch_destroy(struct batch *b)
{
    if (b->fd >= 0)
        close(b->fd);
    if (b->gz != NULL) {
        metrics_gzip(b->h->svc->metrics, encoding_gzip_total_in(b->gz),
                     encoding_gzip_total_out(b->gz));
        metrics_pending(b->h->svc->metrics, -(long long)b->gz_held);
        encoding_gzip_free(b->gz);
    }
    lines_free(b->lines);
    pthread_mutex_destroy(&b->rlock);
    pthread_cond_destroy(&b->rwork);
    pthread_cond_destroy(&b->rdone);
    free(b->inbox);
    free(b->work);
    pthread_mutex_destroy(&b->lock);
    pthread_cond_destroy(&b->cond);
    free(b);
}

/* Takes b out of the daemon's running batches. */
static void batch_unlink(struct ph_http *h, struct batch *b)
{
    pthread_mutex_lock(&h->lock);
    if (b->prev != NULL)
        b->prev->next = b->next;
    else
        h->batches = b->next;
    if (b->next != NULL)
        b->next->prev = b->prev;
    h->nbatches--;
    pthread_mutex_unlock(&h->lock);
}

struct batch *batch_start(struct ph_http *h, struct MHD_Connection *c,
                          enum ph_route route, const char *method,
                          const char *url, const char *version,
                          const char *accept, const char *accept_encoding,
                          struct ph_http_reply *rep)
{
    static const char *const OFFER[] = {PH_NDJSON_MEDIA_TYPE};
    struct ph_service *svc = h->svc;
    const union MHD_ConnectionInfo *info =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
    struct batch *b;
    size_t chosen;
    bool full, closed;

    rep->route = route;
    if (!negotiate_media(accept, OFFER, 1, &chosen)) {
        service_refuse(rep, PH_E_NOT_ACCEPTABLE,
                       "a batch (Content-Type: application/x-ndjson) is "
                       "answered application/x-ndjson: send an Accept that "
                       "takes it");
        /* As every other answer of these routes: it depends on Accept. */
        service_add_header(rep, "Vary", "Accept");
        return NULL;
    }
    b = calloc(1, sizeof(*b));
    if (b == NULL || info == NULL) {
        free(b);
        service_refuse(rep, PH_E_NOMEM, "out of memory");
        return NULL;
    }
    b->fd = -1;
    pthread_mutex_init(&b->lock, NULL);
    {
        pthread_condattr_t ca;

        /* Timed waits on the monotonic clock (deadline_in). */
        pthread_condattr_init(&ca);
        pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
        pthread_cond_init(&b->cond, &ca);
        pthread_condattr_destroy(&ca);
    }
    pthread_mutex_init(&b->rlock, NULL);
    pthread_cond_init(&b->rwork, NULL);
    pthread_cond_init(&b->rdone, NULL);
    b->h = h;
    b->c = c;
    b->route = route;
    b->start = now();
    b->in = (struct ph_pipeline_in){.job = job_of(route),
                                    .limits = &svc->cfg.limits,
                                    .cache = svc->cache,
                                    .stream_above = PH_STREAM_ABOVE};
    b->max_line = svc->cfg.max_body_bytes;
    b->max_lines = svc->cfg.max_batch_lines;
    snprintf(b->method, sizeof(b->method), "%s", method);
    snprintf(b->path, sizeof(b->path), "%s", url);
    if (encoding_parse_accept(accept_encoding).gzip) {
        /* An answer of a line a request compresses well, and fast at
         * level 1 (http.c's GZIP_LEVEL too). */
        b->gz = encoding_gzip_new(1);
        b->gzip = true;
        b->gz_held = encoding_gzip_held_bytes(1);
        if (b->gz != NULL)
            metrics_pending(svc->metrics, (long long)b->gz_held);
        else
            b->gz_held = 0;
    }
    b->lines = lines_new(b->max_line);
    b->incap = b->workcap = 65536;
    b->inbox = malloc(b->incap);
    b->work = malloc(b->workcap);
    b->fd = fcntl(info->connect_fd, F_DUPFD_CLOEXEC, 0);
    if (b->lines == NULL || b->inbox == NULL || b->work == NULL || b->fd < 0 ||
        (b->gzip && b->gz == NULL) || !make_head(b, svc, c, version)) {
        batch_destroy(b);
        service_refuse(rep, PH_E_NOMEM, "out of memory");
        return NULL;
    }
    pthread_mutex_lock(&h->lock);
    closed = h->batches_closed;
    full = h->nbatches >= svc->cfg.max_batches;
    if (!closed && !full) {
        b->next = h->batches;
        if (h->batches != NULL)
            h->batches->prev = b;
        h->batches = b;
        h->nbatches++;
    }
    pthread_mutex_unlock(&h->lock);
    if (closed || full) {
        char detail[160];

        batch_destroy(b);
        if (closed) {
            service_refuse(rep, PH_E_DRAINING,
                           "the server is stopping: send the batch again "
                           "elsewhere");
            return NULL;
        }
        snprintf(detail, sizeof(detail),
                 "%zu NDJSON batches are running (--max-batches): retry "
                 "later",
                 svc->cfg.max_batches);
        service_refuse(rep, PH_E_OVERLOADED, detail);
        service_add_header(rep, "Retry-After", "1");
        metrics_shed(svc->metrics, PH_SHED_QUEUE);
        return NULL;
    }
    if (pthread_create(&b->thread, NULL, batch_main, b) != 0) {
        batch_unlink(h, b);
        batch_destroy(b);
        service_refuse(rep, PH_E_NOMEM, "no thread for the batch");
        return NULL;
    }
    metrics_batch(svc->metrics, route, 1);
    return b;
}

bool batch_piece(struct batch *b, const char *data, size_t n)
{
    pthread_mutex_lock(&b->lock);
    if (b->done || b->stopped) {
        pthread_mutex_unlock(&b->lock);
        return false;
    }
    if (b->inlen + n > b->incap) {
        /* Bounded: past BATCH_INBOX the connection is suspended, and
         * libmicrohttpd hands on at most its read buffer meanwhile. */
        size_t cap = b->incap * 2 > b->inlen + n ? b->incap * 2 : b->inlen + n;
        char *nb = realloc(b->inbox, cap);

        if (nb == NULL) {
            b->stopped = true;
            pthread_cond_signal(&b->cond);
            pthread_mutex_unlock(&b->lock);
            return false;
        }
        b->inbox = nb;
        b->incap = cap;
    }
    memcpy(b->inbox + b->inlen, data, n);
    b->inlen += n;
    if (b->inlen >= BATCH_INBOX && !b->suspended) {
        b->suspended = true;
        MHD_suspend_connection(b->c);
    }
    pthread_cond_signal(&b->cond);
    pthread_mutex_unlock(&b->lock);
    return true;
}

bool batch_end(struct batch *b)
{
    bool over;

    pthread_mutex_lock(&b->lock);
    over = b->done || b->stopped;
    if (!over) {
        b->ended = true;
        if (!b->suspended) {
            b->suspended = true;
            MHD_suspend_connection(b->c);
        }
        pthread_cond_signal(&b->cond);
    }
    pthread_mutex_unlock(&b->lock);
    return over;
}

void batch_cut(struct batch *b, const char *why)
{
    pthread_mutex_lock(&b->lock);
    if (!b->done && !b->stopped) {
        b->cut_why = why;
        b->stopped = true;
        pthread_cond_signal(&b->cond);
    }
    pthread_mutex_unlock(&b->lock);
}

bool batch_left_body(const struct batch *b)
{
    return b->left_body;
}

void batch_free(struct batch *b)
{
    struct ph_http *h;

    if (b == NULL)
        return;
    h = b->h;
    pthread_mutex_lock(&b->lock);
    b->stopped = true;
    pthread_cond_signal(&b->cond);
    pthread_mutex_unlock(&b->lock);
    pthread_join(b->thread, NULL);
    batch_unlink(h, b);
    metrics_batch(h->svc->metrics, b->route, -1);
    batch_destroy(b);
}

void batch_stop_all(struct ph_http *h)
{
    struct MHD_Connection **resume = NULL;
    size_t n = 0;

    pthread_mutex_lock(&h->lock);
    h->batches_closed = true;
    if (h->nbatches > 0)
        resume = calloc(h->nbatches, sizeof(*resume));
    for (struct batch *b = h->batches; b != NULL; b = b->next) {
        pthread_mutex_lock(&b->lock);
        b->stopped = true;
        /* A suspended connection cannot complete, so b outlives this. */
        if (take_suspended(b) && resume != NULL)
            resume[n++] = b->c;
        pthread_cond_signal(&b->cond);
        pthread_mutex_unlock(&b->lock);
    }
    pthread_mutex_unlock(&h->lock);
    /* After the lock: libmicrohttpd's close notices take it. */
    for (size_t i = 0; i < n; i++)
        MHD_resume_connection(resume[i]);
    free(resume);
}

/*
 * test_overload: the daemon under more than it can take, and what it must
 * do then: answer what it cannot serve with a 503 "overloaded" problem at
 * once, bound the memory it holds for clients, keep its probes answered,
 * and recover as soon as the pressure stops.
 *
 * - Connections (A).  Our acceptor, not libmicrohttpd (whose refusal at its
 *   own limit deadlocks a worker of 0.9.75 for good), turns away a
 *   connection past --connection-limit or --per-ip-connection-limit: it
 *   reads "HTTP/1.1 503 Service Unavailable", the overloaded problem with
 *   Retry-After: 1 and Connection: close, and then an end of file, not a
 *   reset, even when it had sent a request.  The connections under the
 *   limit are served; once the burst is closed the daemon's descriptors
 *   return, it answers every request again, and SIGTERM exits 0.
 * - Memory (B).  Answers computed but not taken by their clients count
 *   against --max-pending-bytes; while they are over it, new POSTs of the
 *   computing routes are 503 and the probes still answered; VmRSS stays
 *   under the bound below; a client that takes less than --min-send-rate
 *   bytes a second is cut (and logged), unless the rate is 0.
 * - CPU (C).  The computing routes run in a pool of --workers behind a
 *   queue of --queue-limit; past it a request is 503 at once; GET /livez
 *   on the main port and on --admin-port is answered under a flood, and
 *   the admin port serves the probes and /metrics alone, without a token.
 * - libmicrohttpd's own answers (D), which potholed never sees the bytes
 *   of, still reach the access log and potholed_requests_total.
 *
 * Every wait is bounded and scales with hx_slow(); what is asserted is
 * behaviour, not speed: the tests must pass with both CPUs busy.
 */
#include <criterion/criterion.h>
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "harness.h"

#define HOST        "Host: 127.0.0.1\r\n"
#define GET_LIVEZ   "GET /livez HTTP/1.1\r\n" HOST "\r\n"
#define GET_METRICS "GET /metrics HTTP/1.1\r\n" HOST "\r\n"
#define STATUS_503  "HTTP/1.1 503 Service Unavailable\r\n"
#define MIB         (1024.0 * 1024.0)

/* The costly compute request of C: a 50-DOF chain over a zig-zag profile
 * of 20 000 points, cost estimate 50 x (1 + 1 + 40 000) = 2e6 of the
 * default --max-work 5e6; measured at 0.22 s of CPU (its decomposition
 * cached), a 160 kB body and a 78 kB answer. */
#define COSTLY_DOFS    50
#define COSTLY_SAMPLES 20000

/* The bound of B and E: 32 MiB of --max-pending-bytes. */
#define PENDING_MAX 33554432

/* ---- small helpers -------------------------------------------------------
 */

/* The paper's quarter car over the 1 cm, 1.2 m cosine at 20 m/s. */
static char *quarter_car_request(void)
{
    return hx_dump_free(
        hx_request(hx_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20));
}

/* The daemon's descriptors once they have settled after a warm-up: the
 * least of a few samples (a connection just answered may not be closed
 * yet). */
static long settled_fds(const struct hx_daemon *d)
{
    long least = hx_fd_count(d->pid);

    for (int i = 0; i < 10; i++) {
        long n;

        hx_sleep_ms(50);
        n = hx_fd_count(d->pid);
        if (n >= 0 && n < least)
            least = n;
    }
    cr_assert_gt(least, 0, "no /proc/%d/fd", (int)d->pid);
    return least;
}

/* Waits up to timeout_s for the daemon to hold at most most descriptors;
 * returns the last count. */
static long wait_fds_at_most(const struct hx_daemon *d, long most,
                             double timeout_s)
{
    double until = hx_now() + timeout_s;
    long n;

    while ((n = hx_fd_count(d->pid)) > most && hx_now() < until)
        hx_sleep_ms(50);
    return n;
}

/* A raw socket from src, asserting. */
static int connect_from(const struct hx_daemon *d, const char *src)
{
    int fd = hx_connect_from(d->port, src);

    cr_assert_geq(fd, 0, "connect from %s: %s", src, strerror(errno));
    return fd;
}

/*
 * fd, connected past a connection limit, must read the overloaded 503 that
 * names flag, with Connection: close, and then an end of file (not a reset)
 * within a few seconds.
 */
static void assert_turned_away(int fd, const char *flag, const char *what,
                               size_t i)
{
    enum hx_end end;
    size_t len;
    char *raw = hx_raw_read_end(fd, 5.0 * hx_slow(), 0, &len, &end), why[512];
    struct hx_resp r;

    cr_assert_gt(len, 0, "%s %zu: nothing read (%s), expected the 503", what, i,
                 hx_end_name(end));
    cr_assert_eq(end, HX_END_EOF,
                 "%s %zu: %s after %zu bytes, expected the 503 and an end of "
                 "file:\n%.600s",
                 what, i, hx_end_name(end), len, raw);
    cr_assert(strncmp(raw, STATUS_503, strlen(STATUS_503)) == 0,
              "%s %zu read no 503 status line:\n%.600s", what, i, raw);
    cr_assert_gt(hx_parse_response(raw, len, true, &r), 0,
                 "%s %zu: not one whole answer:\n%.600s", what, i, raw);
    cr_assert(hx_is_overloaded(&r, flag, why, sizeof(why)), "%s %zu: %s", what,
              i, why);
    cr_assert(hx_header(&r, "Connection") != NULL &&
                  strcmp(hx_header(&r, "Connection"), "close") == 0,
              "%s %zu: no Connection: close", what, i);
    /* No request was read: the answer is the connection's, not a route's,
     * so it is not one for the contract log. */
    cr_assert_eq(hx_count_responses(raw, len), 1, "%s %zu: %zu answers", what,
                 i, hx_count_responses(raw, len));
    hx_resp_free(&r);
    free(raw);
}

/* Nothing has arrived on fd, and it is still open. */
static void assert_silent(int fd, const char *what, size_t i)
{
    struct pollfd p = {.fd = fd, .events = POLLIN};
    char peek[256] = "";

    if (poll(&p, 1, 0) == 1)
        (void)!recv(fd, peek, sizeof(peek) - 1, MSG_PEEK | MSG_DONTWAIT);
    cr_assert_eq(p.revents, 0,
                 "%s %zu was answered or closed unprompted:\n%.255s", what, i,
                 peek);
}

/* One GET /livez on fd, answered 200 with the connection kept. */
static void assert_served(int fd, const char *what, size_t i)
{
    enum hx_end end;
    size_t len;
    char *raw;
    struct hx_resp r;

    hx_send_str(fd, GET_LIVEZ);
    raw = hx_raw_read_end(fd, HX_HTTP_TIMEOUT_S, 1, &len, &end);
    cr_assert_eq(end, HX_END_DONE, "%s %zu: %s, not served:\n%.600s", what, i,
                 hx_end_name(end), raw);
    cr_assert_gt(hx_parse_response(raw, len, false, &r), 0);
    cr_assert_eq(r.status, 200, "%s %zu: %.600s", what, i, raw);
    hx_resp_free(&r);
    free(raw);
}

/* GET /metrics on an open connection fd (a new one could be turned away
 * while the limit is held); returns the text (new). */
static char *metrics_on(int fd)
{
    struct hx_stream s;
    struct hx_resp r;
    char *text;

    hx_send_str(fd, GET_METRICS);
    hx_stream_init(&s, fd);
    hx_stream_read(&s, SIZE_MAX, HX_HTTP_TIMEOUT_S);
    cr_assert(hx_stream_response(&s, &r), "GET /metrics unanswered (%s)",
              hx_end_name(s.end));
    cr_assert_eq(r.status, 200);
    text = strdup(r.body);
    cr_assert_not_null(text);
    hx_resp_free(&r);
    hx_stream_free(&s);
    return text;
}

/* A sample of the daemon's /metrics that must be there. */
static double metric(const struct hx_daemon *d, const char *sample)
{
    return hx_scrape(d, sample);
}

/* Waits up to timeout_s for potholed_pending_bytes to be 0; returns the
 * last value. */
static double wait_pending_zero(const struct hx_daemon *d, double timeout_s)
{
    double until = hx_now() + timeout_s, v;

    while ((v = metric(d, "potholed_pending_bytes")) > 0 && hx_now() < until)
        hx_sleep_ms(100);
    return v;
}

/* POST body to /coefficients asking for CSV, from src, read in full. */
static bool post_csv(const struct hx_daemon *d, const char *src,
                     const char *body, struct hx_resp *r)
{
    struct hx_req rq = {.method = "POST",
                        .path = "/coefficients",
                        .headers = HX_FLAGS("Content-Type: application/json",
                                            "Accept: text/csv"),
                        .body = body,
                        .len = strlen(body)};

    return hx_http_unlogged(NULL, d->port, src, &rq, r);
}

/* The raw bytes of a POST of body to path (new), asking for CSV when
 * csv. */
static char *raw_post_to(const char *path, const char *body, bool csv,
                         size_t *len)
{
    size_t blen = strlen(body), cap = blen + 512;
    char *req = malloc(cap);
    int n;

    cr_assert_not_null(req);
    n = snprintf(req, cap,
                 "POST %s HTTP/1.1\r\n" HOST
                 "Content-Type: application/json\r\n%sContent-Length: "
                 "%zu\r\n\r\n%s",
                 path, csv ? "Accept: text/csv\r\n" : "", blen, body);
    cr_assert(n > 0 && (size_t)n < cap);
    *len = (size_t)n;
    return req;
}

static char *raw_post(const char *body, bool csv, size_t *len)
{
    return raw_post_to("/coefficients", body, csv, len);
}

/* The first line of a text, for messages. */
static int first_line(const char *s)
{
    const char *e = strpbrk(s, "\r\n");

    return e != NULL ? (int)(e - s) : (int)strlen(s);
}

/* The reference CSV answer of the costly request, read in full from src;
 * streamed: chunked, without Content-Length. */
static void reference_csv(const struct hx_daemon *d, const char *src,
                          const char *body, struct hx_resp *ref)
{
    cr_assert(post_csv(d, src, body, ref), "the costly CSV: %s", ref->error);
    cr_assert_eq(ref->status, 200, "%.300s", ref->body);
    cr_assert_str_eq(ref->content_type,
                     "text/csv; charset=utf-8; header=present");
    cr_assert_null(hx_header(ref, "Content-Length"),
                   "a large answer is streamed, not sized: Content-Length %s",
                   hx_header(ref, "Content-Length"));
    cr_assert(hx_header(ref, "Transfer-Encoding") != NULL &&
                  strcmp(hx_header(ref, "Transfer-Encoding"), "chunked") == 0,
              "a large answer is streamed chunked, not with Transfer-Encoding "
              "%s",
              hx_header(ref, "Transfer-Encoding"));
    cr_assert(strncmp(ref->body, "sweep,b_over_v [s],speed [m/s],", 31) == 0,
              "%.*s", first_line(ref->body), ref->body);
    cr_log_info("the costly CSV answer: %zu bytes", ref->len);
}

/* A CSV answer equal to the reference, byte for byte. */
static void assert_same_csv(const struct hx_resp *r, const struct hx_resp *ref,
                            const char *what)
{
    cr_assert_eq(r->status, 200, "%s: %ld %.300s", what, r->status, r->body);
    cr_assert_eq(r->len, ref->len, "%s: %zu bytes, the reference %zu", what,
                 r->len, ref->len);
    cr_assert(memcmp(r->body, ref->body, ref->len) == 0,
              "%s: the answer differs from the reference (first lines \"%.*s\" "
              "and \"%.*s\")",
              what, first_line(r->body), r->body, first_line(ref->body),
              ref->body);
}

/* ---- A: connection limits --------------------------------------------- */

/*
 * --connection-limit 32, 64 connections from 127.0.0.2 held open: the first
 * 32 are kept and served when they ask, the next 32 read the 503 and an end
 * of file (half of them had sent a request first).  Once all are closed the
 * descriptors return, 32 new connections are served again and a 33rd is
 * turned away, and SIGTERM exits 0.
 */
Test(overload, connections_past_the_limit_read_a_503_then_eof,
     .fini = hx_cleanup, .timeout = 90)
{
    enum { LIMIT = 32, OPEN = 64 };
    struct hx_daemon d;
    struct hx_resp r;
    int fd[OPEN + 1];
    long fds0, fds;
    char *text;

    hx_start(&d, HX_FLAGS("--connection-limit", "32", "--drain-seconds", "5"));
    hx_get(&d, "/livez", &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    fds0 = settled_fds(&d);

    /* In order: the kernel's listen queue keeps it, so connection i is
     * the daemon's (i + 1)th. */
    for (size_t i = 0; i < OPEN; i++) {
        fd[i] = connect_from(&d, "127.0.0.2");
        if (i >= LIMIT && i % 2 == 1)
            hx_send_str(fd[i], GET_LIVEZ);
    }
    for (size_t i = LIMIT; i < OPEN; i++)
        assert_turned_away(fd[i], "--connection-limit", "connection", i + 1);
    /* By now the held ones would have had any unprompted answer. */
    for (size_t i = 0; i < LIMIT; i++)
        assert_silent(fd[i], "connection", i + 1);
    for (size_t i = 0; i < LIMIT; i++)
        assert_served(fd[i], "connection", i + 1);
    text = metrics_on(fd[0]);
    cr_assert_eq(hx_metric(text, "potholed_shed_total{reason=\"connections\"}"),
                 OPEN - LIMIT, "%.3000s", text);
    free(text);
    /* The connections held stay served. */
    assert_served(fd[LIMIT - 1], "connection", (size_t)LIMIT);

    for (size_t i = 0; i < OPEN; i++)
        close(fd[i]);
    fds = wait_fds_at_most(&d, fds0 + 2, 10.0 * hx_slow());
    cr_assert_leq(fds, fds0 + 2,
                  "the daemon holds %ld descriptors, %ld before the burst", fds,
                  fds0);
    hx_get(&d, "/livez", &r);
    cr_assert_eq(r.status, 200, "after the burst: %ld %s", r.status, r.error);
    hx_resp_free(&r);
    /* That connection closed too, so that the next 32 have the limit to
     * themselves (a descriptor or two of the daemon's own may have come
     * since the start: not waited for beyond 2 s). */
    wait_fds_at_most(&d, fds0, 2.0 * hx_slow());
    /* The limit is whole again: 32 served, the 33rd turned away. */
    for (size_t i = 0; i <= LIMIT; i++)
        fd[i] = connect_from(&d, "127.0.0.3");
    assert_turned_away(fd[LIMIT], "--connection-limit", "connection again",
                       LIMIT + 1);
    for (size_t i = 0; i < LIMIT; i++)
        assert_served(fd[i], "connection again", i + 1);
    for (size_t i = 0; i <= LIMIT; i++)
        close(fd[i]);
    hx_stop(&d, (5.0 + 5.0) * hx_slow());
}

/* What one connection of a burst received. */
struct burst_conn {
    int fd;
    char buf[2048];
    size_t len;
    enum hx_end end; /* HX_END_TIMEOUT while open */
};

/* Reads what has arrived on every open connection of the burst. */
static void burst_poll(struct burst_conn *c, size_t n, struct pollfd *p,
                       int timeout_ms)
{
    for (size_t i = 0; i < n; i++)
        p[i] = (struct pollfd){.fd = c[i].end == HX_END_TIMEOUT ? c[i].fd : -1,
                               .events = POLLIN};
    if (poll(p, n, timeout_ms) <= 0)
        return;
    for (size_t i = 0; i < n; i++) {
        ssize_t got;

        if (p[i].fd < 0 || p[i].revents == 0)
            continue;
        got = recv(c[i].fd, c[i].buf + c[i].len,
                   sizeof(c[i].buf) - 1 - c[i].len, MSG_DONTWAIT);
        if (got > 0) {
            c[i].len += (size_t)got;
            c[i].buf[c[i].len] = '\0';
            if (c[i].len + 1 == sizeof(c[i].buf))
                c[i].end = HX_END_DONE; /* more than any 503: judged below */
        } else if (got == 0) {
            c[i].end = HX_END_EOF;
        } else if (errno != EAGAIN && errno != EINTR) {
            c[i].end = HX_END_RESET;
        }
    }
}

/*
 * The default limits (1024 connections, 64 from one address) against 2035
 * connections, 55 from each of 127.0.0.2 to 127.0.0.38, opened together and
 * held about a second: each is either kept unanswered or reads the 503 and
 * an end of file, and no more than 1024 are kept.  Once they are closed, the
 * daemon's descriptors return to within 64 of what it held before, 20
 * rounds of GET /livez and POST /coefficients are all answered right, and
 * SIGTERM exits 0.  On libmicrohttpd's own limit a worker would deadlock.
 */
Test(overload, a_burst_of_2000_connections_leaves_the_daemon_whole,
     .fini = hx_cleanup, .timeout = 150)
{
    enum { ADDRS = 37, EACH = 55, N = ADDRS * EACH, LIMIT = 1024 };
    static struct burst_conn c[N];
    static struct pollfd p[N];
    struct hx_daemon d;
    struct hx_expect ex;
    struct hx_resp r;
    char *qc = quarter_car_request(), why[512];
    size_t connected = 0, kept = 0, shed = 0;
    long fds0, fds, nofile = hx_raise_nofile();
    double until;

    cr_assert_geq(nofile, N + 512, "RLIMIT_NOFILE is %ld", nofile);
    hx_expect_compute(qc, &ex);
    /* The defaults but two: a listen queue that holds the whole burst, so
     * that no handshake waits on the kernel's SYN retries (the client's
     * connect completes, the server's side waits for a retransmitted
     * ACK: seconds the daemon cannot see); and --timeout, which on a busy
     * machine could reap the first connections held before the burst is
     * all in. */
    hx_start(&d, HX_FLAGS("--drain-seconds", "5", "--timeout", "600",
                          "--listen-backlog", "4096"));
    hx_get(&d, "/livez", &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    hx_post_json(&d, "/coefficients", qc, &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    hx_resp_free(&r);
    fds0 = settled_fds(&d);

    for (size_t i = 0; i < N; i++) {
        char src[16];

        snprintf(src, sizeof(src), "127.0.0.%zu", 2 + i / EACH);
        c[i].fd = hx_connect_async(d.port, src);
        c[i].len = 0;
        c[i].end = HX_END_TIMEOUT;
        cr_assert_geq(c[i].fd, 0, "connection %zu from %s: %s", i, src,
                      strerror(errno));
    }
    /* Every connect completes: the acceptor keeps the listen queue
     * moving (a wedged daemon leaves the rest in SYN-SENT). */
    until = hx_now() + 30.0 * hx_slow();
    while (connected < N && hx_now() < until) {
        connected = 0;
        for (size_t i = 0; i < N; i++) {
            p[i] = (struct pollfd){.fd = c[i].fd, .events = POLLOUT};
        }
        poll(p, N, 100);
        for (size_t i = 0; i < N; i++) {
            int e = (p[i].revents & (POLLOUT | POLLERR | POLLHUP))
                        ? hx_connect_result(c[i].fd)
                        : EINPROGRESS;

            cr_assert(e == 0 || e == EINPROGRESS, "connection %zu: %s", i,
                      strerror(e));
            connected += e == 0;
        }
        if (connected < N)
            hx_sleep_ms(20); /* the rest wait on the kernel's SYN retries */
    }
    cr_assert_eq(connected, N, "%zu of %d connections completed in %.0f s",
                 connected, N, 30.0 * hx_slow());
    /* Held, reading what comes, until every connection past the limit has
     * its answer (bounded: a busy machine only makes it slower), and then
     * a second more for any other. */
    until = hx_now() + 60.0 * hx_slow();
    for (;;) {
        size_t answered = 0;

        burst_poll(c, N, p, 50);
        for (size_t i = 0; i < N; i++)
            answered += c[i].len > 0 || c[i].end != HX_END_TIMEOUT;
        if (answered >= (size_t)(N - LIMIT) || hx_now() >= until)
            break;
    }
    until = hx_now() + 1.0 * hx_slow();
    while (hx_now() < until)
        burst_poll(c, N, p, 50);
    for (size_t i = 0; i < N; i++) {
        bool complete;

        if (c[i].len == 0 && c[i].end == HX_END_TIMEOUT) {
            kept++;
            continue;
        }
        /* A 503 half in: its end comes within a few seconds. */
        for (double t = hx_now() + 5.0 * hx_slow();
             c[i].end == HX_END_TIMEOUT && hx_now() < t;)
            burst_poll(&c[i], 1, &p[i], 50);
        cr_assert_gt(c[i].len, 0,
                     "connection %zu (from 127.0.0.%zu) was closed unanswered "
                     "(%s)",
                     i, 2 + i / EACH, hx_end_name(c[i].end));
        cr_assert_eq(c[i].end, HX_END_EOF,
                     "connection %zu: %s after its answer:\n%.600s", i,
                     hx_end_name(c[i].end), c[i].buf);
        cr_assert(strncmp(c[i].buf, STATUS_503, strlen(STATUS_503)) == 0,
                  "connection %zu read another answer:\n%.600s", i, c[i].buf);
        complete = hx_parse_response(c[i].buf, c[i].len, true, &r) > 0;
        cr_assert(complete, "connection %zu: %.600s", i, c[i].buf);
        cr_assert(hx_is_overloaded(&r, "--connection-limit", why, sizeof(why)),
                  "connection %zu: %s", i, why);
        hx_resp_free(&r);
        shed++;
    }
    cr_log_info("burst of %d: %zu kept, %zu turned away with the 503", N, kept,
                shed);
    cr_assert_leq(kept, LIMIT, "%zu connections kept past the limit of %d",
                  kept, LIMIT);
    cr_assert_eq(kept + shed, N);
    for (size_t i = 0; i < N; i++)
        close(c[i].fd);

    fds = wait_fds_at_most(&d, fds0 + 64, 30.0 * hx_slow());
    cr_assert_leq(fds, fds0 + 64,
                  "the daemon holds %ld descriptors, %ld before the burst", fds,
                  fds0);
    for (int k = 0; k < 20; k++) {
        hx_get(&d, "/livez", &r);
        cr_assert_eq(r.status, 200, "round %d after the burst: %ld %.300s", k,
                     r.status, r.body);
        hx_resp_free(&r);
        hx_post_json(&d, "/coefficients", qc, &r);
        cr_assert_eq(r.status, 200, "round %d after the burst: %ld %.300s", k,
                     r.status, r.body);
        cr_assert(hx_expect_check(&ex, r.json, 1e-12, why, sizeof(why)),
                  "round %d: %s", k, why);
        hx_resp_free(&r);
    }
    cr_assert_geq(metric(&d, "potholed_shed_total{reason=\"connections\"}"),
                  (double)shed);
    hx_stop(&d, (5.0 + 5.0) * hx_slow());
    hx_expect_free(&ex);
    free(qc);
}

/*
 * --per-ip-connection-limit 4: of 6 connections from 127.0.0.3 the 5th and
 * 6th (which sent a request first) read the 503 naming the flag, the first
 * four are served, and so is a connection from 127.0.0.4 meanwhile.
 */
Test(overload, one_address_past_its_limit_reads_a_503, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    int fd[6], other;
    char *text;

    hx_start(
        &d, HX_FLAGS("--per-ip-connection-limit", "4", "--drain-seconds", "5"));
    for (size_t i = 0; i < 6; i++) {
        fd[i] = connect_from(&d, "127.0.0.3");
        if (i == 5)
            hx_send_str(fd[i], GET_LIVEZ);
    }
    assert_turned_away(fd[4], "--per-ip-connection-limit", "connection", 5);
    assert_turned_away(fd[5], "--per-ip-connection-limit", "connection", 6);
    for (size_t i = 0; i < 4; i++)
        assert_silent(fd[i], "connection", i + 1);
    other = connect_from(&d, "127.0.0.4");
    assert_served(other, "the connection from 127.0.0.4", 1);
    for (size_t i = 0; i < 4; i++)
        assert_served(fd[i], "connection", i + 1);
    text = metrics_on(other);
    cr_assert_eq(hx_metric(text, "potholed_shed_total{reason=\"connections\"}"),
                 2, "%.3000s", text);
    free(text);
    for (size_t i = 0; i < 6; i++)
        close(fd[i]);
    close(other);
    hx_stop(&d, (5.0 + 5.0) * hx_slow());
}

/* ---- B: memory held for clients that do not read ------------------------ */

#define NON_READERS 16

/*
 * 16 clients (127.0.0.2 to .17) ask for the 23 MB CSV and never read, with
 * --max-pending-bytes 32 MiB.  VmRSS must stay under
 *
 *     baseline + 32 MiB (--max-pending-bytes) + 64 MiB (--cache-bytes,
 *     the default, read back from /metrics) + 64 MiB of slack
 *
 * where the baseline is the idle daemon's, measured at start, and the
 * slack is for what the bound does not count: the working memory of the
 * computations in flight (2 workers, about 10 MB each for this request),
 * the connections' memory pools and malloc's arenas.  16 answers of 23 MB
 * held whole would be 370 MB.  Meanwhile GET /livez from 127.0.0.30 is
 * answered and, once they hold half the bound, new costly POSTs are the
 * whole CSV or the overloaded 503 naming --max-pending-bytes, and one at
 * least is the 503.  The non-readers
 * are cut (--min-send-rate); once the pending bytes are back to 0 a
 * reading client gets the whole CSV, the same as at the start.
 */
Test(overload, answers_held_for_non_readers_stay_within_the_bound,
     .fini = hx_cleanup, .timeout = 240)
{
    struct hx_daemon d;
    struct hx_resp ref, r;
    struct hx_rss_watch *watch;
    char *body = hx_costly_csv_request(), *req, why[512];
    size_t reqlen, refused = 0, served = 0, cut = 0;
    int fd[NON_READERS];
    long baseline, bound, max_rss, samples;
    double cache_max, pending = 0, most_pending = 0, until, next_probe = 0;
    bool over = false;

    hx_start(&d, HX_FLAGS("--max-pending-bytes", "33554432", "--drain-seconds",
                          "5"));
    hx_get(&d, "/livez", &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    hx_sleep_ms(200);
    baseline = hx_rss_kib(d.pid);
    cr_assert_gt(baseline, 0);
    reference_csv(&d, "127.0.0.29", body, &ref);
    cr_assert_eq(wait_pending_zero(&d, 10.0 * hx_slow()), 0,
                 "bytes pending after the answer was read in full");
    cache_max = metric(&d, "potholed_cache_max_bytes");
    bound = baseline + (long)((PENDING_MAX + cache_max + 64.0 * MIB) / 1024);
    cr_log_info("baseline VmRSS %ld KiB; bound %ld KiB", baseline, bound);

    watch = hx_rss_watch_start(d.pid, 100);
    req = raw_post(body, true, &reqlen);
    for (size_t i = 0; i < NON_READERS; i++) {
        char src[16];

        snprintf(src, sizeof(src), "127.0.0.%zu", 2 + i);
        fd[i] = hx_connect_rcvbuf(d.port, src, 65536);
        cr_assert_geq(fd[i], 0, "connect from %s: %s", src, strerror(errno));
        hx_send(fd[i], req, reqlen);
    }
    /* The sit: once the non-readers hold half the bound, costly POSTs
     * until one is refused (16 answers of 10 MB and more cannot all be
     * held in 32 MiB). */
    until = hx_now() + 60.0 * hx_slow();
    while (refused == 0 && served < 8 && hx_now() < until) {
        pending = metric(&d, "potholed_pending_bytes");
        most_pending = fmax(most_pending, pending);
        if (hx_now() >= next_probe) {
            cr_assert(hx_http_from(
                          NULL, d.port, "127.0.0.30",
                          &(struct hx_req){.method = "GET", .path = "/livez"},
                          &r),
                      "GET /livez while the non-readers sit: %s", r.error);
            cr_assert_eq(r.status, 200, "GET /livez: %ld", r.status);
            hx_resp_free(&r);
            next_probe = hx_now() + 1.0;
        }
        /* Half the bound held: at least one answer sits for a
         * non-reader, the rest can push the total over it. */
        if (pending < PENDING_MAX / 2) {
            hx_sleep_ms(100);
            continue;
        }
        over = true;
        cr_assert(post_csv(&d, "127.0.0.31", body, &r), "%s", r.error);
        if (r.status == 200) {
            assert_same_csv(&r, &ref, "a costly POST while they sit");
            served++;
        } else {
            cr_assert(
                hx_is_overloaded(&r, "--max-pending-bytes", why, sizeof(why)),
                "a costly POST while %.0f bytes are pending: %s", pending, why);
            hx_contract_log("POST", "/coefficients", &r);
            refused++;
        }
        hx_resp_free(&r);
    }
    cr_assert(over, "the pending bytes never reached 16 MiB (at most %.0f)",
              most_pending);
    cr_assert_gt(refused, 0,
                 "no costly POST was refused while the bytes were pending");
    /* The non-readers are cut for their rate: nothing is held for them. */
    pending = wait_pending_zero(&d, 60.0 * hx_slow());
    max_rss = hx_rss_watch_stop(watch, &samples);
    cr_log_info("pending at most %.0f bytes; VmRSS at most %ld KiB in %ld "
                "samples (bound %ld KiB)",
                most_pending, max_rss, samples, bound);
    cr_assert_eq(pending, 0, "%.0f bytes still pending after 60 s", pending);
#ifndef __SANITIZE_ADDRESS__
    /* (Built with AddressSanitizer, the resident memory is its quarantine
     * and shadow's; `make test` checks the bound.) */
    cr_assert_leq(max_rss, bound,
                  "VmRSS reached %ld KiB: over baseline %ld + 32 MiB + cache "
                  "%.0f + 64 MiB = %ld KiB",
                  max_rss, baseline, cache_max, bound);
#endif
    cr_assert_gt(metric(&d, "potholed_shed_total{reason=\"memory\"}"), 0);

    /* What each non-reader got: a 200 cut short, or the 503. */
    for (size_t i = 0; i < NON_READERS; i++) {
        struct hx_stream s;

        hx_stream_init(&s, fd[i]);
        hx_stream_read(&s, SIZE_MAX, 30.0 * hx_slow());
        cr_assert(s.status == 200 || s.status == 503,
                  "non-reader %zu: status %d (%s)", i, s.status,
                  hx_end_name(s.end));
        if (s.status == 200) {
            cr_assert(!s.complete && s.len < ref.len,
                      "non-reader %zu got its whole answer (%zu bytes): it "
                      "was not cut",
                      i, s.len);
            cr_assert(s.end == HX_END_EOF || s.end == HX_END_RESET,
                      "non-reader %zu: %s after %zu bytes", i,
                      hx_end_name(s.end), s.len);
            cut++;
        } else {
            cr_assert(hx_stream_response(&s, &r), "non-reader %zu", i);
            cr_assert(
                hx_is_overloaded(&r, "--max-pending-bytes", why, sizeof(why)),
                "non-reader %zu: %s", i, why);
            hx_resp_free(&r);
        }
        hx_stream_free(&s);
        close(fd[i]);
    }
    cr_assert_gt(cut, 0, "no non-reader was given an answer to hold");
    cr_log_info("%zu non-readers cut, %zu refused; %zu costly POSTs served "
                "and %zu refused while they sat",
                cut, NON_READERS - cut, served, refused);

    /* Recovered: the whole CSV again. */
    cr_assert(post_csv(&d, "127.0.0.32", body, &r), "%s", r.error);
    assert_same_csv(&r, &ref, "the costly POST afterwards");
    hx_resp_free(&r);
    hx_resp_free(&ref);
    free(req);
    free(body);
    hx_stop(&d, (5.0 + 5.0) * hx_slow());
}

/* The trickle reader: 256 kB every 5 s, from a receive buffer of 64 KiB. */
#define TRICKLE_BYTES  (256 * 1024)
#define TRICKLE_PERIOD 5.0

/* Starts the costly CSV request on a trickle reader's connection. */
static void start_trickle(const struct hx_daemon *d, const char *body,
                          struct hx_stream *s)
{
    size_t len;
    char *req = raw_post(body, true, &len);
    int fd = hx_connect_rcvbuf(d->port, "127.0.0.6", 65536);

    cr_assert_geq(fd, 0, "connect: %s", strerror(errno));
    hx_send(fd, req, len);
    free(req);
    hx_stream_init(s, fd);
}

/* The bytes of the daemon's stderr so far. */
static size_t log_length(const struct hx_daemon *d)
{
    char *log = hx_log(d);
    size_t n = strlen(log);

    free(log);
    return n;
}

/* The first log line past the first `from` bytes that names
 * --min-send-rate (new), else NULL.  Lines before, such as a note at
 * start-up about the flag, are not the cut. */
static char *rate_warning(const struct hx_daemon *d, size_t from)
{
    char *log = hx_log(d), *at, *line = NULL;

    at = strlen(log) > from ? strstr(log + from, "--min-send-rate") : NULL;
    if (at != NULL) {
        char *start = at, *end = strchr(at, '\n');

        while (start > log + from && start[-1] != '\n')
            start--;
        line = strndup(start, end ? (size_t)(end - start) : strlen(start));
    }
    free(log);
    return line;
}

/*
 * A client that takes 256 kB every 5 s, under the default --min-send-rate
 * of 64 KiB/s (320 KiB in 5 s), is cut: the daemon logs a warning naming
 * the flag within 40 s, the client's stream then ends before the answer
 * does, and nothing stays pending.
 */
Test(overload, a_client_that_reads_too_slowly_is_cut, .fini = hx_cleanup,
     .timeout = 150)
{
    struct hx_daemon d;
    struct hx_resp ref;
    struct hx_stream s;
    char *body = hx_costly_csv_request(), *warning = NULL;
    double t0, next;
    size_t rounds = 0, before, from;

    hx_start(&d, HX_FLAGS("--drain-seconds", "5"));
    reference_csv(&d, "127.0.0.29", body, &ref);
    from = log_length(&d);
    start_trickle(&d, body, &s);
    t0 = next = hx_now();
    while (warning == NULL && hx_now() - t0 < 40.0 * hx_slow()) {
        if (hx_now() >= next) {
            hx_stream_read(&s, TRICKLE_BYTES, 4.0);
            rounds++;
            next += TRICKLE_PERIOD;
        }
        hx_sleep_ms(250);
        warning = rate_warning(&d, from);
    }
    cr_assert_not_null(warning,
                       "no --min-send-rate warning %.0f s into a trickle of "
                       "%zu rounds (%zu bytes, %s)",
                       hx_now() - t0, rounds, s.len, hx_end_name(s.end));
    cr_log_info("cut after %.1f s, %zu rounds, %zu bytes: %s", hx_now() - t0,
                rounds, s.len, warning);
    cr_assert(strstr(warning, "\"level\":\"warning\"") != NULL, "%s", warning);
    cr_assert_eq(s.status, 200, "%.300s", s.buf);
    /* Read at full speed now: what the kernel holds, then the end. */
    before = s.len;
    hx_stream_read(&s, SIZE_MAX, 30.0 * hx_slow());
    cr_assert(s.end == HX_END_EOF || s.end == HX_END_RESET,
              "the connection is still open after the warning (%s, %zu bytes "
              "then %zu)",
              hx_end_name(s.end), before, s.len);
    cr_assert(!s.complete && s.len < ref.len,
              "the whole answer came (%zu bytes): the client was not cut",
              s.len);
    cr_assert_eq(wait_pending_zero(&d, 10.0 * hx_slow()), 0,
                 "bytes still pending for the client that was cut");
    close(s.fd);
    hx_stream_free(&s);
    hx_resp_free(&ref);
    free(warning);
    free(body);
    hx_stop(&d, (5.0 + 5.0) * hx_slow());
}

/*
 * With --min-send-rate 0 the same trickle reader is not cut: for 12 s it
 * gets 256 kB each round, nothing is logged, its answer stays pending,
 * and read at full speed afterwards it is the whole CSV.
 */
Test(overload, min_send_rate_0_lets_a_slow_reader_finish, .fini = hx_cleanup,
     .timeout = 150)
{
    struct hx_daemon d;
    struct hx_resp ref, r;
    struct hx_stream s;
    char *body = hx_costly_csv_request(), *warning;
    double t0, next;
    size_t rounds = 0, from;

    hx_start(&d, HX_FLAGS("--min-send-rate", "0", "--drain-seconds", "5"));
    reference_csv(&d, "127.0.0.29", body, &ref);
    from = log_length(&d);
    start_trickle(&d, body, &s);
    t0 = next = hx_now();
    while (hx_now() - t0 < 12.0) {
        if (hx_now() >= next) {
            size_t got = hx_stream_read(&s, TRICKLE_BYTES, 4.0 * hx_slow());

            cr_assert_eq(got, (size_t)TRICKLE_BYTES,
                         "round %zu got %zu bytes (%s)", rounds, got,
                         hx_end_name(s.end));
            rounds++;
            next += TRICKLE_PERIOD;
        }
        hx_sleep_ms(100);
    }
    cr_assert_eq(s.end, HX_END_TIMEOUT, "the trickle was ended: %s",
                 hx_end_name(s.end));
    warning = rate_warning(&d, from);
    cr_assert_null(warning, "logged with --min-send-rate 0: %s", warning);
    cr_assert_gt(metric(&d, "potholed_pending_bytes"), 0,
                 "nothing pending for a client still reading its answer");
    hx_stream_read(&s, SIZE_MAX, 30.0 * hx_slow());
    cr_assert(hx_stream_response(&s, &r),
              "the slow reader's answer did not finish (%s, %zu bytes)",
              hx_end_name(s.end), s.len);
    assert_same_csv(&r, &ref, "the slow reader's answer");
    cr_log_info("%zu slow rounds, then the whole %zu bytes", rounds, r.len);
    hx_resp_free(&r);
    close(s.fd);
    hx_stream_free(&s);
    cr_assert_eq(wait_pending_zero(&d, 10.0 * hx_slow()), 0);
    hx_resp_free(&ref);
    free(body);
    hx_stop(&d, (5.0 + 5.0) * hx_slow());
}

/* ---- C: the compute pool, its queue, and the admin port ----------------- */

/*
 * POSTs body to path twice and returns the second answer's body (new): its
 * vehicle then cached, as in every later answer, which must be the same
 * bytes.  The daemon's CPU time for it is logged.
 */
static char *reference_answer(const struct hx_daemon *d, const char *path,
                              const char *body, size_t *len)
{
    struct hx_req rq = {.method = "POST",
                        .path = path,
                        .headers = HX_FLAGS("Content-Type: application/json"),
                        .body = body,
                        .len = strlen(body)};
    struct hx_resp r;
    double cpu;
    char *ref = NULL;

    for (int k = 0; k < 2; k++) {
        cpu = hx_cpu_seconds(d->pid);
        cr_assert(hx_http_unlogged(NULL, d->port, NULL, &rq, &r), "%s",
                  r.error);
        cpu = hx_cpu_seconds(d->pid) - cpu;
        cr_assert(r.status == 200 || (k == 0 && r.status == 201),
                  "POST %s: %ld %.300s", path, r.status, r.body);
        if (k == 1) {
            ref = malloc(r.len + 1);
            cr_assert_not_null(ref);
            memcpy(ref, r.body, r.len + 1);
            *len = r.len;
            cr_log_info("POST %s: %.2f s of the daemon's CPU, %zu bytes of "
                        "body, %zu of answer",
                        path, cpu, strlen(body), r.len);
        }
        hx_resp_free(&r);
    }
    return ref;
}

static char *reference_costly(const struct hx_daemon *d, const char *body,
                              size_t *len)
{
    return reference_answer(d, "/coefficients", body, len);
}

/* One answer: 0 if the reference's (a 200 of the same bytes), 1 if the
 * overloaded 503 naming flag (NULL: any), else -1 with why. */
static int judge_costly(const struct hx_resp *r, const char *ref,
                        size_t ref_len, const char *flag, char *why,
                        size_t whylen)
{
    if (r->status == 200) {
        if (r->len == ref_len && memcmp(r->body, ref, ref_len) == 0)
            return 0;
        snprintf(why, whylen, "a 200 of %zu bytes unlike the reference's %zu",
                 r->len, ref_len);
        return -1;
    }
    return hx_is_overloaded(r, flag, why, whylen) ? 1 : -1;
}

#define FLOODERS 16
#define FLOOD_S  20.0
#define FLOOD_N  2000 /* requests per flooder, a bound beside the time */

struct flooder {
    pthread_t thread;
    unsigned port;
    char src[16];
    const char *body, *ref;
    size_t ref_len;
    double until;
    size_t ok, refused;
    char failure[600]; /* the first, "" if none */
};

static void *flood(void *arg)
{
    struct flooder *f = arg;
    CURL *curl = curl_easy_init();
    struct hx_req rq = {.method = "POST",
                        .path = "/coefficients",
                        .headers = HX_FLAGS("Content-Type: application/json"),
                        .body = f->body,
                        .len = strlen(f->body)};

    if (curl == NULL) {
        snprintf(f->failure, sizeof(f->failure), "curl_easy_init failed");
        return NULL;
    }
    for (size_t k = 0; k < FLOOD_N && hx_now() < f->until; k++) {
        struct hx_resp r;
        char why[512];
        int v;

        if (!hx_http_unlogged(curl, f->port, f->src, &rq, &r)) {
            snprintf(f->failure, sizeof(f->failure), "request %zu: %s", k,
                     r.error);
            hx_resp_free(&r);
            break;
        }
        v = judge_costly(&r, f->ref, f->ref_len, NULL, why, sizeof(why));
        if (v < 0) {
            snprintf(f->failure, sizeof(f->failure), "request %zu: %s", k, why);
            hx_resp_free(&r);
            break;
        }
        if (v == 0)
            f->ok++;
        else
            f->refused++;
        hx_resp_free(&r);
    }
    curl_easy_cleanup(curl);
    return NULL;
}

/* GET /livez on port from src, on a new connection; its latency. */
static long probe(unsigned port, const char *src, double *latency, char *error,
                  size_t errlen)
{
    struct hx_req rq = {.method = "GET", .path = "/livez"};
    struct hx_resp r;
    double t0 = hx_now();
    long status;

    hx_http_unlogged(NULL, port, src, &rq, &r);
    *latency = hx_now() - t0;
    status = r.status;
    snprintf(error, errlen, "%s", r.error);
    if (status == 200 &&
        (r.json == NULL ||
         json_string_value(json_object_get(r.json, "status")) == NULL ||
         strcmp(json_string_value(json_object_get(r.json, "status")), "ok") !=
             0)) {
        snprintf(error, errlen, "a 200 of %.200s", r.body);
        status = -1;
    }
    hx_resp_free(&r);
    return status;
}

/*
 * 16 keep-alive clients POST the costly request without pause for 20 s
 * while a 17th, from 127.0.0.40, asks GET /livez on the main port and on
 * --admin-port every 0.5 s: every probe is answered 200 in time
 * (HX_HTTP_TIMEOUT_S), and every costly answer is the reference's 200 or
 * the overloaded 503.  On main, where libmicrohttpd's own threads compute,
 * a probe waits behind the computations its thread has queued.
 */
Test(overload, probes_are_answered_under_a_cpu_flood, .fini = hx_cleanup,
     .timeout = 180)
{
    static struct flooder f[FLOODERS];
    struct hx_daemon d;
    char *body = hx_costly_cpu_request(COSTLY_DOFS, COSTLY_SAMPLES), *ref;
    char admin_port[16], error[CURL_ERROR_SIZE + 64];
    unsigned admin = hx_free_port();
    size_t ref_len, probes = 0, ok = 0, refused = 0;
    double worst[2] = {0, 0}, until, next;

    snprintf(admin_port, sizeof(admin_port), "%u", admin);
    hx_start(&d, HX_FLAGS("--admin-port", admin_port, "--drain-seconds", "5"));
    ref = reference_costly(&d, body, &ref_len);
    until = hx_now() + FLOOD_S;
    for (size_t i = 0; i < FLOODERS; i++) {
        f[i] = (struct flooder){.port = d.port,
                                .body = body,
                                .ref = ref,
                                .ref_len = ref_len,
                                .until = until};
        snprintf(f[i].src, sizeof(f[i].src), "127.0.0.%zu", 2 + i);
        cr_assert_eq(pthread_create(&f[i].thread, NULL, flood, &f[i]), 0);
    }
    next = hx_now() + 0.5;
    while (hx_now() < until) {
        for (int k = 0; k < 2; k++) {
            double latency;
            long status = probe(k == 0 ? d.port : admin, "127.0.0.40", &latency,
                                error, sizeof(error));

            cr_assert_eq(status, 200,
                         "GET /livez on the %s port, probe %zu, under the "
                         "flood: %ld after %.2f s %s",
                         k == 0 ? "main" : "admin", probes, status, latency,
                         error);
            worst[k] = fmax(worst[k], latency);
        }
        probes++;
        while (hx_now() < next)
            hx_sleep_ms(10);
        next += 0.5;
    }
    for (size_t i = 0; i < FLOODERS; i++) {
        pthread_join(f[i].thread, NULL);
        cr_assert_str_empty(f[i].failure, "flooder %zu: %s", i, f[i].failure);
        ok += f[i].ok;
        refused += f[i].refused;
    }
    cr_log_info("%zu probes of each port answered, the slowest in %.3f s "
                "(main) and %.3f s (admin); the flood: %zu answered, %zu "
                "refused",
                probes, worst[0], worst[1], ok, refused);
    cr_assert_geq(probes, 5);
    cr_assert_gt(ok, 0, "the flood got no answer");
    free(ref);
    free(body);
    hx_stop(&d, (5.0 + 5.0) * hx_slow());
}

/*
 * --workers 1 --queue-limit 2 and 8 costly requests written together on 8
 * connections: one is computed, two wait, and the rest are the overloaded
 * 503 naming --queue-limit, at once; at least one 503 and three 200s (the
 * reference's body), and nothing else.  A POST /simulate and a POST
 * /vehicles written right behind them go through the same queue: each is
 * its reference answer or the same 503.
 */
Test(overload, past_the_queue_limit_a_request_is_refused_at_once,
     .fini = hx_cleanup, .timeout = 120)
{
    enum { N = 8, EXTRA = 2 };
    struct hx_daemon d;
    struct {
        const char *path;
        char *body, *ref, *req;
        size_t ref_len, reqlen;
    } x[N + EXTRA];
    char *body = hx_costly_cpu_request(COSTLY_DOFS, COSTLY_SAMPLES);
    char *sim = hx_read_file("examples/simulate-half-car.json", NULL);
    char *veh = hx_dump_free(hx_vehicle_doc(hx_half_car())), why[512];
    size_t ok = 0, refused = 0, extra_refused = 0;
    int fd[N + EXTRA];

    hx_start(&d, HX_FLAGS("--workers", "1", "--queue-limit", "2",
                          "--drain-seconds", "5"));
    for (size_t i = 0; i < N + EXTRA; i++) {
        x[i].path = i < N    ? "/coefficients"
                    : i == N ? "/simulate"
                             : "/vehicles";
        x[i].body = i < N ? body : i == N ? sim : veh;
        if (i == 0 || i >= N) {
            x[i].ref =
                reference_answer(&d, x[i].path, x[i].body, &x[i].ref_len);
            x[i].req = raw_post_to(x[i].path, x[i].body, false, &x[i].reqlen);
        }
        if (i > 0 && i < N) {
            x[i].ref = x[0].ref;
            x[i].ref_len = x[0].ref_len;
        }
    }
    for (size_t i = 0; i < N + EXTRA; i++) {
        char src[16];

        snprintf(src, sizeof(src), "127.0.0.%zu", 2 + i);
        fd[i] = connect_from(&d, src);
    }
    /* Written together: 8 of 160 kB and two small ones, a few ms in all. */
    for (size_t i = 0; i < N + EXTRA; i++)
        hx_send(fd[i], i < N ? x[0].req : x[i].req,
                i < N ? x[0].reqlen : x[i].reqlen);
    for (size_t i = 0; i < N + EXTRA; i++) {
        struct hx_stream s;
        struct hx_resp r;
        int v;

        hx_stream_init(&s, fd[i]);
        hx_stream_read(&s, SIZE_MAX, 60.0 * hx_slow());
        cr_assert(hx_stream_response(&s, &r),
                  "request %zu (%s) unanswered (%s)", i, x[i].path,
                  hx_end_name(s.end));
        v = judge_costly(&r, x[i].ref, x[i].ref_len, "--queue-limit", why,
                         sizeof(why));
        cr_assert_geq(v, 0, "request %zu (%s): %s", i, x[i].path, why);
        if (v == 1)
            hx_contract_log("POST", x[i].path, &r);
        if (i < N) {
            ok += v == 0;
            refused += v == 1;
        } else {
            extra_refused += v == 1;
        }
        hx_resp_free(&r);
        hx_stream_free(&s);
        close(fd[i]);
    }
    cr_log_info("%zu computed, %zu refused; %zu of /simulate and /vehicles "
                "refused",
                ok, refused, extra_refused);
    cr_assert_geq(refused, 1, "nothing was refused past the queue");
    /* The small /simulate and /vehicles arrive before the large bodies
     * do and may take a place of the three. */
    cr_assert_geq(ok + (EXTRA - extra_refused), 3,
                  "only %zu computed (and %zu of the two behind them): one "
                  "running and two queued fit",
                  ok, EXTRA - extra_refused);
    cr_assert_eq(metric(&d, "potholed_shed_total{reason=\"queue\"}"),
                 (double)(refused + extra_refused));
    cr_assert_eq(metric(&d, "potholed_queue_depth"), 0);
    free(x[0].req);
    free(x[0].ref);
    for (size_t i = N; i < N + EXTRA; i++) {
        free(x[i].req);
        free(x[i].ref);
    }
    free(body);
    free(sim);
    free(veh);
    hx_stop(&d, (5.0 + 5.0) * hx_slow());
}

/* The sample names of a /metrics text and its comment lines, values left
 * out (new). */
static char *metrics_shape(const char *text)
{
    size_t n = strlen(text), k = 0;
    char *shape = malloc(n + 1);

    cr_assert_not_null(shape);
    for (const char *line = text; *line;) {
        const char *next = strchr(line, '\n');
        size_t ll = next ? (size_t)(next - line) : strlen(line);
        size_t keep = ll;

        if (line[0] != '#') {
            while (keep > 0 && line[keep - 1] != ' ')
                keep--;
            if (keep > 0)
                keep--; /* the space before the value */
            else
                keep = ll;
        }
        memcpy(shape + k, line, keep);
        k += keep;
        shape[k++] = '\n';
        if (next == NULL)
            break;
        line = next + 1;
    }
    shape[k] = '\0';
    return shape;
}

/*
 * --admin-port with --auth-token-file: the probes and /metrics answer 200
 * there without the token, every other route is a 404 problem, and the
 * metrics it gives have the main port's shape, with the new series.
 */
Test(overload, the_admin_port_answers_probes_and_metrics_only,
     .fini = hx_cleanup, .timeout = 60)
{
    static const char *const SERIES[] = {
        "potholed_pending_bytes",
        "potholed_queue_depth",
        "potholed_shed_total{reason=\"connections\"}",
        "potholed_shed_total{reason=\"memory\"}",
        "potholed_shed_total{reason=\"queue\"}",
    };
    static const struct {
        const char *method, *path;
    } NOT_HERE[] = {
        {"GET", "/coefficients"}, {"POST", "/coefficients"},
        {"POST", "/simulate"},    {"POST", "/vehicles"},
        {"GET", "/openapi.yaml"}, {"GET", "/"},
        {"GET", "/nope"},
    };
    struct hx_daemon d;
    struct hx_resp r, main_metrics;
    char admin_port[16], *qc = quarter_car_request(), *out, *a, *b;
    unsigned admin = hx_free_port();
    const char *token = hx_token_file("overload-admin-token-0123456789");

    snprintf(admin_port, sizeof(admin_port), "%u", admin);
    hx_start(&d,
             HX_FLAGS("--admin-port", admin_port, "--auth-token-file", token));

    {
        struct hx_req rq = {.method = "GET", .path = "/livez"};

        cr_assert(hx_http_unlogged(NULL, admin, NULL, &rq, &r), "%s", r.error);
        cr_assert_eq(r.status, 200, "GET /livez on the admin port: %ld %.300s",
                     r.status, r.body);
        hx_resp_free(&r);
        rq.method = "HEAD";
        cr_assert(hx_http_unlogged(NULL, admin, NULL, &rq, &r), "%s", r.error);
        cr_assert_eq(r.status, 200, "HEAD /livez: %ld", r.status);
        hx_resp_free(&r);
        rq.method = "GET";
        rq.path = "/readyz";
        cr_assert(hx_http_unlogged(NULL, admin, NULL, &rq, &r), "%s", r.error);
        cr_assert_eq(r.status, 200, "GET /readyz: %ld %.300s", r.status,
                     r.body);
        hx_resp_free(&r);
    }
    for (size_t i = 0; i < sizeof(NOT_HERE) / sizeof(NOT_HERE[0]); i++) {
        bool post = strcmp(NOT_HERE[i].method, "POST") == 0;
        struct hx_req rq = {
            .method = NOT_HERE[i].method,
            .path = NOT_HERE[i].path,
            .headers = post ? HX_FLAGS("Content-Type: application/json") : NULL,
            .body = post ? qc : NULL,
            .len = post ? strlen(qc) : 0};

        cr_assert(hx_http_unlogged(NULL, admin, NULL, &rq, &r), "%s %s: %s",
                  rq.method, rq.path, r.error);
        cr_assert_eq(r.status, 404, "%s %s on the admin port: %ld %.300s",
                     rq.method, rq.path, r.status, r.body);
        cr_assert_str_eq(r.content_type, "application/problem+json", "%s %s",
                         rq.method, rq.path);
        cr_assert_eq(json_integer_value(hx_member(&r, "status")), 404);
        hx_resp_free(&r);
    }
    /* The main port still asks for the token where it did. */
    hx_post_json(&d, "/coefficients", qc, &r);
    cr_assert_eq(r.status, 401, "POST /coefficients without the token: %ld",
                 r.status);
    hx_resp_free(&r);

    hx_get(&d, "/metrics", &main_metrics);
    cr_assert_eq(main_metrics.status, 200);
    {
        struct hx_req rq = {.method = "GET", .path = "/metrics"};

        cr_assert(hx_http_unlogged(NULL, admin, NULL, &rq, &r), "%s", r.error);
    }
    cr_assert_eq(r.status, 200, "GET /metrics on the admin port: %ld",
                 r.status);
    for (size_t i = 0; i < sizeof(SERIES) / sizeof(SERIES[0]); i++)
        cr_assert(!isnan(hx_metric(r.body, SERIES[i])),
                  "no %s in the admin port's /metrics:\n%.3000s", SERIES[i],
                  r.body);
    a = metrics_shape(main_metrics.body);
    b = metrics_shape(r.body);
    cr_assert_str_eq(b, a, "the admin port's metrics differ in shape");
    cr_assert_eq(hx_promtool(r.body, r.len, &out), 0, "promtool: %s", out);
    free(out);
    free(a);
    free(b);
    hx_resp_free(&r);
    hx_resp_free(&main_metrics);
    free(qc);
    hx_stop(&d, 10.0 * hx_slow());
}

/* ---- D: libmicrohttpd's own answers ------------------------------------- */

/* How many access-log lines (JSON lines with a "method") of status the
 * daemon's stderr has past its first `from` bytes. */
static size_t access_lines(const struct hx_daemon *d, size_t from, long status)
{
    char *log = hx_log(d), *line, *next;
    size_t n = 0;

    line = strlen(log) >= from ? log + from : log + strlen(log);
    for (; *line; line = next) {
        json_t *j;

        next = strchr(line, '\n');
        if (next == NULL)
            break;
        *next++ = '\0';
        j = json_loads(line, 0, NULL);
        if (j != NULL && json_object_get(j, "method") != NULL &&
            json_integer_value(json_object_get(j, "status")) == status)
            n++;
        json_decref(j);
    }
    free(log);
    return n;
}

/* A chunked POST /coefficients whose chunk-size line is 40 000 hex digits
 * (the size 2, zero-padded), or whose chunk extension is 40 kB. */
static char *long_chunk_line(bool extension, size_t *len)
{
    static const char HEAD[] =
        "POST /coefficients HTTP/1.1\r\n" HOST
        "Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n";
    size_t h = sizeof(HEAD) - 1, n = 40000;
    char *out = malloc(h + n + 64), *p = out;

    cr_assert_not_null(out);
    memcpy(p, HEAD, h);
    p += h;
    if (extension) {
        memcpy(p, "2;", 2);
        memset(p + 2, 'x', n);
        p += n + 2;
    } else {
        memset(p, '0', n - 1);
        p[n - 1] = '2';
        p += n;
    }
    memcpy(p, "\r\n{}\r\n0\r\n\r\n", 12);
    p += 11;
    *len = (size_t)(p - out);
    return out;
}

/*
 * libmicrohttpd answers a chunk-size line or extension past its memory (500
 * in 0.9.75) before potholed sees the request: that answer's status still
 * gets an access-log line and one more in potholed_requests_total.
 */
Test(overload, libmicrohttpd_own_answers_are_logged_and_counted,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;

    hx_start(&d, HX_FLAGS("--drain-seconds", "5"));
    for (int k = 0; k < 2; k++) {
        const char *what = k == 0 ? "40 000 hex digits" : "a 40 kB extension";
        struct hx_resp before, r;
        size_t len, got, from, lines = 0;
        bool closed;
        char *req = long_chunk_line(k == 1, &len), *raw, label[32], *log;
        double count0, count = NAN, until;
        int fd = hx_connect(d.port);

        cr_assert_geq(fd, 0, "connect: %s", strerror(errno));
        hx_get(&d, "/metrics", &before);
        hx_sleep_ms(100); /* the access line of that GET is written */
        from = log_length(&d);
        hx_send_lenient(fd, req, len);
        raw = hx_raw_read(fd, 10.0 * hx_slow(), 0, &got, &closed);
        cr_assert_gt(hx_parse_response(raw, got, closed, &r), 0,
                     "%s: no answer (%zu bytes)", what, got);
        cr_assert_geq(r.status, 400, "%s: %ld", what, r.status);
        cr_log_info("%s: libmicrohttpd answers %ld", what, r.status);
        snprintf(label, sizeof(label), "status=\"%ld\"", r.status);
        count0 = hx_metric_sum(before.body, "potholed_requests_total", label);
        if (isnan(count0))
            count0 = 0;
        /* The access-log line and the count may come after the close. */
        until = hx_now() + 5.0 * hx_slow();
        do {
            struct hx_resp m;

            hx_get(&d, "/metrics", &m);
            count = hx_metric_sum(m.body, "potholed_requests_total", label);
            hx_resp_free(&m);
            lines = access_lines(&d, from, r.status);
            if (count == count0 + 1 && lines == 1)
                break;
            hx_sleep_ms(50);
        } while (hx_now() < until);
        cr_assert_eq(count, count0 + 1,
                     "%s: potholed_requests_total{%s} went from %g to %g", what,
                     label, count0, count);
        log = hx_log(&d);
        cr_assert_eq(lines, 1, "%s: %zu access-log lines of status %ld:\n%s",
                     what, lines, r.status, log + from);
        free(log);
        hx_resp_free(&r);
        hx_resp_free(&before);
        free(raw);
        free(req);
        close(fd);
    }
    hx_stop(&d, (5.0 + 5.0) * hx_slow());
}

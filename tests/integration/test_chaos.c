/*
 * test_chaos: one daemon, every attacker at once for a minute, and a
 * well-behaved client that must be served throughout.
 *
 * The daemon runs with --max-pending-bytes 32 MiB, --workers 2,
 * --queue-limit 8, an --admin-port and --timeout 5.  In threads, for
 * CHAOS_SECONDS (POTHOLED_CHAOS_SECONDS shortens it for a local run):
 *
 * - a burster opens 1170 connections from 127.0.0.2 to .40 (30 each, under
 *   the per-address 64, over the 1024 in all), holds them half a second
 *   and closes them, again and again: each is kept silent or reads the
 *   overloaded 503;
 * - 8 non-readers ask for the 23 MB CSV and never read, and a trickle
 *   reader takes it 256 kB every 5 s, in waves of 10 s with 5 s of quiet
 *   between (held whole, those answers would be 200 MB);
 * - a CPU flood of 8 keep-alive clients posts the costly compute request
 *   without pause: the reference's answer or the 503;
 * - slowloris clients send a header a byte a second (cut by --timeout);
 * - 2 MiB bodies to the 1 MiB limit: the 413 read whole, or the 503;
 * - targets with CR, ESC and raw bytes, for the log;
 * - chunked bodies whose chunk-size line is 40 000 hex digits.
 *
 * Meanwhile the well-behaved client, from 127.0.0.50, loops POST
 * /coefficients of the quarter car, GET /livez on the admin port and GET
 * /vehicles/{id} of a vehicle posted before: every answer is byte for byte
 * the one given before the chaos, or the overloaded 503 with Retry-After,
 * never another status and never a transport error; each kind gets 200s.
 * The daemon's VmRSS, sampled 4 times a second, stays under
 *
 *     baseline (before the chaos) + 32 MiB (--max-pending-bytes)
 *       + 64 MiB (--cache-bytes, the default) + 64 MiB of slack
 *
 * (the slack: the working memory of the 2 workers, about 10 MB each for
 * the CSV request, the connections' memory pools, malloc's arenas), the
 * bound SECURITY.md states.  Then the attackers stop, the daemon serves
 * the well-behaved client's POST again, its log holds no raw control
 * byte, and SIGTERM exits 0 within --drain-seconds + 5 s.
 */
#include <criterion/criterion.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include "harness.h"

#define CHAOS_SECONDS 60.0
#define PENDING_MAX   33554432
#define DRAIN_S       10.0
#define MIB           (1024.0 * 1024.0)
#define HOST          "Host: 127.0.0.1\r\n"

/* The costly compute request (test_overload.c): 0.22 s of CPU. */
#define COSTLY_DOFS    50
#define COSTLY_SAMPLES 20000

/* The burster: 30 connections from each of 39 addresses. */
#define BURST_ADDRS 39
#define BURST_EACH  30
#define BURST_N     (BURST_ADDRS * BURST_EACH)

/* The memory attackers' waves: 10 s on, 5 s off. */
#define WAVE_ON_S   10.0
#define WAVE_OFF_S  5.0
#define NON_READERS 8
#define FLOODERS    8
#define SLOWLORIS   8

/* A bound on any attacker's rounds, beside the time. */
#define MAX_ROUNDS 100000

static double chaos_seconds(void)
{
    const char *s = getenv("POTHOLED_CHAOS_SECONDS");
    char *end;
    double v;

    if (s == NULL || *s == '\0')
        return CHAOS_SECONDS;
    v = strtod(s, &end);
    cr_assert(*end == '\0' && v >= 5 && v <= 600,
              "POTHOLED_CHAOS_SECONDS=%s: want 5 to 600", s);
    return v;
}

/* ---- what the attackers share and what each records ---------------------
 */

struct chaos {
    unsigned port, admin;
    double t0, until; /* the attack's start and end */
    atomic_bool stop;
    const char *csv_req; /* the raw CSV request */
    size_t csv_req_len;
    const char *cpu_body, *cpu_ref; /* the costly compute request, answer */
    size_t cpu_ref_len;
};

struct attacker {
    const char *name;
    pthread_t thread;
    void *(*run)(void *);
    struct chaos *c;
    unsigned index;
    size_t status[600]; /* answers by status; [0]: none */
    size_t rounds, cut, resets, errors;
    size_t anomalies;
    char anomaly[600]; /* the first, "" if none */
};

static bool stopped(const struct attacker *a)
{
    return atomic_load(&a->c->stop) || hx_now() > a->c->until;
}

static void count_status(struct attacker *a, long status)
{
    a->status[status > 0 && status < 600 ? status : 0]++;
}

static void anomaly(struct attacker *a, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

static void anomaly(struct attacker *a, const char *fmt, ...)
{
    va_list ap;

    if (a->anomalies++ > 0)
        return;
    va_start(ap, fmt);
    vsnprintf(a->anomaly, sizeof(a->anomaly), fmt, ap);
    va_end(ap);
}

/* The time within the memory attackers' wave: < WAVE_ON_S while it is on. */
static double wave_phase(const struct chaos *c)
{
    return fmod(hx_now() - c->t0, WAVE_ON_S + WAVE_OFF_S);
}

/* Sleeps up to ms, returning early once the attack stops. */
static void nap(const struct attacker *a, long ms)
{
    for (long t = 0; t < ms && !stopped(a); t += 50)
        hx_sleep_ms(ms - t < 50 ? ms - t : 50);
}

/* ---- the burster -------------------------------------------------------- */

struct burst_conn {
    int fd;
    char buf[2048];
    size_t len;
    enum hx_end end;
};

static void *burster(void *arg)
{
    struct attacker *a = arg;
    struct burst_conn *b = calloc(BURST_N, sizeof(*b));
    struct pollfd *p = calloc(BURST_N, sizeof(*p));

    if (b == NULL || p == NULL) {
        anomaly(a, "out of memory");
        free(b);
        free(p);
        return NULL;
    }
    for (size_t k = 0; k < MAX_ROUNDS && !stopped(a); k++) {
        size_t n = 0;
        double until;

        for (size_t i = 0; i < BURST_N; i++) {
            char src[16];

            snprintf(src, sizeof(src), "127.0.0.%zu", 2 + i / BURST_EACH);
            b[n].fd = hx_connect_async(a->c->port, src);
            b[n].len = 0;
            b[n].end = HX_END_TIMEOUT;
            if (b[n].fd >= 0)
                n++;
            else
                a->errors++;
        }
        /* Connecting, then held, for a second, reading what comes. */
        until = hx_now() + 1.0;
        while (hx_now() < until && !atomic_load(&a->c->stop)) {
            for (size_t i = 0; i < n; i++)
                p[i] = (struct pollfd){
                    .fd = b[i].end == HX_END_TIMEOUT ? b[i].fd : -1,
                    .events = POLLIN};
            if (poll(p, n, 50) <= 0)
                continue;
            for (size_t i = 0; i < n; i++) {
                ssize_t got;

                if (p[i].fd < 0 || p[i].revents == 0)
                    continue;
                got = recv(b[i].fd, b[i].buf + b[i].len,
                           sizeof(b[i].buf) - 1 - b[i].len, MSG_DONTWAIT);
                if (got > 0) {
                    b[i].len += (size_t)got;
                    b[i].buf[b[i].len] = '\0';
                    if (b[i].len + 1 == sizeof(b[i].buf))
                        b[i].end = HX_END_DONE; /* judged below */
                } else if (got == 0) {
                    b[i].end = HX_END_EOF;
                } else if (errno != EAGAIN && errno != EINTR) {
                    b[i].end = HX_END_RESET;
                }
            }
        }
        for (size_t i = 0; i < n; i++) {
            struct hx_resp r;
            char why[512];

            a->rounds++;
            if (b[i].len == 0) {
                count_status(a, 0);
                /* Past the limit the answer is the 503: a close without
                 * it is wrong (--timeout 5 is far off). */
                if (b[i].end != HX_END_TIMEOUT) {
                    a->cut++;
                    anomaly(a, "a connection was closed unanswered (%s)",
                            hx_end_name(b[i].end));
                }
            } else if (hx_parse_response(b[i].buf, b[i].len,
                                         b[i].end == HX_END_EOF, &r) > 0) {
                count_status(a, r.status);
                if (!hx_is_overloaded(&r, NULL, why, sizeof(why)))
                    anomaly(a, "a connection that sent nothing read: %s", why);
                hx_resp_free(&r);
            } else if (b[i].end != HX_END_TIMEOUT) {
                anomaly(a, "a connection read %zu bytes and %s: %.300s",
                        b[i].len, hx_end_name(b[i].end), b[i].buf);
            }
            close(b[i].fd);
        }
        nap(a, 500);
    }
    free(b);
    free(p);
    return NULL;
}

/* ---- the memory attackers ----------------------------------------------- */

/* The status of the answer waiting on fd, peeked (nothing is taken from
 * the socket), within timeout_s; 0 when none came. */
static int peek_status(int fd, double timeout_s)
{
    char head[16] = "";
    struct pollfd p = {.fd = fd, .events = POLLIN};
    int status = 0;

    if (poll(&p, 1, (int)(timeout_s * 1000)) == 1 &&
        recv(fd, head, sizeof(head) - 1, MSG_PEEK | MSG_DONTWAIT) >= 12)
        sscanf(head + 8, " %3d", &status);
    return status;
}

static void *non_reader(void *arg)
{
    struct attacker *a = arg;
    char src[16];

    snprintf(src, sizeof(src), "127.0.0.%u", 41 + a->index);
    for (size_t k = 0; k < MAX_ROUNDS && !stopped(a); k++) {
        int fd;

        if (wave_phase(a->c) >= WAVE_ON_S) {
            nap(a, 100);
            continue;
        }
        fd = hx_connect_within(a->c->port, src, 65536, 5.0);
        if (fd < 0) {
            a->errors++;
            nap(a, 200);
            continue;
        }
        a->rounds++;
        if (hx_send_lenient(fd, a->c->csv_req, a->c->csv_req_len) !=
            a->c->csv_req_len)
            a->resets++;
        count_status(a, peek_status(fd, 5.0));
        /* Never read: held to the end of the wave. */
        while (!stopped(a) && wave_phase(a->c) < WAVE_ON_S)
            hx_sleep_ms(100);
        close(fd);
    }
    return NULL;
}

static void *trickle_reader(void *arg)
{
    struct attacker *a = arg;

    for (size_t k = 0; k < MAX_ROUNDS && !stopped(a); k++) {
        struct hx_stream s;
        double next;
        int fd;

        if (wave_phase(a->c) >= WAVE_ON_S) {
            nap(a, 100);
            continue;
        }
        fd = hx_connect_within(a->c->port, "127.0.0.52", 65536, 5.0);
        if (fd < 0) {
            a->errors++;
            nap(a, 200);
            continue;
        }
        a->rounds++;
        hx_send_lenient(fd, a->c->csv_req, a->c->csv_req_len);
        hx_stream_init(&s, fd);
        next = hx_now();
        while (!stopped(a) && wave_phase(a->c) < WAVE_ON_S &&
               s.end == HX_END_TIMEOUT && !s.complete && !s.bad) {
            if (hx_now() >= next) {
                hx_stream_read(&s, 256 * 1024, 4.0);
                next += 5.0;
            }
            hx_sleep_ms(100);
        }
        count_status(a, s.status);
        if (s.status == 200 && (s.end == HX_END_EOF || s.end == HX_END_RESET))
            a->cut++;
        else if (s.status == 503 && s.complete) {
            struct hx_resp r;
            char why[512];

            if (hx_stream_response(&s, &r) &&
                !hx_is_overloaded(&r, NULL, why, sizeof(why)))
                anomaly(a, "%s", why);
            hx_resp_free(&r);
        } else if (s.status != 200 && s.status != 0)
            anomaly(a, "status %d: %.300s", s.status, s.buf);
        hx_stream_free(&s);
        close(fd);
    }
    return NULL;
}

/* ---- the CPU flood ------------------------------------------------------ */

static void *flooder(void *arg)
{
    struct attacker *a = arg;
    CURL *curl = curl_easy_init();
    struct hx_req rq = {.method = "POST",
                        .path = "/coefficients",
                        .headers = HX_FLAGS("Content-Type: application/json"),
                        .body = a->c->cpu_body,
                        .len = strlen(a->c->cpu_body)};

    if (curl == NULL) {
        anomaly(a, "curl_easy_init failed");
        return NULL;
    }
    for (size_t k = 0; k < MAX_ROUNDS && !stopped(a); k++) {
        struct hx_resp r;
        char why[512];

        a->rounds++;
        if (!hx_http_unlogged(curl, a->c->port, "127.0.0.53", &rq, &r)) {
            a->errors++;
            count_status(a, 0);
            hx_resp_free(&r);
            nap(a, 100);
            continue;
        }
        count_status(a, r.status);
        if (r.status == 200) {
            if (r.len != a->c->cpu_ref_len ||
                memcmp(r.body, a->c->cpu_ref, r.len) != 0)
                anomaly(a, "a 200 unlike the reference (%zu bytes, not %zu)",
                        r.len, a->c->cpu_ref_len);
        } else if (!hx_is_overloaded(&r, NULL, why, sizeof(why))) {
            anomaly(a, "%s", why);
        }
        hx_resp_free(&r);
    }
    curl_easy_cleanup(curl);
    return NULL;
}

/* ---- slowloris ---------------------------------------------------------- */

/* Connections that send a header a byte a second; --timeout 5 must cut
 * each within 5 s and the reaper's period, here 15 s at most. */
static void *slowloris(void *arg)
{
    static const char HEAD[] = "GET /livez HTTP/1.1\r\n" HOST "X-Slow: ";
    struct attacker *a = arg;
    int fd[SLOWLORIS];
    double since[SLOWLORIS];

    for (size_t i = 0; i < SLOWLORIS; i++)
        fd[i] = -1;
    for (size_t k = 0; k < MAX_ROUNDS && !stopped(a); k++) {
        for (size_t i = 0; i < SLOWLORIS; i++) {
            if (fd[i] < 0) {
                fd[i] = hx_connect_within(a->c->port, "127.0.0.54", 0, 5.0);
                if (fd[i] < 0) {
                    a->errors++;
                    continue;
                }
                a->rounds++;
                since[i] = hx_now();
                hx_send_lenient(fd[i], HEAD, sizeof(HEAD) - 1);
                continue;
            }
            if (hx_peer_closed(fd[i]) || hx_send_lenient(fd[i], "a", 1) != 1) {
                /* hx_peer_closed read any answer (a 503 or a 408) and
                 * dropped it: what counts is that it was closed. */
                a->cut++;
                close(fd[i]);
                fd[i] = -1;
            } else if (hx_now() - since[i] > 15.0 * hx_slow()) {
                anomaly(a,
                        "a slowloris connection outlived --timeout 5 "
                        "by %.0f s",
                        hx_now() - since[i] - 5.0);
                close(fd[i]);
                fd[i] = -1;
            }
        }
        nap(a, 1000);
    }
    for (size_t i = 0; i < SLOWLORIS; i++)
        if (fd[i] >= 0)
            close(fd[i]);
    return NULL;
}

/* ---- oversize bodies, log injection, long chunk lines ------------------- */

/* Sends req on a new connection from src and reads until the close (or
 * one answer, when one is enough); counts and returns the answer's
 * status, or 0. */
static long exchange(struct attacker *a, const char *src, const char *req,
                     size_t len, int sndbuf, struct hx_resp *r)
{
    int fd = hx_connect_within(a->c->port, src, 0, 5.0);
    enum hx_end end;
    size_t got;
    char *raw;

    memset(r, 0, sizeof(*r));
    if (fd < 0) {
        a->errors++;
        return 0;
    }
    a->rounds++;
    if (sndbuf > 0)
        setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof(sndbuf));
    hx_send_lenient(fd, req, len);
    raw = hx_raw_read_end(fd, 10.0 * hx_slow(), 1, &got, &end);
    if (end == HX_END_RESET)
        a->resets++;
    if (hx_parse_response(raw, got, end == HX_END_EOF, r) == 0) {
        hx_resp_free(r);
        memset(r, 0, sizeof(*r));
    }
    count_status(a, r->status);
    free(raw);
    close(fd);
    return r->status;
}

static void *oversize(void *arg)
{
    static const char HEAD[] =
        "POST /coefficients HTTP/1.1\r\n" HOST
        "Content-Type: application/json\r\nContent-Length: 2097152\r\n\r\n";
    struct attacker *a = arg;
    size_t len = sizeof(HEAD) - 1 + ((size_t)2 << 20);
    char *req = malloc(len);

    if (req == NULL) {
        anomaly(a, "out of memory");
        return NULL;
    }
    memcpy(req, HEAD, sizeof(HEAD) - 1);
    memset(req + sizeof(HEAD) - 1, ' ', (size_t)2 << 20);
    for (size_t k = 0; k < MAX_ROUNDS && !stopped(a); k++) {
        struct hx_resp r;
        char why[512];
        long st = exchange(a, "127.0.0.55", req, len, 65536, &r);

        if (st == 413) {
            const char *type =
                json_string_value(json_object_get(r.json, "type"));

            if (type == NULL || strstr(type, "/body-too-large") == NULL)
                anomaly(a, "a 413 that is not body-too-large: %.300s", r.body);
        } else if (st != 0 && !hx_is_overloaded(&r, NULL, why, sizeof(why))) {
            anomaly(a, "%s", why);
        }
        hx_resp_free(&r);
        nap(a, 200);
    }
    free(req);
    return NULL;
}

static void *log_injector(void *arg)
{
    static const char *const TARGETS[] = {
        "/coefficients%0d%1b[1;31mRED%1b[0m%0a%7f%c3%a9%01",
        "http://x%0d%1b[1;31mRED%1b[0m/livez",
        "/x\x7f\xc3\xa9\xff",
        "/y%0d%0aforged%20200%20line",
        "/z\x1b[2J",
    };
    struct attacker *a = arg;

    for (size_t k = 0; k < MAX_ROUNDS && !stopped(a); k++) {
        char req[512];
        struct hx_resp r;
        int n = snprintf(req, sizeof(req),
                         "GET %s HTTP/1.1\r\n" HOST "Connection: close\r\n\r\n",
                         TARGETS[k % (sizeof(TARGETS) / sizeof(TARGETS[0]))]);
        long st = exchange(a, "127.0.0.56", req, (size_t)n, 0, &r);

        if (st >= 500 && st != 503)
            anomaly(a, "status %ld: %.300s", st, r.body);
        hx_resp_free(&r);
        nap(a, 100);
    }
    return NULL;
}

static void *long_chunk_line(void *arg)
{
    static const char HEAD[] =
        "POST /coefficients HTTP/1.1\r\n" HOST
        "Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n";
    struct attacker *a = arg;
    size_t h = sizeof(HEAD) - 1, len = h + 40000 + 11;
    char *req = malloc(len + 1);

    if (req == NULL) {
        anomaly(a, "out of memory");
        return NULL;
    }
    memcpy(req, HEAD, h);
    memset(req + h, '0', 39999);
    req[h + 39999] = '2';
    memcpy(req + h + 40000, "\r\n{}\r\n0\r\n\r\n", 12);
    for (size_t k = 0; k < MAX_ROUNDS && !stopped(a); k++) {
        struct hx_resp r;
        long st = exchange(a, "127.0.0.57", req, len, 0, &r);

        if (st != 0 && st < 400)
            anomaly(a, "status %ld for a chunk-size line of 40 000 digits", st);
        hx_resp_free(&r);
        nap(a, 200);
    }
    free(req);
    return NULL;
}

/* ---- the well-behaved client -------------------------------------------- */

enum { WB_POST, WB_ADMIN, WB_VEHICLE, WB_KINDS };
static const char *const WB_NAME[WB_KINDS] = {
    "POST /coefficients", "GET /livez on the admin port", "GET /vehicles/{id}"};

struct well_behaved {
    struct hx_req rq[WB_KINDS];
    unsigned port[WB_KINDS];
    char *ref[WB_KINDS];
    size_t ref_len[WB_KINDS];
    size_t ok[WB_KINDS], refused[WB_KINDS];
    char failure[800]; /* the first, "" if none */
};

/* One request of kind k on curl; false (with the failure) when it is
 * neither the reference answer nor the overloaded 503. */
static bool wb_ask(struct well_behaved *w, CURL *curl, int k, double t0)
{
    struct hx_resp r;
    char why[512];
    bool fine = true;

    if (!hx_http_unlogged(curl, w->port[k], "127.0.0.50", &w->rq[k], &r)) {
        snprintf(w->failure, sizeof(w->failure), "%s at %.1f s: %s", WB_NAME[k],
                 hx_now() - t0, r.error);
        fine = false;
    } else if (r.status == 200) {
        if (r.len != w->ref_len[k] || memcmp(r.body, w->ref[k], r.len) != 0) {
            snprintf(w->failure, sizeof(w->failure),
                     "%s at %.1f s: a 200 unlike the one before the chaos: "
                     "%.300s",
                     WB_NAME[k], hx_now() - t0, r.body);
            fine = false;
        } else {
            w->ok[k]++;
        }
    } else if (hx_is_overloaded(&r, NULL, why, sizeof(why))) {
        w->refused[k]++;
    } else {
        snprintf(w->failure, sizeof(w->failure), "%s at %.1f s: %s", WB_NAME[k],
                 hx_now() - t0, why);
        fine = false;
    }
    hx_resp_free(&r);
    return fine;
}

/* The reference answer of w's request k, before the chaos (new). */
static void wb_reference(struct well_behaved *w, int k)
{
    struct hx_resp r;

    cr_assert(hx_http_unlogged(NULL, w->port[k], "127.0.0.50", &w->rq[k], &r),
              "%s: %s", WB_NAME[k], r.error);
    cr_assert_eq(r.status, 200, "%s: %ld %.300s", WB_NAME[k], r.status, r.body);
    w->ref[k] = malloc(r.len + 1);
    cr_assert_not_null(w->ref[k]);
    memcpy(w->ref[k], r.body, r.len + 1);
    w->ref_len[k] = r.len;
    hx_resp_free(&r);
}

/* The bytes of the daemon's stderr, NULs and all (new). */
static char *log_bytes(const struct hx_daemon *d, size_t *len)
{
    char *buf = NULL, chunk[65536];
    size_t n = 0;
    ssize_t got;
    int fd = open(d->log_path, O_RDONLY | O_CLOEXEC);

    cr_assert_geq(fd, 0, "%s: %s", d->log_path, strerror(errno));
    while ((got = read(fd, chunk, sizeof(chunk))) > 0) {
        buf = realloc(buf, n + (size_t)got + 1);
        cr_assert_not_null(buf);
        memcpy(buf + n, chunk, (size_t)got);
        n += (size_t)got;
    }
    close(fd);
    if (buf == NULL)
        buf = calloc(1, 1);
    cr_assert_not_null(buf);
    buf[n] = '\0';
    *len = n;
    return buf;
}

/* ---- the test ----------------------------------------------------------- */

/* The summary line of one attacker: its answers by status and counts. */
static void report(const struct attacker *a)
{
    char line[1024];
    size_t n = 0;

    n += (size_t)snprintf(line, sizeof(line), "%s %u: %zu rounds:", a->name,
                          a->index, a->rounds);
    for (int st = 0; st < 600 && n + 64 < sizeof(line); st++)
        if (a->status[st] > 0) {
            if (st == 0)
                n += (size_t)snprintf(line + n, sizeof(line) - n,
                                      " no answer x%zu", a->status[st]);
            else
                n += (size_t)snprintf(line + n, sizeof(line) - n, " %d x%zu",
                                      st, a->status[st]);
        }
    if (n + 64 < sizeof(line))
        snprintf(line + n, sizeof(line) - n,
                 " (%zu cut, %zu resets, %zu connect errors)", a->cut,
                 a->resets, a->errors);
    cr_log_info("%s", line);
}

Test(chaos, every_attacker_at_once_leaves_the_well_behaved_client_served,
     .fini = hx_cleanup, .timeout = 300)
{
    enum { MAX_ATTACKERS = 32 };
    static struct attacker att[MAX_ATTACKERS];
    static struct well_behaved w;
    struct hx_daemon d;
    struct chaos c;
    struct hx_resp r;
    struct hx_rss_watch *watch;
    char admin_port[16], path[128], *qc, *veh, *csv, *log;
    size_t natt = 0, iterations = 0, loglen;
    long baseline, bound, max_rss, samples, nofile = hx_raise_nofile();
    double seconds = chaos_seconds(), cache_max, pending;
    CURL *main_curl, *admin_curl;

    cr_assert_geq(nofile, 4096, "RLIMIT_NOFILE is %ld", nofile);
    memset(&c, 0, sizeof(c));
    c.admin = hx_free_port();
    snprintf(admin_port, sizeof(admin_port), "%u", c.admin);
    hx_start(&d, HX_FLAGS("--max-pending-bytes", "33554432", "--workers", "2",
                          "--queue-limit", "8", "--admin-port", admin_port,
                          "--timeout", "5", "--drain-seconds", "10"));
    c.port = d.port;

    /* Before the chaos: the well-behaved client's answers. */
    qc = hx_dump_free(
        hx_request(hx_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20));
    veh = hx_dump_free(hx_vehicle_doc(hx_half_car()));
    hx_post_json(&d, "/vehicles", veh, &r);
    cr_assert(r.status == 201 || r.status == 200, "POST /vehicles: %ld %.300s",
              r.status, r.body);
    snprintf(path, sizeof(path), "/vehicles/%s",
             json_string_value(hx_member(&r, "vehicle_id")));
    hx_resp_free(&r);
    memset(&w, 0, sizeof(w));
    w.rq[WB_POST] =
        (struct hx_req){.method = "POST",
                        .path = "/coefficients",
                        .headers = HX_FLAGS("Content-Type: application/json"),
                        .body = qc,
                        .len = strlen(qc)};
    w.rq[WB_ADMIN] = (struct hx_req){.method = "GET", .path = "/livez"};
    w.rq[WB_VEHICLE] = (struct hx_req){.method = "GET", .path = path};
    w.port[WB_POST] = w.port[WB_VEHICLE] = d.port;
    w.port[WB_ADMIN] = c.admin;
    /* Twice for the POST: the second is a cache hit, as every later one. */
    wb_reference(&w, WB_POST);
    free(w.ref[WB_POST]);
    wb_reference(&w, WB_POST);
    wb_reference(&w, WB_ADMIN);
    wb_reference(&w, WB_VEHICLE);

    /* The attackers' requests, and the flood's reference answer. */
    csv = hx_costly_csv_request();
    {
        size_t cap = strlen(csv) + 512;
        char *req = malloc(cap);
        int n;

        cr_assert_not_null(req);
        n = snprintf(req, cap,
                     "POST /coefficients HTTP/1.1\r\n" HOST
                     "Content-Type: application/json\r\nAccept: text/csv\r\n"
                     "Content-Length: %zu\r\n\r\n%s",
                     strlen(csv), csv);
        c.csv_req = req;
        c.csv_req_len = (size_t)n;
    }
    c.cpu_body = hx_costly_cpu_request(COSTLY_DOFS, COSTLY_SAMPLES);
    for (int k = 0; k < 2; k++) {
        struct hx_req rq = {.method = "POST",
                            .path = "/coefficients",
                            .headers =
                                HX_FLAGS("Content-Type: application/json"),
                            .body = c.cpu_body,
                            .len = strlen(c.cpu_body)};

        cr_assert(hx_http_unlogged(NULL, d.port, NULL, &rq, &r), "%s", r.error);
        cr_assert_eq(r.status, 200, "%.300s", r.body);
        if (k == 1) {
            char *ref = malloc(r.len + 1);

            cr_assert_not_null(ref);
            memcpy(ref, r.body, r.len + 1);
            c.cpu_ref = ref;
            c.cpu_ref_len = r.len;
        }
        hx_resp_free(&r);
    }
    hx_sleep_ms(300);
    baseline = hx_rss_kib(d.pid);
    cache_max = hx_scrape(&d, "potholed_cache_max_bytes");
    bound = baseline + (long)((PENDING_MAX + cache_max + 64.0 * MIB) / 1024);
    cr_log_info("baseline VmRSS %ld KiB, bound %ld KiB; %.0f s of chaos",
                baseline, bound, seconds);

    /* The attack. */
    atomic_init(&c.stop, false);
    c.t0 = hx_now();
    c.until = c.t0 + seconds;
    att[natt++] = (struct attacker){.name = "burster", .run = burster};
    for (unsigned i = 0; i < NON_READERS; i++)
        att[natt++] = (struct attacker){
            .name = "non-reader", .run = non_reader, .index = i};
    att[natt++] =
        (struct attacker){.name = "trickle reader", .run = trickle_reader};
    for (unsigned i = 0; i < FLOODERS; i++)
        att[natt++] =
            (struct attacker){.name = "CPU flood", .run = flooder, .index = i};
    att[natt++] = (struct attacker){.name = "slowloris", .run = slowloris};
    att[natt++] = (struct attacker){.name = "2 MiB bodies", .run = oversize};
    att[natt++] =
        (struct attacker){.name = "log injection", .run = log_injector};
    att[natt++] =
        (struct attacker){.name = "long chunk lines", .run = long_chunk_line};
    cr_assert_leq(natt, MAX_ATTACKERS);
    watch = hx_rss_watch_start(d.pid, 250);
    for (size_t i = 0; i < natt; i++) {
        att[i].c = &c;
        cr_assert_eq(pthread_create(&att[i].thread, NULL, att[i].run, &att[i]),
                     0);
    }

    /* The well-behaved client, here, until the attack ends. */
    main_curl = curl_easy_init();
    admin_curl = curl_easy_init();
    cr_assert(main_curl && admin_curl);
    while (hx_now() < c.until && iterations < MAX_ROUNDS &&
           w.failure[0] == '\0') {
        if (!wb_ask(&w, main_curl, WB_POST, c.t0) ||
            !wb_ask(&w, admin_curl, WB_ADMIN, c.t0) ||
            !wb_ask(&w, main_curl, WB_VEHICLE, c.t0))
            break;
        iterations++;
        hx_sleep_ms(50);
    }
    atomic_store(&c.stop, true);
    for (size_t i = 0; i < natt; i++)
        pthread_join(att[i].thread, NULL);
    max_rss = hx_rss_watch_stop(watch, &samples);

    cr_log_info("the well-behaved client, %zu rounds: POST %zu ok %zu "
                "refused; admin /livez %zu ok %zu refused; GET vehicle %zu "
                "ok %zu refused",
                iterations, w.ok[WB_POST], w.refused[WB_POST], w.ok[WB_ADMIN],
                w.refused[WB_ADMIN], w.ok[WB_VEHICLE], w.refused[WB_VEHICLE]);
    for (size_t i = 0; i < natt; i++)
        report(&att[i]);
    cr_log_info("VmRSS at most %ld KiB in %ld samples (baseline %ld, bound "
                "%ld)",
                max_rss, samples, baseline, bound);

    cr_assert_str_empty(w.failure, "the well-behaved client: %s", w.failure);
    for (int k = 0; k < WB_KINDS; k++)
        cr_assert_gt(w.ok[k], 0, "%s was never answered 200 in %.0f s",
                     WB_NAME[k], seconds);
    for (size_t i = 0; i < natt; i++)
        cr_assert_eq(att[i].anomalies, 0,
                     "%s %u: %zu wrong answers, the "
                     "first: %s",
                     att[i].name, att[i].index, att[i].anomalies,
                     att[i].anomaly);
#ifndef __SANITIZE_ADDRESS__
    cr_assert_leq(max_rss, bound,
                  "VmRSS reached %ld KiB: over baseline %ld + 32 MiB + cache "
                  "%.0f + 64 MiB = %ld KiB",
                  max_rss, baseline, cache_max, bound);
#else
    /* Built with AddressSanitizer, the daemon keeps 256 MB of freed memory
     * in quarantine and a shadow of the rest: its resident memory says
     * nothing of potholed's bound, which `make test` checks. */
    cr_log_info("AddressSanitizer build: VmRSS %ld KiB not held to the "
                "bound of %ld KiB",
                max_rss, bound);
#endif

    /* Quiet again: nothing held, and the POST is served. */
    {
        double until = hx_now() + 30.0 * hx_slow();

        while ((pending = hx_scrape(&d, "potholed_pending_bytes")) > 0 &&
               hx_now() < until)
            hx_sleep_ms(100);
        cr_assert_eq(pending, 0, "%.0f bytes pending after the attack",
                     pending);
    }
    w.failure[0] = '\0';
    w.refused[WB_POST] = 0;
    cr_assert(wb_ask(&w, main_curl, WB_POST, c.t0), "%s", w.failure);
    cr_assert_eq(w.refused[WB_POST], 0, "refused once the attack was over");
    curl_easy_cleanup(main_curl);
    curl_easy_cleanup(admin_curl);

    hx_stop(&d, (DRAIN_S + 5.0) * hx_slow());
    /* No byte a client sent reached the log raw. */
    log = log_bytes(&d, &loglen);
    for (size_t i = 0; i < loglen; i++) {
        unsigned char ch = (unsigned char)log[i];

        cr_assert(ch == '\n' || (ch >= 0x20 && ch < 0x7f),
                  "byte 0x%02x at %zu of the log: %.200s", ch, i,
                  log + (i > 100 ? i - 100 : 0));
    }
    free(log);
    for (int k = 0; k < WB_KINDS; k++)
        free(w.ref[k]);
    free((char *)c.csv_req);
    free((char *)c.cpu_body);
    free((char *)c.cpu_ref);
    free(csv);
    free(qc);
    free(veh);
}

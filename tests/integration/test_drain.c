/*
 * test_drain: SIGTERM and SIGINT with a request in flight.  The slow
 * request is a raw POST /coefficients whose headers and half of whose body
 * are sent before the signal.  While the daemon drains, GET /readyz on a
 * connection opened before is 503 draining, /metrics says
 * potholed_draining 1, and a new connection is refused; the request in
 * flight is answered 200 (the engine's numbers) once its body is
 * finished, and the process exits 0 within --drain-seconds.  A request
 * that never finishes holds the exit back for --drain-seconds and no
 * longer.  Under load (slow requests in flight and clients sending without
 * pause) every request the daemon accepted is answered in full, and the
 * clients' next connections are refused; requests written on open
 * keep-alive connections just before or after the signal are answered.
 * Waits scale with POTHOLED_TEST_SLOW (hx_slow()).
 */
#include <criterion/criterion.h>
#include <errno.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"

static char *quarter_car_request(void)
{
    return hx_dump_free(
        hx_request(hx_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20));
}

/* Opens a raw connection and sends the headers and half of body. */
static int start_slow_request(const struct hx_daemon *d, const char *body)
{
    char head[512];
    int fd = hx_connect(d->port);

    cr_assert_geq(fd, 0, "connect: %s", strerror(errno));
    snprintf(head, sizeof(head),
             "POST /coefficients HTTP/1.1\r\nHost: 127.0.0.1\r\n"
             "Content-Type: application/json\r\nContent-Length: %zu\r\n\r\n",
             strlen(body));
    hx_send_str(fd, head);
    hx_send(fd, body, strlen(body) / 2);
    return fd;
}

/* Waits (on curl's connection) until want requests are in flight,
 * counting the scrape itself. */
static void wait_inflight(CURL *curl, unsigned port, double want)
{
    struct hx_req rq = {.method = "GET", .path = "/metrics"};
    double deadline = hx_now() + 10.0 * hx_slow(), v = 0;

    while (hx_now() < deadline) {
        struct hx_resp r;

        cr_assert(hx_http(curl, port, &rq, &r), "%s", r.error);
        v = hx_metric(r.body, "potholed_inflight_requests");
        hx_resp_free(&r);
        if (v >= want)
            return;
        hx_sleep_ms(10);
    }
    cr_assert_fail("potholed_inflight_requests stayed at %g", v);
}

Test(http_drain, sigterm_finishes_the_request_in_flight_and_exits_0,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct hx_expect ex;
    struct hx_req readyz = {.method = "GET", .path = "/readyz"};
    struct hx_req metrics = {.method = "GET", .path = "/metrics"};
    CURL *ka_ready = curl_easy_init(), *ka_metrics = curl_easy_init();
    char *qc = quarter_car_request(), *raw, why[256];
    size_t len, half = strlen(qc) / 2;
    bool closed;
    double t0;
    int fd, fresh;

    cr_assert(ka_ready && ka_metrics);
    hx_expect_compute(qc, &ex);
    hx_start(&d, HX_FLAGS("--drain-seconds", "5"));
    /* Two keep-alive connections, opened before the signal. */
    cr_assert(hx_http(ka_ready, d.port, &readyz, &r), "%s", r.error);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    fd = start_slow_request(&d, qc);
    wait_inflight(ka_metrics, d.port, 2);

    t0 = hx_now();
    hx_signal(&d, SIGTERM);
    cr_assert(hx_log_wait(&d, "draining", 5.0 * hx_slow()),
              "no drain in the log");

    /* In flight: the slow request and this one.  Asked first: the 503
     * below closes its connection, and its completion (which is when the
     * count drops) can come after the client has read it, so a request
     * after it could still count it. */
    cr_assert(hx_http(ka_metrics, d.port, &metrics, &r), "%s", r.error);
    cr_assert_eq(r.connects, 0, "the keep-alive connection was not reused");
    cr_assert_eq(r.status, 200);
    cr_assert_eq(hx_metric(r.body, "potholed_draining"), 1);
    cr_assert_eq(hx_metric(r.body, "potholed_inflight_requests"), 2);
    hx_resp_free(&r);
    /* Not ready any more, on a connection it already had. */
    cr_assert(hx_http(ka_ready, d.port, &readyz, &r), "%s", r.error);
    cr_assert_eq(r.connects, 0, "the keep-alive connection was not reused");
    hx_assert_problem(&r, 503, "draining");
    cr_assert_str_eq(hx_header(&r, "Connection"), "close");
    hx_resp_free(&r);
    /* And no new connection is accepted. */
    fresh = hx_connect(d.port);
    cr_assert_lt(fresh, 0, "a new connection was accepted while draining");
    cr_assert_eq(errno, ECONNREFUSED, "connect: %s", strerror(errno));

    /* The request in flight completes, with the engine's numbers. */
    hx_send(fd, qc + half, strlen(qc) - half);
    raw = hx_raw_read(fd, 10.0 * hx_slow(), 1, &len, &closed);
    cr_assert_gt(hx_parse_response(raw, len, false, &r), 0,
                 "the request in flight got no answer:\n%s", raw);
    hx_contract_log("POST", "/coefficients", &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    cr_assert(hx_expect_check(&ex, r.json, 1e-12, why, sizeof(why)), "%s", why);
    cr_assert_str_eq(hx_header(&r, "Connection"), "close");
    hx_resp_free(&r);
    free(raw);
    close(fd);

    cr_assert(hx_wait_exit(&d, 5.0 * hx_slow()),
              "still running after the drain");
    cr_assert_eq(d.exit_status, 0, "exit status %d (signal %d)", d.exit_status,
                 d.term_signal);
    cr_assert_lt(hx_now() - t0, 5.0, "exited after --drain-seconds");
    {
        char *log = hx_log(&d);

        cr_assert(strstr(log, "drained: no request in flight") != NULL, "%s",
                  log);
        cr_assert(strstr(log, "\"stopped\"") != NULL, "%s", log);
        free(log);
    }
    curl_easy_cleanup(ka_ready);
    curl_easy_cleanup(ka_metrics);
    hx_expect_free(&ex);
    free(qc);
}

/* Sends the whole of a POST /coefficients of body on fd, in one write. */
static void send_request(int fd, const char *body)
{
    size_t blen = strlen(body), cap = blen + 256;
    char *req = malloc(cap);
    int n;

    cr_assert_not_null(req);
    n = snprintf(req, cap,
                 "POST /coefficients HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                 "Content-Type: application/json\r\nContent-Length: "
                 "%zu\r\n\r\n%s",
                 blen, body);
    cr_assert(n > 0 && (size_t)n < cap);
    hx_send(fd, req, (size_t)n);
    free(req);
}

/*
 * Reads the one answer of a request sent on fd and checks it: a complete
 * 200 (Content-Length bytes of body) with the engine's numbers, and a
 * Connection header as conn asks.
 */
enum conn_check { CONN_KEPT, CONN_CLOSE, CONN_EITHER };
static void expect_answer(int fd, const struct hx_expect *ex,
                          enum conn_check want, const char *what, size_t i)
{
    struct hx_resp r;
    size_t len;
    bool closed;
    char *raw = hx_raw_read(fd, 30.0 * hx_slow(), 1, &len, &closed), why[256];
    const char *conn;

    cr_assert_gt(hx_parse_response(raw, len, false, &r), 0,
                 "%s %zu got no complete answer (%zu bytes%s):\n%.300s", what,
                 i, len, closed ? ", then the connection closed" : "", raw);
    hx_contract_log("POST", "/coefficients", &r);
    cr_assert_eq(r.status, 200, "%s %zu: %.300s", what, i, r.body);
    cr_assert(hx_expect_check(ex, r.json, 1e-12, why, sizeof(why)),
              "%s %zu: %s", what, i, why);
    conn = hx_header(&r, "Connection");
    if (want == CONN_CLOSE)
        cr_assert(conn != NULL && strcmp(conn, "close") == 0,
                  "%s %zu: no Connection: close while draining", what, i);
    else if (want == CONN_KEPT)
        cr_assert(conn == NULL || strcmp(conn, "close") != 0,
                  "%s %zu: closed before the signal", what, i);
    hx_resp_free(&r);
    free(raw);
}

/*
 * Requests written on open keep-alive connections just before SIGTERM are
 * requests the daemon has accepted, though it may not have read them yet:
 * they sit in the socket buffers of connections it accepted long before.
 * With one worker thread most of them are still unread when the signal
 * comes, so the daemon sees no request in flight between two of them; it
 * must answer every one, not stop there.
 */
#define KEEPALIVE 24
Test(http_drain, requests_written_before_sigterm_on_open_connections_finish,
     .fini = hx_cleanup, .timeout = 120)
{
    struct hx_daemon d;
    struct hx_expect ex;
    char *qc = quarter_car_request();
    int fd[KEEPALIVE];

    hx_expect_compute(qc, &ex);
    hx_start(&d, HX_FLAGS("--drain-seconds", "20", "--threads", "1"));
    /* Each connection answered once, and left open and idle. */
    for (size_t i = 0; i < KEEPALIVE; i++) {
        fd[i] = hx_connect(d.port);
        cr_assert_geq(fd[i], 0, "connect: %s", strerror(errno));
        send_request(fd[i], qc);
        expect_answer(fd[i], &ex, CONN_KEPT, "warm-up on connection", i);
    }
    for (size_t i = 0; i < KEEPALIVE; i++)
        send_request(fd[i], qc);
    hx_signal(&d, SIGTERM);
    for (size_t i = 0; i < KEEPALIVE; i++) {
        /* Those answered before the signal was seen keep the connection. */
        expect_answer(fd[i], &ex, CONN_EITHER,
                      "request written before the signal on connection", i);
        close(fd[i]);
    }
    cr_assert(hx_wait_exit(&d, 30.0 * hx_slow()),
              "still running after the drain");
    cr_assert_eq(d.exit_status, 0, "exit status %d (signal %d)", d.exit_status,
                 d.term_signal);
    hx_expect_free(&ex);
    free(qc);
}

/*
 * A client answered just before SIGTERM sends its next request on the same
 * keep-alive connection as the signal comes, before it can know of the
 * drain.  The daemon, idle at the signal, must not close that connection
 * at once: it answers what arrives on its open connections (with
 * Connection: close) until they have been quiet for a while (0.2 s), so
 * the request sent 20 ms after the drain began is answered in full.
 */
Test(http_drain, a_request_on_an_open_connection_just_after_sigterm_finishes,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_expect ex;
    char *qc = quarter_car_request();
    int fd;

    hx_expect_compute(qc, &ex);
    hx_start(&d, HX_FLAGS("--drain-seconds", "10"));
    fd = hx_connect(d.port);
    cr_assert_geq(fd, 0, "connect: %s", strerror(errno));
    send_request(fd, qc);
    expect_answer(fd, &ex, CONN_KEPT, "before the signal, connection", 0);

    hx_signal(&d, SIGTERM);
    cr_assert(hx_log_wait(&d, "draining", 5.0 * hx_slow()),
              "no drain in the log");
    hx_sleep_ms(20);
    send_request(fd, qc);
    expect_answer(fd, &ex, CONN_CLOSE, "after the signal, connection", 0);
    close(fd);
    cr_assert(hx_wait_exit(&d, 5.0 * hx_slow()),
              "still running after the drain");
    cr_assert_eq(d.exit_status, 0, "exit status %d (signal %d)", d.exit_status,
                 d.term_signal);
    hx_expect_free(&ex);
    free(qc);
}

/*
 * SIGTERM under load.  SLOW_N requests are in flight (headers and half the
 * body sent) and LOADERS threads send the quarter car without pause over
 * keep-alive connections.  After the signal every slow request, once its
 * body is finished, is answered 200 in full with the engine's numbers and
 * Connection: close; every loader's request is answered 200 in full (a
 * truncated body fails hx_http) until its next connection is refused,
 * which must happen, and only once the signal was sent.
 */
#define SLOW_N   12
#define LOADERS  4
#define LOAD_MAX 100000 /* a bound on each loader's requests */

struct loader {
    pthread_t thread;
    unsigned port;
    const char *doc;
    const struct hx_expect *ex;
    const atomic_bool *signalled;
    double deadline;
    size_t ok;
    bool refused;
    char failure[512]; /* the first failure, "" if none */
};

static void *load(void *arg)
{
    struct loader *l = arg;
    CURL *curl = curl_easy_init();
    const char *refused = curl_easy_strerror(CURLE_COULDNT_CONNECT);

    if (curl == NULL) {
        snprintf(l->failure, sizeof(l->failure), "curl_easy_init failed");
        return NULL;
    }
    for (size_t k = 0; k < LOAD_MAX && l->failure[0] == '\0'; k++) {
        struct hx_req rq = {.method = "POST",
                            .path = "/coefficients",
                            .headers =
                                HX_FLAGS("Content-Type: application/json"),
                            .body = l->doc,
                            .len = strlen(l->doc)};
        struct hx_resp r;
        /* Read before the request: refusal is allowed only after this. */
        bool after = atomic_load(l->signalled);
        char why[256];

        if (hx_now() > l->deadline) {
            snprintf(l->failure, sizeof(l->failure),
                     "request %zu: still answered, never refused", k);
        } else if (!hx_http(curl, l->port, &rq, &r)) {
            if (after && strstr(r.error, refused) != NULL)
                l->refused = true;
            else
                snprintf(l->failure, sizeof(l->failure),
                         "request %zu (%s the signal): %s", k,
                         after ? "after" : "before", r.error);
            hx_resp_free(&r);
            break;
        } else if (r.status != 200 || r.json == NULL) {
            snprintf(l->failure, sizeof(l->failure), "request %zu: %ld %.300s",
                     k, r.status, r.body);
        } else if (!hx_expect_check(l->ex, r.json, 1e-12, why, sizeof(why))) {
            snprintf(l->failure, sizeof(l->failure), "request %zu: %s", k, why);
        } else {
            l->ok++;
        }
        hx_resp_free(&r);
    }
    curl_easy_cleanup(curl);
    return NULL;
}

Test(http_drain, sigterm_under_load_answers_every_accepted_request,
     .fini = hx_cleanup, .timeout = 120)
{
    struct hx_daemon d;
    struct hx_expect ex;
    struct loader l[LOADERS];
    atomic_bool signalled;
    CURL *ka = curl_easy_init();
    char *qc = quarter_car_request(), *log;
    size_t half = strlen(qc) / 2, total = 0;
    int slow[SLOW_N], fresh;

    cr_assert_not_null(ka);
    atomic_init(&signalled, false);
    hx_expect_compute(qc, &ex);
    hx_start(&d, HX_FLAGS("--drain-seconds", "60", "--threads", "2"));
    for (size_t i = 0; i < SLOW_N; i++)
        slow[i] = start_slow_request(&d, qc);
    wait_inflight(ka, d.port, SLOW_N + 1);
    curl_easy_cleanup(ka);
    for (size_t i = 0; i < LOADERS; i++) {
        l[i] = (struct loader){.port = d.port,
                               .doc = qc,
                               .ex = &ex,
                               .signalled = &signalled,
                               .deadline = hx_now() + 60.0 * hx_slow()};
        cr_assert_eq(pthread_create(&l[i].thread, NULL, load, &l[i]), 0);
    }
    hx_sleep_ms(300); /* the loaders are busy */

    atomic_store(&signalled, true);
    hx_signal(&d, SIGTERM);
    cr_assert(hx_log_wait(&d, "draining", 5.0 * hx_slow()),
              "no drain in the log");
    fresh = hx_connect(d.port);
    cr_assert_lt(fresh, 0, "a new connection was accepted while draining");
    cr_assert_eq(errno, ECONNREFUSED, "connect: %s", strerror(errno));
    for (size_t i = 0; i < LOADERS; i++) {
        pthread_join(l[i].thread, NULL);
        cr_assert_eq(l[i].failure[0], '\0', "loader %zu: %s", i, l[i].failure);
        cr_assert(l[i].refused, "loader %zu was never refused", i);
        total += l[i].ok;
    }
    cr_assert_gt(total, 0, "the loaders got no answer");
    /* The slow requests are still in flight: the daemon waits for them. */
    cr_assert(!hx_wait_exit(&d, 0.1), "exited with requests in flight");
    for (size_t i = 0; i < SLOW_N; i++)
        hx_send(slow[i], qc + half, strlen(qc) - half);
    for (size_t i = 0; i < SLOW_N; i++) {
        expect_answer(slow[i], &ex, CONN_CLOSE, "slow request", i);
        close(slow[i]);
    }
    cr_assert(hx_wait_exit(&d, 10.0 * hx_slow()),
              "still running after the drain");
    cr_assert_eq(d.exit_status, 0, "exit status %d (signal %d)", d.exit_status,
                 d.term_signal);
    log = hx_log(&d);
    cr_assert(strstr(log, "drained: no request in flight") != NULL, "%s", log);
    free(log);
    hx_expect_free(&ex);
    free(qc);
}

/*
 * Connections the kernel completed before the signal but the daemon had
 * not accepted yet wait in the listen backlog; their clients' connect()
 * succeeded and they may have sent a whole request.  Quiescing must not
 * reset them.  With one worker thread busy on a large answer (the half
 * car with two 30 000-point curves, about 0.1 s of CPU), BACKLOG_N
 * connections are opened and sent a request, and SIGTERM follows at once:
 * every one of them is answered in full, as is the large request.
 */
#define BACKLOG_N 8
Test(http_drain, connections_in_the_backlog_at_sigterm_are_answered,
     .fini = hx_cleanup, .timeout = 120)
{
    struct hx_daemon d;
    struct hx_expect ex;
    struct hx_resp r;
    json_t *big = hx_request(hx_half_car(), 0.01, 1.0, 10.0);
    char *qc = quarter_car_request(), *bigdoc, *raw;
    int heavy, fd[BACKLOG_N];
    size_t len;
    bool closed;

    json_object_set_new(big, "curves",
                        json_pack("{s:{s:f, s:f, s:i}, s:{s:f, s:f, s:i}}",
                                  "b_over_v", "min", 0.005, "max", 1.0,
                                  "points", 30000, "speed", "min", 2.0, "max",
                                  40.0, "points", 60000));
    bigdoc = hx_dump_free(big);
    hx_expect_compute(qc, &ex);
    hx_start(&d, HX_FLAGS("--drain-seconds", "60", "--threads", "1"));
    heavy = hx_connect(d.port);
    cr_assert_geq(heavy, 0, "connect: %s", strerror(errno));
    send_request(heavy, bigdoc);
    hx_sleep_ms(50); /* the one worker thread is computing it */
    for (size_t i = 0; i < BACKLOG_N; i++) {
        fd[i] = hx_connect(d.port);
        cr_assert_geq(fd[i], 0, "connect: %s", strerror(errno));
        send_request(fd[i], qc);
    }
    hx_signal(&d, SIGTERM);

    raw = hx_raw_read(heavy, 60.0 * hx_slow(), 1, &len, &closed);
    cr_assert_gt(hx_parse_response(raw, len, false, &r), 0,
                 "the large request got no complete answer (%zu bytes)", len);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    hx_resp_free(&r);
    free(raw);
    close(heavy);
    for (size_t i = 0; i < BACKLOG_N; i++) {
        expect_answer(fd[i], &ex, CONN_EITHER, "connection in the backlog", i);
        close(fd[i]);
    }
    cr_assert(hx_wait_exit(&d, 30.0 * hx_slow()),
              "still running after the drain");
    cr_assert_eq(d.exit_status, 0, "exit status %d (signal %d)", d.exit_status,
                 d.term_signal);
    hx_expect_free(&ex);
    free(bigdoc);
    free(qc);
}

Test(http_drain, a_request_that_never_finishes_waits_drain_seconds_only,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    CURL *ka = curl_easy_init();
    char *qc = quarter_car_request(), *raw, *log;
    size_t len;
    bool closed;
    double t0, took;
    int fd;

    cr_assert_not_null(ka);
    hx_start(&d, HX_FLAGS("--drain-seconds", "1"));
    fd = start_slow_request(&d, qc);
    wait_inflight(ka, d.port, 2);
    curl_easy_cleanup(ka);

    t0 = hx_now();
    hx_signal(&d, SIGTERM);
    cr_assert(hx_wait_exit(&d, 5.0 * hx_slow()), "still running after SIGTERM");
    took = hx_now() - t0;
    cr_assert_eq(d.exit_status, 0, "exit status %d (signal %d)", d.exit_status,
                 d.term_signal);
    cr_assert_geq(took, 0.9, "exited after %.2f s: it did not wait", took);
    cr_assert_lt(took, 1.0 + 2.0 * hx_slow(),
                 "exited after %.2f s, drain-seconds is 1", took);
    log = hx_log(&d);
    cr_assert(strstr(log, "drain time is up with 1 requests in flight") != NULL,
              "%s", log);
    free(log);
    /* The abandoned request's connection is closed, unanswered. */
    raw = hx_raw_read(fd, 2.0 * hx_slow(), 0, &len, &closed);
    cr_assert(closed, "the connection outlived the daemon");
    cr_assert_eq(len, 0, "an answer came: %s", raw);
    free(raw);
    close(fd);
    free(qc);
}

Test(http_drain, sigint_drains_an_idle_daemon_at_once, .fini = hx_cleanup,
     .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    double t0;

    hx_start(&d, HX_FLAGS("--drain-seconds", "10"));
    hx_get(&d, "/readyz", &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    t0 = hx_now();
    hx_signal(&d, SIGINT);
    cr_assert(hx_wait_exit(&d, 5.0 * hx_slow()), "still running after SIGINT");
    cr_assert_eq(d.exit_status, 0);
    cr_assert_lt(hx_now() - t0, 2.0 * hx_slow(), "an idle drain took %.2f s",
                 hx_now() - t0);
    cr_assert(hx_log_wait(&d, "signal 2: draining", 1.0));
    cr_assert(hx_log_wait(&d, "drained: no request in flight", 1.0));
}

/* SIGHUP (a supervisor, or the terminal closing) drains as SIGTERM does:
 * the request in flight is answered, the process exits 0, and the
 * request's access-log line reaches stderr before it does. */
Test(http_drain, sighup_finishes_the_request_in_flight_and_logs_it,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    CURL *ka_metrics = curl_easy_init();
    char *qc = quarter_car_request(), *raw;
    size_t len, half = strlen(qc) / 2;
    bool closed;
    json_t *line;
    int fd;

    cr_assert(ka_metrics);
    hx_start(&d, HX_FLAGS("--drain-seconds", "5"));
    fd = start_slow_request(&d, qc);
    wait_inflight(ka_metrics, d.port, 2);
    curl_easy_cleanup(ka_metrics);

    hx_signal(&d, SIGHUP);
    cr_assert(hx_log_wait(&d, "signal 1: draining", 5.0 * hx_slow()),
              "no drain in the log");
    hx_send(fd, qc + half, strlen(qc) - half);
    raw = hx_raw_read(fd, 10.0 * hx_slow(), 1, &len, &closed);
    cr_assert_gt(hx_parse_response(raw, len, false, &r), 0,
                 "the request in flight got no answer:\n%s", raw);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    hx_resp_free(&r);
    free(raw);
    close(fd);

    cr_assert(hx_wait_exit(&d, 10.0 * hx_slow()),
              "still running after the drain");
    cr_assert_eq(d.exit_status, 0, "exit status %d (signal %d)", d.exit_status,
                 d.term_signal);
    line = hx_access_log(&d, "POST", "/coefficients", 200, 0, 1.0);
    cr_assert(line != NULL, "no access-log line for the request in flight");
    json_decref(line);
    cr_assert(hx_log_wait(&d, "\"stopped\"", 1.0));
    free(qc);
}

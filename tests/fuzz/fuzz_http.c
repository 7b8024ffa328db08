/*
 * fuzz_http: libFuzzer target for the HTTP layer: the input is the raw
 * byte stream of one client connection to the real daemon (src/server/http.c on
 * libmicrohttpd), so request lines, headers, framing (Content-Length,
 * chunked, pipelining) and bodies are fuzzed together, down to the
 * handlers, the cache and the encoders.
 *
 * The daemon is started once, in-process, with one worker thread (so that
 * inputs are served in order, one at a time) and no TCP client: for each
 * input the target makes a socketpair, hands one end to the daemon
 * (http_add_connection), writes the input on the other, shuts its writing
 * side, and reads until the daemon closes.  Writing and reading alternate
 * through poll, so a long pipelined answer cannot deadlock the two.
 *
 * The half close waits until the daemon has read every byte (SIOCOUTQ is
 * 0).  libmicrohttpd 0.9.75 on edge-triggered epoll does not see an end
 * of stream that arrives together with the data, and would then keep the
 * connection until its idle timeout; arriving alone, it is seen at once,
 * so an input that leaves a request unfinished costs microseconds, not a
 * second, and every input is served the same way on every run.
 *
 * Invariants, each an abort that libFuzzer records as a crash:
 * - the daemon closes the connection within HANG_S seconds of the client's
 *   end of input (its idle timeout is 1 s): a connection it forgets is a
 *   hang;
 * - whatever it sends starts with an HTTP/1.x status line, and no answer
 *   is a 500 (see check_answers);
 * - afterwards it holds no connection and no request state (every request
 *   reached the completion callback), so nothing leaks from one input to
 *   the next.
 *
 * The engine limits are small, as in fuzz_document.c, and the body limit
 * is 4 kB so that the 413 paths are reached by short inputs.  The access
 * log goes to stderr: run with -close_fd_mask=2 (make fuzz does) to keep
 * libFuzzer's output readable; sanitizer reports still get through.
 */
#define _GNU_SOURCE /* ppoll */
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/sockios.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "server/http.h"
#include "server/message.h"
#include "server/service.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Seconds after the client's end of input by which the daemon must have
 * closed the connection, and by which it must have let go of it. */
#define HANG_S 5.0

static struct ph_service svc;
static struct ph_http *daemon_h;
/* stderr as it was before libFuzzer's -close_fd_mask=2 closed it, so that
 * die() is still heard. */
static int report_fd = 2;

static double now(void)
{
    struct timespec ts;

    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void die(const char *what)
{
    dprintf(report_fd, "fuzz_http: %s\n", what);
    abort();
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    struct ph_config cfg;
    unsigned port = 0;

    (void)argc;
    (void)argv;
    /* libFuzzer calls this before it applies -close_fd_mask. */
    report_fd = dup(2);
    if (report_fd < 0)
        report_fd = 2;
    signal(SIGPIPE, SIG_IGN);
    config_defaults(&cfg);
    /* As fuzz_document.c: no input may cost more than milliseconds. */
    cfg.limits.max_dofs = 12;
    cfg.limits.max_contacts = 6;
    cfg.limits.max_points = 64;
    cfg.limits.max_profile_points = 64;
    cfg.limits.max_irregularities = 8;
    cfg.limits.max_curve_values = 4096;
    cfg.limits.max_work = 2e5;
    cfg.max_body_bytes = 4096;
    cfg.cache_entries = 8;
    cfg.cache_bytes = 256 * 1024;
    cfg.port = 0; /* the listening socket is unused, but must bind */
    cfg.threads = 1;
    cfg.timeout = 1;
    snprintf(cfg.cors_origin, sizeof(cfg.cors_origin),
             "https://dash.example.org");
    if (service_init(&svc, &cfg, "openapi: 3.1.0\n", 15) != PH_OK)
        die("service_init");
    daemon_h = http_start(&svc, &port);
    if (daemon_h == NULL)
        die("http_start");
    return 0;
}

/* Waits until the daemon holds no connection and no request state. */
static void wait_released(void)
{
    double t0 = now();
    struct timespec tick = {0, 20 * 1000};

    while (http_open_connections(daemon_h) != 0 ||
           metrics_inflight_now(svc.metrics) != 0) {
        if (now() - t0 > HANG_S)
            die(http_open_connections(daemon_h) != 0
                    ? "the daemon kept a closed connection"
                    : "a request's state was never completed");
        nanosleep(&tick, NULL);
    }
}

/*
 * What the daemon sent must be HTTP responses, and none a 500: a client's
 * bytes are answered 4xx (libmicrohttpd's own 505 for an unknown HTTP
 * version is a client's error too).  Status lines are found at the start
 * and after a newline; no body the daemon writes holds a raw newline
 * followed by "HTTP/" except /openapi.yaml, which this daemon serves as
 * one line.
 */
static void check_answers(const char *s, size_t n)
{
    static const char S500[] = "HTTP/1.1 500 ";

    if (n > 0 && memcmp(s, "HTTP/1.", n < 7 ? n : 7) != 0)
        die("the daemon sent something that is not an HTTP response");
    for (size_t i = 0; i + sizeof(S500) - 1 <= n; i++)
        if ((i == 0 || s[i - 1] == '\n') &&
            memcmp(s + i, S500, sizeof(S500) - 1) == 0) {
            size_t k = n - i < 1500 ? n - i : 1500;

            dprintf(report_fd, "fuzz_http: the answer:\n%.*s\n", (int)k, s + i);
            die("the daemon answered a client's bytes with a 500");
        }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    struct sockaddr_in addr;
    static char seen[1 << 18]; /* the first 256 kB of the answers */
    char buf[65536];
    size_t sent = 0, got = 0;
    double start = now();
    bool wr_shut = false;
    int sv[2];

    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
        die("socketpair");
    if (fcntl(sv[0], F_SETFL, O_NONBLOCK) != 0)
        die("fcntl");
    memset(&addr, 0, sizeof(addr));
    addr.sin_family = AF_INET;
    addr.sin_port = htons(40000);
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (http_add_connection(daemon_h, sv[1], (struct sockaddr *)&addr,
                            sizeof(addr)) != 0)
        die("the daemon refused a connection");
    for (;;) {
        struct pollfd p = {sv[0], POLLIN, 0};
        ssize_t n;
        int ready;

        if (!wr_shut && sent == size) {
            int queued = 0;

            if (ioctl(sv[0], SIOCOUTQ, &queued) != 0 || queued == 0) {
                shutdown(sv[0], SHUT_WR);
                wr_shut = true;
            }
        }
        if (sent < size)
            p.events |= POLLOUT;
        /* Bounded as a whole: a daemon that stops reading, or never
         * closes, is a hang. */
        if (now() - start > HANG_S)
            die("the daemon neither took the input and closed the "
                "connection, nor stopped answering, within 5 s");
        {
            /* While the daemon is still reading, look again soon: it may
             * read without answering, which wakes no poll. */
            struct timespec wait = {
                0, sent == size && !wr_shut ? 20 * 1000 : 100 * 1000 * 1000};

            ready = ppoll(&p, 1, &wait, NULL);
        }
        if (ready < 0 && errno != EINTR)
            die("poll");
        if (p.revents & POLLOUT) {
            n = send(sv[0], data + sent, size - sent, MSG_NOSIGNAL);
            if (n > 0)
                sent += (size_t)n;
            else if (n < 0 && errno != EAGAIN && errno != EINTR)
                sent = size; /* the daemon closed: stop writing */
        }
        if (p.revents & (POLLIN | POLLHUP | POLLERR)) {
            n = recv(sv[0], buf, sizeof(buf), 0);
            if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR))
                break; /* closed, or reset */
            if (n > 0) {
                size_t room = got < sizeof(seen) ? sizeof(seen) - got : 0;
                size_t keep = (size_t)n < room ? (size_t)n : room;

                memcpy(seen + got, buf, keep);
                got += (size_t)n;
            }
        }
    }
    close(sv[0]);
    check_answers(seen, got < sizeof(seen) ? got : sizeof(seen));
    wait_released();
    return 0;
}

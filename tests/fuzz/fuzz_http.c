/*
 * fuzz_http: libFuzzer target for the HTTP layer: the input is the raw
 * byte stream of one client connection to the real daemon (src/server/http.c on
 * libmicrohttpd), so request lines, headers, framing (Content-Length,
 * chunked, pipelining) and bodies are fuzzed together, down to the
 * handlers, the cache and the encoders.
 *
 * The daemon is started once, in-process, with one worker thread (so that
 * inputs are served in order, one at a time) and no TCP client: for each
 * input the target makes a socketpair, writes the whole input into one
 * end, hands the other to the daemon (http_add_connection), shuts its
 * writing side once the daemon has read every byte, and reads until the
 * daemon closes.
 *
 * The half close waits for the daemon's reads (SIOCINQ, on a duplicate of
 * the daemon's end, is 0).  libmicrohttpd 0.9.75 on edge-triggered epoll
 * does not see an end of stream that arrives together with the data, and
 * would then keep the connection until its idle timeout; arriving alone,
 * it is seen at once, so an input that leaves a request unfinished costs
 * microseconds, not a second.  The input is written before the daemon
 * has the socket, so it reads the input the same way on every run.
 *
 * No wait sleeps for a fixed time: the target's end is in an
 * edge-triggered epoll set, which wakes it when the daemon has read (its
 * reads free the send buffer: EPOLLOUT), answered or closed, and the only
 * timeout is the HANG_S bound.  After its close the daemon counts the
 * connection out within microseconds; wait_released yields until then.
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
 * log goes to stderr, batched by the daemon's log sink (so a replay
 * prints it a moment after libFuzzer's lines): run with -close_fd_mask=2
 * (make fuzz does) to keep libFuzzer's output readable; sanitizer reports
 * still get through.
 */
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/sockios.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include "server/http.h"
#include "server/log.h"
#include "server/message.h"
#include "server/service.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Seconds after the client's end of input by which the daemon must have
 * closed the connection, and by which it must have let go of it. */
#define HANG_S 5.0

static struct ph_service svc;
static struct ph_http *daemon_h;
/* The epoll instance that waits on the client's end of each input, and
 * the address every connection comes from. */
static int ep = -1;
static struct sockaddr_in addr;
/* The daemon's end of the current input, or -1 (see setsockopt). */
static atomic_int daemon_fd = -1;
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
    log_flush();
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
    /* The daemon's lines are batched (one write every 50 ms, not one a
     * line), and flushed at exit and before an abort of this file's. */
    if (log_start(2))
        atexit(log_flush);
    daemon_h = http_start(&svc, &port);
    if (daemon_h == NULL)
        die("http_start");
    ep = epoll_create1(EPOLL_CLOEXEC);
    if (ep < 0)
        die("epoll_create1");
    addr.sin_family = AF_INET;
    addr.sin_port = htons(40000);
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    return 0;
}

/* Waits until the daemon holds no connection and no request state.  It
 * shuts a connection down before it counts it out, so this is a few
 * microseconds of yielding to its thread, not a sleep. */
static void wait_released(void)
{
    double t0 = now();

    while (http_open_connections(daemon_h) != 0 ||
           metrics_inflight_now(svc.metrics) != 0) {
        if (now() - t0 > HANG_S)
            die(http_open_connections(daemon_h) != 0
                    ? "the daemon kept a closed connection"
                    : "a request's state was never completed");
        sched_yield();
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

/* Sends what the socket takes of the input. */
static void send_some(int fd, const uint8_t *data, size_t size, size_t *sent)
{
    while (*sent < size) {
        ssize_t n = send(fd, data + *sent, size - *sent, MSG_NOSIGNAL);

        if (n > 0)
            *sent += (size_t)n;
        else if (n < 0 && errno == EINTR)
            continue;
        else if (n < 0 && errno == EAGAIN)
            return; /* full: EPOLLOUT will say when to go on */
        else
            *sent = size; /* the daemon closed: stop writing */
    }
}

/* Reads what is there; whether the daemon has closed (or reset) its end.
 * A short read leaves the socket empty, and what arrives later wakes
 * epoll again, unless the end of stream was already there (hup). */
static bool recv_some(int fd, char *seen, size_t cap, size_t *got, bool hup)
{
    static char sink[65536]; /* the answers past seen */

    for (;;) {
        bool in_seen = *got < cap;
        size_t room = in_seen ? cap - *got : sizeof(sink);
        ssize_t n = recv(fd, in_seen ? seen + *got : sink, room, 0);

        if (n > 0) {
            *got += (size_t)n;
            if ((size_t)n < room && !hup)
                return false;
        } else if (n < 0 && errno == EINTR) {
            continue;
        } else {
            return n == 0 || errno != EAGAIN;
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char seen[1 << 18]; /* the first 256 kB of the answers */
    struct epoll_event ev = {EPOLLIN | EPOLLOUT | EPOLLRDHUP | EPOLLET, {0}};
    size_t sent = 0, got = 0;
    double end = now() + HANG_S;
    bool wr_shut = false;
    int sv[2], peer;

    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0,
                   sv) != 0)
        die("socketpair");
    /* The daemon's end, kept to ask how much of the input it has not read
     * yet (SIOCINQ); the daemon closes its descriptor, and this one keeps
     * the socket until the input is done. */
    peer = fcntl(sv[1], F_DUPFD_CLOEXEC, 0);
    if (peer < 0)
        die("dup");
    /* All of it before the daemon has its end: it reads the input whole
     * (up to its buffer) the same way on every run. */
    send_some(sv[0], data, size, &sent);
    if (epoll_ctl(ep, EPOLL_CTL_ADD, sv[0], &ev) != 0)
        die("epoll_ctl");
    atomic_store(&daemon_fd, sv[1]);
    if (http_add_connection(daemon_h, sv[1], (const struct sockaddr *)&addr,
                            sizeof(addr)) != 0)
        die("the daemon refused a connection");
    for (;;) {
        int ms = (int)((end - now()) * 1e3), n;

        /* Bounded as a whole: a daemon that stops reading, or never
         * closes, is a hang. */
        if (ms < 0)
            die("the daemon neither took the input and closed the "
                "connection, nor stopped answering, within 5 s");
        /* Edge-triggered, so each wake-up is news: the daemon has read
         * (which frees send buffer: EPOLLOUT), answered or closed. */
        n = epoll_wait(ep, &ev, 1, ms);
        if (n < 0 && errno != EINTR)
            die("epoll_wait");
        if (n <= 0)
            continue;
        send_some(sv[0], data, size, &sent);
        if (!wr_shut && sent == size) {
            int unread = 0;

            if (ioctl(peer, SIOCINQ, &unread) != 0 || unread == 0) {
                shutdown(sv[0], SHUT_WR);
                wr_shut = true;
            }
        }
        if ((ev.events & (EPOLLIN | EPOLLRDHUP | EPOLLHUP | EPOLLERR)) &&
            recv_some(sv[0], seen, sizeof(seen), &got,
                      ev.events & (EPOLLRDHUP | EPOLLHUP | EPOLLERR)))
            break;
    }
    close(sv[0]); /* which also takes it out of ep */
    close(peer);
    check_answers(seen, got < sizeof(seen) ? got : sizeof(seen));
    wait_released();
    atomic_store(&daemon_fd, -1);
    return 0;
}

/*
 * libmicrohttpd 0.9.75 sets TCP_NODELAY and TCP_CORK around every answer
 * on a connection it did not accept itself.  On a Unix socket Linux
 * answers EOPNOTSUPP, which it takes for the failure of a TCP socket: it
 * logs three warnings an answer, about a sixth of the time of an input,
 * and none of it potholed's.  On the daemon's end of the current input
 * those two options succeed here without a system call, as on the real
 * daemon's TCP sockets; a Unix socket has no Nagle delay and no cork to
 * set.  Every other call goes to the kernel.
 */
int setsockopt(int fd, int level, int name, const void *val, socklen_t len)
{
    if (level == IPPROTO_TCP && (name == TCP_NODELAY || name == TCP_CORK) &&
        fd == atomic_load(&daemon_fd) && fd >= 0)
        return 0;
    return (int)syscall(SYS_setsockopt, fd, level, name, val, len);
}

/*
 * test_keepalive_load: 256 keep-alive clients on two I/O threads, each
 * sending its next request as soon as its answer is in (what wrk does).
 * libmicrohttpd 0.9.75's epoll loop calls epoll_wait a second time, with
 * the same timeout, whenever the first call returned exactly its
 * MAX_EVENTS (128) events: a thread whose 128 connections all had a
 * request at once then blocked with them unread until an event or the
 * timeout came, and with every client waiting none came.  On epoll the
 * daemon stalled within a few thousand requests (with --timeout 3600, for
 * good); on poll(2) all 40,000 are answered.  The bound below is a hang
 * detector, seconds where the run takes about two.
 */
#include <criterion/criterion.h>
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "harness.h"

#define CLIENTS  256
#define REQUESTS 40000

static const char GET[] = "GET /livez HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";

/* Bytes of one whole answer to GET: measured on the first one. */
static size_t answer_len;

Test(keepalive_load, two_threads_answer_256_clients_that_always_have_a_request,
     .fini = hx_cleanup, .timeout = 180)
{
    struct hx_daemon d;
    struct pollfd p[CLIENTS];
    size_t got[CLIENTS] = {0}, answered = 0, sent = 0;
    double t0, limit = 60.0 * hx_slow();
    char buf[65536];

    hx_raise_nofile();
    hx_start(&d, HX_FLAGS("--threads", "2", "--per-ip-connection-limit", "512",
                          "--timeout", "3600"));
    {
        /* The length of one answer (they are all alike: no Date varies in
         * length, the body is fixed). */
        int fd = hx_connect(d.port);
        bool closed;
        char *raw;

        hx_send_str(fd, GET);
        raw = hx_raw_read(fd, 10.0 * hx_slow(), 1, &answer_len, &closed);
        cr_assert(strncmp(raw, "HTTP/1.1 200", 12) == 0, "%s", raw);
        free(raw);
        close(fd);
    }
    for (size_t i = 0; i < CLIENTS; i++) {
        int fd = hx_connect(d.port);

        cr_assert_geq(fd, 0, "connect %zu: %s", i, strerror(errno));
        p[i] = (struct pollfd){.fd = fd, .events = POLLIN};
    }
    for (size_t i = 0; i < CLIENTS; i++, sent++)
        hx_send_str(p[i].fd, GET);
    t0 = hx_now();
    while (answered < REQUESTS && hx_now() - t0 < limit) {
        int n = poll(p, CLIENTS, 1000);

        cr_assert_geq(n, 0, "poll: %s", strerror(errno));
        for (size_t i = 0; i < CLIENTS && n > 0; i++) {
            ssize_t k;

            if (p[i].revents == 0)
                continue;
            n--;
            k = recv(p[i].fd, buf, sizeof(buf), MSG_DONTWAIT);
            cr_assert_gt(k, 0, "client %zu: the daemon closed (%s)", i,
                         k < 0 ? strerror(errno) : "end of file");
            got[i] += (size_t)k;
            /* One request at a time on each: the next goes out when the
             * answer is whole. */
            while (got[i] >= answer_len) {
                got[i] -= answer_len;
                answered++;
                if (sent < REQUESTS) {
                    hx_send_str(p[i].fd, GET);
                    sent++;
                }
            }
        }
    }
    cr_log_info("%zu of %d answered in %.1f s", answered, REQUESTS,
                hx_now() - t0);
    cr_assert_eq(answered, REQUESTS,
                 "the daemon stalled: %zu of %d answered in %.0f s", answered,
                 REQUESTS, limit);
    for (size_t i = 0; i < CLIENTS; i++)
        close(p[i].fd);
    hx_stop(&d, 10.0);
}

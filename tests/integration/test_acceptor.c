/*
 * test_acceptor: src/server/acceptor.c with a libmicrohttpd pool of two
 * threads, as src/server/http.c starts it.  16 connections waiting together
 * are handed 8 and 8 to the two workers (libmicrohttpd's own accept gives up
 * to ten in a row to one thread): the test reads the worker each connection
 * was given to (MHD_CONNECTION_INFO_DAEMON, in the notify callback), which is
 * the acceptor's hand-out and does not depend on which thread the scheduler
 * runs first, and each connection is then served; the port is the one bound;
 * the stopped acceptor leaves the socket listening with its backlog, and a
 * connection made then is not served until someone accepts it.
 */
#include <arpa/inet.h>
#include <criterion/criterion.h>
#include <errno.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "../integration/harness.h"
#include "server/acceptor.h"

#define CONNECTIONS 16

static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
/* The workers connections were handed to, how many each got, and how many
 * of each descriptor parity each got. */
static const struct MHD_Daemon *workers[4];
static int counts[4], parity[4][2], nworkers;

/* Records the worker a new connection was given to (its assignment, made
 * when the acceptor added it, whichever thread runs first). */
static void note_worker(void *cls, struct MHD_Connection *c,
                        void **socket_context,
                        enum MHD_ConnectionNotificationCode toe)
{
    const union MHD_ConnectionInfo *info, *fdi;
    int i;

    (void)cls;
    (void)socket_context;
    if (toe != MHD_CONNECTION_NOTIFY_STARTED)
        return;
    info = MHD_get_connection_info(c, MHD_CONNECTION_INFO_DAEMON);
    fdi = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
    if (info == NULL || fdi == NULL)
        return;
    pthread_mutex_lock(&mu);
    for (i = 0; i < nworkers && workers[i] != info->daemon; i++)
        ;
    if (i == nworkers && nworkers < 4)
        workers[nworkers++] = info->daemon;
    if (i < 4) {
        counts[i]++;
        parity[i][fdi->connect_fd % 2]++;
    }
    pthread_mutex_unlock(&mu);
}

static enum MHD_Result answer_ok(void *cls, struct MHD_Connection *c,
                                 const char *url, const char *method,
                                 const char *version, const char *upload_data,
                                 size_t *upload_data_size, void **con_cls)
{
    static const char OK[] = "ok";
    struct MHD_Response *r;
    enum MHD_Result ret;

    (void)cls;
    (void)url;
    (void)method;
    (void)version;
    (void)upload_data;
    (void)upload_data_size;
    if (*con_cls == NULL) { /* headers only: answer on the next call */
        *con_cls = (void *)1;
        return MHD_YES;
    }
    r = MHD_create_response_from_buffer(sizeof(OK) - 1, (void *)OK,
                                        MHD_RESPMEM_PERSISTENT);
    ret = MHD_queue_response(c, MHD_HTTP_OK, r);
    MHD_destroy_response(r);
    return ret;
}

static struct MHD_Daemon *pool_of_two(void)
{
    struct MHD_Daemon *d = MHD_start_daemon(
        MHD_USE_EPOLL_INTERNAL_THREAD | MHD_USE_ITC | MHD_USE_NO_LISTEN_SOCKET,
        0, NULL, NULL, answer_ok, NULL, MHD_OPTION_THREAD_POOL_SIZE,
        (unsigned int)2, MHD_OPTION_CONNECTION_TIMEOUT, (unsigned int)10,
        MHD_OPTION_NOTIFY_CONNECTION, note_worker, NULL, MHD_OPTION_END);

    cr_assert_not_null(d);
    return d;
}

static int listen_loopback(unsigned *port)
{
    struct sockaddr_in a;
    int fd;

    memset(&a, 0, sizeof(a));
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    fd = acceptor_listen(&a, 64, port);
    cr_assert_geq(fd, 0);
    cr_assert_gt(*port, 0u);
    return fd;
}

/* A connected socket to 127.0.0.1:port (the harness's raw TCP). */
static int connect_to(unsigned port)
{
    int fd = hx_connect(port);

    cr_assert_geq(fd, 0, "connect: %s", strerror(errno));
    return fd;
}

/* Sends one GET and reads until the answer's body "ok" has come (5 s). */
static void get_ok(int fd)
{
    static const char REQ[] = "GET / HTTP/1.1\r\nHost: t\r\n\r\n";
    char buf[512];
    size_t got = 0;

    cr_assert_eq(write(fd, REQ, sizeof(REQ) - 1), (ssize_t)(sizeof(REQ) - 1));
    while (got < sizeof(buf) - 1) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        ssize_t n;

        cr_assert_eq(poll(&p, 1, 5000), 1, "no answer within 5 s");
        n = read(fd, buf + got, sizeof(buf) - 1 - got);
        cr_assert_gt(n, 0);
        got += (size_t)n;
        buf[got] = '\0';
        if (strstr(buf, "\r\n\r\nok") != NULL)
            return;
    }
    cr_assert_fail("no \"ok\" in the answer: %s", buf);
}

Test(acceptor, connections_opened_together_are_spread_evenly)
{
    unsigned port;
    int lfd = listen_loopback(&port), fds[CONNECTIONS];
    struct MHD_Daemon *d = pool_of_two();
    struct acceptor *a;

    /* All connected before the acceptor starts, as a burst waits in the
     * backlog: this process's own client descriptors cannot then fall
     * between the accepted ones. */
    for (int i = 0; i < CONNECTIONS; i++)
        fds[i] = connect_to(port);
    a = acceptor_start(lfd, d);
    cr_assert_not_null(a);
    for (int i = 0; i < CONNECTIONS; i++)
        get_ok(fds[i]);
    /* Every connection has been served, so every one has been given to a
     * worker and noted.  What spreads them is that each goes to the worker
     * its descriptor selects (its number modulo the pool): one worker gets
     * every even descriptor, the other every odd one.  That is asserted
     * exactly; how even the split is then follows from the numbers the
     * kernel gave the burst (consecutive, unless another descriptor of the
     * process was freed meanwhile), which no test controls, so it is
     * bounded, not pinned. */
    cr_assert_eq(nworkers, 2, "connections given to %d workers", nworkers);
    cr_assert_eq(counts[0] + counts[1], CONNECTIONS);
    cr_assert(parity[0][0] == 0 || parity[0][1] == 0,
              "worker 1 got %d even and %d odd descriptors", parity[0][0],
              parity[0][1]);
    cr_assert(parity[1][0] == 0 || parity[1][1] == 0,
              "worker 2 got %d even and %d odd descriptors", parity[1][0],
              parity[1][1]);
    cr_assert_geq(counts[0], CONNECTIONS / 2 - 2, "split %d to %d", counts[0],
                  counts[1]);
    cr_assert_geq(counts[1], CONNECTIONS / 2 - 2, "split %d to %d", counts[0],
                  counts[1]);
    for (int i = 0; i < CONNECTIONS; i++)
        close(fds[i]);
    acceptor_stop(a);
    MHD_stop_daemon(d);
    close(lfd);
}

Test(acceptor, stopped_it_leaves_the_backlog_waiting)
{
    unsigned port;
    int lfd = listen_loopback(&port), fd, late;
    struct MHD_Daemon *d = pool_of_two();
    struct acceptor *a = acceptor_start(lfd, d);
    struct pollfd p;

    cr_assert_not_null(a);
    fd = connect_to(port);
    get_ok(fd);
    acceptor_stop(a);
    /* The kernel completes the connection into the backlog; nobody
     * accepts it, so its request is not answered... */
    late = connect_to(port);
    cr_assert_eq(write(late, "GET / HTTP/1.1\r\nHost: t\r\n\r\n", 27), 27);
    p = (struct pollfd){.fd = late, .events = POLLIN};
    cr_assert_eq(poll(&p, 1, 300), 0, "answered with no acceptor");
    /* ...until it is taken from the backlog, as http_quiesce does. */
    cr_assert_eq(poll(&(struct pollfd){.fd = lfd, .events = POLLIN}, 1, 0), 1);
    cr_assert_eq(acceptor_take(lfd, d, 1), 0, "nothing taken from the backlog");
    p = (struct pollfd){.fd = late, .events = POLLIN};
    cr_assert_eq(poll(&p, 1, 5000), 1, "not answered once added");
    close(late);
    close(fd);
    MHD_stop_daemon(d);
    close(lfd);
}

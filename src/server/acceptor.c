/*
 * acceptor: see src/server/acceptor.h.
 */
#define _GNU_SOURCE /* accept4, pipe2 */

#include "server/acceptor.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <unistd.h>

/* Connections accepted per wake-up before polling again. */
#define ACCEPT_BATCH 64
/* How long to wait when the process is out of descriptors or memory. */
#define RETRY_MS 50

struct acceptor {
    int fd;
    int stop[2]; /* a pipe: a byte in it, or its closing, stops the thread */
    acceptor_hand *hand;
    void *cls;
    pthread_t thread;
};

int acceptor_listen(const struct sockaddr_in *addr, int backlog, unsigned *port)
{
    struct sockaddr_in got;
    socklen_t len = sizeof(got);
    int on = 1, e;
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);

    if (fd < 0)
        return -1;
    if (setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof(on)) != 0 ||
        bind(fd, (const struct sockaddr *)addr, sizeof(*addr)) != 0 ||
        listen(fd, backlog) != 0 ||
        getsockname(fd, (struct sockaddr *)&got, &len) != 0) {
        e = errno;
        close(fd);
        errno = e;
        return -1;
    }
    *port = ntohs(got.sin_port);
    return fd;
}

/* The plain hand-off.  libmicrohttpd closes c itself when it refuses it
 * (all workers at their connection limit, or the per-IP limit). */
static void to_mhd(void *cls, int c, const struct sockaddr *sa, socklen_t len)
{
    MHD_add_connection(cls, c, sa, len);
}

int acceptor_take(int fd, struct MHD_Daemon *d, size_t max)
{
    return acceptor_take_to(fd, to_mhd, d, max);
}

int acceptor_take_to(int fd, acceptor_hand *hand, void *cls, size_t max)
{
    for (size_t n = 0; n < max; n++) {
        struct sockaddr_storage sa;
        socklen_t len = sizeof(sa);
        int c = accept4(fd, (struct sockaddr *)&sa, &len,
                        SOCK_NONBLOCK | SOCK_CLOEXEC);

        if (c < 0) {
            if (errno == EINTR || errno == ECONNABORTED)
                continue;
            return errno; /* EAGAIN: the backlog is empty */
        }
        hand(cls, c, (struct sockaddr *)&sa, len);
    }
    return 0;
}

static void *accept_loop(void *arg)
{
    struct acceptor *a = arg;
    struct pollfd p[2] = {{.fd = a->fd, .events = POLLIN},
                          {.fd = a->stop[0], .events = POLLIN}};
    int timeout = -1;

    for (;;) {
        int r = poll(p, 2, timeout), e;

        if (r < 0 && errno != EINTR)
            break;
        if (r > 0 && p[1].revents != 0)
            break;
        e = acceptor_take_to(a->fd, a->hand, a->cls, ACCEPT_BATCH);
        /* Out of descriptors or memory: the connection stays in the
         * backlog, and accepting again at once would spin, so wait on
         * the stop pipe alone for a while. */
        timeout = e == EMFILE || e == ENFILE || e == ENOBUFS || e == ENOMEM
                      ? RETRY_MS
                      : -1;
        p[0].events = timeout < 0 ? POLLIN : 0;
    }
    return NULL;
}

struct acceptor *acceptor_start(int fd, struct MHD_Daemon *d)
{
    return acceptor_start_to(fd, to_mhd, d);
}

struct acceptor *acceptor_start_to(int fd, acceptor_hand *hand, void *cls)
{
    struct acceptor *a = calloc(1, sizeof(*a));

    if (a == NULL)
        return NULL;
    a->fd = fd;
    a->hand = hand;
    a->cls = cls;
    if (pipe2(a->stop, O_CLOEXEC) != 0) {
        free(a);
        return NULL;
    }
    if (pthread_create(&a->thread, NULL, accept_loop, a) != 0) {
        close(a->stop[0]);
        close(a->stop[1]);
        free(a);
        return NULL;
    }
    return a;
}

void acceptor_stop(struct acceptor *a)
{
    if (a == NULL)
        return;
    close(a->stop[1]); /* the read end sees end of file */
    pthread_join(a->thread, NULL);
    close(a->stop[0]);
    free(a);
}

/*
 * connections: the registry of open connections and its reaper thread,
 * which keep --connection-limit and --timeout where libmicrohttpd 0.9.75
 * cannot (see http_internal.h).
 */
#include "server/http_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <unistd.h>

#include "server/log.h"

void registry_init(struct ph_http *h)
{
    pthread_condattr_t ca;

    pthread_mutex_init(&h->lock, NULL);
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&h->wake, &ca);
    pthread_condattr_destroy(&ca);
}

/* Frees what http_start made besides the daemon. */
void registry_free(struct ph_http *h)
{
    pthread_cond_destroy(&h->wake);
    pthread_mutex_destroy(&h->lock);
    free(h);
}

/* Under the lock: keeps a duplicate of fd, which libmicrohttpd is about
 * to close, for the lingerer (http_internal.h). */
static void linger_add(struct ph_http *h, int fd)
{
    int d;

    if (h->nlingering >= LINGER_MAX || !h->lingerer_started || h->stopping)
        return; /* closed at once */
    d = fcntl(fd, F_DUPFD_CLOEXEC, 0);
    if (d < 0)
        return;
    shutdown(d, SHUT_WR); /* the answer is all queued: the client sees EOF */
    h->lingering[h->nlingering++] =
        (struct lingering){.fd = d,
                           .until_ms = now_ms() + LINGER_MS,
                           .left = LINGER_BYTES(h->svc->cfg.max_body_bytes)};
}

/* Reads and drops what is waiting on l; whether l is done with (end of
 * file, an error, its time or its bytes used up). */
static bool linger_drain(struct lingering *l, long long t)
{
    static char sink[65536]; /* the lingerer's alone */

    if (t >= l->until_ms)
        return true;
    for (;;) {
        ssize_t n = recv(l->fd, sink, sizeof(sink), MSG_DONTWAIT);

        if (n > 0) {
            if ((size_t)n >= l->left)
                return true;
            l->left -= (size_t)n;
            continue;
        }
        if (n < 0 && errno == EINTR)
            continue;
        return n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK);
    }
}

static void *lingerer_main(void *arg)
{
    struct ph_http *h = arg;
    struct pollfd p[LINGER_MAX];

    pthread_mutex_lock(&h->lock);
    while (!h->stopping) {
        size_t n = h->nlingering;
        long long t;

        for (size_t i = 0; i < n; i++)
            p[i] = (struct pollfd){.fd = h->lingering[i].fd, .events = POLLIN};
        pthread_mutex_unlock(&h->lock);
        /* New entries wait for the next round: 50 ms at most. */
        poll(p, n, 50);
        t = now_ms();
        pthread_mutex_lock(&h->lock);
        /* Only this thread removes entries, and in reverse order the
         * swap below moves an entry already looked at (or a new one). */
        for (size_t i = n; i-- > 0;) {
            struct lingering *l = &h->lingering[i];

            if (t < l->until_ms && p[i].revents == 0)
                continue;
            if (linger_drain(l, t)) {
                close(l->fd);
                *l = h->lingering[--h->nlingering];
            }
        }
    }
    for (size_t i = 0; i < h->nlingering; i++)
        close(h->lingering[i].fd);
    h->nlingering = 0;
    pthread_mutex_unlock(&h->lock);
    return NULL;
}

void on_connection(void *cls, struct MHD_Connection *c, void **socket_context,
                   enum MHD_ConnectionNotificationCode toe)
{
    struct ph_http *h = cls;
    struct conn *k = *socket_context;

    if (toe == MHD_CONNECTION_NOTIFY_CLOSED) {
        if (k == NULL)
            return;
        pthread_mutex_lock(&h->lock);
        if (k->prev != NULL)
            k->prev->next = k->next;
        else
            h->conns = k->next;
        if (k->next != NULL)
            k->next->prev = k->prev;
        h->nconns--;
        if (atomic_load(&k->linger))
            linger_add(h, k->fd);
        pthread_mutex_unlock(&h->lock);
        free(k);
        *socket_context = NULL;
        return;
    }
    {
        const union MHD_ConnectionInfo *info =
            MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
        bool over;

        if (info == NULL || (k = calloc(1, sizeof(*k))) == NULL)
            return; /* unregistered: only libmicrohttpd's limits apply */
        k->fd = info->connect_fd;
        atomic_init(&k->since_ms, now_ms());
        pthread_mutex_lock(&h->lock);
        over = h->nconns >= h->svc->cfg.connection_limit;
        if (!over) {
            k->next = h->conns;
            if (h->conns != NULL)
                h->conns->prev = k;
            h->conns = k;
            h->nconns++;
        }
        pthread_mutex_unlock(&h->lock);
        if (over) {
            /* libmicrohttpd sees the end of the stream and closes it,
             * unanswered, before reading anything. */
            shutdown(k->fd, SHUT_RDWR);
            free(k);
            log_message("warning", "connection limit (--connection-limit) "
                                   "reached: a new connection is closed");
            return;
        }
        *socket_context = k;
    }
}

static void *reaper_main(void *arg)
{
    struct ph_http *h = arg;
    long long limit_ms = (long long)h->svc->cfg.timeout * 1000;

    pthread_mutex_lock(&h->lock);
    while (!h->stopping) {
        long long t = now_ms();
        struct timespec until;
        size_t cut = 0;

        for (struct conn *k = h->conns; k != NULL; k = k->next) {
            long long since = atomic_load(&k->since_ms);

            if (!k->cut && since != 0 && t - since > limit_ms) {
                shutdown(k->fd, SHUT_RDWR);
                k->cut = true;
                cut++;
            }
        }
        if (cut > 0) {
            pthread_mutex_unlock(&h->lock);
            log_message("warning",
                        "closed %zu connection(s) whose request took longer "
                        "than --timeout (%zu s) to arrive",
                        cut, h->svc->cfg.timeout);
            pthread_mutex_lock(&h->lock);
        }
        clock_gettime(CLOCK_MONOTONIC, &until);
        until.tv_nsec += REAPER_PERIOD_MS * 1000000L;
        if (until.tv_nsec >= 1000000000L) {
            until.tv_sec++;
            until.tv_nsec -= 1000000000L;
        }
        if (!h->stopping)
            pthread_cond_timedwait(&h->wake, &h->lock, &until);
    }
    pthread_mutex_unlock(&h->lock);
    return NULL;
}

ph_status reaper_start(struct ph_http *h)
{
    if (pthread_create(&h->reaper, NULL, reaper_main, h) != 0)
        return PH_E_INTERNAL;
    h->reaper_started = true;
    /* Without the lingerer, connections close at once, as before. */
    pthread_mutex_lock(&h->lock);
    h->lingerer_started =
        pthread_create(&h->lingerer, NULL, lingerer_main, h) == 0;
    pthread_mutex_unlock(&h->lock);
    return PH_OK;
}

void reaper_stop(struct ph_http *h)
{
    if (!h->reaper_started)
        return;
    pthread_mutex_lock(&h->lock);
    h->stopping = true;
    pthread_cond_signal(&h->wake);
    pthread_mutex_unlock(&h->lock);
    pthread_join(h->reaper, NULL);
    h->reaper_started = false;
    if (h->lingerer_started) {
        pthread_join(h->lingerer, NULL);
        h->lingerer_started = false;
    }
}

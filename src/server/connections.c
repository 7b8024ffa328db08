/*
 * connections: the registry of open connections and its reaper thread,
 * which keep --connection-limit and --timeout where libmicrohttpd 0.9.75
 * cannot (see http_internal.h).
 */
#include "server/http_internal.h"

#include <stdlib.h>
#include <sys/socket.h>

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
}

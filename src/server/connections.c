/*
 * connections: the registry of open connections and its reaper thread,
 * which keep --connection-limit and --timeout where libmicrohttpd 0.9.75
 * cannot (see http_internal.h).
 */
#include "server/http_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "server/log.h"

bool registry_init(struct ph_http *h)
{
    pthread_condattr_t ca;
    size_t n = 16;

    /* At most --connection-limit addresses at once: a table twice that
     * size stays at most half full. */
    while (n < 2 * h->svc->cfg.connection_limit)
        n *= 2;
    h->peers = calloc(n, sizeof(*h->peers));
    h->linger_cap = h->svc->cfg.connection_limit > LINGER_MIN
                        ? h->svc->cfg.connection_limit
                        : LINGER_MIN;
    h->lingering = calloc(h->linger_cap, sizeof(*h->lingering));
    h->linger_poll = calloc(h->linger_cap, sizeof(*h->linger_poll));
    if (h->peers == NULL || h->lingering == NULL || h->linger_poll == NULL) {
        free(h->peers);
        free(h->lingering);
        free(h->linger_poll);
        return false;
    }
    h->npeers = n;
    pthread_mutex_init(&h->lock, NULL);
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&h->wake, &ca);
    pthread_condattr_destroy(&ca);
    return true;
}

/* Frees what http_start made besides the daemon. */
void registry_free(struct ph_http *h)
{
    pthread_cond_destroy(&h->wake);
    pthread_mutex_destroy(&h->lock);
    free(h->peers);
    free(h->lingering);
    free(h->linger_poll);
    free(h->byfd);
    free(h);
}

/* Closes fd after reading and dropping what has already arrived on it
 * (64 KiB at most, without waiting): closed with unread bytes, a socket
 * sends a reset, which can destroy the answer the client has not read. */
static void close_drained(int fd)
{
    static _Thread_local char sink[16384];

    for (int i = 0; i < 4; i++) {
        ssize_t n = recv(fd, sink, sizeof(sink), MSG_DONTWAIT);

        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            break;
    }
    close(fd);
}

/* Under the lock: fd (the caller's, now the lingerer's) is half-closed,
 * read and dropped until its bounds, then closed (http_internal.h).  When
 * linger_cap linger already, the oldest makes room; with no lingerer, fd
 * is closed at once, after what it holds is read. */
static void lingering_add_fd(struct ph_http *h, int fd)
{
    if (!h->lingerer_started || h->stopping) {
        shutdown(fd, SHUT_WR);
        close_drained(fd);
        return;
    }
    if (h->nlingering >= h->linger_cap) {
        size_t old = 0;

        /* Every entry lingers LINGER_MS: the soonest due came first. */
        for (size_t i = 1; i < h->nlingering; i++)
            if (h->lingering[i].until_ms < h->lingering[old].until_ms)
                old = i;
        close_drained(h->lingering[old].fd);
        h->lingering[old] = h->lingering[--h->nlingering];
    }
    shutdown(fd, SHUT_WR); /* the answer is all queued: the client sees EOF */
    h->lingering[h->nlingering++] =
        (struct lingering){.fd = fd,
                           .until_ms = now_ms() + LINGER_MS,
                           .left = LINGER_BYTES(h->svc->cfg.max_body_bytes)};
}

/* Under the lock: keeps a duplicate of fd, which libmicrohttpd is about
 * to close, for the lingerer. */
static void linger_add(struct ph_http *h, int fd)
{
    int d;

    if (!h->lingerer_started || h->stopping)
        return; /* closed at once */
    d = fcntl(fd, F_DUPFD_CLOEXEC, 0);
    if (d >= 0)
        lingering_add_fd(h, d);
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
    struct pollfd *p = h->linger_poll;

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
        /* In reverse order, the swap below moves an entry already looked
         * at (or a new one).  While this thread polled, lingering_add_fd
         * may have closed an entry to make room and moved the last into
         * its place: p[i] tells of lingering[i] only if it is still there
         * (a descriptor number given out again makes at most a needless
         * read that finds nothing). */
        for (size_t i = n; i-- > 0;) {
            struct lingering *l = &h->lingering[i];
            bool ready;

            if (i >= h->nlingering)
                continue;
            ready = p[i].fd == l->fd && p[i].revents != 0;
            if (t < l->until_ms && !ready)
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

/* ---- admission (http_internal.h) ---------------------------------------- */

/* The peer's address as 16 bytes (IPv4 mapped into IPv6; anything else,
 * such as the fuzzer's socketpair, as all zeros). */
static void peer_of(const struct sockaddr *sa, socklen_t len,
                    unsigned char out[16])
{
    memset(out, 0, 16);
    if (sa == NULL)
        return;
    if (sa->sa_family == AF_INET && len >= sizeof(struct sockaddr_in)) {
        const struct sockaddr_in *in = (const struct sockaddr_in *)sa;

        out[10] = out[11] = 0xff;
        memcpy(out + 12, &in->sin_addr, 4);
    } else if (sa->sa_family == AF_INET6 &&
               len >= sizeof(struct sockaddr_in6)) {
        memcpy(out, &((const struct sockaddr_in6 *)sa)->sin6_addr, 16);
    }
}

static size_t peer_hash(const unsigned char p[16], size_t n)
{
    size_t x = 1469598103934665603ull;

    for (int i = 0; i < 16; i++)
        x = (x ^ p[i]) * 1099511628211ull;
    return x & (n - 1);
}

/* Under the lock: the slot of p, or the empty slot where it would go. */
static struct peer_count *peer_slot(struct ph_http *h, const unsigned char *p)
{
    size_t i = peer_hash(p, h->npeers);

    while (h->peers[i].count != 0 && memcmp(h->peers[i].peer, p, 16) != 0)
        i = (i + 1) & (h->npeers - 1);
    return &h->peers[i];
}

/* Under the lock: one connection of p less; an emptied slot is filled by
 * shifting back the entries that probed past it (no tombstones). */
static void peer_drop(struct ph_http *h, const unsigned char *p)
{
    struct peer_count *e = peer_slot(h, p);
    size_t i = (size_t)(e - h->peers), j = i, mask = h->npeers - 1;

    if (e->count == 0 || --e->count > 0)
        return;
    for (;;) {
        size_t home;

        j = (j + 1) & mask;
        if (h->peers[j].count == 0)
            break;
        home = peer_hash(h->peers[j].peer, h->npeers);
        /* j's entry may move to i when its home is not in (i, j]. */
        if ((j > i && (home <= i || home > j)) ||
            (j < i && (home <= i && home > j))) {
            h->peers[i] = h->peers[j];
            h->peers[j].count = 0;
            i = j;
        }
    }
}

/* Under the lock: fd's admission ends (its close notice, or a hand-off
 * that failed). */
static void release(struct ph_http *h, int fd)
{
    if (fd < 0 || (size_t)fd >= h->nbyfd || !h->byfd[fd].live)
        return;
    h->byfd[fd].live = false;
    peer_drop(h, h->byfd[fd].peer);
    h->held--;
    metrics_connections(h->svc->metrics, -1);
}

/* Under the lock: room in byfd for fd. */
static bool byfd_room(struct ph_http *h, int fd)
{
    size_t n = h->nbyfd ? h->nbyfd : 1024;
    struct admitted *b;

    if ((size_t)fd < h->nbyfd)
        return true;
    while (n <= (size_t)fd)
        n *= 2;
    b = realloc(h->byfd, n * sizeof(*b));
    if (b == NULL)
        return false;
    memset(b + h->nbyfd, 0, (n - h->nbyfd) * sizeof(*b));
    h->byfd = b;
    h->nbyfd = n;
    return true;
}

/* Answers fd 503 overloaded and closes it by lingering, so that a client
 * that already sent its request reads the answer rather than a reset. */
static void refuse_connection(struct ph_http *h, int fd, const char *detail,
                              const char *flag)
{
    struct ph_http_reply rep = {0};
    char head[256];
    int n;
    long long t = now_ms();
    size_t refused;

    service_refuse(&rep, PH_E_OVERLOADED, detail);
    n = snprintf(head, sizeof(head),
                 "HTTP/1.1 503 Service Unavailable\r\n"
                 "Content-Type: application/problem+json\r\n"
                 "Content-Length: %zu\r\nRetry-After: 1\r\n"
                 "Connection: close\r\n\r\n",
                 rep.len);
    /* A new connection's send buffer is empty: both fit at once. */
    if (send(fd, head, (size_t)n, MSG_DONTWAIT | MSG_NOSIGNAL) == n &&
        rep.body != NULL)
        (void)send(fd, rep.body, rep.len, MSG_DONTWAIT | MSG_NOSIGNAL);
    metrics_observe(h->svc->metrics, PH_ROUTE_NONE, 503, 0.0);
    metrics_shed(h->svc->metrics, PH_SHED_CONNECTIONS);
    log_access("-", "-", 503, rep.len, 0.0, NULL, NULL);
    service_reply_free(&rep);
    pthread_mutex_lock(&h->lock);
    lingering_add_fd(h, fd);
    /* One warning a second at most, however many are refused. */
    refused = ++h->refused;
    if (t - h->warned_ms < 1000)
        refused = 0;
    else {
        h->warned_ms = t;
        h->refused = 0;
    }
    pthread_mutex_unlock(&h->lock);
    if (refused > 0)
        log_message("warning",
                    "%s reached: %zu connection(s) answered 503 and closed "
                    "since the last such warning",
                    flag, refused);
}

bool admit_one(struct ph_http *h, int fd, const struct sockaddr *sa,
               socklen_t len)
{
    const struct ph_config *cfg = &h->svc->cfg;
    unsigned char p[16];
    struct peer_count *e;
    const char *over = NULL, *flag = NULL;
    unsigned gen = 0;

    peer_of(sa, len, p);
    pthread_mutex_lock(&h->lock);
    if (!byfd_room(h, fd)) {
        pthread_mutex_unlock(&h->lock);
        close(fd);
        return false;
    }
    /* The kernel gave this number out again: whatever held it is gone. */
    release(h, fd);
    e = peer_slot(h, p);
    if (h->held >= cfg->connection_limit) {
        over = "the server holds as many connections as it may "
               "(--connection-limit): retry later";
        flag = "--connection-limit";
    } else if (e->count >= cfg->per_ip_limit) {
        over = "this address holds as many connections as one may "
               "(--per-ip-connection-limit): retry later";
        flag = "--per-ip-connection-limit";
    }
    if (over == NULL) {
        if (e->count++ == 0)
            memcpy(e->peer, p, 16);
        h->byfd[fd].live = true;
        gen = ++h->byfd[fd].gen;
        memcpy(h->byfd[fd].peer, p, 16);
        h->held++;
        metrics_connections(h->svc->metrics, 1);
    }
    pthread_mutex_unlock(&h->lock);
    if (over != NULL) {
        refuse_connection(h, fd, over, flag);
        return false;
    }
    if (MHD_add_connection(h->d, fd, sa, len) != MHD_YES) {
        /* libmicrohttpd closed fd, and another thread (the fuzzer's
         * http_add_connection beside the acceptor) may have been given
         * its number since: the generation tells. */
        pthread_mutex_lock(&h->lock);
        if (h->byfd[fd].gen == gen) /* not since admitted again */
            release(h, fd);
        pthread_mutex_unlock(&h->lock);
        return false;
    }
    return true;
}

void admit(void *cls, int fd, const struct sockaddr *sa, socklen_t len)
{
    (void)admit_one(cls, fd, sa, len);
}

void on_connection(void *cls, struct MHD_Connection *c, void **socket_context,
                   enum MHD_ConnectionNotificationCode toe)
{
    struct ph_http *h = cls;
    struct conn *k = *socket_context;
    const union MHD_ConnectionInfo *info =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);

    if (toe == MHD_CONNECTION_NOTIFY_CLOSED) {
        pthread_mutex_lock(&h->lock);
        /* libmicrohttpd's count drops right after this notice, and the
         * descriptor is closed after it: released before its number can
         * be given out again. */
        if (info != NULL)
            release(h, info->connect_fd);
        if (k != NULL) {
            if (k->prev != NULL)
                k->prev->next = k->next;
            else
                h->conns = k->next;
            if (k->next != NULL)
                k->next->prev = k->prev;
            h->nconns--;
            if (atomic_load(&k->linger))
                linger_add(h, k->fd);
        }
        pthread_mutex_unlock(&h->lock);
        free(k);
        *socket_context = NULL;
        return;
    }
    /* Admitted (admit_one) before it got here: only registered. */
    if (info == NULL || (k = calloc(1, sizeof(*k))) == NULL)
        return; /* unregistered: --timeout is libmicrohttpd's idle one */
    k->fd = info->connect_fd;
    atomic_init(&k->since_ms, now_ms());
    atomic_init(&k->sent, 0);
    pthread_mutex_lock(&h->lock);
    k->next = h->conns;
    if (h->conns != NULL)
        h->conns->prev = k;
    h->conns = k;
    h->nconns++;
    pthread_mutex_unlock(&h->lock);
    *socket_context = k;
}

void conn_sending(struct ph_http *h, struct MHD_Connection *c, bool on)
{
    struct conn *k = conn_of(c);

    if (k == NULL)
        return;
    pthread_mutex_lock(&h->lock);
    k->sending = on;
    if (on) {
        atomic_store(&k->sent, 0);
        k->window_ms = now_ms();
        k->window_sent = 0;
    }
    pthread_mutex_unlock(&h->lock);
}

/* The window of --min-send-rate, ms: long enough that a reader's pauses
 * and the socket buffers even out, short enough to cut a reader that
 * takes nothing within two. */
#define SEND_WINDOW_MS 5000

static void *reaper_main(void *arg)
{
    struct ph_http *h = arg;
    long long limit_ms = (long long)h->svc->cfg.timeout * 1000;
    size_t rate = h->svc->cfg.min_send_rate;

    pthread_mutex_lock(&h->lock);
    while (!h->stopping) {
        long long t = now_ms();
        struct timespec until;
        size_t cut = 0, slow = 0;

        for (struct conn *k = h->conns; k != NULL; k = k->next) {
            long long since = atomic_load(&k->since_ms);

            if (!k->cut && since != 0 && t - since > limit_ms) {
                shutdown(k->fd, SHUT_RDWR);
                k->cut = true;
                cut++;
            }
            if (!k->cut && k->sending && rate > 0 &&
                t - k->window_ms >= SEND_WINDOW_MS) {
                size_t sent = atomic_load(&k->sent);

                /* Bytes handed to libmicrohttpd, which takes more only as
                 * the client reads: a window's worth at the floor. */
                if (sent - k->window_sent <
                    rate * (size_t)(t - k->window_ms) / 1000) {
                    shutdown(k->fd, SHUT_RDWR);
                    k->cut = true;
                    slow++;
                } else {
                    k->window_ms = t;
                    k->window_sent = sent;
                }
            }
        }
        if (cut > 0 || slow > 0) {
            pthread_mutex_unlock(&h->lock);
            if (cut > 0)
                log_message("warning",
                            "closed %zu connection(s) whose request took "
                            "longer than --timeout (%zu s) to arrive",
                            cut, h->svc->cfg.timeout);
            if (slow > 0)
                log_message("warning",
                            "closed %zu connection(s) that read their answer "
                            "slower than --min-send-rate (%zu bytes/s over "
                            "%d s)",
                            slow, rate, SEND_WINDOW_MS / 1000);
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

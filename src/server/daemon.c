/*
 * daemon: the HTTP daemon's start and stop (libmicrohttpd with our own
 * acceptor, registry and reaper), its quiesce, and `potholed serve` as a
 * whole: server_run starts it, waits for SIGTERM, SIGINT or SIGHUP, drains
 * and stops.
 */
#include "server/daemon.h"
#include "server/batch.h"
#include "server/http_internal.h"

#include <arpa/inet.h>
#include <errno.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "server/acceptor.h"
#include "server/admin.h"
#include "server/log.h"
#include "server/pool.h"

struct ph_http *http_start(struct ph_service *svc, unsigned *port)
{
    const struct ph_config *cfg = &svc->cfg;
    struct ph_http *h = calloc(1, sizeof(*h));
    struct sockaddr_in addr;
    /* No listening socket of libmicrohttpd's: the acceptor thread spreads
     * the connections over the pool (src/server/acceptor.h).  poll, not
     * epoll: libmicrohttpd 0.9.75's epoll loop calls epoll_wait again,
     * with the same timeout, whenever one call returned exactly its
     * MAX_EVENTS (128) events, so a worker whose 128 connections all had
     * a request at once blocks in the second call with those requests
     * unread, until another event or the timeout (a burst of 256
     * keep-alive clients on two threads stalled for --timeout). */
    unsigned int flags = MHD_USE_POLL_INTERNAL_THREAD | MHD_USE_ITC |
                         MHD_USE_ERROR_LOG | MHD_USE_NO_LISTEN_SOCKET |
                         MHD_ALLOW_SUSPEND_RESUME;
    /* Out of reach (http_internal.h, admission): libmicrohttpd splits its
     * limit among the pool, and gives each worker the connections whose
     * descriptors select it, so every worker gets room for all of them,
     * and more for the few it still counts after their close notice. */
    size_t mhd_limit = cfg->threads * (cfg->connection_limit + 64);

    if (h == NULL)
        return NULL;
    log_configure(cfg->log_format);
    memset(&addr, 0, sizeof(addr));
    addr.sin_family = AF_INET;
    addr.sin_port = htons((uint16_t)cfg->port);
    if (inet_pton(AF_INET, cfg->bind, &addr.sin_addr) != 1) {
        log_message("error", "bad --bind address '%s'", cfg->bind);
        free(h);
        return NULL;
    }
    h->svc = svc;
    h->listen_fd = acceptor_listen(&addr, (int)cfg->listen_backlog, port);
    if (h->listen_fd < 0) {
        log_message("error",
                    "cannot listen on %s:%zu (in use, or not an address of "
                    "this machine?): %s",
                    cfg->bind, cfg->port, strerror(errno));
        free(h);
        return NULL;
    }
    if (!registry_init(h)) {
        log_message("error", "out of memory");
        close(h->listen_fd);
        free(h);
        return NULL;
    }
    h->pool = pool_start(cfg->workers, cfg->queue_limit);
    if (h->pool == NULL) {
        log_message("error", "cannot start the compute pool");
        close(h->listen_fd);
        registry_free(h);
        return NULL;
    }
    /* No per-address limit of libmicrohttpd's either: the admission keeps
     * --per-ip-connection-limit, with a 503. */
    h->d = MHD_start_daemon(
        flags, 0, NULL, NULL, on_request, h, MHD_OPTION_EXTERNAL_LOGGER,
        log_mhd, svc, MHD_OPTION_THREAD_POOL_SIZE, (unsigned int)cfg->threads,
        MHD_OPTION_CONNECTION_LIMIT, (unsigned int)mhd_limit,
        MHD_OPTION_CONNECTION_TIMEOUT, (unsigned int)cfg->timeout,
        MHD_OPTION_STRICT_FOR_CLIENT, (int)1, MHD_OPTION_NOTIFY_COMPLETED,
        on_completed, h, MHD_OPTION_NOTIFY_CONNECTION, on_connection, h,
        MHD_OPTION_UNESCAPE_CALLBACK, unescape, NULL, MHD_OPTION_END);
    if (h->d == NULL) {
        log_message("error", "cannot start libmicrohttpd");
        pool_stop(h->pool);
        close(h->listen_fd);
        registry_free(h);
        return NULL;
    }
    if (reaper_start(h) != PH_OK) {
        log_message("error", "cannot start the reaper thread");
        pool_stop(h->pool);
        MHD_stop_daemon(h->d);
        close(h->listen_fd);
        registry_free(h);
        return NULL;
    }
    if (cfg->admin_port != 0) {
        h->admin = admin_start(svc, &addr.sin_addr);
        if (h->admin == NULL) {
            http_stop(h);
            return NULL;
        }
    }
    h->acceptor = acceptor_start_to(h->listen_fd, admit, h);
    if (h->acceptor == NULL) {
        log_message("error", "cannot start the acceptor thread");
        http_stop(h);
        return NULL;
    }
    return h;
}

/* More than any listen backlog Linux grants (somaxconn is 4096). */
#define ADOPT_MAX 65536

void http_quiesce(struct ph_http *h)
{
    /* Once the acceptor has stopped, shutting the socket down takes it out
     * of the listening state on Linux, so new connections are refused at
     * once; it is closed in http_stop.  What already waits in the backlog
     * is taken over first. */
    if (h->acceptor == NULL)
        return;
    acceptor_stop(h->acceptor);
    h->acceptor = NULL;
    /* The kernel completed these connections before the quiesce: their
     * clients' connect() succeeded and their requests may be sent, so
     * shutting the socket down with them inside would reset them
     * unanswered.  They are served like the others. */
    acceptor_take_to(h->listen_fd, admit, h, ADOPT_MAX);
    shutdown(h->listen_fd, SHUT_RDWR);
}

int http_add_connection(struct ph_http *h, int fd, const struct sockaddr *addr,
                        socklen_t addrlen)
{
    /* Admitted as the acceptor's are; fd is closed when refused. */
    return admit_one(h, fd, addr, addrlen) ? 0 : -1;
}

unsigned http_open_connections(struct ph_http *h)
{
    const union MHD_DaemonInfo *info =
        MHD_get_daemon_info(h->d, MHD_DAEMON_INFO_CURRENT_CONNECTIONS);

    return info != NULL ? info->num_connections : 0;
}

void http_stop(struct ph_http *h)
{
    if (h == NULL)
        return;
    acceptor_stop(h->acceptor);
    h->acceptor = NULL;
    admin_stop(h->admin);
    /* Before libmicrohttpd stops: the running jobs finish and the waiting
     * ones are answered, and each resumes its connection; so do the
     * batches, cut. */
    batch_stop_all(h);
    pool_stop(h->pool);
    h->pool = NULL;
    reaper_stop(h);
    /* Its close notices still take the lock: destroyed after it. */
    MHD_stop_daemon(h->d);
    close(h->listen_fd);
    registry_free(h);
}

/* How long the open connections must have sent nothing before the drain
 * ends: a client answered just before the signal may already be sending
 * its next request on the same keep-alive connection. */
#define DRAIN_QUIET_S 0.2

/*
 * SIGTERM, SIGINT or SIGHUP: /readyz turns 503, the listening socket is
 * quiesced, and the requests on the connections already open are answered (with
 * Connection: close) until none is in flight and none has begun for
 * DRAIN_QUIET_S, for up to --drain-seconds in all.  Then svc->stopping
 * refuses what still arrives, the requests that began before it finish
 * (within the same time), and the caller stops the daemon.
 *
 * Requests are only counted once libmicrohttpd has read their headers,
 * so "none in flight" alone would stop the daemon with requests unread in
 * the sockets of the connections it has accepted, and close them without
 * an answer.
 */
static void drain(struct ph_service *svc, struct ph_http *h, int sig)
{
    struct timespec tick = {0, 10 * 1000 * 1000};
    double t0 = now(), quiet_since = t0;
    double end = t0 + (double)svc->cfg.drain_seconds;
    unsigned long long begun;
    long left;

    atomic_store(&svc->draining, true);
    http_quiesce(h);
    log_message("info", "signal %d: draining (up to %zu s)", sig,
                svc->cfg.drain_seconds);
    log_flush();
    begun = metrics_begun_now(svc->metrics);
    for (;;) {
        unsigned long long b;
        double t;

        nanosleep(&tick, NULL);
        t = now();
        b = metrics_begun_now(svc->metrics);
        if (metrics_inflight_now(svc->metrics) > 0 || b != begun)
            quiet_since = t;
        begun = b;
        if (t - quiet_since >= DRAIN_QUIET_S || t >= end)
            break;
    }
    atomic_store(&svc->stopping, true);
    while ((left = metrics_inflight_now(svc->metrics)) > 0 && now() < end)
        nanosleep(&tick, NULL);
    if (left > 0)
        log_message("warning", "drain time is up with %ld requests in flight",
                    left);
    else
        log_message("info", "drained: no request in flight");
    log_flush();
}

int server_run(const struct ph_config *cfg, const struct ph_content *content)
{
    struct ph_service svc;
    struct ph_http *h;
    sigset_t sigs;
    unsigned port = 0;
    int sig = 0;

    log_configure(cfg->log_format);
    if (service_init(&svc, cfg, content->openapi, content->openapi_len) !=
        PH_OK) {
        log_message("error", "out of memory");
        log_flush();
        return 1;
    }
    svc.assets = content->assets;
    svc.nassets = content->nassets;
    /* Every thread libmicrohttpd starts inherits this mask, so the signals
     * reach sigwait below and nothing else. */
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGTERM);
    sigaddset(&sigs, SIGINT);
    /* SIGHUP too: a supervisor or a closing terminal sends it, there is no
     * configuration to reload, and its default action would drop the
     * requests in flight and the buffered log lines. */
    sigaddset(&sigs, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &sigs, NULL);
    signal(SIGPIPE, SIG_IGN);
    /* After the mask: the flusher thread must not take the signals. */
    if (!log_start(STDERR_FILENO))
        log_message("warning", "no log flusher thread; logging unbuffered");
    h = http_start(&svc, &port);
    if (h == NULL) {
        log_stop();
        service_free(&svc);
        return 1;
    }
    /* At once: a supervisor waits for "listening on". */
    log_message("info", "listening on %s:%u", cfg->bind, port);
    log_flush();
    while (sigwait(&sigs, &sig) != 0)
        ;
    drain(&svc, h, sig);
    http_stop(h);
    service_free(&svc);
    log_message("info", "stopped");
    log_stop();
    return 0;
}

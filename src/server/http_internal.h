/*
 * http_internal: what the files of the HTTP layer share and nothing else
 * sees: the daemon's struct, the connection registry's entry, the
 * per-request state, the clock, and the functions each file gives the
 * others (connections.c, framing.c, cors.c, http.c, daemon.c).
 */
#ifndef POTHOLED_HTTP_INTERNAL_H
#define POTHOLED_HTTP_INTERNAL_H

#include <microhttpd.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stddef.h>
#include <time.h>

#include "potholed/error.h"
#include "server/http.h"
#include "server/message.h"
#include "server/service.h"

/*
 * The connections, for two rules libmicrohttpd 0.9.75 cannot keep alone.
 * Its timeout is an idle timeout, which a client that trickles a byte a
 * second resets for ever; and at its connection limit it refuses new
 * connections (it stopped accepting when it had its own listening socket;
 * MHD_add_connection, which src/server/acceptor.c calls, closes them) without a
 * word of HTTP, its limit being shared among the pool's threads.  So
 * every connection is registered from its start to its close: one past
 * --connection-limit is shut down as it starts, and the
 * reaper thread shuts down one whose request has taken longer than
 * --timeout to arrive.  shutdown() from here is safe: libmicrohttpd gives
 * the close notice before it closes the descriptor, and the entry leaves
 * the registry under the lock at that notice, so a registered descriptor
 * is always its connection's own.
 */
struct conn {
    struct conn *prev, *next;
    MHD_socket fd;
    /* Monotonic ms at which the request now arriving began (the
     * connection's start, or the end of the request before), or 0 while
     * one is being answered. */
    _Atomic long long since_ms;
    bool cut; /* shut down by the reaper (under the lock) */
    /* Answered before its body arrived: closed by lingering (below). */
    _Atomic bool linger;
    /* The answer being sent, for --min-send-rate: the bytes handed to
     * libmicrohttpd so far (its reader adds them), and, under the lock,
     * whether one is being sent and the reaper's window over it. */
    _Atomic size_t sent;
    bool sending;
    long long window_ms; /* when the window began */
    size_t window_sent;  /* sent at that time     */
};

/*
 * Admission (connections.c): libmicrohttpd 0.9.75 at its own connection
 * limit deadlocks the worker that refuses (new_connection_process_ returns
 * without unlocking cleanup_connection_mutex), and it counts a connection
 * until its cleanup, so its limit is never to be reached.  Every
 * connection is admitted here first: it counts from its hand-off to
 * libmicrohttpd until libmicrohttpd's close notice (which comes at its
 * cleanup, just before its own count drops), by descriptor and by peer
 * address; past --connection-limit or --per-ip-connection-limit it gets
 * a 503 and a close from here and never reaches libmicrohttpd, whose own
 * limits are set out of reach (daemon.c).  A descriptor admitted but
 * never started (libmicrohttpd out of memory closes it without a notice)
 * is released when the kernel gives its number out again.
 */
struct admitted {
    bool live;
    unsigned gen;           /* admissions of this descriptor so far */
    unsigned char peer[16]; /* the address, IPv4 mapped into IPv6 */
};
struct peer_count {
    unsigned char peer[16];
    size_t count; /* 0: an empty slot */
};

/*
 * Lingering close (nginx's lingering_close).  A connection answered before
 * its body has arrived (413 from Content-Length, 401, 404, 405, a framing
 * refusal) still has body bytes coming; closed with them unread, the kernel
 * sends a reset, and the client, still sending, loses the answer (EPIPE or
 * ECONNRESET).  libmicrohttpd 0.9.75 half-closes after such an answer and
 * then closes, reading nothing.  So at its close notice a duplicate of the
 * descriptor is kept: half-closed, read and dropped for up to LINGER_MS and
 * LINGER_BYTES (the body a too-large upload may send anyway, see
 * DISCARD_FACTOR), then closed.  As many linger at once as
 * --connection-limit allows connections, LINGER_MIN at least; when that
 * many already linger, the oldest is read and closed to make room (it has
 * had the most time to read its answer), so that a flood of closes cannot
 * make a later client's close a reset.
 */
#define LINGER_MS         2000
#define LINGER_MIN        256
#define LINGER_BYTES(max) (DISCARD_FACTOR * (max) + ((size_t)1 << 20))

struct lingering {
    int fd;
    long long until_ms;
    size_t left;
};

struct ph_http {
    struct MHD_Daemon *d;
    struct ph_service *svc;
    int listen_fd; /* ours: libmicrohttpd has none (src/server/acceptor.c) */
    struct acceptor *acceptor; /* NULL once quiesced */
    pthread_mutex_t lock;      /* guards conns, nconns, stopping */
    pthread_cond_t wake;
    pthread_t reaper;
    bool reaper_started, stopping;
    struct conn *conns;
    size_t nconns;
    pthread_t lingerer; /* reads and closes the lingering connections */
    bool lingerer_started;
    struct lingering *lingering; /* under the lock, linger_cap long */
    struct pollfd *linger_poll;  /* the lingerer's own, linger_cap long */
    size_t nlingering, linger_cap;
    /* Admission, under the lock (above). */
    size_t held;           /* connections libmicrohttpd holds     */
    struct admitted *byfd; /* indexed by descriptor, nbyfd long  */
    size_t nbyfd;
    struct peer_count *peers; /* open addressing, npeers a power of 2 */
    size_t npeers;
    long long warned_ms;      /* the last "limit reached" warning     */
    size_t refused;           /* refusals since then                  */
    struct pool *pool;        /* the compute pool (pool.h)            */
    struct MHD_Daemon *admin; /* --admin-port's, or NULL (admin.c) */
    /* The NDJSON batches running (server/batch.h), under the lock;
     * batches_closed once batch_stop_all has run. */
    struct batch *batches;
    size_t nbatches;
    bool batches_closed;
};

/* How often the reaper looks, in ms. */
#define REAPER_PERIOD_MS 100

struct job;

/* Per-request state, from the first call to the completion callback. */
struct request_state {
    double start;
    char *body;
    size_t len, cap, max; /* cap <= max: bounded at creation */
    bool too_large;
    /* Its body would have passed --max-pending-bytes: dropped as it
     * comes, and the request answered 503 at its end. */
    bool shed;
    struct batch *batch;   /* an NDJSON batch (server/batch.h), or NULL */
    size_t discarded;      /* bytes dropped after the limit was crossed */
    char *accept;          /* several Accept headers joined, or NULL     */
    char *accept_encoding; /* several Accept-Encoding joined, or NULL */
    /* A gzip body's decoder, or NULL; gunzip_held is what it counts in
     * --max-pending-bytes while it lives. */
    struct encoding_gunzip *gunzip;
    size_t gunzip_held;
    bool gzip;       /* the body is labelled gzip (Content-Encoding) */
    size_t raw;      /* the body's bytes as they came, before decoding */
    bool corrupt;    /* a gzip body that does not decode: 400 at its end */
    struct job *job; /* its computation in the pool, or NULL      */
    /* A streamed answer's access-log line, written at the completion with
     * the bytes sent (unknown before), or NULL. */
    struct end_log *end_log;
};

struct end_log {
    int status;
    double seconds;
    const char *cache; /* static */
    char vehicle_id[PH_VEHICLE_ID_LEN + 1];
    char method[16];
    char path[]; /* NUL-terminated */
};

/* How much past --max-body-bytes is read and dropped before a body that
 * will be refused anyway is cut off by closing the connection. */
#define DISCARD_FACTOR 16

static inline double now(void)
{
    struct timespec ts;

    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Never 0, which marks a connection being answered. */
static inline long long now_ms(void)
{
    return (long long)(now() * 1e3) + 1;
}

/* The registry entry of c, or NULL (not registered: out of memory). */
static inline struct conn *conn_of(struct MHD_Connection *c)
{
    const union MHD_ConnectionInfo *info =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_SOCKET_CONTEXT);

    return info != NULL ? info->socket_context : NULL;
}

/* c is answered before its body has arrived: linger at its close. */
static inline void conn_linger(struct MHD_Connection *c)
{
    struct conn *k = conn_of(c);

    if (k != NULL)
        atomic_store(&k->linger, true);
}

/* The request on c has arrived (answering it), or a next one may start. */
static inline void conn_mark(struct MHD_Connection *c, bool answering)
{
    struct conn *k = conn_of(c);

    if (k != NULL)
        atomic_store(&k->since_ms, answering ? 0 : now_ms());
}

/* connections.c: the registry's lock and condition, and their end;
 * registry_init returns false when out of memory. */
bool registry_init(struct ph_http *h);
void registry_free(struct ph_http *h);
/* connections.c: the MHD_OPTION_NOTIFY_CONNECTION callback (cls is h). */
void on_connection(void *cls, struct MHD_Connection *c, void **socket_context,
                   enum MHD_ConnectionNotificationCode toe);
/* connections.c: the acceptor's hand-off (acceptor.h, cls is h): admits
 * fd to libmicrohttpd, or answers it 503 and closes it. */
void admit(void *cls, int fd, const struct sockaddr *sa, socklen_t len);
/* connections.c: whether fd was admitted and handed over. */
bool admit_one(struct ph_http *h, int fd, const struct sockaddr *sa,
               socklen_t len);
/* connections.c: a new answer of tracked bytes begins on c (its reader
 * adds to k->sent), for --min-send-rate; and it ended. */
void conn_sending(struct ph_http *h, struct MHD_Connection *c, bool on);
/* connections.c: the reaper thread, started and stopped. */
ph_status reaper_start(struct ph_http *h);
void reaper_stop(struct ph_http *h);

/* framing.c: the MHD_OPTION_UNESCAPE_CALLBACK, which keeps %00. */
size_t unescape(void *cls, struct MHD_Connection *c, char *s);
/* framing.c: PH_OK, or the refusal of a request line or header that
 * smuggling, or a proxy reading it otherwise, relies on (*why says it). */
ph_status check_framing(struct MHD_Connection *c, const char *method,
                        const char *version, const char **why);
/* framing.c: the origin form of a target (RFC 9112 section 3.2.2). */
const char *origin_form(const char *url);
/* framing.c: the declared body size, or -1 when absent or unreadable. */
long long declared_length(struct MHD_Connection *c);

/* framing.c: the content coding of a request's body, from every
 * Content-Encoding line (identity elements aside): none, gzip alone
 * (x-gzip is its alias, RFC 9110 section 8.4.1.3), or anything else
 * (another coding, or gzip twice), which the daemon does not decode. */
enum body_coding { BODY_IDENTITY, BODY_GZIP, BODY_UNSUPPORTED };
enum body_coding body_coding(struct MHD_Connection *c);

/* cors.c: the CORS headers of an answer to an allowed Origin. */
void cors_add(const struct ph_service *svc, struct MHD_Connection *c,
              struct MHD_Response *r, const struct ph_http_reply *rep,
              bool preflight);

/* http.c: the MHD access handler and completion callback (cls is h). */
enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url,
                           const char *method, const char *version,
                           const char *upload_data, size_t *upload_data_size,
                           void **con_cls);
void on_completed(void *cls, struct MHD_Connection *c, void **con_cls,
                  enum MHD_RequestTerminationCode toe);

#endif

/*
 * bare: the floor the daemon is measured against in bench/http-bench.sh.
 * A libmicrohttpd server started exactly as src/server/http.c starts potholed
 * (MHD_USE_POLL_INTERNAL_THREAD | MHD_USE_ITC | MHD_USE_NO_LISTEN_SOCKET,
 * a thread pool of the CPUs online or --threads N, the same connection
 * limits, timeout and backlog as the daemon's defaults, and the same
 * acceptor thread, src/server/acceptor.c), which reads the whole request body
 * and answers every request with one fixed JSON document of the size of
 * the daemon's quarter-car answer (about 1.2 kB).  No parsing, no engine,
 * no logging.
 *
 *   potholed-bare [--threads N] PORT      PORT 0 picks a free one
 *
 * Prints "listening on 127.0.0.1:PORT" on stdout once it accepts, and exits
 * 0 on SIGTERM or SIGINT.
 */
#include "server/acceptor.h"

#include <arpa/inet.h>
#include <microhttpd.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

/* The daemon's defaults (src/server/config.c). */
#define CONNECTION_LIMIT 1024
#define PER_IP_LIMIT     64
#define TIMEOUT_S        30
#define LISTEN_BACKLOG   128
#define MAX_BODY         ((size_t)1 << 20)

/* About the size and shape of the quarter car's answer. */
static const char BODY[] =
    "{\"vehicle_id\":\"9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bd"
    "f029f32987\",\"dofs\":2,\"contacts\":1,\"contact_positions\":[0.0],"
    "\"modes\":[{\"frequency_hz\":2.0474349837805916,\"modal_mass\":34042."
    "199708009415,\"modal_stiffness\":5633750.2607058855,\"scaling\":[1.0537"
    "142561516399],\"shape\":[0.96892659209833554,0.24734845688765872]},{"
    "\"frequency_hz\":14.285633759783408,\"modal_mass\":4025.7248202924761,"
    "\"modal_stiffness\":32434174.267595991,\"scaling\":[0.7396627722016647"
    "6],\"shape\":[-0.028353141521529936,0.99959796886841457]}],\"lemma_res"
    "idual\":1.5522042910257976e-16,\"statically_determinate\":true,\"stat"
    "ic_contact_forces\":[392266.0],\"speed\":20.0,\"reference_time\":0.06"
    "0000000000000005,\"harmonics\":[{\"frequency_hz\":2.0474349837805916,"
    "\"modes\":[0],\"gamma\":0.12284609902683549,\"phi\":0.382195837262154"
    "16,\"alpha\":[62552.409842512281],\"coefficients\":[23907.2205302136"
    "7],\"phase\":[-1.8160898862302532],\"envelope\":[23907.22053021367]},"
    "{\"frequency_hz\":14.285633759783408,\"modes\":[1],\"gamma\":0.85713"
    "802558700448,\"phi\":1.6353963946318441,\"alpha\":[177448.2185234193"
    "5],\"coefficients\":[290198.67018447048],\"phase\":[0.64791637148745"
    "713],\"envelope\":[290198.67018447048]}],\"peak_bound\":[314105.8907"
    "1468415],\"rms\":[205898.07530119887],\"warnings\":[],\"cache\":\"hit"
    "\"}";

/* Per-request state: the body is copied, as the daemon copies it. */
struct request_state {
    char *body;
    size_t len;
};

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c,
                                  const char *url, const char *method,
                                  const char *version, const char *upload_data,
                                  size_t *upload_data_size, void **con_cls)
{
    struct request_state *st = *con_cls;
    struct MHD_Response *r;
    enum MHD_Result ok;

    (void)cls;
    (void)url;
    (void)method;
    (void)version;
    if (st == NULL) {
        st = calloc(1, sizeof(*st));
        if (st == NULL)
            return MHD_NO;
        *con_cls = st;
        return MHD_YES;
    }
    if (*upload_data_size > 0) {
        size_t n = *upload_data_size;

        if (st->len + n > MAX_BODY)
            return MHD_NO;
        if (st->body == NULL) {
            st->body = malloc(MAX_BODY + 1);
            if (st->body == NULL)
                return MHD_NO;
        }
        memcpy(st->body + st->len, upload_data, n);
        st->len += n;
        *upload_data_size = 0;
        return MHD_YES;
    }
    r = MHD_create_response_from_buffer(sizeof(BODY) - 1, (void *)BODY,
                                        MHD_RESPMEM_PERSISTENT);
    if (r == NULL)
        return MHD_NO;
    MHD_add_response_header(r, "Content-Type", "application/json");
    ok = MHD_queue_response(c, MHD_HTTP_OK, r);
    MHD_destroy_response(r);
    return ok;
}

static void on_completed(void *cls, struct MHD_Connection *c, void **con_cls,
                         enum MHD_RequestTerminationCode toe)
{
    struct request_state *st = *con_cls;

    (void)cls;
    (void)c;
    (void)toe;
    if (st == NULL)
        return;
    free(st->body);
    free(st);
    *con_cls = NULL;
}

static int usage(void)
{
    fprintf(stderr, "usage: potholed-bare [--threads N] PORT\n");
    return 2;
}

static int parse_uint(const char *s, unsigned long lo, unsigned long hi,
                      unsigned long *out)
{
    char *end;
    unsigned long v;

    if (s == NULL || *s < '0' || *s > '9')
        return -1;
    v = strtoul(s, &end, 10);
    if (*end != '\0' || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

int main(int argc, char **argv)
{
    long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    unsigned long threads = cpus > 0 ? (unsigned long)cpus : 1, port = 0;
    struct sockaddr_in addr;
    struct MHD_Daemon *d;
    struct acceptor *acc;
    unsigned bound;
    int lfd;
    sigset_t sigs;
    int i, sig = 0, have_port = 0;

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--threads") == 0) {
            if (parse_uint(argv[++i], 1, 256, &threads) != 0)
                return usage();
        } else if (!have_port && parse_uint(argv[i], 0, 65535, &port) == 0) {
            have_port = 1;
        } else {
            return usage();
        }
    }
    if (!have_port)
        return usage();

    /* The daemon's threads inherit this mask; sigwait below gets them. */
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGTERM);
    sigaddset(&sigs, SIGINT);
    pthread_sigmask(SIG_BLOCK, &sigs, NULL);
    signal(SIGPIPE, SIG_IGN);

    memset(&addr, 0, sizeof(addr));
    addr.sin_family = AF_INET;
    addr.sin_port = htons((uint16_t)port);
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    lfd = acceptor_listen(&addr, LISTEN_BACKLOG, &bound);
    if (lfd < 0) {
        fprintf(stderr, "potholed-bare: cannot listen on 127.0.0.1:%lu\n",
                port);
        return 1;
    }
    d = MHD_start_daemon(
        MHD_USE_POLL_INTERNAL_THREAD | MHD_USE_ITC | MHD_USE_ERROR_LOG |
            MHD_USE_NO_LISTEN_SOCKET,
        0, NULL, NULL, on_request, NULL, MHD_OPTION_THREAD_POOL_SIZE,
        (unsigned int)threads, MHD_OPTION_CONNECTION_LIMIT,
        (unsigned int)CONNECTION_LIMIT, MHD_OPTION_PER_IP_CONNECTION_LIMIT,
        (unsigned int)PER_IP_LIMIT, MHD_OPTION_CONNECTION_TIMEOUT,
        (unsigned int)TIMEOUT_S, MHD_OPTION_STRICT_FOR_CLIENT, (int)1,
        MHD_OPTION_NOTIFY_COMPLETED, on_completed, NULL, MHD_OPTION_END);
    acc = d != NULL ? acceptor_start(lfd, d) : NULL;
    if (acc == NULL) {
        fprintf(stderr, "potholed-bare: cannot start libmicrohttpd\n");
        return 1;
    }
    printf("listening on 127.0.0.1:%u\n", bound);
    fflush(stdout);
    while (sigwait(&sigs, &sig) != 0)
        ;
    acceptor_stop(acc);
    MHD_stop_daemon(d);
    close(lfd);
    return 0;
}

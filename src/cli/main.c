/*
 * main: the command line.  `potholed compute [FILE|-]` reads one request
 * document and prints the response document, `potholed simulate [FILE|-]`
 * the same for a time history; the daemon (`serve`) serves the same
 * documents.  Exit status: 0 done, 2 the request or the command
 * line was refused (the problem document is on stderr), 1 internal failure.
 */
#include <dlfcn.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "potholed/engine.h"
#include "server/config.h"
#include "server/http.h"
#include "server/logsink.h"
#include "server/service.h"
#include "json/codec.h"
#include "json/csv.h"
#include "json/logline.h"

/* openapi.yaml, embedded at build time (build/gen/openapi.c). */
extern const char potholed_openapi[];
extern const size_t potholed_openapi_len;

#ifndef POTHOLED_VERSION
#define POTHOLED_VERSION "0.1.0"
#endif

static void usage(FILE *out)
{
    fprintf(out,
            "potholed %s: dynamic tyre forces after a pothole, in closed "
            "form\n"
            "(Pesterev, Bergman & Tan, J. Sound Vib. 2003)\n\n"
            "Usage:\n"
            "  potholed compute [OPTIONS] [FILE|-]   read a request "
            "document (FILE, or\n"
            "                                        stdin), print the "
            "response on stdout\n"
            "  potholed simulate [OPTIONS] [FILE|-]  read a simulate "
            "document, print the\n"
            "                                        contact forces in "
            "time\n"
            "  potholed serve [OPTIONS]              run the HTTP daemon "
            "(see README)\n"
            "  potholed --help | --version\n\n"
            "Exit status: 0 done; 2 invalid request or command line (an "
            "RFC 9457 problem\ndocument on stderr); 1 internal failure.\n\n",
            POTHOLED_VERSION);
    config_usage(out);
}

/*
 * OpenBLAS, when it is the LAPACK behind LAPACKE, would start a thread pool
 * per call site; potholed runs its own concurrency, so keep it to one
 * thread.  The symbol is absent with the reference BLAS.
 */
static void single_threaded_blas(void)
{
    void (*set)(int) = (void (*)(int))(uintptr_t)dlsym(
        RTLD_DEFAULT, "openblas_set_num_threads");

    if (set != NULL)
        set(1);
}

/* Prints pb as a problem document on stderr; returns the exit status. */
static int refuse(const struct ph_problem *pb)
{
    size_t len = 0;
    char *doc = codec_encode_problem(pb, &len);
    int status = error_http_status(pb->code);

    if (doc != NULL) {
        fprintf(stderr, "%s\n", doc);
        free(doc);
    } else {
        fprintf(stderr, "{\"type\":\"/problems/internal-error\",\"title\":"
                        "\"Internal error\",\"status\":500,\"detail\":"
                        "\"the problem document could not be encoded\","
                        "\"errors\":[]}\n");
        status = 500;
    }
    return status >= 500 ? 1 : 2;
}

/* Reads all of f, refusing more than max bytes.  NULL on failure. */
static char *slurp(FILE *f, size_t max, size_t *len, struct ph_problem *pb)
{
    size_t cap = 65536, n = 0;
    char *buf = malloc(cap);

    while (buf != NULL) {
        size_t got;

        /* One byte past the limit is enough to know it is exceeded. */
        if (n > max) {
            free(buf);
            error_fail(pb, PH_E_TOO_LARGE, NULL,
                       "the request is larger than %zu bytes "
                       "(--max-body-bytes)",
                       max);
            return NULL;
        }
        if (n == cap) {
            char *nb = realloc(buf, cap * 2);

            if (nb == NULL)
                break;
            buf = nb;
            cap *= 2;
        }
        got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (got == 0 && ferror(f)) {
            free(buf);
            error_fail(pb, PH_E_BAD_REQUEST, NULL,
                       "the request could not be read");
            return NULL;
        }
        if (got == 0 && n <= max) {
            *len = n;
            return buf;
        }
    }
    free(buf);
    error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    return NULL;
}

/*
 * The options and the one FILE (or stdin) of a command that reads a
 * request document: returns the document (new) and its length, or NULL
 * with *status the exit status (the problem printed).
 */
static char *read_document(const char *cmd, int argc, char **argv,
                           struct ph_config *cfg, size_t *len, int *status)
{
    struct ph_problem pb;
    const char *path = "-";
    FILE *in = stdin;
    char *buf;
    int first;

    error_problem_init(&pb);
    config_defaults(cfg);
    first = config_parse(cfg, argc, argv, stderr);
    *status = 2;
    if (first < 0)
        return NULL;
    if (first < argc)
        path = argv[first++];
    if (first < argc) {
        fprintf(stderr, "potholed: %s takes one FILE (see --help)\n", cmd);
        return NULL;
    }
    if (strcmp(path, "-") != 0) {
        in = fopen(path, "rb");
        if (in == NULL) {
            fprintf(stderr, "potholed: cannot open '%s'\n", path);
            return NULL;
        }
    }
    buf = slurp(in, cfg->max_body_bytes, len, &pb);
    if (in != stdin)
        fclose(in);
    if (buf == NULL)
        *status = refuse(&pb);
    return buf;
}

/* Prints a response document and a newline; the exit status. */
/* out (stolen) on stdout, with a newline after a JSON document (a CSV
 * table ends with its last row's CRLF already). */
static int print_document(char *out, size_t outlen, bool csv,
                          struct ph_problem *pb)
{
    int status;

    if (out == NULL) {
        /* The engine hands over finite numbers only, so a failed encoding
         * is a failed allocation. */
        error_fail(pb, PH_E_NOMEM, NULL,
                   "out of memory while encoding the response");
        return refuse(pb);
    }
    status = fwrite(out, 1, outlen, stdout) == outlen &&
                     (csv || fputc('\n', stdout) != EOF) && fflush(stdout) == 0
                 ? 0
                 : 1;
    free(out);
    return status;
}

static int cmd_compute(int argc, char **argv)
{
    struct ph_config cfg;
    struct ph_problem pb;
    struct ph_request req;
    struct ph_modal md;
    struct ph_result res;
    char id[PH_VEHICLE_ID_LEN + 1], *buf, *out;
    size_t len = 0, outlen = 0;
    int status;

    error_problem_init(&pb);
    buf = read_document("compute", argc, argv, &cfg, &len, &status);
    if (buf == NULL)
        return status;
    status = codec_decode_request(buf, len, &cfg.limits, false, &req, &pb);
    free(buf);
    if (status != PH_OK)
        return refuse(&pb);
    if (engine_check_cost(req.vehicle.n, req.vehicle.m, &req, &cfg.limits,
                          &pb) != PH_OK ||
        engine_decompose(&req.vehicle, id, &md, &pb) != PH_OK) {
        engine_request_free(&req);
        return refuse(&pb);
    }
    if (engine_compute(&md, &req, &cfg.limits, &res, &pb) != PH_OK) {
        modal_free(&md);
        engine_request_free(&req);
        return refuse(&pb);
    }
    if (cfg.format == PH_FORMAT_CSV)
        out = csv_encode_coefficients(&req, &res, &outlen);
    else
        out = codec_encode_response(id, &md, NULL, 0, &res, NULL, &outlen);
    coefficients_free(&res);
    modal_free(&md);
    engine_request_free(&req);
    return print_document(out, outlen, cfg.format == PH_FORMAT_CSV, &pb);
}

static int cmd_simulate(int argc, char **argv)
{
    struct ph_config cfg;
    struct ph_problem pb;
    struct ph_request req;
    struct ph_modal md;
    struct ph_sim_result res;
    char id[PH_VEHICLE_ID_LEN + 1], *buf, *out;
    size_t len = 0, outlen = 0;
    int status;

    error_problem_init(&pb);
    buf = read_document("simulate", argc, argv, &cfg, &len, &status);
    if (buf == NULL)
        return status;
    status = codec_decode_simulate(buf, len, &cfg.limits, false, &req, &pb);
    free(buf);
    if (status != PH_OK)
        return refuse(&pb);
    if (engine_check_simulate(req.vehicle.n, req.vehicle.m, &req, &cfg.limits,
                              &pb) != PH_OK ||
        engine_decompose(&req.vehicle, id, &md, &pb) != PH_OK) {
        engine_request_free(&req);
        return refuse(&pb);
    }
    if (engine_simulate(&md, &req, &cfg.limits, &res, &pb) != PH_OK) {
        modal_free(&md);
        engine_request_free(&req);
        return refuse(&pb);
    }
    if (cfg.format == PH_FORMAT_CSV)
        out = csv_encode_simulate(&res, &outlen);
    else
        out = codec_encode_simulate(id, &res, &req.sim, NULL, &outlen);
    simulate_free(&res);
    modal_free(&md);
    engine_request_free(&req);
    return print_document(out, outlen, cfg.format == PH_FORMAT_CSV, &pb);
}

static void log_line(const struct ph_config *cfg, const char *level,
                     const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static void log_line(const struct ph_config *cfg, const char *level,
                     const char *fmt, ...)
{
    char msg[512], *line;
    va_list ap;

    va_start(ap, fmt);
    vsnprintf(msg, sizeof(msg), fmt, ap);
    va_end(ap);
    line = logline_message(cfg->log_format == PH_LOG_JSON, level, msg);
    if (line != NULL) {
        /* After the access lines before it, and at once: these are rare,
         * and a supervisor waits for "listening on". */
        logsink_write(line, strlen(line));
        logsink_flush();
        free(line);
    }
}

static double monotonic_s(void)
{
    struct timespec t;

    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* How long the open connections must have sent nothing before the drain
 * ends: a client answered just before the signal may already be sending
 * its next request on the same keep-alive connection. */
#define DRAIN_QUIET_S 0.2

/*
 * SIGTERM or SIGINT: /readyz turns 503, the listening socket is quiesced,
 * and the requests on the connections already open are answered (with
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
    double t0 = monotonic_s(), quiet_since = t0;
    double end = t0 + (double)svc->cfg.drain_seconds;
    unsigned long long begun;
    long left;

    atomic_store(&svc->draining, true);
    http_quiesce(h);
    log_line(&svc->cfg, "info", "signal %d: draining (up to %zu s)", sig,
             svc->cfg.drain_seconds);
    begun = metrics_begun_now(svc->metrics);
    for (;;) {
        unsigned long long b;
        double t;

        nanosleep(&tick, NULL);
        t = monotonic_s();
        b = metrics_begun_now(svc->metrics);
        if (metrics_inflight_now(svc->metrics) > 0 || b != begun)
            quiet_since = t;
        begun = b;
        if (t - quiet_since >= DRAIN_QUIET_S || t >= end)
            break;
    }
    atomic_store(&svc->stopping, true);
    while ((left = metrics_inflight_now(svc->metrics)) > 0 &&
           monotonic_s() < end)
        nanosleep(&tick, NULL);
    if (left > 0)
        log_line(&svc->cfg, "warning",
                 "drain time is up with %ld requests in flight", left);
    else
        log_line(&svc->cfg, "info", "drained: no request in flight");
}

static int cmd_serve(int argc, char **argv)
{
    struct ph_config cfg;
    struct ph_service svc;
    struct ph_http *h;
    sigset_t sigs;
    unsigned port = 0;
    int first, sig = 0;

    config_defaults(&cfg);
    first = config_parse(&cfg, argc, argv, stderr);
    if (first < 0)
        return 2;
    if (first < argc) {
        fprintf(stderr,
                "potholed: serve takes no argument '%s' (see "
                "--help)\n",
                argv[first]);
        return 2;
    }
    if (service_init(&svc, &cfg, potholed_openapi, potholed_openapi_len) !=
        PH_OK) {
        fprintf(stderr, "potholed: out of memory\n");
        return 1;
    }
    svc.assets = potholed_assets;
    svc.nassets = potholed_nassets;
    /* Every thread libmicrohttpd starts inherits this mask, so the signals
     * reach sigwait below and nothing else. */
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGTERM);
    sigaddset(&sigs, SIGINT);
    pthread_sigmask(SIG_BLOCK, &sigs, NULL);
    signal(SIGPIPE, SIG_IGN);
    /* After the mask: the flusher thread must not take the signals. */
    if (!logsink_start(STDERR_FILENO))
        fprintf(stderr,
                "potholed: no log flusher thread; logging unbuffered\n");
    h = http_start(&svc, &port);
    if (h == NULL) {
        logsink_stop();
        service_free(&svc);
        return 1;
    }
    log_line(&cfg, "info", "listening on %s:%u", cfg.bind, port);
    while (sigwait(&sigs, &sig) != 0)
        ;
    drain(&svc, h, sig);
    http_stop(h);
    service_free(&svc);
    log_line(&cfg, "info", "stopped");
    logsink_stop();
    return 0;
}

int main(int argc, char **argv)
{
    single_threaded_blas();
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        usage(stdout);
        return 0;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("potholed %s\n", POTHOLED_VERSION);
        return 0;
    }
    if (strcmp(argv[1], "compute") == 0)
        return cmd_compute(argc - 2, argv + 2);
    if (strcmp(argv[1], "simulate") == 0)
        return cmd_simulate(argc - 2, argv + 2);
    if (strcmp(argv[1], "serve") == 0)
        return cmd_serve(argc - 2, argv + 2);
    fprintf(stderr, "potholed: unknown command '%s' (see --help)\n", argv[1]);
    return 2;
}

/*
 * main: the command line.  `potholed compute [FILE|-]` reads one request
 * document and prints the response document, `potholed simulate [FILE|-]`
 * the same for a time history, `potholed bridge [FILE|-]` for a span
 * crossed after the irregularity, `potholed study [FILE|-]` for a parameter
 * study (one vehicle member varied over values); the daemon (`serve`) serves
 * the same documents.  Exit status: 0 done, 2 the request or the command line
 * was refused (the problem document is on stderr), 1 internal failure.
 */
#include <dlfcn.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "pipeline/pipeline.h"
#include "potholed/engine.h"
#include "server/config.h"
#include "server/daemon.h"
#include "json/codec.h"

/* openapi.yaml, embedded at build time (build/gen/openapi.c). */
extern const char potholed_openapi[];
extern const size_t potholed_openapi_len;

#ifndef POTHOLED_VERSION
#define POTHOLED_VERSION "0.2.0"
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
            "  potholed bridge [OPTIONS] [FILE|-]    read a bridge "
            "document, print the\n"
            "                                        midspan deflection "
            "of the span\n"
            "  potholed study [OPTIONS] [FILE|-]     read a study "
            "document, print the\n"
            "                                        modes and loads at "
            "each value\n"
            "  potholed serve [OPTIONS]              run the HTTP daemon "
            "(see docs/operations.md)\n"
            "  potholed --help | --version\n\n"
            "Exit status: 0 done; 2 invalid request or command line (an "
            "RFC 9457 problem\ndocument on stderr); 1 internal failure.\n\n",
            POTHOLED_VERSION);
    config_usage(out);
}

/* True when the options of a command (before its FILE or "--") ask for
 * --help or -h: the usage then goes to stdout and the exit status is 0,
 * whatever else the line holds. */
static bool asks_help(int argc, char **argv)
{
    for (int i = 0; i < argc; i++) {
        if (strcmp(argv[i], "--") == 0)
            return false;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0)
            return true;
    }
    return false;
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

/*
 * compute, simulate, bridge and study: one request document through the
 * pipeline (no cache), the answer on stdout (a JSON document with a newline
 * after it; a CSV table ends with its last row's CRLF already), a problem on
 * stderr.
 */
static int cmd_document(const char *cmd, enum ph_job job, int argc, char **argv)
{
    struct ph_config cfg;
    struct ph_problem pb;
    struct ph_pipeline_out out;
    struct ph_pipeline_in in = {.job = job};
    char *buf;
    size_t len = 0;
    int status;

    error_problem_init(&pb);
    buf = read_document(cmd, argc, argv, &cfg, &len, &status);
    if (buf == NULL)
        return status;
    in.body = buf;
    in.len = len;
    in.csv = cfg.format == PH_FORMAT_CSV;
    in.limits = &cfg.limits;
    status = pipeline_run(&in, &out, &pb);
    free(buf);
    if (status != PH_OK)
        return refuse(&pb);
    status = fwrite(out.body, 1, out.len, stdout) == out.len &&
                     (in.csv || fputc('\n', stdout) != EOF) &&
                     fflush(stdout) == 0
                 ? 0
                 : 1;
    free(out.body);
    return status;
}

static int cmd_serve(int argc, char **argv)
{
    struct ph_config cfg;
    struct ph_content content = {potholed_openapi, potholed_openapi_len,
                                 potholed_assets, potholed_nassets};
    int first;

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
    return server_run(&cfg, &content);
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
    if ((strcmp(argv[1], "compute") == 0 || strcmp(argv[1], "simulate") == 0 ||
         strcmp(argv[1], "bridge") == 0 || strcmp(argv[1], "study") == 0 ||
         strcmp(argv[1], "serve") == 0) &&
        asks_help(argc - 2, argv + 2)) {
        usage(stdout);
        return 0;
    }
    if (strcmp(argv[1], "compute") == 0)
        return cmd_document("compute", PH_JOB_COEFFICIENTS, argc - 2, argv + 2);
    if (strcmp(argv[1], "simulate") == 0)
        return cmd_document("simulate", PH_JOB_SIMULATE, argc - 2, argv + 2);
    if (strcmp(argv[1], "bridge") == 0)
        return cmd_document("bridge", PH_JOB_BRIDGE, argc - 2, argv + 2);
    if (strcmp(argv[1], "study") == 0)
        return cmd_document("study", PH_JOB_STUDY, argc - 2, argv + 2);
    if (strcmp(argv[1], "serve") == 0)
        return cmd_serve(argc - 2, argv + 2);
    fprintf(stderr, "potholed: unknown command '%s' (see --help)\n", argv[1]);
    return 2;
}

/*
 * main: the command line.  `potholed compute [FILE|-]` reads one request
 * document and prints the response document, `potholed simulate [FILE|-]`
 * the same for a time history, `potholed bridge [FILE|-]` for a span
 * crossed after the irregularity, `potholed study [FILE|-]` for a parameter
 * study (one vehicle member varied over values); the daemon (`serve`) serves
 * the same documents.  Exit status: 0 done, 2 the request or the command line
 * was refused (the problem document is on stderr), 1 internal failure.
 *
 * With --ndjson the four document commands read one document a line and
 * answer each on its own line (cli/ndjson.c); the batch options are parsed
 * here, before config_parse, which serve shares and which does not know
 * them.
 */
#include <dlfcn.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli/ndjson.h"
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
            "RFC 9457 problem\ndocument on stderr); 1 internal failure.\n\n"
            "Batches (compute, simulate, bridge and study only; before "
            "FILE):\n"
            "  --ndjson        one request document a line in, one answer "
            "a line out on\n"
            "                  stdout, in order, as computed: the answer "
            "document (or the\n"
            "                  problem document of a refused line) with "
            "\"line\": N first;\n"
            "                  blank lines are counted and skipped; JSON "
            "only (no --format\n"
            "                  csv); a line is at most --max-body-bytes; "
            "repeated vehicles\n"
            "                  are decomposed once (--cache-entries, "
            "--cache-bytes)\n"
            "  --shard I/N     answer only the lines whose number - 1, "
            "modulo N, is I\n"
            "                  (0 <= I < N <= 1000000)\n"
            "  --progress      lines done and lines/s on stderr, and a "
            "summary at the end\n"
            "                  (the default when stderr is a terminal)\n"
            "  --no-progress   none of that\n"
            "  Exit status: 0 every line answered with a result; 3 some "
            "with a problem\n"
            "  document; 2 invalid command line; 1 the input or stdout "
            "failed (a closed\n"
            "  stdout too, quietly).\n\n",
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

/* Whether arg is the flag name, alone or as "name=VALUE". */
static bool is_flag(const char *arg, const char *name, const char **val)
{
    size_t n = strlen(name);

    if (strncmp(arg, name, n) != 0 || (arg[n] != '\0' && arg[n] != '='))
        return false;
    *val = arg[n] == '=' ? arg + n + 1 : NULL;
    return true;
}

/*
 * Takes the batch options (--ndjson, --shard I/N, --progress,
 * --no-progress) out of the options of a document command into *b, and
 * copies the rest, in order, into kept (argc + 1 pointers).  The options
 * end at "--" or at the first argument that is not a flag; every flag of
 * config_parse takes a value, so an argument after one without "=" is its
 * value.  Returns the count kept, or -1 after printing why.
 */
static int batch_options(int argc, char **argv, char **kept,
                         struct cli_batch *b)
{
    int n = 0, i;

    memset(b, 0, sizeof(*b));
    b->progress = -1;
    for (i = 0; i < argc; i++) {
        const char *arg = argv[i], *val;

        if (strncmp(arg, "--", 2) != 0 || strcmp(arg, "--") == 0)
            break;
        if (is_flag(arg, "--ndjson", &val) ||
            is_flag(arg, "--progress", &val) ||
            is_flag(arg, "--no-progress", &val)) {
            if (val != NULL) {
                fprintf(stderr, "potholed: %.*s takes no value (see --help)\n",
                        (int)strcspn(arg, "="), arg);
                return -1;
            }
            if (is_flag(arg, "--ndjson", &val))
                b->ndjson = true;
            else
                b->progress = is_flag(arg, "--progress", &val);
            continue;
        }
        if (is_flag(arg, "--shard", &val)) {
            if (val == NULL && i + 1 < argc)
                val = argv[++i];
            if (val == NULL ||
                !cli_shard_parse(val, &b->shard_i, &b->shard_n)) {
                fprintf(stderr,
                        "potholed: bad value '%s' for --shard: I/N with "
                        "0 <= I < N <= %d, such as 0/4\n",
                        val != NULL ? val : "", CLI_SHARD_MAX);
                return -1;
            }
            b->sharded = true;
            continue;
        }
        kept[n++] = argv[i];
        if (strchr(arg, '=') == NULL && i + 1 < argc)
            kept[n++] = argv[++i];
    }
    for (; i < argc; i++)
        kept[n++] = argv[i];
    kept[n] = NULL;
    if (!b->ndjson && (b->sharded || b->progress >= 0)) {
        fprintf(stderr, "potholed: --%s needs --ndjson (see --help)\n",
                b->sharded    ? "shard"
                : b->progress ? "progress"
                              : "no-progress");
        return -1;
    }
    return n;
}

/*
 * The options and the one FILE (or stdin, "-") of a command that reads
 * request documents: true with *path set (borrowed from argv), or false
 * after printing why (exit status 2).
 */
static bool parse_command(const char *cmd, int argc, char **argv,
                          struct ph_config *cfg, const char **path)
{
    int first;

    *path = "-";
    config_defaults(cfg);
    first = config_parse(cfg, argc, argv, stderr);
    if (first < 0)
        return false;
    if (first < argc)
        *path = argv[first++];
    if (first < argc) {
        fprintf(stderr, "potholed: %s takes one FILE (see --help)\n", cmd);
        return false;
    }
    return true;
}

/*
 * The one document of path: returns it (new) and its length, or NULL with
 * *status the exit status (the problem printed).
 */
static char *read_document(const char *path, const struct ph_config *cfg,
                           size_t *len, int *status)
{
    struct ph_problem pb;
    FILE *in = stdin;
    char *buf;

    error_problem_init(&pb);
    *status = 2;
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

/* A document followed by more input may be the first line of a batch:
 * say so, when the detail has room for it. */
static void hint_ndjson(struct ph_problem *pb)
{
    static const char HINT[] =
        " (one document per request; for one document a line, use --ndjson)";
    size_t used = strlen(pb->detail);

    if (pb->code == PH_E_JSON_SYNTAX &&
        strstr(pb->detail, "end of input expected") != NULL &&
        used + sizeof(HINT) <= sizeof(pb->detail))
        memcpy(pb->detail + used, HINT, sizeof(HINT));
}

/*
 * compute, simulate, bridge and study: one request document through the
 * pipeline (no cache), the answer on stdout (a JSON document with a newline
 * after it; a CSV table ends with its last row's CRLF already), a problem on
 * stderr; or, with --ndjson, a batch (cli/ndjson.c).
 */
static int cmd_document(const char *cmd, enum ph_job job, int argc, char **argv)
{
    struct ph_config cfg;
    struct ph_problem pb;
    struct ph_pipeline_out out;
    struct ph_pipeline_in in = {.job = job};
    struct cli_batch batch;
    const char *path;
    char **args = calloc((size_t)argc + 1, sizeof(*args));
    char *buf;
    size_t len = 0;
    int status, nargs;

    if (args == NULL) {
        fprintf(stderr, "potholed: out of memory\n");
        return 1;
    }
    nargs = batch_options(argc, argv, args, &batch);
    if (nargs < 0 || !parse_command(cmd, nargs, args, &cfg, &path)) {
        free(args);
        return 2;
    }
    free(args);
    if (batch.ndjson) {
        if (cfg.format == PH_FORMAT_CSV) {
            fprintf(stderr, "potholed: --ndjson answers JSON lines only: "
                            "--format csv cannot go with it\n");
            return 2;
        }
        return cli_batch_run(job, &cfg, &batch, path);
    }
    error_problem_init(&pb);
    buf = read_document(path, &cfg, &len, &status);
    if (buf == NULL)
        return status;
    in.body = buf;
    in.len = len;
    in.csv = cfg.format == PH_FORMAT_CSV;
    in.limits = &cfg.limits;
    status = pipeline_run(&in, &out, &pb);
    free(buf);
    if (status != PH_OK) {
        hint_ndjson(&pb);
        return refuse(&pb);
    }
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
    for (int i = 0; i < argc && strcmp(argv[i], "--") != 0; i++) {
        const char *val;

        if (is_flag(argv[i], "--ndjson", &val) ||
            is_flag(argv[i], "--shard", &val) ||
            is_flag(argv[i], "--progress", &val) ||
            is_flag(argv[i], "--no-progress", &val)) {
            fprintf(stderr,
                    "potholed: %.*s is for compute, simulate, bridge and "
                    "study, not serve (see --help)\n",
                    (int)strcspn(argv[i], "="), argv[i]);
            return 2;
        }
    }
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

/*
 * ndjson: a batch of request documents, one a line, through the pipeline
 * (ndjson.h).
 *
 * The input is read with read(2) in pieces of PIECE bytes into the line
 * splitter, never whole: memory is the piece, one partial line of at most
 * --max-body-bytes, one answer (a large one streamed through a buffer of
 * PIECE bytes), and the private cache's bounded decompositions.  read(2)
 * rather than fread: fread waits for a whole piece from a pipe, and would
 * hold back the lines a producer has sent while it waits for our answers.
 *
 * Flushing: when the input is not a regular file (a pipe, a terminal, a
 * socket) every answer line is flushed as soon as it is written, so that a
 * program on the other side of a pipeline sees each answer as it is
 * computed.  From a regular file stdout is fully buffered in pieces of
 * PIECE bytes (a terminal line-buffers it anyway): the fast case.
 */
#include "cli/ndjson.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "pipeline/batch.h"

#define PIECE 65536

/* Answers bigger than this are streamed rather than formatted whole. */
#define STREAM_ABOVE ((size_t)1 << 20)

bool cli_shard_parse(const char *text, size_t *i, size_t *n)
{
    unsigned long long a, b;
    const char *p = text;
    char *end;

    if (*p < '0' || *p > '9')
        return false;
    errno = 0;
    a = strtoull(p, &end, 10);
    if (errno != 0 || *end != '/')
        return false;
    p = end + 1;
    if (*p < '0' || *p > '9')
        return false;
    b = strtoull(p, &end, 10);
    if (errno != 0 || *end != '\0' || b < 1 || b > CLI_SHARD_MAX || a >= b)
        return false;
    *i = (size_t)a;
    *n = (size_t)b;
    return true;
}

struct run {
    struct ph_pipeline_in in;
    size_t max_line;
    size_t shard_i, shard_n;
    bool flush_each;
    char *piece; /* a stream's bytes on their way to stdout */
    size_t results, problems;
    bool failed; /* stdout or memory failed: stop, exit 1   */
    /* --progress */
    bool progress, tty;
    double t0, shown;
};

static double now_s(void)
{
    struct timespec ts;

    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The lines done and their rate on stderr, at most twice a second (on a
 * terminal refreshed in place), and with final the summary line. */
static void show_progress(struct run *r, bool final)
{
    double t = now_s(), el = t - r->t0;
    size_t done = r->results + r->problems;
    double rate = el > 0 ? (double)done / el : 0;

    if (!r->progress || (!final && t - r->shown < 0.5))
        return;
    r->shown = t;
    if (final)
        fprintf(stderr,
                "%spotholed: %zu lines, %zu results, %zu problems, %.3f s, "
                "%.0f lines/s\n",
                r->tty ? "\r" : "", done, r->results, r->problems, el, rate);
    else if (r->tty)
        fprintf(stderr, "\rpotholed: %zu lines, %.0f lines/s    ", done, rate);
    else
        fprintf(stderr, "potholed: %zu lines, %.0f lines/s\n", done, rate);
}

/* A failed write of stdout: said on stderr, unless the reader is gone
 * (EPIPE), which needs no words: the batch stops all the same. */
static bool write_failed(struct run *r)
{
    if (errno != EPIPE)
        fprintf(stderr, "potholed: cannot write stdout: %s\n", strerror(errno));
    r->failed = true;
    return false;
}

/* Writes answer a as one line of stdout. */
static bool write_answer(struct run *r, size_t lineno,
                         const struct ph_batch_answer *a)
{
    errno = 0;
    if (fwrite(a->text, 1, a->len, stdout) != a->len)
        return write_failed(r);
    if (a->stream != NULL) {
        size_t got;

        while ((got = stream_read(a->stream, r->piece, PIECE)) > 0)
            if (fwrite(r->piece, 1, got, stdout) != got)
                return write_failed(r);
        if (stream_failed(a->stream)) {
            /* The line is cut: nothing can finish it. */
            fprintf(stderr,
                    "potholed: line %zu: out of memory while writing its "
                    "answer\n",
                    lineno);
            r->failed = true;
            return false;
        }
    }
    if ((a->stream != NULL && fputc('\n', stdout) == EOF) ||
        (r->flush_each && fflush(stdout) != 0))
        return write_failed(r);
    return true;
}

static bool on_line(void *cls, size_t lineno, const char *text, size_t len,
                    bool too_long)
{
    struct run *r = cls;
    struct ph_batch_answer a;
    bool ok;

    if ((lineno - 1) % r->shard_n != r->shard_i)
        return true;
    if (batch_answer(&r->in, lineno, text, len, too_long, r->max_line, &a) !=
        PH_OK) {
        fprintf(stderr, "potholed: line %zu: out of memory\n", lineno);
        r->failed = true;
        return false;
    }
    if (a.ok)
        r->results++;
    else
        r->problems++;
    ok = write_answer(r, lineno, &a);
    batch_answer_free(&a);
    show_progress(r, false);
    return ok;
}

/* Reads fd to its end through the splitter; false when reading failed (said
 * on stderr) or the run did. */
static bool feed_all(struct run *r, struct ph_lines *l, int fd,
                     const char *name)
{
    char *buf = malloc(PIECE);

    if (buf == NULL) {
        fprintf(stderr, "potholed: out of memory\n");
        return false;
    }
    for (;;) {
        ssize_t got = read(fd, buf, PIECE);
        size_t off = 0;

        if (got < 0 && errno == EINTR)
            continue;
        if (got < 0) {
            fprintf(stderr, "potholed: cannot read %s: %s\n", name,
                    strerror(errno));
            free(buf);
            return false;
        }
        if (got == 0)
            break;
        while (off < (size_t)got && !r->failed) {
            size_t used =
                lines_feed(l, buf + off, (size_t)got - off, on_line, r);

            if (used == (size_t)-1) {
                fprintf(stderr, "potholed: out of memory\n");
                r->failed = true;
                break;
            }
            off += used;
        }
        if (r->failed)
            break;
    }
    free(buf);
    if (!r->failed)
        lines_finish(l, on_line, r);
    return !r->failed;
}

int cli_batch_run(enum ph_job job, const struct ph_config *cfg,
                  const struct cli_batch *b, const char *path)
{
    struct run r = {.in = {.job = job,
                           .limits = &cfg->limits,
                           .cache_private = true,
                           .stream_above = STREAM_ABOVE},
                    .max_line = cfg->max_body_bytes,
                    .shard_i = b->sharded ? b->shard_i : 0,
                    .shard_n = b->sharded ? b->shard_n : 1};
    bool stdin_input = strcmp(path, "-") == 0, ok;
    char name[300];
    struct ph_lines *l = NULL;
    struct stat st;
    int fd = 0;

    if (!stdin_input && (fd = open(path, O_RDONLY)) < 0) {
        fprintf(stderr, "potholed: cannot open '%s'\n", path);
        return 2; /* as a single document's command says it */
    }
    snprintf(name, sizeof(name), stdin_input ? "stdin" : "'%s'", path);
    /* A reader that goes away (EPIPE) ends the batch with status 1, not
     * with a signal. */
    signal(SIGPIPE, SIG_IGN);
    r.flush_each = fstat(fd, &st) != 0 || !S_ISREG(st.st_mode);
    if (!r.flush_each && !isatty(STDOUT_FILENO))
        setvbuf(stdout, NULL, _IOFBF, PIECE);
    r.tty = isatty(STDERR_FILENO);
    r.progress = b->progress < 0 ? r.tty : b->progress > 0;
    r.t0 = r.shown = now_s();
    r.in.cache = cache_new(cfg->cache_entries, cfg->cache_bytes);
    r.piece = malloc(PIECE);
    l = lines_new(cfg->max_body_bytes);
    if (r.in.cache == NULL || r.piece == NULL || l == NULL) {
        fprintf(stderr, "potholed: out of memory\n");
        ok = false;
    } else {
        ok = feed_all(&r, l, fd, name);
    }
    if (!stdin_input)
        close(fd);
    errno = 0;
    if (fflush(stdout) != 0 && !r.failed) {
        write_failed(&r);
        ok = false;
    }
    show_progress(&r, true);
    lines_free(l);
    free(r.piece);
    cache_free(r.in.cache);
    if (!ok)
        return CLI_BATCH_IO;
    return r.problems > 0 ? CLI_BATCH_PROBLEMS : CLI_BATCH_DONE;
}

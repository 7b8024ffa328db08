/*
 * test_cli_ndjson: the command line's batches end to end (`--ndjson`).
 * The real binary answers a mixed batch of good and bad lines (malformed
 * JSON, missing members, invalid values, a vehicle_id, a too-long line,
 * blank lines, CRLF) line for line, and each answer is checked byte for
 * byte against what the same command prints for that line alone; every
 * document command; shards that together answer every line once; the
 * usage errors; a large input that streams in bounded memory; a reader
 * that closes the pipe; answers flushed while the input blocks; the
 * progress summary; and the examples' CSV pipeline against single runs.
 */
#define _GNU_SOURCE
#include <criterion/criterion.h>
#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "fixtures.h"

#ifndef POTHOLED_BIN
#error "POTHOLED_BIN must name the potholed binary under test"
#endif

/* The binary under test is built with the same sanitizer flags as we are. */
#if defined(__SANITIZE_ADDRESS__)
#define ND_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ND_ASAN 1
#endif
#endif

#define DEADLINE_S 30.0 /* a child still running then is killed */

extern char **environ;

/* ---- files and processes ------------------------------------------------ */

static char DIR_[64];

static void make_dir(void)
{
    snprintf(DIR_, sizeof(DIR_), "/tmp/potholed-ndjson-XXXXXX");
    cr_assert_not_null(mkdtemp(DIR_));
}

static void remove_dir(void)
{
    char cmd[128];

    snprintf(cmd, sizeof(cmd), "rm -rf '%s'", DIR_);
    cr_assert_eq(system(cmd), 0);
}

/* DIR_/name (static: the last eight stay valid). */
static const char *path_of(const char *name)
{
    static char p[8][256];
    static int k;

    k = (k + 1) % 8;
    snprintf(p[k], sizeof(p[k]), "%s/%s", DIR_, name);
    return p[k];
}

static void write_file(const char *path, const char *s, size_t len)
{
    FILE *f = fopen(path, "wb");

    cr_assert_not_null(f, "%s", path);
    cr_assert_eq(fwrite(s, 1, len, f), len);
    cr_assert_eq(fclose(f), 0);
}

static char *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    size_t cap = 4096, n = 0, got;
    char *s = malloc(cap);

    cr_assert_not_null(f, "%s", path);
    cr_assert_not_null(s);
    while ((got = fread(s + n, 1, cap - n - 1, f)) > 0) {
        n += got;
        if (n + 1 == cap) {
            s = realloc(s, cap *= 2);
            cr_assert_not_null(s);
        }
    }
    fclose(f);
    s[n] = '\0';
    if (len != NULL)
        *len = n;
    return s;
}

/* Our environment without POTHOLED_* (which would change the limits). */
static char **child_env(void)
{
    size_t n = 0, k = 0;
    char **env;

    while (environ[n] != NULL)
        n++;
    env = calloc(n + 2, sizeof(*env));
    cr_assert_not_null(env);
    for (size_t i = 0; i < n; i++)
        if (strncmp(environ[i], "POTHOLED_", 9) != 0 &&
            strncmp(environ[i], "ASAN_OPTIONS=", 13) != 0)
            env[k++] = environ[i];
#ifdef ND_ASAN
    /* A small quarantine: the RSS bound is about potholed's buffers. */
    env[k++] = "ASAN_OPTIONS=quarantine_size_mb=4:detect_leaks=1";
#endif
    env[k] = NULL;
    return env;
}

struct child {
    pid_t pid;
    int in, out; /* our ends of its stdin and stdout pipes, or -1 */
};

/*
 * Starts POTHOLED_BIN with args (NULL-terminated, after the program name):
 * stdin from the file in_path (NULL: a pipe, c->in), stdout to the file
 * out_path (NULL: a pipe, c->out), stderr to the file err_path.
 */
static void spawn(struct child *c, const char *in_path, const char *out_path,
                  const char *err_path, const char *const *args)
{
    const char *argv[24];
    int pin[2] = {-1, -1}, pout[2] = {-1, -1}, fin, fout, ferr;
    size_t n = 0;
    char **env = child_env();

    argv[n++] = POTHOLED_BIN;
    while (args[n - 1] != NULL) {
        cr_assert_lt(n, 23);
        argv[n] = args[n - 1];
        n++;
    }
    argv[n] = NULL;
    if (in_path == NULL)
        cr_assert_eq(pipe(pin), 0);
    if (out_path == NULL)
        cr_assert_eq(pipe(pout), 0);
    fin = in_path != NULL ? open(in_path, O_RDONLY) : pin[0];
    fout = out_path != NULL ? open(out_path, O_WRONLY | O_CREAT | O_TRUNC, 0600)
                            : pout[1];
    ferr = open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    cr_assert(fin >= 0 && fout >= 0 && ferr >= 0);
    signal(SIGPIPE, SIG_IGN);
    c->pid = fork();
    cr_assert_neq(c->pid, -1);
    if (c->pid == 0) {
        if (dup2(fin, 0) < 0 || dup2(fout, 1) < 0 || dup2(ferr, 2) < 0)
            _exit(127);
        for (int fd = 3; fd < 64; fd++)
            close(fd);
        signal(SIGPIPE, SIG_DFL); /* potholed ignores it itself */
        execve(POTHOLED_BIN, (char *const *)argv, env);
        _exit(127);
    }
    free(env);
    close(fin);
    close(fout);
    close(ferr);
    if (pin[1] >= 0)
        fcntl(pin[1], F_SETFD, FD_CLOEXEC);
    if (pout[0] >= 0)
        fcntl(pout[0], F_SETFD, FD_CLOEXEC);
    c->in = pin[1];
    c->out = pout[0];
}

static double now_s(void)
{
    struct timespec ts;

    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Waits for c (killed after DEADLINE_S): its exit status; *ru its usage. */
static int reap(struct child *c, struct rusage *ru)
{
    double deadline = now_s() + DEADLINE_S;
    struct rusage tmp;
    int st;
    pid_t got;

    while ((got = wait4(c->pid, &st, WNOHANG, ru != NULL ? ru : &tmp)) == 0) {
        if (now_s() > deadline) {
            kill(c->pid, SIGKILL);
            waitpid(c->pid, &st, 0);
            cr_assert_fail("potholed did not end within %.0f s", DEADLINE_S);
        }
        usleep(2000);
    }
    cr_assert_eq(got, c->pid);
    cr_assert(WIFEXITED(st), "potholed died of signal %d",
              WIFSIGNALED(st) ? WTERMSIG(st) : 0);
    return WEXITSTATUS(st);
}

/* Runs args on in_path: the exit status, stdout and stderr (new). */
static int run(const char *in_path, const char *const *args, char **out,
               size_t *outlen, char **err)
{
    struct child c;
    int status;

    spawn(&c, in_path, path_of("out"), path_of("err"), args);
    status = reap(&c, NULL);
    *out = read_file(path_of("out"), outlen);
    *err = read_file(path_of("err"), NULL);
    return status;
}

#define ARGS(...) ((const char *const[]){__VA_ARGS__, NULL})

/* ---- the documents ------------------------------------------------------ */

/* An example file on one line (its newlines are whitespace). */
static char *example_line(const char *relpath)
{
    size_t len;
    char *s = fx_read(relpath, &len);

    for (size_t i = 0; i < len; i++)
        if (s[i] == '\n' || s[i] == '\r')
            s[i] = ' ';
    while (len > 0 && s[len - 1] == ' ')
        s[--len] = '\0';
    return s;
}

#define QUARTER_VEHICLE                                                        \
    "{\"model\":\"quarter_car\",\"sprung_mass\":36000,\"unsprung_mass\":"      \
    "4000,\"suspension_stiffness\":8e6,\"tire_stiffness\":2.4e7}"
#define ROAD "{\"shape\":\"cosine\",\"depth\":0.01,\"width\":1.2}"

/* A line of an input: its text, and how it ends. */
struct line {
    char *text;      /* new; NULL for the too-long line */
    const char *end; /* "\n" or "\r\n" */
    bool blank;
};

#define MAX_LINES 32

struct batch {
    struct line at[MAX_LINES];
    size_t n;
    size_t too_long_at; /* 1-based, 0: none */
};

static void add(struct batch *b, const char *text, const char *end)
{
    cr_assert_lt(b->n, MAX_LINES);
    b->at[b->n].text = strdup(text);
    b->at[b->n].end = end;
    b->at[b->n].blank = strspn(text, " \t") == strlen(text);
    b->n++;
}

static void batch_free(struct batch *b)
{
    for (size_t i = 0; i < b->n; i++)
        free(b->at[i].text);
}

/* The batch's bytes into path; the too-long line is LONG_BYTES of a
 * string member. */
#define MAX_BODY   4096
#define LONG_BYTES 10000
static void batch_write(const struct batch *b, const char *path)
{
    FILE *f = fopen(path, "wb");

    cr_assert_not_null(f);
    for (size_t i = 0; i < b->n; i++) {
        if (b->too_long_at == i + 1) {
            fputs("{\"speed\":\"", f);
            for (int k = 0; k < LONG_BYTES; k++)
                fputc('x', f);
            fputs("\"}", f);
        } else {
            fputs(b->at[i].text, f);
        }
        fputs(b->at[i].end, f);
    }
    cr_assert_eq(fclose(f), 0);
}

/* The compute batch of good and bad lines. */
static void mixed_batch(struct batch *b)
{
    char *q = example_line("examples/quarter-car.json");
    char *h = example_line("examples/half-car.json");
    char *p = example_line("examples/profile.json");

    memset(b, 0, sizeof(*b));
    add(b, q, "\n");
    add(b, "", "\n");
    add(b, h, "\r\n");
    add(b, "{\"vehicle\":", "\n");                     /* malformed */
    add(b, "{\"vehicle\":" QUARTER_VEHICLE "}", "\n"); /* missing members */
    add(b,
        "{\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":-36000,"
        "\"unsprung_mass\":4000,\"suspension_stiffness\":8e6,"
        "\"tire_stiffness\":2.4e7},\"irregularity\":" ROAD ",\"speed\":20}",
        "\n"); /* an invalid value */
    add(b,
        "{\"vehicle_id\":\"9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b8"
        "83bdf029f32987\",\"irregularity\":" ROAD ",\"speed\":20}",
        "\n");
    add(b, " \t ", "\r\n");
    add(b, "", "\n"); /* the too-long line's place */
    b->too_long_at = b->n;
    add(b, q, "\r\n"); /* the same vehicle again: from the cache */
    add(b, "[1,2,3]", "\n");
    add(b,
        "{\"vehicle\":" QUARTER_VEHICLE ",\"irregularity\":" ROAD
        ",\"speed\":0}",
        "\n"); /* an invalid speed */
    add(b, p, "\n");
    add(b, "", "\n");
    add(b, q, ""); /* a last line without its newline */
    free(q);
    free(h);
    free(p);
}

/* What `potholed cmd` prints for text alone (with --max-body-bytes
 * MAX_BODY): the answer on stdout, or the problem on stderr; *ok which. */
static char *single(const char *cmd, const char *text, bool *ok)
{
    char *out, *err;
    size_t outlen;
    int st;

    write_file(path_of("one.json"), text, strlen(text));
    st = run(path_of("one.json"),
             ARGS(cmd, "--max-body-bytes", "4096", path_of("one.json")), &out,
             &outlen, &err);
    cr_assert(st == 0 || st == 2, "%s: exit %d: %s", text, st, err);
    *ok = st == 0;
    if (st == 0) {
        cr_assert_str_eq(err, "");
        free(err);
        return out;
    }
    cr_assert_str_eq(out, "");
    free(out);
    return err;
}

/* The answer lines of out (new array of n pointers into out, whose
 * newlines become NULs). */
static char **split_lines(char *out, size_t len, size_t *n)
{
    char **v = calloc(len + 1, sizeof(*v));
    size_t k = 0;

    cr_assert_not_null(v);
    cr_assert(len == 0 || out[len - 1] == '\n', "the output ends mid-line");
    for (char *p = out; p < out + len;) {
        char *nl = memchr(p, '\n', (size_t)(out + len - p));

        cr_assert_not_null(nl);
        *nl = '\0';
        v[k++] = p;
        p = nl + 1;
    }
    *n = k;
    return v;
}

/* The line number of answer a ({"line":N,...}), and *rest the document
 * after "{\"line\":N,". */
static size_t answer_line(const char *a, const char **rest)
{
    char *end;
    size_t n;

    cr_assert_eq(strncmp(a, "{\"line\":", 8), 0, "%.80s", a);
    n = strtoul(a + 8, &end, 10);
    cr_assert_eq(*end, ',', "%.80s", a);
    *rest = end + 1;
    return n;
}

/* Each answer equals the single run of its line, but for "line" (and for
 * the too-long line, whose detail names the line). */
static void check_against_single(const char *cmd, const struct batch *b,
                                 char **ans, size_t nans, size_t *results,
                                 size_t *problems)
{
    *results = *problems = 0;
    for (size_t k = 0; k < nans; k++) {
        const char *rest;
        size_t ln = answer_line(ans[k], &rest);
        const struct line *l;
        char *want;
        bool ok;

        cr_assert(ln >= 1 && ln <= b->n);
        l = &b->at[ln - 1];
        if (b->too_long_at == ln) {
            json_t *j = fx_parse(ans[k]);

            cr_assert_str_eq(json_string_value(json_object_get(j, "type")),
                             "/problems/body-too-large");
            cr_assert_eq(json_integer_value(json_object_get(j, "status")), 413);
            cr_assert_str_eq(
                json_string_value(json_object_get(j, "detail")),
                "the line is longer than 4096 bytes (--max-body-bytes)");
            json_decref(j);
            (*problems)++;
            continue;
        }
        cr_assert(!l->blank, "blank line %zu answered", ln);
        want = single(cmd, l->text, &ok);
        cr_assert_eq(want[0], '{');
        cr_assert_eq(strlen(rest) + 2, strlen(want),
                     "line %zu:\n%.300s\n%.300s", ln, rest, want);
        cr_assert_eq(memcmp(rest, want + 1, strlen(rest)), 0,
                     "line %zu differs:\n%.300s\n%.300s", ln, rest, want + 1);
        if (ok)
            (*results)++;
        else
            (*problems)++;
        free(want);
    }
}

/* ---- line for line ------------------------------------------------------ */

Test(cli_ndjson, a_mixed_batch_is_answered_line_for_line_as_single_runs,
     .init = make_dir, .fini = remove_dir)
{
    struct batch b;
    char *out, *err, **ans;
    size_t len, n, results, problems, expect = 0;
    int st;

    mixed_batch(&b);
    batch_write(&b, path_of("in.ndjson"));
    st = run(path_of("in.ndjson"),
             ARGS("compute", "--ndjson", "--max-body-bytes", "4096",
                  path_of("in.ndjson")),
             &out, &len, &err);
    cr_assert_eq(st, 3, "exit %d: %s", st, err);
    cr_assert_str_eq(err, "", "stderr: %s", err);
    ans = split_lines(out, len, &n);
    for (size_t i = 0; i < b.n; i++)
        expect += !b.at[i].blank || b.too_long_at == i + 1;
    cr_assert_eq(n, expect, "%zu answers for %zu lines", n, expect);
    /* In the input's order, each line once. */
    for (size_t k = 1; k < n; k++) {
        const char *r;

        cr_assert_lt(answer_line(ans[k - 1], &r), answer_line(ans[k], &r));
    }
    check_against_single("compute", &b, ans, n, &results, &problems);
    cr_assert_eq(results, 5);
    cr_assert_eq(problems, 7);
    free(ans);
    free(out);
    free(err);
    batch_free(&b);
}

/* From stdin too, the same bytes; and exit 0 when every line is a result. */
Test(cli_ndjson, stdin_gives_the_same_answers_and_all_results_exit_0,
     .init = make_dir, .fini = remove_dir)
{
    char *q = example_line("examples/quarter-car.json");
    char *h = example_line("examples/half-car.json");
    char *in, *out, *out2, *err;
    size_t len, len2;

    cr_assert(asprintf(&in, "%s\n\n%s\r\n%s", q, h, q) > 0);
    write_file(path_of("in.ndjson"), in, strlen(in));
    cr_assert_eq(run(path_of("in.ndjson"),
                     ARGS("compute", "--ndjson", path_of("in.ndjson")), &out,
                     &len, &err),
                 0, "%s", err);
    free(err);
    cr_assert_eq(run(path_of("in.ndjson"), ARGS("compute", "--ndjson"), &out2,
                     &len2, &err),
                 0, "%s", err);
    cr_assert_eq(len, len2);
    cr_assert_eq(memcmp(out, out2, len), 0);
    cr_assert_eq(strncmp(out, "{\"line\":1,", 10), 0);
    cr_assert_not_null(strstr(out, "\n{\"line\":3,"));
    cr_assert_not_null(strstr(out, "\n{\"line\":4,"));
    free(err);
    free(out);
    free(out2);
    free(in);
    free(q);
    free(h);
}

/* simulate, bridge and study, each with a good and a bad line. */
Test(cli_ndjson, every_document_command_answers_its_lines, .init = make_dir,
     .fini = remove_dir)
{
    static const char *const cmds[] = {"simulate", "bridge", "study"};
    static const char *const files[] = {"examples/simulate-half-car.json",
                                        "examples/bridge-half-car.json",
                                        "examples/study-air-steel.json"};

    for (size_t c = 0; c < 3; c++) {
        struct batch b = {0};
        char *doc = example_line(files[c]), *out, *err, **ans;
        size_t len, n, results, problems;
        int st;

        add(&b, doc, "\n");
        add(&b, "{\"speed\":20}", "\r\n");
        add(&b, "", "\n");
        add(&b, doc, "\n");
        batch_write(&b, path_of("in.ndjson"));
        st = run(path_of("in.ndjson"),
                 ARGS(cmds[c], "--ndjson", "--max-body-bytes", "4096", "-"),
                 &out, &len, &err);
        cr_assert_eq(st, 3, "%s: exit %d: %s", cmds[c], st, err);
        ans = split_lines(out, len, &n);
        cr_assert_eq(n, 3, "%s", cmds[c]);
        check_against_single(cmds[c], &b, ans, n, &results, &problems);
        cr_assert_eq(results, 2, "%s", cmds[c]);
        cr_assert_eq(problems, 1, "%s", cmds[c]);
        free(ans);
        free(out);
        free(err);
        free(doc);
        batch_free(&b);
    }
}

/* ---- shards ------------------------------------------------------------- */

Test(cli_ndjson, shards_together_answer_every_line_once_with_the_same_bytes,
     .init = make_dir, .fini = remove_dir)
{
    static const size_t ns[] = {1, 3, 7};
    struct batch b;
    char *all, *err, **whole;
    size_t len, nwhole;

    mixed_batch(&b);
    batch_write(&b, path_of("in.ndjson"));
    cr_assert_eq(run(path_of("in.ndjson"),
                     ARGS("compute", "--ndjson", "--max-body-bytes", "4096",
                          path_of("in.ndjson")),
                     &all, &len, &err),
                 3);
    free(err);
    whole = split_lines(all, len, &nwhole);
    for (size_t s = 0; s < 3; s++) {
        size_t seen[MAX_LINES] = {0}, total = 0;

        for (size_t i = 0; i < ns[s]; i++) {
            char shard[32], *out, **ans;
            size_t olen, n;
            int st;

            snprintf(shard, sizeof(shard), "%zu/%zu", i, ns[s]);
            st = run(path_of("in.ndjson"),
                     ARGS("compute", "--ndjson", "--shard", shard,
                          "--max-body-bytes", "4096", path_of("in.ndjson")),
                     &out, &olen, &err);
            cr_assert(st == 0 || st == 3, "shard %s: exit %d", shard, st);
            ans = split_lines(out, olen, &n);
            for (size_t k = 0; k < n; k++) {
                const char *rest;
                size_t ln = answer_line(ans[k], &rest);
                bool found = false;

                cr_assert_eq((ln - 1) % ns[s], i, "line %zu in shard %s", ln,
                             shard);
                seen[ln - 1]++;
                for (size_t w = 0; w < nwhole; w++)
                    found |= strcmp(whole[w], ans[k]) == 0;
                cr_assert(found, "shard %s: line %zu not as unsharded", shard,
                          ln);
            }
            /* A shard whose lines are all results exits 0. */
            total += n;
            free(ans);
            free(out);
            free(err);
        }
        cr_assert_eq(total, nwhole, "N = %zu", ns[s]);
        for (size_t i = 0; i < b.n; i++)
            cr_assert_eq(
                seen[i], b.at[i].blank && b.too_long_at != i + 1 ? 0 : 1,
                "N = %zu: line %zu answered %zu times", ns[s], i + 1, seen[i]);
    }
    free(whole);
    free(all);
    batch_free(&b);
}

/* A shard of good lines only is 0, of a bad one 3. */
Test(cli_ndjson, a_shard_exit_status_is_its_own_lines, .init = make_dir,
     .fini = remove_dir)
{
    char *q = example_line("examples/quarter-car.json"), *in, *out, *err;
    size_t len;

    cr_assert(asprintf(&in, "%s\n{\n%s\n", q, q) > 0);
    write_file(path_of("in.ndjson"), in, strlen(in));
    cr_assert_eq(run(path_of("in.ndjson"),
                     ARGS("compute", "--ndjson", "--shard=0/2", "-"), &out,
                     &len, &err),
                 0);
    cr_assert_eq(strncmp(out, "{\"line\":1,", 10), 0);
    cr_assert_not_null(strstr(out, "\n{\"line\":3,"));
    free(out);
    free(err);
    cr_assert_eq(run(path_of("in.ndjson"),
                     ARGS("compute", "--ndjson", "--shard", "1/2", "-"), &out,
                     &len, &err),
                 3);
    cr_assert_eq(strncmp(out, "{\"line\":2,\"type\":", 17), 0, "%s", out);
    free(out);
    free(err);
    free(in);
    free(q);
}

/* ---- usage -------------------------------------------------------------- */

Test(cli_ndjson, bad_command_lines_exit_2_with_one_line_and_no_output,
     .init = make_dir, .fini = remove_dir)
{
    static const char *const bad[][6] = {
        {"compute", "--ndjson", "--shard", "3/3", NULL},
        {"compute", "--ndjson", "--shard", "0/0", NULL},
        {"compute", "--ndjson", "--shard", "-1/3", NULL},
        {"compute", "--ndjson", "--shard", "1/-3", NULL},
        {"compute", "--ndjson", "--shard", "+1/3", NULL},
        {"compute", "--ndjson", "--shard", "1/2x", NULL},
        {"compute", "--ndjson", "--shard", "1/", NULL},
        {"compute", "--ndjson", "--shard", "1", NULL},
        {"compute", "--ndjson", "--shard", " 1/2", NULL},
        {"compute", "--ndjson", "--shard", "0/1000001", NULL},
        {"compute", "--ndjson", "--shard", "99999999999999999999999/3", NULL},
        {"compute", "--ndjson", "--shard", NULL},
        {"compute", "--shard", "0/2", NULL},
        {"simulate", "--progress", NULL},
        {"bridge", "--no-progress", NULL},
        {"compute", "--ndjson", "--format", "csv", NULL},
        {"study", "--format=csv", "--ndjson", NULL},
        {"compute", "--ndjson=yes", NULL},
        {"serve", "--ndjson", NULL},
        {"serve", "--shard", "0/2", NULL},
        {"compute", "--ndjson", "--no-such-flag", NULL},
        {"compute", "--ndjson", "a.ndjson", "b.ndjson", NULL},
        {"compute", "--ndjson", "/no/such/file.ndjson", NULL},
    };

    write_file(path_of("empty"), "", 0);
    for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
        char *out, *err;
        size_t len;
        int st = run(path_of("empty"), bad[k], &out, &len, &err);

        cr_assert_eq(st, 2, "%s %s %s: exit %d (%s)", bad[k][0], bad[k][1],
                     bad[k][2] ? bad[k][2] : "", st, err);
        cr_assert_eq(len, 0, "stdout: %s", out);
        cr_assert_eq(strncmp(err, "potholed: ", 10), 0, "%s", err);
        cr_assert_eq(strchr(err, '\n'), err + strlen(err) - 1, "%s", err);
        free(out);
        free(err);
    }
}

/* The valid edges: N = 1 and N = 1e6, I = N - 1; --help still works. */
Test(cli_ndjson, shard_edges_and_help, .init = make_dir, .fini = remove_dir)
{
    static const char *const ok[] = {"0/1", "999999/1000000", "0/1000000"};
    char *q = example_line("examples/quarter-car.json"), *out, *err;
    size_t len;

    write_file(path_of("in.ndjson"), q, strlen(q));
    for (size_t k = 0; k < 3; k++) {
        int st = run(path_of("in.ndjson"),
                     ARGS("compute", "--ndjson", "--shard", ok[k], "-"), &out,
                     &len, &err);

        cr_assert_eq(st, 0, "%s: %s", ok[k], err);
        cr_assert_eq(len > 0, k != 1, "%s", ok[k]);
        free(out);
        free(err);
    }
    cr_assert_eq(run(path_of("in.ndjson"),
                     ARGS("compute", "--ndjson", "--help"), &out, &len, &err),
                 0);
    cr_assert_not_null(strstr(out, "--shard I/N"));
    cr_assert_not_null(strstr(out, "--ndjson"));
    free(out);
    free(err);
    free(q);
}

/* Without --ndjson a document followed by another is refused, with a hint. */
Test(cli_ndjson, two_documents_without_ndjson_are_refused_with_a_hint,
     .init = make_dir, .fini = remove_dir)
{
    char *q = example_line("examples/quarter-car.json"), *in, *out, *err;
    size_t len;

    cr_assert(asprintf(&in, "%s\n%s\n", q, q) > 0);
    write_file(path_of("in.ndjson"), in, strlen(in));
    cr_assert_eq(
        run(path_of("in.ndjson"), ARGS("compute", "-"), &out, &len, &err), 2);
    cr_assert_eq(len, 0);
    cr_assert_not_null(strstr(err, "line 2, column 1: end of input expected "
                                   "(one document per request; for one "
                                   "document a line, use --ndjson)"),
                       "%s", err);
    free(out);
    free(err);
    free(in);
    free(q);
}

/* ---- streaming ---------------------------------------------------------- */

/*
 * 20,000 lines and a line of 80 MB (too long: skipped unread) stream in
 * bounded memory: the child's peak RSS stays under 64 MiB (96 MiB under
 * AddressSanitizer, whose shadow and allocator add their own), though the
 * input is larger than that, and every line is answered in order.
 */
Test(cli_ndjson, a_large_input_streams_in_bounded_memory, .init = make_dir,
     .fini = remove_dir, .timeout = 60)
{
    size_t lines = 20000, huge = (size_t)80 << 20;
    char *q = example_line("examples/quarter-car.json"), *err;
    FILE *f = fopen(path_of("big.ndjson"), "wb");
    char *zs = malloc(1 << 20);
    struct child c;
    struct rusage ru;
    size_t got = 0, n = 0, expect_line = 1;
    char buf[65536], tail[64] = "";
    long limit_kib =
#ifdef ND_ASAN
        96 * 1024;
#else
        64 * 1024;
#endif

    cr_assert_not_null(f);
    cr_assert_not_null(zs);
    memset(zs, 'z', 1 << 20);
    for (size_t i = 0; i < lines / 2; i++)
        fprintf(f, "%s\n", q);
    fputs("{\"a\":\"", f);
    for (size_t i = 0; i < huge >> 20; i++)
        fwrite(zs, 1, 1 << 20, f);
    fputs("\"}\n", f);
    for (size_t i = 0; i < lines / 2; i++)
        fprintf(f, "%s\n", q);
    cr_assert_eq(fclose(f), 0);
    free(zs);

    spawn(&c, path_of("big.ndjson"), NULL, path_of("err"),
          ARGS("compute", "--ndjson", "--no-progress"));
    /* Counts the answer lines and checks their numbers as they come. */
    for (;;) {
        ssize_t r = read(c.out, buf, sizeof(buf));

        if (r < 0 && errno == EINTR)
            continue;
        cr_assert_geq(r, 0);
        if (r == 0)
            break;
        for (ssize_t i = 0; i < r; i++) {
            if (got < sizeof(tail) - 1)
                tail[got] = buf[i];
            got++;
            if (buf[i] == '\n') {
                char want[32];

                tail[got < sizeof(tail) ? got : sizeof(tail) - 1] = '\0';
                snprintf(want, sizeof(want), "{\"line\":%zu,", expect_line);
                cr_assert_eq(strncmp(tail, want, strlen(want)), 0,
                             "answer %zu: %s", n + 1, tail);
                n++;
                expect_line++;
                got = 0;
            }
        }
    }
    close(c.out);
    cr_assert_eq(reap(&c, &ru), 3); /* the huge line is a problem */
    err = read_file(path_of("err"), NULL);
    cr_assert_str_eq(err, "");
    free(err);
    cr_assert_eq(n, lines + 1);
    cr_assert_lt(ru.ru_maxrss, limit_kib, "peak RSS %ld KiB for %zu MB input",
                 ru.ru_maxrss, huge >> 20);
    cr_log_info("peak RSS %ld KiB", ru.ru_maxrss);
    free(q);
}

/* A reader that goes away: potholed exits 1, quietly, without hanging. */
Test(cli_ndjson, a_closed_stdout_exits_1_quietly, .init = make_dir,
     .fini = remove_dir)
{
    char *q = example_line("examples/quarter-car.json"), *err, first[16];
    FILE *f = fopen(path_of("in.ndjson"), "wb");
    struct child c;

    cr_assert_not_null(f);
    for (int i = 0; i < 5000; i++)
        fprintf(f, "%s\n", q);
    cr_assert_eq(fclose(f), 0);
    spawn(&c, path_of("in.ndjson"), NULL, path_of("err"),
          ARGS("compute", "--ndjson"));
    /* Some of the answers, then the pipe is closed. */
    cr_assert_eq(read(c.out, first, sizeof(first)), (ssize_t)sizeof(first));
    cr_assert_eq(strncmp(first, "{\"line\":1,", 10), 0);
    close(c.out);
    cr_assert_eq(reap(&c, NULL), 1);
    err = read_file(path_of("err"), NULL);
    cr_assert_str_eq(err, "", "stderr: %s", err);
    free(err);
    free(q);
}

/* Reads one line from fd within 10 s (into buf, NUL-terminated). */
static void read_line_within(int fd, char *buf, size_t cap)
{
    size_t n = 0;
    double deadline = now_s() + 10;

    while (n == 0 || buf[n - 1] != '\n') {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        ssize_t r;

        cr_assert_lt(now_s(), deadline, "no answer while the input waits");
        if (poll(&p, 1, 100) <= 0)
            continue;
        r = read(fd, buf + n, 1); /* a byte at a time: never past the line */
        cr_assert_eq(r, 1);
        n++;
        cr_assert_lt(n, cap);
    }
    buf[n] = '\0';
}

/* From a pipe, each answer comes out while the next line is still to be
 * written: a program at the other end of a pipeline sees it at once. */
Test(cli_ndjson, answers_are_flushed_while_the_input_waits, .init = make_dir,
     .fini = remove_dir)
{
    char *q = example_line("examples/quarter-car.json"), *err;
    char *line = malloc(65536);
    struct child c;

    cr_assert_not_null(line);
    spawn(&c, NULL, NULL, path_of("err"), ARGS("compute", "--ndjson"));
    for (int i = 1; i <= 3; i++) {
        char want[32];

        cr_assert_eq(write(c.in, q, strlen(q)), (ssize_t)strlen(q));
        cr_assert_eq(write(c.in, "\n", 1), 1);
        read_line_within(c.out, line, 65536);
        snprintf(want, sizeof(want), "{\"line\":%d,\"vehicle_id\"", i);
        cr_assert_eq(strncmp(line, want, strlen(want)), 0, "%.60s", line);
    }
    close(c.in);
    cr_assert_eq(read(c.out, line, 65536), 0, "more than the three answers");
    close(c.out);
    cr_assert_eq(reap(&c, NULL), 0);
    err = read_file(path_of("err"), NULL);
    cr_assert_str_eq(err, "");
    free(err);
    free(line);
    free(q);
}

/* --progress off a terminal: the summary line at the end, on stderr. */
Test(cli_ndjson, progress_ends_with_the_summary, .init = make_dir,
     .fini = remove_dir)
{
    char *q = example_line("examples/quarter-car.json"), *in, *out, *err;
    const char *last;
    size_t len;

    cr_assert(asprintf(&in, "%s\n\n{\n%s\n", q, q) > 0);
    write_file(path_of("in.ndjson"), in, strlen(in));
    cr_assert_eq(run(path_of("in.ndjson"),
                     ARGS("compute", "--ndjson", "--progress", "-"), &out, &len,
                     &err),
                 3);
    cr_assert_gt(strlen(err), 0);
    cr_assert_eq(err[strlen(err) - 1], '\n');
    err[strlen(err) - 1] = '\0';
    last = strrchr(err, '\n') != NULL ? strrchr(err, '\n') + 1 : err;
    cr_assert_eq(
        strncmp(last, "potholed: 3 lines, 2 results, 1 problems, ", 42), 0,
        "%s", last);
    cr_assert_not_null(strstr(last, " s, "));
    cr_assert_eq(strcmp(last + strlen(last) - 8, " lines/s"), 0, "%s", last);
    free(out);
    free(err);
    /* --no-progress: nothing on stderr. */
    cr_assert_eq(run(path_of("in.ndjson"),
                     ARGS("compute", "--ndjson", "--no-progress", "-"), &out,
                     &len, &err),
                 3);
    cr_assert_str_eq(err, "");
    free(out);
    free(err);
    free(in);
    free(q);
}

/* ---- the examples' pipeline --------------------------------------------- */

/* The fields of one CSV line (no quoting: the example's values have no
 * commas), in place. */
static size_t csv_fields(char *line, char **f, size_t max)
{
    size_t n = 0;

    for (char *p = line;; p++) {
        if (n < max)
            f[n] = p;
        n++;
        p += strcspn(p, ",");
        if (*p == '\0')
            break;
        *p = '\0';
    }
    return n;
}

/*
 * fleet (a CSV under DIR_ or the source tree) through csv-to-ndjson.py,
 * potholed compute --ndjson and ndjson-to-csv.py, as docs/cli.md has it:
 * each result row's speed, peak_bound and rms are those of potholed compute
 * on the row's vehicle written by hand; a bad row is a row with its
 * problem.  Returns potholed's exit status.
 */
static int check_fleet_pipeline(const char *fleet)
{
    char cmd[1024], *csv, *fl, *rows[64], *frows[64];
    size_t nrows, nfleet, len;
    int st, pst;
    char *stfile = strdup(path_of("status"));

    snprintf(cmd, sizeof(cmd),
             "python3 examples/csv-to-ndjson.py '%s' | "
             "{ '%s' compute --ndjson; echo $? > '%s'; } | "
             "python3 examples/ndjson-to-csv.py '%s'",
             fleet, POTHOLED_BIN, stfile, fleet);
    csv = fx_run(cmd, &st);
    cr_assert_eq(st, 0, "the pipeline failed: %s", csv);
    fl = read_file(stfile, NULL);
    pst = atoi(fl);
    free(fl);
    free(stfile);
    /* The fleet's rows and the result's rows. */
    fl = read_file(fleet, &len);
    nfleet = 0;
    for (char *p = strtok(fl, "\n"); p != NULL; p = strtok(NULL, "\n"))
        frows[nfleet++] = p;
    nrows = 0;
    for (char *p = strtok(csv, "\n"); p != NULL; p = strtok(NULL, "\n"))
        rows[nrows++] = p;
    cr_assert_str_eq(rows[0], "name,speed,contact,peak_bound,rms,problem");
    cr_assert_eq(nrows, nfleet, "%zu result rows for %zu vehicles", nrows - 1,
                 nfleet - 1);
    for (size_t k = 1; k < nrows; k++) {
        char *r[8], *v[8], doc[1024], *out, *err;
        size_t olen;
        json_t *j;
        bool number_row = true;

        cr_assert_eq(csv_fields(rows[k], r, 8), 6, "%s", rows[k]);
        cr_assert_eq(csv_fields(frows[k], v, 8), 6);
        cr_assert_str_eq(r[0], v[0], "row %zu", k);
        for (int i = 1; i < 6; i++)
            number_row &= strspn(v[i], "0123456789.e+-") == strlen(v[i]);
        snprintf(doc, sizeof(doc),
                 "{\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":%s,"
                 "\"unsprung_mass\":%s,\"suspension_stiffness\":%s,"
                 "\"tire_stiffness\":%s},\"irregularity\":" ROAD
                 ",\"speed\":%s}",
                 v[1], v[2], v[3], v[4], v[5]);
        if (!number_row) {
            cr_assert_str_eq(r[1], "");
            cr_assert_gt(strlen(r[5]), 0, "no problem for %s", v[0]);
            continue;
        }
        write_file(path_of("one.json"), doc, strlen(doc));
        cr_assert_eq(run(path_of("one.json"),
                         ARGS("compute", path_of("one.json")), &out, &olen,
                         &err),
                     0, "%s: %s", doc, err);
        j = fx_parse(out);
        /* Both sides print the shortest text that reads back as the same
         * double: the values are equal, not close. */
        cr_assert_eq(strtod(r[1], NULL),
                     json_real_value(json_object_get(j, "speed")));
        cr_assert_str_eq(r[2], "1");
        cr_assert_eq(strtod(r[3], NULL),
                     json_real_value(
                         json_array_get(json_object_get(j, "peak_bound"), 0)),
                     "%s: peak_bound %s", v[0], r[3]);
        cr_assert_eq(
            strtod(r[4], NULL),
            json_real_value(json_array_get(json_object_get(j, "rms"), 0)),
            "%s: rms %s", v[0], r[4]);
        cr_assert_str_eq(r[5], "");
        json_decref(j);
        free(out);
        free(err);
    }
    free(fl);
    free(csv);
    return pst;
}

Test(cli_ndjson, the_fleet_csv_pipeline_gives_the_single_runs_numbers,
     .init = make_dir, .fini = remove_dir)
{
    char *fleet = fx_read("examples/fleet.csv", NULL), *bad;

    cr_assert_eq(check_fleet_pipeline(POTHOLED_SRCDIR "/examples/fleet.csv"),
                 0);
    /* A row whose stiffness is no number: that row alone is a problem. */
    cr_assert(asprintf(&bad, "%sbroken,36000,4000,soft,2.4e7,20\n", fleet) > 0);
    write_file(path_of("fleet.csv"), bad, strlen(bad));
    cr_assert_eq(check_fleet_pipeline(path_of("fleet.csv")), 3);
    free(bad);
    free(fleet);
}

/* An answer of megabytes (a long time history) is written as it is
 * formatted, and is still the single run's bytes. */
Test(cli_ndjson, a_large_answer_streams_with_the_single_runs_bytes,
     .init = make_dir, .fini = remove_dir)
{
    char *doc = example_line("examples/simulate-half-car.json"), *big, *in;
    char *out, *err, *want, **ans;
    const char *rest;
    size_t len, n;
    bool ok;
    json_t *j = fx_parse(doc);

    /* 20 s at 5 kHz: 100,001 samples of two forces, some 4.7 MB. */
    json_object_set_new(j, "duration", json_integer(20));
    json_object_set_new(j, "sample_rate", json_integer(5000));
    big = json_dumps(j, JSON_COMPACT);
    cr_assert_not_null(big);
    json_decref(j);
    cr_assert(asprintf(&in, "%s\n%s\n", big, big) > 0);
    write_file(path_of("in.ndjson"), in, strlen(in));
    cr_assert_eq(run(path_of("in.ndjson"), ARGS("simulate", "--ndjson", "-"),
                     &out, &len, &err),
                 0, "%s", err);
    ans = split_lines(out, len, &n);
    cr_assert_eq(n, 2);
    want = single("simulate", big, &ok);
    cr_assert(ok);
    cr_assert_gt(strlen(want), (size_t)4 << 20);
    for (size_t k = 0; k < 2; k++) {
        cr_assert_eq(answer_line(ans[k], &rest), k + 1);
        cr_assert_eq(strlen(rest) + 2, strlen(want));
        cr_assert_eq(memcmp(rest, want + 1, strlen(rest)), 0);
    }
    free(want);
    free(ans);
    free(out);
    free(err);
    free(in);
    free(big);
    free(doc);
}

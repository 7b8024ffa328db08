/*
 * test_cli: the command line end to end.  Each test runs the real binary
 * (POTHOLED_BIN) as a child process on a request document, from a file or
 * from stdin, reads its stdout and stderr fully, and checks the response
 * (the examples under examples/, with the paper's numbers) or the RFC 9457
 * problem document and the exit status of every class of refused input,
 * including a genuine internal failure (500) under a small address space.
 */
#include <complex.h>
#include <criterion/criterion.h>
#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "fixtures.h"
#include "pipeline/pipeline.h"

#ifndef POTHOLED_BIN
#error "POTHOLED_BIN must name the potholed binary under test"
#endif

/* The binary under test is built with the same sanitizer flags as we are. */
#if defined(__SANITIZE_ADDRESS__)
#define CLI_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CLI_ASAN 1
#endif
#endif

#ifndef CLI_TIMEOUT_S
#define CLI_TIMEOUT_S 20.0 /* then the child is killed */
#endif
#define G 9.80665

extern char **environ;

/* ---- running the binary ------------------------------------------------ */

struct cli_opts {
    const char *input; /* written to the child's stdin; NULL: empty  */
    size_t inlen;
    rlim_t as_limit;       /* RLIMIT_AS of the child in bytes; 0: none */
    const char *extra_env; /* one more "NAME=value", or NULL          */
};

struct cli_run {
    int exit_status; /* -1 when the child did not exit normally */
    int term_signal; /* the signal that ended it, else 0        */
    bool timed_out;
    char *out, *err; /* NUL-terminated */
    size_t outlen, errlen;
};

struct buf {
    char *p;
    size_t len, cap;
};

static void buf_reserve(struct buf *b, size_t more)
{
    if (b->len + more + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;

        while (b->len + more + 1 > cap)
            cap *= 2;
        b->p = realloc(b->p, cap);
        cr_assert_not_null(b->p, "out of memory reading the child");
        b->cap = cap;
    }
}

static double now_s(void)
{
    struct timespec ts;

    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/*
 * The environment of the child: ours without POTHOLED_* (which would change
 * the limits under test), plus extra, which replaces any variable of its
 * name.  The strings are borrowed.
 */
static char **child_env(const char *extra)
{
    size_t n = 0, k = 0;
    char **env;

    while (environ[n] != NULL)
        n++;
    env = calloc(n + 2, sizeof(*env));
    if (env == NULL)
        return NULL;
    for (size_t i = 0; i < n; i++) {
        size_t name = strcspn(environ[i], "=") + 1; /* with the '=' */

        if (strncmp(environ[i], "POTHOLED_", 9) != 0 &&
            (extra == NULL || strncmp(environ[i], extra, name) != 0))
            env[k++] = environ[i];
    }
    if (extra != NULL)
        env[k++] = (char *)extra;
    env[k] = NULL;
    return env;
}

/* In the child, between fork and exec: only async-signal-safe calls. */
static void exec_child(int in[2], int out[2], int err[2], rlim_t as_limit,
                       char *const *argv, char *const *env)
{
    struct rlimit rl;

    if (dup2(in[0], 0) < 0 || dup2(out[1], 1) < 0 || dup2(err[1], 2) < 0)
        _exit(127);
    close(in[0]);
    close(in[1]);
    close(out[0]);
    close(out[1]);
    close(err[0]);
    close(err[1]);
    signal(SIGPIPE, SIG_DFL); /* an ignored signal stays so across exec */
    setpgid(0, 0);            /* a timeout kills the child's whole group */
    if (as_limit != 0) {
        rl.rlim_cur = as_limit;
        rl.rlim_max = as_limit;
        if (setrlimit(RLIMIT_AS, &rl) != 0)
            _exit(126);
    }
    execve(POTHOLED_BIN, argv, env);
    _exit(127);
}

/* Reads what fd has into b; false at end of file. */
static bool drain(int fd, struct buf *b)
{
    ssize_t got;

    buf_reserve(b, 65536);
    got = read(fd, b->p + b->len, b->cap - b->len - 1);
    if (got < 0) {
        cr_assert(errno == EINTR || errno == EAGAIN, "read: %s",
                  strerror(errno));
        return true;
    }
    b->len += (size_t)got;
    return got > 0;
}

/*
 * Runs POTHOLED_BIN with args (NULL-terminated, after the program name),
 * feeding o->input on stdin, and collects everything.  A child still running
 * after CLI_TIMEOUT_S is killed (r->timed_out).
 */
static void cli_run(struct cli_run *r, const struct cli_opts *o,
                    const char *const *args)
{
    int in[2], out[2], err[2], st;
    const char *argv[16];
    char **env;
    size_t nargs = 0, written = 0;
    struct buf bo = {0}, be = {0};
    struct pollfd pf[3];
    double deadline;
    bool killed = false;
    pid_t pid;

    memset(r, 0, sizeof(*r));
    argv[nargs++] = POTHOLED_BIN;
    for (; args[nargs - 1] != NULL; nargs++) {
        cr_assert_lt(nargs, 15, "too many arguments");
        argv[nargs] = args[nargs - 1];
    }
    argv[nargs] = NULL;
    env = child_env(o->extra_env);
    cr_assert_not_null(env);
    cr_assert_eq(pipe(in), 0);
    cr_assert_eq(pipe(out), 0);
    cr_assert_eq(pipe(err), 0);
    signal(SIGPIPE, SIG_IGN); /* a child that stops reading is no crash */

    pid = fork();
    cr_assert_neq(pid, -1, "fork: %s", strerror(errno));
    if (pid == 0)
        exec_child(in, out, err, o->as_limit, (char *const *)argv, env);
    free(env);
    close(in[0]);
    close(out[1]);
    close(err[1]);
    fcntl(in[1], F_SETFL, fcntl(in[1], F_GETFL) | O_NONBLOCK);
    pf[0].fd = o->input != NULL && o->inlen > 0 ? in[1] : -1;
    if (pf[0].fd < 0)
        close(in[1]);
    pf[0].events = POLLOUT;
    pf[1].fd = out[0];
    pf[1].events = POLLIN;
    pf[2].fd = err[0];
    pf[2].events = POLLIN;

    deadline = now_s() + CLI_TIMEOUT_S;
    while (pf[0].fd >= 0 || pf[1].fd >= 0 || pf[2].fd >= 0) {
        double left = deadline - now_s();
        int n;

        if (left <= 0 && !killed) {
            kill(-pid, SIGKILL);
            kill(pid, SIGKILL);
            killed = true;
        } else if (killed && left < -2.0) {
            break; /* something still holds the pipes: give up on them */
        }
        n = poll(pf, 3, killed ? 100 : (int)(left * 1000) + 1);
        if (n < 0) {
            cr_assert_eq(errno, EINTR, "poll: %s", strerror(errno));
            continue;
        }
        if (pf[0].fd >= 0 && pf[0].revents != 0) {
            ssize_t w = write(pf[0].fd, o->input + written, o->inlen - written);

            if (w > 0)
                written += (size_t)w;
            if ((w < 0 && errno != EAGAIN && errno != EINTR) ||
                written == o->inlen) {
                close(pf[0].fd); /* EPIPE: the child stopped reading */
                pf[0].fd = -1;
            }
        }
        for (int i = 1; i < 3; i++)
            if (pf[i].fd >= 0 && pf[i].revents != 0 &&
                !drain(pf[i].fd, i == 1 ? &bo : &be)) {
                close(pf[i].fd);
                pf[i].fd = -1;
            }
    }
    for (int i = 0; i < 3; i++)
        if (pf[i].fd >= 0)
            close(pf[i].fd);
    while (waitpid(pid, &st, 0) < 0)
        cr_assert_eq(errno, EINTR, "waitpid: %s", strerror(errno));

    buf_reserve(&bo, 0);
    buf_reserve(&be, 0);
    bo.p[bo.len] = '\0';
    be.p[be.len] = '\0';
    r->out = bo.p;
    r->outlen = bo.len;
    r->err = be.p;
    r->errlen = be.len;
    r->timed_out = killed;
    r->exit_status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    r->term_signal = WIFSIGNALED(st) ? WTERMSIG(st) : 0;
    cr_assert(!r->timed_out, "potholed ran more than %.0f s", CLI_TIMEOUT_S);
}

static void cli_free(struct cli_run *r)
{
    free(r->out);
    free(r->err);
    memset(r, 0, sizeof(*r));
}

#define ARGS(...) ((const char *const[]){__VA_ARGS__, NULL})

static const struct cli_opts NO_INPUT = {NULL, 0, 0, NULL};

/* ---- documents --------------------------------------------------------- */

static void example_path(char *out, size_t len, const char *name)
{
    snprintf(out, len, "%s/examples/%s", POTHOLED_SRCDIR, name);
}

/* A JSON text that must parse: one value, strictly. */
static json_t *parse(const char *s, size_t len, const char *what)
{
    json_error_t e;
    json_t *j = json_loadb(s, len, JSON_REJECT_DUPLICATES, &e);

    cr_assert_not_null(j, "%s is not one JSON value: line %d: %s\n%.300s", what,
                       e.line, e.text, s);
    return j;
}

static json_t *lit(const char *s)
{
    return parse(s, strlen(s), "a literal of the test");
}

static json_t *load_example(const char *name)
{
    char rel[256];
    size_t len;
    char *s;
    json_t *j;

    snprintf(rel, sizeof(rel), "examples/%s", name);
    s = fx_read(rel, &len);
    j = parse(s, len, rel);
    free(s);
    cr_assert(json_is_object(j), "%s is not an object", rel);
    return j;
}

static char *dump(const json_t *j)
{
    char *s = json_dumps(j, JSON_COMPACT | JSON_REAL_PRECISION(17));

    cr_assert_not_null(s);
    return s;
}

static json_t *get(const json_t *o, const char *key)
{
    json_t *v = json_object_get(o, key);

    cr_assert_not_null(v, "member \"%s\" is missing", key);
    return v;
}

static json_t *at(const json_t *a, size_t i)
{
    json_t *v = json_array_get(a, i);

    cr_assert_not_null(v, "index %zu is missing (array of %zu)", i,
                       json_array_size(a));
    return v;
}

static double num(const json_t *v)
{
    cr_assert(json_is_number(v), "not a number");
    return json_number_value(v);
}

static double num_at(const json_t *a, size_t i)
{
    return num(at(a, i));
}

static double num_get(const json_t *o, const char *key)
{
    return num(get(o, key));
}

static void array_len(const json_t *a, size_t n, const char *what)
{
    cr_assert(json_is_array(a), "%s is not an array", what);
    cr_assert_eq(json_array_size(a), n, "%s has %zu entries, not %zu", what,
                 json_array_size(a), n);
}

/* An array of n numbers, each finite. */
static void numbers(const json_t *a, size_t n, const char *what)
{
    array_len(a, n, what);
    for (size_t i = 0; i < n; i++) {
        json_t *v = json_array_get(a, i);

        cr_assert(json_is_number(v) && isfinite(json_number_value(v)),
                  "%s[%zu] is not a finite number", what, i);
    }
}

static void near(double got, double want, double tol, const char *what)
{
    cr_assert(fx_rel(got, want) <= tol,
              "%s: got %.17g, want %.17g (relative %.3g > %.3g)", what, got,
              want, fx_rel(got, want), tol);
}

/* Every member of o is named in allowed (NULL-terminated). */
static void only(const json_t *o, const char *const *allowed, const char *what)
{
    const char *key;
    json_t *val;

    json_object_foreach((json_t *)o, key, val)
    {
        bool known = false;

        (void)val;
        for (const char *const *a = allowed; *a; a++)
            known |= strcmp(*a, key) == 0;
        cr_assert(known, "%s has an undocumented member \"%s\"", what, key);
    }
}

/* ---- the response document --------------------------------------------- */

static const char *const RESPONSE[] = {"vehicle_id",
                                       "dofs",
                                       "contacts",
                                       "contact_positions",
                                       "modes",
                                       "lemma_residual",
                                       "statically_determinate",
                                       "static_contact_forces",
                                       "speed",
                                       "reference_time",
                                       "harmonics",
                                       "peak_bound",
                                       "rms",
                                       "warnings",
                                       "curves",
                                       NULL};
static const char *const MODE[] = {
    "frequency_hz", "modal_mass", "modal_stiffness", "scaling", "shape", NULL};
static const char *const HARMONIC[] = {
    "frequency_hz", "modes", "gamma",    "phi", "alpha",
    "coefficients", "phase", "envelope", NULL};

/*
 * Checks that stdout of a successful run is one JSON object with every
 * documented member, well formed, and curves only when asked for; returns
 * it (new reference).
 */
static json_t *response(const struct cli_run *r, double speed, bool want_curves)
{
    json_t *o, *modes, *harm, *v;
    const char *id;
    size_t n, m, nh;
    double prev = 0.0;

    cr_assert_eq(r->exit_status, 0, "exit status %d, stderr: %s",
                 r->exit_status, r->err);
    cr_assert_eq(r->errlen, 0, "stderr is not empty: %s", r->err);
    cr_assert_gt(r->outlen, 1);
    cr_assert_eq(memchr(r->out, '\n', r->outlen), r->out + r->outlen - 1,
                 "stdout is not one line ending in a newline");
    o = parse(r->out, r->outlen, "stdout");
    cr_assert(json_is_object(o), "stdout is not a JSON object");
    only(o, RESPONSE, "the response");

    v = get(o, "vehicle_id");
    cr_assert(json_is_string(v));
    id = json_string_value(v);
    cr_assert_eq(strlen(id), 64, "vehicle_id \"%s\" is not 64 digits", id);
    cr_assert_eq(strspn(id, "0123456789abcdef"), 64,
                 "vehicle_id \"%s\" is not lowercase hex", id);
    cr_assert(json_is_integer(get(o, "dofs")));
    cr_assert(json_is_integer(get(o, "contacts")));
    n = (size_t)json_integer_value(get(o, "dofs"));
    m = (size_t)json_integer_value(get(o, "contacts"));
    cr_assert(n >= 1 && m >= 1 && m <= n);
    numbers(get(o, "contact_positions"), m, "contact_positions");
    cr_assert_eq(num_at(get(o, "contact_positions"), 0), 0.0);

    modes = get(o, "modes");
    array_len(modes, n, "modes");
    for (size_t j = 0; j < n; j++) {
        json_t *mo = at(modes, j);
        double f = num_get(mo, "frequency_hz");

        only(mo, MODE, "a mode");
        cr_assert(f > 0 && f >= prev, "mode %zu: frequency %g not ascending", j,
                  f);
        prev = f;
        cr_assert_gt(num_get(mo, "modal_mass"), 0);
        cr_assert_gt(num_get(mo, "modal_stiffness"), 0);
        numbers(get(mo, "scaling"), m, "scaling");
        numbers(get(mo, "shape"), n, "shape");
    }
    cr_assert_geq(num_get(o, "lemma_residual"), 0);
    cr_assert(json_is_boolean(get(o, "statically_determinate")));
    numbers(get(o, "static_contact_forces"), m, "static_contact_forces");
    cr_assert_eq(num_get(o, "speed"), speed);
    cr_assert_gt(num_get(o, "reference_time"), 0);

    harm = get(o, "harmonics");
    cr_assert(json_is_array(harm));
    nh = json_array_size(harm);
    cr_assert(nh >= 1 && nh <= n);
    for (size_t h = 0; h < nh; h++) {
        json_t *ho = at(harm, h), *idx = get(ho, "modes");

        only(ho, HARMONIC, "a harmonic");
        cr_assert_gt(num_get(ho, "frequency_hz"), 0);
        cr_assert(json_is_array(idx) && json_array_size(idx) >= 1);
        for (size_t i = 0; i < json_array_size(idx); i++)
            cr_assert(json_is_integer(at(idx, i)));
        cr_assert_gt(num_get(ho, "gamma"), 0);
        cr_assert(json_is_null(get(ho, "phi")) ||
                  json_is_number(get(ho, "phi")));
        if (!json_is_null(get(ho, "alpha")))
            numbers(get(ho, "alpha"), m, "alpha");
        numbers(get(ho, "coefficients"), m, "coefficients");
        numbers(get(ho, "phase"), m, "phase");
        numbers(get(ho, "envelope"), m, "envelope");
    }
    numbers(get(o, "peak_bound"), m, "peak_bound");
    numbers(get(o, "rms"), m, "rms");
    for (size_t p = 0; p < m; p++) {
        double sum = 0.0, sq = 0.0, env = 0.0, pk;
        bool single = true;

        for (size_t h = 0; h < nh; h++) {
            double c = num_at(get(at(harm, h), "coefficients"), p);

            sum += c;
            sq += c * c;
            env += num_at(get(at(harm, h), "envelope"), p);
            single &= json_array_size(get(at(harm, h), "modes")) == 1;
        }
        pk = num_at(get(o, "peak_bound"), p);
        if (single) {
            /* One mode a harmonic: the groups of equal frequencies are the
             * harmonics, the same sums in the same order (the last bit). */
            near(pk, sum, 1e-14, "peak_bound");
            near(num_at(get(o, "rms"), p), sqrt(sq / 2), 1e-14, "rms");
        } else {
            /* Close modes beat: between the amplitudes at t_free and the
             * envelopes (docs/model.md section 4). */
            cr_assert_geq(pk, sum * (1 - 1e-14), "peak_bound %g < %g", pk, sum);
            cr_assert_leq(pk, env * (1 + 1e-14), "peak_bound %g > %g", pk, env);
        }
    }
    v = get(o, "warnings");
    cr_assert(json_is_array(v));
    for (size_t i = 0; i < json_array_size(v); i++) {
        cr_assert(json_is_object(at(v, i)));
        cr_assert(json_is_string(get(at(v, i), "code")));
        cr_assert(json_is_string(get(at(v, i), "message")));
        cr_assert(json_is_number(get(at(v, i), "value")));
    }
    cr_assert_eq(json_object_get(o, "curves") != NULL, want_curves, "curves %s",
                 want_curves ? "missing" : "not asked for");
    return o;
}

/* Runs a request document given as JSON on stdin; returns the response. */
static json_t *compute(const json_t *req, bool want_curves)
{
    char *s = dump(req);
    struct cli_opts o = {s, strlen(s), 0, NULL};
    struct cli_run r;
    json_t *res;

    cli_run(&r, &o, ARGS("compute", "-"));
    res = response(&r, num_get(req, "speed"), want_curves);
    cli_free(&r);
    free(s);
    return res;
}

static json_t *compute_example(const char *name, double speed, bool want_curves)
{
    char path[4096];
    struct cli_run r;
    json_t *res;

    example_path(path, sizeof(path), name);
    cli_run(&r, &NO_INPUT, ARGS("compute", path));
    res = response(&r, speed, want_curves);
    cli_free(&r);
    return res;
}

static json_t *harmonic(const json_t *res, size_t h)
{
    return at(get(res, "harmonics"), h);
}

static void modes_are(const json_t *res, size_t h, size_t first, size_t cnt)
{
    json_t *idx = get(harmonic(res, h), "modes");

    array_len(idx, cnt, "modes of a harmonic");
    for (size_t i = 0; i < cnt; i++)
        cr_assert_eq(json_integer_value(at(idx, i)), (json_int_t)(first + i),
                     "harmonic %zu: mode %zu", h, i);
}

/* ---- the problem document ---------------------------------------------- */

static const char *const PROBLEM[] = {"type",   "title",  "status",
                                      "detail", "errors", NULL};

/*
 * Checks a refused run: exit 2 (4xx) or 1 (5xx), nothing on stdout, and one
 * problem document on stderr with the given status and type, whose errors[0]
 * points at pointer (NULL: errors must be empty).  Returns the document.
 */
static json_t *problem(const struct cli_run *r, int status, const char *type,
                       const char *pointer)
{
    json_t *p, *errs, *v;

    cr_assert_eq(r->exit_status, status >= 500 ? 1 : 2,
                 "exit status %d, stderr: %s", r->exit_status, r->err);
    cr_assert_eq(r->outlen, 0, "stdout is not empty: %.200s", r->out);
    cr_assert_gt(r->errlen, 1);
    cr_assert_eq(memchr(r->err, '\n', r->errlen), r->err + r->errlen - 1,
                 "stderr is not one line: %s", r->err);
    p = parse(r->err, r->errlen, "stderr");
    cr_assert(json_is_object(p), "stderr is not a JSON object: %s", r->err);
    only(p, PROBLEM, "the problem document");
    v = get(p, "type");
    cr_assert(json_is_string(v));
    cr_assert_str_eq(json_string_value(v), type, "type %s, want %s: %s",
                     json_string_value(v), type, r->err);
    v = get(p, "title");
    cr_assert(json_is_string(v) && json_string_length(v) > 0);
    v = get(p, "status");
    cr_assert(json_is_integer(v));
    cr_assert_eq(json_integer_value(v), status, "status %d, want %d: %s",
                 (int)json_integer_value(v), status, r->err);
    v = get(p, "detail");
    cr_assert(json_is_string(v) && json_string_length(v) > 0);
    errs = get(p, "errors");
    cr_assert(json_is_array(errs));
    for (size_t i = 0; i < json_array_size(errs); i++) {
        json_t *e = at(errs, i);

        cr_assert(json_is_string(get(e, "pointer")));
        cr_assert(json_is_string(get(e, "message")));
    }
    if (pointer == NULL) {
        cr_assert_eq(json_array_size(errs), 0, "%s", r->err);
    } else {
        const char *got;

        cr_assert_geq(json_array_size(errs), 1, "%s", r->err);
        got = json_string_value(get(at(errs, 0), "pointer"));
        cr_assert_str_eq(got, pointer, "pointer \"%s\", want \"%s\": %s", got,
                         pointer, r->err);
    }
    return p;
}

static const char *detail(const json_t *p)
{
    return json_string_value(get(p, "detail"));
}

/* Sends body (len bytes) on stdin; checks and returns the problem. */
static json_t *refuse_raw(const char *body, size_t len, int status,
                          const char *type, const char *pointer)
{
    struct cli_opts o = {body, len, 0, NULL};
    struct cli_run r;
    json_t *p;

    cli_run(&r, &o, ARGS("compute", "-"));
    p = problem(&r, status, type, pointer);
    cli_free(&r);
    return p;
}

/* refuse_raw of a request built as JSON; takes req over. */
static void refuse(json_t *req, int status, const char *type,
                   const char *pointer)
{
    char *s = dump(req);

    json_decref(refuse_raw(s, strlen(s), status, type, pointer));
    free(s);
    json_decref(req);
}

#define INVALID "/problems/invalid-request"
#define SYNTAX  "/problems/malformed-json"
#define LIMIT   "/problems/limit-exceeded"

static json_t *quarter_car(void)
{
    return load_example("quarter-car.json");
}

static json_t *vehicle_of(json_t *req)
{
    return get(req, "vehicle");
}

/* ---- independent closed forms for the checks --------------------------- */

/* w R(w) of the cosine pothole (docs/model.md section 3), gamma = f b / v. */
static double complex wr_cosine(double a, double gamma)
{
    return -a * cexp(-I * M_PI * gamma) * sin(M_PI * gamma) /
           (1 - gamma * gamma);
}

static double complex wr_half_sine(double a, double gamma)
{
    return -a * cexp(-I * M_PI * gamma) * 4 * gamma * cos(M_PI * gamma) /
           (1 - 4 * gamma * gamma);
}

/*
 * w R(w) of a piecewise-linear profile at speed v, by composite Simpson on
 * each segment (the integrand is smooth there): independent of the exact
 * segment formula of irregularity.c.
 */
static double complex wr_profile(const double *x, const double *r, size_t n,
                                 double v, double w)
{
    const int sub = 1000; /* even */
    double complex sum = 0;

    for (size_t k = 0; k + 1 < n; k++) {
        double t0 = x[k] / v, dt = (x[k + 1] - x[k]) / v, h = dt / sub;
        double complex seg = 0;

        for (int i = 0; i <= sub; i++) {
            double s = i * h, wt = i == 0 || i == sub ? 1 : i % 2 ? 4 : 2;
            double rr = r[k] + (r[k + 1] - r[k]) * (s / dt);

            seg += wt * rr * cexp(-I * w * (t0 + s));
        }
        sum += seg * h / 3;
    }
    return w * sum;
}

/* ---- the examples ------------------------------------------------------ */

Test(cli, example_quarter_car_paper_values)
{
    json_t *res = compute_example("quarter-car.json", 20, false);
    const double coef[2] = {23906.91634642426, 290199.45977431576};
    const double freq[2] = {2.0474349837805916, 14.285633759783408};

    cr_assert_eq(json_integer_value(get(res, "dofs")), 2);
    cr_assert_eq(json_integer_value(get(res, "contacts")), 1);
    cr_assert(json_is_true(get(res, "statically_determinate")));
    cr_assert_lt(num_get(res, "lemma_residual"), 1e-12);
    /* The static load is one solve with K: a few roundings of 4e5 N. */
    near(num_at(get(res, "static_contact_forces"), 0), G * 40000, 1e-12,
         "static contact force");
    /* t_free = (b + l_max) / v = 1.2 / 20: one division, one rounding. */
    near(num_get(res, "reference_time"), 0.06, 1e-15, "reference_time");
    array_len(get(res, "harmonics"), 2, "harmonics");
    for (size_t h = 0; h < 2; h++) {
        json_t *ho = harmonic(res, h);
        double gamma = freq[h] * 1.2 / 20;

        modes_are(res, h, h, 1);
        /* The eigensolver's rounding, well below the paper's digits. */
        near(num_get(ho, "frequency_hz"), freq[h], 1e-12, "frequency");
        /* The mode itself: the same eigenvalue, the same rounding. */
        near(num_get(at(get(res, "modes"), h), "frequency_hz"), freq[h], 1e-12,
             "mode frequency");
        /* Values computed once by the reference implementation; 1e-9
         * leaves room for another LAPACK's rounding, not for a bug. */
        near(num_at(get(ho, "coefficients"), 0), coef[h], 1e-9, "coefficient");
        /* gamma = f b / v: a product and a quotient of rounded values. */
        near(num_get(ho, "gamma"), gamma, 1e-12, "gamma");
        /* eq. (20) evaluated directly, far from its singularity. */
        near(num_get(ho, "phi"),
             fabs(sin(M_PI * gamma)) / fabs(gamma * gamma - 1), 1e-12, "phi");
        /* One mode per harmonic: C = alpha Phi, to rounding. */
        near(num_at(get(ho, "coefficients"), 0),
             num_at(get(ho, "alpha"), 0) * num_get(ho, "phi"), 1e-12,
             "C = alpha Phi");
        /* One mode: the envelope is the same abs(c), bit for bit. */
        near(num_at(get(ho, "envelope"), 0), num_at(get(ho, "coefficients"), 0),
             1e-15, "envelope");
    }
    cr_assert_eq(json_array_size(get(res, "warnings")), 0);
    json_decref(res);
}

Test(cli, example_read_from_stdin_as_from_file)
{
    char path[4096], *body;
    size_t len;
    struct cli_run a, b, c;
    struct cli_opts o;

    example_path(path, sizeof(path), "quarter-car.json");
    body = fx_read("examples/quarter-car.json", &len);
    o = (struct cli_opts){body, len, 0, NULL};
    cli_run(&a, &NO_INPUT, ARGS("compute", path));
    cli_run(&b, &o, ARGS("compute", "-"));
    cli_run(&c, &o, ARGS("compute")); /* no FILE: stdin */
    json_decref(response(&a, 20, false));
    json_decref(response(&b, 20, false));
    json_decref(response(&c, 20, false));
    cr_assert_str_eq(a.out, b.out);
    cr_assert_str_eq(a.out, c.out);
    cli_free(&a);
    cli_free(&b);
    cli_free(&c);
    free(body);
}

Test(cli, example_matrices_same_vehicle_same_numbers)
{
    char p1[4096], p2[4096];
    struct cli_run a, b;
    json_t *ra, *rb;

    example_path(p1, sizeof(p1), "quarter-car.json");
    example_path(p2, sizeof(p2), "matrices-quarter-car.json");
    cli_run(&a, &NO_INPUT, ARGS("compute", p1));
    cli_run(&b, &NO_INPUT, ARGS("compute", p2));
    ra = response(&a, 20, false);
    rb = response(&b, 20, false);

    cr_assert_str_eq(json_string_value(get(ra, "vehicle_id")),
                     json_string_value(get(rb, "vehicle_id")));
    /* Same content hash, so the engine sees the same M, Kbar, S_v, K_int,
     * l and gravity: the whole response must be the same, byte for byte. */
    cr_assert_str_eq(a.out, b.out);
    near(num_at(get(harmonic(rb, 1), "coefficients"), 0), 290199.45977431576,
         1e-9, "matrices coefficient"); /* as in the quarter-car test */
    json_decref(ra);
    json_decref(rb);
    cli_free(&a);
    cli_free(&b);
}

/*
 * examples/tractor-semitrailer.json: VBI-2D's 5-axle tractor and
 * semitrailer as the articulated model (docs/model.md section 1).  Values
 * computed once by the reference implementation; 1e-9 leaves room for
 * another LAPACK's rounding.  What follows from the model itself is held
 * tighter: the axle distances are VBI-2D's (0, 3, 10.6, 11.7, 12.8 m), the
 * static loads carry the weight of its 40 t, and the pin adds no mode.
 */
Test(cli, example_tractor_semitrailer)
{
    json_t *res = compute_example("tractor-semitrailer.json", 20, false);
    const double freq[8] = {1.410548735940336,  1.5890769411084167,
                            5.23507674698728,   8.850827535858423,
                            10.53530646941407,  11.980748870304886,
                            11.981741052332945, 12.127094425523206};
    const double loads[5] = {55143.369393259476, 105242.32754896361,
                             78225.75511299307, 77293.43435259232,
                             76361.11359219157};
    const double l[5] = {0, 3, 10.6, 11.7, 12.8};
    double sum = 0;

    cr_assert_eq(json_integer_value(get(res, "dofs")), 8);
    cr_assert_eq(json_integer_value(get(res, "contacts")), 5);
    for (size_t p = 0; p < 5; p++) {
        /* A sum and a difference of the given positions. */
        cr_expect_lt(fabs(num_at(get(res, "contact_positions"), p) - l[p]),
                     1e-12);
        near(num_at(get(res, "static_contact_forces"), p), loads[p], 1e-9,
             "static load");
        sum += num_at(get(res, "static_contact_forces"), p);
    }
    /* The loads are K_int S_v K^-1 g M e: they carry g (m_1 + m_2 + the
     * axles) to a few roundings. */
    near(sum, G * (4500 + 31450 + 700 + 1100 + 3 * 750), 1e-12, "weight");
    /* Five axles under three body DOFs: statically indeterminate. */
    cr_assert(json_is_false(get(res, "statically_determinate")));
    near(num_get(res, "lemma_residual"), 0.1296277606591179, 1e-9,
         "lemma_residual");
    for (size_t j = 0; j < 8; j++)
        near(num_get(at(get(res, "modes"), j), "frequency_hz"), freq[j], 1e-9,
             "mode frequency");
    /* t_free = (b + l_max) / v = (0.6 + 12.8) / 20. */
    near(num_get(res, "reference_time"), 0.67, 1e-14, "reference_time");
    /* The trailer axles' two hop modes 0.001 Hz apart are one harmonic. */
    array_len(get(res, "harmonics"), 7, "harmonics");
    modes_are(res, 5, 5, 2);
    cr_assert_eq(json_array_size(get(res, "warnings")), 0);
    json_decref(res);
}

static const double HALF_COEF[3][2] = {{14506.442940643969, 14506.44294064411},
                                       {6876.542736154336, 6876.542736154314},
                                       {83915.66164833684, 81652.77735892143}};

Test(cli, example_half_car_paper_values)
{
    json_t *res = compute_example("half-car.json", 10, true), *cv;
    json_t *modes;

    cr_assert_eq(json_integer_value(get(res, "dofs")), 4);
    cr_assert_eq(json_integer_value(get(res, "contacts")), 2);
    cr_assert_eq(num_at(get(res, "contact_positions"), 1), 3.0);
    cr_assert(json_is_true(get(res, "statically_determinate")));
    for (size_t p = 0; p < 2; p++)
        /* Symmetric axles carry half the weight each, to rounding. */
        near(num_at(get(res, "static_contact_forces"), p), G * 40000 / 2, 1e-12,
             "static contact force");
    /* Two close axle-hop modes (14.26, 14.29 Hz) group at 0.01. */
    array_len(get(res, "harmonics"), 3, "harmonics");
    modes_are(res, 0, 0, 1);
    modes_are(res, 1, 1, 1);
    modes_are(res, 2, 2, 2);
    modes = get(res, "modes");
    /* The mean of the grouped modes' frequencies, to its last bit. */
    near(num_get(harmonic(res, 2), "frequency_hz"),
         (num_get(at(modes, 2), "frequency_hz") +
          num_get(at(modes, 3), "frequency_hz")) /
             2,
         1e-15, "grouped frequency");
    for (size_t h = 0; h < 3; h++)
        for (size_t p = 0; p < 2; p++)
            /* Reference values; 1e-9 allows another LAPACK's rounding. */
            near(num_at(get(harmonic(res, h), "coefficients"), p),
                 HALF_COEF[h][p], 1e-9, "half-car coefficient");
    /* The beat can reach more than the amplitude at t_free. */
    for (size_t p = 0; p < 2; p++)
        cr_assert_gt(num_at(get(harmonic(res, 2), "envelope"), p),
                     num_at(get(harmonic(res, 2), "coefficients"), p));

    cv = get(res, "curves");
    only(cv,
         (const char *const[]){"b_over_v", "phi", "coefficients_vs_b_over_v",
                               "speed", "alpha", "coefficients_vs_speed", NULL},
         "curves");
    numbers(get(cv, "b_over_v"), 200, "curves.b_over_v");
    numbers(get(cv, "speed"), 200, "curves.speed");
    cr_assert_eq(num_at(get(cv, "b_over_v"), 0), 0.005);
    cr_assert_eq(num_at(get(cv, "b_over_v"), 199), 1.0);
    cr_assert_eq(num_at(get(cv, "speed"), 0), 2.0);
    cr_assert_eq(num_at(get(cv, "speed"), 199), 40.0);
    for (size_t k = 1; k < 200; k++)
        /* Evenly spaced: min + (max - min) k / (points - 1), rounded. */
        near(num_at(get(cv, "speed"), k), 2.0 + 38.0 * (double)k / 199.0, 1e-15,
             "speed grid");
    array_len(get(cv, "phi"), 3, "curves.phi");
    array_len(get(cv, "coefficients_vs_b_over_v"), 3, "vs b/v");
    array_len(get(cv, "alpha"), 3, "curves.alpha");
    array_len(get(cv, "coefficients_vs_speed"), 3, "vs speed");
    for (size_t h = 0; h < 3; h++) {
        numbers(at(get(cv, "phi"), h), 200, "curves.phi[h]");
        array_len(at(get(cv, "coefficients_vs_b_over_v"), h), 2, "vs b/v[h]");
        array_len(at(get(cv, "alpha"), h), 2, "alpha[h]");
        array_len(at(get(cv, "coefficients_vs_speed"), h), 2, "vs v[h]");
        for (size_t p = 0; p < 2; p++) {
            numbers(at(at(get(cv, "coefficients_vs_b_over_v"), h), p), 200,
                    "vs b/v[h][p]");
            numbers(at(at(get(cv, "alpha"), h), p), 200, "alpha[h][p]");
            numbers(at(at(get(cv, "coefficients_vs_speed"), h), p), 200,
                    "vs v[h][p]");
        }
    }
    json_decref(res);
}

/* Index of the grid value nearest x. */
static size_t nearest(const json_t *grid, double x)
{
    size_t best = 0;

    for (size_t k = 1; k < json_array_size(grid); k++)
        if (fabs(num_at(grid, k) - x) < fabs(num_at(grid, best) - x))
            best = k;
    return best;
}

Test(cli, half_car_b_over_v_curve_matches_a_separate_run)
{
    json_t *res = compute_example("half-car.json", 10, true), *cv, *req, *one;
    size_t k;
    double bv;

    cv = get(res, "curves");
    k = nearest(get(cv, "b_over_v"), 0.1); /* the request's b/v: 1 m / 10 */
    bv = num_at(get(cv, "b_over_v"), k);
    cr_assert_lt(fabs(bv - 0.1), 0.0025, "grid point %zu = %g", k, bv);
    req = load_example("half-car.json");
    json_object_del(req, "curves");
    json_object_set_new(get(req, "irregularity"), "width", json_real(bv * 10));
    one = compute(req, false);
    array_len(get(one, "harmonics"), 3, "harmonics");
    for (size_t h = 0; h < 3; h++) {
        json_t *ho = harmonic(one, h);

        /* Same formula on the same inputs; the curve stretches b/v
         * through b = (b/v) v, one rounding of the width. */
        near(num_at(at(get(cv, "phi"), h), k), num_get(ho, "phi"), 1e-12,
             "phi curve");
        for (size_t p = 0; p < 2; p++)
            /* The same coefficients from the same width: rounding only. */
            near(num_at(at(at(get(cv, "coefficients_vs_b_over_v"), h), p), k),
                 num_at(get(ho, "coefficients"), p), 1e-12,
                 "coefficient vs b/v");
    }
    json_decref(one);
    json_decref(req);
    json_decref(res);
}

Test(cli, half_car_speed_curve_matches_a_separate_run)
{
    json_t *res = compute_example("half-car.json", 10, true), *cv, *req, *one;
    size_t k;
    double v;

    cv = get(res, "curves");
    k = nearest(get(cv, "speed"), 10); /* the request's speed */
    v = num_at(get(cv, "speed"), k);
    cr_assert_lt(fabs(v - 10), 0.1, "grid point %zu = %g", k, v);
    req = load_example("half-car.json");
    json_object_del(req, "curves");
    json_object_set_new(req, "speed", json_real(v));
    one = compute(req, false);
    array_len(get(one, "harmonics"), 3, "harmonics");
    for (size_t h = 0; h < 3; h++) {
        json_t *ho = harmonic(one, h);

        for (size_t p = 0; p < 2; p++) {
            /* Same formula at the same speed: rounding only. */
            near(num_at(at(at(get(cv, "coefficients_vs_speed"), h), p), k),
                 num_at(get(ho, "coefficients"), p), 1e-12,
                 "coefficient vs speed");
            /* alpha: the same sum at the same speed, rounding only. */
            near(num_at(at(at(get(cv, "alpha"), h), p), k),
                 num_at(get(ho, "alpha"), p), 1e-12, "alpha vs speed");
        }
    }
    json_decref(one);
    json_decref(req);
    json_decref(res);
}

Test(cli, example_profile_matches_an_independent_spectrum)
{
    json_t *req = load_example("profile.json");
    json_t *irr = get(req, "irregularity"), *jx = get(irr, "x");
    json_t *jr = get(irr, "elevation"), *res;
    double x[64], r[64], amp = 0, v = num_get(req, "speed");
    size_t n = json_array_size(jx);

    cr_assert(n >= 3 && n <= 64 && json_array_size(jr) == n);
    for (size_t i = 0; i < n; i++) {
        x[i] = num_at(jx, i);
        r[i] = num_at(jr, i);
        amp = fmax(amp, fabs(r[i]));
        cr_assert(i == 0 || x[i] > x[i - 1]);
    }
    cr_assert(r[0] == 0 && r[n - 1] == 0 && x[0] == 0 && amp > 0.01);
    res = compute_example("profile.json", v, false);
    /* t_free = b / v: one division, one rounding. */
    near(num_get(res, "reference_time"), x[n - 1] / v, 1e-15, "reference_time");
    array_len(get(res, "harmonics"), 2, "harmonics");
    for (size_t h = 0; h < 2; h++) {
        json_t *ho = harmonic(res, h), *mo = at(get(res, "modes"), h);
        double f = num_get(mo, "frequency_hz");
        double a = num_at(get(mo, "scaling"), 0);
        double k = num_get(mo, "modal_stiffness");
        double wr = cabs(wr_profile(x, r, n, v, 2 * M_PI * f));

        modes_are(res, h, h, 1);
        /* One contact at l = 0: S_j = a_j, so C = a_j^2 k~_j |w R(w_j)|.
         * Simpson on 1000 sub-steps per segment is good to ~1e-12. */
        near(num_at(get(ho, "coefficients"), 0), a * a * k * wr, 1e-9,
             "profile coefficient");
        /* Phi = |w R| / max |r_k|: the same Simpson accuracy. */
        near(num_get(ho, "phi"), wr / amp, 1e-9, "profile phi");
        /* alpha = |a_ref| |a k~ S|, a_ref = max |r_k|: products only. */
        near(num_at(get(ho, "alpha"), 0), amp * a * a * k, 1e-12,
             "profile alpha");
        /* gamma = f b / v, rounding only. */
        near(num_get(ho, "gamma"), f * x[n - 1] / v, 1e-12, "gamma");
    }
    json_decref(res);
    json_decref(req);
}

Test(cli, example_sequence_has_no_phi_alpha_but_speed_curves)
{
    json_t *req = load_example("sequence.json");
    json_t *irr = get(req, "irregularity"), *res, *cv, *modes;
    double v = num_get(req, "speed"), b = 0, o[2], bk[2], dk[2];
    bool cosine[2];

    array_len(irr, 2, "the example's irregularities");
    for (size_t k = 0; k < 2; k++) {
        json_t *it = at(irr, k);

        o[k] = num_get(it, "offset");
        bk[k] = num_get(it, "width");
        dk[k] = num_get(it, "depth");
        cosine[k] = strcmp(json_string_value(get(it, "shape")), "cosine") == 0;
        b = fmax(b, o[k] + bk[k]);
    }
    cr_assert(cosine[0] && !cosine[1] && dk[1] < 0 && o[1] == 4);
    res = compute_example("sequence.json", v, true);
    modes = get(res, "modes");
    array_len(get(res, "harmonics"), 3, "harmonics");
    for (size_t h = 0; h < 3; h++) {
        json_t *ho = harmonic(res, h);

        cr_assert(json_is_null(get(ho, "phi")), "harmonic %zu: phi", h);
        cr_assert(json_is_null(get(ho, "alpha")), "harmonic %zu: alpha", h);
        /* gamma of the overall extent b = max(o_k + b_k), to rounding. */
        near(num_get(ho, "gamma"), num_get(ho, "frequency_hz") * b / v, 1e-12,
             "gamma");
    }
    /* The single-mode harmonics from the closed forms of docs/model.md 3-4:
     * |c_jp| = |a_jp| k~_j |S_j| |sum_k w R_k e^{-i w o_k / v}|. */
    for (size_t h = 0; h < 2; h++) {
        json_t *mo = at(modes, h);
        double f = num_get(mo, "frequency_hz"), w = 2 * M_PI * f;
        double k = num_get(mo, "modal_stiffness");
        json_t *sc = get(mo, "scaling");
        double complex wr = 0, S = 0;

        modes_are(res, h, h, 1);
        for (size_t i = 0; i < 2; i++) {
            double g = f * bk[i] / v;

            wr += (cosine[i] ? wr_cosine(dk[i], g) : wr_half_sine(dk[i], g)) *
                  cexp(-I * w * o[i] / v);
            S += num_at(sc, i) *
                 cexp(-I * w * num_at(get(res, "contact_positions"), i) / v);
        }
        for (size_t p = 0; p < 2; p++)
            /* Closed forms far from their singularities: rounding only,
             * through cancellation in the sums. */
            near(num_at(get(harmonic(res, h), "coefficients"), p),
                 fabs(num_at(sc, p)) * k * cabs(S) * cabs(wr), 1e-9,
                 "sequence coefficient");
    }
    cv = get(res, "curves");
    only(cv,
         (const char *const[]){"speed", "alpha", "coefficients_vs_speed", NULL},
         "curves");
    cr_assert(json_is_null(get(cv, "alpha")), "curves.alpha is not null");
    numbers(get(cv, "speed"), 100, "curves.speed");
    array_len(get(cv, "coefficients_vs_speed"), 3, "vs speed");
    for (size_t h = 0; h < 3; h++) {
        json_t *ch = at(get(cv, "coefficients_vs_speed"), h);

        array_len(ch, 2, "vs speed[h]");
        numbers(at(ch, 0), 100, "vs speed[h][0]");
        numbers(at(ch, 1), 100, "vs speed[h][1]");
    }
    json_decref(res);
    json_decref(req);
}

/* ---- refused requests: JSON -------------------------------------------- */

Test(cli, malformed_json_names_line_and_column)
{
    const char body[] = "{\n  \"speed\": 20,\n  \"vehicle\": }\n";
    json_t *p = refuse_raw(body, strlen(body), 400, SYNTAX, NULL);

    cr_assert_eq(strncmp(detail(p), "line 3, column ", 15), 0, "%s", detail(p));
    json_decref(p);
}

Test(cli, duplicate_keys_are_malformed)
{
    json_t *req = quarter_car();
    char *s = dump(req), *body = malloc(strlen(s) + 16);
    json_t *p;

    /* {"vehicle": ..., "speed": 20} -> {"speed":1,"vehicle": ...} */
    cr_assert_not_null(body);
    sprintf(body, "{\"speed\":1,%s", s + 1);
    p = refuse_raw(body, strlen(body), 400, SYNTAX, NULL);
    cr_assert_not_null(strstr(detail(p), "duplicate"), "%s", detail(p));
    json_decref(p);
    free(body);
    free(s);
    json_decref(req);
}

Test(cli, empty_body_is_malformed)
{
    json_decref(refuse_raw("", 0, 400, SYNTAX, NULL));
}

Test(cli, invalid_utf8_is_malformed)
{
    const char body[] = "{\"vehicle\": {\"model\": \"quarter\xff\xfe\"}, "
                        "\"speed\": 1}";

    json_decref(refuse_raw(body, strlen(body), 400, SYNTAX, NULL));
}

Test(cli, body_not_an_object)
{
    json_decref(refuse_raw("[]", 2, 422, INVALID, ""));
}

Test(cli, non_finite_number)
{
    json_t *req = quarter_car();
    char *s, *at1;
    json_t *p;

    json_object_set_new(req, "speed", json_integer(123456789));
    s = dump(req);
    at1 = strstr(s, "123456789");
    cr_assert_not_null(at1);
    memcpy(at1, "1e999    ", 9); /* JSON allows the spaces */
    /* The reader refuses the overflow before the codec sees /speed, and
     * names both the member and the text. */
    p = refuse_raw(s, strlen(s), 422, INVALID, "/speed");
    cr_assert_not_null(strstr(detail(p), "1e999"), "%s", detail(p));
    json_decref(p);
    free(s);
    json_decref(req);
}

Test(cli, body_over_max_body_bytes)
{
    char path[4096], lim[32], *body;
    size_t len;
    struct cli_run r;
    struct cli_opts o;

    example_path(path, sizeof(path), "half-car.json");
    cli_run(&r, &NO_INPUT, ARGS("compute", "--max-body-bytes", "100", path));
    json_decref(problem(&r, 413, "/problems/body-too-large", NULL));
    cli_free(&r);
    /* The same through stdin, with the --flag=value form. */
    body = fx_read("examples/half-car.json", &len);
    cr_assert_gt(len, 100);
    o = (struct cli_opts){body, len, 0, NULL};
    cli_run(&r, &o, ARGS("compute", "--max-body-bytes=100", "-"));
    json_decref(problem(&r, 413, "/problems/body-too-large", NULL));
    cli_free(&r);
    /* A limit of exactly the body's size lets it through. */
    snprintf(lim, sizeof(lim), "%zu", len);
    cli_run(&r, &o, ARGS("compute", "--max-body-bytes", lim, "-"));
    json_decref(response(&r, 10, true));
    cli_free(&r);
    free(body);
}

/* ---- refused requests: members ----------------------------------------- */

Test(cli, wrong_type)
{
    json_t *req = quarter_car();

    json_object_set_new(req, "speed", json_string("fast"));
    refuse(req, 422, INVALID, "/speed");
}

Test(cli, unknown_member_at_the_root)
{
    json_t *req = quarter_car();

    json_object_set_new(req, "speeed", json_integer(20));
    refuse(req, 422, INVALID, "/speeed");
}

Test(cli, unknown_member_in_the_vehicle)
{
    json_t *req = quarter_car(), *v = vehicle_of(req);

    json_object_set(v, "sprung_mas", get(v, "sprung_mass"));
    json_object_del(v, "sprung_mass");
    refuse(req, 422, INVALID, "/vehicle/sprung_mas");
}

Test(cli, missing_member)
{
    json_t *req = quarter_car();

    json_object_del(req, "speed");
    refuse(req, 422, INVALID, "/speed");
}

/* ---- refused requests: out of range ------------------------------------ */

Test(cli, speed_zero)
{
    json_t *req = quarter_car();

    json_object_set_new(req, "speed", json_integer(0));
    refuse(req, 422, INVALID, "/speed");
}

Test(cli, negative_width)
{
    json_t *req = quarter_car();

    json_object_set_new(get(req, "irregularity"), "width", json_real(-1.2));
    refuse(req, 422, INVALID, "/irregularity/width");
}

Test(cli, zero_depth)
{
    json_t *req = quarter_car();

    json_object_set_new(get(req, "irregularity"), "depth", json_integer(0));
    refuse(req, 422, INVALID, "/irregularity/depth");
}

/*
 * Finite but extreme magnitudes are refused at the member, before they can
 * overflow into a NaN (they once reached the encoder and gave a 500).
 */
Test(cli, extreme_speed)
{
    json_t *req = quarter_car();

    json_object_set_new(req, "speed", json_real(1e-310));
    refuse(req, 422, INVALID, "/speed");
}

Test(cli, extreme_depth)
{
    json_t *req = quarter_car();

    json_object_set_new(get(req, "irregularity"), "depth", json_real(1e308));
    refuse(req, 422, INVALID, "/irregularity/depth");
}

Test(cli, extreme_width)
{
    json_t *req = quarter_car();

    json_object_set_new(get(req, "irregularity"), "width", json_real(1e300));
    refuse(req, 422, INVALID, "/irregularity/width");
}

Test(cli, extreme_stiffness)
{
    json_t *req = quarter_car();

    json_object_set_new(get(req, "vehicle"), "tire_stiffness",
                        json_real(1e300));
    refuse(req, 422, INVALID, "/vehicle/tire_stiffness");
}

Test(cli, negative_frequency_tolerance)
{
    json_t *req = quarter_car();

    json_object_set_new(req, "frequency_tolerance", json_integer(-1));
    refuse(req, 422, INVALID, "/frequency_tolerance");
}

Test(cli, grid_of_one_point)
{
    json_t *req = quarter_car();

    json_object_set_new(req, "curves",
                        lit("{\"speed\": {\"min\": 1, \"max\": 2, "
                            "\"points\": 1}}"));
    refuse(req, 422, INVALID, "/curves/speed/points");
}

/* ---- refused requests: vehicles ---------------------------------------- */

static json_t *matrices(void)
{
    return load_example("matrices-quarter-car.json");
}

Test(cli, mass_not_symmetric)
{
    json_t *req = matrices();

    json_object_set_new(vehicle_of(req), "mass",
                        lit("[[36000, 1], [0, 4000]]"));
    refuse(req, 422, "/problems/not-symmetric", "/vehicle/mass");
}

Test(cli, mass_not_positive_definite)
{
    json_t *req = matrices();

    json_object_set_new(vehicle_of(req), "mass",
                        lit("[[36000, 0], [0, -4000]]"));
    refuse(req, 422, "/problems/mass-not-positive-definite", "/vehicle/mass");
}

Test(cli, one_axle_rigid_body_is_a_mechanism)
{
    json_t *req = load_example("half-car.json");

    json_object_del(req, "curves");
    cr_assert_eq(json_array_remove(get(vehicle_of(req), "axles"), 1), 0);
    /* One axle holds heave but not pitch: K is singular. */
    refuse(req, 422, "/problems/stiffness-not-positive-definite", "/vehicle");
}

Test(cli, sensor_of_wrong_width)
{
    json_t *req = matrices();

    json_object_set_new(vehicle_of(req), "sensor", lit("[[0, 1, 0]]"));
    refuse(req, 422, "/problems/dimension-mismatch", "/vehicle/sensor/0");
}

/* ---- refused requests: irregularities ---------------------------------- */

static json_t *profile_request(const char *x, const char *elevation)
{
    json_t *req = load_example("profile.json"), *irr = get(req, "irregularity");

    json_object_set_new(irr, "x", lit(x));
    json_object_set_new(irr, "elevation", lit(elevation));
    return req;
}

Test(cli, profile_x_not_increasing)
{
    refuse(profile_request("[0, 0.5, 0.5, 1]", "[0, -0.01, -0.01, 0]"), 422,
           INVALID, "/irregularity/x/2");
}

Test(cli, profile_not_returning_to_zero)
{
    refuse(profile_request("[0, 0.5, 1, 1.5]", "[0, -0.01, -0.02, -0.01]"), 422,
           INVALID, "/irregularity/elevation/3");
}

Test(cli, b_over_v_curves_for_several_irregularities)
{
    json_t *req = load_example("sequence.json");

    json_object_set_new(get(req, "curves"), "b_over_v",
                        lit("{\"min\": 0.01, \"max\": 1, \"points\": 10}"));
    refuse(req, 422, INVALID, "/curves/b_over_v");
}

/* ---- refused requests: limits ------------------------------------------ */

Test(cli, grid_over_the_points_limit)
{
    json_t *req = quarter_car();

    json_object_set_new(req, "curves",
                        lit("{\"b_over_v\": {\"min\": 0.001, \"max\": 1, "
                            "\"points\": 100001}}"));
    refuse(req, 422, LIMIT, "/curves/b_over_v/points");
}

/* An n x n matrix of integers: diag on the diagonal, off beside it. */
static json_t *band(size_t n, json_int_t diag, json_int_t off)
{
    json_t *a = json_array();

    for (size_t i = 0; i < n; i++) {
        json_t *row = json_array();

        for (size_t j = 0; j < n; j++) {
            json_int_t x = 0;

            if (i == j)
                x = diag;
            else if (i == j + 1 || j == i + 1)
                x = off;
            json_array_append_new(row, json_integer(x));
        }
        json_array_append_new(a, row);
    }
    return a;
}

Test(cli, matrices_over_the_dofs_limit)
{
    const size_t n = 201;
    json_t *req = matrices(), *v = vehicle_of(req), *S, *row;

    /* Masses on a chain of springs, the last one on the tyre. */
    json_object_set_new(v, "mass", band(n, 1000, 0));
    json_object_set_new(v, "free_stiffness", band(n, 2000000, -1000000));
    row = json_array();
    for (size_t j = 0; j < n; j++)
        json_array_append_new(row, json_integer(j == n - 1));
    S = json_array();
    json_array_append_new(S, row);
    json_object_set_new(v, "sensor", S);
    json_object_del(v, "gravity_dofs");
    refuse(req, 422, LIMIT, "/vehicle/mass");
}

Test(cli, rigid_body_over_the_contacts_limit)
{
    json_t *req = load_example("half-car.json"), *axles;
    json_t *proto;

    json_object_del(req, "curves");
    axles = get(vehicle_of(req), "axles");
    proto = json_deep_copy(at(axles, 0));
    json_array_clear(axles);
    for (int i = 0; i < 65; i++) {
        json_t *a = json_deep_copy(proto);

        json_object_set_new(a, "position", json_real(3.0 - 0.1 * i));
        json_array_append_new(axles, a);
    }
    json_decref(proto);
    refuse(req, 422, LIMIT, "/vehicle/axles");
}

/* ---- the command line -------------------------------------------------- */

Test(cli, unknown_flag_is_named)
{
    char path[4096];
    struct cli_run r;

    example_path(path, sizeof(path), "quarter-car.json");
    cli_run(&r, &NO_INPUT, ARGS("compute", "--max-dof", "10", path));
    cr_assert_eq(r.exit_status, 2);
    cr_assert_eq(r.outlen, 0);
    cr_assert_not_null(strstr(r.err, "'--max-dof'"), "%s", r.err);
    cli_free(&r);
    /* A known flag with a value out of its range is named too. */
    cli_run(&r, &NO_INPUT, ARGS("compute", "--max-dofs", "0", path));
    cr_assert_eq(r.exit_status, 2);
    cr_assert_eq(r.outlen, 0);
    cr_assert_not_null(strstr(r.err, "--max-dofs"), "%s", r.err);
    cli_free(&r);
}

/* --help, alone or after a command, prints the usage on stdout: exit 0. */
Test(cli, help_exits_0_with_the_usage_on_stdout)
{
    static const char *const cmds[] = {"compute", "simulate", "serve"};
    struct cli_run r;

    cli_run(&r, &NO_INPUT, ARGS("--help"));
    cr_assert_eq(r.exit_status, 0);
    cr_assert_not_null(strstr(r.out, "Usage:"), "%s", r.out);
    cr_assert_eq(r.errlen, 0, "%s", r.err);
    cli_free(&r);
    for (size_t i = 0; i < sizeof(cmds) / sizeof(cmds[0]); i++) {
        cli_run(&r, &NO_INPUT, ARGS(cmds[i], "--help"));
        cr_expect_eq(r.exit_status, 0, "%s: %d", cmds[i], r.exit_status);
        cr_expect_not_null(strstr(r.out, "Usage:"), "%s", cmds[i]);
        cr_expect_not_null(strstr(r.out, "--max-dofs"), "%s", cmds[i]);
        cr_expect_eq(r.errlen, 0, "%s: %s", cmds[i], r.err);
        cli_free(&r);
        cli_run(&r, &NO_INPUT, ARGS(cmds[i], "--port", "0", "-h"));
        cr_expect_eq(r.exit_status, 0, "%s -h: %d", cmds[i], r.exit_status);
        cr_expect_not_null(strstr(r.out, "Usage:"), "%s", cmds[i]);
        cli_free(&r);
        /* An unknown flag is still refused. */
        cli_run(&r, &NO_INPUT, ARGS(cmds[i], "--no-such-flag"));
        cr_expect_eq(r.exit_status, 2, "%s: %d", cmds[i], r.exit_status);
        cr_expect_eq(r.outlen, 0);
        cli_free(&r);
    }
}

/* One scenario document feeds both commands: the worked examples of
 * docs/api.md. */
Test(cli, one_scenario_file_feeds_compute_and_simulate)
{
    static const char *const files[] = {"half-car-bump.json",
                                        "half-car-pothole.json"};

    for (size_t i = 0; i < sizeof(files) / sizeof(files[0]); i++) {
        char path[4096];
        struct cli_run r;
        json_t *doc;

        example_path(path, sizeof(path), files[i]);
        cli_run(&r, &NO_INPUT, ARGS("compute", path));
        cr_expect_eq(r.exit_status, 0, "%s: %s", files[i], r.err);
        doc = parse(r.out, r.outlen, "stdout");
        cr_expect_eq(json_array_size(get(doc, "peak_bound")), 2);
        cr_expect(json_is_array(get(doc, "warnings")));
        json_decref(doc);
        cli_free(&r);
        cli_run(&r, &NO_INPUT, ARGS("simulate", path));
        cr_expect_eq(r.exit_status, 0, "%s: %s", files[i], r.err);
        doc = parse(r.out, r.outlen, "stdout");
        cr_expect_eq(json_array_size(get(doc, "time")), 2001);
        cr_expect_str_eq(json_string_value(get(doc, "loads")), "dynamic");
        json_decref(doc);
        cli_free(&r);
    }
}

/* serve refuses to start on a token file it cannot use: exit 2, a message
 * naming the flag or variable, and never the token, before listening. */
Test(cli, serve_refuses_a_bad_token_file)
{
    static const char *const contents[] = {"", "two words-SECRET-x-x-x\n",
                                           "SECRET\n", "a-SECRET-x-x-x\n\n"};
    char path[64];
    struct cli_run r;

    for (size_t i = 0; i <= sizeof(contents) / sizeof(contents[0]); i++) {
        char env[128];
        struct cli_opts o = NO_INPUT;

        snprintf(path, sizeof(path), "/tmp/potholed-cli-token-XXXXXX");
        if (i < sizeof(contents) / sizeof(contents[0])) {
            int fd = mkstemp(path);

            cr_assert_geq(fd, 0);
            cr_assert_eq(write(fd, contents[i], strlen(contents[i])),
                         (ssize_t)strlen(contents[i]));
            close(fd);
        } else {
            snprintf(path, sizeof(path), "/tmp/potholed-cli-no-such-file");
        }
        cli_run(&r, &NO_INPUT,
                ARGS("serve", "--port", "0", "--auth-token-file", path));
        cr_expect_eq(r.exit_status, 2, "case %zu: %d", i, r.exit_status);
        cr_expect(strstr(r.err, "--auth-token-file") != NULL, "%s", r.err);
        cr_expect(strstr(r.err, "SECRET") == NULL, "%s", r.err);
        cr_expect(strstr(r.err, "listening") == NULL, "%s", r.err);
        cli_free(&r);
        snprintf(env, sizeof(env), "POTHOLED_AUTH_TOKEN_FILE=%s", path);
        o.extra_env = env;
        cli_run(&r, &o, ARGS("serve", "--port", "0"));
        cr_expect_eq(r.exit_status, 2, "case %zu: %d", i, r.exit_status);
        cr_expect(strstr(r.err, "POTHOLED_AUTH_TOKEN_FILE") != NULL, "%s",
                  r.err);
        cr_expect(strstr(r.err, "SECRET") == NULL, "%s", r.err);
        cli_free(&r);
        unlink(path);
    }
}

/* ---- internal failure -------------------------------------------------- */

#ifdef CLI_ASAN
/* Drops the lines "==pid==WARNING: AddressSanitizer failed to allocate ..."
 * that allocator_may_return_null=1 prints before returning NULL. */
static void drop_asan_warnings(struct cli_run *r)
{
    char *line = r->err, *out = r->err;

    while (*line != '\0') {
        char *end = strchr(line, '\n');
        size_t len = end ? (size_t)(end - line) + 1 : strlen(line);
        bool warning;

        if (end != NULL)
            *end = '\0';
        warning = strncmp(line, "==", 2) == 0 &&
                  strstr(line, "AddressSanitizer failed to allocate");
        if (end != NULL)
            *end = '\n';
        if (!warning) {
            memmove(out, line, len);
            out += len;
        }
        line += len;
    }
    *out = '\0';
    r->errlen = (size_t)(out - r->err);
}
#endif

/*
 * A 500: the quarter car with two curves of 100000 points (within every
 * default limit) needs about 150 MB for its response: 1e6 numbers as
 * jansson values, then a 20 MB text.  The binary with its libraries starts
 * in well under 40 MB of address space, so at 64 MiB it decodes, computes
 * and then fails to encode the response: a genuine out-of-memory that it
 * must report as a 500 problem with exit status 1.  Under AddressSanitizer
 * (SANITIZE=address) RLIMIT_AS cannot be used (the shadow memory alone is
 * terabytes of address space), so there the allocator is told to refuse any
 * single allocation over 8 MB instead: the response text is one.
 */
Test(cli, out_of_memory_is_a_500)
{
    json_t *req = quarter_car();
    char *s;
    struct cli_opts o;
    struct cli_run r;
    json_t *p;

    json_object_set_new(req, "curves",
                        lit("{\"b_over_v\": {\"min\": 0.001, \"max\": 1, "
                            "\"points\": 100000}, \"speed\": {\"min\": 1, "
                            "\"max\": 40, \"points\": 100000}}"));
    s = dump(req);
#ifdef CLI_ASAN
    o = (struct cli_opts){s, strlen(s), 0,
                          "ASAN_OPTIONS=allocator_may_return_null=1:"
                          "max_allocation_size_mb=8"};
#else
    o = (struct cli_opts){s, strlen(s), (rlim_t)64 << 20, NULL};
#endif
    cli_run(&r, &o, ARGS("compute", "-"));
    cr_assert_eq(r.term_signal, 0, "killed by signal %d: %s", r.term_signal,
                 r.err);
#ifdef CLI_ASAN
    drop_asan_warnings(&r);
#endif
    p = problem(&r, 500, "/problems/out-of-memory", NULL);
    cli_free(&r);
    json_decref(p);
    free(s);
    json_decref(req);
}

/* ---- damped vehicles and potholed simulate ----------------------------- */

/* The engine's own time history of a simulate document. */
static void simulate_in_process(const char *doc, size_t len,
                                struct ph_sim_result *res)
{
    struct ph_limits lim;
    struct ph_problem pb;
    struct ph_request rq;
    struct ph_modal md;
    char id[PH_VEHICLE_ID_LEN + 1];

    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_simulate(doc, len, &lim, false, &rq, &pb), PH_OK,
                 "%s", pb.detail);
    cr_assert_eq(pipeline_decompose(&rq.vehicle, id, &md, &pb), PH_OK);
    cr_assert_eq(engine_simulate(&md, &rq, &lim, res, &pb), PH_OK);
    modal_free(&md);
    engine_request_free(&rq);
}

Test(cli, simulate_example_prints_the_history)
{
    static const char *const MEMBERS[] = {
        "vehicle_id",     "contacts",
        "speed",          "duration",
        "sample_rate",    "reference_time",
        "time",           "loads",
        "contact_forces", "peak_force",
        "peak_time",      "static_contact_forces",
        "min_total_load", "dynamic_load_coefficient",
        "warnings",       NULL};
    char path[4096], *body;
    size_t len;
    struct cli_run r, s;
    struct cli_opts o;
    struct ph_sim_result want;
    json_t *doc, *forces;

    example_path(path, sizeof(path), "simulate-half-car.json");
    body = fx_read("examples/simulate-half-car.json", &len);
    simulate_in_process(body, len, &want);
    cli_run(&r, &NO_INPUT, ARGS("simulate", path));
    cr_assert_eq(r.exit_status, 0, "stderr: %s", r.err);
    cr_assert_eq(r.errlen, 0);
    doc = parse(r.out, r.outlen, "stdout");
    only(doc, MEMBERS, "the simulate response");
    cr_assert_str_eq(json_string_value(get(doc, "loads")), "dynamic");
    cr_assert(json_is_array(get(doc, "warnings")));
    cr_assert_eq(json_array_size(get(doc, "time")), 401);
    forces = get(doc, "contact_forces");
    cr_assert_eq(json_array_size(forces), 2);
    for (size_t p = 0; p < 2; p++)
        for (size_t i = 0; i < want.samples; i++)
            cr_assert_eq(num_at(at(forces, p), i),
                         want.force[p * want.samples + i]);
    /* From stdin the same bytes. */
    o = (struct cli_opts){body, len, 0, NULL};
    cli_run(&s, &o, ARGS("simulate", "-"));
    cr_assert_str_eq(s.out, r.out);
    json_decref(doc);
    simulate_free(&want);
    cli_free(&r);
    cli_free(&s);
    free(body);
}

Test(cli, simulate_refusals_exit_2)
{
    struct cli_opts o;
    struct cli_run r;
    static const struct {
        const char *doc, *type, *pointer;
    } cases[] = {
        {"{\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":36000,"
         "\"unsprung_mass\":4000,\"suspension_stiffness\":8e6,"
         "\"tire_stiffness\":2.4e7},\"irregularity\":{\"shape\":\"cosine\","
         "\"depth\":0.01,\"width\":1.2},\"speed\":20,\"duration\":1000,"
         "\"sample_rate\":1001}",
         LIMIT, "/sample_rate"},
        {"{\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":36000,"
         "\"unsprung_mass\":4000,\"suspension_stiffness\":8e6,"
         "\"tire_stiffness\":2.4e7},\"irregularity\":{\"shape\":\"cosine\","
         "\"depth\":0.01,\"width\":1.2},\"speed\":20,\"duration\":1}",
         INVALID, "/sample_rate"},
        {"{\"vehicle_id\":\"9b1a103ab388ce75d749d308c74202f2d40769e4f808831"
         "3b883bdf029f32987\",\"irregularity\":{\"shape\":\"cosine\","
         "\"depth\":0.01,\"width\":1.2},\"speed\":20,\"duration\":1,"
         "\"sample_rate\":10}",
         INVALID, "/vehicle_id"},
    };

    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        o = (struct cli_opts){cases[i].doc, strlen(cases[i].doc), 0, NULL};
        cli_run(&r, &o, ARGS("simulate", "-"));
        json_decref(problem(&r, 422, cases[i].type, cases[i].pointer));
        cli_free(&r);
    }
    cli_run(&r, &NO_INPUT, ARGS("simulate", "a", "b"));
    cr_assert_eq(r.exit_status, 2);
    cli_free(&r);
}

Test(cli, damped_example_has_decaying_harmonics)
{
    char path[4096];
    struct cli_run r;
    json_t *doc, *h;
    size_t i;

    example_path(path, sizeof(path), "damped-half-car.json");
    cli_run(&r, &NO_INPUT, ARGS("compute", path));
    cr_assert_eq(r.exit_status, 0, "stderr: %s", r.err);
    doc = parse(r.out, r.outlen, "stdout");
    cr_assert_str_eq(json_string_value(get(doc, "damping_method")), "exact");
    cr_assert_eq(json_array_size(get(doc, "damped_modes")), 4);
    h = get(doc, "harmonics");
    cr_assert_eq(json_array_size(h), 4);
    for (i = 0; i < 4; i++) {
        json_t *hm = at(h, i);

        cr_assert_gt(num_get(hm, "decay_rate"), 0.0);
        cr_assert(json_is_null(get(hm, "phi")));
        cr_assert(json_is_null(get(hm, "alpha")));
    }
    cr_assert(json_is_null(get(get(doc, "curves"), "alpha")));
    json_decref(doc);
    cli_free(&r);
}

/*
 * harness: the daemon as a child process, HTTP through libcurl and raw
 * sockets, the contract log, /metrics and promtool, request documents and
 * the engine's own answer, for the integration suites (harness.h).
 */
#include "harness.h"

#include <arpa/inet.h>
#include <criterion/criterion.h>
#include <criterion/hooks.h>
#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "pipeline/pipeline.h"
#include "potholed/engine.h"
#include "server/config.h"
#include "json/codec.h"

/* ---- POTHOLED_TEST_SLOW -------------------------------------------------- */

double hx_slow(void)
{
    static double factor; /* 0 until read; the same in every thread */
    const char *s;
    char *end;
    double f;

    if (factor > 0)
        return factor;
    s = getenv("POTHOLED_TEST_SLOW");
    f = 1.0;
    if (s != NULL && *s != '\0') {
        f = strtod(s, &end);
        if (*end != '\0' || !(f >= 1.0 && f <= 100.0)) {
            fprintf(stderr,
                    "POTHOLED_TEST_SLOW=%s: want a factor from 1 to "
                    "100\n",
                    s);
            exit(2);
        }
    }
    factor = f;
    return f;
}

/* In the runner, before any test: the .timeout of every test of the
 * binary (unit suites too) times hx_slow(). */
ReportHook(PRE_ALL)(struct criterion_test_set *set)
{
    double f = hx_slow();

    FOREACH_SET(struct criterion_suite_set * suite, set->suites)
    {
        FOREACH_SET(struct criterion_test * t, suite->tests)
        {
            if (t->data->timeout > 0)
                t->data->timeout *= f;
        }
    }
}

extern char **environ;

/* ---- time --------------------------------------------------------------- */

double hx_now(void)
{
    struct timespec ts;

    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void hx_sleep_ms(long ms)
{
    struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};

    while (nanosleep(&ts, &ts) != 0 && errno == EINTR)
        ;
}

/* ---- a growing buffer --------------------------------------------------- */

struct hx_buf {
    char *p;
    size_t len, cap;
    bool failed; /* out of memory or over HX_BUF_MAX */
};

#define HX_BUF_MAX ((size_t)256 << 20)

static bool buf_add(struct hx_buf *b, const void *data, size_t n)
{
    if (b->failed)
        return false;
    if (b->len + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        char *p;

        while (b->len + n + 1 > cap)
            cap *= 2;
        p = cap <= HX_BUF_MAX ? realloc(b->p, cap) : NULL;
        if (p == NULL) {
            b->failed = true;
            return false;
        }
        b->p = p;
        b->cap = cap;
    }
    memcpy(b->p + b->len, data, n);
    b->len += n;
    b->p[b->len] = '\0';
    return true;
}

/* The buffer's text, never NULL (the caller frees). */
static char *buf_take(struct hx_buf *b, size_t *len)
{
    char *p;

    if (b->p == NULL)
        buf_add(b, "", 0);
    p = b->p;
    if (len != NULL)
        *len = b->len;
    memset(b, 0, sizeof(*b));
    return p != NULL ? p : calloc(1, 1);
}

/* ---- the daemon --------------------------------------------------------- */

#define HX_MAX_DAEMONS 32

/* Every daemon started by this test process, for hx_cleanup. */
static struct {
    pid_t pid;
    char log_path[64];
    bool running, used;
} registry[HX_MAX_DAEMONS];

static pthread_once_t curl_once = PTHREAD_ONCE_INIT;

static void curl_init_once(void)
{
    curl_global_init(CURL_GLOBAL_DEFAULT);
}

static void registry_done(pid_t pid)
{
    for (size_t i = 0; i < HX_MAX_DAEMONS; i++)
        if (registry[i].used && registry[i].pid == pid)
            registry[i].running = false;
}

/* hx_token_file's file, "" when none. */
static char token_path[64];

void hx_cleanup(void)
{
    for (size_t i = 0; i < HX_MAX_DAEMONS; i++) {
        if (!registry[i].used)
            continue;
        if (registry[i].running) {
            /* SIGTERM first, so that the daemon exits as it would in
             * production and valgrind (make test-valgrind) checks its
             * leaks; SIGKILL when it has not exited in time (a request
             * left in flight holds the drain). */
            double deadline = hx_now() + 2.0 * hx_slow();
            bool gone = false;

            kill(registry[i].pid, SIGTERM);
            while (!(gone = waitpid(registry[i].pid, NULL, WNOHANG) != 0) &&
                   hx_now() < deadline)
                hx_sleep_ms(2);
            if (!gone) {
                deadline = hx_now() + 5.0;
                kill(registry[i].pid, SIGKILL);
                while (waitpid(registry[i].pid, NULL, WNOHANG) == 0 &&
                       hx_now() < deadline)
                    hx_sleep_ms(2);
            }
        }
        unlink(registry[i].log_path);
        memset(&registry[i], 0, sizeof(registry[i]));
    }
    if (token_path[0] != '\0') {
        unlink(token_path);
        token_path[0] = '\0';
    }
}

const char *hx_token_file(const char *token)
{
    FILE *f;
    int fd;

    if (token_path[0] != '\0')
        unlink(token_path);
    snprintf(token_path, sizeof(token_path), "/tmp/potholed-token-XXXXXX");
    fd = mkstemp(token_path);
    cr_assert_geq(fd, 0, "mkstemp: %s", strerror(errno));
    f = fdopen(fd, "w");
    cr_assert_not_null(f);
    cr_assert_geq(fprintf(f, "%s\n", token), 0);
    cr_assert_eq(fclose(f), 0);
    return token_path;
}

/* The test's environment without POTHOLED_* (borrowed strings). */
static char **child_env(void)
{
    size_t n = 0, k = 0;
    char **env;

    while (environ[n] != NULL)
        n++;
    env = calloc(n + 1, sizeof(*env));
    cr_assert_not_null(env);
    for (size_t i = 0; i < n; i++)
        if (strncmp(environ[i], "POTHOLED_", 9) != 0)
            env[k++] = environ[i];
    env[k] = NULL;
    return env;
}

/* In the child between fork and exec: async-signal-safe calls only. */
static void exec_daemon(int logfd, pid_t parent, char *const *argv,
                        char *const *env)
{
    int null = open("/dev/null", O_RDONLY);
    sigset_t none;

    if (null < 0 || dup2(null, 0) < 0 || dup2(logfd, 1) < 0 ||
        dup2(logfd, 2) < 0)
        _exit(127);
    for (int fd = 3; fd < 1024; fd++)
        close(fd);
    /* Dies with the test process, whatever ends it. */
    if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent)
        _exit(127);
    signal(SIGPIPE, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    signal(SIGINT, SIG_DFL);
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, NULL);
    execve(POTHOLED_BIN, argv, env);
    _exit(127);
}

char *hx_log(const struct hx_daemon *d)
{
    struct hx_buf b = {0};
    char chunk[65536];
    int fd = open(d->log_path, O_RDONLY | O_CLOEXEC);
    ssize_t got;

    if (fd >= 0) {
        while ((got = read(fd, chunk, sizeof(chunk))) > 0)
            buf_add(&b, chunk, (size_t)got);
        close(fd);
    }
    return buf_take(&b, NULL);
}

/* The port of a complete "listening on 127.0.0.1:PORT" line, else 0. */
static unsigned port_of(const char *log)
{
    static const char KEY[] = "listening on 127.0.0.1:";
    const char *p = strstr(log, KEY);
    char *end;
    unsigned long port;

    if (p == NULL)
        return 0;
    port = strtoul(p + sizeof(KEY) - 1, &end, 10);
    /* The line is complete once its quote (json) or newline (text) is. */
    if (end == p + sizeof(KEY) - 1 || (*end != '"' && *end != '\n') ||
        port == 0 || port > 65535)
        return 0;
    return (unsigned)port;
}

void hx_start(struct hx_daemon *d, const char *const *flags)
{
    const char *argv[48];
    size_t argc = 0, slot = HX_MAX_DAEMONS;
    char **env;
    int logfd, st;
    double deadline;
    pid_t pid;

    pthread_once(&curl_once, curl_init_once);
    memset(d, 0, sizeof(*d));
    d->exit_status = -1;
    for (size_t i = 0; i < HX_MAX_DAEMONS && slot == HX_MAX_DAEMONS; i++)
        if (!registry[i].used)
            slot = i;
    cr_assert_lt(slot, HX_MAX_DAEMONS, "too many daemons in one test");

    argv[argc++] = POTHOLED_BIN;
    argv[argc++] = "serve";
    argv[argc++] = "--port";
    argv[argc++] = "0";
    argv[argc++] = "--bind";
    argv[argc++] = "127.0.0.1";
    for (size_t i = 0; flags != NULL && flags[i] != NULL; i++) {
        cr_assert_lt(argc, 46, "too many flags");
        argv[argc++] = flags[i];
    }
    argv[argc] = NULL;

    snprintf(d->log_path, sizeof(d->log_path), "/tmp/potholed-it-XXXXXX");
    logfd = mkstemp(d->log_path);
    cr_assert_geq(logfd, 0, "mkstemp: %s", strerror(errno));
    env = child_env();
    signal(SIGPIPE, SIG_IGN); /* a daemon that goes away is no crash */

    {
        pid_t parent = getpid();

        pid = fork();
        cr_assert_neq(pid, -1, "fork: %s", strerror(errno));
        if (pid == 0)
            exec_daemon(logfd, parent, (char *const *)argv, env);
    }
    free(env);
    close(logfd);
    d->pid = pid;
    registry[slot].used = true;
    registry[slot].running = true;
    registry[slot].pid = pid;
    memcpy(registry[slot].log_path, d->log_path, sizeof(d->log_path));
    {
        static bool registered;

        if (!registered && atexit(hx_cleanup) == 0)
            registered = true;
    }

    deadline = hx_now() + HX_START_TIMEOUT_S;
    for (;;) {
        char *log = hx_log(d);
        pid_t w;

        d->port = port_of(log);
        if (d->port != 0) {
            free(log);
            return;
        }
        w = waitpid(pid, &st, WNOHANG);
        if (w == pid) {
            d->reaped = true;
            registry_done(pid);
            cr_assert_fail(
                "the daemon exited (status %d) before listening:\n%s",
                WIFEXITED(st) ? WEXITSTATUS(st) : -1, log);
        }
        if (hx_now() > deadline)
            cr_assert_fail("the daemon printed no port within %.0f s:\n%s",
                           HX_START_TIMEOUT_S, log);
        free(log);
        hx_sleep_ms(5);
    }
}

void hx_signal(const struct hx_daemon *d, int sig)
{
    cr_assert(!d->reaped, "the daemon has already exited");
    cr_assert_eq(kill(d->pid, sig), 0, "kill: %s", strerror(errno));
}

bool hx_wait_exit(struct hx_daemon *d, double timeout_s)
{
    double deadline = hx_now() + timeout_s;
    int st;

    if (d->reaped)
        return true;
    for (;;) {
        pid_t w = waitpid(d->pid, &st, WNOHANG);

        if (w == d->pid) {
            d->reaped = true;
            d->exit_status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
            d->term_signal = WIFSIGNALED(st) ? WTERMSIG(st) : 0;
            registry_done(d->pid);
            return true;
        }
        if (w < 0 && errno != EINTR)
            return false;
        if (hx_now() > deadline)
            return false;
        hx_sleep_ms(2);
    }
}

void hx_stop(struct hx_daemon *d, double timeout_s)
{
    char *log;

    hx_signal(d, SIGTERM);
    if (hx_wait_exit(d, timeout_s) && d->exit_status == 0)
        return;
    log = hx_log(d);
    if (!d->reaped) {
        kill(d->pid, SIGKILL);
        hx_wait_exit(d, 5.0);
        cr_assert_fail("the daemon did not exit within %.1f s of SIGTERM:\n%s",
                       timeout_s, log);
    }
    cr_assert_fail(
        "the daemon exited with status %d (signal %d) after SIGTERM:\n%s",
        d->exit_status, d->term_signal, log);
}

bool hx_log_wait(const struct hx_daemon *d, const char *needle,
                 double timeout_s)
{
    double deadline = hx_now() + timeout_s;

    for (;;) {
        char *log = hx_log(d);
        bool found = strstr(log, needle) != NULL;

        free(log);
        if (found)
            return true;
        if (hx_now() > deadline)
            return false;
        hx_sleep_ms(5);
    }
}

static bool str_member_is(const json_t *o, const char *key, const char *want)
{
    const char *s = json_string_value(json_object_get(o, key));

    return s != NULL && strcmp(s, want) == 0;
}

json_t *hx_access_log(const struct hx_daemon *d, const char *method,
                      const char *path, int status, size_t skip,
                      double timeout_s)
{
    double deadline = hx_now() + timeout_s;

    for (;;) {
        char *log = hx_log(d), *line = log, *next;
        size_t seen = 0;

        for (; *line; line = next) {
            json_t *j;

            next = strchr(line, '\n');
            if (next == NULL)
                break; /* a line being written */
            *next++ = '\0';
            j = json_loads(line, 0, NULL);
            if (j != NULL && str_member_is(j, "method", method) &&
                str_member_is(j, "path", path) &&
                json_integer_value(json_object_get(j, "status")) == status &&
                seen++ == skip) {
                free(log);
                return j;
            }
            json_decref(j);
        }
        free(log);
        if (hx_now() > deadline)
            return NULL;
        hx_sleep_ms(5);
    }
}

/* ---- the contract log --------------------------------------------------- */

/* s as a JSON string, with any byte that is not valid UTF-8 made '?'. */
static json_t *json_text(const char *s, size_t len)
{
    json_t *j = json_stringn(s, len);
    char *copy;

    if (j != NULL)
        return j;
    copy = malloc(len + 1);
    if (copy == NULL)
        return NULL;
    for (size_t i = 0; i < len; i++)
        copy[i] = (unsigned char)s[i] < 0x80 && s[i] != '\0' ? s[i] : '?';
    j = json_stringn(copy, len);
    free(copy);
    return j;
}

void hx_contract_log(const char *method, const char *path,
                     const struct hx_resp *r)
{
    const char *file = getenv("POTHOLED_CONTRACT_LOG");
    json_t *o;
    char *line;
    size_t len, done = 0;
    int fd;

    if (file == NULL || file[0] == '\0' || r->status <= 0)
        return;
    o = json_object();
    if (o == NULL)
        return;
    json_object_set_new(o, "method", json_string(method));
    json_object_set_new(o, "path", json_stringn(path, strcspn(path, "?#")));
    json_object_set_new(o, "status", json_integer(r->status));
    json_object_set_new(
        o, "content_type",
        r->content_type != NULL
            ? json_text(r->content_type, strlen(r->content_type))
            : json_null());
    if (r->json != NULL)
        json_object_set(o, "body", r->json);
    else
        json_object_set_new(
            o, "body", json_text(r->body ? r->body : "", r->body ? r->len : 0));
    if (r->headers != NULL)
        json_object_set(o, "headers", r->headers);
    else
        json_object_set_new(o, "headers", json_object());
    line = json_dumps(o, JSON_COMPACT | JSON_REAL_PRECISION(17));
    json_decref(o);
    if (line == NULL)
        return;
    len = strlen(line);
    line[len] = '\n'; /* json_dumps's NUL becomes the newline */
    len++;
    fd = open(file, O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    if (fd >= 0) {
        /* Other test processes append too: one locked write a line. */
        if (flock(fd, LOCK_EX) == 0) {
            while (done < len) {
                ssize_t w = write(fd, line + done, len - done);

                if (w < 0 && errno == EINTR)
                    continue;
                if (w <= 0)
                    break;
                done += (size_t)w;
            }
            flock(fd, LOCK_UN);
        }
        close(fd);
    }
    free(line);
}

/* ---- HTTP through libcurl ----------------------------------------------- */

static bool is_json_type(const char *ct)
{
    size_t n;

    if (ct == NULL)
        return false;
    n = strcspn(ct, "; ");
    return (n == strlen("application/json") &&
            strncasecmp(ct, "application/json", n) == 0) ||
           (n > 5 && strncasecmp(ct + n - 5, "+json", 5) == 0);
}

/* Adds one "Name: value" header line to the headers object. */
static void add_header(json_t *headers, const char *line, size_t n)
{
    const char *colon = memchr(line, ':', n);
    char name[128], *joined;
    const char *v, *end = line + n;
    const char *old;
    size_t nl;

    if (colon == NULL || colon == line ||
        (size_t)(colon - line) >= sizeof(name))
        return;
    nl = (size_t)(colon - line);
    for (size_t i = 0; i < nl; i++)
        name[i] = (char)tolower((unsigned char)line[i]);
    name[nl] = '\0';
    v = colon + 1;
    while (v < end && (*v == ' ' || *v == '\t'))
        v++;
    while (end > v && (end[-1] == '\r' || end[-1] == '\n' || end[-1] == ' ' ||
                       end[-1] == '\t'))
        end--;
    old = json_string_value(json_object_get(headers, name));
    if (old == NULL) {
        json_object_set_new(headers, name, json_text(v, (size_t)(end - v)));
        return;
    }
    joined = malloc(strlen(old) + 2 + (size_t)(end - v) + 1);
    if (joined == NULL)
        return;
    sprintf(joined, "%s, %.*s", old, (int)(end - v), v);
    json_object_set_new(headers, name, json_text(joined, strlen(joined)));
    free(joined);
}

static size_t on_header(char *p, size_t size, size_t n, void *ud)
{
    json_t *headers = ud;
    size_t len = size * n;

    if (len >= 5 && strncmp(p, "HTTP/", 5) == 0)
        json_object_clear(headers); /* a new response (after a 100) */
    else
        add_header(headers, p, len);
    return len;
}

static size_t on_body(char *p, size_t size, size_t n, void *ud)
{
    struct hx_buf *b = ud;

    return buf_add(b, p, size * n) ? size * n : 0;
}

struct source {
    const char *p;
    size_t len, off, chunk;
};

static size_t on_read(char *out, size_t size, size_t n, void *ud)
{
    struct source *s = ud;
    size_t room = size * n, k = s->len - s->off;

    if (k > s->chunk)
        k = s->chunk;
    if (k > room)
        k = room;
    memcpy(out, s->p + s->off, k);
    s->off += k;
    return k;
}

static void resp_init(struct hx_resp *out)
{
    memset(out, 0, sizeof(*out));
    out->headers = json_object();
}

/* hx_http, hx_http_from and hx_http_unlogged: rq from the local address
 * from (NULL: the kernel's choice), recorded in the contract log or not. */
static bool http_send(CURL *curl, unsigned port, const char *from,
                      bool contract, const struct hx_req *rq,
                      struct hx_resp *out)
{
    char url[1024], errbuf[CURL_ERROR_SIZE] = "", iface[64];
    struct curl_slist *hdrs = NULL;
    struct hx_buf body = {0};
    struct source src = {rq->body, rq->len, 0, rq->chunk ? rq->chunk : 1024};
    bool own = curl == NULL, expect = false;
    const char *ct = NULL;
    CURLcode rc;

    pthread_once(&curl_once, curl_init_once);
    resp_init(out);
    if (own)
        curl = curl_easy_init();
    if (curl == NULL || out->headers == NULL) {
        snprintf(out->error, sizeof(out->error), "curl_easy_init failed");
        out->body = calloc(1, 1);
        return false;
    }
    curl_easy_reset(curl); /* keeps the connection */
    snprintf(url, sizeof(url), "http://127.0.0.1:%u%s", port, rq->path);
    curl_easy_setopt(curl, CURLOPT_URL, url);
    curl_easy_setopt(curl, CURLOPT_PROXY, "");
    curl_easy_setopt(curl, CURLOPT_NOPROXY, "*");
    curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(curl, CURLOPT_ERRORBUFFER, errbuf);
    curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS,
                     (long)(HX_HTTP_TIMEOUT_S * 1000));
    curl_easy_setopt(curl, CURLOPT_CONNECTTIMEOUT_MS, 5000L);
    curl_easy_setopt(curl, CURLOPT_HEADERFUNCTION, on_header);
    curl_easy_setopt(curl, CURLOPT_HEADERDATA, out->headers);
    curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, on_body);
    curl_easy_setopt(curl, CURLOPT_WRITEDATA, &body);
    if (from != NULL) {
        snprintf(iface, sizeof(iface), "host!%s", from);
        curl_easy_setopt(curl, CURLOPT_INTERFACE, iface);
    }

    for (size_t i = 0; rq->headers != NULL && rq->headers[i] != NULL; i++) {
        if (strncasecmp(rq->headers[i], "Expect:", 7) == 0)
            expect = true;
        hdrs = curl_slist_append(hdrs, rq->headers[i]);
    }
    if (!expect)
        hdrs = curl_slist_append(hdrs, "Expect:");
    if (rq->chunked)
        hdrs = curl_slist_append(hdrs, "Transfer-Encoding: chunked");
    curl_easy_setopt(curl, CURLOPT_HTTPHEADER, hdrs);

    if (strcmp(rq->method, "HEAD") == 0) {
        curl_easy_setopt(curl, CURLOPT_NOBODY, 1L);
    } else if (rq->chunked) {
        curl_easy_setopt(curl, CURLOPT_POST, 1L);
        curl_easy_setopt(curl, CURLOPT_READFUNCTION, on_read);
        curl_easy_setopt(curl, CURLOPT_READDATA, &src);
    } else if (rq->body != NULL || strcmp(rq->method, "POST") == 0) {
        curl_easy_setopt(curl, CURLOPT_POSTFIELDS, rq->body ? rq->body : "");
        curl_easy_setopt(curl, CURLOPT_POSTFIELDSIZE_LARGE,
                         (curl_off_t)(rq->body ? rq->len : 0));
    } else {
        curl_easy_setopt(curl, CURLOPT_HTTPGET, 1L);
    }
    if (strcmp(rq->method, "GET") != 0 && strcmp(rq->method, "HEAD") != 0 &&
        strcmp(rq->method, "POST") != 0)
        curl_easy_setopt(curl, CURLOPT_CUSTOMREQUEST, rq->method);

    rc = curl_easy_perform(curl);
    curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &out->status);
    curl_easy_getinfo(curl, CURLINFO_NUM_CONNECTS, &out->connects);
    curl_easy_getinfo(curl, CURLINFO_CONTENT_TYPE, &ct);
    if (ct != NULL)
        out->content_type = strdup(ct);
    out->body = buf_take(&body, &out->len);
    if (rc != CURLE_OK) {
        snprintf(out->error, sizeof(out->error), "%s %s: %s (%s)", rq->method,
                 rq->path, curl_easy_strerror(rc), errbuf);
        out->status = 0;
    } else if (is_json_type(out->content_type) && out->len > 0) {
        out->json = json_loadb(out->body, out->len, 0, NULL);
    }
    curl_easy_setopt(curl, CURLOPT_HTTPHEADER, NULL);
    curl_slist_free_all(hdrs);
    if (own)
        curl_easy_cleanup(curl);
    if (out->status > 0 && contract)
        hx_contract_log(rq->method, rq->path, out);
    return out->status > 0;
}

bool hx_http(CURL *curl, unsigned port, const struct hx_req *rq,
             struct hx_resp *out)
{
    return http_send(curl, port, NULL, true, rq, out);
}

bool hx_http_from(CURL *curl, unsigned port, const char *src,
                  const struct hx_req *rq, struct hx_resp *out)
{
    return http_send(curl, port, src, true, rq, out);
}

bool hx_http_unlogged(CURL *curl, unsigned port, const char *src,
                      const struct hx_req *rq, struct hx_resp *out)
{
    return http_send(curl, port, src, false, rq, out);
}

void hx_do(const struct hx_daemon *d, const struct hx_req *rq,
           struct hx_resp *out)
{
    cr_assert(hx_http(NULL, d->port, rq, out), "no response: %s", out->error);
}

void hx_get(const struct hx_daemon *d, const char *path, struct hx_resp *out)
{
    struct hx_req rq = {.method = "GET", .path = path};

    hx_do(d, &rq, out);
}

void hx_post_json(const struct hx_daemon *d, const char *path, const char *body,
                  struct hx_resp *out)
{
    struct hx_req rq = {.method = "POST",
                        .path = path,
                        .headers = HX_FLAGS("Content-Type: application/json"),
                        .body = body,
                        .len = strlen(body)};

    hx_do(d, &rq, out);
}

void hx_resp_free(struct hx_resp *r)
{
    free(r->body);
    free(r->content_type);
    json_decref(r->headers);
    json_decref(r->json);
    memset(r, 0, sizeof(*r));
}

const char *hx_header(const struct hx_resp *r, const char *name)
{
    char low[128];
    size_t i;

    for (i = 0; name[i] && i + 1 < sizeof(low); i++)
        low[i] = (char)tolower((unsigned char)name[i]);
    low[i] = '\0';
    return json_string_value(json_object_get(r->headers, low));
}

json_t *hx_member(const struct hx_resp *r, const char *key)
{
    json_t *v;

    cr_assert(json_is_object(r->json), "the body is not a JSON object: %.300s",
              r->body);
    v = json_object_get(r->json, key);
    cr_assert_not_null(v, "member \"%s\" is missing from %.300s", key, r->body);
    return v;
}

void hx_assert_problem(const struct hx_resp *r, long status, const char *slug)
{
    char type[128];
    json_t *errors;

    snprintf(type, sizeof(type), "/problems/%s", slug);
    cr_assert_eq(r->status, status, "status %ld, expected %ld: %.400s",
                 r->status, status, r->body);
    cr_assert_not_null(r->content_type, "a problem without Content-Type");
    cr_assert_str_eq(r->content_type, "application/problem+json");
    cr_assert_not_null(r->json, "the problem is not JSON: %.300s", r->body);
    cr_assert_str_eq(json_string_value(hx_member(r, "type")), type,
                     "type of %.300s", r->body);
    cr_assert_eq(json_integer_value(hx_member(r, "status")), status);
    cr_assert(json_is_string(hx_member(r, "title")) &&
                  json_string_length(hx_member(r, "title")) > 0,
              "no title in %.300s", r->body);
    cr_assert(json_is_string(hx_member(r, "detail")) &&
                  json_string_length(hx_member(r, "detail")) > 0,
              "no detail in %.300s", r->body);
    errors = hx_member(r, "errors");
    cr_assert(json_is_array(errors), "errors is not an array");
}

/* ---- raw TCP ------------------------------------------------------------ */

int hx_connect(unsigned port)
{
    struct sockaddr_in a;
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0), one = 1;

    if (fd < 0)
        return -1;
    memset(&a, 0, sizeof(a));
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd, (struct sockaddr *)&a, sizeof(a)) != 0) {
        int e = errno;

        close(fd);
        errno = e;
        return -1;
    }
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
    /* A daemon that stops reading fails hx_send instead of hanging it. */
    {
        struct timeval tv = {10, 0};

        setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
    }
    return fd;
}

int hx_connect_from(unsigned port, const char *src)
{
    struct sockaddr_in a;
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);

    if (fd < 0)
        return -1;
    memset(&a, 0, sizeof(a));
    a.sin_family = AF_INET;
    if (inet_pton(AF_INET, src, &a.sin_addr) != 1 ||
        bind(fd, (struct sockaddr *)&a, sizeof(a)) != 0) {
        int e = errno;

        close(fd);
        errno = e;
        return -1;
    }
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd, (struct sockaddr *)&a, sizeof(a)) != 0) {
        int e = errno;

        close(fd);
        errno = e;
        return -1;
    }
    {
        struct timeval tv = {10, 0};

        setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
    }
    return fd;
}

size_t hx_send_lenient(int fd, const void *s, size_t len)
{
    const char *p = s;
    size_t done = 0;

    while (done < len) {
        ssize_t w = send(fd, p + done, len - done, MSG_NOSIGNAL);

        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            break; /* EPIPE, ECONNRESET, or the send timeout */
        done += (size_t)w;
    }
    return done;
}

bool hx_peer_closed(int fd)
{
    char sink[4096];

    for (;;) {
        struct pollfd pf = {fd, POLLIN, 0};
        ssize_t got;

        if (poll(&pf, 1, 0) <= 0)
            return false;
        if (pf.revents & (POLLHUP | POLLERR))
            return true;
        got = recv(fd, sink, sizeof(sink), MSG_DONTWAIT);
        if (got < 0 && errno == EINTR)
            continue;
        if (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
            return false;
        if (got <= 0)
            return true;
    }
}

void hx_send(int fd, const char *s, size_t len)
{
    size_t done = 0;

    while (done < len) {
        ssize_t w = send(fd, s + done, len - done, MSG_NOSIGNAL);

        if (w < 0 && errno == EINTR)
            continue;
        cr_assert_gt(w, 0, "send: %s", strerror(errno));
        done += (size_t)w;
    }
}

void hx_send_str(int fd, const char *s)
{
    hx_send(fd, s, strlen(s));
}

/* How many complete responses buf starts with. */
static size_t complete_responses(const char *buf, size_t len)
{
    size_t count = 0, off = 0, used;

    for (;;) {
        struct hx_resp r;

        used = hx_parse_response(buf + off, len - off, false, &r);
        hx_resp_free(&r);
        if (used == 0)
            return count;
        count++;
        off += used;
    }
}

char *hx_raw_read(int fd, double timeout_s, size_t responses, size_t *len,
                  bool *closed)
{
    struct hx_buf b = {0};
    double deadline = hx_now() + timeout_s;
    char chunk[65536];

    *closed = false;
    for (;;) {
        struct pollfd pf = {fd, POLLIN, 0};
        double left = deadline - hx_now();
        ssize_t got;
        int n;

        if (left <= 0)
            break;
        n = poll(&pf, 1, (int)(left * 1000) + 1);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            break;
        got = recv(fd, chunk, sizeof(chunk), 0);
        if (got < 0 && errno == EINTR)
            continue;
        if (got <= 0) {
            *closed = true; /* end of file, or a reset */
            break;
        }
        buf_add(&b, chunk, (size_t)got);
        if (responses > 0 && complete_responses(b.p, b.len) >= responses)
            break;
    }
    return buf_take(&b, len);
}

/* The first "\r\n\r\n" of buf, or NULL. */
static const char *find_crlfcrlf(const char *buf, size_t len)
{
    for (size_t i = 0; i + 4 <= len; i++)
        if (memcmp(buf + i, "\r\n\r\n", 4) == 0)
            return buf + i;
    return NULL;
}

/* The chunks of a chunked body from at (RFC 9112 section 7.1: size lines
 * in hex, optional extensions, no trailers here): with body NULL only
 * measured (its size in *n), else copied into body.  Returns the offset
 * past the last chunk, or 0 when buf holds no complete body. */
static size_t walk_chunks(const char *buf, size_t len, size_t at, char *body,
                          size_t *n)
{
    *n = 0;
    for (;;) {
        const char *eol = NULL;
        unsigned long long size;
        char *endp;

        for (size_t i = at; i + 1 < len; i++)
            if (buf[i] == '\r' && buf[i + 1] == '\n') {
                eol = buf + i;
                break;
            }
        if (eol == NULL)
            return 0;
        size = strtoull(buf + at, &endp, 16);
        if (endp == buf + at)
            return 0;
        at = (size_t)(eol - buf) + 2;
        if (size == 0)
            return len - at >= 2 && buf[at] == '\r' && buf[at + 1] == '\n'
                       ? at + 2
                       : 0;
        if (len - at < size + 2)
            return 0;
        if (body != NULL)
            memcpy(body + *n, buf + at, size);
        *n += size;
        at += size + 2;
    }
}

/* The rest of hx_parse_response for a chunked body: decoded into out;
 * the bytes used, or 0 when incomplete.  Measured first, so that a
 * reader asking again and again as bytes come copies nothing until the
 * body is whole. */
static size_t parse_chunked(const char *buf, size_t len, size_t at, int status,
                            struct hx_resp *out)
{
    size_t n, end = walk_chunks(buf, len, at, NULL, &n);

    if (end == 0)
        return 0;
    free(out->body);
    out->body = malloc(n + 1);
    if (out->body == NULL)
        return 0;
    walk_chunks(buf, len, at, out->body, &n);
    out->body[n] = '\0';
    out->len = n;
    out->status = status;
    if (hx_header(out, "content-type") != NULL)
        out->content_type = strdup(hx_header(out, "content-type"));
    if (is_json_type(out->content_type) && n > 0)
        out->json = json_loadb(out->body, n, 0, NULL);
    return end;
}

size_t hx_parse_response(const char *buf, size_t len, bool at_eof,
                         struct hx_resp *out)
{
    const char *end, *line, *next;
    size_t head, body_len;
    long long cl = -1;
    int status = 0;

    resp_init(out);
    out->body = calloc(1, 1);
    if (buf == NULL || out->headers == NULL || out->body == NULL)
        return 0;
    end = find_crlfcrlf(buf, len);
    if (end == NULL || len < 12 || strncmp(buf, "HTTP/1.", 7) != 0)
        return 0;
    head = (size_t)(end - buf) + 4;
    if (sscanf(buf + 8, " %3d", &status) != 1 || status < 100)
        return 0;
    line = memchr(buf, '\n', head);
    for (line = line + 1; line < end; line = next + 1) {
        next = memchr(line, '\n', (size_t)(end + 2 - line));
        if (next == NULL)
            break;
        add_header(out->headers, line, (size_t)(next - line));
    }
    {
        const char *v = hx_header(out, "content-length");

        if (v != NULL)
            cl = strtoll(v, NULL, 10);
    }
    {
        const char *te = hx_header(out, "transfer-encoding");

        if (te != NULL && strstr(te, "chunked") != NULL &&
            !(status < 200 || status == 204 || status == 304))
            return parse_chunked(buf, len, head, status, out);
    }
    if (cl >= 0)
        body_len = (size_t)cl;
    else if (status < 200 || status == 204 || status == 304)
        body_len = 0;
    else if (at_eof)
        body_len = len - head;
    else
        return 0;
    if (len - head < body_len)
        return 0;
    free(out->body);
    out->body = malloc(body_len + 1);
    if (out->body == NULL)
        return 0;
    memcpy(out->body, buf + head, body_len);
    out->body[body_len] = '\0';
    out->len = body_len;
    out->status = status;
    if (hx_header(out, "content-type") != NULL)
        out->content_type = strdup(hx_header(out, "content-type"));
    if (is_json_type(out->content_type) && body_len > 0)
        out->json = json_loadb(out->body, body_len, 0, NULL);
    return head + body_len;
}

size_t hx_count_responses(const char *buf, size_t len)
{
    size_t count = 0;

    for (size_t i = 0; i + 7 <= len; i++)
        if ((i == 0 || buf[i - 1] == '\n') &&
            strncmp(buf + i, "HTTP/1.", 7) == 0)
            count++;
    return count;
}

/* ---- /metrics ----------------------------------------------------------- */

double hx_metric(const char *text, const char *sample)
{
    size_t n = strlen(sample);

    for (const char *line = text; line && *line;) {
        const char *next = strchr(line, '\n');

        if (line[0] != '#' && strncmp(line, sample, n) == 0 && line[n] == ' ')
            return strtod(line + n + 1, NULL);
        line = next ? next + 1 : NULL;
    }
    return NAN;
}

double hx_scrape(const struct hx_daemon *d, const char *sample)
{
    struct hx_resp r;
    double v;

    hx_get(d, "/metrics", &r);
    cr_assert_eq(r.status, 200, "GET /metrics: %ld", r.status);
    v = hx_metric(r.body, sample);
    cr_assert(!isnan(v), "no sample %s in /metrics:\n%.2000s", sample, r.body);
    hx_resp_free(&r);
    return v;
}

int hx_promtool(const char *text, size_t len, char **output)
{
    int in[2], out[2], st;
    size_t written = 0;
    struct hx_buf b = {0};
    struct pollfd pf[2];
    double deadline = hx_now() + 30.0;
    pid_t pid;

    cr_assert_eq(pipe(in), 0);
    cr_assert_eq(pipe(out), 0);
    signal(SIGPIPE, SIG_IGN);
    pid = fork();
    cr_assert_neq(pid, -1, "fork: %s", strerror(errno));
    if (pid == 0) {
        if (dup2(in[0], 0) < 0 || dup2(out[1], 1) < 0 || dup2(out[1], 2) < 0)
            _exit(127);
        for (int fd = 3; fd < 1024; fd++)
            close(fd);
        signal(SIGPIPE, SIG_DFL);
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        execlp("promtool", "promtool", "check", "metrics", (char *)NULL);
        _exit(127);
    }
    close(in[0]);
    close(out[1]);
    fcntl(in[1], F_SETFL, fcntl(in[1], F_GETFL) | O_NONBLOCK);
    pf[0].fd = in[1];
    pf[0].events = POLLOUT;
    pf[1].fd = out[0];
    pf[1].events = POLLIN;
    while (pf[1].fd >= 0 && hx_now() < deadline) {
        char chunk[4096];

        if (poll(pf, 2, 100) < 0 && errno != EINTR)
            break;
        if (pf[0].fd >= 0 && pf[0].revents != 0) {
            ssize_t w = write(pf[0].fd, text + written, len - written);

            if (w > 0)
                written += (size_t)w;
            if ((w < 0 && errno != EAGAIN && errno != EINTR) ||
                written == len) {
                close(pf[0].fd);
                pf[0].fd = -1;
            }
        }
        if (pf[1].revents != 0) {
            ssize_t got = read(pf[1].fd, chunk, sizeof(chunk));

            if (got > 0) {
                buf_add(&b, chunk, (size_t)got);
            } else if (got == 0 || errno != EINTR) {
                close(pf[1].fd);
                pf[1].fd = -1;
            }
        }
    }
    if (pf[0].fd >= 0)
        close(pf[0].fd);
    if (pf[1].fd >= 0) {
        close(pf[1].fd);
        kill(pid, SIGKILL);
    }
    while (waitpid(pid, &st, 0) < 0)
        cr_assert_eq(errno, EINTR);
    *output = buf_take(&b, NULL);
    cr_assert_neq(WIFEXITED(st) ? WEXITSTATUS(st) : -1, 127,
                  "promtool could not be run (install Debian's prometheus "
                  "package): %s",
                  *output);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* ---- documents ---------------------------------------------------------- */

json_t *hx_quarter_car(double ms, double mu, double ks, double kt)
{
    json_t *v = json_pack("{s:s, s:f, s:f, s:f, s:f}", "model", "quarter_car",
                          "sprung_mass", ms, "unsprung_mass", mu,
                          "suspension_stiffness", ks, "tire_stiffness", kt);

    cr_assert_not_null(v);
    return v;
}

json_t *hx_matrices_quarter_car(double ms, double mu, double ks, double kt)
{
    json_t *v = json_pack(
        "{s:s, s:[[f,f],[f,f]], s:[[f,f],[f,f]], s:[[f,f]], s:[[f]], s:[f], "
        "s:[i,i]}",
        "model", "matrices", "mass", ms, 0.0, 0.0, mu, "free_stiffness", ks,
        -ks, -ks, ks, "sensor", 0.0, 1.0, "contact_stiffness", kt,
        "contact_positions", 0.0, "gravity_dofs", 1, 1);

    cr_assert_not_null(v);
    return v;
}

char *hx_read_file(const char *relpath, size_t *len)
{
    char path[1024];
    struct hx_buf b = {0};
    char chunk[65536];
    ssize_t got;
    int fd;

    snprintf(path, sizeof(path), "%s/%s", POTHOLED_SRCDIR, relpath);
    fd = open(path, O_RDONLY | O_CLOEXEC);
    cr_assert_geq(fd, 0, "%s: %s", path, strerror(errno));
    while ((got = read(fd, chunk, sizeof(chunk))) > 0)
        cr_assert(buf_add(&b, chunk, (size_t)got), "out of memory");
    close(fd);
    return buf_take(&b, len);
}

json_t *hx_parse(const char *text)
{
    json_error_t e;
    json_t *j = json_loads(text, JSON_REJECT_DUPLICATES, &e);

    cr_assert_not_null(j, "not JSON (line %d: %s): %.300s", e.line, e.text,
                       text);
    return j;
}

json_t *hx_half_car(void)
{
    char *text = hx_read_file("examples/half-car.json", NULL);
    json_t *doc = hx_parse(text), *v = json_object_get(doc, "vehicle");

    free(text);
    cr_assert(json_is_object(v), "examples/half-car.json has no vehicle");
    json_incref(v);
    json_decref(doc);
    return v;
}

/* xorshift32: the same vehicles on every run. */
static double uniform(unsigned *s, double lo, double hi)
{
    *s ^= *s << 13;
    *s ^= *s >> 17;
    *s ^= *s << 5;
    return lo + (hi - lo) * ((double)*s / 4294967296.0);
}

json_t *hx_random_rigid_body(unsigned seed)
{
    unsigned s = seed * 2654435761u + 12345u;
    size_t k = 2 + seed % 3;
    double mass, pos[4], mean = 0.0, radius;
    json_t *axles = json_array(), *v;

    cr_assert_not_null(axles);
    for (int i = 0; i < 4; i++)
        uniform(&s, 0, 1); /* mix the seed in */
    mass = uniform(&s, 8e3, 4e4);
    pos[0] = 0.0;
    for (size_t i = 1; i < k; i++)
        pos[i] = pos[i - 1] - uniform(&s, 1.2, 4.0);
    for (size_t i = 0; i < k; i++)
        mean += pos[i] / (double)k;
    radius = uniform(&s, 1.0, 3.0);
    for (size_t i = 0; i < k; i++) {
        json_t *a = json_pack("{s:f, s:f, s:f, s:f}", "position",
                              pos[i] - mean + uniform(&s, -0.2, 0.2),
                              "unsprung_mass", uniform(&s, 500, 3000),
                              "suspension_stiffness", uniform(&s, 1e6, 8e6),
                              "tire_stiffness", uniform(&s, 3e6, 2e7));

        cr_assert_not_null(a);
        json_array_append_new(axles, a);
    }
    v = json_pack("{s:s, s:f, s:f, s:o}", "model", "rigid_body", "mass", mass,
                  "pitch_inertia", mass * radius * radius, "axles", axles);
    cr_assert_not_null(v);
    return v;
}

json_t *hx_request(json_t *vehicle, double depth, double width, double speed)
{
    json_t *r = json_pack("{s:o, s:{s:s, s:f, s:f}, s:f}", "vehicle", vehicle,
                          "irregularity", "shape", "cosine", "depth", depth,
                          "width", width, "speed", speed);

    cr_assert_not_null(r);
    return r;
}

json_t *hx_vehicle_doc(json_t *vehicle)
{
    json_t *r = json_pack("{s:o}", "vehicle", vehicle);

    cr_assert_not_null(r);
    return r;
}

char *hx_dump(const json_t *json)
{
    char *s = json_dumps(json, JSON_COMPACT | JSON_REAL_PRECISION(17));

    cr_assert_not_null(s);
    return s;
}

char *hx_dump_free(json_t *json)
{
    char *s = hx_dump(json);

    json_decref(json);
    return s;
}

/* ---- the engine's own answer -------------------------------------------- */

void hx_expect_compute(const char *doc, struct hx_expect *ex)
{
    struct ph_config cfg;
    struct ph_problem pb;
    struct ph_request rq;
    struct ph_modal md;
    struct ph_result res;
    size_t H, m;

    memset(ex, 0, sizeof(*ex));
    config_defaults(&cfg);
    error_problem_init(&pb);
    cr_assert_eq(
        codec_decode_request(doc, strlen(doc), &cfg.limits, true, &rq, &pb),
        PH_OK, "the engine refuses the request: %s", pb.detail);
    cr_assert(rq.has_vehicle, "hx_expect_compute needs the vehicle itself");
    cr_assert_eq(pipeline_decompose(&rq.vehicle, ex->vehicle_id, &md, &pb),
                 PH_OK, "the engine refuses the vehicle: %s", pb.detail);
    cr_assert_eq(engine_compute(&md, &rq, &cfg.limits, &res, &pb), PH_OK,
                 "the engine fails: %s", pb.detail);
    H = res.nharm;
    m = res.m;
    ex->nharm = H;
    ex->m = m;
    ex->frequency_hz = calloc(H, sizeof(double));
    ex->coefficients = calloc(H * m, sizeof(double));
    ex->peak_bound = calloc(m, sizeof(double));
    cr_assert(ex->frequency_hz && ex->coefficients && ex->peak_bound);
    for (size_t h = 0; h < H; h++) {
        ex->frequency_hz[h] = res.harmonics[h].frequency_hz;
        for (size_t p = 0; p < m; p++)
            ex->coefficients[h * m + p] = res.harmonics[h].coefficients[p];
    }
    memcpy(ex->peak_bound, res.peak_bound, m * sizeof(double));
    coefficients_free(&res);
    modal_free(&md);
    engine_request_free(&rq);
}

void hx_expect_free(struct hx_expect *ex)
{
    free(ex->frequency_hz);
    free(ex->coefficients);
    free(ex->peak_bound);
    memset(ex, 0, sizeof(*ex));
}

static bool close_to(double a, double b, double rel)
{
    double scale = fmax(fabs(a), fabs(b));

    return fabs(a - b) <= rel * scale || fabs(a - b) <= 1e-300;
}

/* Checks number `got` against want; on a difference writes why. */
static bool check_number(const json_t *got, double want, double rel,
                         const char *what, size_t i, size_t j, char *why,
                         size_t whylen)
{
    if (!json_is_number(got)) {
        snprintf(why, whylen, "%s[%zu][%zu] is not a number", what, i, j);
        return false;
    }
    if (!close_to(json_number_value(got), want, rel)) {
        snprintf(why, whylen, "%s[%zu][%zu] = %.17g, the engine says %.17g",
                 what, i, j, json_number_value(got), want);
        return false;
    }
    return true;
}

bool hx_expect_check(const struct hx_expect *ex, const json_t *response,
                     double rel, char *why, size_t whylen)
{
    const json_t *hs = json_object_get(response, "harmonics");
    const json_t *pk = json_object_get(response, "peak_bound");
    const char *id = json_string_value(json_object_get(response, "vehicle_id"));

    if (id == NULL || strcmp(id, ex->vehicle_id) != 0) {
        snprintf(why, whylen, "vehicle_id %s, the engine says %s",
                 id ? id : "(none)", ex->vehicle_id);
        return false;
    }
    if (!json_is_array(hs) || json_array_size(hs) != ex->nharm) {
        snprintf(why, whylen, "%zu harmonics, the engine has %zu",
                 json_array_size(hs), ex->nharm);
        return false;
    }
    for (size_t h = 0; h < ex->nharm; h++) {
        const json_t *hm = json_array_get(hs, h);
        const json_t *c = json_object_get(hm, "coefficients");

        if (!check_number(json_object_get(hm, "frequency_hz"),
                          ex->frequency_hz[h], rel, "frequency_hz", h, 0, why,
                          whylen))
            return false;
        if (!json_is_array(c) || json_array_size(c) != ex->m) {
            snprintf(why, whylen, "harmonic %zu has %zu coefficients, not %zu",
                     h, json_array_size(c), ex->m);
            return false;
        }
        for (size_t p = 0; p < ex->m; p++)
            if (!check_number(json_array_get(c, p),
                              ex->coefficients[h * ex->m + p], rel,
                              "coefficients", h, p, why, whylen))
                return false;
    }
    if (!json_is_array(pk) || json_array_size(pk) != ex->m) {
        snprintf(why, whylen, "peak_bound has %zu entries, not %zu",
                 json_array_size(pk), ex->m);
        return false;
    }
    for (size_t p = 0; p < ex->m; p++)
        if (!check_number(json_array_get(pk, p), ex->peak_bound[p], rel,
                          "peak_bound", 0, p, why, whylen))
            return false;
    return true;
}

const struct hx_route HX_ROUTES[] = {
    {"/coefficients", "POST, OPTIONS"},
    {"/vehicles", "POST, OPTIONS"},
    {"/vehicles/"
     "9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf029f32987",
     "GET, HEAD, OPTIONS"},
    {"/livez", "GET, HEAD, OPTIONS"},
    {"/readyz", "GET, HEAD, OPTIONS"},
    {"/metrics", "GET, HEAD, OPTIONS"},
    {"/openapi.yaml", "GET, HEAD, OPTIONS"},
    {"/", "GET, HEAD, OPTIONS"},
    {"/assets/app.000000000000.js", "GET, HEAD, OPTIONS"},
    {"/simulate", "POST, OPTIONS"},
};
const size_t HX_NROUTES = sizeof(HX_ROUTES) / sizeof(HX_ROUTES[0]);

/* ---- overload: processes, sockets, streams, costly requests ------------- */

long hx_raise_nofile(void)
{
    struct rlimit rl;

    cr_assert_eq(getrlimit(RLIMIT_NOFILE, &rl), 0, "getrlimit: %s",
                 strerror(errno));
    if (rl.rlim_cur != rl.rlim_max) {
        rl.rlim_cur = rl.rlim_max;
        cr_assert_eq(setrlimit(RLIMIT_NOFILE, &rl), 0, "setrlimit: %s",
                     strerror(errno));
    }
    return rl.rlim_cur == RLIM_INFINITY || rl.rlim_cur > LONG_MAX
               ? LONG_MAX
               : (long)rl.rlim_cur;
}

long hx_rss_kib(pid_t pid)
{
    char path[64], line[256];
    long kib = -1;
    FILE *f;

    snprintf(path, sizeof(path), "/proc/%d/status", (int)pid);
    f = fopen(path, "re");
    if (f == NULL)
        return -1;
    while (fgets(line, sizeof(line), f) != NULL)
        if (strncmp(line, "VmRSS:", 6) == 0) {
            kib = strtol(line + 6, NULL, 10);
            break;
        }
    fclose(f);
    return kib;
}

long hx_fd_count(pid_t pid)
{
    char path[64];
    struct dirent *e;
    long n = 0;
    DIR *dir;

    snprintf(path, sizeof(path), "/proc/%d/fd", (int)pid);
    dir = opendir(path);
    if (dir == NULL)
        return -1;
    while ((e = readdir(dir)) != NULL)
        if (e->d_name[0] != '.')
            n++;
    closedir(dir);
    return n;
}

double hx_cpu_seconds(pid_t pid)
{
    char path[64], text[1024], *p;
    unsigned long utime, stime;
    size_t n;
    FILE *f;

    snprintf(path, sizeof(path), "/proc/%d/stat", (int)pid);
    f = fopen(path, "re");
    if (f == NULL)
        return NAN;
    n = fread(text, 1, sizeof(text) - 1, f);
    fclose(f);
    text[n] = '\0';
    /* The command name, field 2, is in parentheses and may hold spaces:
     * the fields after it start after the last ')'.  utime and stime are
     * fields 14 and 15, the 12th and 13th after it. */
    p = strrchr(text, ')');
    if (p == NULL ||
        sscanf(p + 1, " %*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu",
               &utime, &stime) != 2)
        return NAN;
    return (double)(utime + stime) / (double)sysconf(_SC_CLK_TCK);
}

unsigned hx_free_port(void)
{
    struct sockaddr_in a;
    socklen_t len = sizeof(a);
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);

    cr_assert_geq(fd, 0, "socket: %s", strerror(errno));
    memset(&a, 0, sizeof(a));
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    cr_assert_eq(bind(fd, (struct sockaddr *)&a, sizeof(a)), 0, "bind: %s",
                 strerror(errno));
    cr_assert_eq(getsockname(fd, (struct sockaddr *)&a, &len), 0);
    close(fd);
    return ntohs(a.sin_port);
}

/* ---- the largest VmRSS, sampled by a thread ---------------------------- */

struct hx_rss_watch {
    pthread_t thread;
    pid_t pid;
    long period_ms;
    atomic_bool stop;
    atomic_long max_kib, samples;
};

static void *rss_watch_main(void *arg)
{
    struct hx_rss_watch *w = arg;

    while (!atomic_load(&w->stop)) {
        long kib = hx_rss_kib(w->pid);

        if (kib > atomic_load(&w->max_kib))
            atomic_store(&w->max_kib, kib);
        if (kib >= 0)
            atomic_fetch_add(&w->samples, 1);
        hx_sleep_ms(w->period_ms);
    }
    return NULL;
}

struct hx_rss_watch *hx_rss_watch_start(pid_t pid, long period_ms)
{
    struct hx_rss_watch *w = calloc(1, sizeof(*w));

    cr_assert_not_null(w);
    w->pid = pid;
    w->period_ms = period_ms;
    atomic_init(&w->stop, false);
    atomic_init(&w->max_kib, hx_rss_kib(pid));
    atomic_init(&w->samples, 0);
    cr_assert_eq(pthread_create(&w->thread, NULL, rss_watch_main, w), 0);
    return w;
}

long hx_rss_watch_max(struct hx_rss_watch *w)
{
    return atomic_load(&w->max_kib);
}

long hx_rss_watch_stop(struct hx_rss_watch *w, long *samples)
{
    long max;

    atomic_store(&w->stop, true);
    pthread_join(w->thread, NULL);
    max = atomic_load(&w->max_kib);
    if (samples != NULL)
        *samples = atomic_load(&w->samples);
    free(w);
    return max;
}

/* ---- raw sockets that tell an end of file from a reset ---------------- */

int hx_connect_async(unsigned port, const char *src)
{
    struct sockaddr_in a;
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);

    if (fd < 0)
        return -1;
    memset(&a, 0, sizeof(a));
    a.sin_family = AF_INET;
    if (src != NULL && (inet_pton(AF_INET, src, &a.sin_addr) != 1 ||
                        bind(fd, (struct sockaddr *)&a, sizeof(a)) != 0)) {
        int e = errno;

        close(fd);
        errno = e;
        return -1;
    }
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd, (struct sockaddr *)&a, sizeof(a)) != 0 &&
        errno != EINPROGRESS) {
        int e = errno;

        close(fd);
        errno = e;
        return -1;
    }
    return fd;
}

int hx_connect_rcvbuf(unsigned port, const char *src, int rcvbuf)
{
    struct sockaddr_in a;
    struct timeval tv = {10, 0};
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);

    if (fd < 0)
        return -1;
    memset(&a, 0, sizeof(a));
    a.sin_family = AF_INET;
    /* Before connect(), so that the window the SYN offers is small. */
    if (setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof(rcvbuf)) != 0 ||
        (src != NULL && (inet_pton(AF_INET, src, &a.sin_addr) != 1 ||
                         bind(fd, (struct sockaddr *)&a, sizeof(a)) != 0))) {
        int e = errno;

        close(fd);
        errno = e;
        return -1;
    }
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd, (struct sockaddr *)&a, sizeof(a)) != 0) {
        int e = errno;

        close(fd);
        errno = e;
        return -1;
    }
    setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
    return fd;
}

int hx_connect_within(unsigned port, const char *src, int rcvbuf,
                      double timeout_s)
{
    struct sockaddr_in a;
    struct timeval tv = {10, 0};
    struct pollfd p;
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    int e = 0, n;

    if (fd < 0)
        return -1;
    memset(&a, 0, sizeof(a));
    a.sin_family = AF_INET;
    if ((rcvbuf > 0 &&
         setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof(rcvbuf)) != 0) ||
        (src != NULL && (inet_pton(AF_INET, src, &a.sin_addr) != 1 ||
                         bind(fd, (struct sockaddr *)&a, sizeof(a)) != 0))) {
        e = errno;
        goto fail;
    }
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd, (struct sockaddr *)&a, sizeof(a)) != 0) {
        if (errno != EINPROGRESS) {
            e = errno;
            goto fail;
        }
        p = (struct pollfd){.fd = fd, .events = POLLOUT};
        while ((n = poll(&p, 1, (int)(timeout_s * 1000))) < 0 && errno == EINTR)
            ;
        e = n == 0 ? ETIMEDOUT : n < 0 ? errno : hx_connect_result(fd);
        if (e != 0)
            goto fail;
    }
    if (fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) & ~O_NONBLOCK) != 0) {
        e = errno;
        goto fail;
    }
    setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
    return fd;
fail:
    close(fd);
    errno = e;
    return -1;
}

int hx_connect_result(int fd)
{
    int err = 0;
    socklen_t len = sizeof(err);

    if (getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) != 0)
        return errno;
    return err;
}

char *hx_raw_read_end(int fd, double timeout_s, size_t responses, size_t *len,
                      enum hx_end *end)
{
    struct hx_buf b = {0};
    double deadline = hx_now() + timeout_s;
    char chunk[65536];

    *end = HX_END_TIMEOUT;
    for (;;) {
        struct pollfd pf = {fd, POLLIN, 0};
        double left = deadline - hx_now();
        ssize_t got;
        int n;

        if (left <= 0)
            break;
        n = poll(&pf, 1, (int)(left * 1000) + 1);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            break;
        got = recv(fd, chunk, sizeof(chunk), MSG_DONTWAIT);
        if (got < 0 && (errno == EINTR || errno == EAGAIN))
            continue;
        if (got == 0) {
            *end = HX_END_EOF;
            break;
        }
        if (got < 0) {
            *end = HX_END_RESET; /* ECONNRESET, or another error */
            break;
        }
        buf_add(&b, chunk, (size_t)got);
        if (responses > 0 && complete_responses(b.p, b.len) >= responses) {
            *end = HX_END_DONE;
            break;
        }
    }
    return buf_take(&b, len);
}

const char *hx_end_name(enum hx_end end)
{
    switch (end) {
    case HX_END_TIMEOUT:
        return "still open";
    case HX_END_DONE:
        return "answered, open";
    case HX_END_EOF:
        return "end of file";
    case HX_END_RESET:
        return "reset";
    }
    return "?";
}

/* ---- a response read as it comes, chunked or not ------------------------ */

void hx_stream_init(struct hx_stream *s, int fd)
{
    memset(s, 0, sizeof(*s));
    s->fd = fd;
    s->clen = -1;
    s->end = HX_END_TIMEOUT;
}

void hx_stream_free(struct hx_stream *s)
{
    free(s->buf);
    s->buf = NULL;
    s->len = s->cap = 0;
}

/* The first k bytes of needle in p[0..n), or NULL. */
static const char *find_bytes(const char *p, size_t n, const char *needle,
                              size_t k)
{
    for (size_t i = 0; i + k <= n; i++)
        if (p[i] == needle[0] && memcmp(p + i, needle, k) == 0)
            return p + i;
    return NULL;
}

/* Whether word (lower case) appears in s, in any case. */
static bool find_word(const char *s, const char *word)
{
    size_t k = strlen(word);

    for (; *s; s++)
        if (strncasecmp(s, word, k) == 0)
            return true;
    return false;
}

/* A hexadecimal chunk size of the line at p (up to its ';' or CR), or -1. */
static long long chunk_size(const char *p, const char *eol)
{
    long long v = 0;
    size_t digits = 0;

    for (; p < eol && isxdigit((unsigned char)*p); p++, digits++) {
        if (v > (LLONG_MAX >> 4))
            return -1;
        v = v * 16 + (isdigit((unsigned char)*p)
                          ? *p - '0'
                          : tolower((unsigned char)*p) - 'a' + 10);
    }
    return digits > 0 ? v : -1;
}

/* Walks the chunks that have arrived; sets complete at the last one. */
static void stream_walk(struct hx_stream *s)
{
    while (!s->complete && !s->bad) {
        const char *p = s->buf + s->walk, *end = s->buf + s->len;
        const char *eol = find_bytes(p, (size_t)(end - p), "\r\n", 2);
        long long n;

        if (eol == NULL)
            return;
        n = chunk_size(p, eol);
        if (n < 0) {
            s->bad = true;
            return;
        }
        if (n == 0) {
            /* The last chunk: an empty trailer section, or fields ending
             * in an empty line. */
            if (end - eol >= 4 && memcmp(eol + 2, "\r\n", 2) == 0)
                s->complete = true;
            else if (find_bytes(eol, (size_t)(end - eol), "\r\n\r\n", 4) !=
                     NULL)
                s->complete = true;
            return;
        }
        if ((long long)(end - eol) < 2 + n + 2)
            return;
        s->walk = (size_t)(eol + 2 + n + 2 - s->buf);
    }
}

/* After bytes arrive: the head, then whether the body is all in. */
static void stream_update(struct hx_stream *s)
{
    if (s->head == 0) {
        const char *e = find_crlfcrlf(s->buf, s->len), *line, *next;
        json_t *h;

        if (e == NULL)
            return;
        s->head = (size_t)(e - s->buf) + 4;
        /* The fields alone: the body is not in yet. */
        h = json_object();
        if (h == NULL || strncmp(s->buf, "HTTP/1.", 7) != 0 ||
            sscanf(s->buf + 8, " %3d", &s->status) != 1 || s->status < 100) {
            s->bad = true;
            json_decref(h);
            return;
        }
        line = memchr(s->buf, '\n', s->head);
        for (line = line + 1; line < e; line = next + 1) {
            next = memchr(line, '\n', (size_t)(e + 2 - line));
            if (next == NULL)
                break;
            add_header(h, line, (size_t)(next - line));
        }
        {
            const char *te =
                json_string_value(json_object_get(h, "transfer-encoding"));
            const char *cl =
                json_string_value(json_object_get(h, "content-length"));

            s->chunked = te != NULL && find_word(te, "chunked");
            if (!s->chunked && cl != NULL)
                s->clen = strtoll(cl, NULL, 10);
            if (!s->chunked && cl == NULL &&
                (s->status < 200 || s->status == 204 || s->status == 304))
                s->clen = 0;
        }
        json_decref(h);
        s->walk = s->head;
    }
    if (s->chunked)
        stream_walk(s);
    else if (s->clen >= 0 && s->len - s->head >= (size_t)s->clen)
        s->complete = true;
}

size_t hx_stream_read(struct hx_stream *s, size_t max, double timeout_s)
{
    double deadline = hx_now() + timeout_s;
    size_t got_total = 0;

    while (got_total < max && !s->complete && s->end == HX_END_TIMEOUT &&
           !s->bad) {
        struct pollfd pf = {s->fd, POLLIN, 0};
        double left = deadline - hx_now();
        size_t want = max - got_total;
        ssize_t got;
        int n;

        if (left <= 0)
            break;
        n = poll(&pf, 1, (int)(left * 1000) + 1);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            break;
        if (s->cap - s->len < 65536 + 1) {
            size_t cap = s->cap ? s->cap * 2 : 1 << 20;
            char *p = cap <= HX_BUF_MAX ? realloc(s->buf, cap) : NULL;

            if (p == NULL) {
                s->bad = true;
                break;
            }
            s->buf = p;
            s->cap = cap;
        }
        if (want > 65536)
            want = 65536;
        got = recv(s->fd, s->buf + s->len, want, MSG_DONTWAIT);
        if (got < 0 && (errno == EINTR || errno == EAGAIN))
            continue;
        if (got <= 0) {
            s->end = got == 0 ? HX_END_EOF : HX_END_RESET;
            break;
        }
        s->len += (size_t)got;
        s->buf[s->len] = '\0';
        got_total += (size_t)got;
        stream_update(s);
    }
    if (s->complete && s->end == HX_END_TIMEOUT)
        s->end = HX_END_DONE;
    /* A response delimited by the end of the stream. */
    if (!s->complete && s->head > 0 && !s->chunked && s->clen < 0 &&
        s->end == HX_END_EOF)
        s->complete = true;
    return got_total;
}

bool hx_stream_response(const struct hx_stream *s, struct hx_resp *out)
{
    resp_init(out);
    out->body = calloc(1, 1);
    if (!s->complete || s->buf == NULL)
        return false;
    hx_resp_free(out);
    /* hx_parse_response decodes a chunked body too. */
    return hx_parse_response(s->buf, s->len, true, out) > 0;
}

/* ---- /metrics, summed ---------------------------------------------------- */

double hx_metric_sum(const char *text, const char *name, const char *label)
{
    size_t n = strlen(name);
    double sum = 0;
    bool any = false;

    for (const char *line = text; line && *line;) {
        const char *next = strchr(line, '\n');
        const char *close = strchr(line, '}');
        size_t ll = next ? (size_t)(next - line) : strlen(line);

        if (line[0] != '#' && strncmp(line, name, n) == 0 && line[n] == '{' &&
            close != NULL && (size_t)(close - line) < ll) {
            size_t lab = label != NULL ? strlen(label) : 0;
            bool match = label == NULL;

            for (const char *p = line + n; !match && p + lab <= close; p++)
                match = strncmp(p, label, lab) == 0;
            if (match) {
                sum += strtod(close + 1, NULL);
                any = true;
            }
        }
        line = next ? next + 1 : NULL;
    }
    return any ? sum : NAN;
}

/* ---- the overloaded answer ---------------------------------------------- */

bool hx_is_overloaded(const struct hx_resp *r, const char *flag, char *why,
                      size_t whylen)
{
    const char *ra = hx_header(r, "retry-after");
    const char *type, *title, *detail;
    size_t tl;

    if (r->status != 503) {
        snprintf(why, whylen, "status %ld, not 503: %.300s", r->status,
                 r->body ? r->body : "");
        return false;
    }
    if (r->content_type == NULL ||
        strcmp(r->content_type, "application/problem+json") != 0) {
        snprintf(why, whylen, "a 503 of Content-Type %s",
                 r->content_type ? r->content_type : "(none)");
        return false;
    }
    if (ra == NULL || strcmp(ra, "1") != 0) {
        snprintf(why, whylen, "a 503 with Retry-After %s", ra ? ra : "(none)");
        return false;
    }
    type = json_string_value(json_object_get(r->json, "type"));
    title = json_string_value(json_object_get(r->json, "title"));
    detail = json_string_value(json_object_get(r->json, "detail"));
    tl = type != NULL ? strlen(type) : 0;
    if (type == NULL || tl < 11 || strcmp(type + tl - 11, "/overloaded") != 0 ||
        title == NULL || strcmp(title, "Service is overloaded") != 0 ||
        json_integer_value(json_object_get(r->json, "status")) != 503 ||
        detail == NULL) {
        snprintf(why, whylen,
                 "a 503 that is not the overloaded problem: %.300s",
                 r->body ? r->body : "");
        return false;
    }
    if (flag != NULL && strstr(detail, flag) == NULL) {
        snprintf(why, whylen,
                 "an overloaded 503 whose detail does not name %s: "
                 "%.300s",
                 flag, detail);
        return false;
    }
    return true;
}

/* ---- costly requests ----------------------------------------------------- */

char *hx_costly_csv_request(void)
{
    json_t *doc =
        hx_request(hx_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20);

    cr_assert_eq(
        json_object_set_new(doc, "curves",
                            json_pack("{s:{s:f, s:f, s:i}, s:{s:f, s:f, s:i}}",
                                      "b_over_v", "min", 0.005, "max", 1.0,
                                      "points", 100000, "speed", "min", 2.0,
                                      "max", 40.0, "points", 100000)),
        0);
    return hx_dump_free(doc);
}

/* n equal masses in a chain of springs k, m contacts spread over them
 * (test_hostile.c's chain_vehicle): a valid vehicle of any size. */
static json_t *chain_vehicle(size_t n, size_t m, double mass, double k)
{
    json_t *M = json_array(), *K = json_array(), *S = json_array(),
           *Ki = json_array(), *l = json_array(), *v;

    cr_assert(M && K && S && Ki && l);
    for (size_t i = 0; i < n; i++) {
        json_t *mr = json_array(), *kr = json_array();

        cr_assert(mr && kr);
        for (size_t j = 0; j < n; j++) {
            double kv = 0.0;

            if (j == i)
                kv = (i == 0 || i == n - 1) ? k : 2.0 * k;
            else if (j + 1 == i || i + 1 == j)
                kv = -k;
            cr_assert_eq(json_array_append_new(mr, j == i ? json_real(mass)
                                                          : json_integer(0)),
                         0);
            cr_assert_eq(json_array_append_new(kr, kv != 0.0 ? json_real(kv)
                                                             : json_integer(0)),
                         0);
        }
        cr_assert_eq(json_array_append_new(M, mr), 0);
        cr_assert_eq(json_array_append_new(K, kr), 0);
    }
    for (size_t s = 0; s < m; s++) {
        json_t *sr = json_array(), *kr = json_array();

        cr_assert(sr && kr);
        for (size_t j = 0; j < n; j++)
            cr_assert_eq(
                json_array_append_new(sr, json_integer(j == s * (n / m))), 0);
        for (size_t j = 0; j < m; j++)
            cr_assert_eq(json_array_append_new(kr, j == s ? json_real(2.0 * k)
                                                          : json_integer(0)),
                         0);
        cr_assert_eq(json_array_append_new(S, sr), 0);
        cr_assert_eq(json_array_append_new(Ki, kr), 0);
        cr_assert_eq(json_array_append_new(l, json_real(0.5 * (double)s)), 0);
    }
    v = json_pack("{s:s, s:o, s:o, s:o, s:o, s:o}", "model", "matrices", "mass",
                  M, "free_stiffness", K, "sensor", S, "contact_stiffness", Ki,
                  "contact_positions", l);
    cr_assert_not_null(v);
    return v;
}

char *hx_costly_cpu_request(size_t dofs, size_t samples)
{
    json_t *x = json_array(), *e = json_array(), *doc;

    cr_assert(x && e && samples >= 2);
    for (size_t i = 0; i < samples; i++) {
        cr_assert_eq(json_array_append_new(x, json_integer((json_int_t)i)), 0);
        cr_assert_eq(
            json_array_append_new(e, json_integer(i == 0 || i + 1 == samples
                                                      ? 0
                                                      : (json_int_t)(i % 2))),
            0);
    }
    doc = json_pack("{s:o, s:{s:s, s:o, s:o}, s:f}", "vehicle",
                    chain_vehicle(dofs, 1, 1.0, 1e20), "irregularity", "shape",
                    "profile", "x", x, "elevation", e, "speed", 1e-3);
    cr_assert_not_null(doc);
    return hx_dump_free(doc);
}

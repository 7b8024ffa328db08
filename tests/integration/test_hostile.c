/*
 * test_hostile: a catalogue of hostile clients against the live daemon.
 *
 * Each case is a row of a table: the bytes a client sends over a raw TCP
 * socket, and what must come back: the exact status of every answer (or
 * none, where a prompt close is the only right answer), its problem type
 * when the daemon's own code answers, and whether the connection is then
 * closed at once or kept.  After every case the daemon must still answer
 * GET /livez and a valid POST /coefficients with the in-process engine's
 * numbers (hx_expect), so a case that corrupts state, leaks a thread or
 * wedges a worker fails at its own row.
 *
 * libmicrohttpd 0.9.75 answers some cases itself, before any handler runs
 * (a short HTML page, no problem document): such rows have no slug, and
 * their comments say so.  Its own 400s for a bad Content-Length and for a
 * missing Host carry their status line and headers twice (its bug); only
 * the first answer of those is read.
 *
 * The groups: the request line; header fields; Content-Length;
 * Transfer-Encoding and chunks; bodies and JSON; the connection
 * (pipelining, keep-alive after errors); slow and stalled clients against
 * a daemon started with --timeout 1; requests whose compute cost would be
 * excessive; and the connection limits.  Answers of the daemon's own code
 * are appended to the contract log when their route is a plain one.
 */
#include <arpa/inet.h>
#include <criterion/criterion.h>
#include <ctype.h>
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include "harness.h"

#define HOST      "Host: 127.0.0.1\r\n"
#define CT        "Content-Type: application/json\r\n"
#define POST_HEAD "POST /coefficients HTTP/1.1\r\n" HOST CT

/* The paper's quarter car over the 1 cm, 1.2 m cosine pothole at 20 m/s,
 * written out so that rows can alter one member. */
#define QC_VEHICLE                                                             \
    "{\"model\":\"quarter_car\",\"sprung_mass\":36000,"                        \
    "\"unsprung_mass\":4000,\"suspension_stiffness\":8e6,"                     \
    "\"tire_stiffness\":2.4e7}"
#define COSINE "{\"shape\":\"cosine\",\"depth\":0.01,\"width\":1.2}"
#define DOC(vehicle, irregularity, speed)                                      \
    "{\"vehicle\":" vehicle ",\"irregularity\":" irregularity                  \
    ",\"speed\":" speed "}"
#define QC_DOC DOC(QC_VEHICLE, COSINE, "20")

/* What the connection is after the last answer. */
enum after {
    OPEN,  /* kept for the next request */
    CLOSED /* closed by the daemon at once (within READ_S) */
};

#define MAX_ANSWERS 4

struct hostile {
    const char *name;
    /* The bytes, one of: raw (raw_len, or strlen when 0); a POST
     * /coefficients of body (body_len, or strlen); bytes built by make. */
    const char *raw;
    size_t raw_len;
    const char *body;
    size_t body_len;
    char *(*make)(size_t *len);
    bool then_post;  /* a valid POST /coefficients of QC_DOC follows */
    bool half_close; /* the client then shuts down its sending side */
    /* The answers in order ({0}: none at all), the problem type of each
     * that the daemon's code gives (NULL: libmicrohttpd's page, or not a
     * problem), and the connection after them. */
    int status[MAX_ANSWERS];
    const char *slug[MAX_ANSWERS];
    enum after after;
};

/* A prompt close: the daemon closes within this; its --timeout is 30 s. */
#define READ_S 3.0

/* ---- what every case checks ----------------------------------------------
 */

/* A problem document must not show the daemon's insides: file paths,
 * source locations, library names and flags, or addresses. */
static void assert_no_internal_detail(const char *name, const char *body)
{
    static const char *const LEAKS[] = {
        "/work/",  "/home/", "/usr/",      "/tmp/",        ".c:",   "JSON_",
        "jansson", "MHD_",   "microhttpd", "Segmentation", "(nil)",
    };

    for (size_t i = 0; i < sizeof(LEAKS) / sizeof(LEAKS[0]); i++)
        cr_assert_null(strstr(body, LEAKS[i]), "%s: the answer shows '%s': %s",
                       name, LEAKS[i], body);
    for (const char *p = strstr(body, "0x"); p != NULL;
         p = strstr(p + 2, "0x")) {
        size_t hex = 0;

        while (isxdigit((unsigned char)p[2 + hex]))
            hex++;
        cr_assert_lt(hex, 8, "%s: an address in the answer: %s", name, body);
    }
}

/* GET /livez, then a valid POST /coefficients equal to the engine's, on
 * one connection (so that a connection limit needs room for one). */
static void assert_still_serving(const struct hx_daemon *d,
                                 const struct hx_expect *ex, const char *name)
{
    static const char *const JSON[] = {"Content-Type: application/json", NULL};
    struct hx_req get = {.method = "GET", .path = "/livez"};
    struct hx_req post = {.method = "POST",
                          .path = "/coefficients",
                          .headers = JSON,
                          .body = QC_DOC,
                          .len = strlen(QC_DOC)};
    struct hx_resp r;
    CURL *curl = curl_easy_init();
    char why[256];

    cr_assert_not_null(curl);
    hx_http(curl, d->port, &get, &r);
    cr_assert_eq(r.status, 200, "%s: then GET /livez: %ld %s", name, r.status,
                 r.error);
    cr_assert_str_eq(json_string_value(hx_member(&r, "status")), "ok");
    hx_resp_free(&r);
    hx_http(curl, d->port, &post, &r);
    cr_assert_eq(r.status, 200, "%s: then POST /coefficients: %ld %s %.300s",
                 name, r.status, r.error, r.body);
    cr_assert(hx_expect_check(ex, r.json, 1e-12, why, sizeof(why)),
              "%s: then POST /coefficients: %s", name, why);
    hx_resp_free(&r);
    curl_easy_cleanup(curl);
}

/* The bytes of case c (new). */
static char *case_bytes(const struct hostile *c, size_t *len)
{
    char *out;

    if (c->make != NULL) {
        out = c->make(len);
    } else if (c->body != NULL) {
        size_t blen = c->body_len ? c->body_len : strlen(c->body);
        char head[256];
        int h = snprintf(head, sizeof(head),
                         POST_HEAD "Content-Length: %zu\r\n\r\n", blen);

        out = malloc((size_t)h + blen + 1);
        cr_assert_not_null(out);
        memcpy(out, head, (size_t)h);
        memcpy(out + h, c->body, blen);
        *len = (size_t)h + blen;
        out[*len] = '\0';
    } else {
        *len = c->raw_len ? c->raw_len : strlen(c->raw);
        out = malloc(*len + 1);
        cr_assert_not_null(out);
        memcpy(out, c->raw, *len);
        out[*len] = '\0';
    }
    cr_assert_not_null(out, "%s: no bytes", c->name);
    if (c->then_post) {
        char tail[1024];
        int t = snprintf(tail, sizeof(tail),
                         POST_HEAD "Content-Length: %zu\r\n\r\n%s",
                         strlen(QC_DOC), QC_DOC);
        char *grown = realloc(out, *len + (size_t)t + 1);

        cr_assert_not_null(grown);
        out = grown;
        memcpy(out + *len, tail, (size_t)t + 1);
        *len += (size_t)t;
    }
    return out;
}

/* The method and path of the first request line, when the contract can
 * judge its answer: a plain GET or POST of a route. */
static bool loggable(const char *bytes, char method[16], char path[128])
{
    if (sscanf(bytes, "%15s %127s HTTP/1.1\r", method, path) != 2)
        return false;
    if (strcmp(method, "GET") != 0 && strcmp(method, "POST") != 0)
        return false;
    for (size_t i = 0; i < HX_NROUTES; i++)
        if (strcmp(path, HX_ROUTES[i].path) == 0)
            return true;
    return false;
}

static size_t nanswers(const struct hostile *c)
{
    size_t n = 0;

    while (n < MAX_ANSWERS && c->status[n] != 0)
        n++;
    return n;
}

/* How many complete answers buf holds, one after another. */
static size_t count_answers(const char *buf, size_t len, bool at_eof)
{
    size_t count = 0, off = 0, used;

    for (;;) {
        struct hx_resp r;

        used = hx_parse_response(buf + off, len - off, at_eof, &r);
        hx_resp_free(&r);
        if (used == 0)
            return count;
        count++;
        off += used;
    }
}

static void run_case(const struct hx_daemon *d, const struct hostile *c,
                     const struct hx_expect *ex)
{
    size_t len, got, off = 0, n = nanswers(c);
    bool closed, ours_only = true;
    char *bytes = case_bytes(c, &len), *raw, method[16], path[128];
    int fd = hx_connect(d->port);

    cr_assert_geq(fd, 0, "%s: connect: %s", c->name, strerror(errno));
    hx_send_lenient(fd, bytes, len);
    if (c->half_close)
        shutdown(fd, SHUT_WR);
    raw = hx_raw_read(fd, READ_S, c->after == OPEN ? n : 0, &got, &closed);
    close(fd);
    if (c->after == CLOSED)
        cr_assert(closed, "%s: the connection was left open %.0f s:\n%.600s",
                  c->name, READ_S, raw);
    else
        cr_assert(!closed, "%s: the connection was closed:\n%.600s", c->name,
                  raw);
    if (n == 0)
        cr_assert_eq(got, 0, "%s: answered where a close is right:\n%.600s",
                     c->name, raw);
    for (size_t i = 0; i < n; i++) {
        struct hx_resp r;
        size_t used =
            hx_parse_response(raw + off, got - off, closed && i + 1 == n, &r);
        char why[256];

        cr_assert_gt(used, 0, "%s: answer %zu of %zu missing:\n%.600s", c->name,
                     i + 1, n, raw);
        cr_assert_eq(r.status, c->status[i],
                     "%s: answer %zu is %ld, expected %d:\n%.600s", c->name,
                     i + 1, r.status, c->status[i], raw + off);
        assert_no_internal_detail(c->name, r.body);
        if (c->slug[i] != NULL) {
            hx_assert_problem(&r, c->status[i], c->slug[i]);
            if (i == 0 && loggable(bytes, method, path))
                hx_contract_log(method, path, &r);
        } else if (r.status >= 400) {
            ours_only = false; /* libmicrohttpd's page */
        }
        if (r.status == 200 && json_object_get(r.json, "harmonics") != NULL)
            cr_assert(hx_expect_check(ex, r.json, 1e-12, why, sizeof(why)),
                      "%s: answer %zu: %s", c->name, i + 1, why);
        /* A refusal of the framing says that it closes. */
        if ((r.status == 400 || r.status == 413) && c->slug[i] != NULL &&
            strcmp(c->slug[i], "malformed-json") != 0)
            cr_assert_str_eq(hx_header(&r, "Connection"), "close", "%s",
                             c->name);
        off += used;
        hx_resp_free(&r);
    }
    /* Nothing more than the answers listed: no request smuggled in after
     * them was served (libmicrohttpd's own doubled headers aside). */
    if (ours_only)
        cr_assert_eq(count_answers(raw, got, closed), n,
                     "%s: %zu answers, expected %zu:\n%.600s", c->name,
                     count_answers(raw, got, closed), n, raw);
    free(raw);
    free(bytes);
    assert_still_serving(d, ex, c->name);
}

static void run_table(const struct hostile *cases, size_t n,
                      const char *const *flags)
{
    struct hx_daemon d;
    struct hx_expect ex;

    hx_expect_compute(QC_DOC, &ex);
    hx_start(&d, flags);
    for (size_t i = 0; i < n; i++)
        run_case(&d, &cases[i], &ex);
    hx_stop(&d, 10.0);
    hx_expect_free(&ex);
}

#define RUN(cases) run_table(cases, sizeof(cases) / sizeof(cases[0]), NULL)

/* ---- bytes built at run time ------------------------------------------- */

static char *repeat(const char *head, const char *unit, size_t times,
                    const char *tail, size_t *len)
{
    size_t h = strlen(head), u = strlen(unit), t = strlen(tail);
    char *out = malloc(h + u * times + t + 1), *p = out;

    cr_assert_not_null(out);
    memcpy(p, head, h);
    p += h;
    for (size_t i = 0; i < times; i++, p += u)
        memcpy(p, unit, u);
    memcpy(p, tail, t + 1);
    *len = h + u * times + t;
    return out;
}

/* A POST /coefficients of a body built by repeat (new). */
static char *post_of(char *body, size_t blen, size_t *len)
{
    char head[256];
    int h = snprintf(head, sizeof(head),
                     POST_HEAD "Content-Length: %zu\r\n\r\n", blen);
    char *out = malloc((size_t)h + blen + 1);

    cr_assert_not_null(out);
    memcpy(out, head, (size_t)h);
    memcpy(out + h, body, blen + 1);
    *len = (size_t)h + blen;
    free(body);
    return out;
}

/* libmicrohttpd keeps a request's header in 32 kB of connection memory. */
static char *header_over_memory(size_t *len)
{
    return repeat("GET /livez HTTP/1.1\r\n" HOST "X-Big: ", "a", 40000,
                  "\r\n\r\n", len);
}

static char *many_headers(size_t *len)
{
    return repeat("GET /livez HTTP/1.1\r\n" HOST,
                  "X-Many: aaaaaaaaaaaaaaaa\r\n", 2000, "\r\n", len);
}

static char *uri_over_memory(size_t *len)
{
    return repeat("GET /", "a", 40000, " HTTP/1.1\r\n" HOST "\r\n", len);
}

/* A long path under the limit: the 404's detail is bounded. */
static char *long_path(size_t *len)
{
    return repeat("GET /", "\xc3\xa9", 4000, " HTTP/1.1\r\n" HOST "\r\n", len);
}

#define DEEP 100000

static char *deep_arrays(size_t *len)
{
    size_t blen;
    char *open = repeat("", "[", DEEP, "", &blen), *body;

    body = repeat(open, "]", DEEP, "", &blen);
    free(open);
    return post_of(body, blen, len);
}

static char *deep_objects(size_t *len)
{
    size_t blen;
    char *open = repeat("", "{\"a\":", DEEP, "1", &blen), *body;

    body = repeat(open, "}", DEEP, "", &blen);
    free(open);
    return post_of(body, blen, len);
}

static char *deep_unclosed(size_t *len)
{
    size_t blen;
    char *body = repeat("", "[", DEEP, "", &blen);

    return post_of(body, blen, len);
}

/* Deep in the member where a vehicle is expected. */
static char *deep_in_member(size_t *len)
{
    size_t blen;
    char *open = repeat("{\"vehicle\":", "[", DEEP, "", &blen), *body;

    body = repeat(open, "]", DEEP, ",\"speed\":20}", &blen);
    free(open);
    return post_of(body, blen, len);
}

/* A member name of 300 two-byte characters: the detail that names it is
 * cut on a character boundary. */
static char *long_utf8_key(size_t *len)
{
    size_t blen;
    char *body = repeat("{\"", "\xc3\xa9", 300, "\":1}", &blen);

    return post_of(body, blen, len);
}

/* Ten thousand unknown members: the errors list is bounded. */
static char *many_unknown_members(size_t *len)
{
    size_t blen;
    char *body = malloc(10000 * 16 + 16), *p = body;

    cr_assert_not_null(body);
    *p++ = '{';
    for (int i = 0; i < 10000; i++)
        p += sprintf(p, "%s\"m%d\":0", i ? "," : "", i);
    *p++ = '}';
    *p = '\0';
    blen = (size_t)(p - body);
    return post_of(body, blen, len);
}

/* A string of 900 kB where a shape is expected. */
static char *huge_string(size_t *len)
{
    size_t blen;
    char *head =
        repeat("{\"vehicle\":" QC_VEHICLE ",\"irregularity\":{\"shape\":\"",
               "x", 900000, "\",\"depth\":0.01,\"width\":1.2}", &blen);
    char *body = repeat(head, "", 0, ",\"speed\":20}", &blen);

    free(head);
    return post_of(body, blen, len);
}

/* Content-Length one past --max-body-bytes (1 MiB): refused from the
 * header, so nothing of the body needs to be sent. */
static char *content_length_over_limit(size_t *len)
{
    return repeat(POST_HEAD "Content-Length: 1048577\r\n\r\n", "", 0, "", len);
}

/* The same behind Expect: 100-continue: refused without the 100. */
static char *expect_over_limit(size_t *len)
{
    return repeat(POST_HEAD "Expect: 100-continue\r\n"
                            "Content-Length: 2000000\r\n\r\n",
                  "", 0, "", len);
}

/* A chunked body that grows past the limit, sent whole: a 413 at its
 * end (libmicrohttpd cannot answer in the middle of an upload). */
static char *chunked_over_limit(size_t *len)
{
    static char chunk[6 + 8192 + 3];

    memcpy(chunk, "2000\r\n", 6);
    memset(chunk + 6, ' ', 8192);
    memcpy(chunk + 6 + 8192, "\r\n", 3);
    /* 140 chunks of 8 kB: 1.1 MiB. */
    return repeat(POST_HEAD "Transfer-Encoding: chunked\r\n\r\n", chunk, 140,
                  "0\r\n\r\n", len);
}

/* ---- the request line --------------------------------------------------- */

Test(http_hostile, request_line, .fini = hx_cleanup, .timeout = 60)
{
    static const struct hostile CASES[] = {
        /* libmicrohttpd closes a request line without spaces unanswered. */
        {.name = "a request line without spaces",
         .raw = "GARBAGE\r\n\r\n",
         .after = CLOSED},
        {.name = "binary garbage with a line end",
         .raw = "\x01\x02\x03\xff\xfe\r\n\r\n",
         .after = CLOSED},
        /* An HTTP/0.9 request has no version: libmicrohttpd's 400. */
        {.name = "HTTP/0.9",
         .raw = "GET /livez\r\n\r\n",
         .status = {400},
         .after = CLOSED},
        /* RFC 9113 section 3.4: the preface reads as a request of version
         * HTTP/2.0, which libmicrohttpd answers with its 505. */
        {.name = "the HTTP/2 connection preface",
         .raw = "PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n",
         .status = {505},
         .after = CLOSED},
        {.name = "HTTP/2.0 in the request line",
         .raw = "GET /livez HTTP/2.0\r\n" HOST "\r\n",
         .status = {505},
         .after = CLOSED},
        {.name = "HTTP/3.0 in the request line",
         .raw = "GET /livez HTTP/3.0\r\n" HOST "\r\n",
         .status = {505},
         .after = CLOSED},
        /* RFC 9112 section 2.3: a higher minor version is served as 1.1. */
        {.name = "HTTP/1.2",
         .raw = "GET /livez HTTP/1.2\r\n" HOST "\r\n",
         .status = {200},
         .after = OPEN},
        {.name = "a protocol that is not HTTP",
         .raw = "GET /livez FOO/1.1\r\n" HOST "\r\n",
         .status = {400},
         .after = CLOSED},
        {.name = "an unknown method on a route",
         .raw = "BREW /livez HTTP/1.1\r\n" HOST "\r\n",
         .then_post = true,
         .status = {405, 200},
         .slug = {"method-not-allowed"},
         .after = OPEN},
        /* Methods are case-sensitive (RFC 9110 section 9.1). */
        {.name = "a lower-case method",
         .raw = "get /livez HTTP/1.1\r\n" HOST "\r\n",
         .status = {405},
         .slug = {"method-not-allowed"},
         .after = OPEN},
        {.name = "an unknown method on an unknown path",
         .raw = "BREW /nope HTTP/1.1\r\n" HOST "\r\n",
         .status = {404},
         .slug = {"not-found"},
         .after = OPEN},
        /* RFC 9110 section 9.1: a method is a token. */
        {.name = "a method that is not a token",
         .raw = "G@T /livez HTTP/1.1\r\n" HOST "\r\n",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        /* libmicrohttpd closes a request line of four words unanswered. */
        {.name = "a space inside the target",
         .raw = "GET /li vez HTTP/1.1\r\n" HOST "\r\n",
         .after = CLOSED},
        /* An encoded NUL would end the decoded path early, so that
         * "/livez%00x" reached /livez: it is left encoded, and no route
         * has that name. */
        {.name = "an encoded NUL in the path",
         .raw = "GET /livez%00x HTTP/1.1\r\n" HOST "\r\n",
         .status = {404},
         .slug = {"not-found"},
         .after = OPEN},
        {.name = "an encoded NUL in a vehicle id",
         .raw = "GET /vehicles/%00 HTTP/1.1\r\n" HOST "\r\n",
         .status = {404},
         .slug = {"unknown-vehicle"},
         .after = OPEN},
        /* libmicrohttpd 0.9.75 ends the target at a raw NUL before the
         * daemon sees it, so this is served as /livez: the daemon cannot
         * tell (docs/operations.md, "The compute-cost bound"). */
        {.name = "a raw NUL in the target",
         .raw = "GET /livez\0junk HTTP/1.1\r\n" HOST "\r\n",
         .raw_len = sizeof("GET /livez\0junk HTTP/1.1\r\n" HOST "\r\n") - 1,
         .status = {200},
         .after = OPEN},
        /* Other escapes are decoded (RFC 3986 section 6.2.2.2). */
        {.name = "an encoded letter in the path",
         .raw = "GET /%6civez HTTP/1.1\r\n" HOST "\r\n",
         .status = {200},
         .after = OPEN},
        {.name = "a malformed escape",
         .raw = "GET /livez%zz HTTP/1.1\r\n" HOST "\r\n",
         .status = {404},
         .slug = {"not-found"},
         .after = OPEN},
        /* RFC 9112 section 2.2 lets a server take a bare LF as a line
         * end; libmicrohttpd does. */
        {.name = "bare LF line ends",
         .raw = "GET /livez HTTP/1.1\nHost: 127.0.0.1\n\n",
         .status = {200},
         .after = OPEN},
        {.name = "a bare CR in the request line",
         .raw = "GET /livez HTTP/1.1\rX\r\n" HOST "\r\n",
         .status = {400},
         .after = CLOSED},
        /* RFC 9112 section 2.2: empty lines before a request are
         * ignored. */
        {.name = "empty lines before the request line",
         .raw = "\r\n\r\nGET /livez HTTP/1.1\r\n" HOST "\r\n",
         .status = {200},
         .after = OPEN},
        /* RFC 9112 section 3.2.2: a server must accept the absolute
         * form. */
        {.name = "the absolute form of the target",
         .raw = "GET http://127.0.0.1/livez HTTP/1.1\r\n" HOST "\r\n",
         .status = {200},
         .after = OPEN},
        {.name = "the absolute form, upper-case, with a port",
         .raw = "GET HTTP://127.0.0.1:8080/nope HTTP/1.1\r\n" HOST "\r\n",
         .then_post = true,
         .status = {404, 200},
         .slug = {"not-found"},
         .after = OPEN},
        {.name = "a long path of two-byte characters",
         .make = long_path,
         .status = {404},
         .slug = {"not-found"},
         .after = OPEN},
    };

    RUN(CASES);
}

/* ---- header fields ------------------------------------------------------ */

Test(http_hostile, header_fields, .fini = hx_cleanup, .timeout = 60)
{
    static const struct hostile CASES[] = {
        /* libmicrohttpd's own answers when the header outgrows its 32 kB
         * of connection memory: 431 for a field, 414 for the target. */
        {.name = "a header field over the memory limit",
         .make = header_over_memory,
         .status = {431},
         .after = CLOSED},
        {.name = "2000 header fields",
         .make = many_headers,
         .status = {431},
         .after = CLOSED},
        {.name = "a target over the memory limit",
         .make = uri_over_memory,
         .status = {414},
         .after = CLOSED},
        /* RFC 9112 section 3.2: libmicrohttpd's 400 for HTTP/1.1 without
         * Host. */
        {.name = "no Host in HTTP/1.1",
         .raw = "GET /livez HTTP/1.1\r\n\r\n",
         .status = {400},
         .after = CLOSED},
        {.name = "no Host in HTTP/1.0",
         .raw = "GET /livez HTTP/1.0\r\n\r\n",
         .status = {200},
         .after = CLOSED},
        /* RFC 9112 section 3.2: more than one Host, or an invalid one,
         * must be refused with 400. */
        {.name = "two Host fields",
         .raw = "GET /livez HTTP/1.1\r\nHost: a.example\r\nHost: "
                "b.example\r\n\r\n",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        {.name = "a Host with a space",
         .raw = "GET /livez HTTP/1.1\r\nHost: a b\r\n\r\n",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        {.name = "a Host with a path",
         .raw = "GET /livez HTTP/1.1\r\nHost: a.example/x\r\n\r\n",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        /* RFC 9110 section 7.2: an empty Host is valid. */
        {.name = "an empty Host",
         .raw = "GET /livez HTTP/1.1\r\nHost:\r\n\r\n",
         .status = {200},
         .after = OPEN},
        {.name = "a header line without a colon",
         .raw = "GET /livez HTTP/1.1\r\n" HOST "NoColon\r\n\r\n",
         .status = {400},
         .after = CLOSED},
        {.name = "whitespace before a colon",
         .raw = "GET /livez HTTP/1.1\r\n" HOST "X-A : b\r\n\r\n",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        /* RFC 9110 section 5.5: a field value with NUL, CR or LF must be
         * refused or cleaned.  libmicrohttpd 0.9.75 ends the value at a
         * NUL and drops the rest of the line, before the daemon sees it:
         * what it serves is the request without them, which cannot make
         * a field of its own. */
        {.name = "a NUL in a field value",
         .raw = "GET /livez HTTP/1.1\r\n" HOST "X-A: a\0b\r\n\r\n",
         .raw_len =
             sizeof("GET /livez HTTP/1.1\r\n" HOST "X-A: a\0b\r\n\r\n") - 1,
         .status = {200},
         .after = OPEN},
        /* A bare CR reads as a line end to some proxies, which would then
         * see a second field: refused. */
        {.name = "a bare CR in a field value",
         .raw = "GET /livez HTTP/1.1\r\n" HOST
                "X-A: a\rTransfer-Encoding: chunked\r\n\r\n",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        {.name = "a control character in a field value",
         .raw = "GET /livez HTTP/1.1\r\n" HOST "X-A: a\x01"
                "b\r\n\r\n",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        /* RFC 9112 section 5.2: a server refuses a folded line or reads
         * it as a space; libmicrohttpd unfolds a value (test_smuggling.c
         * has the folded framing fields, which are refused). */
        {.name = "a folded field",
         .raw = "GET /livez HTTP/1.1\r\n" HOST "X-A: a\r\n b\r\n\r\n",
         .status = {200},
         .after = OPEN},
        {.name = "Expect: 100-continue with a body over the limit",
         .make = expect_over_limit,
         .status = {413},
         .slug = {"body-too-large"},
         .after = CLOSED},
        /* RFC 9110 section 7.8: an upgrade the server does not do is
         * ignored. */
        {.name = "Upgrade: h2c",
         .raw = "GET /livez HTTP/1.1\r\n" HOST
                "Connection: Upgrade, HTTP2-Settings\r\nUpgrade: h2c\r\n"
                "HTTP2-Settings: AAMAAABkAARAAAAAAAIAAAAA\r\n\r\n",
         .status = {200},
         .after = OPEN},
        {.name = "Connection: close",
         .raw = "GET /livez HTTP/1.1\r\n" HOST "Connection: close\r\n\r\n",
         .status = {200},
         .after = CLOSED},
    };

    RUN(CASES);
}

/* ---- Content-Length ----------------------------------------------------- */

Test(http_hostile, content_length, .fini = hx_cleanup, .timeout = 60)
{
    static const struct hostile CASES[] = {
        /* libmicrohttpd's 400 for a value that is not digits. */
        {.name = "a negative Content-Length",
         .raw = POST_HEAD "Content-Length: -1\r\n\r\n{}",
         .status = {400},
         .after = CLOSED},
        {.name = "a non-numeric Content-Length",
         .raw = POST_HEAD "Content-Length: abc\r\n\r\n{}",
         .status = {400},
         .after = CLOSED},
        {.name = "a signed Content-Length",
         .raw = POST_HEAD "Content-Length: +2\r\n\r\n{}",
         .status = {400},
         .after = CLOSED},
        {.name = "a hexadecimal Content-Length",
         .raw = POST_HEAD "Content-Length: 0x2\r\n\r\n{}",
         .status = {400},
         .after = CLOSED},
        {.name = "an empty Content-Length",
         .raw = POST_HEAD "Content-Length: \r\n\r\n{}",
         .status = {400},
         .after = CLOSED},
        /* libmicrohttpd's 413 for a value past 64 bits. */
        {.name = "a Content-Length past 64 bits",
         .raw = POST_HEAD "Content-Length: 99999999999999999999999\r\n\r\n{}",
         .status = {413},
         .after = CLOSED},
        {.name = "a Content-Length over the limit",
         .make = content_length_over_limit,
         .status = {413},
         .slug = {"body-too-large"},
         .after = CLOSED},
        {.name = "two equal Content-Lengths",
         .raw = POST_HEAD "Content-Length: 2\r\nContent-Length: 2\r\n\r\n{}",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        {.name = "two different Content-Lengths",
         .raw = POST_HEAD "Content-Length: 2\r\nContent-Length: 40\r\n\r\n{}",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        /* The rest is read as the next request, which is garbage. */
        {.name = "a Content-Length smaller than the body",
         .raw = POST_HEAD "Content-Length: 2\r\n\r\n{}garbage\r\n\r\n",
         .status = {422},
         .slug = {"invalid-request"},
         .after = CLOSED},
        {.name = "a POST without Content-Length",
         .raw = POST_HEAD "\r\n",
         .then_post = true,
         .status = {400, 200},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "Content-Length: 0",
         .raw = POST_HEAD "Content-Length: 0\r\n\r\n",
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "a body on a GET",
         .raw = "GET /livez HTTP/1.1\r\n" HOST "Content-Length: 5\r\n\r\nhello",
         .then_post = true,
         .status = {200, 200},
         .after = OPEN},
    };

    RUN(CASES);
}

/* ---- Transfer-Encoding and chunks --------------------------------------- */

#define CHUNKED POST_HEAD "Transfer-Encoding: chunked\r\n\r\n"

Test(http_hostile, transfer_encoding, .fini = hx_cleanup, .timeout = 60)
{
    static const struct hostile CASES[] = {
        {.name = "Transfer-Encoding and Content-Length",
         .raw = POST_HEAD "Content-Length: 7\r\nTransfer-Encoding: chunked\r\n"
                          "\r\n2\r\n{}\r\n0\r\n\r\n",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        {.name = "Transfer-Encoding: gzip",
         .raw = POST_HEAD "Transfer-Encoding: gzip\r\n\r\n2\r\n{}\r\n0\r\n\r\n",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        {.name = "Transfer-Encoding: gzip, chunked",
         .raw = POST_HEAD "Transfer-Encoding: gzip, chunked\r\n\r\n"
                          "2\r\n{}\r\n0\r\n\r\n",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        {.name = "chunked in HTTP/1.0",
         .raw = "POST /coefficients HTTP/1.0\r\n" HOST CT
                "Transfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n",
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
        /* libmicrohttpd's 400 for a chunk size that is not hex digits. */
        {.name = "a chunk size that is not hex",
         .raw = CHUNKED "zz\r\n{}\r\n0\r\n\r\n",
         .status = {400},
         .after = CLOSED},
        {.name = "a negative chunk size",
         .raw = CHUNKED "-2\r\n{}\r\n0\r\n\r\n",
         .status = {400},
         .after = CLOSED},
        {.name = "whitespace after a chunk size",
         .raw = CHUNKED "2 \r\n{}\r\n0\r\n\r\n",
         .status = {400},
         .after = CLOSED},
        /* libmicrohttpd's 413 for a chunk size past 64 bits. */
        {.name = "a chunk size past 64 bits",
         .raw = CHUNKED "fffffffffffffffffffff\r\n{}\r\n0\r\n\r\n",
         .status = {413},
         .after = CLOSED},
        {.name = "chunk data longer than its size",
         .raw = CHUNKED "2\r\n{}XX\r\n0\r\n\r\n",
         .status = {400},
         .after = CLOSED},
        {.name = "a chunked body over the limit",
         .make = chunked_over_limit,
         .status = {413},
         .slug = {"body-too-large"},
         .after = CLOSED},
        /* Valid framings a client may use (RFC 9112 section 7.1). */
        {.name = "a chunk extension",
         .raw = CHUNKED "2;name=value\r\n{}\r\n0\r\n\r\n",
         .then_post = true,
         .status = {422, 200},
         .slug = {"invalid-request"},
         .after = OPEN},
        {.name = "a trailer field",
         .raw = CHUNKED "2\r\n{}\r\n0\r\nX-Trailer: 1\r\n\r\n",
         .then_post = true,
         .status = {422, 200},
         .slug = {"invalid-request"},
         .after = OPEN},
    };

    RUN(CASES);
}

/* ---- bodies and JSON ---------------------------------------------------- */

#define NUL_BODY "{\"vehicle\":\0}"

Test(http_hostile, bodies, .fini = hx_cleanup, .timeout = 60)
{
    static const struct hostile CASES[] = {
        /* RFC 8259 section 8.1: JSON over a network has no byte order
         * mark. */
        {.name = "a byte order mark",
         .body = "\xef\xbb\xbf" QC_DOC,
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "invalid UTF-8 in a string",
         .body = "{\"vehicle\":\"\xff\xfe\"}",
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "a Latin-1 body",
         .body = DOC("{\"model\":\"quart\xe9r\"}", COSINE, "20"),
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "an overlong UTF-8 encoding",
         .body = "{\"vehicle\":\"\xc0\xaf\"}",
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "a NUL byte in the body",
         .body = NUL_BODY,
         .body_len = sizeof(NUL_BODY) - 1,
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "an escaped NUL in a string",
         .body =
             DOC(QC_VEHICLE,
                 "{\"shape\":\"cos\\u0000ine\",\"depth\":0.01,\"width\":1.2}",
                 "20"),
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "a lone surrogate",
         .body = "{\"vehicle\":\"\\ud800\"}",
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "a control character in a string",
         .body = "{\"vehicle\":\"\x01\"}",
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        /* jansson stops at 2048 levels: a 400, not a stack overflow. */
        {.name = "arrays nested 100000 deep",
         .make = deep_arrays,
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "objects nested 100000 deep",
         .make = deep_objects,
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "100000 unclosed arrays",
         .make = deep_unclosed,
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "nesting 100000 deep inside a member",
         .make = deep_in_member,
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        /* A number too large for a double: 422 (docs/api.md, "Errors"). */
        {.name = "1e999",
         .body = DOC(QC_VEHICLE, COSINE, "1e999"),
         .status = {422},
         .slug = {"invalid-request"},
         .after = OPEN},
        {.name = "-1e999",
         .body =
             DOC(QC_VEHICLE,
                 "{\"shape\":\"cosine\",\"depth\":-1e999,\"width\":1.2}", "20"),
         .status = {422},
         .slug = {"invalid-request"},
         .after = OPEN},
        {.name = "1e-999, which reads as 0",
         .body = DOC(QC_VEHICLE, COSINE, "1e-999"),
         .status = {422},
         .slug = {"invalid-request"},
         .after = OPEN},
        {.name = "an integer past 64 bits",
         .body = DOC(QC_VEHICLE, COSINE, "123456789012345678901234567890"),
         .status = {422},
         .slug = {"invalid-request"},
         .after = OPEN},
        {.name = "a negative integer past 64 bits",
         .body = DOC(QC_VEHICLE,
                     "{\"shape\":\"cosine\",\"depth\":-99999999999999999999,"
                     "\"width\":1.2}",
                     "20"),
         .status = {422},
         .slug = {"invalid-request"},
         .after = OPEN},
        {.name = "grid points past 64 bits",
         .body = "{\"vehicle\":" QC_VEHICLE ",\"irregularity\":" COSINE
                 ",\"speed\":20,\"curves\":{\"speed\":{\"min\":1,\"max\":2,"
                 "\"points\":18446744073709551616}}}",
         .status = {422},
         .slug = {"invalid-request"},
         .after = OPEN},
        {.name = "a duplicate key",
         .body = "{\"vehicle\":" QC_VEHICLE ",\"irregularity\":" COSINE
                 ",\"speed\":20,\"speed\":30}",
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "a duplicate key in the vehicle",
         .body = DOC("{\"model\":\"quarter_car\",\"sprung_mass\":36000,"
                     "\"sprung_mass\":1,\"unsprung_mass\":4000,"
                     "\"suspension_stiffness\":8e6,\"tire_stiffness\":2.4e7}",
                     COSINE, "20"),
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "a top-level array",
         .body = "[" QC_DOC "]",
         .status = {422},
         .slug = {"invalid-request"},
         .after = OPEN},
        {.name = "two documents back to back",
         .body = QC_DOC QC_DOC,
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "garbage after the document",
         .body = QC_DOC "x",
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "only whitespace",
         .body = " \t\r\n ",
         .status = {400},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "a member name of 300 two-byte characters",
         .make = long_utf8_key,
         .status = {422},
         .slug = {"invalid-request"},
         .after = OPEN},
        {.name = "ten thousand unknown members",
         .make = many_unknown_members,
         .status = {422},
         .slug = {"invalid-request"},
         .after = OPEN},
        {.name = "a string of 900 kB",
         .make = huge_string,
         .status = {422},
         .slug = {"invalid-request"},
         .after = OPEN},
        {.name = "Content-Type: text/plain",
         .raw = "POST /coefficients HTTP/1.1\r\n" HOST
                "Content-Type: text/plain\r\nContent-Length: 2\r\n\r\n{}",
         .status = {415},
         .slug = {"unsupported-media-type"},
         .after = OPEN},
        {.name = "no Content-Type",
         .raw = "POST /coefficients HTTP/1.1\r\n" HOST
                "Content-Length: 2\r\n\r\n{}",
         .status = {415},
         .slug = {"unsupported-media-type"},
         .after = OPEN},
        {.name = "Content-Type: application/jsonx",
         .raw = "POST /coefficients HTTP/1.1\r\n" HOST
                "Content-Type: application/jsonx\r\nContent-Length: 2\r\n\r\n"
                "{}",
         .status = {415},
         .slug = {"unsupported-media-type"},
         .after = OPEN},
    };

    RUN(CASES);
}

/* ---- the connection ----------------------------------------------------- */

#define GET_LIVEZ  "GET /livez HTTP/1.1\r\n" HOST "\r\n"
#define GET_READYZ "GET /readyz HTTP/1.1\r\n" HOST "\r\n"

Test(http_hostile, connection, .fini = hx_cleanup, .timeout = 60)
{
    static const struct hostile CASES[] = {
        {.name = "three pipelined GETs",
         .raw = GET_LIVEZ GET_READYZ "GET /nope HTTP/1.1\r\n" HOST "\r\n",
         .status = {200, 200, 404},
         .slug = {NULL, NULL, "not-found"},
         .after = OPEN},
        {.name = "a pipelined GET, POST and GET",
         .raw = GET_LIVEZ,
         .then_post = true,
         .status = {200, 200},
         .after = OPEN},
        {.name = "keep-alive after a 404",
         .raw = "GET /nope HTTP/1.1\r\n" HOST "\r\n",
         .then_post = true,
         .status = {404, 200},
         .slug = {"not-found"},
         .after = OPEN},
        {.name = "keep-alive after a 405",
         .raw = "DELETE /coefficients HTTP/1.1\r\n" HOST "\r\n",
         .then_post = true,
         .status = {405, 200},
         .slug = {"method-not-allowed"},
         .after = OPEN},
        {.name = "keep-alive after a 415",
         .raw = "POST /coefficients HTTP/1.1\r\n" HOST
                "Content-Type: text/plain\r\nContent-Length: 2\r\n\r\n{}",
         .then_post = true,
         .status = {415, 200},
         .slug = {"unsupported-media-type"},
         .after = OPEN},
        {.name = "keep-alive after a 400 of the JSON",
         .raw = POST_HEAD "Content-Length: 1\r\n\r\n{",
         .then_post = true,
         .status = {400, 200},
         .slug = {"malformed-json"},
         .after = OPEN},
        {.name = "keep-alive after a 422",
         .raw = POST_HEAD "Content-Length: 2\r\n\r\n{}",
         .then_post = true,
         .status = {422, 200},
         .slug = {"invalid-request"},
         .after = OPEN},
        /* After a framing error the stream cannot be trusted: the request
         * behind it is never served. */
        {.name = "no keep-alive after a framing error",
         .raw = POST_HEAD "Content-Length: 2\r\nContent-Length: 2\r\n\r\n{}",
         .then_post = true,
         .status = {400},
         .slug = {"bad-request"},
         .after = CLOSED},
    };

    RUN(CASES);
}

/* ---- slow and stalled clients ------------------------------------------- */

/*
 * Against a daemon started with --timeout 1.  Every client connects at
 * once and sends its head; those with a trickle then send one more byte
 * every TRICKLE_MS, which resets libmicrohttpd's idle timer each time.
 * Each must be closed within CLOSE_S: --timeout bounds how long a request
 * may take to arrive, not only how long a connection may sit idle.
 */
#define TRICKLE_MS 100
#define CLOSE_S    5.0

struct slow {
    const char *name, *head;
    size_t head_len;     /* 0: strlen */
    const char *trickle; /* sent a byte at a time, or NULL */
    bool half_close;     /* the client shuts its sending side after head */
};

#define SLOW_TAIL                                                              \
    "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa" \
    "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
#define CHUNK_TAIL                                                             \
    "1\r\n \r\n1\r\n \r\n1\r\n \r\n1\r\n \r\n1\r\n \r\n1\r\n \r\n1\r\n \r\n"   \
    "1\r\n \r\n1\r\n \r\n1\r\n \r\n1\r\n \r\n1\r\n \r\n1\r\n \r\n1\r\n \r\n"   \
    "1\r\n \r\n1\r\n \r\n1\r\n \r\n1\r\n \r\n1\r\n \r\n1\r\n \r\n"
#define TLS_HELLO "\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03\x5a\x17"

Test(http_hostile, slow_clients_are_closed_after_the_timeout,
     .fini = hx_cleanup, .timeout = 60)
{
    static const struct slow CASES[] = {
        {.name = "an idle connection", .head = ""},
        {.name = "a stalled request line", .head = "GET /livez HT"},
        {.name = "a stalled header", .head = "GET /livez HTTP/1.1\r\n" HOST},
        {.name = "a slow request line", .head = "GET /", .trickle = SLOW_TAIL},
        {.name = "a slow header",
         .head = "GET /livez HTTP/1.1\r\n" HOST "X-Slow: ",
         .trickle = SLOW_TAIL},
        {.name = "a stalled body",
         .head = POST_HEAD "Content-Length: 1000\r\n\r\n{"},
        {.name = "a slow body",
         .head = POST_HEAD "Content-Length: 100000\r\n\r\n{",
         .trickle = SLOW_TAIL},
        {.name = "a slow chunked body", .head = CHUNKED, .trickle = CHUNK_TAIL},
        /* libmicrohttpd waits for the end of a request line that never
         * comes. */
        {.name = "a TLS ClientHello",
         .head = TLS_HELLO,
         .head_len = sizeof(TLS_HELLO) - 1},
        {.name = "idle after an answer", .head = GET_LIVEZ},
        {.name = "a slow header after an answer",
         .head = GET_LIVEZ "GET /livez HTTP/1.1\r\n" HOST "X-Slow: ",
         .trickle = SLOW_TAIL},
        /* A request cut short by the end of the stream has no right
         * answer.  libmicrohttpd 0.9.75 does not always close at the end
         * of the stream (it depends on how the last bytes and the FIN
         * arrive, and a runaway chunk size is never closed there), so
         * these are closed by the timeout at the latest. */
        {.name = "a Content-Length larger than the body, then EOF",
         .head = POST_HEAD "Content-Length: 1000\r\n\r\n{\"vehicle\":",
         .half_close = true},
        {.name = "a client that stops mid-body with EOF",
         .head = POST_HEAD "Content-Length: 300\r\n\r\n" QC_DOC,
         .half_close = true},
        {.name = "no last chunk, then EOF",
         .head = CHUNKED "2\r\n{}\r\n",
         .half_close = true},
        {.name = "a runaway chunk size, then EOF",
         .head = CHUNKED "7fffffffffffffff\r\n{\"vehicle\":",
         .half_close = true},
    };
    enum { N = sizeof(CASES) / sizeof(CASES[0]) };
    struct hx_daemon d;
    struct hx_expect ex;
    int fd[N];
    size_t sent[N];
    double closed_at[N], t0;
    size_t open = N, rounds = 0;
    int busy;

    hx_expect_compute(QC_DOC, &ex);
    hx_start(&d, HX_FLAGS("--timeout", "1"));
    /* The control: a client that keeps asking on one connection, each
     * request quick, is never cut however long it stays. */
    busy = hx_connect(d.port);
    cr_assert_geq(busy, 0);
    t0 = hx_now();
    for (size_t i = 0; i < N; i++) {
        const struct slow *s = &CASES[i];

        fd[i] = hx_connect(d.port);
        cr_assert_geq(fd[i], 0, "%s: connect", s->name);
        hx_send(fd[i], s->head, s->head_len ? s->head_len : strlen(s->head));
        if (s->half_close)
            shutdown(fd[i], SHUT_WR);
        sent[i] = 0;
        closed_at[i] = -1;
    }
    /* Three seconds at least, for the busy connection. */
    while ((open > 0 || hx_now() - t0 < 3.0) && hx_now() - t0 < CLOSE_S + 1.0) {
        hx_sleep_ms(TRICKLE_MS);
        if (++rounds % 3 == 0) {
            size_t len;
            bool closed;
            char *raw;

            hx_send_str(busy, GET_LIVEZ);
            raw = hx_raw_read(busy, 5.0, 1, &len, &closed);
            cr_assert(!closed && strncmp(raw, "HTTP/1.1 200", 12) == 0,
                      "a busy keep-alive connection was cut after %.1f s:\n%s",
                      hx_now() - t0, raw);
            free(raw);
        }
        for (size_t i = 0; i < N; i++) {
            const char *t = CASES[i].trickle;

            if (closed_at[i] >= 0)
                continue;
            if (hx_peer_closed(fd[i]) ||
                (t != NULL && t[sent[i]] != '\0' &&
                 hx_send_lenient(fd[i], t + sent[i], 1) != 1)) {
                closed_at[i] = hx_now() - t0;
                open--;
                continue;
            }
            if (t != NULL && t[sent[i]] != '\0')
                sent[i]++;
        }
    }
    for (size_t i = 0; i < N; i++) {
        cr_assert_geq(closed_at[i], 0,
                      "%s: still open %.1f s after connecting (--timeout 1); "
                      "%zu bytes trickled",
                      CASES[i].name, hx_now() - t0, sent[i]);
        cr_assert_leq(closed_at[i], CLOSE_S, "%s: closed only after %.1f s",
                      CASES[i].name, closed_at[i]);
        if (CASES[i].trickle != NULL)
            cr_assert_lt(sent[i], strlen(CASES[i].trickle),
                         "%s: the whole trickle was taken", CASES[i].name);
        close(fd[i]);
    }
    cr_assert_geq(rounds, 27, "the busy connection ran %.1f s only",
                  hx_now() - t0);
    close(busy);
    assert_still_serving(&d, &ex, "the slow clients");
    hx_stop(&d, 10.0);
    hx_expect_free(&ex);
}

/* ---- requests whose compute cost would be excessive --------------------- */

/*
 * A chain of n equal masses joined by springs k, contact s under DOF
 * s * (n / m), each contact stiffness 2k, contacts 0.5 m apart: a valid
 * vehicle of any size (the matrices model).
 */
static json_t *chain_vehicle(size_t n, size_t m, double mass, double k)
{
    json_t *M = json_array(), *K = json_array(), *S = json_array(),
           *Ki = json_array(), *l = json_array();

    for (size_t i = 0; i < n; i++) {
        json_t *mr = json_array(), *kr = json_array();

        for (size_t j = 0; j < n; j++) {
            double kv = 0.0;

            if (j == i)
                kv = (i == 0 || i == n - 1) ? k : 2.0 * k;
            else if (j + 1 == i || i + 1 == j)
                kv = -k;
            json_array_append_new(mr,
                                  j == i ? json_real(mass) : json_integer(0));
            json_array_append_new(kr,
                                  kv != 0.0 ? json_real(kv) : json_integer(0));
        }
        json_array_append_new(M, mr);
        json_array_append_new(K, kr);
    }
    for (size_t s = 0; s < m; s++) {
        json_t *sr = json_array(), *kr = json_array();

        for (size_t j = 0; j < n; j++)
            json_array_append_new(sr, json_integer(j == s * (n / m)));
        for (size_t j = 0; j < m; j++)
            json_array_append_new(kr, j == s ? json_real(2.0 * k)
                                             : json_integer(0));
        json_array_append_new(S, sr);
        json_array_append_new(Ki, kr);
        json_array_append_new(l, json_real(0.5 * (double)s));
    }
    return json_pack("{s:s, s:o, s:o, s:o, s:o, s:o}", "model", "matrices",
                     "mass", M, "free_stiffness", K, "sensor", S,
                     "contact_stiffness", Ki, "contact_positions", l);
}

/* A profile of p samples 1 m apart, its elevation 0 and 1 m in turn (so
 * that no segment is skipped), 0 at both ends. */
static json_t *zigzag_profile(size_t p)
{
    json_t *x = json_array(), *e = json_array();

    for (size_t i = 0; i < p; i++) {
        json_array_append_new(x, json_integer((json_int_t)i));
        json_array_append_new(
            e, json_integer(i == 0 || i + 1 == p ? 0 : (json_int_t)(i % 2)));
    }
    return json_pack("{s:s, s:o, s:o}", "shape", "profile", "x", x, "elevation",
                     e);
}

/*
 * The costliest request found at the default limits: --max-dofs 200 and
 * --max-contacts 64, a profile of p samples, and a stiff, light vehicle
 * crossing at the slowest speed, so that every phase the engine takes a
 * sine of is past 1e8 rad, where glibc reduces the argument the slow way
 * (about 90 ns a complex exponential instead of 20).  Its cost estimate is
 * 200 x (64 + 1 + 2p).
 */
static char *worst_case(size_t p)
{
    json_t *doc = json_pack("{s:o, s:o, s:f}", "vehicle",
                            chain_vehicle(200, 64, 1.0, 1e20), "irregularity",
                            zigzag_profile(p), "speed", 1e-3);

    cr_assert_not_null(doc);
    return hx_dump_free(doc);
}

/* The maximum DOFs and contacts with a grid of --max-points. */
static char *max_dofs_max_grid(const char *grid)
{
    json_t *doc =
        hx_request(chain_vehicle(200, 64, 1000.0, 1e6), 0.01, 1.2, 20.0);

    json_object_set_new(doc, "curves",
                        json_pack("{s:{s:f, s:f, s:i}}", grid, "min",
                                  strcmp(grid, "speed") == 0 ? 1.0 : 0.01,
                                  "max", 40.0, "points", 100000));
    return hx_dump_free(doc);
}

static void assert_refused_unworked(const struct hx_daemon *d, const char *name,
                                    const char *body, const char *pointer)
{
    struct hx_resp r;
    double misses = hx_scrape(d, "potholed_cache_misses_total");
    json_t *errors;

    cr_assert_lt(strlen(body), (size_t)1 << 20, "%s: %zu bytes", name,
                 strlen(body));
    hx_post_json(d, "/coefficients", body, &r);
    cr_assert_eq(r.status, 422, "%s: %ld %.300s", name, r.status, r.body);
    hx_assert_problem(&r, 422, "limit-exceeded");
    errors = json_object_get(r.json, "errors");
    cr_assert_str_eq(json_string_value(
                         json_object_get(json_array_get(errors, 0), "pointer")),
                     pointer, "%s: %s", name, r.body);
    hx_resp_free(&r);
    /* Refused from the estimate, before anything was decomposed. */
    cr_assert_eq(hx_scrape(d, "potholed_cache_misses_total"), misses,
                 "%s: the vehicle was decomposed", name);
}

Test(http_hostile, excessive_compute_is_refused_before_any_work,
     .fini = hx_cleanup, .timeout = 120)
{
    struct hx_daemon d;
    struct hx_expect ex;
    char *bv = max_dofs_max_grid("b_over_v"), *sp = max_dofs_max_grid("speed");
    char *worst = worst_case(100000);

    hx_expect_compute(QC_DOC, &ex);
    hx_start(&d, NULL);
    assert_refused_unworked(&d, "max DOFs with a b/v grid of max points", bv,
                            "/curves");
    assert_still_serving(&d, &ex, "max DOFs, b/v grid");
    assert_refused_unworked(&d, "max DOFs with a speed grid of max points", sp,
                            "/curves");
    assert_still_serving(&d, &ex, "max DOFs, speed grid");
    /* 4e7 by the estimate: answered after seconds of CPU until the
     * default --max-work was lowered to what one second of a core
     * computes at the slow rate. */
    assert_refused_unworked(&d, "max DOFs with a profile of max points", worst,
                            "");
    assert_still_serving(&d, &ex, "max DOFs, profile");
    free(bv);
    free(sp);
    free(worst);
    hx_stop(&d, 10.0);
    hx_expect_free(&ex);
}

/* The costliest request still admitted is answered, and right; one more
 * sample and it is refused. */
Test(http_hostile, the_costliest_admitted_request_is_answered,
     .fini = hx_cleanup, .timeout = 120)
{
    struct hx_daemon d;
    struct hx_expect ex, qc;
    struct hx_resp r;
    /* 200 x (65 + 2p) <= 5e6 for p <= 12467. */
    char *at = worst_case(12467), *over = worst_case(12468), why[256];

    hx_expect_compute(QC_DOC, &qc);
    hx_expect_compute(at, &ex);
    hx_start(&d, NULL);
    hx_post_json(&d, "/coefficients", at, &r);
    cr_assert_eq(r.status, 200, "%ld %.300s", r.status, r.body);
    cr_assert(hx_expect_check(&ex, r.json, 1e-12, why, sizeof(why)), "%s", why);
    hx_resp_free(&r);
    hx_post_json(&d, "/coefficients", over, &r);
    hx_assert_problem(&r, 422, "limit-exceeded");
    hx_resp_free(&r);
    assert_still_serving(&d, &qc, "the costliest request");
    free(at);
    free(over);
    hx_stop(&d, 10.0);
    hx_expect_free(&ex);
    hx_expect_free(&qc);
}

/* ---- connection limits -------------------------------------------------- */

/* One request on fd, which must be answered 200 and kept open. */
static void assert_served(int fd, const char *what)
{
    size_t len;
    bool closed;
    char *raw;

    hx_send_str(fd, GET_LIVEZ);
    raw = hx_raw_read(fd, 5.0, 1, &len, &closed);
    cr_assert(!closed && strncmp(raw, "HTTP/1.1 200", 12) == 0,
              "%s was not served:\n%s", what, raw);
    free(raw);
}

/* fd, connected past a limit, must be answered 503 overloaded at once,
 * with Retry-After and the flag in its detail, and closed. */
static void assert_turned_away(int fd, const char *what, const char *flag)
{
    static const char GET[] = GET_LIVEZ;
    size_t len;
    bool closed;
    char *raw;

    /* The answer comes whether or not the request is sent; a failed send
     * (the connection already half-closed) is no failure. */
    (void)!send(fd, GET, sizeof(GET) - 1, MSG_NOSIGNAL);
    raw = hx_raw_read(fd, READ_S, 1, &len, &closed);
    cr_assert(strncmp(raw, "HTTP/1.1 503 ", 13) == 0, "%s got: %s", what, raw);
    cr_assert(strstr(raw, "\r\nRetry-After: 1\r\n") != NULL, "%s", raw);
    cr_assert(strstr(raw, "\r\nConnection: close\r\n") != NULL, "%s", raw);
    cr_assert(strstr(raw, "/problems/overloaded") != NULL, "%s", raw);
    cr_assert(strstr(raw, flag) != NULL, "%s: no %s in %s", what, flag, raw);
    free(raw);
    raw = hx_raw_read(fd, READ_S, 1, &len, &closed);
    cr_assert(closed && len == 0, "%s was kept, or sent more: %s", what, raw);
    free(raw);
}

Test(http_hostile, connections_past_the_connection_limit_are_closed,
     .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_expect ex;
    int held[3], extra;

    hx_expect_compute(QC_DOC, &ex);
    /* One thread: libmicrohttpd splits the limit between its threads. */
    hx_start(&d, HX_FLAGS("--connection-limit", "3", "--threads", "1"));
    for (size_t i = 0; i < 3; i++) {
        held[i] = hx_connect(d.port);
        cr_assert_geq(held[i], 0);
        assert_served(held[i], "a connection under the limit");
    }
    for (size_t k = 0; k < 3; k++) {
        extra = hx_connect(d.port);
        if (extra >= 0) {
            assert_turned_away(extra, "a connection past the limit",
                               "--connection-limit");
            close(extra);
        }
    }
    /* The connections it holds are still served. */
    for (size_t i = 0; i < 3; i++)
        assert_served(held[i], "a held connection");
    cr_assert(hx_log_wait(&d, "--connection-limit reached", 5.0));
    close(held[0]);
    hx_sleep_ms(100);
    assert_still_serving(&d, &ex, "the connection limit");
    close(held[1]);
    close(held[2]);
    hx_stop(&d, 10.0);
    hx_expect_free(&ex);
}

Test(http_hostile, one_client_at_its_limit_does_not_shut_out_another,
     .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_expect ex;
    int a, b, c, other;

    hx_expect_compute(QC_DOC, &ex);
    hx_start(&d, HX_FLAGS("--per-ip-connection-limit", "2"));
    a = hx_connect(d.port);
    b = hx_connect(d.port);
    cr_assert(a >= 0 && b >= 0);
    assert_served(a, "the first connection of 127.0.0.1");
    assert_served(b, "the second connection of 127.0.0.1");
    c = hx_connect(d.port);
    if (c >= 0) {
        assert_turned_away(c, "a third connection of 127.0.0.1",
                           "--per-ip-connection-limit");
        close(c);
    }
    /* Another client address is served meanwhile, and so are a and b. */
    other = hx_connect_from(d.port, "127.0.0.2");
    cr_assert_geq(other, 0, "connect from 127.0.0.2: %s", strerror(errno));
    assert_served(other, "a connection of 127.0.0.2");
    assert_served(a, "the first connection of 127.0.0.1, again");
    close(other);
    close(a);
    hx_sleep_ms(100);
    /* One closed: room for one more from 127.0.0.1. */
    assert_still_serving(&d, &ex, "the per-IP limit");
    close(b);
    hx_stop(&d, 10.0);
    hx_expect_free(&ex);
}

/*
 * --timeout bounds how long a request takes to arrive, not how long it
 * computes: a body complete 0.7 s into a --timeout of 1 s, whose compute
 * takes about half a second more (past the reaper's look at 1.1 s at the
 * latest), is answered.
 */
Test(http_hostile, a_request_that_arrived_in_time_is_answered_however_long,
     .fini = hx_cleanup, .timeout = 120)
{
    struct hx_daemon d;
    struct hx_expect ex;
    struct hx_resp r;
    char *body = worst_case(12467), head[256], *raw, why[256];
    size_t blen = strlen(body), len;
    bool closed;
    int fd;

    hx_expect_compute(body, &ex);
    hx_start(&d, HX_FLAGS("--timeout", "1"));
    fd = hx_connect(d.port);
    cr_assert_geq(fd, 0);
    snprintf(head, sizeof(head), POST_HEAD "Content-Length: %zu\r\n\r\n", blen);
    hx_send_str(fd, head);
    hx_send(fd, body, blen / 2);
    hx_sleep_ms(700);
    hx_send(fd, body + blen / 2, blen - blen / 2);
    /* The worst case costs 0.44 s natively and tens of seconds under
     * valgrind (POTHOLED_TEST_SLOW), within the test's 120 s. */
    raw = hx_raw_read(fd, 30.0 * hx_slow() < 110.0 ? 30.0 * hx_slow() : 110.0,
                      1, &len, &closed);
    cr_assert_gt(hx_parse_response(raw, len, closed, &r), 0,
                 "no answer (closed: %d):\n%.300s", closed, raw);
    cr_assert_eq(r.status, 200, "%ld %.300s", r.status, r.body);
    cr_assert(hx_expect_check(&ex, r.json, 1e-12, why, sizeof(why)), "%s", why);
    hx_resp_free(&r);
    free(raw);
    close(fd);
    free(body);
    hx_stop(&d, 10.0);
    hx_expect_free(&ex);
}

/* ---- lingering close ---------------------------------------------------- */

/*
 * Reads fd until the daemon closes it (10 s at most), asserting that the
 * close is an end of file, not a reset.  Returns the bytes (the caller
 * frees them) and their count.
 */
static char *read_to_eof(int fd, size_t *len)
{
    size_t cap = 65536, got = 0;
    char *buf = malloc(cap);
    double until = hx_now() + 10.0;

    cr_assert_not_null(buf);
    for (;;) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        ssize_t n;

        cr_assert_gt(poll(&p, 1, 100), -1);
        cr_assert_lt(hx_now(), until, "not closed within 10 s");
        if (p.revents == 0)
            continue;
        if (got + 1 == cap) {
            cap *= 2;
            buf = realloc(buf, cap);
            cr_assert_not_null(buf);
        }
        n = recv(fd, buf + got, cap - 1 - got, 0);
        if (n < 0 && errno == EINTR)
            continue;
        cr_assert_geq(n, 0, "read after %zu bytes: %s", got, strerror(errno));
        if (n == 0)
            break;
        got += (size_t)n;
    }
    buf[got] = '\0';
    *len = got;
    return buf;
}

/*
 * A client that sends a body over --max-body-bytes in one go (headers and
 * 2 MiB together, a send buffer of 64 KiB so that the send waits on the
 * daemon's reading, as it does over a real network) gets the whole send
 * through and then reads the whole 413 and an end of file: the daemon
 * answers from the Content-Length, half-closes, and reads and drops the body
 * before it closes (lingering close).  Closed with the body unread, the
 * kernel's reset made the send fail with EPIPE and could lose the answer.
 */
Test(http_hostile, oversize_body_sent_at_once_reads_the_413, .fini = hx_cleanup,
     .timeout = 120)
{
    enum { TRIES = 20, BODY = 2 << 20 };
    static const char HEAD[] = POST_HEAD "Content-Length: 2097152\r\n\r\n";
    struct hx_daemon d;
    size_t len = sizeof(HEAD) - 1 + BODY;
    char *req = malloc(len);

    cr_assert_not_null(req);
    memcpy(req, HEAD, sizeof(HEAD) - 1);
    memset(req + sizeof(HEAD) - 1, ' ', BODY);
    hx_start(&d, NULL);
    for (int i = 0; i < TRIES; i++) {
        int fd = hx_connect(d.port), small = 65536;
        struct timeval tv = {.tv_sec = 10};
        struct hx_resp r;
        size_t got;
        char *buf;

        cr_assert_geq(fd, 0, "connect: %s", strerror(errno));
        cr_assert_eq(
            setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &small, sizeof(small)), 0);
        cr_assert_eq(setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv)),
                     0);
        hx_send(fd, req, len); /* asserts: no EPIPE, no ECONNRESET */
        buf = read_to_eof(fd, &got);
        cr_assert_gt(hx_parse_response(buf, got, true, &r), 0,
                     "try %d: no whole answer in %zu bytes", i, got);
        hx_assert_problem(&r, 413, "body-too-large");
        hx_resp_free(&r);
        free(buf);
        close(fd);
    }
    free(req);
    hx_stop(&d, 10.0);
}

/*
 * More closes than may linger at once.  With --connection-limit 1 held by a
 * silent connection, 300 clients (LINGER_MIN is 256) each send a request
 * and never close: each is answered 503 at admission and lingers for its
 * 2 s.  Then one more client sends 2 MiB at once, as the oversize test
 * does: it still gets its whole send through and reads the 503 and an end
 * of file, because the oldest lingering connection makes room for it.
 * When a full table closed the newcomer at once, with its body unread, the
 * kernel's reset failed its send (the chaos test's well-behaved client
 * once read "Connection reset by peer" so).
 */
Test(http_hostile, a_close_past_the_lingering_table_is_no_reset,
     .fini = hx_cleanup, .timeout = 120)
{
    enum { FILLERS = 300, BODY = 2 << 20 };
    static const char SMALL[] = "GET /livez HTTP/1.1\r\n" HOST "\r\n";
    static const char HEAD[] = POST_HEAD "Content-Length: 2097152\r\n\r\n";
    static int fillers[FILLERS];
    struct hx_daemon d;
    struct timeval tv = {.tv_sec = 10};
    size_t len = sizeof(HEAD) - 1 + BODY, got;
    char *req = malloc(len), *buf;
    int silent, fd, small = 65536;
    struct hx_resp r;

    cr_assert_geq(hx_raise_nofile(), 2 * FILLERS + 64);
    cr_assert_not_null(req);
    memcpy(req, HEAD, sizeof(HEAD) - 1);
    memset(req + sizeof(HEAD) - 1, ' ', BODY);
    hx_start(&d, HX_FLAGS("--connection-limit", "1"));
    silent = hx_connect(d.port);
    cr_assert_geq(silent, 0, "connect: %s", strerror(errno));
    hx_sleep_ms(200); /* admitted: the one connection there may be */
    for (int i = 0; i < FILLERS; i++) {
        fillers[i] = hx_connect(d.port);
        cr_assert_geq(fillers[i], 0, "filler %d: connect: %s", i,
                      strerror(errno));
        hx_send(fillers[i], SMALL, sizeof(SMALL) - 1);
    }
    fd = hx_connect(d.port);
    cr_assert_geq(fd, 0, "connect: %s", strerror(errno));
    cr_assert_eq(setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &small, sizeof(small)),
                 0);
    cr_assert_eq(setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv)), 0);
    hx_send(fd, req, len); /* asserts: no EPIPE, no ECONNRESET */
    buf = read_to_eof(fd, &got);
    cr_assert_gt(hx_parse_response(buf, got, true, &r), 0,
                 "no whole answer in %zu bytes", got);
    hx_assert_problem(&r, 503, "overloaded");
    hx_resp_free(&r);
    free(buf);
    close(fd);
    for (int i = 0; i < FILLERS; i++)
        close(fillers[i]);
    close(silent);
    free(req);
    hx_stop(&d, 10.0);
}

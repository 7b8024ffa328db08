/*
 * test_smuggling: request framings that smuggling relies on, sent over raw
 * TCP sockets because curl refuses to write them.  Both Transfer-Encoding
 * and Content-Length, two Content-Lengths, and a Transfer-Encoding other
 * than a single "chunked" must each get exactly one answer, a 400, on a
 * connection the daemon then closes, so that nothing after the headers is
 * ever read as a second request; after each, the daemon still answers
 * GET /livez.  The same holds when a framing header is disguised by
 * whitespace before its colon or by a folded line (RFC 9112, sections 5.1
 * and 5.2: a server must reject those with 400).  Well-formed answers are
 * appended to the contract log like curl's.
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"

/* What a smuggled request is: a second request hidden in the first. */
#define SMUGGLED "GET /readyz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"
/* SMUGGLED as one chunk, then the last chunk. */
#define SMUGGLED_CHUNKED "29\r\n" SMUGGLED "\r\n0\r\n\r\n"
#define POST_HEAD                                                              \
    "POST /coefficients HTTP/1.1\r\nHost: 127.0.0.1\r\n"                       \
    "Content-Type: application/json\r\n"

struct smuggle {
    const char *name, *request;
    bool our_problem; /* answered by the handler (a problem document) */
};

/*
 * Sends one raw request on a fresh connection, asserts one 400 answer, a
 * closed connection and no smuggled request served, then that /livez
 * still answers.
 */
static void assert_refused(const struct hx_daemon *d, const struct smuggle *s)
{
    struct hx_resp r;
    size_t len, used;
    bool closed;
    char *raw;
    int fd = hx_connect(d->port);
    char *log;

    cr_assert_geq(fd, 0, "connect");
    hx_send_str(fd, s->request);
    /* The daemon closes at once after a refusal; 2 s is ample. */
    raw = hx_raw_read(fd, 2.0, 0, &len, &closed);
    close(fd);
    cr_assert(closed, "%s: the connection was left open:\n%s", s->name, raw);
    /* libmicrohttpd 0.9.75's own refusals send their status line and
     * headers twice (its bug, before any handler runs): only the
     * handler's answers are held to one. */
    if (s->our_problem)
        cr_assert_eq(hx_count_responses(raw, len), 1,
                     "%s: %zu answers to one request:\n%s", s->name,
                     hx_count_responses(raw, len), raw);
    used = hx_parse_response(raw, len, true, &r);
    cr_assert_gt(used, 0, "%s: not an HTTP response:\n%s", s->name, raw);
    if (s->our_problem) {
        /* The method and path of the request line, for the contract. */
        char method[16], path[64];

        cr_assert_eq(sscanf(s->request, "%15s %63s", method, path), 2);
        hx_contract_log(method, path, &r);
    }
    cr_assert_eq(r.status, 400, "%s: %ld, expected 400:\n%s", s->name, r.status,
                 raw);
    cr_assert_str_eq(hx_header(&r, "Connection"), "close", "%s", s->name);
    if (s->our_problem)
        hx_assert_problem(&r, 400, "bad-request");
    hx_resp_free(&r);
    free(raw);

    /* Still alive, and the smuggled request was never served. */
    hx_get(d, "/livez", &r);
    cr_assert_eq(r.status, 200, "%s: /livez after it: %ld", s->name, r.status);
    hx_resp_free(&r);
    cr_assert(hx_log_wait(d, "\"path\":\"/livez\"", 5.0));
    log = hx_log(d);
    cr_assert_null(strstr(log, "\"path\":\"/readyz\""),
                   "%s: the smuggled GET /readyz was served:\n%s", s->name,
                   log);
    free(log);
}

static void run_cases(const struct smuggle *cases, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        /* A daemon per case: its log tells what it served. */
        struct hx_daemon d;

        hx_start(&d, NULL);
        assert_refused(&d, &cases[i]);
        hx_stop(&d, 10.0);
    }
}

Test(http_smuggling, both_transfer_encoding_and_content_length_is_400,
     .fini = hx_cleanup, .timeout = 60)
{
    static const struct smuggle CASES[] = {
        {"CL then TE",
         POST_HEAD "Content-Length: 4\r\nTransfer-Encoding: "
                   "chunked\r\n\r\n" SMUGGLED_CHUNKED,
         true},
        {"TE then CL",
         POST_HEAD "Transfer-Encoding: chunked\r\nContent-Length: 46\r\n\r\n"
                   "0\r\n\r\n" SMUGGLED,
         true},
        {"CL and TE in lower case",
         POST_HEAD "content-length: 4\r\ntransfer-encoding: "
                   "chunked\r\n\r\n" SMUGGLED_CHUNKED,
         true},
        {"CL and TE on a GET",
         "GET /livez HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 46\r\n"
         "Transfer-Encoding: chunked\r\n\r\n0\r\n\r\n" SMUGGLED,
         true},
    };

    run_cases(CASES, sizeof(CASES) / sizeof(CASES[0]));
}

Test(http_smuggling, two_content_lengths_are_400, .fini = hx_cleanup,
     .timeout = 60)
{
    static const struct smuggle CASES[] = {
        {"two equal CL",
         POST_HEAD "Content-Length: 2\r\nContent-Length: 2\r\n\r\n{}" SMUGGLED,
         true},
        {"two different CL",
         POST_HEAD "Content-Length: 2\r\nContent-Length: 43\r\n\r\n{}" SMUGGLED,
         true},
        /* libmicrohttpd refuses a list value itself, with its own HTML
         * page: still a 400 and a closed connection. */
        {"CL as a list", POST_HEAD "Content-Length: 2, 2\r\n\r\n{}" SMUGGLED,
         false},
    };

    run_cases(CASES, sizeof(CASES) / sizeof(CASES[0]));
}

Test(http_smuggling, transfer_encoding_other_than_chunked_is_400,
     .fini = hx_cleanup, .timeout = 60)
{
    static const struct smuggle CASES[] = {
        {"TE gzip, chunked",
         POST_HEAD "Transfer-Encoding: gzip, chunked\r\n\r\n" SMUGGLED_CHUNKED,
         true},
        {"TE identity",
         POST_HEAD "Transfer-Encoding: identity\r\n\r\n" SMUGGLED, true},
        {"TE gzip",
         POST_HEAD "Transfer-Encoding: gzip\r\n\r\n" SMUGGLED_CHUNKED, true},
        {"TE chunked, chunked",
         POST_HEAD
         "Transfer-Encoding: chunked, chunked\r\n\r\n" SMUGGLED_CHUNKED,
         true},
        {"TE chunked twice",
         POST_HEAD "Transfer-Encoding: chunked\r\nTransfer-Encoding: "
                   "chunked\r\n\r\n" SMUGGLED_CHUNKED,
         true},
        {"TE empty", POST_HEAD "Transfer-Encoding: \r\n\r\n" SMUGGLED, true},
        /* RFC 9112 makes the trailing space optional whitespace, but
         * libmicrohttpd 0.9.75 keeps it and does not frame the body as
         * chunked (it waits for the close): accepting it would make the
         * two disagree on where the request ends. */
        {"TE 'chunked '",
         POST_HEAD "Transfer-Encoding: chunked \r\n\r\n" SMUGGLED_CHUNKED,
         true},
        {"TE 'chunked\\t'",
         POST_HEAD "Transfer-Encoding: chunked\t\r\n\r\n" SMUGGLED_CHUNKED,
         true},
    };

    run_cases(CASES, sizeof(CASES) / sizeof(CASES[0]));
}

/*
 * "Transfer-Encoding : chunked" is not a header libmicrohttpd 0.9.75 frames
 * by, but a proxy in front may well be (many strip the space): with a
 * Content-Length too, the two disagree on where the request ends.  RFC
 * 9112 section 5.1: whitespace between a field name and the colon must be
 * refused with 400; section 5.2: so must a folded line, or be unfolded
 * before the framing is decided.
 */
#define DISGUISED(test, label, request)                                        \
    Test(http_smuggling, test, .fini = hx_cleanup, .timeout = 30)              \
    {                                                                          \
        static const struct smuggle CASE = {label, request, true};             \
                                                                               \
        run_cases(&CASE, 1);                                                   \
    }

DISGUISED(
    space_before_the_colon_of_transfer_encoding_is_400,
    "CL and 'Transfer-Encoding : chunked'",
    POST_HEAD
    "Content-Length: 4\r\nTransfer-Encoding : chunked\r\n\r\n" SMUGGLED_CHUNKED)
DISGUISED(tab_before_the_colon_of_transfer_encoding_is_400,
          "CL and 'Transfer-Encoding\\t: chunked'",
          POST_HEAD "Content-Length: 4\r\nTransfer-Encoding\t: "
                    "chunked\r\n\r\n" SMUGGLED_CHUNKED)
DISGUISED(folded_transfer_encoding_is_400, "CL and a folded Transfer-Encoding",
          POST_HEAD "Content-Length: 4\r\nTransfer-Encoding:\r\n "
                    "chunked\r\n\r\n" SMUGGLED_CHUNKED)
DISGUISED(space_before_the_colon_of_content_length_is_400,
          "'Content-Length : 46' and TE",
          POST_HEAD "Content-Length : 46\r\nTransfer-Encoding: chunked\r\n\r\n"
                    "0\r\n\r\n" SMUGGLED)

/* The control: a chunked request alone is framed, answered and the
 * connection kept for the next request. */
Test(http_smuggling, chunked_alone_is_answered_and_kept_alive,
     .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct hx_expect ex;
    char *qc = hx_dump_free(
        hx_request(hx_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20));
    char head[4096], why[256], *raw;
    size_t len, used;
    bool closed;
    int fd;

    hx_expect_compute(qc, &ex);
    hx_start(&d, NULL);
    fd = hx_connect(d.port);
    cr_assert_geq(fd, 0);
    snprintf(head, sizeof(head),
             POST_HEAD "Transfer-Encoding: chunked\r\n\r\n%zx\r\n", strlen(qc));
    hx_send_str(fd, head);
    hx_send_str(fd, qc);
    hx_send_str(fd, "\r\n0\r\n\r\n" SMUGGLED);
    /* Two answers on one connection: the POST, then the pipelined GET. */
    raw = hx_raw_read(fd, 5.0, 2, &len, &closed);
    used = hx_parse_response(raw, len, false, &r);
    cr_assert_gt(used, 0, "no complete answer:\n%s", raw);
    hx_contract_log("POST", "/coefficients", &r);
    cr_assert_eq(r.status, 200, "%.300s", r.body);
    cr_assert(hx_expect_check(&ex, r.json, 1e-12, why, sizeof(why)), "%s", why);
    cr_assert_null(hx_header(&r, "Connection"));
    hx_resp_free(&r);
    cr_assert_gt(hx_parse_response(raw + used, len - used, false, &r), 0,
                 "the pipelined request got no answer:\n%s", raw + used);
    hx_contract_log("GET", "/readyz", &r);
    cr_assert_eq(r.status, 200);
    cr_assert_str_eq(json_string_value(hx_member(&r, "status")), "ready");
    hx_resp_free(&r);
    cr_assert(!closed, "the connection was closed");
    close(fd);
    free(raw);
    free(qc);
    hx_expect_free(&ex);
    hx_stop(&d, 10.0);
}

/*
 * The framing checks run before routing, so every route refuses them the
 * same way, whatever its method; each answer goes to the contract log,
 * where openapi.yaml must document it.
 */
Test(http_smuggling, every_route_refuses_bad_framing, .fini = hx_cleanup,
     .timeout = 60)
{
    static const char *const targets[][2] = {
        {"POST", "/coefficients"},
        {"OPTIONS", "/coefficients"},
        {"POST", "/vehicles"},
        {"OPTIONS", "/vehicles"},
        {"GET",
         "/vehicles/"
         "0000000000000000000000000000000000000000000000000000000000000000"},
        {"OPTIONS", "/vehicles/"
                    "0000000000000000000000000000000000000000000000000000000000"
                    "000000"},
        {"GET", "/livez"},
        {"OPTIONS", "/livez"},
        {"GET", "/readyz"},
        {"OPTIONS", "/readyz"},
        {"GET", "/metrics"},
        {"OPTIONS", "/metrics"},
        {"GET", "/openapi.yaml"},
        {"OPTIONS", "/openapi.yaml"},
        {"POST", "/simulate"},
        {"OPTIONS", "/simulate"},
        {"POST", "/bridges"},
        {"OPTIONS", "/bridges"},
        {"POST", "/studies"},
        {"OPTIONS", "/studies"},
    };
    struct hx_daemon d;

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(targets) / sizeof(targets[0]); i++) {
        char req[512], *raw;
        struct hx_resp r;
        size_t len;
        bool closed;
        int fd = hx_connect(d.port);

        cr_assert_geq(fd, 0, "connect");
        snprintf(req, sizeof(req),
                 "%s %s HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: "
                 "application/json\r\nContent-Length: 5\r\n"
                 "Transfer-Encoding: chunked\r\n\r\n0\r\n\r\n",
                 targets[i][0], targets[i][1]);
        hx_send_str(fd, req);
        raw = hx_raw_read(fd, 2.0, 0, &len, &closed);
        close(fd);
        cr_assert(closed, "%s %s: left open", targets[i][0], targets[i][1]);
        cr_assert_eq(hx_count_responses(raw, len), 1, "%s", raw);
        cr_assert_gt(hx_parse_response(raw, len, true, &r), 0, "%s", raw);
        hx_contract_log(targets[i][0], targets[i][1], &r);
        hx_assert_problem(&r, 400, "bad-request");
        hx_resp_free(&r);
        free(raw);
    }
    hx_stop(&d, 10.0);
}

/*
 * test_ndjson: NDJSON batches over HTTP (Content-Type:
 * application/x-ndjson on POST /coefficients, /simulate, /bridges and
 * /studies) against the live daemon.
 *
 * What a batch promises, each asserted on real answers:
 *   - line for line, the answer a single request (application/json) of the
 *     same document gets, byte for byte but for the "line":N, prefix and
 *     the "cache" member (a vehicle cached by an earlier line is a hit),
 *     for good lines and bad ones (malformed JSON, missing members,
 *     invalid values, unknown and known vehicle_id), blank lines counted
 *     but skipped, CRLF line ends, on each of the four routes;
 *   - answers leave while the batch still arrives (raw TCP, chunked);
 *   - memory bounded by the line, not the batch: 100 000 lines grow the
 *     daemon's peak RSS by less than 64 MiB;
 *   - a client that stops reading is cut off after --timeout, and others
 *     are served meanwhile and afterwards; one that sends without reading
 *     is not read past the sockets' buffers and the inbox;
 *   - SIGTERM cuts a running batch (no final chunk), and the daemon exits;
 *   - the limits (--max-batch-lines, --max-body-bytes per line,
 *     --max-batches), 406 for an Accept without application/x-ndjson, an
 *     empty batch, HTTP/1.0, the bearer token, /metrics and the access
 *     log.
 * Every complete answer read here goes to the contract log (tests/contract
 * checks NDJSON bodies line by line) but the 100,000 lines', which are
 * counted as they arrive and never kept.
 */
#include <criterion/criterion.h>
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "harness.h"

#define NDJSON    "application/x-ndjson"
#define NDJSON_CT "Content-Type: " NDJSON
#define UNKNOWN_ID                                                             \
    "0000000000000000000000000000000000000000000000000000000000000000"

/* ---- documents ---------------------------------------------------------- */

/* An example document of the source tree as one compact line (new). */
static char *example_line(const char *relpath)
{
    size_t len;
    char *text = hx_read_file(relpath, &len);
    json_t *doc = hx_parse(text);

    free(text);
    return hx_dump_free(doc);
}

/* The document line with one member set (value stolen) or, value NULL,
 * removed (new). */
static char *with_member(const char *line, const char *key, json_t *value)
{
    json_t *doc = hx_parse(line);

    if (value != NULL)
        cr_assert_eq(json_object_set_new(doc, key, value), 0);
    else
        json_object_del(doc, key);
    return hx_dump_free(doc);
}

/* The document line with its vehicle replaced by vehicle_id id (new). */
static char *with_vehicle_id(const char *line, const char *id)
{
    json_t *doc = hx_parse(line);

    json_object_del(doc, "vehicle");
    cr_assert_eq(json_object_set_new(doc, "vehicle_id", json_string(id)), 0);
    return hx_dump_free(doc);
}

/* POST /vehicles of the vehicle of document line: its vehicle_id (new). */
static char *post_vehicle_of(const struct hx_daemon *d, const char *line)
{
    json_t *doc = hx_parse(line);
    char *vdoc = hx_dump_free(
        hx_vehicle_doc(json_incref(json_object_get(doc, "vehicle"))));
    struct hx_resp r;
    char *id;

    hx_post_json(d, "/vehicles", vdoc, &r);
    cr_assert(r.status == 201 || r.status == 200, "POST /vehicles: %ld %s",
              r.status, r.body);
    id = strdup(json_string_value(hx_member(&r, "vehicle_id")));
    cr_assert_not_null(id);
    hx_resp_free(&r);
    free(vdoc);
    json_decref(doc);
    return id;
}

/* ---- answers ------------------------------------------------------------ */

/* POST of an NDJSON body; asserts that a response came. */
static void post_batch(const struct hx_daemon *d, const char *path,
                       const char *body, size_t len, const char *const *headers,
                       struct hx_resp *r)
{
    struct hx_req rq = {.method = "POST",
                        .path = path,
                        .headers = headers ? headers : HX_FLAGS(NDJSON_CT),
                        .body = body,
                        .len = len};

    hx_do(d, &rq, r);
}

struct lines {
    char **v; /* each line without its "\n" (new) */
    size_t n;
};

/* The answer lines of an NDJSON body: every one ends with "\n". */
static void split_lines(const char *body, size_t len, struct lines *out)
{
    size_t at = 0;

    memset(out, 0, sizeof(*out));
    while (at < len) {
        const char *nl = memchr(body + at, '\n', len - at);

        cr_assert_not_null(nl, "the last answer line has no newline: %.200s",
                           body + at);
        out->v = realloc(out->v, (out->n + 1) * sizeof(*out->v));
        cr_assert_not_null(out->v);
        out->v[out->n] = strndup(body + at, (size_t)(nl - (body + at)));
        cr_assert_not_null(out->v[out->n]);
        out->n++;
        at = (size_t)(nl - body) + 1;
    }
}

static void lines_free_all(struct lines *l)
{
    for (size_t i = 0; i < l->n; i++)
        free(l->v[i]);
    free(l->v);
    memset(l, 0, sizeof(*l));
}

/* The answer line without its "line":N, prefix, asserting that it has it
 * for lineno: the document a single request gets (new). */
static char *unline(const char *answer, size_t lineno)
{
    char prefix[48];
    size_t n =
        (size_t)snprintf(prefix, sizeof(prefix), "{\"line\":%zu,", lineno);
    char *doc;

    cr_assert(strncmp(answer, prefix, n) == 0,
              "the answer of line %zu does not start with %s: %.200s", lineno,
              prefix, answer);
    doc = malloc(strlen(answer) - n + 2);
    cr_assert_not_null(doc);
    doc[0] = '{';
    strcpy(doc + 1, answer + n);
    return doc;
}

/* text with every "cache" member removed, and its comma (new): the one
 * member a batch line may differ in from its single request.  Its value is
 * a string ("hit" or "miss"), or an array of them (a study's). */
static char *uncache(const char *text)
{
    static const char KEY[] = "\"cache\":";
    char *out = strdup(text), *p;

    cr_assert_not_null(out);
    while ((p = strstr(out, KEY)) != NULL) {
        char *end = p + sizeof(KEY) - 1;

        if (*end == '[')
            end = strchr(end, ']');
        else {
            cr_assert_eq(*end, '"', "%.200s", p);
            end = strchr(end + 1, '"');
        }
        cr_assert_not_null(end);
        end++;
        if (p > out && p[-1] == ',')
            p--;
        else if (*end == ',')
            end++;
        memmove(p, end, strlen(end) + 1);
    }
    return out;
}

/* Asserts that r is a 200 NDJSON answer, and splits it. */
static void assert_ndjson(const struct hx_resp *r, struct lines *out)
{
    cr_assert_eq(r->status, 200, "%ld %.300s", r->status, r->body);
    cr_assert_not_null(r->content_type);
    cr_assert_str_eq(r->content_type, NDJSON);
    split_lines(r->body, r->len, out);
}

/* The problem document of answer line text (new reference), asserting its
 * line, status and type slug. */
static json_t *assert_problem_line(const char *text, size_t lineno, long status,
                                   const char *slug)
{
    json_t *doc = hx_parse(text);
    char type[96];

    snprintf(type, sizeof(type), "/problems/%s", slug);
    cr_assert_eq(json_integer_value(json_object_get(doc, "line")),
                 (json_int_t)lineno, "%s", text);
    cr_assert_eq(json_integer_value(json_object_get(doc, "status")), status,
                 "%s", text);
    cr_assert_str_eq(json_string_value(json_object_get(doc, "type")), type,
                     "%s", text);
    cr_assert(json_is_string(json_object_get(doc, "detail")), "%s", text);
    return doc;
}

/* ---- line for line what single requests answer -------------------------- */

/* Whether a line (without its newline) is blank: skipped, never answered. */
static bool is_blank(const char *line)
{
    return line[strspn(line, " \t\r")] == '\0';
}

/*
 * The answers got of lines (each without its newline; "" a blank line; a
 * line ending in "\r" a CRLF one; NULL-terminated) on path, against every
 * non-blank line sent as a single request: the batch answered exactly the
 * non-blank lines, in order, each with its physical line number, and each
 * answer is byte for byte the single request's but for "line":N, and
 * "cache".  Returns the number of answers that were results.
 */
static size_t assert_singles(const struct hx_daemon *d, const char *path,
                             const char *const *lines, const struct lines *got)
{
    size_t k = 0, results = 0;

    for (size_t i = 0; lines[i] != NULL; i++) {
        const char *line = lines[i];
        size_t ll = strlen(line);
        char *single_doc, *want, *have, *doc;
        struct hx_resp s;

        if (is_blank(line))
            continue;
        cr_assert_lt(k, got->n, "%s: line %zu has no answer (%zu answers)",
                     path, i + 1, got->n);
        single_doc =
            strndup(line, ll > 0 && line[ll - 1] == '\r' ? ll - 1 : ll);
        cr_assert_not_null(single_doc);
        hx_post_json(d, path, single_doc, &s);
        doc = unline(got->v[k], i + 1);
        want = uncache(s.body);
        have = uncache(doc);
        cr_assert_str_eq(have, want,
                         "%s line %zu: the batch answered\n%.600s\nthe "
                         "single request (%ld)\n%.600s",
                         path, i + 1, have, s.status, want);
        results += s.status == 200;
        free(want);
        free(have);
        free(doc);
        free(single_doc);
        hx_resp_free(&s);
        k++;
    }
    cr_assert_eq(k, got->n, "%s: %zu answers for %zu non-blank lines", path,
                 got->n, k);
    return results;
}

/* lines (NULL-terminated), each followed by "\n" (new; *len set). */
static char *join_lines(const char *const *lines, size_t *len)
{
    size_t n = 0;
    char *body;

    for (size_t i = 0; lines[i] != NULL; i++)
        n += strlen(lines[i]) + 1;
    body = malloc(n + 1);
    cr_assert_not_null(body);
    body[0] = '\0';
    for (size_t i = 0; lines[i] != NULL; i++) {
        strcat(body, lines[i]);
        strcat(body, "\n");
    }
    *len = n;
    return body;
}

/* The batch of lines on path, then each line as a single request
 * (assert_singles).  Returns the number of results. */
static size_t assert_batch_is_singles(const struct hx_daemon *d,
                                      const char *path,
                                      const char *const *lines)
{
    size_t len, results;
    char *body = join_lines(lines, &len);
    struct hx_resp r;
    struct lines got;

    post_batch(d, path, body, len, NULL, &r);
    assert_ndjson(&r, &got);
    results = assert_singles(d, path, lines, &got);
    lines_free_all(&got);
    hx_resp_free(&r);
    free(body);
    return results;
}

/* The bad lines every route shares, after its good ones: blank lines,
 * malformed JSON (CRLF), no members, an invalid value, an unknown
 * vehicle_id, a document that is not an object. */
#define BAD_LINES                                                              \
    "", "  \t\r", "{\"speed\":\r", "{}\r", bad_value, unknown, "[1,2]"

Test(ndjson_http, coefficients_lines_are_single_requests, .fini = hx_cleanup,
     .timeout = 120)
{
    struct hx_daemon d;
    struct hx_expect ex;
    char *good = example_line("examples/quarter-car.json");
    char *half = example_line("examples/half-car.json");
    char *bad_value, *unknown, *known, *crlf, *posted, *by_post, *extra;
    size_t results;

    hx_start(&d, NULL);
    /* The quarter car is cached by the batch's first line; the half car by
     * POST /vehicles before the batch. */
    hx_expect_compute(good, &ex);
    bad_value = with_member(good, "speed", json_real(-20));
    unknown = with_vehicle_id(good, UNKNOWN_ID);
    known = with_vehicle_id(good, ex.vehicle_id);
    posted = post_vehicle_of(&d, half);
    by_post = with_vehicle_id(half, posted);
    extra = with_member(good, "bogus", json_integer(1));
    crlf = malloc(strlen(known) + 2);
    cr_assert_not_null(crlf);
    sprintf(crlf, "%s\r", known);
    results = assert_batch_is_singles(
        &d, "/coefficients",
        HX_FLAGS(good, BAD_LINES, known, crlf, by_post, extra));
    cr_assert_eq(results, 4, "good, known, known (CRLF), posted: %zu", results);
    hx_expect_free(&ex);
    free(good), free(half), free(bad_value), free(unknown), free(known);
    free(crlf), free(posted), free(by_post), free(extra);
    hx_stop(&d, 10.0);
}

/* A route whose lines can name a vehicle cached by POST /vehicles: the
 * example, the bad lines, that vehicle_id, and the example without the
 * member drop (422).  bad is the example with an invalid value. */
static void vehicle_route_case(const char *path, const char *example,
                               const char *key, json_t *bad, const char *drop)
{
    struct hx_daemon d;
    char *good = example_line(example);
    char *bad_value = with_member(good, key, bad);
    char *unknown = with_vehicle_id(good, UNKNOWN_ID);
    char *id, *known, *dropped = with_member(good, drop, NULL);

    hx_start(&d, NULL);
    id = post_vehicle_of(&d, good);
    known = with_vehicle_id(good, id);
    cr_assert_eq(assert_batch_is_singles(
                     &d, path, HX_FLAGS(good, BAD_LINES, known, dropped)),
                 2, "%s: the example and its vehicle_id are results", path);
    free(good), free(bad_value), free(unknown), free(id), free(known);
    free(dropped);
    hx_stop(&d, 10.0);
}

Test(ndjson_http, simulate_lines_are_single_requests, .fini = hx_cleanup,
     .timeout = 120)
{
    vehicle_route_case("/simulate", "examples/simulate-half-car.json", "speed",
                       json_string("fast"), "duration");
}

Test(ndjson_http, bridges_lines_are_single_requests, .fini = hx_cleanup,
     .timeout = 120)
{
    vehicle_route_case("/bridges", "examples/bridge-half-car.json", "speed",
                       json_real(0), "bridge");
}

Test(ndjson_http, studies_lines_are_single_requests, .fini = hx_cleanup,
     .timeout = 120)
{
    struct hx_daemon d;
    char *good = example_line("examples/study-air-steel.json");
    char *bad_value = with_member(good, "speed", json_real(-1));
    char *unknown = with_vehicle_id(good, UNKNOWN_ID);
    char *no_study = with_member(good, "study", NULL);
    char *id, *by_id;

    hx_start(&d, NULL);
    /* A study takes no vehicle_id, known or not: a problem either way. */
    id = post_vehicle_of(&d, good);
    by_id = with_vehicle_id(good, id);
    cr_assert_eq(
        assert_batch_is_singles(
            &d, "/studies", HX_FLAGS(good, BAD_LINES, by_id, no_study, good)),
        2);
    free(good), free(bad_value), free(unknown), free(no_study), free(id);
    free(by_id);
    hx_stop(&d, 10.0);
}

/*
 * The lines of a batch are computed by several threads at once, yet a line
 * naming the vehicle_id of a vehicle that an earlier line of the same
 * batch carries is answered as if the lines ran one by one: a hit.  The
 * earlier line is a 200-DOF chain, whose decomposition takes long enough
 * for the later lines to be computed meanwhile.
 */
Test(ndjson_http, lines_naming_a_vehicle_an_earlier_line_carries_are_hits,
     .fini = hx_cleanup, .timeout = 120)
{
    enum { NAMED = 16 };
    struct hx_daemon d;
    struct hx_expect ex;
    struct hx_resp r;
    struct lines got;
    char *costly = hx_costly_cpu_request(200, 2);
    char *cosine = with_member(costly, "irregularity",
                               json_pack("{s:s,s:f,s:f}", "shape", "cosine",
                                         "depth", 0.01, "width", 1.2));
    char *chain = with_member(cosine, "speed", json_real(20)), *named, *body;
    const char *lines[NAMED + 2];
    size_t len;

    hx_expect_compute(chain, &ex);
    named = with_vehicle_id(chain, ex.vehicle_id);
    lines[0] = chain;
    for (size_t i = 1; i <= NAMED; i++)
        lines[i] = named;
    lines[NAMED + 1] = NULL;
    body = join_lines(lines, &len);
    hx_start(&d, HX_FLAGS("--workers", "4"));
    post_batch(&d, "/coefficients", body, len, NULL, &r);
    assert_ndjson(&r, &got);
    cr_assert_eq(got.n, NAMED + 1);
    cr_assert(strstr(got.v[0], "\"cache\":\"miss\"") != NULL, "%.200s",
              got.v[0]);
    for (size_t i = 1; i <= NAMED; i++) {
        char *doc = unline(got.v[i], i + 1);

        cr_assert(strstr(doc, "\"cache\":\"hit\"") != NULL,
                  "line %zu, naming the vehicle of line 1: %.300s", i + 1, doc);
        free(doc);
    }
    /* And each is the single request's answer. */
    cr_assert_eq(assert_singles(&d, "/coefficients", lines, &got), NAMED + 1);
    lines_free_all(&got);
    hx_resp_free(&r);
    hx_expect_free(&ex);
    free(costly), free(cosine), free(chain), free(named), free(body);
    hx_stop(&d, 10.0);
}

/* ---- raw TCP ------------------------------------------------------------ */

#define RAW_HEAD(path, version, framing)                                       \
    "POST " path " " version "\r\nHost: 127.0.0.1\r\n"                         \
    "Content-Type: " NDJSON "\r\n" framing "\r\n"

/* Sends text as one chunk of a chunked body. */
static void send_chunk(int fd, const char *text)
{
    char size[32];

    snprintf(size, sizeof(size), "%zx\r\n", strlen(text));
    hx_send_str(fd, size);
    hx_send_str(fd, text);
    hx_send_str(fd, "\r\n");
}

/* Whether the answer line of lineno is in s whole (its newline too). */
static bool answer_in(const struct hx_stream *s, size_t lineno)
{
    char prefix[48];
    const char *at;

    if (s->head == 0)
        return false;
    snprintf(prefix, sizeof(prefix), "{\"line\":%zu,", lineno);
    at = strstr(s->buf + s->head, prefix);
    return at != NULL && strchr(at, '\n') != NULL;
}

/* Reads s until the response is complete or the peer ends it. */
static void read_whole(struct hx_stream *s)
{
    double deadline = hx_now() + HX_HTTP_TIMEOUT_S;

    while (!s->complete && s->end == HX_END_TIMEOUT && hx_now() < deadline)
        (void)hx_stream_read(s, (size_t)1 << 20, 0.5);
}

Test(ndjson_http, the_first_answer_leaves_before_the_last_line_arrives,
     .fini = hx_cleanup, .timeout = 90)
{
    struct hx_daemon d;
    struct hx_expect ex;
    struct hx_stream s;
    struct hx_resp r;
    struct lines got;
    char *good = example_line("examples/quarter-car.json");
    char *unknown = with_vehicle_id(good, UNKNOWN_ID), *known, *faster;
    char *first;
    double deadline;
    int fd;

    hx_expect_compute(good, &ex);
    known = with_vehicle_id(good, ex.vehicle_id);
    faster = with_member(known, "speed", json_real(30));
    hx_start(&d, NULL);
    fd = hx_connect(d.port);
    cr_assert_geq(fd, 0);
    hx_send_str(fd, RAW_HEAD("/coefficients", "HTTP/1.1",
                             "Transfer-Encoding: chunked\r\n"));
    first = malloc(strlen(good) + 2);
    cr_assert_not_null(first);
    sprintf(first, "%s\n", good);
    send_chunk(fd, first);
    /* The rest of the body is not sent before the first answer is in. */
    hx_stream_init(&s, fd);
    deadline = hx_now() + HX_HTTP_TIMEOUT_S;
    while (!answer_in(&s, 1) && s.end == HX_END_TIMEOUT && hx_now() < deadline)
        (void)hx_stream_read(&s, (size_t)1 << 20, 0.2);
    cr_assert(answer_in(&s, 1),
              "no answer to line 1 while the batch is open (%s, %zu bytes: "
              "%.300s)",
              hx_end_name(s.end), s.len, s.buf);
    cr_assert_eq(s.status, 200);
    cr_assert(s.chunked, "an HTTP/1.1 batch is answered chunked");
    cr_assert(!s.complete);
    send_chunk(fd, "\n");
    send_chunk(fd, unknown);
    send_chunk(fd, "\n");
    send_chunk(fd, known);
    send_chunk(fd, "\n{\"speed\":20}\n");
    send_chunk(fd, faster); /* the last line without its newline */
    hx_send_str(fd, "0\r\n\r\n");
    read_whole(&s);
    cr_assert(hx_stream_response(&s, &r), "incomplete: %s, %zu bytes",
              hx_end_name(s.end), s.len);
    hx_contract_log("POST", "/coefficients", &r);
    assert_ndjson(&r, &got);
    cr_assert_str_eq(hx_header(&r, "connection"), "close");
    cr_assert_eq(assert_singles(&d, "/coefficients",
                                HX_FLAGS(good, "", unknown, known,
                                         "{\"speed\":20}", faster),
                                &got),
                 3);
    lines_free_all(&got);
    hx_resp_free(&r);
    hx_stream_free(&s);
    close(fd);
    hx_expect_free(&ex);
    free(good), free(unknown), free(known), free(faster), free(first);
    hx_stop(&d, 10.0);
}

/* ---- a large batch in bounded memory ------------------------------------- */

/* The peak resident set (VmHWM) of pid in KiB, or -1. */
static long peak_rss_kib(pid_t pid)
{
    char path[64], line[256];
    long kib = -1;
    FILE *f;

    snprintf(path, sizeof(path), "/proc/%d/status", (int)pid);
    f = fopen(path, "r");
    if (f == NULL)
        return -1;
    while (fgets(line, sizeof(line), f) != NULL)
        if (sscanf(line, "VmHWM: %ld kB", &kib) == 1)
            break;
    fclose(f);
    return kib;
}

/* The body: `lines` copies of one line, generated as curl reads it. */
struct gen {
    const char *line; /* with its newline */
    size_t len, lines, off, total;
};

static size_t gen_read(char *out, size_t size, size_t n, void *ud)
{
    struct gen *g = ud;
    size_t room = size * n, done = 0;

    while (done < room && g->off < g->total) {
        size_t at = g->off % g->len, k = g->len - at;

        if (k > room - done)
            k = room - done;
        memcpy(out + done, g->line + at, k);
        done += k;
        g->off += k;
    }
    return done;
}

/* The answer, counted as it arrives and never kept: each line must start
 * with "line":N for the next N and be a result; the first is kept. */
struct count {
    size_t lines, bad;
    char pre[48];
    size_t plen;
    char *first;
    size_t flen, fcap;
    char why[256];
};

static void count_line_end(struct count *c)
{
    char want[48];
    size_t n = (size_t)snprintf(
        want, sizeof(want), "{\"line\":%zu,\"vehicle_id\":\"", c->lines + 1);

    if ((c->plen < n || memcmp(c->pre, want, n) != 0) && c->bad++ == 0)
        snprintf(c->why, sizeof(c->why), "answer %zu starts %.*s, not %s",
                 c->lines + 1, (int)c->plen, c->pre, want);
    c->lines++;
    c->plen = 0;
}

static size_t count_write(char *p, size_t size, size_t n, void *ud)
{
    struct count *c = ud;
    size_t len = size * n, left = len;

    while (left > 0) {
        char *nl = memchr(p, '\n', left);
        size_t k = nl != NULL ? (size_t)(nl - p) : left;
        size_t take =
            sizeof(c->pre) - c->plen < k ? sizeof(c->pre) - c->plen : k;

        memcpy(c->pre + c->plen, p, take);
        c->plen += take;
        if (c->lines == 0 && c->flen + k < c->fcap) {
            memcpy(c->first + c->flen, p, k);
            c->flen += k;
            c->first[c->flen] = '\0';
        }
        if (nl == NULL)
            break;
        count_line_end(c);
        p += k + 1;
        left -= k + 1;
    }
    return len;
}

/* POSTs `lines` copies of line (with its newline) as one batch through
 * curl, counting the answer; returns the HTTP status. */
static long counted_batch(unsigned port, const char *line, size_t lines,
                          struct count *c)
{
    struct gen g = {line, strlen(line), lines, 0, strlen(line) * lines};
    struct curl_slist *hdrs = NULL;
    char url[64];
    long status = 0;
    CURL *curl = curl_easy_init();
    CURLcode rc;

    cr_assert_not_null(curl);
    snprintf(url, sizeof(url), "http://127.0.0.1:%u/coefficients", port);
    hdrs = curl_slist_append(hdrs, NDJSON_CT);
    hdrs = curl_slist_append(hdrs, "Expect:");
    curl_easy_setopt(curl, CURLOPT_URL, url);
    curl_easy_setopt(curl, CURLOPT_PROXY, "");
    curl_easy_setopt(curl, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(curl, CURLOPT_HTTPHEADER, hdrs);
    curl_easy_setopt(curl, CURLOPT_POST, 1L);
    curl_easy_setopt(curl, CURLOPT_POSTFIELDSIZE_LARGE, (curl_off_t)g.total);
    curl_easy_setopt(curl, CURLOPT_READFUNCTION, gen_read);
    curl_easy_setopt(curl, CURLOPT_READDATA, &g);
    curl_easy_setopt(curl, CURLOPT_WRITEFUNCTION, count_write);
    curl_easy_setopt(curl, CURLOPT_WRITEDATA, c);
    curl_easy_setopt(curl, CURLOPT_TIMEOUT_MS, (long)(600e3 * hx_slow()));
    rc = curl_easy_perform(curl);
    cr_assert_eq(rc, CURLE_OK, "the batch of %zu lines: %s", lines,
                 curl_easy_strerror(rc));
    curl_easy_getinfo(curl, CURLINFO_RESPONSE_CODE, &status);
    curl_slist_free_all(hdrs);
    curl_easy_cleanup(curl);
    return status;
}

Test(ndjson_http, a_large_batch_answers_every_line_in_bounded_memory,
     .fini = hx_cleanup, .timeout = 900)
{
    enum { LINES = 100000 };
    struct hx_daemon d;
    struct hx_resp single;
    struct count warm = {0}, c = {0};
    size_t len;
    char *text = hx_read_file("examples/quarter-car.json", &len);
    char *body_doc = hx_dump_free(hx_parse(text)), *line, *cached, *want;
    char *have, *doc;
    const char *id, *asan = getenv("ASAN_OPTIONS");
    char asan_options[512];
    long before, after;

    /* Under the sanitizer build, ASan keeps freed memory in a quarantine
     * (256 MB by default) that a batch of 100 000 lines fills however
     * little the daemon holds at once: a smaller one for this daemon
     * alone, the sanitizer's other options kept (the Makefile exports
     * none of ASan's own).  The bound below is the same for every
     * build. */
    snprintf(asan_options, sizeof(asan_options), "%s%squarantine_size_mb=16",
             asan != NULL ? asan : "", asan != NULL && *asan ? ":" : "");
    cr_assert_eq(setenv("ASAN_OPTIONS", asan_options, 1), 0);
    hx_start(&d, NULL);
    /* The vehicle is cached by a first request. */
    hx_post_json(&d, "/coefficients", body_doc, &single);
    cr_assert_eq(single.status, 200);
    id = json_string_value(hx_member(&single, "vehicle_id"));
    cached = with_vehicle_id(body_doc, id);
    line = malloc(strlen(cached) + 2);
    cr_assert_not_null(line);
    sprintf(line, "%s\n", cached);
    /* A small batch first: the daemon's threads and buffers of batches
     * exist before the peak is read. */
    warm.fcap = 1 << 16;
    warm.first = calloc(1, warm.fcap);
    cr_assert_eq(counted_batch(d.port, line, 100, &warm), 200);
    cr_assert_eq(warm.lines, 100);
    cr_assert_eq(warm.bad, 0, "%s", warm.why);
    before = peak_rss_kib(d.pid);
    cr_assert_gt(before, 0);

    c.fcap = 1 << 16;
    c.first = calloc(1, c.fcap);
    cr_assert_not_null(c.first);
    cr_assert_eq(counted_batch(d.port, line, LINES, &c), 200);
    after = peak_rss_kib(d.pid);
    cr_log_info("peak RSS %ld KiB before, %ld KiB after %d lines", before,
                after, (int)LINES);
    cr_assert_eq(c.lines, LINES, "%zu answer lines for %d", c.lines,
                 (int)LINES);
    cr_assert_eq(c.bad, 0, "%zu answers out of order or problems: %s", c.bad,
                 c.why);
    /* Every answer is a result of the right line; the first is compared
     * whole with the single request's. */
    doc = unline(c.first, 1);
    have = uncache(doc);
    want = uncache(single.body);
    cr_assert_str_eq(have, want);
    free(doc);
    cr_assert_lt(after - before, 64 * 1024,
                 "a batch of %d lines grew the peak RSS by %ld KiB", (int)LINES,
                 after - before);
    free(have), free(want), free(c.first), free(warm.first);
    free(line), free(cached), free(body_doc), free(text);
    hx_resp_free(&single);
    hx_stop(&d, 30.0);
}

/*
 * A batch sent whole and at once, faster than its lines are computed: the
 * inbox grows past its first buffer while the first line (a 200-DOF chain,
 * slow to decompose) holds the others back, and then the two buffers
 * trade places many times, some full and some nearly empty (their
 * capacities must follow them).  Three batches in a row, each answered
 * line for line in order.
 */
Test(ndjson_http, batches_sent_faster_than_computed_are_answered_whole,
     .fini = hx_cleanup, .timeout = 300)
{
    enum { LINES = 100000 };
    struct hx_daemon d;
    struct hx_resp single;
    char *line = example_line("examples/quarter-car.json"), *cached, *body;
    const char *id;
    size_t ll;
    char *costly = hx_costly_cpu_request(200, 2);
    char *cosine = with_member(costly, "irregularity",
                               json_pack("{s:s,s:f,s:f}", "shape", "cosine",
                                         "depth", 0.01, "width", 1.2));

    hx_start(&d, NULL);
    hx_post_json(&d, "/coefficients", line, &single);
    cr_assert_eq(single.status, 200);
    id = json_string_value(hx_member(&single, "vehicle_id"));
    cached = with_vehicle_id(line, id);
    ll = strlen(cached);
    body = malloc(LINES * (ll + 1) + 1);
    cr_assert_not_null(body);
    for (size_t i = 0; i < LINES; i++) {
        memcpy(body + i * (ll + 1), cached, ll);
        body[i * (ll + 1) + ll] = '\n';
    }
    for (int round = 0; round < 3; round++) {
        /* Each round's first line: the chain at another speed, so that
         * it is decomposed (the first round) or computed anew. */
        char *chain = with_member(cosine, "speed", json_real(20 + round));
        size_t cl = strlen(chain), skip = 0;

        /* It takes the place of the first lines (as many as it needs). */
        while (skip * (ll + 1) < cl + 1)
            skip++;
        memcpy(body, chain, cl);
        memset(body + cl, ' ', skip * (ll + 1) - cl - 1);
        body[skip * (ll + 1) - 1] = '\n';
        static const char *const H[] = {NDJSON_CT, NULL};
        struct hx_req rq = {.method = "POST",
                            .path = "/coefficients",
                            .headers = H,
                            .body = body,
                            .len = LINES * (ll + 1)};
        struct hx_resp r;
        size_t n = 0, at = 0;

        free(chain);
        cr_assert(hx_http_unlogged(NULL, d.port, NULL, &rq, &r), "%s", r.error);
        cr_assert_eq(r.status, 200, "round %d: %ld", round, r.status);
        /* Each answer is its line's result, in order, and ends with
         * "\n". */
        while (at < r.len) {
            const char *nl = memchr(r.body + at, '\n', r.len - at);
            char want[48];

            cr_assert_not_null(nl, "round %d: answer %zu has no newline", round,
                               n + 1);
            snprintf(want, sizeof(want), "{\"line\":%zu,\"vehicle_id\"", n + 1);
            cr_assert(strncmp(r.body + at, want, strlen(want)) == 0,
                      "round %d, answer %zu: %.80s", round, n + 1, r.body + at);
            n++;
            at = (size_t)(nl - r.body) + 1;
        }
        cr_assert_eq(n, LINES - skip + 1, "round %d: %zu answer lines", round,
                     n);
        hx_resp_free(&r);
    }
    free(body), free(cached), free(line), free(costly), free(cosine);
    hx_resp_free(&single);
    hx_stop(&d, 30.0);
}

/* ---- a client that stops reading ---------------------------------------- */

/* A single request and a batch of two lines are answered. */
static void assert_others_served(const struct hx_daemon *d, const char *good)
{
    struct hx_resp r;
    struct lines got;
    char *body = malloc(2 * strlen(good) + 3);

    cr_assert_not_null(body);
    sprintf(body, "%s\n%s\n", good, good);
    hx_post_json(d, "/coefficients", good, &r);
    cr_assert_eq(r.status, 200, "%s", r.body);
    hx_resp_free(&r);
    post_batch(d, "/coefficients", body, strlen(body), NULL, &r);
    assert_ndjson(&r, &got);
    cr_assert_eq(got.n, 2);
    lines_free_all(&got);
    hx_resp_free(&r);
    free(body);
}

Test(ndjson_http, a_client_that_stops_reading_is_cut_off, .fini = hx_cleanup,
     .timeout = 120)
{
    enum { LINES = 20 };
    struct hx_daemon d;
    char *good = example_line("examples/quarter-car.json");
    json_t *curves = json_pack("{s:{s:f,s:f,s:i}}", "speed", "min", 5.0, "max",
                               40.0, "points", 20000);
    /* About 1.8 MB of answer a line: 36 MB in all, far more than the
     * sockets' buffers hold. */
    char *big = with_member(good, "curves", curves), *body, head[256];
    size_t blen = (strlen(big) + 1) * LINES, len;
    enum hx_end end;
    char *rest;
    int fd;

    hx_start(&d, HX_FLAGS("--timeout", "2"));
    body = malloc(blen + 1);
    cr_assert_not_null(body);
    body[0] = '\0';
    for (int i = 0; i < LINES; i++) {
        strcat(body, big);
        strcat(body, "\n");
    }
    snprintf(head, sizeof(head),
             RAW_HEAD("/coefficients", "HTTP/1.1", "Content-Length: %zu\r\n"),
             blen);
    fd = hx_connect_rcvbuf(d.port, NULL, 4096);
    cr_assert_geq(fd, 0);
    hx_send_str(fd, head);
    hx_send(fd, body, blen); /* a few kB: within the inbox */
    /* Never read: meanwhile, others are served. */
    assert_others_served(&d, good);
    cr_assert(hx_log_wait(&d, "cut an NDJSON answer", 30.0 * hx_slow()),
              "the daemon never cut the answer of the stalled client");
    rest = hx_raw_read_end(fd, HX_HTTP_TIMEOUT_S, 0, &len, &end);
    cr_assert(end == HX_END_EOF || end == HX_END_RESET,
              "the stalled client's connection is still open (%s) after "
              "%zu bytes",
              hx_end_name(end), len);
    cr_assert_lt(len, blen * 1000, "it got its whole answer: %zu bytes", len);
    free(rest);
    close(fd);
    assert_others_served(&d, good);
    free(good), free(big), free(body);
    hx_stop(&d, 10.0);
}

/* The largest buffer TCP gives a socket of the given sysctl
 * (/proc/sys/net/ipv4/tcp_rmem or tcp_wmem, its third field), or dflt. */
static size_t tcp_buffer_max(const char *path, size_t dflt)
{
    unsigned long lo, mid, hi;
    FILE *f = fopen(path, "r");
    bool ok;

    if (f == NULL)
        return dflt;
    ok = fscanf(f, "%lu %lu %lu", &lo, &mid, &hi) == 3;
    fclose(f);
    return ok ? (size_t)hi : dflt;
}

/*
 * A client that sends a large batch as fast as it can and never reads: the
 * daemon stops reading the body once its inbox is full and the answers
 * cannot leave, so the client's sends stall far short of the body (the
 * kernels' socket buffers and the inbox are all that it fills), and after
 * --timeout without progress the daemon cuts it off.
 */
Test(ndjson_http, a_client_that_never_reads_is_not_read_past_a_bound,
     .fini = hx_cleanup, .timeout = 120)
{
    struct hx_daemon d;
    struct hx_expect ex;
    char *good = example_line("examples/quarter-car.json"), *known, *line;
    char head[256], piece[65536];
    size_t ll, total, bound, sent = 0, fill = 0;
    double idle_since, limit = 10.0 * hx_slow();
    bool failed = false;
    int fd;

    hx_expect_compute(good, &ex);
    known = with_vehicle_id(good, ex.vehicle_id);
    line = malloc(strlen(known) + 2);
    cr_assert_not_null(line);
    sprintf(line, "%s\n", known);
    ll = strlen(line);
    /* What may be taken of the body that the daemon does not hold: the
     * daemon's receive buffer and the client's send buffer, both at their
     * kernel maximum, and a few MiB for the inbox (256 KiB), its
     * libmicrohttpd read buffer and the lines answered while the answers
     * still fitted the daemon's send buffer (the client's receive buffer
     * is 4 KiB).  The body is three times that, and at least 150 MB. */
    bound = tcp_buffer_max("/proc/sys/net/ipv4/tcp_rmem", 32u << 20) +
            tcp_buffer_max("/proc/sys/net/ipv4/tcp_wmem", 4u << 20) +
            (8u << 20);
    total = ll * ((3 * bound > 150000000 ? 3 * bound : 150000000) / ll);
    hx_start(&d, HX_FLAGS("--timeout", "2"));
    assert_others_served(&d, good); /* the vehicle is cached */
    fd = hx_connect_rcvbuf(d.port, NULL, 4096);
    cr_assert_geq(fd, 0);
    snprintf(head, sizeof(head),
             RAW_HEAD("/coefficients", "HTTP/1.1", "Content-Length: %zu\r\n"),
             total);
    hx_send_str(fd, head);
    while (fill + ll <= sizeof(piece)) {
        memcpy(piece + fill, line, ll);
        fill += ll;
    }
    /* Send whole lines without waiting, until the daemon takes nothing
     * for `limit` seconds or closes the connection. */
    idle_since = hx_now();
    while (sent < total && hx_now() - idle_since < limit) {
        struct pollfd p = {.fd = fd, .events = POLLOUT};
        ssize_t w;

        if (poll(&p, 1, 100) <= 0)
            continue;
        w = send(fd, piece, fill < total - sent ? fill : total - sent,
                 MSG_NOSIGNAL | MSG_DONTWAIT);
        if (w < 0 && (errno == EAGAIN || errno == EINTR))
            continue;
        if (w <= 0) {
            failed = true; /* cut off: EPIPE or ECONNRESET */
            break;
        }
        sent += (size_t)w;
        idle_since = hx_now();
    }
    cr_log_info("sent %zu of %zu bytes of body before the daemon stopped "
                "taking them",
                sent, total);
    cr_assert_lt(sent, bound,
                 "the daemon took %zu of %zu bytes of a batch whose answers "
                 "nobody read (at most %zu expected)",
                 sent, total, bound);
    cr_assert(hx_log_wait(&d, "cut an NDJSON answer", 30.0 * hx_slow()),
              "the daemon never cut the answer of the client that never "
              "reads");
    if (!failed) {
        size_t len;
        enum hx_end end;
        char *rest = hx_raw_read_end(fd, HX_HTTP_TIMEOUT_S, 0, &len, &end);

        cr_assert(end == HX_END_EOF || end == HX_END_RESET,
                  "the connection is still open (%s)", hx_end_name(end));
        free(rest);
    }
    close(fd);
    assert_others_served(&d, good);
    hx_expect_free(&ex);
    free(good), free(known), free(line);
    hx_stop(&d, 10.0);
}

/* SIGTERM while a batch waits for the rest of its body: its answer is cut
 * (no final chunk) and the daemon exits 0 without waiting for the client. */
Test(ndjson_http, sigterm_cuts_a_running_batch_and_the_daemon_exits,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_stream s;
    char *good = example_line("examples/quarter-car.json"), *first;
    double deadline;
    int fd;

    hx_start(&d, HX_FLAGS("--drain-seconds", "1"));
    fd = hx_connect(d.port);
    cr_assert_geq(fd, 0);
    hx_send_str(fd, RAW_HEAD("/coefficients", "HTTP/1.1",
                             "Transfer-Encoding: chunked\r\n"));
    first = malloc(strlen(good) + 2);
    cr_assert_not_null(first);
    sprintf(first, "%s\n", good);
    send_chunk(fd, first);
    hx_stream_init(&s, fd);
    deadline = hx_now() + HX_HTTP_TIMEOUT_S;
    while (!answer_in(&s, 1) && s.end == HX_END_TIMEOUT && hx_now() < deadline)
        (void)hx_stream_read(&s, (size_t)1 << 20, 0.2);
    cr_assert(answer_in(&s, 1), "the batch does not run");
    hx_signal(&d, SIGTERM);
    cr_assert(hx_wait_exit(&d, 15.0 * hx_slow()),
              "the daemon does not exit while a batch runs");
    cr_assert_eq(d.exit_status, 0);
    read_whole(&s);
    cr_assert(!s.complete, "a cut batch ended with its final chunk");
    cr_assert(s.end == HX_END_EOF || s.end == HX_END_RESET, "%s",
              hx_end_name(s.end));
    hx_stream_free(&s);
    close(fd);
    free(good), free(first);
}

/* ---- limits -------------------------------------------------------------- */

Test(ndjson_http, max_batch_lines_ends_the_batch_with_a_413_line,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct lines got;
    char *good = example_line("examples/quarter-car.json"), *body;
    size_t len;
    json_t *pb;

    hx_start(&d, HX_FLAGS("--max-batch-lines", "3"));
    body = join_lines(HX_FLAGS(good, good, good, good, good), &len);
    post_batch(&d, "/coefficients", body, len, NULL, &r);
    hx_contract_log("POST", "/coefficients", &r);
    assert_ndjson(&r, &got);
    cr_assert_eq(got.n, 4, "3 answers and the 413 line, nothing after: %zu",
                 got.n);
    for (size_t i = 0; i < 3; i++) {
        char *doc = unline(got.v[i], i + 1);

        free(doc);
    }
    pb = assert_problem_line(got.v[3], 4, 413, "body-too-large");
    cr_assert(strstr(json_string_value(json_object_get(pb, "detail")),
                     "--max-batch-lines") != NULL,
              "%s", got.v[3]);
    json_decref(pb);
    lines_free_all(&got);
    hx_resp_free(&r);
    free(good), free(body);
    hx_stop(&d, 10.0);
}

Test(ndjson_http,
     a_line_past_max_body_bytes_is_a_413_line_and_the_batch_goes_on,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct lines got;
    char *good = example_line("examples/quarter-car.json"), *body, *pad, *lng;
    size_t len;
    json_t *pb;

    hx_start(&d, HX_FLAGS("--max-body-bytes", "1024"));
    pad = malloc(3001);
    cr_assert_not_null(pad);
    memset(pad, 'x', 3000);
    pad[3000] = '\0';
    lng = with_member(good, "pad", json_string(pad));
    body = join_lines(HX_FLAGS(good, lng, "", good), &len);
    post_batch(&d, "/coefficients", body, len, NULL, &r);
    hx_contract_log("POST", "/coefficients", &r);
    assert_ndjson(&r, &got);
    cr_assert_eq(got.n, 3, "%zu answers: %.400s", got.n, r.body);
    free(unline(got.v[0], 1));
    pb = assert_problem_line(got.v[1], 2, 413, "body-too-large");
    cr_assert(strstr(json_string_value(json_object_get(pb, "detail")),
                     "--max-body-bytes") != NULL,
              "%s", got.v[1]);
    json_decref(pb);
    free(unline(got.v[2], 4));
    cr_assert(strstr(got.v[2], "\"harmonics\":") != NULL, "%.200s", got.v[2]);
    lines_free_all(&got);
    hx_resp_free(&r);
    free(good), free(body), free(pad), free(lng);
    hx_stop(&d, 10.0);
}

Test(ndjson_http, an_accept_without_ndjson_is_406, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    char *good = example_line("examples/quarter-car.json"), *body;
    size_t len;
    static const char *const PATHS[] = {"/coefficients", "/simulate",
                                        "/bridges", "/studies"};

    hx_start(&d, NULL);
    body = join_lines(HX_FLAGS(good, good), &len);
    for (size_t i = 0; i < 4; i++) {
        post_batch(&d, PATHS[i], body, len,
                   HX_FLAGS(NDJSON_CT, "Accept: application/json"), &r);
        hx_assert_problem(&r, 406, "not-acceptable");
        cr_assert_not_null(hx_header(&r, "vary"), "a 406 varies by Accept");
        cr_assert_not_null(strstr(hx_header(&r, "vary"), "Accept"));
        hx_resp_free(&r);
    }
    /* application/x-ndjson;q=0 refuses it too; a wildcard takes it. */
    post_batch(&d, "/coefficients", body, len,
               HX_FLAGS(NDJSON_CT, "Accept: application/x-ndjson;q=0, "
                                   "application/json"),
               &r);
    hx_assert_problem(&r, 406, "not-acceptable");
    hx_resp_free(&r);
    post_batch(&d, "/coefficients", body, len,
               HX_FLAGS(NDJSON_CT, "Accept: application/*"), &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    free(good), free(body);
    hx_stop(&d, 10.0);
}

Test(ndjson_http, past_max_batches_a_batch_is_503_with_retry_after,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct hx_stream s;
    struct lines got;
    char *good = example_line("examples/quarter-car.json"), *first, *body;
    char why[256];
    double deadline;
    size_t len;
    int fd;

    hx_start(&d, HX_FLAGS("--max-batches", "1"));
    /* One batch held open: its body half sent. */
    fd = hx_connect(d.port);
    cr_assert_geq(fd, 0);
    hx_send_str(fd, RAW_HEAD("/coefficients", "HTTP/1.1",
                             "Transfer-Encoding: chunked\r\n"));
    first = malloc(strlen(good) + 2);
    cr_assert_not_null(first);
    sprintf(first, "%s\n", good);
    send_chunk(fd, first);
    hx_stream_init(&s, fd);
    deadline = hx_now() + HX_HTTP_TIMEOUT_S;
    while (!answer_in(&s, 1) && s.end == HX_END_TIMEOUT && hx_now() < deadline)
        (void)hx_stream_read(&s, (size_t)1 << 20, 0.2);
    cr_assert(answer_in(&s, 1), "the first batch does not run");

    body = join_lines(HX_FLAGS(good), &len);
    post_batch(&d, "/simulate", body, len, NULL, &r);
    cr_assert(hx_is_overloaded(&r, "--max-batches", why, sizeof(why)), "%s",
              why);
    hx_resp_free(&r);
    post_batch(&d, "/coefficients", body, len, NULL, &r);
    cr_assert(hx_is_overloaded(&r, "--max-batches", why, sizeof(why)), "%s",
              why);
    hx_resp_free(&r);
    /* A single request is no batch. */
    hx_post_json(&d, "/coefficients", good, &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);

    send_chunk(fd, first);
    hx_send_str(fd, "0\r\n\r\n");
    read_whole(&s);
    cr_assert(hx_stream_response(&s, &r));
    hx_contract_log("POST", "/coefficients", &r);
    assert_ndjson(&r, &got);
    cr_assert_eq(got.n, 2);
    lines_free_all(&got);
    hx_resp_free(&r);
    hx_stream_free(&s);
    close(fd);
    /* Once it is over, a batch runs again. */
    deadline = hx_now() + HX_HTTP_TIMEOUT_S;
    while (hx_scrape(&d, "potholed_batches") != 0 && hx_now() < deadline)
        hx_sleep_ms(50);
    post_batch(&d, "/coefficients", body, len, NULL, &r);
    assert_ndjson(&r, &got);
    cr_assert_eq(got.n, 1);
    lines_free_all(&got);
    hx_resp_free(&r);
    free(good), free(first), free(body);
    hx_stop(&d, 10.0);
}

Test(ndjson_http, an_empty_batch_is_200_with_no_lines, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct hx_req chunked = {.method = "POST",
                             .path = "/bridges",
                             .headers = HX_FLAGS(NDJSON_CT),
                             .body = "",
                             .len = 0,
                             .chunked = true};

    hx_start(&d, NULL);
    post_batch(&d, "/coefficients", "", 0, NULL, &r);
    cr_assert_eq(r.status, 200, "%s", r.body);
    cr_assert_str_eq(r.content_type, NDJSON);
    cr_assert_eq(r.len, 0, "%s", r.body);
    hx_resp_free(&r);
    /* Blank lines only: nothing to answer either. */
    post_batch(&d, "/studies", "\n\r\n  \n", 6, NULL, &r);
    cr_assert_eq(r.status, 200, "%s", r.body);
    cr_assert_eq(r.len, 0, "%s", r.body);
    hx_resp_free(&r);
    hx_do(&d, &chunked, &r);
    cr_assert_eq(r.status, 200, "%s", r.body);
    cr_assert_eq(r.len, 0, "%s", r.body);
    hx_resp_free(&r);
    hx_stop(&d, 10.0);
}

Test(ndjson_http, an_http_1_0_batch_is_answered_unchunked_and_closed,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct lines got;
    char *good = example_line("examples/quarter-car.json"), *body, *raw;
    char head[256];
    size_t len, rlen;
    bool closed;
    int fd;

    hx_start(&d, NULL);
    body = join_lines(HX_FLAGS(good, "{}", good), &len);
    snprintf(head, sizeof(head),
             RAW_HEAD("/coefficients", "HTTP/1.0", "Content-Length: %zu\r\n"),
             len);
    fd = hx_connect(d.port);
    cr_assert_geq(fd, 0);
    hx_send_str(fd, head);
    hx_send(fd, body, len);
    raw = hx_raw_read(fd, HX_HTTP_TIMEOUT_S, 0, &rlen, &closed);
    cr_assert(closed, "the connection stays open after an HTTP/1.0 batch");
    cr_assert(strncmp(raw, "HTTP/1.0 200 ", 13) == 0, "%.200s", raw);
    cr_assert_gt(hx_parse_response(raw, rlen, true, &r), 0);
    cr_assert_null(hx_header(&r, "transfer-encoding"));
    cr_assert_null(hx_header(&r, "content-length"));
    cr_assert_str_eq(hx_header(&r, "connection"), "close");
    hx_contract_log("POST", "/coefficients", &r);
    assert_ndjson(&r, &got);
    cr_assert_eq(
        assert_singles(&d, "/coefficients", HX_FLAGS(good, "{}", good), &got),
        2);
    lines_free_all(&got);
    hx_resp_free(&r);
    close(fd);
    free(good), free(body), free(raw);
    hx_stop(&d, 10.0);
}

Test(ndjson_http, a_batch_without_the_token_is_401, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct lines got;
    char *good = example_line("examples/quarter-car.json"), *body;
    size_t len;

    hx_start(&d, HX_FLAGS("--auth-token-file",
                          hx_token_file("batch-token-0123456789abcdef")));
    body = join_lines(HX_FLAGS(good), &len);
    post_batch(&d, "/coefficients", body, len, NULL, &r);
    hx_assert_problem(&r, 401, "unauthorized");
    hx_resp_free(&r);
    post_batch(&d, "/bridges", body, len,
               HX_FLAGS(NDJSON_CT, "Authorization: Bearer wrong"), &r);
    hx_assert_problem(&r, 401, "unauthorized");
    hx_resp_free(&r);
    post_batch(&d, "/coefficients", body, len,
               HX_FLAGS(NDJSON_CT,
                        "Authorization: Bearer batch-token-0123456789abcdef"),
               &r);
    assert_ndjson(&r, &got);
    cr_assert_eq(got.n, 1);
    free(unline(got.v[0], 1));
    lines_free_all(&got);
    hx_resp_free(&r);
    free(good), free(body);
    hx_stop(&d, 10.0);
}

Test(ndjson_http, metrics_and_the_access_log_count_a_batch, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r, m;
    struct lines got;
    struct hx_expect ex;
    char *good = example_line("examples/quarter-car.json"), *body, *known;
    size_t len;
    double deadline;
    json_t *line;

    hx_expect_compute(good, &ex);
    known = with_vehicle_id(good, ex.vehicle_id);
    hx_start(&d, NULL);
    /* 3 results, 3 problems, a blank line. */
    body = join_lines(
        HX_FLAGS(good, "{\"speed\":", "", known, "{}", known, "[]"), &len);
    post_batch(&d, "/coefficients", body, len, NULL, &r);
    assert_ndjson(&r, &got);
    cr_assert_eq(got.n, 6);
    lines_free_all(&got);
    hx_resp_free(&r);
    /* The counts are written as the batch ends, which may be a moment
     * after its last byte left. */
    deadline = hx_now() + HX_HTTP_TIMEOUT_S;
    for (;;) {
        hx_get(&d, "/metrics", &m);
        cr_assert_eq(m.status, 200);
        if ((hx_metric(m.body, "potholed_batches") == 0 &&
             hx_metric(m.body, "potholed_batch_lines_total{route=\"/"
                               "coefficients\",outcome=\"problem\"}") == 3) ||
            hx_now() > deadline)
            break;
        hx_resp_free(&m);
        hx_sleep_ms(50);
    }
    cr_assert_eq(hx_metric(m.body, "potholed_batches"), 0);
    cr_assert_eq(
        hx_metric(m.body, "potholed_batches_total{route=\"/coefficients\"}"),
        1);
    cr_assert_eq(hx_metric(m.body, "potholed_batch_lines_total{route=\"/"
                                   "coefficients\",outcome=\"result\"}"),
                 3);
    cr_assert_eq(hx_metric(m.body, "potholed_batch_lines_total{route=\"/"
                                   "coefficients\",outcome=\"problem\"}"),
                 3);
    cr_assert_eq(
        hx_metric(m.body, "potholed_batches_total{route=\"/simulate\"}"), 0);
    cr_assert_eq(hx_metric_sum(m.body, "potholed_batch_lines_total",
                               "route=\"/studies\""),
                 0);
    hx_resp_free(&m);
    /* One access-log line for the batch, with its status. */
    line = hx_access_log(&d, "POST", "/coefficients", 200, 0, 5.0);
    cr_assert_not_null(line, "no access-log line for the batch");
    cr_assert_gt(json_integer_value(json_object_get(line, "bytes")), 0);
    json_decref(line);
    line = hx_access_log(&d, "POST", "/coefficients", 200, 1, 1.0);
    cr_assert_null(line, "a second access-log line for one batch");
    hx_expect_free(&ex);
    free(good), free(body), free(known);
    hx_stop(&d, 10.0);
}

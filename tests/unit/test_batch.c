/*
 * test_batch: NDJSON batches in process (pipeline/batch.h).  The line
 * splitter against the lines an input holds, fed whole, a byte at a time
 * and cut at every byte position (and every pair of positions): CRLF, blank
 * lines, a last line without its newline, too-long lines reported once and
 * skipped with the buffer never past max_line, and a feed stopped by its
 * callback and fed again.  Then batch_answer against pipeline_run and
 * codec_encode_problem: the same bytes with "line": N first, for results,
 * problems, a too-long line and the stream form; and a private cache
 * (cache_private), whose answers are those without a cache while it
 * serves the decompositions.
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "pipeline/batch.h"
#include "json/codec.h"

/* ---- the splitter ------------------------------------------------------- */

#define MAX_GOT 64

/* What the callback saw, line by line. */
struct got {
    size_t n;
    size_t lineno[MAX_GOT];
    char text[MAX_GOT][128]; /* "<too long N>" for a too-long line */
    size_t stop_at;          /* return false for this lineno; 0: never */
    struct ph_lines *l;      /* checked: its buffer within max_line  */
    size_t max_line;
};

static bool collect(void *cls, size_t lineno, const char *text, size_t len,
                    bool too_long)
{
    struct got *g = cls;

    cr_assert_lt(g->n, MAX_GOT);
    cr_assert_leq(lines_buffer_bytes(g->l), g->max_line);
    if (g->n > 0)
        cr_assert_gt(lineno, g->lineno[g->n - 1], "lines out of order");
    g->lineno[g->n] = lineno;
    if (too_long) {
        cr_assert_null(text);
        cr_assert_gt(len, g->max_line);
        snprintf(g->text[g->n], sizeof(g->text[0]), "<too long>");
    } else {
        cr_assert_leq(len, g->max_line);
        cr_assert_lt(len, sizeof(g->text[0]));
        memcpy(g->text[g->n], text, len);
        g->text[g->n][len] = '\0';
    }
    g->n++;
    return lineno != g->stop_at;
}

/* Feeds s[from, to) until all of it is consumed (re-feeding after a stop). */
static void feed(struct got *g, const char *s, size_t from, size_t to)
{
    while (from < to) {
        size_t used = lines_feed(g->l, s + from, to - from, collect, g);

        cr_assert_neq(used, (size_t)-1);
        cr_assert_leq(used, to - from);
        cr_assert(used > 0 || to == from, "no progress");
        from += used;
        cr_assert_leq(lines_buffer_bytes(g->l), g->max_line);
    }
}

struct expect {
    size_t lineno;
    const char *text;
};

static void check(const struct got *g, const struct expect *e, size_t n,
                  const char *how)
{
    cr_assert_eq(g->n, n, "%s: %zu lines, not %zu", how, g->n, n);
    for (size_t i = 0; i < n; i++) {
        cr_assert_eq(g->lineno[i], e[i].lineno, "%s: line %zu", how, i);
        cr_assert_str_eq(g->text[i], e[i].text, "%s: line %zu", how, i);
    }
}

/*
 * Splits s (n bytes) with max_line in every way: whole, a byte at a time,
 * at every position, at every pair of positions; each time the lines must
 * be e, the count total, and the buffer within max_line.  stop_at makes
 * the callback stop the feed there (which feed() resumes).
 */
static void split_every_way(const char *s, size_t n, size_t max_line,
                            const struct expect *e, size_t ne, size_t total,
                            size_t stop_at)
{
    char how[64];

    for (size_t a = 0; a <= n; a++) {
        for (size_t b = a; b <= n; b++) {
            struct got g = {.max_line = max_line, .stop_at = stop_at};

            g.l = lines_new(max_line);
            cr_assert_not_null(g.l);
            feed(&g, s, 0, a);
            feed(&g, s, a, b);
            feed(&g, s, b, n);
            cr_assert(lines_finish(g.l, collect, &g) ||
                      g.lineno[g.n - 1] == stop_at);
            snprintf(how, sizeof(how), "cut at %zu and %zu", a, b);
            check(&g, e, ne, how);
            cr_assert_eq(lines_count(g.l), total, "%s", how);
            lines_free(g.l);
        }
    }
    {
        struct got g = {.max_line = max_line, .stop_at = stop_at};

        g.l = lines_new(max_line);
        for (size_t i = 0; i < n; i++)
            feed(&g, s, i, i + 1);
        lines_finish(g.l, collect, &g);
        check(&g, e, ne, "a byte at a time");
        cr_assert_eq(lines_count(g.l), total);
        lines_free(g.l);
    }
}

static const char MIXED[] = "{\"a\":1}\n"
                            "\n"
                            "{\"b\":2}\r\n"
                            " \t \r\n"
                            "\r\n"
                            "x\ry\n"
                            "  {\"c\":3}  \n"
                            "\t\n"
                            "last";
static const struct expect MIXED_LINES[] = {{1, "{\"a\":1}"},
                                            {3, "{\"b\":2}"},
                                            {6, "x\ry"},
                                            {7, "  {\"c\":3}  "},
                                            {9, "last"}};

Test(batch, lines_cut_anywhere_are_the_same_lines)
{
    split_every_way(MIXED, sizeof(MIXED) - 1, 64, MIXED_LINES, 5, 9, 0);
}

/* The same input ending with a newline: no empty tenth line. */
Test(batch, a_final_newline_makes_no_line)
{
    char s[sizeof(MIXED) + 1];

    snprintf(s, sizeof(s), "%s\n", MIXED);
    split_every_way(s, strlen(s), 64, MIXED_LINES, 5, 9, 0);
}

/* A last line of blanks is counted and skipped; a last lone CR too. */
Test(batch, a_blank_last_line_is_counted_not_handed_out)
{
    static const struct expect e[] = {{1, "a"}};

    split_every_way("a\n \t", 4, 8, e, 1, 2, 0);
    split_every_way("a\n\r", 3, 8, e, 1, 2, 0);
    split_every_way("a\r\n\r\n", 5, 8, e, 1, 2, 0);
}

/*
 * max_line 10: a line of exactly 10 bytes before its CRLF fits (the CR is
 * not the line's); 11 bytes, or 10 and a CR inside, do not.  A too-long
 * line is reported once, whatever its length, the lines after it are
 * whole, and the buffer never holds more than 10 bytes.
 */
Test(batch, too_long_lines_are_reported_once_and_skipped)
{
    static const char s[] = "0123456789\r\n"
                            "0123456789a\n"
                            "ok\n"
                            "012345678\r9\n"
                            "01234567\r9\n"
                            "xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx\r\n"
                            "\n"
                            "fine\r\n"
                            "yyyyyyyyyyyyyyyyyyyyyyyyy";
    static const struct expect e[] = {
        {1, "0123456789"},  {2, "<too long>"}, {3, "ok"},   {4, "<too long>"},
        {5, "01234567\r9"}, {6, "<too long>"}, {8, "fine"}, {9, "<too long>"}};

    split_every_way(s, sizeof(s) - 1, 10, e, 8, 9, 0);
}

/* A line much longer than any piece: still one report, a bounded buffer. */
Test(batch, a_huge_line_fed_in_pieces_keeps_the_buffer_bounded)
{
    size_t n = 1 << 20;
    char *big = malloc(n);
    struct got g = {.max_line = 100};

    cr_assert_not_null(big);
    memset(big, 'z', n);
    big[n - 1] = '\n';
    g.l = lines_new(100);
    feed(&g, "{}\n", 0, 3);
    for (size_t at = 0; at < n; at += 4096)
        feed(&g, big, at, at + 4096 < n ? at + 4096 : n);
    feed(&g, "[]", 0, 2);
    cr_assert(lines_finish(g.l, collect, &g));
    cr_assert_eq(g.n, 3);
    cr_assert_str_eq(g.text[1], "<too long>");
    cr_assert_eq(g.lineno[2], 3);
    cr_assert_str_eq(g.text[2], "[]");
    cr_assert_leq(lines_buffer_bytes(g.l), 100);
    lines_free(g.l);
    free(big);
}

/* fn returning false stops the feed right after its line's newline; the
 * rest fed again gives the other lines, cut anywhere. */
Test(batch, a_stopped_feed_resumes_where_it_stopped)
{
    static const char s[] = "one\ntwo\r\n\nthree\nfour";
    static const struct expect e[] = {
        {1, "one"}, {2, "two"}, {4, "three"}, {5, "four"}};
    struct got g = {.max_line = 16, .stop_at = 2};
    size_t used;

    g.l = lines_new(16);
    used = lines_feed(g.l, s, sizeof(s) - 1, collect, &g);
    cr_assert_eq(used, strlen("one\ntwo\r\n"));
    cr_assert_eq(g.n, 2);
    lines_free(g.l);
    for (size_t stop = 1; stop <= 5; stop++)
        split_every_way(s, sizeof(s) - 1, 16, e, 4, 5, stop);
}

/* ---- one answer a line -------------------------------------------------- */

static struct ph_limits LIMITS;

static void init_limits(void)
{
    engine_default_limits(&LIMITS);
}

/* The example file's document on one line (its newlines are whitespace). */
static char *one_line(const char *relpath, size_t *len)
{
    char *s = fx_read(relpath, len);

    for (size_t i = 0; i < *len; i++)
        if (s[i] == '\n' || s[i] == '\r')
            s[i] = ' ';
    return s;
}

/* "{\"line\":N," + doc after its "{" + "\n". */
static char *expected_line(size_t lineno, const char *doc, size_t len)
{
    char *t = malloc(len + 64);

    cr_assert_not_null(t);
    cr_assert_eq(doc[0], '{');
    snprintf(t, len + 64, "{\"line\":%zu,%.*s\n", lineno, (int)(len - 1),
             doc + 1);
    return t;
}

/* The single document's answer: its text (new) and *olen, or NULL with
 * *pb. */
static char *single_text(const struct ph_pipeline_in *base, const char *doc,
                         size_t len, size_t *olen, struct ph_problem *pb)
{
    struct ph_pipeline_in in = *base;
    struct ph_pipeline_out out;

    in.body = doc;
    in.len = len;
    error_problem_init(pb);
    if (pipeline_run(&in, &out, pb) != PH_OK)
        return NULL;
    cr_assert_null(out.stream);
    *olen = out.len;
    return out.body;
}

/* One newline, the line's last byte: the answer is one line. */
static void assert_one_line(const char *t, size_t len)
{
    cr_assert_gt(len, 0);
    cr_assert_eq(t[len - 1], '\n');
    cr_assert_null(memchr(t, '\n', len - 1), "a newline inside the line");
}

static const char *const JOB_FILES[] = {
    "examples/quarter-car.json", "examples/simulate-half-car.json",
    "examples/bridge-half-car.json", "examples/study-air-steel.json"};
static const enum ph_job JOBS[] = {PH_JOB_COEFFICIENTS, PH_JOB_SIMULATE,
                                   PH_JOB_BRIDGE, PH_JOB_STUDY};

Test(batch, a_result_is_the_single_answer_with_its_line_first,
     .init = init_limits)
{
    for (size_t k = 0; k < 4; k++) {
        struct ph_pipeline_in in = {.job = JOBS[k], .limits = &LIMITS};
        struct ph_batch_answer a;
        struct ph_problem pb;
        size_t len, olen;
        char *doc = one_line(JOB_FILES[k], &len);
        char *body = single_text(&in, doc, len, &olen, &pb);
        char *want;

        cr_assert_not_null(body, "%s: %s", JOB_FILES[k], pb.detail);
        want = expected_line(12, body, olen);
        cr_assert_eq(batch_answer(&in, 12, doc, len, false, 1 << 20, &a),
                     PH_OK);
        cr_assert(a.ok);
        cr_assert_eq(a.status, 200);
        cr_assert_null(a.stream);
        cr_assert_eq(a.len, strlen(want), "%s", JOB_FILES[k]);
        cr_assert_eq(memcmp(a.text, want, a.len), 0, "%s:\n%s\n%s",
                     JOB_FILES[k], a.text, want);
        cr_assert_eq(strncmp(a.text, "{\"line\":12,\"", 12), 0);
        assert_one_line(a.text, a.len);
        batch_answer_free(&a);
        cr_assert_null(a.text);
        free(want);
        free(body);
        free(doc);
    }
}

/* Refused lines: the problem document a single request gets, status and
 * all, with "line" first. */
Test(batch, a_problem_is_the_single_problem_with_its_line_first,
     .init = init_limits)
{
    static const char *const bad[] = {
        "{\"vehicle\":",
        "[1,2]",
        "{}",
        "{\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":-1,"
        "\"unsprung_mass\":4000,\"suspension_stiffness\":8e6,"
        "\"tire_stiffness\":2.4e7},\"irregularity\":{\"shape\":\"cosine\","
        "\"depth\":0.01,\"width\":1.2},\"speed\":20}",
        "{\"vehicle_id\":\"9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b8"
        "83bdf029f32987\",\"irregularity\":{\"shape\":\"cosine\",\"depth\":"
        "0.01,\"width\":1.2},\"speed\":20}",
        "{\"a\":\"\\u000a\\n\"}"};
    static const int status[] = {400, 422, 422, 422, 422, 422};
    struct ph_pipeline_in in = {.job = PH_JOB_COEFFICIENTS, .limits = &LIMITS};

    for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
        struct ph_batch_answer a;
        struct ph_problem pb;
        size_t olen, plen = 0;
        char *doc, *want;

        cr_assert_null(single_text(&in, bad[k], strlen(bad[k]), &olen, &pb));
        doc = codec_encode_problem(&pb, &plen);
        cr_assert_not_null(doc);
        want = expected_line(7, doc, plen);
        cr_assert_eq(
            batch_answer(&in, 7, bad[k], strlen(bad[k]), false, 100, &a),
            PH_OK);
        cr_assert(!a.ok);
        cr_assert_eq(a.status, status[k], "%s: %d", bad[k], a.status);
        cr_assert_eq(a.status, error_http_status(pb.code));
        cr_assert_null(a.stream);
        cr_assert_str_eq(a.text, want);
        assert_one_line(a.text, a.len);
        batch_answer_free(&a);
        free(want);
        free(doc);
    }
}

Test(batch, a_too_long_line_is_413_without_running, .init = init_limits)
{
    struct ph_pipeline_in in = {.job = PH_JOB_COEFFICIENTS, .limits = &LIMITS};
    struct ph_batch_answer a;

    cr_assert_eq(batch_answer(&in, 3, NULL, 5000, true, 4096, &a), PH_OK);
    cr_assert(!a.ok);
    cr_assert_eq(a.status, 413);
    cr_assert_str_eq(a.text,
                     "{\"line\":3,\"type\":\"/problems/body-too-large\","
                     "\"title\":\"Request body too large\",\"status\":413,"
                     "\"detail\":\"the line is longer than 4096 bytes "
                     "(--max-body-bytes)\",\"errors\":[]}\n");
    batch_answer_free(&a);
}

/* The stream form: text is the line's start alone, and the stream, read
 * as it is, gives the rest of the single answer without its "{". */
Test(batch, a_streamed_answer_is_the_single_answer_too, .init = init_limits)
{
    for (size_t k = 0; k < 2; k++) {
        struct ph_pipeline_in in = {.job = JOBS[k], .limits = &LIMITS};
        struct ph_pipeline_in sin = in;
        struct ph_batch_answer a;
        struct ph_problem pb;
        size_t len, olen, got, n = 0;
        char *doc = one_line(JOB_FILES[k], &len);
        char *body = single_text(&in, doc, len, &olen, &pb);
        char *all = malloc(olen + 64), chunk[7];

        cr_assert_not_null(body);
        cr_assert_not_null(all);
        sin.stream_above = 1; /* every answer is larger */
        cr_assert_eq(batch_answer(&sin, 42, doc, len, false, 1 << 20, &a),
                     PH_OK);
        cr_assert(a.ok);
        cr_assert_not_null(a.stream, "%s", JOB_FILES[k]);
        cr_assert_eq(a.len, strlen("{\"line\":42,"));
        cr_assert_eq(memcmp(a.text, "{\"line\":42,", a.len), 0);
        memcpy(all, a.text, a.len);
        n = a.len;
        /* In small reads, as a slow reader takes them. */
        while ((got = stream_read(a.stream, chunk, sizeof(chunk))) > 0) {
            cr_assert_leq(n + got, olen + 63);
            memcpy(all + n, chunk, got);
            n += got;
        }
        cr_assert(!stream_failed(a.stream));
        cr_assert_eq(n, a.len + olen - 1);
        cr_assert_eq(memcmp(all + a.len, body + 1, olen - 1), 0);
        cr_assert_null(memchr(all, '\n', n));
        batch_answer_free(&a);
        free(all);
        free(body);
        free(doc);
    }
}

/* A private cache: the answers are the bytes without a cache (no "cache"
 * member, vehicle_id refused the same way), and a repeated vehicle is
 * taken from it: one miss, then hits. */
Test(batch, a_private_cache_answers_as_no_cache_and_serves_repeats,
     .init = init_limits)
{
    static const char vid[] =
        "{\"vehicle_id\":\"9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b8"
        "83bdf029f32987\",\"irregularity\":{\"shape\":\"cosine\",\"depth\":"
        "0.01,\"width\":1.2},\"speed\":20}";

    for (size_t k = 0; k < 4; k++) {
        struct ph_cache *c = cache_new(16, 1 << 24);
        struct ph_pipeline_in none = {.job = JOBS[k], .limits = &LIMITS};
        struct ph_pipeline_in priv = none;
        struct ph_cache_stats st;
        struct ph_problem pb, pb2;
        size_t len, l0, l1;
        char *doc = one_line(JOB_FILES[k], &len);
        char *want = single_text(&none, doc, len, &l0, &pb);

        cr_assert_not_null(c);
        cr_assert_not_null(want);
        priv.cache = c;
        priv.cache_private = true;
        for (int round = 0; round < 3; round++) {
            struct ph_pipeline_in q = priv;
            struct ph_pipeline_out out;

            q.body = doc;
            q.len = len;
            error_problem_init(&pb);
            cr_assert_eq(pipeline_run(&q, &out, &pb), PH_OK, "%s", pb.detail);
            cr_assert_null(out.cache);
            cr_assert_eq(out.len, l0, "%s round %d", JOB_FILES[k], round);
            cr_assert_eq(memcmp(out.body, want, l0), 0);
            cr_assert_null(strstr(out.body, "\"cache\""));
            free(out.body);
        }
        cache_stats(c, &st);
        /* A study's values are one vehicle each (air and steel here). */
        cr_assert_geq(st.insertions, 1, "%s", JOB_FILES[k]);
        cr_assert_eq(st.hits, 2 * st.insertions, "%s: %llu hits, %llu in",
                     JOB_FILES[k], (unsigned long long)st.hits,
                     (unsigned long long)st.insertions);
        if (JOBS[k] != PH_JOB_STUDY) {
            char *a = single_text(&none, vid, strlen(vid), &l1, &pb);
            char *b = single_text(&priv, vid, strlen(vid), &l1, &pb2);
            size_t n1 = 0, n2 = 0;
            char *p1, *p2;

            cr_assert_null(a);
            cr_assert_null(b);
            p1 = codec_encode_problem(&pb, &n1);
            p2 = codec_encode_problem(&pb2, &n2);
            cr_assert_str_eq(p1, p2);
            cr_assert_eq(pb2.code, PH_E_INVALID);
            free(p1);
            free(p2);
        }
        free(want);
        free(doc);
        cache_free(c);
    }
}

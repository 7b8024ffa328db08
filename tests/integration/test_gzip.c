/*
 * test_gzip: content codings on the wire (docs/api.md, "Compression").
 * Request bodies in gzip are decoded (the same answer as the plain body,
 * sent whole or chunked), bounded at --max-body-bytes decoded (a bomb is
 * a 413 and the daemon goes on serving, its pending bytes back to 0), a
 * corrupt or truncated one is a 400, and every other coding a 415 with
 * Accept-Encoding.  Answers of 8 KiB or more, buffered or streamed, go out
 * in gzip to a client that accepts it, decode to exactly the identity
 * answer and say Vary: Accept-Encoding once; a small answer, an answer to
 * gzip;q=0, to HEAD, or with an ETag goes out as it is.  curl is left to
 * its defaults, so it sends no Accept-Encoding of its own and hands the
 * bytes over as they came.
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "harness.h"

/* gzip of in (new; *out_len its size), by zlib. */
static char *gzip_of(const char *in, size_t n, size_t *out_len)
{
    z_stream zs = {0};
    size_t cap;
    char *out;

    cr_assert_eq(
        deflateInit2(&zs, 9, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY),
        Z_OK);
    cap = deflateBound(&zs, n) + 64;
    out = malloc(cap);
    cr_assert_not_null(out);
    zs.next_in = (Bytef *)in;
    zs.avail_in = (uInt)n;
    zs.next_out = (Bytef *)out;
    zs.avail_out = (uInt)cap;
    cr_assert_eq(deflate(&zs, Z_FINISH), Z_STREAM_END);
    *out_len = zs.total_out;
    deflateEnd(&zs);
    return out;
}

/* The gunzipped bytes of in (new, NUL-terminated; *out_len its size);
 * fails the test when in is not whole gzip. */
static char *gunzip_of(const char *in, size_t n, size_t *out_len)
{
    z_stream zs = {0};
    size_t cap = 4 * n + 4096, len = 0;
    char *out = malloc(cap);
    int rc;

    cr_assert_eq(inflateInit2(&zs, 16 + MAX_WBITS), Z_OK);
    zs.next_in = (Bytef *)in;
    zs.avail_in = (uInt)n;
    do {
        if (len + 65536 > cap) {
            cap *= 2;
            out = realloc(out, cap);
            cr_assert_not_null(out);
        }
        zs.next_out = (Bytef *)out + len;
        zs.avail_out = (uInt)(cap - len - 1);
        rc = inflate(&zs, Z_NO_FLUSH);
        len = zs.total_out;
    } while (rc == Z_OK);
    cr_assert_eq(rc, Z_STREAM_END, "the answer is not whole gzip (%d)", rc);
    cr_assert_eq(zs.avail_in, 0, "bytes after the gzip member");
    inflateEnd(&zs);
    out[len] = '\0';
    *out_len = len;
    return out;
}

/* POST path with body (len bytes) and the headers; unlogged when big. */
static void post(const struct hx_daemon *d, const char *path, const char *body,
                 size_t len, const char *const *headers, bool chunked,
                 struct hx_resp *r)
{
    struct hx_req rq = {.method = "POST",
                        .path = path,
                        .headers = headers,
                        .body = body,
                        .len = len,
                        .chunked = chunked,
                        .chunk = 1000};

    cr_assert(hx_http_unlogged(NULL, d->port, NULL, &rq, r), "%s", r->error);
}

/* examples/half-car.json with its curves at points each (new). */
static char *half_car(long points)
{
    char *text = hx_read_file("examples/half-car.json", NULL);
    json_t *doc = hx_parse(text);
    json_t *curves = json_object_get(doc, "curves");

    free(text);
    cr_assert_not_null(curves);
    json_integer_set(
        json_object_get(json_object_get(curves, "b_over_v"), "points"), points);
    json_integer_set(
        json_object_get(json_object_get(curves, "speed"), "points"), points);
    return hx_dump_free(doc);
}

/* How many times the comma list of Vary names name. */
static int vary_names(const struct hx_resp *r, const char *name)
{
    const char *v = hx_header(r, "Vary");
    int count = 0;

    for (const char *p = v; p != NULL && (p = strstr(p, name)) != NULL;
         p += strlen(name))
        count++;
    return count;
}

Test(gzip, a_gzip_body_answers_as_the_plain_one, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    char *doc = half_car(50);
    size_t zlen;
    char *gz = gzip_of(doc, strlen(doc), &zlen);
    static const char *const CODINGS[] = {"gzip", "x-gzip", "GZIP",
                                          "gzip, identity"};
    struct hx_resp plain, r;
    char ce[64];

    hx_start(&d, NULL);
    /* Twice, so that both compared answers are cache hits. */
    post(&d, "/coefficients", doc, strlen(doc),
         HX_FLAGS("Content-Type: application/json"), false, &plain);
    hx_resp_free(&plain);
    post(&d, "/coefficients", doc, strlen(doc),
         HX_FLAGS("Content-Type: application/json"), false, &plain);
    cr_assert_eq(plain.status, 200, "%ld %s", plain.status, plain.body);
    for (size_t i = 0; i < sizeof(CODINGS) / sizeof(CODINGS[0]); i++)
        for (int chunked = 0; chunked < 2; chunked++) {
            snprintf(ce, sizeof(ce), "Content-Encoding: %s", CODINGS[i]);
            post(&d, "/coefficients", gz, zlen,
                 HX_FLAGS("Content-Type: application/json", ce), chunked, &r);
            cr_assert_eq(r.status, 200, "%s: %ld %s", ce, r.status, r.body);
            cr_assert_eq(r.len, plain.len, "%s", ce);
            cr_assert(memcmp(r.body, plain.body, r.len) == 0, "%s", ce);
            hx_resp_free(&r);
        }
    hx_resp_free(&plain);
    free(gz);
    free(doc);
    hx_stop(&d, 10.0);
}

Test(gzip, a_gzip_bomb_is_413_and_the_daemon_goes_on, .fini = hx_cleanup,
     .timeout = 120)
{
    /* 100 MB of spaces (valid JSON whitespace, were it read) in about
     * 100 kB: 1000 to 1. */
    size_t n = 100u << 20, zlen;
    char *spaces = malloc(n);
    char *bomb;
    struct hx_daemon d;
    struct hx_resp r;
    double pending = -1;

    cr_assert_not_null(spaces);
    memset(spaces, ' ', n);
    bomb = gzip_of(spaces, n, &zlen);
    free(spaces);
    cr_assert_lt(zlen, n / 500);
    hx_start(&d, HX_FLAGS("--max-body-bytes", "1048576"));
    for (int chunked = 0; chunked < 2; chunked++) {
        post(&d, "/coefficients", bomb, zlen,
             HX_FLAGS("Content-Type: application/json",
                      "Content-Encoding: gzip"),
             chunked, &r);
        hx_assert_problem(&r, 413, "body-too-large");
        cr_assert(strstr(json_string_value(hx_member(&r, "detail")),
                         "decoded") != NULL,
                  "%s", r.body);
        hx_resp_free(&r);
    }
    hx_get(&d, "/livez", &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    /* Nothing of either body stays counted. */
    for (int i = 0; i < 50 && pending != 0; i++) {
        pending = hx_scrape(&d, "potholed_pending_bytes");
        if (pending != 0)
            hx_sleep_ms(100);
    }
    cr_assert_eq(pending, 0);
    free(bomb);
    hx_stop(&d, 10.0);
}

Test(gzip, a_corrupt_or_truncated_gzip_body_is_400, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    char *doc = half_car(10);
    size_t zlen;
    char *gz = gzip_of(doc, strlen(doc), &zlen);
    char *bad = malloc(zlen + 4);
    struct hx_resp r;
    struct {
        const char *what;
        size_t len;
    } cases[] = {{"plain JSON labelled gzip", strlen(doc)},
                 {"truncated", zlen - 5},
                 {"a flipped byte", zlen},
                 {"trailing garbage", zlen + 4}};

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        const char *body = i == 0 ? doc : bad;

        memcpy(bad, gz, zlen);
        if (i == 2)
            bad[zlen / 2] ^= 0x21;
        if (i == 3)
            memcpy(bad + zlen, "junk", 4);
        post(&d, "/coefficients", body, cases[i].len,
             HX_FLAGS("Content-Type: application/json",
                      "Content-Encoding: gzip"),
             i % 2 == 1, &r);
        hx_assert_problem(&r, 400, "bad-request");
        cr_assert(strstr(json_string_value(hx_member(&r, "detail")), "gzip") !=
                      NULL,
                  "%s: %s", cases[i].what, r.body);
        hx_resp_free(&r);
    }
    free(bad);
    free(gz);
    free(doc);
    hx_stop(&d, 10.0);
}

Test(gzip, other_codings_are_415_with_accept_encoding, .fini = hx_cleanup,
     .timeout = 60)
{
    static const char *const CODINGS[] = {"br", "deflate", "compress",
                                          "gzip, gzip", "gzip, br"};
    struct hx_daemon d;
    char *doc = half_car(10);
    struct hx_resp r;
    char ce[64];

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(CODINGS) / sizeof(CODINGS[0]); i++) {
        snprintf(ce, sizeof(ce), "Content-Encoding: %s", CODINGS[i]);
        post(&d, "/coefficients", doc, strlen(doc),
             HX_FLAGS("Content-Type: application/json", ce), false, &r);
        hx_assert_problem(&r, 415, "unsupported-media-type");
        cr_assert(strstr(json_string_value(hx_member(&r, "detail")), "gzip") !=
                      NULL,
                  "%s: %s", ce, r.body);
        cr_assert_not_null(hx_header(&r, "Accept-Encoding"), "%s", ce);
        cr_assert_str_eq(hx_header(&r, "Accept-Encoding"), "gzip");
        hx_resp_free(&r);
    }
    free(doc);
    hx_stop(&d, 10.0);
}

/* POST doc with Accept-Encoding ae (NULL: none). */
static void post_accepting(const struct hx_daemon *d, const char *doc,
                           const char *ae, struct hx_resp *r)
{
    char h[128];

    snprintf(h, sizeof(h), "Accept-Encoding: %s", ae != NULL ? ae : "");
    post(d, "/coefficients", doc, strlen(doc),
         ae != NULL ? HX_FLAGS("Content-Type: application/json", h)
                    : HX_FLAGS("Content-Type: application/json"),
         false, r);
    cr_assert_eq(r->status, 200, "%ld %s", r->status, r->body);
}

Test(gzip, a_large_answer_goes_out_in_gzip, .fini = hx_cleanup, .timeout = 120)
{
    /* 200 points: about 85 kB, buffered; 5000: about 2 MB, streamed. */
    static const long POINTS[] = {200, 5000};
    struct hx_daemon d;

    hx_start(&d, NULL);
    for (size_t i = 0; i < 2; i++) {
        char *doc = half_car(POINTS[i]);
        struct hx_resp plain, r;
        size_t len;
        char *back;

        post_accepting(&d, doc, NULL, &plain); /* a cache miss */
        hx_resp_free(&plain);
        post_accepting(&d, doc, NULL, &plain);
        cr_assert_null(hx_header(&plain, "Content-Encoding"));
        cr_assert_gt(plain.len, 8192);
        post_accepting(&d, doc, "deflate, gzip;q=0.8", &r);
        cr_assert_not_null(hx_header(&r, "Content-Encoding"), "%ld points",
                           POINTS[i]);
        cr_assert_str_eq(hx_header(&r, "Content-Encoding"), "gzip");
        cr_assert_null(hx_header(&r, "Content-Length"));
        cr_assert_eq(vary_names(&r, "Accept-Encoding"), 1, "Vary: %s",
                     hx_header(&r, "Vary"));
        cr_assert_eq(vary_names(&r, "Accept"), 2, "Vary: %s (Accept too)",
                     hx_header(&r, "Vary"));
        cr_assert_lt(r.len, plain.len / 2, "%zu of %zu bytes", r.len,
                     plain.len);
        back = gunzip_of(r.body, r.len, &len);
        cr_assert_eq(len, plain.len, "%ld points", POINTS[i]);
        cr_assert(memcmp(back, plain.body, len) == 0, "%ld points", POINTS[i]);
        free(back);
        hx_resp_free(&r);
        /* q=0 refuses gzip: identity, still varying. */
        post_accepting(&d, doc, "gzip;q=0", &r);
        cr_assert_null(hx_header(&r, "Content-Encoding"));
        cr_assert_eq(r.len, plain.len);
        cr_assert_eq(vary_names(&r, "Accept-Encoding"), 1);
        hx_resp_free(&r);
        /* Refusing identity with no coding of ours: identity anyway. */
        post_accepting(&d, doc, "br, identity;q=0", &r);
        cr_assert_null(hx_header(&r, "Content-Encoding"));
        cr_assert_eq(r.len, plain.len);
        hx_resp_free(&r);
        hx_resp_free(&plain);
        free(doc);
    }
    {
        /* Counted once each is done; the input is what was compressed. */
        double answers = 0;

        for (int i = 0; i < 50 && answers < 2; i++) {
            answers = hx_scrape(&d, "potholed_gzip_answers_total");
            if (answers < 2)
                hx_sleep_ms(100);
        }
        cr_assert_eq(answers, 2);
        cr_assert_gt(hx_scrape(&d, "potholed_gzip_in_bytes_total"),
                     2 * hx_scrape(&d, "potholed_gzip_out_bytes_total"));
    }
    hx_stop(&d, 10.0);
}

Test(gzip, a_small_answer_goes_out_as_it_is, .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    char *doc = hx_dump_free(
        hx_request(hx_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20));
    struct hx_resp r;
    size_t len;
    char *back;

    hx_start(&d, NULL);
    post_accepting(&d, doc, "gzip", &r);
    cr_assert_lt(r.len, 8192);
    cr_assert_null(hx_header(&r, "Content-Encoding"));
    cr_assert_eq(vary_names(&r, "Accept-Encoding"), 0);
    hx_resp_free(&r);
    /* Unless identity is refused. */
    post_accepting(&d, doc, "gzip, identity;q=0", &r);
    cr_assert_not_null(hx_header(&r, "Content-Encoding"));
    back = gunzip_of(r.body, r.len, &len);
    cr_assert_not_null(strstr(back, "\"vehicle_id\""));
    free(back);
    hx_resp_free(&r);
    free(doc);
    hx_stop(&d, 10.0);
}

Test(gzip, head_and_etag_answers_go_out_as_they_are, .fini = hx_cleanup,
     .timeout = 60)
{
    static const char *const PATHS[] = {"/openapi.yaml", "/metrics"};
    struct hx_daemon d;

    hx_start(&d, NULL);
    for (size_t i = 0; i < 2; i++) {
        struct hx_req get = {.method = "GET",
                             .path = PATHS[i],
                             .headers = HX_FLAGS("Accept-Encoding: gzip")};
        struct hx_req head = get;
        struct hx_resp r;

        head.method = "HEAD";
        /* Unlogged, as every answer here: gzip is no text for the
         * contract log. */
        cr_assert(hx_http_unlogged(NULL, d.port, NULL, &head, &r));
        cr_assert_eq(r.status, 200, "HEAD %s", PATHS[i]);
        cr_assert_null(hx_header(&r, "Content-Encoding"), "HEAD %s", PATHS[i]);
        hx_resp_free(&r);
        cr_assert(hx_http_unlogged(NULL, d.port, NULL, &get, &r));
        cr_assert_eq(r.status, 200, "GET %s", PATHS[i]);
        if (hx_header(&r, "ETag") != NULL) {
            /* The validator names these bytes. */
            cr_assert_gt(r.len, 8192, "GET %s", PATHS[i]);
            cr_assert_null(hx_header(&r, "Content-Encoding"), "%s", PATHS[i]);
        } else {
            size_t len;
            char *back;

            cr_assert_not_null(hx_header(&r, "Content-Encoding"), "%s",
                               PATHS[i]);
            back = gunzip_of(r.body, r.len, &len);
            cr_assert_gt(len, 8192, "GET %s", PATHS[i]);
            cr_assert_not_null(strstr(back, "# TYPE"));
            free(back);
        }
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

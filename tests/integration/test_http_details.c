/*
 * test_http_details: the HTTP details RFC 9110 and RFC 9112 fix and that
 * a client or a proxy relies on: a 304 carries no Content-Length but its
 * 200's, a body in a Content-Encoding the daemon does not decode is 415
 * (and plain JSON labelled gzip is not read as it is),
 * so is a JSON body in another charset or with garbage after its type,
 * OPTIONS * answers for the server, and CONNECT is 405 with a problem.
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"

/* One raw request on a fresh connection; the answer (caller frees). */
static char *raw(const struct hx_daemon *d, const char *request)
{
    size_t len;
    bool closed;
    int fd = hx_connect(d->port);
    char *out;

    hx_send_str(fd, request);
    out = hx_raw_read(fd, 5.0, 1, &len, &closed);
    close(fd);
    return out;
}

static char *vehicle_doc(void)
{
    return hx_dump_free(
        hx_vehicle_doc(hx_quarter_car(36000, 4000, 8e6, 2.4e7)));
}

/* GET path, then GET it with its ETag: a 304 whose Content-Length, if
 * any, is the 200's, never 0. */
static void assert_304_length(const struct hx_daemon *d, const char *path)
{
    struct hx_resp r;
    char etag[160], inm[200], len200[32];
    const char *cl;

    hx_get(d, path, &r);
    cr_assert_eq(r.status, 200, "%s: %ld", path, r.status);
    cr_assert_not_null(hx_header(&r, "ETag"), "%s", path);
    snprintf(etag, sizeof(etag), "%s", hx_header(&r, "ETag"));
    snprintf(len200, sizeof(len200), "%zu", r.len);
    hx_resp_free(&r);
    snprintf(inm, sizeof(inm), "If-None-Match: %s", etag);
    {
        struct hx_req rq = {
            .method = "GET", .path = path, .headers = HX_FLAGS(inm)};

        hx_do(d, &rq, &r);
    }
    cr_assert_eq(r.status, 304, "%s: %ld", path, r.status);
    cr_assert_eq(r.len, 0, "%s", path);
    cl = hx_header(&r, "Content-Length");
    if (cl != NULL)
        cr_assert_str_eq(cl, len200, "%s: a 304's Content-Length", path);
    cr_assert_str_eq(hx_header(&r, "ETag"), etag);
    hx_resp_free(&r);
}

Test(http_details, every_304_carries_no_length_but_the_200s, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    char asset[128] = "", vehicle[128];
    char *doc = vehicle_doc();
    const char *a;

    hx_start(&d, NULL);
    hx_get(&d, "/", &r);
    a = strstr(r.body, "/assets/");
    cr_assert_not_null(a, "the page names no asset");
    for (size_t i = 0; i + 1 < sizeof(asset) && a[i] != '"' && a[i] != '\'';
         i++)
        asset[i] = a[i];
    hx_resp_free(&r);
    hx_post_json(&d, "/vehicles", doc, &r);
    cr_assert_eq(r.status, 201, "%ld %s", r.status, r.body);
    snprintf(vehicle, sizeof(vehicle), "/vehicles/%s",
             json_string_value(hx_member(&r, "vehicle_id")));
    hx_resp_free(&r);
    free(doc);

    assert_304_length(&d, "/");
    assert_304_length(&d, asset);
    assert_304_length(&d, vehicle);
    assert_304_length(&d, "/openapi.yaml");
    hx_stop(&d, 10.0);
}

/* POST /vehicles with a valid document and the extra headers given. */
static void post_vehicle(const struct hx_daemon *d, const char *const *headers,
                         bool chunked, struct hx_resp *r)
{
    char *doc = vehicle_doc();
    struct hx_req rq = {.method = "POST",
                        .path = "/vehicles",
                        .headers = headers,
                        .body = doc,
                        .len = strlen(doc),
                        .chunked = chunked,
                        .chunk = 64};

    hx_do(d, &rq, r);
    free(doc);
}

Test(http_details, a_body_in_a_content_encoding_is_415, .fini = hx_cleanup,
     .timeout = 60)
{
    static const char *const ENCODINGS[] = {"deflate", "br", "gzip, gzip",
                                            "gzip, br", "x-unknown"};
    struct hx_daemon d;
    struct hx_resp r;
    char ce[64];

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(ENCODINGS) / sizeof(ENCODINGS[0]); i++)
        for (int chunked = 0; chunked < 2; chunked++) {
            snprintf(ce, sizeof(ce), "Content-Encoding: %s", ENCODINGS[i]);
            /* The body is plain JSON: labelled, it must not be read as
             * it is. */
            post_vehicle(&d, HX_FLAGS("Content-Type: application/json", ce),
                         chunked, &r);
            hx_assert_problem(&r, 415, "unsupported-media-type");
            cr_assert(strstr(json_string_value(hx_member(&r, "detail")),
                             "Content-Encoding") != NULL,
                      "%s", r.body);
            hx_resp_free(&r);
        }
    /* gzip is decoded (test_gzip.c): plain JSON labelled gzip does not
     * decode. */
    for (int chunked = 0; chunked < 2; chunked++) {
        post_vehicle(&d,
                     HX_FLAGS("Content-Type: application/json",
                              "Content-Encoding: gzip"),
                     chunked, &r);
        hx_assert_problem(&r, 400, "bad-request");
        hx_resp_free(&r);
    }
    post_vehicle(&d,
                 HX_FLAGS("Content-Type: application/json",
                          "Content-Encoding: identity"),
                 false, &r);
    cr_assert_eq(r.status, 201, "%ld %s", r.status, r.body);
    hx_resp_free(&r);
    hx_stop(&d, 10.0);
}

Test(http_details, json_in_another_charset_or_with_garbage_is_415,
     .fini = hx_cleanup, .timeout = 60)
{
    static const char *const REFUSED[] = {
        "Content-Type: application/json; charset=UTF-16",
        "Content-Type: application/json; charset=\"utf-16le\"",
        "Content-Type: application/json;charset=latin1",
        "Content-Type: application/json x",
        "Content-Type: application/json x; charset=utf-8",
        "Content-Type: application/jsonx",
        "Content-Type: application/json; charset",
        "Content-Type: application/json; charset=\"utf-8",
    };
    static const char *const ACCEPTED[] = {
        "Content-Type: application/json",
        "Content-Type: application/json; charset=utf-8",
        "Content-Type: application/json;charset=\"UTF-8\"",
        "Content-Type: Application/JSON ; Charset=Utf-8",
        "Content-Type: application/json; foo=bar",
    };
    struct hx_daemon d;
    struct hx_resp r;

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(REFUSED) / sizeof(REFUSED[0]); i++) {
        post_vehicle(&d, HX_FLAGS(REFUSED[i]), false, &r);
        cr_assert_eq(r.status, 415, "%s: %ld", REFUSED[i], r.status);
        hx_assert_problem(&r, 415, "unsupported-media-type");
        hx_resp_free(&r);
    }
    for (size_t i = 0; i < sizeof(ACCEPTED) / sizeof(ACCEPTED[0]); i++) {
        post_vehicle(&d, HX_FLAGS(ACCEPTED[i]), false, &r);
        cr_assert(r.status == 201 || r.status == 200, "%s: %ld %s", ACCEPTED[i],
                  r.status, r.body);
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

Test(http_details, options_star_is_204_and_connect_is_405, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    char *out;
    size_t used;

    hx_start(&d, NULL);
    out = raw(&d, "OPTIONS * HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
    used = hx_parse_response(out, strlen(out), false, &r);
    cr_assert_gt(used, 0, "%s", out);
    cr_assert_eq(r.status, 204, "%s", out);
    cr_assert_str_eq(hx_header(&r, "Allow"), "GET, HEAD, POST, OPTIONS");
    hx_resp_free(&r);
    free(out);

    out = raw(&d,
              "CONNECT 127.0.0.1:443 HTTP/1.1\r\nHost: 127.0.0.1:443\r\n\r\n");
    used = hx_parse_response(out, strlen(out), true, &r);
    cr_assert_gt(used, 0, "%s", out);
    hx_assert_problem(&r, 405, "method-not-allowed");
    cr_assert_str_eq(hx_header(&r, "Allow"), "GET, HEAD, POST, OPTIONS");
    hx_resp_free(&r);
    free(out);
    hx_stop(&d, 10.0);
}

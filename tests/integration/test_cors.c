/*
 * test_cors: CORS of the real daemon for a dashboard on another origin.
 * With --cors-origin set to a list, a preflight (OPTIONS) from an allowed
 * Origin gets Access-Control-Allow-Origin (that origin, with Vary: Origin),
 * -Allow-Methods (the route's Allow), -Allow-Headers (Content-Type) and
 * -Max-Age, on every route; ordinary answers, errors included, get
 * Access-Control-Allow-Origin and -Expose-Headers: Location.  A disallowed
 * or absent Origin gets no CORS header at all; "*" allows any origin.
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "harness.h"

#define ORIGINS "https://dash.example,http://localhost:3000"

static const char *const CORS_HEADERS[] = {
    "Access-Control-Allow-Origin",   "Access-Control-Allow-Methods",
    "Access-Control-Allow-Headers",  "Access-Control-Max-Age",
    "Access-Control-Expose-Headers", "Access-Control-Allow-Credentials"};

static void assert_no_cors(const struct hx_resp *r, const char *what)
{
    for (size_t i = 0; i < sizeof(CORS_HEADERS) / sizeof(CORS_HEADERS[0]); i++)
        cr_assert_null(hx_header(r, CORS_HEADERS[i]), "%s: %s: %s", what,
                       CORS_HEADERS[i], hx_header(r, CORS_HEADERS[i]));
}

/* True when the comma list has item, case-insensitively. */
static bool list_has(const char *list, const char *item)
{
    size_t n = strlen(item);

    for (const char *p = list; p != NULL && *p;) {
        while (*p == ' ' || *p == ',')
            p++;
        if (strncasecmp(p, item, n) == 0 &&
            (p[n] == '\0' || p[n] == ',' || p[n] == ' '))
            return true;
        p = strchr(p, ',');
    }
    return false;
}

static void preflight(const struct hx_daemon *d, const char *path,
                      const char *origin, const char *method, struct hx_resp *r)
{
    char o[256], m[128];
    struct hx_req rq = {.method = "OPTIONS",
                        .path = path,
                        .headers = HX_FLAGS(o, m,
                                            "Access-Control-Request-Headers: "
                                            "content-type")};

    snprintf(o, sizeof(o), "Origin: %s", origin);
    snprintf(m, sizeof(m), "Access-Control-Request-Method: %s", method);
    hx_do(d, &rq, r);
}

Test(http_cors, preflight_from_an_allowed_origin_on_every_route,
     .fini = hx_cleanup, .timeout = 30)
{
    static const char *const ALLOWED[] = {"https://dash.example",
                                          "http://localhost:3000"};
    struct hx_daemon d;
    struct hx_resp r;

    hx_start(&d, HX_FLAGS("--cors-origin", ORIGINS));
    for (size_t o = 0; o < 2; o++)
        for (size_t i = 0; i < HX_NROUTES; i++) {
            const char *method = HX_ROUTES[i].allow[0] == 'P' ? "POST" : "GET";
            const char *v;

            preflight(&d, HX_ROUTES[i].path, ALLOWED[o], method, &r);
            cr_assert_eq(r.status, 204, "OPTIONS %s: %ld", HX_ROUTES[i].path,
                         r.status);
            cr_assert_str_eq(hx_header(&r, "Allow"), HX_ROUTES[i].allow);
            v = hx_header(&r, "Access-Control-Allow-Origin");
            cr_assert_not_null(v, "OPTIONS %s from %s: no Allow-Origin",
                               HX_ROUTES[i].path, ALLOWED[o]);
            cr_assert_str_eq(v, ALLOWED[o]);
            v = hx_header(&r, "Vary");
            cr_assert(v != NULL && list_has(v, "Origin"),
                      "a per-origin answer must say Vary: Origin (%s)", v);
            v = hx_header(&r, "Access-Control-Allow-Methods");
            cr_assert_not_null(v, "no Access-Control-Allow-Methods");
            cr_assert(list_has(v, method) && list_has(v, "OPTIONS"),
                      "Allow-Methods %s for %s", v, HX_ROUTES[i].path);
            v = hx_header(&r, "Access-Control-Allow-Headers");
            cr_assert(v != NULL && list_has(v, "Content-Type"),
                      "Allow-Headers %s", v);
            v = hx_header(&r, "Access-Control-Max-Age");
            cr_assert(v != NULL && atoi(v) > 0, "Max-Age %s", v);
            cr_assert_null(hx_header(&r, "Access-Control-Allow-Credentials"));
            hx_resp_free(&r);
        }
    hx_stop(&d, 10.0);
}

Test(http_cors, answers_and_errors_to_an_allowed_origin_carry_cors,
     .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    char *vdoc =
        hx_dump_free(hx_vehicle_doc(hx_quarter_car(36000, 4000, 8e6, 2.4e7)));
    struct hx_req post = {.method = "POST",
                          .path = "/vehicles",
                          .headers = HX_FLAGS("Origin: http://localhost:3000",
                                              "Content-Type: application/json"),
                          .body = vdoc,
                          .len = strlen(vdoc)};
    struct hx_req missing = {
        .method = "GET",
        .path =
            "/vehicles/"
            "0000000000000000000000000000000000000000000000000000000000000000",
        .headers = HX_FLAGS("Origin: https://dash.example")};
    struct hx_req bad = {.method = "POST",
                         .path = "/coefficients",
                         .headers = HX_FLAGS("Origin: https://dash.example",
                                             "Content-Type: text/plain"),
                         .body = "{}",
                         .len = 2};

    hx_start(&d, HX_FLAGS("--cors-origin", ORIGINS));
    hx_do(&d, &post, &r);
    cr_assert_eq(r.status, 201, "%.300s", r.body);
    cr_assert_str_eq(hx_header(&r, "Access-Control-Allow-Origin"),
                     "http://localhost:3000");
    /* A dashboard reads Location only when it is exposed. */
    cr_assert(
        list_has(hx_header(&r, "Access-Control-Expose-Headers"), "Location"),
        "Expose-Headers %s", hx_header(&r, "Access-Control-Expose-Headers"));
    cr_assert(list_has(hx_header(&r, "Vary"), "Origin"));
    cr_assert_null(hx_header(&r, "Access-Control-Allow-Methods"),
                   "Allow-Methods belongs to preflights only");
    hx_resp_free(&r);

    /* Errors too, or the dashboard cannot read the problem document. */
    hx_do(&d, &missing, &r);
    hx_assert_problem(&r, 404, "unknown-vehicle");
    cr_assert_str_eq(hx_header(&r, "Access-Control-Allow-Origin"),
                     "https://dash.example");
    hx_resp_free(&r);
    hx_do(&d, &bad, &r);
    hx_assert_problem(&r, 415, "unsupported-media-type");
    cr_assert_str_eq(hx_header(&r, "Access-Control-Allow-Origin"),
                     "https://dash.example");
    hx_resp_free(&r);
    free(vdoc);
    hx_stop(&d, 10.0);
}

Test(http_cors, disallowed_or_absent_origin_gets_no_cors_headers,
     .fini = hx_cleanup, .timeout = 30)
{
    static const char *const DENIED[] = {"https://evil.example",
                                         "https://dash.example.evil.example",
                                         "https://dash.exampl",
                                         "http://dash.example",
                                         "https://DASH.example",
                                         "http://localhost:3001",
                                         "null",
                                         "*"};
    struct hx_daemon d;
    struct hx_resp r;

    hx_start(&d, HX_FLAGS("--cors-origin", ORIGINS));
    for (size_t o = 0; o < sizeof(DENIED) / sizeof(DENIED[0]); o++)
        for (size_t i = 0; i < HX_NROUTES; i++) {
            char origin[256];
            struct hx_req get = {
                .method = "GET", .path = "/livez", .headers = HX_FLAGS(origin)};

            preflight(&d, HX_ROUTES[i].path, DENIED[o], "POST", &r);
            cr_assert_eq(r.status, 204);
            cr_assert_str_eq(hx_header(&r, "Allow"), HX_ROUTES[i].allow);
            assert_no_cors(&r, DENIED[o]);
            hx_resp_free(&r);
            snprintf(origin, sizeof(origin), "Origin: %s", DENIED[o]);
            hx_do(&d, &get, &r);
            cr_assert_eq(r.status, 200);
            assert_no_cors(&r, DENIED[o]);
            hx_resp_free(&r);
        }
    /* No Origin at all: not a CORS request. */
    {
        struct hx_req rq = {.method = "OPTIONS", .path = "/coefficients"};

        hx_do(&d, &rq, &r);
        cr_assert_eq(r.status, 204);
        assert_no_cors(&r, "no Origin");
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

Test(http_cors, wildcard_allows_any_origin, .fini = hx_cleanup, .timeout = 30)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct hx_req get = {.method = "GET",
                         .path = "/readyz",
                         .headers =
                             HX_FLAGS("Origin: https://anything.example")};

    hx_start(&d, HX_FLAGS("--cors-origin", "*"));
    preflight(&d, "/coefficients", "https://anything.example", "POST", &r);
    cr_assert_eq(r.status, 204);
    cr_assert_str_eq(hx_header(&r, "Access-Control-Allow-Origin"), "*");
    cr_assert(list_has(hx_header(&r, "Access-Control-Allow-Methods"), "POST"));
    hx_resp_free(&r);
    hx_do(&d, &get, &r);
    cr_assert_eq(r.status, 200);
    cr_assert_str_eq(hx_header(&r, "Access-Control-Allow-Origin"), "*");
    hx_resp_free(&r);
    /* Still nothing without an Origin. */
    hx_get(&d, "/readyz", &r);
    assert_no_cors(&r, "no Origin");
    hx_resp_free(&r);
    hx_stop(&d, 10.0);
}

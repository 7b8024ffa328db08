/*
 * test_dashboard: GET / and GET /assets/{name} through the route table,
 * with a table of files of the test's own (the binary's comes from
 * build/gen/assets.c): the headers of the page and of a file, 304 to a
 * matching If-None-Match, 404 for unknown files, a build without a
 * dashboard, and both routes open when the daemon has a token.  Also the
 * negotiation of POST /coefficients: CSV, 406, and Vary on every answer.
 */
#include <criterion/criterion.h>
#include <string.h>

#include "server/auth.h"
#include "server/message.h"
#include "server/service.h"
#include "json/csv.h"

static const char PAGE[] = "<!doctype html><title>t</title>";
static const char SCRIPT[] = "console.log(1)";

static const struct ph_asset ASSETS[] = {
    {"/", "text/html; charset=utf-8", PAGE, sizeof(PAGE) - 1,
     "\"00000000000000000000000000000001\""},
    {"/assets/app.0123456789ab.js", "text/javascript; charset=utf-8", SCRIPT,
     sizeof(SCRIPT) - 1, "\"00000000000000000000000000000002\""},
};

static struct ph_service svc;

static void setup(void)
{
    struct ph_config cfg;

    config_defaults(&cfg);
    cr_assert_eq(service_init(&svc, &cfg, "openapi: 3.1.0\n", 15), PH_OK);
    svc.assets = ASSETS;
    svc.nassets = 2;
}

static void teardown(void)
{
    service_free(&svc);
}

TestSuite(dashboard, .init = setup, .fini = teardown);

static const char *header(const struct ph_http_reply *r, const char *name)
{
    for (size_t i = 0; i < r->nheaders; i++)
        if (strcmp(r->headers[i].name, name) == 0)
            return r->headers[i].value;
    return NULL;
}

static void get(const char *method, const char *path, const char *inm,
                struct ph_http_reply *rep)
{
    struct ph_http_request req = {
        .method = method, .path = path, .body = "", .if_none_match = inm};

    memset(rep, 0, sizeof(*rep));
    routes_dispatch(&svc, &req, rep);
}

Test(dashboard, the_page_with_its_policy_and_revalidation)
{
    struct ph_http_reply rep;
    const char *csp;

    get("GET", "/", NULL, &rep);
    cr_assert_eq(rep.status, 200);
    cr_assert_eq(rep.route, PH_ROUTE_DASHBOARD);
    cr_assert_str_eq(rep.content_type, "text/html; charset=utf-8");
    cr_assert_eq(rep.len, sizeof(PAGE) - 1);
    cr_assert(memcmp(rep.static_body, PAGE, rep.len) == 0);
    cr_assert_str_eq(header(&rep, "Cache-Control"), "no-cache");
    cr_assert_str_eq(header(&rep, "ETag"), ASSETS[0].etag);
    cr_assert_str_eq(header(&rep, "X-Content-Type-Options"), "nosniff");
    csp = header(&rep, "Content-Security-Policy");
    cr_assert_not_null(csp);
    cr_assert(strncmp(csp, "default-src 'self';", 19) == 0, "%s", csp);
    cr_assert_null(strstr(csp, "unsafe"), "%s", csp);
    cr_assert_not_null(strstr(csp, "script-src 'self'"), "%s", csp);
    cr_assert_not_null(strstr(csp, "connect-src 'self'"), "%s", csp);
    service_reply_free(&rep);

    get("HEAD", "/", NULL, &rep);
    cr_assert_eq(rep.status, 200);
    service_reply_free(&rep);
}

Test(dashboard, a_file_is_cached_for_good)
{
    struct ph_http_reply rep;

    get("GET", "/assets/app.0123456789ab.js", NULL, &rep);
    cr_assert_eq(rep.status, 200);
    cr_assert_eq(rep.route, PH_ROUTE_ASSET);
    cr_assert_str_eq(rep.content_type, "text/javascript; charset=utf-8");
    cr_assert_str_eq(header(&rep, "Cache-Control"),
                     "public, max-age=31536000, immutable");
    cr_assert_null(header(&rep, "Content-Security-Policy"));
    cr_assert_eq(rep.len, sizeof(SCRIPT) - 1);
    service_reply_free(&rep);
}

Test(dashboard, a_matching_etag_is_304_without_a_body)
{
    static const char *const MATCH[] = {
        "\"00000000000000000000000000000001\"", "*",
        "W/\"00000000000000000000000000000001\"",
        "\"x\", \"00000000000000000000000000000001\""};
    struct ph_http_reply rep;

    for (size_t i = 0; i < sizeof(MATCH) / sizeof(MATCH[0]); i++) {
        get("GET", "/", MATCH[i], &rep);
        cr_assert_eq(rep.status, 304, "If-None-Match: %s", MATCH[i]);
        /* The 200's length, which becomes the 304's Content-Length. */
        cr_assert_eq(rep.len, ASSETS[0].len);
        cr_assert_null(rep.content_type);
        cr_assert_str_eq(header(&rep, "ETag"), ASSETS[0].etag);
        service_reply_free(&rep);
    }
    /* The file's tag is not the page's. */
    get("GET", "/assets/app.0123456789ab.js",
        "\"00000000000000000000000000000001\"", &rep);
    cr_assert_eq(rep.status, 200);
    service_reply_free(&rep);
    get("GET", "/assets/app.0123456789ab.js",
        "\"00000000000000000000000000000002\"", &rep);
    cr_assert_eq(rep.status, 304);
    service_reply_free(&rep);
}

Test(dashboard, unknown_files_and_paths_are_404)
{
    static const char *const PATHS[] = {"/assets/app.js", "/assets/",
                                        "/assets/a/b", "/index.html",
                                        "/assets/app.0123456789ab.js/"};
    struct ph_http_reply rep;

    for (size_t i = 0; i < sizeof(PATHS) / sizeof(PATHS[0]); i++) {
        get("GET", PATHS[i], NULL, &rep);
        cr_assert_eq(rep.status, 404, "%s: %d", PATHS[i], rep.status);
        cr_assert_str_eq(rep.content_type, "application/problem+json");
        service_reply_free(&rep);
    }
    get("POST", "/", NULL, &rep);
    cr_assert_eq(rep.status, 405);
    cr_assert_str_eq(rep.allow, "GET, HEAD, OPTIONS");
    service_reply_free(&rep);
    get("OPTIONS", "/assets/x", NULL, &rep);
    cr_assert_eq(rep.status, 204);
    service_reply_free(&rep);
}

Test(dashboard, a_build_without_a_dashboard_is_404)
{
    struct ph_http_reply rep;

    svc.assets = NULL;
    svc.nassets = 0;
    get("GET", "/", NULL, &rep);
    cr_assert_eq(rep.status, 404);
    service_reply_free(&rep);
}

Test(dashboard, open_with_a_token_while_the_api_is_not)
{
    struct ph_http_reply rep;
    struct ph_http_request post = {.method = "POST",
                                   .path = "/coefficients",
                                   .content_type = "application/json",
                                   .body = "{}",
                                   .body_len = 2};

    svc.cfg.auth = true;
    memset(svc.cfg.auth_digest, 7, sizeof(svc.cfg.auth_digest));
    get("GET", "/", NULL, &rep);
    cr_assert_eq(rep.status, 200);
    service_reply_free(&rep);
    get("GET", "/assets/app.0123456789ab.js", NULL, &rep);
    cr_assert_eq(rep.status, 200);
    service_reply_free(&rep);
    memset(&rep, 0, sizeof(rep));
    routes_dispatch(&svc, &post, &rep);
    cr_assert_eq(rep.status, 401);
    service_reply_free(&rep);
}

static const char *QC =
    "{\"vehicle\": {\"model\": \"quarter_car\", \"sprung_mass\": 36000, "
    "\"unsprung_mass\": 4000, \"suspension_stiffness\": 8e6, "
    "\"tire_stiffness\": 2.4e7}, \"irregularity\": {\"shape\": \"cosine\", "
    "\"depth\": 0.01, \"width\": 1.2}, \"speed\": 20}";

static void post(const char *accept, const char *body,
                 struct ph_http_reply *rep)
{
    struct ph_http_request req = {.method = "POST",
                                  .path = "/coefficients",
                                  .content_type = "application/json",
                                  .body = body,
                                  .body_len = strlen(body),
                                  .accept = accept};

    memset(rep, 0, sizeof(*rep));
    routes_dispatch(&svc, &req, rep);
}

Test(dashboard, coefficients_negotiate_json_or_csv)
{
    struct ph_http_reply rep;

    post(NULL, QC, &rep);
    cr_assert_eq(rep.status, 200);
    cr_assert_str_eq(rep.content_type, "application/json");
    cr_assert_str_eq(header(&rep, "Vary"), "Accept");
    service_reply_free(&rep);

    post("text/csv", QC, &rep);
    cr_assert_eq(rep.status, 200);
    cr_assert_str_eq(rep.content_type, PH_CSV_MEDIA_TYPE);
    cr_assert(strncmp(rep.body, "sweep,", 6) == 0, "%s", rep.body);
    cr_assert_str_eq(header(&rep, "Vary"), "Accept");
    service_reply_free(&rep);

    post("application/xml", QC, &rep);
    cr_assert_eq(rep.status, 406);
    cr_assert_str_eq(rep.content_type, "application/problem+json");
    cr_assert_not_null(strstr(rep.body, "/problems/not-acceptable"));
    cr_assert_str_eq(header(&rep, "Vary"), "Accept");
    service_reply_free(&rep);

    /* A refused request is a problem whatever the Accept. */
    post("text/csv", "{\"speed\": 1}", &rep);
    cr_assert_eq(rep.status, 422);
    cr_assert_str_eq(rep.content_type, "application/problem+json");
    service_reply_free(&rep);
}

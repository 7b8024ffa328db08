/*
 * test_service: the handlers and the route table called directly, without
 * a network: routing (404, 405 with Allow, OPTIONS), the media type, the
 * cache through the handlers (miss, hit, by vehicle_id, after eviction),
 * the vehicle documents and the error mapping of every refusal.
 */
#include <criterion/criterion.h>
#include <jansson.h>
#include <string.h>

#include "fixtures.h"
#include "server/auth.h"
#include "server/message.h"
#include "server/service.h"

static struct ph_service svc;

static void setup(void)
{
    struct ph_config cfg;

    config_defaults(&cfg);
    cfg.cache_entries = 2;
    cr_assert_eq(service_init(&svc, &cfg, "openapi: 3.1.0\n", 15), PH_OK);
}

static void teardown(void)
{
    service_free(&svc);
}

TestSuite(service, .init = setup, .fini = teardown);

/* Dispatches and parses a JSON answer (NULL for none). */
static json_t *call(const char *method, const char *path, const char *ctype,
                    const char *body, struct ph_http_reply *rep)
{
    struct ph_http_request req = {.method = method,
                                  .path = path,
                                  .content_type = ctype,
                                  .body = body,
                                  .body_len = body ? strlen(body) : 0};
    const char *text;
    json_error_t err;
    json_t *j = NULL;

    memset(rep, 0, sizeof(*rep));
    routes_dispatch(&svc, &req, rep);
    text = rep->static_body ? rep->static_body : rep->body;
    if (text != NULL && rep->content_type != NULL &&
        strstr(rep->content_type, "json") != NULL) {
        j = json_loadb(text, rep->len, 0, &err);
        cr_assert_not_null(j, "%s: %.*s", err.text, (int)rep->len, text);
    }
    return j;
}

static void expect_problem(json_t *j, const struct ph_http_reply *rep,
                           int status, const char *type)
{
    cr_expect_eq(rep->status, status);
    cr_expect_str_eq(rep->content_type, "application/problem+json");
    cr_expect_eq(json_integer_value(json_object_get(j, "status")), status);
    cr_expect_str_eq(json_string_value(json_object_get(j, "type")), type);
}

static const char *QC =
    "{\"vehicle\": {\"model\": \"quarter_car\", \"sprung_mass\": 36000, "
    "\"unsprung_mass\": 4000, \"suspension_stiffness\": 8e6, "
    "\"tire_stiffness\": 2.4e7}, \"irregularity\": {\"shape\": \"cosine\", "
    "\"depth\": 0.01, \"width\": 1.2}, \"speed\": 20}";

Test(service, unknown_route_is_404)
{
    struct ph_http_reply rep;
    json_t *j = call("GET", "/nope", NULL, NULL, &rep);

    expect_problem(j, &rep, 404, "/problems/not-found");
    cr_expect_eq(rep.route, PH_ROUTE_NONE);
    json_decref(j);
    service_reply_free(&rep);
    j = call("GET", "/vehicles/", NULL, NULL, &rep);
    expect_problem(j, &rep, 404, "/problems/not-found");
    json_decref(j);
    service_reply_free(&rep);
}

Test(service, wrong_method_is_405_with_allow)
{
    struct ph_http_reply rep;
    json_t *j = call("GET", "/coefficients", NULL, NULL, &rep);

    expect_problem(j, &rep, 405, "/problems/method-not-allowed");
    cr_expect_str_eq(rep.allow, "POST, OPTIONS");
    json_decref(j);
    service_reply_free(&rep);
    j = call("POST", "/livez", "application/json", "{}", &rep);
    expect_problem(j, &rep, 405, "/problems/method-not-allowed");
    cr_expect_str_eq(rep.allow, "GET, HEAD, OPTIONS");
    json_decref(j);
    service_reply_free(&rep);
}

Test(service, options_answers_every_route)
{
    static const char *paths[] = {"/coefficients", "/vehicles", "/vehicles/abc",
                                  "/livez",        "/readyz",   "/metrics",
                                  "/openapi.yaml"};

    for (size_t i = 0; i < sizeof(paths) / sizeof(paths[0]); i++) {
        struct ph_http_reply rep;

        call("OPTIONS", paths[i], NULL, NULL, &rep);
        cr_expect_eq(rep.status, 204, "%s", paths[i]);
        cr_expect_neq(rep.allow[0], '\0');
        service_reply_free(&rep);
    }
}

Test(service, head_is_get_without_a_body)
{
    struct ph_http_reply rep;
    json_t *j = call("HEAD", "/livez", NULL, NULL, &rep);

    cr_expect_eq(rep.status, 200);
    json_decref(j);
    service_reply_free(&rep);
}

Test(service, json_is_required_on_post)
{
    static const char *bad[] = {NULL, "text/plain",
                                "application/x-www-form-urlencoded",
                                "application/jsonx"};
    static const char *good[] = {"application/json",
                                 "application/json; charset=utf-8",
                                 "Application/JSON"};
    struct ph_http_reply rep;
    json_t *j;

    for (size_t i = 0; i < 4; i++) {
        j = call("POST", "/coefficients", bad[i], QC, &rep);
        expect_problem(j, &rep, 415, "/problems/unsupported-media-type");
        json_decref(j);
        service_reply_free(&rep);
    }
    for (size_t i = 0; i < 3; i++) {
        j = call("POST", "/coefficients", good[i], QC, &rep);
        cr_expect_eq(rep.status, 200, "%s", good[i]);
        json_decref(j);
        service_reply_free(&rep);
    }
}

Test(service, coefficients_miss_then_hit_then_by_id)
{
    struct ph_http_reply rep;
    json_t *a = call("POST", "/coefficients", "application/json", QC, &rep);
    char id[65], body[512];
    json_t *b, *c;

    cr_assert_eq(rep.status, 200);
    cr_expect_str_eq(json_string_value(json_object_get(a, "cache")), "miss");
    cr_expect_str_eq(rep.cache, "miss");
    snprintf(id, sizeof(id), "%s",
             json_string_value(json_object_get(a, "vehicle_id")));
    cr_expect_str_eq(rep.vehicle_id, id);
    service_reply_free(&rep);

    b = call("POST", "/coefficients", "application/json", QC, &rep);
    cr_expect_str_eq(json_string_value(json_object_get(b, "cache")), "hit");
    service_reply_free(&rep);

    snprintf(body, sizeof(body),
             "{\"vehicle_id\": \"%s\", \"irregularity\": {\"shape\": "
             "\"cosine\", \"depth\": 0.01, \"width\": 1.2}, \"speed\": 20}",
             id);
    c = call("POST", "/coefficients", "application/json", body, &rep);
    cr_assert_eq(rep.status, 200);
    cr_expect_str_eq(json_string_value(json_object_get(c, "cache")), "hit");
    /* The same numbers whichever way the vehicle came. */
    json_object_del(a, "cache");
    json_object_del(c, "cache");
    cr_expect(json_equal(json_object_get(a, "harmonics"),
                         json_object_get(c, "harmonics")));
    service_reply_free(&rep);
    json_decref(a);
    json_decref(b);
    json_decref(c);
}

Test(service, an_unknown_vehicle_id_says_to_send_the_vehicle)
{
    struct ph_http_reply rep;
    json_t *j = call("POST", "/coefficients", "application/json",
                     "{\"vehicle_id\": \"0000000000000000000000000000000000"
                     "000000000000000000000000000000\", \"irregularity\": "
                     "{\"shape\": \"cosine\", \"depth\": 0.01, \"width\": "
                     "1}, \"speed\": 10}",
                     &rep);

    expect_problem(j, &rep, 404, "/problems/unknown-vehicle");
    cr_expect(strstr(json_string_value(json_object_get(j, "detail")),
                     "send the vehicle") != NULL);
    json_decref(j);
    service_reply_free(&rep);
}

Test(service, vehicles_post_then_get_then_evicted)
{
    struct ph_http_reply rep;
    json_t *a, *b, *g;
    char path[128];
    const char *doc = "{\"vehicle\": {\"model\": \"quarter_car\", "
                      "\"sprung_mass\": 36000, \"unsprung_mass\": 4000, "
                      "\"suspension_stiffness\": 8e6, \"tire_stiffness\": "
                      "2.4e7}}";

    a = call("POST", "/vehicles", "application/json", doc, &rep);
    cr_assert_eq(rep.status, 201);
    snprintf(path, sizeof(path), "/vehicles/%s",
             json_string_value(json_object_get(a, "vehicle_id")));
    cr_expect_str_eq(rep.location, path);
    cr_expect_eq(json_integer_value(json_object_get(a, "dofs")), 2);
    cr_expect_not_null(json_object_get(a, "static_contact_forces"));
    cr_expect_null(json_object_get(a, "harmonics"));
    service_reply_free(&rep);

    b = call("POST", "/vehicles", "application/json", doc, &rep);
    cr_expect_eq(rep.status, 200);
    cr_expect_str_eq(rep.location, path);
    service_reply_free(&rep);

    g = call("GET", path, NULL, NULL, &rep);
    cr_expect_eq(rep.status, 200);
    cr_expect(json_equal(a, g));
    service_reply_free(&rep);
    json_decref(g);

    /* Two more vehicles evict the first from a cache of two. */
    for (int k = 0; k < 2; k++) {
        char other[256];
        json_t *o;

        snprintf(other, sizeof(other),
                 "{\"vehicle\": {\"model\": \"quarter_car\", \"sprung_mass\":"
                 " %d, \"unsprung_mass\": 4000, \"suspension_stiffness\": "
                 "8e6, \"tire_stiffness\": 2.4e7}}",
                 30000 + k);
        o = call("POST", "/vehicles", "application/json", other, &rep);
        cr_expect_eq(rep.status, 201);
        json_decref(o);
        service_reply_free(&rep);
    }
    g = call("GET", path, NULL, NULL, &rep);
    expect_problem(g, &rep, 404, "/problems/unknown-vehicle");
    service_reply_free(&rep);
    json_decref(g);
    json_decref(a);
    json_decref(b);
}

Test(service, a_malformed_vehicle_id_path_is_404)
{
    struct ph_http_reply rep;
    json_t *j = call("GET", "/vehicles/XYZ", NULL, NULL, &rep);

    expect_problem(j, &rep, 404, "/problems/unknown-vehicle");
    json_decref(j);
    service_reply_free(&rep);
}

Test(service, refusals_map_to_their_status)
{
    static const struct {
        const char *body;
        int status;
        const char *type;
    } cases[] = {
        {"{", 400, "/problems/malformed-json"},
        {"{\"speed\": 1, \"speed\": 2}", 400, "/problems/malformed-json"},
        {"[]", 422, "/problems/invalid-request"},
        {"{\"vehicle\": {\"model\": \"matrices\", \"mass\": [[1, 2], [3, "
         "4]], \"free_stiffness\": [[0, 0], [0, 0]], \"sensor\": [[0, 1]], "
         "\"contact_stiffness\": [[1]], \"contact_positions\": [0]}, "
         "\"irregularity\": {\"shape\": \"cosine\", \"depth\": 0.01, "
         "\"width\": 1}, \"speed\": 10}",
         422, "/problems/not-symmetric"},
        {"{\"vehicle\": {\"model\": \"rigid_body\", \"mass\": 1000, "
         "\"pitch_inertia\": 1000, \"axles\": [{\"position\": 1, "
         "\"unsprung_mass\": 100, \"suspension_stiffness\": 1e5, "
         "\"tire_stiffness\": 1e6}]}, \"irregularity\": {\"shape\": "
         "\"cosine\", \"depth\": 0.01, \"width\": 1}, \"speed\": 10}",
         422, "/problems/stiffness-not-positive-definite"},
    };

    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        struct ph_http_reply rep;
        json_t *j = call("POST", "/coefficients", "application/json",
                         cases[i].body, &rep);

        expect_problem(j, &rep, cases[i].status, cases[i].type);
        json_decref(j);
        service_reply_free(&rep);
    }
}

Test(service, health_and_draining)
{
    struct ph_http_reply rep;
    json_t *j = call("GET", "/readyz", NULL, NULL, &rep);

    cr_expect_eq(rep.status, 200);
    cr_expect_str_eq(json_string_value(json_object_get(j, "status")), "ready");
    json_decref(j);
    service_reply_free(&rep);
    atomic_store(&svc.draining, true);
    j = call("GET", "/readyz", NULL, NULL, &rep);
    expect_problem(j, &rep, 503, "/problems/draining");
    json_decref(j);
    service_reply_free(&rep);
    j = call("GET", "/livez", NULL, NULL, &rep);
    cr_expect_eq(rep.status, 200);
    json_decref(j);
    service_reply_free(&rep);
}

Test(service, metrics_and_openapi)
{
    struct ph_http_reply rep;

    metrics_observe(svc.metrics, PH_ROUTE_COEFFICIENTS, 200, 0.003);
    call("GET", "/metrics", NULL, NULL, &rep);
    cr_assert_eq(rep.status, 200);
    cr_expect_str_eq(rep.content_type,
                     "text/plain; version=0.0.4; charset=utf-8");
    cr_expect(strstr(rep.body, "potholed_requests_total{route=\"/"
                               "coefficients\",status=\"200\"} 1\n") != NULL,
              "%s", rep.body);
    cr_expect(strstr(rep.body,
                     "potholed_request_duration_seconds_bucket{"
                     "route=\"/coefficients\",le=\"0.005\"} 1\n") != NULL);
    cr_expect(strstr(rep.body, "potholed_cache_max_entries 2\n") != NULL);
    service_reply_free(&rep);
    call("GET", "/openapi.yaml", NULL, NULL, &rep);
    cr_expect_eq(rep.status, 200);
    cr_expect_str_eq(rep.content_type, "application/yaml");
    cr_expect_eq(rep.len, 15);
    service_reply_free(&rep);
}

Test(service, a_hit_skips_the_decomposition)
{
    struct ph_http_reply rep;
    struct ph_cache_stats before, after;
    json_t *j;

    j = call("POST", "/coefficients", "application/json", QC, &rep);
    json_decref(j);
    service_reply_free(&rep);
    cache_stats(svc.cache, &before);
    j = call("POST", "/coefficients", "application/json", QC, &rep);
    json_decref(j);
    service_reply_free(&rep);
    cache_stats(svc.cache, &after);
    cr_expect_eq(after.hits, before.hits + 1);
    cr_expect_eq(after.insertions, before.insertions,
                 "a hit must not decompose and insert again");
}

/* A decomposition larger than the whole cache cannot be kept: POST
 * /vehicles must not answer a Location that would 404 at once, while
 * /coefficients still computes with it. */
Test(service, a_vehicle_too_big_for_the_cache_is_refused_by_vehicles)
{
    struct ph_service tiny;
    struct ph_config cfg;
    struct ph_http_request rq = {.method = "POST",
                                 .path = "/vehicles",
                                 .content_type = "application/json"};
    struct ph_http_reply rep = {0};
    const char *doc = "{\"vehicle\": {\"model\": \"quarter_car\", "
                      "\"sprung_mass\": 36000, \"unsprung_mass\": 4000, "
                      "\"suspension_stiffness\": 8e6, \"tire_stiffness\": "
                      "2.4e7}}";
    json_t *j;

    config_defaults(&cfg);
    cfg.cache_bytes = 64;
    cr_assert_eq(service_init(&tiny, &cfg, "", 0), PH_OK);
    rq.body = doc;
    rq.body_len = strlen(doc);
    routes_dispatch(&tiny, &rq, &rep);
    cr_expect_eq(rep.status, 422);
    cr_expect_str_eq(rep.location, "");
    j = json_loadb(rep.body, rep.len, 0, NULL);
    cr_expect_str_eq(json_string_value(json_object_get(j, "type")),
                     "/problems/limit-exceeded");
    json_decref(j);
    service_reply_free(&rep);

    rq.path = "/coefficients";
    rq.body = QC;
    rq.body_len = strlen(QC);
    routes_dispatch(&tiny, &rq, &rep);
    cr_expect_eq(rep.status, 200);
    service_reply_free(&rep);
    service_free(&tiny);
}

/* ---- the bearer token (--auth-token-file) ------------------------------ */

#define TOKEN "0123456789abcdef-TOKEN_for.tests~"

static struct ph_service asvc;

static void setup_auth(void)
{
    struct ph_config cfg;

    config_defaults(&cfg);
    cfg.auth = true;
    cr_assert(auth_digest(TOKEN, strlen(TOKEN), cfg.auth_digest));
    cr_assert_eq(service_init(&asvc, &cfg, "openapi: 3.1.0\n", 15), PH_OK);
}

static void teardown_auth(void)
{
    service_free(&asvc);
}

TestSuite(service_auth, .init = setup_auth, .fini = teardown_auth);

static bool has(const char *text, size_t len, const char *needle)
{
    size_t n = strlen(needle);

    for (size_t i = 0; i + n <= len; i++)
        if (memcmp(text + i, needle, n) == 0)
            return true;
    return false;
}

/* Dispatches on asvc with count Authorization headers, the first value. */
static json_t *call_auth(const char *method, const char *path,
                         const char *value, size_t count,
                         struct ph_http_reply *rep)
{
    bool post = strcmp(method, "POST") == 0;
    const char *body = post && strcmp(path, "/vehicles") == 0
                           ? "{\"vehicle\": {\"model\": \"quarter_car\", "
                             "\"sprung_mass\": 36000, \"unsprung_mass\": "
                             "4000, \"suspension_stiffness\": 8e6, "
                             "\"tire_stiffness\": 2.4e7}}"
                       : post ? QC
                              : NULL;
    struct ph_http_request req = {.method = method,
                                  .path = path,
                                  .content_type =
                                      post ? "application/json" : NULL,
                                  .body = body,
                                  .body_len = body ? strlen(body) : 0,
                                  .authorization = value,
                                  .authorizations = count};
    const char *text;
    json_t *j = NULL;

    memset(rep, 0, sizeof(*rep));
    routes_dispatch(&asvc, &req, rep);
    text = rep->static_body ? rep->static_body : rep->body;
    if (text != NULL && rep->content_type != NULL &&
        strstr(rep->content_type, "json") != NULL)
        j = json_loadb(text, rep->len, 0, NULL);
    /* Whatever the answer, it never carries the token. */
    cr_expect(text == NULL || !has(text, rep->len, "TOKEN_for"),
              "%s %s: the token is in the answer", method, path);
    return j;
}

static const char *const PROTECTED[][2] = {
    {"POST", "/coefficients"},
    {"POST", "/vehicles"},
    {"GET", "/vehicles/0000000000000000000000000000000000000000000000000000"
            "000000000000"},
    {"HEAD", "/vehicles/0000000000000000000000000000000000000000000000000000"
             "000000000000"},
    {"GET", "/openapi.yaml"},
    {"HEAD", "/openapi.yaml"},
};
#define NPROTECTED (sizeof(PROTECTED) / sizeof(PROTECTED[0]))

static void expect_401(json_t *j, const struct ph_http_reply *rep, bool invalid,
                       const char *what)
{
    expect_problem(j, rep, 401, "/problems/unauthorized");
    cr_expect_str_eq(rep->www_authenticate,
                     invalid
                         ? "Bearer realm=\"potholed\", error=\"invalid_token\""
                         : "Bearer realm=\"potholed\"",
                     "%s", what);
    cr_expect_str_eq(rep->allow, "", "%s", what);
    cr_expect_str_eq(rep->vehicle_id, "", "%s", what);
}

Test(service_auth, probes_and_metrics_are_open)
{
    static const char *const open[][2] = {
        {"GET", "/livez"},   {"HEAD", "/livez"},  {"GET", "/readyz"},
        {"HEAD", "/readyz"}, {"GET", "/metrics"}, {"HEAD", "/metrics"}};

    for (size_t i = 0; i < sizeof(open) / sizeof(open[0]); i++) {
        struct ph_http_reply rep;
        json_t *j = call_auth(open[i][0], open[i][1], NULL, 0, &rep);

        cr_expect_eq(rep.status, 200, "%s %s", open[i][0], open[i][1]);
        cr_expect_null(rep.www_authenticate);
        json_decref(j);
        service_reply_free(&rep);
        /* A wrong token on an open route is no reason to refuse. */
        j = call_auth(open[i][0], open[i][1], "Bearer wrong", 1, &rep);
        cr_expect_eq(rep.status, 200, "%s %s", open[i][0], open[i][1]);
        json_decref(j);
        service_reply_free(&rep);
    }
}

Test(service_auth, preflights_need_no_token)
{
    static const char *paths[] = {"/coefficients", "/vehicles", "/vehicles/abc",
                                  "/livez",        "/readyz",   "/metrics",
                                  "/openapi.yaml"};

    for (size_t i = 0; i < sizeof(paths) / sizeof(paths[0]); i++) {
        struct ph_http_reply rep;

        call_auth("OPTIONS", paths[i], NULL, 0, &rep);
        cr_expect_eq(rep.status, 204, "%s", paths[i]);
        cr_expect_neq(rep.allow[0], '\0');
        service_reply_free(&rep);
    }
}

Test(service_auth, protected_routes_without_a_token_are_401)
{
    for (size_t i = 0; i < NPROTECTED; i++) {
        struct ph_http_reply rep;
        json_t *j = call_auth(PROTECTED[i][0], PROTECTED[i][1], NULL, 0, &rep);

        expect_401(j, &rep, false, PROTECTED[i][1]);
        cr_expect_neq(rep.route, PH_ROUTE_NONE, "%s", PROTECTED[i][1]);
        json_decref(j);
        service_reply_free(&rep);
        /* Another scheme is no bearer credential: no error code. */
        j = call_auth(PROTECTED[i][0], PROTECTED[i][1],
                      "Basic dXNlcjpwYXNzd29yZA==", 1, &rep);
        expect_401(j, &rep, false, PROTECTED[i][1]);
        json_decref(j);
        service_reply_free(&rep);
    }
}

Test(service_auth, the_right_token_reaches_the_handler)
{
    /* POST /vehicles is 200: POST /coefficients cached the same car. */
    static const int want[] = {200, 200, 404, 404, 200, 200};
    static const char *const spellings[] = {
        "Bearer " TOKEN,     "bearer " TOKEN,       "BEARER " TOKEN,
        "Bearer     " TOKEN, " Bearer " TOKEN "  ", "Bearer\t" TOKEN};

    for (size_t s = 0; s < sizeof(spellings) / sizeof(spellings[0]); s++)
        for (size_t i = 0; i < NPROTECTED; i++) {
            struct ph_http_reply rep;
            json_t *j = call_auth(PROTECTED[i][0], PROTECTED[i][1],
                                  spellings[s], 1, &rep);

            cr_expect_eq(rep.status, want[i], "'%s' %s %s: %d", spellings[s],
                         PROTECTED[i][0], PROTECTED[i][1], rep.status);
            cr_expect_null(rep.www_authenticate);
            json_decref(j);
            service_reply_free(&rep);
        }
}

Test(service_auth, wrong_or_malformed_tokens_are_401_invalid_token)
{
    static const char *const bad[] = {
        "Bearer " TOKEN "x",
        "Bearer " TOKEN "=",
        "Bearer 0123456789abcdef-TOKEN_for.tests",  /* a prefix      */
        "Bearer 0123456789ABCDEF-TOKEN_for.tests~", /* another case  */
        "Bearer 0123456789abcdef-TOKEN_for.tests!", /* same length   */
        "Bearer",
        "Bearer ",
        "Bearer " TOKEN " " TOKEN,
        "Bearer \"" TOKEN "\"",
        "Bearer " TOKEN ",",
        "Bearer access_token=" TOKEN,
    };

    for (size_t b = 0; b < sizeof(bad) / sizeof(bad[0]); b++)
        for (size_t i = 0; i < NPROTECTED; i++) {
            struct ph_http_reply rep;
            json_t *j =
                call_auth(PROTECTED[i][0], PROTECTED[i][1], bad[b], 1, &rep);

            expect_401(j, &rep, true, bad[b]);
            json_decref(j);
            service_reply_free(&rep);
        }
}

Test(service_auth, two_authorization_headers_are_refused)
{
    struct ph_http_reply rep;
    json_t *j = call_auth("GET", "/openapi.yaml", "Bearer " TOKEN, 2, &rep);

    expect_401(j, &rep, true, "two headers");
    json_decref(j);
    service_reply_free(&rep);
}

/* 404 and 405 come first, as without a token: they are the same for every
 * client, and the contract documents 401 only where a handler waits. */
Test(service_auth, routing_answers_come_before_the_token)
{
    struct ph_http_reply rep;
    json_t *j = call_auth("GET", "/nope", NULL, 0, &rep);

    expect_problem(j, &rep, 404, "/problems/not-found");
    json_decref(j);
    service_reply_free(&rep);
    j = call_auth("GET", "/coefficients", NULL, 0, &rep);
    expect_problem(j, &rep, 405, "/problems/method-not-allowed");
    json_decref(j);
    service_reply_free(&rep);
    j = call_auth("POST", "/livez", NULL, 0, &rep);
    expect_problem(j, &rep, 405, "/problems/method-not-allowed");
    json_decref(j);
    service_reply_free(&rep);
}

/* routes_authorize alone, as the HTTP layer calls it before a body. */
Test(service_auth, authorize_decides_from_the_headers_alone)
{
    struct ph_http_request req = {.method = "POST", .path = "/coefficients"};
    struct ph_http_reply rep = {0};

    cr_expect(!routes_authorize(&asvc, &req, &rep));
    cr_expect_eq(rep.status, 401);
    cr_expect_eq(rep.route, PH_ROUTE_COEFFICIENTS);
    service_reply_free(&rep);
    req.authorization = "Bearer " TOKEN;
    req.authorizations = 1;
    cr_expect(routes_authorize(&asvc, &req, &rep));
    cr_expect_eq(rep.status, 0, "nothing is answered when it may go on");
    req.authorization = NULL;
    req.authorizations = 0;
    req.path = "/nope";
    cr_expect(routes_authorize(&asvc, &req, &rep), "404 is dispatch's");
    req.path = "/metrics";
    req.method = "GET";
    cr_expect(routes_authorize(&asvc, &req, &rep));
}

Test(service, only_a_post_to_a_post_route_takes_a_body)
{
    static const struct {
        const char *method, *path;
        bool takes;
    } cases[] = {
        {"POST", "/coefficients", true},  {"POST", "/vehicles", true},
        {"GET", "/coefficients", false},  {"OPTIONS", "/vehicles", false},
        {"POST", "/livez", false},        {"GET", "/livez", false},
        {"POST", "/vehicles/abc", false}, {"POST", "/nope", false},
        {"GET", "/openapi.yaml", false},
    };

    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        struct ph_http_request req = {.method = cases[i].method,
                                      .path = cases[i].path};

        cr_expect_eq(routes_takes_body(&req), cases[i].takes, "%s %s",
                     cases[i].method, cases[i].path);
    }
}

/* Without --auth-token-file an Authorization header changes nothing. */
Test(service, no_token_configured_ignores_authorization)
{
    struct ph_http_request req = {.method = "GET",
                                  .path = "/openapi.yaml",
                                  .authorization = "Bearer anything",
                                  .authorizations = 2};
    struct ph_http_reply rep = {0};

    routes_dispatch(&svc, &req, &rep);
    cr_expect_eq(rep.status, 200);
    cr_expect_null(rep.www_authenticate);
    service_reply_free(&rep);
}

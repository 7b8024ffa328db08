/*
 * test_auth: the real daemon started with --auth-token-file.  Every
 * protected operation without the token, or with a wrong one, is a 401
 * unauthorized problem with its WWW-Authenticate challenge (RFC 6750); the
 * token opens them all; /livez, /readyz, /metrics and every preflight stay
 * open; a body sent without the token is not read; 401s are counted in
 * /metrics; CORS lets a dashboard send the token; and the token never
 * appears in the daemon's stderr (the access log and the rest).
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "harness.h"

#define TOKEN "itTOKEN-7f3a9c1e0b2d4f6a8c0e2b4d6f8a0c1e_x.y~z+/=="
#define AUTH  "Authorization: Bearer " TOKEN
#define WRONG                                                                  \
    "Authorization: Bearer itTOKEN-7f3a9c1e0b2d4f6a8c0e2b4d6f8a0c1e_x.y~z+/="
#define CHALLENGE "Bearer realm=\"potholed\""
#define INVALID   "Bearer realm=\"potholed\", error=\"invalid_token\""
#define ORIGIN    "https://dash.example"

#define VEHICLE_PATH                                                           \
    "/vehicles/"                                                               \
    "9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf029f32987"

static char token_path[64];

/* True when s holds needle, without regard to case. */
static bool has_ci(const char *s, const char *needle)
{
    size_t n = strlen(needle);

    for (; *s; s++)
        if (strncasecmp(s, needle, n) == 0)
            return true;
    return false;
}

/* A token file of mode 0600, as SECURITY.md asks. */
static const char *token_file(void)
{
    FILE *f;
    int fd;

    snprintf(token_path, sizeof(token_path), "/tmp/potholed-token-XXXXXX");
    fd = mkstemp(token_path);
    cr_assert_geq(fd, 0);
    f = fdopen(fd, "w");
    cr_assert_not_null(f);
    cr_assert_geq(fprintf(f, "%s\n", TOKEN), 0);
    cr_assert_eq(fclose(f), 0);
    return token_path;
}

static void cleanup(void)
{
    hx_cleanup();
    if (token_path[0])
        unlink(token_path);
}

static void start(struct hx_daemon *d, const char *extra, const char *value)
{
    const char *path = token_file();

    if (extra != NULL)
        hx_start(d, HX_FLAGS("--auth-token-file", path, extra, value));
    else
        hx_start(d, HX_FLAGS("--auth-token-file", path));
}

/* The protected operations, with a body for the POSTs. */
struct op {
    const char *method, *path;
    bool post;
};

static const struct op PROTECTED[] = {
    {"POST", "/coefficients", true}, {"POST", "/vehicles", true},
    {"GET", VEHICLE_PATH, false},    {"HEAD", VEHICLE_PATH, false},
    {"GET", "/openapi.yaml", false}, {"HEAD", "/openapi.yaml", false},
};
#define NPROTECTED (sizeof(PROTECTED) / sizeof(PROTECTED[0]))

static char *coefficients_doc(void)
{
    return hx_dump_free(
        hx_request(hx_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20));
}

static char *vehicle_doc(void)
{
    return hx_dump_free(
        hx_vehicle_doc(hx_quarter_car(36000, 4000, 8e6, 2.4e7)));
}

/* Sends op with up to two extra headers (NULL for none). */
static void send_op(const struct hx_daemon *d, const struct op *op,
                    const char *h1, const char *h2, struct hx_resp *r)
{
    char *body = NULL;
    const char *hdrs[4];
    size_t n = 0;
    struct hx_req rq = {.method = op->method, .path = op->path};

    if (op->post) {
        body = strcmp(op->path, "/vehicles") == 0 ? vehicle_doc()
                                                  : coefficients_doc();
        rq.body = body;
        rq.len = strlen(body);
        hdrs[n++] = "Content-Type: application/json";
    }
    if (h1 != NULL)
        hdrs[n++] = h1;
    if (h2 != NULL)
        hdrs[n++] = h2;
    hdrs[n] = NULL;
    rq.headers = hdrs;
    hx_do(d, &rq, r);
    free(body);
}

static void assert_401(const struct hx_resp *r, const char *challenge,
                       const struct op *op)
{
    const char *v = hx_header(r, "WWW-Authenticate");

    cr_assert_eq(r->status, 401, "%s %s: %ld %.300s", op->method, op->path,
                 r->status, r->body);
    cr_assert_not_null(v, "%s %s: no WWW-Authenticate", op->method, op->path);
    cr_assert_str_eq(v, challenge, "%s %s", op->method, op->path);
    if (strcmp(op->method, "HEAD") != 0)
        hx_assert_problem(r, 401, "unauthorized");
}

Test(http_auth, no_token_or_a_wrong_one_is_401_with_a_challenge,
     .fini = cleanup, .timeout = 60)
{
    static const char *const wrong[] = {
        WRONG, "Authorization: Bearer " TOKEN "A", "Authorization: Bearer",
        "Authorization: Bearer " TOKEN " extra",
        "Authorization: bearer itTOKEN"};
    struct hx_daemon d;
    struct hx_resp r;

    start(&d, NULL, NULL);
    for (size_t i = 0; i < NPROTECTED; i++) {
        send_op(&d, &PROTECTED[i], NULL, NULL, &r);
        assert_401(&r, CHALLENGE, &PROTECTED[i]);
        hx_resp_free(&r);
        /* Another scheme is no bearer credential: no error code. */
        send_op(&d, &PROTECTED[i], "Authorization: Basic dXNlcjpwYXNz", NULL,
                &r);
        assert_401(&r, CHALLENGE, &PROTECTED[i]);
        hx_resp_free(&r);
        for (size_t w = 0; w < sizeof(wrong) / sizeof(wrong[0]); w++) {
            send_op(&d, &PROTECTED[i], wrong[w], NULL, &r);
            assert_401(&r, INVALID, &PROTECTED[i]);
            hx_resp_free(&r);
        }
        /* The right token and a second header: which one would count? */
        send_op(&d, &PROTECTED[i], AUTH, WRONG, &r);
        assert_401(&r, INVALID, &PROTECTED[i]);
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

Test(http_auth, the_token_opens_every_route, .fini = cleanup, .timeout = 60)
{
    static const char *const spellings[] = {
        AUTH, "Authorization: bearer " TOKEN, "Authorization: BEARER   " TOKEN};
    struct hx_daemon d;
    struct hx_resp r;
    size_t spec_len = 0;
    char *spec = hx_read_file("openapi.yaml", &spec_len);

    start(&d, NULL, NULL);
    for (size_t s = 0; s < sizeof(spellings) / sizeof(spellings[0]); s++) {
        const struct op vpost = {"POST", "/vehicles", true};
        const struct op cpost = {"POST", "/coefficients", true};
        const struct op vget = {"GET", VEHICLE_PATH, false};
        const struct op spec_get = {"GET", "/openapi.yaml", false};

        send_op(&d, &vpost, spellings[s], NULL, &r);
        cr_assert_eq(r.status, s == 0 ? 201 : 200, "%s: %ld %.300s",
                     spellings[s], r.status, r.body);
        cr_assert_null(hx_header(&r, "WWW-Authenticate"));
        hx_resp_free(&r);
        send_op(&d, &vget, spellings[s], NULL, &r);
        cr_assert_eq(r.status, 200, "%ld %.300s", r.status, r.body);
        hx_resp_free(&r);
        send_op(&d, &cpost, spellings[s], NULL, &r);
        cr_assert_eq(r.status, 200, "%ld %.300s", r.status, r.body);
        cr_assert_str_eq(json_string_value(hx_member(&r, "cache")), "hit");
        hx_resp_free(&r);
        send_op(&d, &spec_get, spellings[s], NULL, &r);
        cr_assert_eq(r.status, 200);
        cr_assert_eq(r.len, spec_len);
        cr_assert_eq(memcmp(r.body, spec, spec_len), 0);
        hx_resp_free(&r);
    }
    free(spec);
    hx_stop(&d, 10.0);
}

Test(http_auth, probes_metrics_and_preflights_stay_open, .fini = cleanup,
     .timeout = 60)
{
    static const char *const open[] = {"/livez", "/readyz", "/metrics"};
    struct hx_daemon d;
    struct hx_resp r;

    start(&d, NULL, NULL);
    for (size_t i = 0; i < 3; i++) {
        struct hx_req head = {.method = "HEAD", .path = open[i]};

        hx_get(&d, open[i], &r);
        cr_assert_eq(r.status, 200, "%s: %ld", open[i], r.status);
        cr_assert_null(hx_header(&r, "WWW-Authenticate"));
        hx_resp_free(&r);
        hx_do(&d, &head, &r);
        cr_assert_eq(r.status, 200, "HEAD %s: %ld", open[i], r.status);
        hx_resp_free(&r);
    }
    for (size_t i = 0; i < HX_NROUTES; i++) {
        struct hx_req rq = {.method = "OPTIONS", .path = HX_ROUTES[i].path};

        hx_do(&d, &rq, &r);
        cr_assert_eq(r.status, 204, "OPTIONS %s: %ld", HX_ROUTES[i].path,
                     r.status);
        cr_assert_str_eq(hx_header(&r, "Allow"), HX_ROUTES[i].allow);
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

/* A 401 without a body keeps the connection; 401s are counted by route. */
Test(http_auth, refusals_are_counted_and_keep_the_connection, .fini = cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct hx_req rq = {.method = "GET", .path = "/openapi.yaml"};
    CURL *curl;
    double before;

    start(&d, NULL, NULL);
    before = hx_scrape(&d, "potholed_requests_total{route=\"/openapi.yaml\","
                           "status=\"401\"}");
    cr_assert_eq(before, 0.0);
    curl = curl_easy_init();
    cr_assert_not_null(curl);
    for (int k = 0; k < 3; k++) {
        cr_assert(hx_http(curl, d.port, &rq, &r), "%s", r.error);
        cr_assert_eq(r.status, 401);
        cr_assert_eq(r.connects, k == 0 ? 1 : 0,
                     "request %d opened %ld connections", k, r.connects);
        cr_assert_null(hx_header(&r, "Connection"));
        hx_resp_free(&r);
    }
    curl_easy_cleanup(curl);
    cr_assert_eq(hx_scrape(&d,
                           "potholed_requests_total{route=\"/openapi.yaml\","
                           "status=\"401\"}"),
                 3.0);
    {
        const struct op post = {"POST", "/coefficients", true};

        send_op(&d, &post, WRONG, NULL, &r);
        cr_assert_eq(r.status, 401);
        hx_resp_free(&r);
    }
    cr_assert_eq(hx_scrape(&d,
                           "potholed_requests_total{route=\"/coefficients\","
                           "status=\"401\"}"),
                 1.0);
    hx_stop(&d, 10.0);
}

/*
 * Without the token a body is refused from the headers: a declared body
 * far over --max-body-bytes is a 401, not a 413, and a chunked body gets
 * its 401 before the first chunk is sent; the connection closes.  An
 * answer that does not depend on the body (404, 405, an open route, a
 * preflight) goes out before the body too, so that no client without the
 * token can make the daemon hold a body.
 */
Test(http_auth, a_body_without_the_token_is_not_read, .fini = cleanup,
     .timeout = 60)
{
    static const char *const heads[] = {
        "POST /coefficients HTTP/1.1\r\nHost: x\r\nContent-Type: "
        "application/json\r\nContent-Length: 900000000\r\n\r\n",
        "POST /vehicles HTTP/1.1\r\nHost: x\r\nContent-Type: "
        "application/json\r\nTransfer-Encoding: chunked\r\n\r\n",
        "GET /openapi.yaml HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\n\r\n",
        "POST /nope HTTP/1.1\r\nHost: x\r\nContent-Type: "
        "application/json\r\nContent-Length: 900000000\r\n\r\n",
        "POST /livez HTTP/1.1\r\nHost: x\r\nContent-Type: "
        "application/json\r\nContent-Length: 900000000\r\n\r\n",
        "GET /metrics HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: "
        "chunked\r\n\r\n",
        "OPTIONS /coefficients HTTP/1.1\r\nHost: x\r\nContent-Length: "
        "900000000\r\n\r\n"};
    static const long status[] = {401, 401, 401, 404, 405, 200, 204};
    struct hx_daemon d;

    start(&d, NULL, NULL);
    for (size_t i = 0; i < sizeof(heads) / sizeof(heads[0]); i++) {
        int fd = hx_connect(d.port);
        struct hx_resp r;
        size_t len;
        bool closed;
        char *buf;

        cr_assert_geq(fd, 0);
        hx_send_str(fd, heads[i]);
        /* Nothing of the body is sent: the answer must come all the same. */
        buf = hx_raw_read(fd, 5.0, 1, &len, &closed);
        cr_assert_neq(hx_parse_response(buf, len, closed, &r), 0,
                      "case %zu: no answer before the body: %s", i, buf);
        cr_assert_eq(r.status, status[i], "case %zu: %ld", i, r.status);
        if (status[i] == 401)
            cr_assert_str_eq(hx_header(&r, "WWW-Authenticate"), CHALLENGE);
        cr_assert_str_eq(hx_header(&r, "Connection"), "close");
        hx_resp_free(&r);
        free(buf);
        close(fd);
    }
    /* The HTTP layer counts its own 413s under "unknown". */
    cr_assert_eq(hx_scrape(&d, "potholed_requests_total{route=\"unknown\","
                               "status=\"413\"}"),
                 0.0);
    hx_stop(&d, 10.0);
}

Test(http_auth, cors_lets_a_dashboard_send_the_token, .fini = cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    struct hx_req pre = {.method = "OPTIONS",
                         .path = "/coefficients",
                         .headers =
                             HX_FLAGS("Origin: " ORIGIN,
                                      "Access-Control-Request-Method: POST",
                                      "Access-Control-Request-Headers: "
                                      "authorization, content-type")};
    const struct op post = {"POST", "/coefficients", true};
    const char *v;

    start(&d, "--cors-origin", ORIGIN);
    hx_do(&d, &pre, &r);
    cr_assert_eq(r.status, 204);
    v = hx_header(&r, "Access-Control-Allow-Headers");
    cr_assert(v != NULL && has_ci(v, "Authorization") &&
                  has_ci(v, "Content-Type"),
              "Allow-Headers %s", v);
    cr_assert_str_eq(hx_header(&r, "Access-Control-Allow-Origin"), ORIGIN);
    hx_resp_free(&r);
    /* The refusal is readable by the dashboard, challenge included. */
    send_op(&d, &post, "Origin: " ORIGIN, NULL, &r);
    cr_assert_eq(r.status, 401);
    cr_assert_str_eq(hx_header(&r, "Access-Control-Allow-Origin"), ORIGIN);
    v = hx_header(&r, "Access-Control-Expose-Headers");
    cr_assert(v != NULL && has_ci(v, "WWW-Authenticate"), "Expose-Headers %s",
              v);
    hx_resp_free(&r);
    send_op(&d, &post, "Origin: " ORIGIN, AUTH, &r);
    cr_assert_eq(r.status, 200, "%ld %.300s", r.status, r.body);
    cr_assert_str_eq(hx_header(&r, "Access-Control-Allow-Origin"), ORIGIN);
    hx_resp_free(&r);
    hx_stop(&d, 10.0);
}

/* Every request above, and the token in a query string, leave no trace of
 * it on stderr, in the JSON and in the text access log alike. */
Test(http_auth, the_token_never_reaches_the_log, .fini = cleanup, .timeout = 60)
{
    static const char *const formats[] = {"json", "text"};

    for (size_t f = 0; f < 2; f++) {
        struct hx_daemon d;
        struct hx_resp r;
        char *log;

        start(&d, "--log-format", formats[f]);
        for (size_t i = 0; i < NPROTECTED; i++) {
            send_op(&d, &PROTECTED[i], AUTH, NULL, &r);
            hx_resp_free(&r);
            send_op(&d, &PROTECTED[i], WRONG, NULL, &r);
            hx_resp_free(&r);
            send_op(&d, &PROTECTED[i], AUTH, WRONG, &r);
            hx_resp_free(&r);
        }
        hx_get(&d, "/livez?access_token=" TOKEN, &r);
        cr_assert_eq(r.status, 200);
        hx_resp_free(&r);
        hx_get(&d, "/openapi.yaml?access_token=" TOKEN, &r);
        cr_assert_eq(r.status, 401, "a token in the query is not accepted");
        hx_resp_free(&r);
        hx_stop(&d, 10.0);
        log = hx_log(&d);
        /* The log did record the requests: this is no empty file. */
        cr_assert(strstr(log, "/openapi.yaml") != NULL, "%s", log);
        cr_assert(strstr(log, "401") != NULL, "%s", log);
        cr_assert_null(strstr(log, "itTOKEN"), "%s log carries the token:\n%s",
                       formats[f], log);
        cr_assert_null(strstr(log, "7f3a9c1e0b2d"), "%s", log);
        free(log);
        unlink(token_path);
    }
}

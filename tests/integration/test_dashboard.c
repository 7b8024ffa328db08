/*
 * test_dashboard: the dashboard's routes and the CSV answers on the live
 * daemon, every response through hx_http (or logged from raw sockets) so
 * that the contract suite checks them against openapi.yaml: the page and
 * the files it names (as built in build/web), their cache headers, 304,
 * HEAD, 404 and 405, bad framing, both routes open with a token; and POST
 * /coefficients as text/csv: the header, the row count, every number equal
 * to the JSON answer's, q-values, two Accept lines, 406.
 */
#include <criterion/criterion.h>
#include <jansson.h>
#include <libgen.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"

#define HDR_JSON "Content-Type: application/json"

/* The /assets/ paths the page names, in order (at most max). */
static size_t asset_paths(const char *page, char paths[][96], size_t max)
{
    size_t n = 0;
    const char *p = page;

    while (n < max && (p = strstr(p, "\"/assets/")) != NULL) {
        size_t len = strcspn(p + 1, "\"");

        cr_assert_lt(len, 96);
        memcpy(paths[n], p + 1, len);
        paths[n][len] = '\0';
        n++;
        p += len + 1;
    }
    return n;
}

/* A file of the build directory (beside POTHOLED_BIN). */
static char *built_file(const char *rel, size_t *len)
{
    char bin[1024], path[1200];
    FILE *f;
    char *buf;
    long n;

    snprintf(bin, sizeof(bin), "%s", POTHOLED_BIN);
    snprintf(path, sizeof(path), "%s/%s", dirname(bin), rel);
    f = fopen(path, "rb");
    cr_assert_not_null(f, "no %s: was the dashboard built?", path);
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    rewind(f);
    buf = malloc((size_t)n + 1);
    cr_assert_eq(fread(buf, 1, (size_t)n, f), (size_t)n);
    buf[n] = '\0';
    fclose(f);
    *len = (size_t)n;
    return buf;
}

Test(dashboard_live, the_page_and_the_files_it_names, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    char paths[8][96], *page;
    size_t n, built_len;
    const char *csp;
    char *built;
    bool js = false, css = false;

    hx_start(&d, NULL);
    hx_get(&d, "/", &r);
    cr_assert_eq(r.status, 200);
    cr_assert_str_eq(r.content_type, "text/html; charset=utf-8");
    cr_assert_str_eq(hx_header(&r, "Cache-Control"), "no-cache");
    cr_assert_str_eq(hx_header(&r, "X-Content-Type-Options"), "nosniff");
    csp = hx_header(&r, "Content-Security-Policy");
    cr_assert_not_null(csp);
    cr_assert(strncmp(csp, "default-src 'self'; script-src 'self';", 38) == 0,
              "%s", csp);
    /* No inline script: every <script> has a src. */
    cr_assert_null(strstr(r.body, "<script>"));
    cr_assert_null(strstr(r.body, "http://"), "the page names another origin");
    cr_assert_null(strstr(r.body, "https://"), "the page names another origin");
    page = strdup(r.body);
    hx_resp_free(&r);

    n = asset_paths(page, paths, 8);
    cr_assert_eq(n, 3, "the page names %zu files: %s", n, page);
    for (size_t i = 0; i < n; i++) {
        const char *type;

        hx_get(&d, paths[i], &r);
        cr_assert_eq(r.status, 200, "%s: %ld", paths[i], r.status);
        cr_assert_str_eq(hx_header(&r, "Cache-Control"),
                         "public, max-age=31536000, immutable");
        cr_assert_not_null(hx_header(&r, "ETag"));
        type = r.content_type;
        if (strstr(paths[i], ".js") != NULL) {
            cr_assert_str_eq(type, "text/javascript; charset=utf-8");
            built = built_file("web/app.js", &built_len);
            cr_assert_eq(r.len, built_len);
            cr_assert(memcmp(r.body, built, built_len) == 0,
                      "%s is not build/web/app.js", paths[i]);
            free(built);
            js = true;
        } else if (strstr(paths[i], ".css") != NULL) {
            cr_assert_str_eq(type, "text/css; charset=utf-8");
            cr_assert_not_null(strstr(r.body, ".u-legend"),
                               "uPlot's styles are not in the bundle");
            css = true;
        } else {
            cr_assert_str_eq(type, "image/svg+xml");
        }
        hx_resp_free(&r);
    }
    cr_assert(js && css);
    free(page);
    hx_stop(&d, 10.0);
}

Test(dashboard_live, revalidation_head_404_and_405, .fini = hx_cleanup,
     .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp r;
    char etag[80], inm[100], paths[8][96];
    size_t n;

    hx_start(&d, NULL);
    hx_get(&d, "/", &r);
    snprintf(etag, sizeof(etag), "%s", hx_header(&r, "ETag"));
    n = asset_paths(r.body, paths, 8);
    hx_resp_free(&r);

    snprintf(inm, sizeof(inm), "If-None-Match: %s", etag);
    {
        struct hx_req rq = {
            .method = "GET", .path = "/", .headers = HX_FLAGS(inm)};

        hx_do(&d, &rq, &r);
        cr_assert_eq(r.status, 304);
        cr_assert_eq(r.len, 0);
        cr_assert_str_eq(hx_header(&r, "ETag"), etag);
        hx_resp_free(&r);
    }
    {
        struct hx_req rq = {.method = "GET",
                            .path = "/",
                            .headers = HX_FLAGS("If-None-Match: \"stale\"")};

        hx_do(&d, &rq, &r);
        cr_assert_eq(r.status, 200);
        hx_resp_free(&r);
    }
    cr_assert_gt(n, 0);
    {
        struct hx_req rq = {.method = "GET",
                            .path = paths[0],
                            .headers = HX_FLAGS("If-None-Match: *")};

        hx_do(&d, &rq, &r);
        cr_assert_eq(r.status, 304);
        hx_resp_free(&r);
    }
    {
        struct hx_req rq = {.method = "HEAD", .path = "/"};

        hx_do(&d, &rq, &r);
        cr_assert_eq(r.status, 200);
        cr_assert_eq(r.len, 0);
        cr_assert_not_null(hx_header(&r, "Content-Security-Policy"));
        hx_resp_free(&r);
    }
    hx_get(&d, "/assets/app.000000000000.js", &r);
    hx_assert_problem(&r, 404, "not-found");
    hx_resp_free(&r);
    hx_post_json(&d, "/", "{}", &r);
    hx_assert_problem(&r, 405, "method-not-allowed");
    cr_assert_str_eq(hx_header(&r, "Allow"), "GET, HEAD, OPTIONS");
    hx_resp_free(&r);
    {
        struct hx_req rq = {.method = "DELETE", .path = paths[0]};

        hx_do(&d, &rq, &r);
        hx_assert_problem(&r, 405, "method-not-allowed");
        hx_resp_free(&r);
    }
    hx_stop(&d, 10.0);
}

/* As test_smuggling does for the other routes: framing is refused before
 * routing, and openapi.yaml documents the 400 of every operation. */
Test(dashboard_live, bad_framing_is_refused, .fini = hx_cleanup, .timeout = 60)
{
    static const char *const targets[][2] = {
        {"GET", "/"},
        {"OPTIONS", "/"},
        {"GET", "/assets/app.000000000000.js"},
        {"OPTIONS", "/assets/app.000000000000.js"},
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
                 "%s %s HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 5\r\n"
                 "Transfer-Encoding: chunked\r\n\r\n0\r\n\r\n",
                 targets[i][0], targets[i][1]);
        hx_send_str(fd, req);
        raw = hx_raw_read(fd, 2.0, 0, &len, &closed);
        close(fd);
        cr_assert_gt(hx_parse_response(raw, len, true, &r), 0, "%s", raw);
        hx_contract_log(targets[i][0], targets[i][1], &r);
        hx_assert_problem(&r, 400, "bad-request");
        hx_resp_free(&r);
        free(raw);
    }
    hx_stop(&d, 10.0);
}

Test(dashboard_live, open_when_the_api_needs_a_token, .fini = hx_cleanup,
     .timeout = 60)
{
    char path[] = "/tmp/potholed-dash-token-XXXXXX";
    int fd = mkstemp(path);
    struct hx_daemon d;
    struct hx_resp r;
    char paths[8][96];

    cr_assert_geq(fd, 0);
    cr_assert_gt(write(fd, "dashboard-test-token-0123456789\n", 32), 0);
    close(fd);
    hx_start(&d, HX_FLAGS("--auth-token-file", path));
    unlink(path);
    hx_get(&d, "/", &r);
    cr_assert_eq(r.status, 200);
    cr_assert_eq(asset_paths(r.body, paths, 8), 3);
    hx_resp_free(&r);
    for (size_t i = 0; i < 3; i++) {
        hx_get(&d, paths[i], &r);
        cr_assert_eq(r.status, 200, "%s without a token: %ld", paths[i],
                     r.status);
        hx_resp_free(&r);
    }
    hx_get(&d, "/openapi.yaml", &r);
    hx_assert_problem(&r, 401, "unauthorized");
    hx_resp_free(&r);
    hx_stop(&d, 10.0);
}

/* ---- CSV ------------------------------------------------------------------
 */

static void post_accept(const struct hx_daemon *d, const char *body,
                        const char *const *headers, struct hx_resp *r)
{
    struct hx_req rq = {.method = "POST",
                        .path = "/coefficients",
                        .headers = headers,
                        .body = body,
                        .len = strlen(body)};

    hx_do(d, &rq, r);
}

/* The JSON value a CSV column holds at grid point k of sweep (NULL for an
 * empty cell), from its name "quantity hH cP [unit]". */
static json_t *json_cell(json_t *doc, const char *sweep, const char *name,
                         size_t k)
{
    json_t *curves = json_object_get(doc, "curves");
    char q[32];
    unsigned h = 0, p = 0;
    int got = sscanf(name, "%31s h%u c%u", q, &h, &p);

    if (strcmp(sweep, "point") == 0) {
        json_t *hm = json_array_get(json_object_get(doc, "harmonics"), h - 1);

        if (strcmp(q, "phi") == 0)
            return json_object_get(hm, "phi");
        if (strcmp(q, "alpha") == 0)
            return json_array_get(json_object_get(hm, "alpha"), p - 1);
        return json_array_get(json_object_get(hm, "coefficients"), p - 1);
    }
    cr_assert_geq(got, 2, "column %s", name);
    if (strcmp(sweep, "b_over_v") == 0) {
        if (strcmp(q, "phi") == 0)
            return json_array_get(
                json_array_get(json_object_get(curves, "phi"), h - 1), k);
        if (strcmp(q, "alpha") == 0)
            return NULL;
        return json_array_get(
            json_array_get(
                json_array_get(
                    json_object_get(curves, "coefficients_vs_b_over_v"), h - 1),
                p - 1),
            k);
    }
    if (strcmp(q, "phi") == 0)
        return NULL;
    return json_array_get(
        json_array_get(
            json_array_get(json_object_get(curves, strcmp(q, "alpha") == 0
                                                       ? "alpha"
                                                       : "coefficients_vs_"
                                                         "speed"),
                           h - 1),
            p - 1),
        k);
}

Test(dashboard_live, csv_holds_the_numbers_of_the_json_answer,
     .fini = hx_cleanup, .timeout = 60)
{
    struct hx_daemon d;
    struct hx_resp rj, rc;
    char *body = hx_read_file("examples/half-car.json", NULL);
    char *text, *line, *save = NULL;
    char *names[64];
    size_t ncols = 0, row = 0, k = 0, cells = 0;
    const char *last_sweep = "";

    hx_start(&d, NULL);
    hx_post_json(&d, "/coefficients", body, &rj);
    cr_assert_eq(rj.status, 200);
    post_accept(&d, body, HX_FLAGS(HDR_JSON, "Accept: text/csv"), &rc);
    cr_assert_eq(rc.status, 200, "%s", rc.body);
    cr_assert_str_eq(rc.content_type,
                     "text/csv; charset=utf-8; header=present");
    /* A large answer varies by Accept-Encoding too (it could have been
     * gzip). */
    cr_assert(strcmp(hx_header(&rc, "Vary"), "Accept, Accept-Encoding") == 0 ||
                  strcmp(hx_header(&rc, "Vary"), "Accept") == 0,
              "%s", hx_header(&rc, "Vary"));
    cr_assert(strcmp(hx_header(&rj, "Vary"), "Accept, Accept-Encoding") == 0 ||
                  strcmp(hx_header(&rj, "Vary"), "Accept") == 0,
              "%s", hx_header(&rj, "Vary"));

    text = strdup(rc.body);
    for (line = strtok_r(text, "\n", &save); line != NULL;
         line = strtok_r(NULL, "\n", &save), row++) {
        char *cell, *cs = NULL;
        size_t c = 0;
        const char *sweep = NULL;

        cr_assert(line[strlen(line) - 1] == '\r', "row %zu without CR", row);
        line[strlen(line) - 1] = '\0';
        if (row == 0) {
            for (cell = strtok_r(line, ",", &cs); cell && ncols < 64;
                 cell = strtok_r(NULL, ",", &cs))
                names[ncols++] = strdup(cell);
            continue;
        }
        /* strsep keeps the empty cells. */
        cs = line;
        while ((cell = strsep(&cs, ",")) != NULL) {
            if (c == 0) {
                sweep = cell;
                if (strcmp(sweep, last_sweep) != 0)
                    k = 0;
                last_sweep = sweep;
            } else if (c >= 3) {
                json_t *want = json_cell(rj.json, sweep, names[c], k);

                if (want == NULL)
                    cr_assert_str_empty(cell, "row %zu %s: %s", row, names[c],
                                        cell);
                else {
                    cr_assert_eq(strtod(cell, NULL), json_number_value(want),
                                 "row %zu %s: %s, JSON %.17g", row, names[c],
                                 cell, json_number_value(want));
                    cells++;
                }
            }
            c++;
        }
        cr_assert_eq(c, ncols, "row %zu has %zu cells, the header %zu", row, c,
                     ncols);
        last_sweep = strcmp(sweep, "point") == 0 ? "point" : last_sweep;
        k++;
    }
    cr_assert_eq(row, 1 + 1 + 200 + 200);
    cr_assert_eq(ncols, 3 + 3 + 2 * 3 * 2);
    /* point: 15 cells; b/v: phi 3 + coef 6; speed: alpha 6 + coef 6. */
    cr_assert_eq(cells, 15 + 200 * 9 + 200 * 12);
    for (size_t c = 0; c < ncols; c++)
        free(names[c]);
    free(text);
    free(body);
    hx_resp_free(&rj);
    hx_resp_free(&rc);
    hx_stop(&d, 10.0);
}

Test(dashboard_live, accept_is_negotiated, .fini = hx_cleanup, .timeout = 60)
{
    const struct {
        const char *const *headers;
        long status;
        const char *type;
    } cases[] = {
        {HX_FLAGS(HDR_JSON), 200, "application/json"},
        {HX_FLAGS(HDR_JSON, "Accept: */*"), 200, "application/json"},
        {HX_FLAGS(HDR_JSON, "Accept: text/*"), 200, "text/csv"},
        {HX_FLAGS(HDR_JSON, "Accept: application/json;q=0.5, text/csv"), 200,
         "text/csv"},
        {HX_FLAGS(HDR_JSON, "Accept: text/csv;q=0.4, application/json"), 200,
         "application/json"},
        {HX_FLAGS(HDR_JSON, "Accept: text/csv;q=0, */*"), 200,
         "application/json"},
        /* Two field lines are one list (RFC 9110 section 5.3). */
        {HX_FLAGS(HDR_JSON, "Accept: application/xml",
                  "Accept: text/csv;q=0.2"),
         200, "text/csv"},
        {HX_FLAGS(HDR_JSON, "Accept: application/xml"), 406,
         "application/problem+json"},
        {HX_FLAGS(HDR_JSON, "Accept: application/json;q=0, text/csv;q=0"), 406,
         "application/problem+json"},
    };
    struct hx_daemon d;
    char *body = hx_dump_free(
        hx_request(hx_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20));

    hx_start(&d, NULL);
    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        struct hx_resp r;

        post_accept(&d, body, cases[i].headers, &r);
        cr_assert_eq(r.status, cases[i].status, "case %zu: %ld %s", i, r.status,
                     r.body);
        cr_assert(
            strncmp(r.content_type, cases[i].type, strlen(cases[i].type)) == 0,
            "case %zu: %s", i, r.content_type);
        cr_assert_str_eq(hx_header(&r, "Vary"), "Accept");
        if (r.status == 406)
            hx_assert_problem(&r, 406, "not-acceptable");
        hx_resp_free(&r);
    }
    free(body);
    hx_stop(&d, 10.0);
}

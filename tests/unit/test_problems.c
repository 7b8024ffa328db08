/*
 * test_problems: a problem document tells the client what is wrong with
 * its request and nothing about the daemon: no file path, no source
 * location, no address, no library internals.  A table of bad requests
 * (malformed JSON of every kind jansson reports, format directives and
 * path-like text in member names and values, wrong types, refused
 * vehicles, exceeded limits, bad routes and media types) goes through
 * routes_dispatch, as the HTTP layer sends it, and every answer is
 * checked:
 *
 * - it is a 4xx application/problem+json document of exactly the RFC 9457
 *   members, its type a /problems/<slug>;
 * - every errors[].pointer is an RFC 6901 pointer into the request
 *   document: it, or (for a missing member) its parent, resolves there;
 * - the detail and every message hold no internal pattern (src/, .c:,
 *   0x followed by an address, (nil), an absolute file path ...), and
 *   every word with a slash in them is a route, a JSON pointer into the
 *   document, a unit such as m/s, or the client's own bytes echoed back.
 *
 * JSON pointers such as /vehicle/mass are expected: they name the member
 * at fault.
 */
#include <criterion/criterion.h>
#include <ctype.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "server/message.h"
#include "server/service.h"

static struct ph_service svc;

static void setup(void)
{
    struct ph_config cfg;

    config_defaults(&cfg);
    cfg.cache_entries = 4;
    cfg.limits.max_curve_values = 1000; /* so that a curve can exceed it */
    cr_assert_eq(service_init(&svc, &cfg, "openapi: 3.1.0\n", 15), PH_OK);
}

static void teardown(void)
{
    service_free(&svc);
}

TestSuite(problems, .init = setup, .fini = teardown);

#define QC_VEHICLE                                                             \
    "{\"model\": \"quarter_car\", \"sprung_mass\": 36000, "                    \
    "\"unsprung_mass\": 4000, \"suspension_stiffness\": 8e6, "                 \
    "\"tire_stiffness\": 2.4e7}"
#define COSINE "{\"shape\": \"cosine\", \"depth\": 0.01, \"width\": 1.2}"
#define REQ(extra)                                                             \
    "{\"vehicle\": " QC_VEHICLE ", \"irregularity\": " COSINE                  \
    ", \"speed\": 20" extra "}"

struct bad {
    const char *method, *path, *ctype;
    const char *body;
    size_t len; /* 0: strlen(body) */
};

#define JSON "application/json"

static const struct bad BAD[] = {
    /* Malformed JSON: each jansson message class. */
    {"POST", "/coefficients", JSON, "", 0},
    {"POST", "/coefficients", JSON, "{", 0},
    {"POST", "/coefficients", JSON, "{\"speed\": }", 0},
    {"POST", "/coefficients", JSON, "{\"speed\" 20}", 0},
    {"POST", "/coefficients", JSON, "[1, 2", 0},
    {"POST", "/coefficients", JSON, "\"unterminated", 0},
    {"POST", "/coefficients", JSON, "{\"a\": nul}", 0},
    {"POST", "/coefficients", JSON, "{\"a\": 1} trailing", 0},
    {"POST", "/coefficients", JSON, "{\"a\": 1, \"a\": 2}", 0},
    {"POST", "/coefficients", JSON, "{\"a\": \"\xff\"}", 0},
    {"POST", "/coefficients", JSON, "{\"a\": \"\xc3\x28\"}", 0},
    {"POST", "/coefficients", JSON, "\xef\xbb\xbf{}", 0},
    {"POST", "/coefficients", JSON, "{\"a\": \"x\x01y\"}", 0},
    {"POST", "/coefficients", JSON, "{\"a\": \"\\ud800\"}", 0},
    {"POST", "/coefficients", JSON, "{\"a\": \"\\u0000\"}", 0},
    {"POST", "/coefficients", JSON, "{\"a\": \"\\q\"}", 0},
    {"POST", "/coefficients", JSON, "{\"a\": 1}\0{\"b\": 2}", 17},
    {"POST", "/coefficients", JSON, "{\"speed\": 1e99999}", 0},
    {"POST", "/coefficients", JSON, "{\"speed\": -1e99999}", 0},
    {"POST", "/coefficients", JSON, "{\"speed\": 99999999999999999999999}", 0},
    {"POST", "/coefficients", JSON, "{\"speed\": 0x10}", 0},
    {"POST", "/coefficients", JSON, "{\"speed\": NaN}", 0},
    {"POST", "/coefficients", JSON, "{'speed': 1}", 0},
    {"POST", "/coefficients", JSON, "{\"a\": /usr}", 0},
    /* Not an object, and the wrong types. */
    {"POST", "/coefficients", JSON, "[]", 0},
    {"POST", "/coefficients", JSON, "42", 0},
    {"POST", "/coefficients", JSON, "null", 0},
    {"POST", "/coefficients", JSON, "{}", 0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": \"%p%p%p%s%n\", \"irregularity\": 1, \"speed\": \"x\"}", 0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": {\"model\": \"%p%s%n\"}, \"irregularity\": " COSINE
     ", \"speed\": 20}",
     0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": {\"model\": \"../../src/json/codec.c\"}, \"irregularity\": "
     "{\"shape\": \"/etc/passwd\"}, \"speed\": 20}",
     0},
    /* Member names that look like directives, paths or pointers. */
    {"POST", "/coefficients", JSON, REQ(", \"%p%p%p%p\": 1, \"%s%s%n\": 2"), 0},
    {"POST", "/coefficients", JSON,
     REQ(", \"../../src/engine/engine.c:42\": 1, \"/proc/self/maps\": 2, "
         "\"~0~1a/b\": 3"),
     0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": {\"model\": \"quarter_car\", \"%p\": 1, \"sprung_mass\": "
     "36000, \"unsprung_mass\": 4000, \"suspension_stiffness\": 8e6, "
     "\"tire_stiffness\": 2.4e7}, \"irregularity\": " COSINE ", \"speed\": 20}",
     0},
    /* Out-of-range and refused values. */
    {"POST", "/coefficients", JSON, REQ(", \"frequency_tolerance\": -1"), 0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": " QC_VEHICLE ", \"irregularity\": " COSINE
     ", \"speed\": 1e300}",
     0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": {\"model\": \"quarter_car\", \"sprung_mass\": -1, "
     "\"unsprung_mass\": 1e31, \"suspension_stiffness\": 0, "
     "\"tire_stiffness\": \"stiff\"}, \"irregularity\": {\"shape\": "
     "\"cosine\", \"depth\": 0, \"width\": -1, \"offset\": -2}, \"speed\": "
     "0}",
     0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": " QC_VEHICLE ", \"irregularity\": {\"shape\": "
     "\"profile\", \"x\": [0, 2, 1], \"elevation\": [0, 1]}, \"speed\": 20}",
     0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": " QC_VEHICLE ", \"irregularity\": {\"shape\": "
     "\"profile\", \"x\": [0, 1, 2], \"elevation\": [0, 1, 1]}, \"speed\": "
     "20}",
     0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": {\"model\": \"matrices\", \"mass\": [[1, 2], [3, 4]], "
     "\"free_stiffness\": [[0, 0], [0, 0]], \"sensor\": [[0, 1]], "
     "\"contact_stiffness\": [[1]], \"contact_positions\": [0]}, "
     "\"irregularity\": " COSINE ", \"speed\": 10}",
     0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": {\"model\": \"matrices\", \"mass\": [[1, 0], [0, -1]], "
     "\"free_stiffness\": [[0, 0], [0, 0]], \"sensor\": [[0, 1]], "
     "\"contact_stiffness\": [[1]], \"contact_positions\": [0]}, "
     "\"irregularity\": " COSINE ", \"speed\": 10}",
     0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": {\"model\": \"matrices\", \"mass\": [[1, 0], [0, 1]], "
     "\"free_stiffness\": [[0, 0], [0, 0]], \"sensor\": [[0, 1, 2]], "
     "\"contact_stiffness\": [[1]], \"contact_positions\": [0], "
     "\"gravity_dofs\": [1]}, \"irregularity\": " COSINE ", \"speed\": 10}",
     0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": {\"model\": \"rigid_body\", \"mass\": 1000, "
     "\"pitch_inertia\": 1000, \"axles\": [{\"position\": 1, "
     "\"unsprung_mass\": 100, \"suspension_stiffness\": 1e5, "
     "\"tire_stiffness\": 1e6}]}, \"irregularity\": " COSINE ", \"speed\": 10}",
     0},
    /* Limits. */
    {"POST", "/coefficients", JSON,
     REQ(", \"curves\": {\"speed\": {\"min\": 1, \"max\": 2, \"points\": "
         "1000000000}}"),
     0},
    {"POST", "/coefficients", JSON,
     REQ(", \"curves\": {\"b_over_v\": {\"min\": 0.01, \"max\": 1, "
         "\"points\": 99999}, \"speed\": {\"min\": 1, \"max\": 30, "
         "\"points\": 99999}}"),
     0},
    {"POST", "/coefficients", JSON,
     REQ(", \"curves\": {\"b_over_v\": {\"min\": 2, \"max\": 1, "
         "\"points\": 2.0}}"),
     0},
    /* The cache and the vehicle id. */
    {"POST", "/coefficients", JSON,
     "{\"vehicle_id\": \"%p%p\", \"irregularity\": " COSINE ", \"speed\": 20}",
     0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle_id\": \"00000000000000000000000000000000000000000000000000000"
     "00000000000\", \"irregularity\": " COSINE ", \"speed\": 20}",
     0},
    {"POST", "/coefficients", JSON,
     "{\"vehicle\": " QC_VEHICLE ", \"vehicle_id\": \"x\", \"irregularity\": "
     "" COSINE ", \"speed\": 20}",
     0},
    {"POST", "/vehicles", JSON, "{\"vehicle\": {\"model\": \"%n%n\"}}", 0},
    {"POST", "/vehicles", JSON, "{\"vehicle\": " QC_VEHICLE ", \"x\": 1}", 0},
    {"POST", "/vehicles", JSON, "{\"car\": " QC_VEHICLE "}", 0},
    {"GET", "/vehicles/%p%p%p%p", NULL, NULL, 0},
    {"GET",
     "/vehicles/0000000000000000000000000000000000000000000000000000000"
     "000000000",
     NULL, NULL, 0},
    /* Routing and media types. */
    {"GET", "/%p%p%p%s%n", NULL, NULL, 0},
    {"GET", "/nope", NULL, NULL, 0},
    {"DELETE", "/coefficients", NULL, NULL, 0},
    {"PUT", "/vehicles/%p", NULL, NULL, 0},
    {"POST", "/livez", JSON, "{}", 0},
    {"POST", "/coefficients", "text/%p%s", REQ(""), 0},
    {"POST", "/coefficients", NULL, REQ(""), 0},
};
#define NBAD (sizeof(BAD) / sizeof(BAD[0]))

/* ---- JSON Pointers (RFC 6901) ------------------------------------------- */

static bool pointer_syntax(const char *p)
{
    if (*p == '\0')
        return true;
    if (*p != '/')
        return false;
    for (; *p; p++)
        if (*p == '~' && p[1] != '0' && p[1] != '1')
            return false;
    return true;
}

/* The value p names in root, or NULL. */
static json_t *resolve(json_t *root, const char *p)
{
    json_t *v = root;

    while (v != NULL && *p == '/') {
        char key[512];
        size_t k = 0;

        for (p++; *p && *p != '/' && k + 1 < sizeof(key); p++) {
            if (*p == '~') {
                key[k++] = p[1] == '0' ? '~' : '/';
                p++;
            } else {
                key[k++] = *p;
            }
        }
        key[k] = '\0';
        if (json_is_object(v)) {
            v = json_object_get(v, key);
        } else if (json_is_array(v)) {
            char *end;
            unsigned long i = strtoul(key, &end, 10);

            v = *end == '\0' && k > 0 ? json_array_get(v, i) : NULL;
        } else {
            v = NULL;
        }
    }
    return *p == '\0' ? v : NULL;
}

/* p, or its parent (a missing member), resolves in root. */
static bool points_into(json_t *root, const char *p)
{
    char parent[PH_PROBLEM_POINTER_LEN];
    const char *slash = strrchr(p, '/');

    if (resolve(root, p) != NULL)
        return true;
    if (slash == NULL)
        return false;
    snprintf(parent, sizeof(parent), "%.*s", (int)(slash - p), p);
    return resolve(root, parent) != NULL;
}

/* ---- the scan --------------------------------------------------------- */

/* Text that only the daemon's insides could put in a document. */
static const char *const INTERNAL[] = {
    "src/",   "include/", "build/",  "tests/", ".c:",   ".h:",
    ".so",    "(nil)",    "/usr/",   "/home/", "/tmp/", "/work/",
    "/proc/", "/lib",     "/etc/",   "/var/",  "/root", "/opt/",
    "/dev/",  "__",       "jansson", "json_",  "JSON_", "MHD_",
    "LAPACK", "lapack",   "dsygv",   "dpotr",  "errno"};

/* Words with a slash the daemon writes on purpose: routes and units. */
static const char *const ALLOWED[] = {
    "/coefficients", "/vehicles",       "/vehicles/{id}", "/openapi.yaml",
    "/livez",        "/readyz",         "/metrics",       "m/s",
    "b/v",           "application/json"};

/* "0x" followed by five or more hex digits reads as an address. */
static const char *address_in(const char *s)
{
    for (const char *p = strstr(s, "0x"); p != NULL; p = strstr(p + 1, "0x")) {
        size_t n = 0;

        while (isxdigit((unsigned char)p[2 + n]))
            n++;
        if (n >= 5)
            return p;
    }
    return NULL;
}

static bool echoed(const char *word, size_t n, const struct bad *b)
{
    size_t blen = b->body ? (b->len ? b->len : strlen(b->body)) : 0;

    if (n == 0)
        return true;
    for (size_t i = 0; i + n <= blen; i++)
        if (memcmp(b->body + i, word, n) == 0)
            return true;
    return strstr(b->path, word) != NULL &&
           strncmp(strstr(b->path, word), word, n) == 0;
}

/*
 * Fails the test when text (a detail or a message of case i) holds an
 * internal pattern, or a word with a slash that is neither a route, a
 * unit, a pointer into the document, nor an echo of the client's bytes.
 */
static void scan(const char *text, json_t *doc, const struct bad *b, size_t i)
{
    const char *p = text;

    for (size_t k = 0; k < sizeof(INTERNAL) / sizeof(INTERNAL[0]); k++)
        cr_expect(strstr(text, INTERNAL[k]) == NULL,
                  "case %zu (%s %s): '%s' in \"%s\"", i, b->method, b->path,
                  INTERNAL[k], text);
    cr_expect(address_in(text) == NULL, "case %zu: an address in \"%s\"", i,
              text);
    while (*p) {
        size_t n = strcspn(p, " \t\n,;()'\"");
        char word[256];
        bool ok = false;

        if (n == 0) {
            p++;
            continue;
        }
        snprintf(word, sizeof(word), "%.*s", (int)n, p);
        /* A sentence's full stop or colon is not part of the word. */
        while (strlen(word) > 1 && strchr(".:", word[strlen(word) - 1]))
            word[strlen(word) - 1] = '\0';
        if (strchr(word, '/') == NULL)
            ok = true;
        for (size_t k = 0; !ok && k < sizeof(ALLOWED) / sizeof(ALLOWED[0]); k++)
            ok = strcmp(word, ALLOWED[k]) == 0;
        if (!ok && word[0] == '/' && doc != NULL)
            ok = pointer_syntax(word) && points_into(doc, word);
        if (!ok)
            ok = echoed(word, strlen(word), b);
        cr_expect(ok, "case %zu (%s %s): '%s' in \"%s\"", i, b->method, b->path,
                  word, text);
        p += n;
    }
}

static void check(size_t i, const struct bad *b)
{
    struct ph_http_request req = {
        .method = b->method,
        .path = b->path,
        .content_type = b->ctype,
        .body = b->body,
        .body_len = b->body ? (b->len ? b->len : strlen(b->body)) : 0};
    struct ph_http_reply rep = {0};
    const char *text, *detail, *type;
    json_t *j, *doc = NULL, *errors, *item;
    json_error_t err;
    size_t k;

    routes_dispatch(&svc, &req, &rep);
    text = rep.static_body ? rep.static_body : rep.body;
    cr_assert(rep.status >= 400 && rep.status < 500,
              "case %zu (%s %s): status %d", i, b->method, b->path, rep.status);
    cr_assert_str_eq(rep.content_type, "application/problem+json", "case %zu",
                     i);
    j = json_loadb(text, rep.len, JSON_REJECT_DUPLICATES, &err);
    cr_assert_not_null(j, "case %zu: %s", i, err.text);
    cr_expect_eq(json_object_size(j), 5, "case %zu: %.*s", i, (int)rep.len,
                 text);
    type = json_string_value(json_object_get(j, "type"));
    cr_assert_not_null(type);
    cr_expect_eq(strncmp(type, "/problems/", 10), 0, "%s", type);
    cr_expect_eq(strspn(type + 10, "abcdefghijklmnopqrstuvwxyz-"),
                 strlen(type + 10), "%s", type);
    cr_expect_eq(json_integer_value(json_object_get(j, "status")), rep.status);
    if (b->body != NULL)
        doc = json_loadb(b->body, b->len ? b->len : strlen(b->body),
                         JSON_DECODE_ANY, NULL);

    detail = json_string_value(json_object_get(j, "detail"));
    cr_assert_not_null(detail);
    errors = json_object_get(j, "errors");
    cr_assert(json_is_array(errors));
    json_array_foreach(errors, k, item)
    {
        const char *ptr = json_string_value(json_object_get(item, "pointer"));
        const char *msg = json_string_value(json_object_get(item, "message"));

        cr_assert(ptr != NULL && msg != NULL, "case %zu", i);
        cr_expect(pointer_syntax(ptr), "case %zu: pointer '%s'", i, ptr);
        if (doc != NULL)
            cr_expect(points_into(doc, ptr),
                      "case %zu: '%s' names nothing of the request", i, ptr);
        scan(msg, doc, b, i);
        /* The detail starts with the first member's pointer. */
        if (k == 0 && ptr[0] != '\0' && strncmp(detail, ptr, strlen(ptr)) == 0)
            detail += strlen(ptr);
    }
    scan(detail, doc, b, i);
    json_decref(doc);
    json_decref(j);
    service_reply_free(&rep);
}

Test(problems, bad_requests_get_documents_without_internal_detail,
     .timeout = 60)
{
    for (size_t i = 0; i < NBAD; i++)
        check(i, &BAD[i]);
}

/* Generated cases: nesting past jansson's depth limit, and a member name
 * longer than a pointer can hold. */
Test(problems, deep_nesting_and_long_names, .timeout = 60)
{
    static char deep[2 * 5000 + 1], longname[2048];
    struct bad b = {"POST", "/coefficients", JSON, deep, 0};

    memset(deep, '[', 5000);
    memset(deep + 5000, ']', 5000);
    check(0, &b);
    snprintf(longname, sizeof(longname),
             "{\"vehicle\": {\"model\": \"quarter_car\", \"%0600d\": 1, "
             "\"sprung_mass\": 36000, \"unsprung_mass\": 4000, "
             "\"suspension_stiffness\": 8e6, \"tire_stiffness\": 2.4e7}, "
             "\"irregularity\": " COSINE ", \"speed\": 20}",
             7);
    b.body = longname;
    check(1, &b);
}

/*
 * test_fuzz_regressions: every finding of the fuzz targets (tests/fuzz,
 * make fuzz), reduced to the input that showed it and kept here so that it
 * stays fixed.  Each test names the target that found it and what went
 * wrong; the inputs are written byte for byte.
 */
#include <criterion/criterion.h>
#include <jansson.h>
#include <string.h>

#include "server/message.h"
#include "server/service.h"
#include "json/codec.h"

/* Parses a problem document (NUL-terminated s of len bytes) and checks
 * its status and type. */
static void expect_problem_doc(const char *s, size_t len, int status,
                               const char *type)
{
    json_error_t err;
    json_t *j;

    cr_assert_not_null(s, "the problem document could not be encoded");
    j = json_loadb(s, len, JSON_REJECT_DUPLICATES, &err);
    cr_assert_not_null(j, "not JSON: %s: %s", err.text, s);
    cr_expect_eq(json_integer_value(json_object_get(j, "status")), status, "%s",
                 s);
    cr_expect_str_eq(json_string_value(json_object_get(j, "type")), type);
    cr_expect(json_is_string(json_object_get(j, "detail")));
    json_decref(j);
}

/*
 * fuzz_document: a document that does not parse, whose bytes near the
 * error are not UTF-8 (an invalid escape "\" followed by 0xDB 0xA4 0x16).
 * jansson quotes those bytes in its error text, the detail carried them,
 * and the problem document could not be encoded: the daemon answered 500
 * out-of-memory and the command exited 1 instead of a 400 malformed-json.
 */
static const char BAD_UTF8_NEAR_ERROR[] =
    "{\"vehicle\": {\"model\": \"maB)\\\xdb\xa4\x16\x08\xe6, \"wi\": 1}, "
    "\"eerices0}";

Test(fuzz_regressions, malformed_json_with_invalid_utf8_is_400)
{
    struct ph_limits lim;
    struct ph_request req;
    struct ph_problem pb;
    size_t len = 0;
    char *doc;

    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_request(BAD_UTF8_NEAR_ERROR,
                                      sizeof(BAD_UTF8_NEAR_ERROR) - 1, &lim,
                                      true, &req, &pb),
                 PH_E_JSON_SYNTAX);
    doc = codec_encode_problem(&pb, &len);
    expect_problem_doc(doc, len, 400, "/problems/malformed-json");
    free(doc);
}

Test(fuzz_regressions, malformed_json_with_invalid_utf8_through_the_routes)
{
    struct ph_config cfg;
    struct ph_service svc;
    const char *paths[] = {"/coefficients", "/vehicles"};

    config_defaults(&cfg);
    cr_assert_eq(service_init(&svc, &cfg, "openapi: 3.1.0\n", 15), PH_OK);
    for (size_t i = 0; i < 2; i++) {
        struct ph_http_request req = {.method = "POST",
                                      .path = paths[i],
                                      .content_type = "application/json",
                                      .body = BAD_UTF8_NEAR_ERROR,
                                      .body_len =
                                          sizeof(BAD_UTF8_NEAR_ERROR) - 1};
        struct ph_http_reply rep = {0};

        routes_dispatch(&svc, &req, &rep);
        cr_expect_eq(rep.status, 400, "%s: %d", paths[i], rep.status);
        cr_expect_str_eq(rep.content_type, "application/problem+json");
        expect_problem_doc(rep.static_body ? rep.static_body : rep.body,
                           rep.len, 400, "/problems/malformed-json");
        service_reply_free(&rep);
    }
    service_free(&svc);
}

/* The encoder's side of the same finding: any detail, pointer or message,
 * whatever bytes it holds, encodes, and every byte that is not part of a
 * well-formed UTF-8 sequence is replaced, not dropped silently. */
Test(fuzz_regressions, problem_with_invalid_utf8_anywhere_encodes)
{
    static const char *const BAD[] = {
        "\xdb\xa4\x16",     /* a lead byte with one continuation */
        "a\x80z",           /* a lone continuation byte */
        "\xc0\xaf",         /* an overlong '/' */
        "\xed\xa0\x80",     /* a UTF-16 surrogate */
        "\xf4\x90\x80\x80", /* past U+10FFFF */
        "\xff\xfe",         /* never UTF-8 */
    };

    for (size_t i = 0; i < sizeof(BAD) / sizeof(BAD[0]); i++) {
        struct ph_problem pb;
        json_t *j, *it;
        size_t len = 0;
        char *doc;

        error_problem_init(&pb);
        error_fail(&pb, PH_E_INVALID, BAD[i], "near '%s' here", BAD[i]);
        doc = codec_encode_problem(&pb, &len);
        expect_problem_doc(doc, len, 422, "/problems/invalid-request");
        j = json_loads(doc, 0, NULL);
        cr_assert_not_null(j);
        cr_expect(strstr(json_string_value(json_object_get(j, "detail")),
                         "here") != NULL,
                  "the rest of the detail was lost: %s", doc);
        it = json_array_get(json_object_get(j, "errors"), 0);
        cr_expect(json_is_string(json_object_get(it, "pointer")), "%s", doc);
        json_decref(j);
        free(doc);
    }
}

/*
 * The same defect reached from the URL (found while fixing the one above,
 * not by a fuzzer): libmicrohttpd decodes %FF in a
 * path to the byte 0xFF, and the 404 detail quotes the path, so an unknown
 * path that is not UTF-8 was answered 500 instead of 404.
 */
Test(fuzz_regressions, unknown_path_that_is_not_utf8_is_404)
{
    static const char *const PATHS[] = {"/\xff", "/vehicles/\xc3",
                                        "/a\xed\xa0\x80z"};
    struct ph_config cfg;
    struct ph_service svc;

    config_defaults(&cfg);
    cr_assert_eq(service_init(&svc, &cfg, "openapi: 3.1.0\n", 15), PH_OK);
    for (size_t i = 0; i < sizeof(PATHS) / sizeof(PATHS[0]); i++) {
        struct ph_http_request req = {.method = "GET", .path = PATHS[i]};
        struct ph_http_reply rep = {0};

        routes_dispatch(&svc, &req, &rep);
        cr_expect_eq(rep.status, 404, "path %zu: %d", i, rep.status);
        expect_problem_doc(
            rep.static_body ? rep.static_body : rep.body, rep.len, 404,
            i == 1 ? "/problems/unknown-vehicle" : "/problems/not-found");
        service_reply_free(&rep);
    }
    service_free(&svc);
}

/*
 * Found by fuzz_document on the merged tree: a sprung mass of 1e-320 (a
 * subnormal, positive and finite, so valid as a number) made M so badly
 * conditioned that dsygvd failed to converge, and the client got a 500.
 * Masses out of proportion are the client's to fix: 422, with the member.
 */
Test(fuzz_regressions, a_mass_matrix_out_of_proportion_is_a_422)
{
    static const char DOC[] =
        "{\"vehicle\":{\"model\":\"rigid_body\",\"mass\":1e-320,"
        "\"pitch_inertia\":144000,\"axles\":[{\"position\":1.5,"
        "\"unsprung_mass\":2000,\"suspension_stiffness\":4e6,"
        "\"tire_stiffness\":1.2e7},{\"position\":-1.5,\"unsprung_mass\":2000,"
        "\"suspension_stiffness\":4e6,\"tire_stiffness\":1.2e7}]},"
        "\"irregularity\":{\"shape\":\"cosine\",\"depth\":0.01,\"width\":1},"
        "\"speed\":10}";
    struct ph_config cfg;
    struct ph_service svc;
    struct ph_http_request req = {.method = "POST",
                                  .path = "/coefficients",
                                  .content_type = "application/json",
                                  .body = DOC,
                                  .body_len = sizeof(DOC) - 1};
    struct ph_http_reply rep = {0};

    config_defaults(&cfg);
    cr_assert_eq(service_init(&svc, &cfg, "openapi: 3.1.0\n", 15), PH_OK);
    routes_dispatch(&svc, &req, &rep);
    cr_expect_eq(rep.status, 422, "status %d: %.*s", rep.status, (int)rep.len,
                 rep.body ? rep.body : rep.static_body);
    cr_expect_not_null(strstr(rep.body ? rep.body : "", "\"/vehicle/mass\""),
                       "%.*s", (int)rep.len, rep.body ? rep.body : "");
    service_reply_free(&rep);
    service_free(&svc);
}

/*
 * fuzz_document: libFuzzer target for the request document path, without
 * a network: decode, validate, decompose, compute and encode, through the
 * real route table, handlers and cache (routes_dispatch) and through the
 * `potholed compute` sequence of src/cli/main.c.
 *
 * The first input byte chooses the door, modulo 4 (so the seeds can start
 * with an ASCII digit), and the rest is the body:
 *
 *   0  POST /coefficients, Content-Type: application/json
 *   1  POST /vehicles, Content-Type: application/json
 *   2  the compute command's document (no vehicle_id), as cmd_compute runs
 *      it: codec_decode_request, engine_check_cost, engine_decompose,
 *      engine_compute, codec_encode_response
 *   3  any request: "METHOD PATH\n" then a Content-Type line (empty: none)
 *      then the body, so routing, 404, 405, OPTIONS and GET /vehicles/{id}
 *      are reached too
 *
 * The body is copied into a buffer of exactly its length, without a NUL,
 * as the HTTP layer hands it over, so that ASan sees any read past it.
 *
 * One service lives across inputs, so a vehicle cached by one input can be
 * named by vehicle_id in a later one.  Its cache is small (8 entries,
 * 256 kB) so evictions happen; the engine limits are small so that no one
 * input costs more than a few milliseconds (see SMALL_LIMITS below).
 *
 * Every reply is checked: a status from 200 to 599, a body when the
 * status is not 204, JSON of the declared type that parses, and a problem
 * document whose "status" is the HTTP status.  A broken invariant aborts,
 * which libFuzzer records as a crash.
 */
#include <jansson.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "potholed/engine.h"
#include "server/service.h"
#include "json/codec.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static struct ph_service svc;

/*
 * Small engine limits.  With the defaults one document of a few kB can ask
 * for 5e7 complex exponentials (about a second) or a 200-DOF eigenproblem,
 * and libFuzzer would spend its time there instead of on the code paths.
 * These keep the worst input to a few milliseconds while still reaching
 * every refusal: each limit is small enough that a short document exceeds
 * it.
 */
static void small_limits(struct ph_config *cfg)
{
    cfg->limits.max_dofs = 12;
    cfg->limits.max_contacts = 6;
    cfg->limits.max_points = 64;
    cfg->limits.max_profile_points = 64;
    cfg->limits.max_irregularities = 8;
    cfg->limits.max_curve_values = 4096;
    cfg->limits.max_work = 2e5;
    cfg->max_body_bytes = 1 << 16;
    cfg->cache_entries = 8;
    cfg->cache_bytes = 256 * 1024;
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    static const char OPENAPI[] = "openapi: 3.1.0\n";
    struct ph_config cfg;

    (void)argc;
    (void)argv;
    config_defaults(&cfg);
    small_limits(&cfg);
    if (service_init(&svc, &cfg, OPENAPI, sizeof(OPENAPI) - 1) != PH_OK)
        abort();
    return 0;
}

static void fail(const char *what, const struct ph_http_reply *rep)
{
    fprintf(stderr, "fuzz_document: %s (status %d, %zu bytes: %.*s)\n", what,
            rep->status, rep->len, (int)(rep->len < 2000 ? rep->len : 2000),
            rep->static_body ? rep->static_body : (rep->body ? rep->body : ""));
    abort();
}

/* The invariants every reply keeps, whatever the input. */
static void check_reply(const struct ph_http_reply *rep)
{
    const char *text = rep->static_body ? rep->static_body : rep->body;
    json_error_t err;
    json_t *j;

    if (rep->status < 200 || rep->status > 599)
        fail("status out of range", rep);
    if (rep->status == 204) {
        if (text != NULL && rep->len > 0)
            fail("a 204 with a body", rep);
        return;
    }
    if (text == NULL || rep->content_type == NULL)
        fail("no body or no content type", rep);
    if (strstr(rep->content_type, "json") == NULL)
        return; /* /metrics and /openapi.yaml */
    j = json_loadb(text, rep->len, JSON_REJECT_DUPLICATES, &err);
    if (j == NULL)
        fail("the body is not JSON", rep);
    if (strcmp(rep->content_type, "application/problem+json") == 0) {
        json_t *st = json_object_get(j, "status");

        if (rep->status < 400 || !json_is_integer(st) ||
            json_integer_value(st) != rep->status ||
            !json_is_string(json_object_get(j, "type")) ||
            !json_is_string(json_object_get(j, "detail")) ||
            !json_is_array(json_object_get(j, "errors")))
            fail("a malformed problem document", rep);
    } else if (rep->status >= 300) {
        fail("an error that is not a problem document", rep);
    }
    json_decref(j);
}

/* A refusal of the compute command: a 4xx or 5xx code, and a problem
 * document that keeps the invariants of check_reply. */
static void check_refusal(const struct ph_problem *pb)
{
    struct ph_http_reply rep = {0};

    if (pb->code == PH_OK || error_http_status(pb->code) < 400) {
        fprintf(stderr, "fuzz_document: compute: refused with no code\n");
        abort();
    }
    service_problem(&rep, pb);
    check_reply(&rep);
    service_reply_free(&rep);
}

/* The compute command's sequence (src/cli/main.c, cmd_compute). */
static void compute_document(const char *body, size_t len)
{
    const struct ph_limits *lim = &svc.cfg.limits;
    char id[PH_VEHICLE_ID_LEN + 1];
    struct ph_problem pb;
    struct ph_request req;
    struct ph_modal md;
    struct ph_result res;
    size_t outlen = 0;
    char *out;

    error_problem_init(&pb);
    if (codec_decode_request(body, len, lim, false, &req, &pb) != PH_OK) {
        check_refusal(&pb);
        return;
    }
    if (engine_check_cost(req.vehicle.n, req.vehicle.m, &req, lim, &pb) !=
            PH_OK ||
        engine_decompose(&req.vehicle, id, &md, &pb) != PH_OK) {
        engine_request_free(&req);
        check_refusal(&pb);
        return;
    }
    if (engine_compute(&md, &req, lim, &res, &pb) != PH_OK) {
        modal_free(&md);
        engine_request_free(&req);
        check_refusal(&pb);
        return;
    }
    out = codec_encode_response(id, &md, NULL, 0, &res, NULL, &outlen);
    coefficients_free(&res);
    modal_free(&md);
    engine_request_free(&req);
    /* The engine hands over finite numbers only: encoding cannot fail
     * except for memory, which ASan would report first. */
    if (out == NULL || outlen != strlen(out)) {
        fprintf(stderr, "fuzz_document: compute: the response of an accepted "
                        "request did not encode\n");
        abort();
    }
    free(out);
}

/* Door 3: "METHOD PATH\nCONTENT-TYPE\nBODY" (NUL-terminated copies). */
static void any_request(const uint8_t *data, size_t size)
{
    char method[32] = "GET", path[256] = "/", ctype[128] = "";
    const uint8_t *nl = memchr(data, '\n', size), *nl2;
    struct ph_http_request req = {0};
    struct ph_http_reply rep = {0};
    size_t n, body_len = 0;
    char *body = NULL;

    if (nl != NULL) {
        const uint8_t *sp = memchr(data, ' ', (size_t)(nl - data));

        if (sp != NULL) {
            n = (size_t)(sp - data);
            snprintf(method, sizeof(method), "%.*s", (int)n, data);
            n = (size_t)(nl - sp - 1);
            snprintf(path, sizeof(path), "%.*s", (int)n, sp + 1);
        }
        size -= (size_t)(nl - data) + 1;
        data = nl + 1;
        nl2 = memchr(data, '\n', size);
        if (nl2 != NULL) {
            n = (size_t)(nl2 - data);
            snprintf(ctype, sizeof(ctype), "%.*s", (int)n, data);
            size -= n + 1;
            data = nl2 + 1;
        }
    }
    /* An embedded NUL in the method or path cuts it, as libmicrohttpd's
     * parser would hand over a C string. */
    body_len = size;
    body = malloc(body_len ? body_len : 1);
    if (body == NULL)
        abort();
    memcpy(body, data, body_len);
    req.method = method;
    req.path = path;
    req.content_type = ctype[0] ? ctype : NULL;
    req.body = body;
    req.body_len = body_len;
    routes_dispatch(&svc, &req, &rep);
    check_reply(&rep);
    service_reply_free(&rep);
    free(body);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    struct ph_http_request req = {0};
    struct ph_http_reply rep = {0};
    unsigned door;
    char *body;

    if (size < 1)
        return 0;
    door = data[0] % 4;
    data++;
    size--;
    if (door == 3) {
        any_request(data, size);
        return 0;
    }
    /* Exactly the body, no NUL after it (malloc(0) may return NULL). */
    body = malloc(size ? size : 1);
    if (body == NULL)
        abort();
    memcpy(body, data, size);
    if (door == 2) {
        compute_document(body, size);
        free(body);
        return 0;
    }
    req.method = "POST";
    req.path = door == 0 ? "/coefficients" : "/vehicles";
    req.content_type = "application/json";
    req.body = body;
    req.body_len = size;
    routes_dispatch(&svc, &req, &rep);
    check_reply(&rep);
    if (rep.status >= 500)
        fail("a 5xx for a client's document", &rep);
    service_reply_free(&rep);
    free(body);
    return 0;
}

/*
 * test_routing: the routing keys docs/operations.md, "Scaling out"
 * tells clients to send so that a load balancer can hash a vehicle to one
 * pod: an X-Vehicle-Id header (ingress-nginx upstream-hash-by
 * "$http_x_vehicle_id") or a vehicle query parameter ("$arg_vehicle").  The
 * daemon must ignore both: the same answer as without them, for a request
 * that carries the vehicle and for one by vehicle_id, and a 404
 * unknown-vehicle for an id it does not hold, whatever key came with it.
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"

TestSuite(http_routing, .fini = hx_cleanup);

/* The response without its "cache" member, as compact JSON (new). */
static char *without_cache(const struct hx_resp *r)
{
    json_t *copy;

    cr_assert_not_null(r->json, "not JSON: %s", r->body);
    copy = json_deep_copy(r->json);
    cr_assert_not_null(copy);
    json_object_del(copy, "cache");
    return hx_dump_free(copy);
}

static void post(const struct hx_daemon *d, const char *path,
                 const char *header, const char *body, struct hx_resp *r)
{
    struct hx_req rq = {
        .method = "POST",
        .path = path,
        .headers = header != NULL
                       ? HX_FLAGS("Content-Type: application/json", header)
                       : HX_FLAGS("Content-Type: application/json"),
        .body = body,
        .len = strlen(body)};

    hx_do(d, &rq, r);
}

Test(http_routing, routing_keys_change_no_answer)
{
    struct hx_daemon d;
    struct hx_resp plain, r;
    char *doc, *want, *got, by_id[512];
    const char *id;
    static const struct {
        const char *path, *header;
    } keyed[] = {
        {"/coefficients", "X-Vehicle-Id: fleet-truck-42"},
        {"/coefficients?vehicle=fleet-truck-42", NULL},
        {"/coefficients?vehicle=fleet-truck-42",
         "X-Vehicle-Id: fleet-truck-42"},
    };

    hx_start(&d, NULL);
    doc = hx_dump_free(
        hx_request(hx_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20));
    post(&d, "/coefficients", NULL, doc, &plain);
    cr_assert_eq(plain.status, 200, "%ld %s", plain.status, plain.body);
    want = without_cache(&plain);
    id = json_string_value(hx_member(&plain, "vehicle_id"));
    cr_assert_not_null(id);
    snprintf(by_id, sizeof(by_id),
             "{\"vehicle_id\":\"%s\",\"irregularity\":{\"shape\":\"cosine\","
             "\"depth\":0.01,\"width\":1.2},\"speed\":20}",
             id);

    for (size_t i = 0; i < sizeof(keyed) / sizeof(keyed[0]); i++) {
        /* With the vehicle, then by its id: both hits, the same numbers. */
        const char *bodies[] = {doc, by_id};

        for (size_t b = 0; b < 2; b++) {
            post(&d, keyed[i].path, keyed[i].header, bodies[b], &r);
            cr_assert_eq(r.status, 200, "%s %s (%s): %ld %s", keyed[i].path,
                         keyed[i].header ? keyed[i].header : "no header",
                         b ? "by id" : "vehicle", r.status, r.body);
            cr_assert_str_eq(json_string_value(hx_member(&r, "cache")), "hit");
            got = without_cache(&r);
            cr_assert_str_eq(got, want, "%s %s", keyed[i].path,
                             b ? "by id" : "vehicle");
            free(got);
            hx_resp_free(&r);
        }
    }

    /* An id the pod does not hold: 404, the key notwithstanding, so the
     * client resends the vehicle (docs/operations.md). */
    snprintf(by_id, sizeof(by_id),
             "{\"vehicle_id\":\"%064d\",\"irregularity\":{\"shape\":\"cosine\","
             "\"depth\":0.01,\"width\":1.2},\"speed\":20}",
             0);
    post(&d, "/coefficients?vehicle=fleet-truck-42",
         "X-Vehicle-Id: fleet-truck-42", by_id, &r);
    hx_assert_problem(&r, 404, "unknown-vehicle");
    hx_resp_free(&r);

    free(want);
    free(doc);
    hx_resp_free(&plain);
    hx_stop(&d, 15.0);
}

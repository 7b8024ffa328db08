/*
 * test_shed: the 503 overloaded of --max-pending-bytes on every POST route,
 * made deterministic: with --min-send-rate 0 a client that never reads
 * holds its large answer for as long as it stays connected, so the held
 * bytes stay over a small --max-pending-bytes until it closes.  While they
 * do, every POST route sheds (503, Retry-After, the flag in the detail)
 * and the routes that compute nothing still answer; once it closes, the
 * count returns to 0 and the same requests are answered 200/201.
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "harness.h"

#define QC_VEHICLE                                                             \
    "{\"model\":\"quarter_car\",\"sprung_mass\":36000,\"unsprung_mass\":4000," \
    "\"suspension_stiffness\":8e6,\"tire_stiffness\":2.4e7}"
#define COSINE "{\"shape\":\"cosine\",\"depth\":0.01,\"width\":1.2}"
/* About 23 MB of CSV. */
#define BIG_DOC                                                                \
    "{\"vehicle\":" QC_VEHICLE ",\"irregularity\":" COSINE ",\"speed\":20,"    \
    "\"curves\":{\"b_over_v\":{\"min\":0.01,\"max\":1,\"points\":100000},"     \
    "\"speed\":{\"min\":5,\"max\":40,\"points\":100000}}}"
#define SMALL_DOC                                                              \
    "{\"vehicle\":" QC_VEHICLE ",\"irregularity\":" COSINE ",\"speed\":20}"
#define SIM_DOC                                                                \
    "{\"vehicle\":" QC_VEHICLE ",\"irregularity\":" COSINE ",\"speed\":20,"    \
    "\"duration\":0.5,\"sample_rate\":200}"
#define VEHICLE_DOC "{\"vehicle\":" QC_VEHICLE "}"

/* The value of a gauge in /metrics, or -1. */
static long long gauge(const struct hx_daemon *d, const char *name)
{
    struct hx_resp r;
    long long v = -1;
    const char *p;
    size_t n = strlen(name);

    hx_get(d, "/metrics", &r);
    for (p = r.body; p != NULL && *p; p = strchr(p, '\n'), p = p ? p + 1 : p)
        if (strncmp(p, name, n) == 0 && p[n] == ' ') {
            v = atoll(p + n + 1);
            break;
        }
    hx_resp_free(&r);
    return v;
}

/* Polls until the gauge satisfies want (above or equal), bounded. */
static bool gauge_wait(const struct hx_daemon *d, const char *name,
                       long long bound, bool above)
{
    for (int i = 0; i < (int)(300 * hx_slow()); i++) {
        long long v = gauge(d, name);

        if (above ? v > bound : v == bound)
            return true;
        hx_sleep_ms(50);
    }
    return false;
}

static void assert_shed(const struct hx_resp *r, const char *route)
{
    hx_assert_problem(r, 503, "overloaded");
    cr_assert_str_eq(hx_header(r, "Retry-After"), "1", "%s", route);
    cr_assert(strstr(json_string_value(hx_member(r, "detail")),
                     "--max-pending-bytes") != NULL,
              "%s: %s", route, r->body);
}

Test(shed, every_post_route_sheds_while_unsent_answers_hold_the_bound,
     .fini = hx_cleanup, .timeout = 120)
{
    static const char HEAD[] = "POST /coefficients HTTP/1.1\r\n"
                               "Host: 127.0.0.1\r\n"
                               "Accept: text/csv\r\n"
                               "Content-Type: application/json\r\n";
    struct hx_daemon d;
    struct hx_resp r;
    char req[1024];
    int fd, small = 4096;

    hx_start(&d,
             HX_FLAGS("--max-pending-bytes", "65536", "--min-send-rate", "0"));
    /* Baseline: nothing held, every route answers. */
    cr_assert_eq(gauge(&d, "potholed_pending_bytes"), 0);
    fd = hx_connect_from(d.port, "127.0.0.2");
    cr_assert_geq(fd, 0);
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof(small));
    snprintf(req, sizeof(req), "%sContent-Length: %zu\r\n\r\n%s", HEAD,
             strlen(BIG_DOC), BIG_DOC);
    hx_send_str(fd, req);
    /* Its answer is computed and held, unread. */
    cr_assert(gauge_wait(&d, "potholed_pending_bytes", 65536, true),
              "the unread answer never counted");

    hx_post_json(&d, "/coefficients", SMALL_DOC, &r);
    assert_shed(&r, "/coefficients");
    hx_resp_free(&r);
    hx_post_json(&d, "/simulate", SIM_DOC, &r);
    assert_shed(&r, "/simulate");
    hx_resp_free(&r);
    hx_post_json(&d, "/vehicles", VEHICLE_DOC, &r);
    assert_shed(&r, "/vehicles");
    hx_resp_free(&r);
    /* Shed before its body is read: any document will do. */
    hx_post_json(&d, "/bridges", SIM_DOC, &r);
    assert_shed(&r, "/bridges");
    hx_resp_free(&r);
    hx_post_json(&d, "/studies", SIM_DOC, &r);
    assert_shed(&r, "/studies");
    hx_resp_free(&r);
    /* What computes nothing is still answered. */
    hx_get(&d, "/livez", &r);
    cr_assert_eq(r.status, 200);
    hx_resp_free(&r);
    cr_assert(gauge(&d, "potholed_shed_total{reason=\"memory\"}") >= 5);

    /* The reader goes: the bytes are let go, and work is taken again. */
    close(fd);
    cr_assert(gauge_wait(&d, "potholed_pending_bytes", 0, false),
              "the closed client's answer was never let go");
    hx_post_json(&d, "/coefficients", SMALL_DOC, &r);
    cr_assert_eq(r.status, 200, "%s", r.body);
    hx_resp_free(&r);
    hx_post_json(&d, "/simulate", SIM_DOC, &r);
    cr_assert_eq(r.status, 200, "%s", r.body);
    hx_resp_free(&r);
    hx_post_json(&d, "/vehicles", VEHICLE_DOC, &r);
    /* 200: the computations above cached it. */
    cr_assert_eq(r.status, 200, "%s", r.body);
    hx_resp_free(&r);
    hx_stop(&d, 10.0);
}

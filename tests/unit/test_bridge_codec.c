/*
 * test_bridge_codec: the bridge request document (codec_decode_bridge):
 * its defaults, the members it takes and the ones it refuses, each with
 * its JSON Pointer, the curves' grids, and the answer's encoders on a
 * decoded request.
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pipeline/pipeline.h"
#include "json/codec.h"
#include "json/stream.h"

#define VEHICLE                                                                \
    "\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":36000,"            \
    "\"unsprung_mass\":4000,\"suspension_stiffness\":8e6,"                     \
    "\"tire_stiffness\":2.4e7}"
#define ROAD                                                                   \
    "\"irregularity\":{\"shape\":\"cosine\",\"depth\":0.02,\"width\":0.6}"
#define BRIDGE "\"span\":10,\"mass_per_length\":1e4"

static ph_status decode(const char *doc, bool allow_id,
                        struct ph_bridge_request *out, struct ph_problem *pb)
{
    struct ph_limits lim;

    engine_default_limits(&lim);
    error_problem_init(pb);
    return codec_decode_bridge(doc, strlen(doc), &lim, allow_id, out, NULL, pb);
}

/* Whether pb has an item at pointer. */
static bool points_at(const struct ph_problem *pb, const char *pointer)
{
    for (size_t i = 0; i < pb->nerrors; i++)
        if (strcmp(pb->items[i].pointer, pointer) == 0)
            return true;
    return false;
}

Test(bridge_codec, the_defaults_of_a_short_document)
{
    struct ph_bridge_request r;
    struct ph_problem pb;
    const char *doc = "{" VEHICLE "," ROAD ",\"speed\":20,\"bridge\":{" BRIDGE
                      ",\"frequency_hz\":14}}";

    cr_assert_eq(decode(doc, false, &r, &pb), PH_OK, "%s", pb.detail);
    cr_expect(r.req.has_vehicle);
    cr_expect_eq(r.req.query.speed, 20);
    cr_expect_eq(r.req.query.tolerance, PH_DEFAULT_TOLERANCE);
    cr_expect_eq(r.bridge.span, 10);
    cr_expect_eq(r.bridge.mass_per_length, 1e4);
    cr_expect_eq(r.bridge.frequency_hz, 14);
    cr_expect_eq(r.bridge.damping_ratio, PH_BRIDGE_DEFAULT_DAMPING);
    cr_expect_eq(r.bridge.modes, PH_BRIDGE_DEFAULT_MODES);
    cr_expect_eq(r.bridge.start, 0);
    cr_expect_eq(r.bridge.after, 0);
    cr_expect_eq(r.bridge.sample_rate, PH_BRIDGE_DEFAULT_SAMPLE_RATE);
    cr_expect_eq(r.bridge.band, PH_BRIDGE_DEFAULT_BAND);
    cr_expect_eq(r.which, PH_BRIDGE_BOTH);
    cr_expect(!r.history);
    cr_expect(!r.want_speed && !r.want_start);
    /* bridge_validate completed the rigidity: w_1 = (pi/L)^2 sqrt(EI/mu),
     * so EI = mu (w_1 L^2 / pi^2)^2 = 1e4 (2 pi 14 100 / pi^2)^2. */
    {
        double w = 2 * M_PI * 14 * 100 / (M_PI * M_PI);

        cr_expect_float_eq(r.bridge.flexural_rigidity, 1e4 * w * w,
                           1e-12 * 1e4 * w * w);
    }
    codec_bridge_free(&r);
}

Test(bridge_codec, every_member_given)
{
    struct ph_bridge_request r;
    struct ph_problem pb;
    const char *doc =
        "{" VEHICLE "," ROAD ",\"speed\":15,\"frequency_tolerance\":0.05,"
        "\"bridge\":{" BRIDGE ",\"flexural_rigidity\":2e10,"
        "\"damping_ratio\":0,\"modes\":50,\"start\":-3.5,\"after\":0.25,"
        "\"sample_rate\":1000,\"interaction\":\"coupled\",\"band\":0.2,"
        "\"history\":true},\"curves\":{\"speed\":{\"min\":5,\"max\":25,"
        "\"points\":5},\"start\":{\"min\":-4,\"max\":4,\"points\":9}}}";

    cr_assert_eq(decode(doc, false, &r, &pb), PH_OK, "%s", pb.detail);
    cr_expect_eq(r.req.query.tolerance, 0.05);
    cr_expect_eq(r.bridge.flexural_rigidity, 2e10);
    cr_expect_gt(r.bridge.frequency_hz, 0, "filled by bridge_validate");
    cr_expect_eq(r.bridge.damping_ratio, 0);
    cr_expect_eq(r.bridge.modes, 50);
    cr_expect_eq(r.bridge.start, -3.5);
    cr_expect_eq(r.bridge.after, 0.25);
    cr_expect_eq(r.bridge.sample_rate, 1000);
    cr_expect_eq(r.bridge.band, 0.2);
    cr_expect_eq(r.which, PH_BRIDGE_COUPLED);
    cr_expect(r.history);
    cr_expect(r.want_speed && r.want_start);
    cr_expect_eq(r.speeds.min, 5);
    cr_expect_eq(r.speeds.points, 5);
    cr_expect_eq(r.starts.min, -4);
    cr_expect_eq(r.starts.max, 4);
    cr_expect_eq(r.starts.points, 9);
    codec_bridge_free(&r);
}

Test(bridge_codec, each_interaction)
{
    static const struct {
        const char *name;
        enum ph_interaction which;
    } cases[] = {{"uncoupled", PH_BRIDGE_UNCOUPLED},
                 {"coupled", PH_BRIDGE_COUPLED},
                 {"both", PH_BRIDGE_BOTH}};

    for (size_t i = 0; i < 3; i++) {
        char doc[1024];
        struct ph_bridge_request r;
        struct ph_problem pb;

        snprintf(doc, sizeof(doc),
                 "{" VEHICLE "," ROAD ",\"speed\":20,\"bridge\":{" BRIDGE
                 ",\"frequency_hz\":8,\"interaction\":\"%s\"}}",
                 cases[i].name);
        cr_assert_eq(decode(doc, false, &r, &pb), PH_OK, "%s", pb.detail);
        cr_expect_eq(r.which, cases[i].which, "%s", cases[i].name);
        codec_bridge_free(&r);
    }
}

/* A bridge member (after BRIDGE and the frequency unless it says so), the
 * pointer at fault and the code. */
struct refused {
    const char *members; /* the bridge object's, after "span","mass" */
    const char *outside; /* more top-level members, or "" */
    const char *pointer;
    ph_status code;
};

Test(bridge_codec, refused)
{
    static const struct refused cases[] = {
        {",\"span\":-1,\"frequency_hz\":14", "", "/bridge/span", PH_E_INVALID},
        {",\"frequency_hz\":14,\"flexural_rigidity\":1e10", "",
         "/bridge/flexural_rigidity", PH_E_INVALID},
        {"", "", "/bridge/frequency_hz", PH_E_INVALID},
        {",\"frequency_hz\":14,\"damping_ratio\":1", "",
         "/bridge/damping_ratio", PH_E_INVALID},
        {",\"frequency_hz\":14,\"modes\":0", "", "/bridge/modes", PH_E_INVALID},
        {",\"frequency_hz\":14,\"modes\":51", "", "/bridge/modes",
         PH_E_INVALID},
        {",\"frequency_hz\":14,\"modes\":\"5\"", "", "/bridge/modes",
         PH_E_INVALID},
        {",\"frequency_hz\":14,\"width\":3", "", "/bridge/width", PH_E_INVALID},
        {",\"frequency_hz\":\"14\"", "", "/bridge/frequency_hz", PH_E_INVALID},
        {",\"frequency_hz\":14,\"interaction\":\"none\"", "",
         "/bridge/interaction", PH_E_INVALID},
        {",\"frequency_hz\":14,\"interaction\":2", "", "/bridge/interaction",
         PH_E_INVALID},
        {",\"frequency_hz\":14,\"history\":1", "", "/bridge/history",
         PH_E_INVALID},
        {",\"frequency_hz\":14", ",\"duration\":1", "/duration", PH_E_INVALID},
        {",\"frequency_hz\":14", ",\"loads\":\"total\"", "/loads",
         PH_E_INVALID},
        {",\"frequency_hz\":14", ",\"curves\":{\"b_over_v\":{}}",
         "/curves/b_over_v", PH_E_INVALID},
        {",\"frequency_hz\":14",
         ",\"curves\":{\"start\":{\"min\":1,\"max\":1,\"points\":3}}",
         "/curves/start/max", PH_E_INVALID},
        {",\"frequency_hz\":14",
         ",\"curves\":{\"start\":{\"min\":0,\"max\":1,\"points\":1}}",
         "/curves/start/points", PH_E_INVALID},
        {",\"frequency_hz\":14",
         ",\"curves\":{\"speed\":{\"min\":0,\"max\":1,\"points\":3}}",
         "/curves/speed/min", PH_E_INVALID},
        {",\"frequency_hz\":14", ",\"curves\":[]", "/curves", PH_E_INVALID},
    };

    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        const struct refused *c = &cases[i];
        char doc[2048];
        struct ph_bridge_request r;
        struct ph_problem pb;

        /* The reader refuses duplicate keys: the span case gives its own
         * members without BRIDGE's span. */
        if (strstr(c->members, "\"span\"") != NULL)
            snprintf(doc, sizeof(doc),
                     "{" VEHICLE "," ROAD ",\"speed\":20,\"bridge\":{"
                     "\"mass_per_length\":1e4%s}%s}",
                     c->members, c->outside);
        else
            snprintf(doc, sizeof(doc),
                     "{" VEHICLE "," ROAD ",\"speed\":20,\"bridge\":{" BRIDGE
                     "%s}%s}",
                     c->members, c->outside);
        cr_assert_eq(decode(doc, false, &r, &pb), c->code, "%s: %s", doc,
                     pb.detail);
        cr_expect(points_at(&pb, c->pointer), "%s: not at %s (%s)", doc,
                  c->pointer, pb.detail);
        cr_expect(!r.req.has_vehicle, "a failed decode leaves *out zeroed");
    }
}

Test(bridge_codec, no_bridge_and_a_bridge_not_an_object)
{
    struct ph_bridge_request r;
    struct ph_problem pb;

    cr_assert_eq(decode("{" VEHICLE "," ROAD ",\"speed\":20}", false, &r, &pb),
                 PH_E_INVALID);
    cr_expect(points_at(&pb, "/bridge"));
    cr_assert_eq(decode("{" VEHICLE "," ROAD ",\"speed\":20,\"bridge\":[]}",
                        false, &r, &pb),
                 PH_E_INVALID);
    cr_expect(points_at(&pb, "/bridge"));
}

Test(bridge_codec, vehicle_id_only_with_a_cache)
{
    struct ph_bridge_request r;
    struct ph_problem pb;
    char id[PH_VEHICLE_ID_LEN + 1], doc[1024];

    memset(id, 'a', PH_VEHICLE_ID_LEN);
    id[PH_VEHICLE_ID_LEN] = '\0';
    snprintf(doc, sizeof(doc),
             "{\"vehicle_id\":\"%s\"," ROAD ",\"speed\":20,\"bridge\":{" BRIDGE
             ",\"frequency_hz\":14}}",
             id);
    cr_assert_eq(decode(doc, true, &r, &pb), PH_OK, "%s", pb.detail);
    cr_expect(!r.req.has_vehicle);
    cr_expect_str_eq(r.req.vehicle_id, id);
    codec_bridge_free(&r);
    cr_assert_eq(decode(doc, false, &r, &pb), PH_E_INVALID);
    cr_expect(points_at(&pb, "/vehicle_id"));
}

Test(bridge_codec, several_mistakes_at_once)
{
    struct ph_bridge_request r;
    struct ph_problem pb;
    const char *doc = "{" VEHICLE "," ROAD ",\"speed\":20,\"colour\":1,"
                      "\"bridge\":{" BRIDGE ",\"frequency_hz\":14,"
                      "\"interaction\":\"x\",\"history\":null}}";

    cr_assert_eq(decode(doc, false, &r, &pb), PH_E_INVALID);
    cr_expect(points_at(&pb, "/colour"));
    cr_expect(points_at(&pb, "/bridge/interaction"));
    cr_expect(points_at(&pb, "/bridge/history"));
}

/* The pipeline's answer to doc, buffered (stream_above 0) or streamed
 * (stream_above 1: every answer), as one text. */
static char *answer(const char *doc, bool csv, bool stream, size_t *len)
{
    struct ph_limits lim;
    struct ph_problem pb;
    struct ph_pipeline_out out;
    struct ph_pipeline_in in = {.job = PH_JOB_BRIDGE,
                                .body = doc,
                                .len = strlen(doc),
                                .csv = csv,
                                .limits = &lim,
                                .stream_above = stream ? 1 : 0};
    char *text;
    size_t n = 0, cap = 1 << 16, got;

    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_assert_eq(pipeline_run(&in, &out, &pb), PH_OK, "%s", pb.detail);
    if (!stream) {
        cr_assert_not_null(out.body);
        *len = out.len;
        return out.body;
    }
    cr_assert_not_null(out.stream);
    text = malloc(cap);
    while ((got = stream_read(out.stream, text + n, cap - n - 1)) > 0) {
        n += got;
        if (cap - n < 2)
            text = realloc(text, cap *= 2);
    }
    cr_assert(!stream_failed(out.stream));
    stream_free(out.stream);
    text[n] = '\0';
    *len = n;
    return text;
}

/* A stream is the buffered text byte for byte, for the JSON (with the
 * histories and the curves) and for both CSV tables. */
Test(bridge_codec, streams_are_the_buffered_text, .timeout = 120)
{
    static const char *const docs[] = {
        "{" VEHICLE "," ROAD ",\"speed\":20,\"bridge\":{" BRIDGE
        ",\"frequency_hz\":14,\"start\":2,\"sample_rate\":400,"
        "\"history\":true},\"curves\":{\"start\":{\"min\":0,\"max\":4,"
        "\"points\":3}}}",
        "{" VEHICLE "," ROAD ",\"speed\":20,\"bridge\":{" BRIDGE
        ",\"frequency_hz\":14,\"start\":-1,\"sample_rate\":400,"
        "\"interaction\":\"uncoupled\"}}",
    };

    for (size_t i = 0; i < 2; i++)
        for (int csv = 0; csv < 2; csv++) {
            size_t la, lb;
            char *a = answer(docs[i], csv, false, &la);
            char *b = answer(docs[i], csv, true, &lb);

            cr_assert_eq(la, lb, "doc %zu csv %d: %zu and %zu bytes", i, csv,
                         la, lb);
            cr_assert_eq(memcmp(a, b, la), 0, "doc %zu csv %d", i, csv);
            free(a);
            free(b);
        }
}

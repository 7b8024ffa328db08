/*
 * test_stream: the answers as streams (src/json/stream.h) and the
 * pipeline's choice of them (stream_above).  The properties:
 *
 *   - a stream read in pieces of any size (1 byte, 7, 4096, 1 MiB, and a
 *     mix) gives exactly the bytes of the buffered encoder for the same
 *     request: quarter and half car, damped and undamped, one
 *     irregularity and a sequence, b/v and speed curves of a few hundred
 *     points, simulate with dynamic and total loads, JSON and CSV;
 *   - a stream of a 100,000-point curves answer holds (stream_held_bytes)
 *     less than half its text, and at least the result's numbers;
 *   - a number that is not finite fails the stream where it stands
 *     (stream_failed, the bytes before it a prefix of the clean text), or
 *     the stream's building when it stands in the literal text;
 *   - a stream freed before its end frees everything (these tests are
 *     meant to run under valgrind as well: docs/testing.md).
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "pipeline/pipeline.h"
#include "json/csv.h"
#include "json/stream.h"

/* ---- documents ---------------------------------------------------------- */

#define QUARTER                                                                \
    "\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":36000,"            \
    "\"unsprung_mass\":4000,\"suspension_stiffness\":8e6,"                     \
    "\"tire_stiffness\":2.4e7}"
#define QUARTER_DAMPED                                                         \
    "\"vehicle\":{\"model\":\"quarter_car\",\"sprung_mass\":36000,"            \
    "\"unsprung_mass\":4000,\"suspension_stiffness\":8e6,"                     \
    "\"tire_stiffness\":2.4e7,\"suspension_damping\":3e5,"                     \
    "\"tire_damping\":2e4}"
#define HALF                                                                   \
    "\"vehicle\":{\"model\":\"rigid_body\",\"mass\":36000,"                    \
    "\"pitch_inertia\":144000,\"axles\":[{\"position\":1.5,"                   \
    "\"unsprung_mass\":2000,\"suspension_stiffness\":4e6,"                     \
    "\"tire_stiffness\":1.2e7},{\"position\":-1.5,\"unsprung_mass\":2000,"     \
    "\"suspension_stiffness\":4e6,\"tire_stiffness\":1.2e7}]}"
#define HALF_DAMPED                                                            \
    "\"vehicle\":{\"model\":\"rigid_body\",\"mass\":36000,"                    \
    "\"pitch_inertia\":144000,\"axles\":[{\"position\":1.5,"                   \
    "\"unsprung_mass\":2000,\"suspension_stiffness\":4e6,"                     \
    "\"tire_stiffness\":1.2e7,\"suspension_damping\":1.5e5,"                   \
    "\"tire_damping\":1e4},{\"position\":-1.5,\"unsprung_mass\":2000,"         \
    "\"suspension_stiffness\":4e6,\"tire_stiffness\":1.2e7,"                   \
    "\"suspension_damping\":0.8e5,\"tire_damping\":3e3}]}"
#define POTHOLE                                                                \
    "\"irregularity\":{\"shape\":\"cosine\",\"depth\":0.01,\"width\":1.2}"
#define SEQUENCE                                                               \
    "\"irregularity\":[{\"shape\":\"cosine\",\"depth\":0.01,\"width\":1.0,"    \
    "\"offset\":0},{\"shape\":\"half_sine\",\"depth\":-0.005,\"width\":0.5,"   \
    "\"offset\":4}]"
#define CURVES(n)                                                              \
    "\"curves\":{\"b_over_v\":{\"min\":0.005,\"max\":1,\"points\":" #n "},"    \
    "\"speed\":{\"min\":2,\"max\":40,\"points\":" #n "}}"
#define SPEED_CURVE(n)                                                         \
    "\"curves\":{\"speed\":{\"min\":2,\"max\":40,\"points\":" #n "}}"

struct doc {
    const char *name;
    enum ph_job job;
    const char *body;
};

static const struct doc DOCS[] = {
    {"quarter car, both curves", PH_JOB_COEFFICIENTS,
     "{" QUARTER "," POTHOLE ",\"speed\":20," CURVES(300) "}"},
    {"damped quarter car, both curves", PH_JOB_COEFFICIENTS,
     "{" QUARTER_DAMPED "," POTHOLE ",\"speed\":20," CURVES(257) "}"},
    {"half car, both curves", PH_JOB_COEFFICIENTS,
     "{" HALF "," POTHOLE ",\"speed\":10," CURVES(400) "}"},
    {"damped half car, both curves", PH_JOB_COEFFICIENTS,
     "{" HALF_DAMPED "," POTHOLE ",\"speed\":10," CURVES(333) "}"},
    {"half car over a sequence, speed curves", PH_JOB_COEFFICIENTS,
     "{" HALF "," SEQUENCE ",\"speed\":15," SPEED_CURVE(300) "}"},
    {"quarter car, no curves", PH_JOB_COEFFICIENTS,
     "{" QUARTER "," POTHOLE ",\"speed\":20}"},
    {"damped half car, a reduction and speed curves", PH_JOB_COEFFICIENTS,
     "{" HALF_DAMPED "," POTHOLE
     ",\"speed\":10," SPEED_CURVE(200) ",\"reduction\":{\"bridge_frequency_"
                                       "hz\":14,\"threshold\":0.02}}"},
    {"half car, dynamic loads", PH_JOB_SIMULATE,
     "{" HALF "," POTHOLE ",\"speed\":10,\"duration\":2,"
     "\"sample_rate\":200}"},
    {"damped half car, total loads", PH_JOB_SIMULATE,
     "{" HALF_DAMPED "," POTHOLE ",\"speed\":10,\"duration\":3,"
     "\"sample_rate\":150,\"loads\":\"total\"}"},
    {"damped quarter car over a sequence", PH_JOB_SIMULATE,
     "{" QUARTER_DAMPED "," SEQUENCE ",\"speed\":12,\"duration\":1.5,"
     "\"sample_rate\":400}"},
};
#define NDOCS (sizeof(DOCS) / sizeof(DOCS[0]))

/* The piece sizes a stream is read in; 0 is the mix of all of them and a
 * few odd ones. */
static const size_t PIECES[] = {1, 7, 4096, 1 << 20, 0};
#define NPIECES (sizeof(PIECES) / sizeof(PIECES[0]))

/* ---- helpers ------------------------------------------------------------ */

/* The pipeline on doc (no cache unless one is given), asserted to
 * succeed. */
static void run(const struct doc *d, bool csv, size_t stream_above,
                struct ph_cache *cache, struct ph_pipeline_out *out)
{
    struct ph_limits lim;
    struct ph_problem pb;
    struct ph_pipeline_in in = {.job = d->job,
                                .body = d->body,
                                .len = strlen(d->body),
                                .csv = csv,
                                .limits = &lim,
                                .cache = cache,
                                .stream_above = stream_above};

    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_assert_eq(pipeline_run(&in, out, &pb), PH_OK, "%s: %s", d->name,
                 pb.detail);
}

/*
 * All of s, read piece bytes at a time (piece 0: a mix of sizes), into a
 * new NUL-terminated text (*len its length).  Asserts the reads' contract:
 * never more than asked, 0 only at the end and from then on, no failure.
 */
static char *drain(struct ph_stream *s, size_t piece, size_t *len)
{
    static const size_t MIX[] = {1, 7, 4096, 3, 1 << 20, 32768, 32769, 100};
    size_t cap = 1 << 16, n = 0, k = 0;
    char *text = malloc(cap);

    cr_assert_not_null(text);
    for (;;) {
        size_t want = piece ? piece : MIX[k++ % (sizeof(MIX) / sizeof(*MIX))];
        size_t got;

        while (cap - n < want + 1) {
            cap *= 2;
            text = realloc(text, cap);
            cr_assert_not_null(text);
        }
        got = stream_read(s, text + n, want);
        cr_assert_leq(got, want);
        if (got == 0)
            break;
        n += got;
    }
    cr_assert_not(stream_failed(s));
    cr_assert_eq(stream_read(s, text + n, 1), 0, "bytes after the end");
    text[n] = '\0';
    *len = n;
    return text;
}

/* The index of the first byte where a and b differ, for the message. */
static size_t differs_at(const char *a, size_t na, const char *b, size_t nb)
{
    size_t i = 0;

    while (i < na && i < nb && a[i] == b[i])
        i++;
    return i;
}

static void expect_same(const char *what, const char *got, size_t ngot,
                        const char *want, size_t nwant)
{
    size_t at = differs_at(got, ngot, want, nwant);

    cr_expect(ngot == nwant && memcmp(got, want, nwant) == 0,
              "%s: %zu bytes streamed, %zu buffered, first difference at "
              "%zu: \"%.40s\" against \"%.40s\"",
              what, ngot, nwant, at, got + (at < ngot ? at : ngot),
              want + (at < nwant ? at : nwant));
}

/* ---- a stream is its buffered text, whatever the pieces ------------------ */

/* Each document, JSON and CSV, through the pipeline buffered and then
 * streamed (stream_above 1: every answer), read in each piece size. */
Test(stream, reads_as_the_buffered_text_in_pieces_of_any_size)
{
    for (size_t i = 0; i < NDOCS; i++) {
        for (int csv = 0; csv < 2; csv++) {
            struct ph_pipeline_out buf, st;
            char what[160];

            run(&DOCS[i], csv, 0, NULL, &buf);
            cr_assert_not_null(buf.body);
            cr_assert_null(buf.stream);
            cr_expect_eq(buf.held, buf.len);
            cr_assert_eq(buf.len, strlen(buf.body));
            for (size_t p = 0; p < NPIECES; p++) {
                char *text;
                size_t len;

                run(&DOCS[i], csv, 1, NULL, &st);
                cr_assert_null(st.body, "%s", DOCS[i].name);
                cr_assert_not_null(st.stream, "%s", DOCS[i].name);
                cr_expect_eq(st.held, stream_held_bytes(st.stream));
                text = drain(st.stream, PIECES[p], &len);
                snprintf(what, sizeof(what), "%s, %s, pieces of %zu",
                         DOCS[i].name, csv ? "CSV" : "JSON", PIECES[p]);
                expect_same(what, text, len, buf.body, buf.len);
                free(text);
                stream_free(st.stream);
            }
            free(buf.body);
        }
    }
}

/* With the daemon's cache: the "cache" member, and the modal members read
 * from the cache entry the stream holds, also once the cache is gone. */
Test(stream, holds_the_cache_entry_it_reads_the_modal_text_from)
{
    struct ph_cache *cache = cache_new(8, 1 << 24);
    struct ph_pipeline_out buf, miss, hit;
    char *text;
    size_t len;

    cr_assert_not_null(cache);
    run(&DOCS[2], false, 0, NULL, &buf); /* the text, without "cache" */
    run(&DOCS[2], false, 1, cache, &miss);
    run(&DOCS[2], false, 1, cache, &hit);
    cr_assert_not_null(miss.stream);
    cr_assert_not_null(hit.stream);
    cr_expect_str_eq(miss.cache, "miss");
    cr_expect_str_eq(hit.cache, "hit");
    /* Both streams outlive the cache: their references keep the entry. */
    cache_free(cache);
    text = drain(miss.stream, 4096, &len);
    cr_assert(len > buf.len);
    cr_expect(memcmp(text, buf.body, buf.len - 1) == 0);
    cr_expect_str_eq(text + buf.len - 1, ",\"cache\":\"miss\"}");
    free(text);
    text = drain(hit.stream, 7, &len);
    cr_expect_str_eq(text + buf.len - 1, ",\"cache\":\"hit\"}");
    free(text);
    stream_free(miss.stream);
    stream_free(hit.stream);
    free(buf.body);
}

/* The choice: above the threshold a stream, at or below it a body. */
Test(stream, the_pipeline_streams_what_its_estimate_puts_above_stream_above)
{
    struct ph_pipeline_out small, large;

    /* The quarter car at one point: about a kilobyte. */
    run(&DOCS[5], false, 1 << 20, NULL, &small);
    cr_expect_not_null(small.body);
    cr_expect_null(small.stream);
    cr_expect_eq(small.held, small.len);
    free(small.body);
    /* 400-point curves: hundreds of kilobytes, estimated above 64 kB. */
    run(&DOCS[2], true, 1 << 16, NULL, &large);
    cr_expect_null(large.body);
    cr_expect_eq(large.len, 0);
    cr_assert_not_null(large.stream);
    cr_expect_eq(large.held, stream_held_bytes(large.stream));
    stream_free(large.stream);
}

/* ---- hand-made results: where arrays and blocks become parts ----------- */

/* A value of every kind dtoa writes: signs, integers, tiny and huge
 * exponents, 17 digits. */
static double value(size_t i)
{
    static const double V[] = {0.0,     -0.0,   1.0,    -2.5,   1e-300,
                               3.14159, 1e22,   -7e-5,  123456, 0.1,
                               2.5e-8,  -1e300, 1.0 / 3};

    return V[i % (sizeof(V) / sizeof(V[0]))] * (1.0 + (double)(i / 13));
}

static double *values(size_t n, size_t *seed)
{
    double *x = malloc((n ? n : 1) * sizeof(double));

    cr_assert_not_null(x);
    for (size_t i = 0; i < n; i++)
        x[i] = value((*seed)++);
    return x;
}

/*
 * A result as coefficients_compute lays it out (its harmonics and their
 * arrays in one block, the curves apart, so that coefficients_free frees
 * it), of H harmonics, m contacts, and curves of nbv and nspeed points (0:
 * none), with phi and alpha (undamped) or without (damped).
 */
static void hand_result(struct ph_result *r, size_t H, size_t m, size_t nbv,
                        size_t nspeed, bool damped)
{
    size_t seed = 0, per = damped ? 3 : 4;
    unsigned char *b = calloc(1, H * sizeof(struct ph_harmonic) +
                                     (2 * m + per * H * m) * sizeof(double));
    double *d;

    cr_assert_not_null(b);
    memset(r, 0, sizeof(*r));
    r->m = m;
    r->nharm = H;
    r->damped = damped;
    r->speed = 12.5;
    r->reference_time = 0.3;
    r->block = b;
    r->harmonics = (struct ph_harmonic *)(void *)b;
    d = (double *)(void *)(b + H * sizeof(struct ph_harmonic));
    r->peak_bound = d;
    r->rms = d + m;
    d += 2 * m;
    for (size_t i = 0; i < 2 * m; i++)
        r->peak_bound[i] = value(seed++);
    for (size_t h = 0; h < H; h++, d += per * m) {
        struct ph_harmonic *x = &r->harmonics[h];

        x->frequency_hz = value(seed++);
        x->first = h;
        x->nmodes = 1;
        x->damped = damped;
        x->decay_rate = 0.5;
        x->damping_ratio = 0.01;
        x->gamma = value(seed++);
        x->has_phi = !damped;
        x->phi = 0.25;
        x->coefficients = d;
        x->phase = d + m;
        x->envelope = d + 2 * m;
        x->alpha = damped ? NULL : d + 3 * m;
        for (size_t i = 0; i < per * m; i++)
            d[i] = value(seed++);
    }
    r->has_b_over_v = nbv > 0;
    r->has_speed = nspeed > 0;
    if (nbv > 0) {
        r->curves.nbv = nbv;
        r->curves.b_over_v = values(nbv, &seed);
        r->curves.phi = damped ? NULL : values(H * nbv, &seed);
        r->curves.coef_bv = values(H * m * nbv, &seed);
    }
    if (nspeed > 0) {
        r->curves.nspeed = nspeed;
        r->curves.speed = values(nspeed, &seed);
        for (size_t i = 0; i < nspeed; i++)
            r->curves.speed[i] = 1.0 + (double)i; /* a speed is > 0 */
        r->curves.alpha = damped ? NULL : values(H * m * nspeed, &seed);
        r->curves.coef_speed = values(H * m * nspeed, &seed);
    }
}

/*
 * Short arrays (at most SINK_INLINE_REALS numbers) and blocks (at most
 * SINK_INLINE_CELLS cells) go into a stream's literal text, longer ones
 * are parts: on both sides of both bounds, for the harmonics' arrays (m
 * numbers), the CSV point row (2 + H + 2 H m cells) and the curves, the
 * stream reads as the buffered text.
 */
Test(stream, short_and_long_arrays_read_as_the_buffered_text)
{
    static const struct {
        size_t H, m, nbv, nspeed;
        bool damped;
    } CASES[] = {
        {1, 1, 0, 0, false},    {2, 1, 32, 33, false}, {2, 31, 1, 2, false},
        {2, 32, 3, 0, true},    {2, 33, 0, 3, false},  {3, 40, 40, 35, true},
        {1, 63, 33, 32, false}, {4, 2, 500, 0, true},  {0, 2, 10, 10, false},
    };
    static const char MODAL[] = "\"vehicle_id\":\"ab\",\"dofs\":2";
    struct ph_irregularity irr = {0};
    struct ph_request rq;

    memset(&rq, 0, sizeof(rq));
    irr.width = 1.5;
    rq.road.count = 1;
    rq.road.items = &irr;
    for (size_t i = 0; i < sizeof(CASES) / sizeof(CASES[0]); i++) {
        for (int csv = 0; csv < 2; csv++) {
            for (size_t p = 0; p < NPIECES; p++) {
                struct ph_result r;
                struct ph_stream *s;
                char *want, *got, what[160];
                size_t nwant, ngot;

                hand_result(&r, CASES[i].H, CASES[i].m, CASES[i].nbv,
                            CASES[i].nspeed, CASES[i].damped);
                want = csv ? csv_encode_coefficients(&rq, &r, &nwant)
                           : codec_encode_response("ab", NULL, MODAL,
                                                   sizeof(MODAL) - 1, &r, false,
                                                   "hit", &nwant);
                cr_assert_not_null(want, "case %zu", i);
                s = csv ? csv_stream_coefficients(&rq, &r)
                        : codec_stream_response("ab", NULL, MODAL,
                                                sizeof(MODAL) - 1, &r, false,
                                                "hit");
                cr_assert_not_null(s, "case %zu", i);
                got = drain(s, PIECES[p], &ngot);
                snprintf(what, sizeof(what),
                         "H %zu m %zu, %zu and %zu points, %s, pieces of %zu",
                         CASES[i].H, CASES[i].m, CASES[i].nbv, CASES[i].nspeed,
                         csv ? "CSV" : "JSON", PIECES[p]);
                expect_same(what, got, ngot, want, nwant);
                free(got);
                free(want);
                stream_free(s);
            }
        }
    }
}

/* ---- what a large stream holds ----------------------------------------- */

/* The numbers of a result's curves and its harmonics' arrays. */
static size_t result_numbers(const struct ph_result *r)
{
    const struct ph_curves *c = &r->curves;
    size_t H = r->nharm, m = r->m;

    return (1 + H + H * m) * c->nbv + (1 + 2 * H * m) * c->nspeed;
}

/* The 100,000-point curves (both), JSON and CSV: the stream holds the
 * result (8 bytes a number, where the text takes about 20) and a buffer,
 * under half of the text it reads as. */
Test(stream, a_large_answer_holds_far_less_than_its_text, .timeout = 120)
{
    static const struct doc big = {
        "quarter car, 100,000-point curves", PH_JOB_COEFFICIENTS,
        "{" QUARTER "," POTHOLE ",\"speed\":20," CURVES(100000) "}"};
    struct ph_limits lim;
    struct ph_problem pb;
    struct ph_request rq;
    struct ph_modal md;
    struct ph_result res;
    char id[PH_VEHICLE_ID_LEN + 1];

    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_assert_eq(
        codec_decode_request(big.body, strlen(big.body), &lim, false, &rq, &pb),
        PH_OK, "%s", pb.detail);
    cr_assert_eq(pipeline_decompose(&rq.vehicle, id, &md, &pb), PH_OK);
    for (int csv = 0; csv < 2; csv++) {
        struct ph_stream *s;
        size_t len, held, numbers;
        char *text;

        cr_assert_eq(engine_compute(&md, &rq, &lim, &res, &pb), PH_OK);
        /* The table's b/v column along the speed curves is one more. */
        numbers = result_numbers(&res) + (csv ? res.curves.nspeed : 0);
        cr_assert_geq(numbers, 1000000);
        s = csv ? csv_stream_coefficients(&rq, &res)
                : codec_stream_response(id, &md, NULL, 0, &res, false, NULL);
        cr_assert_not_null(s);
        cr_expect_null(res.curves.speed, "the stream took the result");
        held = stream_held_bytes(s);
        text = drain(s, 32768, &len);
        cr_log_info("100,000-point curves, %s: %zu bytes of text, the "
                    "stream holds %zu (%.2f of the text; the result's "
                    "numbers are %zu bytes)",
                    csv ? "CSV" : "JSON", len, held, (double)held / (double)len,
                    numbers * sizeof(double));
        cr_expect_lt(held, len / 2, "%s: holds %zu for %zu bytes of text",
                     csv ? "CSV" : "JSON", held, len);
        cr_expect_geq(held, numbers * sizeof(double),
                      "the result's numbers are not all counted");
        cr_expect_lt(held,
                     numbers * sizeof(double) + 2 * STREAM_BUFFER + (1 << 16),
                     "more than the result, a buffer and its literal text");
        cr_expect_eq(stream_held_bytes(s), held, "held changed by reading");
        free(text);
        stream_free(s);
    }
    modal_free(&md);
    engine_request_free(&rq);
}

/* ---- freeing early ------------------------------------------------------ */

Test(stream, can_be_freed_before_its_end)
{
    char buf[64];

    for (size_t i = 0; i < NDOCS; i++) {
        for (int csv = 0; csv < 2; csv++) {
            struct ph_pipeline_out a, b;

            run(&DOCS[i], csv, 1, NULL, &a);
            run(&DOCS[i], csv, 1, NULL, &b);
            stream_free(a.stream); /* never read */
            cr_expect_eq(stream_read(b.stream, buf, sizeof(buf)), sizeof(buf));
            stream_free(b.stream); /* read 64 bytes, and a block formatted */
        }
    }
    stream_free(NULL);
}

/* ---- failures ----------------------------------------------------------- */

/* The quarter car with 300-point curves, computed: the clean text (JSON or
 * CSV) into *clean, and the request and decomposition kept in *c. */
struct computed {
    struct ph_limits lim;
    struct ph_request rq;
    struct ph_modal md;
    char id[PH_VEHICLE_ID_LEN + 1];
};

static void compute(struct computed *c, struct ph_result *res)
{
    struct ph_problem pb;
    const char *body = DOCS[0].body;

    engine_default_limits(&c->lim);
    error_problem_init(&pb);
    cr_assert_eq(
        codec_decode_request(body, strlen(body), &c->lim, false, &c->rq, &pb),
        PH_OK);
    cr_assert_eq(pipeline_decompose(&c->rq.vehicle, c->id, &c->md, &pb), PH_OK);
    cr_assert_eq(engine_compute(&c->md, &c->rq, &c->lim, res, &pb), PH_OK);
}

static void computed_free(struct computed *c)
{
    modal_free(&c->md);
    engine_request_free(&c->rq);
}

/* Reads s in pieces of piece bytes until 0; returns the bytes read. */
static size_t read_all(struct ph_stream *s, char *text, size_t cap,
                       size_t piece)
{
    size_t n = 0, got;

    while (n + piece <= cap && (got = stream_read(s, text + n, piece)) > 0)
        n += got;
    return n;
}

/* A NaN along a curve (a part read lazily): the buffered encoder refuses
 * the document, the stream is built and fails where the NaN stands, and
 * everything it gave before is the start of the clean document. */
Test(stream, a_number_that_is_not_finite_fails_the_stream_where_it_stands)
{
    for (int csv = 0; csv < 2; csv++) {
        for (int which = 0; which < 2; which++) {
            const size_t pieces[2] = {4096, 1};
            struct computed c;
            struct ph_result res;
            struct ph_stream *s;
            size_t clean_len, n, len;
            char *clean, *text;

            compute(&c, &res);
            clean = csv ? csv_encode_coefficients(&c.rq, &res, &clean_len)
                        : codec_encode_response(c.id, &c.md, NULL, 0, &res,
                                                false, NULL, &clean_len);
            cr_assert_not_null(clean);
            /* Half way along the b/v curves, or at the last speed point. */
            if (which == 0)
                res.curves.coef_bv[res.curves.nbv / 2] = NAN;
            else
                res.curves
                    .coef_speed[res.nharm * res.m * res.curves.nspeed - 1] =
                    INFINITY;
            cr_expect_null(csv ? csv_encode_coefficients(&c.rq, &res, &len)
                               : codec_encode_response(c.id, &c.md, NULL, 0,
                                                       &res, false, NULL,
                                                       &len));
            s = csv ? csv_stream_coefficients(&c.rq, &res)
                    : codec_stream_response(c.id, &c.md, NULL, 0, &res, false,
                                            NULL);
            cr_assert_not_null(s, "the curves are formatted when read");
            text = malloc(clean_len + (1 << 20));
            n = read_all(s, text, clean_len + (1 << 20), pieces[which]);
            cr_expect(stream_failed(s), "%s, NaN %d: not failed",
                      csv ? "CSV" : "JSON", which);
            cr_expect_lt(n, clean_len);
            cr_expect(memcmp(text, clean, n) == 0,
                      "the bytes before the failure are not the clean ones");
            cr_expect_eq(stream_read(s, text, 4096), 0);
            cr_expect(stream_failed(s));
            free(text);
            free(clean);
            stream_free(s);
            computed_free(&c);
        }
    }
}

/* A NaN outside the large arrays (a harmonic's coefficient) is written
 * when the stream is built: no stream, the result freed with it. */
Test(stream, a_number_that_is_not_finite_in_the_literal_text_fails_at_once)
{
    for (int csv = 0; csv < 2; csv++) {
        struct computed c;
        struct ph_result res;
        struct ph_stream *s;

        compute(&c, &res);
        res.harmonics[0].coefficients[0] = NAN;
        s = csv ? csv_stream_coefficients(&c.rq, &res)
                : codec_stream_response(c.id, &c.md, NULL, 0, &res, false,
                                        NULL);
        cr_expect_null(s, "%s: built", csv ? "CSV" : "JSON");
        cr_expect_null(res.block, "the result was not taken");
        stream_free(s);
        computed_free(&c);
    }
}

/* A hand-made time history with an infinity among its forces, past the
 * first buffer's worth of text. */
Test(stream, a_simulate_stream_fails_on_a_force_that_is_not_finite)
{
    enum { N = 5000, M = 2 };
    struct ph_sim_query q = {20, 0.5, 1000, false};

    for (int csv = 0; csv < 2; csv++) {
        struct ph_sim_result r = {0};
        struct ph_stream *s;
        char buf[1000];
        size_t n = 0, got;

        r.m = M;
        r.samples = N;
        r.speed = 20;
        r.time = malloc(N * sizeof(double));
        r.force = malloc(N * M * sizeof(double));
        r.peak_force = calloc(M, sizeof(double));
        r.peak_time = calloc(M, sizeof(double));
        cr_assert(r.time && r.force && r.peak_force && r.peak_time);
        for (size_t i = 0; i < N; i++) {
            r.time[i] = (double)i / 1000.0;
            r.force[i] = r.force[N + i] = 100.0 * sin((double)i);
        }
        r.force[N + 3000] = -INFINITY;
        s = csv ? csv_stream_simulate(&r)
                : codec_stream_simulate("ab", &r, &q, false, NULL);
        cr_assert_not_null(s);
        cr_expect_null(r.time, "the stream took the result");
        while ((got = stream_read(s, buf, sizeof(buf))) > 0)
            n += got;
        cr_expect(stream_failed(s));
        cr_expect_geq(n, STREAM_BUFFER,
                      "the text before the infinity was "
                      "not read");
        stream_free(s);
    }
}

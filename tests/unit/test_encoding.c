/*
 * test_encoding: the content codings of encoding.h.  The decoder against
 * gzip made by zlib itself (compress2's deflate with the gzip wrapper):
 * round trips fed in two pieces split at every position, the limit met
 * exactly and passed by one byte, a 1000:1 bomb stopped with at most one
 * buffer inflated past the limit, concatenated members, corrupt,
 * truncated and trailing input.  Accept-Encoding and Content-Encoding
 * values, table-driven.  The encoder's output read back by zlib's inflate,
 * in push style (with a flush that makes what came before decodable) and
 * in pull style.
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "server/encoding.h"

/* ---- helpers ------------------------------------------------------------- */

struct buf {
    char *data;
    size_t len, cap;
    size_t pieces, largest; /* what a sink was handed */
};

static bool append(void *cls, const char *data, size_t n)
{
    struct buf *b = cls;

    cr_assert_gt(n, 0, "a sink is never handed an empty piece");
    if (b->len + n > b->cap) {
        b->cap = (b->len + n) * 2;
        b->data = realloc(b->data, b->cap);
        cr_assert_not_null(b->data);
    }
    memcpy(b->data + b->len, data, n);
    b->len += n;
    b->pieces++;
    if (n > b->largest)
        b->largest = n;
    return true;
}

static bool refuse_all(void *cls, const char *data, size_t n)
{
    (void)cls;
    (void)data;
    (void)n;
    return false;
}

/* gzip of in by zlib (new; *out_len its size). */
static char *gzip_of(const char *in, size_t n, int level, size_t *out_len)
{
    z_stream zs = {0};
    size_t cap = deflateBound(&zs, n) + 64;
    char *out = malloc(cap);

    cr_assert_not_null(out);
    cr_assert_eq(deflateInit2(&zs, level, Z_DEFLATED, 16 + MAX_WBITS, 8,
                              Z_DEFAULT_STRATEGY),
                 Z_OK);
    zs.next_in = (Bytef *)in;
    zs.avail_in = (uInt)n;
    zs.next_out = (Bytef *)out;
    zs.avail_out = (uInt)cap;
    cr_assert_eq(deflate(&zs, Z_FINISH), Z_STREAM_END);
    *out_len = zs.total_out;
    deflateEnd(&zs);
    return out;
}

/* in inflated by zlib, gzip members one after the other (new); false when
 * it is not whole gzip.  partial: a stream not yet ended is fine. */
static bool gunzip_by_zlib(const char *in, size_t n, bool partial,
                           struct buf *out)
{
    z_stream zs = {0};
    char chunk[4096];
    int rc = Z_OK;

    cr_assert_eq(inflateInit2(&zs, 16 + MAX_WBITS), Z_OK);
    zs.next_in = (Bytef *)in;
    zs.avail_in = (uInt)n;
    do {
        zs.next_out = (Bytef *)chunk;
        zs.avail_out = sizeof(chunk);
        rc = inflate(&zs, partial ? Z_SYNC_FLUSH : Z_NO_FLUSH);
        if (sizeof(chunk) - zs.avail_out > 0)
            append(out, chunk, sizeof(chunk) - zs.avail_out);
    } while (rc == Z_OK && (zs.avail_in > 0 || zs.avail_out == 0));
    inflateEnd(&zs);
    return rc == Z_STREAM_END || (partial && (rc == Z_OK || rc == Z_BUF_ERROR));
}

/* Text that compresses somewhat, like an answer's numbers. */
static char *sample_text(size_t n, unsigned seed)
{
    char *s = malloc(n + 1);

    cr_assert_not_null(s);
    for (size_t i = 0; i < n; i++) {
        seed = seed * 1103515245u + 12345u;
        s[i] = "0123456789.,-e[]{}\" "[(seed >> 16) % 20];
    }
    s[n] = '\0';
    return s;
}

/* Decodes in (n bytes, fed as pieces split at cut) with the limit. */
static enum encoding_result decode(const char *in, size_t n, size_t cut,
                                   size_t limit, struct buf *out, size_t *total)
{
    struct encoding_gunzip *d = encoding_gunzip_new(limit);
    enum encoding_result r;

    cr_assert_not_null(d);
    r = encoding_gunzip_feed(d, in, cut, append, out);
    if (r == ENCODING_OK)
        r = encoding_gunzip_feed(d, in + cut, n - cut, append, out);
    if (r == ENCODING_OK)
        r = encoding_gunzip_finish(d);
    if (total != NULL)
        *total = encoding_gunzip_total(d);
    encoding_gunzip_free(d);
    return r;
}

/* ---- the decoder --------------------------------------------------------- */

Test(encoding, decodes_what_it_is_fed_split_at_every_position)
{
    char *text = sample_text(3000, 7);
    size_t zlen;
    char *gz = gzip_of(text, 3000, 6, &zlen);

    for (size_t cut = 0; cut <= zlen; cut++) {
        struct buf out = {0};

        cr_assert_eq(decode(gz, zlen, cut, 3000, &out, NULL), ENCODING_OK,
                     "split at %zu", cut);
        cr_assert_eq(out.len, 3000, "split at %zu", cut);
        cr_assert(memcmp(out.data, text, 3000) == 0, "split at %zu", cut);
        free(out.data);
    }
    free(gz);
    free(text);
}

Test(encoding, decodes_byte_by_byte_and_hands_out_bounded_pieces)
{
    size_t n = 200000, zlen;
    char *text = sample_text(n, 3);
    char *gz = gzip_of(text, n, 9, &zlen);
    struct encoding_gunzip *d = encoding_gunzip_new(n);
    struct buf out = {0};

    for (size_t i = 0; i < zlen; i++)
        cr_assert_eq(encoding_gunzip_feed(d, gz + i, 1, append, &out),
                     ENCODING_OK);
    cr_assert_eq(encoding_gunzip_finish(d), ENCODING_OK);
    cr_assert_eq(out.len, n);
    cr_assert(memcmp(out.data, text, n) == 0);
    cr_assert_leq(out.largest, ENCODING_BUFFER);
    encoding_gunzip_free(d);
    free(out.data);
    free(gz);
    free(text);
}

Test(encoding, the_limit_is_met_exactly_and_refused_one_byte_past)
{
    size_t n = 50000, zlen;
    char *text = sample_text(n, 11);
    char *gz = gzip_of(text, n, 6, &zlen);
    struct buf out = {0};

    cr_assert_eq(decode(gz, zlen, zlen / 2, n, &out, NULL), ENCODING_OK);
    cr_assert_eq(out.len, n);
    free(out.data);
    out = (struct buf){0};
    cr_assert_eq(decode(gz, zlen, zlen / 2, n - 1, &out, NULL),
                 ENCODING_TOO_LARGE);
    cr_assert_leq(out.len, n - 1, "no byte past the limit reaches the sink");
    free(out.data);
    free(gz);
    free(text);
}

Test(encoding, a_bomb_stops_at_the_limit)
{
    /* 100 MB of zeros are about 100 kB of gzip (1000:1). */
    size_t n = 100u << 20, zlen, limit = 1u << 20, total;
    char *zeros = calloc(1, n);
    char *gz;
    struct buf out = {0};

    cr_assert_not_null(zeros);
    gz = gzip_of(zeros, n, 9, &zlen);
    free(zeros);
    cr_assert_lt(zlen, n / 500, "a bomb: %zu bytes", zlen);
    cr_assert_eq(decode(gz, zlen, zlen, limit, &out, &total),
                 ENCODING_TOO_LARGE);
    cr_assert_leq(out.len, limit);
    cr_assert_leq(total, limit + ENCODING_BUFFER,
                  "inflated %zu bytes for a limit of %zu", total, limit);
    cr_assert_gt(total, limit);
    free(out.data);
    free(gz);
}

Test(encoding, a_failed_decoder_stays_failed)
{
    size_t zlen;
    char *gz = gzip_of("hello", 5, 6, &zlen);
    struct encoding_gunzip *d = encoding_gunzip_new(100);
    struct buf out = {0};

    cr_assert_eq(encoding_gunzip_feed(d, gz, zlen, refuse_all, NULL),
                 ENCODING_STOPPED);
    cr_assert_eq(encoding_gunzip_feed(d, gz, zlen, append, &out),
                 ENCODING_STOPPED);
    cr_assert_eq(encoding_gunzip_finish(d), ENCODING_STOPPED);
    cr_assert_eq(out.len, 0);
    encoding_gunzip_free(d);
    free(gz);
}

Test(encoding, concatenated_members_decode_one_after_the_other)
{
    size_t la, lb;
    char *a = gzip_of("first,", 6, 6, &la);
    char *b = gzip_of("second", 6, 1, &lb);
    char *both = malloc(la + lb);
    struct buf out = {0};

    memcpy(both, a, la);
    memcpy(both + la, b, lb);
    for (size_t cut = 0; cut <= la + lb; cut++) {
        out.len = 0;
        cr_assert_eq(decode(both, la + lb, cut, 100, &out, NULL), ENCODING_OK,
                     "split at %zu", cut);
        cr_assert_eq(out.len, 12);
        cr_assert(memcmp(out.data, "first,second", 12) == 0);
    }
    free(out.data);
    free(both);
    free(a);
    free(b);
}

Test(encoding, corrupt_truncated_and_trailing_input_is_corrupt)
{
    char *text = sample_text(5000, 5);
    size_t zlen;
    char *gz = gzip_of(text, 5000, 6, &zlen);
    char *bad = malloc(zlen + 8);
    struct buf out = {0};

    /* Not gzip at all, and nothing. */
    cr_assert_eq(decode("{\"a\":1}", 7, 3, 100, &out, NULL), ENCODING_CORRUPT);
    cr_assert_eq(decode("", 0, 0, 100, &out, NULL), ENCODING_CORRUPT);
    /* Truncated anywhere, the trailer included. */
    for (size_t keep = 0; keep < zlen; keep += keep < 20 ? 1 : 97) {
        out.len = 0;
        cr_assert_eq(decode(gz, keep, keep / 2, 10000, &out, NULL),
                     ENCODING_CORRUPT, "%zu of %zu bytes", keep, zlen);
    }
    out.len = 0;
    cr_assert_eq(decode(gz, zlen - 1, 0, 10000, &out, NULL), ENCODING_CORRUPT);
    /* A flipped byte of the data or of the CRC. */
    memcpy(bad, gz, zlen);
    bad[zlen / 2] ^= 0x5a;
    out.len = 0;
    cr_assert_eq(decode(bad, zlen, 0, 10000, &out, NULL), ENCODING_CORRUPT);
    memcpy(bad, gz, zlen);
    bad[zlen - 6] ^= 1;
    out.len = 0;
    cr_assert_eq(decode(bad, zlen, 0, 10000, &out, NULL), ENCODING_CORRUPT);
    /* Garbage after the member, even one byte of it, even zeros. */
    static const char *const TRAILERS[] = {"x", "garbage!", "\0\0\0\0", "\x1f"};
    static const size_t TLEN[] = {1, 8, 4, 1};
    for (size_t i = 0; i < 4; i++) {
        memcpy(bad, gz, zlen);
        memcpy(bad + zlen, TRAILERS[i], TLEN[i]);
        out.len = 0;
        cr_assert_eq(decode(bad, zlen + TLEN[i], zlen, 10000, &out, NULL),
                     ENCODING_CORRUPT, "trailer %zu", i);
    }
    free(out.data);
    free(bad);
    free(gz);
    free(text);
}

/* ---- header values ------------------------------------------------------- */

struct accept_case {
    const char *value;
    bool gzip, identity_refused;
};

static const struct accept_case ACCEPTS[] = {
    {NULL, false, false},
    {"", false, false},
    {"gzip", true, false},
    {"GZip", true, false},
    {"x-gzip", true, false},
    {"deflate, gzip;q=0.5", true, false},
    {"gzip;q=0", false, false},
    {"gzip;Q=0.000", false, false},
    {"gzip;q=0.001", true, false},
    {"gzip; q=1.000", true, false},
    {"gzip;q=1.5", false, false}, /* does not parse: ignored */
    {"gzip;q=0.1234", false, false},
    {"br, deflate", false, false},
    {"*", true, false},
    {"*;q=0", false, true},
    {"*;q=0, gzip", true, true},
    {"gzip;q=0, *", false, false}, /* the coding's own q first */
    {"identity;q=0", false, true},
    {"identity;q=0, gzip", true, true},
    {"*;q=0, identity", false, false},
    {"gzip;q=0, gzip;q=0.8", true, false}, /* twice: the larger q */
    {" gzip ; q=0.5 , identity ; q=0 ", true, true},
    {"gzip, br", true, false},     /* several lines, joined */
    {"gzip;level=9", true, false}, /* other parameters ignored */
    {",,gzip,,", true, false},     /* empty elements */
    {"gzip;q", false, false},      /* no value: ignored */
    {"gzip q=0", false, false},    /* no ';': ignored */
};

Test(encoding, accept_encoding_as_rfc_9110_reads_it)
{
    for (size_t i = 0; i < sizeof(ACCEPTS) / sizeof(ACCEPTS[0]); i++) {
        struct encoding_accept a = encoding_parse_accept(ACCEPTS[i].value);

        cr_assert_eq(a.gzip, ACCEPTS[i].gzip, "gzip of \"%s\"",
                     ACCEPTS[i].value ? ACCEPTS[i].value : "(none)");
        cr_assert_eq(a.identity_refused, ACCEPTS[i].identity_refused,
                     "identity of \"%s\"",
                     ACCEPTS[i].value ? ACCEPTS[i].value : "(none)");
    }
}

struct coding_case {
    const char *value;
    unsigned gzip, other;
};

static const struct coding_case CODINGS[] = {
    {"", 0, 0},           {"identity", 0, 0},       {"IDENTITY, ,", 0, 0},
    {"gzip", 1, 0},       {"x-gzip", 1, 0},         {" GZIP ", 1, 0},
    {"gzip, gzip", 2, 0}, {"gzip, identity", 1, 0}, {"br", 0, 1},
    {"deflate", 0, 1},    {"compress", 0, 1},       {"gzip, br", 1, 1},
    {"gzip;q=1", 0, 1},
};

Test(encoding, content_encoding_counts_its_codings)
{
    struct encoding_codings c = {0, 0};

    for (size_t i = 0; i < sizeof(CODINGS) / sizeof(CODINGS[0]); i++) {
        c = (struct encoding_codings){0, 0};
        encoding_count_codings(CODINGS[i].value, &c);
        cr_assert_eq(c.gzip, CODINGS[i].gzip, "\"%s\"", CODINGS[i].value);
        cr_assert_eq(c.other, CODINGS[i].other, "\"%s\"", CODINGS[i].value);
    }
    /* Two header lines add up. */
    c = (struct encoding_codings){0, 0};
    encoding_count_codings("gzip", &c);
    encoding_count_codings("gzip", &c);
    cr_assert_eq(c.gzip, 2);
    encoding_count_codings(NULL, &c);
    cr_assert_eq(c.gzip, 2);
}

/* ---- the encoder --------------------------------------------------------- */

Test(encoding, what_the_encoder_writes_gunzips_to_its_input)
{
    static const int LEVELS[] = {1, 6, 9};
    size_t n = 300000;
    char *text = sample_text(n, 13);

    for (size_t l = 0; l < 3; l++) {
        struct encoding_gzip *z = encoding_gzip_new(LEVELS[l]);
        struct buf gz = {0}, back = {0};

        cr_assert_not_null(z);
        /* Pieces of every size from 1 to 9999 bytes. */
        for (size_t at = 0, k = 1; at < n; k = k * 7 % 10000 + 1) {
            size_t piece = k < n - at ? k : n - at;

            cr_assert_eq(encoding_gzip_write(z, text + at, piece, append, &gz),
                         ENCODING_OK);
            at += piece;
        }
        cr_assert_eq(encoding_gzip_end(z, append, &gz), ENCODING_OK);
        cr_assert_eq(encoding_gzip_write(z, "x", 1, append, &gz),
                     ENCODING_CORRUPT, "a write after the end");
        cr_assert_eq(encoding_gzip_total_in(z), n);
        cr_assert_eq(encoding_gzip_total_out(z), gz.len);
        cr_assert_lt(gz.len, n, "level %d compresses", LEVELS[l]);
        cr_assert_leq(gz.largest, ENCODING_BUFFER);
        cr_assert(gunzip_by_zlib(gz.data, gz.len, false, &back));
        cr_assert_eq(back.len, n);
        cr_assert(memcmp(back.data, text, n) == 0);
        encoding_gzip_free(z);
        free(gz.data);
        free(back.data);
    }
    cr_assert_null(encoding_gzip_new(0));
    cr_assert_null(encoding_gzip_new(10));
    free(text);
}

Test(encoding, an_empty_stream_is_still_gzip)
{
    struct encoding_gzip *z = encoding_gzip_new(1);
    struct buf gz = {0}, back = {0};

    cr_assert_eq(encoding_gzip_end(z, append, &gz), ENCODING_OK);
    cr_assert(gunzip_by_zlib(gz.data, gz.len, false, &back));
    cr_assert_eq(back.len, 0);
    encoding_gzip_free(z);
    free(gz.data);
    free(back.data);
}

Test(encoding, a_flush_makes_what_was_written_decodable)
{
    static const char *const LINES[] = {"{\"line\":1}\n", "{\"line\":2}\n",
                                        "{\"line\":3}\n"};
    struct encoding_gzip *z = encoding_gzip_new(6);
    struct buf gz = {0};
    size_t sofar = 0;

    for (size_t i = 0; i < 3; i++) {
        struct buf back = {0};

        cr_assert_eq(
            encoding_gzip_write(z, LINES[i], strlen(LINES[i]), append, &gz),
            ENCODING_OK);
        cr_assert_eq(encoding_gzip_flush(z, append, &gz), ENCODING_OK);
        sofar += strlen(LINES[i]);
        /* The stream has not ended, and every line so far decodes. */
        cr_assert(gunzip_by_zlib(gz.data, gz.len, true, &back));
        cr_assert_eq(back.len, sofar, "after line %zu", i + 1);
        cr_assert(memcmp(back.data + sofar - strlen(LINES[i]), LINES[i],
                         strlen(LINES[i])) == 0);
        free(back.data);
    }
    /* Twice in a row: no harm. */
    cr_assert_eq(encoding_gzip_flush(z, append, &gz), ENCODING_OK);
    cr_assert_eq(encoding_gzip_end(z, append, &gz), ENCODING_OK);
    {
        struct buf back = {0};

        cr_assert(gunzip_by_zlib(gz.data, gz.len, false, &back));
        cr_assert_eq(back.len, sofar);
        free(back.data);
    }
    encoding_gzip_free(z);
    free(gz.data);
}

Test(encoding, a_sink_that_stops_stops_the_encoder)
{
    char *text = sample_text(100000, 2);
    struct encoding_gzip *z = encoding_gzip_new(1);

    cr_assert_eq(encoding_gzip_write(z, text, 100000, refuse_all, NULL),
                 ENCODING_STOPPED);
    cr_assert_eq(encoding_gzip_end(z, refuse_all, NULL), ENCODING_STOPPED);
    encoding_gzip_free(z);
    free(text);
}

/* A source over a text, giving at most `piece` bytes a read, or failing
 * once `fail_at` bytes are given. */
struct source {
    const char *text;
    size_t len, at, piece, fail_at;
};

static long source_read(void *cls, char *buf, size_t max)
{
    struct source *s = cls;
    size_t n = s->len - s->at;

    if (s->at >= s->fail_at)
        return -1;
    if (n > max)
        n = max;
    if (n > s->piece)
        n = s->piece;
    memcpy(buf, s->text + s->at, n);
    s->at += n;
    return (long)n;
}

Test(encoding, pulled_gzip_fills_each_buffer_and_gunzips_to_the_source)
{
    static const size_t OUTS[] = {1, 7, 100, 4096, 65536};
    size_t n = 250000;
    char *text = sample_text(n, 21);

    for (size_t o = 0; o < sizeof(OUTS) / sizeof(OUTS[0]); o++) {
        struct encoding_gzip *z = encoding_gzip_new(1);
        struct source src = {text, n, 0, 999, (size_t)-1};
        struct buf gz = {0}, back = {0};
        char *out = malloc(OUTS[o]);
        long got, last = -2;

        while ((got = encoding_gzip_read(z, source_read, &src, out, OUTS[o])) >
               0) {
            /* Only the last piece may be short. */
            cr_assert(last == -2 || (size_t)last == OUTS[o]);
            append(&gz, out, (size_t)got);
            last = got;
        }
        cr_assert_eq(got, 0);
        cr_assert_eq(encoding_gzip_read(z, source_read, &src, out, OUTS[o]), 0,
                     "the end stays the end");
        cr_assert(gunzip_by_zlib(gz.data, gz.len, false, &back));
        cr_assert_eq(back.len, n);
        cr_assert(memcmp(back.data, text, n) == 0);
        encoding_gzip_free(z);
        free(out);
        free(gz.data);
        free(back.data);
    }
    free(text);
}

Test(encoding, a_failing_source_fails_the_pull)
{
    char *text = sample_text(100000, 9);
    struct encoding_gzip *z = encoding_gzip_new(1);
    struct source src = {text, 100000, 0, 4096, 50000};
    char out[1024];
    long got;

    while ((got = encoding_gzip_read(z, source_read, &src, out, sizeof(out))) >
           0)
        ;
    cr_assert_eq(got, -1);
    cr_assert_eq(encoding_gzip_read(z, source_read, &src, out, sizeof(out)),
                 -1);
    encoding_gzip_free(z);
    free(text);
}

Test(encoding, the_held_bytes_are_counted)
{
    cr_assert_gt(encoding_gunzip_held_bytes(), 32768);
    cr_assert_gt(encoding_gzip_held_bytes(1), 256 * 1024);
}

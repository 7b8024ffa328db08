/*
 * write: the bounded buffer of the JSON layer (src/json/write.h).  A write
 * past the maximum fails with WRITE_TOO_LARGE, not as an allocation
 * failure, leaves the text before it as it was, never allocates past the
 * maximum, and fails the document at write_finish.
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "json/utf8.h"
#include "json/write.h"

/* The text so far, for assertions (the buffer stays readable). */
static void assert_text(const struct write *w, const char *want)
{
    cr_assert_eq(w->len, strlen(want));
    cr_assert(w->len == 0 || memcmp(w->buf, want, w->len) == 0,
              "buffer holds %.*s", (int)w->len, w->buf);
}

Test(write, bytes_up_to_the_maximum_fit_exactly)
{
    struct write w;
    char *s;
    size_t len = 0;

    cr_assert(write_init(&w, 0, 8));
    WRITE_LIT(&w, "abcd");
    WRITE_LIT(&w, "efgh");
    cr_assert_eq(w.status, WRITE_OK);
    cr_assert_leq(w.cap, 9, "allocated %zu past the maximum", w.cap);
    s = write_finish(&w, &len);
    cr_assert_not_null(s);
    cr_assert_eq(len, 8);
    cr_assert_str_eq(s, "abcdefgh");
    free(s);
}

Test(write, a_write_past_the_maximum_fails_cleanly)
{
    struct write w;

    cr_assert(write_init(&w, 4, 10));
    WRITE_LIT(&w, "abcdef");
    WRITE_LIT(&w, "ghijk"); /* 11 > 10 */
    cr_assert_eq(w.status, WRITE_TOO_LARGE);
    assert_text(&w, "abcdef");
    cr_assert_leq(w.cap, 11);
    /* Later writes do nothing, even ones that would fit. */
    write_char(&w, 'x');
    write_uint(&w, 7);
    assert_text(&w, "abcdef");
    cr_assert_eq(w.status, WRITE_TOO_LARGE);
    cr_assert_null(write_finish(&w, NULL));
    cr_assert_eq(w.status, WRITE_TOO_LARGE, "the status outlives finish");
    cr_assert_null(w.buf);
}

Test(write, numbers_near_the_maximum_are_exact)
{
    struct write w;
    const double x[] = {1.0, 2.5};
    char *s;

    /* dtoa_format needs scratch bytes past its text: near the maximum the
     * number still fits when its text does. */
    cr_assert(write_init(&w, 0, 13));
    write_real(&w, 0.5); /* "0.5" */
    write_char(&w, ',');
    write_reals(&w, x, 2); /* "[1.0,2.5]": 13 bytes in all */
    cr_assert_eq(w.status, WRITE_OK);
    assert_text(&w, "0.5,[1.0,2.5]");
    cr_assert_leq(w.cap, 14);
    write_real(&w, 3.0);
    cr_assert_eq(w.status, WRITE_TOO_LARGE);
    assert_text(&w, "0.5,[1.0,2.5]");
    write_free(&w);

    /* A list that does not fit leaves no half of itself. */
    cr_assert(write_init(&w, 0, 8));
    write_char(&w, '=');
    write_reals(&w, x, 2);
    cr_assert_eq(w.status, WRITE_TOO_LARGE);
    assert_text(&w, "=");
    write_free(&w);

    cr_assert(write_init(&w, 0, WRITE_UNBOUNDED));
    write_reals(&w, x, 2);
    s = write_finish(&w, NULL);
    cr_assert_str_eq(s, "[1.0,2.5]");
    free(s);
}

Test(write, a_string_past_the_maximum_leaves_no_half_string)
{
    struct write w;

    cr_assert(write_init(&w, 0, 12));
    write_cstring(&w, "ab");        /* "ab": 4 bytes */
    write_cstring(&w, "c\"d\ne\t"); /* 12 escaped: past 12 */
    cr_assert_eq(w.status, WRITE_TOO_LARGE);
    assert_text(&w, "\"ab\"");
    write_free(&w);
}

Test(write, too_large_is_not_an_invalid_value)
{
    struct write w;

    cr_assert(write_init(&w, 0, 100));
    write_real(&w, NAN);
    cr_assert_eq(w.status, WRITE_INVALID);
    cr_assert_null(write_finish(&w, NULL));

    cr_assert(write_init(&w, 0, 100));
    write_cstring(&w, "\xff");
    cr_assert_eq(w.status, WRITE_INVALID);
    assert_text(&w, "");
    cr_assert_null(write_finish(&w, NULL));

    cr_assert(write_init(&w, 0, 100));
    write_cstring_ascii(&w, "caf\xc3\xa9 \xf0\x9f\x98\x80");
    cr_assert_eq(w.status, WRITE_OK);
    write_char(&w, '\0');
    cr_assert_str_eq(w.buf, "\"caf\\u00E9 \\uD83D\\uDE00\"");
    write_free(&w);
}

/*
 * write_reals_part: an array written a piece at a time, each piece ending
 * once the text reaches `until` (a stream's buffer), is write_reals' text
 * for every piece size, from 1 byte (a number a piece) to all at once, and
 * the lengths 0, 1 and many; a piece never passes until by more than one
 * number and its comma.
 */
Test(write, an_array_in_pieces_is_the_array_at_once)
{
    static const size_t LENS[] = {0, 1, 2, 37, 1000};
    static const size_t STEPS[] = {1, 2, 25, 41, 100, 4096, SIZE_MAX};
    double x[1000];

    for (size_t i = 0; i < 1000; i++)
        x[i] = (i % 3 == 0 ? -1.0 : 1.0) * (double)i * 1.0e-3 * (double)(i % 7);
    for (size_t l = 0; l < sizeof(LENS) / sizeof(LENS[0]); l++) {
        size_t n = LENS[l], want_len;
        struct write want;
        char *ws;

        cr_assert(write_init(&want, 0, WRITE_UNBOUNDED));
        write_reals(&want, x, n);
        ws = write_finish(&want, &want_len);
        cr_assert_not_null(ws);
        for (size_t s = 0; s < sizeof(STEPS) / sizeof(STEPS[0]); s++) {
            struct write w;
            size_t at = 0, pieces = 0, len = 0;
            bool done = false;
            char *got;

            cr_assert(write_init(&w, 0, WRITE_UNBOUNDED));
            while (!done) {
                size_t until =
                    STEPS[s] == SIZE_MAX ? SIZE_MAX : w.len + STEPS[s];

                done = write_reals_part(&w, x, n, &at, until);
                cr_assert_eq(w.status, WRITE_OK);
                if (until != SIZE_MAX)
                    cr_assert_leq(w.len, until + DTOA_BUFSIZE + 1);
                cr_assert_lt(++pieces, 100000, "no progress");
            }
            cr_expect_eq(at, n + 2);
            got = write_finish(&w, &len);
            cr_expect(len == want_len && strcmp(got, ws) == 0,
                      "%zu numbers in steps of %zu: %s", n, STEPS[s], got);
            free(got);
        }
        free(ws);
    }
}

/* A number that is not finite fails the array where it stands, whatever
 * the pieces: WRITE_INVALID, and the numbers before it written. */
Test(write, an_array_in_pieces_fails_at_a_non_finite_number)
{
    double x[100];
    struct write w;
    size_t at = 0;

    for (size_t i = 0; i < 100; i++)
        x[i] = (double)i;
    x[60] = NAN;
    cr_assert(write_init(&w, 0, WRITE_UNBOUNDED));
    while (w.status == WRITE_OK &&
           !write_reals_part(&w, x, 100, &at, w.len + 50))
        ;
    cr_expect_eq(w.status, WRITE_INVALID);
    cr_expect_leq(at, 61);
    cr_expect(w.len > 0 && w.len < 61 * 5);
    write_free(&w);
}

/* The plain-run scan (eight bytes at a time) stops at the first byte a
 * JSON string cannot hold as it is, wherever it sits in a word, for every
 * byte value: the same answer as the byte-by-byte rule. */
Test(write, the_plain_run_stops_at_every_byte_that_is_not_plain)
{
    unsigned char buf[24];

    for (int c = 0; c < 256; c++) {
        bool plain = c >= 0x20 && c < 0x80 && c != '"' && c != '\\';

        for (size_t at = 0; at < sizeof(buf); at++) {
            size_t run;

            memset(buf, 'a', sizeof(buf));
            buf[at] = (unsigned char)c;
            run = utf8_plain_run(buf, buf + sizeof(buf));
            cr_assert_eq(run, plain ? sizeof(buf) : at,
                         "byte 0x%02x at %zu: %zu", c, at, run);
            /* And with the end inside the word. */
            run = utf8_plain_run(buf, buf + at);
            cr_assert_eq(run, at, "end at %zu: %zu", at, run);
        }
    }
}

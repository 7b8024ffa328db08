/*
 * write: the bounded buffer of the JSON layer (src/json/write.h).  A write
 * past the maximum fails with WRITE_TOO_LARGE, not as an allocation
 * failure, leaves the text before it as it was, never allocates past the
 * maximum, and fails the document at write_finish.
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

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

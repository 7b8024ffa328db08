/*
 * test_dtoa: dtoa_format (src/json/dtoa.c) prints every finite double so that
 * strtod reads back the same bits, in at most 24 characters, as a JSON
 * number that jansson reads as the same real.
 *
 * Round trips: DTOA_ROUNDTRIPS (default 20 million) random bit patterns
 * from a fixed-seed xorshift (non-finite ones skipped) plus as many doubles
 * of few decimal digits, and edge cases: zeros, subnormals, DBL_MIN,
 * DBL_MAX, every power of two and of ten, integers 0 .. 10000, the paper's
 * values, each with both signs.  A hundredth of the random ones and all
 * the edge cases also go through json_loads.  The exact text of a few
 * values pins the form (".0" after integral values, "1e-7", no '+').
 * A two-hundredth as many again are compared digit by digit with glibc's
 * correctly rounded printf at the least precision that reads back: the
 * text is the shortest, and the nearest of the shortest (the promise of
 * Schubfach, src/json/dtoa.c).  dtoa_format_list is the same texts joined by
 * commas, and refuses a non-finite value anywhere in the list.
 */
#include <criterion/criterion.h>
#include <float.h>
#include <jansson.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json/dtoa.h"

#define DEFAULT_ROUNDTRIPS 20000000UL
#define MAX_LEN            24

static unsigned long roundtrips(void)
{
    const char *s = getenv("DTOA_ROUNDTRIPS");
    char *end;
    unsigned long n;

    if (s == NULL || *s == '\0')
        return DEFAULT_ROUNDTRIPS;
    n = strtoul(s, &end, 10);
    cr_assert(*end == '\0' && n > 0, "DTOA_ROUNDTRIPS=%s: want a count", s);
    return n;
}

static uint64_t xorshift(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}

static uint64_t bits_of(double x)
{
    uint64_t b;

    memcpy(&b, &x, sizeof(b));
    return b;
}

static double of_bits(uint64_t b)
{
    double x;

    memcpy(&x, &b, sizeof(x));
    return x;
}

/* A JSON number (RFC 8259) with a '.' or an 'e', so a real. */
static bool json_real_text(const char *s)
{
    const char *p = s;
    bool frac = false, exp = false;

    if (*p == '-')
        p++;
    if (*p == '0')
        p++;
    else if (*p >= '1' && *p <= '9')
        while (*p >= '0' && *p <= '9')
            p++;
    else
        return false;
    if (*p == '.') {
        frac = true;
        if (!(*++p >= '0' && *p <= '9'))
            return false;
        while (*p >= '0' && *p <= '9')
            p++;
    }
    if (*p == 'e') {
        exp = true;
        if (*++p == '-')
            p++;
        if (!(*p >= '1' && *p <= '9')) /* no '+', no leading zeros */
            return false;
        while (*p >= '0' && *p <= '9')
            p++;
    }
    return *p == '\0' && (frac || exp);
}

/* x printed and read back by strtod: the same bits, the length bound. */
static void check_strtod(double x)
{
    char buf[DTOA_BUFSIZE];
    size_t len = dtoa_format(x, buf);
    double y = strtod(buf, NULL);

    cr_assert(len == strlen(buf) && len > 0 && len <= MAX_LEN,
              "%a: \"%s\" has length %zu", x, buf, len);
    cr_assert(bits_of(x) == bits_of(y), "%a: \"%s\" reads back as %a", x, buf,
              y);
}

/* The same, through jansson and the JSON grammar. */
static void check_json(double x)
{
    char buf[DTOA_BUFSIZE], doc[DTOA_BUFSIZE + 2];
    json_error_t err;
    json_t *a, *v;
    double y;

    dtoa_format(x, buf);
    cr_assert(json_real_text(buf), "%a: \"%s\" is not a JSON real", x, buf);
    snprintf(doc, sizeof(doc), "[%s]", buf);
    a = json_loads(doc, 0, &err);
    cr_assert_not_null(a, "%a: \"%s\": %s", x, buf, err.text);
    v = json_array_get(a, 0);
    cr_assert(json_is_real(v), "%a: \"%s\" is not read as a real", x, buf);
    y = json_real_value(v);
    cr_assert(y == x && signbit(y) == signbit(x), "%a: \"%s\" reads as %a", x,
              buf, y);
    json_decref(a);
}

static void check(double x)
{
    check_strtod(x);
    check_strtod(-x);
    check_json(x);
    check_json(-x);
}

Test(dtoa, edge_cases)
{
    static const double some[] = {0.0,
                                  DBL_TRUE_MIN,
                                  4.9e-324,
                                  5e-324,
                                  1e-323,
                                  DBL_MIN,
                                  DBL_MIN - DBL_TRUE_MIN, /* last subnormal */
                                  DBL_MIN + DBL_TRUE_MIN,
                                  DBL_MAX,
                                  1.7976931348623157e308,
                                  DBL_EPSILON,
                                  0.1,
                                  0.2,
                                  0.3,
                                  1.0 / 3.0,
                                  2.0 / 3.0,
                                  9007199254740992.0, /* 2^53 */
                                  9007199254740994.0, /* 2^53 + 2 */
                                  9007199254740991.0,
                                  1e16,
                                  1e17,
                                  123456789012345678.0,
                                  1e-4,
                                  1e-5,
                                  23906.91634642426,
                                  14.285633759783408,
                                  392266.0,
                                  2.4e7,
                                  8e6,
                                  0.005,
                                  1.5e300,
                                  1e-7};

    for (size_t i = 0; i < sizeof(some) / sizeof(some[0]); i++)
        check(some[i]);
    check(-0.0);
    for (int e = -1074; e <= 1023; e++) {
        double p = ldexp(1.0, e);

        check(p);
        check(nextafter(p, 0.0));
        check(nextafter(p, INFINITY));
    }
    for (int e = -323; e <= 308; e++) {
        char s[16];
        double p;

        snprintf(s, sizeof(s), "1e%d", e);
        p = strtod(s, NULL);
        check(p);
        check(nextafter(p, 0.0));
        check(nextafter(p, INFINITY));
    }
    for (int n = 0; n <= 10000; n++)
        check((double)n);
}

static void expect_text(double x, const char *want)
{
    char buf[DTOA_BUFSIZE];
    size_t len = dtoa_format(x, buf);

    cr_assert_str_eq(buf, want, "%a: \"%s\", want \"%s\"", x, buf, want);
    cr_assert_eq(len, strlen(want));
}

Test(dtoa, form)
{
    expect_text(0.0, "0.0");
    expect_text(-0.0, "-0.0");
    expect_text(1.0, "1.0");
    expect_text(20.0, "20.0");
    expect_text(-392266.0, "-392266.0");
    expect_text(9007199254740992.0, "9007199254740992.0");
    expect_text(1e16, "10000000000000000.0");
    expect_text(1e17, "1e17");
    expect_text(0.1, "0.1");
    expect_text(0.005, "0.005");
    expect_text(1e-4, "0.0001");
    expect_text(1.5e-5, "1.5e-5");
    expect_text(1e-7, "1e-7");
    expect_text(1.5e300, "1.5e300");
    expect_text(5e-324, "5e-324");
    /* The two least subnormals, which Schubfach's scaling cannot reach,
     * and the first that it does. */
    expect_text(2 * DBL_TRUE_MIN, "1e-323");
    expect_text(3 * DBL_TRUE_MIN, "1.5e-323");
    expect_text(DBL_MAX, "1.7976931348623157e308");
    expect_text(DBL_MIN, "2.2250738585072014e-308");
    expect_text(23906.91634642426, "23906.91634642426");
    expect_text(14.285633759783408, "14.285633759783408");
    expect_text(1.0 / 3.0, "0.3333333333333333");
    expect_text(-2.5, "-2.5");
    /* Exactly halfway between two 16-digit decimals: ties go to even
     * (Grisu2 gave ...5937). */
    expect_text(813416969710.59375, "813416969710.5938");
    /* The nearest of the 17-digit decimals (Grisu2 gave ...096e-8). */
    expect_text(0x1.69cadaa6d8d47p-25, "4.2118178547927095e-8");
    /* 16 digits suffice for this integer (Grisu2 printed all 17). */
    expect_text(58746139125953056.0, "58746139125953060.0");
}

Test(dtoa, non_finite_is_refused)
{
    char buf[DTOA_BUFSIZE] = "x";

    cr_assert_eq(dtoa_format(NAN, buf), 0);
    cr_assert_str_eq(buf, "");
    cr_assert_eq(dtoa_format(INFINITY, buf), 0);
    cr_assert_eq(dtoa_format(-INFINITY, buf), 0);
}

/* The list form is the single form joined by commas, and refuses the
 * first non-finite value wherever it is. */
Test(dtoa, list_is_the_numbers_joined_by_commas)
{
    double x[300];
    char got[300 * (DTOA_BUFSIZE + 1)], want[300 * (DTOA_BUFSIZE + 1)];
    size_t n = 0, len;
    uint64_t s = 12345;

    for (int i = 0; i < 300; i++) {
        s = s * 6364136223846793005u + 1442695040888963407u;
        x[i] = i % 3 == 0   ? (double)(s >> 11) * 0x1p-53 * pow(10, i % 40 - 20)
               : i % 3 == 1 ? -(double)(i * 7)
                            : 1.0 / (i + 1);
    }
    for (int i = 0; i < 300; i++) {
        if (i > 0)
            want[n++] = ',';
        n += dtoa_format(x[i], want + n);
    }
    len = dtoa_format_list(x, 300, got);
    cr_assert_eq(len, n);
    cr_assert(memcmp(got, want, n) == 0, "%.*s", (int)n, got);
    cr_assert_eq(dtoa_format_list(x, 0, got), 0);
    x[150] = NAN;
    cr_assert_eq(dtoa_format_list(x, 300, got), (size_t)-1);
    x[150] = 1.0;
    x[299] = -INFINITY;
    cr_assert_eq(dtoa_format_list(x, 300, got), (size_t)-1);
    x[0] = INFINITY;
    cr_assert_eq(dtoa_format_list(x, 1, got), (size_t)-1);
}

Test(dtoa, random_bit_patterns_round_trip)
{
    unsigned long n = roundtrips(), done = 0;
    uint64_t s = UINT64_C(0x9E3779B97F4A7C15);

    while (done < n) {
        double x = of_bits(xorshift(&s));

        if (!isfinite(x))
            continue;
        check_strtod(x);
        if (done % 100 == 0)
            check_json(x);
        done++;
    }
    cr_assert_eq(done, n);
}

/* The digits of x's text, without sign, point, exponent or the zeros that
 * lead or trail them, and the decimal exponent of the first. */
static void digits_of(const char *text, char *digits, int *e10)
{
    char all[DTOA_BUFSIZE];
    size_t n = 0, point = SIZE_MAX, first = 0;
    const char *p = text;
    int e = 0;

    if (*p == '-')
        p++;
    for (; *p != '\0' && *p != 'e'; p++) {
        if (*p == '.')
            point = n;
        else
            all[n++] = *p;
    }
    if (*p == 'e')
        e = atoi(p + 1);
    if (point == SIZE_MAX)
        point = n;
    while (first + 1 < n && all[first] == '0')
        first++;
    *e10 = (int)point - 1 - (int)first + e;
    while (n > first + 1 && all[n - 1] == '0')
        n--;
    memcpy(digits, all + first, n - first);
    digits[n - first] = '\0';
}

/*
 * The text is the shortest that reads back, and of those the nearest to
 * x, ties to even: the same digits as printf's correctly rounded "%.*e" at
 * the least precision that reads back.  The one exception is allowed: a
 * power of two, whose lower neighbour is nearer than its upper, can have a
 * shortest text on its wide side that "%.*e" (nearest first) passes over.
 */
Test(dtoa, shortest_and_nearest)
{
    unsigned long n = roundtrips() / 100, checked = 0;
    uint64_t s = UINT64_C(0xD1B54A32D192ED03);

    for (unsigned long i = 0; i < n; i++) {
        uint64_t r = xorshift(&s);
        double x = i % 2 == 0 ? of_bits(r)
                              : (double)(r >> 11) * 0x1p-53 *
                                    pow(10.0, (double)(int)(r % 24) - 12);
        char buf[DTOA_BUFSIZE], ref[40], want[24], got[24];
        int want_e = 0, got_e;

        if (!isfinite(x) || x == 0.0)
            continue;
        dtoa_format(x, buf);
        for (int prec = 1; prec <= 17; prec++) {
            snprintf(ref, sizeof(ref), "%.*e", prec - 1, x);
            if (strtod(ref, NULL) == x)
                break;
        }
        digits_of(ref, want, &want_e);
        digits_of(buf, got, &got_e);
        if ((bits_of(x) & ((UINT64_C(1) << 52) - 1)) == 0) {
            cr_assert(strlen(got) <= strlen(want), "%a: \"%s\", printf \"%s\"",
                      x, buf, ref);
            continue;
        }
        cr_assert(strcmp(got, want) == 0 && got_e == want_e,
                  "%a: \"%s\", printf's shortest is \"%s\"", x, buf, ref);
        checked++;
    }
    cr_assert_gt(checked, n / 3);
}

/* Doubles of 1 to 17 decimal digits (m / 10^j, m * 10^j), the kind a
 * request carries, whose shortest text is short. */
Test(dtoa, short_decimals_round_trip)
{
    unsigned long n = roundtrips() / 4;
    uint64_t s = UINT64_C(88172645463325252);

    for (unsigned long i = 0; i < n; i++) {
        uint64_t r = xorshift(&s);
        int digits = 1 + (int)(r % 17), e = (int)(r >> 8 & 0x3FF) % 600 - 300;
        uint64_t m = (r >> 20) % 100000000000000000ULL;
        char text[48];
        double x;

        for (int d = digits; d < 17; d++)
            m /= 10;
        snprintf(text, sizeof(text), "%llue%d", (unsigned long long)m, e);
        x = strtod(text, NULL);
        if (isfinite(x)) /* up to 1.7e316 was asked for */
            check_strtod(x);
    }
}

/*
 * test_trig: the engine's inline sine and cosine (src/engine/trig.h)
 * against glibc's, which are correctly rounded in all but rare cases.
 *
 * trig_sincos: 4 million arguments from a fixed-seed xorshift, log-uniform
 * in magnitude from 1e-9 to 1e5 (the reduced range) with both signs, plus
 * multiples of pi/2 and pi/4 and their neighbours, where the reduction and
 * the quadrants meet; the difference from glibc is at most 2^-52 in
 * absolute value (the engine needs these only to absolute accuracy) and
 * at most 2 ulp of glibc's value where that is above 1e-3.  Above 1e5,
 * infinities and NaNs go to libm: equal results there.
 *
 * trig_sinpi_half, trig_cospi_quarter: within 2 ulp of glibc's
 * sin(pi r) and cos(pi r) on a million r each, and exactly 0 and 1 at 0.
 */
#include <criterion/criterion.h>
#include <float.h>
#include <math.h>
#include <stdint.h>

#include "engine/trig.h"

static uint64_t rng = 0x9e3779b97f4a7c15u;

static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

/* Uniform in [0, 1). */
static double unit(void)
{
    return (double)(next() >> 11) * 0x1p-53;
}

static double ulps(double got, double want)
{
    double u = nextafter(fabs(want), INFINITY) - fabs(want);

    return fabs(got - want) / u;
}

static void check_sincos(double x)
{
    double s, c, gs = sin(x), gc = cos(x);

    trig_sincos(x, &s, &c);
    cr_assert_leq(fabs(s - gs), 0x1p-52, "sin(%a): %a, glibc %a", x, s, gs);
    cr_assert_leq(fabs(c - gc), 0x1p-52, "cos(%a): %a, glibc %a", x, c, gc);
    if (fabs(gs) > 1e-3)
        cr_assert_leq(ulps(s, gs), 2.0, "sin(%a): %a, glibc %a", x, s, gs);
    if (fabs(gc) > 1e-3)
        cr_assert_leq(ulps(c, gc), 2.0, "cos(%a): %a, glibc %a", x, c, gc);
}

Test(trig, sincos_is_glibcs_to_an_ulp_or_two)
{
    for (int i = 0; i < 4000000; i++) {
        double mag = pow(10.0, -9.0 + 14.0 * unit());

        check_sincos(next() & 1 ? mag : -mag);
    }
    for (int n = -64000; n <= 64000; n += 7) {
        double q = n * (M_PI / 4);

        check_sincos(q);
        check_sincos(nextafter(q, INFINITY));
        check_sincos(nextafter(q, -INFINITY));
    }
    check_sincos(0.0);
    check_sincos(TRIG_REDUCED_MAX);
    check_sincos(-TRIG_REDUCED_MAX);
}

Test(trig, beyond_the_range_it_is_libm)
{
    const double xs[] = {nextafter(TRIG_REDUCED_MAX, INFINITY),
                         1e6,
                         -3e9,
                         1e300,
                         INFINITY,
                         -INFINITY,
                         NAN};

    for (size_t i = 0; i < sizeof(xs) / sizeof(xs[0]); i++) {
        double s, c;

        trig_sincos(xs[i], &s, &c);
        if (isnan(sin(xs[i]))) {
            cr_assert(isnan(s) && isnan(c), "%a", xs[i]);
        } else {
            cr_assert_eq(s, sin(xs[i]), "%a", xs[i]);
            cr_assert_eq(c, cos(xs[i]), "%a", xs[i]);
        }
    }
}

Test(trig, sinpi_and_cospi_are_glibcs_to_two_ulp)
{
    cr_assert_eq(trig_sinpi_half(0.0), 0.0);
    cr_assert_eq(trig_cospi_quarter(0.0), 1.0);
    cr_assert_eq(trig_sinpi_half(0.5), 1.0);
    cr_assert_eq(trig_sinpi_half(-0.5), -1.0);
    for (int i = 0; i < 1000000; i++) {
        double r = 0.5 * unit(), tiny = pow(10.0, -12.0 * unit()) * 0.5;
        double q = 0.25 * unit();

        cr_assert_leq(ulps(trig_sinpi_half(r), sin(M_PI * r)), 2.0, "%a", r);
        cr_assert_leq(ulps(trig_sinpi_half(-r), sin(-M_PI * r)), 2.0, "%a", -r);
        /* Small r, where sin(pi r) has to keep its relative accuracy. */
        cr_assert_leq(ulps(trig_sinpi_half(tiny), sin(M_PI * tiny)), 2.0, "%a",
                      tiny);
        cr_assert_leq(ulps(trig_cospi_quarter(q), cos(M_PI * q)), 2.0, "%a", q);
    }
}

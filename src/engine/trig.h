/*
 * trig: sine and cosine for the engine's inner loops, inline.
 *
 * The curves of a request evaluate e^{i x} and sin(pi r) tens of thousands
 * of times (request (b) of the benchmark: 12,000 sincos and 11,000 sin),
 * and glibc's sincos and sin cost 70 to 140 instructions a call there,
 * with their reduction for any argument and their exactness tests.  The
 * arguments here are moderate, so these use the polynomial kernels of
 * fdlibm (Sun, 1993: __kernel_sin and __kernel_cos, error below 1 ulp on
 * [-pi/4, pi/4]) after a reduction by pi/2 in two parts (Cody and Waite),
 * which is exact to about 1e-21 for |x| <= 1e5; larger or non-finite
 * arguments go to libm.  tests/unit/test_trig.c bounds the difference from
 * glibc on millions of arguments.
 */
#ifndef POTHOLED_TRIG_H
#define POTHOLED_TRIG_H

#include <math.h>
#include <stdint.h>
#include <string.h>

/* The range trig_sincos reduces itself; beyond it, libm. */
#define TRIG_REDUCED_MAX 1e5

/* sin(x) for |x| <= pi/4 (fdlibm's __kernel_sin with no tail). */
static inline double trig_kernel_sin(double x)
{
    const double S1 = -1.66666666666666324348e-01,
                 S2 = 8.33333333332248946124e-03,
                 S3 = -1.98412698298579493134e-04,
                 S4 = 2.75573137070700676789e-06,
                 S5 = -2.50507602534068634195e-08,
                 S6 = 1.58969099521155010221e-10;
    double z = x * x, v = z * x;
    double r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));

    return x + v * (S1 + z * r);
}

/* cos(x) for |x| <= pi/4 (fdlibm's __kernel_cos with no tail). */
static inline double trig_kernel_cos(double x)
{
    const double C1 = 4.16666666666666019037e-02,
                 C2 = -1.38888888888741095749e-03,
                 C3 = 2.48015872894767294178e-05,
                 C4 = -2.75573143513906633035e-07,
                 C5 = 2.08757232129817482790e-09,
                 C6 = -1.13596475577881948265e-11;
    double z = x * x;
    double r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    double hz = 0.5 * z, w = 1.0 - hz;

    return w + (((1.0 - w) - hz) + z * r);
}

/* *s = sin(x), *c = cos(x). */
static inline void trig_sincos(double x, double *s, double *c)
{
    /* pi/2 = PIO2_1 + PIO2_1T: PIO2_1 has 33 significant bits, so
     * n * PIO2_1 is exact for |n| < 2^20, and x - n * PIO2_1 is exact
     * (Sterbenz); the tail's rounding is below 1e-21 for |x| <= 1e5. */
    const double INV_PIO2 = 6.36619772367581382433e-01,
                 PIO2_1 = 1.57079632673412561417e+00,
                 PIO2_1T = 6.07710050650619224932e-11,
                 SHIFTER = 0x1.8p52; /* t + SHIFTER rounds t to an integer */
    double t, fn, y, sn, cs;
    uint64_t bits;

    if (!(fabs(x) <= TRIG_REDUCED_MAX)) { /* large, infinite or NaN */
        *s = sin(x);
        *c = cos(x);
        return;
    }
    t = x * INV_PIO2 + SHIFTER;
    memcpy(&bits, &t, sizeof(bits));
    fn = t - SHIFTER;
    y = (x - fn * PIO2_1) - fn * PIO2_1T; /* |y| <= pi/4 + 1e-11 */
    sn = trig_kernel_sin(y);
    cs = trig_kernel_cos(y);
    switch (bits & 3) { /* the quadrant: n mod 4, n's low bits */
    case 0:
        *s = sn;
        *c = cs;
        break;
    case 1:
        *s = cs;
        *c = -sn;
        break;
    case 2:
        *s = -sn;
        *c = -cs;
        break;
    default:
        *s = -cs;
        *c = sn;
        break;
    }
}

/* sin(pi r) for |r| <= 1/2, with the relative accuracy of the kernels:
 * above 1/4, cos(pi (1/2 - |r|)), where 1/2 - |r| is exact. */
static inline double trig_sinpi_half(double r)
{
    double a = fabs(r);

    if (a <= 0.25)
        return trig_kernel_sin(M_PI * r);
    return copysign(trig_kernel_cos(M_PI * (0.5 - a)), r);
}

/* cos(pi r) for 0 <= r <= 1/4, where it is at least 0.7. */
static inline double trig_cospi_quarter(double r)
{
    return trig_kernel_cos(M_PI * r);
}

#endif

/*
 * irregularity: the shapes of docs/model.md section 3 and their spectra w R(w).
 *
 * Every closed form is written so that its removable singularities cancel
 * analytically, not numerically:
 *
 *   cosine     sin(pi g) / (1 - g^2)       = spd(1 - g) / (1 + g)
 *   half sine  4 g cos(pi g) / (1 - 4 g^2) = 2 g spd(1/2 - g) / (1 + 2 g)
 *
 * with spd(d) = sin(pi d) / d = pi sinc(pi d), a series near d = 0; and a
 * piecewise-linear profile, integrated by parts (it starts and ends at 0),
 *
 *   w R(w) = -i sum_k dr_k e^{-i w tm_k} sinc(w h_k / 2),
 *
 * dr_k the rise of segment k, h_k its duration, tm_k its mid time: exact,
 * and free of the cancellation of the textbook form at small w h_k.
 */
#include "potholed/irregularity.h"
#include "engine/internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Below this |x| the series of sinc(x) is exact to rounding (x^6/5040). */
#define SINC_SERIES 1e-3

/*
 * fmod(x, 2.0), bit for bit, at a fraction of its cost: x - 2 trunc(x / 2)
 * is exact (x / 2 is exact but for subnormals, where trunc gives 0 anyway,
 * and the difference, below 2 in magnitude, is exact by Sterbenz's lemma),
 * and copysign gives a zero fmod's sign, that of x.  trunc is the integer
 * conversion, one instruction, below 2^52; from 2^53 on every double is an
 * even integer, so the remainder is a zero; infinities and NaNs give NaN.
 */
static inline double fmod2(double x)
{
    double h = 0.5 * x;

    if (fabs(h) < 0x1p52)
        return copysign(x - 2.0 * (double)(long long)h, x);
    return isfinite(x) ? copysign(0.0, x) : x - x;
}

double irregularity_sinpi(double x)
{
    double r = fmod2(x); /* exact, in (-2, 2) */

    if (r > 1.0)
        r -= 2.0; /* exact (Sterbenz) */
    else if (r < -1.0)
        r += 2.0;
    /* r in [-1, 1]; sin(pi r) = sin(pi (1 - r)) folds it to [-1/2, 1/2]. */
    if (r > 0.5)
        r = 1.0 - r;
    else if (r < -0.5)
        r = -1.0 - r;
    return trig_sinpi_half(r);
}

double irregularity_cospi(double x)
{
    double r = fmod2(fabs(x)); /* exact, in [0, 2) */

    if (r > 1.0)
        r = 2.0 - r; /* cos is even about 1: exact */
    if (r <= 0.25)
        return trig_cospi_quarter(r);
    if (r <= 0.75)
        return trig_kernel_sin(M_PI * (0.5 - r)); /* 0.5 - r is exact */
    return -trig_cospi_quarter(1.0 - r);
}

/* sin(x) / x. */
static double sinc(double x)
{
    if (fabs(x) < SINC_SERIES) {
        double x2 = x * x;

        return 1.0 - x2 / 6.0 + x2 * x2 / 120.0;
    }
    return sin(x) / x;
}

/* sin(pi d) / d, continuous through d = 0 where it is pi. */
static double spd(double d)
{
    if (fabs(d) < SINC_SERIES / M_PI)
        return M_PI * sinc(M_PI * d);
    return irregularity_sinpi(d) / d;
}

/*
 * sin(pi g) / (1 - g^2) for g >= 0, with full relative accuracy everywhere:
 * through spd near the removable singularity g = 1, directly below 1/2,
 * where forming 1 - g would cost the relative accuracy of small g.
 */
static double cosine_factor(double g)
{
    if (g < 0.5)
        return irregularity_sinpi(g) / ((1.0 - g) * (1.0 + g));
    return spd(1.0 - g) / (1.0 + g);
}

/*
 * w R(w) e^{i w shift} of a profile: each segment's term carries
 * e^{i w (shift - tm_k)}, one sincos per segment.
 */
static double complex profile_spectrum(const struct ph_irregularity *irr,
                                       double w, double v, double width,
                                       double shift)
{
    /* Times t_k = x_k * stretch / v. */
    double scale = (width / irr->width) / v;
    double complex sum = 0.0;

    for (size_t k = 0; k + 1 < irr->npoints; k++) {
        double dr = irr->r[k + 1] - irr->r[k];
        double t0 = irr->x[k] * scale, t1 = irr->x[k + 1] * scale;
        double h = t1 - t0, tm = 0.5 * (t0 + t1);

        if (dr == 0.0)
            continue;
        sum += dr * sinc(0.5 * w * h) * expi(w * (shift - tm));
    }
    return -I * sum;
}

/*
 * w R(w) e^{i w shift} of one irregularity at offset 0.  The closed forms
 * carry e^{-i pi g}; with g reduced exactly mod 2 first, it joins the shift
 * in one sincos (the phase factor needs absolute accuracy only; the
 * amplitude, which needs relative accuracy near its zeros and poles, keeps
 * its own exact reduction in spd).
 */
static double complex spectrum_shifted(const struct ph_irregularity *irr,
                                       double w, double v, double width,
                                       double shift)
{
    double g = w * width / (2.0 * M_PI * v), amp;

    switch (irr->shape) {
    case PH_SHAPE_COSINE:
        amp = -irr->depth * cosine_factor(g);
        break;
    case PH_SHAPE_HALF_SINE:
        amp = -irr->depth * (2.0 * g * spd(0.5 - g) / (1.0 + 2.0 * g));
        break;
    case PH_SHAPE_PROFILE:
    default:
        return profile_spectrum(irr, w, v, width, shift);
    }
    return amp * expi(w * shift - M_PI * fmod2(g));
}

/* ---- complex frequencies (damped vehicles) ---------------------------- */

/*
 * Beyond this pi Im(gamma) (or |Re z| of a profile segment) the closed forms
 * are evaluated through their exponentials, which then differ in magnitude
 * by more than e^40: no cancellation, and no cosh or sinh to overflow.
 */
#define LAPLACE_LARGE 20.0

/* sin(pi z) for complex z, the real part reduced exactly. */
static double complex csinpi(double complex z)
{
    double x = creal(z), y = cimag(z);

    return irregularity_sinpi(x) * cosh(M_PI * y) +
           I * irregularity_cospi(x) * sinh(M_PI * y);
}

/* sin(pi d) / d for complex d, continuous through d = 0 where it is pi. */
static double complex cspd(double complex d)
{
    if (cabs(d) < SINC_SERIES / M_PI) {
        double complex x2 = (M_PI * d) * (M_PI * d);

        return M_PI * (1.0 - x2 / 6.0 + x2 * x2 / 120.0);
    }
    return csinpi(d) / d;
}

/* sinh(z) / z for complex z. */
static double complex cshc(double complex z)
{
    if (cabs(z) < SINC_SERIES) {
        double complex z2 = z * z;

        return 1.0 + z2 / 6.0 + z2 * z2 / 120.0;
    }
    return csinh(z) / z;
}

/* sin(pi g) / (1 - g^2), the branches of cosine_factor; it is odd in g. */
static double complex ccosine_factor(double complex g)
{
    if (creal(g) < 0)
        return -ccosine_factor(-g);
    if (creal(g) < 0.5)
        return csinpi(g) / ((1.0 - g) * (1.0 + g));
    return cspd(1.0 - g) / (1.0 + g);
}

/* 4 g cos(pi g) / (1 - 4 g^2) = 2 g spd(1/2 - g) / (1 + 2 g); odd in g. */
static double complex chalf_sine_factor(double complex g)
{
    if (creal(g) < 0)
        return -chalf_sine_factor(-g);
    return 2.0 * g * cspd(0.5 - g) / (1.0 + 2.0 * g);
}

/*
 * Y of a profile at offset 0, referred to tau: sum_k dr_k e^{s (tau - tm_k)}
 * shc(s h_k / 2), or, for a strongly decaying s, the same term as
 * dr_k (e^{s (tau - t_k)} - e^{s (tau - t_k+1)}) / (s h_k).
 */
static double complex profile_laplace(const struct ph_irregularity *irr,
                                      double complex s, double v, double width,
                                      double tau)
{
    double scale = (width / irr->width) / v;
    double complex sum = 0.0;

    for (size_t k = 0; k + 1 < irr->npoints; k++) {
        double dr = irr->r[k + 1] - irr->r[k];
        double t0 = irr->x[k] * scale, t1 = irr->x[k + 1] * scale;
        double h = t1 - t0, tm = 0.5 * (t0 + t1);

        if (dr == 0.0)
            continue;
        if (fabs(creal(s)) * h * 0.5 > LAPLACE_LARGE)
            sum += dr * (cexp(s * (tau - t0)) - cexp(s * (tau - t1))) / (s * h);
        else
            sum += dr * cexp(s * (tau - tm)) * cshc(0.5 * s * h);
    }
    return sum;
}

/*
 * Y of one irregularity at offset 0 referred to tau (>= its duration b/v).
 * The cosine and half sine are -a i e^{s (tau - T/2)} F(gamma), T = b / v,
 * gamma = s T / (2 pi i), F the factor of the real closed form; the phase
 * of e^{-i pi gamma} is reduced exactly as on the real axis.  For
 * pi Im(gamma) > LAPLACE_LARGE they are written with their exponentials:
 * -(a/2) (e^{s tau} - e^{s (tau - T)}) / (1 - gamma^2) and
 * -a 2 i gamma (e^{s tau} + e^{s (tau - T)}) / (1 - 4 gamma^2).
 */
static double complex laplace_shifted(const struct ph_irregularity *irr,
                                      double complex s, double v, double width,
                                      double tau)
{
    double T = width / v;
    /* gamma = s b / (2 pi i v), formed as the real path forms w b / (2 pi
     * v), so that on the imaginary axis it is the same double. */
    double gr = cimag(s) * width / (2.0 * M_PI * v);
    double gi = -creal(s) * width / (2.0 * M_PI * v);
    double complex g = gr + I * gi, f;
    double complex ph;

    if (irr->shape == PH_SHAPE_PROFILE)
        return profile_laplace(irr, s, v, width, tau);
    if (M_PI * fabs(gi) > LAPLACE_LARGE) {
        double complex e0 = cexp(s * tau), e1 = cexp(s * (tau - T));

        if (irr->shape == PH_SHAPE_COSINE)
            return -0.5 * irr->depth * (e0 - e1) / ((1.0 - g) * (1.0 + g));
        return -irr->depth * 2.0 * I * g * (e0 + e1) /
               ((1.0 - 2.0 * g) * (1.0 + 2.0 * g));
    }
    /* e^{s tau - i pi gamma}: modulus e^{Re(s) (tau - T/2)}. */
    ph = cexp(creal(s) * (tau - 0.5 * T) +
              I * (cimag(s) * tau - M_PI * fmod2(gr)));
    f = irr->shape == PH_SHAPE_COSINE ? ccosine_factor(g)
                                      : chalf_sine_factor(g);
    return -irr->depth * I * ph * f;
}

double complex irregularity_road_laplace_at(const struct ph_road *road,
                                            double complex s, double v,
                                            double width, double t_ref)
{
    double complex sum = 0.0;

    for (size_t k = 0; k < road->count; k++) {
        const struct ph_irregularity *irr = &road->items[k];
        double b = (width > 0 && road->count == 1) ? width : irr->width;

        sum += laplace_shifted(irr, s, v, b, t_ref - irr->offset / v);
    }
    return sum;
}

double complex irregularity_spectrum(const struct ph_irregularity *irr,
                                     double w, double v, double width)
{
    return spectrum_shifted(irr, w, v, width, 0.0);
}

double complex irregularity_road_spectrum_at(const struct ph_road *road,
                                             double w, double v, double width,
                                             double t_ref)
{
    double complex sum = 0.0;

    for (size_t k = 0; k < road->count; k++) {
        const struct ph_irregularity *irr = &road->items[k];
        double b = (width > 0 && road->count == 1) ? width : irr->width;

        sum += spectrum_shifted(irr, w, v, b, t_ref - irr->offset / v);
    }
    return sum;
}

double complex irregularity_road_spectrum(const struct ph_road *road, double w,
                                          double v, double width)
{
    return irregularity_road_spectrum_at(road, w, v, width, 0.0);
}

double irregularity_phi(const struct ph_irregularity *irr, double gamma)
{
    switch (irr->shape) {
    case PH_SHAPE_COSINE:
        return fabs(cosine_factor(gamma));
    case PH_SHAPE_HALF_SINE:
        return 2.0 * gamma * fabs(spd(0.5 - gamma)) / (1.0 + 2.0 * gamma);
    case PH_SHAPE_PROFILE:
        /* With v = b the passage lasts 1 s and w = 2 pi gamma. */
        return cabs(profile_spectrum(irr, 2.0 * M_PI * gamma, irr->width,
                                     irr->width, 0.0)) /
               irr->amplitude;
    }
    return 0.0;
}

void irregularity_road_free(struct ph_road *road)
{
    for (size_t k = 0; k < road->count && road->items; k++) {
        free(road->items[k].x);
        free(road->items[k].r);
    }
    free(road->items);
    memset(road, 0, sizeof(*road));
}

static ph_status check_profile(struct ph_irregularity *irr, size_t item,
                               struct ph_problem *pb)
{
    size_t n = irr->npoints;
    double amp = 0.0;

    if (n < 2) {
        return error_fault(pb, PH_E_INVALID, PH_FIELD_IRREGULARITY_X, item, 0,
                           "a profile needs at least 2 samples");
    }
    for (size_t k = 0; k < n; k++) {
        if (!(fabs(irr->x[k]) <= PH_MAX_LENGTH)) {
            return error_fault(pb, PH_E_INVALID, PH_FIELD_IRREGULARITY_X_AT,
                               item, k, "must be a number of magnitude <= %g m",
                               PH_MAX_LENGTH);
        }
        if (!(fabs(irr->r[k]) <= PH_MAX_DEPTH)) {
            return error_fault(
                pb, PH_E_INVALID, PH_FIELD_IRREGULARITY_ELEVATION_AT, item, k,
                "must be a number of magnitude <= %g m", PH_MAX_DEPTH);
        }
        if (k > 0 && !(irr->x[k] > irr->x[k - 1])) {
            return error_fault(pb, PH_E_INVALID, PH_FIELD_IRREGULARITY_X_AT,
                               item, k, "x must be strictly increasing");
        }
        if (fabs(irr->r[k]) > amp)
            amp = fabs(irr->r[k]);
    }
    if (irr->r[0] != 0.0 || irr->r[n - 1] != 0.0) {
        return error_fault(pb, PH_E_INVALID, PH_FIELD_IRREGULARITY_ELEVATION_AT,
                           item, irr->r[0] != 0.0 ? (size_t)0 : n - 1,
                           "the profile must leave and rejoin the road level: "
                           "its first and last elevations must be 0");
    }
    if (amp == 0.0) {
        return error_fault(pb, PH_E_INVALID, PH_FIELD_IRREGULARITY_ELEVATION,
                           item, 0,
                           "the profile is flat: some elevation must be "
                           "non-zero");
    }
    if (!isfinite(irr->x[n - 1] - irr->x[0]) ||
        !(irr->x[n - 1] - irr->x[0] > 0)) {
        return error_fault(pb, PH_E_INVALID, PH_FIELD_IRREGULARITY_X, item, 0,
                           "the extent x_last - x_first must be finite and "
                           "> 0");
    }
    return PH_OK;
}

ph_status irregularity_validate(struct ph_road *road, struct ph_problem *pb)
{
    double extent = 0.0;

    for (size_t k = 0; k < road->count; k++) {
        struct ph_irregularity *irr = &road->items[k];

        if (!(irr->offset >= 0 && irr->offset <= PH_MAX_LENGTH)) {
            return error_fault(pb, PH_E_INVALID, PH_FIELD_IRREGULARITY_OFFSET,
                               k, 0, "must be a number >= 0 and <= %g m",
                               PH_MAX_LENGTH);
        }
        if (irr->shape == PH_SHAPE_PROFILE) {
            if (check_profile(irr, k, pb) != PH_OK)
                return pb->code;
        } else {
            if (!(fabs(irr->depth) <= PH_MAX_DEPTH) || irr->depth == 0.0) {
                return error_fault(pb, PH_E_INVALID,
                                   PH_FIELD_IRREGULARITY_DEPTH, k, 0,
                                   "must be non-zero (> 0 a pothole, < 0 a "
                                   "bump) and of magnitude <= %g m",
                                   PH_MAX_DEPTH);
            }
            if (!(irr->width > 0 && irr->width <= PH_MAX_LENGTH)) {
                return error_fault(
                    pb, PH_E_INVALID, PH_FIELD_IRREGULARITY_WIDTH, k, 0,
                    "must be a number > 0 and <= %g m", PH_MAX_LENGTH);
            }
        }
    }
    /* Only now, with every item valid, complete them. */
    for (size_t k = 0; k < road->count; k++) {
        struct ph_irregularity *irr = &road->items[k];

        if (irr->shape == PH_SHAPE_PROFILE) {
            double x0 = irr->x[0];

            for (size_t i = 0; i < irr->npoints; i++)
                irr->x[i] -= x0;
            irr->width = irr->x[irr->npoints - 1];
            irr->amplitude = max_abs(irr->r, irr->npoints);
        } else {
            irr->amplitude = fabs(irr->depth);
        }
        if (irr->offset + irr->width > extent)
            extent = irr->offset + irr->width;
    }
    road->extent = extent;
    return PH_OK;
}

/*
 * internal: the small helpers several engine files share, inline because
 * most of them sit in inner loops (the curve loops, damping_coefficients).
 * Private to src/engine; nothing outside includes it.
 */
#ifndef POTHOLED_ENGINE_INTERNAL_H
#define POTHOLED_ENGINE_INTERNAL_H

#include <complex.h>
#include <math.h>
#include <stdbool.h>
#include <stddef.h>

#include "engine/trig.h"
#include "potholed/irregularity.h"

/* e^{i x}, one sincos (src/engine/trig.h). */
static inline double complex expi(double x)
{
    double sn, cs;

    trig_sincos(x, &sn, &cs);
    return cs + I * sn;
}

/* The road's extent, with the single irregularity's width replaced. */
static inline double road_extent(const struct ph_road *road, double width)
{
    if (width > 0 && road->count == 1)
        return road->items[0].offset + width;
    return road->extent;
}

/* Every one of a[0..count-1] finite (count 0: true). */
static inline bool all_finite(const double *a, size_t count)
{
    for (size_t i = 0; i < count; i++)
        if (!isfinite(a[i]))
            return false;
    return true;
}

/* The largest |a[i]| of a[0..count-1], 0 for none. */
static inline double max_abs(const double *a, size_t count)
{
    double mx = 0.0;

    for (size_t i = 0; i < count; i++)
        if (fabs(a[i]) > mx)
            mx = fabs(a[i]);
    return mx;
}

#endif

/*
 * irregularity: road irregularities and their time spectra w R(w)
 * (docs/model.md section 3), evaluated stably at and near every removable
 * singularity: no NaN, no Inf, full accuracy within 1e-9 of one.
 *
 * R(w) = integral r(v t) e^{-i w t} dt, the leading contact reaching x = 0 of
 * the irregularity at t = 0.  A struct ph_road is a sequence of
 * irregularities, each at its offset along the road; it owns their arrays.
 */
#ifndef POTHOLED_IRREGULARITY_H
#define POTHOLED_IRREGULARITY_H

#include <complex.h>
#include <stdbool.h>
#include <stddef.h>

#include "potholed/error.h"
#include "potholed/vehicle.h"

/* The deepest pothole or highest bump accepted, m (any elevation). */
#define PH_MAX_DEPTH 100.0

enum ph_shape {
    PH_SHAPE_COSINE,    /* -(a/2)(1 - cos(2 pi x / b)) on [0, b] (eq. 14) */
    PH_SHAPE_HALF_SINE, /* -a sin(pi x / b) on [0, b] (section 5.1)       */
    PH_SHAPE_PROFILE    /* piecewise linear through (x_k, r_k)            */
};

struct ph_irregularity {
    enum ph_shape shape;
    double depth;     /* a: > 0 pothole, < 0 bump (cosine, half_sine)     */
    double width;     /* b > 0; for a profile x_last - x_first             */
    double offset;    /* o >= 0 along the road                             */
    size_t npoints;   /* profile samples, >= 2                             */
    double *x;        /* profile abscissae from x_first = 0 (owned)        */
    double *r;        /* profile elevations, r_0 = r_last = 0 (owned)      */
    double amplitude; /* a_ref: abs(depth), or max_k abs(r_k)            */
};

struct ph_road {
    size_t count;
    struct ph_irregularity *items; /* owned */
    double extent;                 /* b = max_k (o_k + b_k)               */
};

/* Frees the arrays of *road and zeroes it; safe on a zeroed struct. */
void irregularity_road_free(struct ph_road *road);

/*
 * Checks a road as decoded (positive widths, non-zero depths, finite values,
 * offsets >= 0, profiles strictly increasing, starting and ending at 0 and
 * not flat) and completes it: a profile's x is shifted to start at 0 and its
 * width set, every amplitude and the extent are filled.  Returns PH_OK, or
 * PH_E_INVALID with the fault recorded in *pb as a PH_FIELD_IRREGULARITY_*
 * field, index[0] the item k (index[1] the sample of a profile); the JSON
 * layer knows whether the request gave an array.  *road is borrowed; on
 * failure it is left as it was.
 */
ph_status irregularity_validate(struct ph_road *road, struct ph_problem *pb);

/*
 * w R(w) of one irregularity at offset 0, for circular frequency w >= 0 and
 * speed v > 0, with the irregularity's width taken as `width` (a profile is
 * stretched along x to it).  Finite for every finite input; pure (irr
 * borrowed, no allocation, no failure), as are all the functions below.
 */
double complex irregularity_spectrum(const struct ph_irregularity *irr,
                                     double w, double v, double width);

/*
 * w R(w) of the whole road: sum_k w R_k(w) e^{-i w o_k / v}.  When width > 0
 * and the road has one irregularity, that irregularity's width is taken as
 * width (curves against b/v); width <= 0 keeps every width as given.
 */
double complex irregularity_road_spectrum(const struct ph_road *road, double w,
                                          double v, double width);

/*
 * The same referred to time t_ref: w R(w) e^{i w t_ref}, with the phase
 * factors of the shapes and offsets folded into one sincos per term (the
 * engine's hot path: t_ref = t_free).
 */
double complex irregularity_road_spectrum_at(const struct ph_road *road,
                                             double w, double v, double width,
                                             double t_ref);

/*
 * The spectrum at a complex frequency s, for damped vehicles (docs/model.md
 * section 6): Y(s) = s P(s) e^{s t_ref}, P(s) = integral r(v t) e^{-s t} dt,
 * of the whole road (each irregularity at its offset; width as above).
 * On the imaginary axis, Y(i w) = i w R(w) e^{i w t_ref}, i times
 * irregularity_road_spectrum_at.  The closed forms are those of the real
 * frequency with gamma = s b / (2 pi i v) complex, removable singularities
 * cancelled the same way.  For Re s <= 0 and t_ref at or after the end of
 * the road (extent / v), every exponential it forms has modulus <= 1, so it
 * is finite for every finite input however strongly s decays.
 */
double complex irregularity_road_laplace_at(const struct ph_road *road,
                                            double complex s, double v,
                                            double width, double t_ref);

/*
 * The dynamic amplification factor Phi(gamma) = abs(w R) / a_ref of one
 * irregularity, gamma = f b / v (eq. 19, eq. 20).
 */
double irregularity_phi(const struct ph_irregularity *irr, double gamma);

/* sin(pi x) and cos(pi x) with exact argument reduction. */
double irregularity_sinpi(double x);
double irregularity_cospi(double x);

#endif

/*
 * test_laplace: the spectra at complex frequencies of damped vehicles,
 * Y(s) = s P(s) e^{s t_ref} (irregularity_road_laplace_at, docs/model.md
 * section 6): on the imaginary axis they are i times the real spectra of
 * section 3; off it they match quadrature of their definition, near the
 * removable singularities too; they are continuous across the switch to their
 * exponential forms; and they stay finite however strongly s decays.
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "potholed/irregularity.h"

static const double PX[] = {0.0, 0.2, 0.5, 0.8, 1.1, 1.4};
static const double PR[] = {0.0, -0.01, -0.025, -0.02, -0.008, 0.0};

static void one(struct ph_road *road, struct ph_irregularity *irr, int kind)
{
    struct ph_problem pb;

    memset(irr, 0, sizeof(*irr));
    if (kind == 0) {
        *irr = fx_shaped(PH_SHAPE_COSINE, 0.02, 1.0, 0.0);
    } else if (kind == 1) {
        *irr = fx_shaped(PH_SHAPE_HALF_SINE, -0.03, 0.6, 0.0);
    } else {
        irr->shape = PH_SHAPE_PROFILE;
        irr->npoints = 6;
        irr->x = malloc(sizeof(PX));
        irr->r = malloc(sizeof(PR));
        cr_assert(irr->x && irr->r);
        memcpy(irr->x, PX, sizeof(PX));
        memcpy(irr->r, PR, sizeof(PR));
    }
    road->count = 1;
    road->items = irr;
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(road, &pb), PH_OK);
}

/* r(x) from the definitions (as the oracle does). */
static double r_of(const struct ph_irregularity *irr, double x)
{
    if (irr->shape == PH_SHAPE_COSINE) {
        double s = sin(M_PI * x / irr->width);

        return x > 0 && x < irr->width ? -irr->depth * s * s : 0.0;
    }
    if (irr->shape == PH_SHAPE_HALF_SINE)
        return x > 0 && x < irr->width
                   ? -irr->depth * sin(M_PI * x / irr->width)
                   : 0.0;
    for (size_t k = 0; k + 1 < irr->npoints; k++)
        if (x >= irr->x[k] && x <= irr->x[k + 1])
            return irr->r[k] + (irr->r[k + 1] - irr->r[k]) * (x - irr->x[k]) /
                                   (irr->x[k + 1] - irr->x[k]);
    return 0.0;
}

/*
 * s integral r(v t) e^{s (t_ref - t)} dt by 5-point Gauss-Legendre on
 * panels that never straddle a profile knot (4000 per piece): exact to
 * about 1e-15 for these smooth pieces.
 */
static double complex quadrature(const struct ph_irregularity *irr,
                                 double complex s, double v, double t_ref)
{
    static const double xg[5] = {-0.9061798459386640, -0.5384693101056831, 0,
                                 0.5384693101056831, 0.9061798459386640};
    static const double wg[5] = {0.2369268850561891, 0.4786286704993665,
                                 0.5688888888888889, 0.4786286704993665,
                                 0.2369268850561891};
    size_t pieces = irr->shape == PH_SHAPE_PROFILE ? irr->npoints - 1 : 1;
    double complex sum = 0.0;

    for (size_t k = 0; k < pieces; k++) {
        double x0 = irr->shape == PH_SHAPE_PROFILE ? irr->x[k] : 0.0;
        double x1 = irr->shape == PH_SHAPE_PROFILE ? irr->x[k + 1] : irr->width;
        int N = 4000;

        for (int p = 0; p < N; p++) {
            double a = (x0 + (x1 - x0) * p / N) / v;
            double b = (x0 + (x1 - x0) * (p + 1) / N) / v;

            for (int i = 0; i < 5; i++) {
                double t = 0.5 * (a + b) + 0.5 * (b - a) * xg[i];

                sum += 0.5 * (b - a) * wg[i] * r_of(irr, v * t) *
                       cexp(s * (t_ref - t));
            }
        }
    }
    return s * sum;
}

Test(laplace, imaginary_axis_is_i_times_the_real_spectrum)
{
    for (int kind = 0; kind < 3; kind++) {
        struct ph_irregularity irr;
        struct ph_road road;
        double v = 10.0, T = 0.0, tref;

        one(&road, &irr, kind);
        T = irr.width / v;
        tref = T + 0.05;
        /* Through gamma = 1/2 and 1 (and near them) and far beyond. */
        for (double g = 0.01; g < 40.0; g *= 1.09) {
            double ws[3] = {2 * M_PI * g / T, 2 * M_PI * (1.0 + 1e-10) / T,
                            2 * M_PI * 0.5 * (1.0 - 1e-9) / T};

            for (int j = 0; j < 3; j++) {
                double complex a = irregularity_road_laplace_at(
                    &road, I * ws[j], v, 0.0, tref);
                double complex b = I * irregularity_road_spectrum_at(
                                           &road, ws[j], v, 0.0, tref);

                /* A few ulps: the complex sinh and divisions against their
                 * real counterparts. */
                cr_expect_leq(cabs(a - b), 5e-15 * cabs(b) + 1e-300,
                              "kind %d w %.17g: %g%+gi vs %g%+gi", kind, ws[j],
                              creal(a), cimag(a), creal(b), cimag(b));
            }
        }
        if (kind == 2) {
            free(irr.x);
            free(irr.r);
        }
    }
}

Test(laplace, complex_frequencies_match_quadrature)
{
    /* Light and heavy damping, near the cosine's gamma = 1 (w = 2 pi v/b
     * = 62.8) and the half sine's gamma = 1/2 (w = pi v / b = 52.4), real
     * eigenvalues, and a decay fast enough for the exponential forms. */
    static const double complex S[] = {
        -1.0 + 80.0 * I,       -5.0 + 12.0 * I,     -40.0,
        -1e-3 + 62.831853 * I, -2e-3 + 52.3598 * I, -200.0 + 10.0 * I,
        -3.0e3 + 40.0 * I,     -1e-9 + 5.0 * I};

    for (int kind = 0; kind < 3; kind++) {
        struct ph_irregularity irr;
        struct ph_road road;
        double v = 10.0;

        one(&road, &irr, kind);
        for (size_t j = 0; j < sizeof(S) / sizeof(S[0]); j++) {
            double tref = irr.width / v + 0.05;
            double complex y =
                irregularity_road_laplace_at(&road, S[j], v, 0.0, tref);
            double complex q = quadrature(&irr, S[j], v, tref);

            cr_expect_leq(cabs(y - q), 1e-12 * cabs(q),
                          "kind %d s %g%+gi: %.15g%+.15gi vs %.15g%+.15gi",
                          kind, creal(S[j]), cimag(S[j]), creal(y), cimag(y),
                          creal(q), cimag(q));
        }
        if (kind == 2) {
            free(irr.x);
            free(irr.r);
        }
    }
}

/*
 * pi Im(gamma) = 20 is where the cosine and half sine switch to their
 * exponential forms, |Re s| h / 2 = 20 where a profile segment does: eleven
 * decays 1e-15 apart around the switch, some on each side, agree to 1e-13
 * (what s itself changes is 40 x 1e-14 of Y at most).
 */
Test(laplace, continuous_across_the_exponential_forms)
{
    for (int kind = 0; kind < 3; kind++) {
        struct ph_irregularity irr;
        struct ph_road road;
        double v = 10.0, T, sigma;

        one(&road, &irr, kind);
        T = irr.width / v;
        /* Shaped: pi Im(gamma) = sigma T / 2; profile: its shortest
         * segment, 0.2 m, lasts 0.02 s. */
        sigma = kind < 2 ? 2.0 * 20.0 / T : 2.0 * 20.0 / 0.02;
        for (int w = 0; w < 3; w++) {
            double complex first = 0.0;

            for (int k = -5; k <= 5; k++) {
                double complex s = -sigma * (1 + 1e-15 * k) + I * 30.0 * w;
                double complex y =
                    irregularity_road_laplace_at(&road, s, v, 0.0, T);

                if (k == -5)
                    first = y;
                cr_expect_leq(cabs(y - first), 1e-13 * cabs(first),
                              "kind %d w %d k %d: %.17g vs %.17g", kind, w, k,
                              cabs(y), cabs(first));
            }
        }
        if (kind == 2) {
            free(irr.x);
            free(irr.r);
        }
    }
}

/* Modes decaying at 1e8 / s and 1e15 / s, one barely moving, one fast and
 * decaying, at speeds from 1e-3 m/s (a passage of 1000 s: e^{-sigma t}
 * underflows) to 1e3 m/s: always finite. */
Test(laplace, finite_for_every_decay)
{
    static const double complex S[] = {-1e8 + 3.0 * I, -1e15, -1e-12 + 1e-9 * I,
                                       -700.0 + 1e4 * I};

    for (int kind = 0; kind < 3; kind++) {
        struct ph_irregularity irr;
        struct ph_road road;

        one(&road, &irr, kind);
        for (size_t j = 0; j < sizeof(S) / sizeof(S[0]); j++)
            for (double v = 1e-3; v < 1e4; v *= 100.0) {
                double complex y = irregularity_road_laplace_at(
                    &road, S[j], v, 0.0, irr.width / v);

                cr_expect(isfinite(creal(y)) && isfinite(cimag(y)),
                          "kind %d s %g%+gi v %g: %g%+gi", kind, creal(S[j]),
                          cimag(S[j]), v, creal(y), cimag(y));
            }
        if (kind == 2) {
            free(irr.x);
            free(irr.r);
        }
    }
}

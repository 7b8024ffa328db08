/*
 * test_irregularity: the irregularities of docs/model.md section 3 and their
 * time spectra w R(w) (src/engine/irregularity.c).
 *
 * Every spectrum is checked, as a complex value, against an independent
 * reference: w * integral_0^T r(v t) e^{-i w t} dt by composite 16-point
 * Gauss-Legendre quadrature in long double (nodes and weights computed here
 * by Newton's method), with r(x) evaluated from its definition (cosine,
 * half sine, or each linear segment of a profile).  The sweeps cover
 * gamma = w b / (2 pi v) from 1e-6 to 50, every integer and half integer,
 * and both sides of each removable singularity (cosine gamma = 1, half sine
 * gamma = 1/2) down to 1e-12 from it.  Then: the amplification factor Phi
 * at its singular points, at tiny gamma (full relative accuracy against the
 * series) and at huge gamma; sinpi / cospi; profiles (series branch,
 * stretching, convergence of a sampled cosine at O(h^2)); the road spectrum
 * (offsets, sums, width override); and irregularity_validate, refusal by
 * refusal, with the exact JSON pointer and the road left untouched.
 */
#include <complex.h>
#include <criterion/criterion.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "potholed/irregularity.h"
#include "json/pointer.h"

#define PI_L 3.141592653589793238462643383279502884L
#define GL_N 16

/* ------------------------------------------------------------------ */
/* Reference: composite Gauss-Legendre quadrature in long double.      */

static long double gl_x[GL_N], gl_w[GL_N];

/* P_n(x) and P_n'(x) by the three-term recurrence. */
static void legendre(long double x, long double *p, long double *dp)
{
    long double p0 = 1.0L, p1 = x;

    for (int k = 2; k <= GL_N; k++) {
        long double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;

        p0 = p1;
        p1 = p2;
    }
    *p = p1;
    *dp = GL_N * (x * p1 - p0) / (x * x - 1.0L);
}

static void gl_init(void)
{
    for (int i = 0; i < GL_N; i++) {
        long double x = cosl(PI_L * (i + 0.75L) / (GL_N + 0.5L));
        long double p, dp;

        for (int it = 0; it < 12; it++) {
            legendre(x, &p, &dp);
            x -= p / dp;
        }
        legendre(x, &p, &dp);
        gl_x[i] = x;
        gl_w[i] = 2.0L / ((1.0L - x * x) * dp * dp);
    }
}

/*
 * The machine epsilon long double really has here: valgrind computes x87
 * arithmetic in 64-bit doubles, and the reference's own error (and so the
 * tolerances) follow.
 */
static long double ref_eps(void)
{
    volatile long double one = 1.0L, e = LDBL_EPSILON;

    return (one + e) - one > 0.0L ? LDBL_EPSILON : (long double)DBL_EPSILON;
}

struct shape_ctx {
    enum ph_shape shape;
    long double a, b, v;
};

struct seg_ctx {
    long double t0, h, r0, r1;
};

typedef long double (*elev_fn)(const void *ctx, long double t);

/* r(v t) of a cosine or half-sine, straight from the definitions. */
static long double shape_r(const void *ctx, long double t)
{
    const struct shape_ctx *c = ctx;
    long double x = c->v * t;

    if (c->shape == PH_SHAPE_COSINE)
        return -(c->a / 2.0L) * (1.0L - cosl(2.0L * PI_L * x / c->b));
    return -c->a * sinl(PI_L * x / c->b);
}

/* r(v t) on one linear segment of a profile. */
static long double seg_r(const void *ctx, long double t)
{
    const struct seg_ctx *c = ctx;

    return c->r0 + (c->r1 - c->r0) * (t - c->t0) / c->h;
}

/* integral_{t0}^{t1} f(t) e^{-i w t} dt on `panels` equal panels. */
static long double complex quad(elev_fn f, const void *ctx, long double t0,
                                long double t1, long double w, int panels)
{
    long double H = (t1 - t0) / panels;
    long double complex sum = 0.0L;

    for (int p = 0; p < panels; p++) {
        long double a = t0 + p * H, part_re = 0.0L, part_im = 0.0L;

        for (int k = 0; k < GL_N; k++) {
            long double t = a + 0.5L * H * (1.0L + gl_x[k]);
            long double fw = gl_w[k] * f(ctx, t);

            part_re += fw * cosl(w * t);
            part_im -= fw * sinl(w * t);
        }
        sum += 0.5L * H * (part_re + I * part_im);
    }
    return sum;
}

/*
 * Panels spanning at most 4 radians of e^{-i w t}: there the 16-point rule's
 * error, (n!)^4 theta^{2n} / ((2n+1) ((2n)!)^3), is below 1e-35.
 */
static int panels_for(long double w, long double dt, int base)
{
    return base + (int)ceill(w * dt / 4.0L);
}

/* Reference w R(w) of a cosine or half sine of depth a and width b. */
static double complex ref_shape(enum ph_shape s, double a, double b, double v,
                                double w)
{
    struct shape_ctx c = {s, a, b, v};
    long double T = (long double)b / v;

    return (double complex)(
        w * quad(shape_r, &c, 0.0L, T, w, panels_for(w, T, 16)));
}

/* Reference w R(w) of a profile (x from 0), segment by segment. */
static double complex ref_profile(const double *x, const double *r, size_t n,
                                  double v, double w)
{
    long double complex sum = 0.0L;

    for (size_t k = 0; k + 1 < n; k++) {
        struct seg_ctx c = {(long double)x[k] / v,
                            ((long double)x[k + 1] - x[k]) / v, r[k], r[k + 1]};

        sum += quad(seg_r, &c, c.t0, c.t0 + c.h, w, panels_for(w, c.h, 1));
    }
    return (double complex)(w * sum);
}

Test(irregularity, reference_rule_is_exact_for_degree_31)
{
    long double s0 = 0.0L, s30 = 0.0L, s31 = 0.0L;

    gl_init();
    for (int k = 0; k < GL_N; k++) {
        s0 += gl_w[k];
        s30 += gl_w[k] * powl(gl_x[k], 30);
        s31 += gl_w[k] * powl(gl_x[k], 31);
    }
    /* A 16-point rule integrates x^30 exactly: only rounding is left. */
    cr_assert(fabsl(s0 - 2.0L) < 8 * ref_eps(), "sum w = %.21Lg", s0);
    cr_assert(fabsl(s30 - 2.0L / 31) < 64 * ref_eps(), "%.21Lg", s30);
    cr_assert(fabsl(s31) < 64 * ref_eps(), "%.21Lg", s31);
}

/* ------------------------------------------------------------------ */
/* Helpers: roads built by hand, the road owning every array.           */

static struct ph_road road_new(size_t count)
{
    struct ph_road road = {0};

    road.count = count;
    road.items = calloc(count, sizeof(*road.items));
    cr_assert_not_null(road.items);
    return road;
}

static void put_shape(struct ph_irregularity *it, enum ph_shape s, double a,
                      double b, double o)
{
    it->shape = s;
    it->depth = a;
    it->width = b;
    it->offset = o;
}

static void put_profile(struct ph_irregularity *it, const double *x,
                        const double *r, size_t n, double o)
{
    size_t bytes = (n ? n : 1) * sizeof(double);

    it->shape = PH_SHAPE_PROFILE;
    it->offset = o;
    it->npoints = n;
    it->x = malloc(bytes);
    it->r = malloc(bytes);
    cr_assert(it->x != NULL && it->r != NULL);
    if (n) {
        memcpy(it->x, x, n * sizeof(double));
        memcpy(it->r, r, n * sizeof(double));
    }
}

static void validate_ok(struct ph_road *road)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(road, &pb), PH_OK, "%s", pb.detail);
}

/* A validated one-item road holding a cosine or half sine. */
static struct ph_road shaped_road(enum ph_shape s, double a, double b)
{
    struct ph_road road = road_new(1);

    put_shape(&road.items[0], s, a, b, 0.0);
    validate_ok(&road);
    return road;
}

/* An irregular 7-point profile, x not starting at 0 (validate shifts it). */
static const double PX[] = {2.0, 2.13, 2.4, 2.47, 2.9, 3.31, 3.5};
static const double PR[] = {0.0, -0.012, -0.031, -0.027, -0.040, 0.009, 0.0};
#define PN (sizeof(PX) / sizeof(PX[0]))

static struct ph_road profile_road(void)
{
    struct ph_road road = road_new(1);

    put_profile(&road.items[0], PX, PR, PN, 0.0);
    validate_ok(&road);
    return road;
}

/* ------------------------------------------------------------------ */
/* Spectra of the shapes against the quadrature.                       */

/* gamma values: log sweep, integers, half integers, near-singular. */
static size_t gamma_sweep(double *g, size_t cap, double singular)
{
    size_t n = 0;

    for (int k = 0; k <= 154; k++)
        g[n++] = pow(10.0, -6.0 + 0.05 * k); /* 1e-6 .. ~50 */
    for (int k = 1; k <= 50; k++) {
        g[n++] = k;
        g[n++] = k - 0.5;
    }
    /* Both sides of the singularity, 1e-12 .. 1e-1 away from it. */
    for (int e = 0; e <= 22; e++) {
        double d = pow(10.0, -12.0 + 0.5 * e);

        g[n++] = singular + d;
        g[n++] = singular - d;
    }
    g[n++] = singular + 1e-9;
    g[n++] = singular - 1e-9;
    g[n++] = singular;
    cr_assert(n <= cap);
    return n;
}

/*
 * Largest |S - S_ref| / |a| over the sweep, for depth a, width b and speed v.
 * Tolerance: the closed forms are exact up to a few roundings of O(1)
 * quantities (measured <= 1.5e-15 |a|); 1e-14 leaves margin yet catches an
 * error of a few 1e-15 (e.g. a truncated series).  The reference's own
 * error grows like (w T)^2 eps_ref (node and phase rounding at phase
 * w T = 2 pi gamma): negligible in long double, but up to ~1e-12 at
 * gamma = 50 when valgrind runs long double as double; that term is added.
 */
static double shape_sweep(enum ph_shape s, double a, double b, double v,
                          double singular)
{
    static double g[512];
    size_t n = gamma_sweep(g, 512, singular);
    struct ph_road road = shaped_road(s, a, b);
    double worst = 0.0;

    gl_init();
    for (size_t k = 0; k < n; k++) {
        double w = 2.0 * M_PI * g[k] * v / b;
        double complex got = irregularity_spectrum(&road.items[0], w, v, b);
        double complex ref = ref_shape(s, 1.0, b, v, w) * a;
        double err = cabs(got - ref) / fabs(a);
        double phase = 2.0 * M_PI * g[k];
        double tol = 1e-14 + phase * phase * (double)ref_eps() / 8.0;

        bool ok = isfinite(creal(got)) && isfinite(cimag(got)) && err <= tol;

        /* Non-fatal, so that the road is freed after a failure too. */
        cr_expect(ok,
                  "shape %d a=%g gamma=%.17g: got %.17g%+.17gi ref "
                  "%.17g%+.17gi, err %.3g |a|",
                  (int)s, a, g[k], creal(got), cimag(got), creal(ref),
                  cimag(ref), err);
        if (!ok)
            break;
        if (err > worst)
            worst = err;
    }
    irregularity_road_free(&road);
    return worst;
}

Test(irregularity, cosine_spectrum_matches_quadrature)
{
    double e1 = shape_sweep(PH_SHAPE_COSINE, 0.05, 1.0, 1.0, 1.0);
    double e2 = shape_sweep(PH_SHAPE_COSINE, -0.03, 1.0, 1.0, 1.0);
    double e3 = shape_sweep(PH_SHAPE_COSINE, 0.05, 0.6, 13.9, 1.0);

    cr_log_info("cosine spectrum: worst error %.3g, %.3g, %.3g |a|", e1, e2,
                e3);
}

Test(irregularity, half_sine_spectrum_matches_quadrature)
{
    double e1 = shape_sweep(PH_SHAPE_HALF_SINE, 0.05, 1.0, 1.0, 0.5);
    double e2 = shape_sweep(PH_SHAPE_HALF_SINE, -0.03, 1.0, 1.0, 0.5);
    double e3 = shape_sweep(PH_SHAPE_HALF_SINE, -0.03, 0.6, 13.9, 0.5);

    cr_log_info("half-sine spectrum: worst error %.3g, %.3g, %.3g |a|", e1, e2,
                e3);
}

Test(irregularity, spectra_at_the_singular_points_exactly)
{
    struct ph_road c = shaped_road(PH_SHAPE_COSINE, 0.05, 1.0);
    struct ph_road h = shaped_road(PH_SHAPE_HALF_SINE, -0.03, 1.0);
    /* w b / (2 pi v) is exactly 1 and 1/2 here: fl(2 pi)/fl(2 pi), fl(pi)/
     * fl(2 pi).  Limits: -a e^{-i pi} pi/2 = a pi/2 and -a e^{-i pi/2}
     * pi/2 = i a pi/2; a handful of roundings, so 4 eps relative. */
    double complex sc = irregularity_spectrum(&c.items[0], 2.0 * M_PI, 1, 1);
    double complex sh = irregularity_spectrum(&h.items[0], M_PI, 1, 1);

    cr_assert(fabs(creal(sc) - 0.05 * M_PI_2) <= 4 * DBL_EPSILON * 0.08);
    cr_assert(fabs(cimag(sc)) <= 4 * DBL_EPSILON * 0.08, "%g", cimag(sc));
    cr_assert(fabs(creal(sh)) <= 4 * DBL_EPSILON * 0.05, "%g", creal(sh));
    cr_assert(fabs(cimag(sh) - -0.03 * M_PI_2) <= 4 * DBL_EPSILON * 0.05);
    irregularity_road_free(&c);
    irregularity_road_free(&h);
}

Test(irregularity, spectra_vanish_at_zero_frequency)
{
    struct ph_road c = shaped_road(PH_SHAPE_COSINE, 0.05, 1.0);
    struct ph_road h = shaped_road(PH_SHAPE_HALF_SINE, -0.03, 1.0);
    struct ph_road p = profile_road();

    cr_assert_eq(cabs(irregularity_spectrum(&c.items[0], 0.0, 3, 1)), 0.0);
    cr_assert_eq(cabs(irregularity_spectrum(&h.items[0], 0.0, 3, 1)), 0.0);
    /* The rises of a profile sum to 0 only up to rounding of the r_k. */
    cr_assert(cabs(irregularity_spectrum(&p.items[0], 0.0, 3, 1.5)) <=
              16 * DBL_EPSILON * 0.04);
    irregularity_road_free(&c);
    irregularity_road_free(&h);
    irregularity_road_free(&p);
}

/* ------------------------------------------------------------------ */
/* The amplification factor Phi.                                        */

static double phi_of(enum ph_shape s, double gamma)
{
    struct ph_irregularity irr = {0};

    irr.shape = s;
    irr.depth = 0.02;
    irr.width = 0.7;
    irr.amplitude = 0.02;
    return irregularity_phi(&irr, gamma);
}

Test(irregularity, phi_at_the_singular_points)
{
    double pc = phi_of(PH_SHAPE_COSINE, 1.0);
    double ph = phi_of(PH_SHAPE_HALF_SINE, 0.5);

    /* Removable singularities: the limit pi/2 to rounding. */
    cr_assert(fabs(pc - M_PI_2) <= 1e-15 * M_PI_2, "%.17g", pc);
    cr_assert(fabs(ph - M_PI_2) <= 1e-15 * M_PI_2, "%.17g", ph);
}

/* Phi from the quadrature: |w R| / |a| with b = v = 1, w = 2 pi gamma. */
static double ref_phi(enum ph_shape s, double gamma)
{
    gl_init();
    return cabs(ref_shape(s, 1.0, 1.0, 1.0, 2.0 * M_PI * gamma));
}

Test(irregularity, phi_is_continuous_through_the_singular_points)
{
    static const double d[] = {1e-9, -1e-9, 1e-12, -1e-12, 1e-6, -1e-6};
    double worst = 0.0;

    for (size_t k = 0; k < sizeof(d) / sizeof(d[0]); k++) {
        double gc = 1.0 + d[k], gh = 0.5 + d[k];
        double pc = phi_of(PH_SHAPE_COSINE, gc);
        double ph = phi_of(PH_SHAPE_HALF_SINE, gh);
        double rc = ref_phi(PH_SHAPE_COSINE, gc);
        double rh = ref_phi(PH_SHAPE_HALF_SINE, gh);

        /* Phi'(singular point) = O(1): |d| away it moves by O(|d|). */
        cr_assert(fabs(pc - M_PI_2) <= 10 * fabs(d[k]), "%.17g", pc);
        cr_assert(fabs(ph - M_PI_2) <= 10 * fabs(d[k]), "%.17g", ph);
        /* The quadrature is good to ~1e-16 at gamma ~ 1; 1e-12 is the
         * brief's bar, the closed forms reach ~1e-16. */
        cr_assert(fabs(pc - rc) <= 1e-12 * rc, "cos %.17g vs %.17g", pc, rc);
        cr_assert(fabs(ph - rh) <= 1e-12 * rh, "hs %.17g vs %.17g", ph, rh);
        worst = fmax(worst, fmax(fabs(pc - rc) / rc, fabs(ph - rh) / rh));
    }
    cr_log_info("Phi near the singular points: worst %.3g relative", worst);
}

/*
 * Tiny gamma: Phi -> pi gamma (cosine) and 4 gamma (half sine).  The
 * expected ratios come from the series, exact to rounding for gamma <= 1e-4:
 *   cosine    sin(pi g)/(pi g) / (1 - g^2)
 *             = (1 - (pi g)^2/6 + (pi g)^4/120)(1 + g^2 + g^4),
 *   half sine cos(pi g) / (1 - 4 g^2)
 *             = (1 - (pi g)^2/2 + (pi g)^4/24)(1 + 4 g^2 + 16 g^4).
 * Phi is a product of a few rounded O(1) factors: full relative accuracy
 * means a few eps, so 1e-15 relative.
 */
Test(irregularity, phi_has_full_relative_accuracy_at_tiny_gamma)
{
    static const double gs[] = {1e-12, 1e-8, 1e-4};

    for (size_t k = 0; k < sizeof(gs) / sizeof(gs[0]); k++) {
        long double g = gs[k], x = PI_L * g;
        long double ec =
            (1 - x * x / 6 + x * x * x * x / 120) * (1 + g * g + g * g * g * g);
        long double eh = (1 - x * x / 2 + x * x * x * x / 24) *
                         (1 + 4 * g * g + 16 * g * g * g * g);
        double rc = phi_of(PH_SHAPE_COSINE, gs[k]) / (M_PI * gs[k]);
        double rh = phi_of(PH_SHAPE_HALF_SINE, gs[k]) / (4.0 * gs[k]);
        double errc = fabs(rc - (double)ec) / (double)ec;
        double errh = fabs(rh - (double)eh) / (double)eh;

        cr_expect(errc <= 1e-15,
                  "cosine gamma=%g: Phi/(pi gamma) = %.17g, series %.17Lg "
                  "(relative error %.3g)",
                  gs[k], rc, ec, errc);
        cr_expect(errh <= 1e-15,
                  "half sine gamma=%g: Phi/(4 gamma) = %.17g, series %.17Lg "
                  "(relative error %.3g)",
                  gs[k], rh, eh, errh);
    }
}

/*
 * Huge gamma, exactly representable: sin(pi g), cos(pi g) are known exactly
 * by periodicity (g = 1e6 + 1/2: |sin| = 1, cos = 0; g = 1e6 + 1/4: both
 * sqrt(2)/2), the rational factor comes from long double.  A handful of
 * roundings: 1e-13 relative (the brief's 1e-9 is met with room).
 */
Test(irregularity, phi_at_huge_gamma)
{
    long double g = 1e6 + 0.5, q = 1e6 + 0.25, s2 = sqrtl(2.0L) / 2;
    long double ec1 = 1.0L / (g * g - 1), ec2 = s2 / (q * q - 1);
    long double eh2 = 4 * q * s2 / (4 * q * q - 1);
    double pc1 = phi_of(PH_SHAPE_COSINE, (double)g);
    double pc2 = phi_of(PH_SHAPE_COSINE, (double)q);
    double ph1 = phi_of(PH_SHAPE_HALF_SINE, (double)g);
    double ph2 = phi_of(PH_SHAPE_HALF_SINE, (double)q);

    cr_assert(fabsl(pc1 - ec1) <= 1e-13L * ec1, "%.17g %.17Lg", pc1, ec1);
    cr_assert(fabsl(pc2 - ec2) <= 1e-13L * ec2, "%.17g %.17Lg", pc2, ec2);
    /* cos(pi (1e6 + 1/2)) is exactly 0 with exact argument reduction. */
    cr_assert_eq(ph1, 0.0, "%.17g", ph1);
    cr_assert(fabsl(ph2 - eh2) <= 1e-13L * eh2, "%.17g %.17Lg", ph2, eh2);
}

Test(irregularity, phi_is_finite_everywhere)
{
    struct ph_road p = profile_road();
    enum ph_shape shapes[2] = {PH_SHAPE_COSINE, PH_SHAPE_HALF_SINE};
    static double g[2048];
    size_t n = 0;

    g[n++] = 0.0;
    g[n++] = 5e-324;
    g[n++] = 1e-300;
    for (int k = 0; k <= 540; k++)
        g[n++] = pow(10.0, -15.0 + 0.05 * k); /* up to 1e12 */
    for (int k = 0; k <= 400; k++) {
        g[n++] = 0.25 * k;
        g[n++] = 0.25 * k + 1e-9;
        g[n++] = fmax(0.25 * k - 1e-9, 0.0);
    }
    for (int k = 0; k < 40; k++)
        g[n++] = 1e12 - k * 0.5;
    for (size_t k = 0; k < n; k++) {
        for (int s = 0; s < 2; s++) {
            double f = phi_of(shapes[s], g[k]);

            /* Both factors are bounded by about 1.7 (peak near gamma ~ 1). */
            cr_assert(isfinite(f) && f >= 0.0 && f < 2.0,
                      "shape %d gamma=%.17g: Phi = %g", s, g[k], f);
        }
        {
            double f = irregularity_phi(&p.items[0], g[k]);

            /* |w R| <= sum_k |dr_k| = 0.106 = 2.65 a_ref for PR. */
            cr_assert(isfinite(f) && f >= 0.0 && f <= 2.65 + 1e-12,
                      "profile gamma=%.17g: Phi = %g", g[k], f);
        }
    }
    irregularity_road_free(&p);
}

Test(irregularity, phi_agrees_with_the_spectrum)
{
    struct ph_road c = shaped_road(PH_SHAPE_COSINE, -0.04, 0.9);
    struct ph_road h = shaped_road(PH_SHAPE_HALF_SINE, 0.02, 1.3);
    struct ph_road p = profile_road();
    double v = 7.5;

    for (int k = 0; k <= 300; k++) {
        double gamma = 0.02 * k * (1 + 1e-3 * k);
        const struct ph_irregularity *it[3] = {&c.items[0], &h.items[0],
                                               &p.items[0]};

        for (int s = 0; s < 3; s++) {
            double b = it[s]->width, w = 2.0 * M_PI * gamma * v / b;
            double direct =
                cabs(irregularity_spectrum(it[s], w, v, b)) / it[s]->amplitude;
            double f = irregularity_phi(it[s], gamma);

            /* Phi is O(1); gamma passes through w, a few roundings. */
            cr_assert(fabs(f - direct) <= 1e-13,
                      "shape %d gamma=%g: %.17g "
                      "vs %.17g",
                      s, gamma, f, direct);
        }
    }
    irregularity_road_free(&c);
    irregularity_road_free(&h);
    irregularity_road_free(&p);
}

/* ------------------------------------------------------------------ */
/* sinpi and cospi.                                                     */

Test(irregularity, sinpi_cospi_exact_values)
{
    for (int k = -60; k <= 60; k++) {
        double sgn = (k % 2 == 0) ? 1.0 : -1.0;

        cr_assert_eq(irregularity_sinpi(k), 0.0, "sinpi(%d)", k);
        cr_assert_eq(irregularity_cospi(k), sgn, "cospi(%d)", k);
        cr_assert_eq(irregularity_cospi(k + 0.5), 0.0, "cospi(%d.5)", k);
        cr_assert_eq(irregularity_sinpi(k + 0.5), sgn, "sinpi(%d.5)", k);
    }
    /* Large arguments: 1e15 is even, 2^60 and 1e300 are even integers. */
    cr_assert_eq(irregularity_sinpi(1e15 + 0.5), 1.0);
    cr_assert_eq(irregularity_sinpi(1e15 + 1.5), -1.0);
    cr_assert_eq(irregularity_sinpi(-(1e15 + 0.5)), -1.0);
    cr_assert_eq(irregularity_cospi(1e15 + 0.5), 0.0);
    cr_assert_eq(irregularity_cospi(-(1e15 + 1.5)), 0.0);
    cr_assert_eq(irregularity_cospi(1e15 + 1.0), -1.0);
    cr_assert_eq(irregularity_sinpi(0x1p60), 0.0);
    cr_assert_eq(irregularity_cospi(0x1p60), 1.0);
    cr_assert_eq(irregularity_sinpi(1e300), 0.0);
    cr_assert_eq(irregularity_cospi(-1e300), 1.0);
    /* 1e15 + 1/4, 1e15 + 3/4 are exact: +-sqrt(2)/2 to rounding. */
    cr_assert(fabs(irregularity_sinpi(1e15 + 0.25) - M_SQRT1_2) <= 2e-16);
    cr_assert(fabs(irregularity_cospi(1e15 + 0.75) + M_SQRT1_2) <= 2e-16);
}

Test(irregularity, sinpi_cospi_agree_with_libm)
{
    for (int k = -4000; k <= 4000; k++) {
        double x = k * 1e-3 + 1.234e-5 * (k % 7);
        /* sin(M_PI * x): M_PI and the product round, |x| <= 4.1, so the
         * libm value is itself off by up to ~1e-15; 3e-15 absolute. */
        double es = sin(M_PI * x), ec = cos(M_PI * x);

        cr_assert(fabs(irregularity_sinpi(x) - es) <= 3e-15, "sinpi(%.17g)", x);
        cr_assert(fabs(irregularity_cospi(x) - ec) <= 3e-15, "cospi(%.17g)", x);
        /* Odd and even exactly. */
        cr_assert_eq(irregularity_sinpi(-x), -irregularity_sinpi(x));
        cr_assert_eq(irregularity_cospi(-x), irregularity_cospi(x));
    }
}

Test(irregularity, sinpi_is_relatively_accurate_near_its_zeros)
{
    /* sin(pi (k + d)) = (-1)^k sin(pi d), k + d exact: d = 2^-40. */
    double d = 0x1p-40, e = sinl(PI_L * d);

    cr_assert(fabs(irregularity_sinpi(d) - e) <= 2e-16 * e);
    cr_assert(fabs(irregularity_sinpi(3 + d) + e) <= 2e-16 * e);
    cr_assert(fabs(irregularity_sinpi(-8 - d) + e) <= 2e-16 * e);
    cr_assert(fabs(irregularity_cospi(2.5 + d) + e) <= 2e-16 * e);
    cr_assert(fabs(irregularity_cospi(-0.5 + d) - e) <= 2e-16 * e);
    cr_assert(fabs(irregularity_sinpi(1e-300) - M_PI * 1e-300) <=
              2e-16 * M_PI * 1e-300);
}

/* ------------------------------------------------------------------ */
/* Profiles.                                                            */

Test(irregularity, profile_spectrum_matches_quadrature)
{
    struct ph_road road = profile_road();
    const struct ph_irregularity *it = &road.items[0];
    double v = 9.0, b = it->width, amp = it->amplitude, worst = 0.0;

    cr_assert_eq(amp, 0.040);
    gl_init();
    for (int k = 0; k <= 200; k++) {
        double gamma = pow(10.0, -6.0 + 0.04 * k); /* to 1e2 */
        double w = 2.0 * M_PI * gamma * v / b;
        double complex got = irregularity_spectrum(it, w, v, b);
        double complex ref = ref_profile(it->x, it->r, PN, v, w);
        double err = cabs(got - ref) / amp;
        double phase = 2.0 * M_PI * gamma;

        /* As for the shapes: 1e-14 plus the reference's own error. */
        bool ok = err <= 1e-14 + phase * phase * (double)ref_eps() / 8.0;

        cr_expect(ok, "gamma=%g: got %.17g%+.17gi ref %.17g%+.17gi (err %.3g)",
                  gamma, creal(got), cimag(got), creal(ref), cimag(ref), err);
        if (!ok)
            break;
        worst = fmax(worst, err);
    }
    cr_log_info("profile spectrum: worst error %.3g a_ref", worst);
    irregularity_road_free(&road);
}

/*
 * Small w h: the segments' series branch.  Relative to a_ref the whole value
 * must agree to 1e-13.  Its real part, w integral r dt = O(w), carries Phi
 * at small gamma and must be right relatively (1e-12: a sum of 6 terms of
 * mixed sign with condition ~10).  The imaginary part is O(w^2) and only
 * bounded by the rounding of the sum of the rises (~eps a_ref).
 */
Test(irregularity, profile_spectrum_small_w_h)
{
    struct ph_road road = profile_road();
    const struct ph_irregularity *it = &road.items[0];
    double v = 9.0, hmax = 0.0;
    static const double wh[] = {1e-8, 1e-4};

    for (size_t k = 0; k + 1 < PN; k++)
        hmax = fmax(hmax, (it->x[k + 1] - it->x[k]) / v);
    gl_init();
    for (size_t k = 0; k < 2; k++) {
        double w = wh[k] / hmax;
        double complex got = irregularity_spectrum(it, w, v, it->width);
        double complex ref = ref_profile(it->x, it->r, PN, v, w);
        double gamma = w * it->width / (2.0 * M_PI * v);
        double phi = irregularity_phi(it, gamma);

        cr_assert(cabs(got - ref) <= 1e-13 * it->amplitude,
                  "w h=%g: %.17g%+.17gi vs %.17g%+.17gi", wh[k], creal(got),
                  cimag(got), creal(ref), cimag(ref));
        cr_assert(fabs(creal(got) - creal(ref)) <= 1e-12 * fabs(creal(ref)),
                  "w h=%g: real part %.17g vs %.17g", wh[k], creal(got),
                  creal(ref));
        cr_assert(fabs(phi - cabs(ref) / it->amplitude) <=
                      1e-12 * cabs(ref) / it->amplitude,
                  "w h=%g: Phi %.17g vs %.17g", wh[k], phi,
                  cabs(ref) / it->amplitude);
    }
    irregularity_road_free(&road);
}

Test(irregularity, profile_stretch_equals_slower_passage)
{
    struct ph_road road = profile_road();
    const struct ph_irregularity *it = &road.items[0];
    double b = it->width;

    for (int k = 1; k <= 100; k++) {
        double w = 0.37 * k * k, v = 11.0;
        double complex s2 = irregularity_spectrum(it, w, v, 2.0 * b);
        double complex sh = irregularity_spectrum(it, w, v / 2.0, b);

        /* Only the time scale b'/(b v) enters: the same to rounding. */
        cr_assert(cabs(s2 - sh) <= 4 * DBL_EPSILON * it->amplitude,
                  "w=%g: %.17g%+.17gi vs %.17g%+.17gi", w, creal(s2), cimag(s2),
                  creal(sh), cimag(sh));
    }
    irregularity_road_free(&road);
}

/* A profile sampling the cosine pothole -(a/2)(1 - cos 2 pi x/b) at n
 * points; returns the largest |S_profile - S_cosine| / a over a sweep. */
static double sampled_cosine_error(size_t n, double gamma, double a, double b)
{
    struct ph_road road = road_new(1);
    struct ph_road cos_road = shaped_road(PH_SHAPE_COSINE, a, b);
    double *x = malloc(n * sizeof(double)), *r = malloc(n * sizeof(double));
    double v = 5.0, w = 2.0 * M_PI * gamma * v / b, err;

    cr_assert(x != NULL && r != NULL);
    for (size_t k = 0; k < n; k++) {
        x[k] = b * (double)k / (double)(n - 1);
        r[k] = -(a / 2.0) * (1.0 - cos(2.0 * M_PI * x[k] / b));
    }
    r[0] = r[n - 1] = 0.0;
    put_profile(&road.items[0], x, r, n, 0.0);
    validate_ok(&road);
    err = cabs(irregularity_spectrum(&road.items[0], w, v, b) -
               irregularity_spectrum(&cos_road.items[0], w, v, b)) /
          a;
    free(x);
    free(r);
    irregularity_road_free(&road);
    irregularity_road_free(&cos_road);
    return err;
}

Test(irregularity, sampled_cosine_converges_at_second_order)
{
    static const double gs[] = {0.3, 0.7, 1.0, 1.9, 3.5};

    for (size_t k = 0; k < sizeof(gs) / sizeof(gs[0]); k++) {
        double e2 = sampled_cosine_error(2001, gs[k], 0.05, 0.8);
        double e1 = sampled_cosine_error(1001, gs[k], 0.05, 0.8);
        double h = 1.0 / 2000;
        /* |dwR| <= (w/v) int |r - I r| dx <= (w/v)(h^2 b^2/12) int |r''|
         * = (2 pi^2 / 3) gamma a (h/b)^2 for the interpolant I r. */
        double bound = 2.0 * M_PI * M_PI / 3.0 * gs[k] * h * h;

        cr_assert(e2 <= bound, "gamma=%g: error %.3g > bound %.3g", gs[k], e2,
                  bound);
        /* Halving h divides an O(h^2) error by 4 (to O(h^2) itself). */
        cr_assert(e1 / e2 > 3.9 && e1 / e2 < 4.1, "gamma=%g: ratio %.4g", gs[k],
                  e1 / e2);
    }
}

/* ------------------------------------------------------------------ */
/* The road spectrum.                                                   */

Test(irregularity, road_offset_is_a_phase)
{
    struct ph_road road = road_new(1);
    struct ph_road bare = shaped_road(PH_SHAPE_HALF_SINE, 0.03, 0.9);
    double o = 3.7, v = 12.0;

    put_shape(&road.items[0], PH_SHAPE_HALF_SINE, 0.03, 0.9, o);
    validate_ok(&road);
    cr_assert_eq(road.extent, o + 0.9);
    for (int k = 0; k <= 100; k++) {
        double w = 0.9 * k;
        double complex e = cexp(-I * w * o / v);
        double complex want =
            irregularity_spectrum(&bare.items[0], w, v, 0.9) * e;
        double complex got = irregularity_road_spectrum(&road, w, v, 0.0);

        /* The phase w o / v <= 28 rad rounds at ~1e-15 relative. */
        cr_assert(cabs(got - want) <= 1e-14 * 0.03, "w=%g", w);
    }
    irregularity_road_free(&road);
    irregularity_road_free(&bare);
}

Test(irregularity, road_of_two_is_the_sum)
{
    struct ph_road road = road_new(2);
    double v = 8.0, o1 = 2.5;

    put_shape(&road.items[0], PH_SHAPE_COSINE, 0.04, 0.6, 0.0);
    put_profile(&road.items[1], PX, PR, PN, o1);
    validate_ok(&road);
    cr_assert_eq(road.extent, o1 + (PX[PN - 1] - PX[0]));
    for (int k = 0; k <= 100; k++) {
        double w = 1.3 * k;
        double complex s0 = irregularity_spectrum(&road.items[0], w, v, 0.6);
        double complex s1 =
            irregularity_spectrum(&road.items[1], w, v, road.items[1].width);
        double complex want = s0 + s1 * cexp(-I * w * o1 / v);
        double complex got = irregularity_road_spectrum(&road, w, v, 0.0);
        /* width ignored for two items, whatever its value */
        double complex got2 = irregularity_road_spectrum(&road, w, v, 5.0);

        cr_assert(cabs(got - want) <= 1e-14 * 0.04, "w=%g", w);
        cr_assert(cabs(got2 - want) <= 1e-14 * 0.04, "w=%g (width)", w);
    }
    irregularity_road_free(&road);
}

Test(irregularity, road_width_override_for_one_item)
{
    struct ph_road road = road_new(1);
    double v = 10.0, o = 0.8;

    put_shape(&road.items[0], PH_SHAPE_COSINE, -0.02, 0.5, o);
    validate_ok(&road);
    for (int k = 0; k <= 60; k++) {
        double w = 2.1 * k;
        double complex e = cexp(-I * w * o / v);
        double complex w2 =
            irregularity_spectrum(&road.items[0], w, v, 1.7) * e;
        double complex w1 =
            irregularity_spectrum(&road.items[0], w, v, 0.5) * e;

        cr_assert(cabs(irregularity_road_spectrum(&road, w, v, 1.7) - w2) <=
                  1e-14 * 0.02);
        cr_assert(cabs(irregularity_road_spectrum(&road, w, v, 0.0) - w1) <=
                  1e-14 * 0.02);
        cr_assert(cabs(irregularity_road_spectrum(&road, w, v, -1.0) - w1) <=
                  1e-14 * 0.02);
    }
    irregularity_road_free(&road);
}

Test(irregularity, road_spectrum_at_a_reference_time)
{
    struct ph_road road = road_new(3);
    static const double tref[] = {0.0, 0.37, 2.9, 11.25};
    double v = 9.5;

    put_shape(&road.items[0], PH_SHAPE_COSINE, 0.04, 0.6, 0.0);
    put_shape(&road.items[1], PH_SHAPE_HALF_SINE, -0.02, 0.3, 1.1);
    put_profile(&road.items[2], PX, PR, PN, 4.0);
    validate_ok(&road);
    for (size_t j = 0; j < sizeof(tref) / sizeof(tref[0]); j++)
        for (int k = 0; k <= 80; k++) {
            double w = 1.7 * k;
            double complex want = irregularity_road_spectrum(&road, w, v, 0) *
                                  cexp(I * w * tref[j]);
            double complex got =
                irregularity_road_spectrum_at(&road, w, v, 0, tref[j]);
            /* Phases up to w (t_ref + o/v) ~ 1600 rad, each rounded to
             * eps of itself in either evaluation. */
            double tol = 1e-15 * (1 + w * (tref[j] + 4.0 / v)) * 0.04;

            cr_expect(cabs(got - want) <= tol, "t_ref=%g w=%g: %.3g", tref[j],
                      w, cabs(got - want));
        }
    irregularity_road_free(&road);
}

/* ------------------------------------------------------------------ */
/* irregularity_validate.                                               */

static struct ph_road road_clone(const struct ph_road *src)
{
    struct ph_road c = road_new(src->count ? src->count : 1);

    c.count = src->count;
    c.extent = src->extent;
    for (size_t k = 0; k < src->count; k++) {
        const struct ph_irregularity *s = &src->items[k];

        c.items[k] = *s;
        c.items[k].x = NULL;
        c.items[k].r = NULL;
        if (s->x != NULL)
            put_profile(&c.items[k], s->x, s->r, s->npoints, s->offset);
        c.items[k].shape = s->shape;
    }
    return c;
}

/* Bit for bit (memcmp: NaN inputs must stay as they were); non-fatal, so
 * that the caller frees both roads whatever happens. */
static void expect_same_road(const struct ph_road *a, const struct ph_road *b)
{
#define SAME(f) (memcmp(&p->f, &q->f, sizeof(p->f)) == 0)
    cr_expect_eq(a->count, b->count);
    cr_expect(memcmp(&a->extent, &b->extent, sizeof(double)) == 0,
              "extent %g -> %g", b->extent, a->extent);
    for (size_t k = 0; k < a->count && k < b->count; k++) {
        const struct ph_irregularity *p = &a->items[k], *q = &b->items[k];

        cr_expect(SAME(shape) && SAME(npoints) && SAME(depth) && SAME(offset),
                  "item %zu changed", k);
        cr_expect(SAME(width), "item %zu width %g -> %g", k, q->width,
                  p->width);
        cr_expect(SAME(amplitude), "item %zu amplitude %g -> %g", k,
                  q->amplitude, p->amplitude);
        if (SAME(npoints) && p->npoints > 0) {
            cr_expect(memcmp(p->x, q->x, p->npoints * sizeof(double)) == 0,
                      "item %zu x changed", k);
            cr_expect(memcmp(p->r, q->r, p->npoints * sizeof(double)) == 0,
                      "item %zu elevation changed", k);
        }
    }
#undef SAME
}

/* Validates *road (freeing it), expecting PH_E_INVALID at `pointer`. */
static void expect_refusal(struct ph_road *road, bool as_array,
                           const char *pointer)
{
    struct ph_road before = road_clone(road);
    struct ph_problem pb;
    ph_status st;

    error_problem_init(&pb);
    st = irregularity_validate(road, &pb);
    cr_expect_eq(st, PH_E_INVALID, "expected a refusal at %s", pointer);
    cr_expect_eq(pb.code, PH_E_INVALID);
    cr_expect_eq(pb.nerrors, 1);
    pointer_resolve(&pb, as_array);
    cr_expect_str_eq(pb.items[0].pointer, pointer);
    if (st != PH_OK)
        expect_same_road(road, &before);
    irregularity_road_free(&before);
    irregularity_road_free(road);
}

static void refuse_shape(double a, double b, double o, const char *pointer)
{
    struct ph_road road = road_new(1);

    put_shape(&road.items[0], PH_SHAPE_COSINE, a, b, o);
    road.items[0].amplitude = -7.0; /* sentinel: must survive */
    road.extent = -9.0;
    expect_refusal(&road, false, pointer);
}

Test(irregularity, validate_refuses_bad_shapes)
{
    refuse_shape(0.03, 0.8, -0.1, "/irregularity/offset");
    refuse_shape(0.03, 0.8, NAN, "/irregularity/offset");
    refuse_shape(0.03, 0.8, INFINITY, "/irregularity/offset");
    refuse_shape(0.0, 0.8, 0.0, "/irregularity/depth");
    refuse_shape(NAN, 0.8, 0.0, "/irregularity/depth");
    refuse_shape(-INFINITY, 0.8, 0.0, "/irregularity/depth");
    refuse_shape(0.03, 0.0, 0.0, "/irregularity/width");
    refuse_shape(0.03, -0.5, 0.0, "/irregularity/width");
    refuse_shape(0.03, NAN, 0.0, "/irregularity/width");
    refuse_shape(0.03, INFINITY, 0.0, "/irregularity/width");
    /* Just beyond the magnitude limits (1 + 1e-15 is representable). */
    refuse_shape(0.03, 0.8, PH_MAX_LENGTH * (1 + 1e-15),
                 "/irregularity/offset");
    refuse_shape(-PH_MAX_DEPTH * (1 + 1e-15), 0.8, 0.0, "/irregularity/depth");
    refuse_shape(0.03, PH_MAX_LENGTH * (1 + 1e-15), 0.0, "/irregularity/width");
}

Test(irregularity, validate_accepts_the_magnitude_limits)
{
    static const double x[] = {-PH_MAX_LENGTH, 0.0, PH_MAX_LENGTH};
    static const double r[] = {0.0, -PH_MAX_DEPTH, 0.0};
    struct ph_road road = road_new(3);

    put_shape(&road.items[0], PH_SHAPE_COSINE, PH_MAX_DEPTH, PH_MAX_LENGTH,
              PH_MAX_LENGTH);
    put_shape(&road.items[1], PH_SHAPE_HALF_SINE, -PH_MAX_DEPTH, 1e-3, 0.0);
    put_profile(&road.items[2], x, r, 3, 0.0);
    validate_ok(&road);
    cr_expect_eq(road.items[0].amplitude, PH_MAX_DEPTH);
    cr_expect_eq(road.items[2].amplitude, PH_MAX_DEPTH);
    cr_expect_eq(road.items[2].width, 2 * PH_MAX_LENGTH);
    cr_expect_eq(road.extent, 2 * PH_MAX_LENGTH);
    irregularity_road_free(&road);
}

static void refuse_profile(const double *x, const double *r, size_t n,
                           const char *pointer)
{
    struct ph_road road = road_new(1);

    put_profile(&road.items[0], x, r, n, 0.0);
    road.items[0].width = 123.0; /* sentinels: must survive */
    road.items[0].amplitude = -7.0;
    expect_refusal(&road, false, pointer);
}

Test(irregularity, validate_refuses_bad_profiles)
{
    static const double x1[] = {0.5};
    static const double r1[] = {0.0};
    static const double xe[] = {0.0, 0.2, 0.2, 0.6};
    static const double xd[] = {0.0, 0.3, 0.1, 0.6};
    static const double xn[] = {0.0, 0.3, NAN, 0.6};
    static const double r4[] = {0.0, -0.01, -0.02, 0.0};
    static const double x4[] = {1.0, 1.3, 1.5, 1.6};
    static const double rn[] = {0.0, -0.01, NAN, 0.0};
    static const double rf[] = {0.002, -0.01, -0.02, 0.0};
    static const double rl[] = {0.0, -0.01, -0.02, 0.001};
    static const double rz[] = {0.0, 0.0, 0.0, 0.0};
    static const double xh[] = {-1e308, 0.0, 1e308};
    static const double xb[] = {0.0, 0.5, PH_MAX_LENGTH * (1 + 1e-15)};
    static const double r3[] = {0.0, 0.01, 0.0};
    static const double rb[] = {0.0, -PH_MAX_DEPTH * (1 + 1e-15), 0.0};

    refuse_profile(x1, r1, 1, "/irregularity/x");
    refuse_profile(NULL, NULL, 0, "/irregularity/x");
    refuse_profile(xe, r4, 4, "/irregularity/x/2");
    refuse_profile(xd, r4, 4, "/irregularity/x/2");
    refuse_profile(xn, r4, 4, "/irregularity/x/2");
    refuse_profile(x4, rn, 4, "/irregularity/elevation/2");
    refuse_profile(x4, rf, 4, "/irregularity/elevation/0");
    refuse_profile(x4, rl, 4, "/irregularity/elevation/3");
    refuse_profile(x4, rz, 4, "/irregularity/elevation");
    /* Abscissae and elevations beyond the magnitude limits. */
    refuse_profile(xh, r3, 3, "/irregularity/x/0");
    refuse_profile(xb, r3, 3, "/irregularity/x/2");
    refuse_profile(xb, rb, 3, "/irregularity/elevation/1");
}

Test(irregularity, validate_points_into_the_array)
{
    static const double rn[] = {0.0, -0.01, NAN, 0.0};
    static const double x4[] = {1.0, 1.3, 1.5, 1.6};
    struct ph_road road = road_new(3);

    put_shape(&road.items[0], PH_SHAPE_HALF_SINE, 0.01, 0.5, 0.0);
    put_shape(&road.items[1], PH_SHAPE_COSINE, 0.0, 0.5, 1.0);
    put_shape(&road.items[2], PH_SHAPE_COSINE, 0.02, 0.5, 2.0);
    expect_refusal(&road, true, "/irregularity/1/depth");

    road = road_new(2);
    put_shape(&road.items[0], PH_SHAPE_HALF_SINE, 0.01, 0.5, 0.0);
    put_profile(&road.items[1], x4, rn, 4, 1.0);
    expect_refusal(&road, true, "/irregularity/1/elevation/2");

    road = road_new(2);
    put_shape(&road.items[0], PH_SHAPE_HALF_SINE, 0.01, 0.5, 0.0);
    put_shape(&road.items[1], PH_SHAPE_HALF_SINE, 0.01, 0.5, -2.0);
    expect_refusal(&road, true, "/irregularity/1/offset");
}

/* A valid profile before the failing item must not be completed either. */
Test(irregularity, validate_failure_leaves_valid_items_untouched)
{
    struct ph_road road = road_new(2);

    put_profile(&road.items[0], PX, PR, PN, 0.0);
    put_shape(&road.items[1], PH_SHAPE_COSINE, 0.02, -1.0, 1.0);
    expect_refusal(&road, true, "/irregularity/1/width");
}

Test(irregularity, validate_completes_the_road)
{
    struct ph_road road = road_new(3);
    double o2 = 2.0, wp = PX[PN - 1] - PX[0];

    /* The widest item is not the one reaching furthest. */
    put_shape(&road.items[0], PH_SHAPE_HALF_SINE, 0.02, 1.2, 0.0);
    put_shape(&road.items[1], PH_SHAPE_COSINE, -0.03, 0.8, 5.0);
    put_profile(&road.items[2], PX, PR, PN, o2);
    validate_ok(&road);
    cr_assert_eq(road.items[0].amplitude, 0.02);
    cr_assert_eq(road.items[1].amplitude, 0.03);
    cr_assert_eq(road.items[1].width, 0.8);
    cr_assert_eq(road.items[2].amplitude, 0.040);
    cr_assert_eq(road.items[2].width, wp);
    for (size_t k = 0; k < PN; k++) {
        cr_assert_eq(road.items[2].x[k], PX[k] - PX[0], "x[%zu]", k);
        cr_assert_eq(road.items[2].r[k], PR[k]);
    }
    /* max(0 + 1.2, 5 + 0.8, 2 + 1.5) */
    cr_assert_eq(road.extent, 5.0 + 0.8);
    irregularity_road_free(&road);

    road = road_new(1);
    put_profile(&road.items[0], PX, PR, PN, o2);
    validate_ok(&road);
    cr_assert_eq(road.extent, o2 + wp);
    irregularity_road_free(&road);
    cr_assert_eq(road.count, 0);
    cr_assert_null(road.items);
}

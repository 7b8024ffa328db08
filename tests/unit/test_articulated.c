/*
 * test_articulated: the articulated model (docs/model.md section 1), a
 * tractor and semitrailer on a pinned kingpin.
 *
 * VBI-2D's 5-axle truck (examples/tractor-semitrailer.json) is built here a
 * second time by hand from the formulas of docs/model.md, written out entry
 * by entry, and entered as a `matrices` document: the two must be one
 * vehicle (the same vehicle_id) and give the same frequencies,
 * coefficients (through engine_compute) and static loads, undamped and
 * with VBI-2D's dampers.  The built matrices are also held against VBI-2D's
 * own (its Vehicle_2A3.m, whose x and pitches point backwards: ours are
 * D X D with D = diag(1, -1, -1, 1, ..., 1)).  Then the statics (the loads
 * carry the weight), the absence of a kingpin spring mode, and every
 * refusal of the decoder with its JSON Pointer.
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "pipeline/pipeline.h"
#include "potholed/engine.h"
#include "json/codec.h"
#include "json/pointer.h"

#define N 8 /* 3 body DOFs + 5 axles: the pin adds no DOF */
#define K 5

/* VBI-2D's Vehicle_2A3 (A01_VBI_input_and_run.m): tractor, trailer,
 * kingpin 2.15 m behind the tractor's centre of mass and 6.15 m ahead of
 * the trailer's, axles at VBI-2D's dj taken forward positive. */
static const double M1 = 4500, I1 = 4604, M2 = 31450, I2 = 16302;
static const double P1 = -2.15, P2 = 6.15;
static const struct {
    int trailer;
    double x, mu, ks, kt, cs, ct;
} AX[K] = {
    {0, 0.5, 700, 400e3, 1750e3, 1e3, 1e4},
    {0, -2.5, 1100, 1000e3, 3500e3, 1e3, 1e4},
    {1, -1.8, 750, 750e3, 3500e3, 1e3, 1e4},
    {1, -2.9, 750, 750e3, 3500e3, 1e3, 1e4},
    {1, -4.0, 750, 750e3, 3500e3, 1e3, 1e4},
};

/* The matrices of docs/model.md section 1, written out entry by entry. */
struct hand {
    double M[N * N], Kbar[N * N], Cbar[N * N], Sv[K * N];
    double Kint[K * K], Cint[K * K], l[K];
};

static void build_by_hand(struct hand *h)
{
    double X[K], xmax = -INFINITY;

    memset(h, 0, sizeof(*h));
    /* M = diag(m_1, I_1, I_2, m_u) + m_2 t t^T, t = (1, p_1, -p_2). */
    h->M[0 * N + 0] = M1 + M2;
    h->M[0 * N + 1] = h->M[1 * N + 0] = M2 * P1;
    h->M[0 * N + 2] = h->M[2 * N + 0] = -M2 * P2;
    h->M[1 * N + 1] = I1 + M2 * P1 * P1;
    h->M[1 * N + 2] = h->M[2 * N + 1] = -M2 * P1 * P2;
    h->M[2 * N + 2] = I2 + M2 * P2 * P2;
    for (int i = 0; i < K; i++) {
        double u[N] = {0};

        h->M[(3 + i) * N + 3 + i] = AX[i].mu;
        /* u = e_z1 + x e_t1 - e_axle, or t + x e_t2 - e_axle. */
        u[0] = 1;
        u[1] = AX[i].trailer ? P1 : AX[i].x;
        u[2] = AX[i].trailer ? AX[i].x - P2 : 0;
        u[3 + i] = -1;
        for (int r = 0; r < N; r++)
            for (int c = 0; c < N; c++) {
                h->Kbar[r * N + c] += AX[i].ks * u[r] * u[c];
                h->Cbar[r * N + c] += AX[i].cs * u[r] * u[c];
            }
        h->Sv[i * N + 3 + i] = 1;
        h->Kint[i * K + i] = AX[i].kt;
        h->Cint[i * K + i] = AX[i].ct;
        X[i] = AX[i].trailer ? P1 - P2 + AX[i].x : AX[i].x;
        xmax = fmax(xmax, X[i]);
    }
    for (int i = 0; i < K; i++)
        h->l[i] = xmax - X[i];
}

/* A growing document. */
struct buf {
    char s[65536];
    size_t n;
};

static void put(struct buf *b, const char *fmt, ...)
{
    va_list ap;
    int w;

    va_start(ap, fmt);
    w = vsnprintf(b->s + b->n, sizeof(b->s) - b->n, fmt, ap);
    va_end(ap);
    cr_assert(w >= 0 && (size_t)w < sizeof(b->s) - b->n);
    b->n += (size_t)w;
}

static void put_matrix(struct buf *b, const char *name, const double *a,
                       size_t rows, size_t cols)
{
    put(b, "\"%s\": [", name);
    for (size_t r = 0; r < rows; r++) {
        put(b, r ? ", [" : "[");
        for (size_t c = 0; c < cols; c++)
            put(b, c ? ", %.17g" : "%.17g", a[r * cols + c]);
        put(b, "]");
    }
    put(b, "], ");
}

#define ROAD                                                                   \
    "\"irregularity\": {\"shape\": \"cosine\", \"depth\": 0.01, "              \
    "\"width\": 0.6}, \"speed\": 20"

/* The hand-built vehicle as a matrices request. */
static void matrices_doc(const struct hand *h, bool damped, struct buf *b)
{
    b->n = 0;
    put(b, "{\"vehicle\": {\"model\": \"matrices\", ");
    put_matrix(b, "mass", h->M, N, N);
    put_matrix(b, "free_stiffness", h->Kbar, N, N);
    put_matrix(b, "sensor", h->Sv, K, N);
    put_matrix(b, "contact_stiffness", h->Kint, K, K);
    if (damped) {
        put_matrix(b, "free_damping", h->Cbar, N, N);
        put_matrix(b, "contact_damping", h->Cint, K, K);
    }
    put(b, "\"contact_positions\": [");
    for (int i = 0; i < K; i++)
        put(b, i ? ", %.17g" : "%.17g", h->l[i]);
    put(b, "], \"gravity_dofs\": [1, 0, 0, 1, 1, 1, 1, 1]}, " ROAD "}");
}

/* The same truck as an articulated request. */
static void articulated_doc(bool damped, struct buf *b)
{
    b->n = 0;
    put(b,
        "{\"vehicle\": {\"model\": \"articulated\", "
        "\"tractor\": {\"mass\": %.17g, \"pitch_inertia\": %.17g}, "
        "\"trailer\": {\"mass\": %.17g, \"pitch_inertia\": %.17g}, "
        "\"kingpin\": {\"tractor_position\": %.17g, "
        "\"trailer_position\": %.17g}, \"axles\": [",
        M1, I1, M2, I2, P1, P2);
    for (int i = 0; i < K; i++) {
        put(b,
            "%s{\"body\": \"%s\", \"position\": %.17g, "
            "\"unsprung_mass\": %.17g, \"suspension_stiffness\": %.17g, "
            "\"tire_stiffness\": %.17g",
            i ? ", " : "", AX[i].trailer ? "trailer" : "tractor", AX[i].x,
            AX[i].mu, AX[i].ks, AX[i].kt);
        if (damped)
            put(b, ", \"suspension_damping\": %.17g, \"tire_damping\": %.17g",
                AX[i].cs, AX[i].ct);
        put(b, "}");
    }
    put(b, "]}, " ROAD "}");
}

/* A request decoded, decomposed and computed. */
struct run {
    struct ph_request req;
    struct ph_modal md;
    struct ph_result res;
    char id[65];
};

static void run_doc(const char *doc, struct run *r)
{
    struct ph_problem pb;
    struct ph_limits lim;

    error_problem_init(&pb);
    engine_default_limits(&lim);
    cr_assert_eq(
        codec_decode_request(doc, strlen(doc), &lim, false, &r->req, &pb),
        PH_OK, "%s", pb.detail);
    cr_assert_eq(pipeline_decompose(&r->req.vehicle, r->id, &r->md, &pb), PH_OK,
                 "%s", pb.detail);
    cr_assert_eq(engine_compute(&r->md, &r->req, &lim, &r->res, &pb), PH_OK,
                 "%s", pb.detail);
}

static void run_free(struct run *r)
{
    coefficients_free(&r->res);
    modal_free(&r->md);
    engine_request_free(&r->req);
}

/* Largest |a - b| over n entries, relative to the largest |b|. */
static double max_rel(const double *a, const double *b, size_t n)
{
    double d = 0, s = 0;

    for (size_t i = 0; i < n; i++) {
        d = fmax(d, fabs(a[i] - b[i]));
        s = fmax(s, fabs(b[i]));
    }
    return d / s;
}

/*
 * The built matrices are products and sums of the inputs in a different
 * order from the hand-built ones, so they agree to a few ulps, not
 * bitwise; everything computed from them agrees to 1e-12 (the eigenproblem
 * is well conditioned here: the closest frequencies, the trailer axles'
 * hop near 11.98 Hz, are 1e-4 apart relative, and the harmonics group
 * them).
 */
static void same_vehicle(bool damped)
{
    struct hand h;
    struct buf *b = malloc(sizeof(*b));
    struct run a, m;
    double worst_f = 0, worst_c = 0, worst_s = 0, weight = 0;

    cr_assert_not_null(b);
    build_by_hand(&h);
    articulated_doc(damped, b);
    run_doc(b->s, &a);
    matrices_doc(&h, damped, b);
    run_doc(b->s, &m);
    free(b);

    cr_assert_eq(a.req.vehicle.n, N);
    cr_assert_eq(a.req.vehicle.m, K);
    cr_expect_lt(max_rel(a.req.vehicle.M, h.M, N * N), 1e-15);
    cr_expect_lt(max_rel(a.req.vehicle.Kbar, h.Kbar, N * N), 1e-15);
    cr_expect_lt(max_rel(a.req.vehicle.Sv, h.Sv, K * N), 1e-15);
    cr_expect_lt(max_rel(a.req.vehicle.Kint, h.Kint, K * K), 1e-15);
    cr_expect_lt(max_rel(a.req.vehicle.l, h.l, K), 1e-15);
    cr_expect_eq(vehicle_is_damped(&a.req.vehicle), damped);
    if (damped) {
        cr_expect_lt(max_rel(a.req.vehicle.Cbar, h.Cbar, N * N), 1e-15);
        cr_expect_lt(max_rel(a.req.vehicle.Cint, h.Cint, K * K), 1e-15);
    }

    /* One vehicle, whatever the model it was written as. */
    cr_expect_str_eq(a.id, m.id);

    cr_assert_eq(a.md.n, N);
    for (size_t j = 0; j < N; j++)
        worst_f =
            fmax(worst_f, fx_rel(a.md.frequency_hz[j], m.md.frequency_hz[j]));
    cr_expect_lt(worst_f, 1e-12, "frequencies differ by %.3g", worst_f);

    cr_assert_eq(a.res.nharm, m.res.nharm);
    for (size_t p = 0; p < K; p++) {
        double top = 0;

        for (size_t k = 0; k < m.res.nharm; k++)
            top = fmax(top, m.res.harmonics[k].coefficients[p]);
        for (size_t k = 0; k < m.res.nharm; k++) {
            double d = fabs(a.res.harmonics[k].coefficients[p] -
                            m.res.harmonics[k].coefficients[p]);

            worst_c = fmax(worst_c, d / top);
        }
        worst_c =
            fmax(worst_c, fx_rel(a.res.peak_bound[p], m.res.peak_bound[p]));
    }
    cr_expect_lt(worst_c, 1e-12, "coefficients differ by %.3g", worst_c);

    cr_assert_not_null(a.md.static_forces);
    cr_assert_not_null(m.md.static_forces);
    for (size_t p = 0; p < K; p++) {
        worst_s =
            fmax(worst_s, fx_rel(a.md.static_forces[p], m.md.static_forces[p]));
        weight += a.md.static_forces[p];
        cr_expect_gt(a.md.static_forces[p], 0);
    }
    cr_expect_lt(worst_s, 1e-12, "static loads differ by %.3g", worst_s);
    {
        double w = PH_GRAVITY * (M1 + M2 + 700 + 1100 + 3 * 750);

        cr_expect_lt(fx_rel(weight, w), 1e-12, "loads %.17g, weight %.17g",
                     weight, w);
        cr_expect_lt(fx_rel(a.md.weight, w), 1e-12);
    }
    cr_log_info("articulated vs matrices (%s): frequencies %.3g, "
                "coefficients %.3g, static loads %.3g",
                damped ? "damped" : "undamped", worst_f, worst_c, worst_s);
    run_free(&a);
    run_free(&m);
}

Test(articulated, is_the_hand_built_matrices_vehicle)
{
    same_vehicle(false);
}

Test(articulated, is_the_hand_built_matrices_vehicle_damped)
{
    same_vehicle(true);
}

/*
 * VBI-2D's Vehicle_2A3.m, its K (springs and tyres) and C for stiffness s
 * and tyre t per axle, in its co-ordinates: dj, bi and ai measured
 * backwards, so a pitch there is minus ours.
 */
static void vbi_matrix(const double *s, const double *t, double *out)
{
    const double a2 = 6.15, b1 = 2.15;
    const double d[K] = {-0.5, 2.5, 1.8, 2.9, 4.0};

    memset(out, 0, N * N * sizeof(double));
    for (int j = 0; j < K; j++) {
        out[0] += s[j];
        out[3 + j] = out[(3 + j) * N] = -s[j];
        out[(3 + j) * N + 3 + j] = s[j] + t[j];
    }
    for (int j = 0; j < 2; j++) {
        out[1] += d[j] * s[j];
        out[N + 1] += d[j] * d[j] * s[j];
        out[N + 3 + j] = out[(3 + j) * N + 1] = -d[j] * s[j];
    }
    for (int j = 2; j < K; j++) {
        out[1] += b1 * s[j];
        out[2] += (a2 + d[j]) * s[j];
        out[N + 1] += b1 * b1 * s[j];
        out[N + 2] += b1 * (a2 + d[j]) * s[j];
        out[2 * N + 2] += (a2 + d[j]) * (a2 + d[j]) * s[j];
        out[N + 3 + j] = out[(3 + j) * N + 1] = -b1 * s[j];
        out[2 * N + 3 + j] = out[(3 + j) * N + 2] = -(a2 + d[j]) * s[j];
    }
    out[N] = out[1];
    out[2 * N] = out[2];
    out[2 * N + 1] = out[N + 2];
}

Test(articulated, is_vbi2d_vehicle_2a3)
{
    struct buf *b = malloc(sizeof(*b));
    struct run a;
    double ks[K], kt[K], cs[K], ct[K], vk[N * N], vc[N * N], vm[N * N] = {0};
    double *Ka, *Ca;
    const double a2 = 6.15, b1 = 2.15;
    double sign[N] = {1, -1, -1, 1, 1, 1, 1, 1};

    cr_assert_not_null(b);
    articulated_doc(true, b);
    run_doc(b->s, &a);
    free(b);
    for (int j = 0; j < K; j++) {
        ks[j] = AX[j].ks;
        kt[j] = AX[j].kt;
        cs[j] = AX[j].cs;
        ct[j] = AX[j].ct;
        vm[(3 + j) * N + 3 + j] = AX[j].mu;
    }
    vbi_matrix(ks, kt, vk);
    vbi_matrix(cs, ct, vc);
    vm[0] = M1 + M2;
    vm[1] = vm[N] = b1 * M2;
    vm[2] = vm[2 * N] = a2 * M2;
    vm[N + 1] = I1 + b1 * b1 * M2;
    vm[N + 2] = vm[2 * N + 1] = a2 * b1 * M2;
    vm[2 * N + 2] = I2 + a2 * a2 * M2;
    for (int r = 0; r < N; r++)
        for (int c = 0; c < N; c++) {
            vk[r * N + c] *= sign[r] * sign[c];
            vc[r * N + c] *= sign[r] * sign[c];
            vm[r * N + c] *= sign[r] * sign[c];
        }
    Ka = fx_supported(&a.req.vehicle, false);
    Ca = fx_supported(&a.req.vehicle, true);
    cr_expect_lt(max_rel(a.req.vehicle.M, vm, N * N), 1e-15);
    cr_expect_lt(max_rel(Ka, vk, N * N), 1e-15);
    cr_expect_lt(max_rel(Ca, vc, N * N), 1e-15);
    /* VBI-2D's axle distances from the first: 0, 3, 10.6, 11.7, 12.8 m. */
    {
        const double ax_dist[K] = {0, 3.0, 10.6, 11.7, 12.8};

        for (int i = 0; i < K; i++)
            cr_expect_lt(fabs(a.md.l[i] - ax_dist[i]), 1e-12, "l[%d] = %.17g",
                         i, a.md.l[i]);
    }
    free(Ka);
    free(Ca);
    run_free(&a);
}

/*
 * The pin is a constraint, not a stiff spring: 3 + k modes, every one a
 * vehicle's (body bounce and pitch near 1 to 5 Hz, axle hop near 9 to 12
 * Hz), none of a stiff kingpin spring (such as 178 Hz).
 */
Test(articulated, no_kingpin_spring_mode)
{
    struct buf *b = malloc(sizeof(*b));
    struct run a;

    cr_assert_not_null(b);
    articulated_doc(false, b);
    run_doc(b->s, &a);
    free(b);
    cr_assert_eq(a.md.n, 3 + K);
    for (size_t j = 0; j < a.md.n; j++) {
        cr_expect_gt(a.md.frequency_hz[j], 1.0);
        cr_expect_lt(a.md.frequency_hz[j], 13.0, "mode %zu at %.6g Hz", j,
                     a.md.frequency_hz[j]);
    }
    /* The example's modes, as docs/model.md states them. */
    cr_expect_lt(fabs(a.md.frequency_hz[0] - 1.4105), 1e-4);
    cr_expect_lt(fabs(a.md.frequency_hz[7] - 12.1271), 1e-4);
    cr_expect(!a.md.statically_determinate);
    cr_expect_eq(a.md.warnings.count, 0);
    run_free(&a);
}

/* The example file is this truck. */
Test(articulated, the_example_is_this_truck)
{
    struct buf *b = malloc(sizeof(*b));
    struct run a, e;
    size_t len;
    char *text = fx_read("examples/tractor-semitrailer.json", &len);

    cr_assert_not_null(b);
    articulated_doc(false, b);
    run_doc(b->s, &a);
    free(b);
    run_doc(text, &e);
    free(text);
    cr_expect_str_eq(a.id, e.id);
    run_free(&a);
    run_free(&e);
}

/* ---- refusals ------------------------------------------------------------ */

#define BODY(k, m, i) "'" k "': {'mass': " m ", 'pitch_inertia': " i "}"
#define PIN(p1, p2)                                                            \
    "'kingpin': {'tractor_position': " p1 ", 'trailer_position': " p2 "}"
#define AXLEX(body, x, X)                                                      \
    "{'body': " body ", 'position': " x ", 'unsprung_mass': 750, "             \
    "'suspension_stiffness': 7.5e5, 'tire_stiffness': 3.5e6" X "}"
#define TRUCKX(TRACTOR, TRAILER, PINS, AXLES, X)                               \
    "{'vehicle': {'model': 'articulated', " TRACTOR ", " TRAILER ", " PINS     \
    ", 'axles': [" AXLES "]" X "}, 'irregularity': {'shape': 'cosine', "       \
    "'depth': 0.01, 'width': 0.6}, 'speed': 20}"
#define TRACTOR BODY("tractor", "4500", "4604")
#define TRAILER BODY("trailer", "31450", "16302")
#define PINS    PIN("-2.15", "6.15")
#define AXLES                                                                  \
    AXLEX("'tractor'", "0.5", "")                                              \
    ", " AXLEX("'tractor'", "-2.5", "") ", " AXLEX(                            \
        "'trailer'", "-1.8", "") ", " AXLEX("'trailer'", "-2.9", "")
#define TRUCK(AXLES_) TRUCKX(TRACTOR, TRAILER, PINS, AXLES_, "")

/* ' for ", so the documents stay readable. */
static char *dq(const char *s)
{
    char *d = strdup(s);

    cr_assert_not_null(d);
    for (char *p = d; *p; p++)
        if (*p == '\'')
            *p = '"';
    return d;
}

struct refusal {
    const char *doc;
    ph_status code;
    const char *ptr; /* of the first item */
};

static void refuse(const struct refusal *c)
{
    char *s = dq(c->doc);
    struct ph_request req;
    struct ph_problem pb;
    struct ph_limits lim;
    ph_status st;

    error_problem_init(&pb);
    engine_default_limits(&lim);
    st = codec_decode_request(s, strlen(s), &lim, false, &req, &pb);
    if (st == PH_OK) {
        struct ph_modal md;

        /* What only the decomposition can see (a vehicle that cannot
         * stand) is refused there. */
        st = engine_validate_decompose(&req.vehicle, &md, &pb);
        if (st == PH_OK)
            modal_free(&md);
        pointer_resolve(&pb, false);
        engine_request_free(&req);
    }
    cr_assert_eq(st, c->code, "%s: code %d (%s), want %d", c->doc, (int)st,
                 pb.detail, (int)c->code);
    cr_assert_geq(pb.nerrors, 1, "%s: no item", c->doc);
    cr_expect_str_eq(pb.items[0].pointer, c->ptr, "%s: pointer %s, want %s",
                     c->doc, pb.items[0].pointer, c->ptr);
    cr_expect_neq(pb.items[0].message[0], '\0');
    free(s);
}

Test(articulated, accepts_the_documents_refused_below_when_corrected)
{
    struct run a;
    char *s = dq(TRUCK(AXLES));

    run_doc(s, &a);
    cr_expect_eq(a.md.n, 7);
    run_free(&a);
    free(s);
}

Test(articulated, refusals)
{
    static const struct refusal cases[] = {
        /* The bodies. */
        {TRUCKX(BODY("tractor", "0", "4604"), TRAILER, PINS, AXLES, ""),
         PH_E_INVALID, "/vehicle/tractor/mass"},
        {TRUCKX(BODY("tractor", "4500", "-1"), TRAILER, PINS, AXLES, ""),
         PH_E_INVALID, "/vehicle/tractor/pitch_inertia"},
        {TRUCKX(TRACTOR, BODY("trailer", "-31450", "16302"), PINS, AXLES, ""),
         PH_E_INVALID, "/vehicle/trailer/mass"},
        {TRUCKX(TRACTOR, BODY("trailer", "31450", "0"), PINS, AXLES, ""),
         PH_E_INVALID, "/vehicle/trailer/pitch_inertia"},
        {TRUCKX(TRACTOR, BODY("trailer", "'heavy'", "16302"), PINS, AXLES, ""),
         PH_E_INVALID, "/vehicle/trailer/mass"},
        {TRUCKX("'tractor': 4500", TRAILER, PINS, AXLES, ""), PH_E_INVALID,
         "/vehicle/tractor"},
        {TRUCKX("'tractor': {'mass': 4500}", TRAILER, PINS, AXLES, ""),
         PH_E_INVALID, "/vehicle/tractor/pitch_inertia"},
        {TRUCKX("'tractor': {'mass': 4500, 'pitch_inertia': 4604, "
                "'colour': 'red'}",
                TRAILER, PINS, AXLES, ""),
         PH_E_INVALID, "/vehicle/tractor/colour"},
        {"{'vehicle': {'model': 'articulated', " TRAILER ", " PINS
         ", 'axles': [" AXLES "]}, 'irregularity': {'shape': 'cosine', "
         "'depth': 0.01, 'width': 0.6}, 'speed': 20}",
         PH_E_INVALID, "/vehicle/tractor"},
        /* The kingpin: ahead of the trailer's centre of mass. */
        {TRUCKX(TRACTOR, TRAILER, PIN("-2.15", "0"), AXLES, ""), PH_E_INVALID,
         "/vehicle/kingpin/trailer_position"},
        {TRUCKX(TRACTOR, TRAILER, PIN("-2.15", "-6.15"), AXLES, ""),
         PH_E_INVALID, "/vehicle/kingpin/trailer_position"},
        {TRUCKX(TRACTOR, TRAILER, PIN("2e6", "6.15"), AXLES, ""), PH_E_INVALID,
         "/vehicle/kingpin/tractor_position"},
        {TRUCKX(TRACTOR, TRAILER, PIN("'back'", "6.15"), AXLES, ""),
         PH_E_INVALID, "/vehicle/kingpin/tractor_position"},
        {TRUCKX(TRACTOR, TRAILER, "'kingpin': [-2.15, 6.15]", AXLES, ""),
         PH_E_INVALID, "/vehicle/kingpin"},
        {TRUCKX(TRACTOR, TRAILER, "'kingpin': {'tractor_position': -2.15}",
                AXLES, ""),
         PH_E_INVALID, "/vehicle/kingpin/trailer_position"},
        {TRUCKX(TRACTOR, TRAILER,
                "'kingpin': {'tractor_position': -2.15, "
                "'trailer_position': 6.15, 'height': 1.2}",
                AXLES, ""),
         PH_E_INVALID, "/vehicle/kingpin/height"},
        /* The axles. */
        {TRUCK(AXLEX("'tractor'", "0.5", "") ", " AXLEX(
             "'dolly'", "-2.5", "") ", " AXLEX("'trailer'", "-1.8", "")),
         PH_E_INVALID, "/vehicle/axles/1/body"},
        {TRUCK(AXLEX("'tractor'", "0.5", "") ", " AXLEX(
             "1", "-2.5", "") ", " AXLEX("'trailer'", "-1.8", "")),
         PH_E_INVALID, "/vehicle/axles/1/body"},
        {TRUCK("{'position': 0.5, 'unsprung_mass': 700, "
               "'suspension_stiffness': 4e5, 'tire_stiffness': 1.75e6}, " AXLEX(
                   "'trailer'", "-1.8", "")),
         PH_E_INVALID, "/vehicle/axles/0/body"},
        {TRUCK(AXLEX("'trailer'", "-1.8", "") ", " AXLEX("'trailer'", "-2.9",
                                                         "")),
         PH_E_INVALID, "/vehicle/axles"},
        {TRUCK(
             AXLEX("'tractor'", "0.5", "") ", " AXLEX("'tractor'", "-2.5", "")),
         PH_E_INVALID, "/vehicle/axles"},
        {TRUCK(""), PH_E_INVALID, "/vehicle/axles"},
        {TRUCKX(TRACTOR, TRAILER, PINS, "", "") /* axles: [] */, PH_E_INVALID,
         "/vehicle/axles"},
        {TRUCK(AXLES ", {'body': 'trailer', 'position': -4, 'unsprung_mass': "
                     "0, 'suspension_stiffness': 7.5e5, 'tire_stiffness': "
                     "3.5e6}"),
         PH_E_INVALID, "/vehicle/axles/4/unsprung_mass"},
        {TRUCK(AXLEX("'tractor'", "0.5", "") ", " AXLEX("'trailer'", "-1.8",
                                                        ", 'colour': 'red'")),
         PH_E_INVALID, "/vehicle/axles/1/colour"},
        {TRUCK(AXLEX("'tractor'", "0.5", "") ", 7"), PH_E_INVALID,
         "/vehicle/axles/1"},
        {TRUCK(AXLEX("'tractor'", "'front'", "") ", " AXLEX("'trailer'", "-1.8",
                                                            "")),
         PH_E_INVALID, "/vehicle/axles/0/position"},
        {TRUCK(
             AXLEX("'tractor'", "2e6", "") ", " AXLEX("'trailer'", "-1.8", "")),
         PH_E_INVALID, "/vehicle/axles/0/position"},
        {TRUCK(AXLEX("'tractor'", "0.5", "") ", " AXLEX(
             "'trailer'", "-1.8", ", 'suspension_damping': -1")),
         PH_E_INVALID, "/vehicle/axles/1/suspension_damping"},
        {TRUCK(AXLEX("'tractor'", "0.5", ", 'tire_damping': -1") ", " AXLEX(
             "'trailer'", "-1.8", "")),
         PH_E_INVALID, "/vehicle/axles/0/tire_damping"},
        /* Members of the vehicle. */
        {TRUCKX(TRACTOR, TRAILER, PINS, AXLES, ", 'mass': 36000"), PH_E_INVALID,
         "/vehicle/mass"},
        {"{'vehicle': {'model': 'articulated', " TRACTOR ", " TRAILER ", " PINS
         ", 'axles': {}}, 'irregularity': {'shape': 'cosine', "
         "'depth': 0.01, 'width': 0.6}, 'speed': 20}",
         PH_E_INVALID, "/vehicle/axles"},
        {TRUCKX(TRACTOR, TRAILER, PINS, AXLES, ", 'damping_method': 'rough'"),
         PH_E_INVALID, "/vehicle/damping_method"},
        /* One axle on each body: the tractor pitches freely about the
         * kingpin and its axle. */
        {TRUCK(
             AXLEX("'tractor'", "0.5", "") ", " AXLEX("'trailer'", "-1.8", "")),
         PH_E_STIFFNESS_NOT_SPD, "/vehicle"},
        /* The tractor's axles both ahead of its centre of mass and the
         * kingpin: the front one would have to pull on the road. */
        {TRUCK(AXLEX("'tractor'", "3.5", "") ", " AXLEX(
             "'tractor'", "3", "") ", " AXLEX("'trailer'", "-1.8", "")),
         PH_E_INVALID, "/vehicle/axles/0/position"},
    };

    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++)
        refuse(&cases[i]);
}

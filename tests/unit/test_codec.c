/*
 * test_codec: the request and response documents (src/json/decode.c, encode.c,
 * problem.c), through the codec_* functions directly, no processes.
 *
 * Decoding: valid documents of every vehicle model (the built M, Kbar, S_v,
 * K_int, l and gravity flags checked against docs/model.md section 1 by values
 * worked out by hand), roads given as one object or an array, profiles,
 * offsets, the default frequency tolerance, curve grids and vehicle_id; then
 * every class of refusal with its exact code and the JSON Pointer of the
 * first item, the output struct zeroed each time and the problem encodable.
 *
 * Encoding: the problem document (RFC 9457) against its struct, detail cut
 * inside a multi-byte UTF-8 character, and the compute and vehicle documents
 * parsed back with every number equal to the struct's value exactly (reals
 * are printed in the shortest form that reads back, which round-trips a
 * double); a non-finite number makes the encoder return NULL.
 *
 * Documents are written with ' for " to stay readable; dq() converts them.
 */
#include <criterion/criterion.h>
#include <jansson.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "pipeline/pipeline.h"
#include "potholed/engine.h"
#include "json/codec.h"
#include "json/pointer.h"

/* ---- documents --------------------------------------------------------- */

#define QCX(X)                                                                 \
    "{'model': 'quarter_car', 'sprung_mass': 36000, "                          \
    "'unsprung_mass': 4000, 'suspension_stiffness': 8e6, "                     \
    "'tire_stiffness': 2.4e7" X "}"
#define QC QCX("")

#define AXLEX(x, X)                                                            \
    "{'position': " x ", 'unsprung_mass': 2000, "                              \
    "'suspension_stiffness': 4e6, 'tire_stiffness': 1.2e7" X "}"
#define AXLE(x) AXLEX(x, "")
#define RIGIDX(AXLES, X)                                                       \
    "{'model': 'rigid_body', 'mass': 36000, 'pitch_inertia': 144000, "         \
    "'axles': [" AXLES "]" X "}"
/* The paper's half car (Fig. 2(b)). */
#define HALF RIGIDX(AXLE("1.5") ", " AXLE("-1.5"), "")

#define MATS(M, K, S, C, L, X)                                                 \
    "{'model': 'matrices', 'mass': " M ", 'free_stiffness': " K                \
    ", 'sensor': " S ", 'contact_stiffness': " C ", 'contact_positions': " L X \
    "}"
#define QM  "[[36000, 0], [0, 4000]]"
#define QK  "[[8e6, -8e6], [-8e6, 8e6]]"
#define QS  "[[0, 1]]"
#define QKT "[[2.4e7]]"
#define QL  "[0]"
/* The quarter car as matrices. */
#define QMAT(X) MATS(QM, QK, QS, QKT, QL, X)

#define COSX(X)       "{'shape': 'cosine', 'depth': 0.05, 'width': 1" X "}"
#define COS           COSX("")
#define PROF(x, r, X) "{'shape': 'profile', 'x': " x ", 'elevation': " r X "}"

#define REQV(V, I, X)   "{'vehicle': " V ", 'irregularity': " I X "}"
#define REQ(V, I, X)    REQV(V, I, ", 'speed': 20" X)
#define GRID(lo, hi, n) "{'min': " lo ", 'max': " hi ", 'points': " n "}"
#define CURVES(C)       REQ(QC, COS, ", 'curves': " C)
#define BV(lo, hi, n)   "'b_over_v': " GRID(lo, hi, n)
#define SP(lo, hi, n)   "'speed': " GRID(lo, hi, n)

#define ID64 "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef"

/* A new copy of s with every ' turned into ". */
static char *dq(const char *s)
{
    size_t n = strlen(s);
    char *t = malloc(n + 1);

    cr_assert_not_null(t);
    for (size_t i = 0; i <= n; i++)
        t[i] = s[i] == '\'' ? '"' : s[i];
    return t;
}

static struct ph_limits default_limits(void)
{
    struct ph_limits lim;

    engine_default_limits(&lim);
    return lim;
}

/* Small limits, so that documents past them stay small. */
static struct ph_limits small_limits(void)
{
    struct ph_limits lim = default_limits();

    lim.max_dofs = 3;
    lim.max_contacts = 2;
    lim.max_points = 10;
    lim.max_profile_points = 4;
    lim.max_irregularities = 2;
    return lim;
}

static bool all_zero(const void *p, size_t n)
{
    const unsigned char *b = p;

    for (size_t i = 0; i < n; i++)
        if (b[i] != 0)
            return false;
    return true;
}

/* True when s[0..n-1] is well-formed UTF-8 (RFC 3629: no overlongs, no
 * surrogates, nothing past U+10FFFF). */
static bool utf8_valid(const char *s, size_t n)
{
    const unsigned char *u = (const unsigned char *)s;
    size_t i = 0;

    while (i < n) {
        unsigned c = u[i];
        size_t need;
        unsigned long cp;

        if (c < 0x80) {
            i++;
            continue;
        }
        if (c >= 0xC2 && c <= 0xDF) {
            need = 1;
            cp = c & 0x1F;
        } else if (c >= 0xE0 && c <= 0xEF) {
            need = 2;
            cp = c & 0x0F;
        } else if (c >= 0xF0 && c <= 0xF4) {
            need = 3;
            cp = c & 0x07;
        } else {
            return false;
        }
        if (i + need >= n)
            return false;
        for (size_t k = 1; k <= need; k++) {
            if ((u[i + k] & 0xC0) != 0x80)
                return false;
            cp = (cp << 6) | (u[i + k] & 0x3F);
        }
        if ((need == 2 && cp < 0x800) || (need == 3 && cp < 0x10000) ||
            (cp >= 0xD800 && cp <= 0xDFFF) || cp > 0x10FFFF)
            return false;
        i += need + 1;
    }
    return true;
}

/* Parses an encoder's output, which must be JSON and valid UTF-8. */
static json_t *parse_output(const char *s, size_t len)
{
    json_error_t err;
    json_t *j;

    cr_assert_not_null(s, "the encoder returned NULL");
    cr_assert_eq(len, strlen(s));
    cr_assert(utf8_valid(s, len), "output is not valid UTF-8");
    j = json_loadb(s, len, JSON_REJECT_DUPLICATES, &err);
    cr_assert_not_null(j, "output is not JSON: %s: %s", err.text, s);
    cr_assert(json_is_object(j));
    return j;
}

/* ---- decoding helpers -------------------------------------------------- */

static ph_status decode_raw(const char *buf, size_t len,
                            const struct ph_limits *lim, bool allow,
                            struct ph_request *req, struct ph_problem *pb)
{
    /* Garbage in *req: the decoder must not read it, and must zero it. */
    memset(req, 0xA5, sizeof(*req));
    error_problem_init(pb);
    return codec_decode_request(buf, len, lim, allow, req, pb);
}

static ph_status decode(const char *doc, const struct ph_limits *lim,
                        bool allow, struct ph_request *req,
                        struct ph_problem *pb)
{
    char *s = dq(doc);
    ph_status st = decode_raw(s, strlen(s), lim, allow, req, pb);

    free(s);
    return st;
}

/* Decodes a document that must be accepted. */
static void accept_doc(const char *doc, const struct ph_limits *lim, bool allow,
                       struct ph_request *req)
{
    struct ph_problem pb;
    struct ph_limits dl = default_limits();
    ph_status st = decode(doc, lim ? lim : &dl, allow, req, &pb);

    cr_assert_eq(st, PH_OK, "refused (%d: %s): %s", (int)st, pb.detail, doc);
    cr_assert_eq(pb.code, PH_OK);
    cr_assert_eq(pb.nerrors, 0);
}

/* The problem of a refusal must encode to a document naming its code. */
static void check_problem_encodes(const struct ph_problem *pb, const char *doc)
{
    size_t len = 0;
    char *s = codec_encode_problem(pb, &len);
    json_t *j, *errs;

    cr_assert_not_null(s, "the problem of %s does not encode (detail %s)", doc,
                       pb->detail);
    j = parse_output(s, len);
    cr_assert_eq(json_integer_value(json_object_get(j, "status")),
                 error_http_status(pb->code));
    errs = json_object_get(j, "errors");
    cr_assert(json_is_array(errs));
    cr_assert_eq(json_array_size(errs), pb->nerrors);
    json_decref(j);
    free(s);
}

/* A refusal: its code, the pointer of its first item (NULL: no item), the
 * output zeroed, the problem encodable. */
static void refuse_raw(const char *buf, size_t len, const char *what,
                       const struct ph_limits *lim, bool allow, ph_status code,
                       const char *ptr)
{
    struct ph_request req;
    struct ph_problem pb;
    struct ph_limits dl = default_limits();
    ph_status st = decode_raw(buf, len, lim ? lim : &dl, allow, &req, &pb);

    cr_assert_eq(st, code, "%s: code %d (%s), want %d", what, (int)st,
                 pb.detail, (int)code);
    cr_assert_eq(pb.code, code);
    cr_assert_neq(pb.detail[0], '\0', "%s: no detail", what);
    if (ptr == NULL) {
        cr_assert_eq(pb.nerrors, 0, "%s: item %s", what, pb.items[0].pointer);
    } else {
        cr_assert_geq(pb.nerrors, 1, "%s: no item", what);
        cr_assert_str_eq(pb.items[0].pointer, ptr, "%s: pointer %s, want %s",
                         what, pb.items[0].pointer, ptr);
        cr_assert_neq(pb.items[0].message[0], '\0');
    }
    cr_assert(all_zero(&req, sizeof(req)), "%s: output not zeroed", what);
    check_problem_encodes(&pb, what);
}

struct refusal {
    const char *doc; /* ' for " */
    ph_status code;
    const char *ptr; /* of the first item, NULL for none */
};

static void refuse(const char *doc, const struct ph_limits *lim, bool allow,
                   ph_status code, const char *ptr)
{
    char *s = dq(doc);

    refuse_raw(s, strlen(s), doc, lim, allow, code, ptr);
    free(s);
}

static void refuse_all(const struct refusal *c, size_t n,
                       const struct ph_limits *lim, bool allow)
{
    for (size_t i = 0; i < n; i++)
        refuse(c[i].doc, lim, allow, c[i].code, c[i].ptr);
}

#define REFUSE_ALL(cases, lim, allow)                                          \
    refuse_all(cases, sizeof(cases) / sizeof(cases[0]), lim, allow)

static void expect_doubles(const double *got, const double *want, size_t n,
                           const char *what)
{
    for (size_t i = 0; i < n; i++)
        cr_assert(got[i] == want[i], "%s[%zu] = %.17g, want %.17g", what, i,
                  got[i], want[i]);
}

/* ---- valid documents ---------------------------------------------------- */

Test(codec, decode_quarter_car)
{
    struct ph_request req;
    const struct ph_vehicle *v = &req.vehicle;
    /* docs/model.md section 1: M = diag(m_s, m_u), Kbar = k_s [[1,-1],[-1,1]],
     * S_v = [0 1], K_int = [k_t], l = [0]; gravity on both DOFs. */
    const double M[] = {36000, 0, 0, 4000};
    const double K[] = {8e6, -8e6, -8e6, 8e6};
    const double S[] = {0, 1};
    const double Kt[] = {2.4e7};
    const double l[] = {0};

    accept_doc(REQ(QC, COS, ""), NULL, false, &req);
    cr_assert(req.has_vehicle);
    cr_assert_eq(v->n, 2);
    cr_assert_eq(v->m, 1);
    expect_doubles(v->M, M, 4, "M");
    expect_doubles(v->Kbar, K, 4, "Kbar");
    expect_doubles(v->Sv, S, 2, "Sv");
    expect_doubles(v->Kint, Kt, 1, "Kint");
    expect_doubles(v->l, l, 1, "l");
    cr_assert_not_null(v->gravity);
    cr_assert_eq(v->gravity[0], 1);
    cr_assert_eq(v->gravity[1], 1);
    cr_assert_str_eq(req.vehicle_id, "");

    refuse(REQ(QC, COSX(", 'offset': -1"), ""), NULL, false, PH_E_INVALID,
           "/irregularity/offset");
    cr_assert_eq(req.road.count, 1);
    cr_assert_eq(req.road.items[0].shape, PH_SHAPE_COSINE);
    cr_assert(req.road.items[0].depth == 0.05);
    cr_assert(req.road.items[0].width == 1.0);
    cr_assert(req.road.items[0].offset == 0.0);
    cr_assert(req.road.items[0].amplitude == 0.05);
    cr_assert(req.road.extent == 1.0);

    cr_assert(req.query.speed == 20.0);
    cr_assert(req.query.tolerance == 0.01);
    cr_assert(req.query.tolerance == PH_DEFAULT_TOLERANCE);
    cr_assert_not(req.query.want_b_over_v);
    cr_assert_not(req.query.want_speed);
    engine_request_free(&req);
}

Test(codec, decode_rigid_body_paper_half_car)
{
    struct ph_request req;
    const struct ph_vehicle *v = &req.vehicle;
    /* DOFs [heave, pitch, axle 1, axle 2]; u_1 = (1, 1.5, -1, 0),
     * u_2 = (1, -1.5, 0, -1), k_s = 4e6:
     * Kbar = 4e6 (u_1 u_1^T + u_2 u_2^T), worked out entry by entry. */
    /* clang-format off */
    const double M[16] = {36000, 0,      0,    0,
                          0,     144000, 0,    0,
                          0,     0,      2000, 0,
                          0,     0,      0,    2000};
    const double K[16] = {8e6,  0,     -4e6, -4e6,
                          0,    1.8e7, -6e6, 6e6,
                          -4e6, -6e6,  4e6,  0,
                          -4e6, 6e6,   0,    4e6};
    /* clang-format on */
    const double S[8] = {0, 0, 1, 0, 0, 0, 0, 1};
    const double Kt[4] = {1.2e7, 0, 0, 1.2e7};
    const double l[2] = {0, 3};

    accept_doc(REQ(HALF, COS, ""), NULL, false, &req);
    cr_assert(req.has_vehicle);
    cr_assert_eq(v->n, 4);
    cr_assert_eq(v->m, 2);
    expect_doubles(v->M, M, 16, "M");
    expect_doubles(v->Kbar, K, 16, "Kbar");
    expect_doubles(v->Sv, S, 8, "Sv");
    expect_doubles(v->Kint, Kt, 4, "Kint");
    expect_doubles(v->l, l, 2, "l");
    /* Gravity on every heave and axle DOF, not on the pitch. */
    cr_assert_not_null(v->gravity);
    cr_assert_eq(v->gravity[0], 1);
    cr_assert_eq(v->gravity[1], 0);
    cr_assert_eq(v->gravity[2], 1);
    cr_assert_eq(v->gravity[3], 1);
    engine_request_free(&req);
}

Test(codec, decode_rigid_body_three_unequal_axles)
{
    struct ph_request req;
    const struct ph_vehicle *v = &req.vehicle;
    /* Axles at x = 2, 0.5, -1.5 with k_s = 1e6, 2e6, 3e6 and k_t = 5e6,
     * 6e6, 7e6, unsprung masses 100, 200, 300.  By hand:
     * Kbar_hh = sum k_s = 6e6; Kbar_hp = sum k_s x = -1.5e6;
     * Kbar_pp = sum k_s x^2 = 4e6 + 0.5e6 + 6.75e6 = 11.25e6;
     * Kbar_h,ai = -k_s,i; Kbar_p,ai = -k_s,i x_i = -2e6, -1e6, 4.5e6;
     * Kbar_ai,ai = k_s,i; l_i = 2 - x_i = 0, 1.5, 3.5. */
    const char *doc =
        REQ(RIGIDX("{'position': 2, 'unsprung_mass': 100, "
                   "'suspension_stiffness': 1e6, 'tire_stiffness': 5e6}, "
                   "{'position': 0.5, 'unsprung_mass': 200, "
                   "'suspension_stiffness': 2e6, 'tire_stiffness': 6e6}, "
                   "{'position': -1.5, 'unsprung_mass': 300, "
                   "'suspension_stiffness': 3e6, 'tire_stiffness': 7e6}",
                   ""),
            COS, "");
    /* clang-format off */
    const double K[25] = {
        6e6,    -1.5e6,  -1e6, -2e6, -3e6,  /* heave  */
        -1.5e6, 11.25e6, -2e6, -1e6, 4.5e6, /* pitch  */
        -1e6,   -2e6,    1e6,  0,    0,     /* axle 1 */
        -2e6,   -1e6,    0,    2e6,  0,     /* axle 2 */
        -3e6,   4.5e6,   0,    0,    3e6};  /* axle 3 */
    /* clang-format on */
    const double Mdiag[5] = {36000, 144000, 100, 200, 300};
    const double Kt[9] = {5e6, 0, 0, 0, 6e6, 0, 0, 0, 7e6};
    const double l[3] = {0, 1.5, 3.5};
    const unsigned char g[5] = {1, 0, 1, 1, 1};

    accept_doc(doc, NULL, false, &req);
    cr_assert_eq(v->n, 5);
    cr_assert_eq(v->m, 3);
    for (size_t i = 0; i < 5; i++)
        for (size_t j = 0; j < 5; j++)
            cr_assert(v->M[i * 5 + j] == (i == j ? Mdiag[i] : 0.0),
                      "M[%zu][%zu]", i, j);
    expect_doubles(v->Kbar, K, 25, "Kbar");
    for (size_t s = 0; s < 3; s++)
        for (size_t i = 0; i < 5; i++)
            cr_assert(v->Sv[s * 5 + i] == (i == s + 2 ? 1.0 : 0.0),
                      "Sv[%zu][%zu]", s, i);
    expect_doubles(v->Kint, Kt, 9, "Kint");
    expect_doubles(v->l, l, 3, "l");
    for (size_t i = 0; i < 5; i++)
        cr_assert_eq(v->gravity[i], g[i], "gravity[%zu]", i);
    engine_request_free(&req);
}

Test(codec, decode_matrices_with_gravity)
{
    struct ph_request req;
    const struct ph_vehicle *v = &req.vehicle;
    const double M[] = {36000, 0, 0, 4000};
    const double K[] = {8e6, -8e6, -8e6, 8e6};

    accept_doc(REQ(QMAT(", 'gravity_dofs': [1, 0]"), COS, ""), NULL, false,
               &req);
    cr_assert(req.has_vehicle);
    cr_assert_eq(v->n, 2);
    cr_assert_eq(v->m, 1);
    expect_doubles(v->M, M, 4, "M");
    expect_doubles(v->Kbar, K, 4, "Kbar");
    cr_assert(v->Sv[0] == 0.0 && v->Sv[1] == 1.0);
    cr_assert(v->Kint[0] == 2.4e7);
    cr_assert(v->l[0] == 0.0);
    cr_assert_not_null(v->gravity);
    cr_assert_eq(v->gravity[0], 1);
    cr_assert_eq(v->gravity[1], 0);
    engine_request_free(&req);
}

Test(codec, decode_matrices_without_gravity)
{
    struct ph_request req;

    accept_doc(REQ(QMAT(""), COS, ""), NULL, false, &req);
    cr_assert(req.has_vehicle);
    cr_assert_eq(req.vehicle.n, 2);
    /* Unknown gravity DOFs: no static loads later. */
    cr_assert_null(req.vehicle.gravity);
    engine_request_free(&req);
}

Test(codec, decode_matrices_row_major)
{
    struct ph_request req;
    const struct ph_vehicle *v = &req.vehicle;
    /* Not physical (the decoder does not validate), but every entry is
     * distinct, so the layout shows: row-major, rows as given. */
    const char *doc =
        REQ(MATS("[[1, 2], [3, 4]]", "[[5, 6], [7, 8]]", "[[9, 10], [11, 12]]",
                 "[[13, 14], [15, 16]]", "[0, 2.5]", ""),
            COS, "");
    const double M[] = {1, 2, 3, 4}, K[] = {5, 6, 7, 8};
    const double S[] = {9, 10, 11, 12}, Kt[] = {13, 14, 15, 16};
    const double l[] = {0, 2.5};

    accept_doc(doc, NULL, false, &req);
    cr_assert_eq(v->n, 2);
    cr_assert_eq(v->m, 2);
    expect_doubles(v->M, M, 4, "M");
    expect_doubles(v->Kbar, K, 4, "Kbar");
    expect_doubles(v->Sv, S, 4, "Sv");
    expect_doubles(v->Kint, Kt, 4, "Kint");
    expect_doubles(v->l, l, 2, "l");
    engine_request_free(&req);
}

Test(codec, decode_quarter_car_as_matrices_equals_model)
{
    struct ph_request a, b;

    accept_doc(REQ(QC, COS, ""), NULL, false, &a);
    accept_doc(REQ(QMAT(", 'gravity_dofs': [1, 1]"), COS, ""), NULL, false, &b);
    cr_assert_eq(a.vehicle.n, b.vehicle.n);
    cr_assert_eq(a.vehicle.m, b.vehicle.m);
    expect_doubles(a.vehicle.M, b.vehicle.M, 4, "M");
    expect_doubles(a.vehicle.Kbar, b.vehicle.Kbar, 4, "Kbar");
    expect_doubles(a.vehicle.Sv, b.vehicle.Sv, 2, "Sv");
    expect_doubles(a.vehicle.Kint, b.vehicle.Kint, 1, "Kint");
    cr_assert_eq(memcmp(a.vehicle.gravity, b.vehicle.gravity, 2), 0);
    engine_request_free(&a);
    engine_request_free(&b);
}

Test(codec, decode_single_irregularity_vs_array)
{
    struct ph_request a, b;

    accept_doc(REQ(QC, COS, ""), NULL, false, &a);
    refuse(REQ(QC, COSX(", 'offset': -1"), ""), NULL, false, PH_E_INVALID,
           "/irregularity/offset");
    cr_assert_eq(a.road.count, 1);

    accept_doc(REQ(QC, "[" COS "]", ""), NULL, false, &b);
    refuse(REQ(QC, "[" COSX(", 'offset': -1") "]", ""), NULL, false,
           PH_E_INVALID, "/irregularity/0/offset");
    cr_assert_eq(b.road.count, 1);
    cr_assert_eq(b.road.items[0].shape, PH_SHAPE_COSINE);
    cr_assert(b.road.items[0].depth == 0.05);
    cr_assert(b.road.items[0].width == 1.0);
    cr_assert(b.road.extent == 1.0);
    engine_request_free(&a);
    engine_request_free(&b);
}

Test(codec, decode_sequence_with_offsets)
{
    struct ph_request req;
    const struct ph_road *r = &req.road;
#define ROAD3                                                                  \
    "[{'shape': 'cosine', 'depth': 0.03, 'width': 0.8}, "                      \
    "{'shape': 'half_sine', 'depth': -0.02, 'width': 0.5, 'offset': 3}, "      \
    "{'shape': 'cosine', 'depth': 0.01, 'width': 0.25, 'offset': 1.5}]"

    accept_doc(REQ(QC, ROAD3, ""), NULL, false, &req);
    refuse(REQ(QC, "[" COS ", " COSX(", 'offset': -1") "]", ""), NULL, false,
           PH_E_INVALID, "/irregularity/1/offset");
    cr_assert_eq(r->count, 3);
    cr_assert_eq(r->items[0].shape, PH_SHAPE_COSINE);
    cr_assert(r->items[0].offset == 0.0);
    cr_assert_eq(r->items[1].shape, PH_SHAPE_HALF_SINE);
    cr_assert(r->items[1].depth == -0.02);
    cr_assert(r->items[1].width == 0.5);
    cr_assert(r->items[1].offset == 3.0);
    /* A bump's amplitude is abs(depth). */
    cr_assert(r->items[1].amplitude == 0.02);
    cr_assert(r->items[2].offset == 1.5);
    /* b = max_k (o_k + b_k) = 3 + 0.5. */
    cr_assert(r->extent == 3.5);
    engine_request_free(&req);
}

Test(codec, decode_profile_shifted_to_zero)
{
    struct ph_request req;
    const struct ph_irregularity *p;
    const double x[] = {0, 0.5, 1, 2}, r[] = {0, -0.01, 0.02, 0};

    accept_doc(
        REQ(QC, PROF("[2, 2.5, 3, 4]", "[0, -0.01, 0.02, 0]", ", 'offset': 1"),
            ""),
        NULL, false, &req);
    p = &req.road.items[0];
    cr_assert_eq(p->shape, PH_SHAPE_PROFILE);
    cr_assert_eq(p->npoints, 4);
    /* x measured from x_first; width = x_last - x_first. */
    expect_doubles(p->x, x, 4, "x");
    expect_doubles(p->r, r, 4, "r");
    cr_assert(p->width == 2.0);
    cr_assert(p->amplitude == 0.02);
    cr_assert(p->offset == 1.0);
    cr_assert(req.road.extent == 3.0);
    engine_request_free(&req);
}

Test(codec, decode_frequency_tolerance)
{
    struct ph_request req;

    accept_doc(REQ(QC, COS, ""), NULL, false, &req);
    cr_assert(req.query.tolerance == 0.01);
    engine_request_free(&req);
    accept_doc(REQ(QC, COS, ", 'frequency_tolerance': 0"), NULL, false, &req);
    cr_assert(req.query.tolerance == 0.0);
    engine_request_free(&req);
    accept_doc(REQ(QC, COS, ", 'frequency_tolerance': 0.25"), NULL, false,
               &req);
    cr_assert(req.query.tolerance == 0.25);
    engine_request_free(&req);
}

Test(codec, decode_curve_grids)
{
    struct ph_request req;
    const struct ph_query *q = &req.query;

    accept_doc(CURVES("{" BV("0.01", "0.2", "5") ", " SP("5", "40", "8") "}"),
               NULL, false, &req);
    cr_assert(q->want_b_over_v);
    cr_assert(q->b_over_v.min == 0.01);
    cr_assert(q->b_over_v.max == 0.2);
    cr_assert_eq(q->b_over_v.points, 5);
    cr_assert(q->want_speed);
    cr_assert(q->speeds.min == 5.0);
    cr_assert(q->speeds.max == 40.0);
    cr_assert_eq(q->speeds.points, 8);
    engine_request_free(&req);

    accept_doc(CURVES("{'speed': " GRID("5", "40", "2") "}"), NULL, false,
               &req);
    cr_assert_not(q->want_b_over_v);
    cr_assert(q->want_speed);
    cr_assert_eq(q->speeds.points, 2);
    engine_request_free(&req);

    accept_doc(CURVES("{}"), NULL, false, &req);
    cr_assert_not(q->want_b_over_v);
    cr_assert_not(q->want_speed);
    engine_request_free(&req);
}

Test(codec, decode_speed_curves_for_several_irregularities)
{
    struct ph_request req;

    accept_doc(REQ(QC, "[" COS ", " COSX(", 'offset': 2") "]",
                   ", 'curves': {'speed': " GRID("5", "40", "3") "}"),
               NULL, false, &req);
    cr_assert(req.query.want_speed);
    cr_assert_eq(req.road.count, 2);
    engine_request_free(&req);
}

Test(codec, decode_vehicle_id_only_when_allowed)
{
    struct ph_request req;

    accept_doc("{'vehicle_id': '" ID64 "', 'irregularity': " COS
               ", 'speed': 20}",
               NULL, true, &req);
    cr_assert_not(req.has_vehicle);
    cr_assert_str_eq(req.vehicle_id, ID64);
    cr_assert(all_zero(&req.vehicle, sizeof(req.vehicle)));
    cr_assert_eq(req.road.count, 1);
    engine_request_free(&req);

    /* With allow_vehicle_id a full vehicle is still fine. */
    accept_doc(REQ(QC, COS, ""), NULL, true, &req);
    cr_assert(req.has_vehicle);
    cr_assert_str_eq(req.vehicle_id, "");
    engine_request_free(&req);

    /* Without, vehicle_id is an unknown member. */
    refuse("{'vehicle_id': '" ID64 "', 'irregularity': " COS ", 'speed': 20}",
           NULL, false, PH_E_INVALID, "/vehicle_id");
    refuse(REQ(QC, COS, ", 'vehicle_id': '" ID64 "'"), NULL, false,
           PH_E_INVALID, "/vehicle_id");
}

Test(codec, decode_reads_only_len_bytes)
{
    char *s = dq(REQ(QC, COS, ""));
    size_t n = strlen(s);
    char *exact = malloc(n); /* no NUL: valgrind sees an over-read */
    struct ph_request req;
    struct ph_problem pb;

    cr_assert_not_null(exact);
    memcpy(exact, s, n);
    {
        struct ph_limits lim = default_limits();

        cr_assert_eq(decode_raw(exact, n, &lim, false, &req, &pb), PH_OK, "%s",
                     pb.detail);
        engine_request_free(&req);
        /* One byte short is a truncated document. */
        cr_assert_eq(decode_raw(exact, n - 1, &lim, false, &req, &pb),
                     PH_E_JSON_SYNTAX);
        cr_assert(all_zero(&req, sizeof(req)));
    }
    free(exact);
    free(s);
}

Test(codec, decode_at_the_limits)
{
    struct ph_limits lim = small_limits();
    struct ph_request req;

    /* Exactly at each small limit is accepted. */
    accept_doc(REQ(RIGIDX(AXLE("0"), ""), COS, ""), &lim, false, &req);
    cr_assert_eq(req.vehicle.n, 3);
    engine_request_free(&req);
    accept_doc(REQ(QC, PROF("[0, 1, 2, 3]", "[0, 0.01, 0.01, 0]", ""), ""),
               &lim, false, &req);
    cr_assert_eq(req.road.items[0].npoints, 4);
    engine_request_free(&req);
    accept_doc(REQ(QC, "[" COS ", " COS "]", ""), &lim, false, &req);
    cr_assert_eq(req.road.count, 2);
    engine_request_free(&req);
    accept_doc(CURVES("{'b_over_v': " GRID("0.01", "0.1", "10") "}"), &lim,
               false, &req);
    cr_assert_eq(req.query.b_over_v.points, 10);
    engine_request_free(&req);
}

Test(codec, decode_vehicle_document)
{
    struct ph_limits lim = default_limits();
    struct ph_vehicle v;
    struct ph_problem pb;
    char *s = dq("{'vehicle': " HALF "}");

    memset(&v, 0xA5, sizeof(v));
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_vehicle_document(s, strlen(s), &lim, &v, &pb),
                 PH_OK, "%s", pb.detail);
    cr_assert_eq(v.n, 4);
    cr_assert_eq(v.m, 2);
    cr_assert(v.l[1] == 3.0);
    vehicle_free(&v);
    free(s);

    /* A compute request is not a vehicle document. */
    s = dq(REQ(QC, COS, ""));
    memset(&v, 0xA5, sizeof(v));
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_vehicle_document(s, strlen(s), &lim, &v, &pb),
                 PH_E_INVALID);
    cr_assert_str_eq(pb.items[0].pointer, "/irregularity");
    cr_assert(all_zero(&v, sizeof(v)));
    free(s);

    /* An error after the vehicle is built frees it. */
    s = dq("{'vehicle': " QC ", 'colour': 1}");
    memset(&v, 0xA5, sizeof(v));
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_vehicle_document(s, strlen(s), &lim, &v, &pb),
                 PH_E_INVALID);
    cr_assert_str_eq(pb.items[0].pointer, "/colour");
    cr_assert(all_zero(&v, sizeof(v)));
    free(s);

    s = dq("{}");
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_vehicle_document(s, strlen(s), &lim, &v, &pb),
                 PH_E_INVALID);
    cr_assert_str_eq(pb.items[0].pointer, "/vehicle");
    free(s);

    s = dq("{'vehicle': " QMAT(", 'gravity_dofs': [1]") "}");
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_vehicle_document(s, strlen(s), &lim, &v, &pb),
                 PH_E_DIMENSION);
    cr_assert_str_eq(pb.items[0].pointer, "/vehicle/gravity_dofs");
    cr_assert(all_zero(&v, sizeof(v)));
    free(s);

    s = dq("{'vehicle': 1,}");
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_vehicle_document(s, strlen(s), &lim, &v, &pb),
                 PH_E_JSON_SYNTAX);
    free(s);
}

/* ---- refusals ----------------------------------------------------------- */

Test(codec, refuse_unknown_members_at_every_level)
{
    static const struct refusal cases[] = {
        {REQ(QC, COS, ", 'colour': 'red'"), PH_E_INVALID, "/colour"},
        {REQ(QCX(", 'colour': 1"), COS, ""), PH_E_INVALID, "/vehicle/colour"},
        /* A member of another model is unknown to this one. */
        {REQ(QCX(", 'mass': 1"), COS, ""), PH_E_INVALID, "/vehicle/mass"},
        {REQ(RIGIDX(AXLE("1"), ", 'colour': 1"), COS, ""), PH_E_INVALID,
         "/vehicle/colour"},
        {REQ(RIGIDX(AXLE("1") ", " AXLEX("-1", ", 'colour': 1"), ""), COS, ""),
         PH_E_INVALID, "/vehicle/axles/1/colour"},
        {REQ(QMAT(", 'colour': 1"), COS, ""), PH_E_INVALID, "/vehicle/colour"},
        {REQ(QC, COSX(", 'colour': 1"), ""), PH_E_INVALID,
         "/irregularity/colour"},
        /* A profile member on a shaped irregularity, and the reverse. */
        {REQ(QC, COSX(", 'x': [0, 1]"), ""), PH_E_INVALID, "/irregularity/x"},
        {REQ(QC, PROF("[0, 1, 2]", "[0, 1, 0]", ", 'depth': 1"), ""),
         PH_E_INVALID, "/irregularity/depth"},
        {REQ(QC, "[" COS ", " COSX(", 'colour': 1") "]", ""), PH_E_INVALID,
         "/irregularity/1/colour"},
        {CURVES("{'colour': 1}"), PH_E_INVALID, "/curves/colour"},
        {CURVES("{'speed': {'min': 1, 'max': 2, 'points': 3, 'step': 1}}"),
         PH_E_INVALID, "/curves/speed/step"},
        {CURVES("{'b_over_v': {'min': 1, 'max': 2, 'points': 3, 'n': 1}}"),
         PH_E_INVALID, "/curves/b_over_v/n"},
        {"{'vehicle': " QC ", 'irregularity': " COS ", 'Speed': 20}",
         PH_E_INVALID, "/Speed"},
    };

    REFUSE_ALL(cases, NULL, false);
}

Test(codec, refuse_keys_escaped_per_rfc6901)
{
    static const struct refusal cases[] = {
        {REQ(QC, COS, ", 'a/b~c': 1"), PH_E_INVALID, "/a~1b~0c"},
        {REQ(QCX(", '~1': 1"), COS, ""), PH_E_INVALID, "/vehicle/~01"},
        {CURVES("{'speed': {'min': 1, 'max': 2, 'points': 3, '/': 1}}"),
         PH_E_INVALID, "/curves/speed/~1"},
        /* The empty key is "/" (RFC 6901 section 5). */
        {REQ(QC, COS, ", '': 1"), PH_E_INVALID, "/"},
    };

    REFUSE_ALL(cases, NULL, false);
}

Test(codec, refuse_missing_members)
{
    static const struct refusal cases[] = {
        {"{'irregularity': " COS ", 'speed': 20}", PH_E_INVALID, "/vehicle"},
        {"{'vehicle': " QC ", 'speed': 20}", PH_E_INVALID, "/irregularity"},
        {REQV(QC, COS, ""), PH_E_INVALID, "/speed"},
        {REQ("{'sprung_mass': 1}", COS, ""), PH_E_INVALID, "/vehicle/model"},
        {REQ("{'model': 'quarter_car', 'sprung_mass': 36000, "
             "'unsprung_mass': 4000, 'suspension_stiffness': 8e6}",
             COS, ""),
         PH_E_INVALID, "/vehicle/tire_stiffness"},
        {REQ("{'model': 'rigid_body', 'mass': 1, 'pitch_inertia': 1}", COS, ""),
         PH_E_INVALID, "/vehicle/axles"},
        {REQ("{'model': 'rigid_body', 'mass': 1, 'axles': [" AXLE("0") "]}",
             COS, ""),
         PH_E_INVALID, "/vehicle/pitch_inertia"},
        {REQ(RIGIDX(AXLE("1") ", {'unsprung_mass': 2000, "
                              "'suspension_stiffness': 4e6, "
                              "'tire_stiffness': 1.2e7}",
                    ""),
             COS, ""),
         PH_E_INVALID, "/vehicle/axles/1/position"},
        {REQ("{'model': 'matrices', 'mass': " QM ", 'free_stiffness': " QK
             ", 'contact_stiffness': " QKT ", 'contact_positions': " QL "}",
             COS, ""),
         PH_E_INVALID, "/vehicle/sensor"},
        {REQ(QC, "{'depth': 1, 'width': 1}", ""), PH_E_INVALID,
         "/irregularity/shape"},
        {REQ(QC, "{'shape': 'cosine', 'depth': 0.05}", ""), PH_E_INVALID,
         "/irregularity/width"},
        {REQ(QC, "{'shape': 'profile', 'x': [0, 1, 2]}", ""), PH_E_INVALID,
         "/irregularity/elevation"},
        {REQ(QC, "[" COS ", {'shape': 'half_sine', 'width': 1}]", ""),
         PH_E_INVALID, "/irregularity/1/depth"},
        {CURVES("{'b_over_v': {'min': 0.01, 'max': 0.1}}"), PH_E_INVALID,
         "/curves/b_over_v/points"},
        {CURVES("{'speed': {'max': 10, 'points': 3}}"), PH_E_INVALID,
         "/curves/speed/min"},
    };

    REFUSE_ALL(cases, NULL, false);
    /* With allow_vehicle_id, neither vehicle nor vehicle_id. */
    refuse("{'irregularity': " COS ", 'speed': 20}", NULL, true, PH_E_INVALID,
           "/vehicle");
}

Test(codec, refuse_wrong_types)
{
    static const struct refusal cases[] = {
        {REQV(QC, COS, ", 'speed': '20'"), PH_E_INVALID, "/speed"},
        {REQV(QC, COS, ", 'speed': true"), PH_E_INVALID, "/speed"},
        {REQV(QC, COS, ", 'speed': null"), PH_E_INVALID, "/speed"},
        {REQV(QC, COS, ", 'speed': [20]"), PH_E_INVALID, "/speed"},
        {REQ("[]", COS, ""), PH_E_INVALID, "/vehicle"},
        {REQ("'quarter_car'", COS, ""), PH_E_INVALID, "/vehicle"},
        {REQ("null", COS, ""), PH_E_INVALID, "/vehicle"},
        {REQ("{'model': 1}", COS, ""), PH_E_INVALID, "/vehicle/model"},
        {REQ("{'model': 'bicycle'}", COS, ""), PH_E_INVALID, "/vehicle/model"},
        {REQ("{'model': 'quarter_car', 'sprung_mass': '36000', "
             "'unsprung_mass': 4000, 'suspension_stiffness': 8e6, "
             "'tire_stiffness': 2.4e7}",
             COS, ""),
         PH_E_INVALID, "/vehicle/sprung_mass"},
        {REQ("{'model': 'rigid_body', 'mass': 1, 'pitch_inertia': 1, "
             "'axles': {}}",
             COS, ""),
         PH_E_INVALID, "/vehicle/axles"},
        {REQ(RIGIDX(AXLE("1") ", 7", ""), COS, ""), PH_E_INVALID,
         "/vehicle/axles/1"},
        {REQ(RIGIDX(AXLE("'front'"), ""), COS, ""), PH_E_INVALID,
         "/vehicle/axles/0/position"},
        {REQ(MATS("'M'", QK, QS, QKT, QL, ""), COS, ""), PH_E_INVALID,
         "/vehicle/mass"},
        {REQ(MATS("[36000, 4000]", QK, QS, QKT, QL, ""), COS, ""), PH_E_INVALID,
         "/vehicle/mass/0"},
        {REQ(MATS("[[36000, 'a'], [0, 4000]]", QK, QS, QKT, QL, ""), COS, ""),
         PH_E_INVALID, "/vehicle/mass/0/1"},
        {REQ(MATS("[]", QK, QS, QKT, QL, ""), COS, ""), PH_E_INVALID,
         "/vehicle/mass"},
        {REQ(MATS(QM, QK, QS, QKT, "'0'", ""), COS, ""), PH_E_INVALID,
         "/vehicle/contact_positions"},
        {REQ(MATS(QM, QK, QS, QKT, "[null]", ""), COS, ""), PH_E_INVALID,
         "/vehicle/contact_positions/0"},
        {REQ(QC, "5", ""), PH_E_INVALID, "/irregularity"},
        {REQ(QC, "null", ""), PH_E_INVALID, "/irregularity"},
        {REQ(QC, "[]", ""), PH_E_INVALID, "/irregularity"},
        {REQ(QC, "[" COS ", 5]", ""), PH_E_INVALID, "/irregularity/1"},
        {REQ(QC, "{'shape': 3, 'depth': 1, 'width': 1}", ""), PH_E_INVALID,
         "/irregularity/shape"},
        {REQ(QC, "{'shape': 'square', 'depth': 1, 'width': 1}", ""),
         PH_E_INVALID, "/irregularity/shape"},
        {REQ(QC, "{'shape': 'cosine', 'depth': 'deep', 'width': 1}", ""),
         PH_E_INVALID, "/irregularity/depth"},
        {REQ(QC, COSX(", 'offset': '1'"), ""), PH_E_INVALID,
         "/irregularity/offset"},
        {REQ(QC, PROF("'x'", "[0, 1, 0]", ""), ""), PH_E_INVALID,
         "/irregularity/x"},
        {REQ(QC, PROF("[0, '1', 2]", "[0, 1, 0]", ""), ""), PH_E_INVALID,
         "/irregularity/x/1"},
        {REQ(QC, PROF("[0, 1, 2]", "[0, 1, false]", ""), ""), PH_E_INVALID,
         "/irregularity/elevation/2"},
        {REQ(QC, PROF("[]", "[]", ""), ""), PH_E_INVALID, "/irregularity/x"},
        {REQ(QC, COS, ", 'frequency_tolerance': '0.1'"), PH_E_INVALID,
         "/frequency_tolerance"},
        {CURVES("[]"), PH_E_INVALID, "/curves"},
        {CURVES("null"), PH_E_INVALID, "/curves"},
        {CURVES("{'speed': 3}"), PH_E_INVALID, "/curves/speed"},
        {CURVES("{'b_over_v': " GRID("'0.1'", "1", "3") "}"), PH_E_INVALID,
         "/curves/b_over_v/min"},
    };

    REFUSE_ALL(cases, NULL, false);
}

Test(codec, refuse_values_out_of_range)
{
    static const struct refusal cases[] = {
        {REQV(QC, COS, ", 'speed': 0"), PH_E_INVALID, "/speed"},
        {REQV(QC, COS, ", 'speed': -5"), PH_E_INVALID, "/speed"},
        {REQ(QC, COS, ", 'frequency_tolerance': -0.01"), PH_E_INVALID,
         "/frequency_tolerance"},
        {REQ("{'model': 'quarter_car', 'sprung_mass': -1, "
             "'unsprung_mass': 4000, 'suspension_stiffness': 8e6, "
             "'tire_stiffness': 2.4e7}",
             COS, ""),
         PH_E_INVALID, "/vehicle/sprung_mass"},
        {REQ(RIGIDX("", ""), COS, ""), PH_E_INVALID, "/vehicle/axles"},
        {REQ(QC, "{'shape': 'cosine', 'depth': 0, 'width': 1}", ""),
         PH_E_INVALID, "/irregularity/depth"},
        {REQ(QC, "{'shape': 'cosine', 'depth': 0.1, 'width': -1}", ""),
         PH_E_INVALID, "/irregularity/width"},
        {REQ(QC, COSX(", 'offset': -1"), ""), PH_E_INVALID,
         "/irregularity/offset"},
        {REQ(QC, "[" COS ", {'shape': 'half_sine', 'depth': 0.1, 'width': 0}]",
             ""),
         PH_E_INVALID, "/irregularity/1/width"},
        {REQ(QC, PROF("[0, 1, 2]", "[0.1, 0.2, 0]", ""), ""), PH_E_INVALID,
         "/irregularity/elevation/0"},
        {REQ(QC, PROF("[0, 1, 2]", "[0, 0.2, 0.1]", ""), ""), PH_E_INVALID,
         "/irregularity/elevation/2"},
        {REQ(QC, PROF("[0, 1, 1, 2]", "[0, 0.2, 0.1, 0]", ""), ""),
         PH_E_INVALID, "/irregularity/x/2"},
        {REQ(QC, PROF("[0, 1, 2]", "[0, 0, 0]", ""), ""), PH_E_INVALID,
         "/irregularity/elevation"},
        {REQ(QC, PROF("[0]", "[0]", ""), ""), PH_E_INVALID, "/irregularity/x"},
    };

    REFUSE_ALL(cases, NULL, false);
}

/* Numbers jansson cannot represent: it refuses them while parsing, so the
 * refusal has no pointer, only the position in the detail. */
Test(codec, refuse_non_finite_and_overflowing_numbers)
{
    /* Well-formed numbers no double (or 64-bit integer) holds: 422, with
     * the member's pointer, the number's text and its line and column. */
    static const struct {
        const char *doc, *ptr, *text;
    } cases[] = {
        {REQV(QC, COS, ", 'speed': 1e999"), "/speed", "1e999"},
        {REQV(QC, COS, ", 'speed': -1e999"), "/speed", "-1e999"},
        {REQ(QC, "{'shape': 'cosine', 'depth': 1e999, 'width': 1}", ""),
         "/irregularity/depth", "1e999"},
        {REQ(MATS("[[1e999, 0], [0, 4000]]", QK, QS, QKT, QL, ""), COS, ""),
         "/vehicle/mass/0/0", "1e999"},
        {REQV(QC, COS, ", 'speed': 123456789012345678901234567890"), "/speed",
         "123456789012345678901234"},
        {REQ("{'model': 'quarter_car', 'sprung_mass': "
             "-123456789012345678901234567890, 'unsprung_mass': 4000, "
             "'suspension_stiffness': 8e6, 'tire_stiffness': 2.4e7}",
             COS, ""),
         "/vehicle/sprung_mass", "-12345678901234567890123"},
        {CURVES("{'speed': " GRID("1", "2", "99999999999999999999") "}"),
         "/curves/speed/points", "99999999999999999999"},
    };

    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        struct ph_request req;
        struct ph_problem pb;
        struct ph_limits lim = default_limits();

        refuse(cases[i].doc, NULL, false, PH_E_INVALID, cases[i].ptr);
        decode(cases[i].doc, &lim, false, &req, &pb);
        cr_assert_not_null(strstr(pb.detail, "line 1, column "), "%s",
                           pb.detail);
        cr_assert_not_null(strstr(pb.detail, cases[i].text), "%s: want %s",
                           pb.detail, cases[i].text);
    }
}

Test(codec, refuse_duplicate_keys)
{
    static const struct refusal cases[] = {
        {REQ(QC, COS, ", 'speed': 30"), PH_E_JSON_SYNTAX, NULL},
        {REQ(QCX(", 'sprung_mass': 1"), COS, ""), PH_E_JSON_SYNTAX, NULL},
        {REQ(QC, COSX(", 'depth': 1"), ""), PH_E_JSON_SYNTAX, NULL},
        {CURVES("{'speed': " GRID("1", "2", "3") ", 'speed': " GRID("1", "2",
                                                                    "3") "}"),
         PH_E_JSON_SYNTAX, NULL},
    };
    struct ph_request req;
    struct ph_problem pb;
    struct ph_limits lim = default_limits();

    REFUSE_ALL(cases, NULL, false);
    decode(cases[0].doc, &lim, false, &req, &pb);
    cr_assert_not_null(strstr(pb.detail, "duplicate"), "%s", pb.detail);
}

Test(codec, refuse_malformed_json_with_position)
{
    static const char *const docs[] = {
        "",
        "   ",
        "{",
        "{'speed': }",
        "{'speed': 20,}",
        "{'speed' 20}",
        "{speed: 20}",
        "{'speed': 20} {}",
        "{'speed': 20}]",
        "{'speed': nul}",
        "{'speed': 020}",
        "{'speed': .5}",
        "{'speed': +5}",
        "{'speed': NaN}",
        "{'speed': Infinity}",
        "{'a': 'tab\there'}",
        "{'a': '\\x41'}",
    };

    for (size_t i = 0; i < sizeof(docs) / sizeof(docs[0]); i++) {
        struct ph_request req;
        struct ph_problem pb;
        struct ph_limits lim = default_limits();

        refuse(docs[i], NULL, false, PH_E_JSON_SYNTAX, NULL);
        decode(docs[i], &lim, false, &req, &pb);
        cr_assert_not_null(strstr(pb.detail, "line "), "%s", pb.detail);
        cr_assert_not_null(strstr(pb.detail, "column "), "%s", pb.detail);
    }
}

Test(codec, malformed_json_detail_names_line_and_column)
{
    struct ph_request req;
    struct ph_problem pb;
    struct ph_limits lim = default_limits();

    /* The error is on the third line. */
    cr_assert_eq(
        decode("{\n  'speed': 20,\n  'vehicle': ]\n}", &lim, false, &req, &pb),
        PH_E_JSON_SYNTAX);
    cr_assert_eq(strncmp(pb.detail, "line 3, column ", 15), 0, "%s", pb.detail);
    cr_assert_eq(pb.nerrors, 0);
}

Test(codec, refuse_root_not_an_object)
{
    refuse("[]", NULL, false, PH_E_INVALID, "");
    refuse("[{'vehicle': 1}]", NULL, false, PH_E_INVALID, "");
    refuse("[]", NULL, true, PH_E_INVALID, "");
    /* Well-formed scalars are not a request either: 422, not 400. */
    refuse("20", NULL, false, PH_E_INVALID, "");
    refuse("'x'", NULL, false, PH_E_INVALID, "");
    refuse("null", NULL, true, PH_E_INVALID, "");
}

static char *nested(size_t depth, const char *open, const char *inner,
                    const char *close, size_t *len)
{
    size_t lo = strlen(open), li = strlen(inner), lc = strlen(close);
    size_t n = depth * (lo + lc) + li;
    char *s = malloc(n + 1), *p;

    cr_assert_not_null(s);
    p = s;
    for (size_t i = 0; i < depth; i++, p += lo)
        memcpy(p, open, lo);
    memcpy(p, inner, li);
    p += li;
    for (size_t i = 0; i < depth; i++, p += lc)
        memcpy(p, close, lc);
    *p = '\0';
    *len = n;
    return s;
}

Test(codec, refuse_deep_nesting_without_crashing)
{
    size_t len;
    char *s;

    s = nested(100000, "[", "", "]", &len);
    refuse_raw(s, len, "100000 arrays", NULL, false, PH_E_JSON_SYNTAX, NULL);
    free(s);
    s = nested(100000, "{\"a\":", "1", "}", &len);
    refuse_raw(s, len, "100000 objects", NULL, false, PH_E_JSON_SYNTAX, NULL);
    free(s);
    /* Unclosed too. */
    s = nested(100000, "[", "", "", &len);
    refuse_raw(s, len, "100000 unclosed", NULL, false, PH_E_JSON_SYNTAX, NULL);
    free(s);
    /* Deep inside a member the decoder would walk. */
    {
        char *deep = nested(5000, "[", "1", "]", &len);
        char *pre =
            dq("{'vehicle': " QC ", 'irregularity': " COS ", 'speed': ");
        size_t lp = strlen(pre);
        char *doc = malloc(lp + len + 2);

        cr_assert_not_null(doc);
        memcpy(doc, pre, lp);
        memcpy(doc + lp, deep, len);
        memcpy(doc + lp + len, "}", 2);
        refuse_raw(doc, lp + len + 1, "deep speed", NULL, false,
                   PH_E_JSON_SYNTAX, NULL);
        free(doc);
        free(pre);
        free(deep);
    }
}

Test(codec, refuse_nul_bytes)
{
    static const char raw1[] = "{\"speed\":\0 20}";
    static const char raw2[] = "{\"sp\0eed\": 20}";
    /* A valid document followed by a NUL inside the buffer. */
    char *valid = dq(REQ(QC, COS, ""));
    size_t n = strlen(valid);

    refuse_raw(raw1, sizeof(raw1) - 1, "NUL between tokens", NULL, false,
               PH_E_JSON_SYNTAX, NULL);
    refuse_raw(raw2, sizeof(raw2) - 1, "NUL in a key", NULL, false,
               PH_E_JSON_SYNTAX, NULL);
    refuse_raw(valid, n + 1, "trailing NUL", NULL, false, PH_E_JSON_SYNTAX,
               NULL);
    free(valid);
    /* Escaped NULs: jansson refuses them in keys and (without
     * JSON_ALLOW_NUL) in strings. */
    refuse("{'a\\u0000b': 1}", NULL, false, PH_E_JSON_SYNTAX, NULL);
    refuse(REQ(QC, "{'shape': 'cosine\\u0000', 'depth': 1, 'width': 1}", ""),
           NULL, false, PH_E_JSON_SYNTAX, NULL);
}

Test(codec, refuse_invalid_utf8)
{
    static const char *const docs[] = {
        "{\"sp\xff"
        "eed\": 20}",
        "{\"a\": \"\xc0\xaf\"}",         /* overlong '/' */
        "{\"a\": \"\x80\"}",             /* lone continuation */
        "{\"a\": \"\xe2\x82\"}",         /* truncated sequence */
        "{\"a\": \"\xed\xa0\x80\"}",     /* UTF-8 encoded surrogate */
        "{\"a\": \"\xf4\x90\x80\x80\"}", /* past U+10FFFF */
        "{\"a\": \"\\ud800\"}",          /* lone surrogate escape */
        "{\"a\": \"\\udc00\\ud800\"}",   /* reversed pair */
    };

    for (size_t i = 0; i < sizeof(docs) / sizeof(docs[0]); i++)
        refuse_raw(docs[i], strlen(docs[i]), docs[i], NULL, false,
                   PH_E_JSON_SYNTAX, NULL);
}

Test(codec, refuse_grid_points)
{
    struct ph_limits lim = small_limits();
    static const struct refusal cases[] = {
        {CURVES("{'b_over_v': " GRID("0.01", "0.1", "2.5") "}"), PH_E_INVALID,
         "/curves/b_over_v/points"},
        {CURVES("{'b_over_v': " GRID("0.01", "0.1", "5.0") "}"), PH_E_INVALID,
         "/curves/b_over_v/points"},
        {CURVES("{'b_over_v': " GRID("0.01", "0.1", "'5'") "}"), PH_E_INVALID,
         "/curves/b_over_v/points"},
        {CURVES("{'speed': " GRID("1", "2", "1") "}"), PH_E_INVALID,
         "/curves/speed/points"},
        {CURVES("{'speed': " GRID("1", "2", "0") "}"), PH_E_INVALID,
         "/curves/speed/points"},
        {CURVES("{'speed': " GRID("1", "2", "-3") "}"), PH_E_INVALID,
         "/curves/speed/points"},
        {CURVES("{'speed': " GRID("1", "2", "11") "}"), PH_E_LIMIT,
         "/curves/speed/points"},
        {CURVES("{'b_over_v': " GRID("0.01", "0.1", "9223372036854775807") "}"),
         PH_E_LIMIT, "/curves/b_over_v/points"},
    };

    REFUSE_ALL(cases, &lim, false);
    /* The default limit is 100000 points. */
    refuse(CURVES("{'speed': " GRID("1", "2", "100001") "}"), NULL, false,
           PH_E_LIMIT, "/curves/speed/points");
}

Test(codec, refuse_grid_bounds)
{
    static const struct refusal cases[] = {
        {CURVES("{'b_over_v': " GRID("0", "0.1", "5") "}"), PH_E_INVALID,
         "/curves/b_over_v/min"},
        {CURVES("{'b_over_v': " GRID("-0.1", "0.1", "5") "}"), PH_E_INVALID,
         "/curves/b_over_v/min"},
        {CURVES("{'speed': " GRID("0", "10", "5") "}"), PH_E_INVALID,
         "/curves/speed/min"},
        {CURVES("{'speed': " GRID("10", "10", "5") "}"), PH_E_INVALID,
         "/curves/speed/max"},
        {CURVES("{'b_over_v': " GRID("0.1", "0.01", "5") "}"), PH_E_INVALID,
         "/curves/b_over_v/max"},
    };

    REFUSE_ALL(cases, NULL, false);
}

Test(codec, refuse_b_over_v_curves_for_several_irregularities)
{
    refuse(REQ(QC, "[" COS ", " COSX(", 'offset': 2") "]",
               ", 'curves': {'b_over_v': " GRID("0.01", "0.1", "3") "}"),
           NULL, false, PH_E_INVALID, "/curves/b_over_v");
    refuse(
        REQ(QC, "[" COS ", " COSX(", 'offset': 2") "]",
            ", 'curves': {" BV("0.01", "0.1", "3") ", " SP("1", "2", "3") "}"),
        NULL, false, PH_E_INVALID, "/curves/b_over_v");
}

Test(codec, refuse_vehicle_and_vehicle_id)
{
    static const struct refusal cases[] = {
        {REQ(QC, COS, ", 'vehicle_id': '" ID64 "'"), PH_E_INVALID,
         "/vehicle_id"},
        /* Upper case, too short, too long, not hex, not a string. */
        {"{'vehicle_id': '0123456789ABCDEF0123456789abcdef0123456789abcdef"
         "0123456789abcdef', 'irregularity': " COS ", 'speed': 20}",
         PH_E_INVALID, "/vehicle_id"},
        {"{'vehicle_id': '0123456789abcdef0123456789abcdef0123456789abcdef"
         "0123456789abcde', 'irregularity': " COS ", 'speed': 20}",
         PH_E_INVALID, "/vehicle_id"},
        {"{'vehicle_id': '" ID64 "0', 'irregularity': " COS ", 'speed': 20}",
         PH_E_INVALID, "/vehicle_id"},
        {"{'vehicle_id': 'g123456789abcdef0123456789abcdef0123456789abcdef"
         "0123456789abcdef', 'irregularity': " COS ", 'speed': 20}",
         PH_E_INVALID, "/vehicle_id"},
        {"{'vehicle_id': '', 'irregularity': " COS ", 'speed': 20}",
         PH_E_INVALID, "/vehicle_id"},
        {"{'vehicle_id': 12, 'irregularity': " COS ", 'speed': 20}",
         PH_E_INVALID, "/vehicle_id"},
        {"{'vehicle_id': null, 'irregularity': " COS ", 'speed': 20}",
         PH_E_INVALID, "/vehicle_id"},
    };

    REFUSE_ALL(cases, NULL, true);
}

Test(codec, refuse_dimension_mismatches)
{
    static const struct refusal cases[] = {
        /* free_stiffness must be n x n. */
        {REQ(MATS(QM, "[[8e6, -8e6], [-8e6, 8e6], [0, 0]]", QS, QKT, QL, ""),
             COS, ""),
         PH_E_DIMENSION, "/vehicle/free_stiffness"},
        {REQ(MATS(QM, "[[8e6, -8e6]]", QS, QKT, QL, ""), COS, ""),
         PH_E_DIMENSION, "/vehicle/free_stiffness"},
        {REQ(MATS(QM, "[[8e6, -8e6, 0], [-8e6, 8e6, 0]]", QS, QKT, QL, ""), COS,
             ""),
         PH_E_DIMENSION, "/vehicle/free_stiffness/0"},
        {REQ(MATS(QM, "[[8e6, -8e6], [-8e6]]", QS, QKT, QL, ""), COS, ""),
         PH_E_DIMENSION, "/vehicle/free_stiffness/1"},
        /* sensor must have n columns. */
        {REQ(MATS(QM, QK, "[[0, 1, 0]]", QKT, QL, ""), COS, ""), PH_E_DIMENSION,
         "/vehicle/sensor/0"},
        {REQ(MATS(QM, QK, "[[1]]", QKT, QL, ""), COS, ""), PH_E_DIMENSION,
         "/vehicle/sensor/0"},
        {REQ(MATS(QM, QK, "[[0, 1], [1]]", "[[1, 0], [0, 1]]", "[0, 0]", ""),
             COS, ""),
         PH_E_DIMENSION, "/vehicle/sensor/1"},
        /* contact_stiffness must be m x m. */
        {REQ(MATS(QM, QK, QS, "[[2.4e7, 0], [0, 2.4e7]]", QL, ""), COS, ""),
         PH_E_DIMENSION, "/vehicle/contact_stiffness"},
        {REQ(MATS(QM, QK, QS, "[[2.4e7, 0]]", QL, ""), COS, ""), PH_E_DIMENSION,
         "/vehicle/contact_stiffness/0"},
        /* contact_positions must have m entries. */
        {REQ(MATS(QM, QK, QS, QKT, "[0, 1]", ""), COS, ""), PH_E_DIMENSION,
         "/vehicle/contact_positions"},
        {REQ(MATS(QM, QK, QS, QKT, "[]", ""), COS, ""), PH_E_DIMENSION,
         "/vehicle/contact_positions"},
        /* gravity_dofs must have n flags. */
        {REQ(QMAT(", 'gravity_dofs': [1]"), COS, ""), PH_E_DIMENSION,
         "/vehicle/gravity_dofs"},
        {REQ(QMAT(", 'gravity_dofs': [1, 1, 1]"), COS, ""), PH_E_DIMENSION,
         "/vehicle/gravity_dofs"},
        /* mass must be square, and rectangular. */
        {REQ(MATS("[[1, 0, 0], [0, 1, 0]]", QK, QS, QKT, QL, ""), COS, ""),
         PH_E_DIMENSION, "/vehicle/mass"},
        {REQ(MATS("[[1, 0], [0, 1, 0]]", QK, QS, QKT, QL, ""), COS, ""),
         PH_E_DIMENSION, "/vehicle/mass/1"},
        /* A profile's elevations pair with its abscissae. */
        {REQ(QC, PROF("[0, 1, 2]", "[0, 1]", ""), ""), PH_E_DIMENSION,
         "/irregularity/elevation"},
    };

    REFUSE_ALL(cases, NULL, false);
}

Test(codec, refuse_gravity_flags_not_0_or_1)
{
    static const struct refusal cases[] = {
        {REQ(QMAT(", 'gravity_dofs': [1, 2]"), COS, ""), PH_E_INVALID,
         "/vehicle/gravity_dofs/1"},
        {REQ(QMAT(", 'gravity_dofs': [-1, 0]"), COS, ""), PH_E_INVALID,
         "/vehicle/gravity_dofs/0"},
        {REQ(QMAT(", 'gravity_dofs': [0.5, 1]"), COS, ""), PH_E_INVALID,
         "/vehicle/gravity_dofs/0"},
        {REQ(QMAT(", 'gravity_dofs': [1.0, 1]"), COS, ""), PH_E_INVALID,
         "/vehicle/gravity_dofs/0"},
        {REQ(QMAT(", 'gravity_dofs': [1, true]"), COS, ""), PH_E_INVALID,
         "/vehicle/gravity_dofs/1"},
        {REQ(QMAT(", 'gravity_dofs': ['1', 0]"), COS, ""), PH_E_INVALID,
         "/vehicle/gravity_dofs/0"},
    };

    REFUSE_ALL(cases, NULL, false);
}

Test(codec, refuse_over_the_limits)
{
    struct ph_limits lim = small_limits();
    struct ph_limits contacts = default_limits();
    static const struct refusal small[] = {
        /* Two axles are four DOFs, over max_dofs = 3. */
        {REQ(HALF, COS, ""), PH_E_LIMIT, "/vehicle/axles"},
        /* A 4 x 4 mass, and a first row of 4, over max_dofs = 3. */
        {REQ(MATS("[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",
                  QK, QS, QKT, QL, ""),
             COS, ""),
         PH_E_LIMIT, "/vehicle/mass"},
        {REQ(MATS("[[1, 0, 0, 0]]", QK, QS, QKT, QL, ""), COS, ""), PH_E_LIMIT,
         "/vehicle/mass"},
        /* Three sensor rows, over max_contacts = 2. */
        {REQ(MATS(QM, QK, "[[0, 1], [0, 1], [0, 1]]", QKT, QL, ""), COS, ""),
         PH_E_LIMIT, "/vehicle/sensor"},
        /* Five profile samples, over max_profile_points = 4. */
        {REQ(QC, PROF("[0, 1, 2, 3, 4]", "[0, 1, 1, 1, 0]", ""), ""),
         PH_E_LIMIT, "/irregularity/x"},
        {REQ(QC, "[" PROF("[0, 1, 2, 3, 4]", "[0, 1, 1, 1, 0]", "") "]", ""),
         PH_E_LIMIT, "/irregularity/0/x"},
        /* Three irregularities, over max_irregularities = 2. */
        {REQ(QC, "[" COS ", " COS ", " COS "]", ""), PH_E_LIMIT,
         "/irregularity"},
    };
    /* Three axles over max_contacts = 2, with room for the DOFs. */
    static const struct refusal many_axles[] = {
        {REQ(RIGIDX(AXLE("1") ", " AXLE("0") ", " AXLE("-1"), ""), COS, ""),
         PH_E_LIMIT, "/vehicle/axles"},
    };

    REFUSE_ALL(small, &lim, false);
    contacts.max_contacts = 2;
    REFUSE_ALL(many_axles, &contacts, false);
}

Test(codec, several_errors_are_collected)
{
    struct ph_request req;
    struct ph_problem pb;
    struct ph_limits lim = default_limits();

    cr_assert_eq(decode(REQV(QC, COS,
                             ", 'colour': 1, 'speed': 'fast', "
                             "'frequency_tolerance': 'x'"),
                        &lim, false, &req, &pb),
                 PH_E_INVALID);
    cr_assert_geq(pb.nerrors, 3);
    cr_assert_str_eq(pb.items[0].pointer, "/colour");
    cr_assert_str_eq(pb.items[1].pointer, "/speed");
    cr_assert_str_eq(pb.items[2].pointer, "/frequency_tolerance");
    cr_assert(all_zero(&req, sizeof(req)));

    /* Two missing members of one vehicle, in the contract's order. */
    cr_assert_eq(decode(REQ("{'model': 'quarter_car', "
                            "'unsprung_mass': 4000, "
                            "'suspension_stiffness': 8e6}",
                            COS, ""),
                        &lim, false, &req, &pb),
                 PH_E_INVALID);
    cr_assert_eq(pb.nerrors, 2);
    cr_assert_str_eq(pb.items[0].pointer, "/vehicle/sprung_mass");
    cr_assert_str_eq(pb.items[1].pointer, "/vehicle/tire_stiffness");

    /* Errors in two axles. */
    cr_assert_eq(
        decode(REQ(RIGIDX(AXLE("'a'") ", " AXLEX("-1", ", 'colour': 1"), ""),
                   COS, ""),
               &lim, false, &req, &pb),
        PH_E_INVALID);
    cr_assert_eq(pb.nerrors, 2);
    cr_assert_str_eq(pb.items[0].pointer, "/vehicle/axles/0/position");
    cr_assert_str_eq(pb.items[1].pointer, "/vehicle/axles/1/colour");

    /* Errors in the vehicle, the road and the curves together. */
    cr_assert_eq(
        decode(REQ(QCX(", 'x': 1"), COSX(", 'y': 1"), ", 'curves': {'z': 1}"),
               &lim, false, &req, &pb),
        PH_E_INVALID);
    cr_assert_eq(pb.nerrors, 3);
    cr_assert_str_eq(pb.items[0].pointer, "/vehicle/x");
    cr_assert_str_eq(pb.items[1].pointer, "/irregularity/y");
    cr_assert_str_eq(pb.items[2].pointer, "/curves/z");
    cr_assert(all_zero(&req, sizeof(req)));
}

Test(codec, errors_past_the_maximum_are_counted)
{
    /* 20 unknown members, then vehicle, irregularity and speed missing:
     * 23 items, 16 kept. */
    const char *doc =
        "{'u00': 0, 'u01': 0, 'u02': 0, 'u03': 0, 'u04': 0, 'u05': 0, "
        "'u06': 0, 'u07': 0, 'u08': 0, 'u09': 0, 'u10': 0, 'u11': 0, "
        "'u12': 0, 'u13': 0, 'u14': 0, 'u15': 0, 'u16': 0, 'u17': 0, "
        "'u18': 0, 'u19': 0}";
    struct ph_request req;
    struct ph_problem pb;
    struct ph_limits lim = default_limits();
    char *s;
    size_t len;
    json_t *j;

    cr_assert_eq(decode(doc, &lim, false, &req, &pb), PH_E_INVALID);
    cr_assert_eq(pb.nerrors, PH_PROBLEM_MAX_ERRORS);
    cr_assert_eq(pb.dropped, 23 - PH_PROBLEM_MAX_ERRORS);
    s = codec_encode_problem(&pb, &len);
    j = parse_output(s, len);
    cr_assert_eq(json_array_size(json_object_get(j, "errors")),
                 PH_PROBLEM_MAX_ERRORS);
    json_decref(j);
    free(s);
}

Test(codec, output_zeroed_when_failing_after_allocation)
{
    /* Each fails after the decoder has allocated something (a vehicle, a
     * road, profile arrays), which must be freed: valgrind checks. */
    static const struct refusal cases[] = {
        {REQV(QC, COS, ", 'speed': 'x'"), PH_E_INVALID, "/speed"},
        {REQV(HALF, PROF("[0, 1, 2]", "[0, 1, 0]", ""), ", 'speed': -1"),
         PH_E_INVALID, "/speed"},
        {REQ(QMAT(", 'gravity_dofs': [1, 1]"),
             "[" PROF("[0, 1, 2]", "[0, 1, 0]", "") ", " PROF("[0, 1, 2]",
                                                              "[0, 1]", "") "]",
             ""),
         PH_E_DIMENSION, "/irregularity/1/elevation"},
        {REQ(QMAT(", 'gravity_dofs': [1, 1]"), COS,
             ", 'curves': {'speed': {'min': 1, 'max': 0.5, 'points': 3}}"),
         PH_E_INVALID, "/curves/speed/max"},
        {REQ(QMAT(", 'gravity_dofs': [1, 7]"), COS, ""), PH_E_INVALID,
         "/vehicle/gravity_dofs/1"},
        {REQ(MATS(QM, QK, QS, QKT, "['x']", ""), COS, ""), PH_E_INVALID,
         "/vehicle/contact_positions/0"},
    };

    REFUSE_ALL(cases, NULL, false);
}

/*
 * A long key of two-byte characters after one ASCII byte: its pointer is cut
 * to PH_PROBLEM_POINTER_LEN inside a character, and the detail repeats the
 * pointer before the message.  The problem must still encode.
 */
Test(codec, long_multibyte_key_still_encodes)
{
    char doc[600];
    size_t o = 0, len = 0;
    struct ph_request req;
    struct ph_problem pb;
    struct ph_limits lim = default_limits();
    char *s;

    o += (size_t)snprintf(doc, sizeof(doc), "{\"a");
    for (size_t i = 0; i < 150; i++) {
        doc[o++] = '\xc3';
        doc[o++] = '\xa9'; /* U+00E9 */
    }
    memcpy(doc + o, "\": 1}", 6);
    o += 5;
    cr_assert_eq(decode_raw(doc, o, &lim, false, &req, &pb), PH_E_INVALID);
    cr_assert_geq(pb.nerrors, 1);
    cr_assert_eq(strncmp(pb.items[0].pointer, "/a\xc3\xa9", 4), 0);
    cr_assert(all_zero(&req, sizeof(req)));
    s = codec_encode_problem(&pb, &len);
    cr_assert_not_null(s, "problem not encoded; detail: %s", pb.detail);
    json_decref(parse_output(s, len));
    free(s);
}

/* ---- encoding: the problem document ------------------------------------ */

Test(codec, encode_problem_matches_the_struct)
{
    struct ph_problem pb;
    size_t len = 0;
    char *s;
    json_t *j, *errs;

    error_problem_init(&pb);
    error_fail(&pb, PH_E_DIMENSION, "/vehicle/sensor/0",
               "must have %d entries, has %d", 2, 3);
    error_fail(&pb, PH_E_INVALID, "/a~1b~0c", "unknown member");
    error_fail(&pb, PH_E_INVALID, "", "at the root");
    s = codec_encode_problem(&pb, &len);
    j = parse_output(s, len);
    cr_assert_eq(json_object_size(j), 5);
    cr_assert_str_eq(json_string_value(json_object_get(j, "type")),
                     "/problems/dimension-mismatch");
    cr_assert_str_eq(json_string_value(json_object_get(j, "title")),
                     "Dimensions disagree");
    cr_assert(json_is_integer(json_object_get(j, "status")));
    cr_assert_eq(json_integer_value(json_object_get(j, "status")), 422);
    cr_assert_str_eq(json_string_value(json_object_get(j, "detail")),
                     "/vehicle/sensor/0: must have 2 entries, has 3");
    errs = json_object_get(j, "errors");
    cr_assert(json_is_array(errs));
    cr_assert_eq(json_array_size(errs), 3);
    for (size_t i = 0; i < 3; i++) {
        json_t *it = json_array_get(errs, i);

        cr_assert_eq(json_object_size(it), 2);
        cr_assert_str_eq(json_string_value(json_object_get(it, "pointer")),
                         pb.items[i].pointer);
        cr_assert_str_eq(json_string_value(json_object_get(it, "message")),
                         pb.items[i].message);
    }
    cr_assert_str_eq(
        json_string_value(json_object_get(json_array_get(errs, 1), "pointer")),
        "/a~1b~0c");
    cr_assert_str_eq(
        json_string_value(json_object_get(json_array_get(errs, 2), "pointer")),
        "");
    json_decref(j);
    free(s);
    /* len may be NULL. */
    s = codec_encode_problem(&pb, NULL);
    cr_assert_not_null(s);
    free(s);
}

Test(codec, encode_problem_of_every_code)
{
    for (int c = PH_E_JSON_SYNTAX; c <= PH_E_INTERNAL; c++) {
        struct ph_problem pb;
        size_t len = 0;
        char *s, type[80];
        json_t *j;

        error_problem_init(&pb);
        error_fail(&pb, (ph_status)c, NULL, "code %d", c);
        s = codec_encode_problem(&pb, &len);
        j = parse_output(s, len);
        snprintf(type, sizeof(type), "/problems/%s", error_slug((ph_status)c));
        cr_assert_str_eq(json_string_value(json_object_get(j, "type")), type);
        cr_assert_str_eq(json_string_value(json_object_get(j, "title")),
                         error_title((ph_status)c));
        cr_assert_eq(json_integer_value(json_object_get(j, "status")),
                     error_http_status((ph_status)c));
        cr_assert_eq(json_array_size(json_object_get(j, "errors")), 0);
        json_decref(j);
        free(s);
    }
}

Test(codec, encode_problem_without_detail_or_code)
{
    struct ph_problem pb;
    size_t len = 0;
    char *s;
    json_t *j;

    /* No detail: the title stands in for it. */
    error_problem_init(&pb);
    pb.code = PH_E_LIMIT;
    s = codec_encode_problem(&pb, &len);
    j = parse_output(s, len);
    cr_assert_str_eq(json_string_value(json_object_get(j, "detail")),
                     "Request exceeds a limit");
    cr_assert_eq(json_array_size(json_object_get(j, "errors")), 0);
    json_decref(j);
    free(s);

    /* A problem without a failure is an internal error, never a 200. */
    error_problem_init(&pb);
    s = codec_encode_problem(&pb, &len);
    j = parse_output(s, len);
    cr_assert_str_eq(json_string_value(json_object_get(j, "type")),
                     "/problems/internal-error");
    cr_assert_eq(json_integer_value(json_object_get(j, "status")), 500);
    json_decref(j);
    free(s);
}

/* n copies of the UTF-8 character c after prefix, into a new string. */
static char *repeat(const char *prefix, const char *c, size_t n)
{
    size_t lp = strlen(prefix), lc = strlen(c);
    char *s = malloc(lp + n * lc + 1);

    cr_assert_not_null(s);
    memcpy(s, prefix, lp);
    for (size_t i = 0; i < n; i++)
        memcpy(s + lp + i * lc, c, lc);
    s[lp + n * lc] = '\0';
    return s;
}

/* The detail and the first item's message of a problem whose strings were
 * cut inside a character encode as the whole characters before the cut. */
static void check_cut(const char *prefix, const char *c, size_t n,
                      bool via_detail, size_t whole)
{
    char *text = repeat(prefix, c, n);
    char *want = repeat(prefix, c, whole);
    struct ph_problem pb;
    size_t len = 0;
    char *s;
    json_t *j;

    error_problem_init(&pb);
    if (via_detail) {
        pb.code = PH_E_INVALID;
        error_detail(&pb, "%s", text);
        /* The cut really is inside a character. */
        cr_assert_gt(strlen(pb.detail), strlen(want));
        cr_assert_lt(strlen(pb.detail), strlen(want) + strlen(c));
    } else {
        error_fail(&pb, PH_E_INVALID, NULL, "%s", text);
        cr_assert_gt(strlen(pb.detail), strlen(want));
    }
    s = codec_encode_problem(&pb, &len);
    j = parse_output(s, len);
    cr_assert_str_eq(json_string_value(json_object_get(j, "detail")), want);
    json_decref(j);
    free(s);
    free(text);
    free(want);
}

Test(codec, encode_problem_detail_cut_inside_a_character)
{
    /* PH_PROBLEM_DETAIL_LEN = 256 keeps 255 bytes:
     * 2-byte U+00E9: 127 whole (254 bytes) and one lead byte;
     * 3-byte U+20AC after "x": 84 whole (253 bytes) and two bytes;
     * 4-byte U+1F600: 63 whole (252 bytes) and three bytes. */
    check_cut("", "\xc3\xa9", 200, true, 127);
    check_cut("x", "\xe2\x82\xac", 100, true, 84);
    check_cut("", "\xf0\x9f\x98\x80", 100, true, 63);
    /* Through error_fail without a pointer, the message buffer (200, so
     * 199 bytes) cuts first: 99 whole U+00E9 and a lead byte. */
    check_cut("", "\xc3\xa9", 150, false, 99);
}

Test(codec, encode_problem_item_cut_inside_a_character)
{
    char *msg = repeat("", "\xe2\x82\xac", 100),
         *want = repeat("", "\xe2\x82\xac", 66);
    struct ph_problem pb;
    size_t len = 0;
    char *s;
    json_t *j, *it;

    /* 199 bytes of the message: 66 whole U+20AC (198) and one byte. */
    error_problem_init(&pb);
    error_fail(&pb, PH_E_INVALID, "/p", "%s", msg);
    s = codec_encode_problem(&pb, &len);
    j = parse_output(s, len);
    it = json_array_get(json_object_get(j, "errors"), 0);
    cr_assert_str_eq(json_string_value(json_object_get(it, "pointer")), "/p");
    cr_assert_str_eq(json_string_value(json_object_get(it, "message")), want);
    json_decref(j);
    free(s);
    free(msg);
    free(want);
}

/* ---- encoding: the compute and vehicle documents ------------------------ */

static void expect_real(json_t *v, double x, const char *what)
{
    cr_assert(json_is_real(v), "%s: not a real", what);
    cr_assert(json_real_value(v) == x, "%s: %.17g, want %.17g", what,
              json_real_value(v), x);
}

/* A JSON array of n reals equal to x[i * stride]. */
static void expect_reals(json_t *a, const double *x, size_t n, size_t stride,
                         const char *what)
{
    char w[128];

    cr_assert(json_is_array(a), "%s: not an array", what);
    cr_assert_eq(json_array_size(a), n, "%s: %zu entries, want %zu", what,
                 json_array_size(a), n);
    for (size_t i = 0; i < n; i++) {
        snprintf(w, sizeof(w), "%s[%zu]", what, i);
        expect_real(json_array_get(a, i), x[i * stride], w);
    }
}

/* [H][m][k] of x[(h * m + p) * k + i]. */
static void expect_hmk(json_t *a, const double *x, size_t H, size_t m, size_t k,
                       const char *what)
{
    char w[128];

    cr_assert(json_is_array(a), "%s: not an array", what);
    cr_assert_eq(json_array_size(a), H, "%s", what);
    for (size_t h = 0; h < H; h++) {
        json_t *ah = json_array_get(a, h);

        cr_assert_eq(json_array_size(ah), m, "%s[%zu]", what, h);
        for (size_t p = 0; p < m; p++) {
            snprintf(w, sizeof(w), "%s[%zu][%zu]", what, h, p);
            expect_reals(json_array_get(ah, p), x + (h * m + p) * k, k, 1, w);
        }
    }
}

static void expect_modal(json_t *o, const char *id, const struct ph_modal *md)
{
    json_t *modes = json_object_get(o, "modes");
    char w[64];

    cr_assert_str_eq(json_string_value(json_object_get(o, "vehicle_id")), id);
    cr_assert(json_is_integer(json_object_get(o, "dofs")));
    cr_assert_eq(json_integer_value(json_object_get(o, "dofs")),
                 (json_int_t)md->n);
    cr_assert_eq(json_integer_value(json_object_get(o, "contacts")),
                 (json_int_t)md->m);
    expect_reals(json_object_get(o, "contact_positions"), md->l, md->m, 1,
                 "contact_positions");
    cr_assert(json_is_array(modes));
    cr_assert_eq(json_array_size(modes), md->n);
    for (size_t j = 0; j < md->n; j++) {
        json_t *mo = json_array_get(modes, j);

        snprintf(w, sizeof(w), "modes[%zu].frequency_hz", j);
        expect_real(json_object_get(mo, "frequency_hz"), md->frequency_hz[j],
                    w);
        snprintf(w, sizeof(w), "modes[%zu].modal_mass", j);
        expect_real(json_object_get(mo, "modal_mass"), md->modal_mass[j], w);
        snprintf(w, sizeof(w), "modes[%zu].modal_stiffness", j);
        expect_real(json_object_get(mo, "modal_stiffness"),
                    md->modal_stiffness[j], w);
        snprintf(w, sizeof(w), "modes[%zu].scaling", j);
        expect_reals(json_object_get(mo, "scaling"), md->scaling + j * md->m,
                     md->m, 1, w);
        snprintf(w, sizeof(w), "modes[%zu].shape", j);
        expect_reals(json_object_get(mo, "shape"), md->shape + j * md->n, md->n,
                     1, w);
    }
    expect_real(json_object_get(o, "lemma_residual"), md->lemma_residual,
                "lemma_residual");
    cr_assert(json_is_boolean(json_object_get(o, "statically_determinate")));
    cr_assert_eq(json_is_true(json_object_get(o, "statically_determinate")),
                 md->statically_determinate);
    if (md->static_forces != NULL)
        expect_reals(json_object_get(o, "static_contact_forces"),
                     md->static_forces, md->m, 1, "static_contact_forces");
    else
        cr_assert_null(json_object_get(o, "static_contact_forces"));
}

static void expect_result(json_t *o, const struct ph_result *r)
{
    json_t *harm = json_object_get(o, "harmonics");
    json_t *warn = json_object_get(o, "warnings");
    json_t *cv = json_object_get(o, "curves");
    const struct ph_curves *c = &r->curves;
    char w[64];

    expect_real(json_object_get(o, "speed"), r->speed, "speed");
    expect_real(json_object_get(o, "reference_time"), r->reference_time,
                "reference_time");
    cr_assert(json_is_array(harm));
    cr_assert_eq(json_array_size(harm), r->nharm);
    for (size_t h = 0; h < r->nharm; h++) {
        const struct ph_harmonic *hh = &r->harmonics[h];
        json_t *ho = json_array_get(harm, h), *modes;

        snprintf(w, sizeof(w), "harmonics[%zu].frequency_hz", h);
        expect_real(json_object_get(ho, "frequency_hz"), hh->frequency_hz, w);
        modes = json_object_get(ho, "modes");
        cr_assert_eq(json_array_size(modes), hh->nmodes);
        for (size_t j = 0; j < hh->nmodes; j++)
            cr_assert_eq(json_integer_value(json_array_get(modes, j)),
                         (json_int_t)(hh->first + j));
        snprintf(w, sizeof(w), "harmonics[%zu].gamma", h);
        expect_real(json_object_get(ho, "gamma"), hh->gamma, w);
        snprintf(w, sizeof(w), "harmonics[%zu].phi", h);
        if (hh->has_phi)
            expect_real(json_object_get(ho, "phi"), hh->phi, w);
        else
            cr_assert(json_is_null(json_object_get(ho, "phi")), "%s", w);
        snprintf(w, sizeof(w), "harmonics[%zu].alpha", h);
        if (hh->alpha != NULL)
            expect_reals(json_object_get(ho, "alpha"), hh->alpha, r->m, 1, w);
        else
            cr_assert(json_is_null(json_object_get(ho, "alpha")), "%s", w);
        snprintf(w, sizeof(w), "harmonics[%zu].coefficients", h);
        expect_reals(json_object_get(ho, "coefficients"), hh->coefficients,
                     r->m, 1, w);
        snprintf(w, sizeof(w), "harmonics[%zu].phase", h);
        expect_reals(json_object_get(ho, "phase"), hh->phase, r->m, 1, w);
        snprintf(w, sizeof(w), "harmonics[%zu].envelope", h);
        expect_reals(json_object_get(ho, "envelope"), hh->envelope, r->m, 1, w);
    }
    expect_reals(json_object_get(o, "peak_bound"), r->peak_bound, r->m, 1,
                 "peak_bound");
    expect_reals(json_object_get(o, "rms"), r->rms, r->m, 1, "rms");
    cr_assert(json_is_array(warn));
    cr_assert_eq(json_array_size(warn), r->warnings.count);
    for (size_t k = 0; k < r->warnings.count; k++) {
        json_t *wk = json_array_get(warn, k);

        cr_assert(json_is_object(wk));
        cr_assert_str_eq(json_string_value(json_object_get(wk, "message")),
                         r->warnings.items[k].message);
        cr_assert_not_null(json_string_value(json_object_get(wk, "code")));
    }
    if (!r->has_b_over_v && !r->has_speed) {
        cr_assert_null(cv);
        return;
    }
    cr_assert(json_is_object(cv));
    if (r->has_b_over_v) {
        json_t *phi = json_object_get(cv, "phi");

        expect_reals(json_object_get(cv, "b_over_v"), c->b_over_v, c->nbv, 1,
                     "curves.b_over_v");
        cr_assert_eq(json_array_size(phi), r->nharm);
        for (size_t h = 0; h < r->nharm; h++) {
            snprintf(w, sizeof(w), "curves.phi[%zu]", h);
            expect_reals(json_array_get(phi, h), c->phi + h * c->nbv, c->nbv, 1,
                         w);
        }
        expect_hmk(json_object_get(cv, "coefficients_vs_b_over_v"), c->coef_bv,
                   r->nharm, r->m, c->nbv, "coefficients_vs_b_over_v");
    } else {
        cr_assert_null(json_object_get(cv, "b_over_v"));
    }
    if (r->has_speed) {
        expect_reals(json_object_get(cv, "speed"), c->speed, c->nspeed, 1,
                     "curves.speed");
        if (c->alpha != NULL)
            expect_hmk(json_object_get(cv, "alpha"), c->alpha, r->nharm, r->m,
                       c->nspeed, "curves.alpha");
        else
            cr_assert(json_is_null(json_object_get(cv, "alpha")));
        expect_hmk(json_object_get(cv, "coefficients_vs_speed"), c->coef_speed,
                   r->nharm, r->m, c->nspeed, "coefficients_vs_speed");
    } else {
        cr_assert_null(json_object_get(cv, "speed"));
    }
}

/* A decoded, decomposed and computed request. */
struct computed {
    struct ph_request req;
    char id[PH_VEHICLE_ID_LEN + 1];
    struct ph_modal md;
    struct ph_result res;
};

static void compute(const char *doc, struct computed *c)
{
    struct ph_limits lim = default_limits();
    struct ph_problem pb;

    accept_doc(doc, &lim, false, &c->req);
    error_problem_init(&pb);
    cr_assert_eq(pipeline_decompose(&c->req.vehicle, c->id, &c->md, &pb), PH_OK,
                 "%s", pb.detail);
    cr_assert_eq(engine_compute(&c->md, &c->req, &lim, &c->res, &pb), PH_OK,
                 "%s", pb.detail);
}

static void computed_free(struct computed *c)
{
    coefficients_free(&c->res);
    modal_free(&c->md);
    engine_request_free(&c->req);
}

/* Encodes c, parses the document back and compares every number. */
static void roundtrip(const struct computed *c, const char *cache)
{
    size_t len = 0;
    char *s = codec_encode_response(c->id, &c->md, NULL, 0, &c->res, false,
                                    cache, &len);
    json_t *j = parse_output(s, len);

    expect_modal(j, c->id, &c->md);
    expect_result(j, &c->res);
    if (cache != NULL)
        cr_assert_str_eq(json_string_value(json_object_get(j, "cache")), cache);
    else
        cr_assert_null(json_object_get(j, "cache"));
    json_decref(j);
    free(s);
}

#define QC_CURVES                                                              \
    REQ(QC, COS,                                                               \
        ", 'curves': {" BV("0.01", "0.2", "7") ", " SP("5", "40", "6") "}")

Test(codec, encode_response_quarter_car_round_trips)
{
    struct computed c;

    compute(QC_CURVES, &c);
    cr_assert_eq(c.md.n, 2);
    cr_assert_eq(c.res.nharm, 2);
    cr_assert(c.res.has_b_over_v && c.res.has_speed);
    roundtrip(&c, "miss");
    roundtrip(&c, NULL);
    computed_free(&c);
}

Test(codec, encode_response_without_curves_and_with_warnings)
{
    struct computed c;

    /* A deep pothole: the peak bound passes the static load, so the
     * response carries warnings. */
    compute(REQ(QC, "{'shape': 'cosine', 'depth': 0.5, 'width': 0.5}", ""), &c);
    cr_assert_not(c.res.has_b_over_v || c.res.has_speed);
    cr_assert_gt(c.res.warnings.count, 0);
    roundtrip(&c, "hit");
    computed_free(&c);
}

Test(codec, encode_response_half_car_round_trips)
{
    struct computed c;

    /* Two contacts, so the [harmonic][contact][point] order shows. */
    compute(REQ(HALF, PROF("[0, 0.2, 0.6, 1]", "[0, -0.01, -0.02, 0]", ""),
                ", 'curves': {" BV("0.01", "0.1", "4") ", " SP("10", "30",
                                                               "3") "}"),
            &c);
    cr_assert_eq(c.md.m, 2);
    roundtrip(&c, "miss");
    computed_free(&c);
}

Test(codec, encode_response_several_irregularities_round_trips)
{
    struct computed c;

    /* Several irregularities: no phi, no alpha (JSON null). */
    compute(REQ(HALF, "[" COS ", " COSX(", 'offset': 4") "]",
                ", 'curves': {'speed': " GRID("10", "30", "3") "}"),
            &c);
    cr_assert_not(c.res.harmonics[0].has_phi);
    cr_assert_null(c.res.harmonics[0].alpha);
    roundtrip(&c, NULL);
    computed_free(&c);
}

Test(codec, encode_vehicle_round_trips)
{
    struct computed c;
    size_t len = 0;
    char *s;
    json_t *j;

    compute(REQ(HALF, COS, ""), &c);
    s = codec_encode_vehicle(c.id, &c.md, NULL, 0, &len);
    j = parse_output(s, len);
    expect_modal(j, c.id, &c.md);
    cr_assert_null(json_object_get(j, "speed"));
    cr_assert_null(json_object_get(j, "harmonics"));
    json_decref(j);
    free(s);
    computed_free(&c);

    /* Unknown gravity DOFs: no static forces in the document. */
    compute(REQ(QMAT(""), COS, ""), &c);
    cr_assert_null(c.md.static_forces);
    s = codec_encode_vehicle(c.id, &c.md, NULL, 0, &len);
    j = parse_output(s, len);
    expect_modal(j, c.id, &c.md);
    json_decref(j);
    free(s);
    computed_free(&c);
}

static double *copy_of(const double *x, size_t n)
{
    double *y = malloc(n * sizeof(double));

    cr_assert_not_null(y);
    memcpy(y, x, n * sizeof(double));
    return y;
}

static void expect_refused(const struct computed *c, const struct ph_modal *md,
                           const struct ph_result *r, const char *what)
{
    size_t len = 12345;
    char *s = codec_encode_response(c->id, md, NULL, 0, r, false, "miss", &len);

    cr_assert_null(s, "%s: encoded anyway: %s", what, s);
}

Test(codec, encode_response_refuses_non_finite_numbers)
{
    struct computed c;
    struct ph_result r;
    struct ph_harmonic *h;
    double *x;
    size_t H, m, last;

    compute(QC_CURVES, &c);
    H = c.res.nharm;
    m = c.res.m;

    r = c.res;
    r.speed = NAN;
    expect_refused(&c, &c.md, &r, "speed");

    r = c.res;
    r.reference_time = INFINITY;
    expect_refused(&c, &c.md, &r, "reference_time");

    r = c.res;
    x = copy_of(c.res.rms, m);
    x[m - 1] = NAN;
    r.rms = x;
    expect_refused(&c, &c.md, &r, "rms");
    free(x);

    /* The last coefficient of the last harmonic. */
    r = c.res;
    h = malloc(H * sizeof(*h));
    cr_assert_not_null(h);
    memcpy(h, c.res.harmonics, H * sizeof(*h));
    x = copy_of(h[H - 1].coefficients, m);
    x[m - 1] = NAN;
    h[H - 1].coefficients = x;
    r.harmonics = h;
    expect_refused(&c, &c.md, &r, "coefficients");
    free(x);
    h[H - 1] = c.res.harmonics[H - 1];
    h[0].phi = -INFINITY;
    expect_refused(&c, &c.md, &r, "phi");
    free(h);

    /* The last value of the last curve. */
    r = c.res;
    last = H * m * c.res.curves.nspeed;
    x = copy_of(c.res.curves.coef_speed, last);
    x[last - 1] = NAN;
    r.curves.coef_speed = x;
    expect_refused(&c, &c.md, &r, "coefficients_vs_speed");
    free(x);

    r = c.res;
    x = copy_of(c.res.curves.phi, H * c.res.curves.nbv);
    x[0] = NAN;
    r.curves.phi = x;
    expect_refused(&c, &c.md, &r, "curves.phi");
    free(x);

    /* The original still encodes. */
    roundtrip(&c, "miss");
    computed_free(&c);
}

Test(codec, encode_refuses_non_finite_modal_numbers)
{
    struct computed c;
    struct ph_modal md;
    double *x;
    size_t len = 0;

    compute(QC_CURVES, &c);

    md = c.md;
    md.lemma_residual = NAN;
    expect_refused(&c, &md, &c.res, "lemma_residual");
    cr_assert_null(codec_encode_vehicle(c.id, &md, NULL, 0, &len));

    md = c.md;
    x = copy_of(c.md.shape, c.md.n * c.md.n);
    x[c.md.n * c.md.n - 1] = NAN;
    md.shape = x;
    expect_refused(&c, &md, &c.res, "shape");
    cr_assert_null(codec_encode_vehicle(c.id, &md, NULL, 0, &len));
    free(x);

    md = c.md;
    x = copy_of(c.md.static_forces, c.md.m);
    x[0] = INFINITY;
    md.static_forces = x;
    expect_refused(&c, &md, &c.res, "static_contact_forces");
    cr_assert_null(codec_encode_vehicle(c.id, &md, NULL, 0, &len));
    free(x);

    computed_free(&c);
}

/* Long ASCII keys: the pointer is cut to its buffer, stays a prefix of the
 * escaped key and never ends inside an escape ("~" without its digit). */
Test(codec, long_keys_are_cut_to_the_pointer_buffer)
{
    static const char chars[] = {'a', '~', '/'};

    for (size_t c = 0; c < sizeof(chars); c++) {
        char doc[600], full[700];
        size_t o = 0, f = 0, len = 0;
        struct ph_request req;
        struct ph_problem pb;
        struct ph_limits lim = default_limits();
        const char *p;
        char *s;

        doc[o++] = '{';
        doc[o++] = '"';
        full[f++] = '/';
        for (size_t i = 0; i < 300; i++) {
            doc[o++] = chars[c];
            if (chars[c] == 'a') {
                full[f++] = 'a';
            } else {
                full[f++] = '~';
                full[f++] = chars[c] == '~' ? '0' : '1';
            }
        }
        full[f] = '\0';
        memcpy(doc + o, "\": 1}", 5);
        o += 5;
        cr_assert_eq(decode_raw(doc, o, &lim, false, &req, &pb), PH_E_INVALID);
        p = pb.items[0].pointer;
        cr_assert_lt(strlen(p), PH_PROBLEM_POINTER_LEN);
        cr_assert_gt(strlen(p), PH_PROBLEM_POINTER_LEN / 2);
        cr_assert_eq(strncmp(p, full, strlen(p)), 0, "%s is not a prefix", p);
        cr_assert_neq(p[strlen(p) - 1], '~', "%s ends inside an escape", p);
        cr_assert(all_zero(&req, sizeof(req)));
        s = codec_encode_problem(&pb, &len);
        json_decref(parse_output(s, len));
        free(s);
    }
}

/* A matrices model's entries have a range, refused at the entry itself. */
Test(codec, matrix_entries_beyond_the_range_name_the_entry)
{
    refuse(REQ(MATS("[[36000, 1e31], [1e31, 4000]]", QK, QS, QKT, QL, ""), COS,
               ""),
           NULL, false, PH_E_INVALID, "/vehicle/mass/0/1");
    refuse(
        REQ(MATS(QM, "[[8e6, -8e6], [-8e6, -2e30]]", QS, QKT, QL, ""), COS, ""),
        NULL, false, PH_E_INVALID, "/vehicle/free_stiffness/1/1");
    refuse(REQ(MATS(QM, QK, QS, "[[1e300]]", QL, ""), COS, ""), NULL, false,
           PH_E_INVALID, "/vehicle/contact_stiffness/0/0");
}

/* ---- encoding: the direct writer against the jansson encoder ------------ */

/*
 * The compute and vehicle encoders (src/json/encode.c) before they wrote the
 * document directly: a jansson tree of the same structs, kept here as the
 * reference the direct writer must match (members, order, types, values).
 */
struct ref_enc {
    bool ok;
};

static json_t *ref_num(struct ref_enc *e, double x)
{
    json_t *v = json_real(x);

    if (v == NULL)
        e->ok = false;
    return v;
}

static json_t *ref_text(const char *s)
{
    size_t n = strlen(s), i = n, need;
    unsigned char lead;

    while (i > 0 && ((unsigned char)s[i - 1] & 0xC0) == 0x80 && n - i < 4)
        i--;
    if (i > 0) {
        lead = (unsigned char)s[i - 1];
        need = lead < 0x80 ? 1 : lead >= 0xF0 ? 4 : lead >= 0xE0 ? 3 : 2;
        if (lead >= 0x80 && n - (i - 1) < need)
            n = i - 1;
    }
    return json_stringn(s, n);
}

static void ref_set(struct ref_enc *e, json_t *obj, const char *key, json_t *v)
{
    if (v == NULL || json_object_set_new(obj, key, v) != 0)
        e->ok = false;
}

static void ref_push(struct ref_enc *e, json_t *arr, json_t *v)
{
    if (v == NULL || json_array_append_new(arr, v) != 0)
        e->ok = false;
}

static json_t *ref_reals(struct ref_enc *e, const double *x, size_t n)
{
    json_t *a = json_array();

    for (size_t i = 0; i < n && e->ok; i++)
        ref_push(e, a, ref_num(e, x[i]));
    return a;
}

static json_t *ref_rows(struct ref_enc *e, const double *x, size_t rows,
                        size_t cols)
{
    json_t *a = json_array();

    for (size_t i = 0; i < rows && e->ok; i++)
        ref_push(e, a, ref_reals(e, x + i * cols, cols));
    return a;
}

static json_t *ref_phc(struct ref_enc *e, const double *x, size_t H, size_t m,
                       size_t k)
{
    json_t *a = json_array();

    for (size_t h = 0; h < H && e->ok; h++)
        ref_push(e, a, ref_rows(e, x + h * m * k, m, k));
    return a;
}

static void ref_modal(struct ref_enc *e, json_t *o, const char *id,
                      const struct ph_modal *md)
{
    json_t *modes = json_array();

    ref_set(e, o, "vehicle_id", json_string(id));
    ref_set(e, o, "dofs", json_integer((json_int_t)md->n));
    ref_set(e, o, "contacts", json_integer((json_int_t)md->m));
    ref_set(e, o, "contact_positions", ref_reals(e, md->l, md->m));
    for (size_t j = 0; j < md->n && e->ok; j++) {
        json_t *mo = json_object();

        ref_set(e, mo, "frequency_hz", ref_num(e, md->frequency_hz[j]));
        ref_set(e, mo, "modal_mass", ref_num(e, md->modal_mass[j]));
        ref_set(e, mo, "modal_stiffness", ref_num(e, md->modal_stiffness[j]));
        ref_set(e, mo, "scaling", ref_reals(e, md->scaling + j * md->m, md->m));
        ref_set(e, mo, "shape", ref_reals(e, md->shape + j * md->n, md->n));
        ref_push(e, modes, mo);
    }
    ref_set(e, o, "modes", modes);
    ref_set(e, o, "lemma_residual", ref_num(e, md->lemma_residual));
    ref_set(e, o, "statically_determinate",
            json_boolean(md->statically_determinate));
    if (md->static_forces != NULL)
        ref_set(e, o, "static_contact_forces",
                ref_reals(e, md->static_forces, md->m));
}

static json_t *ref_harmonic(struct ref_enc *e, const struct ph_harmonic *h,
                            size_t m)
{
    json_t *o = json_object(), *idx = json_array();

    ref_set(e, o, "frequency_hz", ref_num(e, h->frequency_hz));
    for (size_t j = 0; j < h->nmodes; j++)
        ref_push(e, idx, json_integer((json_int_t)(h->first + j)));
    ref_set(e, o, "modes", idx);
    ref_set(e, o, "gamma", ref_num(e, h->gamma));
    ref_set(e, o, "phi", h->has_phi ? ref_num(e, h->phi) : json_null());
    ref_set(e, o, "alpha", h->alpha ? ref_reals(e, h->alpha, m) : json_null());
    ref_set(e, o, "coefficients", ref_reals(e, h->coefficients, m));
    ref_set(e, o, "phase", ref_reals(e, h->phase, m));
    ref_set(e, o, "envelope", ref_reals(e, h->envelope, m));
    return o;
}

static json_t *ref_curves(struct ref_enc *e, const struct ph_result *r)
{
    const struct ph_curves *c = &r->curves;
    json_t *o = json_object();

    if (r->has_b_over_v) {
        ref_set(e, o, "b_over_v", ref_reals(e, c->b_over_v, c->nbv));
        ref_set(e, o, "phi", ref_rows(e, c->phi, r->nharm, c->nbv));
        ref_set(e, o, "coefficients_vs_b_over_v",
                ref_phc(e, c->coef_bv, r->nharm, r->m, c->nbv));
    }
    if (r->has_speed) {
        ref_set(e, o, "speed", ref_reals(e, c->speed, c->nspeed));
        ref_set(e, o, "alpha",
                c->alpha ? ref_phc(e, c->alpha, r->nharm, r->m, c->nspeed)
                         : json_null());
        ref_set(e, o, "coefficients_vs_speed",
                ref_phc(e, c->coef_speed, r->nharm, r->m, c->nspeed));
    }
    return o;
}

/* The contract's names of the codes, in the order of PH_WARNING_MAP. */
static const char *const REF_CODES[] = {"lift-off-after-passage",
                                        "lift-off-during-passage",
                                        "lift-off",
                                        "barely-touches",
                                        "frequency-low",
                                        "frequency-high",
                                        "depth",
                                        "speed",
                                        "axle-distance"};

static json_t *ref_warning(struct ref_enc *e, const struct ph_warning *x,
                           bool road_is_array)
{
    json_t *o = json_object();

    ref_set(e, o, "code", json_string(REF_CODES[x->code]));
    ref_set(e, o, "message", ref_text(x->message));
    if (x->has_contact)
        ref_set(e, o, "contact", json_integer((json_int_t)x->contact));
    if (x->field != PH_FIELD_NONE) {
        char ptr[PH_PROBLEM_POINTER_LEN];

        pointer_field(x->field, x->index, road_is_array, ptr, sizeof(ptr));
        ref_set(e, o, "pointer", json_string(ptr));
    }
    if (x->has_time)
        ref_set(e, o, "time", ref_num(e, x->time));
    ref_set(e, o, "value", ref_num(e, x->value));
    return o;
}

/* The reduction's members from the engine's struct, in the contract's
 * order (its numbers are checked in test_reduction.c). */
static json_t *ref_reduction(struct ref_enc *e, const struct ph_reduction *r)
{
    const struct ph_equivalents *q = &r->equivalents;
    json_t *o = json_object(), *modes = json_array(), *groups = json_array();
    json_t *eq = json_array();

    ref_set(e, o, "bridge_frequency_hz",
            ref_num(e, r->query.bridge_frequency_hz));
    ref_set(e, o, "band", ref_num(e, r->query.band));
    ref_set(e, o, "threshold", ref_num(e, r->query.threshold));
    for (size_t k = 0; k < r->kept; k++) {
        const struct ph_kept_group *g = &r->groups_kept[k];
        json_t *go = json_object(), *gm = json_array();

        for (size_t j = 0; j < g->nmodes; j++) {
            ref_push(e, modes, json_integer((json_int_t)(g->mode + j)));
            ref_push(e, gm, json_integer((json_int_t)(g->mode + j)));
        }
        ref_set(e, go, "modes", gm);
        ref_set(e, go, "frequency_hz", ref_num(e, g->frequency_hz));
        ref_set(e, go, "share", ref_num(e, g->share));
        ref_set(e, go, "in_band", json_boolean(g->band));
        ref_push(e, groups, go);
        for (size_t p = 0; p < r->m; p++) {
            json_t *x = json_object(), *xm = json_array();
            size_t i = g->equivalent;

            for (size_t j = 0; j < q->nmodes[i]; j++)
                ref_push(e, xm, json_integer((json_int_t)(q->first[i] + j)));
            ref_set(e, x, "mode", json_integer((json_int_t)g->mode));
            ref_set(e, x, "modes", xm);
            ref_set(e, x, "contact", json_integer((json_int_t)p));
            ref_set(e, x, "frequency_hz", ref_num(e, q->frequency_hz[i]));
            ref_set(e, x, "mass", ref_num(e, q->mass[i * r->m + p]));
            ref_set(e, x, "stiffness", ref_num(e, q->stiffness[i * r->m + p]));
            ref_push(e, eq, x);
        }
    }
    ref_set(e, o, "modes", modes);
    ref_set(e, o, "groups", groups);
    ref_set(e, o, "equivalent", eq);
    ref_set(e, o, "peak_share", ref_reals(e, r->peak_share, r->m));
    ref_set(e, o, "mean_square_share",
            ref_reals(e, r->mean_square_share, r->m));
    return o;
}

static json_t *ref_response(const char *id, const struct ph_modal *md,
                            const struct ph_result *res, const char *cache)
{
    struct ref_enc e = {true};
    json_t *o = json_object(), *harm = json_array(), *warn = json_array();

    ref_modal(&e, o, id, md);
    ref_set(&e, o, "speed", ref_num(&e, res->speed));
    ref_set(&e, o, "reference_time", ref_num(&e, res->reference_time));
    for (size_t h = 0; h < res->nharm && e.ok; h++)
        ref_push(&e, harm, ref_harmonic(&e, &res->harmonics[h], res->m));
    ref_set(&e, o, "harmonics", harm);
    ref_set(&e, o, "peak_bound", ref_reals(&e, res->peak_bound, res->m));
    ref_set(&e, o, "rms", ref_reals(&e, res->rms, res->m));
    if (res->has_reduction)
        ref_set(&e, o, "reduction", ref_reduction(&e, &res->reduction));
    for (size_t w = 0; w < res->warnings.count; w++)
        ref_push(&e, warn, ref_warning(&e, &res->warnings.items[w], false));
    ref_set(&e, o, "warnings", warn);
    if (res->has_b_over_v || res->has_speed)
        ref_set(&e, o, "curves", ref_curves(&e, res));
    if (cache != NULL)
        ref_set(&e, o, "cache", json_string(cache));
    cr_assert(e.ok, "the reference encoder failed");
    return o;
}

/* The equivalent oscillators, written out here: the modes in runs of
 * frequencies within 1e-9 of the run's first, each run's mean frequency
 * and its sums of m~_j a_jp^2 and k~_j a_jp^2 per contact. */
static json_t *ref_equivalents(struct ref_enc *e, const struct ph_modal *md)
{
    json_t *arr = json_array();
    size_t m = md->m;

    for (size_t j0 = 0, j1; j0 < md->n && e->ok; j0 = j1) {
        json_t *o = json_object(), *modes = json_array();
        double *mass = calloc(m, sizeof(double));
        double *k = calloc(m, sizeof(double)), f = 0.0;

        cr_assert(mass && k);
        for (j1 = j0;
             j1 < md->n && md->frequency_hz[j1] - md->frequency_hz[j0] <=
                               1e-9 * md->frequency_hz[j0];
             j1++) {
            ref_push(e, modes, json_integer((json_int_t)j1));
            f += md->frequency_hz[j1];
            for (size_t p = 0; p < m; p++) {
                double a = md->scaling[j1 * m + p];

                mass[p] += md->modal_mass[j1] * a * a;
                k[p] += md->modal_stiffness[j1] * a * a;
            }
        }
        ref_set(e, o, "modes", modes);
        ref_set(e, o, "frequency_hz", ref_num(e, f / (double)(j1 - j0)));
        ref_set(e, o, "mass", ref_reals(e, mass, m));
        ref_set(e, o, "stiffness", ref_reals(e, k, m));
        ref_push(e, arr, o);
        free(mass);
        free(k);
    }
    return arr;
}

static json_t *ref_vehicle(const char *id, const struct ph_modal *md)
{
    struct ref_enc e = {true};
    json_t *o = json_object();

    ref_modal(&e, o, id, md);
    ref_set(&e, o, "equivalent_oscillators", ref_equivalents(&e, md));
    cr_assert(e.ok, "the reference encoder failed");
    return o;
}

/*
 * The document s must equal the reference tree ref (stolen): json_equal,
 * and the same text once both are dumped by jansson, which keeps member
 * order, so the order is the reference's too.
 */
static void expect_same_document(const char *s, size_t len, json_t *ref)
{
    json_t *j = parse_output(s, len);
    char *a, *b;

    cr_assert(json_equal(j, ref), "the document differs from the reference");
    a = json_dumps(j, JSON_COMPACT | JSON_REAL_PRECISION(17));
    b = json_dumps(ref, JSON_COMPACT | JSON_REAL_PRECISION(17));
    cr_assert_not_null(a);
    cr_assert_not_null(b);
    cr_assert_str_eq(a, b);
    free(a);
    free(b);
    json_decref(j);
    json_decref(ref);
}

static void expect_response_as_reference(const struct computed *c,
                                         const struct ph_result *r,
                                         const char *cache)
{
    size_t len = 0, tl = 0, len2 = 0;
    char *s =
        codec_encode_response(c->id, &c->md, NULL, 0, r, false, cache, &len);
    char *text = codec_encode_modal(c->id, &c->md, &tl);
    char *s2;

    /* From the cached text of the modal members: the very same bytes. */
    cr_assert_not_null(text);
    cr_assert_eq(strlen(text), tl);
    s2 = codec_encode_response(c->id, &c->md, text, tl, r, false, cache, &len2);
    cr_assert_not_null(s2);
    cr_expect_eq(len2, len);
    cr_expect_str_eq(s2, s);
    free(s2);
    free(text);
    expect_same_document(s, len, ref_response(c->id, &c->md, r, cache));
    free(s);
}

static void expect_vehicle_as_reference(const struct computed *c)
{
    size_t len = 0, tl = 0, len2 = 0;
    char *s = codec_encode_vehicle(c->id, &c->md, NULL, 0, &len);
    char *text = codec_encode_modal(c->id, &c->md, &tl);
    char *s2 = codec_encode_vehicle(c->id, &c->md, text, tl, &len2);

    cr_assert_not_null(s2);
    cr_expect_eq(len2, len);
    cr_expect_str_eq(s2, s);
    free(s2);
    free(text);
    expect_same_document(s, len, ref_vehicle(c->id, &c->md));
    free(s);
}

Test(codec, encode_half_car_example_as_the_jansson_encoder)
{
    struct ph_limits lim = default_limits();
    struct ph_problem pb;
    struct computed c;
    size_t n = 0;
    char *doc = fx_read("examples/half-car.json", &n);

    cr_assert_eq(decode_raw(doc, n, &lim, false, &c.req, &pb), PH_OK, "%s",
                 pb.detail);
    free(doc);
    cr_assert_eq(pipeline_decompose(&c.req.vehicle, c.id, &c.md, &pb), PH_OK,
                 "%s", pb.detail);
    cr_assert_eq(engine_compute(&c.md, &c.req, &lim, &c.res, &pb), PH_OK, "%s",
                 pb.detail);
    cr_assert(c.res.has_b_over_v && c.res.has_speed);
    cr_assert_eq(c.res.m, 2);
    expect_response_as_reference(&c, &c.res, "miss");
    expect_response_as_reference(&c, &c.res, NULL);
    expect_vehicle_as_reference(&c);
    computed_free(&c);
}

Test(codec, encode_other_documents_as_the_jansson_encoder)
{
    struct computed c;

    compute(QC_CURVES, &c); /* both curves, one contact */
    expect_response_as_reference(&c, &c.res, "hit");
    expect_vehicle_as_reference(&c);
    computed_free(&c);

    /* No curves, warnings. */
    compute(REQ(QC, "{'shape': 'cosine', 'depth': 0.5, 'width': 0.5}", ""), &c);
    cr_assert_gt(c.res.warnings.count, 0);
    expect_response_as_reference(&c, &c.res, NULL);
    computed_free(&c);

    /* Several irregularities: null phi and alpha, speed curves only. */
    compute(REQ(HALF, "[" COS ", " COSX(", 'offset': 4") "]",
                ", 'curves': {'speed': " GRID("10", "30", "3") "}"),
            &c);
    cr_assert_null(c.res.harmonics[0].alpha);
    expect_response_as_reference(&c, &c.res, "miss");
    computed_free(&c);

    /* A reduction, with its defaults. */
    compute(REQ(HALF, COS, ", 'reduction': {'bridge_frequency_hz': 14}"), &c);
    cr_assert(c.res.has_reduction);
    expect_response_as_reference(&c, &c.res, "miss");
    computed_free(&c);

    /* b/v curves only; unknown gravity DOFs (no static forces). */
    compute(REQ(QMAT(""), COS, ", 'curves': {" BV("0.01", "0.2", "5") "}"), &c);
    cr_assert_null(c.md.static_forces);
    expect_response_as_reference(&c, &c.res, NULL);
    expect_vehicle_as_reference(&c);
    computed_free(&c);
}

/* Every code by its contract name, and each optional member only when
 * the warning has it (hand-filled: the engine fills few of them yet). */
Test(codec, encode_warnings_as_objects)
{
    struct ph_warning ws[3] = {0};
    struct computed c;
    struct ph_result r;
    size_t len = 0;
    char *s;
    json_t *doc, *arr, *w;

    compute(QC_CURVES, &c);
    ws[0].code = PH_W_LIFT_OFF_DURING;
    ws[0].has_contact = true;
    ws[0].contact = 1;
    ws[0].has_time = true;
    ws[0].time = 0.125;
    ws[0].value = -1500.5;
    snprintf(ws[0].message, PH_WARNING_LEN, "contact 2 leaves the road");
    ws[1].code = PH_W_AXLE_DISTANCE;
    ws[1].field = PH_FIELD_AXLE_POSITION;
    ws[1].index[0] = 2;
    ws[1].value = 25;
    snprintf(ws[1].message, PH_WARNING_LEN, "axle 3 is 25 m away");
    ws[2].code = PH_W_DEPTH;
    ws[2].field = PH_FIELD_IRREGULARITY_DEPTH;
    ws[2].index[0] = 1;
    ws[2].value = 0.5;
    snprintf(ws[2].message, PH_WARNING_LEN, "deep");
    r = c.res;
    r.warnings.items = ws;
    r.warnings.count = r.warnings.cap = 3;
    s = codec_encode_response(c.id, &c.md, NULL, 0, &r, true, NULL, &len);
    cr_assert_not_null(s);
    cr_expect_not_null(
        strstr(s, "\"warnings\":[{\"code\":\"lift-off-during-passage\","
                  "\"message\":\"contact 2 leaves the road\",\"contact\":1,"
                  "\"time\":0.125,\"value\":-1500.5},"
                  "{\"code\":\"axle-distance\",\"message\":\"axle 3 is 25 m "
                  "away\",\"pointer\":\"/vehicle/axles/2/position\","
                  "\"value\":25.0},{\"code\":\"depth\",\"message\":\"deep\","
                  "\"pointer\":\"/irregularity/1/depth\",\"value\":0.5}]"),
        "%s", s);
    free(s);
    /* A road given as one object: its members have no index. */
    s = codec_encode_response(c.id, &c.md, NULL, 0, &r, false, NULL, &len);
    doc = parse_output(s, len);
    arr = json_object_get(doc, "warnings");
    w = json_array_get(arr, 2);
    cr_expect_str_eq(json_string_value(json_object_get(w, "pointer")),
                     "/irregularity/depth");
    cr_expect_null(json_object_get(json_array_get(arr, 1), "contact"));
    cr_expect_null(json_object_get(json_array_get(arr, 1), "time"));
    json_decref(doc);
    free(s);
    /* Every code has its name. */
    for (size_t k = 0; k < sizeof(REF_CODES) / sizeof(REF_CODES[0]); k++) {
        char want[64];

        ws[0].code = (enum ph_warning_code)k;
        s = codec_encode_response(c.id, &c.md, NULL, 0, &r, true, NULL, &len);
        cr_assert_not_null(s);
        snprintf(want, sizeof(want), "{\"code\":\"%s\",", REF_CODES[k]);
        cr_expect_not_null(strstr(s, want), "code %zu", k);
        free(s);
    }
    computed_free(&c);
}

Test(codec, encode_warnings_escaped_as_the_jansson_encoder)
{
    static const char *const texts[] = {
        "quote \" backslash \\ slash / tab \t newline \n cr \r",
        "controls \x01\x08\x0c\x1f and DEL \x7f",
        "UTF-8: \xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80",
        "cut inside a character: \xe2\x82", /* the cut is dropped */
        "",
    };
    enum { NT = sizeof(texts) / sizeof(texts[0]) };
    struct ph_warning warnings[NT] = {0};
    struct computed c;
    struct ph_result r;
    size_t len = 0;
    char *s;

    compute(QC_CURVES, &c);
    for (size_t i = 0; i < NT; i++)
        snprintf(warnings[i].message, PH_WARNING_LEN, "%s", texts[i]);
    r = c.res;
    r.warnings.items = warnings;
    r.warnings.count = r.warnings.cap = NT;
    expect_response_as_reference(&c, &r, "miss");

    /* Bytes that are not UTF-8 refuse the document, as jansson did. */
    snprintf(warnings[0].message, PH_WARNING_LEN, "bad \xff byte");
    s = codec_encode_response(c.id, &c.md, NULL, 0, &r, false, "miss", &len);
    cr_assert_null(s);
    snprintf(warnings[0].message, PH_WARNING_LEN, "overlong \xc0\xaf");
    s = codec_encode_response(c.id, &c.md, NULL, 0, &r, false, "miss", &len);
    cr_assert_null(s);
    computed_free(&c);
}

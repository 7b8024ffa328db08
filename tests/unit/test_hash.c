/*
 * test_hash: the vehicle_id is the SHA-256 of the canonical binary form of
 * src/pipeline/hash.h, so equal vehicles in different models share it
 * and any change of the model changes it.
 */
#include <criterion/criterion.h>
#include <math.h>
#include <openssl/evp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "pipeline/hash.h"
#include "pipeline/pipeline.h"
#include "json/codec.h"

/* The canonical form written out by hand, little-endian. */
static size_t put64(unsigned char *b, uint64_t x)
{
    for (int i = 0; i < 8; i++)
        b[i] = (unsigned char)(x >> (8 * i));
    return 8;
}

static size_t putd(unsigned char *b, double d)
{
    uint64_t u;

    memcpy(&u, &d, 8);
    return put64(b, u);
}

Test(hash, matches_the_documented_canonical_form)
{
    struct ph_vehicle v;
    unsigned char buf[512], md[32];
    size_t o = 0;
    unsigned int len = 0;
    char want[65], got[65];
    const double qc[] = {36000, 0,    0,    4000, /* M    */
                         8e6,   -8e6, -8e6, 8e6,  /* Kbar */
                         0,     1,                /* Sv   */
                         2.4e7,                   /* Kint */
                         0};                      /* l    */

    memcpy(buf, "potholed-vehicle-v1", 20); /* with its NUL */
    o = 20;
    o += put64(buf + o, 2);
    o += put64(buf + o, 1);
    for (size_t i = 0; i < sizeof(qc) / sizeof(qc[0]); i++)
        o += putd(buf + o, qc[i]);
    buf[o++] = 1;
    buf[o++] = 1;
    buf[o++] = 1;
    cr_assert_eq(EVP_Digest(buf, o, md, &len, EVP_sha256(), NULL), 1);
    for (unsigned i = 0; i < len; i++)
        snprintf(want + 2 * i, 3, "%02x", md[i]);

    fx_quarter_car(&v, 8e6);
    cr_assert_eq(hash_vehicle(&v, got), PH_OK);
    cr_expect_str_eq(got, want);
    cr_expect(codec_is_vehicle_id(got));
    vehicle_free(&v);
}

/* Runs one compute document through the codec and the engine. */
static char *response_of(const char *doc, char id[65])
{
    struct ph_problem pb;
    struct ph_limits lim;
    struct ph_request req;
    struct ph_modal md;
    struct ph_result res;
    char *out;
    size_t len;

    error_problem_init(&pb);
    engine_default_limits(&lim);
    cr_assert_eq(codec_decode_request(doc, strlen(doc), &lim, false, &req, &pb),
                 PH_OK, "%s", pb.detail);
    cr_assert_eq(pipeline_decompose(&req.vehicle, id, &md, &pb), PH_OK, "%s",
                 pb.detail);
    cr_assert_eq(engine_compute(&md, &req, &lim, &res, &pb), PH_OK);
    out = codec_encode_response(id, &md, NULL, 0, &res, false, NULL, &len);
    cr_assert_not_null(out);
    coefficients_free(&res);
    modal_free(&md);
    engine_request_free(&req);
    return out;
}

#define ROAD                                                                   \
    "\"irregularity\": {\"shape\": \"cosine\", \"depth\": 0.01, \"width\": "   \
    "1.2}, \"speed\": 20, \"curves\": {\"speed\": {\"min\": 5, \"max\": 30, "  \
    "\"points\": 11}, \"b_over_v\": {\"min\": 0.01, \"max\": 1, \"points\": "  \
    "11}}"

Test(hash, quarter_car_and_matrices_are_the_same_vehicle)
{
    char a[65], b[65];
    char *ra = response_of(
        "{\"vehicle\": {\"model\": \"quarter_car\", \"sprung_mass\": 36000, "
        "\"unsprung_mass\": 4000, \"suspension_stiffness\": 8e6, "
        "\"tire_stiffness\": 2.4e7}, " ROAD "}",
        a);
    char *rb = response_of(
        "{\"vehicle\": {\"model\": \"matrices\", \"mass\": [[36000, 0], [0, "
        "4000]], \"free_stiffness\": [[8e6, -8e6], [-8e6, 8e6]], "
        "\"sensor\": [[0, 1]], \"contact_stiffness\": [[2.4e7]], "
        "\"contact_positions\": [0], \"gravity_dofs\": [1, 1]}, " ROAD "}",
        b);

    cr_expect_str_eq(a, b);
    /* The same matrices in, the same arithmetic: the same document. */
    cr_expect_str_eq(ra, rb);
    free(ra);
    free(rb);
}

Test(hash, rigid_body_and_matrices_are_the_same_vehicle)
{
    struct ph_vehicle v, w;
    char a[65], b[65];

    fx_half_car(&v);
    cr_assert_eq(vehicle_alloc(&w, v.n, v.m, true), PH_OK);
    memcpy(w.M, v.M, 16 * sizeof(double));
    memcpy(w.Kbar, v.Kbar, 16 * sizeof(double));
    memcpy(w.Sv, v.Sv, 8 * sizeof(double));
    memcpy(w.Kint, v.Kint, 4 * sizeof(double));
    memcpy(w.l, v.l, 2 * sizeof(double));
    memcpy(w.gravity, v.gravity, 4);
    cr_assert_eq(hash_vehicle(&v, a), PH_OK);
    cr_assert_eq(hash_vehicle(&w, b), PH_OK);
    cr_expect_str_eq(a, b);
    vehicle_free(&v);
    vehicle_free(&w);
}

/* The articulated truck and its matrices (test_articulated.c builds them
 * independently and checks the numbers too). */
Test(hash, articulated_and_matrices_are_the_same_vehicle)
{
    static const struct ph_articulated body = {4500,  4604,  31450,
                                               16302, -2.15, 6.15};
    static const struct ph_axle ax[3] = {{0.5, 700, 4e5, 1.75e6},
                                         {-2.5, 1100, 1e6, 3.5e6},
                                         {-1.8, 750, 7.5e5, 3.5e6}};
    static const enum ph_body on[3] = {PH_BODY_TRACTOR, PH_BODY_TRACTOR,
                                       PH_BODY_TRAILER};
    const struct ph_vehicle_limits lim = {200, 64};
    struct ph_vehicle v, w;
    struct ph_problem pb;
    char a[65], b[65];

    error_problem_init(&pb);
    cr_assert_eq(vehicle_articulated(&body, ax, on, NULL, 3, &lim, &v, &pb),
                 PH_OK, "%s", pb.detail);
    cr_assert_eq(vehicle_alloc(&w, v.n, v.m, true), PH_OK);
    memcpy(w.M, v.M, v.n * v.n * sizeof(double));
    memcpy(w.Kbar, v.Kbar, v.n * v.n * sizeof(double));
    memcpy(w.Sv, v.Sv, v.m * v.n * sizeof(double));
    memcpy(w.Kint, v.Kint, v.m * v.m * sizeof(double));
    memcpy(w.l, v.l, v.m * sizeof(double));
    memcpy(w.gravity, v.gravity, v.n);
    cr_assert_eq(hash_vehicle(&v, a), PH_OK);
    cr_assert_eq(hash_vehicle(&w, b), PH_OK);
    cr_expect_str_eq(a, b);
    /* The trailer's axle moved by 1 mm is another vehicle. */
    w.l[2] += 1e-3;
    cr_assert_eq(hash_vehicle(&w, b), PH_OK);
    cr_expect_str_neq(a, b);
    vehicle_free(&v);
    vehicle_free(&w);
}

Test(hash, any_change_changes_the_id)
{
    struct ph_vehicle v;
    char base[65], id[65];

    fx_matrices8(&v);
    cr_assert_eq(hash_vehicle(&v, base), PH_OK);

    v.Kbar[9] = nextafter(v.Kbar[9], INFINITY); /* one ulp */
    cr_assert_eq(hash_vehicle(&v, id), PH_OK);
    cr_expect_str_neq(id, base);
    v.Kbar[9] = nextafter(v.Kbar[9], -INFINITY);
    cr_assert_eq(hash_vehicle(&v, id), PH_OK);
    cr_expect_str_eq(id, base);

    v.l[3] += 1e-9;
    cr_assert_eq(hash_vehicle(&v, id), PH_OK);
    cr_expect_str_neq(id, base);
    v.l[3] -= 1e-9;

    v.gravity[1] = 1;
    cr_assert_eq(hash_vehicle(&v, id), PH_OK);
    cr_expect_str_neq(id, base);
    v.gravity[1] = 0;

    {
        unsigned char *g = v.gravity;

        v.gravity = NULL; /* gravity DOFs unknown */
        cr_assert_eq(hash_vehicle(&v, id), PH_OK);
        cr_expect_str_neq(id, base);
        v.gravity = g;
    }
    vehicle_free(&v);
}

Test(hash, negative_zero_is_zero)
{
    struct ph_vehicle v;
    char a[65], b[65];

    fx_quarter_car(&v, 8e6);
    cr_assert_eq(hash_vehicle(&v, a), PH_OK);
    v.Sv[0] = -0.0;
    v.M[1] = -0.0;
    cr_assert_eq(hash_vehicle(&v, b), PH_OK);
    cr_expect_str_eq(a, b);
    vehicle_free(&v);
}

Test(hash, id_syntax)
{
    cr_expect(codec_is_vehicle_id(
        "9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf029f32987"));
    cr_expect(!codec_is_vehicle_id(
        "9B1A103AB388CE75D749D308C74202F2D40769E4F8088313B883BDF029F32987"));
    cr_expect(!codec_is_vehicle_id(
        "9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf029f3298"));
    cr_expect(!codec_is_vehicle_id(
        "9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf029f329870"));
    cr_expect(!codec_is_vehicle_id(""));
    cr_expect(!codec_is_vehicle_id(
        "9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf029f3298g"));
}

/* The ids of the last vehicles hashed are remembered by their canonical
 * bytes: 12 quarter cars (more than are remembered) hashed in turn, again,
 * and backwards, each time with its first id, and all 12 different. */
Test(hash, remembered_ids_are_the_digests)
{
    enum { N = 12 };
    char first[N][65], id[65];
    struct ph_problem pb;

    error_problem_init(&pb);
    for (int pass = 0; pass < 3; pass++)
        for (int k = 0; k < N; k++) {
            int i = pass == 2 ? N - 1 - k : k;
            struct ph_vehicle v;

            cr_assert_eq(
                vehicle_quarter_car(36000 + 100 * i, 4000, 8e6, 2.4e7, &v, &pb),
                PH_OK);
            cr_assert_eq(hash_vehicle(&v, pass == 0 ? first[i] : id), PH_OK);
            if (pass > 0)
                cr_expect_str_eq(id, first[i], "vehicle %d, pass %d", i, pass);
            vehicle_free(&v);
        }
    for (int i = 0; i < N; i++)
        for (int j = i + 1; j < N; j++)
            cr_expect_str_neq(first[i], first[j]);
}

/*
 * test_damping_codec: the damped vehicle in the documents (src/json/decode.c,
 * src/engine/vehicle.c, src/pipeline/hash.c): the damping members of every
 * model build the right Cbar and Cint; bad ones are refused at their member;
 * zero damping is the undamped vehicle (its id, its answer byte for byte); the
 * id covers the damping and, for a damped vehicle only, the method; the same
 * damped vehicle as quarter_car and as matrices has one id and one answer; the
 * damped answer carries the decaying harmonics, damped_modes,
 * nonproportionality, and null phi and alpha.
 */
#include <criterion/criterion.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "pipeline/pipeline.h"
#include "potholed/engine.h"
#include "json/codec.h"
#include "json/pointer.h"

#define QC_BASE                                                                \
    "\"model\":\"quarter_car\",\"sprung_mass\":36000,\"unsprung_mass\":4000,"  \
    "\"suspension_stiffness\":8e6,\"tire_stiffness\":2.4e7"
#define HALF_BASE                                                              \
    "\"model\":\"rigid_body\",\"mass\":36000,\"pitch_inertia\":144000"
#define COSINE "{\"shape\":\"cosine\",\"depth\":0.01,\"width\":1.2}"

/* Decodes {"vehicle": {vehicle}, ...} as the command line does. */
static ph_status decode_vehicle(const char *vehicle, struct ph_request *rq,
                                struct ph_problem *pb)
{
    struct ph_limits lim;
    char doc[4096];

    engine_default_limits(&lim);
    snprintf(
        doc, sizeof(doc),
        "{\"vehicle\":{%s},\"irregularity\":" COSINE ",\"speed\":20,"
        "\"curves\":{\"b_over_v\":{\"min\":0.01,\"max\":0.11,\"points\":3},"
        "\"speed\":{\"min\":10,\"max\":30,\"points\":3}}}",
        vehicle);
    error_problem_init(pb);
    return codec_decode_request(doc, strlen(doc), &lim, false, rq, pb);
}

/* The whole answer of the command line, or NULL with pb filled. */
static char *answer(const char *vehicle, struct ph_problem *pb)
{
    struct ph_request rq;
    struct ph_modal md;
    struct ph_result res;
    struct ph_limits lim;
    char id[PH_VEHICLE_ID_LEN + 1], *out;
    size_t len;

    engine_default_limits(&lim);
    if (decode_vehicle(vehicle, &rq, pb) != PH_OK)
        return NULL;
    if (pipeline_decompose(&rq.vehicle, id, &md, pb) != PH_OK) {
        engine_request_free(&rq);
        return NULL;
    }
    cr_assert_eq(engine_compute(&md, &rq, &lim, &res, pb), PH_OK, "%s",
                 pb->detail);
    out = codec_encode_response(id, &md, NULL, 0, &res, false, NULL, &len);
    cr_assert_not_null(out);
    coefficients_free(&res);
    modal_free(&md);
    engine_request_free(&rq);
    return out;
}

static void expect_refused(const char *vehicle, ph_status code,
                           const char *pointer)
{
    struct ph_problem pb;
    char *out = answer(vehicle, &pb);

    cr_expect_null(out, "accepted: %s", vehicle);
    free(out);
    cr_expect_eq(pb.code, code, "%s: code %d (%s)", vehicle, pb.code,
                 pb.detail);
    cr_expect_geq(pb.nerrors, 1, "%s: no pointer", vehicle);
    pointer_resolve(&pb, false);
    if (pb.nerrors > 0)
        cr_expect_str_eq(pb.items[0].pointer, pointer, "%s: %s", vehicle,
                         pb.detail);
}

Test(damping_codec, quarter_car_dampers_build_cbar_and_cint)
{
    struct ph_request rq;
    struct ph_problem pb;

    cr_assert_eq(decode_vehicle(QC_BASE ",\"suspension_damping\":3e5,"
                                        "\"tire_damping\":2e4,"
                                        "\"damping_method\":\"modal\"",
                                &rq, &pb),
                 PH_OK, "%s", pb.detail);
    cr_assert(vehicle_is_damped(&rq.vehicle));
    cr_expect_eq(rq.vehicle.Cbar[0], 3e5);
    cr_expect_eq(rq.vehicle.Cbar[1], -3e5);
    cr_expect_eq(rq.vehicle.Cbar[2], -3e5);
    cr_expect_eq(rq.vehicle.Cbar[3], 3e5);
    cr_expect_eq(rq.vehicle.Cint[0], 2e4);
    cr_expect_eq(rq.vehicle.method, PH_DAMPING_MODAL);
    engine_request_free(&rq);
}

Test(damping_codec, rigid_body_dampers_act_along_the_springs)
{
    struct ph_request rq;
    struct ph_problem pb;
    struct ph_vehicle ref;

    cr_assert_eq(decode_vehicle(HALF_BASE ",\"axles\":["
                                          "{\"position\":1.5,\"unsprung_"
                                          "mass\":2000,\"suspension_"
                                          "stiffness\":4e6,\"tire_"
                                          "stiffness\":1.2e7,\"suspension_"
                                          "damping\":1.5e5,\"tire_damping\":"
                                          "1e4},{\"position\":-1.5,"
                                          "\"unsprung_mass\":2000,"
                                          "\"suspension_stiffness\":4e6,"
                                          "\"tire_stiffness\":1.2e7,"
                                          "\"suspension_damping\":0.8e5,"
                                          "\"tire_damping\":3e3}]",
                                &rq, &pb),
                 PH_OK, "%s", pb.detail);
    fx_damped_half_car(&ref);
    cr_assert(vehicle_is_damped(&rq.vehicle));
    cr_expect_eq(rq.vehicle.method, PH_DAMPING_EXACT);
    cr_expect_arr_eq(rq.vehicle.Cbar, ref.Cbar, 16 * sizeof(double));
    cr_expect_arr_eq(rq.vehicle.Cint, ref.Cint, 4 * sizeof(double));
    /* The suspension damper couples heave, pitch and its axle as the
     * spring does: Cbar(heave, pitch) = sum c_s x_i. */
    cr_expect_eq(rq.vehicle.Cbar[1], 1.5e5 * 1.5 + 0.8e5 * -1.5);
    engine_request_free(&rq);
    vehicle_free(&ref);
}

Test(damping_codec, bad_damping_is_refused_at_its_member)
{
    expect_refused(QC_BASE ",\"suspension_damping\":-1", PH_E_INVALID,
                   "/vehicle/suspension_damping");
    expect_refused(QC_BASE ",\"tire_damping\":2e30", PH_E_INVALID,
                   "/vehicle/tire_damping");
    expect_refused(QC_BASE ",\"tire_damping\":\"10\"", PH_E_INVALID,
                   "/vehicle/tire_damping");
    expect_refused(QC_BASE ",\"damping_method\":\"approximate\"", PH_E_INVALID,
                   "/vehicle/damping_method");
    expect_refused(QC_BASE ",\"damping_method\":1", PH_E_INVALID,
                   "/vehicle/damping_method");
    expect_refused(HALF_BASE ",\"axles\":[{\"position\":1.5,\"unsprung_mass\":"
                             "2000,\"suspension_stiffness\":4e6,\"tire_"
                             "stiffness\":1.2e7},{\"position\":-1.5,"
                             "\"unsprung_mass\":2000,\"suspension_stiffness\":"
                             "4e6,\"tire_stiffness\":1.2e7,\"tire_damping\":"
                             "-5}]",
                   PH_E_INVALID, "/vehicle/axles/1/tire_damping");
    expect_refused(HALF_BASE ",\"axles\":[{\"position\":1.5,\"unsprung_mass\":"
                             "2000,\"suspension_stiffness\":4e6,\"tire_"
                             "stiffness\":1.2e7,\"damper\":1},{\"position\":"
                             "-1.5,\"unsprung_mass\":2000,\"suspension_"
                             "stiffness\":4e6,\"tire_stiffness\":1.2e7}]",
                   PH_E_INVALID, "/vehicle/axles/0/damper");
}

#define MQC                                                                    \
    "\"model\":\"matrices\",\"mass\":[[36000,0],[0,4000]],"                    \
    "\"free_stiffness\":[[8e6,-8e6],[-8e6,8e6]],\"sensor\":[[0,1]],"           \
    "\"contact_stiffness\":[[2.4e7]],\"contact_positions\":[0],"               \
    "\"gravity_dofs\":[1,1]"

Test(damping_codec, bad_damping_matrices_are_refused_at_their_member)
{
    expect_refused(MQC ",\"free_damping\":[[1,2,3],[4,5,6]]", PH_E_DIMENSION,
                   "/vehicle/free_damping/0");
    expect_refused(MQC ",\"free_damping\":[[1,2]]", PH_E_DIMENSION,
                   "/vehicle/free_damping");
    expect_refused(MQC ",\"contact_damping\":[[1],[2]]", PH_E_DIMENSION,
                   "/vehicle/contact_damping");
    expect_refused(MQC ",\"free_damping\":[[1,2],[3,4]]", PH_E_NOT_SYMMETRIC,
                   "/vehicle/free_damping");
    expect_refused(MQC ",\"free_damping\":[[1,2e30],[2e30,1]]", PH_E_INVALID,
                   "/vehicle/free_damping/0/1");
    /* Not positive semidefinite: a damper that feeds energy in. */
    expect_refused(MQC ",\"free_damping\":[[1e5,3e5],[3e5,1e5]]", PH_E_INVALID,
                   "/vehicle/free_damping");
    expect_refused(MQC ",\"contact_damping\":[[-100]]", PH_E_INVALID,
                   "/vehicle/contact_damping");
}

/* Zero damping, with either method, is the undamped vehicle: same id, the
 * same answer byte for byte, no damped member in it. */
Test(damping_codec, zero_damping_is_the_undamped_answer)
{
    struct ph_problem pb;
    char *plain = answer(QC_BASE, &pb);
    char *zero = answer(QC_BASE ",\"suspension_damping\":0,\"tire_damping\":"
                                "0.0,\"damping_method\":\"modal\"",
                        &pb);
    char *mzero = answer(MQC ",\"free_damping\":[[0,0],[0,0]],"
                             "\"contact_damping\":[[0]]",
                         &pb);

    cr_assert(plain && zero && mzero);
    cr_expect_str_eq(zero, plain);
    cr_expect_str_eq(mzero, plain);
    cr_expect_null(strstr(plain, "damp"));
    free(plain);
    free(zero);
    free(mzero);
}

static void id_of(const char *vehicle, char id[PH_VEHICLE_ID_LEN + 1])
{
    struct ph_request rq;
    struct ph_problem pb;

    cr_assert_eq(decode_vehicle(vehicle, &rq, &pb), PH_OK, "%s", pb.detail);
    cr_assert_eq(hash_vehicle(&rq.vehicle, id), PH_OK);
    engine_request_free(&rq);
}

Test(damping_codec, the_id_covers_the_damping_and_the_method)
{
    char plain[65], modal0[65], damped[65], other[65], modal[65], mat[65];

    id_of(QC_BASE, plain);
    id_of(QC_BASE ",\"damping_method\":\"modal\"", modal0);
    id_of(QC_BASE ",\"suspension_damping\":3e5", damped);
    id_of(QC_BASE ",\"suspension_damping\":3.0000001e5", other);
    id_of(QC_BASE ",\"suspension_damping\":3e5,\"damping_method\":\"modal\"",
          modal);
    id_of(MQC ",\"free_damping\":[[3e5,-3e5],[-3e5,3e5]]", mat);
    /* The id of an undamped vehicle is the one it always had (test_hash's
     * pinned value of the paper's quarter car). */
    cr_expect_str_eq(plain,
                     "9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf"
                     "029f32987");
    cr_expect_str_eq(modal0, plain, "the method of an undamped vehicle");
    cr_expect_str_neq(damped, plain);
    cr_expect_str_neq(other, damped);
    cr_expect_str_neq(modal, damped);
    cr_expect_str_eq(mat, damped, "the same vehicle written as matrices");
}

/* The damped quarter car as quarter_car and as matrices: one answer. */
Test(damping_codec, quarter_car_and_matrices_damped_give_one_answer)
{
    struct ph_problem pb;
    char *a =
        answer(QC_BASE ",\"suspension_damping\":3e5,\"tire_damping\":2e4", &pb);
    char *b = answer(MQC ",\"free_damping\":[[3e5,-3e5],[-3e5,3e5]],"
                         "\"contact_damping\":[[2e4]]",
                     &pb);

    cr_assert(a && b);
    cr_expect_str_eq(a, b);
    free(a);
    free(b);
}

static json_t *parse(const char *s)
{
    json_error_t err;
    json_t *j = json_loads(s, 0, &err);

    cr_assert_not_null(j, "%s", err.text);
    return j;
}

Test(damping_codec, damped_answer_members)
{
    struct ph_problem pb;
    char *text = answer(QC_BASE ",\"suspension_damping\":3e5,"
                                "\"tire_damping\":2e4",
                        &pb);
    json_t *doc, *dm, *h, *c;
    size_t i;

    cr_assert_not_null(text);
    doc = parse(text);
    cr_expect_str_eq(json_string_value(json_object_get(doc, "damping_method")),
                     "exact");
    cr_expect(json_is_real(json_object_get(doc, "nonproportionality")));
    dm = json_object_get(doc, "damped_modes");
    cr_assert_eq(json_array_size(dm), 2);
    h = json_object_get(doc, "harmonics");
    cr_assert_eq(json_array_size(h), 2);
    json_array_foreach(h, i, c)
    {
        json_t *mode = json_array_get(dm, i);
        json_t *ev = json_object_get(mode, "eigenvalue");
        double re = json_real_value(json_array_get(ev, 0));
        double im = json_real_value(json_array_get(ev, 1));

        cr_expect_lt(re, 0.0);
        cr_expect_eq(json_real_value(json_object_get(c, "decay_rate")), -re);
        cr_expect_eq(json_real_value(json_object_get(c, "frequency_hz")),
                     im / (2.0 * M_PI));
        cr_expect_eq(json_real_value(json_object_get(c, "damping_ratio")),
                     -re / hypot(re, im));
        cr_expect(json_is_null(json_object_get(c, "phi")));
        cr_expect(json_is_null(json_object_get(c, "alpha")));
        cr_expect_eq(
            json_integer_value(json_array_get(json_object_get(c, "modes"), 0)),
            (json_int_t)i);
    }
    c = json_object_get(doc, "curves");
    cr_expect(json_is_null(json_object_get(c, "phi")));
    cr_expect(json_is_null(json_object_get(c, "alpha")));
    cr_expect_eq(json_array_size(json_object_get(c, "coefficients_vs_speed")),
                 2);
    /* The curves at the request's speed and b/v (their middle points)
     * are the answer's amplitudes. */
    for (size_t k = 0; k < 2; k++) {
        double want = json_real_value(json_array_get(
            json_object_get(json_array_get(h, k), "coefficients"), 0));
        json_t *sp = json_array_get(
            json_array_get(json_object_get(c, "coefficients_vs_speed"), k), 0);
        json_t *bv = json_array_get(
            json_array_get(json_object_get(c, "coefficients_vs_b_over_v"), k),
            0);

        cr_expect_gt(want, 0.0);
        cr_expect_eq(json_real_value(json_array_get(sp, 1)), want);
        cr_expect_leq(fx_rel(json_real_value(json_array_get(bv, 1)), want),
                      1e-12);
    }
    json_decref(doc);
    free(text);
}

/* The exact decomposition is counted against --max-work before it is done:
 * (2n)^3 for n DOFs. */
Test(damping_codec, the_exact_decomposition_counts_against_max_work)
{
    struct ph_request rq;
    struct ph_problem pb;
    struct ph_limits lim;

    engine_default_limits(&lim);
    cr_assert_eq(
        decode_vehicle(QC_BASE ",\"suspension_damping\":3e5", &rq, &pb), PH_OK);
    lim.max_work = 63; /* (2 x 2)^3 = 64 */
    error_problem_init(&pb);
    cr_expect_eq(engine_check_vehicle(&rq.vehicle, &lim, &pb), PH_E_LIMIT);
    rq.vehicle.method = PH_DAMPING_MODAL;
    error_problem_init(&pb);
    cr_expect_eq(engine_check_vehicle(&rq.vehicle, &lim, &pb), PH_OK);
    engine_request_free(&rq);
}

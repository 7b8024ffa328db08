/*
 * test_pointer: the JSON layer's reading of the engine's faults
 * (src/json/pointer.c) and error_fault (src/engine/error.c).
 *
 * Every field of PH_FIELD_MAP against the pointer written out here by hand,
 * for a road given as one object and as an array; the detail gets the
 * "pointer: " prefix error_fail would have given it, at resolution; an item
 * of error_fail is left alone; resolving twice changes nothing.
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <string.h>

#include "potholed/error.h"
#include "json/pointer.h"

struct want {
    enum ph_field field;
    size_t i, j;
    const char *single; /* the road given as one object */
    const char *array;  /* the road given as an array   */
};

#define SAME(f, i, j, p)                                                       \
    {                                                                          \
        f, i, j, p, p                                                          \
    }

static const struct want WANTS[] = {
    SAME(PH_FIELD_ROOT, 0, 0, ""),
    SAME(PH_FIELD_VEHICLE, 0, 0, "/vehicle"),
    SAME(PH_FIELD_VEHICLE_MASS, 0, 0, "/vehicle/mass"),
    SAME(PH_FIELD_VEHICLE_PITCH_INERTIA, 0, 0, "/vehicle/pitch_inertia"),
    SAME(PH_FIELD_VEHICLE_SPRUNG_MASS, 0, 0, "/vehicle/sprung_mass"),
    SAME(PH_FIELD_VEHICLE_UNSPRUNG_MASS, 0, 0, "/vehicle/unsprung_mass"),
    SAME(PH_FIELD_VEHICLE_SUSPENSION_STIFFNESS, 0, 0,
         "/vehicle/suspension_stiffness"),
    SAME(PH_FIELD_VEHICLE_TIRE_STIFFNESS, 0, 0, "/vehicle/tire_stiffness"),
    SAME(PH_FIELD_VEHICLE_SUSPENSION_DAMPING, 0, 0,
         "/vehicle/suspension_damping"),
    SAME(PH_FIELD_VEHICLE_TIRE_DAMPING, 0, 0, "/vehicle/tire_damping"),
    SAME(PH_FIELD_VEHICLE_AXLES, 0, 0, "/vehicle/axles"),
    SAME(PH_FIELD_AXLE_POSITION, 3, 0, "/vehicle/axles/3/position"),
    SAME(PH_FIELD_AXLE_UNSPRUNG_MASS, 0, 0, "/vehicle/axles/0/unsprung_mass"),
    SAME(PH_FIELD_AXLE_SUSPENSION_STIFFNESS, 1, 0,
         "/vehicle/axles/1/suspension_stiffness"),
    SAME(PH_FIELD_AXLE_TIRE_STIFFNESS, 12, 0,
         "/vehicle/axles/12/tire_stiffness"),
    SAME(PH_FIELD_AXLE_SUSPENSION_DAMPING, 2, 0,
         "/vehicle/axles/2/suspension_damping"),
    SAME(PH_FIELD_AXLE_TIRE_DAMPING, 4, 0, "/vehicle/axles/4/tire_damping"),
    SAME(PH_FIELD_VEHICLE_FREE_STIFFNESS, 0, 0, "/vehicle/free_stiffness"),
    SAME(PH_FIELD_VEHICLE_FREE_DAMPING, 0, 0, "/vehicle/free_damping"),
    SAME(PH_FIELD_VEHICLE_SENSOR, 0, 0, "/vehicle/sensor"),
    SAME(PH_FIELD_VEHICLE_CONTACT_STIFFNESS, 0, 0,
         "/vehicle/contact_stiffness"),
    SAME(PH_FIELD_VEHICLE_CONTACT_DAMPING, 0, 0, "/vehicle/contact_damping"),
    SAME(PH_FIELD_VEHICLE_CONTACT_POSITIONS, 0, 0,
         "/vehicle/contact_positions"),
    SAME(PH_FIELD_VEHICLE_CONTACT_POSITION, 5, 0,
         "/vehicle/contact_positions/5"),
    SAME(PH_FIELD_VEHICLE_GRAVITY_DOFS, 0, 0, "/vehicle/gravity_dofs"),
    {PH_FIELD_IRREGULARITY_OFFSET, 2, 0, "/irregularity/offset",
     "/irregularity/2/offset"},
    {PH_FIELD_IRREGULARITY_DEPTH, 0, 0, "/irregularity/depth",
     "/irregularity/0/depth"},
    {PH_FIELD_IRREGULARITY_WIDTH, 7, 0, "/irregularity/width",
     "/irregularity/7/width"},
    {PH_FIELD_IRREGULARITY_X, 1, 0, "/irregularity/x", "/irregularity/1/x"},
    {PH_FIELD_IRREGULARITY_X_AT, 1, 9, "/irregularity/x/9",
     "/irregularity/1/x/9"},
    {PH_FIELD_IRREGULARITY_ELEVATION, 0, 0, "/irregularity/elevation",
     "/irregularity/0/elevation"},
    {PH_FIELD_IRREGULARITY_ELEVATION_AT, 3, 41, "/irregularity/elevation/41",
     "/irregularity/3/elevation/41"},
    SAME(PH_FIELD_CURVES, 0, 0, "/curves"),
    SAME(PH_FIELD_CURVES_B_OVER_V, 0, 0, "/curves/b_over_v"),
    SAME(PH_FIELD_SPEED, 0, 0, "/speed"),
    SAME(PH_FIELD_SAMPLE_RATE, 0, 0, "/sample_rate"),
    SAME(PH_FIELD_BRIDGE, 0, 0, "/bridge"),
    SAME(PH_FIELD_BRIDGE_SPAN, 0, 0, "/bridge/span"),
    SAME(PH_FIELD_BRIDGE_MASS_PER_LENGTH, 0, 0, "/bridge/mass_per_length"),
    SAME(PH_FIELD_BRIDGE_FREQUENCY_HZ, 0, 0, "/bridge/frequency_hz"),
    SAME(PH_FIELD_BRIDGE_FLEXURAL_RIGIDITY, 0, 0, "/bridge/flexural_rigidity"),
    SAME(PH_FIELD_BRIDGE_DAMPING_RATIO, 0, 0, "/bridge/damping_ratio"),
    SAME(PH_FIELD_BRIDGE_MODES, 0, 0, "/bridge/modes"),
    SAME(PH_FIELD_BRIDGE_START, 0, 0, "/bridge/start"),
    SAME(PH_FIELD_BRIDGE_AFTER, 0, 0, "/bridge/after"),
    SAME(PH_FIELD_BRIDGE_SAMPLE_RATE, 0, 0, "/bridge/sample_rate"),
    SAME(PH_FIELD_BRIDGE_BAND, 0, 0, "/bridge/band"),
    SAME(PH_FIELD_VEHICLE_TRACTOR_MASS, 0, 0, "/vehicle/tractor/mass"),
    SAME(PH_FIELD_VEHICLE_TRACTOR_PITCH_INERTIA, 0, 0,
         "/vehicle/tractor/pitch_inertia"),
    SAME(PH_FIELD_VEHICLE_TRAILER_MASS, 0, 0, "/vehicle/trailer/mass"),
    SAME(PH_FIELD_VEHICLE_TRAILER_PITCH_INERTIA, 0, 0,
         "/vehicle/trailer/pitch_inertia"),
    SAME(PH_FIELD_VEHICLE_KINGPIN_TRACTOR_POSITION, 0, 0,
         "/vehicle/kingpin/tractor_position"),
    SAME(PH_FIELD_VEHICLE_KINGPIN_TRAILER_POSITION, 0, 0,
         "/vehicle/kingpin/trailer_position"),
    SAME(PH_FIELD_AXLE_BODY, 3, 0, "/vehicle/axles/3/body"),
};

#define NWANTS (sizeof(WANTS) / sizeof(WANTS[0]))

/* Every field but PH_FIELD_NONE is in the table above. */
Test(pointer, every_field_is_checked)
{
    size_t fields = 0;

#define COUNT(field, nindex) fields++;
    PH_FIELD_MAP(COUNT)
#undef COUNT
    cr_assert_eq(NWANTS, fields - 1, "%zu fields, %zu pointers checked",
                 fields - 1, NWANTS);
}

static void check_all(bool as_array)
{
    for (size_t k = 0; k < NWANTS; k++) {
        const struct want *w = &WANTS[k];
        const char *want = as_array ? w->array : w->single;
        struct ph_problem pb;
        char detail[PH_PROBLEM_DETAIL_LEN];

        error_problem_init(&pb);
        cr_assert_eq(
            error_fault(&pb, PH_E_INVALID, w->field, w->i, w->j, "bad %zu", k),
            PH_E_INVALID);
        cr_assert_eq(pb.nerrors, 1);
        cr_assert_str_eq(pb.items[0].pointer, "");
        pointer_resolve(&pb, as_array);
        cr_expect_str_eq(pb.items[0].pointer, want, "field %d", w->field);
        cr_expect_eq(pb.items[0].field, PH_FIELD_NONE);
        if (want[0] != '\0')
            snprintf(detail, sizeof(detail), "%s: bad %zu", want, k);
        else
            snprintf(detail, sizeof(detail), "bad %zu", k);
        cr_expect_str_eq(pb.detail, detail);
    }
}

Test(pointer, every_field_for_a_single_irregularity)
{
    check_all(false);
}

Test(pointer, every_field_for_an_array_of_irregularities)
{
    check_all(true);
}

/* As error_fail with the pointer would have left it. */
Test(pointer, resolved_fault_equals_error_fail)
{
    struct ph_problem a, b;

    error_problem_init(&a);
    error_problem_init(&b);
    error_fault(&a, PH_E_INVALID, PH_FIELD_AXLE_TIRE_STIFFNESS, 1, 0,
                "must be > %d", 0);
    error_fail(&a, PH_E_LIMIT, "/speed", "too fast");
    error_fault(&a, PH_E_LIMIT, PH_FIELD_NONE, 0, 0, "no item");
    pointer_resolve(&a, false);
    error_fail(&b, PH_E_INVALID, "/vehicle/axles/1/tire_stiffness",
               "must be > %d", 0);
    error_fail(&b, PH_E_LIMIT, "/speed", "too fast");
    error_fail(&b, PH_E_LIMIT, NULL, "no item");
    cr_assert_eq(a.code, b.code);
    cr_assert_str_eq(a.detail, b.detail);
    cr_assert_eq(a.nerrors, b.nerrors);
    for (size_t k = 0; k < a.nerrors; k++) {
        cr_assert_str_eq(a.items[k].pointer, b.items[k].pointer);
        cr_assert_str_eq(a.items[k].message, b.items[k].message);
    }
}

Test(pointer, idempotent_and_leaves_free_form_items_alone)
{
    struct ph_problem pb, once;

    error_problem_init(&pb);
    error_fail(&pb, PH_E_INVALID, "/colour", "unknown member");
    error_fault(&pb, PH_E_INVALID, PH_FIELD_IRREGULARITY_WIDTH, 2, 0,
                "must be > 0");
    pointer_resolve(&pb, true);
    memcpy(&once, &pb, sizeof(once));
    pointer_resolve(&pb, false); /* nothing left to resolve */
    cr_assert_str_eq(pb.items[0].pointer, "/colour");
    cr_assert_str_eq(pb.items[1].pointer, "/irregularity/2/width");
    cr_assert_str_eq(pb.detail, "/colour: unknown member");
    cr_assert_eq(memcmp(&pb, &once, sizeof(pb)), 0);
}

/* error_detail overwrites the detail: no prefix is added later. */
Test(pointer, error_detail_drops_the_pending_prefix)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    error_fault(&pb, PH_E_INVALID, PH_FIELD_VEHICLE_MASS, 0, 0, "bad");
    error_detail(&pb, "something else");
    pointer_resolve(&pb, false);
    cr_assert_str_eq(pb.detail, "something else");
    cr_assert_str_eq(pb.items[0].pointer, "/vehicle/mass");
}

Test(pointer, items_past_the_maximum_are_counted)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    for (size_t k = 0; k < PH_PROBLEM_MAX_ERRORS + 3; k++)
        error_fault(&pb, PH_E_INVALID, PH_FIELD_AXLE_POSITION, k, 0, "bad");
    cr_assert_eq(pb.nerrors, PH_PROBLEM_MAX_ERRORS);
    cr_assert_eq(pb.dropped, 3);
    pointer_resolve(&pb, false);
    cr_assert_str_eq(pb.items[PH_PROBLEM_MAX_ERRORS - 1].pointer,
                     "/vehicle/axles/15/position");
    cr_assert_str_eq(pb.detail, "/vehicle/axles/0/position: bad");
}

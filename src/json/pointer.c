/*
 * pointer: enum ph_field to JSON Pointer.  The switch has no default, so
 * -Wswitch names a field added to PH_FIELD_MAP and forgotten here.
 */
#include "json/pointer.h"

#include <stdio.h>

/* The pointer of a member of irregularity k into out. */
static void irregularity(char *out, size_t len, bool road_is_array, size_t k,
                         const char *member)
{
    if (road_is_array)
        snprintf(out, len, "/irregularity/%zu/%s", k, member);
    else
        snprintf(out, len, "/irregularity/%s", member);
}

/* The same with a second index: the sample j of irregularity k. */
static void irregularity_at(char *out, size_t len, bool road_is_array, size_t k,
                            const char *member, size_t j)
{
    if (road_is_array)
        snprintf(out, len, "/irregularity/%zu/%s/%zu", k, member, j);
    else
        snprintf(out, len, "/irregularity/%s/%zu", member, j);
}

void pointer_field(enum ph_field field, const size_t index[2],
                   bool road_is_array, char *out, size_t len)
{
    size_t i = index[0], j = index[1];
    const char *fixed = NULL;

    out[0] = '\0';
    switch (field) {
    case PH_FIELD_NONE:
        return;
    case PH_FIELD_ROOT:
        fixed = "";
        break;
    case PH_FIELD_VEHICLE:
        fixed = "/vehicle";
        break;
    case PH_FIELD_VEHICLE_MASS:
        fixed = "/vehicle/mass";
        break;
    case PH_FIELD_VEHICLE_PITCH_INERTIA:
        fixed = "/vehicle/pitch_inertia";
        break;
    case PH_FIELD_VEHICLE_SPRUNG_MASS:
        fixed = "/vehicle/sprung_mass";
        break;
    case PH_FIELD_VEHICLE_UNSPRUNG_MASS:
        fixed = "/vehicle/unsprung_mass";
        break;
    case PH_FIELD_VEHICLE_SUSPENSION_STIFFNESS:
        fixed = "/vehicle/suspension_stiffness";
        break;
    case PH_FIELD_VEHICLE_TIRE_STIFFNESS:
        fixed = "/vehicle/tire_stiffness";
        break;
    case PH_FIELD_VEHICLE_SUSPENSION_DAMPING:
        fixed = "/vehicle/suspension_damping";
        break;
    case PH_FIELD_VEHICLE_TIRE_DAMPING:
        fixed = "/vehicle/tire_damping";
        break;
    case PH_FIELD_VEHICLE_AXLES:
        fixed = "/vehicle/axles";
        break;
    case PH_FIELD_AXLE_POSITION:
        snprintf(out, len, "/vehicle/axles/%zu/position", i);
        return;
    case PH_FIELD_AXLE_UNSPRUNG_MASS:
        snprintf(out, len, "/vehicle/axles/%zu/unsprung_mass", i);
        return;
    case PH_FIELD_AXLE_SUSPENSION_STIFFNESS:
        snprintf(out, len, "/vehicle/axles/%zu/suspension_stiffness", i);
        return;
    case PH_FIELD_AXLE_TIRE_STIFFNESS:
        snprintf(out, len, "/vehicle/axles/%zu/tire_stiffness", i);
        return;
    case PH_FIELD_AXLE_SUSPENSION_DAMPING:
        snprintf(out, len, "/vehicle/axles/%zu/suspension_damping", i);
        return;
    case PH_FIELD_AXLE_TIRE_DAMPING:
        snprintf(out, len, "/vehicle/axles/%zu/tire_damping", i);
        return;
    case PH_FIELD_VEHICLE_FREE_STIFFNESS:
        fixed = "/vehicle/free_stiffness";
        break;
    case PH_FIELD_VEHICLE_FREE_DAMPING:
        fixed = "/vehicle/free_damping";
        break;
    case PH_FIELD_VEHICLE_SENSOR:
        fixed = "/vehicle/sensor";
        break;
    case PH_FIELD_VEHICLE_CONTACT_STIFFNESS:
        fixed = "/vehicle/contact_stiffness";
        break;
    case PH_FIELD_VEHICLE_CONTACT_DAMPING:
        fixed = "/vehicle/contact_damping";
        break;
    case PH_FIELD_VEHICLE_CONTACT_POSITIONS:
        fixed = "/vehicle/contact_positions";
        break;
    case PH_FIELD_VEHICLE_CONTACT_POSITION:
        snprintf(out, len, "/vehicle/contact_positions/%zu", i);
        return;
    case PH_FIELD_VEHICLE_GRAVITY_DOFS:
        fixed = "/vehicle/gravity_dofs";
        break;
    case PH_FIELD_IRREGULARITY_OFFSET:
        irregularity(out, len, road_is_array, i, "offset");
        return;
    case PH_FIELD_IRREGULARITY_DEPTH:
        irregularity(out, len, road_is_array, i, "depth");
        return;
    case PH_FIELD_IRREGULARITY_WIDTH:
        irregularity(out, len, road_is_array, i, "width");
        return;
    case PH_FIELD_IRREGULARITY_X:
        irregularity(out, len, road_is_array, i, "x");
        return;
    case PH_FIELD_IRREGULARITY_X_AT:
        irregularity_at(out, len, road_is_array, i, "x", j);
        return;
    case PH_FIELD_IRREGULARITY_ELEVATION:
        irregularity(out, len, road_is_array, i, "elevation");
        return;
    case PH_FIELD_IRREGULARITY_ELEVATION_AT:
        irregularity_at(out, len, road_is_array, i, "elevation", j);
        return;
    case PH_FIELD_CURVES:
        fixed = "/curves";
        break;
    case PH_FIELD_CURVES_B_OVER_V:
        fixed = "/curves/b_over_v";
        break;
    case PH_FIELD_SPEED:
        fixed = "/speed";
        break;
    case PH_FIELD_SAMPLE_RATE:
        fixed = "/sample_rate";
        break;
    case PH_FIELD_BRIDGE:
        fixed = "/bridge";
        break;
    case PH_FIELD_BRIDGE_SPAN:
        fixed = "/bridge/span";
        break;
    case PH_FIELD_BRIDGE_MASS_PER_LENGTH:
        fixed = "/bridge/mass_per_length";
        break;
    case PH_FIELD_BRIDGE_FREQUENCY_HZ:
        fixed = "/bridge/frequency_hz";
        break;
    case PH_FIELD_BRIDGE_FLEXURAL_RIGIDITY:
        fixed = "/bridge/flexural_rigidity";
        break;
    case PH_FIELD_BRIDGE_DAMPING_RATIO:
        fixed = "/bridge/damping_ratio";
        break;
    case PH_FIELD_BRIDGE_MODES:
        fixed = "/bridge/modes";
        break;
    case PH_FIELD_BRIDGE_START:
        fixed = "/bridge/start";
        break;
    case PH_FIELD_BRIDGE_AFTER:
        fixed = "/bridge/after";
        break;
    case PH_FIELD_BRIDGE_SAMPLE_RATE:
        fixed = "/bridge/sample_rate";
        break;
    case PH_FIELD_BRIDGE_BAND:
        fixed = "/bridge/band";
        break;
    /* The articulated model's own members. */
    case PH_FIELD_VEHICLE_TRACTOR_MASS:
        fixed = "/vehicle/tractor/mass";
        break;
    case PH_FIELD_VEHICLE_TRACTOR_PITCH_INERTIA:
        fixed = "/vehicle/tractor/pitch_inertia";
        break;
    case PH_FIELD_VEHICLE_TRAILER_MASS:
        fixed = "/vehicle/trailer/mass";
        break;
    case PH_FIELD_VEHICLE_TRAILER_PITCH_INERTIA:
        fixed = "/vehicle/trailer/pitch_inertia";
        break;
    case PH_FIELD_VEHICLE_KINGPIN_TRACTOR_POSITION:
        fixed = "/vehicle/kingpin/tractor_position";
        break;
    case PH_FIELD_VEHICLE_KINGPIN_TRAILER_POSITION:
        fixed = "/vehicle/kingpin/trailer_position";
        break;
    case PH_FIELD_AXLE_BODY:
        snprintf(out, len, "/vehicle/axles/%zu/body", i);
        return;
    }
    if (fixed != NULL)
        snprintf(out, len, "%s", fixed);
}

void pointer_resolve(struct ph_problem *pb, bool road_is_array)
{
    for (size_t k = 0; k < pb->nerrors; k++) {
        struct ph_problem_item *it = &pb->items[k];

        if (it->field == PH_FIELD_NONE)
            continue;
        pointer_field(it->field, it->index, road_is_array, it->pointer,
                      sizeof(it->pointer));
        it->field = PH_FIELD_NONE;
    }
    if (pb->detail_item != 0) {
        const struct ph_problem_item *it = &pb->items[pb->detail_item - 1];

        /* error_fail's detail: "pointer: message", or the message alone at
         * the root. */
        if (it->pointer[0] != '\0')
            snprintf(pb->detail, sizeof(pb->detail), "%s: %s", it->pointer,
                     it->message);
        pb->detail_item = 0;
    }
}

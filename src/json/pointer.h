/*
 * pointer: the JSON layer's reading of the engine's faults.  The engine names
 * a request member as data (enum ph_field and indices, include/potholed/
 * error.h); this writes the RFC 6901 JSON Pointer of that member into the
 * problem item, so that every pointer text lives in src/json.
 */
#ifndef POTHOLED_JSON_POINTER_H
#define POTHOLED_JSON_POINTER_H

#include <stdbool.h>

#include "potholed/error.h"

/*
 * Writes the pointer of every item of *pb (borrowed) that names a field and
 * marks it resolved (field = PH_FIELD_NONE); an item without a field is left
 * alone, so calling it again changes nothing.  The detail, when error_fault
 * set it, gets its "pointer: " prefix.  road_is_array: the request gave its
 * irregularities as a JSON array, so their members are
 * "/irregularity/k/...", not "/irregularity/...".
 */
void pointer_resolve(struct ph_problem *pb, bool road_is_array);

/*
 * The pointer of one request member, field with its indices (as in struct
 * ph_problem_item and struct ph_warning), into out (len bytes, cut to fit):
 * "" for PH_FIELD_NONE and PH_FIELD_ROOT alike.  road_is_array as above.
 */
void pointer_field(enum ph_field field, const size_t index[2],
                   bool road_is_array, char *out, size_t len);

#endif

/*
 * warning: the fixed-capacity list of warnings (include/potholed/warning.h).
 */
#include "potholed/warning.h"

#include "engine/internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>

void warnings_add(struct ph_warnings *list, const struct ph_warning *w,
                  const char *fmt, ...)
{
    struct ph_warning *it;
    va_list ap;

    if (list->count >= list->cap) {
        list->dropped++;
        return;
    }
    it = &list->items[list->count++];
    *it = *w;
    va_start(ap, fmt);
    vsnprintf(it->message, sizeof(it->message), fmt, ap);
    va_end(ap);
}

void warnings_common(const struct ph_modal *md, const struct ph_road *road,
                     double speed, struct ph_warnings *out)
{
    for (size_t i = 0; i < md->warnings.count; i++)
        warnings_add(out, &md->warnings.items[i], "%s",
                     md->warnings.items[i].message);
    for (size_t k = 0; k < road->count; k++) {
        const struct ph_irregularity *irr = &road->items[k];
        struct ph_warning w = {.code = PH_W_DEPTH, .index = {k, 0}};

        if (irr->shape != PH_SHAPE_PROFILE) {
            if (!(fabs(irr->depth) > PH_PLAUSIBLE_MAX_DEPTH))
                continue;
            w.field = PH_FIELD_IRREGULARITY_DEPTH;
            w.value = irr->depth;
            warnings_add(out, &w,
                         "irregularity %zu is %.6g m deep, more than %g m: "
                         "check the units: depths in m",
                         k + 1, fabs(irr->depth), PH_PLAUSIBLE_MAX_DEPTH);
        } else {
            size_t at = 0;

            for (size_t i = 1; i < irr->npoints; i++)
                if (fabs(irr->r[i]) > fabs(irr->r[at]))
                    at = i;
            if (!(fabs(irr->r[at]) > PH_PLAUSIBLE_MAX_DEPTH))
                continue;
            w.field = PH_FIELD_IRREGULARITY_ELEVATION_AT;
            w.index[1] = at;
            w.value = irr->r[at];
            warnings_add(out, &w,
                         "irregularity %zu has an elevation of %.6g m at "
                         "sample %zu, more than %g m: check the units: "
                         "elevations in m",
                         k + 1, irr->r[at], at + 1, PH_PLAUSIBLE_MAX_DEPTH);
        }
    }
    if (speed > PH_PLAUSIBLE_MAX_SPEED) {
        struct ph_warning w = {
            .code = PH_W_SPEED, .field = PH_FIELD_SPEED, .value = speed};

        warnings_add(out, &w,
                     "a speed of %.6g m/s (%.4g km/h) is above %g m/s: "
                     "check the units: speed is in m/s",
                     speed, speed * 3.6, PH_PLAUSIBLE_MAX_SPEED);
    }
}

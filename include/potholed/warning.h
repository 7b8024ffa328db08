/*
 * warning: what an answer tells besides its numbers, for a person and for a
 * program (docs/model.md sections 4 and 5): a tyre that leaves the road
 * (after the passage, during it, or at a sample of a time history), a tyre
 * that barely touches it, and inputs that look like a unit slip.
 *
 * A warning never refuses a request (the answer is 200).  Its message is a
 * sentence for a person, in which contacts, modes and harmonics count from
 * 1 ("contact 1" is the first contact); its other members are for
 * programs, and index arrays from 0.  The JSON layer names each code
 * (json/encode.c).
 */
#ifndef POTHOLED_WARNING_H
#define POTHOLED_WARNING_H

#include <stdbool.h>
#include <stddef.h>

#include "potholed/error.h"

/* X(code): every warning the engine gives. */
#define PH_WARNING_MAP(X)                                                      \
    X(PH_W_LIFT_OFF_AFTER)   /* after the passage: bound above static load */  \
    X(PH_W_LIFT_OFF_DURING)  /* during the passage: total load below 0     */  \
    X(PH_W_LIFT_OFF)         /* a time history: total load below 0         */  \
    X(PH_W_BARELY_TOUCHES)   /* a static load within 1e-9 W of 0           */  \
    X(PH_W_FREQUENCY_LOW)    /* a natural frequency below 0.3 Hz           */  \
    X(PH_W_FREQUENCY_HIGH)   /* a natural frequency above 50 Hz            */  \
    X(PH_W_DEPTH)            /* a depth or height above 0.3 m              */  \
    X(PH_W_SPEED)            /* a speed above 60 m/s                       */  \
    X(PH_W_AXLE_DISTANCE)    /* an axle over 20 m from its body's centre   */  \
    X(PH_W_BRIDGE_RESONANCE) /* a bridge mode near a vehicle harmonic, and */  \
                             /* the vehicle over 5 % of the span's mass    */

enum ph_warning_code {
#define PH_WARNING_ENUM(code) code,
    PH_WARNING_MAP(PH_WARNING_ENUM)
#undef PH_WARNING_ENUM
};

/* The plausibility limits of the warnings above. */
#define PH_PLAUSIBLE_MIN_HZ       0.3
#define PH_PLAUSIBLE_MAX_HZ       50.0
#define PH_PLAUSIBLE_MAX_DEPTH    0.3  /* m */
#define PH_PLAUSIBLE_MAX_SPEED    60.0 /* m/s */
#define PH_PLAUSIBLE_MAX_DISTANCE 20.0 /* m */

#define PH_WARNING_LEN 240

struct ph_warning {
    enum ph_warning_code code;
    bool has_contact;
    size_t contact; /* 0-based, when has_contact             */
    /* The request member it concerns (the JSON layer writes its JSON
     * Pointer), or PH_FIELD_NONE; index as in struct ph_problem_item. */
    enum ph_field field;
    size_t index[2];
    bool has_time;
    double time;  /* s: the first instant, when has_time   */
    double value; /* the quantity the message names: N, Hz, m or m/s */
    char message[PH_WARNING_LEN]; /* for a person, counting from 1 */
};

/*
 * A list of warnings with a fixed capacity.  warnings_add copies w in, or
 * counts it dropped when the list is full (a list never grows: its
 * capacity is set with its owner's allocation).
 */
struct ph_warnings {
    size_t count, cap, dropped;
    struct ph_warning *items; /* cap, owned by whoever owns the list */
};

/*
 * Appends a copy of *w (its code, contact, field, time and value) with the
 * message formatted printf-style, or counts it in list->dropped when the
 * list is full.  Cannot fail otherwise.
 */
void warnings_add(struct ph_warnings *list, const struct ph_warning *w,
                  const char *fmt, ...) __attribute__((format(printf, 3, 4)));

#endif

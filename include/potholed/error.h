/*
 * error: the one list of potholed's error codes, and the problem document
 * (RFC 9457) that carries one to a client.
 *
 * Every failure a caller can see is a code from PH_ERROR_MAP.  The map gives
 * each its HTTP status, its problem type (a relative URI, /problems/<slug>)
 * and its title; the command line exits 2 for a 4xx code and 1 for a 5xx.
 * A struct ph_problem adds the detail and the items at fault.  The engine
 * names a request member as data (enum ph_field and up to two indices, with
 * error_fault); only the JSON layer turns that into a JSON Pointer
 * (src/json/pointer.c) and fills the item's pointer.  It lives on the
 * caller's stack: no function here allocates.
 */
#ifndef POTHOLED_ERROR_H
#define POTHOLED_ERROR_H

#include <stddef.h>

/* X(code, HTTP status, slug, title) */
#define PH_ERROR_MAP(X)                                                        \
    X(PH_OK, 200, "ok", "OK")                                                  \
    X(PH_E_JSON_SYNTAX, 400, "malformed-json", "Malformed JSON")               \
    X(PH_E_BAD_REQUEST, 400, "bad-request", "Bad request")                     \
    X(PH_E_UNAUTHORIZED, 401, "unauthorized", "Unauthorized")                  \
    X(PH_E_NOT_FOUND, 404, "not-found", "Not found")                           \
    X(PH_E_UNKNOWN_VEHICLE, 404, "unknown-vehicle",                            \
      "Vehicle not in the cache")                                              \
    X(PH_E_METHOD, 405, "method-not-allowed", "Method not allowed")            \
    X(PH_E_NOT_ACCEPTABLE, 406, "not-acceptable", "Not acceptable")            \
    X(PH_E_TOO_LARGE, 413, "body-too-large", "Request body too large")         \
    X(PH_E_MEDIA_TYPE, 415, "unsupported-media-type",                          \
      "Unsupported media type")                                                \
    X(PH_E_INVALID, 422, "invalid-request", "Invalid request")                 \
    X(PH_E_NOT_SYMMETRIC, 422, "not-symmetric", "Matrix is not symmetric")     \
    X(PH_E_MASS_NOT_SPD, 422, "mass-not-positive-definite",                    \
      "Mass matrix is not positive definite")                                  \
    X(PH_E_STIFFNESS_NOT_SPD, 422, "stiffness-not-positive-definite",          \
      "Supported stiffness is not positive definite")                          \
    X(PH_E_DIMENSION, 422, "dimension-mismatch", "Dimensions disagree")        \
    X(PH_E_LIMIT, 422, "limit-exceeded", "Request exceeds a limit")            \
    X(PH_E_ILL_CONDITIONED, 422, "ill-conditioned",                            \
      "Damped modes are ill-conditioned")                                      \
    X(PH_E_DRAINING, 503, "draining", "Service is shutting down")              \
    X(PH_E_OVERLOADED, 503, "overloaded", "Service is overloaded")             \
    X(PH_E_NO_CONVERGENCE, 500, "no-convergence",                              \
      "Eigensolver did not converge")                                          \
    X(PH_E_NOMEM, 500, "out-of-memory", "Out of memory")                       \
    X(PH_E_INTERNAL, 500, "internal-error", "Internal error")

typedef enum {
#define PH_ERROR_ENUM(code, status, slug, title) code,
    PH_ERROR_MAP(PH_ERROR_ENUM)
#undef PH_ERROR_ENUM
} ph_status;

/* HTTP status of a code (200 for PH_OK).  The map is data the JSON and
 * HTTP layers read; the engine itself never looks at it. */
int error_http_status(ph_status code);
/* Problem type slug and title of a code: static strings, never NULL. */
const char *error_slug(ph_status code);
const char *error_title(ph_status code);

/*
 * The request members the engine can name: X(field, number of indices).  An
 * index is the position in the member's array (axle, contact, irregularity,
 * profile sample); the JSON layer renders the pointer.  PH_FIELD_NONE (0)
 * names nothing: an item with it carries a pointer written by the JSON layer,
 * or none.  PH_FIELD_ROOT is the request document itself.
 */
#define PH_FIELD_MAP(X)                                                        \
    X(PH_FIELD_NONE, 0)                                                        \
    X(PH_FIELD_ROOT, 0)                                                        \
    X(PH_FIELD_VEHICLE, 0)                                                     \
    X(PH_FIELD_VEHICLE_MASS, 0)                                                \
    X(PH_FIELD_VEHICLE_PITCH_INERTIA, 0)                                       \
    X(PH_FIELD_VEHICLE_SPRUNG_MASS, 0)                                         \
    X(PH_FIELD_VEHICLE_UNSPRUNG_MASS, 0)                                       \
    X(PH_FIELD_VEHICLE_SUSPENSION_STIFFNESS, 0)                                \
    X(PH_FIELD_VEHICLE_TIRE_STIFFNESS, 0)                                      \
    X(PH_FIELD_VEHICLE_SUSPENSION_DAMPING, 0)                                  \
    X(PH_FIELD_VEHICLE_TIRE_DAMPING, 0)                                        \
    X(PH_FIELD_VEHICLE_AXLES, 0)                                               \
    X(PH_FIELD_AXLE_POSITION, 1)                                               \
    X(PH_FIELD_AXLE_UNSPRUNG_MASS, 1)                                          \
    X(PH_FIELD_AXLE_SUSPENSION_STIFFNESS, 1)                                   \
    X(PH_FIELD_AXLE_TIRE_STIFFNESS, 1)                                         \
    X(PH_FIELD_AXLE_SUSPENSION_DAMPING, 1)                                     \
    X(PH_FIELD_AXLE_TIRE_DAMPING, 1)                                           \
    X(PH_FIELD_VEHICLE_FREE_STIFFNESS, 0)                                      \
    X(PH_FIELD_VEHICLE_FREE_DAMPING, 0)                                        \
    X(PH_FIELD_VEHICLE_SENSOR, 0)                                              \
    X(PH_FIELD_VEHICLE_CONTACT_STIFFNESS, 0)                                   \
    X(PH_FIELD_VEHICLE_CONTACT_DAMPING, 0)                                     \
    X(PH_FIELD_VEHICLE_CONTACT_POSITIONS, 0)                                   \
    X(PH_FIELD_VEHICLE_CONTACT_POSITION, 1)                                    \
    X(PH_FIELD_VEHICLE_GRAVITY_DOFS, 0)                                        \
    X(PH_FIELD_IRREGULARITY_OFFSET, 1)                                         \
    X(PH_FIELD_IRREGULARITY_DEPTH, 1)                                          \
    X(PH_FIELD_IRREGULARITY_WIDTH, 1)                                          \
    X(PH_FIELD_IRREGULARITY_X, 1)                                              \
    X(PH_FIELD_IRREGULARITY_X_AT, 2)                                           \
    X(PH_FIELD_IRREGULARITY_ELEVATION, 1)                                      \
    X(PH_FIELD_IRREGULARITY_ELEVATION_AT, 2)                                   \
    X(PH_FIELD_CURVES, 0)                                                      \
    X(PH_FIELD_CURVES_B_OVER_V, 0)                                             \
    X(PH_FIELD_SPEED, 0)                                                       \
    X(PH_FIELD_SAMPLE_RATE, 0)                                                 \
    X(PH_FIELD_BRIDGE, 0)                                                      \
    X(PH_FIELD_BRIDGE_SPAN, 0)                                                 \
    X(PH_FIELD_BRIDGE_MASS_PER_LENGTH, 0)                                      \
    X(PH_FIELD_BRIDGE_FREQUENCY_HZ, 0)                                         \
    X(PH_FIELD_BRIDGE_FLEXURAL_RIGIDITY, 0)                                    \
    X(PH_FIELD_BRIDGE_DAMPING_RATIO, 0)                                        \
    X(PH_FIELD_BRIDGE_MODES, 0)                                                \
    X(PH_FIELD_BRIDGE_START, 0)                                                \
    X(PH_FIELD_BRIDGE_AFTER, 0)                                                \
    X(PH_FIELD_BRIDGE_SAMPLE_RATE, 0)                                          \
    X(PH_FIELD_BRIDGE_BAND, 0)                                                 \
    X(PH_FIELD_VEHICLE_TRACTOR_MASS, 0)                                        \
    X(PH_FIELD_VEHICLE_TRACTOR_PITCH_INERTIA, 0)                               \
    X(PH_FIELD_VEHICLE_TRAILER_MASS, 0)                                        \
    X(PH_FIELD_VEHICLE_TRAILER_PITCH_INERTIA, 0)                               \
    X(PH_FIELD_VEHICLE_KINGPIN_TRACTOR_POSITION, 0)                            \
    X(PH_FIELD_VEHICLE_KINGPIN_TRAILER_POSITION, 0)                            \
    X(PH_FIELD_AXLE_BODY, 1)

enum ph_field {
#define PH_FIELD_ENUM(field, nindex) field,
    PH_FIELD_MAP(PH_FIELD_ENUM)
#undef PH_FIELD_ENUM
};

#define PH_PROBLEM_MAX_ERRORS  16
#define PH_PROBLEM_POINTER_LEN 128
#define PH_PROBLEM_MESSAGE_LEN 200
#define PH_PROBLEM_DETAIL_LEN  256

struct ph_problem_item {
    enum ph_field field; /* the member at fault, PH_FIELD_NONE once resolved */
    size_t index[2];     /* its indices, as many as the field has            */
    char pointer[PH_PROBLEM_POINTER_LEN]; /* JSON Pointer ("" is the root):
                                             only the JSON layer fills it   */
    char message[PH_PROBLEM_MESSAGE_LEN];
};

struct ph_problem {
    ph_status code;                     /* PH_OK while nothing failed  */
    char detail[PH_PROBLEM_DETAIL_LEN]; /* one sentence for a person   */
    size_t nerrors;                     /* items[0..nerrors-1] are set */
    size_t dropped;                     /* items past the maximum      */
    size_t detail_item; /* 1 + the item whose pointer the detail still
                           lacks (set by error_fault), 0 when none     */
    struct ph_problem_item items[PH_PROBLEM_MAX_ERRORS];
};

/* Empties *pb (borrowed): code PH_OK, no detail, no items. */
void error_problem_init(struct ph_problem *pb);

/*
 * Records a failure at a JSON Pointer (the JSON layer's own, free-form; the
 * engine uses error_fault): the first code recorded wins (later ones only add
 * items), the detail is set when empty, and an item (pointer, message) is added
 * when pointer is not NULL.  Returns the problem's code, so that a function can
 * `return error_fail(pb, PH_E_INVALID, ptr, "must be > 0");`.
 * Messages longer than the buffers are truncated, never overflowed.
 */
ph_status error_fail(struct ph_problem *pb, ph_status code, const char *pointer,
                     const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

/*
 * Records a failure at a request member named as data: like error_fail (the
 * first code wins, the detail is set when empty, returns the problem's code),
 * but the item carries field and its indices i, j (0 when unused) and an
 * empty pointer, which the JSON layer writes later; the detail gets its
 * "pointer: " prefix then.  PH_FIELD_NONE adds no item (error_fail's NULL).
 */
ph_status error_fault(struct ph_problem *pb, ph_status code,
                      enum ph_field field, size_t i, size_t j, const char *fmt,
                      ...) __attribute__((format(printf, 6, 7)));

/* Sets the detail sentence (overwriting it; a pending error_fault prefix
 * is dropped). */
void error_detail(struct ph_problem *pb, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

#endif

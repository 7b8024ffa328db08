/*
 * error: the one list of potholed's error codes, and the problem document
 * (RFC 9457) that carries one to a client.
 *
 * Every failure a caller can see is a code from PH_ERROR_MAP.  The map gives
 * each its HTTP status, its problem type (a relative URI, /problems/<slug>)
 * and its title; the command line exits 2 for a 4xx code and 1 for a 5xx.
 * A struct ph_problem adds the detail and the JSON Pointers of the members at
 * fault.  It lives on the caller's stack: no function here allocates.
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
    X(PH_E_NO_CONVERGENCE, 500, "no-convergence",                              \
      "Eigensolver did not converge")                                          \
    X(PH_E_NOMEM, 500, "out-of-memory", "Out of memory")                       \
    X(PH_E_INTERNAL, 500, "internal-error", "Internal error")

typedef enum {
#define PH_ERROR_ENUM(code, status, slug, title) code,
    PH_ERROR_MAP(PH_ERROR_ENUM)
#undef PH_ERROR_ENUM
} ph_status;

/* HTTP status of a code (200 for PH_OK). */
int error_http_status(ph_status code);
/* Problem type slug and title of a code: static strings, never NULL. */
const char *error_slug(ph_status code);
const char *error_title(ph_status code);

#define PH_PROBLEM_MAX_ERRORS  16
#define PH_PROBLEM_POINTER_LEN 128
#define PH_PROBLEM_MESSAGE_LEN 200
#define PH_PROBLEM_DETAIL_LEN  256

struct ph_problem_item {
    char pointer[PH_PROBLEM_POINTER_LEN]; /* JSON Pointer, "" is the root */
    char message[PH_PROBLEM_MESSAGE_LEN];
};

struct ph_problem {
    ph_status code;                     /* PH_OK while nothing failed  */
    char detail[PH_PROBLEM_DETAIL_LEN]; /* one sentence for a person   */
    size_t nerrors;                     /* items[0..nerrors-1] are set */
    size_t dropped;                     /* items past the maximum      */
    struct ph_problem_item items[PH_PROBLEM_MAX_ERRORS];
};

void error_problem_init(struct ph_problem *pb);

/*
 * Records a failure: the first code recorded wins (later ones only add items),
 * the detail is set when empty, and an item (pointer, message) is added when
 * pointer is not NULL.  Returns the problem's code, so that a function can
 * `return error_fail(pb, PH_E_INVALID, "/speed", "must be > 0");`.
 * Messages longer than the buffers are truncated, never overflowed.
 */
ph_status error_fail(struct ph_problem *pb, ph_status code, const char *pointer,
                     const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

/* Sets the detail sentence (overwriting it). */
void error_detail(struct ph_problem *pb, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

#endif

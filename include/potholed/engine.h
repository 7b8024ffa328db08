/*
 * engine: the engine's whole API, the one path from a decoded request to a
 * result, shared by the command line and the daemon: validation of the
 * vehicle, its modal decomposition, the cost bound, the coefficients and the
 * time history.  The headers it includes are the rest of that API.
 *
 * The engine is pure C on LAPACKE and libm (and the SHA-256 of
 * pipeline/hash.h for the vehicle id): no JSON, no HTTP, no logging, no
 * global state.  A failure is data: a ph_status code, and in the struct
 * ph_problem the caller passes (borrowed, on its stack) the fault's field
 * (enum ph_field), its indices and a message (error.h); the JSON layer
 * writes the pointers and the documents.
 *
 * Ownership, everywhere in include/potholed: a pointer argument is
 * borrowed for the call unless the comment says otherwise; "fills *out
 * (owned by the caller)" means the caller releases it with the named free
 * function; on failure an output is left zeroed (or NULL) with nothing
 * allocated, so the free functions are safe on it either way.
 */
#ifndef POTHOLED_ENGINE_H
#define POTHOLED_ENGINE_H

#include <stdbool.h>

#include "potholed/coefficients.h"
#include "potholed/error.h"
#include "potholed/irregularity.h"
#include "potholed/modal.h"
#include "potholed/reduction.h"
#include "potholed/simulate.h"
#include "potholed/vehicle.h"

/* Limits on what one request may ask (docs/operations.md, "Limits"). */
struct ph_limits {
    size_t max_dofs;           /* n, default 200                       */
    size_t max_contacts;       /* m, default 64                        */
    size_t max_points;         /* points of one curve grid, 100000     */
    size_t max_profile_points; /* samples of one profile, 100000       */
    size_t max_irregularities; /* items of one road, 1000              */
    double max_curve_values;   /* numbers in all curves, 2e6           */
    double max_work;           /* coefficients_cost, 5e6 (docs/operations.md) */
};

/* Fills *lim with the defaults above (the daemon's and the command line's
 * when no option changes them).  Cannot fail. */
void engine_default_limits(struct ph_limits *lim);

/* A vehicle's id: the hex digits of its content hash (the pipeline's
 * SHA-256), without the NUL. */
#define PH_VEHICLE_ID_LEN 64

/* A decoded compute or simulate request.  It owns its vehicle and road:
 * engine_request_free releases them. */
struct ph_request {
    bool has_vehicle; /* else vehicle_id names a cached one */
    struct ph_vehicle vehicle;
    char vehicle_id[PH_VEHICLE_ID_LEN + 1];
    struct ph_road road;
    struct ph_query query;
    struct ph_sim_query sim; /* a simulate request's (speed too) */
    /* "reduction" of a compute request (want false when absent). */
    struct ph_reduction_query reduction;
};

/* Frees the vehicle and road *req owns and zeroes it; safe on a zeroed
 * struct. */
void engine_request_free(struct ph_request *req);

/*
 * Validates the vehicle and decomposes it (a damped vehicle by its damping
 * method too: md->damped).  Returns PH_OK with *md filled (owned by the
 * caller: modal_free), or the failure's code with the fault in *pb (nothing
 * allocated, *md zeroed).  v is borrowed and not changed.  The vehicle_id
 * is the pipeline's (pipeline_decompose hashes and decomposes).
 */
ph_status engine_validate_decompose(const struct ph_vehicle *v,
                                    struct ph_modal *md, struct ph_problem *pb);

/*
 * Refuses (PH_E_LIMIT, at PH_FIELD_CURVES or PH_FIELD_ROOT) a request whose
 * curves or work would exceed the limits, for a vehicle of n DOFs and m
 * contacts; checked before any work.  Returns PH_OK or PH_E_LIMIT; allocates
 * nothing, req and lim are borrowed.
 * When the request carries its vehicle and that vehicle is damped, the
 * work counts 2n decaying modes and the exact decomposition
 * (damping_decompose_cost).
 */
ph_status engine_check_cost(size_t n, size_t m, const struct ph_request *req,
                            const struct ph_limits *lim, struct ph_problem *pb);

/*
 * Refuses (PH_E_LIMIT, at PH_FIELD_ROOT) a vehicle whose decomposition alone
 * would exceed --max-work (a damped vehicle by the exact method: (2n)^3);
 * for POST /vehicles, which has no other cost.  Returns PH_OK or
 * PH_E_LIMIT; allocates nothing.
 */
ph_status engine_check_vehicle(const struct ph_vehicle *v,
                               const struct ph_limits *lim,
                               struct ph_problem *pb);

/*
 * engine_check_cost, then coefficients_compute on md (borrowed, not
 * changed: a cached decomposition is shared), and when req asks for one
 * the reduction for its bridge (reduction_compute, into out->reduction).
 * Returns PH_OK with *out filled (owned by the caller: coefficients_free), or
 * the failure's code (PH_E_LIMIT also when the result overflows) with *out
 * zeroed.
 */
ph_status engine_compute(const struct ph_modal *md,
                         const struct ph_request *req,
                         const struct ph_limits *lim, struct ph_result *out,
                         struct ph_problem *pb);

/*
 * Refuses (PH_E_LIMIT) a time history of more than PH_MAX_SAMPLES numbers
 * (samples x contacts, at PH_FIELD_SAMPLE_RATE) or more work than
 * --max-work (simulate_cost, and the decomposition of a damped vehicle the
 * request carries, at PH_FIELD_ROOT), for a vehicle of n DOFs and m
 * contacts; before any work.  Returns PH_OK or PH_E_LIMIT; allocates
 * nothing.
 */
ph_status engine_check_simulate(size_t n, size_t m,
                                const struct ph_request *req,
                                const struct ph_limits *lim,
                                struct ph_problem *pb);

/*
 * engine_check_simulate for md's decaying modes, then simulate_run (md
 * borrowed, not changed).  Returns PH_OK with *out filled (owned by the
 * caller: simulate_free), or the failure's code (PH_E_LIMIT also when the
 * forces overflow) with *out zeroed.
 */
ph_status engine_simulate(const struct ph_modal *md,
                          const struct ph_request *req,
                          const struct ph_limits *lim,
                          struct ph_sim_result *out, struct ph_problem *pb);

/*
 * The work engine_check_cost weighs for a request carrying its vehicle
 * (req->has_vehicle) of n DOFs and m contacts, in --max-work's unit: the
 * coefficients, the passage's lift-off check, the decomposition of a
 * damped vehicle, plus n^3 for the undamped decomposition (dsygv), which a
 * single request leaves out (its vehicle is often cached) and a parameter
 * study, which decomposes one vehicle per value, must count.  Pure.
 */
double engine_request_work(size_t n, size_t m, const struct ph_request *req);

#endif

/*
 * pipeline: the one path of a request document through potholed, shared by
 * the command line and every handler:
 *
 *   decode -> cost check -> decomposition (from the cache, or validated,
 *   decomposed and cached) -> compute -> encode.
 *
 * The server and the command line are two thin doors onto it: the daemon
 * passes its cache and asks for the "cache" member of the answers; the
 * command line passes no cache.  Nothing here knows HTTP.
 */
#ifndef POTHOLED_PIPELINE_H
#define POTHOLED_PIPELINE_H

#include <stdbool.h>
#include <stddef.h>

#include "pipeline/cache.h"
#include "pipeline/hash.h"
#include "potholed/engine.h"

/* What a request document asks for. */
enum ph_job {
    PH_JOB_COEFFICIENTS, /* POST /coefficients, potholed compute  */
    PH_JOB_SIMULATE      /* POST /simulate, potholed simulate     */
};

struct ph_pipeline_in {
    enum ph_job job;
    const char *body; /* the request document (borrowed)            */
    size_t len;
    bool csv;                       /* answer text/csv, else JSON        */
    const struct ph_limits *limits; /* borrowed                        */
    /* The daemon's cache (borrowed), or NULL: then the document must
     * carry its vehicle, and the answer has no "cache" member. */
    struct ph_cache *cache;
};

struct ph_pipeline_out {
    char *body; /* the answer, new (the caller frees it); NULL on failure */
    size_t len;
    /* Set as soon as the vehicle is known (also when a later step fails):
     * "" or the vehicle_id, and "hit", "miss" or NULL. */
    char vehicle_id[PH_VEHICLE_ID_LEN + 1];
    const char *cache;
};

/*
 * Runs the document in->body through the pipeline.  Returns PH_OK with
 * out->body set, or the failure with pb filled and out->body NULL (out's
 * vehicle_id and cache may still be set).  A vehicle_id document needs a
 * cache: without one it is refused by the decoder.
 */
ph_status pipeline_run(const struct ph_pipeline_in *in,
                       struct ph_pipeline_out *out, struct ph_problem *pb);

/*
 * The decomposition of a decoded vehicle as a referenced entry (cache_unref
 * it): from cache on a hit (no validation, no LAPACK: the same bytes hash to
 * the same id), else validated, decomposed, its modal members encoded once,
 * and inserted into cache.  With cache NULL the entry is the caller's alone.
 * Sets *hit, and *kept (whether cache holds the entry now: false when it
 * has no cache, or the decomposition alone exceeds its byte bound).
 * Returns NULL with pb filled on failure.
 */
struct ph_cache_entry *pipeline_decomposition(struct ph_cache *cache,
                                              const struct ph_vehicle *v,
                                              bool *hit, bool *kept,
                                              struct ph_problem *pb);

/*
 * Hashes, validates and decomposes v (the damped part too): PH_OK with *md
 * filled (the caller owns it: modal_free) and id written, or the failure
 * (nothing allocated, *md zeroed, id untouched).
 */
ph_status pipeline_decompose(const struct ph_vehicle *v,
                             char id[PH_VEHICLE_ID_LEN + 1],
                             struct ph_modal *md, struct ph_problem *pb);

#endif

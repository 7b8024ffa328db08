/*
 * pipeline: the one path of a request document through potholed, shared by
 * the command line and every handler:
 *
 *   decode -> cost check -> decomposition (from the cache, or validated,
 *   decomposed and cached) -> compute -> encode.
 *
 * The server and the command line are two thin doors onto it: the daemon
 * passes its cache and asks for the "cache" member of the answers; the
 * command line passes no cache for one document, and a private one
 * (cache_private) for a batch, whose answers are then the same bytes as
 * without a cache.  Nothing here knows HTTP.
 *
 * A large answer can come back as a stream (json/stream.h) instead of a
 * text: the result itself, formatted as it is read, so that a client
 * reading slowly (or never) pins the result and a small buffer, not tens
 * of megabytes of text as well.  Everything that can be refused is
 * refused before a stream is handed out (decode, cost check,
 * decomposition, compute, and the literal part of the encoding); only the
 * curves' or forces' formatting is left, and it fails only on a number
 * that is not finite, which the engine never produces.
 */
#ifndef POTHOLED_PIPELINE_H
#define POTHOLED_PIPELINE_H

#include <stdbool.h>
#include <stddef.h>

#include "pipeline/cache.h"
#include "pipeline/hash.h"
#include "potholed/engine.h"
#include "json/stream.h"

/* What a request document asks for. */
enum ph_job {
    PH_JOB_COEFFICIENTS, /* POST /coefficients, potholed compute  */
    PH_JOB_SIMULATE,     /* POST /simulate, potholed simulate     */
    PH_JOB_BRIDGE,       /* POST /bridges, potholed bridge        */
    PH_JOB_STUDY         /* POST /studies, potholed study         */
};

/*
 * A request document decoded by pipeline_cheap for pipeline_run to take,
 * so that the daemon's inline path decodes a body once.  ready: rq holds
 * the decoded request (pipeline_run takes it and clears ready;
 * pipeline_prepared_free frees it otherwise).  Used on the thread that
 * decoded it.
 */
struct ph_prepared {
    bool ready;
    bool road_is_array;
    struct ph_request rq;
};

/* Frees what p holds, if anything (p may be NULL). */
void pipeline_prepared_free(struct ph_prepared *p);

struct ph_pipeline_in {
    enum ph_job job;
    const char *body; /* the request document (borrowed)            */
    size_t len;
    bool csv;                       /* answer text/csv, else JSON        */
    const struct ph_limits *limits; /* borrowed                        */
    /* The daemon's cache (borrowed), or NULL: then the document must
     * carry its vehicle, and the answer has no "cache" member. */
    struct ph_cache *cache;
    /* With a cache: use it for decompositions only, as the command line's
     * batches do.  A vehicle_id is then refused as without a cache, and the
     * answer has no "cache" member: the answer is byte for byte the one
     * without a cache. */
    bool cache_private;
    /* A request pipeline_cheap decoded from this body, or NULL (borrowed;
     * pipeline_run takes it when it is ready instead of decoding body). */
    struct ph_prepared *prepared;
    /* Answers whose size estimate (codec_response_size_hint and its
     * kin) passes this many bytes come back as out->stream; 0: never. */
    size_t stream_above;
};

struct ph_pipeline_out {
    /* The answer: either body, new (the caller frees it), len bytes; or,
     * when in->stream_above chose it, stream, new (stream_free), body
     * NULL and len 0.  Both NULL on failure. */
    char *body;
    size_t len;
    struct ph_stream *stream;
    /* The bytes the answer holds until it is sent and freed: len for a
     * body, stream_held_bytes for a stream (for memory accounting). */
    size_t held;
    /* Set as soon as the vehicle is known (also when a later step fails):
     * "" or the vehicle_id, and "hit", "miss" or NULL. */
    char vehicle_id[PH_VEHICLE_ID_LEN + 1];
    const char *cache;
};

/*
 * Runs the document in->body through the pipeline.  Returns PH_OK with
 * out->body or out->stream set, or the failure with pb filled and both
 * NULL (out's vehicle_id and cache may still be set).  A vehicle_id
 * document needs a cache: without one it is refused by the decoder.
 *
 * A stream owns the result and a reference to the vehicle's cache entry
 * (its modal members' text), released by stream_free; it may be read and
 * freed in another thread than this one's, once at a time.  When
 * stream_read ends with stream_failed, the answer's status and first
 * bytes are gone: the server cuts the connection (a truncated chunked
 * body), it cannot send a problem any more.
 */
ph_status pipeline_run(const struct ph_pipeline_in *in,
                       struct ph_pipeline_out *out, struct ph_problem *pb);

/*
 * Whether in's cache is the daemon's shared one: a vehicle_id is accepted
 * (looked up in it) and the answers carry the "cache" member.  False
 * without a cache and with a private one (in->cache_private), where the
 * cache only spares decompositions.  Pure.
 */
static inline bool pipeline_shared_cache(const struct ph_pipeline_in *in)
{
    return in->cache != NULL && !in->cache_private;
}

/*
 * Whether the document in->body is cheap: it decodes, its vehicle is
 * cached or has at most max_dofs degrees of freedom, and its cost check
 * passes with --max-work lowered to max_work.  For the daemon, which
 * computes a cheap request where it read it rather than hand it to its
 * pool.  A document that fails to decode, or is refused, is not cheap
 * (the pipeline refuses it properly later).  When it is cheap and keep
 * is not NULL, the decoded request is kept there (keep->ready) for
 * pipeline_run; else nothing allocated outlives the call.
 */
bool pipeline_cheap(const struct ph_pipeline_in *in, double max_work,
                    size_t max_dofs, struct ph_prepared *keep);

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

/*
 * The bridge job of pipeline_run and pipeline_cheap (bridge.c): decode,
 * the cost of the coefficients checked before any work, the
 * decomposition, the cost of the crossings (bridge_cost, once for the
 * request and once for each curve point) checked with it against
 * --max-work, the coefficients at the request's speed (the resonances,
 * the lift-off warnings), the crossings, encode.  The coupled
 * integration's steps are bounded by --max-work too (pipeline_bridge_steps).
 * pipeline_run calls it for PH_JOB_BRIDGE.  A bridge is never cheap
 * (pipeline_cheap): its cost needs the decomposition.
 */
ph_status pipeline_run_bridge(const struct ph_pipeline_in *in,
                              struct ph_pipeline_out *out,
                              struct ph_problem *pb);

/*
 * The coupled integration's steps --max-work pays for (bridge_step_cost a
 * step): the budget of all the crossings of a request together, each
 * given what the ones before it left (bridge_run's max_steps).  At least
 * 1.  Pure.
 */
size_t pipeline_bridge_steps(const struct ph_modal *md,
                             const struct ph_bridge *b, double max_work);

/*
 * The parameter-study job of pipeline_run (study.c; MATH.md section 9):
 * decode (one vehicle a value, codec_decode_study), the work of every
 * value (engine_request_work, the decomposition included) summed and
 * checked against --max-work before any is computed, then at each value
 * the decomposition through pipeline_decomposition (the cache serves a
 * repeated vehicle) and the coefficients, encode (never a stream: the
 * answer is bounded by --max-points values of the vehicle's modes).  A
 * value's fault has the detail "study value K (X): ..." and the
 * member's pointer.  out->vehicle_id stays "" (a study has many);
 * out->cache is "hit" when every value was cached.  A study is never
 * cheap (pipeline_cheap).
 */
ph_status pipeline_run_study(const struct ph_pipeline_in *in,
                             struct ph_pipeline_out *out,
                             struct ph_problem *pb);

#endif

/*
 * codec: the documents of potholed's contract (docs/api.md, openapi.yaml) and
 * the engine's structs, both ways.  Three files, one header, because every
 * handler uses all three: decode.c reads the request documents (over the
 * reader of read.h), encode.c writes the answers and problem.c the RFC
 * 9457 problem document (both with the writer of write.h).
 *
 * Decoding refuses what the contract does not name: unknown members, wrong
 * types, duplicate keys, non-finite numbers, sizes over the limits.  It
 * records every problem with the JSON Pointer of the member at fault and
 * returns its code (PH_E_JSON_SYNTAX for malformed JSON, with line and
 * column; PH_E_INVALID, PH_E_DIMENSION or PH_E_LIMIT otherwise).
 *
 * Encoding returns a new NUL-terminated string that the caller frees, or
 * NULL when a value cannot be written (a non-finite number would be one;
 * the engine never produces them) or memory runs out.  Numbers are written
 * in the shortest form that reads back as the same double (dtoa.h).
 */
#ifndef POTHOLED_CODEC_H
#define POTHOLED_CODEC_H

#include <stdbool.h>
#include <stddef.h>

#include "potholed/bridge.h"
#include "potholed/coefficients.h"
#include "potholed/engine.h"
#include "potholed/error.h"
#include "potholed/modal.h"

/*
 * A compute request document (docs/api.md).  With allow_vehicle_id the document
 * may name a cached vehicle by "vehicle_id" instead of giving "vehicle"
 * (the daemon); without, "vehicle" is required (the command line).  On
 * success *out is filled and owned by the caller (engine_request_free);
 * on failure it is zeroed.  The vehicle is built but not yet validated:
 * the pipeline does that (pipeline_decompose, pipeline_decomposition).
 */
ph_status codec_decode_request(const char *buf, size_t len,
                               const struct ph_limits *lim,
                               bool allow_vehicle_id, struct ph_request *out,
                               struct ph_problem *pb);

/*
 * A simulate request document (docs/api.md, "Time histories"): "vehicle" (or,
 * with allow_vehicle_id, "vehicle_id"), "irregularity", "speed", "duration",
 * "sample_rate" and the optional "loads" ("dynamic" or "total"), into
 * out->sim (and out->query.speed); "frequency_tolerance" and "curves" are
 * checked and ignored (codec_decode_job).  As
 * codec_decode_request otherwise; the number of samples is the engine's to
 * check (engine_check_simulate), since it depends on the contacts.
 */
ph_status codec_decode_simulate(const char *buf, size_t len,
                                const struct ph_limits *lim,
                                bool allow_vehicle_id, struct ph_request *out,
                                struct ph_problem *pb);

/*
 * codec_decode_simulate (simulate) or codec_decode_request, and
 * *road_is_array (when not NULL) set when the document gave its
 * irregularities as a JSON array (for the pointers of the answer's
 * warnings: codec_encode_response).  Either request also takes the other's
 * members, checked as the other checks them and ignored, so that one
 * scenario document feeds both commands.
 */
ph_status codec_decode_job(bool simulate, const char *buf, size_t len,
                           const struct ph_limits *lim, bool allow_vehicle_id,
                           struct ph_request *out, bool *road_is_array,
                           struct ph_problem *pb);

/*
 * A bridge request document (POST /bridges, potholed bridge; docs/api.md,
 * "POST /bridges"): the compute request's "vehicle" (or "vehicle_id"),
 * "irregularity", "speed" and "frequency_tolerance" in req, and the
 * "bridge" object, validated and completed by bridge_validate, with its
 * interaction, history flag and curves.  It owns req (codec_bridge_free).
 */
struct ph_bridge_request {
    struct ph_request req; /* req.query: speed and tolerance, no curves */
    struct ph_bridge bridge;
    enum ph_interaction which; /* default PH_BRIDGE_BOTH              */
    bool history;              /* "history": time, quasi_static, midspan */
    bool want_speed, want_start;
    struct ph_grid speeds; /* "curves": {"speed": Grid}, m/s           */
    struct ph_grid starts; /* "curves": {"start": Grid}, m (any sign)  */
};

/* Frees what *r owns and zeroes it; safe on a zeroed struct. */
void codec_bridge_free(struct ph_bridge_request *r);

/*
 * The bridge request document into *out (owned by the caller:
 * codec_bridge_free), with allow_vehicle_id as codec_decode_request, and
 * *road_is_array (when not NULL) as codec_decode_job.  Refuses unknown
 * members and wrong types with their pointers; the bridge's numbers are
 * bridge_validate's to check (PH_FIELD_BRIDGE_*, resolved here into
 * pointers).  On failure *out is zeroed.
 */
ph_status codec_decode_bridge(const char *buf, size_t len,
                              const struct ph_limits *lim,
                              bool allow_vehicle_id,
                              struct ph_bridge_request *out,
                              bool *road_is_array, struct ph_problem *pb);

/* One curve of dynamic increments: values[k] and, for each interaction
 * computed (has[i]), di[i][k]. */
struct ph_bridge_curve {
    size_t points;
    double *values;
    double *di[2];
};

/*
 * What a bridge answer is written from: the crossing (bridge_run), the
 * coefficients at the request's speed (for the resonances and the lift-off
 * warnings) and the curves asked for.  Owns every array
 * (codec_bridge_answer_free).
 */
struct ph_bridge_answer {
    struct ph_bridge bridge; /* as validated                           */
    struct ph_bridge_result run;
    struct ph_result coef;
    bool want_speed, want_start;
    struct ph_bridge_curve speed, start;
};

/* Frees what *a owns and zeroes it; safe on a zeroed struct. */
void codec_bridge_answer_free(struct ph_bridge_answer *a);

/*
 * The bridge response of vehicle id (decomposition md) for answer a: see
 * docs/api.md, "POST /bridges".  cache as codec_encode_response.  A new string,
 * *len its length.  codec_stream_bridge is the same text as a stream,
 * stealing *a (zeroed, also on failure) as codec_stream_response steals
 * its result.
 */
char *codec_encode_bridge(const char *id, const struct ph_modal *md,
                          const struct ph_bridge_answer *a, bool road_is_array,
                          const char *cache, size_t *len);
struct ph_stream *codec_stream_bridge(const char *id, const struct ph_modal *md,
                                      struct ph_bridge_answer *a,
                                      bool road_is_array, const char *cache);
size_t codec_bridge_size_hint(const struct ph_bridge_answer *a);

/* A {"vehicle": Vehicle} document (POST /vehicles). */
ph_status codec_decode_vehicle_document(const char *buf, size_t len,
                                        const struct ph_limits *lim,
                                        struct ph_vehicle *out,
                                        struct ph_problem *pb);

/*
 * The members every answer about the vehicle id with decomposition md
 * starts with ("vehicle_id" .. "static_contact_forces", no braces), a new
 * string; *len gets its length.  The daemon keeps it in the cache entry.
 */
char *codec_encode_modal(const char *id, const struct ph_modal *md,
                         size_t *len);

/*
 * The compute response.  Its modal members are modal_text (modal_len
 * bytes, what codec_encode_modal gave for id and md) when it is not NULL,
 * else formatted from id and md.  cache, when not NULL, is added as
 * "cache" (the daemon's "hit" or "miss").  Its warnings are objects
 * (openapi.yaml, Warning), their pointers naming the road's members as the
 * request gave them (road_is_array: a JSON array of irregularities).
 * *len gets the length without the NUL.
 */
char *codec_encode_response(const char *id, const struct ph_modal *md,
                            const char *modal_text, size_t modal_len,
                            const struct ph_result *res, bool road_is_array,
                            const char *cache, size_t *len);

/*
 * The simulate response of vehicle id for query q: "vehicle_id",
 * "contacts", "speed", "duration", "sample_rate", "reference_time", "time",
 * "loads" ("dynamic" or "total": what contact_forces holds),
 * "contact_forces" (per contact), "peak_force", "peak_time",
 * "static_contact_forces", "min_total_load" and "dynamic_load_coefficient"
 * (when res has them), "warnings", and "cache" when not NULL.  A new
 * string, *len its length.
 */
char *codec_encode_simulate(const char *id, const struct ph_sim_result *res,
                            const struct ph_sim_query *q, bool road_is_array,
                            const char *cache, size_t *len);

struct ph_stream;

/*
 * The compute and simulate responses as streams (stream.h): byte for byte
 * the text of codec_encode_response and codec_encode_simulate for the
 * same arguments, from the same builder, formatted as it is read.  Each
 * steals *res (the stream owns it; *res is zeroed), also when it fails:
 * then it returns NULL with *res freed, memory having run out or a value
 * outside the large arrays not being writable.  id, md, q and cache are
 * read during the call only; modal_text, when not NULL, is borrowed until
 * stream_free, so the caller gives the stream what keeps it alive
 * (stream_hold: the cache entry).  A number of the curves or forces that
 * is not finite fails the stream when it is read (stream_failed).
 */
struct ph_stream *codec_stream_response(const char *id,
                                        const struct ph_modal *md,
                                        const char *modal_text,
                                        size_t modal_len, struct ph_result *res,
                                        bool road_is_array, const char *cache);
struct ph_stream *codec_stream_simulate(const char *id,
                                        struct ph_sim_result *res,
                                        const struct ph_sim_query *q,
                                        bool road_is_array, const char *cache);

/* About the bytes of those answers (a guess, not a bound: 25 a number of
 * the curves or forces, and 4 kB), for the buffer's first size and the
 * choice of streaming them.  Pure. */
size_t codec_response_size_hint(const struct ph_result *res);
size_t codec_simulate_size_hint(const struct ph_sim_result *res);

/* The vehicle document of POST and GET /vehicles (modal_text as above). */
char *codec_encode_vehicle(const char *id, const struct ph_modal *md,
                           const char *modal_text, size_t modal_len,
                           size_t *len);

/* The RFC 9457 problem document of pb. */
char *codec_encode_problem(const struct ph_problem *pb, size_t *len);

/* True when s is a vehicle_id: PH_VEHICLE_ID_LEN lowercase hex digits
 * followed by a NUL. */
bool codec_is_vehicle_id(const char *s);

/* ---- parameter studies (POST /studies, potholed study) --------------- */

/* Pointers one study may vary together. */
#define PH_STUDY_MAX_POINTERS 16

/*
 * A study request document (docs/api.md, "POST /studies"): the compute
 * request's "vehicle", "irregularity", "speed" and "frequency_tolerance"
 * in req (no vehicle there: req.has_vehicle is false), and "study": the
 * members varied (JSON Pointers into the request, each naming a number
 * inside "/vehicle") and the values they take together, each value's
 * vehicle already built.  It owns everything (codec_study_free).
 */
struct ph_study_request {
    struct ph_request req; /* road and query (no curves)            */
    size_t npointers;
    char pointers[PH_STUDY_MAX_POINTERS][PH_PROBLEM_POINTER_LEN];
    size_t count;                /* values, 1 to --max-points            */
    double *values;              /* count                                */
    bool grid;                   /* the values are a grid's, not given   */
    struct ph_vehicle *vehicles; /* count: the vehicle at each value     */
    bool road_is_array;
};

/* Frees what *r owns and zeroes it; safe on a zeroed struct. */
void codec_study_free(struct ph_study_request *r);

/*
 * The study request document into *out (owned by the caller:
 * codec_study_free).  The values are substituted without touching the
 * reader's tree: for each value a copy of the path from "/vehicle" down to
 * each pointed-at number (the rest of the tree shared) is decoded by the
 * vehicle decoder every other request uses.  Refuses unknown members,
 * "vehicle_id", "curves", a pointer that names nothing, nothing inside
 * "/vehicle" or no number (422 at /study/pointers/N), and a value that
 * makes the vehicle invalid (422 at the member's pointer, the detail
 * naming the value's index and value).  On failure *out is zeroed.
 */
ph_status codec_decode_study(const char *buf, size_t len,
                             const struct ph_limits *lim,
                             struct ph_study_request *out,
                             struct ph_problem *pb);

/*
 * Prefixes pb's detail (its pointers resolved first) with the study value
 * it failed at, "study value K (X): ...", and adds an item at the value
 * (/study/values/K, or /study for a grid's).  For the faults the pipeline
 * finds when it validates and decomposes a value's vehicle.
 */
void codec_study_fault(struct ph_problem *pb, const struct ph_study_request *r,
                       size_t k);

/* The answer at one study value: the result of the coefficients (its
 * warnings, peak_bound and rms), and per mode (ascending frequency) the
 * frequency, the group (the first mode of its group of numerically equal
 * frequencies) and the coefficient of each contact, abs(c_jp) for a
 * simple mode, abs(c_gp) in the group's first row and 0 in its others. */
struct ph_study_value {
    char vehicle_id[PH_VEHICLE_ID_LEN + 1];
    const char *cache; /* "hit", "miss", or NULL without a cache     */
    size_t modes;
    double *frequency_hz;  /* modes                                  */
    size_t *group;         /* modes                                  */
    double *coefficients;  /* modes x m: [j * m + p]                 */
    double *static_forces; /* m, or NULL when gravity is unknown     */
    struct ph_result res;  /* peak_bound, rms, warnings              */
};

/* What a study answer is written from.  Owns every array
 * (codec_study_answer_free); req is borrowed. */
struct ph_study_answer {
    const struct ph_study_request *req;
    size_t m;
    struct ph_study_value *at; /* req->count                         */
};

/* Frees what *a owns and zeroes it; safe on a zeroed struct. */
void codec_study_answer_free(struct ph_study_answer *a);

/*
 * The study response (docs/api.md, "POST /studies"): a new string, *len
 * its length, or NULL when out of memory.  csv_encode_study is its table.
 */
char *codec_encode_study(const struct ph_study_answer *a, size_t *len);

#endif

/*
 * csv: tables of numbers as RFC 4180 CSV, for spreadsheets and pipelines
 * (Accept: text/csv, potholed compute --format csv).
 *
 * A table is a header row and blocks of rows.  Each column is named by
 * its quantity, harmonic, contact and unit, as "coefficient h2 c1 [N]":
 * harmonics and contacts count from 1 (h1 is harmonics[0] of the JSON
 * document, c1 its first contact), and a column of neither has no h or c
 * ("speed [m/s]").  A table may start with one text column (the compute
 * table's "sweep") whose value is the same for every row of a block.
 * Numbers are written as the JSON documents write them (dtoa.h), so a
 * cell reads back as exactly the double the JSON holds; a cell with no
 * value is empty.  Lines end in CRLF.
 *
 * Every csv_encode_* function returns a new NUL-terminated string that
 * the caller frees, or NULL when memory runs out or a number is not finite
 * (the engine never produces one).  Each has a csv_stream_* twin that
 * gives the same bytes as a stream (stream.h), from the same builder.
 */
#ifndef POTHOLED_CSV_H
#define POTHOLED_CSV_H

#include <stdbool.h>
#include <stddef.h>

#include "potholed/engine.h"
#include "potholed/simulate.h"
#include "json/codec.h"

/* The media type of every CSV answer (RFC 4180, with RFC 7111's header). */
#define PH_CSV_MEDIA_TYPE "text/csv; charset=utf-8; header=present"

struct ph_csv_column {
    const char *quantity; /* "coefficient", "time"                    */
    size_t harmonic;      /* 1-based; 0 when the column has none      */
    size_t contact;       /* 1-based; 0 when the column has none      */
    const char *unit;     /* "N", "m/s", "1" for a pure number        */
};

/* The cells of one column in one block: row i is x[i * stride]; stride 0
 * repeats x[0] down the block; x NULL leaves every cell empty. */
struct ph_csv_cells {
    const double *x;
    size_t stride;
};

struct ph_csv; /* a table being written */

/*
 * A table of ncols number columns (cols is copied: the strings must outlive
 * the table), after a first text column named label_column unless that is
 * NULL.  size_hint is the bytes expected (0 for a default).  NULL when out
 * of memory.
 */
struct ph_csv *csv_new(const char *label_column,
                       const struct ph_csv_column *cols, size_t ncols,
                       size_t size_hint);

/* rows more rows: cells[0..ncols-1] give their numbers and label their
 * text column (ignored without one). */
void csv_block(struct ph_csv *t, const char *label,
               const struct ph_csv_cells *cells, size_t rows);

/* The table's text (*len its length without the NUL), or NULL when a write
 * failed; t is freed either way. */
char *csv_finish(struct ph_csv *t, size_t *len);

/*
 * The compute response of req and res as one table, a row per point:
 *
 *   sweep, b_over_v [s], speed [m/s], phi hH [1] (each harmonic),
 *   alpha hH cP [N], coefficient hH cP [N] (each harmonic, then contact)
 *
 * The first row, sweep "point", is the request's own (b/v, v) with the
 * values of "harmonics"; then a row for each point of the b/v curves
 * (sweep "b_over_v", at the request's speed; phi and coefficients) and of
 * the speed curves (sweep "speed"; alpha and coefficients), when asked
 * for.  b is the irregularity's width (the overall extent of a sequence),
 * the b of gamma = f b / v.  Cells the JSON document holds no value for
 * (phi along the speed curves, alpha along b/v, phi and alpha of a
 * sequence) are empty.
 */
char *csv_encode_coefficients(const struct ph_request *req,
                              const struct ph_result *res, size_t *len);

/*
 * The time history of POST /simulate (and simulate --format csv): a header
 * row `time [s]`, `force c1 [N]` .. and one row a sample, the numbers as
 * the JSON writes them.  A new string (*len its length), or NULL when out
 * of memory.
 */
char *csv_encode_simulate(const struct ph_sim_result *res, size_t *len);

/*
 * The bridge answer (POST /bridges, potholed bridge --format csv).  With
 * curves, one table of dynamic increments, a row per point:
 *
 *   sweep, speed [m/s], start [m], uncoupled [1], coupled [1]
 *
 * the interactions as computed; the first row, sweep "point", is the
 * request's own speed and start, then a row for each point of the speed
 * curve (sweep "speed", at the request's start) and of the start curve
 * (sweep "start", at the request's speed).  Without curves, the midspan
 * history, a row per sample: time [s], quasi_static [m], then uncoupled
 * [m] and coupled [m] as computed (a->run must hold the history).  A new
 * string (*len its length), or NULL when out of memory.
 */
char *csv_encode_bridge(const struct ph_bridge_answer *a, size_t *len);

struct ph_stream;

/*
 * The same tables as streams (stream.h), byte for byte the text of
 * csv_encode_coefficients and csv_encode_simulate.  Each steals *res (the
 * stream owns it; *res is zeroed), also when it fails: then it returns
 * NULL with *res freed, memory having run out (or a number of a short
 * block, such as the point row of a few columns, not being finite).  req
 * is read during the call only.  A number of the long blocks that is not
 * finite fails the stream when it is read (stream_failed).
 */
struct ph_stream *csv_stream_coefficients(const struct ph_request *req,
                                          struct ph_result *res);
struct ph_stream *csv_stream_simulate(struct ph_sim_result *res);
struct ph_stream *csv_stream_bridge(struct ph_bridge_answer *a);

/* About the bytes of those tables (a guess, not a bound: 20 a cell), for
 * the buffers' first size and the choice of streaming them.  Pure. */
size_t csv_coefficients_size_hint(const struct ph_result *res);
size_t csv_simulate_size_hint(const struct ph_sim_result *res);
size_t csv_bridge_size_hint(const struct ph_bridge_answer *a);

/*
 * The study answer (POST /studies, potholed study --format csv): one row a
 * study value,
 *
 *   value [SI], frequency hJ [Hz] (each mode, ascending), peak_bound cP [N],
 *   rms cP [N] (each contact)
 *
 * "hJ" counts the modes of the value from 1 (the JSON's frequencies_hz
 * index + 1).  A new string (*len its length), or NULL when out of memory.
 */
char *csv_encode_study(const struct ph_study_answer *a, size_t *len);

#endif

/*
 * stream: an answer's bytes on demand, formatted from the engine's result
 * as they are read, so that a large answer (curves of 100,000 points, a
 * long time history: tens of megabytes of text) never exists as one text
 * beside the result it is written from.
 *
 * A document is a list of parts.  Everything outside the large arrays (the
 * braces, keys, harmonics, warnings) is literal text, formatted once when
 * the stream is built, with the same struct write and put_* functions the
 * buffered encoders use.  The large arrays stay the result's: a part
 * points at one (a JSON array of reals, or a block of CSV rows) and is
 * formatted into a small buffer of the stream's a few numbers at a time,
 * as they are read.  So a stream holds the result, its literal text and
 * one buffer of STREAM_BUFFER bytes, never the document's text.
 *
 * The buffered encoders (codec_encode_response, codec_encode_simulate,
 * csv_encode_coefficients, csv_encode_simulate) and their streams
 * (codec_stream_*, csv_stream_*) are one builder each, written against a
 * struct ph_sink: buffered, the sink writes every array into the one text
 * at once; streaming, it records the array as a part.  The two cannot
 * drift apart, and the tests read every stream against its buffered text
 * byte for byte.
 *
 * Threads: a stream holds no state shared with any other (no static
 * mutable data here, in write.c or in dtoa.c), so different streams may
 * be read in different threads at once; one stream is read by one thread
 * at a time.
 */
#ifndef POTHOLED_JSON_STREAM_H
#define POTHOLED_JSON_STREAM_H

#include <stdbool.h>
#include <stddef.h>

#include "potholed/coefficients.h"
#include "potholed/simulate.h"
#include "json/codec.h"
#include "json/csv.h"
#include "json/write.h"

/* The bytes a stream formats ahead of its reader, at most (a little more:
 * a number is never cut). */
#define STREAM_BUFFER 32768

struct ph_stream; /* a document being read */

/*
 * Copies the document's next bytes, at most max (> 0), into buf and
 * returns how many.  0 means the end, or a failure (stream_failed tells
 * which): a number that cannot be written (not finite) or memory running
 * out while formatting.  After a failure every call returns 0; the bytes
 * returned before it are a prefix of a document that cannot be finished,
 * so whoever sent them must cut the connection rather than end the
 * answer (its status line is gone).
 */
size_t stream_read(struct ph_stream *s, char *buf, size_t max);

/* Whether the stream has failed (stream_read), rather than ended. */
bool stream_failed(const struct ph_stream *s);

/* Frees s and everything it owns: the result, its parts and buffer, and
 * what stream_hold gave it (released).  NULL is a no-op. */
void stream_free(struct ph_stream *s);

/*
 * The bytes s holds until it is freed, for a server's memory accounting:
 * the result's arrays, the literal text, the parts, the buffer, and what
 * stream_hold counted.  The same from the stream's creation to its end.
 */
size_t stream_held_bytes(const struct ph_stream *s);

/*
 * Gives s what keeps the text its borrowed parts point into alive (the
 * cache entry behind modal_text: codec_stream_response): stream_free calls
 * release(arg).  bytes is what that counts in stream_held_bytes (0 when
 * the memory is counted elsewhere, as a cached entry is by the cache).
 * Once per stream; cannot fail.
 */
void stream_hold(struct ph_stream *s, void (*release)(void *arg), void *arg,
                 size_t bytes);

/* ---- building a document: the encoders' side (encode.c, csv.c) ---------- */

/*
 * Where a document builder writes: w takes its text (all of it when s is
 * NULL, a buffered document; else the stream's literal parts), and the
 * sink_* calls below take the large arrays.  A failed write or part sets
 * w->status, so a builder checks once at its end as it always has.
 */
struct ph_sink {
    struct write *w;
    struct ph_stream *s;
};

/* A sink that writes everything into w at once (a buffered document). */
static inline struct ph_sink sink_buffer(struct write *w)
{
    return (struct ph_sink){w, NULL};
}

/*
 * A new empty stream and its sink in *k; NULL when out of memory (*k
 * untouched).  The builder then writes the document into *k and ends it
 * with stream_end.
 */
struct ph_stream *stream_begin(struct ph_sink *k);

/*
 * The stream built through k, ready to read; or NULL when a write failed
 * or memory ran out (the stream is freed then, with everything it owns).
 */
struct ph_stream *stream_end(struct ph_sink *k);

/* Moves *res into s (freed by stream_free; *res is zeroed) and returns
 * the stream's copy, the one to build from (its address is stable).
 * Cannot fail. */
const struct ph_result *stream_own_result(struct ph_stream *s,
                                          struct ph_result *res);
const struct ph_sim_result *stream_own_sim(struct ph_stream *s,
                                           struct ph_sim_result *res);
const struct ph_bridge_answer *stream_own_bridge(struct ph_stream *s,
                                                 struct ph_bridge_answer *a);

/* Arrays of this many numbers or fewer, and CSV blocks of this many cells
 * or fewer, are written into the literal text of a stream too (so a value
 * of theirs that cannot be written fails the building): a part costs more
 * than their text. */
#define SINK_INLINE_REALS 32
#define SINK_INLINE_CELLS 128

/*
 * [x_0, ..., x_n-1] as write_reals writes it.  Buffered (or short) at
 * once; streaming, x is borrowed until stream_free (it must be owned by
 * the stream: its result).  sink_reals_part is the streaming case alone.
 */
void sink_reals_part(struct ph_sink *k, const double *x, size_t n);
static inline void sink_reals(struct ph_sink *k, const double *x, size_t n)
{
    /* Inline, as write_reals is: a small answer has a dozen short arrays,
     * and a call each was 5 % of its encoding. */
    if (k->s == NULL || n <= SINK_INLINE_REALS)
        write_reals(k->w, x, n);
    else
        sink_reals_part(k, x, n);
}

/* The len bytes of text as they are.  Buffered copied at once; streaming
 * borrowed until stream_free (stream_hold what keeps them alive). */
void sink_text(struct ph_sink *k, const char *text, size_t len);

/* A block of CSV rows, as csv_rows_write writes them. */
struct ph_csv_rows {
    bool labelled;                    /* the table has its text column */
    const char *label;                /* its value (NULL: empty): literal */
    const struct ph_csv_cells *cells; /* ncols */
    size_t ncols, rows;
};

/*
 * The rows of b.  Buffered (or short) at once; streaming, b->cells is
 * copied, and with it every repeated cell's value (stride 0: often the
 * builder's locals), but the arrays of the other cells are borrowed until
 * stream_free (the stream's result, or memory given with sink_release).
 */
void sink_csv_rows(struct ph_sink *k, const struct ph_csv_rows *b);

/*
 * p (malloc'ed, bytes long) once the builder no longer needs it itself: a
 * buffered document frees it now, a stream when it is freed (its parts
 * may point into it).  At most 4 a stream.
 */
void sink_release(struct ph_sink *k, void *p, size_t bytes);

/*
 * The CSV part's formatter, shared by both ways of writing (csv.c), as
 * write_reals_part is the JSON array's (write.h): writes the tokens of
 * block b from *at on (per row the label field when labelled, the ncols
 * cells, CRLF) into w until w->len reaches until (SIZE_MAX: all of them),
 * advances *at, and returns true when the block is complete.  A token is
 * never cut, so w may pass until by one cell.
 */
bool csv_rows_write(struct write *w, const struct ph_csv_rows *b, size_t *at,
                    size_t until);

#endif

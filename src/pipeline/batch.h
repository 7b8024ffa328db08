/*
 * batch: NDJSON batches, one request document a line in, one answer a line
 * out, shared by the command line (`--ndjson`) and the daemon
 * (Content-Type: application/x-ndjson).  Nothing here knows HTTP or files.
 *
 * Two parts:
 *
 *   - a line splitter (ph_lines), fed bytes in pieces of any size, which
 *     hands out each complete line and holds at most one partial line of
 *     at most max_line bytes: memory is bounded by the longest line allowed,
 *     not by the input.  A longer line is reported once, as too long,
 *     without its bytes, as soon as it passes max_line (its answer need
 *     not wait for the rest of it), and the rest is skipped up to its
 *     newline unread;
 *
 *   - the answer of one line (batch_answer): the line's document through
 *     pipeline_run, and the answer document, or on any failure the problem
 *     document a single request would have got, with "line": N (1-based, the
 *     line's number in the input) inserted as its first member.  The rest of
 *     the document is byte for byte what a single request gets.
 *
 * Line numbers count every line of the input, blank ones included, so that
 * "line": N is the line an editor shows.  A blank line (empty, or only
 * spaces, tabs and a final CR) is skipped: counted, never handed out.  A
 * line's final CR (CRLF input) is not part of it.  A last line without its
 * newline is a line (lines_finish).
 */
#ifndef POTHOLED_BATCH_H
#define POTHOLED_BATCH_H

#include <stdbool.h>
#include <stddef.h>

#include "pipeline/pipeline.h"

/* The media type of a batch, in and out. */
#define PH_NDJSON_MEDIA_TYPE "application/x-ndjson"

struct ph_lines; /* opaque */

/*
 * A line as the splitter hands it out: text (borrowed, valid only during
 * the call; not NUL-terminated; it may point into the piece being fed) of
 * len bytes, or, when too_long, text NULL and len the line's length so far
 * (more than max_line, the bytes seen when it passed max_line).  lineno is
 * 1-based.  Returns true to go on, false to stop the feed after this line.
 */
typedef bool (*ph_line_fn)(void *cls, size_t lineno, const char *text,
                           size_t len, bool too_long);

/* A splitter for lines of at most max_line bytes (new: lines_free), or NULL
 * when out of memory.  Allocates nothing more later than one buffer of at
 * most max_line bytes, grown as a partial line needs it (a line a piece
 * holds whole is handed out of the piece itself, never copied). */
struct ph_lines *lines_new(size_t max_line);
void lines_free(struct ph_lines *l);

/* The bytes of l's buffer now: at most max_line, whatever was fed. */
size_t lines_buffer_bytes(const struct ph_lines *l);

/*
 * Feeds the n bytes at buf.  Calls fn for each line they complete, in
 * order.  Returns the bytes consumed: n, or fewer when fn returned false
 * (the bytes up to and including the newline of that line; for a too-long
 * line, up to its newline or the piece's end, whichever comes first); the
 * caller feeds the rest again later.  Returns (size_t)-1 only when out of
 * memory (the splitter is then unusable).
 */
size_t lines_feed(struct ph_lines *l, const char *buf, size_t n, ph_line_fn fn,
                  void *cls);

/* The end of the input: hands out the last line if it had no newline (a
 * too-long one was reported already).  Returns fn's answer (true when
 * there was no such line).  The splitter is then empty, as new. */
bool lines_finish(struct ph_lines *l, ph_line_fn fn, void *cls);

/* The number of lines seen so far, blank ones included (the lineno of the
 * last one handed out or skipped). */
size_t lines_count(const struct ph_lines *l);

/* One answer line. */
struct ph_batch_answer {
    /* Either text (new; free it) of len bytes, the whole line ending with
     * "\n" (NUL-terminated too), and stream NULL; or, for an answer the
     * pipeline streams (in->stream_above), the len bytes of text are the
     * line's start, exactly "{\"line\":N," (no newline), and stream (new;
     * stream_free) gives the rest of the document: batch_answer has read
     * its first byte, the "{" the line's start replaces, away already, so
     * the caller writes text, then every byte stream_read gives as it is,
     * then "\n".  A stream that fails (stream_failed) leaves a line that
     * is cut: see pipeline_run.  Every answer document is one line: the
     * encoders write no whitespace and escape every control character in
     * a string. */
    char *text;
    size_t len;
    struct ph_stream *stream;
    bool ok;    /* a result; false: a problem document */
    int status; /* the status a single request would have had: 200 or 4xx/5xx */
    /* As out->vehicle_id and out->cache of pipeline_run. */
    char vehicle_id[PH_VEHICLE_ID_LEN + 1];
    const char *cache;
};

/*
 * The answer of line lineno: its document (text, len; borrowed) run through
 * pipeline_run with every member of *in but body and len (which are text
 * and len) and csv (ignored: a table is many lines, so a batch answers
 * JSON; a caller refuses a CSV batch itself), or, when too_long, the 413
 * problem "the line is longer than max_line bytes (--max-body-bytes)"
 * without running anything.  max_line is that limit, for the problem's
 * words.  Returns PH_OK with *a filled (a problem is an answer too: a->ok
 * false, a->status its status), or PH_E_NOMEM when even the problem line
 * cannot be made (*a zeroed).
 */
ph_status batch_answer(const struct ph_pipeline_in *in, size_t lineno,
                       const char *text, size_t len, bool too_long,
                       size_t max_line, struct ph_batch_answer *a);

/* Frees what *a holds (text, stream) and zeroes it. */
void batch_answer_free(struct ph_batch_answer *a);

#endif

/*
 * write: the JSON layer's one output buffer, bounded.  Every document
 * (answers, problem documents, CSV tables, log lines) is written into a
 * struct write: a growing buffer whose maximum size is fixed when it is
 * made (as curl's dynbuf), so "too large" is a status of its own, not an
 * allocation failure.
 *
 * The primitives never fail loudly: the first write that cannot be made
 * sets status and every later one does nothing, so an encoder writes a
 * whole document and checks once, in write_finish.  A failed write leaves
 * the bytes before it as they were.  Numbers are written as dtoa.h
 * writes them; strings are escaped as jansson's json_dumps escapes them
 * (the documents were once written by jansson, byte for byte).
 *
 * The small primitives are inline: the answer encoders call them tens of
 * thousands of times for a large answer.
 */
#ifndef POTHOLED_JSON_WRITE_H
#define POTHOLED_JSON_WRITE_H

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "json/dtoa.h"

enum write_status {
    WRITE_OK,
    WRITE_INVALID,   /* a non-finite number, a string not UTF-8, NULL text */
    WRITE_NOMEM,     /* an allocation failed                               */
    WRITE_TOO_LARGE, /* the text would pass the buffer's maximum           */
};

/* No maximum but memory. */
#define WRITE_UNBOUNDED SIZE_MAX

struct write {
    char *buf;
    size_t len; /* bytes written                                   */
    size_t cap; /* bytes allocated (room for the NUL included)     */
    size_t max; /* the most bytes the text may have (NUL excluded) */
    enum write_status status;
};

/*
 * An empty buffer of at most max bytes, with exactly initial bytes
 * allocated now (0: at the first write); false (status WRITE_NOMEM) when
 * that allocation fails.  A size hint is write_room(w, hint) after it: the
 * buffer grows as for any write (4 kB, doubled until the hint fits), so a
 * large document is not copied by repeated growth.
 */
bool write_init(struct write *w, size_t initial, size_t max);

/* The text NUL-terminated, *len (when not NULL) its length, the buffer now
 * the caller's to free; or NULL, the buffer freed, when status is not
 * WRITE_OK (it stays readable in w->status). */
char *write_finish(struct write *w, size_t *len);

/* Frees the buffer of a document abandoned before write_finish. */
void write_free(struct write *w);

/* Grows the buffer for n more bytes and the NUL (write_room's slow path). */
bool write_grow(struct write *w, size_t n);

/* A JSON string of the n bytes of s (escaped; WRITE_INVALID unless UTF-8). */
void write_string(struct write *w, const char *s, size_t n);

/* A JSON string of s (NULL: WRITE_INVALID, as json_string(NULL) was). */
void write_cstring(struct write *w, const char *s);

/* The same with every character past ASCII escaped as \uXXXX (jansson's
 * JSON_ENSURE_ASCII), for text that must stay ASCII. */
void write_cstring_ascii(struct write *w, const char *s);

/*
 * Room for n more bytes (and the NUL) within the maximum: false, status
 * set, when the buffer has failed, the text would pass its maximum, or
 * memory runs out.
 */
static inline bool write_room(struct write *w, size_t n)
{
    if (w->status != WRITE_OK)
        return false;
    if (n > w->max - w->len) {
        w->status = WRITE_TOO_LARGE;
        return false;
    }
    if (n < w->cap - w->len)
        return true;
    return write_grow(w, n);
}

static inline void write_bytes(struct write *w, const char *s, size_t n)
{
    if (!write_room(w, n))
        return;
    memcpy(w->buf + w->len, s, n);
    w->len += n;
}

/* A literal: punctuation, "key": and the like. */
#define WRITE_LIT(w, lit) write_bytes((w), (lit), sizeof(lit) - 1)

static inline void write_char(struct write *w, char c)
{
    if (!write_room(w, 1))
        return;
    w->buf[w->len++] = c;
}

/* The decimal digits of u into p (at most 20, no NUL); returns their
 * count.  The JSON layer's one integer formatter. */
static inline size_t write_utoa(char *p, unsigned long long u)
{
    char d[20];
    size_t n = 0, i;

    do {
        d[n++] = (char)('0' + u % 10);
        u /= 10;
    } while (u != 0);
    for (i = 0; i < n; i++)
        p[i] = d[n - 1 - i];
    return n;
}

/* An unsigned integer in decimal. */
static inline void write_uint(struct write *w, unsigned long long u)
{
    char d[20];

    write_bytes(w, d, write_utoa(d, u));
}

/* A finite real as dtoa_format writes it (else WRITE_INVALID).  Formatted
 * in place; near the maximum through a copy, so that the limit is exact
 * although dtoa_format writes scratch bytes past the text. */
static inline void write_real(struct write *w, double x)
{
    if (w->status != WRITE_OK)
        return;
    if (!isfinite(x)) {
        w->status = WRITE_INVALID;
        return;
    }
    if (DTOA_BUFSIZE <= w->max - w->len) {
        if (write_room(w, DTOA_BUFSIZE))
            w->len += dtoa_format(x, w->buf + w->len);
    } else {
        char d[DTOA_BUFSIZE];

        write_bytes(w, d, dtoa_format(x, d));
    }
}

/* [x_0, ..., x_n-1] near the maximum, a number at a time (write.c). */
void write_reals_bounded(struct write *w, const double *x, size_t n);

/* [x_0, ..., x_n-1], with room made once for the longest texts: the
 * curves are most of a large answer. */
static inline void write_reals(struct write *w, const double *x, size_t n)
{
    char *p;
    size_t len, need;

    if (w->status != WRITE_OK)
        return;
    if (n > (SIZE_MAX - 2) / (DTOA_BUFSIZE + 1)) {
        w->status = WRITE_TOO_LARGE;
        return;
    }
    need = n * (DTOA_BUFSIZE + 1) + 2;
    if (need > w->max - w->len) {
        write_reals_bounded(w, x, n);
        return;
    }
    if (!write_room(w, need))
        return;
    p = w->buf + w->len;
    *p++ = '[';
    len = dtoa_format_list(x, n, p);
    if (len == (size_t)-1) { /* a non-finite number */
        w->status = WRITE_INVALID;
        return;
    }
    p += len;
    *p++ = ']';
    w->len = (size_t)(p - w->buf);
}

/*
 * The array [x_0, ..., x_n-1] a piece at a time, for a document written as
 * it is read (stream.h): writes its tokens ('[', each number with its
 * comma, ']') from *at on (0: the start) until w->len reaches until,
 * advances *at, and returns true when the array is complete (false also
 * when status is set).  A number is never cut, so w may pass until by one
 * number; the writer is meant to be unbounded (a bounded one may refuse a
 * piece for the room write_reals makes).  From the start with room for
 * all, and always with until SIZE_MAX, it is write_reals itself.
 */
bool write_reals_part(struct write *w, const double *x, size_t n, size_t *at,
                      size_t until);

#endif

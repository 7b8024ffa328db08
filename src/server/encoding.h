/*
 * encoding: HTTP content codings (RFC 9110 section 8.4) on zlib, with no
 * libmicrohttpd in sight, so that any file of the server (or a worker
 * thread writing a streamed answer) may use it.
 *
 * - A streaming gunzip decoder for request bodies, bounded twice: its
 *   output buffer is ENCODING_BUFFER bytes, and it fails with
 *   ENCODING_TOO_LARGE as soon as the decoded bytes pass its limit, so a
 *   bomb (a few kB that inflate to gigabytes) costs at most one buffer
 *   past the limit.  Concatenated gzip members (RFC 1952 section 2.2: a
 *   gzip file is a series of members) decode one after the other, as
 *   gzip -d does; anything after a member that is not another member is
 *   ENCODING_CORRUPT, and so is a body with no member at all.
 * - Accept-Encoding (RFC 9110 section 12.5.3) and Content-Encoding read
 *   from their header values.
 * - A streaming gzip encoder for answers, in two styles over one object:
 *   push (encoding_gzip_write, _flush, _end, each handing the compressed
 *   bytes to a sink) for a writer that has the bytes, and pull
 *   (encoding_gzip_read) for a content-reader callback that has a buffer
 *   to fill and a source to read from.  One object uses one style.
 *
 * Every pointer taken is borrowed; nothing is kept past the call but the
 * object's own state.  An object is used by one thread at a time.
 */
#ifndef POTHOLED_ENCODING_H
#define POTHOLED_ENCODING_H

#include <stdbool.h>
#include <stddef.h>

/* The output buffer of a decoder and of an encoder, in bytes: the most a
 * decoder inflates past its limit, and the largest piece a sink gets. */
#define ENCODING_BUFFER 16384

/* What a decoder's or encoder's call comes to. */
enum encoding_result {
    ENCODING_OK,
    ENCODING_TOO_LARGE, /* the decoded bytes passed the limit          */
    ENCODING_CORRUPT,   /* not gzip, a bad checksum, truncated, garbage */
    ENCODING_STOPPED,   /* the sink returned false                      */
    ENCODING_NO_MEMORY
};

/* Receives n (> 0) bytes at data (borrowed for the call); returns false to
 * stop the call that feeds it. */
typedef bool (*encoding_sink)(void *cls, const char *data, size_t n);

/* ---- the gunzip decoder -------------------------------------------------- */

struct encoding_gunzip;

/* A decoder whose output may total limit bytes (new; NULL when out of
 * memory). */
struct encoding_gunzip *encoding_gunzip_new(size_t limit);

/*
 * Decodes the n bytes at in, handing every decoded piece to sink.  Returns
 * ENCODING_OK when all of in is consumed; else the first failure, after
 * which the decoder stays failed (every later call returns it): no byte
 * past the limit reaches the sink, and a sink's false is ENCODING_STOPPED.
 */
enum encoding_result encoding_gunzip_feed(struct encoding_gunzip *d,
                                          const char *in, size_t n,
                                          encoding_sink sink, void *cls);

/* The end of the input: ENCODING_OK when it ended at the end of a member
 * (at least one), ENCODING_CORRUPT when it stops in one (truncated) or
 * none came; the failure of an earlier feed if there was one. */
enum encoding_result encoding_gunzip_finish(struct encoding_gunzip *d);

/* The bytes inflated so far, the ones refused at the limit included (at
 * most limit + ENCODING_BUFFER). */
size_t encoding_gunzip_total(const struct encoding_gunzip *d);

/* What a decoder holds in memory, for a server's accounting. */
size_t encoding_gunzip_held_bytes(void);

/* Frees d (NULL: a no-op). */
void encoding_gunzip_free(struct encoding_gunzip *d);

/* ---- header values ------------------------------------------------------- */

/* What an Accept-Encoding value allows. */
struct encoding_accept {
    bool gzip;             /* gzip (or x-gzip, or *) with q > 0            */
    bool identity_refused; /* identity;q=0, or *;q=0 without identity      */
};

/*
 * Reads an Accept-Encoding value (several field lines joined with ", ";
 * NULL when the request had none).  Names compare case-insensitively; the
 * q of a coding is its own element's, else the one of "*", else 0 (and
 * for identity, else 1).  An element that does not parse is ignored.  No
 * header at all allows identity only: RFC 9110 would allow any coding, but
 * a client that sends none may well not decode one.
 */
struct encoding_accept encoding_parse_accept(const char *value);

/* The codings one Content-Encoding value lists, identity and the list's
 * empty elements aside, added to the counts. */
struct encoding_codings {
    unsigned gzip;  /* gzip or x-gzip */
    unsigned other; /* any other coding */
};
void encoding_count_codings(const char *value, struct encoding_codings *c);

/* ---- the gzip encoder ---------------------------------------------------- */

struct encoding_gzip;

/* An encoder at zlib's level (1 fastest to 9 smallest; new; NULL when out
 * of memory or level is out of range). */
struct encoding_gzip *encoding_gzip_new(int level);

/* Push: compresses n bytes at in; full output buffers go to sink as they
 * fill (some input may wait inside until the next call). */
enum encoding_result encoding_gzip_write(struct encoding_gzip *z,
                                         const char *in, size_t n,
                                         encoding_sink sink, void *cls);

/* Push: hands sink everything written so far (Z_SYNC_FLUSH), so that a
 * decoder of the bytes sunk up to now can decode every byte written. */
enum encoding_result encoding_gzip_flush(struct encoding_gzip *z,
                                         encoding_sink sink, void *cls);

/* Push: ends the stream (the rest, then the gzip trailer); later writes
 * fail (ENCODING_CORRUPT). */
enum encoding_result encoding_gzip_end(struct encoding_gzip *z,
                                       encoding_sink sink, void *cls);

/*
 * Pull: the source of encoding_gzip_read copies at most max (> 0) bytes
 * into buf and returns how many, 0 at its end, or -1 when it failed.
 */
typedef long (*encoding_source)(void *cls, char *buf, size_t max);

/*
 * Pull: fills out with at most max (> 0) bytes of the gzip stream of what
 * src gives, reading it as needed.  Returns the bytes written (> 0), 0
 * once the whole stream has been returned, or -1 when the source failed
 * (or zlib did); then every later call returns -1.
 */
long encoding_gzip_read(struct encoding_gzip *z, encoding_source src, void *cls,
                        char *out, size_t max);

/* The bytes compressed so far, and the bytes of gzip produced. */
size_t encoding_gzip_total_in(const struct encoding_gzip *z);
size_t encoding_gzip_total_out(const struct encoding_gzip *z);

/* What an encoder of level holds in memory, for a server's accounting. */
size_t encoding_gzip_held_bytes(int level);

/* Frees z (NULL: a no-op). */
void encoding_gzip_free(struct encoding_gzip *z);

#endif

/*
 * encoding: gzip bodies decoded and answers encoded on zlib, and the
 * Accept-Encoding and Content-Encoding values read (encoding.h).  zlib's
 * windowBits 16 + 15 selects the gzip wrapper (RFC 1952) on both sides:
 * only gzip, never a raw or zlib-wrapped deflate stream, is read.
 */
#include "server/encoding.h"

#define ZLIB_CONST
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <zlib.h>

#define GZIP_WBITS (16 + MAX_WBITS)

/* zlib counts in uInt: larger pieces go in several calls. */
#define ZLIB_CHUNK ((size_t)1 << 30)

/* ---- the gunzip decoder -------------------------------------------------- */

struct encoding_gunzip {
    z_stream zs;
    size_t limit, total;
    enum encoding_result failed; /* ENCODING_OK while it has not */
    bool in_member;              /* a member started and not ended */
    size_t members;              /* members decoded to their end */
    char out[ENCODING_BUFFER];
};

struct encoding_gunzip *encoding_gunzip_new(size_t limit)
{
    struct encoding_gunzip *d = calloc(1, sizeof(*d));

    if (d == NULL)
        return NULL;
    if (inflateInit2(&d->zs, GZIP_WBITS) != Z_OK) {
        free(d);
        return NULL;
    }
    d->limit = limit;
    return d;
}

/* Inflates what d->zs holds as input, handing the output to sink; stops
 * when the input is used up and nothing is left inside. */
static enum encoding_result inflate_some(struct encoding_gunzip *d,
                                         encoding_sink sink, void *cls)
{
    bool more_out = false;

    for (;;) {
        int rc;
        size_t produced;

        if (d->zs.avail_in == 0 && !more_out)
            return ENCODING_OK;
        if (!d->in_member) {
            if (d->zs.avail_in == 0)
                return ENCODING_OK;
            /* The next byte starts another member (RFC 1952 section
             * 2.2); one that is not a gzip header is garbage. */
            if (d->members > 0 && inflateReset(&d->zs) != Z_OK)
                return ENCODING_CORRUPT;
            d->in_member = true;
        }
        d->zs.next_out = (Bytef *)d->out;
        d->zs.avail_out = sizeof(d->out);
        rc = inflate(&d->zs, Z_NO_FLUSH);
        produced = sizeof(d->out) - d->zs.avail_out;
        switch (rc) {
        case Z_STREAM_END:
            d->in_member = false;
            d->members++;
            more_out = false;
            break;
        case Z_OK:
            more_out = d->zs.avail_out == 0;
            break;
        case Z_BUF_ERROR: /* no progress: it needs more input */
            if (produced == 0 && d->zs.avail_in == 0)
                return ENCODING_OK;
            more_out = d->zs.avail_out == 0;
            break;
        case Z_MEM_ERROR:
            return ENCODING_NO_MEMORY;
        default: /* Z_DATA_ERROR, Z_NEED_DICT, Z_STREAM_ERROR */
            return ENCODING_CORRUPT;
        }
        if (produced == 0)
            continue;
        /* Counted before the sink sees it: a bomb stops here, one buffer
         * past the limit at most. */
        d->total += produced;
        if (d->total > d->limit)
            return ENCODING_TOO_LARGE;
        if (!sink(cls, d->out, produced))
            return ENCODING_STOPPED;
    }
}

enum encoding_result encoding_gunzip_feed(struct encoding_gunzip *d,
                                          const char *in, size_t n,
                                          encoding_sink sink, void *cls)
{
    while (d->failed == ENCODING_OK && n > 0) {
        size_t piece = n < ZLIB_CHUNK ? n : ZLIB_CHUNK;

        d->zs.next_in = (const Bytef *)in;
        d->zs.avail_in = (uInt)piece;
        d->failed = inflate_some(d, sink, cls);
        in += piece;
        n -= piece;
    }
    d->zs.next_in = NULL;
    d->zs.avail_in = 0;
    return d->failed;
}

enum encoding_result encoding_gunzip_finish(struct encoding_gunzip *d)
{
    if (d->failed != ENCODING_OK)
        return d->failed;
    if (d->in_member || d->members == 0)
        d->failed = ENCODING_CORRUPT;
    return d->failed;
}

size_t encoding_gunzip_total(const struct encoding_gunzip *d)
{
    return d->total;
}

size_t encoding_gunzip_held_bytes(void)
{
    /* inflate's state (about 7 kB) and its 32 kB window. */
    return sizeof(struct encoding_gunzip) + 8192 + ((size_t)1 << MAX_WBITS);
}

void encoding_gunzip_free(struct encoding_gunzip *d)
{
    if (d == NULL)
        return;
    inflateEnd(&d->zs);
    free(d);
}

/* ---- header values ------------------------------------------------------- */

/* RFC 9110 tchar. */
static bool tchar(char c)
{
    return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') ||
           (c >= 'A' && c <= 'Z') ||
           (c != '\0' && strchr("!#$%&'*+-.^_`|~", c) != NULL);
}

static const char *skip_ows(const char *p, const char *end)
{
    while (p < end && (*p == ' ' || *p == '\t'))
        p++;
    return p;
}

static bool named(const char *p, size_t n, const char *name)
{
    return n == strlen(name) && strncasecmp(p, name, n) == 0;
}

/* qvalue (RFC 9110 section 12.4.2) as thousandths, or -1. */
static int qvalue(const char *p, const char *end)
{
    int q, scale = 100, digits = 0;

    if (p >= end || (*p != '0' && *p != '1'))
        return -1;
    q = (*p++ - '0') * 1000;
    if (p < end && *p == '.')
        for (p++; p < end && *p >= '0' && *p <= '9'; p++, digits++) {
            if (digits == 3)
                return -1;
            q += (*p - '0') * scale;
            scale /= 10;
        }
    return p == end && q <= 1000 ? q : -1;
}

/* One element [p, end) of Accept-Encoding: its coding and q; false when
 * it does not parse (or is empty). */
static bool parse_coding(const char *p, const char *end, const char **name,
                         size_t *len, int *q)
{
    const char *t;

    p = skip_ows(p, end);
    while (end > p && (end[-1] == ' ' || end[-1] == '\t'))
        end--;
    for (t = p; t < end && tchar(*t); t++)
        ;
    if (t == p)
        return false;
    *name = p;
    *len = (size_t)(t - p);
    *q = 1000;
    p = t;
    while ((p = skip_ows(p, end)) < end) {
        const char *pname, *value;

        if (*p != ';')
            return false;
        p = skip_ows(p + 1, end);
        for (pname = p; p < end && tchar(*p); p++)
            ;
        if (p == pname || p >= end || *p != '=')
            return false;
        for (value = ++p; p < end && tchar(*p); p++)
            ;
        if (p == value)
            return false;
        if (named(pname, (size_t)(value - 1 - pname), "q") &&
            (*q = qvalue(value, p)) < 0)
            return false;
    }
    return true;
}

struct encoding_accept encoding_parse_accept(const char *value)
{
    struct encoding_accept a = {false, false};
    int gzip = -1, identity = -1, star = -1;
    const char *p, *end;

    if (value == NULL)
        return a;
    p = value;
    end = value + strlen(value);
    while (p < end) {
        const char *e = memchr(p, ',', (size_t)(end - p)), *name;
        size_t len;
        int q;

        if (e == NULL)
            e = end;
        if (parse_coding(p, e, &name, &len, &q)) {
            /* A coding listed twice keeps its larger q. */
            int *slot = named(name, len, "gzip") || named(name, len, "x-gzip")
                            ? &gzip
                        : named(name, len, "identity") ? &identity
                        : named(name, len, "*")        ? &star
                                                       : NULL;

            if (slot != NULL && q > *slot)
                *slot = q;
        }
        p = e < end ? e + 1 : end;
    }
    if (gzip < 0)
        gzip = star < 0 ? 0 : star;
    if (identity < 0)
        identity = star < 0 ? 1000 : star;
    a.gzip = gzip > 0;
    a.identity_refused = identity == 0;
    return a;
}

void encoding_count_codings(const char *value, struct encoding_codings *c)
{
    const char *p = value != NULL ? value : "";
    const char *end = p + strlen(p);

    while (p < end) {
        const char *e = memchr(p, ',', (size_t)(end - p)), *s;
        size_t n;

        if (e == NULL)
            e = end;
        s = skip_ows(p, e);
        n = (size_t)(e - s);
        while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t'))
            n--;
        if (n == 0 || named(s, n, "identity"))
            ;
        else if (named(s, n, "gzip") || named(s, n, "x-gzip"))
            c->gzip++;
        else
            c->other++;
        p = e < end ? e + 1 : end;
    }
}

/* ---- the gzip encoder ---------------------------------------------------- */

struct encoding_gzip {
    z_stream zs;
    int level;
    enum encoding_result failed; /* ENCODING_OK while it has not */
    bool ended;                  /* push: encoding_gzip_end called */
    bool eof;                    /* pull: the source has ended */
    bool done;                   /* pull: the trailer is out */
    char buf[ENCODING_BUFFER];   /* push: the output; pull: the input */
};

struct encoding_gzip *encoding_gzip_new(int level)
{
    struct encoding_gzip *z;

    if (level < 1 || level > 9 || (z = calloc(1, sizeof(*z))) == NULL)
        return NULL;
    if (deflateInit2(&z->zs, level, Z_DEFLATED, GZIP_WBITS, 8,
                     Z_DEFAULT_STRATEGY) != Z_OK) {
        free(z);
        return NULL;
    }
    z->level = level;
    return z;
}

/* Deflates with flush until zlib has nothing more to give for it, handing
 * each output buffer to sink. */
static enum encoding_result deflate_out(struct encoding_gzip *z, int flush,
                                        encoding_sink sink, void *cls)
{
    int rc;

    do {
        size_t produced;

        z->zs.next_out = (Bytef *)z->buf;
        z->zs.avail_out = sizeof(z->buf);
        rc = deflate(&z->zs, flush);
        if (rc == Z_STREAM_ERROR)
            return ENCODING_CORRUPT;
        produced = sizeof(z->buf) - z->zs.avail_out;
        if (produced > 0 && !sink(cls, z->buf, produced))
            return ENCODING_STOPPED;
    } while (z->zs.avail_out == 0 || (flush == Z_FINISH && rc != Z_STREAM_END));
    return ENCODING_OK;
}

enum encoding_result encoding_gzip_write(struct encoding_gzip *z,
                                         const char *in, size_t n,
                                         encoding_sink sink, void *cls)
{
    if (z->failed == ENCODING_OK && z->ended)
        z->failed = ENCODING_CORRUPT;
    while (z->failed == ENCODING_OK && n > 0) {
        size_t piece = n < ZLIB_CHUNK ? n : ZLIB_CHUNK;

        z->zs.next_in = (const Bytef *)in;
        z->zs.avail_in = (uInt)piece;
        z->failed = deflate_out(z, Z_NO_FLUSH, sink, cls);
        in += piece;
        n -= piece;
    }
    z->zs.next_in = NULL;
    z->zs.avail_in = 0;
    return z->failed;
}

enum encoding_result encoding_gzip_flush(struct encoding_gzip *z,
                                         encoding_sink sink, void *cls)
{
    if (z->failed == ENCODING_OK && !z->ended)
        z->failed = deflate_out(z, Z_SYNC_FLUSH, sink, cls);
    return z->failed;
}

enum encoding_result encoding_gzip_end(struct encoding_gzip *z,
                                       encoding_sink sink, void *cls)
{
    if (z->failed == ENCODING_OK && !z->ended) {
        z->ended = true;
        z->failed = deflate_out(z, Z_FINISH, sink, cls);
    }
    return z->failed;
}

long encoding_gzip_read(struct encoding_gzip *z, encoding_source src, void *cls,
                        char *out, size_t max)
{
    size_t produced;

    if (z->failed != ENCODING_OK)
        return -1;
    if (z->done)
        return 0;
    if (max > LONG_MAX / 2)
        max = LONG_MAX / 2;
    if (max > ZLIB_CHUNK)
        max = ZLIB_CHUNK;
    z->zs.next_out = (Bytef *)out;
    z->zs.avail_out = (uInt)max;
    /* Fills out: every call but the last returns a full buffer. */
    while (z->zs.avail_out > 0) {
        int rc;

        if (z->zs.avail_in == 0 && !z->eof) {
            long n = src(cls, z->buf, sizeof(z->buf));

            if (n < 0) {
                z->failed = ENCODING_STOPPED;
                return -1;
            }
            if (n == 0)
                z->eof = true;
            z->zs.next_in = (const Bytef *)z->buf;
            z->zs.avail_in = (uInt)n;
        }
        rc = deflate(&z->zs, z->eof ? Z_FINISH : Z_NO_FLUSH);
        if (rc == Z_STREAM_END) {
            z->done = true;
            break;
        }
        if (rc == Z_STREAM_ERROR) {
            z->failed = ENCODING_CORRUPT;
            return -1;
        }
    }
    produced = max - z->zs.avail_out;
    z->zs.next_out = NULL;
    z->zs.avail_out = 0;
    return (long)produced;
}

size_t encoding_gzip_total_in(const struct encoding_gzip *z)
{
    return (size_t)z->zs.total_in;
}

size_t encoding_gzip_total_out(const struct encoding_gzip *z)
{
    return (size_t)z->zs.total_out;
}

size_t encoding_gzip_held_bytes(int level)
{
    (void)level; /* zlib's memory depends on windowBits and memLevel only */
    /* zlib.h: (1 << (windowBits + 2)) + (1 << (memLevel + 9)), and its
     * state of about 6 kB. */
    return sizeof(struct encoding_gzip) + ((size_t)1 << (MAX_WBITS + 2)) +
           ((size_t)1 << (8 + 9)) + 8192;
}

void encoding_gzip_free(struct encoding_gzip *z)
{
    if (z == NULL)
        return;
    deflateEnd(&z->zs);
    free(z);
}

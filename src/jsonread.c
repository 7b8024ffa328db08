/*
 * jsonread: the codec's JSON reader (include/potholed/jsonread.h).
 *
 * A strict RFC 8259 reader that builds the same jansson tree json_loadb
 * builds with JSON_REJECT_DUPLICATES | JSON_DECODE_ANY, for the codec to
 * walk.  It exists because jansson's reader went through a character
 * stream a byte at a time: 170 instructions a byte, two fifths of a small
 * request's whole cost (README, Benchmark).  This one scans the buffer in
 * place: plain strings are copied once, numbers are checked against the
 * grammar and then converted by strtod (reals) or by hand (integers).
 *
 * What it refuses, each with the line and column of the offending byte:
 * anything outside the grammar; bytes that are not UTF-8 (overlong forms,
 * surrogates, code points past U+10FFFF); control characters in strings;
 * \u0000 (the codec's strings are C strings); unpaired surrogate escapes;
 * duplicate object keys; nesting deeper than JSONREAD_MAX_DEPTH; integers
 * outside 64 bits and reals outside the double range (err->overflow).
 *
 * The tree lives in an arena.  jansson allocates through tree_malloc and
 * tree_free (set before main, so before any thread exists): while
 * jsonread_load builds a tree they take memory from the calling thread's
 * arena, a bump allocator whose first block is thread-local and whose
 * further blocks come from malloc, and free nothing; at any other time
 * they are malloc and free.  jsonread_release then drops the arena whole
 * without visiting the tree.  A small request's tree took some 40 mallocs
 * and as many frees, and the frees past the tcache's seven of a size sent
 * glibc into malloc_consolidate on the next large allocation: a tenth of
 * a cached request's instructions (README, Benchmark).
 */
#include "potholed/jsonread.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdalign.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* --- the arena ------------------------------------------------------------ */

#define ARENA_FIRST 16384          /* the thread-local block, bytes      */
#define ARENA_BLOCK_MAX (4u << 20) /* the largest block grown to, bytes  */
#define ARENA_ALIGN 16             /* every allocation's alignment       */

struct block {
    struct block *next; /* the block before it */
    size_t cap, used;
    alignas(ARENA_ALIGN) unsigned char data[];
};

struct arena {
    bool building;     /* jsonread_load is filling it: jansson allocates here */
    bool live;         /* it holds a tree not yet released */
    const json_t *tree; /* that tree's root */
    size_t used;       /* bytes of first in use */
    struct block *more; /* the malloc'd blocks, newest first */
    alignas(ARENA_ALIGN) unsigned char first[ARENA_FIRST];
};

static _Thread_local struct arena arena;

static bool in_arena(const struct arena *a, const void *p)
{
    uintptr_t u = (uintptr_t)p;

    if (u - (uintptr_t)a->first < ARENA_FIRST)
        return true;
    for (const struct block *b = a->more; b != NULL; b = b->next)
        if (u - (uintptr_t)b->data < b->cap)
            return true;
    return false;
}

/* n bytes of a, aligned; NULL when malloc fails (the reader then reports
 * "out of memory" like any allocation failure). */
static void *arena_alloc(struct arena *a, size_t n)
{
    struct block *b = a->more;
    size_t cap;

    if (n > SIZE_MAX - ARENA_ALIGN)
        return NULL;
    n = (n + ARENA_ALIGN - 1) & ~(size_t)(ARENA_ALIGN - 1);
    if (n == 0)
        n = ARENA_ALIGN;
    if (b == NULL && ARENA_FIRST - a->used >= n) {
        void *p = a->first + a->used;

        a->used += n;
        return p;
    }
    if (b != NULL && b->cap - b->used >= n) {
        void *p = b->data + b->used;

        b->used += n;
        return p;
    }
    /* A new block, twice the last (up to ARENA_BLOCK_MAX), or n. */
    cap = b != NULL ? b->cap : ARENA_FIRST;
    if (cap < ARENA_BLOCK_MAX)
        cap *= 2;
    if (cap < n)
        cap = n;
    if (cap > SIZE_MAX - sizeof(*b) || (b = malloc(sizeof(*b) + cap)) == NULL)
        return NULL;
    b->next = a->more;
    b->cap = cap;
    b->used = n;
    a->more = b;
    return b->data;
}

/* Empties a: the tree in it, if any, is gone. */
static void arena_reset(struct arena *a)
{
    while (a->more != NULL) {
        struct block *b = a->more;

        a->more = b->next;
        free(b);
    }
    a->used = 0;
    a->live = a->building = false;
    a->tree = NULL;
}

static void *tree_malloc(size_t n)
{
    struct arena *a = &arena;

    return a->building ? arena_alloc(a, n) : malloc(n);
}

static void tree_free(void *p)
{
    struct arena *a = &arena;

    if (p != NULL && !(a->live && in_arena(a, p)))
        free(p);
}

__attribute__((constructor)) static void use_the_arena(void)
{
    json_set_alloc_funcs(tree_malloc, tree_free);
}

/* Where the reader is: the member or element of each open container, so
 * that an error inside a well-formed document can name its JSON Pointer. */
struct frame {
    const char *key; /* the member's key (borrowed), or NULL: an element */
    size_t index;
};

struct rd {
    const unsigned char *p, *end, *start;
    int depth;
    struct frame path[JSONREAD_MAX_DEPTH + 1];
    struct jsonread_error *err;
};

/* The RFC 6901 pointer of the value being read into out (cut to fit). */
static void pointer(const struct rd *r, char *out, size_t len)
{
    size_t o = 0;

    out[0] = '\0';
    for (int d = 1; d <= r->depth && d <= JSONREAD_MAX_DEPTH; d++) {
        const struct frame *f = &r->path[d];
        char num[24];
        const char *k = f->key;

        if (o + 2 >= len)
            break;
        out[o++] = '/';
        if (k == NULL) {
            snprintf(num, sizeof(num), "%zu", f->index);
            k = num;
        }
        for (; *k && o + 3 < len; k++) {
            if (*k == '~' || *k == '/') {
                out[o++] = '~';
                out[o++] = *k == '~' ? '0' : '1';
            } else {
                out[o++] = *k;
            }
        }
        out[o] = '\0';
    }
    /* Never end inside a UTF-8 sequence. */
    while (o > 0 && ((unsigned char)out[o - 1] & 0xC0) == 0x80)
        o--;
    if (o > 0 && (unsigned char)out[o - 1] >= 0xC0)
        o--;
    out[o] = '\0';
}

/* Records the first error at byte at; always returns NULL. */
static json_t *fail_at(struct rd *r, const unsigned char *at, bool overflow,
                       const char *text)
{
    struct jsonread_error *e = r->err;
    const unsigned char *q, *line_start = r->start;
    int line = 1;

    if (e->text[0] != '\0')
        return NULL;
    for (q = r->start; q < at; q++)
        if (*q == '\n') {
            line++;
            line_start = q + 1;
        }
    e->line = line;
    e->column = (int)(at - line_start) + 1;
    e->position = (size_t)(at - r->start);
    e->overflow = overflow;
    snprintf(e->text, sizeof(e->text), "%s", text);
    return NULL;
}

static void skip_ws(struct rd *r)
{
    while (r->p < r->end &&
           (*r->p == ' ' || *r->p == '\n' || *r->p == '\r' || *r->p == '\t'))
        r->p++;
}

static json_t *value(struct rd *r);

/* The bytes of one UTF-8 sequence at p (its lead byte is >= 0x80) when it
 * is well formed and within end, else 0. */
static size_t utf8_seq(const unsigned char *p, const unsigned char *end)
{
    unsigned c = p[0];
    size_t n, i;
    uint32_t cp;

    if (c >= 0xC2 && c <= 0xDF) {
        n = 2;
        cp = c & 0x1F;
    } else if (c >= 0xE0 && c <= 0xEF) {
        n = 3;
        cp = c & 0x0F;
    } else if (c >= 0xF0 && c <= 0xF4) {
        n = 4;
        cp = c & 0x07;
    } else {
        return 0; /* a continuation byte, 0xC0, 0xC1 or past 0xF4 */
    }
    if ((size_t)(end - p) < n)
        return 0;
    for (i = 1; i < n; i++) {
        if ((p[i] & 0xC0) != 0x80)
            return 0;
        cp = cp << 6 | (p[i] & 0x3F);
    }
    if ((n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000) ||
        (cp >= 0xD800 && cp <= 0xDFFF) || cp > 0x10FFFF)
        return 0; /* overlong, a surrogate, or past Unicode */
    return n;
}

static int hex4(const unsigned char *p)
{
    int v = 0;

    for (int i = 0; i < 4; i++) {
        int c = p[i], d;

        if (c >= '0' && c <= '9')
            d = c - '0';
        else if (c >= 'a' && c <= 'f')
            d = c - 'a' + 10;
        else if (c >= 'A' && c <= 'F')
            d = c - 'A' + 10;
        else
            return -1;
        v = v << 4 | d;
    }
    return v;
}

static size_t put_utf8(char *o, uint32_t cp)
{
    if (cp < 0x80) {
        o[0] = (char)cp;
        return 1;
    }
    if (cp < 0x800) {
        o[0] = (char)(0xC0 | cp >> 6);
        o[1] = (char)(0x80 | (cp & 0x3F));
        return 2;
    }
    if (cp < 0x10000) {
        o[0] = (char)(0xE0 | cp >> 12);
        o[1] = (char)(0x80 | (cp >> 6 & 0x3F));
        o[2] = (char)(0x80 | (cp & 0x3F));
        return 3;
    }
    o[0] = (char)(0xF0 | cp >> 18);
    o[1] = (char)(0x80 | (cp >> 12 & 0x3F));
    o[2] = (char)(0x80 | (cp >> 6 & 0x3F));
    o[3] = (char)(0x80 | (cp & 0x3F));
    return 4;
}

/*
 * The string at r->p (its opening quote) into a malloc'd NUL-terminated
 * buffer (*len bytes before the NUL), r->p past the closing quote; NULL on
 * error.  The decoded form is never longer than the raw one (an escape of
 * 6 or 12 bytes yields at most 4), so one allocation of the raw length
 * suffices.
 */
static char *string_raw(struct rd *r, size_t *len)
{
    const unsigned char *s = ++r->p, *q = s;
    char *out, *o;

    /* Fast scan: the end of a string without escapes or control bytes. */
    while (q < r->end && *q != '"' && *q != '\\' && *q >= 0x20 && *q < 0x80)
        q++;
    if (q < r->end && *q == '"') {
        out = tree_malloc((size_t)(q - s) + 1);
        if (out == NULL) {
            fail_at(r, s, false, "out of memory");
            return NULL;
        }
        memcpy(out, s, (size_t)(q - s));
        out[q - s] = '\0';
        *len = (size_t)(q - s);
        r->p = q + 1;
        return out;
    }
    /* The general case, from the start: find the end, then decode. */
    for (q = s; q < r->end && *q != '"'; q++)
        if (*q == '\\' && q + 1 < r->end)
            q++;
    if (q >= r->end) {
        fail_at(r, s - 1, false, "unterminated string");
        return NULL;
    }
    out = tree_malloc((size_t)(q - s) + 1);
    if (out == NULL) {
        fail_at(r, s, false, "out of memory");
        return NULL;
    }
    o = out;
    for (const unsigned char *p = s; p < q;) {
        if (*p < 0x20) {
            fail_at(r, p, false, "control character in a string");
            goto bad;
        }
        if (*p >= 0x80) {
            size_t n = utf8_seq(p, q);

            if (n == 0) {
                fail_at(r, p, false, "invalid UTF-8 in a string");
                goto bad;
            }
            memcpy(o, p, n);
            o += n;
            p += n;
            continue;
        }
        if (*p != '\\') {
            *o++ = (char)*p++;
            continue;
        }
        switch (p[1]) {
        case '"':
        case '\\':
        case '/':
            *o++ = (char)p[1];
            p += 2;
            continue;
        case 'b':
            *o++ = '\b';
            p += 2;
            continue;
        case 'f':
            *o++ = '\f';
            p += 2;
            continue;
        case 'n':
            *o++ = '\n';
            p += 2;
            continue;
        case 'r':
            *o++ = '\r';
            p += 2;
            continue;
        case 't':
            *o++ = '\t';
            p += 2;
            continue;
        case 'u': {
            int hi = q - p >= 6 ? hex4(p + 2) : -1;
            uint32_t cp;

            if (hi < 0) {
                fail_at(r, p, false, "invalid \\u escape");
                goto bad;
            }
            p += 6;
            cp = (uint32_t)hi;
            if (cp >= 0xDC00 && cp <= 0xDFFF) {
                fail_at(r, p - 6, false, "unpaired surrogate escape");
                goto bad;
            }
            if (cp >= 0xD800 && cp <= 0xDBFF) {
                int lo = q - p >= 6 && p[0] == '\\' && p[1] == 'u'
                             ? hex4(p + 2)
                             : -1;

                if (lo < 0xDC00 || lo > 0xDFFF) {
                    fail_at(r, p - 6, false, "unpaired surrogate escape");
                    goto bad;
                }
                cp = 0x10000 + ((cp - 0xD800) << 10) + ((uint32_t)lo - 0xDC00);
                p += 6;
            }
            if (cp == 0) {
                fail_at(r, p - 6, false, "\\u0000 is not allowed");
                goto bad;
            }
            o += put_utf8(o, cp);
            continue;
        }
        default:
            fail_at(r, p, false, "invalid escape");
            goto bad;
        }
    }
    *o = '\0';
    *len = (size_t)(o - out);
    r->p = q + 1;
    return out;
bad:
    tree_free(out);
    return NULL;
}

static json_t *string(struct rd *r)
{
    size_t len;
    char *s = string_raw(r, &len);
    json_t *j;

    if (s == NULL)
        return NULL;
    j = json_stringn_nocheck(s, len);
    tree_free(s);
    if (j == NULL)
        return fail_at(r, r->p, false, "out of memory");
    return j;
}

/* A well-formed number [s, q) its type cannot hold. */
static json_t *overflow(struct rd *r, const unsigned char *s,
                        const unsigned char *q, const char *why)
{
    char text[sizeof(r->err->text)];
    int n = (int)(q - s);

    if (r->err->text[0] != '\0')
        return NULL;
    snprintf(text, sizeof(text), "the number %.*s%s is %s", n > 24 ? 24 : n,
             (const char *)s, n > 24 ? "..." : "", why);
    pointer(r, r->err->pointer, sizeof(r->err->pointer));
    return fail_at(r, s, true, text);
}

static bool is_digit(unsigned char c)
{
    return c >= '0' && c <= '9';
}

/*
 * Clinger's fast path for the real [s, q), whose grammar is checked: when
 * its digits without the point make an integer w <= 2^53 and its decimal
 * exponent e has |e| <= 22, both w and 10^|e| are exact doubles, so one
 * correctly rounded multiplication or division gives the double nearest
 * w x 10^e, which is what strtod returns.  Anything else is left to
 * strtod (false).  strtod took 360 instructions a number.
 */
static bool fast_real(const unsigned char *s, const unsigned char *q,
                      double *out)
{
    static const double P10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,
                                 1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                 1e12, 1e13, 1e14, 1e15, 1e16, 1e17,
                                 1e18, 1e19, 1e20, 1e21, 1e22};
    const unsigned char *p = s;
    bool neg = *p == '-';
    uint64_t w = 0;
    int sig = 0, e = 0;
    double x;

#if FLT_EVAL_METHOD != 0
    return false; /* double rounding would break the argument */
#endif
    p += neg;
    for (; p < q && is_digit(*p); p++) {
        if (w != 0 || *p != '0')
            sig++;
        w = w * 10 + (unsigned)(*p - '0');
        if (sig > 18)
            return false;
    }
    if (p < q && *p == '.')
        for (p++; p < q && is_digit(*p); p++) {
            if (w != 0 || *p != '0')
                sig++;
            w = w * 10 + (unsigned)(*p - '0');
            e--;
            if (sig > 18)
                return false;
        }
    if (p < q) { /* 'e' or 'E' */
        bool eneg = false;
        int x10 = 0, nd = 0;

        p++;
        if (*p == '+' || *p == '-')
            eneg = *p++ == '-';
        for (; p < q; p++, nd++) {
            if (nd == 4)
                return false;
            x10 = x10 * 10 + (*p - '0');
        }
        e += eneg ? -x10 : x10;
    }
    if (w > (uint64_t)1 << 53 || e < -22 || e > 22)
        return false;
    x = (double)w;
    x = e < 0 ? x / P10[-e] : x * P10[e];
    *out = neg ? -x : x;
    return true;
}

static json_t *number(struct rd *r)
{
    const unsigned char *s = r->p, *q = s;
    bool integral = true, neg = false;
    char small[64], *copy;
    size_t n;
    double x;
    json_t *j;

    if (*q == '-') {
        neg = true;
        q++;
    }
    if (q >= r->end || !is_digit(*q))
        return fail_at(r, s, false, "invalid number");
    if (*q == '0') {
        q++;
    } else {
        while (q < r->end && is_digit(*q))
            q++;
    }
    if (q < r->end && *q == '.') {
        integral = false;
        q++;
        if (q >= r->end || !is_digit(*q))
            return fail_at(r, s, false, "invalid number");
        while (q < r->end && is_digit(*q))
            q++;
    }
    if (q < r->end && (*q == 'e' || *q == 'E')) {
        integral = false;
        q++;
        if (q < r->end && (*q == '+' || *q == '-'))
            q++;
        if (q >= r->end || !is_digit(*q))
            return fail_at(r, s, false, "invalid number");
        while (q < r->end && is_digit(*q))
            q++;
    }
    r->p = q;
    if (integral) {
        /* By hand, within json_int_t: -2^63 .. 2^63 - 1. */
        uint64_t u = 0, limit = neg ? (uint64_t)INT64_MAX + 1 : INT64_MAX;

        for (const unsigned char *d = s + neg; d < q; d++) {
            unsigned digit = (unsigned)(*d - '0');

            if (u > (limit - digit) / 10)
                return overflow(r, s, q, "an integer beyond 64 bits");
            u = u * 10 + digit;
        }
        j = json_integer(neg ? (json_int_t)(0 - u) : (json_int_t)u);
        return j != NULL ? j : fail_at(r, s, false, "out of memory");
    }
    if (fast_real(s, q, &x)) {
        j = json_real(x);
        return j != NULL ? j : fail_at(r, s, false, "out of memory");
    }
    /* strtod wants a NUL after the number; the grammar is checked, so it
     * reads exactly these bytes (the C locale: the daemon never sets one). */
    n = (size_t)(q - s);
    copy = n < sizeof(small) ? small : tree_malloc(n + 1);
    if (copy == NULL)
        return fail_at(r, s, false, "out of memory");
    memcpy(copy, s, n);
    copy[n] = '\0';
    errno = 0;
    x = strtod(copy, NULL);
    if (copy != small)
        tree_free(copy);
    if (errno == ERANGE && isinf(x))
        return overflow(r, s, q, "beyond the range of a double");
    j = json_real(x);
    return j != NULL ? j : fail_at(r, s, false, "out of memory");
}

static json_t *literal(struct rd *r, const char *word, json_t *(*make)(void))
{
    size_t n = strlen(word);

    if ((size_t)(r->end - r->p) < n || memcmp(r->p, word, n) != 0)
        return fail_at(r, r->p, false, "invalid token");
    r->p += n;
    return make();
}

static json_t *object_in(struct rd *r, int level)
{
    const unsigned char *open = r->p++;
    json_t *o;

    o = json_object();
    if (o == NULL)
        return fail_at(r, open, false, "out of memory");
    skip_ws(r);
    if (r->p < r->end && *r->p == '}') {
        r->p++;
        return o;
    }
    for (;;) {
        const unsigned char *at;
        char *key;
        size_t klen;
        json_t *v;

        skip_ws(r);
        at = r->p;
        if (r->p >= r->end || *r->p != '"') {
            fail_at(r, r->p, false, "string or '}' expected");
            break;
        }
        key = string_raw(r, &klen);
        if (key == NULL)
            break;
        if (json_object_get(o, key) != NULL) {
            tree_free(key);
            fail_at(r, at, false, "duplicate object key");
            break;
        }
        skip_ws(r);
        if (r->p >= r->end || *r->p != ':') {
            tree_free(key);
            fail_at(r, r->p, false, "':' expected");
            break;
        }
        r->p++;
        r->path[level].key = key;
        v = value(r);
        r->path[level].key = NULL;
        if (v == NULL || json_object_set_new_nocheck(o, key, v) != 0) {
            tree_free(key);
            fail_at(r, r->p, false, "out of memory");
            break;
        }
        tree_free(key);
        skip_ws(r);
        if (r->p < r->end && *r->p == ',') {
            r->p++;
            continue;
        }
        if (r->p < r->end && *r->p == '}') {
            r->p++;
            return o;
        }
        fail_at(r, r->p, false, "',' or '}' expected");
        break;
    }
    json_decref(o);
    return NULL;
}

static json_t *array_in(struct rd *r, int level)
{
    const unsigned char *open = r->p++;
    json_t *a;

    a = json_array();
    if (a == NULL)
        return fail_at(r, open, false, "out of memory");
    skip_ws(r);
    if (r->p < r->end && *r->p == ']') {
        r->p++;
        return a;
    }
    for (size_t i = 0;; i++) {
        json_t *v;

        r->path[level].key = NULL;
        r->path[level].index = i;
        v = value(r);
        if (v == NULL || json_array_append_new(a, v) != 0) {
            fail_at(r, r->p, false, "out of memory");
            break;
        }
        skip_ws(r);
        if (r->p < r->end && *r->p == ',') {
            r->p++;
            continue;
        }
        if (r->p < r->end && *r->p == ']') {
            r->p++;
            return a;
        }
        fail_at(r, r->p, false, "',' or ']' expected");
        break;
    }
    json_decref(a);
    return NULL;
}

/* An object or an array one level deeper, the depth restored after it
 * whatever happens (path[level] is the frame of its members). */
static json_t *nested(struct rd *r, json_t *(*in)(struct rd *, int))
{
    int level = r->depth + 1;
    json_t *j;

    if (level > JSONREAD_MAX_DEPTH)
        return fail_at(r, r->p, false, "nested too deep");
    r->depth = level;
    r->path[level].key = NULL;
    r->path[level].index = 0;
    j = in(r, level);
    r->depth = level - 1;
    return j;
}

static json_t *value(struct rd *r)
{
    skip_ws(r);
    if (r->p >= r->end)
        return fail_at(r, r->p, false, "unexpected end of input");
    switch (*r->p) {
    case '{':
        return nested(r, object_in);
    case '[':
        return nested(r, array_in);
    case '"':
        return string(r);
    case 't':
        return literal(r, "true", json_true);
    case 'f':
        return literal(r, "false", json_false);
    case 'n':
        return literal(r, "null", json_null);
    default:
        if (*r->p == '-' || is_digit(*r->p))
            return number(r);
        return fail_at(r, r->p, false, "invalid token");
    }
}

static json_t *load(const char *buf, size_t len, struct jsonread_error *err)
{
    struct rd r;
    json_t *root;

    memset(err, 0, sizeof(*err));
    r.start = r.p = (const unsigned char *)buf;
    r.end = r.start + len;
    r.depth = 0;
    r.err = err;
    if (len >= 3 && memcmp(buf, "\xef\xbb\xbf", 3) == 0)
        return fail_at(&r, r.p, false,
                       "a byte order mark, which JSON over a network must "
                       "not have (RFC 8259 section 8.1)");
    root = value(&r);
    if (root == NULL) {
        if (err->text[0] == '\0')
            fail_at(&r, r.p, false, "invalid document");
        return NULL;
    }
    skip_ws(&r);
    if (r.p != r.end) {
        json_decref(root);
        return fail_at(&r, r.p, false, "end of input expected");
    }
    return root;
}

json_t *jsonread_load(const char *buf, size_t len, struct jsonread_error *err)
{
    struct arena *a = &arena;
    json_t *root;

    /* A thread holding a tree it has not released reads the next one into
     * malloc'd memory, as jansson would. */
    if (a->live)
        return load(buf, len, err);
    a->live = a->building = true;
    root = load(buf, len, err);
    a->building = false;
    if (root == NULL)
        arena_reset(a);
    else
        a->tree = root;
    return root;
}

void jsonread_release(json_t *root)
{
    struct arena *a = &arena;

    if (root == NULL)
        return;
    if (a->live && root == a->tree)
        arena_reset(a); /* the whole tree, unvisited */
    else
        json_decref(root);
}

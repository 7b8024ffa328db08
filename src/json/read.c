/*
 * jsonread: the codec's JSON reader (src/json/read.h).
 *
 * A strict RFC 8259 reader that accepts what json_loadb accepts with
 * JSON_REJECT_DUPLICATES | JSON_DECODE_ANY, into a read-only tree of its
 * own for the codec to walk.  It scans the buffer in place: strings are
 * copied once, numbers are checked against the grammar and then converted
 * by hand (integers, and reals an exact multiply or divide gives) or by
 * strtod.  It exists because jansson's reader went a byte at a time
 * through a character stream (170 instructions a byte), and jansson's
 * tree cost a malloc and a free for every value, a hashed insertion for
 * every member, and a walk to free it (docs/performance.md).
 *
 * What it refuses, each with the line and column of the offending byte:
 * anything outside the grammar; bytes that are not UTF-8 (overlong forms,
 * surrogates, code points past U+10FFFF); control characters in strings;
 * \u0000 (the codec's strings are C strings); unpaired surrogate escapes;
 * duplicate object keys; nesting deeper than JSONREAD_MAX_DEPTH; integers
 * outside 64 bits and reals outside the double range (err->overflow).
 *
 * The tree lives in an arena: a bump allocator whose first block is the
 * calling thread's (thread-local, reused by every load on the thread) and
 * whose further blocks come from malloc.  A thread that loads a tree while
 * it holds another gets an arena of malloc'd blocks only.  Releasing a
 * tree frees the arena's blocks without visiting the tree.
 */
#include "json/read.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>

#include "json/utf8.h"

/* --- the arena ------------------------------------------------------------ */

#define ARENA_FIRST     16384      /* the thread-local block, bytes     */
#define ARENA_BLOCK_MAX (4u << 20) /* the largest block grown to, bytes */
#define ARENA_ALIGN     8          /* every allocation's alignment      */

struct block {
    struct block *next; /* the block before it */
    size_t cap, used;
    double data[]; /* aligned for any value of the tree */
};

struct arena {
    unsigned char *first; /* NULL for an arena of malloc'd blocks only */
    size_t first_cap, used;
    struct block *more; /* the malloc'd blocks, newest first */
    bool live;          /* holds a tree not yet released */
};

/* What jsonread_load returns points into one of these, so that release
 * finds the tree's arena. */
struct tree {
    struct arena *arena;
    struct jv root;
};

static _Thread_local struct {
    struct arena a;
    double first[ARENA_FIRST / sizeof(double)];
} thread_arena;

/* n bytes of a, aligned; NULL when malloc fails (the reader then reports
 * "out of memory"). */
static void *arena_alloc(struct arena *a, size_t n)
{
    struct block *b = a->more;
    size_t cap;

    if (n > SIZE_MAX / 2)
        return NULL;
    n = (n + ARENA_ALIGN - 1) & ~(size_t)(ARENA_ALIGN - 1);
    if (b == NULL && a->first_cap - a->used >= n) {
        void *p = a->first + a->used;

        a->used += n;
        return p;
    }
    if (b != NULL && b->cap - b->used >= n) {
        void *p = (unsigned char *)b->data + b->used;

        b->used += n;
        return p;
    }
    /* A new block, twice the last (up to ARENA_BLOCK_MAX), or n. */
    cap = b != NULL ? b->cap : a->first_cap > 0 ? a->first_cap : 4096;
    if (cap < ARENA_BLOCK_MAX)
        cap *= 2;
    if (cap < n)
        cap = n;
    if ((b = malloc(sizeof(*b) + cap)) == NULL)
        return NULL;
    b->next = a->more;
    b->cap = cap;
    b->used = n;
    a->more = b;
    return b->data;
}

/* Frees a's blocks: whatever was in it is gone. */
static void arena_reset(struct arena *a)
{
    while (a->more != NULL) {
        struct block *b = a->more;

        a->more = b->next;
        free(b);
    }
    a->used = 0;
    a->live = false;
}

/* --- hashing keys, for the duplicate check of large objects ---------------
 * SipHash-1-3 (Aumasson and Bernstein) with a key drawn once a process, so
 * a client cannot choose keys that collide: one bucket for all of them
 * would make the check quadratic. */

static uint64_t sip_key[2];
static pthread_once_t sip_once = PTHREAD_ONCE_INIT;

static void sip_init(void)
{
    if (getrandom(sip_key, sizeof(sip_key), 0) != (ssize_t)sizeof(sip_key)) {
        struct timespec t;

        clock_gettime(CLOCK_REALTIME, &t);
        sip_key[0] = (uint64_t)t.tv_nsec * UINT64_C(0x9E3779B97F4A7C15) ^
                     (uint64_t)(uintptr_t)&t;
        sip_key[1] = (uint64_t)t.tv_sec ^ (uint64_t)(uintptr_t)sip_key;
    }
}

#define ROTL(x, b) (uint64_t)(((x) << (b)) | ((x) >> (64 - (b))))
#define SIPROUND                                                               \
    do {                                                                       \
        v0 += v1;                                                              \
        v1 = ROTL(v1, 13);                                                     \
        v1 ^= v0;                                                              \
        v0 = ROTL(v0, 32);                                                     \
        v2 += v3;                                                              \
        v3 = ROTL(v3, 16);                                                     \
        v3 ^= v2;                                                              \
        v0 += v3;                                                              \
        v3 = ROTL(v3, 21);                                                     \
        v3 ^= v0;                                                              \
        v2 += v1;                                                              \
        v1 = ROTL(v1, 17);                                                     \
        v1 ^= v2;                                                              \
        v2 = ROTL(v2, 32);                                                     \
    } while (0)

static uint64_t key_hash(const char *key, size_t n)
{
    const unsigned char *p = (const unsigned char *)key;
    uint64_t v0 = sip_key[0] ^ UINT64_C(0x736f6d6570736575),
             v1 = sip_key[1] ^ UINT64_C(0x646f72616e646f6d),
             v2 = sip_key[0] ^ UINT64_C(0x6c7967656e657261),
             v3 = sip_key[1] ^ UINT64_C(0x7465646279746573), m;
    size_t i = 0;

    for (; i + 8 <= n; i += 8) {
        m = 0;
        for (int k = 0; k < 8; k++)
            m |= (uint64_t)p[i + k] << (8 * k);
        v3 ^= m;
        SIPROUND;
        v0 ^= m;
    }
    m = (uint64_t)n << 56;
    for (int k = 0; i + (size_t)k < n; k++)
        m |= (uint64_t)p[i + (size_t)k] << (8 * k);
    v3 ^= m;
    SIPROUND;
    v0 ^= m;
    v2 ^= 0xFF;
    SIPROUND;
    SIPROUND;
    SIPROUND;
    return v0 ^ v1 ^ v2 ^ v3;
}

/* --- the reader ------------------------------------------------------------
 */

/* The members of an object longer than this are checked for duplicates
 * through a hash table instead of one by one. */
#define LINEAR_KEYS 16
/* The children of the open containers start on the reader's stack. */
#define STACK_CHILDREN 128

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
    struct arena *a; /* where the tree goes */
    /* The children read so far of the open containers, innermost last
     * (an array's without keys): each container takes its own off the top
     * when it closes. */
    struct jv_member *kids;
    size_t nkids, capkids;
    struct jv_member kids0[STACK_CHILDREN];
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
static const struct jv *fail_at(struct rd *r, const unsigned char *at,
                                bool overflow, const char *text)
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

static const struct jv *value(struct rd *r);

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
 * The string at r->p (its opening quote) into a NUL-terminated buffer of
 * the arena (*len bytes before the NUL), r->p past the closing quote; NULL
 * on error.  The decoded form is never longer than the raw one (an escape of
 * 6 or 12 bytes yields at most 4), so one allocation of the raw length
 * suffices.
 */
static char *string_raw(struct rd *r, size_t *len)
{
    const unsigned char *s = ++r->p, *q = s;
    char *out, *o;

    /* Fast scan: the end of a string without escapes or control bytes. */
    q += utf8_plain_run(q, r->end);
    if (q < r->end && *q == '"') {
        out = arena_alloc(r->a, (size_t)(q - s) + 1);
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
    out = arena_alloc(r->a, (size_t)(q - s) + 1);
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
                int lo = q - p >= 6 && p[0] == '\\' && p[1] == 'u' ? hex4(p + 2)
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
    return NULL; /* out stays in the arena, which the failed load drops */
}

/* A new value of type t, or NULL (out of memory reported). */
static struct jv *node(struct rd *r, enum jv_type t)
{
    struct jv *j = arena_alloc(r->a, sizeof(*j));

    if (j == NULL) {
        fail_at(r, r->p, false, "out of memory");
        return NULL;
    }
    j->type = t;
    j->n = 0;
    return j;
}

static const struct jv *string(struct rd *r)
{
    size_t len;
    char *s = string_raw(r, &len);
    struct jv *j;

    if (s == NULL || (j = node(r, JV_STRING)) == NULL)
        return NULL;
    j->n = len;
    j->u.s = s;
    return j;
}

/* A well-formed number [s, q) its type cannot hold. */
static const struct jv *overflow(struct rd *r, const unsigned char *s,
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
    static const double P10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                 1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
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

static const struct jv *number(struct rd *r)
{
    const unsigned char *s = r->p, *q = s;
    bool integral = true, neg = false;
    char small[64], *copy;
    size_t n;
    double x;
    struct jv *j;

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
        /* By hand, within 64 bits: -2^63 .. 2^63 - 1. */
        uint64_t u = 0, limit = neg ? (uint64_t)INT64_MAX + 1 : INT64_MAX;

        for (const unsigned char *d = s + neg; d < q; d++) {
            unsigned digit = (unsigned)(*d - '0');

            if (u > (limit - digit) / 10)
                return overflow(r, s, q, "an integer beyond 64 bits");
            u = u * 10 + digit;
        }
        if ((j = node(r, JV_INTEGER)) != NULL)
            j->u.i = neg ? (long long)(0 - u) : (long long)u;
        return j;
    }
    if (fast_real(s, q, &x)) {
        if ((j = node(r, JV_REAL)) != NULL)
            j->u.r = x;
        return j;
    }
    /* strtod wants a NUL after the number; the grammar is checked, so it
     * reads exactly these bytes (the C locale: the daemon never sets one). */
    n = (size_t)(q - s);
    copy = n < sizeof(small) ? small : arena_alloc(r->a, n + 1);
    if (copy == NULL)
        return fail_at(r, s, false, "out of memory");
    memcpy(copy, s, n);
    copy[n] = '\0';
    errno = 0;
    x = strtod(copy, NULL);
    if (errno == ERANGE && isinf(x))
        return overflow(r, s, q, "beyond the range of a double");
    if ((j = node(r, JV_REAL)) != NULL)
        j->u.r = x;
    return j;
}

static const struct jv TRUE_V = {JV_TRUE, 0, {0}}, FALSE_V = {JV_FALSE, 0, {0}},
                       NULL_V = {JV_NULL, 0, {0}};

static const struct jv *literal(struct rd *r, const char *word,
                                const struct jv *v)
{
    size_t n = strlen(word);

    if ((size_t)(r->end - r->p) < n || memcmp(r->p, word, n) != 0)
        return fail_at(r, r->p, false, "invalid token");
    r->p += n;
    return v;
}

/* Room for one more child (false: out of memory, reported).  The stack
 * doubles; its first storage, kids0, is inside struct rd. */
static bool more_kids(struct rd *r)
{
    size_t bytes = 2 * r->capkids * sizeof(*r->kids);
    struct jv_member *k;

    if (r->nkids < r->capkids)
        return true;
    k = r->kids == r->kids0 ? malloc(bytes) : realloc(r->kids, bytes);
    if (k == NULL) {
        fail_at(r, r->p, false, "out of memory");
        return false;
    }
    if (r->kids == r->kids0)
        memcpy(k, r->kids0, sizeof(r->kids0));
    r->kids = k;
    r->capkids *= 2;
    return true;
}

/* The duplicate check of one object's keys: one by one while there are
 * few, then through an open-addressing table of their indices (+1, 0 is
 * empty) that grows to keep at most half of it full. */
struct keyset {
    size_t *slot;
    size_t cap; /* a power of two, or 0: no table yet */
};

/* Enters key i of m; false when it is there already. */
static bool keyset_put(struct keyset *ks, const struct jv_member *m, size_t i)
{
    const char *k = m[i].key;
    size_t h = (size_t)key_hash(k, strlen(k));

    for (size_t at = h & (ks->cap - 1);; at = (at + 1) & (ks->cap - 1)) {
        if (ks->slot[at] == 0) {
            ks->slot[at] = i + 1;
            return true;
        }
        if (strcmp(m[ks->slot[at] - 1].key, k) == 0)
            return false;
    }
}

/* Whether key i of m[0 .. i] repeats an earlier one; false also when the
 * table cannot grow, and then *oom. */
static bool repeats(struct keyset *ks, const struct jv_member *m, size_t i,
                    bool *oom)
{
    if (i < LINEAR_KEYS) {
        for (size_t j = 0; j < i; j++)
            if (m[j].key[0] == m[i].key[0] && strcmp(m[j].key, m[i].key) == 0)
                return true;
        return false;
    }
    if (2 * (i + 1) > ks->cap) { /* a new table, of all the keys so far */
        size_t cap = ks->cap ? 2 * ks->cap : 4 * LINEAR_KEYS;
        size_t *slot = calloc(cap, sizeof(*slot));

        if (slot == NULL) {
            *oom = true;
            return false;
        }
        pthread_once(&sip_once, sip_init);
        free(ks->slot);
        ks->slot = slot;
        ks->cap = cap;
        for (size_t j = 0; j < i; j++)
            keyset_put(ks, m, j); /* distinct: checked as they came */
    }
    return !keyset_put(ks, m, i);
}

static const struct jv *object_in(struct rd *r, int level)
{
    size_t base = r->nkids, count;
    struct keyset ks = {NULL, 0};
    struct jv_member *members;
    struct jv *o;

    r->p++;
    skip_ws(r);
    if (r->p < r->end && *r->p == '}') {
        r->p++;
        return node(r, JV_OBJECT);
    }
    for (;;) {
        const unsigned char *at;
        const struct jv *v;
        char *key;
        size_t klen;
        bool oom = false;

        skip_ws(r);
        at = r->p;
        if (r->p >= r->end || *r->p != '"') {
            fail_at(r, r->p, false, "string or '}' expected");
            break;
        }
        key = string_raw(r, &klen);
        if (key == NULL || !more_kids(r))
            break;
        r->kids[r->nkids].key = key;
        r->kids[r->nkids].value = NULL;
        if (repeats(&ks, r->kids + base, r->nkids - base, &oom)) {
            fail_at(r, at, false, "duplicate object key");
            break;
        }
        if (oom) {
            fail_at(r, at, false, "out of memory");
            break;
        }
        r->nkids++;
        skip_ws(r);
        if (r->p >= r->end || *r->p != ':') {
            fail_at(r, r->p, false, "':' expected");
            break;
        }
        r->p++;
        r->path[level].key = key;
        v = value(r);
        r->path[level].key = NULL;
        if (v == NULL)
            break;
        r->kids[r->nkids - 1].value = v; /* value() may have moved kids */
        skip_ws(r);
        if (r->p < r->end && *r->p == ',') {
            r->p++;
            continue;
        }
        if (r->p < r->end && *r->p == '}') {
            r->p++;
            free(ks.slot);
            count = r->nkids - base;
            members = arena_alloc(r->a, count * sizeof(*members));
            if (members == NULL || (o = node(r, JV_OBJECT)) == NULL) {
                fail_at(r, r->p, false, "out of memory");
                r->nkids = base;
                return NULL;
            }
            memcpy(members, r->kids + base, count * sizeof(*members));
            r->nkids = base;
            o->n = count;
            o->u.members = members;
            return o;
        }
        fail_at(r, r->p, false, "',' or '}' expected");
        break;
    }
    free(ks.slot);
    r->nkids = base;
    return NULL;
}

static const struct jv *array_in(struct rd *r, int level)
{
    size_t base = r->nkids, count;
    const struct jv **items;
    struct jv *a;

    r->p++;
    skip_ws(r);
    if (r->p < r->end && *r->p == ']') {
        r->p++;
        return node(r, JV_ARRAY);
    }
    for (size_t i = 0;; i++) {
        const struct jv *v;

        r->path[level].key = NULL;
        r->path[level].index = i;
        v = value(r);
        if (v == NULL || !more_kids(r))
            break;
        r->kids[r->nkids++].value = v;
        skip_ws(r);
        if (r->p < r->end && *r->p == ',') {
            r->p++;
            continue;
        }
        if (r->p < r->end && *r->p == ']') {
            r->p++;
            count = r->nkids - base;
            items = arena_alloc(r->a, count * sizeof(*items));
            if (items == NULL || (a = node(r, JV_ARRAY)) == NULL) {
                fail_at(r, r->p, false, "out of memory");
                r->nkids = base;
                return NULL;
            }
            for (size_t e = 0; e < count; e++)
                items[e] = r->kids[base + e].value;
            r->nkids = base;
            a->n = count;
            a->u.items = (const struct jv *const *)items;
            return a;
        }
        fail_at(r, r->p, false, "',' or ']' expected");
        break;
    }
    r->nkids = base;
    return NULL;
}

/* An object or an array one level deeper, the depth restored after it
 * whatever happens (path[level] is the frame of its members). */
static const struct jv *nested(struct rd *r,
                               const struct jv *(*in)(struct rd *, int))
{
    int level = r->depth + 1;
    const struct jv *j;

    if (level > JSONREAD_MAX_DEPTH)
        return fail_at(r, r->p, false, "nested too deep");
    r->depth = level;
    r->path[level].key = NULL;
    r->path[level].index = 0;
    j = in(r, level);
    r->depth = level - 1;
    return j;
}

static const struct jv *value(struct rd *r)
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
        return literal(r, "true", &TRUE_V);
    case 'f':
        return literal(r, "false", &FALSE_V);
    case 'n':
        return literal(r, "null", &NULL_V);
    default:
        if (*r->p == '-' || is_digit(*r->p))
            return number(r);
        return fail_at(r, r->p, false, "invalid token");
    }
}

/* The tree of buf in r->a, its root in a struct tree; NULL on error. */
static const struct jv *load(struct rd *r, const char *buf, size_t len)
{
    const struct jv *root;
    struct tree *t;

    if (len >= 3 && memcmp(buf, "\xef\xbb\xbf", 3) == 0)
        return fail_at(r, r->p, false,
                       "a byte order mark, which JSON over a network must "
                       "not have (RFC 8259 section 8.1)");
    root = value(r);
    if (root == NULL) {
        if (r->err->text[0] == '\0')
            fail_at(r, r->p, false, "invalid document");
        return NULL;
    }
    skip_ws(r);
    if (r->p != r->end)
        return fail_at(r, r->p, false, "end of input expected");
    if ((t = arena_alloc(r->a, sizeof(*t))) == NULL)
        return fail_at(r, r->p, false, "out of memory");
    t->arena = r->a;
    t->root = *root;
    return &t->root;
}

const struct jv *jsonread_load(const char *buf, size_t len,
                               struct jsonread_error *err)
{
    struct arena *a = &thread_arena.a;
    const struct jv *root;
    struct rd rd, *r = &rd; /* 3 kB of stack with its stack */

    memset(err, 0, sizeof(*err));
    if (!a->live) {
        a->first = (unsigned char *)thread_arena.first;
        a->first_cap = sizeof(thread_arena.first);
    } else if ((a = calloc(1, sizeof(*a))) == NULL) {
        err->line = err->column = 1;
        snprintf(err->text, sizeof(err->text), "out of memory");
        return NULL;
    }
    a->live = true;
    r->start = r->p = (const unsigned char *)buf;
    r->end = r->start + len;
    r->depth = 0;
    r->err = err;
    r->a = a;
    r->kids = r->kids0;
    r->nkids = 0;
    r->capkids = STACK_CHILDREN;
    root = load(r, buf, len);
    if (r->kids != r->kids0)
        free(r->kids);
    if (root == NULL) {
        arena_reset(a);
        if (a != &thread_arena.a)
            free(a);
    }
    return root;
}

void jsonread_release(const struct jv *root)
{
    const struct tree *t;
    struct arena *a;

    if (root == NULL)
        return;
    t = (const struct tree *)(const void *)((const char *)root -
                                            offsetof(struct tree, root));
    a = t->arena;
    arena_reset(a);
    if (a != &thread_arena.a)
        free(a);
}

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
 */
#include "potholed/jsonread.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
        out = malloc((size_t)(q - s) + 1);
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
    out = malloc((size_t)(q - s) + 1);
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
    free(out);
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
    free(s);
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
    /* strtod wants a NUL after the number; the grammar is checked, so it
     * reads exactly these bytes (the C locale: the daemon never sets one). */
    n = (size_t)(q - s);
    copy = n < sizeof(small) ? small : malloc(n + 1);
    if (copy == NULL)
        return fail_at(r, s, false, "out of memory");
    memcpy(copy, s, n);
    copy[n] = '\0';
    errno = 0;
    x = strtod(copy, NULL);
    if (copy != small)
        free(copy);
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
            free(key);
            fail_at(r, at, false, "duplicate object key");
            break;
        }
        skip_ws(r);
        if (r->p >= r->end || *r->p != ':') {
            free(key);
            fail_at(r, r->p, false, "':' expected");
            break;
        }
        r->p++;
        r->path[level].key = key;
        v = value(r);
        r->path[level].key = NULL;
        if (v == NULL || json_object_set_new_nocheck(o, key, v) != 0) {
            free(key);
            fail_at(r, r->p, false, "out of memory");
            break;
        }
        free(key);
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

json_t *jsonread_load(const char *buf, size_t len, struct jsonread_error *err)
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

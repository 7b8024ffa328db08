/*
 * write: the bounded buffer's growth and its string escaping (write.h).
 */
#include "json/write.h"

#include <stdlib.h>

#include "json/utf8.h"

/* The first allocation of a buffer made without a size hint. */
#define WRITE_INITIAL 4096

bool write_init(struct write *w, size_t initial, size_t max)
{
    *w = (struct write){NULL, 0, 0, max, WRITE_OK};
    if (initial == 0)
        return true;
    if (max != SIZE_MAX && initial > max + 1)
        initial = max + 1; /* never more than the text and its NUL */
    w->buf = malloc(initial);
    if (w->buf == NULL) {
        w->status = WRITE_NOMEM;
        return false;
    }
    w->cap = initial;
    return true;
}

bool write_grow(struct write *w, size_t n)
{
    /* The largest buffer the maximum allows: the text and its NUL. */
    size_t limit = w->max == SIZE_MAX ? SIZE_MAX : w->max + 1;
    size_t cap = w->cap ? w->cap : WRITE_INITIAL;
    char *b;

    while (w->len + n >= cap) {
        if (cap > SIZE_MAX / 2) {
            w->status = WRITE_NOMEM;
            return false;
        }
        cap *= 2;
    }
    if (cap > limit)
        cap = limit; /* write_room checked that len + n fits in it */
    b = realloc(w->buf, cap);
    if (b == NULL) {
        w->status = WRITE_NOMEM;
        return false;
    }
    w->buf = b;
    w->cap = cap;
    return true;
}

char *write_finish(struct write *w, size_t *len)
{
    char *s;

    if (w->status == WRITE_OK && write_room(w, 0)) {
        w->buf[w->len] = '\0';
        if (len != NULL)
            *len = w->len;
        s = w->buf;
        w->buf = NULL;
        w->cap = 0;
        return s;
    }
    write_free(w);
    return NULL;
}

void write_free(struct write *w)
{
    free(w->buf);
    w->buf = NULL;
    w->len = w->cap = 0;
}

void write_reals_bounded(struct write *w, const double *x, size_t n)
{
    size_t start = w->len;

    write_char(w, '[');
    for (size_t i = 0; i < n && w->status == WRITE_OK; i++) {
        if (i > 0)
            write_char(w, ',');
        write_real(w, x[i]);
    }
    write_char(w, ']');
    if (w->status != WRITE_OK)
        w->len = start; /* no half list */
}

/* How many numbers a piece of room bytes has space for, with a comma
 * each and the brackets (write_reals' room: DTOA_BUFSIZE a number). */
static size_t reals_fitting(size_t room)
{
    return room < 2 ? 0 : (room - 2) / (DTOA_BUFSIZE + 1);
}

bool write_reals_part(struct write *w, const double *x, size_t n, size_t *at,
                      size_t until)
{
    size_t i = *at; /* tokens: 0 '[', 1 .. n the numbers, n + 1 ']' */

    if (w->status != WRITE_OK)
        return false;
    if (i == 0 && (until == SIZE_MAX ||
                   (w->len < until && n <= reals_fitting(until - w->len)))) {
        write_reals(w, x, n);
        *at = n + 2;
        return w->status == WRITE_OK;
    }
    while (i < n + 2 && w->len < until && w->status == WRITE_OK) {
        size_t c, len;
        char *p;

        if (i == 0 || i == n + 1) {
            write_char(w, i == 0 ? '[' : ']');
            i++;
            continue;
        }
        /* As many numbers as fit before until, one at least. */
        c = reals_fitting(until - w->len);
        if (c == 0)
            c = 1;
        if (c > n + 1 - i)
            c = n + 1 - i;
        if (!write_room(w, 1 + c * (DTOA_BUFSIZE + 1)))
            break;
        p = w->buf + w->len;
        if (i > 1)
            *p++ = ',';
        len = dtoa_format_list(x + i - 1, c, p);
        if (len == (size_t)-1) { /* a non-finite number */
            w->status = WRITE_INVALID;
            break;
        }
        w->len = (size_t)(p + len - w->buf);
        i += c;
    }
    *at = i;
    return i == n + 2 && w->status == WRITE_OK;
}

/* A character past ASCII, cp, as \uXXXX (a surrogate pair past U+FFFF),
 * as jansson's JSON_ENSURE_ASCII wrote it. */
static void write_u_escape(struct write *w, uint32_t cp)
{
    static const char HEX[] = "0123456789ABCDEF";
    uint32_t units[2] = {cp, 0};
    size_t nu = 1;

    if (cp >= 0x10000) {
        cp -= 0x10000;
        units[0] = 0xD800 | (cp >> 10);
        units[1] = 0xDC00 | (cp & 0x3FF);
        nu = 2;
    }
    for (size_t j = 0; j < nu; j++) {
        char esc[6] = {'\\',
                       'u',
                       HEX[units[j] >> 12 & 0xF],
                       HEX[units[j] >> 8 & 0xF],
                       HEX[units[j] >> 4 & 0xF],
                       HEX[units[j] & 0xF]};

        write_bytes(w, esc, sizeof(esc));
    }
}

/* The JSON string of s, n bytes; with ascii, every character past ASCII
 * escaped. */
static void string(struct write *w, const char *s, size_t n, bool ascii)
{
    static const char HEX[] = "0123456789ABCDEF";
    const unsigned char *u = (const unsigned char *)s;
    size_t i = 0, run = 0, start = w->len;

    write_char(w, '"');
    while (i < n && w->status == WRITE_OK) {
        unsigned char c;
        char esc[6] = {'\\', 'u', '0', '0', 0, 0};

        /* Plain ASCII, the common case: one scan over the run, eight
         * bytes at a time, with no status check a byte. */
        i += utf8_plain_run(u + i, u + n);
        if (i == n)
            break;
        c = u[i];
        if (c >= 0x80) {
            size_t len = utf8_seq(u + i, u + n);

            if (len == 0) {
                w->status = WRITE_INVALID;
                break;
            }
            if (ascii) {
                uint32_t cp = c & (len == 2 ? 0x1F : len == 3 ? 0x0F : 0x07);

                for (size_t j = 1; j < len; j++)
                    cp = cp << 6 | (u[i + j] & 0x3F);
                write_bytes(w, s + run, i - run);
                write_u_escape(w, cp);
                run = i += len;
                continue;
            }
            i += len;
            continue;
        }
        write_bytes(w, s + run, i - run);
        switch (u[i]) {
        case '"':
            WRITE_LIT(w, "\\\"");
            break;
        case '\\':
            WRITE_LIT(w, "\\\\");
            break;
        case '\b':
            WRITE_LIT(w, "\\b");
            break;
        case '\f':
            WRITE_LIT(w, "\\f");
            break;
        case '\n':
            WRITE_LIT(w, "\\n");
            break;
        case '\r':
            WRITE_LIT(w, "\\r");
            break;
        case '\t':
            WRITE_LIT(w, "\\t");
            break;
        default:
            esc[4] = HEX[u[i] >> 4];
            esc[5] = HEX[u[i] & 0xF];
            write_bytes(w, esc, sizeof(esc));
        }
        run = ++i;
    }
    write_bytes(w, s + run, n - run);
    write_char(w, '"');
    if (w->status != WRITE_OK)
        w->len = start; /* no half string */
}

void write_string(struct write *w, const char *s, size_t n)
{
    string(w, s, n, false);
}

void write_cstring(struct write *w, const char *s)
{
    if (s == NULL) {
        if (w->status == WRITE_OK)
            w->status = WRITE_INVALID;
        return;
    }
    string(w, s, strlen(s), false);
}

void write_cstring_ascii(struct write *w, const char *s)
{
    if (s == NULL) {
        if (w->status == WRITE_OK)
            w->status = WRITE_INVALID;
        return;
    }
    string(w, s, strlen(s), true);
}

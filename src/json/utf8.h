/*
 * utf8: the JSON layer's one UTF-8 validator, shared by the reader
 * (read.c), the writer (write.c) and the decoder's JSON Pointers.
 */
#ifndef POTHOLED_JSON_UTF8_H
#define POTHOLED_JSON_UTF8_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

/*
 * The length of the run of plain bytes at p (before end): printable ASCII,
 * 0x20 <= c < 0x80, neither '"' nor '\\', the bytes a JSON string holds as
 * they are.  Eight at a time while it can (a word has a byte below 0x20,
 * at or above 0x80, or equal to one of the two exactly when the usual
 * borrow tests below say so), then one at a time up to the first byte
 * that is not plain.
 */
static inline size_t utf8_plain_run(const unsigned char *p,
                                    const unsigned char *end)
{
    const uint64_t ones = 0x0101010101010101ULL, high = ones * 0x80;
    const unsigned char *q = p;

    while (end - q >= 8) {
        uint64_t x, quote, slash;

        memcpy(&x, q, 8);
        quote = x ^ (ones * '"');
        slash = x ^ (ones * '\\');
        if (((x | ((x - ones * 0x20) & ~x) | ((quote - ones) & ~quote) |
              ((slash - ones) & ~slash)) &
             high) != 0)
            break;
        q += 8;
    }
    while (q < end && (unsigned char)(*q - 0x20) < 0x60 && *q != '"' &&
           *q != '\\')
        q++;
    return (size_t)(q - p);
}

/* Bytes in the UTF-8 sequence that starts with lead (1 for ASCII), by the
 * lead byte alone: for walking text already validated, or for cutting it. */
static inline size_t utf8_len(unsigned char lead)
{
    return lead < 0x80 ? 1 : lead >= 0xF0 ? 4 : lead >= 0xE0 ? 3 : 2;
}

/* The bytes of one UTF-8 sequence at p (its lead byte is >= 0x80) when it
 * is well formed and within end, else 0: no overlong forms, no surrogates,
 * nothing above U+10FFFF (the rules jansson applied). */
static inline size_t utf8_seq(const unsigned char *p, const unsigned char *end)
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

#endif

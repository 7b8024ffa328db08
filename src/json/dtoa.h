/*
 * dtoa: doubles to the shortest decimal text that reads back exactly.
 *
 * dtoa_format writes a finite x as the shortest decimal that strtod gives
 * back as the same double, and of those the nearest to x, ties to even
 * (Schubfach: the digits Python's repr and Java's Double.toString print).
 * The form mirrors what printf("%.17g") and jansson printed before: plain
 * notation for decimal exponents -4 to 16, with ".0" after an integral
 * value ("0.0", "-0.0", "20.0"), else d.ddde-7 / d.ddde300 (no '+', no
 * leading exponent zeros).  Every output is valid JSON and contains '.' or
 * 'e', so it parses as a real.  At most 24 characters plus the NUL.
 */
#ifndef POTHOLED_DTOA_H
#define POTHOLED_DTOA_H

#include <stddef.h>

/* Bytes dtoa_format may write: the text, its NUL, and scratch bytes past
 * them that the caller's next write overwrites. */
#define DTOA_BUFSIZE 40

/*
 * Writes x NUL-terminated into out and returns its length (at most 24);
 * for a NaN or an infinity writes "" and returns 0.
 */
size_t dtoa_format(double x, char out[DTOA_BUFSIZE]);

/*
 * Writes x[0 .. n-1] as dtoa_format does, separated by commas, at out,
 * which has room for n * (DTOA_BUFSIZE + 1) bytes, and returns the length
 * (no NUL); or returns (size_t)-1 at the first NaN or infinity.  The
 * formatting is inlined into the loop: a call a number was a tenth of the
 * cost of the 23,000 numbers of a 1000-point curve document.
 */
size_t dtoa_format_list(const double *x, size_t n, char *out);

#endif

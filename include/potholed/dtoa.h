/*
 * dtoa: doubles to the shortest-ish decimal text that reads back exactly.
 *
 * dtoa_format writes a finite x so that strtod gives back the same double
 * (Grisu2: always round-trips, and is the shortest such string for almost
 * every double; a few come out one digit longer).  The form mirrors what
 * printf("%.17g") and jansson printed before: plain notation for decimal
 * exponents -4 to 16, with ".0" after an integral value ("0.0", "-0.0",
 * "20.0"), else d.ddde-7 / d.ddde300 (no '+', no leading exponent zeros).
 * Every output is valid JSON and contains '.' or 'e', so it parses as a
 * real.  At most 24 characters plus the NUL.
 */
#ifndef POTHOLED_DTOA_H
#define POTHOLED_DTOA_H

#include <stddef.h>

/* Bytes dtoa_format may write, NUL included. */
#define DTOA_BUFSIZE 32

/*
 * Writes x NUL-terminated into out and returns its length (at most 24);
 * for a NaN or an infinity writes "" and returns 0.
 */
size_t dtoa_format(double x, char out[DTOA_BUFSIZE]);

#endif

/*
 * negotiate: HTTP content negotiation (RFC 9110 section 12.5.1, Accept)
 * and conditional requests (section 13.1.2, If-None-Match), on header
 * values as the client sent them.  No allocation; every input is
 * borrowed and only read.
 *
 * Accept is read as RFC 9110 writes it: a comma list of media ranges
 * (type/subtype, type/ or * / *), each with optional parameters and a
 * weight q = 0 to 1 with up to three decimals.  The q of an offered type is
 * the one of the most specific range that matches it (type/subtype before
 * type/ * before * / *), so "text/csv;q=0, * / *" refuses CSV alone.  Media
 * range parameters other than q are not compared.  An element that does
 * not parse (no slash, a bad token, a q outside 0..1) is ignored; a header
 * with no usable element at all counts as absent.
 */
#ifndef POTHOLED_NEGOTIATE_H
#define POTHOLED_NEGOTIATE_H

#include <stdbool.h>
#include <stddef.h>

/*
 * Chooses among the n offered media types (lower-case "type/subtype",
 * offered[0] the server's preference) for an Accept value (NULL or ""
 * when the request had none).  The highest q wins; between equal q the
 * more specific matching range wins ("text/csv, * / *" is CSV); then the
 * earlier offer.  Returns true and writes *chosen (an index into offered)
 * when one has q > 0; false when none is acceptable (the caller answers
 * 406 or ignores the header), *chosen untouched.
 */
bool negotiate_media(const char *accept, const char *const *offered, size_t n,
                     size_t *chosen);

/*
 * True when an If-None-Match value (NULL when absent) matches the strong
 * entity-tag etag (with its quotes, as sent in ETag): "*", or a list that
 * holds the same opaque tag, weak (W/"...") or not, as section 13.1.2
 * compares them.  A list that does not parse matches nothing.
 */
bool negotiate_etag_matches(const char *if_none_match, const char *etag);

#endif

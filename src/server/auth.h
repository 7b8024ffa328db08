/*
 * auth: the optional bearer token (RFC 6750) that guards the daemon's
 * routes when it is started with --auth-token-file.
 *
 * Only the SHA-256 of the token is kept, never the token itself: the token
 * file is read once, at start-up, into a stack buffer that is wiped after
 * hashing.  A presented token is hashed too and the two digests are
 * compared in constant time (CRYPTO_memcmp), so a response time tells
 * neither how many leading bytes of a guess were right nor how long the
 * token is, and no log line, error message or copy of the configuration
 * can carry it.  Which routes need the token is decided in routes.c.
 */
#ifndef POTHOLED_AUTH_H
#define POTHOLED_AUTH_H

#include <stdbool.h>
#include <stddef.h>

#define PH_AUTH_TOKEN_MIN  16   /* characters: shorter ones are guessable */
#define PH_AUTH_TOKEN_MAX  1024 /* characters: far below the header limit  */
#define PH_AUTH_DIGEST_LEN 32   /* SHA-256                                 */

/*
 * True when s[0..len-1] is an RFC 6750 b64token, the only form a bearer
 * token can take in an Authorization header:
 * 1*( ALPHA / DIGIT / "-" / "." / "_" / "~" / "+" / "/" ) *"=".
 * No whitespace, control character or quote can be part of one.
 */
bool auth_token_syntax(const char *s, size_t len);

/* SHA-256 of s[0..len-1] into digest.  False (digest untouched) when
 * libcrypto fails. */
bool auth_digest(const char *s, size_t len,
                 unsigned char digest[PH_AUTH_DIGEST_LEN]);

/*
 * Reads the token file at path: its content, less one trailing newline
 * ("\n" or "\r\n"), is the token.  It must be a b64token of
 * PH_AUTH_TOKEN_MIN to PH_AUTH_TOKEN_MAX characters.  Returns true and
 * writes the token's digest; or false with why (a sentence about the
 * file that never quotes the token) and digest untouched.
 */
bool auth_load_token_file(const char *path,
                          unsigned char digest[PH_AUTH_DIGEST_LEN], char *why,
                          size_t whylen);

enum ph_auth_verdict {
    PH_AUTH_OK,      /* a Bearer credential with the right token        */
    PH_AUTH_MISSING, /* no credential, or another scheme than Bearer    */
    PH_AUTH_INVALID  /* a Bearer credential that is wrong or malformed, */
                     /* or more than one Authorization header           */
};

/*
 * Checks a request's credentials against the token's digest (borrowed).
 * value is the first Authorization header (NULL when there is none) and
 * count how many the request carried.  The scheme is matched without
 * regard to case (RFC 9110 section 11.1) and may be followed by any
 * number of spaces; whitespace around the credential is ignored.
 */
enum ph_auth_verdict auth_check(const unsigned char want[PH_AUTH_DIGEST_LEN],
                                const char *value, size_t count);

#endif

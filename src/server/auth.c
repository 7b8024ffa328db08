/*
 * auth: the bearer token's file, its digest and the check of a request's
 * Authorization header.  Nothing here logs or formats a token.
 */
#include "server/auth.h"

#include <errno.h>
#include <fcntl.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

static bool b64token_char(unsigned char ch)
{
    return (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'z') ||
           (ch >= 'A' && ch <= 'Z') || ch == '-' || ch == '.' || ch == '_' ||
           ch == '~' || ch == '+' || ch == '/';
}

bool auth_token_syntax(const char *s, size_t len)
{
    size_t i = 0;

    while (i < len && b64token_char((unsigned char)s[i]))
        i++;
    if (i == 0)
        return false;
    while (i < len && s[i] == '=')
        i++;
    return i == len;
}

/* Fetched once, as in hash.c: OpenSSL 3 would look it up on every call. */
static EVP_MD *sha256;
static pthread_once_t sha256_once = PTHREAD_ONCE_INIT;

static void fetch_sha256(void)
{
    sha256 = EVP_MD_fetch(NULL, "SHA256", NULL);
}

bool auth_digest(const char *s, size_t len,
                 unsigned char digest[PH_AUTH_DIGEST_LEN])
{
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int mdlen = 0;

    pthread_once(&sha256_once, fetch_sha256);
    if (sha256 == NULL || !EVP_Digest(s, len, md, &mdlen, sha256, NULL) ||
        mdlen != PH_AUTH_DIGEST_LEN)
        return false;
    memcpy(digest, md, PH_AUTH_DIGEST_LEN);
    OPENSSL_cleanse(md, sizeof(md));
    return true;
}

bool auth_load_token_file(const char *path,
                          unsigned char digest[PH_AUTH_DIGEST_LEN], char *why,
                          size_t whylen)
{
    /* Room for the longest token, its "\r\n", and one byte to tell that
     * the file is longer still. */
    char buf[PH_AUTH_TOKEN_MAX + 3];
    size_t n = 0;
    bool ok = false;
    int fd = open(path, O_RDONLY | O_CLOEXEC | O_NOCTTY);

    if (fd < 0) {
        snprintf(why, whylen, "cannot open it: %s", strerror(errno));
        return false;
    }
    while (n < sizeof(buf)) {
        ssize_t got = read(fd, buf + n, sizeof(buf) - n);

        if (got < 0 && errno == EINTR)
            continue;
        if (got < 0) {
            snprintf(why, whylen, "cannot read it: %s", strerror(errno));
            close(fd);
            goto wipe;
        }
        if (got == 0)
            break;
        n += (size_t)got;
    }
    close(fd);
    /* One trailing newline is what `echo` and most editors leave. */
    if (n > 0 && n < sizeof(buf) && buf[n - 1] == '\n') {
        n--;
        if (n > 0 && buf[n - 1] == '\r')
            n--;
    }
    if (n == 0)
        snprintf(why, whylen, "the file is empty");
    else if (n > PH_AUTH_TOKEN_MAX)
        snprintf(why, whylen,
                 "the token is longer than %d characters (or the file "
                 "holds more than one line)",
                 PH_AUTH_TOKEN_MAX);
    else if (!auth_token_syntax(buf, n))
        snprintf(why, whylen,
                 "the token holds whitespace, a control character or "
                 "another character a bearer token cannot carry: only "
                 "letters, digits, - . _ ~ + / and trailing = are allowed "
                 "(RFC 6750), on one line");
    else if (n < PH_AUTH_TOKEN_MIN)
        snprintf(why, whylen,
                 "the token is shorter than %d characters; make one with, "
                 "for instance, openssl rand -hex 32",
                 PH_AUTH_TOKEN_MIN);
    else if (!auth_digest(buf, n, digest))
        snprintf(why, whylen, "libcrypto cannot hash the token");
    else
        ok = true;
wipe:
    OPENSSL_cleanse(buf, sizeof(buf));
    return ok;
}

static bool blank(char ch)
{
    return ch == ' ' || ch == '\t';
}

enum ph_auth_verdict auth_check(const unsigned char want[PH_AUTH_DIGEST_LEN],
                                const char *value, size_t count)
{
    unsigned char got[PH_AUTH_DIGEST_LEN];
    const char *p = value, *end;

    if (value == NULL || count == 0)
        return PH_AUTH_MISSING;
    while (blank(*p))
        p++;
    /* Another scheme (Basic, ...) is no bearer credential at all: RFC 6750
     * section 3.1 gives such a request no error code. */
    if (strncasecmp(p, "Bearer", 6) != 0 || (p[6] != '\0' && !blank(p[6])))
        return count > 1 ? PH_AUTH_INVALID : PH_AUTH_MISSING;
    /* Two headers could name two tokens, and a proxy in front may read the
     * other one: neither is accepted. */
    if (count > 1)
        return PH_AUTH_INVALID;
    p += 6;
    while (blank(*p))
        p++;
    end = p + strlen(p);
    while (end > p && blank(end[-1]))
        end--;
    /* A malformed credential is answered like a wrong one (401
     * invalid_token, as Spring Security does) rather than with RFC 6750's
     * 400 invalid_request: a client then has one status to handle for
     * "these credentials do not work", and a 400 would read as a fault of
     * the document it sent. */
    if (end - p > PH_AUTH_TOKEN_MAX || !auth_token_syntax(p, (size_t)(end - p)))
        return PH_AUTH_INVALID;
    /* Fail closed if libcrypto fails. */
    if (!auth_digest(p, (size_t)(end - p), got))
        return PH_AUTH_INVALID;
    return CRYPTO_memcmp(got, want, PH_AUTH_DIGEST_LEN) == 0 ? PH_AUTH_OK
                                                             : PH_AUTH_INVALID;
}

/*
 * test_auth: the bearer token module on its own: the b64token syntax, the
 * digest, the token file (trimming, every refusal, messages that never
 * quote the token) and the parsing of an Authorization header.  Which
 * routes need the token is tested through routes_dispatch in
 * test_service.c, and the live daemon in tests/integration/test_auth.c.
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "server/auth.h"

#define TOKEN "k3Y-9f_2.a~b+c/dEF0=="

/* A temporary directory for this test's files (removed by tmp_done). */
static char dir[64];

static void tmp_dir(void)
{
    snprintf(dir, sizeof(dir), "/tmp/potholed-auth-XXXXXX");
    cr_assert_not_null(mkdtemp(dir));
}

static void tmp_done(void)
{
    char cmd[128];

    snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
    cr_expect_eq(system(cmd), 0);
}

TestSuite(auth, .init = tmp_dir, .fini = tmp_done);

/* Writes len bytes of content to dir/name; returns the path (static). */
static const char *file_of(const char *name, const char *content, size_t len)
{
    static char path[128];
    FILE *f;

    snprintf(path, sizeof(path), "%s/%s", dir, name);
    f = fopen(path, "wb");
    cr_assert_not_null(f);
    cr_assert_eq(fwrite(content, 1, len, f), len);
    cr_assert_eq(fclose(f), 0);
    return path;
}

static void digest_of(const char *s, unsigned char d[PH_AUTH_DIGEST_LEN])
{
    cr_assert(auth_digest(s, strlen(s), d));
}

Test(auth, b64token_syntax)
{
    static const char *good[] = {
        "a", "Z9", "-._~+/", "abc=", "abc===", "a/b+c~", TOKEN};
    static const char *bad[] = {"",     "=",    "==abc",    "ab=c",  "a b",
                                "a\tb", "ab\n", "\"ab\"",   "a,b",   "a;b",
                                "a\\b", "a:b",  "\xc3\xa9", "a\x7f", "a\x01b"};

    for (size_t i = 0; i < sizeof(good) / sizeof(good[0]); i++)
        cr_expect(auth_token_syntax(good[i], strlen(good[i])), "'%s'", good[i]);
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++)
        cr_expect(!auth_token_syntax(bad[i], strlen(bad[i])), "'%s'", bad[i]);
    /* A NUL inside is no part of a token either. */
    cr_expect(!auth_token_syntax("ab\0cd", 5));
}

Test(auth, digest_is_sha256)
{
    /* FIPS 180-2 appendix B.1. */
    static const unsigned char abc[PH_AUTH_DIGEST_LEN] = {
        0xba, 0x78, 0x16, 0xbf, 0x8f, 0x01, 0xcf, 0xea, 0x41, 0x41, 0x40,
        0xde, 0x5d, 0xae, 0x22, 0x23, 0xb0, 0x03, 0x61, 0xa3, 0x96, 0x17,
        0x7a, 0x9c, 0xb4, 0x10, 0xff, 0x61, 0xf2, 0x00, 0x15, 0xad};
    unsigned char d[PH_AUTH_DIGEST_LEN];

    digest_of("abc", d);
    cr_expect_eq(memcmp(d, abc, sizeof(d)), 0);
}

Test(auth, token_file_is_trimmed_of_one_newline)
{
    static const char *contents[] = {TOKEN, TOKEN "\n", TOKEN "\r\n"};
    unsigned char want[PH_AUTH_DIGEST_LEN], got[PH_AUTH_DIGEST_LEN];
    char why[256] = "";

    digest_of(TOKEN, want);
    for (size_t i = 0; i < 3; i++) {
        memset(got, 0, sizeof(got));
        cr_assert(
            auth_load_token_file(file_of("t", contents[i], strlen(contents[i])),
                                 got, why, sizeof(why)),
            "content %zu: %s", i, why);
        cr_expect_eq(memcmp(got, want, sizeof(got)), 0, "content %zu", i);
    }
}

Test(auth, token_lengths_at_the_bounds)
{
    char tok[PH_AUTH_TOKEN_MAX + 2], why[256];
    unsigned char got[PH_AUTH_DIGEST_LEN], want[PH_AUTH_DIGEST_LEN];
    const size_t lens[] = {PH_AUTH_TOKEN_MIN, PH_AUTH_TOKEN_MAX};
    const size_t refused[] = {PH_AUTH_TOKEN_MIN - 1, PH_AUTH_TOKEN_MAX + 1};

    for (size_t k = 0; k < 2; k++) {
        memset(tok, 'x', lens[k]);
        tok[lens[k]] = '\0';
        cr_assert(auth_load_token_file(file_of("t", tok, lens[k]), got, why,
                                       sizeof(why)),
                  "%zu characters: %s", lens[k], why);
        digest_of(tok, want);
        cr_expect_eq(memcmp(got, want, sizeof(got)), 0);
        memset(tok, 'x', refused[k]);
        cr_expect(!auth_load_token_file(file_of("t", tok, refused[k]), got, why,
                                        sizeof(why)),
                  "%zu characters accepted", refused[k]);
        cr_expect(strstr(why, k == 0 ? "shorter" : "longer") != NULL, "%s",
                  why);
    }
}

/* Every refusal says why, and never quotes the token. */
Test(auth, bad_token_files_are_refused_without_quoting_the_token)
{
    static const struct {
        const char *content, *why;
    } bad[] = {
        {"", "empty"},
        {"\n", "empty"},
        {"\r\n", "empty"},
        {TOKEN "\n\n", "whitespace"}, /* two newlines        */
        {TOKEN "\nSECONDLINEsecondline", "whitespace"},
        {" " TOKEN, "whitespace"},
        {TOKEN " ", "whitespace"},
        {"k3Y-9f_2 a~b+c/dEF0", "whitespace"}, /* a space inside      */
        {"k3Y-9f_2\ta~b+c/dEF0", "whitespace"},
        {"k3Y-9f_2\x1b[0ma~b+c/dEF0", "whitespace"},
        {"\"k3Y-9f_2a~b+c/dEF0\"", "whitespace"},
        {"k3Y-9f_2\xc3\xa9~b+c/dEF0", "whitespace"},
        {"shorttoken", "shorter"},
    };
    unsigned char got[PH_AUTH_DIGEST_LEN], before[PH_AUTH_DIGEST_LEN];
    char why[256];

    memset(got, 0xa5, sizeof(got));
    memcpy(before, got, sizeof(got));
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        why[0] = '\0';
        cr_expect(!auth_load_token_file(
                      file_of("t", bad[i].content, strlen(bad[i].content)), got,
                      why, sizeof(why)),
                  "case %zu accepted", i);
        cr_expect(strstr(why, bad[i].why) != NULL, "case %zu: %s", i, why);
        cr_expect(strstr(why, "k3Y") == NULL && strstr(why, "dEF0") == NULL &&
                      strstr(why, "SECONDLINE") == NULL &&
                      strstr(why, "shorttoken") == NULL,
                  "case %zu quotes the token: %s", i, why);
        cr_expect_eq(memcmp(got, before, sizeof(got)), 0,
                     "case %zu wrote the digest", i);
    }
    /* A NUL byte inside. */
    cr_expect(!auth_load_token_file(file_of("t", "abcdefgh\0ijklmnop", 17), got,
                                    why, sizeof(why)));
    /* A file far longer than any token is refused without reading it all. */
    {
        static char big[1 << 16];

        memset(big, 'a', sizeof(big));
        cr_expect(!auth_load_token_file(file_of("t", big, sizeof(big)), got,
                                        why, sizeof(why)));
        cr_expect(strstr(why, "longer") != NULL, "%s", why);
    }
}

Test(auth, unreadable_token_files_are_refused)
{
    unsigned char got[PH_AUTH_DIGEST_LEN];
    char why[256], path[128];

    snprintf(path, sizeof(path), "%s/absent", dir);
    cr_expect(!auth_load_token_file(path, got, why, sizeof(why)));
    cr_expect(strstr(why, "cannot open") != NULL, "%s", why);
    cr_expect(!auth_load_token_file(dir, got, why, sizeof(why)));
    cr_expect(strstr(why, "cannot read") != NULL, "a directory: %s", why);
    cr_expect(!auth_load_token_file("", got, why, sizeof(why)));
    cr_expect(strstr(why, "cannot open") != NULL, "%s", why);
    if (geteuid() != 0) { /* root reads a file of mode 000 all the same */
        const char *p = file_of("t", TOKEN, strlen(TOKEN));

        cr_assert_eq(chmod(p, 0), 0);
        cr_expect(!auth_load_token_file(p, got, why, sizeof(why)));
        cr_expect(strstr(why, "cannot open") != NULL, "%s", why);
    }
}

Test(auth, header_verdicts)
{
    static const struct {
        const char *value;
        size_t count;
        enum ph_auth_verdict want;
    } cases[] = {
        {NULL, 0, PH_AUTH_MISSING},
        {"Bearer " TOKEN, 1, PH_AUTH_OK},
        {"bearer " TOKEN, 1, PH_AUTH_OK}, /* RFC 9110 11.1: any case */
        {"BEARER " TOKEN, 1, PH_AUTH_OK},
        {"bEaReR " TOKEN, 1, PH_AUTH_OK},
        {"Bearer    " TOKEN, 1, PH_AUTH_OK}, /* 1*SP */
        {"Bearer\t" TOKEN, 1, PH_AUTH_OK},
        {"  Bearer " TOKEN "  ", 1, PH_AUTH_OK}, /* OWS around the value */
        {"Bearer " TOKEN "x", 1, PH_AUTH_INVALID},
        {"Bearer x" TOKEN, 1, PH_AUTH_INVALID},
        {"Bearer k3Y-9f_2.a~b+c/dEF0=", 1, PH_AUTH_INVALID},  /* a prefix */
        {"Bearer K3Y-9f_2.a~b+c/dEF0==", 1, PH_AUTH_INVALID}, /* one case */
        {"Bearer", 1, PH_AUTH_INVALID},
        {"Bearer ", 1, PH_AUTH_INVALID},
        {"Bearer " TOKEN " extra", 1, PH_AUTH_INVALID},
        {"Bearer \"" TOKEN "\"", 1, PH_AUTH_INVALID},
        {"Bearer " TOKEN ",", 1, PH_AUTH_INVALID},
        {"Bearer token=" TOKEN, 1, PH_AUTH_INVALID},
        {"Bearer " TOKEN, 2, PH_AUTH_INVALID}, /* two headers */
        {"Basic dXNlcjpwYXNzd29yZA==", 2, PH_AUTH_INVALID},
        {"Basic dXNlcjpwYXNzd29yZA==", 1, PH_AUTH_MISSING},
        {"Token " TOKEN, 1, PH_AUTH_MISSING},
        {"Bearer" TOKEN, 1, PH_AUTH_MISSING}, /* scheme "Bearerk3Y..." */
        {TOKEN, 1, PH_AUTH_MISSING},
        {"", 1, PH_AUTH_MISSING},
    };
    unsigned char want[PH_AUTH_DIGEST_LEN];

    digest_of(TOKEN, want);
    for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++)
        cr_expect_eq(auth_check(want, cases[i].value, cases[i].count),
                     cases[i].want, "'%s' x%zu", cases[i].value,
                     cases[i].count);
}

Test(auth, an_overlong_credential_is_invalid)
{
    static char value[7 + 4 * PH_AUTH_TOKEN_MAX + 1];
    unsigned char want[PH_AUTH_DIGEST_LEN];

    digest_of(TOKEN, want);
    memcpy(value, "Bearer ", 7);
    memset(value + 7, 'a', sizeof(value) - 8);
    cr_expect_eq(auth_check(want, value, 1), PH_AUTH_INVALID);
}

/*
 * test_negotiate: Accept (RFC 9110 section 12.5.1) and If-None-Match
 * (section 13.1.2) as negotiate.h reads them, table-driven: q-values,
 * wildcards and their specificity, ties, q=0, parameters, malformed
 * elements, and entity-tag lists.
 */
#include <criterion/criterion.h>
#include <stdio.h>

#include "server/negotiate.h"

static const char *const OFFERED[] = {"application/json", "text/csv"};

struct accept_case {
    const char *accept;
    int want; /* 0 JSON, 1 CSV, -1 none acceptable (406) */
};

static const struct accept_case ACCEPTS[] = {
    {NULL, 0},
    {"", 0},
    {"*/*", 0},
    {"application/json", 0},
    {"text/csv", 1},
    {"TEXT/CSV", 1},
    {"text/*", 1},
    {"application/*", 0},
    {"text/csv, application/json", 0}, /* a tie: the server's order */
    {"text/csv, */*", 1},              /* a tie: the exact range */
    {"text/csv;q=0.5, application/json", 0},
    {"application/json;q=0.5, text/csv", 1},
    {"application/json;q=0.5, text/csv;q=0.51", 1},
    {"application/json; q=0.999, text/csv; q=1.000", 1},
    {"text/csv;q=0, */*", 0}, /* exact q=0 beats the wildcard */
    {"application/json;q=0, */*", 1},
    {"application/json;q=0, text/csv;q=0", -1},
    {"application/xml", -1},
    {"image/png, text/html;q=0.9", -1},
    {"*/*;q=0", -1},
    {"text/csv;charset=utf-8;header=present", 1}, /* parameters ignored */
    {"text/csv;foo=\"a,b\";q=0.9, application/json;q=0.8", 1}, /* quoted */
    {"text/csv;q=2, application/json;q=0.1", 0},      /* q=2 is no element */
    {"text/csv;q=0.1234, application/json;q=0.1", 0}, /* four decimals */
    {"text/csv;q=abc", 0},  /* nothing parses: as if absent */
    {"csv", 0},             /* no slash: as if absent */
    {"*/csv", 0},           /* not a media range */
    {" ,, text/csv , ", 1}, /* empty elements */
    {"text/csv;q=1.0, application/json;q=1", 0}, /* equal q: JSON */
    {"application/json;level=1;q=0.2, text/csv;q=0.3", 1},
    {"text/csv ; q = 0.3", 0}, /* RFC 9110: no spaces around '=' */
};

/* One test over the table: its strings are static, and a loop keeps each
 * case's text in its message. */
Test(negotiate, accept)
{
    for (size_t i = 0; i < sizeof(ACCEPTS) / sizeof(ACCEPTS[0]); i++) {
        const struct accept_case *c = &ACCEPTS[i];
        const char *shown = c->accept ? c->accept : "(none)";
        size_t chosen = 99;
        bool ok = negotiate_media(c->accept, OFFERED, 2, &chosen);

        if (c->want < 0) {
            cr_expect_not(ok, "Accept: %s chose %zu, want 406", shown, chosen);
            cr_expect_eq(chosen, 99, "Accept: %s: a refusal wrote *chosen",
                         shown);
        } else {
            cr_expect(ok, "Accept: %s refused, want %d", shown, c->want);
            cr_expect_eq(chosen, (size_t)c->want,
                         "Accept: %s chose %zu, want %d", shown, chosen,
                         c->want);
        }
    }
}

Test(negotiate, one_offer_and_bad_counts)
{
    size_t chosen = 7;
    static const char *const ONE[] = {"text/csv"};

    cr_assert(negotiate_media("text/*", ONE, 1, &chosen));
    cr_assert_eq(chosen, 0);
    cr_assert_not(negotiate_media("application/json", ONE, 1, &chosen));
    cr_assert_not(negotiate_media("*/*", ONE, 0, &chosen));
}

Test(negotiate, a_long_header_is_walked_once)
{
    /* 2000 refused ranges, then the one that takes CSV. */
    static char accept[2000 * 16 + 32];
    size_t n = 0, chosen = 0;

    for (int i = 0; i < 2000; i++)
        n += (size_t)snprintf(accept + n, sizeof(accept) - n, "image/x%04d, ",
                              i);
    snprintf(accept + n, sizeof(accept) - n, "text/csv");
    cr_assert(negotiate_media(accept, OFFERED, 2, &chosen));
    cr_assert_eq(chosen, 1);
}

struct etag_case {
    const char *header;
    bool match;
};

#define TAG "\"0123456789abcdef0123456789abcdef\""

static const struct etag_case ETAGS[] = {
    {NULL, false},
    {"", false},
    {"*", true},
    {" * ", true},
    {TAG, true},
    {"W/" TAG, true}, /* weak comparison */
    {"\"other\", " TAG, true},
    {"\"other\",W/" TAG " , \"x\"", true},
    {"\"other\"", false},
    {"\"0123456789abcdef0123456789abcde\"", false}, /* one digit short */
    {"0123456789abcdef0123456789abcdef", false},    /* unquoted */
    {"\"open", false},
    {"*, " TAG, false}, /* '*' only alone */
    {"\"a\" \"b\"", false},
};

Test(negotiate, if_none_match)
{
    for (size_t i = 0; i < sizeof(ETAGS) / sizeof(ETAGS[0]); i++)
        cr_expect_eq(negotiate_etag_matches(ETAGS[i].header, TAG),
                     ETAGS[i].match, "If-None-Match: %s",
                     ETAGS[i].header ? ETAGS[i].header : "(none)");
    cr_expect_not(negotiate_etag_matches("*", NULL));
}

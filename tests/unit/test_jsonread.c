/*
 * test_jsonread: the codec's reader (src/json/read.c) against jansson's own
 * json_loadb with the flags the codec used before (JSON_REJECT_DUPLICATES |
 * JSON_DECODE_ANY), the oracle: on every input both accept and build equal
 * trees (json_equal, which tells an integer from a real), or both refuse.
 *
 * Inputs: the examples, a table of hand-picked cases (every escape,
 * surrogate pairs, UTF-8 edge cases, number forms and their limits,
 * duplicates, truncations), and JSONREAD_MUTATIONS (default 200000)
 * deterministic random mutations of the examples: bytes flipped, inserted
 * from a JSON-ish alphabet, deleted, or a cut.  Where the reader is
 * deliberately stricter than jansson (nesting past JSONREAD_MAX_DEPTH) it
 * is tested on its own, as are its error positions and pointers.
 */
#include <criterion/criterion.h>
#include <jansson.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json/read.h"

/* The reader's tree as a jansson tree, to compare with json_loadb's; NULL
 * when jansson cannot build it. */
static json_t *to_jansson(const struct jv *v)
{
    json_t *j = NULL;

    if (v == NULL)
        return NULL;
    switch (v->type) {
    case JV_NULL:
        return json_null();
    case JV_FALSE:
        return json_false();
    case JV_TRUE:
        return json_true();
    case JV_INTEGER:
        return json_integer(v->u.i);
    case JV_REAL:
        return json_real(v->u.r);
    case JV_STRING:
        return json_stringn(v->u.s, v->n);
    case JV_ARRAY:
        j = json_array();
        for (size_t i = 0; j != NULL && i < v->n; i++)
            if (json_array_append_new(j, to_jansson(v->u.items[i])) != 0) {
                json_decref(j);
                j = NULL;
            }
        return j;
    case JV_OBJECT:
        j = json_object();
        for (size_t i = 0; j != NULL && i < v->n; i++)
            if (json_object_set_new(j, v->u.members[i].key,
                                    to_jansson(v->u.members[i].value)) != 0) {
                json_decref(j);
                j = NULL;
            }
        return j;
    }
    return NULL;
}

#define FLAGS (JSON_REJECT_DUPLICATES | JSON_DECODE_ANY)

static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    long n;

    cr_assert_not_null(f, "cannot open %s", path);
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = malloc((size_t)n + 1);
    cr_assert_not_null(buf);
    cr_assert_eq(fread(buf, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    buf[n] = '\0';
    *len = (size_t)n;
    return buf;
}

/* Whether the reader and jansson agree on buf; says how they differ. */
static bool agree(const char *buf, size_t len, char *why, size_t why_len)
{
    struct jsonread_error e;
    json_error_t je;
    const struct jv *tree = jsonread_load(buf, len, &e);
    json_t *mine = to_jansson(tree);
    json_t *theirs = json_loadb(buf, len, FLAGS, &je);
    bool ok;

    if (mine == NULL && theirs == NULL) {
        ok = e.text[0] != '\0' && e.line >= 1 && e.column >= 1 &&
             e.position <= len;
        if (!ok)
            snprintf(why, why_len, "refused without a position");
    } else if (mine != NULL && theirs != NULL) {
        ok = json_equal(mine, theirs);
        if (!ok)
            snprintf(why, why_len, "different trees");
    } else if (mine == NULL) {
        ok = false;
        snprintf(why, why_len, "only the reader refused: %s at %d:%d", e.text,
                 e.line, e.column);
    } else {
        ok = false;
        snprintf(why, why_len, "only jansson refused: %s", je.text);
    }
    if ((tree == NULL) != (mine == NULL)) {
        ok = false;
        snprintf(why, why_len, "the tree does not convert");
    }
    jsonread_release(tree);
    json_decref(mine);
    json_decref(theirs);
    return ok;
}

#define AGREE(s)                                                               \
    do {                                                                       \
        char why_[160];                                                        \
        cr_expect(agree((s), sizeof(s) - 1, why_, sizeof(why_)), "%s: %s",     \
                  (s), why_);                                                  \
    } while (0)

static const char *const EXAMPLES[] = {
    "examples/quarter-car.json", "examples/half-car.json",
    "examples/profile.json", "examples/sequence.json",
    "examples/matrices-quarter-car.json"};

Test(jsonread, examples_build_jansson_trees)
{
    for (size_t i = 0; i < sizeof(EXAMPLES) / sizeof(EXAMPLES[0]); i++) {
        char path[4096], why[160];
        size_t len;
        char *doc;

        snprintf(path, sizeof(path), "%s/%s", POTHOLED_SRCDIR, EXAMPLES[i]);
        doc = slurp(path, &len);
        cr_expect(agree(doc, len, why, sizeof(why)), "%s: %s", path, why);
        free(doc);
    }
}

Test(jsonread, accepted_forms)
{
    AGREE("{}");
    AGREE("[]");
    AGREE(" \t\r\n{ \"a\" : [ 1 , 2.5 , -3e2 , true , false , null ] } \n");
    AGREE("\"top-level string\"");
    AGREE("0");
    AGREE("-0");
    AGREE("-0.0");
    AGREE("1E+2");
    AGREE("1e-2");
    AGREE("123.456e-789"); /* underflows to 0: accepted, as jansson does */
    AGREE("9223372036854775807");
    AGREE("-9223372036854775808");
    AGREE("1.7976931348623157e308");
    AGREE("4.9e-324");
    AGREE("0.30000000000000004");
    AGREE("{\"\": 1}");
    AGREE("{\"a\": {\"a\": {\"a\": 1}}}");
    AGREE("[\"\\\" \\\\ \\/ \\b \\f \\n \\r \\t\"]");
    AGREE("\"\\u00e9\\u20AC\\ud83d\\ude00\"");
    AGREE("\"caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80\"");
    AGREE("\"\xed\x9f\xbf\"");     /* U+D7FF, just below the surrogates */
    AGREE("\"\xee\x80\x80\"");     /* U+E000, just above */
    AGREE("\"\xf4\x8f\xbf\xbf\""); /* U+10FFFF, the last code point */
    AGREE("{\"k\\u00e9y\": \"v\"}");
    AGREE("[[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]");
}

Test(jsonread, refused_forms)
{
    AGREE("");
    AGREE("   ");
    AGREE("{");
    AGREE("}");
    AGREE("[1,]");
    AGREE("[,1]");
    AGREE("{\"a\":1,}");
    AGREE("{\"a\" 1}");
    AGREE("{a: 1}");
    AGREE("{'a': 1}");
    AGREE("{\"a\":1}{}");
    AGREE("{\"a\":1} x");
    AGREE("{\"a\":1,\"a\":2}"); /* duplicate keys */
    AGREE("{\"a\":{\"b\":1,\"b\":1}}");
    AGREE("[01]");
    AGREE("[1.]");
    AGREE("[.5]");
    AGREE("[+1]");
    AGREE("[1e]");
    AGREE("[1e+]");
    AGREE("[-]");
    AGREE("[0x10]");
    AGREE("[NaN]");
    AGREE("[Infinity]");
    AGREE("[-Infinity]");
    AGREE("[1e999]");
    AGREE("[-1e999]");
    AGREE("[9223372036854775808]");
    AGREE("[-9223372036854775809]");
    AGREE("[123456789012345678901234567890]");
    AGREE("[tru]");
    AGREE("[nul]");
    AGREE("[True]");
    AGREE("\"unterminated");
    AGREE("\"a\tb\""); /* a raw control character */
    AGREE("\"\\x41\"");
    AGREE("\"\\u12\"");
    AGREE("\"\\u12G4\"");
    AGREE("\"\\u0000\""); /* NUL: refused (C strings) */
    AGREE("\"\\ud83d\""); /* a lone high surrogate */
    AGREE("\"\\ude00\""); /* a lone low surrogate */
    AGREE("\"\\ud83d\\u0041\"");
    AGREE("\"\xc3\"");             /* truncated sequence */
    AGREE("\"\xc0\xaf\"");         /* overlong '/' */
    AGREE("\"\xe0\x80\xaf\"");     /* overlong, three bytes */
    AGREE("\"\xed\xa0\x80\"");     /* an encoded surrogate */
    AGREE("\"\xf4\x90\x80\x80\""); /* past U+10FFFF */
    AGREE("\"\xff\"");
    AGREE("\"\x80\"");
    AGREE("\xef\xbb\xbf{}"); /* a byte-order mark */
    AGREE("[1]\x00");
    AGREE("{\"a\x00\": 1}");
}

/* xorshift64*, fixed seed: the same mutations every run. */
static uint64_t next(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return *s * 2685821657736338717ULL;
}

Test(jsonread, random_mutations_agree_with_jansson, .timeout = 120)
{
    static const char ALPHABET[] = "{}[]:,\"\\/0123456789.eE+-tfnul \n\xc3\xa9"
                                   "\xed\xf0\x80\xbf";
    const char *env = getenv("JSONREAD_MUTATIONS");
    unsigned long n = env != NULL ? strtoul(env, NULL, 10) : 200000UL;
    uint64_t seed = 0x9E3779B97F4A7C15ULL;
    char *docs[5];
    size_t lens[5], accepted = 0, failures = 0;

    for (int i = 0; i < 5; i++) {
        char path[4096];

        snprintf(path, sizeof(path), "%s/%s", POTHOLED_SRCDIR, EXAMPLES[i]);
        docs[i] = slurp(path, &lens[i]);
    }
    for (unsigned long k = 0; k < n; k++) {
        int which = (int)(next(&seed) % 5);
        size_t len = lens[which], cap = len + 8, at;
        char *buf = malloc(cap), why[160];
        int edits = 1 + (int)(next(&seed) % 3);

        cr_assert_not_null(buf);
        memcpy(buf, docs[which], len);
        for (int e = 0; e < edits && len > 0; e++) {
            at = (size_t)(next(&seed) % len);
            switch (next(&seed) % 4) {
            case 0: /* replace */
                buf[at] = ALPHABET[next(&seed) % (sizeof(ALPHABET) - 1)];
                break;
            case 1: /* insert */
                if (len + 1 < cap) {
                    memmove(buf + at + 1, buf + at, len - at);
                    buf[at] = ALPHABET[next(&seed) % (sizeof(ALPHABET) - 1)];
                    len++;
                }
                break;
            case 2: /* delete */
                memmove(buf + at, buf + at + 1, len - at - 1);
                len--;
                break;
            default: /* cut */
                len = at;
                break;
            }
        }
        if (agree(buf, len, why, sizeof(why))) {
            struct jsonread_error e;
            const struct jv *j = jsonread_load(buf, len, &e);

            accepted += j != NULL;
            jsonread_release(j);
        } else if (failures++ < 10) {
            cr_log_error("mutation %lu: %s: %.*s", k, why, (int)len, buf);
        }
        free(buf);
    }
    for (int i = 0; i < 5; i++)
        free(docs[i]);
    cr_expect_eq(failures, 0, "%zu of %lu mutations disagree", failures, n);
    /* The mutations must exercise both outcomes to mean anything. */
    cr_expect_gt(accepted, n / 50, "only %zu of %lu accepted", accepted, n);
    cr_expect_lt(accepted, n - n / 50, "%zu of %lu accepted", accepted, n);
}

static const struct jv *load(const char *s, struct jsonread_error *e)
{
    return jsonread_load(s, strlen(s), e);
}

Test(jsonread, nesting_is_bounded)
{
    enum { DEEP = 100000 };
    char *s = malloc(2 * DEEP + 1);
    struct jsonread_error e;
    const struct jv *j;

    cr_assert_not_null(s);
    /* At the bound: accepted. */
    memset(s, '[', JSONREAD_MAX_DEPTH);
    memset(s + JSONREAD_MAX_DEPTH, ']', JSONREAD_MAX_DEPTH);
    j = jsonread_load(s, 2 * JSONREAD_MAX_DEPTH, &e);
    cr_expect_not_null(j, "%s", e.text);
    jsonread_release(j);
    /* One past it, and 100000 deep (no stack overflow): refused at the
     * opening bracket past the bound, as JSON syntax, not an overflow. */
    memset(s, '[', DEEP);
    memset(s + DEEP, ']', DEEP);
    {
        const size_t depths[] = {JSONREAD_MAX_DEPTH + 1, DEEP};

        for (size_t i = 0; i < 2; i++) {
            size_t depth = depths[i];

            j = jsonread_load(s + DEEP - depth, 2 * depth, &e);
            cr_expect_null(j, "%zu deep was accepted", depth);
            jsonread_release(j);
            cr_expect_str_eq(e.text, "nested too deep");
            cr_expect_eq(e.position, (size_t)JSONREAD_MAX_DEPTH);
            cr_expect(!e.overflow);
        }
    }
    free(s);

    /* Objects, and objects in arrays, the same (the object frames of the
     * error path were once written one past the end). */
    {
        static const char *const opens[] = {"{\"a\":", "[{\"k\":[1,"};
        static const char *const closes[] = {"}", "]}]"};

        for (int k = 0; k < 2; k++) {
            size_t lo = strlen(opens[k]), lc = strlen(closes[k]), n = 0;
            char *t = malloc(DEEP * (lo + lc) + 2);

            cr_assert_not_null(t);
            for (int i = 0; i < DEEP; i++, n += lo)
                memcpy(t + n, opens[k], lo);
            t[n++] = '1';
            for (int i = 0; i < DEEP; i++, n += lc)
                memcpy(t + n, closes[k], lc);
            j = jsonread_load(t, n, &e);
            cr_expect_null(j);
            jsonread_release(j);
            cr_expect_str_eq(e.text, "nested too deep");
            free(t);
        }
    }
}

Test(jsonread, errors_say_where)
{
    struct jsonread_error e;

    cr_assert_null(load("{\n  \"a\": [1, 2,\n   ]}", &e));
    cr_expect_eq(e.line, 3);
    cr_expect_eq(e.column, 4);
    cr_expect_eq(e.position, 19);
    cr_expect(!e.overflow);

    cr_assert_null(load("{\"a\": 1, \"a\": 2}", &e));
    cr_expect_str_eq(e.text, "duplicate object key");
    cr_expect_eq(e.column, 10);
}

Test(jsonread, overflows_name_their_member)
{
    struct jsonread_error e;

    cr_assert_null(
        load("{\"vehicle\": {\"mass\": [[1, 2], [3, -1e999]]}}", &e));
    cr_expect(e.overflow);
    cr_expect_str_eq(e.pointer, "/vehicle/mass/1/1");
    cr_expect_not_null(strstr(e.text, "-1e999"), "%s", e.text);

    cr_assert_null(load("[{\"a/b~c\": 18446744073709551616}]", &e));
    cr_expect(e.overflow);
    cr_expect_str_eq(e.pointer, "/0/a~1b~0c");
    cr_expect_not_null(strstr(e.text, "64 bits"), "%s", e.text);

    /* A long number is cut in the message. */
    cr_assert_null(load("[1234567890123456789012345678901234567890]", &e));
    cr_expect(e.overflow);
    cr_expect_str_eq(e.pointer, "/0");
    cr_expect_not_null(strstr(e.text, "..."), "%s", e.text);
    cr_expect_lt(strlen(e.text), sizeof(e.text) - 1);
}

/* A document of n numbers in an object in an array, some kilobytes per
 * thousand: past the arena's first block when n is large. */
static char *numbers_document(size_t n, size_t *len)
{
    char *s = malloc(32 * n + 64);
    size_t o = 0;

    cr_assert_not_null(s);
    o += (size_t)sprintf(s + o, "[{\"x\": [");
    for (size_t i = 0; i < n; i++)
        o += (size_t)sprintf(s + o, "%s%.17g", i ? "," : "",
                             1.0 / (double)(i + 3));
    o += (size_t)sprintf(s + o, "], \"k\": \"v\"}, true]");
    *len = o;
    return s;
}

Test(jsonread, trees_live_in_the_arena_until_released)
{
    struct jsonread_error e;
    json_error_t je;
    size_t len;
    char *big = numbers_document(20000, &len);
    json_t *theirs = json_loadb(big, len, FLAGS, &je);
    const struct jv *a, *b, *c, *small;
    json_t *ja;
    const void *at;

    cr_assert_not_null(theirs, "%s", je.text);
    /* Released, the arena is reused: the next tree starts where the first
     * did, after a small tree, a large one (blocks past the first) and a
     * refused document alike. */
    small = load("{\"a\": [1, 2.5, \"s\"]}", &e);
    cr_assert_not_null(small);
    at = small;
    jsonread_release(small);
    a = jsonread_load(big, len, &e);
    cr_assert_not_null(a, "%s", e.text);
    ja = to_jansson(a);
    cr_expect(json_equal(ja, theirs));
    json_decref(ja);
    jsonread_release(a);
    cr_expect_null(load("{\"a\": [1, 2.5, }", &e));
    small = load("{\"a\": [1, 2.5, \"s\"]}", &e);
    cr_expect_eq((const void *)small, at, "the arena was not reset");
    /* A second tree while one is held comes from malloc, and each is
     * whole whichever is released first. */
    b = jsonread_load(big, len, &e);
    cr_assert_not_null(b, "%s", e.text);
    c = load("[true, {\"k\": -0.5}]", &e);
    cr_assert_not_null(c);
    ja = to_jansson(b);
    cr_expect(json_equal(ja, theirs));
    json_decref(ja);
    jsonread_release(small);
    ja = to_jansson(b);
    cr_expect(json_equal(ja, theirs), "the malloc'd tree was touched");
    json_decref(ja);
    cr_expect_eq(jv_number(jv_get(jv_at(c, 1), "k")), -0.5);
    jsonread_release(b);
    jsonread_release(c);
    /* A root that is a jansson constant releases the arena too. */
    c = load("true", &e);
    cr_expect(c != NULL && c->type == JV_TRUE);
    jsonread_release(c);
    small = load("{\"a\": [1, 2.5, \"s\"]}", &e);
    cr_expect_eq((const void *)small, at, "the arena was not reset");
    jsonread_release(small);
    jsonread_release(NULL);
    json_decref(theirs);
    free(big);
}

/* Random reals in the forms a client writes (digits, a point, an
 * exponent, leading and trailing zeros), read exactly as strtod reads
 * them, bit for bit: the reader converts most of them without strtod. */
Test(jsonread, reals_read_as_strtod_reads_them)
{
    uint64_t state = 0x9E3779B97F4A7C15u;
    size_t mismatches = 0;

    for (int k = 0; k < 200000; k++) {
        char num[64] = {0};
        size_t o = 0;
        int ndig, point, ex;
        struct jsonread_error e;
        const struct jv *j;
        double want, got;

#define RND()                                                                  \
    (state ^= state << 13, state ^= state >> 7, state ^= state << 17, state)
        if (RND() % 2)
            num[o++] = '-';
        ndig = 1 + (int)(RND() % 20);
        point = (int)(RND() % (unsigned)(ndig + 1));
        if (RND() % 4 == 0) /* leading zeros: 0.000ddd */
            o += (size_t)sprintf(num + o, "0.%0*d", (int)(RND() % 8), 0);
        for (int d = 0; d < ndig; d++) {
            if (d == point && d > 0 && !strchr(num, '.'))
                num[o++] = '.';
            num[o++] = (char)('0' + (d == 0 && !strchr(num, '.') && ndig > 1
                                         ? 1 + RND() % 9
                                         : RND() % 10));
        }
        ex = (int)(RND() % 61) - 30;
        if (!strchr(num, '.') || RND() % 2)
            o += (size_t)sprintf(num + o, "%s%d", RND() % 2 ? "e" : "E", ex);
        num[o] = '\0';
        want = strtod(num, NULL);
        j = jsonread_load(num, o, &e);
        cr_assert_not_null(j, "%s: %s", num, e.text);
        cr_assert(j->type == JV_REAL, "%s", num);
        got = j->u.r;
        if (memcmp(&got, &want, sizeof(got)) != 0 && mismatches++ < 10)
            cr_log_error("%s: %.17g, strtod %.17g", num, got, want);
        jsonread_release(j);
#undef RND
    }
    cr_expect_eq(mismatches, 0, "%zu reals read unlike strtod", mismatches);
}

/* Objects past the linear duplicate check go through the keyed table:
 * 20,000 distinct keys are accepted as jansson accepts them, a key that
 * repeats one 19,000 members back is refused at its own position, and so
 * is one that repeats within the first few. */
Test(jsonread, large_objects_find_their_duplicates)
{
    enum { N = 20000 };
    char *s = malloc(32 * N + 64), why[160];
    size_t o = 0, at = 0;
    struct jsonread_error e;

    cr_assert_not_null(s);
    s[o++] = '{';
    for (int i = 0; i < N; i++)
        o += (size_t)sprintf(s + o, "%s\"k%d\":%d", i ? "," : "", i, i);
    s[o++] = '}';
    cr_expect(agree(s, o, why, sizeof(why)), "%s", why);

    /* Member 19,500 named like member 500. */
    o = 0;
    s[o++] = '{';
    for (int i = 0; i < N; i++) {
        if (i)
            s[o++] = ',';
        if (i == 19500)
            at = o;
        o += (size_t)sprintf(s + o, "\"k%d\":%d", i == 19500 ? 500 : i, i);
    }
    s[o++] = '}';
    cr_expect(agree(s, o, why, sizeof(why)), "%s", why);
    cr_expect_null(jsonread_load(s, o, &e));
    cr_expect_str_eq(e.text, "duplicate object key");
    cr_expect_eq(e.position, at);

    cr_expect_null(load("{\"a\":1,\"b\":2,\"c\":3,\"b\":4}", &e));
    cr_expect_str_eq(e.text, "duplicate object key");
    cr_expect_eq(e.position, 19);
    free(s);
}

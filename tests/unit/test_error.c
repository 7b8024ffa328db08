/*
 * test_error: the error module (src/engine/error.c).
 *
 * The mapping of every code of PH_ERROR_MAP to its HTTP status, problem slug
 * and title is checked against a table written out here by hand, so that a
 * changed mapping fails; then the problem accumulator: error_fail keeps the
 * first code, sets the detail once, adds an item per pointer, counts the
 * items past PH_PROBLEM_MAX_ERRORS and truncates long strings without
 * overflowing; error_detail overwrites the detail.
 */
#include <criterion/criterion.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "potholed/error.h"

struct mapping {
    ph_status code;
    int status;
    const char *slug;
    const char *title;
};

/* The contract, written out by hand: do not generate it from the map. */
static const struct mapping MAPPINGS[] = {
    {PH_OK, 200, "ok", "OK"},
    {PH_E_JSON_SYNTAX, 400, "malformed-json", "Malformed JSON"},
    {PH_E_BAD_REQUEST, 400, "bad-request", "Bad request"},
    {PH_E_UNAUTHORIZED, 401, "unauthorized", "Unauthorized"},
    {PH_E_NOT_FOUND, 404, "not-found", "Not found"},
    {PH_E_UNKNOWN_VEHICLE, 404, "unknown-vehicle", "Vehicle not in the cache"},
    {PH_E_METHOD, 405, "method-not-allowed", "Method not allowed"},
    {PH_E_NOT_ACCEPTABLE, 406, "not-acceptable", "Not acceptable"},
    {PH_E_TOO_LARGE, 413, "body-too-large", "Request body too large"},
    {PH_E_MEDIA_TYPE, 415, "unsupported-media-type", "Unsupported media type"},
    {PH_E_INVALID, 422, "invalid-request", "Invalid request"},
    {PH_E_NOT_SYMMETRIC, 422, "not-symmetric", "Matrix is not symmetric"},
    {PH_E_MASS_NOT_SPD, 422, "mass-not-positive-definite",
     "Mass matrix is not positive definite"},
    {PH_E_STIFFNESS_NOT_SPD, 422, "stiffness-not-positive-definite",
     "Supported stiffness is not positive definite"},
    {PH_E_DIMENSION, 422, "dimension-mismatch", "Dimensions disagree"},
    {PH_E_LIMIT, 422, "limit-exceeded", "Request exceeds a limit"},
    {PH_E_ILL_CONDITIONED, 422, "ill-conditioned",
     "Damped modes are ill-conditioned"},
    {PH_E_DRAINING, 503, "draining", "Service is shutting down"},
    {PH_E_OVERLOADED, 503, "overloaded", "Service is overloaded"},
    {PH_E_NO_CONVERGENCE, 500, "no-convergence",
     "Eigensolver did not converge"},
    {PH_E_NOMEM, 500, "out-of-memory", "Out of memory"},
    {PH_E_INTERNAL, 500, "internal-error", "Internal error"},
};

#define NMAPPINGS (sizeof(MAPPINGS) / sizeof(MAPPINGS[0]))

/* The number of codes the map generates, to catch a code added to the map
 * and not to the table above. */
#define PH_COUNT_CODE(code, status, slug, title) +1
static const size_t NCODES = 0 PH_ERROR_MAP(PH_COUNT_CODE);
#undef PH_COUNT_CODE

Test(error, every_code_maps_to_its_status_slug_and_title)
{
    cr_assert_eq(NMAPPINGS, NCODES,
                 "the table lists %zu codes, PH_ERROR_MAP has %zu", NMAPPINGS,
                 NCODES);
    for (size_t i = 0; i < NMAPPINGS; i++) {
        const struct mapping *mp = &MAPPINGS[i];

        /* The enum follows the map's order, starting at 0. */
        cr_assert_eq((size_t)mp->code, i, "%s: enum value %d", mp->slug,
                     (int)mp->code);
        cr_assert_eq(error_http_status(mp->code), mp->status,
                     "%s: status %d, want %d", mp->slug,
                     error_http_status(mp->code), mp->status);
        cr_assert_str_eq(error_slug(mp->code), mp->slug);
        cr_assert_str_eq(error_title(mp->code), mp->title);
    }
}

Test(error, slugs_are_unique_and_url_safe)
{
    for (size_t i = 0; i < NMAPPINGS; i++) {
        const char *s = error_slug(MAPPINGS[i].code);

        cr_assert_gt(strlen(s), 0);
        for (const char *c = s; *c; c++)
            cr_assert((*c >= 'a' && *c <= 'z') || *c == '-',
                      "slug \"%s\" has '%c'", s, *c);
        for (size_t j = i + 1; j < NMAPPINGS; j++)
            cr_assert_str_neq(s, error_slug(MAPPINGS[j].code));
    }
}

Test(error, status_classes)
{
    /* Client errors are 4xx, server errors 5xx, only PH_OK is 200: the
     * command line's exit status (2 or 1) depends on it. */
    for (size_t i = 0; i < NMAPPINGS; i++) {
        int st = error_http_status(MAPPINGS[i].code);

        if (MAPPINGS[i].code == PH_OK)
            cr_assert_eq(st, 200);
        else
            cr_assert(st >= 400 && st <= 599, "%s: %d", MAPPINGS[i].slug, st);
    }
}

Test(error, unknown_code_is_internal)
{
    ph_status bogus = (ph_status)(NCODES + 100);

    cr_assert_eq(error_http_status(bogus), 500);
    cr_assert_str_eq(error_slug(bogus), "internal-error");
    cr_assert_str_eq(error_title(bogus), "Internal error");
}

Test(error, init_zeroes)
{
    struct ph_problem pb, zero;

    memset(&pb, 0x5A, sizeof(pb));
    memset(&zero, 0, sizeof(zero));
    error_problem_init(&pb);
    cr_assert_eq(pb.code, PH_OK);
    cr_assert_eq(pb.nerrors, 0);
    cr_assert_eq(pb.dropped, 0);
    cr_assert_str_eq(pb.detail, "");
    cr_assert_eq(memcmp(&pb, &zero, sizeof(pb)), 0);
}

Test(error, first_code_wins)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(error_fail(&pb, PH_E_INVALID, "/speed", "must be > 0"),
                 PH_E_INVALID);
    /* A later code only adds its item; the return value is the first. */
    cr_assert_eq(error_fail(&pb, PH_E_LIMIT, "/curves", "too many"),
                 PH_E_INVALID);
    cr_assert_eq(error_fail(&pb, PH_E_NOMEM, NULL, "out of memory"),
                 PH_E_INVALID);
    cr_assert_eq(pb.code, PH_E_INVALID);
    cr_assert_eq(pb.nerrors, 2);
    cr_assert_eq(pb.dropped, 0);
}

Test(error, detail_is_set_once)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    error_fail(&pb, PH_E_DIMENSION, "/vehicle/sensor", "must have %d rows", 3);
    cr_assert_str_eq(pb.detail, "/vehicle/sensor: must have 3 rows");
    error_fail(&pb, PH_E_INVALID, "/speed", "must be > 0");
    error_fail(&pb, PH_E_INVALID, NULL, "another sentence");
    cr_assert_str_eq(pb.detail, "/vehicle/sensor: must have 3 rows");
}

Test(error, detail_without_pointer)
{
    struct ph_problem pb;

    /* No pointer: the detail is the message, and no item is added. */
    error_problem_init(&pb);
    cr_assert_eq(error_fail(&pb, PH_E_NOMEM, NULL, "out of %s", "memory"),
                 PH_E_NOMEM);
    cr_assert_str_eq(pb.detail, "out of memory");
    cr_assert_eq(pb.nerrors, 0);
    cr_assert_eq(pb.dropped, 0);
}

Test(error, root_pointer_is_an_item)
{
    struct ph_problem pb;

    /* "" is the root: it is an item, and the detail has no "pointer: ". */
    error_problem_init(&pb);
    error_fail(&pb, PH_E_INVALID, "", "the document must be a JSON object");
    cr_assert_str_eq(pb.detail, "the document must be a JSON object");
    cr_assert_eq(pb.nerrors, 1);
    cr_assert_str_eq(pb.items[0].pointer, "");
    cr_assert_str_eq(pb.items[0].message, "the document must be a JSON object");
}

Test(error, items_keep_pointer_and_message_in_order)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    error_fail(&pb, PH_E_INVALID, "/vehicle/mass", "must be %s", "finite");
    error_fail(&pb, PH_E_INVALID, "/a~1b~0c", "unknown member");
    error_fail(&pb, PH_E_INVALID, NULL, "not an item");
    error_fail(&pb, PH_E_LIMIT, "/irregularity/3/x", "has %zu entries",
               (size_t)7);
    cr_assert_eq(pb.nerrors, 3);
    cr_assert_str_eq(pb.items[0].pointer, "/vehicle/mass");
    cr_assert_str_eq(pb.items[0].message, "must be finite");
    cr_assert_str_eq(pb.items[1].pointer, "/a~1b~0c");
    cr_assert_str_eq(pb.items[1].message, "unknown member");
    cr_assert_str_eq(pb.items[2].pointer, "/irregularity/3/x");
    cr_assert_str_eq(pb.items[2].message, "has 7 entries");
    /* Untouched items stay zero. */
    cr_assert_str_eq(pb.items[3].pointer, "");
    cr_assert_str_eq(pb.items[3].message, "");
}

/* A problem followed by a canary, to see writes past its end. */
struct guarded {
    struct ph_problem pb;
    unsigned char canary[256];
};

static void guard(struct guarded *g)
{
    memset(g, 0, sizeof(*g));
    error_problem_init(&g->pb);
    memset(g->canary, 0xC3, sizeof(g->canary));
}

static bool guard_intact(const struct guarded *g)
{
    for (size_t i = 0; i < sizeof(g->canary); i++)
        if (g->canary[i] != 0xC3)
            return false;
    return true;
}

Test(error, items_past_the_maximum_are_counted)
{
    struct guarded g;
    const size_t extra = 5;

    guard(&g);
    for (size_t i = 0; i < PH_PROBLEM_MAX_ERRORS + extra; i++) {
        char ptr[32];

        snprintf(ptr, sizeof(ptr), "/m%zu", i);
        cr_assert_eq(error_fail(&g.pb, PH_E_INVALID, ptr, "bad %zu", i),
                     PH_E_INVALID);
    }
    /* Calls without a pointer are neither items nor dropped. */
    error_fail(&g.pb, PH_E_INVALID, NULL, "no pointer");
    cr_assert_eq(g.pb.nerrors, PH_PROBLEM_MAX_ERRORS);
    cr_assert_eq(g.pb.dropped, extra);
    for (size_t i = 0; i < PH_PROBLEM_MAX_ERRORS; i++) {
        char ptr[32], msg[32];

        snprintf(ptr, sizeof(ptr), "/m%zu", i);
        snprintf(msg, sizeof(msg), "bad %zu", i);
        cr_assert_str_eq(g.pb.items[i].pointer, ptr);
        cr_assert_str_eq(g.pb.items[i].message, msg);
    }
    cr_assert_str_eq(g.pb.detail, "/m0: bad 0");
    cr_assert(guard_intact(&g));
}

Test(error, long_strings_are_truncated_safely)
{
    struct guarded g;
    char longptr[1000], longmsg[1000];

    memset(longptr, 'p', sizeof(longptr) - 1);
    longptr[0] = '/';
    longptr[sizeof(longptr) - 1] = '\0';
    memset(longmsg, 'm', sizeof(longmsg) - 1);
    longmsg[sizeof(longmsg) - 1] = '\0';

    /* Fill every slot, so the last one is at the end of the struct. */
    guard(&g);
    for (size_t i = 0; i < PH_PROBLEM_MAX_ERRORS + 1; i++)
        error_fail(&g.pb, PH_E_INVALID, longptr, "%s", longmsg);
    cr_assert(guard_intact(&g));
    cr_assert_eq(g.pb.nerrors, PH_PROBLEM_MAX_ERRORS);
    cr_assert_eq(g.pb.dropped, 1);
    for (size_t i = 0; i < PH_PROBLEM_MAX_ERRORS; i++) {
        const struct ph_problem_item *it = &g.pb.items[i];

        /* Cut to the buffer, NUL-terminated, a prefix of the input. */
        cr_assert_eq(strlen(it->pointer), PH_PROBLEM_POINTER_LEN - 1);
        cr_assert_eq(strncmp(it->pointer, longptr, sizeof(it->pointer) - 1), 0);
        cr_assert_eq(strlen(it->message), PH_PROBLEM_MESSAGE_LEN - 1);
        cr_assert_eq(strncmp(it->message, longmsg, sizeof(it->message) - 1), 0);
    }
    cr_assert_eq(strlen(g.pb.detail), PH_PROBLEM_DETAIL_LEN - 1);
    cr_assert_eq(strncmp(g.pb.detail, longptr, PH_PROBLEM_DETAIL_LEN - 1), 0);
}

Test(error, long_message_in_detail_is_cut_at_the_message_buffer)
{
    struct ph_problem pb;
    char longmsg[600];

    memset(longmsg, 'x', sizeof(longmsg) - 1);
    longmsg[sizeof(longmsg) - 1] = '\0';
    error_problem_init(&pb);
    error_fail(&pb, PH_E_INVALID, "/speed", "%s", longmsg);
    /* "/speed: " then the message as cut to PH_PROBLEM_MESSAGE_LEN - 1. */
    cr_assert_eq(strlen(pb.detail), 8 + PH_PROBLEM_MESSAGE_LEN - 1);
    cr_assert_eq(strncmp(pb.detail, "/speed: xxx", 11), 0);
    cr_assert_eq(pb.detail[strlen(pb.detail) - 1], 'x');
}

Test(error, detail_overwrites)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    error_fail(&pb, PH_E_LIMIT, "/curves", "too many points");
    error_detail(&pb, "the curves hold %d numbers", 42);
    cr_assert_str_eq(pb.detail, "the curves hold 42 numbers");
    error_detail(&pb, "%s", "second");
    cr_assert_str_eq(pb.detail, "second");
    /* The code and the items are untouched. */
    cr_assert_eq(pb.code, PH_E_LIMIT);
    cr_assert_eq(pb.nerrors, 1);
    cr_assert_str_eq(pb.items[0].pointer, "/curves");
    cr_assert_str_eq(pb.items[0].message, "too many points");
    /* And error_fail does not overwrite what error_detail set. */
    error_fail(&pb, PH_E_INVALID, "/speed", "must be > 0");
    cr_assert_str_eq(pb.detail, "second");
}

Test(error, detail_on_a_fresh_problem_and_truncation)
{
    struct guarded g;
    char longmsg[1000];

    memset(longmsg, 'd', sizeof(longmsg) - 1);
    longmsg[sizeof(longmsg) - 1] = '\0';
    guard(&g);
    error_detail(&g.pb, "%s", longmsg);
    cr_assert_eq(g.pb.code, PH_OK);
    cr_assert_eq(g.pb.nerrors, 0);
    cr_assert_eq(strlen(g.pb.detail), PH_PROBLEM_DETAIL_LEN - 1);
    cr_assert_eq(strncmp(g.pb.detail, longmsg, PH_PROBLEM_DETAIL_LEN - 1), 0);
    cr_assert(guard_intact(&g));
    /* The next item lands after the detail, undamaged by it. */
    error_fail(&g.pb, PH_E_INVALID, "/x", "y");
    cr_assert_str_eq(g.pb.items[0].pointer, "/x");
    cr_assert_eq(strlen(g.pb.detail), PH_PROBLEM_DETAIL_LEN - 1);
}

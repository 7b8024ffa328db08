/*
 * error: the mapping of PH_ERROR_MAP and the problem accumulator.  The
 * status, slug and title of every code come from one table generated from
 * the map, so a code cannot be added without them.
 */
#include "potholed/error.h"

#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

/* Each code's status, slug and title, generated from the one list. */
static const struct {
    int status;
    const char *slug, *title;
} INFO[] = {
#define PH_ERROR_INFO(c, status, slug, title) [c] = {status, slug, title},
    PH_ERROR_MAP(PH_ERROR_INFO)
#undef PH_ERROR_INFO
};

/* A code outside the list (a corrupted value) reads as an internal error. */
static ph_status known(ph_status code)
{
    return (unsigned)code < sizeof(INFO) / sizeof(INFO[0]) ? code
                                                           : PH_E_INTERNAL;
}

int error_http_status(ph_status code)
{
    return INFO[known(code)].status;
}

const char *error_slug(ph_status code)
{
    return INFO[known(code)].slug;
}

const char *error_title(ph_status code)
{
    return INFO[known(code)].title;
}

void error_problem_init(struct ph_problem *pb)
{
    memset(pb, 0, sizeof(*pb));
    pb->code = PH_OK;
}

/* Adds an item (pointer, message), or counts it dropped; NULL when dropped. */
static struct ph_problem_item *add_item(struct ph_problem *pb,
                                        const char *pointer, const char *msg)
{
    struct ph_problem_item *it;

    if (pb->nerrors >= PH_PROBLEM_MAX_ERRORS) {
        pb->dropped++;
        return NULL;
    }
    it = &pb->items[pb->nerrors++];
    it->field = PH_FIELD_NONE;
    it->index[0] = it->index[1] = 0;
    snprintf(it->pointer, sizeof(it->pointer), "%s", pointer);
    snprintf(it->message, sizeof(it->message), "%s", msg);
    return it;
}

ph_status error_fail(struct ph_problem *pb, ph_status code, const char *pointer,
                     const char *fmt, ...)
{
    char msg[PH_PROBLEM_MESSAGE_LEN];
    va_list ap;

    va_start(ap, fmt);
    vsnprintf(msg, sizeof(msg), fmt, ap);
    va_end(ap);

    if (pb->code == PH_OK)
        pb->code = code;
    if (pb->detail[0] == '\0') {
        if (pointer != NULL && pointer[0] != '\0')
            snprintf(pb->detail, sizeof(pb->detail), "%s: %s", pointer, msg);
        else
            snprintf(pb->detail, sizeof(pb->detail), "%s", msg);
    }
    if (pointer != NULL)
        add_item(pb, pointer, msg);
    return pb->code;
}

ph_status error_fault(struct ph_problem *pb, ph_status code,
                      enum ph_field field, size_t i, size_t j, const char *fmt,
                      ...)
{
    char msg[PH_PROBLEM_MESSAGE_LEN];
    bool set_detail = pb->detail[0] == '\0';
    struct ph_problem_item *it = NULL;
    va_list ap;

    va_start(ap, fmt);
    vsnprintf(msg, sizeof(msg), fmt, ap);
    va_end(ap);

    if (pb->code == PH_OK)
        pb->code = code;
    if (set_detail)
        snprintf(pb->detail, sizeof(pb->detail), "%s", msg);
    if (field != PH_FIELD_NONE && (it = add_item(pb, "", msg)) != NULL) {
        it->field = field;
        it->index[0] = i;
        it->index[1] = j;
        if (set_detail)
            pb->detail_item = pb->nerrors;
    }
    return pb->code;
}

void error_detail(struct ph_problem *pb, const char *fmt, ...)
{
    va_list ap;

    pb->detail_item = 0;
    va_start(ap, fmt);
    vsnprintf(pb->detail, sizeof(pb->detail), fmt, ap);
    va_end(ap);
}

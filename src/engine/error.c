/*
 * error: the mapping of PH_ERROR_MAP and the problem accumulator.  The
 * switches have no default, so -Wswitch names a code added to the map and
 * forgotten here (there is nothing to forget: all three are generated).
 */
#include "potholed/error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

int error_http_status(ph_status code)
{
    switch (code) {
#define PH_ERROR_CASE(c, status, slug, title)                                  \
    case c:                                                                    \
        return status;
        PH_ERROR_MAP(PH_ERROR_CASE)
#undef PH_ERROR_CASE
    }
    return 500;
}

const char *error_slug(ph_status code)
{
    switch (code) {
#define PH_ERROR_CASE(c, status, slug, title)                                  \
    case c:                                                                    \
        return slug;
        PH_ERROR_MAP(PH_ERROR_CASE)
#undef PH_ERROR_CASE
    }
    return "internal-error";
}

const char *error_title(ph_status code)
{
    switch (code) {
#define PH_ERROR_CASE(c, status, slug, title)                                  \
    case c:                                                                    \
        return title;
        PH_ERROR_MAP(PH_ERROR_CASE)
#undef PH_ERROR_CASE
    }
    return "Internal error";
}

void error_problem_init(struct ph_problem *pb)
{
    memset(pb, 0, sizeof(*pb));
    pb->code = PH_OK;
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
    if (pointer != NULL) {
        if (pb->nerrors < PH_PROBLEM_MAX_ERRORS) {
            struct ph_problem_item *it = &pb->items[pb->nerrors++];
            snprintf(it->pointer, sizeof(it->pointer), "%s", pointer);
            snprintf(it->message, sizeof(it->message), "%s", msg);
        } else {
            pb->dropped++;
        }
    }
    return pb->code;
}

void error_detail(struct ph_problem *pb, const char *fmt, ...)
{
    va_list ap;

    va_start(ap, fmt);
    vsnprintf(pb->detail, sizeof(pb->detail), fmt, ap);
    va_end(ap);
}

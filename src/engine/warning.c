/*
 * warning: the fixed-capacity list of warnings (include/potholed/warning.h).
 */
#include "potholed/warning.h"

#include <stdarg.h>
#include <stdio.h>

void warnings_add(struct ph_warnings *list, const struct ph_warning *w,
                  const char *fmt, ...)
{
    struct ph_warning *it;
    va_list ap;

    if (list->count >= list->cap) {
        list->dropped++;
        return;
    }
    it = &list->items[list->count++];
    *it = *w;
    va_start(ap, fmt);
    vsnprintf(it->message, sizeof(it->message), fmt, ap);
    va_end(ap);
}

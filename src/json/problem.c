/*
 * problem: the RFC 9457 problem document of a struct ph_problem (codec.h):
 * {"type", "title", "status", "detail", "errors": [{"pointer",
 * "message"}]}, compact, as jansson's json_dumps wrote it.
 */
#include "json/codec.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json/pointer.h"
#include "json/utf8.h"
#include "json/write.h"

/*
 * A JSON string of s.  Details quote the client's bytes (the reader's
 * error text does, near the error), so every byte that is not part of a
 * well-formed UTF-8 sequence becomes '?'; an incomplete sequence that
 * truncation into a fixed buffer left at the end is dropped.
 */
static void text(struct write *w, const char *s)
{
    const unsigned char *u = (const unsigned char *)s;
    size_t n = strlen(s), o = 0;
    char *buf = malloc(n + 1); /* '?' replaces one byte or more */

    if (buf == NULL) {
        if (w->status == WRITE_OK)
            w->status = WRITE_NOMEM;
        return;
    }
    for (size_t i = 0; i < n;) {
        size_t k = u[i] < 0x80 ? 1 : utf8_seq(u + i, u + n);

        if (k == 0) {
            /* A valid lead cut off by the end of the text: drop it. */
            bool cut = u[i] >= 0xC2 && u[i] <= 0xF4 && i + utf8_len(u[i]) > n;

            for (size_t c = i + 1; cut && c < n; c++)
                cut = (u[c] & 0xC0) == 0x80;
            if (cut)
                break;
            buf[o++] = '?';
            i++;
            continue;
        }
        memcpy(buf + o, s + i, k);
        o += k;
        i += k;
    }
    write_string(w, buf, o);
    free(buf);
}

/* More than the longest document: every byte of the struct escaped as
 * \u00XX, and the member names. */
#define PROBLEM_MAX (1024 + 6 * sizeof(struct ph_problem))

char *codec_encode_problem(const struct ph_problem *pb, size_t *len)
{
    struct ph_problem resolved = *pb; /* pointers from the engine's fields */
    struct write w;
    char type[64];
    ph_status code = pb->code == PH_OK ? PH_E_INTERNAL : pb->code;

    pointer_resolve(&resolved, false);
    pb = &resolved;
    if (!write_init(&w, 1024, PROBLEM_MAX))
        return NULL;
    snprintf(type, sizeof(type), "/problems/%s", error_slug(code));
    WRITE_LIT(&w, "{\"type\":");
    write_cstring(&w, type);
    WRITE_LIT(&w, ",\"title\":");
    write_cstring(&w, error_title(code));
    WRITE_LIT(&w, ",\"status\":");
    write_uint(&w, (unsigned)error_http_status(code)); /* 100 to 599 */
    WRITE_LIT(&w, ",\"detail\":");
    text(&w, pb->detail[0] ? pb->detail : error_title(code));
    WRITE_LIT(&w, ",\"errors\":[");
    for (size_t i = 0; i < pb->nerrors && w.status == WRITE_OK; i++) {
        if (i > 0)
            write_char(&w, ',');
        WRITE_LIT(&w, "{\"pointer\":");
        text(&w, pb->items[i].pointer);
        WRITE_LIT(&w, ",\"message\":");
        text(&w, pb->items[i].message);
        write_char(&w, '}');
    }
    WRITE_LIT(&w, "]}");
    return write_finish(&w, len);
}

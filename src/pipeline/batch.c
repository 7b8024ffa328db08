/*
 * batch: the line splitter and the answer of one line of an NDJSON batch
 * (batch.h).
 *
 * The splitter looks for newlines with memchr and hands a line that lies
 * whole inside the piece fed straight out of it, without a copy; only the
 * partial line at a piece's end is kept, in a buffer that grows with it up
 * to max_line bytes and no further.  A line's final CR is never stored: it
 * is held back as a flag until the next byte tells whether it was final
 * (a newline follows) or part of the line, so a line of exactly max_line
 * bytes before its CRLF fits the buffer.
 */
#include "pipeline/batch.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json/codec.h"

struct ph_lines {
    size_t max_line;
    char *buf; /* the partial line, len bytes of cap (cap <= max_line) */
    size_t len, cap;
    bool cr;       /* the partial line's last byte was a CR, not in buf */
    bool skipping; /* inside a too-long line, already reported          */
    size_t lineno; /* lines seen (handed out, skipped or reported)     */
};

struct ph_lines *lines_new(size_t max_line)
{
    struct ph_lines *l = calloc(1, sizeof(*l));

    if (l != NULL)
        l->max_line = max_line;
    return l;
}

void lines_free(struct ph_lines *l)
{
    if (l == NULL)
        return;
    free(l->buf);
    free(l);
}

size_t lines_count(const struct ph_lines *l)
{
    return l->lineno;
}

size_t lines_buffer_bytes(const struct ph_lines *l)
{
    return l->cap;
}

/* Empty, or only spaces, tabs and CRs. */
static bool blank(const char *s, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (s[i] != ' ' && s[i] != '\t' && s[i] != '\r')
            return false;
    return true;
}

/* One complete line of n bytes (its final CR already gone): counted, and
 * handed to fn unless it is blank.  Returns fn's answer. */
static bool emit(struct ph_lines *l, const char *s, size_t n, ph_line_fn fn,
                 void *cls)
{
    l->lineno++;
    if (blank(s, n))
        return true;
    return fn(cls, l->lineno, s, n, false);
}

/* The current line is too long: n bytes so far.  Reported once, counted,
 * and the partial line dropped (its buffer kept for the next lines). */
static bool too_long(struct ph_lines *l, size_t n, ph_line_fn fn, void *cls)
{
    l->lineno++;
    l->len = 0;
    l->cr = false;
    return fn(cls, l->lineno, NULL, n, true);
}

/* Appends n bytes to the partial line; false when out of memory.  The
 * caller has checked that the line stays within max_line. */
static bool append(struct ph_lines *l, const char *s, size_t n)
{
    if (n == 0)
        return true;
    if (l->len + n > l->cap) {
        size_t cap = l->cap > 0 ? l->cap : 256;
        char *nb;

        while (cap < l->len + n)
            cap = cap > l->max_line / 2 ? l->max_line : cap * 2;
        if (cap > l->max_line)
            cap = l->max_line;
        nb = realloc(l->buf, cap);
        if (nb == NULL)
            return false;
        l->buf = nb;
        l->cap = cap;
    }
    memcpy(l->buf + l->len, s, n);
    l->len += n;
    return true;
}

size_t lines_feed(struct ph_lines *l, const char *buf, size_t n, ph_line_fn fn,
                  void *cls)
{
    size_t pos = 0;

    while (pos < n) {
        const char *nl = memchr(buf + pos, '\n', n - pos);
        size_t seg = (nl != NULL ? (size_t)(nl - buf) : n) - pos;
        size_t next = nl != NULL ? pos + seg + 1 : n;
        const char *s = buf + pos;
        bool go;

        if (l->skipping) {
            /* The rest of a line already reported: dropped unread. */
            l->skipping = nl == NULL;
            pos = next;
            continue;
        }
        if (l->len == 0 && !l->cr && nl != NULL) {
            /* A whole line inside the piece: handed out from it. */
            size_t len = seg > 0 && s[seg - 1] == '\r' ? seg - 1 : seg;

            go = len > l->max_line ? too_long(l, len, fn, cls)
                                   : emit(l, s, len, fn, cls);
            pos = next;
            if (!go)
                return pos;
            continue;
        }
        /* The partial line grows by a held-back CR that turned out not to
         * be final (when more bytes than a newline follow it) and by the
         * segment less its own last CR, which is held back in turn. */
        {
            bool held = l->cr && seg > 0;
            bool last_cr = seg > 0 && s[seg - 1] == '\r';
            size_t body = last_cr ? seg - 1 : seg;
            size_t grown = l->len + (held ? 1 : 0) + body;

            if (grown > l->max_line) {
                go = too_long(l, grown, fn, cls);
                l->skipping = nl == NULL;
                pos = next;
                if (!go)
                    return pos;
                continue;
            }
            if ((held && !append(l, "\r", 1)) || !append(l, s, body))
                return (size_t)-1;
            if (seg > 0)
                l->cr = last_cr;
        }
        pos = next;
        if (nl != NULL) {
            size_t len = l->len;

            l->len = 0;
            l->cr = false;
            if (!emit(l, l->buf, len, fn, cls))
                return pos;
        }
    }
    return pos;
}

bool lines_finish(struct ph_lines *l, ph_line_fn fn, void *cls)
{
    bool had = l->len > 0 || l->cr;
    size_t len = l->len;

    l->len = 0;
    l->cr = false;
    if (l->skipping) {
        /* A last too-long line without its newline, already reported. */
        l->skipping = false;
        return true;
    }
    if (!had)
        return true;
    return emit(l, l->buf, len, fn, cls);
}

/* ---- the answer of one line --------------------------------------------- */

/* The problem of last resort, when the problem itself cannot be encoded
 * (as the command line's single documents have it). */
static const char NOMEM_PROBLEM[] =
    "{\"type\":\"/problems/internal-error\",\"title\":\"Internal error\","
    "\"status\":500,\"detail\":\"the problem document could not be "
    "encoded\",\"errors\":[]}";

/*
 * The line: "{\"line\":N," then the document doc (doc_len bytes, starting
 * with '{') after its '{', then "\n".  With doc NULL only the start (the
 * stream form).  NULL when out of memory.
 */
/* The start of an answer line, "{\"line\":N" and a comma unless empty
 * (no member follows), into head (at least 48 bytes); its length.  Every
 * line of a batch has one: written by hand, not by snprintf. */
static size_t line_head(char *head, size_t lineno, bool empty)
{
    char digits[24];
    size_t nd = 0, n = 0;

    do {
        digits[nd++] = (char)('0' + lineno % 10);
        lineno /= 10;
    } while (lineno > 0);
    memcpy(head, "{\"line\":", 8);
    n = 8;
    while (nd > 0)
        head[n++] = digits[--nd];
    if (!empty)
        head[n++] = ',';
    return n;
}

/*
 * The answer doc (owned, doc_len bytes, starting with '{') as line lineno,
 * in doc's own buffer, grown (realloc): the line's start, doc after its
 * '{', then "\n" and a NUL.  NULL when out of memory (doc then freed).
 */
static char *line_in_place(size_t lineno, char *doc, size_t doc_len,
                           size_t *len)
{
    char head[48];
    size_t hn = line_head(head, lineno, doc_len >= 2 && doc[1] == '}');
    size_t total = hn + (doc_len - 1) + 1;
    char *t = realloc(doc, total + 1);

    if (t == NULL) {
        free(doc);
        return NULL;
    }
    memmove(t + hn, t + 1, doc_len - 1);
    memcpy(t, head, hn);
    t[total - 1] = '\n';
    t[total] = '\0';
    *len = total;
    return t;
}

static char *with_line(size_t lineno, const char *doc, size_t doc_len,
                       size_t *len)
{
    char head[48];
    size_t hn;
    size_t rest, total;
    char *t;
    bool empty;

    /* An empty object would take no comma; no encoder writes one. */
    empty = doc != NULL && doc_len >= 2 && doc[1] == '}';
    hn = line_head(head, lineno, empty);
    rest = doc != NULL ? doc_len - 1 : 0;
    total = hn + rest + (doc != NULL ? 1 : 0);
    if ((t = malloc(total + 1)) == NULL)
        return NULL;
    memcpy(t, head, hn);
    if (doc != NULL) {
        memcpy(t + hn, doc + 1, rest);
        t[total - 1] = '\n';
    }
    t[total] = '\0';
    *len = total;
    return t;
}

/* The problem pb as answer line lineno. */
static ph_status problem_line(const struct ph_problem *pb, size_t lineno,
                              struct ph_batch_answer *a)
{
    size_t dlen = 0;
    char *doc = codec_encode_problem(pb, &dlen);

    a->ok = false;
    a->status = error_http_status(pb->code);
    if (doc == NULL || dlen < 2 || doc[0] != '{') {
        free(doc);
        a->status = 500;
        a->text = with_line(lineno, NOMEM_PROBLEM, sizeof(NOMEM_PROBLEM) - 1,
                            &a->len);
    } else {
        a->text = with_line(lineno, doc, dlen, &a->len);
        free(doc);
    }
    if (a->text == NULL) {
        memset(a, 0, sizeof(*a));
        return PH_E_NOMEM;
    }
    return PH_OK;
}

ph_status batch_answer(const struct ph_pipeline_in *in, size_t lineno,
                       const char *text, size_t len, bool too_long_line,
                       size_t max_line, struct ph_batch_answer *a)
{
    struct ph_pipeline_in q = *in;
    struct ph_pipeline_out out;
    struct ph_problem pb;
    char first = '\0';

    memset(a, 0, sizeof(*a));
    error_problem_init(&pb);
    if (too_long_line) {
        error_fail(&pb, PH_E_TOO_LARGE, NULL,
                   "the line is longer than %zu bytes (--max-body-bytes)",
                   max_line);
        return problem_line(&pb, lineno, a);
    }
    q.body = text;
    q.len = len;
    q.csv = false; /* a table is many lines: a batch answers JSON */
    if (pipeline_run(&q, &out, &pb) != PH_OK) {
        memcpy(a->vehicle_id, out.vehicle_id, sizeof(a->vehicle_id));
        a->cache = out.cache;
        return problem_line(&pb, lineno, a);
    }
    memcpy(a->vehicle_id, out.vehicle_id, sizeof(a->vehicle_id));
    a->cache = out.cache;
    a->ok = true;
    a->status = 200;
    if (out.stream != NULL) {
        /* The caller copies the stream as it is: its '{' is read away
         * here, where the line's start replaces it. */
        if (stream_read(out.stream, &first, 1) != 1 || first != '{' ||
            (a->text = with_line(lineno, NULL, 0, &a->len)) == NULL) {
            stream_free(out.stream);
            error_problem_init(&pb);
            error_fail(&pb, PH_E_NOMEM, NULL,
                       "out of memory while encoding the response");
            a->ok = false;
            return problem_line(&pb, lineno, a);
        }
        a->stream = out.stream;
        return PH_OK;
    }
    if (out.len < 2 || out.body[0] != '{' ||
        (a->text = line_in_place(lineno, out.body, out.len, &a->len)) == NULL) {
        if (a->text == NULL && out.len >= 2 && out.body[0] == '{')
            out.body = NULL; /* line_in_place freed it */
        free(out.body);
        error_problem_init(&pb);
        error_fail(&pb, PH_E_NOMEM, NULL,
                   "out of memory while encoding the response");
        a->ok = false;
        return problem_line(&pb, lineno, a);
    }
    return PH_OK;
}

void batch_answer_free(struct ph_batch_answer *a)
{
    free(a->text);
    stream_free(a->stream);
    memset(a, 0, sizeof(*a));
}

/*
 * stream: the parts of a document and their reading (stream.h).  The
 * documents themselves are built by encode.c and csv.c through a sink;
 * this file only records parts, formats them as they are read, and owns
 * what they point into.
 */
#include "json/stream.h"

#include <stdlib.h>
#include <string.h>

enum part_kind {
    PART_TEXT,  /* bytes as they are: literal text, or borrowed     */
    PART_REALS, /* a JSON array of reals of the result              */
    PART_CSV,   /* a block of CSV rows                              */
};

struct part {
    enum part_kind kind;
    union {
        struct {
            const char *p; /* NULL while building: then at off in text */
            size_t off, len;
        } text;
        struct {
            const double *x;
            size_t n;
        } reals;
        struct ph_csv_rows csv; /* cells owned by the part */
    } u;
};

/* What sink_release may give a stream (csv.c gives one array). */
#define STREAM_OWNED 4
/* Room past STREAM_BUFFER for the token that passes it (a number, a CSV
 * label), so that the buffer never grows. */
#define STREAM_SLACK 256

struct ph_stream {
    /* The literal parts, end to end; mark is where the one being written
     * started. */
    struct write text;
    size_t mark;
    struct part *parts;
    size_t nparts, cap;
    /* Reading: the part at cur, its cursor at (write_reals_part's and
     * csv_rows_write's tokens, a text's bytes); formatted bytes in buf,
     * of which out have been read. */
    size_t cur, at;
    struct write buf;
    size_t out;
    bool failed;
    /* What the parts point into. */
    struct ph_result res;
    struct ph_sim_result sim;
    struct ph_bridge_answer bridge;
    void *owned[STREAM_OWNED];
    size_t nowned;
    void (*release)(void *arg);
    void *release_arg;
    size_t held;
};

/* ---- building -------------------------------------------------------- */

struct ph_stream *stream_begin(struct ph_sink *k)
{
    struct ph_stream *s = calloc(1, sizeof(*s));

    if (s == NULL)
        return NULL;
    write_init(&s->text, 0, WRITE_UNBOUNDED);
    *k = (struct ph_sink){&s->text, s};
    return s;
}

/* A new part at the end of s; NULL (the text's status WRITE_NOMEM, which
 * fails the build) when out of memory. */
static struct part *push(struct ph_stream *s)
{
    if (s->nparts == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 16;
        struct part *p = cap > SIZE_MAX / sizeof(*p)
                             ? NULL
                             : realloc(s->parts, cap * sizeof(*p));

        if (p == NULL) {
            if (s->text.status == WRITE_OK)
                s->text.status = WRITE_NOMEM;
            return NULL;
        }
        s->parts = p;
        s->cap = cap;
    }
    return &s->parts[s->nparts++];
}

/* Ends the literal text written since the last part as a part of its own
 * (none when it is empty), before another kind of part. */
static bool close_text(struct ph_stream *s)
{
    struct part *p;

    if (s->text.status != WRITE_OK)
        return false;
    if (s->text.len == s->mark)
        return true;
    p = push(s);
    if (p == NULL)
        return false;
    p->kind = PART_TEXT;
    p->u.text.p = NULL;
    p->u.text.off = s->mark;
    p->u.text.len = s->text.len - s->mark;
    s->mark = s->text.len;
    return true;
}

void sink_reals_part(struct ph_sink *k, const double *x, size_t n)
{
    struct part *p;

    if (!close_text(k->s) || (p = push(k->s)) == NULL)
        return;
    p->kind = PART_REALS;
    p->u.reals.x = x;
    p->u.reals.n = n;
}

void sink_text(struct ph_sink *k, const char *text, size_t len)
{
    struct part *p;

    if (k->s == NULL) {
        write_bytes(k->w, text, len);
        return;
    }
    if (!close_text(k->s) || (p = push(k->s)) == NULL)
        return;
    p->kind = PART_TEXT;
    p->u.text.p = text;
    p->u.text.off = 0;
    p->u.text.len = len;
}

void sink_csv_rows(struct ph_sink *k, const struct ph_csv_rows *b)
{
    struct ph_csv_cells *cells;
    double *values;
    struct part *p;
    size_t n = b->ncols;

    if (k->s == NULL ||
        (b->rows <= SINK_INLINE_CELLS && n * b->rows <= SINK_INLINE_CELLS)) {
        size_t at = 0;

        csv_rows_write(k->w, b, &at, SIZE_MAX);
        return;
    }
    if (!close_text(k->s))
        return;
    /* The cells, and the values of the repeated ones (the request's own
     * speed, a harmonic's phi: often the builder's locals), in one
     * allocation that the part owns. */
    if (n > SIZE_MAX / (sizeof(*cells) + sizeof(double)) ||
        (cells = malloc(n * (sizeof(*cells) + sizeof(double)) + 1)) == NULL) {
        k->w->status = WRITE_NOMEM;
        return;
    }
    values = (double *)(void *)(cells + n);
    for (size_t c = 0; c < n; c++) {
        cells[c] = b->cells[c];
        if (cells[c].stride == 0 && cells[c].x != NULL) {
            values[c] = cells[c].x[0];
            cells[c].x = &values[c];
        }
    }
    p = push(k->s);
    if (p == NULL) {
        free(cells);
        return;
    }
    p->kind = PART_CSV;
    p->u.csv = *b;
    p->u.csv.cells = cells;
    k->s->held += n * (sizeof(*cells) + sizeof(double));
}

void sink_release(struct ph_sink *k, void *p, size_t bytes)
{
    struct ph_stream *s = k->s;

    if (s == NULL || p == NULL) {
        free(p);
        return;
    }
    if (s->nowned == STREAM_OWNED) {
        /* Not reached (csv.c gives one); failing the build keeps every
         * part from being read, so p can go now. */
        k->w->status = WRITE_NOMEM;
        free(p);
        return;
    }
    s->owned[s->nowned++] = p;
    s->held += bytes;
}

const struct ph_result *stream_own_result(struct ph_stream *s,
                                          struct ph_result *res)
{
    s->res = *res;
    memset(res, 0, sizeof(*res));
    return &s->res;
}

const struct ph_bridge_answer *stream_own_bridge(struct ph_stream *s,
                                                 struct ph_bridge_answer *a)
{
    s->bridge = *a;
    memset(a, 0, sizeof(*a));
    return &s->bridge;
}

const struct ph_sim_result *stream_own_sim(struct ph_stream *s,
                                           struct ph_sim_result *res)
{
    s->sim = *res;
    memset(res, 0, sizeof(*res));
    return &s->sim;
}

/* The bytes of r's arrays: its one block (coefficients.c, result_alloc)
 * and the curves. */
static size_t result_bytes(const struct ph_result *r)
{
    const struct ph_curves *c = &r->curves;
    size_t H = r->nharm, m = r->m, d;
    size_t per = H > 0 && r->harmonics[0].alpha != NULL ? 4 : 3;

    if (r->block == NULL)
        return 0;
    d = 2 * m + per * H * m;
    d += (c->b_over_v ? c->nbv : 0) + (c->phi ? H * c->nbv : 0) +
         (c->coef_bv ? H * m * c->nbv : 0);
    d += (c->speed ? c->nspeed : 0) + (c->alpha ? H * m * c->nspeed : 0) +
         (c->coef_speed ? H * m * c->nspeed : 0);
    return H * sizeof(struct ph_harmonic) + d * sizeof(double) +
           r->warnings.cap * sizeof(struct ph_warning);
}

static size_t sim_bytes(const struct ph_sim_result *r)
{
    size_t d = r->samples + r->m * r->samples + 2 * r->m;

    if (r->time == NULL)
        return 0;
    if (r->static_forces != NULL)
        d += 3 * r->m;
    return d * sizeof(double) + r->warnings.cap * sizeof(struct ph_warning);
}

/* The bytes of a bridge answer's arrays: the histories, the curves and
 * the coefficients' block. */
static size_t bridge_bytes(const struct ph_bridge_answer *a)
{
    const struct ph_bridge_result *r = &a->run;
    size_t d = r->modes, per = 0;

    if (r->time != NULL)
        per += 2;
    for (size_t i = 0; i < 2; i++)
        per += r->resp[i].midspan != NULL;
    d += per * r->samples;
    d += a->speed.points * 3 + a->start.points * 3;
    return d * sizeof(double) + r->warnings.cap * sizeof(struct ph_warning) +
           result_bytes(&a->coef);
}

struct ph_stream *stream_end(struct ph_sink *k)
{
    struct ph_stream *s = k->s;
    char *text;

    if (!close_text(s) || s->text.status != WRITE_OK) {
        stream_free(s);
        return NULL;
    }
    /* The literal text no longer grows: give back its slack, then point
     * its parts into it. */
    if (s->text.buf != NULL && s->text.len + 1 < s->text.cap &&
        (text = realloc(s->text.buf, s->text.len + 1)) != NULL) {
        s->text.buf = text;
        s->text.cap = s->text.len + 1;
    }
    for (size_t i = 0; i < s->nparts; i++)
        if (s->parts[i].kind == PART_TEXT && s->parts[i].u.text.p == NULL)
            s->parts[i].u.text.p = s->text.buf + s->parts[i].u.text.off;
    /* The buffer now, so that a stream handed out cannot lack it. */
    if (!write_init(&s->buf, STREAM_BUFFER + STREAM_SLACK, WRITE_UNBOUNDED)) {
        stream_free(s);
        return NULL;
    }
    s->held += sizeof(*s) + s->text.cap + s->cap * sizeof(struct part) +
               s->buf.cap + result_bytes(&s->res) + sim_bytes(&s->sim) +
               bridge_bytes(&s->bridge);
    return s;
}

void stream_hold(struct ph_stream *s, void (*release)(void *arg), void *arg,
                 size_t bytes)
{
    s->release = release;
    s->release_arg = arg;
    s->held += bytes;
}

/* ---- reading --------------------------------------------------------- */

/*
 * Formats the parts from cur on into the empty buffer until it holds
 * STREAM_BUFFER bytes or the document ends; sets failed when a part
 * cannot be written.  A text part at the start is left to stream_read,
 * which copies it without the buffer.
 */
static void fill(struct ph_stream *s)
{
    struct write *w = &s->buf;

    w->len = 0;
    s->out = 0;
    while (s->cur < s->nparts && w->len < STREAM_BUFFER) {
        const struct part *p = &s->parts[s->cur];
        bool done = false;

        switch (p->kind) {
        case PART_TEXT: {
            size_t n = p->u.text.len - s->at;

            if (n > STREAM_BUFFER - w->len)
                n = STREAM_BUFFER - w->len;
            write_bytes(w, p->u.text.p + s->at, n);
            s->at += n;
            done = s->at == p->u.text.len;
            break;
        }
        case PART_REALS:
            done = write_reals_part(w, p->u.reals.x, p->u.reals.n, &s->at,
                                    STREAM_BUFFER);
            break;
        case PART_CSV:
            done = csv_rows_write(w, &p->u.csv, &s->at, STREAM_BUFFER);
            break;
        }
        if (w->status != WRITE_OK) {
            s->failed = true;
            w->len = 0;
            return;
        }
        if (done) {
            s->cur++;
            s->at = 0;
        }
    }
}

size_t stream_read(struct ph_stream *s, char *buf, size_t max)
{
    size_t got = 0;

    while (got < max && !s->failed) {
        size_t n;

        if (s->out < s->buf.len) {
            n = s->buf.len - s->out;
            if (n > max - got)
                n = max - got;
            memcpy(buf + got, s->buf.buf + s->out, n);
            s->out += n;
            got += n;
            continue;
        }
        if (s->cur == s->nparts)
            break;
        if (s->parts[s->cur].kind == PART_TEXT) {
            /* Text is copied as it is, without the buffer. */
            const struct part *p = &s->parts[s->cur];

            n = p->u.text.len - s->at;
            if (n > max - got)
                n = max - got;
            memcpy(buf + got, p->u.text.p + s->at, n);
            s->at += n;
            got += n;
            if (s->at == p->u.text.len) {
                s->cur++;
                s->at = 0;
            }
            continue;
        }
        fill(s);
    }
    return s->failed ? 0 : got;
}

bool stream_failed(const struct ph_stream *s)
{
    return s->failed;
}

size_t stream_held_bytes(const struct ph_stream *s)
{
    return s->held;
}

void stream_free(struct ph_stream *s)
{
    if (s == NULL)
        return;
    for (size_t i = 0; i < s->nparts; i++)
        if (s->parts[i].kind == PART_CSV)
            free((void *)s->parts[i].u.csv.cells);
    free(s->parts);
    write_free(&s->text);
    write_free(&s->buf);
    coefficients_free(&s->res);
    simulate_free(&s->sim);
    codec_bridge_answer_free(&s->bridge);
    for (size_t i = 0; i < s->nowned; i++)
        free(s->owned[i]);
    if (s->release != NULL)
        s->release(s->release_arg);
    free(s);
}

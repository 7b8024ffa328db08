/*
 * csv: RFC 4180 rows in the JSON layer's buffer (write.h), and the compute
 * and simulate tables (csv.h), each built once through a sink (stream.h)
 * for both its buffered text and its stream.  Writes no JSON; reads the
 * engine's structs only.
 */
#include "json/csv.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json/stream.h"
#include "json/write.h"

struct ph_csv {
    struct write w;
    bool labelled;
    size_t ncols;
};

/* A text field, quoted when RFC 4180 needs it (a comma, a quote, CR, LF),
 * with every quote doubled. */
static void put_field(struct write *w, const char *s)
{
    if (strpbrk(s, ",\"\r\n") == NULL) {
        write_bytes(w, s, strlen(s));
        return;
    }
    write_char(w, '"');
    for (const char *p = s; *p; p++) {
        if (*p == '"')
            write_char(w, '"');
        write_char(w, *p);
    }
    write_char(w, '"');
}

/* "quantity[ hH][ cP] [unit]" */
static void put_name(struct write *w, const struct ph_csv_column *c)
{
    char name[160];

    if (c->harmonic > 0 && c->contact > 0)
        snprintf(name, sizeof(name), "%s h%zu c%zu [%s]", c->quantity,
                 c->harmonic, c->contact, c->unit);
    else if (c->harmonic > 0)
        snprintf(name, sizeof(name), "%s h%zu [%s]", c->quantity, c->harmonic,
                 c->unit);
    else if (c->contact > 0)
        snprintf(name, sizeof(name), "%s c%zu [%s]", c->quantity, c->contact,
                 c->unit);
    else
        snprintf(name, sizeof(name), "%s [%s]", c->quantity, c->unit);
    put_field(w, name);
}

/* The header row: the text column's name when there is one, then the
 * columns'. */
static void put_header(struct write *w, const char *label_column,
                       const struct ph_csv_column *cols, size_t ncols)
{
    if (label_column != NULL)
        put_field(w, label_column);
    for (size_t c = 0; c < ncols; c++) {
        if (c > 0 || label_column != NULL)
            write_char(w, ',');
        put_name(w, &cols[c]);
    }
    WRITE_LIT(w, "\r\n");
}

struct ph_csv *csv_new(const char *label_column,
                       const struct ph_csv_column *cols, size_t ncols,
                       size_t size_hint)
{
    struct ph_csv *t = calloc(1, sizeof(*t));

    if (t == NULL)
        return NULL;
    t->ncols = ncols;
    t->labelled = label_column != NULL;
    write_init(&t->w, 0, WRITE_UNBOUNDED);
    if (size_hint > 0)
        write_room(&t->w, size_hint); /* a failure fails csv_finish */
    put_header(&t->w, label_column, cols, ncols);
    return t;
}

/* Cells from .. to - 1 of row i (0-based), each after its comma. */
static inline void put_cells(struct write *w, const struct ph_csv_cells *cells,
                             size_t from, size_t to, size_t i, bool labelled)
{
    for (size_t c = from; c < to; c++) {
        if (c > 0 || labelled)
            write_char(w, ',');
        if (cells[c].x != NULL)
            write_real(w, cells[c].x[i * cells[c].stride]);
    }
}

bool csv_rows_write(struct write *w, const struct ph_csv_rows *b, size_t *at,
                    size_t until)
{
    /* Tokens a row: 0 the label field (nothing when not labelled), 1 ..
     * ncols the cells, ncols + 1 the CRLF.  Without an end (a buffered
     * table) a row's cells are one loop without a comparison a cell, as
     * they always were; the status is checked once a row (a failed write
     * is a no-op). */
    const struct ph_csv_cells *cells = b->cells;
    const size_t ncols = b->ncols, per = ncols + 2;
    const char *label = b->label != NULL ? b->label : "";
    size_t i = *at / per, c = *at % per;

    for (; i < b->rows && w->status == WRITE_OK; i++, c = 0) {
        if (c == 0) {
            if (w->len >= until)
                goto out;
            if (b->labelled)
                put_field(w, label);
            c = 1;
        }
        if (until == SIZE_MAX) {
            put_cells(w, cells, c - 1, ncols, i, b->labelled);
            c = ncols + 1;
        }
        for (; c <= ncols; c++) {
            if (w->len >= until)
                goto out;
            put_cells(w, cells, c - 1, c, i, b->labelled);
        }
        if (w->len >= until)
            goto out;
        WRITE_LIT(w, "\r\n");
    }
out:
    *at = i * per + c;
    return i == b->rows && w->status == WRITE_OK;
}

void csv_block(struct ph_csv *t, const char *label,
               const struct ph_csv_cells *cells, size_t rows)
{
    struct ph_csv_rows b = {t->labelled, label, cells, t->ncols, rows};
    size_t at = 0;

    csv_rows_write(&t->w, &b, &at, SIZE_MAX);
}

char *csv_finish(struct ph_csv *t, size_t *len)
{
    char *out;

    if (t == NULL)
        return NULL;
    out = write_finish(&t->w, len);
    free(t);
    return out;
}

/* ---- the compute table -------------------------------------------------- */

/* Column indices of the compute table, for H harmonics and m contacts. */
struct layout {
    size_t H, m, ncols;
    size_t phi, alpha, coef; /* first column of each group */
};

static struct layout layout_of(const struct ph_result *res)
{
    struct layout L;

    L.H = res->nharm;
    L.m = res->m;
    L.phi = 2;
    L.alpha = L.phi + L.H;
    L.coef = L.alpha + L.H * L.m;
    L.ncols = L.coef + L.H * L.m;
    return L;
}

/* The b of gamma = f b / v (coefficients.c): the single irregularity's own
 * width, else the sequence's overall extent. */
static double width_of(const struct ph_road *road)
{
    return road->count == 1 ? road->items[0].width : road->extent;
}

/* The rows of a table through k (its text column is "sweep" in the
 * compute table, none in the simulate table). */
static void put_block(struct ph_sink *k, bool labelled, const char *label,
                      const struct ph_csv_cells *cells, size_t ncols,
                      size_t rows)
{
    struct ph_csv_rows b = {labelled, label, cells, ncols, rows};

    sink_csv_rows(k, &b);
}

size_t csv_coefficients_size_hint(const struct ph_result *res)
{
    const struct ph_curves *cv = &res->curves;
    size_t rows = 1 + (res->has_b_over_v ? cv->nbv : 0) +
                  (res->has_speed ? cv->nspeed : 0);

    /* About 20 bytes a cell. */
    return 256 + 20 * layout_of(res).ncols * rows;
}

/* The compute table of req and res through k (csv.h); k's status set when
 * out of memory.  req is read here only; res must outlive what k streams
 * (the stream's own copy). */
static void put_coefficients(struct ph_sink *k, const struct ph_request *req,
                             const struct ph_result *res)
{
    struct layout L = layout_of(res);
    const struct ph_curves *cv = &res->curves;
    struct ph_csv_column *cols = calloc(L.ncols, sizeof(*cols));
    struct ph_csv_cells *cells = calloc(L.ncols, sizeof(*cells));
    double b = width_of(&req->road), bv_point = b / res->speed;
    double *bv_speed = NULL;

    if (res->has_speed) {
        bv_speed = malloc((cv->nspeed ? cv->nspeed : 1) * sizeof(double));
        if (bv_speed != NULL)
            for (size_t i = 0; i < cv->nspeed; i++)
                bv_speed[i] = b / cv->speed[i];
    }
    if (cols == NULL || cells == NULL || (res->has_speed && bv_speed == NULL)) {
        k->w->status = WRITE_NOMEM;
        goto done;
    }
    cols[0] = (struct ph_csv_column){"b_over_v", 0, 0, "s"};
    cols[1] = (struct ph_csv_column){"speed", 0, 0, "m/s"};
    for (size_t h = 0; h < L.H; h++) {
        cols[L.phi + h] = (struct ph_csv_column){"phi", h + 1, 0, "1"};
        for (size_t p = 0; p < L.m; p++) {
            cols[L.alpha + h * L.m + p] =
                (struct ph_csv_column){"alpha", h + 1, p + 1, "N"};
            cols[L.coef + h * L.m + p] =
                (struct ph_csv_column){"coefficient", h + 1, p + 1, "N"};
        }
    }
    put_header(k->w, "sweep", cols, L.ncols);

    /* The request's own point: the harmonics. */
    cells[0] = (struct ph_csv_cells){&bv_point, 0};
    cells[1] = (struct ph_csv_cells){&res->speed, 0};
    for (size_t h = 0; h < L.H; h++) {
        const struct ph_harmonic *hm = &res->harmonics[h];

        cells[L.phi + h] =
            (struct ph_csv_cells){hm->has_phi ? &hm->phi : NULL, 0};
        for (size_t p = 0; p < L.m; p++) {
            cells[L.alpha + h * L.m + p] = (struct ph_csv_cells){
                hm->alpha != NULL ? &hm->alpha[p] : NULL, 0};
            cells[L.coef + h * L.m + p] =
                (struct ph_csv_cells){&hm->coefficients[p], 0};
        }
    }
    put_block(k, true, "point", cells, L.ncols, 1);

    if (res->has_b_over_v) {
        cells[0] = (struct ph_csv_cells){cv->b_over_v, 1};
        cells[1] = (struct ph_csv_cells){&res->speed, 0};
        for (size_t h = 0; h < L.H; h++) {
            /* A damped vehicle has no phi (NULL: empty cells, not NULL
             * plus an offset, which read wild memory from h = 1 on). */
            cells[L.phi + h] = (struct ph_csv_cells){
                cv->phi != NULL ? cv->phi + h * cv->nbv : NULL, 1};
            for (size_t p = 0; p < L.m; p++) {
                size_t hp = h * L.m + p;

                cells[L.alpha + hp] = (struct ph_csv_cells){NULL, 0};
                cells[L.coef + hp] =
                    (struct ph_csv_cells){cv->coef_bv + hp * cv->nbv, 1};
            }
        }
        put_block(k, true, "b_over_v", cells, L.ncols, cv->nbv);
    }
    if (res->has_speed) {
        cells[0] = (struct ph_csv_cells){bv_speed, 1};
        cells[1] = (struct ph_csv_cells){cv->speed, 1};
        for (size_t h = 0; h < L.H; h++) {
            cells[L.phi + h] = (struct ph_csv_cells){NULL, 0};
            for (size_t p = 0; p < L.m; p++) {
                size_t hp = h * L.m + p;

                cells[L.alpha + hp] = (struct ph_csv_cells){
                    cv->alpha != NULL ? cv->alpha + hp * cv->nspeed : NULL, 1};
                cells[L.coef + hp] =
                    (struct ph_csv_cells){cv->coef_speed + hp * cv->nspeed, 1};
            }
        }
        put_block(k, true, "speed", cells, L.ncols, cv->nspeed);
    }
    /* The speed block reads bv_speed as long as it is being written. */
    sink_release(k, bv_speed, (cv->nspeed ? cv->nspeed : 1) * sizeof(double));
    bv_speed = NULL;
done:
    free(bv_speed);
    free(cols);
    free(cells);
}

char *csv_encode_coefficients(const struct ph_request *req,
                              const struct ph_result *res, size_t *len)
{
    struct write w;
    struct ph_sink k = sink_buffer(&w);

    write_init(&w, 0, WRITE_UNBOUNDED);
    write_room(&w, csv_coefficients_size_hint(res)); /* fails write_finish */
    put_coefficients(&k, req, res);
    return write_finish(&w, len);
}

struct ph_stream *csv_stream_coefficients(const struct ph_request *req,
                                          struct ph_result *res)
{
    struct ph_sink k;
    struct ph_stream *s = stream_begin(&k);

    if (s == NULL) {
        coefficients_free(res);
        return NULL;
    }
    put_coefficients(&k, req, stream_own_result(s, res));
    return stream_end(&k);
}

size_t csv_simulate_size_hint(const struct ph_sim_result *res)
{
    return 256 + 20 * (1 + res->m) * res->samples;
}

/* The simulate table of res through k (csv.h). */
static void put_simulate(struct ph_sink *k, const struct ph_sim_result *res)
{
    size_t ncols = 1 + res->m;
    struct ph_csv_column *cols = calloc(ncols, sizeof(*cols));
    struct ph_csv_cells *cells = calloc(ncols, sizeof(*cells));

    if (cols == NULL || cells == NULL) {
        k->w->status = WRITE_NOMEM;
        goto done;
    }
    /* One row a sample: its time, then the load of each contact (the
     * JSON's time and contact_forces[p]), named by what it holds (the
     * JSON's "loads"). */
    cols[0] = (struct ph_csv_column){"time", 0, 0, "s"};
    cells[0] = (struct ph_csv_cells){res->time, 1};
    for (size_t p = 0; p < res->m; p++) {
        cols[1 + p] = (struct ph_csv_column){
            res->total_loads ? "total load" : "dynamic load", 0, p + 1, "N"};
        cells[1 + p] = (struct ph_csv_cells){res->force + p * res->samples, 1};
    }
    put_header(k->w, NULL, cols, ncols);
    put_block(k, false, NULL, cells, ncols, res->samples);
done:
    free(cols);
    free(cells);
}

char *csv_encode_simulate(const struct ph_sim_result *res, size_t *len)
{
    struct write w;
    struct ph_sink k = sink_buffer(&w);

    write_init(&w, 0, WRITE_UNBOUNDED);
    write_room(&w, csv_simulate_size_hint(res)); /* fails write_finish */
    put_simulate(&k, res);
    return write_finish(&w, len);
}

struct ph_stream *csv_stream_simulate(struct ph_sim_result *res)
{
    struct ph_sink k;
    struct ph_stream *s = stream_begin(&k);

    if (s == NULL) {
        simulate_free(res);
        return NULL;
    }
    put_simulate(&k, stream_own_sim(s, res));
    return stream_end(&k);
}

/* ---- the bridge tables -------------------------------------------------- */

size_t csv_bridge_size_hint(const struct ph_bridge_answer *a)
{
    size_t rows = a->want_speed || a->want_start
                      ? 1 + a->speed.points + a->start.points
                      : a->run.samples;

    return 256 + 20 * 5 * rows;
}

/* The curves' table of a through k (csv.h). */
static void put_bridge_curves(struct ph_sink *k,
                              const struct ph_bridge_answer *a)
{
    static const char *const NAME[2] = {"uncoupled", "coupled"};
    struct ph_csv_column cols[4];
    struct ph_csv_cells cells[4];
    double di_point[2];
    size_t nc = 2;
    const struct ph_bridge_result *r = &a->run;

    cols[0] = (struct ph_csv_column){"speed", 0, 0, "m/s"};
    cols[1] = (struct ph_csv_column){"start", 0, 0, "m"};
    for (size_t i = 0; i < 2; i++)
        if (r->has[i]) {
            di_point[i] = r->resp[i].dynamic_increment;
            cols[nc++] = (struct ph_csv_column){NAME[i], 0, 0, "1"};
        }
    put_header(k->w, "sweep", cols, nc);
    /* The request's own point. */
    cells[0] = (struct ph_csv_cells){&r->speed, 0};
    cells[1] = (struct ph_csv_cells){&a->bridge.start, 0};
    nc = 2;
    for (size_t i = 0; i < 2; i++)
        if (r->has[i])
            cells[nc++] = (struct ph_csv_cells){&di_point[i], 0};
    put_block(k, true, "point", cells, nc, 1);
    if (a->want_speed) {
        cells[0] = (struct ph_csv_cells){a->speed.values, 1};
        cells[1] = (struct ph_csv_cells){&a->bridge.start, 0};
        nc = 2;
        for (size_t i = 0; i < 2; i++)
            if (r->has[i])
                cells[nc++] = (struct ph_csv_cells){a->speed.di[i], 1};
        put_block(k, true, "speed", cells, nc, a->speed.points);
    }
    if (a->want_start) {
        cells[0] = (struct ph_csv_cells){&r->speed, 0};
        cells[1] = (struct ph_csv_cells){a->start.values, 1};
        nc = 2;
        for (size_t i = 0; i < 2; i++)
            if (r->has[i])
                cells[nc++] = (struct ph_csv_cells){a->start.di[i], 1};
        put_block(k, true, "start", cells, nc, a->start.points);
    }
}

/* The midspan history's table of a through k (csv.h). */
static void put_bridge_history(struct ph_sink *k,
                               const struct ph_bridge_answer *a)
{
    static const char *const NAME[2] = {"uncoupled", "coupled"};
    const struct ph_bridge_result *r = &a->run;
    struct ph_csv_column cols[4];
    struct ph_csv_cells cells[4];
    size_t nc = 2;

    if (r->time == NULL) {
        k->w->status = WRITE_INVALID; /* the pipeline asks for it */
        return;
    }
    cols[0] = (struct ph_csv_column){"time", 0, 0, "s"};
    cols[1] = (struct ph_csv_column){"quasi_static", 0, 0, "m"};
    cells[0] = (struct ph_csv_cells){r->time, 1};
    cells[1] = (struct ph_csv_cells){r->quasi_static, 1};
    for (size_t i = 0; i < 2; i++)
        if (r->has[i]) {
            cols[nc] = (struct ph_csv_column){NAME[i], 0, 0, "m"};
            cells[nc++] = (struct ph_csv_cells){r->resp[i].midspan, 1};
        }
    put_header(k->w, NULL, cols, nc);
    put_block(k, false, NULL, cells, nc, r->samples);
}

static void put_bridge(struct ph_sink *k, const struct ph_bridge_answer *a)
{
    if (a->want_speed || a->want_start)
        put_bridge_curves(k, a);
    else
        put_bridge_history(k, a);
}

char *csv_encode_bridge(const struct ph_bridge_answer *a, size_t *len)
{
    struct write w;
    struct ph_sink k = sink_buffer(&w);

    write_init(&w, 0, WRITE_UNBOUNDED);
    write_room(&w, csv_bridge_size_hint(a)); /* fails write_finish */
    put_bridge(&k, a);
    return write_finish(&w, len);
}

struct ph_stream *csv_stream_bridge(struct ph_bridge_answer *a)
{
    struct ph_sink k;
    struct ph_stream *s = stream_begin(&k);

    if (s == NULL) {
        codec_bridge_answer_free(a);
        return NULL;
    }
    put_bridge(&k, stream_own_bridge(s, a));
    return stream_end(&k);
}

/* ---- the study table (POST /studies, potholed study) ----------------- */

char *csv_encode_study(const struct ph_study_answer *a, size_t *len)
{
    const struct ph_study_request *r = a->req;
    size_t n = r->count > 0 ? a->at[0].modes : 0, m = a->m;
    size_t nc = 1 + n + 2 * m, c = 0;
    struct ph_csv_column *cols = calloc(nc, sizeof(*cols));
    struct ph_csv_cells *cells = calloc(nc, sizeof(*cells));
    double *row = malloc(nc * sizeof(double));
    struct ph_csv *t = NULL;
    char *text = NULL;

    if (cols != NULL && cells != NULL && row != NULL) {
        cols[c++] = (struct ph_csv_column){"value", 0, 0, "SI"};
        for (size_t j = 0; j < n; j++)
            cols[c++] = (struct ph_csv_column){"frequency", j + 1, 0, "Hz"};
        for (size_t p = 0; p < m; p++)
            cols[c++] = (struct ph_csv_column){"peak_bound", 0, p + 1, "N"};
        for (size_t p = 0; p < m; p++)
            cols[c++] = (struct ph_csv_column){"rms", 0, p + 1, "N"};
        t = csv_new(NULL, cols, nc, 64 + r->count * nc * 25);
    }
    for (size_t k = 0; t != NULL && k < r->count; k++) {
        const struct ph_study_value *x = &a->at[k];

        c = 0;
        row[c++] = r->values[k];
        for (size_t j = 0; j < n; j++)
            row[c++] = x->frequency_hz[j];
        for (size_t p = 0; p < m; p++)
            row[c++] = x->res.peak_bound[p];
        for (size_t p = 0; p < m; p++)
            row[c++] = x->res.rms[p];
        for (size_t i = 0; i < nc; i++)
            cells[i] = (struct ph_csv_cells){&row[i], 0};
        csv_block(t, NULL, cells, 1);
    }
    if (t != NULL)
        text = csv_finish(t, len);
    free(cols);
    free(cells);
    free(row);
    return text;
}

/*
 * csv: RFC 4180 rows in the JSON layer's buffer (write.h), and the compute
 * and simulate tables (csv.h).  Writes no JSON; reads the engine's structs
 * only.
 */
#include "json/csv.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
    if (t->labelled)
        put_field(&t->w, label_column);
    for (size_t c = 0; c < ncols; c++) {
        if (c > 0 || t->labelled)
            write_char(&t->w, ',');
        put_name(&t->w, &cols[c]);
    }
    WRITE_LIT(&t->w, "\r\n");
    return t;
}

void csv_block(struct ph_csv *t, const char *label,
               const struct ph_csv_cells *cells, size_t rows)
{
    struct write *w = &t->w;

    for (size_t i = 0; i < rows && w->status == WRITE_OK; i++) {
        if (t->labelled)
            put_field(w, label != NULL ? label : "");
        for (size_t c = 0; c < t->ncols; c++) {
            if (c > 0 || t->labelled)
                write_char(w, ',');
            if (cells[c].x != NULL)
                write_real(w, cells[c].x[i * cells[c].stride]);
        }
        WRITE_LIT(w, "\r\n");
    }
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

char *csv_encode_coefficients(const struct ph_request *req,
                              const struct ph_result *res, size_t *len)
{
    struct layout L = layout_of(res);
    const struct ph_curves *cv = &res->curves;
    struct ph_csv_column *cols = calloc(L.ncols, sizeof(*cols));
    struct ph_csv_cells *cells = calloc(L.ncols, sizeof(*cells));
    double b = width_of(&req->road), bv_point = b / res->speed;
    double *bv_speed = NULL;
    size_t rows = 1 + (res->has_b_over_v ? cv->nbv : 0) +
                  (res->has_speed ? cv->nspeed : 0);
    struct ph_csv *t = NULL;
    char *out = NULL;

    if (res->has_speed) {
        bv_speed = malloc((cv->nspeed ? cv->nspeed : 1) * sizeof(double));
        if (bv_speed != NULL)
            for (size_t i = 0; i < cv->nspeed; i++)
                bv_speed[i] = b / cv->speed[i];
    }
    if (cols == NULL || cells == NULL || (res->has_speed && bv_speed == NULL))
        goto done;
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
    /* About 20 bytes a cell. */
    t = csv_new("sweep", cols, L.ncols, 256 + 20 * L.ncols * rows);
    if (t == NULL)
        goto done;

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
    csv_block(t, "point", cells, 1);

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
        csv_block(t, "b_over_v", cells, cv->nbv);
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
        csv_block(t, "speed", cells, cv->nspeed);
    }
    out = csv_finish(t, len);
    t = NULL;
done:
    free(csv_finish(t, NULL)); /* only after a failure before the end */
    free(bv_speed);
    free(cols);
    free(cells);
    return out;
}

char *csv_encode_simulate(const struct ph_sim_result *res, size_t *len)
{
    size_t ncols = 1 + res->m;
    struct ph_csv_column *cols = calloc(ncols, sizeof(*cols));
    struct ph_csv_cells *cells = calloc(ncols, sizeof(*cells));
    struct ph_csv *t = NULL;
    char *out = NULL;

    if (cols == NULL || cells == NULL)
        goto done;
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
    t = csv_new(NULL, cols, ncols, 256 + 20 * ncols * res->samples);
    if (t == NULL)
        goto done;
    csv_block(t, NULL, cells, res->samples);
    out = csv_finish(t, len);
done:
    free(cols);
    free(cells);
    return out;
}

/*
 * test_csv: the CSV writer (names, quoting, empty and repeated cells, CRLF,
 * refusal of non-finite numbers) and the compute table, whose every number
 * must equal the JSON document's for the same request: the half car with
 * both curves, a sequence, and a request without curves.
 */
#include <criterion/criterion.h>
#include <jansson.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "pipeline/pipeline.h"
#include "json/csv.h"

/* A parsed table: rows of fields (all owned by the table). */
struct table {
    size_t nrows, ncols;
    char ***cells; /* nrows x ncols */
};

/* Splits text (no quoted fields: the compute table has none) at CRLF and
 * commas, asserting that every line ends in CRLF and that every row has
 * as many fields as the header. */
static struct table split(const char *text)
{
    struct table t = {0, 0, NULL};
    const char *p = text;

    while (*p) {
        const char *eol = strstr(p, "\r\n");
        size_t n = 1;

        cr_assert_not_null(eol, "a line without CRLF: %.80s", p);
        for (const char *c = p; c < eol; c++) {
            cr_assert(*c != '\n' && *c != '\r' && *c != '"');
            n += *c == ',';
        }
        if (t.nrows == 0)
            t.ncols = n;
        cr_assert_eq(n, t.ncols, "row %zu has %zu fields, the header %zu",
                     t.nrows, n, t.ncols);
        t.cells = realloc(t.cells, (t.nrows + 1) * sizeof(*t.cells));
        t.cells[t.nrows] = calloc(n, sizeof(char *));
        for (size_t i = 0; i < n; i++) {
            size_t len = strcspn(p, ",\r");

            t.cells[t.nrows][i] = strndup(p, len);
            p += len + (p[len] == ',');
        }
        p = eol + 2;
        t.nrows++;
    }
    return t;
}

static void table_free(struct table *t)
{
    for (size_t r = 0; r < t->nrows; r++) {
        for (size_t c = 0; c < t->ncols; c++)
            free(t->cells[r][c]);
        free(t->cells[r]);
    }
    free(t->cells);
}

static size_t column(const struct table *t, const char *name)
{
    for (size_t c = 0; c < t->ncols; c++)
        if (strcmp(t->cells[0][c], name) == 0)
            return c;
    cr_assert_fail("no column \"%s\"", name);
    return 0;
}

/* The cell as a double, exactly as strtod reads it. */
static double num(const struct table *t, size_t r, size_t c)
{
    char *end;
    double x = strtod(t->cells[r][c], &end);

    cr_assert(t->cells[r][c][0] != '\0' && *end == '\0',
              "row %zu column %s: \"%s\" is not a number", r, t->cells[0][c],
              t->cells[r][c]);
    return x;
}

static void expect_empty(const struct table *t, size_t r, size_t c)
{
    cr_expect_str_empty(t->cells[r][c], "row %zu column %s: \"%s\"", r,
                        t->cells[0][c], t->cells[r][c]);
}

Test(csv, the_writer_names_quotes_repeats_and_leaves_empty)
{
    static const struct ph_csv_column cols[] = {{"time", 0, 0, "s"},
                                                {"force", 0, 2, "N"},
                                                {"phi", 3, 0, "1"},
                                                {"alpha", 1, 2, "N"}};
    const double t[] = {0.0, 0.5, 1.0}, f = -1.25e-7;
    struct ph_csv_cells cells[] = {{t, 1}, {&f, 0}, {NULL, 0}, {t + 2, 0}};
    struct ph_csv *w = csv_new("label, \"quoted\"", cols, 4, 0);
    size_t len = 0;
    char *text;

    cr_assert_not_null(w);
    csv_block(w, "a,b", cells, 3);
    csv_block(w, "plain", cells, 1);
    text = csv_finish(w, &len);
    cr_assert_not_null(text);
    cr_assert_str_eq(text, "\"label, \"\"quoted\"\"\",time [s],force c2 [N],"
                           "phi h3 [1],alpha h1 c2 [N]\r\n"
                           "\"a,b\",0.0,-1.25e-7,,1.0\r\n"
                           "\"a,b\",0.5,-1.25e-7,,1.0\r\n"
                           "\"a,b\",1.0,-1.25e-7,,1.0\r\n"
                           "plain,0.0,-1.25e-7,,1.0\r\n");
    cr_assert_eq(len, strlen(text));
    free(text);
}

Test(csv, a_non_finite_number_fails_the_table)
{
    static const struct ph_csv_column cols[] = {{"x", 0, 0, "m"}};
    const double bad[] = {1.0, NAN};
    struct ph_csv_cells cells[] = {{bad, 1}};
    struct ph_csv *w = csv_new(NULL, cols, 1, 16);

    csv_block(w, NULL, cells, 2);
    cr_assert_null(csv_finish(w, NULL));
    cr_assert_null(csv_finish(NULL, NULL));
}

/* The JSON document and the CSV table of one example request. */
struct both {
    json_t *json;
    struct table csv;
    char *csv_text;
};

static struct both compute_both_doc(const char *doc, size_t len);

static struct both compute_both(const char *example)
{
    size_t len;
    char *doc = fx_read(example, &len);
    struct both b = compute_both_doc(doc, len);

    free(doc);
    return b;
}

/* The JSON document and the CSV table of the request document doc. */
static struct both compute_both_doc(const char *doc, size_t len)
{
    struct ph_limits lim;
    struct ph_problem pb;
    struct ph_request rq;
    struct ph_modal md;
    struct ph_result res;
    char id[PH_VEHICLE_ID_LEN + 1], *js;
    size_t jl, cl;
    json_error_t err;
    struct both b;

    engine_default_limits(&lim);
    error_problem_init(&pb);
    cr_assert_eq(codec_decode_request(doc, len, &lim, false, &rq, &pb), PH_OK,
                 "%s", pb.detail);
    cr_assert_eq(pipeline_decompose(&rq.vehicle, id, &md, &pb), PH_OK);
    cr_assert_eq(engine_compute(&md, &rq, &lim, &res, &pb), PH_OK);
    js = codec_encode_response(id, &md, NULL, 0, &res, false, NULL, &jl);
    b.csv_text = csv_encode_coefficients(&rq, &res, &cl);
    cr_assert_not_null(js);
    cr_assert_not_null(b.csv_text);
    cr_assert_eq(cl, strlen(b.csv_text));
    b.json = json_loadb(js, jl, 0, &err);
    cr_assert_not_null(b.json, "%s", err.text);
    b.csv = split(b.csv_text);
    free(js);
    coefficients_free(&res);
    modal_free(&md);
    engine_request_free(&rq);
    return b;
}

static void both_free(struct both *b)
{
    json_decref(b->json);
    table_free(&b->csv);
    free(b->csv_text);
}

static double jnum(json_t *j)
{
    cr_assert(json_is_number(j));
    return json_number_value(j);
}

static json_t *path(json_t *j, const char *key, int i, int k, int l)
{
    json_t *v = json_object_get(j, key);

    if (i >= 0)
        v = json_array_get(v, (size_t)i);
    if (k >= 0)
        v = json_array_get(v, (size_t)k);
    if (l >= 0)
        v = json_array_get(v, (size_t)l);
    cr_assert_not_null(v, "no %s[%d][%d][%d]", key, i, k, l);
    return v;
}

Test(csv, the_half_car_table_holds_the_json_numbers, .timeout = 60)
{
    struct both b = compute_both("examples/half-car.json");
    const struct table *t = &b.csv;
    json_t *harm = json_object_get(b.json, "harmonics");
    json_t *curves = json_object_get(b.json, "curves");
    size_t H = json_array_size(harm), m = 2, nbv, nsp;
    double v = jnum(json_object_get(b.json, "speed")), width = 1.0;
    char name[64];
    size_t r;

    nbv = json_array_size(json_object_get(curves, "b_over_v"));
    nsp = json_array_size(json_object_get(curves, "speed"));
    cr_assert_eq(H, 3);
    cr_assert_eq(nbv, 200);
    cr_assert_eq(nsp, 200);
    /* A header, the point, and a row per grid point. */
    cr_assert_eq(t->nrows, 1 + 1 + nbv + nsp);
    cr_assert_eq(t->ncols, 3 + H + 2 * H * m);
    cr_assert_str_eq(t->cells[0][0], "sweep");
    cr_assert_str_eq(t->cells[0][1], "b_over_v [s]");
    cr_assert_str_eq(t->cells[0][2], "speed [m/s]");
    cr_assert_str_eq(t->cells[0][3], "phi h1 [1]");
    cr_assert_str_eq(t->cells[0][3 + H], "alpha h1 c1 [N]");
    cr_assert_str_eq(t->cells[0][3 + H + 1], "alpha h1 c2 [N]");
    cr_assert_str_eq(t->cells[0][t->ncols - 1], "coefficient h3 c2 [N]");

    /* The point: the harmonics. */
    cr_assert_str_eq(t->cells[1][0], "point");
    cr_expect_eq(num(t, 1, 1), width / v);
    cr_expect_eq(num(t, 1, 2), v);
    for (size_t h = 0; h < H; h++) {
        json_t *hm = json_array_get(harm, h);

        snprintf(name, sizeof(name), "phi h%zu [1]", h + 1);
        cr_expect_eq(num(t, 1, column(t, name)),
                     jnum(json_object_get(hm, "phi")));
        for (size_t p = 0; p < m; p++) {
            snprintf(name, sizeof(name), "alpha h%zu c%zu [N]", h + 1, p + 1);
            cr_expect_eq(num(t, 1, column(t, name)),
                         jnum(path(hm, "alpha", (int)p, -1, -1)));
            snprintf(name, sizeof(name), "coefficient h%zu c%zu [N]", h + 1,
                     p + 1);
            cr_expect_eq(num(t, 1, column(t, name)),
                         jnum(path(hm, "coefficients", (int)p, -1, -1)));
        }
    }
    /* The b/v curves, at the request's speed. */
    for (size_t k = 0; k < nbv; k++) {
        r = 2 + k;
        cr_assert_str_eq(t->cells[r][0], "b_over_v");
        cr_expect_eq(num(t, r, 1),
                     jnum(path(curves, "b_over_v", (int)k, -1, -1)));
        cr_expect_eq(num(t, r, 2), v);
        for (size_t h = 0; h < H; h++) {
            snprintf(name, sizeof(name), "phi h%zu [1]", h + 1);
            cr_expect_eq(num(t, r, column(t, name)),
                         jnum(path(curves, "phi", (int)h, (int)k, -1)));
            for (size_t p = 0; p < m; p++) {
                snprintf(name, sizeof(name), "alpha h%zu c%zu [N]", h + 1,
                         p + 1);
                expect_empty(t, r, column(t, name));
                snprintf(name, sizeof(name), "coefficient h%zu c%zu [N]", h + 1,
                         p + 1);
                cr_expect_eq(num(t, r, column(t, name)),
                             jnum(path(curves, "coefficients_vs_b_over_v",
                                       (int)h, (int)p, (int)k)));
            }
        }
    }
    /* The speed curves, b/v = b / v at each speed. */
    for (size_t k = 0; k < nsp; k++) {
        double vk = jnum(path(curves, "speed", (int)k, -1, -1));

        r = 2 + nbv + k;
        cr_assert_str_eq(t->cells[r][0], "speed");
        cr_expect_eq(num(t, r, 2), vk);
        cr_expect_eq(num(t, r, 1), width / vk);
        for (size_t h = 0; h < H; h++) {
            snprintf(name, sizeof(name), "phi h%zu [1]", h + 1);
            expect_empty(t, r, column(t, name));
            for (size_t p = 0; p < m; p++) {
                snprintf(name, sizeof(name), "alpha h%zu c%zu [N]", h + 1,
                         p + 1);
                cr_expect_eq(
                    num(t, r, column(t, name)),
                    jnum(path(curves, "alpha", (int)h, (int)p, (int)k)));
                snprintf(name, sizeof(name), "coefficient h%zu c%zu [N]", h + 1,
                         p + 1);
                cr_expect_eq(num(t, r, column(t, name)),
                             jnum(path(curves, "coefficients_vs_speed", (int)h,
                                       (int)p, (int)k)));
            }
        }
    }
    both_free(&b);
}

Test(csv, a_sequence_has_no_phi_and_no_alpha)
{
    struct both b = compute_both("examples/sequence.json");
    const struct table *t = &b.csv;
    json_t *harm = json_object_get(b.json, "harmonics");
    size_t H = json_array_size(harm);

    /* examples/sequence.json: speed curves at 100 points, no b/v. */
    cr_assert_eq(t->nrows, 1 + 1 + 100);
    cr_assert_str_eq(t->cells[2][0], "speed");
    /* b of a sequence is its extent: 4 + 0.5 m, at 15 m/s. */
    cr_expect_eq(num(t, 1, 1), 4.5 / 15.0);
    for (size_t c = 3; c < 3 + H + H * 2; c++) {
        expect_empty(t, 1, c);
        expect_empty(t, 2, c);
    }
    cr_expect_eq(
        num(t, 1, t->ncols - 1),
        jnum(path(json_array_get(harm, H - 1), "coefficients", 1, -1, -1)));
    both_free(&b);
}

Test(csv, a_request_without_curves_is_one_row)
{
    struct both b = compute_both("examples/quarter-car.json");
    json_t *harm = json_object_get(b.json, "harmonics");
    json_t *h2 = json_array_get(harm, 1);

    cr_assert_eq(b.csv.nrows, 2);
    static const char START[] =
        "sweep,b_over_v [s],speed [m/s],phi h1 [1],phi h2 [1],"
        "alpha h1 c1 [N],alpha h2 c1 [N],coefficient h1 c1 [N],"
        "coefficient h2 c1 [N]\r\npoint,0.06,20.0,";

    cr_assert(strncmp(b.csv_text, START, sizeof(START) - 1) == 0, "%s",
              b.csv_text);
    cr_expect_eq(num(&b.csv, 1, 4), jnum(json_object_get(h2, "phi")));
    cr_expect_eq(num(&b.csv, 1, 6), jnum(path(h2, "alpha", 0, -1, -1)));
    cr_expect_eq(num(&b.csv, 1, 8), jnum(path(h2, "coefficients", 0, -1, -1)));
    both_free(&b);
}

/* A damped vehicle has no phi: along its b/v curves the phi cells are
 * empty (they once read wild memory from the second harmonic on, a
 * crash), and the coefficients are the JSON's. */
Test(csv, a_damped_vehicle_has_no_phi_along_b_over_v)
{
    static const char DOC[] =
        "{\"vehicle\":{\"model\":\"rigid_body\",\"mass\":36000,"
        "\"pitch_inertia\":144000,\"axles\":[{\"position\":1.5,"
        "\"unsprung_mass\":2000,\"suspension_stiffness\":4e6,"
        "\"tire_stiffness\":1.2e7,\"suspension_damping\":1.5e5,"
        "\"tire_damping\":1e4},{\"position\":-1.5,\"unsprung_mass\":2000,"
        "\"suspension_stiffness\":4e6,\"tire_stiffness\":1.2e7,"
        "\"suspension_damping\":0.8e5,\"tire_damping\":3e3}]},"
        "\"irregularity\":{\"shape\":\"cosine\",\"depth\":0.01,"
        "\"width\":1.0},\"speed\":10,\"curves\":{\"b_over_v\":{"
        "\"min\":0.005,\"max\":1,\"points\":50}}}";
    struct both b = compute_both_doc(DOC, sizeof(DOC) - 1);
    const struct table *t = &b.csv;
    json_t *harm = json_object_get(b.json, "harmonics");
    json_t *curves = json_object_get(b.json, "curves");
    size_t H = json_array_size(harm);

    cr_assert_geq(H, 2, "one harmonic would not have shown the fault");
    cr_assert(json_is_null(json_object_get(curves, "phi")));
    cr_assert_eq(t->nrows, 1 + 1 + 50);
    for (size_t r = 2; r < t->nrows; r++) {
        cr_assert_str_eq(t->cells[r][0], "b_over_v");
        for (size_t h = 0; h < H; h++) {
            expect_empty(t, r, 3 + h);
            cr_expect_eq(num(t, r, column(t, "coefficient h2 c2 [N]")),
                         jnum(path(curves, "coefficients_vs_b_over_v", 1, 1,
                                   (int)(r - 2))));
        }
    }
    both_free(&b);
}

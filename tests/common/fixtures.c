/*
 * fixtures: builders of the test vehicles (see fixtures.h).
 */
#include "fixtures.h"

#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "potholed/modal.h"
#include "potholed/vehicle.h"

void fx_quarter_car(struct ph_vehicle *v, double ks)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(vehicle_quarter_car(36000, 4000, ks, 2.4e7, v, &pb), PH_OK);
}

static void rigid(struct ph_vehicle *v, double mass, double inertia,
                  const struct ph_axle *ax, size_t k)
{
    struct ph_problem pb;
    struct ph_vehicle_limits lim = {200, 64};

    error_problem_init(&pb);
    cr_assert_eq(vehicle_rigid_body(mass, inertia, ax, k, &lim, v, &pb), PH_OK,
                 "%s", pb.detail);
}

void fx_half_car(struct ph_vehicle *v)
{
    const struct ph_axle ax[2] = {{1.5, 2000, 4e6, 1.2e7},
                                  {-1.5, 2000, 4e6, 1.2e7}};

    rigid(v, 36000, 144000, ax, 2);
}

void fx_tridem(struct ph_vehicle *v)
{
    const struct ph_axle ax[3] = {{3.0, 700, 6e5, 2e6},
                                  {-1.0, 1100, 1.5e6, 3.5e6},
                                  {-2.3, 900, 1.3e6, 4.5e6}};

    rigid(v, 20000, 8e4, ax, 3);
}

/* Kbar += k u u^T for the spring whose elongation is u . z. */
static void spring(double *Kbar, size_t n, double k, const size_t *idx,
                   const double *u, size_t cnt)
{
    for (size_t r = 0; r < cnt; r++)
        for (size_t c = 0; c < cnt; c++)
            Kbar[idx[r] * n + idx[c]] += k * u[r] * u[c];
}

void fx_matrices8(struct ph_vehicle *v)
{
    /* DOFs: tractor heave, pitch; trailer heave, pitch; axles a1..a4.
     * Axle x from its body's centre of mass (forward +), unsprung mass,
     * suspension and tyre stiffness. */
    static const struct {
        size_t body;
        double x, mu, ks, kt;
    } ax[4] = {{0, 1.8, 600, 4e5, 1.8e6},
               {0, -1.8, 1100, 1.2e6, 3.6e6},
               {1, -4.0, 800, 1.0e6, 3.0e6},
               {1, -5.3, 700, 1.4e6, 4.0e6}};
    /* Global positions: tractor CM at 0, fifth wheel at -1.2 (tractor) =
     * +5.0 (trailer), trailer CM at -6.2. */
    static const double cm[2] = {0.0, -6.2};
    const size_t n = 8, m = 4;
    double xmax = -INFINITY;

    cr_assert_eq(vehicle_alloc(v, n, m, true), PH_OK);
    v->M[0 * n + 0] = 8000;
    v->M[1 * n + 1] = 20000;
    v->M[2 * n + 2] = 25000;
    v->M[3 * n + 3] = 2e5;
    v->gravity[0] = v->gravity[2] = 1;
    for (size_t i = 0; i < m; i++) {
        size_t a = 4 + i, b = 2 * ax[i].body;
        size_t idx[3] = {b, b + 1, a};
        double u[3] = {1.0, ax[i].x, -1.0};
        double X = cm[ax[i].body] + ax[i].x;

        v->M[a * n + a] = ax[i].mu;
        v->gravity[a] = 1;
        spring(v->Kbar, n, ax[i].ks, idx, u, 3);
        v->Sv[i * n + a] = 1.0;
        v->Kint[i * m + i] = ax[i].kt;
        if (X > xmax)
            xmax = X;
    }
    for (size_t i = 0; i < m; i++)
        v->l[i] = xmax - (cm[ax[i].body] + ax[i].x);
    {
        /* Fifth wheel: tractor point at -1.2 against trailer point +5.0. */
        size_t idx[4] = {0, 1, 2, 3};
        double u[4] = {1.0, -1.2, -1.0, -5.0};

        spring(v->Kbar, n, 5e7, idx, u, 4);
    }
}

void fx_vehicle(enum fx_kind kind, struct ph_vehicle *v)
{
    switch (kind) {
    case FX_QUARTER:
        fx_quarter_car(v, 8e6);
        return;
    case FX_HALF:
        fx_half_car(v);
        return;
    case FX_TRIDEM:
        fx_tridem(v);
        return;
    case FX_MATRICES8:
    case FX_NKINDS:
        fx_matrices8(v);
        return;
    }
}

struct ph_irregularity fx_shaped(enum ph_shape shape, double depth,
                                 double width, double offset)
{
    struct ph_irregularity irr = {0};

    irr.shape = shape;
    irr.depth = depth;
    irr.width = width;
    irr.offset = offset;
    return irr;
}

void fx_modal(const struct ph_vehicle *v, struct ph_modal *md)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(vehicle_validate(v, &pb), PH_OK, "%s", pb.detail);
    cr_assert_eq(modal_decompose(v, md, &pb), PH_OK, "%s", pb.detail);
}

char *fx_read(const char *relpath, size_t *len)
{
    char path[4096];
    FILE *f;
    long size;
    char *buf;

    snprintf(path, sizeof(path), "%s/%s", POTHOLED_SRCDIR, relpath);
    f = fopen(path, "rb");
    cr_assert_not_null(f, "cannot open %s", path);
    fseek(f, 0, SEEK_END);
    size = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = malloc((size_t)size + 1);
    cr_assert_not_null(buf);
    cr_assert_eq(fread(buf, 1, (size_t)size, f), (size_t)size);
    buf[size] = '\0';
    fclose(f);
    if (len != NULL)
        *len = (size_t)size;
    return buf;
}

json_t *fx_paper(void)
{
    size_t len;
    char *s = fx_read("tests/data/paper.json", &len);
    json_error_t err;
    json_t *j = json_loadb(s, len, 0, &err);

    free(s);
    cr_assert_not_null(j, "paper.json: %s", err.text);
    return j;
}

double fx_rel(double a, double b)
{
    return fabs(a - b) / fmax(fabs(b), 1e-300);
}

/* ---- damped vehicles ---------------------------------------------------- */

void fx_damped_quarter_car(struct ph_vehicle *v)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(
        vehicle_quarter_car_damped(36000, 4000, 8e6, 2.4e7, 3e5, 2e4, v, &pb),
        PH_OK, "%s", pb.detail);
}

void fx_damped_half_car(struct ph_vehicle *v)
{
    const struct ph_axle ax[2] = {{1.5, 2000, 4e6, 1.2e7},
                                  {-1.5, 2000, 4e6, 1.2e7}};
    /* Front and rear dampers differ, so the damping is not proportional
     * and the two axle-hop modes decay at different rates. */
    const struct ph_axle_damping dm[2] = {{1.5e5, 1e4}, {0.8e5, 3e3}};
    struct ph_vehicle_limits lim = {200, 64};
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(
        vehicle_rigid_body_damped(36000, 144000, ax, dm, 2, &lim, v, &pb),
        PH_OK, "%s", pb.detail);
}

void fx_damped_matrices8(struct ph_vehicle *v)
{
    /* The dampers of fx_matrices8's suspensions (along its springs), tyres
     * and fifth wheel, in no proportion to the springs. */
    static const struct {
        size_t body;
        double x, cs, ct;
    } ax[4] = {{0, 1.8, 8e3, 500},
               {0, -1.8, 2e4, 800},
               {1, -4.0, 1.5e4, 600},
               {1, -5.3, 2e4, 700}};
    const size_t n = 8, m = 4;

    fx_matrices8(v);
    cr_assert_eq(vehicle_alloc_damping(v), PH_OK);
    for (size_t i = 0; i < m; i++) {
        size_t a = 4 + i, b = 2 * ax[i].body;
        size_t idx[3] = {b, b + 1, a};
        double u[3] = {1.0, ax[i].x, -1.0};

        spring(v->Cbar, n, ax[i].cs, idx, u, 3);
        v->Cint[i * m + i] = ax[i].ct;
    }
    {
        size_t idx[4] = {0, 1, 2, 3};
        double u[4] = {1.0, -1.2, -1.0, -5.0};

        spring(v->Cbar, n, 4e4, idx, u, 4);
    }
}

void fx_damped_vehicle(enum fx_kind kind, struct ph_vehicle *v)
{
    switch (kind) {
    case FX_QUARTER:
        fx_damped_quarter_car(v);
        return;
    case FX_HALF:
        fx_damped_half_car(v);
        return;
    case FX_TRIDEM:
    case FX_MATRICES8:
    case FX_NKINDS:
        fx_damped_matrices8(v);
        return;
    }
}

void fx_decompose(const struct ph_vehicle *v, struct ph_modal *md)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    cr_assert_eq(engine_validate_decompose(v, md, &pb), PH_OK, "%s", pb.detail);
}

double *fx_supported(const struct ph_vehicle *v, bool damping)
{
    size_t n = v->n, m = v->m;
    const double *bar = damping ? v->Cbar : v->Kbar;
    const double *in = damping ? v->Cint : v->Kint;
    double *X = malloc(n * n * sizeof(double));

    cr_assert_not_null(X);
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < n; j++) {
            double s = bar[i * n + j];

            for (size_t p = 0; p < m; p++)
                for (size_t q = 0; q < m; q++)
                    s += v->Sv[p * n + i] * in[p * m + q] * v->Sv[q * n + j];
            X[i * n + j] = s;
        }
    return X;
}

void fx_road(struct ph_road *road, enum ph_shape shape, double depth,
             double width)
{
    struct ph_problem pb;

    memset(road, 0, sizeof(*road));
    road->count = 1;
    road->items = calloc(1, sizeof(*road->items));
    cr_assert_not_null(road->items);
    road->items[0] = fx_shaped(shape, depth, width, 0.0);
    error_problem_init(&pb);
    cr_assert_eq(irregularity_validate(road, &pb), PH_OK);
}

char *fx_run(const char *cmd, int *status)
{
    char line[2048];
    size_t cap = 1 << 16, len = 0, n;
    char *out = malloc(cap);
    FILE *p;
    int st;

    cr_assert_not_null(out);
    snprintf(line, sizeof(line), "cd '%s' && %s", POTHOLED_SRCDIR, cmd);
    p = popen(line, "r");
    cr_assert_not_null(p);
    while ((n = fread(out + len, 1, cap - len - 1, p)) > 0) {
        len += n;
        if (len + 1 == cap) {
            out = realloc(out, cap *= 2);
            cr_assert_not_null(out);
        }
    }
    out[len] = '\0';
    st = pclose(p);
    *status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return out;
}

json_t *fx_parse(const char *s)
{
    json_error_t e;
    json_t *j = json_loads(s, JSON_REJECT_DUPLICATES, &e);

    cr_assert_not_null(j, "not JSON: line %d: %s\n%.300s", e.line, e.text, s);
    return j;
}

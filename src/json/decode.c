/*
 * decode: the request documents of potholed (docs/api.md, openapi.yaml) into
 * the engine's structs: compute, simulate and the vehicle document
 * (codec.h).
 *
 * Decoding walks the tree of src/json/read.c once, refusing anything the
 * contract does not name; each problem goes into the struct ph_problem
 * with the JSON Pointer (RFC 6901) of the member at fault, and decoding
 * goes on where it can so a client sees several mistakes at once.
 */
#include "json/codec.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "potholed/damping.h"
#include "json/pointer.h"
#include "json/read.h"
#include "json/utf8.h"
#include "json/write.h"

#define PTR_LEN PH_PROBLEM_POINTER_LEN

struct dec {
    const struct ph_limits *lim;
    struct ph_problem *pb;
    bool road_is_array; /* "irregularity" was a JSON array */
};

static bool failed(const struct dec *d)
{
    return d->pb->code != PH_OK;
}

/* base + "/" into out, cut to fit; returns the length (no snprintf: the
 * decoder builds a pointer for many members it checks, mostly in vain). */
static size_t ptr_base(char *out, const char *base)
{
    size_t o = strnlen(base, PTR_LEN - 2);

    memmove(out, base, o);
    out[o++] = '/';
    out[o] = '\0';
    return o;
}

/* base + "/" + key, with key escaped per RFC 6901 and cut to fit, never
 * inside a UTF-8 sequence (the reader validated the key). */
static void ptr_key(char *out, const char *base, const char *key)
{
    size_t o = ptr_base(out, base);

    for (const char *k = key; *k;) {
        size_t len = utf8_len((unsigned char)*k);

        if (*k == '~' || *k == '/') {
            if (o + 2 >= PTR_LEN)
                break;
            out[o++] = '~';
            out[o++] = *k == '~' ? '0' : '1';
            k++;
            continue;
        }
        if (o + len >= PTR_LEN)
            break;
        for (size_t i = 0; i < len && *k; i++)
            out[o++] = *k++;
    }
    out[o] = '\0';
}

/* base + "/" + i, cut to fit. */
static void ptr_index(char *out, const char *base, size_t i)
{
    char d[20];
    size_t o = ptr_base(out, base), n = write_utoa(d, i);

    for (size_t k = 0; k < n && o + 1 < PTR_LEN; k++)
        out[o++] = d[k];
    out[o] = '\0';
}

static void fail(struct dec *d, ph_status code, const char *ptr,
                 const char *msg)
{
    error_fail(d->pb, code, ptr, "%s", msg);
}

/* Every member of obj must be one of allowed (NULL-terminated). */
static void only_members(struct dec *d, const struct jv *obj, const char *base,
                         const char *const *allowed)
{
    char ptr[PTR_LEN];

    for (size_t i = 0; i < jv_size(obj); i++) {
        const char *key = obj->u.members[i].key;
        bool known = false;

        for (const char *const *a = allowed; *a && !known; a++)
            known = key[0] == (*a)[0] && strcmp(key, *a) == 0;
        if (!known) {
            ptr_key(ptr, base, key);
            fail(d, PH_E_INVALID, ptr,
                 "unknown member (misspelt? see the request reference)");
        }
    }
}

static const struct jv *member(struct dec *d, const struct jv *obj,
                               const char *base, const char *key, bool required)
{
    const struct jv *v = jv_get(obj, key);
    char ptr[PTR_LEN];

    if (v == NULL && required) {
        ptr_key(ptr, base, key);
        fail(d, PH_E_INVALID, ptr, "is required");
    }
    return v;
}

/* A finite number (integer or real) into *out. */
static bool number_of(struct dec *d, const struct jv *v, const char *ptr,
                      double *out)
{
    double x;

    if (!jv_is_number(v)) {
        fail(d, PH_E_INVALID, ptr, "must be a number");
        return false;
    }
    x = jv_number(v);
    if (!isfinite(x)) {
        fail(d, PH_E_INVALID, ptr, "must be finite");
        return false;
    }
    *out = x;
    return true;
}

static bool number_member(struct dec *d, const struct jv *obj, const char *base,
                          const char *key, bool required, double *out)
{
    const struct jv *v = member(d, obj, base, key, required);
    char ptr[PTR_LEN];

    if (v == NULL)
        return false;
    if (jv_is_number(v) && isfinite(jv_number(v))) {
        *out = jv_number(v); /* no pointer needed: nothing to say */
        return true;
    }
    ptr_key(ptr, base, key);
    return number_of(d, v, ptr, out);
}

/*
 * The size *n of the array a at ptr, checked: an array (else "must be an
 * array of KIND"), of want ITEMS when want is not 0, not empty, and at
 * most max.  False with the problem recorded otherwise.
 */
static bool sized_array(struct dec *d, const struct jv *a, const char *ptr,
                        const char *kind, const char *items, size_t want,
                        size_t max, size_t *n)
{
    if (!jv_is_array(a)) {
        error_fail(d->pb, PH_E_INVALID, ptr, "must be an array of %s", kind);
        return false;
    }
    *n = jv_size(a);
    if (want != 0 && *n != want) {
        error_fail(d->pb, PH_E_DIMENSION, ptr, "must have %zu %s, has %zu",
                   want, items, *n);
        return false;
    }
    if (*n == 0) {
        fail(d, PH_E_INVALID, ptr, "must not be empty");
        return false;
    }
    if (*n > max) {
        error_fail(d->pb, PH_E_LIMIT, ptr, "has %zu %s; the limit is %zu", *n,
                   items, max);
        return false;
    }
    return true;
}

/* A JSON array of numbers of length want (0: any, >= 1) into new *out. */
static bool vector_of(struct dec *d, const struct jv *a, const char *ptr,
                      size_t want, size_t max, double **out, size_t *len)
{
    char p[PTR_LEN];
    size_t n;
    double *x;
    bool ok = true;

    if (!sized_array(d, a, ptr, "numbers", "entries", want, max, &n))
        return false;
    x = malloc(n * sizeof(double));
    if (x == NULL) {
        fail(d, PH_E_NOMEM, NULL, "out of memory");
        return false;
    }
    for (size_t i = 0; i < n; i++) {
        const struct jv *v = jv_at(a, i);

        /* The pointer is built only for an entry at fault: a 50-DOF
         * matrix has thousands of good ones. */
        if (jv_is_number(v) && isfinite(jv_number(v))) {
            x[i] = jv_number(v);
            continue;
        }
        ptr_index(p, ptr, i);
        ok &= number_of(d, v, p, &x[i]);
    }
    if (!ok) {
        free(x);
        return false;
    }
    *out = x;
    if (len != NULL)
        *len = n;
    return true;
}

/*
 * A matrix given as an array of rows.  rows and cols: the required size, or 0
 * to take it from the document (then it must be at most max_rows/max_cols).
 * Writes a new row-major *out and the sizes.
 */
static bool matrix_of(struct dec *d, const struct jv *a, const char *ptr,
                      size_t rows, size_t cols, size_t max_rows,
                      size_t max_cols, double **out, size_t *rows_out,
                      size_t *cols_out)
{
    char p[PTR_LEN];
    size_t r, c = cols;
    double *x;

    if (!sized_array(d, a, ptr, "rows", "rows", rows, max_rows, &r))
        return false;
    if (c == 0) {
        const struct jv *row0 = jv_at(a, 0);

        c = jv_is_array(row0) ? jv_size(row0) : 0;
        if (c > max_cols) {
            error_fail(d->pb, PH_E_LIMIT, ptr,
                       "has %zu columns; the limit is %zu", c, max_cols);
            return false;
        }
        if (c == 0)
            c = 1; /* let the row check below report the first row */
    }
    x = malloc(r * c * sizeof(double));
    if (x == NULL) {
        fail(d, PH_E_NOMEM, NULL, "out of memory");
        return false;
    }
    for (size_t i = 0; i < r; i++) {
        double *row = NULL;

        ptr_index(p, ptr, i);
        if (!vector_of(d, jv_at(a, i), p, c, c, &row, NULL)) {
            free(x);
            return false;
        }
        memcpy(x + i * c, row, c * sizeof(double));
        free(row);
    }
    *out = x;
    *rows_out = r;
    *cols_out = c;
    return true;
}

static const char *const QUARTER_CAR[] = {"model",
                                          "sprung_mass",
                                          "unsprung_mass",
                                          "suspension_stiffness",
                                          "tire_stiffness",
                                          "suspension_damping",
                                          "tire_damping",
                                          "damping_method",
                                          NULL};
static const char *const RIGID_BODY[] = {
    "model", "mass", "pitch_inertia", "axles", "damping_method", NULL};
static const char *const AXLE[] = {"position",
                                   "unsprung_mass",
                                   "suspension_stiffness",
                                   "tire_stiffness",
                                   "suspension_damping",
                                   "tire_damping",
                                   NULL};
static const char *const ARTICULATED[] = {
    "model", "tractor", "trailer", "kingpin", "axles", "damping_method", NULL};
static const char *const BODY[] = {"mass", "pitch_inertia", NULL};
static const char *const KINGPIN[] = {"tractor_position", "trailer_position",
                                      NULL};
static const char *const ARTICULATED_AXLE[] = {
    "body",           "position",
    "unsprung_mass",  "suspension_stiffness",
    "tire_stiffness", "suspension_damping",
    "tire_damping",   NULL};
static const char *const MATRICES[] = {"model",
                                       "mass",
                                       "free_stiffness",
                                       "sensor",
                                       "contact_stiffness",
                                       "contact_positions",
                                       "gravity_dofs",
                                       "free_damping",
                                       "contact_damping",
                                       "damping_method",
                                       NULL};

/* An optional number member into *out (left as it is when absent). */
static void optional_number(struct dec *d, const struct jv *obj,
                            const char *base, const char *key, double *out)
{
    if (jv_get(obj, key) != NULL)
        number_member(d, obj, base, key, false, out);
}

/* "damping_method": "exact" (the default) or "modal". */
static enum ph_damping_method damping_method(struct dec *d, const struct jv *o)
{
    const struct jv *j = jv_get(o, "damping_method");
    const char *s = jv_is_string(j) ? jv_string(j) : NULL;

    if (j == NULL || (s != NULL && strcmp(s, "exact") == 0))
        return PH_DAMPING_EXACT;
    if (s != NULL && strcmp(s, "modal") == 0)
        return PH_DAMPING_MODAL;
    fail(d, PH_E_INVALID, "/vehicle/damping_method",
         "must be \"exact\" or \"modal\"");
    return PH_DAMPING_EXACT;
}

/* A built vehicle takes its method, and zero damping makes it undamped. */
static ph_status finish_damping(ph_status st, enum ph_damping_method method,
                                struct ph_vehicle *v)
{
    if (st == PH_OK) {
        vehicle_drop_zero_damping(v);
        v->method = method;
    }
    return st;
}

static ph_status decode_quarter_car(struct dec *d, const struct jv *o,
                                    struct ph_vehicle *out)
{
    const char *b = "/vehicle";
    double ms = 0, mu = 0, ks = 0, kt = 0, cs = 0, ct = 0;
    enum ph_damping_method method;

    only_members(d, o, b, QUARTER_CAR);
    number_member(d, o, b, "sprung_mass", true, &ms);
    number_member(d, o, b, "unsprung_mass", true, &mu);
    number_member(d, o, b, "suspension_stiffness", true, &ks);
    number_member(d, o, b, "tire_stiffness", true, &kt);
    optional_number(d, o, b, "suspension_damping", &cs);
    optional_number(d, o, b, "tire_damping", &ct);
    method = damping_method(d, o);
    if (failed(d))
        return d->pb->code;
    return finish_damping(
        vehicle_quarter_car_damped(ms, mu, ks, kt, cs, ct, out, d->pb), method,
        out);
}

static ph_status decode_rigid_body(struct dec *d, const struct jv *o,
                                   struct ph_vehicle *out)
{
    const char *b = "/vehicle";
    double mass = 0, inertia = 0;
    const struct jv *axles;
    struct ph_axle *ax;
    struct ph_axle_damping *dm;
    size_t k;
    struct ph_vehicle_limits vl = {d->lim->max_dofs, d->lim->max_contacts};
    ph_status st;
    enum ph_damping_method method;

    only_members(d, o, b, RIGID_BODY);
    method = damping_method(d, o);
    number_member(d, o, b, "mass", true, &mass);
    number_member(d, o, b, "pitch_inertia", true, &inertia);
    axles = member(d, o, b, "axles", true);
    if (axles == NULL)
        return d->pb->code;
    if (!jv_is_array(axles)) {
        fail(d, PH_E_INVALID, "/vehicle/axles", "must be an array of axles");
        return d->pb->code;
    }
    k = jv_size(axles);
    if (k > d->lim->max_contacts || k + 2 > d->lim->max_dofs) {
        /* vehicle_rigid_body says why; decode nothing first. */
        return vehicle_rigid_body(mass, inertia, NULL, k, &vl, out, d->pb);
    }
    ax = calloc(k ? k : 1, sizeof(*ax));
    dm = calloc(k ? k : 1, sizeof(*dm));
    if (ax == NULL || dm == NULL) {
        free(ax);
        free(dm);
        return error_fail(d->pb, PH_E_NOMEM, NULL, "out of memory");
    }
    for (size_t i = 0; i < k; i++) {
        const struct jv *a = jv_at(axles, i);
        char ab[PTR_LEN];

        ptr_index(ab, "/vehicle/axles", i);
        if (!jv_is_object(a)) {
            fail(d, PH_E_INVALID, ab, "must be an object");
            continue;
        }
        only_members(d, a, ab, AXLE);
        number_member(d, a, ab, "position", true, &ax[i].position);
        number_member(d, a, ab, "unsprung_mass", true, &ax[i].unsprung_mass);
        number_member(d, a, ab, "suspension_stiffness", true,
                      &ax[i].suspension_stiffness);
        number_member(d, a, ab, "tire_stiffness", true, &ax[i].tire_stiffness);
        optional_number(d, a, ab, "suspension_damping", &dm[i].suspension);
        optional_number(d, a, ab, "tire_damping", &dm[i].tire);
    }
    if (failed(d)) {
        free(ax);
        free(dm);
        return d->pb->code;
    }
    st = vehicle_rigid_body_damped(mass, inertia, ax, dm, k, &vl, out, d->pb);
    free(ax);
    free(dm);
    return finish_damping(st, method, out);
}

/* The object member key of o at /vehicle/key, with two number members,
 * both required, into *a and *b. */
static void number_pair(struct dec *d, const struct jv *o, const char *key,
                        const char *const *members, double *a, double *b)
{
    const struct jv *p = member(d, o, "/vehicle", key, true);
    char base[PTR_LEN];

    if (p == NULL)
        return;
    ptr_key(base, "/vehicle", key);
    if (!jv_is_object(p)) {
        fail(d, PH_E_INVALID, base, "must be an object");
        return;
    }
    only_members(d, p, base, members);
    number_member(d, p, base, members[0], true, a);
    number_member(d, p, base, members[1], true, b);
}

static ph_status decode_articulated(struct dec *d, const struct jv *o,
                                    struct ph_vehicle *out)
{
    const char *b = "/vehicle";
    struct ph_articulated body = {0};
    const struct jv *axles;
    struct ph_axle *ax;
    struct ph_axle_damping *dm;
    enum ph_body *on;
    size_t k;
    struct ph_vehicle_limits vl = {d->lim->max_dofs, d->lim->max_contacts};
    ph_status st;
    enum ph_damping_method method;

    memset(out, 0, sizeof(*out));
    only_members(d, o, b, ARTICULATED);
    method = damping_method(d, o);
    number_pair(d, o, "tractor", BODY, &body.tractor_mass,
                &body.tractor_pitch_inertia);
    number_pair(d, o, "trailer", BODY, &body.trailer_mass,
                &body.trailer_pitch_inertia);
    number_pair(d, o, "kingpin", KINGPIN, &body.kingpin_tractor_position,
                &body.kingpin_trailer_position);
    axles = member(d, o, b, "axles", true);
    if (axles == NULL)
        return d->pb->code;
    if (!jv_is_array(axles)) {
        fail(d, PH_E_INVALID, "/vehicle/axles", "must be an array of axles");
        return d->pb->code;
    }
    k = jv_size(axles);
    if (k > d->lim->max_contacts || k + 3 > d->lim->max_dofs) {
        /* vehicle_articulated says why; decode nothing first. */
        return vehicle_articulated(&body, NULL, NULL, NULL, k, &vl, out, d->pb);
    }
    ax = calloc(k ? k : 1, sizeof(*ax));
    dm = calloc(k ? k : 1, sizeof(*dm));
    on = calloc(k ? k : 1, sizeof(*on));
    if (ax == NULL || dm == NULL || on == NULL) {
        free(ax);
        free(dm);
        free(on);
        return error_fail(d->pb, PH_E_NOMEM, NULL, "out of memory");
    }
    for (size_t i = 0; i < k; i++) {
        const struct jv *a = jv_at(axles, i), *jb;
        char ab[PTR_LEN], p[PTR_LEN];

        ptr_index(ab, "/vehicle/axles", i);
        if (!jv_is_object(a)) {
            fail(d, PH_E_INVALID, ab, "must be an object");
            continue;
        }
        only_members(d, a, ab, ARTICULATED_AXLE);
        if ((jb = member(d, a, ab, "body", true)) != NULL) {
            const char *s = jv_is_string(jb) ? jv_string(jb) : "";

            if (strcmp(s, "tractor") == 0) {
                on[i] = PH_BODY_TRACTOR;
            } else if (strcmp(s, "trailer") == 0) {
                on[i] = PH_BODY_TRAILER;
            } else {
                ptr_key(p, ab, "body");
                fail(d, PH_E_INVALID, p, "must be \"tractor\" or \"trailer\"");
            }
        }
        number_member(d, a, ab, "position", true, &ax[i].position);
        number_member(d, a, ab, "unsprung_mass", true, &ax[i].unsprung_mass);
        number_member(d, a, ab, "suspension_stiffness", true,
                      &ax[i].suspension_stiffness);
        number_member(d, a, ab, "tire_stiffness", true, &ax[i].tire_stiffness);
        optional_number(d, a, ab, "suspension_damping", &dm[i].suspension);
        optional_number(d, a, ab, "tire_damping", &dm[i].tire);
    }
    st = failed(d) ? d->pb->code
                   : vehicle_articulated(&body, ax, on, dm, k, &vl, out, d->pb);
    free(ax);
    free(dm);
    free(on);
    return finish_damping(st, method, out);
}

static ph_status decode_matrices(struct dec *d, const struct jv *o,
                                 struct ph_vehicle *out)
{
    const char *b = "/vehicle";
    const struct ph_limits *lim = d->lim;
    const struct jv *jm, *jk, *js, *jc, *jl, *jg, *jcb, *jci;
    double *M = NULL, *Kbar = NULL, *Sv = NULL, *Kint = NULL, *l = NULL;
    double *Cbar = NULL, *Cint = NULL;
    size_t n = 0, nc = 0, m = 0, c = 0, r = 0;
    struct ph_vehicle v;
    enum ph_damping_method method;

    memset(out, 0, sizeof(*out));
    only_members(d, o, b, MATRICES);
    method = damping_method(d, o);
    jcb = jv_get(o, "free_damping");
    jci = jv_get(o, "contact_damping");
    jm = member(d, o, b, "mass", true);
    jk = member(d, o, b, "free_stiffness", true);
    js = member(d, o, b, "sensor", true);
    jc = member(d, o, b, "contact_stiffness", true);
    jl = member(d, o, b, "contact_positions", true);
    jg = member(d, o, b, "gravity_dofs", false);
    if (failed(d))
        return d->pb->code;

    if (!matrix_of(d, jm, "/vehicle/mass", 0, 0, lim->max_dofs, lim->max_dofs,
                   &M, &n, &nc))
        goto fail;
    if (nc != n) {
        error_fail(d->pb, PH_E_DIMENSION, "/vehicle/mass",
                   "must be square: %zu rows of %zu", n, nc);
        goto fail;
    }
    if (!matrix_of(d, jk, "/vehicle/free_stiffness", n, n, n, n, &Kbar, &r,
                   &c) ||
        !matrix_of(d, js, "/vehicle/sensor", 0, n, lim->max_contacts, n, &Sv,
                   &m, &c) ||
        !matrix_of(d, jc, "/vehicle/contact_stiffness", m, m, m, m, &Kint, &r,
                   &c) ||
        !vector_of(d, jl, "/vehicle/contact_positions", m, m, &l, NULL))
        goto fail;
    if ((jcb != NULL && !matrix_of(d, jcb, "/vehicle/free_damping", n, n, n, n,
                                   &Cbar, &r, &c)) ||
        (jci != NULL && !matrix_of(d, jci, "/vehicle/contact_damping", m, m, m,
                                   m, &Cint, &r, &c)))
        goto fail;
    {
        /* The range of every entry, named to the entry. */
        const struct {
            const char *name;
            const double *a;
            size_t rows, cols;
        } mats[] = {{"mass", M, n, n},
                    {"free_stiffness", Kbar, n, n},
                    {"sensor", Sv, m, n},
                    {"contact_stiffness", Kint, m, m},
                    {"free_damping", Cbar, n, n},
                    {"contact_damping", Cint, m, m}};

        for (size_t k = 0; k < 6; k++)
            for (size_t i = 0;
                 mats[k].a != NULL && i < mats[k].rows * mats[k].cols; i++)
                if (!(fabs(mats[k].a[i]) <= PH_MAX_PARAMETER)) {
                    char p[PTR_LEN];

                    snprintf(p, sizeof(p), "/vehicle/%s/%zu/%zu", mats[k].name,
                             i / mats[k].cols, i % mats[k].cols);
                    error_fail(d->pb, PH_E_INVALID, p,
                               "must be of magnitude <= %g", PH_MAX_PARAMETER);
                    goto fail;
                }
    }
    if (vehicle_alloc(&v, n, m, jg != NULL) != PH_OK) {
        fail(d, PH_E_NOMEM, NULL, "out of memory");
        goto fail;
    }
    memcpy(v.M, M, n * n * sizeof(double));
    memcpy(v.Kbar, Kbar, n * n * sizeof(double));
    memcpy(v.Sv, Sv, m * n * sizeof(double));
    memcpy(v.Kint, Kint, m * m * sizeof(double));
    memcpy(v.l, l, m * sizeof(double));
    if (Cbar != NULL || Cint != NULL) {
        if (vehicle_alloc_damping(&v) != PH_OK) {
            vehicle_free(&v);
            fail(d, PH_E_NOMEM, NULL, "out of memory");
            goto fail;
        }
        if (Cbar != NULL)
            memcpy(v.Cbar, Cbar, n * n * sizeof(double));
        if (Cint != NULL)
            memcpy(v.Cint, Cint, m * m * sizeof(double));
    }
    if (jg != NULL) {
        if (!jv_is_array(jg)) {
            fail(d, PH_E_INVALID, "/vehicle/gravity_dofs",
                 "must be an array of flags, 0 or 1");
        } else if (jv_size(jg) != n) {
            error_fail(d->pb, PH_E_DIMENSION, "/vehicle/gravity_dofs",
                       "must have %zu flags, 0 or 1, has %zu", n, jv_size(jg));
        } else {
            for (size_t i = 0; i < n; i++) {
                const struct jv *f = jv_at(jg, i);
                char p[PTR_LEN];

                ptr_index(p, "/vehicle/gravity_dofs", i);
                if (!jv_is_integer(f) ||
                    (jv_integer(f) != 0 && jv_integer(f) != 1))
                    fail(d, PH_E_INVALID, p, "must be 0 or 1");
                else
                    v.gravity[i] = (unsigned char)jv_integer(f);
            }
        }
        if (failed(d)) {
            vehicle_free(&v);
            goto fail;
        }
    }
    free(M);
    free(Kbar);
    free(Sv);
    free(Kint);
    free(l);
    free(Cbar);
    free(Cint);
    *out = v;
    return finish_damping(PH_OK, method, out);
fail:
    free(M);
    free(Kbar);
    free(Sv);
    free(Kint);
    free(l);
    free(Cbar);
    free(Cint);
    return d->pb->code;
}

static ph_status decode_vehicle(struct dec *d, const struct jv *o,
                                struct ph_vehicle *out)
{
    const struct jv *model;
    const char *name;

    memset(out, 0, sizeof(*out));
    if (!jv_is_object(o)) {
        fail(d, PH_E_INVALID, "/vehicle", "must be an object");
        return d->pb->code;
    }
    model = member(d, o, "/vehicle", "model", true);
    if (model == NULL)
        return d->pb->code;
    if (!jv_is_string(model)) {
        fail(d, PH_E_INVALID, "/vehicle/model",
             "must be \"quarter_car\", \"rigid_body\", \"articulated\" or "
             "\"matrices\"");
        return d->pb->code;
    }
    name = jv_string(model);
    if (strcmp(name, "quarter_car") == 0)
        return decode_quarter_car(d, o, out);
    if (strcmp(name, "rigid_body") == 0)
        return decode_rigid_body(d, o, out);
    if (strcmp(name, "articulated") == 0)
        return decode_articulated(d, o, out);
    if (strcmp(name, "matrices") == 0)
        return decode_matrices(d, o, out);
    fail(d, PH_E_INVALID, "/vehicle/model",
         "must be \"quarter_car\", \"rigid_body\", \"articulated\" or "
         "\"matrices\"");
    return d->pb->code;
}

static const char *const SHAPED[] = {"shape", "depth", "width", "offset", NULL};
static const char *const PROFILE[] = {"shape", "x", "elevation", "offset",
                                      NULL};

static void decode_irregularity(struct dec *d, const struct jv *o,
                                const char *base, struct ph_irregularity *irr)
{
    const struct jv *shape;
    const char *s;
    char ptr[PTR_LEN];

    memset(irr, 0, sizeof(*irr));
    if (!jv_is_object(o)) {
        fail(d, PH_E_INVALID, base, "must be an object");
        return;
    }
    shape = member(d, o, base, "shape", true);
    if (shape == NULL)
        return;
    ptr_key(ptr, base, "shape");
    s = jv_is_string(shape) ? jv_string(shape) : "";
    if (strcmp(s, "cosine") == 0 || strcmp(s, "half_sine") == 0) {
        irr->shape = s[0] == 'c' ? PH_SHAPE_COSINE : PH_SHAPE_HALF_SINE;
        only_members(d, o, base, SHAPED);
        number_member(d, o, base, "depth", true, &irr->depth);
        number_member(d, o, base, "width", true, &irr->width);
    } else if (strcmp(s, "profile") == 0) {
        const struct jv *jx, *jr;
        size_t nx = 0;

        irr->shape = PH_SHAPE_PROFILE;
        only_members(d, o, base, PROFILE);
        jx = member(d, o, base, "x", true);
        jr = member(d, o, base, "elevation", true);
        if (jx == NULL || jr == NULL)
            return;
        ptr_key(ptr, base, "x");
        if (!vector_of(d, jx, ptr, 0, d->lim->max_profile_points, &irr->x, &nx))
            return;
        ptr_key(ptr, base, "elevation");
        if (!vector_of(d, jr, ptr, nx, nx, &irr->r, NULL))
            return;
        irr->npoints = nx;
    } else {
        fail(d, PH_E_INVALID, ptr,
             "must be \"cosine\", \"half_sine\" or \"profile\"");
        return;
    }
    if (jv_get(o, "offset") != NULL)
        number_member(d, o, base, "offset", false, &irr->offset);
}

static void decode_road(struct dec *d, const struct jv *j,
                        struct ph_request *req)
{
    struct ph_road *road = &req->road;
    size_t count = 1;
    bool as_array = jv_is_array(j);

    d->road_is_array = as_array;
    if (as_array) {
        count = jv_size(j);
        if (count == 0) {
            fail(d, PH_E_INVALID, "/irregularity",
                 "must name at least one irregularity");
            return;
        }
        if (count > d->lim->max_irregularities) {
            error_fail(d->pb, PH_E_LIMIT, "/irregularity",
                       "has %zu irregularities; the limit is %zu", count,
                       d->lim->max_irregularities);
            return;
        }
    }
    road->items = calloc(count, sizeof(*road->items));
    if (road->items == NULL) {
        fail(d, PH_E_NOMEM, NULL, "out of memory");
        return;
    }
    road->count = count;
    for (size_t k = 0; k < count; k++) {
        char base[PTR_LEN];

        if (as_array)
            ptr_index(base, "/irregularity", k);
        else
            snprintf(base, sizeof(base), "/irregularity");
        decode_irregularity(d, as_array ? jv_at(j, k) : j, base,
                            &road->items[k]);
    }
    if (!failed(d))
        irregularity_validate(road, d->pb);
    pointer_resolve(d->pb, as_array);
}

static const char *const GRID[] = {"min", "max", "points", NULL};
static const char *const CURVES[] = {"b_over_v", "speed", NULL};

/* A grid of values in [lo, hi]; lo > 0. */
static bool decode_grid(struct dec *d, const struct jv *o, const char *base,
                        double lo, double hi, struct ph_grid *g)
{
    const struct jv *jp;
    char ptr[PTR_LEN];
    bool ok = true;

    if (!jv_is_object(o)) {
        fail(d, PH_E_INVALID, base, "must be an object {min, max, points}");
        return false;
    }
    only_members(d, o, base, GRID);
    ok &= number_member(d, o, base, "min", true, &g->min);
    ok &= number_member(d, o, base, "max", true, &g->max);
    jp = member(d, o, base, "points", true);
    ptr_key(ptr, base, "points");
    if (jp != NULL && !jv_is_integer(jp)) {
        fail(d, PH_E_INVALID, ptr, "must be an integer");
        ok = false;
    } else if (jp != NULL) {
        long long p = jv_integer(jp);

        if (p < 2 || (unsigned long long)p > d->lim->max_points) {
            error_fail(d->pb, p < 2 ? PH_E_INVALID : PH_E_LIMIT, ptr,
                       "must be from 2 to %zu", d->lim->max_points);
            ok = false;
        } else {
            g->points = (size_t)p;
        }
    } else {
        ok = false;
    }
    if (ok && !(g->min > 0 && g->min >= lo)) {
        ptr_key(ptr, base, "min");
        error_fail(d->pb, PH_E_INVALID, ptr, "must be > 0 and >= %g", lo);
        ok = false;
    }
    if (ok && !(g->max > g->min && g->max <= hi)) {
        ptr_key(ptr, base, "max");
        error_fail(d->pb, PH_E_INVALID, ptr, "must be > min and <= %g", hi);
        ok = false;
    }
    return ok;
}

static void decode_curves(struct dec *d, const struct jv *o, struct ph_query *q)
{
    const struct jv *j;

    if (!jv_is_object(o)) {
        fail(d, PH_E_INVALID, "/curves",
             "must be an object {\"b_over_v\": Grid, \"speed\": Grid}");
        return;
    }
    only_members(d, o, "/curves", CURVES);
    if ((j = jv_get(o, "b_over_v")) != NULL)
        q->want_b_over_v = decode_grid(d, j, "/curves/b_over_v", 0.0,
                                       PH_MAX_B_OVER_V, &q->b_over_v);
    if ((j = jv_get(o, "speed")) != NULL)
        q->want_speed = decode_grid(d, j, "/curves/speed", PH_MIN_SPEED,
                                    PH_MAX_SPEED, &q->speeds);
}

/* Parses buf into a root object, or records why not. */
static const struct jv *parse(struct dec *d, const char *buf, size_t len)
{
    struct jsonread_error err;
    const struct jv *root = jsonread_load(buf, len, &err);

    if (root == NULL) {
        /* A number out of range is well-formed JSON that the contract
         * cannot hold (422); anything else is not JSON (400). */
        if (err.overflow)
            error_fail(d->pb, PH_E_INVALID, err.pointer,
                       "%s (line %d, column %d)", err.text, err.line,
                       err.column);
        else
            error_fail(d->pb, PH_E_JSON_SYNTAX, NULL, "line %d, column %d: %s",
                       err.line, err.column, err.text);
        return NULL;
    }
    if (!jv_is_object(root)) {
        fail(d, PH_E_INVALID, "", "the document must be a JSON object");
        jsonread_release(root);
        return NULL;
    }
    return root;
}

/* One scenario document feeds both commands: each takes the other's
 * members too (checked as the other checks them, then ignored). */
static const char *const REQUEST[] = {
    "vehicle",  "irregularity", "speed", "frequency_tolerance", "curves",
    "duration", "sample_rate",  "loads", "reduction",           NULL};
static const char *const REQUEST_ID[] = {
    "vehicle", "vehicle_id", "irregularity", "speed", "frequency_tolerance",
    "curves",  "duration",   "sample_rate",  "loads", "reduction",
    NULL};

/* "vehicle" or "vehicle_id" of a request document into req. */
static void decode_vehicle_or_id(struct dec *d, const struct jv *root,
                                 bool allow_vehicle_id, struct ph_request *req)
{
    const struct jv *jv = jv_get(root, "vehicle");
    const struct jv *jid = allow_vehicle_id ? jv_get(root, "vehicle_id") : NULL;

    if (jv != NULL && jid != NULL) {
        fail(d, PH_E_INVALID, "/vehicle_id",
             "give either \"vehicle\" or \"vehicle_id\", not both");
    } else if (jid != NULL) {
        if (!jv_is_string(jid) || !codec_is_vehicle_id(jv_string(jid)))
            fail(d, PH_E_INVALID, "/vehicle_id",
                 "must be 64 lowercase hexadecimal digits");
        else
            memcpy(req->vehicle_id, jv_string(jid), PH_VEHICLE_ID_LEN + 1);
    } else if (jv == NULL) {
        fail(d, PH_E_INVALID, "/vehicle",
             allow_vehicle_id ? "is required (or \"vehicle_id\" of a "
                                "cached vehicle)"
                              : "is required");
    } else if (decode_vehicle(d, jv, &req->vehicle) == PH_OK) {
        req->has_vehicle = true;
    }
}

/* "irregularity" and "speed", shared by both request documents. */
static void decode_road_and_speed(struct dec *d, const struct jv *root,
                                  struct ph_request *req)
{
    const struct jv *j = member(d, root, "", "irregularity", true);

    if (j != NULL)
        decode_road(d, j, req);
    number_member(d, root, "", "speed", true, &req->query.speed);
    if (jv_get(root, "speed") != NULL && !failed(d) &&
        !(req->query.speed >= PH_MIN_SPEED && req->query.speed <= PH_MAX_SPEED))
        error_fail(d->pb, PH_E_INVALID, "/speed",
                   "must be a speed from %g to %g m/s", PH_MIN_SPEED,
                   PH_MAX_SPEED);
}

static const char *const SIMULATE[] = {"vehicle",     "irregularity",
                                       "speed",       "duration",
                                       "sample_rate", "loads",
                                       "curves",      "frequency_tolerance",
                                       "reduction",   NULL};
static const char *const SIMULATE_ID[] = {
    "vehicle",   "vehicle_id", "irregularity",
    "speed",     "duration",   "sample_rate",
    "loads",     "curves",     "frequency_tolerance",
    "reduction", NULL};

/* A number member that must lie in (0, hi]. */
static void positive_member(struct dec *d, const struct jv *root,
                            const char *key, bool required, double hi,
                            const char *unit, double *out)
{
    char ptr[PTR_LEN];

    if (!required && jv_get(root, key) == NULL)
        return;
    if (!number_member(d, root, "", key, required, out))
        return;
    if (!(*out > 0 && *out <= hi)) {
        ptr_key(ptr, "", key);
        error_fail(d->pb, PH_E_INVALID, ptr,
                   "must be a number > 0 and <= %g %s", hi, unit);
    }
}

/* "duration" and "sample_rate" (required by simulate) into *sim. */
static void decode_sampling(struct dec *d, const struct jv *root, bool required,
                            struct ph_sim_query *sim)
{
    positive_member(d, root, "duration", required, PH_MAX_DURATION, "s",
                    &sim->duration);
    positive_member(d, root, "sample_rate", required, PH_MAX_SAMPLE_RATE, "Hz",
                    &sim->sample_rate);
}

/* "loads": "dynamic" (the default) or "total", into sim->total_loads. */
static void decode_loads(struct dec *d, const struct jv *root,
                         struct ph_sim_query *sim)
{
    const struct jv *j = jv_get(root, "loads");

    if (j == NULL)
        return;
    if (jv_is_string(j) && strcmp(jv_string(j), "dynamic") == 0)
        sim->total_loads = false;
    else if (jv_is_string(j) && strcmp(jv_string(j), "total") == 0)
        sim->total_loads = true;
    else
        fail(d, PH_E_INVALID, "/loads", "must be \"dynamic\" or \"total\"");
}

/* "frequency_tolerance" (>= 0) and "curves" into *q. */
static void decode_tolerance_and_curves(struct dec *d, const struct jv *root,
                                        struct ph_query *q)
{
    const struct jv *j;

    q->tolerance = PH_DEFAULT_TOLERANCE;
    if (jv_get(root, "frequency_tolerance") != NULL &&
        number_member(d, root, "", "frequency_tolerance", false,
                      &q->tolerance) &&
        !(q->tolerance >= 0))
        fail(d, PH_E_INVALID, "/frequency_tolerance", "must be >= 0");
    if ((j = jv_get(root, "curves")) != NULL)
        decode_curves(d, j, q);
}

/* ---- the reduction for a bridge ("reduction", docs/api.md) ---------- */

static const char *const REDUCTION[] = {"bridge_frequency_hz", "band",
                                        "threshold", NULL};

/*
 * The reduction object o at base ("/reduction" in a compute request) into
 * *q (want set when it decodes): "bridge_frequency_hz" (required, > 0 and
 * at most PH_MAX_BRIDGE_FREQUENCY), "band" (default 0.1, in [0, 1)) and
 * "threshold" (default 0.05, in [0, 1]), every fault at its pointer.  For
 * any document that carries a reduction.
 */
static void decode_reduction(struct dec *d, const struct jv *o,
                             const char *base, struct ph_reduction_query *q)
{
    char ptr[PTR_LEN];
    bool ok = true;

    memset(q, 0, sizeof(*q));
    q->band = PH_DEFAULT_REDUCTION_BAND;
    q->threshold = PH_DEFAULT_REDUCTION_THRESHOLD;
    if (!jv_is_object(o)) {
        fail(d, PH_E_INVALID, base,
             "must be an object {\"bridge_frequency_hz\", \"band\", "
             "\"threshold\"}");
        return;
    }
    only_members(d, o, base, REDUCTION);
    if (!number_member(d, o, base, "bridge_frequency_hz", true,
                       &q->bridge_frequency_hz)) {
        ok = false;
    } else if (!(q->bridge_frequency_hz > 0 &&
                 q->bridge_frequency_hz <= PH_MAX_BRIDGE_FREQUENCY)) {
        ptr_key(ptr, base, "bridge_frequency_hz");
        error_fail(d->pb, PH_E_INVALID, ptr,
                   "must be a frequency > 0 and <= %g Hz",
                   PH_MAX_BRIDGE_FREQUENCY);
        ok = false;
    }
    if (jv_get(o, "band") != NULL) {
        if (!number_member(d, o, base, "band", false, &q->band)) {
            ok = false;
        } else if (!(q->band >= 0 && q->band < 1)) {
            ptr_key(ptr, base, "band");
            fail(d, PH_E_INVALID, ptr, "must be >= 0 and < 1");
            ok = false;
        }
    }
    if (jv_get(o, "threshold") != NULL) {
        if (!number_member(d, o, base, "threshold", false, &q->threshold)) {
            ok = false;
        } else if (!(q->threshold >= 0 && q->threshold <= 1)) {
            ptr_key(ptr, base, "threshold");
            fail(d, PH_E_INVALID, ptr, "must be >= 0 and <= 1");
            ok = false;
        }
    }
    q->want = ok && !failed(d);
}

/* The compute request (simulate false) or the simulate request. */
static ph_status decode_job(bool simulate, const char *buf, size_t len,
                            const struct ph_limits *lim, bool allow_vehicle_id,
                            struct ph_request *out, bool *road_is_array,
                            struct ph_problem *pb)
{
    struct dec d = {lim, pb, false};
    struct ph_request req;
    struct ph_query ignored_query;
    struct ph_sim_query ignored_sim;
    const struct jv *root, *j;

    memset(out, 0, sizeof(*out));
    memset(&req, 0, sizeof(req));
    memset(&ignored_query, 0, sizeof(ignored_query));
    memset(&ignored_sim, 0, sizeof(ignored_sim));
    if (road_is_array != NULL)
        *road_is_array = false;
    root = parse(&d, buf, len);
    if (root == NULL)
        return pb->code;
    if (simulate)
        only_members(&d, root, "", allow_vehicle_id ? SIMULATE_ID : SIMULATE);
    else
        only_members(&d, root, "", allow_vehicle_id ? REQUEST_ID : REQUEST);
    decode_vehicle_or_id(&d, root, allow_vehicle_id, &req);
    decode_road_and_speed(&d, root, &req);
    if (simulate) {
        decode_sampling(&d, root, true, &req.sim);
        decode_loads(&d, root, &req.sim);
        req.sim.speed = req.query.speed;
        /* The compute members: checked, then the defaults kept. */
        decode_tolerance_and_curves(&d, root, &ignored_query);
        req.query.tolerance = PH_DEFAULT_TOLERANCE;
        if ((j = jv_get(root, "reduction")) != NULL) {
            struct ph_reduction_query ignored_reduction;

            decode_reduction(&d, j, "/reduction", &ignored_reduction);
        }
    } else {
        decode_tolerance_and_curves(&d, root, &req.query);
        if ((j = jv_get(root, "reduction")) != NULL)
            decode_reduction(&d, j, "/reduction", &req.reduction);
        if (!failed(&d) && req.query.want_b_over_v && req.road.count > 1)
            fail(&d, PH_E_INVALID, "/curves/b_over_v",
                 "curves against b/v are defined for a single irregularity; "
                 "for several only the speed curves exist");
        /* The simulate members: checked, then ignored. */
        decode_sampling(&d, root, false, &ignored_sim);
        decode_loads(&d, root, &ignored_sim);
    }
    jsonread_release(root);
    if (failed(&d)) {
        engine_request_free(&req);
        return pb->code;
    }
    if (road_is_array != NULL)
        *road_is_array = d.road_is_array;
    *out = req;
    return PH_OK;
}

ph_status codec_decode_job(bool simulate, const char *buf, size_t len,
                           const struct ph_limits *lim, bool allow_vehicle_id,
                           struct ph_request *out, bool *road_is_array,
                           struct ph_problem *pb)
{
    return decode_job(simulate, buf, len, lim, allow_vehicle_id, out,
                      road_is_array, pb);
}

ph_status codec_decode_request(const char *buf, size_t len,
                               const struct ph_limits *lim,
                               bool allow_vehicle_id, struct ph_request *out,
                               struct ph_problem *pb)
{
    return decode_job(false, buf, len, lim, allow_vehicle_id, out, NULL, pb);
}

ph_status codec_decode_simulate(const char *buf, size_t len,
                                const struct ph_limits *lim,
                                bool allow_vehicle_id, struct ph_request *out,
                                struct ph_problem *pb)
{
    return decode_job(true, buf, len, lim, allow_vehicle_id, out, NULL, pb);
}

/* ---- the bridge request (POST /bridges, potholed bridge) ------------- */

static const char *const BRIDGE_REQUEST[] = {
    "vehicle", "irregularity", "speed", "frequency_tolerance",
    "bridge",  "curves",       NULL};
static const char *const BRIDGE_REQUEST_ID[] = {"vehicle",
                                                "vehicle_id",
                                                "irregularity",
                                                "speed",
                                                "frequency_tolerance",
                                                "bridge",
                                                "curves",
                                                NULL};
static const char *const BRIDGE[] = {"span",
                                     "mass_per_length",
                                     "frequency_hz",
                                     "flexural_rigidity",
                                     "damping_ratio",
                                     "modes",
                                     "start",
                                     "after",
                                     "sample_rate",
                                     "interaction",
                                     "band",
                                     "history",
                                     NULL};
static const char *const BRIDGE_CURVES[] = {"speed", "start", NULL};

/* "interaction": "uncoupled", "coupled" or "both" (the default). */
static enum ph_interaction decode_interaction(struct dec *d, const struct jv *o)
{
    const struct jv *j = jv_get(o, "interaction");
    const char *s = jv_is_string(j) ? jv_string(j) : NULL;

    if (j == NULL || (s != NULL && strcmp(s, "both") == 0))
        return PH_BRIDGE_BOTH;
    if (s != NULL && strcmp(s, "uncoupled") == 0)
        return PH_BRIDGE_UNCOUPLED;
    if (s != NULL && strcmp(s, "coupled") == 0)
        return PH_BRIDGE_COUPLED;
    fail(d, PH_E_INVALID, "/bridge/interaction",
         "must be \"uncoupled\", \"coupled\" or \"both\"");
    return PH_BRIDGE_BOTH;
}

/*
 * The "bridge" object into *b and the interaction and history of *out,
 * the defaults where a member is absent; bridge_validate then checks the
 * numbers (its faults are PH_FIELD_BRIDGE_* fields, resolved later).
 */
static void decode_bridge_object(struct dec *d, const struct jv *o,
                                 struct ph_bridge_request *out)
{
    const char *base = "/bridge";
    struct ph_bridge *b = &out->bridge;
    const struct jv *jf, *jei, *jm, *jh;

    b->damping_ratio = PH_BRIDGE_DEFAULT_DAMPING;
    b->modes = PH_BRIDGE_DEFAULT_MODES;
    b->sample_rate = PH_BRIDGE_DEFAULT_SAMPLE_RATE;
    b->band = PH_BRIDGE_DEFAULT_BAND;
    out->which = PH_BRIDGE_BOTH;
    if (!jv_is_object(o)) {
        fail(d, PH_E_INVALID, base, "must be an object");
        return;
    }
    only_members(d, o, base, BRIDGE);
    number_member(d, o, base, "span", true, &b->span);
    number_member(d, o, base, "mass_per_length", true, &b->mass_per_length);
    jf = jv_get(o, "frequency_hz");
    jei = jv_get(o, "flexural_rigidity");
    if (jf != NULL && jei != NULL)
        fail(d, PH_E_INVALID, "/bridge/flexural_rigidity",
             "give either \"frequency_hz\" or \"flexural_rigidity\", not "
             "both");
    else if (jf == NULL && jei == NULL)
        fail(d, PH_E_INVALID, "/bridge/frequency_hz",
             "is required (or \"flexural_rigidity\")");
    else if (jf != NULL)
        number_member(d, o, base, "frequency_hz", true, &b->frequency_hz);
    else
        number_member(d, o, base, "flexural_rigidity", true,
                      &b->flexural_rigidity);
    optional_number(d, o, base, "damping_ratio", &b->damping_ratio);
    jm = jv_get(o, "modes");
    if (jm != NULL && !jv_is_integer(jm)) {
        fail(d, PH_E_INVALID, "/bridge/modes", "must be an integer");
    } else if (jm != NULL) {
        long long n = jv_integer(jm);

        /* Out of range either way: bridge_validate says so. */
        b->modes = n < 1                     ? 0
                   : n > PH_BRIDGE_MAX_MODES ? PH_BRIDGE_MAX_MODES + 1
                                             : (size_t)n;
    }
    optional_number(d, o, base, "start", &b->start);
    optional_number(d, o, base, "after", &b->after);
    optional_number(d, o, base, "sample_rate", &b->sample_rate);
    optional_number(d, o, base, "band", &b->band);
    out->which = decode_interaction(d, o);
    jh = jv_get(o, "history");
    if (jh != NULL && jh->type != JV_TRUE && jh->type != JV_FALSE)
        fail(d, PH_E_INVALID, "/bridge/history", "must be true or false");
    else if (jh != NULL)
        out->history = jh->type == JV_TRUE;
    if (!failed(d))
        bridge_validate(b, d->pb);
}

/* A grid of start positions: finite min < max, any sign. */
static bool decode_start_grid(struct dec *d, const struct jv *o,
                              struct ph_grid *g)
{
    const char *base = "/curves/start";
    const struct jv *jp;
    bool ok = true;

    if (!jv_is_object(o)) {
        fail(d, PH_E_INVALID, base, "must be an object {min, max, points}");
        return false;
    }
    only_members(d, o, base, GRID);
    ok &= number_member(d, o, base, "min", true, &g->min);
    ok &= number_member(d, o, base, "max", true, &g->max);
    jp = member(d, o, base, "points", true);
    if (jp != NULL && !jv_is_integer(jp)) {
        fail(d, PH_E_INVALID, "/curves/start/points", "must be an integer");
        ok = false;
    } else if (jp != NULL) {
        long long p = jv_integer(jp);

        if (p < 2 || (unsigned long long)p > d->lim->max_points) {
            error_fail(d->pb, p < 2 ? PH_E_INVALID : PH_E_LIMIT,
                       "/curves/start/points", "must be from 2 to %zu",
                       d->lim->max_points);
            ok = false;
        } else {
            g->points = (size_t)p;
        }
    } else {
        ok = false;
    }
    if (ok && !(g->max > g->min)) {
        fail(d, PH_E_INVALID, "/curves/start/max", "must be > min");
        ok = false;
    }
    return ok;
}

static void decode_bridge_curves(struct dec *d, const struct jv *o,
                                 struct ph_bridge_request *out)
{
    const struct jv *j;

    if (!jv_is_object(o)) {
        fail(d, PH_E_INVALID, "/curves",
             "must be an object {\"speed\": Grid, \"start\": Grid}");
        return;
    }
    only_members(d, o, "/curves", BRIDGE_CURVES);
    if ((j = jv_get(o, "speed")) != NULL)
        out->want_speed = decode_grid(d, j, "/curves/speed", PH_MIN_SPEED,
                                      PH_MAX_SPEED, &out->speeds);
    if ((j = jv_get(o, "start")) != NULL)
        out->want_start = decode_start_grid(d, j, &out->starts);
}

void codec_bridge_free(struct ph_bridge_request *r)
{
    engine_request_free(&r->req);
    memset(r, 0, sizeof(*r));
}

ph_status codec_decode_bridge(const char *buf, size_t len,
                              const struct ph_limits *lim,
                              bool allow_vehicle_id,
                              struct ph_bridge_request *out,
                              bool *road_is_array, struct ph_problem *pb)
{
    struct dec d = {lim, pb, false};
    struct ph_bridge_request r;
    const struct jv *root, *j;

    memset(out, 0, sizeof(*out));
    memset(&r, 0, sizeof(r));
    if (road_is_array != NULL)
        *road_is_array = false;
    root = parse(&d, buf, len);
    if (root == NULL)
        return pb->code;
    only_members(&d, root, "",
                 allow_vehicle_id ? BRIDGE_REQUEST_ID : BRIDGE_REQUEST);
    decode_vehicle_or_id(&d, root, allow_vehicle_id, &r.req);
    decode_road_and_speed(&d, root, &r.req);
    r.req.query.tolerance = PH_DEFAULT_TOLERANCE;
    if (jv_get(root, "frequency_tolerance") != NULL &&
        number_member(&d, root, "", "frequency_tolerance", false,
                      &r.req.query.tolerance) &&
        !(r.req.query.tolerance >= 0))
        fail(&d, PH_E_INVALID, "/frequency_tolerance", "must be >= 0");
    j = member(&d, root, "", "bridge", true);
    if (j != NULL)
        decode_bridge_object(&d, j, &r);
    if ((j = jv_get(root, "curves")) != NULL)
        decode_bridge_curves(&d, j, &r);
    jsonread_release(root);
    pointer_resolve(pb, d.road_is_array);
    if (failed(&d)) {
        codec_bridge_free(&r);
        return pb->code;
    }
    if (road_is_array != NULL)
        *road_is_array = d.road_is_array;
    *out = r;
    return PH_OK;
}

static const char *const VEHICLE_DOC[] = {"vehicle", NULL};

ph_status codec_decode_vehicle_document(const char *buf, size_t len,
                                        const struct ph_limits *lim,
                                        struct ph_vehicle *out,
                                        struct ph_problem *pb)
{
    struct dec d = {lim, pb, false};
    const struct jv *root, *jv;
    struct ph_vehicle v;

    memset(out, 0, sizeof(*out));
    memset(&v, 0, sizeof(v));
    root = parse(&d, buf, len);
    if (root == NULL)
        return pb->code;
    only_members(&d, root, "", VEHICLE_DOC);
    jv = member(&d, root, "", "vehicle", true);
    if (jv != NULL)
        decode_vehicle(&d, jv, &v);
    jsonread_release(root);
    if (failed(&d)) {
        vehicle_free(&v);
        return pb->code;
    }
    *out = v;
    return PH_OK;
}

bool codec_is_vehicle_id(const char *s)
{
    size_t i;

    for (i = 0; i < PH_VEHICLE_ID_LEN; i++)
        if (!((s[i] >= '0' && s[i] <= '9') || (s[i] >= 'a' && s[i] <= 'f')))
            return false;
    return s[i] == '\0';
}

/* ---- the study request (POST /studies, potholed study) --------------- */

static const char *const STUDY_REQUEST[] = {
    "vehicle", "irregularity", "speed", "frequency_tolerance",
    "study",   "reduction",    NULL};
static const char *const STUDY[] = {"pointers", "values", "min", "max",
                                    "points",   "scale",  NULL};

/* Blocks of one value's substitution: at most a copy of every level of
 * every pointer (a pointer of PTR_LEN bytes has fewer than PTR_LEN / 2
 * tokens), and the number. */
#define SUBST_BLOCKS (PH_STUDY_MAX_POINTERS * (PTR_LEN / 2 + 1))

struct subst {
    void *blocks[SUBST_BLOCKS];
    size_t n;
};

static void *subst_alloc(struct subst *s, size_t bytes)
{
    void *p;

    if (s->n >= SUBST_BLOCKS || (p = malloc(bytes)) == NULL)
        return NULL;
    s->blocks[s->n++] = p;
    return p;
}

static void subst_release(struct subst *s)
{
    for (size_t i = 0; i < s->n; i++)
        free(s->blocks[i]);
    s->n = 0;
}

/* The next reference token of the pointer at *p (RFC 6901: after its '/',
 * "~1" is '/' and "~0" '~') into tok; *p moves past it.  False when the
 * token is malformed or does not fit. */
static bool next_token(const char **p, char *tok, size_t len)
{
    const char *s = *p;
    size_t o = 0;

    if (*s != '/')
        return false;
    for (s++; *s != '\0' && *s != '/'; s++) {
        char c = *s;

        if (c == '~') {
            if (s[1] != '0' && s[1] != '1')
                return false;
            c = *++s == '0' ? '~' : '/';
        }
        if (o + 1 >= len)
            return false;
        tok[o++] = c;
    }
    tok[o] = '\0';
    *p = s;
    return true;
}

/* The member or element of v that token tok names, its position in *at;
 * NULL when there is none (an array index is digits without a leading
 * zero, "-" names nothing). */
static const struct jv *token_child(const struct jv *v, const char *tok,
                                    size_t *at)
{
    size_t i = 0;

    if (jv_is_object(v)) {
        for (i = 0; i < v->n; i++)
            if (strcmp(v->u.members[i].key, tok) == 0) {
                *at = i;
                return v->u.members[i].value;
            }
        return NULL;
    }
    if (!jv_is_array(v) || tok[0] == '\0' || (tok[0] == '0' && tok[1] != '\0'))
        return NULL;
    for (const char *c = tok; *c != '\0'; c++) {
        if (*c < '0' || *c > '9' || i > v->n)
            return NULL;
        i = i * 10 + (size_t)(*c - '0');
    }
    if (i >= v->n)
        return NULL;
    *at = i;
    return v->u.items[i];
}

/* The value pointer p names in v, or NULL. */
static const struct jv *resolve(const struct jv *v, const char *p)
{
    char tok[PTR_LEN];
    size_t at;

    while (v != NULL && *p != '\0')
        v = next_token(&p, tok, sizeof(tok)) ? token_child(v, tok, &at) : NULL;
    return v;
}

/*
 * v with the number pointer p names replaced by x: new nodes for that
 * number and each of its ancestors (from s), the rest shared with v, so
 * the reader's tree stays as it was.  The number stays an integer when it
 * was one and x is integral.  NULL when out of blocks or memory (p was
 * resolved before).
 */
static const struct jv *substitute(const struct jv *v, const char *p, double x,
                                   struct subst *s)
{
    char tok[PTR_LEN];
    const struct jv *c, *nc;
    struct jv *copy;
    size_t at = 0;

    if (*p == '\0') {
        if ((copy = subst_alloc(s, sizeof(*copy))) == NULL)
            return NULL;
        copy->n = 0;
        if (v->type == JV_INTEGER && x == nearbyint(x) && fabs(x) < 9e15) {
            copy->type = JV_INTEGER;
            copy->u.i = (long long)x;
        } else {
            copy->type = JV_REAL;
            copy->u.r = x;
        }
        return copy;
    }
    if (!next_token(&p, tok, sizeof(tok)) ||
        (c = token_child(v, tok, &at)) == NULL ||
        (nc = substitute(c, p, x, s)) == NULL)
        return NULL;
    if (v->type == JV_OBJECT) {
        struct jv_member *mem;

        copy = subst_alloc(s, sizeof(*copy) + v->n * sizeof(*mem));
        if (copy == NULL)
            return NULL;
        mem = (struct jv_member *)(copy + 1);
        memcpy(mem, v->u.members, v->n * sizeof(*mem));
        mem[at].value = nc;
        *copy = *v;
        copy->u.members = mem;
    } else {
        const struct jv **items;

        copy = subst_alloc(s, sizeof(*copy) + v->n * sizeof(*items));
        if (copy == NULL)
            return NULL;
        items = (const struct jv **)(copy + 1);
        memcpy(items, v->u.items, v->n * sizeof(*items));
        items[at] = nc;
        *copy = *v;
        copy->u.items = items;
    }
    return copy;
}

/* "pointers": 1 to PH_STUDY_MAX_POINTERS strings, each naming a number
 * inside "/vehicle" of root. */
static void decode_study_pointers(struct dec *d, const struct jv *root,
                                  const struct jv *j,
                                  struct ph_study_request *r)
{
    char ptr[PTR_LEN];
    size_t n;

    if (j == NULL)
        return;
    if (!sized_array(d, j, "/study/pointers", "JSON Pointers", "pointers", 0,
                     PH_STUDY_MAX_POINTERS, &n))
        return;
    for (size_t i = 0; i < n; i++) {
        const char *p = jv_string(jv_at(j, i));
        const struct jv *v;

        ptr_index(ptr, "/study/pointers", i);
        if (p == NULL) {
            fail(d, PH_E_INVALID, ptr, "must be a JSON Pointer (a string)");
            continue;
        }
        if (strlen(p) >= PTR_LEN) {
            error_fail(d->pb, PH_E_LIMIT, ptr, "is longer than %d bytes",
                       PTR_LEN - 1);
            continue;
        }
        if (strncmp(p, "/vehicle/", 9) != 0) {
            fail(d, PH_E_INVALID, ptr,
                 "must point at a number inside \"/vehicle\" (such as "
                 "\"/vehicle/suspension_stiffness\")");
            continue;
        }
        v = resolve(root, p);
        if (v == NULL)
            fail(d, PH_E_INVALID, ptr, "names nothing in the request");
        else if (!jv_is_number(v))
            fail(d, PH_E_INVALID, ptr, "must name a number of the vehicle");
        else
            snprintf(r->pointers[i], sizeof(r->pointers[i]), "%s", p);
    }
    r->npointers = n;
}

/* The values of a grid: "min", "max" (> min), "points" (2 to
 * --max-points) and "scale" ("linear", the default, or "log": min > 0);
 * both ends exact. */
static void decode_study_grid(struct dec *d, const struct jv *o,
                              struct ph_study_request *r)
{
    const struct jv *jp = member(d, o, "/study", "points", true);
    const struct jv *js = jv_get(o, "scale");
    double lo = 0, hi = 0;
    bool log_scale = false, ok = true;
    long long p = 0;

    ok &= number_member(d, o, "/study", "min", true, &lo);
    ok &= number_member(d, o, "/study", "max", true, &hi);
    if (js != NULL) {
        log_scale = jv_is_string(js) && strcmp(jv_string(js), "log") == 0;
        if (!log_scale &&
            !(jv_is_string(js) && strcmp(jv_string(js), "linear") == 0)) {
            fail(d, PH_E_INVALID, "/study/scale",
                 "must be \"linear\" or \"log\"");
            ok = false;
        }
    }
    if (jp != NULL && !jv_is_integer(jp)) {
        fail(d, PH_E_INVALID, "/study/points", "must be an integer");
        ok = false;
    } else if (jp != NULL) {
        p = jv_integer(jp);
        if (p < 2 || (unsigned long long)p > d->lim->max_points) {
            error_fail(d->pb, p < 2 ? PH_E_INVALID : PH_E_LIMIT,
                       "/study/points", "must be from 2 to %zu",
                       d->lim->max_points);
            ok = false;
        }
    } else {
        ok = false;
    }
    if (ok && !(hi > lo)) {
        fail(d, PH_E_INVALID, "/study/max", "must be > min");
        ok = false;
    }
    if (ok && log_scale && !(lo > 0)) {
        fail(d, PH_E_INVALID, "/study/min", "must be > 0 on a log scale");
        ok = false;
    }
    if (!ok)
        return;
    r->values = malloc((size_t)p * sizeof(double));
    if (r->values == NULL) {
        fail(d, PH_E_NOMEM, NULL, "out of memory");
        return;
    }
    r->count = (size_t)p;
    for (size_t k = 0; k < r->count; k++) {
        double t = (double)k / (double)(r->count - 1);

        r->values[k] = log_scale ? exp(log(lo) + t * (log(hi) - log(lo)))
                                 : lo + t * (hi - lo);
    }
    r->values[0] = lo;
    r->values[r->count - 1] = hi;
}

/* "study": {"pointers", "values"} or {"pointers", "min", "max", "points",
 * "scale"}. */
static void decode_study_object(struct dec *d, const struct jv *root,
                                const struct jv *o, struct ph_study_request *r)
{
    const struct jv *jv;

    if (!jv_is_object(o)) {
        fail(d, PH_E_INVALID, "/study",
             "must be an object {\"pointers\", \"values\"} or "
             "{\"pointers\", \"min\", \"max\", \"points\", \"scale\"}");
        return;
    }
    only_members(d, o, "/study", STUDY);
    decode_study_pointers(d, root, member(d, o, "/study", "pointers", true), r);
    jv = jv_get(o, "values");
    if (jv != NULL &&
        (jv_get(o, "min") != NULL || jv_get(o, "max") != NULL ||
         jv_get(o, "points") != NULL || jv_get(o, "scale") != NULL)) {
        fail(d, PH_E_INVALID, "/study/values",
             "give either \"values\" or a grid (\"min\", \"max\", "
             "\"points\", \"scale\"), not both");
        return;
    }
    if (jv != NULL)
        vector_of(d, jv, "/study/values", 0, d->lim->max_points, &r->values,
                  &r->count);
    else {
        r->grid = true;
        decode_study_grid(d, o, r);
    }
}

void codec_study_fault(struct ph_problem *pb, const struct ph_study_request *r,
                       size_t k)
{
    char detail[PH_PROBLEM_DETAIL_LEN], at[PH_PROBLEM_POINTER_LEN];
    double x = r->values[k];

    pointer_resolve(pb, r->road_is_array);
    snprintf(detail, sizeof(detail), "%s", pb->detail);
    error_detail(pb, "study value %zu (%.17g): %s", k, x, detail);
    /* The value too, beside the member it breaks. */
    if (r->grid)
        snprintf(at, sizeof(at), "/study");
    else
        snprintf(at, sizeof(at), "/study/values/%zu", k);
    (void)error_fail(pb, pb->code, at,
                     "study value %zu (%.17g) makes the vehicle invalid", k, x);
}

/* The vehicle at each value into r->vehicles: the path to each pointer
 * substituted (substitute), then decoded as any vehicle is. */
static void decode_study_vehicles(struct dec *d, const struct jv *vehicle,
                                  struct ph_study_request *r)
{
    struct subst *s = calloc(1, sizeof(*s));

    r->vehicles = calloc(r->count, sizeof(*r->vehicles));
    if (s == NULL || r->vehicles == NULL) {
        free(s);
        fail(d, PH_E_NOMEM, NULL, "out of memory");
        return;
    }
    for (size_t k = 0; k < r->count && !failed(d); k++) {
        const struct jv *v = vehicle;

        for (size_t i = 0; i < r->npointers && v != NULL; i++)
            v = substitute(v, r->pointers[i] + strlen("/vehicle"), r->values[k],
                           s);
        if (v == NULL)
            fail(d, PH_E_NOMEM, NULL, "out of memory");
        else if (decode_vehicle(d, v, &r->vehicles[k]) != PH_OK)
            codec_study_fault(d->pb, r, k);
        else if (vehicle_is_damped(&r->vehicles[k])) {
            fail(d, PH_E_INVALID, r->pointers[0],
                 "a parameter study is of undamped vehicles: no dampers");
            codec_study_fault(d->pb, r, k);
        }
        subst_release(s);
    }
    free(s);
}

void codec_study_free(struct ph_study_request *r)
{
    for (size_t k = 0; r->vehicles != NULL && k < r->count; k++)
        vehicle_free(&r->vehicles[k]);
    free(r->vehicles);
    free(r->values);
    engine_request_free(&r->req);
    memset(r, 0, sizeof(*r));
}

ph_status codec_decode_study(const char *buf, size_t len,
                             const struct ph_limits *lim,
                             struct ph_study_request *out,
                             struct ph_problem *pb)
{
    struct dec d = {lim, pb, false};
    struct ph_study_request *r = calloc(1, sizeof(*r));
    struct ph_vehicle base;
    const struct jv *root, *jv;

    memset(out, 0, sizeof(*out));
    if (r == NULL)
        return error_fail(pb, PH_E_NOMEM, NULL, "out of memory");
    root = parse(&d, buf, len);
    if (root == NULL) {
        free(r);
        return pb->code;
    }
    if (jv_get(root, "vehicle_id") != NULL)
        fail(&d, PH_E_INVALID, "/vehicle_id",
             "a study rebuilds the vehicle at every value: send the vehicle "
             "itself");
    if (jv_get(root, "curves") != NULL)
        fail(&d, PH_E_INVALID, "/curves", "a study gives no curves");
    only_members(&d, root, "", STUDY_REQUEST);
    jv = member(&d, root, "", "vehicle", true);
    /* The vehicle as given, so that its own faults are not a value's. */
    if (jv != NULL && decode_vehicle(&d, jv, &base) == PH_OK) {
        /* Per-mode outputs are of undamped modes (MATH.md section 9). */
        if (vehicle_is_damped(&base))
            fail(&d, PH_E_INVALID, "/vehicle",
                 "a parameter study is of undamped vehicles: drop the "
                 "dampers");
        vehicle_free(&base);
    }
    decode_road_and_speed(&d, root, &r->req);
    decode_tolerance_and_curves(&d, root, &r->req.query);
    if (jv_get(root, "reduction") != NULL)
        decode_reduction(&d, jv_get(root, "reduction"), "/reduction",
                         &r->req.reduction);
    if (jv_get(root, "study") == NULL)
        fail(&d, PH_E_INVALID, "/study", "is required");
    else
        decode_study_object(&d, root, jv_get(root, "study"), r);
    r->road_is_array = d.road_is_array;
    if (!failed(&d))
        decode_study_vehicles(&d, jv, r);
    jsonread_release(root);
    if (failed(&d)) {
        codec_study_free(r);
        free(r);
        return pb->code;
    }
    *out = *r;
    free(r);
    return PH_OK;
}

/*
 * encode: the answers of potholed (docs/api.md, openapi.yaml) from the engine's
 * structs: the modal members every answer about a vehicle starts with, the
 * compute response, the simulate response and the vehicle document
 * (codec.h).
 *
 * The documents are large (a half car with 1000-point curves has over
 * 20,000 numbers), so they are written straight into one buffer
 * (write.h), with a size hint that makes room for the curves at once:
 * compact, the members in the contract's order, reals that read back
 * exactly and always as reals.  A value that cannot be written (a
 * non-finite number, a string that is not UTF-8) fails the whole document
 * rather than silently vanishing from it.
 *
 * The compute and simulate answers are built through a sink (stream.h),
 * once for both their buffered text (codec_encode_*) and their stream
 * (codec_stream_*): the result's arrays (the curves and forces are most
 * of a large answer) go through sink_reals, everything else is written as
 * it always was.
 */
#include "json/codec.h"

#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "potholed/damping.h"
#include "json/pointer.h"
#include "json/stream.h"
#include "json/utf8.h"
#include "json/write.h"

/* s less an incomplete UTF-8 sequence at its end (a warning cut to fit a
 * fixed buffer), as the problem document drops one (problem.c). */
static void put_text(struct write *w, const char *s)
{
    size_t n = strlen(s), i = n, need;

    while (i > 0 && ((unsigned char)s[i - 1] & 0xC0) == 0x80 && n - i < 4)
        i--;
    if (i > 0) {
        unsigned char lead = (unsigned char)s[i - 1];

        need = utf8_len(lead);
        if (lead >= 0x80 && n - (i - 1) < need)
            n = i - 1;
    }
    write_string(w, s, n);
}

/* The name of a warning's code in the contract (openapi.yaml, Warning). */
static const char *warning_code_name(enum ph_warning_code code)
{
    switch (code) {
    case PH_W_LIFT_OFF_AFTER:
        return "lift-off-after-passage";
    case PH_W_LIFT_OFF_DURING:
        return "lift-off-during-passage";
    case PH_W_LIFT_OFF:
        return "lift-off";
    case PH_W_BARELY_TOUCHES:
        return "barely-touches";
    case PH_W_FREQUENCY_LOW:
        return "frequency-low";
    case PH_W_FREQUENCY_HIGH:
        return "frequency-high";
    case PH_W_DEPTH:
        return "depth";
    case PH_W_SPEED:
        return "speed";
    case PH_W_AXLE_DISTANCE:
        return "axle-distance";
    case PH_W_BRIDGE_RESONANCE:
        return "bridge-resonance";
    }
    return "unknown"; /* not reached: the switch names every code */
}

/* One warning {"code", "message", "contact"?, "pointer"?, "time"?,
 * "value"}: contact 0-based, the pointer of the request member (the
 * road's members as the request gave them: road_is_array). */
static void put_warning(struct write *w, const struct ph_warning *x,
                        bool road_is_array)
{
    WRITE_LIT(w, "{\"code\":");
    write_cstring(w, warning_code_name(x->code));
    WRITE_LIT(w, ",\"message\":");
    put_text(w, x->message);
    if (x->has_contact) {
        WRITE_LIT(w, ",\"contact\":");
        write_uint(w, x->contact);
    }
    if (x->field != PH_FIELD_NONE) {
        char ptr[PH_PROBLEM_POINTER_LEN];

        pointer_field(x->field, x->index, road_is_array, ptr, sizeof(ptr));
        WRITE_LIT(w, ",\"pointer\":");
        write_cstring(w, ptr);
    }
    if (x->has_time) {
        WRITE_LIT(w, ",\"time\":");
        write_real(w, x->time);
    }
    WRITE_LIT(w, ",\"value\":");
    write_real(w, x->value);
    write_char(w, '}');
}

/* ,"warnings":[Warning, ...] */
static void put_warnings(struct write *w, const struct ph_warnings *ws,
                         bool road_is_array)
{
    WRITE_LIT(w, ",\"warnings\":[");
    for (size_t k = 0; k < ws->count && w->status == WRITE_OK; k++) {
        if (k > 0)
            write_char(w, ',');
        put_warning(w, &ws->items[k], road_is_array);
    }
    write_char(w, ']');
}

/* An array of rows, rows x cols of x (row-major). */
static void put_rows(struct ph_sink *k, const double *x, size_t rows,
                     size_t cols)
{
    struct write *w = k->w;

    write_char(w, '[');
    for (size_t i = 0; i < rows && w->status == WRITE_OK; i++) {
        if (i > 0)
            write_char(w, ',');
        sink_reals(k, x + i * cols, cols);
    }
    write_char(w, ']');
}

/* [per harmonic [per contact [n]]] from x[(h * m + p) * n + i]. */
static void put_per_harmonic_contact(struct ph_sink *k, const double *x,
                                     size_t H, size_t m, size_t n)
{
    struct write *w = k->w;

    write_char(w, '[');
    for (size_t h = 0; h < H && w->status == WRITE_OK; h++) {
        if (h > 0)
            write_char(w, ',');
        put_rows(k, x + h * m * n, m, n);
    }
    write_char(w, ']');
}

/* The damped decomposition's members (docs/model.md section 6). */
static void put_damped_modes(struct write *w, const struct ph_damped *dd)
{
    if (dd->method == PH_DAMPING_MODAL)
        WRITE_LIT(w, ",\"damping_method\":\"modal\"");
    else
        WRITE_LIT(w, ",\"damping_method\":\"exact\"");
    WRITE_LIT(w, ",\"nonproportionality\":");
    write_real(w, dd->nonproportionality);
    WRITE_LIT(w, ",\"damped_modes\":[");
    for (size_t k = 0; k < dd->count && w->status == WRITE_OK; k++) {
        double complex l = dd->lambda[k];

        if (k > 0)
            write_char(w, ',');
        WRITE_LIT(w, "{\"eigenvalue\":[");
        write_real(w, creal(l));
        write_char(w, ',');
        write_real(w, cimag(l));
        WRITE_LIT(w, "],\"frequency_hz\":");
        write_real(w, cimag(l) / (2.0 * M_PI));
        WRITE_LIT(w, ",\"decay_rate\":");
        write_real(w, -creal(l));
        WRITE_LIT(w, ",\"damping_ratio\":");
        write_real(w, -creal(l) / cabs(l));
        write_char(w, '}');
    }
    write_char(w, ']');
}

/* The members shared by the vehicle and the compute documents, after the
 * opening brace. */
static void put_modal(struct write *w, const char *id,
                      const struct ph_modal *md)
{
    WRITE_LIT(w, "\"vehicle_id\":");
    write_cstring(w, id);
    WRITE_LIT(w, ",\"dofs\":");
    write_uint(w, md->n);
    WRITE_LIT(w, ",\"contacts\":");
    write_uint(w, md->m);
    WRITE_LIT(w, ",\"contact_positions\":");
    write_reals(w, md->l, md->m);
    WRITE_LIT(w, ",\"modes\":[");
    for (size_t j = 0; j < md->n && w->status == WRITE_OK; j++) {
        if (j > 0)
            write_char(w, ',');
        WRITE_LIT(w, "{\"frequency_hz\":");
        write_real(w, md->frequency_hz[j]);
        WRITE_LIT(w, ",\"modal_mass\":");
        write_real(w, md->modal_mass[j]);
        WRITE_LIT(w, ",\"modal_stiffness\":");
        write_real(w, md->modal_stiffness[j]);
        WRITE_LIT(w, ",\"scaling\":");
        write_reals(w, md->scaling + j * md->m, md->m);
        WRITE_LIT(w, ",\"shape\":");
        write_reals(w, md->shape + j * md->n, md->n);
        write_char(w, '}');
    }
    WRITE_LIT(w, "],\"lemma_residual\":");
    write_real(w, md->lemma_residual);
    if (md->statically_determinate)
        WRITE_LIT(w, ",\"statically_determinate\":true");
    else
        WRITE_LIT(w, ",\"statically_determinate\":false");
    if (md->static_forces != NULL) {
        WRITE_LIT(w, ",\"static_contact_forces\":");
        write_reals(w, md->static_forces, md->m);
    }
    if (md->damped != NULL)
        put_damped_modes(w, md->damped);
}

static void put_harmonic(struct ph_sink *k, const struct ph_harmonic *h,
                         size_t m)
{
    struct write *w = k->w;

    WRITE_LIT(w, "{\"frequency_hz\":");
    write_real(w, h->frequency_hz);
    if (h->damped) {
        WRITE_LIT(w, ",\"decay_rate\":");
        write_real(w, h->decay_rate);
        WRITE_LIT(w, ",\"damping_ratio\":");
        write_real(w, h->damping_ratio);
    }
    WRITE_LIT(w, ",\"modes\":[");
    for (size_t j = 0; j < h->nmodes; j++) {
        if (j > 0)
            write_char(w, ',');
        write_uint(w, h->first + j);
    }
    WRITE_LIT(w, "],\"gamma\":");
    write_real(w, h->gamma);
    WRITE_LIT(w, ",\"phi\":");
    if (h->has_phi)
        write_real(w, h->phi);
    else
        WRITE_LIT(w, "null");
    WRITE_LIT(w, ",\"alpha\":");
    if (h->alpha != NULL)
        sink_reals(k, h->alpha, m);
    else
        WRITE_LIT(w, "null");
    WRITE_LIT(w, ",\"coefficients\":");
    sink_reals(k, h->coefficients, m);
    WRITE_LIT(w, ",\"phase\":");
    sink_reals(k, h->phase, m);
    WRITE_LIT(w, ",\"envelope\":");
    sink_reals(k, h->envelope, m);
    write_char(w, '}');
}

static void put_curves(struct ph_sink *k, const struct ph_result *r)
{
    const struct ph_curves *c = &r->curves;
    struct write *w = k->w;

    write_char(w, '{');
    if (r->has_b_over_v) {
        WRITE_LIT(w, "\"b_over_v\":");
        sink_reals(k, c->b_over_v, c->nbv);
        WRITE_LIT(w, ",\"phi\":");
        if (c->phi != NULL)
            put_rows(k, c->phi, r->nharm, c->nbv);
        else
            WRITE_LIT(w, "null");
        WRITE_LIT(w, ",\"coefficients_vs_b_over_v\":");
        put_per_harmonic_contact(k, c->coef_bv, r->nharm, r->m, c->nbv);
    }
    if (r->has_speed) {
        if (r->has_b_over_v)
            write_char(w, ',');
        WRITE_LIT(w, "\"speed\":");
        sink_reals(k, c->speed, c->nspeed);
        WRITE_LIT(w, ",\"alpha\":");
        if (c->alpha != NULL)
            put_per_harmonic_contact(k, c->alpha, r->nharm, r->m, c->nspeed);
        else
            WRITE_LIT(w, "null");
        WRITE_LIT(w, ",\"coefficients_vs_speed\":");
        put_per_harmonic_contact(k, c->coef_speed, r->nharm, r->m, c->nspeed);
    }
    write_char(w, '}');
}

/* Bytes enough for most answers of res: 4 kB and the harmonics, and 25 for
 * each number of the curves (a sign, 17 digits, a point, "e-308" and a
 * comma).  A guess, not a bound: the buffer still grows when it is short,
 * and pages malloc maps but nobody writes cost nothing. */
#define NUMBER_BYTES 25
size_t codec_response_size_hint(const struct ph_result *res)
{
    const struct ph_curves *c = &res->curves;
    size_t n = 0, hm = res->nharm * res->m;

    if (res->has_b_over_v)
        n += c->nbv * (1 + res->nharm + hm);
    if (res->has_speed)
        n += c->nspeed * (1 + 2 * hm);
    if (res->has_reduction)
        n += res->reduction.kept * (res->m * 8 + 4) + 2 * res->m;
    return 4096 + res->nharm * (res->m + 1) * 8 * NUMBER_BYTES +
           n * NUMBER_BYTES + DTOA_BUFSIZE;
}

/* The modal members: the cached text when there is one (a stream borrows
 * it), else formatted. */
static void put_modal_or_text(struct ph_sink *k, const char *id,
                              const struct ph_modal *md, const char *text,
                              size_t text_len)
{
    if (text != NULL)
        sink_text(k, text, text_len);
    else
        put_modal(k->w, id, md);
}

char *codec_encode_modal(const char *id, const struct ph_modal *md, size_t *len)
{
    struct write w;

    if (!write_init(&w, 0, WRITE_UNBOUNDED))
        return NULL;
    put_modal(&w, id, md);
    return write_finish(&w, len);
}

/* ---- equivalent oscillators and the reduction for a bridge ----------- */

/* [first, first + 1, .., first + count - 1] */
static void put_index_run(struct write *w, size_t first, size_t count)
{
    write_char(w, '[');
    for (size_t j = 0; j < count; j++) {
        if (j > 0)
            write_char(w, ',');
        write_uint(w, first + j);
    }
    write_char(w, ']');
}

/* ,"equivalent_oscillators":[{"modes", "frequency_hz", "mass": [m],
 * "stiffness": [m]}] of the vehicle document, one per group of
 * numerically equal frequencies.  False when out of memory. */
static bool put_equivalents(struct write *w, const struct ph_modal *md)
{
    struct ph_equivalents e;

    if (reduction_equivalents(md, &e) != PH_OK)
        return false;
    WRITE_LIT(w, ",\"equivalent_oscillators\":[");
    for (size_t g = 0; g < e.count && w->status == WRITE_OK; g++) {
        if (g > 0)
            write_char(w, ',');
        WRITE_LIT(w, "{\"modes\":");
        put_index_run(w, e.first[g], e.nmodes[g]);
        WRITE_LIT(w, ",\"frequency_hz\":");
        write_real(w, e.frequency_hz[g]);
        WRITE_LIT(w, ",\"mass\":");
        write_reals(w, e.mass + g * e.m, e.m);
        WRITE_LIT(w, ",\"stiffness\":");
        write_reals(w, e.stiffness + g * e.m, e.m);
        write_char(w, '}');
    }
    write_char(w, ']');
    reduction_equivalents_free(&e);
    return true;
}

/* The reduction's object {...} (docs/api.md): the compute response's
 * "reduction", and each value's of a study. */
static void put_reduction_object(struct write *w, const struct ph_reduction *r)
{
    const struct ph_equivalents *e = &r->equivalents;
    bool first = true;

    WRITE_LIT(w, "{\"bridge_frequency_hz\":");
    write_real(w, r->query.bridge_frequency_hz);
    WRITE_LIT(w, ",\"band\":");
    write_real(w, r->query.band);
    WRITE_LIT(w, ",\"threshold\":");
    write_real(w, r->query.threshold);
    WRITE_LIT(w, ",\"modes\":[");
    for (size_t k = 0; k < r->kept; k++)
        for (size_t j = 0; j < r->groups_kept[k].nmodes; j++) {
            if (!first)
                write_char(w, ',');
            write_uint(w, r->groups_kept[k].mode + j);
            first = false;
        }
    WRITE_LIT(w, "],\"groups\":[");
    for (size_t k = 0; k < r->kept && w->status == WRITE_OK; k++) {
        const struct ph_kept_group *g = &r->groups_kept[k];

        if (k > 0)
            write_char(w, ',');
        WRITE_LIT(w, "{\"modes\":");
        put_index_run(w, g->mode, g->nmodes);
        WRITE_LIT(w, ",\"frequency_hz\":");
        write_real(w, g->frequency_hz);
        WRITE_LIT(w, ",\"share\":");
        write_real(w, g->share);
        if (g->band)
            WRITE_LIT(w, ",\"in_band\":true}");
        else
            WRITE_LIT(w, ",\"in_band\":false}");
    }
    WRITE_LIT(w, "],\"equivalent\":[");
    first = true;
    for (size_t k = 0; k < r->kept && w->status == WRITE_OK; k++) {
        const struct ph_kept_group *g = &r->groups_kept[k];
        size_t q = g->equivalent;

        for (size_t p = 0; p < r->m; p++) {
            if (!first)
                write_char(w, ',');
            first = false;
            WRITE_LIT(w, "{\"mode\":");
            write_uint(w, g->mode);
            WRITE_LIT(w, ",\"modes\":");
            put_index_run(w, e->first[q], e->nmodes[q]);
            WRITE_LIT(w, ",\"contact\":");
            write_uint(w, p);
            WRITE_LIT(w, ",\"frequency_hz\":");
            write_real(w, e->frequency_hz[q]);
            WRITE_LIT(w, ",\"mass\":");
            write_real(w, e->mass[q * r->m + p]);
            WRITE_LIT(w, ",\"stiffness\":");
            write_real(w, e->stiffness[q * r->m + p]);
            write_char(w, '}');
        }
    }
    WRITE_LIT(w, "],\"peak_share\":");
    write_reals(w, r->peak_share, r->m);
    WRITE_LIT(w, ",\"mean_square_share\":");
    write_reals(w, r->mean_square_share, r->m);
    write_char(w, '}');
}

/* ,"reduction":{...} of the compute response (docs/api.md). */
static void put_reduction(struct write *w, const struct ph_reduction *r)
{
    WRITE_LIT(w, ",\"reduction\":");
    put_reduction_object(w, r);
}

/* The compute response through k (codec_encode_response). */
static void put_response(struct ph_sink *k, const char *id,
                         const struct ph_modal *md, const char *modal_text,
                         size_t modal_len, const struct ph_result *res,
                         bool road_is_array, const char *cache)
{
    struct write *w = k->w;

    write_char(w, '{');
    put_modal_or_text(k, id, md, modal_text, modal_len);
    WRITE_LIT(w, ",\"speed\":");
    write_real(w, res->speed);
    WRITE_LIT(w, ",\"reference_time\":");
    write_real(w, res->reference_time);
    WRITE_LIT(w, ",\"harmonics\":[");
    for (size_t h = 0; h < res->nharm && w->status == WRITE_OK; h++) {
        if (h > 0)
            write_char(w, ',');
        put_harmonic(k, &res->harmonics[h], res->m);
    }
    WRITE_LIT(w, "],\"peak_bound\":");
    sink_reals(k, res->peak_bound, res->m);
    WRITE_LIT(w, ",\"rms\":");
    sink_reals(k, res->rms, res->m);
    if (res->has_reduction)
        put_reduction(w, &res->reduction);
    put_warnings(w, &res->warnings, road_is_array);
    if (res->has_b_over_v || res->has_speed) {
        WRITE_LIT(w, ",\"curves\":");
        put_curves(k, res);
    }
    if (cache != NULL) {
        WRITE_LIT(w, ",\"cache\":");
        write_cstring(w, cache);
    }
    write_char(w, '}');
}

char *codec_encode_response(const char *id, const struct ph_modal *md,
                            const char *modal_text, size_t modal_len,
                            const struct ph_result *res, bool road_is_array,
                            const char *cache, size_t *len)
{
    struct write w;
    struct ph_sink k = sink_buffer(&w);

    /* The curves dominate a large answer: room for all of them at once
     * (DTOA_BUFSIZE a number) spares the doubling reallocations, which
     * copied and page-faulted a 400 kB answer several times over. */
    write_init(&w, 0, WRITE_UNBOUNDED);
    if (!write_room(&w, codec_response_size_hint(res)))
        return NULL;
    put_response(&k, id, md, modal_text, modal_len, res, road_is_array, cache);
    return write_finish(&w, len);
}

struct ph_stream *codec_stream_response(const char *id,
                                        const struct ph_modal *md,
                                        const char *modal_text,
                                        size_t modal_len, struct ph_result *res,
                                        bool road_is_array, const char *cache)
{
    struct ph_sink k;
    struct ph_stream *s = stream_begin(&k);

    if (s == NULL) {
        coefficients_free(res);
        return NULL;
    }
    put_response(&k, id, md, modal_text, modal_len, stream_own_result(s, res),
                 road_is_array, cache);
    return stream_end(&k);
}

size_t codec_simulate_size_hint(const struct ph_sim_result *res)
{
    return 1024 + res->samples * (res->m + 1) * NUMBER_BYTES;
}

/* The simulate response through k (codec_encode_simulate). */
static void put_simulate(struct ph_sink *k, const char *id,
                         const struct ph_sim_result *res,
                         const struct ph_sim_query *q, bool road_is_array,
                         const char *cache)
{
    struct write *w = k->w;
    size_t N = res->samples, m = res->m;

    WRITE_LIT(w, "{\"vehicle_id\":");
    write_cstring(w, id);
    WRITE_LIT(w, ",\"contacts\":");
    write_uint(w, m);
    WRITE_LIT(w, ",\"speed\":");
    write_real(w, res->speed);
    WRITE_LIT(w, ",\"duration\":");
    write_real(w, q->duration);
    WRITE_LIT(w, ",\"sample_rate\":");
    write_real(w, q->sample_rate);
    WRITE_LIT(w, ",\"reference_time\":");
    write_real(w, res->reference_time);
    WRITE_LIT(w, ",\"time\":");
    sink_reals(k, res->time, N);
    if (res->total_loads)
        WRITE_LIT(w, ",\"loads\":\"total\"");
    else
        WRITE_LIT(w, ",\"loads\":\"dynamic\"");
    WRITE_LIT(w, ",\"contact_forces\":");
    put_rows(k, res->force, m, N);
    WRITE_LIT(w, ",\"peak_force\":");
    sink_reals(k, res->peak_force, m);
    WRITE_LIT(w, ",\"peak_time\":");
    sink_reals(k, res->peak_time, m);
    if (res->static_forces != NULL) {
        WRITE_LIT(w, ",\"static_contact_forces\":");
        sink_reals(k, res->static_forces, m);
    }
    if (res->min_total_load != NULL) {
        WRITE_LIT(w, ",\"min_total_load\":");
        sink_reals(k, res->min_total_load, m);
    }
    if (res->dynamic_load_coefficient != NULL) {
        WRITE_LIT(w, ",\"dynamic_load_coefficient\":");
        sink_reals(k, res->dynamic_load_coefficient, m);
    }
    put_warnings(w, &res->warnings, road_is_array);
    if (cache != NULL) {
        WRITE_LIT(w, ",\"cache\":");
        write_cstring(w, cache);
    }
    write_char(w, '}');
}

char *codec_encode_simulate(const char *id, const struct ph_sim_result *res,
                            const struct ph_sim_query *q, bool road_is_array,
                            const char *cache, size_t *len)
{
    struct write w;
    struct ph_sink k = sink_buffer(&w);

    /* A large answer (up to a million numbers): room for all at once. */
    write_init(&w, 0, WRITE_UNBOUNDED);
    if (!write_room(&w, codec_simulate_size_hint(res)))
        return NULL;
    put_simulate(&k, id, res, q, road_is_array, cache);
    return write_finish(&w, len);
}

struct ph_stream *codec_stream_simulate(const char *id,
                                        struct ph_sim_result *res,
                                        const struct ph_sim_query *q,
                                        bool road_is_array, const char *cache)
{
    struct ph_sink k;
    struct ph_stream *s = stream_begin(&k);

    if (s == NULL) {
        simulate_free(res);
        return NULL;
    }
    put_simulate(&k, id, stream_own_sim(s, res), q, road_is_array, cache);
    return stream_end(&k);
}

char *codec_encode_vehicle(const char *id, const struct ph_modal *md,
                           const char *modal_text, size_t modal_len,
                           size_t *len)
{
    struct write w;
    struct ph_sink k = sink_buffer(&w);

    if (!write_init(&w, 0, WRITE_UNBOUNDED))
        return NULL;
    write_char(&w, '{');
    put_modal_or_text(&k, id, md, modal_text, modal_len);
    if (!put_equivalents(&w, md)) {
        write_free(&w);
        return NULL;
    }
    write_char(&w, '}');
    return write_finish(&w, len);
}

/* ---- the bridge answer (POST /bridges, potholed bridge) ---------------- */

void codec_bridge_answer_free(struct ph_bridge_answer *a)
{
    bridge_free(&a->run);
    coefficients_free(&a->coef);
    for (size_t k = 0; k < 2; k++) {
        struct ph_bridge_curve *c = k == 0 ? &a->speed : &a->start;

        free(c->values);
        free(c->di[0]);
        free(c->di[1]);
    }
    memset(a, 0, sizeof(*a));
}

static const char *const INTERACTION[2] = {"uncoupled", "coupled"};

/* Whether a warning of the coefficients belongs in the bridge answer too:
 * the lift-off ones, which say where the linear model stops holding (the
 * others the crossing's own list already has). */
static bool lift_off(const struct ph_warning *x)
{
    return x->code == PH_W_LIFT_OFF_AFTER || x->code == PH_W_LIFT_OFF_DURING ||
           x->code == PH_W_LIFT_OFF;
}

static void put_bridge_warnings(struct write *w,
                                const struct ph_bridge_answer *a,
                                bool road_is_array)
{
    const struct ph_warnings *ws = &a->run.warnings, *cw = &a->coef.warnings;
    bool first = true;

    WRITE_LIT(w, ",\"warnings\":[");
    for (size_t k = 0; k < ws->count && w->status == WRITE_OK; k++) {
        if (!first)
            write_char(w, ',');
        put_warning(w, &ws->items[k], road_is_array);
        first = false;
    }
    for (size_t k = 0; k < cw->count && w->status == WRITE_OK; k++) {
        if (!lift_off(&cw->items[k]))
            continue;
        if (!first)
            write_char(w, ',');
        put_warning(w, &cw->items[k], road_is_array);
        first = false;
    }
    write_char(w, ']');
}

/* One interaction's object: the peak, the static peak, DI, the smooth
 * road's, and the histories when they were asked. */
static void put_interaction(struct ph_sink *k, const struct ph_bridge_result *r,
                            size_t i)
{
    const struct ph_bridge_response *x = &r->resp[i];
    struct write *w = k->w;

    WRITE_LIT(w, "{\"midspan_deflection\":");
    write_real(w, x->midspan_deflection);
    WRITE_LIT(w, ",\"static_midspan_deflection\":");
    write_real(w, x->static_midspan_deflection);
    WRITE_LIT(w, ",\"dynamic_increment\":");
    write_real(w, x->dynamic_increment);
    WRITE_LIT(w, ",\"peak_time\":");
    write_real(w, x->peak_time);
    WRITE_LIT(w, ",\"smooth_road\":{\"midspan_deflection\":");
    write_real(w, x->smooth_midspan_deflection);
    WRITE_LIT(w, ",\"dynamic_increment\":");
    write_real(w, x->smooth_dynamic_increment);
    write_char(w, '}');
    if (i == 1) {
        WRITE_LIT(w, ",\"steps\":");
        write_uint(w, x->steps);
    }
    if (r->time != NULL && x->midspan != NULL) {
        WRITE_LIT(w, ",\"time\":");
        sink_reals(k, r->time, r->samples);
        WRITE_LIT(w, ",\"quasi_static\":");
        sink_reals(k, r->quasi_static, r->samples);
        WRITE_LIT(w, ",\"midspan\":");
        sink_reals(k, x->midspan, r->samples);
    }
    write_char(w, '}');
}

/* "resonances": per bridge mode n, the vehicle harmonics h with
 * |f_h - f_n| <= band f_n, their frequencies and coefficients C_hp at the
 * request's speed (for a damped vehicle the decaying modes'). */
static void put_resonances(struct write *w, const struct ph_bridge_answer *a)
{
    const struct ph_bridge_result *r = &a->run;
    const struct ph_result *c = &a->coef;

    WRITE_LIT(w, ",\"resonances\":[");
    for (size_t n = 0; n < r->modes && w->status == WRITE_OK; n++) {
        double fn = r->frequencies_hz[n];
        bool first = true;

        if (n > 0)
            write_char(w, ',');
        WRITE_LIT(w, "{\"mode\":");
        write_uint(w, n + 1);
        WRITE_LIT(w, ",\"frequency_hz\":");
        write_real(w, fn);
        WRITE_LIT(w, ",\"harmonics\":[");
        for (size_t h = 0; h < c->nharm; h++) {
            const struct ph_harmonic *hm = &c->harmonics[h];

            if (!(fabs(hm->frequency_hz - fn) <= a->bridge.band * fn))
                continue;
            if (!first)
                write_char(w, ',');
            first = false;
            WRITE_LIT(w, "{\"harmonic\":");
            write_uint(w, h);
            WRITE_LIT(w, ",\"frequency_hz\":");
            write_real(w, hm->frequency_hz);
            if (hm->damped) {
                WRITE_LIT(w, ",\"decay_rate\":");
                write_real(w, hm->decay_rate);
                WRITE_LIT(w, ",\"damping_ratio\":");
                write_real(w, hm->damping_ratio);
            }
            WRITE_LIT(w, ",\"coefficients\":");
            write_reals(w, hm->coefficients, c->m);
            write_char(w, '}');
        }
        WRITE_LIT(w, "]}");
    }
    write_char(w, ']');
}

static void put_bridge_curve(struct ph_sink *k,
                             const struct ph_bridge_answer *a,
                             const struct ph_bridge_curve *c)
{
    struct write *w = k->w;

    WRITE_LIT(w, "{\"values\":");
    sink_reals(k, c->values, c->points);
    for (size_t i = 0; i < 2; i++)
        if (a->run.has[i]) {
            write_char(w, ',');
            write_cstring(w, INTERACTION[i]);
            write_char(w, ':');
            sink_reals(k, c->di[i], c->points);
        }
    write_char(w, '}');
}

/* The bridge response through k (codec_encode_bridge). */
static void put_bridge(struct ph_sink *k, const char *id,
                       const struct ph_modal *md,
                       const struct ph_bridge_answer *a, bool road_is_array,
                       const char *cache)
{
    const struct ph_bridge_result *r = &a->run;
    struct write *w = k->w;

    WRITE_LIT(w, "{\"vehicle_id\":");
    write_cstring(w, id);
    WRITE_LIT(w, ",\"contacts\":");
    write_uint(w, md->m);
    WRITE_LIT(w, ",\"speed\":");
    write_real(w, r->speed);
    WRITE_LIT(w, ",\"static_contact_forces\":");
    write_reals(w, md->static_forces, md->m);
    put_bridge_warnings(w, a, road_is_array);
    WRITE_LIT(w, ",\"bridge\":{\"flexural_rigidity\":");
    write_real(w, a->bridge.flexural_rigidity);
    WRITE_LIT(w, ",\"frequencies_hz\":");
    write_reals(w, r->frequencies_hz, r->modes);
    WRITE_LIT(w, ",\"t_start\":");
    write_real(w, r->t_start);
    WRITE_LIT(w, ",\"t_end\":");
    write_real(w, r->t_end);
    WRITE_LIT(w, ",\"samples\":");
    write_uint(w, r->samples);
    for (size_t i = 0; i < 2; i++)
        if (r->has[i]) {
            write_char(w, ',');
            write_cstring(w, INTERACTION[i]);
            write_char(w, ':');
            put_interaction(k, r, i);
        }
    put_resonances(w, a);
    if (a->want_speed || a->want_start) {
        WRITE_LIT(w, ",\"curves\":{");
        if (a->want_speed) {
            WRITE_LIT(w, "\"speed\":");
            put_bridge_curve(k, a, &a->speed);
        }
        if (a->want_start) {
            if (a->want_speed)
                write_char(w, ',');
            WRITE_LIT(w, "\"start\":");
            put_bridge_curve(k, a, &a->start);
        }
        write_char(w, '}');
    }
    write_char(w, '}');
    if (cache != NULL) {
        WRITE_LIT(w, ",\"cache\":");
        write_cstring(w, cache);
    }
    write_char(w, '}');
}

size_t codec_bridge_size_hint(const struct ph_bridge_answer *a)
{
    const struct ph_bridge_result *r = &a->run;
    size_t n = 0;

    for (size_t i = 0; i < 2; i++)
        if (r->has[i] && r->resp[i].midspan != NULL)
            n += 3 * r->samples;
    n += 3 * (a->speed.points + a->start.points);
    return 4096 + r->modes * (a->coef.m + 2) * 4 * NUMBER_BYTES +
           n * NUMBER_BYTES;
}

char *codec_encode_bridge(const char *id, const struct ph_modal *md,
                          const struct ph_bridge_answer *a, bool road_is_array,
                          const char *cache, size_t *len)
{
    struct write w;
    struct ph_sink k = sink_buffer(&w);

    write_init(&w, 0, WRITE_UNBOUNDED);
    if (!write_room(&w, codec_bridge_size_hint(a)))
        return NULL;
    put_bridge(&k, id, md, a, road_is_array, cache);
    return write_finish(&w, len);
}

struct ph_stream *codec_stream_bridge(const char *id, const struct ph_modal *md,
                                      struct ph_bridge_answer *a,
                                      bool road_is_array, const char *cache)
{
    struct ph_sink k;
    struct ph_stream *s = stream_begin(&k);

    if (s == NULL) {
        codec_bridge_answer_free(a);
        return NULL;
    }
    put_bridge(&k, id, md, stream_own_bridge(s, a), road_is_array, cache);
    return stream_end(&k);
}

/* ---- the study answer (POST /studies, potholed study) ---------------- */

void codec_study_answer_free(struct ph_study_answer *a)
{
    for (size_t k = 0; a->at != NULL && a->req != NULL && k < a->req->count;
         k++) {
        struct ph_study_value *x = &a->at[k];

        free(x->frequency_hz);
        free(x->group);
        free(x->coefficients);
        free(x->static_forces);
        coefficients_free(&x->res);
    }
    free(a->at);
    memset(a, 0, sizeof(*a));
}

/* ,"key":[f(value 0), f(value 1), ...] for the member of each value that
 * which (0 ...) names. */
static void put_study_member(struct write *w, const char *key,
                             const struct ph_study_answer *a, int which)
{
    const size_t m = a->m;

    write_char(w, ',');
    write_cstring(w, key);
    WRITE_LIT(w, ":[");
    for (size_t k = 0; k < a->req->count && w->status == WRITE_OK; k++) {
        const struct ph_study_value *x = &a->at[k];

        if (k > 0)
            write_char(w, ',');
        switch (which) {
        case 0:
            write_reals(w, x->frequency_hz, x->modes);
            break;
        case 1:
            write_char(w, '[');
            for (size_t j = 0; j < x->modes; j++) {
                if (j > 0)
                    write_char(w, ',');
                write_uint(w, x->group[j]);
            }
            write_char(w, ']');
            break;
        case 2:
            write_char(w, '[');
            for (size_t j = 0; j < x->modes; j++) {
                if (j > 0)
                    write_char(w, ',');
                write_reals(w, x->coefficients + j * m, m);
            }
            write_char(w, ']');
            break;
        case 3:
            write_reals(w, x->res.peak_bound, m);
            break;
        case 4:
            write_reals(w, x->res.rms, m);
            break;
        case 5:
            if (x->static_forces != NULL)
                write_reals(w, x->static_forces, m);
            else
                WRITE_LIT(w, "null");
            break;
        case 6:
            write_cstring(w, x->vehicle_id);
            break;
        case 7:
            WRITE_LIT(w, "[");
            for (size_t i = 0; i < x->res.warnings.count; i++) {
                if (i > 0)
                    write_char(w, ',');
                put_warning(w, &x->res.warnings.items[i],
                            a->req->road_is_array);
            }
            write_char(w, ']');
            break;
        case 9:
            if (x->res.has_reduction)
                put_reduction_object(w, &x->res.reduction);
            else
                WRITE_LIT(w, "null");
            break;
        default:
            write_cstring(w, x->cache != NULL ? x->cache : "");
            break;
        }
    }
    write_char(w, ']');
}

char *codec_encode_study(const struct ph_study_answer *a, size_t *len)
{
    const struct ph_study_request *r = a->req;
    size_t modes = r->count > 0 ? a->at[0].modes : 0;
    struct write w;

    write_init(&w, 0, WRITE_UNBOUNDED);
    if (!write_room(&w,
                    4096 + r->count * (modes + 4) * (a->m + 1) * NUMBER_BYTES))
        return NULL;
    WRITE_LIT(&w, "{\"pointers\":[");
    for (size_t i = 0; i < r->npointers; i++) {
        if (i > 0)
            write_char(&w, ',');
        write_cstring(&w, r->pointers[i]);
    }
    WRITE_LIT(&w, "],\"values\":");
    write_reals(&w, r->values, r->count);
    WRITE_LIT(&w, ",\"contacts\":");
    write_uint(&w, a->m);
    WRITE_LIT(&w, ",\"speed\":");
    write_real(&w, r->req.query.speed);
    put_study_member(&w, "vehicle_ids", a, 6);
    put_study_member(&w, "frequencies_hz", a, 0);
    put_study_member(&w, "groups", a, 1);
    put_study_member(&w, "mode_coefficients", a, 2);
    put_study_member(&w, "peak_bound", a, 3);
    put_study_member(&w, "rms", a, 4);
    put_study_member(&w, "static_contact_forces", a, 5);
    put_study_member(&w, "warnings", a, 7);
    if (r->req.reduction.want)
        put_study_member(&w, "reduction", a, 9);
    if (r->count > 0 && a->at[0].cache != NULL)
        put_study_member(&w, "cache", a, 8);
    write_char(&w, '}');
    return write_finish(&w, len);
}

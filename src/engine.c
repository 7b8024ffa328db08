/*
 * engine: glue between the decoded request and the numerical modules.  It
 * holds no state; the daemon puts its cache between engine_decompose and
 * engine_compute.
 */
#include "potholed/engine.h"

#include <math.h>
#include <string.h>

/*
 * max_work bounds the CPU time of one request.  A complex exponential
 * costs about 20 ns, but 90 ns when its phase is past 1e8 rad (glibc's
 * slow argument reduction), which a stiff, light vehicle at the slowest
 * speed reaches for every one; at 5e6 the costliest request the other
 * defaults admit takes about half a second of one core (README "Hostile
 * clients"; 5e7 took four).
 */
void engine_default_limits(struct ph_limits *lim)
{
    lim->max_dofs = 200;
    lim->max_contacts = 64;
    lim->max_points = 100000;
    lim->max_profile_points = 100000;
    lim->max_irregularities = 1000;
    lim->max_curve_values = 2e6;
    lim->max_work = 5e6;
}

void engine_request_free(struct ph_request *req)
{
    vehicle_free(&req->vehicle);
    irregularity_road_free(&req->road);
    memset(req, 0, sizeof(*req));
}

static bool all_finite(const double *a, size_t count)
{
    for (size_t i = 0; i < count; i++)
        if (!isfinite(a[i]))
            return false;
    return true;
}

/*
 * The ranges the decoder enforces keep every product finite for any
 * physical vehicle; these checks catch a combination of extremes that still
 * overflows, which is the client's input, not a fault of the service.
 */
static bool modal_finite(const struct ph_modal *md)
{
    size_t n = md->n, m = md->m;

    return all_finite(md->omega, n) && all_finite(md->modal_mass, n) &&
           all_finite(md->modal_stiffness, n) && all_finite(md->shape, n * n) &&
           all_finite(md->scaling, n * m) && all_finite(md->ak, n * m) &&
           isfinite(md->lemma_residual) &&
           (md->static_forces == NULL || all_finite(md->static_forces, m));
}

static bool result_finite(const struct ph_result *r)
{
    size_t m = r->m, H = r->nharm;
    const struct ph_curves *c = &r->curves;

    if (!isfinite(r->reference_time) || !all_finite(r->peak_bound, m) ||
        !all_finite(r->rms, m))
        return false;
    for (size_t h = 0; h < H; h++) {
        const struct ph_harmonic *hm = &r->harmonics[h];

        if (!isfinite(hm->gamma) || (hm->has_phi && !isfinite(hm->phi)) ||
            (hm->alpha && !all_finite(hm->alpha, m)) ||
            !all_finite(hm->coefficients, m) || !all_finite(hm->phase, m) ||
            !all_finite(hm->envelope, m))
            return false;
    }
    if (r->has_b_over_v && (!all_finite(c->phi, H * c->nbv) ||
                            !all_finite(c->coef_bv, H * m * c->nbv)))
        return false;
    if (r->has_speed &&
        ((c->alpha && !all_finite(c->alpha, H * m * c->nspeed)) ||
         !all_finite(c->coef_speed, H * m * c->nspeed)))
        return false;
    return true;
}

static ph_status overflow(struct ph_problem *pb)
{
    return error_fail(pb, PH_E_LIMIT, "",
                      "the result overflows double precision: the "
                      "magnitudes of the request are out of range");
}

ph_status engine_validate_decompose(const struct ph_vehicle *v,
                                    struct ph_modal *md, struct ph_problem *pb)
{
    ph_status st;

    memset(md, 0, sizeof(*md));
    st = vehicle_validate(v, pb);
    if (st != PH_OK)
        return st;
    st = modal_decompose(v, md, pb);
    if (st != PH_OK)
        return st;
    if (!modal_finite(md)) {
        modal_free(md);
        return overflow(pb);
    }
    return PH_OK;
}

ph_status engine_decompose(const struct ph_vehicle *v,
                           char id[PH_VEHICLE_ID_LEN + 1], struct ph_modal *md,
                           struct ph_problem *pb)
{
    char tmp[PH_VEHICLE_ID_LEN + 1];
    ph_status st;

    memset(md, 0, sizeof(*md));
    if (hash_vehicle(v, tmp) != PH_OK)
        return error_fail(pb, PH_E_INTERNAL, NULL, "hashing failed");
    st = engine_validate_decompose(v, md, pb);
    if (st == PH_OK)
        memcpy(id, tmp, sizeof(tmp));
    return st;
}

ph_status engine_check_cost(size_t n, size_t m, const struct ph_request *req,
                            const struct ph_limits *lim, struct ph_problem *pb)
{
    const struct ph_query *q = &req->query;
    double H = (double)n, values = 0.0, work;

    /* At most n harmonics: the bound holds whatever the grouping. */
    if (q->want_b_over_v)
        values += (double)q->b_over_v.points * (1.0 + H + H * (double)m);
    if (q->want_speed)
        values += (double)q->speeds.points * (1.0 + 2.0 * H * (double)m);
    if (values > lim->max_curve_values)
        return error_fail(pb, PH_E_LIMIT, "/curves",
                          "the curves would hold up to %.0f numbers for %zu "
                          "modes and %zu contacts; the limit is %.0f: ask "
                          "for fewer points",
                          values, n, m, lim->max_curve_values);
    work = coefficients_cost(n, m, &req->road, q);
    if (work > lim->max_work)
        return error_fail(pb, PH_E_LIMIT, "",
                          "the request would cost about %.3g complex "
                          "exponentials; the limit is %.3g: ask for fewer "
                          "curve points or a shorter profile",
                          work, lim->max_work);
    return PH_OK;
}

ph_status engine_compute(const struct ph_modal *md,
                         const struct ph_request *req,
                         const struct ph_limits *lim, struct ph_result *out,
                         struct ph_problem *pb)
{
    ph_status st = engine_check_cost(md->n, md->m, req, lim, pb);

    memset(out, 0, sizeof(*out));
    if (st != PH_OK)
        return st;
    st = coefficients_compute(md, &req->road, &req->query, out, pb);
    if (st == PH_OK && !result_finite(out)) {
        coefficients_free(out);
        return overflow(pb);
    }
    return st;
}

/*
 * test_paper: the paper's values (tests/data/paper.json, a copy of
 * ../shared/reference/paper.json): the published ones to the digits the
 * paper prints, the ones computed under docs/model.md to 1e-9 relative, through
 * the whole path a request takes (codec, engine, codec).
 */
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "pipeline/pipeline.h"

/* Half a unit of the last non-zero digit printed: 2.05 -> 0.005,
 * 34040 -> 5, 35300 -> 50. */
static double printed_half_unit(double x)
{
    char s[64], *dot;
    size_t len;

    snprintf(s, sizeof(s), "%.10f", fabs(x));
    len = strlen(s);
    while (len > 0 && s[len - 1] == '0')
        s[--len] = '\0';
    dot = strchr(s, '.');
    if (dot != NULL && dot[1] != '\0')
        return 0.5 * pow(10.0, -(double)strlen(dot + 1));
    if (dot != NULL)
        *dot = '\0';
    len = strlen(s);
    {
        size_t zeros = 0;

        while (zeros < len && s[len - 1 - zeros] == '0')
            zeros++;
        return 0.5 * pow(10.0, (double)zeros);
    }
}

static void expect_printed(double got, double published, const char *what)
{
    double tol = printed_half_unit(published);

    /* 1e-12 of slack for the binary form of the printed decimal. */
    cr_expect_leq(fabs(got - published), tol * (1 + 1e-12),
                  "%s: %.10g does not round to the published %.10g", what, got,
                  published);
}

/* Builds, decodes and runs the request of one paper point. */
struct run {
    struct ph_request req;
    struct ph_modal md;
    struct ph_result res;
    char id[PH_VEHICLE_ID_LEN + 1];
    json_t *doc; /* the encoded response, parsed back */
};

static void run_point(json_t *vehicle, json_t *irregularity, double speed,
                      struct run *r)
{
    struct ph_problem pb;
    struct ph_limits lim;
    json_t *q = json_object();
    char *s, *out;
    size_t outlen;
    json_error_t err;

    error_problem_init(&pb);
    engine_default_limits(&lim);
    json_object_set(q, "vehicle", vehicle);
    json_object_set(q, "irregularity", irregularity);
    json_object_set_new(q, "speed", json_real(speed));
    s = json_dumps(q, JSON_REAL_PRECISION(17));
    json_decref(q);
    cr_assert_eq(codec_decode_request(s, strlen(s), &lim, false, &r->req, &pb),
                 PH_OK, "%s", pb.detail);
    free(s);
    cr_assert_eq(pipeline_decompose(&r->req.vehicle, r->id, &r->md, &pb), PH_OK,
                 "%s", pb.detail);
    cr_assert_eq(engine_compute(&r->md, &r->req, &lim, &r->res, &pb), PH_OK,
                 "%s", pb.detail);
    out = codec_encode_response(r->id, &r->md, NULL, 0, &r->res, false, NULL,
                                &outlen);
    cr_assert_not_null(out);
    r->doc = json_loadb(out, outlen, 0, &err);
    cr_assert_not_null(r->doc, "%s", err.text);
    free(out);
}

static void run_free(struct run *r)
{
    json_decref(r->doc);
    coefficients_free(&r->res);
    modal_free(&r->md);
    engine_request_free(&r->req);
}

static double num_at(json_t *arr, size_t i)
{
    return json_number_value(json_array_get(arr, i));
}

Test(paper, published_values)
{
    json_t *paper = fx_paper(), *cases = json_object_get(paper, "cases");
    size_t ncase = json_array_size(cases);

    cr_assert_eq(ncase, 3);
    for (size_t c = 0; c < ncase; c++) {
        json_t *cs = json_array_get(cases, c);
        json_t *pub = json_object_get(cs, "published");
        json_t *pt = json_array_get(
            json_object_get(json_object_get(cs, "computed"), "points"), 0);
        json_t *freq = json_object_get(pub, "frequency_hz");
        json_t *mass = json_object_get(pub, "modal_mass");
        json_t *scal = json_object_get(pub, "scaling_abs");
        const char *name = json_string_value(json_object_get(cs, "name"));
        struct run r;
        char what[256];

        run_point(json_object_get(cs, "vehicle"),
                  json_object_get(pt, "irregularity"),
                  json_number_value(json_object_get(pt, "speed")), &r);
        cr_assert_eq(r.md.n, json_array_size(freq), "%s", name);
        for (size_t j = 0; j < r.md.n; j++) {
            snprintf(what, sizeof(what), "%s: frequency of mode %zu", name, j);
            expect_printed(r.md.frequency_hz[j], num_at(freq, j), what);
            if (mass != NULL) {
                snprintf(what, sizeof(what), "%s: modal mass of mode %zu", name,
                         j);
                expect_printed(r.md.modal_mass[j], num_at(mass, j), what);
            }
            for (size_t p = 0; p < r.md.m; p++) {
                snprintf(what, sizeof(what), "%s: |a| of mode %zu contact %zu",
                         name, j, p);
                expect_printed(fabs(r.md.scaling[j * r.md.m + p]),
                               num_at(json_array_get(scal, j), p), what);
            }
        }
        run_free(&r);
    }
    json_decref(paper);
}

/* Section 4 of the paper: halving k_s raises the axle-hop peak by about
 * 15 % at b = 1.2 m, v = 20 m/s, although its frequency falls. */
Test(paper, air_suspension_raises_the_axle_hop_force)
{
    json_t *paper = fx_paper(), *cases = json_object_get(paper, "cases");
    struct run steel, air;
    json_t *pt0 = json_array_get(
        json_object_get(json_object_get(json_array_get(cases, 0), "computed"),
                        "points"),
        0);

    run_point(json_object_get(json_array_get(cases, 0), "vehicle"),
              json_object_get(pt0, "irregularity"), 20.0, &steel);
    run_point(json_object_get(json_array_get(cases, 1), "vehicle"),
              json_object_get(pt0, "irregularity"), 20.0, &air);
    {
        double ratio = air.res.harmonics[1].coefficients[0] /
                       steel.res.harmonics[1].coefficients[0];

        /* "about 15 %": the computed ratio is 1.152. */
        cr_expect(ratio > 1.14 && ratio < 1.16, "ratio %g", ratio);
        cr_expect_lt(air.md.frequency_hz[1], steel.md.frequency_hz[1]);
    }
    run_free(&steel);
    run_free(&air);
    json_decref(paper);
}

Test(paper, computed_values)
{
    json_t *paper = fx_paper(), *cases = json_object_get(paper, "cases");

    for (size_t c = 0; c < json_array_size(cases); c++) {
        json_t *cs = json_array_get(cases, c);
        json_t *comp = json_object_get(cs, "computed");
        json_t *modes = json_object_get(comp, "modes");
        json_t *points = json_object_get(comp, "points");
        const char *name = json_string_value(json_object_get(cs, "name"));

        for (size_t k = 0; k < json_array_size(points); k++) {
            json_t *pt = json_array_get(points, k);
            json_t *eh = json_object_get(pt, "harmonics");
            json_t *gm, *gh;
            struct run r;
            double cmax = 0.0;

            run_point(json_object_get(cs, "vehicle"),
                      json_object_get(pt, "irregularity"),
                      json_number_value(json_object_get(pt, "speed")), &r);
            gm = json_object_get(r.doc, "modes");
            gh = json_object_get(r.doc, "harmonics");
            cr_assert_eq(json_array_size(gm), json_array_size(json_object_get(
                                                  modes, "frequency_hz")));
            for (size_t j = 0; j < json_array_size(gm); j++) {
                json_t *m = json_array_get(gm, j);
                json_t *esc =
                    json_array_get(json_object_get(modes, "scaling"), j);
                double smax = 0.0;
                static const char *keys[] = {"frequency_hz", "modal_mass",
                                             "modal_stiffness"};

                for (int q = 0; q < 3; q++)
                    cr_expect_leq(
                        fx_rel(json_number_value(json_object_get(m, keys[q])),
                               num_at(json_object_get(modes, keys[q]), j)),
                        1e-9, "%s: mode %zu %s", name, j, keys[q]);
                for (size_t p = 0; p < json_array_size(esc); p++)
                    smax = fmax(smax, fabs(num_at(esc, p)));
                for (size_t p = 0; p < json_array_size(esc); p++)
                    /* Relative to the mode's largest entry: the sign
                     * convention of docs/model.md section 2 must match too. */
                    cr_expect_leq(
                        fabs(num_at(json_object_get(m, "scaling"), p) -
                             num_at(esc, p)),
                        1e-9 * smax, "%s: mode %zu scaling %zu", name, j, p);
            }
            cr_assert_eq(json_array_size(gh), json_array_size(eh), "%s", name);
            for (size_t h = 0; h < json_array_size(eh); h++) {
                json_t *e =
                    json_object_get(json_array_get(eh, h), "coefficients");

                for (size_t p = 0; p < json_array_size(e); p++)
                    cmax = fmax(cmax, num_at(e, p));
            }
            for (size_t h = 0; h < json_array_size(eh); h++) {
                json_t *e = json_array_get(eh, h), *g = json_array_get(gh, h);
                static const char *keys[] = {"coefficients", "envelope"};

                cr_expect_leq(
                    fx_rel(
                        json_number_value(json_object_get(g, "frequency_hz")),
                        json_number_value(json_object_get(e, "frequency_hz"))),
                    1e-9);
                cr_expect(json_equal(json_object_get(g, "modes"),
                                     json_object_get(e, "modes")),
                          "%s: harmonic %zu groups other modes", name, h);
                for (int q = 0; q < 2; q++) {
                    json_t *ev = json_object_get(e, keys[q]);
                    json_t *gv = json_object_get(g, keys[q]);

                    cr_assert_eq(json_array_size(gv), json_array_size(ev));
                    for (size_t p = 0; p < json_array_size(ev); p++)
                        /* 1e-9 of the point's largest coefficient, as
                         * check-paper.py. */
                        cr_expect_leq(fabs(num_at(gv, p) - num_at(ev, p)),
                                      1e-9 * cmax,
                                      "%s: point %zu harmonic "
                                      "%zu %s[%zu]",
                                      name, k, h, keys[q], p);
                }
            }
            run_free(&r);
        }
    }
    json_decref(paper);
}

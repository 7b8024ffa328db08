/*
 * test_cli_bridge: `potholed bridge [FILE|-]` end to end: the example of
 * MATH.md section 8 (row 1) from a file and from stdin, the same answer
 * both ways and the measured dynamic increments; the CSV table; and a
 * refused document's problem on stderr with exit status 2.
 */
#include <criterion/criterion.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "fixtures.h"

#ifndef POTHOLED_BIN
#error "POTHOLED_BIN must name the potholed binary under test"
#endif

static double di(const json_t *doc, const char *which, bool smooth)
{
    json_t *o = json_object_get(json_object_get(doc, "bridge"), which);

    if (smooth)
        o = json_object_get(o, "smooth_road");
    cr_assert_not_null(o, "no %s", which);
    return json_number_value(json_object_get(o, "dynamic_increment"));
}

Test(cli_bridge, the_example_from_a_file_and_from_stdin, .timeout = 300)
{
    int st;
    char *file =
        fx_run(POTHOLED_BIN " bridge examples/bridge-half-car.json", &st);
    json_t *a, *b;
    char *in;

    cr_assert_eq(st, 0, "%.300s", file);
    in = fx_run(POTHOLED_BIN " bridge - < examples/bridge-half-car.json", &st);
    cr_assert_eq(st, 0);
    a = fx_parse(file);
    b = fx_parse(in);
    cr_assert(json_equal(a, b), "a file and stdin give one answer");
    cr_assert_null(json_object_get(a, "cache"), "the command line has none");
    /* MATH.md section 8, row 1: the independent integration's DIs, to the
     * three decimals the table gives. */
    cr_expect_float_eq(di(a, "uncoupled", false), 1.742, 1e-3);
    cr_expect_float_eq(di(a, "coupled", false), 1.062, 1e-3);
    cr_expect_float_eq(di(a, "uncoupled", true), 0.047, 1e-3);
    cr_expect_eq(json_array_size(json_object_get(json_object_get(a, "bridge"),
                                                 "frequencies_hz")),
                 5);
    json_decref(a);
    json_decref(b);
    free(file);
    free(in);
}

Test(cli_bridge, the_history_as_csv, .timeout = 120)
{
    int st;
    char *csv = fx_run("sed 's/\"start\": 2/\"start\": 2, \"interaction\": "
                       "\"uncoupled\", \"sample_rate\": 400/' "
                       "examples/bridge-half-car.json | " POTHOLED_BIN
                       " bridge --format csv -",
                       &st);

    cr_assert_eq(st, 0, "%.300s", csv);
    cr_assert_eq(
        strncmp(csv, "time [s],quasi_static [m],uncoupled [m]\r\n", 41), 0,
        "%.100s", csv);
    cr_assert(strstr(csv, "\r\n0.0,") != NULL, "the first sample at t = 0");
    free(csv);
}

Test(cli_bridge, a_bad_document_is_exit_2_with_its_problem, .timeout = 60)
{
    int st;
    char *out = fx_run("sed 's/\"span\": 10/\"span\": -10/' "
                       "examples/bridge-half-car.json | " POTHOLED_BIN
                       " bridge - 2>&1 >/dev/null",
                       &st);
    json_t *pb, *errs;
    bool seen = false;

    cr_assert_eq(st, 2, "%s", out);
    pb = fx_parse(out);
    cr_expect_str_eq(json_string_value(json_object_get(pb, "type")),
                     "/problems/invalid-request");
    cr_expect_eq(json_integer_value(json_object_get(pb, "status")), 422);
    errs = json_object_get(pb, "errors");
    for (size_t i = 0; i < json_array_size(errs); i++)
        seen |= strcmp(json_string_value(
                           json_object_get(json_array_get(errs, i), "pointer")),
                       "/bridge/span") == 0;
    cr_expect(seen, "no error at /bridge/span: %s", out);
    json_decref(pb);
    free(out);

    /* vehicle_id needs the daemon's cache. */
    out = fx_run(
        "echo '{\"vehicle_id\":\"" /* 64 hex digits */
        "0000000000000000000000000000000000000000000000000000000000000000"
        "\"}' | " POTHOLED_BIN " bridge 2>&1 >/dev/null",
        &st);
    cr_assert_eq(st, 2, "%s", out);
    cr_expect(strstr(out, "\"/vehicle_id\"") != NULL, "%s", out);
    free(out);
}

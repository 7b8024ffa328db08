/*
 * test_cli_study: `potholed study [FILE|-]` end to end: the Fig. 12
 * example from a file and from stdin, the same answer both ways and its
 * loads; the CSV table; a refused document's problem on stderr with exit
 * status 2.
 */
#include <criterion/criterion.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "fixtures.h"

#ifndef POTHOLED_BIN
#error "POTHOLED_BIN must name the potholed binary under test"
#endif

/* mode_coefficients[k][j][0] */
static double coef(const json_t *doc, size_t k, size_t j)
{
    return json_number_value(json_array_get(
        json_array_get(
            json_array_get(json_object_get(doc, "mode_coefficients"), k), j),
        0));
}

Test(cli_study, the_example_from_a_file_and_from_stdin, .timeout = 60)
{
    int st;
    char *file =
        fx_run(POTHOLED_BIN " study examples/study-air-steel.json", &st);
    json_t *a, *b;
    char *in;

    cr_assert_eq(st, 0, "%.300s", file);
    in = fx_run(POTHOLED_BIN " study - < examples/study-air-steel.json", &st);
    cr_assert_eq(st, 0);
    a = fx_parse(file);
    b = fx_parse(in);
    cr_assert(json_equal(a, b), "a file and stdin give one answer");
    cr_assert_null(json_object_get(a, "cache"), "the command line has none");
    cr_assert_eq(json_array_size(json_object_get(a, "values")), 7);
    /* MATH.md section 4 as computed in shared/reference/paper.json: the
     * axle-hop coefficient of the steel (8e6, value 6) and the air (4e6,
     * value 2) suspension, 290199.46 N and 334322.56 N, +15.2 %. */
    cr_expect_float_eq(coef(a, 6, 1), 290199.45977431576, 1e-6);
    cr_expect_float_eq(coef(a, 2, 1), 334322.5563593766, 1e-6);
    cr_expect_float_eq(coef(a, 2, 1) / coef(a, 6, 1), 1.152, 1e-3);
    json_decref(a);
    json_decref(b);
    free(file);
    free(in);
}

Test(cli_study, the_table_as_csv, .timeout = 60)
{
    int st;
    char *csv = fx_run(POTHOLED_BIN " study --format csv - < "
                                    "examples/study-air-steel.json",
                       &st);

    cr_assert_eq(st, 0, "%.300s", csv);
    cr_assert(strncmp(csv,
                      "value [SI],frequency h1 [Hz],frequency h2 [Hz],"
                      "peak_bound c1 [N],rms c1 [N]\r\n2000000.0,",
                      84) == 0,
              "%.200s", csv);
    cr_expect(strstr(csv, "\r\n8000000.0,2.0474349837805916,") != NULL, "%s",
              csv);
    free(csv);
}

Test(cli_study, a_bad_document_is_exit_2_with_its_problem, .timeout = 60)
{
    int st;
    char *out =
        fx_run("sed 's/suspension_stiffness\"]/suspension_stifness\"]/' "
               "examples/study-air-steel.json | " POTHOLED_BIN
               " study - 2>&1 >/dev/null",
               &st);
    json_t *pb;

    cr_assert_eq(st, 2, "%s", out);
    pb = fx_parse(out);
    cr_expect_eq(json_integer_value(json_object_get(pb, "status")), 422);
    cr_expect(strstr(out, "\"/study/pointers/0\"") != NULL, "%s", out);
    json_decref(pb);
    free(out);
    out = fx_run("echo '{' | " POTHOLED_BIN " study 2>&1 >/dev/null", &st);
    cr_assert_eq(st, 2, "%s", out);
    cr_expect(strstr(out, "malformed-json") != NULL, "%s", out);
    free(out);
}

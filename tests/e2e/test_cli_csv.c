/*
 * test_cli_csv: `potholed compute --format csv` end to end: the table of
 * an example on stdout with exactly the numbers of the JSON document, the
 * variable POTHOLED_FORMAT, and a refused request still answered with its
 * problem document on stderr and exit status 2.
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

static size_t lines(const char *s)
{
    size_t n = 0;

    for (const char *p = s; (p = strstr(p, "\r\n")) != NULL; p += 2)
        n++;
    return n;
}

Test(cli_csv, the_half_car_as_a_table, .timeout = 60)
{
    int st;
    char *csv = fx_run(
        POTHOLED_BIN " compute --format csv examples/half-car.json", &st);
    char *js = fx_run(POTHOLED_BIN " compute examples/half-car.json", &st);
    json_error_t err;
    json_t *doc = json_loads(js, 0, &err);
    json_t *curves = json_object_get(doc, "curves");
    const char *row;
    char want[64];

    cr_assert_eq(st, 0);
    cr_assert_not_null(doc, "%s", err.text);
    /* A header, the point, 200 + 200 grid points; no extra newline. */
    cr_assert_eq(lines(csv), 402);
    cr_assert(csv[strlen(csv) - 1] == '\n' && csv[strlen(csv) - 2] == '\r');
    cr_assert(strncmp(csv, "sweep,b_over_v [s],speed [m/s],phi h1 [1],", 42) ==
              0);
    /* The last row: the last speed, and its last coefficient as in JSON. */
    row = csv + strlen(csv) - 2;
    while (row > csv && row[-1] != '\n')
        row--;
    cr_assert(strncmp(row, "speed,", 6) == 0, "%s", row);
    {
        double last = strtod(strrchr(row, ',') + 1, NULL);
        json_t *c = json_array_get(
            json_array_get(
                json_array_get(json_object_get(curves, "coefficients_vs_speed"),
                               2),
                1),
            199);

        cr_assert_eq(last, json_number_value(c), "%.17g vs %.17g", last,
                     json_number_value(c));
    }
    snprintf(want, sizeof(want), ",%s", "40.0,");
    cr_assert_not_null(strstr(row, want), "%s", row);
    json_decref(doc);
    free(csv);
    free(js);
}

Test(cli_csv, the_variable_and_a_bad_value)
{
    int st;
    char *out = fx_run("POTHOLED_FORMAT=csv " POTHOLED_BIN
                       " compute examples/quarter-car.json",
                       &st);

    cr_assert_eq(st, 0);
    cr_assert_eq(lines(out), 2);
    cr_assert(strncmp(out, "sweep,", 6) == 0, "%s", out);
    free(out);
    out = fx_run(POTHOLED_BIN " compute --format xml examples/quarter-car.json "
                              "2>&1",
                 &st);
    cr_assert_eq(st, 2);
    cr_assert_not_null(strstr(out, "--format"), "%s", out);
    free(out);
}

Test(cli_csv, a_refused_request_is_still_a_problem_document)
{
    int st;
    char *out = fx_run("echo '{\"speed\": 1}' | " POTHOLED_BIN
                       " compute --format csv - 2>&1 >/dev/null",
                       &st);

    cr_assert_eq(st, 2);
    cr_assert_not_null(strstr(out, "\"type\":\"/problems/invalid-request\""),
                       "%s", out);
    free(out);
}

Test(cli_csv, a_time_history_as_a_table, .timeout = 60)
{
    int st, st2;
    char *csv = fx_run(POTHOLED_BIN
                       " simulate --format csv examples/simulate-half-car.json",
                       &st);
    char *js =
        fx_run(POTHOLED_BIN " simulate examples/simulate-half-car.json", &st2);
    json_error_t err;
    json_t *doc = json_loads(js, 0, &err);
    json_t *time = json_object_get(doc, "time");
    json_t *f2 = json_array_get(json_object_get(doc, "contact_forces"), 1);
    const char *row;
    double t, a, b;
    size_t k;

    cr_assert_eq(st, 0);
    cr_assert_eq(st2, 0);
    cr_assert_not_null(doc, "%s", err.text);
    k = json_array_size(time);
    /* A header and one row a sample; no extra newline. */
    cr_assert_eq(lines(csv), k + 1);
    cr_assert(strncmp(csv,
                      "time [s],dynamic load c1 [N],dynamic load c2 [N]\r\n",
                      50) == 0,
              "%.60s", csv);
    cr_assert(csv[strlen(csv) - 1] == '\n' && csv[strlen(csv) - 2] == '\r');
    /* The last row: the last sample, its forces as in the JSON. */
    row = csv + strlen(csv) - 2;
    while (row > csv && row[-1] != '\n')
        row--;
    cr_assert_eq(sscanf(row, "%lf,%lf,%lf", &t, &a, &b), 3, "%s", row);
    cr_expect_eq(t, json_number_value(json_array_get(time, k - 1)));
    cr_expect_eq(b, json_number_value(json_array_get(f2, k - 1)));
    json_decref(doc);
    free(csv);
    free(js);
}

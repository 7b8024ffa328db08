/*
 * test_browser: the dashboard in headless Chromium.  Each test starts a
 * daemon and runs tests/browser/dashboard.mjs (Debian's chromium, driven
 * by playwright-core from tools/package-lock.json) on some of its cases,
 * then asserts, case by case, what the script's JSON report says.  The
 * script writes build/browser/dashboard-half-car.png for a reviewer.
 *
 * Two tests cover damping and POST /simulate against the real API, and
 * the case stand_in_api the page's side of both against a stand-in
 * in the browser.
 */
#include <criterion/criterion.h>
#include <jansson.h>
#include <libgen.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "harness.h"

/* build/browser (beside POTHOLED_BIN), created. */
static void out_dir(char *out, size_t len)
{
    char bin[1024];

    snprintf(bin, sizeof(bin), "%s", POTHOLED_BIN);
    snprintf(out, len, "%s/browser", dirname(bin));
    mkdir(out, 0755);
}

/* Runs the script on cases (a comma list) against d and asserts that each
 * case is in the report and passed. */
static void run_cases(const struct hx_daemon *d, const char *tag,
                      const char *cases, const char *extra)
{
    char dir[1100], report[1200], log[1200], cmd[4096];
    json_error_t err;
    json_t *rep, *list;
    size_t idx, n = 0;
    json_t *c;
    int st;

    out_dir(dir, sizeof(dir));
    snprintf(report, sizeof(report), "%s/report-%s.json", dir, tag);
    snprintf(log, sizeof(log), "%s/%s.log", dir, tag);
    remove(report);
    snprintf(cmd, sizeof(cmd),
             "cd '%s' && node tests/browser/dashboard.mjs --base "
             "http://127.0.0.1:%u --out '%s' --cases %s --report '%s' %s > "
             "'%s' 2>&1",
             POTHOLED_SRCDIR, d->port, dir, cases, report, extra, log);
    st = system(cmd);
    cr_assert_neq(st, -1);
    rep = json_load_file(report, 0, &err);
    cr_assert_not_null(rep, "no report from the browser run (exit %d): see %s",
                       WIFEXITED(st) ? WEXITSTATUS(st) : -1, log);
    list = json_object_get(rep, "cases");
    json_array_foreach(list, idx, c)
    {
        const char *name = json_string_value(json_object_get(c, "name"));
        const char *status = json_string_value(json_object_get(c, "status"));
        const char *detail = json_string_value(json_object_get(c, "detail"));
        json_int_t ms = json_integer_value(json_object_get(c, "ms"));

        cr_log_info("browser %s: %s in %lld ms: %s", name, status,
                    (long long)ms, detail ? detail : "");
        cr_expect_str_eq(status, "pass", "browser case %s: %s", name,
                         detail ? detail : "(no detail)");
        n++;
    }
    /* Every case asked for ran: the report says how many were asked for
     * (an "@module" stands for all the cases of tests/browser/cases/). */
    {
        json_int_t want = json_integer_value(json_object_get(rep, "expected"));

        cr_assert_gt(want, 0, "the report names no case: see %s", log);
        cr_assert_eq((json_int_t)n, want, "%zu of %lld cases reported: see %s",
                     n, (long long)want, log);
    }
    cr_expect_eq(WIFEXITED(st) ? WEXITSTATUS(st) : -1, 0, "see %s", log);
    json_decref(rep);
}

/* Runs cases (see run_cases) against a daemon of their own, on its
 * defaults. */
static void run_alone(const char *tag, const char *cases)
{
    struct hx_daemon d;

    hx_start(&d, NULL);
    run_cases(&d, tag, cases, "");
    hx_stop(&d, 10.0);
}

#define TOKEN "browser-test-token-0123456789abcdef"

/* Every case of the page, one browser for all; the case "token" uses a
 * second daemon that has a bearer token. */
Test(browser, the_dashboard, .fini = hx_cleanup, .timeout = 300)
{
    char path[] = "/tmp/potholed-browser-token-XXXXXX", extra[256];
    int fd = mkstemp(path);
    struct hx_daemon d, da;

    cr_assert_geq(fd, 0);
    cr_assert_eq(write(fd, TOKEN "\n", strlen(TOKEN) + 1),
                 (ssize_t)strlen(TOKEN) + 1);
    close(fd);
    hx_start(&d, NULL);
    hx_start(&da, HX_FLAGS("--auth-token-file", path));
    unlink(path);
    snprintf(extra, sizeof(extra),
             "--auth-base http://127.0.0.1:%u --token " TOKEN, da.port);
    run_cases(&d, "dashboard",
              "load,half_car,tractor_semitrailer,invalid_vehicle,overlay,"
              "keyboard,road,csv,token,stand_in_api",
              extra);
    hx_stop(&da, 10.0);
    hx_stop(&d, 10.0);
}

/* The time-history view against the real POST /simulate. */
Test(browser, the_time_history_of_simulate, .fini = hx_cleanup, .timeout = 180)
{
    struct hx_daemon d;
    struct hx_resp r;
    char *body;
    json_t *doc =
        hx_request(hx_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20);

    json_object_set_new(doc, "duration", json_real(1.0));
    json_object_set_new(doc, "sample_rate", json_real(200.0));
    body = hx_dump_free(doc);
    hx_start(&d, NULL);
    hx_post_json(&d, "/simulate", body, &r);
    free(body);
    cr_assert_eq(r.status, 200, "POST /simulate: %ld %s", r.status, r.body);
    hx_resp_free(&r);
    run_cases(&d, "simulate", "history_api", "");
    hx_stop(&d, 10.0);
}

/* Total tyre loads (static + dynamic) and the stretches where the tyre
 * leaves the road, shaded, against the real /simulate and /coefficients. */
Test(browser, total_loads_and_lift_off_are_shown, .fini = hx_cleanup,
     .timeout = 180)
{
    run_alone("totals", "total_loads");
}

/* The damping fields against the real damping members. */
Test(browser, damping_fields_reach_the_api, .fini = hx_cleanup, .timeout = 180)
{
    struct hx_daemon d;
    struct hx_resp r;
    json_t *v = hx_quarter_car(36000, 4000, 8e6, 2.4e7);
    char *body;

    json_object_set_new(v, "suspension_damping", json_real(20000.0));
    body = hx_dump_free(hx_request(v, 0.01, 1.2, 20));
    hx_start(&d, NULL);
    hx_post_json(&d, "/coefficients", body, &r);
    free(body);
    cr_assert_eq(r.status, 200, "a damped quarter car: %ld %s", r.status,
                 r.body);
    hx_resp_free(&r);
    run_cases(&d, "damping", "damping_api", "");
    hx_stop(&d, 10.0);
}

/* The exports: every plot as PNG, SVG and CSV against the plotted numbers
 * (linear and log axes), every table as CSV against its cells. */
Test(browser, plots_and_tables_export_what_is_shown, .fini = hx_cleanup,
     .timeout = 240)
{
    run_alone("export", "@export");
}

/* The bridge panel against the real POST /bridges: the paper's half car
 * over a 10 m span (examples/bridge-half-car.json), its CSV, the speed
 * unit and the link, a refusal by its field, and the layout. */
Test(browser, the_bridge_panel_shows_the_api_s_crossing, .fini = hx_cleanup,
     .timeout = 300)
{
    run_alone("bridge", "@bridge");
}

/* The result panels: a fleet of five, km/h, the width axis, the spectrum
 * with a bridge's frequencies, the scenario in the URL, and the layout at
 * 1,280 and 400 px with a screenshot of each panel. */
Test(browser, the_result_panels, .fini = hx_cleanup, .timeout = 300)
{
    run_alone("views", "@views");
}

/* The study panel against the real POST /studies: the paper's Fig. 12 in
 * one click, axles varied together, its CSV, a damped vehicle refused by
 * its field, the link, and the layout. */
Test(browser, the_study_panel, .fini = hx_cleanup, .timeout = 240)
{
    run_alone("study", "@study");
}

/*
 * test_contract: openapi.yaml is the contract, and the daemon keeps it.
 * Run after the main suite: the integration tests record every response
 * they receive in POTHOLED_CONTRACT_LOG; here the pinned tools (tools/)
 * lint the spec and check each recorded response against it, and check
 * that every documented response was seen at least once.
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

/* Runs a shell command in the source tree; returns its exit status. */
static int run(const char *cmd)
{
    char line[4096];
    int st;

    snprintf(line, sizeof(line), "cd '%s' && %s", POTHOLED_SRCDIR, cmd);
    st = system(line);
    cr_assert_neq(st, -1, "cannot run %s", cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static size_t lines_of(const char *path)
{
    FILE *f = fopen(path, "r");
    size_t n = 0;
    int c;

    cr_assert_not_null(f, "no contract log %s: run the main suite first", path);
    while ((c = fgetc(f)) != EOF)
        n += c == '\n';
    fclose(f);
    return n;
}

Test(contract, the_spec_lints_clean, .timeout = 120)
{
    cr_expect_eq(run("tools/node_modules/.bin/redocly lint --config "
                     "redocly.yaml openapi.yaml > /dev/null 2>&1"),
                 0, "redocly lint openapi.yaml fails: run it to see why");
}

Test(contract, every_recorded_response_conforms, .timeout = 120)
{
    char cmd[2048];

    /* Hundreds of responses: far more than one per documented one. */
    cr_assert_geq(lines_of(POTHOLED_CONTRACT_LOG), 100);
    snprintf(cmd, sizeof(cmd),
             "node tools/contract-check.mjs openapi.yaml '%s' > "
             "'%s.report' 2>&1",
             POTHOLED_CONTRACT_LOG, POTHOLED_CONTRACT_LOG);
    cr_expect_eq(run(cmd), 0, "responses do not conform: see %s.report",
                 POTHOLED_CONTRACT_LOG);
}

/* 500s cannot be provoked through the network on purpose. */
Test(contract, every_documented_response_was_seen, .timeout = 120)
{
    char cmd[2048];

    snprintf(cmd, sizeof(cmd),
             "node tools/contract-check.mjs --require-coverage "
             "--allow-missing 500 openapi.yaml '%s' > '%s.coverage' 2>&1",
             POTHOLED_CONTRACT_LOG, POTHOLED_CONTRACT_LOG);
    cr_expect_eq(run(cmd), 0,
                 "documented responses never seen: see "
                 "%s.coverage",
                 POTHOLED_CONTRACT_LOG);
}

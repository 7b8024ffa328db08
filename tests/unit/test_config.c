/*
 * test_config: the option table behind the flags, the POTHOLED_*
 * environment variables and --help: defaults, precedence, and that every
 * bad value is refused with a message naming it.
 */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "server/auth.h"
#include "server/config.h"

/* Parses args (NULL-terminated) with stderr captured into buf. */
static int parse(struct ph_config *cfg, const char **args, char *buf,
                 size_t len)
{
    char *argv[16];
    int argc = 0, r;
    FILE *err = fmemopen(buf, len, "w");

    cr_assert_not_null(err);
    while (args[argc] != NULL) {
        argv[argc] = (char *)args[argc];
        argc++;
    }
    config_defaults(cfg);
    r = config_parse(cfg, argc, argv, err);
    fclose(err);
    return r;
}

Test(config, defaults)
{
    struct ph_config cfg;

    config_defaults(&cfg);
    cr_expect_eq(cfg.max_body_bytes, 1 << 20);
    cr_expect_eq(cfg.limits.max_dofs, 200);
    cr_expect_eq(cfg.limits.max_contacts, 64);
}

Test(config, flags_in_both_spellings)
{
    struct ph_config cfg;
    char buf[256] = "";
    const char *args[] = {"--max-dofs", "10",  "--max-contacts=3",
                          "--max-work", "1e6", "file.json",
                          "--max-dofs", "99",  NULL};

    cr_expect_eq(parse(&cfg, args, buf, sizeof(buf)), 5);
    cr_expect_eq(cfg.limits.max_dofs, 10);
    cr_expect_eq(cfg.limits.max_contacts, 3);
    cr_expect_eq(cfg.limits.max_work, 1e6);
    cr_expect_str_eq(buf, "");
}

Test(config, environment_then_flags_win)
{
    struct ph_config cfg;
    char buf[256] = "";
    const char *none[] = {NULL};
    const char *flag[] = {"--max-points", "50", NULL};

    setenv("POTHOLED_MAX_POINTS", "77", 1);
    setenv("POTHOLED_MAX_BODY_BYTES", "4096", 1);
    cr_expect_eq(parse(&cfg, none, buf, sizeof(buf)), 0);
    cr_expect_eq(cfg.limits.max_points, 77);
    cr_expect_eq(cfg.max_body_bytes, 4096);
    cr_expect_eq(parse(&cfg, flag, buf, sizeof(buf)), 2);
    cr_expect_eq(cfg.limits.max_points, 50);
    unsetenv("POTHOLED_MAX_POINTS");
    unsetenv("POTHOLED_MAX_BODY_BYTES");
}

Test(config, double_dash_ends_the_flags)
{
    struct ph_config cfg;
    char buf[256] = "";
    const char *args[] = {"--max-dofs", "5", "--", "--odd-file-name", NULL};

    cr_expect_eq(parse(&cfg, args, buf, sizeof(buf)), 3);
    cr_expect_eq(cfg.limits.max_dofs, 5);
}

Test(config, bad_values_are_refused_by_name)
{
    static const char *bad[][3] = {
        {"--max-dofs", "abc", "--max-dofs"},
        {"--max-dofs", "-1", "--max-dofs"},
        {"--max-dofs", "0", "--max-dofs"},    /* below the range */
        {"--max-dofs", "2001", "--max-dofs"}, /* above the range */
        {"--max-dofs", "1e3", "--max-dofs"},  /* not an integer  */
        {"--max-dofs", "", "--max-dofs"},
        {"--max-dofs", "99999999999999999999999", "--max-dofs"},
        {"--max-work", "nan", "--max-work"},
        {"--max-work", "inf", "--max-work"},
        {"--max-curve-values", "0.5", "--max-curve-values"},
        {"--max-body-bytes", "1", "--max-body-bytes"},
    };

    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        struct ph_config cfg;
        char buf[256] = "";
        const char *args[] = {bad[i][0], bad[i][1], NULL};

        cr_expect_eq(parse(&cfg, args, buf, sizeof(buf)), -1, "%s %s",
                     bad[i][0], bad[i][1]);
        cr_expect(strstr(buf, bad[i][2]) != NULL, "message: %s", buf);
    }
}

Test(config, a_missing_value_or_unknown_flag_is_refused)
{
    struct ph_config cfg;
    char buf[256] = "";
    const char *missing[] = {"--max-dofs", NULL};
    const char *unknown[] = {"--max-dof", "3", NULL};

    cr_expect_eq(parse(&cfg, missing, buf, sizeof(buf)), -1);
    cr_expect(strstr(buf, "--max-dofs") != NULL, "%s", buf);
    buf[0] = '\0';
    cr_expect_eq(parse(&cfg, unknown, buf, sizeof(buf)), -1);
    cr_expect(strstr(buf, "--max-dof'") != NULL, "%s", buf);
}

Test(config, a_bad_environment_value_names_the_variable)
{
    struct ph_config cfg;
    char buf[256] = "";
    const char *none[] = {NULL};

    setenv("POTHOLED_MAX_CONTACTS", "many", 1);
    cr_expect_eq(parse(&cfg, none, buf, sizeof(buf)), -1);
    cr_expect(strstr(buf, "POTHOLED_MAX_CONTACTS") != NULL, "%s", buf);
    unsetenv("POTHOLED_MAX_CONTACTS");
}

Test(config, usage_lists_every_flag_and_variable)
{
    char buf[8192] = "";
    FILE *f = fmemopen(buf, sizeof(buf), "w");
    static const char *names[] = {
        "--max-dofs",           "POTHOLED_MAX_DOFS",
        "--max-contacts",       "POTHOLED_MAX_CONTACTS",
        "--max-points",         "POTHOLED_MAX_POINTS",
        "--max-profile-points", "POTHOLED_MAX_PROFILE_POINTS",
        "--max-irregularities", "POTHOLED_MAX_IRREGULARITIES",
        "--max-curve-values",   "POTHOLED_MAX_CURVE_VALUES",
        "--max-work",           "POTHOLED_MAX_WORK",
        "--max-body-bytes",     "POTHOLED_MAX_BODY_BYTES",
        "--auth-token-file",    "POTHOLED_AUTH_TOKEN_FILE"};

    cr_assert_not_null(f);
    config_usage(f);
    fclose(f);
    for (size_t i = 0; i < sizeof(names) / sizeof(names[0]); i++)
        cr_expect(strstr(buf, names[i]) != NULL, "%s missing", names[i]);
}

/* ---- --auth-token-file -------------------------------------------------- */

/* Writes content to a new file under /tmp; returns its path (static). */
static const char *token_file(const char *content)
{
    static char path[64];
    int fd;

    snprintf(path, sizeof(path), "/tmp/potholed-config-XXXXXX");
    fd = mkstemp(path);
    cr_assert_geq(fd, 0);
    cr_assert_eq(write(fd, content, strlen(content)), (ssize_t)strlen(content));
    close(fd);
    return path;
}

Test(config, no_token_by_default)
{
    struct ph_config cfg;

    config_defaults(&cfg);
    cr_expect(!cfg.auth);
}

Test(config, token_file_by_flag_or_variable_and_the_flag_wins)
{
    struct ph_config cfg;
    char a[64], b[64], buf[256] = "";
    unsigned char da[PH_AUTH_DIGEST_LEN], db[PH_AUTH_DIGEST_LEN];
    const char *none[] = {NULL};

    snprintf(a, sizeof(a), "%s", token_file("tokenAAAAAAAAAAAAAAAA\n"));
    snprintf(b, sizeof(b), "%s", token_file("tokenBBBBBBBBBBBBBBBB"));
    cr_assert(auth_digest("tokenAAAAAAAAAAAAAAAA", 21, da));
    cr_assert(auth_digest("tokenBBBBBBBBBBBBBBBB", 21, db));
    {
        const char *flag[] = {"--auth-token-file", b, NULL};

        cr_expect_eq(parse(&cfg, flag, buf, sizeof(buf)), 2, "%s", buf);
        cr_expect(cfg.auth);
        cr_expect_eq(memcmp(cfg.auth_digest, db, sizeof(db)), 0);
        setenv("POTHOLED_AUTH_TOKEN_FILE", a, 1);
        cr_expect_eq(parse(&cfg, none, buf, sizeof(buf)), 0, "%s", buf);
        cr_expect(cfg.auth);
        cr_expect_eq(memcmp(cfg.auth_digest, da, sizeof(da)), 0);
        cr_expect_eq(parse(&cfg, flag, buf, sizeof(buf)), 2, "%s", buf);
        cr_expect_eq(memcmp(cfg.auth_digest, db, sizeof(db)), 0);
        unsetenv("POTHOLED_AUTH_TOKEN_FILE");
    }
    unlink(a);
    unlink(b);
}

Test(config, a_bad_token_file_is_refused_by_name_without_the_token)
{
    static const char *const contents[] = {"",
                                           "\n",
                                           "secret secretsecretsecret",
                                           "secretsecret\tsecret\n",
                                           "secretsecretsecret\n\n",
                                           "secret"};
    const char *absent = "/tmp/potholed-config-absent/none";

    for (size_t i = 0; i <= sizeof(contents) / sizeof(contents[0]); i++) {
        const char *path = i < sizeof(contents) / sizeof(contents[0])
                               ? token_file(contents[i])
                               : absent;
        char p[64], buf[512] = "";
        const char *flag[] = {"--auth-token-file", p, NULL};
        const char *none[] = {NULL};
        struct ph_config cfg;

        snprintf(p, sizeof(p), "%s", path);
        cr_expect_eq(parse(&cfg, flag, buf, sizeof(buf)), -1, "case %zu", i);
        cr_expect(!cfg.auth);
        cr_expect(strstr(buf, "--auth-token-file") != NULL, "%s", buf);
        cr_expect(strstr(buf, p) != NULL, "the path is named: %s", buf);
        cr_expect(strstr(buf, "secret") == NULL, "the token is quoted: %s",
                  buf);
        buf[0] = '\0';
        setenv("POTHOLED_AUTH_TOKEN_FILE", p, 1);
        cr_expect_eq(parse(&cfg, none, buf, sizeof(buf)), -1, "case %zu", i);
        cr_expect(strstr(buf, "POTHOLED_AUTH_TOKEN_FILE") != NULL, "%s", buf);
        cr_expect(strstr(buf, "secret") == NULL, "%s", buf);
        unsetenv("POTHOLED_AUTH_TOKEN_FILE");
        if (path != absent)
            unlink(p);
    }
}

/* An empty variable is an error, not "no token": a template that failed
 * to fill it in must not start an open daemon. */
Test(config, an_empty_token_file_variable_is_refused)
{
    struct ph_config cfg;
    char buf[256] = "";
    const char *none[] = {NULL};

    setenv("POTHOLED_AUTH_TOKEN_FILE", "", 1);
    cr_expect_eq(parse(&cfg, none, buf, sizeof(buf)), -1);
    cr_expect(strstr(buf, "POTHOLED_AUTH_TOKEN_FILE") != NULL, "%s", buf);
    unsetenv("POTHOLED_AUTH_TOKEN_FILE");
}

Test(config, format_is_json_or_csv)
{
    struct ph_config cfg;
    char *argv1[] = {"--format", "csv", "FILE"};
    char *argv2[] = {"--format=json"};
    char *argv3[] = {"--format", "xml"};
    FILE *null = fopen("/dev/null", "w");

    config_defaults(&cfg);
    cr_assert_eq(cfg.format, PH_FORMAT_JSON);
    cr_assert_eq(config_parse(&cfg, 3, argv1, null), 2);
    cr_assert_eq(cfg.format, PH_FORMAT_CSV);
    cr_assert_eq(config_parse(&cfg, 1, argv2, null), 1);
    cr_assert_eq(cfg.format, PH_FORMAT_JSON);
    cr_assert_eq(config_parse(&cfg, 2, argv3, null), -1);
    fclose(null);
}

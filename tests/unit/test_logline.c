/*
 * test_logline: no byte a client controls reaches the log raw.  The
 * message line (text and JSON) and libmicrohttpd's logger (log_mhd, with
 * its "Failed to send the response" format and a request target that
 * carries CR, LF, ESC sequences, DEL and non-ASCII bytes) are checked for
 * control bytes other than the line's own '\n', DEL and bytes >= 0x80.
 */
#include <criterion/criterion.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "server/log.h"
#include "json/logline.h"

/* A request target as a client can make libmicrohttpd quote it. */
static const char hostile[] = "http://x\r\x1b[1;31mRED\x1b[0m\n\x7f\xc3\xa9"
                              "\x01\t/coefficients";

/* Fails unless line is one line of printable ASCII and a final '\n'. */
static void assert_clean(const char *line)
{
    size_t n = strlen(line);

    cr_assert_gt(n, 0);
    cr_assert_eq(line[n - 1], '\n', "no line end: %s", line);
    for (size_t i = 0; i + 1 < n; i++) {
        unsigned char c = (unsigned char)line[i];

        cr_assert(c >= 0x20 && c < 0x7f, "byte 0x%02x at %zu of %s", c, i,
                  line);
    }
}

Test(logline, a_text_message_escapes_what_a_client_sent)
{
    char *line = logline_message(false, "warning", hostile);

    cr_assert_not_null(line);
    assert_clean(line);
    cr_assert(strstr(line, "http://x??[1;31mRED?[0m") != NULL, "%s", line);
    cr_assert(strstr(line, "/coefficients\n") != NULL, "%s", line);
    free(line);
}

Test(logline, a_json_message_escapes_what_a_client_sent)
{
    char *line = logline_message(true, "warning", hostile);

    cr_assert_not_null(line);
    assert_clean(line);
    cr_assert(strstr(line, "\\u001b") == NULL && strstr(line, "\\r") == NULL,
              "%s", line);
    free(line);
}

/* Calls log_mhd as libmicrohttpd does, with a va_list. */
static void mhd_says(const char *fmt, ...)
{
    va_list ap;

    va_start(ap, fmt);
    log_mhd(NULL, fmt, ap);
    va_end(ap);
}

static char *logged_by_mhd(enum ph_log_format format)
{
    char path[] = "/tmp/potholed-logline-XXXXXX", *out;
    int fd = mkstemp(path);
    FILE *f;
    long n;

    cr_assert_geq(fd, 0);
    log_configure(format);
    cr_assert(log_start(fd));
    mhd_says("Failed to send the response headers for the request for "
             "`%s'. Error: %s\n",
             hostile, "Connection reset by peer");
    log_stop();
    log_configure(PH_LOG_JSON);
    f = fopen(path, "rb");
    cr_assert_not_null(f);
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    rewind(f);
    out = calloc(1, (size_t)n + 1);
    cr_assert_eq(fread(out, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    close(fd);
    unlink(path);
    return out;
}

Test(logline, libmicrohttpds_message_is_escaped_in_text)
{
    char *log = logged_by_mhd(PH_LOG_TEXT);

    assert_clean(log);
    cr_assert(strstr(log, " warning Failed to send the response headers for "
                          "the request for `http://x??[1;31mRED?[0m") != NULL,
              "%s", log);
    cr_assert(strstr(log, "Error: Connection reset by peer\n") != NULL, "%s",
              log);
    free(log);
}

Test(logline, libmicrohttpds_message_is_escaped_in_json)
{
    char *log = logged_by_mhd(PH_LOG_JSON);

    assert_clean(log);
    cr_assert(strstr(log, "\"level\":\"warning\"") != NULL, "%s", log);
    cr_assert(strstr(log, "for the request for `http://x??[1;31mRED?[0m") !=
                  NULL,
              "%s", log);
    free(log);
}

/*
 * test_log_injection: with --log-format text or json, no byte a client
 * controls reaches stderr raw.  The request targets carry CR, ESC sequences,
 * DEL and non-ASCII bytes, percent-encoded (decoded into the path) and raw; one
 * of them asks for a costly CSV answer and resets the connection while it is
 * computed, which makes libmicrohttpd log its "Failed to send the response
 * headers for the request for `TARGET'" message.  Then the daemon's whole
 * stderr must hold no byte below 0x20 but '\n', no DEL and no byte from 0x80
 * up.
 */
#include <criterion/criterion.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include "harness.h"

#define HOST "Host: 127.0.0.1\r\n"

/* A large CSV answer: both curves at many points. */
static char *large_answer_request(void)
{
    json_t *doc =
        hx_request(hx_quarter_car(36000, 4000, 8e6, 2.4e7), 0.01, 1.2, 20);

    json_object_set_new(doc, "curves",
                        json_pack("{s:{s:f, s:f, s:i}, s:{s:f, s:f, s:i}}",
                                  "b_over_v", "min", 0.01, "max", 2.0, "points",
                                  20000, "speed", "min", 1.0, "max", 40.0,
                                  "points", 20000));
    return hx_dump_free(doc);
}

/* The bytes of the daemon's stderr (NULs included). */
static char *log_bytes(const struct hx_daemon *d, size_t *len)
{
    char *buf = NULL;
    size_t n = 0;
    char chunk[65536];
    ssize_t got;
    int fd = open(d->log_path, O_RDONLY | O_CLOEXEC);

    cr_assert_geq(fd, 0, "%s: %s", d->log_path, strerror(errno));
    while ((got = read(fd, chunk, sizeof(chunk))) > 0) {
        buf = realloc(buf, n + (size_t)got + 1);
        cr_assert_not_null(buf);
        memcpy(buf + n, chunk, (size_t)got);
        n += (size_t)got;
    }
    close(fd);
    if (buf == NULL)
        buf = calloc(1, 1);
    buf[n] = '\0';
    *len = n;
    return buf;
}

/* Sends raw request bytes, reads the answer, closes. */
static void send_and_read(const struct hx_daemon *d, const char *req, size_t n)
{
    int fd = hx_connect(d->port);
    size_t len;
    bool closed;
    char *raw;

    cr_assert_geq(fd, 0, "connect: %s", strerror(errno));
    hx_send_lenient(fd, req, n);
    raw = hx_raw_read(fd, 5.0 * hx_slow(), 1, &len, &closed);
    free(raw);
    close(fd);
}

/* The requests above against a daemon with --log-format format; access
 * is how the access line of GET /x<DEL><é><0xff> must read. */
static void assert_escaped(const char *format, const char *access)
{
    static const char *const targets[] = {
        "/coefficients%0d%1b[1;31mRED%1b[0m%0a%7f%c3%a9%01",
        "http://x%0d%1b[1;31mRED%1b[0m/livez",
        "/x\x7f\xc3\xa9\xff",
        "/y%0d%0aforged%20200%20line",
    };
    struct hx_daemon d;
    char head[1024], *body = large_answer_request(), *log;
    size_t len;
    bool warned = false;
    struct linger rst = {1, 0};
    int fd;

    hx_start(&d, HX_FLAGS("--log-format", format));
    for (size_t i = 0; i < sizeof(targets) / sizeof(targets[0]); i++) {
        int n = snprintf(head, sizeof(head),
                         "GET %s HTTP/1.1\r\n" HOST "Connection: close\r\n\r\n",
                         targets[i]);

        send_and_read(&d, head, (size_t)n);
    }

    /* A costly request, reset while it is computed: when the pool is done
     * and the connection resumes, libmicrohttpd cannot send the answer's
     * head and says so, quoting the target ("Failed to send the response
     * headers for the request for `...'").  (A streamed answer reset while
     * it is sent is closed without a word.)  Up to 3 tries: on a very
     * busy machine the reset could come after the head was sent. */
    for (int attempt = 0; attempt < 3 && !warned; attempt++) {
        fd = hx_connect(d.port);
        cr_assert_geq(fd, 0, "connect: %s", strerror(errno));
        snprintf(head, sizeof(head),
                 "POST http://x%%0d%%1b[1;31mRED%%1b[0m/coefficients "
                 "HTTP/1.1\r\n" HOST "Content-Type: application/json\r\n"
                 "Accept: text/csv\r\nContent-Length: %zu\r\n\r\n",
                 strlen(body));
        hx_send_str(fd, head);
        hx_send(fd, body, strlen(body));
        /* Until the daemon has the whole request: its computation then
         * takes a fifth of a second. */
        hx_sleep_ms(20);
        cr_assert(setsockopt(fd, SOL_SOCKET, SO_LINGER, &rst, sizeof(rst)) ==
                  0);
        close(fd);
        warned = hx_log_wait(&d, "Failed to send", 5.0 * hx_slow());
    }
    hx_stop(&d, 10.0 * hx_slow());

    log = log_bytes(&d, &len);
    for (size_t i = 0; i < len; i++) {
        unsigned char c = (unsigned char)log[i];

        cr_assert(c == '\n' || (c >= 0x20 && c < 0x7f),
                  "byte 0x%02x at %zu of the log:\n%s", c, i, log);
    }
    cr_assert(strstr(log, "Failed to send") == NULL ||
                  strstr(log, "`http://x??[1;31mRED?[0m/coefficients'") != NULL,
              "%s", log);
    cr_assert(strstr(log, access) != NULL, "%s", log);
    /* Information, not a warning: Criterion 2.4 exits 1 after any
     * cr_log_warn, which would fail a run whose every test passed. */
    if (!warned)
        cr_log_info("libmicrohttpd logged no send failure in 3 tries: only "
                    "the access log was checked");
    free(log);
    free(body);
}

Test(http_log, client_bytes_never_reach_a_text_log_raw, .fini = hx_cleanup,
     .timeout = 90)
{
    assert_escaped("text", "GET /x???? 404");
}

Test(http_log, client_bytes_never_reach_a_json_log_raw, .fini = hx_cleanup,
     .timeout = 90)
{
    assert_escaped("json", "\"path\":\"/x????\",\"status\":404");
}

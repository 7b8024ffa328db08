/*
 * log: formats the daemon's lines (JSON or text, by --log-format) and
 * hands them to the batched stderr of logsink.c.
 */
#include "server/log.h"

#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "server/logsink.h"
#include "server/service.h"
#include "json/logline.h"

static atomic_bool json_lines = true;

void log_configure(enum ph_log_format format)
{
    atomic_store_explicit(&json_lines, format == PH_LOG_JSON,
                          memory_order_relaxed);
}

static bool json(void)
{
    return atomic_load_explicit(&json_lines, memory_order_relaxed);
}

bool log_start(int fd)
{
    return logsink_start(fd);
}

void log_flush(void)
{
    logsink_flush();
}

void log_stop(void)
{
    logsink_stop();
}

/* Writes line (malloc'd, or NULL when out of memory) and frees it. */
static void emit(char *line)
{
    if (line != NULL) {
        logsink_write(line, strlen(line));
        free(line);
    }
}

void log_message(const char *level, const char *fmt, ...)
{
    char msg[512];
    va_list ap;

    va_start(ap, fmt);
    vsnprintf(msg, sizeof(msg), fmt, ap);
    va_end(ap);
    emit(logline_message(json(), level, msg));
}

/* The message libmicrohttpd 0.9.75 logs as it sends an answer of its own
 * (transmit_error_response_len: a request line or headers past its
 * memory, a malformed or too long chunk line, ...), its status the first
 * argument. */
static const char OWN_ANSWER[] =
    "Error processing request (HTTP response code is %u";

/* The message libmicrohttpd 0.9.75 logs when the access handler returns
 * MHD_NO, and log_mhd_quiet_close's flag, of this thread. */
static const char HANDLER_CLOSE[] = "Application reported internal error";
static _Thread_local bool quiet_close;

void log_mhd_quiet_close(void)
{
    quiet_close = true;
}

void log_mhd(void *cls, const char *fmt, va_list ap)
{
    struct ph_service *svc = cls;
    char msg[512];
    size_t n;

    bool quiet = quiet_close;

    quiet_close = false;
    if (strncmp(fmt, OWN_ANSWER, sizeof(OWN_ANSWER) - 1) == 0) {
        /* Its answer is counted and logged like the daemon's own: no
         * callback of potholed's sees it otherwise. */
        va_list aq;
        unsigned status;

        va_copy(aq, ap);
        status = va_arg(aq, unsigned);
        va_end(aq);
        if (svc != NULL)
            metrics_observe(svc->metrics, PH_ROUTE_NONE, (int)status, 0.0);
        emit(logline_access(json(), "-", "-", (int)status, 0, 0.0, NULL, NULL));
    }
    vsnprintf(msg, sizeof(msg), fmt, ap);
    /* It words that message through "%s". */
    if (quiet && strncmp(msg, HANDLER_CLOSE, sizeof(HANDLER_CLOSE) - 1) == 0)
        return;
    /* Its own line ends are dropped; any other newline is a client's and
     * is escaped with the rest by logline_message. */
    n = strlen(msg);
    while (n > 0 && (msg[n - 1] == '\n' || msg[n - 1] == '\r'))
        msg[--n] = '\0';
    emit(logline_message(json(), "warning", msg));
}

void log_access(const char *method, const char *path, int status, size_t len,
                double seconds, const char *vehicle_id, const char *cache)
{
    emit(logline_access(json(), method, path, status, len, seconds, vehicle_id,
                        cache));
}

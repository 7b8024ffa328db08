/*
 * log: the one logger of `potholed serve`.  Every line the daemon prints
 * (the access log, libmicrohttpd's and the registry's warnings, the
 * lifecycle messages, the failures to start) is formatted here, as a JSON
 * line or as text by --log-format, and goes out through the batched
 * stderr of server/logsink.h.
 *
 * log_configure sets the format before any thread logs (server_run and
 * http_start call it); the format is read without a lock afterwards.
 */
#ifndef POTHOLED_LOG_H
#define POTHOLED_LOG_H

#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>

#include "server/config.h"

/* The format of every line from now on (PH_LOG_JSON before any call). */
void log_configure(enum ph_log_format format);

/* Starts batching to fd (logsink_start); false when it stays unbuffered. */
bool log_start(int fd);

/* Writes what is buffered now. */
void log_flush(void);

/* Flushes and writes unbuffered again (logsink_stop). */
void log_stop(void);

/* One message line of level ("info", "warning", "error"), buffered. */
void log_message(const char *level, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* libmicrohttpd's MHD_OPTION_EXTERNAL_LOGGER: its message (which may
 * quote the request target) as one "warning" line, escaped like every
 * client byte (logline_message).  cls is unused. */
void log_mhd(void *cls, const char *fmt, va_list ap);

/* The access handler is about to return MHD_NO on purpose (a connection
 * whose answer went out by other means, server/batch.h): the message
 * libmicrohttpd logs for it next on this thread is dropped. */
void log_mhd_quiet_close(void);

/* One access-log line (logline_access), buffered.  vehicle_id
 * and cache may be NULL. */
void log_access(const char *method, const char *path, int status, size_t len,
                double seconds, const char *vehicle_id, const char *cache);

#endif

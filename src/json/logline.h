/*
 * logline: the log lines of potholed, one string each, newline-terminated,
 * for the log sink (server/logsink.h): the access line of every request
 * and the message line of the daemon and the command line, as JSON
 * objects or as space-separated text.
 */
#ifndef POTHOLED_JSON_LOGLINE_H
#define POTHOLED_JSON_LOGLINE_H

#include <stdbool.h>
#include <stddef.h>

/*
 * One access-log line: a JSON object {time, method, path, status, bytes,
 * duration_ms, vehicle_id, cache} when json, else "time method path status
 * bytes duration_ms vehicle_id cache" with "-" for absent values.
 * vehicle_id and cache may be NULL.  Client-supplied text (method, path)
 * is escaped, never trusted.  A new string, or NULL when out of memory.
 */
char *logline_access(bool json, const char *method, const char *path,
                     int status, size_t bytes, double seconds,
                     const char *vehicle_id, const char *cache);

/* One log line {time, level, msg} (or "time level msg").  msg may quote
 * a client: in both formats its control bytes (newlines included), DEL
 * and non-ASCII bytes become '?', and the JSON line cuts it to 256
 * bytes. */
char *logline_message(bool json, const char *level, const char *msg);

#endif

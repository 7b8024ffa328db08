/*
 * logline: the daemon's and the command line's log lines (logline.h),
 * written into a bounded buffer (write.h).  This runs once a request, so
 * the access line is written by hand: no tree, no printf for the numbers.
 */
#include "json/logline.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "json/write.h"

/* UTC with milliseconds, ISO 8601.  The seconds are formatted once a second
 * a thread (gmtime_r takes glibc's time-zone lock, snprintf is slow; this
 * runs for every request). */
static void timestamp(char *buf, size_t len)
{
    static _Thread_local time_t last = (time_t)-1;
    static _Thread_local char secs[32];
    struct timespec ts;
    size_t n;
    long ms;

    clock_gettime(CLOCK_REALTIME, &ts);
    if (ts.tv_sec != last) {
        struct tm tm;

        gmtime_r(&ts.tv_sec, &tm);
        snprintf(secs, sizeof(secs), "%04d-%02d-%02dT%02d:%02d:%02d",
                 tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday, tm.tm_hour,
                 tm.tm_min, tm.tm_sec);
        last = ts.tv_sec;
    }
    ms = ts.tv_nsec / 1000000;
    n = strlen(secs);
    if (len < n + 6) {
        buf[0] = '\0';
        return;
    }
    memcpy(buf, secs, n);
    buf[n] = '.';
    buf[n + 1] = (char)('0' + ms / 100);
    buf[n + 2] = (char)('0' + ms / 10 % 10);
    buf[n + 3] = (char)('0' + ms % 10);
    buf[n + 4] = 'Z';
    buf[n + 5] = '\0';
}

/* Client text made printable for the text log: no spaces, no controls. */
static void printable(char *out, size_t len, const char *in)
{
    size_t o = 0;

    for (const char *p = in; *p && o + 1 < len; p++)
        out[o++] =
            ((unsigned char)*p <= 0x20 || (unsigned char)*p >= 0x7f) ? '?' : *p;
    out[o] = '\0';
}

/* Bytes of a client-supplied string kept in a log line. */
#define LOG_TEXT_MAX 256

/* s cut to fit len as printable ASCII (a raw path may be anything: other
 * bytes become '?'), so it is valid UTF-8 whatever a client sent. */
static void ascii_cut(char *out, size_t len, const char *s)
{
    size_t o = 0;

    for (const unsigned char *p = (const unsigned char *)s; *p && o + 1 < len;
         p++)
        out[o++] = (*p < 0x20 || *p >= 0x7f) ? '?' : (char)*p;
    out[o] = '\0';
}

char *logline_access(bool json, const char *method, const char *path,
                     int status, size_t bytes, double seconds,
                     const char *vehicle_id, const char *cache)
{
    char t[40];

    timestamp(t, sizeof(t));
    if (json) {
        /* Written directly: this runs once a request (jansson's tree cost
         * a fifth of a small request's time). */
        /* 512 bytes hold a line of the longest id and a short path, and
         * glibc's tcache serves that size without a search. */
        struct write w;
        char m[32], p[LOG_TEXT_MAX + 1], nums[32];
        unsigned long long us;
        size_t n;

        if (!write_init(&w, 512, WRITE_UNBOUNDED))
            return NULL;
        ascii_cut(m, sizeof(m), method);
        ascii_cut(p, sizeof(p), path);
        WRITE_LIT(&w, "{\"time\":");
        write_cstring(&w, t);
        WRITE_LIT(&w, ",\"method\":");
        write_cstring(&w, m);
        WRITE_LIT(&w, ",\"path\":");
        write_cstring(&w, p);
        /* The numbers by hand: snprintf's %f was a tenth of the line's
         * cost.  duration_ms with three decimals, from microseconds. */
        us = isfinite(seconds) && seconds > 0 && seconds < 1e9
                 ? (unsigned long long)(seconds * 1e6 + 0.5)
                 : 0;
        WRITE_LIT(&w, ",\"status\":");
        write_bytes(&w, nums,
                    write_utoa(nums, (unsigned)(status > 0 ? status : 0)));
        WRITE_LIT(&w, ",\"bytes\":");
        write_bytes(&w, nums, write_utoa(nums, bytes));
        WRITE_LIT(&w, ",\"duration_ms\":");
        n = write_utoa(nums, us / 1000);
        nums[n++] = '.';
        nums[n++] = (char)('0' + us / 100 % 10);
        nums[n++] = (char)('0' + us / 10 % 10);
        nums[n++] = (char)('0' + us % 10);
        write_bytes(&w, nums, n);
        WRITE_LIT(&w, ",\"vehicle_id\":");
        if (vehicle_id != NULL)
            write_cstring(&w, vehicle_id);
        else
            WRITE_LIT(&w, "null");
        WRITE_LIT(&w, ",\"cache\":");
        if (cache != NULL)
            write_cstring(&w, cache);
        else
            WRITE_LIT(&w, "null");
        WRITE_LIT(&w, "}\n");
        return write_finish(&w, NULL);
    }
    {
        char m[32], p[LOG_TEXT_MAX + 1], *line = malloc(512 + LOG_TEXT_MAX);

        if (line == NULL)
            return NULL;
        printable(m, sizeof(m), method);
        printable(p, sizeof(p), path);
        snprintf(line, 512 + LOG_TEXT_MAX, "%s %s %s %d %zu %.3f %s %s\n", t, m,
                 p, status, bytes, seconds * 1e3, vehicle_id ? vehicle_id : "-",
                 cache ? cache : "-");
        return line;
    }
}

char *logline_message(bool json, const char *level, const char *msg)
{
    char t[40];

    timestamp(t, sizeof(t));
    if (json) {
        char m[LOG_TEXT_MAX + 1];
        struct write w;

        if (!write_init(&w, 512, WRITE_UNBOUNDED))
            return NULL;
        ascii_cut(m, sizeof(m), msg);
        WRITE_LIT(&w, "{\"time\":");
        write_cstring(&w, t);
        WRITE_LIT(&w, ",\"level\":");
        write_cstring_ascii(&w, level); /* as JSON_ENSURE_ASCII */
        WRITE_LIT(&w, ",\"msg\":");
        write_cstring(&w, m);
        WRITE_LIT(&w, "}\n");
        return write_finish(&w, NULL);
    }
    {
        /* A message can quote a client (libmicrohttpd's quote the request
         * target): its controls and non-ASCII bytes become '?' as in the
         * access line's path, so no client byte reaches a terminal raw. */
        size_t n = strlen(msg), len = strlen(t) + strlen(level) + n + 4;
        char *m = malloc(n + 1), *line = malloc(len);

        if (m != NULL && line != NULL) {
            ascii_cut(m, n + 1, msg);
            snprintf(line, len, "%s %s %s\n", t, level, m);
        } else {
            free(line);
            line = NULL;
        }
        free(m);
        return line;
    }
}

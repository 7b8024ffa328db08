/*
 * logsink: batched log lines (see src/server/logsink.h).
 *
 * One buffer behind one mutex: the critical section is a memcpy, so two
 * or eight request threads hardly wait on it; the write(2) of a full
 * buffer happens under the mutex too, which keeps the lines in order and
 * whole without a second buffer.
 */
#include "server/logsink.h"

#include <errno.h>
#include <pthread.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t wake;
static pthread_t flusher;
static bool running, stopping;
static int out_fd = 2;
static char buf[LOGSINK_BUFFER];
static size_t used;

/* Writes all n bytes, or gives up on an error other than EINTR (a log
 * that cannot be written must not stop the service). */
static void write_all(const char *p, size_t n)
{
    while (n > 0) {
        ssize_t w = write(out_fd, p, n);

        if (w < 0) {
            if (errno == EINTR)
                continue;
            return;
        }
        p += w;
        n -= (size_t)w;
    }
}

/* With mu held. */
static void flush_locked(void)
{
    if (used > 0) {
        write_all(buf, used);
        used = 0;
    }
}

static void *flush_loop(void *arg)
{
    (void)arg;
    pthread_mutex_lock(&mu);
    while (!stopping) {
        struct timespec at;

        clock_gettime(CLOCK_MONOTONIC, &at);
        at.tv_nsec += LOGSINK_FLUSH_MS * 1000000L;
        if (at.tv_nsec >= 1000000000L) {
            at.tv_sec++;
            at.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&wake, &mu, &at);
        flush_locked();
    }
    pthread_mutex_unlock(&mu);
    return NULL;
}

bool logsink_start(int fd)
{
    pthread_condattr_t ca;
    bool ok = false;

    pthread_mutex_lock(&mu);
    if (running) {
        pthread_mutex_unlock(&mu);
        return true;
    }
    out_fd = fd;
    stopping = false;
    if (pthread_condattr_init(&ca) == 0) {
        if (pthread_condattr_setclock(&ca, CLOCK_MONOTONIC) == 0 &&
            pthread_cond_init(&wake, &ca) == 0) {
            if (pthread_create(&flusher, NULL, flush_loop, NULL) == 0)
                ok = true;
            else
                pthread_cond_destroy(&wake);
        }
        pthread_condattr_destroy(&ca);
    }
    running = ok;
    pthread_mutex_unlock(&mu);
    return ok;
}

void logsink_write(const char *line, size_t n)
{
    pthread_mutex_lock(&mu);
    if (!running) {
        write_all(line, n);
    } else {
        if (used + n > sizeof(buf))
            flush_locked();
        if (n > sizeof(buf)) {
            write_all(line, n);
        } else {
            memcpy(buf + used, line, n);
            used += n;
        }
    }
    pthread_mutex_unlock(&mu);
}

void logsink_flush(void)
{
    pthread_mutex_lock(&mu);
    flush_locked();
    pthread_mutex_unlock(&mu);
}

void logsink_stop(void)
{
    pthread_mutex_lock(&mu);
    if (!running) {
        pthread_mutex_unlock(&mu);
        return;
    }
    stopping = true;
    pthread_cond_signal(&wake);
    pthread_mutex_unlock(&mu);
    pthread_join(flusher, NULL);
    pthread_mutex_lock(&mu);
    flush_locked();
    running = false;
    pthread_cond_destroy(&wake);
    pthread_mutex_unlock(&mu);
}

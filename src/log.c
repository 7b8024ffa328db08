/*
 * log: a double buffer under one mutex.  Callers append and signal; the
 * writer swaps the full buffer for the empty one and writes it outside the
 * lock, so a caller waits only while a buffer is full (backpressure, never
 * loss).  At low load each line still goes out at once.
 */
#include "potholed/log.h"

#include <errno.h>
#include <pthread.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define LOG_BUFFER (1u << 20)

static struct {
    pthread_mutex_t mu;
    pthread_cond_t ready, space;
    char *buf, *spare;
    size_t len;
    bool running, stopping;
    int fd;
    pthread_t thread;
} L = {.mu = PTHREAD_MUTEX_INITIALIZER,
       .ready = PTHREAD_COND_INITIALIZER,
       .space = PTHREAD_COND_INITIALIZER};

static void write_all(int fd, const char *p, size_t n)
{
    while (n > 0) {
        ssize_t w = write(fd, p, n);

        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return; /* stderr is gone: nothing better to do */
        p += w;
        n -= (size_t)w;
    }
}

static void *writer(void *arg)
{
    (void)arg;
    pthread_mutex_lock(&L.mu);
    for (;;) {
        char *out;
        size_t n;

        while (L.len == 0 && !L.stopping)
            pthread_cond_wait(&L.ready, &L.mu);
        if (L.len == 0 && L.stopping)
            break;
        out = L.buf;
        n = L.len;
        L.buf = L.spare;
        L.spare = NULL;
        L.len = 0;
        pthread_cond_broadcast(&L.space);
        pthread_mutex_unlock(&L.mu);
        write_all(L.fd, out, n);
        pthread_mutex_lock(&L.mu);
        L.spare = out;
    }
    pthread_mutex_unlock(&L.mu);
    return NULL;
}

int log_start(int fd)
{
    L.buf = malloc(LOG_BUFFER);
    L.spare = malloc(LOG_BUFFER);
    if (L.buf == NULL || L.spare == NULL) {
        free(L.buf);
        free(L.spare);
        L.buf = L.spare = NULL;
        return -1;
    }
    L.fd = fd;
    L.len = 0;
    L.stopping = false;
    if (pthread_create(&L.thread, NULL, writer, NULL) != 0) {
        free(L.buf);
        free(L.spare);
        L.buf = L.spare = NULL;
        return -1;
    }
    L.running = true;
    return 0;
}

void log_write(const char *line, size_t len)
{
    pthread_mutex_lock(&L.mu);
    if (!L.running || len > LOG_BUFFER) {
        pthread_mutex_unlock(&L.mu);
        write_all(2, line, len);
        return;
    }
    /* Wait for room: the writer frees a whole buffer at a time. */
    while (L.running && L.len + len > LOG_BUFFER)
        pthread_cond_wait(&L.space, &L.mu);
    if (!L.running) {
        pthread_mutex_unlock(&L.mu);
        write_all(2, line, len);
        return;
    }
    memcpy(L.buf + L.len, line, len);
    L.len += len;
    pthread_cond_signal(&L.ready);
    pthread_mutex_unlock(&L.mu);
}

void log_stop(void)
{
    pthread_mutex_lock(&L.mu);
    if (!L.running) {
        pthread_mutex_unlock(&L.mu);
        return;
    }
    L.stopping = true;
    pthread_cond_signal(&L.ready);
    pthread_mutex_unlock(&L.mu);
    pthread_join(L.thread, NULL);
    pthread_mutex_lock(&L.mu);
    L.running = false;
    pthread_cond_broadcast(&L.space);
    free(L.buf);
    free(L.spare);
    L.buf = L.spare = NULL;
    pthread_mutex_unlock(&L.mu);
}

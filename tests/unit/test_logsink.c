/*
 * test_logsink: the daemon's batched stderr (src/server/logsink.c), written to
 * a temporary file: every line arrives whole and once, each thread's lines in
 * its order, a line longer than the buffer too, lines reach the file by the
 * flusher alone (no flush call) within a bounded wait, and logsink_stop
 * leaves nothing behind.
 */
#include <criterion/criterion.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "server/logsink.h"

static int temp_fd(char *path)
{
    int fd;

    strcpy(path, "/tmp/potholed-logsink-XXXXXX");
    fd = mkstemp(path);
    cr_assert_geq(fd, 0);
    return fd;
}

static char *read_all(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    long n;

    cr_assert_not_null(f);
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = malloc((size_t)n + 1);
    cr_assert_not_null(buf);
    cr_assert_eq(fread(buf, 1, (size_t)n, f), (size_t)n);
    buf[n] = '\0';
    fclose(f);
    *len = (size_t)n;
    return buf;
}

enum { THREADS = 4, LINES = 5000 };

static void *writer(void *arg)
{
    int t = (int)(intptr_t)arg;

    for (int i = 0; i < LINES; i++) {
        char line[64];
        int n = snprintf(line, sizeof(line), "thread %d line %d\n", t, i);

        logsink_write(line, (size_t)n);
    }
    return NULL;
}

Test(logsink, concurrent_lines_arrive_whole_once_and_in_order)
{
    char path[64], *all, *line, *next;
    int fd = temp_fd(path), last[THREADS];
    pthread_t th[THREADS];
    size_t len, count = 0;

    cr_assert(logsink_start(fd));
    for (int t = 0; t < THREADS; t++)
        cr_assert_eq(pthread_create(&th[t], NULL, writer, (void *)(intptr_t)t),
                     0);
    for (int t = 0; t < THREADS; t++)
        pthread_join(th[t], NULL);
    logsink_stop();
    all = read_all(path, &len);
    for (int t = 0; t < THREADS; t++)
        last[t] = -1;
    for (line = all; *line; line = next) {
        int t, i;

        next = strchr(line, '\n');
        cr_assert_not_null(next, "a line without its newline");
        *next++ = '\0';
        cr_assert_eq(sscanf(line, "thread %d line %d", &t, &i), 2,
                     "a torn line: '%s'", line);
        cr_assert(t >= 0 && t < THREADS);
        cr_assert_eq(i, last[t] + 1, "thread %d: line %d after %d", t, i,
                     last[t]);
        last[t] = i;
        count++;
    }
    cr_expect_eq(count, (size_t)THREADS * LINES);
    free(all);
    close(fd);
    unlink(path);
}

Test(logsink, the_flusher_writes_without_being_asked)
{
    char path[64];
    int fd = temp_fd(path);
    struct stat st;
    struct timespec nap = {0, 10 * 1000000L};
    int waited = 0;

    cr_assert(logsink_start(fd));
    logsink_write("one line\n", 9);
    /* LOGSINK_FLUSH_MS is 50 ms; 5 s leaves room for a loaded machine. */
    do {
        nanosleep(&nap, NULL);
        cr_assert_eq(fstat(fd, &st), 0);
    } while (st.st_size == 0 && ++waited < 500);
    cr_expect_eq(st.st_size, 9, "nothing reached the file in 5 s");
    logsink_stop();
    close(fd);
    unlink(path);
}

Test(logsink, a_line_longer_than_the_buffer_keeps_its_place)
{
    char path[64], *big, *all;
    int fd = temp_fd(path);
    size_t n = LOGSINK_BUFFER * 2 + 17, len;

    big = malloc(n);
    cr_assert_not_null(big);
    memset(big, 'x', n - 1);
    big[n - 1] = '\n';
    cr_assert(logsink_start(fd));
    logsink_write("before\n", 7);
    logsink_write(big, n);
    logsink_write("after\n", 6);
    logsink_stop();
    all = read_all(path, &len);
    cr_assert_eq(len, 7 + n + 6);
    cr_expect_eq(memcmp(all, "before\n", 7), 0);
    cr_expect_eq(memcmp(all + 7, big, n), 0);
    cr_expect_eq(memcmp(all + 7 + n, "after\n", 6), 0);
    free(all);
    free(big);
    close(fd);
    unlink(path);
}

Test(logsink, stopped_it_writes_at_once)
{
    char path[64], *all;
    int fd = temp_fd(path);
    struct stat st;
    size_t len;

    cr_assert(logsink_start(fd));
    logsink_write("buffered\n", 9);
    logsink_flush();
    cr_assert_eq(fstat(fd, &st), 0);
    cr_expect_eq(st.st_size, 9, "logsink_flush left the line buffered");
    logsink_stop();
    logsink_stop(); /* twice is harmless */
    /* Stopped: to the same descriptor, unbuffered. */
    logsink_write("direct\n", 7);
    cr_assert_eq(fstat(fd, &st), 0);
    cr_expect_eq(st.st_size, 16);
    all = read_all(path, &len);
    cr_expect_str_eq(all, "buffered\ndirect\n");
    free(all);
    close(fd);
    unlink(path);
}

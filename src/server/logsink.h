/*
 * logsink: the daemon's stderr, batched.
 *
 * Every log line of `potholed serve` (the access log, libmicrohttpd's
 * warnings, the lifecycle messages) goes through logsink_write.  Once
 * logsink_start has run, lines are gathered in one bounded buffer and
 * written whole, in the order they were given, by whichever comes first:
 * the buffer filling up, or a flusher thread every LOGSINK_FLUSH_MS.  One
 * write(2) a line was the only system call a request made beyond the bare
 * server's (strace, docs/performance.md); batched, it is one write for
 * hundreds of lines.  The price: a line can
 * reach stderr up to LOGSINK_FLUSH_MS late, and lines still in the buffer
 * are lost if the process is killed (SIGKILL, a crash).  logsink_stop
 * flushes everything, so a drained exit loses nothing.
 *
 * Before logsink_start and after logsink_stop, logsink_write writes each
 * line at once (to stderr before any start, afterwards to the descriptor
 * of the last start).  All functions are thread-safe; lines are never
 * interleaved.
 */
#ifndef POTHOLED_LOGSINK_H
#define POTHOLED_LOGSINK_H

#include <stdbool.h>
#include <stddef.h>

/* How late a buffered line may reach stderr, and the buffer's size. */
#define LOGSINK_FLUSH_MS 50
#define LOGSINK_BUFFER   (64 * 1024)

/* Starts batching to fd.  Returns false (and stays unbuffered) when the
 * flusher thread cannot be created. */
bool logsink_start(int fd);

/* Appends the n bytes of line (one or more whole lines; borrowed). */
void logsink_write(const char *line, size_t n);

/* Writes what is buffered now. */
void logsink_flush(void);

/* Flushes, stops the flusher thread, and writes unbuffered again. */
void logsink_stop(void);

#endif

/*
 * log: the daemon's lines on stderr (the access log and its own messages),
 * handed to one writer thread so that many requests' lines go out in one
 * write(2) under load instead of one system call each.  Lines keep their
 * order; none is dropped (a full buffer makes the caller wait).  Before
 * log_start and after log_stop, lines are written at once.
 */
#ifndef POTHOLED_LOG_H
#define POTHOLED_LOG_H

#include <stddef.h>

/* Starts the writer thread for fd.  Returns 0, or -1 (then lines are
 * written directly, as before log_start). */
int log_start(int fd);

/* Queues one whole line (it must end in '\n'). */
void log_write(const char *line, size_t len);

/* Writes what is queued and stops the writer thread. */
void log_stop(void);

#endif

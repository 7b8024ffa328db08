/*
 * pool: see src/server/pool.h.  One mutex and one condition: the jobs are
 * milliseconds to a second of arithmetic each, so the lock is never the
 * bottleneck.
 */
#include "server/pool.h"

#include <pthread.h>
#include <stdlib.h>

struct pool {
    pthread_mutex_t lock;
    pthread_cond_t ready;
    struct pool_job *head, *tail; /* waiting, oldest first */
    size_t queued, limit;
    size_t idle; /* threads waiting for a job */
    bool stopping;
    size_t nthreads;
    pthread_t threads[];
};

static void *worker(void *arg)
{
    struct pool *p = arg;

    pthread_mutex_lock(&p->lock);
    for (;;) {
        struct pool_job *j;

        while (p->head == NULL && !p->stopping) {
            p->idle++;
            pthread_cond_wait(&p->ready, &p->lock);
            p->idle--;
        }
        if (p->stopping)
            break;
        j = p->head;
        p->head = j->next;
        if (p->head == NULL)
            p->tail = NULL;
        p->queued--;
        pthread_mutex_unlock(&p->lock);
        j->run(j, false); /* may free j */
        pthread_mutex_lock(&p->lock);
    }
    pthread_mutex_unlock(&p->lock);
    return NULL;
}

struct pool *pool_start(size_t workers, size_t queue_limit)
{
    struct pool *p = calloc(1, sizeof(*p) + workers * sizeof(pthread_t));

    if (p == NULL || workers == 0) {
        free(p);
        return NULL;
    }
    pthread_mutex_init(&p->lock, NULL);
    pthread_cond_init(&p->ready, NULL);
    p->limit = queue_limit;
    for (; p->nthreads < workers; p->nthreads++)
        if (pthread_create(&p->threads[p->nthreads], NULL, worker, p) != 0)
            break;
    if (p->nthreads == 0) {
        pthread_cond_destroy(&p->ready);
        pthread_mutex_destroy(&p->lock);
        free(p);
        return NULL;
    }
    return p;
}

bool pool_submit(struct pool *p, struct pool_job *job)
{
    bool ok;

    pthread_mutex_lock(&p->lock);
    /* The idle threads take a job each at once: only the jobs beyond
     * them wait, and --queue-limit bounds those. */
    ok = !p->stopping && p->queued < p->limit + p->idle;
    if (ok) {
        job->next = NULL;
        if (p->tail != NULL)
            p->tail->next = job;
        else
            p->head = job;
        p->tail = job;
        p->queued++;
        pthread_cond_signal(&p->ready);
    }
    pthread_mutex_unlock(&p->lock);
    return ok;
}

size_t pool_queued(struct pool *p)
{
    size_t n, idle;

    pthread_mutex_lock(&p->lock);
    n = p->queued;
    idle = p->idle;
    pthread_mutex_unlock(&p->lock);
    /* Jobs an idle thread is about to take are not waiting. */
    return n > idle ? n - idle : 0;
}

void pool_stop(struct pool *p)
{
    struct pool_job *j;

    if (p == NULL)
        return;
    pthread_mutex_lock(&p->lock);
    p->stopping = true;
    pthread_cond_broadcast(&p->ready);
    j = p->head;
    p->head = p->tail = NULL;
    p->queued = 0;
    pthread_mutex_unlock(&p->lock);
    for (size_t i = 0; i < p->nthreads; i++)
        pthread_join(p->threads[i], NULL);
    while (j != NULL) {
        struct pool_job *next = j->next;

        j->run(j, true); /* may free j */
        j = next;
    }
    pthread_cond_destroy(&p->ready);
    pthread_mutex_destroy(&p->lock);
    free(p);
}

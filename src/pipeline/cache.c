/*
 * cache: an open hash table (chained, power-of-two buckets) plus a doubly
 * linked LRU list, under one mutex.  The critical sections are a lookup or
 * a splice; decompositions are computed outside the lock by the caller.
 */
#include "pipeline/cache.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

struct ph_cache_entry {
    char id[PH_VEHICLE_ID_LEN + 1];
    struct ph_modal md;
    char *text; /* the encoded modal members, or NULL (owned) */
    size_t text_len;
    size_t bytes;
    atomic_size_t refs;
    struct ph_cache_entry *next_in_bucket;
    struct ph_cache_entry *prev, *next; /* LRU: head is the most recent */
};

struct ph_cache {
    pthread_mutex_t lock;
    struct ph_cache_entry **buckets;
    size_t nbuckets; /* power of two */
    struct ph_cache_entry *head, *tail;
    struct ph_cache_stats st;
};

struct ph_cache *cache_new(size_t max_entries, size_t max_bytes)
{
    struct ph_cache *c = calloc(1, sizeof(*c));
    size_t nb = 16;

    if (c == NULL)
        return NULL;
    while (nb < max_entries && nb < ((size_t)1 << 24))
        nb <<= 1;
    c->buckets = calloc(nb, sizeof(*c->buckets));
    if (c->buckets == NULL || pthread_mutex_init(&c->lock, NULL) != 0) {
        free(c->buckets);
        free(c);
        return NULL;
    }
    c->nbuckets = nb;
    c->st.max_entries = max_entries ? max_entries : 1;
    c->st.max_bytes = max_bytes;
    return c;
}

static void entry_free(struct ph_cache_entry *e)
{
    modal_free(&e->md);
    free(e->text);
    free(e);
}

void cache_unref(struct ph_cache_entry *e)
{
    if (e != NULL && atomic_fetch_sub(&e->refs, 1) == 1)
        entry_free(e);
}

void cache_free(struct ph_cache *c)
{
    struct ph_cache_entry *e, *next;

    if (c == NULL)
        return;
    for (e = c->head; e != NULL; e = next) {
        next = e->next;
        cache_unref(e); /* the cache's own reference */
    }
    pthread_mutex_destroy(&c->lock);
    free(c->buckets);
    free(c);
}

/* FNV-1a of the hex id (already uniformly distributed, but cheap). */
static size_t bucket_of(const struct ph_cache *c, const char *id)
{
    uint64_t h = 1469598103934665603ULL;

    for (const char *p = id; *p; p++)
        h = (h ^ (unsigned char)*p) * 1099511628211ULL;
    return (size_t)h & (c->nbuckets - 1);
}

static struct ph_cache_entry *find(struct ph_cache *c, const char *id)
{
    struct ph_cache_entry *e = c->buckets[bucket_of(c, id)];

    while (e != NULL && strcmp(e->id, id) != 0)
        e = e->next_in_bucket;
    return e;
}

static void lru_unlink(struct ph_cache *c, struct ph_cache_entry *e)
{
    if (e->prev)
        e->prev->next = e->next;
    else
        c->head = e->next;
    if (e->next)
        e->next->prev = e->prev;
    else
        c->tail = e->prev;
    e->prev = e->next = NULL;
}

static void lru_push_front(struct ph_cache *c, struct ph_cache_entry *e)
{
    e->prev = NULL;
    e->next = c->head;
    if (c->head)
        c->head->prev = e;
    c->head = e;
    if (c->tail == NULL)
        c->tail = e;
}

/* Unlinks e from the table and the list, and drops the cache's reference. */
static void evict(struct ph_cache *c, struct ph_cache_entry *e)
{
    struct ph_cache_entry **pp = &c->buckets[bucket_of(c, e->id)];

    while (*pp != e)
        pp = &(*pp)->next_in_bucket;
    *pp = e->next_in_bucket;
    lru_unlink(c, e);
    c->st.entries--;
    c->st.bytes -= e->bytes;
    c->st.evictions++;
    cache_unref(e);
}

struct ph_cache_entry *cache_get(struct ph_cache *c, const char *id)
{
    struct ph_cache_entry *e;

    pthread_mutex_lock(&c->lock);
    e = find(c, id);
    if (e != NULL) {
        atomic_fetch_add(&e->refs, 1);
        lru_unlink(c, e);
        lru_push_front(c, e);
        c->st.hits++;
    } else {
        c->st.misses++;
    }
    pthread_mutex_unlock(&c->lock);
    return e;
}

struct ph_cache_entry *cache_put(struct ph_cache *c, const char *id,
                                 struct ph_modal *md, bool *inserted)
{
    return cache_put_text(c, id, md, NULL, 0, inserted);
}

struct ph_cache_entry *cache_put_text(struct ph_cache *c, const char *id,
                                      struct ph_modal *md, char *text,
                                      size_t text_len, bool *inserted)
{
    struct ph_cache_entry *e = calloc(1, sizeof(*e)), *old;
    size_t b;

    *inserted = false;
    if (e == NULL) {
        modal_free(md);
        free(text);
        return NULL;
    }
    memcpy(e->id, id, PH_VEHICLE_ID_LEN + 1);
    e->md = *md;
    memset(md, 0, sizeof(*md));
    e->text = text;
    e->text_len = text != NULL ? text_len : 0;
    e->bytes = sizeof(*e) + e->md.bytes + e->text_len;
    atomic_init(&e->refs, 1); /* the caller's */
    if (c == NULL)
        return e; /* no cache (the command line): the caller's alone */

    pthread_mutex_lock(&c->lock);
    old = find(c, id);
    if (old != NULL) {
        /* Another request decomposed the same vehicle meanwhile. */
        atomic_fetch_add(&old->refs, 1);
        lru_unlink(c, old);
        lru_push_front(c, old);
        pthread_mutex_unlock(&c->lock);
        entry_free(e);
        return old;
    }
    if (e->bytes <= c->st.max_bytes) {
        while (c->tail != NULL && (c->st.entries + 1 > c->st.max_entries ||
                                   c->st.bytes + e->bytes > c->st.max_bytes))
            evict(c, c->tail);
        b = bucket_of(c, id);
        e->next_in_bucket = c->buckets[b];
        c->buckets[b] = e;
        lru_push_front(c, e);
        atomic_fetch_add(&e->refs, 1); /* the cache's */
        c->st.entries++;
        c->st.bytes += e->bytes;
        c->st.insertions++;
        *inserted = true;
    }
    pthread_mutex_unlock(&c->lock);
    return e;
}

const struct ph_modal *cache_entry_modal(const struct ph_cache_entry *e)
{
    return &e->md;
}

const char *cache_entry_id(const struct ph_cache_entry *e)
{
    return e->id;
}

size_t cache_entry_bytes(const struct ph_cache_entry *e)
{
    return e->bytes;
}

const char *cache_entry_text(const struct ph_cache_entry *e, size_t *len)
{
    *len = e->text_len;
    return e->text;
}

void cache_stats(struct ph_cache *c, struct ph_cache_stats *out)
{
    pthread_mutex_lock(&c->lock);
    *out = c->st;
    pthread_mutex_unlock(&c->lock);
}

bool cache_dimensions(struct ph_cache *c, const char *id, size_t *n, size_t *m)
{
    struct ph_cache_entry *e;

    if (c == NULL)
        return false;
    pthread_mutex_lock(&c->lock);
    e = find(c, id);
    if (e != NULL) {
        *n = e->md.n;
        *m = e->md.m;
    }
    pthread_mutex_unlock(&c->lock);
    return e != NULL;
}

bool cache_holds(struct ph_cache *c, const char *id)
{
    bool held;

    pthread_mutex_lock(&c->lock);
    held = find(c, id) != NULL;
    pthread_mutex_unlock(&c->lock);
    return held;
}

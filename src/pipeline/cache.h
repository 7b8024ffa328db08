/*
 * cache: a bounded LRU of modal decompositions keyed by vehicle_id, safe
 * under concurrent requests.
 *
 * It is bounded both in entries and in bytes (each entry counts the bytes
 * of the matrices its decomposition holds, struct ph_modal.bytes).  Entries
 * are reference-counted (lwan's cache entries): cache_get and cache_put
 * hand out a reference the caller must give back with cache_unref;
 * eviction only unlinks an entry, and the last reference frees it, so a
 * handler never reads freed memory whatever the other threads evict.
 */
#ifndef POTHOLED_CACHE_H
#define POTHOLED_CACHE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "pipeline/hash.h"
#include "potholed/modal.h"

struct ph_cache;
struct ph_cache_entry;

struct ph_cache_stats {
    uint64_t hits, misses, evictions, insertions;
    size_t entries, bytes;
    size_t max_entries, max_bytes;
};

/* A new empty cache (NULL when out of memory).  max_entries >= 1. */
struct ph_cache *cache_new(size_t max_entries, size_t max_bytes);

/* Frees the cache; entries still referenced are freed by their last
 * cache_unref. */
void cache_free(struct ph_cache *c);

/*
 * The entry of id with a new reference (counted as a hit, and made the most
 * recently used), or NULL (counted as a miss).
 */
struct ph_cache_entry *cache_get(struct ph_cache *c, const char *id);

/*
 * Inserts a decomposition, stealing *md (which is zeroed).  Returns a
 * referenced entry: the new one, or the one another thread inserted for the
 * same id meanwhile (then *md is freed), or, when the decomposition alone
 * exceeds the byte bound, an entry that is not cached but still valid until
 * its unref.  *inserted tells whether the cache now holds it because of this
 * call.  NULL only when out of memory (then *md is freed).
 */
struct ph_cache_entry *cache_put(struct ph_cache *c, const char *id,
                                 struct ph_modal *md, bool *inserted);

/*
 * cache_put with the entry's text: the modal members of the answers as the
 * codec encodes them (codec_encode_modal), text_len bytes, stolen (freed
 * with the entry, or at once when NULL is returned; may be NULL).  Every
 * answer about a vehicle starts with the same members, so a hit copies
 * them instead of formatting some thirty numbers again; the entry's bytes
 * count them.  With c NULL (the command line, which has no cache) it
 * returns an entry held by the caller alone (*inserted false).
 */
struct ph_cache_entry *cache_put_text(struct ph_cache *c, const char *id,
                                      struct ph_modal *md, char *text,
                                      size_t text_len, bool *inserted);

/* Gives back a reference; the last one frees the entry. */
void cache_unref(struct ph_cache_entry *e);

/* Borrowed views of an entry, valid while the caller holds a reference. */
const struct ph_modal *cache_entry_modal(const struct ph_cache_entry *e);
const char *cache_entry_id(const struct ph_cache_entry *e);
/* The bytes the entry counts against the cache's bound. */
size_t cache_entry_bytes(const struct ph_cache_entry *e);
/* The entry's text and its length, or NULL (and 0) when it has none. */
const char *cache_entry_text(const struct ph_cache_entry *e, size_t *len);

void cache_stats(struct ph_cache *c, struct ph_cache_stats *out);

/* The DOFs and contacts of id's decomposition when id is cached, without
 * counting a hit or a miss or touching its recency; false when it is not
 * (or c is NULL). */
bool cache_dimensions(struct ph_cache *c, const char *id, size_t *n, size_t *m);

/* Whether id is cached now, without counting a hit or a miss. */
bool cache_holds(struct ph_cache *c, const char *id);

#endif

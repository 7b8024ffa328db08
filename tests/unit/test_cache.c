/*
 * test_cache: the bounded LRU of decompositions: both bounds, the LRU
 * order, reference counting across eviction, races on the same id, and a
 * threaded hammer for the locking.
 */
#include <criterion/criterion.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "fixtures.h"
#include "pipeline/cache.h"

/* A real decomposition under a made-up id "<c> x 64". */
static void put(struct ph_cache *c, char ch, struct ph_cache_entry **out)
{
    struct ph_vehicle v;
    struct ph_modal md;
    char id[65];
    bool inserted;
    struct ph_cache_entry *e;

    memset(id, ch, 64);
    id[64] = '\0';
    fx_quarter_car(&v, 8e6);
    fx_modal(&v, &md);
    vehicle_free(&v);
    e = cache_put(c, id, &md, &inserted);
    cr_assert_not_null(e);
    cr_assert_null(md.omega, "cache_put steals the decomposition");
    if (out != NULL)
        *out = e;
    else
        cache_unref(e);
}

static struct ph_cache_entry *get(struct ph_cache *c, char ch)
{
    char id[65];

    memset(id, ch, 64);
    id[64] = '\0';
    return cache_get(c, id);
}

Test(cache, miss_then_hit_and_counts)
{
    struct ph_cache *c = cache_new(8, 1 << 20);
    struct ph_cache_entry *e;
    struct ph_cache_stats st;

    cr_assert_not_null(c);
    cr_expect_null(get(c, 'a'));
    put(c, 'a', NULL);
    e = get(c, 'a');
    cr_assert_not_null(e);
    cr_expect_eq(cache_entry_modal(e)->n, 2);
    cr_expect_eq(cache_entry_id(e)[0], 'a');
    cache_unref(e);
    cache_stats(c, &st);
    cr_expect_eq(st.hits, 1);
    cr_expect_eq(st.misses, 1);
    cr_expect_eq(st.entries, 1);
    cr_expect_gt(st.bytes, 0);
    cache_free(c);
}

Test(cache, entry_bound_evicts_the_least_recently_used)
{
    struct ph_cache *c = cache_new(2, 1 << 20);
    struct ph_cache_entry *e;
    struct ph_cache_stats st;

    put(c, 'a', NULL);
    put(c, 'b', NULL);
    e = get(c, 'a'); /* a is now the most recent */
    cache_unref(e);
    put(c, 'c', NULL); /* evicts b */
    cache_stats(c, &st);
    cr_expect_eq(st.entries, 2);
    cr_expect_eq(st.evictions, 1);
    e = get(c, 'b');
    cr_expect_null(e);
    e = get(c, 'a');
    cr_expect_not_null(e);
    cache_unref(e);
    e = get(c, 'c');
    cr_expect_not_null(e);
    cache_unref(e);
    cache_free(c);
}

Test(cache, byte_bound_holds)
{
    struct ph_cache *probe = cache_new(8, 1 << 20), *c;
    struct ph_cache_stats st;
    size_t one;

    put(probe, 'a', NULL);
    cache_stats(probe, &st);
    one = st.bytes;
    cache_free(probe);

    c = cache_new(100, 3 * one); /* room for three */
    for (char ch = 'a'; ch < 'a' + 10; ch++) {
        put(c, ch, NULL);
        cache_stats(c, &st);
        cr_expect_leq(st.bytes, 3 * one);
    }
    cr_expect_eq(st.entries, 3);
    cr_expect_eq(st.evictions, 7);
    cache_free(c);
}

Test(cache, an_entry_over_the_byte_bound_is_served_but_not_kept)
{
    struct ph_cache *c = cache_new(8, 64);
    struct ph_cache_entry *e;
    struct ph_cache_stats st;

    put(c, 'a', &e);
    cr_expect_eq(cache_entry_modal(e)->n, 2);
    cache_stats(c, &st);
    cr_expect_eq(st.entries, 0);
    cr_expect_null(get(c, 'a'));
    cache_unref(e); /* the last reference frees it (valgrind checks) */
    cache_free(c);
}

Test(cache, eviction_never_frees_what_a_reader_holds)
{
    struct ph_cache *c = cache_new(1, 1 << 20);
    struct ph_cache_entry *held;

    put(c, 'a', &held);
    put(c, 'b', NULL); /* evicts a while it is held */
    cr_expect_null(get(c, 'a'));
    /* Still readable: the reader's reference keeps it alive. */
    cr_expect_eq(cache_entry_modal(held)->n, 2);
    cr_expect_gt(cache_entry_modal(held)->omega[1], 0);
    cache_unref(held);
    cache_free(c);
}

Test(cache, a_second_put_of_the_same_id_returns_the_first)
{
    struct ph_cache *c = cache_new(8, 1 << 20);
    struct ph_cache_entry *a, *b;
    struct ph_cache_stats st;

    put(c, 'a', &a);
    put(c, 'a', &b);
    cr_expect_eq(a, b);
    cache_stats(c, &st);
    cr_expect_eq(st.entries, 1);
    cache_unref(a);
    cache_unref(b);
    cache_free(c);
}

Test(cache, entries_outlive_the_cache)
{
    struct ph_cache *c = cache_new(8, 1 << 20);
    struct ph_cache_entry *e;

    put(c, 'a', &e);
    cache_free(c);
    cr_expect_eq(cache_entry_modal(e)->m, 1);
    cache_unref(e);
}

struct hammer {
    struct ph_cache *c;
    int seed;
};

static void *hammer(void *arg)
{
    struct hammer *h = arg;
    unsigned s = (unsigned)h->seed;

    for (int i = 0; i < 400; i++) {
        char ch = (char)('a' + (s = s * 1103515245u + 12345u) % 12);
        struct ph_cache_entry *e = get(h->c, ch);

        if (e == NULL) {
            struct ph_vehicle v;
            struct ph_modal md;
            char id[65];
            bool ins;

            memset(id, ch, 64);
            id[64] = '\0';
            fx_quarter_car(&v, 8e6);
            fx_modal(&v, &md);
            vehicle_free(&v);
            e = cache_put(h->c, id, &md, &ins);
        }
        if (e == NULL || cache_entry_id(e)[0] != ch ||
            cache_entry_modal(e)->n != 2)
            return (void *)1;
        cache_unref(e);
    }
    return NULL;
}

/* Eight threads over twelve ids in a cache of five: constant eviction. */
Test(cache, concurrent_readers_and_writers)
{
    struct ph_cache *c = cache_new(5, 1 << 20);
    pthread_t t[8];
    struct hammer h[8];
    struct ph_cache_stats st;

    for (int i = 0; i < 8; i++) {
        h[i] = (struct hammer){c, i + 1};
        cr_assert_eq(pthread_create(&t[i], NULL, hammer, &h[i]), 0);
    }
    for (int i = 0; i < 8; i++) {
        void *r;

        pthread_join(t[i], &r);
        cr_expect_null(r, "thread %d saw a wrong entry", i);
    }
    cache_stats(c, &st);
    cr_expect_leq(st.entries, 5);
    cr_expect_eq(st.hits + st.misses, 8 * 400);
    cr_expect_gt(st.evictions, 0);
    cache_free(c);
}

Test(cache, an_entry_text_is_kept_and_counted)
{
    struct ph_cache *c = cache_new(8, 1 << 20);
    struct ph_cache_entry *e, *plain;
    struct ph_cache_stats st;
    struct ph_vehicle v;
    struct ph_modal md;
    char id[65], *text = strdup("\"vehicle_id\":\"bbbb\"");
    const char *got;
    size_t len = 0, before;
    bool inserted;

    cr_assert_not_null(c);
    cr_assert_not_null(text);
    put(c, 'a', &plain);
    cr_expect_null(cache_entry_text(plain, &len), "cache_put keeps no text");
    cr_expect_eq(len, 0);
    cache_stats(c, &st);
    before = st.bytes;
    cr_expect_eq(before, cache_entry_bytes(plain));

    memset(id, 'b', 64);
    id[64] = '\0';
    fx_quarter_car(&v, 8e6);
    fx_modal(&v, &md);
    vehicle_free(&v);
    e = cache_put_text(c, id, &md, text, strlen(text), &inserted);
    cr_assert_not_null(e);
    cr_expect(inserted);
    got = cache_entry_text(e, &len);
    cr_expect_eq(got, text, "the text is stolen, not copied");
    cr_expect_eq(len, strlen("\"vehicle_id\":\"bbbb\""));
    /* The same vehicle with its text counts exactly the text more. */
    cr_expect_eq(cache_entry_bytes(e), cache_entry_bytes(plain) + len);
    cache_stats(c, &st);
    cr_expect_eq(st.bytes, before + cache_entry_bytes(e));
    cache_unref(plain);
    cache_unref(e);
    cache_free(c); /* frees the text with the entry (valgrind checks) */
}

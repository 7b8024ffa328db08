/*
 * jsonread: the codec's JSON reader, part of the codec.  It reads what
 * jansson's json_loadb reads with JSON_REJECT_DUPLICATES | JSON_DECODE_ANY,
 * into a read-only tree of its own that lives in an arena of the calling
 * thread (src/json/read.c says what it refuses and why).
 */
#ifndef POTHOLED_JSONREAD_H
#define POTHOLED_JSONREAD_H

#include <stdbool.h>
#include <stddef.h>
#include <string.h>

/* Objects and arrays nested deeper than this are refused.  The deepest
 * valid document (a matrix inside a vehicle inside a request) is 4. */
#define JSONREAD_MAX_DEPTH 64

struct jsonread_error {
    int line, column;  /* 1-based, of the first offending byte         */
    size_t position;   /* its byte offset                              */
    bool overflow;     /* a number outside the range of its type       */
    char pointer[256]; /* when overflow: the number's JSON Pointer     */
    char text[96];     /* what is wrong, in a few words                */
};

enum jv_type {
    JV_NULL,
    JV_FALSE,
    JV_TRUE,
    JV_INTEGER, /* no fraction and no exponent, within 64 bits */
    JV_REAL,
    JV_STRING,
    JV_ARRAY,
    JV_OBJECT
};

struct jv;

struct jv_member {
    const char *key; /* NUL-terminated (the reader refuses \u0000) */
    const struct jv *value;
};

/* A value of the tree.  Everything it points to is in the same arena. */
struct jv {
    enum jv_type type;
    size_t n; /* bytes of a string, elements of an array, members of an
                 object (in document order) */
    union {
        long long i;
        double r;
        const char *s; /* NUL-terminated */
        const struct jv *const *items;
        const struct jv_member *members;
    } u;
};

/*
 * The value of the len bytes at buf (no NUL needed; a NUL byte is an error
 * like any other stray byte), or NULL with *err filled.  The tree belongs
 * to the calling thread until jsonread_release: it lives in that thread's
 * arena, or in malloc'd blocks when the thread holds another tree.
 */
const struct jv *jsonread_load(const char *buf, size_t len,
                               struct jsonread_error *err);

/* Frees the tree of jsonread_load (NULL: nothing), on the thread that
 * loaded it. */
void jsonread_release(const struct jv *root);

/* --- reading the tree: NULL is no value, of no type --------------------- */

static inline bool jv_is_object(const struct jv *v)
{
    return v != NULL && v->type == JV_OBJECT;
}

static inline bool jv_is_array(const struct jv *v)
{
    return v != NULL && v->type == JV_ARRAY;
}

static inline bool jv_is_string(const struct jv *v)
{
    return v != NULL && v->type == JV_STRING;
}

static inline bool jv_is_integer(const struct jv *v)
{
    return v != NULL && v->type == JV_INTEGER;
}

static inline bool jv_is_number(const struct jv *v)
{
    return v != NULL && (v->type == JV_INTEGER || v->type == JV_REAL);
}

/* A number's value (an integer converted), else 0. */
static inline double jv_number(const struct jv *v)
{
    return v == NULL               ? 0.0
           : v->type == JV_REAL    ? v->u.r
           : v->type == JV_INTEGER ? (double)v->u.i
                                   : 0.0;
}

/* An integer's value, else 0. */
static inline long long jv_integer(const struct jv *v)
{
    return jv_is_integer(v) ? v->u.i : 0;
}

/* A string's text, else NULL. */
static inline const char *jv_string(const struct jv *v)
{
    return jv_is_string(v) ? v->u.s : NULL;
}

/* Elements of an array or members of an object, else 0. */
static inline size_t jv_size(const struct jv *v)
{
    return jv_is_array(v) || jv_is_object(v) ? v->n : 0;
}

/* Element i of an array, or NULL. */
static inline const struct jv *jv_at(const struct jv *a, size_t i)
{
    return jv_is_array(a) && i < a->n ? a->u.items[i] : NULL;
}

/* The member key of an object, or NULL.  A linear search: the objects of
 * the contract have a dozen members at most, and each is looked up once. */
static inline const struct jv *jv_get(const struct jv *o, const char *key)
{
    if (!jv_is_object(o))
        return NULL;
    for (size_t i = 0; i < o->n; i++)
        if (o->u.members[i].key[0] == key[0] &&
            strcmp(o->u.members[i].key, key) == 0)
            return o->u.members[i].value;
    return NULL;
}

#endif

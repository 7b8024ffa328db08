/*
 * jsonread: the codec's JSON reader, part of the codec (the one other file
 * that includes jansson.h).  It reads what json_loadb reads with
 * JSON_REJECT_DUPLICATES | JSON_DECODE_ANY into the same jansson tree, a
 * fifth of the instructions (src/jsonread.c says what it refuses and why).
 */
#ifndef POTHOLED_JSONREAD_H
#define POTHOLED_JSONREAD_H

#include <jansson.h>
#include <stdbool.h>
#include <stddef.h>

/* Objects and arrays nested deeper than this are refused.  The deepest
 * valid document (a matrix inside a vehicle inside a request) is 4. */
#define JSONREAD_MAX_DEPTH 64

struct jsonread_error {
    int line, column;   /* 1-based, of the first offending byte         */
    size_t position;    /* its byte offset                              */
    bool overflow;      /* a number outside the range of its type       */
    char pointer[256];  /* when overflow: the number's JSON Pointer     */
    char text[96];      /* what is wrong, in a few words                */
};

/*
 * The value of the len bytes at buf (no NUL needed; a NUL byte is an error
 * like any other stray byte), owned by the caller until jsonread_release;
 * or NULL with *err filled.
 *
 * The tree is read-only, and belongs to the calling thread: it lives in
 * that thread's arena (src/jsonread.c), which jsonread_release empties
 * without visiting the tree, so nothing may be added to it, taken out of
 * it (json_incref) or released on another thread.  A thread that loads a
 * second tree before releasing the first gets it in malloc'd memory.
 */
json_t *jsonread_load(const char *buf, size_t len, struct jsonread_error *err);

/* Frees the tree root of jsonread_load (NULL: nothing).  On a tree of the
 * arena that is a reset; on any other it is json_decref. */
void jsonread_release(json_t *root);

#endif

/*
 * message: the network-free request and reply that the HTTP layer
 * translates from and to libmicrohttpd, and the helpers that fill a reply.
 * Handlers see only these structs, so the Criterion suites call them
 * without a socket.
 */
#ifndef POTHOLED_MESSAGE_H
#define POTHOLED_MESSAGE_H

#include <stddef.h>

#include "pipeline/hash.h"
#include "potholed/error.h"
#include "server/routes.h"

/* One request as the handlers see it; every pointer is borrowed. */
struct ph_http_request {
    const char *method;       /* "GET", "POST", ...                  */
    const char *path;         /* without the query                   */
    const char *content_type; /* NULL when absent                    */
    const char *body;         /* NULL when there is none             */
    size_t body_len;
    const char *authorization; /* the first Authorization, or NULL    */
    size_t authorizations;     /* how many Authorization headers came */
    const char *accept;        /* every Accept, comma-joined, or NULL */
    const char *if_none_match; /* the first If-None-Match, or NULL    */
    /* Where handlers_cheap keeps the body it decoded, for the handler
     * that runs on the same thread (pipeline.h), or NULL. */
    struct ph_prepared *prepared;
};

/* Headers a reply adds beside the ones it has members for. */
#define PH_REPLY_HEADERS 6
struct ph_reply_header {
    const char *name, *value; /* static or borrowed for the reply's life */
};

struct ph_stream;

/* One reply.  body is owned (free) unless static_body is set; a stream
 * (json/stream.h), when set, is owned too and is the body instead. */
struct ph_http_reply {
    int status;
    const char *content_type; /* a static string                    */
    char *body;               /* malloc'd, or NULL                  */
    const char *static_body;  /* a borrowed body, never freed       */
    size_t len;
    char location[96];   /* "" or the Location header          */
    char allow[64];      /* "" or the Allow header             */
    enum ph_route route; /* for metrics and the access log     */
    char vehicle_id[PH_VEHICLE_ID_LEN + 1]; /* "" or the vehicle      */
    const char *cache;                /* "hit", "miss" or NULL              */
    const char *www_authenticate;     /* a static string, or NULL    */
    char etag[PH_VEHICLE_ID_LEN + 3]; /* an ETag's value made per request */
    struct ph_reply_header headers[PH_REPLY_HEADERS];
    size_t nheaders;
    struct ph_stream *stream; /* a body formatted as it is sent, or NULL */
    size_t held; /* the bytes body or stream hold while they wait     */
    /* held already counts in --max-pending-bytes (the HTTP layer's: a
     * reply computed in its pool). */
    bool counted;
};

/* Fills reply with the problem document of pb (its status and type). */
void service_problem(struct ph_http_reply *reply, const struct ph_problem *pb);

/* A problem of one code and detail, for the HTTP layer's own refusals. */
void service_refuse(struct ph_http_reply *reply, ph_status code,
                    const char *detail);

/* Adds a header to the reply (name and value must outlive it); past
 * PH_REPLY_HEADERS, a programming error, the header is dropped. */
void service_add_header(struct ph_http_reply *reply, const char *name,
                        const char *value);

/* Frees the reply's body and zeroes it. */
void service_reply_free(struct ph_http_reply *reply);

#endif

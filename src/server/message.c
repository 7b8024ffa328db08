/*
 * message: the problem replies every layer uses, and the reply's headers
 * and freeing.
 */
#include "server/message.h"

#include <stdlib.h>
#include <string.h>

#include "json/codec.h"
#include "json/stream.h"

/* The document of last resort, when even a problem cannot be encoded. */
static const char OOM_PROBLEM[] =
    "{\"type\":\"/problems/out-of-memory\",\"title\":\"Out of memory\","
    "\"status\":500,\"detail\":\"out of memory\",\"errors\":[]}";

void service_problem(struct ph_http_reply *reply, const struct ph_problem *pb)
{
    ph_status code = pb->code == PH_OK ? PH_E_INTERNAL : pb->code;

    free(reply->body);
    reply->body = codec_encode_problem(pb, &reply->len);
    reply->static_body = NULL;
    reply->content_type = "application/problem+json";
    reply->status = error_http_status(code);
    if (reply->body == NULL) {
        reply->static_body = OOM_PROBLEM;
        reply->len = sizeof(OOM_PROBLEM) - 1;
        reply->status = 500;
    }
}

void service_refuse(struct ph_http_reply *reply, ph_status code,
                    const char *detail)
{
    struct ph_problem pb;

    error_problem_init(&pb);
    error_fail(&pb, code, NULL, "%s", detail);
    service_problem(reply, &pb);
}

void service_add_header(struct ph_http_reply *reply, const char *name,
                        const char *value)
{
    if (reply->nheaders < PH_REPLY_HEADERS) {
        reply->headers[reply->nheaders].name = name;
        reply->headers[reply->nheaders].value = value;
        reply->nheaders++;
    }
}

void service_reply_free(struct ph_http_reply *reply)
{
    free(reply->body);
    stream_free(reply->stream);
    memset(reply, 0, sizeof(*reply));
}

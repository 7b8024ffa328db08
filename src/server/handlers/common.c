/*
 * handlers/common: what the handlers share: the media type check and the
 * content negotiation of the routes that answer JSON or CSV, and the
 * entity-tags and 304s of the GET routes whose content never changes
 * under a name.
 */
#include <string.h>
#include <strings.h>

#include "server/handlers.h"
#include "server/negotiate.h"

static const char *skip_ows(const char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    return s;
}

/* RFC 9110 tchar. */
static bool tchar(char ch)
{
    return (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'z') ||
           (ch >= 'A' && ch <= 'Z') ||
           (ch != '\0' && strchr("!#$%&'*+-.^_`|~", ch) != NULL);
}

bool handlers_media_type(const char *ct, const char *type)
{
    size_t tlen = strlen(type);
    const char *p;

    if (ct == NULL)
        return false;
    p = skip_ows(ct);
    if (strncasecmp(p, type, tlen) != 0)
        return false;
    p = skip_ows(p + tlen);
    while (*p == ';') {
        const char *name, *value;
        size_t nlen, vlen;
        char unquoted[16];
        size_t ulen = 0;
        bool toolong = false;

        p = skip_ows(p + 1);
        if (*p == ';' || *p == '\0')
            continue; /* an empty parameter */
        name = p;
        while (tchar(*p))
            p++;
        nlen = (size_t)(p - name);
        if (nlen == 0 || *p != '=')
            return false;
        value = ++p;
        if (*p == '"') {
            for (p++; *p != '"'; p++) {
                if (*p == '\0')
                    return false;
                if (*p == '\\' && *++p == '\0')
                    return false;
                if (ulen + 1 < sizeof(unquoted))
                    unquoted[ulen++] = *p;
                else
                    toolong = true;
            }
            p++;
        } else {
            while (tchar(*p))
                p++;
            vlen = (size_t)(p - value);
            if (vlen == 0)
                return false;
            toolong = vlen >= sizeof(unquoted);
            ulen = toolong ? 0 : vlen;
            memcpy(unquoted, value, ulen);
        }
        unquoted[ulen] = '\0';
        if (nlen == 7 && strncasecmp(name, "charset", 7) == 0 &&
            (toolong || strcasecmp(unquoted, "utf-8") != 0))
            return false;
        p = skip_ows(p);
    }
    return *p == '\0';
}

bool handlers_json_body(const struct ph_http_request *req,
                        struct ph_http_reply *reply)
{
    if (handlers_media_type(req->content_type, "application/json"))
        return true;
    service_refuse(reply, PH_E_MEDIA_TYPE,
                   "the body must be JSON in UTF-8: send Content-Type: "
                   "application/json (a charset, if any, utf-8)");
    return false;
}

bool handlers_negotiate(const struct ph_http_request *req,
                        struct ph_http_reply *reply, bool *csv)
{
    static const char *const OFFERED[] = {"application/json", "text/csv"};
    size_t chosen;

    if (!negotiate_media(req->accept, OFFERED, 2, &chosen)) {
        /* RFC 9110 lets a server ignore an Accept it cannot meet; a
         * pipeline that asks for a type it cannot parse is better told. */
        service_refuse(reply, PH_E_NOT_ACCEPTABLE,
                       "this route answers application/json or text/csv: "
                       "send an Accept that takes one of them");
        return false;
    }
    *csv = chosen == 1;
    return true;
}

bool handlers_not_modified(const struct ph_http_request *req,
                           struct ph_http_reply *reply, const char *etag,
                           const char *cache_control)
{
    service_add_header(reply, "ETag", etag);
    service_add_header(reply, "Cache-Control", cache_control);
    /* RFC 9110 section 13.1.2: GET and HEAD answer 304 to a match (weak
     * comparison: a W/ tag matches too). */
    return negotiate_etag_matches(req->if_none_match, etag);
}

/*
 * negotiate: Accept and If-None-Match, parsed in place (negotiate.h).
 * Every loop walks the header once; headers are bounded by libmicrohttpd's
 * connection memory, so nothing here can run long.
 */
#include "server/negotiate.h"

#include <string.h>
#include <strings.h>

/* RFC 9110 tchar. */
static bool tchar(char c)
{
    return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') ||
           (c >= 'A' && c <= 'Z') ||
           (c != '\0' && strchr("!#$%&'*+-.^_`|~", c) != NULL);
}

static const char *skip_ows(const char *p, const char *end)
{
    while (p < end && (*p == ' ' || *p == '\t'))
        p++;
    return p;
}

/* A token at p (before end); returns its end (p when there is none). */
static const char *token_end(const char *p, const char *end)
{
    while (p < end && tchar(*p))
        p++;
    return p;
}

/* A quoted-string at p; returns its end past the closing quote, or NULL. */
static const char *quoted_end(const char *p, const char *end)
{
    if (p >= end || *p != '"')
        return NULL;
    for (p++; p < end; p++) {
        if (*p == '\\') {
            if (++p >= end)
                return NULL;
        } else if (*p == '"') {
            return p + 1;
        }
    }
    return NULL;
}

/* The end of one list element: the next comma outside a quoted string. */
static const char *element_end(const char *p, const char *end)
{
    while (p < end && *p != ',') {
        if (*p == '"') {
            const char *q = quoted_end(p, end);

            if (q == NULL)
                return end;
            p = q;
        } else {
            p++;
        }
    }
    return p;
}

/*
 * qvalue = ( "0" [ "." 0*3DIGIT ] ) / ( "1" [ "." 0*3("0") ] ), as
 * thousandths.  Returns -1 when [p, end) is not one.
 */
static int qvalue(const char *p, const char *end)
{
    int q, scale = 100;

    if (p >= end || (*p != '0' && *p != '1'))
        return -1;
    q = (*p - '0') * 1000;
    p++;
    if (p < end && *p == '.') {
        p++;
        for (int digits = 0; p < end && *p >= '0' && *p <= '9'; digits++) {
            if (digits == 3)
                return -1;
            q += (*p - '0') * scale;
            scale /= 10;
            p++;
        }
    }
    return p == end && q <= 1000 ? q : -1;
}

struct range {
    const char *type, *subtype;
    size_t type_len, subtype_len;
    int q; /* thousandths */
};

/* Parses one element [p, end) of Accept; false when it does not parse. */
static bool parse_range(const char *p, const char *end, struct range *r)
{
    const char *t;

    p = skip_ows(p, end);
    while (end > p && (end[-1] == ' ' || end[-1] == '\t'))
        end--;
    t = token_end(p, end);
    if (t == p || t >= end || *t != '/')
        return false;
    r->type = p;
    r->type_len = (size_t)(t - p);
    p = t + 1;
    t = token_end(p, end);
    if (t == p)
        return false;
    r->subtype = p;
    r->subtype_len = (size_t)(t - p);
    /* "* / subtype" is not a media range. */
    if (r->type_len == 1 && r->type[0] == '*' &&
        !(r->subtype_len == 1 && r->subtype[0] == '*'))
        return false;
    r->q = 1000;
    p = t;
    while ((p = skip_ows(p, end)) < end) {
        const char *name, *value, *vend;

        if (*p != ';')
            return false;
        p = skip_ows(p + 1, end);
        name = p;
        p = token_end(p, end);
        if (p == name || p >= end || *p != '=')
            return false;
        value = ++p;
        vend = *p == '"' ? quoted_end(p, end) : token_end(p, end);
        if (vend == NULL || vend == value)
            return false;
        if (p - name == 2 && (name[0] == 'q' || name[0] == 'Q')) {
            r->q = qvalue(value, vend);
            if (r->q < 0)
                return false;
        }
        p = vend;
    }
    return true;
}

static bool is_star(const char *s, size_t len)
{
    return len == 1 && s[0] == '*';
}

/*
 * How specifically r names "type/subtype" (offer): 3 exactly, 2 by type/ *,
 * 1 by * / *, 0 not at all.
 */
static int specificity(const struct range *r, const char *offer)
{
    const char *slash = strchr(offer, '/');
    size_t tl = (size_t)(slash - offer);
    const char *sub = slash + 1;

    if (is_star(r->type, r->type_len))
        return 1;
    if (r->type_len != tl || strncasecmp(r->type, offer, tl) != 0)
        return 0;
    if (is_star(r->subtype, r->subtype_len))
        return 2;
    return r->subtype_len == strlen(sub) &&
                   strncasecmp(r->subtype, sub, r->subtype_len) == 0
               ? 3
               : 0;
}

bool negotiate_media(const char *accept, const char *const *offered, size_t n,
                     size_t *chosen)
{
    /* Per offer: the q and the specificity of its most specific range. */
    enum { MAX_OFFERS = 8 };
    int q[MAX_OFFERS], spec[MAX_OFFERS];
    bool any = false;
    size_t best = n;

    if (n == 0 || n > MAX_OFFERS)
        return false;
    for (size_t i = 0; i < n; i++)
        q[i] = spec[i] = 0;
    if (accept != NULL) {
        const char *p = accept, *end = accept + strlen(accept);

        while (p < end) {
            const char *e = element_end(p, end);
            struct range r;

            if (parse_range(p, e, &r)) {
                any = true;
                for (size_t i = 0; i < n; i++) {
                    int s = specificity(&r, offered[i]);

                    if (s > spec[i]) {
                        spec[i] = s;
                        q[i] = r.q;
                    }
                }
            }
            p = e < end ? e + 1 : end;
        }
    }
    if (!any) {
        *chosen = 0;
        return true;
    }
    for (size_t i = 0; i < n; i++) {
        if (q[i] <= 0)
            continue;
        if (best == n || q[i] > q[best] ||
            (q[i] == q[best] && spec[i] > spec[best]))
            best = i;
    }
    if (best == n)
        return false;
    *chosen = best;
    return true;
}

bool negotiate_etag_matches(const char *if_none_match, const char *etag)
{
    const char *p, *end;
    size_t elen;

    if (if_none_match == NULL || etag == NULL)
        return false;
    p = if_none_match;
    end = p + strlen(p);
    p = skip_ows(p, end);
    if (p < end && *p == '*' && skip_ows(p + 1, end) == end)
        return true;
    elen = strlen(etag);
    while (p < end) {
        const char *tag, *tend;

        p = skip_ows(p, end);
        if (p < end && *p == ',') {
            p++;
            continue;
        }
        if (end - p >= 2 && p[0] == 'W' && p[1] == '/')
            p += 2;
        /* entity-tag: DQUOTE *etagc DQUOTE, with no escapes. */
        if (p >= end || *p != '"')
            return false;
        tag = p;
        tend = memchr(p + 1, '"', (size_t)(end - p - 1));
        if (tend == NULL)
            return false;
        tend++;
        if ((size_t)(tend - tag) == elen && memcmp(tag, etag, elen) == 0)
            return true;
        p = skip_ows(tend, end);
        if (p < end && *p != ',')
            return false;
    }
    return false;
}

/*
 * framing: the guards against request smuggling and against requests a
 * proxy could read otherwise, which libmicrohttpd 0.9.75 lets through:
 * the unescaping that keeps %00, the method and header checks, the
 * framing headers counted, the absolute-form target and the declared
 * length.
 */
#include "server/http_internal.h"

#include "server/encoding.h"

#include <ctype.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/*
 * libmicrohttpd's unescaping of the target, except that %00 stays as it
 * is: a decoded NUL would end the path early, so that "/livez%00x" would
 * reach /livez.  Returns the new length.
 */
static int hex_digit(char ch)
{
    return ch <= '9' ? ch - '0' : (tolower((unsigned char)ch) - 'a') + 10;
}

size_t unescape(void *cls, struct MHD_Connection *c, char *s)
{
    char *out = s;
    const char *in = s;

    (void)cls;
    (void)c;
    while (*in != '\0') {
        if (in[0] == '%' && isxdigit((unsigned char)in[1]) &&
            isxdigit((unsigned char)in[2]) && !(in[1] == '0' && in[2] == '0')) {
            *out++ = (char)(hex_digit(in[1]) * 16 + hex_digit(in[2]));
            in += 3;
        } else {
            *out++ = *in++;
        }
    }
    *out = '\0';
    return (size_t)(out - s);
}

/* Counts the framing headers that libmicrohttpd would otherwise trust. */
struct framing {
    int content_length, transfer_encoding, host;
    bool te_chunked_only;
    bool bad_name;  /* a header name that is not an RFC 9110 token */
    bool bad_value; /* a value with NUL, CR, LF or another control */
    bool bad_host;  /* a Host that is not host[:port] */
};

/* RFC 9110 tchar. */
static bool token_char(unsigned char ch)
{
    return (ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'z') ||
           (ch >= 'A' && ch <= 'Z') ||
           (ch != '\0' && strchr("!#$%&'*+-.^_`|~", ch) != NULL);
}

/* RFC 9110 section 5.5: field-content is visible characters, spaces and
 * tabs.  (libmicrohttpd 0.9.75 ends a value at a NUL itself and drops
 * the rest of its line, so a NUL never reaches this.) */
static bool value_ok(const char *v)
{
    for (; *v; v++)
        if (((unsigned char)*v < 0x20 && *v != '\t') || *v == 0x7f)
            return false;
    return true;
}

/* RFC 9112 section 3.2 and RFC 3986 section 3.2: uri-host [":" port], or
 * empty. */
static bool host_ok(const char *v)
{
    for (; *v; v++)
        if (!isalnum((unsigned char)*v) &&
            strchr("-._~!$&'()*+,;=:[]%", *v) == NULL)
            return false;
    return true;
}

static enum MHD_Result count_framing(void *cls, enum MHD_ValueKind kind,
                                     const char *key, size_t key_size,
                                     const char *value, size_t value_size)
{
    struct framing *f = cls;
    const char *k = key;
    size_t n;
    bool cl, te;

    (void)kind;
    (void)value_size;
    /* libmicrohttpd 0.9.75 keeps "Transfer-Encoding : chunked" under the
     * name "Transfer-Encoding " and a folded line under a merged name: a
     * proxy may read either as framing, so any name that is not a token,
     * or that merely starts with a framing header's name, is refused. */
    for (; *k; k++)
        if (!token_char((unsigned char)*k))
            f->bad_name = true;
    n = (size_t)(k - key);
    /* Each name compared only where its length allows (this runs for
     * every header of every request). */
    cl = n >= 14 && strncasecmp(key, "Content-Length", 14) == 0;
    te = n >= 17 && strncasecmp(key, "Transfer-Encoding", 17) == 0;
    if (n == 0 || n != key_size || (cl && n != 14) || (te && n != 17))
        f->bad_name = true;
    /* A bare CR reads as a line end to some proxies, which would then see
     * a field that libmicrohttpd does not. */
    if (value != NULL && !value_ok(value))
        f->bad_value = true;
    if (cl && n == 14)
        f->content_length++;
    if (te && n == 17) {
        f->transfer_encoding++;
        if (value == NULL || strcasecmp(value, "chunked") != 0)
            f->te_chunked_only = false;
    }
    if (n == 4 && strncasecmp(key, "Host", 4) == 0) {
        f->host++;
        if (value != NULL && !host_ok(value))
            f->bad_host = true;
    }
    return MHD_YES;
}

/* PH_OK, or the refusal of a request line or header that smuggling, or a
 * proxy reading it otherwise, relies on. */
ph_status check_framing(struct MHD_Connection *c, const char *method,
                        const char *version, const char **why)
{
    struct framing f = {0, 0, 0, true, false, false, false};

    for (const char *m = method; *m; m++)
        if (!token_char((unsigned char)*m)) {
            *why = "the method is not a token (RFC 9110 section 9.1)";
            return PH_E_BAD_REQUEST;
        }
    MHD_get_connection_values_n(c, MHD_HEADER_KIND, count_framing, &f);
    if (f.bad_name) {
        *why = "a header name is not a token (whitespace before the colon, "
               "or a folded line)";
        return PH_E_BAD_REQUEST;
    }
    if (f.bad_value) {
        *why = "a header value holds a control character (such as a bare "
               "CR)";
        return PH_E_BAD_REQUEST;
    }
    if (f.host > 1 || f.bad_host) {
        /* RFC 9112 section 3.2. */
        *why = f.host > 1 ? "a request must carry at most one Host"
                          : "the Host is not a host name and port";
        return PH_E_BAD_REQUEST;
    }
    if (f.content_length > 0 && f.transfer_encoding > 0) {
        *why = "a request must not carry both Content-Length and "
               "Transfer-Encoding";
        return PH_E_BAD_REQUEST;
    }
    if (f.content_length > 1) {
        *why = "a request must carry at most one Content-Length";
        return PH_E_BAD_REQUEST;
    }
    if (f.transfer_encoding > 1 || !f.te_chunked_only) {
        *why = "the only Transfer-Encoding accepted is a single chunked";
        return PH_E_BAD_REQUEST;
    }
    if (f.transfer_encoding > 0 && strcmp(version, "HTTP/1.1") != 0) {
        /* RFC 9112 section 6.1: faulty framing before HTTP/1.1. */
        *why = "Transfer-Encoding needs HTTP/1.1";
        return PH_E_BAD_REQUEST;
    }
    return PH_OK;
}

/* The origin form of a target: RFC 9112 section 3.2.2 has a server accept
 * the absolute form "http://authority/path" too, routed by its path. */
const char *origin_form(const char *url)
{
    size_t skip = strncasecmp(url, "http://", 7) == 0    ? 7
                  : strncasecmp(url, "https://", 8) == 0 ? 8
                                                         : 0;
    const char *slash;

    if (skip == 0)
        return url;
    slash = strchr(url + skip, '/');
    return slash != NULL ? slash : "/";
}

/* The declared body size, or -1 when absent (chunked) or unreadable. */
long long declared_length(struct MHD_Connection *c)
{
    const char *v =
        MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Length");
    char *end;
    unsigned long long n;

    if (v == NULL || *v < '0' || *v > '9')
        return -1;
    n = strtoull(v, &end, 10);
    if (*end != '\0' || n > (1ULL << 62))
        return (long long)(1ULL << 62);
    return (long long)n;
}

/* Adds the codings of every Content-Encoding line to *cls: several lines
 * make one list (RFC 9110 section 5.3). */
static enum MHD_Result add_codings(void *cls, enum MHD_ValueKind kind,
                                   const char *key, const char *value)
{
    (void)kind;
    if (strcasecmp(key, "Content-Encoding") == 0)
        encoding_count_codings(value, cls);
    return MHD_YES;
}

enum body_coding body_coding(struct MHD_Connection *c)
{
    struct encoding_codings n = {0, 0};

    MHD_get_connection_values(c, MHD_HEADER_KIND, add_codings, &n);
    if (n.other > 0 || n.gzip > 1)
        return BODY_UNSUPPORTED;
    return n.gzip == 1 ? BODY_GZIP : BODY_IDENTITY;
}

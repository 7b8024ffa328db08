/*
 * config: one table of settings drives the flags, the environment variables
 * and the help text, so the three cannot drift apart.
 */
#include "server/config.h"

#include <arpa/inet.h>
#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

enum kind { SIZE, REAL, TEXT, LOGFMT, TOKENFILE, OUTFMT };

struct option {
    const char *flag; /* "--max-dofs"; the variable is POTHOLED_MAX_DOFS */
    enum kind kind;
    size_t offset;   /* into struct ph_config */
    double min, max; /* accepted range, inclusive */
    const char *help;
};

#define OFF(member) offsetof(struct ph_config, member)

static const struct option OPTIONS[] = {
    {"--max-dofs", SIZE, OFF(limits.max_dofs), 1, 2000,
     "largest number of degrees of freedom of a vehicle"},
    {"--max-contacts", SIZE, OFF(limits.max_contacts), 1, 1000,
     "largest number of contacts (axles) of a vehicle"},
    {"--max-points", SIZE, OFF(limits.max_points), 2, 10000000,
     "largest number of points of one curve grid, and of values of one "
     "study"},
    {"--max-profile-points", SIZE, OFF(limits.max_profile_points), 2, 10000000,
     "largest number of samples of one profile"},
    {"--max-irregularities", SIZE, OFF(limits.max_irregularities), 1, 1000000,
     "largest number of irregularities in one request"},
    {"--max-curve-values", REAL, OFF(limits.max_curve_values), 1, 1e9,
     "largest count of numbers in all curves of one response"},
    {"--max-work", REAL, OFF(limits.max_work), 1, 1e12,
     "largest cost of one request, in complex exponentials (the "
     "default keeps one request under 1 s of one core)"},
    {"--max-body-bytes", SIZE, OFF(max_body_bytes), 2, 1073741824,
     "largest request body, in bytes (and line of an --ndjson batch)"},
    {"--format", OUTFMT, OFF(format), 0, 0,
     "compute: the response as json (default) or csv (one row per point)"},
    {"--bind", TEXT, OFF(bind), 0, 0,
     "serve: IPv4 address to listen on (0.0.0.0 for every interface)"},
    {"--port", SIZE, OFF(port), 0, 65535,
     "serve: TCP port to listen on; 0 picks a free one (logged)"},
    {"--threads", SIZE, OFF(threads), 1, 256,
     "serve: worker threads (default: the CPUs online)"},
    {"--cache-entries", SIZE, OFF(cache_entries), 1, 10000000,
     "serve and --ndjson batches: most vehicle decompositions kept in the "
     "cache"},
    {"--cache-bytes", SIZE, OFF(cache_bytes), 1024, 68719476736.0,
     "serve and --ndjson batches: most bytes of matrices kept in the "
     "cache"},
    {"--timeout", SIZE, OFF(timeout), 1, 86400,
     "serve: seconds an idle connection is kept, and the most a request "
     "may take to arrive"},
    {"--drain-seconds", SIZE, OFF(drain_seconds), 0, 3600,
     "serve: seconds requests in flight get to finish on SIGTERM"},
    {"--connection-limit", SIZE, OFF(connection_limit), 1, 65536,
     "serve: most open connections"},
    {"--per-ip-connection-limit", SIZE, OFF(per_ip_limit), 1, 65536,
     "serve: most open connections from one client address"},
    {"--listen-backlog", SIZE, OFF(listen_backlog), 1, 65535,
     "serve: listen queue length"},
    {"--workers", SIZE, OFF(workers), 1, 256,
     "serve: threads that compute the POST routes (default: the CPUs "
     "online);\n      libmicrohttpd's --threads then only read and write"},
    {"--queue-limit", SIZE, OFF(queue_limit), 0, 65536,
     "serve: computations that may wait for a worker; past it, 503 "
     "with Retry-After"},
    {"--max-pending-bytes", SIZE, OFF(max_pending_bytes), 65536, 68719476736.0,
     "serve: most bytes of answers not yet taken by their clients and "
     "of bodies\n      being received; past it, new POSTs get 503 with "
     "Retry-After"},
    {"--min-send-rate", SIZE, OFF(min_send_rate), 0, 1073741824,
     "serve: bytes per second a client must take of an answer, over "
     "5 s windows;\n      a slower reader is cut off (0: no floor)"},
    {"--max-batch-lines", SIZE, OFF(max_batch_lines), 1, 1e9,
     "serve: most lines of one NDJSON batch (Content-Type: "
     "application/x-ndjson);\n      --max-body-bytes bounds each line"},
    {"--max-batches", SIZE, OFF(max_batches), 1, 1024,
     "serve: NDJSON batches computed at once, each on its own thread; "
     "past it, 503\n      with Retry-After"},
    {"--admin-port", SIZE, OFF(admin_port), 0, 65535,
     "serve: TCP port of a second listener for /livez, /readyz and "
     "/metrics alone\n      (never behind the token nor the compute "
     "queue); 0 for none"},
    {"--cors-origin", TEXT, OFF(cors_origin), 0, 0,
     "serve: origins allowed by CORS: none (default), *, or a comma list"},
    {"--log-format", LOGFMT, OFF(log_format), 0, 0,
     "serve: access log on stderr: json (default) or text"},
    {"--auth-token-file", TOKENFILE, OFF(auth), 0, 0,
     "serve: file with a bearer token that every route but /livez, "
     "/readyz and\n      /metrics then requires (read once at start-up)"},
};

#define NOPTIONS (sizeof(OPTIONS) / sizeof(OPTIONS[0]))

void config_defaults(struct ph_config *cfg)
{
    long cpus = sysconf(_SC_NPROCESSORS_ONLN);

    memset(cfg, 0, sizeof(*cfg));
    engine_default_limits(&cfg->limits);
    cfg->max_body_bytes = 1 << 20;
    snprintf(cfg->bind, sizeof(cfg->bind), "127.0.0.1");
    cfg->port = 8080;
    cfg->threads = cpus > 0 ? (size_t)cpus : 1;
    cfg->cache_entries = 1024;
    cfg->cache_bytes = (size_t)64 << 20;
    cfg->timeout = 30;
    cfg->drain_seconds = 10;
    cfg->connection_limit = 1024;
    cfg->max_batch_lines = 1000000;
    cfg->max_batches = 8;
    cfg->per_ip_limit = 64;
    cfg->listen_backlog = 1024;
    cfg->workers = cfg->threads;
    cfg->queue_limit = 64;
    cfg->max_pending_bytes = (size_t)64 << 20;
    cfg->min_send_rate = 65536;
    cfg->admin_port = 0;
    cfg->cors_origin[0] = '\0';
    cfg->log_format = PH_LOG_JSON;
    cfg->format = PH_FORMAT_JSON;
}

/* A comma list of http(s) origins without paths, or "*", or "". */
static bool cors_list_ok(const char *text)
{
    const char *p = text;

    if (strcmp(text, "*") == 0 || text[0] == '\0')
        return true;
    while (*p) {
        size_t len = strcspn(p, ",");
        const char *rest;

        if (strncmp(p, "http://", 7) == 0)
            rest = p + 7;
        else if (strncmp(p, "https://", 8) == 0)
            rest = p + 8;
        else
            return false;
        if ((size_t)(rest - p) >= len ||
            memchr(rest, '/', len - (size_t)(rest - p)))
            return false;
        for (const char *c = p; c < p + len; c++)
            if (*c == ' ' || *c == '*' || (unsigned char)*c < 0x21)
                return false;
        p += len;
        if (*p == ',')
            p++;
        if (*p == '\0' && p[-1] == ',')
            return false;
    }
    return true;
}

bool config_cors_allows(const struct ph_config *cfg, const char *origin)
{
    const char *p = cfg->cors_origin;
    size_t olen;

    if (origin == NULL || p[0] == '\0')
        return false;
    if (strcmp(p, "*") == 0)
        return true;
    olen = strlen(origin);
    while (*p) {
        size_t len = strcspn(p, ",");

        if (len == olen && strncmp(p, origin, len) == 0)
            return true;
        p += len;
        if (*p == ',')
            p++;
    }
    return false;
}

/* "--max-dofs" -> "POTHOLED_MAX_DOFS" */
static void env_name(const struct option *o, char *buf, size_t len)
{
    size_t i = (size_t)snprintf(buf, len, "POTHOLED_");

    for (const char *f = o->flag + 2; *f && i + 1 < len; f++)
        buf[i++] = *f == '-' ? '_' : (char)(*f - 'a' + 'A');
    buf[i] = '\0';
}

static void *field(struct ph_config *cfg, const struct option *o)
{
    return (char *)cfg + o->offset;
}

/* The setting's current value as text. */
static void current(struct ph_config *cfg, const struct option *o, char *buf,
                    size_t len)
{
    switch (o->kind) {
    case SIZE:
        snprintf(buf, len, "%zu", *(size_t *)field(cfg, o));
        return;
    case REAL:
        snprintf(buf, len, "%.6g", *(double *)field(cfg, o));
        return;
    case TEXT:
        snprintf(buf, len, "%s",
                 *(char *)field(cfg, o) ? (char *)field(cfg, o) : "(none)");
        return;
    case LOGFMT:
        snprintf(buf, len, "%s",
                 cfg->log_format == PH_LOG_JSON ? "json" : "text");
        return;
    case TOKENFILE:
        snprintf(buf, len, "%s", cfg->auth ? "(set)" : "(none)");
        return;
    case OUTFMT:
        snprintf(buf, len, "%s", cfg->format == PH_FORMAT_CSV ? "csv" : "json");
        return;
    }
}

/* What a value of o must be, for messages. */
static void expected(const struct option *o, char *buf, size_t len)
{
    switch (o->kind) {
    case SIZE:
        snprintf(buf, len, "an integer from %.0f to %.0f", o->min, o->max);
        return;
    case REAL:
        snprintf(buf, len, "a number from %g to %g", o->min, o->max);
        return;
    case TEXT:
        snprintf(buf, len, "%s",
                 o->offset == OFF(bind)
                     ? "an IPv4 address such as 127.0.0.1"
                     : "*, or a comma list of origins such as "
                       "https://a.example,http://localhost:3000");
        return;
    case LOGFMT:
        snprintf(buf, len, "json or text");
        return;
    case TOKENFILE:
        snprintf(buf, len, "a readable file holding one token");
        return;
    case OUTFMT:
        snprintf(buf, len, "json or csv");
        return;
    }
}

/*
 * Parses and range-checks text for o; false on any fault, with why set
 * when there is more to say than what o expects.
 */
static bool assign(struct ph_config *cfg, const struct option *o,
                   const char *text, char *why, size_t whylen)
{
    char *end;
    double x;

    why[0] = '\0';
    if (text == NULL)
        return false;
    if (o->kind == TOKENFILE) {
        /* Read now, once: the token never sits in the configuration, and
         * a daemon whose token cannot be read never starts. */
        if (!auth_load_token_file(text, cfg->auth_digest, why, whylen))
            return false;
        cfg->auth = true;
        return true;
    }
    if (o->kind == TEXT) {
        size_t cap = o->offset == OFF(bind) ? sizeof(cfg->bind)
                                            : sizeof(cfg->cors_origin);
        struct in_addr a;

        if (strlen(text) >= cap)
            return false;
        if (o->offset == OFF(bind) ? inet_pton(AF_INET, text, &a) != 1
                                   : !cors_list_ok(text))
            return false;
        memcpy(field(cfg, o), text, strlen(text) + 1);
        return true;
    }
    if (o->kind == OUTFMT) {
        if (strcmp(text, "json") == 0)
            cfg->format = PH_FORMAT_JSON;
        else if (strcmp(text, "csv") == 0)
            cfg->format = PH_FORMAT_CSV;
        else
            return false;
        return true;
    }
    if (o->kind == LOGFMT) {
        if (strcmp(text, "json") == 0)
            cfg->log_format = PH_LOG_JSON;
        else if (strcmp(text, "text") == 0)
            cfg->log_format = PH_LOG_TEXT;
        else
            return false;
        return true;
    }
    if (*text == '\0')
        return false;
    errno = 0;
    if (o->kind == SIZE) {
        unsigned long long u;

        if (text[0] == '-' || text[0] == '+')
            return false;
        u = strtoull(text, &end, 10);
        if (errno != 0 || *end != '\0' || (double)u < o->min ||
            (double)u > o->max)
            return false;
        *(size_t *)field(cfg, o) = (size_t)u;
        return true;
    }
    x = strtod(text, &end);
    if (errno != 0 || *end != '\0' || !(x >= o->min && x <= o->max))
        return false;
    *(double *)field(cfg, o) = x;
    return true;
}

static void bad_value(FILE *err, const char *what, const char *val,
                      const struct option *o, const char *why)
{
    char want[160];

    expected(o, want, sizeof(want));
    fprintf(err, "potholed: bad value '%s' for %s: %s\n", val, what,
            why[0] ? why : want);
}

int config_parse(struct ph_config *cfg, int argc, char **argv, FILE *err)
{
    char name[64], why[256];
    int i;

    for (size_t k = 0; k < NOPTIONS; k++) {
        const char *val;

        env_name(&OPTIONS[k], name, sizeof(name));
        val = getenv(name);
        if (val != NULL && !assign(cfg, &OPTIONS[k], val, why, sizeof(why))) {
            bad_value(err, name, val, &OPTIONS[k], why);
            return -1;
        }
    }
    for (i = 0; i < argc; i++) {
        const char *arg = argv[i], *val = NULL, *eq;
        const struct option *o = NULL;
        size_t flen;

        if (strncmp(arg, "--", 2) != 0 || strcmp(arg, "--") == 0)
            break;
        eq = strchr(arg, '=');
        flen = eq ? (size_t)(eq - arg) : strlen(arg);
        for (size_t k = 0; k < NOPTIONS; k++)
            if (strlen(OPTIONS[k].flag) == flen &&
                strncmp(OPTIONS[k].flag, arg, flen) == 0)
                o = &OPTIONS[k];
        if (o == NULL) {
            fprintf(err, "potholed: unknown flag '%.*s' (see --help)\n",
                    (int)flen, arg);
            return -1;
        }
        if (eq != NULL)
            val = eq + 1;
        else if (i + 1 < argc)
            val = argv[++i];
        if (!assign(cfg, o, val, why, sizeof(why))) {
            bad_value(err, o->flag, val ? val : "", o, why);
            return -1;
        }
    }
    if (i < argc && strcmp(argv[i], "--") == 0)
        i++;
    return i;
}

void config_usage(FILE *out)
{
    struct ph_config def;
    char name[64];

    config_defaults(&def);
    fprintf(out, "Options (flag, environment variable, default):\n");
    for (size_t k = 0; k < NOPTIONS; k++) {
        char val[64];

        env_name(&OPTIONS[k], name, sizeof(name));
        current(&def, &OPTIONS[k], val, sizeof(val));
        fprintf(out, "  %-26s %-34s %s\n      %s\n", OPTIONS[k].flag, name, val,
                OPTIONS[k].help);
    }
}

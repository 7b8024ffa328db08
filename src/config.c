/*
 * config: one table of settings drives the flags, the environment variables
 * and the help text, so the three cannot drift apart.
 */
#include "potholed/config.h"

#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>

enum kind { SIZE, REAL };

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
     "largest number of points of one curve grid"},
    {"--max-profile-points", SIZE, OFF(limits.max_profile_points), 2, 10000000,
     "largest number of samples of one profile"},
    {"--max-irregularities", SIZE, OFF(limits.max_irregularities), 1, 1000000,
     "largest number of irregularities in one request"},
    {"--max-curve-values", REAL, OFF(limits.max_curve_values), 1, 1e9,
     "largest count of numbers in all curves of one response"},
    {"--max-work", REAL, OFF(limits.max_work), 1, 1e12,
     "largest cost of one request, in complex exponentials"},
    {"--max-body-bytes", SIZE, OFF(max_body_bytes), 2, 1073741824,
     "largest request body, in bytes"},
};

#define NOPTIONS (sizeof(OPTIONS) / sizeof(OPTIONS[0]))

void config_defaults(struct ph_config *cfg)
{
    memset(cfg, 0, sizeof(*cfg));
    engine_default_limits(&cfg->limits);
    cfg->max_body_bytes = 1 << 20;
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

static double current(struct ph_config *cfg, const struct option *o)
{
    if (o->kind == SIZE)
        return (double)*(size_t *)field(cfg, o);
    return *(double *)field(cfg, o);
}

/* Parses and range-checks text for o; false on any fault. */
static bool assign(struct ph_config *cfg, const struct option *o,
                   const char *text)
{
    char *end;
    double x;

    if (text == NULL || *text == '\0')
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

int config_parse(struct ph_config *cfg, int argc, char **argv, FILE *err)
{
    char name[64];
    int i;

    for (size_t k = 0; k < NOPTIONS; k++) {
        const char *val;

        env_name(&OPTIONS[k], name, sizeof(name));
        val = getenv(name);
        if (val != NULL && !assign(cfg, &OPTIONS[k], val)) {
            fprintf(err,
                    "potholed: bad value '%s' for %s: %s from %.0f to "
                    "%.0f\n",
                    val, name,
                    OPTIONS[k].kind == SIZE ? "an integer" : "a number",
                    OPTIONS[k].min, OPTIONS[k].max);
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
        if (!assign(cfg, o, val)) {
            fprintf(err,
                    "potholed: bad value '%s' for %s: %s from %.0f to "
                    "%.0f\n",
                    val ? val : "", o->flag,
                    o->kind == SIZE ? "an integer" : "a number", o->min,
                    o->max);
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
        env_name(&OPTIONS[k], name, sizeof(name));
        fprintf(out, "  %-22s %-30s %.0f\n      %s\n", OPTIONS[k].flag, name,
                current(&def, &OPTIONS[k]), OPTIONS[k].help);
    }
}

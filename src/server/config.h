/*
 * config: potholed's settings, their defaults, the command-line flags and
 * environment variables that change them, and their validation.
 *
 * Every setting has one entry in the option table of config.c, which
 * generates --help, the flag parser and the POTHOLED_* environment
 * variables alike; flags win over the environment.
 */
#ifndef POTHOLED_CONFIG_H
#define POTHOLED_CONFIG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#include "potholed/engine.h"
#include "server/auth.h"

enum ph_log_format { PH_LOG_JSON, PH_LOG_TEXT };
/* What `potholed compute` prints: the JSON document or the CSV table. */
enum ph_out_format { PH_FORMAT_JSON, PH_FORMAT_CSV };

struct ph_config {
    struct ph_limits limits;
    size_t max_body_bytes;     /* request body, default 1 MiB                */
    enum ph_out_format format; /* compute --format, default json        */
    /* The daemon (serve). */
    char bind[64];            /* listen address, default 127.0.0.1          */
    size_t port;              /* default 8080; 0 picks a free port          */
    size_t threads;           /* thread pool, default the CPUs online       */
    size_t cache_entries;     /* cached decompositions, default 1024        */
    size_t cache_bytes;       /* their bytes, default 64 MiB                */
    size_t timeout;           /* idle connection timeout, s, default 30     */
    size_t drain_seconds;     /* SIGTERM drain, s, default 10               */
    size_t connection_limit;  /* open connections, default 1024             */
    size_t per_ip_limit;      /* open connections per client IP, 64         */
    size_t listen_backlog;    /* default 1024                               */
    size_t workers;           /* compute pool, default the CPUs online      */
    size_t queue_limit;       /* computations waiting for it, default 64    */
    size_t max_pending_bytes; /* answers and bodies held, default 64 MiB   */
    size_t min_send_rate;     /* bytes/s a reader must take, default 64 kB */
    size_t max_batch_lines;   /* lines of one NDJSON batch, default 1e6    */
    size_t max_batches;       /* NDJSON batches at once, default 8         */
    size_t admin_port;        /* probes and metrics listener, 0 for none   */
    char cors_origin[1024];   /* "" none, "*", or comma-separated origins  */
    enum ph_log_format log_format; /* json (default) or text              */
    /* --auth-token-file: when auth is set, every route but the probes and
     * /metrics needs "Authorization: Bearer <token>".  Only the token's
     * SHA-256 is kept (auth.h), never the token. */
    bool auth;
    unsigned char auth_digest[PH_AUTH_DIGEST_LEN];
};

void config_defaults(struct ph_config *cfg);

/*
 * Applies the POTHOLED_* environment, then the flags in argv[0..argc-1]
 * (the arguments after the subcommand), stopping at the first argument that
 * is not a flag.  Returns the index of that argument, or -1 after printing a
 * message that names the bad flag or variable to err.
 */
int config_parse(struct ph_config *cfg, int argc, char **argv, FILE *err);

/* Prints the flags with their variables and defaults. */
void config_usage(FILE *out);

/* True when origin is allowed by cfg->cors_origin ("*" allows any). */
bool config_cors_allows(const struct ph_config *cfg, const char *origin);

#endif

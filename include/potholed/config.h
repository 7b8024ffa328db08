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

struct ph_config {
    struct ph_limits limits;
    size_t max_body_bytes; /* request body, default 1 MiB */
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

#endif

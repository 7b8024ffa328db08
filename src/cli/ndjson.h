/*
 * ndjson: the command line's batches, `potholed compute --ndjson` and its
 * kin: one request document a line in, one answer a line out on stdout, in
 * the input's order, as each is computed (pipeline/batch.h does the lines
 * and the answers; this is the files, stdout, shards, progress and the
 * exit status around them).
 */
#ifndef POTHOLED_CLI_NDJSON_H
#define POTHOLED_CLI_NDJSON_H

#include <stdbool.h>
#include <stddef.h>

#include "pipeline/pipeline.h"
#include "server/config.h"

/* The exit statuses of a batch (a usage error is 2, as for any command). */
#define CLI_BATCH_DONE     0 /* every line answered with a result        */
#define CLI_BATCH_IO       1 /* the input or stdout failed, or no memory */
#define CLI_BATCH_PROBLEMS 3 /* every line answered, some with a problem */

/* The batch options of a document command (--ndjson, --shard, --progress,
 * --no-progress), which config_parse does not know. */
struct cli_batch {
    bool ndjson;
    bool sharded;            /* --shard given                       */
    size_t shard_i, shard_n; /* answer line k when (k-1) % n == i   */
    int progress;            /* -1: when stderr is a terminal; 0, 1 */
};

/* The largest N of --shard I/N. */
#define CLI_SHARD_MAX 1000000

/*
 * Parses "I/N" (decimal digits only, 0 <= I < N <= CLI_SHARD_MAX) into
 * *i and *n; false on anything else (*i and *n untouched).
 */
bool cli_shard_parse(const char *text, size_t *i, size_t *n);

/*
 * Runs the batch of job read from path ("-": stdin) with cfg's limits,
 * --max-body-bytes the longest line, and a private decomposition cache of
 * cfg's --cache-entries and --cache-bytes.  Prints the answers on stdout
 * and any failure of the input or stdout on stderr (a closed stdout,
 * EPIPE, quietly).  Returns a CLI_BATCH_* status.
 */
int cli_batch_run(enum ph_job job, const struct ph_config *cfg,
                  const struct cli_batch *b, const char *path);

#endif

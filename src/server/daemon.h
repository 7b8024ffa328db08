/*
 * daemon: `potholed serve` as one call, from a parsed configuration to the
 * exit status.
 */
#ifndef POTHOLED_DAEMON_H
#define POTHOLED_DAEMON_H

#include <stddef.h>

#include "server/assets.h"
#include "server/config.h"

/* What the daemon serves besides its computations (all borrowed). */
struct ph_content {
    const char *openapi; /* GET /openapi.yaml */
    size_t openapi_len;
    const struct ph_asset *assets; /* the dashboard; NULL and 0 for none */
    size_t nassets;
};

/*
 * Serves cfg until SIGTERM or SIGINT, then drains (--drain-seconds) and
 * stops.  Every line it prints goes through server/log.h, in cfg's
 * --log-format.  Returns the exit status: 0 after a drain, 1 when the
 * daemon could not start.
 */
int server_run(const struct ph_config *cfg, const struct ph_content *content);

#endif

/*
 * service: the daemon's state, what every handler shares: the
 * configuration, the cache, the metrics and the draining flag.  The
 * request and reply are in server/message.h, the routes in
 * server/routes.h.
 */
#ifndef POTHOLED_SERVICE_H
#define POTHOLED_SERVICE_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stddef.h>

#include "pipeline/cache.h"
#include "potholed/error.h"
#include "server/assets.h"
#include "server/config.h"
#include "server/metrics.h"

struct ph_service {
    struct ph_config cfg;
    struct ph_cache *cache;
    struct ph_metrics *metrics;
    atomic_bool draining;
    /* Set when the drain is over, just before the daemon stops: a request
     * begun after it is refused without an answer (its connection
     * closed), since libmicrohttpd would not send one any more. */
    atomic_bool stopping;
    const char *openapi; /* the spec, embedded at build time (borrowed) */
    size_t openapi_len;
    /* Its strong entity-tag: the first 32 hex digits of its SHA-256,
     * quoted (computed once, in service_init). */
    char openapi_etag[35];
    /* The dashboard's files (borrowed; NULL and 0 serve no dashboard):
     * main sets them after service_init. */
    const struct ph_asset *assets;
    size_t nassets;
};

/*
 * Builds a service from cfg: the cache with its bounds and the metrics.
 * Returns PH_OK or PH_E_NOMEM (then nothing is left allocated), or
 * PH_E_INTERNAL when the spec's entity-tag cannot be computed.
 */
ph_status service_init(struct ph_service *svc, const struct ph_config *cfg,
                       const char *openapi, size_t openapi_len);
void service_free(struct ph_service *svc);

#endif

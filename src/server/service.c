/*
 * service: the shared state of the daemon, made and freed.
 */
#include "server/service.h"

#include <stdio.h>
#include <string.h>

#include "pipeline/hash.h"

ph_status service_init(struct ph_service *svc, const struct ph_config *cfg,
                       const char *openapi, size_t openapi_len)
{
    memset(svc, 0, sizeof(*svc));
    svc->cfg = *cfg;
    svc->cache = cache_new(cfg->cache_entries, cfg->cache_bytes);
    svc->metrics = metrics_new();
    if (svc->cache == NULL || svc->metrics == NULL) {
        service_free(svc);
        return PH_E_NOMEM;
    }
    atomic_init(&svc->draining, false);
    atomic_init(&svc->stopping, false);
    svc->openapi = openapi;
    svc->openapi_len = openapi_len;
    if (openapi != NULL) {
        char hex[65];

        if (hash_bytes(openapi, openapi_len, hex) != PH_OK) {
            service_free(svc);
            return PH_E_INTERNAL;
        }
        snprintf(svc->openapi_etag, sizeof(svc->openapi_etag), "\"%.32s\"",
                 hex);
    }
    return PH_OK;
}

void service_free(struct ph_service *svc)
{
    cache_free(svc->cache);
    metrics_free(svc->metrics);
    memset(svc, 0, sizeof(*svc));
}

/*
 * admin: the listener of --admin-port, for the probes and the scrapers
 * alone: GET and HEAD of /livez, /readyz and /metrics, never behind the
 * bearer token, the compute pool, the main port's connection limits or a
 * queue of computations (the Kubernetes convention: a kubelet's probe
 * must not wait behind the clients it protects).  Every other request is a
 * 404 or 405 problem.  Its own libmicrohttpd daemon, one thread, its own
 * listening socket on the --bind address.
 */
#ifndef POTHOLED_ADMIN_H
#define POTHOLED_ADMIN_H

#include <microhttpd.h>
#include <netinet/in.h>

#include "server/service.h"

/* Starts listening on addr and svc->cfg.admin_port; NULL after logging
 * why (the port in use, say). */
struct MHD_Daemon *admin_start(struct ph_service *svc,
                               const struct in_addr *addr);

/* Stops it; NULL is a no-op. */
void admin_stop(struct MHD_Daemon *d);

#endif

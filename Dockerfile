# potholed's container image: `make image` builds it, `make image-test`
# builds it and checks it (docs/operations.md).
#
# Two stages.  The build stage compiles potholed and runs the whole
# Criterion suites, one binary per kind (build/potholed-unit, -e2e, -oracle
# and -integration): the integration suites start the daemon on 127.0.0.1,
# port 0.
# They can run here: a `podman build --isolation=chroot` RUN shares the
# host's network namespace, and a Docker build RUN has a loopback interface
# of its own, so 127.0.0.1 works under both (with chroot isolation the
# whole suite passes: `make image-test` runs it).  The contract suite is not run here: it
# needs the pinned Node tools of tools/, which `make test` runs.  The
# runtime stage holds the binary and its runtime libraries only.
#
# Base images are named fully, so that a builder without search registries
# resolves them.  There is no registry on the project's machines:
# `make image-test` makes docker.io/library/debian:bookworm-slim itself with
# debootstrap (scripts/image.sh).

FROM docker.io/library/debian:bookworm-slim AS build

WORKDIR /src
# The packages first, in a layer of their own: it is rebuilt only when the
# package list changes, not on every source change.
COPY scripts/install-deps.sh scripts/
RUN sh scripts/install-deps.sh build && rm -rf /var/lib/apt/lists/*

# Only what the build and the tests read, so that a change to README.md,
# deploy/ or the image's own checks does not invalidate the build.
# The dashboard's bundle (web/ with uPlot, by esbuild) comes from the host:
# scripts/image.sh runs `make build/web/app.js` there and puts app.js and
# app.css in .image-web/, so this stage needs neither Node nor the npm
# registry.
COPY .image-web .image-web
COPY Makefile openapi.yaml ./
COPY scripts/embed.py scripts/embed-assets.py scripts/
COPY include include
COPY src src
COPY web web
COPY tests tests
COPY examples examples
RUN make -j2 PREBUILT_WEB=.image-web build/potholed build/potholed-unit \
        build/potholed-e2e build/potholed-oracle build/potholed-integration
# Criterion prints its summary last; a failing test fails the build.  Three
# tests run in `make test` on the host only: the browser suite needs
# Chromium, which this stage does not install; the connection burst and the
# chaos test need thousands of descriptors, and a RUN under podman's chroot
# isolation is held to 1024 (its runtime cannot set rlimits).
RUN for t in unit e2e oracle; do build/potholed-$t --jobs=2 || exit 1; done \
    && build/potholed-integration --jobs=2 \
        --filter '!(browser/*|chaos/*|overload/a_burst_of_2000_connections_leaves_the_daemon_whole)'

FROM docker.io/library/debian:bookworm-slim

# The shared libraries build/potholed links (Makefile LIBS): libmicrohttpd,
# LAPACKE (which brings the reference LAPACK and BLAS, the ones the
# tests ran against), libcrypto, GSL (the coupled bridge integration) and
# zlib (gzip bodies and answers).
RUN apt-get update \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        libmicrohttpd12 liblapacke libssl3 libgsl27 zlib1g \
    && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/log/apt /var/log/dpkg.log

# A fixed, numeric, non-root UID and GID: Kubernetes' runAsNonRoot can only
# verify a numeric USER.  The daemon writes no file, so the root file system
# can be mounted read-only and the user needs no home.
RUN groupadd --system --gid 10001 potholed \
    && useradd --system --uid 10001 --gid 10001 --no-create-home \
        --home-dir /nonexistent --shell /usr/sbin/nologin potholed

COPY --from=build /src/build/potholed /usr/local/bin/potholed

# Every interface of the container, on 8080.  Other settings come from the
# POTHOLED_* variables (docs/cli.md) given to the container.
ENV POTHOLED_BIND=0.0.0.0 \
    POTHOLED_PORT=8080
EXPOSE 8080
USER 10001:10001

# The image has no HTTP client, and needs none: bash (of the base image)
# opens the connection itself and reads the status line of GET /livez.  It
# follows POTHOLED_PORT and POTHOLED_BIND (0.0.0.0 is probed on 127.0.0.1);
# a port given as a flag instead is not seen.  Docker and podman keep a
# HEALTHCHECK only in the docker image format (podman build --format docker);
# Kubernetes ignores it and probes /livez and /readyz itself (deploy/).
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
    CMD ["bash", "-c", "h=${POTHOLED_BIND:-127.0.0.1}; [[ $h == 0.0.0.0 ]] && h=127.0.0.1; exec 3<>/dev/tcp/$h/${POTHOLED_PORT:-8080} && printf 'GET /livez HTTP/1.1\\r\\nHost: localhost\\r\\nConnection: close\\r\\n\\r\\n' >&3 && IFS= read -r -t 2 line <&3 && [[ $line == 'HTTP/1.1 200 '* ]]"]

# SIGTERM drains (docs/operations.md, "Stopping"): /readyz turns 503, new
# connections are refused, requests in flight get --drain-seconds (default
# 10 s), then the exit status is 0.  Give the container longer than that to
# stop: `podman stop -t 15`, `docker stop -t 15`; deploy/ sets
# terminationGracePeriodSeconds.
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/potholed"]
CMD ["serve"]

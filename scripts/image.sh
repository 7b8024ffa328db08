#!/usr/bin/env bash
# image.sh build|test: the container image of the Dockerfile.
#
#   build   `make image`: builds localhost/potholed:latest with podman, or
#           with docker when there is no podman and a Docker engine answers.
#   test    `make image-test`: builds it the way that works on the
#           project's machines, runs the daemon from it and checks it
#           (tests/image/check.py), then cleans up.
#
# The project's machines have no Docker engine and reach no image registry,
# and podman's OCI runtime cannot set rlimits there.  So, with podman:
#   1. the base image, docker.io/library/debian:bookworm-slim, is made here:
#      `debootstrap --variant=minbase bookworm`, slimmed the way Debian's
#      official slim images are (no documentation, manual pages or
#      translations), then `podman import`ed.  Its tarball is cached in
#      $POTHOLED_IMAGE_CACHE (default ${XDG_CACHE_HOME:-$HOME/.cache}/potholed)
#      and remade when older than 30 days; the imported image itself stays
#      in podman's storage, so later runs skip both steps.
#   2. `podman build --pull=never --isolation=chroot --format docker` (the
#      docker format keeps the HEALTHCHECK, which OCI images drop).
#   3. test only: the image is run without `podman run`: its file system is
#      mounted read-only with `podman image mount`, and check.py chroots into
#      it as the image's USER, with its Env, Entrypoint and Cmd, in a network
#      namespace of its own (so 0.0.0.0:8080 is the namespace's, not the
#      machine's, and nothing else on the machine is in the way).
#
# Every step that cannot run fails with its reason; nothing is skipped.
set -euo pipefail

cd "$(dirname "$0")/.."
IMAGE=${POTHOLED_IMAGE:-localhost/potholed:latest}
BASE=docker.io/library/debian:bookworm-slim
MIRROR=${POTHOLED_DEBIAN_MIRROR:-http://deb.debian.org/debian}
CACHE=${POTHOLED_IMAGE_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/potholed}
BASE_TAR=$CACHE/debian-bookworm-minbase-slim.tar
MAX_MB=150

die() {
    echo "image: FAIL: $*" >&2
    exit 1
}
note() { echo "image: $*" >&2; }
need() {
    for t in "$@"; do
        command -v "$t" >/dev/null 2>&1 ||
            die "'$t' is not installed (sh scripts/install-deps.sh image)"
    done
}

# --- the base image ------------------------------------------------------------
# make_base_tar: debootstrap, slimmed like the official bookworm-slim, into
# $BASE_TAR.
make_base_tar() {
    need debootstrap
    local root
    root=$(mktemp -d "${TMPDIR:-/tmp}/potholed-base.XXXXXX")
    BASE_ROOT=$root
    note "debootstrap --variant=minbase bookworm (a few minutes; cached in $CACHE)"
    nice -n 10 debootstrap --variant=minbase bookworm "$root" "$MIRROR" \
        >"$root.log" 2>&1 ||
        die "debootstrap failed ($MIRROR): $(tail -n 5 "$root.log")"
    rm -f "$root.log"
    # What Debian's official slim images carry (docker-debian-artifacts):
    # dpkg leaves out documentation, manuals and translations of every
    # package installed later and does not fsync (a layer is thrown away
    # whole if a build fails), apt keeps no package cache, and no service is
    # started by a package's installation.
    cat >"$root/etc/dpkg/dpkg.cfg.d/docker" <<'EOF'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/groff/*
path-exclude /usr/share/info/*
path-exclude /usr/share/linda/*
path-exclude /usr/share/lintian/*
path-exclude /usr/share/locale/*
path-exclude /usr/share/man/*
EOF
    cat >"$root/etc/apt/apt.conf.d/docker-clean" <<'EOF'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
EOF
    echo 'Acquire::Languages "none";' >"$root/etc/apt/apt.conf.d/docker-no-languages"
    echo 'Acquire::GzipIndexes "true";' >"$root/etc/apt/apt.conf.d/docker-gzip-indexes"
    echo force-unsafe-io >"$root/etc/dpkg/dpkg.cfg.d/docker-apt-speedup"
    printf '#!/bin/sh\nexit 101\n' >"$root/usr/sbin/policy-rc.d"
    chmod 755 "$root/usr/sbin/policy-rc.d"
    # The same suites as the official image: updates and security too.
    rm -f "$root/etc/apt/sources.list"
    cat >"$root/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $MIRROR
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: ${MIRROR%/debian}/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
    find "$root/usr/share/doc" -mindepth 1 -not -name copyright \
        -not -type d -delete
    find "$root/usr/share/doc" -mindepth 1 -type d -empty -delete
    rm -rf "$root"/usr/share/{groff,info,linda,lintian,locale,man}/* \
        "$root"/var/cache/apt/* "$root"/var/lib/apt/lists/* \
        "$root"/var/log/* "$root"/tmp/* "$root"/debootstrap
    mkdir -p "$CACHE"
    tar --numeric-owner -C "$root" -cf "$BASE_TAR.part" . ||
        die "could not write $BASE_TAR"
    mv "$BASE_TAR.part" "$BASE_TAR"
    rm -rf "$root"
    BASE_ROOT=
}

# ensure_base: $BASE in podman's storage, from the cached tarball, made
# first when it is missing or older than 30 days.
ensure_base() {
    if podman image exists "$BASE"; then
        return 0
    fi
    if [ ! -f "$BASE_TAR" ] || [ -z "$(find "$BASE_TAR" -mtime -30)" ]; then
        make_base_tar
    fi
    note "podman import $BASE_TAR as $BASE"
    # The official image's PATH and CMD; an imported tarball has no config.
    podman import \
        --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
        --change 'CMD ["bash"]' "$BASE_TAR" "$BASE" >/dev/null ||
        die "podman import of $BASE_TAR failed"
}

# --- the build -------------------------------------------------------------------
# The build stage is tagged too ($BUILD_IMAGE): it holds the compiled tree
# and is the layer cache of the next build.  The images that a new build
# replaces are removed (by id: nothing else in podman's storage is touched),
# so repeated builds do not fill the disk.
BUILD_IMAGE=${IMAGE%:*}-build:${IMAGE##*:}
# The dashboard's bundle, made on this host (which has the npm registry)
# and handed to the build stage in .image-web/ (Dockerfile).
web_bundle() {
    make --no-print-directory build/web/app.js ||
        die "cannot bundle the dashboard (make build/web/app.js)"
    rm -rf .image-web && mkdir -p .image-web &&
        cp build/web/app.js build/web/app.css .image-web/ ||
        die "cannot copy the dashboard's bundle into .image-web/"
}
build_podman() {
    local old="" new="" f i
    need podman
    ensure_base
    for i in "$IMAGE" "$BUILD_IMAGE"; do
        old="$old $(podman image inspect --format '{{.Id}}' "$i" 2>/dev/null || true)"
    done
    web_bundle
    f=(--pull=never --isolation=chroot --format docker --layers -f Dockerfile)
    note "podman build ${f[*]} --target build -t $BUILD_IMAGE (compiles, runs the tests)"
    nice -n 10 podman build "${f[@]}" --target build -t "$BUILD_IMAGE" . ||
        die "podman build of the build stage failed (its output is above)"
    note "podman build ${f[*]} -t $IMAGE"
    nice -n 10 podman build "${f[@]}" -t "$IMAGE" . ||
        die "podman build failed (its output is above)"
    for i in "$IMAGE" "$BUILD_IMAGE"; do
        new="$new $(podman image inspect --format '{{.Id}}' "$i")"
    done
    for id in $old; do
        case "$new " in
        *" $id "*) ;;
        *) remove_chain "$id" ;;
        esac
    done
}

# remove_chain ID: removes the image ID and then its parents (the layer
# cache of an older build), up to the first one that is tagged or still the
# parent of another image (podman rmi refuses those).
remove_chain() {
    local id=$1 parent i=0
    while [ -n "$id" ] && [ "$i" -lt 64 ]; do
        [ "$(podman image inspect --format '{{len .RepoTags}}' "$id" 2>/dev/null)" = 0 ] ||
            return 0
        parent=$(podman image inspect --format '{{.Parent}}' "$id")
        podman rmi "$id" >/dev/null 2>&1 || return 0
        id=$parent
        i=$((i + 1))
    done
}

build() {
    if command -v podman >/dev/null 2>&1; then
        build_podman
    elif command -v docker >/dev/null 2>&1 && docker info >/dev/null 2>&1; then
        web_bundle
        note "docker build -t $IMAGE"
        nice -n 10 docker build -t "$IMAGE" -f Dockerfile . ||
            die "docker build failed (its output is above)"
    elif command -v docker >/dev/null 2>&1; then
        die "no podman, and the docker client finds no Docker engine" \
            "(sh scripts/install-deps.sh image installs podman)"
    else
        die "neither podman nor docker is installed" \
            "(sh scripts/install-deps.sh image installs podman)"
    fi
    note "built $IMAGE"
}

# --- the test --------------------------------------------------------------------
BASE_ROOT=
WORK=
MNT=
NS=
# shellcheck disable=SC2317 # runs from the EXIT trap
cleanup() {
    [ -n "$NS" ] && { ip netns delete "$NS" 2>/dev/null || true; }
    [ -n "$MNT" ] && { podman image unmount "$IMAGE" >/dev/null 2>&1 || true; }
    [ -n "$WORK" ] && rm -rf "$WORK"
    [ -n "$BASE_ROOT" ] && rm -rf "$BASE_ROOT" "$BASE_ROOT.log"
    return 0
}

image_test() {
    local t0 size_mb ref
    t0=$(date +%s)
    need podman ip python3 chroot
    [ "$(id -u)" -eq 0 ] ||
        die "image-test needs root (chroot, podman image mount, ip netns)"
    [ -x build/potholed ] || die "build/potholed is missing (make)"
    WORK=$(mktemp -d "${TMPDIR:-/tmp}/potholed-image-test.XXXXXX")

    build_podman

    # The reference answer, from the binary built on this machine.
    ref=$WORK/reference.json
    build/potholed compute examples/quarter-car.json >"$ref" ||
        die "build/potholed compute examples/quarter-car.json failed"

    podman image inspect "$IMAGE" >"$WORK/inspect.json" ||
        die "podman image inspect $IMAGE failed"
    size_mb=$(python3 -c 'import json,sys; print("%.1f" % (json.load(open(sys.argv[1]))[0]["Size"] / 1e6))' "$WORK/inspect.json")
    note "image size: $size_mb MB (podman image inspect .Size, uncompressed; target <= $MAX_MB MB)"
    python3 -c 'import sys; sys.exit(float(sys.argv[1]) > float(sys.argv[2]))' \
        "$size_mb" "$MAX_MB" || die "the image is $size_mb MB, over $MAX_MB MB"

    MNT=$(podman image mount "$IMAGE") || die "podman image mount $IMAGE failed"
    [ -x "$MNT/usr/local/bin/potholed" ] ||
        die "$MNT/usr/local/bin/potholed is missing from the mounted image"

    NS=potholed-image-test-$$
    ip netns add "$NS" || die "ip netns add $NS failed"
    ip -n "$NS" link set lo up || die "could not bring up lo in $NS"

    # check.py needs its own mount namespace for /proc and /dev in the
    # image, and `ip netns exec` gives it one (private to it).
    ip netns exec "$NS" python3 tests/image/check.py --root "$MNT" \
        --inspect "$WORK/inspect.json" --request examples/quarter-car.json \
        --reference "$ref" ||
        die "the checks of tests/image/check.py failed (above)"
    note "image-test passed in $(($(date +%s) - t0)) s; image $IMAGE, $size_mb MB"
}

trap cleanup EXIT
trap 'exit 130' INT TERM HUP
# One build or test at a time on a machine: they share the tags, the base
# and podman's layer cache.
mkdir -p "$CACHE"
exec 9>"$CACHE/lock"
flock -w 3600 9 || die "another image.sh still holds $CACHE/lock after an hour"
case ${1:-} in
build) build ;;
test) image_test ;;
*)
    echo "usage: bash scripts/image.sh build|test" >&2
    exit 2
    ;;
esac

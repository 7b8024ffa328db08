#!/bin/sh
# Installs the Debian packages potholed builds and tests with, and only the
# ones that are missing, so that `make test` alone works on a fresh Debian 12
# machine.  This file is the one list of those packages.
#
#   sh scripts/install-deps.sh [GROUP...]      (no GROUP: test)
#
# Groups:
#   build   compile with the dashboard's bundle made elsewhere
#           (PREBUILT_WEB), and run the Criterion suite but its browser
#           tests (the integration suites need promtool, from prometheus).
#           The Dockerfile's build stage installs this group.
#   test    build, plus Node.js (esbuild bundles the dashboard, web/; the
#           contract suite) and chromium (and a font for its screenshots)
#           for the browser tests (tests/browser/, driven by
#           playwright-core from tools/): what `make test` needs.
#   image   podman and debootstrap, for `make image` and `make image-test`
#           (only those targets install it).
#   deploy  yamllint and Node.js, for `make deploy-check`.
#   fuzz    clang-14 and libclang-rt-14-dev, for `make fuzz` (only).
#   format  clang-format (Debian 12's, 14), for `make format` and
#           `make format-check`: the output depends on the version.
set -eu

BUILD_PACKAGES="
build-essential
pkg-config
libjansson-dev
liblapacke-dev
libssl-dev
libcriterion-dev
libmicrohttpd-dev
libgsl-dev
libcurl4-openssl-dev
zlib1g-dev
prometheus
python3
valgrind
wrk
"
TEST_PACKAGES="
chromium
fonts-dejavu-core
"
# podman needs no uidmap or fuse-overlayfs as root (its overlay driver is
# the kernel's); iproute2 (ip netns) and python3 run image-test's checks.
IMAGE_PACKAGES="
podman
debootstrap
iproute2
python3
"
DEPLOY_PACKAGES="
yamllint
"
# make fuzz: clang-14 and its libFuzzer and sanitizer runtimes.
FUZZ_PACKAGES="
clang-14
libclang-rt-14-dev
"

FORMAT_PACKAGES="
clang-format
"

[ $# -gt 0 ] || set -- test
packages=""
node=no
for group in "$@"; do
    case $group in
    build) packages="$packages $BUILD_PACKAGES" ;;
    test)
        packages="$packages $BUILD_PACKAGES $TEST_PACKAGES"
        node=yes
        ;;
    image) packages="$packages $IMAGE_PACKAGES" ;;
    deploy)
        packages="$packages $DEPLOY_PACKAGES"
        node=yes
        ;;
    fuzz) packages="$packages $FUZZ_PACKAGES" ;;
    format) packages="$packages $FORMAT_PACKAGES" ;;
    *)
        echo "install-deps: unknown group '$group' (build, test, image," \
            "deploy, fuzz, format)" >&2
        exit 2
        ;;
    esac
done

missing=""
# Node.js runs the OpenAPI lint and contract checks and the manifest checks
# (tools/); any packaged node 18 or newer will do, so only install Debian's
# when there is none.
if [ "$node" = yes ] &&
    { ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; }; then
    missing="nodejs npm"
fi
for p in $packages; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
        case " $missing " in
        *" $p "*) ;;
        *) missing="$missing $p" ;;
        esac
    fi
done

[ -z "$missing" ] && exit 0

echo "install-deps: installing:$missing" >&2
if [ "$(id -u)" -ne 0 ]; then
    SUDO=sudo
else
    SUDO=
fi
export DEBIAN_FRONTEND=noninteractive
# The package lists of a fresh machine are empty or stale: refresh them once.
$SUDO apt-get update -qq >&2
# shellcheck disable=SC2086
$SUDO apt-get install -y -qq --no-install-recommends $missing >&2

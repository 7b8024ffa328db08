#!/bin/sh
# Installs the Debian packages potholed builds and tests with, and only the
# ones that are missing, so that `make test` alone works on a fresh Debian 12
# machine.  This file is the one list of those packages.
set -eu

# `install-deps.sh fuzz` (make fuzz) also wants clang-14 and its libFuzzer
# and sanitizer runtimes; the everyday build and tests do not need them.
FUZZ=
[ "${1:-}" = fuzz ] && FUZZ="clang-14 libclang-rt-14-dev"

PACKAGES="
build-essential
pkg-config
libjansson-dev
liblapacke-dev
libssl-dev
libcriterion-dev
libmicrohttpd-dev
libcurl4-openssl-dev
prometheus
python3
"

missing=""
# Node.js runs the OpenAPI lint and contract checks (tools/); any packaged
# node 18 or newer will do, so only install Debian's when there is none.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    missing="nodejs npm"
fi
for p in $PACKAGES $FUZZ; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
        missing="$missing $p"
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

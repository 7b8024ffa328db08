#!/bin/sh
# measure.sh [BUILD_DIR]: the figures deploy/base's resources and the
# capacity example of docs/operations.md come from.
#
# Starts BUILD_DIR/potholed serve (default build/) on a free port of
# 127.0.0.1 with the settings of the pods, deploy/base/potholed.env (only
# --bind, --port and --admin-port are overridden: no admin listener, whose
# fixed port could be taken on this machine), and drives it with wrk for
# MEASURE_DURATION each (default 10s):
#
#   (a)  POST /coefficients, the quarter car at one point, cache hit, -c16
#   (a') the same over 256 connections: what many open connections cost
#   (b)  the half car with both curves at 1000 points, cache hit, -c16
#   (c)  a 50-DOF `matrices` vehicle, a different one on every request, so
#        every request is decomposed and the cache fills to its bounds
#
# For each it prints requests/s, the latency p50 and p99, the CPU the daemon
# used (cores: its user + system time over the run's wall time, from /proc)
# and per request, and its resident memory after the run; then the peak
# resident memory of the whole run (VmHWM).  wrk runs on the same machine
# and takes CPU from the daemon, so requests/s is what one pod sustains
# with a client beside it: a lower bound.  Everything is bounded in time
# and the daemon is stopped on exit.  wrk and curl are needed (apt-get
# install wrk curl).
set -eu

BUILD=${1:-build}
HERE=$(cd "$(dirname "$0")" && pwd)
BENCH=$HERE/../bench
DUR=${MEASURE_DURATION:-10s}
DAEMON=$BUILD/potholed

die() {
    echo "measure: $*" >&2
    exit 1
}
[ -x "$DAEMON" ] || die "$DAEMON is missing (make)"
command -v wrk >/dev/null 2>&1 || die "wrk is missing (apt-get install wrk)"
command -v curl >/dev/null 2>&1 || die "curl is missing (apt-get install curl)"

TMP=$(mktemp -d "${TMPDIR:-/tmp}/measure.XXXXXX")
PID=
# shellcheck disable=SC2317 # runs from the EXIT trap
cleanup() {
    if [ -n "$PID" ] && kill -TERM "$PID" 2>/dev/null; then
        i=0
        while kill -0 "$PID" 2>/dev/null && [ "$i" -lt 150 ]; do
            sleep 0.1
            i=$((i + 1))
        done
        kill -KILL "$PID" 2>/dev/null || true
    fi
    rm -rf "$TMP"
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP

# The pods' settings: every POTHOLED_* line of the ConfigMap's env file.
env_args=$(grep -E '^POTHOLED_[A-Z_]+=' "$HERE/base/potholed.env") ||
    die "no POTHOLED_ settings in $HERE/base/potholed.env"
# shellcheck disable=SC2086 # one word per KEY=VALUE line, none has spaces
env $env_args "$DAEMON" serve --bind 127.0.0.1 --port 0 --admin-port 0 \
    2>"$TMP/daemon.log" &
PID=$!
i=0
PORT=
while [ "$i" -lt 100 ] && [ -z "$PORT" ]; do
    PORT=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9][0-9]*\).*/\1/p' "$TMP/daemon.log")
    sleep 0.1
    i=$((i + 1))
done
[ -n "$PORT" ] || die "the daemon did not start: $(cat "$TMP/daemon.log")"
URL=http://127.0.0.1:$PORT/coefficients

cp "$HERE/../examples/quarter-car.json" "$TMP/a.json"
# (b): the half car of bench/http-bench.sh, both curves at 1000 points.
cat >"$TMP/b.json" <<'EOF'
{"vehicle":{"model":"rigid_body","mass":36000,"pitch_inertia":144000,"axles":[{"position":1.5,"unsprung_mass":2000,"suspension_stiffness":4e6,"tire_stiffness":1.2e7},{"position":-1.5,"unsprung_mass":2000,"suspension_stiffness":4e6,"tire_stiffness":1.2e7}]},"irregularity":{"shape":"cosine","depth":0.01,"width":1.0},"speed":10,"curves":{"b_over_v":{"min":0.005,"max":1,"points":1000},"speed":{"min":2,"max":40,"points":1000}}}
EOF
# (c): the 50-DOF chain of bench/http-bench.sh; matrices.lua puts a
# different first mass into every request.
awk 'BEGIN {
    n = 50; k = 2e6; kt = 8e6; split("0 16 33 49", c, " ")
    printf "{\"vehicle\":{\"model\":\"matrices\",\"mass\":["
    for (i = 0; i < n; i++) {
        printf "%s[", i ? "," : ""
        for (j = 0; j < n; j++)
            printf "%s%s", j ? "," : "", i != j ? "0" : (i ? "1000" : "@MASS0@")
        printf "]"
    }
    printf "],\"free_stiffness\":["
    for (i = 0; i < n; i++) {
        printf "%s[", i ? "," : ""
        for (j = 0; j < n; j++) {
            v = 0
            if (i == j) v = (i == 0 || i == n - 1) ? k : 2 * k
            else if (i - j == 1 || j - i == 1) v = -k
            printf "%s%.0f", j ? "," : "", v
        }
        printf "]"
    }
    printf "],\"sensor\":["
    for (s = 1; s <= 4; s++) {
        printf "%s[", (s > 1) ? "," : ""
        for (j = 0; j < n; j++) printf "%s%d", j ? "," : "", j == c[s] ? 1 : 0
        printf "]"
    }
    printf "],\"contact_stiffness\":["
    for (s = 1; s <= 4; s++) {
        printf "%s[", (s > 1) ? "," : ""
        for (t = 1; t <= 4; t++) printf "%s%.0f", (t > 1) ? "," : "", (s == t) ? kt : 0
        printf "]"
    }
    printf "],\"contact_positions\":[0,1.5,6,7.3],\"gravity_dofs\":["
    for (j = 0; j < n; j++) printf "%s1", j ? "," : ""
    printf "]},\"irregularity\":{\"shape\":\"cosine\",\"depth\":0.01,"
    printf "\"width\":1.2},\"speed\":20}\n"
}' >"$TMP/c.template.json"

for f in a b; do # each vehicle in the cache before its run
    code=$(curl -s -m 10 -o /dev/null -w '%{http_code}' -H 'Content-Type: application/json' \
        --data-binary "@$TMP/$f.json" "$URL") || code=000
    [ "$code" = 200 ] || die "probe $f: POST answered $code"
done

hz=$(getconf CLK_TCK)
ticks() { awk '{ print $14 + $15 }' "/proc/$PID/stat"; }
kib() { sed -n "s/^$1:[[:space:]]*\([0-9]*\) kB/\1/p" "/proc/$PID/status"; }
field() { sed -n "s/^@@wrk .*\"$2\":\([0-9.][0-9.]*\).*/\1/p" "$TMP/$1.wrk"; }

echo "| run | requests/s | p50 | p99 | daemon CPU (cores) | CPU per request | RSS after |"
echo "|---|---:|---:|---:|---:|---:|---:|"
echo "| idle, after start | | | | | | $(($(kib VmRSS) / 1024)) MiB |"
# run NAME LABEL CONNECTIONS SCRIPT ARGS...
run() {
    name=$1 label=$2 conns=$3 script=$4
    shift 4
    t0=$(ticks)
    w0=$(date +%s.%N)
    timeout 120 wrk -t2 -c"$conns" -d"$DUR" --timeout 10s --latency \
        -s "$BENCH/$script" "$URL" -- "$@" >"$TMP/$name.wrk" 2>&1 ||
        die "wrk $name failed: $(cat "$TMP/$name.wrk")"
    w1=$(date +%s.%N)
    t1=$(ticks)
    grep -q '^@@wrk ' "$TMP/$name.wrk" || die "wrk $name printed no summary"
    bad=$(($(field "$name" status) + $(field "$name" connect) + $(field "$name" read) +
        $(field "$name" write) + $(field "$name" timeout)))
    [ "$bad" -eq 0 ] || die "wrk $name: $bad errors or non-2xx answers"
    awk -v l="$label" -v rps="$(field "$name" rps)" -v p50="$(field "$name" p50_us)" \
        -v p99="$(field "$name" p99_us)" -v t="$((t1 - t0))" -v hz="$hz" \
        -v w="$(awk -v a="$w0" -v b="$w1" 'BEGIN { print b - a }')" \
        -v n="$(field "$name" requests)" -v rss="$(kib VmRSS)" 'BEGIN {
            cpu = t / hz; per = cpu / n
            if (per >= 1e-3) ps = sprintf("%.2f ms", per * 1e3)
            else ps = sprintf("%.0f us", per * 1e6)
            printf("| %s | %.0f | %.2f ms | %.2f ms | %.2f | %s | %d MiB |\n", l, rps,
                p50 / 1000, p99 / 1000, cpu / w, ps, rss / 1024) }'
}
run a "(a) quarter car, one point, hit, 16 connections" 16 post.lua "$TMP/a.json"
run a256 "(a') the same, 256 connections" 256 post.lua "$TMP/a.json"
run b "(b) half car, curves at 1000 points, hit, 16 connections" 16 post.lua "$TMP/b.json"
run c "(c) 50-DOF matrices, a miss on every request, 16 connections" 16 matrices.lua \
    "$TMP/c.template.json" 0
entries=$(curl -s -m 5 "http://127.0.0.1:$PORT/metrics" | sed -n 's/^potholed_cache_entries \([0-9]*\)$/\1/p')
cbytes=$(curl -s -m 5 "http://127.0.0.1:$PORT/metrics" | sed -n 's/^potholed_cache_bytes \([0-9]*\)$/\1/p')
echo
echo "Peak resident memory (VmHWM) over all runs: $(($(kib VmHWM) / 1024)) MiB;" \
    "the cache after (c): ${entries:-?} entries, $((${cbytes:-0} / 1048576)) MiB."
echo "Machine: $(sed -n 's/^model name[[:space:]]*:[[:space:]]*//p' /proc/cpuinfo | head -n 1)," \
    "$(nproc) CPUs online; wrk -t2 -d$DUR on the same machine; load average" \
    "$(cut -d' ' -f1-3 /proc/loadavg)."

#!/bin/sh
# http-bench.sh BUILD_DIR: the HTTP half of `make bench`.
#
# Starts BUILD_DIR/potholed serve and BUILD_DIR/potholed-bare (bench/bare.c:
# libmicrohttpd with the daemon's flags, thread pool and limits, answering a
# fixed 1.2 kB JSON body) on free ports of 127.0.0.1, with the same number
# of threads, and drives both with wrk in this one run:
#
#   bare  the bare server, POSTed the body of (a)
#   (a)   POST /coefficients, the quarter car at one point, cache hit;
#         bare and (a) alternate, bare first and last (bare, a, bare, a,
#         ..., bare: HTTP_BENCH_PAIRS runs of (a)), and each (a) run is
#         compared with the mean of the bare runs on either side of it, so
#         that a change of the machine's load biases no pair one way
#   (b)   the paper's half car with both curves at 1000 points, cache hit
#   (c)   a 50-DOF `matrices` chain, a different vehicle on every request,
#         so every one misses the cache (decomposed by LAPACK)
#   (b1)  (b) again over one connection: its latency without queueing
#   (s)   a 100-value study of the tractor-semitrailer (one POST /studies) against
#         100 POST /coefficients of the same vehicles over one keep-alive
#         connection, cold (every vehicle new) and hot (all cached)
#   (n)   an NDJSON batch of 100,000 cached quarter-car lines over one
#         connection against (a), the daemon's peak RSS around it, and
#         `potholed compute --ndjson` on the same lines (vehicle inline)
#
# It prints a markdown table (requests/s, latency p50/p90/p99, non-2xx and
# socket errors, and the server's and wrk's CPU time per request from
# /proc, which a busy shared machine disturbs less than requests/s), the
# ratio (a)/bare of every pair, the least of them, and the targets:
# (a) >= 0.9 x bare requests/s in every pair, (b) p50 <= 10 ms.  For (b)
# it also prints
# the least p50 the load allows: with 16 requests always in flight on N
# CPUs that also run wrk, a request waits for 16 x (server + wrk CPU per
# request) / N whatever the code does between its CPU-bound steps.  A missed target is
# reported, not an error.  The exit status is 1 when the benchmark itself is
# broken: a server that does not start, a probe request not answered 200,
# any non-2xx response or socket error under wrk, or a hit in (c).
#
# Everything is bounded in time.  Knobs (environment):
#   HTTP_BENCH_DURATION    wrk -d of each measured run   (default 10s)
#   HTTP_BENCH_PAIRS       runs of (a) between bare runs (default 3)
#   HTTP_BENCH_PAIR_DURATION  wrk -d of each of those runs (default 5s)
#   HTTP_BENCH_WARMUP      wrk -d of each warm-up run    (default 2s)
#   HTTP_BENCH_WRK_THREADS wrk -t                        (default 2)
#   HTTP_BENCH_CONNECTIONS wrk -c                        (default 16)
#   HTTP_BENCH_THREADS     --threads of both servers     (default nproc)
# wrk is installed with apt-get when it is missing (root, or sudo).
set -eu

BUILD=${1:?usage: sh bench/http-bench.sh BUILD_DIR}
HERE=$(cd "$(dirname "$0")" && pwd)
DUR=${HTTP_BENCH_DURATION:-10s}
PAIRS=${HTTP_BENCH_PAIRS:-3}
PDUR=${HTTP_BENCH_PAIR_DURATION:-5s}
WARM=${HTTP_BENCH_WARMUP:-2s}
WT=${HTTP_BENCH_WRK_THREADS:-2}
WC=${HTTP_BENCH_CONNECTIONS:-16}
THREADS=${HTTP_BENCH_THREADS:-$(nproc)}
DAEMON=$BUILD/potholed
BARE=$BUILD/potholed-bare

die() {
    echo "http-bench: $*" >&2
    exit 1
}

[ -x "$DAEMON" ] || die "$DAEMON is missing (make $DAEMON)"
[ -x "$BARE" ] || die "$BARE is missing (make $BARE)"
[ "$WT" -le 64 ] || die "HTTP_BENCH_WRK_THREADS must be at most 64"
[ "$PAIRS" -ge 1 ] && [ "$PAIRS" -le 10 ] ||
    die "HTTP_BENCH_PAIRS must be 1 to 10"

# --- wrk and curl, from Debian when missing ---------------------------------
apt_install() {
    if [ "$(id -u)" -eq 0 ]; then
        sudo=
    elif command -v sudo >/dev/null 2>&1; then
        sudo="sudo -n"
    else
        die "$1 is missing and this is not root: apt-get install $1"
    fi
    echo "http-bench: installing $*" >&2
    export DEBIAN_FRONTEND=noninteractive
    $sudo timeout 600 apt-get install -y -q "$@" >/dev/null ||
        { $sudo timeout 600 apt-get update -q >/dev/null &&
          $sudo timeout 600 apt-get install -y -q "$@" >/dev/null; } ||
        die "apt-get install $* failed"
}
command -v wrk >/dev/null 2>&1 || apt_install wrk
command -v curl >/dev/null 2>&1 || apt_install curl

# --- servers, and their cleanup ----------------------------------------------
TMP=$(mktemp -d "${TMPDIR:-/tmp}/http-bench.XXXXXX")
DPID=
BPID=

# shellcheck disable=SC2317 # stop and cleanup run from the EXIT trap
stop() { # pid: TERM, up to 15 s (the daemon drains), then KILL
    [ -n "$1" ] || return 0
    kill -TERM "$1" 2>/dev/null || return 0
    i=0
    while kill -0 "$1" 2>/dev/null && [ "$i" -lt 150 ]; do
        sleep 0.1
        i=$((i + 1))
    done
    kill -KILL "$1" 2>/dev/null || true
    wait "$1" 2>/dev/null || true
}
# shellcheck disable=SC2317
cleanup() {
    stop "$DPID"
    stop "$BPID"
    rm -rf "$TMP"
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP

# --max-work 1e8: the study (s) of 100 trucks costs about 3.6e7, past the
# default 5e6 (every /coefficients of it is far under).
"$DAEMON" serve --port 0 --threads "$THREADS" --max-work 1e8 \
    2>"$TMP/daemon.log" &
DPID=$!
"$BARE" --threads "$THREADS" 0 >"$TMP/bare.out" 2>"$TMP/bare.log" &
BPID=$!

# port_of FILE: the port of its "listening on 127.0.0.1:PORT", waiting 10 s.
port_of() {
    i=0
    while [ "$i" -lt 100 ]; do
        p=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9][0-9]*\).*/\1/p' "$1")
        if [ -n "$p" ]; then
            echo "$p"
            return 0
        fi
        sleep 0.1
        i=$((i + 1))
    done
    return 1
}
DPORT=$(port_of "$TMP/daemon.log") ||
    die "the daemon did not start: $(cat "$TMP/daemon.log")"
BPORT=$(port_of "$TMP/bare.out") ||
    die "the bare server did not start: $(cat "$TMP/bare.log")"
D=http://127.0.0.1:$DPORT
B=http://127.0.0.1:$BPORT
[ "$(curl -s -m 5 -o /dev/null -w '%{http_code}' "$D/readyz")" = 200 ] ||
    die "$D/readyz is not 200"

# --- request bodies ------------------------------------------------------------
# (a) and (b): bench/request-a.json and request-b.json, which
# potholed-bench also times in process.
cp "$HERE/request-a.json" "$TMP/a.json"
cp "$HERE/request-b.json" "$TMP/b.json"
# (c): 50 masses of 1000 kg in a chain, 2e6 N/m between neighbours, tyres
# of 8e6 N/m under masses 0, 16, 33 and 49 at 0, 1.5, 6 and 7.3 m.  K is
# SPD (a connected chain held by the tyres); bench/matrices.lua replaces
# @MASS0@, the first mass, by a different value on every request.
awk 'BEGIN {
    n = 50; k = 2e6; kt = 8e6; split("0 16 33 49", c, " ")
    printf "{\"vehicle\":{\"model\":\"matrices\",\"mass\":["
    for (i = 0; i < n; i++) {
        printf "%s[", i ? "," : ""
        for (j = 0; j < n; j++)
            printf "%s%s", j ? "," : "",
                i != j ? "0" : (i ? "1000" : "@MASS0@")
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
        for (j = 0; j < n; j++)
            printf "%s%d", j ? "," : "", j == c[s] ? 1 : 0
        printf "]"
    }
    printf "],\"contact_stiffness\":["
    for (s = 1; s <= 4; s++) {
        printf "%s[", (s > 1) ? "," : ""
        for (t = 1; t <= 4; t++)
            printf "%s%.0f", (t > 1) ? "," : "", (s == t) ? kt : 0
        printf "]"
    }
    printf "],\"contact_positions\":[0,1.5,6,7.3],\"gravity_dofs\":["
    for (j = 0; j < n; j++)
        printf "%s1", j ? "," : ""
    printf "]},\"irregularity\":{\"shape\":\"cosine\",\"depth\":0.01,"
    printf "\"width\":1.2},\"speed\":20}\n"
}' >"$TMP/c.template.json"
sed 's/@MASS0@/999.5/' "$TMP/c.template.json" >"$TMP/c.probe.json"

# probe NAME URL FILE: one POST must answer 200 (the body is kept).
probe() {
    code=$(curl -s -m 10 -o "$TMP/$1.answer" -w '%{http_code}' -X POST \
        -H 'Content-Type: application/json' --data-binary "@$3" "$2") ||
        code=000
    [ "$code" = 200 ] ||
        die "probe $1: POST $2 answered $code: $(head -c 600 "$TMP/$1.answer" 2>/dev/null)"
}
probe bare "$B/coefficients" "$TMP/a.json"
probe a "$D/coefficients" "$TMP/a.json" # puts the quarter car in the cache
probe b "$D/coefficients" "$TMP/b.json" # and the half car
probe c "$D/coefficients" "$TMP/c.probe.json"
grep -q '"dofs":50,"contacts":4' "$TMP/c.answer" ||
    die "probe c: not a 50-DOF, 4-contact answer"
probe a2 "$D/coefficients" "$TMP/a.json"
grep -q '"cache":"hit"' "$TMP/a2.answer" ||
    die "probe a: the second quarter car is not a cache hit"

# --- wrk ---------------------------------------------------------------------
# ticks PID: CPU time the process has used (user + system), clock ticks.
ticks() {
    awk '{ print $14 + $15 }' "/proc/$1/stat"
}
# run NAME DURATION URL SCRIPT ARGS...: wrk's output in $TMP/NAME.wrk, and
# in $TMP/NAME.ticks the CPU time the server spent on the run.
run() {
    name=$1 dur=$2 url=$3 script=$4
    shift 4
    case $url in
    "$B"*) spid=$BPID ;;
    *) spid=$DPID ;;
    esac
    t0=$(ticks "$spid")
    # wrk runs in a shell of its own, which reads its children's CPU time
    # (cutime + cstime: wrk's, once waited for) into NAME.client.
    timeout 120 sh -c '
        out=$1
        shift
        wrk "$@" >"$out" 2>&1
        st=$?
        awk "{ print \$16 + \$17 }" /proc/$$/stat >"${out%.wrk}.client"
        exit $st' sh "$TMP/$name.wrk" -t"$WT" -c"$WC" -d"$dur" \
        --timeout 10s --latency -s "$HERE/$script" "$url" -- "$@" ||
        die "wrk $name failed: $(cat "$TMP/$name.wrk")"
    grep -q '^@@wrk ' "$TMP/$name.wrk" ||
        die "wrk $name printed no summary: $(cat "$TMP/$name.wrk")"
    settle
    echo $(($(ticks "$spid") - t0)) >"$TMP/$name.ticks"
}
# get NAME FIELD: a number of the @@wrk summary line.
get() {
    sed -n "s/^@@wrk .*\"$2\":\([0-9.][0-9.]*\).*/\1/p" "$TMP/$1.wrk"
}
count() { # count PATTERN: lines of the daemon's log holding it
    grep -c "$1" "$TMP/daemon.log" || true
}
# settle: wait (up to 10 s) until the daemon has answered the requests wrk
# left in flight, so that a run neither starts under the tail of the last
# one nor has it in its log window.
settle() {
    i=0
    while [ "$i" -lt 100 ]; do
        n=$(curl -s -m 2 "$D/metrics" |
            sed -n 's/^potholed_inflight_requests \([0-9]*\)$/\1/p')
        [ "${n:-1}" -le 1 ] && return 0 # the scrape itself is in flight
        sleep 0.1
        i=$((i + 1))
    done
    die "the daemon still has requests in flight 10 s after wrk ended"
}

LOAD0=$(cut -d' ' -f1-3 /proc/loadavg)
echo "http-bench: warming up ($WARM each)" >&2
run warm-bare "$WARM" "$B/coefficients" post.lua "$TMP/a.json"
run warm-a "$WARM" "$D/coefficients" post.lua "$TMP/a.json"
run warm-b "$WARM" "$D/coefficients" post.lua "$TMP/b.json"
run warm-c "$WARM" "$D/coefficients" matrices.lua "$TMP/c.template.json" 500000000

echo "http-bench: measuring bare and (a) alternately ($PAIRS pairs of $PDUR)," \
    "then the rest ($DUR each)" >&2
pr=1
run bare1 "$PDUR" "$B/coefficients" post.lua "$TMP/a.json"
while [ "$pr" -le "$PAIRS" ]; do
    run "a$pr" "$PDUR" "$D/coefficients" post.lua "$TMP/a.json"
    run "bare$((pr + 1))" "$PDUR" "$B/coefficients" post.lua "$TMP/a.json"
    pr=$((pr + 1))
done
run b "$DUR" "$D/coefficients" post.lua "$TMP/b.json"
WC_SAVED=$WC WT_SAVED=$WT
WC=1 WT=1
run b1 "$DUR" "$D/coefficients" post.lua "$TMP/b.json"
WC=$WC_SAVED WT=$WT_SAVED
hits0=$(count '"cache":"hit"')
miss0=$(count '"cache":"miss"')
run c "$DUR" "$D/coefficients" matrices.lua "$TMP/c.template.json" 0
hits_c=$(($(count '"cache":"hit"') - hits0))
miss_c=$(($(count '"cache":"miss"') - miss0))

# --- (s) a 100-value study against 100 /coefficients requests --------------
# The tractor-semitrailer's (examples/tractor-semitrailer.json) steer
# suspension stiffness at 100 values: one POST /studies, and 100 POST
# /coefficients of the same vehicles over one keep-alive connection (one
# curl, --next between the requests; the times are curl's own, so no
# process start is counted), each timed cold (every vehicle new to the
# cache: two disjoint sets of values) and hot (the same requests again,
# every value a hit; best of 5).
truck() { # KS: the articulated vehicle member with its steer axle at KS
    printf '"vehicle":{"model":"articulated","tractor":{"mass":4500,'
    printf '"pitch_inertia":4604},"trailer":{"mass":31450,"pitch_inertia":16302},'
    printf '"kingpin":{"tractor_position":-2.15,"trailer_position":6.15},"axles":['
    printf '{"body":"tractor","position":0.5,"unsprung_mass":700,'
    printf '"suspension_stiffness":%s,"tire_stiffness":1.75e6},' "$1"
    printf '{"body":"tractor","position":-2.5,"unsprung_mass":1100,'
    printf '"suspension_stiffness":1e6,"tire_stiffness":3.5e6},'
    for x in -1.8 -2.9 -4.0; do
        printf '{"body":"trailer","position":%s,"unsprung_mass":750,' "$x"
        printf '"suspension_stiffness":7.5e5,"tire_stiffness":3.5e6}'
        [ "$x" = -4.0 ] || printf ','
    done
    printf ']}'
}
ROAD='"irregularity":{"shape":"cosine","depth":0.01,"width":0.6},"speed":20'
study_doc() { # FIRST: the study document of values FIRST + 6e3 k
    printf '{%s,%s,"study":{"pointers":["/vehicle/axles/0/suspension_stiffness"],"values":[' \
        "$(truck 4e5)" "$ROAD"
    awk -v f="$1" 'BEGIN { for (k = 0; k < 100; k++) printf "%s%.0f", k ? "," : "", f + 6e3 * k }'
    printf ']}}\n'
}
coefficient_docs() { # FIRST DIR: DIR/k.json, the 100 compute documents
    mkdir -p "$2"
    k=0
    while [ "$k" -lt 100 ]; do
        ks=$(awk -v f="$1" -v k="$k" 'BEGIN { printf "%.0f", f + 6e3 * k }')
        printf '{%s,%s}\n' "$(truck "$ks")" "$ROAD" >"$2/$k.json"
        k=$((k + 1))
    done
}
# keepalive: the 100 POSTs over one connection; prints the sum of their
# times (curl's time_total, us: no process start counted); fails unless
# all are 200.
keepalive() {
    set --
    k=0
    while [ "$k" -lt 100 ]; do
        [ "$k" -gt 0 ] && set -- "$@" --next
        set -- "$@" -s -m 30 -o /dev/null -w '%{http_code} %{time_total}\n' \
            -X POST -H 'Content-Type: application/json' \
            --data-binary "@$TMP/cs/$k.json" "$D/coefficients"
        k=$((k + 1))
    done
    curl "$@" >"$TMP/cs.times"
    [ "$(grep -c '^200 ' "$TMP/cs.times")" -eq 100 ] ||
        die "(s): a /coefficients request was not answered 200"
    awk '{ t += $2 } END { printf "%.0f\n", t * 1e6 }' "$TMP/cs.times"
}
# one_study: the study's time (curl's time_total, us).
one_study() {
    out=$(curl -s -m 30 -o "$TMP/s.answer" -w '%{http_code} %{time_total}' \
        -X POST -H 'Content-Type: application/json' \
        --data-binary "@$TMP/s.json" "$D/studies")
    [ "${out%% *}" = 200 ] ||
        die "(s): POST /studies: $(head -c 600 "$TMP/s.answer")"
    echo "${out#* }" | awk '{ printf "%.0f\n", $1 * 1e6 }'
}
study_doc 200000 >"$TMP/s.json"
coefficient_docs 203000 "$TMP/cs"
s_cold=$(one_study)
c_cold=$(keepalive)
s_hot=999999999 c_hot=999999999
r=0
while [ "$r" -lt 5 ]; do
    t=$(one_study)
    [ "$t" -lt "$s_hot" ] && s_hot=$t
    t=$(keepalive)
    [ "$t" -lt "$c_hot" ] && c_hot=$t
    r=$((r + 1))
done
grep -q '"cache":\["hit"' "$TMP/s.answer" || die "(s): the repeated study missed the cache"

# --- (n) NDJSON batches: 100,000 cached quarter-car lines ------------------
# One POST /coefficients of Content-Type application/x-ndjson over one
# connection (curl), each line bench/request-a.json with its vehicle named
# by the vehicle_id of the cached quarter car: its lines/s against (a)'s
# requests/s of this run, and the daemon's peak RSS (VmHWM) before and
# after it.  Then `potholed compute --ndjson` on the same lines with the
# vehicle inline (the command line has no shared cache: its batch
# decomposes the vehicle once, in a cache of its own), at 10,000 and at
# 100,000 lines: lines/s and its peak RSS, which must not grow with the
# input.
NLINES=${HTTP_BENCH_NDJSON_LINES:-100000}
# (c) has filled the cache with other vehicles since: the quarter car is
# put back first.
probe a3 "$D/coefficients" "$TMP/a.json"
vid=$(sed -n 's/.*"vehicle_id":"\([0-9a-f]*\)".*/\1/p' "$TMP/a3.answer")
[ -n "$vid" ] || die "(n): no vehicle_id in the quarter car's answer"
rest=$(sed 's/^{"vehicle":{[^}]*},//' "$TMP/a.json")
awk -v n="$NLINES" -v l="{\"vehicle_id\":\"$vid\",$rest" \
    'BEGIN { for (i = 0; i < n; i++) print l }' >"$TMP/n.ndjson"
awk -v n="$NLINES" -v l="$(cat "$TMP/a.json")" \
    'BEGIN { for (i = 0; i < n; i++) print l }' >"$TMP/n-inline.ndjson"
hwm() { sed -n 's/^VmHWM:[[:space:]]*\([0-9]*\) kB$/\1/p' "/proc/$1/status"; }
# lines_metric OUTCOME: the daemon's count of batch lines of /coefficients
# answered with a result or a problem.
lines_metric() {
    curl -s -m 5 "$D/metrics" | sed -n \
        "s/^potholed_batch_lines_total{route=\"\/coefficients\",outcome=\"$1\"} \([0-9]*\)$/\1/p"
}
# nbatch OUT: one batch, its answer into OUT; prints its seconds (curl's
# time_total) and checks, from the daemon's counts, that every line was
# answered with a result.
nbatch() {
    r0=$(lines_metric result) p0=$(lines_metric problem)
    out=$(curl -s -m 300 -o "$1" -w '%{http_code} %{time_total} %{size_download}' \
        -X POST -H 'Content-Type: application/x-ndjson' \
        --data-binary "@$TMP/n.ndjson" "$D/coefficients")
    set -- $out
    [ "$1" = 200 ] || die "(n): the batch answered $1"
    # Written after the last chunk: wait for the counts to move (5 s).
    i=0
    while [ "$(lines_metric result)" -lt $((r0 + NLINES)) ] && [ "$i" -lt 50 ]; do
        sleep 0.1
        i=$((i + 1))
    done
    [ "$(lines_metric result)" -eq $((r0 + NLINES)) ] &&
        [ "$(lines_metric problem)" -eq "$p0" ] ||
        die "(n): the daemon did not answer all $NLINES lines with a result"
    echo "$2 $3"
}
settle
hwm0=$(hwm "$DPID")
# The first batch's answer is kept and read: every line a result, in
# order; the next two go to /dev/null (what a client does with them is
# not the daemon's cost), each checked by the daemon's counts and by its
# size, which must be the first's.
set -- $(nbatch "$TMP/n.answer")
n_best=$1 n_size=$2
[ "$(wc -l <"$TMP/n.answer")" -eq "$NLINES" ] ||
    die "(n): $(wc -l <"$TMP/n.answer") answer lines for $NLINES"
! grep -q '"status":' "$TMP/n.answer" ||
    die "(n): a line was a problem: $(grep -m1 '"status":' "$TMP/n.answer" | head -c 400)"
awk -F'[:,]' '$2 != NR { exit 1 }' "$TMP/n.answer" ||
    die "(n): the answers are not in input order"
r=0
while [ "$r" -lt 2 ]; do
    set -- $(nbatch /dev/null)
    [ "$2" = "$n_size" ] || die "(n): a batch answered $2 bytes, the first $n_size"
    n_best=$(awk -v a="$n_best" -v b="$1" 'BEGIN { print (b < a) ? b : a }')
    r=$((r + 1))
done
hwm1=$(hwm "$DPID")
rm -f "$TMP/n.answer"
# cli N: `compute --ndjson` on the first N inline lines: "seconds KiB"
cli() {
    head -n "$1" "$TMP/n-inline.ndjson" >"$TMP/cli.in"
    /usr/bin/time -f '%e %M' -o "$TMP/cli.time" \
        "$DAEMON" compute --ndjson --no-progress "$TMP/cli.in" >"$TMP/cli.out" ||
        die "(n): compute --ndjson exited $?"
    [ "$(wc -l <"$TMP/cli.out")" -eq "$1" ] || die "(n): compute --ndjson lost lines"
    cat "$TMP/cli.time"
}
[ -x /usr/bin/time ] || apt_install time
cli_small=$(cli $((NLINES / 10)))
cli_big=$(cli "$NLINES")
rm -f "$TMP/cli.in" "$TMP/cli.out"

# --- report ------------------------------------------------------------------
ms() { awk -v u="$1" 'BEGIN { printf "%.2f ms", u / 1000 }'; }
hz=$(getconf CLK_TCK)
cpu_per_request() { # NAME [EXT]: the server's (or wrk's, EXT=client) CPU
    awk -v t="$(cat "$TMP/$1.${2:-ticks}")" -v hz="$hz" -v n="$(get "$1" requests)" \
        'BEGIN { x = t / hz / n; if (x >= 1e-3) printf "%.2f ms", x * 1e3
                 else printf "%.0f us", x * 1e6 }'
}
# floor_ms NAME: the least p50 that CONNECTIONS requests always in flight
# allow on this machine, if every CPU did nothing but serve and load them:
# WC x (server + wrk CPU per request) / CPUs (Little's law).
floor_ms() {
    awk -v t="$(cat "$TMP/$1.ticks")" -v c="$(cat "$TMP/$1.client")" \
        -v hz="$hz" -v n="$(get "$1" requests)" -v wc="$WC" -v cpus="$(nproc)" \
        'BEGIN { printf "%.1f ms", wc * (t + c) / hz / n / cpus * 1e3 }'
}
cpu=$(sed -n 's/^model name[[:space:]]*:[[:space:]]*//p' /proc/cpuinfo | head -n 1)
mem=$(awk '/^MemTotal/ { printf "%.0f GiB", $2 / 1048576 }' /proc/meminfo)
os=$(sed -n 's/^PRETTY_NAME="\{0,1\}\([^"]*\)"\{0,1\}$/\1/p' /etc/os-release 2>/dev/null || true)
wrkv=$(wrk -v 2>&1 | head -n 1 | awk '{ print $2 }')
load=$(cut -d' ' -f1-3 /proc/loadavg)
broken=0

echo
echo "Machine: ${cpu:-unknown CPU}, $(nproc) CPUs online, $mem, ${os:-unknown OS}," \
    "Linux $(uname -r); wrk $wrkv -t$WT -c$WC -d$DUR --latency;" \
    "both servers --threads $THREADS, on 127.0.0.1; load average" \
    "before: $LOAD0, after: $load"
echo
echo "| scenario | requests/s | p50 | p90 | p99 | non-2xx | socket errors | server CPU/request | wrk CPU/request |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
runs=bare1
pr=1
while [ "$pr" -le "$PAIRS" ]; do
    runs="$runs a$pr bare$((pr + 1))"
    pr=$((pr + 1))
done
for s in $runs b b1 c; do
    case $s in
    bare*) label="bare libmicrohttpd, fixed 1.2 kB JSON, run ${s#bare}" ;;
    a[0-9]*) label="(a) quarter car, one point, cache hit, run ${s#a}" ;;
    b) label="(b) half car, both curves at 1000 points" ;;
    c) label="(c) 50-DOF matrices, cache miss" ;;
    b1) label="(b1) = (b) over 1 connection (-t1 -c1)" ;;
    esac
    non2xx=$(get $s status)
    sock=$(($(get $s connect) + $(get $s read) + $(get $s write) + $(get $s timeout)))
    [ "$non2xx" -eq 0 ] && [ "$sock" -eq 0 ] || broken=1
    printf '| %s | %.0f | %s | %s | %s | %s | %s | %s | %s |\n' "$label" \
        "$(get $s rps)" "$(ms "$(get $s p50_us)")" "$(ms "$(get $s p90_us)")" \
        "$(ms "$(get $s p99_us)")" "$non2xx" "$sock" "$(cpu_per_request $s)" \
        "$(cpu_per_request $s client)"
done
echo
# Each (a) run against the mean of the bare runs before and after it, so
# that a change of the machine's load during the pair biases neither way;
# the target holds only if it holds in every pair.
ratios= least=
spread=0
pr=1
while [ "$pr" -le "$PAIRS" ]; do
    b1=$(get "bare$pr" rps) b2=$(get "bare$((pr + 1))" rps)
    r=$(awk -v a="$(get "a$pr" rps)" -v b1="$b1" -v b2="$b2" \
        'BEGIN { printf "%.3f", 2 * a / (b1 + b2) }')
    d=$(awk -v b1="$b1" -v b2="$b2" \
        'BEGIN { d = b1 - b2; if (d < 0) d = -d; printf "%.0f", 200 * d / (b1 + b2) }')
    [ "$d" -gt "$spread" ] && spread=$d
    ratios="$ratios${ratios:+, }$r"
    least=$(awk -v r="$r" -v l="${least:-9}" 'BEGIN { print (r < l) ? r : l }')
    pr=$((pr + 1))
done
pa=$(awk -v r="$least" 'BEGIN { print (r >= 0.9) ? "PASS" : "FAIL" }')
pb=$(awk -v u="$(get b p50_us)" 'BEGIN { print (u <= 10000) ? "PASS" : "FAIL" }')
echo "- (a)/bare requests/s, pair by pair (each (a) run against the mean of" \
    "the bare runs on either side): $ratios; the least: $least (target >= 0.9" \
    "in every pair): $pa; neighbouring bare runs differ by up to $spread %$(
        [ "$spread" -gt 20 ] && echo ": the machine's load changed, run it again")"
echo "- (b) p50: $(ms "$(get b p50_us)") (target <= 10 ms): $pb;" \
    "over one connection: $(ms "$(get b1 p50_us)"); the least p50 that" \
    "$WC connections on $(nproc) CPUs allow, given the CPU per request of" \
    "the daemon and wrk together: $(floor_ms b)"
echo "- (c) cache, from the daemon's access log: $miss_c misses, $hits_c hits" \
    "for $(get c requests) requests"
echo
echo "| (s) 100 values of the tractor-semitrailer | one POST /studies | 100 POST /coefficients, one keep-alive connection | ratio |"
echo "|---|---:|---:|---:|"
printf '| cold (every vehicle decomposed) | %s | %s | %.1f |\n' "$(ms "$s_cold")" \
    "$(ms "$c_cold")" "$(awk -v a="$c_cold" -v b="$s_cold" 'BEGIN { print a / b }')"
printf '| hot (every vehicle cached; best of 5) | %s | %s | %.1f |\n' "$(ms "$s_hot")" \
    "$(ms "$c_hot")" "$(awk -v a="$c_hot" -v b="$s_hot" 'BEGIN { print a / b }')"
# (n): against the mean of (a)'s requests/s over its runs.
a_mean=$(pr=1 sum=0
    while [ "$pr" -le "$PAIRS" ]; do
        sum=$(awk -v s="$sum" -v r="$(get "a$pr" rps)" 'BEGIN { print s + r }')
        pr=$((pr + 1))
    done
    awk -v s="$sum" -v n="$PAIRS" 'BEGIN { print s / n }')
n_rate=$(awk -v n="$NLINES" -v t="$n_best" 'BEGIN { printf "%.0f", n / t }')
n_ratio=$(awk -v r="$n_rate" -v a="$a_mean" 'BEGIN { printf "%.1f", r / a }')
pn1=$(awk -v x="$n_ratio" 'BEGIN { print (x >= 5) ? "PASS" : "FAIL" }')
pn2=$(awk -v r="$n_rate" 'BEGIN { print (r >= 150000) ? "PASS" : "FAIL" }')
kib_mib() { awk -v k="$1" 'BEGIN { printf "%.1f MiB", k / 1024 }'; }
echo
echo "| (n) NDJSON batches of $NLINES quarter-car lines | figure | target |"
echo "|---|---:|---|"
echo "| one POST /coefficients (application/x-ndjson), cached by vehicle_id, one connection: lines/s (best of 3) | $n_rate | >= 150000: $pn2 |"
printf '| the same against (a)'"'"'s requests/s over 16 connections (mean of its runs, %.0f) | %s x | >= 5 x: %s |\n' \
    "$a_mean" "$n_ratio" "$pn1"
echo "| the daemon's peak RSS (VmHWM) before the batches; after them | $(kib_mib "$hwm0"); $(kib_mib "$hwm1") | bounded |"
echo "| \`compute --ndjson\`, vehicle inline, $((NLINES / 10)) lines: lines/s; peak RSS | $(awk -v n="$((NLINES / 10))" -v t="${cli_small% *}" 'BEGIN { printf "%.0f", n / t }'); $(kib_mib "${cli_small#* }") | |"
echo "| \`compute --ndjson\`, vehicle inline, $NLINES lines: lines/s; peak RSS | $(awk -v n="$NLINES" -v t="${cli_big% *}" 'BEGIN { printf "%.0f", n / t }'); $(kib_mib "${cli_big#* }") | bounded |"
if [ "$hits_c" -ne 0 ] || [ "$miss_c" -lt "$(get c requests)" ]; then
    echo "http-bench: (c) did not miss the cache on every request" >&2
    broken=1
fi
if [ "$broken" -ne 0 ]; then
    echo "http-bench: non-2xx responses, socket errors or cache hits in (c):" \
        "these figures are not a result" >&2
    exit 1
fi
exit 0

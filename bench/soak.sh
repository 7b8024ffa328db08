#!/bin/sh
# soak.sh BUILD_DIR: `make soak`, the daemon under sustained mixed load,
# then SIGTERM under load.  Bounded: about SOAK_SECONDS + 30 s.
#
# 1. Starts BUILD_DIR/potholed serve on a free port of 127.0.0.1 with a
#    small cache (SOAK_CACHE_ENTRIES entries, SOAK_CACHE_BYTES bytes), so
#    that the stream of new vehicles evicts all the time.
# 2. Warm-up: wrk with bench/soak.lua for SOAK_WARMUP seconds; then the
#    resident memory (VmRSS of /proc/PID/status) is the start figure.
# 3. Soak: wrk -t2 -cSOAK_CONNECTIONS -dSOAK_SECONDS with bench/soak.lua:
#    60 % new rigid bodies (misses and evictions), 15 % 8 hot quarter cars
#    (hits), 3 % 1000-point b/v and speed curves, 22 % invalid requests of
#    ten kinds, each with the one 4xx problem it must get.  Every second,
#    /metrics (cache bytes and entries against their bounds) and VmRSS are
#    sampled.  Then VmRSS is the end figure.
# 4. Drain: bench/soak-drain.py keeps SOAK_CONNECTIONS keep-alive
#    connections busy, sends SIGTERM after SOAK_DRAIN_LOAD seconds and
#    records every request's outcome.
#
# It fails (exit 1) unless all of these hold:
# - wrk: no socket error (connect, read, write, timeout); no 5xx; every
#   response is of the kind its content says (soak.lua: no "unexpected");
#   per kind, answers <= requests sent, and all kinds together at most one
#   request per connection short (those in flight when wrk stops); every
#   kind answered at least once;
# - the daemon's access log agrees: per status, it logged at least what
#   wrk counted, and at most SOAK_CONNECTIONS more in all;
# - cache: in every sample, potholed_cache_bytes <= potholed_cache_max_bytes
#   and potholed_cache_entries <= potholed_cache_max_entries; evictions,
#   hits and misses all grew during the soak;
# - memory is flat: VmRSS at the end <= 1.1 x VmRSS at the start +
#   SOAK_RSS_SLACK_KIB (8192 KiB);
# - drain: every request begun before the signal answered in full (200, the
#   whole Content-Length, a JSON document); nothing truncated; every client
#   thread ends on a refused connection; the answers the client received
#   equal the 200s the daemon logged for them (nothing answered was lost
#   on the way); the daemon logs "drained: no request in flight" and exits
#   with status 0.
#
# Knobs (environment): SOAK_SECONDS (60), SOAK_WARMUP (5),
# SOAK_CONNECTIONS (64), SOAK_THREADS (2, the daemon's --threads),
# SOAK_CACHE_ENTRIES (256), SOAK_CACHE_BYTES (32768), SOAK_DRAIN_LOAD (5),
# SOAK_RSS_SLACK_KIB (8192).  wrk, curl and python3 must be installed
# (scripts/install-deps.sh installs wrk).
set -eu

BUILD=${1:?usage: sh bench/soak.sh BUILD_DIR}
HERE=$(cd "$(dirname "$0")" && pwd)
SECS=${SOAK_SECONDS:-60}
WARM=${SOAK_WARMUP:-5}
CONN=${SOAK_CONNECTIONS:-64}
THREADS=${SOAK_THREADS:-2}
CENTRIES=${SOAK_CACHE_ENTRIES:-256}
CBYTES=${SOAK_CACHE_BYTES:-32768}
DLOAD=${SOAK_DRAIN_LOAD:-5}
SLACK=${SOAK_RSS_SLACK_KIB:-8192}
DAEMON=$BUILD/potholed

die() {
    echo "soak: $*" >&2
    exit 1
}
fails=0
fail() {
    echo "soak: FAIL: $*" >&2
    fails=$((fails + 1))
}

[ -x "$DAEMON" ] || die "$DAEMON is missing (make $DAEMON)"
for t in wrk curl python3; do
    command -v "$t" >/dev/null 2>&1 || die "$t is missing (sh scripts/install-deps.sh)"
done

TMP=$(mktemp -d "${TMPDIR:-/tmp}/soak.XXXXXX")
DPID=
SPID=
# shellcheck disable=SC2317 # runs from the EXIT trap
cleanup() {
    [ -z "$SPID" ] || kill "$SPID" 2>/dev/null || true
    if [ -n "$DPID" ] && kill -0 "$DPID" 2>/dev/null; then
        kill -KILL "$DPID" 2>/dev/null || true
    fi
    rm -rf "$TMP"
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP

# The per-IP limit leaves room beside wrk's connections for the sampler.
"$DAEMON" serve --port 0 --threads "$THREADS" --cache-entries "$CENTRIES" \
    --cache-bytes "$CBYTES" --drain-seconds 20 \
    --per-ip-connection-limit $((CONN + 16)) 2>"$TMP/daemon.log" &
DPID=$!
i=0
PORT=
while [ "$i" -lt 100 ] && [ -z "$PORT" ]; do
    PORT=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9][0-9]*\).*/\1/p' "$TMP/daemon.log")
    [ -n "$PORT" ] || sleep 0.1
    i=$((i + 1))
done
[ -n "$PORT" ] || die "the daemon did not start: $(cat "$TMP/daemon.log")"
U=http://127.0.0.1:$PORT
[ "$(curl -s -m 5 -o /dev/null -w '%{http_code}' "$U/readyz")" = 200 ] ||
    die "$U/readyz is not 200"

rss() { awk '/^VmRSS:/ { print $2 }' "/proc/$DPID/status"; }
metric() { # metric NAME FILE: a sample of a /metrics text
    sed -n "s/^$1 \([0-9.e+]*\)\$/\1/p" "$2"
}
scrape() { curl -s -m 5 "$U/metrics" >"$1" || : >"$1"; }
settle() { # until only the scrape itself is in flight, up to 10 s
    i=0
    while [ "$i" -lt 100 ]; do
        scrape "$TMP/settle.prom"
        [ "$(metric potholed_inflight_requests "$TMP/settle.prom")" = 1 ] && return 0
        sleep 0.1
        i=$((i + 1))
    done
    die "requests still in flight 10 s after wrk ended"
}
wrk_run() { # wrk_run NAME SECONDS SEED
    timeout $(($2 + 60)) wrk -t2 -c"$CONN" -d"$2"s --timeout 10s \
        -s "$HERE/soak.lua" "$U" -- "$3" >"$TMP/$1.wrk" 2>&1 ||
        die "wrk $1 failed: $(cat "$TMP/$1.wrk")"
    grep -q '^@@soak ' "$TMP/$1.wrk" ||
        die "wrk $1 printed no summary: $(cat "$TMP/$1.wrk")"
}

echo "soak: warming up (${WARM} s)" >&2
wrk_run warm "$WARM" 1
settle
RSS0=$(rss)
scrape "$TMP/m0.prom"
LOG0=$(wc -l <"$TMP/daemon.log")

# The sampler: every second, the cache gauges and VmRSS, one line
# "bytes max_bytes entries max_entries rss_kib", or "failed" when the
# scrape did not answer.
(
    while :; do
        scrape "$TMP/s.prom"
        line="$(metric potholed_cache_bytes "$TMP/s.prom")"
        line="$line $(metric potholed_cache_max_bytes "$TMP/s.prom")"
        line="$line $(metric potholed_cache_entries "$TMP/s.prom")"
        line="$line $(metric potholed_cache_max_entries "$TMP/s.prom")"
        line="$line $(rss)"
        case $line in
        *[0-9]" "[0-9]*" "[0-9]*" "[0-9]*" "[0-9]*) echo "$line" ;;
        *) echo failed ;;
        esac
        sleep 1
    done
) >"$TMP/samples" &
SPID=$!

echo "soak: $SECS s at $CONN connections" >&2
LOAD0=$(cut -d' ' -f1-3 /proc/loadavg)
wrk_run main "$SECS" 2
kill "$SPID" 2>/dev/null || true
wait "$SPID" 2>/dev/null || true
SPID=
settle
RSS1=$(rss)
scrape "$TMP/m1.prom"
LOG1=$(wc -l <"$TMP/daemon.log")
LOADAVG=$(cut -d' ' -f1-3 /proc/loadavg)

# --- the soak's figures and checks --------------------------------------------
W=$TMP/main.wrk
wget_() { sed -n "s/^@@wrk .*\"$1\":\([0-9.][0-9.]*\).*/\1/p" "$W"; }
SOAKJSON=$(sed -n 's/^@@soak //p' "$W")
requests=$(wget_ requests)
rps=$(wget_ rps)
sock=$(($(wget_ connect) + $(wget_ read) + $(wget_ write) + $(wget_ timeout)))
[ "$sock" -eq 0 ] || fail "$sock socket errors under wrk"
# Per-status counts of the daemon's access log over the soak (access lines
# have a "method"; the sampler's GET /metrics are left out).
sed -n "$((LOG0 + 1)),${LOG1}p" "$TMP/daemon.log" |
    grep '"method":' | grep -v '"path":"/metrics"' |
    sed -n 's/.*"status":\([0-9]*\).*/\1/p' | sort | uniq -c |
    awk '{ printf "%s\"%s\":%s", n++ ? "," : "{", $2, $1 } END { print n ? "}" : "{}" }' \
        >"$TMP/logstatus.json"
SAMPLES=$TMP/samples
python3 - "$SOAKJSON" "$(cat "$TMP/logstatus.json")" "$CONN" "$SAMPLES" >"$TMP/check" <<'EOF' || fails=$((fails + 1))
import json, sys
soak, logged, conn = json.loads(sys.argv[1]), json.loads(sys.argv[2]), int(sys.argv[3])
bad = []
sent, got, status = soak["sent"], soak["got"], soak["status"]
if got.get("unexpected", 0):
    bad.append("%d responses of no expected kind" % got["unexpected"])
short = 0
for k, n in sorted(sent.items()):
    g = got.get(k, 0)
    if g > n:
        bad.append("kind %s: %d answers for %d requests" % (k, g, n))
    if g == 0:
        bad.append("kind %s: never answered" % k)
    short += n - g
if short > conn:
    bad.append("%d requests unanswered, more than one per connection" % short)
for s, n in sorted(status.items()):
    if s.startswith("5"):
        bad.append("%d responses %s" % (n, s))
extra = 0
for s in sorted(set(status) | set(logged)):
    w, l = status.get(s, 0), logged.get(s, 0)
    if l < w:
        bad.append("status %s: wrk counted %d, the daemon logged %d" % (s, w, l))
    extra += l - w
if extra > conn:
    bad.append("the daemon logged %d answers more than wrk received" % extra)
over = n = failed = 0
for line in open(sys.argv[4]):
    f = line.split()
    if len(f) != 5:
        failed += 1
        continue
    n += 1
    b, mb, e, me = (float(x) for x in f[:4])
    if b > mb or e > me:
        over += 1
if failed:
    bad.append("%d /metrics scrapes failed during the soak" % failed)
if n == 0:
    bad.append("no cache sample")
if over:
    bad.append("%d samples over a cache bound" % over)
print("%d requests sent and not answered when wrk stopped, %d answers the "
      "daemon logged that wrk did not count; %d samples, %d over a bound"
      % (short, extra, n, over))
for b in bad:
    print("FAIL: " + b, file=sys.stderr)
sys.exit(1 if bad else 0)
EOF
delta() { # delta NAME: the growth of a counter over the soak
    awk -v a="$(metric "$1" "$TMP/m0.prom")" -v b="$(metric "$1" "$TMP/m1.prom")" \
        'BEGIN { printf "%.0f", b - a }'
}
hits=$(delta potholed_cache_hits_total)
misses=$(delta potholed_cache_misses_total)
evictions=$(delta potholed_cache_evictions_total)
[ "$hits" -gt 0 ] || fail "no cache hit during the soak"
[ "$misses" -gt 0 ] || fail "no cache miss during the soak"
[ "$evictions" -gt 0 ] || fail "no eviction during the soak"
rss_limit=$(awk -v s="$RSS0" -v k="$SLACK" 'BEGIN { printf "%.0f", s * 1.1 + k }')
[ "$RSS1" -le "$rss_limit" ] ||
    fail "VmRSS grew from $RSS0 to $RSS1 KiB (limit $rss_limit KiB)"
rss_max=$(awk 'NF == 5 && $5 > m { m = $5 } END { print m + 0 }' "$SAMPLES")
bytes_max=$(awk 'NF == 5 && $1 > m { m = $1 } END { print m + 0 }' "$SAMPLES")
entries_max=$(awk 'NF == 5 && $3 > m { m = $3 } END { print m + 0 }' "$SAMPLES")

# --- drain: SIGTERM under load ------------------------------------------------
echo "soak: SIGTERM after ${DLOAD} s of load at $CONN connections" >&2
LOG2=$(wc -l <"$TMP/daemon.log")
drc=0
python3 "$HERE/soak-drain.py" --port "$PORT" --pid "$DPID" \
    --connections "$CONN" --load-seconds "$DLOAD" >"$TMP/drain.out" || drc=$?
dstatus=0
wait "$DPID" || dstatus=$?
DPID=
DRAIN=$(sed -n 's/^@@drain //p' "$TMP/drain.out")
[ -n "$DRAIN" ] || die "soak-drain.py printed no summary: $(cat "$TMP/drain.out")"
[ "$drc" -eq 0 ] || fail "the drain client saw lost, truncated or bad answers"
[ "$dstatus" -eq 0 ] || fail "the daemon exited with status $dstatus"
grep -q 'drained: no request in flight' "$TMP/daemon.log" ||
    fail "the daemon did not drain every request: $(grep -i drain "$TMP/daemon.log")"
logged200=$(sed -n "$((LOG2 + 1)),\$p" "$TMP/daemon.log" |
    grep -c '"method":"POST","path":"/coefficients","status":200' || true)
dcheck=$(python3 - "$DRAIN" "$logged200" "$CONN" <<'EOF'
import json, sys
d, logged, conn = json.loads(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
c = d["counts"]
ok = c.get("before ok", 0) + c.get("after ok", 0)
bad = []
if ok != logged:
    bad.append("the client received %d answers, the daemon logged %d" % (ok, logged))
if c.get("after refused", 0) != conn:
    bad.append("%d of %d client threads ended on a refused connection"
               % (c.get("after refused", 0), conn))
print(" ".join(bad))
EOF
)
[ -z "$dcheck" ] || fail "$dcheck"

# --- report ---------------------------------------------------------------------
cpu=$(sed -n 's/^model name[[:space:]]*:[[:space:]]*//p' /proc/cpuinfo | head -n 1)
mem=$(awk '/^MemTotal/ { printf "%.0f GiB", $2 / 1048576 }' /proc/meminfo)
echo
echo "Machine: ${cpu:-unknown CPU}, $(nproc) CPUs online, $mem; load average" \
    "before: $LOAD0, after: $LOADAVG"
echo "Daemon: --threads $THREADS --cache-entries $CENTRIES --cache-bytes $CBYTES;" \
    "wrk -t2 -c$CONN -d${SECS}s -s bench/soak.lua (after ${WARM} s of warm-up)"
echo
python3 - "$SOAKJSON" <<'EOF'
import json, sys
s = json.loads(sys.argv[1])
print("| kind | sent | answered |")
print("|---|---:|---:|")
for k in sorted(s["sent"], key=lambda k: -s["sent"][k]):
    print("| %s | %d | %d |" % (k, s["sent"][k], s["got"].get(k, 0)))
print()
print("statuses: " + ", ".join("%s: %d" % kv for kv in sorted(s["status"].items())))
EOF
echo "requests: $requests ($rps/s); socket errors: $sock;" \
    "cache over the soak: $hits hits, $misses misses, $evictions evictions;" \
    "$(cat "$TMP/check")"
echo "cache in the samples: at most $bytes_max of $CBYTES bytes," \
    "$entries_max of $CENTRIES entries"
echo "VmRSS: $RSS0 KiB after warm-up, $RSS1 KiB at the end (limit $rss_limit KiB)," \
    "at most $rss_max KiB in the samples"
echo "drain: $(echo "$DRAIN" | python3 -c 'import json,sys; d=json.load(sys.stdin); print(", ".join("%s: %d" % kv for kv in d["counts"].items()), "; in flight at the signal:", d["inflight_at_signal"])');" \
    "the daemon logged $logged200 answers 200; exit status $dstatus;" \
    "$(grep -o 'drained: no request in flight\|drain time is up[^"]*' "$TMP/daemon.log" | head -n 1)"
if [ "$fails" -ne 0 ]; then
    echo "soak: $fails checks failed" >&2
    exit 1
fi
echo "soak: every check passed"

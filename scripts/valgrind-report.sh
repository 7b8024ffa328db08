#!/bin/sh
# valgrind-report.sh DIR: the verdict of `make test-valgrind` on the logs
# valgrind wrote into DIR, one per process (--log-file=DIR/%p.log): the
# Criterion runner, its test workers, and every daemon and `potholed
# compute` they started.
#
# A process that exited has an "ERROR SUMMARY: N errors" line, where N
# counts memory errors and the definite and indirect leaks (the kinds of
# --errors-for-leak-kinds), suppressions (tests/valgrind.supp) left out.
# A process that was killed (a daemon that outlived hx_cleanup's SIGTERM)
# or that exec'd a program valgrind does not follow (a test's fork for
# promtool) has none: its memory errors, if any, are still in its log as
# they happened, so every log is also searched for an error record (a
# known memcheck message after "==PID== ").  Exits 1 when any process had
# an error, printing its log.
set -eu
DIR=${1:?usage: sh scripts/valgrind-report.sh DIR}
procs=0 clean=0 killed=0 bad=0
for f in "$DIR"/*.log; do
    [ -e "$f" ] || continue
    procs=$((procs + 1))
    n=$(sed -n 's/.*ERROR SUMMARY: \([0-9,]*\) errors.*/\1/p' "$f" | tr -d ,)
    if grep -Eq '== (Invalid (read|write|free)|Conditional jump|Use of uninitialised|Syscall param|Mismatched free|Source and destination overlap|Argument .* of function .* has a fishy)' "$f"; then
        n=${n:-1}
        [ "$n" -gt 0 ] || n=1
    fi
    if [ -z "$n" ]; then
        killed=$((killed + 1))
    elif [ "$n" -eq 0 ]; then
        clean=$((clean + 1))
    else
        bad=$((bad + 1))
        echo "valgrind: $n errors in $(basename "$f"):" >&2
        sed -n '1,200p' "$f" >&2
    fi
done
echo "valgrind: $procs processes: $clean exited with 0 errors and 0" \
    "definite or indirect leaks, $killed ended without a leak check" \
    "(killed, or exec'd a program not traced such as promtool)," \
    "$bad had errors"
[ "$procs" -gt 0 ] || { echo "valgrind: no log in $DIR" >&2; exit 1; }
[ "$bad" -eq 0 ]

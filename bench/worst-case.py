#!/usr/bin/env python3
"""The costliest requests the default limits admit, timed.

    python3 bench/worst-case.py build/potholed [--max-work W] [--runs N]

Writes each request document to a temporary directory and runs
`potholed compute` on it N times (3 by default), printing the least CPU
time (user + sys) of the runs, the wall time of that run, the cost
estimate of the request, and what came out.  The CPU time is what one
request costs one core; on a loaded machine the wall time is longer.
docs/operations.md, "The compute-cost bound" has the figures and the bound they support.

The requests push every limit the estimate does not price in: the
largest vehicle (--max-dofs 200, --max-contacts 64), phases past 1e8 rad
so that glibc reduces every sine's argument the slow way (a stiff, light
vehicle at the slowest speed, 1e-3 m/s), the largest response
(--max-curve-values), the longest profile, and a 1 MiB body.
"""
import json
import os
import resource
import subprocess
import sys
import tempfile
import time


def chain(n, m, mass, k):
    """n equal masses joined by springs k; contact s under DOF s*(n//m)."""
    M = [[0] * n for _ in range(n)]
    K = [[0] * n for _ in range(n)]
    for i in range(n):
        M[i][i] = mass
    for i in range(n - 1):
        K[i][i] += k
        K[i + 1][i + 1] += k
        K[i][i + 1] -= k
        K[i + 1][i] -= k
    S = [[1 if j == s * (n // m) else 0 for j in range(n)] for s in range(m)]
    Ki = [[2 * k if i == j else 0 for j in range(m)] for i in range(m)]
    return {"model": "matrices", "mass": M, "free_stiffness": K,
            "sensor": S, "contact_stiffness": Ki,
            "contact_positions": [0.5 * s for s in range(m)]}


def zigzag(p):
    """A profile of p samples 1 m apart, 0 and 1 m in turn, 0 at the ends."""
    e = [0] + [i % 2 for i in range(1, p - 1)] + [0]
    return {"shape": "profile", "x": list(range(p)), "elevation": e}


COSINE = {"shape": "cosine", "depth": 0.01, "width": 1.2}
STIFF = (1.0, 1e20)    # mass, stiffness: frequencies near 1e9 Hz
SOFT = (1000.0, 1e6)


def cost(n, m, items, bv=0, speed=0):
    """coefficients_cost of src/engine/coefficients.c."""
    per_mode = m + 1 + sum(2 * p for p in items)
    evals = 1 + 2 * bv + 2 * speed
    return n * per_mode * evals


def requests(max_work):
    """(name, document, estimate) of each request."""
    out = []
    # The longest profile the work limit admits on the largest vehicle.
    p = min(100000, int((max_work / 200 - 65) // 2))
    out.append(("200 DOF, 64 contacts, profile of %d samples, phases "
                "past 1e8 rad" % p,
                {"vehicle": chain(200, 64, *STIFF), "irregularity": zigzag(p),
                 "speed": 1e-3}, cost(200, 64, [p])))
    # A sequence of cosines with a speed curve: the passage sums.
    k = 1000
    pts = max(2, int((max_work / (200 * (65 + 2 * k)) - 1) // 2))
    seq = [dict(COSINE, offset=900.0 * j) for j in range(k)]
    veh = chain(200, 64, *STIFF)
    veh["contact_positions"] = [15000.0 * s for s in range(64)]
    out.append(("200 DOF, %d cosines, speed curve of %d points, phases past "
                "1e8 rad" % (k, pts),
                {"vehicle": veh, "irregularity": seq, "speed": 1e-3,
                 "curves": {"speed": {"min": 1e-3, "max": 1e4,
                                      "points": pts}}},
                cost(200, 64, [1] * k, speed=pts)))
    # The largest response: --max-curve-values on the largest vehicle.
    out.append(("200 DOF, b/v curve of 153 points (2e6 curve values)",
                {"vehicle": chain(200, 64, *STIFF), "irregularity": COSINE,
                 "speed": 1e-3,
                 "curves": {"b_over_v": {"min": 0.01, "max": 1,
                                         "points": 153}}},
                cost(200, 64, [1], bv=153)))
    # Both grids at --max-points on the quarter car.
    out.append(("quarter car, both curves at 100000 points",
                {"vehicle": {"model": "quarter_car", "sprung_mass": 36000,
                             "unsprung_mass": 4000,
                             "suspension_stiffness": 8e6,
                             "tire_stiffness": 2.4e7},
                 "irregularity": COSINE, "speed": 20,
                 "curves": {"b_over_v": {"min": 0.01, "max": 1,
                                         "points": 100000},
                            "speed": {"min": 1, "max": 40,
                                      "points": 100000}}},
                cost(2, 1, [1], bv=100000, speed=100000)))
    # A 1 MiB body refused by the estimate: the parse and the refusal.
    out.append(("1 MiB body, 200 DOF, profile of 100000 samples",
                {"vehicle": chain(200, 64, *STIFF),
                 "irregularity": zigzag(100000), "speed": 1e-3},
                cost(200, 64, [100000])))
    return out


def run(binary, path, flags):
    """CPU seconds (user + sys), wall seconds, exit status, stdout bytes."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    with open(os.devnull, "wb") as sink:
        proc = subprocess.run([binary, "compute"] + flags + [path],
                              stdout=subprocess.PIPE, stderr=sink)
    wall = time.monotonic() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall, proc.returncode, len(proc.stdout)


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    binary, flags, runs, max_work = argv[1], [], 3, 5e6
    args = argv[2:]
    while args:
        if args[0] == "--max-work":
            max_work = float(args[1])
            flags += ["--max-work", args[1]]
            args = args[2:]
        elif args[0] == "--runs":
            runs = int(args[1])
            args = args[2:]
        else:
            sys.exit("unknown argument " + args[0])
    with tempfile.TemporaryDirectory() as tmp:
        print("%-70s %9s %8s %8s %s" % ("request", "estimate", "cpu s",
                                          "wall s", "result"))
        for i, (name, doc, est) in enumerate(requests(max_work)):
            path = os.path.join(tmp, "%d.json" % i)
            with open(path, "w") as f:
                json.dump(doc, f, separators=(",", ":"))
            size = os.path.getsize(path)
            best = min((run(binary, path, flags) for _ in range(runs)),
                       key=lambda r: r[0])
            cpu, wall, status, out = best
            result = ("%.1f MB out" % (out / 1e6) if status == 0
                      else "refused (exit %d)" % status)
            print("%-70s %9.3g %8.2f %8.2f %s; %d kB in" %
                  (name, est, cpu, wall, result, size // 1000))


if __name__ == "__main__":
    main(sys.argv)

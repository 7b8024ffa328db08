#!/usr/bin/env python3
"""Runs potholed from its container image, without a container engine.

scripts/image.sh (`make image-test`) calls this inside a network namespace
of its own (`ip netns exec`, which also gives this process a private mount
namespace), with ROOT the image's file system mounted read-only by
`podman image mount`.  It starts the image's Entrypoint + Cmd chrooted into
ROOT, as the image's USER, with the image's Env only, and checks:

  - the image's config: a numeric non-root USER, POTHOLED_BIND=0.0.0.0,
    port 8080 exposed, a HEALTHCHECK, SIGTERM as the stop signal;
  - the root file system is read-only (a write as root fails) and the
    daemon starts on it and listens on 0.0.0.0:8080;
  - the daemon runs as that user, with no capabilities;
  - GET /livez and /readyz answer 200;
  - the image's HEALTHCHECK command succeeds while the daemon runs, and
    fails before it starts and once it has stopped (so it is not vacuous);
  - `sleep`, which deploy/'s preStop hook runs, is in the image;
  - POST /coefficients of REQUEST answers 200 with the same document as
    `build/potholed compute REQUEST` on the host (REFERENCE), every number
    to a relative 1e-12, plus "cache": "miss"; the same request by its
    vehicle_id is then a hit with the same numbers;
  - SIGTERM: the daemon logs the drain, stops, and exits with status 0.

Each check prints "ok" or "FAIL" with what it saw; the last line is
"image-test: N passed, M failed".  The exit status is 1 when any failed.
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request

PORT = 8080
RTOL = 1e-12  # the same compiler, flags and reference LAPACK on both sides
passed = 0
failed = 0


def check(ok, what, detail=""):
    global passed, failed
    if ok:
        passed += 1
        print("ok   - %s" % what)
    else:
        failed += 1
        print("FAIL - %s%s" % (what, ": " + detail if detail else ""))
    sys.stdout.flush()
    return ok


def finish():
    print("image-test: %d passed, %d failed" % (passed, failed))
    sys.exit(1 if failed else 0)


def fatal(what, detail=""):
    check(False, what, detail)
    finish()


def entering(root, uid, gid, workdir):
    """preexec_fn: chroot into root, then drop to uid:gid, no extra groups."""

    def enter():
        os.chroot(root)
        os.chdir(workdir or "/")
        os.setgroups([])
        os.setgid(gid)
        os.setuid(uid)

    return enter


def resolve(root, argv0, env):
    """argv0 as the runtime would find it in the image: on the image's PATH."""
    if "/" in argv0:
        return argv0
    for d in env.get("PATH", "/usr/bin:/bin").split(":"):
        if os.access(os.path.join(root + d, argv0), os.X_OK):
            return os.path.join(d, argv0)
    fatal("command '%s' is on the image's PATH" % argv0)


def http(method, path, body=None, timeout=10):
    """(status, headers, body bytes) of one request to the daemon."""
    req = urllib.request.Request(
        "http://127.0.0.1:%d%s" % (PORT, path), data=body, method=method
    )
    if body is not None:
        req.add_header("Content-Type", "application/json")
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, r.headers, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.headers, e.read()


def max_rel_diff(a, b, where="$"):
    """Largest relative difference of the numbers of a and b; raises
    ValueError naming the first place where their structure differs."""
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None:
        if a != b:
            raise ValueError("%s: %r != %r" % (where, a, b))
        return 0.0
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if a == b:
            return 0.0
        return abs(a - b) / max(abs(a), abs(b))
    if isinstance(a, dict) and isinstance(b, dict):
        if sorted(a) != sorted(b):
            raise ValueError("%s: members %s != %s" % (where, sorted(a), sorted(b)))
        return max([max_rel_diff(a[k], b[k], where + "." + k) for k in a] + [0.0])
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            raise ValueError("%s: %d items != %d" % (where, len(a), len(b)))
        return max(
            [max_rel_diff(x, y, "%s[%d]" % (where, i)) for i, (x, y) in enumerate(zip(a, b))]
            + [0.0]
        )
    if a != b:
        raise ValueError("%s: %r != %r" % (where, a, b))
    return 0.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True)
    ap.add_argument("--inspect", required=True)
    ap.add_argument("--request", required=True)
    ap.add_argument("--reference", required=True)
    args = ap.parse_args()
    root = args.root

    # --- the image's config ---------------------------------------------
    with open(args.inspect) as f:
        img = json.load(f)[0]
    cfg = img.get("Config") or {}
    user = cfg.get("User", "")
    env = dict(e.split("=", 1) for e in cfg.get("Env") or [])
    entry = (cfg.get("Entrypoint") or []) + (cfg.get("Cmd") or [])
    hc = (img.get("HealthCheck") or img.get("Healthcheck") or {}).get("Test") or []
    uid_s, _, gid_s = user.partition(":")
    if not check(
        uid_s.isdigit() and gid_s.isdigit() and int(uid_s) != 0,
        "USER is a numeric non-root uid:gid",
        "USER is %r" % user,
    ):
        finish()
    uid, gid = int(uid_s), int(gid_s)
    check(env.get("POTHOLED_BIND") == "0.0.0.0", "Env POTHOLED_BIND=0.0.0.0",
          "Env is %r" % env)
    check(env.get("POTHOLED_PORT", "8080") == str(PORT), "Env port %d" % PORT,
          "POTHOLED_PORT=%r" % env.get("POTHOLED_PORT"))
    check("%d/tcp" % PORT in (cfg.get("ExposedPorts") or {}),
          "port %d/tcp exposed" % PORT, repr(cfg.get("ExposedPorts")))
    check(cfg.get("StopSignal") in ("SIGTERM", "15", "TERM"),
          "StopSignal SIGTERM", repr(cfg.get("StopSignal")))
    if not check(len(hc) >= 2 and hc[0] in ("CMD", "CMD-SHELL"),
                 "HEALTHCHECK present", repr(hc)):
        finish()
    hc_argv = hc[1:] if hc[0] == "CMD" else ["/bin/sh", "-c", hc[1]]
    if not entry:
        fatal("Entrypoint/Cmd present")

    # --- a read-only root, with what a runtime provides ------------------
    try:
        with open(os.path.join(root, ".potholed-rw-probe"), "w"):
            pass
        os.unlink(os.path.join(root, ".potholed-rw-probe"))
        check(False, "the image's root file system is read-only",
              "root could write to it")
    except OSError as e:
        check(e.errno == 30, "the image's root file system is read-only",
              "a write failed with %s, not EROFS" % e)
    # /proc and /dev, as a container runtime mounts them; this process has
    # a mount namespace of its own (ip netns exec), so they vanish with it.
    for m in (["-t", "proc", "proc", root + "/proc"],
              ["--rbind", "/dev", root + "/dev"]):
        r = subprocess.run(["mount"] + m, capture_output=True, text=True)
        if r.returncode != 0:
            fatal("mount %s" % " ".join(m), r.stderr.strip())

    enter = entering(root, uid, gid, cfg.get("WorkingDir"))
    argv = [resolve(root, entry[0], env)] + entry[1:]
    hc_argv = [resolve(root, hc_argv[0], env)] + hc_argv[1:]

    def healthcheck():
        try:
            return subprocess.run(hc_argv, env=env, preexec_fn=enter,
                                  capture_output=True, timeout=10).returncode
        except subprocess.TimeoutExpired:
            return "timeout"

    rc = healthcheck()
    check(rc != 0, "HEALTHCHECK fails while no daemon runs", "it exited %s" % rc)
    # deploy/base's preStop hook runs `sleep 5` in the container.
    r = subprocess.run([resolve(root, "sleep", env), "0"], env=env,
                       preexec_fn=enter, capture_output=True, timeout=10)
    check(r.returncode == 0, "`sleep` (deploy/'s preStop hook) runs in the image",
          "exit %d %r" % (r.returncode, r.stderr))

    # --- start ------------------------------------------------------------
    log_path = "/tmp/potholed-image-test-%d.log" % os.getpid()
    log = open(log_path, "w+b")
    daemon = subprocess.Popen(argv, env=env, preexec_fn=enter,
                              stdout=log, stderr=subprocess.STDOUT)

    def log_text():
        with open(log_path, "rb") as f:
            return f.read().decode("utf-8", "replace")

    try:
        deadline = time.monotonic() + 15
        while "listening on" not in log_text():
            if daemon.poll() is not None or time.monotonic() > deadline:
                fatal("the daemon starts on the read-only root",
                      "exit %s, log:\n%s" % (daemon.poll(), log_text()))
            time.sleep(0.1)
        check("listening on 0.0.0.0:%d" % PORT in log_text(),
              "the daemon listens on 0.0.0.0:%d" % PORT, log_text())

        with open("/proc/%d/status" % daemon.pid) as f:
            status = dict(l.split(":", 1) for l in f.read().splitlines() if ":" in l)
        uids = status["Uid"].split()
        gids = status["Gid"].split()
        check(uids == [str(uid)] * 4 and gids == [str(gid)] * 4
              and status["Groups"].strip() == "",
              "the daemon runs as %d:%d, no supplementary groups" % (uid, gid),
              "Uid %s Gid %s Groups %r" % (uids, gids, status["Groups"]))
        check(int(status["CapEff"], 16) == 0, "the daemon has no capabilities",
              "CapEff %s" % status["CapEff"].strip())

        st, _, body = http("GET", "/livez")
        check(st == 200 and json.loads(body) == {"status": "ok"},
              "GET /livez 200 {\"status\":\"ok\"}", "%s %r" % (st, body[:200]))
        st, _, body = http("GET", "/readyz")
        check(st == 200 and json.loads(body) == {"status": "ready"},
              "GET /readyz 200 {\"status\":\"ready\"}", "%s %r" % (st, body[:200]))
        rc = healthcheck()
        check(rc == 0, "HEALTHCHECK succeeds while the daemon runs", "it exited %s" % rc)

        # --- a real computation, against the host's answer --------------
        with open(args.request, "rb") as f:
            request = f.read()
        with open(args.reference) as f:
            reference = json.load(f)
        st, hdr, body = http("POST", "/coefficients", request)
        ok = check(st == 200 and hdr.get("Content-Type", "").startswith("application/json"),
                   "POST /coefficients %s: 200 application/json" % args.request,
                   "%s %s %r" % (st, hdr.get("Content-Type"), body[:300]))
        if ok:
            answer = json.loads(body)
            cache = answer.pop("cache", None)
            check(cache == "miss", "the first answer is a cache miss", repr(cache))
            try:
                d = max_rel_diff(answer, reference)
                check(d <= RTOL,
                      "the answer equals `build/potholed compute` on the host "
                      "(largest relative difference %.3g, tolerance %g)" % (d, RTOL),
                      "largest relative difference %.3g" % d)
            except ValueError as e:
                check(False, "the answer has the structure of the host's", str(e))
            by_id = json.loads(request)
            del by_id["vehicle"]
            by_id["vehicle_id"] = reference["vehicle_id"]
            st, _, body = http("POST", "/coefficients", json.dumps(by_id).encode())
            again = json.loads(body) if st == 200 else {}
            cache = again.pop("cache", None)
            try:
                same = st == 200 and max_rel_diff(again, reference) <= RTOL
            except ValueError:
                same = False
            check(same and cache == "hit",
                  "the same request by vehicle_id is a cache hit, same numbers",
                  "%s cache %r" % (st, cache))

        # --- SIGTERM ----------------------------------------------------
        drain = int(env.get("POTHOLED_DRAIN_SECONDS", "10"))
        daemon.send_signal(signal.SIGTERM)
        try:
            rc = daemon.wait(timeout=drain + 5)
        except subprocess.TimeoutExpired:
            rc = "still running %d s after SIGTERM" % (drain + 5)
        text = log_text()
        check(rc == 0, "SIGTERM: the daemon exits with status 0", "exit %s" % rc)
        check("draining" in text and "drained: no request in flight" in text
              and '"stopped"' in text,
              "SIGTERM: it logged the drain and the stop", text[-600:])
        rc = healthcheck()
        check(rc != 0, "HEALTHCHECK fails once the daemon has stopped", "it exited %s" % rc)
    finally:
        if daemon.poll() is None:
            daemon.kill()
            daemon.wait()
        log.close()
        os.unlink(log_path)
    finish()


if __name__ == "__main__":
    main()

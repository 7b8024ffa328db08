#!/usr/bin/env python3
"""soak-drain.py: SIGTERM under load, the last phase of `make soak`.

    python3 bench/soak-drain.py --port PORT --pid PID [--connections 64]
        [--load-seconds 5] [--seed 1]

Opens CONNECTIONS keep-alive connections to 127.0.0.1:PORT, one thread
each, and sends POST /coefficients on them without pause: random rigid
bodies (cache misses), 8 fixed quarter cars (hits) and, one request in
ten, a quarter car with 1000-point b/v and speed curves, so that
requests of several milliseconds are in flight when the signal comes.
After LOAD_SECONDS it sends SIGTERM to PID and goes on: every thread
keeps sending until its next connection is refused.

Every request gets one outcome:

  ok          a complete 200: the status line, the headers, exactly
              Content-Length bytes of body, and a JSON document with the
              vehicle_id and modes
  refused     connect() refused: allowed only after the signal (the
              listening socket is quiesced)
  unanswered  the request was written, then the connection closed (EOF
              or reset) before a single byte of an answer: a request the
              daemon never began
  truncated   part of an answer, then the connection closed
  bad         a complete answer that is not a 200 with a valid document
  timeout     no answer within 30 s
  error       anything else (a connect or write failure before the signal)

It prints one line "@@drain {json}" with the counts of each outcome
before and after the signal, the requests in flight at the signal (sent
and not yet answered), and how many requests sent after the signal were
answered without Connection: close (informational: the daemon sets it from
the moment its signal thread has marked it draining).  The exit status is 1 when any request was truncated,
bad, timed out or failed before the signal, 0 otherwise; what to make of
"unanswered" is bench/soak.sh's to decide (it compares the ok count with
the daemon's own access log).
"""
import argparse
import errno
import json
import os
import random
import signal
import socket
import threading
import time

ROAD = '"irregularity":{"shape":"cosine","depth":0.01,"width":1.2},'
QC = ('{"model":"quarter_car","sprung_mass":%d,"unsprung_mass":4000,'
      '"suspension_stiffness":8e6,"tire_stiffness":2.4e7}')
CURVES = (',"curves":{"b_over_v":{"min":0.005,"max":1,"points":1000},'
          '"speed":{"min":2,"max":40,"points":1000}}')
ANSWER_TIMEOUT_S = 30.0


def random_vehicle(rng):
    n = rng.randint(2, 4)
    axles = []
    for i in range(n):
        axles.append(
            '{"position":%.6f,"unsprung_mass":%.3f,'
            '"suspension_stiffness":%.1f,"tire_stiffness":%.1f}' %
            (3 - 9 * i / (n - 1) + 0.1 * rng.random(),
             1000 + 2000 * rng.random(), 2e6 + 4e6 * rng.random(),
             8e6 + 8e6 * rng.random()))
    return ('{"model":"rigid_body","mass":%.3f,"pitch_inertia":%.3f,'
            '"axles":[%s]}' % (20000 + 20000 * rng.random(),
                               1e5 + 1e5 * rng.random(), ",".join(axles)))


def request_body(rng):
    r = rng.random()
    if r < 0.6:
        return '{"vehicle":%s,%s"speed":%.3f}' % (random_vehicle(rng), ROAD,
                                                 5 + 30 * rng.random())
    v = QC % (30000 + 1000 * rng.randint(1, 8))
    return '{"vehicle":%s,%s"speed":20%s}' % (v, ROAD,
                                              CURVES if r >= 0.9 else "")


def http_request(body):
    b = body.encode()
    return (b"POST /coefficients HTTP/1.1\r\nHost: 127.0.0.1\r\n"
            b"Content-Type: application/json\r\nContent-Length: " +
            str(len(b)).encode() + b"\r\n\r\n" + b)


class Closed(Exception):
    """The peer closed (or reset) the connection; got = bytes received."""

    def __init__(self, got):
        super().__init__(got)
        self.got = got


def read_answer(sock):
    """(status, headers, body) of one answer; raises Closed or timeout."""
    buf = b""
    while b"\r\n\r\n" not in buf:
        try:
            chunk = sock.recv(65536)
        except (ConnectionResetError, BrokenPipeError):
            raise Closed(len(buf))
        if not chunk:
            raise Closed(len(buf))
        buf += chunk
    head, rest = buf.split(b"\r\n\r\n", 1)
    lines = head.decode("latin-1").split("\r\n")
    status = int(lines[0].split(" ")[1])
    headers = {}
    for line in lines[1:]:
        k, _, v = line.partition(":")
        headers[k.strip().lower()] = v.strip()
    need = int(headers.get("content-length", "-1"))
    if need < 0:
        raise Closed(len(buf))  # potholed always sends Content-Length
    body = rest
    while len(body) < need:
        try:
            chunk = sock.recv(min(1 << 20, need - len(body)))
        except (ConnectionResetError, BrokenPipeError):
            raise Closed(len(head) + 4 + len(body))
        if not chunk:
            raise Closed(len(head) + 4 + len(body))
        body += chunk
    return status, headers, body[:need]


class Drain:
    def __init__(self, args):
        self.args = args
        self.lock = threading.Lock()
        self.signalled_at = None  # monotonic time of the SIGTERM
        self.counts = {}  # "before|after outcome" -> n
        self.inflight = 0  # requests sent and not answered
        self.inflight_at_signal = None
        self.after_without_close = 0  # answers after it lacking the header
        self.failures = []  # the first few, for the report

    def count(self, phase, outcome, why=None):
        with self.lock:
            key = "%s %s" % (phase, outcome)
            self.counts[key] = self.counts.get(key, 0) + 1
            if why and len(self.failures) < 10:
                self.failures.append("%s: %s" % (key, why))

    def phase(self, t):
        s = self.signalled_at
        return "after" if s is not None and t >= s else "before"

    def worker(self, index, stop_at):
        rng = random.Random(self.args.seed * 1000 + index)
        sock = None
        while time.monotonic() < stop_at:
            if sock is None:
                t = time.monotonic()
                try:
                    sock = socket.create_connection(
                        ("127.0.0.1", self.args.port), timeout=10)
                    sock.settimeout(ANSWER_TIMEOUT_S)
                except OSError as e:
                    if (e.errno == errno.ECONNREFUSED and
                            self.phase(t) == "after"):
                        self.count("after", "refused")
                        return
                    self.count(self.phase(t), "error", "connect: %s" % e)
                    return
            req = http_request(request_body(rng))
            with self.lock:
                self.inflight += 1
            # A request belongs to the phase in which its first byte was
            # written: one begun before the signal must be answered.
            t = time.monotonic()
            try:
                try:
                    sock.sendall(req)
                except OSError:
                    # A write refused by a closed connection: nothing of an
                    # answer can come; treated like a close before any byte.
                    raise Closed(0)
                status, headers, body = read_answer(sock)
            except Closed as c:
                self.count(self.phase(t), "unanswered" if c.got == 0 else
                           "truncated", None if c.got == 0 else
                           "%d bytes then closed" % c.got)
                sock.close()
                sock = None
                if self.phase(t) == "before" and c.got == 0:
                    with self.lock:
                        self.failures.append("closed before the signal")
                continue
            except socket.timeout:
                self.count(self.phase(t), "timeout", "no answer in time")
                return
            finally:
                with self.lock:
                    self.inflight -= 1
            ph = self.phase(t)
            ok = False
            if status == 200:
                try:
                    doc = json.loads(body)
                    ok = len(doc["vehicle_id"]) == 64 and len(doc["modes"]) > 0
                except (ValueError, KeyError, TypeError):
                    ok = False
            self.count(ph, "ok" if ok else "bad",
                       None if ok else "status %d: %.200r" % (status, body))
            close = headers.get("connection", "").lower() == "close"
            if ph == "after" and not close:
                with self.lock:
                    self.after_without_close += 1
            if close:
                sock.close()
                sock = None
        if sock is not None:
            sock.close()

    def run(self):
        a = self.args
        stop_at = time.monotonic() + a.load_seconds + a.drain_limit
        threads = [
            threading.Thread(target=self.worker, args=(i, stop_at),
                             daemon=True) for i in range(a.connections)
        ]
        for t in threads:
            t.start()
        time.sleep(a.load_seconds)
        with self.lock:
            self.signalled_at = time.monotonic()
            self.inflight_at_signal = self.inflight
        os.kill(a.pid, signal.SIGTERM)
        for t in threads:
            t.join(max(0.0, stop_at - time.monotonic()) + ANSWER_TIMEOUT_S)
        alive = sum(t.is_alive() for t in threads)
        bad = sum(n for k, n in self.counts.items()
                  if k.split()[1] in ("truncated", "bad", "timeout", "error"))
        bad += self.counts.get("before unanswered", 0) + alive
        print("@@drain " + json.dumps({
            "connections": a.connections,
            "counts": dict(sorted(self.counts.items())),
            "inflight_at_signal": self.inflight_at_signal,
            "after_without_close": self.after_without_close,
            "threads_still_running": alive,
            "failures": self.failures,
        }, sort_keys=True), flush=True)
        return 1 if bad else 0


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--pid", type=int, required=True)
    p.add_argument("--connections", type=int, default=64)
    p.add_argument("--load-seconds", type=float, default=5.0)
    p.add_argument("--drain-limit", type=float, default=30.0,
                   help="seconds after the signal the threads may go on")
    p.add_argument("--seed", type=int, default=1)
    raise SystemExit(Drain(p.parse_args()).run())


if __name__ == "__main__":
    main()

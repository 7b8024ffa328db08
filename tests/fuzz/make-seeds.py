#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets (tests/fuzz/corpus/).

The seeds are committed; this script is how they were made, so that a new
test's documents can be added by running it again:

    python3 tests/fuzz/make-seeds.py

Sources:
- examples/*.json, the documents a newcomer runs;
- every string literal of the Criterion suites (tests/unit, tests/integration)
  that is a JSON document or a raw HTTP request, after the file's own macros
  are expanded by cpp (test_codec.c writes ' for " and converts with dq(), so
  its documents are converted the same way);
- hand-written framings: Content-Length, chunked (in pieces, with
  extensions and trailers), pipelined, CL+TE, two CLs, folded and padded
  header names, HTTP/1.0, Expect, bodies past the fuzz daemon's 4 kB limit,
  CORS preflights.

fuzz_document seeds start with the door byte ('0' POST /coefficients, '1'
POST /vehicles, '2' the compute command, '3' any "METHOD PATH\\nTYPE\\n"
request; see fuzz_document.c).  fuzz_http seeds are raw byte streams.
Files named found-* are inputs the fuzzers found (each a regression test
in tests/unit/test_fuzz_regressions.c); this script keeps them.
"""
import glob
import hashlib
import json
import os
import re
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
OUT = os.path.join(ROOT, "tests", "fuzz", "corpus")
MAX_LEN = 8192  # the -max_len of make fuzz

HTTP_START = re.compile(rb"^(GET|POST|HEAD|OPTIONS|PUT|DELETE|PATCH|TRACE) ")
ESCAPES = {"n": "\n", "r": "\r", "t": "\t", "0": "\0", "\\": "\\",
           '"': '"', "'": "'", "a": "\a", "b": "\b", "f": "\f", "v": "\v"}


def preprocess(path):
    """The file with its own macros expanded (its #includes dropped)."""
    with open(path) as f:
        src = "".join(line for line in f if not line.lstrip().startswith("#include"))
    out = subprocess.run(["cpp", "-P", "-w", "-DPOTHOLED_BIN=\"x\"",
                          "-DPOTHOLED_SRCDIR=\"x\"", "-DPOTHOLED_CONTRACT_LOG=\"x\""],
                         input=src, capture_output=True, text=True)
    return out.stdout


def literals(code):
    """Every string literal of C code, adjacent ones concatenated."""
    i, n = 0, len(code)
    cur, last_end, found = None, 0, []
    while i < n:
        c = code[i]
        if code.startswith("//", i):
            i = code.find("\n", i)
            i = n if i < 0 else i
            continue
        if code.startswith("/*", i):
            i = code.find("*/", i + 2)
            i = n if i < 0 else i + 2
            continue
        if c == "'":  # a character literal
            j = i + 1
            while j < n and code[j] != "'":
                j += 2 if code[j] == "\\" else 1
            i = j + 1
            continue
        if c == '"':
            j, s = i + 1, []
            while j < n and code[j] != '"':
                if code[j] == "\\":
                    e = code[j + 1]
                    if e == "x":
                        m = re.match(r"[0-9a-fA-F]+", code[j + 2:])
                        s.append(chr(int(m.group(0), 16)))
                        j += 2 + len(m.group(0))
                        continue
                    if e in "01234567" and re.match(r"[0-7]{1,3}", code[j + 1:]):
                        m = re.match(r"[0-7]{1,3}", code[j + 1:])
                        s.append(chr(int(m.group(0), 8)))
                        j += 1 + len(m.group(0))
                        continue
                    s.append(ESCAPES.get(e, e))
                    j += 2
                    continue
                s.append(code[j])
                j += 1
            text = "".join(s)
            if cur is not None and code[last_end:i].strip() == "":
                cur += text
            else:
                if cur is not None:
                    found.append(cur)
                cur = text
            i = last_end = j + 1
            continue
        i += 1
    if cur is not None:
        found.append(cur)
    return found


def from_tests():
    docs, raws = [], []
    for path in sorted(glob.glob(os.path.join(ROOT, "tests", "unit", "*.c")) +
                       glob.glob(os.path.join(ROOT, "tests", "integration", "*.c"))):
        code = preprocess(path)
        single_quoted = "dq(" in code
        for lit in literals(code):
            b = lit.encode("latin-1", "replace")
            if HTTP_START.match(b):
                if b"\r\n" in b and b"%" not in b:  # not a message format
                    raws.append(b)
                continue
            if single_quoted:
                lit = lit.replace("'", '"')
            t = lit.lstrip()
            if t[:1] in ("{", "[") and len(t) > 1:
                docs.append(lit.encode("latin-1", "replace"))
    return docs, raws


def is_json(b):
    try:
        return json.loads(b)
    except Exception:
        return None


def post(path, body, extra=b"", ctype=b"application/json"):
    return (b"POST " + path + b" HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: " +
            ctype + b"\r\n" + extra + b"Content-Length: " +
            str(len(body)).encode() + b"\r\n\r\n" + body)


def chunked(body, piece=7, ext=b"", trailer=b""):
    out = b""
    for k in range(0, len(body), piece):
        part = body[k:k + piece]
        out += b"%x" % len(part) + ext + b"\r\n" + part + b"\r\n"
    return out + b"0\r\n" + trailer + b"\r\n"


def post_chunked(path, body, **kw):
    return (b"POST " + path + b" HTTP/1.1\r\nHost: 127.0.0.1\r\n"
            b"Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n" +
            chunked(body, **kw))


def get(path, method=b"GET", extra=b"", version=b"HTTP/1.1"):
    return method + b" " + path + b" " + version + b"\r\nHost: 127.0.0.1\r\n" + extra + b"\r\n"


def framings(examples):
    qc = examples["quarter-car.json"]
    veh = json.dumps({"vehicle": json.loads(qc)["vehicle"]}).encode()
    vid = b"9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf029f32987"
    out = []
    for body in examples.values():
        out.append(post(b"/coefficients", body))
        out.append(post_chunked(b"/coefficients", body, piece=64))
    out += [
        post(b"/vehicles", veh),
        post_chunked(b"/vehicles", veh),
        post_chunked(b"/vehicles", veh, piece=3, ext=b";name=value"),
        post_chunked(b"/vehicles", veh, trailer=b"X-Trailer: 1\r\n"),
        post(b"/coefficients", b'{"vehicle_id": "' + vid + b'", "irregularity": '
             b'{"shape": "cosine", "depth": 0.01, "width": 1.2}, "speed": 20}'),
        # Pipelined: a vehicle, then a request naming it, then GETs.
        post(b"/vehicles", veh) + get(b"/vehicles/" + vid) + get(b"/livez") +
        get(b"/metrics", b"HEAD"),
        post(b"/coefficients", qc) + post(b"/coefficients", qc) + get(b"/readyz"),
        get(b"/livez") * 4,
        get(b"/livez", extra=b"Connection: close\r\n") + get(b"/readyz"),
        # Smuggling framings.
        post(b"/coefficients", b"{}", b"Transfer-Encoding: chunked\r\n") + get(b"/readyz"),
        post(b"/coefficients", b"{}", b"Content-Length: 2\r\n") + get(b"/readyz"),
        post(b"/coefficients", b"{}", b"Transfer-Encoding: gzip, chunked\r\n"),
        post(b"/coefficients", b"{}", b"Transfer-Encoding : chunked\r\n"),
        post(b"/coefficients", b"{}", b"X-Folded: a\r\n Transfer-Encoding: chunked\r\n"),
        post(b"/coefficients", b"{}", b"X-Folded: a\r\n\tb\r\n"),
        post(b"/coefficients", b"{}", b"Content-Length : 2\r\n"),
        b"POST /coefficients HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        b"Transfer-Encoding: chunked\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n",
        b"POST /coefficients HTTP/1.0\r\nContent-Type: application/json\r\n"
        b"Transfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n",
        b"POST /coefficients HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        b"Content-Length: 99999999999999999999\r\n\r\n{}",
        b"POST /coefficients HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        b"Content-Length: -1\r\n\r\n{}",
        b"POST /coefficients HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        b"Content-Length: 10\r\n\r\n{}",
        b"POST /coefficients HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        b"Transfer-Encoding: chunked\r\n\r\nffffffffffffffffff\r\n{}\r\n0\r\n\r\n",
        b"POST /coefficients HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        b"Transfer-Encoding: chunked\r\n\r\n2\r\n{}",
        # Bodies past the fuzz daemon's 4 kB limit, declared and chunked.
        post(b"/coefficients", b" " * 4100 + b"{}"),
        post_chunked(b"/coefficients", b" " * 4100 + b"{}", piece=1000),
        post(b"/coefficients", b"{}", b"Expect: 100-continue\r\n"),
        post(b"/coefficients", b"{}", ctype=b"text/plain"),
        post(b"/coefficients", b"{}", ctype=b"application/json; charset=utf-8"),
        post(b"/coefficients", qc, b"Origin: https://dash.example.org\r\n"),
        get(b"/coefficients", b"OPTIONS", b"Origin: https://dash.example.org\r\n"
            b"Access-Control-Request-Method: POST\r\n"),
        get(b"/vehicles/" + vid, b"OPTIONS", b"Origin: https://evil.example\r\n"),
        get(b"/livez?x=1&y"),
        get(b"/livez", version=b"HTTP/1.0"),
        get(b"/nope"),
        get(b"/vehicles/"),
        get(b"/vehicles/zz"),
        get(b"/vehicles", b"DELETE"),
        get(b"/openapi.yaml"),
        get(b"/livez", b"BREW"),
        b"GET /livez\r\n\r\n",
        b"GET /livez HTTP/2.0\r\n\r\n",
        b"GET /livez HTTP/1.1\r\n\r\n",
        b"GET  /livez HTTP/1.1\r\nHost: x\r\n\r\n",
        b"GET /livez HTTP/1.1\nHost: x\n\n",
        b"GET /livez HTTP/1.1\r\nHost: x\r\nNoColon\r\n\r\n",
        b"GET /livez HTTP/1.1\r\nHost: x\r\n: empty\r\n\r\n",
        b"GET /%00 HTTP/1.1\r\nHost: x\r\n\r\n",
        b"GET /%FF HTTP/1.1\r\nHost: x\r\n\r\n",
        b"GET /livez HTTP/1.1\r\nHost: x\r\n",
        b"POST /vehicles HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        b"Content-Length: 40\r\n\r\n{\"vehicle\":",
    ]
    return out


def door3():
    vid = "9b1a103ab388ce75d749d308c74202f2d40769e4f8088313b883bdf029f32987"
    out = []
    for m in ("GET", "HEAD", "OPTIONS", "DELETE", "POST"):
        for p in ("/coefficients", "/vehicles", "/vehicles/" + vid, "/vehicles/x",
                  "/vehicles/", "/vehicles/a/b", "/livez", "/readyz", "/metrics",
                  "/openapi.yaml", "/nope", ""):
            out.append(("3%s %s\n\n" % (m, p)).encode())
    out += [b"3POST /coefficients\ntext/plain\n{}",
            b"3POST /vehicles\nAPPLICATION/JSON;charset=utf-8\n{}",
            b"3POST /coefficients\napplication/jsonx\n{}",
            b"3POST /coefficients\n\n{}"]
    return out


def write(target, blobs):
    d = os.path.join(OUT, target)
    os.makedirs(d, exist_ok=True)
    for old in glob.glob(os.path.join(d, "*")):
        if not os.path.basename(old).startswith("found-"):
            os.remove(old)  # found-*: inputs the fuzzers found, kept
    seen = set()
    for b in blobs:
        if len(b) > MAX_LEN or b in seen:
            continue
        seen.add(b)
        name = hashlib.sha1(b).hexdigest()[:16]
        with open(os.path.join(d, name), "wb") as f:
            f.write(b)
    return len(seen)


def main():
    examples = {}
    for p in sorted(glob.glob(os.path.join(ROOT, "examples", "*.json"))):
        with open(p, "rb") as f:
            examples[os.path.basename(p)] = f.read()
    docs, raws = from_tests()
    docs = list(examples.values()) + docs

    document = []
    for d in docs:
        j = is_json(d)
        if isinstance(j, dict) and "irregularity" not in j and "model" in j:
            d = json.dumps({"vehicle": j}).encode()  # a bare vehicle
            j = json.loads(d)
        if isinstance(j, dict) and set(j) == {"vehicle"}:
            document.append(b"1" + d)
        else:
            document.append(b"0" + d)
            document.append(b"2" + d)
    for e in examples.values():
        document.append(b"1" + json.dumps({"vehicle": json.loads(e)["vehicle"]}).encode())
    document += door3()

    http = raws + framings(examples)
    for d in docs:
        j = is_json(d)
        if isinstance(j, dict) and set(j) == {"vehicle"}:
            http.append(post(b"/vehicles", d))
        else:
            http.append(post(b"/coefficients", d))

    nd = write("fuzz_document", document)
    nh = write("fuzz_http", http)
    print("make-seeds: %d fuzz_document seeds, %d fuzz_http seeds "
          "(%d documents and %d raw requests from the tests)"
          % (nd, nh, len(docs) - len(examples), len(raws)), file=sys.stderr)


if __name__ == "__main__":
    main()

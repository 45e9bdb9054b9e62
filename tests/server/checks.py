"""What the Python server suites (hostile_test.py, redis_test.py) share: the check lines (one
`ok   - ` or `FAIL - ` line a check, counted in PASSES and FAILURES for the suite's summary and
exit code), the wait for a started server's port, and multipart bodies."""

import json
import random
import time

FAILURES = []
PASSES = [0]


def ok(name):
    PASSES[0] += 1
    print("ok   - " + name, flush=True)


def fail(name):
    FAILURES.append(name)
    print("FAIL - " + name, flush=True)


def check(name, cond, detail=""):
    if cond:
        ok(name)
    else:
        fail(name + (": " + detail if detail else ""))
    return bool(cond)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def wait_listening(proc, log, seconds):
    """The port of an unfold-server started with --port 0 (its `listening` log line), or None
    when it exits or `seconds` pass first."""
    deadline = time.time() + seconds
    while time.time() < deadline:
        try:
            for line in open(log):
                if '"msg":"listening"' in line:
                    return json.loads(line)["port"]
        except (OSError, ValueError):
            pass
        if proc.poll() is not None:
            return None
        time.sleep(0.05)
    return None


def multipart(fields):
    """fields: list of (name, filename or None, bytes). Returns (content type, body)."""
    boundary = "----unfold%016x" % random.getrandbits(64)
    out = b""
    for name, filename, data in fields:
        out += b"--" + boundary.encode() + b"\r\n"
        disp = 'form-data; name="%s"' % name
        if filename:
            disp += '; filename="%s"' % filename
        out += ("Content-Disposition: %s\r\n\r\n" % disp).encode() + data + b"\r\n"
    out += b"--" + boundary.encode() + b"--\r\n"
    return "multipart/form-data; boundary=" + boundary, out

"""The check lines of the Python server suites (hostile_test.py, redis_test.py): one `ok   - ` or
`FAIL - ` line a check, counted in PASSES and FAILURES for the suite's summary and exit code."""

import json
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

"""The check lines of the Python server suites (hostile_test.py, redis_test.py): one `ok   - ` or
`FAIL - ` line a check, counted in PASSES and FAILURES for the suite's summary and exit code."""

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

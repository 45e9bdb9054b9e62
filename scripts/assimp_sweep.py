#!/usr/bin/env python3
"""Runs every file of Debian's assimp-testmodels (/usr/share/assimp/models) whose extension Unfold
routes to assimp through the `unfold` CLI, validates each written .glb with the Khronos
glTF-Validator, and prints a Markdown table of counts per format (converted / refused, with the
refusal reasons grouped). Used for docs/formats.md:

  scripts/assimp_sweep.py --unfold build/bin/unfold --validator tools/node/node_modules/gltf-validator \
      [--models /usr/share/assimp/models] [--max-bytes N] [--json OUT.json] > table.md

A file counts as converted when the CLI exits 0, the validator reports no error, and the stats
report zero flipped and overlapping faces with every primitive parameterized; as refused when the
CLI exits 3 (a bad mesh) with a message. Anything else (a signal, another exit code, a converted
file that fails those checks) is listed as a failure and makes the script exit 1.
"""
import argparse
import collections
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def routed_extensions():
    src = open(os.path.join(ROOT, "solver/scene/src/assimp_formats.cc")).read()
    body = src[src.index("extensions[] = {"):src.index("};", src.index("extensions[] = {"))]
    return {"." + e for e in re.findall(r'"([0-9a-z]+)"', body)}


def reason_of(stderr, path):
    line = stderr.strip().splitlines()[-1] if stderr.strip() else "no message"
    line = re.sub(r"^unfold: (invalid_mesh: )?", "", line)
    if line.startswith(path + ": "):
        line = line[len(path) + 2:]
    line = re.sub(r"^the \S+ decoder could not read the file: ", "", line)
    line = re.sub(r"^the \S+ file: ", "", line)
    # Group by the message's start (numbers removed).
    line = re.sub(r"\b\d+\b", "N", line)
    return line[:80]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--unfold", required=True)
    ap.add_argument("--validator", required=True)
    ap.add_argument("--models", default="/usr/share/assimp/models")
    ap.add_argument("--max-bytes", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=300)
    ap.add_argument("--json")
    args = ap.parse_args()
    args.validator = os.path.abspath(args.validator)
    exts = routed_extensions()
    files = []
    for d, _, names in os.walk(args.models):
        for n in names:
            p = os.path.join(d, n)
            if os.path.splitext(n)[1].lower() in exts:
                if args.max_bytes and os.path.getsize(p) > args.max_bytes:
                    continue
                files.append(p)
    files.sort()
    rows = collections.OrderedDict()
    results = []
    failures = []
    validate_js = os.path.join(ROOT, "tests/gltf/validate.js")
    with tempfile.TemporaryDirectory() as tmp:
        for i, f in enumerate(files):
            ext = os.path.splitext(f)[1].lower()[1:]
            rel = os.path.relpath(f, args.models)
            out = os.path.join(tmp, "out%d.glb" % i)
            try:
                r = subprocess.run([args.unfold, f, "-o", out, "--quiet"], capture_output=True,
                                   text=True, timeout=args.timeout)
                code = r.returncode
            except subprocess.TimeoutExpired:
                code, r = None, None
            row = rows.setdefault(ext, {"files": 0, "converted": 0, "refused": collections.Counter()})
            row["files"] += 1
            entry = {"file": rel, "exit": code}
            if code == 0:
                stats = json.loads(r.stdout)
                v = subprocess.run(["node", validate_js, args.validator, out], capture_output=True, text=True)
                report = json.loads(v.stdout) if v.returncode == 0 else {"errors": -1}
                a = stats["asset"]
                ok = (report["errors"] == 0 and stats.get("flipped_faces", 0) == 0 and
                      stats.get("overlapping_faces", 0) == 0 and
                      a["parameterized_primitives"] == a["primitives"])
                entry.update(validator_errors=report["errors"], flipped=stats.get("flipped_faces"),
                             overlapping=stats.get("overlapping_faces"),
                             primitives=a["primitives"], parameterized=a["parameterized_primitives"],
                             dropped=stats.get("converted", {}).get("dropped", {}))
                if ok:
                    row["converted"] += 1
                else:
                    failures.append(entry)
            elif code == 3:
                reason = reason_of(r.stderr, f)
                entry["reason"] = r.stderr.strip()[-300:]
                row["refused"][reason] += 1
            else:
                entry["stderr"] = (r.stderr.strip()[-300:] if r else "timed out")
                failures.append(entry)
            results.append(entry)
            print("%4d/%d %s exit %s" % (i + 1, len(files), rel, code), file=sys.stderr)
    total = sum(r["files"] for r in rows.values())
    conv = sum(r["converted"] for r in rows.values())
    print("| format | files | converted | refused | refusal reasons (count) |")
    print("|---|---:|---:|---:|---|")
    for ext, r in sorted(rows.items()):
        refused = sum(r["refused"].values())
        reasons = "; ".join("%s (%d)" % (k.replace("|", "/"), n) for k, n in r["refused"].most_common())
        print("| %s | %d | %d | %d | %s |" % (ext, r["files"], r["converted"], refused, reasons))
    print("| **all** | %d | %d | %d | %d other (failures) |" % (total, conv, total - conv - len(failures), len(failures)))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"results": results, "failures": failures}, fh, indent=1)
    for f in failures:
        print("FAILURE:", json.dumps(f), file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

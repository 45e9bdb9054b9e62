#!/usr/bin/env python3
"""Static checks of the Dockerfile (no Docker engine runs here).

  dockerfile_lint.py SOURCE_DIR [BINARY...]

1. `dockerfile-utils lint` (npm, scripts/install-node-tools.sh into tools/dockerfile-utils) finds nothing;
   missing, it fails under CI=true and is skipped otherwise.
2. The issue's shape: a multi-stage build on debian:bookworm-slim whose build stage runs
   scripts/install-deps.sh and the CMake configure and build commands of scripts/test.sh (same
   source and build folders, same build type); a runtime stage with a numeric non-root USER,
   EXPOSE 8080, an exec-form HEALTHCHECK on /healthz and an exec-form ENTRYPOINT binding
   0.0.0.0:8080; COPY --from=build of the binaries named.
3. Every shared library the given binaries load here (ldd) comes from a Debian package that the
   runtime stage installs, or that one of those depends on, or that debian:bookworm-slim has.
"""
import json
import os
import re
import shlex
import shutil
import subprocess
import sys

SRC = sys.argv[1]
BINARIES = sys.argv[2:]
failures = []


def check(name, ok, detail=""):
    print(("ok   - " if ok else "FAIL - ") + name + ("" if ok else ": " + detail))
    if not ok:
        failures.append(name)


def instructions(text):
    """(instruction, argument) pairs, continuation lines joined, comments dropped."""
    out, buf = [], ""
    for line in text.splitlines():
        stripped = line.strip()
        if not buf and (not stripped or stripped.startswith("#")):
            continue
        if stripped.startswith("#"):
            continue
        buf += (" " if buf else "") + stripped.rstrip("\\").strip()
        if stripped.endswith("\\"):
            continue
        word, _, rest = buf.partition(" ")
        out.append((word.upper(), rest.strip()))
        buf = ""
    return out


dockerfile = open(os.path.join(SRC, "Dockerfile")).read()
steps = instructions(dockerfile)

# 1. dockerfile-utils
tool = os.environ.get("DOCKERFILE_UTILS") or os.path.join(SRC, "tools/dockerfile-utils/node_modules/.bin/dockerfile-utils")
if os.access(tool, os.X_OK):
    r = subprocess.run([tool, "lint", os.path.join(SRC, "Dockerfile")], capture_output=True, text=True)
    check("dockerfile-utils lint", r.returncode == 0 and not r.stdout.strip(), r.stdout + r.stderr)
elif os.environ.get("CI") == "true":
    check("dockerfile-utils installed", False, tool + " missing (scripts/install-node-tools.sh)")
else:
    print("# dockerfile-utils not installed (scripts/install-node-tools.sh): lint skipped")

# 2. shape
stages = []  # [name, [(instr, arg)]]
for instr, arg in steps:
    if instr == "FROM":
        m = re.match(r"(\S+)(?:\s+AS\s+(\S+))?$", arg, re.I)
        stages.append([m.group(2) if m else "", m.group(1) if m else arg, []])
    elif stages:
        stages[-1][2].append((instr, arg))
check("two stages, build then runtime", [s[0] for s in stages] == ["build", "runtime"], str([s[0] for s in stages]))
check("both on debian:bookworm-slim", all(s[1] == "debian:bookworm-slim" for s in stages), str([s[1] for s in stages]))
build_runs = [a for i, a in stages[0][2] if i == "RUN"] if stages else []
runtime = stages[-1][2] if stages else []


def cmake_commands(text):
    cmds = []
    # A command runs to the end of its line, backslash-newline continuations included.
    for m in re.finditer(r"cmake\s(?:[^&|;\n\\]|\\\n|\\.)*", text):
        words = shlex.split(m.group(0).replace("\\\n", " "))
        cmds.append(words)
    return cmds


test_sh = open(os.path.join(SRC, "scripts/test.sh")).read()
ci_cmake = [c for c in cmake_commands(test_sh)]
docker_cmake = [c for run in build_runs for c in cmake_commands(run)]
check("build stage runs scripts/install-deps.sh", any("scripts/install-deps.sh" in r for r in build_runs))
check("scripts/test.sh runs scripts/install-deps.sh too", "scripts/install-deps.sh" in test_sh)


def configure_flags(cmds):
    for c in cmds:
        if "-S" in c and "-B" in c:
            return c
    return []


ci_conf, dk_conf = configure_flags(ci_cmake), configure_flags(docker_cmake)
check("configure: same source folder as CI", dk_conf[dk_conf.index("-S") + 1:][:1] == ["."] and ci_conf[ci_conf.index("-S") + 1:][:1] == ["."], f"{dk_conf} vs {ci_conf}")
check("configure: same build type as CI", "-DCMAKE_BUILD_TYPE=Release" in dk_conf and "-DCMAKE_BUILD_TYPE=Release" in ci_conf, f"{dk_conf} vs {ci_conf}")
dk_build = [c for c in docker_cmake if "--build" in c]
check("build: cmake --build of the configured folder", bool(dk_build) and dk_conf and dk_build[0][dk_build[0].index("--build") + 1] == dk_conf[dk_conf.index("-B") + 1], str(dk_build))
users = [a for i, a in runtime if i == "USER"]
check("runtime USER is numeric and not root", len(users) == 1 and re.fullmatch(r"[1-9]\d*(:[1-9]\d*)?", users[0]) is not None, str(users))
check("EXPOSE 8080", any(i == "EXPOSE" and "8080" in a.split() for i, a in runtime))
health = [a for i, a in runtime if i == "HEALTHCHECK"]
hc_cmd = health[0].split("CMD", 1)[1].strip() if health and "CMD" in health[0] else ""
try:
    hc = json.loads(hc_cmd)
except ValueError:
    hc = None
check("HEALTHCHECK exec form on /healthz", isinstance(hc, list) and any("/healthz" in w for w in hc), hc_cmd)
entry = [a for i, a in runtime if i == "ENTRYPOINT"]
try:
    ep = json.loads(entry[-1]) if entry else None
except ValueError:
    ep = None
check("ENTRYPOINT exec form, unfold-server on 0.0.0.0:8080", isinstance(ep, list) and ep[0].endswith("unfold-server") and "0.0.0.0" in ep and "8080" in ep, str(entry))
copies = " ".join(a for i, a in runtime if i == "COPY" and "--from=build" in a)
for b in BINARIES:
    check(f"runtime copies {os.path.basename(b)}", f"build/bin/{os.path.basename(b)}" in copies, copies)

def via_alternatives(path):
    """Whether resolving `path` goes through /etc/alternatives."""
    seen = 0
    while os.path.islink(path) and seen < 16:
        target = os.readlink(path)
        path = os.path.join(os.path.dirname(path), target)
        if path.startswith("/etc/alternatives/"):
            return True
        seen += 1
    return False


# 3. runtime libraries
apt_runs = " ".join(a for i, a in runtime if i == "RUN")
m = re.search(r"apt-get install\s+(.*?)(?:&&|$)", apt_runs)
packages = [w for w in shlex.split(m.group(1))] if m else []
packages = [p for p in packages if not p.startswith("-")]
check("runtime stage installs packages", bool(packages))
if BINARIES and shutil.which("dpkg") and shutil.which("apt-get"):
    # What apt would install on an empty system for the runtime stage's list (a simulation
    # against an empty package status), dependencies and chosen providers included.
    empty = os.path.join(os.environ.get("TMPDIR", "/tmp"), f"unfold-empty-status-{os.getpid()}")
    open(empty, "w").close()
    r = subprocess.run(["apt-get", "-s", "-o", f"Dir::State::status={empty}", "install",
                        "--no-install-recommends"] + packages, capture_output=True, text=True)
    os.remove(empty)
    closure = set(packages) | {line.split()[1] for line in r.stdout.splitlines() if line.startswith("Inst ")}
    check("runtime packages resolve (apt-get -s)", r.returncode == 0, r.stderr.strip()[-300:])
    base = {"libc6", "libgcc-s1", "libstdc++6", "zlib1g", "libzstd1", "liblzma5", "libbz2-1.0"}
    for b in BINARIES:
        out = subprocess.run(["ldd", b], capture_output=True, text=True).stdout
        libs = re.findall(r"=>\s+(/\S+)", out)
        missing = []
        candidates = {}
        for lib in libs:
            real = os.path.realpath(lib)
            candidates[lib] = [lib, real, lib.replace("/usr/lib/", "/lib/"),
                               real.replace("/usr/lib/", "/lib/"), lib.replace("/lib/", "/usr/lib/", 1)]
        # One dpkg query for every candidate path: "package[, package]: path" per owned path.
        q = subprocess.run(["dpkg", "-S"] + sorted({c for cs in candidates.values() for c in cs}),
                           capture_output=True, text=True)
        owner_of = {}
        for line in q.stdout.splitlines():
            pkg, _, path = line.partition(": ")
            owner_of[path.strip()] = pkg.split(":")[0]
        for lib in libs:
            owner = next((owner_of[c] for c in candidates[lib] if c in owner_of), "")
            if not owner or owner.split(",")[0] in closure | base:
                continue
            if via_alternatives(lib):
                # Chosen by update-alternatives (the BLAS): any installed provider will do.
                q = subprocess.run(["dpkg", "-S", "*/" + os.path.basename(lib)], capture_output=True, text=True)
                providers = {l.split(":")[0] for l in q.stdout.splitlines()}
                if providers & closure:
                    continue
            missing.append(f"{lib} ({owner})")
        check(f"{os.path.basename(b)}: every library it loads is installed in the runtime stage",
              not missing, ", ".join(missing))
else:
    print("# dpkg / apt-get or binaries not given: runtime library check skipped")

if failures:
    print(f"# {len(failures)} failure(s)")
    sys.exit(1)
print("# all passed")

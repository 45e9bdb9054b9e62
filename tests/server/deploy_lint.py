#!/usr/bin/env python3
"""Static checks of deploy/ (no Docker engine or cluster runs here).

  deploy_lint.py SOURCE_DIR

Every deploy/**/*.yaml parses (yaml.safe_load_all). Then:

1. The server's names: the UNFOLD_* variables unfold-server reads are derived from the flag table
   of server/src/config.cc (each flag "max-upload-mb" is UNFOLD_MAX_UPLOAD_MB, as env_name() there
   does, plus any "UNFOLD_..." literal in that file), so a renamed or dropped flag fails every file
   that still sets it. The Redis key names: `<prefix>:jobs` with the consumer group `workers`, the
   prefix being UNFOLD_REDIS_PREFIX or its default (`redis_prefix = "..."` in config.h/config.cc,
   else `unfold`). The flags of the Dockerfile's ENTRYPOINT (--bind 0.0.0.0 --port 8080) win over
   the environment, so UNFOLD_BIND / UNFOLD_PORT in a manifest would be silently ignored: refused.
2. deploy/compose.yaml: only Compose Specification keys (top level and per service, x-* allowed);
   services redis, api, worker; redis:7 with --appendonly yes, --maxmemory-policy noeviction,
   appendfsync everysec or always, a volume on /data, a redis-cli ping healthcheck; api and worker
   built from the repository's Dockerfile (or its image), UNFOLD_ROLE api / worker, UNFOLD_REDIS_URL
   redis://[:password@]redis:<redis port>[/db] and the same prefix on both, depends_on redis
   service_healthy, a healthcheck on /healthz or /readyz; api publishes the container port, worker
   publishes none and has deploy.replicas >= 2 and a stop_grace_period longer than its
   --shutdown-grace-s; UNFOLD_TOKEN never a literal.
3. deploy/kubernetes/*.yaml: every document has apiVersion, kind, metadata.name; every workload's
   selector matches its template's labels; one Deployment with UNFOLD_ROLE=api and one with
   worker; their containers declare the ENTRYPOINT's port, readinessProbe GET /readyz and
   livenessProbe GET /healthz on it, a memory limit, UNFOLD_REPLICA_NAME from metadata.name,
   UNFOLD_REDIS_URL at a Service that selects the Redis pods on its port;
   terminationGracePeriodSeconds longer than --shutdown-grace-s; UNFOLD_TOKEN only from an
   (optional) Secret, the api having it; every Service selects some workload's pods and targets a
   port they declare, one selects the api pods and none the workers'; Redis is a StatefulSet with
   --appendonly yes, --maxmemory-policy noeviction, appendfsync everysec or always, --maxmemory
   (when set) under its memory limit, a volumeClaimTemplate mounted on /data and a serviceName
   that exists; a KEDA ScaledObject (keda.sh/v1alpha1) whose scaleTargetRef is the worker
   Deployment and whose redis-streams trigger reads `<prefix>:jobs`, group `workers`, at the Redis
   Service's address and port, with pendingEntriesCount or lagCount, min <= max replicas.
"""
import glob
import json
import os
import re
import shlex
import sys

try:
    import yaml
except ImportError:
    print("FAIL - python3 yaml (python3-yaml) importable")
    sys.exit(1)

SRC = sys.argv[1]
DEPLOY = os.path.join(SRC, "deploy")
failures = []


def check(name, ok, detail=""):
    print(("ok   - " if ok else "FAIL - ") + name + ("" if ok else ": " + str(detail)))
    if not ok:
        failures.append(name)
    return ok


def read(path):
    with open(os.path.join(SRC, path)) as f:
        return f.read()


# ---------------------------------------------------------------------------------------------
# 1. What the server knows.
config_cc = read("server/src/config.cc")
config_h = read("server/src/config.h")
m = re.search(r"std::map<std::string,\s*Setter>\s*setters\(.*?\n}\n", config_cc, re.S)
table = m.group(0) if m else config_cc
FLAGS = set(re.findall(r'\{\s*"([a-z][a-z0-9-]*)"\s*,\s*\[', table))


# env_name()'s exceptions, `if (flag == "redis") return "UNFOLD_REDIS_URL";`.
VARIABLE = dict(re.findall(r'flag\s*==\s*"([a-z0-9-]+)"\s*\)\s*return\s*"(UNFOLD_[A-Z0-9_]+)"', config_cc))


def env_name(flag):
    return VARIABLE.get(flag) or "UNFOLD_" + flag.replace("-", "_").upper()


KNOWN_ENV = {env_name(f) for f in FLAGS} | set(re.findall(r'"(UNFOLD_[A-Z0-9_]+)"', config_cc))
check("server/src/config.cc: the flag table is found (bind, port, workers, token)",
      {"bind", "port", "workers", "token"} <= FLAGS, sorted(FLAGS))
m = re.search(r'redis_prefix\s*=\s*"([^"]*)"', config_h + config_cc)
DEFAULT_PREFIX = m.group(1) if m else "unfold"
DEFAULTS = {"UNFOLD_REDIS_PREFIX": DEFAULT_PREFIX, "UNFOLD_SHUTDOWN_GRACE_S": "10"}
m = re.search(r"shutdown_grace_s\s*=\s*([0-9.]+)", config_h)
if m:
    DEFAULTS["UNFOLD_SHUTDOWN_GRACE_S"] = m.group(1)
STREAM_SUFFIX, GROUP = ":jobs", "workers"

# Where the server builds its stream and group names (once the Redis code exists): they must
# still be the ones the manifests and KEDA use.
redis_sources = []
for p in sorted(glob.glob(os.path.join(SRC, "server/src/*.cc")) + glob.glob(os.path.join(SRC, "server/src/*.h"))):
    text = open(p).read()
    if re.search(r"XREADGROUP|XGROUP", text):
        redis_sources.append((os.path.relpath(p, SRC), text))
if redis_sources:
    alltext = "\n".join(t for _, t in redis_sources)
    stream = re.search(r'kStream\s*=\s*"([^"]+)"', alltext)
    group = re.search(r'kGroup\s*=\s*"([^"]+)"', alltext)
    check(f'server sources name the stream "...{STREAM_SUFFIX}" and the group "{GROUP}"',
          bool(stream and group) and ":" + stream.group(1) == STREAM_SUFFIX
          and group.group(1) == GROUP,
          [p for p, _ in redis_sources])
else:
    print("# no server source uses XREADGROUP / XGROUP yet: stream and group names taken from the spec")

dockerfile = read("Dockerfile")
entry = re.findall(r"^ENTRYPOINT\s+(\[.*\])\s*$", dockerfile, re.M)
try:
    ENTRY = json.loads(entry[-1]) if entry else []
except ValueError:
    ENTRY = []
ENTRY_FLAGS = {}
for i, w in enumerate(ENTRY):
    if w.startswith("--") and i + 1 < len(ENTRY):
        ENTRY_FLAGS[w[2:]] = ENTRY[i + 1]
check("Dockerfile ENTRYPOINT gives --port", "port" in ENTRY_FLAGS, ENTRY)
PORT = int(ENTRY_FLAGS.get("port", "8080"))


def check_server_settings(where, env, args):
    """env: {name: value or None}; args: the container's extra arguments."""
    names = sorted(n for n in env if n.startswith("UNFOLD_"))
    unknown = [n for n in names if n not in KNOWN_ENV]
    check(f"{where}: every UNFOLD_* variable is one unfold-server reads", not unknown,
          f"{unknown} (known: {sorted(KNOWN_ENV)})")
    overridden = [n for n in names if n in {env_name(f) for f in ENTRY_FLAGS}]
    check(f"{where}: sets no variable the ENTRYPOINT's flags override", not overridden, overridden)
    bad = [a for a in args if a.startswith("--") and a[2:].split("=")[0] not in FLAGS]
    check(f"{where}: every extra argument is a flag unfold-server knows", not bad, bad)


def setting(env, args, flag):
    """A setting's value: the flag in args wins over the variable, then the default."""
    for i, a in enumerate(args):
        if a == "--" + flag and i + 1 < len(args):
            return args[i + 1]
        if a.startswith("--" + flag + "="):
            return a.split("=", 1)[1]
    name = env_name(flag)
    v = env.get(name)
    return v if isinstance(v, str) and v != "" else DEFAULTS.get(name)


def parse_redis_url(url):
    m = re.fullmatch(r"redis://(?::[^@/]*@)?([A-Za-z0-9.-]+):(\d+)(?:/(\d+))?", url or "")
    return (m.group(1), int(m.group(2))) if m else None


def redis_options(words):
    """`redis-server --opt value ...` as {opt: value} (last wins)."""
    out = {}
    for i, w in enumerate(words):
        if w.startswith("--"):
            out[w[2:].lower()] = words[i + 1] if i + 1 < len(words) and not words[i + 1].startswith("--") else ""
    return out


def check_redis_options(where, opts):
    check(f"{where}: --appendonly yes", opts.get("appendonly") == "yes", opts)
    check(f"{where}: --maxmemory-policy noeviction", opts.get("maxmemory-policy") == "noeviction", opts)
    check(f"{where}: appendfsync everysec or always", opts.get("appendfsync", "everysec") in ("everysec", "always"), opts)


def load_all(path):
    try:
        with open(path) as f:
            docs = [d for d in yaml.safe_load_all(f) if d is not None]
    except yaml.YAMLError as e:
        check(f"{os.path.relpath(path, SRC)} parses", False, e)
        return None
    check(f"{os.path.relpath(path, SRC)} parses", True)
    return docs


files = sorted(glob.glob(os.path.join(DEPLOY, "**", "*.yaml"), recursive=True)
               + glob.glob(os.path.join(DEPLOY, "**", "*.yml"), recursive=True))
check("deploy/ has YAML files", bool(files))
parsed = {os.path.relpath(p, DEPLOY): load_all(p) for p in files}


# ---------------------------------------------------------------------------------------------
# 2. Compose.
COMPOSE_TOP = {"version", "name", "include", "services", "networks", "volumes", "configs", "secrets", "models"}
COMPOSE_SERVICE = set("""
annotations attach build blkio_config cpu_count cpu_percent cpu_shares cpu_period cpu_quota
cpu_rt_runtime cpu_rt_period cpus cpuset cap_add cap_drop cgroup cgroup_parent command configs
container_name credential_spec depends_on deploy develop device_cgroup_rules devices dns dns_opt
dns_search domainname driver_opts entrypoint env_file environment expose extends external_links
extra_hosts gpus group_add healthcheck hostname image init ipc isolation labels label_file links
logging mac_address mem_limit mem_reservation mem_swappiness memswap_limit models network_mode
networks oom_kill_disable oom_score_adj pid pids_limit platform ports post_start pre_stop pull_refresh_after
privileged profiles provider pull_policy read_only restart runtime scale secrets security_opt
shm_size stdin_open stop_grace_period stop_signal storage_opt sysctls tmpfs tty ulimits
use_api_socket user userns_mode uts volumes volumes_from working_dir
""".split())


def compose_env(service):
    env = service.get("environment") or {}
    if isinstance(env, list):
        out = {}
        for item in env:
            k, eq, v = str(item).partition("=")
            out[k] = v if eq else None
        return out
    return {k: (None if v is None else str(v)) for k, v in env.items()}


def words(cmd):
    if cmd is None:
        return []
    return shlex.split(cmd) if isinstance(cmd, str) else [str(w) for w in cmd]


def duration_s(text):
    """Compose durations: 1m30s, 75s, 500ms, 1h."""
    total, rest = 0.0, str(text)
    for num, unit in re.findall(r"([0-9.]+)(us|ms|h|m|s)", rest):
        total += float(num) * {"us": 1e-6, "ms": 1e-3, "s": 1, "m": 60, "h": 3600}[unit]
    return total if re.fullmatch(r"(?:[0-9.]+(?:us|ms|h|m|s))+", rest) else None


def published_targets(ports):
    out = []
    for p in ports or []:
        if isinstance(p, dict):
            out.append(int(p.get("target", 0)))
        else:
            out.append(int(str(p).split("/")[0].split(":")[-1].split("-")[0]))
    return out


compose_docs = parsed.get("compose.yaml")
if check("deploy/compose.yaml exists and holds one document", compose_docs is not None and len(compose_docs) == 1,
         "missing" if compose_docs is None else f"{len(compose_docs)} documents"):
    compose = compose_docs[0]
    top = [k for k in compose if k not in COMPOSE_TOP and not k.startswith("x-")]
    check("compose: only Compose Specification top-level keys", not top, top)
    services = compose.get("services") or {}
    for name, svc in services.items():
        bad = [k for k in svc if k not in COMPOSE_SERVICE and not k.startswith("x-")]
        check(f"compose: service {name} has only Compose service keys", not bad, bad)
    have = [s for s in ("redis", "api", "worker") if s in services]
    check("compose: services redis, api and worker", len(have) == 3, sorted(services))
    redis = services.get("redis", {})
    check("compose: redis runs redis:7", re.match(r"redis:7(\b|\.)", str(redis.get("image", ""))) is not None,
          redis.get("image"))
    ropts = redis_options(words(redis.get("command")))
    check_redis_options("compose: redis command", ropts)
    redis_port = int(ropts.get("port") or 6379)
    vols = redis.get("volumes") or []
    targets = [v.get("target") if isinstance(v, dict) else str(v).split(":")[1] if ":" in str(v) else str(v)
               for v in vols]
    check("compose: redis keeps /data on a volume", "/data" in targets, vols)
    named = [str(v).split(":")[0] for v in vols if not isinstance(v, dict) and ":" in str(v)]
    named = [n for n in named if not n.startswith((".", "/", "~"))]
    missing = [n for n in named if n not in (compose.get("volumes") or {})]
    check("compose: redis's named volume is declared under volumes", not missing, missing)
    test = " ".join(words((redis.get("healthcheck") or {}).get("test")))
    check("compose: redis healthcheck runs redis-cli ping", "redis-cli" in test and "ping" in test, test)

    prefixes = {}
    for name, role in (("api", "api"), ("worker", "worker")):
        svc = services.get(name)
        if svc is None:
            continue
        env, args = compose_env(svc), words(svc.get("command"))
        where = f"compose: {name}"
        build = svc.get("build")
        if build is not None:
            ctx = build if isinstance(build, str) else build.get("context", ".")
            df = "Dockerfile" if isinstance(build, str) else build.get("dockerfile", "Dockerfile")
            path = os.path.normpath(os.path.join(DEPLOY, ctx, df))
            check(f"{where}: builds the repository's Dockerfile", path == os.path.normpath(os.path.join(SRC, "Dockerfile")), path)
        else:
            check(f"{where}: runs the unfold image", str(svc.get("image", "")).startswith("unfold"), svc.get("image"))
        check(f"{where}: UNFOLD_ROLE={role}", setting(env, args, "role") == role, env.get("UNFOLD_ROLE"))
        url = setting(env, args, "redis")
        hp = parse_redis_url(url)
        check(f"{where}: UNFOLD_REDIS_URL is redis://redis:{redis_port}", hp == ("redis", redis_port), url)
        prefixes[name] = setting(env, args, "redis-prefix")
        check_server_settings(where, env, args)
        dep = svc.get("depends_on") or {}
        cond = dep.get("redis", {}).get("condition") if isinstance(dep, dict) else None
        check(f"{where}: depends_on redis service_healthy", cond == "service_healthy", dep)
        test = " ".join(words((svc.get("healthcheck") or {}).get("test")))
        check(f"{where}: healthcheck on /healthz or /readyz, port {PORT}",
              re.search(rf":{PORT}/(healthz|readyz)\b", test) is not None, test)
        token = env.get("UNFOLD_TOKEN")
        check(f"{where}: UNFOLD_TOKEN is not written in the file", token in (None, "") or "${" in token, token)
        ports = published_targets(svc.get("ports"))
        if role == "api":
            check(f"{where}: publishes container port {PORT}", PORT in ports, svc.get("ports"))
        else:
            check(f"{where}: publishes no port", not ports, svc.get("ports"))
            replicas = (svc.get("deploy") or {}).get("replicas", svc.get("scale", 1))
            check(f"{where}: deploy.replicas >= 2", isinstance(replicas, int) and replicas >= 2, replicas)
        grace = float(setting(env, args, "shutdown-grace-s"))
        stop = duration_s(svc.get("stop_grace_period", "10s"))
        if role == "worker":
            check(f"{where}: stop_grace_period longer than --shutdown-grace-s ({grace:g} s)",
                  stop is not None and stop > grace, svc.get("stop_grace_period"))
    check("compose: api and worker use the same Redis prefix", len(set(prefixes.values())) == 1, prefixes)


# ---------------------------------------------------------------------------------------------
# 3. Kubernetes.
k8s = [(rel, d) for rel, docs in parsed.items() if rel.startswith("kubernetes" + os.sep) and docs for d in docs]
check("deploy/kubernetes has manifests", bool(k8s))
for rel, d in k8s:
    ok = isinstance(d, dict) and d.get("apiVersion") and d.get("kind") and (d.get("metadata") or {}).get("name")
    check(f"{rel}: {d.get('kind') if isinstance(d, dict) else d} {((d.get('metadata') or {}).get('name') if isinstance(d, dict) else '')}"
          f" has apiVersion, kind, metadata.name", bool(ok), d if not isinstance(d, dict) else list(d))
k8s = [(rel, d) for rel, d in k8s if isinstance(d, dict)]
workloads = [(rel, d) for rel, d in k8s if d.get("kind") in ("Deployment", "StatefulSet")]
services = [(rel, d) for rel, d in k8s if d.get("kind") == "Service"]


def name(d):
    return (d.get("metadata") or {}).get("name")


def pod_labels(w):
    return ((w.get("spec") or {}).get("template") or {}).get("metadata", {}).get("labels") or {}


def containers(w):
    return ((w.get("spec") or {}).get("template") or {}).get("spec", {}).get("containers") or []


def selects(selector, labels):
    return bool(selector) and all(labels.get(k) == v for k, v in selector.items())


def k8s_env(c):
    out = {}
    for e in c.get("env") or []:
        out[e.get("name")] = str(e["value"]) if "value" in e else e.get("valueFrom")
    return out


def resolve_port(c, port):
    """A probe's or Service's port (number or name) as the container port number, else None."""
    for p in c.get("ports") or []:
        if port == p.get("containerPort") or (isinstance(port, str) and port == p.get("name")):
            return p.get("containerPort")
    return None


def memory_bytes(q):
    m = re.fullmatch(r"([0-9.]+)([KMGT]i?|[kmgt]b?|)", str(q))
    if not m:
        return None
    unit = m.group(2).lower().rstrip("b")
    mult = {"": 1, "k": 1e3, "m": 1e6, "g": 1e9, "t": 1e12, "ki": 2**10, "mi": 2**20, "gi": 2**30, "ti": 2**40}
    if m.group(2) in ("k", "m", "g", "t", "kb", "mb", "gb", "tb"):  # Redis units: 1mb = 1024*1024
        mult = {"k": 2**10, "m": 2**20, "g": 2**30, "t": 2**40}
    return float(m.group(1)) * mult[unit]


for rel, w in workloads:
    sel = ((w.get("spec") or {}).get("selector") or {}).get("matchLabels") or {}
    check(f"{rel}: {w['kind']} {name(w)} selector matches its template's labels", selects(sel, pod_labels(w)),
          f"{sel} vs {pod_labels(w)}")

# The Redis StatefulSet and the Service(s) in front of it.
redis_sets = [(rel, w) for rel, w in workloads
              if any(str(c.get("image", "")).startswith("redis") for c in containers(w))]
redis_addresses = set()  # (service name, port) pairs that reach the Redis container
if check("kubernetes: Redis runs as a StatefulSet", bool(redis_sets) and all(w["kind"] == "StatefulSet" for _, w in redis_sets),
         [(w["kind"], name(w)) for _, w in redis_sets]):
    rel, rs = redis_sets[0]
    rc = next(c for c in containers(rs) if str(c.get("image", "")).startswith("redis"))
    check(f"{rel}: redis image is redis:7", re.match(r"redis:7(\b|\.)", str(rc.get("image"))) is not None, rc.get("image"))
    rwords = words(rc.get("command")) + words(rc.get("args"))
    ropts = redis_options(rwords)
    check_redis_options(f"{rel}: redis args", ropts)
    limit = memory_bytes(((rc.get("resources") or {}).get("limits") or {}).get("memory", ""))
    check(f"{rel}: redis has a memory limit", limit is not None, rc.get("resources"))
    if "maxmemory" in ropts and limit:
        mm = memory_bytes(ropts["maxmemory"])
        check(f"{rel}: --maxmemory below the memory limit", mm is not None and 0 < mm < limit, ropts["maxmemory"])
    claims = [(t.get("metadata") or {}).get("name") for t in (rs.get("spec") or {}).get("volumeClaimTemplates") or []]
    mounts = [v.get("name") for v in rc.get("volumeMounts") or [] if v.get("mountPath") == "/data"]
    check(f"{rel}: a volumeClaimTemplate is mounted on /data", bool(set(claims) & set(mounts)), f"claims {claims}, /data mounts {mounts}")
    sn = (rs.get("spec") or {}).get("serviceName")
    check(f"{rel}: serviceName {sn} is a Service here", sn in [name(s) for _, s in services], sn)
    redis_port = int(ropts.get("port") or 6379)
    for _, s in services:
        if selects((s.get("spec") or {}).get("selector"), pod_labels(rs)):
            for p in (s.get("spec") or {}).get("ports") or []:
                if resolve_port(rc, p.get("targetPort", p.get("port"))) == redis_port:
                    redis_addresses.add((name(s), p.get("port")))
    check("kubernetes: a Service reaches Redis's port", bool(redis_addresses), redis_port)

# The unfold Deployments.
unfold = {}  # role -> (rel, workload, container, env, args)
for rel, w in workloads:
    for c in containers(w):
        env = k8s_env(c)
        if str(c.get("image", "")).startswith("unfold") or "UNFOLD_ROLE" in env:
            args = words(c.get("args"))
            role = setting(env, args, "role") or "all"
            check(f"{rel}: {name(w)} is a Deployment", w["kind"] == "Deployment", w["kind"])
            check(f"kubernetes: one workload with UNFOLD_ROLE={role}", role not in unfold, name(w))
            unfold[role] = (rel, w, c, env, args)
for role in ("api", "worker"):
    check(f"kubernetes: a Deployment with UNFOLD_ROLE={role}", role in unfold, sorted(unfold))

prefixes = {}
for role, (rel, w, c, env, args) in sorted(unfold.items()):
    where = f"{rel}: {name(w)}"
    check(f"{where}: runs the unfold image's ENTRYPOINT (no command)", "command" not in c, c.get("command"))
    check(f"{where}: declares containerPort {PORT}", resolve_port(c, PORT) == PORT, c.get("ports"))
    for probe, path in (("readinessProbe", "/readyz"), ("livenessProbe", "/healthz")):
        get = (c.get(probe) or {}).get("httpGet") or {}
        check(f"{where}: {probe} GET {path} on port {PORT}",
              get.get("path") == path and resolve_port(c, get.get("port")) == PORT, c.get(probe))
    limits = (c.get("resources") or {}).get("limits") or {}
    check(f"{where}: resources.limits.memory", memory_bytes(limits.get("memory", "")) is not None, c.get("resources"))
    check_server_settings(where, env, args)
    url = setting(env, args, "redis")
    hp = parse_redis_url(url)
    check(f"{where}: UNFOLD_REDIS_URL at a Service that reaches Redis", hp is not None and hp in redis_addresses,
          f"{url} (Redis Services: {sorted(redis_addresses)})")
    prefixes[role] = setting(env, args, "redis-prefix")
    rn = env.get("UNFOLD_REPLICA_NAME")
    check(f"{where}: UNFOLD_REPLICA_NAME from the pod name (downward API)",
          isinstance(rn, dict) and (rn.get("fieldRef") or {}).get("fieldPath") == "metadata.name", rn)
    tok = env.get("UNFOLD_TOKEN")
    ref = (tok or {}).get("secretKeyRef") if isinstance(tok, dict) else None
    if role == "api" or tok is not None:
        check(f"{where}: UNFOLD_TOKEN from an optional Secret", isinstance(ref, dict) and ref.get("name") and ref.get("key")
              and ref.get("optional") is True, tok)
    grace = float(setting(env, args, "shutdown-grace-s"))
    tgp = ((w.get("spec") or {}).get("template") or {}).get("spec", {}).get("terminationGracePeriodSeconds", 30)
    check(f"{where}: terminationGracePeriodSeconds ({tgp}) longer than --shutdown-grace-s ({grace:g})",
          isinstance(tgp, (int, float)) and tgp > grace, tgp)
check("kubernetes: api and worker use the same Redis prefix", len(set(prefixes.values())) <= 1, prefixes)
check("kubernetes: api and worker use the same Redis URL",
      len({setting(e, a, "redis") for _, _, _, e, a in unfold.values()}) <= 1)

# Services: each selects a workload's pods and targets a port they declare; the api has one, the
# workers none.
for rel, s in services:
    spec = s.get("spec") or {}
    hit = [(w, c) for _, w in workloads if selects(spec.get("selector"), pod_labels(w)) for c in containers(w)]
    check(f"{rel}: Service {name(s)} selects some workload's pods", bool(hit), spec.get("selector"))
    for p in spec.get("ports") or []:
        tp = p.get("targetPort", p.get("port"))
        check(f"{rel}: Service {name(s)} port {p.get('port')} targets a declared container port ({tp})",
              any(resolve_port(c, tp) is not None for _, c in hit), tp)
for role, want in (("api", True), ("worker", False)):
    if role in unfold:
        rel, w, c = unfold[role][:3]
        sel = [(name(s), p) for _, s in services if selects((s.get("spec") or {}).get("selector"), pod_labels(w))
               for p in (s.get("spec") or {}).get("ports") or []]
        if want:
            check(f"kubernetes: a Service selects the api pods on port {PORT}",
                  any(resolve_port(c, p.get("targetPort", p.get("port"))) == PORT for _, p in sel), sel)
        else:
            check("kubernetes: no Service selects the worker pods", not sel, sel)

# KEDA.
scaled = [(rel, d) for rel, d in k8s if d.get("kind") == "ScaledObject"]
if check("kubernetes: a KEDA ScaledObject", bool(scaled)):
    worker_name = name(unfold["worker"][1]) if "worker" in unfold else None
    prefix = prefixes.get("worker", DEFAULT_PREFIX)
    for rel, so in scaled:
        where = f"{rel}: ScaledObject {name(so)}"
        spec = so.get("spec") or {}
        check(f"{where}: apiVersion keda.sh/v1alpha1", so.get("apiVersion") == "keda.sh/v1alpha1", so.get("apiVersion"))
        ref = spec.get("scaleTargetRef") or {}
        check(f"{where}: scaleTargetRef is the worker Deployment ({worker_name})",
              ref.get("name") == worker_name and ref.get("kind", "Deployment") == "Deployment", ref)
        lo, hi = spec.get("minReplicaCount", 0), spec.get("maxReplicaCount", 100)
        check(f"{where}: 0 <= minReplicaCount <= maxReplicaCount, max >= 1",
              isinstance(lo, int) and isinstance(hi, int) and 0 <= lo <= hi and hi >= 1, (lo, hi))
        trig = [t for t in spec.get("triggers") or [] if t.get("type") == "redis-streams"]
        if check(f"{where}: a redis-streams trigger", bool(trig), spec.get("triggers")):
            md = trig[0].get("metadata") or {}
            check(f"{where}: stream is {prefix}{STREAM_SUFFIX}", md.get("stream") == prefix + STREAM_SUFFIX, md.get("stream"))
            check(f"{where}: consumerGroup is {GROUP}", md.get("consumerGroup") == GROUP, md.get("consumerGroup"))
            counts = [md.get(k) for k in ("pendingEntriesCount", "lagCount") if k in md]
            check(f"{where}: pendingEntriesCount or lagCount, a positive integer",
                  bool(counts) and all(re.fullmatch(r"[1-9]\d*", str(v)) for v in counts), counts)
            if "address" in md:
                host, _, port = str(md["address"]).rpartition(":")
            else:
                host, port = str(md.get("host", "")), str(md.get("port", ""))
            m = re.fullmatch(r"([a-z0-9-]+)(?:\.[a-z0-9-]+\.svc(?:\.cluster\.local)?)?", host)
            check(f"{where}: address is a Service that reaches Redis",
                  m is not None and port.isdigit() and (m.group(1), int(port)) in redis_addresses,
                  f"{host}:{port} (Redis Services: {sorted(redis_addresses)})")

if failures:
    print(f"# {len(failures)} failure(s)")
    sys.exit(1)
print("# all passed")

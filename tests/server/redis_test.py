#!/usr/bin/env python3
"""Multi-replica unfold-server on Redis Streams: a real redis-server and several real replicas on
loopback.

  redis_test.py SERVER_BIN CLI_BIN MESH_DIR [--quick] [--redis-server=PATH]

One redis-server (a free loopback port, its own folder, AOF with fsync on every write) and
unfold-server replicas against it: api replicas (the HTTP API, they enqueue) and worker replicas
(they solve; --workers 1 each, --claim-timeout-s 2). The scenarios:

  1. jobs of mixed inputs (OBJ discs, a closed OBJ, a Draco GLB, a .vox) through an api replica
     all succeed, each result byte-identical to the CLI's for the same input and options;
  2. a worker SIGKILLed while it solves a long job: the other worker reclaims the job after the
     claim timeout, it succeeds (the CLI's bytes) with attempts 2;
  3. the api replica SIGKILLed and another started: every job and its result is still there;
  4. DELETE of a running job through an api replica that did not take it: canceled within
     seconds; server-sent events read from one replica for a job submitted through another;
  5. one Idempotency-Key and payload sent to two api replicas at once: one job;
  6. redis-server stopped while jobs are queued: /readyz 503, submissions 503 with Retry-After,
     no replica dies; redis-server started again on its AOF: every job accepted before finishes;
  7. with --max-attempts 1, a job whose workers are SIGKILLed fails as worker-lost.

--quick (or UNFOLD_SMALL_TESTS=1, the sanitizer builds) submits fewer jobs and has no timing
thresholds; nothing essential is skipped. The long job is calibrated with the CLI first
(maze.obj, L-BFGS to a fixed iteration count), so it lasts a few seconds in every build. Every
loop has a count and a deadline, every socket a timeout; only loopback addresses are used; every
process started here (redis-server included) is killed on exit.
"""
import atexit
import json
import os
import random
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

from checks import FAILURES, PASSES, check, fail, multipart, ok, read, wait_listening  # noqa: E402  (beside this file)

BIN = sys.argv[1]
CLI = sys.argv[2]
MESHES = sys.argv[3]
QUICK = "--quick" in sys.argv or os.environ.get("UNFOLD_SMALL_TESTS") == "1"
REDIS_ARG = [a.split("=", 1)[1] for a in sys.argv if a.startswith("--redis-server=")]
REDIS_BIN = REDIS_ARG[0] if REDIS_ARG else (shutil.which("redis-server") or "/usr/bin/redis-server")
WORK = tempfile.mkdtemp(prefix="unfold-redis-")
# Deadlines grow under the sanitizers (3-10x slower); thresholds are checked in Release only.
SLOW = 4.0 if QUICK else 1.0
PROCS = []          # every process started here: killed on exit
SERVERS = []
KILLED = set()      # servers killed on purpose
CLAIM_TIMEOUT_S = 2
CAT = os.path.join(MESHES, "disk", "cat_head.obj")
HEMI = os.path.join(MESHES, "disk", "hemisphere.obj")
MAZE = os.path.join(MESHES, "disk", "maze.obj")
# The long jobs' mesh: maze.obj (12k faces) in Release; cat_head.obj under the sanitizers, whose
# solves are 30x slower (an iteration on maze takes 0.1 s there: the calibration alone took 50 s).
LONG_MESH = CAT if QUICK else MAZE
SPHERE = os.path.join(MESHES, "closed", "icosphere.obj")
DRACO = os.path.join(MESHES, "gltf", "Box", "glTF-Draco-Binary", "Box_Draco.glb")
VOX = os.path.join(MESHES, "voxel", "robot.vox")
# Runs until canceled (or the job timeout): the cancel scenario's job.
SLOW_OPTIONS = '{"solver": {"algorithm": "lbfgs", "max_iterations": 100000, "tolerance": 1e-15}}'
FINAL = ("succeeded", "failed", "canceled")


def lbfgs(iterations):
    return ('{"solver": {"algorithm": "lbfgs", "max_iterations": %d, "tolerance": 1e-15}}'
            % iterations)


def kill_all():
    for p in PROCS:
        if p.poll() is None:
            try:
                p.kill()
                p.wait(5)
            except Exception:
                pass


atexit.register(kill_all)


def _terminated(signum, frame):
    raise SystemExit("terminated by signal %d" % signum)  # the finally blocks and atexit run


signal.signal(signal.SIGTERM, _terminated)


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


# ------------------------------------------------------------------------- redis-server
class Redis:
    def __init__(self):
        self.port = free_port()
        self.dir = os.path.join(WORK, "redis")
        os.makedirs(self.dir, exist_ok=True)
        self.proc = None
        self.starts = 0

    def start(self):
        log = open(os.path.join(WORK, "redis-%d.log" % self.starts), "w")
        self.starts += 1
        self.proc = subprocess.Popen(
            [REDIS_BIN, "--port", str(self.port), "--bind", "127.0.0.1", "--dir", self.dir,
             "--appendonly", "yes", "--appendfsync", "always", "--save", "",
             "--daemonize", "no"], stdout=log, stderr=subprocess.STDOUT)
        PROCS.append(self.proc)
        deadline = time.time() + 20
        while time.time() < deadline:
            if self.ping():
                return True
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        return False

    def ping(self):
        try:
            s = socket.create_connection(("127.0.0.1", self.port), timeout=1)
        except OSError:
            return False
        try:
            s.sendall(b"*1\r\n$4\r\nPING\r\n")
            return s.recv(64).startswith(b"+PONG")
        except OSError:
            return False
        finally:
            s.close()

    def stop(self):
        """SIGTERM: redis-server syncs its AOF and exits."""
        self.proc.terminate()
        try:
            self.proc.wait(15)
            return True
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(5)
            return False

    def url(self):
        return "redis://127.0.0.1:%d" % self.port


# ------------------------------------------------------------------------- unfold-server
class Server:
    def __init__(self, name, role, redis, *args, prefix=None, max_attempts=3):
        self.name, self.role = name, role
        self.log = os.path.join(WORK, "server-%s.log" % name)
        cmd = [BIN, "--port", "0", "--redis", redis.url(), "--redis-prefix", prefix or PREFIX,
               "--role", role, "--replica-name", name, "--claim-timeout-s", str(CLAIM_TIMEOUT_S),
               "--max-attempts", str(max_attempts), "--job-timeout-s", "300",
               *([] if role == "api" else ["--workers", "1"]), *args]
        self.proc = subprocess.Popen(cmd, stdout=open(self.log, "w"), stderr=subprocess.STDOUT)
        PROCS.append(self.proc)
        SERVERS.append(self)
        self.port = wait_listening(self.proc, self.log, 20 * SLOW)
        if self.port is None:
            print(open(self.log).read())
            raise SystemExit("%s (%s) did not start: %s" % (name, role, " ".join(cmd)))

    def alive(self):
        return self.proc.poll() is None

    def kill(self):
        KILLED.add(self.name)
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(10)


# ------------------------------------------------------------------------- HTTP
def dechunk(data):
    """A chunked body, as much of it as arrived."""
    out, at = b"", 0
    while True:
        end = data.find(b"\r\n", at)
        if end < 0:
            return out
        try:
            size = int(data[at:end].split(b";")[0], 16)
        except ValueError:
            return out
        if size == 0:
            return out
        out += data[end + 2:end + 2 + size]
        at = end + 2 + size + 2
        if at > len(data):
            return out


def http(port, method, path, body=b"", headers=None, timeout=30.0):
    """One request on its own connection; returns (status or None, {header: value}, body).
    status None: no answer (refused, reset, timed out)."""
    h = {"Host": "127.0.0.1", "Connection": "close"}
    h.update(headers or {})
    if body or method in ("POST", "PUT"):
        h["Content-Length"] = str(len(body))
    head = "%s %s HTTP/1.1\r\n" % (method, path) + "".join("%s: %s\r\n" % kv for kv in h.items())
    try:
        s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    except OSError:
        return None, {}, b""
    chunks = []
    try:
        s.sendall(head.encode() + b"\r\n" + body)
        deadline = time.time() + timeout
        while time.time() < deadline:
            b = s.recv(65536)
            if not b:
                break
            chunks.append(b)
    except OSError:
        pass
    finally:
        s.close()
    out = b"".join(chunks)
    m = re.match(rb"HTTP/1\.[01] (\d{3})", out)
    if not m or b"\r\n\r\n" not in out:
        return None, {}, b""
    head, rest = out.split(b"\r\n\r\n", 1)
    headers = {}
    for line in head.split(b"\r\n")[1:]:
        if b":" in line:
            k, v = line.split(b":", 1)
            headers[k.decode().strip().lower()] = v.decode().strip()
    if headers.get("transfer-encoding", "").lower() == "chunked":
        rest = dechunk(rest)
    return int(m.group(1)), headers, rest


def submit(port, path, options=None, headers=None, body=None):
    """POST /v1/jobs (multipart: mesh, options); returns (status, headers, parsed body or {})."""
    if body is None:
        fields = [("mesh", os.path.basename(path), read(path))]
        if options is not None:
            fields.append(("options", None, options.encode()))
        ctype, body = multipart(fields)
    else:
        ctype, body = body
    h = {"Content-Type": ctype}
    h.update(headers or {})
    status, hdrs, data = http(port, "POST", "/v1/jobs", body, h, timeout=60)
    try:
        doc = json.loads(data) if data else {}
    except ValueError:
        doc = {}
    return status, hdrs, doc


def job_doc(port, job_id):
    status, _, body = http(port, "GET", "/v1/jobs/" + job_id)
    try:
        return json.loads(body) if status == 200 else None
    except ValueError:
        return None


def wait_final(port, job_id, seconds, poll=0.1):
    deadline = time.time() + seconds
    doc = None
    while time.time() < deadline:
        doc = job_doc(port, job_id)
        if doc is not None and doc["status"] in FINAL:
            return doc
        time.sleep(poll)
    return doc


def wait_all_final(port, ids, seconds):
    """{id: last document seen (None if unreadable)} once all are final or at the deadline."""
    docs = {i: None for i in ids}
    pending = set(ids)
    deadline = time.time() + seconds
    while pending and time.time() < deadline:
        for i in list(pending):
            d = job_doc(port, i)
            docs[i] = d
            if d is not None and d["status"] in FINAL:
                pending.discard(i)
        if pending:
            time.sleep(0.2)
    return docs


def result(port, job_id):
    status, _, body = http(port, "GET", "/v1/jobs/%s/result" % job_id, timeout=60)
    return body if status == 200 else None


def metrics(port):
    status, _, body = http(port, "GET", "/metrics", timeout=10)
    out = {}
    if status != 200:
        return out
    for line in body.decode(errors="replace").splitlines():
        if line and not line.startswith("#"):
            parts = line.rsplit(None, 1)
            if len(parts) == 2:
                try:
                    out[parts[0]] = float(parts[1])
                except ValueError:
                    pass
    return out


def metric(port, name):
    return metrics(port).get(name)


def metric_sum(port, prefix):
    """Sum over a metric's samples, labelled or not."""
    return sum(v for k, v in metrics(port).items() if k == prefix or k.startswith(prefix + "{"))


def wait_readyz(servers, code, seconds):
    """{name: /readyz status} once every server answers `code`, or as last seen at the deadline."""
    deadline = time.time() + seconds
    ready = {}
    while time.time() < deadline:
        ready = {s.name: status_of(s.port, "/readyz") for s in servers}
        if all(v == code for v in ready.values()):
            break
        time.sleep(0.1)
    return ready


def status_of(port, path):
    return http(port, "GET", path, timeout=10)[0]


def sse(port, job_id, seconds, out):
    """Reads GET /v1/jobs/{id}/events until the server ends it or the deadline; appends the
    job documents of its `job` events to out, then 'closed' if the server ended the stream."""
    try:
        s = socket.create_connection(("127.0.0.1", port), timeout=2)
    except OSError:
        return
    raw, closed = b"", False
    try:
        s.sendall(("GET /v1/jobs/%s/events HTTP/1.1\r\nHost: 127.0.0.1\r\nAccept: text/event-stream"
                   "\r\nConnection: close\r\n\r\n" % job_id).encode())
        deadline = time.time() + seconds
        while time.time() < deadline:
            try:
                b = s.recv(65536)
            except socket.timeout:
                continue
            if not b:
                closed = True
                break
            raw += b
    except OSError:
        pass
    finally:
        s.close()
    if b"\r\n\r\n" in raw:
        head, body = raw.split(b"\r\n\r\n", 1)
        if b"chunked" in head.lower():
            body = dechunk(body)
        for block in body.decode(errors="replace").split("\n\n"):
            data = [line[5:].strip() for line in block.split("\n") if line.startswith("data:")]
            if data:
                try:
                    out.append(json.loads("\n".join(data)))
                except ValueError:
                    pass
    if closed:
        out.append("closed")


# ------------------------------------------------------------------------- the CLI
def cli(mesh, options, ext):
    """The CLI's output for (mesh, options) as bytes, with one BLAS thread as in the server."""
    out = os.path.join(WORK, "cli-%d.%s" % (random.getrandbits(40), ext))
    cmd = [CLI, mesh, "-o", out, "--quiet", "--stats", os.devnull]
    if options is not None:
        cmd += ["--options", options]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    t0 = time.time()
    rc = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                        timeout=300).returncode
    took = time.time() - t0
    if rc != 0 or not os.path.exists(out):
        raise SystemExit("the CLI failed (%d): %s" % (rc, " ".join(cmd)))
    return read(out), took


def out_ext(mesh):
    ext = mesh.rsplit(".", 1)[1]
    return {"vox": "glb", "off": "obj"}.get(ext, ext)


# ------------------------------------------------------------------------- scenarios
def scenario_mixed(api, expected):
    """1. Mixed inputs through the api replica: all succeed, the CLI's bytes."""
    kinds = [(CAT, None), (HEMI, None), (CAT, '{"preset": "conformal_natural"}'), (SPHERE, None),
             (DRACO, None), (VOX, None)]
    for mesh, options in kinds:
        expected[(mesh, options)] = cli(mesh, options, out_ext(mesh))[0]
    count = 8 if QUICK else 40
    plan = [kinds[i % len(kinds)] for i in range(count)]
    ids = [None] * count
    statuses = [None] * count

    def sender(k):
        for i in range(k, count, 4):
            status, _, doc = submit(api.port, plan[i][0], plan[i][1])
            statuses[i] = status
            ids[i] = doc.get("id")
    threads = [threading.Thread(target=sender, args=(k,)) for k in range(4)]
    t0 = time.time()
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    check("mixed: %d submissions (4 at a time) all 202" % count,
          all(s == 202 for s in statuses) and all(ids), str(statuses))
    docs = wait_all_final(api.port, [i for i in ids if i], 120 * SLOW)
    took = time.time() - t0
    bad = ["%s: %s" % (i, d and d.get("status")) for i, d in docs.items()
           if not d or d["status"] != "succeeded"]
    check("mixed: all %d jobs succeeded (%.1f s)" % (count, took), not bad, "; ".join(bad[:5]))
    attempts = [d.get("attempts") for d in docs.values() if d]
    check("mixed: every job document has attempts 1", attempts and all(a == 1 for a in attempts),
          str(sorted(set(map(str, attempts)))))
    same, differ = 0, []
    for i, job_id in enumerate(ids):
        if job_id and docs.get(job_id) and docs[job_id]["status"] == "succeeded":
            body = result(api.port, job_id)
            if body == expected[plan[i]]:
                same += 1
            else:
                differ.append("%s (%s, %s): %s bytes vs CLI %d" % (
                    job_id, os.path.basename(plan[i][0]), plan[i][1],
                    None if body is None else len(body), len(expected[plan[i]])))
    check("mixed: %d of %d results byte-identical to the CLI's (OBJ discs, options, closed OBJ "
          "atlas, Draco GLB, .vox)" % (same, count), same == count, "; ".join(differ[:4]))
    return {job_id: plan[i] for i, job_id in enumerate(ids) if job_id}


def busy_worker(workers, seconds):
    deadline = time.time() + seconds
    while time.time() < deadline:
        for w in workers:
            if w.alive() and (metric(w.port, "unfold_workers_busy") or 0) >= 1:
                return w
        time.sleep(0.05)
    return None


def scenario_worker_killed(api, workers, long_options, long_expected, long_s):
    """2. SIGKILL the worker running a long job: reclaimed by the other, attempts 2."""
    status, _, doc = submit(api.port, LONG_MESH, long_options)
    check("worker killed: long job accepted", status == 202, str(status))
    job_id = doc.get("id")
    if not job_id:
        return None
    deadline = time.time() + 30 * SLOW
    while time.time() < deadline:
        d = job_doc(api.port, job_id)
        if d and d["status"] != "queued":
            break
        time.sleep(0.05)
    check("worker killed: the job runs (attempts 1)", d and d["status"] == "running" and
          d.get("attempts") == 1, json.dumps(d)[:300])
    victim = busy_worker(workers, 10 * SLOW)
    check("worker killed: one worker reports unfold_workers_busy 1", victim is not None)
    if victim is None:
        return job_id
    other = [w for w in workers if w is not victim][0]
    # The kill lands past the claim timeout: a live worker's job is not taken from it.
    # Past the claim timeout (a live worker's job must not be reclaimed), and early in the run:
    # the CLI's time for the job is taken while the mixed jobs run beside it, and can be twice
    # what the job then takes on an idle worker.
    kill_after = 1.5 * CLAIM_TIMEOUT_S
    time.sleep(kill_after)
    d = job_doc(api.port, job_id)
    check("worker killed: still running on its worker %.1f s in, past the claim timeout "
          "(%s, attempts %s)" % (kill_after, d and d["status"], d and d.get("attempts")),
          d and d["status"] == "running" and d.get("attempts") == 1 and
          (metric(victim.port, "unfold_workers_busy") or 0) >= 1 and
          (metric(other.port, "unfold_workers_busy") or 0) == 0)
    stolen = sum(metric_sum(w.port, "unfold_redis_reclaimed_total") for w in workers)
    check("worker killed: nothing reclaimed from a live worker (unfold_redis_reclaimed_total %s)"
          % stolen, stolen == 0)
    t_kill = time.time()
    victim.kill()
    print("# killed %s (pid %d) %.1f s into a %.1f s job" % (victim.name, victim.proc.pid,
                                                             kill_after, long_s), flush=True)
    # The other worker takes it after the claim timeout and runs it again from the start.
    deadline = time.time() + (CLAIM_TIMEOUT_S + 10) * SLOW + 4 * long_s
    reclaimed_at = None
    while time.time() < deadline:
        if reclaimed_at is None and (metric(other.port, "unfold_workers_busy") or 0) >= 1:
            reclaimed_at = time.time()
        d = job_doc(api.port, job_id)
        if d and d["status"] in FINAL:
            break
        time.sleep(0.1)
    took = time.time() - t_kill
    check("worker killed: the job succeeded after the kill (%.1f s after it)" % took,
          d and d["status"] == "succeeded", json.dumps(d)[:400])
    check("worker killed: attempts 2", d and d.get("attempts") == 2, str(d and d.get("attempts")))
    if reclaimed_at is not None:
        waited = reclaimed_at - t_kill
        print("# reclaimed by %s %.1f s after the kill" % (other.name, waited), flush=True)
        if not QUICK:
            check("worker killed: reclaimed after about the claim timeout "
                  "(%.1f s after the kill, --claim-timeout-s %d)" % (waited, CLAIM_TIMEOUT_S),
                  CLAIM_TIMEOUT_S * 0.5 <= waited <= 3 * CLAIM_TIMEOUT_S + 1)
    check("worker killed: the reclaimed job's result is the CLI's bytes",
          result(api.port, job_id) == long_expected)
    reclaimed = metric_sum(other.port, "unfold_redis_reclaimed_total")
    check("worker killed: unfold_redis_reclaimed_total %s on %s (>= 1)" % (reclaimed, other.name),
          reclaimed >= 1)
    check("worker killed: the other worker is alive", other.alive())
    return job_id


def scenario_api_killed(redis, api, jobs, expected):
    """3. SIGKILL the api replica; a new one sees every job and result."""
    api.kill()
    api2 = Server("api-b", "api", redis, "--queue", "200")
    docs = {i: job_doc(api2.port, i) for i in jobs}
    bad = ["%s: %s" % (i, d and d["status"]) for i, d in docs.items()
           if not d or d["status"] != "succeeded"]
    check("api killed: a new api replica shows all %d jobs succeeded" % len(jobs), not bad,
          "; ".join(bad[:5]))
    # One result per distinct input (and the long one): the same bytes.
    seen, same, differ = set(), 0, []
    for job_id, key in jobs.items():
        if key in seen:
            continue
        seen.add(key)
        body = result(api2.port, job_id)
        if body == expected[key]:
            same += 1
        else:
            differ.append("%s %s: %s bytes" % (job_id, os.path.basename(key[0]),
                                              None if body is None else len(body)))
    check("api killed: %d results fetched through the new replica, the same bytes" % len(seen),
          same == len(seen), "; ".join(differ))
    # The listing, paginated, holds every job.
    listed, after = set(), None
    for _ in range(20):
        path = "/v1/jobs?limit=50" + ("&after=" + after if after else "")
        status, _, body = http(api2.port, "GET", path)
        if status != 200:
            break
        page = json.loads(body)
        listed.update(j["id"] for j in page.get("jobs", []))
        after = page.get("next_after")
        if not after:
            break
    missing = [i for i in jobs if i not in listed]
    check("api killed: GET /v1/jobs (paginated) lists every job", not missing,
          "%d missing, e.g. %s" % (len(missing), missing[:3]))
    return api2


def scenario_cancel_and_events(api1, api2, workers, expected):
    """4. DELETE through the replica that did not take the job; SSE across replicas."""
    status, _, doc = submit(api1.port, LONG_MESH, SLOW_OPTIONS)
    job_id = doc.get("id")
    check("cancel: slow job accepted through %s" % api1.name, status == 202 and job_id, str(status))
    if not job_id:
        return
    deadline = time.time() + 30 * SLOW
    d = None
    while time.time() < deadline:
        d = job_doc(api2.port, job_id)
        if d and d["status"] == "running":
            break
        time.sleep(0.05)
    check("cancel: %s sees the job running" % api2.name, d and d["status"] == "running",
          json.dumps(d)[:300])
    events = []
    reader = threading.Thread(target=sse, args=(api2.port, job_id, 30 * SLOW, events), daemon=True)
    reader.start()
    time.sleep(1.0)
    t0 = time.time()
    status, _, body = http(api2.port, "DELETE", "/v1/jobs/" + job_id)
    check("cancel: DELETE through %s is 202" % api2.name, status == 202,
          "%s %s" % (status, body[:200]))
    d = wait_final(api1.port, job_id, 30 * SLOW, poll=0.05)
    took = time.time() - t0
    check("cancel: the job ends canceled (%.2f s after the DELETE)" % took,
          d and d["status"] == "canceled", json.dumps(d)[:300])
    if not QUICK:
        check("cancel: within 3 s (%.2f s)" % took, took < 3.0)
    deadline = time.time() + 10 * SLOW
    busy = None
    while time.time() < deadline:
        busy = sum(metric(w.port, "unfold_workers_busy") or 0 for w in workers if w.alive())
        if busy == 0:
            break
        time.sleep(0.1)
    check("cancel: the worker is free again", busy == 0, str(busy))
    reader.join(15 * SLOW)
    docs = [e for e in events if isinstance(e, dict)]
    check("cancel: events from %s: the job running, then canceled, then the stream ends "
          "(%d events)" % (api2.name, len(docs)),
          docs and any(e.get("status") == "running" for e in docs) and
          docs[-1].get("status") == "canceled" and "closed" in events,
          str([e.get("status") if isinstance(e, dict) else e for e in events][-6:]))
    # SSE for a job submitted through api1, read from api2 from the moment it is accepted.
    options = lbfgs(300)
    expected[(CAT, options)] = cli(CAT, options, "obj")[0]
    status, _, doc = submit(api1.port, CAT, options)
    job_id = doc.get("id")
    events = []
    if job_id:
        sse(api2.port, job_id, 30 * SLOW, events)
    docs = [e for e in events if isinstance(e, dict)]
    check("events: a job submitted through %s, streamed from %s, ends succeeded (%d events)"
          % (api1.name, api2.name, len(docs)),
          docs and docs[-1].get("status") == "succeeded" and "closed" in events,
          str([e.get("status") if isinstance(e, dict) else e for e in events][-6:]))
    if job_id:
        check("events: its result is the CLI's bytes", result(api1.port, job_id) ==
              expected[(CAT, options)])
        status, _, _ = http(api1.port, "DELETE", "/v1/jobs/" + job_id)
        check("delete finished: 204 through %s" % api1.name, status == 204, str(status))
        check("delete finished: gone from %s too (404)" % api2.name,
              status_of(api2.port, "/v1/jobs/" + job_id) == 404)


def scenario_idempotency(api1, api2):
    """5. One Idempotency-Key and payload to two api replicas at once: one job."""
    ids = []
    for k in range(3 if QUICK else 5):
        key = "redis-test-%d-%016x" % (k, random.getrandbits(64))
        body = multipart([("mesh", "cat_head.obj", read(CAT))])  # one body, both replicas
        answers = [None, None]
        gate = threading.Barrier(2)

        def send(slot, port):
            try:
                gate.wait(5)
            except threading.BrokenBarrierError:
                pass
            answers[slot] = submit(port, None, headers={"Idempotency-Key": key}, body=body)
        threads = [threading.Thread(target=send, args=(0, api1.port)),
                   threading.Thread(target=send, args=(1, api2.port))]
        for t in threads:
            t.start()
        for t in threads:
            t.join(60)
        got = [(a[0], a[2].get("id"), a[1].get("idempotent-replayed") == "true") if a else
               (None, None, False) for a in answers]
        ids.append(got)
    one = all(a[0] == 202 and b[0] == 202 and a[1] and a[1] == b[1] for a, b in ids)
    check("idempotency: the same key and payload to two replicas at once: one job id (%d tries)"
          % len(ids), one, str(ids))
    check("idempotency: of each pair, exactly one answer is Idempotent-Replayed",
          all(a[2] + b[2] == 1 for a, b in ids), str(ids))
    if ids and ids[0][0][1]:
        key_job = ids[0][0][1]
        d = wait_final(api1.port, key_job, 30 * SLOW)
        check("idempotency: the job succeeded", d and d["status"] == "succeeded")
    # Another payload with a used key: 422 from the other replica.
    key = "redis-test-conflict-%016x" % random.getrandbits(64)
    s1, _, d1 = submit(api1.port, CAT, headers={"Idempotency-Key": key})
    s2, _, d2 = submit(api2.port, HEMI, headers={"Idempotency-Key": key})
    check("idempotency: the key with another payload through the other replica: 422",
          s1 == 202 and s2 == 422, "%s %s" % (s1, s2))
    s3, h3, d3 = submit(api2.port, CAT, headers={"Idempotency-Key": key})
    check("idempotency: the key with its payload through the other replica: the same job, "
          "Idempotent-Replayed", s3 == 202 and d3.get("id") == d1.get("id") and
          h3.get("idempotent-replayed") == "true", "%s %s %s" % (s3, d3.get("id"), d1.get("id")))
    return [a[1] for a, _ in ids if a[1]] + [d1.get("id")] * (d1.get("id") is not None)


def scenario_redis_outage(redis, apis, workers, mid_options, mid_expected):
    """6. redis-server stopped with jobs queued, started again on its AOF."""
    api = apis[0]
    ids = []
    count = 4 if QUICK else 6
    for _ in range(count):
        status, _, doc = submit(api.port, LONG_MESH, mid_options)
        if status == 202:
            ids.append(doc["id"])
    check("outage: %d jobs accepted" % count, len(ids) == count, str(len(ids)))
    queued = [i for i in ids if (job_doc(api.port, i) or {}).get("status") == "queued"]
    check("outage: some are still queued when redis-server stops (%d)" % len(queued), queued)
    t_down = time.time()
    check("outage: redis-server stopped with SIGTERM", redis.stop())
    everyone = [s for s in SERVERS if s.name not in KILLED]
    ready = wait_readyz(everyone, 503, 15 * SLOW)
    check("outage: /readyz is 503 on every replica (%.1f s after the stop)"
          % (time.time() - t_down),
          all(v == 503 for v in ready.values()), str(ready))
    status, hdrs, doc = submit(api.port, CAT)
    check("outage: a submission is 503 with Retry-After", status == 503 and "retry-after" in hdrs,
          "%s %s %s" % (status, hdrs.get("retry-after"), doc))
    up = metric(api.port, "unfold_redis_up")
    check("outage: unfold_redis_up 0 on %s" % api.name, up == 0, str(up))
    health = {s.name: status_of(s.port, "/healthz") for s in everyone}
    check("outage: /healthz still 200 on every replica", all(v == 200 for v in health.values()),
          str(health))
    time.sleep(2.0)
    dead = [s.name for s in everyone if not s.alive()]
    check("outage: no replica died while redis-server was down (%.1f s)" % (time.time() - t_down),
          not dead, str(dead))
    check("outage: redis-server started again on its AOF", redis.start())
    t_up = time.time()
    ready = wait_readyz(everyone, 200, 30 * SLOW)
    check("outage: /readyz 200 on every replica again (%.1f s after the restart)"
          % (time.time() - t_up), all(v == 200 for v in ready.values()), str(ready))
    # Everyone reconnected: the first request to each api replica once its /readyz is 200
    # again (no retry) is a submission.
    after = [submit(a.port, CAT)[::2] for a in apis]
    docs = wait_all_final(api.port, ids, 60 * SLOW)
    bad = ["%s: %s" % (i, d and (d["status"], (d.get("error") or {}).get("type")))
           for i, d in docs.items() if not d or d["status"] != "succeeded"]
    check("outage: every job accepted before the outage succeeded (%.1f s after the restart)"
          % (time.time() - t_up), not bad, "; ".join(bad))
    print("# attempts of the jobs caught by the outage: %s"
          % [d and d.get("attempts") for d in docs.values()], flush=True)
    same = sum(1 for i in ids if docs.get(i) and docs[i]["status"] == "succeeded" and
               result(api.port, i) == mid_expected)
    check("outage: their results are the CLI's bytes (%d of %d)" % (same, len(ids)),
          same == len(ids))
    for a, (status, doc) in zip(apis, after):
        d = wait_final(a.port, doc.get("id", "none"), 30 * SLOW) if status == 202 else None
        check("outage: the first request to %s once it is ready again, a submission, is 202 and "
              "the job succeeds" % a.name, d and d["status"] == "succeeded",
              "%s %s" % (status, d["status"] if d else json.dumps(doc)[:300]))
    return ids


def scenario_worker_lost(redis, long_options, long_s):
    """7. --max-attempts 1: a job whose workers keep dying fails as worker-lost (its own prefix:
    the replicas above do not see it)."""
    prefix = PREFIX + "-lost"
    api = Server("api-lost", "api", redis, prefix=prefix, max_attempts=1)
    status, _, doc = submit(api.port, LONG_MESH, long_options)
    job_id = doc.get("id")
    check("worker lost: job accepted", status == 202 and job_id, str(status))
    if not job_id:
        return
    kills, d = 0, None
    for k in range(4):
        w = Server("worker-lost-%d" % k, "worker", redis, prefix=prefix, max_attempts=1)
        deadline = time.time() + (3 * CLAIM_TIMEOUT_S + 10) * SLOW
        busy = False
        while time.time() < deadline:
            d = job_doc(api.port, job_id)
            if d and d["status"] in FINAL:
                break
            if (metric(w.port, "unfold_workers_busy") or 0) >= 1:
                busy = True
                break
            time.sleep(0.1)
        if not busy:
            w.proc.terminate()
            w.proc.wait(15)
            KILLED.add(w.name)
            break
        time.sleep(min(1.0, long_s / 4))
        w.kill()
        kills += 1
    d = wait_final(api.port, job_id, 5) if not (d and d["status"] in FINAL) else d
    err = (d or {}).get("error") or {}
    # --max-attempts 1: one run; its worker lost, the next worker to take it fails it.
    check("worker lost: after %d lost worker(s) the job failed worker-lost (--max-attempts 1)"
          % kills, d and d["status"] == "failed" and
          str(err.get("type", "")).endswith("worker-lost") and kills == 1, json.dumps(d)[:400])
    check("worker lost: attempts %s (the one run that was started)" % (d and d.get("attempts")),
          d and d.get("attempts") == 1)
    api.proc.terminate()
    api.proc.wait(15)
    KILLED.add(api.name)


def scenario_retention(redis):
    """8. The kept-jobs cap and the result TTL hold across replicas: two api replicas, one
    worker, --max-jobs-kept 3 and --result-ttl-s 2 on all (their own prefix)."""
    prefix = PREFIX + "-keep"
    limits = ("--max-jobs-kept", "3", "--result-ttl-s", "2")
    api1 = Server("api-keep-1", "api", redis, *limits, prefix=prefix)
    api2 = Server("api-keep-2", "api", redis, *limits, prefix=prefix)
    worker = Server("worker-keep", "worker", redis, *limits, prefix=prefix)
    ids = []
    for i in range(6):
        status, _, doc = submit((api1 if i % 2 else api2).port, CAT)
        if status == 202:
            ids.append(doc["id"])
    check("retention: 6 jobs accepted through two api replicas", len(ids) == 6, str(ids))
    most = 0
    deadline = time.time() + 30 * SLOW
    finished = 0
    while time.time() < deadline:
        _, _, body = http(api1.port, "GET", "/v1/jobs?limit=100")
        try:
            jobs = json.loads(body)["jobs"]
        except (ValueError, KeyError):
            jobs = []
        final = [j for j in jobs if j["status"] in FINAL]
        most = max(most, len(final))
        finished = sum(1 for i in ids if job_doc(api2.port, i) is None or
                       (job_doc(api2.port, i) or {}).get("status") in FINAL)
        if finished == len(ids):
            break
        time.sleep(0.1)
    check("retention: every job finished or was evicted", finished == len(ids))
    _, _, body = http(api2.port, "GET", "/v1/jobs?limit=100")
    left = [j["id"] for j in json.loads(body).get("jobs", [])]
    check("retention: --max-jobs-kept 3: at most 3 finished jobs listed at any poll (most %d)"
          % most, most <= 3)
    check("retention: the newest jobs are the ones kept (%d left)" % len(left),
          0 < len(left) <= 3 and set(left) <= set(ids[-3:]), str(left))
    # The TTL: 2 s after finishing, every job is gone from every replica.
    deadline = time.time() + 10 * SLOW
    gone = False
    while time.time() < deadline:
        if all(status_of(a.port, "/v1/jobs/" + i) == 404 for a in (api1, api2) for i in ids):
            gone = True
            break
        time.sleep(0.2)
    check("retention: --result-ttl-s 2: every job 404 on both replicas afterwards", gone)
    for srv in (api1, api2, worker):
        srv.proc.terminate()
        srv.proc.wait(15)
        KILLED.add(srv.name)


# ------------------------------------------------------------------------- main
def main():
    started = time.time()
    for path, what in ((BIN, "unfold-server"), (CLI, "the unfold CLI")):
        if not os.access(path, os.X_OK):
            print("FAIL - %s not found: %s" % (what, path))
            return 1
    if not REDIS_BIN or not os.access(REDIS_BIN, os.X_OK):
        print("FAIL - redis-server not found (%s); Debian: apt-get install redis-server (CI "
              "installs it: a missing one fails the test under CI=true)" % REDIS_BIN)
        return 1
    redis = Redis()
    if not redis.start():
        print("FAIL - redis-server did not start: " +
              open(os.path.join(WORK, "redis-0.log")).read())
        return 1
    print("# redis-server on 127.0.0.1:%d, prefix %s, %s" % (redis.port, PREFIX, WORK), flush=True)
    # The long job: L-BFGS on maze.obj to a fixed iteration count, calibrated on the CLI so that
    # it lasts a few seconds whatever the build (the kill lands mid-run, the rerun ends soon).
    # A probe and a first guess fit the time per iteration; up to three more runs while the job
    # is shorter than 85 % or longer than 160 % of the target (the last run's bytes are the
    # reference).
    probe = 100
    _, probe_s = cli(LONG_MESH, lbfgs(probe), "obj")
    # The kill lands 3 s in, past the claim timeout, in every build. Under the sanitizers the job
    # is cat_head's, whose calibration beside the mixed jobs can read twice the job's own time
    # (a 7.8 s estimate that ran in under 3.9 s): a longer target there.
    target = 10.0 if QUICK else 6.0
    refs = {}

    def references():
        iterations = int(min(100000, max(probe * 2, probe * target / max(probe_s, 0.05))))
        for _ in range(4):
            out, took = cli(LONG_MESH, lbfgs(iterations), "obj")
            refs["long"], refs["iterations"] = (out, took), iterations
            if 0.85 * target <= took <= 1.6 * target or iterations >= 100000:
                break
            per = max(1e-5, (took - probe_s) / max(1, iterations - probe))
            iterations = int(min(100000, max(probe * 2, iterations + (target - took) / per)))
        refs["mid_options"] = lbfgs(max(probe, refs["iterations"] // 4))
        refs["mid"] = cli(LONG_MESH, refs["mid_options"], "obj")
    ref_thread = threading.Thread(target=references, daemon=True)
    ref_thread.start()
    try:
        api = Server("api-a", "api", redis, "--queue", "200")
        w1 = Server("worker-1", "worker", redis)
        w2 = Server("worker-2", "worker", redis)
        workers = [w1, w2]
        # The roles and the Redis metrics.
        check("roles: a worker replica answers /healthz, /readyz, /metrics",
              [status_of(w1.port, p) for p in ("/healthz", "/readyz", "/metrics")] == [200] * 3)
        check("roles: a worker replica does not serve the API (404)",
              status_of(w1.port, "/v1/jobs") == 404 and
              http(w1.port, "POST", "/v1/jobs", b"x", {"Content-Type": "model/obj"})[0] == 404)
        check("roles: the api replica is ready", status_of(api.port, "/readyz") == 200)
        for s in (api, w1):
            m = metrics(s.port)
            names = ["unfold_redis_up", "unfold_redis_queue_length", "unfold_redis_pending",
                     "unfold_redis_reclaimed_total", "unfold_redis_attempts_total",
                     "unfold_redis_rtt_seconds"]
            missing = [n for n in names if not any(k == n or k.startswith(n + "{") for k in m)]
            check("metrics (%s): the unfold_redis_* metrics" % s.name, not missing, str(missing))
            check("metrics (%s): unfold_redis_up 1" % s.name, m.get("unfold_redis_up") == 1)

        expected = {}
        jobs = scenario_mixed(api, expected)
        ref_thread.join(600)
        if "long" not in refs or "mid" not in refs:
            raise SystemExit("the CLI did not compute the long job's reference")
        long_ref, long_s = refs["long"]
        iterations = refs["iterations"]
        long_options, mid_options = lbfgs(iterations), refs["mid_options"]
        expected[(LONG_MESH, long_options)] = long_ref
        print("# long job: %d L-BFGS iterations, %.1f s in the CLI" % (iterations, long_s),
              flush=True)
        long_id = scenario_worker_killed(api, workers, long_options, long_ref, long_s)
        if long_id:
            jobs[long_id] = (LONG_MESH, long_options)
        workers = [w for w in workers if w.alive()] + [Server("worker-3", "worker", redis)]
        api = scenario_api_killed(redis, api, jobs, expected)
        api_c = Server("api-c", "api", redis, "--queue", "200")
        scenario_cancel_and_events(api, api_c, workers, expected)
        scenario_idempotency(api, api_c)
        scenario_redis_outage(redis, [api, api_c], workers, mid_options, refs["mid"][0])
        scenario_worker_lost(redis, long_options, long_s)
        scenario_retention(redis)
        # Nothing died but what was killed on purpose.
        dead = ["%s (rc %s)" % (s.name, s.proc.poll()) for s in SERVERS
                if s.name not in KILLED and not s.alive()]
        check("every unfold-server not killed on purpose is alive (%d replicas)"
              % len([s for s in SERVERS if s.name not in KILLED]), not dead, ", ".join(dead))
        check("redis-server alive", redis.proc.poll() is None)
        # Not a check (the spec does not forbid it), a note: jobs whose final state was written
        # by more than one worker (a claim that ran out while Redis was away: the job ran again).
        finished = {}
        for srv in SERVERS:
            for line in open(srv.log, errors="replace"):
                if '"msg":"job finished"' in line:
                    try:
                        e = json.loads(line)
                    except ValueError:
                        continue
                    finished.setdefault(e.get("job"), []).append(
                        "%s attempt %s %s" % (srv.name, e.get("attempt", e.get("attempts")),
                                              e.get("status")))
        twice = {k: v for k, v in finished.items() if len(v) > 1}
        if twice:
            print("# note: %d job(s) finished more than once: %s" % (len(twice), "; ".join(
                "%s: %s" % (k, ", ".join(v)) for k, v in sorted(twice.items()))), flush=True)
    finally:
        if FAILURES:
            for s in SERVERS:
                print("# --- last lines of %s (%s, %s), requests left out:"
                      % (s.name, s.role, s.log))
                try:
                    lines = [x for x in open(s.log).read().splitlines()
                             if '"msg":"request"' not in x]
                    for line in lines[-12:]:
                        print("#   " + line)
                except OSError:
                    pass
        kill_all()
    print("# redis suite: %.0f s%s; %d passed, %d failed" % (
        time.time() - started, " (quick)" if QUICK else "", PASSES[0], len(FAILURES)))
    if not FAILURES:
        shutil.rmtree(WORK, ignore_errors=True)
    else:
        print("# logs kept in " + WORK)
    return 1 if FAILURES else 0


PREFIX = "unfold-test-%d-%08x" % (os.getpid(), random.getrandbits(32))

if __name__ == "__main__":
    sys.exit(main())

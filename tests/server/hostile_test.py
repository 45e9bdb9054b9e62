#!/usr/bin/env python3
"""Hostile-client suite for unfold-server (issue 16): the real binary on loopback, raw sockets.

  hostile_test.py SERVER_BIN MESH_DIR [--quick]

Each case reproduces a defect measured on 4f0ae5f and checks its fix: token bypass by path
spelling, JSON nesting bombs, the voxel surfel bomb, stages that ignored the job timeout, slow
clients (slowloris headers and trickled bodies) starving everyone, disconnecting synchronous
clients, oversized and ambiguous requests (smuggling), random and mutated bodies for every input
format through both endpoints, the kept-jobs cap between janitor passes, job ids, and the job
memory budget.

--quick (or UNFOLD_SMALL_TESTS=1, the sanitizer phase) runs a small subset with fewer
connections and bodies and no timing thresholds. Every loop has a count and a deadline, every
socket a timeout; only loopback addresses are used (the slow clients come from 127.0.0.2 and up,
the healthy client from 127.0.0.1). Servers are killed on exit.
"""
import json
import os
import random
import re
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time

from checks import FAILURES, PASSES, check, fail, multipart, ok, read, wait_listening  # noqa: E402  (beside this file)

BIN = sys.argv[1]
MESHES = sys.argv[2]
QUICK = "--quick" in sys.argv or os.environ.get("UNFOLD_SMALL_TESTS") == "1"
WORK = tempfile.mkdtemp(prefix="unfold-hostile-")
SERVERS = []
CAT = os.path.join(MESHES, "disk", "cat_head.obj")
MAZE = os.path.join(MESHES, "disk", "maze.obj")
SLOW_OPTIONS = '{"solver": {"algorithm": "lbfgs", "max_iterations": 100000, "tolerance": 1e-15}}'


class Server:
    def __init__(self, *args):
        self.log = os.path.join(WORK, "server-%d.log" % len(SERVERS))
        self.proc = subprocess.Popen([BIN, "--port", "0", *args], stdout=open(self.log, "w"),
                                     stderr=subprocess.STDOUT)
        SERVERS.append(self)
        self.port = wait_listening(self.proc, self.log, 20)
        if self.port is None:
            print(open(self.log).read())
            raise SystemExit("server did not start")

    def alive(self):
        return self.proc.poll() is None

    def peak_rss_mb(self):
        with open("/proc/%d/status" % self.proc.pid) as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
        return -1

    def stop(self):
        if self.alive():
            self.proc.terminate()
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()


def raw(port, data, source="127.0.0.1", timeout=20.0, shut=True):
    """Sends bytes as they are (no normalisation of the path) and reads until the server closes
    or the timeout; returns (status or None, the whole response bytes)."""
    s = socket.socket()
    s.settimeout(timeout)
    s.bind((source, 0))
    s.connect(("127.0.0.1", port))
    try:
        try:
            s.sendall(data)
            if shut:
                s.shutdown(socket.SHUT_WR)
        except OSError:
            pass  # the server answered and closed before taking everything: read its answer
        chunks = []
        deadline = time.time() + timeout
        while time.time() < deadline:
            try:
                b = s.recv(65536)
            except socket.timeout:
                break
            except ConnectionResetError:
                break
            if not b:
                break
            chunks.append(b)
        out = b"".join(chunks)
    finally:
        s.close()
    m = re.match(rb"HTTP/1\.[01] (\d{3})", out)
    return (int(m.group(1)) if m else None), out


def body_of(response):
    return response.split(b"\r\n\r\n", 1)[1] if b"\r\n\r\n" in response else b""


def request(port, method, path, body=b"", headers=None, source="127.0.0.1", timeout=30.0):
    h = {"Host": "127.0.0.1", "Connection": "close"}
    h.update(headers or {})
    if body or method in ("POST", "PUT"):
        h["Content-Length"] = str(len(body))
    head = "%s %s HTTP/1.1\r\n" % (method, path) + "".join("%s: %s\r\n" % kv for kv in h.items())
    # No half-close: the server takes a client that shuts its sending side as gone.
    return raw(port, head.encode() + b"\r\n" + body, source=source, timeout=timeout, shut=False)


def submit(port, mesh_bytes, filename, options=None, path="/v1/jobs", headers=None, timeout=60.0):
    fields = [("mesh", filename, mesh_bytes)]
    if options is not None:
        fields.append(("options", None, options.encode() if isinstance(options, str) else options))
    ctype, body = multipart(fields)
    h = {"Content-Type": ctype}
    h.update(headers or {})
    return request(port, "POST", path, body, h, timeout=timeout)


def job_doc(port, job_id, headers=None):
    status, resp = request(port, "GET", "/v1/jobs/" + job_id, headers=headers)
    return json.loads(body_of(resp)) if status == 200 else None


def wait_final(port, job_id, seconds, headers=None):
    deadline = time.time() + seconds
    doc = None
    while time.time() < deadline:
        doc = job_doc(port, job_id, headers)
        if doc is None or doc["status"] in ("succeeded", "failed", "canceled"):
            return doc
        time.sleep(0.05)
    return doc


def metric(port, name):
    status, resp = request(port, "GET", "/metrics")
    for line in body_of(resp).decode().splitlines():
        if line.startswith(name + " ") or line.startswith(name + "{"):
            if line.startswith(name + " "):
                return float(line.split()[-1])
    return None


def metric_line(port, prefix):
    status, resp = request(port, "GET", "/metrics")
    for line in body_of(resp).decode().splitlines():
        if line.startswith(prefix):
            return float(line.split()[-1])
    return 0.0


def seconds(a, b):
    """Seconds between two RFC 3339 times of the job document."""
    from datetime import datetime
    fa = datetime.fromisoformat(a.replace("Z", "+00:00"))
    fb = datetime.fromisoformat(b.replace("Z", "+00:00"))
    return (fb - fa).total_seconds()


# ------------------------------------------------------------------------- 1. token bypass
def test_token_spellings():
    srv = Server("--workers", "1", "--token", "secret")
    auth = {"Authorization": "Bearer secret"}
    status, resp = submit(srv.port, read(CAT), "cat_head.obj", headers=auth)
    check("token: submit with the token is 202", status == 202, str(status))
    job_id = json.loads(body_of(resp))["id"]
    wait_final(srv.port, job_id, 30, auth)
    spellings = [
        ("GET", "//v1/jobs"), ("GET", "///v1/jobs"), ("GET", "/./v1/jobs"), ("GET", "/v1//jobs"),
        ("GET", "/v1/./jobs"), ("GET", "/v1/jobs/"), ("GET", "/v1/jobs/%s/../%s" % (job_id, job_id)),
        ("GET", "/v1%2Fjobs"), ("GET", "/v1%2fjobs"), ("GET", "%2Fv1/jobs"), ("GET", "/V1/jobs"),
        ("GET", "/V1/JOBS"), ("GET", "//v1/jobs/%s/result" % job_id),
        ("GET", "//v1/jobs/%s" % job_id), ("GET", "/v1//jobs//%s//result" % job_id),
        ("GET", "/v1/jobs/%s/result/" % job_id), ("GET", "/%76%31/jobs"),
        ("GET", "//v1/capabilities"), ("GET", "/v1/jobs?x=//"), ("HEAD", "//v1/jobs"),
        ("DELETE", "//v1/jobs/%s" % job_id), ("DELETE", "/v1//jobs/%s" % job_id),
        ("DELETE", "/v1/jobs//%s" % job_id), ("DELETE", "/v1/jobs/%s/" % job_id),
        ("POST", "//v1/jobs"), ("POST", "//v1/parameterize"),
    ]
    leaked = []
    for method, path in spellings:
        status, resp = request(srv.port, method, path)
        if status not in (401, 404, 405, 400):
            leaked.append("%s %s -> %s" % (method, path, status))
    check("token: no path spelling reaches a /v1 handler without the token (%d spellings)"
          % len(spellings), not leaked, "; ".join(leaked))
    # The same spellings with the token either work as the canonical path or are 404.
    status, _ = request(srv.port, "GET", "//v1/jobs", headers=auth)
    check("token: //v1/jobs with the token answers like /v1/jobs or 404", status in (200, 404),
          str(status))
    doc = job_doc(srv.port, job_id, auth)
    check("token: the job survived the DELETE spellings", doc is not None and
          doc["status"] == "succeeded")
    status, _ = request(srv.port, "GET", "/healthz")
    check("token: /healthz needs no token", status == 200, str(status))
    srv.stop()


# ------------------------------------------------------------------------- 2. JSON depth
def test_json_depth(srv):
    for depth in ([100000] if QUICK else [100000, 10000000]):
        options = b'{"a":' * depth + b"1" + b"}" * depth
        t0 = time.time()
        status, resp = submit(srv.port, read(CAT), "cat_head.obj", options=options, timeout=60)
        took = time.time() - t0
        doc = json.loads(body_of(resp) or b"{}")
        check("json depth %d: 422 naming the limit" % depth,
              status == 422 and "64" in doc.get("detail", ""), "%s %s" % (status, doc))
        if not QUICK:
            check("json depth %d: answered in %.1f s (< 10 s)" % (depth, took), took < 10)
        check("json depth %d: server alive" % depth, srv.alive())
    # Arrays too, and the ?options= query.
    options = b"[" * 200000 + b"]" * 200000
    status, _ = submit(srv.port, read(CAT), "cat_head.obj", options=options)
    check("json depth (arrays): 422", status == 422, str(status))
    deep_query = "%7B%22a%22%3A" * 100 + "1" + "%7D" * 100
    ctype, body = multipart([("mesh", "cat_head.obj", read(CAT))])
    status, _ = request(srv.port, "POST", "/v1/jobs?options=" + deep_query, body,
                        {"Content-Type": ctype})
    check("json depth (?options= query): 422", status == 422, str(status))
    # A .gltf whose JSON nests 100,000 levels.
    gltf = b'{"asset":{"version":"2.0"},"extras":' + b"[" * 100000 + b"]" * 100000 + b"}"
    status, _ = submit(srv.port, gltf, "deep.gltf")
    check("json depth (.gltf JSON): 4xx", status is not None and 400 <= status < 500, str(status))
    check("json depth: server alive after all", srv.alive())


# ------------------------------------------------------------------------- 3. voxel bomb
def vox_bytes(size, voxels):
    """A MagicaVoxel file: one SIZE + XYZI model."""
    def chunk(cid, content, children=b""):
        return cid + struct.pack("<ii", len(content), len(children)) + content + children
    xyzi = struct.pack("<i", len(voxels)) + b"".join(struct.pack("<BBBB", x, y, z, 1)
                                                     for x, y, z in voxels)
    children = chunk(b"SIZE", struct.pack("<iii", *size)) + chunk(b"XYZI", xyzi)
    return b"VOX " + struct.pack("<i", 150) + chunk(b"MAIN", b"", children)


def test_voxel_bomb():
    # Quick: a smaller bomb against a smaller face limit.
    srv = Server("--workers", "1", *([] if not QUICK else ["--max-faces", "100000"]))
    step = 2
    n = 256 if not QUICK else 96
    # Isolated voxels: every other cell along each axis; six surfels each.
    coords = [(x, y, z) for z in range(0, n, step) for y in range(0, n, step) for x in range(0, n, step)]
    vox = vox_bytes((n, n, n), coords)
    t0 = time.time()
    status, resp = request(srv.port, "POST", "/v1/jobs", vox, {"Content-Type": "model/vnd.magicavoxel"},
                           timeout=120)
    took = time.time() - t0
    doc = json.loads(body_of(resp) or b"{}")
    check("voxel bomb (%d voxels, %d surfels, %.1f MB): 413 too-many-faces"
          % (len(coords), 6 * len(coords), len(vox) / 1e6),
          status == 413 and "too-many-faces" in doc.get("type", ""), "%s %s" % (status, doc))
    rss = srv.peak_rss_mb()
    if not QUICK:
        check("voxel bomb: refused in %.2f s (< 5 s)" % took, took < 5)
        check("voxel bomb: server peak RSS %.0f MB (< 1500 MB)" % rss, rss < 1500)
    check("voxel bomb: server alive", srv.alive())
    srv.stop()


# ------------------------------------------------------------------------- 5. timeouts, cancel
def test_packing_resolution():
    cat_vox = os.path.join(MESHES, "voxel", "robot.vox")
    options = '{"packing":{"resolution":16384,"padding":64}}'
    srv = Server("--workers", "1", "--job-timeout-s", "2")
    status, resp = submit(srv.port, read(cat_vox), "robot.vox", options=options)
    check("packing 16384: accepted under the default budget", status == 202, str(status))
    if status == 202:
        job_id = json.loads(body_of(resp))["id"]
        doc = wait_final(srv.port, job_id, 60)
        check("packing 16384 with --job-timeout-s 2: the job timed out",
              doc is not None and doc["status"] == "failed" and
              doc["error"]["type"].endswith("job-timeout"), json.dumps(doc)[:300])
        if doc and doc.get("started_at") and doc.get("finished_at"):
            run = seconds(doc["started_at"], doc["finished_at"])
            if not QUICK:
                check("packing 16384: timeout honoured within 1 s (ran %.2f s)" % run, run < 3.0)
    srv.stop()
    # DELETE while it runs frees the worker within a second.
    srv = Server("--workers", "1")
    status, resp = submit(srv.port, read(cat_vox), "robot.vox", options=options)
    if status == 202:
        job_id = json.loads(body_of(resp))["id"]
        deadline = time.time() + 20
        while time.time() < deadline and job_doc(srv.port, job_id)["status"] != "running":
            time.sleep(0.05)
        time.sleep(1.0)
        t0 = time.time()
        request(srv.port, "DELETE", "/v1/jobs/" + job_id)
        doc = wait_final(srv.port, job_id, 60)
        took = time.time() - t0
        check("packing 16384: DELETE cancels the running job",
              doc is not None and doc["status"] == "canceled", str(doc and doc["status"]))
        if not QUICK:
            check("packing 16384: DELETE took effect in %.2f s (< 1.5 s)" % took, took < 1.5)
    srv.stop()
    # A texture alone over the budget is refused before any work.
    srv = Server("--workers", "1", "--max-job-memory-mb", "1024")
    status, resp = submit(srv.port, read(cat_vox), "robot.vox", options=options)
    doc = json.loads(body_of(resp) or b"{}")
    check("packing 16384 over a 1 GiB budget: 422 naming packing.resolution",
          status == 422 and doc.get("key") == "packing.resolution", "%s %s" % (status, doc))
    srv.stop()


def test_sync_disconnect():
    srv = Server("--workers", "1")
    ctype, body = multipart([("mesh", "maze.obj", read(MAZE)), ("options", None, SLOW_OPTIONS.encode())])
    head = ("POST /v1/parameterize HTTP/1.1\r\nHost: x\r\nContent-Type: %s\r\nContent-Length: %d\r\n\r\n"
            % (ctype, len(body))).encode()
    s = socket.create_connection(("127.0.0.1", srv.port), timeout=10)
    s.sendall(head + body)
    deadline = time.time() + 20
    while time.time() < deadline and metric(srv.port, "unfold_workers_busy") != 1:
        time.sleep(0.05)
    check("sync disconnect: the job runs", metric(srv.port, "unfold_workers_busy") == 1)
    time.sleep(0.5)
    s.close()
    t0 = time.time()
    while time.time() < t0 + 10 and metric(srv.port, "unfold_workers_busy") != 0:
        time.sleep(0.05)
    took = time.time() - t0
    check("sync disconnect: the worker is free again (%.2f s)" % took,
          metric(srv.port, "unfold_workers_busy") == 0)
    if not QUICK:
        check("sync disconnect: within 1.5 s", took < 1.5)
    check("sync disconnect: counted as canceled",
          metric_line(srv.port, 'unfold_jobs_finished_total{status="canceled"}') >= 1)
    srv.stop()


# ------------------------------------------------------------------------- 4. slow clients
class SlowClients:
    """Connections that hold the server: request line, then one header byte every `period`
    (slowloris), or a 50 MB body announced and 3 bytes sent every `period`. When the server
    closes one, it is opened again, for as long as the attack runs."""

    def __init__(self, port, headers, bodies, first_source=2, per_source=5, period=2.0):
        self.port, self.period = port, period
        self.stop = threading.Event()
        self.threads = []
        self.closed_by_server = 0
        self.lock = threading.Lock()
        n = 0
        for kind, count in (("header", headers), ("body", bodies)):
            for i in range(count):
                source = "127.0.0.%d" % (first_source + n // per_source)
                n += 1
                t = threading.Thread(target=self.run, args=(kind, source), daemon=True)
                self.threads.append(t)

    def start(self):
        for t in self.threads:
            t.start()
        return self

    def run(self, kind, source):
        while not self.stop.is_set():
            try:
                s = socket.socket()
                s.settimeout(5)
                s.bind((source, 0))
                s.connect(("127.0.0.1", self.port))
                if kind == "header":
                    s.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\n")
                else:
                    s.sendall(b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\n"
                              b"Content-Length: 52428800\r\n\r\n")
                while not self.stop.wait(self.period):
                    s.sendall(b"X-a: b\r\n"[:1] if kind == "header" else b"v 0")
            except OSError:
                with self.lock:
                    self.closed_by_server += 1
            finally:
                try:
                    s.close()
                except Exception:
                    pass
            self.stop.wait(0.2)

    def end(self):
        self.stop.set()
        for t in self.threads:
            t.join(10)


def test_slow_clients():
    srv = Server("--workers", "2", "--max-connections-per-client", "32")
    headers, bodies, run_for = (200, 40, 24.0) if not QUICK else (20, 4, 4.0)
    attack = SlowClients(srv.port, headers, bodies).start()
    time.sleep(1.5)
    worst_health, worst_job, failures, samples = 0.0, 0.0, 0, 0
    deadline = time.time() + run_for
    cat = read(CAT)
    while time.time() < deadline:
        t0 = time.time()
        status, _ = request(srv.port, "GET", "/healthz", timeout=10)
        worst_health = max(worst_health, time.time() - t0)
        failures += status != 200
        t0 = time.time()
        status, _ = request(srv.port, "POST", "/v1/parameterize", cat, {"Content-Type": "model/obj"},
                            timeout=10)
        worst_job = max(worst_job, time.time() - t0)
        failures += status != 200
        samples += 1
        time.sleep(0.3)
    waiting = metric(srv.port, "unfold_http_connections_waiting")
    attack.end()
    check("slow clients (%d slow-header + %d slow-body connections, %d samples): every "
          "healthy request answered" % (headers, bodies, samples), failures == 0 and samples > 0,
          "%d failed" % failures)
    if not QUICK:
        check("slow clients: /healthz worst %.3f s (< 1 s)" % worst_health, worst_health < 1.0)
        check("slow clients: small synchronous job worst %.3f s (< 1 s)" % worst_job, worst_job < 1.0)
        check("slow clients: the server cut the slow connections (%d reconnects)"
              % attack.closed_by_server, attack.closed_by_server >= headers)
        check("slow clients: slow headers held without threads (%s waiting)" % waiting,
              waiting is not None and waiting >= headers // 2)
    timed_out = metric_line(srv.port, 'unfold_http_connections_refused_total{reason="header_timeout"}')
    slow = metric_line(srv.port, 'unfold_http_connections_refused_total{reason="slow_body"}')
    if not QUICK:
        check("slow clients: header timeouts (%d) and slow bodies (%d) counted" % (timed_out, slow),
              timed_out > 0 and slow > 0)
    check("slow clients: server alive", srv.alive())
    # One address gets at most --max-connections-per-client connections.
    held = []
    refused = 0
    for _ in range(40):
        s = socket.socket()
        s.settimeout(5)
        s.bind(("127.0.0.200", 0))
        s.connect(("127.0.0.1", srv.port))
        held.append(s)
    # The refusals arrive as the accept loop gets to each connection: wait for them (5 s at
    # most, a loaded machine), then a little longer to see that no more than 8 come.
    for s in held:
        s.setblocking(False)
    answered = set()
    deadline, settle = time.time() + 5, None
    while time.time() < deadline and (settle is None or time.time() < settle):
        for k, s in enumerate(held):
            if k in answered:
                continue
            try:
                data = s.recv(4096)
                answered.add(k)
                if data.startswith(b"HTTP/1.1 429"):
                    refused += 1
            except BlockingIOError:
                pass
            except OSError:
                answered.add(k)
        if refused >= 8 and settle is None:
            settle = time.time() + 0.5
        time.sleep(0.02)
    status, _ = request(srv.port, "GET", "/healthz", timeout=5)
    for s in held:
        s.close()
    check("per-client cap: 8 of 40 connections from one address refused with 429 (%d)" % refused,
          refused == 8)
    check("per-client cap: other clients still served", status == 200)
    srv.stop()


def test_deadlines():
    """The header deadline and the minimum upload rate, on short settings (quick too)."""
    srv = Server("--workers", "1", "--header-timeout-s", "1", "--body-grace-s", "1")
    def trickle(first, byte, seconds):
        s = socket.socket()
        s.settimeout(0.5)
        s.bind(("127.0.0.3", 0))
        s.connect(("127.0.0.1", srv.port))
        s.sendall(first)
        got, t0 = b"", time.time()
        while time.time() < t0 + seconds:
            try:
                s.sendall(byte)
                data = s.recv(4096)
                if not data:
                    break
                got += data
            except socket.timeout:
                continue
            except OSError:
                break
        s.close()
        return got, time.time() - t0
    got, took = trickle(b"GET /healthz HTTP/1.1\r\nHost: x\r\n", b"X", 6)
    check("header deadline 1 s: a trickled header block gets 408 (after %.1f s)" % took,
          got.startswith(b"HTTP/1.1 408") and took < 4, repr(got[:40]))
    got, took = trickle(b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\n"
                        b"Content-Length: 1000000\r\n\r\n", b"v", 8)
    check("body grace 1 s: a trickled body is cut (after %.1f s)" % took, took < 5)
    status, _ = request(srv.port, "GET", "/healthz")
    check("deadlines: server serves others", status == 200)
    srv.stop()


# ------------------------------------------------------------------------- framing
def test_framing(srv):
    status, _ = raw(srv.port, b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Big: " + b"a" * 20000 + b"\r\n\r\n")
    check("header block of 20 KB: 431", status == 431, str(status))
    many = b"".join(b"X-%d: v\r\n" % i for i in range(150))
    status, _ = raw(srv.port, b"GET /healthz HTTP/1.1\r\nHost: x\r\n" + many + b"\r\n")
    check("150 header fields: 431", status == 431, str(status))
    status, _ = raw(srv.port, b"GET /" + b"a" * 10000 + b" HTTP/1.1\r\nHost: x\r\n\r\n")
    check("10 KB request target: 414", status == 414, str(status))
    # Smuggling: a body framed two ways.
    smuggle = (b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\nContent-Length: 4\r\n"
               b"Transfer-Encoding: chunked\r\n\r\n0\r\n\r\nGET /v1/jobs HTTP/1.1\r\nHost: x\r\n\r\n")
    status, resp = raw(srv.port, smuggle)
    check("Content-Length + Transfer-Encoding: refused", status in (400, 411), str(status))
    check("Content-Length + Transfer-Encoding: no second response",
          resp.count(b"HTTP/1.1 ") == 1, str(resp.count(b"HTTP/1.1 ")))
    dup = (b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\nContent-Length: 3\r\n"
           b"Content-Length: 40\r\n\r\nabc")
    status, _ = raw(srv.port, dup)
    check("duplicate Content-Length: 400", status == 400, str(status))
    chunked = (b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: model/obj\r\n"
               b"Transfer-Encoding: chunked\r\n\r\n5\r\nhello\r\n0\r\n\r\n")
    status, _ = raw(srv.port, chunked)
    check("chunked upload: 411", status == 411, str(status))
    # A body on a GET is not parsed as a second request.
    inner = b"GET /v1/jobs HTTP/1.1\r\nHost: x\r\n\r\n"
    get = b"GET /healthz HTTP/1.1\r\nHost: x\r\nContent-Length: %d\r\n\r\n" % len(inner) + inner
    status, resp = raw(srv.port, get)
    check("GET with a body: one response, the body not parsed as a request",
          status == 200 and resp.count(b"HTTP/1.1 ") == 1, str(resp.count(b"HTTP/1.1 ")))
    # Pipelined keep-alive requests still work.
    two = b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\nGET /readyz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
    status, resp = raw(srv.port, two)
    check("two pipelined requests: two responses", resp.count(b"HTTP/1.1 200") == 2,
          str(resp[:200]))
    check("framing: server alive", srv.alive())


# ------------------------------------------------------------------------- bodies
def mutants(seed_bytes, count, rng, region=None):
    out = []
    lo, hi = region or (0, len(seed_bytes))
    for i in range(count):
        b = bytearray(seed_bytes)
        kind = i % 5
        if kind == 0 and hi > lo:  # one byte
            b[rng.randrange(lo, hi)] = rng.randrange(256)
        elif kind == 1 and hi > lo:  # a few bytes
            for _ in range(rng.randint(2, 16)):
                b[rng.randrange(lo, hi)] = rng.randrange(256)
        elif kind == 2:  # truncated
            b = b[: rng.randrange(max(1, len(b)))]
        elif kind == 3:  # random bytes with the seed's first 16 (its magic)
            b = b[:16] + bytes(rng.randrange(256) for _ in range(rng.randrange(1, 4096)))
        else:  # a spliced copy
            a, c = sorted(rng.randrange(len(b) + 1) for _ in range(2))
            b = b[:a] + b[c:] + b[a:c]
        out.append(bytes(b))
    return out


def draco_region(glb):
    """Byte range of the BIN chunk of a GLB (where a Draco buffer lives)."""
    json_len = struct.unpack_from("<I", glb, 12)[0]
    at = 20 + ((json_len + 3) // 4) * 4
    if at + 8 <= len(glb):
        return at + 8, len(glb)
    return 0, len(glb)


def gltf_embedded(glb_path):
    """The .glb as a .gltf with its BIN chunk as a data URI (one file, for raw bodies)."""
    import base64
    glb = read(glb_path)
    json_len = struct.unpack_from("<I", glb, 12)[0]
    doc = json.loads(glb[20:20 + json_len])
    at = 20 + ((json_len + 3) // 4) * 4
    bin_len = struct.unpack_from("<I", glb, at)[0]
    data = glb[at + 8:at + 8 + bin_len]
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
    return json.dumps(doc).encode()


def test_bodies():
    srv = Server("--workers", "2", "--queue", "4", "--max-faces", "20000", "--job-timeout-s", "5")
    rng = random.Random(16)
    seeds = {
        "obj": ("cat_head.obj", read(CAT), None),
        "off": ("cube.off", read(os.path.join(MESHES, "quad", "cube.off")), None),
        "ply": ("lego.ply", read(os.path.join(MESHES, "disk", "lego.ply")), None),
        "glb": ("Box.glb", read(os.path.join(MESHES, "gltf", "Box", "glTF-Binary", "Box.glb")), None),
        "gltf": ("Box.gltf", gltf_embedded(os.path.join(MESHES, "gltf", "Box", "glTF-Binary", "Box.glb")), None),
        "draco": ("Box_Draco.glb", read(os.path.join(MESHES, "gltf", "Box", "glTF-Draco-Binary",
                                                     "Box_Draco.glb")), "draco"),
        "vox": ("robot.vox", read(os.path.join(MESHES, "voxel", "robot.vox")), None),
    }
    per_format = 1000 if not QUICK else 40
    worst = (0.0, "")
    bad = []
    total = 0
    deadline = time.time() + (600 if not QUICK else 120)
    for name, (filename, data, kind) in seeds.items():
        region = draco_region(data) if kind == "draco" else None
        bodies = mutants(data, per_format - 40, rng, region) + \
            [bytes(rng.randrange(256) for _ in range(rng.randrange(0, 2048))) for _ in range(40)]
        for i, body in enumerate(bodies):
            if time.time() > deadline:
                break
            path = "/v1/jobs" if i % 2 == 0 else "/v1/parameterize"
            t0 = time.time()
            if i % 4 < 2:
                status, resp = submit(srv.port, body, filename, path=path, timeout=30)
            else:
                status, resp = request(srv.port, "POST", path + "?filename=" + filename, body,
                                       {"Content-Type": "application/octet-stream"}, timeout=30)
            took = time.time() - t0
            total += 1
            if took > worst[0]:
                worst = (took, "%s #%d" % (name, i))
            # 504 is the job timeout of a valid (mutated) mesh: an answer, not a failure.
            if status is None or (status >= 500 and status not in (503, 504)):
                bad.append("%s #%d via %s -> %s" % (name, i, path, status))
                with open(os.path.join(WORK, "bad-%s-%d" % (name, i)), "wb") as f:
                    f.write(body)
            if not srv.alive():
                bad.append("server died on %s #%d" % (name, i))
                break
        if not srv.alive():
            break
    check("bodies: %d random and mutated bodies over 7 input formats, both endpoints: no 5xx, no "
          "hang" % total, not bad, "; ".join(bad[:10]))
    if not QUICK:
        check("bodies: slowest answer %.2f s (%s) under 10 s" % worst, worst[0] < 10)
    check("bodies: server alive", srv.alive())
    srv.stop()


# ------------------------------------------------------------------------- 6. smaller ones
def test_eviction_and_ids():
    srv = Server("--workers", "2", "--max-jobs-kept", "3")
    cat = read(CAT)
    ids, worst = [], 0
    for _ in range(12 if not QUICK else 6):
        status, resp = request(srv.port, "POST", "/v1/jobs", cat, {"Content-Type": "model/obj"})
        if status == 202:
            ids.append(json.loads(body_of(resp))["id"])
    deadline = time.time() + 60
    while time.time() < deadline:
        status, resp = request(srv.port, "GET", "/v1/jobs?limit=1000")
        jobs = json.loads(body_of(resp))["jobs"]
        finished = [j for j in jobs if j["status"] in ("succeeded", "failed", "canceled")]
        worst = max(worst, len(finished))
        if len(jobs) == len(finished) and all(
                job_doc(srv.port, i) is None or job_doc(srv.port, i)["status"] != "queued" for i in ids[-1:]):
            break
        time.sleep(0.01)
    check("max-jobs-kept 3: at most 3 finished jobs held at any moment (saw %d)" % worst, worst <= 3)
    check("job ids: 128 random bits as 32 hex digits",
          all(re.fullmatch(r"j[0-9a-f]{32}", i) for i in ids) and len(set(ids)) == len(ids), str(ids[:3]))
    srv.stop()


def test_memory_budget():
    srv = Server("--workers", "1")
    status, resp = request(srv.port, "POST", "/v1/jobs", read(CAT), {"Content-Type": "model/obj"})
    job_id = json.loads(body_of(resp))["id"]
    doc = wait_final(srv.port, job_id, 30)
    mem = doc.get("memory", {}) if doc else {}
    check("memory: the job reports its estimate", mem.get("estimate_bytes", 0) > 0, str(mem))
    if not QUICK:
        check("memory: the job reports the peak its worker counted (%s bytes)" % mem.get("peak_bytes"),
              (mem.get("peak_bytes") or 0) > 0)
        check("memory: the peak is within the estimate",
              (mem.get("peak_bytes") or 0) <= mem.get("estimate_bytes", 0))
        check("memory: /metrics counts job peaks",
              (metric(srv.port, "unfold_job_memory_peak_bytes_count") or 0) >= 1)
    srv.stop()
    srv = Server("--workers", "1", "--max-job-memory-mb", "50")
    status, resp = request(srv.port, "POST", "/v1/jobs", read(MAZE), {"Content-Type": "model/obj"})
    doc = json.loads(body_of(resp) or b"{}")
    check("memory: a job over --max-job-memory-mb is 413 with its estimate",
          status == 413 and doc.get("estimate_bytes", 0) > 50 * 2 ** 20, "%s %s" % (status, doc))
    srv.stop()


def test_shared_server():
    shared = Server("--workers", "2", "--max-upload-mb", "64")
    test_json_depth(shared)
    test_framing(shared)
    shared.stop()


CASES = {
    "token": test_token_spellings, "json_and_framing": test_shared_server,
    "deadlines": test_deadlines, "voxel_bomb": test_voxel_bomb,
    "eviction_and_ids": test_eviction_and_ids, "memory_budget": test_memory_budget,
    "sync_disconnect": test_sync_disconnect, "packing_resolution": test_packing_resolution,
    "slow_clients": test_slow_clients, "bodies": test_bodies,
}


def main():
    started = time.time()
    # --only=a,b runs those cases (scripts/mutation_smoke.sh), with the full thresholds.
    only = [a.split("=", 1)[1].split(",") for a in sys.argv if a.startswith("--only=")]
    names = only[0] if only else list(CASES)
    unknown = [n for n in names if n not in CASES]
    if unknown:
        print("unknown case(s): %s (expected some of %s)" % (", ".join(unknown), ", ".join(CASES)))
        return 2
    try:
        for name in names:
            CASES[name]()
    finally:
        for s in SERVERS:
            if s.proc.poll() is None:
                s.proc.kill()
    print("# hostile suite: %.0f s%s" % (time.time() - started, " (quick)" if QUICK else ""))
    print("%d passed, %d failed" % (PASSES[0], len(FAILURES)))
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())

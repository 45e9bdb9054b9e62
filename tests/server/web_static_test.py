#!/usr/bin/env python3
"""The web page's routes (issue 19, docs/web.md) against the real unfold-server.

    web_static_test.py SERVER_BIN SOURCE_DIR MESH_DIR [--redis-server=PATH]

One server without a token, one with --token: GET / is index.html with every page header
(Content-Security-Policy, nosniff, no-referrer, no-cache, a strong ETag, Vary); If-None-Match
gives 304 with no body; the gzip body gunzips to the identity body; HEAD; every URL of
docs/web.md's table and every file of server/web/ is served (the same bytes, the right type);
every import, `new URL(...)`, `new Worker(...)` target of every served JavaScript file, and every
src / href of index.html, resolves to 200 with the right type; three's addons have no bare
'three' specifier left; /ui/config.json with and without --token; with --token the page answers
without Authorization while /v1 answers 401, and no spelling of a path (`/ui/../v1/...`,
`//v1/...`, percent-encoded dots and slashes) reaches /v1 without the token; unknown /ui/ files
are 404 problems. With redis-server (Debian's): a worker replica answers 404 on the page, and a
job solved across an api and a worker replica lists result.formats. Self-terminating: every
request has a timeout, every wait a deadline, and every process started here is killed on exit.
"""
import gzip
import http.client
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import FAILURES, PASSES, check, fail, multipart, read, wait_listening  # noqa: E402

BIN, SRC, MESHES = sys.argv[1:4]
REDIS_ARG = [a.split("=", 1)[1] for a in sys.argv if a.startswith("--redis-server=")]
REDIS_BIN = REDIS_ARG[0] if REDIS_ARG else shutil.which("redis-server")
WORK = tempfile.mkdtemp(prefix="web_static_")
PROCS = []
TOKEN = "web-static-token"

CSP = ("default-src 'none'; script-src 'self' 'wasm-unsafe-eval'; style-src 'self'; "
       "img-src 'self' blob: data:; connect-src 'self' blob:; worker-src 'self' blob:; base-uri 'none'; "
       "form-action 'none'; frame-ancestors 'none'")
JS = "text/javascript; charset=utf-8"
TYPES = {".html": "text/html; charset=utf-8", ".js": JS, ".css": "text/css; charset=utf-8",
         ".svg": "image/svg+xml", ".json": "application/json", ".wasm": "application/wasm"}
# docs/web.md's table.
TABLE = ["/", "/ui/app.js", "/ui/style.css", "/ui/mesh-worker.js", "/ui/favicon.svg",
         "/ui/config.json", "/ui/options.schema.json", "/ui/three/three.module.js",
         "/ui/three/three.core.js", "/ui/three/addons/controls/OrbitControls.js",
         "/ui/three/addons/loaders/GLTFLoader.js", "/ui/three/addons/loaders/DRACOLoader.js",
         "/ui/three/addons/utils/BufferGeometryUtils.js", "/ui/three/addons/utils/SkeletonUtils.js",
         "/ui/three/draco/draco_wasm_wrapper.js", "/ui/three/draco/draco_decoder.wasm"]
ADDONS = [p for p in TABLE if p.startswith("/ui/three/addons/")]
# DRACOLoader's fallback decoder for browsers without WebAssembly (asm.js): its default URL
# points at it, but it is not served (the page's CSP allows wasm, and every browser it targets
# has WebAssembly).
NOT_SERVED = {"/ui/three/draco/draco_decoder.js"}


class Response:
    def __init__(self, status, headers, body):
        self.status, self.headers, self.body = status, headers, body

    def header(self, name):
        values = [v for k, v in self.headers if k.lower() == name.lower()]
        return values[-1] if values else None

    def count(self, name):
        return sum(1 for k, _ in self.headers if k.lower() == name.lower())


def request(port, method, path, headers=None, body=None):
    """One request on its own connection, the path sent exactly as given."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=20)
    try:
        conn.putrequest(method, path, skip_accept_encoding=True)
        for k, v in (headers or {}).items():
            conn.putheader(k, v)
        if body is not None:
            conn.putheader("Content-Length", str(len(body)))
        conn.endheaders(body)
        r = conn.getresponse()
        return Response(r.status, r.getheaders(), r.read())
    finally:
        conn.close()


def start(name, *args):
    log = os.path.join(WORK, name + ".log")
    proc = subprocess.Popen([BIN, "--port", "0", "--workers", "1", *args],
                            stdout=open(log, "w"), stderr=subprocess.STDOUT)
    PROCS.append(proc)
    port = wait_listening(proc, log, 20)
    if port is None:
        print(open(log).read())
        raise SystemExit("%s did not start" % name)
    return port


def page_headers(name, r):
    check(name + ": Content-Security-Policy", r.header("Content-Security-Policy") == CSP,
          str(r.header("Content-Security-Policy")))
    check(name + ": X-Content-Type-Options nosniff", r.header("X-Content-Type-Options") == "nosniff")
    check(name + ": Referrer-Policy no-referrer", r.header("Referrer-Policy") == "no-referrer")
    check(name + ": Cache-Control no-cache", r.header("Cache-Control") == "no-cache")
    etag = r.header("ETag") or ""
    check(name + ": a strong ETag", re.fullmatch(r'"[0-9a-f]{16,64}"', etag) is not None, etag)
    check(name + ": Vary: Accept-Encoding", "accept-encoding" in (r.header("Vary") or "").lower())


def type_of(path):
    if path == "/":
        return TYPES[".html"]
    if path.endswith("/LICENSE"):
        return "text/plain; charset=utf-8"
    return TYPES.get(os.path.splitext(path)[1])


def strip_comments(js):
    """Lines that are not comments: the examples in three's doc comments (` * @three_import
    import ... from 'three/addons/...'`) are not imports."""
    return "\n".join(line for line in js.splitlines()
                     if not line.lstrip().startswith(("*", "//", "/*")))


IMPORT_RES = [
    re.compile(r"^\s*(?:import|export)\b[^'\"`;]*?\bfrom\s*(['\"])([^'\"]+)\1", re.M),
    re.compile(r"^\s*\}\s*from\s*(['\"])([^'\"]+)\1", re.M),
    re.compile(r"^\s*import\s*(['\"])([^'\"]+)\1", re.M),
    re.compile(r"\bimport\(\s*(['\"])([^'\"]+)\1"),
]
URL_RES = [
    re.compile(r"\bnew\s+URL\(\s*(['\"])([^'\"]+)\1\s*,\s*import\.meta\.url"),
    re.compile(r"\bnew\s+(?:Shared)?Worker\(\s*(['\"])([^'\"]+)\1"),
    re.compile(r"\bimportScripts\(\s*(['\"])([^'\"]+)\1"),
]


def resolve(base, spec):
    """`spec` against the URL path `base`, as a browser does; None for a bare specifier."""
    if spec.startswith("/"):
        return spec
    if not spec.startswith(("./", "../")):
        return None
    parts = base.split("/")[1:-1]
    for seg in spec.split("/"):
        if seg == "..":
            parts = parts[:-1]
        elif seg not in (".", ""):
            parts.append(seg)
    return "/" + "/".join(parts)


def main():
    port = start("open")
    tport = start("token", "--token", TOKEN)
    print("# servers on 127.0.0.1:%d and :%d (--token)" % (port, tport), flush=True)

    # ------------------------------------------------------------------ GET /, 304, gzip, HEAD
    r = request(port, "GET", "/")
    check("GET /: 200", r.status == 200, str(r.status))
    check("GET /: text/html; charset=utf-8", r.header("Content-Type") == TYPES[".html"],
          str(r.header("Content-Type")))
    page_headers("GET /", r)
    check("GET /: no Content-Encoding without Accept-Encoding", r.header("Content-Encoding") is None)
    index = r.body
    check("GET /: index.html's bytes", index == read(os.path.join(SRC, "server/web/index.html")))
    etag = r.header("ETag")
    for inm in [etag, "W/" + etag, '"nope", ' + etag, "*"]:
        n = request(port, "GET", "/", {"If-None-Match": inm})
        check("If-None-Match %s: 304" % inm, n.status == 304, str(n.status))
        check("If-None-Match %s: no body" % inm, n.body == b"", "%d bytes" % len(n.body))
        check("If-None-Match %s: the same ETag" % inm, n.header("ETag") == etag)
    page_headers("304", request(port, "GET", "/", {"If-None-Match": etag}))
    n = request(port, "GET", "/", {"If-None-Match": '"0000000000000000"'})
    check("If-None-Match of another ETag: 200 with the body", n.status == 200 and n.body == index)

    g = request(port, "GET", "/", {"Accept-Encoding": "gzip, deflate, br"})
    check("gzip: Content-Encoding gzip, once", g.header("Content-Encoding") == "gzip" and
          g.count("Content-Encoding") == 1, str([v for k, v in g.headers if k.lower() == "content-encoding"]))
    try:
        plain = gzip.decompress(g.body)
    except OSError as e:
        plain = b"not gzip: %s" % str(e).encode()
    check("gzip: gunzips to the identity body", plain == index)
    check("gzip: smaller", len(g.body) < len(index), "%d vs %d" % (len(g.body), len(index)))
    check("gzip: the identity body's ETag", g.header("ETag") == etag)
    page_headers("GET / (gzip)", g)
    for ae in ["br", "gzip;q=0", "identity", "deflate, br;q=0.5"]:
        i = request(port, "GET", "/", {"Accept-Encoding": ae})
        check("Accept-Encoding %s: identity body" % ae,
              i.body == index and i.header("Content-Encoding") is None,
              "Content-Encoding %s" % i.header("Content-Encoding"))
    for ae in ["GZIP;q=0.5", "*", "x-gzip"]:
        i = request(port, "GET", "/", {"Accept-Encoding": ae})
        check("Accept-Encoding %s: gzip" % ae, i.header("Content-Encoding") == "gzip")

    h = request(port, "HEAD", "/")
    check("HEAD /: 200", h.status == 200, str(h.status))
    check("HEAD /: no body", h.body == b"")
    check("HEAD /: GET's Content-Type and ETag",
          h.header("Content-Type") == TYPES[".html"] and h.header("ETag") == etag)
    check("HEAD /: GET's Content-Length", h.header("Content-Length") == str(len(index)),
          str(h.header("Content-Length")))
    page_headers("HEAD /", h)
    check("POST /: 405", request(port, "POST", "/", body=b"").status == 405)

    # ------------------------------------------------------------------ every asset
    served = {}
    page_files = sorted(f for f in os.listdir(os.path.join(SRC, "server/web"))
                        if os.path.splitext(f)[1] in (".html", ".js", ".css", ".svg"))
    urls = list(TABLE) + ["/ui/three/LICENSE"] + \
        ["/ui/" + f for f in page_files if f != "index.html"]
    for path in dict.fromkeys(urls):
        a = request(port, "GET", path)
        served[path] = a
        check("%s: 200" % path, a.status == 200, str(a.status))
        check("%s: %s" % (path, type_of(path)), a.header("Content-Type") == type_of(path),
              str(a.header("Content-Type")))
        if path != "/ui/config.json":
            check("%s: ETag, and 304 on it" % path,
                  request(port, "GET", path, {"If-None-Match": a.header("ETag") or "-"}).status == 304)
        z = request(port, "GET", path, {"Accept-Encoding": "gzip"})
        body = gzip.decompress(z.body) if z.header("Content-Encoding") == "gzip" else z.body
        check("%s: the gzip answer decodes to the identity body" % path, body == a.body)
    for path in ["/ui/config.json", "/ui/three/draco/draco_decoder.wasm", "/ui/favicon.svg"]:
        page_headers(path, served[path])
    for f in page_files:
        path = "/" if f == "index.html" else "/ui/" + f
        check("%s: server/web/%s's bytes" % (path, f),
              served[path].body == read(os.path.join(SRC, "server/web", f)),
              "the binary embeds the files as they were when it was built: build again")
    three = os.path.join(SRC, "server/web/node_modules/three")
    check("/ui/options.schema.json: proto/schemas' bytes", served["/ui/options.schema.json"].body ==
          read(os.path.join(SRC, "proto/schemas/options.schema.json")))
    check("/ui/three/three.module.js: three's bytes", served["/ui/three/three.module.js"].body ==
          read(os.path.join(three, "build/three.module.js")))
    check("/ui/three/draco/draco_decoder.wasm: three's bytes, a wasm module",
          served["/ui/three/draco/draco_decoder.wasm"].body ==
          read(os.path.join(three, "examples/jsm/libs/draco/gltf/draco_decoder.wasm")) and
          served["/ui/three/draco/draco_decoder.wasm"].body[:4] == b"\0asm")
    check("/ui/three/LICENSE: three's", b"MIT License" in served["/ui/three/LICENSE"].body)

    # Three's addons: the bare specifier rewritten, nothing else changed in their imports.
    for path in ADDONS:
        text = served[path].body.decode()
        code = strip_comments(text)
        check("%s: no bare 'three' specifier" % path,
              re.search(r"""\bfrom\s*['"]three['"]|\bimport\s*\(?\s*['"]three['"]""", code) is None)
        check("%s: imports three from /ui/three/three.module.js" % path,
              "from '/ui/three/three.module.js'" in code)
        original = read(os.path.join(three, "examples/jsm", path[len("/ui/three/addons/"):])).decode()
        check("%s: only the specifiers changed" % path,
              len(text.splitlines()) == len(original.splitlines()))

    # Every import / URL target of every served script, and every src / href of index.html.
    targets = {}  # target -> (where, kind)
    for path, a in served.items():
        if a.header("Content-Type") != JS:
            continue
        code = strip_comments(a.body.decode("utf-8", "replace"))
        for kind, regexes in (("import", IMPORT_RES), ("url", URL_RES)):
            for rx in regexes:
                for m in rx.finditer(code):
                    spec = m.group(2)
                    target = resolve(path, spec)
                    if target is None:
                        fail("%s: bare specifier '%s'" % (path, spec))
                        continue
                    targets.setdefault(target.split("?")[0].split("#")[0], (path, kind))
    for m in re.finditer(r"""\b(?:src|href)\s*=\s*["']([^"']+)["']""", index.decode()):
        ref = m.group(1)
        if ref.startswith("/") and not ref.startswith(("//", "/v1/")):
            targets.setdefault(ref, ("/", "url"))
    check("found the page's imports (app.js's, three's)",
          "/ui/three/three.module.js" in targets and "/ui/three/three.core.js" in targets and
          "/ui/app.js" in targets, str(sorted(targets)))
    for target, (where, kind) in sorted(targets.items()):
        if target in NOT_SERVED:
            print("# %s (from %s): not served by design (the asm.js fallback)" % (target, where))
            continue
        a = served.get(target) or request(port, "GET", target)
        ok = a.status == 200 and (kind != "import" or a.header("Content-Type") == JS)
        check("%s -> %s (%s): 200%s" % (where, target, kind, ", JavaScript" if kind == "import" else ""),
              ok, "%d %s" % (a.status, a.header("Content-Type")))

    # ------------------------------------------------------------------ config.json, 404s
    c = json.loads(served["/ui/config.json"].body)
    caps = json.loads(request(port, "GET", "/v1/capabilities").body)
    check("config.json without --token", c == {"auth": "none", "version": caps["version"], "api": "/v1"},
          str(c))
    for path in ["/ui/nope.js", "/ui/three/nope.js", "/ui/", "/ui", "/index.html", "/ui/three/addons/libs/draco/draco_decoder.wasm"]:
        n = request(port, "GET", path)
        check("%s: 404 problem+json" % path, n.status == 404 and
              n.header("Content-Type") == "application/problem+json" and
              json.loads(n.body or b"{}").get("status") == 404, "%d %s" % (n.status, n.header("Content-Type")))

    # ------------------------------------------------------------------ --token
    for path in ["/", "/ui/app.js", "/ui/config.json", "/ui/three/three.module.js"]:
        t = request(tport, "GET", path)
        check("--token: %s 200 without Authorization" % path, t.status == 200, str(t.status))
    tc = json.loads(request(tport, "GET", "/ui/config.json").body)
    check("config.json with --token: auth bearer", tc == {"auth": "bearer", "version": caps["version"], "api": "/v1"},
          str(tc))
    check("--token: /v1/capabilities 401 without Authorization",
          request(tport, "GET", "/v1/capabilities").status == 401)
    check("--token: /v1/capabilities 200 with it",
          request(tport, "GET", "/v1/capabilities", {"Authorization": "Bearer " + TOKEN}).status == 200)
    for path in ["/ui/../v1/capabilities", "/ui/%2e%2e/v1/capabilities", "/ui/..%2fv1/capabilities",
                 "/ui%2f..%2fv1/capabilities", "//ui/../v1/capabilities", "//v1/capabilities",
                 "/v1//capabilities", "/%2fv1/capabilities", "/ui/./../v1/capabilities",
                 "/./v1/capabilities", "/ui/../v1/jobs"]:
        t = request(tport, "GET", path)
        check("--token: %s does not answer without the token (%d)" % (path, t.status),
              t.status in (401, 404) and b"api_version" not in t.body, str(t.status))
    t = request(tport, "GET", "//ui/app.js")
    check("--token: //ui/app.js is the page file (no token needed, nothing else)",
          t.status == 200 and t.body == served["/ui/app.js"].body, str(t.status))

    # ------------------------------------------------------------------ worker role (Redis)
    if not REDIS_BIN or not os.access(REDIS_BIN, os.X_OK):
        if os.environ.get("CI") == "true":
            fail("redis-server not found (Debian: apt-get install redis-server): the worker "
                 "role's 404 on the page is not checked")
        else:
            print("# redis-server not found: the worker role's 404 and the Redis job's "
                  "result.formats are not checked")
        return
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    rport = s.getsockname()[1]
    s.close()
    rdir = os.path.join(WORK, "redis")
    os.makedirs(rdir)
    redis = subprocess.Popen([REDIS_BIN, "--port", str(rport), "--bind", "127.0.0.1", "--dir", rdir,
                              "--save", "", "--appendonly", "no", "--daemonize", "no"],
                             stdout=open(os.path.join(WORK, "redis.log"), "w"), stderr=subprocess.STDOUT)
    PROCS.append(redis)
    deadline = time.time() + 10
    while time.time() < deadline:
        try:
            socket.create_connection(("127.0.0.1", rport), timeout=1).close()
            break
        except OSError:
            time.sleep(0.05)
    url = "redis://127.0.0.1:%d" % rport
    wport = start("worker", "--redis", url, "--role", "worker")
    aport = start("api", "--redis", url, "--role", "api")
    for path in ["/", "/ui/app.js", "/ui/config.json", "/ui/three/three.module.js", "/v1/capabilities"]:
        w = request(wport, "GET", path)
        check("worker: %s 404 problem" % path, w.status == 404 and
              w.header("Content-Type") == "application/problem+json", str(w.status))
    check("worker: /healthz 200", request(wport, "GET", "/healthz").status == 200)
    check("api replica: / 200", request(aport, "GET", "/").status == 200)
    ctype, body = multipart([("mesh", "cat_head.obj", read(os.path.join(MESHES, "disk/cat_head.obj")))])
    sub = request(aport, "POST", "/v1/jobs", {"Content-Type": ctype}, body)
    check("redis: job accepted", sub.status == 202, str(sub.status))
    job = json.loads(sub.body or b"{}")
    deadline = time.time() + 20
    while time.time() < deadline and job.get("status") not in ("succeeded", "failed", "canceled", None):
        time.sleep(0.1)
        job = json.loads(request(aport, "GET", "/v1/jobs/%s" % job.get("id")).body or b"{}")
    check("redis: job succeeded on the worker", job.get("status") == "succeeded", str(job.get("status")))
    check("redis: result.formats", (job.get("result") or {}).get("formats") == ["obj", "ply", "glb", "gltf"],
          str(job.get("result")))
    for f in (job.get("result") or {}).get("formats", []):
        r = request(aport, "GET", "/v1/jobs/%s/result?format=%s" % (job["id"], f))
        check("redis: result?format=%s 200" % f, r.status == 200, str(r.status))


try:
    main()
except Exception as e:  # a crash is a failure, with the rest of the report
    import traceback
    traceback.print_exc()
    fail("the test raised %s" % type(e).__name__)
finally:
    for p in PROCS:
        p.kill()
        p.wait(5)
    shutil.rmtree(WORK, ignore_errors=True)
print("%d passed, %d failed" % (PASSES[0], len(FAILURES)))
sys.exit(1 if FAILURES else 0)

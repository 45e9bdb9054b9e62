#!/usr/bin/env python3
"""GET /v1/jobs/{id}/uv.png against the real unfold-server, and `unfold --uv-png` beside it.

    uv_png_test.py SERVER_BIN UNFOLD_BIN MESH_DIR      (MESH_DIR: tests/data)

For a disc OBJ, a closed OBJ (an atlas) and a .vox: the picture is a PNG of the size asked for,
not blank, shows as many chart colours as there are charts covering at least one pixel (counted
here from the job's OBJ result by a rasteriser of this script's own, with the renderer's rule:
pixel centres, coordinates rounded to 1/256 pixel, v up), and that chart count agrees with the
stats; two requests give the same bytes, and `unfold IN -o OUT --uv-png FILE` the same bytes
again. Then the errors: 404, 409 until succeeded, 400 with `key` for a bad size or color, and
the ETag's 304. Self-terminating: every request has a timeout, every poll a deadline, and the
server is killed (by its pid) on exit.
"""
import json
import math
import os
import struct
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
import zlib

SEAM = (24, 24, 28, 255)
OUTLINE = (96, 96, 96, 255)
FLIP = (230, 25, 25, 255)

failures = 0


def check(name, ok, detail=""):
    global failures
    if ok:
        print(f"ok   - {name}")
    else:
        failures += 1
        print(f"FAIL - {name}{': ' + detail if detail else ''}")


def http(method, url, body=None, headers=None):
    req = urllib.request.Request(url, data=body, method=method, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status, dict(r.headers), r.read()
    except urllib.error.HTTPError as e:
        return e.code, dict(e.headers), e.read()


def decode_png(data):
    """The renderer's kind of PNG only: 8-bit RGBA, filter 0 on every row."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "no PNG signature"
    at, idat, width, height = 8, b"", 0, 0
    while at + 12 <= len(data):
        (n,) = struct.unpack(">I", data[at:at + 4])
        kind, chunk = data[at + 4:at + 8], data[at + 8:at + 8 + n]
        if kind == b"IHDR":
            width, height = struct.unpack(">II", chunk[:8])
            assert chunk[8:13] == b"\x08\x06\x00\x00\x00", "not 8-bit RGBA"
        elif kind == b"IDAT":
            idat += chunk
        at += 12 + n
    raw = zlib.decompress(idat)
    row = 1 + 4 * width
    pixels = []
    for y in range(height):
        assert raw[y * row] == 0, "filter other than 0"
        line = raw[y * row + 1:(y + 1) * row]
        pixels.extend(tuple(line[4 * x:4 * x + 4]) for x in range(width))
    return width, height, pixels


def obj_layout(text):
    """Positions are not needed: the vt entries and each triangle's vt indices (fans)."""
    uvs, tris = [], []
    for line in text.splitlines():
        t = line.split()
        if not t:
            continue
        if t[0] == "vt":
            uvs.append((float(t[1]), float(t[2]) if len(t) > 2 else 0.0))
        elif t[0] == "f":
            vt = []
            for c in t[1:]:
                i = int(c.split("/")[1])
                vt.append(i - 1 if i > 0 else len(uvs) + i)
            for k in range(1, len(vt) - 1):
                tris.append((vt[0], vt[k], vt[k + 1]))
    return uvs, tris


def charts_of(uvs, tris):
    parent = list(range(len(uvs)))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b, c in tris:
        for x in (b, c):
            ra, rx = find(a), find(x)
            if ra != rx:
                parent[max(ra, rx)] = min(ra, rx)
    number, out = {}, []
    for t in tris:
        out.append(number.setdefault(find(t[0]), len(number)))
    return out


def covers_a_pixel(p, size):
    """Whether the triangle (image coordinates in 1/256 pixel) holds a pixel centre."""
    (ax, ay), (bx, by), (cx, cy) = p
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    if area == 0:
        return False
    if area < 0:
        (bx, by), (cx, cy) = (cx, cy), (bx, by)
    pts = [(ax, ay), (bx, by), (cx, cy)]
    ties = []
    for e in range(3):
        (px, py), (qx, qy) = pts[e], pts[(e + 1) % 3]
        ties.append(qy - py > 0 or (qy - py == 0 and qx - px < 0))
    xs, ys = [q[0] for q in pts], [q[1] for q in pts]
    c0 = max(0, -((-(min(xs) - 128)) // 256))
    c1 = min(size - 1, (max(xs) - 128) // 256)
    r0 = max(0, -((-(min(ys) - 128)) // 256))
    r1 = min(size - 1, (max(ys) - 128) // 256)
    for r in range(r0, r1 + 1):
        y = r * 256 + 128
        for c in range(c0, c1 + 1):
            x = c * 256 + 128
            inside = True
            for e in range(3):
                (px, py), (qx, qy) = pts[e], pts[(e + 1) % 3]
                w = (qx - px) * (y - py) - (qy - py) * (x - px)
                if not (w > 0 or (w == 0 and ties[e])):
                    inside = False
                    break
            if inside:
                return True
    return False


def charts_covering_pixels(obj_text, size):
    uvs, tris = obj_layout(obj_text)
    chart = charts_of(uvs, tris)
    # As the renderer: a layout not inside the unit square is fitted into it (one scale, centred).
    used = [uvs[i] for tri in tris for i in tri if all(math.isfinite(c) for c in uvs[i])]
    lo = [min(q[d] for q in used) for d in (0, 1)]
    hi = [max(q[d] for q in used) for d in (0, 1)]
    extent = max(hi[0] - lo[0], hi[1] - lo[1])
    eps = 1e-9
    if extent > 0 and not (lo[0] >= -eps and lo[1] >= -eps and hi[0] <= 1 + eps and hi[1] <= 1 + eps):
        k = 1.0 / extent
        shift = [0.5 * (1.0 - (hi[d] - lo[d]) * k) for d in (0, 1)]
        uvs = [tuple((q[d] - lo[d]) * k + shift[d] for d in (0, 1)) for q in uvs]
    scale = size * 256.0
    image = [(math.floor(u * scale + 0.5), math.floor((1.0 - v) * scale + 0.5)) for u, v in uvs]
    covering = set()
    for t, tri in enumerate(tris):
        if chart[t] in covering:
            continue
        if any(not (abs(uvs[i][0]) <= 65 and abs(uvs[i][1]) <= 65) for i in tri):
            continue
        if covers_a_pixel([image[i] for i in tri], size):
            covering.add(chart[t])
    return len(set(chart)), len(covering)


def start_server(server_bin, work):
    log = open(os.path.join(work, "server.log"), "w+")
    proc = subprocess.Popen([server_bin, "--port", "0", "--workers", "2"], stdout=log,
                            stderr=subprocess.STDOUT)
    deadline = time.time() + 10
    while time.time() < deadline:
        log.seek(0)
        for line in log:
            if '"msg":"listening"' in line:
                return proc, json.loads(line)["port"]
        time.sleep(0.05)
    proc.kill()
    log.seek(0)
    sys.exit("server did not start:\n" + log.read())


def submit(base, path, options=None):
    ctype = {".obj": "model/obj", ".vox": "model/vnd.magicavoxel"}[os.path.splitext(path)[1]]
    url = base + "/v1/jobs"
    if options is not None:
        url += "?options=" + urllib.request.quote(json.dumps(options))
    with open(path, "rb") as f:
        status, headers, body = http("POST", url, f.read(), {"Content-Type": ctype})
    assert status == 202, (status, body)
    return json.loads(body)["id"]


def wait(base, job_id, seconds=60):
    deadline = time.time() + seconds
    while time.time() < deadline:
        status, _, body = http("GET", f"{base}/v1/jobs/{job_id}")
        doc = json.loads(body)
        if doc["status"] in ("succeeded", "failed", "canceled"):
            return doc["status"]
        time.sleep(0.05)
    return "timeout"


def main():
    server_bin, unfold_bin, meshes = sys.argv[1:4]
    work = tempfile.mkdtemp()
    proc, port = start_server(server_bin, work)
    base = f"http://127.0.0.1:{port}"
    try:
        size = 512
        for rel in ("disk/hemisphere.obj", "closed/spot.obj", "voxel/gate.vox"):
            path = os.path.join(meshes, rel)
            job = submit(base, path)
            check(f"{rel}: job succeeds", wait(base, job) == "succeeded")
            status, headers, png = http("GET", f"{base}/v1/jobs/{job}/uv.png?size={size}&color=chart")
            check(f"{rel}: uv.png 200 image/png", status == 200 and headers.get("Content-Type") == "image/png",
                  f"{status} {headers.get('Content-Type')}")
            _, _, again = http("GET", f"{base}/v1/jobs/{job}/uv.png?size={size}&color=chart")
            check(f"{rel}: two requests, same bytes", png == again)
            width, height, pixels = decode_png(png)
            check(f"{rel}: IHDR {size} x {size}", (width, height) == (size, size), f"{width} x {height}")
            colours = {p for p in pixels if p[3] == 255 and p not in (SEAM, OUTLINE, FLIP)}
            check(f"{rel}: not blank", len(colours) > 0 and sum(p[3] == 255 for p in pixels) > 4 * size)
            _, _, stats = http("GET", f"{base}/v1/jobs/{job}/stats")
            stats = json.loads(stats)
            _, _, obj = http("GET", f"{base}/v1/jobs/{job}/result?format=obj")
            charts, covering = charts_covering_pixels(obj.decode(), size)
            check(f"{rel}: the OBJ's charts are the stats' ({stats.get('charts', 1)})",
                  charts == stats.get("charts", 1), f"{charts}")
            check(f"{rel}: {len(colours)} chart colours = {covering} charts covering a pixel",
                  len(colours) == covering)
            out_ext = ".glb" if rel.endswith(".vox") else ".obj"
            cli_png = os.path.join(work, "cli.png")
            rc = subprocess.run([unfold_bin, path, "-o", os.path.join(work, "cli" + out_ext), "-q",
                                 "--stats", os.path.join(work, "cli.json"), "--uv-png", cli_png,
                                 "--uv-png-size", str(size)], timeout=60).returncode
            with open(cli_png, "rb") as f:
                check(f"{rel}: unfold --uv-png gives the same bytes", rc == 0 and f.read() == png)
            for color in ("angle", "area", "stretch"):
                status, _, heat = http("GET", f"{base}/v1/jobs/{job}/uv.png?size=64&color={color}")
                check(f"{rel}: color={color}", status == 200 and decode_png(heat)[:2] == (64, 64))
            if rel.startswith("closed"):
                atlas_job = job

        # The default size, the ETag.
        status, headers, png = http("GET", f"{base}/v1/jobs/{atlas_job}/uv.png")
        check("default size 1024", status == 200 and decode_png(png)[:2] == (1024, 1024))
        etag = headers.get("ETag", "")
        status, _, body = http("GET", f"{base}/v1/jobs/{atlas_job}/uv.png", headers={"If-None-Match": etag})
        check("If-None-Match: 304", etag != "" and status == 304 and body == b"", f"{status} {etag}")

        # Errors.
        for query, key in (("size=15", "size"), ("size=4097", "size"), ("size=abc", "size"),
                           ("size=-20", "size"), ("color=Chart", "color"), ("color=", "color")):
            status, headers, body = http("GET", f"{base}/v1/jobs/{atlas_job}/uv.png?{query}")
            doc = json.loads(body) if body else {}
            check(f"?{query}: 400 key {key}", status == 400 and doc.get("key") == key
                  and headers.get("Content-Type", "").startswith("application/problem+json"), f"{status} {body[:200]}")
        status, _, _ = http("GET", f"{base}/v1/jobs/nosuchjob/uv.png")
        check("unknown job: 404", status == 404)
        slow = submit(base, os.path.join(meshes, "disk/maze.obj"),
                      {"solver": {"algorithm": "lbfgs", "max_iterations": 100000, "tolerance": 1e-15}})
        status, _, body = http("GET", f"{base}/v1/jobs/{slow}/uv.png")
        doc = json.loads(body) if body else {}
        check("unfinished job: 409 job-not-succeeded",
              status == 409 and doc.get("type", "").endswith("job-not-succeeded")
              and doc.get("job_status") in ("queued", "running"), f"{status} {body[:200]}")
        http("DELETE", f"{base}/v1/jobs/{slow}")
        wait(base, slow, 20)
        status, _, body = http("GET", f"{base}/v1/jobs/{slow}/uv.png")
        doc = json.loads(body) if body else {}
        check("canceled job: 409", status == 409 and doc.get("job_status") == "canceled", f"{status}")
    finally:
        proc.kill()
        proc.wait()
    print(f"{failures} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Writes the corpus files of tests/data that are this project's own work (tests/data/README.md):
stand-ins for shapes whose public copies state no licence.

    python3 tests/data/make_standins.py            # rewrites them in place; the output is fixed

  closed/icosphere.obj  a subdivided icosahedron (genus 0, 1,280 triangles)
  quad/cube.off         the unit cube as 6 quads
  quad/enneper_quads.obj  Enneper's minimal surface over [-0.9, 0.9]^2 as a 24 x 24 quad grid,
                        a quad disc whose (u, v) is isothermal
  voxel/robot.vox       one model, MagicaVoxel's default palette (no RGBA chunk)
  voxel/gate.vox        one model with an RGBA palette and a through hole (genus 1)
  voxel/frames.vox      PACK + 4 animation frames at the origin, RGBA and MATT chunks
  voxel/scene.vox       a scene graph (nTRN / nGRP / nSHP) placing 3 models, one instanced
                        twice and one turned, with a MATL chunk
  voxel/vase.vox        a larger model (about 20k surfels) of smooth parts, like a scan

The .vox files follow the format as MagicaVoxel documents it (version 150 chunks).
"""
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def write(rel, data):
    path = os.path.join(HERE, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)


# ---- polygon meshes ----

def icosphere(levels):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
         (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    v = [tuple(c / math.sqrt(sum(x * x for x in p)) for c in p) for p in v]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(levels):
        mid = {}

        def middle(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                p = [(x + y) / 2 for x, y in zip(v[a], v[b])]
                n = math.sqrt(sum(x * x for x in p))
                v.append(tuple(x / n for x in p))
                mid[key] = len(v) - 1
            return mid[key]

        g = []
        for a, b, c in f:
            ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
            g += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = g
    lines = ["# icosphere: icosahedron subdivided %d times, on the unit sphere" % levels]
    lines += ["v %.6f %.6f %.6f" % p for p in v]
    lines += ["f %d %d %d" % (a + 1, b + 1, c + 1) for a, b, c in f]
    return "\n".join(lines) + "\n"


def enneper_quads(n=24, r=0.9):
    lines = ["# Enneper's surface over [-%g, %g]^2, %d x %d quads; (u, v) is isothermal" % (r, r, n, n)]
    for j in range(n + 1):
        for i in range(n + 1):
            u, v = -r + 2 * r * i / n, -r + 2 * r * j / n
            lines.append("v %.6f %.6f %.6f" % (u - u ** 3 / 3 + u * v * v, v - v ** 3 / 3 + v * u * u, u * u - v * v))
    for j in range(n):
        for i in range(n):
            a = j * (n + 1) + i + 1
            lines.append("f %d %d %d %d" % (a, a + 1, a + n + 2, a + n + 1))
    return "\n".join(lines) + "\n"


CUBE_OFF = """OFF
8 6 0
0 0 0
1 0 0
1 1 0
0 1 0
0 0 1
1 0 1
1 1 1
0 1 1
4 0 3 2 1
4 4 5 6 7
4 0 1 5 4
4 1 2 6 5
4 2 3 7 6
4 3 0 4 7
"""


# ---- .vox ----

def chunk(cid, content=b"", children=b""):
    return cid.encode() + struct.pack("<ii", len(content), len(children)) + content + children


def vox_string(s):
    return struct.pack("<i", len(s)) + s.encode()


def vox_dict(d):
    return struct.pack("<i", len(d)) + b"".join(vox_string(k) + vox_string(v) for k, v in d.items())


def model_chunks(voxels):
    """voxels: {(x, y, z): colour index 1..255}; SIZE + XYZI."""
    size = [max(p[k] for p in voxels) + 1 for k in range(3)]
    xyzi = struct.pack("<i", len(voxels)) + b"".join(
        struct.pack("<BBBB", x, y, z, c) for (x, y, z), c in sorted(voxels.items(), key=lambda kv: kv[0][::-1]))
    return chunk("SIZE", struct.pack("<iii", *size)) + chunk("XYZI", xyzi)


def rgba(colours):
    """colours: {index 1..255: (r, g, b)}; the rest a grey ramp. Entry i of the chunk is index i+1."""
    out = b""
    for i in range(1, 257):
        r, g, b = colours.get(i, (i % 256, i % 256, i % 256))
        out += struct.pack("<BBBB", r, g, b, 255)
    return chunk("RGBA", out)


def vox_file(children):
    return b"VOX " + struct.pack("<i", 150) + chunk("MAIN", b"", children)


def box(vox, x0, x1, y0, y1, z0, z1, c):
    for x in range(x0, x1 + 1):
        for y in range(y0, y1 + 1):
            for z in range(z0, z1 + 1):
                vox[(x, y, z)] = c


def robot():
    v = {}
    box(v, 3, 4, 3, 5, 0, 5, 2)       # legs
    box(v, 7, 8, 3, 5, 0, 5, 2)
    box(v, 2, 9, 2, 6, 6, 11, 79)     # body
    box(v, 0, 1, 3, 5, 7, 10, 121)    # arms
    box(v, 10, 11, 3, 5, 7, 10, 121)
    box(v, 3, 8, 2, 6, 12, 16, 9)     # head
    v[(4, 2, 14)] = v[(7, 2, 14)] = 255  # eyes
    return vox_file(model_chunks(v))


def gate():
    v = {}
    for x in range(18):
        for y in range(8):
            for z in range(11):
                v[(x, y, z)] = 1 + (x * 7 + y * 3 + z * 5) % 4  # four stone greys
    for x in range(6, 12):
        for y in range(8):
            for z in range(1, 7):
                del v[(x, y, z)]                          # the arch: a hole through the wall
    for x in range(5, 13):
        v[(x, 0, 7)] = v[(x, 7, 7)] = 5                   # the lintel, in wood
    for k in range(0, 18, 4):
        box(v, k, k + 1, 0, 1, 11, 13, 6)                 # merlons
        box(v, k, k + 1, 6, 7, 11, 13, 6)
    colours = {1: (120, 120, 124), 2: (136, 134, 130), 3: (104, 106, 110), 4: (150, 148, 140),
               5: (122, 82, 44), 6: (90, 92, 98)}
    return vox_file(model_chunks(v) + rgba(colours))


def ball_frame(k):
    v = {}
    box(v, 0, 11, 0, 11, 0, 1, 1)                          # floor
    cz = 6 + 2 * k
    for x in range(12):
        for y in range(12):
            for z in range(2, 14):
                if (x - 5.5) ** 2 + (y - 5.5) ** 2 + (z - cz) ** 2 <= 16:
                    v[(x, y, z)] = 2 + k
    box(v, 5, 6, 5, 6, 2, cz, 6)                           # the stick down to the floor
    return v


def frames():
    body = chunk("PACK", struct.pack("<i", 4))
    for k in range(4):
        body += model_chunks(ball_frame(k))
    body += rgba({1: (60, 120, 60), 2: (200, 40, 40), 3: (200, 90, 40), 4: (200, 150, 40),
                  5: (200, 200, 40), 6: (110, 80, 50)})
    for m in range(1, 7):  # old-style material chunks: id, type 0 (diffuse), weight, no properties
        body += chunk("MATT", struct.pack("<iifi", m, 0, 1.0, 0))
    return vox_file(body)


def scene():
    plate, tree, rock = {}, {}, {}
    box(plate, 0, 29, 0, 9, 0, 1, 1)
    box(tree, 2, 3, 2, 3, 0, 6, 2)                         # trunk
    for x in range(6):
        for y in range(6):
            for z in range(5, 11):
                if (x - 2.5) ** 2 + (y - 2.5) ** 2 + (z - 8) ** 2 <= 7:
                    tree[(x, y, z)] = 3
    box(rock, 0, 4, 0, 2, 0, 1, 4)
    box(rock, 1, 3, 0, 2, 2, 2, 4)
    models = model_chunks(plate) + model_chunks(tree) + model_chunks(rock)

    def ntrn(node, child, t=None, r=None):
        frame = {}
        if t:
            frame["_t"] = t
        if r is not None:
            frame["_r"] = str(r)
        return chunk("nTRN", struct.pack("<i", node) + vox_dict({}) + struct.pack("<iiii", child, -1, 0, 1) +
                     vox_dict(frame))

    def nshp(node, model):
        return chunk("nSHP", struct.pack("<i", node) + vox_dict({}) + struct.pack("<ii", 1, model) + vox_dict({}))

    # Model voxel v lands at R (v - floor(size / 2)) + t; sizes: plate 30x10x2, tree 6x6x11,
    # rock 5x3x3. Trees stand on the plate (its top is z = 0 after centring), one turned 90
    # degrees about z (_r 17: row 0 is -y, row 1 is +x).
    graph = ntrn(0, 1)
    graph += chunk("nGRP", struct.pack("<i", 1) + vox_dict({}) + struct.pack("<iiiii", 4, 2, 4, 6, 8))
    graph += ntrn(2, 3) + nshp(3, 0)
    graph += ntrn(4, 5, t="-9 0 6") + nshp(5, 1)
    graph += ntrn(6, 7, t="1 0 6", r=17) + nshp(7, 1)
    graph += ntrn(8, 9, t="10 0 2") + nshp(9, 2)
    matl = chunk("MATL", struct.pack("<i", 3) + vox_dict({"_type": "_diffuse", "_rough": "0.5"}))
    colours = {1: (96, 150, 70), 2: (110, 74, 40), 3: (50, 130, 60), 4: (128, 128, 128)}
    return vox_file(models + graph + rgba(colours) + matl)


def vase():
    v = {}
    for x in range(64):
        for y in range(40):
            for z in range(48):
                px, py, pz = x - 28, y - 19.5, z
                body = (px / 16) ** 2 + (py / 16) ** 2 + ((pz - 20) / 18) ** 2 <= 1 and pz >= 3
                neck = px * px + py * py <= 36 and 30 <= pz <= 44
                rim = 36 <= px * px + py * py <= 64 and 42 <= pz <= 44
                # the handle: a torus in the plane y = 0, beside the body
                d = math.hypot(px - 16, pz - 22)
                handle = (d - 9) ** 2 + py * py <= 6.25 and px > 12
                foot = px * px + py * py <= 100 and pz < 3
                if body or neck or rim or handle or foot:
                    v[(x, y, z)] = 1 + min(7, z // 6)
    colours = {i: (180 - 12 * i, 90 + 10 * i, 60 + 20 * i) for i in range(1, 9)}
    return vox_file(model_chunks(v) + rgba(colours))


def main():
    write("closed/icosphere.obj", icosphere(3))
    write("quad/cube.off", CUBE_OFF)
    write("quad/enneper_quads.obj", enneper_quads())
    write("voxel/robot.vox", robot())
    write("voxel/gate.vox", gate())
    write("voxel/frames.vox", frames())
    write("voxel/scene.vox", scene())
    write("voxel/vase.vox", vase())


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Writes a bumpy torus OBJ: the large closed test mesh of the atlas benchmark's 1M-face figure.

    bench/make_bumpy_torus.py OUT.obj [RING] [TUBE]

RING x TUBE vertices (default 1000 x 500: 500,000 vertices, 1,000,000 triangles) on a torus of
radii 1 and 0.35 whose tube radius carries bumps 0.02 * sin(10 u) * cos(7 v); every grid quad is
split into two triangles, oriented outward.
"""
import math
import sys


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    ring = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    tube = int(sys.argv[3]) if len(sys.argv) > 3 else 500
    with open(out, "w") as f:
        for j in range(ring):
            u = 2 * math.pi * j / ring
            for i in range(tube):
                v = 2 * math.pi * i / tube
                r = 0.35 + 0.02 * math.sin(10 * u) * math.cos(7 * v)
                c = 1 + r * math.cos(v)
                f.write("v %.6f %.6f %.6f\n" % (c * math.cos(u), c * math.sin(u), r * math.sin(v)))
        for j in range(ring):
            for i in range(tube):
                a = j * tube + i + 1
                b = j * tube + (i + 1) % tube + 1
                c = ((j + 1) % ring) * tube + i + 1
                d = ((j + 1) % ring) * tube + (i + 1) % tube + 1
                f.write("f %d %d %d\nf %d %d %d\n" % (a, c, d, a, d, b))


if __name__ == "__main__":
    main()

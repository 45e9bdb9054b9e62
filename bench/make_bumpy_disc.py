#!/usr/bin/env python3
"""Writes a bumpy disc OBJ: the open large test mesh of bench/large_meshes.sh.

    bench/make_bumpy_disc.py OUT.obj [N]

(N + 1) x (N + 1) vertices (default N = 708: 502,681 vertices, 1,002,528 triangles) of a height
field over the unit square, z = 0.05 * sin(10 x) * cos(7 y) + 0.03 * sin(23 x + 17 y) (the bumps of
bench/make_bumpy_torus.py's surface, and a finer ripple, on an open sheet); every grid quad is
split into two triangles along the same diagonal, oriented with +z normals. One boundary loop:
a disc. N = 224 gives 100,352 faces, N = 447 gives 399,618.
"""
import math
import sys


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 708
    if n < 1:
        sys.exit("N must be at least 1")
    lines = []
    for j in range(n + 1):
        y = j / n
        for i in range(n + 1):
            x = i / n
            z = 0.05 * math.sin(10 * x) * math.cos(7 * y) + 0.03 * math.sin(23 * x + 17 * y)
            lines.append("v %.6f %.6f %.6f\n" % (x, y, z))
    row = n + 1
    for j in range(n):
        for i in range(n):
            a = j * row + i + 1
            b = a + 1
            c = a + row
            d = c + 1
            lines.append("f %d %d %d\nf %d %d %d\n" % (a, b, d, a, d, c))
    with open(out, "w") as f:
        f.writelines(lines)


if __name__ == "__main__":
    main()

"""repack_measure.py FILE.obj RESOLUTION: prints "islands efficiency min_gap outside before".

Independent of the library: islands = components of the faces sharing a vt; efficiency = UV area
of the faces over [0,1]^2; min_gap = smallest distance in texels between two islands' vt and
edges, sampled on a grid of RESOLUTION (texel centres covered by each island, dilated); outside =
vt outside [0,1]; before = UV area over the square around all vt."""
import sys

path, resolution = sys.argv[1], int(sys.argv[2])
vt, faces = [], []
for line in open(path):
    p = line.split()
    if not p:
        continue
    if p[0] == "vt":
        vt.append((float(p[1]), float(p[2])))
    elif p[0] == "f":
        faces.append([int(c.split("/")[1]) - 1 if int(c.split("/")[1]) > 0 else len(vt) + int(c.split("/")[1]) for c in p[1:]])
parent = list(range(len(vt)))
def root(x):
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x
for f in faces:
    for c in f[1:]:
        parent[root(c)] = root(f[0])
tris = [(f[0], f[k], f[k + 1]) for f in faces for k in range(1, len(f) - 1)]
def area(a, b, c):
    return 0.5 * abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
total = sum(area(vt[a], vt[b], vt[c]) for a, b, c in tris)
islands = len({root(f[0]) for f in faces})
outside = sum(1 for u, v in vt if not (0 <= u <= 1 and 0 <= v <= 1))
us = [u for u, _ in vt]; vs = [v for _, v in vt]
side = max(max(us) - min(us), max(vs) - min(vs))
# Texel owners: the island whose triangle covers the texel centre.
n = resolution
owner = {}
for a, b, c in tris:
    A, B, C = vt[a], vt[b], vt[c]
    x0, x1 = int(min(A[0], B[0], C[0]) * n), int(max(A[0], B[0], C[0]) * n) + 1
    y0, y1 = int(min(A[1], B[1], C[1]) * n), int(max(A[1], B[1], C[1]) * n) + 1
    d = (B[0] - A[0]) * (C[1] - A[1]) - (B[1] - A[1]) * (C[0] - A[0])
    if d == 0:
        continue
    for x in range(max(0, x0), min(n, x1 + 1)):
        for y in range(max(0, y0), min(n, y1 + 1)):
            px, py = (x + 0.5) / n, (y + 0.5) / n
            w0 = ((B[0] - px) * (C[1] - py) - (B[1] - py) * (C[0] - px)) / d
            w1 = ((C[0] - px) * (A[1] - py) - (C[1] - py) * (A[0] - px)) / d
            if w0 >= 0 and w1 >= 0 and w0 + w1 <= 1:
                owner[(x, y)] = root(a)
# Smallest Chebyshev distance (texels) between texels of two islands, up to 16.
gap = 16
for (x, y), o in owner.items():
    for r in range(1, gap):
        hit = any(owner.get((x + dx, y + dy), o) != o for dx in range(-r, r + 1) for dy in (-r, r)) or \
              any(owner.get((x + dx, y + dy), o) != o for dy in range(-r, r + 1) for dx in (-r, r))
        if hit:
            gap = min(gap, r)
            break
print(islands, f"{total:.4f}", gap - 1, outside, f"{total / (side * side):.4f}")

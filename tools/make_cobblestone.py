#!/usr/bin/env python3
"""Writes Relief's own tileable cobblestone height map (public domain, CC0): rounded stones from a
Worley (cellular) pattern on a torus, grooves between them, and a little value-noise roughness.
Pure Python, no dependencies: writes a 16-bit binary PGM; convert with
  oiiotool cobblestone.pgm -d uint16 -o cobblestone_height.png
Usage: make_cobblestone.py OUT.pgm [SIZE] [CELLS] [SEED]"""
import math
import random
import sys

out = sys.argv[1]
size = int(sys.argv[2]) if len(sys.argv) > 2 else 512
cells = int(sys.argv[3]) if len(sys.argv) > 3 else 8
rng = random.Random(int(sys.argv[4]) if len(sys.argv) > 4 else 7)

# One feature point per cell of a cells x cells grid, jittered; the pattern wraps around.
points = [[(i + 0.15 + 0.7 * rng.random(), j + 0.15 + 0.7 * rng.random()) for j in range(cells)] for i in range(cells)]
# Each stone's own height, so the stones do not all sit level.
lift = [[0.75 + 0.25 * rng.random() for j in range(cells)] for i in range(cells)]

lattice = 32
values = [[rng.random() for _ in range(lattice)] for _ in range(lattice)]
def value_noise(x, y, period):
    x, y = x * period, y * period
    i, j = int(math.floor(x)), int(math.floor(y))
    fx, fy = x - i, y - j
    sx, sy = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy)
    def v(a, b):
        return values[a % period % lattice][b % period % lattice]
    top = v(i, j) + (v(i + 1, j) - v(i, j)) * sx
    bottom = v(i, j + 1) + (v(i + 1, j + 1) - v(i, j + 1)) * sx
    return top + (bottom - top) * sy

pixels = []
for py in range(size):
    for px in range(size):
        x, y = (px + 0.5) / size * cells, (py + 0.5) / size * cells
        ci, cj = int(x), int(y)
        best, second, owner = 1e9, 1e9, (0, 0)
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                gi, gj = ci + di, cj + dj
                fx, fy = points[gi % cells][gj % cells]
                fx += gi - gi % cells
                fy += gj - gj % cells
                d = math.hypot(x - fx, y - fy)
                if d < best:
                    second, best, owner = best, d, (gi % cells, gj % cells)
                elif d < second:
                    second = d
        edge = second - best  # 0 on the border between two stones
        dome = min(1.0, edge / 0.35)
        dome = math.sin(0.5 * math.pi * dome) ** 0.6  # rounded shoulders, flat-ish tops
        u, v = px / size, py / size
        rough = 0.6 * value_noise(u, v, 16) + 0.3 * value_noise(u, v, 32) - 0.45
        h = dome * lift[owner[0]][owner[1]] + 0.05 * rough * dome
        pixels.append(max(0.0, min(1.0, h)))

with open(out, "wb") as f:
    f.write(b"P5\n%d %d\n65535\n" % (size, size))
    f.write(b"".join(int(round(p * 65535)).to_bytes(2, "big") for p in pixels))

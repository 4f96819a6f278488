#!/usr/bin/env python3
"""Writes hammered-normal.png: a tangent-space normal map of spherical
dimples, 16 x 8 cells over 256 x 128 texels (a sphere's u runs around
it, twice as long as its v from pole to pole, so the cells are square on
the sphere near its equator). Standard library only; run it from this
folder to remake the file: `python3 hammered.py`.

Height of a dimple at distance d from its cell's centre, radius r:
h = -sqrt(r^2 - d^2) (a cap pushed in), 0 outside; the normal is
normalize(-dh/dx, -dh/dy, 1) with x along u and y along v, written as
(n + 1) / 2 in 8 bits (read it with raw: true).
"""
import math
import struct
import zlib

W, H, CELLS_U, CELLS_V = 256, 128, 16, 8
CELL = W // CELLS_U  # 16 texels, square cells
R = 0.46 * CELL
DEPTH = 0.35  # how far the cap is pushed in, in units of its radius


def normal(px, py):
    # Texel centre, v up (image rows go down).
    x = (px + 0.5) % CELL - CELL / 2
    y = -((py + 0.5) % CELL - CELL / 2)
    # Alternate rows are offset half a cell, as hammer marks are.
    if (py // CELL) % 2 == 1:
        x = (px + 0.5 + CELL / 2) % CELL - CELL / 2
    d2 = x * x + y * y
    if d2 >= R * R:
        return (0.0, 0.0, 1.0)
    s = math.sqrt(R * R - d2)
    # h = -DEPTH * s: dh/dx = DEPTH * x / s.
    gx, gy = DEPTH * x / max(s, 1e-3), DEPTH * y / max(s, 1e-3)
    n = (-gx, -gy, 1.0)
    l = math.sqrt(sum(c * c for c in n))
    return tuple(c / l for c in n)


rows = []
for py in range(H):
    row = bytearray([0])  # filter: none
    for px in range(W):
        row += bytes(min(255, max(0, round((c + 1) / 2 * 255))) for c in normal(px, py))
    rows.append(bytes(row))


def chunk(kind, data):
    c = struct.pack(">I", len(data)) + kind + data
    return c + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 2, 0, 0, 0))
png += chunk(b"IDAT", zlib.compress(b"".join(rows), 9)) + chunk(b"IEND", b"")
with open("hammered-normal.png", "wb") as f:
    f.write(png)

#!/usr/bin/env python3
"""Writes the armour textures in assets/textures/ (64x64 RGBA PNG, standard library only).

light_armor: pale grey plate with a thin dark seam and four rivets.
heavy_armor: dark gunmetal plate with a wide seam, an inset panel and diagonal ribbing.
Run from the repository root; the output is deterministic.
"""
import struct
import zlib

N = 64


def png(path, pixels):
    raw = b"".join(b"\x00" + bytes(sum((list(p) for p in row), [])) for row in pixels)
    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
    data = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", N, N, 8, 6, 0, 0, 0))
    data += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    open(path, "wb").write(data)


def clamp(v):
    return max(0, min(255, int(round(v))))


def light(x, y):
    edge = min(x, y, N - 1 - x, N - 1 - y)
    base = (196, 202, 208)
    if edge < 2:
        return (70, 74, 80, 255)
    shade = 1.0 + 0.06 * (1 if edge < 5 and (x < y) else 0) - 0.04 * (1 if edge < 5 and x >= y else 0)
    for cx, cy in ((8, 8), (N - 9, 8), (8, N - 9), (N - 9, N - 9)):
        if (x - cx) ** 2 + (y - cy) ** 2 <= 5:
            shade = 0.72
    return tuple(clamp(c * shade) for c in base) + (255,)


def heavy(x, y):
    edge = min(x, y, N - 1 - x, N - 1 - y)
    base = (92, 98, 86)
    if edge < 4:
        return (34, 36, 32, 255)
    shade = 1.0
    if 12 <= edge < 14:
        shade = 0.7
    elif edge >= 14 and ((x + y) // 4) % 2 == 0:
        shade = 1.12
    return tuple(clamp(c * shade) for c in base) + (255,)


for name, f in (("light_armor", light), ("heavy_armor", heavy)):
    png(f"assets/textures/{name}.png", [[f(x, y) for x in range(N)] for y in range(N)])

#!/usr/bin/env python3
"""Writes the shipped block models in assets/models/ and checks them (standard library only).

    python3 scripts/make-models.py           write the models and their textures, then check
    python3 scripts/make-models.py --check   check the files on disk (and that they are current)

Models (OBJ + MTL + 64x64 RGBA PNG textures), each in the unit box [0,1]^3, z up,
counter-clockwise winding seen from outside:

light_armor  a bevelled light armour block, lean (drawn on every block of large hulls): per
             face a flat rim 0.04 wide at the box surface, a 45 degree bevel down to a flat
             panel recessed 0.03, and two panel lines painted into the panel's texture (dark
             grooves 2 texels wide with a light edge 1 texel wide): one across the
             panel at a third of its height, one from it up to the top (a T); the texture
             check keeps them on the panel, off the rim. 18 triangles a face (8 rim, 8 bevel,
             2 panel), 108 in all.
heavy_armor  a heavy armour block: per face a rim 0.07 wide with a square countersunk notch
             (0.03 wide, 0.02 deep) in each rim corner against the bevel, a 45 degree bevel
             down to a panel recessed 0.06, and a cross brace 0.12 wide standing 0.03 proud of
             the panel, its arms running up into the bevel. 98 triangles a face, 588 in all.

Each face of a model is a patch of its own: a disc whose boundary is exactly the face's square
(the four box edges, at the box surface, with no vertex between the corners), everything else
recessed, and every triangle in the pyramid (from the box centre) of its face, so the renderer
can draw a face's triangles or the flat cube face in their place and the block stays closed.
The six patches form one closed, manifold surface; vertices are written once. Coordinates are
multiples of 0.001, written exactly ("0" and "1" on the box). Texture coordinates are the
face's 2D coordinates (u along the face's first tangent axis, v along its second; axes cycle
x -> y -> z, as assets/meshes/armour_cube.obj); normals are flat per planar region.

The check reads the written files back and fails (exit status 1, naming the file) unless:
every vertex lies in [0,1]^3 and no two are equal; every polygon is planar and strictly convex
(its fan triangulation, as OBJ readers make it, is valid); every undirected edge is used by
exactly two triangles, in opposite directions, and every vertex's triangles form one fan (a
closed manifold of genus 0: V - E + F = 2); the signed volume is positive and below 1; every
triangle lies in the pyramid of one face (its centroid strictly inside); each face's triangles
form a disc whose boundary loop is the four edges of that face's square, run once,
counter-clockwise seen from outside, and whose projection onto the face covers the square once
with no triangle facing inward; normals are unit and match their polygons; texture
coordinates are the face coordinates; the materials exist, at least two are used, one with a
texture and one without; textures are 64x64 or 128x128 RGBA PNGs (the light plate's
painted lines on its panel, as light_lines checks when it paints them); every face's triangle count
is within the model's budget; and the files are what this script writes (textures compared by
their pixels, not their compressed bytes). It prints the triangle counts per model and face.
"""
import math
import os
import struct
import sys
import zlib
from fractions import Fraction

# Coordinates are integers in units of 1/L of the box edge.
L = 1000
ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
OUT_DIR = os.path.join(ROOT, "assets", "models")
# Faces in the renderer's order: index axis*2 + positive; names for the counts.
FACES = [(axis, positive) for axis in range(3) for positive in (False, True)]
FACE_NAMES = ["-x", "+x", "-y", "+y", "-z", "+z"]
TEXTURE_EDGE = 64


# ---------------------------------------------------------------------------------------------
# PNG writing (as scripts/make-textures.py) and the plate textures.


def png_bytes(pixels):
    """A PNG (8-bit RGBA) of rows of (r, g, b, a) tuples."""
    h, w = len(pixels), len(pixels[0])
    raw = b"".join(b"\x00" + bytes(sum((list(p) for p in row), [])) for row in pixels)

    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    data = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
    return data + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")


def clamp(v):
    return max(0, min(255, int(round(v))))


def hash01(x, y, seed):
    """A deterministic value in [-1, 1] for an integer lattice point."""
    h = (x * 374761393 + y * 668265263 + seed * 2147483647) & 0xFFFFFFFF
    h = ((h ^ (h >> 13)) * 1274126177) & 0xFFFFFFFF
    h ^= h >> 16
    return (h & 0xFFFF) / 32767.5 - 1.0


def brushed(base, seed, streak, mottle):
    """A brushed-metal plate, tileable: streaks along u (fine noise blurred along the rows), a
    faint per-row tone, and a low-frequency mottling; amplitudes are fractions of the base."""
    n = TEXTURE_EDGE
    rows = []
    for y in range(n):
        row_tone = hash01(0, y, seed + 1)
        row = []
        for x in range(n):
            streaks = sum(hash01((x + k) % n, y, seed) for k in range(9)) / 3.0
            # Value noise on an 8-pixel grid, bilinear, wrapping.
            gx, gy, fx, fy = x // 8, y // 8, (x % 8) / 8.0, (y % 8) / 8.0
            g = n // 8

            def corner(i, j):
                return hash01((gx + i) % g, (gy + j) % g, seed + 2)

            mot = (corner(0, 0) * (1 - fx) * (1 - fy) + corner(1, 0) * fx * (1 - fy)
                   + corner(0, 1) * (1 - fx) * fy + corner(1, 1) * fx * fy)
            shade = 1.0 + streak * (0.7 * streaks + 0.3 * row_tone) + mottle * mot
            row.append(tuple(clamp(c * shade) for c in base) + (255,))
        rows.append(row)
    return rows


# The light plate's panel lines, painted (the panel itself is flat): texels of the 64x64
# texture, column i from the left (s), row j from the bottom (t; image row 63 - j), with the
# shade each is multiplied by. Each line is a dark groove 2 texels wide, its half towards the
# top or left darker (in the shadow of that wall), with a light edge 1 texel wide below or right
# of it (the far wall catching a light from the top left), in a T as the grooves were cut
# before: one across the panel at a third of its height, from bevel to bevel, one from it up to
# the top of the panel, at its middle. The dark texels come in aligned pairs, so the next mip
# level (32x32) keeps each line one texel wide and dark.
ACROSS, UPWARD = range(4, 60), range(22, 60)
LIGHT_LINES = [
    ("across", ACROSS, [21], 0.36),
    ("across", ACROSS, [20], 0.46),
    ("edge", ACROSS, [19], 1.2),
    ("upward", [30], UPWARD, 0.36),
    ("upward", [31], UPWARD, 0.46),
    ("edge", [32], UPWARD, 1.2),
]


def light_lines(rows):
    """Paints LIGHT_LINES into a plate (rows top first), after checking that they land on the
    light block's panel: every painted texel, and the texel of the next mip level holding it,
    clear of the rim (so neither linear filtering nor the mip chain carries a line onto it),
    the line across spanning the panel from edge to edge and the line upward reaching its top."""
    n = len(rows)
    p, q = LIGHT_RIM + LIGHT_BEVEL, L - LIGHT_RIM - LIGHT_BEVEL
    for _, cols, lines, _ in LIGHT_LINES:
        for k in list(cols) + list(lines):
            lo, hi = (k // 2 * 2) * L, (k // 2 * 2 + 2) * L  # the mip-1 texel, times n
            if lo < LIGHT_RIM * n or hi > (L - LIGHT_RIM) * n:
                raise ValueError(f"light_armor: painted texel {k} reaches the rim")
    across = [c for name, cols, _, _ in LIGHT_LINES if name == "across" for c in cols]
    upward = [r for name, _, lines, _ in LIGHT_LINES if name == "upward" for r in lines]
    if min(across) * L > p * n or (max(across) + 1) * L < q * n or (max(upward) + 1) * L < q * n:
        raise ValueError("light_armor: a painted line stops short of the panel's edge")
    for _, cols, lines, shade in LIGHT_LINES:
        for j in lines:
            for i in cols:
                r, g, b, a = rows[n - 1 - j][i]
                rows[n - 1 - j][i] = (clamp(r * shade), clamp(g * shade), clamp(b * shade), a)
    return rows


# ---------------------------------------------------------------------------------------------
# Face patterns: polygons in face coordinates (s, t, depth), s and t along the face's tangent
# axes, depth inward from the box surface. `facing` is the direction, in (s, t, out) with out =
# -depth, the polygon's front side looks to; its winding is set from it.

UP = (0, 0, 1)
LIGHT_RIM, LIGHT_BEVEL = 40, 30        # light block: rim width; bevel depth = width (45 degrees)


def light_face():
    rim, bevel = LIGHT_RIM, LIGHT_BEVEL
    p = rim + bevel                    # panel from p to L - p, at depth `bevel`
    q = L - p
    r0, r1 = rim, L - rim
    b = bevel
    return [
        # Rim at the box surface.
        ("plate", [(0, 0, 0), (L, 0, 0), (r1, r0, 0), (r0, r0, 0)], UP),
        ("plate", [(L, 0, 0), (L, L, 0), (r1, r1, 0), (r1, r0, 0)], UP),
        ("plate", [(L, L, 0), (0, L, 0), (r0, r1, 0), (r1, r1, 0)], UP),
        ("plate", [(0, L, 0), (0, 0, 0), (r0, r0, 0), (r0, r1, 0)], UP),
        # Bevel down to the panel.
        ("seam", [(r0, r0, 0), (r1, r0, 0), (q, p, b), (p, p, b)], UP),
        ("seam", [(r1, r0, 0), (r1, r1, 0), (q, q, b), (q, p, b)], UP),
        ("seam", [(r1, r1, 0), (r0, r1, 0), (p, q, b), (q, q, b)], UP),
        ("seam", [(r0, r1, 0), (r0, r0, 0), (p, p, b), (p, q, b)], UP),
        # The panel: one plate; its panel lines are painted into the texture (light_lines).
        ("plate", [(p, p, b), (q, p, b), (q, q, b), (p, q, b)], UP),
    ]


def rotate(polys, k):
    """Polygons turned k quarter turns counter-clockwise about the face's centre."""
    out = []
    for mat, pts, facing in polys:
        for _ in range(k):
            pts = [(L - t, s, d) for s, t, d in pts]
            facing = (-facing[1], facing[0], facing[2])
        out.append((mat, pts, facing))
    return out


def heavy_face():
    rim, bevel = 70, 60                # rim width; bevel depth = width (45 degrees)
    p = rim + bevel                    # panel from p to L - p, at depth `bevel`
    q = L - p
    w, n = rim, 30                     # notch: [w - n, w]^2 in the rim corner, against the bevel
    notch = 20                         # its depth (apex at its centre)
    c0, c1 = 440, 560                  # the brace arms' sides
    top = 30                           # the brace's top (depth)
    e0 = rim + top                     # where the brace top meets the bevel
    b = bevel
    side = [
        # Rim along the bottom edge, less the notches at its two ends.
        ("plate", [(0, 0, 0), (L, 0, 0), (L - w + n, w - n, 0), (L - w, w - n, 0), (L - w, w, 0),
                   (w, w, 0), (w, w - n, 0), (w - n, w - n, 0)], UP),
        # Bevel, notched where the brace arm runs up into it.
        ("seam", [(w, w, 0), (L - w, w, 0), (q, p, b), (c1, p, b), (c1, e0, top), (c0, e0, top),
                  (c0, p, b), (p, p, b)], UP),
        # A quarter of the panel floor.
        ("panel", [(p, p, b), (c0, p, b), (c0, c0, b), (p, c0, b)], UP),
        # A brace arm: its top, and its sides (vertical) down to the bevel and the floor.
        ("plate", [(c0, e0, top), (c1, e0, top), (c1, c0, top), (c0, c0, top)], UP),
        ("seam", [(c0, e0, top), (c0, p, b), (c0, c0, b), (c0, c0, top)], (-1, 0, 0)),
        ("seam", [(c1, e0, top), (c1, p, b), (c1, c0, b), (c1, c0, top)], (1, 0, 0)),
    ]
    # The notch in the rim corner: an inverted square pyramid.
    sq = [(w - n, w - n, 0), (w, w - n, 0), (w, w, 0), (w - n, w, 0)]
    apex = (w - n // 2, w - n // 2, notch)
    side += [("bolt", [sq[i], sq[(i + 1) % 4], apex], UP) for i in range(4)]
    polys = [poly for k in range(4) for poly in rotate(side, k)]
    polys.append(("plate", [(c0, c0, top), (c1, c0, top), (c1, c1, top), (c0, c1, top)], UP))
    return polys


MODELS = [
    {
        "name": "light_armor",
        "title": "bevelled light armour block with panel lines (painted on the panel)",
        "face": light_face,
        "budget": 20,
        "texture": ("light_armor_plate.png", (198, 203, 209), 0.035, 0.02, 17),
        "paint": light_lines,
        "materials": [
            ("plate", (1, 1, 1), True),
            ("seam", (Fraction("0.28"), Fraction("0.3"), Fraction("0.33")), False),
        ],
    },
    {
        "name": "heavy_armor",
        "title": "heavy armour block with a cross brace and rim-corner notches",
        "face": heavy_face,
        "budget": 100,
        "texture": ("heavy_armor_plate.png", (104, 110, 118), 0.045, 0.04, 71),
        "paint": lambda rows: rows,
        "materials": [
            ("plate", (1, 1, 1), True),
            ("panel", (Fraction("0.8"), Fraction("0.8"), Fraction("0.8")), True),
            ("seam", (Fraction("0.07"), Fraction("0.075"), Fraction("0.08")), False),
            ("bolt", (Fraction("0.04"), Fraction("0.042"), Fraction("0.045")), False),
        ],
    },
]


# ---------------------------------------------------------------------------------------------
# Small integer vector helpers.


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def newell(pts):
    """Twice the vector area of a polygon (exact for integer or Fraction points)."""
    n = [0, 0, 0]
    for i, a in enumerate(pts):
        b = pts[(i + 1) % len(pts)]
        n[0] += (a[1] - b[1]) * (a[2] + b[2])
        n[1] += (a[2] - b[2]) * (a[0] + b[0])
        n[2] += (a[0] - b[0]) * (a[1] + b[1])
    return tuple(n)


def to_box(face, s, t, depth):
    """Face coordinates to unit-box coordinates (integers, units of 1/L)."""
    axis, positive = FACES[face]
    pos = [0, 0, 0]
    pos[axis] = L - depth if positive else depth
    pos[(axis + 1) % 3] = s
    pos[(axis + 2) % 3] = t
    return tuple(pos)


def face_coords(face, pos):
    axis, _ = FACES[face]
    return pos[(axis + 1) % 3], pos[(axis + 2) % 3]


def on_segment(p, a, b):
    """p strictly between a and b on the segment."""
    if p == a or p == b or any(cross(sub(p, a), sub(b, a))):
        return False
    d = dot(sub(p, a), sub(b, a))
    return 0 < d < dot(sub(b, a), sub(b, a))


def project(pts, normal):
    """Drops the normal's largest axis; the 2D winding matches the 3D one seen from `normal`."""
    k = max(range(3), key=lambda i: abs(normal[i]))
    i, j = (k + 1) % 3, (k + 2) % 3
    flip = normal[k] < 0
    return [((p[j], p[i]) if flip else (p[i], p[j])) for p in pts]


def cross2(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def strictly_convex(pts2):
    n = len(pts2)
    return all(cross2(pts2[i - 1], pts2[i], pts2[(i + 1) % n]) > 0 for i in range(n))


def min_angle(a, b, c):
    def ang(o, u, v):
        du, dv = sub(u, o), sub(v, o)
        return math.atan2(abs(cross2((0, 0), du, dv)), dot(du, dv))

    return min(ang(a, b, c), ang(b, c, a), ang(c, a, b))


def ear_clip(pts2):
    """Triangulates a simple counter-clockwise polygon (collinear vertices allowed), taking the
    ear with the largest smallest angle each time. Returns index triples."""
    idx = list(range(len(pts2)))
    tris = []
    while len(idx) > 3:
        best = None
        for k in range(len(idx)):
            a, b, c = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            pa, pb, pc = pts2[a], pts2[b], pts2[c]
            if cross2(pa, pb, pc) <= 0:
                continue
            inside = False
            for m in idx:
                if m in (a, b, c) or pts2[m] in (pa, pb, pc):
                    continue
                pm = pts2[m]
                if cross2(pa, pb, pm) >= 0 and cross2(pb, pc, pm) >= 0 and cross2(pc, pa, pm) >= 0:
                    inside = True
                    break
            if inside:
                continue
            score = min_angle(pa, pb, pc)
            if best is None or score > best[0] + 1e-12:
                best = (score, k)
        if best is None:
            raise ValueError("polygon cannot be triangulated")
        k = best[1]
        tris.append((idx[k - 1], idx[k], idx[(k + 1) % len(idx)]))
        del idx[k]
    tris.append(tuple(idx))
    return tris


# ---------------------------------------------------------------------------------------------
# Building and writing a model.


def fmt_coord(c):
    """An integer coordinate in units of 1/L as an exact decimal: 0, 1, 0.04, 0.015."""
    whole, frac = divmod(c, L)
    return str(whole) if frac == 0 else f"{whole}.{frac:03d}".rstrip("0")


def fmt_float(x):
    s = f"{x:.6f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def fmt_frac(f):
    return fmt_float(float(f))


def build(model):
    """The model's polygons: (face, material, [box points]) with T-junctions resolved."""
    polys = []
    for face in range(6):
        positive = FACES[face][1]
        for mat, pts, facing in model["face"]():
            up = [(s, t, -d) for s, t, d in pts]
            if dot(newell(up), facing) < 0:
                pts = pts[::-1]
            elif dot(newell(up), facing) == 0:
                raise ValueError(f"{model['name']}: a polygon is edge-on to its facing")
            box = [to_box(face, *p) for p in pts]
            # The face map reverses orientation on the negative faces.
            polys.append((face, mat, box if positive else box[::-1]))
    points = sorted({p for _, _, pts in polys for p in pts})
    resolved = []
    for face, mat, pts in polys:
        out = []
        for i, a in enumerate(pts):
            b = pts[(i + 1) % len(pts)]
            out.append(a)
            mid = [p for p in points if on_segment(p, a, b)]
            mid.sort(key=lambda p: dot(sub(p, a), sub(b, a)))
            out.extend(mid)
        resolved.append((face, mat, out))
    return resolved


def write_model(model):
    """OBJ and MTL text of a model, and its triangle counts per face."""
    polys = build(model)
    verts, vts, vns = {}, {}, {}
    faces_out = {mat: [] for mat, _, _ in model["materials"]}
    per_face = [0] * 6
    for face, mat, pts in polys:
        n = newell(pts)
        length = math.sqrt(dot(n, n))
        vn = " ".join(fmt_float(x / length) for x in n)
        pts2 = project(pts, n)
        if strictly_convex(pts2):
            loops = [list(range(len(pts)))]
        else:
            loops = [list(t) for t in ear_clip(pts2)]
        per_face[face] += sum(len(loop) - 2 for loop in loops)
        for loop in loops:
            refs = []
            for k in loop:
                p = pts[k]
                vi = verts.setdefault(p, len(verts) + 1)
                s, t = face_coords(face, p)
                ti = vts.setdefault((s, t), len(vts) + 1)
                ni = vns.setdefault(vn, len(vns) + 1)
                refs.append(f"{vi}/{ti}/{ni}")
            faces_out[mat].append((face, "f " + " ".join(refs)))
    name = model["name"]
    total = sum(per_face)
    counts = ", ".join(f"{FACE_NAMES[f]} {per_face[f]}" for f in range(6))
    lines = [
        f"# dentlab {name}: a {model['title']}.",
        "# Written by scripts/make-models.py (which also checks it); do not edit by hand.",
        "# Unit box [0,1]^3, z up, counter-clockwise seen from outside. Each box face is a patch",
        "# of its own whose boundary is the face's square (its four edges, no vertex between",
        "# the corners); everything else is recessed.",
        "# Texture coordinates: the face's 2D coordinates (u along its first tangent axis, v",
        "# along its second; axes cycle x -> y -> z). Normals flat per planar region.",
        f"# Triangles: {total} ({counts}); budget {model['budget']} a face.",
        f"mtllib {name}.mtl",
        f"o {name}",
    ]
    lines += ["v " + " ".join(fmt_coord(c) for c in p) for p in verts]
    lines += [f"vt {fmt_coord(s)} {fmt_coord(t)}" for s, t in vts]
    lines += [f"vn {n}" for n in vns]
    for mat, _, _ in model["materials"]:
        if not faces_out[mat]:
            continue
        lines.append(f"usemtl {mat}")
        current = None
        for face, line in sorted(faces_out[mat], key=lambda x: x[0]):
            if face != current:
                lines.append(f"# {FACE_NAMES[face]}")
                current = face
            lines.append(line)
    obj = "\n".join(lines) + "\n"
    tex = model["texture"][0]
    mtl = [f"# dentlab {name} materials. Written by scripts/make-models.py."]
    for mat, kd, textured in model["materials"]:
        mtl += ["", f"newmtl {mat}", "Kd " + " ".join(fmt_frac(Fraction(c)) for c in kd)]
        if textured:
            mtl.append(f"map_Kd {tex}")
    return obj, "\n".join(mtl) + "\n", per_face


def outputs():
    """Every file the script writes: {file name: bytes}."""
    files = {}
    for model in MODELS:
        obj, mtl, _ = write_model(model)
        files[model["name"] + ".obj"] = obj.encode()
        files[model["name"] + ".mtl"] = mtl.encode()
        tex, base, streak, mottle, seed = model["texture"]
        files[tex] = png_bytes(model["paint"](brushed(base, seed, streak, mottle)))
    return files


# ---------------------------------------------------------------------------------------------
# Checking the written files.


class CheckError(Exception):
    pass


def parse_mtl(path):
    mats, current = {}, None
    with open(path, encoding="utf-8") as f:
        for no, line in enumerate(f, 1):
            words = line.split()
            if not words or words[0].startswith("#"):
                continue
            if words[0] == "newmtl":
                current = words[1]
                mats[current] = {"Kd": None, "map_Kd": None}
            elif current is None:
                raise CheckError(f"{path}:{no}: {words[0]} before any newmtl")
            elif words[0] == "Kd":
                mats[current]["Kd"] = [float(w) for w in words[1:4]]
            elif words[0] == "map_Kd":
                mats[current]["map_Kd"] = words[1]
    return mats


def check_png(path):
    with open(path, "rb") as f:
        head = f.read(33)
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        raise CheckError(f"{path}: not a PNG")
    w, h, depth, colour = struct.unpack(">IIBB", head[16:26])
    if (w, h) not in ((64, 64), (128, 128)) or depth != 8 or colour != 6:
        raise CheckError(f"{path}: {w}x{h}, depth {depth}, colour type {colour}; "
                         "expected 64x64 or 128x128 8-bit RGBA")


def parse_obj(path):
    """Reads a written OBJ: vertices (exact), texture coordinates (exact), normals, polygons
    (line, material, [(v, vt, vn)]), the materials used and the mtllib."""
    err = lambda no, why: CheckError(f"{path}:{no}: {why}")  # noqa: E731
    verts, vts, vns, polys = [], [], [], []
    mtllib, material, used = None, None, set()
    with open(path, encoding="utf-8") as f:
        lines = list(enumerate(f, 1))
    for no, line in lines:
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        tag, args = words[0], words[1:]
        try:
            if tag == "v":
                if len(args) != 3:
                    raise err(no, "a vertex needs 3 coordinates")
                p = tuple(Fraction(a) for a in args)
                for a, c in zip(args, p):
                    if not 0 <= c <= 1:
                        raise err(no, f"coordinate {a} outside the unit box")
                    if c in (0, 1) and a != str(c):
                        raise err(no, f"coordinate {a} on the box is not written as {c}")
                verts.append(p)
            elif tag == "vt":
                vts.append((Fraction(args[0]), Fraction(args[1])))
            elif tag == "vn":
                n = (float(args[0]), float(args[1]), float(args[2]))
                if abs(math.sqrt(sum(x * x for x in n)) - 1) > 1e-5:
                    raise err(no, "normal is not unit")
                vns.append(n)
            elif tag == "mtllib":
                mtllib = args[0]
            elif tag == "usemtl":
                material = args[0]
                used.add(material)
            elif tag == "f":
                if material is None:
                    raise err(no, "a face before any usemtl")
                refs = []
                for a in args:
                    parts = a.split("/")
                    if len(parts) != 3 or not all(parts):
                        raise err(no, f"{a}: every corner needs v/vt/vn")
                    vi, ti, ni = (int(x) - 1 for x in parts)
                    if not (0 <= vi < len(verts) and 0 <= ti < len(vts)
                            and 0 <= ni < len(vns)):
                        raise err(no, f"{a}: index out of range")
                    refs.append((vi, ti, ni))
                if len(refs) < 3:
                    raise err(no, "a face needs 3 corners")
                polys.append((no, material, refs))
            elif tag not in ("o", "g", "s"):
                raise err(no, f"unexpected {tag!r}")
        except (ValueError, IndexError, ZeroDivisionError):
            raise err(no, f"cannot read this {tag} line") from None
    if len(set(verts)) != len(verts):
        raise CheckError(f"{path}: a vertex is written twice")
    return verts, vts, vns, polys, used, mtllib


def check_model(model):
    """Checks one model's files on disk; returns the triangle counts per face and the volume."""
    path = os.path.join(OUT_DIR, model["name"] + ".obj")
    err = lambda no, why: CheckError(f"{path}:{no}: {why}")  # noqa: E731
    half = Fraction(1, 2)
    verts, vts, vns, polys, used, mtllib = parse_obj(path)

    # Materials and textures.
    if mtllib is None:
        raise CheckError(f"{path}: no mtllib")
    mtl_path = os.path.join(OUT_DIR, mtllib)
    mats = parse_mtl(mtl_path)
    for m in sorted(used):
        if m not in mats:
            raise CheckError(f"{path}: material {m} not in {mtl_path}")
        if mats[m]["Kd"] is None:
            raise CheckError(f"{mtl_path}: material {m} has no Kd")
        if mats[m]["map_Kd"]:
            check_png(os.path.join(OUT_DIR, mats[m]["map_Kd"]))
    if len(used) < 2:
        raise CheckError(f"{path}: fewer than two materials used")
    if not any(mats[m]["map_Kd"] for m in used) or all(mats[m]["map_Kd"] for m in used):
        raise CheckError(f"{path}: expected textured and untextured materials")

    # Polygons: planar, strictly convex, normal and texture coordinates; fan triangles.
    tris = []  # (line, face class, (v0, v1, v2))
    for no, _, refs in polys:
        pts = [verts[v] for v, _, _ in refs]
        n = newell(pts)
        if not any(n):
            raise err(no, "a degenerate polygon")
        for k in range(1, len(pts) - 1):
            tn = cross(sub(pts[k], pts[0]), sub(pts[k + 1], pts[0]))
            if any(cross(tn, n)) or dot(tn, n) <= 0:
                raise err(no, "polygon is not planar and strictly convex (its fan is not valid)")
        if len(pts) > 3 and not strictly_convex(project(pts, n)):
            raise err(no, "polygon is not strictly convex")
        length = math.sqrt(float(dot(n, n)))
        for _, _, ni in refs:
            if sum(float(a) / length * b for a, b in zip(n, vns[ni])) < 1 - 1e-6:
                raise err(no, "a normal does not match its polygon")
        for k in range(1, len(pts) - 1):
            tris.append((no, refs[0], refs[k], refs[k + 1]))

    # Face class of every triangle: the pyramid holding its centroid (strictly), and all its
    # corners in that closed pyramid.
    classes = []
    for no, *corner in tris:
        c = [sum(verts[v][i] for v, _, _ in corner) / 3 - half for i in range(3)]
        k = max(range(3), key=lambda i: abs(c[i]))
        if any(i != k and abs(c[i]) >= abs(c[k]) for i in range(3)):
            raise err(no, "a triangle's centroid is on a pyramid boundary")
        face = k * 2 + (c[k] > 0)
        for v, ti, _ in corner:
            d = [verts[v][i] - half for i in range(3)]
            if (d[k] > 0) != (c[k] > 0) or any(abs(d[i]) > abs(d[k]) for i in range(3)):
                raise err(no, f"a corner of the triangle leaves the {FACE_NAMES[face]} pyramid")
            if vts[ti] != tuple(Fraction(x) for x in face_coords(face, verts[v])):
                raise err(no, "a texture coordinate is not the face coordinate of its vertex")
        classes.append(face)

    # Manifold, watertight, consistently oriented.
    directed = {}
    for i, (no, *corner) in enumerate(tris):
        vs = [v for v, _, _ in corner]
        if not any(cross(sub(verts[vs[1]], verts[vs[0]]), sub(verts[vs[2]], verts[vs[0]]))):
            raise err(no, "a triangle of zero area")
        for k in range(3):
            e = (vs[k], vs[(k + 1) % 3])
            if e in directed:
                raise err(no, f"edge {e[0] + 1}-{e[1] + 1} used twice in one direction")
            directed[e] = i
    for (a, b), i in directed.items():
        if (b, a) not in directed:
            raise err(tris[i][0], f"edge {a + 1}-{b + 1} has no opposite (a hole or a flip)")
    links = {}
    for no, *corner in tris:
        vs = [v for v, _, _ in corner]
        for k in range(3):
            links.setdefault(vs[k], {})[vs[(k + 1) % 3]] = vs[(k + 2) % 3]
    for v, nxt in links.items():
        start = next(iter(nxt))
        cur, steps = nxt[start], 1
        while cur != start:
            if cur not in nxt or steps > len(nxt):
                raise CheckError(f"{path}: vertex {v + 1} is not manifold")
            cur, steps = nxt[cur], steps + 1
        if steps != len(nxt):
            raise CheckError(f"{path}: vertex {v + 1} is not manifold (two fans)")
    if len(links) != len(verts):
        raise CheckError(f"{path}: a vertex is used by no face")
    n_edges = len(directed) // 2
    if len(verts) - n_edges + len(tris) != 2:
        raise CheckError(f"{path}: not a sphere (V - E + F != 2)")
    volume = sum(dot(verts[a], cross(verts[b], verts[c])) for _, (a, _, _), (b, _, _), (c, _, _)
                 in tris) / 6
    if not 0 < volume < 1:
        raise CheckError(f"{path}: signed volume {float(volume)} not in (0, 1)")

    # Each face class: a disc bounded once, counter-clockwise, by the face's square; its
    # projection covers the square once.
    per_face = [0] * 6
    for face in range(6):
        axis, positive = FACES[face]
        plane = 1 if positive else 0
        mine = [t for t, cl in zip(tris, classes) if cl == face]
        per_face[face] = len(mine)
        edges = {}
        fverts = set()
        area = Fraction(0)
        for no, *corner in mine:
            vs = [v for v, _, _ in corner]
            fverts.update(vs)
            for k in range(3):
                edges[(vs[k], vs[(k + 1) % 3])] = no
            n = cross(sub(verts[vs[1]], verts[vs[0]]), sub(verts[vs[2]], verts[vs[0]]))
            out = n[axis] if positive else -n[axis]
            if out < 0:
                raise err(no, f"a triangle of face {FACE_NAMES[face]} faces inward")
            area += Fraction(out, 2)
        boundary = [(a, b) for (a, b) in edges if (b, a) not in edges]
        nxt = dict(boundary)
        if len(nxt) != len(boundary) or not boundary:
            raise CheckError(f"{path}: face {FACE_NAMES[face]}'s boundary is not one loop")
        start = boundary[0][0]
        cur, loop = nxt[start], [start]
        while cur != start:
            loop.append(cur)
            cur = nxt.get(cur)
            if cur is None or len(loop) > len(boundary):
                raise CheckError(f"{path}: face {FACE_NAMES[face]}'s boundary is not one loop")
        if len(loop) != len(boundary):
            raise CheckError(f"{path}: face {FACE_NAMES[face]}'s boundary is not one loop")
        if len(boundary) != 4:
            raise CheckError(f"{path}: face {FACE_NAMES[face]}'s boundary has vertices between "
                             "the box corners (a flat cube face beside it would not meet them)")
        loop_area = Fraction(0)
        for a, b in boundary:
            pa, pb = verts[a], verts[b]
            sa, ta = face_coords(face, pa)
            sb, tb = face_coords(face, pb)
            on_edge = lambda s, t: s in (0, 1) or t in (0, 1)  # noqa: E731
            same_line = (sa == sb and sa in (0, 1)) or (ta == tb and ta in (0, 1))
            if pa[axis] != plane or pb[axis] != plane or not on_edge(sa, ta) or not same_line:
                raise CheckError(f"{path}: face {FACE_NAMES[face]}'s boundary leaves its square")
            loop_area += (sa * tb - sb * ta) / 2
        # Seen from outside, counter-clockwise: the (s, t) frame is right-handed about the
        # outward normal on the positive faces, left-handed on the negative ones.
        if loop_area != (1 if positive else -1):
            raise CheckError(f"{path}: face {FACE_NAMES[face]}'s boundary does not run once, "
                             "counter-clockwise from outside, round its square")
        if area != 1:
            raise CheckError(f"{path}: face {FACE_NAMES[face]} covers {float(area)} of its "
                             "square in projection (expected 1: it overlaps or has gaps)")
        n_e = len({frozenset(e) for e in edges})
        if len(fverts) - n_e + len(mine) != 1:
            raise CheckError(f"{path}: face {FACE_NAMES[face]} is not a disc")
        if len(mine) > model["budget"]:
            raise CheckError(f"{path}: face {FACE_NAMES[face]} has {len(mine)} triangles, "
                             f"over the budget of {model['budget']}")
    return per_face, float(volume)


def png_pixels(data):
    """The header and the decompressed image data of a PNG (independent of the compressor)."""
    pos, ihdr, idat = 8, None, b""
    while pos + 8 <= len(data):
        (n,), tag = struct.unpack(">I", data[pos:pos + 4]), data[pos + 4:pos + 8]
        if tag == b"IHDR":
            ihdr = data[pos + 8:pos + 8 + n]
        elif tag == b"IDAT":
            idat += data[pos + 8:pos + 8 + n]
        pos += 12 + n
    try:
        return ihdr, zlib.decompress(idat)
    except zlib.error:
        return ihdr, None


def check():
    ok = True
    expected = outputs()
    for fname, data in sorted(expected.items()):
        path = os.path.join(OUT_DIR, fname)
        try:
            with open(path, "rb") as f:
                found = f.read()
                if fname.endswith(".png"):
                    found, data = png_pixels(found), png_pixels(data)
                if found != data:
                    print(f"{path}: not what scripts/make-models.py writes (run it)")
                    ok = False
        except OSError as e:
            print(f"{path}: {e.strerror}")
            ok = False
    for model in MODELS:
        try:
            per_face, volume = check_model(model)
        except (CheckError, OSError, ValueError) as e:
            print(f"error: {e}")
            ok = False
            continue
        counts = ", ".join(f"{FACE_NAMES[f]} {per_face[f]}" for f in range(6))
        print(f"{model['name']}: {sum(per_face)} triangles ({counts}; budget "
              f"{model['budget']} a face), volume {volume:.6f}, closed and manifold, "
              "each face a disc bounded by its square")
    return ok


def main():
    args = sys.argv[1:]
    if args not in ([], ["--check"]):
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    try:
        if not args:
            os.makedirs(OUT_DIR, exist_ok=True)
            for fname, data in outputs().items():
                with open(os.path.join(OUT_DIR, fname), "wb") as f:
                    f.write(data)
        return 0 if check() else 1
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())

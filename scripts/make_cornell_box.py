#!/usr/bin/env python3
"""Generate the default Cornell box scene for caustic.

Writes, in the "course-homework layout":

    datasets/cornell-box/cornell-box.obj
    datasets/cornell-box/cornell-box.mtl
    datasets/cornell-box/cornell-box.xml

Geometry is the Cornell Program of Computer Graphics "Cornell Box data"
(https://www.graphics.cornell.edu/online/box/data.html), in millimetres, used
verbatim except for the light, which is lowered from y = 548.8 to y = 548.7 so
that it does not coincide with the ceiling (the ceiling keeps its full quad).

Conventions of the emitted OBJ (mimicking the homework files):
  * one `o`/`g` group and one `usemtl` per part;
  * every face is a triangle (each quad v0 v1 v2 v3 is split into
    (v0 v1 v2) and (v0 v2 v3));
  * every triangle corner has its own `v`, `vt` and `vn` (nothing is shared);
  * winding is counter-clockwise seen from the side the surface faces, and
    each `vn` is the normalised geometric normal (v1-v0) x (v2-v0) of its
    triangle: into the room for floor/ceiling/walls, outward for the blocks,
    straight down (0,-1,0) for the light (lights emit only on that side);
  * UVs are planar 0..1 per quad: v0=(0,0) v1=(1,0) v2=(1,1) v3=(0,1).

If a published quad's corner order faces the wrong way, the corner order is
reversed (v0 v3 v2 v1); coordinates are never changed.  All of this is checked
with asserts, and the written OBJ is parsed back and checked again.

Usage:  python3 scripts/make_cornell_box.py [--out-dir DIR]
"""

import argparse
import math
from pathlib import Path

SOURCE = ('Cornell Program of Computer Graphics, "Cornell Box data", '
          'https://www.graphics.cornell.edu/online/box/data.html')

ROOM_CENTRE = (278.0, 274.4, 279.6)
LIGHT_Y = 548.7  # published 548.8, lowered a hair below the ceiling

# --------------------------------------------------------------------------
# Published measurements (corner order as published).
# --------------------------------------------------------------------------
FLOOR = [(552.8, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 559.2), (549.6, 0.0, 559.2)]
CEILING = [(556.0, 548.8, 0.0), (556.0, 548.8, 559.2), (0.0, 548.8, 559.2), (0.0, 548.8, 0.0)]
BACK_WALL = [(549.6, 0.0, 559.2), (0.0, 0.0, 559.2), (0.0, 548.8, 559.2), (556.0, 548.8, 559.2)]
RIGHT_WALL = [(0.0, 0.0, 559.2), (0.0, 0.0, 0.0), (0.0, 548.8, 0.0), (0.0, 548.8, 559.2)]  # green, x ~ 0
LEFT_WALL = [(552.8, 0.0, 0.0), (549.6, 0.0, 559.2), (556.0, 548.8, 559.2), (556.0, 548.8, 0.0)]  # red, x ~ 550
LIGHT = [(343.0, LIGHT_Y, 227.0), (343.0, LIGHT_Y, 332.0), (213.0, LIGHT_Y, 332.0), (213.0, LIGHT_Y, 227.0)]

SHORT_BLOCK = [
    [(130.0, 165.0, 65.0), (82.0, 165.0, 225.0), (240.0, 165.0, 272.0), (290.0, 165.0, 114.0)],  # top
    [(290.0, 0.0, 114.0), (290.0, 165.0, 114.0), (240.0, 165.0, 272.0), (240.0, 0.0, 272.0)],
    [(130.0, 0.0, 65.0), (130.0, 165.0, 65.0), (290.0, 165.0, 114.0), (290.0, 0.0, 114.0)],
    [(82.0, 0.0, 225.0), (82.0, 165.0, 225.0), (130.0, 165.0, 65.0), (130.0, 0.0, 65.0)],
    [(240.0, 0.0, 272.0), (240.0, 165.0, 272.0), (82.0, 165.0, 225.0), (82.0, 0.0, 225.0)],
]
TALL_BLOCK = [
    [(423.0, 330.0, 247.0), (265.0, 330.0, 296.0), (314.0, 330.0, 456.0), (472.0, 330.0, 406.0)],  # top
    [(423.0, 0.0, 247.0), (423.0, 330.0, 247.0), (472.0, 330.0, 406.0), (472.0, 0.0, 406.0)],
    [(472.0, 0.0, 406.0), (472.0, 330.0, 406.0), (314.0, 330.0, 456.0), (314.0, 0.0, 456.0)],
    [(314.0, 0.0, 456.0), (314.0, 330.0, 456.0), (265.0, 330.0, 296.0), (265.0, 0.0, 296.0)],
    [(265.0, 0.0, 296.0), (265.0, 330.0, 296.0), (423.0, 330.0, 247.0), (423.0, 0.0, 247.0)],
]
# Block bottoms are omitted: they sit on the floor and can never be seen.

# (object/group name, material, facing rule, quads)
#   facing rule: "room" = normal towards ROOM_CENTRE, "out" = away from the
#   part's own centroid, "down" = exactly (0,-1,0).
PARTS = [
    ("Floor", "Floor", "room", [FLOOR]),
    ("Ceiling", "Ceiling", "room", [CEILING]),
    ("BackWall", "BackWall", "room", [BACK_WALL]),
    ("RightWall", "RightWall", "room", [RIGHT_WALL]),
    ("LeftWall", "LeftWall", "room", [LEFT_WALL]),
    ("Light", "Light", "down", [LIGHT]),
    ("ShortBlock", "ShortBlock", "out", SHORT_BLOCK),
    ("TallBlock", "TallBlock", "out", TALL_BLOCK),
]

WHITE = (0.725, 0.71, 0.68)
MATERIALS = [  # name, Kd
    ("LeftWall", (0.63, 0.065, 0.05)),
    ("RightWall", (0.14, 0.45, 0.091)),
    ("Floor", WHITE),
    ("Ceiling", WHITE),
    ("BackWall", WHITE),
    ("ShortBlock", WHITE),
    ("TallBlock", WHITE),
    ("Light", (0.78, 0.78, 0.78)),
]

XML = """<?xml version="1.0" encoding="utf-8"?>
<camera type="perspective" width="512" height="512" fovy="39.3077">
\t<eye x="278.0" y="273.0" z="-800.0"/>
\t<lookat x="278.0" y="273.0" z="-799.0"/>
\t<up x="0.0" y="1.0" z="0.0"/>
</camera>
<light mtlname="Light" radiance="34.0, 24.0, 8.0"/>
"""

QUAD_UV = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
EXPECTED_TRIANGLES = 32  # 16 quads: 5 room + 1 light + 2 blocks * 5


# --------------------------------------------------------------------------
# Small vector helpers.
# --------------------------------------------------------------------------
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def normalize(a):
    n = math.sqrt(dot(a, a))
    assert n > 0.0, "degenerate triangle"
    return (a[0] / n, a[1] / n, a[2] / n)


def centroid(points):
    k = float(len(points))
    return tuple(sum(p[i] for p in points) / k for i in range(3))


def geometric_normal(p0, p1, p2):
    return normalize(cross(sub(p1, p0), sub(p2, p0)))


def fmt(x, digits):
    s = f"{x:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


# --------------------------------------------------------------------------
# Build triangles.
# --------------------------------------------------------------------------
def facing_ok(rule, normal, tri_centre, part_centre):
    if rule == "room":
        return dot(normal, sub(ROOM_CENTRE, tri_centre)) > 0.0
    if rule == "out":
        return dot(normal, sub(tri_centre, part_centre)) > 0.0
    if rule == "down":
        return normal[1] < 0.0
    raise ValueError(rule)


def check_triangle(rule, tri, part_centre):
    """Assert the stored normal matches the winding and faces the right way."""
    (p0, _, n0), (p1, _, n1), (p2, _, n2) = tri
    g = geometric_normal(p0, p1, p2)
    for n in (n0, n1, n2):
        assert abs(math.sqrt(dot(n, n)) - 1.0) < 1e-9, "normal not unit length"
        assert dot(n, g) > 1.0 - 1e-9, f"vn {n} disagrees with winding normal {g}"
    tc = centroid([p0, p1, p2])
    assert facing_ok(rule, g, tc, part_centre), f"{rule}: normal {g} faces the wrong way"
    if rule == "down":
        assert abs(g[0]) < 1e-12 and abs(g[2]) < 1e-12 and abs(g[1] + 1.0) < 1e-12, g
    if rule == "room":  # explicit form of the brief's check: towards the box centre
        assert dot(g, sub(ROOM_CENTRE, tc)) > 0.0


def build_parts():
    """Return [(name, material, rule, [triangle, ...])] with
    triangle = [(position, uv, normal)] * 3, and a list of reversed quads."""
    out = []
    reversed_quads = []
    for name, mtl, rule, quads in PARTS:
        part_centre = centroid([p for q in quads for p in q])
        if rule == "out":  # blocks: centre half-way up, bottoms are not listed
            part_centre = (part_centre[0], max(p[1] for q in quads for p in q) / 2.0, part_centre[2])
        tris = []
        for qi, quad in enumerate(quads):
            assert len(quad) == 4
            corners = list(zip(quad, QUAD_UV))
            g = geometric_normal(quad[0], quad[1], quad[2])
            if not facing_ok(rule, g, centroid(quad), part_centre):
                # Keep the coordinates, flip the corner order (and the UVs
                # with it, so the UV layout stays planar).
                corners = [corners[0], corners[3], corners[2], corners[1]]
                reversed_quads.append(f"{name}[{qi}]")
            for a, b, c in ((0, 1, 2), (0, 2, 3)):
                pts = [corners[a][0], corners[b][0], corners[c][0]]
                n = geometric_normal(*pts)
                tri = [(corners[i][0], corners[i][1], n) for i in (a, b, c)]
                check_triangle(rule, tri, part_centre)
                tris.append(tri)
        out.append((name, mtl, rule, part_centre, tris))
    return out, reversed_quads


# --------------------------------------------------------------------------
# Writers.
# --------------------------------------------------------------------------
def write_obj(path, parts):
    lines = [
        "# Cornell box -- default scene of caustic (course-homework layout).",
        f"# Measurements: {SOURCE}.",
        "# Units: millimetres. Light lowered from y=548.8 to y=548.7 (below the ceiling).",
        "# Generated by scripts/make_cornell_box.py -- edit the script, not this file.",
        "# Every face is a triangle; every corner has its own v/vt/vn; CCW winding;",
        "# vn = geometric normal: into the room, outward on the blocks, down on the light.",
        "",
        "mtllib cornell-box.mtl",
    ]
    base = 1  # OBJ indices are 1-based and global; v, vt, vn advance together
    for name, mtl, _rule, _c, tris in parts:
        lines += ["", f"o {name}", f"g {name}", f"usemtl {mtl}"]
        corners = [c for tri in tris for c in tri]
        lines += ["v " + " ".join(fmt(x, 4) for x in p) for p, _, _ in corners]
        lines += ["vt " + " ".join(fmt(x, 4) for x in uv) for _, uv, _ in corners]
        lines += ["vn " + " ".join(fmt(x, 6) for x in n) for _, _, n in corners]
        for t in range(len(tris)):
            idx = [base + 3 * t + k for k in range(3)]
            lines.append("f " + " ".join(f"{i}/{i}/{i}" for i in idx))
        base += len(corners)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8", newline="\n")


def write_mtl(path):
    lines = [
        "# Cornell box materials -- default scene of caustic (course-homework layout).",
        f"# Geometry measurements: {SOURCE}.",
        "# Diffuse albedos are the usual RGB approximations of the measured reflectances.",
        "# The light's emission is given in cornell-box.xml (<light mtlname=\"Light\" .../>).",
        "# Generated by scripts/make_cornell_box.py -- edit the script, not this file.",
    ]
    for name, kd in MATERIALS:
        lines += [
            "",
            f"newmtl {name}",
            "Kd " + " ".join(fmt(x, 4) for x in kd),
            "Ks 0 0 0",
            "Ns 1",
            "Ni 1",
        ]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8", newline="\n")


def write_xml(path):
    path.write_text(XML, encoding="utf-8", newline="\n")


# --------------------------------------------------------------------------
# Read-back verification of the written OBJ (independent of the builder).
# --------------------------------------------------------------------------
def verify_obj(path, parts):
    rule_of = {name: (rule, c) for name, _m, rule, c, _t in parts}
    v, vt, vn = [], [], []
    group = None
    mtl_of_group = {}
    n_tris = 0
    used = set()
    for raw in path.read_text(encoding="utf-8").splitlines():
        tok = raw.split()
        if not tok or tok[0].startswith("#"):
            continue
        if tok[0] == "v":
            v.append(tuple(map(float, tok[1:4])))
        elif tok[0] == "vt":
            vt.append(tuple(map(float, tok[1:3])))
        elif tok[0] == "vn":
            vn.append(tuple(map(float, tok[1:4])))
        elif tok[0] in ("o", "g"):
            group = tok[1]
        elif tok[0] == "usemtl":
            mtl_of_group[group] = tok[1]
        elif tok[0] == "f":
            assert len(tok) == 4, f"non-triangle face: {raw}"
            trip = [tuple(int(x) for x in t.split("/")) for t in tok[1:]]
            for a, b, c in trip:
                assert a == b == c, "corners must have their own v/vt/vn"
                assert a not in used, "vertex shared between corners"
                used.add(a)
            ps = [v[a - 1] for a, _, _ in trip]
            ns = [vn[c - 1] for _, _, c in trip]
            g = geometric_normal(*ps)
            for n in ns:
                # written normals are rounded to 6 decimals
                assert dot(normalize(n), g) > 1.0 - 1e-9, (group, n, g)
            rule, pc = rule_of[group]
            assert facing_ok(rule, g, centroid(ps), pc), (group, g)
            n_tris += 1
    assert len(v) == len(vt) == len(vn) == 3 * n_tris
    assert n_tris == EXPECTED_TRIANGLES, n_tris
    mtl_names = {m for m, _ in MATERIALS}
    assert set(mtl_of_group.values()) <= mtl_names
    return n_tris, len(v)


def main():
    repo = Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-dir", type=Path, default=repo / "datasets" / "cornell-box")
    args = ap.parse_args()
    args.out_dir.mkdir(parents=True, exist_ok=True)

    parts, reversed_quads = build_parts()
    n = sum(len(t) for *_, t in parts)
    assert n == EXPECTED_TRIANGLES, n

    obj = args.out_dir / "cornell-box.obj"
    mtl = args.out_dir / "cornell-box.mtl"
    xml = args.out_dir / "cornell-box.xml"
    write_obj(obj, parts)
    write_mtl(mtl)
    write_xml(xml)
    n_tris, n_verts = verify_obj(obj, parts)

    for name, _m, _r, _c, tris in parts:
        print(f"  {name:<10} {len(tris):2d} triangles, normal[0] = "
              + " ".join(fmt(x, 4) for x in tris[0][0][2]))
    print(f"reversed published corner order: {', '.join(reversed_quads) or 'none'}")
    print(f"wrote {obj} ({n_tris} triangles, {n_verts} corners), {mtl}, {xml}")


if __name__ == "__main__":
    main()

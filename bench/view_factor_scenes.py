#!/usr/bin/env python3
"""The view-factor benchmark family, written as View3D .vs3 files (format 3).

Every scene is deterministic (a fixed linear congruential generator, no library) and meshed
here into planar quads, each one S record: one surface = one facet = one patch, the same facets
and front sides for Lambert and View3D. Faces hidden by contact (a building's footprint, a leg's
top under a table) are left out, as a modeller would.

  box-in-box   closed cube room (16 facets per edge) around a floating box (8 per edge)
  room         6 x 4 x 3 m room: a table and two chairs on legs, a cabinet against a wall, an
               open bookshelf in a corner, a box on the table
  urban        N x N buildings of 6-24 m on a ground plane, 2 m facets, open sky
  fins         a heat sink: thin parallel plates standing on a base plate, open
  louvres      tilted thin slats in front of a wall, open

Usage: view_factor_scenes.py SCENE [--size N] -o FILE.vs3    (size: urban's N, fins' count)
"""
import argparse
import math
import os
import sys


class Lcg:
    """Numerical Recipes' 32-bit LCG: the same numbers on every machine and Python."""

    def __init__(self, seed):
        self.state = seed & 0xFFFFFFFF

    def uniform(self):
        self.state = (1664525 * self.state + 1013904223) & 0xFFFFFFFF
        return self.state / 2.0**32


class Vs3:
    def __init__(self, title, enclosed):
        self.title = title
        self.enclosed = enclosed
        self.vertices = {}
        self.order = []
        self.surfaces = []  # (vertex ids, name)

    def vertex(self, p):
        key = tuple(round(c, 9) + 0.0 for c in p)
        if key not in self.vertices:
            self.order.append(key)
            self.vertices[key] = len(self.order)
        return self.vertices[key]

    def quad(self, corners, name):
        self.surfaces.append(([self.vertex(c) for c in corners], name))

    def rect(self, origin, u, v, name, facet, nu=None, nv=None):
        """The rectangle origin + [0,1]u + [0,1]v, front side u x v, cut into quads no longer
        than facet (or nu x nv)."""
        lu, lv = math.sqrt(sum(c * c for c in u)), math.sqrt(sum(c * c for c in v))
        nu = nu or max(1, math.ceil(lu / facet - 1e-9))
        nv = nv or max(1, math.ceil(lv / facet - 1e-9))

        def at(a, b):
            return tuple(origin[k] + u[k] * a / nu + v[k] * b / nv for k in range(3))

        for b in range(nv):
            for a in range(nu):
                self.quad([at(a, b), at(a + 1, b), at(a + 1, b + 1), at(a, b + 1)], name)

    def box(self, lo, hi, name, facet, skip=()):
        """An axis-aligned box seen from outside; skip names faces left out (bottom, top,
        -x, +x, -y, +y)."""
        (x0, y0, z0), (x1, y1, z1) = lo, hi
        dx, dy, dz = x1 - x0, y1 - y0, z1 - z0
        faces = {
            "bottom": ((x0, y0, z0), (0, dy, 0), (dx, 0, 0)),
            "top": ((x0, y0, z1), (dx, 0, 0), (0, dy, 0)),
            "-x": ((x0, y0, z0), (0, 0, dz), (0, dy, 0)),
            "+x": ((x1, y0, z0), (0, dy, 0), (0, 0, dz)),
            "-y": ((x0, y0, z0), (dx, 0, 0), (0, 0, dz)),
            "+y": ((x0, y1, z0), (0, 0, dz), (dx, 0, 0)),
        }
        for side, (o, u, v) in faces.items():
            if side not in skip:
                self.rect(o, u, v, name, facet)

    def room(self, size, name, facet):
        """An axis-aligned room [0, size] seen from inside."""
        x, y, z = size
        self.rect((0, 0, 0), (x, 0, 0), (0, y, 0), name + "_floor", facet)
        self.rect((0, 0, z), (0, y, 0), (x, 0, 0), name + "_ceiling", facet)
        self.rect((0, 0, 0), (0, 0, z), (x, 0, 0), name + "_south", facet)
        self.rect((0, y, 0), (x, 0, 0), (0, 0, z), name + "_north", facet)
        self.rect((0, 0, 0), (0, y, 0), (0, 0, z), name + "_west", facet)
        self.rect((x, 0, 0), (0, 0, z), (0, y, 0), name + "_east", facet)

    def write(self, path, closure=True):
        """closure=False writes encl=0 even for a closed room: View3D then leaves its rows as
        computed instead of scaling them to sum to 1."""
        encl = 1 if self.enclosed and closure else 0
        lines = [f"T {self.title}", f"C encl={encl} list=0 eps=1.e-6", "F 3"]
        for i, p in enumerate(self.order, 1):
            lines.append(f"V {i} {p[0]:.9g} {p[1]:.9g} {p[2]:.9g}")
        for i, (ids, name) in enumerate(self.surfaces, 1):
            v = ids + [0] * (4 - len(ids))
            lines.append(f"S {i} {v[0]} {v[1]} {v[2]} {v[3]} 0 0 0.9 {name}")
        lines.append("End of data")
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            f.write("\n".join(lines) + "\n")
        os.replace(tmp, path)


def box_in_box(size):
    s = Vs3("closed cube room 4 m around a floating box 1.2 m", enclosed=True)
    n = 16 * size
    s.room((4, 4, 4), "room", 4 / n)
    s.box((1.4, 1.4, 1.2), (2.6, 2.6, 2.4), "box", 1.2 / (8 * size))
    return s


def table(s, x, y, w, d, h, name, facet, top=0.04, leg=0.05):
    s.box((x, y, h - top), (x + w, y + d, h), name + "_top", facet)
    for lx, ly in ((x, y), (x + w - leg, y), (x, y + d - leg), (x + w - leg, y + d - leg)):
        s.box((lx, ly, 0), (lx + leg, ly + leg, h - top), name + "_leg", facet, skip=("bottom", "top"))


def room(size):
    s = Vs3("6 x 4 x 3 m room with a table, chairs, a cabinet and a bookshelf", enclosed=True)
    f = 0.35 / size
    s.room((6, 4, 3), "room", f)
    table(s, 2.0, 1.5, 1.6, 0.9, 0.75, "table", f)
    s.box((2.5, 1.8, 0.75), (2.9, 2.1, 0.95), "box", f, skip=("bottom",))  # on the table
    for k, cx in enumerate((2.3, 3.0)):  # two chairs: a seat on legs and a back
        table(s, cx, 0.9, 0.45, 0.45, 0.45, f"chair{k}", f, top=0.03, leg=0.04)
        s.box((cx, 0.9, 0.45), (cx + 0.45, 0.93, 0.95), f"chair{k}_back", f, skip=("bottom",))
    s.box((4.8, 3.4, 0), (5.9, 4.0, 1.9), "cabinet", f, skip=("bottom", "+y"))  # against the north wall
    # an open bookshelf in the south-west corner: sides, back against the wall, four shelves
    x0, x1, y0, y1, hgt, t = 0.0, 1.2, 0.0, 0.35, 2.0, 0.02
    s.box((x0, y0, 0), (x0 + t, y1, hgt), "shelf_side", f, skip=("bottom", "-x", "-y"))
    s.box((x1 - t, y0, 0), (x1, y1, hgt), "shelf_side", f, skip=("bottom", "-y"))
    for k in range(4):
        z = 0.1 + k * 0.6
        s.box((x0 + t, y0, z), (x1 - t, y1, z + t), "shelf_board", f, skip=("-x", "+x", "-y"))
    return s


def urban(size):
    """size x size buildings 10 x 10 m on a 20 m pitch (10 m streets), heights 6-24 m in steps
    of 2 m, on a ground plane reaching 4 and 6 m beyond the outer buildings; 2 m facets, the
    footprints on the ground's grid."""
    s = Vs3(f"open urban block: {size} x {size} buildings on a ground plane", enclosed=False)
    rng = Lcg(2024 + size)
    pitch, foot, facet = 20, 10, 2
    extent = size * pitch
    heights = {}
    for bx in range(size):
        for by in range(size):
            heights[bx, by] = 6 + 2 * int(rng.uniform() * 10)
    # the ground, facet by facet, without the buildings' footprints
    cells = extent // facet
    for i in range(cells):
        for j in range(cells):
            x, y = i * facet, j * facet
            bx, by, rx, ry = x // pitch, y // pitch, x % pitch, y % pitch
            if 4 <= rx < 4 + foot and 4 <= ry < 4 + foot:
                continue
            s.quad([(x, y, 0), (x + facet, y, 0), (x + facet, y + facet, 0), (x, y + facet, 0)], "ground")
    for (bx, by), h in heights.items():
        x, y = bx * pitch + 4, by * pitch + 4
        s.box((x, y, 0), (x + foot, y + foot, h), f"bldg{bx}_{by}", facet, skip=("bottom",))
    return s


def fins(size):
    """size fins 1 m long, 0.1 m tall, 2 mm thick, 50 mm pitch, on a base plate."""
    s = Vs3(f"heat sink: {size} thin fins on a base plate", enclosed=False)
    pitch, t, h, length = 0.05, 0.002, 0.1, 1.0
    fl = 0.1  # facet length along the fins
    for k in range(size):
        x = k * pitch + (pitch - t) / 2
        s.rect((k * pitch, 0, 0), (x - k * pitch, 0, 0), (0, length, 0), "base", fl, nu=1)  # base strip left of the fin
        s.rect((x + t, 0, 0), ((k + 1) * pitch - x - t, 0, 0), (0, length, 0), "base", fl, nu=1)
        s.box((x, 0, 0), (x + t, length, h), f"fin{k}", fl, skip=("bottom",))
    return s


def louvres(size):
    """size slats 2 m long, 0.15 m deep, 5 mm thick, tilted 30 degrees, 0.12 m apart, 0.2 m in
    front of a wall 2 m wide; the wall's face and the slats radiate, the sky takes the rest."""
    s = Vs3(f"{size} tilted louvre slats in front of a wall", enclosed=False)
    wall_h = size * 0.12 + 0.2
    s.rect((0, 0, 0), (2, 0, 0), (0, 0, wall_h), "wall", 0.2)  # front side u x v: -y, the slats' side
    depth, t, tilt = 0.15, 0.005, math.radians(30)
    c, sn = math.cos(tilt), math.sin(tilt)
    for k in range(size):
        z = 0.1 + k * 0.12
        y0 = -0.2
        # slat cross-section: a thin rectangle tilted about the x axis, centred at (y0, z)
        d = (0, -depth * c, -depth * sn)  # across the slat, away from the wall and down
        n = (0, -t * sn, t * c)  # its thickness
        o = (0, y0 + depth * c / 2, z + depth * sn / 2)
        lo = (0, o[1] - n[1] / 2, o[2] - n[2] / 2)
        lx = (2, 0, 0)
        top = tuple(lo[i] + n[i] for i in range(3))
        far = tuple(lo[i] + d[i] for i in range(3))
        s.rect(top, d, lx, f"slat{k}", 0.25, nu=1)  # upper face, normal +n
        s.rect(lo, lx, d, f"slat{k}", 0.25, nv=1)  # lower face, -n
        s.rect(lo, n, lx, f"slat{k}", 0.25, nu=1)  # edge at the wall side, -d
        s.rect(far, lx, n, f"slat{k}", 0.25, nv=1)  # far edge, +d
    return s


SCENES = {"box-in-box": box_in_box, "room": room, "urban": urban, "fins": fins, "louvres": louvres}
DEFAULT_SIZE = {"box-in-box": 1, "room": 1, "urban": 4, "fins": 20, "louvres": 12}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene", choices=sorted(SCENES))
    p.add_argument("--size", type=int, help="urban: buildings per side; fins, louvres: count; others: mesh refinement")
    p.add_argument("-o", "--output", required=True)
    a = p.parse_args()
    size = a.size if a.size is not None else DEFAULT_SIZE[a.scene]
    if size < 1:
        sys.exit(f"view_factor_scenes.py: error: --size must be at least 1, got {size}")
    s = SCENES[a.scene](size)
    s.write(a.output)
    print(f"wrote {a.output}: {len(s.surfaces)} facets", file=sys.stderr)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Writes the models the cases and tests use (plain Python, no packages):

cases/models/pier.stl        a bridge pier with pointed cutwaters, tapering upwards (binary STL)
tests/models/box.stl         the unit cube, 12 triangles (binary STL)
tests/models/box_ascii.stl   the same, ASCII STL
tests/models/box.obj         the same, Wavefront OBJ
tests/models/icosphere.stl   the unit sphere as a subdivided icosahedron, 5120 triangles
tests/models/open.stl        the cube with one triangle removed (an open surface)
tests/models/flipped.stl     the cube with one triangle's winding reversed
tests/models/inverted.stl    the cube with every triangle's winding reversed
tests/models/truncated.stl   the binary cube cut short by 30 bytes
tests/models/degenerate.stl  the cube and one triangle of zero area
tests/models/box_mm.stl      a 500 mm cube written in millimetres (0 to 500)
tests/models/bowtie.csv      a 2D outline that crosses itself

Run from the repository root: python3 scripts/make_models.py
"""

import math
import os
import struct


def box(lo=(0.0, 0.0, 0.0), hi=(1.0, 1.0, 1.0)):
    """The 12 triangles of a box, counter-clockwise seen from outside."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0), (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (1, 2, 6, 5), (0, 4, 7, 3)]
    return [tuple(v[i] for i in t) for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]


def icosphere(levels):
    """The unit sphere: an icosahedron with each triangle split in four `levels` times."""
    p = (1 + 5 ** 0.5) / 2
    v = [(-1, p, 0), (1, p, 0), (-1, -p, 0), (1, -p, 0), (0, -1, p), (0, 1, p), (0, -1, -p), (0, 1, -p), (p, 0, -1), (p, 0, 1), (-p, 0, -1), (-p, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
             (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    unit = lambda a: tuple(x / math.sqrt(sum(y * y for y in a)) for x in a)
    tris = [tuple(unit(v[i]) for i in f) for f in faces]
    for _ in range(levels):
        mid = lambda a, b: unit(tuple((x + y) / 2 for x, y in zip(a, b)))
        tris = [t for a, b, c in tris for t in ((a, mid(a, b), mid(c, a)), (b, mid(b, c), mid(a, b)), (c, mid(c, a), mid(b, c)), (mid(a, b), mid(b, c), mid(c, a)))]
    return tris


def pier(length=0.12, width=0.04, height=0.2, nose=0.03, taper=0.8):
    """A bridge pier along x: a rectangle with a pointed cutwater (a triangle `nose` long) at
    each end, its plan shrinking by `taper` from the foot (z = 0) to the top."""
    half = 0.5 * length - nose
    plan = [(-half - nose, 0.0), (-half, -0.5 * width), (half, -0.5 * width), (half + nose, 0.0), (half, 0.5 * width), (-half, 0.5 * width)]
    foot = [(x, y, 0.0) for x, y in plan]
    top = [(taper * x, taper * y, height) for x, y in plan]
    n = len(plan)
    tris = []
    for i in range(n):
        j = (i + 1) % n
        tris += [(foot[i], foot[j], top[j]), (foot[i], top[j], top[i])]
    # the plan is convex: fans from its centre close the foot (facing down) and the top
    tris += [((0.0, 0.0, 0.0), foot[j], foot[i]) for i, j in ((i, (i + 1) % n) for i in range(n))]
    tris += [((0.0, 0.0, height), top[i], top[j]) for i, j in ((i, (i + 1) % n) for i in range(n))]
    return tris


def normal(t):
    a, b, c = t
    u = [b[k] - a[k] for k in range(3)]
    w = [c[k] - a[k] for k in range(3)]
    n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
    s = math.sqrt(sum(x * x for x in n)) or 1.0
    return tuple(x / s for x in n)


def binary_stl(tris):
    out = bytearray(b"sph model".ljust(80, b" "))
    out += struct.pack("<I", len(tris))
    for t in tris:
        out += struct.pack("<12fH", *normal(t), *t[0], *t[1], *t[2], 0)
    return bytes(out)


def ascii_stl(tris):
    lines = ["solid box"]
    for t in tris:
        lines.append("  facet normal {:e} {:e} {:e}".format(*normal(t)))
        lines.append("    outer loop")
        lines += ["      vertex {:e} {:e} {:e}".format(*v) for v in t]
        lines += ["    endloop", "  endfacet"]
    return "\n".join(lines + ["endsolid box", ""])


def obj(tris):
    index, vertices, faces = {}, [], []
    for t in tris:
        for v in t:
            if v not in index:
                index[v] = len(vertices) + 1
                vertices.append(v)
        faces.append(tuple(index[v] for v in t))
    return "".join("v {} {} {}\n".format(*v) for v in vertices) + "".join("f {} {} {}\n".format(*f) for f in faces)


def write(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def main():
    cube = box()
    write("cases/models/pier.stl", binary_stl(pier()))
    write("tests/models/box.stl", binary_stl(cube))
    write("tests/models/box_ascii.stl", ascii_stl(cube))
    write("tests/models/box.obj", obj(cube))
    write("tests/models/icosphere.stl", binary_stl(icosphere(4)))
    write("tests/models/open.stl", binary_stl(cube[:-1]))
    write("tests/models/flipped.stl", binary_stl(cube[:5] + [cube[5][::-1]] + cube[6:]))
    write("tests/models/inverted.stl", binary_stl([t[::-1] for t in cube]))
    write("tests/models/truncated.stl", binary_stl(cube)[:-30])
    write("tests/models/degenerate.stl", binary_stl(cube + [((0.5, 0.5, 0.0), (0.5, 0.5, 0.0), (0.7, 0.5, 0.0))]))
    write("tests/models/box_mm.stl", binary_stl(box((0.0, 0.0, 0.0), (500.0, 500.0, 500.0))))
    write("tests/models/bowtie.csv", "x,y\n0,0\n1,1\n1,0\n0,1\n")


if __name__ == "__main__":
    main()

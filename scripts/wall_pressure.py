#!/usr/bin/env python3
"""Wall particles' pressure against the hydrostatic pressure of the fluid above them.

    python scripts/wall_pressure.py OUT [--from T] [--to T]

OUT is a run's output folder (its snapshots.h5 and case.toml). For every snapshot and every
wall particle with fluid within three spacings, the fluid column above the particle is
eta - z_w, eta the highest fluid particle within three spacings across the vertical (the last
axis) of the wall particle's nearest fluid particle, and its hydrostatic pressure p_h = rho0 |g| (eta - z_w), taken no smaller than one
layer's, rho0 |g| dx. Prints, per snapshot, the largest wall pressure, the largest ratio
p_w / p_h and how many wall particles exceed 3 p_h; at the end the worst ratio over the
snapshots from --from to --to.
"""

import argparse
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np


def steps(snapshots):
    names = [k for k in snapshots if k.startswith("Step#")]
    return sorted(names, key=lambda s: int(s[5:]))


def ratios(group, dim, dx, rho0, g):
    """The ratio p_w / p_h of each wall particle near fluid, and their pressures."""
    axes = ["x", "y", "z"][:dim]
    pos = np.stack([group[a][:] for a in axes], axis=1)
    kind, p = group["kind"][:], group["p"][:]
    fluid, wall = pos[kind == 0], np.flatnonzero(kind == 1)
    out = []
    for w in wall:
        d = fluid - pos[w]
        r2 = np.einsum("ij,ij->i", d, d)
        nearest = np.argmin(r2)
        if r2[nearest] >= (3.0 * dx) ** 2:
            continue
        across = np.all(np.abs(fluid[:, :-1] - fluid[nearest, :-1]) <= 3.0 * dx, axis=1)
        eta = fluid[across, -1].max()
        p_h = max(rho0 * g * (eta - pos[w, -1]), rho0 * g * dx)
        out.append((p[w] / p_h, p[w]))
    return np.array(out).reshape(-1, 2)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=Path)
    parser.add_argument("--from", dest="t0", type=float, default=0.0)
    parser.add_argument("--to", dest="t1", type=float, default=float("inf"))
    args = parser.parse_args()
    case = tomllib.loads((args.out / "case.toml").read_text())
    dim = case.get("dimension", 2)
    dx = case["particles"]["spacing"]
    rho0 = case["fluid"]["density"]
    g = float(np.linalg.norm(case.get("forces", {}).get("gravity", [0.0])))
    if g == 0.0:
        sys.exit(f"{args.out / 'case.toml'}: forces.gravity is zero: no hydrostatic pressure to compare with")
    worst = (0.0, None)
    print(f"{'t (s)':>8} {'max p_w (Pa)':>13} {'max p_w/p_h':>12} {'over 3 p_h':>10}")
    with h5py.File(args.out / "snapshots.h5", "r") as f:
        for name in steps(f):
            group = f[name]
            t = float(group.attrs["TimeValue"])
            r = ratios(group, dim, dx, rho0, g)
            if len(r) == 0:
                continue
            top = r[:, 0].max()
            print(f"{t:8.4f} {r[:, 1].max():13.1f} {top:12.2f} {int((r[:, 0] > 3.0).sum()):10d}")
            if args.t0 <= t <= args.t1 and top > worst[0]:
                worst = (top, t)
    print(f"worst p_w/p_h from t = {args.t0} to {args.t1}: {worst[0]:.2f} at t = {worst[1]}")


if __name__ == "__main__":
    main()

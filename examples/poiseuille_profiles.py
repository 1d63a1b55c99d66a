"""Poiseuille flow from Python: SPH velocity profiles against the series at several times.

Runs cases/poiseuille.toml (Re = 50, L = 1 m, nu = 0.02 m²/s, L²/nu = 50 s) at a coarse spacing
with sph_py, and plots the background grid's row averages of u_x (markers) beside the series
solution (lines) at each reference time, into a PNG.

    pip install ./crates/sph-py matplotlib
    python examples/poiseuille_profiles.py            # writes docs/poiseuille_profiles.png
    python examples/poiseuille_profiles.py --spacing 0.02 --out profiles.png
"""

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import sph_py  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TIMES = [2.5, 5.0, 10.0, 15.0, 25.0, 75.0]  # 0.05, 0.1, 0.2, 0.3, 0.5 and 1.5 L²/nu


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spacing", type=float, default=0.05, help="particle spacing (m); default L/20")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "poiseuille_profiles.png", help="the PNG")
    args = parser.parse_args()

    sim = sph_py.Simulation.from_file(
        ROOT / "cases" / "poiseuille.toml",
        {"particles.spacing": args.spacing, "reference.times": TIMES, "time.t_end": TIMES[-1]},
    )
    start = time.perf_counter()
    sim.run()
    summary = sim.summary()
    print(
        f"{summary['particles']['fluid']} fluid particles, {summary['steps']} steps, "
        f"{time.perf_counter() - start:.1f} s; status {summary['status']}"
    )
    flow = sim.reference
    y = np.linspace(0.0, flow.width, 201)

    fig, ax = plt.subplots(figsize=(8.8, 5.2))
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(TIMES)))
    for profile, error, colour in zip(sim.profiles(), summary["errors"], colours):
        t = profile["time"]
        label = f"t = {t / flow.viscous_time:.2f} L²/ν (l2_rel {error['l2_rel']:.1e})"
        ax.plot(flow.velocity(y, t) / flow.scale, y / flow.width, color=colour, lw=1.2, label=label)
        ax.plot(profile["u_sph"] / flow.scale, profile["y"] / flow.width, "o", color=colour, ms=4, mfc="none")
        print(f"  {label}")
    ax.plot([], [], "ko", mfc="none", ms=4, label="SPH, row averages")
    ax.plot([], [], "k-", lw=1.2, label="series (eq. 14)")
    ax.set_xlabel("u / U₀")
    ax.set_ylabel("y / L")
    ax.set_xlim(0, 1.05)
    ax.set_ylim(0, 1)
    ax.set_title(f"Poiseuille flow, Re = 50, Δx = L/{round(flow.width / args.spacing)}")
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Resolution, time-step, wall-treatment and integrator studies of the channel cases.

Runs `sph` (target/release/sph; build it first with `cargo build --release`) on
cases/couette.toml and cases/poiseuille.toml and prints Markdown tables of l2_rel at each
reference time with particles, steps and wall time. Usage:

    scripts/channel_study.py [resolution|timestep|walls|all] [--case couette|poiseuille] [--to-steady] [--out DIR]
    scripts/channel_study.py reynolds [--case ...] [--re 0.01 50] [--n 20 30 40 50 60 80] [--set KEY=VALUE ...]

`reynolds`: nu = 0.01 m^2/s, L = 1 m, U0 = Re nu / L (Poiseuille: F = 8 nu U0 / L^2), run to
t = L^2/nu, with the observed order ln(e1/e2)/ln(n2/n1) between successive resolutions.
"""
import math
import argparse
import json
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPH = Path(__import__("os").environ.get("SPH", ROOT / "target" / "release" / "sph"))


def run(case, out, sets):
    args = [str(SPH), "run", str(ROOT / "cases" / f"{case}.toml"), "--quiet", "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    subprocess.run(args, check=False)
    return json.loads((out / "summary.json").read_text())


def table(title, rows):
    print(f"\n### {title}\n")
    times = [e["time"] for e in rows[0][1].get("errors", [])]
    head = ["run", "particles (fluid+wall)", "steps", "dt (s)", "wall (s)", "status"] + [f"l2_rel t={t:g}" for t in times]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for label, s in rows:
        errs = {e["time"]: e["l2_rel"] for e in s.get("errors", [])}
        cells = [label, f'{s["particles"]["fluid"]}+{s["particles"]["wall"]}', str(s["steps"]), f'{s["dt"]["max"]:.3g}', f'{s["wall_seconds"]:.1f}', s["status"]]
        cells += [f"{errs[t]:.2e}" if t in errs else "—" for t in times]
        print("| " + " | ".join(cells) + " |")


def reynolds(case, out, re_list, ns, extra):
    nu = 0.01
    for re in re_list:
        u0 = re * nu
        flow = [f"boundaries.upper_plate.motion={{ kind = 'translate', velocity = [{u0!r}, 0.0] }}"] if case == "couette" else [f"forces.body=[{8 * nu * u0!r}, 0.0]"]
        rows = []
        for n in ns:
            sets = flow + extra + [f"fluid.viscosity={nu!r}", f"fluid.max_speed={u0!r}", "time.t_end=100.0", "reference.times=[100.0]",
                           "averaging.t_start=100.0", f"particles.spacing={1.0 / n!r}", f"averaging.cell_size={1.0 / n!r}"]
            rows.append((n, run(case, out / f"{case}_re{re:g}_n{n}", sets)))
        print(f"\n### {case}: Re = {re:g}, t = L^2/nu, {' '.join(extra) or 'the case as shipped'}\n")
        print("| L/dx | particles (fluid+wall) | steps | wall (s) | status | l2_rel | observed order |")
        print("|---|---|---|---|---|---|---|")
        prev = None
        for n, s in rows:
            e = s["errors"][-1]["l2_rel"] if s.get("errors") else float("nan")
            order = f"{math.log(prev[1] / e) / math.log(n / prev[0]):.2f}" if prev and e > 0 else "—"
            print(f'| {n} | {s["particles"]["fluid"]}+{s["particles"]["wall"]} | {s["steps"]} | {s["wall_seconds"]:.1f} | {s["status"]} | {e:.3e} | {order} |')
            prev = (n, e)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("study", nargs="?", default="all", choices=["resolution", "timestep", "walls", "reynolds", "all"])
    p.add_argument("--out", default=str(ROOT / "out" / "study"))
    p.add_argument("--case", choices=["couette", "poiseuille"], help="one case only (default both)")
    p.add_argument("--to-steady", action="store_true", help="time-step and wall studies end at L^2/nu, not 1.5 L^2/nu")
    p.add_argument("--re", type=float, nargs="+", default=[0.01, 50.0], help="Reynolds numbers of the reynolds study")
    p.add_argument("--n", type=int, nargs="+", default=[20, 30, 40, 50, 60, 80], help="L/dx of the reynolds study")
    p.add_argument("--set", action="append", default=[], help="KEY=VALUE for every run of the reynolds study (e.g. walls.model=\"mirror\")")
    a = p.parse_args()
    short = ["time.t_end=50.0", "reference.times=[2.5, 5.0, 15.0, 50.0]", "averaging.t_start=50.0"] if a.to_steady else []
    out = Path(a.out)
    for case in [a.case] if a.case else ["couette", "poiseuille"]:
        if a.study == "reynolds":
            reynolds(case, out, a.re, a.n, a.set)
        if a.study in ("resolution", "all"):
            rows = []
            for n in [20, 30, 40, 50, 60]:
                rows.append((f"L/{n}", run(case, out / f"{case}_res{n}", [f"particles.spacing={1.0 / n!r}"])))
            table(f"{case}: resolution (adaptive dt, fixed wall particles, predictor-corrector)", rows)
        if a.study in ("timestep", "all"):
            rows = []
            for k, label in [(1, "dt"), (2, "dt/2"), (4, "dt/4")]:
                rows.append((f"{label} = {6e-4 / k:.3g}", run(case, out / f"{case}_dt{k}", [f"time.dt={6e-4 / k!r}"] + short)))
            table(f"{case}: time step at L/50", rows)
        if a.study in ("walls", "all"):
            rows = [
                ("fixed particles, PC", run(case, out / f"{case}_fixed", [] + short)),
                ("mirror, PC", run(case, out / f"{case}_mirror", ["walls.model=mirror"] + short)),
                ("Lennard-Jones, PC", run(case, out / f"{case}_lj", ["walls.model=lennard_jones"] + short)),
                ("fixed particles, RK4", run(case, out / f"{case}_rk4", ["time.integrator=rk4"] + short)),
                ("fixed, Monaghan eq. 10 (lattice K)", run(case, out / f"{case}_monaghan", ["fluid.viscous_term=monaghan"] + short)),
                ("fixed, Monaghan eq. 10 (continuum K)", run(case, out / f"{case}_monaghan_c", ["fluid.viscous_term=monaghan_continuum"] + short)),
            ]
            table(f"{case}: wall treatments, integrators and viscous terms at L/50", rows)


if __name__ == "__main__":
    main()

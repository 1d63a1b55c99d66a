#!/usr/bin/env python3
"""A dam-break run's surge front against Koshizuka & Oka's (1996) experimental points.

    python scripts/surge_front.py OUT

OUT is the output folder of a run with `reference.solution = "martin_moyce"` (its
dam_break.csv: t, T = t sqrt(2g/a), Z = front/a, tau, eta). Prints, at each of the points of
validation/dam_break/koshizuka_oka_1996_front.csv within the run, the run's Z (at its first
sample at or after T) beside theirs, and the RMS difference.
"""

import bisect
import csv
import math
import sys
from pathlib import Path

POINTS = Path(__file__).resolve().parent.parent / "validation" / "dam_break" / "koshizuka_oka_1996_front.csv"


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    path = Path(sys.argv[1]) / "dam_break.csv"
    if not path.exists():
        sys.exit(f"{path}: no such file (a run with reference.solution = \"martin_moyce\" writes it)")
    with path.open() as f:
        run = [(float(r["T"]), float(r["Z"])) for r in csv.DictReader(f)]
    times = [t for t, _ in run]
    rows = [line.split(",") for line in POINTS.read_text().splitlines() if line[:1].isdigit()]
    print(f"{'T':>6} {'Z K&O':>7} {'Z run':>7}")
    squares = []
    for t, z in ((float(a), float(b)) for a, b in rows):
        i = bisect.bisect_left(times, t)
        if i == len(run):
            break
        squares.append((run[i][1] - z) ** 2)
        print(f"{t:6.3f} {z:7.3f} {run[i][1]:7.3f}")
    print(f"rms over {len(squares)} points: {math.sqrt(sum(squares) / len(squares)):.4f}")


if __name__ == "__main__":
    main()

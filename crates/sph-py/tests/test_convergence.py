"""sph_py.convergence: a Poiseuille ladder L/10, L/20, L/40 to t = 2.5 s = 0.05 L²/nu.

Measured (predictor-corrector, adaptive dt, one core): l2_rel at t = 2.5 s of 2.14e-2, 5.58e-3
and 1.40e-3, an observed order of 1.97 (1.91 at t = 1.25 s); the three runs take about 2.5 s.
Halving the spacing here about quarters the error, as for a second-order discretisation of the
smooth start-up transient; the order is asserted above 1.5, clear of first order with room for
the time stepping and the walls to cost some of it.
"""

import csv
import json
import os
import subprocess
from pathlib import Path

import pytest

import sph_py
from conftest import channel_length

ROOT = Path(__file__).resolve().parents[3]
SPACINGS = [0.1, 0.05, 0.025]
T_END = 2.5
OVERRIDES = {"time.t_end": T_END, "reference.times": [T_END / 2, T_END], **channel_length("poiseuille", 1.2)}
COLUMNS = ["l2_rel_t1.25", "l2_rel_t2.5"]
KEYS = ["group", "spacing", "dt", "particles", "steps", "wall_seconds", "status", *COLUMNS]


@pytest.fixture(scope="module")
def study(cases, tmp_path_factory):
    out = tmp_path_factory.mktemp("convergence")
    return sph_py.convergence(cases / "poiseuille.toml", spacings=SPACINGS, overrides=OVERRIDES, out=out), out


def test_the_runs_have_the_csv_columns(study, cases):
    result, _ = study
    assert result["case"] == str(cases / "poiseuille.toml")
    assert [r["spacing"] for r in result["runs"]] == SPACINGS
    for run in result["runs"]:
        assert sorted(run) == sorted(KEYS)
        assert run["group"] == "poiseuille" and run["status"] == "ok" and run["dt"] is None
        assert run["steps"] > 0 and run["wall_seconds"] > 0


def test_the_error_falls_at_second_order(study):
    result, _ = study
    for column in COLUMNS:
        errors = [r[column] for r in result["runs"]]
        assert errors[0] > errors[1] > errors[2], f"{column}: {errors}"
    orders = {o["column"]: o for o in result["orders"]}
    assert sorted(orders) == COLUMNS
    for column, o in orders.items():
        assert (o["group"], o["over"], o["at"], o["runs"]) == ("poiseuille", "spacing", None, 3)
        assert o["order"] > 1.5, f"{column}: observed order {o['order']:.2f}"


def test_the_files_are_the_clis(study):
    result, out = study
    with open(out / "convergence.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == KEYS
    assert [float(r["spacing"]) for r in rows] == SPACINGS
    assert [r["dt"] for r in rows] == ["adaptive"] * 3
    assert json.loads((out / "convergence.json").read_text()) == result
    sph = Path(os.environ.get("SPH_BIN") or ROOT / "target" / "debug" / "sph")
    if not sph.exists():
        pytest.skip(f"{sph} is missing: build it with `cargo build -p sph-cli`")
    cli = out / "cli"
    sets = ["--set", f"time.t_end={T_END}", "--set", f"reference.times=[{T_END / 2}, {T_END}]"]
    for key, value in channel_length("poiseuille", 1.2).items():
        sets += ["--set", f"{key}={value}"]
    spacings = ",".join(map(str, SPACINGS))
    subprocess.run(
        [sph, "convergence", ROOT / "cases" / "poiseuille.toml", "--out", cli, "--spacings", spacings, *sets, "--quiet"],
        check=True,
    )
    assert (cli / "convergence.csv").read_text().splitlines()[0] == ",".join(KEYS)
    theirs = json.loads((cli / "convergence.json").read_text())
    assert [sorted(r) for r in theirs["runs"]] == [sorted(r) for r in result["runs"]]
    assert [sorted(o) for o in theirs["orders"]] == [sorted(o) for o in result["orders"]]


def test_the_default_ladder_and_compare(cases):
    # Δx₀ = L/50; L/25 and L/10 are the coarser spacings the channel holds a whole number of
    quick = {"time.t_end": 0.1, "reference.times": [0.1], **channel_length("poiseuille", 1.2)}
    result = sph_py.convergence(cases / "poiseuille.toml", overrides=quick)
    assert [r["spacing"] for r in result["runs"]] == [0.1, 0.04, 0.02]
    compare = {"time.integrator": ["predictor_corrector", "rk4"]}
    for spec in (compare, "time.integrator=predictor_corrector,rk4"):
        result = sph_py.convergence(cases / "poiseuille.toml", spacings=[0.1], dts=[5e-4], overrides=quick, compare=spec)
        groups = [(r["group"], r["dt"]) for r in result["runs"]]
        assert groups == [("time.integrator=predictor_corrector", 5e-4), ("time.integrator=rk4", 5e-4)]


def test_bad_input_raises_as_the_cli_says(cases, tmp_path, capsys):
    case = cases / "poiseuille.toml"
    with pytest.raises(sph_py.CaseError, match=f"^{case}: particles.spacing = 0.3: must divide"):
        sph_py.convergence(case, spacings=[0.3], overrides=channel_length("poiseuille", 3.0))
    with pytest.raises(FileNotFoundError, match=f"^{tmp_path / 'missing.toml'}: cannot read the case file: "):
        sph_py.convergence(tmp_path / "missing.toml", spacings=[0.1])
    with pytest.raises(ValueError, match="^compare: expected"):
        sph_py.convergence(case, compare="bad")
    with pytest.raises(TypeError, match="override time.t_end: a object has no TOML form"):
        sph_py.convergence(case, overrides={"time.t_end": object()})
    # not quiet: the CLI's progress lines on sys.stderr
    quick = {"time.t_end": 0.1, "reference.times": [0.1], **channel_length("poiseuille", 1.2)}
    sph_py.convergence(case, spacings=[0.1, 0.05], overrides=quick, quiet=False)
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("poiseuille: dx 1e-1, dt adaptive: 192 particles, ")
    assert lines[2].startswith("poiseuille: l2_rel_t0.1 observed order in spacing: ")

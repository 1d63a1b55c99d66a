"""The state before the first step: its pressure comes from its density, and the fluid's
positions, velocities and densities can be set from numpy, the run then that of a case
starting in that state (a checkpoint of step 0 with the same fields, resumed by `sph`)."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import sph_py
from conftest import channel_length

ROOT = Path(__file__).resolve().parents[3]
# a coarse Couette channel: 12 x 10 fluid particles
QUICK = {"particles.spacing": 0.1, "time.t_end": 0.2, "reference.times": [0.2], **channel_length("couette", 1.2)}


def tait(rho, rho0, c0, gamma=7.0):
    """p = B [(ρ/ρ₀)^γ − 1], B = ρ₀ c₀²/γ."""
    return rho0 * c0**2 / gamma * ((rho / rho0) ** gamma - 1.0)


@pytest.fixture
def couette(cases):
    return sph_py.Simulation.from_file(cases / "couette.toml", QUICK)


def fluid_rows(sim):
    return sim.summary()["particles"]["fluid"]


def new_state(sim):
    """Fluid positions, velocities and densities near the built ones, all different."""
    n = fluid_rows(sim)
    x, v, rho = sim.positions[:n], sim.velocities[:n], sim.density[:n]
    k = np.arange(n)
    x = x + 0.01 * np.stack([np.sin(k), np.cos(k)], axis=1)
    v = v + np.stack([x[:, 1], 0.01 * np.sin(3 * k)], axis=1)
    rho = rho * (1.0 + 1e-3 * np.cos(k))
    return x, v, rho


def test_the_first_state_has_the_pressure_of_its_density(cases):
    sim = sph_py.Simulation.from_file(cases / "dam_break.toml", {"particles.spacing": 0.05715 / 8})
    c0, rho = sim.summary()["sound_speed"], sim.density
    assert sim.steps == 0 and sim.pressure.max() > 0
    np.testing.assert_allclose(sim.pressure, tait(rho, 1000.0, c0), rtol=1e-12, atol=1e-9)


def test_assigned_fields_are_the_state(couette):
    n = fluid_rows(couette)
    walls = couette.positions[n:]
    x, v, rho = new_state(couette)
    couette.positions, couette.velocities, couette.density = x, v, rho
    np.testing.assert_array_equal(couette.positions[:n], x)
    np.testing.assert_array_equal(couette.velocities[:n], v)
    np.testing.assert_array_equal(couette.density[:n], rho)
    np.testing.assert_array_equal(couette.positions[n:], walls)
    # the pressure follows the density
    c0 = couette.summary()["sound_speed"]
    np.testing.assert_allclose(couette.pressure[:n], tait(rho, 1000.0, c0), rtol=1e-9)
    # lists convert as numpy.asarray does
    couette.density = [1000.0] * n
    assert np.all(couette.density[:n] == 1000.0) and np.all(couette.pressure[:n] == 0.0)


def test_the_run_is_that_of_a_case_starting_in_the_state(cases, tmp_path):
    sph = Path(os.environ.get("SPH_BIN") or ROOT / "target" / "debug" / "sph")
    if not sph.exists():
        pytest.skip(f"{sph} is missing: build it with `cargo build -p sph-cli`")
    sets = [a for k, v in QUICK.items() for a in ("--set", f"{k}={json.dumps(v)}")]
    command = [str(sph), "run", str(cases / "couette.toml"), "--quiet", "--out", str(tmp_path), *sets]
    # the checkpoint of step 0, its fluid rows replaced (at step 0 the particles are stored in
    # creation order, the fluid first), resumed to the end
    subprocess.run([*command, "--max-steps", "0"], check=True, timeout=60)
    msgpack = pytest.importorskip("msgpack")
    checkpoint = tmp_path / "checkpoint.bin"
    # the magic and the format version, then the checkpoint as MessagePack
    header, body = checkpoint.read_bytes()[:12], checkpoint.read_bytes()[12:]
    c = msgpack.unpackb(body)
    sim = sph_py.Simulation.from_file(cases / "couette.toml", QUICK)
    n, d = fluid_rows(sim), sim.dimension
    x, v, rho = new_state(sim)
    q = c["particles"]
    assert c["steps"] == 0 and q["id"][:n] == list(range(n))
    q["pos"][: n * d], q["vel"][: n * d], q["rho"][:n] = x.ravel().tolist(), v.ravel().tolist(), rho.tolist()
    checkpoint.write_bytes(header + msgpack.packb(c))
    subprocess.run([*command, "--resume", str(checkpoint)], check=True, timeout=60)
    resumed = json.loads((tmp_path / "summary.json").read_text())

    sim.positions, sim.velocities, sim.density = x, v, rho
    sim.run()
    s = sim.summary()
    assert s["steps"] == resumed["steps"] > 0
    assert s["state_checksum"] == resumed["state_checksum"]
    # and not that of the case as built
    built = sph_py.Simulation.from_file(cases / "couette.toml", QUICK)
    built.run()
    assert built.summary()["state_checksum"] != s["state_checksum"]


def test_bad_assignments_are_refused_and_change_nothing(couette):
    n, before = fluid_rows(couette), couette.velocities
    with pytest.raises(ValueError, match=rf"^velocities: an array of shape \[{len(before)}, 2\] where the fluid's {n} particles need \[{n}, 2\]"):
        couette.velocities = before
    with pytest.raises(ValueError, match=rf"^density: an array of shape \[3\] where the fluid's {n} particles need \[{n}\]"):
        couette.density = [1000.0] * 3
    bad = before[:n].copy()
    bad[7, 1] = np.nan
    with pytest.raises(ValueError, match=r"^velocities\[7\] = \[.*NaN\]: is not finite"):
        couette.velocities = bad
    with pytest.raises(ValueError, match=r"^density\[0\] = \[-1000\.0\]: is not positive"):
        couette.density = -couette.density[:n]
    x = couette.positions[:n]
    x[4, 1] = 2.0
    with pytest.raises(ValueError, match=r"^positions\[4\] = \[.*, 2.0\]: is outside the domain \[.*\] to \[.*\]"):
        couette.positions = x
    np.testing.assert_array_equal(couette.velocities, before)
    assert couette.positions[4, 1] < 1.0 and np.all(couette.density > 0)
    couette.step()
    with pytest.raises(ValueError, match=r"^velocities = values after step 1: can only be set before the first step"):
        couette.velocities = before[:n]
    with pytest.raises(AttributeError):
        del couette.density

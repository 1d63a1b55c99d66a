"""The Simulation API: building from files and text with overrides, stepping, the fields as
numpy arrays, the errors bad input raises (the CLI's messages), the GIL and Ctrl-C."""

import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import sph_py
from conftest import channel_length

# a small, quick Couette case: 12 x 10 fluid particles
QUICK = {"particles.spacing": 0.1, "time.t_end": 1.0, "reference.times": [0.5, 1.0], **channel_length("couette", 1.2)}

COUETTE_TEXT = """
[fluid]
density = 1000.0
viscosity = 0.02
max_speed = 1.0
[particles]
spacing = 0.1
[domain]
min = [0.0, 0.0]
max = [1.2, 1.0]
periodic = [true, false]
[blocks.fluid]
shape = "box"
min = [0.0, 0.0]
max = [1.2, 1.0]
[boundaries.lower]
shape = "box"
min = [0.0, 0.0]
max = [1.2, 1.0]
faces = ["-y"]
[boundaries.upper]
shape = "box"
min = [0.0, 0.0]
max = [1.2, 1.0]
faces = ["+y"]
velocity = [1.0, 0.0]
[walls]
model = "fixed_particles"
[time]
t_end = 1.0
"""


@pytest.fixture
def couette(cases):
    return cases / "couette.toml"


def test_from_file_with_overrides(couette):
    sim = sph_py.Simulation.from_file(couette, QUICK)
    s = sim.summary()
    assert s["case"] == "couette" and s["spacing"] == 0.1 and s["t_end"] == 1.0
    assert (s["particles"]["fluid"], sim.dimension, sim.time, sim.steps) == (120, 2, 0.0, 0)
    assert sim.t_end == 1.0 and not sim.finished and "couette" in repr(sim)
    # a path as a string works too
    assert sph_py.Simulation.from_file(str(couette), QUICK).summary()["particles"] == s["particles"]


def test_from_toml_names_the_case():
    assert sph_py.Simulation.from_toml(COUETTE_TEXT).summary()["case"] == "case"
    assert sph_py.Simulation.from_toml(COUETTE_TEXT, name="plates").summary()["case"] == "plates"
    assert sph_py.Simulation.from_toml(COUETTE_TEXT, {"name": "set"}, name="plates").summary()["case"] == "set"


def test_override_values_keep_their_python_types(cases, couette):
    # a string stays a string, where the CLI would read a bare 123 as an integer
    assert sph_py.Simulation.from_file(couette, {**QUICK, "name": "123"}).summary()["case"] == "123"
    with pytest.raises(sph_py.CaseError, match="name"):
        sph_py.Simulation.from_file(couette, {**QUICK, "name": 123})
    # numpy scalars and arrays, tuples, bools, dicts as inline tables
    sim = sph_py.Simulation.from_file(
        cases / "poiseuille.toml",
        {
            "particles.spacing": np.float64(0.1),
            **channel_length("poiseuille", 1.2),
            "dimension": np.int64(2),
            "forces.body": np.array([0.01, 0.0]),
            "reference.times": (0.5, 1.0),
            "time.t_end": 1,
            "walls": {"model": "mirror", "free_slip": False},
        },
    )
    s = sim.summary()
    assert (s["spacing"], s["dimension"], s["t_end"]) == (0.1, 2, 1.0)
    assert s["walls"] == "mirror" and "body_force" in s["passes"]
    np.testing.assert_allclose(sim.reference.steady(0.5), 0.01 / (8 * 0.02))  # F L²/(8 nu)


def test_step_and_run(couette):
    sim = sph_py.Simulation.from_file(couette, QUICK)
    assert sim.step() == 1 and sim.steps == 1 and sim.time > 0
    assert sim.step(5) == 5 and sim.steps == 6
    assert sim.step(0) == 0
    taken = sim.run(until=0.5)
    assert sim.time == 0.5 and sim.steps == 6 + taken
    assert sim.run(until=0.25) == 0  # a time already passed
    assert sim.run(max_steps=3) == 3
    sim.run()
    assert sim.time == 1.0 and sim.finished and sim.diagnosis is None
    assert sim.run() == 0 and sim.step() == 0  # the end time is never passed
    assert [e["time"] for e in sim.summary()["errors"]] == [0.5, 1.0]


def test_fields_are_numpy_arrays(couette):
    sim = sph_py.Simulation.from_file(couette, {**QUICK, **channel_length("couette", 1.2, 3), "forces.body": [0.0, 0.0, 0.0]})
    sim.step(10)
    s = sim.summary()
    n = s["particles"]["fluid"] + s["particles"]["wall"]
    x, v, kind = sim.positions, sim.velocities, sim.kind
    assert x.shape == v.shape == (n, 3) and x.dtype == v.dtype == np.float64
    assert sim.density.shape == sim.pressure.shape == sim.mass.shape == (n,)
    assert kind.dtype == np.uint8 and set(kind) == {0, 1}
    assert np.count_nonzero(kind == 0) == s["particles"]["fluid"]
    # the fluid fills the channel, the wall particles lie beyond its plates
    fluid, wall = x[kind == 0, 1], x[kind == 1, 1]
    assert fluid.min() > 0 and fluid.max() < 1
    assert np.all((wall < 0) | (wall > 1))
    # the upper wall moves at U0, the lower one rests
    np.testing.assert_array_equal(v[kind == 1, 0], np.where(x[kind == 1, 1] > 1, 1.0, 0.0))
    assert np.all(sim.density > 0) and np.all(sim.mass > 0)
    # the arrays are copies of the state
    x[:] = 0
    assert sim.positions.any()


def test_background_grid(couette):
    sim = sph_py.Simulation.from_file(couette, {**QUICK, "averaging.cell_size": 0.1, "averaging.t_start": 0.5})
    sim.run(until=0.25)
    # not averaging in time before t_start
    assert sim.averages(time_average=True) is None and sim.averaged_profile(time_average=True) is None
    sim.run()
    cells = sim.averages()
    assert cells["centre"].shape == cells["u"].shape == (len(cells["count"]), 2)
    assert cells["count"].sum() == sim.summary()["particles"]["fluid"]
    # a cell's average is that of the particles in it
    x, v, fluid = sim.positions, sim.velocities, sim.kind == 0
    i = np.argmax(cells["count"])
    inside = fluid & np.all(np.abs(x - cells["centre"][i]) < 0.05, axis=1)
    assert np.count_nonzero(inside) == cells["count"][i]
    np.testing.assert_allclose(cells["u"][i], v[inside].mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(cells["rho"][i], sim.density[inside].mean(), rtol=1e-12)
    np.testing.assert_allclose(cells["x"][i], x[inside].mean(axis=0), rtol=1e-12)
    profile = sim.averaged_profile()
    assert set(profile) == {"y", "y_particles", "u", "rho", "p", "count"}
    assert profile["count"].sum() == cells["count"].sum()
    assert sim.averaged_profile(time_average=True)["count"].sum() == pytest.approx(cells["count"].sum())


def test_no_background_grid_without_averaging():
    sim = sph_py.Simulation.from_toml(COUETTE_TEXT)
    assert sim.averages() is None and sim.averaged_profile() is None
    assert sim.reference is None and sim.profiles() == []


def test_a_missing_file(tmp_path):
    path = tmp_path / "missing.toml"
    with pytest.raises(FileNotFoundError, match=f"^{path}: cannot read the case file: "):
        sph_py.Simulation.from_file(path)
    with pytest.raises(IsADirectoryError, match=f"^{tmp_path}: cannot read the case file: "):
        sph_py.Simulation.from_file(tmp_path)


def test_errors_name_the_file_the_key_and_the_value(couette, tmp_path):
    with pytest.raises(sph_py.CaseError, match=f"^{couette}: particles.spacing = -0.1: must be"):
        sph_py.Simulation.from_file(couette, {"particles.spacing": -0.1})
    with pytest.raises(ValueError, match=f"^{couette}: override particles.spacin: unknown field `spacin`"):
        sph_py.Simulation.from_file(couette, {"particles.spacin": 0.1})
    with pytest.raises(ValueError, match="override walls.model: unknown variant `bogus`"):
        sph_py.Simulation.from_file(couette, {"walls.model": "bogus"})
    with pytest.raises(ValueError, match="override particles.spacing.x: particles.spacing is a value, not a table"):
        sph_py.Simulation.from_file(couette, {"particles.spacing.x": 1.0})
    bad = tmp_path / "bad.toml"
    bad.write_text("[fluid]\ndensity = \n")
    with pytest.raises(sph_py.CaseError, match=f"^{bad}: TOML parse error at line 2"):
        sph_py.Simulation.from_file(bad)
    bad.write_bytes(b"name = '\xff'\n")
    with pytest.raises(ValueError, match=f"^{bad}: cannot read the case file: "):
        sph_py.Simulation.from_file(bad)
    # without a file, the message names the case
    with pytest.raises(sph_py.CaseError, match="^case: TOML parse error"):
        sph_py.Simulation.from_toml("[fluid")
    with pytest.raises(sph_py.CaseError, match="^plates: fluid.viscosity = -1: must be"):
        sph_py.Simulation.from_toml(COUETTE_TEXT, {"fluid.viscosity": -1}, name="plates")
    with pytest.raises(TypeError, match="^plates: override fluid.viscosity: a NoneType has no TOML form"):
        sph_py.Simulation.from_toml(COUETTE_TEXT, {"fluid.viscosity": None}, name="plates")


def test_a_case_that_cannot_be_built_is_a_case_error(couette):
    # a background grid of 1e18 cells passes the case's checks but cannot be allocated
    with pytest.raises(sph_py.CaseError, match=f"^{couette}: "):
        sph_py.Simulation.from_file(couette, {**QUICK, "averaging.cell_size": 1e-9})


def test_type_errors(couette):
    with pytest.raises(TypeError, match=f"^{couette}: override particles.spacing: a NoneType has no TOML form"):
        sph_py.Simulation.from_file(couette, {"particles.spacing": None})
    with pytest.raises(TypeError, match="override forces.body: a object has no TOML form"):
        sph_py.Simulation.from_file(couette, {"forces.body": [0.0, object()]})
    with pytest.raises(TypeError, match="override keys are dotted paths as strings, not int"):
        sph_py.Simulation.from_file(couette, {1: 0.1})
    with pytest.raises(ValueError, match="override walls: table keys are strings, not int"):
        sph_py.Simulation.from_file(couette, {"walls": {1: "mirror"}})
    with pytest.raises(ValueError, match="does not fit in a 64-bit TOML integer"):
        sph_py.Simulation.from_file(couette, {"walls.layers": 2**64})
    with pytest.raises(TypeError):
        sph_py.Simulation.from_file(couette, ["particles.spacing=0.1"])
    with pytest.raises(TypeError):
        sph_py.Simulation.from_toml(b"bytes")
    sim = sph_py.Simulation.from_toml(COUETTE_TEXT)
    with pytest.raises(TypeError):
        sim.step("1")
    with pytest.raises(TypeError):
        sim.run(until="end")


def test_bad_step_counts_and_times():
    sim = sph_py.Simulation.from_toml(COUETTE_TEXT)
    with pytest.raises(ValueError, match="^n = -1: must be 0 or more"):
        sim.step(-1)
    with pytest.raises(ValueError, match="^max_steps = -2: must be 0 or more"):
        sim.run(max_steps=-2)
    with pytest.raises(ValueError, match="^until = nan"):
        sim.run(until=float("nan"))
    assert sim.steps == 0


def test_an_unstable_run_stops_with_a_diagnosis():
    # a fixed step far above the acoustic limit, accepted on request
    sim = sph_py.Simulation.from_toml(COUETTE_TEXT, {"time.dt": 0.1, "time.allow_unstable_dt": True})
    sim.run()
    s = sim.summary()
    assert sim.finished and sim.time < sim.t_end
    assert s["status"] == "unstable" and sim.diagnosis == s["diagnosis"]
    assert sim.run() == 0


def test_the_solver_runs_without_the_gil(couette):
    sim = sph_py.Simulation.from_file(couette, {"particles.spacing": 0.05, "time.t_end": 5.0, "reference.times": [5.0]})
    ticks = []
    worker = threading.Thread(target=sim.run)
    start = time.perf_counter()
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.005)
    worker.join()
    took = time.perf_counter() - start
    assert sim.finished and took > 0.2
    # with the GIL held, this thread could not have ticked while the solver ran
    assert len(ticks) >= 10, f"{len(ticks)} ticks in {took:.2f} s"


def test_ctrl_c_interrupts_a_run(couette):
    # a run of minutes, interrupted half a second in; it can go on afterwards
    script = textwrap.dedent(
        f"""
        import signal, sys, sph_py
        # Python leaves SIGINT ignored where it starts so, as a shell's background jobs do
        signal.signal(signal.SIGINT, signal.default_int_handler)
        sim = sph_py.Simulation.from_file({str(couette)!r}, {{"particles.spacing": 0.05}})
        print("running", flush=True)
        try:
            sim.run()
        except KeyboardInterrupt:
            before = sim.steps
            sim.step()
            print("interrupted", sim.time < sim.t_end, before > 0, sim.steps == before + 1, flush=True)
        """
    )
    with subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True) as child:
        try:
            assert child.stdout.readline().strip() == "running"
            time.sleep(0.5)
            child.send_signal(signal.SIGINT)
            out, _ = child.communicate(timeout=30)
        finally:
            child.kill()
    assert out.strip() == "interrupted True True True"
    assert child.returncode == 0

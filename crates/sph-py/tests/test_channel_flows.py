"""Couette and Poiseuille flow at two coarse resolutions, L/10 and L/20, against the series.

Each flow is run once per resolution to 0.5 L²/ν, stopping at 0.05, 0.1, 0.3 and 0.5 L²/ν to
compare the particles' velocities with the series computed here from the flow's parameters
(which the runs set themselves, as overrides). Floors: l2_rel <= 0.03 at L/10 and <= 0.01 at
L/20, and the error falls at least 2.5-fold from L/10 to L/20 (second order gives 4-fold): with
Morris's no-slip at every time; with the default quadratic one in the transient (t <= 0.1 L²/nu),
since nearer the steady state its L/10 error is already down to 2e-4 to 1e-3, where the rows
sliding past each other count (L/10 to L/20: 2.1 to 2.7-fold at 0.3 and 0.5 L²/nu, where Morris's
L/20 error is 1.6 to 37 times the quadratic one's).
"""

from functools import lru_cache

import numpy as np
import pytest

import sph_py
from conftest import channel_length

WIDTH, NU, U0 = 1.0, 0.02, 1.0  # L (m), nu (m²/s), the peak speed (m/s): Re = 50, L²/nu = 50 s
FORCE = 8 * NU * U0 / WIDTH**2  # Poiseuille's body force, eq. 15
PHYSICS = {
    "couette": {"boundaries.upper_plate.motion": {"kind": "translate", "velocity": [U0, 0.0]}},
    "poiseuille": {"forces.body": [FORCE, 0.0]},
}
SERIES = {
    "couette": lambda y, t: sph_py.couette(y, t, width=WIDTH, u0=U0, nu=NU),
    "poiseuille": lambda y, t: sph_py.poiseuille(y, t, width=WIDTH, force=FORCE, nu=NU),
}
TIMES = [2.5, 5.0, 15.0, 25.0]  # 0.05, 0.1, 0.3 and 0.5 L²/nu
T_AVERAGE = 15.0  # the background grid averages in time over [15, 25] s
FLOOR = {0.1: 0.03, 0.05: 0.01}
RUNS = [(flow, dx) for flow in PHYSICS for dx in FLOOR]


def l2_rel(u, exact):
    return np.linalg.norm(u - exact) / np.linalg.norm(exact)


def linf_rel(u, exact):
    return np.max(np.abs(u - exact)) / np.max(np.abs(exact))


@pytest.fixture(scope="module")
def channel(cases):
    """channel(flow, dx): the run, and (t, y, u_x) of its fluid particles at each of TIMES."""

    @lru_cache(maxsize=None)
    def run(flow, dx, no_slip=None):
        overrides = {
            "particles.spacing": dx,
            "fluid.viscosity": NU,
            **channel_length(flow, 12 * dx),
            **PHYSICS[flow],
            "time.t_end": TIMES[-1],
            "reference.times": TIMES,
            "averaging.cell_size": dx,
            "averaging.t_start": T_AVERAGE,
            **({"walls.no_slip": no_slip} if no_slip else {}),
        }
        sim = sph_py.Simulation.from_file(cases / f"{flow}.toml", overrides)
        snapshots = []
        for t in TIMES:
            sim.run(until=t)
            assert sim.time == t and sim.diagnosis is None
            fluid = sim.kind == 0
            snapshots.append((t, sim.positions[fluid, 1], sim.velocities[fluid, 0]))
        assert sim.finished
        return sim, snapshots

    return run


@pytest.mark.parametrize("flow, dx", RUNS)
def test_particles_follow_the_series(channel, flow, dx):
    _, snapshots = channel(flow, dx)
    for t, y, u in snapshots:
        error = l2_rel(u, SERIES[flow](y, t))
        assert error <= FLOOR[dx], f"t = {t} s: l2_rel {error:.3e}"


@pytest.mark.parametrize("flow, dx", RUNS)
def test_the_summary_reports_the_particles_errors(channel, flow, dx):
    sim, snapshots = channel(flow, dx)
    summary = sim.summary()
    assert summary["status"] == "ok" and summary["time"] == TIMES[-1]
    assert [e["time"] for e in summary["errors"]] == TIMES
    for e, (t, y, u) in zip(summary["errors"], snapshots):
        exact = SERIES[flow](y, t)
        assert e["field"] == "u"
        assert e["l2_rel"] == pytest.approx(l2_rel(u, exact), rel=1e-9)
        assert e["linf_rel"] == pytest.approx(linf_rel(u, exact), rel=1e-9)


@pytest.mark.parametrize("flow", PHYSICS)
@pytest.mark.parametrize("no_slip, t_max", [(None, 5.0), ("morris", TIMES[-1])])
def test_the_error_falls_with_the_spacing(channel, flow, no_slip, t_max):
    coarse, fine = (channel(flow, dx, no_slip)[0].summary()["errors"] for dx in (0.1, 0.05))
    for c, f in zip(coarse, fine):
        if c["time"] <= t_max:
            assert f["l2_rel"] * 2.5 <= c["l2_rel"], f"t = {c['time']} s: L/10 {c['l2_rel']:.3e}, L/20 {f['l2_rel']:.3e}"


@pytest.mark.parametrize("flow", PHYSICS)
def test_the_quadratic_no_slip_is_more_accurate_than_morris(channel, flow):
    default, morris = (channel(flow, 0.05, no_slip)[0].summary()["errors"] for no_slip in (None, "morris"))
    for q, m in zip(default, morris):
        assert q["l2_rel"] * 1.5 <= m["l2_rel"], f"t = {q['time']} s: quadratic {q['l2_rel']:.3e}, Morris {m['l2_rel']:.3e}"


@pytest.mark.parametrize("flow, dx", RUNS)
def test_profiles_follow_the_series(channel, flow, dx):
    sim, _ = channel(flow, dx)
    profiles = sim.profiles()
    assert [p["time"] for p in profiles] == TIMES
    for p in profiles:
        exact = SERIES[flow](p["y_particles"], p["time"])
        np.testing.assert_allclose(p["u_exact"], exact, rtol=0, atol=1e-12)
        # one particle row per cell row, all of the rows there, each near its cell's centre
        np.testing.assert_array_equal(p["y"], (np.arange(round(WIDTH / dx)) + 0.5) * dx)
        assert np.max(np.abs(p["y_particles"] - p["y"])) < 0.01 * dx
        assert np.max(np.abs(p["u_sph"] - exact)) <= FLOOR[dx] * U0, f"t = {p['time']} s"


@pytest.mark.parametrize("flow, dx", RUNS)
def test_the_time_average_follows_the_series(channel, flow, dx):
    sim, _ = channel(flow, dx)
    profile = sim.averaged_profile(time_average=True)
    y = profile["y"]
    # the mean of the series over [T_AVERAGE, t_end], by the trapezoidal rule
    u = SERIES[flow](y[:, None], np.linspace(T_AVERAGE, TIMES[-1], 401)[None, :])
    mean = (0.5 * (u[:, 1:] + u[:, :-1])).mean(axis=1)
    assert np.max(np.abs(profile["u"] - mean)) <= FLOOR[dx] * U0
    # the space average now is the last profile's
    now = sim.averaged_profile()
    np.testing.assert_allclose(now["u"], sim.profiles()[-1]["u_sph"], rtol=0, atol=1e-15)


@pytest.mark.parametrize("flow", PHYSICS)
def test_the_reference_is_the_case_flow(channel, flow):
    ref = channel(flow, 0.1)[0].reference
    assert ref.kind == flow and ref.width == WIDTH
    assert ref.scale == pytest.approx(U0, rel=1e-14)
    assert ref.viscous_time == pytest.approx(WIDTH**2 / NU, rel=1e-14)
    y = np.linspace(0, WIDTH, 11)
    np.testing.assert_array_equal(ref.velocity(y, 5.0), SERIES[flow](y, 5.0))

"""The series of sph_py (couette, poiseuille, ChannelFlow) from Python: vectorised over numpy
arrays as numpy broadcasts, and solutions of the start-up problems they describe."""

import numpy as np
import pytest

import sph_py

WIDTH, NU, U0 = 1.0, 0.02, 1.0
FORCE = 8 * NU * U0 / WIDTH**2
FLOWS = {
    "couette": sph_py.ChannelFlow.couette(width=WIDTH, u0=U0, nu=NU),
    "poiseuille": sph_py.ChannelFlow.poiseuille(width=WIDTH, force=FORCE, nu=NU),
}


def test_the_functions_are_the_flows_velocity():
    y, t = np.linspace(0, WIDTH, 21), 3.0
    np.testing.assert_array_equal(sph_py.couette(y, t, width=WIDTH, u0=U0, nu=NU), FLOWS["couette"].velocity(y, t))
    np.testing.assert_array_equal(
        sph_py.poiseuille(y, t, width=WIDTH, force=FORCE, nu=NU), FLOWS["poiseuille"].velocity(y, t)
    )


@pytest.mark.parametrize("flow", FLOWS.values(), ids=FLOWS)
def test_arrays_broadcast_as_in_numpy(flow):
    y, t = np.linspace(0, WIDTH, 7), np.array([0.5, 5.0, 50.0])
    grid = flow.velocity(y[None, :], t[:, None])
    assert grid.shape == (3, 7) and grid.dtype == np.float64
    for i, ti in enumerate(t):
        for j, yj in enumerate(y):
            assert grid[i, j] == flow.velocity(float(yj), float(ti))
    assert isinstance(flow.velocity(0.5, 5.0), float)
    assert flow.velocity([0.25, 0.5], 5).shape == (2,)  # lists and ints are taken too
    assert flow.velocity(np.float32(0.5), np.int64(5)) == flow.velocity(0.5, 5.0)
    with pytest.raises(ValueError, match="broadcast"):
        flow.velocity(np.zeros(3), np.zeros(4))


@pytest.mark.parametrize("flow", FLOWS.values(), ids=FLOWS)
def test_boundary_values_rest_and_steady_state(flow):
    top = U0 if flow.kind == "couette" else 0.0
    t = np.array([0.1, 1.0, 10.0, 100.0])
    np.testing.assert_allclose(flow.velocity(0.0, t), 0.0, atol=1e-14)
    np.testing.assert_allclose(flow.velocity(WIDTH, t), top, atol=1e-14)
    y = np.linspace(0.05, 0.95, 19)
    np.testing.assert_array_equal(flow.velocity(y, 0.0), np.zeros_like(y))
    late = 40 * flow.viscous_time
    np.testing.assert_allclose(flow.velocity(y, late), flow.steady(y), rtol=0, atol=1e-14)
    # the steady profiles: linear, and parabolic with its peak U0 at mid-channel
    expected = U0 * y / WIDTH if flow.kind == "couette" else FORCE / (2 * NU) * y * (WIDTH - y)
    np.testing.assert_allclose(flow.steady(y), expected, rtol=1e-14)
    assert flow.scale == pytest.approx(U0, rel=1e-14)


@pytest.mark.parametrize("flow", FLOWS.values(), ids=FLOWS)
def test_the_series_solve_the_diffusion_equation(flow):
    # u_t = nu u_yy (+ F), by central differences on a grid of (y, t)
    y = np.linspace(0.1, 0.9, 9)[None, :]
    t = np.array([1.0, 5.0, 20.0])[:, None]
    h, k = 1e-3, 1e-3
    u = lambda y, t: flow.velocity(y, t)  # noqa: E731
    u_t = (u(y, t + k) - u(y, t - k)) / (2 * k)
    u_yy = (u(y + h, t) - 2 * u(y, t) + u(y - h, t)) / h**2
    force = FORCE if flow.kind == "poiseuille" else 0.0
    np.testing.assert_allclose(u_t, NU * u_yy + force, rtol=0, atol=1e-5)


def test_flows_compare_and_print():
    assert FLOWS["couette"] == sph_py.ChannelFlow.couette(width=WIDTH, u0=U0, nu=NU)
    assert FLOWS["couette"] != FLOWS["poiseuille"]
    assert repr(FLOWS["poiseuille"]) == "ChannelFlow.poiseuille(width=1.0, force=0.16, nu=0.02)"


@pytest.mark.parametrize("width, nu", [(0.0, 0.02), (1.0, -0.02), (float("nan"), 0.02)])
def test_a_flow_needs_a_positive_width_and_viscosity(width, nu):
    with pytest.raises(ValueError, match="must be positive"):
        sph_py.ChannelFlow.couette(width=width, u0=U0, nu=nu)
    with pytest.raises(ValueError, match="must be positive"):
        sph_py.poiseuille(0.5, 1.0, width=width, force=FORCE, nu=nu)

"""The dam break (cases/dam_break.toml) at a/10 against Martin & Moyce's experiment, from the
summary's reference_errors: RMS differences of the front position x/a and of the column height
over the experiment's range of times."""

import numpy as np

import sph_py

A = 0.05715  # the column's width a (m)
TANK = (6 * A, 4 * A)  # the tank's length and side walls (m)


def test_front_and_height_follow_martin_and_moyce(cases):
    sim = sph_py.Simulation.from_file(cases / "dam_break.toml", {"particles.spacing": A / 10})
    sim.run()
    s = sim.summary()
    assert s["status"] == "ok" and sim.time == sim.t_end
    assert sim.time * np.sqrt(9.81 / A) >= 10, "ran to t sqrt(g/a) = 10"
    errors = {e["name"]: e for e in s["reference_errors"]}
    assert set(errors) == {"front", "front_t3", "height"}
    for e in errors.values():
        assert 0 <= e["range"][0] < e["range"][1]
    assert errors["front"]["rms"] <= 0.2, s["reference_errors"]
    assert errors["height"]["rms"] <= 0.05, s["reference_errors"]
    # no fluid particle has left the tank
    assert s["particles_lost"] == 0
    x = sim.positions[sim.kind == 0]
    assert np.all((x >= 0) & (x <= TANK)), (x.min(axis=0), x.max(axis=0))

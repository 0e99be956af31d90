"""initial.geostatic (Simulation.settle; docs/model.md, "A geostatic start"): the named phases
settle under their weight before t = 0 and start at rest with the stress that carries it; the
other phases wait, untouched."""

from __future__ import annotations

import numpy as np
import pytest

from sandbox.engine import Simulation

RHO, G, H = 1000.0, 9.81, 0.25
BLOCK = {
    "name": "block",
    "material": {"model": "elastic", "density": RHO, "bulk_modulus": 1.0e6, "shear_modulus": 1.0e6},
    "bodies": [{"shape": "box", "min": [0.25, 0.0], "max": [0.75, H]}],
}
DROP = {
    "name": "drop",
    "material": {"model": "fluid", "density": 500.0, "bulk_modulus": 1e5},
    "bodies": [{"shape": "box", "min": [0.4, 0.7], "max": [0.6, 0.8], "velocity": [0.0, -0.5]}],
}
SETTLE = {"geostatic": {"phases": ["block"], "duration": 0.2, "damping": 200.0, "ramp": 0.05}}


def block_state(sim):
    p = sim.particles("block")
    return p["v"], p["stress"][:, 1, 1], p["x"]


def test_the_settled_block_starts_at_rest_carrying_its_weight(make_scenario):
    """An elastic block on the floor (16 x 16 cells). The mean vertical stress that carries
    its weight is -rho g H / 2 = -1226.25 Pa. Measured: settled (516 steps), -1226.14 (9.2e-5
    off) with every particle at rest at t = 0 and the largest speed 2.4e-7 m/s at the end of
    the settling; as seeded, 0. The held drop above it is where and as fast as it was seeded."""
    plain = Simulation(make_scenario(phases=[BLOCK, DROP]))
    v0, syy0, _ = block_state(plain)
    assert plain.settled is None and np.all(syy0 == 0.0)
    drop0 = plain.particles("drop")
    sim = Simulation(make_scenario(phases=[BLOCK, DROP], initial=SETTLE))
    rec = sim.settled
    assert rec["phases"] == ["block"] and rec["time"] == pytest.approx(0.2) and rec["steps"] > 100
    assert rec["final_speed"] < 5e-7, rec
    v, syy, x = block_state(sim)
    assert sim.time == 0.0 and sim.steps == 0 and np.all(v == 0.0)
    assert syy.mean() == pytest.approx(-RHO * G * H / 2, rel=2e-4), syy.mean()
    drop = sim.particles("drop")
    assert np.array_equal(drop["x"], drop0["x"]) and np.array_equal(drop["v"], drop0["v"])
    assert sim.diagnostics()["drop"]["count"] == len(drop0["x"])


def test_a_settling_that_goes_unstable_is_a_build_error_naming_the_key(make_scenario):
    scn = make_scenario(phases=[BLOCK], time={"end": 0.05, "dt": 0.02}, initial=SETTLE)
    with pytest.raises(ValueError, match=r"^initial\.geostatic: the settling went unstable"):
        Simulation(scn)

"""simulation.py: live settings between steps, reset in place, a phase with no particles."""

import numpy as np
import pytest

from sandbox.engine import Simulation
from tests.engine.common import BASE_BLOCK, G, leaving_block


def test_reset_puts_the_scene_back_in_place(make_scenario):
    """Simulation.reset(): the same fields back at t = 0 exactly as built (particles that
    left through the open side back, the outflow counters zero, a live setting back to the
    scenario's), in the same Taichi program; the run after it is the run before it."""
    scn = leaving_block(make_scenario)
    sim = Simulation(scn)
    built, d0, gen = sim.particles("block", include_inactive=True), sim.initial, sim.generation
    runs = []
    for _ in range(2):
        sim.set_setting("damping", 5.0)
        sim.advance(until=0.1)
        runs.append((sim.particles("block", include_inactive=True), sim.diagnostics(), sim.steps))
        assert runs[-1][1]["block"]["outflow_mass"] > 0
        sim.reset()
        assert sim.time == 0.0 and sim.steps == 0 and sim.generation == gen
        assert float(sim.damping[None]) == scn.numerics.damping
        again = sim.particles("block", include_inactive=True)
        for k in built:
            np.testing.assert_array_equal(again[k], built[k], err_msg=k)
        assert sim.diagnostics() == d0 == sim.initial
    (p1, dg1, n1), (p2, dg2, n2) = runs
    assert n1 == n2
    for k in p1:
        np.testing.assert_allclose(p2[k], p1[k], rtol=1e-9, atol=1e-12, err_msg=k)
    assert dg2["block"]["outflow_mass"] == pytest.approx(dg1["block"]["outflow_mass"], rel=1e-9)


def test_live_settings_change_between_steps(make_scenario):
    sim = Simulation(make_scenario())
    sim.advance(until=0.02)
    sim.set_setting("damping", 200.0)
    sim.advance(until=0.04)
    v2 = sim.diagnostics()["block"]["vy"]
    assert v2 == pytest.approx(-G / 200.0, rel=0.05)  # heavy damping: terminal speed g / c
    sim.set_setting("damping", 0.0)
    sim.set_setting("gravity", [0.0, 0.0])
    sim.advance(until=0.05)
    assert sim.diagnostics()["block"]["vy"] == pytest.approx(v2, rel=1e-9)
    with pytest.raises(KeyError):
        sim.set_setting("bogus", 1.0)
    with pytest.raises(ValueError):
        Simulation(make_scenario(gravity=[0.0, 0.0])).set_setting("gravity", [0.0, -1.0])


def test_a_phase_with_no_particles_runs(make_scenario):
    scn = make_scenario(
        phases=[
            BASE_BLOCK,
            {
                "name": "speck",
                "material": {"model": "fluid", "density": 1.0, "bulk_modulus": 1.0},
                "bodies": [{"shape": "circle", "center": [0.1, 0.1], "radius": 0.001}],
            },
        ]
    )
    sim = Simulation(scn)
    assert sim.counts.tolist()[1] == 0
    sim.advance(until=0.02)
    d = sim.diagnostics()
    assert d["speck"]["mass"] == 0 and d["speck"]["vx"] == 0
    assert d["block"]["vy"] == pytest.approx(-G * sim.time, rel=1e-10)

"""boundaries.py: the walls (open sides let particles go and count the outflow, closed ones
hold them, no_slip and slip per phase)."""

import numpy as np
import pytest

from sandbox.engine import Simulation
from tests.engine.common import leaving_block


def test_open_side_lets_particles_go_and_counts_outflow(make_scenario):
    scn = leaving_block(make_scenario)
    sim = Simulation(scn)
    d0 = sim.initial["block"]
    sim.advance(until=0.1)
    d = sim.diagnostics()["block"]
    assert 0 < d["count"] < sim.counts[0]  # some left, some stayed
    assert d["outflow_mass"] > 0
    assert d["mass"] + d["outflow_mass"] == pytest.approx(d0["mass"], rel=1e-12)
    assert d["px"] + d["outflow_px"] == pytest.approx(d0["px"], rel=1e-10)
    assert d["py"] + d["outflow_py"] == pytest.approx(d0["py"], rel=1e-10)
    # a particle goes once its support has left the box (linear hats: one cell past the side)
    x = sim.particles("block")["x"]
    assert x[:, 0].max() <= 1.0 + sim.h
    assert "open_boundary" in sim.compiled_effects


def test_closed_sides_hold_particles_inside_and_count_them(make_scenario):
    """A particle past a closed side (as an overshooting step leaves it) is put back on the side
    and counted; nothing indexes outside the grid. Walls stop normal motion, so a stable step
    never gets there by itself: place the particles there, as the step would."""
    scn = make_scenario(
        gravity=[0.0, 0.0],
        numerics={"shape": "quadratic"},
        phases=[
            {
                "name": "block",
                "material": {"model": "fluid", "density": 1000.0, "bulk_modulus": 1e4},
                "bodies": [
                    {"shape": "box", "min": [0.8, 0.8], "max": [1.0, 1.0], "velocity": [1.0, 1.0]}
                ],
            }
        ],
    )
    sim = Simulation(scn)
    x = sim.x.to_numpy()
    x[:4] = [[1.03, 0.9], [0.9, 1.02], [1.01, 1.02], [1.0, 1.0]]  # within the ghost nodes
    sim.x.from_numpy(x)
    sim.advance(until=0.02)
    x = sim.particles("block")["x"]
    assert x.min() >= 0.0 and x.max() <= 1.0
    assert sim.diagnostics()["block"]["count"] == sim.counts[0]
    assert sim.clamp_counts()["block"] >= 4
    assert np.isfinite(sim.particles("block")["v"]).all()


def _sliding_pair(make_scenario, bottom, steps=5):
    """A solid block and a fluid block side by side on the floor, both moving along it at
    0.2, nothing else acting (no gravity, no coupling): the velocity of each one's bottom row
    of particles after a few steps (MUSL: both the grid update's walls and the remap's)."""
    scn = make_scenario(
        gravity=[0.0, 0.0],
        boundaries={"bottom": bottom},
        interaction={"volume_constraint": False},
        phases=[
            {
                "name": "block",
                "material": {
                    "model": "elastic",
                    "density": 1000.0,
                    "bulk_modulus": 1e5,
                    "shear_modulus": 1e5,
                },
                "bodies": [
                    {
                        "shape": "box",
                        "min": [0.125, 0.0],
                        "max": [0.375, 0.25],
                        "velocity": [0.2, 0.0],
                    }
                ],
            },
            {
                "name": "water",
                "material": {"model": "fluid", "density": 1000.0, "bulk_modulus": 1e5},
                "bodies": [
                    {"shape": "box", "min": [0.5, 0.0], "max": [0.75, 0.25], "velocity": [0.2, 0.0]}
                ],
            },
        ],
    )
    sim = Simulation(scn)
    if steps:
        sim.advance(steps=steps)
    out = {}
    for name in ("block", "water"):
        d = sim.particles(name, fields=("x", "v"))
        low = d["x"][:, 1] < 0.5 * sim.h
        out[name] = d["v"][low]
    return sim, out


def test_a_plain_no_slip_floor_pins_a_solid_and_lets_a_fluid_slide(make_scenario):
    """boundaries.bottom: no_slip holds a solid's nodes on the floor still, while a fluid
    (model fluid) only loses its flow into the floor: its bottom row keeps the tangential
    velocity it had, exactly (nothing else acts on it), and never moves into the floor."""
    sim, v = _sliding_pair(make_scenario, "no_slip")
    assert sim.walls[2] == (1, 0)  # bottom: block no_slip, water slip
    assert "walls_per_phase" in sim.compiled_effects
    assert np.allclose(v["water"][:, 0], 0.2, rtol=1e-9)
    assert np.allclose(v["water"][:, 1], 0.0, atol=1e-12)
    assert v["block"][:, 0].max() < 0.1  # held back by the wall nodes


def test_a_side_given_per_phase_can_pin_the_fluid_and_let_the_solid_slide(make_scenario):
    sim, v = _sliding_pair(make_scenario, {"water": "no_slip"})
    assert sim.walls[2] == (0, 1)  # the block, not named, slips
    assert np.allclose(v["block"][:, 0], 0.2, rtol=1e-6)
    assert v["water"][:, 0].max() < 0.1
    # every phase alike (as a single-phase scene's sides are): one kind per side, compiled
    sim, _ = _sliding_pair(make_scenario, {"water": "no_slip", "block": "no_slip"}, steps=0)
    assert sim.walls[2] == (1, 1) and "walls_per_phase" not in sim.compiled_effects

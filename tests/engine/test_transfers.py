"""transfers.py: P2G, the grid update and G2P keep free fall exact for every shape, update and
transfer; a fixed phase never moves."""

import numpy as np
import pytest

from sandbox.engine import Simulation
from tests.engine.common import G


@pytest.mark.parametrize(
    "shape,update,transfer",
    [
        ("linear", "musl", "flip"),
        ("linear", "usl", "flip"),
        ("linear", "musl", "pic"),
        ("quadratic", "musl", "apic"),
        ("gimp", "musl", "flip"),
        ("gimp", "usl", "apic"),
        ("quadratic", "musl", "flip"),
        ("quadratic", "usl", "pic"),
    ],
)
def test_free_fall_is_exact_for_every_shape_update_and_transfer(
    make_scenario, shape, update, transfer
):
    scn = make_scenario(numerics={"shape": shape, "update": update, "transfer": transfer})
    sim = Simulation(scn)
    m0 = sim.initial["block"]["mass"]
    sim.advance(until=0.05)
    d = sim.diagnostics()["block"]
    assert abs(d["vy"] + G * sim.time) / (G * sim.time) < 1e-10
    assert abs(d["vx"]) < 1e-12
    assert d["mass"] == pytest.approx(m0, rel=1e-14)
    assert sim.time == pytest.approx(0.05, rel=1e-12)


def test_fixed_phase_never_moves(make_scenario):
    scn = make_scenario(
        phases=[
            {
                "name": "stone",
                "fixed": True,
                "material": {
                    "model": "elastic",
                    "density": 2000.0,
                    "bulk_modulus": 1e6,
                    "shear_modulus": 1e6,
                },
                "bodies": [{"shape": "box", "min": [0.0, 0.0], "max": [1.0, 0.25]}],
            },
            {
                "name": "block",
                "material": {
                    "model": "elastic",
                    "density": 1000.0,
                    "bulk_modulus": 1e6,
                    "shear_modulus": 1e6,
                },
                "bodies": [{"shape": "box", "min": [0.375, 0.5], "max": [0.625, 0.75]}],
            },
        ]
    )
    sim = Simulation(scn)
    x0 = sim.particles("stone")["x"].copy()
    sim.advance(until=0.05)
    stone = sim.particles("stone")
    assert np.array_equal(stone["x"], x0)
    assert np.abs(stone["v"]).max() == 0.0
    assert sim.diagnostics()["block"]["vy"] == pytest.approx(-G * sim.time, rel=1e-10)
    assert "material:elastic" in sim.compiled_effects

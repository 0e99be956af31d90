"""runtime.py: Taichi's program (single precision re-initialises it; a scene built once the one
before is gone starts a fresh program)."""

import pytest
import taichi as ti

from sandbox.engine import Simulation, runtime
from tests.engine.common import BASE_BLOCK, G


def test_single_precision_runs_one_and_two_phase_scenes(make_scenario):
    """numerics.precision: f32 (Taichi is re-initialised for it; later f64 scenes re-initialise
    back). Free fall stays exact to f32 round-off; a two-phase drag scene runs and conserves."""
    try:
        sim = Simulation(make_scenario(numerics={"precision": "f32"}))
        assert sim.x.dtype == ti.f32
        sim.advance(until=0.05)
        assert sim.diagnostics()["block"]["vy"] == pytest.approx(-G * sim.time, rel=1e-5)
        pair = make_scenario(
            numerics={"precision": "f32"},
            gravity=[0.0, 0.0],
            interaction={"scheme": "svf_node", "drag": 50.0, "volume_constraint": False},
            phases=[
                BASE_BLOCK,
                {
                    "name": "fluid",
                    "material": {"model": "fluid", "density": 1.0, "bulk_modulus": 1e3},
                    "bodies": [
                        {
                            "shape": "circle",
                            "center": [0.5, 0.62],
                            "radius": 0.1,
                            "velocity": [1.0, 0.0],
                        }
                    ],
                },
            ],
        )
        sim = Simulation(pair)
        p0 = sum(d["px"] for d in sim.initial.values())
        sim.advance(until=0.05)
        d = sim.diagnostics()
        assert d["fluid"]["vx"] < 0.99 and d["block"]["vx"] > 0.0
        assert sum(x["px"] for x in d.values()) == pytest.approx(p0, rel=1e-4)
    finally:
        runtime.ensure("cpu", "f64")


def test_a_scene_built_again_starts_a_fresh_program_once_the_one_before_is_gone(make_scenario):
    """runtime.ensure_for: while a Simulation is alive the next one joins its Taichi program
    (both keep running); once none is alive the next starts a fresh program, where the kernel
    cache knows its kernels again (the same field ids) and the old fields are freed."""
    scn = make_scenario()
    a = Simulation(scn)
    b = Simulation(scn)  # a is alive: the same program
    assert b.generation == a.generation
    a.advance(steps=2)
    b.advance(steps=2)
    assert a.diagnostics()["block"]["vy"] == b.diagnostics()["block"]["vy"]
    gen = a.generation
    del a, b
    c = Simulation(scn)  # nothing alive: a fresh program
    assert c.generation == gen + 1
    c.advance(steps=2)
    assert c.diagnostics()["block"]["vy"] < 0.0

"""The showcase scenes show their phenomenon in their metrics, not only in pictures: the earth
dam seeps and its wetted downstream face sloughs while the same embankment dry stands."""
from __future__ import annotations

import math

import pytest

from sandbox.engine import Simulation
from sandbox.observe import make_observers
from sandbox.scenario import load_scenario

DRY = 'phases.water.bodies=[{shape: box, min: [0.0, 0.0], max: [0.05, 0.05]}]'


def run_metrics(name: str, overrides=()) -> dict:
    scn = load_scenario(name, list(overrides))
    sim = Simulation(scn)
    observers = make_observers(sim)
    while sim.time < scn.time.end - 1e-9:
        sim.advance(until=min(sim.time + scn.time.output_every, scn.time.end))
        for o in observers:
            o.sample(sim, None)
    out = {}
    for o in observers:
        out.update(o.finish(sim))
    return out


def check_earth_dam(wet: dict, dry: dict, toe_ratio: float) -> None:
    # the front advances along the base, in order, and most of the way across
    times = [wet["front_time.25"], wet["front_time.50"], wet["front_time.75"]]
    assert all(math.isfinite(t) for t in times) and times == sorted(times), wet
    assert wet["front_position"] > 0.9, wet
    # the wetted downstream face moves out; dry, the embankment stands
    assert wet["toe_displacement"] > 0.01, wet
    assert wet["toe_displacement"] > toe_ratio * max(dry["toe_displacement"], 1e-4), (wet, dry)
    assert wet["crest_settlement"] > 3 * dry["crest_settlement"], (wet, dry)
    assert dry["front_position"] == 0.0 and dry["toe_displacement"] < 0.005, dry


def test_earth_dam_seeps_and_its_wet_face_sloughs_ci_sized():
    """48 x 16 cells (the scene: 72 x 24). Measured: wet toe 0.041, dry 0.0008; crest
    settlement 0.056 against 0.009; the front at the downstream toe at t = 3.4 (before the
    water slid along the no-slip base: toe 0.018, the front at 93% of the base at t = 14)."""
    cells = "domain.cells=[48,16]"
    wet = run_metrics("earth_dam", [cells])
    dry = run_metrics("earth_dam", [cells, DRY])
    check_earth_dam(wet, dry, toe_ratio=8.0)


@pytest.mark.verification
def test_earth_dam_as_shipped():
    """The shipped size. Measured: breakthrough at t = 3.3; wet toe 0.091, dry 0.0014; crest
    settlement 0.093 against 0.019 (before the water slid along the no-slip base: breakthrough
    at t = 7.8, wet toe 0.056, crest 0.080)."""
    wet = run_metrics("earth_dam")
    dry = run_metrics("earth_dam", [DRY])
    check_earth_dam(wet, dry, toe_ratio=15.0)
    assert math.isfinite(wet["breakthrough_time"]) and wet["breakthrough_time"] < 12.0, wet


def test_a_source_emits_its_batches_on_time_with_the_bodies_area(make_scenario):
    """phases[].emit: a batch of the bodies at start and every interval after it; each holds
    the bodies' area (here a layer a third of the lattice spacing thick, which holds one row
    of lattice sites) at the phase's density."""
    scn = make_scenario(gravity=[0.0, 0.0], phases=[{
        "name": "rain", "material": {"model": "fluid", "density": 2.0, "bulk_modulus": 10.0},
        "bodies": [{"shape": "box", "min": [0.0, 0.885], "max": [1.0, 0.895],
                    "velocity": [0.0, -0.5]}],
        "emit": {"every": 0.02, "end": 0.05}}])
    sim = Simulation(scn)
    assert "emit" in sim.compiled_effects
    batch = sim.counts[0] // 3
    assert sim.counts[0] == 3 * batch and batch > 0          # t = 0, 0.02, 0.04
    d = sim.diagnostics()["rain"]
    assert d["count"] == batch and d["mass"] == pytest.approx(2.0 * 1.0 * 0.01, rel=1e-9)
    assert d["vy"] == pytest.approx(-0.5)
    sim.advance(until=0.019)
    assert sim.diagnostics()["rain"]["count"] == batch
    sim.advance(until=0.03)
    assert sim.diagnostics()["rain"]["count"] == 2 * batch
    sim.advance(until=0.05)
    d = sim.diagnostics()["rain"]
    assert d["count"] == 3 * batch and d["mass"] == pytest.approx(0.06, rel=1e-9)


NO_RAIN = ["phases.rain.emit.end=0",
           "phases.rain.bodies=[{shape: box, min: [2.9, 1.0], max: [2.92, 1.02]}]"]


def check_rain_slope(wet: dict, dry: dict, slide_ratio: float) -> None:
    assert wet["infiltration_fraction"] > 0.8, wet
    assert wet["infiltration_time.50"] < wet["infiltration_time.90"], wet
    assert wet["slide_displacement"] > 0.05, wet
    assert wet["slide_displacement"] > slide_ratio * max(dry["slide_displacement"], 1e-4), (
        wet, dry)
    assert dry["infiltration_depth"] == 0.0 and dry["slide_displacement"] < 0.01, dry


def test_rain_soaks_into_the_slope_and_it_slides_ci_sized():
    """48 x 20 cells (the scene: 72 x 30) to t = 10 (the scene: 16). Measured: the water soaks
    to half the plateau's depth at t = 4.1 and to 0.9 at 6.3; the face moves 0.072 with rain
    and 0.0008 without."""
    cells = ["domain.cells=[48,20]", "time.end=10"]
    wet = run_metrics("rain_slope", cells)
    dry = run_metrics("rain_slope", [*cells, *NO_RAIN])
    check_rain_slope(wet, dry, slide_ratio=10.0)


@pytest.mark.verification
def test_rain_slope_as_shipped():
    """Measured: half the plateau's depth at t = 4.0, 0.9 at 6.2; the face moves 0.193 with rain
    and 0.0009 without."""
    wet = run_metrics("rain_slope")
    dry = run_metrics("rain_slope", NO_RAIN)
    check_rain_slope(wet, dry, slide_ratio=50.0)

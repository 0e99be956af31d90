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
    """48 x 16 cells (the scene: 72 x 24). Measured: wet toe 0.0153, dry 0.0008; crest
    settlement 0.055 against 0.009; front at 95% of the base at t = 14."""
    cells = "domain.cells=[48,16]"
    wet = run_metrics("earth_dam", [cells])
    dry = run_metrics("earth_dam", [cells, DRY])
    check_earth_dam(wet, dry, toe_ratio=8.0)


@pytest.mark.verification
def test_earth_dam_as_shipped():
    """The shipped size. Measured: breakthrough at t = 8.0; wet toe 0.052, dry 0.0014; crest
    settlement 0.079 against 0.019."""
    wet = run_metrics("earth_dam")
    dry = run_metrics("earth_dam", [DRY])
    check_earth_dam(wet, dry, toe_ratio=15.0)
    assert math.isfinite(wet["breakthrough_time"]) and wet["breakthrough_time"] < 12.0, wet

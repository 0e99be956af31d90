"""The showcase scenes show their phenomenon in their metrics, not only in pictures: the earth
dam seeps and its wetted downstream face sloughs while the same embankment dry stands."""

from __future__ import annotations

import math

import pytest

from sandbox.engine import Simulation
from sandbox.observe import make_observers
from sandbox.scenario import load_scenario
from sandbox.verify import entry
from tests.verify.verified import checked

(DRY,) = entry("earth_dam_dry").sets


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


def check_earth_dam(
    wet: dict, dry: dict, toe_min: float, toe_ratio: float, crest_ratio: float, dry_toe: float
) -> None:
    # the front advances along the base, in order, and most of the way across
    times = [wet["front_time.25"], wet["front_time.50"], wet["front_time.75"]]
    assert all(math.isfinite(t) for t in times) and times == sorted(times), wet
    assert wet["front_position"] > 0.9, wet
    # the wetted downstream face moves out; dry (and settled: initial.geostatic), the
    # embankment stands
    assert wet["toe_displacement"] > toe_min, wet
    assert wet["toe_displacement"] > toe_ratio * max(dry["toe_displacement"], 1e-4), (wet, dry)
    assert wet["crest_settlement"] > crest_ratio * max(dry["crest_settlement"], 1e-4), (wet, dry)
    assert dry["front_position"] == 0.0 and dry["toe_displacement"] < dry_toe, dry


@pytest.mark.verification  # 40 s of CPU; the fast tier keeps the start of it, below
def test_earth_dam_seeps_and_its_wet_face_sloughs_ci_sized():
    """48 x 16 cells (the scene: 72 x 24), settled before t = 0 as the scene is. It passes with
    the tension cut-off on by default; the figures here were measured before.
    Measured: wet toe 0.0088, dry 4.3e-9; crest settlement 0.043 against 2.0e-7; the front
    across the whole base at t = 14 (breakthrough at 14.0). Without the geostatic start, on the
    same engine: wet toe 0.018, dry 7.9e-4, crest 0.054 against 0.0093, breakthrough at 13.3 (the
    dry figures were the drop, and the drop's plastic strain had loosened the face).
    With the water sliding along the no-slip base (per-phase walls), measured without the
    geostatic start: wet toe 0.041, dry 0.0008; crest settlement 0.056 against 0.009; the
    front at the downstream toe at t = 3.4 (before the water slid along the no-slip base:
    toe 0.018, the front at 93% of the base at t = 14)."""
    cells = "domain.cells=[48,16]"
    wet = run_metrics("earth_dam", [cells])
    dry = run_metrics("earth_dam", [cells, DRY])
    check_earth_dam(wet, dry, toe_min=0.0044, toe_ratio=44.0, crest_ratio=215.0, dry_toe=8.6e-9)


def test_earth_dam_starts_to_seep_along_its_base():
    """The fast tier's guard of the ci-sized run above (which goes to t = 14, wet and dry):
    the same 48 x 16 cells to t = 2, where the front has crossed a quarter, half and three
    quarters of the base in order (measured at t = 0.3, 1.0 and 1.5; at 0.958 of the base by
    t = 2). The dry embankment at rest is test_a_geostatic_start_leaves_the_dry_embankment_at_
    rest's."""
    wet = run_metrics("earth_dam", ["domain.cells=[48,16]", "time.end=2.0"])
    times = [wet["front_time.25"], wet["front_time.50"], wet["front_time.75"]]
    assert all(math.isfinite(t) for t in times), wet
    assert times == sorted(times) and times[0] > 0.0, wet
    assert wet["front_position"] > 0.75, wet


@pytest.mark.xdist_group("earth_dam")  # one worker: the tests share its runs
@pytest.mark.verification
def test_earth_dam_as_shipped():
    """The shipped size: every figure of the page's earth_dam and earth_dam_dry rows within
    the registry's targets and records (docs/verification.md), and the wet dam's motion against the dry
    one's, each bound half of what was measured with the water at 4 x 4 (breakthrough at t =
    2.0, wet toe 0.047 against dry 8.0e-5, crest settlement 0.036 against 9.3e-4). With the
    water at 2 x 2, before the tension cut-off was on: breakthrough at t = 2.8, wet toe 0.095,
    crest settlement 0.078. Earlier engines: before the
    water slid along the no-slip base, with the geostatic start: breakthrough at t = 8.3; wet
    toe 0.065; crest settlement 0.069 (without it: 8.1; 0.057 against 0.0014; 0.080 against
    0.019). With the water sliding along the no-slip base (per-phase walls), measured without the
    geostatic start: breakthrough at t = 3.3; wet toe 0.091, dry 0.0014; crest settlement
    0.093 against 0.019 (before the water slid along the no-slip base: breakthrough at t =
    7.8, wet toe 0.056, crest 0.080)."""
    wet = checked("earth_dam")  # every figure of the page's rows
    dry = checked("earth_dam_dry")
    check_earth_dam(wet, dry, toe_min=0.023, toe_ratio=235.0, crest_ratio=19.0, dry_toe=1.6e-4)
    assert math.isfinite(wet["breakthrough_time"]) and wet["breakthrough_time"] < 12.0, wet


def test_a_source_emits_its_batches_on_time_with_the_bodies_area(make_scenario):
    """phases[].emit: a batch of the bodies at start and every interval after it; each holds
    the bodies' area (here a layer a third of the lattice spacing thick, which holds one row
    of lattice sites) at the phase's density."""
    scn = make_scenario(
        gravity=[0.0, 0.0],
        phases=[
            {
                "name": "rain",
                "material": {"model": "fluid", "density": 2.0, "bulk_modulus": 10.0},
                "bodies": [
                    {
                        "shape": "box",
                        "min": [0.0, 0.885],
                        "max": [1.0, 0.895],
                        "velocity": [0.0, -0.5],
                    }
                ],
                "emit": {"every": 0.02, "end": 0.05},
            }
        ],
    )
    sim = Simulation(scn)
    assert "emit" in sim.compiled_effects
    batch = sim.counts[0] // 3
    assert sim.counts[0] == 3 * batch and batch > 0  # t = 0, 0.02, 0.04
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


NO_RAIN = list(entry("rain_slope_dry").sets)


def check_rain_slope(
    wet: dict, dry: dict, slide_min: float, slide_ratio: float, dry_slide: float
) -> None:
    assert wet["infiltration_fraction"] > 0.8, wet
    assert wet["infiltration_time.50"] < wet["infiltration_time.90"], wet
    assert wet["slide_displacement"] > slide_min, wet
    assert wet["slide_displacement"] > slide_ratio * max(dry["slide_displacement"], 1e-4), (
        wet,
        dry,
    )
    assert dry["infiltration_depth"] == 0.0 and dry["slide_displacement"] < dry_slide, dry


@pytest.mark.verification  # 36 s of CPU; the fast tier keeps the start of it, below
def test_rain_soaks_into_the_slope_and_it_slides_ci_sized():
    """48 x 20 cells (the scene: 72 x 30) to t = 10 (the scene: 16), settled before t = 0 as the
    scene is. With the tension cut-off (the default) the face moved 0.0496
    (docs/seepage-guide.md, "Partly filled pores", measured before the default changed). Without it,
    measured: the water soaks to half the plateau's depth at t = 4.0 and to 0.9 at
    7.0; the face moves 0.064 with rain and 2.8e-8 without (without the geostatic start, on
    the same engine: 4.1, 6.8, 0.065 and 8.2e-4).
    With the water sliding along the no-slip base (per-phase walls), measured without the
    geostatic start: the water soaks to half the plateau's depth at t = 4.1 and to 0.9 at
    6.3; the face moves 0.072 with rain and 0.0008 without."""
    cells = ["domain.cells=[48,20]", "time.end=10"]
    wet = run_metrics("rain_slope", cells)
    dry = run_metrics("rain_slope", [*cells, *NO_RAIN])
    check_rain_slope(wet, dry, slide_min=0.032, slide_ratio=318.0, dry_slide=5.7e-8)


def test_rain_starts_to_soak_into_the_slope():
    """The fast tier's guard of the ci-sized run above (to t = 10, with rain and without): the
    same 48 x 20 cells to t = 2.5, where the rain has wetted 0.258 of the plateau's depth
    (measured; half of it at t = 3.7 and 0.77 at t = 5): it soaks in, neither not at all nor
    at once. The bounds are half and twice the measured fraction."""
    wet = run_metrics("rain_slope", ["domain.cells=[48,20]", "time.end=2.5"])
    assert 0.129 < wet["infiltration_fraction"] < 0.517, wet
    assert not math.isfinite(wet["infiltration_time.50"]), wet  # not yet half-way


@pytest.mark.verification
def test_rain_slope_as_shipped():
    """The shipped size: every figure of the page's rain_slope and rain_slope_dry rows against
    the registry's targets and records (docs/verification.md). Before the tension cut-off was
    on by default: half the plateau's depth at t = 4.0, 0.9 at 6.3; the face moved 0.178 with
    rain and 6.0e-8 without (without the geostatic start, on that engine: 4.1, 6.3, 0.179 and
    9.1e-4). With the water sliding along the no-slip base (per-phase walls), measured without
    the geostatic start: half the plateau's depth at t = 4.0, 0.9 at 6.2; the face moves 0.193
    with rain and 0.0009 without."""
    wet = checked("rain_slope")
    dry = checked("rain_slope_dry")
    check_rain_slope(wet, dry, slide_min=0.089, slide_ratio=892.0, dry_slide=1.2e-7)


def first_second_speed(name: str, overrides=()) -> tuple[float, "Simulation"]:
    """The largest soil-particle speed over the scene's first second (t in (0, 1])."""
    sim = Simulation(load_scenario(name, list(overrides)))
    k = sim.phase_names.index("soil")
    best = [0.0]
    sim.advance(
        until=1.0,
        callback=lambda s: best.__setitem__(0, max(best[0], float(s.speed.to_numpy()[k]))),
    )
    return best[0], sim


GEO_CELLS = "domain.cells=[36,12]"


# verification tier (11 s of CPU the fast tier's 8 minutes could not keep); the fast
# tier keeps the geostatic start of a block (tests/engine/test_geostatic.py)
@pytest.mark.verification
def test_a_geostatic_start_leaves_the_dry_embankment_at_rest():
    """initial.geostatic (the scene's: 2 time units, gravity ramped over 0.5, damping 5): the
    dry embankment's largest speed in its first second. Measured at 36 x 12 cells: 1.9e-4
    settled against 0.026 with gravity switched on at t = 0 (a drop; ratio 0.0074); the
    settling ends with the soil at 1.5e-4 and the water, held back meanwhile, all present at
    t = 0."""
    cold, _ = first_second_speed("earth_dam", [GEO_CELLS, DRY, "initial.geostatic=null"])
    settled, sim = first_second_speed("earth_dam", [GEO_CELLS, DRY])
    rec = sim.settled
    assert rec["steps"] > 0 and rec["time"] == pytest.approx(2.0) and rec["phases"] == ["soil"]
    assert rec["final_speed"] < 3e-4, rec
    assert sim.diagnostics()["water"]["count"] == sim.counts[1] > 0
    assert cold > 0.01, cold  # the drop the settling removes
    assert settled < 0.015 * cold, (settled, cold)

"""Pores that fill without tension: a fluid's pressure stops at zero where its
measure reads expansion (material key tension_cutoff, on by default: docs/seepage-guide.md), and
the relative permeability of partly filled pores (interaction.relative_permeability;
engine/docs/seepage.md, "Partly filled pores")."""

import math

import numpy as np
import pytest

from sandbox.engine.simulation import Simulation
from sandbox.runner import run
from sandbox.scenario import ScenarioError, load_scenario


def tension_fraction(name: str, phase: str, height: float, sets=()) -> tuple[float, float]:
    """Run a scene output by output; at each, the share of the phase's particles whose pressure
    is below -0.05 rho g H. Returns the largest share over the outputs and the lowest pressure
    in units of rho g H."""
    scn = load_scenario(name, list(sets))
    ph = next(p for p in scn.phases if p.name == phase)
    scale = ph.material.density * math.hypot(*scn.gravity) * height
    sim = Simulation(scn)
    worst, lowest = 0.0, 0.0
    while sim.time < scn.time.end - 1e-9:
        sim.advance(until=min(sim.time + scn.time.output_every, scn.time.end))
        p = sim.particles(phase, fields=("pressure",))["pressure"]
        if len(p):
            worst = max(worst, float(np.mean(p < -0.05 * scale)))
            lowest = min(lowest, float(p.min()) / scale)
    return worst, lowest


# filter_stone: the water column falls into the dry stone at t = 0.3 to 1 (16 x 16 cells,
# H = 0.75, the water's top above the outlet). rain_slope: the first two batches of rain soak
# into the dry plateau (36 x 15 cells to t = 1.5, H = 0.7, the plateau's height).
FILTER = ("filter_stone", "water", 0.75, ["domain.cells=[16,16]", "time.end=1.0"])
RAIN = ("rain_slope", "rain", 0.7, ["domain.cells=[36,15]", "time.end=1.5"])


# rain_slope in the verification tier (10 s of CPU): the fast tier keeps the filter stone
@pytest.mark.parametrize(
    "scene",
    [FILTER, pytest.param(RAIN, marks=pytest.mark.verification)],
    ids=["filter_stone", "rain_slope"],
)
def test_water_entering_dry_pores_holds_no_tension(scene):
    """As shipped (the cut-off on by default): measured no particle below -0.05 rho g H, the
    lowest pressure 0, in both."""
    name, phase, height, sets = scene
    worst, lowest = tension_fraction(name, phase, height, sets)
    assert worst < 0.01, (worst, lowest)
    assert lowest >= 0.0


def _tension_without_the_cutoff(scene):
    name, phase, height, sets = scene
    worst, lowest = tension_fraction(
        name, phase, height, [*sets, f"phases.{phase}.material.tension_cutoff=false"]
    )
    assert worst > 0.05, (worst, lowest)
    assert lowest < -0.5


def test_without_the_cutoff_the_water_goes_into_tension():
    """The same check fails with tension_cutoff: false (the check can fail). Measured in
    filter_stone at this size: 0.98 of the water below -0.05 rho g H at the worst output,
    the lowest pressure -15.5 rho g H."""
    _tension_without_the_cutoff(FILTER)


@pytest.mark.verification
def test_without_the_cutoff_the_rain_goes_into_tension():
    """rain_slope at this size, tension_cutoff: false: 0.81 below -0.05 rho g H at the
    worst output, the lowest pressure -27.3 rho g H."""
    _tension_without_the_cutoff(RAIN)


@pytest.mark.verification  # 18 s of CPU (the shipped permeameter)
def test_smoothed_anti_locking_leaves_the_unfilled_pores_alone():
    """anti_locking_method: smooth with the cut-off fits and relaxes only a cut-off fluid's
    compression (docs/seepage.md, "Smoothed anti-locking"). Smoothing the kept expansion with
    the rest (before, at 2 x 2 pore water) grew it from 0.022 to 0.062 in the stone,
    over-filled the pores (max_saturation 1.818) and slowed the flow (darcy_ratio 0.857).
    As shipped (cut-off on, the water at 4 x 4, anti_locking: true resolving to smooth for
    the water) measured max_saturation 1.035, darcy_ratio 1.017, and the seepage field:
    pressure_field_error 0.058 (the target is below 0.1; off 0.134). The finer grid is
    tests/engine/interaction/test_seepage.py's verification test."""
    res = run(load_scenario("permeameter", ["anti_locking=true"]), keep_history=False)
    assert res.status == "ok", res.message
    m = res.metrics
    assert m["max_saturation"] < 1.2
    assert 0.9 <= m["darcy_ratio"] <= 1.1
    assert m["pressure_field_error"] < 0.1


def test_the_cutoff_is_a_fluids_key():
    with pytest.raises(ScenarioError) as err:
        load_scenario("filter_stone", ["phases.stone.material.tension_cutoff=false"])
    assert "phases[0].material.tension_cutoff" in str(err.value) or "tension_cutoff" in str(
        err.value
    )
    assert "elastic" in str(err.value)
    assert load_scenario("filter_stone").phases[1].material.tension_cutoff is True  # default
    off = load_scenario("filter_stone", ["phases.water.material.tension_cutoff=false"])
    assert off.phases[1].material.tension_cutoff is False


def test_cubic_relative_permeability_needs_svf_node():
    with pytest.raises(ScenarioError) as err:
        load_scenario(
            "filter_stone",
            ["interaction.scheme=bangbang_node", "interaction.relative_permeability=cubic"],
        )
    assert "interaction.relative_permeability" in str(err.value)
    assert load_scenario("filter_stone").interaction.relative_permeability == "linear"


def _first_step_drag(kr: str):
    """One short step of filter_stone with the water lowered into the stone's top half: the
    nodal drag on the water, the water's saturation of the pore space S = phi_f / n."""
    sets = [
        "domain.cells=[16,16]",
        "time.end=0.1",
        "time.output_every=0.1",
        "phases.water.bodies=[{shape: box, min: [0.0, 0.125], max: [1.0, 0.5]}]",
        "interaction.hydraulic_conductivity=100.0",  # small x: drag force ~ D w
        f"interaction.relative_permeability={kr}",
    ]
    sim = Simulation(load_scenario("filter_stone", sets))
    sim.step(1e-4)
    water, stone = sim.nodal("water"), sim.nodal("stone")
    n = 1.0 - stone["phi"]
    S = np.where(n > 0, water["phi"] / np.maximum(n, 1e-12), 0.0)
    both = (water["mass"] > 0) & (stone["mass"] > 0)
    return np.linalg.norm(water["drag_force"], axis=-1), S, both


def test_cubic_relative_permeability_scales_the_drag_by_one_over_s_squared():
    """Where the water partly fills the pores (the edge of its block) cubic's drag is linear's
    times 1 / S^2; in full pores the two are equal. Equal and opposite on the stone either way
    (test_seepage's momentum test covers the exchange)."""
    lin, S, both = _first_step_drag("linear")
    cub, S2, _ = _first_step_drag("cubic")
    assert np.allclose(S, S2)
    sel = both & (lin > 1e-12 * lin.max())
    partial = sel & (S > 0.1) & (S < 0.9)
    full = sel & (S >= 1.0)
    assert partial.sum() >= 8 and full.sum() >= 8
    expect = 1.0 / np.clip(S, 0.05, 1.0) ** 2
    ratio = cub[sel] / lin[sel]
    assert np.allclose(ratio, expect[sel], rtol=1e-3), np.c_[S[sel], ratio, expect[sel]]

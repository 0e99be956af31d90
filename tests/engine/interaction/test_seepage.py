"""Seepage: a fluid in the pores of a porous phase, with its mixture continuity and the
pore pressure shared with the skeleton (engine/docs/seepage.md), against the static pore
pressure, Darcy's law in a falling-head permeameter, and Terzaghi's series; the naive model
beside it, and the surcharge that loads a skeleton."""

import json
import math

import numpy as np
import pytest

from sandbox.engine.materials import biot_fast_wave_speed
from sandbox.engine.simulation import Simulation
from sandbox.observe import terzaghi
from sandbox.runner import run
from sandbox.scenario import load_scenario, scenario_from_dict
from tests.verify.verified import assert_passes, checked

# the tolerances of the figures docs/verification.md shows are the verify registry's
# (sandbox/data/verification.yaml), each against its target and its record
SCHEME_ENTRY = {"svf_node": "", "bangbang_node": "_bangbang"}


def _metrics(name, *sets):
    res = run(load_scenario(name, list(sets)), keep_history=False)
    assert res.status == "ok", res.message
    return res.metrics


# -------------------------------------------------------------------------- the static check
# bang-bang in the verification tier (about 10 s of CPU each): the fast tier keeps svf_node
@pytest.mark.parametrize(
    "scheme", ["svf_node", pytest.param("bangbang_node", marks=pytest.mark.verification)]
)
def test_stone_static_pore_pressure_is_hydrostatic(scheme):
    m = _metrics("stone_static", f"interaction.scheme={scheme}")
    assert_passes("stone_static" + SCHEME_ENTRY[scheme], m)


@pytest.mark.verification  # 10 s of CPU; the fast tier keeps the shipped porosity
def test_stone_static_other_porosity():
    """No constant tuned to the shipped stone: porosity 0.25 and another k pass the same test."""
    m = _metrics(
        "stone_static",
        "phases.stone.porosity=0.25",
        "interaction.porosity=0.25",
        "interaction.hydraulic_conductivity=0.02",
    )
    assert_passes("stone_static_n025", m)


def test_naive_model_overfills_the_stone():
    """Without the pore-space continuity the water keeps its volume: a stone it fills at t = 0
    holds 1 + (1 - n) = 1.6 times its space (the volume constraint, off here, would blow it out)."""
    scn = load_scenario(
        "stone_static",
        ["interaction.pore_pressure=false", "interaction.volume_constraint=false", "time.end=0.05"],
    )
    sim = Simulation(scn)
    assert "pore_pressure" not in sim.compiled_effects
    sim.advance(until=0.05)
    assert sim.saturation().max() > 1.5
    on = Simulation(load_scenario("stone_static", ["time.end=0.05"]))
    assert "pore_pressure" in on.compiled_effects
    on.advance(until=0.05)
    assert on.saturation().max() < 1.02


# -------------------------------------------------------------------------- Darcy's law
# measured (docs/seepage-guide.md; the tension cut-off on, the water at 4 x 4): darcy_ratio 1.017
# (svf_node) and 1.002 (bangbang_node) at 16 x 32, max_saturation 1.024 and 1.028


def elastic_strain(name: str = "permeameter", fluid: str = "water") -> float:
    """The largest elastic volumetric strain of a fluid in full pores: rho g H / K, H the
    fluid's initial height above the box's bottom (permeameter: 0.75 / 676 = 1.1e-3)."""
    scn = load_scenario(name)
    ph = scn.phase(fluid)
    top = max(b.max[1] for b in ph.bodies)
    return ph.material.density * math.hypot(*scn.gravity) * top / ph.material.bulk_modulus


# bang-bang in the verification tier (about 10 s of CPU each): the fast tier keeps svf_node
@pytest.mark.parametrize(
    "scheme", ["svf_node", pytest.param("bangbang_node", marks=pytest.mark.verification)]
)
def test_permeameter_drains_at_darcys_rate(scheme):
    m = _metrics("permeameter", f"interaction.scheme={scheme}")
    assert_passes("permeameter" + SCHEME_ENTRY[scheme], m)
    # full pores: the water's pressure measure stays in its elastic range (measured -1e-4),
    # and its mass fills them (with the cut-off at the former 2 x 2 pore water it over-filled
    # them: the verification test below)
    assert abs(m["stone_expansion"]) < elastic_strain()
    assert m["stone_fill"] < 1.03


@pytest.mark.verification
def test_tension_cutoff_keeps_full_pores_full():
    """The cut-off (on by default) with the pore water resolved (the scenes' water at 4 x 4 a
    cell, 1.6 a cell and direction in the pores), bang-bang at 32 x 64, where the cut-off at
    the former 2 x 2 water drained at 1.140 of Darcy with max_saturation 1.214 (and at 16 x 32
    at 1.109, its measure banked in expansion: an expected failure until now). Measured
    darcy_ratio 0.978, max_saturation 1.054, stone_expansion -0.0001. The 16 x 32 case
    is test_permeameter_drains_at_darcys_rate[bangbang_node] (verification tier)."""
    m = _metrics("permeameter", "interaction.scheme=bangbang_node", "domain.cells=[32,64]")
    assert_passes("permeameter_fine_bangbang", m)
    assert abs(m["stone_expansion"]) < elastic_strain()


@pytest.mark.xdist_group("permeameter")  # one worker: the tests share its runs
@pytest.mark.verification
@pytest.mark.parametrize("scheme", ["svf_node", "bangbang_node"])
def test_at_two_particles_a_cell_the_cut_off_banks_expansion_in_full_pores(scheme):
    """Why the seepage scenes seed their water at 4 x 4: at numerics' 2 x 2 the water that
    enters the stone stands 0.8 a cell and direction, and with the cut-off its measure banks
    expansion in full pores, far above its elastic strain rho g H / K, while its mass
    over-fills them (entries permeameter_ppc2[_bangbang], docs/verification.md; against
    permeameter[_bangbang], the 4 x 4 water, whose fast test guards it; docs/seepage.md)."""
    m = checked("permeameter_ppc2" + SCHEME_ENTRY[scheme])
    assert m["stone_expansion"] > 10 * elastic_strain()
    assert m["stone_fill"] > checked("permeameter" + SCHEME_ENTRY[scheme])["stone_fill"]


@pytest.mark.xdist_group("permeameter")  # one worker: the tests share its runs
@pytest.mark.verification
@pytest.mark.parametrize("scheme", ["svf_node"])
def test_permeameter_fine(scheme):
    checked("permeameter_fine" + SCHEME_ENTRY[scheme])


@pytest.mark.verification
def test_anti_locking_gives_the_permeameters_seepage_field_on_the_finer_grid():
    """anti_locking: true (auto: smooth for the water) at 32 x 64: measured
    pressure_field_error 0.057 (the target is below 0.1), darcy_ratio 0.978,
    max_saturation 1.038. The 16 x 32 case (0.058) is the fast
    tests/engine/interaction/test_tension.py::test_smoothed_anti_locking_leaves_the_unfilled_pores_alone."""
    m = _metrics("permeameter", "domain.cells=[32,64]", "anti_locking=true")
    assert m["pressure_field_error"] < 0.1
    assert 0.9 <= m["darcy_ratio"] <= 1.1
    assert m["max_saturation"] < 1.2


# the stiff regime: k = 5e-5 is x = dt n g / k = 2.9 at the CFL step (16 x 32); the outflow in a
# second is a few particles, so the flux through the stone itself is what is measured. Relaxing
# the velocity after the forces (the form the engine had) gave 0.243 of Darcy here.
STIFF = ["interaction.hydraulic_conductivity=5e-5", "time.end=0.6"]


# bang-bang in the verification tier (about 10 s of CPU each): the fast tier keeps svf_node
@pytest.mark.parametrize(
    "scheme", ["svf_node", pytest.param("bangbang_node", marks=pytest.mark.verification)]
)
def test_permeameter_stiff_drag_keeps_darcys_flux(scheme):
    sim = Simulation(load_scenario("permeameter", STIFF + [f"interaction.scheme={scheme}"]))
    sim.step()
    x = sim.last_dt.dt * 0.4 * 1.0 / 5e-5  # dt n g / k
    assert x > 1.0
    checked("permeameter_stiff" + SCHEME_ENTRY[scheme])  # darcy_flux_ratio


@pytest.mark.xdist_group("permeameter")  # one worker: the tests share its runs
@pytest.mark.verification
@pytest.mark.parametrize(
    "grid,method", [("coarse", "cell"), ("coarse", "smooth"), ("fine", "cell"), ("fine", "smooth")]
)
def test_permeameter_pressure_field_with_anti_locking(grid, method):
    """The cell average lowers the seepage field's pressure error a little; the stored
    smoothing takes it below the target of 0.1 at both grids (docs/pressure-metrics.md): each
    figure the registry's (permeameter[_fine]_cell, _smooth), against the figure without
    anti-locking (permeameter[_fine], whose own tests guard it). With the pore water at 4 x 4
    off is already near the field (0.134 and 0.113), so smooth's share of it is about half
    (0.43 and 0.50); at the former 2 x 2 water off was 1.165 and 0.848."""
    fine = "_fine" if grid == "fine" else ""
    on = checked(f"permeameter{fine}_{method}")
    off = checked(f"permeameter{fine}")["pressure_field_error"]
    if method == "smooth":
        assert on["pressure_field_error"] < 0.1 and on["pressure_field_error"] < 0.75 * off
    else:
        assert on["pressure_field_error"] < off


@pytest.mark.verification
def test_permeameter_other_porosity_and_naive():
    m = _metrics(
        "permeameter",
        "phases.stone.porosity=0.25",
        "interaction.porosity=0.25",
        "interaction.hydraulic_conductivity=0.02",
    )
    assert_passes("permeameter_n025", m)
    naive = _metrics(
        "permeameter", "interaction.pore_pressure=false", "interaction.volume_constraint=false"
    )
    assert naive["darcy_ratio"] > 1.5  # the drag acts on a water fraction of 1


@pytest.mark.xdist_group("filter_stone")  # one worker: the tests share its runs
@pytest.mark.verification  # 8,192 water particles to t = 4; the fast tier drains the 16 x 16
# stone (tests/engine/test_antilocking.py, ..._seepage_field_ci_sized) and wets it (tests/engine/interaction/test_tension.py)
def test_filter_stone_drains_at_darcys_rate():
    """A dry stone wets and drains at Darcy's rate (entry filter_stone: its targets)."""
    m = checked("filter_stone")  # the rate, the front, the surface, the pressures
    assert m["darcy_after"] > 1.0  # counted from the first outflow, not from t = 0


@pytest.mark.verification
def test_filter_stone_bang_bang():
    checked("filter_stone_bangbang")


def test_the_conductivity_converts_with_the_stones_porosity():
    """One porosity: mu from k takes the porous phase's (phases[].porosity), whether or not
    interaction.porosity repeats it; a Scenario that slipped past the loader with another one
    (dataclasses.replace) is refused by the engine with the loader's line."""
    import dataclasses

    from sandbox.engine import interaction as ia
    from sandbox.model import PorosityError

    n, k, gw = 0.4, 0.05, 1.0 * 9.81
    for sets in ([], ["interaction.porosity=null"], ["interaction.porosity=0.4"]):
        scn = load_scenario("permeameter", ["gravity=[0, -9.81]", *sets])
        assert ia.drag_coefficients(scn, "svf_node")[0] == pytest.approx(
            n * gw / ((1 - n) * k), rel=1e-12
        )
        assert ia.drag_coefficients(scn, "bangbang_node")[0] == pytest.approx(
            n * n * gw / k, rel=1e-12
        )
    scn = load_scenario("permeameter")
    other = dataclasses.replace(
        scn, interaction=dataclasses.replace(scn.interaction, porosity=0.25)
    )
    with pytest.raises(PorosityError) as info:
        ia.drag_coefficients(other, "svf_node")
    assert str(info.value).startswith(
        "interaction.porosity: expected 0.4, the porosity of phase "
        "'stone' (phases[0].porosity), found 0.25"
    )


def test_darcy_observer_reads_k_from_the_drag_when_not_given():
    """k from mu (the conversions of docs/theory/fractions-and-drag.md inverted) equals the
    given k, for both forms."""
    from sandbox.observe import darcy_coefficient

    for scheme in ("svf_node", "bangbang_node"):
        given = Simulation(
            load_scenario("permeameter", [f"interaction.scheme={scheme}", "time.end=0.1"])
        )
        k = darcy_coefficient(given, "water", "stone")
        mu = float(given.mu_values[0])
        direct = Simulation(
            load_scenario(
                "permeameter",
                [
                    f"interaction.scheme={scheme}",
                    "time.end=0.1",
                    f"interaction.drag={mu}",
                    "interaction.hydraulic_conductivity=null",
                    "interaction.porosity=null",
                ],
            )
        )
        assert darcy_coefficient(direct, "water", "stone") == pytest.approx(k, rel=1e-9)
        assert k == pytest.approx(0.05, rel=1e-12)  # gamma_w = 1 here


# -------------------------------------------------------------------------- action = reaction
def test_pore_pressure_split_and_drag_keep_the_mixtures_momentum():
    """A water blob moving through a deformable porous block, no gravity, away from the walls:
    the pore-pressure split (n F on the water, (1 - n) F on the skeleton) and the drag are
    exchanges, so the total momentum stays put while each phase's changes."""
    d = {
        "name": "mom",
        "domain": {"size": [1.0, 1.0], "cells": [16, 16]},
        "time": {"end": 0.05, "output_every": 0.01},
        "gravity": [0, 0],
        "numerics": {"flip_ratio": 0.99},
        "phases": [
            {
                "name": "soil",
                "porosity": 0.4,
                "material": {
                    "model": "elastic",
                    "density": 2.0,
                    "bulk_modulus": 50.0,
                    "shear_modulus": 30.0,
                },
                "bodies": [{"shape": "box", "min": [0.25, 0.25], "max": [0.75, 0.75]}],
            },
            {
                "name": "water",
                "material": {"model": "fluid", "density": 1.0, "bulk_modulus": 100.0},
                "bodies": [
                    {"shape": "box", "min": [0.3, 0.3], "max": [0.6, 0.6], "velocity": [0.2, 0.1]}
                ],
            },
        ],
        "interaction": {"scheme": "svf_node", "drag": 20.0, "volume_constraint": False},
    }
    sim = Simulation(scenario_from_dict(d))
    assert "pore_pressure" in sim.compiled_effects
    p0 = sum(np.array([v["px"], v["py"]]) for v in sim.diagnostics().values())
    sim.advance(until=0.05)
    diag = sim.diagnostics()
    p1 = sum(np.array([v["px"], v["py"]]) for v in diag.values())
    scale = np.linalg.norm(p0)
    assert np.linalg.norm(p1 - p0) < 1e-9 * scale
    assert abs(diag["soil"]["px"]) > 1e-3 * scale  # the skeleton was pushed


# -------------------------------------------------------------------------- the CFL speed
def test_biot_fast_wave_bounds_the_old_speeds_and_meets_its_limits():
    """The fast wave of skeleton and pore fluid without drag (docs/seepage.md, "The time step"):
    at least the undrained mixture's speed and the skeleton's alone, which the CFL step took
    before; the undrained speed exactly where the phases move together (dynamic compatibility,
    Q / rho_f = (Ms + Q (1 - n)) / ((1 - n) rho_s), Q = Kf / n); the closed form
    Q ((1 - n) / rho_s + n / rho_f) for c^2 of a skeleton without stiffness; and 66.4 for the
    consolidation scene (63.0 undrained)."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        Ms, rs, rf = 10.0 ** rng.uniform(0, 4), rng.uniform(1, 4), rng.uniform(0.5, 2)
        n, Kf = rng.uniform(0.05, 0.95), 10.0 ** rng.uniform(1, 5)
        fast = biot_fast_wave_speed(Ms, rs, n, Kf, rf)
        undrained = math.sqrt((Ms + Kf / n) / (n * rf + (1 - n) * rs))
        alone = math.sqrt(((1 - n) * Kf / n + Ms / (1 - n)) / rs)
        assert fast >= max(undrained, alone, math.sqrt(Kf / rf)) * (1 - 1e-12)
    Ms, rs, n, Kf = 100.0, 2.0, 0.4, 2500.0
    Q = Kf / n
    rf = Q * (1 - n) * rs / (Ms + Q * (1 - n))  # compatible: no relative motion
    undrained = math.sqrt((Ms + Q) / (n * rf + (1 - n) * rs))
    assert biot_fast_wave_speed(Ms, rs, n, Kf, rf) == pytest.approx(undrained, rel=1e-12)
    assert biot_fast_wave_speed(0.0, rs, n, Kf, 1.0) == pytest.approx(
        math.sqrt(Q * ((1 - n) / rs + n / 1.0)), rel=1e-12
    )
    sim = Simulation(load_scenario("consolidation"))
    assert sim.wave_speeds == pytest.approx([66.416, 66.416], abs=1e-3)


# -------------------------------------------------------------------------- surcharge
def test_surcharge_loads_a_dry_column_to_its_oedometric_settlement():
    """A porous elastic column under a surcharge p0, damped to rest: stress -p0 through it and a
    settlement p0 H / E_oed, E_oed = K + 4 G / 3 (the skeleton's stress acts over its mixture
    volume, not its solid share)."""
    d = {
        "name": "dry",
        "domain": {"size": [0.125, 1.25], "cells": [4, 40]},
        "time": {"end": 2.0},
        "gravity": [0, 0],
        "numerics": {"damping": 20.0},
        "boundaries": {"left": "slip", "right": "slip", "bottom": "slip", "top": "open"},
        "phases": [
            {
                "name": "soil",
                "porosity": 0.4,
                "surcharge": {"pressure": 1.0, "ramp": 0.1},
                "material": {
                    "model": "elastic",
                    "density": 2.0,
                    "bulk_modulus": 60.0,
                    "shear_modulus": 30.0,
                },
                "bodies": [{"shape": "box", "min": [0, 0], "max": [0.125, 1.0]}],
            }
        ],
    }
    sim = Simulation(scenario_from_dict(d))
    assert "surcharge" in sim.compiled_effects
    x0 = sim.particles("soil", fields=("x",))["x"]
    sim.advance(until=2.0)
    d1 = sim.particles("soil", fields=("x", "stress"))
    top = x0[:, 1] > x0[:, 1].max() - 1e-9
    settle = x0[top, 1].mean() - d1["x"][top, 1].mean()
    assert settle == pytest.approx(1.0 * 1.0 / 100.0, rel=0.02)
    mid = (x0[:, 1] > 0.3) & (x0[:, 1] < 0.7)
    assert d1["stress"][mid, 1, 1].mean() == pytest.approx(-1.0, rel=0.02)


# -------------------------------------------------------------------------- Terzaghi's series
def test_terzaghi_series():
    H, cv = 1.0, 1.0
    z = np.linspace(0, H, 201)
    early = terzaghi(z, 1e-4, H, cv, 1.0)
    assert early[0] == pytest.approx(0.0, abs=1e-12)  # drained boundary
    assert early[100:].min() == pytest.approx(1.0, abs=1e-3)  # the rest still carries p0
    # the average degree of consolidation: U(T_v = 0.2) = 0.504, U(0.5) = 0.764 (textbook)
    for tv, U in ((0.2, 0.504), (0.5, 0.764)):
        p = terzaghi(z, tv, H, cv, 1.0)
        avg = float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(z)))
        assert 1 - avg == pytest.approx(U, abs=2e-3)
    # a ramp of length r: the step solution averaged over it, which it approaches as r -> 0
    p_ramp = terzaghi(z, 0.2, H, cv, 1.0, ramp=1e-6)
    assert np.allclose(p_ramp, terzaghi(z, 0.2, H, cv, 1.0), atol=1e-5)
    mid = terzaghi(np.array([0.5]), 0.2, H, cv, 1.0, ramp=0.1)[0]
    s = np.linspace(0, 0.1, 2001)
    avg = np.mean([terzaghi(np.array([0.5]), 0.2 - si, H, cv, 1.0)[0] for si in s])
    assert mid == pytest.approx(avg, rel=1e-3)


# verification tier (15.8 s of CPU, 25 s on one worker, which the fast tier's 8 minutes
# could not keep); the fast tier keeps the series itself (test_terzaghi_series) and the
# undrained column's Skempton B
@pytest.mark.verification
def test_consolidation_follows_terzaghi():
    m = _metrics("consolidation")
    assert m["consolidation_error"] < 0.1
    assert_passes("consolidation", m)


def test_undrained_column_carries_skempton_b():
    """The closed column: with no water let out, the pore water carries Skempton's
    B p0, B = (K_f / n) / (K_f / n + E_oed) = 6250 / 6350 (docs/seepage.md, "A closed loaded
    top"). Measured 1.0054 at t = 0.25 (1.626 before the closed top's tie: the slip wall held
    the water and took its share n p); the tolerance 0.01 is below twice that distance."""
    m = _metrics("undrained_column", "time.end=0.25")
    assert m["skempton_B"] == pytest.approx(6250.0 / 6350.0, rel=1e-12)
    assert_passes("undrained_column", m)
    assert m["undrained_ratio_spread"] < 0.01  # settled: the ringing has gone
    # the tie compiles only into a closed top under a surcharge: Terzaghi's open top keeps none
    assert Simulation(load_scenario("consolidation")).tie_ids == ()


@pytest.mark.verification
def test_consolidation_other_porosity_and_permeability():
    """No constant tuned to the shipped column: porosity 0.3 and a stiffer drag (k / gamma_w
    = 0.3 / (0.7 x 500) = 8.6e-4, c_v = 0.084) reach T_v = 0.5 at t = 5.9."""
    m = _metrics(
        "consolidation",
        "phases.soil.porosity=0.3",
        "interaction.drag=500",
        "time.end=6.0",
        "time.output_every=0.02",
    )
    assert m["consolidation_error"] < 0.1


@pytest.mark.verification  # 27 s; the fast tier keeps test_consolidation_follows_terzaghi
def test_consolidation_without_smoothing_is_worse():
    """What the pressure smoothing buys (measured, docs/seepage-guide.md): stop the run at T_v =
    0.2, where the run without it is still stable, and compare the pressure's scatter within the
    cell rows (what the smoothing cures) with the scene as shipped: 0.0146 against 0.0065 of p0.
    (The rows' mean error is no measure of it: both runs drain a little faster than the series
    now that the wall nodes' drag is right, 0.025 without and 0.037 with, so the row means say
    little about the noise.)"""
    end = ["time.end=1.05"]
    shipped = _metrics("consolidation", *end)
    rough = _metrics("consolidation", *end, "interaction.pore_pressure_smoothing=false")
    assert shipped["consolidation_error.0.2"] < 0.05
    assert rough["consolidation_scatter.0.2"] > 1.5 * shipped["consolidation_scatter.0.2"]


def test_a_run_records_and_prints_its_seepage_regime(tmp_path):
    """summary.json keeps each seepage pair's regime (the loader's figures), and `sandbox run`
    prints it under its result line: stone_static's water in its stone, the Darcy regime."""
    from sandbox.engine.interaction import regime_line, seepage_regime
    from tests.cli.test_cli import sandbox

    sets = ["time.end=0.002", "time.output_every=0.001"]
    scn = load_scenario("stone_static", sets)
    res = sandbox(tmp_path, "run", "stone_static", *[x for s in sets for x in ("--set", s)])
    assert res.returncode == 0, res.stderr
    (r,) = json.loads((tmp_path / "output" / "stone_static" / "summary.json").read_text())[
        "seepage_regime"
    ]
    assert r == seepage_regime(scn)[0] and r["fluid"] == "water" and r["porous"] == "stone"
    assert r["relaxation"] == pytest.approx(0.05 / 0.4) and r["darcy"]
    assert r["ratio"] == pytest.approx(r["relaxation"] / r["transit"])
    assert f"stone_static: {regime_line(r)}" in res.stdout.splitlines()

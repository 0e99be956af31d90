"""Interaction between phases (physics.md sections 3, 4, 6, 7): volume fractions, the six drag
schemes, stiff drag, the volume constraint, live switching, and the rigid-body reference."""
import math

import numpy as np
import pytest

from sandbox.engine import Simulation
from sandbox.engine.interaction import SCHEMES, drag_coefficients, node_integrals_1d
from sandbox.runner import run
from sandbox.scenario import load_scenario, scenario_from_dict

MOVING = [s for s in SCHEMES if s != "none"]


def two_bodies(scheme, mu=4.0, cells=16, **extra):
    """A disk of alpha across a strip of beta, moving apart along it, no gravity, no walls in reach."""
    doc = {
        "name": "pair", "domain": {"size": [2.0, 1.0], "cells": [2 * cells, cells]},
        "time": {"end": 0.05, "output_every": 0.01}, "gravity": [0.0, 0.0],
        "phases": [
            {"name": "beta", "material": {"model": "elastic", "density": 1.0, "bulk_modulus": 1e3,
                                          "shear_modulus": 1e3},
             "bodies": [{"shape": "box", "min": [0.27, 0.41], "max": [1.73, 0.59],
                         "velocity": [-0.1, 0.02]}]},
            {"name": "alpha", "material": {"model": "elastic", "density": 2.0, "bulk_modulus": 1e3,
                                           "shear_modulus": 1e3},
             "bodies": [{"shape": "circle", "center": [0.71, 0.5], "radius": 0.14,
                         "velocity": [0.5, -0.05]}]},
        ],
        "interaction": {"scheme": scheme, "drag": mu, "volume_constraint": False},
    }
    for k, v in extra.items():
        doc[k] = v
    return scenario_from_dict(doc)


def total_momentum(sim):
    d = sim.diagnostics()
    return np.array([sum(p["px"] for p in d.values()), sum(p["py"] for p in d.values())])


@pytest.mark.parametrize("shape", ["linear", "gimp", "quadratic"])
def test_node_volume_integrals_make_a_uniform_field_exact(shape):
    """integral of N_I over the box: h inside, less at the walls; sum over nodes = L."""
    ints = node_integrals_1d(shape, 8, 0.25, 0.25, 3)
    assert ints.sum() == pytest.approx(2.0, rel=1e-13)
    assert ints[3] == pytest.approx(0.125) and ints[7] == pytest.approx(0.25)


def test_svf_of_an_axis_aligned_box_is_exact_up_to_the_walls():
    """Node-based SVF is exact for a box on the lattice (physics.md section 4): phi is the
    body's solid fraction (1 - porosity = 0.6) at every node inside it, the wall nodes included
    (a denominator of h^2 there would halve it), and never more anywhere."""
    sim = Simulation(load_scenario("porous_settling"))
    sim.step(1e-9)
    phi = sim.nodal("stone")["phi"]                  # box nodes, (nx+1) x (ny+1)
    # nodes whose support lies in the block (y <= 0.3 - h): walls x = 0, x = L and y = 0 included
    inside = phi[:, : int(0.3 / sim.h)]
    assert np.abs(inside - 0.6).max() < 1e-12
    assert phi.max() <= 0.6 + 1e-12


@pytest.mark.parametrize("scheme", MOVING)
def test_action_equals_reaction_and_momentum_is_conserved(scheme):
    sim = Simulation(two_bodies(scheme))
    p0 = total_momentum(sim)
    scale = sum(np.hypot(d["px"], d["py"]) for d in sim.initial.values())
    worst = 0.0
    for _ in range(40):
        sim.step()
        f = [sim.nodal(i)["drag_force"] for i in range(2)]
        fmax = max(np.abs(f[0]).max(), np.abs(f[1]).max())
        assert fmax > 0
        worst = max(worst, np.abs(f[0] + f[1]).max() / fmax)
    assert worst < 1e-12
    assert np.linalg.norm(total_momentum(sim) - p0) / scale < 1e-10
    # drag did its work: the relative velocity fell
    d = sim.diagnostics()
    assert d["alpha"]["vx"] - d["beta"]["vx"] < 0.6 - 0.01


@pytest.mark.parametrize("scheme", ["bangbang_node", "svf_node"])
def test_stiff_drag_stays_stable_at_the_cfl_step(scheme):
    sim = Simulation(two_bodies(scheme, mu=1e8))
    p0 = total_momentum(sim)
    scale = sum(np.hypot(d["px"], d["py"]) for d in sim.initial.values())
    ke0 = sum(d["ke"] for d in sim.initial.values())
    for _ in range(300):
        info = sim.step()
        assert info.limit == "cfl"
        ke = sum(d["ke"] for d in sim.diagnostics().values())
        assert np.isfinite(ke) and ke <= ke0 * (1 + 1e-12)
    assert np.linalg.norm(total_momentum(sim) - p0) / scale < 1e-10
    parts = [sim.particles(p) for p in ("alpha", "beta")]
    assert all(np.isfinite(p["v"]).all() for p in parts)


def test_particle_schemes_limit_the_step_by_their_drag():
    res = run(two_bodies("svf_particle", mu=3e4, time={"end": 0.01, "output_every": 0.005}),
              keep_history=False)
    assert res.status == "ok"
    assert res.summary["dt_limit"] == "drag"
    assert res.summary["dt"] < 0.5 * res.sim.scenario.time.cfl * res.sim.h / res.sim.wave_speeds.max()


def test_only_multiphase_scenes_compile_interaction():
    single = Simulation(load_scenario("free_fall"))
    assert not any(e.startswith("interaction") or e == "volume_fractions"
                   for e in single.compiled_effects)
    with pytest.raises(ValueError):
        single.set_setting("scheme", "svf_node")


def test_scheme_drag_and_constraint_switch_while_running():
    sim = Simulation(two_bodies("none"))
    sim.advance(steps=5)
    d = sim.diagnostics()
    w_none = d["alpha"]["vx"] - d["beta"]["vx"]
    assert w_none == pytest.approx(0.6, rel=1e-9)            # no interaction: no drag
    sim.set_setting("scheme", "svf_node")
    sim.set_setting("drag", 40.0)
    sim.advance(steps=50)
    d = sim.diagnostics()
    assert d["alpha"]["vx"] - d["beta"]["vx"] < 0.59
    sim.set_setting("scheme", "bangbang_particle")
    sim.set_setting("volume_constraint", True)
    sim.advance(steps=5)
    eff = sim.compiled_effects
    assert "interaction:svf_node" in eff and "interaction:bangbang_particle" in eff
    assert "volume_constraint" in eff
    with pytest.raises(ValueError):
        sim.set_setting("scheme", "svf_nodal")


def cell_linear_phi(sim, phase, x):
    """physics.md section 3's cell-wise linear reconstruction of `phase` at points x, in numpy:
    phi_0 + grad phi . (x - x_c), phi_0 = sum_{p in c} V_p / h^2,
    grad phi = 12 / h^4 sum_{p in c} (x_p - x_c) V_p."""
    h, top = sim.h, [sim.nx - 1, sim.ny - 1]
    q = sim.particles(phase, fields=("x", "volume"))
    c = np.clip(np.floor(q["x"] / h).astype(int), 0, top)
    vol = np.zeros((sim.nx, sim.ny))
    mom = np.zeros((sim.nx, sim.ny, 2))
    np.add.at(vol, (c[:, 0], c[:, 1]), q["volume"])
    np.add.at(mom, (c[:, 0], c[:, 1]), (q["x"] - (c + 0.5) * h) * q["volume"][:, None])
    k = np.clip(np.floor(x / h).astype(int), 0, top)
    grad = 12.0 / h ** 4 * mom[k[:, 0], k[:, 1]]
    return vol[k[:, 0], k[:, 1]] / h ** 2 + np.einsum("ij,ij->i", grad, x - (k + 0.5) * h)


def test_svf_capped_clamps_the_cell_wise_linear_reconstruction():
    """svf_capped takes phi^b(x_p) from the cell-wise linear reconstruction by default and
    clamps it to [0, 1] (physics.md sections 3, 4); an explicit phi_at_particle overrides it.
    The drag factors sum_I N_I mu V_p phi^b(x_p) of a state, both sides of the pair, equal the
    formula evaluated here in numpy. Once the disk's lattice has slid along beta's, the
    reconstruction overshoots in partly filled cells, and the clamp removes some of it."""
    mu = 4.0
    for scheme, setting in (("svf_capped", None), ("svf_particle", "cell_linear")):
        extra = {} if setting is None else {"phi_at_particle": setting}
        sim = Simulation(two_bodies(scheme, mu=mu, interaction={
            "scheme": scheme, "drag": mu, "volume_constraint": False, **extra}))
        assert sim.phi_at_particle(scheme) == "cell_linear"
        sim.advance(until=0.03)       # the disk's lattice slides h/4 along beta's
        sim._estimate_drag()          # the drag factors of the present state
        assert f"phi_at_particle:{scheme}=cell_linear" in sim.compiled_effects
        raw, clamped, peak = 0.0, 0.0, 0.0
        for a, b in (("alpha", "beta"), ("beta", "alpha")):
            q = sim.particles(a, fields=("x", "volume"))
            phi = cell_linear_phi(sim, b, q["x"])
            peak = max(peak, phi.max())
            raw += mu * float((q["volume"] * phi).sum())
            clamped += mu * float((q["volume"] * np.clip(phi, 0.0, 1.0)).sum())
        expect = clamped if scheme == "svf_capped" else raw
        assert float(sim.gdfac.to_numpy().sum()) == pytest.approx(expect, rel=1e-12)
        if scheme == "svf_capped":
            # measured (h = 1/16, t = 0.03): phi^b up to 1.64 at the particles, and the clamp
            # takes 15% off the drag factors (0.293 against 0.343)
            assert peak > 1.3
            assert clamped < (1 - 0.07) * raw
    assert Simulation(two_bodies("svf_capped", interaction={
        "scheme": "svf_capped", "drag": mu, "phi_at_particle": "nodal"})).phi_at_particle(
        "svf_capped") == "nodal"


def test_particle_svf_drag_reaches_the_nodes_where_the_pair_acts(scheme="svf_particle"):
    """Particle-based SVF spreads each particle's drag only over the nodes where both phases
    have mass (above 1% of a full node's), where the equilibrium correction applies it: the
    force on alpha is then exactly half the difference of the two one-sided sums, nothing
    lost. Spread with N_I over all of a particle's nodes, the shares at nodes the other phase
    does not reach were dropped: the force on alpha fell 1.1% short of it here (h = 1/16), an
    O(h) layer that held particle SVF at a slope of 1.28 on the drag_relaxation strip."""
    sim = Simulation(two_bodies(scheme))
    for _ in range(20):
        sim.step()
        sides = sim.gpf.to_numpy()[0].sum(axis=(1, 2))       # (side, 2); side 1 is alpha's
        on_alpha = sim.nodal("alpha")["drag_force"].sum(axis=(0, 1))
        expect = 0.5 * (sides[1] - sides[0])
        assert np.linalg.norm(on_alpha - expect) < 1e-12 * np.linalg.norm(expect)


@pytest.mark.verification
def test_particle_svf_converges_at_second_order_on_the_strip():
    """physics.md section 4: SVF but the capped variant converges at least quadratically.
    Measured (h = 1/16, 1/32, 1/64): E / |w0| 0.0134, 0.00342, 7.6e-4, slope 2.06, within 0.4%
    of node-based SVF's errors at each h."""
    ns = (16, 32, 64)
    e = []
    for n in ns:
        res = run(load_scenario("drag_relaxation", [f"domain.cells=[{2 * n},{n}]",
                                                    "interaction.scheme=svf_particle"]),
                  keep_history=False)
        assert res.status == "ok", res.message
        e.append(math.sqrt(res.metrics["E2_rel.alpha"]))
    slope = np.polyfit(np.log([1 / n for n in ns]), np.log(e), 1)[0]
    assert slope >= 2.0
    assert e[-1] < 1.0e-3


def test_drag_from_hydraulic_conductivity_depends_on_the_form():
    scn = load_scenario("porous_settling", ["interaction.hydraulic_conductivity=0.01",
                                            "interaction.porosity=0.4"])
    gw = 1000.0 * 9.81
    assert drag_coefficients(scn, "bangbang_node")[0] == pytest.approx(0.16 * gw / 0.01)
    assert drag_coefficients(scn, "svf_node")[0] == pytest.approx(0.4 * gw / (0.6 * 0.01))


def test_volume_constraint_keeps_a_porous_block_from_over_filling():
    on = run(load_scenario("porous_settling"), keep_history=False)
    off = run(load_scenario("porous_settling", ["interaction.volume_constraint=false"]),
              keep_history=False)
    assert on.status == off.status == "ok"
    assert on.metrics["max_saturation"] < 1.05
    assert off.metrics["max_saturation"] > 1.2


# --- the rigid-body reference (physics.md section 7) -------------------------------------
# Bounds on E2_rel of alpha (E2 over |w0|^2) at h = 1/16, d_p = h/2 (the CI-sized resolution);
# measured with `sandbox run drag_relaxation --set domain.cells=[32,16] --set
# interaction.scheme=S`: bangbang_node 2.3e-2, bangbang_particle 3.6e-3, svf_node 1.8e-4,
# svf_particle 1.8e-4, svf_capped 1.4e-3 (README).
E2_REL_BOUND = {"bangbang_node": 5e-2, "bangbang_particle": 2e-2, "svf_node": 1e-3,
                "svf_particle": 4e-4, "svf_capped": 3e-3}
# svf_capped clamps the cell-wise linear reconstruction, which overshoots wherever the two
# lattices have slid apart, inside the bodies too: its error is 8 times particle SVF's (E2)
# and does not fall with h (README); the floor is half its measured E2_rel
E2_REL_FLOOR = {"svf_capped": 7e-4}


@pytest.mark.parametrize("scheme", MOVING)
def test_drag_relaxation_against_the_rigid_body_solution(scheme):
    res = run(load_scenario("drag_relaxation", ["domain.cells=[32,16]",
                                                f"interaction.scheme={scheme}"]),
              keep_history=False)
    assert res.status == "ok", res.message
    assert E2_REL_FLOOR.get(scheme, 0.0) < res.metrics["E2_rel.alpha"] < E2_REL_BOUND[scheme]


def sweep(resolutions):
    out = {}
    for n in resolutions:
        for scheme in ("bangbang_node", "svf_node"):
            res = run(load_scenario("drag_relaxation", [f"domain.cells=[{2 * n},{n}]",
                                                        f"interaction.scheme={scheme}"]),
                      keep_history=False)
            assert res.status == "ok", res.message
            out[scheme, n] = math.sqrt(res.metrics["E2.alpha"])
    return out


# CI-sized: h = 1/16, 1/24, 1/32; the verification tier sweeps h = 1/16, 1/32, 1/64
SWEEPS = [(16, 24, 32), pytest.param((16, 32, 64), marks=pytest.mark.verification)]


@pytest.fixture(scope="module", params=SWEEPS, ids=["ci", "fine"])
def strip_sweep(request):
    return request.param, sweep(request.param)


def test_bang_bang_converges_linearly(strip_sweep):
    ns, e = strip_sweep
    slope = np.polyfit(np.log([1 / n for n in ns]),
                       np.log([e["bangbang_node", n] for n in ns]), 1)[0]
    assert 0.6 <= slope <= 1.6


def test_svf_beats_bang_bang_on_the_strip(strip_sweep):
    ns, e = strip_sweep
    ratio = [e["bangbang_node", n] / e["svf_node", n] for n in ns]
    assert ratio[0] >= 5
    assert min(ratio[1:]) >= 10


@pytest.mark.parametrize("n", [16, pytest.param(32, marks=pytest.mark.verification),
                               pytest.param(64, marks=pytest.mark.verification)])
def test_svf_beats_bang_bang_by_far_inside(n):
    e = {}
    for scheme in ("bangbang_node", "svf_node"):
        res = run(load_scenario("drag_relaxation_inside", [f"domain.cells=[{2 * n},{n}]",
                                                           f"interaction.scheme={scheme}"]),
                  keep_history=False)
        e[scheme] = math.sqrt(res.metrics["E2.alpha"])
    assert e["bangbang_node"] >= 100 * e["svf_node"]


def test_fixed_stone_terminal_velocity():
    res = run(load_scenario("drag_fixed_stone"), keep_history=False)
    assert res.metrics["terminal_velocity_error"] < 0.02

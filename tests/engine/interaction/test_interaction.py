"""Interaction between phases (docs/theory/fractions-and-drag.md,
docs/theory/seepage.md#the-pore-pressure and
docs/theory/references.md#rigid-bodies-coupled-by-drag): volume fractions, the six drag schemes,
stiff drag, the volume constraint, live switching, and the rigid-body reference."""

import math

import numpy as np
import pytest

from sandbox.engine import Simulation
from sandbox.engine.interaction import SCHEMES, drag_coefficients, node_integrals_1d
from sandbox.runner import run
from sandbox.scenario import load_scenario, scenario_from_dict
from tests.verify.verified import assert_passes

MOVING = [s for s in SCHEMES if s != "none"]


def two_bodies(scheme, mu=4.0, cells=16, **extra):
    """A disk of alpha across a strip of beta, moving apart along it, no gravity, no walls in
    reach."""
    doc = {
        "name": "pair",
        "domain": {"size": [2.0, 1.0], "cells": [2 * cells, cells]},
        "time": {"end": 0.05, "output_every": 0.01},
        "gravity": [0.0, 0.0],
        "phases": [
            {
                "name": "beta",
                "material": {
                    "model": "elastic",
                    "density": 1.0,
                    "bulk_modulus": 1e3,
                    "shear_modulus": 1e3,
                },
                "bodies": [
                    {
                        "shape": "box",
                        "min": [0.27, 0.41],
                        "max": [1.73, 0.59],
                        "velocity": [-0.1, 0.02],
                    }
                ],
            },
            {
                "name": "alpha",
                "material": {
                    "model": "elastic",
                    "density": 2.0,
                    "bulk_modulus": 1e3,
                    "shear_modulus": 1e3,
                },
                "bodies": [
                    {
                        "shape": "circle",
                        "center": [0.71, 0.5],
                        "radius": 0.14,
                        "velocity": [0.5, -0.05],
                    }
                ],
            },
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
    """Node-based SVF is exact for a box on the lattice
    (docs/theory/fractions-and-drag.md#the-six-schemes): phi is the body's solid fraction (1 -
    porosity = 0.6) at every node inside it, the wall nodes included (a denominator of h^2 there
    would halve it), and never more anywhere."""
    sim = Simulation(load_scenario("porous_settling"))
    sim.step(1e-9)
    phi = sim.nodal("stone")["phi"]  # box nodes, (nx+1) x (ny+1)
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
    res = run(
        two_bodies("svf_particle", mu=3e4, time={"end": 0.01, "output_every": 0.005}),
        keep_history=False,
    )
    assert res.status == "ok"
    assert res.summary["dt_limit"] == "drag"
    sim = res.sim
    assert res.summary["dt"] < 0.5 * sim.scenario.time.cfl * sim.h / sim.wave_speeds.max()


def test_only_multiphase_scenes_compile_interaction():
    single = Simulation(load_scenario("free_fall"))
    assert not any(
        e.startswith("interaction") or e == "volume_fractions" for e in single.compiled_effects
    )
    with pytest.raises(ValueError):
        single.set_setting("scheme", "svf_node")


def test_scheme_drag_and_constraint_switch_while_running():
    sim = Simulation(two_bodies("none"))
    sim.advance(steps=5)
    d = sim.diagnostics()
    w_none = d["alpha"]["vx"] - d["beta"]["vx"]
    assert w_none == pytest.approx(0.6, rel=1e-9)  # no interaction: no drag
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
    """The cell-wise linear reconstruction (docs/theory/fractions-and-drag.md#volume-fractions)
    of `phase` at points x, in numpy: phi_0 + grad phi . (x - x_c), phi_0 = sum_{p in c} V_p / h^2,
    grad phi = 12 / h^4 sum_{p in c} (x_p - x_c) V_p."""
    h, top = sim.h, [sim.nx - 1, sim.ny - 1]
    q = sim.particles(phase, fields=("x", "volume"))
    c = np.clip(np.floor(q["x"] / h).astype(int), 0, top)
    vol = np.zeros((sim.nx, sim.ny))
    mom = np.zeros((sim.nx, sim.ny, 2))
    np.add.at(vol, (c[:, 0], c[:, 1]), q["volume"])
    np.add.at(mom, (c[:, 0], c[:, 1]), (q["x"] - (c + 0.5) * h) * q["volume"][:, None])
    k = np.clip(np.floor(x / h).astype(int), 0, top)
    grad = 12.0 / h**4 * mom[k[:, 0], k[:, 1]]
    return vol[k[:, 0], k[:, 1]] / h**2 + np.einsum("ij,ij->i", grad, x - (k + 0.5) * h)


def test_svf_capped_clamps_the_cell_wise_linear_reconstruction():
    """svf_capped takes phi^b(x_p) from the cell-wise linear reconstruction by default and
    clamps it to [0, 1] (docs/theory/fractions-and-drag.md); an explicit phi_at_particle overrides
    it. The drag factors sum_I N_I mu V_p phi^b(x_p) of a state, both sides of the pair, equal the
    formula evaluated here in numpy. Once the disk's lattice has slid along beta's, the
    reconstruction overshoots in partly filled cells, and the clamp removes some of it."""
    mu = 4.0
    for scheme, setting in (("svf_capped", None), ("svf_particle", "cell_linear")):
        extra = {} if setting is None else {"phi_at_particle": setting}
        sim = Simulation(
            two_bodies(
                scheme,
                mu=mu,
                interaction={"scheme": scheme, "drag": mu, "volume_constraint": False, **extra},
            )
        )
        assert sim.phi_at_particle(scheme) == "cell_linear"
        sim.advance(until=0.03)  # the disk's lattice slides h/4 along beta's
        sim._estimate_drag()  # the drag factors of the present state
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
    assert (
        Simulation(
            two_bodies(
                "svf_capped",
                interaction={"scheme": "svf_capped", "drag": mu, "phi_at_particle": "nodal"},
            )
        ).phi_at_particle("svf_capped")
        == "nodal"
    )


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
        sides = sim.gpf.to_numpy()[0].sum(axis=(1, 2))  # (side, 2); side 1 is alpha's
        on_alpha = sim.nodal("alpha")["drag_force"].sum(axis=(0, 1))
        expect = 0.5 * (sides[1] - sides[0])
        assert np.linalg.norm(on_alpha - expect) < 1e-12 * np.linalg.norm(expect)


@pytest.mark.verification
def test_particle_svf_converges_at_second_order_on_the_strip():
    """docs/theory/fractions-and-drag.md#the-six-schemes: SVF but the capped variant converges at
    least quadratically. Measured (h = 1/16, 1/32, 1/64): E / |w0| 0.0134, 0.00342, 7.6e-4, slope
    2.06, within 0.4% of node-based SVF's errors at each h."""
    ns = (16, 32, 64)
    e = []
    for n in ns:
        res = run(
            load_scenario(
                "drag_relaxation",
                [f"domain.cells=[{2 * n},{n}]", "interaction.scheme=svf_particle"],
            ),
            keep_history=False,
        )
        assert res.status == "ok", res.message
        e.append(math.sqrt(res.metrics["E2_rel.alpha"]))
        if n == 32:  # the registry's figure (docs/verification.md)
            assert_passes("drag_relaxation_svf_particle_h32", res.metrics)
    slope = np.polyfit(np.log([1 / n for n in ns]), np.log(e), 1)[0]
    assert slope >= 2.0
    assert e[-1] < 1.0e-3


def test_drag_from_hydraulic_conductivity_depends_on_the_form():
    scn = load_scenario(
        "porous_settling", ["interaction.hydraulic_conductivity=0.01", "interaction.porosity=0.4"]
    )
    gw = 1000.0 * 9.81
    assert drag_coefficients(scn, "bangbang_node")[0] == pytest.approx(0.16 * gw / 0.01)
    assert drag_coefficients(scn, "svf_node")[0] == pytest.approx(0.4 * gw / (0.6 * 0.01))


def test_volume_constraint_keeps_a_porous_block_from_over_filling():
    on = run(load_scenario("porous_settling"), keep_history=False)
    off = run(
        load_scenario("porous_settling", ["interaction.volume_constraint=false"]),
        keep_history=False,
    )
    assert on.status == off.status == "ok"
    assert on.metrics["max_saturation"] < 1.04  # measured 1.020
    assert off.metrics["max_saturation"] > 1.2


def test_volume_constraint_is_an_exchange_that_keeps_the_momentum():
    """Two free elastic blocks that over-fill where they overlap at the start (saturation 2),
    no drag, no gravity, walls out of reach: the constraint pushes them apart (each phase's
    momentum changes by far more than round-off, and the overlap shrinks) while the total
    momentum stays put: the constraint is an exchange, equal and opposite at every node."""
    doc = {
        "name": "overlap",
        "domain": {"size": [1.0, 1.0], "cells": [16, 16]},
        "time": {"end": 0.05, "output_every": 0.01},
        "gravity": [0.0, 0.0],
        "phases": [
            {
                "name": "a",
                "material": {
                    "model": "elastic",
                    "density": 1.0,
                    "bulk_modulus": 100.0,
                    "shear_modulus": 50.0,
                },
                "bodies": [
                    {
                        "shape": "box",
                        "min": [0.3, 0.35],
                        "max": [0.55, 0.65],
                        "velocity": [0.1, 0.03],
                    }
                ],
            },
            {
                "name": "b",
                "material": {
                    "model": "elastic",
                    "density": 2.5,
                    "bulk_modulus": 100.0,
                    "shear_modulus": 50.0,
                },
                "bodies": [{"shape": "box", "min": [0.45, 0.3], "max": [0.7, 0.6]}],
            },
        ],
        "interaction": {"scheme": "none", "drag": 0.0, "volume_constraint": True},
    }
    sim = Simulation(scenario_from_dict(doc))
    assert "volume_constraint" in sim.compiled_effects
    d0 = sim.diagnostics()
    p0 = total_momentum(sim)
    sim.advance(steps=1)
    assert sim.saturation().max() > 1.99
    sim.advance(until=0.05)  # measured: saturation 2.0 -> 1.06 by t = 0.048
    d1 = sim.diagnostics()
    # each block's momentum changed by about 25 times the total (measured: 0.19 and 0.20,
    # the total 0.0082); block a was pushed back (it started at +0.1 in x), b forwards
    dpa = np.hypot(d1["a"]["px"] - d0["a"]["px"], d1["a"]["py"] - d0["a"]["py"])
    dpb = np.hypot(d1["b"]["px"] - d0["b"]["px"], d1["b"]["py"] - d0["b"]["py"])
    assert min(dpa, dpb) > 10 * np.linalg.norm(p0)
    assert d1["a"]["px"] < 0 < d1["b"]["px"]
    assert np.linalg.norm(total_momentum(sim) - p0) < 1e-12 * dpa
    assert sim.saturation().max() < 1.12


# --- the rigid-body reference (docs/theory/references.md#rigid-bodies-coupled-by-drag) ------
# Bounds on E2_rel of alpha (E2 over |w0|^2) at h = 1/16, d_p = h/2 (the CI-sized resolution);
# measured with `sandbox run drag_relaxation --set domain.cells=[32,16] --set
# interaction.scheme=S`: bangbang_node 2.3e-2, bangbang_particle 3.6e-3, svf_node 1.8e-4,
# svf_particle 1.8e-4, svf_capped 1.4e-3 (docs/schemes.md).
E2_REL_BOUND = {
    "bangbang_node": 5e-2,
    "bangbang_particle": 2e-2,
    "svf_node": 1e-3,
    "svf_particle": 4e-4,
    "svf_capped": 3e-3,
}
# svf_capped clamps the cell-wise linear reconstruction, which overshoots wherever the two
# lattices have slid apart, inside the bodies too: its error is 8 times particle SVF's (E2)
# and does not fall with h (docs/schemes.md); the floor is half its measured E2_rel
E2_REL_FLOOR = {"svf_capped": 7e-4}


@pytest.mark.parametrize("scheme", MOVING)
def test_drag_relaxation_against_the_rigid_body_solution(scheme):
    res = run(
        load_scenario("drag_relaxation", ["domain.cells=[32,16]", f"interaction.scheme={scheme}"]),
        keep_history=False,
    )
    assert res.status == "ok", res.message
    assert E2_REL_FLOOR.get(scheme, 0.0) < res.metrics["E2_rel.alpha"] < E2_REL_BOUND[scheme]
    # the figure docs/verification.md shows, against its target and its record
    assert_passes(f"drag_relaxation_{scheme}", res.metrics)


def sweep(resolutions):
    """E = sqrt(E2.alpha) per scheme and n, and each run's metrics."""
    out, metrics = {}, {}
    for n in resolutions:
        for scheme in ("bangbang_node", "svf_node"):
            res = run(
                load_scenario(
                    "drag_relaxation",
                    [f"domain.cells=[{2 * n},{n}]", f"interaction.scheme={scheme}"],
                ),
                keep_history=False,
            )
            assert res.status == "ok", res.message
            out[scheme, n] = math.sqrt(res.metrics["E2.alpha"])
            metrics[scheme, n] = res.metrics
    return out, metrics


# h = 1/16, 1/32 and 1/64, in the verification tier: each size compiles its own kernels, and a
# fast-tier sweep of h = 1/16 and 1/32 alone cost 14.5 s of CPU (23 s on one worker), which the
# fast tier's 8 minutes could not keep (457 and 480 s on a clean clone with it); the
# fast tier keeps each scheme's h = 1/16 run against the rigid-body solution
# (test_drag_relaxation_against_the_rigid_body_solution) and SVF's lead inside the other phase
SWEEPS = [pytest.param((16, 32, 64), marks=pytest.mark.verification)]


@pytest.fixture(scope="module", params=SWEEPS, ids=["fine"])
def strip_sweep(request):
    e, metrics = sweep(request.param)
    return request.param, e, metrics


def test_the_strip_sweeps_figures_are_the_pages(strip_sweep):
    """The sweep's h = 1/32 runs are the registry's drag_relaxation_<scheme>_h32 entries (the
    same command); their figures against the registry's targets and records."""
    ns, _, metrics = strip_sweep
    for scheme in ("bangbang_node", "svf_node"):
        assert_passes(f"drag_relaxation_{scheme}_h32", metrics[scheme, 32])


def test_bang_bang_converges_linearly(strip_sweep):
    ns, e, _ = strip_sweep
    slope = np.polyfit(np.log([1 / n for n in ns]), np.log([e["bangbang_node", n] for n in ns]), 1)[
        0
    ]
    assert 0.6 <= slope <= 1.6


def test_svf_beats_bang_bang_on_the_strip(strip_sweep):
    ns, e, _ = strip_sweep
    ratio = [e["bangbang_node", n] / e["svf_node", n] for n in ns]
    assert ratio[0] >= 5
    assert min(ratio[1:]) >= 10


@pytest.mark.parametrize(
    "n",
    [
        16,
        pytest.param(32, marks=pytest.mark.verification),
        pytest.param(64, marks=pytest.mark.verification),
    ],
)
def test_svf_beats_bang_bang_by_far_inside(n):
    e = {}
    for scheme in ("bangbang_node", "svf_node"):
        res = run(
            load_scenario(
                "drag_relaxation_inside",
                [f"domain.cells=[{2 * n},{n}]", f"interaction.scheme={scheme}"],
            ),
            keep_history=False,
        )
        e[scheme] = math.sqrt(res.metrics["E2.alpha"])
        if n == 16:  # the registry's drag_inside_<scheme> (docs/verification.md)
            assert_passes(f"drag_inside_{scheme}", res.metrics)
    assert e["bangbang_node"] >= 100 * e["svf_node"]


# --- drag at every stiffness (docs/theory/fractions-and-drag.md#integrating-the-exchange) ---
# mu = 10 .. 1e7 is x = dt D / m_a from about 2e-3 to 2e3 at drag_fixed_stone's CFL step; the
# steady state must be m g / (mu V) at every x (relaxing the velocity after the forces kept
# x e^-x / (1 - e^-x) of it: 0.33 at x = 2, 0 at x = 10; the disk stood still at mu = 1e5).
STIFFNESS = [10.0, 1e3, 1e5, 1e7]


@pytest.mark.parametrize("mu", STIFFNESS)
def test_fixed_stone_terminal_velocity_at_every_stiffness(mu):
    """svf_node: a disk in a fixed stone reaches m g / (mu V) within 1% (measured: 0.25% at
    mu = 10, what is left of the transient at 6 tau; round-off above). From mu = 1e3 on, tau is
    1e-3 or less, and 0.05 s is 50 tau."""
    end = 0.6 if mu < 100 else 0.05
    res = run(
        load_scenario("drag_fixed_stone", [f"interaction.drag={mu}", f"time.end={end}"]),
        keep_history=False,
    )
    assert res.status == "ok", res.message
    assert res.metrics["terminal_velocity_error"] < 0.01
    # the figures docs/verification.md shows, against their targets and records
    assert_passes(
        "drag_fixed_stone" + ("" if mu == 10.0 else f"_mu{mu:.0e}".replace("+0", "")), res.metrics
    )


def _filled_stone(scheme, mu, cells=16, end=0.05, **extra):
    """alpha fills a fixed stone that fills the box: every node, the wall nodes included, holds
    both phases wholly, so that bang-bang's shared volume (the node's integral) is exact too and
    the terminal velocity is rho g / mu. Slip sides hold x; the open top and bottom let alpha
    fall through (it leaves the box at the bottom)."""
    doc = {
        "name": "filled_stone",
        "domain": {"size": [1.0, 1.0], "cells": [cells, cells]},
        "time": {"end": end, "output_every": end / 5},
        "gravity": [0.0, -1.0],
        "boundaries": {"left": "slip", "right": "slip", "bottom": "open", "top": "open"},
        "phases": [
            {
                "name": "stone",
                "fixed": True,
                "material": {
                    "model": "elastic",
                    "density": 2.0,
                    "bulk_modulus": 1e3,
                    "shear_modulus": 1e3,
                },
                "bodies": [{"shape": "box", "min": [0.0, 0.0], "max": [1.0, 1.0]}],
            },
            {
                "name": "alpha",
                "material": {
                    "model": "elastic",
                    "density": 1.0,
                    "bulk_modulus": 10.0,
                    "shear_modulus": 10.0,
                },
                "bodies": [{"shape": "box", "min": [0.0, 0.0], "max": [1.0, 1.0]}],
            },
        ],
        "interaction": {"scheme": scheme, "drag": mu, "volume_constraint": False},
    }
    doc.update(extra)
    return scenario_from_dict(doc)


def _inner_velocity(sim, phase):
    """The mass-averaged velocity of a phase's particles more than two cells from the top and
    bottom of the box."""
    d = sim.particles(phase)
    y = d["x"][:, 1]
    inner = (y > 2 * sim.h) & (y < sim.size[1] - 2 * sim.h)
    return (d["mass"][inner, None] * d["v"][inner]).sum(axis=0) / d["mass"][inner].sum()


@pytest.mark.parametrize("mu", STIFFNESS[1:])
def test_bang_bang_reaches_the_terminal_velocity_at_every_stiffness(mu):
    """bangbang_node where its shared volume is exact: alpha (soft, K = G = 10, so that x = 4,
    400 and 4e4 at 16 cells) fills a stone that fills the box. From rest, the particles more
    than two cells from the open top and bottom reach rho g / mu within 1% in 0.05 s (50 tau or
    more), the side walls' columns included (with mu h^2 there, twice their shared volume, they
    fell at half speed). Near the open top and bottom the nodes hold half their mass against
    whole node integrals: bang-bang's over-count at a body's edge (an O(h) layer; it is also
    why drag_fixed_stone's disk falls 33% slow under bang-bang at every mu at h = 1/32), which is
    its spatial error, not the time integration's. mu = 10 is not here: at x = 0.04 the form the
    engine had kept 0.98 of the steady state already, and within the 0.1 s of tau the whole box
    moves as one body, the edge rows' over-count slowing its interior too (1.2% in 0.05 s from
    rho g / mu, measured)."""
    v_inf = 1.0 / mu
    sim = Simulation(_filled_stone("bangbang_node", mu))
    sim.advance(until=0.05)
    vbar = _inner_velocity(sim, "alpha")
    assert abs(vbar[1] + v_inf) < 0.01 * v_inf
    assert abs(vbar[0]) < 1e-6 * v_inf


def test_three_phases_reach_the_coupled_steady_state():
    """Three phases (backward Euler on each node's 3 x 3 system): alpha and gamma fill a fixed
    stone, each dragged by the stone (mu1, mu2) and by each other (mu3). The steady state is
    rho_a g = mu1 v_a + mu3 (v_a - v_g), rho_g g = mu2 v_g + mu3 (v_g - v_a), per unit volume
    (bang-bang, every node full); x is about 40 to 100, far past where explicit drag holds.
    Without the third pair they would fall at 1e-4 and 3e-4; with it, 1.67e-4 and 2.33e-4."""
    mu1, mu2, mu3 = 1e4, 1e4, 1e4
    soft = {"model": "elastic", "bulk_modulus": 10.0, "shear_modulus": 10.0}
    box = [{"shape": "box", "min": [0.0, 0.0], "max": [1.0, 1.0]}]
    phases = [
        {
            "name": "stone",
            "fixed": True,
            "bodies": box,
            "material": {
                "model": "elastic",
                "density": 2.0,
                "bulk_modulus": 1e3,
                "shear_modulus": 1e3,
            },
        },
        {"name": "alpha", "material": {**soft, "density": 1.0}, "bodies": box},
        {"name": "gamma", "material": {**soft, "density": 3.0}, "bodies": box},
    ]
    pairs = [
        {"phases": ["stone", "alpha"], "drag": mu1},
        {"phases": ["stone", "gamma"], "drag": mu2},
        {"phases": ["alpha", "gamma"], "drag": mu3},
    ]
    sim = Simulation(
        _filled_stone(
            "bangbang_node",
            1.0,
            phases=phases,
            interaction={"scheme": "bangbang_node", "pairs": pairs, "volume_constraint": False},
        )
    )
    sim.advance(until=0.02)
    A = np.array([[mu1 + mu3, -mu3], [-mu3, mu2 + mu3]])
    va, vg = np.linalg.solve(A, [-1.0, -3.0])
    assert _inner_velocity(sim, "alpha")[1] == pytest.approx(va, rel=0.01)
    assert _inner_velocity(sim, "gamma")[1] == pytest.approx(vg, rel=0.01)
    assert abs(va - vg) > 0.1 * abs(va)  # the pair's own drag did not tie them


def test_three_free_phases_keep_momentum_and_lose_energy_under_stiff_drag():
    """No fixed phase, no gravity: backward Euler keeps the nodes' total momentum to
    round-off and the kinetic energy falls (x up to about 1e3)."""
    doc = {
        "name": "three",
        "domain": {"size": [2.0, 1.0], "cells": [32, 16]},
        "time": {"end": 0.05, "output_every": 0.01},
        "gravity": [0.0, 0.0],
        "phases": [
            {
                "name": "beta",
                "material": {
                    "model": "elastic",
                    "density": 1.0,
                    "bulk_modulus": 1e3,
                    "shear_modulus": 1e3,
                },
                "bodies": [
                    {
                        "shape": "box",
                        "min": [0.27, 0.41],
                        "max": [1.73, 0.59],
                        "velocity": [-0.1, 0.02],
                    }
                ],
            },
            {
                "name": "alpha",
                "material": {
                    "model": "elastic",
                    "density": 2.0,
                    "bulk_modulus": 1e3,
                    "shear_modulus": 1e3,
                },
                "bodies": [
                    {
                        "shape": "circle",
                        "center": [0.71, 0.5],
                        "radius": 0.14,
                        "velocity": [0.5, -0.05],
                    }
                ],
            },
            {
                "name": "gamma",
                "material": {
                    "model": "fluid",
                    "density": 1.0,
                    "bulk_modulus": 1e3,
                    "viscosity": 0.0,
                },
                "bodies": [
                    {
                        "shape": "circle",
                        "center": [1.2, 0.5],
                        "radius": 0.2,
                        "velocity": [-0.3, 0.1],
                    }
                ],
            },
        ],
        "interaction": {"scheme": "svf_node", "drag": 1e6, "volume_constraint": False},
    }
    sim = Simulation(scenario_from_dict(doc))
    p0 = total_momentum(sim)
    scale = sum(np.hypot(d["px"], d["py"]) for d in sim.initial.values())
    ke0 = sum(d["ke"] for d in sim.initial.values())
    for _ in range(100):
        sim.step()
        ke = sum(d["ke"] for d in sim.diagnostics().values())
        assert np.isfinite(ke) and ke <= ke0 * (1 + 1e-12)
    assert np.linalg.norm(total_momentum(sim) - p0) / scale < 1e-10
    assert ke < 0.9 * ke0

"""Hard cases stay numerically stable: a stress suite.

Every case runs under `Checked`, which after each step asserts: every particle finite; each
phase's mass conserved (what left through an open side counted back in); and the total energy
(kinetic + gravitational potential + elastic strain energy) never above the initial energy plus
the work gravity has done by more than 1% of that budget. Each case then asserts its own
property. The fast tier keeps every scene small (a few hundred particles); the `verification`
tier (`pytest -m verification`) runs the full sweeps and the long run.

Where the engine does not hold a criterion yet, the test says so: `xfail(strict=True,
raises=EnergyGain)` (or SimulationUnstable), with what was measured. Such a test fails as soon
as the engine holds the criterion there, so the mark cannot outlive the defect.

The strain energy of a particle (docs/model.md; materials.py's law), from its state:
    volumetric  U = K V0 ((e - 1) exp(e) + 1),  e = -p / K, the elastic volumetric strain: the
                potential of p = -K ln J (d U = -p dV exactly; K e^2 V0 / 2 for small e)
    deviatoric  |tau|^2 / (4 G) V, tau the deviatoric stress (zz included; G |dev eps|^2)
The hypoelastic deviatoric law has no exact potential, so at large strains (tens of percent)
this is an estimate; the criterion's 1% then measures the estimate too. A neo_hookean particle
stores V0 psi(F), its law's own energy (materials.py), exact at any strain.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from sandbox.engine import Simulation, SimulationUnstable
from sandbox.engine.interaction import SCHEMES
from sandbox.engine.materials import lame_lambda, neo_hookean_energy
from sandbox.methods import drag
from sandbox.model import SHAPES
from sandbox.runner import run
from sandbox.scenario import ScenarioError, load_scenario, scenario_from_dict
from tests.conftest import merge

G = 9.81
NODE_SCHEMES = [s for s in SCHEMES if drag.get(s).node]  # bangbang_node, svf_node
PARTICLE_SCHEMES = [s for s in SCHEMES if drag.get(s).particle]
AL = {
    "off": (False, "cell"),
    "cell": (True, "cell"),
    "jbar": (True, "jbar"),
    "bbar": (True, "bbar"),
}


# ============================================================================ the common checks


class EnergyGain(AssertionError):
    """The total energy rose above the initial energy plus gravity's work by more than 1%."""


def energy(sim: Simulation) -> dict[str, float]:
    """Kinetic, gravitational (-m g.x) and strain energy of the moving, active particles."""
    n, scn = sim.n, sim.scenario
    pid = sim.pid.to_numpy()[:n]
    fixed = np.array([ph.fixed for ph in scn.phases])
    moving = (sim.active.to_numpy()[:n] == 1) & ~fixed[pid]
    K = np.array([ph.material.bulk_modulus for ph in scn.phases])[pid]
    Gs = np.array([ph.material.shear_modulus for ph in scn.phases])[pid]
    m, v, x = sim.mass.to_numpy()[:n], sim.v.to_numpy()[:n], sim.x.to_numpy()[:n]
    p, tau = sim.pressure.to_numpy()[:n], sim.tau.to_numpy()[:n]
    V0, J = sim.vol0.to_numpy()[:n], sim.J.to_numpy()[:n]
    e = -p / K
    u = K * V0 * ((e - 1.0) * np.exp(e) + 1.0)
    u += (
        np.where(Gs > 0, (tau * tau).sum(axis=(1, 2)) / (4.0 * np.where(Gs > 0, Gs, 1.0)), 0.0)
        * V0
        * J
    )
    hyper = np.array([ph.material.model == "neo_hookean" for ph in scn.phases])[pid]
    if hyper.any():  # a hyperelastic particle's own stored energy, exact (from F)
        lam = np.array([lame_lambda(ph.material) for ph in scn.phases])[pid]
        F = sim.F.to_numpy()[:n]
        u[hyper] = V0[hyper] * neo_hookean_energy(F[hyper], Gs[hyper], lam[hyper])
    ke = 0.5 * m * (v * v).sum(axis=1)
    pe = -m * (x @ np.array(scn.gravity, dtype=float))
    k, s, q = ke[moving].sum(), u[moving].sum(), pe[moving].sum()
    return {"ke": k, "strain": s, "pe": q, "total": k + s + q, "mech": k + s}


class Checked:
    """A simulation stepped under the common checks (module docstring). `worst` is the largest
    energy excess seen, as a fraction of the budget (initial kinetic + strain energy, plus the
    most work gravity has done so far)."""

    TOL = 0.01

    def __init__(self, sim: Simulation):
        self.sim = sim
        self.e0 = energy(sim)
        self.d0 = sim.diagnostics()
        self.max_work = 0.0
        self.worst = -math.inf
        self.checks = 0

    def check(self) -> dict:
        sim = self.sim
        d = sim.diagnostics()
        for name, row in d.items():
            vals = [row[k] for k in ("mass", "px", "py", "ke", "outflow_mass")]
            assert all(map(math.isfinite, vals)), (name, row)
            m0 = self.d0[name]["mass"]
            assert row["mass"] + row["outflow_mass"] == pytest.approx(m0, rel=1e-12, abs=1e-300), (
                name,
                row["mass"],
                row["outflow_mass"],
                m0,
            )
        act = sim.active.to_numpy()[: sim.n] == 1
        assert np.isfinite(sim.x.to_numpy()[: sim.n][act]).all()
        assert np.isfinite(sim.v.to_numpy()[: sim.n][act]).all()
        e = energy(sim)
        assert all(map(math.isfinite, e.values())), e
        self.max_work = max(self.max_work, self.e0["pe"] - e["pe"])
        budget = self.e0["mech"] + self.max_work
        gain = e["total"] - self.e0["total"]
        excess = gain / budget if budget > 0 else (0.0 if gain <= 1e-12 else math.inf)
        self.worst = max(self.worst, excess)
        self.checks += 1
        if excess > self.TOL:
            raise EnergyGain(
                f"step {sim.steps}, t = {sim.time:.4g}: total energy "
                f"{e['total']:.6g} is {excess:.1%} of the budget {budget:.4g} above "
                f"the initial {self.e0['total']:.6g} (kinetic {e['ke']:.4g}, strain "
                f"{e['strain']:.4g})"
            )
        return d

    def run(
        self,
        steps: int | None = None,
        until: float | None = None,
        every: int = 1,
        dt: float | None = None,
        after=None,
    ) -> dict:
        """Step (`steps` times, or to `until`), checking every `every` steps and at the end;
        `after(sim, diagnostics)` sees each check. Returns the last diagnostics."""
        sim, k = self.sim, 0
        d = None
        while (steps is None or k < steps) and (until is None or sim.time < until):
            sim.step(dt)
            k += 1
            if k % every == 0:
                d = self.check()
                if after is not None:
                    after(sim, d)
        if k % every:
            d = self.check()
            if after is not None:
                after(sim, d)
        return d


def scene(**doc) -> object:
    """A scenario from a plain dict, with the fields every scene here shares filled in."""
    base = {"name": "stress", "time": {"end": 1.0}, "gravity": [0.0, 0.0]}
    return scenario_from_dict(merge(base, doc))


def mat(model: str, density=1000.0, K=1e6, G=None, **extra) -> dict:
    out = {"model": model, "density": density, "bulk_modulus": K, **extra}
    if G is not None:
        out["shear_modulus"] = G
    return out


def box(x0, y0, x1, y1, velocity=(0.0, 0.0)) -> dict:
    return {"shape": "box", "min": [x0, y0], "max": [x1, y1], "velocity": list(velocity)}


def momentum(d: dict) -> np.ndarray:
    return np.array([sum(r["px"] for r in d.values()), sum(r["py"] for r in d.values())])


# ============================================================================ 1. stiff drag


def drag_pair(scheme: str, mu: float):
    """A disk of alpha across a strip of beta, moving apart along it: no gravity, no wall in
    reach for the steps run here (a few hundred particles)."""
    return scene(
        domain={"size": [1.0, 0.5], "cells": [24, 12]},
        phases=[
            {
                "name": "beta",
                "material": mat("elastic", 1.0, 1e3, 1e3),
                "bodies": [box(0.15, 0.2, 0.85, 0.3, (-0.1, 0.02))],
            },
            {
                "name": "alpha",
                "material": mat("elastic", 2.0, 1e3, 1e3),
                "bodies": [
                    {
                        "shape": "circle",
                        "center": [0.35, 0.25],
                        "radius": 0.1,
                        "velocity": [0.5, -0.05],
                    }
                ],
            },
        ],
        interaction={"scheme": scheme, "drag": mu, "volume_constraint": False},
    )


def relative_speed(d: dict) -> float:
    return math.hypot(d["alpha"]["vx"] - d["beta"]["vx"], d["alpha"]["vy"] - d["beta"]["vy"])


class DragWatch:
    """Case 1's own property, after every step: kinetic energy never above its initial value,
    momentum conserved to 1e-10, the relative speed never above its initial value."""

    def __init__(self, checked: Checked):
        d0 = checked.d0
        self.ke0 = sum(r["ke"] for r in d0.values())
        self.p0 = momentum(d0)
        self.scale = sum(math.hypot(r["px"], r["py"]) for r in d0.values())
        self.w0 = relative_speed(d0)
        self.w = self.w0
        self.limits = set()

    def __call__(self, sim, d):
        self.limits.add(sim.last_dt.limit)
        ke = sum(r["ke"] for r in d.values())
        assert ke <= self.ke0 * (1 + 1e-12), (sim.steps, ke, self.ke0)
        assert np.linalg.norm(momentum(d) - self.p0) <= 1e-10 * self.scale, sim.steps
        self.w = relative_speed(d)
        assert self.w <= self.w0 * (1 + 1e-9), (sim.steps, self.w, self.w0)


MU_SWEEP = [1e-3, 1e-1, 1e1, 1e3, 1e5, 1e7, 1e9]


@pytest.mark.parametrize("scheme", NODE_SCHEMES)
def test_stiff_drag_node_schemes_across_mu(scheme):
    """One scene, mu raised live from 1e-3 to 1e9 (20 CFL steps each): the exact nodal
    exchange keeps every property at every mu, and drag does relax the relative speed."""
    sim = Simulation(drag_pair(scheme, MU_SWEEP[0]))
    checked = Checked(sim)
    watch = DragWatch(checked)
    for mu in MU_SWEEP:
        sim.set_setting("drag", mu)
        checked.run(steps=20, after=watch)
    assert watch.limits == {"cfl"}
    assert watch.w < 0.5 * watch.w0


@pytest.mark.parametrize("scheme", NODE_SCHEMES)
def test_stiff_drag_node_schemes_from_the_start_at_1e9(scheme):
    """mu = 1e9 from the first step, 200 CFL steps: the relative speed drops at once, may ring
    through zero (the elastic waves carry it back), and never exceeds its start."""
    sim = Simulation(drag_pair(scheme, 1e9))
    checked = Checked(sim)
    watch = DragWatch(checked)
    checked.run(steps=1, after=watch)
    assert watch.w < 0.6 * watch.w0  # the overlap relaxed in one step
    checked.run(steps=199, after=watch)
    assert watch.limits == {"cfl"}


@pytest.mark.verification
@pytest.mark.parametrize("mu", [10.0**k for k in range(-3, 10)])
@pytest.mark.parametrize("scheme", NODE_SCHEMES)
def test_stiff_drag_node_schemes_each_mu(scheme, mu):
    sim = Simulation(drag_pair(scheme, mu))
    checked = Checked(sim)
    watch = DragWatch(checked)
    checked.run(steps=600, after=watch)
    assert watch.limits == {"cfl"}


@pytest.mark.parametrize("scheme", PARTICLE_SCHEMES)
def test_particle_schemes_keep_to_their_automatic_dt(scheme):
    """Particle-based drag is explicit: its automatic step follows the drag limit as mu rises
    (1 to 1e9, live), and at that step every property holds (30 steps each: ten or more drag
    relaxation times)."""
    sim = Simulation(drag_pair(scheme, 1.0))
    checked = Checked(sim)
    watch = DragWatch(checked)
    for mu in (1.0, 1e3, 1e6, 1e9):
        sim.set_setting("drag", mu)
        watch.limits.clear()
        checked.run(steps=30, after=watch)
        if mu >= 1e3:
            assert watch.limits == {"drag"}, (mu, watch.limits)
            assert sim.last_dt.dt <= sim.scenario.time.cfl / float(sim.drag_rate[None]) * 1.001
    assert watch.w < 0.5 * watch.w0


@pytest.mark.verification
@pytest.mark.parametrize("mu", [10.0**k for k in range(-3, 10)])
@pytest.mark.parametrize("scheme", PARTICLE_SCHEMES)
def test_particle_schemes_each_mu(scheme, mu):
    sim = Simulation(drag_pair(scheme, mu))
    checked = Checked(sim)
    watch = DragWatch(checked)
    checked.run(steps=200, after=watch)


# ======================================================================= 2. near incompressibility

K_NI = 1e6
NEAR_INCOMPRESSIBLE = {
    # nu = 0.499: K / G = 2 (1 + nu) / (3 (1 - 2 nu)) = 499.67
    "solid_nu0.499": mat("elastic", 1000.0, K_NI, K_NI / 499.67),
    "solid_KG1e4": mat("elastic", 1000.0, K_NI, K_NI / 1e4),
    # the tension cut-off (on by default) off: with it free water parts where the slumping
    # block spreads, at zero pressure, and its volume grows (measured +10% at t = 0.4 without
    # anti-locking, +7.4% with the cell average), which this volume criterion would count as
    # compression's failure; what is checked here is the anti-locking of a stiff fluid
    "fluid": mat("fluid", 1000.0, K_NI, tension_cutoff=False),
    # the unified law's stiff fluid: a small elastic-plastic shear part, K / G = 1e4
    "stiff_fluid_KG1e4": mat(
        "elastoplastic", 1000.0, K_NI, K_NI / 1e4, friction_angle=0.0, cohesion=50.0
    ),
}
CELL_GAINS = pytest.mark.xfail(
    strict=True,
    raises=EnergyGain,
    reason="the cell average on an elastic solid with K/G >= 500 gains energy without damping "
    "(measured over 1 s from rest on the floor: +52% at K/G = 500 and x36 at 1e4 with "
    "linear hats, where the block then flies out of the open top; +15% / x6 GIMP, "
    "+6.5% / +45% quadratic; jbar, and the cell average at K/G <= 100, keep the "
    "criterion): a particle that crosses into a cell changes the cell's mean, and every "
    "pressure there jumps. bbar, the energy-consistent cell average, keeps it (its "
    "cases below); such a scene loads with a warning naming bbar and jbar",
)


def near_incompressible(material: str, method: str, shape: str):
    """A block released from rest on a slip floor (zero stress, so it settles and, for the
    fluids, slumps), open top; 16 x 8 cells, 2 x 2 particles per cell."""
    al, how = AL[method]
    return scene(
        domain={"size": [1.0, 0.5], "cells": [16, 8]},
        gravity=[0.0, -G],
        numerics={"shape": shape},
        boundaries={"left": "slip", "right": "slip", "bottom": "slip", "top": "open"},
        phases=[
            {
                "name": "body",
                "material": NEAR_INCOMPRESSIBLE[material],
                "bodies": [box(0.25, 0.0, 0.75, 0.25)],
            }
        ],
        anti_locking=al,
        anti_locking_method=how,
    )


def _near_incompressible(material, method, shape, until):
    sim = Simulation(near_incompressible(material, method, shape))
    checked = Checked(sim)
    vol0 = sim.vol0.to_numpy()[: sim.n].sum()
    worst = [0.0]

    def volume(s, d):
        v = (s.vol0.to_numpy()[: s.n] * s.J.to_numpy()[: s.n]).sum()
        worst[0] = max(worst[0], abs(v / vol0 - 1.0))

    checked.run(until=until, every=4, after=volume)
    # nearly incompressible: the body keeps its volume (measured below 1.4%)
    assert worst[0] < 0.03, worst[0]
    assert sim.diagnostics()["body"]["outflow_mass"] == 0.0  # nothing flew out of the top
    return checked


# every material, method and shape at least once (the verification tier runs all 36)
NI_FAST = [
    ("solid_nu0.499", "jbar", "linear"),
    ("solid_KG1e4", "jbar", "quadratic"),
    ("fluid", "cell", "linear"),
    ("stiff_fluid_KG1e4", "cell", "gimp"),
    pytest.param("solid_nu0.499", "cell", "linear", marks=CELL_GAINS),
    # bbar where the cell average gains (over 1 s, 16 x 8 cells: the worst excess -3.7% of the
    # budget at nu = 0.499 on linear hats, -5.6% at K/G = 1e4 on quadratic B-splines)
    ("solid_KG1e4", "bbar", "quadratic"),
]


@pytest.mark.parametrize("material,method,shape", NI_FAST)
def test_near_incompressible_with_anti_locking(material, method, shape):
    _near_incompressible(material, method, shape, until=0.4)


@pytest.mark.verification
@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("method", ["cell", "jbar", "bbar"])
@pytest.mark.parametrize("material", sorted(NEAR_INCOMPRESSIBLE))
def test_near_incompressible_every_combination(material, method, shape, request):
    if method == "cell" and material.startswith("solid"):
        request.applymarker(CELL_GAINS)
    _near_incompressible(material, method, shape, until=1.0)


# ============================================================================ 3. impact


def impact(model: str, shape: str, transfer="flip", cells=16):
    """A block moving at half its P-wave speed at a slip wall, no gravity."""
    K, Gm = 1e5, (None if model == "fluid" else 5e4)
    c = math.sqrt((K + 4.0 * (Gm or 0.0) / 3.0) / 1000.0)
    return scene(
        domain={"size": [1.0, 1.0], "cells": [cells, cells]},
        numerics={"shape": shape, "transfer": transfer},
        phases=[
            {
                "name": "block",
                "material": mat(model, 1000.0, K, Gm),
                "bodies": [box(0.5, 0.375, 0.75, 0.625, (0.5 * c, 0.0))],
            }
        ],
    ), c


HYPOELASTIC = pytest.mark.xfail(
    strict=True,
    raises=EnergyGain,
    reason="an elastic block at half its wave speed compresses by 30 to 70% (J down to 0.3), "
    "far outside the small-strain hypoelastic law, which has no energy it conserves: "
    "measured +4.7% of the budget (linear hats, 16 x 16) and +2.0% (APIC, quadratic), "
    "+27% (linear) and +31% (quadratic) at 32 x 32; FLIP on quadratic B-splines keeps "
    "it at 16 x 16, and the fluid's volumetric law, which has a potential, everywhere. "
    "Kept for small strains; the hyperelastic neo_hookean holds this impact (its "
    "cases below), and the loader warns when an elastic body starts faster than 0.2 "
    "of its wave speed",
)
# neo_hookean (the same K and G) never rose above its start (worst excess +0.0000%, J down
# to 0.44, bounced at 0.34 c on linear hats, 0.36 c with APIC on quadratic splines)
IMPACT_FAST = [
    ("fluid", "linear", "flip"),
    ("fluid", "gimp", "apic"),
    ("elastic", "quadratic", "flip"),
    ("neo_hookean", "linear", "flip"),
    ("neo_hookean", "quadratic", "apic"),
    pytest.param("elastic", "quadratic", "apic", marks=HYPOELASTIC),
    pytest.param("elastic", "linear", "flip", marks=HYPOELASTIC),
]


def _impact(model, shape, transfer, cells):
    scn, c = impact(model, shape, transfer, cells)
    sim = Simulation(scn)
    checked = Checked(sim)
    d = checked.run(until=0.12, every=2)
    x = sim.particles("block")["x"]
    assert x.min() >= 0.0 and x.max() <= 1.0  # held inside the box
    vx = d["block"]["vx"]
    assert -0.5 * c <= vx <= 0.0, vx / c  # it stopped or came back, no faster
    if model != "fluid":
        assert vx < -0.2 * c, vx / c  # a solid bounces (measured 0.33 to 0.4 of c)
    return sim


@pytest.mark.parametrize("model,shape,transfer", IMPACT_FAST)
def test_block_hits_a_wall_at_half_its_wave_speed(model, shape, transfer):
    _impact(model, shape, transfer, 16)


def test_apic_on_linear_hats_is_refused_before_the_impact():
    """APIC's affine matrix is the velocity gradient, which is its B D^-1 only for splines;
    on linear hats (D_p singular where a particle sits on a node) this impact collapsed a
    particle's volume (J < 0) at step 98 of the automatic step. The validator refuses the
    combination, in one line that names what works (the command line's exit 2:
    tests/cli/test_cli.py, apic_on_linear_hats); on GIMP the same impact holds (IMPACT_FAST)."""
    with pytest.raises(ScenarioError) as info:
        impact("elastic", "linear", "apic")
    assert info.value.errors == [
        "<dict>: numerics.transfer: apic needs shape quadratic or gimp (it collapses "
        "particles on linear hats); with linear use flip"
    ]


@pytest.mark.verification
@pytest.mark.parametrize(
    "model,shape",
    [
        ("fluid", "linear"),
        ("fluid", "quadratic"),
        ("neo_hookean", "linear"),
        ("neo_hookean", "quadratic"),
        pytest.param("elastic", "linear", marks=HYPOELASTIC),
        pytest.param("elastic", "quadratic", marks=HYPOELASTIC),
    ],
)
def test_block_hits_a_wall_finer(model, shape):
    _impact(model, shape, "flip", 32)


# ============================================================================ 4. the edges


def jet(boundaries, shape="quadratic"):
    """A soft fluid block thrown at the top-right corner at (2, 2) m/s, no gravity, at an
    automatic step of cfl 0.8."""
    return scene(
        domain={"size": [1.0, 1.0], "cells": [16, 16]},
        time={"end": 0.25, "output_every": 0.05, "cfl": 0.8},
        numerics={"shape": shape},
        boundaries=boundaries,
        phases=[
            {
                "name": "jet",
                "material": mat("fluid", 1000.0, 10.0),
                "bodies": [box(0.6, 0.6, 0.85, 0.85, (2.0, 2.0))],
            }
        ],
    )


def test_particles_reaching_a_closed_side_are_held_and_counted():
    """Quadratic B-splines reach past the last node, so particles of a fast jet step over the
    walls: each is put back on the side and counted, none is lost."""
    sim = Simulation(jet("slip"))
    checked = Checked(sim)
    checked.run(until=0.25)
    x = sim.particles("jet")["x"]
    assert x.min() >= 0.0 and x.max() <= 1.0
    assert sim.diagnostics()["jet"]["count"] == sim.counts[0]
    assert sim.clamp_counts()["jet"] > 0
    assert np.isclose(x, 1.0).any()  # some sit on the sides


def test_particles_leaving_through_an_open_side_are_counted_out():
    """Open right side, closed top: some particles go (their mass and momentum counted out,
    so mass and momentum with the outflow stay exact), others are held at the top."""
    sim = Simulation(jet({"right": "open", "top": "slip"}))
    checked = Checked(sim)
    p0 = momentum(checked.d0)
    d = checked.run(until=0.12)
    row = d["jet"]
    assert 0 < row["count"] < sim.counts[0] and row["outflow_mass"] > 0
    assert row["px"] + row["outflow_px"] == pytest.approx(p0[0], rel=1e-10)
    assert sim.clamp_counts()["jet"] > 0
    # held below the closed top; past the open side only until their support has left the box
    x = sim.particles("jet")["x"]
    assert x[:, 1].max() <= 1.0 and x[:, 0].max() <= 1.0 + sim._reach * sim.h


def test_held_particles_are_reported_in_the_summary(tmp_path):
    res = run(jet("slip"), tmp_path, keep_history=False)
    assert res.status == "ok"
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["clamped"]["jet"] == res.sim.clamp_counts()["jet"] > 0
    assert any("held inside a closed side" in w for w in s["warnings"]), s["warnings"]


# ============================================================================ 5. odd phases


def odd_phases(scheme: str):
    """Four phases: 'water' (1000 kg/m^3) with 'air' (1 kg/m^3, density ratio 1000) wholly
    inside it, sharing its space as a mixture (drag couples them; the volume constraint is
    off, as in drag_relaxation_inside: with it, the over-filled start would release the
    penalty's energy, which the energy here does not count), 'speck' of one particle far from
    both, 'ghost' with no particle at all; the water block falls onto a slip floor."""
    dp = 1.0 / 16 / 2
    sx, sy = 3.5 * dp, 25.5 * dp  # one lattice site, (i + 1/2) d_p
    return scene(
        domain={"size": [1.0, 1.0], "cells": [16, 16]},
        gravity=[0.0, -G],
        numerics={"particles_per_cell": 2},
        phases=[
            {
                "name": "water",
                "material": mat("fluid", 1000.0, 1e5),
                "bodies": [box(0.25, 0.25, 0.75, 0.5)],
            },
            {
                "name": "air",
                "material": mat("fluid", 1.0, 1e2),
                "bodies": [box(0.375, 0.3125, 0.625, 0.4375)],
            },
            {
                "name": "speck",
                "material": mat("elastic", 500.0, 1e5, 1e5),
                "bodies": [box(sx - 0.4 * dp, sy - 0.4 * dp, sx + 0.4 * dp, sy + 0.4 * dp)],
            },
            {
                "name": "ghost",
                "material": mat("fluid", 1000.0, 1e5),
                "bodies": [{"shape": "circle", "center": [0.9, 0.9], "radius": 0.1 * dp}],
            },
        ],
        interaction={"scheme": scheme, "drag": 100.0, "volume_constraint": False},
    )


# bangbang_particle in the verification tier (12 s of CPU): the fast tier keeps svf_node
@pytest.mark.parametrize(
    "scheme", ["svf_node", pytest.param("bangbang_particle", marks=pytest.mark.verification)]
)
def test_one_particle_empty_phase_inside_and_a_density_ratio_of_1000(scheme):
    sim = Simulation(odd_phases(scheme))
    assert sim.counts.tolist()[2:] == [1, 0] and sim.counts[1] > 0
    checked = Checked(sim)
    t_fall = 0.1  # before anything reaches the floor
    d = checked.run(until=t_fall)
    # the speck is alone: it falls freely, exactly; the ghost stays empty and reads zero
    assert d["speck"]["vy"] == pytest.approx(-G * sim.time, rel=1e-10)
    assert d["ghost"]["mass"] == 0 and d["ghost"]["count"] == 0 and d["ghost"]["vx"] == 0
    # in free fall nothing stresses the water or drags the air: both fall as one
    assert d["water"]["vy"] == pytest.approx(-G * sim.time, rel=1e-9)
    assert d["air"]["vy"] == pytest.approx(-G * sim.time, rel=1e-6)
    # ... and what they gained in kinetic energy is what gravity did (the energy's own check:
    # positions move with v^{n+1}, so the potential runs ahead by m g^2 t dt / 2, 0.9% here)
    e = energy(sim)["total"] - checked.e0["total"]
    assert -0.02 * checked.max_work < e <= 1e-9 * checked.max_work, (e, checked.max_work)
    d = checked.run(until=0.4)  # the water lands, and carries the air with it
    air = sim.particles("air")["x"]
    water = sim.particles("water")["x"]
    assert air.min(axis=0).min() >= 0.0 and air[:, 1].max() <= water[:, 1].max() + 1.0 / 16
    assert abs(d["air"]["vy"] - d["water"]["vy"]) < 1.0


# ============================================================================ 6. grids and ppc


def column(cells: int, ppc: int, shape="linear"):
    """A fluid column filling the lower half of a closed unit box, released from zero stress:
    it sinks by about rho g H^2 / (2 K) = 1.2 mm and rings (4 H / c = 0.2 s). Its fluid keeps
    its tension (tension_cutoff: false), the law p = -K e of either sign whose limits these
    cases measured (ONE_PPC_FINE's figures). With the cut-off on, as a fluid is by default
    now the ringing's tension is cut, and at one particle per cell the 64 x 64
    GIMP and quadratic columns held to t = 1 and the linear one's top row came down 3% by 0.4 s
    (0.477 against 0.492; `.ci/run`'s verification tier, where those cases then passed)."""
    return scene(
        domain={"size": [1.0, 1.0], "cells": [cells, cells]},
        gravity=[0.0, -G],
        numerics={"particles_per_cell": ppc, "shape": shape},
        phases=[
            {
                "name": "water",
                "material": mat("fluid", 1000.0, 1e5, tension_cutoff=False),
                "bodies": [box(0.0, 0.0, 1.0, 0.5)],
            }
        ],
    )


class Sinks(AssertionError):
    """The column sank further than its ringing can take it: it is compacting."""


# the static sink of the column's mean height, rho g H^2 / (3 K); ringing doubles it at most
STATIC_SINK = 1000.0 * G * 0.5**2 / (3 * 1e5)
ONE_PPC_FINE = pytest.mark.xfail(
    strict=True,
    raises=Sinks,
    reason="with one particle per cell the column compacts, without any energy gain (an "
    "accuracy failure, not a blow-up): at 64 x 64 its mean height is 72 mm down after "
    "0.4 s on linear hats (16 mm at 32 x 32, 99 mm there by 1 s), where the static sink "
    "is 8 mm; GIMP and quadratic B-splines hold it for 0.4 s and are 33 mm down by 1 s. "
    "Its particles are not compressed: at 0.4 s their volumes sum V0 J add up to 0.970 "
    "of the start while its top row is 23% lower (0.378 m against 0.492 m) "
    "(test_one_particle_per_cell_column_closes_up_without_compressing): one velocity "
    "gradient per cell leaves nodal motions it does not see, and the particles close "
    "up along them without any strain; 2 x 2 per cell holds (6.8 mm at 64 x 64, 0.4 s). "
    "Not fixed: the loader warns about it "
    "(test_one_particle_per_cell_fluid_is_warned_about)",
)


def _column(cells, ppc, shape="linear", until=0.4):
    sim = Simulation(column(cells, ppc, shape))
    checked = Checked(sim)
    y0 = sim.particles("water")["x"][:, 1].mean()
    checked.run(until=until, every=max(1, cells // 8))
    y = sim.particles("water")["x"][:, 1]
    # inside the box, and no particle thrown more than two cells above the surface (at 64 x 64
    # with 6 x 6 per cell a few spray up to 1.4 cells after 1 s)
    assert 0.0 <= y.min() and y.max() <= 0.5 + 2.0 / cells, y.max()
    sink = y0 - y.mean()
    if not -1.0 / cells <= sink <= 2 * STATIC_SINK + 1.0 / cells:
        raise Sinks(
            f"the mean height moved {sink * 1e3:.1f} mm down (static "
            f"{STATIC_SINK * 1e3:.1f} mm, h = {1e3 / cells:.1f} mm)"
        )
    return sim


@pytest.mark.parametrize(
    "cells,ppc,shape", [(4, 1, "linear"), (4, 6, "linear"), (16, 6, "gimp"), (64, 1, "quadratic")]
)
def test_coarse_and_fine_grids_few_and_many_particles(cells, ppc, shape):
    _column(cells, ppc, shape)


def test_one_particle_per_cell_fluid_is_warned_about(tmp_path):
    """The limit ONE_PPC_FINE measures is not fixed, so the loader says so: a fluid under
    gravity at one particle per cell loads with a warning naming 2 x 2 per cell, which a run
    carries into summary.json (and the command line onto stderr: tests/cli/test_cli.py)."""
    scn = column(16, 1)
    (w,) = scn.warnings
    assert w.startswith(
        "<dict>: numerics.particles_per_cell: one particle per cell lets a "
        "fluid (phases[0], 'water') compact under its own weight"
    ), w
    assert w.endswith("use 2 (2 x 2 per cell) or more"), w
    assert column(16, 2).warnings == ()
    short = dataclasses.replace(
        scn, time=dataclasses.replace(scn.time, end=0.01, output_every=0.01)
    )
    res = run(short, tmp_path, keep_history=False)
    assert res.status == "ok"
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["warnings"][0] == w, s["warnings"]


@pytest.mark.verification
def test_one_particle_per_cell_column_closes_up_without_compressing():
    """Why ONE_PPC_FINE fails (64 x 64, linear hats, 0.4 s): the column's top row comes down
    by 23% (0.492 m to 0.378 m) while its particles' volumes sum V0 J keep 0.970 of their
    start: the particles close up without straining, along nodal motions that one velocity
    gradient per cell does not see (2 x 2 per cell: 6.8 mm of sink, ONE_PPC_FINE's figures)."""
    sim = Simulation(column(64, 1))
    V0 = sim.vol0.to_numpy()[: sim.n]
    top0 = np.sort(sim.x.to_numpy()[: sim.n, 1])[-64:].mean()
    sim.advance(until=0.4)
    top = np.sort(sim.x.to_numpy()[: sim.n, 1])[-64:].mean()
    assert top < 0.85 * top0, (top, top0)  # measured 0.77
    assert (V0 * sim.J.to_numpy()[: sim.n]).sum() > 0.95 * V0.sum()  # measured 0.970


@pytest.mark.verification
@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("cells,ppc", [(4, 1), (4, 6), (64, 1), (64, 6)])
def test_grids_and_particles_every_shape(cells, ppc, shape, request):
    if (cells, ppc) == (64, 1):
        request.applymarker(ONE_PPC_FINE)
    _column(cells, ppc, shape, until=1.0)


# ============================================================================ 7. long run


def _long_column(steps: int, damping: float):
    """The shipped hydrostatic column, damped (as shipped) or not: the energy never rises
    above its start, and over the second half of the run it does not trend upward."""
    sim = Simulation(load_scenario("hydrostatic_column", [f"numerics.damping={damping}"]))
    checked = Checked(sim)
    t, e = [], []

    def record(s, d):
        t.append(s.time)
        e.append(energy(s)["total"])

    checked.run(steps=steps, every=max(steps // 400, 1), after=record)
    t, e = np.array(t), np.array(e)
    half = t >= t[-1] / 2
    slope = np.polyfit(t[half], e[half], 1)[0]
    budget = checked.e0["mech"] + checked.max_work
    # the upward trend over the second half, as a fraction of the budget
    assert slope * (t[-1] - t[half][0]) < 0.002 * budget, (slope, budget)
    return checked


@pytest.mark.parametrize("damping", [10.0, 0.0])
def test_hydrostatic_column_energy_does_not_drift_upward(damping):
    _long_column(3000, damping)


@pytest.mark.verification
@pytest.mark.parametrize("damping", [10.0, 0.0])
def test_hydrostatic_column_100k_steps(damping):
    _long_column(100_000, damping)


# ============================================================================ 8. the matrix


def two_phase(scheme: str, method: str, shape: str):
    """An elastic block resting on the floor with a fluid disk moving through it (they share
    space, so drag acts; the volume constraint is off: its penalty energy is not counted);
    16 x 16 cells, 250 particles."""
    al, how = AL[method]
    return scene(
        domain={"size": [1.0, 1.0], "cells": [16, 16]},
        gravity=[0.0, -G],
        numerics={"shape": shape},
        phases=[
            {
                "name": "solid",
                "material": mat("elastic", 2000.0, 1e5, 5e4),
                "bodies": [box(0.25, 0.0, 0.75, 0.375)],
            },
            {
                "name": "fluid",
                "material": mat("fluid", 1000.0, 1e4),
                "bodies": [
                    {
                        "shape": "circle",
                        "center": [0.45, 0.2],
                        "radius": 0.1,
                        "velocity": [1.0, 0.5],
                    }
                ],
            },
        ],
        interaction={"scheme": scheme, "drag": 1e3, "volume_constraint": False},
        anti_locking=al,
        anti_locking_method=how,
    )


def _matrix(scheme, method, shape):
    sim = Simulation(two_phase(scheme, method, shape))
    Checked(sim).run(steps=40)
    assert (
        sim.anti_locking
        == {"off": "none", "cell": "cell_average", "jbar": "jbar", "bbar": "bbar"}[method]
    )


# the node-based schemes under each anti-locking setting but bbar, on linear and GIMP shapes:
# each combination compiles its own kernels (7 to 13 s of CPU for a particle-based one), so the
# fast tier keeps three; the verification tier runs all 54, and the particle-based schemes
# step in the fast tier in test_particle_schemes_keep_to_their_automatic_dt
MATRIX_FAST = [
    ("none", "off", "linear"),
    ("bangbang_node", "cell", "gimp"),
    ("svf_node", "jbar", "linear"),
]


@pytest.mark.parametrize("scheme,method,shape", MATRIX_FAST)
def test_scheme_anti_locking_and_shape(scheme, method, shape):
    _matrix(scheme, method, shape)


@pytest.mark.verification
@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("method", ["off", "cell", "jbar"])  # bbar: one cell above
@pytest.mark.parametrize("scheme", SCHEMES)
def test_scheme_anti_locking_and_shape_all(scheme, method, shape):
    _matrix(scheme, method, shape)


# ======================================================================= runs that fail clearly


def test_a_forced_step_beyond_the_cfl_limit_names_it_and_a_stable_step(make_scenario):
    """The message names the phase, step, time, what went wrong and the limit the step broke;
    the step it suggests does run stably for as long."""
    sim = Simulation(make_scenario(time={"dt": 0.01, "end": 1.0}))
    with pytest.raises(SimulationUnstable) as info:
        sim.advance(until=1.0)
    err = info.value
    msg = str(err)
    assert err.phase == "block" and err.limit == "cfl" and err.step == sim.steps
    assert err.time == pytest.approx(0.01 * err.step)
    assert f"phase 'block' at step {err.step}, t = {err.time:.6g}" in msg
    assert "dt = 0.01 exceeds the CFL limit" in msg
    assert (
        "collapsed volume (J <= 0)" in msg
        or "faster than the runaway limit" in msg
        or "not finite" in msg
    ), msg
    assert f"time.dt <= {err.stable_dt:.3g}" in msg and err.stable_dt < 0.01
    calm = Simulation(make_scenario(time={"dt": err.stable_dt, "end": 1.0}))
    Checked(calm).run(until=err.time, every=20)


def test_a_forced_step_beyond_the_drag_limit_names_it():
    probe = Simulation(drag_pair("svf_particle", 1e4))
    limit = probe.choose_dt()
    assert limit.limit == "drag"
    sim = Simulation(drag_pair("svf_particle", 1e4))
    with pytest.raises(SimulationUnstable) as info:
        for _ in range(200):
            sim.step(20 * limit.dt)
    err = info.value
    assert err.limit == "drag" and "exceeds the drag limit" in str(err), str(err)
    assert err.stable_dt <= limit.dt * 1.01


def test_an_automatic_step_that_still_blows_up_says_it_kept_to_its_limits():
    """USL at cfl 1 (docs/theory/two-phase-mpm.md#one-step-transfers-and-update-order: MUSL is the
    safer default): the step kept to the CFL limit, so the message says so and points at cfl, the
    update and damping."""
    scn = scene(
        domain={"size": [1.0, 0.5], "cells": [16, 8]},
        gravity=[0.0, -G],
        time={"end": 1.0, "cfl": 1.0},
        numerics={"update": "usl"},
        phases=[
            {
                "name": "body",
                "material": mat("elastic", 1000.0, 1e6, 4.6e5),
                "bodies": [box(0.25, 0.1, 0.75, 0.35)],
            }
        ],
    )
    sim = Simulation(scn)
    with pytest.raises(SimulationUnstable) as info:
        sim.advance(until=1.0)
    err = info.value
    assert err.limit is None and "kept to every time-step limit (cfl)" in str(err), str(err)
    assert "smaller time.cfl" in str(err)

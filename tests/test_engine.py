"""The engine core: shape functions, transfers, materials, walls, seeding, time step, live
settings."""

import math

import numpy as np
import pytest
import taichi as ti

from sandbox.engine import Simulation, SimulationUnstable, runtime
from sandbox.engine.materials import drucker_prager, make_return_mapping, neo_hookean_energy
from sandbox.engine.seeding import seed_phase
from sandbox.engine.shapes import make_stencil, support
from sandbox.model import SHAPES

G = 9.81


@pytest.mark.parametrize("shape", SHAPES)
def test_shape_functions_partition_of_unity_and_gradients(shape):
    """sum N = 1, sum grad N = 0, sum N x_I = x (linear reproduction), grad N = dN/dx
    numerically."""
    runtime.ensure("cpu", "f64")
    h = 0.1
    stencil = make_stencil(shape, ti.f64, 1.0 / h, 0.25)
    n = support(shape)
    pts = np.random.default_rng(1).uniform(0.3, 0.7, size=(200, 2))
    xs = ti.Vector.field(2, ti.f64, shape=len(pts))
    out = ti.field(ti.f64, shape=(len(pts), 6))
    xs.from_numpy(pts)

    @ti.kernel
    def evaluate(eps: ti.f64):
        for p in xs:
            base, w, dw = stencil(xs[p])
            s = 0.0
            g = ti.Vector([0.0, 0.0])
            rep = ti.Vector([0.0, 0.0])
            fd = 0.0
            for a, b in ti.static(ti.ndrange(n, n)):
                N = w[a, 0] * w[b, 1]
                s += N
                g += ti.Vector([dw[a, 0] * w[b, 1], w[a, 0] * dw[b, 1]])
                rep += N * ti.cast(base + ti.Vector([a, b]), ti.f64) * h
            # central difference of the first node's 1-D weight along x against its derivative
            bp, wp, _ = stencil(xs[p] + ti.Vector([eps, 0.0]))
            bm, wm, _ = stencil(xs[p] - ti.Vector([eps, 0.0]))
            if bp[0] == base[0] and bm[0] == base[0]:
                fd = ti.abs((wp[1, 0] - wm[1, 0]) / (2 * eps) - dw[1, 0])
            out[p, 0] = s
            out[p, 1] = g.norm()
            out[p, 2] = (rep - xs[p]).norm()
            out[p, 3] = fd

    evaluate(1e-7)
    r = out.to_numpy()
    assert np.abs(r[:, 0] - 1).max() < 1e-12
    assert r[:, 1].max() < 1e-9
    assert r[:, 2].max() < 1e-12
    assert r[:, 3].max() < 1e-4 / h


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


def test_neo_hookean_stress_is_the_derivative_of_its_energy(make_scenario):
    """neo_hookean (materials.py): after a strong homogeneous stretch and shear (F several
    tens of percent from I), every particle's stress is its energy's derivative, J sigma =
    (d psi / d F) F^T in plane and J sigma_zz = lambda ln J; its F is the product of the steps'
    (I + dt L), so det F is the particle's volume ratio J. Scenes without the model carry no F."""
    soft = {"model": "neo_hookean", "density": 1000.0, "bulk_modulus": 100.0, "shear_modulus": 60.0}
    scn = make_scenario(
        gravity=[0.0, 0.0],
        phases=[
            {
                "name": "block",
                "material": soft,
                "bodies": [
                    {
                        "shape": "box",
                        "min": [0.3, 0.3],
                        "max": [0.6, 0.6],
                        "velocity": ["1.5 * (x - 0.45) + 0.8 * (y - 0.45)", "-0.6 * (y - 0.45)"],
                    }
                ],
            }
        ],
    )
    sim = Simulation(scn)
    assert "deformation_gradient" in sim.compiled_effects
    sim.advance(until=0.3)
    F = sim.F.to_numpy()[: sim.n]
    sig = sim.sigma.to_numpy()[: sim.n]
    J = np.linalg.det(F)
    assert np.abs(F - np.eye(2)).max() > 0.3  # far from small strain
    assert J == pytest.approx(sim.J.to_numpy()[: sim.n], rel=1e-9)
    Gm, lam = 60.0, 100.0 - 2.0 * 60.0 / 3.0
    eps = 1e-6
    P = np.zeros_like(F)  # d psi / d F, central differences
    for a in range(2):
        for b in range(2):
            dF = np.zeros((2, 2))
            dF[a, b] = eps
            P[:, a, b] = (
                neo_hookean_energy(F + dF, Gm, lam) - neo_hookean_energy(F - dF, Gm, lam)
            ) / (2 * eps)
    kirchhoff = np.einsum("pab,pcb->pac", P, F)
    assert np.abs(J[:, None, None] * sig - kirchhoff).max() < 1e-6 * np.abs(kirchhoff).max()
    p = sim.pressure.to_numpy()[: sim.n]
    szz = lam * np.log(J) / J
    assert p == pytest.approx(-(sig[:, 0, 0] + sig[:, 1, 1] + szz) / 3.0, rel=1e-9, abs=1e-12)
    plain = Simulation(make_scenario())
    assert not hasattr(plain, "F") and "deformation_gradient" not in plain.compiled_effects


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


def leaving_block(make_scenario):
    """A fluid block moving out through an open right side."""
    return make_scenario(
        gravity=[0.0, 0.0],
        boundaries={"right": "open"},
        time={"end": 0.1, "output_every": 0.01},
        phases=[
            {
                "name": "block",
                "material": {"model": "fluid", "density": 1000.0, "bulk_modulus": 1e5},
                "bodies": [
                    {"shape": "box", "min": [0.6, 0.4], "max": [0.95, 0.6], "velocity": [2.0, 0.5]}
                ],
            }
        ],
    )


def test_open_side_lets_particles_go_and_counts_outflow(make_scenario):
    scn = leaving_block(make_scenario)
    sim = Simulation(scn)
    d0 = sim.initial["block"]
    sim.advance(until=0.1)
    d = sim.diagnostics()["block"]
    assert 0 < d["count"] < sim.counts[0]  # some left, some stayed
    assert d["outflow_mass"] > 0
    assert d["mass"] + d["outflow_mass"] == pytest.approx(d0["mass"], rel=1e-12)
    assert d["px"] + d["outflow_px"] == pytest.approx(d0["px"], rel=1e-10)
    assert d["py"] + d["outflow_py"] == pytest.approx(d0["py"], rel=1e-10)
    # a particle goes once its support has left the box (linear hats: one cell past the side)
    x = sim.particles("block")["x"]
    assert x[:, 0].max() <= 1.0 + sim.h
    assert "open_boundary" in sim.compiled_effects


def test_reset_puts_the_scene_back_in_place(make_scenario):
    """Simulation.reset(): the same fields back at t = 0 exactly as built (particles that
    left through the open side back, the outflow counters zero, a live setting back to the
    scenario's), in the same Taichi program; the run after it is the run before it."""
    scn = leaving_block(make_scenario)
    sim = Simulation(scn)
    built, d0, gen = sim.particles("block", include_inactive=True), sim.initial, sim.generation
    runs = []
    for _ in range(2):
        sim.set_setting("damping", 5.0)
        sim.advance(until=0.1)
        runs.append((sim.particles("block", include_inactive=True), sim.diagnostics(), sim.steps))
        assert runs[-1][1]["block"]["outflow_mass"] > 0
        sim.reset()
        assert sim.time == 0.0 and sim.steps == 0 and sim.generation == gen
        assert float(sim.damping[None]) == scn.numerics.damping
        again = sim.particles("block", include_inactive=True)
        for k in built:
            np.testing.assert_array_equal(again[k], built[k], err_msg=k)
        assert sim.diagnostics() == d0 == sim.initial
    (p1, dg1, n1), (p2, dg2, n2) = runs
    assert n1 == n2
    for k in p1:
        np.testing.assert_allclose(p2[k], p1[k], rtol=1e-9, atol=1e-12, err_msg=k)
    assert dg2["block"]["outflow_mass"] == pytest.approx(dg1["block"]["outflow_mass"], rel=1e-9)


def test_closed_sides_hold_particles_inside_and_count_them(make_scenario):
    """A particle past a closed side (as an overshooting step leaves it) is put back on the side
    and counted; nothing indexes outside the grid. Walls stop normal motion, so a stable step
    never gets there by itself: place the particles there, as the step would."""
    scn = make_scenario(
        gravity=[0.0, 0.0],
        numerics={"shape": "quadratic"},
        phases=[
            {
                "name": "block",
                "material": {"model": "fluid", "density": 1000.0, "bulk_modulus": 1e4},
                "bodies": [
                    {"shape": "box", "min": [0.8, 0.8], "max": [1.0, 1.0], "velocity": [1.0, 1.0]}
                ],
            }
        ],
    )
    sim = Simulation(scn)
    x = sim.x.to_numpy()
    x[:4] = [[1.03, 0.9], [0.9, 1.02], [1.01, 1.02], [1.0, 1.0]]  # within the ghost nodes
    sim.x.from_numpy(x)
    sim.advance(until=0.02)
    x = sim.particles("block")["x"]
    assert x.min() >= 0.0 and x.max() <= 1.0
    assert sim.diagnostics()["block"]["count"] == sim.counts[0]
    assert sim.clamp_counts()["block"] >= 4
    assert np.isfinite(sim.particles("block")["v"]).all()


def _sliding_pair(make_scenario, bottom, steps=5):
    """A solid block and a fluid block side by side on the floor, both moving along it at
    0.2, nothing else acting (no gravity, no coupling): the velocity of each one's bottom row
    of particles after a few steps (MUSL: both the grid update's walls and the remap's)."""
    scn = make_scenario(
        gravity=[0.0, 0.0],
        boundaries={"bottom": bottom},
        interaction={"volume_constraint": False},
        phases=[
            {
                "name": "block",
                "material": {
                    "model": "elastic",
                    "density": 1000.0,
                    "bulk_modulus": 1e5,
                    "shear_modulus": 1e5,
                },
                "bodies": [
                    {
                        "shape": "box",
                        "min": [0.125, 0.0],
                        "max": [0.375, 0.25],
                        "velocity": [0.2, 0.0],
                    }
                ],
            },
            {
                "name": "water",
                "material": {"model": "fluid", "density": 1000.0, "bulk_modulus": 1e5},
                "bodies": [
                    {"shape": "box", "min": [0.5, 0.0], "max": [0.75, 0.25], "velocity": [0.2, 0.0]}
                ],
            },
        ],
    )
    sim = Simulation(scn)
    if steps:
        sim.advance(steps=steps)
    out = {}
    for name in ("block", "water"):
        d = sim.particles(name, fields=("x", "v"))
        low = d["x"][:, 1] < 0.5 * sim.h
        out[name] = d["v"][low]
    return sim, out


def test_a_plain_no_slip_floor_pins_a_solid_and_lets_a_fluid_slide(make_scenario):
    """boundaries.bottom: no_slip holds a solid's nodes on the floor still, while a fluid
    (model fluid) only loses its flow into the floor: its bottom row keeps the tangential
    velocity it had, exactly (nothing else acts on it), and never moves into the floor."""
    sim, v = _sliding_pair(make_scenario, "no_slip")
    assert sim.walls[2] == (1, 0)  # bottom: block no_slip, water slip
    assert "walls_per_phase" in sim.compiled_effects
    assert np.allclose(v["water"][:, 0], 0.2, rtol=1e-9)
    assert np.allclose(v["water"][:, 1], 0.0, atol=1e-12)
    assert v["block"][:, 0].max() < 0.1  # held back by the wall nodes


def test_a_side_given_per_phase_can_pin_the_fluid_and_let_the_solid_slide(make_scenario):
    sim, v = _sliding_pair(make_scenario, {"water": "no_slip"})
    assert sim.walls[2] == (0, 1)  # the block, not named, slips
    assert np.allclose(v["block"][:, 0], 0.2, rtol=1e-6)
    assert v["water"][:, 0].max() < 0.1
    # every phase alike (as a single-phase scene's sides are): one kind per side, compiled
    sim, _ = _sliding_pair(make_scenario, {"water": "no_slip", "block": "no_slip"}, steps=0)
    assert sim.walls[2] == (1, 1) and "walls_per_phase" not in sim.compiled_effects


def test_seeding_is_deterministic_and_jitter_stays_in_its_cell(make_scenario):
    scn = make_scenario(numerics={"particles_per_cell": 3, "seed_jitter": 0.3, "seed": 7})
    a, b = seed_phase(scn, 0), seed_phase(scn, 0)
    assert np.array_equal(a.x, b.x)
    dp = scn.domain.h / 3
    assert len(a.x) == round(0.25 / dp) * round(0.25 / dp)
    assert np.abs(a.x - a.lattice).max() <= 0.3 * dp + 1e-15
    assert np.abs(a.x - a.lattice).max() > 0.1 * dp
    other = seed_phase(
        make_scenario(numerics={"particles_per_cell": 3, "seed_jitter": 0.3, "seed": 8}), 0
    )
    assert not np.array_equal(a.x, other.x)
    assert np.array_equal(seed_phase(make_scenario(), 0).x, seed_phase(make_scenario(), 0).lattice)


@pytest.mark.parametrize(
    "body,area",
    [
        ({"shape": "circle", "center": [0.5, 0.5], "radius": 0.3}, math.pi * 0.09),
        ({"shape": "polygon", "vertices": [[0.1, 0.1], [0.9, 0.1], [0.5, 0.8]]}, 0.5 * 0.8 * 0.7),
    ],
)
def test_seeded_volume_matches_the_body(make_scenario, body, area):
    scn = make_scenario(
        domain={"size": [1.0, 1.0], "cells": [64, 64]},
        phases=[
            {
                "name": "p",
                "material": {"model": "fluid", "density": 1.0, "bulk_modulus": 1.0},
                "bodies": [body],
            }
        ],
    )
    s = seed_phase(scn, 0)
    assert s.volume.sum() == pytest.approx(area, rel=0.01)


def test_a_phase_seeded_at_its_own_density(make_scenario):
    """phases[].particles_per_cell: that phase's lattice is h / 4 (16 particles a cell, each
    V0 = d_p^2, the same volume and mass in all), the other phase keeps numerics' 2 x 2."""
    two = make_scenario(
        phases=[
            {
                "name": "a",
                "material": {"model": "fluid", "density": 1.0, "bulk_modulus": 1.0},
                "bodies": [{"shape": "box", "min": [0.0, 0.0], "max": [0.25, 0.25]}],
            },
            {
                "name": "b",
                "particles_per_cell": 4,
                "material": {"model": "fluid", "density": 1.0, "bulk_modulus": 1.0},
                "bodies": [{"shape": "box", "min": [0.5, 0.5], "max": [0.75, 0.75]}],
            },
        ]
    )
    a, b = seed_phase(two, 0), seed_phase(two, 1)
    assert len(a.x) == 4 * 4 * 4 and len(b.x) == 16 * 4 * 4  # a 4 x 4-cell box each
    assert a.volume.sum() == pytest.approx(b.volume.sum(), rel=1e-12)
    assert np.allclose(np.unique(b.x[:, 0]) % (1 / 64), 1 / 128)  # d_p = h / 4, centred


def test_drucker_prager_return_lands_on_the_yield_surface():
    runtime.ensure("cpu", "f64")
    rm = make_return_mapping(ti.f64)
    K, G = 1e4, 5e3
    alpha, k, beta = drucker_prager(30.0, 5.0, 10.0)
    rng = np.random.default_rng(3)
    n = 400
    dev = rng.normal(size=(n, 3, 3)) * 8
    dev = 0.5 * (dev + dev.transpose(0, 2, 1))
    dev -= np.trace(dev, axis1=1, axis2=2)[:, None, None] / 3 * np.eye(3)
    taus = ti.Matrix.field(3, 3, ti.f64, shape=n)
    ps = ti.field(ti.f64, shape=n)
    res = ti.field(ti.f64, shape=(n, 3))
    taus.from_numpy(dev)
    ps.from_numpy(rng.uniform(-5, 40, size=n))

    @ti.kernel
    def go():
        for i in taus:
            tau, p, dvp, dxi = rm(taus[i], ps[i], K, G, alpha, k, beta)
            res[i, 0] = ti.sqrt(0.5 * (tau * tau).sum()) - (k + alpha * p)
            res[i, 1] = dxi
            res[i, 2] = (tau - taus[i]).norm()

    go()
    r = res.to_numpy()
    sq = np.sqrt(0.5 * (dev**2).sum(axis=(1, 2)))
    f_trial = sq - (k + alpha * ps.to_numpy())
    yielding = f_trial > 0
    assert yielding.sum() > 50 and (~yielding).sum() > 50
    assert np.abs(r[yielding, 0]).max() < 1e-9 * (1 + sq.max())  # on the surface (or apex)
    assert (r[yielding, 1] > 0).all()
    assert np.abs(r[~yielding, 2]).max() == 0.0 and (r[~yielding, 1] == 0).all()


def test_soil_column_yields_and_only_plastic_scenes_compile_the_return(make_scenario):
    soil = {
        "model": "elastoplastic",
        "density": 2000.0,
        "bulk_modulus": 2e6,
        "shear_modulus": 1e6,
        "friction_angle": 30.0,
        "cohesion": 0.0,
    }
    scn = make_scenario(
        time={"end": 0.25, "output_every": 0.05},
        phases=[
            {
                "name": "soil",
                "material": soil,
                "bodies": [{"shape": "box", "min": [0.0, 0.0], "max": [0.25, 0.5]}],
            }
        ],
    )
    sim = Simulation(scn)
    sim.advance(until=0.25)
    parts = sim.particles("soil")
    assert np.isfinite(parts["x"]).all()
    assert parts["plastic_strain"].max() > 0
    assert parts["x"][:, 0].max() > 0.25 + scn.domain.h  # the column spreads
    assert "return_mapping" in sim.compiled_effects
    assert "return_mapping" not in Simulation(make_scenario()).compiled_effects


def test_live_settings_change_between_steps(make_scenario):
    sim = Simulation(make_scenario())
    sim.advance(until=0.02)
    sim.set_setting("damping", 200.0)
    sim.advance(until=0.04)
    v2 = sim.diagnostics()["block"]["vy"]
    assert v2 == pytest.approx(-G / 200.0, rel=0.05)  # heavy damping: terminal speed g / c
    sim.set_setting("damping", 0.0)
    sim.set_setting("gravity", [0.0, 0.0])
    sim.advance(until=0.05)
    assert sim.diagnostics()["block"]["vy"] == pytest.approx(v2, rel=1e-9)
    with pytest.raises(KeyError):
        sim.set_setting("bogus", 1.0)
    with pytest.raises(ValueError):
        Simulation(make_scenario(gravity=[0.0, 0.0])).set_setting("gravity", [0.0, -1.0])


def test_time_step_reports_its_limit(make_scenario):
    sim = Simulation(make_scenario())
    assert sim.choose_dt().limit == "cfl"
    c = math.sqrt((1e6 + 4e6 / 3) / 1000.0)
    assert sim.choose_dt().dt == pytest.approx(0.3 * scn_h(sim) / c, rel=1e-9)
    visc = make_scenario(
        phases=[
            {
                "name": "honey",
                "material": {
                    "model": "fluid",
                    "density": 1000.0,
                    "bulk_modulus": 1e4,
                    "viscosity": 1e4,
                },
                "bodies": [{"shape": "box", "min": [0.2, 0.2], "max": [0.8, 0.6]}],
            }
        ]
    )
    assert Simulation(visc).choose_dt().limit == "viscous"
    assert Simulation(make_scenario(time={"dt": 1e-5})).choose_dt().limit == "fixed"


def scn_h(sim):
    return sim.h


def test_too_large_a_forced_step_stops_with_where_and_what_to_try(make_scenario):
    sim = Simulation(make_scenario(time={"dt": 0.01, "end": 1.0}))
    with pytest.raises(SimulationUnstable) as exc:
        sim.advance(until=1.0)
    msg = str(exc.value)
    assert "phase 'block'" in msg and "step" in msg and "t = " in msg and "time.dt <=" in msg
    assert exc.value.stable_dt < 0.01


def test_a_phase_with_no_particles_runs(make_scenario):
    scn = make_scenario(
        phases=[
            BASE_BLOCK,
            {
                "name": "speck",
                "material": {"model": "fluid", "density": 1.0, "bulk_modulus": 1.0},
                "bodies": [{"shape": "circle", "center": [0.1, 0.1], "radius": 0.001}],
            },
        ]
    )
    sim = Simulation(scn)
    assert sim.counts.tolist()[1] == 0
    sim.advance(until=0.02)
    d = sim.diagnostics()
    assert d["speck"]["mass"] == 0 and d["speck"]["vx"] == 0
    assert d["block"]["vy"] == pytest.approx(-G * sim.time, rel=1e-10)


BASE_BLOCK = {
    "name": "block",
    "material": {
        "model": "elastic",
        "density": 1000.0,
        "bulk_modulus": 1.0e6,
        "shear_modulus": 1.0e6,
    },
    "bodies": [{"shape": "box", "min": [0.375, 0.5], "max": [0.625, 0.75]}],
}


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

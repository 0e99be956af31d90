"""materials.py: the constitutive laws (neo_hookean's stress from its energy, the
Drucker-Prager return mapping, a yielding soil column)."""

import numpy as np
import pytest
import taichi as ti

from sandbox.engine import Simulation, runtime
from sandbox.engine.materials import drucker_prager, make_return_mapping, neo_hookean_energy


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

"""The shipped scenes against their analytic and experimental references (docs/verification.md).

CI-sized here; `pytest -m verification` adds the finer runs.
"""

import numpy as np
import pytest

from sandbox.runner import run
from sandbox.scenario import load_scenario
from tests.verify.verified import assert_passes

# Each figure is held to its target and its record by the verify registry
# (sandbox/data/verification.yaml, docs/verification.json) through assert_passes.


def run_scene(name, *overrides):
    res = run(load_scenario(name, list(overrides)))
    assert res.status == "ok", res.message
    return res


def column(res, key):
    return np.array([row[key] for row in res.history])


def test_free_fall_follows_g_t_and_keeps_its_mass():
    res = run_scene("free_fall")
    assert_passes("free_fall", res.metrics)
    mass = column(res, "block.mass")
    assert np.abs(mass - mass[0]).max() <= 1e-14 * mass[0]
    # the metric saw most of the fall before the block reached the floor
    t = column(res, "time")
    vy = column(res, "block.vy")
    early = t < 0.2
    assert np.allclose(vy[early], -9.81 * t[early], rtol=1e-10, atol=1e-13)


def test_colliding_blocks_conserve_momentum():
    res = run_scene("colliding_blocks")
    assert_passes("colliding_blocks", res.metrics)
    # they did collide: the block (x < 1 at the start, moving at +0.6) was slowed down
    parts = res.sim.particles("blocks")
    block = parts["x"][:, 0] < np.median(parts["x"][:, 0])
    assert parts["v"][block, 0].mean() < 0.5


def test_hydrostatic_column_settles_to_rho_g_depth():
    res = run_scene("hydrostatic_column")
    assert_passes("hydrostatic_column", res.metrics)  # pressure_error, pressure_noise
    ke = column(res, "water.ke")
    assert ke[-1] < 1e-3 * ke.max()  # it has settled


def test_vibrating_bar_frequency_converges_under_refinement():
    """h = 1 and the shipped h = 0.5, each against its target and record, in one test: the
    error falls at an order above 1.5 (the method is second order in h)."""
    coarse = run_scene("vibrating_bar", "domain.cells=[26,1]").metrics
    default = run_scene("vibrating_bar").metrics  # 52 x 2, h = 0.5
    assert_passes("vibrating_bar_h1", coarse)
    assert_passes("vibrating_bar", default)
    order = np.log2(coarse["frequency_error"] / default["frequency_error"])
    assert order > 1.5, (coarse["frequency_error"], default["frequency_error"])


# nu = 0.3 at E = 100: K = E / (3 (1 - 2 nu)), G = E / (2 (1 + nu))
BAR_NU03 = [
    "phases.bar.material.bulk_modulus=83.33333333333333",
    "phases.bar.material.shear_modulus=38.46153846153846",
    "time.end=12",
]


def test_vibrating_bar_at_nu_03_follows_the_plane_strain_axial_modulus():
    """The bar's top is free, so its axial modulus is E / (1 - nu^2), not K + 4G/3:
    at nu = 0.3 the run (measured: frequency_error 1.4e-3, 1.5 periods on the default grid)
    matches the new reference and misses the old one by 9.5%."""
    res = run_scene("vibrating_bar", *BAR_NU03)
    assert_passes("vibrating_bar_nu03", res.metrics)
    K, G = 83.33333333333333, 38.46153846153846
    omega_old = np.pi / 50.0 * np.sqrt(K + 4.0 * G / 3.0)
    assert abs(res.metrics["frequency"] - omega_old) / omega_old > 0.05


@pytest.mark.verification
def test_vibrating_bar_fine_grid_beats_default():
    fine = run_scene("vibrating_bar", "domain.cells=[104,4]").metrics["frequency_error"]
    default = run_scene("vibrating_bar").metrics["frequency_error"]
    assert_passes("vibrating_bar_h025", {"frequency_error": fine})
    assert np.log2(default / fine) > 1.5, (default, fine)  # second order in h


# the front against Martin and Moyce at the experiment's gate lag, one constant (observe.py's
# SurgeFront.GATE_LAG = 0.232, fitted once at h = a/32 and frozen): measured front_error 0.0338
# at a/16 and 0.0308 at a/32 with the tension cut-off (on by default; 0.0435 and
# 0.0216 without it); without the lag (front_error_raw) 0.157 and 0.180 (0.138 and 0.175)
def test_dam_break_front_against_martin_and_moyce():
    m = run_scene("dam_break").metrics
    assert_passes("dam_break", m)  # front_error, front_error_raw, pressure_scatter
    assert m["front_error"] < m["front_error_raw"]
    # a different lag is a different comparison: the error at the frozen one is what is tested
    other = run_scene("dam_break", "metrics.surge_front.gate_lag=0.0").metrics
    assert other["front_error"] == pytest.approx(m["front_error_raw"], rel=1e-12)


@pytest.mark.verification
def test_dam_break_finer_grid():
    m = run_scene("dam_break", "domain.cells=[128,80]").metrics
    assert_passes("dam_break_a32", m)

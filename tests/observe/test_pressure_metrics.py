"""The pressure metrics themselves: pressure_scatter and pressure_field_error read
0 for an exact field and the injected RMS for a noisy one. Synthetic particle fields on a
stand-in for the Simulation (no Taichi): these test the yardstick, not the engine."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sandbox.observe import Darcy, Filter, PressureScatter, block_scatter
from sandbox.scenario import ScenarioError, load_scenario


class FakeSim:
    """What the observers read from a Simulation: scenario, h, time, phase_names, particles."""

    def __init__(self, scn, data: dict[str, dict[str, np.ndarray]]):
        self.scenario = scn
        self.h = scn.domain.h
        self.time = 0.0
        self.phase_names = [ph.name for ph in scn.phases]
        self.data = data

    def particles(self, phase, include_inactive=False, fields=("x", "pressure")):
        d = self.data[phase]
        # what a test does not give: at rest (v), massless (mass and any other scalar)
        return {
            k: d[k] if k in d else np.zeros_like(d["x"]) if k == "v" else np.zeros(len(d["x"]))
            for k in fields
        }


def lattice(x0, y0, x1, y1, dp):
    xs = np.arange(x0 + 0.5 * dp, x1, dp)
    ys = np.arange(y0 + 0.5 * dp, y1, dp)
    return np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)


# ------------------------------------------------------------------------- pressure_scatter
def test_block_scatter_of_a_linear_field_a_noisy_one_and_a_checkerboard():
    h = 1.0 / 32
    x = lattice(0.0, 0.0, 1.0, 1.0, h / 2)
    p = 3.0 - 2.0 * x[:, 1] + 0.5 * x[:, 0]  # any linear field is no noise
    ss, dof = block_scatter(x, p, h)
    assert dof == len(x) - 3 * 16 * 16 and math.sqrt(ss / dof) < 1e-12
    noise = np.random.default_rng(1).normal(0.0, 0.01, len(x))
    ss, dof = block_scatter(x, p + noise, h)
    # measured 0.010013 (the sample's own RMS is 0.010029): 0.13% off, tolerance 0.25%
    assert math.sqrt(ss / dof) == pytest.approx(0.01, rel=0.0025)
    # a cell checkerboard (+-a, no plane takes it out) counts in full: a sqrt(16 / 13) with
    # 16 particles and 3 fitted values per block
    cb = np.where((np.floor(x[:, 0] / h) + np.floor(x[:, 1] / h)) % 2 == 0, 0.01, -0.01)
    ss, dof = block_scatter(x, p + cb, h)
    assert math.sqrt(ss / dof) == pytest.approx(0.01 * math.sqrt(16 / 13), rel=1e-9)


def _dam_break_sim(noise: float):
    scn = load_scenario("dam_break")
    rho, g, H = 1000.0, 9.81, 2.0
    x = lattice(0.0, 0.0, 1.0, 2.0, scn.domain.h / 2)
    p = rho * g * (H - x[:, 1]) + np.random.default_rng(2).normal(0.0, noise, len(x))
    return FakeSim(scn, {"water": {"x": x, "pressure": p}})


def test_pressure_scatter_reads_zero_for_hydrostatic_and_the_noise_over_rho_g_h():
    for noise, expect in ((0.0, 0.0), (0.05 * 1000 * 9.81 * 2.0, 0.05)):
        sim = _dam_break_sim(noise)
        ob = PressureScatter(sim, {"phase": "water", "window": [0.33, 0.6]})
        for t in (0.0, 0.2, 0.4, 0.5, 0.7):  # two outputs in the window
            sim.time = t
            ob.sample(sim, None)
        m = ob.finish(sim)
        assert m["pressure_scatter_samples"] == 2
        # noisy: measured 0.050071 (2048 particles, 128 blocks): 0.14% off, tolerance 0.3%
        assert m["pressure_scatter.water"] == pytest.approx(expect, rel=0.003, abs=1e-12)


def test_pressure_scatter_window_defaults_to_the_second_half_of_the_run():
    sim = _dam_break_sim(0.0)
    ob = PressureScatter(sim, {"phase": "water"})
    assert (ob.t0, ob.t1) == (0.3, 0.6)


@pytest.mark.parametrize(
    "window, expected",
    [
        (
            "[0.6,0.3]",
            "metrics.pressure_scatter.window=[0.6,0.3]: expected [t0, t1] with t0 < t1, "
            "found [0.6, 0.3]",
        ),
        ("[-1,0.3]", "metrics.pressure_scatter.window[0]: expected a number >= 0, found -1"),
        ("[0.3]", "expected [t0, t1], each a number >= 0, found [0.3] (a list of 1)"),
    ],
)
def test_a_bad_window_is_one_line(window, expected):
    with pytest.raises(ScenarioError) as info:
        load_scenario("dam_break", [f"metrics.pressure_scatter.window={window}"])
    lines = str(info.value).splitlines()
    assert len(lines) == 1 and expected in lines[0], lines


# ------------------------------------------------------------------------- pressure_field_error
RHO, G = 1.0, 1.0  # filter_stone and permeameter: water of density 1 under g = 1


def seepage_field(scn, surface: float, dp: float) -> tuple[np.ndarray, np.ndarray]:
    """Water filling the stone (0 to 0.25) and standing to `surface` above it, at rest in the
    pool, seeping through the stone below it: p = rho g h y / L in the stone (the pool's depth
    h = surface - 0.25, L = 0.25, drained at y = 0), hydrostatic above; written out here apart
    from the observer's own seepage_pressure."""
    W = scn.domain.size[0]
    x = lattice(0.0, 0.0, W, surface, dp)
    y = x[:, 1]
    h, L = surface - 0.25, 0.25
    p = np.where(y >= L, RHO * G * (surface - y), RHO * G * h * y / L)
    return x, p


@pytest.mark.parametrize("name, observer", [("filter_stone", Filter), ("permeameter", Darcy)])
def test_pressure_field_error_zero_for_seepage_and_the_noise_over_rho_g_h0(name, observer):
    scn = load_scenario(name)
    dp = scn.spacing("water")  # the water's own seeding (4 x 4)
    h0 = 0.75 - 0.25  # both scenes: water to 0.75
    x, p = seepage_field(scn, 0.75, dp)
    sim = FakeSim(scn, {"water": {"x": x, "pressure": p, "volume": np.full(len(x), dp * dp)}})
    ob = observer(sim, {"phase": "water", "stone": "stone"})
    rng = np.random.default_rng(3)
    after = ob.after
    diag = {"water": {"outflow_mass": 0.0}}
    # the start-up: a wrong field (hydrostatic from the initial top all through) before the
    # water first leaves; then a falling pool, exact, and with noise of RMS 0.02 rho g h0
    # from t1 on; the steady window starts `after` after the first outflow
    states = [(0.0, 0.75, "wrong", 0.0), (0.5, 0.75, "wrong", 0.0), (1.0, 0.7, "wrong", 1e-3)]
    t = 1.0 + after
    for k, surface in enumerate(np.linspace(0.7, 0.45, 6)):
        surface = dp * round(surface / dp)  # a whole number of particle rows
        states.append((t + 0.1 * k, float(surface), "exact" if k < 3 else "noisy", 0.01 * k))
    injected = []
    for t, surface, kind, out in states:
        xs, ps = seepage_field(scn, surface, dp)
        if kind == "wrong":
            ps = RHO * G * (surface - xs[:, 1])
        elif kind == "noisy":
            noise = rng.normal(0.0, 0.02 * RHO * G * h0, len(ps))
            injected.append(math.sqrt(np.mean(noise**2)) / (RHO * G * h0))
            ps = ps + noise
        sim.data["water"] = {"x": xs, "pressure": ps, "volume": np.full(len(xs), dp * dp)}
        sim.time = t
        diag = {"water": {"outflow_mass": out}}
        ob.sample(sim, diag)
    exact = ob.field.err[3:6]
    assert max(exact) < 1e-12, exact
    noisy = ob.field.err[6:]
    # each the injected noise's own RMS (0.0196 to 0.0208 of rho g h0 over these particles)
    assert noisy == pytest.approx(injected, rel=1e-9)
    assert ob.field.err[0] > 0.1  # the wrong field reads as wrong
    m = ob.finish(sim)
    # the window: the six after the start-up, exact and noisy (the wrong three left out)
    assert m["pressure_field_error"] == pytest.approx(sum(injected) / 6, rel=1e-9)
    # its parts: at every output the squares of the row means' part and of the within-row part
    # add up to the whole's, and the stone's share is part of it; the exact states have none
    for k in range(3, len(states)):
        rows, within = ob.field.parts["rows"][k], ob.field.parts["within"][k]
        assert rows**2 + within**2 == pytest.approx(ob.field.err[k] ** 2, rel=1e-9)
        assert ob.field.parts["stone"][k] <= ob.field.err[k] * (1 + 1e-12)
    assert max(ob.field.parts["rows"][3:6]) < 1e-12
    assert m["pressure_field_error_within"] == pytest.approx(
        np.mean(ob.field.parts["within"][3:]), rel=1e-9
    )
    # cell rows alternating by +-a about the seepage field: all of it in the rows' part
    xs, ps = seepage_field(scn, dp * round(0.7 / dp), dp)
    a = 0.05 * RHO * G * h0
    odd = np.floor(xs[:, 1] / scn.domain.h).astype(np.int64) % 2 == 1
    err, _ = ob.field.error(xs, ps + np.where(odd, -a, a))
    assert err == pytest.approx(0.05, rel=1e-9)
    assert ob.field._last["rows"] == pytest.approx(0.05, rel=1e-9)
    assert ob.field._last["within"] < 1e-12

"""Diagnostics and scene metrics, computed from a Simulation's fields.

The history row (one per output interval) holds, per phase, mass, momentum, mass-averaged
velocity and kinetic energy, plus what left through open sides. A scene's metrics are named
observers (`metrics:` in the scenario, model.METRIC_PARAMS): each samples the simulation at every
output and, at the end, reports its figures (model.METRIC_FIGURES) into summary.json.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from sandbox.model import Scenario

DATA = Path(__file__).resolve().parent / "data"
PHASE_COLUMNS = ("mass", "px", "py", "vx", "vy", "ke")
OUTFLOW_COLUMNS = ("outflow_mass", "outflow_px", "outflow_py")


def history_columns(scn: Scenario) -> list[str]:
    cols = ["step", "time", "dt"]
    for ph in scn.phases:
        cols += [f"{ph.name}.{c}" for c in PHASE_COLUMNS]
    for ph in scn.phases:
        cols += [f"{ph.name}.{c}" for c in OUTFLOW_COLUMNS]
    return cols


def history_row(sim, diag: dict | None = None) -> dict[str, float]:
    diag = diag if diag is not None else sim.diagnostics()
    row = {"step": sim.steps, "time": sim.time, "dt": sim.last_dt.dt}
    for name, d in diag.items():
        for c in PHASE_COLUMNS + OUTFLOW_COLUMNS:
            row[f"{name}.{c}"] = d[c]
    return row


def read_csv_table(path: Path) -> dict[str, np.ndarray]:
    """A numeric CSV with '#' comment lines, as columns."""
    with open(path, newline="") as fh:
        rows = [r for r in csv.reader(line for line in fh if not line.startswith("#"))]
    head, body = rows[0], np.array(rows[1:], dtype=float)
    return {k: body[:, i] for i, k in enumerate(head)}


# ------------------------------------------------------------------------------ observers
class Observer:
    def __init__(self, sim, params: dict):
        self.params = params
        self.phase = params.get("phase")

    def sample(self, sim, diag: dict) -> None:
        pass

    def finish(self, sim) -> dict[str, float]:
        return {}


class FreeFall(Observer):
    """velocity_error: largest relative deviation of the mean velocity from v0 + g t while the
    phase is at least two cells from every side (before it touches anything)."""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        d = sim.initial[self.phase]
        self.v0 = np.array([d["vx"], d["vy"]])
        self.g = np.array(sim.scenario.gravity, dtype=float)
        self.worst = 0.0
        self.samples = 0

    def sample(self, sim, diag):
        x = sim.particles(self.phase)["x"]
        margin = 2.0 * sim.h
        if len(x) == 0 or x[:, 0].min() < margin or x[:, 1].min() < margin or \
                x[:, 0].max() > sim.size[0] - margin or x[:, 1].max() > sim.size[1] - margin:
            return
        d = diag[self.phase]
        ref = self.v0 + self.g * sim.time
        scale = max(np.linalg.norm(ref), np.linalg.norm(self.g) * sim.time, 1e-300)
        err = np.linalg.norm(np.array([d["vx"], d["vy"]]) - ref) / scale
        self.worst = max(self.worst, float(err))
        self.samples += 1

    def finish(self, sim):
        return {"velocity_error": self.worst if self.samples else math.nan}


class Momentum(Observer):
    """momentum_drift: largest change of the total momentum (inside plus outflow) over the run,
    relative to the sum of |m v| at the start."""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        self.p0 = self._total(sim.initial)
        self.scale = max(sum(math.hypot(d["px"], d["py"]) for d in sim.initial.values()), 1e-300)
        self.worst = 0.0

    @staticmethod
    def _total(diag):
        return np.array([sum(d["px"] + d["outflow_px"] for d in diag.values()),
                         sum(d["py"] + d["outflow_py"] for d in diag.values())])

    def sample(self, sim, diag):
        self.worst = max(self.worst, float(np.linalg.norm(self._total(diag) - self.p0) / self.scale))

    def finish(self, sim):
        return {"momentum_drift": self.worst}


class Hydrostatic(Observer):
    """pressure_error: RMS over cell rows of the row-averaged pressure error over rho g H.

    Reference (physics.md section 8): p = rho |g| (H - z) in the reference configuration, that
    is the weight of the column above each particle: rho |g| (H - z0_p), H the body's top and
    z0_p the particle's initial height. Mass is conserved and particles keep their order, so this
    is the exact static pressure also once the column has compressed under its weight."""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        ph = sim.scenario.phase(self.phase)
        self.rho = ph.material.density
        self.g = float(np.linalg.norm(sim.scenario.gravity))
        self.H = max(b.bbox()[3] for b in ph.bodies)
        self.p_ref = self.rho * self.g * (self.H - sim.particles(self.phase)["x"][:, 1])

    def finish(self, sim):
        parts = sim.particles(self.phase, include_inactive=True)
        act = parts["active"]
        y, p, ref = parts["x"][act, 1], parts["pressure"][act], self.p_ref[act]
        rows = np.floor(y / sim.h).astype(int)
        errs = [p[rows == r].mean() - ref[rows == r].mean() for r in np.unique(rows)]
        scale = self.rho * self.g * self.H
        return {"pressure_error": float(np.sqrt(np.mean(np.square(errs))) / scale)}


class VibratingBar(Observer):
    """frequency_error: |omega - omega_exact| / omega_exact of the bar's first mode, omega from the
    zero crossings of the mass-averaged velocity; omega_exact = pi / (2 L) sqrt(E / rho), E the
    constrained (1-D strain) modulus K + 4G/3 and L the body's length along x (section 8)."""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        ph = sim.scenario.phase(self.phase)
        mat = ph.material
        x0, _, x1, _ = ph.bodies[0].bbox()
        modulus = mat.bulk_modulus + 4.0 * mat.shear_modulus / 3.0
        self.omega = math.pi / (2.0 * (x1 - x0)) * math.sqrt(modulus / mat.density)
        self.t, self.v = [], []

    def sample(self, sim, diag):
        self.t.append(sim.time)
        self.v.append(diag[self.phase]["vx"])

    def finish(self, sim):
        t, v = np.array(self.t), np.array(self.v)
        idx = np.nonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)[0]
        if len(idx) < 2:
            return {"frequency_error": math.nan, "frequency": math.nan}
        tz = t[idx] - v[idx] * (t[idx + 1] - t[idx]) / (v[idx + 1] - v[idx])
        guess = math.pi * (len(tz) - 1) / (tz[-1] - tz[0])
        omega = fit_frequency(t, v, guess)
        return {"frequency_error": float(abs(omega - self.omega) / self.omega),
                "frequency": float(omega)}


def fit_frequency(t: np.ndarray, v: np.ndarray, guess: float) -> float:
    """The omega of the least-squares fit v ~ a cos(omega t) + b sin(omega t) + c, searched near
    `guess` (zero crossings alone pick up the cell-crossing noise of single samples)."""
    def residual(w):
        A = np.stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)], axis=1)
        coef = np.linalg.lstsq(A, v, rcond=None)[0]
        return float(np.sum((A @ coef - v) ** 2))

    grid = np.linspace(0.8 * guess, 1.2 * guess, 801)
    res = np.array([residual(w) for w in grid])
    k = int(np.clip(np.argmin(res), 1, len(grid) - 2))
    lo, hi = grid[k - 1], grid[k + 1]
    for _ in range(60):   # golden-section refinement inside the bracket
        a = hi - 0.618034 * (hi - lo)
        b = lo + 0.618034 * (hi - lo)
        if residual(a) < residual(b):
            hi = b
        else:
            lo = a
    return 0.5 * (lo + hi)


class SurgeFront(Observer):
    """Dam break against Martin and Moyce (1952): the front is the largest x reached by the phase
    (particle centre plus half a particle spacing); T = t sqrt(2 g / a), Z = x / a.

    front_shift: the constant delay s (0 <= s <= 1) that minimises the largest relative error
    |Z(T - s) - Z_data(T)| / Z_data(T) over the data with T in [0.5, 2.5] (the experiment's gate
    lags an instantaneous release); front_error: that error; front_error_raw: with s = 0."""

    T_RANGE = (0.5, 2.5)

    def __init__(self, sim, params):
        super().__init__(sim, params)
        ph = sim.scenario.phase(self.phase)
        x0, _, x1, _ = ph.bodies[0].bbox()
        self.a = float(params.get("width") or (x1 - x0))
        self.g = float(np.linalg.norm(sim.scenario.gravity))
        self.half = 0.5 * sim.h / sim.scenario.numerics.particles_per_cell
        self.T, self.Z = [], []
        self.sample(sim, None)

    def sample(self, sim, diag):
        x = sim.particles(self.phase)["x"]
        if len(x):
            self.T.append(sim.time * math.sqrt(2.0 * self.g / self.a))
            self.Z.append((x[:, 0].max() + self.half) / self.a)

    def errors(self, shift: float, Td, Zd) -> float:
        T, Z = np.array(self.T), np.array(self.Z)
        if T[-1] < Td.max() - shift:
            return math.inf
        return float(np.max(np.abs(np.interp(Td - shift, T, Z) - Zd) / Zd))

    def finish(self, sim):
        data = read_csv_table(DATA / "martin_moyce_1952.csv")
        keep = (data["T"] >= self.T_RANGE[0]) & (data["T"] <= self.T_RANGE[1])
        Td, Zd = data["T"][keep], data["Z"][keep]
        shifts = np.linspace(0.0, 1.0, 1001)
        errs = np.array([self.errors(s, Td, Zd) for s in shifts])
        best = int(np.argmin(errs))
        return {"front_shift": float(shifts[best]), "front_error": float(errs[best]),
                "front_error_raw": float(errs[0])}


OBSERVERS = {
    "free_fall": FreeFall,
    "momentum": Momentum,
    "hydrostatic": Hydrostatic,
    "vibrating_bar": VibratingBar,
    "surge_front": SurgeFront,
}


def make_observers(sim) -> list[Observer]:
    return [OBSERVERS[name](sim, dict(params or {}))
            for name, params in sim.scenario.metrics.items()]

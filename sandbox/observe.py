"""Diagnostics and scene metrics, computed from a Simulation's fields.

The history row (one per output interval) holds, per phase, mass, momentum, mass-averaged
velocity and kinetic energy, plus what left through open sides. A scene's metrics are named
observers (`metrics:` in the scenario; their registry, sandbox/methods/observers.py, declares each
one's parameters and figures and names its class here): each samples the simulation at every
output and, at the end, reports its figures into summary.json.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from sandbox.methods import observers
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

    def live(self) -> tuple[str, float] | None:
        """What `sandbox play` shows beside the headline figure while that waits for the end of
        the run: (label, the quantity it follows as it stands), or None."""
        return None

    def _loaded_soil(self, scn, params, metric: str):
        """The observer's porous phase (params soil, kept as self.soil) and its pore fluid (the
        observer's phase); the soil must carry a surcharge."""
        self.soil = params["soil"]
        soil, fluid = scn.phase(self.soil), scn.phase(self.phase)
        if soil.surcharge is None:
            raise ValueError(
                f"metrics.{metric}: expected a surcharge on phase '{self.soil}', found none"
            )
        return soil, fluid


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
        x = sim.particles(self.phase, fields=("x",))["x"]
        margin = 2.0 * sim.h
        if (
            len(x) == 0
            or x[:, 0].min() < margin
            or x[:, 1].min() < margin
            or x[:, 0].max() > sim.size[0] - margin
            or x[:, 1].max() > sim.size[1] - margin
        ):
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
        return np.array(
            [
                sum(d["px"] + d["outflow_px"] for d in diag.values()),
                sum(d["py"] + d["outflow_py"] for d in diag.values()),
            ]
        )

    def sample(self, sim, diag):
        self.worst = max(
            self.worst, float(np.linalg.norm(self._total(diag) - self.p0) / self.scale)
        )

    def finish(self, sim):
        return {"momentum_drift": self.worst}


class Hydrostatic(Observer):
    """pressure_error: RMS over cell rows of the row-averaged pressure error over rho g H;
    pressure_noise: the same RMS particle by particle; residual_speed: the largest particle
    speed at the end.

    Reference (docs/theory/references.md#the-hydrostatic-column): p = rho |g| (H - z) in the
    reference configuration, that is the weight of the column above each particle: rho |g| (H -
    z0_p), H the body's top and z0_p the particle's initial height. Mass is conserved and particles
    keep their order, so this is the exact static pressure also once the column has compressed under
    its weight."""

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
        return {
            "pressure_error": float(np.sqrt(np.mean(np.square(errs))) / scale),
            # particle by particle, not row-averaged: the noise anti-locking acts on
            "pressure_noise": float(np.sqrt(np.mean(np.square(p - ref))) / scale),
            "residual_speed": float(np.linalg.norm(parts["v"][act], axis=1).max()),
        }


class VibratingBar(Observer):
    """frequency_error: |omega - omega_exact| / omega_exact of the bar's first mode, omega from the
    zero crossings of the mass-averaged velocity; omega_exact = pi / (2 L) sqrt(E' / rho), L the
    body's length along x (docs/theory/references.md#the-vibrating-bar) and E' the bar's axial
    modulus: in plane strain with a free top (lateral stress 0, out-of-plane strain 0) that is E /
    (1 - nu^2), E and nu from K and G. (K + 4G/3, the 1-D strain modulus, is right only for a bar
    held laterally too; at nu = 0.3 it is 10.7% above E / (1 - nu^2) in omega, at nu = 0 they
    agree.)"""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        ph = sim.scenario.phase(self.phase)
        mat = ph.material
        x0, _, x1, _ = ph.bodies[0].bbox()
        E, nu = elastic_constants(mat)
        modulus = E / (1.0 - nu * nu)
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
        return {
            "frequency_error": float(abs(omega - self.omega) / self.omega),
            "frequency": float(omega),
        }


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
    for _ in range(60):  # golden-section refinement inside the bracket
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

    The experiment's gate lags an instantaneous release: the simulated front at T - s is
    compared with the data at T. front_error: the largest relative error
    |Z(T - s) - Z_data(T)| / Z_data(T) over the data with T in [0.5, 2.5], at the experiment's
    gate lag s = GATE_LAG (one constant for every run and grid; `gate_lag` overrides it);
    front_error_raw: with s = 0; front_shift: the delay in [0, 1] this run alone would fit (a
    diagnostic: a grid-dependent fit is not the experiment's lag)."""

    T_RANGE = (0.5, 2.5)
    # fitted once, at the finest grid run here (h = a/32: `sandbox run dam_break --set
    # domain.cells=[128,80]`, 2026-12-18), and frozen: the front_shift that run fits
    GATE_LAG = 0.232

    def __init__(self, sim, params):
        super().__init__(sim, params)
        ph = sim.scenario.phase(self.phase)
        x0, _, x1, _ = ph.bodies[0].bbox()
        self.a = float(params.get("width") or (x1 - x0))
        self.g = float(np.linalg.norm(sim.scenario.gravity))
        self.half = 0.5 * sim.scenario.spacing(self.phase)
        lag = params.get("gate_lag")
        self.lag = float(self.GATE_LAG if lag is None else lag)
        self.T, self.Z = [], []
        self.sample(sim, None)

    def live(self):
        return ("front Z", self.Z[-1] if self.Z else math.nan)  # the error needs T up to 2.5

    def sample(self, sim, diag):
        x = sim.particles(self.phase, fields=("x",))["x"]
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
        return {
            "front_shift": float(shifts[best]),
            "front_error": self.errors(self.lag, Td, Zd),
            "front_error_raw": float(errs[0]),
        }


class DragRelaxation(Observer):
    """E2.<phase> (docs/theory/references.md#the-error-measure): (1/t_f) integral of |v_bar -
    v_RB|^2 dt of each phase's mass-averaged velocity against the rigid-body solution of two bodies
    coupled by drag, and E2_rel.<phase> = E2 / |w0|^2. The shared volume V is that of the
    particle-discretised bodies: the volume of alpha's particles whose lattice sites lie inside
    beta's bodies. With beta fixed: v_a = v_inf + (v_a0 - v_inf) exp(-t / tau), tau = m_a / (mu V),
    v_inf = m_a g / (mu V), and |w0| = |v_a0 - v_inf|; terminal_velocity_error is
    |v_bar_a(t_end) - v_inf| / |v_inf| (reported when t_end >= 5 tau)."""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        from sandbox.engine.seeding import inside, seed_phase

        scn = sim.scenario
        self.a, self.b = params["alpha"], params["beta"]
        ia_, ib = sim.phase_names.index(self.a), sim.phase_names.index(self.b)
        lattice = seed_phase(scn, ia_).lattice
        vol = sim.particles(self.a, include_inactive=True)["volume"]
        within = np.zeros(len(lattice), dtype=bool)
        for body in scn.phases[ib].bodies:
            within |= inside(body, lattice[:, 0], lattice[:, 1])
        self.V = float(vol[within].sum())
        k = [pair for pair in sim.pairs].index(tuple(sorted((ia_, ib))))
        self.mu = float(sim.mu_values[k])
        d = sim.initial
        self.ma, self.mb = d[self.a]["mass"], d[self.b]["mass"]
        self.va0 = np.array([d[self.a]["vx"], d[self.a]["vy"]])
        self.vb0 = np.array([d[self.b]["vx"], d[self.b]["vy"]])
        self.g = np.array(scn.gravity, dtype=float)
        self.fixed = scn.phases[ib].fixed
        muV = self.mu * self.V
        if self.fixed:
            self.tau = self.ma / muV if muV > 0 else math.inf
            self.v_inf = self.ma * self.g / muV if muV > 0 else np.full(2, math.nan)
            self.w0 = float(np.linalg.norm(self.va0 - self.v_inf))
        else:
            M = self.ma + self.mb
            self.tau = self.ma * self.mb / (muV * M) if muV > 0 else math.inf
            self.w0 = float(np.linalg.norm(self.va0 - self.vb0))
        self.t, self.ea, self.eb, self.last_va = [], [], [], self.va0

    def reference(self, t):
        decay = math.exp(-t / self.tau) if math.isfinite(self.tau) else 1.0
        if self.fixed:
            return self.v_inf + (self.va0 - self.v_inf) * decay, np.zeros(2)
        M = self.ma + self.mb
        vc = (self.ma * self.va0 + self.mb * self.vb0) / M + self.g * t
        w = (self.va0 - self.vb0) * decay
        return vc + self.mb / M * w, vc - self.ma / M * w

    def sample(self, sim, diag):
        va_ref, vb_ref = self.reference(sim.time)
        va = np.array([diag[self.a]["vx"], diag[self.a]["vy"]])
        vb = np.array([diag[self.b]["vx"], diag[self.b]["vy"]])
        self.t.append(sim.time)
        self.ea.append(float(np.sum((va - va_ref) ** 2)))
        self.eb.append(float(np.sum((vb - vb_ref) ** 2)))
        self.last_va = va

    def finish(self, sim):
        t = np.array(self.t)
        tf = t[-1] - t[0]
        out = {"shared_volume": self.V, "tau": self.tau}
        for name, err in ((self.a, self.ea), (self.b, self.eb)):
            err = np.array(err)
            e2 = float(np.sum(0.5 * (err[1:] + err[:-1]) * np.diff(t)) / tf) if tf > 0 else math.nan
            out[f"E2.{name}"] = e2
            out[f"E2_rel.{name}"] = e2 / self.w0**2 if self.w0 > 0 else math.nan
        if self.fixed and t[-1] >= 5 * self.tau and np.linalg.norm(self.v_inf) > 0:
            out["terminal_velocity_error"] = float(
                np.linalg.norm(self.last_va - self.v_inf) / np.linalg.norm(self.v_inf)
            )
        return out


def block_scatter(x: np.ndarray, p: np.ndarray, h: float) -> tuple[float, int]:
    """The particle pressures' scatter within blocks of 2 x 2 cells (block b holds the particles
    with floor(x / 2h) = b): per block, the residual of p after its own least-squares plane
    a + b (x - x_b) + c (y - y_b), that is its mean and its linear trend (a hydrostatic or
    seepage gradient is not noise). Returns the sum of the squared residuals and their degrees
    of freedom, sum over the blocks of (n_b - 3); blocks of fewer than 4 particles (a plane
    leaves them no residual) count for nothing. sqrt(sum / dof) is the unbiased RMS: an exact
    linear field gives 0 and independent noise of RMS s on top of it gives s."""
    x = np.asarray(x, dtype=np.float64)
    p = np.asarray(p, dtype=np.float64)
    if len(p) == 0:
        return 0.0, 0
    ij = np.floor(x / (2.0 * h)).astype(np.int64)
    _, blk, cnt = np.unique(ij, axis=0, return_inverse=True, return_counts=True)
    blk = blk.ravel()
    nb = len(cnt)

    def bsum(v):
        return np.bincount(blk, weights=v, minlength=nb)

    xm = np.stack([bsum(x[:, 0]), bsum(x[:, 1])], axis=1) / cnt[:, None]
    pm = bsum(p) / cnt
    dx, dp_ = x - xm[blk], p - pm[blk]
    M = np.empty((nb, 2, 2))
    M[:, 0, 0], M[:, 1, 1] = bsum(dx[:, 0] ** 2), bsum(dx[:, 1] ** 2)
    M[:, 0, 1] = M[:, 1, 0] = bsum(dx[:, 0] * dx[:, 1])
    rhs = np.stack([bsum(dx[:, 0] * dp_), bsum(dx[:, 1] * dp_)], axis=1)
    grad = np.einsum("bij,bj->bi", np.linalg.pinv(M), rhs)  # pinv: a block in one line
    r = dp_ - np.einsum("pi,pi->p", dx, grad[blk])
    use = cnt[blk] >= 4
    return float(np.sum(r[use] ** 2)), int(np.sum(cnt[cnt >= 4] - 3))


class PressureScatter(Observer):
    """pressure_scatter.<phase>: the noise in a phase's particle pressures, the salt and pepper
    a learner sees colouring by pressure. At each output in the window [t0, t1]
    (parameter `window`; by default the second half of the run) the unbiased RMS residual of
    the active particles' pressures about the plane fitted to their 2 x 2-cell block
    (block_scatter: the block's mean and linear trend taken out, so an exact hydrostatic field
    reads 0), over rho g H: rho the phase's density, H its initial height span (the union of its
    bodies, top minus bottom). The figure is the mean over the window's outputs (NaN if none, or
    without gravity); pressure_scatter_samples is their number."""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        scn = sim.scenario
        ph = scn.phase(self.phase)
        _, y0, _, y1 = _bbox(ph)
        self.scale = ph.material.density * float(np.linalg.norm(scn.gravity)) * (y1 - y0)
        w = params.get("window")
        self.t0, self.t1 = (float(w[0]), float(w[1])) if w else (0.5 * scn.time.end, scn.time.end)
        self.values = []

    def sample(self, sim, diag):
        eps = 1e-9 * max(abs(self.t1), 1.0)
        if not (self.t0 - eps <= sim.time <= self.t1 + eps) or self.scale <= 0:
            return
        d = sim.particles(self.phase, fields=("x", "pressure"))
        ss, dof = block_scatter(d["x"], d["pressure"], sim.h)
        if dof > 0:
            self.values.append(math.sqrt(ss / dof) / self.scale)

    def finish(self, sim):
        return {
            f"pressure_scatter.{self.phase}": float(np.mean(self.values))
            if self.values
            else math.nan,
            "pressure_scatter_samples": len(self.values),
        }


class Saturation(Observer):
    """max_saturation: the largest nodal saturation sum(phi) at the end of the run
    (docs/theory/seepage.md#the-volume-constraint)."""

    def finish(self, sim):
        return {"max_saturation": float(sim.saturation().max())}


def _bbox(phase) -> tuple[float, float, float, float]:
    """x0, y0, x1, y1 of the union of a phase's bodies."""
    boxes = np.array([b.bbox() for b in phase.bodies])
    return boxes[:, 0].min(), boxes[:, 1].min(), boxes[:, 2].max(), boxes[:, 3].max()


def _top(phase) -> float:
    return _bbox(phase)[3]


def _bottom(phase) -> float:
    return _bbox(phase)[1]


class PorePressure(Observer):
    """pore_pressure_error: RMS over the fluid's particles inside the stone of the deviation of
    the pore pressure from the hydrostatic rho_w g (h0 + L - z), over rho_w g (h0 + L); h0 + L is
    the fluid's initial top, measured from the stone's bottom
    (docs/theory/seepage.md#the-pore-pressure)."""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        scn = sim.scenario
        fluid, stone = scn.phase(self.phase), scn.phase(params["stone"])
        self.rho = fluid.material.density
        self.g = float(np.linalg.norm(scn.gravity))
        self.z0, self.z1 = _bottom(stone), _top(stone)
        self.H = _top(fluid)

    def finish(self, sim):
        d = sim.particles(self.phase, fields=("x", "pressure"))
        z = d["x"][:, 1]
        inside = (z >= self.z0) & (z < self.z1)
        scale = self.rho * self.g * (self.H - self.z0)
        if not inside.any() or scale <= 0:
            return {"pore_pressure_error": math.nan}
        dev = d["pressure"][inside] - self.rho * self.g * (self.H - z[inside])
        return {"pore_pressure_error": float(np.sqrt(np.mean(dev**2)) / scale)}


def darcy_coefficient(sim, fluid: str, stone: str) -> float:
    """k / gamma_w of a fluid-stone pair (the flux per unit pressure gradient): from the given
    hydraulic conductivity, or from the drag coefficient the run uses
    (docs/theory/fractions-and-drag.md#the-drag-law: mu = n^2 gamma_w / k for bang-bang, n gamma_w /
    ((1 - n) k) for SVF), so it needs no gravity."""
    from sandbox.engine import interaction as ia
    from sandbox.methods import drag

    scn = sim.scenario
    a, b = sorted((sim.phase_names.index(fluid), sim.phase_names.index(stone)))
    entry = {frozenset(p.phases): p for p in scn.interaction.pairs}.get(frozenset((fluid, stone)))
    k = (
        entry.hydraulic_conductivity
        if entry is not None
        else scn.interaction.hydraulic_conductivity
    )
    if k is not None and (entry is None or entry.drag is None):
        return float(k) / (scn.phase(fluid).material.density * float(np.linalg.norm(scn.gravity)))
    n = scn.phase(stone).porosity
    mu = float(sim.mu_values[ia.pairs_of(len(scn.phases)).index((a, b))])
    if mu <= 0:
        return math.inf
    return n / ((1 - n) * mu) if drag.get(sim.scheme).svf else n * n / mu


def seepage_pressure(
    y: np.ndarray, surface: float, z0: float, z1: float, rho: float, g: float
) -> np.ndarray:
    """The 1-D seepage solution's pressure (compression positive, as the engine's `pressure`)
    for water standing to `surface` over a stone from z0 (its outlet, drained to p = 0) to z1:
    hydrostatic rho g (surface - y) in the pool (0 above the mean surface, where a wavy
    surface's crests stand), rho g h (y - z0) / L in the stone (the total head falls linearly
    from h + L to 0 across it), h = surface - z1 the pool's depth."""
    y = np.asarray(y, dtype=np.float64)
    h, L = max(surface - z1, 0.0), z1 - z0
    return np.where(y >= z1, rho * g * np.maximum(surface - y, 0.0), rho * g * h * (y - z0) / L)


def steady_start(t, outflow, base: float, given: bool) -> float:
    """When a seepage scene's start-up is over: `base` (a given transient, or the default of
    Darcy's observer), counted from the first outflow when it is the default."""
    if given:
        return base
    out_t = np.asarray(t)[np.asarray(outflow) > 0]
    return max(base, float(out_t[0]) + base) if len(out_t) else base


def default_transient(sim, fluid: str, stone: str) -> float:
    """The start-up of a seepage scene (Darcy's observer's default): the time the pore flow
    takes to reach its terminal velocity, 5 k / (n g), plus two acoustic passes of the column,
    4 H / c (H the fluid's initial top above the stone's bottom)."""
    scn = sim.scenario
    f, s = scn.phase(fluid), scn.phase(stone)
    g = float(np.linalg.norm(scn.gravity))
    k0 = darcy_coefficient(sim, fluid, stone) * f.material.density * g
    c = math.sqrt(f.material.bulk_modulus / f.material.density)
    return 5.0 * k0 / (max(s.porosity, 1e-12) * g) + 4.0 * (_top(f) - _bottom(s)) / c


class SeepageField:
    """pressure_field_error (observers darcy and filter): at each output, the RMS over
    the fluid's active particles at or above the stone's bottom (the outlet: both scenes drain
    through the open bottom of the box, where the stone sits) of the pressure's deviation from
    seepage_pressure of the current state, over rho_w g h0. The surface is the mean over cell
    columns of the top particle above the stone, plus half a particle spacing (a particle stands
    for its lattice square; the hydrostatic observer's reference is the same); h0 the initial
    pool depth (the fluid's initial top minus the stone's). The figure is the mean over the
    outputs of the steady window: after the start-up (`darcy_after`) and while more than one
    cell of water stands above the stone.
    Its parts (`parts`), each over the same particles and scale and the same mean over the
    window's outputs of its own RMS: `_rows`, the deviation's mean per cell row (from the
    stone's bottom, the cell's height): the field's own error; `_within`, the deviation about
    its row's mean: particle noise; at each output their squares add up to the whole's.
    `_stone`, the share of the particles in the stone (its square and the pool's add up)."""

    PARTS = ("rows", "within", "stone")

    def __init__(self, sim, fluid: str, stone: str):
        scn = sim.scenario
        self.phase = fluid
        f, s = scn.phase(fluid), scn.phase(stone)
        self.rho = f.material.density
        self.g = float(np.linalg.norm(scn.gravity))
        self.z0, self.z1 = _bottom(s), _top(s)
        self.scale = self.rho * self.g * (_top(f) - self.z1)
        self.half = 0.5 * scn.spacing(fluid)
        self.W, self.cols = scn.domain.size[0], scn.domain.cells[0]
        self.cell = sim.h
        self.t, self.out, self.depth, self.err = [], [], [], []
        self.parts = {k: [] for k in self.PARTS}
        self._last = {k: math.nan for k in self.PARTS}

    def error(self, x: np.ndarray, p: np.ndarray) -> tuple[float, float]:
        """The pressure field error of one state, and the pool depth it assumed (its parts
        are left in self._last)."""
        above = x[:, 1] >= self.z1
        surface = self.z1
        if above.any():
            _, top = surface_profile(x[above, 0], x[above, 1], self.W, self.cols)
            surface = float(np.mean(top)) + self.half
        keep = x[:, 1] >= self.z0
        self._last = {k: math.nan for k in self.PARTS}
        if not keep.any() or self.scale <= 0:
            return math.nan, surface - self.z1
        y = x[keep, 1]
        dev = p[keep] - seepage_pressure(y, surface, self.z0, self.z1, self.rho, self.g)
        row = np.floor((y - self.z0) / self.cell).astype(np.int64)
        _, inv, count = np.unique(row, return_inverse=True, return_counts=True)
        row_mean = np.bincount(inv, weights=dev) / count
        n = len(dev)
        self._last = {
            "rows": float(np.sqrt(np.sum(row_mean[inv] ** 2) / n)) / self.scale,
            "within": float(np.sqrt(np.sum((dev - row_mean[inv]) ** 2) / n)) / self.scale,
            "stone": float(np.sqrt(np.sum(dev[y < self.z1] ** 2) / n)) / self.scale,
        }
        return float(np.sqrt(np.mean(dev**2)) / self.scale), surface - self.z1

    def sample(self, sim, diag) -> None:
        d = sim.particles(self.phase, fields=("x", "pressure"))
        diag = diag if diag is not None else sim.diagnostics()
        err, depth = self.error(d["x"], d["pressure"])
        self.t.append(sim.time)
        self.out.append(diag[self.phase]["outflow_mass"])
        self.err.append(err)
        self.depth.append(depth)
        for k in self.PARTS:
            self.parts[k].append(self._last[k])

    def _window(self, after: float, h: float) -> np.ndarray:
        t, e, d = np.array(self.t), np.array(self.err), np.array(self.depth)
        return (t >= after) & (d > h) & np.isfinite(e) if len(t) else np.array([], bool)

    def mean(self, after: float, h: float) -> float:
        use = self._window(after, h)
        return float(np.array(self.err)[use].mean()) if use.any() else math.nan

    def mean_parts(self, after: float, h: float) -> dict[str, float]:
        """pressure_field_error_rows, _within and _stone over the same window."""
        use = self._window(after, h)
        return {
            f"pressure_field_error_{k}": float(np.array(v)[use].mean()) if use.any() else math.nan
            for k, v in self.parts.items()
        }


class Darcy(Observer):
    """A falling-head permeameter: the fluid above a stone of thickness L drains through
    it and out of the open bottom. Per output: the outflow rate q (volume per unit width and time,
    a central difference of the outflow mass) and Darcy's k (h + L) / L, h the fluid depth above
    the stone (its volume there over the width). darcy_ratio: the mean of their ratio once the
    start-up transient is over (after `darcy_after`, by default the time the pore flow takes to
    reach its terminal velocity, 5 k / (n g), plus two acoustic passes of the column, 4 H / c,
    counted from the first outflow when the stone starts dry) and while some fluid stands above
    the stone (h > one cell); pressure_field_error (SeepageField) over the same start-up.
    darcy_flux_ratio: the same for the flux through the stone itself, q_s = sum m_p v_p /
    (rho L W) over the fluid's particles in it (the superficial velocity), which needs no
    outflow: where the conductivity is low (the stiff-drag regime) the outflow in a run's time
    is a few particles, but the flux is a steady field at once.
    stone_fill and stone_expansion, over the same window, are about the fluid in the stone's
    interior (its particles at least a cell from the stone's top and from the outlet):
    stone_fill its mass over that of full pores, rho n V; stone_expansion the mean of its
    particles' elastic volumetric strain (expansion positive, p = -K e). In full pores the latter
    is the water's elastic strain, at most rho g (h0 + L) / K in size; with `tension_cutoff` it
    is also the pore space the water's measure holds unfilled (docs/seepage.md, "Partly filled
    pores")."""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        scn = sim.scenario
        fluid, stone = scn.phase(self.phase), scn.phase(params["stone"])
        self.stone_name = params["stone"]
        self.rho = fluid.material.density
        self.g = float(np.linalg.norm(scn.gravity))
        self.z0, self.z1 = _bottom(stone), _top(stone)
        self.L = self.z1 - self.z0
        self.W = scn.domain.size[0]
        self.n = stone.porosity
        self.gw = self.rho * self.g
        self.k0 = darcy_coefficient(sim, self.phase, self.stone_name) * self.gw
        self.after = self.given_after = params.get("transient")
        if self.after is None:
            self.after = default_transient(sim, self.phase, self.stone_name)
        self.t, self.out, self.depth, self.k, self.flux = [], [], [], [], []
        self.fill, self.expansion = [], []
        self.cell = sim.h
        self.field = SeepageField(sim, self.phase, self.stone_name)

    def sample(self, sim, diag):
        self.field.sample(sim, diag)
        d = sim.particles(self.phase, fields=("x", "volume", "v", "mass", "volumetric_strain"))
        y = d["x"][:, 1]
        above = y >= self.z1
        inside = (y >= self.z0) & (y < self.z1)
        core = (y >= self.z0 + self.cell) & (y < self.z1 - self.cell)
        core_volume = self.n * max(self.L - 2.0 * self.cell, 0.0) * self.W
        self.fill.append(
            float(d["mass"][core].sum()) / (self.rho * core_volume) if core_volume > 0 else math.nan
        )
        self.expansion.append(
            float(d["volumetric_strain"][core].mean()) if core.any() else math.nan
        )
        self.t.append(sim.time)
        self.out.append(diag[self.phase]["outflow_mass"])
        self.depth.append(float(d["volume"][above].sum()) / self.W)
        self.k.append(darcy_coefficient(sim, self.phase, self.stone_name) * self.gw)
        self.flux.append(
            -float((d["mass"][inside] * d["v"][inside, 1]).sum()) / (self.rho * self.L * self.W)
        )

    def series(self):
        """time, outflow rate q and Darcy's rate, at the interior samples."""
        t, m = np.array(self.t), np.array(self.out)
        if len(t) < 3:
            return np.array([]), np.array([]), np.array([])
        q = (m[2:] - m[:-2]) / (t[2:] - t[:-2]) / (self.rho * self.W)
        h, k = np.array(self.depth)[1:-1], np.array(self.k)[1:-1]
        return t[1:-1], q, k * (h + self.L) / self.L

    def finish(self, sim):
        t, q, qd = self.series()
        h = np.array(self.depth)[1:-1] if len(t) else np.array([])
        # a stone that starts dry: the start-up counts from the first outflow
        after = steady_start(self.t, self.out, self.after, self.given_after is not None)
        use = (t >= after) & (h > sim.h) & (qd > 0) if len(t) else np.array([], bool)
        out = {
            "darcy_after": float(after),
            "pressure_field_error": self.field.mean(after, sim.h),
            **self.field.mean_parts(after, sim.h),
        }
        if not use.any():
            return {
                **out,
                "darcy_ratio": math.nan,
                "drainage_rate": math.nan,
                "darcy_rate": math.nan,
                "darcy_ratio_spread": math.nan,
                "darcy_flux_ratio": math.nan,
                "stone_fill": math.nan,
                "stone_expansion": math.nan,
            }
        ratio = q[use] / qd[use]
        flux = np.array(self.flux)[1:-1][use]
        return {
            **out,
            "darcy_ratio": float(ratio.mean()),
            "drainage_rate": float(q[use].mean()),
            "darcy_rate": float(qd[use].mean()),
            "darcy_ratio_spread": float(ratio.std()),
            "darcy_flux_ratio": float(np.mean(flux / qd[use])),
            "stone_fill": _finite_mean(np.array(self.fill)[1:-1][use]),
            "stone_expansion": _finite_mean(np.array(self.expansion)[1:-1][use]),
        }


def _finite_mean(a: np.ndarray) -> float:
    """The mean of the finite values (nan where there are none)."""
    a = a[np.isfinite(a)]
    return float(a.mean()) if len(a) else math.nan


def terzaghi(z, t, H, cv, p_init, ramp=0.0, terms=400):
    """Terzaghi's excess pore pressure (docs/theory/references.md#terzaghis-consolidation): z is the
    distance from the drained boundary (the series' sin(M z / H) vanishes there; H is the drainage
    path), the load applied at once (ramp 0) or ramped linearly over `ramp` (the step solution
    averaged over the ramp)."""
    z = np.asarray(z, dtype=float)
    M = (2 * np.arange(terms) + 1) * np.pi / 2
    rate = M**2 * cv / H**2
    if ramp > 0:
        if t < ramp:  # still loading: the average of the step solution over [0, t], scaled
            f = (1.0 - np.exp(-rate * t)) / (rate * ramp)
        else:
            f = (np.exp(-rate * (t - ramp)) - np.exp(-rate * t)) / (rate * ramp)
    else:
        f = np.exp(-rate * t)
    return p_init * np.sum((2 / M)[None, :] * np.sin(np.outer(z, M) / H) * f[None, :], axis=1)


class Consolidation(Observer):
    """Terzaghi's 1-D consolidation (docs/theory/references.md#terzaghis-consolidation): a saturated
    elastic soil (`soil`, porous) under the surcharge on its top, drained at the top only. At T_v =
    0.05, 0.2 and 0.5 (the first output at or after each) the pore fluid's pressure, averaged per
    cell row inside the soil, against the series (convolved with the surcharge's ramp), over p0:
    consolidation_error (the largest over the three) and one figure per T_v; settlement_error: the
    soil top's settlement at the last of them against the theory's, relative;
    consolidation_scatter.<T_v>: the pressure's RMS deviation from its row's mean, over p0 (what the
    pore-pressure smoothing cures: rows of water crossing cells jump in pressure). c_v = (k /
    gamma_w) / (1 / E_oed + n / K_f) and the undrained share B = (1 / E_oed) / (1 / E_oed + n / K_f)
    take the fluid's compressibility into account (E_oed = K + 4 G / 3)."""

    TV = (0.05, 0.2, 0.5)

    def __init__(self, sim, params):
        super().__init__(sim, params)
        scn = sim.scenario
        soil, fluid = self._loaded_soil(scn, params, "consolidation")
        self.p0, self.ramp = soil.surcharge.pressure, soil.surcharge.ramp
        self.z0, self.z1 = _bottom(soil), _top(soil)
        self.H = self.z1 - self.z0
        mat = soil.material
        self.E_oed = mat.bulk_modulus + 4.0 * mat.shear_modulus / 3.0
        n = soil.porosity
        S = 1.0 / self.E_oed + n / fluid.material.bulk_modulus
        self.cv = darcy_coefficient(sim, self.phase, self.soil) / S
        self.B = (1.0 / self.E_oed) / S
        self.targets = [tv * self.H**2 / self.cv for tv in self.TV]
        x = sim.particles(self.soil, fields=("x",))["x"]
        dp = scn.spacing(self.soil)
        self.top_rows = x[:, 1] > x[:, 1].max() - 0.5 * dp
        self.top0 = float(x[self.top_rows, 1].mean())
        self.errors, self.scatter, self.settle = {}, {}, None

    def reference(self, z, t):
        return terzaghi(self.z1 - z, t, self.H, self.cv, self.B * self.p0, self.ramp)

    def settlement(self, t):
        """The theory's settlement: the integral of (p0 (load factor) - p) / E_oed over H."""
        z = self.z0 + (np.arange(400) + 0.5) * self.H / 400
        load = self.p0 * (min(1.0, t / self.ramp) if self.ramp > 0 else 1.0)
        return float(np.mean(load - self.reference(z, t)) * self.H / self.E_oed)

    def sample(self, sim, diag):
        k = len(self.errors)
        if k >= len(self.targets) or sim.time < self.targets[k] - 1e-12:
            return
        d = sim.particles(self.phase, fields=("x", "pressure"))
        z, p = d["x"][:, 1], d["pressure"]
        rows = np.floor((z - self.z0) / sim.h).astype(np.int64)
        nrow = int(np.floor(self.H / sim.h))
        worst, dev = 0.0, []
        for r in range(nrow):
            m = rows == r
            if m.any():
                ref = float(self.reference(np.array([z[m].mean()]), sim.time)[0])
                worst = max(worst, abs(float(p[m].mean()) - ref) / self.p0)
                dev.append((p[m] - p[m].mean()) / self.p0)
        self.errors[self.TV[k]] = worst
        self.scatter[self.TV[k]] = (
            float(np.sqrt(np.mean(np.concatenate(dev) ** 2))) if dev else math.nan
        )
        top = sim.particles(self.soil, fields=("x",))["x"][self.top_rows, 1].mean()
        self.settle = (self.top0 - float(top), self.settlement(sim.time))

    def finish(self, sim):
        out = {f"consolidation_error.{tv:g}": self.errors.get(tv, math.nan) for tv in self.TV}
        out.update({f"consolidation_scatter.{tv:g}": self.scatter[tv] for tv in self.scatter})
        out["consolidation_error"] = (
            max(self.errors.values()) if len(self.errors) == len(self.TV) else math.nan
        )
        out["settlement_error"] = (
            abs(self.settle[0] - self.settle[1]) / abs(self.settle[1])
            if self.settle and self.settle[1]
            else math.nan
        )
        return out


class Undrained(Observer):
    """The undrained closed column: a saturated elastic soil (`soil`) under the
    surcharge p0 on its top, with no water let out anywhere. The load is shared as Skempton's
    B, in 1-D (oedometric, plane strain) with incompressible grains B = (K_f / n) / (K_f / n +
    E_oed), E_oed = K + 4 G / 3 (docs/seepage.md, "A closed loaded top"). undrained_ratio: the
    pore fluid's pressure, averaged over its particles in the soil and over the outputs from
    settle_time on, over B p0; undrained_ratio_spread: the standard deviation over those
    outputs of that mean, over B p0 (the ringing left); skempton_B: B. settle_time defaults to
    the ramp plus two undrained wave periods 4 H / c (c the Biot fast wave's speed)."""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        scn = sim.scenario
        soil, fluid = self._loaded_soil(scn, params, "undrained")
        mat, n, Kf = soil.material, soil.porosity, fluid.material.bulk_modulus
        E_oed = mat.bulk_modulus + 4.0 * mat.shear_modulus / 3.0
        self.B = (Kf / n) / (Kf / n + E_oed)
        self.p0 = soil.surcharge.pressure
        self.z1 = _top(soil)
        from sandbox.engine.materials import biot_fast_wave_speed  # (imports Taichi)

        c = biot_fast_wave_speed(E_oed, mat.density, n, Kf, fluid.material.density)
        period = 4.0 * (self.z1 - _bottom(soil)) / c
        self.after = params.get("settle_time", soil.surcharge.ramp + 2.0 * period)
        self.means = []

    def sample(self, sim, diag):
        if sim.time < self.after - 1e-12:
            return
        d = sim.particles(self.phase, fields=("x", "pressure"))
        inside = d["x"][:, 1] < self.z1
        if inside.any():
            self.means.append(float(d["pressure"][inside].mean()))

    def finish(self, sim):
        ref = self.B * self.p0
        m = np.array(self.means)
        return {
            "undrained_ratio": float(m.mean() / ref) if len(m) else math.nan,
            "undrained_ratio_spread": float(m.std() / ref) if len(m) else math.nan,
            "skempton_B": self.B,
        }


def elastic_constants(material) -> tuple[float, float]:
    """Young's modulus and Poisson's ratio from the bulk and shear moduli."""
    K, G = material.bulk_modulus, material.shear_modulus
    return 9 * K * G / (3 * K + G), (3 * K - 2 * G) / (2 * (3 * K + G))


class Cantilever(Observer):
    """A beam clamped at x = 0 (a no-slip left wall) sags under its own weight:
    tip_deflection_ratio is the mean downward displacement of its last particle column over the
    plane-strain Timoshenko value q L^4 / (8 E' I) + q L^2 / (2 kappa G A), q = rho g t,
    I = t^3 / 12, A = t, E' = E / (1 - nu^2), shear correction kappa = 5/6, from the scene's own
    moduli (at L / t = 8 and nu = 0.49 the shear term adds 2.45%: 0.0125 (L/t = 8) / (1 - nu));
    tip_deflection_ratio_eb the same over the Euler-Bernoulli value alone (the bending term);
    residual_speed the largest particle speed at the end (a damped run should be at rest)."""

    KAPPA = 5.0 / 6.0

    def __init__(self, sim, params):
        super().__init__(sim, params)
        scn = sim.scenario
        ph = scn.phase(self.phase)
        x0, y0, x1, y1 = _bbox(ph)
        E, nu = elastic_constants(ph.material)
        t, L = y1 - y0, x1
        q = ph.material.density * float(np.linalg.norm(scn.gravity)) * t
        self.euler_bernoulli = q * L**4 / (8 * (E / (1 - nu * nu)) * t**3 / 12)
        G = ph.material.shear_modulus
        self.reference = self.euler_bernoulli + q * L**2 / (2 * self.KAPPA * G * t)
        x = sim.particles(self.phase, fields=("x",))["x"]
        dp = scn.spacing(self.phase)
        self.tip = x[:, 0] > x[:, 0].max() - 0.5 * dp
        self.y_tip0 = float(x[self.tip, 1].mean())

    def finish(self, sim):
        d = sim.particles(self.phase, fields=("x", "v"))
        sag = self.y_tip0 - float(d["x"][self.tip, 1].mean())
        return {
            "tip_deflection_ratio": sag / self.reference,
            "tip_deflection_ratio_eb": sag / self.euler_bernoulli,
            "tip_deflection": sag,
            "beam_theory_deflection": self.reference,
            "euler_bernoulli_deflection": self.euler_bernoulli,
            "residual_speed": float(np.linalg.norm(d["v"], axis=1).max()),
        }


def surface_profile(x: np.ndarray, y: np.ndarray, width: float, columns: int):
    """The top particle's height per column of the box (columns without particles left out):
    column centres and heights."""
    col = np.clip((x / width * columns).astype(np.int64), 0, columns - 1)
    top = np.full(columns, -np.inf)
    np.maximum.at(top, col, y)
    keep = np.isfinite(top)
    return ((np.arange(columns) + 0.5) * width / columns)[keep], top[keep]


class Leveling(Observer):
    """A tilted free surface levels, or freezes where the grid locks: per cell column
    the top particle's height; surface_slope is the fitted final slope over the initial one,
    surface_flatness the standard deviation of the top heights over the mean depth, and
    residual_speed the largest particle speed at the end. yield_slope: the slope a yield stress
    tau_y can hold between slip walls, 4 tau_y / (rho g W), over the initial slope (0 for a
    material without one)."""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        scn = sim.scenario
        self.W = scn.domain.size[0]
        self.cols = scn.domain.cells[0]
        x = sim.particles(self.phase, fields=("x",))["x"]
        self.slope0 = self._slope(x)
        mat = scn.phase(self.phase).material
        g = float(np.linalg.norm(scn.gravity))
        tau_y = mat.cohesion if mat.model == "elastoplastic" and mat.friction_angle == 0 else 0.0
        self.yield_slope = (
            4 * tau_y / (mat.density * g * self.W) / abs(self.slope0)
            if self.slope0 and g > 0
            else math.nan
        )

    def _slope(self, x):
        cx, top = surface_profile(x[:, 0], x[:, 1], self.W, self.cols)
        return float(np.polyfit(cx, top, 1)[0]) if len(cx) > 1 else math.nan

    def finish(self, sim):
        d = sim.particles(self.phase, fields=("x", "v"))
        cx, top = surface_profile(d["x"][:, 0], d["x"][:, 1], self.W, self.cols)
        return {
            "surface_slope": self._slope(d["x"]) / self.slope0,
            "surface_flatness": float(np.std(top) / np.mean(top)),
            "residual_speed": float(np.linalg.norm(d["v"], axis=1).max()),
            "yield_slope": self.yield_slope,
        }


class Filter(Observer):
    """Water over a porous stone (the filter stone): surface_flatness, the standard
    deviation of the top particle's height per column of the water above the stone over its
    mean depth there, at the last output where more than two cells of water stand above it;
    penetration_spread, when the
    stone starts dry, the standard deviation over the columns of the wetting front's depth (the
    stone's top minus the lowest water particle in the column) over the stone's thickness, at
    the first output where the mean front has reached half the thickness (penetration_time);
    residual_speed, the largest water particle speed at the end; pressure_field_error, the
    water's pressure against the 1-D seepage solution (SeepageField) after the start-up the
    darcy observer uses by default (counted from the first outflow)."""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        scn = sim.scenario
        stone = scn.phase(params["stone"])
        self.z0, self.z1 = _bottom(stone), _top(stone)
        self.L = self.z1 - self.z0
        self.W, self.cols = scn.domain.size[0], scn.domain.cells[0]
        x = sim.particles(self.phase, fields=("x",))["x"]
        self.dry = not (x[:, 1] < self.z1 - 0.5 * sim.h).any()
        self.spread, self.when, self.flat = math.nan, math.nan, math.nan
        self.field = SeepageField(sim, self.phase, params["stone"])
        self.after = default_transient(sim, self.phase, params["stone"])

    def _flatness(self, x, h):
        above = x[:, 1] >= self.z1
        if above.sum() < 2:
            return math.nan
        cx, top = surface_profile(x[above, 0], x[above, 1], self.W, self.cols)
        depth = float(np.mean(top - self.z1))
        return float(np.std(top) / depth) if depth > 2 * h else math.nan

    def sample(self, sim, diag):
        self.field.sample(sim, diag)
        x = sim.particles(self.phase, fields=("x",))["x"]
        flat = self._flatness(x, sim.h)
        if math.isfinite(flat):
            self.flat = flat
        if not self.dry or math.isfinite(self.spread):
            return
        col = np.clip((x[:, 0] / self.W * self.cols).astype(np.int64), 0, self.cols - 1)
        low = np.full(self.cols, np.inf)
        np.minimum.at(low, col, x[:, 1])
        depth = np.clip(self.z1 - low[np.isfinite(low)], 0.0, self.L)
        if len(depth) and depth.mean() >= 0.5 * self.L:
            self.spread, self.when = float(depth.std() / self.L), sim.time

    def finish(self, sim):
        d = sim.particles(self.phase, fields=("x", "v"))
        after = steady_start(self.field.t, self.field.out, self.after, False)
        return {
            "surface_flatness": self.flat,
            "penetration_spread": self.spread,
            "penetration_time": self.when,
            "pressure_field_error": self.field.mean(after, sim.h),
            **self.field.mean_parts(after, sim.h),
            "residual_speed": float(np.linalg.norm(d["v"], axis=1).max())
            if len(d["v"])
            else math.nan,
        }


class Embankment(Observer):
    """Seepage through an earth embankment (earth_dam): the soil's initial extent
    gives its upstream toe x0, downstream toe x1 and height H. The seepage front is the largest
    x of the fluid's particles below the soil's surface (the top soil particle per cell column,
    less half a cell) or beyond the downstream toe; front_position is its final place as a
    fraction of the base, 0 at x0 and 1 at x1, and front_time.25, .50, .75 and breakthrough_time
    the first times it reached 25%, 50%, 75% and the downstream toe (NaN if it did not).
    toe_displacement: the mean horizontal displacement of the soil particles that start within
    H / 4 of the downstream toe (downstream positive), and toe_displacement_max its largest value
    over the run; crest_settlement: the drop of the median surface over the crest, over H."""

    FRACTIONS = (0.25, 0.5, 0.75, 1.0)

    def __init__(self, sim, params):
        super().__init__(sim, params)
        scn = sim.scenario
        self.soil = params["soil"]
        x0, _, x1, H = _bbox(scn.phase(self.soil))
        self.x0, self.x1, self.H = x0, x1, H
        self.W, self.cols = scn.domain.size[0], scn.domain.cells[0]
        xs = sim.particles(self.soil, include_inactive=True, fields=("x",))["x"]
        self.start = xs.copy()
        self.toe = np.hypot(xs[:, 0] - x1, xs[:, 1] - _bottom(scn.phase(self.soil))) < H / 4
        cx, top = surface_profile(xs[:, 0], xs[:, 1], self.W, self.cols)
        flat = top > H - sim.h
        self.crest = (cx[flat].min(), cx[flat].max()) if flat.any() else (x0, x1)
        self.crest0 = self._crest(xs)
        self.reached = {f: math.nan for f in self.FRACTIONS}
        self.front, self.toe_disp, self.toe_max = 0.0, 0.0, 0.0

    def _crest(self, xs):
        cx, top = surface_profile(xs[:, 0], xs[:, 1], self.W, self.cols)
        on = (cx >= self.crest[0]) & (cx <= self.crest[1])
        return float(np.median(top[on])) if on.any() else math.nan

    def sample(self, sim, diag):
        xs = sim.particles(self.soil, include_inactive=True, fields=("x",))["x"]
        xw = sim.particles(self.phase, fields=("x",))["x"]
        cx, top = surface_profile(xs[:, 0], xs[:, 1], self.W, self.cols)
        surface = np.interp(xw[:, 0], cx, top, left=0.0, right=0.0) if len(cx) else 0.0 * xw[:, 0]
        inside = ((xw[:, 1] < surface - 0.5 * sim.h) & (xw[:, 0] >= self.x0)) | (xw[:, 0] > self.x1)
        front = float(xw[inside, 0].max()) if inside.any() else self.x0
        self.front = float(min(max((front - self.x0) / (self.x1 - self.x0), 0.0), 1.0))
        for f in self.FRACTIONS:
            if math.isnan(self.reached[f]) and self.front >= f - 1e-9:
                self.reached[f] = sim.time
        if self.toe.any():
            self.toe_disp = float(np.mean(xs[self.toe, 0] - self.start[self.toe, 0]))
            self.toe_max = max(self.toe_max, self.toe_disp)
        self.crest_now = self._crest(xs)

    def finish(self, sim):
        self.sample(sim, None)
        return {
            "front_position": self.front,
            "front_time.25": self.reached[0.25],
            "front_time.50": self.reached[0.5],
            "front_time.75": self.reached[0.75],
            "breakthrough_time": self.reached[1.0],
            "toe_displacement": self.toe_disp,
            "toe_displacement_max": self.toe_max,
            "crest_settlement": float((self.crest0 - self.crest_now) / self.H),
        }


class Infiltration(Observer):
    """Rain on a soil slope (rain_slope). From the soil's initial surface (its top
    particle per cell column): the plateau (columns within a cell of the highest top), the face
    (columns between the lowest and the highest top, a cell away from each) and its height Hf.
    infiltration_depth: the mean over the plateau's columns of how far below the initial surface
    the fluid has reached (its lowest particle there), infiltration_fraction that over the
    plateau's thickness, infiltration_time.50 and .90 the first times the fraction reached 0.5
    and 0.9 (NaN if it did not). slide_displacement: the mean displacement (magnitude) of the
    soil particles that start in the face's columns within Hf / 4 of its surface, and
    slide_displacement_max its largest value over the run."""

    def __init__(self, sim, params):
        super().__init__(sim, params)
        scn = sim.scenario
        self.soil = params["soil"]
        self.W, self.cols = scn.domain.size[0], scn.domain.cells[0]
        xs = sim.particles(self.soil, include_inactive=True, fields=("x",))["x"]
        self.start = xs.copy()
        col = self._col(xs[:, 0])
        top = np.full(self.cols, -np.inf)
        np.maximum.at(top, col, xs[:, 1])
        self.top0 = top
        h = sim.h
        has = np.isfinite(top)
        hi, lo = top[has].max(), top[has].min()
        self.plateau = has & (top > hi - h)
        self.thickness = hi - _bottom(scn.phase(self.soil))
        face_cols = has & (top > lo + h) & (top < hi - h)
        Hf = hi - lo
        self.face = face_cols[col] & (xs[:, 1] > top[col] - Hf / 4)
        self.reached = {0.5: math.nan, 0.9: math.nan}
        self.depth, self.slide, self.slide_max = 0.0, 0.0, 0.0

    def _col(self, x):
        return np.clip((x / self.W * self.cols).astype(np.int64), 0, self.cols - 1)

    def sample(self, sim, diag):
        xw = sim.particles(self.phase, fields=("x",))["x"]
        low = np.full(self.cols, np.inf)
        if len(xw):
            c = self._col(xw[:, 0])
            below = xw[:, 1] < self.top0[c]
            np.minimum.at(low, c[below], xw[below, 1])
        reach = np.where(np.isfinite(low), self.top0 - low, 0.0)
        self.depth = float(np.mean(reach[self.plateau])) if self.plateau.any() else 0.0
        frac = self.depth / self.thickness
        for f in self.reached:
            if math.isnan(self.reached[f]) and frac >= f:
                self.reached[f] = sim.time
        if self.face.any():
            xs = sim.particles(self.soil, include_inactive=True, fields=("x",))["x"]
            d = np.linalg.norm(xs[self.face] - self.start[self.face], axis=1)
            self.slide = float(d.mean())
            self.slide_max = max(self.slide_max, self.slide)

    def finish(self, sim):
        self.sample(sim, None)
        return {
            "infiltration_depth": self.depth,
            "infiltration_fraction": float(self.depth / self.thickness),
            "infiltration_time.50": self.reached[0.5],
            "infiltration_time.90": self.reached[0.9],
            "slide_displacement": self.slide,
            "slide_displacement_max": self.slide_max,
        }


# name -> class: a view of the observer registry (methods/observers.py), which names each class
OBSERVERS = {o.name: globals()[o.cls] for o in observers.entries()}


def make_observers(sim) -> list[Observer]:
    return [
        OBSERVERS[name](sim, dict(params or {})) for name, params in sim.scenario.metrics.items()
    ]

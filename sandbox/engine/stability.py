"""Stability (docs/theory/two-phase-mpm.md#the-time-step and
docs/theory/fractions-and-drag.md#integrating-the-exchange): the time-step limits (CFL, viscous,
drag), the per-step scan that gives the next CFL step and catches a non-finite, collapsed or runaway
particle, and the message of a run that went unstable (where, what, the limit it broke, what to
try)."""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import taichi as ti

from sandbox.engine import runtime
from sandbox.engine.readout import DIAG
from sandbox.methods import drag

if TYPE_CHECKING:
    from sandbox.engine.simulation import Simulation

# thresholds with a name (what each means, where it is used)
NO_LIMIT = 1e30  # the CFL scan's start: no particle has set a time-step limit yet
NO_LIMIT_FOUND = 1e29  # a scan at or above it found no moving particle: no CFL limit
RUNAWAY_FACTOR = 100.0  # a speed above this x (wave speed + speed scale) is a blow-up
TIME_EPS = 1e-12  # relative slack when a time is compared with an end or an emission time
LIMIT_SLACK = 1e-9  # a dt past a limit by more than this fraction breaks it


class SimulationUnstable(RuntimeError):
    """A run went unstable; the message says where (phase, step, time), what went wrong, the
    time-step limit the step broke (`limit`: cfl, viscous, drag, or None if it kept to all of
    them) and what to try (`stable_dt`)."""

    def __init__(
        self,
        message: str,
        phase: str,
        step: int,
        time: float,
        stable_dt: float | None,
        limit: str | None = None,
    ):
        super().__init__(message)
        self.phase, self.step, self.time, self.stable_dt = phase, step, time, stable_dt
        self.limit = limit


@dataclass
class DtLimit:
    """One time-step criterion: a name and a function sim -> largest stable dt (or inf)."""

    name: str
    limit: callable


@dataclass
class StepInfo:
    dt: float
    limit: str  # the criterion that set dt: cfl, viscous, fixed, given, ...
    shortened: bool = False  # cut short to land on a requested time


# how an unstable run names the limit its step broke (docs/theory/two-phase-mpm.md#the-time-step and
# docs/theory/fractions-and-drag.md#integrating-the-exchange)
LIMIT_WORDS = {
    "cfl": "the CFL limit cfl h / (c + |v|)",
    "viscous": "the viscous limit cfl h^2 / (4 nu)",
    "drag": "the drag limit cfl / (D (1/m_a + 1/m_b))",
}


def _unstable(sim: "Simulation", dt: float) -> SimulationUnstable:
    """The error for a step that left some particle non-finite, runaway or collapsed: the phase,
    step and time; what went wrong, counted from the particles; the time-step limits of the
    state the step started from that dt broke (none when dt kept to them all); and a step
    that would be stable."""
    i = int(np.argmax(sim._phase_table()[:, len(DIAG) + 4]))
    name = sim.phase_names[i]
    a, b = int(sim.offsets[i]), int(sim.offsets[i + 1])
    act = sim.active.to_numpy()[a:b] == 1
    v, J = sim.v.to_numpy()[a:b][act], sim.J.to_numpy()[a:b][act]
    with np.errstate(all="ignore"):
        speed = np.sqrt((v * v).sum(axis=1))
    finite = np.isfinite(speed) & np.isfinite(J)
    fast = finite & (speed > sim.runaway_speed[i])
    collapsed = finite & ~fast & (J <= 0)
    what = []
    if (~finite).sum():
        what.append(f"{(~finite).sum()} particle(s) not finite (NaN or Inf)")
    if fast.sum():
        what.append(
            f"{fast.sum()} particle(s) faster than the runaway limit "
            f"{sim.runaway_speed[i]:.3g} (fastest {speed[fast].max():.3g})"
        )
    if collapsed.sum():
        what.append(f"{collapsed.sum()} particle(s) with a collapsed volume (J <= 0)")
    before = getattr(sim, "_cfl_before", math.inf)
    limits = {
        "cfl": before if 0 <= before < NO_LIMIT_FOUND else math.inf,
        "viscous": _viscous_limit(sim),
        "drag": _drag_limit(sim),
    }
    # a stable step: the CFL step at the speeds a sound run reaches, and the other limits
    stable = min(
        sim.scenario.time.cfl * sim.h / (sim.wave_speeds[i] + sim.speed_scale),
        limits["viscous"],
        limits["drag"],
    )
    broken = [k for k, lim in limits.items() if dt > lim * (1 + LIMIT_SLACK)]
    if broken:
        worst = max(broken, key=lambda k: dt / limits[k])
        why = f"dt = {dt:.3g} exceeds {LIMIT_WORDS[worst]} = {limits[worst]:.3g}" + "".join(
            f", and {LIMIT_WORDS[k]} = {limits[k]:.3g}" for k in broken if k != worst
        )
        hint = f"try time.dt <= {stable:.3g}, or time.dt: auto"
    else:
        worst = None
        why = f"dt = {dt:.3g} kept to every time-step limit ({sim.last_dt.limit})"
        hint = (
            f"try a smaller time.cfl, numerics.update: musl, numerics.damping, or "
            f"time.dt <= {stable:.3g}"
        )
    return SimulationUnstable(
        f"unstable: phase '{name}' at step {sim.steps}, t = {sim.time:.6g} (dt = {dt:.3g}): "
        f"{'; '.join(what) or 'a non-finite state'}; {why}; {hint}",
        name,
        sim.steps,
        sim.time,
        stable,
        worst,
    )


def _cfl_limit(sim: "Simulation") -> float:
    """CFL: dt <= cfl h / (c + |v|) over every moving particle, c its phase's P-wave speed."""
    return sim._cfl_dt if sim._cfl_dt < NO_LIMIT_FOUND else math.inf


def _drag_limit(sim: "Simulation") -> float:
    """Explicit (particle-based) drag: dt <= cfl / (D (1/m_a + 1/m_b)); node-based schemes are
    integrated exactly and set no limit."""
    if not sim.multiphase or not drag.get(sim.scheme).particle:
        return math.inf
    rate = float(sim.drag_rate[None])
    return sim.scenario.time.cfl / rate if rate > 0 else math.inf


def _viscous_limit(sim: "Simulation") -> float:
    """Explicit viscous diffusion: dt <= cfl h^2 / (2 d nu), nu = mu_v / rho, d = 2."""
    best = math.inf
    for i, ph in enumerate(sim.scenario.phases):
        mat = ph.material
        if ph.fixed or sim.counts[i] == 0 or mat.viscosity <= 0:
            continue
        nu = mat.viscosity / mat.density
        best = min(best, sim.scenario.time.cfl * sim.h**2 / (4.0 * nu))
    return best


class Stability:
    """The scan, the time step and the stability check (a mixin of Simulation)."""

    @ti.func
    def _scan(self, cfl_h):
        """One pass per step: the CFL step over all moving particles, and the stability check.

        Returns the CFL step, or -1 if some particle is non-finite, collapsed or runaway (then
        `bad` and `speed` say which phase)."""
        for ph in ti.static(range(self.nphase)):
            self.speed[ph] = 0.0
            self.bad[ph] = 0
        self.scan_min[None] = NO_LIMIT
        self.scan_bad[None] = 0
        # one loop per moving phase over its own particles, each reduction into a 0-D field:
        # Taichi then accumulates per thread (atomics into one shared slot per particle, by
        # every thread, cost as much as the rest of a single-phase step)
        for q in ti.static(range(len(self._moving_ranges))):
            k, a, b = ti.static(self._moving_ranges[q])
            spd = ti.static(self._scan_speed[q])
            nbad = ti.static(self._scan_nbad[q])
            spd[None] = 0.0
            nbad[None] = 0
            c = self.c_wave[k]
            lim = self.runaway[k]
            ti.loop_config(serialize=self.serial_p)
            for p in range(a, b):
                if self.active[p] == 1:
                    s = self.v[p].norm()
                    if not (s <= lim) or not (self.J[p] > 0):  # NaN compares false
                        nbad[None] += 1
                    ti.atomic_max(spd[None], s)
                    ti.atomic_min(self.scan_min[None], ti.cast(cfl_h, self.fp) / (c + s))
            self.speed[k] = spd[None]
            self.bad[k] = nbad[None]
            self.scan_bad[None] += nbad[None]
        result = ti.cast(self.scan_min[None], ti.f64)
        if self.scan_bad[None] > 0:
            result = -1.0
        return result

    @ti.kernel
    def _scan_kernel(self, cfl_h: ti.f64) -> ti.f64:
        return self._scan(cfl_h)

    def _check_alive(self):
        if self.generation != runtime.generation():
            raise RuntimeError(
                "Taichi was re-initialised (another precision or arch) after this "
                "Simulation was built; build it again"
            )

    def max_speeds(self) -> np.ndarray:
        self._scan_kernel(1.0)
        return self._phase_table()[:, len(DIAG) + 3].copy()

    def choose_dt(self) -> StepInfo:
        """The step: the scene's fixed dt, or the smallest of the registered limits."""
        fixed = self.scenario.time.dt
        if fixed is not None:
            return StepInfo(fixed, "fixed")
        best = StepInfo(math.inf, "none")
        for lim in self.dt_limits:
            dt = lim.limit(self)
            if dt < best.dt:
                best = StepInfo(dt, lim.name)
        if not math.isfinite(best.dt):  # nothing moves and nothing limits: one output interval
            best = StepInfo(self.scenario.time.output_every, "output")
        return best

    def _check_stable(self, dt: float) -> None:
        """NaN, a collapsed volume or a runaway speed stops the run, naming where and what to try."""
        if self._cfl_dt >= 0:
            return
        raise _unstable(self, dt)

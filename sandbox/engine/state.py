"""The state at t = 0: the seeded particles and the per-phase material parameters written into
the fields (one kernel each), the porosity a pore fluid's particles stand for, and a geostatic
start's settling under the scene's own kernels."""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import math

import numpy as np
import taichi as ti

from sandbox.engine.grid import N_MIN
from sandbox.engine.readout import DIAG
from sandbox.engine.seeding import inside
from sandbox.engine.stability import TIME_EPS, SimulationUnstable
from sandbox.methods import drag
from sandbox.methods import materials as laws

# the per-phase arrays State._init_phases writes, in its table's column order: every law's
# (mat_K, ...), then each registered law's own coefficients, as the scene was built
COMMON_REALS = ("mat_K", "mat_G", "mat_viscosity", "phase_porosity")


def phase_reals(coefficients: tuple[str, ...]) -> tuple[str, ...]:
    """The per-phase real fields of a scene built with these law coefficients."""
    return COMMON_REALS + tuple(f"mat_{name}" for name in coefficients)


PHASE_INTS = ("mat_model", "mat_cut", "fixed", "pore_fluid")


class State:
    """Loading the scene into the fields (a mixin of Simulation)."""

    def settle(self, geo) -> dict:
        """A gravity-settling phase before t = 0 (model.Geostatic; docs/model.md, "A geostatic
        start"): the phases `geo.phases` alone (every other moving phase's particles held
        inactive, no source emitting, surcharges off) are stepped with the scene's own kernels
        under gravity ramped linearly from 0 over `geo.ramp` and the nodal damping
        `geo.damping`, until their largest particle speed is at most `geo.speed` (once the ramp
        is done) or `geo.duration` has passed. Then their velocities (and affine and rate
        matrices) are set to zero, their stresses, strains and positions kept, the held
        particles restored, the damping and gravity set back, and the clock stays at t = 0.
        Returns the settling's record (steps, time, final speed, wall time)."""
        import time as _time

        scn = self.scenario
        t_wall = _time.perf_counter()
        ids = [self.phase_names.index(name) for name in geo.phases]
        held = [i for i, ph in enumerate(scn.phases) if i not in ids and not ph.fixed]
        pid = self.pid.to_numpy()
        act0 = self.active.to_numpy()
        hold = np.isin(pid, held) & (np.arange(len(pid)) < self.n)
        act = act0.copy()
        act[hold] = 0
        self.active.from_numpy(act)
        pending, self._emit_pending = self._emit_pending, []
        if self.has_surcharge:
            self.load_scale.fill(0.0)
        g = np.array(scn.gravity, dtype=float)
        self.damping[None] = geo.damping
        code = drag.code(self.scheme)
        self.schemes_compiled.add(self.scheme)
        self.anti_locking_compiled.add(self.anti_locking)
        cfl_h = scn.time.cfl * self.h
        self._cfl_dt = self._scan_kernel(cfl_h)
        t, steps, speed = 0.0, 0, math.inf
        try:
            while t < geo.duration * (1 - TIME_EPS):
                dt = min(self.choose_dt().dt, geo.duration - t)
                if geo.ramp > 0:
                    self.gravity[None] = (g * min(1.0, (t + 0.5 * dt) / geo.ramp)).tolist()
                self._cfl_before = self._cfl_dt
                self._cfl_dt = self._substep(
                    dt, cfl_h, code, bool(self.volume_constraint), self._al_code()
                )
                t += dt
                steps += 1
                try:
                    self._check_stable(dt)
                except SimulationUnstable as exc:  # a build error of the scene: exit 2
                    raise ValueError(
                        f"initial.geostatic: the settling went unstable at its step {steps} "
                        f"(t = {t:.4g} of {geo.duration:.4g}): "
                        f"{str(exc).splitlines()[0]}; try a larger damping or ramp, or a "
                        f"smaller time.cfl"
                    ) from exc
                if t >= geo.ramp and (steps % 10 == 0 or t >= geo.duration * (1 - TIME_EPS)):
                    speed = float(self._phase_table()[ids, len(DIAG) + 3].max(initial=0.0))
                    if speed <= geo.speed:
                        break
        finally:
            self.gravity[None] = scn.gravity
            self.damping[None] = scn.numerics.damping
        ke = float(sum(self.diagnostics()[self.phase_names[i]]["ke"] for i in ids))
        # at rest: the settled phases' velocities zero; the held particles as they were
        sel = np.isin(pid, ids) & (np.arange(len(pid)) < self.n)
        for f in (self.v, self.C, self.rate):
            a = f.to_numpy()
            a[sel] = 0.0
            f.from_numpy(a)
        act = self.active.to_numpy()  # a settled particle that left the box stays gone
        act[hold] = act0[hold]
        self.active.from_numpy(act)
        self._emit_pending = pending
        clamped = self.clamp_counts()
        out_mass = self._phase_table()[:, len(DIAG)]
        self.clamped.fill(0)
        self.outflow.fill(0.0)
        self._cfl_dt = self._scan_kernel(cfl_h)
        self._estimate_drag()
        self.initial = self.diagnostics()
        return {
            "phases": list(geo.phases),
            "steps": steps,
            "time": t,
            "stopped_by": "speed" if speed <= geo.speed else "duration",
            "final_speed": speed,
            "final_ke": ke,
            "clamped": {self.phase_names[i]: clamped[self.phase_names[i]] for i in ids},
            "outflow_mass": {self.phase_names[i]: float(out_mass[i]) for i in ids},
            "wall_s": _time.perf_counter() - t_wall,
        }

    def _load(self, seeds):
        scn = self.scenario
        cap = max(self.n, 1)
        x = np.zeros((cap, 2))
        v = np.zeros((cap, 2))
        V0 = np.zeros(cap)
        m = np.zeros(cap)
        pid = np.zeros(cap, dtype=np.int32)
        act = np.zeros(cap, dtype=np.int32)
        for i, (ph, s) in enumerate(zip(scn.phases, seeds)):
            a, b = self.offsets[i], self.offsets[i + 1]
            x[a:b] = s.x
            v[a:b] = 0.0 if ph.fixed else s.v
            V0[a:b] = s.volume * (1.0 - ph.porosity)  # a porous phase's solid share
            m[a:b] = ph.material.density * V0[a:b]
            if i in self.pore_fluid_ids:  # a pore fluid stands for the pores of its lattice cell
                m[a:b] *= self._porosity_at(s.x)
            pid[a:b] = i
            act[a:b] = 1 if s.t_emit is None else (s.t_emit <= 0.0)
        f = self.np_fp
        self._emit_pending: list[float] = []
        te = np.full(cap, -1.0)
        if self.has_emit:
            for i, s in enumerate(seeds):
                if s.t_emit is not None:
                    te[self.offsets[i] : self.offsets[i + 1]] = np.where(
                        s.t_emit > 0.0, s.t_emit, -1.0
                    )
            self._emit_pending = sorted(set(float(t) for t in te if t > 0.0))
        # every particle array in one kernel (a field written from numpy, or filled, compiles
        # a kernel of its own; fields start at zero, so the zero ones are not written)
        self._init_particles(
            np.ascontiguousarray(np.hstack([x, v, V0[:, None], m[:, None], te[:, None]]).astype(f)),
            np.ascontiguousarray(np.stack([pid, act], axis=1)),
        )
        real = np.zeros((self.nphase, len(self._phase_fields[0])))
        ints = np.zeros((self.nphase, len(PHASE_INTS)), dtype=np.int32)
        for i, ph in enumerate(scn.phases):
            mat = ph.material
            law = laws.get(mat.model)
            own = law.values(mat) if law.values is not None else {}
            real[i] = (mat.bulk_modulus, mat.shear_modulus, mat.viscosity, ph.porosity) + tuple(
                own.get(name, 0.0) for name in self._coefficients
            )
            ints[i] = (
                laws.code(mat.model),
                int(laws.get(mat.model).fluid and mat.tension_cutoff),
                int(ph.fixed),
                int(i in self.pore_fluid_ids),
            )
        g = scn.gravity
        self._init_phases(
            real.astype(f),
            ints,
            scn.numerics.flip_ratio,
            scn.numerics.damping,
            float(g[0]),
            float(g[1]),
        )
        if self.has_surcharge:
            self._load_surcharge(seeds)
        self._set_al_beta(scn.anti_locking_stabilization)

    @ti.kernel
    def _init_particles(self, real: ti.types.ndarray(), ints: ti.types.ndarray()):
        """real: (cap, 7) x, v, V0, m, t_emit; ints: (cap, 2) phase, active."""
        for p in range(real.shape[0]):
            self.x[p] = ti.Vector([real[p, 0], real[p, 1]])
            self.v[p] = ti.Vector([real[p, 2], real[p, 3]])
            self.vol0[p] = real[p, 4]
            self.mass[p] = real[p, 5]
            self.pid[p] = ints[p, 0]
            self.active[p] = ints[p, 1]
            self.J[p] = 1.0
            if ti.static(self.has_emit):
                self.t_emit[p] = real[p, 6]
            if ti.static(self.has_hyper):
                self.F[p] = ti.Matrix.identity(self.fp, 2)

    @ti.kernel
    def _set_speeds(self, c: ti.types.ndarray(), runaway: ti.types.ndarray()):
        """Per phase the wave speed (the CFL step's) and the speed that counts as a blow-up."""
        for i in range(c.shape[0]):
            self.c_wave[i] = c[i]
            self.runaway[i] = runaway[i]

    @ti.kernel
    def _init_phases(
        self,
        real: ti.types.ndarray(),
        ints: ti.types.ndarray(),
        flip: ti.f64,
        damping: ti.f64,
        gx: ti.f64,
        gy: ti.f64,
    ):
        """Per phase the material (phase_reals(), PHASE_INTS); the scene's 0-D coefficients."""
        for i in range(real.shape[0]):
            for k in ti.static(range(len(self._phase_fields[0]))):
                field = ti.static(self._phase_fields[0][k])
                field[i] = real[i, k]
            for k in ti.static(range(len(PHASE_INTS))):
                field = ti.static(self._phase_fields[1][k])
                field[i] = ints[i, k]
        self.flip_ratio[None] = ti.cast(flip, self.fp)
        self.damping[None] = ti.cast(damping, self.fp)
        self.gravity[None] = ti.Vector([gx, gy], self.fp)

    def _porosity_at(self, x: np.ndarray) -> np.ndarray:
        """The porosity at points, from the porous phases' bodies (1 outside them)."""
        solid = np.zeros(len(x))
        for i in self.porous_ids:
            ph = self.scenario.phases[i]
            hit = np.zeros(len(x), dtype=bool)
            for body in ph.bodies:
                hit |= inside(body, x[:, 0], x[:, 1])
            solid += np.where(hit, 1.0 - ph.porosity, 0.0)
        return np.clip(1.0 - solid, N_MIN, 1.0)

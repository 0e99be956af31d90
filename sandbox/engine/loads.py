"""Loads and sources: a surcharge pressing on the top of its phase, ramped in time, and a
source's particles appearing at their emission times (phases[].emit). Gravity is a live 0-D
field (Simulation.set_setting)."""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import numpy as np
import taichi as ti


class Loads:
    """Surcharges and sources (a mixin of Simulation)."""

    def _load_surcharge(self, seeds):
        """A surcharge presses on the topmost particle of each lattice column of its phase: a
        force pressure x d_p each (unit thickness), ramped in time by load_scale."""
        f = np.zeros((max(self.n, 1), 2))
        for i, (ph, s) in enumerate(zip(self.scenario.phases, seeds)):
            if ph.surcharge is None or ph.fixed or not len(s.x):
                continue
            dp = self.scenario.spacing(ph)
            col = np.floor(s.lattice[:, 0] / dp).astype(np.int64)
            top = {}
            for k, (c, y) in enumerate(zip(col, s.lattice[:, 1])):
                if c not in top or y > s.lattice[top[c], 1]:
                    top[c] = k
            idx = self.offsets[i] + np.array(sorted(top.values()), dtype=np.int64)
            f[idx, 1] = -ph.surcharge.pressure * dp
        self.ftrac.from_numpy(f.astype(self.np_fp))
        self._set_load_scale(0.0, 0.0)

    def _set_load_scale(self, t: float, dt: float) -> None:
        """The ramp's factor per phase for the step from t; once every ramp is complete the
        field holds its final value and is not written again."""
        if getattr(self, "_load_full", False):
            return
        self._load_full = all(
            ph.surcharge is None or t >= ph.surcharge.ramp for ph in self.scenario.phases
        )
        scale = np.zeros(self.nphase)
        for i, ph in enumerate(self.scenario.phases):
            if ph.surcharge is not None:
                r = ph.surcharge.ramp
                scale[i] = 1.0 if r <= 0 else min(1.0, (t + 0.5 * dt) / r)
        self.load_scale.from_numpy(scale.astype(self.np_fp))

    @ti.kernel
    def _emit(self, t: ti.f64):
        """A source's next batches appear (their positions and velocities were set at seeding)."""
        for p in range(self.n):
            if self.t_emit[p] >= 0 and self.t_emit[p] <= t:
                self.active[p] = 1
                self.t_emit[p] = -1.0

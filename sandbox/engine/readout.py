"""Reading the state back (what observers, snapshots and the window take): per-phase
diagnostics, a phase's particle arrays and nodal fields, each in one kernel (a to_numpy per
field would compile a kernel per field), and the nodal saturation."""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import numpy as np
import taichi as ti

from sandbox.engine.grid import PAD

DIAG = ("mass", "px", "py", "ke", "count")
# the columns of Readout._export_particles (what Readout.particles reads back)
EXPORT_COLUMNS = (
    "x0",
    "x1",
    "v0",
    "v1",
    "mass",
    "volume",
    "pressure",
    "s00",
    "s01",
    "s10",
    "s11",
    "plastic_strain",
    "J",
    "active",
    "volumetric_strain",
)


class Readout:
    """The state read back into numpy (a mixin of Simulation)."""

    @ti.kernel
    def _diagnose(self):
        ti.loop_config(serialize=True)
        for ph, k in ti.ndrange(*self.diag.shape):
            self.diag[ph, k] = 0.0
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            if self.active[p] == 1:
                ph = self.pid[p]
                m = self.mass[p]
                vp = self.v[p]
                self.diag[ph, 0] += m
                self.diag[ph, 1] += m * vp[0]
                self.diag[ph, 2] += m * vp[1]
                self.diag[ph, 3] += 0.5 * m * vp.dot(vp)
                self.diag[ph, 4] += 1.0

    def diagnostics(self) -> dict[str, dict[str, float]]:
        """Per phase: mass, momentum, mass-averaged velocity, kinetic energy, count, outflow."""
        self._check_alive()
        self._diagnose()
        t = self._phase_table()
        d, out = t[:, : len(DIAG)], t[:, len(DIAG) : len(DIAG) + 3]
        res = {}
        for i, name in enumerate(self.phase_names):
            m = d[i, 0]
            res[name] = {
                "mass": m,
                "px": d[i, 1],
                "py": d[i, 2],
                "vx": d[i, 1] / m if m > 0 else 0.0,
                "vy": d[i, 2] / m if m > 0 else 0.0,
                "ke": d[i, 3],
                "count": int(round(d[i, 4])),
                "outflow_mass": out[i, 0],
                "outflow_px": out[i, 1],
                "outflow_py": out[i, 2],
            }
        return res

    def _phase_table(self) -> np.ndarray:
        """Per phase, in one kernel (a to_numpy per field would compile a kernel per field):
        diag (DIAG), outflow (mass, px, py), speed, bad, clamped."""
        t = np.zeros((self.nphase, len(DIAG) + 6), dtype=self.np_fp)
        self._read_phases(t)
        return t

    @ti.kernel
    def _read_phases(self, t: ti.types.ndarray()):
        nd = ti.static(len(DIAG))
        for ph in range(t.shape[0]):
            for k in ti.static(range(nd)):
                t[ph, k] = self.diag[ph, k]
            for k in ti.static(range(3)):
                t[ph, nd + k] = self.outflow[ph, k]
            t[ph, nd + 3] = self.speed[ph]
            t[ph, nd + 4] = ti.cast(self.bad[ph], self.fp)
            t[ph, nd + 5] = ti.cast(self.clamped[ph], self.fp)

    def clamp_counts(self) -> dict[str, int]:
        c = self._phase_table()[:, len(DIAG) + 5]
        return {name: int(c[i]) for i, name in enumerate(self.phase_names)}

    PARTICLE_ARRAYS = (
        "x",
        "v",
        "mass",
        "volume",
        "pressure",
        "stress",
        "plastic_strain",
        "J",
        "active",
    )

    def particles(
        self, phase: str | int, include_inactive: bool = False, fields=PARTICLE_ARRAYS
    ) -> dict[str, np.ndarray]:
        """numpy copies of one phase's particle arrays (active particles unless asked); `fields`
        names the ones to read back (observers that sample every output read only what they use)."""
        self._check_alive()
        i = phase if isinstance(phase, int) else self.phase_names.index(phase)
        a, b = int(self.offsets[i]), int(self.offsets[i + 1])
        # one kernel copies every particle array of the phase (a to_numpy per field would
        # compile a kernel per field)
        out = np.zeros((b - a, len(EXPORT_COLUMNS)), dtype=self.np_fp)
        if b > a:
            self._export_particles(out, a)
        col = {name: k for k, name in enumerate(EXPORT_COLUMNS)}
        act = out[:, col["active"]] == 1
        keep = slice(None) if include_inactive else act
        read = {
            "x": lambda: out[:, 0:2],
            "v": lambda: out[:, 2:4],
            "mass": lambda: out[:, col["mass"]],
            "volume": lambda: out[:, col["volume"]],
            "pressure": lambda: out[:, col["pressure"]],
            "stress": lambda: out[:, col["s00"] : col["s11"] + 1].reshape(-1, 2, 2),
            "plastic_strain": lambda: out[:, col["plastic_strain"]],
            "J": lambda: out[:, col["J"]],
            "active": lambda: act,
            # the elastic volumetric strain eps_v - eps_vp (expansion positive): a fluid's
            # pressure measure, p = -K e (with tension_cutoff, its expansion is pore space the
            # fluid holds unfilled); not in PARTICLE_ARRAYS, so snapshots do not carry it
            "volumetric_strain": lambda: out[:, col["volumetric_strain"]],
        }
        return {k: np.array(read[k]()[keep]) for k in fields}

    @ti.kernel
    def _export_particles(self, out: ti.types.ndarray(), a: ti.i32):
        """Particles a .. a + len(out) into out's EXPORT_COLUMNS."""
        for r in range(out.shape[0]):
            p = a + r
            out[r, 0] = self.x[p][0]
            out[r, 1] = self.x[p][1]
            out[r, 2] = self.v[p][0]
            out[r, 3] = self.v[p][1]
            out[r, 4] = self.mass[p]
            out[r, 5] = self.vol0[p] * self.J[p]
            out[r, 6] = self.pressure[p]
            s = self.sigma[p]
            out[r, 7] = s[0, 0]
            out[r, 8] = s[0, 1]
            out[r, 9] = s[1, 0]
            out[r, 10] = s[1, 1]
            out[r, 11] = self.xi[p]
            out[r, 12] = self.J[p]
            out[r, 13] = ti.cast(self.active[p], self.fp)
            out[r, 14] = self.eps_v[p] - self.eps_vp[p]

    def nodal(self, phase: str | int, ghosts: bool = False) -> dict[str, np.ndarray]:
        """One phase's nodal fields of the last step on the (nx+1) x (ny+1) nodes of the box (or
        the whole grid with its ghost nodes): mass, velocity; with several phases also the
        volume fraction phi and the interaction force."""
        i = phase if isinstance(phase, int) else self.phase_names.index(phase)
        sl = (
            (i, slice(None), slice(None))
            if ghosts
            else (i, slice(PAD, PAD + self.nx + 1), slice(PAD, PAD + self.ny + 1))
        )
        g = np.zeros(self.gm.shape[1:] + (6,), dtype=self.np_fp)
        self._export_nodal(g, i)
        out = {"mass": g[..., 0][sl[1:]], "velocity": g[..., 1:3][sl[1:]]}
        if self.multiphase:
            out["phi"] = g[..., 3][sl[1:]]
            out["drag_force"] = g[..., 4:6][sl[1:]]
        return {k: np.array(v) for k, v in out.items()}

    @ti.kernel
    def _export_nodal(self, g: ti.types.ndarray(), ph: ti.i32):
        """One phase's nodes into g[i, j]: mass, velocity, and with several phases the volume
        fraction (a pore fluid's share of the pore space) and the interaction force."""
        for i, j in ti.ndrange(g.shape[0], g.shape[1]):
            g[i, j, 0] = self.gm[ph, i, j]
            g[i, j, 1] = self.gv[ph, i, j][0]
            g[i, j, 2] = self.gv[ph, i, j][1]
            if ti.static(self.multiphase):
                vint = self.node_int[i, j]
                phi = ti.cast(0.0, self.fp)
                if vint > 0:
                    phi = self.gvol[ph, i, j] / vint
                if ti.static(self.pore_mode):
                    if self.pore_fluid[ph] == 1:
                        phi *= self.gn[i, j]
                g[i, j, 3] = phi
                g[i, j, 4] = self.gdrag[ph, i, j][0]
                g[i, j, 5] = self.gdrag[ph, i, j][1]

    def saturation(self) -> np.ndarray:
        """Nodal saturation s = sum of the phases' volume fractions (box nodes, last step)."""
        return sum(self.nodal(i)["phi"] for i in range(self.nphase))

"""Anti-locking (docs/theory/anti-locking.md; docs/anti-locking.md): the methods' compile-time
codes, the live switch between them, and their Taichi functions: cell_average, jbar (projected
through the nodes), smoothed (a fluid's strain relaxed toward its block's linear fit), bbar (the
energy-consistent cell average) and auto (per phase)."""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import numpy as np
import taichi as ti

from sandbox.engine.grid import PAD
from sandbox.engine.materials import FLUID, NEO_HOOKEAN
from sandbox.methods import antilocking as methods
from sandbox.methods import materials as laws
from sandbox.model import ANTI_LOCKING_METHODS, METHOD_IN_USE

# a compile-time code per method (methods/antilocking.py: the registry)
ANTI_LOCK = methods.codes()
# auto, per phase: a fluid's strain smoothed (its pressure noise cured), every other phase's
# averaged per cell (a solid's locking cured); compiled as smoothed where every moving phase
# is a fluid and as cell_average where none is, so those scenes compile no other variant
AL_PER_PHASE = ANTI_LOCK.pop("auto")
# smoothed (docs/seepage.md): per step a moving fluid particle's strain relaxes this share
# toward its block's linear fit, in full from a speed of SMOOTH_MACH times the wave speed up
SMOOTH_RELAX = 0.5
SMOOTH_MACH = 0.01
# what AntiLocking._cell_sums sums per cell (compile-time)
SUM_STRAIN, SUM_RATE, SUM_PRESSURE = 0, 1, 2


class AntiLocking:
    """Anti-locking's settings and Taichi functions (a mixin of Simulation)."""

    def _set_al_beta(self, beta: float) -> None:
        """The stabilisation acts on the phases whose averaged modes nothing else holds: fluids
        and elastoplastic materials (no tangent shear stiffness at yield). An elastic solid's
        shear stiffness holds them, and any own share there brings the locking back (a
        cantilever at nu = 0.499 with 0.05: 0.75 of the beam-theory deflection)."""
        self.al_beta_values = np.array(
            [beta if laws.get(ph.material.model).stabilised else 0.0 for ph in self.scenario.phases]
        )
        self._write_coefficients()

    def _set_anti_locking(self, name: str, value) -> None:
        """anti_locking: true / false (the scene's method when turned on) or a method name;
        anti_locking_method: one of ANTI_LOCKING_METHODS (takes effect at once if
        anti-locking is on)."""
        methods = METHOD_IN_USE  # a method by its one name or an older one
        if name == "anti_locking_method":
            if value not in methods:
                raise ValueError(
                    f"anti_locking_method: expected one of "
                    f"{', '.join(ANTI_LOCKING_METHODS)}, found {value!r}"
                )
            self.al_method = methods[value]
            if self.anti_locking != "none":
                self.anti_locking = methods[value]
            return
        if isinstance(value, bool):
            self.anti_locking = self.al_method if value else "none"
        elif value in methods or value == "none":
            self.anti_locking = methods.get(value, "none")
        else:
            raise ValueError(
                f"anti_locking: expected true, false or one of "
                f"{', '.join(ANTI_LOCKING_METHODS)}, found {value!r}"
            )

    def _al_code(self) -> int:
        """The compile-time code of the method in use; auto by the moving phases' models:
        smoothed where all are fluids, cell_average where none is, else both, per phase."""
        if self.anti_locking != "auto":
            return ANTI_LOCK[self.anti_locking]
        fluid = {
            laws.get(ph.material.model).fluid
            for ph, c in zip(self.scenario.phases, self.counts)
            if not ph.fixed and c > 0
        }
        if fluid == {True}:
            return ANTI_LOCK["smoothed"]
        return AL_PER_PHASE if True in fluid else ANTI_LOCK["cell_average"]

    @ti.func
    def _anti_lock(self, al: ti.template(), dt):
        """Anti-locking (docs/theory/anti-locking.md), per moving phase, on the elastic volumetric
        strain e = eps_v - eps_vp: cell_average, theta_c = sum_{p in c} V_p e_p / sum V_p, the
        same for every particle of the phase in cell c; jbar, projected through the nodes,
        e_I = sum_p N_I V0_p e_p / sum_p N_I V0_p and e_p = sum_I N_I(x_p) e_I (the grid-
        projected J-bar of Zhao, Jiang and Choo, on the logarithmic volumetric strain). Only the
        volumetric part of the stress changes; the trial deviatoric stress stays per particle,
        and then the return mapping and the viscous part act as without it."""
        if ti.static(al == 1 or al == AL_PER_PHASE):
            self._cell_sums(SUM_STRAIN)
        if ti.static(al == 1):
            ti.loop_config(serialize=self.serial_p)
            for p in range(self.n):
                ph = self.pid[p]
                if self.active[p] == 1 and self.fixed[ph] == 0:
                    c, xc = self._cell(self.x[p])
                    self._anti_locked_stress(
                        p, ph, self.al_cell[ph, c[0], c[1], 0] / self.al_cell[ph, c[0], c[1], 1]
                    )
        if ti.static(al == 2):
            ti.loop_config(serialize=self.serial_g)
            for I in ti.grouped(ti.ndrange(*self.al_node.shape)):
                self.al_node[I] = 0.0
            ti.loop_config(serialize=self.serial_scatter)
            for p in range(self.n):
                ph = self.pid[p]
                if self.active[p] == 1 and self.fixed[ph] == 0:
                    self._scatter(ph, self.x[p], self._averaged_strain(p, ph), self.vol0[p])
            ti.loop_config(serialize=self.serial_p)
            for p in range(self.n):
                ph = self.pid[p]
                if self.active[p] == 1 and self.fixed[ph] == 0:
                    self._anti_locked_stress(p, ph, self._gather(ph, self.x[p]))

        if ti.static(al == 3 or al == AL_PER_PHASE):
            # auto: the other phases take their cell's mean (al_cell, above)
            self._smooth_strain(al == AL_PER_PHASE)
        if ti.static(al == 4):
            self._bbar(dt)

    @ti.func
    def _cell_sums(self, what: ti.template()):
        """al_cell[ph, c] = (sum V q, sum V) over the moving particles of each phase in cell c:
        q the elastic volumetric strain (SUM_STRAIN, _averaged_strain; by the current cell),
        bbar's rate at the cell it had when the rate was taken (SUM_RATE) or the pressure
        (SUM_PRESSURE; by the current cell)."""
        ti.loop_config(serialize=self.serial_g)
        for I in ti.grouped(ti.ndrange(*self.al_cell.shape)):
            self.al_cell[I] = 0.0
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                c, xc = self._cell(self.x[p])
                q = self.pressure[p]
                if ti.static(what == SUM_RATE):
                    c = self.al_c0[p]
                    q = self.al_trv[p]
                elif ti.static(what == SUM_STRAIN):
                    q = self._averaged_strain(p, ph)
                V = self.vol0[p] * self.J[p]
                self.al_cell[ph, c[0], c[1], 0] += V * q
                self.al_cell[ph, c[0], c[1], 1] += V

    @ti.func
    def _averaged_strain(self, p, ph):
        """What the averages and the fit take of a particle's elastic volumetric strain: all of
        it, or a cut-off fluid's compression min(e, 0) alone: the expansion it keeps is pore
        space left unfilled, not strain, and averaged into its neighbours it over-filled the
        pores (smooth: max_saturation 1.82 in the permeameter; the cell average: 1.25 in
        filter_stone, its pressure_field_error 1.26 against 0.19 off)."""
        e = self.eps_v[p] - self.eps_vp[p]
        if ti.static(self.has_cutoff):
            if self.mat_cut[ph] == 1:
                e = ti.min(e, 0.0)
        return e

    @ti.func
    def _own_volume(self, ph):
        """1 where bbar leaves a particle's volume to its own velocity: a pore fluid (its
        pressure measure is the mixture continuity's) and a neo_hookean solid (J = det F; its
        lambda term takes the cell-rate strain, as the other methods put their average there)."""
        own = ti.cast(0, ti.i32)
        if ti.static(self.pore_mode):
            if self.pore_fluid[ph] == 1:
                own = 1
        if ti.static(self.has_hyper):
            if self.mat_model[ph] == NEO_HOOKEAN:
                own = 1
        return own

    @ti.func
    def _bbar(self, dt):
        """bbar, the energy-consistent cell average (B-bar, mean dilatation; Hughes 1980): the
        averaged volumetric measure is used the same way in the strain and in the force. Each
        particle's volumetric strain (and volume) grows by its cell's volume-weighted mean
        rate, Dbar_c = sum V trD / sum V over the cell it had when its rate was taken; its
        stress is then its own; the force takes, for the volumetric part, the cell's mean
        pressure pbar_c = sum V p / sum V over the cell it has for the next step's P2G. Then
        the pressure's work on the grid, sum_q V_q pbar_c trD_q = sum_c pbar_c V_c Dbar_c, is
        the rate of the particles' stored energy, sum_p V_p p_p Dbar_c, also when particles
        change cells. Fluids and elastoplastic phases blend in their own share b (rate and
        pressure alike, which keeps the identity)."""
        self._cell_sums(SUM_RATE)
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                c = self.al_c0[p]
                b = self.al_beta[ph]
                dbar = self.al_cell[ph, c[0], c[1], 0] / self.al_cell[ph, c[0], c[1], 1]
                rate = (1.0 - b) * dbar + b * self.al_trv[p]
                if self._own_volume(ph) == 0:
                    self.J[p] *= ti.exp(dt * rate)
                self.eps_v[p] += dt * rate
                self._stress(p, ph, self.tau[p], self.eps_v[p] - self.eps_vp[p], self.rate[p])
        self._cell_sums(SUM_PRESSURE)
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                c, xc = self._cell(self.x[p])
                pbar = self.al_cell[ph, c[0], c[1], 0] / self.al_cell[ph, c[0], c[1], 1]
                shift = (1.0 - self.al_beta[ph]) * (self.pressure[p] - pbar)
                self.sigma[p] += shift * ti.Matrix.identity(self.fp, 2)

    @ti.func
    def _smooth_strain(self, cell_others: ti.template()):
        """smoothed (docs/seepage.md, "Smoothed anti-locking"), per moving phase.
        A fluid stores a smoothed strain: each step a particle's elastic volumetric strain
        relaxes by lam toward the weighted least-squares linear fit of its 2 x 2-cell block
        (the blocks' offset alternating step by step), and its volume J with it, so that its
        density and its pressure stay one; its stress is then its own. The fit keeps a linear
        field (a fluid at rest under gravity) exactly, and, an orthogonal projection, it only
        lowers the strain energy; noise cannot freeze in the particles' history (one that
        crosses into another cell takes on its neighbours' strain in a few steps). lam =
        SMOOTH_RELAX min(1, |v| / (SMOOTH_MACH c)): a fluid at rest keeps the particle-scale
        pressures that hold irregular particles in equilibrium (with lam constant, a jittered
        column never settled). A solid's or an elastoplastic phase's own strain stays
        unchanged (stored, a linear-hat cantilever turned several times too soft in a
        prototype); its stress takes the cells' means carried cell -> node -> cell (a node the
        volume-weighted mean of its cells, a cell the mean of its four nodes, which averages a
        cell checkerboard away), blended with its own strain by the stabilising share.
        A fluid with the tension cut-off has its compression min(e, 0) fitted and relaxed: the
        expansion it keeps is pore space left unfilled, not strain (smoothed with the rest, it
        grew to 0.062 in the permeameter's stone and the pores over-filled to 1.82).
        `cell_others` (auto): a phase other than a fluid takes its cell's mean instead (al_cell,
        gathered by _anti_lock), as under cell_average."""
        ti.loop_config(serialize=self.serial_g)
        for I in ti.grouped(ti.ndrange(*self.al_fit.shape)):
            self.al_fit[I] = 0.0
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                c, xc = self._cell(self.x[p])
                V = self.vol0[p]
                e = self._averaged_strain(p, ph)
                d = (self.x[p] - xc) / self.h
                sums = ti.Vector(
                    [
                        V,
                        V * d[0],
                        V * d[1],
                        V * d[0] * d[0],
                        V * d[0] * d[1],
                        V * d[1] * d[1],
                        V * e,
                        V * e * d[0],
                        V * e * d[1],
                        1.0,
                    ]
                )
                for k in ti.static(range(10)):
                    self.al_fit[ph, c[0], c[1], k] += sums[k]
        ti.loop_config(serialize=self.serial_g)
        for ph, i, j in ti.ndrange(self.al_fit.shape[0], self.nx + 1, self.ny + 1):
            se = ti.cast(0.0, self.fp)
            sw = ti.cast(0.0, self.fp)
            for a_, b_ in ti.static(ti.ndrange(2, 2)):
                ci = i - 1 + a_
                cj = j - 1 + b_
                if 0 <= ci and ci < self.nx and 0 <= cj and cj < self.ny:
                    se += self.al_fit[ph, ci, cj, 6]
                    sw += self.al_fit[ph, ci, cj, 0]
            self.al_node[ph, i + PAD, j + PAD, 0] = se / sw if sw > 0 else 0.0
            self.al_node[ph, i + PAD, j + PAD, 1] = sw
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                c, xc = self._cell(self.x[p])
                if self.mat_model[ph] == FLUID:
                    fit = self._block_fit(ph, c, (self.x[p] - xc) / self.h, self.al_par[None])
                    lam = SMOOTH_RELAX * ti.min(
                        1.0, self.v[p].norm() / (SMOOTH_MACH * self.c_wave[ph])
                    )
                    de = lam * (self.eps_vp[p] + fit - self.eps_v[p])
                    if ti.static(self.has_cutoff):
                        if self.mat_cut[ph] == 1:
                            # the compression moves toward the fit; a particle that keeps
                            # unfilled pores fills them first, as when it is pressed
                            de = lam * (fit - ti.min(self.eps_v[p] - self.eps_vp[p], 0.0))
                    self.eps_v[p] += de
                    self.J[p] *= ti.exp(de)
                    self._stress(p, ph, self.tau[p], self.eps_v[p] - self.eps_vp[p], self.rate[p])
                else:
                    e_avg = ti.cast(0.0, self.fp)
                    if ti.static(cell_others):
                        e_avg = self.al_cell[ph, c[0], c[1], 0] / self.al_cell[ph, c[0], c[1], 1]
                    else:
                        for a_, b_ in ti.static(ti.ndrange(2, 2)):
                            e_avg += 0.25 * self.al_node[ph, c[0] + a_ + PAD, c[1] + b_ + PAD, 0]
                    self._anti_locked_stress(p, ph, e_avg)
        ti.loop_config(serialize=True)
        for _ in range(1):
            self.al_par[None] = 1 - self.al_par[None]

    @ti.func
    def _block_fit(self, ph, c, d, off):
        """The weighted least-squares linear fit of the phase's strain over the particles of
        the 2 x 2-cell block holding cell c (blocks start at cells of parity `off`, which
        alternates step by step; cells outside the domain hold none), at offset d (in cells)
        from c's centre. Per step it is an orthogonal projection in the volume-weighted inner
        product, so relaxing toward it only lowers the strain energy."""
        of = ti.Vector([ti.floor((c[0] - off) / 2.0), ti.floor((c[1] - off) / 2.0)])
        o = ti.cast(of, ti.i32) * 2 + off
        S = ti.Vector([0.0] * 10, self.fp)
        for a_, b_ in ti.static(ti.ndrange(2, 2)):
            ci = o[0] + a_
            cj = o[1] + b_
            if 0 <= ci and ci < self.nx and 0 <= cj and cj < self.ny:
                T = ti.Vector([self.al_fit[ph, ci, cj, k] for k in ti.static(range(10))])
                ox = ti.cast(ci - c[0], self.fp)
                oy = ti.cast(cj - c[1], self.fp)
                S[0] += T[0]
                S[1] += T[1] + ox * T[0]
                S[2] += T[2] + oy * T[0]
                S[3] += T[3] + 2.0 * ox * T[1] + ox * ox * T[0]
                S[4] += T[4] + ox * T[2] + oy * T[1] + ox * oy * T[0]
                S[5] += T[5] + 2.0 * oy * T[2] + oy * oy * T[0]
                S[6] += T[6]
                S[7] += T[7] + ox * T[6]
                S[8] += T[8] + oy * T[6]
                S[9] += T[9]
        return self._fit_at(S, d)

    @ti.func
    def _fit_at(self, S, d):
        """The fit from its sums S (al_fit's order) at offset d: the weighted mean plus the
        least-squares gradient about the weighted centre (a 1e-3 ridge keeps particles in a
        line from a wild slope; with fewer than three particles, the mean alone)."""
        w = S[0]
        em = S[6] / w
        m = ti.Vector([S[1] / w, S[2] / w])
        cxx = S[3] / w - m[0] * m[0]
        cxy = S[4] / w - m[0] * m[1]
        cyy = S[5] / w - m[1] * m[1]
        cex = S[7] / w - em * m[0]
        cey = S[8] / w - em * m[1]
        out = em
        if S[9] > 2.5:
            eps = 1e-3
            det = (cxx + eps) * (cyy + eps) - cxy * cxy
            gx = ((cyy + eps) * cex - cxy * cey) / det
            gy = ((cxx + eps) * cey - cxy * cex) / det
            out = em + gx * (d[0] - m[0]) + gy * (d[1] - m[1])
        return out

    @ti.func
    def _anti_locked_stress(self, p, ph, e_avg):
        """The stress from the averaged elastic volumetric strain, blended with the particle's
        own share b (the stabilisation) for fluids and elastoplastic phases."""
        b = self.al_beta[ph]
        e = (1.0 - b) * e_avg + b * (self.eps_v[p] - self.eps_vp[p])
        self._stress(p, ph, self.tau[p], e, self.rate[p])

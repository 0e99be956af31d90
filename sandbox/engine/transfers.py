"""Transfers between particles and grid (docs/theory/two-phase-mpm.md): clearing the grid, P2G
(mass, momentum, the stress's force), the grid update of a single phase (several phases:
interaction/drag.py), G2P (PIC, FLIP blend, APIC; USL updates the stress there) and MUSL's
remap (the momentum mapped back, the velocities remapped, the strain rate from them)."""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import taichi as ti

from sandbox.engine.grid import PAD


class Transfers:
    """P2G, the grid update and G2P (a mixin of Simulation)."""

    @ti.func
    def _clear_grid(self, scheme: ti.template()):
        ti.loop_config(serialize=self.serial_g)
        for I in ti.grouped(ti.ndrange(*self.gm.shape)):
            self.gm[I] = 0.0
            self.gp[I] = ti.Vector.zero(self.fp, 2)
            if ti.static(not self.fold_force):
                self.gf[I] = ti.Vector.zero(self.fp, 2)
        if ti.static(self.multiphase):
            ti.loop_config(serialize=self.serial_g)
            for I in ti.grouped(ti.ndrange(*self.gm.shape)):
                self.gvol[I] = 0.0
                self.gdrag[I] = ti.Vector.zero(self.fp, 2)
            ti.loop_config(serialize=self.serial_g)
            for I in ti.grouped(ti.ndrange(*self.gpf.shape)):
                self.gpf[I] = ti.Vector.zero(self.fp, 2)
            ti.loop_config(serialize=self.serial_g)
            for I in ti.grouped(ti.ndrange(*self.gdfac.shape)):
                self.gdfac[I] = 0.0
            if ti.static(self.pore_mode):
                for I in ti.grouped(ti.ndrange(*self.gfs.shape)):
                    self.gfs[I] = ti.Vector.zero(self.fp, 2)
            if ti.static(self._cell_phi(scheme)):
                for I in ti.grouped(ti.ndrange(*self.cvol.shape)):
                    self.cvol[I] = 0.0
                    self.cmom[I] = ti.Vector.zero(self.fp, 2)

    @ti.func
    def _p2g(self, dt, scheme: ti.template()):
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            if self.active[p] == 1:
                ph = self.pid[p]
                xp = self.x[p]
                base, w, dw = self._stencil(xp)
                mp = self.mass[p]
                vol = self.vol0[p] * self.J[p]
                svol = vol  # the volume the stress acts over
                pvol = vol  # the volume the particle occupies (volume fractions)
                if ti.static(self.has_porous):
                    n0 = self.phase_porosity[ph]
                    if n0 > 0:  # a skeleton: effective stress over the mixture volume, and
                        svol = vol / (1.0 - n0)  # its grains (incompressible) keep their volume
                        pvol = self.vol0[p]
                vp = self.v[p]
                stress = self.sigma[p]
                for a, b in ti.static(ti.ndrange(self.ns, self.ns)):
                    node, N, gradN = self._weight(base, w, dw, a, b)
                    mom = vp
                    if ti.static(self.transfer == "apic"):
                        dpos = (ti.cast(node - PAD, self.fp)) * self.h - xp
                        mom = vp + self.C[p] @ dpos
                    force = -svol * (stress @ gradN)
                    if ti.static(self.pore_mode):
                        if self.pore_fluid[ph] == 1:  # shared with the skeleton: _pore_forces
                            self.gfs[ph, node[0], node[1]] += force
                            force = ti.Vector.zero(self.fp, 2)
                    if ti.static(self.has_surcharge):
                        force += N * self.ftrac[p] * self.load_scale[ph]
                    self.gm[ph, node[0], node[1]] += N * mp
                    if ti.static(self.fold_force):
                        self.gp[ph, node[0], node[1]] += N * mp * mom + dt * force
                    else:
                        self.gp[ph, node[0], node[1]] += N * mp * mom
                        self.gf[ph, node[0], node[1]] += force
                    if ti.static(self.multiphase):
                        self.gvol[ph, node[0], node[1]] += N * pvol
                if ti.static(self.multiphase and self._cell_phi(scheme)):
                    c, xc = self._cell(xp)
                    self.cvol[ph, c[0], c[1]] += pvol
                    self.cmom[ph, c[0], c[1]] += (xp - xc) * pvol

    @ti.func
    def _grid_update(self, dt, scheme: ti.template()):
        if ti.static(self.multiphase):
            self._grid_update_multi(dt, scheme)
        else:
            self._grid_update_single(dt)

    @ti.func
    def _grid_update_single(self, dt):
        decay = ti.exp(-self.damping[None] * dt)
        ti.loop_config(serialize=self.serial_g)
        for ph, i, j in ti.ndrange(*self.gm.shape):
            m = self.gm[ph, i, j]
            v_old = ti.Vector.zero(self.fp, 2)
            v_new = ti.Vector.zero(self.fp, 2)
            if m > 0 and self.fixed[ph] == 0:
                if ti.static(self.fold_force):  # gp holds m v + dt f (no FLIP: no v^n)
                    v_new = self.gp[ph, i, j] / m
                else:
                    v_old = self.gp[ph, i, j] / m
                    v_new = v_old + dt * self.gf[ph, i, j] / m
                if ti.static(self.has_gravity):
                    v_new += dt * self.gravity[None]
                v_new = v_new * decay
                v_new = self._walls(ph, i, j, v_new, v_new, False)
            self.gv[ph, i, j] = v_new
            self.gw[ph, i, j] = v_old

    @ti.func
    def _g2p_velocity(self, dt, al: ti.template()):
        """New particle velocities (PIC / FLIP blend / APIC); USL also moves and updates stress."""
        r = self.flip_ratio[None]
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                xp = self.x[p]
                base, w, dw = self._stencil(xp)
                v_pic = ti.Vector.zero(self.fp, 2)
                dv = ti.Vector.zero(self.fp, 2)
                L = ti.Matrix.zero(self.fp, 2, 2)
                for a, b in ti.static(ti.ndrange(self.ns, self.ns)):
                    node, N, gradN = self._weight(base, w, dw, a, b)
                    vi = self.gv[ph, node[0], node[1]]
                    v_pic += N * vi
                    dv += N * (vi - self.gw[ph, node[0], node[1]])
                    L += vi.outer_product(gradN)
                if ti.static(self.transfer == "flip"):
                    self.v[p] = r * (self.v[p] + dv) + (1.0 - r) * v_pic
                else:
                    self.v[p] = v_pic
                if ti.static(self.transfer == "apic"):
                    self.C[p] = L
                if ti.static(self.update == "usl"):
                    trv = L[0, 0] + L[1, 1]
                    if ti.static(self.pore_mode):
                        if self.pore_fluid[ph] == 1:
                            trv = self._pore_rate(ph, base, w, dw, self.gv)
                    self._constitutive(p, ph, L, dt, trv, al)
                    self._move(p, ph, xp + dt * v_pic)

    @ti.func
    def _p2g_momentum(self):
        """MUSL: map the updated particle momentum back to the grid."""
        ti.loop_config(serialize=self.serial_g)
        for I in ti.grouped(ti.ndrange(*self.gp.shape)):
            self.gp[I] = ti.Vector.zero(self.fp, 2)
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                xp = self.x[p]
                base, w, dw = self._stencil(xp)
                mp = self.mass[p]
                for a, b in ti.static(ti.ndrange(self.ns, self.ns)):
                    node, N = self._node_N(base, w, a, b)
                    mom = self.v[p]
                    if ti.static(self.transfer == "apic"):
                        dpos = (ti.cast(node - PAD, self.fp)) * self.h - xp
                        mom += self.C[p] @ dpos
                    self.gp[ph, node[0], node[1]] += N * mp * mom

    @ti.func
    def _grid_remap(self):
        ti.loop_config(serialize=self.serial_g)
        for ph, i, j in ti.ndrange(*self.gm.shape):
            m = self.gm[ph, i, j]
            v = ti.Vector.zero(self.fp, 2)
            if m > 0 and self.fixed[ph] == 0:
                v = self._walls(ph, i, j, self.gp[ph, i, j] / m, self.gv[ph, i, j], True)
            self.gw[ph, i, j] = v

    @ti.func
    def _g2p_musl(self, dt, al: ti.template()):
        """MUSL: strain rate from the remapped velocities, positions from v^{n+1}."""
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                xp = self.x[p]
                base, w, dw = self._stencil(xp)
                L = ti.Matrix.zero(self.fp, 2, 2)
                vx = ti.Vector.zero(self.fp, 2)
                for a, b in ti.static(ti.ndrange(self.ns, self.ns)):
                    node, N, gradN = self._weight(base, w, dw, a, b)
                    L += self.gw[ph, node[0], node[1]].outer_product(gradN)
                    vx += N * self.gv[ph, node[0], node[1]]
                trv = L[0, 0] + L[1, 1]
                if ti.static(self.pore_mode):
                    if self.pore_fluid[ph] == 1:
                        trv = self._pore_rate(ph, base, w, dw, self.gw)
                self._constitutive(p, ph, L, dt, trv, al)
                self._move(p, ph, xp + dt * vx)

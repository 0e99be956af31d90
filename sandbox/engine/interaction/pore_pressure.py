"""Pore pressure (docs/seepage.md): a fluid in a skeleton's pores shares its stress force with
the skeleton by the nodal porosity, follows the mixture continuity for its pressure, may have
its pressure smoothed through the nodes, is tied to its skeleton under a closed loaded top, and
sets the pair's wave speed (the fast Biot wave) for the CFL step."""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import taichi as ti

from sandbox.engine.grid import N_MIN
from sandbox.engine.materials import biot_fast_wave_speed


class PorePressure:
    """The pore pressure's Taichi functions and wave speeds (a mixin of Simulation)."""

    @ti.func
    def _pore_forces(self):
        """Nodal porosity n = 1 - sum of the porous phases' fractions, and the split of a pore
        fluid's stress force F = -sum V_p sigma_p grad N (V_p its mixture volume): n F on the
        fluid (the weak form of -n grad p), the rest (1 - n) F on the skeletons in proportion
        to their fractions. Fluid and skeleton together take F: action equals reaction."""
        ti.loop_config(serialize=self.serial_g)
        for i, j in ti.ndrange(*self.node_int.shape):
            solid = ti.cast(0.0, self.fp)
            for s in ti.static(self.porous_ids):
                solid += self._phi(s, i, j)
            n = ti.min(ti.max(1.0 - solid, N_MIN), 1.0)
            self.gn[i, j] = n
            for f in ti.static(self.pore_fluid_ids):
                F = self.gfs[f, i, j]
                self.gf[f, i, j] += n * F
                if solid > 0:
                    for s in ti.static(self.porous_ids):
                        if self.fixed[s] == 0:
                            self.gf[s, i, j] += ((1.0 - n) * self._phi(s, i, j) / solid) * F

    @ti.func
    def _pore_smooth(self):
        """A pore fluid's pressure measure, after its update, set to its nodal average weighted
        by the fluid's own volume (its mass: the mixture volume would overweight the fluid in
        the pores, and water then sank into a stone and over-filled it), interpolated back
        (interaction.pore_pressure_smoothing): without it, rows of fluid particles that cross cells while the fluid moves through a moving skeleton jump
        in pressure (in the consolidation scene the pressure within one cell row scattered by
        0.6 p0). Only the volumetric part changes; a viscous part stays per particle."""
        ti.loop_config(serialize=self.serial_g)
        for I in ti.grouped(ti.ndrange(*self.al_node.shape)):
            self.al_node[I] = 0.0
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.pore_fluid[ph] == 1:
                self._scatter(ph, self.x[p], self.eps_v[p], self.mass[p])
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.pore_fluid[ph] == 1:
                eps = self._gather(ph, self.x[p])
                p_new = -self.mat_K[ph] * (eps - self.eps_vp[p])
                if ti.static(self.has_cutoff):
                    if self.mat_cut[ph] == 1:  # no tension; the measure keeps its expansion
                        p_new = self._no_tension(p, ph, p_new)
                self.sigma[p] -= (p_new - self.pressure[p]) * ti.Matrix.identity(self.fp, 2)
                self.pressure[p] = p_new
                self.eps_v[p] = eps

    @ti.func
    def _n_at(self, base, w):
        """The nodal porosity interpolated to a point."""
        n = ti.cast(0.0, self.fp)
        for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
            node, N = self._node_N(base, w, a_, b_)
            n += N * self.gn[node[0], node[1]]
        return n

    @ti.func
    def _pore_rate(self, ph, base, w, dw, vel: ti.template()):
        """A pore fluid's volumetric rate for its pressure: the mixture continuity
        [div(n v_f) + sum_s div(phi_s v_s)] / n at the particle, the divergences taken from the
        nodal products (exactly the transpose of the n-weighted force above)."""
        flux = ti.cast(0.0, self.fp)
        n_p = ti.cast(0.0, self.fp)
        for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
            node, N, gradN = self._weight(base, w, dw, a_, b_)
            n = self.gn[node[0], node[1]]
            q = n * vel[ph, node[0], node[1]]
            for s in ti.static(self.porous_ids):
                q += self._phi(s, node[0], node[1]) * vel[s, node[0], node[1]]
            flux += q.dot(gradN)
            n_p += N * n
        return flux / ti.max(n_p, N_MIN)

    @ti.func
    def _closed_top_tie(self, ms, vs_in):
        """At a node of a closed top under a surcharge: the skeletons' and pore fluids' vertical
        velocities set to their mass-weighted mean (momentum kept), as an impermeable loading
        plate holds them: no water passes it. Without it the slip wall held the pore water while
        the surcharge pushed the skeleton down beneath it: the wall took the water's share n p of
        the pressure, the load balanced p0 = sigma' + (1 - n) p, and the column settled at
        p = 1.60 p0 (that balance: 1.62 p0) instead of Skempton's B p0 = 0.98 p0
        (docs/seepage.md)."""
        vs = vs_in
        M = ti.cast(0.0, self.fp)
        Py = ti.cast(0.0, self.fp)
        for k in ti.static(self.tie_ids):
            M += ms[k]
            Py += ms[k] * vs[k, 1]
        if M > 0:
            for k in ti.static(self.tie_ids):
                if ms[k] > 0:
                    vs[k, 1] = Py / M
        return vs

    def _pore_wave_speeds(self):
        """A moving skeleton with a pore fluid carries the fluid's stiffness too: both phases'
        speed for the CFL step is the fast (Biot) wave of the coupled pair without drag (the
        high-frequency bound: drag only slows it towards the undrained speed), at least the
        undrained mixture's and the skeleton's alone (docs/seepage.md, "The time step");
        M_s = K + 4 G / 3."""
        for s in self.porous_ids:
            ph = self.scenario.phases[s]
            if ph.fixed:
                continue
            n, mat = ph.porosity, ph.material
            Ms = mat.bulk_modulus + 4.0 * mat.shear_modulus / 3.0
            for f in self.pore_fluid_ids:
                fm = self.scenario.phases[f].material
                fast = biot_fast_wave_speed(Ms, mat.density, n, fm.bulk_modulus, fm.density)
                self.wave_speeds[s] = max(self.wave_speeds[s], fast)
                self.wave_speeds[f] = max(self.wave_speeds[f], fast)

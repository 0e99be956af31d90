"""The volume constraint (docs/theory/seepage.md#the-volume-constraint): where the phases' fractions
over-fill a node, a penalty pressure pushes each phase down the gradient of the others' partial
pressures, as an exchange whose nodal forces sum to zero."""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import taichi as ti


class Constraint:
    """The volume constraint's Taichi function (a mixin of Simulation)."""

    @ti.func
    def _constraint(self):
        """Volume constraint (docs/theory/seepage.md#the-volume-constraint) as an exchange between
        the phases that over-fill. The penalty pressure p_c = K_c max(0, s - 1) on the nodal
        saturation s = sum phi is split into the phases' partial pressures p_c^q = p_c phi^q / s
        (they sum to p_c). Each phase is pushed down the gradient of the others' partial pressures,
        one-sided over its own particles, c_I = -V_p N_I(x_p) grad p_c^q(x_p), grad p_c^q(x_p) =
        sum_J p_c,J^q grad N_J(x_p); then, as for the particle-based drag, the equilibrium
        correction: half of c goes to the particle's phase and minus half to q, so the pair's nodal
        forces sum to exactly zero at every node (in the continuum the force on alpha from beta is
        (p_c / 2s)(phi^beta grad phi^alpha - phi^alpha grad phi^beta): away from beta). The exchange
        acts at the nodes where both phases have more than 1% of a full node's mass (as the
        particle-based drag: a share sent to a node without mass would be lost). While it acts the
        mixture's momentum is kept to round-off; a fixed phase's particles take part in the sums and
        its share is a reaction (its velocity stays 0), so with a fixed phase only the whole,
        reaction included, keeps its momentum. V_p is the volume a particle fills (a skeleton's
        grains: V0). A pore fluid (pore_mode) takes no part: its fraction is n times its own mixture
        fraction, so it over-fills the pores only where it is itself compressed, and its own
        pressure resists that (a penalty there, stiffer than the fluid, drove a spurious pressure
        mode in a prototype)."""
        P = ti.static(self.nphase)
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            ph = self.pid[p]
            skip = False
            if ti.static(self.pore_mode):
                skip = self.pore_fluid[ph] == 1
            if self.active[p] == 1 and not skip:
                xp = self.x[p]
                base, w, dw = self._stencil(xp)
                grads = ti.Matrix.zero(self.fp, P, 2)  # grad of each phase's partial pressure
                acts = False
                for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
                    node = self._node(base, a_, b_)
                    sat = ti.cast(0.0, self.fp)
                    for q in ti.static(range(P)):
                        if ti.static(q not in self.pore_fluid_ids):
                            sat += self._phi(q, node[0], node[1])
                    if sat > 1.0:
                        acts = True
                        gradN = self._grad_N(w, dw, a_, b_)
                        share = self.kc[None] * (sat - 1.0) / sat
                        for q in ti.static(range(P)):
                            if ti.static(q not in self.pore_fluid_ids):
                                g = share * self._phi(q, node[0], node[1]) * gradN
                                for d in ti.static(range(2)):
                                    grads[q, d] += g[d]
                if acts:
                    vol = self.vol0[p] * self.J[p]
                    if ti.static(self.has_porous):
                        if self.phase_porosity[ph] > 0:  # a skeleton's grains keep their volume
                            vol = self.vol0[p]
                    for q in ti.static(range(P)):
                        if ti.static(q not in self.pore_fluid_ids):
                            if q != ph:
                                g = ti.Vector([grads[q, 0], grads[q, 1]])
                                for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
                                    node = self._node(base, a_, b_)
                                    # only where both can take their share (as the drag)
                                    if (
                                        self.gm[ph, node[0], node[1]] > self.m_min[ph]
                                        and self.gm[q, node[0], node[1]] > self.m_min[q]
                                    ):
                                        c = (-0.5 * vol * w[a_, 0] * w[b_, 1]) * g
                                        self.gf[ph, node[0], node[1]] += c
                                        self.gf[q, node[0], node[1]] -= c

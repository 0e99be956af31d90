"""Volume fractions (docs/theory/fractions-and-drag.md#volume-fractions): a phase's smooth volume
fraction at a node, phi = sum N V_p / integral of N (a pore fluid's a share of the pore space), and
at a point, from the nodal field or the cell-wise linear reconstruction (the particle SVF
schemes')."""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import taichi as ti

from sandbox.engine import interaction as ia
from sandbox.methods import drag


class VolumeFractions:
    """The volume fractions' Taichi functions (a mixin of Simulation)."""

    @ti.func
    def _phi(self, ph, i, j):
        """Smooth volume fraction of phase ph at node (i, j) (docs/theory/fractions-and-drag.md#volume-fractions)."""
        vint = self.node_int[i, j]
        phi = ti.cast(0.0, self.fp)
        if vint > 0:
            phi = self.gvol[ph, i, j] / vint
        if ti.static(self.pore_mode):
            if self.pore_fluid[ph] == 1:  # a pore fluid fills (a share of) the pore space
                phi *= self.gn[i, j]
        return phi

    @ti.func
    def _phi_at(self, b, xp, base, w, cell: ti.template()):
        """phi of phase b at a point: from the nodal field, or (cell) the cell-wise linear
        reconstruction phi_0 + grad phi . (x - x_c)
        (docs/theory/fractions-and-drag.md#volume-fractions)."""
        phi = ti.cast(0.0, self.fp)
        if ti.static(cell):
            c, xc = self._cell(xp)
            h2 = self.h * self.h
            grad = (12.0 / (h2 * h2)) * self.cmom[b, c[0], c[1]]
            phi = self.cvol[b, c[0], c[1]] / h2 + grad.dot(xp - xc)
            if ti.static(self.pore_mode):
                if self.pore_fluid[b] == 1:
                    phi *= self._n_at(base, w)
        else:
            for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
                node, N = self._node_N(base, w, a_, b_)
                phi += N * self._phi(b, node[0], node[1])
        return phi

    def _cell_phi(self, code: int) -> bool:
        """Whether a scheme's step variant gathers the cell-wise reconstruction: only the
        particle SVF schemes that read it (svf_capped by default; compile-time, like the
        scheme itself)."""
        s = drag.of(code)
        return s.particle and s.svf and self.phi_at_particle(s.name) == "cell_linear"

    def phi_at_particle(self, scheme: str) -> str:
        """How `scheme` evaluates phi^b(x_p): interaction.phi_at_particle, else the scheme's
        default (cell_linear for svf_capped, nodal otherwise)."""
        return ia.phi_at_particle(scheme, self.phi_mode)

"""The stencil (docs/theory/two-phase-mpm.md#shape-functions): for a point, each node its weights
touch, with the node's grid index, its shape function N and grad N, written once (`_weight`,
`_node_N`); the cell that holds a point; and a per-particle scalar projected through the nodes and
back (`_scatter`, `_gather`: jbar and the pore-pressure smoothing). The 1-D weights themselves are
shapes.py's."""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import taichi as ti

from sandbox.engine.grid import PAD


class Stencil:
    """The stencil's Taichi functions (a mixin of Simulation: they read its fields and flags)."""

    @ti.func
    def _node(self, base, a, b):
        return base + ti.Vector([a, b]) + PAD

    @ti.func
    def _grad_N(self, w, dw, a: ti.template(), b: ti.template()):
        """grad N of the stencil's node (a, b): the product rule on the 1-D weights."""
        return ti.Vector([dw[a, 0] * w[b, 1], w[a, 0] * dw[b, 1]])

    @ti.func
    def _node_N(self, base, w, a: ti.template(), b: ti.template()):
        """The stencil's node (a, b) of a point: its grid index and N (shapes.py's weights w),
        the one place N is written."""
        return self._node(base, a, b), w[a, 0] * w[b, 1]

    @ti.func
    def _weight(self, base, w, dw, a: ti.template(), b: ti.template()):
        """The stencil's node (a, b) of a point: its grid index, N and grad N (shapes.py's
        weights w and their derivatives dw)."""
        node, N = self._node_N(base, w, a, b)
        return node, N, self._grad_N(w, dw, a, b)

    @ti.func
    def _cell(self, xp):
        """The cell holding a point, and its centre."""
        c = ti.min(
            ti.max(ti.cast(ti.floor(xp / self.h), ti.i32), 0), ti.Vector([self.nx - 1, self.ny - 1])
        )
        return c, (ti.cast(c, self.fp) + 0.5) * self.h

    @ti.func
    def _scatter(self, ph, xp, value, weight):
        """One particle's share of a nodal projection: al_node[ph, I] += N_I (w v, w)."""
        base, w, dw = self._stencil(xp)
        for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
            node, N = self._node_N(base, w, a_, b_)
            self.al_node[ph, node[0], node[1], 0] += N * weight * value
            self.al_node[ph, node[0], node[1], 1] += N * weight

    @ti.func
    def _gather(self, ph, xp):
        """The projection back at a point: sum_I N_I (sum N w v / sum N w)_I."""
        base, w, dw = self._stencil(xp)
        v = ti.cast(0.0, self.fp)
        for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
            node, N = self._node_N(base, w, a_, b_)
            wv = self.al_node[ph, node[0], node[1], 1]
            if wv > 0:
                v += N * self.al_node[ph, node[0], node[1], 0] / wv
        return v

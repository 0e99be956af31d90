"""The sides of the box (model.wall_kind;
docs/theory/two-phase-mpm.md#one-step-transfers-and-update-order): the walls on the nodal velocities
(one function, `_walls`, for the grid update and for MUSL's remap), and a particle that crosses a
side (`_move`: a closed side holds it, an open one lets it go)."""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import taichi as ti

from sandbox.engine.grid import PAD, WALL


class Boundaries:
    """The walls and the particles at the sides (a mixin of Simulation)."""

    @ti.func
    def _walls(self, ph, i, j, v, v_new, decided: ti.template()):
        """The walls on phase ph's velocity v at node (i, j), on or beyond a side of the box:
        no_slip zeroes it; slip zeroes its normal component where it points into the wall
        (decided False: the grid update, which passes v as v_new too), or, for MUSL's remapped
        velocity (decided True), exactly where the grid update zeroed v_new's, v^{n+1}: a slip
        side holds the normal component where it held v^{n+1}'s and leaves it free where the
        node was let go. (Deciding afresh on the remapped velocity could hold a node in the
        strain rate that the positions let go, or the reverse, and with FLIP that mismatch fed
        energy into every bounce: a block dropped on a slip floor rose higher each time; a block
        hitting a wall at half its wave speed came back with 32% more energy than it had.)
        An open side (open to every phase) does nothing. A side that treats every phase alike
        compiles its one kind; one that does not picks the phase's kind (_pinned)."""
        for s in ti.static(range(4)):
            if ti.static(not self.side_open[s]):
                axis = ti.static(self._sides[s][0])
                outward = ti.static(self._sides[s][2])
                if self._on_side(s, i, j):
                    if self._pinned(s, ph):
                        v = ti.Vector.zero(self.fp, 2)
                    else:
                        held = v[axis] * outward > 0  # slip: no flow into the wall
                        if ti.static(decided):
                            held = v_new[axis] == 0.0
                        if held:
                            v[axis] = 0.0
        return v

    @ti.func
    def _pinned(self, s: ti.template(), ph):
        """Whether side s is no_slip for phase ph (compile-time where the side treats every
        phase alike)."""
        # (a Taichi variable: one set from Python constants under ti.static alone keeps False)
        pinned = ti.cast(0, ti.i32)
        kinds = ti.static(self.walls[s])
        if ti.static(len(set(kinds)) == 1):
            if ti.static(kinds[0] == WALL["no_slip"]):
                pinned = 1
        else:
            for k in ti.static(range(self.nphase)):
                if ti.static(kinds[k] == WALL["no_slip"]):
                    if ph == k:
                        pinned = 1
        return pinned == 1

    @ti.func
    def _on_side(self, s: ti.template(), i, j):
        """Whether grid node (i, j) (ghost-padded indices) lies on or beyond side s."""
        on = False
        if ti.static(s == 0):
            on = i - PAD <= 0
        if ti.static(s == 1):
            on = i - PAD >= self.nx
        if ti.static(s == 2):
            on = j - PAD <= 0
        if ti.static(s == 3):
            on = j - PAD >= self.ny
        return on

    @ti.func
    def _move(self, p, ph, xn):
        """New position; a closed side holds the particle (counted), an open one lets it go."""
        gone = False
        xq = ti.Vector([xn[0], xn[1]])
        for s in ti.static(range(4)):
            axis = ti.static(self._sides[s][0])
            edge = ti.static(self._sides[s][1])
            past = False
            if ti.static(s % 2 == 0):
                past = xq[axis] < edge
            else:
                past = xq[axis] > edge
            if past:
                if ti.static(self.side_open[s]):
                    # it goes once no node on or inside the side can see it: until then it
                    # still fills its share of the edge node's support, as the fluid beyond an
                    # outlet does (deleted at the side, it left the edge node half empty)
                    beyond = edge - xq[axis] if ti.static(s % 2 == 0) else xq[axis] - edge
                    if beyond >= self._reach * self.h:
                        gone = True
                else:
                    xq[axis] = edge
                    ti.atomic_add(self.clamped[ph], 1)
        if gone:
            self.active[p] = 0
            m = self.mass[p]
            ti.atomic_add(self.outflow[ph, 0], m)
            ti.atomic_add(self.outflow[ph, 1], m * self.v[p][0])
            ti.atomic_add(self.outflow[ph, 2], m * self.v[p][1])
        self.x[p] = xq

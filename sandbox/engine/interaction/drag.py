"""Drag between phases (docs/theory/fractions-and-drag.md#the-six-schemes; the schemes are declared
in sandbox/methods/drag/): the pairs' tables, the grid update of several phases, where a node-based
scheme's drag is integrated with the step's forces (exponential Euler for a pair, backward Euler for
more), and the one-sided particle sums of the particle-based schemes with their explicit rate."""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import numpy as np
import taichi as ti

from sandbox.engine import interaction as ia
from sandbox.engine.grid import PAD
from sandbox.methods import drag

# a node-based scheme's factor (a plain function) -> its ti.func: one per function a process,
# so that every Simulation shares the compiled variant
_TI_FACTORS: dict = {}
S_MIN = 0.05  # the smallest saturation k_r = S^3 uses (1/S^2 at most 400)
MASS_FLOOR = 0.01  # a node holds a phase from this share of a cell full of it


@ti.func
def _phi1(x):
    """(1 - e^-x) / x, by its series where x is small (the quotient cancels there)."""
    r = 1.0 - x * (0.5 - x * (1.0 / 6.0 - x / 24.0))
    if x > 1e-4:
        r = (1.0 - ti.exp(-x)) / x
    return r


class Drag:
    """The drag's set-up and Taichi functions (a mixin of Simulation)."""

    def _load_interaction(self):
        scn = self.scenario
        lp = 0.5 / scn.numerics.particles_per_cell
        # an open side is no wall: the domain goes on beyond it (particles leave it only once
        # their support has left the box, _move), so its nodes' integrals are whole there
        op = self.side_open
        ix = ia.node_integrals_1d(self.shape, self.nx, self.h, lp, PAD, op[0], op[1])
        iy = ia.node_integrals_1d(self.shape, self.ny, self.h, lp, PAD, op[2], op[3])
        table = np.full((self.nphase, self.nphase), -1, dtype=np.int32)
        for k, (a, b) in enumerate(self.pairs):
            table[a, b] = table[b, a] = k
        m_min = [
            MASS_FLOOR * ph.material.density * (1.0 - ph.porosity) * self.h**2 for ph in scn.phases
        ]
        kc = scn.interaction.constraint_modulus
        kc = (
            kc
            if kc is not None
            else max([ph.material.bulk_modulus for ph in scn.phases if not ph.fixed] or [1.0])
        )
        self._init_pairs(
            np.outer(ix, iy).astype(self.np_fp),
            table,
            np.array(self.pairs, dtype=np.int32).reshape(-1, 2),
            np.array(m_min, dtype=self.np_fp),
            kc,
        )
        self._set_mu(ia.drag_coefficients(scn, self.scheme))

    @ti.kernel
    def _init_pairs(
        self,
        node_int: ti.types.ndarray(),
        pair_of: ti.types.ndarray(),
        pairs: ti.types.ndarray(),
        m_min: ti.types.ndarray(),
        kc: ti.f64,
    ):
        """The interaction's tables in one kernel (_load_interaction)."""
        for i, j in ti.ndrange(node_int.shape[0], node_int.shape[1]):
            self.node_int[i, j] = node_int[i, j]
        for a, b in ti.ndrange(pair_of.shape[0], pair_of.shape[1]):
            self.pair_of[a, b] = pair_of[a, b]
        for k in range(pairs.shape[0]):
            self.pair_a[k] = pairs[k, 0]
            self.pair_b[k] = pairs[k, 1]
        for i in range(m_min.shape[0]):
            self.m_min[i] = m_min[i]
        self.kc[None] = ti.cast(kc, self.fp)

    def _set_mu(self, mus):
        self.mu_values = np.asarray(mus, dtype=float)
        self._write_coefficients()

    @ti.func
    def _grid_update_multi(self, dt, scheme: ti.template()):
        """Per node: velocities without drag, the interaction
        (docs/theory/fractions-and-drag.md#integrating-the-exchange), walls, fixed phases.

        Particle-based schemes arrive as forces (one-sided sums with the equilibrium correction);
        node-based ones are integrated together with the step's forces
        (docs/theory/fractions-and-drag.md#integrating-the-exchange): unconditionally stable, the
        momentum kept, and the steady state a / lambda (Darcy's velocity) kept at any x = lambda
        dt."""
        decay = ti.exp(-self.damping[None] * dt)
        P = ti.static(self.nphase)
        ti.loop_config(serialize=self.serial_g)
        for i, j in ti.ndrange(*self.node_int.shape):
            ms = ti.Vector.zero(self.fp, P)
            vo = ti.Matrix.zero(self.fp, P, 2)
            vs = ti.Matrix.zero(self.fp, P, 2)
            if ti.static(drag.of(scheme).particle):
                for k in ti.static(range(len(self.pairs))):
                    a, b = ti.static(self.pairs[k])
                    # equilibrium correction: the pair's forces then sum to zero. A node where one
                    # phase has (almost) no mass cannot take its share: the pair acts there not at
                    # all (below 1% of a full node's mass its explicit drag rate D / m explodes)
                    if self.gm[a, i, j] > self.m_min[a] and self.gm[b, i, j] > self.m_min[b]:
                        f0 = self.gpf[k, 0, i, j]
                        f1 = self.gpf[k, 1, i, j]
                        corr = -0.5 * (f0 + f1)
                        self.gdrag[a, i, j] += f0 + corr
                        self.gdrag[b, i, j] += f1 + corr
            for ph in ti.static(range(P)):
                m = self.gm[ph, i, j]
                ms[ph] = m
                if m > 0 and self.fixed[ph] == 0:
                    v_old = self.gp[ph, i, j] / m
                    v_st = v_old + dt * (self.gf[ph, i, j] + self.gdrag[ph, i, j]) / m
                    if ti.static(self.has_gravity):
                        v_st += dt * self.gravity[None]
                    for d in ti.static(range(2)):
                        vo[ph, d] = v_old[d]
                        vs[ph, d] = v_st[d]
            if ti.static(drag.of(scheme).node):
                if ti.static(P == 2):
                    vs = self._exchange_pair(i, j, dt, scheme, ms, vo, vs)
                else:
                    vs = self._exchange_implicit(i, j, dt, scheme, ms, vs)
            if ti.static(len(self.tie_ids) > 0):
                if self._on_side(3, i, j):
                    vs = self._closed_top_tie(ms, vs)
            for ph in ti.static(range(P)):
                v_new = ti.Vector([vs[ph, 0], vs[ph, 1]]) * decay
                if ms[ph] > 0 and self.fixed[ph] == 0:
                    v_new = self._walls(ph, i, j, v_new, v_new, False)
                self.gv[ph, i, j] = v_new
                self.gw[ph, i, j] = ti.Vector([vo[ph, 0], vo[ph, 1]])

    @ti.func
    def _drag_factor(self, k: ti.template(), i, j, scheme: ti.template()):
        """The node-based drag factor D of pair k at node (i, j): mu times the shared volume
        there, the nodal shape-function integral (h^d inside, less at a wall, as the volume
        fractions use: docs/theory/fractions-and-drag.md#volume-fractions), times phi_a phi_b for
        SVF."""
        a, b = ti.static(self.pairs[k])
        D = ti.static(self._factor(scheme))(
            self._phi(a, i, j),
            self._phi(b, i, j),
            self.gm[a, i, j],
            self.gm[b, i, j],
            self.mu[k],
            self.node_int[i, j],
        )
        if ti.static(drag.of(scheme).svf):
            if ti.static(self.kr_cubic):
                # relative permeability k_r = S^3 (docs/seepage.md): the phi factors give
                # k_r = S, so 1/S^2 more, S = the pore fluid's share of the pore space at the
                # node, in [S_MIN, 1]. Both phases take the same D: action equals reaction.
                for f in ti.static((a, b)):
                    if self.pore_fluid[f] == 1:
                        vint = self.node_int[i, j]
                        S = ti.cast(1.0, self.fp)
                        if vint > 0:
                            S = ti.min(ti.max(self.gvol[f, i, j] / vint, S_MIN), 1.0)
                        D /= S * S
        return D

    @ti.func
    def _exchange_pair(self, i, j, dt, scheme: ti.template(), ms, vo, vs_in):
        """Two phases: the exponential-Euler update of the relative velocity w = v_a - v_b,
        exact for a constant force over the step: w' = w^n e^-x + (w* - w^n) (1 - e^-x) / x,
        x = dt D (1/m_a + 1/m_b), w* the velocity after the step's forces alone; the centre of
        mass keeps what the forces gave it. Its steady state is the true a / lambda at any x
        (relaxing w* instead keeps only x e^-x / (1 - e^-x) of it: seepage stops as k falls).
        A fixed phase b: the same for v_a with x = dt D / m_a. The exchange force goes to
        gdrag, equal and opposite. Returns the velocities after the exchange."""
        vs = vs_in
        a, b = ti.static(self.pairs[0])
        ma = ms[a]
        mb = ms[b]
        fa = self.fixed[a]
        fb = self.fixed[b]
        D = self._drag_factor(0, i, j, scheme)
        if ma > 0 and mb > 0 and D > 0 and (fa == 0 or fb == 0):
            va = ti.Vector([vs[a, 0], vs[a, 1]])
            vb = ti.Vector([vs[b, 0], vs[b, 1]])
            ua = ti.Vector([vo[a, 0], vo[a, 1]])
            ub = ti.Vector([vo[b, 0], vo[b, 1]])
            na = va
            nb = vb
            if fa == 0 and fb == 0:
                x = dt * D * (1.0 / ma + 1.0 / mb)
                M = ma + mb
                vc = (ma * va + mb * vb) / M
                w0 = ua - ub
                w = w0 * ti.exp(-x) + ((va - vb) - w0) * _phi1(x)
                na = vc + (mb / M) * w
                nb = vc - (ma / M) * w
            elif fb == 1:
                x = dt * D / ma
                na = ua * ti.exp(-x) + (va - ua) * _phi1(x)
            else:
                x = dt * D / mb
                nb = ub * ti.exp(-x) + (vb - ub) * _phi1(x)
            fab = ma * (na - va) / dt if fa == 0 else -mb * (nb - vb) / dt
            self.gdrag[a, i, j] += fab
            self.gdrag[b, i, j] -= fab
            for d in ti.static(range(2)):
                vs[a, d] = na[d]
                vs[b, d] = nb[d]
        return vs

    @ti.func
    def _exchange_implicit(self, i, j, dt, scheme: ti.template(), ms, vs_in):
        """Three or more phases: backward Euler on the node's small system,
        (M + dt L) v' = M v*, L the drag's Laplacian over the pairs (a fixed phase's velocity
        is 0 and takes the reaction). Its steady state is exact, its transient first order;
        the sum over moving phases of m v is kept, since L's off-diagonal terms are symmetric.
        The matrix is diagonally dominant: elimination needs no pivoting. Returns the
        velocities after the exchange."""
        vs = vs_in
        P = ti.static(self.nphase)
        A = ti.Matrix.zero(self.fp, P, P)
        r = ti.Matrix.zero(self.fp, P, 2)
        for ph in ti.static(range(P)):
            free = ms[ph] > 0 and self.fixed[ph] == 0
            A[ph, ph] = ms[ph] if free else 1.0
            for d in ti.static(range(2)):
                r[ph, d] = ms[ph] * vs[ph, d] if free else 0.0
        for k in ti.static(range(len(self.pairs))):
            a, b = ti.static(self.pairs[k])
            ma = ms[a]
            mb = ms[b]
            D = self._drag_factor(k, i, j, scheme)
            if ma > 0 and mb > 0 and D > 0:
                c = dt * D
                if self.fixed[a] == 0:
                    A[a, a] += c
                    if self.fixed[b] == 0:
                        A[a, b] -= c
                if self.fixed[b] == 0:
                    A[b, b] += c
                    if self.fixed[a] == 0:
                        A[b, a] -= c
        for c in ti.static(range(P)):  # forward elimination
            for rr in ti.static(range(c + 1, P)):
                f = A[rr, c] / A[c, c]
                for cc in ti.static(range(c, P)):
                    A[rr, cc] -= f * A[c, cc]
                for d in ti.static(range(2)):
                    r[rr, d] -= f * r[c, d]
        v = ti.Matrix.zero(self.fp, P, 2)
        for cr in ti.static(range(P)):  # back substitution
            c = ti.static(P - 1 - cr)
            for d in ti.static(range(2)):
                acc = r[c, d]
                for cc in ti.static(range(c + 1, P)):
                    acc -= A[c, cc] * v[cc, d]
                v[c, d] = acc / A[c, c]
        for ph in ti.static(range(P)):
            if ms[ph] > 0 and self.fixed[ph] == 0:
                vn = ti.Vector([v[ph, 0], v[ph, 1]])
                vst = ti.Vector([vs[ph, 0], vs[ph, 1]])
                self.gdrag[ph, i, j] += ms[ph] * (vn - vst) / dt
                for d in ti.static(range(2)):
                    vs[ph, d] = v[ph, d]
        return vs

    def _factor(self, code: int):
        """A node-based scheme's drag factor as a Taichi function, compiled once a process."""
        s = drag.of(code)
        f = _TI_FACTORS.get(s.factor)
        if f is None:
            f = _TI_FACTORS[s.factor] = ti.func(s.factor)
        return f

    def _check_factor(self, code: int) -> None:
        """A learner's scheme (methods/drag/user.py, which has called it in Python already), compiled
        once at a half-filled node before the step is: a body Taichi cannot compile is a
        ValueError of one line (the command line's exit 2), not a traceback mid-run."""
        s = drag.of(code)
        f = self._factor(code)
        out = ti.field(self.fp, shape=())

        @ti.kernel
        def trial():
            out[None] = f(0.5, 0.5, 1.0, 1.0, 1.0, 1.0)

        try:
            trial()
        except Exception as exc:  # Taichi's compile errors have no common base (noqa BLE001)
            first = str(exc).strip().splitlines()
            raise ValueError(
                f"interaction.scheme: {s.name}: expected a function Taichi "
                f"compiles, found {type(exc).__name__}: "
                f"{first[-1] if first else ''}"
            ) from None

    @ti.func
    def _pair_acts(self, a, b, node):
        """Whether the pair (a, b) acts at a node: both phases above 1% of a full node's mass,
        the condition under which _grid_update_multi applies the equilibrium correction."""
        return (
            self.gm[a, node[0], node[1]] > self.m_min[a]
            and self.gm[b, node[0], node[1]] > self.m_min[b]
        )

    @ti.func
    def _particle_drag(self, scheme: ti.template()):
        """One-sided particle sums (docs/theory/fractions-and-drag.md#the-six-schemes): on each
        particle p of phase a from phase b, N_I mu (v_h^b(x_p) - v_p) V_p, times phi^b(x_p) for SVF
        (clamped to [0, 1] when capped; phi_at_particle says which phi), where b is present at x_p.
        v_h^b is b's nodal velocity averaged over the particle's nodes that carry b's mass. SVF
        spreads the particle's force over the nodes where the pair acts (both phases above 1% of a
        full node's mass), with weights N_I renormalised over them: spread with N_I over all its
        nodes, the shares at nodes the other phase does not reach were dropped there (1.7% of the
        drag at h = 1/32 on the drag_relaxation strip, an O(h) layer that held particle SVF at a
        slope of 1.28). Bang-bang keeps N_I: its O(h) over-count of the shared volume is what the
        dropped shares partly offset (renormalised, its error grew from 0.034 to 0.056 at h = 1/32;
        docs/model.md)."""
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            if self.active[p] == 1:
                a = self.pid[p]
                xp = self.x[p]
                base, w, dw = self._stencil(xp)
                vol = self.vol0[p] * self.J[p]
                if ti.static(self.pore_mode):
                    # Darcy's drag per unit of mixture volume: the bang-bang (mixture) form
                    # integrates over the particles' mixture volumes, the SVF form over the
                    # volume each phase fills (docs/seepage.md)
                    if self.pore_fluid[a] == 1:
                        if ti.static(drag.of(scheme).svf):
                            vol *= self._n_at(base, w)
                    elif self.phase_porosity[a] > 0:
                        if ti.static(drag.of(scheme).svf):
                            vol = self.vol0[p]
                        else:
                            vol = vol / (1.0 - self.phase_porosity[a])
                vp = self.v[p]
                for b in ti.static(range(self.nphase)):
                    k = self.pair_of[a, b]  # -1 for a == b: look nothing up then
                    mu = ti.cast(0.0, self.fp)
                    if a != b:
                        mu = self.mu[k]
                    if mu > 0:
                        wsum = ti.cast(0.0, self.fp)
                        ssum = ti.cast(0.0, self.fp)
                        vb = ti.Vector.zero(self.fp, 2)
                        for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
                            node, N = self._node_N(base, w, a_, b_)
                            m = self.gm[b, node[0], node[1]]
                            if m > 0:
                                wsum += N
                                vb += N * self.gp[b, node[0], node[1]] / m
                            if ti.static(drag.of(scheme).svf):
                                if self._pair_acts(a, b, node):
                                    ssum += N
                            else:
                                ssum = 1.0
                        if wsum > 0 and ssum > 0:
                            frac = ti.cast(1.0, self.fp)
                            if ti.static(drag.of(scheme).svf):
                                frac = self._phi_at(
                                    b, xp, base, w, ti.static(self._cell_phi(scheme))
                                )
                                if ti.static(drag.of(scheme).capped):
                                    frac = ti.min(ti.max(frac, 0.0), 1.0)
                            factor = mu * vol * frac
                            force = factor * (vb / wsum - vp)
                            side = 0 if a < b else 1
                            for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
                                node, N = self._node_N(base, w, a_, b_)
                                if ti.static(drag.of(scheme).svf):
                                    N = N / ssum if self._pair_acts(a, b, node) else 0.0
                                self.gpf[k, side, node[0], node[1]] += N * force
                                self.gdfac[k, node[0], node[1]] += N * factor

    @ti.func
    def _drag_rate(self):
        """Largest explicit drag rate D (1/m_a + 1/m_b) over nodes and pairs (particle schemes;
        D = the mean of the two one-sided drag factors). dt <= cfl / rate keeps it monotone."""
        self.drag_rate[None] = 0.0
        ti.loop_config(serialize=self.serial_g)
        for k, i, j in ti.ndrange(*self.gdfac.shape):
            D = 0.5 * self.gdfac[k, i, j]
            a = self.pair_a[k]
            b = self.pair_b[k]
            ma = self.gm[a, i, j]
            mb = self.gm[b, i, j]
            if D > 0 and ma > self.m_min[a] and mb > self.m_min[b]:
                rate = ti.cast(0.0, self.fp)
                if self.fixed[a] == 0:
                    rate += D / ma
                if self.fixed[b] == 0:
                    rate += D / mb
                ti.atomic_max(self.drag_rate[None], rate)

    @ti.kernel
    def _estimate_drag_kernel(self, scheme: ti.template()):
        """The particle schemes' drag rate of the current state (before a step has run)."""
        self._clear_grid(scheme)
        self._p2g(0.0, scheme)
        if ti.static(self.pore_mode):
            self._pore_forces()
        self._particle_drag(scheme)
        self._drag_rate()

    def _estimate_drag(self):
        if self.multiphase and drag.get(self.scheme).particle:
            self._estimate_drag_kernel(drag.code(self.scheme))

"""The one constitutive law for fluids and solids
(docs/theory/two-phase-mpm.md#the-constitutive-law), plane strain: what every law shares, and the
calls into each law's own Taichi functions (sandbox/methods/materials/, one file per law: its
parameters, coefficients, update and stress).

Sign convention, stated once: tension positive; the pressure p = -tr(sigma)/3 is positive in
compression.

    sigma = tau - p I + 2 mu_v sym(grad v)      (in-plane part used for the grid forces)
    p     = -K (eps_v - eps_vp)                 (U = K/2 (tr eps)^2 on the elastic volumetric strain)
    tau   = deviatoric stress (3 x 3, zz included), hypoelastic with the Jaumann rate:
            d tau/dt = 2 G dev(D) + W tau - tau W
- fluid: G = 0, so tau stays 0 (psi_bar = 0); its tension cut off (methods/materials/fluid.py).
- elastic: G > 0.
- elastoplastic: elastic predictor, then the return onto Drucker-Prager
  (methods/materials/elastoplastic.py).
- neo_hookean: hyperelastic, for large strains, its stress from the particle's deformation
  gradient (methods/materials/neo_hookean.py; docs/model.md, "The hyperelastic solid").
"""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import math

import taichi as ti

from sandbox.methods import materials as laws
from sandbox.methods.materials.elastoplastic import (  # noqa: F401 (re-exported)
    drucker_prager,
    make_return_mapping,
)
from sandbox.methods.materials.neo_hookean import lame_lambda, neo_hookean_energy  # noqa: F401

# each law's compile-time code, from the laws' registry (sandbox/methods/materials/)
MODEL_CODES = {name: laws.code(name) for name in laws.names()}
FLUID = MODEL_CODES["fluid"]
NEO_HOOKEAN = MODEL_CODES["neo_hookean"]


def wave_speed(material) -> float:
    """P-wave speed sqrt((K + 4G/3) / rho): the CFL limit's material part."""
    return laws.wave_speed(material.bulk_modulus, material.shear_modulus, material.density)


def biot_fast_wave_speed(Ms: float, rho_s: float, n: float, Kf: float, rho_f: float) -> float:
    """The fast (Biot) compressional wave of a skeleton (P-wave modulus Ms, grain density rho_s,
    porosity n) and its pore fluid (bulk modulus Kf, density rho_f) without drag: the larger
    root c^2 of det(A - c^2 R) = 0 (docs/seepage.md, "The time step"), with per unit of
    mixture volume the masses R = diag((1 - n) rho_s, n rho_f) and the stiffness
    A = [[Ms + Q (1 - n)^2, Q n (1 - n)], [Q n (1 - n), Q n^2]], Q = Kf / n. It is at least
    the undrained mixture's speed, the skeleton's alone (fluid held) and the fluid's alone
    (skeleton held): those are Rayleigh quotients of the same pencil."""
    r1, r2, Q = (1.0 - n) * rho_s, n * rho_f, Kf / n
    a11, a22 = Ms + Q * (1.0 - n) ** 2, Q * n * n
    b = a11 * r2 + a22 * r1
    det = Ms * Q * n * n  # a11 a22 - a12^2
    disc = math.sqrt(max(b * b - 4.0 * r1 * r2 * det, 0.0))
    return math.sqrt((b + disc) / (2.0 * r1 * r2))


class Materials:
    """The law's Taichi functions: the strain-rate update of a particle and its stress (a mixin
    of Simulation: they read its per-phase parameter fields and compile-time flags). Each law
    in use contributes its own update and stress (methods/materials/), compiled only where a
    scene has a phase of it."""

    def _load_laws(self) -> None:
        """Per law the scene's moving phases use, in registry order, its code and its Taichi
        functions (built once a process per precision); the fluid's cut-off for the pore
        pressure's smoothing."""
        used = [
            (laws.code(m), laws.get(m).taichi(self.fp))
            for m in laws.names()
            if m in self.models_used and laws.get(m).taichi is not None
        ]
        # (code, Taichi function) per law in use that has one (Taichi's scope has no `is`)
        self._law_updates = tuple((c, f.update) for c, f in used if f.update is not None)
        self._law_stresses = tuple((c, f.stress) for c, f in used if f.stress is not None)
        self._fluid_law = laws.get("fluid").taichi(self.fp)

    @ti.func
    def _constitutive(self, p, ph, L, dt, trv, al: ti.template()):
        """Strain-rate update of one particle's state and stress (materials.py has the law).
        `trv` is the volumetric rate the pressure follows: tr D, or a pore fluid's mixture
        continuity (its volume J still follows its own velocity). With anti-locking (al > 0)
        only the kinematics and the trial deviatoric stress are updated here; the stress waits
        for the averaged volumetric strain (_anti_lock)."""
        D = 0.5 * (L + L.transpose())
        trD = D[0, 0] + D[1, 1]
        F = ti.Matrix.identity(self.fp, 2) + dt * L
        if ti.static(al == 4):
            # bbar: the volume and the volumetric strain follow the cell's mean rate
            # (_bbar); a pore fluid's and a neo_hookean particle's volume still follow its own
            # velocity (the latter's is det F)
            self.al_trv[p] = trv
            c0, xc0 = self._cell(self.x[p])
            self.al_c0[p] = c0
            if self._own_volume(ph) == 1:
                self.J[p] *= F.determinant()
        else:
            self.J[p] *= F.determinant()
            self.eps_v[p] += dt * trv
        # 1 where the law's own update replaces the hypoelastic deviator (neo_hookean's F)
        own = ti.cast(0, ti.i32)  # (a Taichi variable, not a Python bool: see _pinned)
        for k in ti.static(range(len(self._law_updates))):
            code, update = ti.static(self._law_updates[k])
            if self.mat_model[ph] == code:
                own = update(self, p, ph, F, al)
        tau = self.tau[p]
        if ti.static(self.has_shear):
            G = self.mat_G[ph]
            if G > 0 and own == 0:
                W = 0.5 * (L - L.transpose())
                D3 = ti.Matrix([[D[0, 0], D[0, 1], 0.0], [D[1, 0], D[1, 1], 0.0], [0.0, 0.0, 0.0]])
                W3 = ti.Matrix([[W[0, 0], W[0, 1], 0.0], [W[1, 0], W[1, 1], 0.0], [0.0, 0.0, 0.0]])
                dev = D3 - (trD / 3.0) * ti.Matrix.identity(self.fp, 3)
                tau += dt * (2.0 * G * dev + W3 @ tau - tau @ W3)
        if ti.static(al == 0):
            self._stress(p, ph, tau, self.eps_v[p] - self.eps_vp[p], D)
        else:
            self.tau[p] = tau
            self.rate[p] = D

    @ti.func
    def _stress(self, p, ph, tau, e_el, D):
        """Stress from the trial deviatoric stress and the elastic volumetric strain e_el:
        p = -K e_el, then the phase's law's own stress (the return mapping, the tension
        cut-off, the stress from F), then the viscous part from D."""
        K = self.mat_K[ph]
        p_el = -K * e_el
        for k in ti.static(range(len(self._law_stresses))):
            code, stress = ti.static(self._law_stresses[k])
            if self.mat_model[ph] == code:
                tau, p_el = stress(self, p, ph, tau, p_el, e_el)
        self.tau[p] = tau
        self.pressure[p] = p_el
        s = ti.Matrix([[tau[0, 0] - p_el, tau[0, 1]], [tau[1, 0], tau[1, 1] - p_el]])
        if ti.static(self.has_viscosity):
            s += 2.0 * self.mat_viscosity[ph] * D
        self.sigma[p] = s

    @ti.func
    def _no_tension(self, p, ph, p_el):
        """A fluid's tension cut-off (methods/materials/fluid.py)."""
        return ti.static(self._fluid_law.no_tension)(p_el)

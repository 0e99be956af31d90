"""The one constitutive law for fluids and solids (physics.md section 2), plane strain.

Sign convention, stated once: tension positive; the pressure p = -tr(sigma)/3 is positive in
compression.

    sigma = tau - p I + 2 mu_v sym(grad v)      (in-plane part used for the grid forces)
    p     = -K (eps_v - eps_vp)                 (U = K/2 (tr eps)^2 on the elastic volumetric strain)
    tau   = deviatoric stress (3 x 3, zz included), hypoelastic with the Jaumann rate:
            d tau/dt = 2 G dev(D) + W tau - tau W
- fluid: G = 0, so tau stays 0 (psi_bar = 0).
- elastic: G > 0.
- elastoplastic: elastic predictor, then the return onto Drucker-Prager
      f = sqrt(J2) - (k + alpha p),  plastic potential sqrt(J2) - beta p,
  with the plane-strain match to Mohr-Coulomb: alpha = 3 tan(phi) / sqrt(9 + 12 tan^2 phi),
  k = 3 c / sqrt(9 + 12 tan^2 phi), beta the same as alpha with the dilatancy angle psi.
  friction angle 0 gives J2 (von Mises) with shear strength c. History variable xi: the
  equivalent plastic strain.
- neo_hookean: hyperelastic, for large strains (docs/model.md, "The hyperelastic solid"). The
  particle carries its deformation gradient F (in plane, F_zz = 1), F <- (I + dt grad v) F,
  and the compressible Neo-Hookean energy per unit reference volume
      psi = G/2 (tr(F^T F) - 3) - G ln J + lambda/2 (ln J)^2,   J = det F,
  lambda = K - 2G/3 (the 3-D Lame constant: plane strain keeps F_zz = 1, not sigma_zz = 0);
  the Kirchhoff stress tau_K = G (F F^T - I) + lambda ln J I, the Cauchy stress tau_K / J. For
  small strains it is the elastic law with the same K and G.
"""

# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import math

import numpy as np
import taichi as ti

from sandbox.methods import materials as laws

# each law's compile-time code, from the laws' registry (sandbox/methods/materials/)
MODEL_CODES = {name: laws.code(name) for name in laws.names()}
FLUID = MODEL_CODES["fluid"]
ELASTIC = MODEL_CODES["elastic"]
ELASTOPLASTIC = MODEL_CODES["elastoplastic"]
NEO_HOOKEAN = MODEL_CODES["neo_hookean"]


def lame_lambda(material) -> float:
    """The 3-D Lame constant lambda = K - 2G/3 (neo_hookean's volumetric coefficient)."""
    return material.bulk_modulus - 2.0 * material.shear_modulus / 3.0


def neo_hookean_energy(F, G, lam):
    """The stored energy per unit reference volume of the compressible Neo-Hookean law in
    plane strain (F: in-plane deformation gradients, shape (n, 2, 2); F_zz = 1), numpy:
    psi = G/2 (tr(F^T F) + 1 - 3) - G ln J + lambda/2 (ln J)^2."""
    lnJ = np.log(np.linalg.det(F))
    return 0.5 * G * ((F * F).sum(axis=(-2, -1)) - 2.0) - G * lnJ + 0.5 * lam * lnJ * lnJ


def drucker_prager(friction_deg: float, cohesion: float, dilatancy_deg: float):
    """(alpha, k, beta) of the plane-strain Drucker-Prager fit to Mohr-Coulomb."""
    tp = math.tan(math.radians(friction_deg))
    tq = math.tan(math.radians(dilatancy_deg))
    alpha = 3.0 * tp / math.sqrt(9.0 + 12.0 * tp * tp)
    k = 3.0 * cohesion / math.sqrt(9.0 + 12.0 * tp * tp)
    beta = 3.0 * tq / math.sqrt(9.0 + 12.0 * tq * tq)
    return alpha, k, beta


def wave_speed(material) -> float:
    """P-wave speed sqrt((K + 4G/3) / rho): the CFL limit's material part."""
    return math.sqrt(
        (material.bulk_modulus + 4.0 * material.shear_modulus / 3.0) / material.density
    )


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


def make_return_mapping(fp):
    @ti.func
    def return_mapping(tau, p, K, G, alpha, k, beta):
        """Drucker-Prager return; returns (tau, p, d_eps_vp, d_xi)."""
        sqj2 = ti.sqrt(0.5 * (tau * tau).sum())
        f = sqj2 - (k + alpha * p)
        deps_vp = ti.cast(0.0, fp)
        dxi = ti.cast(0.0, fp)
        if f > 0:
            dl = f / (G + alpha * beta * K)
            if sqj2 - G * dl >= 0.0:
                # smooth part of the cone: shrink the deviator, move p along the potential
                scale = (sqj2 - G * dl) / ti.max(sqj2, 1e-30)
                tau = tau * scale
                p = p + K * beta * dl
                deps_vp = beta * dl
                dxi = dl / ti.sqrt(3.0)
            else:
                # past the apex: no shear strength left, pressure at the tension limit
                p_apex = -k / ti.max(alpha, 1e-30)
                deps_vp = (p_apex - p) / K
                dxi = sqj2 / (G * ti.sqrt(3.0))
                tau = tau * 0.0
                p = p_apex
        return tau, p, deps_vp, dxi

    return return_mapping


class Materials:
    """The law's Taichi functions: the strain-rate update of a particle and its stress (a mixin
    of Simulation: they read its per-phase parameter fields and compile-time flags)."""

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
        hyper = ti.cast(0, ti.i32)  # (a Taichi variable, not a Python bool: see _pinned)
        if ti.static(self.has_hyper):
            if self.mat_model[ph] == NEO_HOOKEAN:
                # F <- (I + dt L) F; its volumetric strain is ln det F, exactly (the
                # anti-locking averages read it as any phase's eps_v)
                hyper = 1
                Fp = F @ self.F[p]
                self.F[p] = Fp
                if ti.static(al != 4):  # (bbar integrates the cell's mean rate instead)
                    self.eps_v[p] = ti.log(Fp.determinant())
        tau = self.tau[p]
        if ti.static(self.has_shear):
            G = self.mat_G[ph]
            if G > 0 and hyper == 0:  # neo_hookean's deviator comes from F (_stress)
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
        p = -K e_el, the return mapping for a plastic phase, the viscous part from D."""
        K = self.mat_K[ph]
        p_el = -K * e_el
        if ti.static(self.has_hyper):
            if self.mat_model[ph] == NEO_HOOKEAN:
                tau, p_el = self._neo_hookean(p, ph, e_el)
        if ti.static(self.has_cutoff):
            if self.mat_cut[ph] == 1:
                p_el = self._no_tension(p, ph, p_el)
        if ti.static(self.has_plastic):
            if self.mat_model[ph] == ELASTOPLASTIC:
                tau, p_el, deps_vp, dxi = self._return_mapping(
                    tau,
                    p_el,
                    K,
                    self.mat_G[ph],
                    self.mat_alpha[ph],
                    self.mat_k[ph],
                    self.mat_beta[ph],
                )
                self.eps_vp[p] += deps_vp
                self.xi[p] += dxi
        self.tau[p] = tau
        self.pressure[p] = p_el
        s = ti.Matrix([[tau[0, 0] - p_el, tau[0, 1]], [tau[1, 0], tau[1, 1] - p_el]])
        if ti.static(self.has_viscosity):
            s += 2.0 * self.mat_viscosity[ph] * D
        self.sigma[p] = s

    @ti.func
    def _neo_hookean(self, p, ph, lnJ):
        """The Cauchy stress of the compressible Neo-Hookean law (materials.py), from the
        particle's F: tau_K = G (F F^T - I) + lambda lnJ I (3 x 3, F_zz = 1), sigma = tau_K / J.
        lnJ is ln det F, or under anti-locking the averaged volumetric strain that replaces it
        in the lambda term. Returns (deviator of sigma, pressure -tr(sigma) / 3)."""
        Fp = self.F[p]
        J = Fp.determinant()
        b = Fp @ Fp.transpose()
        G = self.mat_G[ph]
        lam = self.mat_lam[ph]
        s3 = (
            ti.Matrix(
                [
                    [G * (b[0, 0] - 1.0) + lam * lnJ, G * b[0, 1], 0.0],
                    [G * b[1, 0], G * (b[1, 1] - 1.0) + lam * lnJ, 0.0],
                    [0.0, 0.0, lam * lnJ],
                ]
            )
            / J
        )
        pr = -(s3[0, 0] + s3[1, 1] + s3[2, 2]) / 3.0
        return s3 + pr * ti.Matrix.identity(self.fp, 3), pr

    @ti.func
    def _no_tension(self, p, ph, p_el):
        """A fluid holds no tension (pores that are not full, free water that parts):
        p = max(p_el, 0). The measure keeps its expansion, the space the water has left
        unfilled: pressed again, the water fills it first and its pressure rises only then.
        (Forgetting it, eps_v = eps_vp, ratcheted the pressure noise of full pores into a
        mean compression: the permeameter drained at darcy_ratio 0.82. Keeping tension where
        the fluid's nodal share S_p is near 1 went unstable in the bang-bang permeameter, and
        a blend of the two raised its pressure_field_error from 0.89 to 3.7.)"""
        return ti.max(p_el, 0.0)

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

from __future__ import annotations

import math

import numpy as np
import taichi as ti

FLUID, ELASTIC, ELASTOPLASTIC, NEO_HOOKEAN = 0, 1, 2, 3
MODEL_CODES = {
    "fluid": FLUID,
    "elastic": ELASTIC,
    "elastoplastic": ELASTOPLASTIC,
    "neo_hookean": NEO_HOOKEAN,
}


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

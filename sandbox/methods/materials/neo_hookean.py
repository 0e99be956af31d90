"""A hyperelastic solid for large strains (docs/model.md, "The hyperelastic solid"). The
particle carries its deformation gradient F (in plane, F_zz = 1), F <- (I + dt grad v) F, and
the compressible Neo-Hookean energy per unit reference volume

    psi = G/2 (tr(F^T F) - 3) - G ln J + lambda/2 (ln J)^2,   J = det F,

lambda = K - 2G/3 (the 3-D Lame constant: plane strain keeps F_zz = 1, not sigma_zz = 0); the
Kirchhoff stress tau_K = G (F F^T - I) + lambda ln J I, the Cauchy stress tau_K / J. For small
strains it is the elastic law with the same K and G. Only its scenes allocate F."""

import functools
from types import SimpleNamespace

import numpy as np

from sandbox.methods.materials import Law, Param
from sandbox.methods.materials.elastic import LAW as ELASTIC


def lame_lambda(material) -> float:
    """The 3-D Lame constant lambda = K - 2G/3 (neo_hookean's volumetric coefficient)."""
    return material.bulk_modulus - 2.0 * material.shear_modulus / 3.0


def neo_hookean_energy(F, G, lam):
    """The stored energy per unit reference volume of the compressible Neo-Hookean law in
    plane strain (F: in-plane deformation gradients, shape (n, 2, 2); F_zz = 1), numpy:
    psi = G/2 (tr(F^T F) + 1 - 3) - G ln J + lambda/2 (ln J)^2."""
    lnJ = np.log(np.linalg.det(F))
    return 0.5 * G * ((F * F).sum(axis=(-2, -1)) - 2.0) - G * lnJ + 0.5 * lam * lnJ * lnJ


@functools.cache
def taichi(fp):
    import taichi as ti

    @ti.func
    def update(sim: ti.template(), p, ph, F, al: ti.template()):
        """F <- (I + dt L) F; its volumetric strain is ln det F, exactly (the anti-locking
        averages read it as any phase's eps_v). Its deviator comes from F (stress), not from
        the hypoelastic update: returns 1."""
        Fp = F @ sim.F[p]
        sim.F[p] = Fp
        if ti.static(al != 4):  # (bbar integrates the cell's mean rate instead)
            sim.eps_v[p] = ti.log(Fp.determinant())
        return 1

    @ti.func
    def stress(sim: ti.template(), p, ph, tau, p_el, lnJ):
        """The Cauchy stress from the particle's F: tau_K = G (F F^T - I) + lambda lnJ I
        (3 x 3, F_zz = 1), sigma = tau_K / J. lnJ is ln det F, or under anti-locking the
        averaged volumetric strain that replaces it in the lambda term. Returns (deviator of
        sigma, pressure -tr(sigma) / 3)."""
        Fp = sim.F[p]
        J = Fp.determinant()
        b = Fp @ Fp.transpose()
        G = sim.mat_G[ph]
        lam = sim.mat_lam[ph]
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
        return s3 + pr * ti.Matrix.identity(sim.fp, 3), pr

    return SimpleNamespace(update=update, stress=stress)


LAW = Law(
    "neo_hookean",
    "a hyperelastic (compressible Neo-Hookean) solid for large strains",
    # a solid, so G > 0 (lambda = K - 2G/3)
    parameters=(Param("shear_modulus", "positive", doc="G, Pa"),),
    compiles=("deformation_gradient",),
    palette=ELASTIC.palette,  # drawn as the elastic solids are
    coefficients=("lam",),
    values=lambda material: {"lam": lame_lambda(material)},
    taichi=taichi,
)

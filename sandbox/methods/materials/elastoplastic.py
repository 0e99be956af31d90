"""An elastoplastic solid (docs/theory/two-phase-mpm.md#the-constitutive-law): the elastic
predictor, then the return onto Drucker-Prager fitted in plane strain to Mohr-Coulomb,

    f = sqrt(J2) - (k + alpha p),  plastic potential sqrt(J2) - beta p,
    alpha = 3 tan(phi) / sqrt(9 + 12 tan^2 phi),  k = 3 c / sqrt(9 + 12 tan^2 phi),

beta the same as alpha with the dilatancy angle psi; friction angle 0 gives J2 (von Mises) with
shear strength c. History variable xi: the equivalent plastic strain."""

import functools
import math
from types import SimpleNamespace

from sandbox.methods.materials import Law, Param


def check(values: dict) -> list[tuple[str, str]]:
    """The dilatancy angle at most the friction angle; some strength."""
    out = []
    friction, cohesion, dilatancy = (
        values.get("friction_angle"),
        values.get("cohesion"),
        values.get("dilatancy_angle"),
    )
    if friction is not None and dilatancy is not None and dilatancy > friction:
        out.append(
            (
                "dilatancy_angle",
                f"expected a number in [0, friction_angle = {friction:g}], found {dilatancy!r}",
            )
        )
    if friction == 0 and cohesion == 0:
        out.append(
            (
                "",
                "expected some strength (friction_angle > 0 or cohesion > 0), "
                "found friction_angle = 0 and cohesion = 0 (no strength: use model 'fluid')",
            )
        )
    return out


def drucker_prager(friction_deg: float, cohesion: float, dilatancy_deg: float):
    """(alpha, k, beta) of the plane-strain Drucker-Prager fit to Mohr-Coulomb."""
    tp = math.tan(math.radians(friction_deg))
    tq = math.tan(math.radians(dilatancy_deg))
    alpha = 3.0 * tp / math.sqrt(9.0 + 12.0 * tp * tp)
    k = 3.0 * cohesion / math.sqrt(9.0 + 12.0 * tp * tp)
    beta = 3.0 * tq / math.sqrt(9.0 + 12.0 * tq * tq)
    return alpha, k, beta


def values(material) -> dict:
    alpha, k, beta = drucker_prager(
        material.friction_angle, material.cohesion, material.dilatancy_angle
    )
    return {"alpha": alpha, "k": k, "beta": beta}


def make_return_mapping(fp):
    import taichi as ti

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


@functools.cache
def taichi(fp):
    import taichi as ti

    return_mapping = make_return_mapping(fp)

    @ti.func
    def stress(sim: ti.template(), p, ph, tau, p_el, e_el):
        tau, p_el, deps_vp, dxi = return_mapping(
            tau,
            p_el,
            sim.mat_K[ph],
            sim.mat_G[ph],
            sim.mat_alpha[ph],
            sim.mat_k[ph],
            sim.mat_beta[ph],
        )
        sim.eps_vp[p] += deps_vp
        sim.xi[p] += dxi
        return tau, p_el

    return SimpleNamespace(update=None, stress=stress)


LAW = Law(
    "elastoplastic",
    "Drucker-Prager plasticity (the plane-strain fit to Mohr-Coulomb)",
    parameters=(
        Param("shear_modulus", "positive", doc="G, Pa"),
        Param("friction_angle", "angle", 0.0, doc="degrees"),
        Param("cohesion", "nonnegative", 0.0, doc="Pa"),
        Param("dilatancy_angle", "nonnegative", 0.0, doc="degrees, <= friction_angle"),
    ),
    stabilised=True,
    compiles=("return_mapping",),
    check=check,
    palette=((196, 160, 98), (130, 90, 50), (128, 128, 0)),
    coefficients=("alpha", "k", "beta"),
    values=values,
    taichi=taichi,
)

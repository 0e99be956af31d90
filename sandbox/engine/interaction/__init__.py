"""Interaction between phases (docs/theory/fractions-and-drag.md and
docs/theory/seepage.md#the-pore-pressure): volume fractions, the drag schemes (each its own file
under sandbox/methods/drag/, the registry in its __init__.py), and the volume constraint.
Python-side set-up here, Taichi-free (the snapshot layer reads it); the Taichi functions are mixins
of Simulation, one file per concept: fractions.py, drag.py, constraint.py and pore_pressure.py,
compiled only for scenes with more than one phase.
"""

from __future__ import annotations

import math

import numpy as np

# (as `schemes`: `drag` in this package is its module interaction/drag.py)
from sandbox.methods import drag as schemes
from sandbox.methods import materials as laws
from sandbox.model import coupling_porosity

SCHEMES = schemes.SHIPPED  # the shipped schemes (drag.names(): with those registered since)


def phi_at_particle(scheme: str, setting: str | None) -> str:
    """How a particle-based SVF scheme evaluates phi^b(x_p)
    (docs/theory/fractions-and-drag.md#the-six-schemes): the scene's setting
    (interaction.phi_at_particle), else the scheme's own default (methods/drag/svf_capped.py)."""
    return setting if setting is not None else schemes.get(scheme).phi_at_particle


def pairs_of(nphase: int) -> list[tuple[int, int]]:
    return [(a, b) for a in range(nphase) for b in range(a + 1, nphase)]


def shape_1d(shape: str, r: np.ndarray, lp: float) -> np.ndarray:
    """The 1-D weight of a node at distance r (in cells) from the point."""
    a = np.abs(r)
    if shape == "linear":
        return np.clip(1.0 - a, 0.0, None)
    if shape == "quadratic":
        return np.where(a < 0.5, 0.75 - a * a, np.where(a < 1.5, 0.5 * (1.5 - a) ** 2, 0.0))
    return np.where(
        a < lp,
        1.0 - (r * r + lp * lp) / (2 * lp),
        np.where(a < 1 - lp, 1.0 - a, np.where(a < 1 + lp, (1 + lp - a) ** 2 / (4 * lp), 0.0)),
    )


def node_integrals_1d(
    shape: str,
    cells: int,
    h: float,
    lp: float,
    pad: int,
    open_lo: bool = False,
    open_hi: bool = False,
) -> np.ndarray:
    """integral over [0, L] of each grid node's 1-D shape function (ghost nodes included).

    The SVF denominator of docs/theory/fractions-and-drag.md#volume-fractions: h inside, less at a
    wall (using h there would halve phi at wall nodes); the node-based drag integrates over it too.
    An open end is no wall: the domain goes on past it by the ghost layer (open_lo, open_hi).
    Gauss-Legendre on the pieces between breakpoints is exact for these piecewise polynomials."""
    gx, gw = np.polynomial.legendre.leggauss(6)
    breaks = np.unique(
        [-1.5, -1 - lp, -1, -1 + lp, -0.5, -lp, 0.0, lp, 0.5, 1 - lp, 1, 1 + lp, 1.5]
    )
    out = np.zeros(cells + 1 + 2 * pad)
    for idx in range(len(out)):
        xi = idx - pad  # node position in cells
        pts = np.clip(xi + breaks, -pad if open_lo else 0.0, cells + pad if open_hi else cells)
        total = 0.0
        for lo, hi in zip(pts[:-1], pts[1:]):
            if hi > lo:
                x = 0.5 * (hi - lo) * gx + 0.5 * (hi + lo)
                total += 0.5 * (hi - lo) * np.sum(gw * shape_1d(shape, x - xi, lp))
        out[idx] = total * h
    return out


def fluid_unit_weight(scn, a: int, b: int) -> float:
    """gamma_w = rho_f |g| of the pair's fluid phase (for mu from a hydraulic conductivity)."""
    fluids = [i for i in (a, b) if laws.get(scn.phases[i].material.model).fluid]
    if not fluids:
        raise ValueError(
            f"interaction.hydraulic_conductivity: expected a fluid phase in the pair "
            f"{scn.phases[a].name}-{scn.phases[b].name} (gamma_w = rho_w |g|), "
            f"found none"
        )
    g = math.hypot(*scn.gravity)
    if g == 0:
        raise ValueError(
            "interaction.hydraulic_conductivity: expected gravity (gamma_w = "
            "rho_w |g|), found gravity [0, 0]"
        )
    return scn.phases[fluids[0]].material.density * g


def conductivity(scn, a: int, b: int) -> tuple[float, float] | None:
    """The pair's hydraulic conductivity k and the porosity n it converts with, or None where
    the pair is coupled by a drag coefficient (given, or interaction.drag)."""
    names = [ph.name for ph in scn.phases]
    inter = scn.interaction
    entries = {frozenset(p.phases): (i, p) for i, p in enumerate(inter.pairs)}
    i, entry = entries.get(frozenset((names[a], names[b])), (None, None))
    if entry is not None and entry.drag is not None:
        return None
    k, given = (
        (entry.hydraulic_conductivity, entry.porosity)
        if entry is not None
        else (inter.hydraulic_conductivity, inter.porosity)
    )
    if k is None:
        return None
    where = "interaction" if entry is None else f"interaction.pairs[{i}]"
    n = coupling_porosity(
        tuple((names[j], j, scn.phases[j].porosity) for j in (a, b)),
        given,
        f"{where}.porosity",
        where,
    )
    return float(k), n


def drag_coefficients(scn, scheme: str) -> np.ndarray:
    """mu for every pair (docs/theory/fractions-and-drag.md#the-drag-law): given directly, or from k
    and n, in the mixture form n^2 gamma_w / k for bang-bang and n gamma_w / ((1 - n) k) for SVF, so
    that both give the same Darcy drag in a uniform mixture. n is the porosity of the pair's porous
    phase (model.coupling_porosity: a porosity given with k must equal it), the one its particles
    and the observers use."""
    mus = []
    for a, b in pairs_of(len(scn.phases)):
        kn = conductivity(scn, a, b)
        if kn is None:
            given = {frozenset(p.phases): p.drag for p in scn.interaction.pairs}
            drag = given.get(frozenset((scn.phases[a].name, scn.phases[b].name)))
            mus.append(float(scn.interaction.drag if drag is None else drag))
            continue
        k, n = kn
        gw = fluid_unit_weight(scn, a, b)
        mus.append(n * gw / ((1 - n) * k) if schemes.get(scheme).svf else n * n * gw / k)
    return np.array(mus, dtype=float)


# the Darcy regime: a pore fluid's drag relaxation time k / (n g) below this share of its transit
# time n L / k (inertia then fades before the water has moved far; docs/theory/seepage.md)
DARCY_REGIME = 0.1


def seepage_regime(scn) -> list[dict]:
    """Each seepage pair (a fluid and a porous phase coupled by a hydraulic conductivity k) with
    its regime: the fluid's drag relaxation time k / (n g) over its transit time n L / k across
    the porous phase at a unit gradient, L the shortest side of that phase's bodies' bounding box
    (the shortest seepage path). Below DARCY_REGIME the flow is Darcy's; above, inertia shows."""
    g = math.hypot(*scn.gravity)
    out = []
    for a, b in pairs_of(len(scn.phases)):
        fluid = [i for i in (a, b) if laws.get(scn.phases[i].material.model).fluid]
        porous = [i for i in (a, b) if scn.phases[i].porosity > 0]
        try:
            kn = conductivity(scn, a, b)
        except ValueError:  # a porosity the pair cannot convert with: the build says it
            continue
        if kn is None or g == 0 or not fluid or not porous or fluid[0] == porous[0]:
            continue
        k, n = kn
        boxes = np.array([body.bbox() for body in scn.phases[porous[0]].bodies])
        L = float(min(boxes[:, 2].max() - boxes[:, 0].min(), boxes[:, 3].max() - boxes[:, 1].min()))
        tau, transit = k / (n * g), n * L / k
        out.append(
            {
                "fluid": scn.phases[fluid[0]].name,
                "porous": scn.phases[porous[0]].name,
                "relaxation": tau,
                "transit": transit,
                "ratio": tau / transit,
                "darcy": tau / transit <= DARCY_REGIME,
            }
        )
    return out


def regime_line(r: dict) -> str:
    return (
        f"seepage of {r['fluid']} through {r['porous']}: its drag relaxes in k / (n g) = "
        f"{r['relaxation']:.3g}, {r['ratio']:.2g} of its transit n L / k = {r['transit']:.3g} "
        + (
            f"(the Darcy regime: below {DARCY_REGIME:g})"
            if r["darcy"]
            else f"(above {DARCY_REGIME:g}: its inertia matters, the flow is not Darcy's alone)"
        )
    )

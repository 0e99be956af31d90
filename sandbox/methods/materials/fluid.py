"""A fluid (docs/theory/two-phase-mpm.md#the-constitutive-law): pressure from the volumetric strain,
p = -K e, no shear stiffness, an optional viscosity; with tension_cutoff its pressure stops at zero
where it would go into tension (free water that parts, pores that are not full:
docs/seepage-guide.md)."""

import functools
from types import SimpleNamespace

from sandbox.methods.materials import Law, Param


@functools.cache
def taichi(fp):
    import taichi as ti

    @ti.func
    def no_tension(p_el):
        """A fluid holds no tension (pores that are not full, free water that parts):
        p = max(p_el, 0). The measure keeps its expansion, the space the water has left
        unfilled: pressed again, the water fills it first and its pressure rises only then.
        (Forgetting it, eps_v = eps_vp, ratcheted the pressure noise of full pores into a
        mean compression: the permeameter drained at darcy_ratio 0.82. Keeping tension where
        the fluid's nodal share S_p is near 1 went unstable in the bang-bang permeameter, and
        a blend of the two raised its pressure_field_error from 0.89 to 3.7.)"""
        return ti.max(p_el, 0.0)

    @ti.func
    def stress(sim: ti.template(), p, ph, tau, p_el, e_el):
        if ti.static(sim.has_cutoff):
            if sim.mat_cut[ph] == 1:
                p_el = no_tension(p_el)
        return tau, p_el

    return SimpleNamespace(update=None, stress=stress, no_tension=no_tension)


LAW = Law(
    "fluid",
    "a fluid: p = -K e, no shear stiffness, tension cut off by default",
    parameters=(
        # on by default: a fluid holds no tension (docs/seepage-guide.md, "Partly filled pores")
        Param("tension_cutoff", "bool", True, doc="its pressure stops at zero in tension"),
    ),
    fluid=True,
    stabilised=True,
    palette=((52, 120, 219), (23, 190, 207), (31, 60, 140)),
    taichi=taichi,
)

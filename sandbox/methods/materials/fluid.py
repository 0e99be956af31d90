"""A fluid (physics.md section 2): pressure from the volumetric strain, p = -K e, no shear
stiffness, an optional viscosity; with tension_cutoff its pressure stops at zero where it would
go into tension (free water that parts, pores that are not full: docs/seepage-guide.md)."""

from sandbox.methods.materials import Law, Param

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
)

"""A small-strain elastic solid (docs/theory/two-phase-mpm.md#the-constitutive-law): hypoelastic,
the deviatoric stress integrated with the Jaumann rate, d tau/dt = 2 G dev(D) + W tau - tau W."""

from sandbox.methods.materials import Law, Param

LAW = Law(
    "elastic",
    "a small-strain, hypoelastic solid",
    parameters=(Param("shear_modulus", "nonnegative", doc="G, Pa"),),
    palette=((230, 126, 34), (192, 57, 43), (142, 68, 173)),
)

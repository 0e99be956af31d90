"""A hyperelastic solid for large strains (docs/model.md, "The hyperelastic solid"): the
compressible Neo-Hookean law, lambda = K - 2G/3, its stress from each particle's deformation
gradient F (which its phases carry, and no other scene allocates)."""

from sandbox.methods.materials import Law, Param
from sandbox.methods.materials.elastic import LAW as ELASTIC

LAW = Law(
    "neo_hookean",
    "a hyperelastic (compressible Neo-Hookean) solid for large strains",
    # a solid, so G > 0 (lambda = K - 2G/3)
    parameters=(Param("shear_modulus", "positive", doc="G, Pa"),),
    compiles=("deformation_gradient",),
    palette=ELASTIC.palette,  # drawn as the elastic solids are
)

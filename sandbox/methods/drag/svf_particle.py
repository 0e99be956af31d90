"""SVF over the particles (docs/theory/fractions-and-drag.md#the-six-schemes): the one-sided sums
scaled by the other phase's volume fraction at the particle, phi^b(x_p) from the nodal field unless
the scene says."""

from sandbox.methods.drag import Scheme

SCHEME = Scheme(
    "svf_particle",
    "particle",
    svf=True,
    summary="SVF over the particles: phi^b(x_p) from the nodal field",
)

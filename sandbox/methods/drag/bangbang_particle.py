"""Bang-bang over the particles (docs/theory/fractions-and-drag.md#the-six-schemes): one-sided sums,
on each particle of a the drag of b's nodal velocity at it, over its whole volume (explicit: a dt
limit)."""

from sandbox.methods.drag import Scheme

SCHEME = Scheme(
    "bangbang_particle",
    "particle",
    svf=False,
    summary="bang-bang over the particles: one-sided sums over each particle's volume",
)

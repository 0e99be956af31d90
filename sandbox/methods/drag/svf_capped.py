"""Capped SVF over the particles (docs/theory/fractions-and-drag.md): phi^b(x_p) from the cell-wise
linear reconstruction, which overshoots [0, 1] in partly filled cells, clamped to [0, 1] (with
the nodal field the clamp never acts)."""

from sandbox.methods.drag import Scheme

SCHEME = Scheme(
    "svf_capped",
    "particle",
    svf=True,
    phi_at_particle="cell_linear",
    capped=True,
    summary="SVF over the particles, phi^b(x_p) reconstructed per cell and capped",
)

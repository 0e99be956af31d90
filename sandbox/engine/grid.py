"""Grid facts that need no Taichi (the snapshot layer reads them to repeat the engine's rules in
numpy): the ghost layer, the smallest nodal porosity, the wall kinds, each shape function's
support and reach."""

from __future__ import annotations

PAD = 3  # ghost nodes on each side: supports near a wall never index out of range
N_MIN = 0.01  # the smallest nodal porosity the pore-pressure split uses
WALL = {"slip": 0, "no_slip": 1, "open": 2}


def support(shape: str) -> int:
    """Nodes per axis a particle's weights touch."""
    return 2 if shape == "linear" else 3


def reach(shape: str, lp_over_h: float) -> float:
    """How far (in cells) a particle's weights reach: beyond it no node sees the particle."""
    return {"linear": 1.0, "quadratic": 1.5}.get(shape, 1.0 + lp_over_h)

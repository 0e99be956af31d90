"""Deterministic particle seeding from bodies, with numpy's seeded generator (not
ti.random: the same scene seeds the same particles).

Particles sit on a lattice of spacing d_p = h / particles_per_cell (the phase's own, else
numerics') aligned with the grid; each
stands for its d_p x d_p lattice cell (V0 = d_p^2, unit thickness). A phase is the union of its
bodies; where bodies of one phase overlap, the first one's velocity wins. `seed_jitter` moves each
particle by up to that fraction of d_p in each direction, from a fixed seed per phase.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sandbox.model import EXPRESSION_NAMES, Body, Scenario

_EXPR_NAMES = EXPRESSION_NAMES  # the loader checks against the same names


def eval_component(value, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A velocity component: a number, or an expression in x and y (validated by the loader)."""
    if isinstance(value, str):
        out = eval(value, {"__builtins__": {}}, dict(_EXPR_NAMES, x=x, y=y))  # noqa: S307
        return np.broadcast_to(np.asarray(out, dtype=np.float64), x.shape).copy()
    return np.full(x.shape, float(value))


def inside(body: Body, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    if body.shape == "box":
        return (x >= body.min[0]) & (x < body.max[0]) & (y >= body.min[1]) & (y < body.max[1])
    if body.shape == "circle":
        cx, cy = body.center
        return (x - cx) ** 2 + (y - cy) ** 2 < body.radius**2
    # polygon: even-odd ray casting
    vx = np.array([v[0] for v in body.vertices])
    vy = np.array([v[1] for v in body.vertices])
    result = np.zeros(x.shape, dtype=bool)
    j = len(vx) - 1
    for i in range(len(vx)):
        crosses = (vy[i] > y) != (vy[j] > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xint = (vx[j] - vx[i]) * (y - vy[i]) / (vy[j] - vy[i]) + vx[i]
        result ^= crosses & (x < xint)
        j = i
    return result


@dataclass
class Seeded:
    x: np.ndarray  # (n, 2) positions
    v: np.ndarray  # (n, 2) velocities
    volume: np.ndarray  # (n,) initial volumes
    lattice: np.ndarray  # (n, 2) positions before jitter (the lattice sites)
    t_emit: np.ndarray | None = None  # (n,) when each particle appears (a phase with emit)


def seed_phase(scn: Scenario, phase_index: int) -> Seeded:
    phase = scn.phases[phase_index]
    h = scn.domain.h
    ppc = scn.particles_per_cell(phase)  # the phase's own, else numerics'
    dp = h / ppc
    nx, ny = scn.domain.cells
    # only the lattice rows and columns that the phase's bounding box touches
    x0, y0, x1, y1 = _union_bbox(phase.bodies)
    i0, i1 = max(int(np.floor(x0 / dp)) - 1, 0), min(int(np.ceil(x1 / dp)) + 1, nx * ppc)
    j0, j1 = max(int(np.floor(y0 / dp)) - 1, 0), min(int(np.ceil(y1 / dp)) + 1, ny * ppc)
    gx, gy = np.meshgrid(
        (np.arange(i0, i1) + 0.5) * dp, (np.arange(j0, j1) + 0.5) * dp, indexing="ij"
    )
    px, py = gx.ravel(), gy.ravel()
    taken = np.zeros(px.shape, dtype=bool)
    vel = np.zeros((px.size, 2))
    for body in phase.bodies:
        new = inside(body, px, py) & ~taken
        if new.any():
            vel[new, 0] = eval_component(body.velocity[0], px[new], py[new])
            vel[new, 1] = eval_component(body.velocity[1], px[new], py[new])
        taken |= new
    lattice = np.stack([px[taken], py[taken]], axis=1)
    vel = vel[taken]
    pos = lattice.copy()
    jitter = scn.numerics.seed_jitter
    if jitter > 0 and len(pos):
        rng = np.random.default_rng([scn.numerics.seed, phase_index])
        pos += rng.uniform(-jitter, jitter, size=pos.shape) * dp
        pos[:, 0] = np.clip(pos[:, 0], 0.0, scn.domain.size[0])
        pos[:, 1] = np.clip(pos[:, 1], 0.0, scn.domain.size[1])
    if phase.emit is not None:  # one batch of the bodies per emission time
        times = np.array(phase.emit.times())
        k = len(times)
        # a batch holds the bodies' area exactly (a layer thinner than the lattice spacing
        # would otherwise carry one whole row): the flux is area / every at any resolution.
        # A source's bodies are taken not to overlap.
        vol = sum(b.area() for b in phase.bodies) / len(pos) if len(pos) else dp * dp
        return Seeded(
            x=np.tile(pos, (k, 1)),
            v=np.tile(vel, (k, 1)),
            volume=np.full(k * len(pos), vol),
            lattice=np.tile(lattice, (k, 1)),
            t_emit=np.repeat(times, len(pos)),
        )
    return Seeded(x=pos, v=vel, volume=np.full(len(pos), dp * dp), lattice=lattice)


def _union_bbox(bodies) -> tuple[float, float, float, float]:
    boxes = np.array([b.bbox() for b in bodies])
    return boxes[:, 0].min(), boxes[:, 1].min(), boxes[:, 2].max(), boxes[:, 3].max()

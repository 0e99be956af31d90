"""The typed, immutable Scenario that every other module reads.

`sandbox.scenario` turns YAML into these objects (defaults filled in, validated); the engine,
observe, runner and CLI read them and never look at raw YAML. One concept, one name: each
attribute is spelled exactly as its YAML key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from sandbox.methods import antilocking, color_modes, materials, observers
from sandbox.methods.drag import SHIPPED

ARCHES = ("cpu", "gpu", "cuda", "vulkan", "metal", "opengl")  # Taichi backends (--arch)


def arch_problem(arch: str) -> str | None:
    """The one-line complaint about an --arch that Taichi has no backend for, or None."""
    return (
        None if arch in ARCHES else (f"--arch: expected one of {', '.join(ARCHES)}, found {arch!r}")
    )


SIDES = ("left", "right", "bottom", "top")
BOUNDARY_KINDS = ("slip", "no_slip", "open")
WALL_KINDS = ("slip", "no_slip")  # the kinds a side may give one phase (open: all of them)
SHAPES = ("linear", "gimp", "quadratic")
UPDATES = ("usl", "musl")
TRANSFERS = ("pic", "flip", "apic")
PRECISIONS = ("f64", "f32")
# the shipped material laws: the registry in methods/materials/ (Taichi-free), one file each
# (materials.names(): with those registered since)
MODELS = materials.names()
# the names a velocity expression in x and y may use: the loader checks an expression against
# them and the seeder evaluates it with them
EXPRESSION_NAMES: dict[str, Any] = {
    "pi": np.pi,
    "e": np.e,
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "exp": np.exp,
    "log": np.log,
    "sqrt": np.sqrt,
    "abs": np.abs,
    "tanh": np.tanh,
    "sinh": np.sinh,
    "cosh": np.cosh,
    "arctan": np.arctan,
    "where": np.where,
    "minimum": np.minimum,
    "maximum": np.maximum,
}
# the shipped drag schemes: the registry in methods/drag/ (Taichi-free), one file each; a scene
# may also name its own, FILE.py:FUNCTION beside it (methods/drag/user.py)
SCHEMES = SHIPPED
# the anti-locking methods, one name each: the registry in methods/antilocking.py, which the
# loader, the live switch and play's m key read (auto, the default, per phase: smoothed for a
# fluid, cell_average for every other phase)
ANTI_LOCKING_METHODS = antilocking.names()
# the older names, still accepted wherever a method is named (anti_locking_method was cell and
# smooth, anti_locking cell_average and smoothed: two names for one method)
ANTI_LOCKING_ALIASES = antilocking.aliases()
ANTI_LOCKING = ("none",) + ANTI_LOCKING_METHODS  # anti_locking: the method in use
# any accepted name -> the method's one name; the loader and the live switch both read it
METHOD_IN_USE = {**{m: m for m in ANTI_LOCKING_METHODS}, **ANTI_LOCKING_ALIASES}
# the colour modes (render.color_by): the registry in methods/color_modes.py, in the c key's order
COLOR_BY = color_modes.names()
# how particle-based SVF evaluates the other phase's volume fraction at a particle
PHI_AT_PARTICLE = ("nodal", "cell_linear")
# a pore fluid's relative permeability: k_r = S or S^3 (interaction.relative_permeability)
RELATIVE_PERMEABILITY = ("linear", "cubic")


@dataclass(frozen=True)
class Domain:
    size: tuple[float, float]
    cells: tuple[int, int]

    @property
    def h(self) -> float:
        return self.size[0] / self.cells[0]


@dataclass(frozen=True)
class Time:
    end: float
    dt: float | None  # None means automatic (CFL and the other limits)
    cfl: float
    output_every: float


@dataclass(frozen=True)
class Numerics:
    shape: str = "linear"
    particles_per_cell: int = 2
    update: str = "musl"
    transfer: str = "flip"
    flip_ratio: float = 0.99
    precision: str = "f64"
    seed_jitter: float = 0.0
    seed: int = 0
    damping: float = 0.0  # nodal velocity damping rate [1/s]: v <- v exp(-damping dt)


@dataclass(frozen=True)
class Material:
    model: str
    density: float
    bulk_modulus: float
    shear_modulus: float = 0.0
    viscosity: float = 0.0
    # a fluid's pressure stops at zero where it would go into tension (unsaturated flow without
    # suction: engine/docs/seepage.md); on by default, the seepage scenes' pore water resolved
    tension_cutoff: bool = True  # fluid only (the engine reads it for fluids alone)
    friction_angle: float = 0.0  # degrees; elastoplastic only
    cohesion: float = 0.0  # elastoplastic only
    dilatancy_angle: float = 0.0  # degrees; elastoplastic only
    # a registered law's own parameters, beyond the fields above (methods/materials/)
    params: tuple[tuple[str, Any], ...] = ()

    def param(self, name: str) -> Any:
        """A parameter of the material's law: a field above, or one of its own (params)."""
        for key, value in self.params:
            if key == name:
                return value
        return getattr(self, name)


@dataclass(frozen=True)
class Body:
    shape: str  # box | circle | polygon
    min: tuple[float, float] | None = None
    max: tuple[float, float] | None = None
    center: tuple[float, float] | None = None
    radius: float | None = None
    vertices: tuple[tuple[float, float], ...] | None = None
    # each component a number or an expression in x, y (numpy: sin, cos, exp, sqrt, pi, ...)
    velocity: tuple[float | str, float | str] = (0.0, 0.0)

    def bbox(self) -> tuple[float, float, float, float]:
        if self.shape == "box":
            return (self.min[0], self.min[1], self.max[0], self.max[1])
        if self.shape == "circle":
            cx, cy = self.center
            r = self.radius
            return (cx - r, cy - r, cx + r, cy + r)
        xs = [v[0] for v in self.vertices]
        ys = [v[1] for v in self.vertices]
        return (min(xs), min(ys), max(xs), max(ys))

    def area(self) -> float:
        if self.shape == "box":
            return (self.max[0] - self.min[0]) * (self.max[1] - self.min[1])
        if self.shape == "circle":
            return math.pi * self.radius**2
        v = self.vertices  # the shoelace formula
        return 0.5 * abs(sum(v[i][0] * v[i - 1][1] - v[i - 1][0] * v[i][1] for i in range(len(v))))


@dataclass(frozen=True)
class Surcharge:
    """A pressure on the top surface of a phase (its topmost particle in each lattice column),
    ramped linearly from 0 over `ramp` (0: applied at once)."""

    pressure: float
    ramp: float = 0.0


@dataclass(frozen=True)
class Emit:
    """A source: the phase's bodies are seeded again every `every` seconds from `start` to
    `end` (a batch at start, and one each interval after it while the time is <= end): rain,
    when the body is a thin layer at the top of the box falling at its body velocity."""

    every: float
    end: float
    start: float = 0.0

    def times(self) -> list[float]:
        n = int(math.floor((self.end - self.start) / self.every + 1e-9)) + 1
        return [self.start + k * self.every for k in range(n)]


@dataclass(frozen=True)
class Geostatic:
    """A gravity-settling phase before t = 0 (Simulation.settle): the named phases alone (the
    others held inactive, sources not yet emitted) under gravity, ramped linearly from 0 over
    `ramp`, with nodal velocity damping `damping` [1/s], until their largest particle speed is
    at most `speed` (checked once the ramp is complete; 0: never) or `duration` has passed;
    then their velocities are set to zero (stresses, strains and positions kept) and the
    clock starts at t = 0 with every phase."""

    phases: tuple[str, ...]
    duration: float
    damping: float = 10.0
    ramp: float = 0.0
    speed: float = 0.0


@dataclass(frozen=True)
class Initial:
    """How the scene starts: as seeded (stress-free, at rest), or after `geostatic` settling."""

    geostatic: Geostatic | None = None


@dataclass(frozen=True)
class Phase:
    name: str
    material: Material
    bodies: tuple[Body, ...]
    fixed: bool = False
    # the particles stand for (1 - porosity) of their lattice cell volume (a porous skeleton)
    porosity: float = 0.0
    surcharge: Surcharge | None = None
    emit: Emit | None = None
    # the phase's own seeding density (particles per cell and direction); None: numerics'.
    # Pore water spreads by 1/n as it enters a stone: 2 x 2 leaves it 0.8 a cell and
    # direction there, too few to resolve its flow (engine/docs/seepage.md)
    particles_per_cell: int | None = None


@dataclass(frozen=True)
class Pair:
    """The coupling of two phases: either `drag`, or `hydraulic_conductivity` (exactly one of
    the two is given; the other stays None). `porosity` goes with the conductivity: the pair's
    porous phase's porosity if given (it must equal it), needed where neither phase is porous."""

    phases: tuple[str, str]
    drag: float | None = None
    hydraulic_conductivity: float | None = None
    porosity: float | None = None


@dataclass(frozen=True)
class Interaction:
    scheme: str = "none"
    # drag, hydraulic_conductivity and porosity: the default for every pair of phases (the
    # conductivity converts with the pair's porous phase's porosity, coupling_porosity)
    drag: float = 0.0
    hydraulic_conductivity: float | None = None
    porosity: float | None = None
    volume_constraint: bool = True
    pairs: tuple[Pair, ...] = ()
    constraint_modulus: float | None = None  # None: the engine chooses
    phi_at_particle: str | None = None  # one of PHI_AT_PARTICLE; None: the scheme's
    # default (engine/interaction.py: cell_linear for svf_capped, else nodal)
    # a fluid in the pores of porous phases: its volume fraction follows the pore space, its
    # continuity is the mixture's, and the pore pressure is shared with the skeleton
    # (engine/docs/seepage.md); false keeps the naive model (each phase its own continuity)
    pore_pressure: bool = True
    # a pore fluid's pressure measure set each step to its volume-weighted nodal average
    pore_pressure_smoothing: bool = False
    # a pore fluid's relative permeability in partly filled pores, k_r = S (linear) or S^3
    # (cubic), S its nodal saturation of the pore space (svf_node; engine/docs/seepage.md)
    relative_permeability: str = "linear"


@dataclass(frozen=True)
class Render:
    color_by: str = "phase"
    size: tuple[int, int] = (768, 384)  # pixels, rounded to multiples of 16 when drawn
    fps: int = 30  # video frames per second; one frame per output
    grid_lines: bool = False  # draw the cell lines (cell crossing shows)
    color_range: tuple[float, float] | None = None  # scale of color_by; None: from the scene


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    domain: Domain
    time: Time
    gravity: tuple[float, float]
    numerics: Numerics
    # side -> a kind, or a mapping phase name -> slip / no_slip (wall_kind reads it per phase)
    boundaries: Mapping[str, str | Mapping[str, str]]
    phases: tuple[Phase, ...]
    interaction: Interaction
    anti_locking: str  # the method in use: none, auto, cell_average, jbar, ...
    render: Render
    metrics: Mapping[str, Mapping[str, Any]]
    source: str = "<memory>"  # the file it came from (for messages)
    # the method anti_locking: true turns on (and a live switch to true): auto (per phase:
    # smoothed for fluids, cell_average for the others), cell_average, jbar, smoothed or bbar
    anti_locking_method: str = "auto"
    # the particle's own share of its volumetric strain under anti-locking, in fluids and
    # elastoplastic phases (0: the pure average of the seed)
    anti_locking_stabilization: float = 0.3
    initial: Initial = field(default_factory=Initial)  # a geostatic start, or as seeded
    resolved: Mapping[str, Any] = field(default_factory=dict, compare=False)  # plain-data form
    # what the loader warns about: a combination that runs but is known to go wrong, each line
    # naming what works (summary.json's warnings and stderr carry them)
    warnings: tuple[str, ...] = field(default=(), compare=False)

    def phase(self, name: str) -> Phase:
        for p in self.phases:
            if p.name == name:
                return p
        raise KeyError(name)

    def particles_per_cell(self, phase: "Phase | str | int") -> int:
        """A phase's seeding density: its own particles_per_cell, else numerics'."""
        if isinstance(phase, str):
            phase = self.phase(phase)
        elif isinstance(phase, int):
            phase = self.phases[phase]
        return phase.particles_per_cell or self.numerics.particles_per_cell

    def spacing(self, phase: "Phase | str | int") -> float:
        """A phase's particle lattice spacing d_p = h / its particles_per_cell."""
        return self.domain.h / self.particles_per_cell(phase)

    def walls(self) -> dict[str, tuple[str, ...]]:
        """side -> the kind each phase meets there, in phase order (see wall_kind)."""
        return {
            side: tuple(wall_kind(self.boundaries[side], ph) for ph in self.phases)
            for side in SIDES
        }


def wall_kind(boundary: str | Mapping[str, str], phase: Phase) -> str:
    """The condition a side imposes on one phase. A side given per phase (a mapping phase name
    -> slip / no_slip) gives each named phase its kind and the others slip. A side given as one
    kind gives it to every phase, except that a fluid (a law the registry marks fluid) slips along a
    no_slip side: a no_slip wall pins the solids, while for a fluid it removes only the normal
    flow (an impermeable base under a soil holds the soil and lets the pore water move along
    it). A fluid to be pinned is named: {water: no_slip}."""
    if isinstance(boundary, Mapping):
        return boundary.get(phase.name, "slip")
    if boundary == "no_slip" and materials.get(phase.material.model).fluid:
        return "slip"
    return boundary


POROSITY_TOL = 1e-12


class PorosityError(ValueError):
    """A coupling whose porosity cannot be decided: `path` is the key it concerns (for messages
    that name where a file went wrong), `message` the rest of the line."""

    def __init__(self, path: str, message: str):
        super().__init__(f"{path}: {message}")
        self.path, self.message = path, message


def coupling_porosity(
    pair: tuple[tuple[str, int, float], tuple[str, int, float]],
    given: float | None,
    key: str,
    where: str,
) -> float:
    """The porosity n with which a pair's hydraulic conductivity becomes its drag coefficient:
    that of the pair's porous phase (phases[].porosity > 0), the one the phase's particles and
    the observers use too. A porosity given with the coupling (`given`, at `key`:
    interaction.porosity or the pair's) must equal it within POROSITY_TOL; where neither phase
    is porous the given one is n and must be there (`where`: the coupling's key). `pair`: each
    phase's (name, index, porosity). PorosityError otherwise."""
    names = f"{pair[0][0]}-{pair[1][0]}"
    porous = [p for p in pair if p[2] > 0]
    if not porous:
        if given is None:
            raise PorosityError(
                where,
                f"expected porosity with hydraulic_conductivity for the "
                f"pair {names} (neither phase is porous), found none",
            )
        return float(given)
    if len(porous) == 2 and abs(porous[0][2] - porous[1][2]) > POROSITY_TOL:
        (a, ia, na), (b, ib, nb) = porous
        raise PorosityError(
            where,
            f"expected one porosity in the pair {names} (a hydraulic "
            f"conductivity converts with the porous phase's), found "
            f"phases[{ia}].porosity = {na:g} ({a}) and "
            f"phases[{ib}].porosity = {nb:g} ({b}): couple them by drag",
        )
    name, index, n = porous[0]
    if given is not None and abs(given - n) > POROSITY_TOL:
        raise PorosityError(
            key,
            f"expected {n:g}, the porosity of phase {name!r} "
            f"(phases[{index}].porosity), found {given:g}: the hydraulic "
            f"conductivity converts with the porous phase's porosity "
            f"(leave {key} out, or make it equal)",
        )
    return float(n)


# The scene metrics a scenario may ask for (`metrics:` mapping observer -> params): views of the
# observer registry (sandbox/methods/observers.py), for the readers that want plain tables.
# METRIC_PARAMS: observer -> {param: (type, required)}; a str parameter names a phase.
# METRIC_FIGURES: observer -> the figures it may write into summary.json's `metrics`.
METRIC_PARAMS: dict[str, dict[str, tuple[type, bool]]] = {
    o.name: {p.name: (p.type, p.required) for p in o.params} for o in observers.entries()
}
METRIC_FIGURES: dict[str, tuple[str, ...]] = {o.name: o.figures for o in observers.entries()}

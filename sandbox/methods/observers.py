"""The observers a scene's `metrics:` may name, declared once: each one's parameters and how
they are checked, the figures it writes into summary.json's `metrics`, the one it shows live,
a line saying what it measures, and the class in sandbox/observe.py that computes it (imported
only when a run builds it). The scenario validator, `sandbox play`'s metric line, the docs'
lists and the tests read this table; model.METRIC_PARAMS, model.METRIC_FIGURES and
observe.OBSERVERS are views of it.

Taichi-free and numpy-free, so that `sandbox validate` reads it without the engine or the
observers' code. Adding an observer is its class in observe.py and one entry here.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

# how a parameter is checked (scenario.py): phase, the name of one of the scene's phases;
# number, any number; window, [t0, t1], two times >= 0 with t0 < t1
KINDS = {"phase": str, "number": float, "window": tuple}


@dataclass(frozen=True)
class Param:
    name: str
    kind: str  # one of KINDS
    required: bool = True
    summary: str = ""

    @property
    def type(self) -> type:
        return KINDS[self.kind]


@dataclass(frozen=True)
class ObserverEntry:
    """An observer. figures: every figure it may write, in its order; a name with <alpha>,
    <beta> or <phase> is a template the parameter of that name fills in (figures_for). optional:
    those of them written only when the run gets far enough (the others are always written,
    NaN where a run does not reach what they measure). headline: the figure `sandbox play`
    shows live (None: the first). distinct: parameters that must name different phases.
    min_phases: the fewest phases a scene must have for it (its reason in `why`). cls: the
    class in sandbox/observe.py that computes it."""

    name: str
    summary: str
    params: tuple[Param, ...]
    figures: tuple[str, ...]
    cls: str
    optional: tuple[str, ...] = ()
    headline: str | None = None
    distinct: tuple[str, ...] = ()
    min_phases: int = 1
    why: str = ""

    def __post_init__(self):
        for f in self.optional + ((self.headline,) if self.headline else ()):
            if f not in self.figures:
                raise ValueError(f"{self.name}: {f!r} is not one of its figures")
        for p in self.params:
            if p.kind not in KINDS:
                raise ValueError(f"{self.name}.{p.name}: kind {p.kind!r}, not one of {list(KINDS)}")

    def param(self, name: str) -> Param:
        return next(p for p in self.params if p.name == name)

    def figures_for(self, params: dict | None, which: tuple[str, ...] | None = None) -> tuple:
        """Its figures (or `which` of them) with the phase names of `params` filled in."""
        params = params or {}
        out = []
        for f in self.figures if which is None else which:
            for role in ("alpha", "beta", "phase"):
                f = f.replace(f"<{role}>", str(params.get(role, role)))
            out.append(f)
        return tuple(out)

    def live_figure(self, params: dict | None) -> str:
        """The figure `sandbox play` shows as the run stands."""
        return self.figures_for(params, (self.headline or self.figures[0],))[0]

    def implementation(self):
        """The observer's class (imports sandbox.observe, numpy's code)."""
        return getattr(importlib.import_module("sandbox.observe"), self.cls)


def _phase(name: str, summary: str) -> Param:
    return Param(name, "phase", summary=summary)


def _number(name: str, summary: str) -> Param:
    return Param(name, "number", required=False, summary=summary)


_FLUID = _phase("phase", "the pore fluid")
_STONE = _phase("stone", "the porous stone it flows through")
_SOIL = _phase("soil", "the porous soil it saturates")
_FIELD = (
    "pressure_field_error",
    "pressure_field_error_rows",
    "pressure_field_error_within",
    "pressure_field_error_stone",
)

SHIPPED: tuple[ObserverEntry, ...] = (
    ObserverEntry(
        "free_fall",
        "a falling block's mean velocity against v0 + g t",
        (_phase("phase", "the falling phase"),),
        ("velocity_error",),
        "FreeFall",
    ),
    ObserverEntry(
        "momentum",
        "the drift of the total momentum, inside plus outflow",
        (),
        ("momentum_drift",),
        "Momentum",
    ),
    ObserverEntry(
        "hydrostatic",
        "a resting column's pressure against rho g (H - z)",
        (
            _phase("phase", "the column"),
            _number("settle_time", "accepted and not read: its figures are the end's"),
        ),
        ("pressure_error", "pressure_noise", "residual_speed"),
        "Hydrostatic",
    ),
    ObserverEntry(
        "vibrating_bar",
        "a bar's first-mode frequency against the plane-strain theory",
        (_phase("phase", "the bar"),),
        ("frequency_error", "frequency"),
        "VibratingBar",
    ),
    ObserverEntry(
        "surge_front",
        "a dam break's front against Martin and Moyce (1952)",
        (
            _phase("phase", "the released water"),
            _number("width", "the column's width a (default: the body's)"),
            _number("gate_lag", "the gate's delay in T (default: GATE_LAG)"),
        ),
        ("front_shift", "front_error", "front_error_raw"),
        "SurgeFront",
        headline="front_error",
    ),
    ObserverEntry(
        "drag_relaxation",
        "two bodies coupled by drag against the rigid-body solution",
        (_phase("alpha", "the moving body"), _phase("beta", "the other body")),
        (
            "E2.<alpha>",
            "E2_rel.<alpha>",
            "E2.<beta>",
            "E2_rel.<beta>",
            "shared_volume",
            "tau",
            "terminal_velocity_error",
        ),
        "DragRelaxation",
        optional=("terminal_velocity_error",),
        headline="E2_rel.<alpha>",
        distinct=("alpha", "beta"),
    ),
    ObserverEntry(
        "saturation",
        "the largest nodal saturation at the end",
        (),
        ("max_saturation",),
        "Saturation",
        min_phases=2,
        why="the engine keeps nodal volume fractions only where phases meet",
    ),
    ObserverEntry(
        "pore_pressure",
        "the pore pressure in a stone against the hydrostatic",
        (_FLUID, _STONE),
        ("pore_pressure_error",),
        "PorePressure",
    ),
    ObserverEntry(
        "darcy",
        "a falling-head permeameter's outflow against Darcy's law",
        (
            _FLUID,
            _STONE,
            _number("transient", "the start-up left out (default: from the scene)"),
        ),
        (
            "darcy_ratio",
            "drainage_rate",
            "darcy_rate",
            "darcy_after",
            "darcy_ratio_spread",
            *_FIELD,
            "darcy_flux_ratio",
            "stone_fill",
            "stone_expansion",
        ),
        "Darcy",
    ),
    ObserverEntry(
        "consolidation",
        "a loaded saturated soil's pore pressure against Terzaghi",
        (_FLUID, _SOIL),
        (
            "consolidation_error",
            "consolidation_error.0.05",
            "consolidation_error.0.2",
            "consolidation_error.0.5",
            "settlement_error",
            "consolidation_scatter.0.05",
            "consolidation_scatter.0.2",
            "consolidation_scatter.0.5",
        ),
        "Consolidation",
        optional=(
            "consolidation_scatter.0.05",
            "consolidation_scatter.0.2",
            "consolidation_scatter.0.5",
        ),
    ),
    ObserverEntry(
        "undrained",
        "a closed loaded column's pore pressure against Skempton's B",
        (
            _FLUID,
            _SOIL,
            _number(
                "settle_time",
                "the time from which the pressure is averaged (default: the ramp and two periods)",
            ),
        ),
        ("undrained_ratio", "undrained_ratio_spread", "skempton_B"),
        "Undrained",
    ),
    ObserverEntry(
        "cantilever",
        "a clamped beam's tip deflection against Timoshenko's",
        (_phase("phase", "the beam"),),
        (
            "tip_deflection_ratio",
            "tip_deflection_ratio_eb",
            "tip_deflection",
            "beam_theory_deflection",
            "euler_bernoulli_deflection",
            "residual_speed",
        ),
        "Cantilever",
    ),
    ObserverEntry(
        "leveling",
        "a tilted free surface levelling, or held by a yield stress",
        (_phase("phase", "the levelling material"),),
        ("surface_slope", "surface_flatness", "residual_speed", "yield_slope"),
        "Leveling",
    ),
    ObserverEntry(
        "filter",
        "water over a porous stone: its surface and wetting front",
        (_phase("phase", "the water"), _STONE),
        (
            "surface_flatness",
            "penetration_spread",
            "penetration_time",
            "residual_speed",
            *_FIELD,
        ),
        "Filter",
    ),
    ObserverEntry(
        "embankment",
        "seepage through an earth embankment: its front and toe",
        (_FLUID, _SOIL),
        (
            "front_position",
            "front_time.25",
            "front_time.50",
            "front_time.75",
            "breakthrough_time",
            "toe_displacement",
            "toe_displacement_max",
            "crest_settlement",
        ),
        "Embankment",
    ),
    ObserverEntry(
        "infiltration",
        "rain into a soil slope: how deep it gets, how far the face slides",
        (_phase("phase", "the rain"), _SOIL),
        (
            "infiltration_depth",
            "infiltration_fraction",
            "infiltration_time.50",
            "infiltration_time.90",
            "slide_displacement",
            "slide_displacement_max",
        ),
        "Infiltration",
    ),
    ObserverEntry(
        "pressure_scatter",
        "the noise of a phase's particle pressures about 2 x 2-cell planes",
        (
            _phase("phase", "the phase"),
            Param("window", "window", required=False, summary="[t0, t1], the outputs averaged"),
        ),
        ("pressure_scatter.<phase>", "pressure_scatter_samples"),
        "PressureScatter",
    ),
)
_REGISTRY = {o.name: o for o in SHIPPED}


def names() -> tuple[str, ...]:
    return tuple(_REGISTRY)


def get(name: str) -> ObserverEntry:
    return _REGISTRY[name]


def entries() -> tuple[ObserverEntry, ...]:
    return tuple(_REGISTRY.values())


def table() -> str:
    """The observers as a Markdown table (`sandbox list observers`; docs/scenarios.md holds it,
    and tests/methods/test_registries.py checks that the page's is this one)."""
    rows = [
        "| observer | parameters | figures | what it measures |",
        "|---|---|---|---|",
    ]
    for o in SHIPPED:
        params = ", ".join(f"`{p.name}`" + ("" if p.required else " (optional)") for p in o.params)
        figures = ", ".join(
            f"`{f}`" + (" (if reached)" if f in o.optional else "") for f in o.figures
        )
        rows.append(f"| `{o.name}` | {params or '-'} | {figures} | {o.summary} |")
    return "\n".join(rows) + "\n"

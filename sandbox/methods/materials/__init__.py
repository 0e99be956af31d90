"""The material laws (docs/theory/two-phase-mpm.md#the-constitutive-law; engine/materials.py
compiles them), one file each, and the registry the other layers read: the scenario validator takes
each law's parameters and their checks from here, the engine its code and what it compiles, the
renderer its colours. Taichi-free, so that the loader and `sandbox validate` read them without
starting the engine.

Adding a law is one new file here, declaring LAW, and its module's name in SHIPPED. The file
holds all of the law: its parameters and their checks, the per-phase coefficients the engine
stores for it, and its Taichi functions, built by a factory (LAW.taichi) that imports Taichi only
when a scene of the law is built: an `update` of the particle's own kinematics (neo_hookean's
deformation gradient) and a `stress` (the return mapping, the tension cut-off, the stress from
F), which engine/materials.py's Materials._constitutive and _stress call for the laws a scene
uses. Every law shares the volumetric part p = -K e, the hypoelastic deviator (unless its
update replaces it) and the viscous part.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field
from typing import Callable

REQUIRED = "required"  # a parameter's default: the scene must give it
# what a parameter's value may be (the validator's check for each kind)
KINDS = ("positive", "nonnegative", "bool", "angle")


@dataclass(frozen=True)
class Param:
    """A parameter a law takes beyond every law's density, bulk_modulus and viscosity: its
    name, its kind (KINDS: positive, nonnegative, a bool, an angle in degrees in [0, 90)), and
    its default (REQUIRED: none)."""

    name: str
    kind: str
    default: object = REQUIRED
    doc: str = ""


# every law's parameters (the kind, the default)
COMMON = (
    Param("density", "positive", doc="kg/m^3"),
    Param("bulk_modulus", "positive", doc="Pa"),
    Param("viscosity", "nonnegative", 0.0, doc="Pa s; its explicit limit enters the time step"),
)


@dataclass(frozen=True)
class Law:
    """A material law: what it is and what its phases compile.

    parameters: those it takes beyond COMMON. fluid: no shear stiffness (G = 0: the
    deviatoric stress stays 0); a fluid slips along a plain no_slip side, fills a skeleton's
    pores, and anti-locking's auto smooths it. stabilised: anti-locking's stabilising share
    acts on its phases (nothing else holds their averaged modes: a fluid, or a plastic law at
    yield). compiles: the engine's compile-time effects a phase of it turns on
    (return_mapping, deformation_gradient; summary.json's compiled_effects lists them). check:
    cross-parameter rules, values -> [(key or "", message)], a key "" meaning the material.
    palette: the colours of its phases (render colour by phase, in order of appearance).
    coefficients, values, taichi: what the engine stores and compiles for it (the module's
    docstring)."""

    name: str
    summary: str
    parameters: tuple[Param, ...] = ()
    fluid: bool = False
    stabilised: bool = False
    compiles: tuple[str, ...] = ()
    check: Callable[[dict], list[tuple[str, str]]] | None = None
    palette: tuple[tuple[int, int, int], ...] = field(default=())
    # the per-phase coefficients the engine stores for the law (a field mat_<name> each), and
    # their values from a resolved material
    coefficients: tuple[str, ...] = ()
    values: Callable | None = None
    # () -> an object whose `update(sim, p, ph, F_inc, al)` (returns 1 where it replaces the
    # hypoelastic deviator) and `stress(sim, p, ph, tau, p_el)` (returns tau, p_el) are Taichi
    # functions; either may be None
    taichi: Callable | None = None


# the shipped laws, in the order of their compile-time codes
SHIPPED = ("fluid", "elastic", "elastoplastic", "neo_hookean")
_REGISTRY: dict[str, Law] = {}
for _module in SHIPPED:
    _law = importlib.import_module(f"{__name__}.{_module}").LAW
    _REGISTRY[_law.name] = _law


def wave_speed(bulk_modulus: float, shear_modulus: float, density: float) -> float:
    """The P-wave speed sqrt((K + 4G/3) / rho): the CFL limit's material part, every law's."""
    return math.sqrt((bulk_modulus + 4.0 * shear_modulus / 3.0) / density)


def coefficient_names() -> tuple[str, ...]:
    """Every law's per-phase coefficients, in registry order (each a field mat_<name>)."""
    return tuple(c for law in _REGISTRY.values() for c in law.coefficients)


def register(law: Law) -> None:
    """Add a law to the registry (after the shipped ones, whose names it cannot take): the
    loader, the engine and the renderer then take it as they take those (a law's own
    parameters reach the engine through Material.params)."""
    if law.name in SHIPPED:
        raise ValueError(f"{law.name}: a shipped law's name")
    _REGISTRY[law.name] = law


def names() -> tuple[str, ...]:
    """Every law a scene may name now: the shipped ones, then those registered since."""
    return tuple(_REGISTRY)


def get(name: str) -> Law:
    return _REGISTRY[name]


def code(name: str) -> int:
    """The compile-time code of a law (its place in the registry)."""
    return list(_REGISTRY).index(name)


def compiles(name: str, effect: str) -> bool:
    return effect in _REGISTRY[name].compiles


def table() -> str:
    """The laws as a Markdown table (`sandbox list materials`; docs/scenarios.md holds it, and
    tests/methods/test_registries.py checks that the page's is this one)."""

    words = {"positive": "> 0", "nonnegative": ">= 0", "bool": "true or false"}
    words["angle"] = "degrees in [0, 90)"

    def param(p: Param) -> str:
        given = "required" if p.default == REQUIRED else f"default {str(p.default).lower()}"
        return f"`{p.name}` ({words[p.kind]}, {given})"

    rows = [
        "| model | what it is | parameters |",
        "|---|---|---|",
        "| every law | | " + ", ".join(param(p) for p in COMMON) + " |",
    ]
    for law in _REGISTRY.values():
        params = ", ".join(param(p) for p in law.parameters) or "-"
        rows.append(f"| `{law.name}` | {law.summary} | {params} |")
    return "\n".join(rows) + "\n"

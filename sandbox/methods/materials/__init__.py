"""The material laws (physics.md section 2; engine/materials.py compiles them), one file each,
and the registry the other layers read: the scenario validator takes each law's parameters and
their checks from here, the engine its code and what it compiles, the renderer its colours.
Taichi-free, so that the loader and `sandbox validate` read them without starting the engine.

Adding a law is one new file here, declaring LAW, and its module's name in SHIPPED; its
Taichi update and stress go into engine/materials.py (Materials._constitutive and _stress
branch on what the law declares it compiles).
"""

from __future__ import annotations

import importlib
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
    palette: the colours of its phases (render colour by phase, in order of appearance)."""

    name: str
    summary: str
    parameters: tuple[Param, ...] = ()
    fluid: bool = False
    stabilised: bool = False
    compiles: tuple[str, ...] = ()
    check: Callable[[dict], list[tuple[str, str]]] | None = None
    palette: tuple[tuple[int, int, int], ...] = field(default=())


# the shipped laws, in the order of their compile-time codes
SHIPPED = ("fluid", "elastic", "elastoplastic", "neo_hookean")
_REGISTRY: dict[str, Law] = {}
for _module in SHIPPED:
    _law = importlib.import_module(f"{__name__}.{_module}").LAW
    _REGISTRY[_law.name] = _law


def names() -> tuple[str, ...]:
    return tuple(_REGISTRY)


def get(name: str) -> Law:
    return _REGISTRY[name]


def code(name: str) -> int:
    """The compile-time code of a law (its place in the registry)."""
    return list(_REGISTRY).index(name)


def compiles(name: str, effect: str) -> bool:
    return effect in _REGISTRY[name].compiles

"""The drag schemes (docs/theory/fractions-and-drag.md#the-six-schemes), one file each, and the
registry every other layer reads: the scenario validator, the live switch, `sandbox play`'s keys,
bench, study and the lessons take the names from here. Taichi-free: a node-based scheme's drag
factor is a plain function the engine compiles as a Taichi function (ti.func) when a scene uses it.

Adding a scheme is one new file here, declaring SCHEME, and its module's name in SHIPPED. A
learner's own node-based scheme sits in a file beside the scene (user.py,
docs/write-a-scheme.md) and is registered when the scene loads.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Callable

BASED = ("none", "node", "particle")


@dataclass(frozen=True)
class Scheme:
    """A drag scheme: what it is, and what its step variant compiles.

    based: none (no drag), node (the drag integrated at the nodes, together with the step's
    forces: unconditionally stable) or particle (one-sided particle sums, explicit: a dt
    limit). svf: the drag scaled by the phases' volume fractions (and, with a hydraulic
    conductivity, mu in the SVF form n gamma_w / ((1 - n) k) instead of the mixture form
    n^2 gamma_w / k). factor (node-based): the nodal drag factor D of a pair,
    factor(phi_a, phi_b, m_a, m_b, mu, vol), vol the node's volume (its shape-function
    integral); a Taichi function body. phi_at_particle (particle-based SVF): how phi^b(x_p)
    is evaluated unless the scene says, nodal or cell_linear; capped: phi^b(x_p) clamped to
    [0, 1]. source: the file a learner's scheme came from (None: shipped)."""

    name: str
    based: str
    svf: bool
    summary: str
    factor: Callable | None = None
    phi_at_particle: str = "nodal"
    capped: bool = False
    source: str | None = None

    @property
    def node(self) -> bool:
        return self.based == "node"

    @property
    def particle(self) -> bool:
        return self.based == "particle"


# the shipped schemes, in the order `sandbox play`'s keys 1 ... 6 take them
SHIPPED = ("none", "bangbang_node", "bangbang_particle", "svf_node", "svf_particle", "svf_capped")
_REGISTRY: dict[str, Scheme] = {}
for _module in SHIPPED:
    _s = importlib.import_module(f"{__name__}.{_module}").SCHEME
    _REGISTRY[_s.name] = _s


def register(scheme: Scheme) -> None:
    """Add a scheme (a learner's, from user.py, which loads a file once a process); a shipped
    scheme's name cannot be taken."""
    old = _REGISTRY.get(scheme.name)
    if old is not None and old.source is None:
        raise ValueError(f"{scheme.name}: a shipped scheme's name")
    _REGISTRY[scheme.name] = scheme


def names() -> tuple[str, ...]:
    """Every scheme a scene may name now: the shipped ones, then those registered since."""
    return tuple(_REGISTRY)


def get(name: str) -> Scheme:
    return _REGISTRY[name]


def code(name: str) -> int:
    """The compile-time code of a scheme (its place in the registry): one step variant each."""
    return list(_REGISTRY).index(name)


def of(code_: int) -> Scheme:
    """The scheme with a compile-time code (read inside ti.static)."""
    return list(_REGISTRY.values())[code_]


def table() -> str:
    """The shipped schemes as a Markdown table (`sandbox list schemes`; docs/schemes.md holds
    it, and tests/methods/test_registries.py checks that the page's is this one)."""
    rows = ["| scheme | where the drag acts | volume fractions | what it is |", "|---|---|---|---|"]
    for name in SHIPPED:
        s = _REGISTRY[name]
        where = {"none": "-", "node": "at the nodes", "particle": "on the particles"}[s.based]
        phi = "-" if s.based == "none" else ("SVF" if s.svf else "bang-bang")
        rows.append(f"| `{s.name}` | {where} | {phi} | {s.summary} |")
    return "\n".join(rows) + "\n"

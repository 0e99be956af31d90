"""The anti-locking methods (docs/theory/anti-locking.md; docs/anti-locking.md), declared once: each
one's name, its compile-time code (engine/antilocking.py compiles it), the older names still
accepted for it, and what it does. The loader (anti_locking, anti_locking_method), the live
switch, `sandbox play`'s m key, the notebook's list and `sandbox list anti_locking` take the
names from here; model.ANTI_LOCKING_METHODS, ANTI_LOCKING_ALIASES and METHOD_IN_USE are views.

Taichi-free (the loader and `sandbox validate` read it). Adding a method is one entry here and
its Taichi function in engine/antilocking.py (AntiLocking._anti_lock branches on the code).
The stabilising share (anti_locking_stabilization) acts on the phases whose law says so
(methods/materials/: fluids and elastoplastic solids).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Method:
    """An anti-locking method. code: its compile-time code (one step variant each; auto's is
    its own where a scene mixes fluids and solids, and otherwise the method it picks). aliases:
    older names accepted for it. method: anti_locking_method may name it (none is only
    anti_locking's: off)."""

    name: str
    code: int
    summary: str
    aliases: tuple[str, ...] = ()
    method: bool = True


SHIPPED: tuple[Method, ...] = (
    Method("none", 0, "off: each particle's own volumetric strain", method=False),
    Method(
        "auto",
        5,
        "per phase: smoothed for a fluid (its pressure noise), cell_average for every other "
        "phase (a solid's locking); compiled as one of them where every moving phase is alike",
    ),
    Method(
        "cell_average",
        1,
        "the elastic volumetric strain averaged over the phase's particles in each cell",
        aliases=("cell",),
    ),
    Method(
        "jbar",
        2,
        "the volumetric strain projected through the nodes and back (grid-projected J-bar)",
    ),
    Method(
        "smoothed",
        3,
        "a moving fluid's strain relaxed toward its 2 x 2-cell block's linear fit; a solid's "
        "stress from the cells' means carried through the nodes",
        aliases=("smooth",),
    ),
    Method(
        "bbar",
        4,
        "the energy-consistent cell average (B-bar, mean dilatation): the cell's mean rate in "
        "the strain and its mean pressure in the force",
    ),
)
_REGISTRY = {m.name: m for m in SHIPPED}


def names() -> tuple[str, ...]:
    """What anti_locking_method may name, in the order `sandbox play`'s m key cycles them."""
    return tuple(m.name for m in SHIPPED if m.method)


def get(name: str) -> Method:
    return _REGISTRY[name]


def aliases() -> dict[str, str]:
    """Each older name -> the method's one name."""
    return {a: m.name for m in SHIPPED for a in m.aliases}


def codes() -> dict[str, int]:
    """Each method's compile-time code (auto's: the per-phase variant)."""
    return {m.name: m.code for m in SHIPPED}


def table() -> str:
    """The methods as a Markdown table (`sandbox list anti_locking`; docs/anti-locking.md holds
    it, and tests/methods/test_registries.py checks that the page's is this one)."""
    rows = ["| method | what it does | also accepted |", "|---|---|---|"]
    for m in SHIPPED:
        also = ", ".join(f"`{a}`" for a in m.aliases) or "-"
        name = f"`{m.name}`" + ("" if m.method else " (anti_locking: false)")
        rows.append(f"| {name} | {m.summary} | {also} |")
    return "\n".join(rows) + "\n"

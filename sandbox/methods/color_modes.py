"""The colour modes (render.color_by, --color-by, `sandbox play`'s c key, the notebook's colour
list), declared once: each one's name, a line saying what it shows, the snapshot array it is
drawn from, its colour bar (label, unit, colour map) and how its scale is set. render.py,
snapshots.py (the fixed and the observed scales), play.py, compare.py, notebook.py and cli.py
take the names and the rules from here; model.COLOR_BY is a view of it.

Taichi-free and numpy-free (the loader and `sandbox validate` read it). Adding a colour mode is
one entry here, and its array in what a snapshot carries (snapshots.FIELDS and capture) if it
is a new one.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ColorMode:
    """A colour mode. array: the per-particle snapshot array it reads (None: the phase's own
    colour, a legend and no colour bar); magnitude: the array is a vector, drawn by its length.
    label, unit, short: the colour bar's title and its narrow form; cmap: its colour map, and
    signed_cmap the one for a scale that spans 0 (tension and compression). range: the fixed
    scale [lo, hi] of every run (None: snapshots.default_ranges sets it from the scene, by the
    rule scene_range says).
    observed (`--range auto` of render and compare, over the snapshots' percentiles):
    from_zero, the scale starts at 0; else a scale that spans 0 is made symmetric about it."""

    name: str
    summary: str
    array: str | None = None
    magnitude: bool = False
    label: str = ""
    unit: str = "-"
    short: str = ""
    cmap: str = ""
    signed_cmap: str | None = None
    range: tuple[float, float] | None = None
    scene_range: str = ""  # the rule of a scale set from the scene (range None), in words
    from_zero: bool = True

    @property
    def field(self) -> bool:
        """Drawn from a quantity, on a colour scale (every mode but phase)."""
        return self.array is not None


SHIPPED: tuple[ColorMode, ...] = (
    ColorMode("phase", "each phase its own colour, with a legend"),
    ColorMode(
        "pressure",
        "the particle's pressure",
        array="pressure",
        label="pressure",
        unit="Pa",
        short="p",
        cmap="viridis",
        signed_cmap="coolwarm",
        scene_range="0 to the deepest hydrostatic rho g H, widened to an impact's rho c v0 "
        "(without gravity: -rho c v0 to rho c v0)",
        from_zero=False,
    ),
    ColorMode(
        "speed",
        "the particle's speed",
        array="v",
        magnitude=True,
        label="speed",
        unit="m/s",
        short="|v|",
        cmap="plasma",
        scene_range="0 to sqrt(v0^2 + 2 g L_y), a fall through the whole box",
    ),
    ColorMode(
        "volume_fraction",
        "the particle's own phase's volume fraction, the engine's nodal phi at the particle",
        array="volume_fraction",
        label="volume fraction",
        short="phi",
        cmap="cividis",
        range=(0.0, 1.0),
    ),
    ColorMode(
        "saturation",
        "the sum of the phases' volume fractions at the particle (1 in the scale's middle: "
        "over-filling shows)",
        array="saturation",
        label="saturation",
        short="sum phi",
        cmap="turbo",
        range=(0.0, 2.0),
    ),
    ColorMode(
        "plastic_strain",
        "the accumulated equivalent plastic strain",
        array="plastic_strain",
        label="plastic strain",
        short="eps_p",
        cmap="inferno",
        range=(0.0, 1.0),
    ),
)
_REGISTRY = {m.name: m for m in SHIPPED}


def names() -> tuple[str, ...]:
    """Every colour mode, in the order `sandbox play`'s c key steps through them."""
    return tuple(_REGISTRY)


def get(name: str) -> ColorMode:
    return _REGISTRY[name]


def entries() -> tuple[ColorMode, ...]:
    return tuple(_REGISTRY.values())


def fields() -> tuple[ColorMode, ...]:
    """The modes drawn on a colour scale (all but phase)."""
    return tuple(m for m in SHIPPED if m.field)


def problem(name: str, what: str = "color_by") -> str | None:
    """The one-line complaint about a name that is not a colour mode, or None."""
    if name in _REGISTRY:
        return None
    return f"{what}: expected one of {', '.join(_REGISTRY)}, found {name!r}"


def next_after(name: str) -> str:
    """The mode the c key turns to from `name`."""
    order = names()
    return order[(order.index(name) + 1) % len(order)]


def table() -> str:
    """The colour modes as a Markdown table (`sandbox list color_modes`; docs/rendering.md
    holds it, and tests/methods/test_registries.py checks that the page's is this one)."""
    rows = [
        "| mode | what it shows | drawn from | scale | colour map |",
        "|---|---|---|---|---|",
    ]
    for m in SHIPPED:
        if not m.field:
            rows.append(f"| `{m.name}` | {m.summary} | the phase | - | one colour per phase |")
            continue
        source = f"`{m.array}`" + (" (its length)" if m.magnitude else "") + f" [{m.unit}]"
        scale = m.scene_range if m.range is None else f"{m.range[0]:g} to {m.range[1]:g}"
        cmap = m.cmap + (f" ({m.signed_cmap} across 0)" if m.signed_cmap else "")
        rows.append(f"| `{m.name}` | {m.summary} | {source} | {scale} | {cmap} |")
    return "\n".join(rows) + "\n"

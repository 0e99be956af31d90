"""`sandbox verify`: the measurements behind the measured tables of docs/, run again and written
as one page (`sandbox verify --write docs/verification.md`).

ENTRIES is the one registry of them. Each entry is a scene and the `--set`s a user types, the
metrics read from that run's summary.json, and for each metric its reference (analytic or
experimental), the tolerance of the test that guards it and that test's node id and tier. The figure
each tolerance is judged against is not written here: it is the value last measured, read from the
page's store (docs/verification.json, which `--write` updates), so a figure is written once, by the
command, and the page, the registry and the rule cannot disagree about it. The guarding tests read
their tolerance from here (`tolerance()`, `within()`, `failures()`; most run the entry's own command
through `measure()`), so neither a tolerance nor a command can drift from what the page says, and
tests/verify/test_verify.py checks every entry: its node id is collected by pytest at the tier
the entry names, its figure passes its own tolerance, and the tolerance is within a factor of 2
of the figure's distance from its reference (for a ratio: within 20% of the figure; for a figure
with no reference, within 20% of itself), issue 16's rule: a test far looser than the figure it
guards guards nothing.

Each entry runs in this process into a temporary folder (or `--out DIR/NAME`). With `--write
PAGE` the runs' records are merged into PAGE's store (PAGE with .json): a partial run (`--only`,
`--quick`) replaces its entries' records and keeps the others, so the page, rendered from the
whole store against the registry as it stands, always has every entry's rows and names the run
that measured each. Both files are written through a temporary file and moved into place.
`--page-only --write PAGE` (`rewrite_page`) writes the page again from its store, running
nothing.
"""

from __future__ import annotations

import datetime as _dt
import difflib
import json
import math
import os
import platform
import re
import shlex
import subprocess
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Check:
    """One metric of a run against its reference. kind "error": the metric is a distance from
    the reference (the reference is 0 for a relative error, the test bounds |value - reference|
    by `tolerance`); "ratio": a ratio whose reference is 1 (or another value), the test bounds
    |value - reference| by `tolerance`; "measured": a figure with no analytic or experimental
    reference (when a seepage front arrives, how far a wet slope slides), which the test holds
    to the figure itself, within 20% of it. `metric` may be "a/b", the ratio of two metrics."""

    metric: str
    reference: float
    reference_text: str
    figure: float  # as last measured: the page's store (FIGURES), not written here
    tolerance: float
    kind: str = "error"

    def value(self, metrics: dict) -> float:
        if "/" in self.metric:
            a, b = self.metric.split("/")
            return float(metrics[a]) / float(metrics[b])
        return float(metrics[self.metric])

    def read(self, metrics: dict) -> float:
        """The value, or nan where the run did not report it."""
        try:
            return self.value(metrics)
        except (KeyError, TypeError, ValueError, ZeroDivisionError):
            return math.nan

    def passes(self, value: float) -> bool:
        return math.isfinite(value) and abs(value - self.reference) < self.tolerance

    def rule_problem(self) -> str | None:
        """Why this tolerance does not guard its figure (issue 16 item 5), or None."""
        if not math.isfinite(self.figure):
            return (
                f"{self.metric}: no figure measured (docs/verification.json has none: "
                "`sandbox verify --only ENTRY --write docs/verification.md`)"
            )
        dist = abs(self.figure - self.reference)
        if self.kind == "measured" and self.reference != self.figure:
            return f"{self.metric}: a measured figure is its own reference"
        if not self.passes(self.figure):
            return (
                f"{self.metric}: the figure {self.figure:g} is {dist:.3g} from its reference "
                f"{self.reference:g}, outside its own tolerance {self.tolerance:g}"
            )
        limit = 2.0 * dist
        if self.kind == "ratio":
            limit = max(limit, 0.2 * abs(self.figure))
        if self.kind == "measured":
            limit = 0.2 * abs(self.figure)
        if self.tolerance > limit * 1.01:  # a tolerance is written to two digits
            why = {
                "ratio": "twice its distance or 20% of the figure",
                "measured": "20% of the figure",
            }.get(self.kind, "twice its distance")
            return (
                f"{self.metric}: tolerance {self.tolerance:g} is above {why} "
                f"({limit:.3g}; the figure {self.figure:g}, reference {self.reference:g})"
            )
        return None


@dataclass(frozen=True)
class Entry:
    name: str
    table: str  # the docs/ section whose figures these are
    scene: str
    sets: tuple[str, ...]
    checks: tuple[Check, ...]
    test: str  # the node id of the guarding test
    tier: str  # "fast" or "verification"
    quick: bool = False  # in `sandbox verify --quick`
    note: str = ""

    @property
    def command(self) -> str:
        return " ".join(
            ["sandbox run", self.scene]
            + [f"--set {shlex.quote(s) if any(c.isspace() for c in s) else s}" for s in self.sets]
        )

    def check(self, metric: str) -> Check:
        for c in self.checks:
            if c.metric == metric:
                return c
        raise KeyError(
            f"{self.name} has no check of {metric!r} ({', '.join(c.metric for c in self.checks)})"
        )


def _c(metric, tolerance, reference=0.0, text="", kind="error") -> Check:
    return Check(metric, reference, text, math.nan, tolerance, kind)


def _r(metric, tolerance, text, reference=1.0) -> Check:
    """A ratio against its reference (1 unless said)."""
    return Check(metric, reference, text, math.nan, tolerance, "ratio")


def _m(metric, tolerance, text) -> Check:
    """A figure with no reference, held within 20% of itself (the reference is the figure)."""
    return Check(metric, math.nan, text, math.nan, tolerance, "measured")


MEASURED = "Measured results"
DRAG = "Drag between phases"
SEEPAGE = "Seepage"
_S = "tests/scenes/test_scenes.py::"
_P = "tests/engine/interaction/test_seepage.py::"
_I = "tests/engine/interaction/test_interaction.py::"
_RIGID = (
    "the rigid-body solution of physics.md section 7 (E2_rel: alpha's mean square velocity "
    "error over |w0|^2, the square of docs/schemes.md's E / |w0|)"
)


def _drag(scheme: str, tolerance: float, quick: bool = False) -> Entry:
    return Entry(
        f"drag_relaxation_{scheme}",
        DRAG,
        "drag_relaxation",
        ("domain.cells=[32,16]", f"interaction.scheme={scheme}"),
        (_c("E2_rel.alpha", tolerance, text=_RIGID),),
        _I + f"test_drag_relaxation_against_the_rigid_body_solution[{scheme}]",
        "fast",
        quick=quick,
        note="h = 1/16, d_p = h/2, mu = 4, t_f = 3 tau",
    )


_BAR = (
    "vibrating bar: the first axial mode of a bar fixed at one end, "
    "omega = (pi / 2L) sqrt(E' / rho)"
)
_MM = "Martin and Moyce (1952), the surge front's x / a against t sqrt(2 g / a)"
_TZ = "Terzaghi's series (docs/seepage.md)"
STIFF = "Stiff drag"
ANTI = "Anti-locking"
PRESSURE = "Pressure metrics"
SHOWCASE = "Showcase scenes"
_A = "tests/engine/test_antilocking.py::"
_SH = "tests/scenes/test_showcase.py::"
_LEVEL = "0, a level surface"
_YIELD = " (the fluid's yield stress holds a slope of 0.077)"
_NOISE = "0: the particles' pressure about the hydrostatic field, RMS over rho g H"
_SCATTER = (
    "0: the water's particle pressures about the plane of their 2 x 2-cell block, RMS over rho g H"
)
_FIELD = "0: the water's pressure against the 1-D seepage solution, RMS over rho_w g h0"
_FS_DARCY = "Darcy's rate through the stone (drainage_rate over darcy_rate)"
_DARCY = "Darcy's rate k (h + L) / L"
_SPREAD = "0: an even front (its spread across the width over the stone's thickness)"
_FLAT = "0: a flat surface above the stone"
_EXPANSION = "0: full pores (the mean volumetric strain of the stone's water)"


_BEAM = {
    "": (),
    "_nu0499": (
        "phases.beam.material.bulk_modulus=1666666.67",
        "phases.beam.material.shear_modulus=3335.557",
    ),
    "_nu03": (
        "phases.beam.material.bulk_modulus=8333.333",
        "phases.beam.material.shear_modulus=3846.154",
    ),
}
_NU = {"": "nu = 0.49", "_nu0499": "nu = 0.499", "_nu03": "nu = 0.3"}
_TIMO = "Timoshenko's plane-strain tip deflection (shear correction 5/6)"
_EB = "Euler-Bernoulli's tip deflection"


def _on(method: str | None) -> tuple[str, ...]:
    """The --set pair that turns a method on, by its one name (an entry's name may keep the
    older short one: cantilever_cell)."""
    if not method:
        return ()
    from sandbox.model import METHOD_IN_USE

    return ("anti_locking=true", f"anti_locking_method={METHOD_IN_USE[method]}")


def _named(base: str, method: str | None) -> str:
    return base + (f"_{method}" if method else "")


def _stone(mu: str, x: str, tolerance: float) -> Entry:
    """drag_fixed_stone at a stiff mu: round-off, so the tolerance is twice the figure."""
    return Entry(
        f"drag_fixed_stone_mu{mu}",
        STIFF,
        "drag_fixed_stone",
        (f"interaction.drag={mu}", "time.end=0.05"),
        (
            _c(
                "terminal_velocity_error",
                tolerance,
                text="the terminal velocity m g / (mu V) of a disk in a fixed stone",
            ),
        ),
        _I + f"test_fixed_stone_terminal_velocity_at_every_stiffness[{float(mu)}]",
        "fast",
        note=f"svf_node, mu = {mu} (x = {x}); 0.05 s is 50 tau or more",
    )


def _field(fine: str, method: str, parts: tuple, darcy_tol: float, sat_tol: float) -> Entry:
    """The permeameter's pressure field under an anti-locking method (fine: 32 x 64)."""
    return Entry(
        f"permeameter{fine}_{method}",
        PRESSURE,
        "permeameter",
        (("domain.cells=[32,64]",) if fine else ()) + _on(method),
        (
            *_field_parts(*parts),
            _r("darcy_ratio", darcy_tol, _DARCY),
            _r("max_saturation", sat_tol, "full pores"),
        ),
        _P + "test_permeameter_pressure_field_with_anti_locking"
        f"[{'fine' if fine else 'coarse'}-{method}]",
        "verification",
        note="32 x 64" if fine else "16 x 32",
    )


def _jittered(method, ratio_tol, spread_tol, flat_tol) -> Entry:
    """filter_stone with its particles jittered by 0.3, off or with an anti-locking method."""
    return Entry(
        _named("filter_stone_jitter", method),
        ANTI,
        "filter_stone",
        ("numerics.seed_jitter=0.3",) + _on(method),
        (
            _r("drainage_rate/darcy_rate", ratio_tol, _FS_DARCY),
            _c("penetration_spread", spread_tol, text=_SPREAD),
            _c("surface_flatness", flat_tol, text=_FLAT),
        ),
        _A + f"test_filter_stone_with_jittered_particles[{method or 'off'}]",
        "verification",
        note="32 x 32, seed jitter 0.3",
    )


def _stone_on(method, ratio_tol, flat_tol, scatter_tol, field_tol) -> Entry:
    """filter_stone (32 x 32) with an anti-locking method: drainage, surface and pressures."""
    return Entry(
        _named("filter_stone", method),
        ANTI,
        "filter_stone",
        _on(method),
        (
            _r("drainage_rate/darcy_rate", ratio_tol, _FS_DARCY),
            _c("surface_flatness", flat_tol, text=_FLAT),
            _c("pressure_scatter.water", scatter_tol, text=_SCATTER),
            _c("pressure_field_error", field_tol, text=_FIELD),
        ),
        _A + f"test_filter_stone_drains_at_darcys_rate_with_an_even_front[{method}]",
        "verification",
        note="32 x 32",
    )


def _stone_fine(method, parts, scatter_tol, sat_tol) -> Entry:
    """filter_stone's pressures at 64 x 64, off or with an anti-locking method."""
    return Entry(
        _named("filter_stone_fine", method),
        PRESSURE,
        "filter_stone",
        ("domain.cells=[64,64]",) + _on(method),
        (
            *_field_parts(*parts),
            _c("pressure_scatter.water", scatter_tol, text=_SCATTER),
            _r("max_saturation", sat_tol, "full pores"),
        ),
        _A + f"test_filter_stone_pressure_on_a_finer_grid[{method or 'off'}]",
        "verification",
        note="64 x 64",
    )


def _beam(nu, method, test, ratio_tol, eb_tol, note="", locked=False) -> Entry:
    """The cantilever at a Poisson ratio (_BEAM's key), off or with an anti-locking method. A
    locked beam's deflection is far from the beam theories' by design: its figure is held within
    20% of itself, not within twice that distance."""
    check = (lambda m, t, text: _m(m, t, text + ", which the locked beam misses")) if locked else _r
    return Entry(
        _named("cantilever" + nu, method),
        ANTI,
        "cantilever",
        _BEAM[nu] + _on(method),
        (
            check("tip_deflection_ratio", ratio_tol, _TIMO),
            check("tip_deflection_ratio_eb", eb_tol, _EB),
        ),
        _A + test,
        "verification",
        note=_NU[nu] + note,
    )


def _level(base, scene, sets, method, test, note, slope_tol, speed_tol=None) -> Entry:
    """A tilted surface left to level (leveling: a stiff yield-stress fluid; leveling_water)."""
    text = _LEVEL + (_YIELD if scene == "leveling" else "")
    checks = (_c("surface_slope", slope_tol, text=text),)
    if speed_tol is not None:
        checks += (_c("residual_speed", speed_tol, text="at rest"),)
    return Entry(
        _named(base, method),
        ANTI,
        scene,
        sets + _on(method),
        checks,
        _A + test,
        "verification",
        note=note,
    )


def _column(name, sets, method, test, tier, metric, tol, note="") -> Entry:
    """The hydrostatic column: its particle pressure noise, or a jittered column's motion."""
    text = _NOISE if metric == "pressure_noise" else "at rest"
    return Entry(
        name,
        ANTI,
        "hydrostatic_column",
        sets + _on(method),
        (_c(metric, tol, text=text),),
        _A + test,
        tier,
        note=note,
    )


def _field_parts(whole_tol, rows_tol, within_tol, stone_tol):
    """pressure_field_error and its parts (sandbox/engine/docs/seepage.md)."""
    return (
        _c("pressure_field_error", whole_tol, text=_FIELD),
        _c("pressure_field_error_rows", rows_tol, text=_FIELD + ": its row means"),
        _c("pressure_field_error_within", within_tol, text=_FIELD + ": about its row's mean"),
        _c("pressure_field_error_stone", stone_tol, text=_FIELD + ": the stone's particles"),
    )


_NU03 = (
    "phases.bar.material.bulk_modulus=83.33333333333333",
    "phases.bar.material.shear_modulus=38.46153846153846",
    "time.end=12",
)

ENTRIES: tuple[Entry, ...] = (
    Entry(
        "free_fall",
        MEASURED,
        "free_fall",
        (),
        (
            _c(
                "velocity_error",
                9.9e-15,
                text="g t, the mean velocity of a falling block (relative)",
            ),
        ),
        _S + "test_free_fall_follows_g_t_and_keeps_its_mass",
        "fast",
        quick=True,
        note="round-off: the tolerance is twice the figure",
    ),
    Entry(
        "colliding_blocks",
        MEASURED,
        "colliding_blocks",
        (),
        (_c("momentum_drift", 7.2e-14, text="the initial total momentum (relative drift)"),),
        _S + "test_colliding_blocks_conserve_momentum",
        "fast",
        quick=True,
        note="round-off: the tolerance is twice the figure",
    ),
    Entry(
        "hydrostatic_column",
        MEASURED,
        "hydrostatic_column",
        (),
        (
            _c(
                "pressure_error",
                0.0088,
                text="rho g depth (RMS of the row-averaged error over rho g H)",
            ),
            _c("pressure_noise", 0.032, text=_NOISE),
        ),
        _S + "test_hydrostatic_column_settles_to_rho_g_depth",
        "fast",
        quick=True,
    ),
    Entry(
        "vibrating_bar_h1",
        MEASURED,
        "vibrating_bar",
        ("domain.cells=[26,1]",),
        (_c("frequency_error", 1.4e-3, text=_BAR),),
        _S + "test_vibrating_bar_frequency[[26,1]]",
        "fast",
        note="h = 1",
    ),
    Entry(
        "vibrating_bar",
        MEASURED,
        "vibrating_bar",
        (),
        (_c("frequency_error", 4.1e-4, text=_BAR),),
        _S + "test_vibrating_bar_frequency[[52,2]]",
        "fast",
        quick=True,
        note="h = 0.5 (the shipped grid, 52 x 2); the test also asks it below h = 1's",
    ),
    Entry(
        "vibrating_bar_h025",
        MEASURED,
        "vibrating_bar",
        ("domain.cells=[104,4]",),
        (_c("frequency_error", 1.18e-4, text=_BAR),),
        _S + "test_vibrating_bar_fine_grid_beats_default",
        "verification",
        note="h = 0.25; the test also asks it below h = 0.5's",
    ),
    Entry(
        "vibrating_bar_nu03",
        MEASURED,
        "vibrating_bar",
        _NU03,
        (
            _c(
                "frequency_error",
                2.7e-3,
                text=_BAR + " with E' = E / (1 - nu^2), nu = 0.3 (the bar's top is free)",
            ),
        ),
        _S + "test_vibrating_bar_at_nu_03_follows_the_plane_strain_axial_modulus",
        "fast",
        note="against the old reference K + 4G/3 the test asks an error above 0.05",
    ),
    Entry(
        "dam_break",
        MEASURED,
        "dam_break",
        (),
        (
            _c("front_error", 0.05, text=_MM + ", at the frozen gate lag 0.232"),
            _c("front_error_raw", 0.2, text=_MM + ", no lag"),
            _c("pressure_scatter.water", 0.86, text=_SCATTER),
        ),
        _S + "test_dam_break_front_against_martin_and_moyce",
        "fast",
        note="h = a/16; front_shift, the lag this run alone would fit, is a diagnostic",
    ),
    Entry(
        "dam_break_a32",
        MEASURED,
        "dam_break",
        ("domain.cells=[128,80]",),
        (
            _c("front_error", 0.043, text=_MM + ", at the frozen gate lag 0.232"),
            _c("front_error_raw", 0.25, text=_MM + ", no lag"),
        ),
        _S + "test_dam_break_finer_grid",
        "verification",
        note="h = a/32",
    ),
    # --- drag ---------------------------------------------------------------------------------
    _drag("bangbang_node", 4.5e-2),
    _drag("bangbang_particle", 7.1e-3),
    _drag("svf_node", 3.6e-4, quick=True),
    _drag("svf_particle", 3.5e-4),
    _drag("svf_capped", 2.8e-3),
    Entry(
        "drag_fixed_stone",
        DRAG,
        "drag_fixed_stone",
        (),
        (
            _c(
                "terminal_velocity_error",
                0.0049,
                text="the terminal velocity m g / (mu V) of a disk in a fixed stone",
            ),
        ),
        _I + "test_fixed_stone_terminal_velocity_at_every_stiffness[10.0]",
        "fast",
        quick=True,
        note="svf_node, mu = 10 (x = 2e-3); the test's other mu are round-off "
        "and keep its bound of 0.01",
    ),
    # --- seepage ------------------------------------------------------------------------------
    Entry(
        "stone_static",
        SEEPAGE,
        "stone_static",
        (),
        (
            _c("pore_pressure_error", 0.05, text="the static pore pressure rho_w g depth"),
            _c("max_saturation", 0.05, 1.0, "full pores", kind="ratio"),
        ),
        _P + "test_stone_static_pore_pressure_is_hydrostatic[svf_node]",
        "fast",
        quick=True,
        note="svf_node, 16 x 32",
    ),
    Entry(
        "stone_static_bangbang",
        SEEPAGE,
        "stone_static",
        ("interaction.scheme=bangbang_node",),
        (
            _c("pore_pressure_error", 0.05, text="the static pore pressure rho_w g depth"),
            _c("max_saturation", 0.05, 1.0, "full pores", kind="ratio"),
        ),
        _P + "test_stone_static_pore_pressure_is_hydrostatic[bangbang_node]",
        "verification",
    ),
    Entry(
        "stone_static_n025",
        SEEPAGE,
        "stone_static",
        (
            "phases.stone.porosity=0.25",
            "interaction.porosity=0.25",
            "interaction.hydraulic_conductivity=0.02",
        ),
        (
            _c("pore_pressure_error", 0.05, text="the static pore pressure rho_w g depth"),
            _c("max_saturation", 0.05, 1.0, "full pores", kind="ratio"),
        ),
        _P + "test_stone_static_other_porosity",
        "verification",
        note="porosity 0.25, k = 0.02",
    ),
    Entry(
        "permeameter",
        SEEPAGE,
        "permeameter",
        (),
        (
            _c("darcy_ratio", 0.1, 1.0, "Darcy's rate k (h + L) / L", kind="ratio"),
            _c("max_saturation", 0.2, 1.0, "full pores", kind="ratio"),
            *_field_parts(0.26, 0.15, 0.21, 0.17),
            _c("stone_expansion", 0.00021, text=_EXPANSION),
            _r("stone_fill", 0.12, "full pores: the stone's water mass over rho n V"),
        ),
        _P + "test_permeameter_drains_at_darcys_rate[svf_node]",
        "fast",
        quick=True,
        note="svf_node, 16 x 32",
    ),
    Entry(
        "permeameter_bangbang",
        SEEPAGE,
        "permeameter",
        ("interaction.scheme=bangbang_node",),
        (
            _c("darcy_ratio", 0.1, 1.0, "Darcy's rate k (h + L) / L", kind="ratio"),
            _c("max_saturation", 0.2, 1.0, "full pores", kind="ratio"),
            _c("stone_expansion", 0.00012, text=_EXPANSION),
            _r("stone_fill", 0.064, "full pores: the stone's water mass over rho n V"),
        ),
        _P + "test_permeameter_drains_at_darcys_rate[bangbang_node]",
        "verification",
    ),
    Entry(
        "permeameter_fine",
        SEEPAGE,
        "permeameter",
        ("domain.cells=[32,64]",),
        (
            _c("darcy_ratio", 0.1, 1.0, "Darcy's rate k (h + L) / L", kind="ratio"),
            _c("max_saturation", 0.2, 1.0, "full pores", kind="ratio"),
            *_field_parts(0.22, 0.14, 0.17, 0.16),
        ),
        _P + "test_permeameter_fine[svf_node]",
        "verification",
        note="svf_node, 32 x 64",
    ),
    Entry(
        "permeameter_fine_bangbang",
        SEEPAGE,
        "permeameter",
        ("domain.cells=[32,64]", "interaction.scheme=bangbang_node"),
        (
            _c("darcy_ratio", 0.1, 1.0, "Darcy's rate k (h + L) / L", kind="ratio"),
            _c("max_saturation", 0.2, 1.0, "full pores", kind="ratio"),
        ),
        _P + "test_tension_cutoff_keeps_full_pores_full",
        "verification",
    ),
    Entry(
        "permeameter_n025",
        SEEPAGE,
        "permeameter",
        (
            "phases.stone.porosity=0.25",
            "interaction.porosity=0.25",
            "interaction.hydraulic_conductivity=0.02",
        ),
        (_c("darcy_ratio", 0.15, 1.0, "Darcy's rate k (h + L) / L", kind="ratio"),),
        _P + "test_permeameter_other_porosity_and_naive",
        "verification",
        note="porosity 0.25, k = 0.02",
    ),
    Entry(
        "filter_stone",
        SEEPAGE,
        "filter_stone",
        (),
        (
            _c(
                "drainage_rate/darcy_rate",
                0.2,
                1.0,
                "Darcy's rate through the stone (drainage_rate over darcy_rate)",
                kind="ratio",
            ),
            _c("surface_flatness", 0.00068, text=_FLAT),
            _c("pressure_scatter.water", 0.31, text=_SCATTER),
            *_field_parts(0.37, 0.13, 0.34, 0.19),
        ),
        _P + "test_filter_stone_drains_at_darcys_rate",
        "verification",
        note="a dry stone wets and drains, svf_node, 32 x 32",
    ),
    Entry(
        "filter_stone_bangbang",
        SEEPAGE,
        "filter_stone",
        ("interaction.scheme=bangbang_node",),
        (
            _c(
                "drainage_rate/darcy_rate",
                0.2,
                1.0,
                "Darcy's rate through the stone (drainage_rate over darcy_rate)",
                kind="ratio",
            ),
        ),
        _P + "test_filter_stone_bang_bang",
        "verification",
    ),
    Entry(
        "consolidation",
        SEEPAGE,
        "consolidation",
        (),
        (
            _c("consolidation_error.0.05", 0.075, text=_TZ + " at T_v = 0.05"),
            _c("consolidation_error.0.2", 0.074, text=_TZ + " at T_v = 0.2"),
            _c("consolidation_error.0.5", 0.095, text=_TZ + " at T_v = 0.5"),
            _c("settlement_error", 0.041, text="the series' settlement"),
        ),
        _P + "test_consolidation_follows_terzaghi",
        "verification",
        note="GIMP, 4 x 40 cells",
    ),
    Entry(
        "undrained_column",
        SEEPAGE,
        "undrained_column",
        ("time.end=0.25",),
        (_c("undrained_ratio", 0.01, 1.0, "Skempton's B p0, B = 0.984", kind="ratio"),),
        _P + "test_undrained_column_carries_skempton_b",
        "fast",
        quick=True,
        note="GIMP, 4 x 32 cells, closed top",
    ),
    # --- seepage ---------------------------------------------------------------------------------
    Entry(
        "permeameter_ppc2",
        SEEPAGE,
        "permeameter",
        ("phases.water.particles_per_cell=2",),
        (
            _r("darcy_ratio", 0.059, "Darcy's rate k (h + L) / L"),
            _c("stone_expansion", 0.043, text=_EXPANSION),
            _r("stone_fill", 0.18, "full pores: the stone's water mass over rho n V"),
            _r("max_saturation", 0.29, "full pores"),
        ),
        _P + "test_at_two_particles_a_cell_the_cut_off_banks_expansion_in_full_pores[svf_node]",
        "verification",
        note="svf_node, the water at 2 x 2 a cell: the bank (docs/seepage.md)",
    ),
    Entry(
        "permeameter_ppc2_bangbang",
        SEEPAGE,
        "permeameter",
        ("phases.water.particles_per_cell=2", "interaction.scheme=bangbang_node"),
        (
            _r("darcy_ratio", 0.21, "Darcy's rate k (h + L) / L"),
            _c("stone_expansion", 0.048, text=_EXPANSION),
            _r("stone_fill", 0.14, "full pores: the stone's water mass over rho n V"),
            _r("max_saturation", 0.23, "full pores"),
        ),
        _P + "test_at_two_particles_a_cell_the_cut_off_banks_expansion_in_full_pores"
        "[bangbang_node]",
        "verification",
        note="bangbang_node, the water at 2 x 2 a cell: the bank (docs/seepage.md)",
    ),
    # --- drag between phases ---------------------------------------------------------------------
    Entry(
        "drag_inside_bangbang_node",
        DRAG,
        "drag_relaxation_inside",
        ("domain.cells=[32,16]", "interaction.scheme=bangbang_node"),
        (_c("E2_rel.alpha", 0.036, text=_RIGID + ", alpha wholly inside beta"),),
        _I + "test_svf_beats_bang_bang_by_far_inside[16]",
        "fast",
        note="h = 1/16",
    ),
    Entry(
        "drag_inside_svf_node",
        DRAG,
        "drag_relaxation_inside",
        ("domain.cells=[32,16]", "interaction.scheme=svf_node"),
        (_c("E2_rel.alpha", 6.4e-09, text=_RIGID + ", alpha wholly inside beta"),),
        _I + "test_svf_beats_bang_bang_by_far_inside[16]",
        "fast",
        note="h = 1/16",
    ),
    Entry(
        "drag_relaxation_bangbang_node_h32",
        DRAG,
        "drag_relaxation",
        ("domain.cells=[64,32]", "interaction.scheme=bangbang_node"),
        (_c("E2_rel.alpha", 0.01, text=_RIGID),),
        _I + "test_the_strip_sweeps_figures_are_the_pages[fine]",
        "verification",
        note="h = 1/32",
    ),
    Entry(
        "drag_relaxation_svf_node_h32",
        DRAG,
        "drag_relaxation",
        ("domain.cells=[64,32]", "interaction.scheme=svf_node"),
        (_c("E2_rel.alpha", 2.4e-05, text=_RIGID),),
        _I + "test_the_strip_sweeps_figures_are_the_pages[fine]",
        "verification",
        note="h = 1/32",
    ),
    Entry(
        "drag_relaxation_svf_particle_h32",
        DRAG,
        "drag_relaxation",
        ("domain.cells=[64,32]", "interaction.scheme=svf_particle"),
        (_c("E2_rel.alpha", 2.3e-05, text=_RIGID),),
        _I + "test_particle_svf_converges_at_second_order_on_the_strip",
        "verification",
        note="h = 1/32",
    ),
    # --- stiff drag ------------------------------------------------------------------------------
    _stone("1e3", "0.2", 1.7e-15),
    _stone("1e5", "20", 3.7e-15),
    _stone("1e7", "2e3", 2.1e-15),
    Entry(
        "permeameter_stiff",
        STIFF,
        "permeameter",
        ("interaction.hydraulic_conductivity=5e-5", "time.end=0.6"),
        (_r("darcy_flux_ratio", 0.021, "Darcy's flux k (h + L) / L through the stone"),),
        _P + "test_permeameter_stiff_drag_keeps_darcys_flux[svf_node]",
        "fast",
        note="svf_node, k = 5e-5: x = dt n g / k = 2.9",
    ),
    Entry(
        "permeameter_stiff_bangbang",
        STIFF,
        "permeameter",
        (
            "interaction.hydraulic_conductivity=5e-5",
            "time.end=0.6",
            "interaction.scheme=bangbang_node",
        ),
        (_r("darcy_flux_ratio", 0.033, "Darcy's flux k (h + L) / L through the stone"),),
        _P + "test_permeameter_stiff_drag_keeps_darcys_flux[bangbang_node]",
        "verification",
        note="bangbang_node, k = 5e-5: x = dt n g / k = 2.9",
    ),
    # --- anti-locking ----------------------------------------------------------------------------
    _beam(
        "",
        None,
        "test_cantilever_locks_without_and_bends_with_anti_locking",
        0.11,
        0.12,
        ", locked: the test also asks the ratio below 0.75",
        locked=True,
    ),
    _beam("", "cell", "test_cantilever_locks_without_and_bends_with_anti_locking", 0.019, 0.032),
    _beam("", "jbar", "test_cantilever_jbar", 0.12, 0.083),
    _beam("", "bbar", "test_cantilever_bbar[0.49]", 0.019, 0.032),
    _beam(
        "_nu0499",
        None,
        "test_cantilever_other_poisson_ratios[0.499]",
        0.029,
        0.029,
        ", locked: the test also asks the ratio below 0.3",
        locked=True,
    ),
    _beam("_nu0499", "cell", "test_cantilever_other_poisson_ratios[0.499]", 0.019, 0.03),
    _beam("_nu0499", "jbar", "test_cantilever_other_poisson_ratios[0.499]", 0.16, 0.12),
    _beam("_nu0499", "bbar", "test_cantilever_bbar[0.499]", 0.019, 0.03),
    _beam("_nu03", None, "test_cantilever_other_poisson_ratios[0.3]", 0.058, 0.023),
    _beam("_nu03", "cell", "test_cantilever_other_poisson_ratios[0.3]", 0.015, 0.049),
    _beam("_nu03", "jbar", "test_cantilever_other_poisson_ratios[0.3]", 0.023, 0.059),
    _level(
        "leveling",
        "leveling",
        (),
        None,
        "test_stiff_fluid_freezes_without_and_levels_with_anti_locking[0.0]",
        "t = 12; the test also asks the slope above the yield slope",
        0.34,
    ),
    _level(
        "leveling",
        "leveling",
        (),
        "cell",
        "test_stiff_fluid_freezes_without_and_levels_with_anti_locking[0.0]",
        "t = 12",
        0.036,
        0.00099,
    ),
    _level(
        "leveling",
        "leveling",
        (),
        "jbar",
        "test_stiff_fluid_freezes_without_and_levels_with_anti_locking[0.0]",
        "t = 12",
        0.038,
        0.00037,
    ),
    _level(
        "leveling_jitter",
        "leveling",
        ("numerics.seed_jitter=0.2",),
        None,
        "test_stiff_fluid_freezes_without_and_levels_with_anti_locking[0.2]",
        "seed jitter 0.2",
        0.32,
    ),
    _level(
        "leveling_jitter",
        "leveling",
        ("numerics.seed_jitter=0.2",),
        "cell",
        "test_stiff_fluid_freezes_without_and_levels_with_anti_locking[0.2]",
        "seed jitter 0.2",
        0.024,
        4e-06,
    ),
    _level(
        "leveling_jitter",
        "leveling",
        ("numerics.seed_jitter=0.2",),
        "jbar",
        "test_stiff_fluid_freezes_without_and_levels_with_anti_locking[0.2]",
        "seed jitter 0.2",
        0.021,
        4e-06,
    ),
    _level(
        "leveling_water",
        "leveling_water",
        ("time.end=4",),
        None,
        "test_pure_pressure_fluid_levels_either_way",
        "plain water, t = 4",
        0.029,
        0.0099,
    ),
    _level(
        "leveling_water",
        "leveling_water",
        ("time.end=4",),
        "cell",
        "test_pure_pressure_fluid_levels_either_way",
        "plain water, t = 4",
        0.036,
        0.011,
    ),
    _column(
        "hydrostatic_column_cell",
        (),
        "cell",
        "test_cell_average_leaves_a_regular_columns_noise",
        "verification",
        "pressure_noise",
        0.032,
        "one pressure per cell against one that varies within it",
    ),
    _column(
        "hydrostatic_column_jbar",
        (),
        "jbar",
        "test_jbar_halves_the_pressure_noise_of_a_regular_column",
        "fast",
        "pressure_noise",
        0.013,
    ),
    _column(
        "hydrostatic_quadratic",
        ("numerics.shape=quadratic",),
        None,
        "test_cell_average_cuts_the_pressure_noise_on_quadratic_splines",
        "fast",
        "pressure_noise",
        0.42,
        "quadratic B-splines",
    ),
    _column(
        "hydrostatic_quadratic_cell",
        ("numerics.shape=quadratic",),
        "cell",
        "test_cell_average_cuts_the_pressure_noise_on_quadratic_splines",
        "fast",
        "pressure_noise",
        0.28,
        "the test also asks it below 0.75 of off",
    ),
    _column(
        "hydrostatic_quadratic_jbar",
        ("numerics.shape=quadratic",),
        "jbar",
        "test_jbar_cuts_the_pressure_noise_on_quadratic_splines",
        "verification",
        "pressure_noise",
        0.27,
    ),
    _column(
        "hydrostatic_quadratic_smooth",
        ("numerics.shape=quadratic",),
        "smooth",
        "test_smooth_halves_the_pressure_noise_on_quadratic_splines",
        "fast",
        "pressure_noise",
        0.14,
        "the test also asks it below half of off",
    ),
    _column(
        "hydrostatic_jitter_cell",
        ("numerics.seed_jitter=0.2", "time.end=6"),
        "cell",
        "test_jittered_column_stays_finite_and_nearly_still[cell]",
        "verification",
        "residual_speed",
        0.14,
        "seed jitter 0.2, t = 6",
    ),
    _column(
        "hydrostatic_jitter_jbar",
        ("numerics.seed_jitter=0.2", "time.end=6"),
        "jbar",
        "test_jittered_column_stays_finite_and_nearly_still[jbar]",
        "verification",
        "residual_speed",
        0.027,
        "seed jitter 0.2, t = 6",
    ),
    _column(
        "hydrostatic_jitter_smooth",
        ("numerics.seed_jitter=0.2", "time.end=6"),
        "smooth",
        "test_jittered_column_stays_finite_and_nearly_still[smooth]",
        "verification",
        "residual_speed",
        0.041,
        "seed jitter 0.2, t = 6",
    ),
    _stone_on("cell", 0.18, 0.00043, 0.25, 0.3),
    _stone_on("jbar", 0.16, 0.00083, 0.21, 0.31),
    # --- pressure metrics ------------------------------------------------------------------------
    Entry(
        "dam_break_cell",
        PRESSURE,
        "dam_break",
        ("anti_locking=true", "anti_locking_method=cell_average"),
        (_c("pressure_scatter.water", 0.62, text=_SCATTER),),
        _A + "test_cell_average_and_jbar_cut_the_dam_breaks_scatter_a_little[cell]",
        "verification",
        note="64 x 40, t = 0.33 to 0.6",
    ),
    Entry(
        "dam_break_jbar",
        PRESSURE,
        "dam_break",
        ("anti_locking=true", "anti_locking_method=jbar"),
        (_c("pressure_scatter.water", 0.71, text=_SCATTER),),
        _A + "test_cell_average_and_jbar_cut_the_dam_breaks_scatter_a_little[jbar]",
        "verification",
        note="64 x 40, t = 0.33 to 0.6",
    ),
    Entry(
        "dam_break_smooth",
        PRESSURE,
        "dam_break",
        ("anti_locking=true", "anti_locking_method=smoothed"),
        (
            _c("pressure_scatter.water", 0.094, text=_SCATTER),
            _c("front_error_raw", 0.2, text=_MM + ", no lag"),
        ),
        _A + "test_smooth_cuts_the_dam_breaks_pressure_scatter_and_keeps_its_front",
        "fast",
        note="64 x 40, t = 0.33 to 0.6",
    ),
    Entry(
        "filter_stone_smooth",
        PRESSURE,
        "filter_stone",
        ("anti_locking=true", "anti_locking_method=smoothed"),
        (
            *_field_parts(0.097, 0.094, 0.02, 0.081),
            _c("pressure_scatter.water", 0.025, text=_SCATTER),
            _r("drainage_rate/darcy_rate", 0.2, _FS_DARCY),
            _r("max_saturation", 0.2, "full pores"),
        ),
        _A + "test_smooth_filter_stone_pressure_follows_the_seepage_solution",
        "verification",
        note="32 x 32, t = 2 to 4",
    ),
    _field("", "cell", (0.19, 0.16, 0.1, 0.14), 0.13, 0.2),
    _field("", "smooth", (0.11, 0.11, 0.023, 0.1), 0.15, 0.2),
    _field("_fine", "cell", (0.17, 0.14, 0.1, 0.14), 0.1, 0.2),
    _field("_fine", "smooth", (0.11, 0.11, 0.024, 0.1), 0.15, 0.2),
    # --- anti-locking ----------------------------------------------------------------------------
    _jittered(None, 0.15, 0.025, 0.12),
    _jittered("cell", 0.12, 0.027, 0.11),
    _jittered("jbar", 0.11, 0.027, 0.12),
    # --- pressure metrics ------------------------------------------------------------------------
    Entry(
        "earth_dam_cell",
        PRESSURE,
        "earth_dam",
        ("anti_locking=true", "anti_locking_method=cell_average"),
        (_c("pressure_scatter.water", 0.64, text=_SCATTER),),
        _A + "test_anti_locking_lowers_the_earth_dams_scatter[cell]",
        "verification",
        note="72 x 24, t = 7 to 14",
    ),
    Entry(
        "earth_dam_on",
        PRESSURE,
        "earth_dam",
        ("anti_locking=true",),
        (_c("pressure_scatter.water", 0.14, text=_SCATTER),),
        _A + "test_anti_locking_lowers_the_earth_dams_scatter[on]",
        "verification",
        note="72 x 24, t = 7 to 14; auto: smooth for the water, cell for the soil",
    ),
    _stone_fine(None, (0.28, 0.12, 0.25, 0.16), 0.24, 0.2),
    _stone_fine("cell", (0.18, 0.12, 0.14, 0.14), 0.12, 0.2),
    _stone_fine("smooth", (0.094, 0.091, 0.021, 0.086), 0.023, 0.2),
    # --- showcase scenes -------------------------------------------------------------------------
    Entry(
        "earth_dam",
        SHOWCASE,
        "earth_dam",
        (),
        (
            _m("front_time.25", 0.06, "when the seepage front reaches 25% of the base"),
            _m("front_time.50", 0.18, "50% of the base"),
            _m("front_time.75", 0.28, "75% of the base"),
            _m("breakthrough_time", 0.4, "when it reaches the downstream toe"),
            _m("toe_displacement", 0.0094, "how far the wetted face's toe moves out"),
            _m("crest_settlement", 0.0071, "how far the crest settles"),
            _c("pressure_scatter.water", 0.81, text=_SCATTER),
        ),
        _SH + "test_earth_dam_as_shipped",
        "verification",
        note="72 x 24 cells, t = 14, settled before the water arrives (initial.geostatic)",
    ),
    Entry(
        "earth_dam_dry",
        SHOWCASE,
        "earth_dam",
        ("phases.water.bodies=[{shape: box, min: [0.0, 0.0], max: [0.05, 0.05]}]",),
        (
            _c("toe_displacement", 0.00015, text="0: a dry embankment stands"),
            _c("crest_settlement", 0.0018, text="0: a dry embankment stands"),
        ),
        _SH + "test_earth_dam_as_shipped",
        "verification",
        note="the same embankment dry: cohesion 0.02 alone holds it",
    ),
    Entry(
        "rain_slope",
        SHOWCASE,
        "rain_slope",
        (),
        (
            _m("infiltration_time.50", 0.7, "when the rain has soaked half the plateau's depth"),
            _m("infiltration_time.90", 1.1, "0.9 of its depth"),
            _m("slide_displacement", 0.029, "how far the face slides out"),
        ),
        _SH + "test_rain_slope_as_shipped",
        "verification",
        note="72 x 30 cells, t = 16, a rain of 0.02 per second",
    ),
    Entry(
        "rain_slope_dry",
        SHOWCASE,
        "rain_slope",
        (
            "phases.rain.emit.end=0",
            "phases.rain.bodies=[{shape: box, min: [2.9, 1.0], max: [2.92, 1.02]}]",
        ),
        (_c("slide_displacement", 1.2e-07, text="0: a dry slope stands"),),
        _SH + "test_rain_slope_as_shipped",
        "verification",
        note="no rain",
    ),
)

FIGURES = REPO / "docs" / "verification.json"


def _one_names(command: str) -> str:
    """A command with every anti-locking method named by its one name (model.METHOD_IN_USE:
    `anti_locking_method=cell` is the run `anti_locking_method=cell_average` is)."""
    from sandbox.model import METHOD_IN_USE

    def one(m: re.Match) -> str:
        return m.group(1) + METHOD_IN_USE.get(m.group(2), m.group(2))

    return re.sub(r"(--set anti_locking(?:_method)?=)([a-z_]+)", one, command)


def same_run(recorded: str | None, command: str) -> bool:
    """Whether a record of `recorded` is a record of `command`: the same command, or the same
    once the older method names a record was measured with are read as their one names."""
    return recorded is not None and _one_names(recorded) == _one_names(command)


def _with_figures(entries: tuple[Entry, ...], store: dict | None) -> tuple[Entry, ...]:
    """The registry with each check's figure as the page's store last recorded it (nan where
    it has none, or where the record is of another command), so that a figure is written once,
    by `sandbox verify --write`, and a tolerance is judged against what was measured. A
    measured figure with no reference is its own reference."""
    records = (store or {}).get("records", {})
    out = []
    for e in entries:
        r = records.get(e.name)
        values = (
            {c["metric"]: c["value"] for c in r.get("checks", ())}
            if r and same_run(r.get("command"), e.command)
            else {}
        )
        checks = []
        for c in e.checks:
            v = values.get(c.metric)
            fig = float(v) if isinstance(v, (int, float)) else math.nan
            checks.append(
                replace(c, figure=fig, reference=fig if c.kind == "measured" else c.reference)
            )
        out.append(replace(e, checks=tuple(checks)))
    return tuple(out)


def _stored(path: Path) -> dict | None:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


ENTRIES = _with_figures(ENTRIES, _stored(FIGURES))

TIERS = ("fast", "verification")


def entry(name: str) -> Entry:
    for e in ENTRIES:
        if e.name == name:
            return e
    raise KeyError(f"no verify entry {name!r}{_did_you_mean(name)}")


def tolerance(name: str, metric: str) -> float:
    """The tolerance a guarding test applies: the registry's, so the page and the test agree."""
    return entry(name).check(metric).tolerance


def within(name: str, metric: str, value: float) -> bool:
    """Whether a measured value passes the registry's check (|value - reference| < tolerance)."""
    return entry(name).check(metric).passes(float(value))


def _did_you_mean(name: str) -> str:
    match = difflib.get_close_matches(name, [e.name for e in ENTRIES], n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""


def select(only: list[str] | None, quick: bool) -> tuple[list[Entry], str | None]:
    """The entries to run, or the one line for a name not in the registry (exit 2)."""
    if only:
        names = [e.name for e in ENTRIES]
        bad = [n for n in only if n not in names]
        if bad:
            return [], (
                f"--only: expected the name of a verify entry, found {bad[0]!r}"
                f"{_did_you_mean(bad[0])} (`sandbox verify --list` lists them)"
            )
        return [e for e in ENTRIES if e.name in only], None
    return [e for e in ENTRIES if e.quick or not quick], None


# --- running ---------------------------------------------------------------------------------
def measure(name: str, out_dir: Path | None = None, arch: str = "cpu"):
    """Run an entry's scene with its `--set`s: the RunResult (status, message, metrics). The
    guarding tests call this, so that a test runs the very command its page row names."""
    from sandbox.runner import run
    from sandbox.scenario import load_scenario

    e = entry(name)
    return run(load_scenario(e.scene, list(e.sets)), out_dir, arch=arch, keep_history=False)


def failures(name: str, metrics: dict) -> list[str]:
    """Each check of the entry that `metrics` does not pass, as a line (empty: all pass)."""
    out = []
    for c in entry(name).checks:
        v = c.read(metrics)
        if not c.passes(v):
            out.append(
                f"{name}: {c.metric} = {v!r}, outside |v - {c.reference:g}| < "
                f"{c.tolerance:g} (figure {c.figure:g})"
            )
    return out


def run_entry(e: Entry, out_dir: Path, arch: str = "cpu") -> dict:
    """One entry's run, its metrics read back from the summary.json it wrote."""
    t0 = time.perf_counter()
    res = measure(e.name, out_dir, arch)
    wall = time.perf_counter() - t0
    return record(e, json.loads((Path(out_dir) / "summary.json").read_text()), res.message, wall)


def record(e: Entry, summary: dict, message: str = "", wall_s: float = math.nan) -> dict:
    """What the page and its store keep of a run: status, steps, precision and each check's
    value (its pass is judged again against the registry whenever the page is written)."""
    rec = {
        "name": e.name,
        "command": e.command,
        "status": summary["status"],
        "message": message,
        "wall_s": wall_s,
        "steps": summary["steps"],
        "precision": summary["scenario"]["numerics"]["precision"],
        "checks": [],
    }
    for c in e.checks:
        v = c.read(summary["metrics"])
        rec["checks"].append({"metric": c.metric, "value": v, "passes": c.passes(v)})
    return rec


def git_commit(root: Path = REPO) -> str:
    """The commit measured (with "+ uncommitted changes" where the tree differs), or unknown."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10
        )
        if head.returncode != 0:
            return "unknown"
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
        )
        return head.stdout.strip() + (" + uncommitted changes" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def run_all(
    entries: list[Entry], out: Path | None = None, arch: str = "cpu", log=print
) -> list[dict]:
    records = []
    with tempfile.TemporaryDirectory(prefix="sandbox_verify_") as tmp:
        for e in entries:
            folder = (out if out is not None else Path(tmp)) / e.name
            rec = run_entry(e, folder, arch)
            records.append(rec)
            log(
                f"{e.name}: {rec['status']}, "
                + ", ".join(
                    f"{c['metric']} {_fmt(c['value'])} ({'ok' if c['passes'] else 'OUTSIDE'})"
                    for c in rec["checks"]
                )
                + f" ({rec['wall_s']:.1f} s)"
            )
    return records


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return str(x)
    if 0 < abs(x - 1) < 1e-3:  # a ratio next to 1: the digits that differ
        return f"{x:.6g}"
    return f"{x:.4g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"


def _cores() -> str:
    threads = os.environ.get("SANDBOX_THREADS")
    return f"{os.cpu_count()} cores" + (f" (SANDBOX_THREADS={threads})" if threads else "")


def session(
    quick: bool,
    only: list[str] | None,
    runs: int,
    wall_s: float,
    commit: str | None = None,
    scope: str | None = None,
) -> dict:
    """Where, when and on what one `sandbox verify` measured (each record names its session);
    `scope` says what ran where another command (bench, lesson) words it its own way."""
    scope = scope or (
        "--only " + " ".join(only) if only else "--quick" if quick else "every entry, full size"
    )
    return {
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "commit": commit or git_commit(),
        "machine": f"{platform.platform()}, {platform.processor() or platform.machine()}, "
        f"{_cores()}, Python {platform.python_version()}",
        "scope": scope,
        "runs": runs,
        "wall_s": wall_s,
    }


def merge(stored: dict | None, records: list[dict], run: dict) -> dict:
    """The page's store with this run's records in place of the same entries' older ones. A
    stored record whose entry is gone from the registry, or whose command has changed since
    (other `--set`s: another run), is dropped; sessions no record names any more go too."""
    by = {e.name: e for e in ENTRIES}
    return merge_store(
        stored, records, run, list(by), lambda name, r: same_run(r.get("command"), by[name].command)
    )


def merge_store(
    stored: dict | None,
    records: list[dict],
    run: dict,
    names: list[str],
    stands=lambda name, record: True,
) -> dict:
    """A page's store ({"sessions", "records"}) with `records` (each with its "name") in place
    of the older records of the same names, under a new session `run`. `names` are every name
    a page has, in its order: a stored record of another name is dropped, and so is one for
    which stands(name, record) is false; sessions no record names any more go too. Used by
    `sandbox verify --write` and `sandbox lesson all --write`."""
    stored = stored or {"sessions": {}, "records": {}}
    sessions = dict(stored.get("sessions", {}))
    sid = str(1 + max((int(k) for k in sessions), default=0))
    sessions[sid] = run
    known = set(names)
    kept = {n: r for n, r in stored.get("records", {}).items() if n in known and stands(n, r)}
    for r in records:
        kept[r["name"]] = dict(r, session=sid)
    used = {r["session"] for r in kept.values()}
    return {
        "sessions": {k: v for k, v in sessions.items() if k in used},
        "records": {n: kept[n] for n in names if n in kept},
    }


def session_lines(sessions: dict) -> list[str]:
    """A page's list of the runs behind it: date, commit, machine and scope of each."""
    return [
        f"- run {sid}: {ss['date']}, commit {ss['commit']}, {ss['machine']}; "
        f"scope: {ss['scope']} ({ss['runs']} runs, {ss['wall_s']:.0f} s)"
        for sid, ss in sessions.items()
    ]


def store_path(page_path: Path) -> Path:
    """The records behind a page: beside it, the same name with .json."""
    return Path(page_path).with_suffix(".json")


def load_store(page_path: Path) -> dict | None:
    return _stored(store_path(page_path))


def page(store: dict, command: str = "sandbox verify --write docs/verification.md") -> str:
    """The page: what was run, on what, and every figure beside its reference and its test,
    judged against the registry as it stands. Every registry entry has its rows; one that no
    run has measured yet says so."""
    records, sessions = store["records"], store["sessions"]
    precisions = sorted({r["precision"] for r in records.values()})
    lines = [
        "# Verification: the measured figures, run again",
        "",
        f"Written by `{command}` (sandbox/verify.py, whose ENTRIES are the registry). A run "
        "with `--only` or `--quick` replaces those entries' rows and keeps the others as last "
        "measured (the records: the .json of the same name beside this page); each row names "
        "the run that measured it.",
        "",
        f"- precision: {', '.join(precisions) or 'none measured'}",
        f"- entries: {len(ENTRIES)}, measured {len(records)}",
        "",
        "The runs behind this page:",
        "",
    ]
    lines += session_lines(sessions)
    lines += [
        "",
        "Each row: the command a user types, the metric read from that run's summary.json, the "
        "value measured, its reference (an error metric is itself the distance from it), "
        "the bound the guarding test puts on it, whether this value passes it, and the test's "
        "node id and tier (fast: `pytest`; verification: `pytest -m verification`). The "
        "guarding tests read their bound from the same registry, whose figures are these "
        "values as measured, and tests/verify/test_verify.py checks that each bound is within "
        "twice its figure's distance from the reference (a ratio: within 20% of the figure).",
        "",
    ]
    for table in dict.fromkeys(e.table for e in ENTRIES):
        entries = [e for e in ENTRIES if e.table == table]
        lines += [
            f"## {table}",
            "",
            "| entry | command | metric | measured | reference | test's bound | passes | "
            "test (tier) | run |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for e in entries:
            r = records.get(e.name)
            values = {c["metric"]: c["value"] for c in (r or {}).get("checks", ())}
            for i, ck in enumerate(e.checks):
                first = i == 0
                text = ck.reference_text.replace("|", "\\|")  # a table cell's bar
                ref = (
                    f"none: {text}"
                    if ck.kind == "measured"
                    else f"{ck.reference:g} ({text})"
                    if ck.kind == "ratio" or ck.reference
                    else text
                )
                bound = (
                    f"\\|v - {ck.reference:g}\\| < {ck.tolerance:g}"
                    if ck.kind == "ratio" or ck.reference
                    else f"< {ck.tolerance:g}"
                )
                v = values.get(ck.metric)
                if r is None or v is None:
                    shown, status = "not measured", ""
                else:
                    shown = _fmt(v)
                    status = (
                        "yes"
                        if ck.passes(v)
                        else ("NO" if r["status"] == "ok" else f"NO ({r['status']})")
                    )
                lines.append(
                    f"| {e.name if first else ''} | {('`' + e.command + '`') if first else ''}"
                    f" | {ck.metric} | {shown} | {ref} | {bound} | {status} | "
                    f"{('`' + e.test + '` (' + e.tier + ')') if first else ''} | "
                    f"{r['session'] if first and r else ''} |"
                )
        lines.append("")
        lines += [f"- {e.name}: {e.note}." for e in entries if e.note]
        lines.append("")
    timed = [(n, r) for n, r in records.items() if math.isfinite(r.get("wall_s", math.nan))]
    lines += [
        "Run seconds of each entry (the machine of its run, the runs one after another): "
        + ", ".join(f"{n} {r['wall_s']:.0f}" for n, r in timed)
        + ".",
        "",
    ]
    return "\n".join(lines)


def verify(
    quick: bool = False,
    only: list[str] | None = None,
    write: Path | None = None,
    out: Path | None = None,
    arch: str = "cpu",
    log=print,
) -> tuple[list[dict], str]:
    """Run the selected entries; with `write`, merge them into the page's store (a partial run
    keeps the other entries' rows) and write the store and the page, each whole."""
    from sandbox import atomic

    entries, problem = select(only, quick)
    if problem:
        raise ValueError(problem)
    commit = git_commit()  # the code measured is the code at the start
    t0 = time.perf_counter()
    records = run_all(entries, out, arch, log)
    run = session(quick, only, len(records), time.perf_counter() - t0, commit)
    store = merge(load_store(write) if write is not None else None, records, run)
    command = "sandbox verify" + (f" --write {write}" if write is not None else "")
    text = page(store, command)
    if write is not None:
        atomic.write_text(store_path(write), json.dumps(store, indent=1) + "\n")
        atomic.write_text(write, text)
    return records, text


def rewrite_page(write: Path) -> str:
    """The page again from the records beside it (PAGE with .json), nothing run: after a change
    of the registry's texts, the figures stay as measured. ValueError (one line) when there are
    no records to read."""
    from sandbox import atomic

    store = load_store(write)
    if not isinstance(store, dict) or not {"records", "sessions"} <= set(store):
        raise ValueError(
            f"{store_path(write)}: expected the records of a `sandbox verify "
            f"--write {write}` run, found none that can be read"
        )
    text = page(store, f"sandbox verify --write {write}")
    atomic.write_text(write, text)
    return text

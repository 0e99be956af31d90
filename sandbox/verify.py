"""`sandbox verify`: the measurements behind the README's measured tables, run again and written
as one page (`sandbox verify --write docs/verification.md`).

ENTRIES is the one registry of them. Each entry is a scene and the `--set`s a user types, the
metrics read from that run's summary.json, and for each metric its reference (analytic or
experimental), the figure last measured (the one the README's page shows), the tolerance of the
test that guards it and that test's node id and tier. The guarding tests read their tolerance
from here (`tolerance()`, `within()`), so a tolerance cannot drift from what the page says, and
tests/test_verify.py checks every entry: its node id is collected by pytest at the tier the
entry names, its figure passes its own tolerance, and the tolerance is within a factor of 2 of
the figure's distance from its reference (for a ratio: within 20% of the figure), issue 16's
rule: a test far looser than the figure it guards guards nothing.

Each entry runs in this process into a temporary folder (or `--out DIR/NAME`); the page is
written through a temporary file and moved into place.
"""
from __future__ import annotations

import datetime as _dt
import difflib
import json
import math
import os
import platform
import shlex
import subprocess
import tempfile
import time
from dataclasses import dataclass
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
    figure: float          # as measured for the README's page (what the rule is judged on)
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
        dist = abs(self.figure - self.reference)
        if self.kind == "measured" and self.reference != self.figure:
            return f"{self.metric}: a measured figure is its own reference"
        if not self.passes(self.figure):
            return (f"{self.metric}: the figure {self.figure:g} is {dist:.3g} from its reference "
                    f"{self.reference:g}, outside its own tolerance {self.tolerance:g}")
        limit = 2.0 * dist
        if self.kind == "ratio":
            limit = max(limit, 0.2 * abs(self.figure))
        if self.kind == "measured":
            limit = 0.2 * abs(self.figure)
        if self.tolerance > limit * (1 + 1e-12):
            why = {"ratio": "twice its distance or 20% of the figure",
                   "measured": "20% of the figure"}.get(self.kind, "twice its distance")
            return (f"{self.metric}: tolerance {self.tolerance:g} is above {why} "
                    f"({limit:.3g}; the figure {self.figure:g}, reference {self.reference:g})")
        return None


@dataclass(frozen=True)
class Entry:
    name: str
    table: str             # the README section whose figures these are
    scene: str
    sets: tuple[str, ...]
    checks: tuple[Check, ...]
    test: str              # the node id of the guarding test
    tier: str              # "fast" or "verification"
    quick: bool = False    # in `sandbox verify --quick`
    note: str = ""

    @property
    def command(self) -> str:
        return " ".join(["sandbox run", self.scene] + [f"--set {shlex.quote(s)}"
                                                        for s in self.sets])

    def check(self, metric: str) -> Check:
        for c in self.checks:
            if c.metric == metric:
                return c
        raise KeyError(f"{self.name} has no check of {metric!r} "
                       f"({', '.join(c.metric for c in self.checks)})")


def _c(metric, figure, tolerance, reference=0.0, text="", kind="error") -> Check:
    return Check(metric, reference, text, figure, tolerance, kind)


def _r(metric, figure, tolerance, text, reference=1.0) -> Check:
    """A ratio against its reference (1 unless said)."""
    return Check(metric, reference, text, figure, tolerance, "ratio")


def _m(metric, figure, tolerance, text) -> Check:
    """A figure with no reference, held within 20% of itself."""
    return Check(metric, figure, text, figure, tolerance, "measured")


MEASURED = "Measured results"
DRAG = "Drag between phases"
SEEPAGE = "Seepage"
_S = "tests/test_scenes.py::"
_P = "tests/test_seepage.py::"
_I = "tests/test_interaction.py::"
_RIGID = ("the rigid-body solution of physics.md section 7 (E2_rel: alpha's mean square velocity "
          "error over |w0|^2, the square of the README's E / |w0|)")


def _drag(scheme: str, figure: float, tolerance: float, quick: bool = False) -> Entry:
    return Entry(f"drag_relaxation_{scheme}", DRAG, "drag_relaxation",
                 ("domain.cells=[32,16]", f"interaction.scheme={scheme}"),
                 (_c("E2_rel.alpha", figure, tolerance, text=_RIGID),),
                 _I + f"test_drag_relaxation_against_the_rigid_body_solution[{scheme}]", "fast",
                 quick=quick, note="h = 1/16, d_p = h/2, mu = 4, t_f = 3 tau")
_BAR = ("vibrating bar: the first axial mode of a bar fixed at one end, "
        "omega = (pi / 2L) sqrt(E' / rho)")
_MM = "Martin and Moyce (1952), the surge front's x / a against t sqrt(2 g / a)"
_TZ = "Terzaghi's series (docs/seepage.md)"
_NU03 = ("phases.bar.material.bulk_modulus=83.33333333333333",
         "phases.bar.material.shear_modulus=38.46153846153846", "time.end=12")

ENTRIES: tuple[Entry, ...] = (
    Entry("free_fall", MEASURED, "free_fall", (),
          (_c("velocity_error", 4.95e-15, 9.9e-15, text="g t, the mean velocity of a falling block "
                                                      "(relative)"),),
          _S + "test_free_fall_follows_g_t_and_keeps_its_mass", "fast", quick=True,
          note="round-off: the tolerance is twice the figure"),
    Entry("colliding_blocks", MEASURED, "colliding_blocks", (),
          (_c("momentum_drift", 3.64e-14, 7.2e-14, text="the initial total momentum (relative "
                                                       "drift)"),),
          _S + "test_colliding_blocks_conserve_momentum", "fast", quick=True,
          note="round-off: the tolerance is twice the figure"),
    Entry("hydrostatic_column", MEASURED, "hydrostatic_column", (),
          (_c("pressure_error", 0.004406, 0.0088, text="rho g depth (RMS of the row-averaged "
                                                     "error over rho g H)"),),
          _S + "test_hydrostatic_column_settles_to_rho_g_depth", "fast", quick=True),
    Entry("vibrating_bar_h1", MEASURED, "vibrating_bar", ("domain.cells=[26,1]",),
          (_c("frequency_error", 7.11e-4, 1.4e-3, text=_BAR),),
          _S + "test_vibrating_bar_frequency[[26,1]]", "fast", note="h = 1"),
    Entry("vibrating_bar", MEASURED, "vibrating_bar", (),
          (_c("frequency_error", 2.06e-4, 4.1e-4, text=_BAR),),
          _S + "test_vibrating_bar_frequency[[52,2]]", "fast", quick=True,
          note="h = 0.5 (the shipped grid, 52 x 2); the test also asks it below h = 1's"),
    Entry("vibrating_bar_h025", MEASURED, "vibrating_bar", ("domain.cells=[104,4]",),
          (_c("frequency_error", 5.94e-5, 1.18e-4, text=_BAR),),
          _S + "test_vibrating_bar_fine_grid_beats_default", "verification",
          note="h = 0.25; the test also asks it below h = 0.5's"),
    Entry("vibrating_bar_nu03", MEASURED, "vibrating_bar", _NU03,
          (_c("frequency_error", 1.379e-3, 2.7e-3, text=_BAR + " with E' = E / (1 - nu^2), "
                                                         "nu = 0.3 (the bar's top is free)"),),
          _S + "test_vibrating_bar_at_nu_03_follows_the_plane_strain_axial_modulus", "fast",
          note="against the old reference K + 4G/3 the test asks an error above 0.05"),
    Entry("dam_break", MEASURED, "dam_break", (),
          (_c("front_error", 0.0435, 0.05, text=_MM + ", at the frozen gate lag 0.232"),
           _c("front_error_raw", 0.138, 0.2, text=_MM + ", no lag")),
          _S + "test_dam_break_front_against_martin_and_moyce", "fast",
          note="h = a/16; front_shift, the lag this run alone would fit, is a diagnostic"),
    Entry("dam_break_a32", MEASURED, "dam_break", ("domain.cells=[128,80]",),
          (_c("front_error", 0.0216, 0.043, text=_MM + ", at the frozen gate lag 0.232"),
           _c("front_error_raw", 0.175, 0.25, text=_MM + ", no lag")),
          _S + "test_dam_break_finer_grid", "verification", note="h = a/32"),
    # --- drag ---------------------------------------------------------------------------------
    _drag("bangbang_node", 2.268e-2, 4.5e-2),
    _drag("bangbang_particle", 3.567e-3, 7.1e-3),
    _drag("svf_node", 1.83e-4, 3.6e-4, quick=True),
    _drag("svf_particle", 1.79e-4, 3.5e-4),
    _drag("svf_capped", 1.444e-3, 2.8e-3),
    Entry("drag_fixed_stone", DRAG, "drag_fixed_stone", (),
          (_c("terminal_velocity_error", 0.002479, 0.0049,
              text="the terminal velocity m g / (mu V) of a disk in a fixed stone"),),
          _I + "test_fixed_stone_terminal_velocity_at_every_stiffness[10.0]", "fast",
          quick=True, note="svf_node, mu = 10 (x = 2e-3); the test's other mu are round-off "
                           "and keep its bound of 0.01"),
    # --- seepage ------------------------------------------------------------------------------
    Entry("stone_static", SEEPAGE, "stone_static", (),
          (_c("pore_pressure_error", 0.0311, 0.05, text="the static pore pressure rho_w g depth"),
           _c("max_saturation", 1.00001, 0.05, 1.0, "full pores", kind="ratio")),
          _P + "test_stone_static_pore_pressure_is_hydrostatic[svf_node]", "fast", quick=True,
          note="svf_node, 16 x 32"),
    Entry("stone_static_bangbang", SEEPAGE, "stone_static", ("interaction.scheme=bangbang_node",),
          (_c("pore_pressure_error", 0.0311, 0.05, text="the static pore pressure rho_w g depth"),
           _c("max_saturation", 1.00001, 0.05, 1.0, "full pores", kind="ratio")),
          _P + "test_stone_static_pore_pressure_is_hydrostatic[bangbang_node]", "fast"),
    Entry("stone_static_n025", SEEPAGE, "stone_static",
          ("phases.stone.porosity=0.25", "interaction.porosity=0.25",
           "interaction.hydraulic_conductivity=0.02"),
          (_c("pore_pressure_error", 0.04938, 0.05, text="the static pore pressure rho_w g depth"),
           _c("max_saturation", 1.00001, 0.05, 1.0, "full pores", kind="ratio")),
          _P + "test_stone_static_other_porosity", "fast", note="porosity 0.25, k = 0.02"),
    Entry("permeameter", SEEPAGE, "permeameter", (),
          (_c("darcy_ratio", 1.057, 0.1, 1.0, "Darcy's rate k (h + L) / L", kind="ratio"),
           _c("max_saturation", 1.126, 0.2, 1.0, "full pores", kind="ratio")),
          _P + "test_permeameter_drains_at_darcys_rate[svf_node]", "fast", quick=True,
          note="svf_node, 16 x 32"),
    Entry("permeameter_bangbang", SEEPAGE, "permeameter", ("interaction.scheme=bangbang_node",),
          (_c("darcy_ratio", 1.050, 0.1, 1.0, "Darcy's rate k (h + L) / L", kind="ratio"),
           _c("max_saturation", 1.113, 0.2, 1.0, "full pores", kind="ratio")),
          _P + "test_permeameter_drains_at_darcys_rate[bangbang_node]", "fast"),
    Entry("permeameter_fine", SEEPAGE, "permeameter", ("domain.cells=[32,64]",),
          (_c("darcy_ratio", 1.038, 0.1, 1.0, "Darcy's rate k (h + L) / L", kind="ratio"),
           _c("max_saturation", 1.106, 0.2, 1.0, "full pores", kind="ratio")),
          _P + "test_permeameter_fine[svf_node]", "verification", note="svf_node, 32 x 64"),
    Entry("permeameter_fine_bangbang", SEEPAGE, "permeameter",
          ("domain.cells=[32,64]", "interaction.scheme=bangbang_node"),
          (_c("darcy_ratio", 1.078, 0.1, 1.0, "Darcy's rate k (h + L) / L", kind="ratio"),
           _c("max_saturation", 1.114, 0.2, 1.0, "full pores", kind="ratio")),
          _P + "test_permeameter_fine[bangbang_node]", "verification"),
    Entry("permeameter_n025", SEEPAGE, "permeameter",
          ("phases.stone.porosity=0.25", "interaction.porosity=0.25",
           "interaction.hydraulic_conductivity=0.02"),
          (_c("darcy_ratio", 0.9913, 0.15, 1.0, "Darcy's rate k (h + L) / L", kind="ratio"),),
          _P + "test_permeameter_other_porosity_and_naive", "verification",
          note="porosity 0.25, k = 0.02"),
    Entry("filter_stone", SEEPAGE, "filter_stone", (),
          (_c("drainage_rate/darcy_rate", 1.063, 0.21, 1.0,
              "Darcy's rate through the stone (drainage_rate over darcy_rate)", kind="ratio"),),
          _P + "test_filter_stone_drains_at_darcys_rate", "fast",
          note="a dry stone wets and drains, svf_node, 32 x 32"),
    Entry("filter_stone_bangbang", SEEPAGE, "filter_stone", ("interaction.scheme=bangbang_node",),
          (_c("drainage_rate/darcy_rate", 1.070, 0.21, 1.0,
              "Darcy's rate through the stone (drainage_rate over darcy_rate)", kind="ratio"),),
          _P + "test_filter_stone_bang_bang", "verification"),
    Entry("consolidation", SEEPAGE, "consolidation", (),
          (_c("consolidation_error.0.05", 0.03755, 0.075, text=_TZ + " at T_v = 0.05"),
           _c("consolidation_error.0.2", 0.03713, 0.074, text=_TZ + " at T_v = 0.2"),
           _c("consolidation_error.0.5", 0.04766, 0.095, text=_TZ + " at T_v = 0.5"),
           _c("settlement_error", 0.02094, 0.041, text="the series' settlement")),
          _P + "test_consolidation_follows_terzaghi", "fast", note="GIMP, 4 x 40 cells"),
    Entry("undrained_column", SEEPAGE, "undrained_column", ("time.end=0.25",),
          (_c("undrained_ratio", 1.005, 0.01, 1.0, "Skempton's B p0, B = 0.984",
              kind="ratio"),),
          _P + "test_undrained_column_carries_skempton_b", "fast", quick=True,
          note="GIMP, 4 x 32 cells, closed top"),
)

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
            return [], (f"--only: expected the name of a verify entry, found {bad[0]!r}"
                        f"{_did_you_mean(bad[0])} (`sandbox verify --list` lists them)")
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
            out.append(f"{name}: {c.metric} = {v!r}, outside |v - {c.reference:g}| < "
                       f"{c.tolerance:g} (figure {c.figure:g})")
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
    rec = {"name": e.name, "command": e.command, "status": summary["status"],
           "message": message, "wall_s": wall_s, "steps": summary["steps"],
           "precision": summary["scenario"]["numerics"]["precision"], "checks": []}
    for c in e.checks:
        v = c.read(summary["metrics"])
        rec["checks"].append({"metric": c.metric, "value": v, "passes": c.passes(v)})
    return rec


def git_commit(root: Path = REPO) -> str:
    """The commit measured (with "+ uncommitted changes" where the tree differs), or unknown."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                              text=True, timeout=10)
        if head.returncode != 0:
            return "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=root, capture_output=True, text=True, timeout=10)
        return head.stdout.strip() + (" + uncommitted changes" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def run_all(entries: list[Entry], out: Path | None = None, arch: str = "cpu",
            log=print) -> list[dict]:
    records = []
    with tempfile.TemporaryDirectory(prefix="sandbox_verify_") as tmp:
        for e in entries:
            folder = (out if out is not None else Path(tmp)) / e.name
            rec = run_entry(e, folder, arch)
            records.append(rec)
            log(f"{e.name}: {rec['status']}, " + ", ".join(
                f"{c['metric']} {_fmt(c['value'])} ({'ok' if c['passes'] else 'OUTSIDE'})"
                for c in rec["checks"]) + f" ({rec['wall_s']:.1f} s)")
    return records


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return str(x)
    if 0 < abs(x - 1) < 1e-3:             # a ratio next to 1: the digits that differ
        return f"{x:.6g}"
    return f"{x:.4g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"


def _cores() -> str:
    threads = os.environ.get("SANDBOX_THREADS")
    return f"{os.cpu_count()} cores" + (f" (SANDBOX_THREADS={threads})" if threads else "")


def session(quick: bool, only: list[str] | None, runs: int, wall_s: float,
            commit: str | None = None) -> dict:
    """Where, when and on what one `sandbox verify` measured (each record names its session)."""
    scope = ("--only " + " ".join(only) if only else "--quick" if quick else
             "every entry, full size")
    return {"date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "commit": commit or git_commit(),
            "machine": f"{platform.platform()}, {platform.processor() or platform.machine()}, "
                       f"{_cores()}, Python {platform.python_version()}",
            "scope": scope, "runs": runs, "wall_s": wall_s}


def merge(stored: dict | None, records: list[dict], run: dict) -> dict:
    """The page's store with this run's records in place of the same entries' older ones. A
    stored record whose entry is gone from the registry, or whose command has changed since
    (other `--set`s: another run), is dropped; sessions no record names any more go too."""
    stored = stored or {"sessions": {}, "records": {}}
    sessions = dict(stored.get("sessions", {}))
    sid = str(1 + max((int(k) for k in sessions), default=0))
    sessions[sid] = run
    by = {e.name: e for e in ENTRIES}
    kept = {n: r for n, r in stored.get("records", {}).items()
            if n in by and r.get("command") == by[n].command}
    for r in records:
        kept[r["name"]] = dict(r, session=sid)
    used = {r["session"] for r in kept.values()}
    return {"sessions": {k: v for k, v in sessions.items() if k in used},
            "records": {e.name: kept[e.name] for e in ENTRIES if e.name in kept}}


def store_path(page_path: Path) -> Path:
    """The records behind a page: beside it, the same name with .json."""
    return Path(page_path).with_suffix(".json")


def load_store(page_path: Path) -> dict | None:
    try:
        return json.loads(store_path(page_path).read_text())
    except (OSError, ValueError):
        return None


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
    for sid, ss in sessions.items():
        lines.append(f"- run {sid}: {ss['date']}, commit {ss['commit']}, {ss['machine']}; "
                     f"scope: {ss['scope']} ({ss['runs']} runs, {ss['wall_s']:.0f} s)")
    lines += [
        "",
        "Each row: the command a user types, the metric read from that run's summary.json, the "
        "value measured, its reference (an error metric is itself the distance from it), "
        "the bound the guarding test puts on it, whether this value passes it, and the test's "
        "node id and tier (fast: `pytest`; verification: `pytest -m verification`). The "
        "guarding tests read their bound from the same registry, whose figures are these "
        "values as measured, and tests/test_verify.py checks that each bound is within twice "
        "its figure's distance from the reference (a ratio: within 20% of the figure).",
        "",
    ]
    for table in dict.fromkeys(e.table for e in ENTRIES):
        entries = [e for e in ENTRIES if e.table == table]
        lines += [f"## {table}", "",
                  "| entry | command | metric | measured | reference | test's bound | passes | "
                  "test (tier) | run |", "|---|---|---|---|---|---|---|---|---|"]
        for e in entries:
            r = records.get(e.name)
            values = {c["metric"]: c["value"] for c in (r or {}).get("checks", ())}
            for i, ck in enumerate(e.checks):
                first = i == 0
                ref = (f"none: {ck.reference_text}" if ck.kind == "measured" else
                       f"{ck.reference:g} ({ck.reference_text})" if ck.kind == "ratio"
                       or ck.reference else ck.reference_text)
                bound = (f"\\|v - {ck.reference:g}\\| < {ck.tolerance:g}" if ck.kind == "ratio"
                         or ck.reference else f"< {ck.tolerance:g}")
                v = values.get(ck.metric)
                if r is None or v is None:
                    shown, status = "not measured", ""
                else:
                    shown = _fmt(v)
                    status = "yes" if ck.passes(v) else ("NO" if r["status"] == "ok"
                                                         else f"NO ({r['status']})")
                lines.append(
                    f"| {e.name if first else ''} | {('`' + e.command + '`') if first else ''}"
                    f" | {ck.metric} | {shown} | {ref} | {bound} | {status} | "
                    f"{('`' + e.test + '` (' + e.tier + ')') if first else ''} | "
                    f"{r['session'] if first and r else ''} |")
        lines.append("")
        lines += [f"- {e.name}: {e.note}." for e in entries if e.note]
        lines.append("")
    timed = [(n, r) for n, r in records.items() if math.isfinite(r.get("wall_s", math.nan))]
    lines += ["Run seconds of each entry (the machine of its run, the runs one after another): "
              + ", ".join(f"{n} {r['wall_s']:.0f}" for n, r in timed) + ".", ""]
    return "\n".join(lines)


def verify(quick: bool = False, only: list[str] | None = None, write: Path | None = None,
           out: Path | None = None, arch: str = "cpu", log=print) -> tuple[list[dict], str]:
    """Run the selected entries; with `write`, merge them into the page's store (a partial run
    keeps the other entries' rows) and write the store and the page, each whole."""
    from sandbox import atomic
    entries, problem = select(only, quick)
    if problem:
        raise ValueError(problem)
    commit = git_commit()             # the code measured is the code at the start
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

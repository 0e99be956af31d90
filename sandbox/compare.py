"""Side-by-side comparison of variants of one scene.

    sandbox compare drag_relaxation --vary interaction.scheme=bangbang_node,svf_node --video cmp.mp4

Each `--vary KEY=V1,V2[,...]` is a --set key with the values to try (several --vary: every
combination). The variants run one after another with the same seed, each into OUT/<label>/
with its own history.csv, summary.json (and snapshots when a video, --snapshots or --vtk asks
for them); OUT/compare.csv and OUT/compare.json hold per variant its metric figures, wall time,
steps and status, and the table is printed.

The video (compose) shows one panel per variant, labelled with what differs
(`interaction.scheme=svf_node`, in the colour of its curve), all drawn on one colour scale
(the scene's, as `sandbox run` draws it: for pressure 0 to rho g H of the deepest fluid;
with `color_range="auto"`, the one observed over every variant's snapshots), under one time
stamp; beneath them a plot of the scene's metric as a time series for every variant (SERIES
says which quantity stands for which metric, and the plot says so), drawn up to the current
time with a cursor there. `sandbox render OUT --video ...` composes it again from the
snapshots, with other colours or size.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sandbox.atomic import write_text
from sandbox.methods import color_modes

MAX_ROW_WIDTH = 1920  # default panel size: the scene's, scaled so the row fits this
VARIANT_COLORS = [
    (31, 119, 180),
    (214, 39, 40),
    (44, 160, 44),
    (148, 103, 189),
    (255, 127, 14),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
]


class CompareError(ValueError):
    """Bad --vary syntax or values; the message is one line per problem."""


# ----------------------------------------------------------------------------- --vary
def split_values(text: str) -> list[str]:
    """Split on commas outside brackets and quotes: `[32,16],[64,32]` is two values."""
    out, depth, quote, cur = [], 0, None, []
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "[{(":
            depth += 1
        elif ch in "]})":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur).strip())
            cur = []
            continue
        cur.append(ch)
    out.append("".join(cur).strip())
    return out


def parse_vary(specs: list[str]) -> list[tuple[str, list[str]]]:
    """[(key, [values])] from `KEY=V1,V2,...` texts; CompareError (one line) if malformed."""
    if not specs:
        raise CompareError(
            "compare: expected at least one --vary KEY=V1,V2 "
            "(such as --vary anti_locking=false,true)"
        )
    out: list[tuple[str, list[str]]] = []
    for spec in specs:
        key, sep, raw = spec.partition("=")
        key = key.strip()
        if not sep:
            raise CompareError(
                f"--vary {spec}: expected KEY=V1,V2[,...] (such as "
                f"anti_locking=false,true), found no '='"
            )
        if not key or not all(p.strip() for p in key.split(".")):
            raise CompareError(
                f"--vary {spec}: expected a dotted key path before '=' (such "
                f"as interaction.scheme), found {key!r}"
            )
        values = split_values(raw)
        if any(not v for v in values):
            raise CompareError(
                f"--vary {spec}: expected values separated by commas, found an empty value"
            )
        if len(values) < 2:
            raise CompareError(
                f"--vary {spec}: expected at least two values to compare (V1,V2), found one"
            )
        if len(set(values)) != len(values):
            raise CompareError(f"--vary {spec}: expected different values, found one twice")
        if key in [k for k, _ in out]:
            raise CompareError(
                f"--vary {spec}: {key} is varied twice; give its values in one --vary"
            )
        out.append((key, values))
    return out


@dataclass
class Variant:
    label: str  # what differs: `key=value[, key=value]`
    changes: list[str]  # the `key=value` overrides of this variant
    scenario: object  # its Scenario
    dirname: str

    @property
    def values(self) -> dict[str, str]:
        return dict(c.split("=", 1) for c in self.changes)


def slug(changes: list[str]) -> str:
    """A folder name for a variant: [`domain.cells=[32,16]`, `anti_locking=true`] ->
    `domain.cells=32_16__anti_locking=true`."""
    parts = [
        re.sub(r"[^A-Za-z0-9._=+-]+", "_", re.sub(r"[\[\]{}()'\"]", "", c)).strip("_")
        for c in changes
    ]
    return "__".join(p for p in parts if p) or "variant"


def make_variants(source, vary: list[tuple[str, list[str]]], overrides=()) -> list[Variant]:
    """Load every variant (base overrides, then its --vary values) through the scenario loader;
    the first that fails raises ScenarioError with its lines, `--set K=V` read `--vary K=V`."""
    from sandbox.scenario import ScenarioError, load_scenario

    variants, seen = [], set()
    for combo in itertools.product(*[[f"{k}={v}" for v in values] for k, values in vary]):
        changes = list(combo)
        try:
            scn = load_scenario(source, [*overrides, *changes])
        except ScenarioError as err:
            lines = []
            for line in err.errors:
                for c in changes:
                    line = line.replace(f"--set {c}", f"--vary {c}")
                lines.append(line)
            raise ScenarioError(lines) from None
        label = ", ".join(changes)
        name = slug(changes)
        while name in seen:
            name += "_"
        seen.add(name)
        variants.append(Variant(label, changes, scn, name))
    return variants


# ----------------------------------------------------------------------------- metric series
def series_for(metrics: dict, phases: list[dict], history: dict, snaps: dict) -> tuple:
    """(t, y, label) of the time series that stands for a scene's metric (its first metric
    that has one). `history` is history.csv as columns; `snaps` holds per-snapshot series
    gathered while the snapshots are read ('t', 'front.<phase>', 'max_saturation')."""
    moving = [p["name"] for p in phases if not p["fixed"]] or [phases[0]["name"]]
    t = history.get("time", np.zeros(0))
    for name, params in (metrics or {}).items():
        params = params or {}
        if name == "drag_relaxation":
            a, b = params["alpha"], params["beta"]
            dv = np.hypot(
                history[f"{a}.vx"] - history[f"{b}.vx"], history[f"{a}.vy"] - history[f"{b}.vy"]
            )
            return t, dv, f"drag_relaxation: |v_{a} - v_{b}| [m/s], mass-averaged (history)"
        if name == "surge_front" and f"front.{params['phase']}" in snaps:
            return (
                snaps["t"],
                snaps[f"front.{params['phase']}"],
                f"surge_front: front x of {params['phase']} [m] (snapshots)",
            )
        if name == "saturation" and "max_saturation" in snaps:
            return (
                snaps["t"],
                snaps["max_saturation"],
                "saturation: largest saturation at a particle [-] (snapshots)",
            )
        if name == "vibrating_bar":
            ph = params["phase"]
            return t, history[f"{ph}.vx"], f"vibrating_bar: {ph}.vx [m/s], mass-averaged (history)"
        if name in ("free_fall", "hydrostatic"):
            ph = params["phase"]
            return t, history[f"{ph}.vy"], f"{name}: {ph}.vy [m/s], mass-averaged (history)"
        if name == "momentum":
            names = [p["name"] for p in phases]
            px = sum(history[f"{n}.px"] + history[f"{n}.outflow_px"] for n in names)
            py = sum(history[f"{n}.py"] + history[f"{n}.outflow_py"] for n in names)
            drift = np.hypot(px - px[0], py - py[0]) if len(px) else px
            return t, drift, "momentum: |P(t) - P(0)| [kg m/s], inside + outflow (history)"
    ph = moving[0]
    return (
        t,
        history.get(f"{ph}.vy", np.zeros_like(t)),
        f"{ph}.vy [m/s], mass-averaged (history; the scene has no metric with a time series)",
    )


# ----------------------------------------------------------------------------- running
def run_compare(
    source,
    vary,
    overrides=(),
    out_dir=None,
    *,
    video=None,
    color_by=None,
    size=None,
    fps=None,
    grid=None,
    color_range=None,
    snapshots=False,
    vtk=False,
    arch="cpu",
    quiet=False,
    log=None,
    on_frame=None,
    progress_for=None,
    phases=None,
) -> dict:
    """Run every variant, write compare.csv / compare.json (and the video); returns the
    compare record (its `status`: ok, unstable (some variant), or interrupted).
    `progress_for(variant)`, if given, makes each variant's `progress` for runner.run (called
    at every output, its `step(sim)` after every step): a caller that measures something
    every step (a lesson) plugs in there; by default a Progress bar unless `quiet`."""
    from sandbox import runner
    from sandbox.progress import Progress

    variants = make_variants(source, vary, overrides)
    base = variants[0].scenario
    out = Path(out_dir) if out_dir else Path("output") / f"compare_{base.name}"
    out.mkdir(parents=True, exist_ok=True)
    keep = bool(video or snapshots or vtk)
    record = {
        "scenario": str(source),
        "name": base.name,
        "overrides": list(overrides),
        "vary": [{"key": k, "values": v} for k, v in vary],
        "variants": [
            {
                "label": v.label,
                "dir": v.dirname,
                "changes": v.changes,
                "status": "not run",
                "message": "",
                "steps": 0,
                "wall_s": None,
                "metrics": {},
            }
            for v in variants
        ],
        "video": None,
        "status": "ok",
    }
    interrupted = False
    try:
        for v, row in zip(variants, record["variants"]):
            opts = runner.Outputs(
                snapshots=keep,
                vtk=vtk,
                render=runner.render_options_for(
                    v.scenario,
                    color_by=color_by,
                    size=size,
                    grid=grid,
                    color_range=None if color_range == "auto" else color_range,
                    phases=phases,
                ),
            )
            prog = (
                progress_for(v)
                if progress_for is not None
                else None
                if quiet
                else Progress(label=f"{base.name} [{v.label}]")
            )
            try:
                res = runner.run(
                    v.scenario,
                    out / v.dirname,
                    arch=arch,
                    progress=prog,
                    keep_history=False,
                    outputs=opts,
                )
            except ValueError as exc:  # a variant the engine cannot build
                row.update(status="error", message=" ".join(str(exc).split()))
                continue
            s = res.summary
            row.update(
                status=res.status,
                message=res.message,
                steps=s["steps"],
                wall_s=s["wall_s"]["total"],
                metrics=s["metrics"],
            )
            if log:
                log(
                    f"{base.name} [{v.label}]: {res.status}, {s['steps']} steps, "
                    f"{s['wall_s']['total']:.1f} s"
                )
            if res.status == "interrupted":
                interrupted = True
                break
    except KeyboardInterrupt:
        interrupted = True
    statuses = [r["status"] for r in record["variants"]]
    record["status"] = (
        "interrupted"
        if interrupted
        else "unstable"
        if "unstable" in statuses
        else "error"
        if "error" in statuses
        else "ok"
    )
    _write_tables(out, record)
    if video and not interrupted:
        done = [
            (r["label"], out / r["dir"])
            for r in record["variants"]
            if r["status"] in ("ok", "unstable")
        ]
        if done:
            try:
                info = compose(
                    out,
                    video,
                    color_by=color_by,
                    size=size,
                    fps=fps,
                    grid=grid,
                    color_range=color_range,
                    on_frame=on_frame,
                    phases=phases,
                )
                record["video"] = info
            except KeyboardInterrupt:
                record["status"] = "interrupted"
                record["video"] = {"path": str(video), "interrupted": True}
            _write_tables(out, record)
    record["out_dir"] = str(out)
    return record


def _figures(record) -> list[str]:
    names: list[str] = []
    for r in record["variants"]:
        for k in r["metrics"]:
            if k not in names:
                names.append(k)
    return names


def _cell(v) -> str:
    if v is None:
        return ""
    return repr(float(v)) if isinstance(v, (float, int, np.floating)) else str(v)


def _write_tables(out: Path, record: dict) -> None:
    keys = [d["key"] for d in record["vary"]]
    figs = _figures(record)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["variant", *keys, *figs, "wall_s", "steps", "status"])
    for r in record["variants"]:
        vals = dict(c.split("=", 1) for c in r["changes"])
        w.writerow(
            [
                r["label"],
                *[vals[k] for k in keys],
                *[_cell(r["metrics"].get(f)) for f in figs],
                "" if r["wall_s"] is None else f"{r['wall_s']:.3f}",
                r["steps"],
                r["status"],
            ]
        )
    write_text(out / "compare.csv", buf.getvalue())
    write_text(out / "compare.json", json.dumps(record, indent=2, default=str) + "\n")


def table(record: dict) -> str:
    """The comparison as an aligned text table."""
    figs = _figures(record)

    def num(x):
        if x is None:
            return "-"
        if isinstance(x, float):
            return f"{x:.4g}"
        return str(x)

    head = ["variant", *figs, "wall_s", "steps", "status"]
    rows = [
        [
            r["label"],
            *[num(r["metrics"].get(f)) for f in figs],
            "-" if r["wall_s"] is None else f"{r['wall_s']:.1f}",
            str(r["steps"]),
            r["status"],
        ]
        for r in record["variants"]
    ]
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows)]
    lines = [
        "  ".join(
            str(x).ljust(wd) if i == 0 else str(x).rjust(wd)
            for i, (x, wd) in enumerate(zip(line, widths))
        )
        for line in [head, *rows]
    ]
    return "\n".join(lines)


# ----------------------------------------------------------------------------- composing
def _plot_strip(width, height, curves, t_end, ylabel, fs):
    """The metric plot under the panels: (full, faint, x_of(t), (top, bottom) of the axes)."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    dpi = 100
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi, facecolor="white")
    FigureCanvasAgg(fig)
    pt = fs * 72.0 / dpi
    left, right = 64 / width, 1 - 16 / width
    bottom, top = (fs * 2.6) / height, 1 - (fs * 2.0) / height
    ax = fig.add_axes([left, bottom, right - left, max(top - bottom, 0.1)])
    lines, handles = [], []
    for label, color, t, y in curves:
        c = tuple(np.array(color) / 255.0)
        (ln,) = ax.plot(t, y, color=c, lw=1.6)
        lines.append(ln)
        handles.append(Line2D([], [], color=c, lw=2.0, label=label))
    ax.set_xlim(0.0, t_end if t_end > 0 else 1.0)
    ax.set_xlabel("t [s]", fontsize=pt, labelpad=1)
    ax.tick_params(labelsize=pt * 0.9, pad=1)
    ax.set_title(ylabel, fontsize=pt, loc="left", pad=3)
    ax.grid(True, color="0.9", lw=0.6)
    ax.legend(handles=handles, fontsize=pt * 0.85, loc="best", framealpha=0.85)
    with matplotlib.rc_context({"path.simplify": False}):
        fig.canvas.draw()
        full = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
        for ln in lines:
            ln.set_alpha(0.22)
        fig.canvas.draw()
        faint = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    x0 = ax.transData.transform((0.0, 0.0))[0]
    x1 = ax.transData.transform((ax.get_xlim()[1], 0.0))[0]
    bb = ax.get_window_extent()
    span = (int(height - bb.y1), int(height - bb.y0))
    t1 = ax.get_xlim()[1]

    def x_of(t):
        return int(round(x0 + (x1 - x0) * min(max(t / t1, 0.0), 1.0)))

    return full, faint, x_of, span


def load_record(folder: Path) -> dict:
    return json.loads((Path(folder) / "compare.json").read_text())


def shared_scene_range(metas, color_by: str) -> tuple[float, float]:
    """The colour scale the panels share by default: each variant's own (the range its run
    drew with, or the scene's physical one, as `sandbox run` and `sandbox render` take it;
    for pressure 0 to rho g H of the deepest fluid), widened to hold them all."""
    from sandbox.render import options_from_meta

    los, his = [], []
    for m in metas:
        rng = options_from_meta(m, color_by).color_range or m["ranges"][color_by]
        los.append(float(rng[0]))
        his.append(float(rng[1]))
    return min(los), max(his)


def compose(
    out_dir,
    video,
    *,
    color_by=None,
    size=None,
    fps=None,
    grid=None,
    color_range=None,
    on_frame=None,
    phases=None,
) -> dict:
    """The side-by-side video of a comparison folder's variants, from their snapshots
    (`phases`: the phases drawn, in order, as render.RenderOptions; by default the run's)."""
    from sandbox import snapshots as snp
    from sandbox.observe import read_csv_table
    from sandbox.render import (
        BG,
        TEXT,
        Renderer,
        RenderOptions,
        frame_size,
        put_text,
        round16,
        time_text,
    )
    from sandbox.video import VideoWriter

    out = Path(out_dir)
    record = load_record(out)
    rows = [
        r
        for r in record["variants"]
        if (out / r["dir"] / snp.SNAP_DIR).is_dir() and snp.list_snapshots(out / r["dir"])
    ]
    if not rows:
        raise CompareError(
            f"{out}: no variant has snapshots (run compare with --video or --snapshots)"
        )
    paths = [snp.list_snapshots(out / r["dir"]) for r in rows]
    first = [snp.read(p[0]) for p in paths]
    meta0 = first[0].meta
    rmeta = meta0.get("render", {})
    color_by = color_by or rmeta.get("color_by", "phase")
    scaled = color_modes.get(color_by).field  # drawn on a colour scale, shared by the panels
    n = len(rows)
    if size is None:
        w, h = rmeta.get("size", [768, 384])
        f = min(1.0, MAX_ROW_WIDTH / (n * w))
        size = (w * f, h * f)
    pw, ph = frame_size(size)
    fps = int(fps or rmeta.get("fps", 30))
    grid = bool(rmeta.get("grid_lines", False) if grid is None else grid)
    phases = tuple(phases or rmeta.get("phases") or ()) or None

    # one pass over every snapshot: the shared colour scale and the snapshot-made series
    series_snap, times = [], []
    lo, hi = math.inf, -math.inf
    for _row, plist in zip(rows, paths):
        acc = {"t": [], "max_saturation": []}
        ts = []
        for p in plist:
            s = snp.read(p)
            ts.append(s.time)
            acc["t"].append(s.time)
            sat = []
            for phm in s.meta["phases"]:
                arrs = s.phases[phm["name"]]
                a = arrs["active"].astype(bool)
                x = arrs["x"][a]
                key = f"front.{phm['name']}"
                acc.setdefault(key, []).append(
                    float(x[:, 0].max()) + 0.5 * phm["spacing"] if len(x) else math.nan
                )
                if a.any():
                    sat.append(float(arrs["saturation"][a].max()))
            acc["max_saturation"].append(max(sat) if sat else math.nan)
            if scaled and color_range == "auto":
                a_, b_ = snp.observed_bounds(s, color_by)
                lo, hi = min(lo, a_), max(hi, b_)
        series_snap.append({k: np.array(v, dtype=float) for k, v in acc.items()})
        times.append(np.array(ts))
    shared = (
        None
        if not scaled
        else tuple(snp.scale_of(lo, hi, color_by))
        if color_range == "auto"
        else tuple(float(v) for v in color_range)
        if color_range is not None
        else shared_scene_range([s.meta for s in first], color_by)
    )

    fs = int(min(max(round(min(pw, ph) / 28), 9), 18))
    head_h = fs + max(6, fs // 2) + 4
    plot_h = max(144, round16(0.45 * ph))
    W = pw * n
    H = -(-(head_h + ph + plot_h) // 16) * 16  # up to a multiple of 16: the plot grows
    plot_h = H - head_h - ph
    colors = [VARIANT_COLORS[i % len(VARIANT_COLORS)] for i in range(n)]
    renderers = []
    for i, (r, s0) in enumerate(zip(rows, first)):
        title = r["label"] + ("" if r["status"] == "ok" else f" ({r['status']})")
        renderers.append(
            Renderer(
                s0.meta,
                RenderOptions(
                    color_by=color_by,
                    size=(pw, ph),
                    grid=grid,
                    color_range=shared,
                    title=title,
                    title_color=colors[i],
                    show_time=False,
                    phases=phases,
                ),
            )
        )

    curves, ylabel = [], ""
    for i, r in enumerate(rows):
        summ = json.loads((out / r["dir"] / "summary.json").read_text())
        hist_path = out / r["dir"] / "history.csv"
        hist = read_csv_table(hist_path) if hist_path.exists() else {}
        t, y, ylabel = series_for(
            summ["scenario"].get("metrics", {}), first[i].meta["phases"], hist, series_snap[i]
        )
        value = ", ".join(r["changes"][k].split("=", 1)[1] for k in range(len(r["changes"])))
        curves.append((value, colors[i], t, y))
    t_end = max(float(tt[-1]) for tt in times)
    full, faint, x_of, (ay0, ay1) = _plot_strip(
        W, plot_h, curves, max(t_end, float(meta0.get("end", t_end))), ylabel, fs
    )

    # the timeline: the snapshots of the variant that has most; the others show their latest
    timeline = max(times, key=len)
    header = np.empty((head_h, W, 3), np.uint8)
    header[:] = BG
    keys = ", ".join(d["key"] for d in record["vary"])
    put_text(header, f"{record['name']}: comparing {keys}", 6, 3, fs, bold=True, max_w=int(W * 0.7))
    writer = VideoWriter(video, fps, (W, H))
    frames = 0
    panels = [(r["label"], (i * pw, head_h, (i + 1) * pw, head_h + ph)) for i, r in enumerate(rows)]
    cache: dict = {}
    try:
        for t in timeline:
            img = np.empty((H, W, 3), np.uint8)
            img[:] = BG
            img[:head_h] = header
            put_text(
                img,
                time_text(float(t), float(meta0.get("output_every", 0.01))),
                W - 6,
                3,
                fs,
                fg=TEXT,
                anchor="right",
            )
            for i, (rend, plist, ts) in enumerate(zip(renderers, paths, times)):
                k = int(np.searchsorted(ts, t + 1e-9 * max(1.0, abs(t)), side="right")) - 1
                k = max(k, 0)
                if cache.get(i, (None,))[0] != k:
                    cache[i] = (k, rend.draw(snp.read(plist[k])))
                img[head_h : head_h + ph, i * pw : (i + 1) * pw] = cache[i][1]
            strip = faint.copy()
            cx = x_of(float(t))
            strip[:, :cx] = full[:, :cx]
            strip[ay0:ay1, max(cx - 1, 0) : cx + 1] = (60, 60, 60)
            img[head_h + ph :] = strip
            if on_frame is not None:
                on_frame(img, float(t))
            writer.write(img)
            frames += 1
    finally:
        writer.close()
    return {
        "path": str(video),
        "frames": frames,
        "size": [W, H],
        "fps": fps,
        "panel_size": [pw, ph],
        "panels": [{"label": lb, "rect": list(rc)} for lb, rc in panels],
        "color_by": color_by,
        "color_range": list(shared) if shared else None,
        "series": ylabel,
    }

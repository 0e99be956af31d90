"""Convergence studies: sweep the grid spacing h and the particle spacing d_p/h, fit the rates.

docs/theory/references.md#the-error-measure: E = sqrt(E2), the RMS velocity error of a phase
against the rigid-body solution, is modelled as E <= a h^gamma + b (d_p/h)^delta. Two sweeps
separate the terms:

* the h sweep runs `cells` (cells per unit length, h = 1/N) at a fixed particles_per_cell
  (`fixed_ppc`, so d_p/h = 1/fixed_ppc is fixed); gamma is the least-squares slope of log E
  against log h;
* the ppc sweep runs `ppcs` at a fixed N (`fixed_cells`); d_p/h = 1/ppc, and delta is the slope
  of log E against log(d_p/h).

    convergence("drag_relaxation", ["bangbang_node", "svf_node"], cells=[16, 32, 64],
                ppcs=[1, 2, 3, 4])

Each distinct (scheme, cells, ppc) is simulated once: a configuration that both sweeps contain
(N = fixed_cells with ppc = fixed_ppc) is one run, reported in both sweeps (its ppc-sweep row
says `reused`). Runs are independent, so they go to `jobs` worker processes (the "spawn" start
method: each worker starts Taichi afresh). With jobs > 1 the workers share the machine's cores
(each Taichi gets cpu_count // jobs threads unless SANDBOX_THREADS is set), so wall times are
comparable among themselves but not with a run alone; note too that Taichi's offline cache
keys on the thread count, so a first pooled study compiles its kernels anew. Ctrl-C stops
the workers and the study.

Outputs (each written under a temporary name, then moved into place): convergence.csv,
convergence.json, convergence.md, error_vs_h.png and error_vs_time.png.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np

from sandbox.methods.drag import user
from sandbox.model import SCHEMES

STUDY_SCHEMES = tuple(s for s in SCHEMES if s != "none")
DEFAULT_SCHEMES = ("bangbang_node", "svf_node")
DEFAULT_CELLS = (16, 32, 64)
DEFAULT_PPCS = (1, 2, 3, 4)
METRIC = "drag_relaxation"

CSV_COLUMNS = (
    "scheme",
    "sweep",
    "cells",
    "nx",
    "ny",
    "h",
    "ppc",
    "dp_over_h",
    "E2",
    "E",
    "E_rel",
    "wall_total_s",
    "wall_run_s",
    "steps",
    "particles",
    "particle_steps",
    "status",
    "reused",
    "run",
    "message",
)


class StudyError(ValueError):
    """A study's settings are wrong; the message is one line."""


# ----------------------------------------------------------------------------- fitting


def fit_slope(x: Iterable[float], y: Iterable[float]) -> tuple[float, float]:
    """(slope, prefactor) of the least-squares power law y = prefactor * x**slope.

    A straight-line fit of log y against log x; points where x or y is not finite or not
    positive are skipped. Fewer than two usable points (or all at one x) give (nan, nan)."""
    xs = np.asarray(list(x), dtype=float)
    ys = np.asarray(list(y), dtype=float)
    keep = np.isfinite(xs) & np.isfinite(ys) & (xs > 0) & (ys > 0)
    lx, ly = np.log(xs[keep]), np.log(ys[keep])
    if len(lx) < 2 or np.ptp(lx) == 0:
        return math.nan, math.nan
    slope, intercept = np.polyfit(lx, ly, 1)
    return float(slope), float(math.exp(intercept))


# ----------------------------------------------------------------------------- one run


def _run_one(spec: dict) -> dict:
    """One simulation; a worker's task (top level, so a spawned process can unpickle it).

    Returns the measured part of a record. An unstable run comes back with NaN errors; any
    other failure comes back as status 'error' with its message, so one run cannot sink a
    study."""
    from sandbox import runner
    from sandbox.scenario import load_scenario

    nan = math.nan
    out = {
        "E2": nan,
        "E": nan,
        "E_rel": nan,
        "wall_total_s": nan,
        "wall_run_s": nan,
        "steps": 0,
        "particles": 0,
        "particle_steps": 0,
        "status": "error",
        "message": "",
    }
    try:
        scn = load_scenario(spec["scenario"], spec["overrides"])
        res = runner.run(scn, out_dir=None, progress=None, keep_history=False)
    except Exception as exc:  # noqa: BLE001 (recorded, and reported by the caller)
        out["message"] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        return out
    s = res.summary
    particles = int(sum(s["particles"].values()))
    out.update(
        status=res.status,
        message=res.message,
        steps=int(s["steps"]),
        particles=particles,
        particle_steps=particles * int(s["steps"]),
        wall_total_s=float(s["wall_s"]["total"]),
        wall_run_s=float(s["wall_s"]["run"]),
    )
    if res.status == "ok":
        phase = spec["phase"]
        e2, e2_rel = res.metrics.get(f"E2.{phase}"), res.metrics.get(f"E2_rel.{phase}")
        e2 = nan if e2 is None else float(e2)
        e2_rel = nan if e2_rel is None else float(e2_rel)
        out.update(
            E2=e2,
            E=math.sqrt(e2) if e2 >= 0 else nan,
            E_rel=math.sqrt(e2_rel) if e2_rel >= 0 else nan,
        )
    return out


def _worker_init(threads: int) -> None:
    # workers share the cores: give each Taichi a share unless the user chose a number
    os.environ.setdefault("SANDBOX_THREADS", str(threads))


def _execute(
    specs: Sequence[dict],
    jobs: int,
    log: Callable[[str], None] | None = None,
    worker: Callable[[dict], dict] = _run_one,
) -> list[dict]:
    """worker(spec) for each spec, in order; in-process for jobs == 1, else in a spawn pool."""
    results: list[dict | None] = [None] * len(specs)

    def done(i, res):
        results[i] = res
        if log:
            n = sum(r is not None for r in results)
            log(f"[{n}/{len(specs)}] {specs[i]['label']}: {_describe(res)}")

    if jobs <= 1 or len(specs) <= 1:
        for i, spec in enumerate(specs):
            res = worker(spec)
            if res.get("status") == "interrupted":  # Ctrl-C inside a run stops the study
                raise KeyboardInterrupt
            done(i, res)
        return results

    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    ctx = multiprocessing.get_context("spawn")
    threads = max(1, (os.cpu_count() or 1) // jobs)
    pool = ProcessPoolExecutor(
        max_workers=jobs, mp_context=ctx, initializer=_worker_init, initargs=(threads,)
    )
    try:
        futures = {pool.submit(worker, spec): i for i, spec in enumerate(specs)}
        for fut in as_completed(futures):
            res = fut.result()
            if res.get("status") == "interrupted":
                raise KeyboardInterrupt
            done(futures[fut], res)
    except BaseException:  # Ctrl-C, or a worker that died: stop the runs still going
        _stop_pool(pool)
        raise
    pool.shutdown(wait=True)
    return results


def _stop_pool(pool) -> None:
    """Cancel what has not started and end the workers (shutdown alone would let the calls
    already handed to them run to their end before the interpreter could exit)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    for proc in procs:
        proc.join(timeout=10)


def _describe(res: dict) -> str:
    if res.get("status") != "ok":
        return f"{res.get('status')}: {res.get('message', '')}"
    if "E" not in res:
        return "ok"
    return (
        f"E = {res['E']:.3g}, {res['steps']} steps, {res['particles']} particles, "
        f"{res['wall_total_s']:.1f} s"
    )


# ----------------------------------------------------------------------------- the study


def _domain_cells(size: Sequence[float], n: int) -> tuple[int, int]:
    cells = []
    for length in size:
        c = length * n
        if abs(c - round(c)) > 1e-9 * max(1.0, abs(c)) or round(c) < 1:
            raise StudyError(
                f"--cells {n}: expected N cells per unit length to give a whole "
                f"number of cells across the domain {list(size)}, found "
                f"{length:g} * {n} = {c:g}"
            )
        cells.append(int(round(c)))
    return cells[0], cells[1]


def _check_ints(name: str, values: Iterable, lo: int = 1) -> list[int]:
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise StudyError(f"{name}: expected integers >= {lo}, found {v!r}")
        out.append(int(v))
    if not out:
        raise StudyError(f"{name}: expected at least one value, found none")
    return out


def parse_int_list(option: str, text: str) -> list[int]:
    """'16,32,64' -> [16, 32, 64]; StudyError naming the option otherwise."""
    try:
        values = [int(part) for part in str(text).split(",") if part.strip()]
    except ValueError:
        raise StudyError(
            f"{option}: expected comma-separated integers such as 16,32,64, found {text!r}"
        ) from None
    return _check_ints(option, values)


def parse_schemes(text: str) -> list[str]:
    return [s.strip() for s in str(text).split(",") if s.strip()]


def _check_schemes(schemes: Sequence[str]) -> list[str]:
    schemes = [schemes] if isinstance(schemes, str) else list(schemes)
    if not schemes:
        raise StudyError("--schemes: expected at least one scheme, found none")
    for s in schemes:
        if s not in STUDY_SCHEMES and not user.is_spec(s):
            raise StudyError(
                f"--schemes: expected schemes from {', '.join(STUDY_SCHEMES)} "
                f"or FILE.py:FUNCTION beside the scene, found {s!r}"
            )
    return list(dict.fromkeys(schemes))


def _plan(
    scenario: str, schemes, cells, ppcs, fixed_cells, fixed_ppc, phase, extra_overrides
) -> tuple[dict, list[dict], list[dict]]:
    """Check everything (no Taichi yet); return (settings, records, specs to run)."""
    from sandbox.scenario import load_scenario

    schemes = _check_schemes(schemes)
    cells = _check_ints("--cells", cells)
    ppcs = _check_ints("--ppc", ppcs)
    if fixed_cells is None:
        fixed_cells = sorted(cells)[(len(cells) - 1) // 2]
    fixed_cells = _check_ints("--fixed-cells", [fixed_cells])[0]
    fixed_ppc = _check_ints("--fixed-ppc", [fixed_ppc])[0]
    extra = [extra_overrides] if isinstance(extra_overrides, str) else list(extra_overrides)

    base = load_scenario(scenario, extra)  # ScenarioError for a bad file or --set
    if METRIC not in base.metrics:
        raise StudyError(
            f"{scenario}: expected a scenario with a '{METRIC}' metric (the "
            f"study measures its E2), found metrics: "
            f"{', '.join(base.metrics) or 'none'}"
        )
    names = [p.name for p in base.phases]
    if phase is None:
        phase = base.metrics[METRIC]["alpha"]
    if phase not in names:
        raise StudyError(
            f"--phase: expected the name of a phase ({', '.join(names)}), found {phase!r}"
        )

    size = base.domain.size
    records, specs, index = [], [], {}
    for sweep, points in (
        ("h", [(n, fixed_ppc) for n in cells]),
        ("ppc", [(fixed_cells, k) for k in ppcs]),
    ):
        for scheme in schemes:
            for n, k in points:
                nx, ny = _domain_cells(size, n)
                key = (scheme, nx, ny, k)
                rec = {
                    "scheme": scheme,
                    "sweep": sweep,
                    "cells": n,
                    "nx": nx,
                    "ny": ny,
                    "h": 1.0 / n,
                    "ppc": k,
                    "dp_over_h": 1.0 / k,
                    "run": None,
                    "reused": key in index,
                }
                if key not in index:
                    overrides = [
                        f"domain.cells=[{nx},{ny}]",
                        f"numerics.particles_per_cell={k}",
                        f"interaction.scheme={scheme}",
                        *extra,
                    ]
                    load_scenario(scenario, overrides)  # every run's settings check out now
                    index[key] = len(specs)
                    specs.append(
                        {
                            "scenario": str(scenario),
                            "overrides": overrides,
                            "phase": phase,
                            "label": f"{scheme} N={n} ({nx}x{ny}) ppc={k}",
                        }
                    )
                rec["run"] = index[key]
                records.append(rec)
    settings = {
        "scenario": str(scenario),
        "name": base.name,
        "schemes": schemes,
        "cells": cells,
        "ppcs": ppcs,
        "fixed_cells": fixed_cells,
        "fixed_ppc": fixed_ppc,
        "phase": phase,
        "extra_overrides": extra,
        "domain_size": list(size),
        "simulations": len(specs),
    }
    return settings, records, specs


def fits_for(runs: Sequence[dict], schemes: Sequence[str]) -> dict:
    """{scheme: {gamma, a, delta, b, points_h, points_ppc}} from run records."""
    fits = {}
    for scheme in schemes:
        hs = [r for r in runs if r["scheme"] == scheme and r["sweep"] == "h"]
        ps = [r for r in runs if r["scheme"] == scheme and r["sweep"] == "ppc"]
        gamma, a = fit_slope([r["h"] for r in hs], [r["E"] for r in hs])
        delta, b = fit_slope([r["dp_over_h"] for r in ps], [r["E"] for r in ps])
        fits[scheme] = {
            "gamma": gamma,
            "a": a,
            "delta": delta,
            "b": b,
            "points_h": sum(_usable(r["E"]) for r in hs),
            "points_ppc": sum(_usable(r["E"]) for r in ps),
        }
    return fits


def _usable(e) -> bool:
    return e is not None and math.isfinite(e) and e > 0


def convergence(
    scenario: str = "drag_relaxation",
    schemes: Sequence[str] = DEFAULT_SCHEMES,
    cells: Sequence[int] = DEFAULT_CELLS,
    ppcs: Sequence[int] = DEFAULT_PPCS,
    fixed_cells: int | None = None,
    fixed_ppc: int = 2,
    phase: str | None = None,
    jobs: int | None = None,
    out_dir: str | os.PathLike | None = None,
    extra_overrides: Sequence[str] = (),
    log: Callable[[str], None] | None = None,
) -> dict:
    """Run both sweeps for each scheme, fit gamma and delta, write the outputs; return the JSON.

    Raises StudyError (bad settings, or a scenario without a drag_relaxation metric) or
    ScenarioError (a bad scenario or override) before any simulation starts. `log`, if given,
    is called with one line per finished run."""
    settings, records, specs = _plan(
        scenario, schemes, cells, ppcs, fixed_cells, fixed_ppc, phase, extra_overrides
    )
    if jobs is None:
        jobs = min(os.cpu_count() or 1, len(specs))
    jobs = _check_ints("--jobs", [jobs])[0]
    out = Path(out_dir) if out_dir is not None else Path("output") / f"study_{settings['name']}"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StudyError(
            f"--out {out}: expected a folder that can be written, found: {exc.strerror}"
        ) from None
    settings.update(jobs=jobs, out_dir=str(out))

    results = _execute(specs, jobs, log)
    runs = []
    for rec in records:
        res = results[rec["run"]]
        runs.append({**rec, **res})
    fits = fits_for(runs, settings["schemes"])
    data = {
        "settings": settings,
        "runs": runs,
        "fits": fits,
        "model": "E <= a h^gamma + b (d_p/h)^delta, E = sqrt(E2) of the phase "
        "(docs/theory/references.md#the-error-measure); gamma from the h sweep (prefactor a), delta "
        "from the ppc sweep (prefactor b)",
    }
    write_outputs(data, out)
    return _jsonable(data)


# ----------------------------------------------------------------------------- outputs


def _jsonable(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    return value


def _g(x, fmt=".3g") -> str:
    return "nan" if x is None or not math.isfinite(x) else format(x, fmt)


def fits_table(fits: dict, settings: dict) -> str:
    lines = [
        f"| scheme | gamma (h sweep, ppc = {settings['fixed_ppc']}) | a | "
        f"delta (ppc sweep, N = {settings['fixed_cells']}) | b |",
        "| --- | --- | --- | --- | --- |",
    ]
    for scheme, f in fits.items():
        lines.append(
            f"| {scheme} | {_g(f['gamma'], '.2f')} | {_g(f['a'])} | "
            f"{_g(f['delta'], '.2f')} | {_g(f['b'])} |"
        )
    return "\n".join(lines)


def runs_table(runs: Sequence[dict]) -> str:
    lines = [
        "| scheme | sweep | N | cells | h | ppc | d_p/h | E | E_rel | steps | particles "
        "| run s | total s | status |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in runs:
        status = r["status"] + (" (reused)" if r["reused"] else "")
        lines.append(
            f"| {r['scheme']} | {r['sweep']} | {r['cells']} | {r['nx']}x{r['ny']} "
            f"| {_g(r['h'])} | {r['ppc']} | {_g(r['dp_over_h'])} | {_g(r['E'])} "
            f"| {_g(r['E_rel'])} | {r['steps']} | {r['particles']} "
            f"| {_g(r['wall_run_s'])} | {_g(r['wall_total_s'])} | {status} |"
        )
    return "\n".join(lines)


def _csv_text(runs: Sequence[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_COLUMNS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in runs:
        w.writerow({k: (repr(float(v)) if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue()


def _markdown(data: dict) -> str:
    s = data["settings"]
    return (
        f"# Convergence study: {s['name']}\n\n"
        f"E = sqrt(E2.{s['phase']}), the RMS error of the phase's mean velocity against "
        f"the rigid-body solution (docs/theory/references.md#the-error-measure); model E <= a h^gamma + "
        f"b (d_p/h)^delta.\n"
        f"h sweep: N = {', '.join(map(str, s['cells']))} cells per unit length at "
        f"{s['fixed_ppc']} particles per cell; ppc sweep: "
        f"{', '.join(map(str, s['ppcs']))} particles per cell at N = {s['fixed_cells']}.\n"
        f"Overrides: {', '.join(s['extra_overrides']) or 'none'}; {s['simulations']} "
        f"simulations on {s['jobs']} process(es) (a configuration in both sweeps runs "
        f"once: 'reused').\n\n"
        f"## Fits\n\n{fits_table(data['fits'], s)}\n\n"
        f"## Runs\n\n{runs_table(data['runs'])}\n"
    )


def _save_png(fig, path: Path) -> None:
    tmp = path.with_name(path.name + ".part")
    fig.savefig(tmp, format="png", dpi=110)
    os.replace(tmp, path)


def _plots(data: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s, runs, fits = data["settings"], data["runs"], data["fits"]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]

    def points(scheme, sweep, key):
        rs = [
            r
            for r in runs
            if r["scheme"] == scheme and r["sweep"] == sweep and _usable(r["E"]) and r[key] > 0
        ]
        return np.array([r[key] for r in rs]), np.array([r["E"] for r in rs])

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    panels = (
        (axes[0], "h", "h", "gamma", "a", f"h (at {s['fixed_ppc']} particles per cell)"),
        (axes[1], "ppc", "dp_over_h", "delta", "b", f"d_p / h (at h = 1/{s['fixed_cells']})"),
    )
    for ax, sweep, key, slope_key, pre_key, xlabel in panels:
        for i, scheme in enumerate(s["schemes"]):
            c = colors[i % len(colors)]
            x, y = points(scheme, sweep, key)
            if len(x) == 0:
                continue
            ax.loglog(x, y, "o", color=c)
            slope, pre = fits[scheme][slope_key], fits[scheme][pre_key]
            if math.isfinite(slope):
                xs = np.geomspace(x.min(), x.max(), 50) if x.min() < x.max() else x
                ax.loglog(
                    xs, pre * xs**slope, "-", color=c, label=f"{scheme}: {slope_key} = {slope:.2f}"
                )
            else:
                ax.plot([], [], "o", color=c, label=f"{scheme}: {slope_key} = n/a")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(f"E = sqrt(E2.{s['phase']})")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title("error against grid spacing")
    axes[1].set_title("error against particle spacing")
    fig.suptitle(f"{s['name']}: convergence")
    fig.tight_layout()
    _save_png(fig, out / "error_vs_h.png")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for i, scheme in enumerate(s["schemes"]):
        c = colors[i % len(colors)]
        for sweep, marker in (("h", "o"), ("ppc", "s")):
            rs = [
                r
                for r in runs
                if r["scheme"] == scheme
                and r["sweep"] == sweep
                and not r["reused"]
                and _usable(r["E"])
                and _usable(r["wall_run_s"])
            ]
            if rs:
                ax.loglog(
                    [r["wall_run_s"] for r in rs],
                    [r["E"] for r in rs],
                    marker,
                    color=c,
                    label=f"{scheme} ({sweep} sweep)",
                )
    ax.set_xlabel(
        f"wall seconds of the run (build and compilation left out; {s['jobs']} process(es))"
    )
    ax.set_ylabel(f"E = sqrt(E2.{s['phase']})")
    ax.set_title(f"{s['name']}: accuracy against cost")
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    fig.tight_layout()
    _save_png(fig, out / "error_vs_time.png")
    plt.close(fig)


def write_outputs(data: dict, out: Path) -> None:
    from sandbox.runner import atomic_write_text

    atomic_write_text(out / "convergence.csv", _csv_text(data["runs"]))
    atomic_write_text(out / "convergence.json", json.dumps(_jsonable(data), indent=2) + "\n")
    atomic_write_text(out / "convergence.md", _markdown(data))
    _plots(data, out)


def print_log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)

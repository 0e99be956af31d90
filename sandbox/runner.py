"""One scenario to its outputs: history.csv, summary.json (and, later, snapshots and video).

Every output is written under a temporary name and moved into place, so a file is never
half-written; an interrupted (Ctrl-C) or unstable run still leaves the history so far and a
summary that says so.
"""
from __future__ import annotations

import csv
import json
import math
import os
import statistics
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from sandbox.model import Scenario
from sandbox.observe import history_columns, history_row, make_observers

STATUS_EXIT = {"ok": 0, "unstable": 3, "interrupted": 130}


@dataclass
class RunResult:
    status: str
    message: str
    summary: dict
    out_dir: Path | None
    history: list[dict] = field(default_factory=list)
    sim: object = None

    @property
    def exit_code(self) -> int:
        return STATUS_EXIT[self.status]

    @property
    def metrics(self) -> dict:
        return self.summary["metrics"]


def atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".part")
    with open(tmp, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


class _HistoryWriter:
    """history.csv, row by row into history.csv.part; moved into place when the run ends."""

    def __init__(self, path: Path | None, columns: list[str]):
        self.path = path
        self.fh = None
        if path is not None:
            self.tmp = path.with_name(path.name + ".part")
            self.fh = open(self.tmp, "w", newline="")
            self.writer = csv.DictWriter(self.fh, fieldnames=columns)
            self.writer.writeheader()

    def write(self, row: dict) -> None:
        if self.fh:
            self.writer.writerow({k: (repr(float(v)) if isinstance(v, float) else v)
                                  for k, v in row.items()})
            self.fh.flush()

    def close(self) -> None:
        if self.fh:
            self.fh.close()
            os.replace(self.tmp, self.path)
            self.fh = None


def run(scn: Scenario, out_dir: str | os.PathLike | None = None, arch: str = "cpu",
        progress=None, keep_history: bool = True) -> RunResult:
    """Build the scene, run it to time.end writing a history row per output interval."""
    from sandbox.engine import Simulation, SimulationUnstable   # Taichi only once a run starts

    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    sim = Simulation(scn, arch=arch)
    t_built = time.perf_counter()
    observers = make_observers(sim)
    writer = _HistoryWriter(out / "history.csv" if out else None, history_columns(scn))
    history: list[dict] = []
    step_times: list[float] = []
    dts: list[float] = []
    full: list[float] = []      # steps not shortened to land on an output time
    limits: Counter = Counter()

    def record():
        diag = sim.diagnostics()
        row = history_row(sim, diag)
        writer.write(row)
        if keep_history:
            history.append(row)
        for ob in observers:
            ob.sample(sim, diag)

    def on_step(s):
        now = time.perf_counter()
        step_times.append(now - on_step.last)
        on_step.last = now
        dts.append(s.last_dt.dt)
        if not s.last_dt.shortened:
            full.append(s.last_dt.dt)
        limits[s.last_dt.limit] += 1

    status, message = "ok", ""
    t_end, every = scn.time.end, scn.time.output_every
    try:
        record()
        k = 0
        while sim.time < t_end * (1 - 1e-12):
            k += 1
            target = min(k * every, t_end)
            on_step.last = time.perf_counter()
            sim.advance(until=target, callback=on_step)
            record()
            if progress:
                progress(sim)
    except SimulationUnstable as exc:
        status, message = "unstable", str(exc)
    except KeyboardInterrupt:
        status, message = "interrupted", f"interrupted at step {sim.steps}, t = {sim.time:.6g}"
    finally:
        writer.close()
    t_done = time.perf_counter()

    metrics = {}
    if status == "ok":
        for ob in observers:
            metrics.update(ob.finish(sim))
    # the first step carries the kernels' compilation; the rest is the run proper
    typical = statistics.median(step_times) if step_times else 0.0
    compile_s = max(step_times[0] - typical, 0.0) if step_times else 0.0
    clamped = sim.clamp_counts()
    warnings = [f"phase '{name}': {n} particle step(s) held inside a closed side of the box"
                for name, n in clamped.items() if n > 0]
    summary = {
        "name": scn.name,
        "status": status,
        "message": message or "finished",
        "scenario": scn.resolved,
        "source": scn.source,
        "steps": sim.steps,
        "time": sim.time,
        "dt": statistics.median(full or dts) if dts else None,
        "dt_min": min(dts) if dts else None,
        "dt_max": max(dts) if dts else None,
        "dt_limit": limits.most_common(1)[0][0] if limits else None,
        "dt_limits": dict(limits),
        "wall_s": {"build": t_built - t_start, "compile": compile_s,
                   "run": (t_done - t_built) - compile_s, "total": t_done - t_start},
        "particles": {name: int(c) for name, c in zip(sim.phase_names, sim.counts)},
        "compiled_effects": sim.compiled_effects,
        "clamped": clamped,
        "warnings": warnings,
        "metrics": {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                    for k, v in metrics.items()},
        "arch": arch,
    }
    if out is not None:
        atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    return RunResult(status, summary["message"], summary, out, history, sim)


def quiet_progress(stream=sys.stderr):
    """One line per ~10% of the run (the full progress bar comes with rendering)."""
    state = {"next": 0.1}

    def report(sim):
        frac = sim.time / sim.scenario.time.end
        if frac >= state["next"] - 1e-9:
            print(f"  {sim.scenario.name}: t = {sim.time:.4g} / {sim.scenario.time.end:g}, "
                  f"{sim.steps} steps", file=stream, flush=True)
            state["next"] += 0.1

    return report

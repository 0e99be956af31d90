"""One scenario to its outputs: history.csv, summary.json and, when asked (`Outputs`),
snapshots (npz), ParaView files (.vtu + .pvd) and a video (MP4 or GIF).

Every output is written under a temporary name and moved into place, so a file is never
half-written; an interrupted (Ctrl-C) or unstable run still leaves the history so far, the
snapshots and video frames so far (the video closed, so it plays) and a summary that says so.
"""

from __future__ import annotations

import csv
import json
import math
import os
import statistics
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from sandbox.atomic import deferred_interrupts
from sandbox.engine.interaction import seepage_regime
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
    with deferred_interrupts():  # a Ctrl-C here waits until the file is in place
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
            with deferred_interrupts():  # whole rows only
                self.writer.writerow(
                    {k: (repr(float(v)) if isinstance(v, float) else v) for k, v in row.items()}
                )
                self.fh.flush()

    def close(self) -> None:
        if self.fh:
            with deferred_interrupts():
                self.fh.close()
                os.replace(self.tmp, self.path)
            self.fh = None


@dataclass
class Outputs:
    """What a run writes besides history.csv and summary.json, each only when asked for:
    `snapshots` (OUT/snapshots/snap_NNNNN.npz, one per output interval), `vtk` (OUT/vtk/*.vtu
    and <name>.pvd; implies snapshots), `video` (a path ending in .mp4 or .gif; implies
    snapshots, so that `sandbox render` can draw it again). `render` sets colours, size and
    grid (default: the scene's render section), `fps` the video's frame rate (default: the
    scene's). `on_frame(frame, snapshot)` sees every rendered frame (RGB uint8), before it is
    encoded."""

    snapshots: bool = False
    vtk: bool = False
    video: Path | None = None
    render: object = None  # render.RenderOptions
    fps: int | None = None
    on_frame: object = None

    @property
    def wanted(self) -> bool:
        return bool(self.snapshots or self.vtk or self.video is not None or self.on_frame)


def render_options_for(scn: Scenario, **flags):
    """The scene's render section with any flags given (None: the scene's value)."""
    from sandbox.render import RenderOptions, frame_size

    r = scn.render
    color_by = flags.get("color_by") or r.color_by
    rng = flags.get("color_range")
    if rng is None and color_by == r.color_by:
        rng = r.color_range
    grid = flags.get("grid")
    phases = flags.get("phases")
    return RenderOptions(
        color_by=color_by,
        size=frame_size(flags.get("size") or r.size),
        grid=bool(r.grid_lines if grid is None else grid),
        color_range=tuple(rng) if rng is not None else None,
        phases=tuple(phases) if phases else None,
    )


class _OutputWriter:
    """Snapshots, .vtu files and video frames, one set per output interval."""

    def __init__(self, spec: Outputs, out: Path | None, sim):
        from sandbox import snapshots
        from sandbox.render import Renderer

        scn = sim.scenario
        self.spec = spec
        self.opts = spec.render or render_options_for(scn)
        self.fps = int(spec.fps or scn.render.fps)
        self.static = snapshots.scene_meta(
            sim,
            render={
                "color_by": self.opts.color_by,
                "size": list(self.opts.size),
                "fps": self.fps,
                "grid_lines": self.opts.grid,
                "color_range": list(self.opts.color_range) if self.opts.color_range else None,
                "phases": list(self.opts.phases) if self.opts.phases else None,
            },
        )
        self.snap_dir = self.vtk_dir = None
        keep = spec.snapshots or spec.vtk or spec.video is not None
        if keep and out is None:
            raise ValueError("snapshots, .vtu files and videos need an output folder")
        if keep:
            self.snap_dir = out / snapshots.SNAP_DIR
            self.snap_dir.mkdir(parents=True, exist_ok=True)
            for old in self.snap_dir.glob("snap_*.npz"):  # a former run's would mix in
                old.unlink()
        if spec.vtk:
            self.vtk_dir = out / snapshots.VTK_DIR
            self.vtk_dir.mkdir(parents=True, exist_ok=True)
            for old in [*self.vtk_dir.glob("snap_*.vtu"), *self.vtk_dir.glob("*.pvd")]:
                old.unlink()
            self.pvd = snapshots.PvdWriter(self.vtk_dir / f"{scn.name}.pvd")
        self.draw = spec.video is not None or spec.on_frame is not None
        self.renderer = Renderer(self.static, self.opts) if self.draw else None
        self.video = None
        if spec.video is not None:
            from sandbox.video import VideoWriter

            self.video = VideoWriter(spec.video, self.fps, (self.renderer.W, self.renderer.H))
        self.count = 0
        self.render_s: list[float] = []
        self.seconds = 0.0

    def record(self, sim) -> None:
        from sandbox import snapshots

        t0 = time.perf_counter()
        snap = snapshots.capture(sim, self.static, self.count)
        if self.snap_dir is not None:
            snapshots.write(snap, self.snap_dir)
        if self.vtk_dir is not None:
            vtu = snapshots.write_vtu(snap, self.vtk_dir / f"snap_{self.count:05d}.vtu")
            self.pvd.add(snap.time, vtu)
        self.count += 1
        if self.draw:
            t1 = time.perf_counter()
            frame = self.renderer.draw(snap)
            self.render_s.append(time.perf_counter() - t1)
            if self.spec.on_frame is not None:
                self.spec.on_frame(frame, snap)
            if self.video is not None:
                self.video.write(frame)
        self.seconds += time.perf_counter() - t0

    def close(self) -> None:
        if self.video is not None:
            t0 = time.perf_counter()
            self.video.close()
            self.seconds += time.perf_counter() - t0

    def summary(self, out: Path | None) -> dict:
        def rel(p):
            try:
                return str(Path(p).resolve().relative_to(out.resolve())) if out else str(p)
            except ValueError:
                return str(p)

        info = {"snapshots": self.count if self.snap_dir is not None else 0}
        if self.snap_dir is not None:
            info["snapshot_dir"] = rel(self.snap_dir)
        if self.vtk_dir is not None:
            info["vtk"] = rel(self.pvd.path)
        if self.renderer is not None:
            info.update(
                {
                    "color_by": self.opts.color_by,
                    "size": [self.renderer.W, self.renderer.H],
                    "fps": self.fps,
                    "grid_lines": self.opts.grid,
                    "color_range": [self.renderer.lo, self.renderer.hi]
                    if self.renderer.field
                    else None,
                    "render_ms_per_frame": 1e3 * statistics.median(self.render_s)
                    if self.render_s
                    else None,
                }
            )
        if self.video is not None:
            info["video"] = str(self.video.path)
            info["frames"] = self.video.frames
            if self.video.path.exists():
                info["video_bytes"] = self.video.path.stat().st_size
        return info


def run(
    scn: Scenario,
    out_dir: str | os.PathLike | None = None,
    arch: str = "cpu",
    progress=None,
    keep_history: bool = True,
    outputs: Outputs | None = None,
) -> RunResult:
    """Build the scene, run it to time.end writing a history row per output interval (and the
    snapshots, .vtu files and video frames `outputs` asks for). `progress(sim)` is called at
    every output; if it has `step(sim)` that is called after every step, and `close()` at the
    end (progress.Progress has both)."""
    from sandbox.engine import Simulation, SimulationUnstable  # Taichi only once a run starts

    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    sim = Simulation(scn, arch=arch)
    t_built = time.perf_counter()
    observers = make_observers(sim)
    extra = _OutputWriter(outputs, out, sim) if outputs is not None and outputs.wanted else None
    writer = _HistoryWriter(out / "history.csv" if out else None, history_columns(scn))
    step_hook = getattr(progress, "step", None)
    history: list[dict] = []
    step_times: list[float] = []
    dts: list[float] = []
    full: list[float] = []  # steps not shortened to land on an output time
    limits: Counter = Counter()

    def record():
        diag = sim.diagnostics()
        row = history_row(sim, diag)
        writer.write(row)
        if keep_history:
            history.append(row)
        for ob in observers:
            ob.sample(sim, diag)
        if extra is not None:
            extra.record(sim)

    def on_step(s):
        now = time.perf_counter()
        step_times.append(now - on_step.last)
        on_step.last = now
        dts.append(s.last_dt.dt)
        if not s.last_dt.shortened:
            full.append(s.last_dt.dt)
        limits[s.last_dt.limit] += 1
        if step_hook is not None:
            step_hook(s)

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
        try:
            writer.close()
            if extra is not None:
                extra.close()
        except KeyboardInterrupt:  # a second Ctrl-C while closing: the files are in place
            status, message = "interrupted", f"interrupted at step {sim.steps}, t = {sim.time:.6g}"
        finally:
            if hasattr(progress, "close"):
                progress.close()
    t_done = time.perf_counter()
    output_s = extra.seconds if extra is not None else 0.0

    metrics = {}
    if status == "ok":
        for ob in observers:
            metrics.update(ob.finish(sim))
    # the first step carries the kernels' compilation; the rest is the run proper
    typical = statistics.median(step_times) if step_times else 0.0
    compile_s = max(step_times[0] - typical, 0.0) if step_times else 0.0
    clamped = sim.clamp_counts()
    warnings = list(scn.warnings)  # the loader's (sandbox/scenario.py, scene_warnings)
    warnings += [
        f"phase '{name}': {n} particle step(s) held inside a closed side of the box"
        for name, n in clamped.items()
        if n > 0
    ]
    warnings += [
        f"phase '{name}': its bodies hold no lattice site at this resolution (lattice "
        f"spacing {scn.spacing(name):.4g}); it has no "
        f"particles"
        for name, n in zip(sim.phase_names, sim.counts)
        if n == 0
    ]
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
        "wall_s": {
            "build": t_built - t_start,
            "compile": compile_s,
            "run": max((t_done - t_built) - compile_s - output_s, 0.0),
            "output": output_s,
            "total": t_done - t_start,
        },
        "particles": {name: int(c) for name, c in zip(sim.phase_names, sim.counts)},
        "settling": sim.settled,
        "compiled_effects": sim.compiled_effects,
        "clamped": clamped,
        "warnings": warnings,
        # each seepage pair's regime: its drag's relaxation time over its transit time
        "seepage_regime": seepage_regime(scn),
        "metrics": {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in metrics.items()
        },
        "arch": arch,
    }
    if extra is not None:
        summary["outputs"] = extra.summary(out)
    if out is not None:
        atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    return RunResult(status, summary["message"], summary, out, history, sim)

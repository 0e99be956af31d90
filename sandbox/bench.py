"""`sandbox bench`: what a particle-substep costs on this machine, against Taichi's own mpm88.

Every figure is measured in the run that prints it:
- throughput, in particle-substeps per second, with the compile (the first step) timed apart:
  a single-phase fluid (anti-locking off, cell and jbar; f64 and f32), a two-phase mixture under
  each interaction scheme, and the shipped dam_break scene, at three sizes;
- in the same run, Taichi's mpm88 example as shipped inside the installed taichi package, at the
  same particle counts (its grid scaled so that its particles per cell stay its own, and its dt
  with the grid so that it stays as stable as shipped);
- the time from a fresh process to the first step, with an empty and with a warm kernel cache;
- the time the Renderer takes to draw a frame of dam_break's snapshots, as shipped and at
  12,800 particles (the frames `sandbox run --video` and `sandbox render` draw);
- the targets of the bench (docs/bench.md), each with its measured ratio.

It prints a table and writes bench.json (atomically: a finished file is never half-written),
with the date, commit and machine of the run; `--write PAGE` also writes that record as a
markdown page (`page()`), and `--page-from BENCH_JSON --write PAGE` writes the page of an
existing bench.json without running anything.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from sandbox.methods.drag import SHIPPED as SCHEMES  # the drag registry's shipped schemes
from sandbox.model import METHOD_IN_USE

SIZES = {"full": (10_000, 100_000, 1_000_000), "quick": (500, 2_000, 8_000)}
MPM88 = ("examples", "simulation", "mpm88.py")
PLAY_MODULE = "sandbox.play"  # `sandbox play` (its first-frame time once it exists)


class BenchError(RuntimeError):
    pass


# --- the scenes, sized by their particle count ----------------------------------------------
def _box_cells(n: int, ppc: int, phases: int) -> int:
    """Cells per side of a square body that holds n particles over `phases` overlapping phases."""
    return max(2, round(math.sqrt(n / phases / ppc**2)))


def fluid_scene(n: int, precision: str, anti_locking: str = "off") -> dict:
    """A water column (quadratic B-splines, APIC, USL: as mpm88) collapsing in a closed box; the
    body fills 0.4 x 0.4 of the box, as mpm88's particles do."""
    side = _box_cells(n, 2, 1)
    cells = max(8, round(side / 0.4))
    # a row's config keeps its short label (anti_locking=cell); the scene names the method by
    # its one name (the anti-locking registry, methods/antilocking.py)
    al = (
        {"anti_locking": False}
        if anti_locking == "off"
        else {"anti_locking": True, "anti_locking_method": METHOD_IN_USE[anti_locking]}
    )
    lo = 0.2
    return {
        "name": "bench_fluid",
        "domain": {"size": [1.0, 1.0], "cells": [cells, cells]},
        "time": {"end": 1.0, "output_every": 0.1, "cfl": 0.3},
        "gravity": [0.0, -9.81],
        "numerics": {
            "shape": "quadratic",
            "particles_per_cell": 2,
            "precision": precision,
            "update": "usl",
            "transfer": "apic",
        },
        "phases": [
            {
                "name": "water",
                "material": {"model": "fluid", "density": 1000.0, "bulk_modulus": 4.0e5},
                "bodies": [
                    {"shape": "box", "min": [lo, lo], "max": [lo + side / cells, lo + side / cells]}
                ],
            }
        ],
        **al,
    }


# stiff drag: a sand's conductivity, k = n^2 gamma_w / mu = 1.6e-4 m/s at n = 0.4 (at mu = 1e4
# this mixture's drag rate is 16 /s, x = 0.003 at the CFL step: not stiff at these densities)
STIFF_MU = 1.0e7


def mixture_scene(n: int, precision: str, scheme: str, drag: float = 1.0e3) -> dict:
    """Water and a Drucker-Prager sand sharing one body (half the particles each), the drag
    between them under `scheme`: a debris-flow mixture slumping in a closed box."""
    side = _box_cells(n, 2, 2)
    cells = max(8, round(side / 0.4))
    body = [{"shape": "box", "min": [0.2, 0.2], "max": [0.2 + side / cells, 0.2 + side / cells]}]
    return {
        "name": "bench_mixture",
        "domain": {"size": [1.0, 1.0], "cells": [cells, cells]},
        "time": {"end": 1.0, "output_every": 0.1, "cfl": 0.3},
        "gravity": [0.0, -9.81],
        "numerics": {
            "shape": "quadratic",
            "particles_per_cell": 2,
            "precision": precision,
            "update": "usl",
            "transfer": "apic",
        },
        "phases": [
            {
                "name": "sand",
                "material": {
                    "model": "elastoplastic",
                    "density": 1600.0,
                    "bulk_modulus": 2.0e6,
                    "shear_modulus": 1.0e6,
                    "friction_angle": 30.0,
                },
                "bodies": body,
            },
            {
                "name": "water",
                "material": {"model": "fluid", "density": 1000.0, "bulk_modulus": 4.0e5},
                "bodies": body,
            },
        ],
        "interaction": {"scheme": scheme, "drag": drag, "volume_constraint": False},
    }


# --- timing -----------------------------------------------------------------------------------
def _time_steps(step, sync, n_particles: int, target_s: float, repeats: int) -> dict:
    """First step (the compile and one step) apart; then `repeats` blocks of steps, each about
    target_s long; the median block gives the throughput."""
    t0 = time.perf_counter()
    step()
    sync()
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(2):
        step()
    sync()
    est = max((time.perf_counter() - t0) / 2, 1e-6)
    k = int(min(max(math.ceil(target_s / est), 3), 20_000))
    per_step = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(k):
            step()
        sync()
        per_step.append((time.perf_counter() - t0) / k)
    med = statistics.median(per_step)
    return {
        "first_step_s": first,
        "steps_per_block": k,
        "blocks": repeats,
        "ms_per_step": med * 1e3,
        "spread": (max(per_step) - min(per_step)) / med,
        "mps": n_particles / med / 1e6,
        "ns_per_particle_step": med / n_particles * 1e9,
    }


def _field_mb(sim) -> float:
    """The Taichi fields of a Simulation, in MB."""
    import taichi as ti

    total = 0
    for f in vars(sim).values():
        if isinstance(f, ti.Field):
            count = math.prod(f.shape) * (f.n * f.m if isinstance(f, ti.MatrixField) else 1)
            total += count * (8 if f.dtype == ti.f64 or f.dtype == ti.i64 else 4)
    return total / 1e6


def _profile() -> dict:
    """With SANDBOX_KERNEL_PROFILER=1 (`--profile`): Taichi's kernel profiler table of the row
    (each offloaded loop of the step kernel, its count and time), as lines."""
    if os.environ.get("SANDBOX_KERNEL_PROFILER") != "1":
        return {}
    import contextlib
    import io

    import taichi as ti

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        ti.profiler.print_kernel_profiler_info("count")
    ti.profiler.clear_kernel_profiler_info()
    return {"profile": [ln for ln in buf.getvalue().splitlines() if ln.startswith("[")]}


def bench_scene(scene, arch: str, target_s: float, repeats: int) -> dict:
    """One scene (a Scenario, or a dict of one), timed on a freshly set up Taichi."""
    import taichi as ti

    from sandbox.engine import Simulation, runtime
    from sandbox.scenario import scenario_from_dict

    scn = scenario_from_dict(scene, source=scene["name"]) if isinstance(scene, dict) else scene
    runtime.ensure(arch, scn.numerics.precision, fresh=True)  # the fields before are freed
    sim = Simulation(scn)
    res = _time_steps(sim.step, ti.sync, sim.n, target_s, repeats)
    res.update(_profile())
    # the step the scene takes and what set it: cost per simulated second = ms_per_step / dt
    res.update(
        dt=sim.last_dt.dt,
        dt_limit=sim.last_dt.limit,
        ms_per_sim_second=res["ms_per_step"] / sim.last_dt.dt,
    )
    res.update(
        particles=sim.n,
        cells=list(sim.scenario.domain.cells),
        effects=sim.compiled_effects,
        field_mb=round(_field_mb(sim), 1),
    )
    return res


def time_alternating(scenes, arch: str, target_s: float, repeats: int) -> list[dict]:
    """Several scenes timed one at a time, their blocks taken in turn (A B C A B C ...), so that
    a change in the machine's load falls on each alike: per scene the first step (the compile)
    apart, then `repeats` blocks of about target_s each; the median block's time per step, and
    the spread of the blocks, (max - min) / median, which says how noisy the figure is."""
    import taichi as ti

    from sandbox.engine import Simulation, runtime
    from sandbox.scenario import scenario_from_dict

    scns = [scenario_from_dict(s, source=s["name"]) if isinstance(s, dict) else s for s in scenes]
    precisions = {s.numerics.precision for s in scns}
    if len(precisions) != 1:
        raise BenchError(f"time_alternating: expected one precision, found {sorted(precisions)}")
    runtime.ensure(arch, precisions.pop(), fresh=True)
    sims = [Simulation(s, arch=arch) for s in scns]
    out = []
    for sim in sims:
        t0 = time.perf_counter()
        sim.step()
        ti.sync()
        first = time.perf_counter() - t0
        t0 = time.perf_counter()
        for _ in range(2):
            sim.step()
        ti.sync()
        est = max((time.perf_counter() - t0) / 2, 1e-6)
        out.append(
            {
                "first_step_s": first,
                "steps_per_block": int(min(max(math.ceil(target_s / est), 3), 20_000)),
                "per_step": [],
            }
        )
    for _ in range(repeats):
        for sim, rec in zip(sims, out):
            k = rec["steps_per_block"]
            t0 = time.perf_counter()
            for _ in range(k):
                sim.step()
            ti.sync()
            rec["per_step"].append((time.perf_counter() - t0) / k)
    for sim, rec in zip(sims, out):
        per = rec.pop("per_step")
        med = statistics.median(per)
        rec.update(
            blocks=repeats,
            ms_per_step=med * 1e3,
            ms_per_step_blocks=[p * 1e3 for p in per],
            spread=(max(per) - min(per)) / med,
            particles=sim.n,
            dt=sim.last_dt.dt,
            dt_limit=sim.last_dt.limit,
        )
    del sims
    runtime.ensure(arch, "f64", fresh=True)  # the timed fields are freed
    return out


def mpm88_source() -> str:
    import taichi

    path = Path(taichi.__file__).parent.joinpath(*MPM88)
    if not path.is_file():
        raise BenchError(f"{path}: Taichi's mpm88 example is not in the installed taichi package")
    return path.read_text()


def mpm88_module(n: int, workdir: Path, grid: int | None = None):
    """mpm88 from the installed taichi, at n particles: its grid scaled from 128 so that its
    particles per cell stay its own (3.1), or `grid`, and its dt with the cell size (its P-wave
    CFL number as shipped, 0.56); the window loop is cut off. Written to a file and imported,
    since Taichi reads kernel source through inspect."""
    src = mpm88_source()
    grid = grid or round(128 * math.sqrt(n / 8192))
    dt = mpm88_dt(grid)
    edits = [
        ("ti.init(arch=ti.gpu)", "# ti.init: the bench initialises Taichi"),
        ("n_particles = 8192", f"n_particles = {n}"),
        ("n_grid = 128", f"n_grid = {grid}"),
        ("dt = 2e-4", f"dt = {dt!r}"),
    ]
    for old, new in edits:
        if old not in src:
            raise BenchError(
                f"mpm88: expected {old!r} in the shipped example; this taichi "
                f"version's mpm88 differs"
            )
        src = src.replace(old, new, 1)
    cut = src.find("\ninit()")
    if cut < 0:
        raise BenchError("mpm88: expected its 'init()' call before the window loop")
    src = src[:cut] + "\n"
    path = workdir / f"mpm88_{n}.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location(f"_bench_mpm88_{n}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.init()
    return mod, grid, dt


def mpm88_dt(grid: int) -> float:
    """mpm88's fixed step, 2e-4 at its 128 cells, scaled with the cell size."""
    return 2e-4 * 128 / grid


# --- like for like: mpm88's own scene, run by our engine and by mpm88 --------------------------
def like_for_like_grid(n: int) -> int:
    """The grid of mpm88's scene holding about n particles at our 2 x 2 per cell: its block
    [0.2, 0.6]^2 covers (0.4 g)^2 cells, so n = 0.64 g^2; g a multiple of 5 so that the block's
    sides lie on cell faces."""
    return max(10, 5 * round(math.sqrt(n / 0.64) / 5))


def like_for_like_scene(n: int) -> dict:
    """mpm88's scene in our scenario format: its block [0.2, 0.6]^2 moving down at 1 m/s, its
    fluid (density 1, bulk modulus 400 = its E; its particle volume (dx / 2)^2 is our 2 x 2
    seeding's), its gravity 9.8, quadratic B-splines, APIC, USL, f32, its fixed dt scaled with
    the cell. What differs: our walls are the box's sides (slip), mpm88's a band of 3 cells;
    our seeding is a lattice, which mpm88 is given (the same particles on both sides)."""
    grid = like_for_like_grid(n)
    return {
        "name": "mpm88_scene",
        "domain": {"size": [1.0, 1.0], "cells": [grid, grid]},
        "time": {"end": 1.0, "output_every": 0.1, "dt": mpm88_dt(grid)},
        "gravity": [0.0, -9.8],
        "numerics": {
            "shape": "quadratic",
            "particles_per_cell": 2,
            "precision": "f32",
            "update": "usl",
            "transfer": "apic",
        },
        "boundaries": "slip",
        "phases": [
            {
                "name": "water",
                "material": {"model": "fluid", "density": 1.0, "bulk_modulus": 400.0},
                "bodies": [
                    {"shape": "box", "min": [0.2, 0.2], "max": [0.6, 0.6], "velocity": [0.0, -1.0]}
                ],
            }
        ],
    }


def bench_like_for_like(n: int, arch: str, target_s: float, repeats: int, workdir: Path) -> dict:
    """mpm88's scene at about n particles, timed per step (compile excluded) by our engine and
    then by mpm88 given our particles; `ran` records what each side actually ran."""
    import numpy as np
    import taichi as ti

    from sandbox.engine import Simulation, runtime
    from sandbox.scenario import scenario_from_dict

    data = like_for_like_scene(n)
    scn = scenario_from_dict(data, source=data["name"])
    runtime.ensure(arch, "f32", fresh=True)
    sim = Simulation(scn)
    x0 = sim.x.to_numpy()[: sim.n].astype(np.float32)
    ours = _time_steps(sim.step, ti.sync, sim.n, target_s, repeats)
    ours.update(_profile())
    ran_ours = {
        "particles": sim.n,
        "grid": [sim.nx, sim.ny],
        "dt": float(sim.last_dt.dt),
        "shape": sim.shape,
        "transfer": sim.transfer,
        "update": sim.update,
        "precision": "f32" if sim.fp == ti.f32 else "f64",
    }
    n_ours, grid = sim.n, sim.nx
    del sim
    runtime.ensure(arch, "f32", fresh=True)
    mod, grid88, dt88 = mpm88_module(n_ours, workdir, grid=grid)
    mod.x.from_numpy(x0)
    ref = _time_steps(mod.substep, ti.sync, n_ours, target_s, repeats)
    ref.update(_profile())
    src = mpm88_source()
    ran_ref = {
        "particles": int(mod.x.shape[0]),
        "grid": [int(mod.n_grid)] * 2,
        "dt": float(mod.dt),
        "shape": "quadratic" if "0.5 * (1.5 - fx) ** 2" in src else "unknown",
        "transfer": "apic" if "C[p] = new_C" in src else "unknown",
        # J updated from the new velocity gradient in G2P: the stress updated last
        "update": "usl" if "J[p] *= 1 + dt * new_C.trace()" in src else "unknown",
        "precision": "f32" if mod.x.dtype == ti.f32 else "f64",
    }
    return {
        **ours,
        "particles": n_ours,
        "cells": [grid, grid],
        "dt": ran_ours["dt"],
        "effects": ["like_for_like"],
        "mpm88": ref,
        "ratio": ref["ms_per_step"] / ours["ms_per_step"],
        "ran": {"ours": ran_ours, "mpm88": ran_ref},
    }


def bench_mpm88(
    n: int, precision: str, arch: str, target_s: float, repeats: int, workdir: Path
) -> dict:
    import taichi as ti

    from sandbox.engine import runtime

    runtime.ensure(arch, precision, fresh=True)
    mod, grid, dt = mpm88_module(n, workdir)
    res = _time_steps(mod.substep, ti.sync, n, target_s, repeats)
    res.update(_profile())
    res.update(particles=n, cells=[grid, grid], effects=["mpm88"], dt=dt)
    return res


# --- a fresh process to its first step --------------------------------------------------------
def _probe() -> None:
    """Run in a child: import, build the dam_break scene, take one step; print the times."""
    t0 = time.perf_counter()
    from sandbox.engine import Simulation
    from sandbox.scenario import load_scenario

    t_import = time.perf_counter() - t0
    sim = Simulation(load_scenario("dam_break"))
    sim.step()
    print(json.dumps({"import_s": t_import, "in_process_s": time.perf_counter() - t0}))


def first_step_times(arch: str) -> dict:
    """Wall time from starting a fresh `python` to the end of dam_break's first step, with an
    empty kernel cache (everything compiled) and again with the cache that run left (warm)."""
    out = {}
    with tempfile.TemporaryDirectory(prefix="sandbox_bench_cache_") as cache:
        env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=cache, SANDBOX_OFFLINE_CACHE="1")
        env["PYTHONPATH"] = os.pathsep.join(
            [str(Path(__file__).resolve().parent.parent)]
            + env.get("PYTHONPATH", "").split(os.pathsep)
        ).rstrip(os.pathsep)
        for label in ("cold", "warm"):
            t0 = time.perf_counter()
            proc = subprocess.run(
                [sys.executable, "-c", "from sandbox.bench import _probe; _probe()"],
                env=env,
                capture_output=True,
                text=True,
            )
            wall = time.perf_counter() - t0
            if proc.returncode != 0:
                raise BenchError(f"first-step probe failed: {proc.stderr.strip()[-300:]}")
            info = json.loads(proc.stdout.strip().splitlines()[-1])
            out[label] = {
                "wall_s": wall,
                "import_s": info["import_s"],
                "in_process_s": info["in_process_s"],
            }
    return out


def play_first_frame() -> dict:
    """The time from a fresh process to the first frame `sandbox play` shows (play's
    time_to_first_frame: {"status": "ok", "seconds": s} or {"status": "not measured", "why"})."""
    if importlib.util.find_spec(PLAY_MODULE) is None:
        return {"status": "not measured", "why": "sandbox play is not built yet"}
    from importlib import import_module

    mod = import_module(PLAY_MODULE)
    measure = getattr(mod, "time_to_first_frame", None)
    if measure is None:
        return {"status": "not measured", "why": f"{PLAY_MODULE} has no time_to_first_frame()"}
    res = dict(measure())
    if res.get("status") == "not measured":  # no display and no Xvfb, say: it says why
        return {**res, "why": str(res.get("why") or "(no reason given)")}
    seconds = res.get("seconds")
    if (
        res.get("status") != "ok"
        or not isinstance(seconds, (int, float))
        or not math.isfinite(seconds)
        or seconds <= 0
    ):
        return {
            "status": "not measured",
            "why": f"time_to_first_frame() returned {res!r}, expected status ok and seconds",
        }
    return {**res, "seconds": float(seconds)}


# --- drawing a frame ---------------------------------------------------------------------------
# dam_break's frames as shipped, and at 12,800 particles in a 768 x 384 frame (docs/rendering.md,
# its frame times): the extra --sets, the frame size (None: the scene's) and the end time (full,
# quick); a snapshot at every output interval, as `sandbox run --video` draws one
RENDER_ROWS = (
    ("dam_break as shipped", "shipped", (), None, (0.6, 0.1)),
    ("dam_break at 12,800 particles", 12_800, ("domain.cells=[160,100]",), (768, 384), (0.3, 0.1)),
)


def bench_render(sets, size, end: float, arch: str) -> dict:
    """The Renderer's time to draw one frame (Renderer.draw: a snapshot to an RGB array, no
    encoding) over dam_break's snapshots up to `end`, each taken at an output interval; the
    run is done first and the frames drawn after it, so that neither the simulation nor the
    encoder shares their time; the median over the frames."""
    from sandbox import snapshots
    from sandbox.engine import Simulation, runtime
    from sandbox.render import Renderer
    from sandbox.runner import render_options_for
    from sandbox.scenario import load_scenario

    scn = load_scenario("dam_break", [*sets, f"time.end={end!r}"])
    runtime.ensure(arch, scn.numerics.precision, fresh=True)
    sim = Simulation(scn)
    opts = render_options_for(scn, size=size)
    static = snapshots.scene_meta(sim, render={"color_by": opts.color_by, "size": list(opts.size)})
    snaps = [snapshots.capture(sim, static, 0)]
    every = scn.time.output_every
    while sim.time < end - 1e-9:
        sim.advance(until=min(len(snaps) * every, end))
        snaps.append(snapshots.capture(sim, static, len(snaps)))
    rend = Renderer(static, opts)
    per = []
    for snap in snaps:
        t0 = time.perf_counter()
        rend.draw(snap)
        per.append(time.perf_counter() - t0)
    med = statistics.median(per)
    n = sim.n
    del sim
    runtime.ensure(arch, "f64", fresh=True)
    return {
        "particles": n,
        "frames": len(snaps),
        "frame": [rend.W, rend.H],
        "color_by": opts.color_by,
        "precision_run": scn.numerics.precision,
        "ms_per_frame": med * 1e3,
        "ms_per_frame_blocks": [p * 1e3 for p in per],
        "spread": (max(per) - min(per)) / med,
    }


# --- the window and the live view -------------------------------------------------------------
# `sandbox play`'s Controller on dam_break as shipped: frames (each steps to the next output
# and draws, as the window's loop makes them), then resets each with the frame after it, and
# the PNG the Jupyter live view makes of each frame (sandbox.notebook.frame_png); (full, quick)
PLAY_COUNTS = {"frames": (20, 5), "resets": (10, 3)}


def bench_play(scenario, frames: int, resets: int, arch: str) -> dict:
    """The live window's costs on `scenario` (a name or a Scenario): a frame, stepped to the next
    output interval and drawn (Controller.frame, no wall-time budget, so every frame does the
    same work), the first frame (its kernels compiled) apart; a reset in place and the frame
    after it (Controller.reset then frame); and the PNG of a frame that the live view hands
    its image widget. Medians over the frames; the tests check that a reset compiles nothing
    (tests/play/test_play.py), this says what it costs."""
    import io

    from PIL import Image

    from sandbox.engine import runtime
    from sandbox.play import Controller
    from sandbox.scenario import load_scenario

    scn = load_scenario(scenario) if isinstance(scenario, str) else scenario
    runtime.ensure(arch, scn.numerics.precision, fresh=True)
    with tempfile.TemporaryDirectory(prefix="sandbox_bench_play_") as tmp:
        ctrl = Controller(scn, out_dir=tmp, arch=arch, frame_budget_s=math.inf)
        try:
            if ctrl.paused:
                ctrl.handle_key(" ")
            t0 = time.perf_counter()
            ctrl.frame()
            first = time.perf_counter() - t0
            per, pngs = [], []
            for _ in range(frames):
                t0 = time.perf_counter()
                img = ctrl.frame()
                per.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                Image.fromarray(img).save(io.BytesIO(), format="PNG", compress_level=1)
                pngs.append(time.perf_counter() - t0)
            ctrl.reset()  # the first reset compiles its zeroing kernel: not timed
            ctrl.frame()
            again = []
            for _ in range(resets):
                t0 = time.perf_counter()
                ctrl.reset()
                ctrl.frame()
                again.append(time.perf_counter() - t0)
            n, size = ctrl.sim.n, list(ctrl.size)
        finally:
            ctrl.close()
            del ctrl
    runtime.ensure(arch, "f64", fresh=True)
    med = statistics.median(per)
    return {
        "particles": n,
        "frames": frames,
        "resets": resets,
        "frame": size,
        "first_frame_s": first,
        "ms_per_frame": med * 1e3,
        "ms_per_frame_blocks": [p * 1e3 for p in per],
        "ms_reset_and_frame": statistics.median(again) * 1e3,
        "ms_reset_blocks": [p * 1e3 for p in again],
        "ms_png": statistics.median(pngs) * 1e3,
        "spread": (max(per) - min(per)) / med,
    }


# --- the whole bench --------------------------------------------------------------------------
def plan(quick: bool) -> list[dict]:
    """Every row, in the order it runs. The full bench runs every configuration at every size;
    --quick runs the fluid and mpm88 in f32 at its three sizes and the others at the middle one
    (each configuration and size is a compile of its own)."""
    sizes = SIZES["quick" if quick else "full"]
    every = (sizes[1],) if quick else sizes
    rows = [
        {
            "group": "like_for_like",
            "config": "mpm88's scene, both engines",
            "precision": "f32",
            "size": n,
        }
        for n in sizes
    ]
    for n in sizes:
        rows.append({"group": "mpm88", "config": "mpm88", "precision": "f32", "size": n})
        rows.append(
            {
                "group": "fluid",
                "config": "anti_locking=off",
                "precision": "f32",
                "size": n,
                "anti_locking": "off",
            }
        )
        if n not in every:
            continue
        rows.append({"group": "mpm88", "config": "mpm88", "precision": "f64", "size": n})
        for al in ("off", "cell", "jbar"):
            rows.append(
                {
                    "group": "fluid",
                    "config": f"anti_locking={al}",
                    "precision": "f64",
                    "size": n,
                    "anti_locking": al,
                }
            )
        for scheme in SCHEMES:
            rows.append(
                {
                    "group": "mixture",
                    "config": f"scheme={scheme}",
                    "precision": "f64",
                    "size": n,
                    "scheme": scheme,
                }
            )
        rows.append(
            {
                "group": "mixture",
                "config": "scheme=svf_node",
                "precision": "f32",
                "size": n,
                "scheme": "svf_node",
            }
        )
        # stiff drag (STIFF_MU): the node-based schemes keep the CFL step, the explicit
        # particle-based ones take the drag limit's; what a simulated second costs each
        # (--quick: one of each kind)
        for scheme in ("svf_node", "svf_particle") if quick else SCHEMES[1:]:
            rows.append(
                {
                    "group": "stiff_drag",
                    "config": f"scheme={scheme}, mu={STIFF_MU:g}",
                    "precision": "f64",
                    "size": n,
                    "scheme": scheme,
                    "drag": STIFF_MU,
                }
            )
    rows.append({"group": "dam_break", "config": "shipped", "precision": "f32", "size": None})
    rows.append(
        {
            "group": "mpm88",
            "config": "mpm88 at dam_break's count",
            "precision": "f32",
            "size": "dam_break",
        }
    )
    rows.append(
        {
            "group": "play",
            "config": "dam_break as shipped",
            "precision": "shipped",
            "size": None,
            "frames_asked": PLAY_COUNTS["frames"][1 if quick else 0],
            "resets_asked": PLAY_COUNTS["resets"][1 if quick else 0],
        }
    )
    for config, size, sets, frame, ends in RENDER_ROWS:
        rows.append(
            {
                "group": "render",
                "config": config,
                "precision": "shipped",
                "size": size,
                "sets": list(sets),
                "frame_asked": frame,
                "end": ends[1 if quick else 0],
            }
        )
    return rows


def run_row(
    row: dict, arch: str, target_s: float, repeats: int, workdir: Path, counts: dict
) -> dict:
    g = row["group"]
    if g == "render":
        return bench_render(row["sets"], row["frame_asked"], row["end"], arch)
    if g == "play":
        return bench_play("dam_break", row["frames_asked"], row["resets_asked"], arch)
    if g == "like_for_like":
        return bench_like_for_like(row["size"], arch, target_s, repeats, workdir)
    if g == "mpm88":
        n = counts["dam_break"] if row["size"] == "dam_break" else row["size"]
        return bench_mpm88(n, row["precision"], arch, target_s, repeats, workdir)
    if g == "fluid":
        data = fluid_scene(row["size"], row["precision"], row["anti_locking"])
    elif g in ("mixture", "stiff_drag"):
        data = mixture_scene(row["size"], row["precision"], row["scheme"], row.get("drag", 1.0e3))
    else:
        from sandbox.scenario import load_scenario

        data = load_scenario("dam_break", [f"numerics.precision={row['precision']}"])
    res = bench_scene(data, arch, target_s, repeats)
    if g == "dam_break":
        counts["dam_break"] = res["particles"]
    return res


def measured_row(row: dict, res: dict) -> dict:
    """A planned row with what was measured: dam_break's size is its particle count, that of
    the mpm88 row beside it "dam_break"."""
    rec = {**row, **res}
    if rec["group"] == "play":
        rec["size"] = rec["particles"]
    elif rec.get("size") == "dam_break" or rec.get("size") is None:
        rec["size"] = rec["particles"] if rec["group"] == "dam_break" else "dam_break"
    return rec


def _find(rows, **match):
    for r in rows:
        if all(r.get(k) == v for k, v in match.items()) and "mps" in r:
            return r
    return None


def targets(rows: list[dict], sizes, startup: dict | None) -> list[dict]:
    """The bench's targets, each with its measured figure (docs/bench.md; what each means:
    docs/bench-guide.md)."""
    out = []

    def add(name, measured, target, ok, detail=""):
        out.append(
            {
                "target": name,
                "measured": measured,
                "goal": target,
                "met": bool(ok),
                "detail": detail,
            }
        )

    for r in rows:
        if r.get("group") == "like_for_like" and "ratio" in r:
            add(
                f"like for like: mpm88's scene, mpm88's time per step over ours, "
                f"{r['particles']} particles",
                round(r["ratio"], 3),
                ">= 1.5 (goal 2.0)",
                r["ratio"] >= 1.5,
            )
    for n in sizes:
        ours = _find(rows, group="fluid", config="anti_locking=off", precision="f32", size=n)
        ref = _find(rows, group="mpm88", precision="f32", size=n)
        if ours and ref:
            r = ours["mps"] / ref["mps"]
            add(f"fluid f32 / mpm88 f32 at {n} particles", round(r, 3), ">= 1.0", r >= 1.0)
    dam = _find(rows, group="dam_break")
    ref = _find(rows, group="mpm88", size="dam_break")
    if dam and ref:
        r = dam["mps"] / ref["mps"]
        add(
            f"dam_break f32 / mpm88 f32 at {dam['particles']} particles",
            round(r, 3),
            ">= 1.0",
            r >= 1.0,
        )
    for prec in ("f64", "f32"):
        for n in sizes:
            two = _find(rows, group="mixture", config="scheme=svf_node", precision=prec, size=n)
            one = _find(rows, group="fluid", config="anti_locking=off", precision=prec, size=n)
            if two and one:
                r = two["ns_per_particle_step"] / one["ns_per_particle_step"]
                add(
                    f"mixture svf_node / fluid, cost per particle-substep, {prec}, {n}",
                    round(r, 3),
                    "<= 2.5",
                    r <= 2.5,
                )
    for group, config, prec in (
        ("fluid", "anti_locking=off", "f32"),
        ("fluid", "anti_locking=off", "f64"),
        ("mixture", "scheme=svf_node", "f64"),
    ):
        cost = {
            n: r["ns_per_particle_step"]
            for n in sizes
            if (r := _find(rows, group=group, config=config, precision=prec, size=n))
        }
        if len(cost) == len(sizes):
            big = sizes[-2:]
            r = max(cost[n] for n in big) / min(cost[n] for n in big)
            add(
                f"{group} {prec}: cost per particle-substep, {big[0]} to {big[1]}",
                round(r, 3),
                "<= 1.2",
                r <= 1.2,
            )
            r = cost[sizes[0]] / min(cost[n] for n in big)
            add(
                f"{group} {prec}: cost at {sizes[0]} over the larger sizes' best",
                round(r, 3),
                "<= 1.5",
                r <= 1.5,
            )
    if startup:
        w = startup["warm"]["wall_s"]
        add(
            "warm start to the first step (dam_break, fresh process)",
            round(w, 2),
            "<= 3 s",
            w <= 3.0,
        )
    return out


# what differs from mpm88 in each group's comparison (printed under the table)
DIFFERS = {
    "like_for_like": "mpm88's own scene on both engines: the same particles, grid, fixed dt, "
    "quadratic B-splines, APIC, USL, f32; only the walls differ (ours the "
    "box's sides, mpm88's a 3-cell band) and our step's stability check",
    "fluid": "our water column at cfl 0.3 of (c + |v|), 2 x 2 particles per cell, against "
    "mpm88's scene at its fixed dt (about 0.5 of c) and 3.1 per cell",
    "mixture": "two phases (sand and water) against mpm88's one",
    "stiff_drag": "two phases under stiff drag, against no mpm88 row",
    "dam_break": "the shipped scene (linear hats, MUSL, FLIP, its own grid and dt) against "
    "mpm88 (quadratic, USL, APIC) at the same particle count",
}
GROUPS = (
    "like_for_like",
    "mpm88",
    "fluid",
    "mixture",
    "stiff_drag",
    "dam_break",
    "render",
    "play",
)


def run_bench(
    quick: bool = False,
    out_dir: str | os.PathLike = "output/bench",
    arch: str = "cpu",
    log=print,
    startup: bool = True,
    only: tuple[str, ...] | None = None,
    command: str = "sandbox bench",
) -> dict:
    """The whole bench, or the rows of the groups in `only` (GROUPS; the start-up times are
    then measured only if asked with startup). `command` is what was typed, kept in bench.json
    with the date, commit and machine of the run (verify.session) for the page."""
    unknown = sorted(set(only or ()) - set(GROUPS))
    if unknown:
        import difflib

        near = difflib.get_close_matches(unknown[0], GROUPS, n=1)
        raise BenchError(
            f"--only: unknown group {unknown[0]!r}"
            + (f" (did you mean {near[0]!r}?)" if near else "")
            + f"; expected one of {', '.join(GROUPS)}"
        )
    from sandbox import atomic  # (Taichi only once the groups are known)
    from sandbox.engine import runtime
    from sandbox.verify import git_commit, session

    commit = git_commit()  # the code measured is the code at the start
    sizes = SIZES["quick" if quick else "full"]
    target_s, repeats = (0.05, 2) if quick else (1.0, 3)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    counts: dict = {}
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="sandbox_bench_") as tmp:
        for row in plan(quick):
            if only and row["group"] not in only:
                continue
            rec = measured_row(row, run_row(row, arch, target_s, repeats, Path(tmp), counts))
            rows.append(rec)
            log(
                f"{rec['group']:>9} {rec['config']:<28} {rec['precision']} "
                f"{rec['particles']:>8} particles: "
                + (
                    f"{rec['ms_per_frame']:7.2f} ms a frame, {rec['ms_reset_and_frame']:.2f} "
                    f"ms a reset and its frame, {rec['ms_png']:.2f} ms its PNG"
                    if rec["group"] == "play"
                    else f"{rec['ms_per_frame']:7.2f} ms to draw a frame ({rec['frames']} frames)"
                    if rec["group"] == "render"
                    else f"{rec['mps']:7.2f} M particle-substeps/s "
                    f"(first step {rec['first_step_s']:.2f} s)"
                )
            )
    start_times = first_step_times(arch) if startup else None
    if start_times:
        log(
            f"first step of dam_break in a fresh process: cold cache "
            f"{start_times['cold']['wall_s']:.2f} s, warm {start_times['warm']['wall_s']:.2f} s"
        )
    import taichi as ti

    from sandbox.verify import cpu

    _cpu = cpu()
    record = {
        "quick": quick,
        "arch": arch,
        "sizes": list(sizes),
        "only": list(only or GROUPS),
        "threads": os.environ.get("SANDBOX_THREADS") or os.cpu_count(),
        # Taichi's opt_level when SANDBOX_OPT_LEVEL sets it (the tests' 0 steps slower)
        "opt_level": os.environ.get("SANDBOX_OPT_LEVEL", "default"),
        "machine": {
            "platform": platform.platform(),
            "processor": _cpu["model"],
            "cores": _cpu["cores"],
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "taichi": ".".join(map(str, ti.__version__)),
        },
        "rows": rows,
        "first_step": start_times,
        "play_first_frame": play_first_frame()
        if startup
        else {"status": "not measured", "why": "not asked (bench --only)"},
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "wall_s": time.perf_counter() - started,
    }
    record["targets"] = targets(rows, sizes, start_times)
    scope = ("--only " + ",".join(only) if only else "") + (" --quick" if quick else "")
    record["session"] = session(
        quick,
        None,
        len(rows),
        record["wall_s"],
        commit,
        scope=scope.strip() or "every row, full size",
    )
    record["command"] = command
    atomic.write_text(out / "bench.json", json.dumps(record, indent=1))
    runtime.ensure(arch, "f64", fresh=True)
    record["out"] = str(out / "bench.json")
    return record


def vs_mpm88(rows: list[dict], r: dict) -> float | None:
    """A row's throughput over mpm88's at the same precision and particle count (None: no
    mpm88 row to compare with, or an mpm88 row itself)."""
    if r["group"] in ("mpm88", "like_for_like", "render", "play") or "mps" not in r:
        return None
    ref = _find(
        rows,
        group="mpm88",
        precision=r["precision"],
        size=r["size"] if r["group"] != "dam_break" else "dam_break",
    )
    return r["mps"] / ref["mps"] if ref else None


def table(record: dict) -> str:
    lines = [
        f"{'group':<9} {'config':<28} {'prec':<4} {'particles':>9} {'M p-s/s':>8} "
        f"{'ns/p-s':>7} {'vs mpm88':>8} {'first s':>7}"
    ]
    for r in record["rows"]:
        if r["group"] == "like_for_like":
            lines.append(
                f"{r['group']:<9} {r['config']:<28} {r['precision']:<4} "
                f"{r['particles']:>9} {r['mps']:>8.2f} {r['ns_per_particle_step']:>7.0f} "
                f"{r['ratio']:>8.2f} {r['first_step_s']:>7.2f}   "
                f"({r['ms_per_step']:.3g} ms against mpm88's "
                f"{r['mpm88']['ms_per_step']:.3g} ms per step)"
            )
            continue
        if r["group"] in ("render", "play"):
            continue
        ref = vs_mpm88(record["rows"], r)
        ratio = f"{ref:.2f}" if ref is not None else ""
        lines.append(
            f"{r['group']:<9} {r['config']:<28} {r['precision']:<4} "
            f"{r['particles']:>9} {r['mps']:>8.2f} {r['ns_per_particle_step']:>7.0f} "
            f"{ratio:>8} {r['first_step_s']:>7.2f}"
        )
    groups = {r["group"] for r in record["rows"]}
    notes = [f"  {g}: {DIFFERS[g]}" for g in DIFFERS if g in groups]
    if notes:
        lines.append(
            "what each row's 'vs mpm88' compares (per particle-substep, not per "
            "simulated second, unless like for like):"
        )
        lines += notes
    stiff = [r for r in record["rows"] if r["group"] == "stiff_drag"]
    if stiff:
        best = min(r["ms_per_sim_second"] for r in stiff)
        lines.append(
            f"stiff drag, mu = {STIFF_MU:g}: the step each scheme takes, and the cost "
            f"of a simulated second against the cheapest"
        )
        for r in stiff:
            lines.append(
                f"  {r['config']:<36} dt {r['dt']:.3g} ({r['dt_limit']}), "
                f"{r['ms_per_sim_second'] / 1e3:.3g} s per simulated s, "
                f"x{r['ms_per_sim_second'] / best:.1f}"
            )
    for r in (r for r in record["rows"] if r["group"] == "render"):
        lines.append(
            f"draw a frame, {r['config']} ({r['particles']} particles, "
            f"{r['frame'][0]}x{r['frame'][1]}, {r['frames']} frames): "
            f"{r['ms_per_frame']:.2f} ms (median)"
        )
    for r in (r for r in record["rows"] if r["group"] == "play"):
        lines.append(
            f"the window, {r['config']} ({r['particles']} particles, {r['frame'][0]}x"
            f"{r['frame'][1]}): {r['ms_per_frame']:.2f} ms a frame, "
            f"{r['ms_reset_and_frame']:.2f} ms a reset and the frame after it, "
            f"{r['ms_png']:.2f} ms the live view's PNG (medians)"
        )
    fs = record.get("first_step")
    if fs:
        lines.append(
            f"first step in a fresh process (dam_break): cold cache "
            f"{fs['cold']['wall_s']:.2f} s, warm {fs['warm']['wall_s']:.2f} s"
        )
    pf = record.get("play_first_frame", {})
    lines.append(
        "first frame of sandbox play: "
        + (f"{pf['seconds']:.2f} s" if pf.get("status") == "ok" else f"{pf.get('why')}")
    )
    lines.append("targets:")
    for t in record["targets"]:
        lines.append(
            f"  [{'met' if t['met'] else 'MISSED':>6}] {t['target']}: {t['measured']} "
            f"(goal {t['goal']})"
        )
    return "\n".join(lines)


# --- the page ---------------------------------------------------------------------------------
# the throughput by size (docs/bench.md): a column per configuration, M particle-substeps/s
PIVOT = (
    ("fluid f32", {"group": "fluid", "config": "anti_locking=off", "precision": "f32"}),
    ("mpm88 f32", {"group": "mpm88", "config": "mpm88", "precision": "f32"}),
    ("fluid f64", {"group": "fluid", "config": "anti_locking=off", "precision": "f64"}),
    ("cell f64", {"group": "fluid", "config": "anti_locking=cell", "precision": "f64"}),
    ("jbar f64", {"group": "fluid", "config": "anti_locking=jbar", "precision": "f64"}),
    ("mixture svf_node f64", {"group": "mixture", "config": "scheme=svf_node", "precision": "f64"}),
    ("svf_node f32", {"group": "mixture", "config": "scheme=svf_node", "precision": "f32"}),
    (
        "bangbang_particle f64",
        {"group": "mixture", "config": "scheme=bangbang_particle", "precision": "f64"},
    ),
)


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _md_table(head: list[str], rows: list[list]) -> list[str]:
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + [
        "| " + " | ".join(_cell(c) for c in row) + " |" for row in rows
    ]


def _section(title: str, intro: str | None = None) -> list[str]:
    return [f"## {title}", ""] + ([intro, ""] if intro else [])


def page(record: dict, source: str | None = None) -> str:
    """The markdown page of one bench run, from exactly what its bench.json holds: the run
    (date, commit, machine, command), the like-for-like rows, the throughput by size and every
    row, stiff drag, the targets with their measured values, start-up, `sandbox play`'s first
    frame and the time to draw a frame. `source` names the bench.json it was read from."""
    ss = record.get("session") or {}
    m = record.get("machine", {})
    rows = record["rows"]
    cmd = record.get("command", "sandbox bench")
    lines = [
        "# Performance: `sandbox bench`, measured",
        "",
        f"Written by `{cmd}` from the bench.json that run wrote"
        + (
            f" (here {source}; `sandbox bench --page-from BENCH_JSON --write PAGE` writes "
            "the page again without running)"
            if source
            else ""
        )
        + ". Every figure below is that run's; none is copied by hand. What the rows "
        "mean, and why the figures are what they are: docs/bench-guide.md.",
        "",
        f"- date: {ss.get('date', 'not recorded')}",
        f"- commit: {ss.get('commit', 'not recorded')}",
        f"- machine: {ss.get('machine') or m.get('platform', 'not recorded')}; processor "
        f"{m.get('processor') or 'not recorded'}, {m.get('cores', '?')} cores, "
        f"{m.get('cpus', '?')} threads; "
        f"Taichi {m.get('taichi', '?')}, arch {record.get('arch', '?')}, threads "
        f"{record.get('threads', '?')}, opt_level {record.get('opt_level', '?')}",
        f"- scope: {ss.get('scope', '--quick' if record.get('quick') else 'full size')}; "
        f"{len(rows)} rows in {record.get('wall_s', math.nan):.0f} s, peak memory "
        f"{record.get('peak_rss_mb', math.nan) / 1e3:.2f} GB",
        "",
    ]
    like = [r for r in rows if r["group"] == "like_for_like"]
    if like:
        lines += _section(
            "Like for like: mpm88's own scene on both engines",
            f"{DIFFERS['like_for_like']}. The ratio is mpm88's time per step "
            "over ours (above 1: ours is faster).",
        )
        lines += _md_table(
            ["particles (grid)", "ours ms", "mpm88 ms", "ratio"],
            [
                [
                    f"{r['particles']:,} ({r['cells'][0]} x {r['cells'][1]})",
                    f"{r['ms_per_step']:.3g}",
                    f"{r['mpm88']['ms_per_step']:.3g}",
                    f"{r['ratio']:.2f}",
                ]
                for r in like
            ],
        ) + [""]
    sizes = record.get("sizes", [])
    cols = [
        (label, match) for label, match in PIVOT if any(_find(rows, size=n, **match) for n in sizes)
    ]
    if cols:
        lines += _section(
            "Throughput by size",
            "M particle-substeps per second (the median "
            "of the blocks, the compile apart); ratio: fluid f32 over mpm88 f32.",
        )
        body = []
        for n in sizes:
            got = {label: _find(rows, size=n, **match) for label, match in cols}
            cells = [f"{n:,}"]
            for label, _ in cols:
                cells.append(f"{got[label]['mps']:.2f}" if got[label] else "")
                if label == "mpm88 f32":
                    a, b = got.get("fluid f32"), got[label]
                    cells.append(f"{a['mps'] / b['mps']:.2f}" if a and b else "")
            body.append(cells)
        head = ["particles"]
        for label, _ in cols:
            head += [label] + (["ratio"] if label == "mpm88 f32" else [])
        lines += _md_table(head, body) + [""]
    timed = [r for r in rows if r["group"] not in ("render", "play")]
    if timed:
        lines += _section(
            "Every row",
            "vs mpm88: throughput over mpm88's at the same "
            "precision and particle count (like for like: mpm88's time per step "
            "over ours).",
        )
        body = []
        for r in timed:
            ratio = r["ratio"] if r["group"] == "like_for_like" else vs_mpm88(rows, r)
            body.append(
                [
                    r["group"],
                    r["config"],
                    r["precision"],
                    f"{r['particles']:,}",
                    f"{r['mps']:.2f}",
                    f"{r['ns_per_particle_step']:.0f}",
                    f"{r['ms_per_step']:.3g}",
                    "" if ratio is None else f"{ratio:.2f}",
                    f"{r['first_step_s']:.2f}",
                    f"{r.get('spread', math.nan):.0%}",
                ]
            )
        lines += _md_table(
            [
                "group",
                "config",
                "precision",
                "particles",
                "M p-s/s",
                "ns/p-s",
                "ms a step",
                "vs mpm88",
                "first step s",
                "blocks' spread",
            ],
            body,
        )
        groups = {r["group"] for r in rows}
        lines += [""] + [f"- {g}: {DIFFERS[g]}." for g in DIFFERS if g in groups] + [""]
    stiff = [r for r in rows if r["group"] == "stiff_drag"]
    if stiff:
        best = min(r["ms_per_sim_second"] for r in stiff)
        lines += _section(
            f"Stiff drag, mu = {STIFF_MU:g}",
            "The step each scheme takes and "
            "what sets it, and the cost of a simulated second against the "
            "cheapest.",
        )
        lines += _md_table(
            ["config", "particles", "dt", "set by", "s per simulated s", "against the cheapest"],
            [
                [
                    r["config"],
                    f"{r['particles']:,}",
                    f"{r['dt']:.3g}",
                    r["dt_limit"],
                    f"{r['ms_per_sim_second'] / 1e3:.3g}",
                    f"x{r['ms_per_sim_second'] / best:.1f}",
                ]
                for r in stiff
            ],
        ) + [""]
    lines += _section("Targets")
    lines += (
        _md_table(
            ["target", "measured", "goal", "met"],
            [
                [t["target"], t["measured"], t["goal"], "met" if t["met"] else "**missed**"]
                for t in record["targets"]
            ],
        )
        if record["targets"]
        else ["None: this run measured none of the rows a target compares."]
    )
    lines.append("")
    fs, pf = record.get("first_step"), record.get("play_first_frame") or {}
    lines += _section("Start-up")
    if fs:
        lines += [
            f"- first step of dam_break in a fresh process: cold kernel cache "
            f"{fs['cold']['wall_s']:.2f} s (import {fs['cold']['import_s']:.2f} s), warm "
            f"{fs['warm']['wall_s']:.2f} s (import {fs['warm']['import_s']:.2f} s)"
        ]
    else:
        lines += ["- first step in a fresh process: not measured (bench --only)"]
    lines += [
        "- first frame of `sandbox play`: "
        + (
            f"{pf['seconds']:.2f} s"
            if pf.get("status") == "ok"
            else f"not measured ({pf.get('why', 'not recorded')})"
        ),
        "",
    ]
    live = [r for r in rows if r["group"] == "play"]
    if live:
        lines += _section(
            "The window and the live view",
            "`sandbox play`'s Controller without a "
            "wall-time budget: a frame steps to the next output interval and draws it; a reset "
            "puts the scene back in place and the frame after it follows; the PNG is what the "
            "Jupyter live view makes of each frame. Medians; the first frame (its kernels "
            "compiled) apart.",
        )
        lines += _md_table(
            [
                "scene",
                "particles",
                "frame",
                "frames",
                "ms a frame",
                "fastest to slowest",
                "first frame s",
                "resets",
                "ms a reset and its frame",
                "ms a PNG",
            ],
            [
                [
                    r["config"],
                    f"{r['particles']:,}",
                    f"{r['frame'][0]}x{r['frame'][1]}",
                    r["frames"],
                    f"{r['ms_per_frame']:.2f}",
                    f"{min(r['ms_per_frame_blocks']):.2f} to {max(r['ms_per_frame_blocks']):.2f}",
                    f"{r['first_frame_s']:.2f}",
                    r["resets"],
                    f"{r['ms_reset_and_frame']:.2f}",
                    f"{r['ms_png']:.2f}",
                ]
                for r in live
            ],
        ) + [""]
    drawn = [r for r in rows if r["group"] == "render"]
    if drawn:
        lines += _section(
            "Drawing a frame",
            "The Renderer's time to draw one frame "
            "(Renderer.draw: a snapshot to an RGB array; no simulation and no "
            "encoder at the same time), the median over the frames of a "
            "dam_break run, a snapshot at each output interval.",
        )
        lines += _md_table(
            [
                "scene",
                "--set",
                "particles",
                "frame",
                "colour by",
                "frames",
                "ms a frame",
                "fastest to slowest",
            ],
            [
                [
                    r["config"],
                    " ".join(r.get("sets", [])) or "(none)",
                    f"{r['particles']:,}",
                    f"{r['frame'][0]}x{r['frame'][1]}",
                    r["color_by"],
                    r["frames"],
                    f"{r['ms_per_frame']:.2f}",
                    f"{min(r['ms_per_frame_blocks']):.2f} to {max(r['ms_per_frame_blocks']):.2f}",
                ]
                for r in drawn
            ],
        ) + [""]
    return "\n".join(lines)


def load_record(path) -> dict:
    """A bench.json as run_bench writes it, and its page; a BenchError of one line naming the
    file and what was expected for anything else."""
    path = Path(path)
    try:
        record = json.loads(path.read_text())
    except OSError as err:
        raise BenchError(
            f"--page-from {path}: expected a bench.json that can be read, found: {err.strerror}"
        ) from None
    except ValueError as err:
        raise BenchError(
            f"--page-from {path}: expected a bench.json, found text that is not JSON ({err})"
        ) from None
    if not isinstance(record, dict) or not isinstance(record.get("rows"), list):
        raise BenchError(
            f"--page-from {path}: expected a bench.json (an object whose 'rows' "
            f"is a list), found {type(record).__name__}"
            + ("" if not isinstance(record, dict) else " without a list 'rows'")
        )
    try:
        page(record)
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as err:
        what = (
            f"lacks the key {err}"
            if isinstance(err, KeyError)
            else f"is not as `sandbox bench` writes it ({err})"
        )
        raise BenchError(
            f"--page-from {path}: expected a bench.json as `sandbox bench` writes "
            f"it; a row or figure {what}"
        ) from None
    return record


def write_page(record: dict, path, source: str | None = None) -> str:
    """The page of `record` written to `path` whole (sandbox.atomic); its text."""
    from sandbox import atomic

    text = page(record, source)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    atomic.write_text(Path(path), text)
    return text

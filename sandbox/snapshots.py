"""Snapshots: a run's particle arrays at each output time, kept apart from any picture of them.

One `snap_NNNNN.npz` per output interval (time.output_every) in OUT/snapshots/, each written
atomically and each self-contained: per phase (keys `<phase>.<field>`) the arrays of FIELDS,
float32 except `active`, every particle of the phase (the inactive ones, which left through an
open side, flagged; `volume` is its current volume V0 J, what render.py sizes its disc by, and
is absent from snapshots written before it) - and `meta`, a JSON string:

    format, scene, index, time, step, end, output_every,
    settings  {scheme, anti_locking, mu (one per pair of phases), volume_constraint}
    domain    {size, cells, h}, boundaries {left, right, bottom, top}
    phases    [{name, model, fixed, porosity, density, color, spacing}]
    ranges    {quantity: [lo, hi]}  the colour scale each quantity gets unless told otherwise
    render    the options the run rendered with (color_by, size, fps, grid_lines, color_range)

`sandbox render DIR` draws them again (other colours, size, frame rate) without simulating.
`write_vtu` / `PvdWriter` give ParaView the same data: one .vtu (UnstructuredGrid, one
VTK_VERTEX cell per active particle, the arrays as point data) per snapshot and a .pvd
collection with their times.

volume_fraction is the particle's own phase's volume fraction and saturation the sum over the
phases, both at the particle, and both the engine's own: the nodal fields phi_I the physics uses
(Simulation.nodal, docs/theory/fractions-and-drag.md#volume-fractions, a pore fluid's n_I times its
mixture fraction) of the last step, interpolated to each particle with the engine's shape functions;
before the first step, or in a scene of one phase (the engine keeps no phi then), the same rule
computed here from the particles. So a picture shows what max_saturation says.
"""

from __future__ import annotations

import base64
import functools
import io
import json
import math
import os
import xml.sax.saxutils as xml_escape
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sandbox.atomic import deferred_interrupts, part_path, write_text
from sandbox.methods import color_modes
from sandbox.methods import materials as laws

FORMAT = 1
FIELDS = (
    "x",
    "v",
    "pressure",
    "plastic_strain",
    "volume_fraction",
    "saturation",
    "mass",
    "volume",
    "active",
)
# fields a snapshot written before them lacks: read() leaves them out, and what uses them falls
# back (render.py draws a particle at its seeded size without `volume`)
OPTIONAL = ("volume",)
SNAP_DIR = "snapshots"
VTK_DIR = "vtk"

# phase colours by material model, in the order phases of that model appear (each law's
# palette: methods/materials/; fixed phases are drawn in a grey-toned, hatched version of
# theirs; see render.py)
PALETTE = {name: [tuple(c) for c in laws.get(name).palette] for name in laws.names()}


@dataclass
class Snapshot:
    meta: dict
    phases: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)

    @property
    def time(self) -> float:
        return float(self.meta["time"])


# ----------------------------------------------------------------------------- from a run
def phase_colors(models: list[str]) -> list[tuple[int, int, int]]:
    used: dict[str, int] = {}
    out = []
    for m in models:
        k = used.get(m, 0)
        used[m] = k + 1
        # a law without colours of its own (or a model no longer registered) is drawn as elastic
        pal = (laws.get(m).palette if m in laws.names() else ()) or PALETTE["elastic"]
        out.append(tuple(pal[k % len(pal)]))
    return out


def default_ranges(sim) -> dict[str, list[float]]:
    """Colour scales fixed for the whole run, from the scene alone (so that a live video and
    one rendered again later agree, and a frame's colours mean the same all through):

    pressure  [0, max rho |g| H] with gravity (H the height of the phase's top above the floor:
              the hydrostatic pressure at its base), widened to rho c |v0| (the pressure of an
              impact at the initial speed, c the P-wave speed); without gravity symmetric
              about 0, [-rho c |v0|, rho c |v0|];
    speed     [0, sqrt(|v0|^2 + 2 |g| L_y)], the speed of a fall through the whole box;
    volume_fraction [0, 1]; saturation [0, 2] (1 in the middle: over-filling shows);
    plastic_strain [0, 1]."""
    scn = sim.scenario
    g = math.hypot(*scn.gravity)
    v0 = sim.max_speeds() if sim.n else np.zeros(len(scn.phases))
    p_hi, p_impact = 0.0, 0.0
    for i, ph in enumerate(scn.phases):
        if ph.fixed:
            continue
        rho = ph.material.density
        top = max(b.bbox()[3] for b in ph.bodies)
        p_hi = max(p_hi, rho * g * top)
        p_impact = max(p_impact, rho * float(sim.wave_speeds[i]) * float(v0[i]))
    if g > 0:
        pressure = [0.0, max(p_hi, p_impact)]
    else:
        pressure = [-p_impact, p_impact] if p_impact > 0 else [-1.0, 1.0]
    if pressure[1] <= pressure[0]:
        pressure = [0.0, 1.0]
    vmax = float(np.max(v0, initial=0.0))
    speed = math.sqrt(vmax**2 + 2.0 * g * scn.domain.size[1])
    scene = {"pressure": pressure, "speed": [0.0, speed if speed > 0 else 1.0]}
    # every colour mode's scale, in the registry's order: the fixed ones its own
    return {
        m.name: list(m.range) if m.range is not None else scene[m.name]
        for m in color_modes.fields()
    }


def _settings(sim) -> dict:
    """The settings a learner may switch while the scene runs, as they are now."""
    mu = [float(m) for m in sim.mu_values] if sim.multiphase else []
    return {
        "scheme": sim.scheme,
        "anti_locking": sim.anti_locking,
        "mu": mu,
        "volume_constraint": bool(sim.volume_constraint),
    }


def scene_meta(sim, render: dict | None = None) -> dict:
    """The part of every snapshot's meta that does not change while the scene runs."""
    scn = sim.scenario
    models = [ph.material.model for ph in scn.phases]
    colors = phase_colors(models)
    return {
        "format": FORMAT,
        "scene": scn.name,
        "end": scn.time.end,
        "output_every": scn.time.output_every,
        "domain": {
            "size": list(scn.domain.size),
            "cells": list(scn.domain.cells),
            "h": scn.domain.h,
        },
        "boundaries": dict(scn.boundaries),
        "phases": [
            {
                "name": ph.name,
                "model": ph.material.model,
                "fixed": bool(ph.fixed),
                "porosity": ph.porosity,
                "density": ph.material.density,
                "color": list(c),
                "spacing": scn.spacing(ph),
            }
            for ph, c in zip(scn.phases, colors)
        ],
        "ranges": default_ranges(sim),
        "render": dict(render or {}),
    }


def _weights(x: np.ndarray, shape: str, h: float, lp: float):
    """The engine's shape functions (engine/shapes.py) in numpy: per point the index of its first
    node on the grid with its PAD ghost nodes, and the per-axis weights (n, support, 2)."""
    from sandbox.engine.grid import PAD, support
    from sandbox.engine.interaction import shape_1d

    ns = support(shape)
    g = np.asarray(x, dtype=np.float64) / h
    base = np.floor(g - (0.0 if shape == "linear" else 0.5)).astype(np.int64)
    f = g - base
    w = np.stack([shape_1d(shape, f - k, lp) for k in range(ns)], axis=1)
    return base + PAD, w


@functools.lru_cache(maxsize=16)
def _node_integrals(
    shape: str,
    nx: int,
    ny: int,
    h: float,
    lp: float,
    open_sides: tuple[bool, bool, bool, bool] = (False,) * 4,
) -> np.ndarray:
    """The integral of each node's shape function over the box (ghost nodes included), as the
    engine's (interaction.node_integrals_1d: whole past an open side, given left, right, bottom,
    top); cached: it is a Python loop over the nodes."""
    from sandbox.engine.grid import PAD
    from sandbox.engine.interaction import node_integrals_1d

    out = np.outer(
        node_integrals_1d(shape, nx, h, lp, PAD, *open_sides[:2]),
        node_integrals_1d(shape, ny, h, lp, PAD, *open_sides[2:]),
    )
    out.setflags(write=False)
    return out


def nodal_fractions(
    xs, vols, porous, pore_fluid, h, nx, ny, shape="linear", lp=0.25, open_sides=(False,) * 4
):
    """Each phase's nodal volume fraction on the grid with its ghost nodes, by the engine's rule
    (docs/theory/fractions-and-drag.md#volume-fractions, Simulation._p2g and _phi): phi_I = sum_p
    N_I(x_p) V_p / integral N_I, V_p a porous phase's grain volume and any other phase's current
    volume; a pore fluid's phi is n_I times that, n_I = 1 - the porous phases' fractions, clamped to
    [N_MIN, 1]. For a state the engine has no nodal fields of (before its first step, or one phase
    alone)."""
    from sandbox.engine.grid import N_MIN

    vint = _node_integrals(
        shape, int(nx), int(ny), float(h), float(lp), tuple(bool(o) for o in open_sides)
    )
    out = []
    for x, vol in zip(xs, vols):
        g = np.zeros_like(vint)
        if len(x):
            base, w = _weights(x, shape, h, lp)
            ns = w.shape[1]
            for a in range(ns):
                for b in range(ns):
                    np.add.at(g, (base[:, 0] + a, base[:, 1] + b), w[:, a, 0] * w[:, b, 1] * vol)
        with np.errstate(divide="ignore", invalid="ignore"):
            out.append(np.where(vint > 0, g / vint, 0.0))
    if any(pore_fluid):
        n = np.clip(1.0 - sum(out[i] for i, q in enumerate(porous) if q), N_MIN, 1.0)
        out = [phi * n if q else phi for phi, q in zip(out, pore_fluid)]
    return out


def at_particles(fields, x: np.ndarray, shape: str, h: float, lp: float) -> list[np.ndarray]:
    """Nodal fields (grids with ghost nodes) interpolated to points with the shape functions."""
    if len(x) == 0:
        return [np.zeros(0) for _ in fields]
    base, w = _weights(x, shape, h, lp)
    ns = w.shape[1]
    out = [np.zeros(len(x)) for _ in fields]
    for a in range(ns):
        for b in range(ns):
            wab, i, j = w[:, a, 0] * w[:, b, 1], base[:, 0] + a, base[:, 1] + b
            for o, phi in zip(out, fields):
                o += wab * phi[i, j]
    return out


def engine_fractions(sim, xs: list[np.ndarray], vols: list[np.ndarray]) -> list[np.ndarray]:
    """Each phase's nodal volume fraction as the physics uses it (ghost nodes included): the
    engine's own (Simulation.nodal, the fields of its last step: what the drag, the pore
    pressure and max_saturation read) once it has stepped with several phases, else the same
    rule in numpy from the particles (nodal_fractions)."""
    if sim.multiphase and sim.steps > 0:
        return [sim.nodal(i, ghosts=True)["phi"] for i in range(sim.nphase)]
    scn = sim.scenario
    porous = [i in sim.porous_ids for i in range(sim.nphase)]
    pore = [i in sim.pore_fluid_ids for i in range(sim.nphase)]
    return nodal_fractions(
        xs,
        vols,
        porous,
        pore,
        scn.domain.h,
        *scn.domain.cells,
        shape=sim.shape,
        lp=0.5 / scn.numerics.particles_per_cell,
        open_sides=sim.side_open,
    )


READ = ("x", "v", "mass", "volume", "J", "pressure", "plastic_strain", "active")


def capture(sim, static: dict, index: int) -> Snapshot:
    """The simulation's state now, as a Snapshot (float32 arrays; reads the particles once).
    volume_fraction and saturation are the engine's nodal fields (engine_fractions; saturation
    the sum over the phases, as Simulation.saturation) interpolated to each particle with the
    engine's shape functions."""
    scn = sim.scenario
    parts = [sim.particles(i, include_inactive=True, fields=READ) for i in range(sim.nphase)]
    act = [p["active"].astype(bool) for p in parts]
    xs = [p["x"][a] for p, a in zip(parts, act)]
    # the volume a particle fills: a skeleton's grains keep theirs, V0 (docs/seepage.md)
    vols = [
        p["volume"][a] / p["J"][a] if i in sim.porous_ids else p["volume"][a]
        for i, (p, a) in enumerate(zip(parts, act))
    ]
    nodal = engine_fractions(sim, xs, vols)
    sat_nodes = sum(nodal) if nodal else None
    lp = 0.5 / scn.numerics.particles_per_cell
    snap = Snapshot(
        meta={
            **static,
            "index": index,
            "time": float(sim.time),
            "step": int(sim.steps),
            "settings": _settings(sim),
        }
    )
    for i, (name, p, a) in enumerate(zip(sim.phase_names, parts, act)):
        n = len(a)
        own = np.zeros(n)
        sat = np.zeros(n)
        own[a], sat[a] = at_particles((nodal[i], sat_nodes), xs[i], sim.shape, scn.domain.h, lp)
        f32 = np.float32
        snap.phases[name] = {
            "x": p["x"].astype(f32),
            "v": p["v"].astype(f32),
            "pressure": p["pressure"].astype(f32),
            "plastic_strain": p["plastic_strain"].astype(f32),
            "volume_fraction": own.astype(f32),
            "saturation": sat.astype(f32),
            "mass": p["mass"].astype(f32),
            "volume": p["volume"].astype(f32),
            "active": a.astype(np.uint8),
        }
    return snap


# ----------------------------------------------------------------------------- files
def snapshot_name(index: int) -> str:
    return f"snap_{index:05d}.npz"


def write(snap: Snapshot, folder: Path) -> Path:
    """snap_NNNNN.npz in `folder`, written under a temporary name and moved into place."""
    folder = Path(folder)
    path = folder / snapshot_name(int(snap.meta["index"]))
    arrays = {"meta": np.array(json.dumps(snap.meta))}
    for name, arrs in snap.phases.items():
        for k, a in arrs.items():
            arrays[f"{name}.{k}"] = a
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    tmp = part_path(path)
    with deferred_interrupts():
        with open(tmp, "wb") as fh:
            fh.write(buf.getbuffer())
        os.replace(tmp, path)
    return path


def read(path: Path) -> Snapshot:
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        snap = Snapshot(meta=meta)
        for ph in meta["phases"]:
            snap.phases[ph["name"]] = {
                k: z[f"{ph['name']}.{k}"]
                for k in FIELDS
                if k not in OPTIONAL or f"{ph['name']}.{k}" in z
            }
    return snap


def snapshot_dir(folder: Path) -> Path:
    """A run folder's snapshots/ (or `folder` itself if it holds the snapshots)."""
    folder = Path(folder)
    return folder / SNAP_DIR if (folder / SNAP_DIR).is_dir() else folder


def list_snapshots(folder: Path) -> list[Path]:
    return sorted(snapshot_dir(folder).glob("snap_*.npz"))


def observed_range(paths_or_snaps, quantity: str) -> list[float]:
    """[lo, hi] of a quantity over snapshots (the 0.5 and 99.5 percentiles of each, so that a
    single stray particle does not wash out the scale), for `--range auto`."""
    lo, hi = math.inf, -math.inf
    for s in paths_or_snaps:
        a, b = observed_bounds(read(s) if isinstance(s, (str, os.PathLike)) else s, quantity)
        lo, hi = min(lo, a), max(hi, b)
    return scale_of(lo, hi, quantity)


def observed_bounds(snap, quantity: str) -> tuple[float, float]:
    """The 0.5 and 99.5 percentiles of a quantity over one snapshot's moving phases, each
    phase's own, the least and the largest (inf, -inf without a value): observed_range's
    parts, for a caller that reads the snapshots one at a time (compare.compose)."""
    lo, hi = math.inf, -math.inf
    for ph in snap.meta["phases"]:
        if ph["fixed"]:
            continue
        vals = quantity_values(snap.phases[ph["name"]], quantity)
        vals = vals[np.isfinite(vals)]
        if len(vals):
            a, b = np.percentile(vals, [0.5, 99.5])
            lo, hi = min(lo, float(a)), max(hi, float(b))
    return lo, hi


def scale_of(lo: float, hi: float, quantity: str) -> list[float]:
    """The colour scale of observed bounds, by the quantity's rule (color_modes: from 0, or
    symmetric about 0 across it; [0, 1] without a value, one wide where all are alike)."""
    if not math.isfinite(lo):
        return [0.0, 1.0]
    if color_modes.get(quantity).from_zero or lo >= 0:
        lo = 0.0
    elif hi > 0 and lo < 0:  # a scale across 0: symmetric about it
        m = max(-lo, hi)
        lo, hi = -m, m
    if hi <= lo:
        hi = lo + 1.0
    return [lo, hi]


def quantity_values(arrs: dict[str, np.ndarray], quantity: str) -> np.ndarray:
    """The per-particle values a colour quantity is drawn from (active particles only)."""
    a = arrs["active"].astype(bool)
    mode = color_modes.get(quantity)
    values = arrs[mode.array][a].astype(np.float64)
    return np.hypot(values[:, 0], values[:, 1]) if mode.magnitude else values


# ----------------------------------------------------------------------------- VTK
VTK_VERTEX = 1


def _b64_array(a: np.ndarray) -> str:
    """VTK XML inline binary: a UInt32 byte count and the little-endian data, each base64."""
    raw = np.ascontiguousarray(a).astype(a.dtype.newbyteorder("<")).tobytes()
    head = np.array([len(raw)], dtype="<u4").tobytes()
    return base64.b64encode(head).decode() + base64.b64encode(raw).decode()


_VTK_TYPES = {
    np.dtype("float32"): "Float32",
    np.dtype("float64"): "Float64",
    np.dtype("int32"): "Int32",
    np.dtype("uint8"): "UInt8",
    np.dtype("int64"): "Int64",
}


def _data_array(name: str, a: np.ndarray, ncomp: int = 1) -> str:
    return (
        f'<DataArray type="{_VTK_TYPES[a.dtype]}" Name="{name}" '
        f'NumberOfComponents="{ncomp}" format="binary">{_b64_array(a)}</DataArray>'
    )


def vtu_text(snap: Snapshot) -> str:
    """An UnstructuredGrid of the snapshot's active particles (all phases; `phase` numbers them
    in the scene's order)."""
    pts, vel, pid = [], [], []
    keys = ("pressure", "plastic_strain", "volume_fraction", "saturation", "mass", "volume")
    scalars = {k: [] for k in keys if all(k in a for a in snap.phases.values())}
    for i, ph in enumerate(snap.meta["phases"]):
        arrs = snap.phases[ph["name"]]
        a = arrs["active"].astype(bool)
        pts.append(arrs["x"][a])
        vel.append(arrs["v"][a])
        pid.append(np.full(int(a.sum()), i, dtype=np.int32))
        for k in scalars:
            scalars[k].append(arrs[k][a])
    x = np.concatenate(pts) if pts else np.zeros((0, 2), np.float32)
    n = len(x)
    p3 = np.zeros((n, 3), np.float32)
    p3[:, :2] = x
    v3 = np.zeros((n, 3), np.float32)
    v3[:, :2] = np.concatenate(vel) if vel else 0.0
    point_data = [
        _data_array("velocity", v3.ravel(), 3),
        _data_array("speed", np.hypot(v3[:, 0], v3[:, 1]).astype(np.float32)),
        _data_array("phase", np.concatenate(pid) if pid else np.zeros(0, np.int32)),
    ]
    point_data += [_data_array(k, np.concatenate(v).astype(np.float32)) for k, v in scalars.items()]
    names = ";".join(ph["name"] for ph in snap.meta["phases"])
    return "\n".join(
        [
            '<?xml version="1.0"?>',
            '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
            'header_type="UInt32">',
            "<UnstructuredGrid>",
            f"<FieldData>{_data_array('TIME', np.array([snap.time], np.float64))}</FieldData>",
            f'<Piece NumberOfPoints="{n}" NumberOfCells="{n}">',
            '<PointData Scalars="pressure" Vectors="velocity">',
            *point_data,
            "</PointData>",
            f"<Points>{_data_array('Points', p3.ravel(), 3)}</Points>",
            "<Cells>",
            _data_array("connectivity", np.arange(n, dtype=np.int32)),
            _data_array("offsets", np.arange(1, n + 1, dtype=np.int32)),
            _data_array("types", np.full(n, VTK_VERTEX, dtype=np.uint8)),
            "</Cells>",
            "</Piece>",
            "</UnstructuredGrid>",
            f"<!-- scene {xml_escape.escape(snap.meta['scene'])}, t = {snap.time!r}, "
            f"phases (phase = 0, 1, ...): {xml_escape.escape(names)} -->",
            "</VTKFile>",
            "",
        ]
    )


def write_vtu(snap: Snapshot, path: Path) -> Path:
    write_text(Path(path), vtu_text(snap))
    return Path(path)


class PvdWriter:
    """A ParaView collection of the .vtu files written so far, rewritten (atomically) after each,
    so that an interrupted run's collection opens with the frames it has."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.entries: list[tuple[float, str]] = []

    def add(self, time: float, vtu: Path) -> None:
        self.entries.append((float(time), Path(vtu).name))
        rows = [
            f'    <DataSet timestep="{t!r}" group="" part="0" file="{xml_escape.escape(f)}"/>'
            for t, f in self.entries
        ]
        write_text(
            self.path,
            "\n".join(
                [
                    '<?xml version="1.0"?>',
                    '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
                    "  <Collection>",
                    *rows,
                    "  </Collection>",
                    "</VTKFile>",
                    "",
                ]
            ),
        )


def read_vtu(path: Path) -> dict[str, np.ndarray]:
    """The point arrays of a .vtu written by vtu_text (and `Points`), for tests and scripts."""
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    types = {v: k for k, v in _VTK_TYPES.items()}
    out = {}
    for da in root.iter("DataArray"):
        text = (da.text or "").strip()
        head = np.frombuffer(base64.b64decode(text[:8]), dtype="<u4")[0]
        raw = base64.b64decode(text[8:])[:head]
        a = np.frombuffer(raw, dtype=types[da.get("type")].newbyteorder("<"))
        k = int(da.get("NumberOfComponents", "1"))
        out[da.get("Name")] = a.reshape(-1, k) if k > 1 else a
    return out

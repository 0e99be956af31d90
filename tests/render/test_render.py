"""Rendering, snapshots, video and comparisons, in-process.

The first tests draw made-up snapshots (no Taichi); the `test_engine_*` ones run short, small
scenes (a few seconds each, mostly kernel compilation)."""

from __future__ import annotations

import io
import json
import os
import signal

import numpy as np
import pytest

imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")

from sandbox import snapshots as snp  # noqa: E402
from sandbox.atomic import deferred_interrupts  # noqa: E402
from sandbox.progress import Progress  # noqa: E402
from sandbox.render import (  # noqa: E402
    GRID,
    OUTLINE_DARK,
    TEXT,
    VIEW_BG,
    Renderer,
    RenderOptions,
    colormap,
    fixed_tones,
    fmt_ticks,
    frame_size,
    map_colors,
    nice_ticks,
)
from sandbox.video import VideoWriter, probe, read_frames  # noqa: E402

WATER, SOLID = (52, 120, 219), (230, 126, 34)


def _block(x0, y0, x1, y1, d):
    xs, ys = np.meshgrid(np.arange(x0 + d / 2, x1, d), np.arange(y0 + d / 2, y1, d))
    return np.stack([xs.ravel(), ys.ravel()], axis=1).astype(np.float32)


def made_up_snapshot(time=0.25, pressure=None):
    """A 2 x 1 box: water in the left half's upper part, a fixed stone along the bottom."""
    d = 1.0 / 32
    meta = {
        "format": 1,
        "scene": "made_up",
        "end": 1.0,
        "output_every": 0.05,
        "domain": {"size": [2.0, 1.0], "cells": [32, 16], "h": 1 / 16},
        "boundaries": {"left": "slip", "right": "slip", "bottom": "no_slip", "top": "open"},
        "phases": [
            {
                "name": "stone",
                "model": "elastic",
                "fixed": True,
                "porosity": 0.4,
                "density": 2650.0,
                "color": list(SOLID),
                "spacing": d,
            },
            {
                "name": "water",
                "model": "fluid",
                "fixed": False,
                "porosity": 0.0,
                "density": 1000.0,
                "color": list(WATER),
                "spacing": d,
            },
        ],
        "ranges": {
            "pressure": [0.0, 1.0],
            "speed": [0.0, 1.0],
            "volume_fraction": [0.0, 1.0],
            "saturation": [0.0, 2.0],
            "plastic_strain": [0.0, 1.0],
        },
        "render": {},
        "index": 0,
        "time": time,
        "step": 10,
        "settings": {
            "scheme": "svf_node",
            "anti_locking": "none",
            "mu": [4.0],
            "volume_constraint": True,
        },
    }
    snap = snp.Snapshot(meta=meta)
    for name, x in (
        ("stone", _block(0.0, 0.0, 2.0, 0.25, d)),
        ("water", _block(0.25, 0.5, 1.0, 0.875, d)),
    ):
        n = len(x)
        p = (
            np.zeros(n, np.float32)
            if pressure is None or name == "stone"
            else np.linspace(0.0, 1.0, n).astype(np.float32)
        )
        snap.phases[name] = {
            "x": x,
            "v": np.zeros((n, 2), np.float32),
            "pressure": p,
            "plastic_strain": np.zeros(n, np.float32),
            "volume_fraction": np.ones(n, np.float32),
            "saturation": np.ones(n, np.float32),
            "mass": np.ones(n, np.float32),
            "active": np.ones(n, np.uint8),
        }
    return snap


def pixels_of(renderer, x):
    px, py = renderer._pixels(np.asarray(x))
    return py, px


# ----------------------------------------------------------------------------- drawing
def test_frame_size_phase_colours_and_fixed_hatching():
    snap = made_up_snapshot()
    r = Renderer(snap.meta, RenderOptions(size=(770, 390)))
    img = r.draw(snap)
    assert img.shape == (384, 768, 3) and img.dtype == np.uint8  # multiples of 16
    assert frame_size((770, 390)) == (768, 384)
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 10  # not blank
    water = img[pixels_of(r, snap.phases["water"]["x"])]
    assert (water == WATER).all(axis=1).all()
    stone = img[pixels_of(r, snap.phases["stone"]["x"])]
    light, dark = fixed_tones(SOLID, field_mode=False)
    is_tone = (stone == light).all(axis=1) | (stone == dark).all(axis=1)
    assert is_tone.all()
    assert 0.1 < (stone == dark).all(axis=1).mean() < 0.6  # hatched, distinctly
    assert not (img == WATER).all(axis=2)[:, : r.view[0]].any()  # nothing left of the box
    again = r.draw(snap)
    assert np.array_equal(img, again)  # deterministic


def test_colour_by_field_uses_the_fixed_scale_and_draws_a_colour_bar():
    snap = made_up_snapshot(pressure=True)
    r = Renderer(snap.meta, RenderOptions(color_by="pressure", size=(768, 384)))
    img = r.draw(snap)
    lut = colormap("viridis")
    water = img[pixels_of(r, snap.phases["water"]["x"])]
    # the lowest and highest pressure get the ends of the colour map (drawn in order, so the
    # last particle's own pixel keeps its colour)
    assert (water[-1] == lut[255]).all()
    x0, y0, x1, y1 = r.legend_rect
    bar = img[y0:y1, x0:x1].reshape(-1, 3)
    for c in (lut[0], lut[128], lut[255]):
        assert (bar == c).all(axis=1).any()
    # a fixed phase is grey (no field on it) in a field colouring
    stone = img[pixels_of(r, snap.phases["stone"]["x"])]
    light, _ = fixed_tones(SOLID, field_mode=True)
    assert (stone == light).all(axis=1).mean() > 0.4


def water_in_the_stone(pressure=0.5):
    """made_up_snapshot with its water reaching down through the stone (filling its pores) over
    x 0.25 to 1.5, at one pressure everywhere; the stone beyond x 1.5 dry."""
    snap = made_up_snapshot()
    x = _block(0.25, 0.0, 1.5, 0.875, 1.0 / 32)
    n = len(x)
    w = snap.phases["water"]
    for k, v in list(w.items()):
        w[k] = x if k == "x" else np.zeros((n, 2), v.dtype) if v.ndim == 2 else np.ones(n, v.dtype)
    w["pressure"] = np.full(n, pressure, np.float32)
    return snap


def region(renderer, img, x0, y0, x1, y1):
    """The pixels of the box (x0, y0) to (x1, y1) in scene coordinates, (N, 3)."""
    (px0, px1), (py1, py0) = (v for v in renderer._pixels(np.array([[x0, y0], [x1, y1]])))
    return img[py0:py1, px0:px1].reshape(-1, 3)


@pytest.mark.parametrize("color_by", ["pressure", "phase"])
def test_a_stone_shows_under_the_water_that_fills_it(color_by):
    snap = water_in_the_stone()
    r = Renderer(snap.meta, RenderOptions(color_by=color_by, size=(768, 384)))
    img = r.draw(snap)
    water = map_colors(np.array([0.5]), r.lo, r.hi, r.lut)[0] if r.field else np.array(WATER)
    free = region(r, img, 0.3, 0.35, 1.45, 0.8)  # the water above the stone
    assert (free == water).all(axis=1).all()
    # the same water, at the same pressure, inside the stone: hatched, distinctly
    wet = region(r, img, 0.3, 0.03, 1.45, 0.22)
    hatched = ~(wet == water).all(axis=1)
    assert 0.05 < hatched.mean() < 0.4, hatched.mean()
    # the hatch changes the covering colour by half the way to white or black: still its hue
    assert (np.abs(wet[hatched].astype(int) - water).max(axis=1) > 40).all()
    # and the stone's outline runs along its top edge, under the water too
    _, py = r._pixels(np.array([[0.0, 0.25]]))
    px0, px1 = r._pixels(np.array([[0.3, 0.0], [1.45, 0.0]]))[0]
    edge = img[py[0] - 8 : py[0] + 3, px0:px1]  # (the squares reach over it by a few pixels)
    assert (edge == OUTLINE_DARK).all(axis=2).any(axis=0).mean() > 0.95
    # the dry stone beyond the water keeps its own hatching, nothing over it
    dry = region(r, img, 1.6, 0.03, 1.95, 0.22)
    light, dark = fixed_tones(SOLID, field_mode=r.field)
    assert ((dry == light).all(axis=1) | (dry == dark).all(axis=1)).all()
    # without the stone the water inside it is plain water
    snap.phases["stone"]["active"][:] = 0
    alone = region(r, r.draw(snap), 0.3, 0.03, 1.45, 0.22)
    assert (alone == water).all(axis=1).all()


@pytest.mark.parametrize(
    "lo, hi, labels",
    [
        (0.0, 0.75, ["0", "0.2", "0.4", "0.6"]),  # filter_stone's rho g h0
        (0.0, 1000.0 * 9.81 * 2.0, ["0", "5000", "10000", "15000"]),  # dam_break's rho g H
        (0.0, 2.0, ["0", "0.5", "1.0", "1.5", "2.0"]),
        (-1.0, 1.0, ["-1.0", "-0.5", "0", "0.5", "1.0"]),
        (0.0, 12.3, ["0", "2.5", "5.0", "7.5", "10.0"]),
        (0.0, 2.5e5, ["0", "5e4", "1e5", "1.5e5", "2e5", "2.5e5"]),
        (0.0, 1e-4, ["0", "2e-5", "4e-5", "6e-5", "8e-5", "1e-4"]),
    ],
)
def test_colour_bar_ticks_are_round_numbers(lo, hi, labels):
    ticks, step = nice_ticks(lo, hi)
    assert fmt_ticks(ticks, step) == labels


def test_ticks_are_multiples_of_1_2_2_5_or_5_times_a_power_of_ten():
    rng = np.random.default_rng(3)
    for _ in range(500):
        span = float(10.0 ** rng.uniform(-6, 6))
        lo = float(rng.choice([0.0, -1.0, 1.0]) * rng.uniform(0.0, 5.0) * span)
        hi = lo + span
        ticks, step = nice_ticks(lo, hi)
        mant = step / 10.0 ** np.floor(np.log10(step) + 1e-9)
        assert min(abs(mant - m) for m in (1.0, 2.0, 2.5, 5.0)) < 1e-9, (lo, hi, step)
        assert (
            2 <= len(ticks) <= 6 and lo - 1e-9 * step <= ticks[0] and ticks[-1] <= hi + 1e-9 * step
        )
        k = np.array(ticks) / step
        assert np.allclose(k, np.round(k), rtol=0, atol=1e-6), (lo, hi, ticks)


def test_the_colour_bar_marks_its_round_ticks():
    snap = made_up_snapshot(pressure=True)
    snap.meta["ranges"]["pressure"] = [0.0, 0.75]
    r = Renderer(snap.meta, RenderOptions(color_by="pressure", size=(768, 384)))
    assert r.legend_side == "right"
    img = r.draw(snap)
    x0, y0, x1, y1 = r.legend_rect
    lut = set(map(tuple, r.lut.tolist()))
    bar = [y for y in range(y0, y1) if tuple(img[y, x0].tolist()) in lut]
    marks = [y for y in bar if (img[y, x0 + r.bar_w] == TEXT).all()]
    # 0, 0.2, 0.4 and 0.6 at their heights on a bar from 0 (its bottom) to 0.75 (its top)
    length = bar[-1] - bar[0]
    assert len(marks) == 4
    assert np.allclose(
        [(bar[-1] - m) / length * 0.75 for m in marks[::-1]], [0, 0.2, 0.4, 0.6], atol=0.01
    )


def test_grid_lines_show_where_there_are_no_particles():
    snap = made_up_snapshot()
    plain = Renderer(snap.meta, RenderOptions(size=(768, 384))).draw(snap)
    r = Renderer(snap.meta, RenderOptions(size=(768, 384), grid=True))
    gridded = r.draw(snap)
    x0, y0, x1, y1 = r.view
    assert not (plain[y0:y1, x0:x1] == GRID).all(axis=2).any()
    lines = (gridded[y0:y1, x0:x1] == GRID).all(axis=2)
    assert lines.any(axis=0).sum() >= 31 - 20  # vertical cell lines (some under particles)


def test_every_frame_says_the_time_and_settings():
    a = Renderer(made_up_snapshot().meta, RenderOptions()).draw(made_up_snapshot(time=0.25))
    b = Renderer(made_up_snapshot().meta, RenderOptions()).draw(made_up_snapshot(time=0.75))
    snap = made_up_snapshot()
    snap.meta["settings"] = dict(snap.meta["settings"], scheme="bangbang_node")
    c = Renderer(snap.meta, RenderOptions()).draw(snap)
    rows_time = np.nonzero((a != b).any(axis=(1, 2)))[0]
    rows_settings = np.nonzero((a != c).any(axis=(1, 2)))[0]
    assert rows_time.size and rows_time.max() < 30  # the header's time stamp
    assert rows_settings.size and rows_settings.min() > 384 - 30  # the footer's settings


def spread_water(sx, sy, volume=None):
    """made_up_snapshot with its water on a lattice sx d by sy d (d its seeded spacing) in the
    same box, each particle of `volume` (None: a snapshot without volumes, as written before
    them); and the points midway between four neighbours, where a gap would show."""
    snap = made_up_snapshot()
    d = snap.meta["phases"][1]["spacing"]
    xs, ys = np.meshgrid(
        np.arange(0.25 + sx * d / 2, 1.0, sx * d), np.arange(0.5 + sy * d / 2, 0.875, sy * d)
    )
    x = np.stack([xs.ravel(), ys.ravel()], axis=1).astype(np.float32)
    n = len(x)
    w = {k: np.ones(n, np.float32) for k in ("volume_fraction", "saturation", "mass")}
    w.update(
        x=x,
        v=np.zeros((n, 2), np.float32),
        pressure=np.zeros(n, np.float32),
        plastic_strain=np.zeros(n, np.float32),
        active=np.ones(n, np.uint8),
    )
    if volume is not None:
        w["volume"] = np.full(n, volume, np.float32)
    snap.phases["water"] = w
    mid = (xs[:-1, :-1] + sx * d / 2).ravel(), (ys[:-1, :-1] + sy * d / 2).ravel()
    return snap, np.stack(mid, axis=1), d


def test_a_spread_fluid_is_drawn_at_its_volume_without_gaps():
    """Pore water in a stone of porosity 0.4 holds 2.5 times its seeded volume: its particles
    stand sqrt(2.5) d apart (spread alike both ways) or, as in filter_stone, 2.5 d apart along
    the flow. Drawn at its seeded size (no volumes: an older snapshot) it shows the background
    between them; drawn at its volume, water everywhere."""
    r = Renderer(made_up_snapshot().meta, RenderOptions(size=(768, 384)))
    for sx, sy in ((2.5**0.5, 2.5**0.5), (1.0, 2.5)):
        old, mid, d = spread_water(sx, sy)
        new, _, _ = spread_water(sx, sy, volume=2.5 * d * d)
        gaps = r.draw(old)[pixels_of(r, mid)]
        assert (gaps == VIEW_BG).all(axis=1).mean() > 0.9, (sx, sy)
        img = r.draw(new)
        assert (img[pixels_of(r, mid)] == WATER).all(), (sx, sy)
        x0, x1, y0, y1 = 0.25 + d, 1.0 - d, 0.5 + d, 0.875 - d  # the block's inside
        (py0, py1), (px0, px1) = pixels_of(r, [[x0, y1], [x1, y0]])
        inside = img[py0:py1, px0:px1]
        assert (inside == WATER).all(axis=2).all(), (sx, sy)
        # and no larger than it needs: the drawn water ends within a seeded spacing of the
        # block's particles (a disc of twice the seeded size reaches 1.41 d past them)
        rows = np.nonzero((img[:, px0:px1] == WATER).all(axis=2).any(axis=1))[0]
        top_py = pixels_of(r, new.phases["water"]["x"])[0].min()
        assert top_py - rows.min() <= 1.42 * d * r.scale + 1, (sx, sy)


def test_a_body_at_its_seeded_volume_is_drawn_as_before():
    """At (or below: compressed) its seeded volume, or with a volume that is not a number, a
    phase is drawn exactly as from a snapshot without volumes (one stamp, the seeded size); a
    fixed phase keeps its seeded squares whatever its volume; and a porous phase's seeded
    volume is its grains' share, (1 - n) d^2."""
    snap = made_up_snapshot(pressure=True)
    d = snap.meta["phases"][1]["spacing"]
    for color_by in ("phase", "pressure"):
        r = Renderer(snap.meta, RenderOptions(color_by=color_by))
        before = r.draw(snap)
        for v in (1.0, 0.8, 1.0e-6, np.nan):
            for arrs in snap.phases.values():
                arrs["volume"] = np.full(len(arrs["x"]), v * d * d, np.float32)
            snap.phases["stone"]["volume"][:] = 5.0 * d * d
            assert np.array_equal(r.draw(snap), before), (color_by, v)
    from sandbox.render import SIZE_BINS, size_bins

    seeded = 0.6 * d * d
    assert list(size_bins(np.array([0.6, 0.59, 0.5, 1.0, 1.5, 100.0]) * d * d, seeded)) == [
        0,
        0,
        0,
        6,
        14,
        len(SIZE_BINS) - 1,
    ]  # J = 1, 1, 1, 1.67, 2.5, clamped
    assert SIZE_BINS[0] == 1.0 and SIZE_BINS[-1] == 2.0


# ----------------------------------------------------------------------------- files
def test_video_mp4_and_gif_frame_count_size_and_no_part_file(tmp_path):
    frames = [np.full((64, 96, 3), 40 * i, np.uint8) for i in range(5)]
    for name in ("v.mp4", "v.gif"):
        with VideoWriter(tmp_path / name, 10, (96, 64)) as w:
            for f in frames:
                w.write(f)
        n, secs, size = probe(tmp_path / name)
        assert (n, size) == (5, (96, 64)), name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.gif", "v.mp4"]
    back = read_frames(tmp_path / "v.mp4")
    assert len(back) == 5 and abs(int(back[3].mean()) - 120) < 4


def test_video_interrupted_mid_run_still_plays(tmp_path):
    path = tmp_path / "v.mp4"
    with pytest.raises(KeyboardInterrupt):
        with VideoWriter(path, 10, (64, 48)) as w:
            for i in range(3):
                w.write(np.full((48, 64, 3), 50 * i, np.uint8))
            raise KeyboardInterrupt
    assert imageio_ffmpeg.count_frames_and_secs(str(path))[0] == 3
    assert list(tmp_path.iterdir()) == [path]


def test_interrupt_during_a_write_waits_for_it():
    # Python's own Ctrl-C handler, whatever this process inherited (a job started in the
    # background of a shell inherits SIGINT ignored)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    hits = []
    try:
        with pytest.raises(KeyboardInterrupt):
            with deferred_interrupts():
                os.kill(os.getpid(), signal.SIGINT)
                hits.append("finished the write")
    finally:
        signal.signal(signal.SIGINT, previous)
    assert hits == ["finished the write"]


def test_snapshot_and_vtu_round_trip(tmp_path):
    snap = made_up_snapshot(pressure=True)
    path = snp.write(snap, tmp_path)
    assert path.name == "snap_00000.npz" and not list(tmp_path.glob("*.part"))
    back = snp.read(path)
    assert back.meta == json.loads(json.dumps(snap.meta))
    for name, arrs in snap.phases.items():
        for k, a in arrs.items():
            assert np.array_equal(back.phases[name][k], a) and back.phases[name][k].dtype == a.dtype
    vtu = snp.write_vtu(snap, tmp_path / "snap_00000.vtu")
    data = snp.read_vtu(vtu)
    n = sum(len(a["x"]) for a in snap.phases.values())
    assert data["Points"].shape == (n, 3) and data["velocity"].shape == (n, 3)
    assert np.array_equal(data["types"], np.ones(n, np.uint8))  # VTK_VERTEX
    assert np.array_equal(data["offsets"], np.arange(1, n + 1))
    assert np.array_equal(
        data["Points"][:, :2],
        np.concatenate([snap.phases["stone"]["x"], snap.phases["water"]["x"]]),
    )
    assert set(np.unique(data["phase"])) == {0, 1}
    assert np.allclose(data["pressure"][data["phase"] == 1], snap.phases["water"]["pressure"])
    pvd = snp.PvdWriter(tmp_path / "s.pvd")
    pvd.add(0.25, vtu)
    assert (
        'timestep="0.25"' in pvd.path.read_text()
        and 'file="snap_00000.vtu"' in pvd.path.read_text()
    )


def test_snapshots_carry_volumes_and_older_ones_still_read(tmp_path):
    old = made_up_snapshot()  # as written before volumes were kept
    back = snp.read(snp.write(old, tmp_path))
    assert "volume" not in back.phases["water"] and "x" in back.phases["water"]
    assert "volume" not in snp.read_vtu(snp.write_vtu(back, tmp_path / "old.vtu"))
    Renderer(back.meta, RenderOptions()).draw(back)
    new, _, d = spread_water(1.0, 2.5, volume=2.5 * (1.0 / 32) ** 2)
    new.phases["stone"]["volume"] = np.full(len(new.phases["stone"]["x"]), 0.6 * d * d, np.float32)
    new.meta["index"] = 1
    back = snp.read(snp.write(new, tmp_path))
    for name in ("stone", "water"):
        assert np.array_equal(back.phases[name]["volume"], new.phases[name]["volume"])
    data = snp.read_vtu(snp.write_vtu(back, tmp_path / "new.vtu"))
    assert np.allclose(data["volume"][data["phase"] == 1], 2.5 * d * d)


def test_volume_fractions_fill_the_box_and_add_up():
    h, nx, ny = 0.1, 10, 5
    x = _block(0.0, 0.0, 1.0, 0.5, h / 2).astype(float)
    vol = np.full(len(x), (h / 2) ** 2)

    def at(phis, pts):
        return snp.at_particles(phis, pts, "linear", h, 0.25)

    (phi,) = at(snp.nodal_fractions([x], [vol], [False], [False], h, nx, ny), x)
    assert np.allclose(phi, 1.0)  # walls included
    half = [x[x[:, 0] < 0.5], x[x[:, 0] >= 0.5]]
    a, b = at(
        snp.nodal_fractions(
            half, [vol[: len(half[0])], vol[: len(half[1])]], [False] * 2, [False] * 2, h, nx, ny
        ),
        np.concatenate(half),
    )
    assert np.allclose(a + b, 1.0)
    assert a[: len(half[0])].min() >= 0.5 - 1e-12
    # a pore fluid fills n of its mixture volume: over a porous phase of grain fraction 0.6
    # (porosity 0.4) it reads 0.4 and the two sum to 1
    st, wa = at(
        snp.nodal_fractions([x, x], [0.6 * vol, vol], [True, False], [False, True], h, nx, ny), x
    )
    assert np.allclose(st, 0.6) and np.allclose(wa, 0.4)


def test_progress_bar_on_a_terminal_one_line_off_it(monkeypatch):
    class Sim:
        time, steps = 0.0, 0

        class scenario:
            name = "demo"

            class time:
                end = 2.0

    clock = [0.0]
    monkeypatch.setattr("sandbox.progress.time.perf_counter", lambda: clock[0])
    for tty in (True, False):
        out = io.StringIO()
        clock[0] = 0.0
        # a compare variant's label has brackets: shown as they are, not read as markup
        p = Progress(stream=out, tty=tty, delay=3.0, label="demo [v=1]" if tty else None)
        for k in range(100):
            clock[0] = 0.1 * k
            Sim.time, Sim.steps = 0.02 * k, 10 * k
            p.step(Sim)
        p.close()
        text = out.getvalue()
        if tty:  # rich's bar, redrawn in place, and erased at the end
            assert text.count("\r") > 5 and "demo [v=1] " in text and "\u2501" in text
            assert "steps/s" in text and "left" in text and text.endswith("\x1b[2K")
        else:
            assert text.count("\n") == 1 and text.startswith("demo: t = ")
            assert "100 steps/s" in text and "about" in text


# ----------------------------------------------------------------------------- with the engine
def _phase_median(frame, renderer, x):
    return np.median(frame[pixels_of(renderer, x)].astype(float), axis=0)


def test_engine_video_frames_phase_colours_and_render_again(tmp_path):
    from sandbox.render import render_folder
    from sandbox.runner import Outputs, run
    from sandbox.scenario import load_scenario

    scn = load_scenario("porous_settling", ["time.end=0.06", "render.color_by=phase"])
    live, snaps = [], []
    res = run(
        scn,
        tmp_path / "o",
        outputs=Outputs(
            video=tmp_path / "o" / "v.mp4",
            on_frame=lambda f, s: (live.append(f.copy()), snaps.append(s)),
        ),
    )
    assert res.status == "ok"
    rows = (tmp_path / "o" / "history.csv").read_text().strip().count("\n")
    assert len(live) == rows == len(snp.list_snapshots(tmp_path / "o")) == 4
    n, _, size = probe(tmp_path / "o" / "v.mp4")
    assert n == 4 and size == (256, 512) == (live[0].shape[1], live[0].shape[0])
    assert res.summary["outputs"]["frames"] == 4
    decoded = read_frames(tmp_path / "o" / "v.mp4")
    r = Renderer(snaps[0].meta, RenderOptions(size=(256, 512)))
    for frame, snap in zip(decoded, snaps):
        assert frame.std() > 10  # not blank
        water = _phase_median(frame, r, snap.phases["water"]["x"])
        assert np.abs(water - WATER).max() < 25, water
        stone = _phase_median(frame, r, snap.phases["stone"]["x"])
        light, dark = fixed_tones(SOLID, field_mode=False)
        assert np.abs(stone - (2 * light.astype(float) + dark) / 3).max() < 30, stone
    # the same frames again from the snapshots, without simulating
    again = []
    info = render_folder(
        tmp_path / "o", tmp_path / "again.mp4", on_frame=lambda f, s: again.append(f.copy())
    )
    assert info["frames"] == 4
    assert all(np.array_equal(a, b) for a, b in zip(live, again)) and len(again) == 4
    redecoded = read_frames(tmp_path / "again.mp4")
    assert max(int(np.abs(a.astype(int) - b).max()) for a, b in zip(decoded, redecoded)) <= 2
    # ... and with other colours
    info = render_folder(
        tmp_path / "o", tmp_path / "sat.gif", color_by="saturation", size=(200, 400), fps=10
    )
    assert info["size"] == [208, 400] and probe(tmp_path / "sat.gif")[0] == 4
    assert not [p for p in tmp_path.rglob("*") if ".part" in p.name]


def test_engine_compare_one_labelled_panel_per_variant(tmp_path):
    from sandbox.compare import VARIANT_COLORS, parse_vary, run_compare

    vary = parse_vary(["interaction.scheme=bangbang_node,svf_node"])
    frames = []
    rec = run_compare(
        "drag_relaxation",
        vary,
        ["time.end=0.04", "domain.cells=[32,16]"],
        tmp_path / "cmp",
        video=tmp_path / "cmp.mp4",
        color_by="speed",
        quiet=True,
        on_frame=lambda f, t: frames.append((f.copy(), t)),
    )
    assert rec["status"] == "ok"
    assert [r["status"] for r in rec["variants"]] == ["ok", "ok"]
    info = rec["video"]
    assert [p["label"] for p in info["panels"]] == [
        "interaction.scheme=bangbang_node",
        "interaction.scheme=svf_node",
    ]
    n_snaps = len(snp.list_snapshots(tmp_path / "cmp" / rec["variants"][0]["dir"]))
    assert info["frames"] == len(frames) == n_snaps == 9
    assert probe(tmp_path / "cmp.mp4")[0] == 9
    W, H = info["size"]
    assert W % 16 == 0 and H % 16 == 0 and frames[0][0].shape == (H, W, 3)
    # one colour scale for both: the scene's, as `sandbox run` draws it; with "auto" the
    # largest speed of either variant
    both = [snp.list_snapshots(tmp_path / "cmp" / r["dir"]) for r in rec["variants"]]
    assert info["color_range"] == snp.read(both[0][0]).meta["ranges"]["speed"]
    from sandbox.compare import compose

    auto = compose(tmp_path / "cmp", tmp_path / "auto.mp4", color_range="auto")
    lo_hi = [snp.observed_range(p, "speed") for p in both]
    assert auto["color_range"] == [0.0, max(hi for _, hi in lo_hi)]
    last = frames[-1][0]
    lut = colormap("plasma")
    for i, p in enumerate(info["panels"]):
        x0, y0, x1, y1 = p["rect"]
        panel = last[y0:y1, x0:x1]
        title = panel[:24]
        assert (title == VARIANT_COLORS[i]).all(axis=2).sum() > 20  # labelled, in colour
        assert (
            np.isin(panel.reshape(-1, 3) @ [65536, 256, 1], lut.astype(int) @ [65536, 256, 1]).sum()
            > 500
        )  # particles in colour
    assert not np.array_equal(last[:, : W // 2][24:], last[:, W // 2 :][24:])  # they differ
    # the plot under the panels moves its cursor with the time
    top = info["panels"][0]["rect"][3]
    strip0, strip1 = frames[0][0][top:], last[top:]
    assert not np.array_equal(strip0, strip1)
    table = (tmp_path / "cmp" / "compare.csv").read_text().splitlines()
    assert table[0].startswith("variant,interaction.scheme,") and "E2_rel.alpha" in table[0]
    assert table[0].endswith("wall_s,steps,status") and len(table) == 3
    data = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    assert (
        data["variants"][1]["metrics"]["E2_rel.alpha"]
        < data["variants"][0]["metrics"]["E2_rel.alpha"]
    )  # SVF beats bang-bang


def test_engine_pressure_takes_the_scenes_scale_unless_auto(tmp_path):
    """Comparisons and renders colour pressure from 0 to rho g H of the deepest fluid (what
    `sandbox run` draws with), not from what the frames hold; `auto` asks for that."""
    from sandbox.compare import compose, parse_vary, run_compare
    from sandbox.render import render_folder

    rec = run_compare(
        "filter_stone",
        parse_vary(["anti_locking=false,true"]),
        ["domain.cells=[16,16]", "time.end=0.1"],
        tmp_path / "cmp",
        video=tmp_path / "cmp.mp4",
        color_by="pressure",
        quiet=True,
    )
    assert rec["status"] == "ok"
    rho_g_h = 1.0 * 1.0 * 0.75  # the water's density, |g|, its top above the stone's floor
    assert rec["video"]["color_range"] == [0.0, rho_g_h]
    dirs = [tmp_path / "cmp" / r["dir"] for r in rec["variants"]]
    seen = [snp.observed_range(snp.list_snapshots(d), "pressure") for d in dirs]
    auto = compose(tmp_path / "cmp", tmp_path / "auto.mp4", color_range="auto")
    assert auto["color_range"] == [0.0, max(hi for _, hi in seen)] != [0.0, rho_g_h]
    # one variant's folder drawn again: the same scale, or with auto its own observed one
    assert render_folder(dirs[0], tmp_path / "a.mp4")["color_range"] == [0.0, rho_g_h]
    again = render_folder(dirs[0], tmp_path / "b.mp4", color_range="auto")
    assert again["color_range"] == seen[0]
    # a range given is kept
    given = compose(tmp_path / "cmp", tmp_path / "c.mp4", color_range=(0.0, 0.6))
    assert given["color_range"] == [0.0, 0.6]

"""The fields a learner colours by are the engine's own: a snapshot's
volume_fraction and saturation come from the engine's nodal fields, and --phases chooses which
phases a picture draws, in which order."""

from __future__ import annotations

import numpy as np
import pytest

from sandbox import snapshots as snp
from sandbox.cli import main
from sandbox.render import VIEW_BG, Renderer, RenderOptions
from sandbox.scenario import load_scenario


def test_snapshot_fractions_are_the_engines_from_the_first_step_on():
    """permeameter at 8 x 16 cells: the stone starts full of water. Before the first step the
    snapshot computes the engine's rule itself, and it is the engine's own nodal phi of the
    first step (to round-off); later the particles read the engine's max_saturation."""
    from sandbox.engine import Simulation

    sim = Simulation(load_scenario("permeameter", ["domain.cells=[8,16]"]))
    static = snp.scene_meta(sim)
    s0 = snp.capture(sim, static, 0)
    parts = [sim.particles(i, fields=("x", "volume", "J")) for i in range(sim.nphase)]
    vols = [
        p["volume"] / p["J"] if i in sim.porous_ids else p["volume"] for i, p in enumerate(parts)
    ]
    mine = snp.engine_fractions(sim, [p["x"] for p in parts], vols)
    sim.advance(steps=1)
    for i in range(sim.nphase):
        assert np.allclose(mine[i], sim.nodal(i, ghosts=True)["phi"], rtol=0, atol=1e-9)
    # the pore rule: water in the stone fills its pores (0.4), not its whole volume
    w = s0.phases["water"]
    # below the top node row of the stone and above the outlet row (an open side: its nodes'
    # support goes on past the box, where no stone is, so they read the pores half empty)
    inside = (w["x"][:, 1] < 0.18) & (w["x"][:, 1] > sim.h)
    assert np.allclose(w["volume_fraction"][inside], 0.4, atol=1e-6)
    assert np.allclose(w["saturation"][inside], 1.0, atol=1e-6)
    sim.advance(until=0.5)
    s = snp.capture(sim, static, 1)
    engine = float(sim.saturation().max())
    shown = max(float(p["saturation"][p["active"].astype(bool)].max()) for p in s.phases.values())
    # interpolation never exceeds the nodes' largest value; measured 1.1027 against 1.1148
    # (1.1% below)
    assert engine * 0.98 <= shown <= engine + 1e-6


def test_filter_stone_picture_shows_what_max_saturation_says(tmp_path):
    """filter_stone at 16 x 16 cells to t = 1 (the stone wet through): the largest particle
    saturation of the last snapshot against the run's max_saturation (the engine's nodes)."""
    from sandbox.runner import Outputs, run

    scn = load_scenario("filter_stone", ["domain.cells=[16,16]", "time.end=1.0"])
    res = run(scn, tmp_path, keep_history=False, outputs=Outputs(snapshots=True))
    assert res.status == "ok", res.message
    last = snp.read(snp.list_snapshots(tmp_path)[-1])
    shown = max(
        float(p["saturation"][p["active"].astype(bool)].max()) for p in last.phases.values()
    )
    engine = res.metrics["max_saturation"]
    # the largest nodes sit on the open bottom, where the water leaves and no particle sits on
    # the node: measured 1.3092 against 1.3733 (4.7% below; 0.2% to 4% at other times)
    assert engine * 0.93 <= shown <= engine + 1e-5, (shown, engine)
    # the stone's water holds 1/n = 2.5 times its seeded volume, its rows 2.5 spacings apart:
    # drawn at its volume it is one field, no background between the rows (at its seeded size
    # 42% of this region was background)
    w = last.phases["water"]
    a = w["active"].astype(bool)
    low = w["x"][a, 1] < 0.15
    assert 2.2 < np.median(w["volume"][a][low]) / scn.spacing("water") ** 2 < 2.8  # 2.45
    r = Renderer(last.meta, RenderOptions(color_by="pressure", size=(512, 512), phases=("water",)))
    px, py = r._pixels(np.array([[0.02, 0.2], [0.98, 0.02]]))
    stone = r.draw(last)[py[0] : py[1], px[0] : px[1]]
    assert stone.size and not (stone == VIEW_BG).all(axis=2).any()
    # inside the full stone the water fills its pores: saturation about 1 (measured: median
    # 1.044, largest 1.089 at t = 1, as the front reaches the outlet; 1.004 and 1.06 at t = 2;
    # a water particle counted at its own volume showed 1.5 to 2 there)
    inner = []
    for name in ("stone", "water"):
        p = last.phases[name]
        y = p["x"][:, 1]
        inner.append(p["saturation"][p["active"].astype(bool) & (y > 0.07) & (y < 0.18)])
    inner = np.concatenate(inner)
    assert np.median(inner) == pytest.approx(1.0, abs=0.08) and inner.max() < 1.15


# ----------------------------------------------------------------------------- --phases
SOIL, WATER = (196, 160, 98), (52, 120, 219)


def saturated_column():
    """A moving porous soil column and its pore water in the same place, water drawn last."""
    d = 1.0 / 32
    xs, ys = np.meshgrid(np.arange(d / 2, 1.0, d), np.arange(d / 2, 0.5, d))
    x = np.stack([xs.ravel(), ys.ravel()], axis=1).astype(np.float32)
    meta = {
        "format": 1,
        "scene": "column",
        "end": 1.0,
        "output_every": 0.1,
        "domain": {"size": [1.0, 1.0], "cells": [16, 16], "h": 1 / 16},
        "boundaries": {"left": "slip", "right": "slip", "bottom": "no_slip", "top": "open"},
        "phases": [
            {
                "name": "soil",
                "model": "elastoplastic",
                "fixed": False,
                "porosity": 0.4,
                "density": 2.65,
                "color": list(SOIL),
                "spacing": d,
            },
            {
                "name": "water",
                "model": "fluid",
                "fixed": False,
                "porosity": 0.0,
                "density": 1.0,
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
        "time": 0.0,
        "step": 0,
        "settings": {},
    }
    snap = snp.Snapshot(meta=meta)
    n = len(x)
    for name, sat in (("soil", 0.9), ("water", 0.9)):
        snap.phases[name] = {
            "x": x,
            "v": np.zeros((n, 2), np.float32),
            "pressure": np.zeros(n, np.float32),
            "plastic_strain": np.zeros(n, np.float32),
            "volume_fraction": np.full(n, 0.5, np.float32),
            "saturation": np.full(n, sat, np.float32),
            "mass": np.ones(n, np.float32),
            "active": np.ones(n, np.uint8),
        }
    return snap


def test_phases_choose_what_is_drawn_and_on_top():
    snap = saturated_column()
    middle = np.array([[0.5, 0.25]])

    def colour(**kw):
        r = Renderer(snap.meta, RenderOptions(size=(256, 256), **kw))
        px, py = r._pixels(middle)
        return tuple(int(c) for c in r.draw(snap)[py[0], px[0]])

    assert colour() == WATER  # the sand behind its water
    # ... shows through it: a thin hatch over the water where the porous soil is
    r = Renderer(snap.meta, RenderOptions(size=(256, 256)))
    (px0, px1), (py1, py0) = r._pixels(np.array([[0.1, 0.05], [0.9, 0.45]]))
    inside = r.draw(snap)[py0:py1, px0:px1].reshape(-1, 3)
    assert 0.05 < (inside != WATER).any(axis=1).mean() < 0.4
    assert colour(phases=("water", "soil")) == SOIL  # the skeleton drawn over it
    assert colour(phases=("soil",)) == SOIL
    # the skeleton coloured by the saturation its pore water gives it
    r = Renderer(snap.meta, RenderOptions(size=(256, 256), color_by="saturation", phases=("soil",)))
    px, py = r._pixels(middle)
    assert tuple(r.draw(snap)[py[0], px[0]]) == tuple(r.lut[round(0.9 / 2.0 * 255)])
    with pytest.raises(ValueError, match="phases: expected distinct names"):
        Renderer(snap.meta, RenderOptions(phases=("sand",)))


def test_phases_flag_names_a_phase_of_the_scene(tmp_path, capsys):
    assert (
        main(["run", "filter_stone", "--phases", "water,sand", "--out", str(tmp_path / "o")]) == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["--phases: expected names of filter_stone's phases (stone, water), found 'sand'"]
    assert not (tmp_path / "o" / "summary.json").exists()


def test_a_runs_phases_are_kept_for_render_again():
    from sandbox.render import options_from_meta

    meta = saturated_column().meta
    assert options_from_meta(meta).phases is None
    meta["render"] = {"phases": ["water", "soil"]}
    assert options_from_meta(meta).phases == ("water", "soil")
    assert options_from_meta(meta, phases=("soil",)).phases == ("soil",)


def test_the_window_draws_the_phases_asked_for(tmp_path):
    from sandbox.play import Controller

    ctrl = Controller(
        load_scenario("filter_stone", ["domain.cells=[16,16]"]),
        size=(512, 512),
        out_dir=tmp_path,
        phases=("water", "stone"),
    )
    try:
        assert ctrl.renderer.order == [1, 0]  # the stone over its water
        # the live metric names its phase (pressure_scatter.<phase>), with no figure yet
        assert "pressure_scatter.water -" in ctrl.metric_text()
    finally:
        ctrl.close()


def test_render_again_with_phases_and_a_bad_name(tmp_path, capsys):
    folder = tmp_path / "run"
    (folder / snp.SNAP_DIR).mkdir(parents=True)
    snp.write(saturated_column(), folder / snp.SNAP_DIR)
    assert (
        main(["render", str(folder), "--phases", "water,soil", "--video", str(tmp_path / "a.gif")])
        == 0
    )
    from sandbox.video import read_frames

    frame = read_frames(tmp_path / "a.gif")[0]
    r = Renderer(saturated_column().meta, RenderOptions(size=(768, 384)))
    px, py = r._pixels(np.array([[0.5, 0.25]]))
    assert np.abs(frame[py[0], px[0]].astype(int) - SOIL).max() <= 12  # the soil on top
    capsys.readouterr()
    assert (
        main(["render", str(folder), "--phases", "sand", "--video", str(tmp_path / "b.gif")]) == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"{folder}: --phases: expected distinct names of this scene's phases "
        f"(soil, water), found sand"
    ]
    assert not (tmp_path / "b.gif").exists()


def test_render_still_draws_the_last_snapshot_as_a_png(tmp_path, capsys):
    from PIL import Image

    folder = tmp_path / "run"
    (folder / snp.SNAP_DIR).mkdir(parents=True)
    snap = saturated_column()
    snp.write(snap, folder / snp.SNAP_DIR)
    png = tmp_path / "still.png"
    assert main(["render", str(folder), "--still", str(png), "--size", "256x256"]) == 0
    assert capsys.readouterr().out.startswith(f"still: {png} (t = 0 s, 256x256, colour by phase)")
    shown = np.asarray(Image.open(png).convert("RGB"))
    drawn = Renderer(snap.meta, RenderOptions(size=(256, 256))).draw(snap)
    assert np.array_equal(shown, drawn)  # the frame itself, losslessly
    assert not (folder / "render.mp4").exists()  # no video asked for
    with pytest.raises(SystemExit) as stop:
        main(["render", str(folder), "--still", str(tmp_path / "still.jpg")])
    assert stop.value.code == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "--still: expected a file name ending in .png, found" in line

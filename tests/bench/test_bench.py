"""`sandbox bench`: no timed tests here. The quick bench runs and its JSON holds every row it
plans; its parts fail clearly; a scene compiles only the effects it uses."""

from __future__ import annotations

import json
import math

import pytest

from sandbox import bench
from sandbox.engine import Simulation
from tests.cli.test_cli import sandbox


def test_like_for_like_runs_the_same_scene_on_both_sides(tmp_path):
    """mpm88's scene run by our engine and by mpm88 agree in what each actually ran: particle
    count, grid, dt, shape function, transfer, update and precision (read from the Simulation
    and from the imported mpm88 module)."""
    from sandbox.engine import runtime

    try:
        row = bench.bench_like_for_like(600, "cpu", 0.01, 1, tmp_path)
    finally:
        runtime.ensure("cpu", "f64", fresh=True)
    ours, ref = row["ran"]["ours"], row["ran"]["mpm88"]
    assert ours["particles"] == ref["particles"] == row["particles"] == 576  # 30 x 30 grid
    assert ours["grid"] == ref["grid"] == [30, 30]
    assert ours["dt"] == pytest.approx(ref["dt"], rel=1e-6)
    assert ours["dt"] == pytest.approx(2e-4 * 128 / 30, rel=1e-6)
    for key in ("shape", "transfer", "update", "precision"):
        assert ours[key] == ref[key], key
    assert (ours["shape"], ours["transfer"], ours["update"], ours["precision"]) == (
        "quadratic",
        "apic",
        "usl",
        "f32",
    )
    assert row["ratio"] == pytest.approx(row["mpm88"]["ms_per_step"] / row["ms_per_step"])


def test_bench_only_names_an_unknown_group_and_its_near_match(tmp_path):
    res = sandbox(tmp_path, "bench", "--only", "like_for_lik")
    assert res.returncode == 2 and "did you mean 'like_for_like'" in res.stderr
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert "[Taichi]" not in res.stdout + res.stderr  # refused before Taichi starts


@pytest.mark.verification  # three sizes of both engines; the fast tier runs the row itself
def test_bench_only_runs_the_groups_asked(tmp_path):
    out = tmp_path / "bench"
    res = sandbox(
        tmp_path, "bench", "--quick", "--only", "like_for_like", "--out", out, timeout=900
    )
    assert res.returncode == 0, res.stderr[-2000:]
    rec = json.loads((out / "bench.json").read_text())
    assert {r["group"] for r in rec["rows"]} == {"like_for_like"}
    assert len(rec["rows"]) == len(bench.SIZES["quick"])
    names = [t["target"] for t in rec["targets"]]
    assert sum(n.startswith("like for like") for n in names) == len(bench.SIZES["quick"])
    assert "like_for_like" in res.stdout and "against mpm88's" in res.stdout


@pytest.mark.verification
def test_engine_quick_bench_writes_every_row(tmp_path):
    out = tmp_path / "bench"
    res = sandbox(tmp_path, "bench", "--quick", "--out", out, timeout=900)
    assert res.returncode == 0, res.stderr[-2000:]
    rec = json.loads((out / "bench.json").read_text())
    planned = [(r["group"], r["config"], r["precision"]) for r in bench.plan(quick=True)]
    got = [(r["group"], r["config"], r["precision"]) for r in rec["rows"]]
    assert got == planned
    drawn = [r for r in rec["rows"] if r["group"] == "render"]
    assert [r["particles"] for r in drawn] == [2048, 12800]
    assert all(r["frames"] >= 3 and r["ms_per_frame"] > 0 for r in drawn)
    (live,) = [r for r in rec["rows"] if r["group"] == "play"]
    assert live["frames"] == bench.PLAY_COUNTS["frames"][1] and live["particles"] == 2048
    assert all(live[k] > 0 for k in ("ms_per_frame", "ms_reset_and_frame", "ms_png"))
    for r in rec["rows"]:
        if r["group"] in ("render", "play"):
            continue
        assert r["particles"] > 0 and r["steps_per_block"] >= 3
        assert math.isfinite(r["mps"]) and r["mps"] > 0 and r["first_step_s"] > 0
        assert r["ns_per_particle_step"] == pytest.approx(1e3 / r["mps"], rel=1e-9)
    # the same particle counts for ours and mpm88 where they are compared
    dam = next(r for r in rec["rows"] if r["group"] == "dam_break")
    ref = next(r for r in rec["rows"] if r["size"] == "dam_break")
    assert ref["particles"] == dam["particles"]
    single = next(r for r in rec["rows"] if r["group"] == "fluid")
    assert not any(
        e.startswith(("interaction", "volume_fractions", "anti_locking")) for e in single["effects"]
    )
    assert {"cold", "warm"} <= set(rec["first_step"])
    assert all(rec["first_step"][k]["wall_s"] > 0 for k in ("cold", "warm"))
    names = [t["target"] for t in rec["targets"]]
    assert any("mpm88" in n for n in names) and any("warm start" in n for n in names)
    assert any("svf_node" in n for n in names) and any(
        "cost per particle-substep," in n for n in names
    )
    assert "M p-s/s" in res.stdout and "targets:" in res.stdout


def test_the_window_row_measures_frames_resets_and_pngs():
    """bench_play on a tiny two-phase scene: every figure it reports measured and positive (how
    large is the bench's to say, not this test's), over the frames and resets asked."""
    from sandbox.scenario import scenario_from_dict
    from tests.play.test_play import PAIR

    res = bench.bench_play(scenario_from_dict(PAIR), frames=3, resets=2, arch="cpu")
    assert res["frames"] == len(res["ms_per_frame_blocks"]) == 3
    assert res["resets"] == len(res["ms_reset_blocks"]) == 2 and res["particles"] > 0
    for k in ("first_frame_s", "ms_per_frame", "ms_reset_and_frame", "ms_png"):
        assert math.isfinite(res[k]) and res[k] > 0, k
    assert "play" in bench.GROUPS
    assert [r["group"] for r in bench.plan(quick=True)].count("play") == 1


def test_mpm88_from_the_installed_package_is_resized(tmp_path):
    """The shipped example, at another count: its grid scaled to keep its particles per cell,
    its dt with the cell; it runs headless and stays finite."""
    import numpy as np
    import taichi as ti

    from sandbox.engine import runtime

    runtime.ensure("cpu", "f32", fresh=True)
    try:
        mod, grid, dt = bench.mpm88_module(2048, tmp_path)
        assert mod.x.shape == (2048,) and grid == 64 and mod.n_grid == 64
        assert dt == pytest.approx(4e-4) and mod.dt == pytest.approx(4e-4)
        for _ in range(20):
            mod.substep()
        ti.sync()
        x = mod.x.to_numpy()
        assert np.isfinite(x).all() and (x > 0).all() and (x < 1).all()
    finally:
        runtime.ensure("cpu", "f64", fresh=True)


def test_a_changed_mpm88_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setattr(bench, "mpm88_source", lambda: "import taichi as ti\n")
    with pytest.raises(bench.BenchError, match="expected 'ti.init"):
        bench.mpm88_module(1000, tmp_path)


def test_bench_rejects_bad_flags(tmp_path):
    res = sandbox(tmp_path, "bench", "--threads", "0")
    assert res.returncode == 2 and "--threads" in res.stderr and "Traceback" not in res.stderr
    res = sandbox(tmp_path, "bench", "--arch", "abacus")
    assert res.returncode == 2 and "--arch" in res.stderr


def test_targets_compare_like_with_like():
    rows = [
        {
            "group": "fluid",
            "config": "anti_locking=off",
            "precision": "f32",
            "size": n,
            "mps": mps,
            "ns_per_particle_step": 1e3 / mps,
        }
        for n, mps in ((10, 10.0), (100, 20.0), (1000, 22.0))
    ] + [
        {
            "group": "mpm88",
            "config": "mpm88",
            "precision": "f32",
            "size": n,
            "mps": 11.0,
            "ns_per_particle_step": 1e3 / 11.0,
        }
        for n in (10, 100, 1000)
    ]
    t = {x["target"]: x for x in bench.targets(rows, (10, 100, 1000), None)}
    assert t["fluid f32 / mpm88 f32 at 10 particles"]["met"] is False  # 10 / 11
    assert t["fluid f32 / mpm88 f32 at 1000 particles"]["measured"] == pytest.approx(2.0)
    assert t["fluid f32: cost per particle-substep, 100 to 1000"]["measured"] == pytest.approx(1.1)
    assert t["fluid f32: cost per particle-substep, 100 to 1000"]["met"] is True
    assert t["fluid f32: cost at 10 over the larger sizes' best"]["measured"] == pytest.approx(2.2)
    assert t["fluid f32: cost at 10 over the larger sizes' best"]["met"] is False


def test_a_scene_compiles_only_the_effects_it_uses(make_scenario):
    """One elastic phase without gravity: no gravity term, no return mapping, no interaction,
    no volume fractions, no anti-locking. Gravity and a plastic phase add theirs."""
    plain = Simulation(make_scenario(gravity=[0.0, 0.0]))
    plain.advance(steps=2)
    eff = plain.compiled_effects
    assert "gravity" not in eff and "return_mapping" not in eff
    assert not any(e.startswith(("interaction", "volume_fractions", "anti_locking")) for e in eff)
    soil = make_scenario(
        phases=[
            {
                "name": "block",
                "material": {
                    "model": "elastoplastic",
                    "density": 1000.0,
                    "bulk_modulus": 1.0e6,
                    "shear_modulus": 1.0e6,
                    "friction_angle": 30.0,
                },
                "bodies": [{"shape": "box", "min": [0.375, 0.0], "max": [0.625, 0.25]}],
            }
        ]
    )
    eff = Simulation(soil).compiled_effects
    assert "gravity" in eff and "return_mapping" in eff


# --- the page: docs/bench.md from a bench.json ------------------------------------------------
def _synthetic_record(quick: bool = False) -> dict:
    """A bench.json as run_bench writes it, every planned row given made-up figures."""
    sizes = bench.SIZES["quick" if quick else "full"]
    rows = []
    for i, row in enumerate(bench.plan(quick)):
        n = row["size"] if isinstance(row["size"], int) else 2048
        if row["group"] == "play":
            res = {
                "particles": n,
                "frames": row["frames_asked"],
                "resets": row["resets_asked"],
                "frame": [768, 384],
                "first_frame_s": 3.21987,
                "ms_per_frame": 41.2345,
                "ms_per_frame_blocks": [40.111, 41.2345, 47.9],
                "ms_reset_and_frame": 52.6789,
                "ms_reset_blocks": [52.6789],
                "ms_png": 6.54321,
                "spread": 0.19,
            }
        elif row["group"] == "render":
            res = {
                "particles": n,
                "frames": 31,
                "frame": [768, 384],
                "color_by": "speed",
                "ms_per_frame": 4.8765 + i,
                "ms_per_frame_blocks": [4.1234, 4.8765, 9.9],
                "spread": 1.2,
            }
        else:
            mps = 10.0 + i + 0.123456
            res = {
                "particles": n,
                "cells": [125, 125],
                "mps": mps,
                "ns_per_particle_step": 1e3 / mps,
                "ms_per_step": n / mps / 1e3,
                "first_step_s": 0.456789,
                "spread": 0.0712,
                "dt": 1.23456e-4,
                "dt_limit": "cfl",
                "ms_per_sim_second": n / mps / 1e3 / 1.23456e-4,
            }
            if row["group"] == "like_for_like":
                res.update(mpm88={"ms_per_step": res["ms_per_step"] * 0.8123}, ratio=0.8123)
        rows.append(bench.measured_row(row, res))
    startup = {
        "cold": {"wall_s": 2.7412, "import_s": 0.5, "in_process_s": 2.0},
        "warm": {"wall_s": 1.0312, "import_s": 0.5, "in_process_s": 0.6},
    }
    return {
        "quick": quick,
        "arch": "cpu",
        "sizes": list(sizes),
        "only": list(bench.GROUPS),
        "threads": 2,
        "opt_level": "default",
        "machine": {
            "platform": "Linux-test",
            "processor": "Example CPU 9000",
            "cores": 2,
            "cpus": 2,
            "python": "3.12",
            "taichi": "1.7.0",
        },
        "rows": rows,
        "first_step": startup,
        "play_first_frame": {"status": "ok", "seconds": 2.9712},
        "peak_rss_mb": 960.0,
        "wall_s": 271.4,
        "targets": bench.targets(rows, sizes, startup),
        "session": {
            "date": "2026-12-20 20:00 UTC",
            "commit": "abc123 + uncommitted changes",
            "machine": "Linux-test, x86_64, 2 cores, Python 3.12",
            "scope": "every row, full size",
            "runs": len(rows),
            "wall_s": 271.4,
        },
        "command": "sandbox bench --write docs/bench.md",
    }


def test_the_page_holds_every_row_and_target_formatted():
    rec = _synthetic_record()
    text = bench.page(rec, "output/bench/bench.json")
    for key in (
        "2026-12-20 20:00 UTC",
        "abc123 + uncommitted changes",
        "Linux-test",
        "`sandbox bench --write docs/bench.md`",
        "Taichi 1.7.0",
        "processor Example CPU 9000, 2 cores, 2 threads",
    ):
        assert key in text, key
    for r in rec["rows"]:
        assert f"| {r['group']} | {r['config']} |" in text or (
            r["group"] in ("render", "play") and f"| {r['config']} |" in text
        ), r["config"]
    for t in rec["targets"]:
        line = next(ln for ln in text.splitlines() if ln.startswith(f"| {t['target']} |"))
        assert f"| {t['measured']} | {t['goal']} | {'met' if t['met'] else '**missed**'} |" in line
    assert any(not t["met"] for t in rec["targets"]) and any(t["met"] for t in rec["targets"])
    # the like-for-like rows: ours and mpm88's ms and the ratio, as the bench measured them
    like = [r for r in rec["rows"] if r["group"] == "like_for_like"]
    assert len(like) == 3
    for r in like:
        assert (
            f"| {r['particles']:,} (125 x 125) | {r['ms_per_step']:.3g} | "
            f"{r['mpm88']['ms_per_step']:.3g} | 0.81 |"
        ) in text
    # numbers rounded, not raw floats; the start-up, play's first frame and drawing a frame
    assert "10.123456" not in text and "| 10.12 |" in text
    assert "cold kernel cache 2.74 s" in text and "warm 1.03 s" in text
    assert "first frame of `sandbox play`: 2.97 s" in text
    assert "| dam_break at 12,800 particles | domain.cells=[160,100] | 12,800 | 768x384 |" in text
    # the window's frame, a reset and its frame, and the live view's PNG
    live = text[text.index("## The window and the live view") :].split("\n## ")[0]
    assert (
        "| dam_break as shipped | 2,048 | 768x384 | 20 | 41.23 | 40.11 to 47.90 | 3.22 | 10 "
        "| 52.68 | 6.54 |"
    ) in live
    assert "## Throughput by size" in text and "| 1,000,000 |" in text
    assert "## Stiff drag" in text and "## Targets" in text


def test_page_from_renders_a_bench_json_again(tmp_path):
    src = tmp_path / "bench.json"
    src.write_text(json.dumps(_synthetic_record(quick=True)))
    out = tmp_path / "docs" / "bench.md"
    res = sandbox(tmp_path, "bench", "--page-from", src, "--write", out)
    assert res.returncode == 0, res.stderr
    text = out.read_text()
    assert text == bench.page(json.loads(src.read_text()), str(src))
    assert "| like_for_like |" in text and "[Taichi]" not in res.stdout + res.stderr


@pytest.mark.parametrize(
    "content, expected",
    [
        (None, "expected a bench.json that can be read"),
        ("{not json", "not JSON"),
        ("[1, 2]", "'rows' is a list"),
        ('{"rows": [{"group": "fluid", "config": "x", "precision": "f32"}]}', "lacks the key"),
    ],
)
def test_a_bad_page_from_is_one_line_naming_the_file(tmp_path, content, expected):
    src = tmp_path / "mine.json"
    if content is not None:
        src.write_text(content)
    res = sandbox(tmp_path, "bench", "--page-from", src, "--write", tmp_path / "p.md")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and str(src) in lines[0] and expected in lines[0], res.stderr
    assert not (tmp_path / "p.md").exists()

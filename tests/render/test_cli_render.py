"""`sandbox run --video`, `sandbox render` and `sandbox compare` as a user meets them: real
subprocesses, real exit codes, real files (see test_cli.py). Bad input is refused before
Taichi starts; the `test_engine_*` tests run short, small scenes."""

from __future__ import annotations

import json
import signal

import numpy as np
import pytest

from tests.cli.test_cli import (
    EXIT_INTERRUPTED,
    assert_bad_input,
    assert_no_taichi,
    interrupt_when,
    part_files,
    sandbox,
    sandbox_many,
)

imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")

SMALL_DRAG = ("--set", "time.end=0.03", "--set", "domain.cells=[32,16]")


def frames_of(path) -> int:
    return imageio_ffmpeg.count_frames_and_secs(str(path))[0]


def all_part_files(folder):
    return [p for p in folder.rglob("*") if ".part" in p.name]


def test_bad_render_compare_and_video_flags(tmp_path):
    (tmp_path / "empty").mkdir()
    cases = [
        (("compare", "drag_relaxation", "--vary", "interaction.scheme"), "found no '='"),
        (
            ("compare", "drag_relaxation", "--vary", "interaction.scheme=svf_node"),
            "expected at least two values",
        ),
        (
            ("compare", "drag_relaxation", "--vary", "interaction.schem=bangbang_node,svf_node"),
            "--vary interaction.schem=bangbang_node: unknown key (did you mean 'scheme'?)",
        ),
        (
            ("compare", "drag_relaxation", "--vary", "interaction.scheme=svf_node,svf_nod"),
            "--vary interaction.scheme=svf_nod: expected one of none,",
        ),
        (("compare", "drag_relaxation"), "expected at least one --vary"),
        (("run", "free_fall", "--video", "out.avi"), "expected a file name ending in .mp4 or .gif"),
        (("run", "free_fall", "--size", "640by480"), "expected WIDTHxHEIGHT"),
        (("run", "free_fall", "--range", "5,1"), "expected LO,HI with LO < HI"),
        (("run", "free_fall", "--range", "auto"), "expected LO,HI with LO < HI"),
        (
            ("compare", "drag_relaxation", "--vary", "anti_locking=false,true", "--range", "0,x"),
            "expected LO,HI with LO < HI (such as 0,2e4), or auto (the range over the snapshots)",
        ),
        (("render", str(tmp_path / "empty"), "--range", "automatic"), "or auto"),
        (("render", "nowhere"), "nowhere: expected a run's output folder, found nothing"),
        (("render", str(tmp_path / "empty")), "no snapshots"),
    ]
    results = sandbox_many(tmp_path, *[args for args, _ in cases])
    for (args, expected), res in zip(cases, results):
        (line,) = assert_bad_input(res)
        assert expected in line, (args, line)
        assert_no_taichi(res)


def test_engine_run_video_vtk_and_render_again(tmp_path):
    out = tmp_path / "o"
    res = sandbox(
        tmp_path,
        "run",
        "drag_relaxation",
        *SMALL_DRAG,
        "--out",
        out,
        "--video",
        "v.mp4",
        "--vtk",
        "--fps",
        "12",
        "--size",
        "480x240",
        "--grid",
    )
    assert res.returncode == 0, res.stderr
    s = json.loads((out / "summary.json").read_text())
    n = len(list((out / "snapshots").glob("snap_*.npz")))
    assert n == 7 == s["outputs"]["snapshots"] == s["outputs"]["frames"]
    assert frames_of(tmp_path / "v.mp4") == n
    assert s["outputs"]["size"] == [480, 240] and s["outputs"]["grid_lines"] is True
    assert "video: v.mp4 (7 frames, 480x240 at 12 fps" in res.stdout
    assert len(list((out / "vtk").glob("snap_*.vtu"))) == n
    pvd = (out / "vtk" / "drag_relaxation.pvd").read_text()
    assert pvd.count("<DataSet ") == n
    assert part_files(out) == [] and all_part_files(tmp_path) == []

    # again from the snapshots: with the run's own options the same frames, then other colours
    same, other = sandbox_many(
        tmp_path,
        ("render", out, "--video", "same.mp4"),
        (
            "render",
            out,
            "--video",
            "speed.gif",
            "--color-by",
            "speed",
            "--size",
            "300x150",
            "--fps",
            "5",
            "--no-grid",
        ),
    )
    assert same.returncode == 0, same.stderr
    assert other.returncode == 0, other.stderr
    assert_no_taichi(same)
    from sandbox.video import probe, read_frames

    assert probe(tmp_path / "same.mp4")[::2] == (n, (480, 240))
    a, b = read_frames(tmp_path / "v.mp4"), read_frames(tmp_path / "same.mp4")
    assert max(int(np.abs(x.astype(int) - y).max()) for x, y in zip(a, b)) <= 2
    assert probe(tmp_path / "speed.gif")[::2] == (n, (304, 144))
    assert "colour by speed" in other.stdout


@pytest.mark.parametrize("signum", [signal.SIGINT], ids=["SIGINT"])
def test_engine_interrupted_run_leaves_a_playable_video(tmp_path, signum):
    out = tmp_path / "out"
    snaps = out / "snapshots"
    # frames 0 and 1 have gone to the encoder once the third snapshot exists
    proc, stderr = interrupt_when(
        tmp_path,
        lambda: snaps.is_dir() and len(list(snaps.glob("snap_*.npz"))) >= 3,
        "3 snapshots",
        signum,
        "run",
        "hydrostatic_column",
        "--set",
        "time.end=1000",
        "--set",
        "time.output_every=0.01",
        "--out",
        out,
        "--video",
        out / "v.mp4",
        "--quiet",
    )
    assert proc.returncode == EXIT_INTERRUPTED, (proc.returncode, stderr)
    assert "Traceback" not in stderr, stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted"
    frames = frames_of(out / "v.mp4")
    assert frames >= 2 and frames == s["outputs"]["frames"]
    assert all_part_files(tmp_path) == []


def test_engine_compare_prints_the_table_and_writes_the_video(tmp_path):
    res = sandbox(
        tmp_path,
        "compare",
        "drag_relaxation",
        "--vary",
        "interaction.scheme=bangbang_node,svf_node",
        *SMALL_DRAG,
        "--out",
        "cmp",
        "--video",
        "cmp.mp4",
        "--quiet",
    )
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("variant"))
    assert "E2_rel.alpha" in lines[head] and "wall_s" in lines[head]
    assert lines[head + 1].startswith("interaction.scheme=bangbang_node")
    assert lines[head + 2].startswith("interaction.scheme=svf_node")
    assert "2 panels" in res.stdout
    assert frames_of(tmp_path / "cmp.mp4") == 7
    for d in ("interaction.scheme=bangbang_node", "interaction.scheme=svf_node"):
        assert json.loads((tmp_path / "cmp" / d / "summary.json").read_text())["status"] == "ok"
    # composed again from the snapshots, in other colours, without simulating
    again = sandbox(
        tmp_path,
        "render",
        "cmp",
        "--video",
        "again.mp4",
        "--color-by",
        "speed",
        "--size",
        "320x160",
    )
    assert again.returncode == 0, again.stderr
    assert_no_taichi(again)
    assert frames_of(tmp_path / "again.mp4") == 7
    assert all_part_files(tmp_path) == []

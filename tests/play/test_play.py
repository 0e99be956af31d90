"""`sandbox play`: the Controller driven by synthetic events (no window), each event's change of
state checked; the command without a display; and a real window under Xvfb where Xvfb is
installed (skipped, saying so, where it is not; failed where CI is set: tests/needs.py).

Tiny scenes (64 to 128 particles): what costs here is kernel compilation (each scheme, each
anti-locking method and each fresh Simulation compiles its own variants), so one two-phase and
one single-phase Controller serve most tests."""

from __future__ import annotations

import math
import re
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from sandbox import bench, play
from sandbox.model import COLOR_BY, SCHEMES
from sandbox.play import Controller, Event
from sandbox.scenario import scenario_from_dict
from sandbox.video import probe, read_frames
from tests.cli.test_cli import _env
from tests.needs import missing

PAIR = {
    "name": "play_pair",
    "description": "a disk of alpha crossing a strip of beta",
    "domain": {"size": [2.0, 1.0], "cells": [16, 8]},
    "time": {"end": 1.0, "output_every": 0.01},
    "gravity": [0.0, 0.0],
    "phases": [
        {
            "name": "beta",
            "material": {
                "model": "elastic",
                "density": 1.0,
                "bulk_modulus": 1e3,
                "shear_modulus": 1e3,
            },
            "bodies": [
                {
                    "shape": "box",
                    "min": [0.25, 0.375],
                    "max": [1.75, 0.625],
                    "velocity": [-0.1, 0.0],
                }
            ],
        },
        {
            "name": "alpha",
            "material": {
                "model": "elastic",
                "density": 2.0,
                "bulk_modulus": 1e3,
                "shear_modulus": 1e3,
            },
            "bodies": [
                {"shape": "circle", "center": [0.7, 0.5], "radius": 0.2, "velocity": [0.5, 0.0]}
            ],
        },
    ],
    "interaction": {"scheme": "svf_node", "drag": 4.0, "volume_constraint": True},
    "metrics": {"momentum": {}},
    "render": {"size": [320, 240], "color_by": "phase"},
}
# one elastic block; time.dt far above its stable step: it blows up within a few steps
BLOCK = {
    "name": "play_block",
    "description": "a block with too long a step",
    "domain": {"size": [1.0, 1.0], "cells": [8, 8]},
    "time": {"end": 1.0, "output_every": 0.05, "dt": 0.01},
    "gravity": [0.0, -9.81],
    "phases": [
        {
            "name": "block",
            "material": {
                "model": "elastic",
                "density": 1000.0,
                "bulk_modulus": 1e6,
                "shear_modulus": 1e6,
            },
            "bodies": [{"shape": "box", "min": [0.25, 0.25], "max": [0.75, 0.75]}],
        }
    ],
    "render": {"size": [320, 224]},
}
XVFB = shutil.which("Xvfb")


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """The two-phase Controller (every frame steps to the next output: no wall-time budget)."""
    ctrl = Controller(
        scenario_from_dict(PAIR), out_dir=tmp_path_factory.mktemp("play"), frame_budget_s=math.inf
    )
    yield ctrl
    ctrl.close()


@pytest.fixture(scope="module")
def block(tmp_path_factory):
    ctrl = Controller(
        scenario_from_dict(BLOCK), out_dir=tmp_path_factory.mktemp("block"), frame_budget_s=math.inf
    )
    yield ctrl
    ctrl.close()


def running(ctrl):
    if ctrl.paused:
        ctrl.handle_key(" ")
    assert not ctrl.paused


def band_text(ctrl) -> str:
    return "\n".join(t for t, _ in ctrl.hud_lines())


# --------------------------------------------------------------------------- switches
def test_scheme_keys_switch_the_scheme_without_restarting(pair):
    running(pair)
    pair.frame()
    sim, t, steps = pair.sim, pair.sim.time, pair.sim.steps
    assert t > 0
    for k, scheme in enumerate(SCHEMES, start=1):
        pair.handle(Event(key=str(k)))
        assert pair.sim is sim and sim.scheme == scheme
        assert (sim.time, sim.steps) == (t, steps)  # a switch never restarts the scene
    pair.handle_key("4")
    pair.frame()
    assert sim.scheme == "svf_node" and sim.time > t and sim.steps > steps
    assert "scheme svf_node" in band_text(pair) or "svf_node" in pair.message


def test_anti_locking_toggles_and_its_method_cycles(pair):
    sim = pair.sim
    assert sim.anti_locking == "none"
    pair.handle_key("a")
    assert sim.anti_locking == "auto"
    pair.handle_key("m")
    assert sim.al_method == "cell_average" and sim.anti_locking == "cell_average"
    pair.handle_key("m")
    assert sim.al_method == "jbar" and sim.anti_locking == "jbar"
    pair.frame()  # it runs with J-bar on
    pair.handle_key("a")
    assert sim.anti_locking == "none"
    pair.handle_key("m")
    assert sim.al_method == "smoothed" and sim.anti_locking == "none"
    assert "when turned on" in pair.message
    pair.handle_key("m")
    assert sim.al_method == "bbar" and sim.anti_locking == "none"
    pair.handle_key("m")
    assert sim.al_method == "auto" and sim.anti_locking == "none"


def test_volume_constraint_toggles(pair):
    sim = pair.sim
    on = sim.volume_constraint
    pair.handle_key("k")
    assert sim.volume_constraint is (not on)
    assert f"volume_constraint {'on' if not on else 'off'}" in band_text(pair)
    pair.handle_key("k")
    assert sim.volume_constraint is on


def test_mu_slider_is_log10_and_reaches_the_kernels(pair):
    sim = pair.sim
    assert pair.mu_lo <= math.log10(4.0) <= pair.mu_hi
    pair.set_slider("mu", 2.0)
    assert sim.mu_values == pytest.approx([100.0]) and sim.mu.to_numpy() == pytest.approx([100.0])
    pair.handle(Event(slider="mu", value=-1.5))
    assert sim.mu.to_numpy() == pytest.approx([10**-1.5])
    assert pair.mu_log == pytest.approx(-1.5)
    pair.handle_key("Up")  # a quarter decade
    assert sim.mu_values == pytest.approx([10**-1.25])
    pair.set_slider("mu", 99.0)  # clamped to the slider's span
    assert sim.mu_values == pytest.approx([10**pair.mu_hi])
    pair.set_slider("mu", math.log10(4.0))
    assert "mu 4" in band_text(pair)  # under the slider, in the frame too


def test_colour_key_cycles_every_mode(pair):
    first = pair.color_by
    seen = []
    for _ in COLOR_BY:
        pair.handle_key("c")
        seen.append(pair.color_by)
        assert pair.renderer.options.color_by == pair.color_by
    assert sorted(seen) == sorted(COLOR_BY) and pair.color_by == first
    pair.handle_key("c")
    img = pair.frame()
    assert f"colour {pair.color_by}" in band_text(pair)
    assert img.shape == (pair.size[1], pair.size[0], 3) and img.dtype == np.uint8


# --------------------------------------------------------------------------- time
def test_pause_stops_time_and_space_runs_on(pair):
    running(pair)
    pair.handle_key(" ")
    assert pair.paused
    t, steps = pair.sim.time, pair.sim.steps
    pair.frame(), pair.frame()
    assert (pair.sim.time, pair.sim.steps) == (t, steps)
    assert "paused" in band_text(pair)
    pair.handle_key(" ")
    pair.frame()
    every = pair.scenario.time.output_every
    assert pair.sim.time > t
    assert pair.sim.time / every == pytest.approx(round(pair.sim.time / every), abs=1e-9)


def test_single_step_takes_exactly_one_step(pair):
    running(pair)
    steps = pair.sim.steps
    pair.handle_key("n")  # pauses first
    assert pair.paused and pair.sim.steps == steps + 1
    pair.frame()
    assert pair.sim.steps == steps + 1
    pair.handle_key("n")
    assert pair.sim.steps == steps + 2


def test_screenshot_is_a_png_of_the_frame(pair):
    from PIL import Image

    shown = pair.frame()
    path = pair.screenshot()
    assert path.suffix == ".png" and path in pair.files
    with Image.open(path) as im:
        assert im.size == pair.size
        assert np.array_equal(np.asarray(im.convert("RGB")), shown)
    pair.handle_key("s")
    assert len([p for p in pair.files if p.suffix == ".png"]) == 2


def test_recording_writes_a_playable_video_of_the_frames(pair):
    running(pair)
    pair.handle_key("v")
    assert pair.recorder is not None
    shown = [pair.frame() for _ in range(4)]
    assert "REC 4 frames" in band_text(pair)
    pair.handle_key("v")
    path = pair.files[-1]
    assert path.suffix == ".mp4" and path.is_file() and pair.recorder is None
    frames, _, size = probe(path)
    assert frames == 4 and size == pair.size
    got = read_frames(path)
    assert np.abs(got[-1].astype(int) - shown[-1].astype(int)).mean() < 8  # H.264, lossy
    # a recording still running when the Controller closes is finished too
    pair.handle_key("v")
    pair.frame()
    files = pair.close()
    assert files[-1].suffix == ".mp4" and probe(files[-1])[0] == 1
    assert not list(path.parent.glob(".*.part*"))


def test_reset_returns_to_t0_keeping_the_switches(pair):
    running(pair)
    pair.handle_key("2")
    pair.frame()
    old = pair.sim
    pair.handle_key("r")
    sim = pair.sim
    assert sim is old and sim.time == 0.0 and sim.steps == 0  # reset in place
    assert sim.scheme == "bangbang_node"
    assert not pair.paused
    pair.frame()
    assert sim.time == pytest.approx(pair.scenario.time.output_every)


def test_metric_shows_live(pair):
    pair._metric_t = -math.inf
    assert re.search(r"momentum_drift [0-9]", pair.metric_text())


class FakeGUI:
    """ti.GUI's surface as run_window uses it, scripted: the keys pressed before each frame, the
    slider holding float32 as Taichi's does."""

    PRESS, EXIT = "press", "WMClose"

    def __init__(self, keys, slide=None):
        self.keys, self.slide = list(keys), dict(slide or {})
        self.images, self.running, self.closed, self.value = [], True, False, None

    def slider(self, text, lo, hi, step):
        gui = self

        class Widget:
            @property
            def value(self):
                return float(gui.value)

            @value.setter
            def value(self, v):
                gui.value = np.float32(v)

        return Widget()

    def get_events(self, kind):
        k = len(self.images)
        if k in self.slide:
            self.value = np.float32(self.slide[k])
        for key in self.keys[k] if k < len(self.keys) else []:
            yield type("E", (), {"key": key, "modifier": []})()

    def set_image(self, img):
        self.images.append(img)

    def show(self):
        pass

    def close(self):
        self.closed = True


def test_window_loop_hands_keys_and_the_slider_to_the_controller(pair):
    running(pair)
    pair.set_slider("mu", math.log10(4.0))
    pair.user.pop("drag")
    gui = FakeGUI([[], ["5"], [], ["Escape"]], slide={2: 1.0})
    shown = play.run_window(pair, gui=gui)
    assert shown == 3 and gui.closed and pair.quit
    assert gui.images[0].shape == (pair.size[0], pair.size[1], 3)  # x first, for ti.GUI
    assert pair.sim.scheme == "svf_particle" and pair.mu == pytest.approx([10.0])
    pair.quit = False
    # a slider left alone changes nothing (float32 rounding is not a move)
    pair.set_slider("mu", math.log10(4.0))
    pair.user.pop("drag")
    play.run_window(pair, gui=FakeGUI([[], [], []]), frames=3)
    assert "drag" not in pair.user and pair.mu == pytest.approx([4.0])


# --------------------------------------------------------------------------- one phase
def test_one_phase_says_so_and_changes_nothing(block):
    sim = block.sim
    for key in ("3", "k", "Up"):
        block.handle_key(key)
        assert "one phase" in block.message
    block.set_slider("mu", 2.0)
    assert sim.scheme == "none" and not sim.volume_constraint and block.mu == []
    assert "1-6 scheme" not in block._hint()


def test_unstable_run_pauses_with_the_message_and_reset_recovers(block):
    running(block)
    for _ in range(5):
        block.frame()  # no exception
        if block.unstable:
            break
    assert block.unstable and block.paused
    text = band_text(block)
    assert "UNSTABLE" in text and "phase 'block'" in text and "time.dt" in text
    steps = block.sim.steps
    block.handle_key(" "), block.handle_key("n")
    block.frame()
    assert block.paused and block.sim.steps == steps
    block.handle_key("r")
    assert block.unstable is None and block.sim.time == 0.0 and not block.paused


# --------------------------------------------------------------------------- the command
def test_no_display_is_one_line_and_exit_2_before_taichi(tmp_path):
    env = _env()
    env.pop("DISPLAY", None)
    code = (
        "import sys; from sandbox.cli import main; rc = main(['play', 'dam_break']); "
        "assert 'taichi' not in sys.modules, 'taichi imported'; sys.exit(rc)"
    )
    res = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and res.stdout == "" and "Traceback" not in res.stderr
    assert "no display" in lines[0] and "sandbox run" in lines[0] and "--video" in lines[0]
    assert "sandbox compare" in lines[0]
    # a DISPLAY that names no server: the same, one line
    env["DISPLAY"] = ":987"
    res = subprocess.run(
        [sys.executable, "-m", "sandbox", "play", "dam_break"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "DISPLAY=:987" in res.stderr and "sandbox run" in res.stderr


def test_first_frame_not_measured_without_display_or_xvfb(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setattr(play.shutil, "which", lambda name: None)
    res = play.time_to_first_frame()
    assert res["status"] == "not measured" and "Xvfb" in res["why"]
    # the bench passes it through, and refuses a malformed answer
    monkeypatch.setattr(play, "time_to_first_frame", lambda: res)
    assert bench.play_first_frame() == res
    monkeypatch.setattr(play, "time_to_first_frame", lambda: {"status": "ok"})
    assert bench.play_first_frame()["status"] == "not measured"
    monkeypatch.setattr(play, "time_to_first_frame", lambda: {"status": "ok", "seconds": 1.5})
    assert bench.play_first_frame()["seconds"] == 1.5


# --------------------------------------------------------------------------- a real window
@pytest.fixture(scope="module")
def xvfb():
    if XVFB is None:
        missing("Xvfb is not installed (apt-get install xvfb): no real window tested")
    with play.virtual_display() as display:
        yield display


def _scene_file(tmp_path):
    path = tmp_path / "play_pair.yaml"
    path.write_text(yaml.safe_dump(PAIR))
    return path


def recorded_window(tmp_path, xvfb, scene, out, *extra, timeout=120):
    """`sandbox play SCENE [EXTRA] --frames 3 --record` in a real window under Xvfb: it exits 0,
    shows its first frame and no traceback; the finished process."""
    res = subprocess.run(
        [sys.executable, "-m", "sandbox", "play", str(scene), *extra, "--frames", "3"]
        + ["--record", "--out", str(out)],
        cwd=tmp_path,
        env=dict(_env(), DISPLAY=xvfb),
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    assert play.FIRST_FRAME in res.stdout and "Traceback" not in res.stderr
    return res


def test_window_under_xvfb_shows_frames_records_and_quits(tmp_path, xvfb):
    scene, out = _scene_file(tmp_path), tmp_path / "out"
    env = dict(_env(), DISPLAY=xvfb)
    recorded_window(tmp_path, xvfb, scene, out)
    videos = list(out.glob("*.mp4"))
    assert len(videos) == 1 and probe(videos[0])[0] == 3
    # Ctrl-C in the terminal: exit 130, the video finished and playable
    proc = subprocess.Popen(
        [sys.executable, "-m", "sandbox", "play", str(scene), "--record", "--out", str(out)],
        cwd=tmp_path,
        env=env,
        text=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        for line in proc.stdout:
            if play.FIRST_FRAME in line:
                break
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=180)  # a hang guard, not a timing claim
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err[-2000:]
    videos = sorted(out.glob("*.mp4"))
    assert len(videos) == 2 and probe(videos[1])[0] >= 1
    assert not list(out.glob(".*.part*"))


def test_time_to_first_frame_under_xvfb(tmp_path, monkeypatch, xvfb):
    monkeypatch.setenv("DISPLAY", xvfb)
    res = play.time_to_first_frame(str(_scene_file(tmp_path)))
    # measured and positive (how long it takes is `sandbox bench`'s: docs/bench.md, Start-up)
    assert res["status"] == "ok" and res["seconds"] > 0 and res["display"] == "DISPLAY"


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        return next(int(ln.split()[1]) / 1024 for ln in f if ln.startswith("VmRSS"))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_fifty_resets_in_place_compile_nothing_and_keep_memory_flat(pair, monkeypatch):
    """A reset puts the scene back in place (Simulation.reset): the same Simulation in the same
    Taichi program, no kernel materialised (compiled or loaded from the cache) after the first
    reset's zeroing kernel, the frame after each reset the same steps as the first one, and the
    process does not grow over 50 resets (a new Simulation each time would compile its kernels
    again and grow by megabytes a reset). After a reset the scene runs as it ran the first
    time. What a reset and its next frame cost in time is `sandbox bench --only play`'s."""
    from taichi.lang import kernel_impl

    running(pair)
    pair.set_scheme("bangbang_node")
    sim, gen = pair.sim, pair.sim.generation
    pair.reset()  # the first reset compiles its zeroing kernel
    first = [
        pair.frame() is not None and sim.particles("alpha", fields=("x", "v")) for _ in range(3)
    ]
    made = []
    materialize = kernel_impl.Kernel.materialize

    def counting(self, key=None, args=None, arg_features=None):
        if key is None or key not in self.compiled_kernels:
            made.append(self.func.__name__)
        return materialize(self, key, args, arg_features)

    monkeypatch.setattr(kernel_impl.Kernel, "materialize", counting)
    pair.reset()
    pair.frame()
    one_frame = sim.steps
    assert one_frame > 0
    start, steps = _rss_mb(), []
    for _ in range(50):
        pair.reset()
        assert sim.steps == 0 and sim.time == 0.0
        pair.frame()
        steps.append(sim.steps)
    grew = _rss_mb() - start
    assert pair.sim is sim and sim.generation == gen and sim.scheme == "bangbang_node"
    assert made == []
    assert steps == [one_frame] * 50, steps
    assert grew < 8.0, grew
    pair.reset()
    again = [
        pair.frame() is not None and sim.particles("alpha", fields=("x", "v")) for _ in range(3)
    ]
    for a, b in zip(first, again):
        for k in ("x", "v"):
            np.testing.assert_allclose(b[k], a[k], rtol=1e-9, atol=1e-12)

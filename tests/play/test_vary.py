"""`sandbox play SCENE --vary KEY=A,B`: the Controller holding one Simulation a variant, driven
by synthetic events (no window): the variants step in lockstep, every switch reaches each, the
frame is one labelled panel a variant on one colour scale, a variant gone unstable stops alone;
a bad --vary is compare's one line, before Taichi starts; a real window under Xvfb.

Two tiny scenes (tests/play/test_play.py's PAIR and BLOCK), each Controller built once."""

from __future__ import annotations

import math
import re
import subprocess
import sys

import numpy as np
import pytest
import yaml

from sandbox import play
from sandbox.compare import VARIANT_COLORS, make_variants, parse_vary
from sandbox.play import Controller
from sandbox.video import probe
from tests.cli.test_cli import _env
from tests.play.test_play import BLOCK, PAIR, band_text, recorded_window, running, xvfb  # noqa: F401 (xvfb: a fixture)

# one fixed step, so that the two variants take the same steps: they differ in alpha's density
# (its wave speed, so the pressure's scale, differs too)
PAIR_VARY = ["phases.alpha.material.density=2.0,4.0"]
PAIR_SET = ["time.dt=0.0005"]
# three steps: two stable (one twice the other), one that blows up within a few steps
BLOCK_VARY = ["time.dt=0.0005,0.001,0.01"]


def _file(tmp_path, scene) -> str:
    path = tmp_path / f"{scene['name']}.yaml"
    path.write_text(yaml.safe_dump(scene))
    return str(path)


def _controller(tmp_path_factory, scene, vary, sets=()) -> Controller:
    tmp = tmp_path_factory.mktemp(scene["name"])
    variants = make_variants(_file(tmp, scene), parse_vary(vary), list(sets))
    return Controller(
        variants[0].scenario, out_dir=tmp / "out", frame_budget_s=math.inf, variants=variants
    )


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    ctrl = _controller(tmp_path_factory, PAIR, PAIR_VARY, PAIR_SET)
    yield ctrl
    ctrl.close()


@pytest.fixture(scope="module")
def three(tmp_path_factory):
    ctrl = _controller(tmp_path_factory, BLOCK, BLOCK_VARY)
    yield ctrl
    ctrl.close()


# --------------------------------------------------------------------------- lockstep
def test_two_variants_with_one_dt_step_in_lockstep(two):
    a, b = two.sims
    assert a is not b and [p.label for p in two.panels] == [
        "phases.alpha.material.density=2.0",
        "phases.alpha.material.density=4.0",
    ]
    assert a.scenario.phases[1].material.density == 2.0
    assert b.scenario.phases[1].material.density == 4.0
    running(two)
    every = two.scenario.time.output_every
    for k in range(1, 4):
        two.frame()
        assert a.time == pytest.approx(k * every, abs=1e-12)
        assert b.time == pytest.approx(a.time, abs=1e-12) and b.steps == a.steps
    assert a.steps == 3 * round(every / 0.0005)  # the fixed step: 20 a frame
    two.handle_key("n")  # one step each
    assert two.paused and a.steps == b.steps == 61 and a.time == pytest.approx(b.time)
    # they differ where the density does: the heavier disk is slower to be stopped
    va = a.particles("alpha", fields=("v",))["v"]
    vb = b.particles("alpha", fields=("v",))["v"]
    assert not np.allclose(va, vb)


def test_variants_with_their_own_dt_meet_at_every_frame_and_one_goes_unstable_alone(three):
    fine, coarse, bad = three.panels
    running(three)
    every = three.scenario.time.output_every
    for _ in range(6):
        three.frame()
        if bad.unstable:
            break
    assert bad.unstable and "time.dt" in bad.unstable
    assert not three.paused and three.unstable is None  # the others go on
    assert "1 of 3 unstable" in band_text(three)
    assert "time.dt=0.01: unstable" in three.message
    stopped = bad.sim.steps
    for _ in range(2):
        three.frame()
    t = fine.sim.time
    assert t / every == pytest.approx(round(t / every), abs=1e-9) and t > every
    assert coarse.sim.time == pytest.approx(t, abs=1e-12)
    assert fine.sim.steps == 2 * coarse.sim.steps == round(t / 0.0005)
    assert bad.sim.steps == stopped  # it stays where it stopped
    # its panel carries its message, in the error colour, over the picture
    img = three.frame()
    pw = three.panel_size[0]
    panel = img[three.band_h :, 2 * pw : 3 * pw]
    assert (np.abs(panel.astype(int) - play.ERROR).sum(axis=2) < 30).sum() > 20
    for other in (0, 1):
        rest = img[three.band_h :, other * pw : (other + 1) * pw]
        assert (np.abs(rest.astype(int) - play.ERROR).sum(axis=2) < 30).sum() == 0
    # one step: each running variant one step of its own dt, the stopped one none
    steps = [q.sim.steps for q in three.panels]
    three.handle_key("n")
    assert [q.sim.steps for q in three.panels] == [steps[0] + 1, steps[1] + 1, stopped]
    assert "one step each: 0.0005 dt = 0.0005 s, 0.001 dt = 0.001 s" in three.message
    # reset brings every one back
    three.handle_key("r")
    assert all(p.unstable is None and p.sim.time == 0.0 for p in three.panels)


def test_every_variant_unstable_stops_the_scene_as_a_single_one_does(tmp_path_factory):
    ctrl = _controller(tmp_path_factory, BLOCK, ["time.dt=0.01,0.02"])
    try:
        running(ctrl)
        for _ in range(8):
            ctrl.frame()
            if ctrl.unstable:
                break
        assert ctrl.unstable and ctrl.paused and all(p.unstable for p in ctrl.panels)
        assert "UNSTABLE" in band_text(ctrl)
        steps = [s.steps for s in ctrl.sims]
        ctrl.handle_key(" "), ctrl.handle_key("n")
        ctrl.frame()
        assert ctrl.paused and [s.steps for s in ctrl.sims] == steps
    finally:
        ctrl.close()


# --------------------------------------------------------------------------- switches
def test_every_switch_reaches_every_variant(two):
    a, b = two.sims
    running(two)
    two.frame()
    t = a.time
    two.handle_key("2")
    assert a.scheme == b.scheme == "bangbang_node"
    assert "scheme bangbang_node in all 2 panels" in two.message
    two.handle_key("a")
    assert a.anti_locking == b.anti_locking == "auto"
    two.handle_key("m")
    assert a.al_method == b.al_method == "cell_average"
    two.handle_key("a")
    assert a.anti_locking == b.anti_locking == "none"
    on = a.volume_constraint
    two.handle_key("k")
    assert a.volume_constraint is b.volume_constraint is (not on)
    two.handle_key("k")
    two.set_slider("mu", 1.0)
    assert a.mu_values == pytest.approx([10.0]) and b.mu_values == pytest.approx([10.0])
    two.handle_key("Up")
    assert a.mu_values == pytest.approx([10**1.25]) == b.mu_values
    two.handle_key("c")
    assert all(two.panel_renderer(p).options.color_by == two.color_by for p in two.panels)
    assert (a.time, b.time) == (t, t)  # no switch restarts a variant
    two.handle_key(" ")
    two.frame()
    assert two.paused and (a.time, b.time) == (t, t)  # pause holds both
    two.handle_key(" ")
    two.frame()
    assert a.time > t and b.time == pytest.approx(a.time, abs=1e-12)
    assert a.scheme == b.scheme == "bangbang_node"  # and each ran on with it
    two.handle_key("r")  # reset: both at t = 0, both keeping the switches
    assert (a.time, b.time, a.steps, b.steps) == (0.0, 0.0, 0, 0)
    assert a.scheme == b.scheme == "bangbang_node" and two.sims == [a, b]
    assert b.mu_values == pytest.approx([10**1.25])
    two.handle_key("4")
    two.set_slider("mu", math.log10(4.0))


def test_a_switch_of_the_varied_key_says_the_panels_now_agree(tmp_path_factory, two):
    two.handle_key("4")
    assert "agree" not in two.message  # density is not switched by a key
    # the message names the varied key a switch has set in every panel
    panels = two.panels
    saved = [p.changes for p in panels]
    try:
        for p, v in zip(panels, ("bangbang_node", "svf_node")):
            p.changes = (f"interaction.scheme={v}",)
        two.handle_key("4")
        assert "in all 2 panels (they now agree in interaction.scheme)" in two.message
    finally:
        for p, c in zip(panels, saved):
            p.changes = c


# --------------------------------------------------------------------------- the picture
def test_the_frame_is_one_labelled_panel_a_variant_on_one_colour_scale(two):
    from sandbox import snapshots

    two.set_color("pressure")
    running(two)
    img = two.frame()
    pw, ph = two.panel_size
    W, H = two.size
    assert img.shape == (H, W, 3) and W == 2 * pw and H == two.band_h + ph
    assert (pw, H) == (320, 240)  # the scene's size a panel: the row fits ROW_WIDTH
    spans = [p.static["ranges"]["pressure"] for p in two.panels]
    assert spans[0] != spans[1]  # the variants' own scales differ ...
    shared = (min(s[0] for s in spans), max(s[1] for s in spans))
    for i, p in enumerate(two.panels):
        rend = two.panel_renderer(p)
        assert (rend.lo, rend.hi) == pytest.approx(shared)  # ... they are drawn on one
        assert rend.options.title == p.label and rend.options.title_color == VARIANT_COLORS[i]
        got = img[two.band_h :, i * pw : (i + 1) * pw]
        # the panel is the variant's own picture, its label in its header
        np.testing.assert_array_equal(got, rend.draw(snapshots.capture(p.sim, p.static, 0)))
        head = got[: rend.header[3], : int(pw * 0.55)]
        np.testing.assert_array_equal(head, rend.base[: rend.header[3], : int(pw * 0.55)])
        ink = (np.abs(head.astype(int) - VARIANT_COLORS[i]).sum(axis=2) < 40).sum()
        assert ink > 20, ink
    # the band spans the row; the metric line names each variant's figure
    assert "[2.0] momentum_drift" in band_text(two) and "[4.0] momentum_drift" in band_text(two)
    two.set_color("phase")


def test_a_screenshot_is_the_whole_row(two):
    from PIL import Image

    shown = two.frame()
    path = two.screenshot()
    with Image.open(path) as im:
        assert im.size == two.size
        assert np.array_equal(np.asarray(im.convert("RGB")), shown)


def test_the_window_size_fits_the_row():
    scn = make_variants("dam_break", parse_vary(["anti_locking=false,true"]))[0].scenario
    W, H, pw = play.window_size(scn, None, 2)
    assert (W, pw) == (2 * pw, 768) and W <= play.ROW_WIDTH and H % 16 == 0
    W, H, pw = play.window_size(scn, None, 4)  # scaled down, as one
    assert W <= play.ROW_WIDTH and pw % 16 == 0 and pw < 768 and H < 480
    assert play.window_size(scn, (990, 400), 3) == (960, 400, 320)
    assert "160 pixels a panel" in play.size_problem(scn, (1000, 400), 8)


# --------------------------------------------------------------------------- the command
def _play(args, tmp_path, env=None, code=None):
    env = env or _env()
    code = code or (
        "import sys; from sandbox.cli import main; rc = main(sys.argv[1:]); "
        "assert 'taichi' not in sys.modules, 'taichi imported'; sys.exit(rc)"
    )
    return subprocess.run(
        [sys.executable, "-c", code, "play", *args],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )


@pytest.mark.parametrize(
    "vary, says",
    [
        ("anti_locking", "expected KEY=V1,V2[,...]"),
        ("anti_locking=true", "expected at least two values"),
        ("anti_locking=true,true", "expected different values"),
        ("=true,false", "expected a dotted key path"),
    ],
)
def test_a_bad_vary_is_one_line_and_exit_2_before_taichi(tmp_path, vary, says):
    env = _env()
    env.pop("DISPLAY", None)  # compare's line comes first, before the display's
    res = _play(["dam_break", "--vary", vary], tmp_path, env)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert lines[0].startswith(f"--vary {vary}: ") and says in lines[0]
    assert "Traceback" not in res.stderr and res.stdout == ""


def test_a_bad_value_or_size_is_one_line_and_exit_2_before_taichi(tmp_path):
    # a display that answers (the check stubbed): the values are checked next, as compare does
    code = (
        "import sys; import sandbox.play as p; p.display_problem = lambda env=None: None; "
        "from sandbox.cli import main; rc = main(sys.argv[1:]); "
        "assert 'taichi' not in sys.modules, 'taichi imported'; sys.exit(rc)"
    )
    res = _play(["dam_break", "--vary", "anti_locking=maybe,true"], tmp_path, code=code)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert "--vary anti_locking=maybe" in lines[0] and "expected" in lines[0]
    res = _play(
        ["dam_break", "--vary", "interaction.drag=1,2,3,4,5", "--size", "640x480"],
        tmp_path,
        code=code,
    )
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert lines[0].startswith("--size: ") and "5 panels" in lines[0]


def test_window_under_xvfb_with_two_variants(tmp_path, xvfb):  # noqa: F811
    scene, out = _file(tmp_path, PAIR), tmp_path / "out"
    res = recorded_window(
        tmp_path, xvfb, scene, out, "--vary", "interaction.drag=1,100", timeout=180
    )
    # each variant left where it was stepped to: within a step of the other (a frame that
    # compiles runs past the window's budget and is shown part-way, the one behind first)
    left = [ln for ln in res.stdout.splitlines() if "left at" in ln][0]
    t = [float(x) for x in re.findall(r"\[interaction\.drag=1(?:00)?\] t = ([0-9.e-]+),", left)]
    assert len(t) == 2 and min(t) > 0 and abs(t[0] - t[1]) < 1e-3, left
    videos = list(out.glob("*.mp4"))
    frames, _, size = probe(videos[0])
    assert len(videos) == 1 and frames == 3 and tuple(size) == (640, 240)

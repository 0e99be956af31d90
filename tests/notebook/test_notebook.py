"""sandbox.notebook: the live view's widgets driven by their values (no browser), each change
checked against the Controller's state; its frames the Controller's; the asyncio loop that
keeps the widgets live; without the extra, one line saying what to install. The lessons'
notebooks are executed in tests/lessons/test_lessons.py (run_notebook); a real browser opening
one, where Playwright and chromium are installed, at the end.

One tiny two-phase scene (tests/play/test_play.py's PAIR) and the unstable block serve every
test: each Controller compiles its scene's kernels once."""

from __future__ import annotations

import asyncio
import html
import importlib
import io
import math
import sys
import time

import numpy as np
import pytest

from tests.needs import missing, module

_NO_EXTRA = "the notebook extra is not installed: pip install -e '.[notebook]'"
module("IPython", _NO_EXTRA)
ipywidgets = module("ipywidgets", _NO_EXTRA)

from sandbox import notebook as nb  # noqa: E402
from sandbox.play import Controller, end_process  # noqa: E402
from sandbox.scenario import scenario_from_dict  # noqa: E402
from tests.play.test_play import BLOCK, PAIR  # noqa: E402


@pytest.fixture(scope="module")
def view(tmp_path_factory):
    ctrl = Controller(
        scenario_from_dict(PAIR), out_dir=tmp_path_factory.mktemp("live"), frame_budget_s=math.inf
    )
    v = nb.LiveView(ctrl)
    v.tick()
    yield v
    v.stop()


def shown(view) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(view.image.value)).convert("RGB"))


def test_the_image_is_the_controllers_frame(view):
    view.tick()
    assert view.image.format == "png"
    np.testing.assert_array_equal(shown(view), view.ctrl._cached[1])
    assert shown(view).shape == (view.ctrl.size[1], view.ctrl.size[0], 3)


def test_each_switch_reaches_the_controller_without_a_restart(view):
    """Paused, so that no switch's step variant is compiled here (test_play steps them)."""
    ctrl = view.ctrl
    sim = ctrl.sim
    view.pause.value = True
    view.tick()
    t = sim.time
    view.scheme.value = "bangbang_node"
    assert sim.scheme != "bangbang_node"  # queued: made before the next frame
    view.tick()
    assert sim.scheme == "bangbang_node"
    view.method.value = "jbar"
    view.tick()
    assert sim.al_method == "jbar" and sim.anti_locking == "none"
    view.anti_locking.value = True
    view.tick()
    assert sim.anti_locking == "jbar"
    view.method.value = "cell_average"
    view.tick()
    assert sim.anti_locking == "cell_average" and view.method.value == "cell_average"
    view.anti_locking.value = False
    view.volume_constraint.value = False
    view.tick()
    assert sim.anti_locking == "none" and not sim.volume_constraint
    view.mu.value = 10**1.5
    view.tick()
    assert ctrl.mu and all(m == pytest.approx(10**1.5) for m in ctrl.mu)
    assert "mu 31.6" in ctrl.message
    view.colour.value = "speed"
    view.tick()
    assert ctrl.color_by == "speed" and "colour speed" in "\n".join(
        text for text, _ in ctrl.hud_lines()
    )
    assert ctrl.sim is sim and sim.time == t and sim.steps > 0  # never restarted
    view.scheme.value, view.volume_constraint.value = "svf_node", True
    view.pause.value = False
    view.tick()
    assert sim.time > t and sim.scheme == "svf_node" and sim.volume_constraint


def test_a_key_in_the_controller_moves_the_widgets(view):
    ctrl = view.ctrl
    ctrl.handle_key(" ")
    ctrl.handle_key("2")  # scheme 2, as the window's key would
    ctrl.handle_key("Up")
    view.tick()
    assert view.scheme.value == ctrl.sim.scheme == "bangbang_node" and view.pause.value
    assert math.log10(view.mu.value) == pytest.approx(ctrl.mu_log, abs=1e-6)
    ctrl.handle_key("4")  # svf_node again
    ctrl.handle_key(" ")
    view.tick()
    assert view.scheme.value == "svf_node" and not view.pause.value


def test_pause_one_step_and_reset(view):
    ctrl = view.ctrl
    sim = ctrl.sim
    view.pause.value = True
    view.tick()
    t, steps = sim.time, sim.steps
    view.tick()
    assert ctrl.paused and sim.time == t and view.pause.description == "run"
    view.one_step.click()
    view.tick()
    assert sim.steps == steps + 1 and ctrl.paused
    scheme = sim.scheme
    view.reset.click()
    view.tick()
    assert ctrl.sim is sim and sim.time > 0 and sim.scheme == scheme  # reset in place, runs
    assert "reset: t = 0" in ctrl.message and not view.pause.value


def test_screenshot_and_record(view):
    from sandbox.video import probe

    ctrl = view.ctrl
    view.screenshot.click()
    view.tick()
    png = ctrl.files[-1]
    assert png.suffix == ".png" and png.stat().st_size > 1000
    view.record.value = True
    for _ in range(4):
        view.tick()
    assert ctrl.recorder is not None and view.record.description.startswith("stop")
    view.record.value = False
    view.tick()
    video = ctrl.files[-1]
    frames, _, size = probe(video)
    assert video.suffix == ".mp4" and frames >= 4 and tuple(size) == tuple(ctrl.size)
    assert str(video) in view.status.value


def test_an_unstable_run_pauses_with_the_engines_message(tmp_path):
    v = nb.LiveView(
        Controller(scenario_from_dict(BLOCK), out_dir=tmp_path, frame_budget_s=math.inf)
    )
    for _ in range(6):
        v.tick()
        if v.ctrl.unstable:
            break
    assert v.ctrl.unstable and v.ctrl.paused and v.pause.value
    assert "phase 'block'" in html.unescape(v.status.value) and "time.dt" in v.status.value
    v.pause.value = False  # running on is refused until reset
    v.tick()
    assert v.ctrl.paused and v.pause.value
    v.reset.click()
    v.tick()
    assert v.ctrl.unstable is None and "UNSTABLE" not in v.status.value
    v.stop()


def test_the_loop_makes_frames_and_takes_changes_on_the_event_loop(view):
    ctrl = view.ctrl
    view.pause.value = False

    async def main():
        view.start()
        await asyncio.sleep(0.3)
        view.colour.value = "phase"  # as the browser's widget sends it
        await asyncio.sleep(0.3)
        view.stopped = True
        await view.task

    before = view.frames
    asyncio.run(main())
    assert view.frames - before >= 3 and ctrl.color_by == "phase"
    view.stopped = False


def test_frame_rate_is_measured_over_the_frames_shown(view):
    """The rate counts the frames the view showed, each a tick with its PNG; how fast they
    come is `sandbox bench --only play`'s (docs/bench.md), not this test's."""
    view.pause.value = False
    view.tick()
    before, t = view.frames, view.ctrl.sim.time
    rate = view.frame_rate(seconds=0.5)
    assert rate["frames"] >= 2 and view.frames - before == rate["frames"]
    assert rate["fps"] == pytest.approx(rate["frames"] / rate["seconds"], rel=1e-9)
    assert rate["png_ms"] > 0 and rate["sim_time"] == view.ctrl.sim.time > t


def test_play_with_vary_steps_the_variants_side_by_side(tmp_path):
    """play(..., vary=...) as `sandbox play --vary`: one image, a panel a variant, each widget's
    change made in every variant, the variants at one time after each frame."""
    import yaml

    from sandbox.compare import CompareError

    scene = tmp_path / "play_pair.yaml"
    scene.write_text(yaml.safe_dump(PAIR))
    with pytest.raises(CompareError, match="^--vary interaction.drag=1: expected at least two"):
        nb.play(str(scene), vary="interaction.drag=1", start=False)
    v = nb.play(str(scene), vary="interaction.drag=1,100", out_dir=tmp_path, start=False)
    try:
        ctrl = v.ctrl
        a, b = ctrl.sims
        assert [p.label for p in ctrl.panels] == ["interaction.drag=1", "interaction.drag=100"]
        assert a.mu_values == pytest.approx([1.0]) and b.mu_values == pytest.approx([100.0])
        img = shown(v)
        assert img.shape == (ctrl.size[1], 2 * ctrl.panel_size[0], 3)
        np.testing.assert_array_equal(img, ctrl._cached[1])
        v.scheme.value = "bangbang_node"
        v.anti_locking.value = True
        v.tick()
        assert a.scheme == b.scheme == "bangbang_node"
        assert a.anti_locking == b.anti_locking != "none"
        assert a.time == pytest.approx(b.time, abs=1e-12) and a.time > 0
        v.mu.value = 10.0  # the slider: one mu, every variant
        v.tick()
        assert a.mu_values == pytest.approx([10.0]) == b.mu_values
        assert "in all 2 panels (they now agree in interaction.drag)" in ctrl.message
        v.reset.click()
        v.tick()
        assert a.time == pytest.approx(b.time, abs=1e-12) and ctrl.sims == [a, b]
    finally:
        v.stop()


def test_without_the_extra_one_line_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "ipywidgets", None)
    with pytest.raises(ImportError) as err:
        nb.play("dam_break")
    assert "\n" not in str(err.value) and "pip install -e '.[notebook]'" in str(err.value)
    monkeypatch.setitem(sys.modules, "IPython", None)
    monkeypatch.setitem(sys.modules, "IPython.display", None)
    monkeypatch.delitem(sys.modules, "sandbox.notebook")
    with pytest.raises(ImportError) as err:
        importlib.import_module("sandbox.notebook")
    assert "\n" not in str(err.value) and "pip install -e '.[notebook]'" in str(err.value)
    monkeypatch.undo()
    importlib.import_module("sandbox.notebook")


def test_a_lesson_notebook_without_widgets_lists_the_choices(monkeypatch, tmp_path):
    book = nb.LessonBook(1, quick=True, out=tmp_path)
    monkeypatch.setitem(sys.modules, "ipywidgets", None)
    shown_ = []
    monkeypatch.setattr(nb, "display", shown_.append)
    assert book.predict() is None and book.prediction is None
    text = shown_[0].data
    for k, choice in book.lesson.choices.items():
        assert f"- **{k})** {choice}" in text
    monkeypatch.undo()
    widget = book.predict()
    assert isinstance(widget, ipywidgets.RadioButtons) and book.prediction is None
    widget.value = "c"
    assert book.prediction == "c"


# --------------------------------------------------------------------------- a real browser
def _browser_problem() -> str | None:
    """None where JupyterLab, Playwright and chromium are all here, else which is missing."""
    import importlib.util
    import shutil

    if importlib.util.find_spec("playwright") is None:
        return "Playwright is not installed (pip install playwright; .ci/run installs it)"
    if importlib.util.find_spec("jupyterlab") is None:
        return "JupyterLab is not installed (pip install jupyterlab; .ci/run installs it)"
    if not (shutil.which("chromium") or shutil.which("chromium-browser")):
        return "chromium is not installed (apt-get install chromium; .ci/run installs it)"
    return None


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.verification  # a whole lesson's runs in JupyterLab (about a minute)
def test_a_lesson_notebook_in_a_real_browser(tmp_path):
    """JupyterLab serves lesson 1's notebook (written by `sandbox lesson 1 --notebook DIR
    --quick`); chromium, driven by Playwright, opens it, runs every cell as a learner would
    (Run All), and sees the video element of the comparison and a finding of lesson.json."""
    problem = _browser_problem()
    if problem:
        missing(problem)
    import json
    import shutil
    import subprocess
    import urllib.request

    from playwright.sync_api import sync_playwright

    from sandbox import cli

    out = tmp_path / "l1"
    assert cli.main(["lesson", "1", "--quick", "--notebook", str(tmp_path), "--out", str(out)]) == 0
    spec = tmp_path / "jupyter" / "kernels" / "python3"  # this Python, whatever else is
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(
        json.dumps(
            {
                "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
                "display_name": "Python 3",
                "language": "python",
            }
        )
    )
    port, token = _free_port(), "sandbox-test"
    env = dict(
        __import__("os").environ,
        JUPYTER_PATH=str(tmp_path / "jupyter"),
        JUPYTER_CONFIG_DIR=str(tmp_path / "config"),
        JUPYTER_RUNTIME_DIR=str(tmp_path / "runtime"),
    )
    server = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "jupyterlab",
            "--no-browser",
            f"--port={port}",
            "--ServerApp.ip=127.0.0.1",
            f"--IdentityProvider.token={token}",
            f"--ServerApp.root_dir={tmp_path}",
            "--LabApp.expose_app_in_browser=True",
            "--KernelManager.shutdown_wait_time=60",
            "--allow-root",
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + 90
        while True:
            try:
                urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2)
                break
            except OSError:
                assert server.poll() is None and time.time() < deadline, (
                    server.stderr.read().decode()[-2000:]
                    if server.poll() is not None
                    else "JupyterLab did not answer in 90 s"
                )
                time.sleep(0.5)
        exe = shutil.which("chromium") or shutil.which("chromium-browser")
        with sync_playwright() as pw:
            browser = pw.chromium.launch(
                executable_path=exe, args=["--no-sandbox", "--disable-gpu"]
            )
            page = browser.new_page()
            page.goto(f"{base}/lab/tree/01_two_phases.ipynb?token={token}")
            page.wait_for_selector(".jp-Notebook .jp-Cell", timeout=120_000)
            page.wait_for_function(
                "() => { const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;"
                " return w && w.sessionContext && w.sessionContext.session &&"
                " w.sessionContext.session.kernel &&"
                " w.sessionContext.session.kernel.status === 'idle'; }",
                timeout=120_000,
            )
            page.evaluate("window.jupyterapp.commands.execute('notebook:run-all-cells')")
            page.wait_for_selector(".jp-OutputArea video", timeout=600_000)
            src = page.eval_on_selector(".jp-OutputArea video source", "s => s.src")
            assert src.startswith("data:video/mp4;base64,"), src[:100]
            # the browser reads it as a video: its length is known once its data is loaded
            page.wait_for_function(
                "() => document.querySelector('.jp-OutputArea video').readyState >= 1",
                timeout=60_000,
            )
            page.wait_for_selector("text=The measurement supports", timeout=120_000)
            rec = json.loads((out / "lesson.json").read_text())
            text = " ".join(page.inner_text(".jp-Notebook").split())
            first = " ".join(rec["findings"][0]["text"].split()[:8])
            assert first in text, (first, text[-3000:])
            browser.close()
    finally:
        # the kernel shut down first, and given time to end by itself (Taichi writes its kernel
        # cache at exit under a lock file: a kernel killed then leaves the lock behind)
        try:
            for ses in json.loads(
                urllib.request.urlopen(f"{base}/api/sessions?token={token}", timeout=10).read()
            ):
                urllib.request.urlopen(
                    urllib.request.Request(
                        f"{base}/api/sessions/{ses['id']}?token={token}", method="DELETE"
                    ),
                    timeout=90,
                )
        except OSError:
            pass
        end_process(server, timeout=60)


@pytest.mark.verification  # a kernel of its own and the scene compiled there (about 10 s)
def test_the_live_view_runs_in_a_real_kernel_between_cells(tmp_path):
    """In a Jupyter kernel (nbclient, headless): play() shows the view and its task makes
    frames while another cell awaits; a widget's change and a reset are taken there."""
    import json

    import nbformat

    from tests.lessons.test_lessons import NO_NOTEBOOK, execute_notebook

    if NO_NOTEBOOK:
        missing(NO_NOTEBOOK)
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell(c)
        for c in [
            "import asyncio, json\nfrom sandbox.notebook import play\n"
            "from sandbox.scenario import scenario_from_dict\n"
            f"view = play(scenario_from_dict(json.loads({json.dumps(json.dumps(PAIR))})), "
            f"out_dir={str(tmp_path / 'out')!r})",
            "n0 = view.frames\nawait asyncio.sleep(2)\nview.colour.value = 'speed'\n"
            "await asyncio.sleep(0.5)\n"
            "print(json.dumps({'frames': view.frames - n0, 'colour': view.ctrl.color_by}))",
            "sim = view.ctrl.sim\nview.reset.click()\nawait asyncio.sleep(0.5)\n"
            "print(json.dumps({'same': view.ctrl.sim is sim, 'message': view.ctrl.message, "
            "'t': sim.time}))\nview.stop()",
        ]
    ]
    execute_notebook(nb, tmp_path, timeout=300)

    def printed(cell) -> dict:
        text = "".join(o.get("text", "") for o in cell.outputs if o["output_type"] == "stream")
        return json.loads(next(ln for ln in text.splitlines() if ln.startswith("{")))

    assert any(
        "application/vnd.jupyter.widget-view+json" in o.get("data", {}) for o in nb.cells[0].outputs
    )
    ran = printed(nb.cells[1])
    assert ran["frames"] >= 5 and ran["colour"] == "speed", ran
    reset = printed(nb.cells[2])
    assert reset["same"] and reset["message"].startswith("reset: t = 0") and reset["t"] > 0

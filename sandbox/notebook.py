"""The sandbox in Jupyter: the lessons as notebooks, and `play` where there is no X display.

    from sandbox.notebook import play
    view = play("filter_stone")        # the frames as the scene runs, with its controls
    view = play("filter_stone", vary="anti_locking=false,true")   # two variants side by side

`play` drives the same Controller as `sandbox play`'s window (sandbox/play.py): the same frames
(the heads-up band above the Renderer's picture, as `sandbox run --video` draws them) and every
switch the window has, as widgets: scheme, anti-locking and its method, the volume constraint,
mu (a log slider), the colour mode, pause, one step, reset (in place), screenshot and record.
With `vary` (as `sandbox play --vary`), the variants step in lockstep side by side in the one
image and every widget's change applies to each.
A widget's change is queued and handed to the Controller between two frames, as the window
hands it a key; so a switch never restarts the scene, and an unstable run pauses with the
engine's message in the band. The frames are made by an asyncio task on the kernel's own event
loop (no thread: Taichi is called from one thread only), which yields to the kernel between
frames so that the widgets stay live; `view.tick()` makes one frame by hand (the tests do).

`LessonBook` is what a lesson's notebook (sandbox/lesson_notebook.py) calls: the lesson loaded
from its own file and run through lesson.execute, its prediction from a choice widget, each run
with a progress bar, its video, plots, findings, explanation and next step shown inline.

This module needs Jupyter's packages (the notebook extra: pip install -e '.[notebook]'); without
IPython it stops at import with one line saying so, and `play` without ipywidgets likewise. A
lesson's notebook runs without ipywidgets too: its prediction is then a markdown list.
"""

from __future__ import annotations

import asyncio
import html
import io
import math
import re
import textwrap
import time
from collections import deque
from pathlib import Path

EXTRA = "pip install -e '.[notebook]'"


class NotebookExtraMissing(ImportError):
    pass


def _missing(what: str) -> NotebookExtraMissing:
    return NotebookExtraMissing(
        f"sandbox.notebook: {what} is not installed; install the "
        f"notebook extra: {EXTRA} (ipywidgets, ipykernel, nbclient)"
    )


try:
    from IPython.display import HTML, Image, Markdown, Video, display
except ImportError:
    raise _missing("IPython (Jupyter's kernel)") from None


def widgets_module():
    """ipywidgets, or None where it is not installed."""
    try:
        import ipywidgets
    except ImportError:
        return None
    return ipywidgets


# ----------------------------------------------------------------------------- progress
class ProgressBar:
    """runner.run's progress protocol (called at each output, `step` after each step, `close`
    at the end) as an HTML progress bar in the cell's output, redrawn at most every
    `refresh` seconds; it needs no widget library."""

    def __init__(self, label: str, refresh: float = 0.25):
        self.label, self.refresh = label, refresh
        self.last = -math.inf
        self.frac = 0.0
        self.t0 = time.perf_counter()
        self.handle = display(HTML(self._html(0.0, "starting")), display_id=True)

    def _html(self, frac: float, text: str, failed: bool = False) -> str:
        colour = "#b41e1e" if failed else "#2c7a2c"
        return (
            f'<div class="sandbox-progress"><code>{html.escape(self.label)}</code> '
            f'<progress value="{frac:.4f}" max="1" style="width:16em;accent-color:'
            f'{colour}"></progress> {html.escape(text)}</div>'
        )

    def __call__(self, sim) -> None:
        self.step(sim)

    def step(self, sim) -> None:
        now = time.perf_counter()
        if now - self.last < self.refresh:
            return
        self.last = now
        end = sim.scenario.time.end
        frac = self.frac = min(max(sim.time / end, 0.0), 1.0) if end > 0 else 1.0
        self.handle.update(
            HTML(self._html(frac, f"t {sim.time:.4g} / {end:g} s, {now - self.t0:.0f} s"))
        )

    def close(self, sim=None, status: str = "ok") -> None:
        wall = time.perf_counter() - self.t0
        sim_end = f"t {sim.time:.4g} s, " if sim is not None else ""
        self.handle.update(
            HTML(
                self._html(
                    1.0 if status == "ok" else self.frac,
                    f"ended: {sim_end}{wall:.1f} s",
                    failed=status != "ok",
                )
            )
        )


class _Lines(io.StringIO):
    """The lesson's printed report, kept; only its 'ran ...' and 'stopped:' lines are shown."""

    def write(self, text: str) -> int:
        for line in text.splitlines():
            if line.startswith(("  ran ", "stopped:", "interrupted")):
                print(line.strip())
        return super().write(text)


# ----------------------------------------------------------------------------- a lesson
class LessonBook:
    """One lesson in a notebook: `predict`, `run`, `show_videos`, `show_plots`,
    `show_findings`, `explain`, `next_step`, in that order (the cells of its notebook)."""

    def __init__(self, number: int, quick: bool = False, out=None, arch: str = "cpu"):
        from sandbox import lesson as L

        self.lesson = L.load_lesson(int(number))
        self.quick, self.arch = bool(quick), arch
        self.out = Path(out) if out is not None else L.default_out(self.lesson)
        self.result = None
        self.choice = None  # the prediction's widget, where ipywidgets is

    # --- predict
    def predict(self):
        """The choices as a widget (radio buttons, nothing chosen), or a markdown list."""
        w = widgets_module()
        choices = self.lesson.choices
        if w is None:
            display(
                Markdown(
                    "\n".join(f"- **{k})** {t}" for k, t in choices.items())
                    + "\n\n*(ipywidgets is not installed, so no buttons: note your "
                    "answer before the runs)*"
                )
            )
            return None
        self.choice = w.RadioButtons(
            options=[(f"{k}) {t}", k) for k, t in choices.items()],
            value=None,
            layout=w.Layout(width="auto"),
            style={"description_width": "initial"},
        )
        return self.choice

    @property
    def prediction(self) -> str | None:
        return None if self.choice is None else self.choice.value

    # --- run
    def run(self) -> None:
        """The lesson's runs (lesson.execute, as `sandbox lesson N` runs them), each with its
        bar; the outcome in `result`, the report and lesson.json in `out`."""
        from sandbox import lesson as L

        self.out.mkdir(parents=True, exist_ok=True)
        self.result = L.execute(
            self.lesson,
            quick=self.quick,
            no_input=True,
            out=self.out,
            arch=self.arch,
            stdout=_Lines(),
            prediction=self.prediction,
            bar=ProgressBar,
        )
        if self.result.status != "ok":
            print(
                f"lesson {self.lesson.number}: {self.result.status} (see {self.out}/"
                f"report.txt); the cells below have nothing to show"
            )

    def _ran(self) -> bool:
        if self.result is None or self.result.observation is None:
            display(Markdown("*Nothing measured: run `book.run()` first (or it stopped).*"))
            return False
        return True

    # --- observe
    def show_videos(self) -> None:
        """Each comparison video inline (embedded: the notebook keeps it)."""
        if not self._ran():
            return
        for path in self.result.videos:
            display(Markdown(f"`{path.name}`"))
            display(Video(str(path), embed=True, html_attributes="controls loop muted"))

    def show_plots(self) -> None:
        if not self._ran():
            return
        for path in self.result.plots:
            display(Image(filename=str(path)))

    def findings_markdown(self) -> str:
        """The headline, the table, the findings and the answer, as the script prints them."""
        res, les = self.result, self.lesson
        obs = res.observation
        out = ["**Measured:**", ""] + [f"- {_md_text(h)}" for h in obs.headline]
        if obs.table:
            out += ["", "```", *obs.table, "```"]
        out += ["", "**Findings:**", ""]
        for f in obs.findings:
            mark = "&#10004; agrees" if f.agrees else "&#10008; **disagrees with the lesson**"
            out.append(f"- {mark}: {_md_text(f.text)}")
        if obs.answer is not None:
            right = _md_text(les.choices.get(obs.answer, ""))
            said = (
                f"The measurement supports **{obs.answer})** {right}"
                if res.prediction is None
                else f"You predicted **{res.prediction})**; the measurement "
                f"{'agrees' if res.prediction == obs.answer else 'supports'}: "
                f"**{obs.answer})** {right}"
            )
            out += ["", said]
        return "\n".join(out)

    def show_findings(self) -> None:
        if self._ran():
            display(Markdown(self.findings_markdown()))

    # --- explain, extend
    def explain(self) -> None:
        if self._ran():
            text = self.lesson.explain(self.result.outcome, self.result.observation)
            display(
                Markdown(
                    "\n\n".join(
                        " ".join(b.split())
                        for b in re.split(r"\n\s*\n", textwrap.dedent(text).strip())
                    )
                )
            )

    def next_step(self) -> None:
        if self._ran():
            ext = self.lesson.extend(self.result.outcome)
            display(Markdown(f"{' '.join(ext.text.split())}\n\n```\n{ext.command}\n```"))


def _md_text(text: str) -> str:
    """Measured text as markdown: one line, markdown's own characters taken literally."""
    return re.sub(r"([\\`*_#|<>\[\]])", r"\\\1", " ".join(str(text).split()))


# ----------------------------------------------------------------------------- the live view
def frame_png(frame) -> bytes:
    from PIL import Image as PILImage

    buf = io.BytesIO()
    PILImage.fromarray(frame).save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


class LiveView:
    """The Controller's frames in an image widget, its switches as widgets (see the module's
    text). Every change is queued as a call on the Controller and made before the next frame
    (`tick`)."""

    def __init__(self, ctrl, max_fps: float = 30.0):
        w = widgets_module()
        if w is None:
            raise _missing("ipywidgets")
        from sandbox.methods import color_modes, drag
        from sandbox.play import METHODS

        self.ctrl, self.w = ctrl, w
        self.max_fps = float(max_fps)
        self.pending: deque = deque()
        self.frames = 0
        self._png_s = 0.0
        self.task = None
        self.stopped = False
        self._syncing = False
        multi = ctrl.multiphase
        W, H = ctrl.size
        self.image = w.Image(format="png", width=W, height=H)
        # the drag registry's schemes, a scheme the scene loaded from its own file among them
        self.scheme = w.Dropdown(
            options=list(drag.names()), description="scheme", disabled=not multi
        )
        self.anti_locking = w.Checkbox(description="anti-locking", indent=False)
        self.method = w.Dropdown(options=list(METHODS), description="method")
        self.volume_constraint = w.Checkbox(
            description="volume constraint", indent=False, disabled=not multi
        )
        self.mu = w.FloatLogSlider(
            base=10,
            min=ctrl.mu_lo,
            max=ctrl.mu_hi,
            step=0.05,
            description="mu",
            disabled=not multi,
            readout_format=".3g",
            continuous_update=False,
        )
        self.colour = w.Dropdown(options=list(color_modes.names()), description="colour")
        self.pause = w.ToggleButton(description="pause", icon="pause")
        self.one_step = w.Button(description="one step", icon="step-forward")
        self.reset = w.Button(description="reset", icon="undo")
        self.screenshot = w.Button(description="screenshot", icon="camera")
        self.record = w.ToggleButton(description="record", icon="circle")
        self.status = w.HTML()
        self.sync()
        on = self._on
        on(self.scheme, lambda v: ctrl.set_scheme(v))
        on(self.anti_locking, lambda v: ctrl.set_anti_locking(v))
        on(self.method, lambda v: ctrl.set_method(v))
        on(self.volume_constraint, lambda v: ctrl.set_volume_constraint(v))
        on(self.mu, lambda v: ctrl.set_slider("mu", math.log10(v)) if v > 0 else None)
        on(self.colour, lambda v: ctrl.set_color(v))
        on(self.pause, lambda v: ctrl.toggle_pause() if v != ctrl.paused else None)
        on(
            self.record,
            lambda v: ctrl.toggle_recording() if v != (ctrl.recorder is not None) else None,
        )
        self.one_step.on_click(lambda _: self.pending.append(ctrl.single_step))
        self.reset.on_click(lambda _: self.pending.append(ctrl.reset))
        self.screenshot.on_click(lambda _: self.pending.append(ctrl.screenshot))
        row = w.HBox
        self.widget = w.VBox(
            [
                self.image,
                row([self.pause, self.one_step, self.reset, self.screenshot, self.record]),
                row([self.scheme, self.colour]),
                row([self.anti_locking, self.method, self.volume_constraint]),
                self.mu,
                self.status,
            ]
        )

    def _on(self, widget, call) -> None:
        def changed(change):
            if not self._syncing:
                self.pending.append(lambda: call(change["new"]))

        widget.observe(changed, names="value")

    def _ipython_display_(self):
        display(self.widget)

    # --- the widgets follow the Controller (a reset, a key's own effects, the end of time)
    def sync(self) -> None:
        ctrl, sim = self.ctrl, self.ctrl.sim
        self._syncing = True
        try:
            if ctrl.multiphase:
                self.scheme.value = sim.scheme
                self.volume_constraint.value = bool(sim.volume_constraint)
                m = max(ctrl.mu, default=0.0)
                if m > 0 and abs(math.log10(m) - math.log10(self.mu.value or 1e-300)) > 1e-4:
                    self.mu.value = min(max(m, 10**ctrl.mu_lo), 10**ctrl.mu_hi)
            self.anti_locking.value = sim.anti_locking != "none"
            self.method.value = sim.al_method  # one name per method (METHODS)
            self.colour.value = ctrl.color_by
            self.pause.value = bool(ctrl.paused)
            self.pause.description = "run" if ctrl.paused else "pause"
            self.pause.icon = "play" if ctrl.paused else "pause"
            self.record.value = ctrl.recorder is not None
            self.record.description = (
                f"stop ({ctrl.recorder.frames})" if ctrl.recorder is not None else "record"
            )
            note = (
                f'<span style="color:#b41e1e">{html.escape(ctrl.unstable)}</span>'
                if ctrl.unstable
                else html.escape(ctrl.message)
            )
            files = ", ".join(html.escape(str(p)) for p in ctrl.files[-2:])
            self.status.value = note + (f"<br><small>files: {files}</small>" if files else "")
        finally:
            self._syncing = False

    # --- frames
    def tick(self) -> None:
        """The queued changes, in order, then one frame (the Controller's) shown."""
        while self.pending:
            self.pending.popleft()()
        frame = self.ctrl.frame()
        t = time.perf_counter()
        self.image.value = frame_png(frame)
        self._png_s = time.perf_counter() - t
        self.frames += 1
        self.sync()

    async def _loop(self) -> None:
        gap = 1.0 / self.max_fps
        try:
            while not self.stopped and not self.ctrl.quit:
                t = time.perf_counter()
                self.tick()
                idle = self.ctrl.paused and not self.pending
                await asyncio.sleep(
                    1.0 / 15.0 if idle else max(0.0, gap - (time.perf_counter() - t))
                )
        except Exception as exc:  # shown under the view, not lost in the kernel's log
            self.status.value = (
                f'<span style="color:#b41e1e">live view stopped: {html.escape(str(exc))}</span>'
            )
            raise

    def frame_rate(self, seconds: float = 10.0) -> dict:
        """Frames shown per second of wall time, each tick as the loop makes it (the
        Controller's frame, its PNG for the image widget, the widgets brought in step), over
        `seconds` or until the scene pauses; and the PNG's share, milliseconds a frame. The
        browser's drawing is not in it."""
        frames, png_s = 0, 0.0
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < seconds and not self.ctrl.paused:
            self.tick()
            frames += 1
            png_s += self._png_s
        wall = time.perf_counter() - t0
        return {
            "frames": frames,
            "seconds": wall,
            "fps": frames / wall if wall > 0 else math.nan,
            "png_ms": 1000.0 * png_s / max(frames, 1),
            "sim_time": self.ctrl.sim.time,
        }

    def start(self):
        """Make frames on the kernel's event loop until `stop()`."""
        if self.task is None or self.task.done():
            self.stopped = False
            self.task = asyncio.get_event_loop().create_task(self._loop())
        return self

    def stop(self) -> list[Path]:
        """Stop making frames, finish a video; the files written."""
        self.stopped = True
        files = self.ctrl.close()
        self.sync()
        return files


def play(
    scenario,
    size=None,
    out_dir=None,
    arch: str = "cpu",
    set_values=(),
    start: bool = True,
    max_fps: float = 30.0,
    vary=None,
) -> LiveView:
    """A live view of SCENARIO (a name, a file or a Scenario; `set_values` as --set KEY=VALUE),
    shown in the cell and running (`start=False`: still, `view.tick()` steps it); the files
    go to out_dir (default output/play_NAME), as with `sandbox play`. `vary`: "KEY=V1,V2" (or
    a list of them, every combination), the variants side by side in lockstep, as `sandbox play
    --vary`; a bad one raises compare.CompareError (or ScenarioError) with compare's line."""
    if widgets_module() is None:
        raise _missing("ipywidgets")
    from sandbox.play import Controller
    from sandbox.scenario import load_scenario

    variants = None
    if vary:
        from sandbox.compare import CompareError, make_variants, parse_vary

        if not isinstance(scenario, (str, Path)):
            raise CompareError("play: vary needs the scene by name or file, found a Scenario")
        specs = [vary] if isinstance(vary, str) else list(vary)
        variants = make_variants(scenario, parse_vary(specs), list(set_values))
        scn = variants[0].scenario
    elif isinstance(scenario, (str, Path)):
        scn = load_scenario(scenario, list(set_values))
    else:
        scn = scenario
    view = LiveView(
        Controller(scn, size=size, out_dir=out_dir, arch=arch, variants=variants),
        max_fps=max_fps,
    )
    view.tick()
    display(view.widget)
    if start:
        view.start()
    return view


def frame_rate(scenario="dam_break", seconds: float = 10.0, size=None, arch: str = "cpu") -> dict:
    """The live view's frame rate on SCENARIO (LiveView.frame_rate), in a view of its own."""
    import tempfile

    from sandbox.play import Controller
    from sandbox.scenario import load_scenario

    scn = scenario if not isinstance(scenario, (str, Path)) else load_scenario(scenario)
    with tempfile.TemporaryDirectory(prefix="sandbox_fps_") as tmp:
        view = LiveView(Controller(scn, size=size, out_dir=tmp, arch=arch))
        view.tick()  # the first frame: the kernels compiled
        try:
            return {"scenario": scn.name, **view.frame_rate(seconds)}
        finally:
            view.stop()

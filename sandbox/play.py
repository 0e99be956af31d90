"""`sandbox play SCENARIO`: a scene in a window, with its switches on keys and a slider.

The Controller owns a Simulation and the play state and knows nothing of windows: its events
come from any source (a key by name, the mu slider's value), so a test drives it with synthetic
events just as the window does. `frame()` advances the scene by one output interval (unless it
is paused) and returns the RGB frame: a heads-up band (state, frames per second, the volume
constraint, the colour mode, the scene's metric live, the last message or the keys) above the
Renderer's picture of the particles (which carries the scene's name, the time and step, scheme,
anti_locking and mu). A switch never restarts the scene; only reset does, at t = 0 with the
switches as they stand, in place (Simulation.reset: the same fields, nothing compiled again).

With `variants` (`sandbox play SCENE --vary KEY=A,B`: compare's Variants, each the scene with
one value) the Controller holds one Simulation a variant and steps them in lockstep: every
frame takes each to the same output time, and each one-step key takes each one step. The
picture is one panel a variant side by side, labelled KEY=value, on one colour scale; every
switch applies to every panel. A variant that goes unstable stops with its message in its
panel while the others go on; once every one has, the scene pauses as a single one does.

The window is Taichi's ti.GUI (X11; GGUI would need Vulkan): `run_window` shows the frames,
hands the key presses to the Controller and the slider's value to `set_slider("mu", ...)`.
Where there is no display, `display_problem()` says so without importing Taichi.

    ctrl = Controller(load_scenario("dam_break"))
    ctrl.handle_key("c")          # colour by the next quantity
    rgb = ctrl.frame()            # (H, W, 3) uint8, H and W multiples of 16
"""

from __future__ import annotations

import ctypes
import io
import math
import os
import select
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from sandbox.atomic import write_bytes
from sandbox.methods import color_modes, drag, observers
from sandbox.model import ANTI_LOCKING_METHODS, Scenario
from sandbox.render import MUTED, TEXT, fmt_number, frame_size, put_text, text_width

SCHEME_KEYS = ("1", "2", "3", "4", "5", "6", "7", "8", "9")  # the drag registry's schemes
MU_STEP = 0.25  # decades per Up / Down
MU_DECADES = 3  # the slider spans the scene's mu times 10^-3 ... 10^3
SLIDER_W, SLIDER_H = 208, 39  # the room ti.GUI's slider takes at the window's top right
ROW_WIDTH = 1600  # side by side: the scene's size, scaled so the row of panels fits this
MIN_PANEL_W = 160  # a panel at least this wide (its label, its time and step)
MESSAGE_S = 6.0  # seconds a message stays in the band
METRIC_EVERY_S = 0.5  # the live metric is evaluated at most this often (wall time)
FRAME_BUDGET_S = 0.25  # wall time a frame may step before it is shown part-way
BAND_BG = (232, 232, 232)
ERROR = (180, 30, 30)
UNSTABLE_BG = (255, 236, 236)  # behind a panel's message once it has gone unstable
RECORDING = (200, 20, 20)
NO_DISPLAY_HINT = (
    "`sandbox run SCENARIO --video out.mp4` draws the same frames into a video, "
    "`sandbox compare SCENARIO --vary KEY=A,B --video out.mp4` shows variants "
    "side by side"
)


# anti_locking_method's names, in the order m steps through them, and the name of the method
# in use that each one sets (Simulation.al_method)
METHODS = ANTI_LOCKING_METHODS  # anti_locking_method's names, in the order m cycles them


class WindowError(RuntimeError):
    pass


@dataclass(frozen=True)
class Event:
    """One input: a key press (`key` as ti.GUI names it: "a", "1", " ", "Up", "Escape") or a
    slider's new value (`slider` "mu", `value` log10 of mu)."""

    key: str | None = None
    modifiers: tuple[str, ...] = ()
    slider: str | None = None
    value: float = 0.0


LINE_GAP = 5  # pixels between the band's lines


def band_font(size) -> int:
    return 13 if size[0] >= 640 else 11


def band_height(size, lines: int) -> int:
    """Height of the heads-up band: `lines` lines of text, a multiple of 16 (so that the frame
    stays one)."""
    fs = band_font(size)
    return int(math.ceil((lines * (fs + LINE_GAP) + 6) / 16.0)) * 16


def band_lines(scenario: Scenario) -> int:
    """Four lines with several phases (two beside the mu slider), else three."""
    return 4 if len(scenario.phases) > 1 else 3


def window_size(scenario: Scenario, size=None, panels: int = 1) -> tuple[int, int, int]:
    """(W, H, panel width) of the window: `size` (default: the scene's render.size) in
    multiples of 16, as it stands for one panel; for several panels side by side, `size` is
    the whole window's (each panel a multiple of 16 wide), and by default each panel is the
    scene's size, scaled down so that the row fits ROW_WIDTH."""
    if panels <= 1:
        W, H = frame_size(size or scenario.render.size)
        return W, H, W
    if size is not None:
        W, H = frame_size(size)
        pw = max(16, W // panels // 16 * 16)
        return pw * panels, H, pw
    w, h = frame_size(scenario.render.size)
    f = min(1.0, ROW_WIDTH / (panels * w))
    pw = max(16, int(w * f) // 16 * 16)
    return pw * panels, frame_size((pw, h * f))[1], pw


def size_problem(scenario: Scenario, size=None, panels: int = 1) -> str | None:
    """None if a window of `size` (default: the scene's render.size) has room for the band and
    a picture (`panels` of them side by side), else what is wrong."""
    W, H, pw = window_size(scenario, size, panels)
    need = band_height((W, H), band_lines(scenario)) + 64
    if W < 320 or H < need:
        return f"a play window needs at least 320x{need} pixels, found {W}x{H}"
    if panels > 1 and pw < MIN_PANEL_W:
        return (
            f"a play window of {panels} panels side by side needs at least {MIN_PANEL_W} "
            f"pixels a panel ({MIN_PANEL_W * panels}x{need}), found {pw} a panel"
        )
    return None


def wrap(text: str, size: int, width: int, lines: int) -> list[str]:
    """`text` broken at spaces into at most `lines` lines of `width` pixels (the last one cut
    with an ellipsis by put_text)."""
    out, line = [], ""
    for word in text.split(" "):
        trial = f"{line} {word}" if line else word
        if line and text_width(trial, size) > width and len(out) < lines - 1:
            out.append(line)
            line = word
        else:
            line = trial
    return out + [line]


@dataclass
class Panel:
    """One Simulation the Controller steps and draws, and what belongs to it alone."""

    label: str  # what differs (`anti_locking=true`), "" for the scene alone
    scenario: Scenario
    changes: tuple[str, ...] = ()  # its `KEY=value`s
    color: tuple = TEXT  # its label's colour (compare's, one a variant)
    sim: object = None
    static: dict | None = None
    observers: list = field(default_factory=list)
    unstable: str | None = None  # the engine's message once it has gone unstable
    renderer: object = None

    @property
    def short(self) -> str:
        """The values alone (`true`), as compare's plot legend names a variant."""
        return ", ".join(c.split("=", 1)[1] for c in self.changes) or self.label


class Controller:
    """A scene (or its variants, side by side) and its play state: paused, colour mode,
    messages, the recording, the files. `variants`: compare.Variant's (label, changes and
    scenario), one panel each; `scenario` then gives the name, the clock (time.output_every
    and time.end) and the size."""

    def __init__(
        self,
        scenario: Scenario,
        size=None,
        out_dir=None,
        arch: str = "cpu",
        frame_budget_s: float = FRAME_BUDGET_S,
        clock=time.perf_counter,
        log=None,
        phases=None,
        variants=None,
    ):
        from sandbox.compare import VARIANT_COLORS

        self.scenario = scenario
        self.phases = tuple(phases) if phases else None  # drawn, in order (render.draw_order)
        self.arch = arch
        if variants:
            self.panels = [
                Panel(
                    v.label, v.scenario, tuple(v.changes), VARIANT_COLORS[i % len(VARIANT_COLORS)]
                )
                for i, v in enumerate(variants)
            ]
        else:
            self.panels = [Panel("", scenario)]
        n = len(self.panels)
        problem = size_problem(scenario, size, n)
        if problem:
            raise ValueError(problem)
        W, H, pw = window_size(scenario, size, n)
        self.size = (W, H)
        self.band_h = band_height(self.size, band_lines(scenario))
        self.panel_size = (pw, H - self.band_h)
        self.out_dir = (
            Path(out_dir) if out_dir is not None else Path("output") / f"play_{scenario.name}"
        )
        self.budget = float(frame_budget_s)
        self.clock = clock
        self.log = log
        self.color_by = scenario.render.color_by
        self.user: dict[str, object] = {}  # the switches made, in order (replayed on reset)
        self.files: list[Path] = []
        self.recorder = None
        self.quit = False
        self._build(fresh=True)

    # ---------------------------------------------------------------------------- the scene
    @property
    def sim(self):
        """The (first) panel's Simulation."""
        return self.panels[0].sim

    @property
    def sims(self) -> list:
        return [p.sim for p in self.panels]

    @property
    def live(self) -> list[Panel]:
        """The panels still running (not gone unstable)."""
        return [p for p in self.panels if not p.unstable]

    @property
    def unstable(self) -> str | None:
        """The engine's message once every panel has gone unstable (then the scene stops as a
        single scene does), else None."""
        if self.live:
            return None
        if len(self.panels) == 1:
            return self.panels[0].unstable
        return "every variant went unstable (each panel says why): r resets"

    @property
    def time(self) -> float:
        """The time of the panel furthest behind (of those still running)."""
        return min(p.sim.time for p in (self.live or self.panels))

    def _build(self, fresh: bool = False) -> None:
        """The play state at t = 0: around the panels' Simulations just reset, or (`fresh`)
        new ones."""
        from sandbox import snapshots
        from sandbox.engine import Simulation
        from sandbox.observe import make_observers

        for p in self.panels:
            if fresh:
                p.sim = Simulation(p.scenario, arch=self.arch)
                p.static = snapshots.scene_meta(
                    p.sim, render={"color_by": self.color_by, "size": list(self.panel_size)}
                )
                p.renderer = None
            for name, value in self.user.items():
                p.sim.set_setting(name, value)
            p.observers = make_observers(p.sim)
            p.unstable = None
        if fresh and len({p.sim.generation for p in self.panels}) > 1:
            # a variant in another Taichi program (another precision) ended the ones before
            raise ValueError(
                "--vary: these variants cannot run in one Taichi program (numerics.precision "
                "differs); `sandbox compare` runs them one after another"
            )
        self.multiphase = all(p.sim.multiphase for p in self.panels)
        self._observe()
        self.paused = False
        self.past_end = False
        self.message, self.message_error, self._message_t = "", False, -math.inf
        self.fps: float | None = None
        self._last_frame_t: float | None = None
        self._metric_text, self._metric_t = "", -math.inf
        self._fresh = True  # the picture has changed since the last frame recorded
        self._cached = None  # (key, frame) while nothing changes
        if not hasattr(self, "mu_lo"):  # the slider's span stays that of the scene as loaded
            self.mu_lo, self.mu_hi = self._mu_range()

    def _mu_range(self) -> tuple[float, float]:
        if not self.multiphase:
            return 0.0, 1.0
        mus = [float(m) for sim in self.sims for m in sim.mu_values if m > 0]
        centre = math.log10(max(mus)) if mus else 3.0
        return math.floor(centre) - MU_DECADES, math.ceil(centre) + MU_DECADES

    @property
    def mu(self) -> list[float]:
        return [float(m) for m in self.sim.mu_values] if self.multiphase else []

    @property
    def mu_log(self) -> float:
        """log10 of the largest mu (the slider's position); the slider's low end if mu is 0."""
        m = max(self.mu, default=0.0)
        return min(max(math.log10(m), self.mu_lo), self.mu_hi) if m > 0 else self.mu_lo

    def _observe(self, panels=None) -> None:
        for p in self.panels if panels is None else panels:
            diag = p.sim.diagnostics()
            for ob in p.observers:
                ob.sample(p.sim, diag)
        self._metric_t = -math.inf  # evaluate the live figure again

    def _set(self, name: str, value) -> None:
        for sim in self.sims:
            sim.set_setting(name, value)
        self.user.pop(name, None)
        self.user[name] = value
        self._cached = None

    def _all(self, text: str, name: str) -> str:
        """A switch's message; side by side, that it reached every panel (and, where it set
        the key the panels differ in, that they now agree in it)."""
        n = len(self.panels)
        if n == 1:
            return text
        keys = {c.split("=", 1)[0] for p in self.panels for c in p.changes}
        same = sorted(k for k in keys if k.rsplit(".", 1)[-1] == name)
        return f"{text} in all {n} panels" + (
            f" (they now agree in {', '.join(same)})" if same else ""
        )

    def say(self, text: str, error: bool = False) -> None:
        self.message, self.message_error, self._message_t = text, error, self.clock()
        self._cached = None

    # ---------------------------------------------------------------------------- events
    def handle(self, event: Event) -> None:
        if event.slider is not None:
            self.set_slider(event.slider, event.value)
        elif event.key is not None:
            self.handle_key(event.key, event.modifiers)

    def handle_key(self, key: str, modifiers=()) -> None:
        """One key press, named as ti.GUI names it: 1 ... 6 the scheme (the drag registry's
        order; a scheme the scene loaded from its own file is 7),
        a anti-locking on / off, m its method, k the volume constraint, Up / Down mu by a
        quarter decade, c the colour mode, space pause, n one step, r reset, s screenshot,
        v video start / stop, Escape or q quit (Ctrl-C in the window too). docs/window.md's table
        says the same."""
        if key in ("Control_L", "Control_R", "Shift_L", "Shift_R", "Alt_L", "Alt_R"):
            return
        if "Control" in modifiers and key == "c":
            key = "Escape"  # Ctrl-C in the window quits as in a terminal
        k = key.lower() if len(key) == 1 else key
        if k in SCHEME_KEYS[: len(drag.names())]:
            self.set_scheme(drag.names()[SCHEME_KEYS.index(k)])
        elif k == "a":
            self.set_anti_locking(self.sim.anti_locking == "none")
        elif k == "m":
            order = METHODS  # the next method, round
            self.set_method(order[(order.index(self.sim.al_method) + 1) % len(order)])
        elif k == "k":
            self.set_volume_constraint(not self.sim.volume_constraint)
        elif k in ("Up", "Down"):
            if self._one_phase("mu"):
                return
            self.set_slider("mu", self.mu_log + (MU_STEP if k == "Up" else -MU_STEP))
        elif k == "c":
            self.cycle_color()
        elif k == " ":
            self.toggle_pause()
        elif k == "n":
            self.single_step()
        elif k == "r":
            self.reset()
        elif k == "s":
            self.screenshot()
        elif k == "v":
            self.toggle_recording()
        elif k in ("Escape", "q"):
            self.quit = True

    def _one_phase(self, what: str) -> bool:
        if self.multiphase:
            return False
        self.say(f"one phase: no interaction, so {what} does not apply here")
        return True

    def set_anti_locking(self, on: bool) -> None:
        self._set("anti_locking", bool(on))
        self.say(self._all(f"anti_locking {self.sim.anti_locking}", "anti_locking"))

    def set_method(self, method: str) -> None:
        """anti_locking_method by its name (METHODS; the older cell and smooth are taken too)."""
        self._set("anti_locking_method", method)
        self.say(
            self._all(f"anti_locking_method {self.sim.al_method}", "anti_locking_method")
            + ("" if self.sim.anti_locking != "none" else " (used when turned on: a)")
        )

    def set_volume_constraint(self, on: bool) -> None:
        if self._one_phase("the volume constraint"):
            return
        self._set("volume_constraint", bool(on))
        self.say(
            self._all(
                f"volume_constraint {'on' if self.sim.volume_constraint else 'off'}",
                "volume_constraint",
            )
        )

    def set_scheme(self, scheme: str) -> None:
        if self._one_phase(f"the scheme ({scheme})"):
            return
        self._set("scheme", scheme)
        self.say(self._all(f"scheme {scheme}", "scheme"))

    def set_slider(self, name: str, value: float) -> None:
        """A slider's value: "mu" takes log10 of mu (clamped to the slider's span) and sets it
        for every pair of phases."""
        if name != "mu":
            raise KeyError(f"unknown slider {name!r}; expected mu")
        if self._one_phase("mu"):
            return
        v = min(max(float(value), self.mu_lo), self.mu_hi)
        self._set("drag", 10.0**v)
        self.say(self._all(f"mu {fmt_number(10.0**v)}", "drag"))

    def cycle_color(self) -> None:
        self.set_color(color_modes.next_after(self.color_by))

    def set_color(self, mode: str) -> None:
        problem = color_modes.problem(mode, "colour")
        if problem:
            raise ValueError(problem)
        self.color_by = mode
        for p in self.panels:
            p.renderer = None
        self._cached = None
        self.say(f"colour by {self.color_by}")

    def toggle_pause(self) -> None:
        if self.unstable:
            self.say("unstable: r resets the scene", error=True)
            return
        self.paused = not self.paused
        if not self.paused and self.time >= self.scenario.time.end * (1 - 1e-12):
            self.past_end = True  # run on past time.end once asked to
        self._last_frame_t = None
        self.say("paused" if self.paused else "running")

    def single_step(self) -> None:
        if self.unstable:
            self.say("unstable: r resets the scene", error=True)
            return
        self.paused = True
        from sandbox.engine import SimulationUnstable

        stepped = []
        for p in self.live:  # each panel one step, of its own dt
            try:
                p.sim.step()
            except SimulationUnstable as exc:
                self._went_unstable(p, exc)
                continue
            stepped.append(p)
        if not stepped:
            return
        self._after_steps()
        if len(self.panels) == 1:
            dt = self.sim.last_dt
            self.say(f"one step: dt = {fmt_number(dt.dt)} s ({dt.limit})")
        else:
            self.say(
                "one step each: "
                + ", ".join(f"{p.short} dt = {fmt_number(p.sim.last_dt.dt)} s" for p in stepped)
            )

    def reset(self) -> None:
        """Back to t = 0 with the switches as they stand, in place: the same Simulations'
        fields written again (Simulation.reset), nothing compiled, nothing allocated."""
        for sim in self.sims:
            sim.reset()
        self._build()
        self.say("reset: t = 0" + (", switches kept" if self.user else ""))

    # ---------------------------------------------------------------------------- files
    def _next_path(self, suffix: str) -> Path:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        k = 1
        while True:
            p = self.out_dir / f"{self.scenario.name}_{k:03d}{suffix}"
            if not p.exists():
                return p
            k += 1

    def _wrote(self, path: Path, what: str) -> None:
        self.files.append(path)
        if self.log:
            self.log(f"{what}: {path}")

    def screenshot(self) -> Path | None:
        from PIL import Image

        frame = self._cached[1] if self._cached is not None else self._compose()
        try:
            path = self._next_path(".png")
            buf = io.BytesIO()
            Image.fromarray(frame).save(buf, format="PNG")
            write_bytes(path, buf.getvalue())
        except OSError as exc:
            self.say(
                f"screenshot: cannot write into {self.out_dir}: {exc.strerror or exc}", error=True
            )
            return None
        self._wrote(path, "screenshot")
        self.say(f"screenshot {path}")
        return path

    def toggle_recording(self) -> Path | None:
        """Start a video, or finish the one being recorded (then it is in place and plays)."""
        if self.recorder is None:
            from sandbox.video import VideoError, VideoWriter

            try:
                path = self._next_path(".mp4")
                self.recorder = VideoWriter(path, self.scenario.render.fps, self.size)
            except (OSError, VideoError) as exc:
                self.say(f"video: cannot start: {exc}", error=True)
                return None
            self._fresh = True  # the picture now is the video's first frame
            self.say(f"recording {path.name}")
            return None
        return self.stop_recording()

    def stop_recording(self) -> Path | None:
        rec, self.recorder = self.recorder, None
        if rec is None:
            return None
        from sandbox.video import VideoError

        frames = rec.frames
        try:
            path = rec.close()
        except VideoError as exc:
            self.say(f"video: {exc}", error=True)
            return None
        if path is None:
            self.say("video: no frame recorded, so no file")
        else:
            self._wrote(path, f"video ({frames} frames)")
            self.say(f"video {path} ({frames} frames)")
        self._cached = None
        return path

    def close(self) -> list[Path]:
        """Finish any video; the files written."""
        self.stop_recording()
        return list(self.files)

    # ---------------------------------------------------------------------------- frames
    def frame(self) -> np.ndarray:
        """Advance one output interval (unless paused) and return the frame, (H, W, 3) uint8.
        A frame that would step longer than the budget is shown part-way (the window stays
        responsive); the next one goes on to the output time."""
        now = self.clock()
        if not self.paused:
            if self._last_frame_t is not None:
                dt = now - self._last_frame_t
                if dt > 0:
                    self.fps = 1.0 / dt if self.fps is None else 0.8 * self.fps + 0.2 / dt
            self._last_frame_t = now
            self._advance()
        img = self._compose()
        if self.recorder is not None and self._fresh:
            from sandbox.video import VideoError

            try:
                self.recorder.write(img)
            except VideoError as exc:
                self.recorder = None
                self.say(f"video stopped: {exc}", error=True)
        self._fresh = False
        return img

    def _advance(self) -> None:
        """Every running panel to the next output time (the clock's: `scenario`'s), a step at
        a time, the one furthest behind first: so that a frame cut short by the budget leaves
        them within a step of each other, and a whole frame at the same time."""
        from sandbox.engine import SimulationUnstable

        scn = self.scenario
        every, end = scn.time.output_every, scn.time.end
        live = self.live
        if not live:
            return
        k = math.floor(self.time / every * (1 + 1e-9) + 1e-9) + 1
        target = k * every
        if not self.past_end:
            target = min(target, end)
        deadline = self.clock() + self.budget
        steps = sum(p.sim.steps for p in self.panels)
        while True:
            behind = [p for p in live if p.sim.time < target - 1e-12 * max(target, 1.0)]
            if not behind:
                break
            p = min(behind, key=lambda q: q.sim.time)
            try:
                p.sim.advance(steps=1, until=target)
            except SimulationUnstable as exc:
                self._went_unstable(p, exc)
                live = self.live
                continue
            if self.clock() > deadline:
                break
        if sum(p.sim.steps for p in self.panels) > steps:
            self._after_steps()
        if self.live and not self.past_end and self.time >= end * (1 - 1e-12):
            self.paused = True
            self.past_end = True
            self.say(f"time.end = {fmt_number(end)} s reached: space runs on, r resets")

    def _after_steps(self) -> None:
        self._fresh = True
        self._cached = None
        every, end = self.scenario.time.output_every, self.scenario.time.end
        at = []
        for p in self.live:
            t = p.sim.time
            if abs(t / every - round(t / every)) < 1e-6 or t >= end:
                at.append(p)
        if at:
            self._observe(at)

    def _went_unstable(self, panel: Panel, exc) -> None:
        panel.unstable = str(exc)
        self._fresh = True
        self._cached = None
        if len(self.panels) == 1:
            self.paused = True
            self.say(str(exc), error=True)
        elif not self.live:
            self.paused = True
            self.say(f"{panel.label}: unstable too; every variant has stopped: r resets", True)
        else:
            self.say(f"{panel.label}: unstable (its panel says why); the others go on", True)

    def _shared_range(self, opts) -> tuple[float, float] | None:
        """The colour scale every panel is drawn on: the scene's own where it sets one, else
        the union of the variants' scales (each fixed by its scene: snapshots.default_ranges)."""
        if not color_modes.get(opts.color_by).field:
            return None
        if opts.color_range is not None:
            return tuple(opts.color_range)
        spans = [p.static["ranges"][opts.color_by] for p in self.panels]
        return min(a for a, _ in spans), max(b for _, b in spans)

    def panel_renderer(self, panel: Panel):
        if panel.renderer is None:
            from sandbox.render import Renderer
            from sandbox.runner import render_options_for

            opts = render_options_for(
                panel.scenario, color_by=self.color_by, size=self.panel_size, phases=self.phases
            )
            if len(self.panels) > 1:
                first = render_options_for(
                    self.panels[0].scenario, color_by=self.color_by, size=self.panel_size
                )
                opts = replace(
                    opts,
                    title=panel.label,
                    title_color=panel.color,
                    color_range=self._shared_range(first),
                )
            panel.renderer = Renderer(panel.static, opts)
        return panel.renderer

    @property
    def renderer(self):
        """The (first) panel's Renderer."""
        return self.panel_renderer(self.panels[0])

    def metric_text(self) -> str:
        """The scene's metrics as they stand now (each observer's headline figure)."""
        now = self.clock()
        if now - self._metric_t < METRIC_EVERY_S:
            return self._metric_text
        self._metric_t = now
        parts = []
        for p in self.panels:
            mine = []
            for ob, (name, params) in zip(p.observers, p.scenario.metrics.items()):
                # the registry's headline figure; beside it, what the observer follows meanwhile
                figure = observers.get(name).live_figure(params)
                try:
                    value = ob.finish(p.sim).get(figure)
                except Exception:  # an observer not ready yet (too few samples)
                    value = None
                mine.append(f"{figure} {_number(value)}")
                live = ob.live()
                if live is not None:
                    mine.append(f"{live[0]} {_number(live[1])}")
            if mine and len(self.panels) > 1:
                mine[0] = f"[{p.short}] {mine[0]}"
            parts += mine
        self._metric_text = "metric: " + ("   ".join(parts) if parts else "none in this scene")
        return self._metric_text

    def _state_text(self) -> str:
        if self.unstable:
            return "UNSTABLE"
        if self.paused:
            return "paused"
        return f"running  {self.fps:.1f} fps" if self.fps else "running"

    def _hint(self) -> str:
        keys = [f"1-{min(len(drag.names()), len(SCHEME_KEYS))} scheme"] if self.multiphase else []
        keys += ["a anti-locking", "m method"]
        keys += ["k constraint", "Up/Down mu"] if self.multiphase else []
        keys += [
            "c colour",
            "space pause",
            "n step",
            "r reset",
            "s screenshot",
            "v video",
            "Esc quit",
        ]
        return "  ".join(keys)

    def hud_lines(self) -> list[tuple[str, tuple]]:
        """The band's lines: the state (and frames per second) and the switches; the metric;
        the last message, or the keys. An instability's message takes the last two."""
        sim = self.sim
        state = [self._state_text()]
        gone = [p for p in self.panels if p.unstable]
        if gone and self.live:
            state.append(f"{len(gone)} of {len(self.panels)} unstable")
        if self.recorder is not None:
            state.append(f"REC {self.recorder.frames} frames")
        switches = [f"colour {self.color_by}"]
        if self.multiphase:
            switches.append(f"volume_constraint {'on' if sim.volume_constraint else 'off'}")
        top = [("   ".join(state), RECORDING if self.recorder is not None else TEXT)]
        if self.multiphase:  # two short lines beside the slider
            top.append(("   ".join(switches), TEXT))
        else:
            top = [("   ".join(state + switches), top[0][1])]
        if self.unstable:
            fs, W = band_font(self.size), self.size[0]
            return top + [(t, ERROR) for t in wrap(self.unstable, fs, W - 12, 2)]
        recent = self.clock() - self._message_t < MESSAGE_S and self.message
        last = (
            (self.message, ERROR if self.message_error else TEXT)
            if recent
            else (self._hint(), MUTED)
        )
        return top + [(self.metric_text(), TEXT), last]

    def _band(self, lines) -> np.ndarray:
        W = self.size[0]
        fs = band_font(self.size)
        img = np.empty((self.band_h, W, 3), np.uint8)
        img[:] = BAND_BG
        pad = 6
        if self.multiphase:  # under the window's slider; the frame alone shows mu here
            put_text(
                img,
                "mu " + ", ".join(fmt_number(m) for m in sorted(set(self._all_mu()))),
                W - SLIDER_W + pad,
                3,
                fs,
                fg=MUTED,
                bg=BAND_BG,
                max_w=SLIDER_W - 2 * pad,
            )
        for i, (text, color) in enumerate(lines):
            y = 3 + i * (fs + LINE_GAP)
            right = W - SLIDER_W if self.multiphase and y < SLIDER_H else W
            put_text(img, text, pad, y, fs, fg=color, bg=BAND_BG, max_w=right - 2 * pad)
        img[-1, :] = (200, 200, 200)
        return img

    def _all_mu(self) -> list[float]:
        return [float(m) for sim in self.sims for m in sim.mu_values] if self.multiphase else []

    def _panel_image(self, panel: Panel) -> np.ndarray:
        from sandbox import snapshots

        rend = self.panel_renderer(panel)
        img = rend.draw(snapshots.capture(panel.sim, panel.static, 0))
        if panel.unstable and len(self.panels) > 1:  # its message over its picture
            fs, pad = rend.fs, rend.pad
            y = rend.header[3] + pad
            lines = wrap(f"UNSTABLE: {panel.unstable}", fs, rend.W - 2 * pad, 6)
            for i, line in enumerate(lines):
                put_text(
                    img,
                    line,
                    pad,
                    y + i * (fs + LINE_GAP),
                    fs,
                    fg=ERROR,
                    bg=UNSTABLE_BG,
                    max_w=rend.W - 2 * pad,
                )
        return img

    def _compose(self) -> np.ndarray:
        lines = self.hud_lines()
        key = (
            tuple(p.sim.steps for p in self.panels),
            tuple(bool(p.unstable) for p in self.panels),
            self.color_by,
            tuple(lines),
        )
        if self._cached is not None and self._cached[0] == key:
            return self._cached[1]
        row = np.hstack([self._panel_image(p) for p in self.panels])
        img = np.vstack([self._band(lines), row])
        self._cached = (key, img)
        return img


def _number(value) -> str:
    ok = isinstance(value, (int, float)) and math.isfinite(value)
    return fmt_number(float(value)) if ok else "-"


# -------------------------------------------------------------------------------- the display
def display_problem(env=None) -> str | None:
    """None if a window can be opened here, else why not (one line). Taichi is not imported:
    Xlib is asked directly (Taichi's GUI uses the same libX11)."""
    env = os.environ if env is None else env
    display = env.get("DISPLAY", "").strip()
    if not display:
        return "no display (DISPLAY is not set)"
    try:
        xlib = ctypes.CDLL("libX11.so.6")
    except OSError:
        xlib = None
    if xlib is not None:
        xlib.XOpenDisplay.restype = ctypes.c_void_p
        xlib.XOpenDisplay.argtypes = [ctypes.c_char_p]
        xlib.XCloseDisplay.argtypes = [ctypes.c_void_p]
        handle = xlib.XOpenDisplay(display.encode())
        if not handle:
            return f"no display (the X server at DISPLAY={display} does not answer)"
        xlib.XCloseDisplay(handle)
        return None
    host, _, rest = display.rpartition(":")
    number = rest.split(".")[0]
    try:
        if host in ("", "unix"):
            with socket.socket(socket.AF_UNIX) as s:
                s.connect(f"/tmp/.X11-unix/X{int(number)}")
        else:
            socket.create_connection((host, 6000 + int(number)), timeout=2).close()
    except (OSError, ValueError):
        return f"no display (no X server at DISPLAY={display})"
    return None


def no_display_message(problem: str) -> str:
    return f"sandbox play: {problem}, so no window; {NO_DISPLAY_HINT}"


@contextmanager
def virtual_display(size: str = "1280x1024x24"):
    """An Xvfb server for as long as the block runs; yields its DISPLAY (":N"). Needs Xvfb."""
    exe = shutil.which("Xvfb")
    if exe is None:
        raise FileNotFoundError("Xvfb is not installed")
    r, w = os.pipe()
    proc = subprocess.Popen(
        [exe, "-displayfd", str(w), "-screen", "0", size, "-nolisten", "tcp"],
        pass_fds=(w,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(w)
    try:
        ready, _, _ = select.select([r], [], [], 30)
        number = os.read(r, 64).decode().strip() if ready else ""
        if not number.isdigit():
            raise RuntimeError("Xvfb did not start")
        yield f":{number}"
    finally:
        os.close(r)
        end_process(proc)


def end_process(proc: subprocess.Popen, timeout: float = 10.0) -> None:
    """Ask a child process to end (SIGTERM), and kill it if it has not within `timeout` s."""
    proc.terminate()
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


# -------------------------------------------------------------------------------- the window
def gui_image(frame: np.ndarray) -> np.ndarray:
    """A frame (rows from the top) as ti.GUI wants it: x first, y from the bottom."""
    return np.ascontiguousarray(np.flipud(frame).transpose(1, 0, 2))


def open_window(ctrl: Controller):
    """A ti.GUI window of the Controller's frame size."""
    import taichi as ti

    try:
        labels = " | ".join(p.label for p in ctrl.panels if p.label)
        return ti.GUI(
            f"sandbox play: {ctrl.scenario.name}" + (f": {labels}" if labels else ""),
            res=ctrl.size,
            background_color=0xFFFFFF,
        )
    except Exception as exc:  # Taichi's GUI raises RuntimeError, or its own kinds
        raise WindowError(f"cannot open a window: {exc}") from None


def run_window(ctrl: Controller, frames: int | None = None, on_first_frame=None, gui=None) -> int:
    """Show the Controller's frames in a window (`gui`: a ti.GUI, or anything with its methods;
    default: a new one) until Esc, q or the window is closed (or `frames` have been shown);
    returns the frames shown. The caller closes the Controller."""
    gui = gui if gui is not None else open_window(ctrl)
    slider = None
    if ctrl.multiphase:
        slider = gui.slider("log10 mu", ctrl.mu_lo, ctrl.mu_hi, step=0.05)
        slider.value = ctrl.mu_log
    last = slider.value if slider is not None else None
    shown = 0
    try:
        while gui.running and not ctrl.quit:
            for e in gui.get_events(gui.PRESS):
                if e.key == gui.EXIT:
                    ctrl.quit = True
                else:
                    ctrl.handle(Event(key=e.key, modifiers=tuple(e.modifier)))
            if slider is not None:
                if abs(slider.value - last) > 1e-4:  # it holds float32: 1e-7 is no move
                    ctrl.set_slider("mu", slider.value)
                if abs(ctrl.mu_log - last) > 1e-4:  # a key, a switch or reset moved mu
                    slider.value = ctrl.mu_log
                last = slider.value
            if ctrl.quit:
                break
            gui.set_image(gui_image(ctrl.frame()))
            gui.show()
            shown += 1
            if shown == 1 and on_first_frame is not None:
                on_first_frame()
            if frames is not None and shown >= frames:
                break
            if ctrl.paused:
                time.sleep(1.0 / 60.0)  # nothing moves: no need to spin a core
    finally:
        gui.close()
    return shown


# -------------------------------------------------------------------------------- first frame
FIRST_FRAME = "first frame shown after"  # the line `sandbox play` prints (the bench reads it)


def time_to_first_frame(scenario: str = "dam_break", timeout: float = 300.0) -> dict:
    """Wall time from starting a fresh `python -m sandbox play SCENARIO` to its first frame shown
    (it shows the scene at t = 0, then quits): under this DISPLAY, else under an Xvfb started
    for it. {"status": "ok", "seconds": s, "display": ...}, or {"status": "not measured",
    "why": ...} where there is neither."""
    if display_problem() is None:
        return _first_frame(scenario, dict(os.environ), "DISPLAY", timeout)
    if shutil.which("Xvfb") is None:
        return {
            "status": "not measured",
            "why": "no display and no Xvfb (install it: apt-get install xvfb)",
        }
    try:
        with virtual_display() as display:
            return _first_frame(scenario, dict(os.environ, DISPLAY=display), "Xvfb", timeout)
    except RuntimeError as exc:
        return {"status": "not measured", "why": str(exc)}


def _first_frame(scenario: str, env: dict, where: str, timeout: float) -> dict:
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [root, env.get("PYTHONPATH")]))
    with tempfile.TemporaryDirectory(prefix="sandbox_play_") as tmp:
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            [sys.executable, "-m", "sandbox", "play", scenario, "--frames", "1", "--out", tmp],
            cwd=tmp,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        seconds = None
        try:
            deadline = t0 + timeout
            for line in proc.stdout:
                if FIRST_FRAME in line:
                    seconds = time.perf_counter() - t0
                    break
                if time.perf_counter() > deadline:
                    break
            out, err = proc.communicate(timeout=max(deadline - time.perf_counter(), 10))
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
    if seconds is None or proc.returncode != 0:
        tail = (err or "").strip().splitlines()
        return {
            "status": "not measured",
            "why": f"sandbox play {scenario} failed (exit "
            f"{proc.returncode}): {tail[-1] if tail else 'no message'}",
        }
    return {"status": "ok", "seconds": seconds, "display": where, "scenario": scenario}

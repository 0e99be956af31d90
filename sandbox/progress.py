"""Progress of a run: a bar on a terminal, one quiet line in a log.

On a terminal (stderr is a TTY) a run that has gone on for more than DELAY seconds gets a bar,
rich's (rich comes with Taichi), redrawn at most once every REFRESH seconds and cleared when
the run ends:

    dam_break ━━━━━━━━━━╺━━━━━━━━━  t 0.31 / 0.6 s   842 steps/s   about 4 s left

When stderr is not a terminal (a log file, CI, a pipe), the same run gets one line instead,
printed once when it has gone on for DELAY seconds (short runs print nothing; the command's own
result line follows at the end):

    dam_break: t = 0.31 / 0.6 s after 3.0 s, 842 steps/s, about 4 s left

A Progress is the `progress` callable of runner.run (called at each output); the runner also
calls its `step` after every step and its `close` at the end.
"""

from __future__ import annotations

import sys
import time

from rich.console import Console
from rich.progress import BarColumn, TextColumn
from rich.progress import Progress as RichProgress

DELAY = 3.0  # seconds before anything is shown
MEASURE = 1.0  # seconds of stepping (after the first, compiling step) before rates are shown
REFRESH = 0.25  # seconds between redraws of the bar
WIDTH = 20


def _duration(s: float) -> str:
    if s < 1:
        return "under 1 s"
    if s < 60:
        return f"{s:.0f} s"
    if s < 3600:
        return f"{int(s // 60)} min {int(s % 60):02d} s"
    return f"{int(s // 3600)} h {int(s % 3600 // 60):02d} min"


class Progress:
    def __init__(
        self,
        label: str | None = None,
        stream=None,
        tty: bool | None = None,
        delay: float = DELAY,
        refresh: float = REFRESH,
    ):
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.label = label
        self.delay, self.refresh = delay, refresh
        self.t0 = time.perf_counter()
        self.first = None  # (wall, sim time, steps) after the first step (compiled)
        self.last_draw = 0.0
        self.shown = False
        self.line_printed = False
        self._rich = None  # the terminal's bar, made when first drawn
        self._task = None

    # runner.run calls progress(sim) at every output, step(sim) after every step
    def __call__(self, sim) -> None:
        self.step(sim)

    def step(self, sim) -> None:
        now = time.perf_counter()
        if self.first is None:
            self.first = (now, sim.time, sim.steps)
            return
        if (
            now - self.t0 < self.delay
            or now - self.first[0] < min(self.delay, MEASURE)
            or now - self.last_draw < self.refresh
        ):
            return
        self.last_draw = now
        if self.tty:
            self._bar(sim, now)
        elif not self.line_printed:
            self.line_printed = True
            print(self._text(sim, now), file=self.stream, flush=True)

    def _rates(self, sim, now):
        w0, t0, n0 = self.first
        dt_wall = max(now - w0, 1e-9)
        steps_s = (sim.steps - n0) / dt_wall
        sim_rate = (sim.time - t0) / dt_wall
        end = sim.scenario.time.end
        left = (end - sim.time) / sim_rate if sim_rate > 0 else float("inf")
        return steps_s, left, end

    def _eta(self, left: float) -> str:
        return (
            "time left unknown"
            if left == float("inf")
            else f"{_duration(left)} left"
            if left < 1
            else f"about {_duration(left)} left"
        )

    def _text(self, sim, now) -> str:
        """The quiet line of a log."""
        steps_s, left, end = self._rates(sim, now)
        name = self.label or sim.scenario.name
        return (
            f"{name}: t = {sim.time:.4g} / {end:g} s after {now - self.t0:.1f} s, "
            f"{steps_s:.0f} steps/s, {self._eta(left)}"
        )

    def _bar(self, sim, now):
        steps_s, left, end = self._rates(sim, now)
        if self._rich is None:
            # no auto-refresh thread: the bar is drawn here, at most every `refresh` seconds;
            # transient: it is cleared when the run ends
            console = Console(file=self.stream, force_terminal=True)
            self._rich = RichProgress(
                TextColumn("{task.description}", markup=False),
                BarColumn(bar_width=WIDTH),
                TextColumn(
                    "t {task.fields[t]}   {task.fields[rate]}   {task.fields[eta]}", markup=False
                ),
                console=console,
                auto_refresh=False,
                transient=True,
                redirect_stdout=False,
                redirect_stderr=False,
            )
            self._rich.start()
            self._task = self._rich.add_task(
                self.label or sim.scenario.name,
                total=end if end > 0 else 1.0,
                t="",
                rate="",
                eta="",
            )
        done = min(max(sim.time, 0.0), end) if end > 0 else 1.0
        self._rich.update(
            self._task,
            completed=done,
            t=f"{sim.time:.4g} / {end:g} s",
            rate=f"{steps_s:.0f} steps/s",
            eta=self._eta(left),
            refresh=True,
        )
        self.shown = True

    def close(self, sim=None, status: str = "ok") -> None:
        if self._rich is not None:
            self._rich.stop()
            self._rich = None
        self.shown = False

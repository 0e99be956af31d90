"""What every guided lesson shares: goal, predict, run, observe, explain, extend.

A lesson is one file, lessons/NN_name.py (an installed package carries the folder as
sandbox/lessons_data/), that defines `LESSON`, an instance of a `Lesson` subclass, and ends with

    if __name__ == "__main__":
        raise SystemExit(main(LESSON))

so that it runs as `python lessons/NN_name.py [--quick] [--no-input] [--out DIR]` and as
`sandbox lesson N`. The subclass gives:

* number, name (the NN and name of its file), title, goal, question and choices (the
  prediction the learner is asked for before anything runs);
* run(ctx): runs its scenes through `ctx.compare` (sandbox compare: variants side by side, a
  labelled video, compare.csv / compare.json), `ctx.run` (one scene) or sandbox.study, draws its
  plots with `ctx.figure`, and returns the measured outcome, a dict of plain numbers;
  `ctx.quick` says whether to run small (a coarser grid, a shorter end time: `ctx.pick(full,
  quick)`);
* observe(m): an Observation made from those numbers only: the headline (the phenomenon, in
  numbers, printed first), a table, the findings (each a sentence computed from the numbers and
  whether it agrees with what the lesson teaches: where a measurement contradicts the lesson, the
  sentence says what was measured) and the choice the measurement supports;
* explain(m, observation): the physics behind it (it may pick its words by what was measured);
* extend(m): one thing to try next, as a runnable command.

The learner is asked for the prediction on stdin only where stdin is a terminal and --no-input
is not given: a lesson in a script, a pipe or CI never waits for input. Everything printed also
goes to OUT/report.txt; OUT/lesson.json holds the measured outcome, the findings, the prediction
and the files (OUT defaults to output/lessons/NN_name/).

A new lesson is one more file, found by its name (nothing else to register): for example

    class EarthDam(Lesson):
        number, name, title = 7, "earth_dam", "Capstone: seepage through an earth dam"
        goal, question, choices, explanation = "...", "...", {"a": "...", "b": "..."}, "..."
        def run(self, ctx):
            cmp = ctx.compare("earth_dam", "earth_dam", [("phases.dam.material.cohesion",
                              [20, 5])], ctx.pick([], ["domain.cells=[48,16]"]))
            return {"front": cmp.get("5").metrics["..."], ...}
        def observe(self, m):
            return Observation([f"... {num(m['front'])} ..."], findings=[Finding(...)])
        def extend(self, m):
            return Extension("...", "sandbox run earth_dam --set ...")
    LESSON = EarthDam()

Lessons sit above the runner, compare and study, below the command line (the layers
of docs/index.md#layout).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
import json
import math
import re
import signal
import sys
import textwrap
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from sandbox.atomic import write_bytes, write_text

if TYPE_CHECKING:  # numpy is imported where it is used (a lesson's list starts fast)
    import numpy as np

EXIT_OK, EXIT_BAD_INPUT, EXIT_UNSTABLE, EXIT_INTERRUPTED = 0, 2, 3, 130
WIDTH = 92  # wrap width of the printed text
PATTERN = "[0-9][0-9]_*.py"


# ----------------------------------------------------------------------------- what a lesson says
@dataclass
class Finding:
    """One measured statement: `text` is made from the numbers; `agrees` says whether the
    measurement agrees with what the lesson teaches (the tests check it does at --quick)."""

    key: str
    text: str
    agrees: bool


@dataclass
class Observation:
    headline: list[str]  # the phenomenon in numbers: printed first
    table: list[str] = field(default_factory=list)
    findings: list[Finding] = field(default_factory=list)
    answer: str | None = None  # the choice the measurement supports

    def finding(self, key: str) -> Finding:
        for f in self.findings:
            if f.key == key:
                return f
        raise KeyError(key)


@dataclass
class Extension:
    text: str
    command: str


class LessonStopped(Exception):
    """A run of the lesson went unstable or could not be built: the lesson stops there."""

    def __init__(self, status: str, message: str):
        super().__init__(message)
        self.status = status


class Lesson:
    number: int = 0
    name: str = ""
    title: str = ""
    goal: str = ""
    question: str = ""
    choices: dict[str, str] = {}
    explanation: str = ""

    @property
    def slug(self) -> str:
        return f"{self.number:02d}_{self.name}"

    def run(self, ctx: "Context") -> dict:
        raise NotImplementedError

    def observe(self, m: dict) -> Observation:
        raise NotImplementedError

    def explain(self, m: dict, obs: Observation) -> str:
        return self.explanation

    def extend(self, m: dict) -> Extension:
        raise NotImplementedError


# ----------------------------------------------------------------------------- numbers in words
def num(x, digits: int = 3) -> str:
    """A measured number for the text: 3 significant figures, exponent form when tiny or huge."""
    if x is None or isinstance(x, str):
        return "n/a" if x is None else x
    x = float(x)
    if not math.isfinite(x):
        return "n/a"
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e5:
        # a number with more integer digits than `digits` is rounded, not put in exponent
        # form (100 at 2 digits read "1e+02")
        return f"{x:.0f}" if abs(x) >= 10**digits else f"{x:.{digits}g}"
    return f"{x:.{max(digits - 1, 0)}e}".replace("e-0", "e-").replace("e+0", "e+")


def pct(x, digits: int = 2) -> str:
    """A fraction as a percentage: 0.153 -> '15%', 1.2 -> '120%', 8.7e-8 -> '8.7e-6%'."""
    if x is None or not math.isfinite(x):
        return "n/a"
    y = 100 * float(x)
    return f"{y:.{max(digits - 2, 0)}f}%" if abs(y) >= 10 else num(y, digits) + "%"


def ratio(a, b) -> float:
    """a / b, nan where it has no meaning."""
    try:
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        return math.nan
    if not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return math.nan
    return a / b


def times(r: float) -> str:
    """'12 times', '3.4 times' for a ratio above 1."""
    if not math.isfinite(r):
        return "n/a times"
    return f"{r:.0f} times" if r >= 10 else f"{r:.2g} times"


def compared(a, b, smaller: str = "smaller", larger: str = "larger", same: float = 0.05) -> str:
    """How a compares with b in words: 'N times smaller', 'N times larger' or 'about equal
    (within 5%)', from the numbers."""
    r = ratio(a, b)
    if not math.isfinite(r) or r <= 0:
        return f"not comparable ({num(a)} against {num(b)})"
    if abs(r - 1) <= same:
        return f"about the same (within {same:.0%})"
    return f"{times(1 / r)} {smaller}" if r < 1 else f"{times(r)} {larger}"


def duration(s: float) -> str:
    """Seconds in words: '42 s', '3.5 min', '2.4 hours', '3.1 days'."""
    if not math.isfinite(s):
        return "n/a"
    for unit, size in (("days", 86400), ("hours", 3600), ("min", 60)):
        if s >= 2 * size:
            return f"{s / size:.2g} {unit}"
    return f"{s:.2g} s"


def jsonable(value):
    import numpy as np

    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


# ----------------------------------------------------------------------------- measuring histories
def velocity(hist: dict, phase: str):
    """A phase's mass-averaged velocity per output, shape (n, 2), from history.csv's columns."""
    import numpy as np

    return np.stack([hist[f"{phase}.vx"], hist[f"{phase}.vy"]], axis=1)


def relative_speed(hist: dict, a: str, b: str):
    """|v_a - v_b| per output."""
    import numpy as np

    return np.linalg.norm(velocity(hist, a) - velocity(hist, b), axis=1)


def momentum(hist: dict, phases) -> "np.ndarray":
    """The phases' total momentum per output, inside the box plus what left through open
    sides, shape (n, 2)."""
    import numpy as np

    px = sum(hist[f"{p}.px"] + hist.get(f"{p}.outflow_px", 0.0) for p in phases)
    py = sum(hist[f"{p}.py"] + hist.get(f"{p}.outflow_py", 0.0) for p in phases)
    return np.stack([px, py], axis=1)


def fit_decay(t, y, lo: float = 0.03, hi: float = 0.95) -> float:
    """The time constant tau of y = y0 exp(-t / tau), fitted (least squares on log y) over the
    samples where y / y[0] lies in [lo, hi]; nan with fewer than three."""
    import numpy as np

    t, y = np.asarray(t, float), np.asarray(y, float)
    r = y / y[0] if len(y) and y[0] > 0 else np.zeros_like(y)
    use = (r >= lo) & (r <= hi)
    if use.sum() < 3:
        return math.nan
    slope = np.polyfit(t[use], np.log(r[use]), 1)[0]
    return -1.0 / slope if slope < 0 else math.inf


# ----------------------------------------------------------------------------- running scenes
@dataclass
class VariantOutcome:
    label: str
    values: dict  # key -> value (as given to --vary)
    status: str
    metrics: dict
    summary: dict
    history: dict  # history.csv as columns (numpy arrays)
    folder: Path


@dataclass
class Comparison:
    part: str
    record: dict
    variants: list[VariantOutcome]
    video: Path | None
    frames: list[Path]

    def get(self, value: str | None = None, **values) -> VariantOutcome:
        """The variant with the given value (one --vary key) or key=value pairs (dots in a key
        written as `__`: get(interaction__scheme="svf_node"))."""
        want = {k.replace("__", "."): str(v) for k, v in values.items()}
        for v in self.variants:
            if value is not None and str(value) in v.values.values() and not want:
                return v
            if want and all(v.values.get(k) == x for k, x in want.items()):
                return v
        raise KeyError(f"{self.part}: no variant {value or want}")


class Context:
    """What a lesson's run() works with: the output folder, quick or not, and helpers that run
    scenes, save frames and draw plots, each output recorded in `files`."""

    def __init__(
        self,
        lesson: Lesson,
        out: Path,
        quick: bool,
        arch: str = "cpu",
        say=print,
        progress: bool = True,
        bar=None,
    ):
        self.lesson, self.out, self.quick, self.arch = lesson, out, quick, arch
        self.say = say
        # a bar where a person watches; in a log the lesson's own lines say what ran.
        # `bar(label)`, if given, makes each run's bar (a notebook's: sandbox.notebook)
        self.bar = bar
        self.show_progress = bool(progress and (bar is not None or sys.stderr.isatty()))
        self.files: list[Path] = []
        self.videos: list[Path] = []
        self.plots: list[Path] = []
        self.frames: list[Path] = []

    def pick(self, full, quick):
        return quick if self.quick else full

    def progress(self, label: str):
        """A progress bar (or one line in a log) on stderr for a long run, or None."""
        if not self.show_progress:
            return None
        if self.bar is not None:
            return self.bar(label)
        from sandbox.progress import Progress

        return Progress(label=label)

    def _log_run(self, line: str) -> None:
        self.say("  ran " + line)

    def compare(
        self,
        part: str,
        scene: str,
        vary,
        overrides=(),
        *,
        video: bool = True,
        size=None,
        fps=None,
        color_by=None,
        probe=None,
    ) -> Comparison:
        """`sandbox compare SCENE --vary K=V1,V2 ... --set ...` into OUT/PART/, with the
        side-by-side video OUT/PART.mp4 and its first and last frames as PNGs.
        `vary` is [(key, [values])]; `probe(variant)`, if given, returns an object whose
        step(sim) is called after every step of that variant's run (and close() at its end)."""
        from sandbox.compare import run_compare
        from sandbox.observe import read_csv_table

        vary = [(k, [_text(v) for v in vals]) for k, vals in vary]
        folder = self.out / part
        path = self.out / f"{part}.mp4" if video else None
        kept: dict = {}

        def on_frame(img, t):
            if "first" not in kept:
                kept["first"] = img.copy()
            kept["last"] = img

        progress_for = None
        if probe is not None or self.bar is not None:

            def progress_for(v):
                bar = self.progress(f"{scene} [{v.label}]")
                return _Probed(probe(v), bar) if probe is not None else bar

        rec = run_compare(
            scene,
            vary,
            list(overrides),
            folder,
            video=path,
            size=size,
            fps=fps,
            color_by=color_by,
            quiet=not self.show_progress,
            log=self._log_run,
            on_frame=on_frame if video else None,
            progress_for=progress_for,
            arch=self.arch,
        )
        if rec["status"] == "interrupted":
            raise KeyboardInterrupt
        variants = []
        for r in rec["variants"]:
            vdir = folder / r["dir"]
            summ = (
                json.loads((vdir / "summary.json").read_text())
                if (vdir / "summary.json").is_file()
                else {}
            )
            hist = read_csv_table(vdir / "history.csv") if (vdir / "history.csv").is_file() else {}
            variants.append(
                VariantOutcome(
                    r["label"],
                    dict(c.split("=", 1) for c in r["changes"]),
                    r["status"],
                    r["metrics"],
                    summ,
                    hist,
                    vdir,
                )
            )
        for r, v in zip(rec["variants"], variants):
            if v.status != "ok":
                raise LessonStopped(
                    "unstable" if v.status == "unstable" else "error",
                    f"{scene} [{v.label}]: {v.status}: {r['message']}",
                )
        frames = []
        if video and path is not None and path.exists():
            self.videos.append(path)
            self.files.append(path)
            for which in ("first", "last"):
                if which in kept:
                    frames.append(self.save_image(f"{part}_{which}.png", kept[which]))
        self.files.append(folder / "compare.csv")
        return Comparison(part, rec, variants, path if video else None, frames)

    def run(self, part: str, scenario, overrides=()):
        """One scene (a name, a file or a Scenario) into OUT/PART/: runner.run's RunResult,
        its history kept in memory."""
        from sandbox import runner
        from sandbox.scenario import load_scenario

        scn = (
            scenario
            if not isinstance(scenario, (str, Path))
            else load_scenario(scenario, list(overrides))
        )
        res = runner.run(
            scn, self.out / part, arch=self.arch, progress=self.progress(f"{scn.name} [{part}]")
        )
        s = res.summary
        self._log_run(
            f"{scn.name} [{part}]: {res.status}, {s['steps']} steps, {s['wall_s']['total']:.1f} s"
        )
        if res.status == "interrupted":
            raise KeyboardInterrupt
        if res.status != "ok":
            raise LessonStopped(res.status, f"{scn.name} [{part}]: {res.message}")
        return res

    def save_image(self, name: str, rgb) -> Path:
        import numpy as np
        from PIL import Image

        buf = io.BytesIO()
        Image.fromarray(np.asarray(rgb, dtype=np.uint8)).save(buf, format="PNG")
        path = self.out / name
        write_bytes(path, buf.getvalue())
        self.frames.append(path)
        self.files.append(path)
        return path

    @contextlib.contextmanager
    def figure(self, name: str, ncols: int = 1, size=(6.4, 4.2)):
        """A matplotlib figure (no pyplot state) with `ncols` axes, saved as OUT/NAME.png."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=size, dpi=100)
        FigureCanvasAgg(fig)
        axes = fig.subplots(1, ncols, squeeze=True)
        yield fig, axes
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        path = self.out / (name if name.endswith(".png") else name + ".png")
        write_bytes(path, buf.getvalue())
        self.plots.append(path)
        self.files.append(path)


class _Probed:
    """A per-step probe in front of a progress bar (runner.run's progress protocol)."""

    def __init__(self, probe, inner):
        self.probe, self.inner = probe, inner

    def __call__(self, sim):
        if self.inner is not None:
            self.inner(sim)

    def step(self, sim):
        self.probe.step(sim)
        if self.inner is not None:
            self.inner.step(sim)

    def close(self):
        if hasattr(self.probe, "close"):
            self.probe.close()
        if self.inner is not None and hasattr(self.inner, "close"):
            self.inner.close()


def _text(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(_text(x) for x in v) + "]"
    return str(v)


# ----------------------------------------------------------------------------- predicting
def wants_input(no_input: bool, stdin) -> bool:
    """Ask only a person at a terminal: never with --no-input, never from a pipe or a file."""
    if no_input or stdin is None:
        return False
    try:
        return bool(stdin.isatty())
    except (AttributeError, ValueError, OSError):
        return False


def ask(choices: dict[str, str], stdin, say, tries: int = 3) -> str | None:
    """The learner's choice (a key of `choices`), or None: Enter, end of input or three
    answers that are not a choice skip it."""
    keys = list(choices)
    for _ in range(tries):
        say(f"Your prediction [{'/'.join(keys)}, Enter to skip]: ", end="")
        line = stdin.readline()
        if not line:
            say("")
            return None
        answer = line.strip().lower().rstrip(")")
        if not answer:
            return None
        if answer in choices:
            return answer
        say(f"  expected one of {', '.join(keys)}, found {line.strip()!r}")
    return None


# ----------------------------------------------------------------------------- the lesson's course
@dataclass
class LessonResult:
    lesson: str
    status: str
    outcome: dict
    observation: Observation | None
    prediction: str | None
    files: list[Path]
    out: Path
    report: str
    wall_s: float
    videos: list[Path] = field(default_factory=list)
    plots: list[Path] = field(default_factory=list)

    @property
    def exit_code(self) -> int:
        return {"ok": EXIT_OK, "unstable": EXIT_UNSTABLE, "interrupted": EXIT_INTERRUPTED}.get(
            self.status, EXIT_BAD_INPUT
        )


class _Report:
    """Prints and keeps a copy of everything printed, for OUT/report.txt."""

    def __init__(self, stream):
        self.stream, self.buf = stream, io.StringIO()

    def __call__(self, text: str = "", end: str = "\n") -> None:
        self.stream.write(text + end)
        self.stream.flush()
        self.buf.write(text + end)

    def para(self, text: str, indent: str = "  ") -> None:
        for i, block in enumerate(re.split(r"\n\s*\n", text.strip())):
            if i:
                self("")
            self(
                textwrap.fill(
                    " ".join(block.split()),
                    WIDTH,
                    initial_indent=indent,
                    subsequent_indent=indent,
                    break_on_hyphens=False,
                )
            )

    def item(self, text: str, indent: str = "  - ") -> None:
        self(
            textwrap.fill(
                " ".join(text.split()),
                WIDTH,
                initial_indent=indent,
                subsequent_indent=" " * len(indent),
                break_on_hyphens=False,
            )
        )


def default_out(lesson: Lesson) -> Path:
    return Path("output") / "lessons" / lesson.slug


def execute(
    lesson: Lesson,
    quick: bool = False,
    no_input: bool = False,
    out=None,
    arch: str = "cpu",
    stdin=None,
    stdout=None,
    progress: bool = True,
    prediction: str | None = None,
    bar=None,
) -> LessonResult:
    """Goal, predict, run, observe, explain, extend; the outcome also in OUT/lesson.json.
    `prediction`: the learner's choice made elsewhere (a notebook's widget), not asked for;
    `bar(label)`: each run's progress bar (Context)."""
    t0 = time.perf_counter()
    stdin = sys.stdin if stdin is None else stdin
    say = _Report(sys.stdout if stdout is None else stdout)
    out = Path(out) if out is not None else default_out(lesson)
    out.mkdir(parents=True, exist_ok=True)
    total = len(lesson_files())
    say(f"Lesson {lesson.number}{f' of {total}' if total >= lesson.number else ''}: {lesson.title}")
    say.para(f"Goal: {lesson.goal}", indent="")
    say.para(f"Predict: {lesson.question}", indent="")
    for k, text in lesson.choices.items():
        say.item(text, indent=f"  {k}) ")
    if prediction is not None:
        if prediction not in lesson.choices:
            raise ValueError(
                f"prediction: expected one of {', '.join(lesson.choices)}, found {prediction!r}"
            )
        say(f"  (predicted: {prediction}) {lesson.choices[prediction]})")
    elif wants_input(no_input, stdin):
        prediction = ask(lesson.choices, stdin, say)
    else:
        say(
            "  (not asked: "
            + ("--no-input" if no_input else "stdin is not a terminal")
            + "; think of your answer now)"
        )
    say(f"Run ({'--quick, a small size' if quick else 'full size'}), outputs in {out}:")
    ctx = Context(lesson, out, quick, arch=arch, say=say, progress=progress, bar=bar)
    status, m, obs = "ok", {}, None
    try:
        m = lesson.run(ctx)
    except LessonStopped as stop:
        status = stop.status if stop.status in ("unstable",) else "error"
        say(f"stopped: {stop}")
    except KeyboardInterrupt:
        status = "interrupted"
        say("interrupted")
    if status == "ok":
        obs = lesson.observe(m)
        say("")
        say("Measured:")
        for line in obs.headline:
            say.item(line)
        for v in ctx.videos:
            say(f"  video: {v}")
        if ctx.frames:
            say(f"  frames: {', '.join(str(p.name) for p in ctx.frames)} (in {out})")
        if ctx.plots:
            say(f"  plots: {', '.join(str(p.name) for p in ctx.plots)} (in {out})")
        say("")
        say("Observe:")
        for line in obs.table:
            if len(line) + 2 > WIDTH:  # a note under the table
                say.item(line, indent="  ")
            else:
                say("  " + line)
        for f in obs.findings:
            say.item(f.text, indent="  * " if f.agrees else "  ! ")
        if obs.answer is not None:
            right = lesson.choices.get(obs.answer, "")
            if prediction is None:
                say.item(f"The measurement supports {obs.answer}) {right}", indent="  > ")
            elif prediction == obs.answer:
                say.item(
                    f"You predicted {prediction}); the measurement agrees: {obs.answer}) {right}",
                    indent="  > ",
                )
            else:
                say.item(
                    f"You predicted {prediction}); the measurement supports {obs.answer}) {right}",
                    indent="  > ",
                )
        say("")
        say("Explain:")
        say.para(lesson.explain(m, obs))
        ext = lesson.extend(m)
        say("")
        say("Try next:")
        say.para(ext.text)
        say(f"    {ext.command}")
    wall = time.perf_counter() - t0
    record = {
        "lesson": lesson.slug,
        "number": lesson.number,
        "title": lesson.title,
        "quick": quick,
        "status": status,
        "prediction": prediction,
        "answer": obs.answer if obs else None,
        "findings": [asdict(f) for f in obs.findings] if obs else [],
        "headline": obs.headline if obs else [],
        "outcome": m,
        "files": [str(p.relative_to(out)) if _inside(p, out) else str(p) for p in ctx.files],
        "wall_s": wall,
    }
    write_text(out / "lesson.json", json.dumps(jsonable(record), indent=2) + "\n")
    write_text(out / "report.txt", say.buf.getvalue())
    return LessonResult(
        lesson.slug,
        status,
        m,
        obs,
        prediction,
        list(ctx.files),
        out,
        say.buf.getvalue(),
        wall,
        list(ctx.videos),
        list(ctx.plots),
    )


def _inside(p: Path, folder: Path) -> bool:
    try:
        p.resolve().relative_to(folder.resolve())
        return True
    except ValueError:
        return False


# ----------------------------------------------------------------------------- finding lessons
def lesson_dirs() -> list[Path]:
    """Folders holding the lessons: the project's lessons/, else the packaged copy."""
    here = Path(__file__).resolve().parent
    return [d for d in (here.parent / "lessons", here / "lessons_data") if d.is_dir()]


def lesson_files() -> dict[int, Path]:
    """{number: file} of every lesson, lessons/NN_name.py (the first folder wins)."""
    found: dict[int, Path] = {}
    for folder in lesson_dirs():
        for path in sorted(folder.glob(PATTERN)):
            found.setdefault(int(path.name[:2]), path)
    return dict(sorted(found.items()))


def load_lesson(number: int) -> Lesson:
    """The LESSON of lessons/NN_*.py (imported by its path; a KeyError if there is none)."""
    path = lesson_files()[number]
    mod_name = f"sandbox_lesson_{path.stem}"
    if mod_name in sys.modules:
        return sys.modules[mod_name].LESSON
    spec = importlib.util.spec_from_file_location(mod_name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[mod_name]
        raise
    return module.LESSON


def catalogue() -> list[Lesson]:
    return [load_lesson(n) for n in lesson_files()]


def listing() -> str:
    rows = catalogue()
    lines = ["Lessons, in teaching order (sandbox lesson N [--quick] [--no-input] [--out DIR]):"]
    width = max((len(les.slug) for les in rows), default=0)
    for les in rows:
        lines.append(f"  {les.number:>2}  {les.slug:<{width}}  {les.title}")
    return "\n".join(lines)


# ----------------------------------------------------------------------------- command line
def add_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--quick",
        action="store_true",
        help="a small size (a coarser grid, a shorter run): seconds, not minutes",
    )
    p.add_argument(
        "--no-input",
        action="store_true",
        help="do not ask for a prediction (scripts, CI; also when stdin is not a terminal)",
    )
    p.add_argument("--out", metavar="DIR", help="output folder (default: output/lessons/NN_name)")
    p.add_argument("--arch", default="cpu", help="Taichi backend: cpu (default), gpu, cuda, vulkan")
    p.add_argument("--quiet", action="store_true", help="no progress bars on stderr")
    p.add_argument(
        "--notebook",
        metavar="DIR",
        help="run nothing: write the lesson as a Jupyter notebook DIR/NN_name.ipynb "
        "(at the small size with --quick; docs/jupyter.md)",
    )


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def start(lesson: Lesson, args) -> int:
    """Run a lesson from parsed flags (sandbox lesson N, python lessons/NN_name.py), or with
    --notebook write it as a notebook."""
    if getattr(args, "notebook", None):
        from sandbox.lesson_notebook import write_notebooks

        return write_notebooks([lesson], Path(args.notebook), args.quick, args.arch, args.out)
    from sandbox.model import arch_problem

    if arch_problem(args.arch):
        print(arch_problem(args.arch), file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(args.out) if args.out else default_out(lesson)
    from sandbox.atomic import make_out_dir

    problem = make_out_dir(out)
    if problem:
        print(problem, file=sys.stderr)
        return EXIT_BAD_INPUT
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        res = execute(
            lesson,
            quick=args.quick,
            no_input=args.no_input,
            out=out,
            arch=args.arch,
            progress=not args.quiet,
        )
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    return res.exit_code


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # usage errors are bad input: exit 2, one line
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def main(lesson: Lesson, argv=None) -> int:
    """The command line of one lesson file: python lessons/NN_name.py [--quick] ..."""
    p = _Parser(
        prog=f"lessons/{lesson.slug}.py",
        description=f"Lesson {lesson.number}: {lesson.title}. {lesson.goal}",
    )
    add_flags(p)
    return start(lesson, p.parse_args(argv))


# ----------------------------------------------------------------------------- the lessons' page
# `sandbox lesson all --write docs/lessons.md [--quick] [--only N]`: every lesson run with no
# input, and a page of what each measured (its headline, every number of its outcome, each
# finding's verdict) at full size and at --quick. The records are merged into a store beside
# the page, as `sandbox verify --write` does (verify.merge_store): a quick write replaces the
# quick records and keeps the full ones, an --only write the other lessons'.
PAGE_SIZES = ("full", "quick")


def flatten(value, prefix: str = "") -> dict:
    """The figures of a measured outcome by their dotted path (list items by index): numbers,
    text and booleans, in the outcome's order."""
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    if isinstance(value, (list, tuple)):
        out = {}
        for i, v in enumerate(value):
            out.update(flatten(v, f"{prefix}[{i}]"))
        return out
    return {prefix or "value": value}


def page_record(rec: dict) -> dict:
    """What the page keeps of one lesson.json: its status, headline, findings and figures."""
    size = "quick" if rec["quick"] else "full"
    return {
        "name": f"{rec['lesson']}:{size}",
        "lesson": rec["lesson"],
        "number": rec["number"],
        "title": rec["title"],
        "size": size,
        "status": rec["status"],
        "headline": list(rec.get("headline") or []),
        "answer": rec.get("answer"),
        "findings": list(rec.get("findings") or []),
        "figures": flatten(rec.get("outcome") or {}),
        "wall_s": rec.get("wall_s"),
    }


def page_names(lessons: list[Lesson]) -> list[str]:
    return [f"{les.slug}:{size}" for les in lessons for size in PAGE_SIZES]


def _cell(x) -> str:
    text = num(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else str(x)
    return text.replace("|", "\\|").replace("\n", " ")


def lessons_page(
    store: dict, lessons: list[Lesson], command: str = "sandbox lesson all --write docs/lessons.md"
) -> str:
    """The page: per lesson (every lesson there is, measured or not) its headline at each size,
    each finding's verdict beside the other size's, and every figure of its outcome."""
    from sandbox.verify import session_lines

    records, sessions = store["records"], store["sessions"]
    lines = [
        "# Lessons: what each one measured",
        "",
        f"Written by `{command}` (full size) and the same with `--quick` (the quick "
        "column): every lesson run with no input, its figures read from the lesson.json it "
        "wrote (sandbox/lesson.py). A run with `--quick` or `--only N` replaces those "
        "records and keeps the others as last measured (the records: the .json of the "
        "same name beside this page); each column names the run that measured it. A "
        "finding agrees where the measurement agrees with what the lesson teaches; where "
        "it does not, its sentence says what was measured.",
        "",
        "The runs behind this page:",
        "",
    ]
    lines += session_lines(sessions) + [""]
    lines += ["| lesson | full size | `--quick` |", "|---|---|---|"]

    def brief(r):
        if r is None:
            return "not measured"
        agree = sum(bool(f["agrees"]) for f in r["findings"])
        wall = r.get("wall_s")
        return (
            f"{r['status']}, {agree} of {len(r['findings'])} findings agree"
            + (f", {wall:.0f} s" if isinstance(wall, (int, float)) else "")
            + f" (run {r['session']})"
        )

    for les in lessons:
        full, quick = (records.get(f"{les.slug}:{s}") for s in PAGE_SIZES)
        lines.append(f"| {les.number}: {_cell(les.title)} | {brief(full)} | {brief(quick)} |")
    lines.append("")
    for les in lessons:
        recs = {s: records.get(f"{les.slug}:{s}") for s in PAGE_SIZES}
        lines += [
            f"## Lesson {les.number}: {les.title}",
            "",
            f"`sandbox lesson {les.number} --no-input` (full size), `sandbox lesson "
            f"{les.number} --quick --no-input`.",
            "",
        ]
        for size, r in recs.items():
            label = "Full size" if size == "full" else "`--quick`"
            if r is None:
                lines += [f"**{label}:** not measured.", ""]
                continue
            lines += [f"**{label}** (run {r['session']}, {r['status']}):", ""]
            lines += [f"- {h}" for h in r["headline"]] or ["- (no headline: the lesson stopped)"]
            if r.get("answer"):
                lines.append(
                    f"- the measurement supports {r['answer']}) {les.choices.get(r['answer'], '')}"
                )
            lines.append("")
        keys = list(dict.fromkeys(f["key"] for r in recs.values() if r for f in r["findings"]))
        if keys:
            lines += ["| finding | full size | `--quick` |", "|---|---|---|"]
            for k in keys:
                cells = []
                for r in recs.values():
                    f = next((f for f in (r or {}).get("findings", ()) if f["key"] == k), None)
                    cells.append(
                        ""
                        if f is None
                        else ("agrees: " if f["agrees"] else "**disagrees**: ") + _cell(f["text"])
                    )
                lines.append(f"| {k} | {cells[0]} | {cells[1]} |")
            lines.append("")
        names = list(dict.fromkeys(k for r in recs.values() if r for k in r["figures"]))
        if names:
            lines += [
                "<details><summary>Every figure of the measured outcome (lesson.json)</summary>",
                "",
                "| figure | full size | `--quick` |",
                "|---|---|---|",
            ]
            for k in names:
                vals = [
                    _cell(r["figures"][k]) if r and k in r["figures"] else "" for r in recs.values()
                ]
                lines.append(f"| {_cell(k)} | {vals[0]} | {vals[1]} |")
            lines += ["", "</details>", ""]
    return "\n".join(lines)


def write_all(
    numbers: list[int] | None,
    quick: bool,
    write: Path | None,
    arch: str = "cpu",
    out: Path | None = None,
    progress: bool = True,
    stdout=None,
) -> tuple[str, int]:
    """Run the lessons (`numbers`, else every one) with no input, each into OUT/NN_name
    (default output/lessons/NN_name), and with `write` merge their records into the page's
    store and write the store and the page, each whole. The page's text and the exit code
    (the worst lesson's: 0 when every lesson ran to its end)."""
    from sandbox.verify import git_commit, load_store, merge_store, session, store_path

    lessons = catalogue()
    chosen = [les for les in lessons if numbers is None or les.number in numbers]
    commit = git_commit()
    t0 = time.perf_counter()
    records, code = [], EXIT_OK
    for les in chosen:
        folder = (Path(out) / les.slug) if out is not None else default_out(les)
        res = execute(
            les, quick=quick, no_input=True, out=folder, arch=arch, stdout=stdout, progress=progress
        )
        code = max(code, res.exit_code)
        if res.status == "interrupted":
            break
        records.append(page_record(json.loads((res.out / "lesson.json").read_text())))
    scope = ("--only " + " ".join(map(str, numbers)) if numbers else "every lesson") + (
        ", --quick" if quick else ", full size"
    )
    run = session(quick, None, len(records), time.perf_counter() - t0, commit, scope=scope)
    store = merge_store(
        load_store(write) if write is not None else None, records, run, page_names(lessons)
    )
    command = "sandbox lesson all" + (f" --write {write}" if write is not None else "")
    text = lessons_page(store, lessons, command)
    if write is not None and records:
        Path(write).parent.mkdir(parents=True, exist_ok=True)
        write_text(store_path(write), json.dumps(jsonable(store), indent=1) + "\n")
        write_text(write, text)
    return text, code

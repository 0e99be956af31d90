"""The `sandbox` command line: run, render, compare, validate, list, study, bench, play,
lesson, verify.

Exit codes: 0 ok, 2 bad input (one line per problem, no traceback), 3 unstable, 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import sys
from pathlib import Path

EXIT_OK, EXIT_BAD_INPUT, EXIT_UNSTABLE, EXIT_INTERRUPTED = 0, 2, 3, 130


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors are bad input too: exit 2, one line
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m or not all(16 <= int(g) <= 4096 for g in m.groups()):
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT in pixels, each 16 to 4096 (such as 768x384), found {text!r}"
        )
    return int(m.group(1)), int(m.group(2))


def _fps(text: str) -> int:
    if not text.strip().isdigit() or not 1 <= int(text) <= 120:
        raise argparse.ArgumentTypeError(
            f"expected frames per second, an integer from 1 to 120, found {text!r}"
        )
    return int(text)


def _range(text: str, auto: bool = False):
    if auto and text.strip() == "auto":
        return "auto"
    parts = text.split(",")
    try:
        lo, hi = (float(x) for x in parts)
        ok = lo < hi and all(map(math.isfinite, (lo, hi)))
    except ValueError:
        ok = False
    if not ok:
        extra = ", or auto (the range over the snapshots)" if auto else ""
        raise argparse.ArgumentTypeError(
            f"expected LO,HI with LO < HI (such as 0,2e4){extra}, found {text!r}"
        )
    return lo, hi


def _video_path(text: str) -> Path:
    from sandbox.video import check_path

    problem = check_path(text)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return Path(text)


def _png_path(text: str) -> Path:
    p = Path(text)
    if p.suffix.lower() != ".png":
        raise argparse.ArgumentTypeError(f"expected a file name ending in .png, found {text!r}")
    if p.parent.exists() and not p.parent.is_dir():
        raise argparse.ArgumentTypeError(f"{p.parent} is not a folder")
    return p


def _render_flags(p, auto_range: bool, what: str) -> None:
    from sandbox.methods import color_modes

    p.add_argument(
        "--video", type=_video_path, metavar="PATH", help=f"{what} (.mp4: H.264, yuv420p; or .gif)"
    )
    p.add_argument(
        "--color-by",
        choices=color_modes.names(),
        metavar="Q",
        help="colour particles by "
        + ", ".join(color_modes.names())
        + " (default: the scene's render.color_by)",
    )
    p.add_argument(
        "--size",
        type=_size,
        metavar="WxH",
        help="frame size in pixels, rounded to multiples of 16 (default: the scene's render.size)",
    )
    p.add_argument(
        "--fps",
        type=_fps,
        metavar="N",
        help="frames per second of the video (default: the scene's render.fps); "
        "one frame per output interval",
    )
    p.add_argument(
        "--grid",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="draw the cell lines (default: the scene's render.grid_lines)",
    )
    p.add_argument(
        "--range",
        type=(lambda t: _range(t, auto=True)) if auto_range else _range,
        metavar="LO,HI",
        dest="color_range",
        help="colour scale of --color-by"
        + (" (or auto: over the snapshots)" if auto_range else "")
        + " (default: fixed from the scene, see docs/rendering.md)",
    )
    _phases_flag(p)


def _phases_flag(p) -> None:
    p.add_argument(
        "--phases",
        type=_phase_list,
        metavar="A,B",
        help="the phases to draw, in drawing order, the last on top (default: all, "
        "fixed ones behind); e.g. a saturated soil with its pore water: "
        "--phases water,soil, or --phases soil --color-by saturation",
    )


def _phase_list(text: str) -> tuple[str, ...]:
    names = tuple(t.strip() for t in text.split(","))
    if not all(names) or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(
            f"expected distinct phase names separated by commas, found {text!r}"
        )
    return names


def _phases_problem(scn, names) -> str | None:
    """--phases naming a phase the scene lacks: the one line to print (exit 2)."""
    known = [ph.name for ph in scn.phases]
    bad = [n for n in names or () if n not in known]
    if bad:
        return (
            f"--phases: expected names of {scn.name}'s phases ({', '.join(known)}), "
            f"found {', '.join(map(repr, bad))}"
        )
    return None


def _run_flags(parser, set_help: str, out_default: str) -> None:
    """The flags every command that runs a scenario takes."""
    parser.add_argument("scenario", help="a scenario file, or the name of a shipped scenario")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY.PATH=VALUE", help=set_help
    )
    parser.add_argument("--out", metavar="DIR", help=f"output folder (default: {out_default})")
    parser.add_argument(
        "--arch", default="cpu", help="Taichi backend: cpu (default), gpu, cuda, vulkan"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar or line")


def version_text() -> str:
    """`sandbox --version`: the installed distribution's version (its metadata), or, where
    this copy runs uninstalled (from a checkout on PYTHONPATH), the package's own
    __version__; and where the package was imported from."""
    from importlib import metadata

    import sandbox

    try:
        version = metadata.version("mpm-sandbox")
    except metadata.PackageNotFoundError:
        version = f"{sandbox.__version__} (not installed)"
    return f"sandbox {version} ({Path(sandbox.__file__).resolve().parent})"


class _Version(argparse.Action):
    """--version: version_text() on one line (argparse's own action wraps it), exit 0."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_text())
        parser.exit(EXIT_OK)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="sandbox", description="Multiphase MPM teaching sandbox.")
    p.add_argument(
        "--version", action=_Version, help="the version installed, and where it runs from"
    )
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("run", help="run a scenario to history.csv and summary.json")
    _run_flags(
        r,
        set_help="override a scenario value (dotted path; phases by name or index)",
        out_default="output/<name>",
    )
    _render_flags(r, auto_range=False, what="write a video of the run")
    r.add_argument(
        "--snapshots",
        action="store_true",
        help="keep the particle arrays of every output (OUT/snapshots/*.npz), to "
        "render later with `sandbox render` (--video and --vtk keep them too)",
    )
    r.add_argument(
        "--vtk",
        action="store_true",
        help="write a .vtu per output and a .pvd collection (OUT/vtk/) for ParaView",
    )

    rr = sub.add_parser(
        "render", help="draw a run's (or a comparison's) snapshots again, without simulating"
    )
    rr.add_argument("folder", help="a run's output folder (with snapshots/) or a compare folder")
    _render_flags(rr, auto_range=True, what="the video to write (default: FOLDER/render.mp4)")
    rr.add_argument(
        "--still",
        type=_png_path,
        metavar="PATH",
        help="draw the last snapshot of a run's folder as a .png (and no video unless --video)",
    )
    rr.add_argument(
        "--vtk",
        action="store_true",
        help="write .vtu files and a .pvd from the snapshots (FOLDER/vtk/)",
    )

    cp = sub.add_parser("compare", help="run variants of a scene side by side")
    _run_flags(cp, set_help="an override for every variant", out_default="output/compare_<name>")
    cp.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="KEY=V1,V2",
        help="a --set key and the values to compare (several: every combination)",
    )
    _render_flags(cp, auto_range=True, what="write a side-by-side video of the variants")
    cp.add_argument(
        "--snapshots",
        action="store_true",
        help="keep every variant's snapshots (to compose the video later with "
        "`sandbox render OUT`)",
    )
    cp.add_argument("--vtk", action="store_true", help="a .vtu series for every variant")

    v = sub.add_parser("validate", help="check scenario files without running them")
    v.add_argument("files", nargs="+")
    v.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE")

    li = sub.add_parser(
        "list",
        help="the shipped scenarios and what each shows (or a registry's table: schemes, materials, anti-locking methods, observers, colour modes)",
    )
    li.add_argument(
        "what",
        nargs="?",
        default="scenarios",
        choices=(
            "scenarios",
            "schemes",
            "materials",
            "anti_locking",
            "observers",
            "color_modes",
            "cli",
        ),
        help="scenarios (default); schemes: what interaction.scheme may name; materials: the "
        "material models and their parameters; anti_locking: what anti_locking_method may name; "
        "observers: what `metrics:` may name, their parameters and figures; color_modes: what "
        "--color-by may name; cli: every command and its arguments (each Markdown, as docs/ "
        "has it)",
    )
    li.add_argument(
        "--write",
        metavar="PAGE",
        help="write the registry's table into PAGE between its markers (<!-- sandbox list WHAT "
        "--> and <!-- end of sandbox list WHAT -->) instead of printing it",
    )

    b = sub.add_parser(
        "bench",
        help="throughput against Taichi's mpm88, the cost of each "
        "effect, start-up times (a table and bench.json)",
    )
    b.add_argument(
        "--quick",
        action="store_true",
        help="small sizes and short timings (a check that every row runs)",
    )
    b.add_argument(
        "--out", default="output/bench", help="folder for bench.json (default: output/bench)"
    )
    b.add_argument("--arch", default="cpu", help="Taichi backend (default: cpu)")
    b.add_argument(
        "--threads", type=int, metavar="N", help="CPU threads (default: Taichi's, all cores)"
    )
    b.add_argument(
        "--profile",
        action="store_true",
        help="Taichi's kernel profiler: each row's time per loop into bench.json",
    )
    b.add_argument(
        "--only",
        metavar="GROUP[,GROUP]",
        help="only these groups' rows (like_for_like, mpm88, fluid, mixture, "
        "stiff_drag, dam_break, render); no start-up times",
    )
    b.add_argument(
        "--write",
        metavar="PAGE",
        help="also write the run's results as a markdown page (such as "
        "docs/bench.md), from exactly what it wrote to bench.json",
    )
    b.add_argument(
        "--page-from",
        metavar="BENCH_JSON",
        help="run nothing: the page of this bench.json (to --write PAGE, else printed)",
    )

    pl = sub.add_parser(
        "play",
        help="the scene in a window: switch the scheme, anti-locking, "
        "the volume constraint and mu while it runs",
    )
    pl.add_argument("scenario", help="a scenario file, or the name of a shipped scenario")
    pl.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="override a scenario value (dotted path; phases by name or index)",
    )
    pl.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="KEY=V1,V2",
        help="variants side by side in one window, stepped in lockstep, every switch "
        "applying to each (a --set key and its values, as compare takes them)",
    )
    pl.add_argument(
        "--size",
        type=_size,
        metavar="WxH",
        help="window size in pixels, rounded to multiples of 16 (default: the scene's "
        "render.size; with --vary, a panel that size, scaled so the row fits 1600)",
    )
    pl.add_argument(
        "--out",
        metavar="DIR",
        help="folder for screenshots and videos (default: output/play_<name>)",
    )
    pl.add_argument(
        "--arch", default="cpu", help="Taichi backend: cpu (default), gpu, cuda, vulkan"
    )
    pl.add_argument(
        "--record",
        action="store_true",
        help="record a video from the first frame (v stops it; so does quitting)",
    )
    pl.add_argument(
        "--frames", type=int, metavar="N", help="quit after N frames (for scripted checks)"
    )
    _phases_flag(pl)

    st = sub.add_parser("study", help="studies over many runs (convergence rates)")
    stsub = st.add_subparsers(dest="study", required=True, parser_class=_Parser)
    c = stsub.add_parser(
        "convergence",
        help="sweep h and d_p/h, fit gamma and delta (docs/theory/references.md#the-error-measure)",
    )
    c.add_argument(
        "scenario",
        nargs="?",
        default="drag_relaxation",
        help="a scenario with a drag_relaxation metric (default: drag_relaxation)",
    )
    c.add_argument(
        "--schemes",
        default="bangbang_node,svf_node",
        metavar="S1,S2",
        help="interaction schemes to compare (default: bangbang_node,svf_node)",
    )
    c.add_argument(
        "--cells",
        default="16,32,64",
        metavar="N1,N2",
        help="h sweep: cells per unit length, h = 1/N (default: 16,32,64)",
    )
    c.add_argument(
        "--ppc",
        default="1,2,3,4",
        metavar="K1,K2",
        help="d_p/h sweep: particles per cell (default: 1,2,3,4)",
    )
    c.add_argument(
        "--fixed-cells",
        type=int,
        metavar="N",
        help="N of the ppc sweep (default: the middle of --cells)",
    )
    c.add_argument(
        "--fixed-ppc",
        type=int,
        default=2,
        metavar="K",
        help="particles per cell of the h sweep (default: 2)",
    )
    c.add_argument("--phase", help="whose E2 is used (default: the metric's alpha)")
    c.add_argument(
        "--jobs",
        type=int,
        metavar="J",
        help="parallel processes (default: min(CPUs, runs); 1 runs in-process)",
    )
    c.add_argument("--out", metavar="DIR", help="output folder (default: output/study_<name>)")
    c.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="an override added to every run (such as time.end=0.2)",
    )

    vf = sub.add_parser(
        "verify",
        help="run the measurements behind the measured tables of docs/ and write them as a page",
    )
    vf.add_argument(
        "--write",
        metavar="PATH",
        help="write the page there (such as docs/verification.md; default: print "
        "it), and its records beside it (.json): the entries not run keep "
        "their rows",
    )
    vf.add_argument(
        "--quick",
        action="store_true",
        help="the small subset (a few fast runs; sandbox verify --list marks them)",
    )
    vf.add_argument(
        "--only",
        action="append",
        default=[],
        metavar="NAME",
        help="run this entry alone (again for more; --list names them)",
    )
    vf.add_argument(
        "--list",
        action="store_true",
        help="the entries: name, command, metrics, guarding test and tier",
    )
    vf.add_argument(
        "--out",
        metavar="DIR",
        help="keep each run's outputs in DIR/NAME (default: a temporary folder)",
    )
    vf.add_argument("--arch", default="cpu", help="Taichi backend (default: cpu)")
    vf.add_argument(
        "--page-only",
        action="store_true",
        help="with --write PAGE: write PAGE again from its records (PAGE's .json), running nothing",
    )
    vf.add_argument(
        "--accept",
        metavar="WHY",
        help="with --write: record a figure worse than its record, with this sentence why "
        "(the page shows it); without it a worse figure is not recorded and the exit is 1",
    )
    vf.add_argument(
        "--noise-from",
        metavar="STORE",
        help="with --page-only --write PAGE: measure each figure's run-to-run noise against "
        "STORE, the records of a second run of the same entries (docs/verification-guide.md)",
    )

    from sandbox.lesson import add_flags

    ls = sub.add_parser(
        "lesson",
        help="a guided lesson: goal, predict, run, observe, explain, extend (without N: the list)",
    )
    ls.add_argument(
        "number",
        nargs="?",
        type=_lesson_number,
        metavar="N",
        help="the lesson's number (sandbox lesson lists them), or all: every "
        "lesson with no input, one after another",
    )
    add_flags(ls)
    ls.add_argument(
        "--write",
        metavar="PAGE",
        help="with all: write what each lesson measured as a page (such as "
        "docs/lessons.md), its records beside it (.json); a --quick or --only "
        "run keeps the other records",
    )
    ls.add_argument(
        "--only",
        action="append",
        type=_lesson_number,
        default=[],
        metavar="N",
        help="with all: this lesson alone (again for more)",
    )
    return p


def _lesson_number(text: str) -> int | str:
    if text.strip() == "all":
        return "all"
    if not text.strip().isdigit():
        raise argparse.ArgumentTypeError(
            f"expected a lesson number such as 1, or all, found {text!r}"
        )
    return int(text)


def _arch_refused(arch: str) -> bool:
    """An --arch this machine cannot run: the one-line reason on stderr, and True."""
    from sandbox.model import arch_problem

    problem = arch_problem(arch)
    if problem is None and arch != "cpu":
        from sandbox.engine.runtime import arch_unavailable

        problem = arch_unavailable(arch)
    if problem:
        print(problem, file=sys.stderr)
    return bool(problem)


def _load(source, overrides):
    from sandbox.scenario import ScenarioError, load_scenario

    try:
        return load_scenario(source, overrides), None
    except ScenarioError as err:
        return None, str(err)


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def cmd_run(args) -> int:
    scn, err = _load(args.scenario, args.set)
    if err:
        print(err, file=sys.stderr)
        return EXIT_BAD_INPUT
    if _arch_refused(args.arch):
        return EXIT_BAD_INPUT
    from sandbox.progress import Progress
    from sandbox.runner import Outputs, render_options_for, run

    out = Path(args.out) if args.out else Path("output") / scn.name
    from sandbox.atomic import make_out_dir

    problem = make_out_dir(out)
    if problem:
        print(problem, file=sys.stderr)
        return EXIT_BAD_INPUT
    signal.signal(signal.SIGTERM, _interrupt)  # SIGTERM stops a run as cleanly as Ctrl-C does
    if _phases_problem(scn, args.phases):
        print(_phases_problem(scn, args.phases), file=sys.stderr)
        return EXIT_BAD_INPUT
    outputs = Outputs(
        snapshots=args.snapshots,
        vtk=args.vtk,
        video=args.video,
        fps=args.fps,
        render=render_options_for(
            scn,
            color_by=args.color_by,
            size=args.size,
            grid=args.grid,
            color_range=args.color_range,
            phases=args.phases,
        ),
    )
    try:
        res = run(
            scn, out, arch=args.arch, progress=None if args.quiet else Progress(), outputs=outputs
        )
    except ValueError as exc:  # a scene the loader accepts but the engine cannot build
        print(f"{scn.source}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    s = res.summary
    line = (
        f"{scn.name}: {res.status}: {s['steps']} steps to t = {s['time']:.6g}, "
        f"dt {s['dt']:.3g} ({s['dt_limit']}), {s['wall_s']['total']:.1f} s; -> {out}"
    )
    print(line)
    from sandbox.engine.interaction import regime_line

    for r in s.get("seepage_regime", ()):
        print(f"{scn.name}: {regime_line(r)}")
    for w in s["warnings"]:
        print(f"warning: {w}", file=sys.stderr)
    if s["metrics"]:
        print("metrics: " + json.dumps(s["metrics"]))
    _print_outputs(s.get("outputs"), out)
    if res.status != "ok":
        print(res.message, file=sys.stderr)
    return res.exit_code


def _print_outputs(o: dict | None, out: Path) -> None:
    if not o:
        return
    if o.get("snapshots"):
        print(f"snapshots: {o['snapshots']} in {out / o['snapshot_dir']}")
    if o.get("vtk"):
        print(f"vtk: {out / o['vtk']}")
    if o.get("video"):
        ms = o.get("render_ms_per_frame")
        print(
            f"video: {o['video']} ({o['frames']} frames, {o['size'][0]}x{o['size'][1]} at "
            f"{o['fps']} fps" + (f"; {ms:.1f} ms to draw a frame" if ms else "") + ")"
        )


def cmd_render(args) -> int:
    folder = Path(args.folder)
    if not folder.is_dir():
        print(
            f"{folder}: expected a run's output folder, found "
            f"{'a file' if folder.exists() else 'nothing'}",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    from sandbox import snapshots

    is_compare = (folder / "compare.json").is_file()
    if not is_compare and not snapshots.list_snapshots(folder):
        print(
            f"{folder}: no snapshots (snapshots/snap_*.npz) to render; run with --video, "
            f"--snapshots or --vtk to keep them",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    signal.signal(signal.SIGTERM, _interrupt)
    if args.vtk:
        if is_compare:
            print(
                "--vtk: expected a run's folder; a compare folder's variants are run "
                "folders (FOLDER/<variant>)",
                file=sys.stderr,
            )
            return EXIT_BAD_INPUT
        from sandbox.render import vtk_folder

        info = vtk_folder(folder)
        print(f"vtk: {info['files']} files, {info['pvd']}")
        if args.video is None:
            return EXIT_OK
    if args.still is not None:
        if is_compare:
            print(
                "--still: expected a run's folder; a compare folder's variants are run "
                "folders (FOLDER/<variant>)",
                file=sys.stderr,
            )
            return EXIT_BAD_INPUT
        from sandbox.render import render_still

        try:
            info = render_still(
                folder,
                args.still,
                color_by=args.color_by,
                size=args.size,
                grid=args.grid,
                color_range=args.color_range,
                phases=args.phases,
            )
        except ValueError as err:
            print(f"{folder}: --{err}", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(
            f"still: {info['path']} (t = {info['time']:.6g} s, {info['size'][0]}x"
            f"{info['size'][1]}, colour by {info['color_by']})"
        )
        if args.video is None:
            return EXIT_OK
    video = args.video or folder / "render.mp4"
    flags = dict(
        color_by=args.color_by,
        size=args.size,
        fps=args.fps,
        grid=args.grid,
        color_range=args.color_range,
        phases=args.phases,
    )
    if is_compare:
        from sandbox.compare import CompareError, compose

        try:
            info = compose(folder, video, **flags)
        except (CompareError, ValueError) as err:
            print(f"{folder}: --{err}" if isinstance(err, ValueError) else err, file=sys.stderr)
            return EXIT_BAD_INPUT
    else:
        from sandbox.render import render_folder

        try:
            info = render_folder(folder, video, **flags)
        except ValueError as err:  # --phases naming a phase the run does not have
            print(f"{folder}: --{err}", file=sys.stderr)
            return EXIT_BAD_INPUT
    ms = info.get("render_ms_per_frame")
    print(
        f"video: {info['path']} ({info['frames']} frames, {info['size'][0]}x{info['size'][1]}"
        f" at {info['fps']} fps, colour by {info['color_by']}"
        + (f"; {ms:.1f} ms to draw a frame" if ms else "")
        + ")"
    )
    return EXIT_OK


def cmd_compare(args) -> int:
    from sandbox.compare import CompareError, make_variants, parse_vary
    from sandbox.scenario import ScenarioError

    try:
        vary = parse_vary(args.vary)
        variants = make_variants(args.scenario, vary, args.set)  # every variant checked first
    except (CompareError, ScenarioError) as err:
        print(err, file=sys.stderr)
        return EXIT_BAD_INPUT
    for v in variants:
        if _phases_problem(v.scenario, args.phases):
            print(_phases_problem(v.scenario, args.phases), file=sys.stderr)
            return EXIT_BAD_INPUT
    if _arch_refused(args.arch):
        return EXIT_BAD_INPUT
    from sandbox.compare import run_compare, table

    signal.signal(signal.SIGTERM, _interrupt)
    rec = run_compare(
        args.scenario,
        vary,
        args.set,
        args.out,
        video=args.video,
        color_by=args.color_by,
        size=args.size,
        fps=args.fps,
        grid=args.grid,
        color_range=args.color_range,
        snapshots=args.snapshots,
        vtk=args.vtk,
        arch=args.arch,
        quiet=args.quiet,
        phases=args.phases,
    )
    print(table(rec))
    for r in rec["variants"]:
        if r["status"] not in ("ok", "not run"):
            print(f"{r['label']}: {r['status']}: {r['message']}", file=sys.stderr)
    out = Path(rec["out_dir"])
    print(f"-> {out / 'compare.csv'}, {out / 'compare.json'}")
    v = rec.get("video")
    if v and v.get("frames"):
        print(
            f"video: {v['path']} ({v['frames']} frames, {v['size'][0]}x{v['size'][1]} at "
            f"{v['fps']} fps, {len(v['panels'])} panels)"
        )
    return {
        "ok": EXIT_OK,
        "unstable": EXIT_UNSTABLE,
        "interrupted": EXIT_INTERRUPTED,
        "error": EXIT_BAD_INPUT,
    }[rec["status"]]


def cmd_validate(args) -> int:
    from sandbox.engine.interaction import regime_line, seepage_regime  # Taichi-free

    code = EXIT_OK
    for f in args.files:
        scn, err = _load(f, args.set)
        if err:
            print(err, file=sys.stderr)
            code = EXIT_BAD_INPUT
        else:
            n = len(scn.phases)
            print(f"{f}: ok ({scn.name}, {n} phase{'s' if n != 1 else ''})")
            source = _scheme_source(scn)
            if source:
                print(
                    f"{f}: runs {source} (interaction.scheme {scn.interaction.scheme}: "
                    f"a scheme's code, as a lesson script is)"
                )
            for r in seepage_regime(scn):
                print(f"{f}: {regime_line(r)}")
            for w in scn.warnings:
                print(f"warning: {w}", file=sys.stderr)
    return code


def _scheme_source(scn) -> str | None:
    """The file of a learner's drag scheme the scene runs (methods/drag/user.py), or None."""
    from sandbox.methods import drag

    return drag.get(scn.interaction.scheme).source


# what `sandbox list` prints besides the scenarios: each a registry's Markdown table (the
# module of sandbox/methods/ that holds it, imported when asked for: Taichi-free)
_REGISTRIES = {
    "schemes": "drag",
    "materials": "materials",
    "anti_locking": "antilocking",
    "observers": "observers",
    "color_modes": "color_modes",
}


def _bad(message: str) -> int:
    print(message, file=sys.stderr)
    return EXIT_BAD_INPUT


def _write_table(page: str, what: str, table: str) -> int:
    """The registry's table written into a page between its markers (`<!-- sandbox list WHAT
    -->` and `<!-- end of sandbox list WHAT -->`), the rest of the page kept; atomically."""
    import re

    from sandbox.atomic import write_text

    path = Path(page)
    if not path.is_file():
        return _bad(f"{page}: --write: expected an existing page, found no file")
    text = path.read_text()
    begin, end = f"<!-- sandbox list {what} -->", f"<!-- end of sandbox list {what} -->"
    pattern = re.compile(re.escape(begin) + r"\n.*?" + re.escape(end), re.S)
    if not pattern.search(text):
        return _bad(f"{page}: --write: expected the markers {begin} ... {end}, found none")
    write_text(path, pattern.sub(lambda _: f"{begin}\n\n{table}\n{end}", text, count=1))
    print(f"wrote sandbox list {what} into {page}")
    return EXIT_OK


def cli_reference() -> str:
    """Every command of `sandbox` with its arguments, as Markdown read from the parser itself
    (docs/cli.md holds it: `sandbox list cli --write docs/cli.md`)."""
    parser = _parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    helps = {a.dest: a.help for a in sub._choices_actions}
    out = []
    for name, p in sub.choices.items():
        out += [f"### `sandbox {name}`", "", (helps.get(name) or "").strip() + ".", ""]
        rows = []
        for a in p._actions:
            if isinstance(a, argparse._HelpAction):
                continue
            if a.option_strings:
                flag = ", ".join(a.option_strings)
                if a.nargs != 0:
                    flag += " " + (a.metavar or a.dest.upper())
            else:
                flag = a.metavar or a.dest
            what = (a.help or "").replace("|", "\\|").replace("%%", "%")
            if a.choices and not a.option_strings:
                what += f" (one of: {', '.join(map(str, a.choices))})"
            rows.append(f"| `{flag}` | {what} |")
        if rows:
            out += ["| argument | what it does |", "|---|---|", *rows, ""]
    return "\n".join(out)


def cmd_list(args) -> int:
    if args.what != "scenarios":  # the registry's table (Taichi-free)
        import importlib

        table = (
            cli_reference()
            if args.what == "cli"
            else importlib.import_module(f"sandbox.methods.{_REGISTRIES[args.what]}").table()
        )
        if args.write is None:
            print(table, end="")
            return EXIT_OK
        return _write_table(args.write, args.what, table)
    if args.write is not None:
        return _bad(
            "--write: expected a registry's table (sandbox list WHAT --write PAGE), found "
            "the scenarios"
        )
    from sandbox.scenario import list_scenarios

    rows = list_scenarios()
    width = max((len(n) for n, _ in rows), default=0)
    for name, desc in rows:
        print(f"{name:<{width}}  {desc}")
    return EXIT_OK


def cmd_study(args) -> int:
    from sandbox import study
    from sandbox.scenario import ScenarioError

    try:
        schemes = study.parse_schemes(args.schemes)
        cells = study.parse_int_list("--cells", args.cells)
        ppcs = study.parse_int_list("--ppc", args.ppc)
        signal.signal(signal.SIGTERM, _interrupt)
        data = study.convergence(
            args.scenario,
            schemes,
            cells,
            ppcs,
            fixed_cells=args.fixed_cells,
            fixed_ppc=args.fixed_ppc,
            phase=args.phase,
            jobs=args.jobs,
            out_dir=args.out,
            extra_overrides=args.set,
            log=study.print_log,
        )
    except (study.StudyError, ScenarioError) as err:
        print(err, file=sys.stderr)
        return EXIT_BAD_INPUT
    bad = [r for r in data["runs"] if r["status"] != "ok" and not r["reused"]]
    for r in bad:
        print(
            f"warning: {r['scheme']} N={r['cells']} ppc={r['ppc']}: {r['status']}: {r['message']}",
            file=sys.stderr,
        )
    print(study.fits_table(data["fits"], data["settings"]))
    print(f"-> {data['settings']['out_dir']}")
    return EXIT_OK


def _write_problem(write: Path | None) -> str | None:
    """The one line for a --write path that cannot be a page (a folder, or in a folder that
    cannot be made), or None."""
    if write is None:
        return None
    from sandbox.atomic import make_out_dir

    problem = make_out_dir(write.parent)
    if problem or write.is_dir():
        return f"--write {write}: expected a file path in a folder that can be written" + (
            f" ({problem})" if problem else ", found a folder"
        )
    return None


def _bench_command(args) -> str:
    """The `sandbox bench` command line these flags make (for the page)."""
    parts = ["sandbox", "bench"]
    parts += ["--quick"] if args.quick else []
    parts += ["--only", args.only] if args.only else []
    parts += ["--threads", str(args.threads)] if args.threads else []
    parts += ["--arch", args.arch] if args.arch != "cpu" else []
    parts += ["--profile"] if args.profile else []
    parts += ["--write", args.write] if args.write else []
    return " ".join(parts)


def cmd_bench(args) -> int:
    write = Path(args.write) if args.write else None
    if _write_problem(write):
        print(_write_problem(write), file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.page_from:
        from sandbox import bench

        try:
            rec = bench.load_record(args.page_from)
        except bench.BenchError as err:
            print(err, file=sys.stderr)
            return EXIT_BAD_INPUT
        if write is None:
            print(bench.page(rec, args.page_from))
            return EXIT_OK
        bench.write_page(rec, write, args.page_from)
        print(f"-> {write}")
        return EXIT_OK
    if _arch_refused(args.arch):
        return EXIT_BAD_INPUT
    if args.threads is not None and not 1 <= args.threads <= 1024:
        print(f"--threads: expected 1 to 1024, found {args.threads}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.threads:
        os.environ["SANDBOX_THREADS"] = str(args.threads)
    if args.profile:
        os.environ["SANDBOX_KERNEL_PROFILER"] = "1"
    from sandbox import bench

    signal.signal(signal.SIGTERM, _interrupt)
    try:
        only = tuple(g.strip() for g in args.only.split(",")) if args.only else None
        rec = bench.run_bench(
            quick=args.quick,
            out_dir=args.out,
            arch=args.arch,
            log=lambda m: print(m, file=sys.stderr, flush=True),
            only=only,
            startup=only is None,
            command=_bench_command(args),
        )
    except bench.BenchError as err:
        print(f"bench: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(bench.table(rec))
    print(f"-> {rec['out']}")
    if write is not None:
        bench.write_page(rec, write, rec["out"])
        print(f"-> {write}")
    return EXIT_OK


def cmd_play(args) -> int:
    from sandbox.compare import CompareError, make_variants, parse_vary
    from sandbox.play import display_problem, no_display_message
    from sandbox.scenario import ScenarioError

    vary, variants = [], None
    if args.vary:  # compare's parser and its one-line messages
        try:
            vary = parse_vary(args.vary)
        except CompareError as err:
            return _bad(str(err))
    problem = display_problem()  # before Taichi and the scene: the answer is immediate
    if problem:
        print(no_display_message(problem), file=sys.stderr)
        return EXIT_BAD_INPUT
    if vary:
        try:
            variants = make_variants(args.scenario, vary, args.set)  # every variant checked
        except ScenarioError as err:
            return _bad(str(err))
        scn = variants[0].scenario
    else:
        scn, err = _load(args.scenario, args.set)
        if err:
            return _bad(err)
    if _arch_refused(args.arch):
        return EXIT_BAD_INPUT
    from sandbox.play import size_problem

    problem = size_problem(scn, args.size, len(variants or [scn]))
    if problem:
        print(f"--size: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for each in [v.scenario for v in variants] if variants else [scn]:
        if _phases_problem(each, args.phases):
            return _bad(_phases_problem(each, args.phases))
    if args.frames is not None and args.frames < 1:
        print(f"--frames: expected a count of 1 or more, found {args.frames}", file=sys.stderr)
        return EXIT_BAD_INPUT
    import time

    t0 = time.perf_counter()
    signal.signal(signal.SIGTERM, _interrupt)
    from sandbox.play import FIRST_FRAME, Controller, WindowError, run_window

    out = Path(args.out) if args.out else Path("output") / f"play_{scn.name}"
    try:
        ctrl = Controller(
            scn,
            size=args.size,
            out_dir=out,
            arch=args.arch,
            log=lambda m: print(m, flush=True),
            phases=args.phases,
            variants=variants,
        )
    except ValueError as exc:  # a scene the loader accepts but the engine cannot build
        print(f"{scn.source}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.record:
        ctrl.toggle_recording()
    try:
        run_window(
            ctrl,
            frames=args.frames,
            on_first_frame=lambda: print(
                f"{scn.name}: {FIRST_FRAME} {time.perf_counter() - t0:.2f} s", flush=True
            ),
        )
    except WindowError as exc:
        print(f"sandbox play: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    finally:
        ctrl.close()  # a video being recorded is finished, on Ctrl-C too
    where = [
        (f" [{p.label}]" if p.label else "") + f" t = {p.sim.time:.6g}, step {p.sim.steps}"
        for p in ctrl.panels
    ]
    print(
        f"{scn.name}: left at"
        + ";".join(where)
        + (f"; {len(ctrl.files)} file(s) in {out}" if ctrl.files else "")
    )
    return EXIT_OK


def cmd_verify(args) -> int:
    """Exit 0 when every figure meets its target and keeps its record, 1 when one misses its
    target or falls behind its record, 3 when a run went unstable, 2 for bad input."""
    from sandbox import verify

    if args.list:
        for e in verify.ENTRIES:
            print(
                f"{e.name:<26} {'quick ' if e.quick else '      '}{e.command}\n"
                f"{'':<33}{', '.join(c.metric for c in e.checks)}; {e.test} ({e.tier})"
            )
        return EXIT_OK
    if (args.accept is not None or args.noise_from) and not args.write:
        flag = "--accept" if args.accept is not None else "--noise-from"
        print(
            f"{flag}: expected --write PAGE (the records it changes), found none", file=sys.stderr
        )
        return EXIT_BAD_INPUT
    if args.accept is not None and not args.accept.strip():
        print(
            "--accept: expected one sentence saying why the figure is worse, found none",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    if args.noise_from and not args.page_only:
        print("--noise-from: expected --page-only (it runs nothing), found a run", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.page_only:
        if not args.write:
            print(
                "--page-only: expected --write PAGE (the page to write again from its "
                "records), found none",
                file=sys.stderr,
            )
            return EXIT_BAD_INPUT
        try:
            verify.rewrite_page(
                Path(args.write), Path(args.noise_from) if args.noise_from else None
            )
        except ValueError as err:
            print(err, file=sys.stderr)
            return EXIT_BAD_INPUT
        print(f"-> {args.write}")
        return EXIT_OK
    _, problem = verify.select(args.only, args.quick)
    if problem:
        print(problem, file=sys.stderr)
        return EXIT_BAD_INPUT
    if _arch_refused(args.arch):
        return EXIT_BAD_INPUT
    write = Path(args.write) if args.write else None
    if _write_problem(write):
        print(_write_problem(write), file=sys.stderr)
        return EXIT_BAD_INPUT
    signal.signal(signal.SIGTERM, _interrupt)
    records, text, lines = verify.verify(
        quick=args.quick,
        only=args.only or None,
        write=write,
        out=Path(args.out) if args.out else None,
        arch=args.arch,
        log=lambda m: print(m, file=sys.stderr, flush=True),
        accept=args.accept,
    )
    print(f"-> {write}" if write is not None else text)
    for line in lines:
        print(line, file=sys.stderr)
    if any(r["status"] != "ok" for r in records):
        return EXIT_UNSTABLE
    return 1 if lines else EXIT_OK


def cmd_lesson(args) -> int:
    from sandbox import lesson

    files = lesson.lesson_files()
    if args.number is None:
        print(lesson.listing())
        return EXIT_OK
    if args.number != "all" and (args.write or args.only):
        print(
            f"--{'write' if args.write else 'only'}: expected `sandbox lesson all`, found "
            f"lesson {args.number}",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    have = ", ".join(map(str, files)) or "none"
    for n in args.only if args.number == "all" else [args.number]:
        if n not in files:
            print(
                f"lesson {n}: expected the number of a lesson ({have}; `sandbox lesson` "
                f"lists them), found none numbered {n}",
                file=sys.stderr,
            )
            return EXIT_BAD_INPUT
    if args.number != "all":
        return lesson.start(lesson.load_lesson(args.number), args)
    if args.notebook:
        if args.write:
            print("--notebook: writes notebooks and runs nothing, so no --write", file=sys.stderr)
            return EXIT_BAD_INPUT
        from sandbox.lesson_notebook import write_notebooks

        chosen = [lesson.load_lesson(n) for n in (args.only or files)]
        return write_notebooks(chosen, Path(args.notebook), args.quick, args.arch, args.out)
    write = Path(args.write) if args.write else None
    from sandbox.atomic import make_out_dir

    problem = _write_problem(write) or (make_out_dir(Path(args.out)) if args.out else None)
    if problem:
        print(problem, file=sys.stderr)
        return EXIT_BAD_INPUT
    if _arch_refused(args.arch):
        return EXIT_BAD_INPUT
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        text, code = lesson.write_all(
            args.only or None,
            args.quick,
            write,
            arch=args.arch,
            out=Path(args.out) if args.out else None,
            progress=not args.quiet,
        )
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    print(f"-> {write}" if write is not None else text)
    return code


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        return {
            "run": cmd_run,
            "render": cmd_render,
            "compare": cmd_compare,
            "validate": cmd_validate,
            "list": cmd_list,
            "bench": cmd_bench,
            "study": cmd_study,
            "play": cmd_play,
            "lesson": cmd_lesson,
            "verify": cmd_verify,
        }[args.command](args)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


if __name__ == "__main__":
    raise SystemExit(main())

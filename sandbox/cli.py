"""The `sandbox` command line: run, validate, list.

Exit codes: 0 ok, 2 bad input (one line per problem, no traceback), 3 unstable, 130 interrupted.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from pathlib import Path

EXIT_OK, EXIT_BAD_INPUT, EXIT_UNSTABLE, EXIT_INTERRUPTED = 0, 2, 3, 130


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors are bad input too: exit 2, one line
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="sandbox", description="Multiphase MPM teaching sandbox.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("run", help="run a scenario to history.csv and summary.json")
    r.add_argument("scenario", help="a scenario file, or the name of a shipped scenario")
    r.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE",
                   help="override a scenario value (dotted path; phases by name or index)")
    r.add_argument("--out", metavar="DIR", help="output folder (default: output/<name>)")
    r.add_argument("--arch", default="cpu", help="Taichi backend: cpu (default), gpu, cuda, vulkan")
    r.add_argument("--quiet", action="store_true", help="no progress lines")

    v = sub.add_parser("validate", help="check scenario files without running them")
    v.add_argument("files", nargs="+")
    v.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE")

    sub.add_parser("list", help="the shipped scenarios and what each shows")

    st = sub.add_parser("study", help="studies over many runs (convergence rates)")
    stsub = st.add_subparsers(dest="study", required=True, parser_class=_Parser)
    c = stsub.add_parser("convergence", help="sweep h and d_p/h, fit gamma and delta "
                                             "(physics.md section 7)")
    c.add_argument("scenario", nargs="?", default="drag_relaxation",
                   help="a scenario with a drag_relaxation metric (default: drag_relaxation)")
    c.add_argument("--schemes", default="bangbang_node,svf_node", metavar="S1,S2",
                   help="interaction schemes to compare (default: bangbang_node,svf_node)")
    c.add_argument("--cells", default="16,32,64", metavar="N1,N2",
                   help="h sweep: cells per unit length, h = 1/N (default: 16,32,64)")
    c.add_argument("--ppc", default="1,2,3,4", metavar="K1,K2",
                   help="d_p/h sweep: particles per cell (default: 1,2,3,4)")
    c.add_argument("--fixed-cells", type=int, metavar="N",
                   help="N of the ppc sweep (default: the middle of --cells)")
    c.add_argument("--fixed-ppc", type=int, default=2, metavar="K",
                   help="particles per cell of the h sweep (default: 2)")
    c.add_argument("--phase", help="whose E2 is used (default: the metric's alpha)")
    c.add_argument("--jobs", type=int, metavar="J",
                   help="parallel processes (default: min(CPUs, runs); 1 runs in-process)")
    c.add_argument("--out", metavar="DIR", help="output folder (default: output/study_<name>)")
    c.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE",
                   help="an override added to every run (such as time.end=0.2)")
    return p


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
    from sandbox.model import ARCHES
    if args.arch not in ARCHES:
        print(f"--arch: expected one of {', '.join(ARCHES)}, found {args.arch!r}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from sandbox.runner import quiet_progress, run
    out = Path(args.out) if args.out else Path("output") / scn.name
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"--out {out}: expected a folder that can be written, found: {exc.strerror}",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    signal.signal(signal.SIGTERM, _interrupt)   # SIGTERM stops a run as cleanly as Ctrl-C does
    try:
        res = run(scn, out, arch=args.arch, progress=None if args.quiet else quiet_progress())
    except ValueError as exc:     # a scene the loader accepts but the engine cannot build
        print(f"{scn.source}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    s = res.summary
    line = (f"{scn.name}: {res.status}: {s['steps']} steps to t = {s['time']:.6g}, "
            f"dt {s['dt']:.3g} ({s['dt_limit']}), {s['wall_s']['total']:.1f} s; -> {out}")
    print(line)
    for w in s["warnings"]:
        print(f"warning: {w}", file=sys.stderr)
    if s["metrics"]:
        print("metrics: " + json.dumps(s["metrics"]))
    if res.status != "ok":
        print(res.message, file=sys.stderr)
    return res.exit_code


def cmd_validate(args) -> int:
    code = EXIT_OK
    for f in args.files:
        scn, err = _load(f, args.set)
        if err:
            print(err, file=sys.stderr)
            code = EXIT_BAD_INPUT
        else:
            n = len(scn.phases)
            print(f"{f}: ok ({scn.name}, {n} phase{'s' if n != 1 else ''})")
    return code


def cmd_list(args) -> int:
    from sandbox.scenario import list_scenarios
    rows = list_scenarios()
    width = max((len(n) for n, _ in rows), default=0)
    for name, desc in rows:
        print(f"{name:<{width}}  {desc}")
    return EXIT_OK


def cmd_study(args) -> int:
    from sandbox.scenario import ScenarioError
    from sandbox import study
    try:
        schemes = study.parse_schemes(args.schemes)
        cells = study.parse_int_list("--cells", args.cells)
        ppcs = study.parse_int_list("--ppc", args.ppc)
        signal.signal(signal.SIGTERM, _interrupt)
        data = study.convergence(args.scenario, schemes, cells, ppcs,
                                 fixed_cells=args.fixed_cells, fixed_ppc=args.fixed_ppc,
                                 phase=args.phase, jobs=args.jobs, out_dir=args.out,
                                 extra_overrides=args.set, log=study.print_log)
    except (study.StudyError, ScenarioError) as err:
        print(err, file=sys.stderr)
        return EXIT_BAD_INPUT
    bad = [r for r in data["runs"] if r["status"] != "ok" and not r["reused"]]
    for r in bad:
        print(f"warning: {r['scheme']} N={r['cells']} ppc={r['ppc']}: {r['status']}: "
              f"{r['message']}", file=sys.stderr)
    print(study.fits_table(data["fits"], data["settings"]))
    print(f"-> {data['settings']['out_dir']}")
    return EXIT_OK


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        return {"run": cmd_run, "validate": cmd_validate, "list": cmd_list,
                "study": cmd_study}[args.command](args)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


if __name__ == "__main__":
    raise SystemExit(main())

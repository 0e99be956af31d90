"""The `sandbox` command line as a user meets it: real subprocesses, real exit codes, real files.

Bad input (exit 2) must be reported before Taichi is imported, so those tests are fast (each
subprocess costs about 0.5 s, mostly numpy and yaml imports). The tests named `test_engine_*`
start Taichi and run a few short simulations (a few seconds each); they are part of the default
tier and can be left out with `-k "not engine"`.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.scenario.test_scenario import BAD_EXPECTED

REPO = Path(__file__).resolve().parents[2]
BAD_DIR = REPO / "tests" / "scenario" / "bad_scenarios"
SHIPPED = ["colliding_blocks", "dam_break", "free_fall", "hydrostatic_column", "vibrating_bar"]
EXIT_BAD_INPUT, EXIT_UNSTABLE, EXIT_INTERRUPTED = 2, 3, 130
RUN_TIMEOUT = 300  # seconds; a hung subprocess fails the test instead of hanging it


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    env.pop("PYTHONWARNINGS", None)
    return env


def _cmd(*args: str, python_flags: tuple[str, ...] = ()) -> list[str]:
    return [sys.executable, *python_flags, "-m", "sandbox", *map(str, args)]


def sandbox(
    cwd: Path, *args: str, python_flags: tuple[str, ...] = (), timeout: float = RUN_TIMEOUT
) -> subprocess.CompletedProcess:
    """Run `python -m sandbox ARGS` in `cwd`, as a user would from a shell."""
    return subprocess.run(
        _cmd(*args, python_flags=python_flags),
        cwd=cwd,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def sandbox_many(cwd: Path, *commands: tuple[str, ...]) -> list[subprocess.CompletedProcess]:
    """Several cheap invocations at once (they are independent; this halves the wall time)."""
    procs = [
        subprocess.Popen(
            _cmd(*args),
            cwd=cwd,
            env=_env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for args in commands
    ]
    results = []
    for args, p in zip(commands, procs):
        out, err = p.communicate(timeout=RUN_TIMEOUT)
        results.append(subprocess.CompletedProcess(_cmd(*args), p.returncode, out, err))
    return results


def stderr_lines(res: subprocess.CompletedProcess) -> list[str]:
    return res.stderr.splitlines()


def assert_bad_input(res: subprocess.CompletedProcess, n_lines: int | None = 1) -> list[str]:
    """Exit 2, no traceback, `n_lines` lines on stderr (each one problem), Taichi not started."""
    lines = stderr_lines(res)
    assert res.returncode == EXIT_BAD_INPUT, (res.returncode, res.stderr)
    assert "Traceback" not in res.stderr, res.stderr
    assert lines and all(line.strip() for line in lines), res.stderr
    if n_lines is not None:
        assert len(lines) == n_lines, lines
    return lines


def assert_no_taichi(res: subprocess.CompletedProcess) -> None:
    assert "[Taichi]" not in res.stdout + res.stderr, (res.stdout, res.stderr)


def read_history(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows, f"{path} is empty"
    return rows[0], rows[1:]


def assert_complete_csv(header: list[str], rows: list[list[str]]) -> None:
    for i, row in enumerate(rows):
        assert len(row) == len(header), f"row {i + 1}: {len(row)} fields, header {len(header)}"
        for value in row:
            float(value)  # every field is a number


def part_files(folder: Path) -> list[Path]:
    return sorted(folder.rglob("*.part"))


# ----------------------------------------------------------------------------- bad scenario files

BAD_FILES = sorted(BAD_DIR.glob("*.yaml"))


def test_every_bad_file_is_covered():
    assert {p.stem for p in BAD_FILES} == set(BAD_EXPECTED)


@pytest.mark.parametrize("path", BAD_FILES, ids=lambda p: p.stem)
def test_bad_scenario_file(tmp_path, path):
    out = tmp_path / "out"
    run, validate = sandbox_many(tmp_path, ("run", path, "--out", out), ("validate", path))

    lines = assert_bad_input(run, n_lines=None)
    for line in lines:
        assert line.startswith(str(path)), line
    assert BAD_EXPECTED[path.stem] in run.stderr, run.stderr
    assert run.stdout == ""
    assert_no_taichi(run)
    assert not (out / "history.csv").exists()
    assert not out.exists() or not any(out.iterdir()), list(out.iterdir())

    assert validate.returncode == EXIT_BAD_INPUT, validate.stderr
    assert validate.stderr == run.stderr  # the same message, whichever command
    assert validate.stdout == ""
    assert_no_taichi(validate)


def test_bad_file_does_not_import_taichi(tmp_path):
    # -X importtime lists every module imported: the engine must not be among them
    res = sandbox(
        tmp_path,
        "run",
        BAD_DIR / "unknown_top_key.yaml",
        "--out",
        tmp_path / "o",
        python_flags=("-X", "importtime"),
    )
    assert res.returncode == EXIT_BAD_INPUT
    imported = [
        line.rsplit("|", 1)[-1].strip()
        for line in res.stderr.splitlines()
        if line.startswith("import time:")
    ]
    assert "sandbox.scenario" in imported  # the listing did work
    assert not [
        m for m in imported if m.split(".")[0] == "taichi" or m.startswith("sandbox.engine")
    ], "taichi or the engine was imported"


def test_validate_many_bad_files_reports_each(tmp_path):
    res = sandbox(tmp_path, "validate", *BAD_FILES)
    lines = assert_bad_input(res, n_lines=None)
    for path in BAD_FILES:
        assert any(line.startswith(str(path)) for line in lines), path
    assert len(lines) == len(BAD_FILES)  # each file holds one mistake


# ----------------------------------------------------------------------------- files and names


def test_missing_file(tmp_path):
    (res,) = sandbox_many(tmp_path, ("run", "no/such/scenario.yaml", "--out", tmp_path / "o"))
    (line,) = assert_bad_input(res)
    assert line == "no/such/scenario.yaml: file not found"
    assert not (tmp_path / "o").exists()
    assert_no_taichi(res)


def test_unknown_shipped_name_suggests_close_match(tmp_path):
    run, validate = sandbox_many(
        tmp_path, ("run", "dam_brek", "--out", tmp_path / "o"), ("validate", "dam_brek")
    )
    for res in (run, validate):
        (line,) = assert_bad_input(res)
        assert line.startswith("dam_brek: file not found")
        assert "did you mean 'dam_break'?" in line
        assert_no_taichi(res)
    assert not (tmp_path / "o").exists()


# ----------------------------------------------------------------------------- bad --set

BAD_SETS = {
    "unknown_key": ("time.ned=1", "unknown key (did you mean 'end'?)"),
    "unknown_nested_key": ("numerics.shap=gimp", "did you mean 'shape'?"),
    "out_of_range": ("time.cfl=1.5", "expected a number in (0, 1], found 1.5"),
    "malformed": ("foo", "expected KEY=VALUE"),
    "unknown_phase": ("phases.blok.material.density=2", "did you mean 'block'?"),
    "phase_index": ("phases.3.fixed=true", "phases has no item 3"),
    "unreadable_value": ("time.end=[1", "cannot read the value"),
    # free_fall is on linear hats, where APIC collapses particles (tests/engine/test_stress.py)
    "apic_on_linear_hats": ("numerics.transfer=apic", "apic needs shape quadratic or gimp"),
}


@pytest.mark.parametrize("case", sorted(BAD_SETS))
def test_bad_set(tmp_path, case):
    override, fragment = BAD_SETS[case]
    run, validate = sandbox_many(
        tmp_path,
        ("run", "free_fall", "--set", override, "--out", tmp_path / "o"),
        ("validate", "free_fall", "--set", override),
    )
    for res in (run, validate):
        (line,) = assert_bad_input(res)
        assert f"--set {override}" in line, line
        assert fragment in line, line
        assert line.startswith(str(REPO / "scenarios" / "free_fall.yaml")), line
        assert_no_taichi(res)
    assert not (tmp_path / "o").exists()


def test_several_bad_sets_one_line_each(tmp_path):
    overrides = [BAD_SETS[c][0] for c in ("out_of_range", "malformed", "unknown_phase")]
    args = [a for o in overrides for a in ("--set", o)]
    (res,) = sandbox_many(tmp_path, ("run", "free_fall", *args, "--out", tmp_path / "o"))
    lines = assert_bad_input(res, n_lines=len(overrides))
    for o in overrides:
        assert sum(f"--set {o}:" in line for line in lines) == 1, (o, lines)


def test_set_creating_an_unknown_section_names_the_set(tmp_path):
    (res,) = sandbox_many(tmp_path, ("validate", "free_fall", "--set", "tim.end=1"))
    (line,) = assert_bad_input(res)
    assert "did you mean 'time'?" in line
    assert "--set tim.end=1" in line, line


# ----------------------------------------------------------------------------- bad arguments


def test_bad_arch(tmp_path):
    out = tmp_path / "o"
    res = sandbox(tmp_path, "run", "free_fall", "--arch", "nonsense", "--out", out)
    (line,) = assert_bad_input(res)
    assert line.startswith("--arch:") and "'nonsense'" in line and "cpu" in line, line
    assert not out.exists()


@pytest.mark.parametrize(
    "args",
    [("frobnicate",), (), ("run",), ("run", "free_fall", "--bogus")],
    ids=["unknown_subcommand", "no_subcommand", "run_no_scenario", "unknown_option"],
)
def test_argument_errors(tmp_path, args):
    (res,) = sandbox_many(tmp_path, args)
    (line,) = assert_bad_input(res)
    assert line.startswith("sandbox: error:") or line.startswith("sandbox run: error:"), line
    assert_no_taichi(res)


# ----------------------------------------------------------------------------- list, validate


def test_list(tmp_path):
    (res,) = sandbox_many(tmp_path, ("list",))
    assert res.returncode == 0, res.stderr
    assert res.stderr == ""
    assert_no_taichi(res)
    listed = {}
    for line in res.stdout.splitlines():
        name, _, description = line.partition(" ")
        listed[name] = description.strip()
    for name in SHIPPED:
        assert name in listed, res.stdout
        assert listed[name] and not listed[name].startswith("(invalid"), (name, listed[name])


def test_version_is_the_packages_and_says_where_it_runs_from(tmp_path):
    import sandbox as pkg

    (res,) = sandbox_many(tmp_path, ("--version",))
    assert res.returncode == 0 and res.stderr == "", res.stderr
    assert_no_taichi(res)
    line = res.stdout.strip()
    assert "\n" not in line and line.startswith(f"sandbox {pkg.__version__}"), line
    assert str(Path(pkg.__file__).resolve().parent) in line


def test_validate_shipped(tmp_path):
    files = sorted((REPO / "scenarios").glob("*.yaml"))
    assert {p.stem for p in files} >= set(SHIPPED)
    (res,) = sandbox_many(tmp_path, ("validate", *files))
    assert res.returncode == 0, res.stderr
    # one warning: earth_dam's seepage is out of the Darcy regime, as its description says
    (warning,) = res.stderr.splitlines()
    assert "earth_dam.yaml: interaction.hydraulic_conductivity: seepage of water" in warning
    assert "inertia matters" in warning
    assert "inertia matters" in (REPO / "scenarios" / "earth_dam.yaml").read_text()
    oks = [line for line in res.stdout.splitlines() if ": ok (" in line]
    assert len(oks) == len(files)
    for path, line in zip(files, oks):
        assert line.startswith(f"{path}: ok ({path.stem},"), line
    regimes = [line for line in res.stdout.splitlines() if ": seepage of " in line]
    assert all(line not in oks for line in regimes)
    assert len(oks) + len(regimes) == len(res.stdout.splitlines())
    assert_no_taichi(res)


def test_validate_says_each_seepage_pairs_regime(tmp_path):
    """k / (n g), the pore water's drag relaxation time, over its transit time n L / k across the
    stone (L = 0.25, n = 0.4, g = 1): at k = 0.05 it is 0.125 / 2 = 0.0625, the Darcy regime; at
    k = 0.5, 1.25 / 0.2 = 6.25, and the loader warns, naming the key."""
    (ok, fast) = sandbox_many(
        tmp_path,
        ("validate", "filter_stone"),
        ("validate", "filter_stone", "--set", "interaction.hydraulic_conductivity=0.5"),
    )
    assert ok.returncode == 0 and ok.stderr == "", ok.stderr
    (line,) = [x for x in ok.stdout.splitlines() if "seepage of" in x]
    assert "k / (n g) = 0.125, 0.062 of its transit n L / k = 2 (the Darcy regime" in line
    assert fast.returncode == 0, fast.stderr
    (warning,) = fast.stderr.splitlines()
    assert "interaction.hydraulic_conductivity: seepage of water through stone" in warning
    assert "k / (n g) = 1.25, 6.2 of its transit n L / k = 0.2 (above 0.1" in warning
    assert_no_taichi(fast)


def test_validate_warns_but_accepts(tmp_path):
    """A combination the loader warns about (one particle per cell with a fluid under
    gravity: tests/engine/test_stress.py) validates (exit 0) with one warning line on stderr that
    names the file, the --set and what works; a run writes the same line into summary.json
    (tests/engine/test_stress.py, test_one_particle_per_cell_fluid_is_warned_about)."""
    (res,) = sandbox_many(
        tmp_path, ("validate", "hydrostatic_column", "--set", "numerics.particles_per_cell=1")
    )
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
    (line,) = res.stderr.splitlines()
    assert line.startswith(
        f"warning: {REPO / 'scenarios' / 'hydrostatic_column.yaml'}: --set "
        f"numerics.particles_per_cell=1: one particle per cell"
    ), line
    assert "use 2 (2 x 2 per cell) or more" in line, line
    assert_no_taichi(res)


# ----------------------------------------------------------------------------- real runs (Taichi)

FREE_FALL_COLUMNS = ["block.mass", "block.px", "block.py", "block.vx", "block.vy", "block.ke"]


def test_engine_short_run(tmp_path):
    out = tmp_path / "out"
    res = sandbox(tmp_path, "run", "free_fall", "--set", "time.end=0.02", "--out", out, "--quiet")
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr

    header, rows = read_history(out / "history.csv")
    assert header[:2] == ["step", "time"], header
    assert set(FREE_FALL_COLUMNS) <= set(header), header
    assert_complete_csv(header, rows)
    times = [float(r[header.index("time")]) for r in rows]
    assert times == pytest.approx([0.0, 0.01, 0.02], abs=1e-12)  # t = 0, then every 0.01
    assert int(rows[0][0]) == 0

    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "ok"
    assert s["steps"] == int(rows[-1][0]) > 0
    assert s["time"] == pytest.approx(0.02)
    assert s["dt"] > 0 and s["dt_limit"] == "cfl"
    assert {"build", "compile", "run", "total"} <= set(s["wall_s"])
    assert all(isinstance(v, (int, float)) and v >= 0 for v in s["wall_s"].values())
    assert set(s["particles"]) == {"block"} and s["particles"]["block"] > 0
    assert isinstance(s["compiled_effects"], list)
    assert isinstance(s["metrics"], dict) and "velocity_error" in s["metrics"]
    assert isinstance(s["scenario"], dict) and s["scenario"]["name"] == "free_fall"
    assert s["scenario"]["time"]["end"] == 0.02  # the --set was applied
    assert part_files(out) == []
    assert "free_fall: ok:" in res.stdout


def test_engine_unstable_run(tmp_path):
    out = tmp_path / "out"
    res = sandbox(tmp_path, "run", "free_fall", "--set", "time.dt=0.01", "--out", out, "--quiet")
    assert res.returncode == EXIT_UNSTABLE, (res.returncode, res.stderr)
    assert "Traceback" not in res.stderr
    assert "phase 'block'" in res.stderr, res.stderr
    step = re.search(r"step (\d+)", res.stderr)
    assert step, res.stderr
    assert re.search(r"\bt = [0-9.eE+-]+", res.stderr), res.stderr
    suggestion = re.search(r"time\.dt <= ([0-9.eE+-]+)", res.stderr)
    assert suggestion and 0 < float(suggestion.group(1)) < 0.01, res.stderr
    # the limit the step broke, and what went wrong
    assert "dt = 0.01 exceeds the CFL limit" in res.stderr, res.stderr
    assert re.search(
        r"\d+ particle\(s\) (with a collapsed volume|faster than the runaway "
        r"limit|not finite)",
        res.stderr,
    ), res.stderr

    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "unstable"
    assert s["steps"] == int(step.group(1))
    header, rows = read_history(out / "history.csv")
    assert_complete_csv(header, rows)
    assert len(rows) >= 1 and int(rows[0][0]) == 0
    steps = [int(r[0]) for r in rows]
    assert steps == sorted(steps) and steps[-1] < s["steps"]  # the rows before it failed
    assert all(math.isfinite(float(v)) for r in rows for v in r)
    assert part_files(out) == []


def interrupt_when(cwd: Path, ready, what: str, signum, *args):
    """Start `sandbox ARGS`, send it `signum` once ready() holds (within 60 s), and wait for it
    to stop: (the finished process, its stderr). SIGINT is reset to its default in the child: a
    shell that started pytest in the background may have left it ignored, and an ignored SIGINT
    stays ignored across exec."""
    proc = subprocess.Popen(
        _cmd(*args),
        cwd=cwd,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 60
        ok = False
        while time.monotonic() < deadline and proc.poll() is None and not ok:
            ok = ready()
            if not ok:
                time.sleep(0.05)
        assert proc.poll() is None, proc.communicate()
        assert ok, f"no {what} within 60 s"
        proc.send_signal(signum)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return proc, stderr


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_engine_interrupted_run(tmp_path, signum):
    out = tmp_path / "out"
    part = out / "history.csv.part"

    def ready():
        return part.exists() and part.read_text().count("\n") - 1 >= 3

    proc, stderr = interrupt_when(
        tmp_path,
        ready,
        "3 history rows",
        signum,
        "run",
        "hydrostatic_column",
        "--set",
        "time.end=1000",
        "--out",
        out,
        "--quiet",
    )
    assert proc.returncode == EXIT_INTERRUPTED, (proc.returncode, stderr)
    assert "Traceback" not in stderr, stderr
    assert "interrupted" in stderr

    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted"
    header, rows = read_history(out / "history.csv")
    assert header[:2] == ["step", "time"]
    assert_complete_csv(header, rows)
    assert len(rows) >= 3
    assert part_files(out) == []


def test_engine_scene_the_engine_cannot_build_is_bad_input(tmp_path):
    """A hydraulic conductivity needs gamma_w = rho_w |g|: without gravity the run is refused
    with one line and exit 2, not a traceback."""
    out = tmp_path / "o"
    res = sandbox(
        tmp_path,
        "run",
        "porous_settling",
        "--set",
        "gravity=[0, 0]",
        "--set",
        "interaction.hydraulic_conductivity=0.01",
        "--set",
        "interaction.porosity=0.4",
        "--out",
        out,
    )
    (line,) = assert_bad_input(res)
    assert "porous_settling.yaml: interaction.hydraulic_conductivity: expected gravity" in line


@pytest.mark.parametrize("arch", ["vulkan", "cuda"])
def test_an_arch_this_machine_lacks_is_refused_not_run_on_the_cpu(tmp_path, arch):
    """Taichi falls back to the CPU for a backend it cannot start, with only a warning, and
    the run's summary.json then named the arch asked for. Now: exit 2, one line, nothing
    written; where the machine has the backend, the run goes on it."""
    from sandbox.engine import runtime

    if runtime.arch_unavailable(arch) is None:
        pytest.skip(f"this machine starts {arch}")
    out = tmp_path / "o"
    res = sandbox(tmp_path, "run", "free_fall", "--arch", arch, "--out", out)
    (line,) = stderr_lines(res)
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert line.startswith(f"--arch {arch}:") and "--arch cpu" in line, line
    assert not out.exists()


def test_the_cli_page_is_the_parsers_own_reference():
    """docs/cli.md holds `sandbox list cli`'s output between its markers (written by `sandbox
    list cli --write docs/cli.md`), so a new command or flag that misses the page fails here."""
    from sandbox.cli import _parser, cli_reference

    text = (REPO / "docs" / "cli.md").read_text()
    begin, end = "<!-- sandbox list cli -->\n\n", "\n<!-- end of sandbox list cli -->"
    assert text[text.index(begin) + len(begin) : text.index(end)] == cli_reference()
    parser = _parser()
    (sub,) = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"]
    for name, p in sub.choices.items():
        assert f"### `sandbox {name}`" in text, name
        for a in p._actions:
            for flag in a.option_strings:
                if flag not in ("-h", "--help"):
                    assert f"`{flag}" in text or f", {flag}" in text, (name, flag)

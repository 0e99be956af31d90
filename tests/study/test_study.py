"""`sandbox study convergence` and its Python API (sandbox/study.py).

The fits are checked on synthetic data; the study itself end to end on the smallest grids
(h = 1/8 and 1/16 on the 2 x 1 drag_relaxation domain, t_end = 0.05): three simulations each
for the API and the CLI (the h sweep's N = 8, ppc = 2 run is reused by the ppc sweep). The
CLI's bad-input cases stop before Taichi is imported, so they cost a subprocess start each.
The pool path (spawned workers) is checked with a trivial worker, not with simulations.
"""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from sandbox import study

REPO = Path(__file__).resolve().parents[2]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
OUTPUTS = (
    "convergence.csv",
    "convergence.json",
    "convergence.md",
    "error_vs_h.png",
    "error_vs_time.png",
)
SHORT = ["time.end=0.05", "time.output_every=0.005"]


def _sandbox(cwd: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    return subprocess.run(
        [sys.executable, "-m", "sandbox", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.fixture(scope="module")
def cli_study(tmp_path_factory):
    """The CLI study, started in the background when first asked for; its outputs serve both
    test_convergence_end_to_end and test_cli_convergence."""
    cwd = tmp_path_factory.mktemp("cli_study")
    out = cwd / "study"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    args = [
        sys.executable,
        "-m",
        "sandbox",
        "study",
        "convergence",
        "drag_relaxation",
        "--cells",
        "8,16",
        "--ppc",
        "1,2",
        "--fixed-cells",
        "8",
        "--schemes",
        "bangbang_node",
        "--jobs",
        "1",
        "--out",
        str(out),
        "--set",
        "time.end=0.05",
    ]
    proc = subprocess.Popen(
        args, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    result = {}

    def wait() -> subprocess.CompletedProcess:
        if not result:
            stdout, stderr = proc.communicate(timeout=300)
            result["p"] = subprocess.CompletedProcess(args, proc.returncode, stdout, stderr)
        return result["p"]

    yield out, wait
    if proc.poll() is None:
        proc.kill()
        proc.communicate()


def _check_outputs(out: Path) -> None:
    for name in OUTPUTS:
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 0, name
    for name in ("error_vs_h.png", "error_vs_time.png"):
        assert (out / name).read_bytes()[:8] == PNG_SIGNATURE, name
    assert not list(out.glob("*.part"))  # every file moved into place


# ----------------------------------------------------------------------------- fit_slope


def test_fit_slope_recovers_power_law():
    x = [0.5, 0.25, 0.125, 0.0625]
    slope, pre = study.fit_slope(x, [3.0 * v**1.5 for v in x])
    assert slope == pytest.approx(1.5, rel=1e-12)
    assert pre == pytest.approx(3.0, rel=1e-12)


def test_fit_slope_skips_unusable_points():
    x = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0]
    y = [3.0 * v**-0.5 for v in x]
    y[1], y[3], y[4] = math.nan, 0.0, math.inf  # dropped: NaN, zero, inf
    slope, pre = study.fit_slope(x, y)
    assert slope == pytest.approx(-0.5) and pre == pytest.approx(3.0)
    for xs, ys in (
        ([], []),
        ([1.0], [1.0]),
        ([1.0, 2.0], [1.0, math.nan]),
        ([2.0, 2.0], [1.0, 3.0]),
        ([1.0, -2.0], [1.0, 1.0]),
    ):
        s, p = study.fit_slope(xs, ys)
        assert math.isnan(s) and math.isnan(p), (xs, ys)


def test_fits_per_scheme_from_records():
    runs = []
    for n in (8, 16, 32):
        runs.append(
            {"scheme": "s", "sweep": "h", "h": 1 / n, "dp_over_h": 0.5, "E": 2.0 * (1 / n) ** 2}
        )
    for k in (1, 2, 4):
        runs.append(
            {
                "scheme": "s",
                "sweep": "ppc",
                "h": 1 / 16,
                "dp_over_h": 1 / k,
                "E": 0.1 * (1 / k) ** 1.0,
            }
        )
    runs.append({"scheme": "t", "sweep": "h", "h": 0.1, "dp_over_h": 0.5, "E": math.nan})
    fits = study.fits_for(runs, ["s", "t"])
    assert fits["s"]["gamma"] == pytest.approx(2.0) and fits["s"]["a"] == pytest.approx(2.0)
    assert fits["s"]["delta"] == pytest.approx(1.0) and fits["s"]["b"] == pytest.approx(0.1)
    assert fits["s"]["points_h"] == 3 and fits["s"]["points_ppc"] == 3
    assert math.isnan(fits["t"]["gamma"]) and math.isnan(fits["t"]["delta"])


# ----------------------------------------------------------------------------- planning


def test_plan_checks_settings_before_running():
    with pytest.raises(study.StudyError, match="bogus"):
        study._plan("drag_relaxation", ["bogus"], [8], [1], None, 2, None, ())
    with pytest.raises(study.StudyError, match="'none'"):
        study._plan("drag_relaxation", ["none"], [8], [1], None, 2, None, ())
    with pytest.raises(study.StudyError, match="whole number"):
        study._plan(
            "drag_relaxation",
            ["svf_node"],
            [8, 2],
            [1],
            None,
            2,
            None,
            ["domain.size=[2.0,1.25]", "domain.cells=[16,10]"],
        )  # 1.25 * 2
    with pytest.raises(study.StudyError, match="drag_relaxation"):
        study._plan("free_fall", ["svf_node"], [8], [1], None, 2, None, ())
    with pytest.raises(study.StudyError, match="--phase"):
        study._plan("drag_relaxation", ["svf_node"], [8], [1], None, 2, "gamma", ())
    from sandbox.scenario import ScenarioError

    with pytest.raises(ScenarioError):
        study._plan("drag_relaxation", ["svf_node"], [8], [1], None, 2, None, ["time.end=-1"])


def test_plan_sweeps_and_reuse():
    settings, records, specs = study._plan(
        "drag_relaxation",
        ["svf_node", "bangbang_node"],
        [16, 32, 64],
        [1, 2, 3],
        None,
        2,
        None,
        SHORT,
    )
    assert settings["fixed_cells"] == 32 and settings["phase"] == "alpha"
    assert len(records) == 2 * (3 + 3)
    assert len(specs) == 2 * (3 + 3 - 1)  # N = 32, ppc = 2 runs once
    h = [r for r in records if r["sweep"] == "h" and r["scheme"] == "svf_node"]
    assert [(r["nx"], r["ny"], r["ppc"]) for r in h] == [(32, 16, 2), (64, 32, 2), (128, 64, 2)]
    assert [r["h"] for r in h] == [1 / 16, 1 / 32, 1 / 64]
    ppc = [r for r in records if r["sweep"] == "ppc" and r["scheme"] == "svf_node"]
    assert [r["dp_over_h"] for r in ppc] == [1.0, 0.5, 1 / 3]
    assert [r["reused"] for r in ppc] == [False, True, False]
    assert ppc[1]["run"] == h[1]["run"]
    spec = specs[h[0]["run"]]
    assert spec["overrides"] == [
        "domain.cells=[32,16]",
        "numerics.particles_per_cell=2",
        "interaction.scheme=svf_node",
        *SHORT,
    ]


def _square(spec):  # a picklable stand-in for a simulation, for the pool path
    return {"status": "ok", "value": spec["n"] ** 2, "pid": os.getpid()}


def test_execute_in_spawned_pool_keeps_order():
    specs = [{"n": n, "label": str(n)} for n in range(5)]
    lines = []
    res = study._execute(specs, 2, lines.append, worker=_square)
    assert [r["value"] for r in res] == [0, 1, 4, 9, 16]
    assert os.getpid() not in {r["pid"] for r in res}
    assert len(lines) == 5
    assert [r["pid"] for r in study._execute(specs, 1, worker=_square)] == [os.getpid()] * 5


# ----------------------------------------------------------------------------- end to end


def test_convergence_end_to_end(cli_study):
    """The CLI study's records (one study serves this test and test_cli_convergence: it cost
    15 s of CPU a run): the sweeps, the reuse of a run both sweeps share, each run's figures,
    the fits, and the CSV and page written from the same records."""
    tmp_path, wait = cli_study
    p = wait()
    assert p.returncode == 0, p.stderr
    data = json.loads((tmp_path / "convergence.json").read_text())
    _check_outputs(tmp_path)
    runs = data["runs"]
    assert [(r["sweep"], r["cells"], r["ppc"]) for r in runs] == [
        ("h", 8, 2),
        ("h", 16, 2),
        ("ppc", 8, 1),
        ("ppc", 8, 2),
    ]
    assert [r["reused"] for r in runs] == [False, False, False, True]
    assert data["settings"]["simulations"] == 3
    for r in runs:
        assert r["status"] == "ok"
        assert math.isfinite(r["E"]) and r["E"] > 0
        assert r["E"] == pytest.approx(math.sqrt(r["E2"]))
        assert math.isfinite(r["E_rel"]) and r["E_rel"] > 0
        assert r["particle_steps"] == r["particles"] * r["steps"] > 0
        assert r["wall_total_s"] >= r["wall_run_s"] > 0
        assert r["dp_over_h"] == 1 / r["ppc"] and r["h"] == 1 / r["cells"]
    assert runs[3]["E"] == runs[0]["E"]
    fit = data["fits"]["bangbang_node"]
    assert math.isfinite(fit["gamma"]) and math.isfinite(fit["a"])
    assert math.isfinite(fit["delta"]) and math.isfinite(fit["b"])
    # the other files say the same
    assert data["settings"]["extra_overrides"] == ["time.end=0.05"]
    with open(tmp_path / "convergence.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 and float(rows[1]["E"]) == pytest.approx(runs[1]["E"])
    md = (tmp_path / "convergence.md").read_text()
    assert f"| bangbang_node | {fit['gamma']:.2f} |" in md


# ----------------------------------------------------------------------------- the CLI


def test_cli_convergence(cli_study):
    # sandbox study convergence drag_relaxation --cells 8,16 --ppc 1,2 --fixed-cells 8
    #   --schemes bangbang_node --jobs 1 --out DIR --set time.end=0.05   (see cli_study)
    out, wait = cli_study
    p = wait()
    assert p.returncode == 0, p.stderr
    _check_outputs(out)
    data = json.loads((out / "convergence.json").read_text())
    assert len(data["runs"]) == 4 and data["settings"]["extra_overrides"] == ["time.end=0.05"]
    assert "| bangbang_node |" in p.stdout and "gamma" in p.stdout


@pytest.mark.parametrize(
    "args, needle",
    [
        (["drag_relaxation", "--schemes", "bangbang_node,nonsense"], "nonsense"),
        (["free_fall"], "drag_relaxation"),
        (["drag_relaxation", "--cells", "8,x"], "--cells"),
    ],
)
def test_cli_bad_input_one_line(tmp_path, args, needle):
    p = _sandbox(tmp_path, "study", "convergence", *args, "--out", str(tmp_path / "o"), timeout=60)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], p.stderr
    assert "Taichi" not in p.stdout + p.stderr  # stopped before any simulation
    assert not (tmp_path / "o").exists()

"""The guided lessons: each runs at --quick and what it tells the learner is what it measured.

A test per lesson runs it in this process (Taichi starts once; a quick lesson is a few runs of
a few seconds each), checks the measured outcome against the physics it teaches, checks that
the findings it printed agree with those numbers, and that its video and plots are there.
Lesson 1 runs through the command line instead, with stdin an open pipe that never sends a
line: it must not wait for a prediction. Lessons 2 to 7 run as their notebooks (written by
`sandbox lesson N --notebook DIR --quick`, executed headless by nbclient: run_notebook), which
run the lesson's own file as the script does, so one run serves both checks; lesson 1's
notebook runs in the verification tier. The framework's own behaviour (asking, not asking,
the listing, bad numbers) is tested with a lesson that runs nothing.
"""

from __future__ import annotations

import base64
import copy
import io
import json
import math
import pickle
import re
import subprocess
import sys
from pathlib import Path

import pytest

from sandbox import lesson as L
from tests import needs
from tests.cli.test_cli import REPO, _env, assert_bad_input, assert_no_taichi, sandbox

LESSONS = [1, 2, 3, 4, 5, 6, 7]


def run_quick(number: int, tmp_path) -> L.LessonResult:
    les = L.load_lesson(number)
    res = L.execute(
        les,
        quick=True,
        no_input=True,
        out=tmp_path / les.slug,
        stdout=io.StringIO(),
        progress=False,
    )
    assert res.status == "ok", res.report
    return res


def _notebook_extra() -> str | None:
    """None where a notebook can be executed here, else why not."""
    import importlib.util

    for name in ("nbclient", "nbformat", "ipykernel", "IPython"):
        if importlib.util.find_spec(name) is None:
            return f"{name} is not installed (the notebook extra: pip install -e '.[notebook]')"
    return None


NO_NOTEBOOK = _notebook_extra()


def _unescape(text: str) -> str:
    return " ".join(re.sub(r"\\(.)", r"\1", text).split())


def execute_notebook(nb, folder: Path, timeout: int = 900) -> None:
    """Run `nb` top to bottom in `folder` on a fresh kernel of this Python (a kernel spec of
    its own: a `python3` spec of the user's could name another interpreter)."""
    from unittest import mock

    from jupyter_client import KernelManager
    from nbclient import NotebookClient

    spec = folder / "jupyter" / "kernels" / "sandbox-test"
    spec.mkdir(parents=True, exist_ok=True)
    (spec / "kernel.json").write_text(
        json.dumps(
            {
                "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
                "display_name": "sandbox test",
                "language": "python",
            }
        )
    )
    with mock.patch.dict("os.environ", {"JUPYTER_PATH": str(folder / "jupyter")}):
        # the kernel is given time to end by itself: Taichi writes its kernel cache at exit
        # under a lock file, and a kernel killed then leaves the lock, and the cache unused
        km = KernelManager(kernel_name="sandbox-test", shutdown_wait_time=60.0)
        NotebookClient(
            nb,
            km=km,
            timeout=timeout,
            kernel_name="sandbox-test",
            resources={"metadata": {"path": str(folder)}},
        ).execute()


def run_notebook(number: int, tmp_path, prediction: str | None = None) -> L.LessonResult:
    """The lesson as its notebook: written by `sandbox lesson N --notebook DIR --quick`, run
    top to bottom on a fresh kernel by nbclient (headless), with `prediction` chosen on its
    widget first. Checked: it ran without an error, the runs showed their progress bars, the
    comparison video is inline (embedded, the very file the lesson wrote), one plot inline per
    plot, and the findings cell shows every finding of lesson.json; returns the LessonResult
    the kernel made (pickled by a cell added here), for the same checks as a script's run.
    Where the notebook extra is not installed the test is skipped, its reason naming the
    missing package: a test that says it runs the notebook does not run the plain lesson."""
    if NO_NOTEBOOK:
        needs.missing(NO_NOTEBOOK)
    import nbformat

    from sandbox import cli

    les = L.load_lesson(number)
    out = tmp_path / les.slug
    assert (
        cli.main(["lesson", str(number), "--quick", "--notebook", str(tmp_path), "--out", str(out)])
        == 0
    )
    path = tmp_path / f"{les.slug}.ipynb"
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert [c.source for c in code[1:]] == [
        "book.predict()",
        "book.run()",
        "book.show_videos()",
        "book.show_plots()",
        "book.show_findings()",
        "book.explain()",
        "book.next_step()",
    ]
    at = nb.cells.index(code[1]) + 1
    if prediction is not None:  # as a learner clicks the choice
        nb.cells.insert(at, nbformat.v4.new_code_cell(f"book.choice.value = {prediction!r}"))
    kept = tmp_path / "result.pickle"
    nb.cells.append(
        nbformat.v4.new_code_cell(
            f"import pickle; pickle.dump(book.result, open({str(kept)!r}, 'wb'))"
        )
    )
    execute_notebook(nb, tmp_path)
    res = pickle.loads(kept.read_bytes())
    assert res.status == "ok", res.report

    def shown(source, kind):
        cell = next(c for c in nb.cells if c.cell_type == "code" and c.source == source)
        return [o["data"][kind] for o in cell.outputs if kind in o.get("data", {})]

    assert shown("book.predict()", "application/vnd.jupyter.widget-view+json")
    bars = shown("book.run()", "text/html")
    assert len(bars) >= 2, bars
    assert all("<progress" in b and "</progress> ended: " in b for b in bars), bars
    videos = shown("book.show_videos()", "text/html")
    assert len(videos) == len(res.videos) >= 1
    for html, video in zip(videos, res.videos):
        data = re.search(r'src="data:video/mp4;base64,([^"]+)"', html)
        assert "<video" in html and data, html[:200]
        assert base64.b64decode(data.group(1)) == video.read_bytes()
    assert len(shown("book.show_plots()", "image/png")) == len(res.plots) >= 1
    page = _unescape(" ".join(shown("book.show_findings()", "text/markdown")))
    rec = json.loads((out / "lesson.json").read_text())
    assert rec["findings"] and rec["prediction"] == prediction
    for f in rec["findings"]:
        assert " ".join(f["text"].split()) in page, f["text"]
        assert ("agrees: " if f["agrees"] else "disagrees with the lesson") in page
    assert _unescape(shown("book.explain()", "text/markdown")[0])
    assert les.extend(res.outcome).command in shown("book.next_step()", "text/markdown")[0]
    return res


def test_a_notebook_test_without_the_notebook_extra_is_skipped_naming_the_package(
    tmp_path, monkeypatch
):
    # where the extra is missing, run_notebook skips with the reason, and runs nothing else
    why = _notebook_extra() or "nbclient is not installed (the notebook extra)"
    monkeypatch.setattr(sys.modules[__name__], "NO_NOTEBOOK", why)
    monkeypatch.delenv("CI", raising=False)  # with CI set the same line fails the test instead
    with pytest.raises(pytest.skip.Exception, match=re.escape(why.split()[0])):
        run_notebook(2, tmp_path)
    assert not any(tmp_path.iterdir())


def check_outputs(res: L.LessonResult, videos: list[str], plots: list[str]) -> None:
    from sandbox.video import probe

    for name in videos:
        path = res.out / name
        frames, fps, size = probe(path)
        assert frames > 1 and size[0] > 0, (name, frames, size)
        for which in ("first", "last"):
            assert (res.out / name.replace(".mp4", f"_{which}.png")).stat().st_size > 0
    for name in plots:
        assert (res.out / name).stat().st_size > 1000, name
    rec = json.loads((res.out / "lesson.json").read_text())
    assert rec["status"] == "ok" and rec["quick"] is True
    assert rec["findings"] and rec["outcome"]
    report = (res.out / "report.txt").read_text()
    assert report == res.report
    for f in res.observation.findings:  # what it found is what it printed
        assert " ".join(f.text.split())[:60] in " ".join(report.split())


def agree(res: L.LessonResult, *keys: str) -> None:
    for k in keys:
        f = res.observation.finding(k)
        assert f.agrees, f.text


def contradicts(number: int, outcome: dict, mutations: dict) -> None:
    """Each finding can come out the other way: the lesson's own observe(), fed its measured
    outcome with the numbers the finding rests on changed to contradict the lesson, marks
    that finding as disagreeing (and says so in words other than the agreeing ones)."""
    les = L.load_lesson(number)
    agreeing = {f.key: f.text for f in les.observe(copy.deepcopy(outcome)).findings}
    for key, mutate in mutations.items():
        m = copy.deepcopy(outcome)
        mutate(m)
        f = les.observe(m).finding(key)
        assert not f.agrees, (number, key, f.text)
        assert f.text != agreeing[key], (number, key)


def _set(path: str, value):
    """A mutation: m[a][b]... = value (or value(old) if callable)."""
    keys = path.split("/")

    def mutate(m):
        d = m
        for k in keys[:-1]:
            d = d[int(k)] if isinstance(d, list) else d[k]
        last = int(keys[-1]) if isinstance(d, list) else keys[-1]
        d[last] = value(d[last]) if callable(value) else value

    return mutate


def _both(*mutations):
    def mutate(m):
        for f in mutations:
            f(m)

    return mutate


# ----------------------------------------------------------------------------- the lessons
def test_lesson_1_two_phases_from_the_command_line_without_a_terminal(tmp_path):
    # stdin is a pipe that stays open and silent: a lesson that read it would hang here
    proc = subprocess.run(
        [sys.executable, "-m", "sandbox", "lesson", "1", "--quick", "--out", str(tmp_path / "l1")],
        cwd=tmp_path,
        env=_env(),
        stdin=subprocess.PIPE,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "not asked: stdin is not a terminal" in proc.stdout
    rec = json.loads((tmp_path / "l1" / "lesson.json").read_text())
    assert rec["prediction"] is None and rec["answer"] == "c"
    m = rec["outcome"]
    assert m["none"]["drift_alpha"] < 1e-9 and m["none"]["drift_beta"] < 1e-9
    assert m["alone"]["max_velocity_difference"] < 1e-9
    assert m["none"]["speed_left"] > 0.999  # they pass through each other
    assert m["svf_node"]["speed_left"] < 0.2  # drag pulls them together
    assert m["svf_node"]["drift_total"] < 1e-9
    assert all(f["agrees"] for f in rec["findings"]), rec["findings"]
    contradicts(
        1,
        m,
        {
            "separate_momentum": _set("none/drift_alpha", 0.1),
            "parallel_analyses": _set("alone/max_velocity_difference", 1.0),
            "drag_exchanges": _set("svf_node/speed_left", 0.9),
        },
    )
    # the first screen shows the phenomenon: the measured numbers within the first 30 lines
    head = proc.stdout.splitlines()[:30]
    assert any(line.strip().startswith("- No interaction") for line in head), head
    assert (tmp_path / "l1" / "two_phases.mp4").stat().st_size > 0
    assert (tmp_path / "l1" / "momentum.png").stat().st_size > 0


@pytest.mark.verification  # lesson 1's runs again (the fast tier runs it from the command line)
def test_lesson_1_as_a_notebook_shows_its_video_and_findings(tmp_path):
    if NO_NOTEBOOK:
        needs.missing(NO_NOTEBOOK)
    res = run_notebook(1, tmp_path)
    agree(res, "separate_momentum", "parallel_analyses", "drag_exchanges")
    assert res.observation.answer == "c"


def test_lesson_2_drag_mu5_relaxes_five_times_faster_near_the_analytic_solution(tmp_path):
    res = run_notebook(2, tmp_path, prediction="c")  # the notebook, from its widget
    r1, r5 = res.outcome["runs"]["1"], res.outcome["runs"]["5"]
    assert r1["E_rel"] < 0.05 and r5["E_rel"] < 0.05
    speedup = r1["tau_fitted"] / r5["tau_fitted"]
    assert 4.5 < speedup < 5.5
    assert r5["left_simulated"] < r1["left_simulated"]
    agree(res, "analytic_mu1", "analytic_mu5", "speedup", "shared_volume")
    for r in (r1, r5):  # the overlap of disk and strip, less than the disk
        assert 0.5 * r["V_disk"] < r["V_shared"] < 0.9 * r["V_disk"]
    contradicts(
        2,
        res.outcome,
        {
            "analytic_mu1": _set("runs/1/E_rel", 0.2),
            "speedup": _set("runs/5/tau_fitted", r1["tau_fitted"] / 2),
        },
    )
    # bang-bang at the nodes counts a cell's whole volume wherever both phases have mass: on
    # this grid its fitted tau lies nearer the disk's whole volume than the shared one
    les = L.load_lesson(2)
    ctx = L.Context(les, tmp_path / "other", quick=True, say=lambda *a: None, progress=False)
    bb = ctx.compare(
        "bangbang",
        "drag_relaxation_mu1",
        [("interaction.drag", ["1", "5"])],
        [
            "interaction.scheme=bangbang_node",
            f"domain.cells={res.outcome['cells']}".replace(" ", ""),
            "time.end=1.0",
            "time.output_every=0.04",
        ],
        video=False,
    )
    fitted = {
        v.values["interaction.drag"]: L.fit_decay(
            v.history["time"], L.relative_speed(v.history, "alpha", "beta")
        )
        for v in bb.variants
    }
    contradicts(
        2,
        res.outcome,
        {
            "shared_volume": _both(
                _set("runs/1/tau_fitted", fitted["1"]), _set("runs/5/tau_fitted", fitted["5"])
            )
        },
    )
    assert res.observation.answer == "c"
    assert f"relaxes {L.num(speedup)} times faster" in res.report
    check_outputs(res, ["drag.mp4"], ["relaxation.png"])


# a whole lesson's runs, its findings contradicted; the fast tier runs lessons 1 and 2
@pytest.mark.verification
def test_lesson_3_svf_is_more_accurate_than_bangbang_at_equal_cost(tmp_path):
    res = run_notebook(3, tmp_path)
    runs = res.outcome["runs"]
    by = {(r["scheme"], r["N"]): r for r in runs}
    for N in {r["N"] for r in runs}:
        assert by[("svf_node", N)]["E_rel"] * 5 < by[("bangbang_node", N)]["E_rel"]
        assert by[("svf_node", N)]["steps"] == pytest.approx(
            by[("bangbang_node", N)]["steps"], rel=0.01
        )
    fits = res.outcome["fits"]
    assert fits["svf_node"]["gamma"] > fits["bangbang_node"]["gamma"] + 0.5
    # same_cost is judged by the timing's own spread on this machine, so either verdict can be
    # right here: its contradiction below times a costlier scheme
    agree(res, "equal_cost", "coarse_beats_fine", "rates", "same_steps", "refine_steps")
    # the cost is each scheme's step timed alone (the bench's machinery), not the runs' seconds
    for r in runs:
        assert r["blocks"] >= 3 and r["step_ms"] > 0 and r["step_spread"] >= 0
        assert r["cost_s"] == pytest.approx(r["steps"] * r["step_ms"] / 1e3, rel=1e-12)
    assert "spread by up to" in res.report
    i_sv = [i for i, r in enumerate(runs) if r["scheme"] == "svf_node"]
    Ns = sorted({r["N"] for r in runs})
    i_fine_bb = next(
        i for i, r in enumerate(runs) if r["scheme"] == "bangbang_node" and r["N"] == Ns[-1]
    )
    i_coarse_sv = next(i for i in i_sv if runs[i]["N"] == Ns[0])
    contradicts(
        3,
        res.outcome,
        {
            "equal_cost": _both(*(_set(f"runs/{i}/E_rel", lambda e: e * 100) for i in i_sv)),
            "same_steps": _set(f"runs/{i_sv[0]}/steps", lambda n: int(n * 1.5)),
            "coarse_beats_fine": _set(f"runs/{i_coarse_sv}/E_rel", 10 * runs[i_fine_bb]["E_rel"]),
            "rates": _set("fits/svf_node/gamma", fits["bangbang_node"]["gamma"]),
        },
    )
    assert res.observation.answer == "c"
    check_outputs(res, ["accuracy_cost.mp4"], ["accuracy_cost.png"])
    # the steps stop doubling with the time step fixed (time.dt, not the CFL's): SVF's runs on
    # the same grids at the finer grid's step
    les = L.load_lesson(3)
    ctx = L.Context(les, tmp_path / "other", quick=True, say=lambda *a: None, progress=False)
    grids = {r["N"]: r["grid"] for r in runs}
    dt = 0.9 * 0.78 / by[("svf_node", Ns[-1])]["steps"]
    fixed = ctx.compare(
        "fixed_dt",
        "drag_relaxation",
        [("domain.cells", [grids[N] for N in Ns])],
        ["interaction.scheme=svf_node", f"time.dt={dt:.4g}", "time.output_every=0.02"],
        video=False,
    )
    steps = {
        int(v.values["domain.cells"].strip("[]").split(",")[1]): v.summary["steps"]
        for v in fixed.variants
    }
    assert len(set(steps.values())) == 1, steps
    contradicts(
        3,
        res.outcome,
        {"refine_steps": _both(*(_set(f"runs/{i}/steps", steps[runs[i]["N"]]) for i in i_sv))},
    )
    # SVF's step timed on the grid twice as fine in SVF's place (four times the cells), as the
    # lesson times its schemes: a costlier step, which the timing's spread cannot hide unless
    # this machine is noisier than that factor
    from sandbox import bench
    from sandbox.scenario import load_scenario

    def scene(scheme, N):
        return load_scenario(
            "drag_relaxation", [f"interaction.scheme={scheme}", f"domain.cells=[{2 * N},{N}]"]
        )

    timed = {
        N: bench.time_alternating(
            [scene("bangbang_node", N), scene("svf_node", 2 * N)], "cpu", 0.3, 5
        )
        for N in Ns
    }
    c = {N: t[1]["ms_per_step"] / t[0]["ms_per_step"] for N, t in timed.items()}
    noise = {N: max(x["spread"] for x in t) for N, t in timed.items()}
    if all(abs(c[N] - 1) <= noise[N] for N in Ns):
        pytest.skip(f"timing noise here ({noise}) hides a step on four times the cells ({c})")

    def finer(m):
        for r in m["runs"]:
            t = timed[r["N"]][r["scheme"] == "svf_node"]
            r.update(step_ms=t["ms_per_step"], step_spread=t["spread"])
            r["cost_s"] = r["steps"] * r["step_ms"] / 1e3

    contradicts(3, res.outcome, {"same_cost": finer})
    print(f"same_cost contradicted: SVF on the finer grid {c} times bang-bang, spread {noise}")


# a whole lesson's runs, its findings contradicted; the fast tier runs lessons 1 and 2
@pytest.mark.verification
def test_lesson_4_particle_sums_do_not_cancel_and_the_correction_keeps_momentum(tmp_path):
    res = run_notebook(4, tmp_path)
    sc = res.outcome["schemes"]
    assert all(sc[s]["drift"] < 1e-9 for s in sc)
    bb, svf = sc["bangbang_particle"], sc["svf_particle"]
    assert bb["measured"] and svf["measured"]
    assert bb["net_impulse"] > 1e-2 and bb["local_mismatch"] > 0.1
    assert svf["local_mismatch"] > 0.01
    assert min(sc, key=lambda s: sc[s]["E_rel"]) in ("svf_node", "svf_particle")
    assert sc["bangbang_particle"]["E_rel"] < sc["bangbang_node"]["E_rel"]
    agree(
        res,
        "momentum_kept",
        "imbalance_bangbang_particle",
        "imbalance_svf_particle",
        "best",
        "accuracy_bangbang",
        "accuracy_svf",
    )
    contradicts(
        4,
        res.outcome,
        {
            "momentum_kept": _set("schemes/svf_node/drift", 1e-3),
            "imbalance_bangbang_particle": _set("schemes/bangbang_particle/local_mismatch", 1e-3),
            "imbalance_svf_particle": _set("schemes/svf_particle/local_mismatch", 1e-3),
            "accuracy_bangbang": _set(
                "schemes/bangbang_particle/E_rel", 2 * sc["bangbang_node"]["E_rel"]
            ),
            "accuracy_svf": _set("schemes/svf_particle/E_rel", 1.5 * sc["svf_node"]["E_rel"]),
            "best": _set("schemes/bangbang_particle/E_rel", 1e-12),
        },
    )
    assert res.observation.answer == "b"
    check_outputs(res, ["node_particle.mp4"], ["node_particle.png"])


# a whole lesson's runs, its findings contradicted; the fast tier runs lessons 1 and 2
@pytest.mark.verification
def test_lesson_5_anti_locking_cures_the_beam_and_the_stiff_fluid_but_not_for_free(tmp_path):
    res = run_notebook(5, tmp_path)
    c, lv, wa = (res.outcome[k] for k in ("cantilever", "leveling", "water"))
    off, on = c["off"]["tip_deflection_ratio"], c["on"]["tip_deflection_ratio"]
    assert off < 0.75 and abs(on - 1) < abs(off - 1)  # toward 1
    assert lv["off"]["surface_slope"] > 1.5 * lv["off"]["yield_slope"]
    assert lv["on"]["surface_slope"] < lv["off"]["surface_slope"] / 3
    assert abs(wa["off"]["surface_slope"]) < 0.1  # plain water does not lock
    assert wa["on"]["residual_speed"] > 5 * wa["off"]["residual_speed"]  # the price
    agree(
        res,
        "beam_locks",
        "beam_cured",
        "fluid_freezes",
        "fluid_levels",
        "water_does_not_lock",
        "price_pure_average",
    )
    contradicts(
        5,
        res.outcome,
        {
            "beam_locks": _set("cantilever/off/tip_deflection_ratio", 0.95),
            "beam_cured": _set("cantilever/on/tip_deflection_ratio", 0.7),
            "fluid_freezes": _set("leveling/off/surface_slope", lv["off"]["yield_slope"]),
            "fluid_levels": _set("leveling/on/surface_slope", lv["off"]["surface_slope"]),
            "water_does_not_lock": _set("water/off/surface_slope", 0.5),
            "price_pure_average": _set("water/on/residual_speed", wa["off"]["residual_speed"]),
        },
    )
    assert res.observation.answer == "c"
    check_outputs(
        res, ["cantilever.mp4", "leveling.mp4", "water_pure_average.mp4"], ["locking.png"]
    )
    # at t = 3 the locked stiff fluid still settles: the default share's price is not judged
    assert lv["off"]["residual_speed"] > 0.01 * lv["h"]
    assert "price_default_share" not in {f.key for f in res.observation.findings}
    assert "price is not judged at t = 3 s" in res.report
    # where the locked run comes to rest (16 x 12 to t = 12) the price is judged: it shows
    # with the default share, and not with the share at 1 (each particle's own strain alone,
    # the cure undone)
    les = L.load_lesson(5)
    ctx = L.Context(les, tmp_path / "other", quick=True, say=lambda *a: None, progress=False)
    coarse = ["domain.cells=[16,12]"]
    off = ctx.compare("rest_off", "leveling", [("anti_locking", ["false"])], coarse, video=False)
    on = ctx.compare(
        "rest_on",
        "leveling",
        [("anti_locking_stabilization", ["0.3", "1"])],
        coarse + ["anti_locking=true"],
        video=False,
    )
    speed = {"off": off.variants[0].metrics["residual_speed"]}
    speed.update(
        {v.values["anti_locking_stabilization"]: v.metrics["residual_speed"] for v in on.variants}
    )
    at_rest = copy.deepcopy(res.outcome)
    at_rest["leveling"].update(t_end=off.variants[0].summary["time"], h=1 / 16)
    at_rest["leveling"]["off"]["residual_speed"] = speed["off"]
    at_rest["leveling"]["on"]["residual_speed"] = speed["0.3"]
    shown = les.observe(at_rest).finding("price_default_share")
    assert shown.agrees, (shown.text, speed)
    contradicts(
        5,
        at_rest,
        {"price_default_share": _set("leveling/on/residual_speed", speed["1"])},
    )


# a whole lesson's runs, its findings contradicted; the fast tier runs lessons 1 and 2
@pytest.mark.verification
def test_lesson_7_the_dam_seeps_alike_and_only_the_weaker_face_sloughs(tmp_path):
    res = run_notebook(7, tmp_path)
    weak, strong = res.outcome["runs"]["0.02"], res.outcome["runs"]["0.04"]
    for r in (weak, strong):
        assert r["front_position"] > 0.9 and r["front_time.25"] < r["front_time.75"]
    assert weak["toe_displacement"] > 2 * strong["toe_displacement"] > 0
    assert weak["crest_settlement"] > strong["crest_settlement"]
    agree(res, "same_seepage", "weak_face_fails")
    contradicts(
        7,
        res.outcome,
        {
            "same_seepage": _set(
                "runs/0.02/front_time.50",
                lambda t: t + max(0.2 * strong["front_time.50"], 2 * weak["output_every"]),
            ),
            "weak_face_fails": _set("runs/0.02/toe_displacement", strong["toe_displacement"]),
        },
    )
    assert res.observation.answer == "c"
    check_outputs(res, ["dam.mp4"], ["seepage_and_failure.png"])


# a whole lesson's runs, its findings contradicted; the fast tier runs lessons 1 and 2
@pytest.mark.verification
def test_lesson_6_naive_model_drains_faster_than_darcy(tmp_path):
    res = run_notebook(6, tmp_path)
    p, f, j = (res.outcome[k] for k in ("permeameter", "filter_stone", "filter_stone_jitter"))
    assert abs(p["pore"]["darcy_ratio"] - 1) <= 0.05
    assert p["naive"]["darcy_ratio"] > 1.5
    assert p["naive"]["drained"] > p["pore"]["drained"]
    assert p["naive"]["max_saturation"] > 1.3
    for side in ("off", "on"):
        assert abs(f[side]["drainage_rate"] / f[side]["darcy_rate"] - 1) <= 0.05
        assert 0 < j[side]["penetration_spread"] < 0.25 * j["h"] / j["L"]
    assert j["seed_jitter"] == 0.3
    agree(
        res,
        "darcy",
        "naive_fast",
        "overfill",
        "filter_darcy",
        "filter_surface",
        "front_even",
        "filter_pressure_field",
    )
    # the findings come out the other way on runs this engine gives: the permeameter with the
    # pore-space continuity off; the filter stone at 24 x 24 (the outlet's one-cell reach);
    # the jittered stone with its water at the numerics' 2 x 2 particles a cell and the most
    # jitter a scene takes; the jittered pair's surfaces with anti-locking's the other way
    les = L.load_lesson(6)
    mod = sys.modules[type(les).__module__]
    ctx = L.Context(les, tmp_path / "other", quick=True, say=lambda *a: None, progress=False)
    coarse = ctx.compare(
        "coarse",
        "filter_stone",
        [("anti_locking", ["false", "true"])],
        ["domain.cells=[24,24]", "time.end=2.5"],
        video=False,
    )
    coarse_stone = {
        ("on" if v.values["anti_locking"] == "true" else "off"): v.metrics for v in coarse.variants
    }
    ratios = [r["drainage_rate"] / r["darcy_rate"] for r in coarse_stone.values()]
    assert max(abs(r - 1) for r in ratios) > 0.05, ratios
    rough = mod.jittered(
        ctx.compare(
            "rough",
            "filter_stone",
            [("anti_locking", ["false", "true"])],
            [
                "numerics.seed_jitter=0.5",
                "phases.water.particles_per_cell=2",
                f"time.end={mod.JITTER_END}",
            ],
            video=False,
        )
    )
    swapped = {**j, "off": j["on"], "on": j["off"]}

    def stone(side_metrics):
        def mutate(m):
            for side, metrics in side_metrics.items():
                m["filter_stone"][side].update(
                    {k: metrics[k] for k in ("drainage_rate", "darcy_rate", "darcy_ratio")}
                )

        return mutate

    contradicts(
        6,
        res.outcome,
        {
            "darcy": _set("permeameter/pore", copy.deepcopy(p["naive"])),
            "naive_fast": _set("permeameter/naive/darcy_ratio", 1.0),
            "overfill": _set("permeameter/naive/max_saturation", p["pore"]["max_saturation"]),
            "filter_darcy": stone(coarse_stone),
            "filter_surface": _set("filter_stone_jitter", swapped),
            "front_even": _set("filter_stone_jitter", rough),
            "filter_pressure_field": _set(
                "filter_stone/on/pressure_field_error", f["off"]["pressure_field_error"]
            ),
        },
    )
    # the surface sentence says what was measured, whichever way it came out
    text = res.observation.finding("filter_surface").text
    fo, fn = j["off"]["surface_flatness"], j["on"]["surface_flatness"]
    word = "about the same" if abs(fn / fo - 1) <= 0.1 else "smoother" if fn < fo else "rougher"
    assert word in text
    assert res.observation.answer == "b"
    check_outputs(res, ["permeameter.mp4", "filter_stone.mp4"], ["seepage.png"])


# ----------------------------------------------------------------------------- the framework
class _Nothing(L.Lesson):
    """A lesson that runs nothing: the framework's course without a simulation."""

    number, name, title = 9, "nothing", "Nothing runs"
    goal = "Test the framework."
    question = "Which?"
    choices = {"a": "this one", "b": "that one"}
    explanation = "Because."

    def run(self, ctx):
        with ctx.figure("plot") as (fig, ax):
            ax.plot([0, 1], [0, 1])
        return {"x": 1.5, "nan": math.nan}

    def observe(self, m):
        return L.Observation(
            [f"x = {L.num(m['x'])}"],
            ["a table"],
            [L.Finding("k", f"x is {L.num(m['x'])}", True)],
            answer="a",
        )

    def extend(self, m):
        return L.Extension("Try this.", "sandbox list")


class _Stdin:
    def __init__(self, lines, tty):
        self.lines, self.tty, self.reads = list(lines), tty, 0

    def isatty(self):
        return self.tty

    def readline(self):
        self.reads += 1
        if self.tty is False:
            raise AssertionError("read a stdin that is not a terminal")
        return self.lines.pop(0) if self.lines else ""


def test_no_input_and_a_pipe_never_read_stdin(tmp_path):
    # --no-input with a terminal that would answer; no flag with a pipe that must not be read
    for case, no_input, stdin in (
        ("flag", True, _Stdin(["b\n"], True)),
        ("pipe", False, _Stdin(["b\n"], False)),
    ):
        out = io.StringIO()
        res = L.execute(_Nothing(), no_input=no_input, out=tmp_path / case, stdin=stdin, stdout=out)
        assert stdin.reads == 0 and res.prediction is None and res.status == "ok"
        assert "not asked" in out.getvalue()
        rec = json.loads((tmp_path / case / "lesson.json").read_text())
        assert rec["outcome"]["nan"] is None and rec["answer"] == "a"
        assert (tmp_path / case / "plot.png").is_file()


def test_a_terminal_is_asked_and_the_answer_is_compared(tmp_path):
    stdin = _Stdin(["x\n", "B\n"], True)
    out = io.StringIO()
    res = L.execute(_Nothing(), out=tmp_path, stdin=stdin, stdout=out)
    assert res.prediction == "b" and stdin.reads == 2
    text = out.getvalue()
    assert "expected one of a, b, found 'x'" in text
    assert "You predicted b); the measurement supports a) this one" in text
    assert text.index("x = 1.5") < text.index("Explain:")
    # end of input (Ctrl-D) skips the prediction
    assert L.ask({"a": "", "b": ""}, _Stdin([], True), lambda *a, **k: None) is None


def test_words_follow_the_numbers():
    assert L.compared(1.0, 10.0) == "10 times smaller"
    assert L.compared(3.0, 1.0, larger="rougher") == "3 times rougher"
    assert L.compared(1.02, 1.0).startswith("about the same")
    assert L.pct(0.153) == "15%" and L.pct(1.2) == "120%" and L.num(3.4e-5) == "3.40e-5"
    # more integer digits than asked for: rounded, not "1e+02"
    assert L.num(100.0, 2) == "100" and L.num(99.4, 2) == "99" and L.num(1234.5) == "1234"
    assert L.fit_decay(
        [0, 1, 2, 3], [1, math.exp(-2), math.exp(-4), math.exp(-6)], lo=1e-3, hi=1.0
    ) == pytest.approx(0.5)


def test_lesson_files_are_numbered_in_order_and_name_themselves():
    files = L.lesson_files()
    assert list(files) == list(range(1, len(files) + 1)) and len(files) >= 6
    for n, path in files.items():
        les = L.load_lesson(n)
        assert les.number == n and path.stem == les.slug
        assert les.goal and les.question and len(les.choices) >= 2 and les.explanation


def test_lesson_command_lists_and_rejects_before_taichi(tmp_path):
    ok = sandbox(tmp_path, "lesson")
    assert ok.returncode == 0, ok.stderr
    assert_no_taichi(ok)
    assert all(f" {n}  " in ok.stdout for n in LESSONS), ok.stdout
    for args in (
        ("lesson", "99"),
        ("lesson", "abc"),
        ("lesson", "1", "--quick", "--out", str(REPO / "pyproject.toml")),
    ):
        res = sandbox(tmp_path, *args)
        lines = assert_bad_input(res)
        assert_no_taichi(res)
        if args[1] == "99":
            assert "lesson 99" in lines[0] and "1, 2, 3" in lines[0]


def test_lesson_file_runs_as_a_script(tmp_path):
    env = _env()
    env.pop("PYTHONPATH")  # the file finds the sandbox package beside lessons/ itself
    res = subprocess.run(
        [sys.executable, str(REPO / "lessons" / "02_drag.py"), "--help"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 0, res.stderr
    assert "--quick" in res.stdout and "--no-input" in res.stdout


# ----------------------------------------------------------------------------- the lessons' page
def _fake_execute(outcomes: dict):
    """L.execute as far as write_all sees it: lesson.json written from a made-up outcome."""

    def execute(les, quick=False, no_input=False, out=None, **_):
        size = "quick" if quick else "full"
        m = outcomes[(les.number, size)]
        rec = {
            "lesson": les.slug,
            "number": les.number,
            "title": les.title,
            "quick": quick,
            "status": "ok",
            "prediction": None,
            "answer": "a",
            "findings": [
                {"key": "k1", "text": f"{size}: tau {m['tau']} | fits", "agrees": True},
                {"key": "k2", "text": f"{size}: drift", "agrees": size == "full"},
            ],
            "headline": [f"{size} headline of lesson {les.number}"],
            "outcome": m,
            "files": [],
            "wall_s": 12.3,
        }
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "lesson.json").write_text(json.dumps(rec))
        return L.LessonResult(les.slug, "ok", m, None, None, [], Path(out), "", 12.3)

    return execute


def test_the_lessons_page_keeps_full_size_when_a_quick_run_is_written(tmp_path, monkeypatch):
    outcomes = {
        (1, "full"): {"tau": 1.0612345, "runs": [{"E": 0.0724}, {"E": 3.51e-6}]},
        (1, "quick"): {"tau": 1.07, "runs": [{"E": 0.151}]},
        (2, "quick"): {"tau": 0.2, "runs": []},
    }
    monkeypatch.setattr(L, "execute", _fake_execute(outcomes))
    page = tmp_path / "docs" / "lessons.md"
    L.write_all([1], False, page, out=tmp_path / "out")
    first = json.loads(page.with_suffix(".json").read_text())
    assert list(first["records"]) == ["01_two_phases:full"]
    text, code = L.write_all([1, 2], True, page, out=tmp_path / "out")
    assert code == 0 and page.read_text() == text
    store = json.loads(page.with_suffix(".json").read_text())
    assert list(store["records"]) == ["01_two_phases:full", "01_two_phases:quick", "02_drag:quick"]
    assert store["records"]["01_two_phases:full"]["session"] == "1"  # kept, and its run
    assert set(store["sessions"]) == {"1", "2"} and "--quick" in store["sessions"]["2"]["scope"]
    one = text.split("## Lesson 1:")[1].split("## Lesson 2:")[0]
    assert "full headline of lesson 1" in one and "quick headline of lesson 1" in one
    # each finding's verdict at both sizes, a bar in its text escaped; figures rounded
    assert "| k1 | agrees: full: tau 1.0612345 \\| fits | agrees: quick: tau 1.07 \\| fits |" in one
    assert "| k2 | agrees: full: drift | **disagrees**: quick: drift |" in one
    assert "| tau | 1.06 | 1.07 |" in one and "| runs[1].E | 3.51e-6 |  |" in one
    assert "| runs[0].E | 0.0724 | 0.151 |" in one
    # every lesson has its section; those never run say so
    assert all(f"## Lesson {n}:" in text for n in LESSONS)
    three = text.split("## Lesson 3:")[1].split("## Lesson 4:")[0]
    assert three.count("not measured") == 2
    assert "| 2: Drag pulls the phases together | not measured | ok, 1 of 2 findings agree" in text


@pytest.mark.verification  # a real lesson in a fresh process; the fast tier writes the page from
# synthetic outcomes (test_the_lessons_page_keeps_full_size_when_a_quick_run_is_written)
def test_lesson_all_writes_the_page_of_one_quick_lesson(tmp_path):
    page = tmp_path / "lessons.md"
    res = sandbox(
        tmp_path,
        "lesson",
        "all",
        "--quick",
        "--only",
        "1",
        "--write",
        page,
        "--out",
        tmp_path / "runs",
        "--quiet",
        timeout=600,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    text = page.read_text()
    assert "| 1: Two phases, one space | not measured | ok, 3 of 3 findings agree" in text
    rec = json.loads((tmp_path / "runs" / "01_two_phases" / "lesson.json").read_text())
    for f in rec["findings"]:
        assert f"| {f['key']} |  | agrees: " in text
    assert f"| none.speed_left |  | {L.num(rec['outcome']['none']['speed_left'])} |" in text


def test_lesson_write_and_only_are_refused_without_all(tmp_path):
    for args in (
        ("lesson", "1", "--write", str(tmp_path / "p.md")),
        ("lesson", "all", "--only", "99"),
        ("lesson", "all", "--write", str(tmp_path)),
    ):
        res = sandbox(tmp_path, *args)
        assert_bad_input(res)
        assert_no_taichi(res)
    assert not (tmp_path / "p.md").exists()


def test_notebook_flag_writes_notebooks_and_runs_nothing(tmp_path, capsys):
    """`--notebook DIR` writes notebooks (nbformat 4, with the lesson's goal and question from
    its own text; run_notebook validates one against nbformat's schema) and starts no Taichi;
    a folder that cannot be made is one line, exit 2; `python lessons/NN_name.py --notebook
    DIR` writes the same notebook."""
    res = sandbox(tmp_path, "lesson", "all", "--notebook", str(tmp_path / "nb"), "--quick")
    assert res.returncode == 0, res.stderr
    assert_no_taichi(res)
    for les in L.catalogue():
        nb = json.loads((tmp_path / "nb" / f"{les.slug}.ipynb").read_text())
        assert nb["nbformat"] == 4 and nb["metadata"]["sandbox"] == {
            "lesson": les.slug,
            "quick": True,
        }
        text = "".join("".join(c["source"]) for c in nb["cells"])
        assert " ".join(les.goal.split()) in text and " ".join(les.question.split()) in text
        assert f"LessonBook({les.number}, quick=True)" in text
        assert len({c["id"] for c in nb["cells"]}) == len(nb["cells"])
    script = subprocess.run(
        [
            sys.executable,
            str(REPO / "lessons" / "02_drag.py"),
            "--quick",
            "--notebook",
            str(tmp_path / "again"),
        ],
        cwd=tmp_path,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert script.returncode == 0, script.stderr
    assert (tmp_path / "again" / "02_drag.ipynb").read_text() == (
        tmp_path / "nb" / "02_drag.ipynb"
    ).read_text()
    from sandbox import cli

    capsys.readouterr()
    assert cli.main(["lesson", "1", "--notebook", str(REPO / "pyproject.toml" / "x")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("--notebook ") and "folder" in err[0], err

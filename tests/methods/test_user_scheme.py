"""A learner's own drag scheme (methods/drag/user.py, docs/write-a-scheme.md): loaded from a
file beside the scene, run like the shipped ones, and every bad file or function one line and
exit 2. The registry (methods/drag/) that the validator, the live switch and play read."""

import json
import subprocess
import sys

import pytest
import yaml

from sandbox.methods import drag
from sandbox.scenario import ScenarioError, load_scenario
from tests.engine import safety_net as net

SVF_AGAIN = '''
def svf_again(phi_a, phi_b, m_a, m_b, mu, vol):
    """svf_node's factor, written by a learner."""
    return mu * vol * (phi_a * phi_b)
'''
# the safety net's case with svf_node on the plainest numerics
CASE = "svf_node-bbar-linear-musl-flip-solid-neo_hookean"


def _scene(tmp_path, scheme, name="scene.yaml", case=CASE):
    entry = next(e for e in net.load()["cases"] if net.case_id(e["case"]) == case)
    doc = net.scene(entry["case"])
    doc["interaction"]["scheme"] = scheme
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path, entry


def test_registry_lists_each_shipped_scheme_once_with_its_file():
    assert drag.names()[: len(drag.SHIPPED)] == drag.SHIPPED
    for name in drag.SHIPPED:
        s = drag.get(name)
        assert s.name == name and drag.of(drag.code(name)) is s
        assert (s.factor is not None) == s.node and s.source is None
    with pytest.raises(ValueError):
        drag.register(drag.Scheme("svf_node", "node", svf=True, summary="x"))


def test_a_learners_scheme_equal_to_svf_node_gives_its_moments(tmp_path):
    """The file's function is compiled into the step as svf_node's is: written the same, the
    safety net's svf_node case comes out the same."""
    from sandbox.engine import Simulation

    (tmp_path / "mine.py").write_text(SVF_AGAIN)
    path, entry = _scene(tmp_path, "mine.py:svf_again")
    scn = load_scenario(str(path))
    assert scn.interaction.scheme == "mine.py:svf_again"
    assert drag.get("mine.py:svf_again").node
    sim = Simulation(scn)
    for _ in range(net.STEPS):
        sim.step(net.DT)
    got = {}
    for name in sim.phase_names:
        import numpy as np

        p = sim.particles(name, fields=("x", "v"))
        q = np.hstack([p["x"] / net.SIZE, p["v"] / np.sqrt(net.G * net.SIZE)])
        got[name] = [float(v) for k in net.ORDERS for v in np.mean(q**k, axis=0)]
    assert net.deviation(got, entry["moments"]) <= 1
    assert "interaction:mine.py:svf_again" in sim.compiled_effects
    sim.set_setting("scheme", "bangbang_node")  # switchable like the shipped ones
    sim.set_setting("scheme", "mine.py:svf_again")


BAD = {
    "missing.py:f": "expected missing.py beside the scene",
    "../mine.py:f": "no folders, no URLs",
    "https://x.py:f": "no folders, no URLs",
    "bad.py:f": "bad.py:1: expected a file that runs, found SyntaxError",
    "raises.py:f": "raises.py:1: expected a file that runs, found ZeroDivisionError",
    "mine.py:nothere": "expected a function nothere in mine.py, found nothing of that name",
    "mine.py:NOT_A_FUNCTION": "expected a function NOT_A_FUNCTION in mine.py, found a int",
    "mine.py:two": "expected two(phi_a, phi_b, m_a, m_b, mu, vol), found two(phi, mu)",
    "mine.py:listy": "expected listy to give a number",
    "mine.py:negative": "expected negative to give a drag factor >= 0",
}
FILES = {
    "mine.py": SVF_AGAIN
    + """
NOT_A_FUNCTION = 3


def two(phi, mu):
    return mu


def listy(phi_a, phi_b, m_a, m_b, mu, vol):
    return [mu]


def negative(phi_a, phi_b, m_a, m_b, mu, vol):
    return -mu * vol
""",
    "bad.py": "def f(:\n    return 1\n",
    "raises.py": "1 / 0\n",
}


def test_bad_scheme_files_are_one_line_and_exit_2(tmp_path):
    """`sandbox validate` of one scene per bad name: exit 2, one line each naming the scene,
    the key path and what was expected; a good one is named as code the scene runs."""
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    scenes = [str(_scene(tmp_path, spec, f"s{i}.yaml")[0]) for i, spec in enumerate(BAD)]
    proc = subprocess.run(
        [sys.executable, "-m", "sandbox", "validate", *scenes],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == len(BAD), proc.stderr
    for line, scene, want in zip(lines, scenes, BAD.values()):
        assert line.startswith(f"{scene}: interaction.scheme: ") and want in line, line
    good = str(_scene(tmp_path, "mine.py:svf_again", "good.yaml")[0])
    proc = subprocess.run(
        [sys.executable, "-m", "sandbox", "validate", good],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert f"runs {tmp_path / 'mine.py'}" in proc.stdout


def test_a_body_taichi_cannot_compile_is_one_line_at_build(tmp_path):
    """Python accepts it (a number at the trial node), Taichi does not (a list inside): the
    build says so in one ValueError line, the command line's exit 2, before any step."""
    from sandbox.engine import Simulation

    (tmp_path / "py.py").write_text(
        "def pythonic(phi_a, phi_b, m_a, m_b, mu, vol):\n    return float(max([mu * vol, 0.0]))\n"
    )
    path, _ = _scene(tmp_path, "py.py:pythonic")
    with pytest.raises(ValueError) as err:
        Simulation(load_scenario(str(path)))
    msg = str(err.value)
    assert (
        msg.startswith("interaction.scheme: py.py:pythonic: expected a function Taichi compiles")
        and "\n" not in msg
    )


def test_a_scene_in_memory_cannot_name_a_file():
    from sandbox.scenario import scenario_from_dict

    doc = net.scene(net.load()["cases"][0]["case"])
    doc["interaction"]["scheme"] = "mine.py:f"
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(doc)
    assert "interaction.scheme: expected a scene read from a file" in str(err.value)


@pytest.mark.verification  # six drag_relaxation runs at two grids (about a minute of CPU)
def test_lesson_8_measures_a_learners_scheme_against_bangbang_and_svf(tmp_path):
    """The lesson at --quick with the starter it writes (the smaller of the two fractions,
    which counts the strip's edge as SVF does to second order): its rate is at least
    bang-bang's, its finest error within twice SVF's, and the yardsticks keep their rates.
    (The harmonic mean 2 phi_a phi_b / (phi_a + phi_b) of docs/write-a-scheme.md, twice SVF's
    factor where the phases mix fully, measured 5.1 times SVF's error at h = 1/32.)"""
    from sandbox import lesson as L

    les = L.load_lesson(8)
    out = tmp_path / les.slug
    # as its notebook (executed headless, its video and plot inline, its findings shown)
    from tests.lessons.test_lessons import contradicts, run_notebook

    res = run_notebook(8, tmp_path)
    assert res.status == "ok", res.report
    assert "Wrote the starter" in res.report
    for f in res.observation.findings:
        assert f.agrees, f.text
    assert res.observation.answer == "d"
    # the yardsticks' finding comes out the other way where SVF converges at bang-bang's
    # measured rate (rates and finest: a learner's diverging scheme, the test below)
    flat = {**res.outcome["fits"], "svf_node": res.outcome["fits"]["bangbang_node"]}
    contradicts(8, res.outcome, {"yardsticks": lambda m: m.__setitem__("fits", flat)})
    assert {f.key for f in res.observation.findings} == {"rates", "yardsticks", "finest"}
    rec = json.loads((out / "lesson.json").read_text())
    assert rec["status"] == "ok" and rec["findings"]


# SVF's factor with the drag per unit volume growing as 1/h: equal to SVF's at h = 1/16 (the
# coarsest grid), twice it at 1/32; vol is h^2 at an inner node, so vol ** 0.5 is h there
GROWS_AS_1_OVER_H = """
def mine(phi_a, phi_b, m_a, m_b, mu, vol):
    \"\"\"SVF's factor times (1/16) / h: the drag per unit volume grows as 1/h.\"\"\"
    return mu * vol * (phi_a * phi_b) / (16.0 * vol**0.5 + 1e-12)
"""


@pytest.mark.verification  # six drag_relaxation runs at two grids (about a minute of CPU)
def test_lesson_8_a_scheme_whose_drag_grows_as_1_over_h_disagrees_on_its_rates(tmp_path):
    """A learner's scheme whose drag per unit volume grows as 1/h relaxes too fast on every
    finer grid: its error grows under refinement, and the lesson's rates and finest findings
    say so, while the yardsticks keep theirs."""
    import io

    from sandbox import lesson as L

    les = L.load_lesson(8)
    out = tmp_path / les.slug
    out.mkdir()
    (out / "my_scheme.py").write_text(GROWS_AS_1_OVER_H)
    res = L.execute(les, quick=True, no_input=True, out=out, stdout=io.StringIO(), progress=False)
    assert res.status == "ok", res.report
    assert "Using your" in res.report
    mine = next(k for k in res.outcome["fits"] if k.endswith(":mine"))
    fits = res.outcome["fits"]
    assert fits[mine] < fits["bangbang_node"] - 0.25, fits
    rates, finest = (res.observation.finding(k) for k in ("rates", "finest"))
    assert not rates.agrees and "does not converge" in rates.text, rates.text
    assert not finest.agrees and "more than the 2 times" in finest.text, finest.text
    assert res.observation.finding("yardsticks").agrees
    assert res.observation.answer == "d"
    rec = json.loads((out / "lesson.json").read_text())
    assert [f["agrees"] for f in rec["findings"]] == [False, True, False]

"""`sandbox verify` and its registry (sandbox/verify.py): every entry names a test that pytest
collects at the tier the entry says, every tolerance guards its figure (issue 16 item 5: within
twice the figure's distance from its reference, for a ratio within 20% of the figure), and the
command writes its page whole, with what was measured, where and when, or exits 2 for bad input.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from sandbox import verify
from tests.cli.test_cli import REPO, _env, assert_bad_input, assert_no_taichi, part_files, sandbox


def _collected(*marker_args: str) -> set[str]:
    ids = sorted({e.test for e in verify.ENTRIES})
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "--collect-only",
            "-q",
            "-p",
            "no:cacheprovider",
            *marker_args,
            *ids,
        ],
        cwd=REPO,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode in (0, 5), proc.stdout[-2000:] + proc.stderr[-2000:]
    return {line.strip() for line in proc.stdout.splitlines() if "::" in line}


def test_every_entry_names_a_test_collected_at_its_tier():
    fast = _collected("-m", "not verification")
    slow = _collected("-m", "verification")
    for e in verify.ENTRIES:
        assert e.tier in verify.TIERS, e
        where = fast if e.tier == "fast" else slow
        other = slow if e.tier == "fast" else fast
        assert e.test in where, (e.name, e.test, e.tier)
        assert e.test not in other, (e.name, e.test)


def test_every_tolerance_guards_its_figure():
    problems = [
        f"{e.name}: {p}" for e in verify.ENTRIES for c in e.checks if (p := c.rule_problem())
    ]
    assert not problems, "\n".join(problems)


def test_the_registry_is_well_formed():
    names = [e.name for e in verify.ENTRIES]
    assert len(set(names)) == len(names)
    for e in verify.ENTRIES:
        assert e.checks and e.table and e.command.startswith(f"sandbox run {e.scene}")
        assert len({c.metric for c in e.checks}) == len(e.checks), e.name
        for c in e.checks:
            assert c.kind in ("error", "ratio", "measured") and c.tolerance > 0
            assert c.reference_text
    assert any(e.quick for e in verify.ENTRIES) and not all(e.quick for e in verify.ENTRIES)


def test_the_rule_rejects_a_loose_or_a_failing_tolerance():
    ok = verify.Check("x_error", 0.0, "r", figure=0.004, tolerance=0.008)
    assert ok.rule_problem() is None
    loose = verify.Check("x_error", 0.0, "r", figure=0.004, tolerance=0.009)
    assert "twice its distance" in loose.rule_problem()
    failing = verify.Check("x_error", 0.0, "r", figure=0.004, tolerance=0.003)
    assert "outside its own tolerance" in failing.rule_problem()
    # a ratio: within 20% of the figure, though the figure sits close to its reference
    assert verify.Check("r", 1.0, "r", 1.01, 0.2, "ratio").rule_problem() is None
    assert "20% of the figure" in verify.Check("r", 1.0, "r", 1.01, 0.25, "ratio").rule_problem()
    # the same tolerance on an error is judged by its distance alone
    assert verify.Check("e", 0.0, "r", 0.01, 0.2).rule_problem() is not None
    # a ratio of two metrics
    c = verify.Check("a/b", 1.0, "r", 1.0, 0.1, "ratio")
    assert c.value({"a": 3.0, "b": 2.0}) == 1.5 and not c.passes(1.5) and c.passes(1.05)


def test_tolerance_and_within_read_the_registry():
    e = verify.entry("hydrostatic_column")
    c = e.check("pressure_error")
    assert verify.tolerance("hydrostatic_column", "pressure_error") == c.tolerance
    assert verify.within("hydrostatic_column", "pressure_error", 0.99 * c.tolerance)
    assert not verify.within("hydrostatic_column", "pressure_error", c.tolerance)
    assert not verify.within("hydrostatic_column", "pressure_error", float("nan"))
    with pytest.raises(KeyError, match="did you mean 'hydrostatic_column'"):
        verify.entry("hydrostatic_colum")
    with pytest.raises(KeyError):
        e.check("darcy_ratio")


def test_selection_quick_and_only():
    quick, problem = verify.select(None, quick=True)
    assert problem is None and quick and all(e.quick for e in quick)
    full, _ = verify.select(None, quick=False)
    assert len(full) == len(verify.ENTRIES)
    picked, _ = verify.select(["dam_break", "free_fall"], quick=False)
    assert [e.name for e in picked] == ["free_fall", "dam_break"]  # registry order
    _, problem = verify.select(["permeameter", "dam_brake"], quick=False)
    assert problem.startswith("--only: ") and "did you mean 'dam_break'" in problem


def _rec(name, values, status="ok"):
    e = verify.entry(name)
    return {
        "name": name,
        "command": e.command,
        "status": status,
        "message": "",
        "wall_s": 3.0,
        "steps": 10,
        "precision": "f64",
        "checks": [
            {"metric": m, "value": v, "passes": e.check(m).passes(v)} for m, v in values.items()
        ],
    }


def _run(scope):
    return {
        "date": "2026-12-20 18:00 UTC",
        "commit": "abc",
        "machine": "here",
        "scope": scope,
        "runs": 1,
        "wall_s": 3.0,
    }


def test_page_says_what_failed_and_where_it_ran():
    recs = [_rec("dam_break", {"front_error": 0.06})]
    store = verify.merge(None, recs, verify.session(False, ["dam_break"], 1, 3.0))
    text = verify.page(store)
    for head in ("- precision: f64", "--only dam_break", "commit ", "Python "):
        assert head in text, head
    row = next(line for line in text.splitlines() if line.startswith("| dam_break |"))
    assert "| 0.06 |" in row and "| < 0.05 |" in row and "| NO |" in row
    assert "tests/scenes/test_scenes.py::" in row and "(fast)" in row
    # a check this run did not report, and an entry no run measured, say so
    raw = next(line for line in text.splitlines() if "| front_error_raw |" in line)
    assert "not measured" in raw
    assert "| free_fall |" in text and "entries: " in text


def test_a_partial_write_keeps_the_other_entries_rows():
    first = verify.merge(
        None,
        [_rec("free_fall", {"velocity_error": 1e-15}), _rec("dam_break", {"front_error": 0.04})],
        _run("every entry"),
    )
    second = verify.merge(
        first, [_rec("dam_break", {"front_error": 0.03})], _run("--only dam_break")
    )
    assert list(second["records"]) == ["free_fall", "dam_break"]  # registry order
    assert second["records"]["free_fall"]["session"] == "1"
    assert second["records"]["dam_break"]["session"] == "2"
    assert second["records"]["dam_break"]["checks"][0]["value"] == 0.03
    text = verify.page(second)
    assert "- run 1: " in text and "- run 2: " in text and "--only dam_break" in text
    # the sessions no record names go; so do records of a changed command or a gone entry
    third = verify.merge(second, [_rec("free_fall", {"velocity_error": 2e-15})], _run("again"))
    assert set(third["sessions"]) == {"2", "3"}
    stale = dict(third["records"]["dam_break"], command="sandbox run dam_break --set x=1")
    gone = dict(stale, name="no_such_entry")
    fourth = verify.merge(
        {
            "sessions": third["sessions"],
            "records": {
                "dam_break": stale,
                "no_such_entry": gone,
                "free_fall": third["records"]["free_fall"],
            },
        },
        [],
        _run("nothing"),
    )
    assert list(fourth["records"]) == ["free_fall"] and set(fourth["sessions"]) == {"3"}


def test_a_measured_figure_is_held_within_20_percent_of_itself():
    ok = verify.Check("t", 2.0, "r", figure=2.0, tolerance=0.4, kind="measured")
    assert ok.rule_problem() is None and ok.passes(2.3) and not ok.passes(2.5)
    assert "20% of the figure" in verify.Check("t", 2.0, "r", 2.0, 0.5, "measured").rule_problem()
    assert "its own reference" in verify.Check("t", 0.0, "r", 2.0, 0.4, "measured").rule_problem()


def test_verify_bad_input_is_one_line_before_taichi(tmp_path):
    res = sandbox(tmp_path, "verify", "--only", "hydrostatic_colum")
    (line,) = assert_bad_input(res)
    assert "did you mean 'hydrostatic_column'" in line
    assert_no_taichi(res)
    (tmp_path / "page.md").mkdir()
    res = sandbox(tmp_path, "verify", "--only", "free_fall", "--write", "page.md")
    (line,) = assert_bad_input(res)
    assert line.startswith("--write page.md: expected a file path")
    assert_no_taichi(res)


def test_verify_writes_the_page_of_one_entry(tmp_path):
    res = sandbox(
        tmp_path, "verify", "--only", "free_fall", "--write", "docs/v.md", "--out", "runs"
    )
    assert res.returncode == 0, res.stderr
    text = (tmp_path / "docs" / "v.md").read_text()
    assert text.startswith("# Verification")
    row = next(line for line in text.splitlines() if line.startswith("| free_fall |"))
    assert "`sandbox run free_fall`" in row and "| velocity_error |" in row
    assert "| yes |" in row and verify.entry("free_fall").test in row
    assert (tmp_path / "runs" / "free_fall" / "summary.json").is_file()
    store = json.loads((tmp_path / "docs" / "v.json").read_text())  # what a merge reads
    assert list(store["records"]) == ["free_fall"] and "| run |" in text
    assert not part_files(tmp_path / "docs")


def test_page_only_writes_the_page_again_from_its_records(tmp_path):
    """`--page-only`: the page from the records beside it, nothing run (the shipped records give
    the shipped page's rows); without records, one line and exit 2."""
    page = tmp_path / "v.md"
    (tmp_path / "v.json").write_text((REPO / "docs" / "verification.json").read_text())
    page.write_text("stale\n")
    text = verify.rewrite_page(page)
    assert page.read_text() == text and text.startswith("# Verification")
    assert f"sandbox verify --write {page}" in text
    store = json.loads((tmp_path / "v.json").read_text())
    shipped = (REPO / "docs" / "verification.md").read_text().splitlines()
    rows = [line for line in text.splitlines() if line.startswith("| free_fall |")]
    assert rows and rows[0] in shipped and "free_fall" in store["records"]
    res = sandbox(tmp_path, "verify", "--page-only", "--write", "none.md")
    (line,) = assert_bad_input(res)
    assert line.startswith(str(tmp_path / "none.json")) or line.startswith("none.json")
    assert_no_taichi(res)


def test_figures_are_the_stores_last_measurement():
    """A check's figure is the store's value for the entry's own command (nan for none, or for a
    record of another command), and a measured figure is its own reference."""
    e = verify.Entry(
        "x",
        "t",
        "free_fall",
        ("time.end=1",),
        (verify._c("velocity_error", 1e-3, text="r"), verify._m("front_time.25", 0.1, "when")),
        "t::x",
        "fast",
    )
    rec = {
        "name": "x",
        "command": e.command,
        "checks": [
            {"metric": "velocity_error", "value": 6e-4},
            {"metric": "front_time.25", "value": 0.5},
        ],
    }
    (got,) = verify._with_figures((e,), {"records": {"x": rec}})
    err, when = got.checks
    assert err.figure == 6e-4 and err.reference == 0.0 and err.rule_problem() is None
    assert when.figure == when.reference == 0.5 and when.rule_problem() is None
    assert when.passes(0.55) and not when.passes(0.65)
    (other,) = verify._with_figures((e,), {"records": {"x": dict(rec, command="sandbox run y")}})
    assert all(c.figure != c.figure for c in other.checks)  # nan: not measured
    assert "no figure measured" in other.checks[0].rule_problem()
    assert not other.checks[1].passes(0.5)


def test_a_record_of_an_older_method_name_is_a_record_of_the_one_name():
    """The registry's commands name anti-locking methods by their one names; a record measured
    with an older name (cell, smooth) is of the same run, and one of another method is not."""
    cmd = "sandbox run cantilever --set anti_locking=true --set anti_locking_method=cell_average"
    assert verify.same_run(cmd.replace("cell_average", "cell"), cmd)
    assert verify.same_run(cmd, cmd)
    assert not verify.same_run(cmd.replace("cell_average", "jbar"), cmd)
    assert not verify.same_run(None, cmd)
    assert not verify.same_run(cmd + " --set time.end=1", cmd)

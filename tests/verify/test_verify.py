"""`sandbox verify` and its registry (sandbox/data/verification.yaml): every entry names a test
collected at its tier, every figure has a target chosen apart from its record (or is record-only)
and a record, the ratchet holds each figure to its record, and the command writes its page whole
or exits 1 for a missed target or a worse figure, 2 for bad input."""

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


def test_every_figure_has_a_target_or_is_record_only_and_a_record():
    problems = []
    for e in verify.ENTRIES:
        for c in e.checks:
            if c.target is None and c.better not in verify.BETTER:
                problems.append(f"{e.name} {c.metric}: neither a target nor record-only")
            if c.target is not None and not c.reference == c.reference:
                problems.append(f"{e.name} {c.metric}: a target with no reference")
            if not c.figure == c.figure:
                problems.append(f"{e.name} {c.metric}: no record (docs/verification.json)")
    assert not problems, "\n".join(problems)


def test_no_target_is_a_function_of_its_record():
    """Targets are read from the registry file alone: with every record scaled (as a changed
    engine would move them) the targets are the same, and no target is its own figure (a figure
    held to itself)."""
    store = json.loads((REPO / "docs" / "verification.json").read_text())
    moved = json.loads(json.dumps(store))
    for r in moved["records"].values():
        for c in r["checks"]:
            c["value"] = c["value"] * 1.37 + 0.01
    base = verify.load_registry()
    assert all(c.figure != c.figure and c.noise != c.noise for e in base for c in e.checks)
    targets = [[c.target for c in e.checks] for e in verify.with_records(base, store)]
    again = [[c.target for c in e.checks] for e in verify.with_records(base, moved)]
    assert targets == again == [[c.target for c in e.checks] for e in base]
    same = [
        f"{e.name} {c.metric}"
        for e in verify.ENTRIES
        for c in e.checks
        if c.target is not None and c.target.bound == c.figure
    ]
    assert not same, same


def test_the_registry_is_well_formed():
    names = [e.name for e in verify.ENTRIES]
    assert len(set(names)) == len(names)
    for e in verify.ENTRIES:
        assert e.checks and e.table and e.command.startswith(f"sandbox run {e.scene}")
        assert len({c.metric for c in e.checks}) == len(e.checks), e.name
        for c in e.checks:
            assert c.source and c.basis
            assert c.target is None or (c.target.form in verify.FORMS and c.target.bound > 0)
    assert any(e.quick for e in verify.ENTRIES) and not all(e.quick for e in verify.ENTRIES)


def test_a_bad_registry_file_is_one_line(tmp_path):
    p = tmp_path / "r.yaml"
    p.write_text(
        "metrics:\n  x: {reference: 0, source: s, basis: b, target: {near: 1}}\n"
        "entries:\n  - {name: a, table: t, scene: free_fall, test: t::a, tier: fast,"
        " checks: [x]}\n"
    )
    with pytest.raises(verify.RegistryError) as err:
        verify.load_registry(p)
    assert str(err.value) == (
        f"{p}: entries[0].checks[0].target: expected one of {{below, within, above: NUMBER}}"
    )
    p.write_text(
        "metrics: {}\nentries:\n  - {name: a, table: t, scene: s, test: t, tier: slow,"
        " checks: [x]}\n"
    )
    with pytest.raises(verify.RegistryError, match=r"entries\[0\]\.tier: expected one of"):
        verify.load_registry(p)


def _chk(form, bound, figure, noise=float("nan"), reference=0.0, better="lower"):
    target = verify.Target(form, bound) if form else None
    return verify.Check("m", reference, "s", target, "b", better, figure, noise)


def test_targets_and_the_ratchet_each_way():
    below = _chk("below", 0.05, figure=0.02)
    assert below.meets(0.049) and not below.meets(0.05) and not below.meets(float("nan"))
    assert not below.worse(0.02) and not below.worse(0.01)  # equal, better
    assert below.worse(0.0201)  # worse by more than 1e-9 of the figure
    assert not below.worse(0.02 * (1 + 5e-10))  # within the noise floor
    noisy = _chk("below", 0.05, figure=0.02, noise=1e-3)
    assert not noisy.worse(0.0209) and noisy.worse(0.0211)
    above = _chk("above", 0.077, figure=0.17)
    assert above.meets(0.1) and not above.meets(0.07)
    assert above.worse(0.16) and not above.worse(0.18)  # for a lock, higher is better
    within = _chk("within", 0.05, figure=1.02, reference=1.0)
    assert within.meets(0.96) and not within.meets(1.06)
    assert within.worse(0.97) and not within.worse(0.99) and not within.worse(1.01)
    anyway = _chk(None, 0, figure=2.0, better="any")
    assert anyway.meets(5.0) is None and anyway.worse(2.1) and anyway.worse(1.9)
    assert not anyway.worse(2.0)
    unrecorded = _chk("below", 0.05, figure=float("nan"))
    assert not unrecorded.worse(0.04)


def test_a_worse_figure_is_kept_out_unless_its_reason_is_given():
    stored = verify.merge(None, [_rec("dam_break", {"front_error": 0.03})], _run("first"))
    worse = [_rec("dam_break", {"front_error": 0.04})]
    kept, lines = verify.ratchet(stored, worse, "abc")
    assert kept == [] and len(lines) == 1 and "worse than its record 0.03" in lines[0]
    assert "(not recorded)" in lines[0]
    kept, lines = verify.ratchet(stored, worse, "abc", accept="the gate lag moved")
    (rc,) = [c for c in kept[0]["checks"] if c["metric"] == "front_error"]
    assert rc["value"] == 0.04
    assert rc["accepted"] == {"previous": 0.03, "commit": "abc", "why": "the gate lag moved"}
    text = verify.page(verify.merge(stored, kept, _run("second")))
    assert "## Figures recorded worse than before, and why" in text
    assert "the gate lag moved" in text
    better = [_rec("dam_break", {"front_error": 0.02})]
    kept, lines = verify.ratchet(stored, better, "abc")
    assert not lines and kept[0]["checks"][0]["value"] == 0.02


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
            {"metric": m, "value": v, "passes": e.check(m).meets(v)} for m, v in values.items()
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


def test_page_names_missed_targets_first_and_where_it_ran():
    recs = [_rec("dam_break", {"front_error": 0.06, "pressure_scatter.water": 0.05})]
    store = verify.merge(None, recs, verify.session(False, ["dam_break"], 1, 3.0))
    text = verify.page(store)
    for head in ("- precision: f64", "--only dam_break", "commit ", "Python "):
        assert head in text, head
    top = text.split("The runs behind this page:")[0]
    assert "## Missed targets" in top and "- dam_break, front_error: 0.06 against < 0.05" in top
    head = next(line for line in text.splitlines() if line.startswith("| entry | command"))
    assert "| record |" in head and "| target |" in head and "| noise |" in head
    row = next(line for line in text.splitlines() if line.startswith("| dam_break |"))
    assert "| 0.06 |" in row and "| < 0.05: " in row and "| MISSED |" in row
    assert "tests/scenes/test_scenes.py::" in row and "(fast)" in row
    scatter = next(line for line in text.splitlines() if "| pressure_scatter.water |" in line)
    assert "| yes |" in scatter
    # a record-only figure sits in its own table; an entry no run measured says so
    assert "## Figures without a target (record only)" in text
    raw = next(line for line in text.splitlines() if "| front_error_raw |" in line)
    assert "not measured" in raw and "| lower |" in raw
    assert "| free_fall |" in text and "entries: " in text and "Not measured yet: " in text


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
    """A check's figure and noise are the store's for the entry's own command (nan for none, or
    for a record of another command)."""
    (e,) = [x for x in verify.load_registry() if x.name == "free_fall"]
    rec = {
        "name": "free_fall",
        "command": e.command,
        "checks": [{"metric": "velocity_error", "value": 6e-15, "noise": 1e-16}],
    }
    (got,) = verify.with_records((e,), {"records": {"free_fall": rec}})
    assert got.checks[0].figure == 6e-15 and got.checks[0].noise == 1e-16
    assert got.checks[0].tolerance() == 1e-16
    (other,) = verify.with_records(
        (e,), {"records": {"free_fall": dict(rec, command="sandbox run y")}}
    )
    assert all(c.figure != c.figure for c in other.checks)  # nan: not measured


def test_noise_is_twice_the_spread_of_two_builds():
    a = verify.merge(None, [_rec("dam_break", {"front_error": 0.03})], _run("a"))
    b = verify.merge(None, [_rec("dam_break", {"front_error": 0.0300003})], _run("b"))
    (c,) = [c for c in verify.with_noise(a, b)["records"]["dam_break"]["checks"]]
    assert c["noise"] == pytest.approx(6e-7)
    same = verify.with_noise(a, a)["records"]["dam_break"]["checks"][0]
    assert same["noise"] == pytest.approx(0.03 * verify.NOISE_FLOOR)


def test_a_record_of_an_older_method_name_is_a_record_of_the_one_name():
    """The registry's commands name anti-locking methods by their one names; a record measured
    with an older name (cell, smooth) is of the same run, and one of another method is not."""
    cmd = "sandbox run cantilever --set anti_locking=true --set anti_locking_method=cell_average"
    assert verify.same_run(cmd.replace("cell_average", "cell"), cmd)
    assert verify.same_run(cmd, cmd)
    assert not verify.same_run(cmd.replace("cell_average", "jbar"), cmd)
    assert not verify.same_run(None, cmd)
    assert not verify.same_run(cmd + " --set time.end=1", cmd)


def _store_with(tmp_path, name, metric, value):
    """A copy of the shipped records with one figure set to `value`, beside tmp_path/v.md."""
    store = json.loads((REPO / "docs" / "verification.json").read_text())
    for c in store["records"][name]["checks"]:
        if c["metric"] == metric:
            c["value"] = value
    (tmp_path / "v.json").write_text(json.dumps(store))
    return tmp_path / "v.md"


def _verify_only(tmp_path, name, value_for=None):
    if value_for is not None:
        _store_with(tmp_path, name, *value_for)
    else:
        (tmp_path / "v.json").write_text((REPO / "docs" / "verification.json").read_text())
    return sandbox(tmp_path, "verify", "--only", name, "--write", "v.md")


def test_verify_fails_a_figure_worse_than_its_record(tmp_path):
    """free_fall's velocity error (round-off, about 5e-15) against a record of 1e-17: exit 1,
    the line names the record, and the record is not replaced; against the true record, 0."""
    res = _verify_only(tmp_path, "free_fall", ("velocity_error", 1e-17))
    assert res.returncode == 1, res.stderr
    assert "worse than its record 1.00e-17" in res.stderr and "(not recorded)" in res.stderr
    kept = json.loads((tmp_path / "v.json").read_text())["records"]["free_fall"]["checks"][0]
    assert kept["value"] == 1e-17
    (tmp_path / "true").mkdir()
    res = _verify_only(tmp_path / "true", "free_fall")
    assert res.returncode == 0, res.stderr


def test_accept_needs_write_and_a_sentence(tmp_path):
    res = sandbox(tmp_path, "verify", "--only", "free_fall", "--accept", "why")
    (line,) = assert_bad_input(res)
    assert line.startswith("--accept: expected --write PAGE")
    res = sandbox(tmp_path, "verify", "--only", "free_fall", "--write", "v.md", "--accept", " ")
    (line,) = assert_bad_input(res)
    assert line.startswith("--accept: expected one sentence")
    assert_no_taichi(res)


@pytest.mark.verification
def test_leveling_water_cell_fails_against_a_better_record_and_passes_on_its_own(tmp_path):
    """The run whose bound was once moved to its figure: against a record of 0.0020 its
    surface_slope (about 0.018) is worse and the exit is 1; on the true record it is 0."""
    res = _verify_only(tmp_path, "leveling_water_cell", ("surface_slope", 0.0020))
    assert res.returncode == 1, res.stderr
    assert "surface_slope" in res.stderr and "worse than its record 0.002" in res.stderr
    (tmp_path / "true").mkdir()
    res = _verify_only(tmp_path / "true", "leveling_water_cell")
    assert res.returncode == 0, res.stderr


@pytest.mark.xfail(strict=True, raises=verify.TargetMissed, reason="a noted miss is raised")
def test_a_noted_target_miss_is_raised_when_the_test_ends():
    from tests.verify import verified

    verified.MISSED.append("x: m misses its target")
    assert True  # the body passes; the hook in tests/conftest.py raises TargetMissed after it


def test_the_tests_of_missed_targets_are_strict_expected_failures():
    """Every record that misses its target names its guarding test among the expected misses,
    and the collection marks that test xfail(strict, raises=TargetMissed)."""
    from tests.verify.verified import expected_misses

    misses = expected_misses()
    for e in verify.ENTRIES:
        for c in e.checks:
            if c.meets(c.figure) is False:
                assert e.test in misses and any(c.metric in m for m in misses[e.test])
    assert misses, "no record misses a target: the strict expected failures would be untested"


def test_collection_marks_a_guarding_test_of_a_missed_target(request):
    """This session's own collection: the dam break's test (its record's pressure scatter, anti-
    locking off, misses 0.1) carries the strict xfail raising TargetMissed, and a test of no
    missed target carries none."""
    items = {i.nodeid: i for i in request.session.items}
    node = "tests/scenes/test_scenes.py::test_dam_break_front_against_martin_and_moyce"
    if node not in items:
        pytest.skip("run with the whole suite collected (tests/scenes/ not selected)")
    (mark,) = items[node].iter_markers("xfail")
    assert mark.kwargs["strict"] and mark.kwargs["raises"] is verify.TargetMissed
    assert "pressure_scatter.water" in mark.kwargs["reason"]
    assert not list(request.node.iter_markers("xfail"))


def test_the_machine_names_its_processor_model_cores_and_threads():
    info = (
        "processor\t: 0\nmodel name\t: Example CPU 9000\nphysical id\t: 0\ncore id\t: 0\n\n"
        "processor\t: 1\nmodel name\t: Example CPU 9000\nphysical id\t: 0\ncore id\t: 0\n\n"
        "processor\t: 2\nmodel name\t: Example CPU 9000\nphysical id\t: 0\ncore id\t: 1\n"
    )
    c = verify.cpu(info)
    assert c["model"] == "Example CPU 9000" and c["cores"] == 2
    here = verify.cpu()
    assert here["model"] and here["cores"] >= 1 and here["threads"] >= here["cores"]
    assert here["model"] in verify.session(False, None, 1, 1.0)["machine"]

"""The registries of sandbox/methods/ (drag schemes, materials, anti-locking methods,
observers, colour modes) are what the rest reads: the views the older readers import, the pages'
lists and tables, the figures the verify registry checks, and what a run of each observer writes
and a frame of each colour mode shows (the materials' own checks: test_materials_registry.py)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from sandbox import model, snapshots
from sandbox.methods import antilocking, color_modes, drag, materials, observers
from sandbox.scenario import ScenarioError, load_scenario, scenario_from_dict
from tests.conftest import BASE, merge

DOCS = Path(__file__).resolve().parents[2] / "docs"


# --------------------------------------------------------------------------- anti-locking
def test_the_anti_locking_names_are_views_of_its_registry():
    """The loader's and the live switch's names, the older names and the engine's compile-time
    codes all come from methods/antilocking.py: one code per method, the older names accepted
    for theirs."""
    from sandbox.engine.antilocking import AL_PER_PHASE, ANTI_LOCK

    assert model.ANTI_LOCKING_METHODS == antilocking.names()
    assert model.ANTI_LOCKING == ("none",) + antilocking.names()
    assert model.ANTI_LOCKING_ALIASES == {"cell": "cell_average", "smooth": "smoothed"}
    codes = {**ANTI_LOCK, "auto": AL_PER_PHASE}
    assert codes == antilocking.codes() and len(set(codes.values())) == len(codes)
    assert ANTI_LOCK["none"] == 0  # off compiles no anti-locking
    for old, name in model.ANTI_LOCKING_ALIASES.items():
        assert model.METHOD_IN_USE[old] == name


# ------------------------------------------------------------------------------- observers
def test_the_old_tables_are_views_of_the_observer_registry():
    from sandbox import observe

    assert list(model.METRIC_PARAMS) == list(observers.names()) == list(observe.OBSERVERS)
    for o in observers.entries():
        assert model.METRIC_FIGURES[o.name] == o.figures
        assert model.METRIC_PARAMS[o.name] == {p.name: (p.type, p.required) for p in o.params}
        cls = observe.OBSERVERS[o.name]
        assert cls is o.implementation() and issubclass(cls, observe.Observer)
        assert "finish" in vars(cls), f"{o.cls} reports nothing of its own"
    # every observer class in observe.py is registered (none left out of the table)
    defined = {
        c
        for c in vars(observe).values()
        if isinstance(c, type)
        and issubclass(c, observe.Observer)
        and c is not observe.Observer
        and "finish" in vars(c)
    }
    assert defined == set(observe.OBSERVERS.values())


def test_the_validator_reads_the_registry(monkeypatch):
    """An entry added to the registry is a name a scene may use, its parameters checked by
    kind; a scene too small for an observer is told so (saturation needs two phases: the
    engine keeps no nodal fractions for one, and the observer failed after the run)."""
    extra = observers.ObserverEntry(
        "probe",
        "a test's own",
        (observers.Param("phase", "phase"), observers.Param("window", "window", required=False)),
        ("probe.<phase>",),
        "Momentum",
    )
    monkeypatch.setitem(observers._REGISTRY, "probe", extra)
    ok = scenario_from_dict(merge(BASE, {"metrics": {"probe": {"phase": "block"}}}))
    assert ok.metrics == {"probe": {"phase": "block"}}
    assert extra.figures_for(ok.metrics["probe"]) == ("probe.block",)
    bad = {"probe": {"phase": "blok", "window": [0.3, 0.1]}, "saturation": None}
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(merge(BASE, {"metrics": bad}))
    text = "\n".join(err.value.errors)
    assert "metrics.probe.phase: expected the name of a phase (block), found 'blok'" in text
    assert "metrics.probe.window: expected [t0, t1] with t0 < t1" in text
    assert "metrics.saturation: expected a scene of 2 or more phases" in text


def _figures_of_a_run(scn) -> dict[str, dict]:
    """Each observer's own figures (runner.run merges them into one mapping), the run sampled at
    every output as the runner does."""
    from sandbox.engine import Simulation
    from sandbox.observe import make_observers

    sim = Simulation(scn)
    obs = make_observers(sim)
    k = 0
    while True:
        for ob in obs:
            ob.sample(sim, sim.diagnostics())
        if sim.time >= scn.time.end * (1 - 1e-12):
            break
        k += 1
        sim.advance(until=min(k * scn.time.output_every, scn.time.end))
    return {name: ob.finish(sim) for name, ob in zip(scn.metrics, obs)}


def _check_figures(scn) -> list[str]:
    problems = []
    for name, written in _figures_of_a_run(scn).items():
        o, params = observers.get(name), scn.metrics[name]
        may = set(o.figures_for(params))
        must = may - set(o.figures_for(params, o.optional))
        if not must <= set(written) <= may:
            problems.append(
                f"{scn.name}: {name} wrote {sorted(written)}; the registry says "
                f"{sorted(must)} always and at most {sorted(may)}"
            )
    return problems


# the observers that read a single moving body: the fast tier runs them all on one small scene
ONE_BODY = ("free_fall", "momentum", "hydrostatic", "vibrating_bar", "pressure_scatter")


def test_single_body_observers_write_their_registered_figures():
    metrics = {n: {"phase": "block"} if observers.get(n).params else {} for n in ONE_BODY}
    scn = scenario_from_dict(merge(BASE, {"metrics": metrics, "time": {"end": 0.03}}))
    assert _check_figures(scn) == []


def _scene_of_each_observer() -> dict[str, str]:
    """observer -> the first shipped scene that names it."""
    from sandbox.scenario import list_scenarios

    out: dict[str, str] = {}
    for name, _ in list_scenarios():
        for metric in load_scenario(name).metrics:
            out.setdefault(metric, name)
    return out


def test_every_observer_has_a_shipped_scene():
    assert set(_scene_of_each_observer()) == set(observers.names())


@pytest.mark.verification  # a short run of a shipped scene per observer (about a minute of CPU)
@pytest.mark.parametrize("observer", observers.names())
def test_every_observer_writes_its_registered_figures(observer):
    scene = _scene_of_each_observer()[observer]
    scn = load_scenario(scene)
    end = min(scn.time.end, 4 * scn.time.output_every)
    scn = load_scenario(scene, [f"time.end={end!r}"])
    assert _check_figures(scn) == []


def test_every_figure_the_verify_registry_checks_is_one_its_scene_writes():
    from sandbox import verify

    problems = []
    for e in verify.ENTRIES:
        scn = load_scenario(e.scene, list(e.sets))
        may = {f for n, p in scn.metrics.items() for f in observers.get(n).figures_for(p)}
        for c in e.checks:
            for part in c.metric.split("/"):
                if part not in may:
                    problems.append(f"{e.name}: {part} (its scene's observers: {sorted(may)})")
    assert problems == []


def _between_markers(page: Path, what: str) -> str:
    text = page.read_text()
    m = re.search(
        rf"<!-- sandbox list {what} -->\n\n(.*?)\n<!-- end of sandbox list {what} -->", text, re.S
    )
    assert m, f"{page.name}: no `sandbox list {what}` table"
    return m.group(1)


# each registry's table and the page that holds it (`sandbox list WHAT --write PAGE`)
TABLES = {
    "schemes": ("schemes.md", drag),
    "materials": ("scenarios.md", materials),
    "anti_locking": ("anti-locking.md", antilocking),
    "observers": ("scenarios.md", observers),
    "color_modes": ("rendering.md", color_modes),
}


@pytest.mark.parametrize("what", TABLES)
def test_the_pages_tables_are_the_registries(what):
    """Each page holds its registry's table as `sandbox list WHAT` prints it now (written by
    `sandbox list WHAT --write PAGE`), and the table names every entry."""
    page, registry = TABLES[what]
    assert _between_markers(DOCS / page, what) == registry.table()
    # (the drag registry also holds the learner's schemes loaded in this process: not listed)
    for name in drag.SHIPPED if what == "schemes" else registry.names():
        assert f"| `{name}` " in registry.table(), name


@pytest.mark.parametrize("what", TABLES)
def test_sandbox_list_prints_the_registries_tables(capsys, what):
    from sandbox.cli import main

    assert main(["list", what]) == 0
    assert capsys.readouterr().out == TABLES[what][1].table()  # plain `list`: test_cli's


def test_sandbox_list_write_puts_the_table_between_the_markers_and_keeps_the_rest(tmp_path, capsys):
    from sandbox.cli import main

    page = tmp_path / "page.md"
    page.write_text(
        "# A page\n\n<!-- sandbox list anti_locking -->\n| stale |\n"
        "<!-- end of sandbox list anti_locking -->\n\nThe rest.\n"
    )
    assert main(["list", "anti_locking", "--write", str(page)]) == 0
    text = page.read_text()
    assert "| stale |" not in text and text.startswith("# A page\n\n")
    assert text.endswith("<!-- end of sandbox list anti_locking -->\n\nThe rest.\n")
    assert _between_markers(page, "anti_locking") == antilocking.table()
    capsys.readouterr()
    for args, says in (
        (["list", "schemes", "--write", str(page)], "expected the markers"),
        (["list", "schemes", "--write", str(tmp_path / "none.md")], "found no file"),
        (["list", "--write", str(page)], "found the scenarios"),
    ):
        assert main(args) == 2
        err = capsys.readouterr().err
        assert says in err and len(err.strip().splitlines()) == 1, err


def _names(text: str) -> list[str]:
    return re.findall(r"`([a-z_]+)`", text)


def test_the_readme_names_every_shipped_scheme_law_and_method_in_order():
    """The README's tour lists the drag schemes, the material laws and the anti-locking
    methods by their registries' names, in the registries' order."""
    readme = re.sub(r"\s+", " ", (DOCS.parent / "README.md").read_text())
    schemes = re.search(r"the six drag schemes \((.*?); `sandbox list schemes`", readme)
    assert schemes and tuple(_names(schemes.group(1))) == drag.SHIPPED and len(drag.SHIPPED) == 6
    laws = re.search(r"the material laws (.*?)`sandbox list materials`", readme)
    assert laws and tuple(n for n in _names(laws.group(1)) if n in materials.SHIPPED) == (
        materials.SHIPPED
    )
    methods = re.search(r"anti-locking \(the methods (.*?):", readme)
    assert methods and tuple(_names(methods.group(1))) == antilocking.names()


def test_the_pages_lists_name_every_observer_and_colour_mode_in_order():
    scen = re.sub(r"\s+", " ", (DOCS / "scenarios.md").read_text())
    listed = re.search(r"Metrics a scene can ask for: (.*?);", scen)
    assert listed and _names(listed.group(1)) == list(observers.names())
    window = (DOCS / "window.md").read_text()
    row = next(line for line in window.splitlines() if line.startswith("| `c` |"))
    assert _names(row.split("|")[2]) == list(color_modes.names())
    row = next(line for line in window.splitlines() if line.startswith("| `m` |"))
    assert _names(row.split("|")[2]) == list(antilocking.names())
    rendering = (DOCS / "rendering.md").read_text()
    bullet = rendering[rendering.index("- `--color-by Q`") : rendering.index("- `--phases")]
    figures = {f for fs in model.METRIC_FIGURES.values() for f in fs}
    assert [n for n in _names(bullet) if n not in figures] == list(color_modes.names())


# ------------------------------------------------------------------------------ colour modes
def test_the_colour_registry_is_what_snapshots_carry_and_the_readers_offer():
    from sandbox.cli import _parser

    assert model.COLOR_BY == color_modes.names()
    for m in color_modes.fields():
        assert m.array in snapshots.FIELDS and m.array not in snapshots.OPTIONAL
        assert m.label and m.short and m.cmap and (m.range is not None or m.scene_range)
    flags = {a.dest: a for a in _parser()._subparsers._group_actions[0].choices["run"]._actions}
    assert tuple(flags["color_by"].choices) == color_modes.names()
    assert color_modes.problem("phase") is None
    assert color_modes.problem("colour") == (
        "color_by: expected one of phase, pressure, speed, volume_fraction, saturation, "
        "plastic_strain, found 'colour'"
    )
    order = [color_modes.names()[0]]
    for _ in color_modes.names():
        order.append(color_modes.next_after(order[-1]))
    assert order[:-1] == list(color_modes.names()) and order[-1] == order[0]


def test_every_colour_mode_draws_its_own_quantity():
    """A made-up snapshot whose water carries a ramp of every quantity over its range: each
    mode's frame differs from phase colouring and from every other mode's, its highest value
    takes the top of its colour map, and a pressure scale across 0 takes the signed map."""
    from sandbox.render import Renderer, RenderOptions, colormap
    from tests.render.test_render import made_up_snapshot, pixels_of

    snap = made_up_snapshot()
    water = snap.phases["water"]
    n = len(water["x"])
    for m in color_modes.fields():
        lo, hi = snap.meta["ranges"][m.name]
        ramp = np.linspace(lo, hi, n).astype(np.float32)
        if m.magnitude:
            water[m.array] = np.stack([ramp, np.zeros(n, np.float32)], axis=1)
        else:
            water[m.array] = ramp
    frames = {}
    for name in color_modes.names():
        r = Renderer(snap.meta, RenderOptions(color_by=name))
        frames[name] = img = r.draw(snap)
        mode = color_modes.get(name)
        if mode.field:
            top = img[pixels_of(r, water["x"])][-1]  # drawn last, so its own pixel keeps it
            assert (top == colormap(mode.cmap)[255]).all(), name
            assert r.bar_title == f"{mode.label} [{mode.unit}]"
    names = list(frames)
    for i, a in enumerate(names):
        for b in names[:i]:
            assert not np.array_equal(frames[a], frames[b]), f"{a} draws as {b} does"
    signed = Renderer(snap.meta, RenderOptions(color_by="pressure", color_range=(-1.0, 1.0)))
    assert np.array_equal(signed.lut, colormap(color_modes.get("pressure").signed_cmap))


def test_observed_ranges_follow_each_modes_rule():
    from tests.render.test_render import made_up_snapshot

    snap = made_up_snapshot()
    water = snap.phases["water"]
    n = len(water["x"])
    for m in color_modes.fields():
        values = np.linspace(-2.0, 3.0, n).astype(np.float32)
        water[m.array] = np.stack([values, 0 * values], axis=1) if m.magnitude else values
        lo, hi = snapshots.observed_range([snap], m.name)
        if m.from_zero:
            assert lo == 0.0, m.name
        else:  # across 0: symmetric about it
            assert lo == -hi and hi > 2.9, m.name

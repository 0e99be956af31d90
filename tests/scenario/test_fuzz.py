"""Fuzzing the scenario loader: any YAML document, and any mutation of a valid scene,
either loads into a valid Scenario or raises ScenarioError with one line per problem, each
naming the file; never another exception, never a hang. No Taichi here.

The fast tier runs a fixed (derandomized) set of examples, so CI sees the same inputs every
time; the verification tier runs more, freshly drawn ones. The inputs that once broke the
loader are kept below as regression tests, and a few of them go through the real command line
(exit 2, no traceback).
"""

from __future__ import annotations

import copy
import math

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sandbox.model import Scenario
from sandbox.scenario import ScenarioError, load_scenario_text, scenario_from_dict
from tests.conftest import BASE

SOURCE = "fuzz.yaml"
FAST = settings(
    max_examples=200,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
MORE = settings(
    max_examples=3000,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# A second valid scene that reaches the branches BASE does not: two phases, interaction with
# pairs, every body shape, expressions, surcharge, porosity, metrics, render, anti-locking.
RICH = {
    "name": "rich",
    "description": "every section",
    "domain": {"size": [2.0, 1.0], "cells": [16, 8]},
    "time": {"end": 0.5, "dt": "auto", "cfl": 0.3, "output_every": 0.05},
    "gravity": [0.0, -9.81],
    "numerics": {
        "shape": "gimp",
        "particles_per_cell": 2,
        "update": "musl",
        "transfer": "apic",
        "flip_ratio": 0.9,
        "precision": "f64",
        "seed_jitter": 0.1,
        "seed": 3,
        "damping": 0.5,
    },
    "boundaries": {"left": "slip", "right": "no_slip", "bottom": "no_slip", "top": "open"},
    "phases": [
        {
            "name": "soil",
            "porosity": 0.4,
            "surcharge": {"pressure": 100.0, "ramp": 0.1},
            "material": {
                "model": "elastoplastic",
                "density": 2000.0,
                "bulk_modulus": 1e6,
                "shear_modulus": 5e5,
                "friction_angle": 30.0,
                "cohesion": 1.0,
                "dilatancy_angle": 5.0,
            },
            "bodies": [{"shape": "box", "min": [0.0, 0.0], "max": [2.0, 0.3]}],
        },
        {
            "name": "water",
            "material": {
                "model": "fluid",
                "density": 1000.0,
                "bulk_modulus": 2e6,
                "viscosity": 1e-3,
            },
            "bodies": [
                {
                    "shape": "circle",
                    "center": [0.5, 0.6],
                    "radius": 0.1,
                    "velocity": ["-0.5 * sin(pi * y)", 0.0],
                },
                {"shape": "polygon", "vertices": [[1.0, 0.4], [1.5, 0.4], [1.2, 0.8]]},
            ],
        },
    ],
    "interaction": {
        "scheme": "svf_node",
        "drag": 5.0,
        "volume_constraint": True,
        "pairs": [{"phases": ["soil", "water"], "hydraulic_conductivity": 1e-3, "porosity": 0.4}],
        "phi_at_particle": "nodal",
        "pore_pressure": True,
    },
    "anti_locking": True,
    "anti_locking_method": "jbar",
    "anti_locking_stabilization": 0.3,
    "render": {
        "color_by": "pressure",
        "size": [640, 320],
        "fps": 24,
        "grid_lines": True,
        "color_range": [0.0, 1e4],
    },
    "metrics": {"momentum": None, "hydrostatic": {"phase": "water", "settle_time": 0.2}},
}
VALID_DOCS = [BASE, RICH]

# words the schema knows, so that mutations often pass the type checks and reach the deeper ones
WORDS = [
    "auto",
    "fluid",
    "elastic",
    "elastoplastic",
    "box",
    "circle",
    "polygon",
    "linear",
    "gimp",
    "quadratic",
    "usl",
    "musl",
    "pic",
    "flip",
    "apic",
    "f32",
    "f64",
    "slip",
    "no_slip",
    "no-slip",
    "open",
    "none",
    "svf_node",
    "svf_particle",
    "svf_capped",
    "bangbang_node",
    "bangbang_particle",
    "cell",
    "jbar",
    "cell_average",
    "nodal",
    "cell_linear",
    "phase",
    "pressure",
    "x",
    "y",
    "sin(x)",
    "x*y",
    "1/x",
    "9**9**9",
    "__import__('os')",
    "water",
    "soil",
    "block",
    "t",
    "",
    " ",
    "\t",
    "é",
    "name",
]
KEYS = [
    "name",
    "domain",
    "size",
    "cells",
    "time",
    "end",
    "dt",
    "cfl",
    "output_every",
    "phases",
    "material",
    "model",
    "density",
    "bulk_modulus",
    "shear_modulus",
    "bodies",
    "shape",
    "min",
    "max",
    "center",
    "radius",
    "vertices",
    "velocity",
    "interaction",
    "scheme",
    "drag",
    "pairs",
    "metrics",
    "render",
    "surcharge",
    "porosity",
    "fixed",
    "anti_locking",
    "gravity",
    "numerics",
    "boundaries",
    "left",
    "bogus",
]

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-3, max_value=40),
    st.integers(),
    st.sampled_from([2**1024, -(2**1024), 10**400]),  # beyond a float
    st.floats(),
    st.floats(min_value=-2.0, max_value=3.0),
    st.sampled_from([0.0, -0.0, 1e-320, 1e308, -1e308, 0.5, 1.0, 2.0]),
    st.text(max_size=12),
    st.sampled_from(WORDS),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.dictionaries(
            st.one_of(st.sampled_from(KEYS), st.text(max_size=6), st.integers(-2, 2)),
            inner,
            max_size=4,
        ),
    ),
    max_leaves=10,
)
# a replacement: a plain value more often than a collection (st.recursive alone mostly nests)
replacements = st.one_of(scalars, scalars, values)


def _paths(node, prefix=()):
    """Every (container path, key) in a plain document, the root's keys included."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix, k
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield prefix, i
            yield from _paths(v, prefix + (i,))


def _at(doc, path):
    for k in path:
        doc = doc[k]
    return doc


@st.composite
def mutated_documents(draw):
    """A valid scene with one to three edits: a value replaced (wrong type, out of range,
    nested garbage), a key deleted, or an unknown key added."""
    doc = copy.deepcopy(draw(st.sampled_from(VALID_DOCS)))
    for _ in range(draw(st.integers(1, 3))):
        where = list(_paths(doc))
        if not where:
            break
        path, key = draw(st.sampled_from(where))
        parent = _at(doc, path)
        op = draw(st.sampled_from(["replace", "replace", "replace", "delete", "add"]))
        if op == "replace":
            parent[key] = draw(replacements)
        elif op == "delete":
            del parent[key]
        else:
            target = parent[key]
            if isinstance(target, dict):
                target[draw(st.one_of(st.sampled_from(KEYS), st.text(max_size=6)))] = draw(
                    replacements
                )
            elif isinstance(target, list):
                target.append(draw(replacements))
    return doc


def check(load, source=SOURCE):
    """load() gives a valid Scenario or a ScenarioError of one-line problems naming the file."""
    try:
        scn = load()
    except ScenarioError as err:
        assert_one_line_each(err, source)
        return None
    assert isinstance(scn, Scenario)
    _assert_sane(scn)
    return scn


def assert_one_line_each(err: ScenarioError, source: str = SOURCE) -> None:
    assert err.errors, "a ScenarioError with no problem in it"
    assert str(err) == "\n".join(err.errors)
    for line in err.errors:
        assert line.strip() and len(line.splitlines()) == 1, repr(line)
        assert line.startswith(source), line
        assert "Traceback" not in line, line


def _assert_sane(scn: Scenario) -> None:
    """What the engine relies on in a scenario the loader accepted."""
    lx, ly = scn.domain.size
    nx, ny = scn.domain.cells
    assert all(isinstance(n, int) and n >= 1 for n in (nx, ny))
    h = scn.domain.h
    assert math.isfinite(h) and h > 0 and math.isclose(lx / nx, ly / ny, rel_tol=1e-9)
    assert math.isfinite(scn.time.end) and scn.time.end > 0
    assert 0 < scn.time.cfl <= 1 and 0 < scn.time.output_every <= scn.time.end
    assert scn.time.dt is None or (math.isfinite(scn.time.dt) and scn.time.dt > 0)
    assert all(math.isfinite(g) for g in scn.gravity)
    names = [ph.name for ph in scn.phases]
    assert names and len(set(names)) == len(names)
    for ph in scn.phases:
        m = ph.material
        assert m.density > 0 and m.bulk_modulus > 0 and m.shear_modulus >= 0
        assert all(
            math.isfinite(x) for x in (m.density, m.bulk_modulus, m.shear_modulus, m.viscosity)
        )
        for body in ph.bodies:
            x0, y0, x1, y1 = body.bbox()
            assert -1e-9 * lx <= x0 <= x1 <= lx * (1 + 1e-9), (body, lx)
            assert -1e-9 * ly <= y0 <= y1 <= ly * (1 + 1e-9), (body, ly)
    assert scn.anti_locking in ("none", "auto", "cell_average", "jbar")


# ----------------------------------------------------------------------------- the fuzz


def test_the_valid_documents_are_valid():
    for doc in VALID_DOCS:
        assert check(lambda doc=doc: scenario_from_dict(doc, SOURCE)) is not None
        assert check(lambda doc=doc: load_scenario_text(yaml.safe_dump(doc), SOURCE)) is not None


def _mutations(doc):
    check(lambda: scenario_from_dict(doc, SOURCE))
    # the same document as YAML text (nan, inf and big integers written out) goes the file's way
    check(lambda: load_scenario_text(yaml.safe_dump(doc), SOURCE))


@FAST
@given(mutated_documents())
def test_mutated_scenes_load_or_fail_in_one_line(doc):
    _mutations(doc)


@FAST
@given(st.text(max_size=200))
def test_any_text_loads_or_fails_in_one_line(text):
    check(lambda: load_scenario_text(text, SOURCE))


# fragments of YAML syntax: flow and block collections, anchors and aliases, tags, odd scalars
FRAGMENTS = [
    "name: t",
    "domain:",
    " size: [1, 1]",
    " cells: [4, 4]",
    "time: {end: 1}",
    "phases:",
    "- name: a",
    "  material: {model: fluid, density: 1, bulk_modulus: 1}",
    "  bodies: [{shape: box, min: [0, 0], max: [1, 1]}]",
    "\n",
    "  ",
    "- ",
    ": ",
    "[",
    "]",
    "{",
    "}",
    ",",
    "&a ",
    "*a",
    "*b",
    "<<: *a",
    "!!binary aGk=",
    "!!set {a}",
    "!!python/object:os.system",
    "!!float",
    "!!int 1",
    "!!int",
    "!!bool",
    "!!timestamp",
    "!!null",
    "!!str",
    "!!seq",
    "!!map",
    "!!omap",
    "!!pairs",
    "? [1, 2]",
    "1" + "0" * 400,
    ".nan",
    ".inf",
    "-.inf",
    "0x1F",
    "0o17",
    "1_000",
    "2020-01-01",
    "~",
    "null",
    "yes",
    "'",
    '"',
    "\\",
    "|",
    ">",
    "#",
    "---",
    "...",
    "%YAML 1.1",
    "\t",
    "\x00",
    "\ufeff",
    "é",
]


@FAST
@given(st.lists(st.sampled_from(FRAGMENTS), max_size=30).map("".join))
def test_yaml_fragments_load_or_fail_in_one_line(text):
    check(lambda: load_scenario_text(text, SOURCE))


@FAST
@given(
    st.lists(
        st.one_of(
            st.text(max_size=30),
            st.tuples(
                st.sampled_from(
                    [
                        "time.end",
                        "domain.cells",
                        "phases.0",
                        "phases.block.material.density",
                        "numerics",
                        "phases.9.name",
                        "x.y.z",
                        "gravity.0",
                        "metrics",
                        "phases.\u00b2",
                        "phases." + "9" * 30,
                    ]
                ),
                st.text(max_size=20),
            ).map("=".join),
        ),
        max_size=3,
    )
)
def test_any_set_override_loads_or_fails_in_one_line(overrides):
    text = yaml.safe_dump(BASE)
    check(lambda: load_scenario_text(text, SOURCE, overrides))


@pytest.mark.verification
@MORE
@given(mutated_documents())
def test_mutated_scenes_more_examples(doc):
    _mutations(doc)


@pytest.mark.verification
@MORE
@given(st.lists(st.sampled_from(FRAGMENTS), max_size=40).map("".join))
def test_yaml_fragments_more_examples(text):
    check(lambda: load_scenario_text(text, SOURCE))


# ----------------------------------------------------------------------------- what it found
# Each of these once escaped the loader as another exception (OverflowError, ValueError,
# IndexError, KeyError, AttributeError, ReaderError, RecursionError), or hung (the aliases).

VALID = """\
name: t
domain: {size: [1.0, 1.0], cells: [16, 16]}
time: {end: 0.05}
phases:
  - name: block
    material: {model: fluid, density: 1000, bulk_modulus: 1.0e6}
    bodies: [{shape: box, min: [0.25, 0.25], max: [0.75, 0.75]}]
"""
BOX = "{shape: box, min: [0.25, 0.25], max: [0.75, 0.75]}"
# ten lines whose last alias stands for a list of 9^10 items (a billion-laughs document)
ALIASES = "a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]\n" + "".join(
    f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 10)
)

FOUND = {
    "integer_beyond_a_float": (
        VALID.replace("density: 1000", "density: 1" + "0" * 400),
        (),
        "phases[0].material.density: expected a number > 0, found an integer of 401 digits",
    ),
    "integer_too_long_to_read": (
        VALID.replace("density: 1000", "density: 1" + "0" * 5000),
        (),
        "expected an integer of at most 4300 digits, found one of 5001",
    ),
    "cells_beyond_a_float": (
        VALID.replace("[16, 16]", f"[1{'0' * 400}, 16]"),
        (),
        "domain.cells[0]: expected an integer from 1 to 1000000",
    ),
    "dt_beyond_a_float": (
        VALID.replace("end: 0.05", "end: 0.05, dt: 1" + "0" * 400),
        (),
        "time.dt: expected 'auto' or a number > 0, found an integer of 401",
    ),
    "velocity_beyond_a_float": (
        VALID.replace("0.75]}", f"0.75], velocity: [1{'0' * 400}, 0]}}"),
        (),
        "velocity[0]: expected a number or an expression in x and y, "
        "found an integer of 401 digits",
    ),
    "expression_beyond_a_float": (
        VALID.replace("0.75]}", f"0.75], velocity: ['1{'0' * 400}', 0]}}"),
        (),
        "velocity[0]: expected a number or an expression in x and y",
    ),
    "control_character": (
        "name: t\x1f\n",
        (),
        "fuzz.yaml:1:8: YAML syntax error: unacceptable character #x001f",
    ),
    "nul_character": (
        VALID.replace("name: t", "name: \x00"),
        (),
        "fuzz.yaml:1:7: YAML syntax error: unacceptable character #x0000",
    ),
    "tag_without_a_value": (
        VALID.replace("end: 0.05", "end: !!float ''"),
        (),
        "YAML syntax error: expected a value its tag (float) can read, found ''",
    ),
    "tagged_value_it_cannot_read": (
        VALID.replace("density: 1000", "density: !!bool maybe"),
        (),
        "expected a value its tag (bool) can read, found 'maybe'",
    ),
    "tagged_timestamp": (
        VALID.replace("density: 1000", "density: !!timestamp x"),
        (),
        "expected a value its tag (timestamp) can read, found 'x'",
    ),
    "nested_too_deep": (
        "name: " + "[" * 1500 + "]" * 1500 + "\n",
        (),
        "fuzz.yaml: expected collections nested at most a few hundred levels deep",
    ),
    "aliases_of_a_billion_items": (ALIASES + "name: *a9\n", (), "name: expected a name of letters"),
    "carriage_return_in_a_set": (VALID, ("\r",), "--set  : expected KEY=VALUE"),
    "unicode_digit_as_an_index": (
        VALID,
        ("phases.\u00b2.name=x",),
        "no item of phases is named '\u00b2'",
    ),
}


@pytest.mark.parametrize("case", sorted(FOUND))
def test_what_the_fuzz_found_is_one_line_of_bad_input(case):
    text, sets, expected = FOUND[case]
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text, SOURCE, sets)
    assert_one_line_each(info.value)
    assert any(expected in line for line in info.value.errors), info.value.errors


def test_a_polygon_of_huge_coordinates_is_refused_without_overflow(recwarn):
    text = VALID.replace(
        BOX, "{shape: polygon, vertices: [[1e300, 1e300], [-1e300, 1e300], [0, -1e300]]}"
    )
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text, SOURCE)
    assert "expected a body inside the domain" in str(info.value)
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)], [
        str(w.message) for w in recwarn
    ]


def test_big_collections_are_described_briefly():
    """A message shows the start of a value, whatever its size (the aliases above)."""
    from sandbox.scenario import describe

    nested = [1]
    for _ in range(12):
        nested = [nested] * 9
    assert len(describe(nested)) < 80
    assert describe(10**400) == "an integer of 401 digits"
    assert describe({i: i for i in range(10**5)}).startswith("a mapping with keys 0, 1")


def test_the_cli_refuses_what_the_fuzz_found(tmp_path):
    from tests.cli.test_cli import assert_bad_input, assert_no_taichi, sandbox_many

    cases = [
        "integer_beyond_a_float",
        "nul_character",
        "tagged_value_it_cannot_read",
        "nested_too_deep",
        "aliases_of_a_billion_items",
    ]
    for case in cases:
        (tmp_path / f"{case}.yaml").write_text(FOUND[case][0])
    runs = sandbox_many(
        tmp_path,
        *[("validate", f"{case}.yaml") for case in cases],
        ("run", "aliases_of_a_billion_items.yaml", "--out", tmp_path / "o"),
    )
    for case, res in zip(cases + ["aliases_of_a_billion_items"], runs):
        lines = assert_bad_input(res, n_lines=None)
        assert all(line.startswith(f"{case}.yaml") for line in lines), lines
        assert FOUND[case][2].replace(SOURCE, f"{case}.yaml") in res.stderr, res.stderr
        assert_no_taichi(res)
    assert not (tmp_path / "o" / "history.csv").exists()

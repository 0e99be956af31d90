"""Tests for sandbox.scenario: YAML -> validated, immutable Scenario (no Taichi needed)."""

from __future__ import annotations

import copy
import dataclasses
import json
import pickle
from pathlib import Path

import pytest

from sandbox.model import METRIC_FIGURES, METRIC_PARAMS, PHI_AT_PARTICLE, Pair, Scenario
from sandbox.scenario import (
    ScenarioError,
    apply_overrides,
    list_scenarios,
    load_scenario,
    load_scenario_text,
    scenario_dirs,
    scenario_from_dict,
)

BAD_DIR = Path(__file__).parent / "bad_scenarios"

# The same document every bad_scenarios/ file starts from, so each file holds one mistake.
VALID = """\
name: bad_example
domain: {size: [2.0, 1.0], cells: [20, 10]}
time: {end: 0.5}
phases:
  - name: water
    material: {model: fluid, density: 1000, bulk_modulus: 2.0e6}
    bodies:
      - {shape: box, min: [0.0, 0.0], max: [1.0, 0.5]}
"""

FULL = """\
name: two-phase_demo
description: A soil column under water.
domain: {size: [1.0, 0.5], cells: [40, 20]}
time: {end: 1.0, dt: 1e-4, cfl: 0.25, output_every: 0.05}
gravity: [0, -9.81]
numerics: {shape: gimp, particles_per_cell: 3, transfer: apic, seed: 7}
boundaries: {left: no-slip, bottom: no_slip}
phases:
  - name: soil
    material: {model: elastoplastic, density: 2000, bulk_modulus: 1E7, shear_modulus: 5e6,
               friction_angle: 30, dilatancy_angle: 5}
    bodies:
      - {shape: box, min: [0.0, 0.0], max: [0.5, 0.2]}
  - name: water
    fixed: false
    material: {model: fluid, density: 1000, bulk_modulus: 2.0e6, viscosity: 1e-3}
    bodies:
      - {shape: circle, center: [0.75, 0.25], radius: 0.1, velocity: ["-0.5 * sin(pi * y)", 0]}
      - {shape: polygon, vertices: [[0.6, 0.0], [0.9, 0.0], [0.9, 0.1]]}
interaction: {scheme: svf_node, drag: 5, hydraulic_conductivity: 1e-3, porosity: 0.4}
anti_locking: true
render: {color_by: pressure, size: [640, 320], fps: 24}
metrics:
  momentum:
  hydrostatic: {phase: water, settle_time: 1}
"""


def errors_of(text: str, overrides=(), source="x.yaml") -> list[str]:
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text, source, overrides)
    return info.value.errors


# ----------------------------------------------------------------------------- valid documents


def test_minimal_document_loads_with_defaults():
    sc = load_scenario_text(VALID, "x.yaml")
    assert isinstance(sc, Scenario)
    assert sc.source == "x.yaml"
    assert sc.domain.size == (2.0, 1.0) and sc.domain.cells == (20, 10)
    assert sc.domain.h == pytest.approx(0.1)
    assert sc.time.dt is None and sc.resolved["time"]["dt"] == "auto"
    assert sc.time.cfl == 0.3
    assert sc.time.output_every == pytest.approx(0.005)  # end / 100
    assert sc.gravity == (0.0, -9.81)
    assert sc.numerics.shape == "linear" and sc.numerics.update == "musl"
    assert sc.numerics.transfer == "flip" and sc.numerics.flip_ratio == 0.99
    assert sc.numerics.particles_per_cell == 2 and sc.numerics.precision == "f64"
    assert dict(sc.boundaries) == {"left": "slip", "right": "slip", "bottom": "slip", "top": "slip"}
    assert sc.interaction.scheme == "none" and sc.interaction.porosity is None
    assert sc.interaction.volume_constraint is True
    assert sc.interaction.pairs == () and sc.interaction.constraint_modulus is None
    assert sc.interaction.phi_at_particle is None  # the scheme's own default
    assert sc.anti_locking == "none"
    assert sc.render.size == (768, 384) and sc.render.fps == 30
    assert dict(sc.metrics) == {}
    water = sc.phase("water")
    assert water.fixed is False and water.porosity == 0.0
    assert water.material.model == "fluid" and water.material.viscosity == 0.0
    assert water.material.bulk_modulus == 2.0e6
    assert water.bodies[0].velocity == (0.0, 0.0)
    assert water.bodies[0].bbox() == (0.0, 0.0, 1.0, 0.5)


def test_full_document_loads():
    sc = load_scenario_text(FULL, "full.yaml")
    assert sc.name == "two-phase_demo"
    assert sc.time.dt == 1e-4 and isinstance(sc.time.dt, float)
    assert sc.numerics.shape == "gimp" and sc.numerics.seed == 7
    assert sc.boundaries["left"] == "no_slip" and sc.boundaries["top"] == "slip"
    soil = sc.phase("soil").material
    assert soil.bulk_modulus == 1e7 and soil.shear_modulus == 5e6
    assert soil.friction_angle == 30.0 and soil.dilatancy_angle == 5.0 and soil.cohesion == 0.0
    water = sc.phase("water")
    assert water.material.viscosity == 1e-3
    assert water.bodies[0].velocity == ("-0.5 * sin(pi * y)", 0.0)
    assert water.bodies[1].vertices == ((0.6, 0.0), (0.9, 0.0), (0.9, 0.1))
    assert sc.interaction.hydraulic_conductivity == 1e-3 and sc.interaction.porosity == 0.4
    assert sc.anti_locking == "auto"  # true: per phase (smooth fluids, cell the rest)
    assert sc.render.color_by == "pressure" and sc.render.size == (640, 320)
    assert sc.metrics == {"momentum": {}, "hydrostatic": {"phase": "water", "settle_time": 1.0}}


def test_exponent_numbers_read_as_floats_and_ints_stay_ints():
    sc = load_scenario_text(VALID.replace("end: 0.5", "end: 5e-1, dt: 1e-3"))
    assert sc.time.dt == 0.001 and isinstance(sc.resolved["time"]["dt"], float)
    assert sc.time.end == 0.5
    assert isinstance(sc.resolved["domain"]["cells"][0], int)
    assert isinstance(sc.resolved["phases"][0]["material"]["density"], float)  # 1000 -> 1000.0
    sc = load_scenario_text(
        VALID.replace("2.0e6", "-2.5e+4")
        .replace("-2.5e+4", "2.5e+4")
        .replace("max: [1.0, 0.5]", "max: [1.0, .5]")
    )
    assert sc.phases[0].material.bulk_modulus == 25000.0
    assert sc.phases[0].bodies[0].max == (1.0, 0.5)


def test_resolved_is_plain_json_data():
    sc = load_scenario_text(FULL, "full.yaml")
    text = json.dumps(sc.resolved)
    back = json.loads(text)
    assert back == sc.resolved
    assert back["domain"]["size"] == [1.0, 0.5]  # lists, not tuples
    assert back["boundaries"]["left"] == "no_slip"
    assert back["phases"][0]["material"]["cohesion"] == 0.0  # defaults filled in
    assert "shear_modulus" not in back["phases"][1]["material"]  # only the model's keys
    assert back["interaction"]["volume_constraint"] is True
    # the resolved form is itself a valid document giving the same scenario
    assert scenario_from_dict(back, "full.yaml") == sc


def test_scenario_is_immutable_but_copyable():
    sc = load_scenario_text(FULL)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.name = "other"  # type: ignore[misc]
    with pytest.raises(TypeError):
        sc.boundaries["left"] = "open"  # type: ignore[index]
    with pytest.raises(TypeError):
        sc.metrics["hydrostatic"]["phase"] = "soil"  # type: ignore[index]
    assert pickle.loads(pickle.dumps(sc)) == sc
    assert copy.deepcopy(sc) == sc
    assert hash(sc) == hash(copy.deepcopy(sc))
    assert dataclasses.asdict(sc)["boundaries"]["left"] == "no_slip"


def test_shorthands_and_aliases():
    sc = load_scenario_text(
        VALID + "boundaries: no-slip\nanti_locking: false\nmetrics: [momentum]\n"
    )
    assert set(sc.boundaries.values()) == {"no_slip"}
    assert sc.anti_locking == "none"
    assert sc.metrics == {"momentum": {}}
    assert load_scenario_text(VALID + "anti_locking: jbar\n").anti_locking == "jbar"
    assert load_scenario_text(VALID + "anti_locking: none\n").anti_locking == "none"
    assert load_scenario_text(VALID + "boundaries: {top: open}\n").boundaries["top"] == "open"


def test_velocity_expressions():
    def with_velocity(vx, vy):
        return VALID.replace("max: [1.0, 0.5]}", f"max: [1.0, 0.5], velocity: [{vx}, {vy}]}}")

    ok = load_scenario_text(
        with_velocity("'where(x < 0.5, 1.0, -1.0)'", "'sqrt(0.5 - y) * exp(-x**2)'")
    )
    assert ok.phases[0].bodies[0].velocity[0] == "where(x < 0.5, 1.0, -1.0)"
    for bad in [
        "'__import__(\"os\")'",
        "'x.real'",
        "'open(x)'",
        "'log(x - 5)'",
        "'9**9**9'",
        "'lambda: 1'",
        "'[x, y]'",
        "'x +'",
    ]:
        lines = errors_of(with_velocity(bad, 0))
        assert len(lines) == 1, lines
        assert "velocity[0]: expected a number or an expression in x and y" in lines[0]


def test_elastoplastic_dilatancy_limited_by_friction():
    text = VALID.replace(
        "model: fluid,",
        "model: elastoplastic, shear_modulus: 1e6, friction_angle: 20, dilatancy_angle: 25,",
    )
    (line,) = errors_of(text)
    assert "material.dilatancy_angle: expected a number in [0, friction_angle = 20]" in line
    cohesive = VALID.replace(
        "model: fluid,", "model: elastoplastic, shear_modulus: 1e6, cohesion: 1e3,"
    )
    assert load_scenario_text(cohesive).phases[0].material.cohesion == 1000.0


def test_elastic_needs_shear_modulus():
    text = VALID.replace("model: fluid", "model: elastic")
    (line,) = errors_of(text)
    assert "phases[0].material.shear_modulus: expected a number >= 0, found no value" in line


def test_apic_only_on_splines():
    """APIC collapses particles on linear hats (tests/engine/test_stress.py, the impact): refused
    there, in one line that names what works; accepted on GIMP and quadratic B-splines. A
    --set that makes the combination is the key named."""
    apic = VALID + "numerics: {transfer: apic}\n"
    (line,) = errors_of(apic)
    assert line == (
        "x.yaml: numerics.transfer: apic needs shape quadratic or gimp (it "
        "collapses particles on linear hats); with linear use flip"
    )
    for shape in ("gimp", "quadratic"):
        assert (
            load_scenario_text(apic, "x.yaml", [f"numerics.shape={shape}"]).numerics.transfer
            == "apic"
        )
    (line,) = errors_of(apic.replace("apic}", "apic, shape: gimp}"), ["numerics.shape=linear"])
    assert line.startswith(
        "x.yaml: --set numerics.shape=linear: linear needs transfer flip or pic"
    ), line
    (line,) = errors_of(VALID, ["numerics.transfer=apic"])
    assert line.startswith(
        "x.yaml: --set numerics.transfer=apic: apic needs shape quadratic or gimp"
    ), line


def test_a_phase_may_seed_its_own_particles_per_cell():
    """phases[].particles_per_cell overrides numerics' for that phase alone (the seepage
    scenes' pore water); GIMP's one particle half-width refuses a phase seeded apart."""
    sc = load_scenario_text(VALID, "x.yaml", ["phases.water.particles_per_cell=4"])
    assert sc.phase("water").particles_per_cell == 4 and sc.particles_per_cell("water") == 4
    assert sc.numerics.particles_per_cell == 2 and sc.spacing("water") == pytest.approx(0.025)
    assert load_scenario_text(VALID, "x.yaml").particles_per_cell(0) == 2
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(
            VALID, "x.yaml", ["numerics.shape=gimp", "phases.water.particles_per_cell=4"]
        )
    (line,) = info.value.errors
    assert line.startswith(
        "x.yaml: --set phases.water.particles_per_cell=4: expected 2 "
        "(numerics.particles_per_cell) under numerics.shape gimp"
    ), line
    assert load_scenario_text(
        VALID, "x.yaml", ["numerics.shape=gimp", "phases.water.particles_per_cell=2"]
    )
    # one particle per cell of a fluid is warned about where it is set
    (w,) = load_scenario_text(VALID, "x.yaml", ["phases.water.particles_per_cell=1"]).warnings
    assert "phases.water.particles_per_cell=1: one particle per cell lets a fluid" in w, w


def test_warnings_name_what_works():
    """Combinations that run but are known to go wrong (tests/engine/test_stress.py) load with a
    warning each, in the errors' form (file, key path), naming what works; the shipped
    scenes and VALID have none."""
    assert load_scenario_text(VALID, "x.yaml").warnings == ()
    # one particle per cell: a fluid under gravity compacts; 2 x 2 holds
    (w,) = load_scenario_text(VALID + "numerics: {particles_per_cell: 1}\n", "x.yaml").warnings
    assert w.startswith(
        "x.yaml: numerics.particles_per_cell: one particle per cell lets a "
        "fluid (phases[0], 'water') compact under its own weight"
    ), w
    assert w.endswith("use 2 (2 x 2 per cell) or more"), w
    assert load_scenario_text(VALID, "x.yaml", ["numerics.particles_per_cell=2"]).warnings == ()
    assert (
        load_scenario_text(
            VALID, "x.yaml", ["numerics.particles_per_cell=1", "gravity=[0, 0]"]
        ).warnings
        == ()
    )
    assert (
        load_scenario_text(
            VALID, "x.yaml", ["numerics.particles_per_cell=1", "phases.water.fixed=true"]
        ).warnings
        == ()
    )
    # an elastic body faster than 0.2 of its P-wave speed (c = sqrt((K + 4G/3) / rho) = 100
    # here): neo_hookean holds such an impact
    solid = VALID.replace(
        "model: fluid, density: 1000, bulk_modulus: 2.0e6",
        "model: elastic, density: 1000, bulk_modulus: 6.0e6, shear_modulus: 3.0e6",
    )
    assert load_scenario_text(solid, "x.yaml").warnings == ()
    assert (
        load_scenario_text(solid, "x.yaml", ["phases.water.bodies.0.velocity=[19, 0]"]).warnings
        == ()
    )
    # the cell average on an undamped elastic solid with K/G >= 500 gains energy; bbar holds
    stiff = [
        "phases.water.material.bulk_modulus=5.0e6",
        "phases.water.material.shear_modulus=1.0e4",
        "anti_locking=true",
    ]
    (w,) = load_scenario_text(solid, "x.yaml", stiff).warnings
    assert "anti_locking_method: the cell average on an elastic solid" in w and "K/G = 500" in w
    assert w.endswith("use anti_locking_method bbar (its energy-consistent form) or jbar"), w
    for fine in (
        ["anti_locking_method=bbar"],
        ["anti_locking_method=jbar"],
        ["numerics.damping=1.0"],
        ["anti_locking=false"],
        ["phases.water.material.shear_modulus=1.0e5"],
    ):  # K/G = 50
        assert load_scenario_text(solid, "x.yaml", stiff + fine).warnings == (), fine
    (w,) = load_scenario_text(solid, "x.yaml", ["phases.water.bodies.0.velocity=[0, -21]"]).warnings
    assert w == (
        "x.yaml: --set phases.water.bodies.0.velocity=[0, -21]: speed 21 is 0.21 of "
        "the P-wave speed 100 of 'water': an impact this fast strains it by tens of "
        "percent, past the small-strain elastic law, which then gains energy; use "
        "model neo_hookean"
    ), w
    # an expression is judged at the body's sample points (x up to 0.7 here: 30 x = 21)
    (w,) = load_scenario_text(
        solid, "x.yaml", ['phases.water.bodies.0.velocity=["30 * x", 0]']
    ).warnings
    assert "speed 21 is 0.21 of the P-wave speed 100" in w, w
    hyper = solid.replace("model: elastic", "model: neo_hookean")
    assert (
        load_scenario_text(hyper, "x.yaml", ["phases.water.bodies.0.velocity=[0, -21]"]).warnings
        == ()
    )


def test_neo_hookean_takes_the_elastic_keys_with_some_shear():
    text = VALID.replace("model: fluid", "model: neo_hookean")
    (line,) = errors_of(text)
    assert "phases[0].material.shear_modulus: expected a number > 0, found no value" in line
    m = (
        load_scenario_text(text, "x.yaml", ["phases.water.material.shear_modulus=1e6"])
        .phases[0]
        .material
    )
    assert (m.model, m.bulk_modulus, m.shear_modulus) == ("neo_hookean", 2.0e6, 1.0e6)
    (line,) = errors_of(text, ["phases.water.material.shear_modulus=0"])
    assert "expected a number > 0, found 0" in line, line
    (line,) = errors_of(
        text, ["phases.water.material.shear_modulus=1", "phases.water.material.cohesion=1"]
    )
    assert "cohesion=1: not a parameter of model 'neo_hookean'" in line, line


def test_square_cells():
    assert load_scenario_text(VALID.replace("[20, 10]", "[40, 20]")).domain.h == 0.05
    (line,) = errors_of(VALID.replace("[20, 10]", "[20, 11]"))
    assert line.startswith("x.yaml: domain.cells: expected square cells")
    assert "found h = 0.1 x 0.0909091" in line


def test_bool_is_not_a_number_and_found_values_described():
    (line,) = errors_of(VALID.replace("density: 1000", "density: yes"))
    assert line == (
        "x.yaml: phases[0].material.density: expected a number > 0, found true (a boolean)"
    )
    (line,) = errors_of(VALID.replace("name: bad_example", "name: '" + "no spaces " * 10 + "'"))
    assert "..." in line and len(line) < 250


def test_every_error_is_collected():
    text = (
        VALID.replace("end: 0.5", "end: -1").replace("density: 1000", "density: abc")
        + "numerics: {shap: gimp}\n"
    )
    lines = errors_of(text)
    assert len(lines) == 3, lines
    assert any("time.end: expected a number > 0, found -1" in x for x in lines)
    assert any(
        "phases[0].material.density: expected a number > 0, found 'abc' (a string)" in x
        for x in lines
    )
    assert any("numerics.shap: unknown key (did you mean 'shape'?)" in x for x in lines)
    with pytest.raises(ScenarioError) as info:
        load_scenario_text(text, "x.yaml")
    assert str(info.value) == "\n".join(lines)


def test_yaml_syntax_error_is_one_line_with_position():
    (line,) = errors_of("name: a\ndomain: {size: [1, 1]\ntime: 1\n")
    assert line.startswith("x.yaml:3:") and "YAML syntax error:" in line
    assert "\n" not in line


def test_top_level_must_be_a_mapping():
    for text in ["", "- 1\n", "just a string\n"]:
        (line,) = errors_of(text)
        assert line.startswith("x.yaml: expected a mapping of scenario keys at the top level")
    with pytest.raises(ScenarioError):
        scenario_from_dict([1, 2])  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- porous phases,
# interaction pairs and the multiphase metrics

TWO = (
    VALID
    + """\
  - name: stone
    fixed: true
    porosity: 0.4
    material: {model: elastic, density: 2600, bulk_modulus: 1.0e7, shear_modulus: 5.0e6}
    bodies:
      - {shape: box, min: [1.0, 0.0], max: [2.0, 0.5]}
"""
)


def test_phase_porosity():
    sc = load_scenario_text(TWO)
    assert sc.phase("stone").porosity == 0.4 and sc.phase("water").porosity == 0.0
    assert isinstance(sc.resolved["phases"][1]["porosity"], float)
    assert load_scenario_text(TWO.replace("porosity: 0.4", "porosity: 0")).phases[1].porosity == 0
    for bad, shown in [
        ("1", "1"),
        ("1.5", "1.5"),
        ("-0.1", "-0.1"),
        ("high", "'high' (a string)"),
        ("true", "true (a boolean)"),
    ]:
        (line,) = errors_of(TWO.replace("porosity: 0.4", f"porosity: {bad}"))
        assert line == f"x.yaml: phases[1].porosity: expected a number in [0, 1), found {shown}"
    (line,) = errors_of(TWO, ["phases.stone.porosity=1"])
    assert line == "x.yaml: --set phases.stone.porosity=1: expected a number in [0, 1), found 1"


def test_interaction_pairs_valid():
    sc = load_scenario_text(
        TWO
        + """\
interaction:
  drag: 2
  pairs:
    - {phases: [water, stone], hydraulic_conductivity: 1e-3, porosity: 0.4}
"""
    )
    (pair,) = sc.interaction.pairs
    assert pair == Pair(phases=("water", "stone"), hydraulic_conductivity=1e-3, porosity=0.4)
    assert pair.drag is None and isinstance(pair.phases, tuple)
    assert sc.interaction.drag == 2.0  # the default for the other pairs stays
    sc = load_scenario_text(TWO + "interaction: {pairs: [{phases: [stone, water], drag: 0}]}\n")
    assert sc.interaction.pairs == (Pair(phases=("stone", "water"), drag=0.0),)
    assert load_scenario_text(TWO + "interaction: {pairs: []}\n").interaction.pairs == ()
    assert load_scenario_text(TWO + "interaction: {pairs: }\n").interaction.pairs == ()
    # plain data in resolved, and the resolved form reads back to the same scenario
    assert json.loads(json.dumps(sc.resolved))["interaction"]["pairs"] == [
        {
            "phases": ["stone", "water"],
            "drag": 0.0,
            "hydraulic_conductivity": None,
            "porosity": None,
        }
    ]
    assert scenario_from_dict(sc.resolved, "x") == load_scenario_text(
        TWO + "interaction: {pairs: [{phases: [stone, water], drag: 0}]}\n", "x"
    )
    assert hash(sc) == hash(copy.deepcopy(sc)) and pickle.loads(pickle.dumps(sc)) == sc


def test_interaction_pairs_three_phases():
    third = (
        TWO.replace("max: [1.0, 0.5]}", "max: [1.0, 0.25]}", 1)
        + """\
  - name: air
    material: {model: fluid, density: 1.2, bulk_modulus: 1.0e5}
    bodies:
      - {shape: box, min: [0.0, 0.25], max: [1.0, 0.5]}
interaction:
  pairs:
    - {phases: [water, stone], drag: 10}
    - {phases: [air, stone], hydraulic_conductivity: 0.5, porosity: 0.4}
    - {phases: [air, water], drag: 1}
"""
    )
    sc = load_scenario_text(third)
    assert [p.phases for p in sc.interaction.pairs] == [
        ("water", "stone"),
        ("air", "stone"),
        ("air", "water"),
    ]


@pytest.mark.parametrize(
    "pairs, message",
    [
        (
            "[{phases: [water, sand], drag: 5}]",
            "interaction.pairs[0].phases[1]: expected the name of a phase (water, stone), "
            "found 'sand' (a string)",
        ),
        ("[{phases: [water, stne], drag: 5}]", "(did you mean 'stone'?)"),
        (
            "[{phases: [water, water], drag: 5}]",
            "interaction.pairs[0].phases: expected two different phase names [a, b], "
            "found 'water' twice",
        ),
        (
            "[{phases: [water], drag: 5}]",
            "interaction.pairs[0].phases: expected two different phase names [a, b], "
            "found ['water'] (a list of 1)",
        ),
        (
            "[{drag: 5}]",
            "interaction.pairs[0].phases: expected two different phase names [a, b], "
            "found no value (required key missing)",
        ),
        (
            "[{phases: [water, stone], drag: 5}, {phases: [stone, water], drag: 1}]",
            "interaction.pairs[1].phases: expected each pair of phases once, found 'stone' and "
            "'water' again (also interaction.pairs[0])",
        ),
        (
            "[{phases: [water, stone], drag: 5, hydraulic_conductivity: 1e-3, porosity: 0.4}]",
            "interaction.pairs[0]: expected drag, or hydraulic_conductivity and porosity (not both), "
            "found drag together with hydraulic_conductivity and porosity",
        ),
        ("[{phases: [water, stone], drag: 5, porosity: 0.4}]", "found drag together with porosity"),
        (
            "[{phases: [water, stone]}]",
            "interaction.pairs[0]: expected drag, or hydraulic_conductivity and porosity, "
            "found none of them",
        ),
        (
            "[{phases: [water, stone], porosity: 0.4}]",
            "interaction.pairs[0]: expected hydraulic_conductivity and porosity together, "
            "found porosity without hydraulic_conductivity",
        ),
        (
            "[{phases: [water, stone], hydraulic_conductivity: 1e-3, porosity: 0.3}]",
            "interaction.pairs[0].porosity: expected 0.4, the porosity of phase 'stone' "
            "(phases[1].porosity), found 0.3",
        ),
        (
            "[{phases: [water, stone], drag: -1}]",
            "interaction.pairs[0].drag: expected a number >= 0, found -1",
        ),
        (
            "[{phases: [water, stone], hydraulic_conductivity: 0, porosity: 0.4}]",
            "interaction.pairs[0].hydraulic_conductivity: expected a number > 0, found 0",
        ),
        (
            "[{phases: [water, stone], hydraulic_conductivity: 1e-3, porosity: 1}]",
            "interaction.pairs[0].porosity: expected a number in (0, 1), found 1",
        ),
        (
            "[{phases: [water, stone], drg: 5}]",
            "interaction.pairs[0].drg: unknown key (did you mean 'drag'?)",
        ),
        (
            "[5]",
            "interaction.pairs[0]: expected a mapping with phases and drag, or "
            "hydraulic_conductivity and porosity, found 5",
        ),
        ("{phases: [water, stone], drag: 5}", "interaction.pairs: expected a list of pairs"),
    ],
)
def test_interaction_pairs_invalid(pairs, message):
    lines = errors_of(TWO + f"interaction: {{pairs: {pairs}}}\n")
    assert len(lines) == 1 or "drg" in message, lines  # drg: and then no coupling
    assert message in lines[0], lines


# ----------------------------------------------------------------------------- walls per phase


def test_a_side_may_name_a_kind_per_phase():
    sc = load_scenario_text(TWO + "boundaries: {bottom: {water: no-slip}, left: no_slip}\n")
    assert sc.boundaries["bottom"] == {"water": "no_slip"} and sc.boundaries["left"] == "no_slip"
    walls = sc.walls()  # per side, in phase order
    assert walls["bottom"] == ("no_slip", "slip")  # the stone, not named, slips
    assert walls["left"] == ("slip", "no_slip")  # a plain no_slip: the fluid slips
    assert walls["top"] == ("slip", "slip")
    back = json.loads(json.dumps(sc.resolved))
    assert back["boundaries"]["bottom"] == {"water": "no_slip"}
    assert scenario_from_dict(back, "<string>") == sc
    assert hash(sc) == hash(copy.deepcopy(sc)) and pickle.loads(pickle.dumps(sc)) == sc
    with pytest.raises(TypeError):
        sc.boundaries["bottom"]["water"] = "slip"  # type: ignore[index]
    sc = load_scenario_text(TWO, overrides=["boundaries.bottom={stone: no_slip, water: slip}"])
    assert sc.walls()["bottom"] == ("slip", "no_slip")
    # a plain string keeps meaning what it did for solids; open stays open to all
    sc = load_scenario_text(TWO + "boundaries: no_slip\n")
    assert set(sc.boundaries.values()) == {"no_slip"}
    assert all(w == ("slip", "no_slip") for w in sc.walls().values())
    assert load_scenario_text(TWO + "boundaries: open\n").walls()["left"] == ("open", "open")


@pytest.mark.parametrize(
    "side, message",
    [
        (
            "{bottom: {sand: slip}}",
            "x.yaml: boundaries.bottom.sand: expected the name of a phase "
            "(water, stone), found 'sand' (a string)",
        ),
        ("{bottom: {ston: slip}}", "(did you mean 'stone'?)"),
        (
            "{bottom: {water: sticky}}",
            "x.yaml: boundaries.bottom.water: expected one of slip, "
            "no_slip, found 'sticky' (a string)",
        ),
        (
            "{bottom: {water: open}}",
            "x.yaml: boundaries.bottom.water: expected slip or no_slip, "
            "found 'open' (an open side is open to every phase: write "
            "bottom: open)",
        ),
        (
            "{bottom: {}}",
            "x.yaml: boundaries.bottom: expected a boundary kind (slip, no_slip, open) "
            "or a mapping phase -> slip or no_slip, found {} (an empty mapping)",
        ),
        (
            "{bottom: [slip]}",
            "boundaries.bottom: expected a boundary kind (slip, no_slip, open) or a "
            "mapping phase -> slip or no_slip, found ['slip'] (a list of 1)",
        ),
        ("{bottom: {water: 3}}", "boundaries.bottom.water: expected one of slip, no_slip, found 3"),
    ],
)
def test_walls_per_phase_invalid(side, message):
    (line,) = errors_of(TWO + f"boundaries: {side}\n")
    assert message in line, line


def test_walls_per_phase_invalid_from_set():
    (line,) = errors_of(TWO, ["boundaries.top={water: slip, sand: no_slip}"])
    assert line.startswith(
        "x.yaml: --set boundaries.top={water: slip, sand: no_slip}: "
        "boundaries.top.sand: expected the name of a phase"
    ), line


# ----------------------------------------------------------------------------- one porosity

K = "interaction: {scheme: svf_node, hydraulic_conductivity: 0.05"


def test_the_conductivity_converts_with_the_porous_phases_porosity():
    """interaction.porosity (or a pair's) may be left out where the pair has a porous phase,
    and is read where it equals that phase's porosity (within 1e-12)."""
    assert load_scenario_text(TWO + K + "}\n").interaction.porosity is None
    assert load_scenario_text(TWO + K + ", porosity: 0.4}\n").interaction.porosity == 0.4
    load_scenario_text(TWO + K + ", porosity: 0.4000000000001}\n")
    load_scenario_text(
        TWO + "interaction: {pairs: [{phases: [water, stone], hydraulic_conductivity: 0.05}]}\n"
    )
    load_scenario_text(TWO, ["interaction.hydraulic_conductivity=0.05", "interaction.porosity=0.4"])


@pytest.mark.parametrize(
    "text, overrides, message",
    [
        (
            TWO + K + ", porosity: 0.25}\n",
            (),
            "x.yaml: interaction.porosity: expected 0.4, the porosity of phase 'stone' "
            "(phases[1].porosity), found 0.25: the hydraulic conductivity converts with the porous "
            "phase's porosity (leave interaction.porosity out, or make it equal)",
        ),
        (TWO + K + ", porosity: 0.400001}\n", (), "found 0.400001"),
        (
            TWO,
            ["interaction.hydraulic_conductivity=0.05", "interaction.porosity=0.3"],
            "x.yaml: --set interaction.porosity=0.3: expected 0.4, the porosity of phase 'stone'",
        ),
        (
            TWO + "interaction: {pairs: [{phases: [stone, water], hydraulic_conductivity: 0.05, "
            "porosity: 0.3}]}\n",
            (),
            "x.yaml: interaction.pairs[0].porosity: expected 0.4, the porosity of phase 'stone'",
        ),
        # neither phase porous: the porosity must be given
        (
            TWO.replace("porosity: 0.4", "porosity: 0") + K + "}\n",
            (),
            "x.yaml: interaction: expected porosity with hydraulic_conductivity for the pair "
            "water-stone (neither phase is porous), found none",
        ),
        # two porous phases of different porosities
        (
            TWO.replace("  - name: water\n", "  - name: water\n    porosity: 0.2\n") + K + "}\n",
            (),
            "x.yaml: interaction: expected one porosity in the pair water-stone (a hydraulic "
            "conductivity converts with the porous phase's), found phases[0].porosity = 0.2 (water) "
            "and phases[1].porosity = 0.4 (stone): couple them by drag",
        ),
    ],
)
def test_a_porosity_other_than_the_porous_phases_is_refused(text, overrides, message):
    (line,) = errors_of(text, overrides)
    assert message in line, line


def test_interaction_pairs_checked_without_valid_phases():
    # with a broken phase list the pair names cannot be checked, but nothing crashes
    text = TWO.replace("name: stone", "name: 'bad name'") + (
        "interaction: {pairs: [{phases: [water, stone], drag: 5}]}\n"
    )
    (line,) = errors_of(text)
    assert "phases[1].name: expected a phase name" in line


def test_constraint_modulus_and_phi_at_particle():
    sc = load_scenario_text(
        VALID + "interaction: {constraint_modulus: 1e6, phi_at_particle: cell_linear}\n"
    )
    assert sc.interaction.constraint_modulus == 1e6
    assert sc.interaction.phi_at_particle == "cell_linear"
    assert PHI_AT_PARTICLE == ("nodal", "cell_linear")
    assert (
        load_scenario_text(
            VALID + "interaction: {constraint_modulus: null}\n"
        ).interaction.constraint_modulus
        is None
    )
    lines = errors_of(VALID + "interaction: {constraint_modulus: 0, phi_at_particle: nodl}\n")
    assert lines == [
        "x.yaml: interaction.constraint_modulus: expected a number > 0, found 0",
        "x.yaml: interaction.phi_at_particle: expected one of nodal, cell_linear, "
        "found 'nodl' (a string) (did you mean 'nodal'?)",
    ]
    (line,) = errors_of(VALID, ["interaction.constraint_modulus=-1"])
    assert line == (
        "x.yaml: --set interaction.constraint_modulus=-1: expected a number > 0, found -1"
    )


def test_overrides_reach_into_pairs_by_index():
    text = TWO + "interaction:\n  pairs:\n    - {phases: [water, stone], drag: 1}\n"
    sc = load_scenario_text(text, overrides=["interaction.pairs.0.drag=5"])
    assert sc.interaction.pairs[0].drag == 5.0
    sc = load_scenario_text(text, overrides=["interaction.pairs.0.phases=[stone, water]"])
    assert sc.interaction.pairs[0].phases == ("stone", "water")
    (line,) = errors_of(text, ["interaction.pairs.0.drag=-5"])
    assert line == "x.yaml: --set interaction.pairs.0.drag=-5: expected a number >= 0, found -5"
    (line,) = errors_of(text, ["interaction.pairs.0.porosity=0.3"])
    assert line.startswith("x.yaml: interaction.pairs[0]: expected drag, or hydraulic_")
    (line,) = errors_of(text, ["interaction.pairs.1.drag=5"])
    assert "--set interaction.pairs.1.drag=5: interaction.pairs has no item 1 (it has 1" in line
    (line,) = errors_of(TWO, ["interaction.pairs.0.drag=5"])
    assert line == (
        "x.yaml: --set interaction.pairs.0.drag=5: interaction.pairs has no item 0 (it has none)"
    )


def test_multiphase_metrics():
    assert METRIC_PARAMS["drag_relaxation"] == {"alpha": (str, True), "beta": (str, True)}
    assert METRIC_PARAMS["saturation"] == {}
    assert METRIC_FIGURES["drag_relaxation"] == (
        "E2.<alpha>",
        "E2_rel.<alpha>",
        "E2.<beta>",
        "E2_rel.<beta>",
        "shared_volume",
        "tau",
        "terminal_velocity_error",
    )
    assert METRIC_FIGURES["saturation"] == ("max_saturation",)
    assert set(METRIC_PARAMS) == set(METRIC_FIGURES)
    sc = load_scenario_text(
        TWO + "metrics:\n  drag_relaxation: {alpha: water, beta: stone}\n  saturation:\n"
    )
    assert sc.metrics == {"drag_relaxation": {"alpha": "water", "beta": "stone"}, "saturation": {}}
    assert load_scenario_text(TWO + "metrics: [saturation]\n").metrics == {"saturation": {}}


@pytest.mark.parametrize(
    "params, message",
    [
        (
            "{alpha: water, beta: water}",
            "metrics.drag_relaxation.beta: expected a phase other than alpha ('water'), found 'water'",
        ),
        (
            "{alpha: watr, beta: stone}",
            "metrics.drag_relaxation.alpha: expected the name of a phase (water, stone), found "
            "'watr' (a string) (did you mean 'water'?)",
        ),
        (
            "{alpha: water, beta: sand}",
            "metrics.drag_relaxation.beta: expected the name of a phase (water, stone), found 'sand'",
        ),
        (
            "{alpha: water}",
            "metrics.drag_relaxation.beta: expected the name of a phase (water, stone), found no "
            "value (required key missing)",
        ),
        (
            "{alpha: water, beta: stone, speed: 1}",
            "metrics.drag_relaxation.speed: unknown parameter ('drag_relaxation' takes: alpha, beta)",
        ),
    ],
)
def test_drag_relaxation_invalid(params, message):
    (line,) = errors_of(TWO + f"metrics: {{drag_relaxation: {params}}}\n")
    assert message in line


def test_saturation_takes_no_parameters():
    # two phases: in one, saturation is refused as well (methods/observers.py, min_phases)
    (line,) = errors_of(TWO + "metrics: {saturation: {phase: water}}\n")
    assert line == (
        "x.yaml: metrics.saturation.phase: unknown parameter ('saturation' takes: nothing)"
    )


# ----------------------------------------------------------------------------- --set overrides


def test_overrides_dotted_index_and_phase_name():
    sc = load_scenario_text(
        FULL,
        "full.yaml",
        [
            "time.end=2",
            "numerics.shape=quadratic",
            "phases.0.material.density=2",
            "phases.water.material.density=1.2e3",
            "phases.water.bodies.0.radius=0.05",
            "gravity=[0, -1e1]",
            "time.dt=auto",
            "boundaries.top=no-slip",
        ],
    )
    assert sc.time.end == 2.0 and sc.time.dt is None
    assert sc.numerics.shape == "quadratic"
    assert sc.phase("soil").material.density == 2.0
    assert sc.phase("water").material.density == 1200.0
    assert sc.phase("water").bodies[0].radius == 0.05
    assert sc.gravity == (0.0, -10.0)
    assert sc.boundaries["top"] == "no_slip"


def test_override_creates_missing_mapping():
    sc = load_scenario_text(VALID, overrides=["interaction.drag=5", "render.fps=12"])
    assert sc.interaction.drag == 5.0 and sc.render.fps == 12
    assert sc.resolved["interaction"]["scheme"] == "none"


def test_override_value_types():
    data = {"a": {"b": 1}}
    out = apply_overrides(data, ["a.b=1e-3", "a.c=[0, -9.81]", "a.d=true", "a.e=auto", "a.f=3"])
    assert out == {"a": {"b": 0.001, "c": [0, -9.81], "d": True, "e": "auto", "f": 3}}
    assert data == {"a": {"b": 1}}  # the input is not changed


def test_bad_override_paths_name_the_set():
    lines = errors_of(
        VALID,
        [
            "phases.sand.material.density=2",
            "phases.3.material.density=2",
            "time.end",
            "time..end=1",
            "name.first=x",
            "time.end=[1",
        ],
    )
    assert len(lines) == 6, lines
    assert lines[0].startswith("x.yaml: --set phases.sand.material.density=2: ")
    assert "no item of phases is named 'sand'" in lines[0]
    assert "--set phases.3.material.density=2: phases has no item 3 (it has 1" in lines[1]
    assert "--set time.end: expected KEY=VALUE" in lines[2]
    assert "--set time..end=1: expected a dotted key path" in lines[3]
    assert "--set name.first=x: cannot set 'first' inside name" in lines[4]
    assert "--set time.end=[1: cannot read the value" in lines[5]
    with pytest.raises(ScenarioError) as info:
        apply_overrides({"phases": [{"name": "water"}]}, ["phases.watr.fixed=true"])
    (line,) = info.value.errors
    assert line.startswith("--set phases.watr.fixed=true: ") and "did you mean 'water'" in line


def test_invalid_override_values_name_the_set():
    lines = errors_of(VALID, ["time.cfl=1.5", "numerics.shap=gimp", "gravity=[0, down]"])
    assert lines == [
        "x.yaml: --set time.cfl=1.5: expected a number in (0, 1], found 1.5",
        "x.yaml: --set gravity=[0, down]: gravity[1]: expected a finite number, "
        "found 'down' (a string)",
        "x.yaml: --set numerics.shap=gimp: unknown key (did you mean 'shape'?)",
    ]


def test_overrides_on_a_file(tmp_path):
    path = tmp_path / "demo.yaml"
    path.write_text(VALID)
    sc = load_scenario(path, ["phases.water.material.density=900"])
    assert sc.source == str(path)
    assert sc.phases[0].material.density == 900.0


# ----------------------------------------------------------------------------- files and names


def test_missing_file():
    with pytest.raises(ScenarioError) as info:
        load_scenario("no/such/dir/scenario.yaml")
    assert info.value.errors == ["no/such/dir/scenario.yaml: file not found"]


def test_unknown_bare_name_says_it_is_not_shipped():
    with pytest.raises(ScenarioError) as info:
        load_scenario("surely_not_a_shipped_scenario")
    (line,) = info.value.errors
    assert line.startswith(
        "surely_not_a_shipped_scenario: file not found, and no shipped scenario is named"
    )


def test_directory_is_not_a_file(tmp_path):
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path)
    assert "expected a YAML file, found a directory" in str(info.value)


def test_shipped_scenarios_listing():
    dirs = scenario_dirs()
    assert all(isinstance(d, Path) and d.is_dir() for d in dirs)
    listing = list_scenarios()
    assert isinstance(listing, list)
    assert listing == sorted(listing)
    assert all(isinstance(n, str) and isinstance(d, str) for n, d in listing)


def test_render_grid_lines_and_color_range():
    sc = load_scenario_text(VALID)
    assert sc.render.grid_lines is False and sc.render.color_range is None
    sc = load_scenario_text(
        VALID + "render: {color_by: speed, grid_lines: true, color_range: [0, 2.5e1]}\n"
    )
    assert sc.render.grid_lines is True and sc.render.color_range == (0.0, 25.0)
    assert sc.resolved["render"]["color_range"] == [0.0, 25.0]
    sc = load_scenario_text(VALID, overrides=["render.color_range=[-1, 1]"])
    assert sc.render.color_range == (-1.0, 1.0)
    assert errors_of(VALID, ["render.grid_lines=3"]) == [
        "x.yaml: --set render.grid_lines=3: expected true or false, found 3"
    ]
    assert errors_of(VALID, ["render.color_range=[2, 1]"]) == [
        "x.yaml: --set render.color_range=[2, 1]: expected [lo, hi] with lo < hi, found [2, 1]"
    ]
    (line,) = errors_of(VALID, ["render.color_range=5"])
    assert "expected [lo, hi]" in line


# ----------------------------------------------------------------------------- malformed files

BAD_EXPECTED = {
    "emit_end_before_start": "phases[0].emit.end: expected a time >= start (0.4), found 0.2",
    "surcharge_negative_pressure": "phases[0].surcharge.pressure: expected a number >= 0, "
    "found -1.0",
    "pore_pressure_not_bool": "interaction.pore_pressure: expected true or false, found "
    "'sometimes' (a string)",
    "yaml_syntax": "YAML syntax error: expected ',' or '}'",
    "unknown_top_key": "gravty: unknown key (did you mean 'gravity'?)",
    "unknown_nested_key": "numerics.shap: unknown key (did you mean 'shape'?)",
    "string_for_number": "phases[0].material.density: expected a number > 0, "
    "found 'heavy' (a string)",
    "bool_for_number": "time.end: expected a number > 0, found true (a boolean)",
    "cfl_out_of_range": "time.cfl: expected a number in (0, 1], found 1.5",
    "negative_modulus": "phases[0].material.bulk_modulus: expected a number > 0, found -5.0",
    "unknown_model": "phases[0].material.model: expected one of fluid, elastic, elastoplastic, "
    "neo_hookean, found 'plastic'",
    "body_outside_domain": "phases[0].bodies[0]: expected a body inside the domain "
    "[0, 2] x [0, 1], found bounds [0, 2.5] x [0, 0.5]",
    "non_square_cells": "domain.cells: expected square cells",
    "duplicate_phase_names": "phases[1].name: expected a phase name not used before, found 'water'",
    "missing_required_key": "time.end: expected a number > 0, found no value "
    "(required key missing)",
    "fluid_with_shear_modulus": "phases[0].material.shear_modulus: not a parameter of "
    "model 'fluid'",
    "bad_velocity_expression": "phases[0].bodies[0].velocity[0]: expected a number or an "
    "expression in x and y, found 'sin(q * x)'",
    "empty_phases": "phases: expected a non-empty list of phases, found [] (an empty list)",
    "duplicate_mapping_key": "time.end: duplicate key",
    "unknown_metric": "metrics.fre_fall: unknown observer (did you mean 'free_fall'?)",
    "metric_unknown_phase": "metrics.free_fall.phase: expected the name of a phase (water), "
    "found 'sand'",
    "elastoplastic_no_strength": "phases[0].material: expected some strength",
    "porosity_without_conductivity": "interaction: expected hydraulic_conductivity and "
    "porosity together",
    "degenerate_polygon": "phases[0].bodies[0].vertices: expected a polygon with nonzero area",
    "key_of_other_shape": "phases[0].bodies[0].max: unknown key for shape 'circle'",
    "render_color_range_reversed": "render.color_range: expected [lo, hi] with lo < hi, "
    "found [20000, 0]",
    "unknown_boundary_kind": "boundaries.left: expected one of slip, no_slip, open, found 'sticky'",
    "top_level_list": "expected a mapping of scenario keys at the top level",
    "pair_unknown_phase": "interaction.pairs[0].phases[1]: expected the name of a phase "
    "(water), found 'sand'",
    "pair_drag_and_conductivity": "interaction.pairs[0]: expected drag, or "
    "hydraulic_conductivity and porosity (not both), found drag "
    "together with hydraulic_conductivity and porosity",
    "phase_porosity_out_of_range": "phases[0].porosity: expected a number in [0, 1), found 1.0",
    "phase_particles_per_cell_out_of_range": "phases[0].particles_per_cell: expected an "
    "integer from 1 to 8, found 0",
    "drag_relaxation_same_phase": "metrics.drag_relaxation.beta: expected a phase other than "
    "alpha ('water'), found 'water'",
    "geostatic_unknown_phase": "initial.geostatic.phases[0]: expected the name of a phase "
    "(water), found 'sand'",
    "geostatic_misspelled_key": "initial.geostatic.dampng: unknown key (did you mean 'damping'?)",
    "geostatic_ramp_past_duration": "initial.geostatic.ramp: expected a time <= duration (1), "
    "found 2",
    "boundary_unknown_phase": "boundaries.bottom.watr: expected the name of a phase (water), "
    "found 'watr' (a string) (did you mean 'water'?)",
    "boundary_open_per_phase": "boundaries.right.water: expected slip or no_slip, found 'open' "
    "(an open side is open to every phase: write right: open)",
    "porosity_mismatch": "interaction.porosity: expected 0.4, the porosity of phase 'stone' "
    "(phases[1].porosity), found 0.25",
    "apic_on_linear_hats": "numerics.transfer: apic needs shape quadratic or gimp (it "
    "collapses particles on linear hats); with linear use flip",
}


def test_every_bad_file_has_an_expectation():
    assert {p.stem for p in BAD_DIR.glob("*.yaml")} == set(BAD_EXPECTED)
    assert len(BAD_EXPECTED) >= 14


def test_bad_files_start_from_a_valid_document():
    load_scenario_text(VALID)


@pytest.mark.parametrize("stem", sorted(BAD_EXPECTED))
def test_bad_scenario(stem):
    path = BAD_DIR / f"{stem}.yaml"
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    lines = info.value.errors
    assert len(lines) == 1, lines  # each file holds one mistake
    for line in lines:
        assert line.startswith(str(path)), line
        assert "Traceback" not in line and "\n" not in line
    assert BAD_EXPECTED[stem] in lines[0]


def test_shipped_lookup_by_name(tmp_path, monkeypatch):
    import sandbox.scenario as scenario_module

    (tmp_path / "dam_break.yaml").write_text(
        VALID.replace("name: bad_example", "name: dam_break\ndescription: Water column.")
    )
    (tmp_path / "broken.yaml").write_text(VALID.replace("end: 0.5", "end: 0"))
    monkeypatch.setattr(scenario_module, "scenario_dirs", lambda: [tmp_path])
    assert load_scenario("dam_break").name == "dam_break"
    listing = list_scenarios()
    assert [name for name, _ in listing] == ["broken", "dam_break"]
    assert listing[1][1] == "Water column."
    assert listing[0][1].startswith("(invalid: ") and "time.end" in listing[0][1]
    with pytest.raises(ScenarioError) as info:
        load_scenario("dam_brake")
    assert "did you mean 'dam_break'?" in str(info.value)


def test_geostatic_start_reads_with_its_defaults_and_can_be_switched_off():
    from sandbox.model import Geostatic

    sc = load_scenario_text(VALID, "x.yaml", ["initial.geostatic={phases: [water], duration: 2}"])
    assert sc.initial.geostatic == Geostatic(
        phases=("water",), duration=2.0, damping=10.0, ramp=0.0, speed=0.0
    )
    assert load_scenario_text(VALID, "x.yaml").initial.geostatic is None
    dam = load_scenario("earth_dam")
    assert dam.initial.geostatic == Geostatic(("soil",), 2.0, 5.0, 0.5, 0.0)
    assert load_scenario("earth_dam", ["initial.geostatic=null"]).initial.geostatic is None
    (line,) = errors_of(VALID, ["initial.geostatic={phases: [], duration: 1}"])
    assert "initial.geostatic.phases: expected a non-empty list of phase names" in line

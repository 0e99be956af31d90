"""The material laws' registry (sandbox/methods/materials/): every layer reads a law's name,
parameters, checks, colours and compile-time effects from its one entry (no Taichi needed)."""

from __future__ import annotations

import dataclasses

import pytest

from sandbox import model, snapshots
from sandbox.methods import materials as laws
from sandbox.scenario import ScenarioError, load_scenario_text

SCENE = """\
name: one_material
domain: {{size: [1.0, 1.0], cells: [8, 8]}}
time: {{end: 0.1}}
phases:
  - name: body
    material: {material}
    bodies: [{{shape: box, min: [0.2, 0.2], max: [0.6, 0.6]}}]
"""
# a value of each kind that the kind accepts, and one it refuses
GOOD = {"positive": 2.0e5, "nonnegative": 0.0, "bool": False, "angle": 30.0}
BAD = {"positive": 0.0, "nonnegative": -1.0, "bool": 3, "angle": 90.0}


def _flow(d: dict) -> str:
    return (
        "{"
        + ", ".join(f"{k}: {str(v).lower() if isinstance(v, bool) else v}" for k, v in d.items())
        + "}"
    )


def _material(law: laws.Law, **over) -> dict:
    """A material of `law` with its required parameters (and those given) set."""
    out = {"model": law.name, "density": 1000.0, "bulk_modulus": 1.0e6}
    for p in law.parameters:
        if p.default == laws.REQUIRED:
            out[p.name] = GOOD[p.kind] if p.kind != "nonnegative" else 1.0e5
    if law.check is not None and law.check({**{p.name: p.default for p in law.parameters}, **out}):
        out["cohesion"] = 1.0e3  # the laws' own rules (elastoplastic: some strength)
    out.update(over)
    return out


def _load(material: dict):
    return load_scenario_text(SCENE.format(material=_flow(material)), "m.yaml")


def test_the_loader_offers_exactly_the_registered_laws():
    assert model.MODELS == laws.names() == laws.SHIPPED
    errors = None
    with pytest.raises(ScenarioError) as info:
        _load({"model": "rubber", "density": 1.0, "bulk_modulus": 1.0})
    errors = info.value.errors
    assert len(errors) == 1 and "phases[0].material.model" in errors[0]
    assert all(name in errors[0] for name in laws.names())


@pytest.mark.parametrize("name", laws.SHIPPED)
def test_each_law_takes_its_parameters_with_their_defaults_and_checks(name):
    """A law's material loads with its required parameters; every parameter it declares
    reaches the scene's Material (the defaults where not given); each is checked by its kind;
    and another law's parameter is refused, naming the model."""
    law = laws.get(name)
    fields = {f.name for f in dataclasses.fields(model.Material)}
    assert {p.name for p in laws.COMMON + law.parameters} <= fields
    mat = _load(_material(law)).phases[0].material
    assert mat.model == name
    for p in law.parameters:
        if p.default != laws.REQUIRED and p.name != "cohesion":
            assert getattr(mat, p.name) == p.default, p.name
        with pytest.raises(ScenarioError) as info:
            _load(_material(law, **{p.name: BAD[p.kind]}))
        assert any(f"material.{p.name}" in e for e in info.value.errors), info.value.errors
    own = {p.name for p in law.parameters}
    foreign = sorted({p.name for o in laws.SHIPPED for p in laws.get(o).parameters} - own)
    for key in foreign:
        with pytest.raises(ScenarioError) as info:
            _load(_material(law, **{key: 1.0}))
        assert any(f"model {name!r}" in e and key in e for e in info.value.errors)


def test_a_laws_own_rules_are_the_loaders():
    """elastoplastic declares its cross-parameter rules (methods/materials/elastoplastic.py):
    the loader reports each at its key, and one that holds passes."""
    law = laws.get("elastoplastic")
    assert law.check({"friction_angle": 30.0, "cohesion": 0.0, "dilatancy_angle": 10.0}) == []
    with pytest.raises(ScenarioError) as info:
        _load(_material(law, friction_angle=20.0, dilatancy_angle=25.0))
    assert any(
        "material.dilatancy_angle" in e and "friction_angle = 20" in e for e in info.value.errors
    )
    with pytest.raises(ScenarioError) as info:
        _load(_material(law, friction_angle=0.0, cohesion=0.0))
    assert any("expected some strength" in e for e in info.value.errors)


def test_the_renderer_and_the_engine_read_the_laws_entries():
    """Phase colours come from each law's palette (neo_hookean's is the elastic one); the
    fluid laws are the ones the engine treats as fluids; a law's effects are what it compiles."""
    for name in laws.names():
        assert snapshots.phase_colors([name, name]) == list(laws.get(name).palette[:2])
    assert [n for n in laws.names() if laws.get(n).fluid] == ["fluid"]
    assert laws.compiles("elastoplastic", "return_mapping")
    assert laws.compiles("neo_hookean", "deformation_gradient")
    assert not any(laws.compiles(n, "return_mapping") for n in ("fluid", "elastic", "neo_hookean"))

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


# ------------------------------------------------------- a new law: one file, one registry line
# the new law's file, as one would write it under sandbox/methods/materials/ (here the test
# writes it to a folder of its own): J2 plasticity with a yield stress of its own, a parameter
# no shipped law has, and its Taichi stress, the radial return to sqrt(J2) = yield_stress
VON_MISES = """\
from types import SimpleNamespace

from sandbox.methods.materials import Law, Param


def taichi(fp):
    import taichi as ti

    @ti.func
    def stress(sim: ti.template(), p, ph, tau, p_el, e_el):
        sqj2 = ti.sqrt(0.5 * (tau * tau).sum())
        ty = sim.mat_yield[ph]
        if sqj2 > ty:
            sim.xi[p] += (sqj2 - ty) / (sim.mat_G[ph] * ti.sqrt(3.0))
            tau = tau * (ty / sqj2)
        return tau, p_el

    return SimpleNamespace(update=None, stress=stress)


LAW = Law(
    "von_mises",
    "J2 plasticity with a yield stress",
    parameters=(Param("shear_modulus", "positive"), Param("yield_stress", "positive")),
    palette=((10, 20, 30), (40, 50, 60)),
    coefficients=("yield",),
    values=lambda m: {"yield": m.param("yield_stress")},
    taichi=taichi,
)
"""


@pytest.fixture
def von_mises(monkeypatch, tmp_path):
    """The new law's file loaded and registered (its one registry line), for this test only."""
    import importlib.util

    path = tmp_path / "von_mises.py"
    path.write_text(VON_MISES)
    spec = importlib.util.spec_from_file_location("von_mises_law", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(laws, "_REGISTRY", dict(laws._REGISTRY))
    laws.register(module.LAW)
    return laws.get("von_mises")


def test_a_registered_law_is_the_loaders_and_the_renderers(von_mises):
    """The loader takes the new law with its own parameter (into Material.params), checks it by
    its kind and refuses another law's; its phases take its colours; a shipped name stays."""
    mat = (
        _load(
            {
                "model": "von_mises",
                "density": 1000,
                "bulk_modulus": 1e6,
                "shear_modulus": 3e5,
                "yield_stress": 500.0,
            }
        )
        .phases[0]
        .material
    )
    assert mat.model == "von_mises" and mat.param("yield_stress") == 500.0
    assert mat.param("shear_modulus") == 3e5
    for bad, says in (
        ({"yield_stress": -1.0}, "material.yield_stress"),
        ({"cohesion": 1.0}, "cohesion"),
    ):
        with pytest.raises(ScenarioError) as info:
            _load(
                {
                    "model": "von_mises",
                    "density": 1000,
                    "bulk_modulus": 1e6,
                    "shear_modulus": 3e5,
                    "yield_stress": 500.0,
                    **bad,
                }
            )
        assert any(says in e for e in info.value.errors), info.value.errors
    assert snapshots.phase_colors(["von_mises"]) == [(10, 20, 30)]
    with pytest.raises(ValueError, match="shipped"):
        laws.register(dataclasses.replace(von_mises, name="fluid"))


def _max_sqrt_j2(sim) -> float:
    """The largest sqrt(J2) over the particles, from their in-plane stress and pressure (the
    deviator's zz part is minus the sum of its in-plane diagonal)."""
    import numpy as np

    d = sim.particles("body", fields=("stress", "pressure"))
    s, p = d["stress"], d["pressure"]
    txx, tyy, txy = s[:, 0, 0] + p, s[:, 1, 1] + p, s[:, 0, 1]
    tzz = -(txx + tyy)
    return float(np.sqrt(0.5 * (txx**2 + tyy**2 + tzz**2 + 2 * txy**2)).max())


@pytest.mark.verification
def test_a_registered_law_runs_in_the_engine_as_its_file_says(von_mises):
    """The engine compiles the new law's stress with nothing else changed: a block loaded by
    its weight on a no-slip floor stays within its yield stress (sqrt(J2) <= 500 Pa), where the
    same block elastic goes past it (1,680 Pa at t = 0.3; rho g H / sqrt(3) = 2,300 Pa at its
    base, statically), so the check can fail; and its particles have yielded (the law's
    equivalent plastic strain, 0.048 at most)."""
    from sandbox.engine import Simulation

    scene = (
        SCENE.replace("time: {{end: 0.1}}", "time: {{end: 0.3}}\ngravity: [0, -9.81]")
        .replace("min: [0.2, 0.2], max: [0.6, 0.6]", "min: [0.2, 0.0], max: [0.8, 0.4]")
        .replace("phases:", "boundaries: {{bottom: no_slip}}\nphases:")
    )
    peaks = {}
    for model_ in ("von_mises", "elastic"):
        material = {"model": model_, "density": 1000, "bulk_modulus": 1e6, "shear_modulus": 3e5}
        if model_ == "von_mises":
            material["yield_stress"] = 500.0
        scn = load_scenario_text(scene.format(material=_flow(material)), "m.yaml")
        sim = Simulation(scn)
        assert f"material:{model_}" in sim.compiled_effects
        sim.advance(until=0.3)
        peaks[model_] = _max_sqrt_j2(sim)
        yielded = sim.particles("body", fields=("plastic_strain",))["plastic_strain"].max()
        assert bool(yielded > 0.01) is (model_ == "von_mises"), (model_, yielded)
    assert peaks["von_mises"] <= 500.0 * (1 + 1e-9), peaks
    assert peaks["elastic"] > 2 * 500.0, peaks

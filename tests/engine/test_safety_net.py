"""The engine's safety net (tests/engine/safety_net.py): moments of x and v per phase after 40
steps, over a covering design of scheme x anti-locking x shape x update x transfer x pore model x
material, against the moments recorded in tests/engine/safety_net.json before the engine's code
moved. Every case in the verification tier; one in the fast tier."""

import itertools

import pytest

from tests.engine import safety_net as net

REF = net.load()
CASES = {net.case_id(e["case"]): e for e in REF["cases"]}
# one case, on linear hats (cheap to compile), with every multiphase stage (a particle-based
# scheme, the pore pressure, anti-locking per phase); test_user_scheme.py runs the net's
# svf_node case through a learner's file, the node-based exchange. Each case is a compile of
# several seconds: the rest wait for the verification tier
FAST = ("bangbang_particle-auto-linear-usl-pic-pore-elastic",)


def test_reference_is_the_covering_design_of_the_factors():
    """The recorded cases are the ones safety_net.covering makes of FACTORS, recorded with this
    STEPS and DT, and every allowed pair of values of any two factors is in one of them."""
    assert REF["steps"] == net.STEPS and REF["dt"] == net.DT
    assert REF["factors"] == {k: list(v) for k, v in net.FACTORS.items()}
    assert [e["case"] for e in REF["cases"]] == net.covering(net.FACTORS)
    names = list(net.FACTORS)
    for f, g in itertools.combinations(names, 2):
        for a, b in itertools.product(net.FACTORS[f], net.FACTORS[g]):
            if ((f, a), (g, b)) in net.EXCLUDED:
                continue
            assert any(e["case"][f] == a and e["case"][g] == b for e in REF["cases"]), (f, a, g, b)


def test_deviation_fails_beyond_the_tolerance():
    """The comparison itself: a change of 10 RTOL in one moment fails, one of RTOL / 10 passes."""
    ref = REF["cases"][0]["moments"]
    name = next(iter(ref))
    for factor, passes in ((1 + 10 * net.RTOL, False), (1 + 0.1 * net.RTOL, True)):
        got = {k: list(v) for k, v in ref.items()}
        got[name][0] *= factor
        assert (net.deviation(got, ref) <= 1) is passes


def _check(cid):
    entry = CASES[cid]
    got = net.moments(entry["case"])
    assert net.deviation(got, entry["moments"]) <= 1, (cid, got)


@pytest.mark.parametrize("cid", FAST)
def test_moments_match_the_reference(cid):
    _check(cid)


@pytest.mark.verification
@pytest.mark.parametrize("cid", [c for c in CASES if c not in FAST])
def test_moments_match_the_reference_every_case(cid):
    _check(cid)

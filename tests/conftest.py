import copy
import os

import pytest

# Under pytest-xdist (`-n auto`, pyproject.toml) each worker is a process of its own with its
# own Taichi thread pool: give each its share of the cores, so that the workers (and the
# `sandbox` commands they start, which inherit it) do not oversubscribe the machine.
if os.environ.get("PYTEST_XDIST_WORKER") and "SANDBOX_THREADS" not in os.environ:
    _workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    os.environ["SANDBOX_THREADS"] = str(max(1, (os.cpu_count() or 1) // max(1, _workers)))

# The suite is compile-bound (most tests build a scene variant and take a few steps): Taichi's
# opt_level 0 compiles a scene's step kernel in half the time or less (filter_stone 3.3 s of
# CPU against 10.4 s) and steps about 20% slower; the runs a user makes, and the bench, keep
# Taichi's default. The sandbox commands the tests start inherit it.
os.environ.setdefault("SANDBOX_OPT_LEVEL", "0")

from sandbox.scenario import scenario_from_dict

BASE = {
    "name": "t",
    "domain": {"size": [1.0, 1.0], "cells": [16, 16]},
    "time": {"end": 0.05, "output_every": 0.01},
    "gravity": [0.0, -9.81],
    "numerics": {"shape": "linear", "particles_per_cell": 2},
    "phases": [
        {
            "name": "block",
            "material": {
                "model": "elastic",
                "density": 1000.0,
                "bulk_modulus": 1.0e6,
                "shear_modulus": 1.0e6,
            },
            "bodies": [{"shape": "box", "min": [0.375, 0.5], "max": [0.625, 0.75]}],
        }
    ],
}


def merge(base: dict, changes: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in changes.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


@pytest.fixture
def make_scenario():
    """A small scene from the base dict with nested changes merged in."""

    def make(**changes):
        return scenario_from_dict(merge(BASE, changes))

    return make


# --- the verify registry's targets ------------------------------------------------------------
# A guarding test whose entry's record misses a target is a strict expected failure naming that
# target: it must raise TargetMissed (an unexpected pass, a target now met, fails until the
# record is written again; any other exception fails as usual). The test notes each miss
# (tests/verify/verified.py) and the hook below raises them once the test body has passed, so
# every other check of the test has run first.
def pytest_collection_modifyitems(config, items):
    from sandbox.verify import TargetMissed
    from tests.verify.verified import expected_misses

    misses = expected_misses()
    for item in items:
        lines = misses.get(item.nodeid)
        if lines:
            item.add_marker(
                pytest.mark.xfail(
                    strict=True, raises=TargetMissed, reason="target missed: " + "; ".join(lines)
                )
            )


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    from sandbox.verify import TargetMissed
    from tests.verify import verified

    verified.MISSED.clear()
    verified.CURRENT[:] = [item.nodeid]
    try:
        result = yield
    finally:
        verified.CURRENT.clear()
    if verified.MISSED:
        lines = list(verified.MISSED)
        verified.MISSED.clear()
        raise TargetMissed("\n".join(lines))
    return result

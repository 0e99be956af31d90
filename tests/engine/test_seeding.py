"""seeding.py: particles seeded deterministically, jitter within its cell, the body's volume,
a phase at its own density."""

import math

import numpy as np
import pytest

from sandbox.engine.seeding import seed_phase


def test_seeding_is_deterministic_and_jitter_stays_in_its_cell(make_scenario):
    scn = make_scenario(numerics={"particles_per_cell": 3, "seed_jitter": 0.3, "seed": 7})
    a, b = seed_phase(scn, 0), seed_phase(scn, 0)
    assert np.array_equal(a.x, b.x)
    dp = scn.domain.h / 3
    assert len(a.x) == round(0.25 / dp) * round(0.25 / dp)
    assert np.abs(a.x - a.lattice).max() <= 0.3 * dp + 1e-15
    assert np.abs(a.x - a.lattice).max() > 0.1 * dp
    other = seed_phase(
        make_scenario(numerics={"particles_per_cell": 3, "seed_jitter": 0.3, "seed": 8}), 0
    )
    assert not np.array_equal(a.x, other.x)
    assert np.array_equal(seed_phase(make_scenario(), 0).x, seed_phase(make_scenario(), 0).lattice)


@pytest.mark.parametrize(
    "body,area",
    [
        ({"shape": "circle", "center": [0.5, 0.5], "radius": 0.3}, math.pi * 0.09),
        ({"shape": "polygon", "vertices": [[0.1, 0.1], [0.9, 0.1], [0.5, 0.8]]}, 0.5 * 0.8 * 0.7),
    ],
)
def test_seeded_volume_matches_the_body(make_scenario, body, area):
    scn = make_scenario(
        domain={"size": [1.0, 1.0], "cells": [64, 64]},
        phases=[
            {
                "name": "p",
                "material": {"model": "fluid", "density": 1.0, "bulk_modulus": 1.0},
                "bodies": [body],
            }
        ],
    )
    s = seed_phase(scn, 0)
    assert s.volume.sum() == pytest.approx(area, rel=0.01)


def test_a_phase_seeded_at_its_own_density(make_scenario):
    """phases[].particles_per_cell: that phase's lattice is h / 4 (16 particles a cell, each
    V0 = d_p^2, the same volume and mass in all), the other phase keeps numerics' 2 x 2."""
    two = make_scenario(
        phases=[
            {
                "name": "a",
                "material": {"model": "fluid", "density": 1.0, "bulk_modulus": 1.0},
                "bodies": [{"shape": "box", "min": [0.0, 0.0], "max": [0.25, 0.25]}],
            },
            {
                "name": "b",
                "particles_per_cell": 4,
                "material": {"model": "fluid", "density": 1.0, "bulk_modulus": 1.0},
                "bodies": [{"shape": "box", "min": [0.5, 0.5], "max": [0.75, 0.75]}],
            },
        ]
    )
    a, b = seed_phase(two, 0), seed_phase(two, 1)
    assert len(a.x) == 4 * 4 * 4 and len(b.x) == 16 * 4 * 4  # a 4 x 4-cell box each
    assert a.volume.sum() == pytest.approx(b.volume.sum(), rel=1e-12)
    assert np.allclose(np.unique(b.x[:, 0]) % (1 / 64), 1 / 128)  # d_p = h / 4, centred

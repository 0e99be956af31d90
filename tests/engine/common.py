"""What the engine's tests share (from the one test_engine.py they were split out of): g, the
base scene's block as a phase, and a fluid block leaving through an open side."""

from tests.conftest import BASE

G = 9.81


def leaving_block(make_scenario):
    """A fluid block moving out through an open right side."""
    return make_scenario(
        gravity=[0.0, 0.0],
        boundaries={"right": "open"},
        time={"end": 0.1, "output_every": 0.01},
        phases=[
            {
                "name": "block",
                "material": {"model": "fluid", "density": 1000.0, "bulk_modulus": 1e5},
                "bodies": [
                    {"shape": "box", "min": [0.6, 0.4], "max": [0.95, 0.6], "velocity": [2.0, 0.5]}
                ],
            }
        ],
    )


# the base scene's one phase (tests/conftest.py), for scenes that add another beside it
BASE_BLOCK = BASE["phases"][0]

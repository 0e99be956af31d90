"""What the engine's tests share (from the one test_engine.py they were split out of): g, the
base scene's block as a phase, and a fluid block leaving through an open side."""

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


BASE_BLOCK = {
    "name": "block",
    "material": {
        "model": "elastic",
        "density": 1000.0,
        "bulk_modulus": 1.0e6,
        "shear_modulus": 1.0e6,
    },
    "bodies": [{"shape": "box", "min": [0.375, 0.5], "max": [0.625, 0.75]}],
}

"""stability.py: the time step names its limit; too large a forced step stops with where it
broke and what to try."""

import math

import pytest

from sandbox.engine import Simulation, SimulationUnstable


def test_time_step_reports_its_limit(make_scenario):
    sim = Simulation(make_scenario())
    assert sim.choose_dt().limit == "cfl"
    c = math.sqrt((1e6 + 4e6 / 3) / 1000.0)
    assert sim.choose_dt().dt == pytest.approx(0.3 * scn_h(sim) / c, rel=1e-9)
    visc = make_scenario(
        phases=[
            {
                "name": "honey",
                "material": {
                    "model": "fluid",
                    "density": 1000.0,
                    "bulk_modulus": 1e4,
                    "viscosity": 1e4,
                },
                "bodies": [{"shape": "box", "min": [0.2, 0.2], "max": [0.8, 0.6]}],
            }
        ]
    )
    assert Simulation(visc).choose_dt().limit == "viscous"
    assert Simulation(make_scenario(time={"dt": 1e-5})).choose_dt().limit == "fixed"


def scn_h(sim):
    return sim.h


def test_too_large_a_forced_step_stops_with_where_and_what_to_try(make_scenario):
    sim = Simulation(make_scenario(time={"dt": 0.01, "end": 1.0}))
    with pytest.raises(SimulationUnstable) as exc:
        sim.advance(until=1.0)
    msg = str(exc.value)
    assert "phase 'block'" in msg and "step" in msg and "t = " in msg and "time.dt <=" in msg
    assert exc.value.stable_dt < 0.01

"""The engine's safety net, in the manner of Taichi's own test_mpm88: a small
two-phase scene is stepped a fixed number of steps and the moments of each phase's particle
positions and velocities are compared with ones recorded on a known-good engine.

The cases form a covering design over the options a learner switches (every pair of values
of any two factors appears in some case, not the full product): drag scheme x anti-locking x
shape x update x transfer x pore model x the solid's material. The reference lives beside
this file in safety_net.json; re-record it deliberately, on an engine whose behaviour is
meant to change, with

    python tests/engine/safety_net.py --record

and say why in the commit. `python tests/engine/safety_net.py --scatter` reruns every case and
prints the largest deviation from the reference (run it under several SANDBOX_THREADS to measure
the run-to-run scatter that threaded float atomics give); `--scatter EPS` steps with
dt (1 + EPS), EPS about 1e-15, to show how far a round-off change carries in 40 steps.
"""

from __future__ import annotations

import copy
import itertools
import json
import os
import sys
from pathlib import Path

import numpy as np

REFERENCE = Path(__file__).with_name("safety_net.json")
STEPS = 40
DT = 1.0e-3
ORDERS = (1, 2, 3)  # the moments E[q^k] of each coordinate of x and v
# |a - b| <= RTOL * |ref| + ATOL, x in units of the box and v of sqrt(g L). Measured on the
# engine the reference was recorded on (2 cores): SANDBOX_THREADS = 1, 2 and 4 give the same
# moments to the bit (on the CPU the particle scatters run serialised, docs/model.md
# "Performance"); dt (1 + 1e-15), a round-off sized change, moves them by at most 1.4e-16
# (3.6e-14 relative) in 40 steps (`--scatter 1e-15`, every fourth case). The tolerance sits
# four orders above that, for reordered sums (a GPU's atomics, a refactored expression), and
# far below any change of behaviour.
RTOL = 1e-10
ATOL = 1e-12

FACTORS: dict[str, tuple[str, ...]] = {
    "scheme": (
        "none",
        "bangbang_node",
        "bangbang_particle",
        "svf_node",
        "svf_particle",
        "svf_capped",
    ),
    "anti_locking": ("none", "auto", "cell_average", "jbar", "smoothed", "bbar"),
    "shape": ("linear", "gimp", "quadratic"),
    "update": ("usl", "musl"),
    "transfer": ("pic", "flip", "apic"),
    # naive: a porous skeleton, each phase its own continuity; pore: the water in its pores
    # shares the pore pressure; solid: no porosity at all
    "pore": ("solid", "naive", "pore"),
    "material": ("elastic", "elastoplastic", "neo_hookean"),
}

# pairs the loader rejects (numerics: apic collapses particles on linear hats)
EXCLUDED = {(("shape", "linear"), ("transfer", "apic"))}

SIZE = 0.5
G = 9.81
BASE = {
    "name": "safety_net",
    "domain": {"size": [SIZE, SIZE], "cells": [8, 8]},
    "time": {"end": STEPS * DT, "dt": DT, "output_every": STEPS * DT},
    "gravity": [0.0, -G],
    "numerics": {"particles_per_cell": 2, "flip_ratio": 0.95},
    "boundaries": {"left": "slip", "right": "no_slip", "bottom": "no_slip", "top": "open"},
    "phases": [
        {
            "name": "soil",
            "material": {"density": 2000.0, "bulk_modulus": 2.0e5, "shear_modulus": 1.0e5},
            "bodies": [
                {
                    "shape": "box",
                    "min": [0.0, 0.0],
                    "max": [0.5, 0.25],
                    "velocity": ["0.2*sin(6.2832*y)", "-0.1*x"],
                }
            ],
        },
        {
            "name": "water",
            "material": {
                "model": "fluid",
                "density": 1000.0,
                "bulk_modulus": 1.0e5,
                "viscosity": 0.01,
            },
            "bodies": [
                {
                    "shape": "box",
                    "min": [0.0, 0.28125],
                    "max": [0.375, 0.40625],
                    "velocity": [0.3, -0.2],
                }
            ],
        },
    ],
    "interaction": {"drag": 2.0e4},
}
MATERIALS = {
    "elastic": {"model": "elastic"},
    "elastoplastic": {"model": "elastoplastic", "friction_angle": 30.0, "cohesion": 50.0},
    "neo_hookean": {"model": "neo_hookean"},
}


def covering(factors: dict[str, tuple[str, ...]]) -> list[dict[str, str]]:
    """A strength-2 covering array, greedily: each row the one of the full product that covers
    most pairs not yet covered (the first such in product order: deterministic). Rows with an
    EXCLUDED pair are left out, and so are those pairs."""
    names = list(factors)
    todo = {
        ((f, a), (g, b))
        for f, g in itertools.combinations(names, 2)
        for a in factors[f]
        for b in factors[g]
    } - EXCLUDED
    product = [
        row
        for row in itertools.product(*(factors[f] for f in names))
        if not EXCLUDED & set(itertools.combinations(zip(names, row), 2))
    ]
    rows = []
    while todo:
        best, gain = None, -1
        for row in product:
            pairs = itertools.combinations(zip(names, row), 2)
            n = sum(p in todo for p in pairs)
            if n > gain:
                best, gain = row, n
        todo -= set(itertools.combinations(zip(names, best), 2))
        rows.append(dict(zip(names, best)))
    return rows


def case_id(case: dict[str, str]) -> str:
    return "-".join(case[f] for f in FACTORS)


def scene(case: dict[str, str]) -> dict:
    d = copy.deepcopy(BASE)
    d["numerics"].update(shape=case["shape"], update=case["update"], transfer=case["transfer"])
    d["phases"][0]["material"].update(MATERIALS[case["material"]])
    if case["pore"] != "solid":
        d["phases"][0]["porosity"] = 0.4
    if case["pore"] == "pore":  # the water fills the skeleton's pores and stands above
        d["phases"][1]["bodies"][0]["min"] = [0.0, 0.0]
    d["interaction"].update(scheme=case["scheme"], pore_pressure=case["pore"] == "pore")
    d["anti_locking"] = False if case["anti_locking"] == "none" else case["anti_locking"]
    return d


def moments(case: dict[str, str], dt_scale: float = 1.0) -> dict[str, list[float]]:
    """Per phase: E[q^k] for q in (x, y, vx, vy), k in ORDERS, after STEPS steps of DT (times
    dt_scale: a round-off sized change shows how far round-off carries)."""
    from sandbox.engine import Simulation
    from sandbox.scenario import scenario_from_dict

    sim = Simulation(scenario_from_dict(scene(case)))
    for _ in range(STEPS):
        sim.step(DT * dt_scale)
    out = {}
    for name in sim.phase_names:
        p = sim.particles(name, fields=("x", "v"))
        q = np.hstack([p["x"] / SIZE, p["v"] / np.sqrt(G * SIZE)])
        out[name] = [float(v) for k in ORDERS for v in np.mean(q**k, axis=0)]
    return out


def deviation(got: dict[str, list[float]], ref: dict[str, list[float]]) -> float:
    """The largest |got - ref| / (RTOL |ref| + ATOL): at most 1 passes."""
    worst = 0.0
    for name, r in ref.items():
        g = np.asarray(got[name])
        r = np.asarray(r)
        worst = max(worst, float(np.max(np.abs(g - r) / (RTOL * np.abs(r) + ATOL))))
    return worst


def load() -> dict:
    return json.loads(REFERENCE.read_text())


def main(argv: list[str]) -> int:
    if argv == ["--record"]:
        cases = covering(FACTORS)
        data = {
            "steps": STEPS,
            "dt": DT,
            "orders": list(ORDERS),
            "factors": FACTORS,
            "cases": [{"case": c, "moments": moments(c)} for c in cases],
        }
        tmp = REFERENCE.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(data, indent=1) + "\n")
        os.replace(tmp, REFERENCE)
        print(f"{REFERENCE.name}: {len(cases)} cases recorded")
        return 0
    if argv[:1] == ["--scatter"] and len(argv) <= 2:
        ref = load()["cases"]
        scale = 1.0 + float(argv[1]) if len(argv) == 2 else 1.0
        worst = {}
        for entry in ref:
            got = moments(entry["case"], scale)
            for name, r in entry["moments"].items():
                d = np.abs(np.asarray(got[name]) - np.asarray(r))
                rel = d / np.maximum(np.abs(r), 1e-300)
                worst[case_id(entry["case"]) + ":" + name] = (float(d.max()), float(rel.max()))
        a = max(v[0] for v in worst.values())
        r = max(v[1] for v in worst.values())
        print(
            f"threads {os.environ.get('SANDBOX_THREADS', 'all')}, dt x {scale!r}: largest "
            f"|d| {a:.3e}, largest |d|/|ref| {r:.3e} over {len(ref)} cases"
        )
        return 0
    print("usage: python tests/engine/safety_net.py --record | --scatter [EPS]", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    sys.exit(main(sys.argv[1:]))

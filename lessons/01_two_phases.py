"""Lesson 1: two phases, one space.

In multiphase MPM every phase is its own MPM body, with its own particles and its own velocity
field on one shared grid (docs/theory/two-phase-mpm.md#each-phase-is-its-own-body): with no
interaction the phases are parallel analyses that do not see each other. The scene: drag_relaxation,
a disk of phase alpha across a strip of phase beta, moving against each other;
interaction.scheme=none beside svf_node, and the disk run alone. Measured: each phase's momentum,
the disk's velocity alone and in company.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

if __name__ == "__main__":  # run as a script from a checkout: use the sandbox beside lessons/
    _root = Path(__file__).resolve().parents[1]
    if (_root / "sandbox" / "lesson.py").is_file() and str(_root) not in sys.path:
        sys.path.insert(0, str(_root))

import numpy as np  # noqa: E402

from sandbox.lesson import (  # noqa: E402
    Extension,
    Finding,
    Lesson,
    Observation,
    main,
    momentum,
    num,
    pct,
    relative_speed,
    velocity,
)

TOL = 1e-9  # relative: below this a change is round-off


def _drift(p, scale=None) -> float:
    """The largest change of a momentum series over `scale` (default: its initial size)."""
    p0 = np.linalg.norm(p[0]) if scale is None else scale
    return float(np.max(np.linalg.norm(p - p[0], axis=1)) / p0) if p0 > 0 else float("nan")


class TwoPhases(Lesson):
    number = 1
    name = "two_phases"
    title = "Two phases, one space"
    goal = (
        "See that each phase is its own MPM body on a shared grid: with no interaction, two "
        "phases in one space are two parallel analyses that pass through each other."
    )
    question = (
        "A disk of phase alpha moves right at 0.5 m/s into a strip of phase beta that "
        "moves left. No interaction is switched on (interaction.scheme=none). What "
        "happens when they meet?"
    )
    choices = {
        "a": "the disk bounces off the strip, as two solid bodies would",
        "b": "the disk slows down and drags the strip along",
        "c": "the disk passes through the strip as if it were not there",
    }
    explanation = """
        Each phase has its own particles and its own nodal mass, momentum and velocity on the
        grid they share; the grid carries one velocity field per phase, not one for all. So a
        phase only feels its own stress and the external forces, and two phases in one space do
        not collide: they occupy the same space at once, as water and soil grains do, each with
        its own volume fraction. What couples them is an interaction term added at the nodes,
        equal and opposite on the two phases: here drag, mu (v_beta - v_alpha) per unit of
        shared volume (lesson 2). With scheme none that term is zero and the two-phase run is
        exactly two single-phase runs side by side; with svf_node drag passes momentum from
        the disk to the strip while the total stays the same.

        Two bodies of one phase, on the other hand, share one velocity field and do collide
        (sandbox run colliding_blocks): that is how MPM handles contact within a material.
    """

    def run(self, ctx):
        over = ctx.pick(
            ["time.output_every=0.01"], ["domain.cells=[32,16]", "time.output_every=0.02"]
        )
        cmp = ctx.compare(
            "two_phases", "drag_relaxation", [("interaction.scheme", ["none", "svf_node"])], over
        )
        none, svf = cmp.get("none"), cmp.get("svf_node")
        # the disk alone: the same scene without the strip
        from sandbox.scenario import load_scenario, scenario_from_dict

        d = json.loads(json.dumps(load_scenario("drag_relaxation", over).resolved))
        d["name"] = "drag_relaxation_alpha_alone"
        d["phases"] = [p for p in d["phases"] if p["name"] == "alpha"]
        d["metrics"] = {}
        d.pop("interaction")
        alone = ctx.run("alpha_alone", scenario_from_dict(d))
        ha = {k: np.array([row[k] for row in alone.history]) for k in alone.history[0]}
        hn, hs = none.history, svf.history
        va_n, va_a = velocity(hn, "alpha"), velocity(ha, "alpha")
        v0 = float(np.linalg.norm(va_n[0]))
        n = min(len(va_n), len(va_a))
        pa0 = float(np.linalg.norm(momentum(hn, ["alpha"])[0]))  # the scale of the momenta
        m = {
            "cells": none.summary["scenario"]["domain"]["cells"],
            "t_end": float(hn["time"][-1]),
            "v_alpha0": v0,
            "none": {
                "drift_alpha": _drift(momentum(hn, ["alpha"])),
                "drift_beta": _drift(momentum(hn, ["beta"])),
                "drift_total": _drift(momentum(hn, ["alpha", "beta"]), pa0),
                "speed_left": float(
                    relative_speed(hn, "alpha", "beta")[-1] / relative_speed(hn, "alpha", "beta")[0]
                ),
                "alpha_vx_end": float(va_n[-1][0]),
            },
            "alone": {
                "max_velocity_difference": float(
                    np.max(np.linalg.norm(va_n[:n] - va_a[:n], axis=1))
                ),
                "max_ke_difference": float(
                    np.max(np.abs(hn["alpha.ke"][:n] - ha["alpha.ke"][:n])) / ha["alpha.ke"][0]
                ),
                "outputs": n,
            },
            "svf_node": {
                "drift_total": _drift(momentum(hs, ["alpha", "beta"]), pa0),
                "alpha_momentum_left": float(hs["alpha.px"][-1] / hs["alpha.px"][0]),
                "speed_left": float(
                    relative_speed(hs, "alpha", "beta")[-1] / relative_speed(hs, "alpha", "beta")[0]
                ),
                "alpha_vx_end": float(velocity(hs, "alpha")[-1][0]),
                "beta_vx_end": float(velocity(hs, "beta")[-1][0]),
            },
        }
        with ctx.figure("momentum", ncols=2, size=(10, 4)) as (fig, (ax1, ax2)):
            for h, style, label in ((hn, "-", "none"), (hs, "--", "svf_node")):
                ax1.plot(h["time"], h["alpha.px"], "C0" + style, lw=2, label=f"alpha, {label}")
                ax1.plot(h["time"], h["beta.px"], "C3" + style, lw=2, label=f"beta, {label}")
                ax1.plot(
                    h["time"],
                    h["alpha.px"] + h["beta.px"],
                    "k" + style,
                    lw=1,
                    label=f"total, {label}",
                )
            ax1.set(xlabel="t [s]", ylabel="px [kg m/s]", title="each phase's momentum")
            ax1.legend(fontsize=8)
            ax2.plot(ha["time"], ha["alpha.vx"], "C2", lw=5, alpha=0.5, label="disk alone")
            ax2.plot(hn["time"], hn["alpha.vx"], "C0", lw=1.5, label="disk, two phases, none")
            ax2.plot(hs["time"], hs["alpha.vx"], "C0--", lw=1.5, label="disk, two phases, svf_node")
            ax2.set(xlabel="t [s]", ylabel="vx [m/s]", title="the disk's mean velocity")
            ax2.legend(fontsize=8)
            for ax in (ax1, ax2):
                ax.grid(True, alpha=0.3)
        return m

    def observe(self, m):
        no, al, sv = m["none"], m["alone"], m["svf_node"]
        headline = [
            f"No interaction: after t = {num(m['t_end'])} the disk still moves at "
            f"{num(no['alpha_vx_end'])} m/s (it started at {num(m['v_alpha0'])}); the relative "
            f"velocity kept {pct(no['speed_left'], 4)} of its start",
            "The disk in the strip against the disk alone: mean velocities "
            + (
                f"identical at all {al['outputs']} outputs"
                if al["max_velocity_difference"] == 0
                else f"differ by at most {num(al['max_velocity_difference'])} m/s over "
                f"{al['outputs']} outputs"
            ),
            f"With drag (svf_node): the relative velocity fell to {pct(sv['speed_left'])}, the "
            f"disk to {num(sv['alpha_vx_end'])} m/s, the strip to {num(sv['beta_vx_end'])} m/s",
        ]
        table = [
            f"{'scheme':<9} {'alpha momentum drift':>21} {'beta momentum drift':>20} "
            f"{'total drift':>12} {'|w| left':>9}",
            f"{'none':<9} {num(no['drift_alpha']):>21} {num(no['drift_beta']):>20} "
            f"{num(no['drift_total']):>12} {pct(no['speed_left'], 4):>9}",
            f"{'svf_node':<9} {pct(1 - sv['alpha_momentum_left']) + ' lost':>21} "
            f"{'(gained)':>20} {num(sv['drift_total']):>12} {pct(sv['speed_left']):>9}",
            "(drift: the largest change over the phase's initial momentum; total: over alpha's)",
        ]
        kept = max(no["drift_alpha"], no["drift_beta"]) < TOL
        same = al["max_velocity_difference"] < TOL * m["v_alpha0"] and al["max_ke_difference"] < TOL
        exchange = sv["speed_left"] < 0.5 and sv["drift_total"] < TOL
        findings = [
            Finding(
                "separate_momentum",
                (
                    f"With scheme none each phase keeps its own momentum: alpha's changed by "
                    f"{num(no['drift_alpha'])} and beta's by {num(no['drift_beta'])} of their "
                    f"size, round-off: nothing passes between them."
                    if kept
                    else f"With scheme none the phases' momenta changed: alpha's by "
                    f"{num(no['drift_alpha'])}, beta's by {num(no['drift_beta'])} of their "
                    f"size, more than round-off."
                ),
                kept,
            ),
            Finding(
                "parallel_analyses",
                (
                    f"The disk moves in the two-phase run exactly as it does alone (velocity "
                    f"difference {num(al['max_velocity_difference'])} m/s, kinetic energy "
                    f"{num(al['max_ke_difference'])} relative): two parallel analyses."
                    if same
                    else f"The disk moves differently with the strip present than alone "
                    f"(velocity difference {num(al['max_velocity_difference'])} m/s)."
                ),
                same,
            ),
            Finding(
                "drag_exchanges",
                (
                    f"With drag the disk lost {pct(1 - sv['alpha_momentum_left'])} of its "
                    f"momentum to the strip, and the total changed by only "
                    f"{num(sv['drift_total'])} of its size: drag moves momentum between the "
                    f"phases and creates none."
                    if exchange
                    else f"With drag the relative velocity kept {pct(sv['speed_left'])} and the "
                    f"total momentum changed by {num(sv['drift_total'])}."
                ),
                exchange,
            ),
        ]
        if kept and same:
            answer = "c"
        elif no["alpha_vx_end"] < 0:
            answer = "a"
        else:
            answer = "b"
        return Observation(headline, table, findings, answer)

    def extend(self, m):
        return Extension(
            "Two bodies of the same phase do collide, since they share one velocity field; "
            "compare with two phases passing through each other:",
            "sandbox run colliding_blocks --video colliding.mp4",
        )


LESSON = TwoPhases()

if __name__ == "__main__":
    raise SystemExit(main(LESSON))

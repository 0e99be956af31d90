"""Lesson 7 (capstone): seepage through an earth dam.

Everything before, in one scene: a reservoir against a dry, porous embankment of weak
Drucker-Prager soil (lab units, g = 1). The water seeps in through the pore-pressure model of
lesson 6, a phreatic surface forms and falls towards the downstream toe, and where the seepage
leaves the downstream face the effective stress there drops and the face sloughs, as the Teton
Dam's did on first filling in 1976. Two cohesions side by side, 0.02 (the scene) and 0.04:
both seep alike; only the weaker face fails (0.03 was the stronger one while the no-slip base
also pinned the pore water; with the water sliding along it, as it should, the front comes
sooner and a 0.03 face sloughs too, 0.63 of the weaker one's toe displacement). Measured:
the front's progress along the base, the downstream toe's displacement and the crest's settlement.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

if __name__ == "__main__":  # run as a script from a checkout: use the sandbox beside lessons/
    _root = Path(__file__).resolve().parents[1]
    if (_root / "sandbox" / "lesson.py").is_file() and str(_root) not in sys.path:
        sys.path.insert(0, str(_root))

from sandbox.lesson import Extension, Finding, Lesson, Observation, main, num, ratio  # noqa: E402

COHESIONS = (0.02, 0.04)
FRONT = ("front_time.25", "front_time.50", "front_time.75", "breakthrough_time")


class EarthDam(Lesson):
    number = 7
    name = "earth_dam"
    title = "Capstone: seepage through an earth dam"
    goal = (
        "Watch a reservoir seep into a dry earth embankment, a phreatic surface form and "
        "reach the downstream toe, and the wetted downstream face slough; see that a "
        "stronger soil seeps the same way and stands."
    )
    question = (
        "Two embankments, cohesion 0.02 and 0.04, the same permeability. The water "
        "seeps through both. Which downstream toe moves more, and by how much?"
    )
    choices = {
        "a": "both the same: the water does the same thing in both",
        "b": "the weaker one, a little (under 1.5 times as much)",
        "c": "the weaker one, by far (twice as much or more)",
        "d": "the stronger one: it holds more water",
    }
    explanation = """
        The embankment starts dry and at rest: before the water arrives it settles under its
        own weight (the scene's initial.geostatic: gravity ramped up under damping, then the
        velocities zeroed), so its skeleton already carries that weight by friction and a
        little cohesion when the clock starts. Water enters through the upstream face and flows
        through the pores by Darcy's
        law (lesson 6): drag between water and skeleton (mu = n^2 gamma_w / k) and the pore
        pressure, shared between the phases in proportion to their volume fractions. The flow
        pushes the skeleton along with it (the seepage force, i gamma_w per unit volume) and the
        pore pressure takes over part of the load, so the effective stress, which is what
        friction acts on, drops. Inside the embankment that is harmless; at the downstream face,
        where the seepage leaves the soil pointing out of the slope, the seepage force and the
        lost friction together exceed what cohesion holds, and the face slides along a shear
        band (colour by plastic_strain). The seepage is the same in both embankments: it depends
        on k and n, not on strength, so the front times agree; the failure depends on strength.
        In the Teton Dam the seepage found a path through the core near the right abutment and
        eroded it; this two-dimensional sandbox shows the first half of that story: water moving
        through an earth body and what it does to the body's effective stress.
    """

    def run(self, ctx):
        over = ctx.pick([], ["domain.cells=[48,16]", "time.end=10", "time.output_every=0.2"])
        cmp = ctx.compare(
            "dam",
            "earth_dam",
            [("phases.soil.material.cohesion", COHESIONS)],
            over,
            color_by="plastic_strain",
        )
        m = {"runs": {}}
        for c in COHESIONS:
            v = cmp.get(str(c))
            r = {
                k: float(v.metrics[k]) if v.metrics.get(k) is not None else math.nan
                for k in (*FRONT, "front_position", "toe_displacement", "crest_settlement")
            }
            r.update(
                cohesion=c,
                wall_s=v.summary["wall_s"]["total"],
                t_end=float(v.summary["scenario"]["time"]["end"]),
                output_every=float(v.summary["scenario"]["time"]["output_every"]),
            )
            m["runs"][str(c)] = r
        with ctx.figure("seepage_and_failure", ncols=2, size=(10, 4)) as (fig, (ax1, ax2)):
            fr = (0.25, 0.5, 0.75, 1.0)
            for c, color in zip(COHESIONS, ("C3", "C0")):
                r = m["runs"][str(c)]
                t = [r[k] for k in FRONT]
                ax1.plot(t, fr, "o-", color=color, label=f"cohesion {c}")
            ax1.set(
                xlabel="t",
                ylabel="front along the base (0 upstream toe, 1 downstream)",
                title="the seepage front",
            )
            ax1.legend()
            ax1.grid(True, alpha=0.3)
            labels = ["toe displacement", "crest settlement (/ H)"]
            for k, (c, color) in enumerate(zip(COHESIONS, ("C3", "C0"))):
                r = m["runs"][str(c)]
                ax2.bar(
                    [i + 0.38 * k for i in range(2)],
                    [r["toe_displacement"], r["crest_settlement"]],
                    width=0.36,
                    color=color,
                    label=f"cohesion {c}",
                )
            ax2.set_xticks([0.19, 1.19], labels)
            ax2.set(title="what the wet downstream face does")
            ax2.legend()
        return m

    def observe(self, m):
        weak, strong = m["runs"][str(COHESIONS[0])], m["runs"][str(COHESIONS[1])]
        toe = ratio(weak["toe_displacement"], strong["toe_displacement"])
        headline = [
            f"cohesion {r['cohesion']}: the seepage front reached half the base at t = "
            f"{num(r['front_time.50'])} and {num(r['front_position'] * 100, 2)}% of it by "
            f"t = {num(r['t_end'])}; the downstream toe moved {num(r['toe_displacement'])}, the "
            f"crest settled {num(r['crest_settlement'] * 100, 2)}% of the height"
            for r in (weak, strong)
        ]
        headline.append(f"the weaker toe moved {num(toe)} times as far")
        table = [
            f"{'cohesion':>9} {'front 25%':>10} {'50%':>7} {'75%':>7} {'toe':>8} "
            f"{'toe disp.':>10} {'crest':>7}"
        ]
        table += [
            f"{r['cohesion']:>9} "
            + " ".join(f"{num(r[k]):>7}" for k in FRONT)
            + f" {num(r['toe_displacement']):>10} {num(r['crest_settlement']):>7}"
            for r in (weak, strong)
        ]
        # alike: within 10% of the stronger dam's time or one output interval (the times'
        # resolution), whichever is larger
        same = all(
            math.isfinite(weak[k])
            and math.isfinite(strong[k])
            and abs(weak[k] - strong[k]) <= max(0.1 * strong[k], weak["output_every"])
            for k in FRONT[:3]
        )
        findings = [
            Finding(
                "same_seepage",
                (
                    "The front moved alike in both (25 / 50 / 75% of the base at "
                    + " / ".join(num(weak[k]) for k in FRONT[:3])
                    + " against "
                    + " / ".join(num(strong[k]) for k in FRONT[:3])
                    + "): seepage depends on the permeability, not on the strength."
                    if same
                    else "The fronts did not move alike: 25 / 50 / 75% of the base at "
                    + " / ".join(num(weak[k]) for k in FRONT[:3])
                    + " against "
                    + " / ".join(num(strong[k]) for k in FRONT[:3])
                    + "."
                ),
                same,
            ),
            Finding(
                "weak_face_fails",
                (
                    f"The weaker face sloughed: its toe moved {num(toe)} times as far as the "
                    f"stronger one's."
                    if toe >= 2
                    else f"The weaker toe moved only {num(toe)} times as far as the stronger one's."
                ),
                math.isfinite(toe) and toe >= 2,
            ),
        ]
        answer = None
        if math.isfinite(toe):
            answer = (
                "a" if abs(toe - 1) < 0.1 else ("d" if toe < 1 else ("b" if toe < 1.5 else "c"))
            )
        return Observation(headline, table, findings, answer)

    def extend(self, m):
        return Extension(
            "Lower the permeability ten times: Darcy's law says the front should move ten "
            "times slower; measure whether it does, and whether the face still fails in the run.",
            "sandbox compare earth_dam --vary interaction.hydraulic_conductivity=0.3,0.03 "
            "--video dam_k.mp4",
        )


LESSON = EarthDam()

if __name__ == "__main__":
    raise SystemExit(main(LESSON))

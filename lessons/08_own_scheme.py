"""Lesson 8: write your own scheme.

A node-based drag scheme is one small function of the nodal quantities of a pair of phases,
returning the nodal drag factor (docs/write-a-scheme.md). The lesson puts a starter file,
my_scheme.py, beside a copy of the drag_relaxation scene in its output folder (or uses the one
already there: edit it and run the lesson again), then measures the scheme's convergence rate
on the drag_relaxation strip against bang-bang and SVF at the nodes, at two (--quick) or
three grids: each run's RMS velocity error against the rigid-body solution
(docs/theory/references.md#the-error-measure), and the power law fitted through them.

The lesson runs the code in my_scheme.py, as any scene naming it does.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

if __name__ == "__main__":  # run as a script from a checkout: use the sandbox beside lessons/
    _root = Path(__file__).resolve().parents[1]
    if (_root / "sandbox" / "lesson.py").is_file() and str(_root) not in sys.path:
        sys.path.insert(0, str(_root))

from sandbox.lesson import (  # noqa: E402
    Extension,
    Finding,
    Lesson,
    Observation,
    main,
    num,
    ratio,
)

FILE = "my_scheme.py"
FUNCTION = "mine"
MINE = f"{FILE}:{FUNCTION}"
SHIPPED = ("bangbang_node", "svf_node")
SCENE = "drag_relaxation"
# what the lesson expects of a learner's scheme, from the yardsticks' orders (bang-bang first,
# SVF second), not from a run: a fitted rate at least bang-bang's less RATE_BAND, the band a
# rate fitted through two or three grids strays by (bang-bang fits 0.94 to 1.06), and on the
# finest grid an error within FINEST_FACTOR times SVF's (as accurate as the second-order
# yardstick up to its constant)
RATE_BAND = 0.25
FINEST_FACTOR = 2.0
# the starter: SVF's phi_a phi_b replaced by the smaller of the two fractions, a scheme that
# counts the shared volume as the thinner phase's
STARTER = '''"""My drag scheme (lesson 8; docs/write-a-scheme.md).

The nodal drag factor D [kg/s] of a pair of phases a, b at one node: the drag on a is
D (v_b - v_a), on b the opposite. phi_a, phi_b: their volume fractions there; m_a, m_b: their
nodal masses; mu: the pair's drag coefficient; vol: the node's volume (h^2 inside, less at a
wall). The body is compiled by Taichi: arithmetic, if, ti.min / ti.max / ti.sqrt.

Bang-bang is  mu * vol  and SVF  mu * vol * (phi_a * phi_b). Change mine, run the lesson
again, and see where its convergence rate lands.
"""
import taichi as ti


def mine(phi_a, phi_b, m_a, m_b, mu, vol):
    """The shared volume counted as the thinner phase's."""
    return mu * vol * ti.min(phi_a, phi_b)
'''


def _rms(v) -> float:
    return math.sqrt(max(v.metrics["E2_rel.alpha"], 0.0))


class OwnScheme(Lesson):
    number = 8
    name = "own_scheme"
    title = "Write your own scheme"
    goal = (
        "Write a node-based drag scheme as one small function, run it as the shipped "
        "schemes run, and measure its convergence rate against bang-bang and SVF."
    )
    question = (
        "Your scheme (my_scheme.py) weighs the drag with some function of the two "
        "phases' volume fractions at the node. Bang-bang converges like h, SVF like "
        "h^2. Where will yours land?"
    )
    choices = {
        "a": "like bang-bang (slope about 1), unless it is exact in a uniform mixture "
        "and at the edges",
        "b": "like SVF (slope about 2) whatever it is: the grid sets the rate",
        "c": "faster than SVF: any scheme with the fractions in it is second order",
        "d": "it depends on how it treats the partly shared nodes at the strip's edge",
    }
    explanation = """
        The error of this scene sits at the edge of the strip, at the nodes the two phases
        only partly share. Bang-bang counts the node's whole volume there: an O(h) layer of
        too much drag, slope 1. SVF's phi_a phi_b counts, to second order, the volume they
        really share (docs/theory/fractions-and-drag.md#volume-fractions), slope 2. A scheme's rate
        is set by what it does in that layer: one that equals the exact shared volume to first order
        in the fractions' error converges like SVF, one that over- or under-counts it by a fixed
        share converges like bang-bang, or not at all. Its cost is the same as theirs: a few
        multiplications per node against the scatter of every particle.
    """

    def run(self, ctx):
        here = ctx.out
        here.mkdir(parents=True, exist_ok=True)
        mine = here / FILE
        wrote = not mine.is_file()
        if wrote:
            mine.write_text(STARTER, encoding="utf-8")
        from sandbox.scenario import find_scenario

        scene = here / f"{SCENE}.yaml"
        scene.write_text(find_scenario(SCENE).read_text(encoding="utf-8"), encoding="utf-8")
        ctx.say(
            f"{'Wrote the starter' if wrote else 'Using your'} {mine} (the scene beside it: "
            f"{scene}); this lesson runs its code."
        )
        grids = ctx.pick(["[32,16]", "[64,32]", "[128,64]"], ["[32,16]", "[64,32]"])
        over = ctx.pick(["time.output_every=0.01"], ["time.output_every=0.02"])
        schemes = (*SHIPPED, MINE)
        cmp = ctx.compare(
            "convergence",
            str(scene),
            [("interaction.scheme", schemes), ("domain.cells", grids)],
            over,
        )
        from sandbox.study import fit_slope

        runs = [
            {
                "scheme": v.values["interaction.scheme"],
                "N": int(v.values["domain.cells"].strip("[]").split(",")[1]),
                "E_rel": _rms(v),
                "steps": v.summary["steps"],
            }
            for v in cmp.variants
        ]
        fits = {}
        for s in schemes:
            rs = [r for r in runs if r["scheme"] == s]
            fits[s] = fit_slope([1.0 / r["N"] for r in rs], [r["E_rel"] for r in rs])[0]
        with ctx.figure("convergence") as (fig, ax):
            for s, color in zip(schemes, ("C3", "C0", "C2")):
                rs = sorted((r for r in runs if r["scheme"] == s), key=lambda r: r["N"])
                ax.loglog(
                    [1.0 / r["N"] for r in rs],
                    [r["E_rel"] for r in rs],
                    "o-",
                    color=color,
                    lw=2,
                    label=f"{s} (slope {num(fits[s], 2)})",
                )
            ax.set(
                xlabel="h [m]",
                ylabel="RMS velocity error E / |w0|",
                title="error against grid size",
            )
            ax.grid(True, which="both", alpha=0.3)
            ax.legend()
        return {
            "runs": runs,
            "fits": fits,
            "file": str(mine),
            "scene": str(scene),
            "starter": wrote,
        }

    def observe(self, m):
        runs, fits = m["runs"], m["fits"]
        Ns = sorted({r["N"] for r in runs})
        by = {(r["scheme"], r["N"]): r for r in runs}
        table = [f"{'h':>6} " + " ".join(f"{s:>18}" for s in fits)]
        for N in Ns:
            table.append(
                f"{'1/' + str(N):>6} " + " ".join(f"{num(by[(s, N)]['E_rel']):>18}" for s in fits)
            )
        table.append("(E: RMS velocity error of the disk over its initial relative velocity)")
        g_bb, g_sv, g_me = fits["bangbang_node"], fits["svf_node"], fits[MINE]
        headline = [
            f"Fitted convergence rates: bang-bang {num(g_bb, 2)}, SVF {num(g_sv, 2)}, "
            f"yours ({MINE}) {num(g_me, 2)}"
        ]
        ok = all(math.isfinite(g) for g in (g_bb, g_sv, g_me))
        # what the lesson expects of a scheme, stated before it runs: that it converges at
        # least as fast as bang-bang, the first-order yardstick (RATE_BAND: how far a rate
        # fitted through two or three grids strays from the order; the words use it too)
        converges = ok and g_me >= g_bb - RATE_BAND
        findings = [
            Finding(
                "rates",
                (
                    f"Your scheme's error falls as h^{num(g_me, 2)}: "
                    + (
                        "like SVF's or faster"
                        if g_me >= g_sv - RATE_BAND
                        else "between bang-bang's and SVF's"
                        if g_me > g_bb + RATE_BAND
                        else "like bang-bang's"
                        if converges
                        else "slower than bang-bang's: it does not converge at first order"
                        if g_me > 0
                        else "it grows as the grid is refined: the scheme does not converge"
                    )
                    + f" (bang-bang h^{num(g_bb, 2)}, SVF "
                    f"h^{num(g_sv, 2)}; the lesson expects at least bang-bang's rate, "
                    f"h^{num(g_bb - RATE_BAND, 2)} or faster)."
                    if ok
                    else "A rate could not be fitted: some run gave no positive error."
                ),
                converges,
            )
        ]
        # the yardsticks behave as lesson 3 measured them: bang-bang at first order (0.94 at
        # full size, 1.06 at --quick), SVF clearly faster (2.04 and 1.95)
        first_order = 0.6 <= g_bb <= 1.6
        faster = g_sv > g_bb + 0.5
        findings.append(
            Finding(
                "yardsticks",
                f"The yardsticks converge as lesson 3 found: bang-bang at first order "
                f"(h^{num(g_bb, 2)}), SVF faster (h^{num(g_sv, 2)})."
                if first_order and faster
                else f"The yardsticks do not converge as lesson 3 found: bang-bang h^"
                f"{num(g_bb, 2)} ({'first order' if first_order else 'not first order'}), "
                f"SVF h^{num(g_sv, 2)} ({'faster' if faster else 'not clearly faster'}).",
                first_order and faster,
            )
        )
        Nf = Ns[-1]
        e_me, e_sv = by[(MINE, Nf)]["E_rel"], by[("svf_node", Nf)]["E_rel"]
        near = math.isfinite(e_me) and math.isfinite(e_sv) and e_me <= FINEST_FACTOR * e_sv
        findings.append(
            Finding(
                "finest",
                f"On the finest grid (h = 1/{Nf}) your error is {num(e_me)}, SVF's "
                f"{num(e_sv)}, bang-bang's {num(by[('bangbang_node', Nf)]['E_rel'])}: "
                + (
                    f"within {FINEST_FACTOR:g} times SVF's."
                    if near
                    else f"{num(ratio(e_me, e_sv), 2)} times SVF's, more than the "
                    f"{FINEST_FACTOR:g} times the lesson expects."
                ),
                near,
            )
        )
        # the rate depends on the scheme (d) where the two yardsticks' rates differ in this
        # run; where they do not, the grid set it (b)
        answer = None if not ok else "d" if faster else "b"
        return Observation(headline, table, findings, answer=answer)

    def explain(self, m, obs):
        return self.explanation

    def extend(self, m):
        return Extension(
            f"Edit {m['file']} (the harmonic mean 2 phi_a phi_b / (phi_a + phi_b), say, or one "
            f"exact in a uniform mixture but not at an edge) and run the lesson again with the "
            f"same --out. Your scheme runs wherever its file sits beside a scene: compare it, "
            f"or study its convergence with the particle spacing as well:",
            f"sandbox compare {m['scene']} --vary interaction.scheme=svf_node,{MINE}",
        )


LESSON = OwnScheme()

if __name__ == "__main__":
    raise SystemExit(main(LESSON))

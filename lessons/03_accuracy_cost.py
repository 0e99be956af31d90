"""Lesson 3: bang-bang against SVF, what accuracy costs in time.

A small convergence study (docs/theory/references.md#the-error-measure): the drag_relaxation strip
at two (--quick) or three grids, node-based bang-bang against node-based SVF, each run's RMS
velocity error against the rigid-body solution and its cost. Measured: the error ratio at equal grid
and equal cost, the fitted convergence rates, and how the steps, and so the cost, grow as the grid
is refined.

The cost is not the runs' wall time (they share the machine with whatever else runs, and with
the lesson's own video): after the runs, each scheme's step is timed alone on each grid with
the bench's machinery (sandbox.bench.time_alternating: the compile apart, then blocks of steps,
the two schemes' blocks taken in turn, the median block), and a run's cost is its steps times
that time per step. The spread of the blocks is printed with it: it is how noisy the figure is
on the learner's machine.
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
    compared,
    duration,
    main,
    num,
    ratio,
    times,
)

SCHEMES = ("bangbang_node", "svf_node")
# the steps per run grow as 1/h where the time step is the CFL's, dt = cfl h / (c + |v|): the
# bodies move at under 1% of the P-wave speed c here, so halving h doubles the steps to within
# STEPS_BAND (the start and the last step's rounding)
STEPS_BAND = 0.05


def _at_time(runs, t) -> float:
    """A scheme's error at cost t, on the log-log line through its (cost_s, E) points
    (the nearest two; beyond the ends, the line through the last two)."""
    pts = [(r["cost_s"], r["E_rel"]) for r in runs if r["cost_s"] > 0 and r["E_rel"] > 0]
    if len(pts) < 2 or t <= 0:
        return math.nan
    i = next((k for k in range(1, len(pts) - 1) if pts[k][0] >= t), len(pts) - 1)
    (t0, e0), (t1, e1) = pts[i - 1], pts[i]
    if t1 == t0:
        return math.nan
    slope = math.log(e1 / e0) / math.log(t1 / t0)
    return e0 * (t / t0) ** slope


class AccuracyCost(Lesson):
    number = 3
    name = "accuracy_cost"
    title = "Bang-bang against SVF: what accuracy costs in time"
    goal = (
        "Measure how the error of two drag schemes falls as the grid is refined, and what "
        "each costs in run time: accuracy against cost, not against h alone."
    )
    question = (
        "Bang-bang counts the drag with a cell's whole volume wherever both phases have "
        "mass; SVF weighs it with the phases' volume fractions. Both take the same steps "
        "on the same grid. For the same computing time, which is more accurate?"
    )
    choices = {
        "a": "bang-bang: its arithmetic is simpler, so it buys a finer grid",
        "b": "about the same: the grid sets the accuracy, not the scheme",
        "c": "SVF, by a large factor at every grid, for about the same time",
        "d": "SVF, but only on a fine grid",
    }
    explanation = """
        Bang-bang switches the drag on at every node where both phases have mass, with the
        whole nodal volume h^2: at the edges of the strip, where a node is only partly shared,
        it over-counts the shared volume in a layer one cell thick. That layer shrinks with h,
        so the error falls like h (slope 1). SVF multiplies by the two volume fractions at the
        node, which sum the shared volume correctly to second order (slope 2); with the disk
        wholly inside the other phase they are exact and only the O(dt) splitting of the
        nodal exchange remains (sandbox run drag_relaxation_inside). The extra cost of SVF is
        a few multiplications per node against the scatter of every particle: {cost}

        The general lesson: compare schemes at equal cost. A first-order scheme needs a grid
        two times finer for every halving of its error, which in 2-D costs eight times the
        time (four times the cells and particles, twice the steps).
    """

    def run(self, ctx):
        grids = ctx.pick(["[32,16]", "[64,32]", "[128,64]"], ["[32,16]", "[64,32]"])
        over = ctx.pick(["time.output_every=0.01"], ["time.output_every=0.02"])
        cmp = ctx.compare(
            "accuracy_cost",
            "drag_relaxation",
            [("interaction.scheme", SCHEMES), ("domain.cells", grids)],
            over,
        )
        runs = []
        for v in cmp.variants:
            ny = int(v.values["domain.cells"].strip("[]").split(",")[1])
            runs.append(
                {
                    "scheme": v.values["interaction.scheme"],
                    "N": ny,
                    "h": 1.0 / ny,
                    "grid": v.values["domain.cells"],
                    "E_rel": math.sqrt(max(v.metrics["E2_rel.alpha"], 0.0)),
                    "run_s": v.summary["wall_s"]["run"],
                    "total_s": v.summary["wall_s"]["total"],
                    "steps": v.summary["steps"],
                    "particles": sum(v.summary["particles"].values()),
                }
            )
        # the cost: each scheme's step timed alone, the two schemes' blocks in turn, per grid
        from sandbox import bench
        from sandbox.scenario import load_scenario

        target_s, blocks = ctx.pick((0.5, 5), (0.1, 5))
        ctx.say(
            f"Timing each scheme's step alone ({blocks} blocks of about {target_s} s per "
            f"scheme and grid, in turn)..."
        )
        for grid in grids:
            pair = [r for s in SCHEMES for r in runs if r["scheme"] == s and r["grid"] == grid]
            timed = bench.time_alternating(
                [
                    load_scenario(
                        "drag_relaxation",
                        [f"interaction.scheme={r['scheme']}", f"domain.cells={grid}", *over],
                    )
                    for r in pair
                ],
                ctx.arch,
                target_s,
                blocks,
            )
            for r, t in zip(pair, timed):
                r.update(
                    step_ms=t["ms_per_step"],
                    step_spread=t["spread"],
                    blocks=t["blocks"],
                    cost_s=r["steps"] * t["ms_per_step"] / 1e3,
                )
        from sandbox.study import fit_slope

        fits = {}
        for s in SCHEMES:
            rs = [r for r in runs if r["scheme"] == s]
            gamma, a = fit_slope([r["h"] for r in rs], [r["E_rel"] for r in rs])
            fits[s] = {"gamma": gamma, "a": a}
        with ctx.figure("accuracy_cost", ncols=2, size=(10, 4.2)) as (fig, (ax1, ax2)):
            for s, color in zip(SCHEMES, ("C3", "C0")):
                rs = sorted((r for r in runs if r["scheme"] == s), key=lambda r: r["h"])
                hs, es = [r["h"] for r in rs], [r["E_rel"] for r in rs]
                ax1.loglog(
                    hs, es, "o-", color=color, lw=2, label=f"{s} (slope {num(fits[s]['gamma'], 2)})"
                )
                ax2.loglog([r["cost_s"] for r in rs], es, "o-", color=color, lw=2, label=s)
                for r in rs:
                    ax2.annotate(
                        f"1/{r['N']}",
                        (r["cost_s"], r["E_rel"]),
                        fontsize=8,
                        textcoords="offset points",
                        xytext=(4, 4),
                    )
            ax1.set(
                xlabel="h [m]",
                ylabel="RMS velocity error E / |w0|",
                title="error against grid size",
            )
            ax2.set(
                xlabel="cost [s]: steps x time per step, timed alone",
                ylabel="E / |w0|",
                title="error against cost",
            )
            for ax in (ax1, ax2):
                ax.grid(True, which="both", alpha=0.3)
                ax.legend()
        return {"runs": runs, "fits": fits, "grids": grids}

    def observe(self, m):
        runs, fits = m["runs"], m["fits"]
        by = {(r["scheme"], r["N"]): r for r in runs}
        Ns = sorted({r["N"] for r in runs})
        table = [
            f"{'h':>6} {'bang-bang E':>12} {'SVF E':>10} {'error ratio':>12} "
            f"{'bang-bang s':>12} {'SVF s':>7} {'steps':>6}"
        ]
        ratios, costs = [], []
        for N in Ns:
            bb, sv = by[("bangbang_node", N)], by[("svf_node", N)]
            ratios.append(ratio(bb["E_rel"], sv["E_rel"]))
            costs.append(ratio(sv["cost_s"], bb["cost_s"]))
            table.append(
                f"{'1/' + str(N):>6} {num(bb['E_rel']):>12} {num(sv['E_rel']):>10} "
                f"{num(ratios[-1]):>12} {bb['cost_s']:>12.2f} {sv['cost_s']:>7.2f} "
                f"{sv['steps']:>6}"
            )
        spread = max(r["step_spread"] for r in runs)
        noise = (
            f"timed alone: the median of {runs[0]['blocks']} blocks of steps per scheme and "
            f"grid, the two schemes' blocks in turn; the blocks of one scheme spread by up "
            f"to {spread:.0%} of their median on this machine"
        )
        table.append(
            "(E: RMS velocity error of the disk over its initial relative velocity; "
            f"s: steps x time per step, {noise})"
        )
        headline = []
        for N, c in zip(Ns, costs):
            e_sv, e_bb = by[("svf_node", N)]["E_rel"], by[("bangbang_node", N)]["E_rel"]
            headline.append(
                f"At h = 1/{N}: SVF's error is {compared(e_sv, e_bb)} than "
                f"bang-bang's ({num(e_sv)} against {num(e_bb)}), at {num(c, 2)} "
                f"times its cost"
            )
        g_bb, g_sv = fits["bangbang_node"]["gamma"], fits["svf_node"]["gamma"]
        headline.append(f"Fitted convergence rates: bang-bang {num(g_bb, 2)}, SVF {num(g_sv, 2)}")
        findings = []
        # equal cost: bang-bang's error at SVF's cost, read off bang-bang's own
        # error-against-cost line (log-log, through its measured points)
        bb_runs = sorted(
            (r for r in runs if r["scheme"] == "bangbang_node"), key=lambda r: r["cost_s"]
        )
        at_cost = [
            ratio(_at_time(bb_runs, by[("svf_node", N)]["cost_s"]), by[("svf_node", N)]["E_rel"])
            for N in Ns
        ]
        better = all(math.isfinite(r) and r > 2 for r in at_cost)
        findings.append(
            Finding(
                "equal_cost",
                (
                    f"At equal cost SVF is the more accurate scheme: bang-bang's error at SVF's costs "
                    f"(read off bang-bang's error-against-cost line) is "
                    f"{', '.join(times(r) for r in at_cost)} SVF's."
                    if better
                    else f"At equal cost SVF is not clearly more accurate here: bang-bang's error at SVF's "
                    f"costs is {', '.join(num(r, 2) for r in at_cost)} times SVF's."
                ),
                better,
            )
        )
        same_steps = all(
            abs(by[("svf_node", N)]["steps"] - by[("bangbang_node", N)]["steps"])
            <= 0.01 * by[("bangbang_node", N)]["steps"]
            for N in Ns
        )
        findings.append(
            Finding(
                "same_steps",
                (
                    f"On each grid both schemes take the same steps "
                    f"({', '.join(str(by[('svf_node', N)]['steps']) for N in Ns)} for SVF)."
                    if same_steps
                    else f"The schemes do not take the same steps: SVF "
                    f"{', '.join(str(by[('svf_node', N)]['steps']) for N in Ns)}, bang-bang "
                    f"{', '.join(str(by[('bangbang_node', N)]['steps']) for N in Ns)}."
                ),
                same_steps,
            )
        )
        # the same cost, judged by the timing's own noise: on each grid the two schemes' times
        # per step differ by no more than the larger spread of their blocks
        noises = [max(by[(s, N)]["step_spread"] for s in ("bangbang_node", "svf_node")) for N in Ns]
        same_cost = all(
            math.isfinite(c) and abs(c - 1) <= n for c, n in zip(costs, noises, strict=True)
        )
        where = f"at h = {', '.join('1/' + str(N) for N in Ns)}"
        spreads = ", ".join(f"{n:.0%}" for n in noises)
        findings.append(
            Finding(
                "same_cost",
                (
                    f"SVF's step costs what bang-bang's does, to within the timing's own noise: "
                    f"{', '.join(num(c, 2) for c in costs)} times it {where}, where the blocks "
                    f"of the two schemes spread by up to {spreads} ({noise})."
                    if same_cost
                    else f"SVF's step costs {', '.join(num(c, 2) for c in costs)} times "
                    f"bang-bang's {where}: on some grid the difference is more than the blocks' "
                    f"spread there ({spreads}), so it is measured, not noise ({noise})."
                ),
                same_cost,
            )
        )
        sv_c, bb_f = by[("svf_node", Ns[0])], by[("bangbang_node", Ns[-1])]
        beats = sv_c["E_rel"] < bb_f["E_rel"]
        findings.append(
            Finding(
                "coarse_beats_fine",
                f"SVF on the coarsest grid (h = 1/{Ns[0]}, {num(sv_c['cost_s'], 2)} s) is "
                + (
                    f"more accurate than bang-bang on the finest (h = 1/{Ns[-1]}, "
                    f"{num(bb_f['cost_s'], 2)} s): {num(sv_c['E_rel'])} against "
                    f"{num(bb_f['E_rel'])}, at {num(ratio(sv_c['cost_s'], bb_f['cost_s']), 2)} of "
                    f"its cost."
                    if beats
                    else f"less accurate than bang-bang on the finest (h = 1/{Ns[-1]}): "
                    f"{num(sv_c['E_rel'])} against {num(bb_f['E_rel'])}."
                ),
                beats,
            )
        )
        rates = math.isfinite(g_bb) and math.isfinite(g_sv) and g_sv > g_bb + 0.5
        findings.append(
            Finding(
                "rates",
                f"The error falls as h^{num(g_bb, 2)} with bang-bang and h^{num(g_sv, 2)} with SVF"
                + (
                    ": SVF converges faster, and its lead grows as the grid is refined."
                    if rates
                    else ": here SVF does not converge clearly faster."
                ),
                rates,
            )
        )
        # what refining costs: the steps double as h halves (the CFL's time step), so with
        # four times the cells a grid twice as fine costs eight times as much
        growth = [
            ratio(by[(s, b)]["steps"], by[(s, a)]["steps"]) / (b / a)
            for s in SCHEMES
            for a, b in zip(Ns, Ns[1:])
        ]
        doubling = all(math.isfinite(g) and abs(g - 1) <= STEPS_BAND for g in growth)
        steps_of = {
            s: ", ".join(str(by[(s, N)]["steps"]) for N in Ns)
            for s in ("bangbang_node", "svf_node")
        }
        sv_f = by[("svf_node", Ns[-1])]
        shrink = (
            (bb_f["E_rel"] / sv_f["E_rel"]) ** (1 / g_bb)
            if math.isfinite(g_bb) and g_bb > 0
            else math.nan
        )
        catch = (
            f" To match SVF's error at h = 1/{Ns[-1]} by refining alone, bang-bang would need a "
            f"grid {num(shrink, 2)} times finer, about {num(shrink**3, 2)} times the cost "
            f"({duration(bb_f['cost_s'] * shrink**3)}), an estimate from its fitted rate."
            if doubling and math.isfinite(shrink) and shrink > 1
            else ""
        )
        findings.append(
            Finding(
                "refine_steps",
                (
                    f"Halving h doubles the steps (bang-bang {steps_of['bangbang_node']}, SVF "
                    f"{steps_of['svf_node']} {where}): the stable time step is the CFL's, "
                    f"proportional to h, so with four times the cells a grid twice as fine "
                    f"costs about eight times as much." + catch
                    if doubling
                    else f"Halving h does not double the steps here (bang-bang "
                    f"{steps_of['bangbang_node']}, SVF {steps_of['svf_node']} {where}: "
                    f"{', '.join(num(2 * g, 3) for g in growth)} times per halving): the time "
                    f"step is not the CFL's, proportional to h."
                ),
                doubling,
            )
        )
        if better:
            answer = "c"
        elif all(math.isfinite(r) and r < 0.5 for r in at_cost):
            answer = "a"
        elif at_cost[-1] > 2 and at_cost[0] <= 2:
            answer = "d"
        else:
            answer = "b"
        return Observation(headline, table, findings, answer)

    def explain(self, m, obs):
        f = obs.finding("same_cost")
        costs = [
            ratio(r["cost_s"], b["cost_s"])
            for r in m["runs"]
            for b in m["runs"]
            if r["scheme"] == "svf_node" and b["scheme"] == "bangbang_node" and r["N"] == b["N"]
        ]
        spread = max(r["step_spread"] for r in m["runs"])
        errs = [
            ratio(b["E_rel"], r["E_rel"])
            for r in m["runs"]
            for b in m["runs"]
            if r["scheme"] == "svf_node" and b["scheme"] == "bangbang_node" and r["N"] == b["N"]
        ]
        cost = (
            f"timed alone, SVF's step cost {', '.join(num(c, 2) for c in costs)} times "
            f"bang-bang's on the grids here (the blocks spread by up to {spread:.0%}), "
            + (
                "so the accuracy comes at the same cost, to within the timing's noise."
                if f.agrees
                else f"a difference larger than that noise, against errors "
                f"{', '.join(num(r, 2) for r in errs)} times smaller with SVF."
            )
        )
        return self.explanation.format(cost=cost)

    def extend(self, m):
        return Extension(
            "The full study, with a sweep of the particle spacing as well (error model "
            "E <= a h^gamma + b (d_p/h)^delta), its tables and plots (about 5 minutes on 2 "
            "cores):",
            "sandbox study convergence drag_relaxation --cells 16,32,64 --ppc 1,2,3,4",
        )


LESSON = AccuracyCost()

if __name__ == "__main__":
    raise SystemExit(main(LESSON))

"""Lesson 4: node-based against particle-based drag, and why the equilibrium correction.

The drag_relaxation strip with the four drag schemes side by side
(docs/theory/fractions-and-drag.md#the-six-schemes). The node-based schemes exchange momentum at
each node, equal and opposite by construction; the particle-based ones sum the drag on alpha's
particles and on beta's particles separately, two one-sided sums that do not cancel, and the engine
adds the equilibrium correction -1/2 (f_ab + f_ba) to both. Measured: each scheme's error and
momentum drift, and, every step of the particle-based runs, the net force of the one-sided sums
before the correction.
"""

from __future__ import annotations

import math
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
    compared,
    main,
    momentum,
    num,
    pct,
)

SCHEMES = ("bangbang_node", "bangbang_particle", "svf_node", "svf_particle")
PARTICLE = ("bangbang_particle", "svf_particle")
TOL = 1e-9


class OneSidedSums:
    """The two one-sided nodal sums of the particle-based drag before the equilibrium
    correction (the engine keeps them in Simulation.gpf, per pair and side, until the next
    step), read every EVERY-th step (a read costs about a millisecond): their net force on the
    two phases together, its impulse over the run (the force at a sample times the time since
    the last one), and node by node how far the two sums miss each other."""

    EVERY = 4

    def __init__(self):
        self.impulse = np.zeros(2)  # time integral of the net force
        self.drag = 0.0  # time integral of |force on alpha|
        self.peak = 0.0  # the largest |net| / |force on one phase|
        self.local = []  # per sample: sum_I |f_ab + f_ba| / sum_I |f_ab|
        self.samples = 0
        self.count = 0
        self.t_last = 0.0
        self.available = True

    def step(self, sim):
        self.count += 1
        if self.count % self.EVERY:
            return
        f = getattr(sim, "gpf", None)
        if f is None:
            self.available = False
            return
        a = f.to_numpy()[0]  # the one pair: (side, nx, ny, 2)
        net_I = a[0] + a[1]
        net, one = net_I.sum(axis=(0, 1)), a[0].sum(axis=(0, 1))
        span = sim.time - self.t_last
        self.t_last = sim.time
        self.impulse += span * net
        self.drag += span * float(np.linalg.norm(one))
        size = np.linalg.norm(one)
        if size > 0:
            self.peak = max(self.peak, float(np.linalg.norm(net) / size))
        per_node = np.linalg.norm(a[0], axis=-1).sum()
        if per_node > 0:
            self.local.append(float(np.linalg.norm(net_I, axis=-1).sum() / per_node))
        self.samples += 1


class NodeParticle(Lesson):
    number = 4
    name = "node_particle"
    title = "Node-based against particle-based drag, and the equilibrium correction"
    goal = (
        "Compare drag computed at the nodes with drag computed at the particles, and see "
        "why the particle-based schemes need the equilibrium correction: momentum."
    )
    question = (
        "The particle-based schemes sum the drag on alpha's particles (from beta's grid "
        "velocity) and on beta's particles (from alpha's) separately, each onto the "
        "nodes. Do the two nodal sums cancel, as action and reaction must?"
    )
    choices = {
        "a": "yes, exactly: drag is action and reaction",
        "b": "no: left alone the pair would create momentum, so a correction has to "
        "split the difference",
        "c": "no, but only by round-off: harmless",
    }
    explanation = """
        A node-based scheme computes one force per node from the two phases' nodal velocities,
        mu h^2 (v_beta - v_alpha) for bang-bang (times phi_alpha phi_beta for SVF), and gives
        it to one phase and its negative to the other: action equals reaction at every node.
        A particle-based scheme evaluates the drag where the particles are: at each alpha
        particle from beta's grid velocity interpolated there, spread to the nodes with
        alpha's shape functions, and likewise for beta. The two sums use different particles
        and different weights, so at a node they do not cancel; their sum is a net force on
        the mixture that no physics put there. The equilibrium correction adds -1/2 (f_ab +
        f_ba) to both, so that what is left is equal and opposite, and the total momentum is
        kept to round-off, as the drift column shows.

        Accuracy is a separate question: the particle-based sums see where the particles are
        inside a cell, which helps bang-bang (it no longer counts a whole cell as shared). For
        SVF the particle sum over alpha's particles of phi_beta(x_p) V_p is the node-based
        sum of h^2 phi_alpha phi_beta, the same shared volume, and since each particle's drag
        goes only to the nodes where both phases are present, particle-based SVF is as
        accurate as the node-based one and converges at second order too. Spread over all of
        a particle's nodes instead, the shares at nodes the other phase does not reach were
        lost, an O(h) layer (docs/schemes.md).
    """

    def run(self, ctx):
        over = ctx.pick(
            ["time.output_every=0.01"], ["domain.cells=[32,16]", "time.output_every=0.02"]
        )
        probes = {}

        def probe(v):
            p = probes[v.values["interaction.scheme"]] = OneSidedSums()
            return p

        cmp = ctx.compare(
            "node_particle", "drag_relaxation", [("interaction.scheme", SCHEMES)], over, probe=probe
        )
        m = {"cells": cmp.variants[0].summary["scenario"]["domain"]["cells"], "schemes": {}}
        series = {}
        for s in SCHEMES:
            v = cmp.get(s)
            h = v.history
            pa0 = float(np.linalg.norm(momentum(h, ["alpha"])[0]))
            P = momentum(h, ["alpha", "beta"])
            drift = np.linalg.norm(P - P[0], axis=1) / pa0
            series[s] = (h["time"], drift)
            row = {
                "E_rel": math.sqrt(max(v.metrics["E2_rel.alpha"], 0.0)),
                "drift": float(drift.max()),
                "steps": v.summary["steps"],
                "run_s": v.summary["wall_s"]["run"],
            }
            p = probes[s]
            if s in PARTICLE:
                row.update(
                    measured=p.available and p.samples > 0,
                    net_impulse=float(np.linalg.norm(p.impulse) / pa0),
                    drag_impulse=float(p.drag / pa0),
                    peak_imbalance=p.peak,
                    local_mismatch=float(np.mean(p.local)) if p.local else math.nan,
                    samples=p.samples,
                )
            m["schemes"][s] = row
        with ctx.figure("node_particle", ncols=2, size=(10, 4.2)) as (fig, (ax1, ax2)):
            colors = dict(zip(SCHEMES, ("C3", "C1", "C0", "C2")))
            xs = np.arange(len(SCHEMES))
            ax1.bar(
                xs, [m["schemes"][s]["E_rel"] for s in SCHEMES], color=[colors[s] for s in SCHEMES]
            )
            ax1.set_yscale("log")
            ax1.set_xticks(xs, [s.replace("_", "\n") for s in SCHEMES])
            ax1.set(ylabel="RMS velocity error E / |w0|", title="accuracy")
            for s in SCHEMES:
                t, d = series[s]
                ax2.semilogy(
                    t, np.maximum(d, 1e-18), color=colors[s], lw=1.5, label=f"{s}: drift, corrected"
                )
            for s in PARTICLE:
                r = m["schemes"][s]
                if r.get("measured"):
                    ax2.axhline(
                        r["net_impulse"],
                        color=colors[s],
                        ls="--",
                        lw=1.5,
                        label=f"{s}: uncorrected net impulse",
                    )
            ax2.set(xlabel="t [s]", ylabel="|P(t) - P(0)| / |p_alpha(0)|", title="total momentum")
            ax2.legend(fontsize=7)
            for ax in (ax1, ax2):
                ax.grid(True, which="both", alpha=0.3)
        return m

    def observe(self, m):
        sc = m["schemes"]
        headline = []
        for s in PARTICLE:
            r = sc[s]
            if r.get("measured"):
                headline.append(
                    f"{s}: before the correction the two one-sided sums miss each other node "
                    f"by node by {pct(r['local_mismatch'])} of the drag (on average); summed "
                    f"over the grid, left in, they would have made {pct(r['net_impulse'])} of "
                    f"the disk's initial momentum out of nothing"
                )
        headline.append(
            "With the correction, every scheme keeps the total momentum: drift "
            + ", ".join(f"{num(sc[s]['drift'])} ({s})" for s in SCHEMES)
        )
        best = min(SCHEMES, key=lambda s: sc[s]["E_rel"])
        headline.append(f"Most accurate: {best} (E = {num(sc[best]['E_rel'])})")
        table = [
            f"{'scheme':<18} {'E / |w0|':>9} {'drift':>9} {'node mismatch':>14} "
            f"{'net impulse':>12} {'steps':>6}"
        ]
        for s in SCHEMES:
            r = sc[s]
            loc = pct(r["local_mismatch"]) if r.get("measured") else "-"
            imp = pct(r["net_impulse"]) if r.get("measured") else "-"
            table.append(
                f"{s:<18} {num(r['E_rel']):>9} {num(r['drift']):>9} {loc:>14} "
                f"{imp:>12} {r['steps']:>6}"
            )
        table.append(
            "(drift, net impulse: over the disk's initial momentum; node mismatch and "
            "net impulse: the one-sided sums before the correction)"
        )
        findings = []
        kept = all(sc[s]["drift"] < TOL for s in SCHEMES)
        findings.append(
            Finding(
                "momentum_kept",
                (
                    "Every scheme keeps the total momentum to round-off (largest drift "
                    f"{num(max(sc[s]['drift'] for s in SCHEMES))} of the disk's momentum)."
                    if kept
                    else "Not every scheme keeps the total momentum: drift "
                    + ", ".join(f"{s} {num(sc[s]['drift'])}" for s in SCHEMES)
                    + "."
                ),
                kept,
            )
        )
        for s in PARTICLE:
            r = sc[s]
            if not r.get("measured"):
                findings.append(
                    Finding(
                        f"imbalance_{s}",
                        f"{s}: this engine does not expose "
                        "the one-sided sums (Simulation.gpf), so their "
                        "imbalance was not measured.",
                        False,
                    )
                )
                continue
            local = r["local_mismatch"] > 0.01
            big = r["net_impulse"] > 1e-3
            findings.append(
                Finding(
                    f"imbalance_{s}",
                    f"{s}: the one-sided sums do not cancel at the nodes: they miss each other by "
                    f"{pct(r['local_mismatch'])} of the drag, node by node; "
                    + (
                        f"summed over the grid, their net force would have added "
                        f"{pct(r['net_impulse'])} of the disk's initial momentum. The correction is "
                        f"what keeps the momentum."
                        if big
                        else f"over the whole grid the misses nearly cancel (net impulse "
                        f"{pct(r['net_impulse'])} of the disk's momentum), but each node would "
                        f"still push the mixture: the correction makes every node's pair of forces "
                        f"equal and opposite."
                    )
                    if local
                    else f"{s}: the one-sided sums nearly cancel here, node by node "
                    f"({pct(r['local_mismatch'])} of the drag) and in total "
                    f"({pct(r['net_impulse'])} of the disk's momentum).",
                    local,
                )
            )
        # what the explanation teaches: the particle sums help bang-bang (a smaller error than
        # its node-based form), and leave SVF as accurate as node-based SVF (within 5%)
        for node, part in (("bangbang_node", "bangbang_particle"), ("svf_node", "svf_particle")):
            family = node.split("_")[0]
            en, ep = sc[node]["E_rel"], sc[part]["E_rel"]
            ok = (
                (ep < en if family == "bangbang" else abs(ep / en - 1.0) <= 0.05)
                if math.isfinite(en) and math.isfinite(ep) and en > 0
                else False
            )
            findings.append(
                Finding(
                    f"accuracy_{family}",
                    f"{family}: the particle-based error is {compared(ep, en)} "
                    f"{'as' if compared(ep, en).startswith('about') else 'than'} the node-based "
                    f"({num(ep)} against {num(en)})"
                    + (
                        (
                            ": the particle sums see where the particles are in a cell."
                            if ok
                            else ": the particle sums did not help here."
                        )
                        if family == "bangbang"
                        else (
                            ": the same shared volume either way."
                            if ok
                            else ": more than 5% apart, although the shared volume is the same."
                        )
                    ),
                    ok,
                )
            )
        svf = ("svf_node", "svf_particle")
        gap = abs(sc["svf_particle"]["E_rel"] / sc["svf_node"]["E_rel"] - 1.0)
        findings.append(
            Finding(
                "best",
                f"SVF is the most accurate, node-based and particle-based alike (E = "
                f"{num(sc['svf_node']['E_rel'])} and {num(sc['svf_particle']['E_rel'])}, "
                f"{pct(gap)} apart)."
                if best in svf and gap < 0.05
                else f"Here {best} is the most accurate (E = {num(sc[best]['E_rel'])}), and the "
                f"two SVF schemes are {pct(gap)} apart.",
                best in svf and gap < 0.05,
            )
        )
        imp = [sc[s]["net_impulse"] for s in PARTICLE if sc[s].get("measured")]
        answer = None
        if imp:
            loc = max(sc[s]["local_mismatch"] for s in PARTICLE if sc[s].get("measured"))
            answer = "b" if max(imp) > 1e-3 or loc > 0.01 else "c" if loc > 1e-12 else "a"
        return Observation(headline, table, findings, answer)

    def extend(self, m):
        return Extension(
            "Put the disk wholly inside the other phase, where node-based SVF sums the shared "
            "volume exactly; compare the node-based and particle-based SVF there:",
            "sandbox compare drag_relaxation_inside --vary interaction.scheme=svf_node,"
            "svf_particle --video inside.mp4",
        )


LESSON = NodeParticle()

if __name__ == "__main__":
    raise SystemExit(main(LESSON))

"""Lesson 2: drag pulls the phases together.

The disk and strip of lesson 1, now coupled by drag (svf_node), with mu = 1 and mu = 5 side by
side: their relative velocity decays as exp(-t / tau), tau = m_a m_b / (mu V (m_a + m_b))
(docs/theory/references.md#rigid-bodies-coupled-by-drag). Measured: the fitted tau of each run
against the analytic one, the RMS error against the rigid-body solution, how much faster mu = 5
relaxes, and whether the fitted tau is the one with the volume the two bodies share or the one with
the disk's whole volume.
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
    fit_decay,
    main,
    num,
    pct,
    ratio,
    relative_speed,
    velocity,
)

MUS = (1, 5)


class Drag(Lesson):
    number = 2
    name = "drag"
    title = "Drag pulls the phases together"
    goal = (
        "See drag relax the relative velocity of two phases as exp(-t / tau), the simulation "
        "beside the analytic solution, and how tau depends on the drag coefficient mu."
    )
    question = (
        "The disk moves right through the strip, which moves left; drag (mu) brings them "
        "to one velocity. Raise mu from 1 to 5: how much sooner do they get there?"
    )
    choices = {
        "a": "no sooner: the total momentum sets the final velocity, not mu",
        "b": "about sqrt(5) = 2.2 times sooner",
        "c": "5 times sooner: tau is proportional to 1 / mu",
        "d": "25 times sooner",
    }
    explanation = """
        Drag is a force per unit of shared volume, mu (v_beta - v_alpha). On the two bodies it
        acts equal and opposite, so the centre-of-mass velocity stays (here zero, plus g t with
        gravity) and only the relative velocity w = v_alpha - v_beta changes: m_a m_b / (m_a +
        m_b) dw/dt = -mu V w, an exponential decay with tau = m_a m_b / (mu V (m_a + m_b)). Five
        times the drag coefficient is a fifth of the relaxation time; the final velocity is the
        same. In the sandbox the shared volume V comes from the smooth volume fractions of the
        two phases at the nodes (svf_node), and the exchange at each node is integrated exactly,
        so even a stiff drag (a large mu, a low permeability) is stable at the time step the
        materials need.

        In soil mechanics mu is set by the permeability: mu = n^2 gamma_w / k (mixture form),
        so a clay (small k) couples water and skeleton almost rigidly and a gravel (large k)
        lets the water run through; lesson 6 turns that into Darcy's law.
    """

    def run(self, ctx):
        over = ctx.pick(
            ["time.output_every=0.02"],
            ["domain.cells=[32,16]", "time.end=2.0", "time.output_every=0.04"],
        )
        cmp = ctx.compare("drag", "drag_relaxation_mu1", [("interaction.drag", MUS)], over)
        m = {"cells": cmp.variants[0].summary["scenario"]["domain"]["cells"], "runs": {}}
        curves = []
        for mu in MUS:
            v = cmp.get(str(mu))
            h = v.history
            t = h["time"]
            w = relative_speed(h, "alpha", "beta")
            tau = float(v.metrics["tau"])
            ma, mb = h["alpha.mass"][0], h["beta.mass"][0]
            va0, vb0 = velocity(h, "alpha")[0], velocity(h, "beta")[0]
            vc = (ma * va0[0] + mb * vb0[0]) / (ma + mb)
            w_ref = w[0] * np.exp(-t / tau)
            # the volume drag acts on: the one the analytic tau implies (the two bodies'
            # overlap, docs/theory/references.md#rigid-bodies-coupled-by-drag), against the disk's
            # whole volume
            mu_v = float(v.values["interaction.drag"])
            shared = ma * mb / (mu_v * tau * (ma + mb))
            rho_a = next(p for p in v.summary["scenario"]["phases"] if p["name"] == "alpha")[
                "material"
            ]["density"]
            disk = ma / rho_a
            m["runs"][str(mu)] = {
                "mu": mu,
                "tau_analytic": tau,
                "tau_fitted": fit_decay(t, w),
                "E_rel": math.sqrt(max(v.metrics["E2_rel.alpha"], 0.0)),
                "left_simulated": float(w[-1] / w[0]),
                "left_analytic": float(w_ref[-1] / w[0]),
                "t_end": float(t[-1]),
                "steps": v.summary["steps"],
                "final_velocity": float(velocity(h, "alpha")[-1][0]),
                "vc": float(vc),
                "vc_end": float(
                    (ma * velocity(h, "alpha")[-1][0] + mb * velocity(h, "beta")[-1][0]) / (ma + mb)
                ),
                "w0": float(w[0]),
                "V_shared": float(shared),
                "V_disk": float(disk),
                "tau_disk": float(tau * shared / disk),
                "wall_s": v.summary["wall_s"]["total"],
            }
            curves.append((mu, t, w / w[0], w_ref / w[0], h, vc, ma, mb, tau))
        with ctx.figure("relaxation", ncols=2, size=(10, 4)) as (fig, (ax1, ax2)):
            for (mu, t, wr, wref, h, vc, ma, mb, tau), color in zip(curves, ("C0", "C3")):
                ax1.semilogy(t, wr, color=color, lw=2, label=f"mu = {mu}: simulated")
                ax1.semilogy(t, wref, "k--", lw=1)
                wa = (h["alpha.vx"][0] - h["beta.vx"][0]) * np.exp(-t / tau)
                ax2.plot(t, h["alpha.vx"], color=color, lw=2, label=f"mu = {mu}: alpha, beta")
                ax2.plot(t, h["beta.vx"], color=color, lw=2)
                ax2.plot(t, vc + mb / (ma + mb) * wa, "k--", lw=1)
                ax2.plot(t, vc - ma / (ma + mb) * wa, "k--", lw=1)
            ax1.set(
                xlabel="t [s]",
                ylabel="|v_alpha - v_beta| / |w0|",
                title="relative velocity (dashed: exp(-t / tau))",
            )
            ax2.set(
                xlabel="t [s]",
                ylabel="vx [m/s]",
                title="each phase's mean velocity (dashed: analytic)",
            )
            ax1.legend()
            ax2.legend()
            ax1.grid(True, which="both", alpha=0.3)
            ax2.grid(True, alpha=0.3)
        return m

    def observe(self, m):
        r1, r5 = m["runs"]["1"], m["runs"]["5"]
        speedup = ratio(r1["tau_fitted"], r5["tau_fitted"])
        headline = [
            f"mu = {r['mu']}: the relative velocity fell to {pct(r['left_simulated'])} "
            f"of its start by t = {num(r['t_end'])} (analytic {pct(r['left_analytic'])});"
            f" fitted tau {num(r['tau_fitted'])} s against the analytic "
            f"{num(r['tau_analytic'])} s"
            for r in (r1, r5)
        ]
        headline.append(
            f"mu = 5 relaxes {num(speedup)} times faster than mu = 1 "
            f"(analytic: {num(ratio(r1['tau_analytic'], r5['tau_analytic']))})"
        )
        table = [
            f"{'mu':>4} {'tau analytic':>13} {'tau fitted':>11} {'RMS error E/|w0|':>17} "
            f"{'steps':>7}"
        ]
        table += [
            f"{r['mu']:>4} {num(r['tau_analytic']):>13} {num(r['tau_fitted']):>11} "
            f"{num(r['E_rel']):>17} {r['steps']:>7}"
            for r in (r1, r5)
        ]
        findings = []
        for r in (r1, r5):
            off = ratio(r["tau_fitted"], r["tau_analytic"]) - 1
            close = r["E_rel"] < 0.05 and abs(off) < 0.1
            findings.append(
                Finding(
                    f"analytic_mu{r['mu']}",
                    (
                        f"mu = {r['mu']}: the simulation follows the analytic solution: RMS velocity "
                        f"error {pct(r['E_rel'])} of the initial relative velocity"
                        if close
                        else f"mu = {r['mu']}: the simulation misses the analytic solution: RMS velocity "
                        f"error {pct(r['E_rel'])} of the initial relative velocity"
                    )
                    + f"; its fitted tau is {pct(abs(off))} "
                    f"{'longer' if off > 0 else 'shorter'} than the analytic one.",
                    close,
                )
            )
        agree = math.isfinite(speedup) and abs(speedup / 5 - 1) < 0.1
        findings.append(
            Finding(
                "speedup",
                f"Five times the drag coefficient relaxed {num(speedup)} times faster"
                + (
                    ": tau is proportional to 1 / mu."
                    if agree
                    else ", not the 5 times that tau ~ 1 / mu says."
                ),
                agree,
            )
        )

        # drag acts where the phases share the space: the fitted tau is nearer the one with the
        # shared volume (the analytic tau) than the one with the disk's whole volume, on a log
        # scale; a learner who takes the disk's volume for V predicts the second
        def nearer_shared(r):
            tf, ts, td = r["tau_fitted"], r["tau_analytic"], r["tau_disk"]
            if not all(math.isfinite(x) and x > 0 for x in (tf, ts, td)):
                return False
            return abs(math.log(tf / ts)) < abs(math.log(tf / td))

        shared = all(nearer_shared(r) for r in (r1, r5))
        taus = "; ".join(
            f"mu = {r['mu']}: fitted {num(r['tau_fitted'])} s, with the shared volume "
            f"{num(r['tau_analytic'])} s, with the disk's {num(r['tau_disk'])} s"
            for r in (r1, r5)
        )
        findings.append(
            Finding(
                "shared_volume",
                (
                    f"Drag acts on the volume the two phases share ({num(r1['V_shared'])} m^2), "
                    f"not on the disk's whole volume ({num(r1['V_disk'])} m^2): the fitted tau is "
                    f"nearer the one with the shared volume ({taus})."
                    if shared
                    else f"The fitted tau is not nearer the one with the shared volume "
                    f"({num(r1['V_shared'])} m^2) than the one with the disk's whole volume "
                    f"({num(r1['V_disk'])} m^2): {taus}. The drag here acts as if more than the "
                    f"overlap were shared."
                ),
                shared,
            )
        )
        answer = None
        if math.isfinite(speedup) and speedup > 0:
            options = {"a": 1.0, "b": math.sqrt(5), "c": 5.0, "d": 25.0}
            answer = min(options, key=lambda k: abs(math.log(speedup / options[k])))
        return Observation(headline, table, findings, answer)

    def extend(self, m):
        return Extension(
            "The same relaxation with the bang-bang scheme, which counts a cell's whole volume "
            "as shared wherever both phases have mass: does it relax faster or slower than the "
            "analytic solution, and by how much (lesson 3 measures it)?",
            "sandbox compare drag_relaxation_mu1 --vary interaction.scheme=svf_node,bangbang_node"
            " --video drag_schemes.mp4",
        )


LESSON = Drag()

if __name__ == "__main__":
    raise SystemExit(main(LESSON))

"""Lesson 5: locking, and what anti-locking costs.

Three comparisons, anti-locking off and on (docs/theory/anti-locking.md): the nearly incompressible
cantilever (nu = 0.49) that sags too little; the stiff fluid with a small elastic-plastic shear
part whose tilted surface freezes; plain water, which levels with anti-locking off, and with the
seed's pure cell average (anti_locking_stabilization=0) keeps sloshing. Measured: the tip
deflection against beam theory, the surface slopes against what a yield stress can hold, and the
residual motion the cure leaves.
"""

from __future__ import annotations

import sys
from pathlib import Path

if __name__ == "__main__":  # run as a script from a checkout: use the sandbox beside lessons/
    _root = Path(__file__).resolve().parents[1]
    if (_root / "sandbox" / "lesson.py").is_file() and str(_root) not in sys.path:
        sys.path.insert(0, str(_root))

from sandbox.lesson import Extension, Finding, Lesson, Observation, main, num, pct, ratio, times  # noqa: E402

OFF_ON = [("anti_locking", ["false", "true"])]
# the default share's price, a residual motion the cure leaves, can show only where the locked
# run has come to rest: its fastest particle under REST_CELLS of a cell per second (an eighth
# of a cell over the full size's 12 s, finer than the surface fit resolves); there a price is
# the cured run moving at least PRICE_FACTOR times as fast, and small below SETTLED m/s
REST_CELLS = 0.01
PRICE_FACTOR = 2.0
SETTLED = 0.05


class Locking(Lesson):
    number = 5
    name = "locking"
    title = "Locking: too stiff a beam, a surface that freezes, and the price of the cure"
    goal = (
        "See MPM lock (a nearly incompressible material on linear hats holds fictitious "
        "stresses), cure it by averaging the volumetric strain per cell, and measure what "
        "the cure leaves behind."
    )
    question = (
        "A nearly incompressible elastic beam (Poisson's ratio 0.49), clamped at one "
        "end, sags under its own weight on linear hats with 2 x 2 particles per cell. "
        "Against beam theory its simulated sag is:"
    )
    choices = {
        "a": "about right: MPM has no mesh to lock",
        "b": "too large: the grid makes the beam soft",
        "c": "too small: the beam locks and is too stiff",
    }
    explanation = """
        A nearly incompressible material must deform at almost constant volume. Each particle
        measures its volume change from the grid velocity gradient, and with linear hats and
        four particles a cell there are more such constraints than the grid has velocities to
        satisfy them: the only motions left that change no particle's volume are too few, and
        the beam resists bending with its bulk modulus instead of its shear modulus. That is
        locking. Anti-locking asks for one volumetric strain per cell (the average over its
        particles) and takes only the pressure from it; the deviatoric stress stays per
        particle. The beam then bends as beam theory says.

        A fluid locks too if it has a shear stiffness: the stiff fluid here has a small
        elastic-plastic shear part, and its tilted surface freezes steeper than its small
        yield stress could hold. A pure pressure fluid has no shear stiffness, nothing to lock
        with: plain water levels with anti-locking off.

        The price: where a material has no shear stiffness, the cell average leaves modes with
        nothing to restore them (the pressure sees only a cell's mean, not how the particles
        move inside it). With the seed's pure average the water keeps sloshing; the sandbox
        gives each particle back a share of its own volumetric strain
        (anti_locking_stabilization, 0.3 by default, for fluids and soils only), which lets
        them settle and still levels the stiff fluid.
    """

    def run(self, ctx):
        beam = ctx.compare(
            "cantilever",
            "cantilever",
            OFF_ON,
            ctx.pick([], ["domain.cells=[20,8]", "time.end=0.75"]),
        )
        stiff = ctx.compare("leveling", "leveling", OFF_ON, ctx.pick([], ["time.end=3"]))
        water = ctx.compare(
            "water_pure_average",
            "leveling_water",
            OFF_ON,
            # the cut-off off: with it (the default) the water parts at zero
            # pressure and keeps a motion of its own (0.021 m/s at t = 4, off),
            # and the lesson compares the average's price alone
            [
                "anti_locking_method=cell_average",
                "anti_locking_stabilization=0",
                "phases.water.material.tension_cutoff=false",
                ctx.pick("time.end=4", "time.end=3"),
            ],
        )
        m = {}
        for key, cmp, names in (
            ("cantilever", beam, ("tip_deflection_ratio", "residual_speed")),
            (
                "leveling",
                stiff,
                ("surface_slope", "yield_slope", "residual_speed", "surface_flatness"),
            ),
            ("water", water, ("surface_slope", "residual_speed", "surface_flatness")),
        ):
            m[key] = {
                "cells": cmp.variants[0].summary["scenario"]["domain"]["cells"],
                "t_end": cmp.variants[0].summary["time"],
            }
            for v in cmp.variants:
                side = "on" if v.values["anti_locking"] == "true" else "off"
                m[key][side] = {n: v.metrics.get(n) for n in names}
                m[key][side]["steps"] = v.summary["steps"]
        m["water"]["stabilization"] = 0.0
        lv_scn = stiff.variants[0].summary["scenario"]["domain"]
        m["leveling"]["h"] = lv_scn["size"][0] / lv_scn["cells"][0]
        m["leveling"]["stabilization"] = stiff.variants[0].summary["scenario"][
            "anti_locking_stabilization"
        ]
        with ctx.figure("locking", ncols=3, size=(12, 4)) as (fig, (ax1, ax2, ax3)):
            c = m["cantilever"]
            ax1.bar(
                [0, 1],
                [c["off"]["tip_deflection_ratio"], c["on"]["tip_deflection_ratio"]],
                color=["C3", "C0"],
            )
            ax1.axhline(1.0, color="k", ls="--", lw=1)
            ax1.set_xticks([0, 1], ["off", "on"])
            ax1.set(ylabel="tip deflection / beam theory", title="cantilever, nu = 0.49")
            lv, wa = m["leveling"], m["water"]
            labels = ["stiff fluid\noff", "stiff fluid\non", "water\noff", "water\non, pure avg"]
            slopes = [
                lv["off"]["surface_slope"],
                lv["on"]["surface_slope"],
                wa["off"]["surface_slope"],
                wa["on"]["surface_slope"],
            ]
            ax2.bar(range(4), slopes, color=["C3", "C0", "C3", "C1"])
            ax2.axhline(
                lv["off"]["yield_slope"],
                color="k",
                ls="--",
                lw=1,
                label="what the yield stress holds",
            )
            ax2.axhline(0.0, color="k", lw=0.5)
            ax2.set_xticks(range(4), labels, fontsize=8)
            ax2.set(
                ylabel="surface slope / initial slope",
                title=f"free surface at t = {num(lv['t_end'])} / {num(wa['t_end'])} s",
            )
            ax2.legend(fontsize=8)
            speeds = [
                lv["off"]["residual_speed"],
                lv["on"]["residual_speed"],
                wa["off"]["residual_speed"],
                wa["on"]["residual_speed"],
            ]
            ax3.bar(range(4), [max(s, 1e-6) for s in speeds], color=["C3", "C0", "C3", "C1"])
            ax3.set_yscale("log")
            ax3.set_xticks(range(4), labels, fontsize=8)
            ax3.set(ylabel="largest particle speed at the end [m/s]", title="residual motion")
            for ax in (ax1, ax2, ax3):
                ax.grid(True, axis="y", alpha=0.3)
        return m

    def observe(self, m):
        c, lv, wa = m["cantilever"], m["leveling"], m["water"]
        off_r, on_r = c["off"]["tip_deflection_ratio"], c["on"]["tip_deflection_ratio"]
        ys = lv["off"]["yield_slope"]
        headline = [
            f"Cantilever: it sags {num(off_r)} of the beam-theory deflection with anti-locking "
            f"off, {num(on_r)} with it on",
            f"Stiff fluid: its surface keeps {num(lv['off']['surface_slope'])} of its initial "
            f"slope off (its yield stress can hold {num(ys)}), {num(lv['on']['surface_slope'])} "
            f"on, at t = {num(lv['t_end'])} s",
            f"Plain water, off: the surface keeps {num(wa['off']['surface_slope'])} of its "
            f"slope; with the pure cell average it still moves at "
            f"{num(wa['on']['residual_speed'])} m/s at t = {num(wa['t_end'])} s (off: "
            f"{num(wa['off']['residual_speed'])} m/s)",
        ]
        table = [
            f"{'scene':<34} {'off':>9} {'on':>9}",
            f"{'cantilever tip / beam theory':<34} {num(off_r):>9} {num(on_r):>9}",
            f"{'stiff fluid surface slope':<34} {num(lv['off']['surface_slope']):>9} "
            f"{num(lv['on']['surface_slope']):>9}",
            f"{'stiff fluid residual speed [m/s]':<34} "
            f"{num(lv['off']['residual_speed']):>9} {num(lv['on']['residual_speed']):>9}",
            f"{'water surface slope (pure avg on)':<34} "
            f"{num(wa['off']['surface_slope']):>9} {num(wa['on']['surface_slope']):>9}",
            f"{'water residual speed (pure avg on)':<34} "
            f"{num(wa['off']['residual_speed']):>9} {num(wa['on']['residual_speed']):>9}",
            f"(surface slope: the fitted final slope over the initial one; the stiff fluid "
            f"on uses the default share {num(lv['stabilization'])})",
        ]
        findings = []
        locks = off_r < 0.75
        findings.append(
            Finding(
                "beam_locks",
                (
                    f"Anti-locking off, the beam sags only {pct(off_r)} of what beam theory says: it "
                    f"locks, {num(1 / off_r, 2)} times too stiff."
                    if locks
                    else f"Anti-locking off, the beam sags {pct(off_r)} of beam theory: it does not lock "
                    f"visibly at this size."
                ),
                locks,
            )
        )
        cured = abs(on_r - 1) < abs(off_r - 1) and 0.85 <= on_r <= 1.2
        findings.append(
            Finding(
                "beam_cured",
                (
                    f"Anti-locking on, it sags {pct(on_r)} of beam theory: the cell average cures the "
                    f"locking."
                    if cured
                    else f"Anti-locking on, it sags {pct(on_r)} of beam theory (off: {pct(off_r)}): "
                    f"{'closer to' if abs(on_r - 1) < abs(off_r - 1) else 'no closer to'} beam theory, "
                    f"not within 15% of it."
                ),
                cured,
            )
        )
        s_off, s_on = lv["off"]["surface_slope"], lv["on"]["surface_slope"]
        frozen = s_off > 1.5 * ys
        findings.append(
            Finding(
                "fluid_freezes",
                (
                    f"Anti-locking off, the stiff fluid's surface stops at {num(s_off)} of its initial "
                    f"slope, {times(ratio(s_off, ys))} steeper than its yield stress can hold "
                    f"({num(ys)}): locked stresses hold it."
                    if frozen
                    else f"Anti-locking off, the stiff fluid's surface falls to {num(s_off)} of its slope, "
                    f"within 1.5 times what its yield stress holds ({num(ys)}): no visible locking."
                ),
                frozen,
            )
        )
        levels = s_on < s_off / 3
        findings.append(
            Finding(
                "fluid_levels",
                (
                    f"Anti-locking on, it levels to {num(s_on)} of its slope, {times(ratio(s_off, s_on))}"
                    f" flatter than off."
                    if levels
                    else f"Anti-locking on, its slope is {num(s_on)} against {num(s_off)} off: not much "
                    f"flatter."
                ),
                levels,
            )
        )
        w_off = wa["off"]["surface_slope"]
        water = abs(w_off) < 0.1
        findings.append(
            Finding(
                "water_does_not_lock",
                (
                    f"Plain water needs no cure: with anti-locking off its surface levels to "
                    f"{num(w_off)} of its slope (the stiff fluid off: {num(s_off)})."
                    if water
                    else f"Plain water with anti-locking off keeps {num(w_off)} of its slope here: at this "
                    f"size it does not level either."
                ),
                water,
            )
        )
        spd_pure, spd_off = wa["on"]["residual_speed"], wa["off"]["residual_speed"]
        price = spd_pure > 5 * max(spd_off, 1e-12)
        findings.append(
            Finding(
                "price_pure_average",
                (
                    f"The price of the pure average: the water still moves at {num(spd_pure)} m/s at "
                    f"t = {num(wa['t_end'])} s, {times(ratio(spd_pure, spd_off))} its speed with "
                    f"anti-locking off ({num(spd_off)} m/s), its surface at "
                    f"{num(wa['on']['surface_slope'])} of the initial slope: modes with nothing to "
                    f"restore them."
                    if price
                    else f"The pure average leaves the water moving at {num(spd_pure)} m/s against "
                    f"{num(spd_off)} m/s off: no clear price at this length of run."
                ),
                price,
            )
        )
        r_on, r_off = lv["on"]["residual_speed"], lv["off"]["residual_speed"]
        rest = REST_CELLS * lv["h"]
        if r_off < rest:  # the locked run is at rest: a price can show, and is judged
            price = PRICE_FACTOR * r_off < r_on < SETTLED
            findings.append(
                Finding(
                    "price_default_share",
                    f"With the default share ({num(lv['stabilization'])} of each particle's own "
                    f"strain) the stiff fluid moves at {num(r_on)} m/s at t = {num(lv['t_end'])} "
                    f"s, against {num(r_off)} m/s off (at rest: under {num(rest)} m/s, "
                    f"{pct(REST_CELLS)} of a cell a second)"
                    + (
                        f": a small residual motion, {times(ratio(r_on, r_off))} the locked run's, "
                        f"is what the cure still leaves."
                        if price
                        else ": it has not settled."
                        if r_on >= SETTLED
                        else f": no price shows, the cured run moves less than {PRICE_FACTOR:g} "
                        f"times as fast as the locked one."
                    ),
                    price,
                )
            )
        else:
            table.append(
                f"(the default share's price is not judged at t = {num(lv['t_end'])} s: the locked "
                f"stiff fluid still moves at {num(r_off)} m/s, above the {num(rest)} m/s, "
                f"{pct(REST_CELLS)} of a cell a second, under which a price could show)"
            )
        answer = "c" if off_r < 0.85 else "b" if off_r > 1.15 else "a"
        return Observation(headline, table, findings, answer)

    def extend(self, m):
        return Extension(
            "Push Poisson's ratio to 0.499: how far does the locked beam sag now, and does the "
            "J-bar projection (anti_locking_method=jbar) cure it as the cell average does?",
            "sandbox compare cantilever --vary anti_locking=false,true --set "
            "phases.beam.material.bulk_modulus=1666666.67 --set "
            "phases.beam.material.shear_modulus=3335.557 --set anti_locking_method=jbar "
            "--video beam499.mp4",
        )


LESSON = Locking()

if __name__ == "__main__":
    raise SystemExit(main(LESSON))

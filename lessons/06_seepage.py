"""Lesson 6: seepage, Darcy's law out of drag.

Two scenes (docs/theory/seepage.md and docs/theory/references.md#darcys-permeameter): the
falling-head permeameter, water draining through a fixed porous stone, with the pore-space
continuity (the fluid's volume fraction follows the pore space, the pore pressure acts on both
phases) beside the naive model in which each phase keeps its own volume
(interaction.pore_pressure=false, the volume constraint off in both); and the filter stone, a dry
stone that the water wets and drains through, anti-locking off and on, and again with its particles
jittered until the front is half-way down. Measured: the drainage rate against Darcy's (judged
within 5%), the saturation, the pressure field, and on the jittered stone the wetting front (even by
symmetry on the regular seeding) and the surface.
"""

from __future__ import annotations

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
    num,
    pct,
    ratio,
    times,
)

# Darcy's rate is the target of both Darcy findings within DARCY_BAND (the project's target for
# the drainage rate, stated before measuring); the wetting front is even where its spread is
# below a quarter of a cell, the particle spacing of the filter stone's 4 x 4 water: the lowest
# particle of a column cannot place the front finer than that
DARCY_BAND = 0.05
FRONT_CELLS = 0.25
# the front is judged on the filter stone with its particles jittered (numerics.seed_jitter,
# as the verification's filter_stone_jitter): on the regular seeding it is even by symmetry;
# the run ends once the front has passed half the stone (about t = 0.45)
JITTER = 0.3
JITTER_END = 1.0


def _box(phase: dict) -> tuple[float, float]:
    """Bottom and top of a phase's (box) bodies."""
    ys = [y for b in phase["bodies"] for y in (b["min"][1], b["max"][1])]
    return min(ys), max(ys)


def falling_head(scn: dict, t):
    """Darcy's outflow volume per unit width of the permeameter, from t = 0: the head h + L
    falls as exp(-k t / L) while water stands above the stone (h the depth above it)."""
    phases = {p["name"]: p for p in scn["phases"]}
    z0, z1 = _box(phases["stone"])
    L, h0 = z1 - z0, _box(phases["water"])[1] - z1
    k = scn["interaction"]["hydraulic_conductivity"] or float("nan")  # [m/s]
    out = (h0 + L) * (1 - np.exp(-k * np.asarray(t) / L))
    return np.minimum(out, h0), k, L, h0


def jittered(cmp) -> dict:
    """The wetting front and surface of the jittered filter stone, off and on, with the cell
    size and the stone's thickness that the front's spread is judged by."""
    out = {}
    for v in cmp.variants:
        side = "on" if v.values["anti_locking"] == "true" else "off"
        out[side] = {
            n: v.metrics.get(n)
            for n in ("penetration_spread", "penetration_time", "surface_flatness")
        }
        scn = v.summary["scenario"]
        z0, z1 = _box(next(p for p in scn["phases"] if p["name"] == "stone"))
        out.update(
            cells=scn["domain"]["cells"],
            h=scn["domain"]["size"][0] / scn["domain"]["cells"][0],
            L=z1 - z0,
            seed_jitter=scn["numerics"]["seed_jitter"],
        )
    return out


def front_even(jit: dict) -> tuple[bool, float]:
    """Whether the jittered stone's front is even on both sides (its spread, over the stone's
    thickness, below FRONT_CELLS of a cell), and that bound over the thickness."""
    bound = FRONT_CELLS * jit["h"] / jit["L"]
    spreads = [jit[s]["penetration_spread"] for s in ("off", "on")]
    ok = all(x is not None and np.isfinite(x) and x < bound for x in spreads)
    return ok, bound


class Seepage(Lesson):
    number = 6
    name = "seepage"
    title = "Seepage: Darcy's law out of drag"
    goal = (
        "See water drain through a porous stone at Darcy's rate when its volume fraction "
        "follows the pore space, measure what a model without that continuity gets wrong, "
        "and watch a dry stone wet, anti-locking off and on."
    )
    question = (
        "Switch the pore-space continuity off: each water particle keeps its own "
        "volume, so in the stone the water claims all the space, not the pores "
        "(interaction.pore_pressure=false). How fast does it drain through the stone?"
    )
    choices = {
        "a": "at Darcy's rate still: the drag coefficient is Darcy's",
        "b": "faster than Darcy",
        "c": "slower than Darcy",
    }
    explanation = """
        Darcy's law is drag in equilibrium: in steady seepage the pore water's weight and its
        pressure gradient, n (rho_w g - grad p) per unit of mixture volume, are balanced by
        the drag of the skeleton, mu (v_w - v_s). With mu = n^2 gamma_w / k that is the flux
        q = n (v_w - v_s) = -k grad H, H the hydraulic head: the conversions from k to mu
        (docs/theory/seepage.md#darcy-from-drag) are made so that this holds. But only if the water
        in the stone fills the pores and no more: its volume fraction must be n, its continuity that
        of n rho_w, and the pore pressure must act on the skeleton with the share 1 - n. Then the
        water speeds up by 1 / n as it enters the stone, and the drainage follows the falling-head
        solution.

        The naive model lets each water particle keep its own volume: entering the stone, the
        water takes a fraction 1 instead of n, over-fills the pores (saturation above 1), and
        the drag, computed with that fraction, lets it through at k i / n with SVF (2.5 times
        Darcy at n = 0.4) or k i / n^2 with bang-bang. A penalty on over-filling (the volume
        constraint) pushes over-filled water back out of the pores, but a penalty is not the
        continuity: whether the water then drains at Darcy's rate is the extension's question.

        The filter stone starts dry: the water wets it from the top (on the stone seeded with
        jittered particles, where no symmetry keeps it level, the Observe lines say how evenly
        the front moves down), and once it runs out of the open bottom the stone drains at the
        rate they give. The
        seed reported an uneven front and a surface that does not level without anti-locking;
        with the pore-fluid model and the stabilised cell average the sandbox measures what
        the Observe lines say. What anti-locking does cure here is the pressure: off, the
        water's particle pressures are salt and pepper about the seepage solution (hydrostatic
        in the pool, falling linearly through the stone to zero at the outlet); on, a fluid's
        volumetric strain is smoothed and stored (anti_locking_method auto: smoothed for a
        fluid), and the pressure a learner colours by is that solution.
    """

    def run(self, ctx):
        perm = ctx.compare(
            "permeameter",
            "permeameter",
            [("interaction.pore_pressure", ["true", "false"])],
            ["interaction.volume_constraint=false", ctx.pick("time.end=4", "time.end=2")],
        )
        filt = ctx.compare(
            "filter_stone",
            "filter_stone",
            [("anti_locking", ["false", "true"])],
            ctx.pick([], ["time.end=2.5"]),
        )
        jit = ctx.compare(
            "filter_stone_jitter",
            "filter_stone",
            [("anti_locking", ["false", "true"])],
            [f"numerics.seed_jitter={JITTER}", f"time.end={JITTER_END}"],
            video=False,
        )
        m = {"permeameter": {}, "filter_stone": {}, "filter_stone_jitter": jittered(jit)}
        curves = {}
        for v in perm.variants:
            side = "pore" if v.values["interaction.pore_pressure"] == "true" else "naive"
            scn = v.summary["scenario"]
            rho = next(ph for ph in scn["phases"] if ph["name"] == "water")["material"]["density"]
            W = scn["domain"]["size"][0]
            t = v.history["time"]
            out = v.history["water.outflow_mass"] / (rho * W)
            darcy, k, L, h0 = falling_head(scn, t)
            curves[side] = (t, out, darcy)
            m["permeameter"][side] = {
                **{
                    n: v.metrics.get(n)
                    for n in (
                        "darcy_ratio",
                        "drainage_rate",
                        "darcy_rate",
                        "max_saturation",
                        "darcy_ratio_spread",
                    )
                },
                "drained": float(out[-1]),
                "darcy_drained": float(darcy[-1]),
                "t_end": float(t[-1]),
                "steps": v.summary["steps"],
            }
            m["permeameter"].update(
                k=k,
                L=L,
                h0=h0,
                cells=scn["domain"]["cells"],
                porosity=scn["interaction"]["porosity"],
                scheme=scn["interaction"]["scheme"],
            )
        for v in filt.variants:
            side = "on" if v.values["anti_locking"] == "true" else "off"
            m["filter_stone"][side] = {
                n: v.metrics.get(n)
                for n in (
                    "drainage_rate",
                    "darcy_rate",
                    "darcy_ratio",
                    "surface_flatness",
                    "penetration_spread",
                    "penetration_time",
                    "max_saturation",
                    "pressure_field_error",
                    "pressure_scatter.water",
                )
            }
            m["filter_stone"][side]["steps"] = v.summary["steps"]
            m["filter_stone"]["cells"] = v.summary["scenario"]["domain"]["cells"]
            m["filter_stone"]["t_end"] = v.summary["time"]
            scn = v.summary["scenario"]
            rho = next(ph for ph in scn["phases"] if ph["name"] == "water")["material"]["density"]
            curves["filter_" + side] = (
                v.history["time"],
                v.history["water.outflow_mass"] / (rho * scn["domain"]["size"][0]),
            )
        with ctx.figure("seepage", ncols=2, size=(10, 4.2)) as (fig, (ax1, ax2)):
            for side, color, label in (
                ("pore", "C0", "pore-space continuity"),
                ("naive", "C3", "naive (each phase its own volume)"),
            ):
                t, out, darcy = curves[side]
                ax1.plot(t, out, color=color, lw=2, label=label)
            ax1.plot(*curves["pore"][::2], "k--", lw=1.2, label="Darcy, falling head")
            ax1.set(
                xlabel="t [s]",
                ylabel="water out per unit width [m^2]",
                title="permeameter: outflow",
            )
            for side, color in (("off", "C3"), ("on", "C0")):
                t, out = curves["filter_" + side]
                ax2.plot(t, out, color=color, lw=2, label=f"anti_locking={side == 'on'}")
            ax2.set(
                xlabel="t [s]",
                ylabel="water out per unit width [m^2]",
                title="filter stone (dry at the start): outflow",
            )
            for ax in (ax1, ax2):
                ax.grid(True, alpha=0.3)
                ax.legend(fontsize=8)
        return m

    def observe(self, m):
        p, f = m["permeameter"], m["filter_stone"]
        pore, naive = p["pore"], p["naive"]
        n = p["porosity"]
        f_off = ratio(f["off"]["drainage_rate"], f["off"]["darcy_rate"])
        f_on = ratio(f["on"]["drainage_rate"], f["on"]["darcy_rate"])
        headline = [
            f"Permeameter, pore-space continuity: drains at {num(pore['darcy_ratio'])} of "
            f"Darcy's rate; the naive model at {num(naive['darcy_ratio'])} of it, with the "
            f"pores {num(naive['max_saturation'])} times full",
            f"By t = {num(pore['t_end'])} s: {num(pore['drained'])} m^2 of water out (per unit "
            f"width) with the continuity, {num(naive['drained'])} naive; Darcy from t = 0: "
            f"{num(pore['darcy_drained'])}",
            f"Filter stone (dry): drains at {num(f_off)} (off) and {num(f_on)} (on) of "
            f"Darcy's rate; surface roughness {num(f['off']['surface_flatness'])} off, "
            f"{num(f['on']['surface_flatness'])} on",
            f"Filter stone's pressure against the 1-D seepage solution: RMS error "
            f"{num(f['off']['pressure_field_error'])} of rho_w g h0 off, "
            f"{num(f['on']['pressure_field_error'])} with anti-locking",
        ]
        table = [
            f"{'permeameter':<30} {'continuity':>11} {'naive':>9}",
            f"{'drainage / Darcy':<30} {num(pore['darcy_ratio']):>11} "
            f"{num(naive['darcy_ratio']):>9}",
            f"{'largest saturation':<30} {num(pore['max_saturation']):>11} "
            f"{num(naive['max_saturation']):>9}",
            f"{'filter stone':<30} {'off':>11} {'on':>9}",
            f"{'drainage / Darcy':<30} {num(f_off):>11} {num(f_on):>9}",
            f"{'surface roughness':<30} {num(f['off']['surface_flatness']):>11} "
            f"{num(f['on']['surface_flatness']):>9}",
            f"{'wetting front spread':<30} {num(f['off']['penetration_spread']):>11} "
            f"{num(f['on']['penetration_spread']):>9}",
            f"{'pressure field error':<30} {num(f['off']['pressure_field_error']):>11} "
            f"{num(f['on']['pressure_field_error']):>9}",
            "(drainage / Darcy: the measured outflow rate over k (h + L) / L once the "
            "start-up is over; roughness: std of the surface height over the mean depth; "
            "front spread: std of the front depth over the stone's thickness; pressure "
            "field error: the RMS of the water's pressure about the seepage solution, "
            "hydrostatic in the pool and linear through the stone, over rho_w g h0)",
        ]
        findings = []
        darcy = abs(pore["darcy_ratio"] - 1) <= DARCY_BAND
        findings.append(
            Finding(
                "darcy",
                (
                    f"With the pore-space continuity the water drains at {pct(pore['darcy_ratio'])} of "
                    f"Darcy's rate k (h + L) / L, within {pct(DARCY_BAND)}: Darcy's law comes out of the "
                    f"drag."
                    if darcy
                    else f"With the pore-space continuity the water drains at {pct(pore['darcy_ratio'])} of "
                    f"Darcy's rate: more than {pct(DARCY_BAND)} off."
                ),
                darcy,
            )
        )
        fast = naive["darcy_ratio"] > 1.25
        slow = naive["darcy_ratio"] < 0.75
        findings.append(
            Finding(
                "naive_fast",
                (
                    f"The naive model drains {times(naive['darcy_ratio'])} as fast as Darcy (k i / n "
                    f"with SVF would be {num(1 / n, 2)} times): "
                    + (
                        f"its water over-fills the stone (largest saturation "
                        f"{num(naive['max_saturation'])}) and the drag lets it through too easily."
                        if naive["max_saturation"] > 1.05
                        else f"the drag, computed with the water's own volume, lets it through too easily "
                        f"(largest saturation {num(naive['max_saturation'])} in the measured window)."
                    )
                    if fast
                    else f"The naive model drains at {pct(naive['darcy_ratio'])} of Darcy's rate here"
                    + (": slower, not faster." if slow else ": about Darcy's.")
                ),
                fast,
            )
        )
        overfill = naive["max_saturation"] > pore["max_saturation"] + 0.2
        findings.append(
            Finding(
                "overfill",
                f"Largest saturation: {num(naive['max_saturation'])} naive against "
                f"{num(pore['max_saturation'])} with the continuity (where the last particles bunch "
                f"at the outlet)" + (": the naive pores over-fill." if overfill else "."),
                overfill,
            )
        )
        ok = [abs(r - 1) <= DARCY_BAND for r in (f_off, f_on)]
        findings.append(
            Finding(
                "filter_darcy",
                f"The filter stone, once wet, drains at {pct(f_off)} (off) and {pct(f_on)} (on) of "
                f"Darcy's rate"
                + (
                    f": Darcy within {pct(DARCY_BAND)} either way."
                    if all(ok)
                    else f": not within {pct(DARCY_BAND)} of Darcy."
                ),
                all(ok),
            )
        )
        j = m["filter_stone_jitter"]
        fo, fn = j["off"]["surface_flatness"], j["on"]["surface_flatness"]
        word = compared(fn, fo, smaller="smoother", larger="rougher", same=0.1)
        findings.append(
            Finding(
                "filter_surface",
                f"On the jittered stone (seed jitter {num(j['seed_jitter'])}) the water's surface "
                f"above it is {word} with anti-locking ({num(fn)} against {num(fo)} off).",
                fn is not None and fo is not None and fn <= fo * 1.1,
            )
        )
        so, sn = j["off"]["penetration_spread"], j["on"]["penetration_spread"]
        even, bound = front_even(j)
        findings.append(
            Finding(
                "front_even",
                (
                    f"On the jittered stone the wetting front moves down evenly either way "
                    f"(spread {num(so)} off, {num(sn)} on, of the stone's thickness, below a "
                    f"quarter cell, {num(bound)}): no uneven penetration to cure here."
                    if even
                    else f"On the jittered stone the wetting front is uneven: spread {num(so)} off, "
                    f"{num(sn)} on, of the stone's thickness, against a quarter cell, {num(bound)}."
                ),
                even,
            )
        )
        eo, en = f["off"]["pressure_field_error"], f["on"]["pressure_field_error"]
        cured = en < 0.1 and en < 0.75 * eo
        findings.append(
            Finding(
                "filter_pressure_field",
                (
                    f"Anti-locking (smooth for the water) gives the seepage field a learner can look "
                    f"at: the pressure's RMS error against it is {num(en)} of rho_w g h0, against "
                    f"{num(eo)} off (the particle noise it cures)."
                    if cured
                    else f"The pressure is not the seepage field with anti-locking either: RMS error "
                    f"{num(en)} of rho_w g h0 on, {num(eo)} off (below 0.1 was the aim)."
                ),
                cured,
            )
        )
        answer = "b" if fast else "c" if slow else "a"
        return Observation(headline, table, findings, answer)

    def extend(self, m):
        return Extension(
            "Give the naive model the volume constraint back (the scene's default): the "
            "penalty keeps the pores from over-filling. Does the water then drain at Darcy's "
            "rate, or at all (darcy_ratio)?",
            "sandbox compare permeameter --vary interaction.pore_pressure=true,false "
            "--video perm_constraint.mp4",
        )


LESSON = Seepage()

if __name__ == "__main__":
    raise SystemExit(main(LESSON))

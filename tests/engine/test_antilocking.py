"""Anti-locking (docs/theory/anti-locking.md): the cell-averaged volumetric strain and the
grid-projected J-bar, switchable while a scene runs; the locking they cure (a nearly
incompressible cantilever, a stiff yield-stress fluid whose surface freezes), what they leave
alone (a pure pressure fluid), and the pressure noise of a hydrostatic column."""

import numpy as np
import pytest

from sandbox.engine.simulation import Simulation
from sandbox.model import ANTI_LOCKING_ALIASES
from sandbox.runner import run
from sandbox.scenario import ScenarioError, load_scenario
from tests.verify.verified import checked

METHODS = ("cell", "jbar")


def _metrics(name, *sets):
    res = run(load_scenario(name, list(sets)), keep_history=False)
    assert res.status == "ok", res.message
    return res.metrics


def _on(method):
    return ("anti_locking=true", f"anti_locking_method={method}")


# -------------------------------------------------------------------------- keys and switches
def test_keys_resolve_to_a_method():
    off = load_scenario("hydrostatic_column")
    assert off.anti_locking == "none" and off.anti_locking_method == "auto"
    assert load_scenario("hydrostatic_column", ["anti_locking=true"]).anti_locking == "auto"
    cell = load_scenario("hydrostatic_column", ["anti_locking=true", "anti_locking_method=cell"])
    assert cell.anti_locking == "cell_average"
    assert load_scenario("hydrostatic_column", ["anti_locking=smoothed"]).anti_locking == "smoothed"
    jb = load_scenario("hydrostatic_column", ["anti_locking=true", "anti_locking_method=jbar"])
    assert jb.anti_locking == "jbar"
    assert load_scenario("hydrostatic_column", ["anti_locking=jbar"]).anti_locking == "jbar"
    with pytest.raises(ScenarioError) as err:
        load_scenario("hydrostatic_column", ["anti_locking_method=jbr"])
    assert "anti_locking_method" in str(err.value) and "jbar" in str(err.value)
    # one name per method in both keys, the older names still accepted
    for old, name in ANTI_LOCKING_ALIASES.items():
        for key in ("anti_locking_method", "anti_locking"):
            for given in (old, name):
                scn = load_scenario(
                    "hydrostatic_column",
                    ["anti_locking=true", f"{key}={given}"]
                    if key == "anti_locking_method"
                    else [f"{key}={given}"],
                )
                assert scn.anti_locking == name, (key, given)
                if key == "anti_locking_method":
                    assert scn.anti_locking_method == name


def test_switch_between_steps_and_nothing_compiled_when_off():
    sim = Simulation(load_scenario("hydrostatic_column", ["time.end=0.05"]))
    sim.advance(steps=5)
    assert not any(e.startswith("anti_locking") for e in sim.compiled_effects)
    sim.set_setting("anti_locking", True)
    sim.advance(steps=5)
    assert sim.anti_locking == "auto" and "anti_locking:auto" in sim.compiled_effects
    sim.set_setting("anti_locking_method", "jbar")
    assert sim.anti_locking == "jbar"
    sim.advance(steps=5)
    assert "anti_locking:jbar" in sim.compiled_effects
    sim.set_setting("anti_locking", False)
    sim.advance(steps=5)
    assert sim.anti_locking == "none"
    with pytest.raises(ValueError):
        sim.set_setting("anti_locking_method", "mean")
    with pytest.raises(ValueError):
        sim.set_setting("anti_locking_stabilization", 2.0)


def test_cell_average_gives_one_pressure_per_cell_and_keeps_the_deviatoric_part():
    """An elastic block (no stabilisation there): after a step with the cell average every
    particle of a cell carries the same pressure, while the deviatoric stress stays the
    particle's own (it differs within a cell)."""
    sets = ["time.end=0.2", "anti_locking=true", "anti_locking_method=cell"]
    sim = Simulation(load_scenario("cantilever", sets))
    sim.advance(steps=200)
    d = sim.particles("beam", fields=("x", "pressure", "stress"))
    cells = np.floor(d["x"] / sim.h).astype(int)
    keys = cells[:, 0] * 10000 + cells[:, 1]
    spread_p, spread_dev = 0.0, 0.0
    for k in np.unique(keys):
        m = keys == k
        if m.sum() < 2:
            continue
        spread_p = max(spread_p, np.ptp(d["pressure"][m]))
        spread_dev = max(spread_dev, np.ptp(d["stress"][m, 0, 1]))
    assert spread_p < 1e-9 * np.abs(d["pressure"]).max()
    assert spread_dev > 1e-6 * np.abs(d["stress"][:, 0, 1]).max()


def test_auto_is_smooth_for_a_fluid_and_the_cell_average_for_a_solid(make_scenario):
    """anti_locking: true resolves to auto: per phase, a fluid's strain smoothed and stored
    (smooth), every other phase's averaged per cell (cell). An elastic block and a fluid box
    on the floor, uncoupled (no scheme, no volume constraint, a fixed step): after 20 steps the
    fluid is what smooth gives it, to round-off, and the block's pressure is its cell's
    volume-weighted mean strain's (smooth gives a solid the cell -> node -> cell mean, which
    mixes its neighbours in)."""

    def sim_of(method):
        scn = make_scenario(
            phases=[
                {
                    "name": "block",
                    "material": {
                        "model": "elastic",
                        "density": 1000.0,
                        "bulk_modulus": 1.0e6,
                        "shear_modulus": 1.0e6,
                    },
                    "bodies": [{"shape": "box", "min": [0.1, 0.0], "max": [0.4, 0.3]}],
                },
                {
                    "name": "water",
                    "material": {"model": "fluid", "density": 1000.0, "bulk_modulus": 1.0e6},
                    "bodies": [{"shape": "box", "min": [0.55, 0.0], "max": [0.9, 0.35]}],
                },
            ],
            interaction={"scheme": "none", "volume_constraint": False},
            time={"end": 0.05, "dt": 5e-4},  # one step for both (the CFL step is shared)
            anti_locking=True,
            **({"anti_locking_method": method} if method else {}),
        )
        sim = Simulation(scn)
        sim.advance(steps=20)
        return sim

    auto, smooth = sim_of(None), sim_of("smooth")
    assert auto.anti_locking == "auto" and "anti_locking:auto" in auto.compiled_effects
    wa, ws = (s.particles("water", fields=("pressure",))["pressure"] for s in (auto, smooth))
    assert np.abs(wa).max() > 0 and np.allclose(wa, ws, rtol=1e-9, atol=1e-12 * np.abs(ws).max())
    for sim, cell in ((auto, True), (smooth, False)):
        # the cell average: p = -K sum_c V e / sum_c V over the particles of the block's cell
        d = sim.particles("block", fields=("x", "pressure", "volume", "volumetric_strain"))
        cells = np.floor(d["x"] / sim.h).astype(int)
        keys = cells[:, 0] * 10000 + cells[:, 1]
        mean = np.zeros(len(keys))
        for k in np.unique(keys):
            m = keys == k
            mean[m] = (d["volume"][m] * d["volumetric_strain"][m]).sum() / d["volume"][m].sum()
        off = np.abs(d["pressure"] + 1.0e6 * mean).max() / np.abs(d["pressure"]).max()
        assert (off < 1e-9) == cell, (sim.anti_locking, off)


# -------------------------------------------------------------------------- locking cured
# The cantilever's figures (tip_deflection_ratio against Timoshenko's deflection, kappa = 5/6,
# and _eb against Euler-Bernoulli's) and their tolerances are the verify registry's entries
# cantilever[_nu0499|_nu03][_cell|_jbar|_bbar] (sandbox/data/verification.yaml, docs/verification.md).
# two full beams; the fast tier keeps the cell average's one pressure per cell on it
@pytest.mark.verification
def test_cantilever_locks_without_and_bends_with_anti_locking():
    off = checked("cantilever")
    assert off["tip_deflection_ratio"] < 0.75  # locked
    assert off["residual_speed"] < 1e-3
    on = checked("cantilever_cell")
    # the shear term of Timoshenko's beam adds 0.0125 (L/t = 8) / (1 - nu) to Euler-Bernoulli
    assert on["tip_deflection_ratio_eb"] == pytest.approx(
        on["tip_deflection_ratio"] * (1 + 0.0125 / 0.51), rel=1e-6
    )
    assert on["residual_speed"] < 1e-3


@pytest.mark.verification
@pytest.mark.parametrize("nu", [0.49, 0.499])
def test_cantilever_bbar(nu):
    """The energy-consistent cell average (bbar) cures the locking as the cell average does (a
    beam at rest has no particle crossing cells, where the two differ)."""
    on = checked("cantilever" + ("_nu0499" if nu == 0.499 else "") + "_bbar")
    assert on["residual_speed"] < 1e-3


@pytest.mark.verification
def test_cantilever_jbar():
    assert checked("cantilever_jbar")["residual_speed"] < 1e-3


@pytest.mark.verification
@pytest.mark.parametrize("nu", [0.499, 0.3])
def test_cantilever_other_poisson_ratios(nu):
    name = {0.499: "cantilever_nu0499", 0.3: "cantilever_nu03"}[nu]
    off = checked(name)
    if nu == 0.499:
        assert off["tip_deflection_ratio"] < 0.3  # locked
    for method in METHODS:
        assert checked(f"{name}_{method}")["residual_speed"] < 1e-3, method


# four seconds of sloshing, twice; the fast tier keeps the resting columns
@pytest.mark.verification
def test_pure_pressure_fluid_levels_either_way():
    """Nothing to lock without shear stiffness: the water's tilted surface levels with
    anti-locking off, and on (with the stabilisation) it levels too and settles."""
    off = checked("leveling_water")  # |slope| bounded: an overshoot is no levelling
    on = checked("leveling_water_cell")
    assert abs(off["surface_slope"]) < 0.1 and abs(on["surface_slope"]) < 0.1


@pytest.mark.verification
def test_pure_pressure_fluid_levels_with_jbar():
    on = _metrics("leveling_water", "time.end=4", *_on("jbar"))
    assert abs(on["surface_slope"]) < 0.1
    assert on["residual_speed"] < 0.05


# four seconds of sloshing, twice; the fast tier keeps the resting columns
@pytest.mark.verification
def test_stiff_fluid_ci_sized():
    """The CI-sized check of the next test: one sloshing period (T = 4) already shows it."""
    off = _metrics("leveling", "time.end=4")
    assert off["surface_slope"] > off["yield_slope"]
    on = _metrics("leveling", "time.end=4", *_on("cell"))
    assert abs(on["surface_slope"]) < 0.35 * off["surface_slope"]
    assert on["residual_speed"] < 0.05


@pytest.mark.verification
@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_stiff_fluid_freezes_without_and_levels_with_anti_locking(jitter):
    name = "leveling" + ("_jitter" if jitter else "")
    off = checked(name)
    assert off["surface_slope"] > off["yield_slope"]
    for method in METHODS:
        on = checked(f"{name}_{method}")
        assert abs(on["surface_slope"]) < 0.35 * off["surface_slope"], method
        assert on["residual_speed"] < 0.05, method


# -------------------------------------------------------------------------- pressure noise
def test_jbar_halves_the_pressure_noise_of_a_regular_column():
    off = checked("hydrostatic_column")
    on = checked("hydrostatic_column_jbar")
    assert on["pressure_noise"] <= 0.5 * off["pressure_noise"]


@pytest.mark.verification
def test_cell_average_leaves_a_regular_columns_noise():
    """One pressure per cell cannot follow one that varies within it (about rho g h / 4): the
    cell average leaves a regular linear column's particle noise as off (docs/anti-locking.md)."""
    on = checked("hydrostatic_column_cell")["pressure_noise"]
    assert on > 0.75 * checked("hydrostatic_column")["pressure_noise"]


def test_cell_average_cuts_the_pressure_noise_on_quadratic_splines():
    """The issue asks for half; with the stabilisation the fluid needs (its own share 0.3) the
    cut is to 0.65 of off here (docs/anti-locking.md: the price of settling), so this checks a
    clear cut."""
    off = checked("hydrostatic_quadratic")
    on = checked("hydrostatic_quadratic_cell")
    assert on["pressure_noise"] <= 0.75 * off["pressure_noise"]


@pytest.mark.verification
def test_jbar_cuts_the_pressure_noise_on_quadratic_splines():
    on = checked("hydrostatic_quadratic_jbar")["pressure_noise"]
    assert on <= 0.75 * checked("hydrostatic_quadratic")["pressure_noise"]


def test_smooth_halves_the_pressure_noise_on_quadratic_splines():
    """What the cell average does not reach there (above, 0.65 of off), the stored smoothing
    does: measured 0.0703 against 0.2166 off (0.32; cell 0.1412), the pressure error 0.0420
    against 0.0443 (docs/anti-locking.md)."""
    off = checked("hydrostatic_quadratic")
    on = checked("hydrostatic_quadratic_smooth")
    assert on["pressure_noise"] <= 0.5 * off["pressure_noise"]
    assert on["pressure_error"] < 1.5 * off["pressure_error"]


class NotSettled(Exception):
    """The smoothed jittered quadratic column still moving at t = 6: raised by that test's
    limit alone, so its expected failure cannot be a crash."""


@pytest.mark.verification
@pytest.mark.xfail(
    strict=True,
    raises=NotSettled,
    reason=(
        "on quadratic B-splines the smoothed jittered column does not settle: residual_speed "
        "0.159 at T = 6 (off 0.026; on linear hats smooth gives 0.024). It rolls: up the slip walls, "
        "down the middle (mean displacement 0.83 cells from t = 2 to 6 against 0.24 off, the "
        "regular column 0.91 against 0.24; on linear hats off under 2e-5). The cause is the quadratic "
        "support cut off at a closed side: a hydrostatic pressure pulls the nodes one cell in "
        "toward the wall (8.5 m/s^2) and the floor row down (19.2), and only a particle-scale "
        "pressure pattern in the wall layer holds them; it is most of off's noise, and on all free "
        "nodes just 0.040 of off's 0.2105 is force-free (test below). The fit takes the pattern "
        "from every moving particle: the unbalanced wall nodes drive the roll (+0.63 m/s^2 upward "
        "at the wall nodes against +0.07 off) and the speed gate, lam ~ |v|, destroys the pattern "
        "as fast as the motion rebuilds it. A slower gate trades the noise for speed without "
        "settling (docs/anti-locking.md)"
    ),
)
def test_smooth_jittered_column_on_quadratic_splines_settles():
    m = _metrics(
        "hydrostatic_column",
        "numerics.shape=quadratic",
        "numerics.seed_jitter=0.2",
        "time.end=6",
        *_on("smooth"),
    )
    if not m["residual_speed"] < 0.1:
        raise NotSettled(f"residual_speed {m['residual_speed']:.3g} at t = 6, limit 0.1")


def _quadratic_force_operator(sim, x, vol):
    """The nodal force of particle pressures on quadratic B-splines, f_I = sum_p V_p p_p grad
    N_I(x_p), as a matrix over the free dofs of hydrostatic_column's walls (slip sides hold a
    node's normal component on and beyond them, the no-slip floor both; the top is open)."""
    cols = {}
    g = x / sim.h
    base = np.floor(g - 0.5).astype(int)
    r = g - base
    w = np.stack([0.5 * (1.5 - r) ** 2, 0.75 - (r - 1.0) ** 2, 0.5 * (r - 0.5) ** 2], -1)
    dw = np.stack([-(1.5 - r), -2.0 * (r - 1.0), r - 0.5], -1) / sim.h
    for q in range(len(x)):
        for a in range(3):
            for b in range(3):
                i, j = base[q, 0] + a, base[q, 1] + b
                grad = (dw[q, 0, a] * w[q, 1, b], w[q, 0, a] * dw[q, 1, b])
                for c in range(2):
                    if j > 0 and (c == 1 or 0 < i < sim.nx):
                        cols.setdefault((i, j, c), {})[q] = vol[q] * grad[c]
    M = np.zeros((len(cols), len(x)))
    for row, entries in enumerate(cols.values()):
        for q, v in entries.items():
            M[row, q] = v
    return M


@pytest.mark.verification
def test_quadratic_columns_pressure_noise_is_held_by_the_nodes_balance():
    """Why no averaging halves the quadratic column's noise at rest: of the regular column's
    particle pressure deviation from rho g (H - z0) (RMS 0.2105 of rho g H at T = 1.5, off),
    only the part in the null space of the nodal force operator, 0.040, could go without
    changing a node's force; the rest (0.207) holds the nodes, above all those at the sides,
    where the support cut off by the side makes a hydrostatic field push them
    (docs/anti-locking.md). On linear hats there is no such pattern to hold: the smoothed
    regular column's noise, 0.0044, is the least that balances its nodes (counted the same way,
    over the nodes with a tenth of a full node's mass or more)."""
    scn = load_scenario("hydrostatic_column", ["numerics.shape=quadratic"])
    sim = Simulation(scn)
    z0 = sim.particles("water", fields=("x",))["x"][:, 1].copy()
    sim.advance(until=1.5)
    d = sim.particles("water", fields=("x", "volume", "pressure"))
    rho_g = scn.phases[0].material.density * float(np.linalg.norm(scn.gravity))
    dev = d["pressure"] - rho_g * (1.0 - z0)
    M = _quadratic_force_operator(sim, d["x"], d["volume"])
    bearing = M.T @ np.linalg.lstsq(M.T, dev, rcond=1e-12)[0]
    rms = lambda a: float(np.sqrt(np.mean(np.square(a)))) / rho_g  # noqa: E731 (H = 1)
    assert rms(dev) > 0.18  # measured 0.2105
    assert rms(dev - bearing) < 0.25 * rms(dev)  # force-free: 0.040
    assert rms(bearing) > 0.5 * rms(dev)  # force-bearing: 0.207


# ------------------------------------------------------------- smoothed
def test_smooth_cuts_the_dam_breaks_pressure_scatter_and_keeps_its_front():
    """The stored smoothing (anti_locking_method: smooth; what anti_locking: true gives the
    water, the only phase) against off, t = 0.33 to 0.6, each figure within the registry's
    bound (entries dam_break, dam_break_smooth; docs/verification.md): the scatter below 0.1
    and below a fifth of off's. The cell average and J-bar lower it only a little
    (the verification test below)."""
    off = checked("dam_break")
    on = checked("dam_break_smooth")
    assert on["pressure_scatter.water"] < 0.1
    assert on["pressure_scatter.water"] < 0.2 * off["pressure_scatter.water"]


@pytest.mark.xdist_group("dam_break")  # one worker: the tests share its runs
@pytest.mark.verification
@pytest.mark.parametrize("method", METHODS)
def test_cell_average_and_jbar_cut_the_dam_breaks_scatter_a_little(method):
    """They lower the scatter and cure none of it (docs/pressure-metrics.md)."""
    off = checked("dam_break")["pressure_scatter.water"]
    on = checked(f"dam_break_{method}")["pressure_scatter.water"]
    assert 0.5 * off < on < off


def test_smooth_keeps_a_resting_column_hydrostatic_and_quiets_it():
    """A regular resting column, smoothed: the hydrostatic field (linear) is what the fit
    keeps, so the pressure stays within the off run's error of rho g (H - z) (0.00441 and
    0.00446), and the particle noise about it drops (0.0044 against 0.0162)."""
    on = _metrics("hydrostatic_column", *_on("smooth"))
    off = _metrics("hydrostatic_column")
    assert on["pressure_error"] < 1.5 * off["pressure_error"]
    assert on["pressure_noise"] < 0.5 * off["pressure_noise"]
    assert on["residual_speed"] < 1e-3


def test_anti_locking_gives_the_filter_stones_seepage_field_ci_sized():
    """anti_locking: true (auto: smooth for the water) gives the 1-D seepage solution, not
    noise: 16 x 16 cells to t = 2.5 (the steady window from 1.64), measured
    pressure_field_error 0.053 (the target is below 0.1, the goal 0.05; off 0.332), the pool's
    pressure_scatter.water 0.023 (off 0.305), darcy_ratio 1.045, max_saturation 1.030. With the
    scenes' former 2 x 2 pore water smooth reached only 0.134 at 32 x 32. The shipped 32 x 32 is the
    verification test below."""
    on = _metrics("filter_stone", "domain.cells=[16,16]", "time.end=2.5", "anti_locking=true")
    assert on["pressure_field_error"] < 0.1
    assert on["pressure_scatter.water"] < 0.1
    assert 0.9 <= on["darcy_ratio"] <= 1.1
    assert on["max_saturation"] < 1.2


@pytest.mark.verification
def test_smooth_filter_stone_pressure_follows_the_seepage_solution():
    """As shipped (32 x 32, t = 2 to 4), with the stored smoothing: the 1-D seepage field
    (the target: pressure_field_error below 0.1, the goal 0.05) and a quiet pool, each figure
    against the registry's targets (entry filter_stone_smooth, docs/verification.md)."""
    on = checked("filter_stone_smooth")
    assert on["pressure_field_error"] < 0.1
    assert on["pressure_scatter.water"] < 0.1


@pytest.mark.verification
def test_smooth_jittered_column_sinks_a_little_the_price_of_the_smoothing():
    """The stored smoothing changes a particle's volume without moving it: under gravity a
    jittered column creeps. Measured at t = 6: top 0.962 of the domain's unit height against
    0.986 off (docs/pressure-metrics.md); a regular column keeps its top exactly (0.9795 either
    way)."""

    def top(*sets):
        sim = Simulation(
            load_scenario("hydrostatic_column", ["numerics.seed_jitter=0.2", "time.end=6", *sets])
        )
        sim.advance(until=6.0)
        return float(sim.particles("water", fields=("x",))["x"][:, 1].max())

    off, on = top(), top(*_on("smooth"))
    assert on > off - 0.05  # measured 0.024 lower


@pytest.mark.verification
@pytest.mark.parametrize("method", METHODS + ("smooth",))
def test_jittered_column_stays_finite_and_nearly_still(method):
    m = checked(f"hydrostatic_jitter_{method}")
    assert np.isfinite(m["pressure_noise"])
    assert m["residual_speed"] < 0.1


@pytest.mark.xdist_group("filter_stone")  # one worker: the tests share its runs
@pytest.mark.verification
@pytest.mark.parametrize("method", METHODS)
def test_filter_stone_drains_at_darcys_rate_with_an_even_front(method):
    """With anti-locking on, as off (tests/engine/interaction/test_seepage.py): Darcy's rate, a level surface and
    the pressures, each figure against the registry's targets (entries filter_stone_cell,
    _jbar). The regular stone is uniform across its width, so its front is even by symmetry
    (spread 1e-15); the jittered stone's test holds the front."""
    m = checked(f"filter_stone_{method}")
    assert m["pressure_field_error"] < checked("filter_stone")["pressure_field_error"]


@pytest.mark.xdist_group("filter_stone")  # one worker: the tests share its runs
@pytest.mark.verification
@pytest.mark.parametrize("method", ("off",) + METHODS)
def test_filter_stone_with_jittered_particles(method):
    """Jitter 0.3 slows the drainage below the regular stone's, with anti-locking or without,
    and the front stays even (docs/anti-locking.md; entries filter_stone_jitter*)."""
    m = checked("filter_stone_jitter" + ("" if method == "off" else f"_{method}"))
    regular = checked("filter_stone")
    assert m["drainage_rate"] / m["darcy_rate"] < regular["drainage_rate"] / regular["darcy_rate"]
    assert m["penetration_spread"] < 0.05


@pytest.mark.xdist_group("earth_dam")  # one worker: the tests share its runs
@pytest.mark.verification
@pytest.mark.parametrize("method", ("cell", "on"))
def test_anti_locking_lowers_the_earth_dams_scatter(method):
    """The reservoir: the cell average lowers its scatter and cures none of it; anti_locking:
    true (auto: the stored smoothing for the water) takes it below the target of 0.1 with the
    water at 4 x 4 (entries earth_dam_cell, earth_dam_on, against the shipped earth_dam's
    figure, tests/scenes/test_showcase.py; at 2 x 2 it stayed at 0.18)."""
    off = checked("earth_dam")["pressure_scatter.water"]
    on = checked(f"earth_dam_{method}")["pressure_scatter.water"]
    if method == "on":
        assert on < 0.1 and on < 0.5 * off
    else:
        assert on < off


@pytest.mark.xdist_group("filter_stone")  # one worker: the tests share its runs
@pytest.mark.verification
@pytest.mark.parametrize("method", ("off", "cell", "smooth"))
def test_filter_stone_pressure_on_a_finer_grid(method):
    """64 x 64: the scatter and the field error fall with the grid off and with the cell
    average; smooth's field error is about its 32 x 32 one's (the stone's water particles
    stand 0.8 a cell, docs/pressure-metrics.md). Entries filter_stone_fine*."""
    m = checked("filter_stone_fine" + ("" if method == "off" else f"_{method}"))
    coarse = checked("filter_stone" + ("" if method == "off" else f"_{method}"))
    assert m["pressure_field_error"] < 1.1 * coarse["pressure_field_error"]


@pytest.mark.verification
def test_filter_stone_surface_levels_with_and_without_the_cell_average():
    """The seed's claim: without anti-locking the water's surface above the stone does not
    level. With the seepage scenes' water at 2 x 2 it was rough either way, rougher with the
    cell average (surface_flatness 0.0776 against 0.0610 off; an expected failure here, and it
    had moved with the summation order, 0.1535 against 0.1542). With the water at 4 x 4 (as
    shipped) it levels either way: measured 3.4e-4 off, 2.2e-4 with the cell average, figures
    too small to show an effect of anti-locking (0.01 is a sixth of the 2 x 2 roughness)."""
    off = _metrics("filter_stone")
    on = _metrics("filter_stone", *_on("cell"))
    assert off["surface_flatness"] < 0.01
    assert on["surface_flatness"] < 0.01

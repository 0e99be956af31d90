"""The multiphase MPM stepper (physics.md sections 1 and 2).

Every phase is its own MPM body: its particles are a contiguous slice of the particle arrays
(tagged with the phase index) and its nodal fields are its own layer of the grid arrays
(grid[phase, i, j]); phases share the background grid and, in this core, nothing else. A fixed
phase keeps velocity zero wherever it is (its particles never move).

Structural choices (shape function, update order, transfer, models used, walls, gravity on or
off) are baked into the kernels with ti.static: one compiled variant per scene. Coefficients a
learner may change while a scene runs (flip ratio, damping, gravity vector) live in 0-D fields.
"""
# (no `from __future__ import annotations` here: Taichi reads kernel annotations as objects)

import math
import os
from dataclasses import dataclass

import numpy as np
import taichi as ti

from sandbox.engine import interaction as ia
from sandbox.engine import runtime
from sandbox.engine.grid import N_MIN, PAD, WALL, reach, support  # noqa: F401 (re-exported)
from sandbox.engine.materials import (
    ELASTOPLASTIC,
    FLUID,
    MODEL_CODES,
    NEO_HOOKEAN,
    biot_fast_wave_speed,
    drucker_prager,
    lame_lambda,
    make_return_mapping,
    wave_speed,
)
from sandbox.engine.seeding import inside, seed_phase
from sandbox.engine.shapes import make_stencil
from sandbox.methods import drag
from sandbox.model import ANTI_LOCKING_METHODS, METHOD_IN_USE, SIDES, Scenario

PARALLEL_MIN = int(os.environ.get("SANDBOX_PARALLEL_MIN", "20000"))
# a node-based scheme's factor (a plain function) -> its ti.func: one per function a process,
# so that every Simulation shares the compiled variant
_TI_FACTORS: dict = {}
S_MIN = 0.05  # the smallest saturation k_r = S^3 uses (1/S^2 at most 400)
# thresholds with a name (what each means, where it is used)
NO_LIMIT = 1e30  # the CFL scan's start: no particle has set a time-step limit yet
NO_LIMIT_FOUND = 1e29  # a scan at or above it found no moving particle: no CFL limit
RUNAWAY_FACTOR = 100.0  # a speed above this x (wave speed + speed scale) is a blow-up
MASS_FLOOR = 0.01  # a node holds a phase from this share of a cell full of it
TIME_EPS = 1e-12  # relative slack when a time is compared with an end or an emission time
LIMIT_SLACK = 1e-9  # a dt past a limit by more than this fraction breaks it
# anti-locking (physics.md section 5): a compile-time code per method
# smoothed (docs/seepage.md): per step a moving fluid particle's strain relaxes this share
# toward its block's linear fit, in full from a speed of SMOOTH_MACH times the wave speed up
SMOOTH_RELAX = 0.5
SMOOTH_MACH = 0.01
ANTI_LOCK = {"none": 0, "cell_average": 1, "jbar": 2, "smoothed": 3, "bbar": 4}
# auto, per phase: a fluid's strain smoothed (its pressure noise cured), every other phase's
# averaged per cell (a solid's locking cured); compiled as smoothed where every moving phase
# is a fluid and as cell_average where none is, so those scenes compile no other variant
AL_PER_PHASE = 5
# what Simulation._cell_sums sums per cell (compile-time)
SUM_STRAIN, SUM_RATE, SUM_PRESSURE = 0, 1, 2
DIAG = ("mass", "px", "py", "ke", "count")
# the per-phase arrays Simulation._init_phases writes, in its table's column order
PHASE_REALS = (
    "mat_K",
    "mat_G",
    "mat_lam",
    "mat_viscosity",
    "mat_alpha",
    "mat_k",
    "mat_beta",
    "phase_porosity",
)
PHASE_INTS = ("mat_model", "mat_cut", "fixed", "pore_fluid")
# the columns of Simulation._export_particles (what Simulation.particles reads back)
EXPORT_COLUMNS = (
    "x0",
    "x1",
    "v0",
    "v1",
    "mass",
    "volume",
    "pressure",
    "s00",
    "s01",
    "s10",
    "s11",
    "plastic_strain",
    "J",
    "active",
    "volumetric_strain",
)


class SimulationUnstable(RuntimeError):
    """A run went unstable; the message says where (phase, step, time), what went wrong, the
    time-step limit the step broke (`limit`: cfl, viscous, drag, or None if it kept to all of
    them) and what to try (`stable_dt`)."""

    def __init__(
        self,
        message: str,
        phase: str,
        step: int,
        time: float,
        stable_dt: float | None,
        limit: str | None = None,
    ):
        super().__init__(message)
        self.phase, self.step, self.time, self.stable_dt = phase, step, time, stable_dt
        self.limit = limit


@dataclass
class DtLimit:
    """One time-step criterion: a name and a function sim -> largest stable dt (or inf)."""

    name: str
    limit: callable


@dataclass
class StepInfo:
    dt: float
    limit: str  # the criterion that set dt: cfl, viscous, fixed, given, ...
    shortened: bool = False  # cut short to land on a requested time


@ti.func
def _phi1(x):
    """(1 - e^-x) / x, by its series where x is small (the quotient cancels there)."""
    r = 1.0 - x * (0.5 - x * (1.0 / 6.0 - x / 24.0))
    if x > 1e-4:
        r = (1.0 - ti.exp(-x)) / x
    return r


@ti.data_oriented
class Simulation:
    """One scene, built from a Scenario: fields allocated here, kernels compiled on first use."""

    def __init__(self, scenario: Scenario, arch: str = "cpu"):
        self.scenario = scn = scenario
        num = scn.numerics
        self.generation = runtime.ensure_for(self, arch, num.precision)
        self.arch = arch
        self.fp = fp = runtime.fp_type(num.precision)
        self.np_fp = np.float64 if fp == ti.f64 else np.float32  # numpy arrays for the fields
        self.nphase = P = len(scn.phases)
        self.phase_names = [ph.name for ph in scn.phases]
        self.h = h = scn.domain.h
        self.nx, self.ny = scn.domain.cells
        self.size = scn.domain.size
        self.shape = num.shape
        self.update = num.update
        self.transfer = num.transfer
        self.ns = support(num.shape)
        # per side (left, right, bottom, top), the kind each phase meets there (model.wall_kind:
        # a fluid slips along a plain no_slip side); compile-time, so a side that treats every
        # phase alike compiles as one kind, as a single-phase scene's sides all do
        walls = scn.walls()
        self.walls = tuple(tuple(WALL[k] for k in walls[s]) for s in SIDES)
        self.side_open = tuple(all(k == WALL["open"] for k in w) for w in self.walls)
        # per side: (axis, coordinate of the side, outward normal sign)
        self._sides = (
            (0, 0.0, -1.0),
            (0, float(self.size[0]), 1.0),
            (1, 0.0, -1.0),
            (1, float(self.size[1]), 1.0),
        )
        self.models_used = sorted({ph.material.model for ph in scn.phases if not ph.fixed})
        self.has_plastic = "elastoplastic" in self.models_used
        # a hyperelastic phase carries its deformation gradient; other scenes allocate no F
        # and compile none of its code
        self.has_hyper = "neo_hookean" in self.models_used
        self.has_shear = any(ph.material.shear_modulus > 0 for ph in scn.phases if not ph.fixed)
        self.has_viscosity = any(ph.material.viscosity > 0 for ph in scn.phases if not ph.fixed)
        self.has_gravity = any(g != 0.0 for g in scn.gravity)
        # fluids whose pressure stops at zero instead of going into tension (tension_cutoff)
        self.has_cutoff = any(
            ph.material.model == "fluid" and ph.material.tension_cutoff
            for ph in scn.phases
            if not ph.fixed
        )
        # porous phases (a skeleton whose particles stand for their solid share) and, with
        # interaction.pore_pressure, the fluids that fill their pores (docs/seepage.md)
        self.porous_ids = tuple(i for i, ph in enumerate(scn.phases) if ph.porosity > 0)
        self.has_porous = bool(self.porous_ids)
        fluids = tuple(
            i
            for i, ph in enumerate(scn.phases)
            if ph.material.model == "fluid" and not ph.fixed and ph.porosity == 0
        )
        self.pore_mode = (
            P > 1 and scn.interaction.pore_pressure and self.has_porous and bool(fluids)
        )
        self.pore_fluid_ids = fluids if self.pore_mode else ()
        self.has_surcharge = any(
            ph.surcharge is not None and ph.surcharge.pressure > 0 and not ph.fixed
            for ph in scn.phases
        )
        # a surcharge under a closed top (the undrained column): the loading plate is impermeable,
        # so at the top side's nodes the pore fluids move normally with their skeletons
        # (_closed_top_tie; docs/seepage.md, "A closed loaded top")
        self.tie_ids = (
            tuple(i for i in self.porous_ids if not scn.phases[i].fixed) + self.pore_fluid_ids
            if self.pore_mode and self.has_surcharge and not self.side_open[3]
            else ()
        )

        # --- particles: seed each phase, concatenate -----------------------------------
        seeds = [seed_phase(scn, i) for i in range(P)]
        self.counts = np.array([len(s.x) for s in seeds], dtype=np.int64)
        self.offsets = np.concatenate([[0], np.cumsum(self.counts)])
        self.n = n = int(self.offsets[-1])
        cap = max(n, 1)  # Taichi fields need at least one slot; a padding slot stays inactive
        self.x = ti.Vector.field(2, fp, shape=cap)
        self.v = ti.Vector.field(2, fp, shape=cap)
        self.C = ti.Matrix.field(2, 2, fp, shape=cap)  # APIC affine matrix
        self.mass = ti.field(fp, shape=cap)
        self.vol0 = ti.field(fp, shape=cap)
        self.J = ti.field(fp, shape=cap)  # V / V0
        self.eps_v = ti.field(fp, shape=cap)  # total volumetric strain tr(eps)
        self.eps_vp = ti.field(fp, shape=cap)  # plastic volumetric strain
        self.xi = ti.field(fp, shape=cap)  # equivalent plastic strain
        self.tau = ti.Matrix.field(3, 3, fp, shape=cap)  # deviatoric stress (zz included)
        self.pressure = ti.field(fp, shape=cap)  # p = -K (eps_v - eps_vp)
        self.sigma = ti.Matrix.field(2, 2, fp, shape=cap)  # in-plane Cauchy stress, viscous part in
        self.pid = ti.field(ti.i32, shape=cap)  # phase index
        self.active = ti.field(ti.i32, shape=cap)
        self.rate = ti.Matrix.field(2, 2, fp, shape=cap)  # sym(grad v), for a deferred stress
        if self.has_hyper:
            self.F = ti.Matrix.field(2, 2, fp, shape=cap)  # deformation gradient (neo_hookean)
        # sources (phases[].emit): a particle waits inactive until its time comes
        self.has_emit = any(s.t_emit is not None for s in seeds)
        if self.has_emit:
            self.t_emit = ti.field(fp, shape=cap)  # when it appears; -1 once it has

        # --- per-phase material parameters ----------------------------------------------
        self.mat_K = ti.field(fp, shape=P)
        self.mat_G = ti.field(fp, shape=P)
        self.mat_lam = ti.field(fp, shape=P)  # lambda = K - 2G/3 (neo_hookean)
        self.mat_viscosity = ti.field(fp, shape=P)
        self.mat_alpha = ti.field(fp, shape=P)
        self.mat_k = ti.field(fp, shape=P)
        self.mat_beta = ti.field(fp, shape=P)
        self.mat_model = ti.field(ti.i32, shape=P)
        self.mat_cut = ti.field(ti.i32, shape=P)  # 1: a fluid with tension_cutoff
        self.fixed = ti.field(ti.i32, shape=P)
        self.phase_porosity = ti.field(fp, shape=P)  # porosity of a porous phase, else 0
        self.pore_fluid = ti.field(ti.i32, shape=P)  # 1: a fluid in the pores (pore_mode)
        if self.has_surcharge:
            self.ftrac = ti.Vector.field(2, fp, shape=cap)  # full surcharge force on a particle
            self.load_scale = ti.field(fp, shape=P)  # the ramp's factor this step

        # --- grid: one layer per phase ----------------------------------------------------
        gshape = (P, self.nx + 1 + 2 * PAD, self.ny + 1 + 2 * PAD)
        self.gm = ti.field(fp, shape=gshape)
        self.gp = ti.Vector.field(2, fp, shape=gshape)  # momentum
        self.gf = ti.Vector.field(2, fp, shape=gshape)  # internal + external force
        self.gv = ti.Vector.field(2, fp, shape=gshape)  # updated velocity v^{n+1}
        self.gw = ti.Vector.field(2, fp, shape=gshape)  # v^n (FLIP), then MUSL's remapped velocity

        # --- interaction (physics.md sections 3, 4, 6): only scenes with more than one phase ---
        self.multiphase = P > 1
        self.pairs = ia.pairs_of(P)
        self.phi_mode = scn.interaction.phi_at_particle  # None: each scheme's default
        if self.multiphase:
            npair = len(self.pairs)
            self.gvol = ti.field(fp, shape=gshape)  # sum N V_p
            self.gdrag = ti.Vector.field(2, fp, shape=gshape)  # interaction force
            self.gpf = ti.Vector.field(2, fp, shape=(npair, 2) + gshape[1:])  # one-sided sums
            self.gdfac = ti.field(fp, shape=(npair,) + gshape[1:])  # particle drag factor
            self.node_int = ti.field(fp, shape=gshape[1:])  # integral of N_I
            self.mu = ti.field(fp, shape=npair)
            self.pair_of = ti.field(ti.i32, shape=(P, P))
            self.pair_a = ti.field(ti.i32, shape=npair)
            self.pair_b = ti.field(ti.i32, shape=npair)
            self.m_min = ti.field(fp, shape=P)  # 1% of a full node's mass, per phase
            self.kc = ti.field(fp, shape=())  # constraint modulus
            self.drag_rate = ti.field(fp, shape=())
            self.cvol = ti.field(fp, shape=(P, self.nx, self.ny))  # cell-wise reconstruction
            self.cmom = ti.Vector.field(2, fp, shape=(P, self.nx, self.ny))
        if self.pore_mode:
            self.gn = ti.field(fp, shape=gshape[1:])  # nodal porosity
            self.gfs = ti.Vector.field(2, fp, shape=gshape)  # a pore fluid's stress force
            self.pore_smoothing = bool(scn.interaction.pore_pressure_smoothing)
            self.kr_cubic = scn.interaction.relative_permeability == "cubic"
        else:
            self.pore_smoothing = False
            self.kr_cubic = False

        # --- anti-locking (section 5): a phase's elastic volumetric strain averaged per cell
        # (cell_average) or projected through the nodes (jbar); switchable between steps
        self.al_cell = ti.field(fp, shape=(P, self.nx, self.ny, 2))  # sum V e, sum V
        # sum N w e, sum N w: a per-particle scalar projected through the nodes (jbar, and
        # the pore-pressure smoothing)
        self.al_node = ti.field(fp, shape=gshape + (2,))
        # smoothed: per cell the sums of a weighted linear fit of a fluid's strain to its
        # particles (V, V dx, V dy, V dx dx, V dx dy, V dy dy, V e, V e dx, V e dy, count)
        self.al_fit = ti.field(fp, shape=(P, self.nx, self.ny, 10))
        self.al_par = ti.field(ti.i32, shape=())  # the blocks' parity, alternating
        self.al_beta = ti.field(fp, shape=P)  # the particle's own share (stabilisation)
        # bbar: a particle's volumetric rate of the step and the cell it was taken in
        self.al_trv = ti.field(fp, shape=cap)
        self.al_c0 = ti.Vector.field(2, ti.i32, shape=cap)

        # --- live settings and reductions -------------------------------------------------
        self.flip_ratio = ti.field(fp, shape=())
        self.damping = ti.field(fp, shape=())
        self.gravity = ti.Vector.field(2, fp, shape=())
        self.speed = ti.field(fp, shape=P)  # max particle speed per phase
        self.bad = ti.field(ti.i32, shape=P)  # non-finite particles per phase
        self.c_wave = ti.field(fp, shape=P)  # P-wave speed per phase (0 if fixed)
        self.runaway = ti.field(fp, shape=P)  # speed that counts as a blow-up
        self.scan_min = ti.field(fp, shape=())
        self.scan_bad = ti.field(ti.i32, shape=())
        self.diag = ti.field(fp, shape=(P, len(DIAG)))
        self.outflow = ti.field(fp, shape=(P, 3))  # mass, px, py that left through open sides
        self.clamped = ti.field(ti.i32, shape=P)  # clamp events at closed sides

        # (phase, first particle, end) of each moving phase with particles, for _scan
        self._moving_ranges = tuple(
            (i, int(self.offsets[i]), int(self.offsets[i + 1]))
            for i, ph in enumerate(scn.phases)
            if not ph.fixed and self.counts[i] > 0
        )
        self._scan_speed = [ti.field(fp, shape=()) for _ in self._moving_ranges]
        self._scan_nbad = [ti.field(ti.i32, shape=()) for _ in self._moving_ranges]
        # On the CPU, float atomics cost about ten times a plain add: the loops that scatter
        # particles to the grid run serialised there (their atomics become plain adds), and
        # one thread beats all of them (docs/model.md, "Performance")
        self.serial_scatter = arch == "cpu"
        # and a loop over fewer items than PARALLEL_MIN runs on one thread: waking the
        # thread pool costs tens of microseconds a loop, more than a second core gains there
        nodes = P * (self.nx + 1 + 2 * PAD) * (self.ny + 1 + 2 * PAD)
        self.serial_p = arch == "cpu" and n < PARALLEL_MIN
        self.serial_g = arch == "cpu" and nodes < PARALLEL_MIN
        # one phase and no FLIP: nothing needs v^n at the nodes, so the force is folded into
        # the momentum as it is scattered (m v + dt f: one nodal vector instead of two)
        self.fold_force = P == 1 and num.transfer != "flip"
        self._stencil = make_stencil(num.shape, fp, 1.0 / h, 0.5 / num.particles_per_cell)
        self._reach = reach(num.shape, 0.5 / num.particles_per_cell)  # support radius / h
        self._return_mapping = make_return_mapping(fp)

        self._phase_fields = (
            tuple(getattr(self, name) for name in PHASE_REALS),
            tuple(getattr(self, name) for name in PHASE_INTS),
        )
        self._seeds = seeds  # kept for reset(): the scene's particles as seeded
        scheme = scn.interaction.scheme if self.multiphase else "none"
        if drag.get(scheme).source is not None:  # a learner's: compiled once, before any step
            self._check_factor(drag.code(scheme))
        self._start()

    def _start(self) -> None:
        """The state at t = 0 written into the fields (at build, and again by reset())."""
        scn, h, seeds = self.scenario, self.h, self._seeds
        self._load(seeds)
        inter = scn.interaction
        self.scheme = inter.scheme if self.multiphase else "none"
        self.volume_constraint = bool(inter.volume_constraint) and self.multiphase
        self.schemes_compiled: set[str] = set()
        self.anti_locking = scn.anti_locking  # the method in use, or none
        self.al_method = scn.anti_locking_method  # the one anti_locking: true turns on
        self.anti_locking_compiled: set[str] = set()
        if self.multiphase:
            self._load_interaction()
        self.time = 0.0
        self.steps = 0
        self.last_dt = StepInfo(0.0, "none")
        self.wave_speeds = np.array(
            [0.0 if ph.fixed else wave_speed(ph.material) for ph in scn.phases]
        )
        if self.pore_mode:
            self._pore_wave_speeds()
        self.dt_limits: list[DtLimit] = [
            DtLimit("cfl", _cfl_limit),
            DtLimit("viscous", _viscous_limit),
            DtLimit("drag", _drag_limit),
        ]
        self.initial = self.diagnostics()
        # a speed no sound run reaches: RUNAWAY_FACTOR x (wave speed + initial speeds + a fall
        # across the box)
        self.speed_scale = float(self.max_speeds().max(initial=0.0)) + math.sqrt(
            2.0 * math.hypot(*scn.gravity) * max(self.size)
        )
        self.runaway_speed = RUNAWAY_FACTOR * (self.wave_speeds + self.speed_scale) + 1e-12
        self._set_speeds(self.wave_speeds.astype(self.np_fp), self.runaway_speed.astype(self.np_fp))
        self._cfl_dt = self._scan_kernel(scn.time.cfl * h)
        self._estimate_drag()
        # a geostatic start (initial.geostatic): the scene is handed out at rest, settled
        self.settled: dict | None = None
        if scn.initial.geostatic is not None:
            self.settled = self.settle(scn.initial.geostatic)

    def reset(self) -> None:
        """Back to t = 0 as built, in place: the same fields, every one zeroed (one kernel,
        compiled on the first reset) and written again as at build, and the settings back to
        the scenario's; no field is allocated and no step kernel compiled again, so a reset
        costs what loading the scene costs and the process does not grow. A geostatic start
        settles again. The kernels compiled so far stay listed (compiled_effects) and the
        time-step limits registered stay registered."""
        self._check_alive()
        if not hasattr(self, "_reset_fields"):
            # every field of the scene, grouped by shape: one loop per shape zeroes them all
            from taichi.lang.field import Field

            found, groups = [], {}
            for value in vars(self).values():
                for f in value if isinstance(value, list) else [value]:
                    if isinstance(f, Field) and all(f is not g for g in found):
                        found.append(f)
                        groups.setdefault(tuple(f.shape), []).append(f)
            self._reset_fields = tuple((shape, tuple(fs)) for shape, fs in groups.items())
        self._zero_fields()
        compiled = self.schemes_compiled, self.anti_locking_compiled
        limits = self.dt_limits
        for name in ("_load_full", "_cfl_before"):
            self.__dict__.pop(name, None)
        self._start()
        self.schemes_compiled |= compiled[0]
        self.anti_locking_compiled |= compiled[1]
        self.dt_limits = limits

    @ti.kernel
    def _zero_fields(self):
        for shape, fields in ti.static(self._reset_fields):
            if ti.static(len(shape) == 0):
                for f in ti.static(fields):
                    f[None] = ti.zero(f[None])
            else:
                for I in ti.grouped(ti.ndrange(*shape)):
                    for f in ti.static(fields):
                        f[I] = ti.zero(f[I])

    # ------------------------------------------------------------------------------------
    def settle(self, geo) -> dict:
        """A gravity-settling phase before t = 0 (model.Geostatic; docs/model.md, "A geostatic
        start"): the phases `geo.phases` alone (every other moving phase's particles held
        inactive, no source emitting, surcharges off) are stepped with the scene's own kernels
        under gravity ramped linearly from 0 over `geo.ramp` and the nodal damping
        `geo.damping`, until their largest particle speed is at most `geo.speed` (once the ramp
        is done) or `geo.duration` has passed. Then their velocities (and affine and rate
        matrices) are set to zero, their stresses, strains and positions kept, the held
        particles restored, the damping and gravity set back, and the clock stays at t = 0.
        Returns the settling's record (steps, time, final speed, wall time)."""
        import time as _time

        scn = self.scenario
        t_wall = _time.perf_counter()
        ids = [self.phase_names.index(name) for name in geo.phases]
        held = [i for i, ph in enumerate(scn.phases) if i not in ids and not ph.fixed]
        pid = self.pid.to_numpy()
        act0 = self.active.to_numpy()
        hold = np.isin(pid, held) & (np.arange(len(pid)) < self.n)
        act = act0.copy()
        act[hold] = 0
        self.active.from_numpy(act)
        pending, self._emit_pending = self._emit_pending, []
        if self.has_surcharge:
            self.load_scale.fill(0.0)
        g = np.array(scn.gravity, dtype=float)
        self.damping[None] = geo.damping
        code = drag.code(self.scheme)
        self.schemes_compiled.add(self.scheme)
        self.anti_locking_compiled.add(self.anti_locking)
        cfl_h = scn.time.cfl * self.h
        self._cfl_dt = self._scan_kernel(cfl_h)
        t, steps, speed = 0.0, 0, math.inf
        try:
            while t < geo.duration * (1 - TIME_EPS):
                dt = min(self.choose_dt().dt, geo.duration - t)
                if geo.ramp > 0:
                    self.gravity[None] = (g * min(1.0, (t + 0.5 * dt) / geo.ramp)).tolist()
                self._cfl_before = self._cfl_dt
                self._cfl_dt = self._substep(
                    dt, cfl_h, code, bool(self.volume_constraint), self._al_code()
                )
                t += dt
                steps += 1
                try:
                    self._check_stable(dt)
                except SimulationUnstable as exc:  # a build error of the scene: exit 2
                    raise ValueError(
                        f"initial.geostatic: the settling went unstable at its step {steps} "
                        f"(t = {t:.4g} of {geo.duration:.4g}): "
                        f"{str(exc).splitlines()[0]}; try a larger damping or ramp, or a "
                        f"smaller time.cfl"
                    ) from exc
                if t >= geo.ramp and (steps % 10 == 0 or t >= geo.duration * (1 - TIME_EPS)):
                    speed = float(self._phase_table()[ids, len(DIAG) + 3].max(initial=0.0))
                    if speed <= geo.speed:
                        break
        finally:
            self.gravity[None] = scn.gravity
            self.damping[None] = scn.numerics.damping
        ke = float(sum(self.diagnostics()[self.phase_names[i]]["ke"] for i in ids))
        # at rest: the settled phases' velocities zero; the held particles as they were
        sel = np.isin(pid, ids) & (np.arange(len(pid)) < self.n)
        for f in (self.v, self.C, self.rate):
            a = f.to_numpy()
            a[sel] = 0.0
            f.from_numpy(a)
        act = self.active.to_numpy()  # a settled particle that left the box stays gone
        act[hold] = act0[hold]
        self.active.from_numpy(act)
        self._emit_pending = pending
        clamped = self.clamp_counts()
        out_mass = self._phase_table()[:, len(DIAG)]
        self.clamped.fill(0)
        self.outflow.fill(0.0)
        self._cfl_dt = self._scan_kernel(cfl_h)
        self._estimate_drag()
        self.initial = self.diagnostics()
        return {
            "phases": list(geo.phases),
            "steps": steps,
            "time": t,
            "stopped_by": "speed" if speed <= geo.speed else "duration",
            "final_speed": speed,
            "final_ke": ke,
            "clamped": {self.phase_names[i]: clamped[self.phase_names[i]] for i in ids},
            "outflow_mass": {self.phase_names[i]: float(out_mass[i]) for i in ids},
            "wall_s": _time.perf_counter() - t_wall,
        }

    def _load(self, seeds):
        scn = self.scenario
        cap = max(self.n, 1)
        x = np.zeros((cap, 2))
        v = np.zeros((cap, 2))
        V0 = np.zeros(cap)
        m = np.zeros(cap)
        pid = np.zeros(cap, dtype=np.int32)
        act = np.zeros(cap, dtype=np.int32)
        for i, (ph, s) in enumerate(zip(scn.phases, seeds)):
            a, b = self.offsets[i], self.offsets[i + 1]
            x[a:b] = s.x
            v[a:b] = 0.0 if ph.fixed else s.v
            V0[a:b] = s.volume * (1.0 - ph.porosity)  # a porous phase's solid share
            m[a:b] = ph.material.density * V0[a:b]
            if i in self.pore_fluid_ids:  # a pore fluid stands for the pores of its lattice cell
                m[a:b] *= self._porosity_at(s.x)
            pid[a:b] = i
            act[a:b] = 1 if s.t_emit is None else (s.t_emit <= 0.0)
        f = self.np_fp
        self._emit_pending: list[float] = []
        te = np.full(cap, -1.0)
        if self.has_emit:
            for i, s in enumerate(seeds):
                if s.t_emit is not None:
                    te[self.offsets[i] : self.offsets[i + 1]] = np.where(
                        s.t_emit > 0.0, s.t_emit, -1.0
                    )
            self._emit_pending = sorted(set(float(t) for t in te if t > 0.0))
        # every particle array in one kernel (a field written from numpy, or filled, compiles
        # a kernel of its own; fields start at zero, so the zero ones are not written)
        self._init_particles(
            np.ascontiguousarray(np.hstack([x, v, V0[:, None], m[:, None], te[:, None]]).astype(f)),
            np.ascontiguousarray(np.stack([pid, act], axis=1)),
        )
        real = np.zeros((self.nphase, len(PHASE_REALS)))
        ints = np.zeros((self.nphase, len(PHASE_INTS)), dtype=np.int32)
        for i, ph in enumerate(scn.phases):
            mat = ph.material
            alpha, k, beta = drucker_prager(mat.friction_angle, mat.cohesion, mat.dilatancy_angle)
            real[i] = (
                mat.bulk_modulus,
                mat.shear_modulus,
                lame_lambda(mat),
                mat.viscosity,
                alpha,
                k,
                beta,
                ph.porosity,
            )
            ints[i] = (
                MODEL_CODES[mat.model],
                int(mat.model == "fluid" and mat.tension_cutoff),
                int(ph.fixed),
                int(i in self.pore_fluid_ids),
            )
        g = scn.gravity
        self._init_phases(
            real.astype(f),
            ints,
            scn.numerics.flip_ratio,
            scn.numerics.damping,
            float(g[0]),
            float(g[1]),
        )
        if self.has_surcharge:
            self._load_surcharge(seeds)
        self._set_al_beta(scn.anti_locking_stabilization)

    @ti.kernel
    def _init_particles(self, real: ti.types.ndarray(), ints: ti.types.ndarray()):
        """real: (cap, 7) x, v, V0, m, t_emit; ints: (cap, 2) phase, active."""
        for p in range(real.shape[0]):
            self.x[p] = ti.Vector([real[p, 0], real[p, 1]])
            self.v[p] = ti.Vector([real[p, 2], real[p, 3]])
            self.vol0[p] = real[p, 4]
            self.mass[p] = real[p, 5]
            self.pid[p] = ints[p, 0]
            self.active[p] = ints[p, 1]
            self.J[p] = 1.0
            if ti.static(self.has_emit):
                self.t_emit[p] = real[p, 6]
            if ti.static(self.has_hyper):
                self.F[p] = ti.Matrix.identity(self.fp, 2)

    @ti.kernel
    def _set_speeds(self, c: ti.types.ndarray(), runaway: ti.types.ndarray()):
        """Per phase the wave speed (the CFL step's) and the speed that counts as a blow-up."""
        for i in range(c.shape[0]):
            self.c_wave[i] = c[i]
            self.runaway[i] = runaway[i]

    @ti.kernel
    def _init_phases(
        self,
        real: ti.types.ndarray(),
        ints: ti.types.ndarray(),
        flip: ti.f64,
        damping: ti.f64,
        gx: ti.f64,
        gy: ti.f64,
    ):
        """Per phase the material (PHASE_REALS, PHASE_INTS); the scene's 0-D coefficients."""
        for i in range(real.shape[0]):
            for k in ti.static(range(len(PHASE_REALS))):
                field = ti.static(self._phase_fields[0][k])
                field[i] = real[i, k]
            for k in ti.static(range(len(PHASE_INTS))):
                field = ti.static(self._phase_fields[1][k])
                field[i] = ints[i, k]
        self.flip_ratio[None] = ti.cast(flip, self.fp)
        self.damping[None] = ti.cast(damping, self.fp)
        self.gravity[None] = ti.Vector([gx, gy], self.fp)

    def _porosity_at(self, x: np.ndarray) -> np.ndarray:
        """The porosity at points, from the porous phases' bodies (1 outside them)."""
        solid = np.zeros(len(x))
        for i in self.porous_ids:
            ph = self.scenario.phases[i]
            hit = np.zeros(len(x), dtype=bool)
            for body in ph.bodies:
                hit |= inside(body, x[:, 0], x[:, 1])
            solid += np.where(hit, 1.0 - ph.porosity, 0.0)
        return np.clip(1.0 - solid, N_MIN, 1.0)

    def _load_surcharge(self, seeds):
        """A surcharge presses on the topmost particle of each lattice column of its phase: a
        force pressure x d_p each (unit thickness), ramped in time by load_scale."""
        f = np.zeros((max(self.n, 1), 2))
        for i, (ph, s) in enumerate(zip(self.scenario.phases, seeds)):
            if ph.surcharge is None or ph.fixed or not len(s.x):
                continue
            dp = self.scenario.spacing(ph)
            col = np.floor(s.lattice[:, 0] / dp).astype(np.int64)
            top = {}
            for k, (c, y) in enumerate(zip(col, s.lattice[:, 1])):
                if c not in top or y > s.lattice[top[c], 1]:
                    top[c] = k
            idx = self.offsets[i] + np.array(sorted(top.values()), dtype=np.int64)
            f[idx, 1] = -ph.surcharge.pressure * dp
        self.ftrac.from_numpy(f.astype(self.np_fp))
        self._set_load_scale(0.0, 0.0)

    def _set_load_scale(self, t: float, dt: float) -> None:
        """The ramp's factor per phase for the step from t; once every ramp is complete the
        field holds its final value and is not written again."""
        if getattr(self, "_load_full", False):
            return
        self._load_full = all(
            ph.surcharge is None or t >= ph.surcharge.ramp for ph in self.scenario.phases
        )
        scale = np.zeros(self.nphase)
        for i, ph in enumerate(self.scenario.phases):
            if ph.surcharge is not None:
                r = ph.surcharge.ramp
                scale[i] = 1.0 if r <= 0 else min(1.0, (t + 0.5 * dt) / r)
        self.load_scale.from_numpy(scale.astype(self.np_fp))

    def _pore_wave_speeds(self):
        """A moving skeleton with a pore fluid carries the fluid's stiffness too: both phases'
        speed for the CFL step is the fast (Biot) wave of the coupled pair without drag (the
        high-frequency bound: drag only slows it towards the undrained speed), at least the
        undrained mixture's and the skeleton's alone (docs/seepage.md, "The time step");
        M_s = K + 4 G / 3."""
        for s in self.porous_ids:
            ph = self.scenario.phases[s]
            if ph.fixed:
                continue
            n, mat = ph.porosity, ph.material
            Ms = mat.bulk_modulus + 4.0 * mat.shear_modulus / 3.0
            for f in self.pore_fluid_ids:
                fm = self.scenario.phases[f].material
                fast = biot_fast_wave_speed(Ms, mat.density, n, fm.bulk_modulus, fm.density)
                self.wave_speeds[s] = max(self.wave_speeds[s], fast)
                self.wave_speeds[f] = max(self.wave_speeds[f], fast)

    def _load_interaction(self):
        scn = self.scenario
        lp = 0.5 / scn.numerics.particles_per_cell
        # an open side is no wall: the domain goes on beyond it (particles leave it only once
        # their support has left the box, _move), so its nodes' integrals are whole there
        op = self.side_open
        ix = ia.node_integrals_1d(self.shape, self.nx, self.h, lp, PAD, op[0], op[1])
        iy = ia.node_integrals_1d(self.shape, self.ny, self.h, lp, PAD, op[2], op[3])
        table = np.full((self.nphase, self.nphase), -1, dtype=np.int32)
        for k, (a, b) in enumerate(self.pairs):
            table[a, b] = table[b, a] = k
        m_min = [
            MASS_FLOOR * ph.material.density * (1.0 - ph.porosity) * self.h**2 for ph in scn.phases
        ]
        kc = scn.interaction.constraint_modulus
        kc = (
            kc
            if kc is not None
            else max([ph.material.bulk_modulus for ph in scn.phases if not ph.fixed] or [1.0])
        )
        self._init_pairs(
            np.outer(ix, iy).astype(self.np_fp),
            table,
            np.array(self.pairs, dtype=np.int32).reshape(-1, 2),
            np.array(m_min, dtype=self.np_fp),
            kc,
        )
        self._set_mu(ia.drag_coefficients(scn, self.scheme))

    @ti.kernel
    def _init_pairs(
        self,
        node_int: ti.types.ndarray(),
        pair_of: ti.types.ndarray(),
        pairs: ti.types.ndarray(),
        m_min: ti.types.ndarray(),
        kc: ti.f64,
    ):
        """The interaction's tables in one kernel (_load_interaction)."""
        for i, j in ti.ndrange(node_int.shape[0], node_int.shape[1]):
            self.node_int[i, j] = node_int[i, j]
        for a, b in ti.ndrange(pair_of.shape[0], pair_of.shape[1]):
            self.pair_of[a, b] = pair_of[a, b]
        for k in range(pairs.shape[0]):
            self.pair_a[k] = pairs[k, 0]
            self.pair_b[k] = pairs[k, 1]
        for i in range(m_min.shape[0]):
            self.m_min[i] = m_min[i]
        self.kc[None] = ti.cast(kc, self.fp)

    def _set_mu(self, mus):
        self.mu_values = np.asarray(mus, dtype=float)
        self._write_coefficients()

    def _write_coefficients(self):
        """mu (per pair) and al_beta (per phase) in one kernel: either may change between steps."""
        mu = getattr(self, "mu_values", None)
        mu = mu if mu is not None and len(mu) else np.zeros(1)  # (a placeholder: one phase)
        self._set_coefficients(
            np.ascontiguousarray(mu, dtype=self.np_fp),
            np.ascontiguousarray(self.al_beta_values, dtype=self.np_fp),
        )

    @ti.kernel
    def _set_coefficients(self, mu: ti.types.ndarray(), beta: ti.types.ndarray()):
        if ti.static(self.multiphase):
            for k in range(mu.shape[0]):
                self.mu[k] = mu[k]
        for i in range(beta.shape[0]):
            self.al_beta[i] = beta[i]

    # --- the effects this scene compiles (summary.json lists them) ----------------------
    @property
    def compiled_effects(self) -> list[str]:
        eff = [f"shape:{self.shape}", f"update:{self.update}", f"transfer:{self.transfer}"]
        eff += [f"material:{m}" for m in self.models_used]
        if self.has_plastic:
            eff.append("return_mapping")
        if self.has_hyper:
            eff.append("deformation_gradient")
        if self.has_viscosity:
            eff.append("viscosity")
        if self.has_gravity:
            eff.append("gravity")
        if any(self.side_open):
            eff.append("open_boundary")
        if any(len(set(w)) > 1 for w in self.walls):
            eff.append("walls_per_phase")
        if self.has_surcharge:
            eff.append("surcharge")
        if self.has_emit:
            eff.append("emit")
        eff += [f"anti_locking:{m}" for m in sorted(self.anti_locking_compiled) if m != "none"]
        if self.multiphase:
            eff.append("volume_fractions")
            eff += [f"interaction:{s}" for s in sorted(self.schemes_compiled) if s != "none"]
            eff += [
                f"phi_at_particle:{s}={self.phi_at_particle(s)}"
                for s in sorted(self.schemes_compiled)
                if drag.get(s).particle and drag.get(s).svf
            ]
            if self.volume_constraint:
                eff.append("volume_constraint")
            if self.pore_mode:
                eff.append("pore_pressure")
            if self.pore_smoothing:
                eff.append("pore_pressure_smoothing")
        return eff

    # --- live settings ------------------------------------------------------------------
    def set_setting(self, name: str, value) -> None:
        """Change a setting between steps, without rebuilding: anti_locking (true, false or a
        method), anti_locking_method, anti_locking_stabilization, flip_ratio, damping, gravity,
        and with several phases scheme, drag (one mu for every pair, or one per pair) and
        volume_constraint."""
        if name in ("anti_locking", "anti_locking_method"):
            self._set_anti_locking(name, value)
        elif name == "anti_locking_stabilization":
            if not 0.0 <= float(value) <= 1.0:
                raise ValueError(
                    f"anti_locking_stabilization: expected a number in [0, 1], found {value!r}"
                )
            self._set_al_beta(float(value))
        elif name == "flip_ratio":
            self.flip_ratio[None] = float(value)
        elif name == "damping":
            self.damping[None] = float(value)
        elif name == "gravity":
            if not self.has_gravity and any(float(g) != 0.0 for g in value):
                raise ValueError("this scene was built without gravity; set it in the scenario")
            self.gravity[None] = [float(g) for g in value]
        elif name in ("scheme", "drag", "volume_constraint"):
            if not self.multiphase:
                raise ValueError(f"{name}: this scene has one phase, so no interaction")
            if name == "scheme":
                if value not in drag.names():
                    raise ValueError(
                        f"scheme: expected one of {', '.join(drag.names())}, found {value!r}"
                    )
                self.scheme = value
                inter = self.scenario.interaction
                if inter.hydraulic_conductivity is not None or inter.pairs:
                    self._set_mu(
                        ia.drag_coefficients(self.scenario, value)
                    )  # mu depends on the form
                self._estimate_drag()
            elif name == "drag":
                mus = np.broadcast_to(np.asarray(value, dtype=float), (len(self.pairs),))
                if (mus < 0).any():
                    raise ValueError("drag: expected a coefficient >= 0")
                self._set_mu(mus)
                self._estimate_drag()
            else:
                self.volume_constraint = bool(value)
        else:
            raise KeyError(
                f"unknown runtime setting {name!r}; expected anti_locking, "
                f"anti_locking_method, anti_locking_stabilization, flip_ratio, "
                f"damping, gravity, scheme, drag, volume_constraint"
            )

    def _set_al_beta(self, beta: float) -> None:
        """The stabilisation acts on the phases whose averaged modes nothing else holds: fluids
        and elastoplastic materials (no tangent shear stiffness at yield). An elastic solid's
        shear stiffness holds them, and any own share there brings the locking back (a
        cantilever at nu = 0.499 with 0.05: 0.75 of the beam-theory deflection)."""
        self.al_beta_values = np.array(
            [
                beta if ph.material.model in ("fluid", "elastoplastic") else 0.0
                for ph in self.scenario.phases
            ]
        )
        self._write_coefficients()

    def _set_anti_locking(self, name: str, value) -> None:
        """anti_locking: true / false (the scene's method when turned on) or a method name;
        anti_locking_method: one of ANTI_LOCKING_METHODS (takes effect at once if
        anti-locking is on)."""
        methods = METHOD_IN_USE  # a method by its one name or an older one
        if name == "anti_locking_method":
            if value not in methods:
                raise ValueError(
                    f"anti_locking_method: expected one of "
                    f"{', '.join(ANTI_LOCKING_METHODS)}, found {value!r}"
                )
            self.al_method = methods[value]
            if self.anti_locking != "none":
                self.anti_locking = methods[value]
            return
        if isinstance(value, bool):
            self.anti_locking = self.al_method if value else "none"
        elif value in methods or value == "none":
            self.anti_locking = methods.get(value, "none")
        else:
            raise ValueError(
                f"anti_locking: expected true, false or one of "
                f"{', '.join(ANTI_LOCKING_METHODS)}, found {value!r}"
            )

    def _al_code(self) -> int:
        """The compile-time code of the method in use; auto by the moving phases' models:
        smoothed where all are fluids, cell_average where none is, else both, per phase."""
        if self.anti_locking != "auto":
            return ANTI_LOCK[self.anti_locking]
        fluid = {
            ph.material.model == "fluid"
            for ph, c in zip(self.scenario.phases, self.counts)
            if not ph.fixed and c > 0
        }
        if fluid == {True}:
            return ANTI_LOCK["smoothed"]
        return AL_PER_PHASE if True in fluid else ANTI_LOCK["cell_average"]

    # =====================================================================================
    # kernels
    @ti.func
    def _node(self, base, a, b):
        return base + ti.Vector([a, b]) + PAD

    @ti.func
    def _grad_N(self, w, dw, a: ti.template(), b: ti.template()):
        """grad N of the stencil's node (a, b): the product rule on the 1-D weights."""
        return ti.Vector([dw[a, 0] * w[b, 1], w[a, 0] * dw[b, 1]])

    @ti.func
    def _weight(self, base, w, dw, a: ti.template(), b: ti.template()):
        """The stencil's node (a, b) of a point: its grid index, N and grad N (shapes.py's
        weights w and their derivatives dw), the one place they are written."""
        return self._node(base, a, b), w[a, 0] * w[b, 1], self._grad_N(w, dw, a, b)

    @ti.func
    def _clear_grid(self, scheme: ti.template()):
        ti.loop_config(serialize=self.serial_g)
        for I in ti.grouped(ti.ndrange(*self.gm.shape)):
            self.gm[I] = 0.0
            self.gp[I] = ti.Vector.zero(self.fp, 2)
            if ti.static(not self.fold_force):
                self.gf[I] = ti.Vector.zero(self.fp, 2)
        if ti.static(self.multiphase):
            ti.loop_config(serialize=self.serial_g)
            for I in ti.grouped(ti.ndrange(*self.gm.shape)):
                self.gvol[I] = 0.0
                self.gdrag[I] = ti.Vector.zero(self.fp, 2)
            ti.loop_config(serialize=self.serial_g)
            for I in ti.grouped(ti.ndrange(*self.gpf.shape)):
                self.gpf[I] = ti.Vector.zero(self.fp, 2)
            ti.loop_config(serialize=self.serial_g)
            for I in ti.grouped(ti.ndrange(*self.gdfac.shape)):
                self.gdfac[I] = 0.0
            if ti.static(self.pore_mode):
                for I in ti.grouped(ti.ndrange(*self.gfs.shape)):
                    self.gfs[I] = ti.Vector.zero(self.fp, 2)
            if ti.static(self._cell_phi(scheme)):
                for I in ti.grouped(ti.ndrange(*self.cvol.shape)):
                    self.cvol[I] = 0.0
                    self.cmom[I] = ti.Vector.zero(self.fp, 2)

    @ti.func
    def _p2g(self, dt, scheme: ti.template()):
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            if self.active[p] == 1:
                ph = self.pid[p]
                xp = self.x[p]
                base, w, dw = self._stencil(xp)
                mp = self.mass[p]
                vol = self.vol0[p] * self.J[p]
                svol = vol  # the volume the stress acts over
                pvol = vol  # the volume the particle occupies (volume fractions)
                if ti.static(self.has_porous):
                    n0 = self.phase_porosity[ph]
                    if n0 > 0:  # a skeleton: effective stress over the mixture volume, and
                        svol = vol / (1.0 - n0)  # its grains (incompressible) keep their volume
                        pvol = self.vol0[p]
                vp = self.v[p]
                stress = self.sigma[p]
                for a, b in ti.static(ti.ndrange(self.ns, self.ns)):
                    node, N, gradN = self._weight(base, w, dw, a, b)
                    mom = vp
                    if ti.static(self.transfer == "apic"):
                        dpos = (ti.cast(node - PAD, self.fp)) * self.h - xp
                        mom = vp + self.C[p] @ dpos
                    force = -svol * (stress @ gradN)
                    if ti.static(self.pore_mode):
                        if self.pore_fluid[ph] == 1:  # shared with the skeleton: _pore_forces
                            self.gfs[ph, node[0], node[1]] += force
                            force = ti.Vector.zero(self.fp, 2)
                    if ti.static(self.has_surcharge):
                        force += N * self.ftrac[p] * self.load_scale[ph]
                    self.gm[ph, node[0], node[1]] += N * mp
                    if ti.static(self.fold_force):
                        self.gp[ph, node[0], node[1]] += N * mp * mom + dt * force
                    else:
                        self.gp[ph, node[0], node[1]] += N * mp * mom
                        self.gf[ph, node[0], node[1]] += force
                    if ti.static(self.multiphase):
                        self.gvol[ph, node[0], node[1]] += N * pvol
                if ti.static(self.multiphase and self._cell_phi(scheme)):
                    c, xc = self._cell(xp)
                    self.cvol[ph, c[0], c[1]] += pvol
                    self.cmom[ph, c[0], c[1]] += (xp - xc) * pvol

    @ti.func
    def _walls(self, ph, i, j, v):
        """Boundary conditions of phase ph at the nodes on and beyond each side of the box."""
        return self._apply_walls(ph, i, j, v, v, False)

    @ti.func
    def _apply_walls(self, ph, i, j, v, v_new, decided: ti.template()):
        """The walls on v for phase ph: no_slip zeroes it; slip zeroes its normal component where
        it points into the wall, or (decided: MUSL's remap) exactly where the grid update zeroed
        v_new's. An open side (open to every phase) does nothing. A side that treats every phase
        alike compiles its one kind; one that does not picks the phase's kind (_pinned)."""
        for s in ti.static(range(4)):
            if ti.static(not self.side_open[s]):
                axis = ti.static(self._sides[s][0])
                outward = ti.static(self._sides[s][2])
                if self._on_side(s, i, j):
                    if self._pinned(s, ph):
                        v = ti.Vector.zero(self.fp, 2)
                    else:
                        held = v[axis] * outward > 0  # slip: no flow into the wall
                        if ti.static(decided):
                            held = v_new[axis] == 0.0
                        if held:
                            v[axis] = 0.0
        return v

    @ti.func
    def _pinned(self, s: ti.template(), ph):
        """Whether side s is no_slip for phase ph (compile-time where the side treats every
        phase alike)."""
        # (a Taichi variable: one set from Python constants under ti.static alone keeps False)
        pinned = ti.cast(0, ti.i32)
        kinds = ti.static(self.walls[s])
        if ti.static(len(set(kinds)) == 1):
            if ti.static(kinds[0] == WALL["no_slip"]):
                pinned = 1
        else:
            for k in ti.static(range(self.nphase)):
                if ti.static(kinds[k] == WALL["no_slip"]):
                    if ph == k:
                        pinned = 1
        return pinned == 1

    @ti.func
    def _on_side(self, s: ti.template(), i, j):
        """Whether grid node (i, j) (ghost-padded indices) lies on or beyond side s."""
        on = False
        if ti.static(s == 0):
            on = i - PAD <= 0
        if ti.static(s == 1):
            on = i - PAD >= self.nx
        if ti.static(s == 2):
            on = j - PAD <= 0
        if ti.static(s == 3):
            on = j - PAD >= self.ny
        return on

    @ti.func
    def _grid_update(self, dt, scheme: ti.template()):
        if ti.static(self.multiphase):
            self._grid_update_multi(dt, scheme)
        else:
            self._grid_update_single(dt)

    @ti.func
    def _grid_update_single(self, dt):
        decay = ti.exp(-self.damping[None] * dt)
        ti.loop_config(serialize=self.serial_g)
        for ph, i, j in ti.ndrange(*self.gm.shape):
            m = self.gm[ph, i, j]
            v_old = ti.Vector.zero(self.fp, 2)
            v_new = ti.Vector.zero(self.fp, 2)
            if m > 0 and self.fixed[ph] == 0:
                if ti.static(self.fold_force):  # gp holds m v + dt f (no FLIP: no v^n)
                    v_new = self.gp[ph, i, j] / m
                else:
                    v_old = self.gp[ph, i, j] / m
                    v_new = v_old + dt * self.gf[ph, i, j] / m
                if ti.static(self.has_gravity):
                    v_new += dt * self.gravity[None]
                v_new = self._walls(ph, i, j, v_new * decay)
            self.gv[ph, i, j] = v_new
            self.gw[ph, i, j] = v_old

    @ti.func
    def _phi(self, ph, i, j):
        """Smooth volume fraction of phase ph at node (i, j) (physics.md section 3)."""
        vint = self.node_int[i, j]
        phi = ti.cast(0.0, self.fp)
        if vint > 0:
            phi = self.gvol[ph, i, j] / vint
        if ti.static(self.pore_mode):
            if self.pore_fluid[ph] == 1:  # a pore fluid fills (a share of) the pore space
                phi *= self.gn[i, j]
        return phi

    @ti.func
    def _pore_forces(self):
        """Nodal porosity n = 1 - sum of the porous phases' fractions, and the split of a pore
        fluid's stress force F = -sum V_p sigma_p grad N (V_p its mixture volume): n F on the
        fluid (the weak form of -n grad p), the rest (1 - n) F on the skeletons in proportion
        to their fractions. Fluid and skeleton together take F: action equals reaction."""
        ti.loop_config(serialize=self.serial_g)
        for i, j in ti.ndrange(*self.node_int.shape):
            solid = ti.cast(0.0, self.fp)
            for s in ti.static(self.porous_ids):
                solid += self._phi(s, i, j)
            n = ti.min(ti.max(1.0 - solid, N_MIN), 1.0)
            self.gn[i, j] = n
            for f in ti.static(self.pore_fluid_ids):
                F = self.gfs[f, i, j]
                self.gf[f, i, j] += n * F
                if solid > 0:
                    for s in ti.static(self.porous_ids):
                        if self.fixed[s] == 0:
                            self.gf[s, i, j] += ((1.0 - n) * self._phi(s, i, j) / solid) * F

    @ti.func
    def _pore_smooth(self):
        """A pore fluid's pressure measure, after its update, set to its nodal average weighted
        by the fluid's own volume (its mass: the mixture volume would overweight the fluid in
        the pores, and water then sank into a stone and over-filled it), interpolated back
        (interaction.pore_pressure_smoothing): without it, rows of fluid particles that cross cells while the fluid moves through a moving skeleton jump
        in pressure (in the consolidation scene the pressure within one cell row scattered by
        0.6 p0). Only the volumetric part changes; a viscous part stays per particle."""
        ti.loop_config(serialize=self.serial_g)
        for I in ti.grouped(ti.ndrange(*self.al_node.shape)):
            self.al_node[I] = 0.0
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.pore_fluid[ph] == 1:
                self._scatter(ph, self.x[p], self.eps_v[p], self.mass[p])
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.pore_fluid[ph] == 1:
                eps = self._gather(ph, self.x[p])
                p_new = -self.mat_K[ph] * (eps - self.eps_vp[p])
                if ti.static(self.has_cutoff):
                    if self.mat_cut[ph] == 1:  # no tension; the measure keeps its expansion
                        p_new = self._no_tension(p, ph, p_new)
                self.sigma[p] -= (p_new - self.pressure[p]) * ti.Matrix.identity(self.fp, 2)
                self.pressure[p] = p_new
                self.eps_v[p] = eps

    @ti.func
    def _n_at(self, base, w):
        """The nodal porosity interpolated to a point."""
        n = ti.cast(0.0, self.fp)
        for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
            node = self._node(base, a_, b_)
            n += w[a_, 0] * w[b_, 1] * self.gn[node[0], node[1]]
        return n

    @ti.func
    def _pore_rate(self, ph, base, w, dw, vel: ti.template()):
        """A pore fluid's volumetric rate for its pressure: the mixture continuity
        [div(n v_f) + sum_s div(phi_s v_s)] / n at the particle, the divergences taken from the
        nodal products (exactly the transpose of the n-weighted force above)."""
        flux = ti.cast(0.0, self.fp)
        n_p = ti.cast(0.0, self.fp)
        for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
            node, N, gradN = self._weight(base, w, dw, a_, b_)
            n = self.gn[node[0], node[1]]
            q = n * vel[ph, node[0], node[1]]
            for s in ti.static(self.porous_ids):
                q += self._phi(s, node[0], node[1]) * vel[s, node[0], node[1]]
            flux += q.dot(gradN)
            n_p += N * n
        return flux / ti.max(n_p, N_MIN)

    @ti.func
    def _grid_update_multi(self, dt, scheme: ti.template()):
        """Per node: velocities without drag, the interaction (section 4), walls, fixed phases.

        Particle-based schemes arrive as forces (one-sided sums with the equilibrium correction);
        node-based ones are integrated together with the step's forces (physics.md section 4,
        "Time integration of drag"): unconditionally stable, the momentum kept, and the steady
        state a / lambda (Darcy's velocity) kept at any x = lambda dt."""
        decay = ti.exp(-self.damping[None] * dt)
        P = ti.static(self.nphase)
        ti.loop_config(serialize=self.serial_g)
        for i, j in ti.ndrange(*self.node_int.shape):
            ms = ti.Vector.zero(self.fp, P)
            vo = ti.Matrix.zero(self.fp, P, 2)
            vs = ti.Matrix.zero(self.fp, P, 2)
            if ti.static(drag.of(scheme).particle):
                for k in ti.static(range(len(self.pairs))):
                    a, b = ti.static(self.pairs[k])
                    # equilibrium correction: the pair's forces then sum to zero. A node where one
                    # phase has (almost) no mass cannot take its share: the pair acts there not at
                    # all (below 1% of a full node's mass its explicit drag rate D / m explodes)
                    if self.gm[a, i, j] > self.m_min[a] and self.gm[b, i, j] > self.m_min[b]:
                        f0 = self.gpf[k, 0, i, j]
                        f1 = self.gpf[k, 1, i, j]
                        corr = -0.5 * (f0 + f1)
                        self.gdrag[a, i, j] += f0 + corr
                        self.gdrag[b, i, j] += f1 + corr
            for ph in ti.static(range(P)):
                m = self.gm[ph, i, j]
                ms[ph] = m
                if m > 0 and self.fixed[ph] == 0:
                    v_old = self.gp[ph, i, j] / m
                    v_st = v_old + dt * (self.gf[ph, i, j] + self.gdrag[ph, i, j]) / m
                    if ti.static(self.has_gravity):
                        v_st += dt * self.gravity[None]
                    for d in ti.static(range(2)):
                        vo[ph, d] = v_old[d]
                        vs[ph, d] = v_st[d]
            if ti.static(drag.of(scheme).node):
                if ti.static(P == 2):
                    vs = self._exchange_pair(i, j, dt, scheme, ms, vo, vs)
                else:
                    vs = self._exchange_implicit(i, j, dt, scheme, ms, vs)
            if ti.static(len(self.tie_ids) > 0):
                if self._on_side(3, i, j):
                    vs = self._closed_top_tie(ms, vs)
            for ph in ti.static(range(P)):
                v_new = ti.Vector([vs[ph, 0], vs[ph, 1]]) * decay
                if ms[ph] > 0 and self.fixed[ph] == 0:
                    v_new = self._walls(ph, i, j, v_new)
                self.gv[ph, i, j] = v_new
                self.gw[ph, i, j] = ti.Vector([vo[ph, 0], vo[ph, 1]])

    @ti.func
    def _closed_top_tie(self, ms, vs_in):
        """At a node of a closed top under a surcharge: the skeletons' and pore fluids' vertical
        velocities set to their mass-weighted mean (momentum kept), as an impermeable loading
        plate holds them: no water passes it. Without it the slip wall held the pore water while
        the surcharge pushed the skeleton down beneath it: the wall took the water's share n p of
        the pressure, the load balanced p0 = sigma' + (1 - n) p, and the column settled at
        p = 1.60 p0 (that balance: 1.62 p0) instead of Skempton's B p0 = 0.98 p0
        (docs/seepage.md)."""
        vs = vs_in
        M = ti.cast(0.0, self.fp)
        Py = ti.cast(0.0, self.fp)
        for k in ti.static(self.tie_ids):
            M += ms[k]
            Py += ms[k] * vs[k, 1]
        if M > 0:
            for k in ti.static(self.tie_ids):
                if ms[k] > 0:
                    vs[k, 1] = Py / M
        return vs

    @ti.func
    def _drag_factor(self, k: ti.template(), i, j, scheme: ti.template()):
        """The node-based drag factor D of pair k at node (i, j): mu times the shared volume
        there, the nodal shape-function integral (h^d inside, less at a wall, as the volume
        fractions use: physics.md section 3), times phi_a phi_b for SVF."""
        a, b = ti.static(self.pairs[k])
        D = ti.static(self._factor(scheme))(
            self._phi(a, i, j),
            self._phi(b, i, j),
            self.gm[a, i, j],
            self.gm[b, i, j],
            self.mu[k],
            self.node_int[i, j],
        )
        if ti.static(drag.of(scheme).svf):
            if ti.static(self.kr_cubic):
                # relative permeability k_r = S^3 (docs/seepage.md): the phi factors give
                # k_r = S, so 1/S^2 more, S = the pore fluid's share of the pore space at the
                # node, in [S_MIN, 1]. Both phases take the same D: action equals reaction.
                for f in ti.static((a, b)):
                    if self.pore_fluid[f] == 1:
                        vint = self.node_int[i, j]
                        S = ti.cast(1.0, self.fp)
                        if vint > 0:
                            S = ti.min(ti.max(self.gvol[f, i, j] / vint, S_MIN), 1.0)
                        D /= S * S
        return D

    @ti.func
    def _exchange_pair(self, i, j, dt, scheme: ti.template(), ms, vo, vs_in):
        """Two phases: the exponential-Euler update of the relative velocity w = v_a - v_b,
        exact for a constant force over the step: w' = w^n e^-x + (w* - w^n) (1 - e^-x) / x,
        x = dt D (1/m_a + 1/m_b), w* the velocity after the step's forces alone; the centre of
        mass keeps what the forces gave it. Its steady state is the true a / lambda at any x
        (relaxing w* instead keeps only x e^-x / (1 - e^-x) of it: seepage stops as k falls).
        A fixed phase b: the same for v_a with x = dt D / m_a. The exchange force goes to
        gdrag, equal and opposite. Returns the velocities after the exchange."""
        vs = vs_in
        a, b = ti.static(self.pairs[0])
        ma = ms[a]
        mb = ms[b]
        fa = self.fixed[a]
        fb = self.fixed[b]
        D = self._drag_factor(0, i, j, scheme)
        if ma > 0 and mb > 0 and D > 0 and (fa == 0 or fb == 0):
            va = ti.Vector([vs[a, 0], vs[a, 1]])
            vb = ti.Vector([vs[b, 0], vs[b, 1]])
            ua = ti.Vector([vo[a, 0], vo[a, 1]])
            ub = ti.Vector([vo[b, 0], vo[b, 1]])
            na = va
            nb = vb
            if fa == 0 and fb == 0:
                x = dt * D * (1.0 / ma + 1.0 / mb)
                M = ma + mb
                vc = (ma * va + mb * vb) / M
                w0 = ua - ub
                w = w0 * ti.exp(-x) + ((va - vb) - w0) * _phi1(x)
                na = vc + (mb / M) * w
                nb = vc - (ma / M) * w
            elif fb == 1:
                x = dt * D / ma
                na = ua * ti.exp(-x) + (va - ua) * _phi1(x)
            else:
                x = dt * D / mb
                nb = ub * ti.exp(-x) + (vb - ub) * _phi1(x)
            fab = ma * (na - va) / dt if fa == 0 else -mb * (nb - vb) / dt
            self.gdrag[a, i, j] += fab
            self.gdrag[b, i, j] -= fab
            for d in ti.static(range(2)):
                vs[a, d] = na[d]
                vs[b, d] = nb[d]
        return vs

    @ti.func
    def _exchange_implicit(self, i, j, dt, scheme: ti.template(), ms, vs_in):
        """Three or more phases: backward Euler on the node's small system,
        (M + dt L) v' = M v*, L the drag's Laplacian over the pairs (a fixed phase's velocity
        is 0 and takes the reaction). Its steady state is exact, its transient first order;
        the sum over moving phases of m v is kept, since L's off-diagonal terms are symmetric.
        The matrix is diagonally dominant: elimination needs no pivoting. Returns the
        velocities after the exchange."""
        vs = vs_in
        P = ti.static(self.nphase)
        A = ti.Matrix.zero(self.fp, P, P)
        r = ti.Matrix.zero(self.fp, P, 2)
        for ph in ti.static(range(P)):
            free = ms[ph] > 0 and self.fixed[ph] == 0
            A[ph, ph] = ms[ph] if free else 1.0
            for d in ti.static(range(2)):
                r[ph, d] = ms[ph] * vs[ph, d] if free else 0.0
        for k in ti.static(range(len(self.pairs))):
            a, b = ti.static(self.pairs[k])
            ma = ms[a]
            mb = ms[b]
            D = self._drag_factor(k, i, j, scheme)
            if ma > 0 and mb > 0 and D > 0:
                c = dt * D
                if self.fixed[a] == 0:
                    A[a, a] += c
                    if self.fixed[b] == 0:
                        A[a, b] -= c
                if self.fixed[b] == 0:
                    A[b, b] += c
                    if self.fixed[a] == 0:
                        A[b, a] -= c
        for c in ti.static(range(P)):  # forward elimination
            for rr in ti.static(range(c + 1, P)):
                f = A[rr, c] / A[c, c]
                for cc in ti.static(range(c, P)):
                    A[rr, cc] -= f * A[c, cc]
                for d in ti.static(range(2)):
                    r[rr, d] -= f * r[c, d]
        v = ti.Matrix.zero(self.fp, P, 2)
        for cr in ti.static(range(P)):  # back substitution
            c = ti.static(P - 1 - cr)
            for d in ti.static(range(2)):
                acc = r[c, d]
                for cc in ti.static(range(c + 1, P)):
                    acc -= A[c, cc] * v[cc, d]
                v[c, d] = acc / A[c, c]
        for ph in ti.static(range(P)):
            if ms[ph] > 0 and self.fixed[ph] == 0:
                vn = ti.Vector([v[ph, 0], v[ph, 1]])
                vst = ti.Vector([vs[ph, 0], vs[ph, 1]])
                self.gdrag[ph, i, j] += ms[ph] * (vn - vst) / dt
                for d in ti.static(range(2)):
                    vs[ph, d] = v[ph, d]
        return vs

    @ti.func
    def _cell(self, xp):
        """The cell holding a point, and its centre."""
        c = ti.min(
            ti.max(ti.cast(ti.floor(xp / self.h), ti.i32), 0), ti.Vector([self.nx - 1, self.ny - 1])
        )
        return c, (ti.cast(c, self.fp) + 0.5) * self.h

    def _cell_phi(self, code: int) -> bool:
        """Whether a scheme's step variant gathers the cell-wise reconstruction: only the
        particle SVF schemes that read it (svf_capped by default; compile-time, like the
        scheme itself)."""
        s = drag.of(code)
        return s.particle and s.svf and self.phi_at_particle(s.name) == "cell_linear"

    def _factor(self, code: int):
        """A node-based scheme's drag factor as a Taichi function, compiled once a process."""
        s = drag.of(code)
        f = _TI_FACTORS.get(s.factor)
        if f is None:
            f = _TI_FACTORS[s.factor] = ti.func(s.factor)
        return f

    def _check_factor(self, code: int) -> None:
        """A learner's scheme (methods/drag/user.py, which has called it in Python already), compiled
        once at a half-filled node before the step is: a body Taichi cannot compile is a
        ValueError of one line (the command line's exit 2), not a traceback mid-run."""
        s = drag.of(code)
        f = self._factor(code)
        out = ti.field(self.fp, shape=())

        @ti.kernel
        def trial():
            out[None] = f(0.5, 0.5, 1.0, 1.0, 1.0, 1.0)

        try:
            trial()
        except Exception as exc:  # Taichi's compile errors have no common base (noqa BLE001)
            first = str(exc).strip().splitlines()
            raise ValueError(
                f"interaction.scheme: {s.name}: expected a function Taichi "
                f"compiles, found {type(exc).__name__}: "
                f"{first[-1] if first else ''}"
            ) from None

    def phi_at_particle(self, scheme: str) -> str:
        """How `scheme` evaluates phi^b(x_p): interaction.phi_at_particle, else the scheme's
        default (cell_linear for svf_capped, nodal otherwise)."""
        return ia.phi_at_particle(scheme, self.phi_mode)

    @ti.func
    def _phi_at(self, b, xp, base, w, cell: ti.template()):
        """phi of phase b at a point: from the nodal field, or (cell) the cell-wise linear
        reconstruction phi_0 + grad phi . (x - x_c) (section 3)."""
        phi = ti.cast(0.0, self.fp)
        if ti.static(cell):
            c, xc = self._cell(xp)
            h2 = self.h * self.h
            grad = (12.0 / (h2 * h2)) * self.cmom[b, c[0], c[1]]
            phi = self.cvol[b, c[0], c[1]] / h2 + grad.dot(xp - xc)
            if ti.static(self.pore_mode):
                if self.pore_fluid[b] == 1:
                    phi *= self._n_at(base, w)
        else:
            for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
                node = self._node(base, a_, b_)
                phi += w[a_, 0] * w[b_, 1] * self._phi(b, node[0], node[1])
        return phi

    @ti.func
    def _pair_acts(self, a, b, node):
        """Whether the pair (a, b) acts at a node: both phases above 1% of a full node's mass,
        the condition under which _grid_update_multi applies the equilibrium correction."""
        return (
            self.gm[a, node[0], node[1]] > self.m_min[a]
            and self.gm[b, node[0], node[1]] > self.m_min[b]
        )

    @ti.func
    def _particle_drag(self, scheme: ti.template()):
        """One-sided particle sums (section 4): on each particle p of phase a from phase b,
        N_I mu (v_h^b(x_p) - v_p) V_p, times phi^b(x_p) for SVF (clamped to [0, 1] when
        capped; phi_at_particle says which phi), where b is present at x_p. v_h^b is b's nodal
        velocity averaged over the particle's nodes that carry b's mass. SVF spreads the
        particle's force over the nodes where the pair acts (both phases above 1% of a full
        node's mass), with weights N_I renormalised over them: spread with N_I over all its
        nodes, the shares at nodes the other phase does not reach were dropped there (1.7% of
        the drag at h = 1/32 on the drag_relaxation strip, an O(h) layer that held particle
        SVF at a slope of 1.28). Bang-bang keeps N_I: its O(h) over-count of the shared volume
        is what the dropped shares partly offset (renormalised, its error grew from 0.034 to
        0.056 at h = 1/32; docs/model.md)."""
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            if self.active[p] == 1:
                a = self.pid[p]
                xp = self.x[p]
                base, w, dw = self._stencil(xp)
                vol = self.vol0[p] * self.J[p]
                if ti.static(self.pore_mode):
                    # Darcy's drag per unit of mixture volume: the bang-bang (mixture) form
                    # integrates over the particles' mixture volumes, the SVF form over the
                    # volume each phase fills (docs/seepage.md)
                    if self.pore_fluid[a] == 1:
                        if ti.static(drag.of(scheme).svf):
                            vol *= self._n_at(base, w)
                    elif self.phase_porosity[a] > 0:
                        if ti.static(drag.of(scheme).svf):
                            vol = self.vol0[p]
                        else:
                            vol = vol / (1.0 - self.phase_porosity[a])
                vp = self.v[p]
                for b in ti.static(range(self.nphase)):
                    k = self.pair_of[a, b]  # -1 for a == b: look nothing up then
                    mu = ti.cast(0.0, self.fp)
                    if a != b:
                        mu = self.mu[k]
                    if mu > 0:
                        wsum = ti.cast(0.0, self.fp)
                        ssum = ti.cast(0.0, self.fp)
                        vb = ti.Vector.zero(self.fp, 2)
                        for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
                            node = self._node(base, a_, b_)
                            m = self.gm[b, node[0], node[1]]
                            N = w[a_, 0] * w[b_, 1]
                            if m > 0:
                                wsum += N
                                vb += N * self.gp[b, node[0], node[1]] / m
                            if ti.static(drag.of(scheme).svf):
                                if self._pair_acts(a, b, node):
                                    ssum += N
                            else:
                                ssum = 1.0
                        if wsum > 0 and ssum > 0:
                            frac = ti.cast(1.0, self.fp)
                            if ti.static(drag.of(scheme).svf):
                                frac = self._phi_at(
                                    b, xp, base, w, ti.static(self._cell_phi(scheme))
                                )
                                if ti.static(drag.of(scheme).capped):
                                    frac = ti.min(ti.max(frac, 0.0), 1.0)
                            factor = mu * vol * frac
                            force = factor * (vb / wsum - vp)
                            side = 0 if a < b else 1
                            for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
                                node = self._node(base, a_, b_)
                                N = w[a_, 0] * w[b_, 1]
                                if ti.static(drag.of(scheme).svf):
                                    N = N / ssum if self._pair_acts(a, b, node) else 0.0
                                self.gpf[k, side, node[0], node[1]] += N * force
                                self.gdfac[k, node[0], node[1]] += N * factor

    @ti.func
    def _constraint(self):
        """Volume constraint (section 6) as an exchange between the phases that over-fill.
        The penalty pressure p_c = K_c max(0, s - 1) on the nodal saturation s = sum phi is
        split into the phases' partial pressures p_c^q = p_c phi^q / s (they sum to p_c). Each
        phase is pushed down the gradient of the others' partial pressures, one-sided over its
        own particles, c_I = -V_p N_I(x_p) grad p_c^q(x_p), grad p_c^q(x_p) = sum_J p_c,J^q
        grad N_J(x_p); then, as for the particle-based drag, the equilibrium correction: half
        of c goes to the particle's phase and minus half to q, so the pair's nodal forces sum
        to exactly zero at every node (in the continuum the force on alpha from beta is
        (p_c / 2s)(phi^beta grad phi^alpha - phi^alpha grad phi^beta): away from beta).
        The exchange acts at the nodes where both phases have more than 1% of a full node's
        mass (as the particle-based drag: a share sent to a node without mass would be lost).
        While it acts the mixture's momentum is kept to round-off; a fixed phase's particles
        take part in the sums and its share is a reaction (its velocity stays 0), so with a
        fixed phase only the whole, reaction included, keeps its momentum. V_p is the volume a
        particle fills (a skeleton's grains: V0). A pore fluid (pore_mode) takes no part: its
        fraction is n times its own mixture fraction, so it over-fills the pores only where it
        is itself compressed, and its own pressure resists that (a penalty there, stiffer than
        the fluid, drove a spurious pressure mode in a prototype)."""
        P = ti.static(self.nphase)
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            ph = self.pid[p]
            skip = False
            if ti.static(self.pore_mode):
                skip = self.pore_fluid[ph] == 1
            if self.active[p] == 1 and not skip:
                xp = self.x[p]
                base, w, dw = self._stencil(xp)
                grads = ti.Matrix.zero(self.fp, P, 2)  # grad of each phase's partial pressure
                acts = False
                for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
                    node = self._node(base, a_, b_)
                    sat = ti.cast(0.0, self.fp)
                    for q in ti.static(range(P)):
                        if ti.static(q not in self.pore_fluid_ids):
                            sat += self._phi(q, node[0], node[1])
                    if sat > 1.0:
                        acts = True
                        gradN = self._grad_N(w, dw, a_, b_)
                        share = self.kc[None] * (sat - 1.0) / sat
                        for q in ti.static(range(P)):
                            if ti.static(q not in self.pore_fluid_ids):
                                g = share * self._phi(q, node[0], node[1]) * gradN
                                for d in ti.static(range(2)):
                                    grads[q, d] += g[d]
                if acts:
                    vol = self.vol0[p] * self.J[p]
                    if ti.static(self.has_porous):
                        if self.phase_porosity[ph] > 0:  # a skeleton's grains keep their volume
                            vol = self.vol0[p]
                    for q in ti.static(range(P)):
                        if ti.static(q not in self.pore_fluid_ids):
                            if q != ph:
                                g = ti.Vector([grads[q, 0], grads[q, 1]])
                                for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
                                    node = self._node(base, a_, b_)
                                    # only where both can take their share (as the drag)
                                    if (
                                        self.gm[ph, node[0], node[1]] > self.m_min[ph]
                                        and self.gm[q, node[0], node[1]] > self.m_min[q]
                                    ):
                                        c = (-0.5 * vol * w[a_, 0] * w[b_, 1]) * g
                                        self.gf[ph, node[0], node[1]] += c
                                        self.gf[q, node[0], node[1]] -= c

    @ti.func
    def _drag_rate(self):
        """Largest explicit drag rate D (1/m_a + 1/m_b) over nodes and pairs (particle schemes;
        D = the mean of the two one-sided drag factors). dt <= cfl / rate keeps it monotone."""
        self.drag_rate[None] = 0.0
        ti.loop_config(serialize=self.serial_g)
        for k, i, j in ti.ndrange(*self.gdfac.shape):
            D = 0.5 * self.gdfac[k, i, j]
            a = self.pair_a[k]
            b = self.pair_b[k]
            ma = self.gm[a, i, j]
            mb = self.gm[b, i, j]
            if D > 0 and ma > self.m_min[a] and mb > self.m_min[b]:
                rate = ti.cast(0.0, self.fp)
                if self.fixed[a] == 0:
                    rate += D / ma
                if self.fixed[b] == 0:
                    rate += D / mb
                ti.atomic_max(self.drag_rate[None], rate)

    @ti.func
    def _g2p_velocity(self, dt, al: ti.template()):
        """New particle velocities (PIC / FLIP blend / APIC); USL also moves and updates stress."""
        r = self.flip_ratio[None]
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                xp = self.x[p]
                base, w, dw = self._stencil(xp)
                v_pic = ti.Vector.zero(self.fp, 2)
                dv = ti.Vector.zero(self.fp, 2)
                L = ti.Matrix.zero(self.fp, 2, 2)
                for a, b in ti.static(ti.ndrange(self.ns, self.ns)):
                    node, N, gradN = self._weight(base, w, dw, a, b)
                    vi = self.gv[ph, node[0], node[1]]
                    v_pic += N * vi
                    dv += N * (vi - self.gw[ph, node[0], node[1]])
                    L += vi.outer_product(gradN)
                if ti.static(self.transfer == "flip"):
                    self.v[p] = r * (self.v[p] + dv) + (1.0 - r) * v_pic
                else:
                    self.v[p] = v_pic
                if ti.static(self.transfer == "apic"):
                    self.C[p] = L
                if ti.static(self.update == "usl"):
                    trv = L[0, 0] + L[1, 1]
                    if ti.static(self.pore_mode):
                        if self.pore_fluid[ph] == 1:
                            trv = self._pore_rate(ph, base, w, dw, self.gv)
                    self._constitutive(p, ph, L, dt, trv, al)
                    self._move(p, ph, xp + dt * v_pic)

    @ti.func
    def _p2g_momentum(self):
        """MUSL: map the updated particle momentum back to the grid."""
        ti.loop_config(serialize=self.serial_g)
        for I in ti.grouped(ti.ndrange(*self.gp.shape)):
            self.gp[I] = ti.Vector.zero(self.fp, 2)
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                xp = self.x[p]
                base, w, dw = self._stencil(xp)
                mp = self.mass[p]
                for a, b in ti.static(ti.ndrange(self.ns, self.ns)):
                    node = self._node(base, a, b)
                    N = w[a, 0] * w[b, 1]
                    mom = self.v[p]
                    if ti.static(self.transfer == "apic"):
                        dpos = (ti.cast(node - PAD, self.fp)) * self.h - xp
                        mom += self.C[p] @ dpos
                    self.gp[ph, node[0], node[1]] += N * mp * mom

    @ti.func
    def _grid_remap(self):
        ti.loop_config(serialize=self.serial_g)
        for ph, i, j in ti.ndrange(*self.gm.shape):
            m = self.gm[ph, i, j]
            v = ti.Vector.zero(self.fp, 2)
            if m > 0 and self.fixed[ph] == 0:
                v = self._walls_as_decided(ph, i, j, self.gp[ph, i, j] / m, self.gv[ph, i, j])
            self.gw[ph, i, j] = v

    @ti.func
    def _walls_as_decided(self, ph, i, j, v, v_new):
        """The walls on MUSL's remapped velocity, as the grid update decided them: a slip side
        holds the normal component where it held v^{n+1}'s (zero there) and leaves it free where
        the node was let go. Deciding afresh on the remapped velocity could hold a node in the
        strain rate that the positions let go, or the reverse, and with FLIP that mismatch fed
        energy into every bounce (a block dropped on a slip floor rose higher each time; a block
        hitting a wall at half its wave speed came back with 32% more energy than it had)."""
        return self._apply_walls(ph, i, j, v, v_new, True)

    @ti.func
    def _g2p_musl(self, dt, al: ti.template()):
        """MUSL: strain rate from the remapped velocities, positions from v^{n+1}."""
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                xp = self.x[p]
                base, w, dw = self._stencil(xp)
                L = ti.Matrix.zero(self.fp, 2, 2)
                vx = ti.Vector.zero(self.fp, 2)
                for a, b in ti.static(ti.ndrange(self.ns, self.ns)):
                    node, N, gradN = self._weight(base, w, dw, a, b)
                    L += self.gw[ph, node[0], node[1]].outer_product(gradN)
                    vx += N * self.gv[ph, node[0], node[1]]
                trv = L[0, 0] + L[1, 1]
                if ti.static(self.pore_mode):
                    if self.pore_fluid[ph] == 1:
                        trv = self._pore_rate(ph, base, w, dw, self.gw)
                self._constitutive(p, ph, L, dt, trv, al)
                self._move(p, ph, xp + dt * vx)

    @ti.func
    def _constitutive(self, p, ph, L, dt, trv, al: ti.template()):
        """Strain-rate update of one particle's state and stress (materials.py has the law).
        `trv` is the volumetric rate the pressure follows: tr D, or a pore fluid's mixture
        continuity (its volume J still follows its own velocity). With anti-locking (al > 0)
        only the kinematics and the trial deviatoric stress are updated here; the stress waits
        for the averaged volumetric strain (_anti_lock)."""
        D = 0.5 * (L + L.transpose())
        trD = D[0, 0] + D[1, 1]
        F = ti.Matrix.identity(self.fp, 2) + dt * L
        if ti.static(al == 4):
            # bbar: the volume and the volumetric strain follow the cell's mean rate
            # (_bbar); a pore fluid's and a neo_hookean particle's volume still follow its own
            # velocity (the latter's is det F)
            self.al_trv[p] = trv
            c0, xc0 = self._cell(self.x[p])
            self.al_c0[p] = c0
            if self._own_volume(ph) == 1:
                self.J[p] *= F.determinant()
        else:
            self.J[p] *= F.determinant()
            self.eps_v[p] += dt * trv
        hyper = ti.cast(0, ti.i32)  # (a Taichi variable, not a Python bool: see _pinned)
        if ti.static(self.has_hyper):
            if self.mat_model[ph] == NEO_HOOKEAN:
                # F <- (I + dt L) F; its volumetric strain is ln det F, exactly (the
                # anti-locking averages read it as any phase's eps_v)
                hyper = 1
                Fp = F @ self.F[p]
                self.F[p] = Fp
                if ti.static(al != 4):  # (bbar integrates the cell's mean rate instead)
                    self.eps_v[p] = ti.log(Fp.determinant())
        tau = self.tau[p]
        if ti.static(self.has_shear):
            G = self.mat_G[ph]
            if G > 0 and hyper == 0:  # neo_hookean's deviator comes from F (_stress)
                W = 0.5 * (L - L.transpose())
                D3 = ti.Matrix([[D[0, 0], D[0, 1], 0.0], [D[1, 0], D[1, 1], 0.0], [0.0, 0.0, 0.0]])
                W3 = ti.Matrix([[W[0, 0], W[0, 1], 0.0], [W[1, 0], W[1, 1], 0.0], [0.0, 0.0, 0.0]])
                dev = D3 - (trD / 3.0) * ti.Matrix.identity(self.fp, 3)
                tau += dt * (2.0 * G * dev + W3 @ tau - tau @ W3)
        if ti.static(al == 0):
            self._stress(p, ph, tau, self.eps_v[p] - self.eps_vp[p], D)
        else:
            self.tau[p] = tau
            self.rate[p] = D

    @ti.func
    def _stress(self, p, ph, tau, e_el, D):
        """Stress from the trial deviatoric stress and the elastic volumetric strain e_el:
        p = -K e_el, the return mapping for a plastic phase, the viscous part from D."""
        K = self.mat_K[ph]
        p_el = -K * e_el
        if ti.static(self.has_hyper):
            if self.mat_model[ph] == NEO_HOOKEAN:
                tau, p_el = self._neo_hookean(p, ph, e_el)
        if ti.static(self.has_cutoff):
            if self.mat_cut[ph] == 1:
                p_el = self._no_tension(p, ph, p_el)
        if ti.static(self.has_plastic):
            if self.mat_model[ph] == ELASTOPLASTIC:
                tau, p_el, deps_vp, dxi = self._return_mapping(
                    tau,
                    p_el,
                    K,
                    self.mat_G[ph],
                    self.mat_alpha[ph],
                    self.mat_k[ph],
                    self.mat_beta[ph],
                )
                self.eps_vp[p] += deps_vp
                self.xi[p] += dxi
        self.tau[p] = tau
        self.pressure[p] = p_el
        s = ti.Matrix([[tau[0, 0] - p_el, tau[0, 1]], [tau[1, 0], tau[1, 1] - p_el]])
        if ti.static(self.has_viscosity):
            s += 2.0 * self.mat_viscosity[ph] * D
        self.sigma[p] = s

    @ti.func
    def _neo_hookean(self, p, ph, lnJ):
        """The Cauchy stress of the compressible Neo-Hookean law (materials.py), from the
        particle's F: tau_K = G (F F^T - I) + lambda lnJ I (3 x 3, F_zz = 1), sigma = tau_K / J.
        lnJ is ln det F, or under anti-locking the averaged volumetric strain that replaces it
        in the lambda term. Returns (deviator of sigma, pressure -tr(sigma) / 3)."""
        Fp = self.F[p]
        J = Fp.determinant()
        b = Fp @ Fp.transpose()
        G = self.mat_G[ph]
        lam = self.mat_lam[ph]
        s3 = (
            ti.Matrix(
                [
                    [G * (b[0, 0] - 1.0) + lam * lnJ, G * b[0, 1], 0.0],
                    [G * b[1, 0], G * (b[1, 1] - 1.0) + lam * lnJ, 0.0],
                    [0.0, 0.0, lam * lnJ],
                ]
            )
            / J
        )
        pr = -(s3[0, 0] + s3[1, 1] + s3[2, 2]) / 3.0
        return s3 + pr * ti.Matrix.identity(self.fp, 3), pr

    @ti.func
    def _no_tension(self, p, ph, p_el):
        """A fluid holds no tension (pores that are not full, free water that parts):
        p = max(p_el, 0). The measure keeps its expansion, the space the water has left
        unfilled: pressed again, the water fills it first and its pressure rises only then.
        (Forgetting it, eps_v = eps_vp, ratcheted the pressure noise of full pores into a
        mean compression: the permeameter drained at darcy_ratio 0.82. Keeping tension where
        the fluid's nodal share S_p is near 1 went unstable in the bang-bang permeameter, and
        a blend of the two raised its pressure_field_error from 0.89 to 3.7.)"""
        return ti.max(p_el, 0.0)

    @ti.func
    def _anti_lock(self, al: ti.template(), dt):
        """Anti-locking (physics.md section 5), per moving phase, on the elastic volumetric
        strain e = eps_v - eps_vp: cell_average, theta_c = sum_{p in c} V_p e_p / sum V_p, the
        same for every particle of the phase in cell c; jbar, projected through the nodes,
        e_I = sum_p N_I V0_p e_p / sum_p N_I V0_p and e_p = sum_I N_I(x_p) e_I (the grid-
        projected J-bar of Zhao, Jiang and Choo, on the logarithmic volumetric strain). Only the
        volumetric part of the stress changes; the trial deviatoric stress stays per particle,
        and then the return mapping and the viscous part act as without it."""
        if ti.static(al == 1 or al == AL_PER_PHASE):
            self._cell_sums(SUM_STRAIN)
        if ti.static(al == 1):
            ti.loop_config(serialize=self.serial_p)
            for p in range(self.n):
                ph = self.pid[p]
                if self.active[p] == 1 and self.fixed[ph] == 0:
                    c, xc = self._cell(self.x[p])
                    self._anti_locked_stress(
                        p, ph, self.al_cell[ph, c[0], c[1], 0] / self.al_cell[ph, c[0], c[1], 1]
                    )
        if ti.static(al == 2):
            ti.loop_config(serialize=self.serial_g)
            for I in ti.grouped(ti.ndrange(*self.al_node.shape)):
                self.al_node[I] = 0.0
            ti.loop_config(serialize=self.serial_scatter)
            for p in range(self.n):
                ph = self.pid[p]
                if self.active[p] == 1 and self.fixed[ph] == 0:
                    self._scatter(ph, self.x[p], self._averaged_strain(p, ph), self.vol0[p])
            ti.loop_config(serialize=self.serial_p)
            for p in range(self.n):
                ph = self.pid[p]
                if self.active[p] == 1 and self.fixed[ph] == 0:
                    self._anti_locked_stress(p, ph, self._gather(ph, self.x[p]))

        if ti.static(al == 3 or al == AL_PER_PHASE):
            # auto: the other phases take their cell's mean (al_cell, above)
            self._smooth_strain(al == AL_PER_PHASE)
        if ti.static(al == 4):
            self._bbar(dt)

    @ti.func
    def _cell_sums(self, what: ti.template()):
        """al_cell[ph, c] = (sum V q, sum V) over the moving particles of each phase in cell c:
        q the elastic volumetric strain (SUM_STRAIN, _averaged_strain; by the current cell),
        bbar's rate at the cell it had when the rate was taken (SUM_RATE) or the pressure
        (SUM_PRESSURE; by the current cell)."""
        ti.loop_config(serialize=self.serial_g)
        for I in ti.grouped(ti.ndrange(*self.al_cell.shape)):
            self.al_cell[I] = 0.0
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                c, xc = self._cell(self.x[p])
                q = self.pressure[p]
                if ti.static(what == SUM_RATE):
                    c = self.al_c0[p]
                    q = self.al_trv[p]
                elif ti.static(what == SUM_STRAIN):
                    q = self._averaged_strain(p, ph)
                V = self.vol0[p] * self.J[p]
                self.al_cell[ph, c[0], c[1], 0] += V * q
                self.al_cell[ph, c[0], c[1], 1] += V

    @ti.func
    def _averaged_strain(self, p, ph):
        """What the averages and the fit take of a particle's elastic volumetric strain: all of
        it, or a cut-off fluid's compression min(e, 0) alone: the expansion it keeps is pore
        space left unfilled, not strain, and averaged into its neighbours it over-filled the
        pores (smooth: max_saturation 1.82 in the permeameter; the cell average: 1.25 in
        filter_stone, its pressure_field_error 1.26 against 0.19 off)."""
        e = self.eps_v[p] - self.eps_vp[p]
        if ti.static(self.has_cutoff):
            if self.mat_cut[ph] == 1:
                e = ti.min(e, 0.0)
        return e

    @ti.func
    def _own_volume(self, ph):
        """1 where bbar leaves a particle's volume to its own velocity: a pore fluid (its
        pressure measure is the mixture continuity's) and a neo_hookean solid (J = det F; its
        lambda term takes the cell-rate strain, as the other methods put their average there)."""
        own = ti.cast(0, ti.i32)
        if ti.static(self.pore_mode):
            if self.pore_fluid[ph] == 1:
                own = 1
        if ti.static(self.has_hyper):
            if self.mat_model[ph] == NEO_HOOKEAN:
                own = 1
        return own

    @ti.func
    def _bbar(self, dt):
        """bbar, the energy-consistent cell average (B-bar, mean dilatation; Hughes 1980): the
        averaged volumetric measure is used the same way in the strain and in the force. Each
        particle's volumetric strain (and volume) grows by its cell's volume-weighted mean
        rate, Dbar_c = sum V trD / sum V over the cell it had when its rate was taken; its
        stress is then its own; the force takes, for the volumetric part, the cell's mean
        pressure pbar_c = sum V p / sum V over the cell it has for the next step's P2G. Then
        the pressure's work on the grid, sum_q V_q pbar_c trD_q = sum_c pbar_c V_c Dbar_c, is
        the rate of the particles' stored energy, sum_p V_p p_p Dbar_c, also when particles
        change cells. Fluids and elastoplastic phases blend in their own share b (rate and
        pressure alike, which keeps the identity)."""
        self._cell_sums(SUM_RATE)
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                c = self.al_c0[p]
                b = self.al_beta[ph]
                dbar = self.al_cell[ph, c[0], c[1], 0] / self.al_cell[ph, c[0], c[1], 1]
                rate = (1.0 - b) * dbar + b * self.al_trv[p]
                if self._own_volume(ph) == 0:
                    self.J[p] *= ti.exp(dt * rate)
                self.eps_v[p] += dt * rate
                self._stress(p, ph, self.tau[p], self.eps_v[p] - self.eps_vp[p], self.rate[p])
        self._cell_sums(SUM_PRESSURE)
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                c, xc = self._cell(self.x[p])
                pbar = self.al_cell[ph, c[0], c[1], 0] / self.al_cell[ph, c[0], c[1], 1]
                shift = (1.0 - self.al_beta[ph]) * (self.pressure[p] - pbar)
                self.sigma[p] += shift * ti.Matrix.identity(self.fp, 2)

    @ti.func
    def _smooth_strain(self, cell_others: ti.template()):
        """smoothed (docs/seepage.md, "Smoothed anti-locking"), per moving phase.
        A fluid stores a smoothed strain: each step a particle's elastic volumetric strain
        relaxes by lam toward the weighted least-squares linear fit of its 2 x 2-cell block
        (the blocks' offset alternating step by step), and its volume J with it, so that its
        density and its pressure stay one; its stress is then its own. The fit keeps a linear
        field (a fluid at rest under gravity) exactly, and, an orthogonal projection, it only
        lowers the strain energy; noise cannot freeze in the particles' history (one that
        crosses into another cell takes on its neighbours' strain in a few steps). lam =
        SMOOTH_RELAX min(1, |v| / (SMOOTH_MACH c)): a fluid at rest keeps the particle-scale
        pressures that hold irregular particles in equilibrium (with lam constant, a jittered
        column never settled). A solid's or an elastoplastic phase's own strain stays
        unchanged (stored, a linear-hat cantilever turned several times too soft in a
        prototype); its stress takes the cells' means carried cell -> node -> cell (a node the
        volume-weighted mean of its cells, a cell the mean of its four nodes, which averages a
        cell checkerboard away), blended with its own strain by the stabilising share.
        A fluid with the tension cut-off has its compression min(e, 0) fitted and relaxed: the
        expansion it keeps is pore space left unfilled, not strain (smoothed with the rest, it
        grew to 0.062 in the permeameter's stone and the pores over-filled to 1.82).
        `cell_others` (auto): a phase other than a fluid takes its cell's mean instead (al_cell,
        gathered by _anti_lock), as under cell_average."""
        ti.loop_config(serialize=self.serial_g)
        for I in ti.grouped(ti.ndrange(*self.al_fit.shape)):
            self.al_fit[I] = 0.0
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                c, xc = self._cell(self.x[p])
                V = self.vol0[p]
                e = self._averaged_strain(p, ph)
                d = (self.x[p] - xc) / self.h
                sums = ti.Vector(
                    [
                        V,
                        V * d[0],
                        V * d[1],
                        V * d[0] * d[0],
                        V * d[0] * d[1],
                        V * d[1] * d[1],
                        V * e,
                        V * e * d[0],
                        V * e * d[1],
                        1.0,
                    ]
                )
                for k in ti.static(range(10)):
                    self.al_fit[ph, c[0], c[1], k] += sums[k]
        ti.loop_config(serialize=self.serial_g)
        for ph, i, j in ti.ndrange(self.al_fit.shape[0], self.nx + 1, self.ny + 1):
            se = ti.cast(0.0, self.fp)
            sw = ti.cast(0.0, self.fp)
            for a_, b_ in ti.static(ti.ndrange(2, 2)):
                ci = i - 1 + a_
                cj = j - 1 + b_
                if 0 <= ci and ci < self.nx and 0 <= cj and cj < self.ny:
                    se += self.al_fit[ph, ci, cj, 6]
                    sw += self.al_fit[ph, ci, cj, 0]
            self.al_node[ph, i + PAD, j + PAD, 0] = se / sw if sw > 0 else 0.0
            self.al_node[ph, i + PAD, j + PAD, 1] = sw
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            ph = self.pid[p]
            if self.active[p] == 1 and self.fixed[ph] == 0:
                c, xc = self._cell(self.x[p])
                if self.mat_model[ph] == FLUID:
                    fit = self._block_fit(ph, c, (self.x[p] - xc) / self.h, self.al_par[None])
                    lam = SMOOTH_RELAX * ti.min(
                        1.0, self.v[p].norm() / (SMOOTH_MACH * self.c_wave[ph])
                    )
                    de = lam * (self.eps_vp[p] + fit - self.eps_v[p])
                    if ti.static(self.has_cutoff):
                        if self.mat_cut[ph] == 1:
                            # the compression moves toward the fit; a particle that keeps
                            # unfilled pores fills them first, as when it is pressed
                            de = lam * (fit - ti.min(self.eps_v[p] - self.eps_vp[p], 0.0))
                    self.eps_v[p] += de
                    self.J[p] *= ti.exp(de)
                    self._stress(p, ph, self.tau[p], self.eps_v[p] - self.eps_vp[p], self.rate[p])
                else:
                    e_avg = ti.cast(0.0, self.fp)
                    if ti.static(cell_others):
                        e_avg = self.al_cell[ph, c[0], c[1], 0] / self.al_cell[ph, c[0], c[1], 1]
                    else:
                        for a_, b_ in ti.static(ti.ndrange(2, 2)):
                            e_avg += 0.25 * self.al_node[ph, c[0] + a_ + PAD, c[1] + b_ + PAD, 0]
                    self._anti_locked_stress(p, ph, e_avg)
        ti.loop_config(serialize=True)
        for _ in range(1):
            self.al_par[None] = 1 - self.al_par[None]

    @ti.func
    def _block_fit(self, ph, c, d, off):
        """The weighted least-squares linear fit of the phase's strain over the particles of
        the 2 x 2-cell block holding cell c (blocks start at cells of parity `off`, which
        alternates step by step; cells outside the domain hold none), at offset d (in cells)
        from c's centre. Per step it is an orthogonal projection in the volume-weighted inner
        product, so relaxing toward it only lowers the strain energy."""
        of = ti.Vector([ti.floor((c[0] - off) / 2.0), ti.floor((c[1] - off) / 2.0)])
        o = ti.cast(of, ti.i32) * 2 + off
        S = ti.Vector([0.0] * 10, self.fp)
        for a_, b_ in ti.static(ti.ndrange(2, 2)):
            ci = o[0] + a_
            cj = o[1] + b_
            if 0 <= ci and ci < self.nx and 0 <= cj and cj < self.ny:
                T = ti.Vector([self.al_fit[ph, ci, cj, k] for k in ti.static(range(10))])
                ox = ti.cast(ci - c[0], self.fp)
                oy = ti.cast(cj - c[1], self.fp)
                S[0] += T[0]
                S[1] += T[1] + ox * T[0]
                S[2] += T[2] + oy * T[0]
                S[3] += T[3] + 2.0 * ox * T[1] + ox * ox * T[0]
                S[4] += T[4] + ox * T[2] + oy * T[1] + ox * oy * T[0]
                S[5] += T[5] + 2.0 * oy * T[2] + oy * oy * T[0]
                S[6] += T[6]
                S[7] += T[7] + ox * T[6]
                S[8] += T[8] + oy * T[6]
                S[9] += T[9]
        return self._fit_at(S, d)

    @ti.func
    def _fit_at(self, S, d):
        """The fit from its sums S (al_fit's order) at offset d: the weighted mean plus the
        least-squares gradient about the weighted centre (a 1e-3 ridge keeps particles in a
        line from a wild slope; with fewer than three particles, the mean alone)."""
        w = S[0]
        em = S[6] / w
        m = ti.Vector([S[1] / w, S[2] / w])
        cxx = S[3] / w - m[0] * m[0]
        cxy = S[4] / w - m[0] * m[1]
        cyy = S[5] / w - m[1] * m[1]
        cex = S[7] / w - em * m[0]
        cey = S[8] / w - em * m[1]
        out = em
        if S[9] > 2.5:
            eps = 1e-3
            det = (cxx + eps) * (cyy + eps) - cxy * cxy
            gx = ((cyy + eps) * cex - cxy * cey) / det
            gy = ((cxx + eps) * cey - cxy * cex) / det
            out = em + gx * (d[0] - m[0]) + gy * (d[1] - m[1])
        return out

    @ti.func
    def _anti_locked_stress(self, p, ph, e_avg):
        """The stress from the averaged elastic volumetric strain, blended with the particle's
        own share b (the stabilisation) for fluids and elastoplastic phases."""
        b = self.al_beta[ph]
        e = (1.0 - b) * e_avg + b * (self.eps_v[p] - self.eps_vp[p])
        self._stress(p, ph, self.tau[p], e, self.rate[p])

    @ti.func
    def _scatter(self, ph, xp, value, weight):
        """One particle's share of a nodal projection: al_node[ph, I] += N_I (w v, w)."""
        base, w, dw = self._stencil(xp)
        for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
            node = self._node(base, a_, b_)
            N = w[a_, 0] * w[b_, 1]
            self.al_node[ph, node[0], node[1], 0] += N * weight * value
            self.al_node[ph, node[0], node[1], 1] += N * weight

    @ti.func
    def _gather(self, ph, xp):
        """The projection back at a point: sum_I N_I (sum N w v / sum N w)_I."""
        base, w, dw = self._stencil(xp)
        v = ti.cast(0.0, self.fp)
        for a_, b_ in ti.static(ti.ndrange(self.ns, self.ns)):
            node = self._node(base, a_, b_)
            wv = self.al_node[ph, node[0], node[1], 1]
            if wv > 0:
                v += w[a_, 0] * w[b_, 1] * self.al_node[ph, node[0], node[1], 0] / wv
        return v

    @ti.func
    def _move(self, p, ph, xn):
        """New position; a closed side holds the particle (counted), an open one lets it go."""
        gone = False
        xq = ti.Vector([xn[0], xn[1]])
        for s in ti.static(range(4)):
            axis = ti.static(self._sides[s][0])
            edge = ti.static(self._sides[s][1])
            past = False
            if ti.static(s % 2 == 0):
                past = xq[axis] < edge
            else:
                past = xq[axis] > edge
            if past:
                if ti.static(self.side_open[s]):
                    # it goes once no node on or inside the side can see it: until then it
                    # still fills its share of the edge node's support, as the fluid beyond an
                    # outlet does (deleted at the side, it left the edge node half empty)
                    beyond = edge - xq[axis] if ti.static(s % 2 == 0) else xq[axis] - edge
                    if beyond >= self._reach * self.h:
                        gone = True
                else:
                    xq[axis] = edge
                    ti.atomic_add(self.clamped[ph], 1)
        if gone:
            self.active[p] = 0
            m = self.mass[p]
            ti.atomic_add(self.outflow[ph, 0], m)
            ti.atomic_add(self.outflow[ph, 1], m * self.v[p][0])
            ti.atomic_add(self.outflow[ph, 2], m * self.v[p][1])
        self.x[p] = xq

    @ti.func
    def _scan(self, cfl_h):
        """One pass per step: the CFL step over all moving particles, and the stability check.

        Returns the CFL step, or -1 if some particle is non-finite, collapsed or runaway (then
        `bad` and `speed` say which phase)."""
        for ph in ti.static(range(self.nphase)):
            self.speed[ph] = 0.0
            self.bad[ph] = 0
        self.scan_min[None] = NO_LIMIT
        self.scan_bad[None] = 0
        # one loop per moving phase over its own particles, each reduction into a 0-D field:
        # Taichi then accumulates per thread (atomics into one shared slot per particle, by
        # every thread, cost as much as the rest of a single-phase step)
        for q in ti.static(range(len(self._moving_ranges))):
            k, a, b = ti.static(self._moving_ranges[q])
            spd = ti.static(self._scan_speed[q])
            nbad = ti.static(self._scan_nbad[q])
            spd[None] = 0.0
            nbad[None] = 0
            c = self.c_wave[k]
            lim = self.runaway[k]
            ti.loop_config(serialize=self.serial_p)
            for p in range(a, b):
                if self.active[p] == 1:
                    s = self.v[p].norm()
                    if not (s <= lim) or not (self.J[p] > 0):  # NaN compares false
                        nbad[None] += 1
                    ti.atomic_max(spd[None], s)
                    ti.atomic_min(self.scan_min[None], ti.cast(cfl_h, self.fp) / (c + s))
            self.speed[k] = spd[None]
            self.bad[k] = nbad[None]
            self.scan_bad[None] += nbad[None]
        result = ti.cast(self.scan_min[None], ti.f64)
        if self.scan_bad[None] > 0:
            result = -1.0
        return result

    @ti.kernel
    def _substep(
        self,
        dt_: ti.f64,
        cfl_h: ti.f64,
        scheme: ti.template(),
        constraint: ti.template(),
        al: ti.template(),
    ) -> ti.f64:
        """One whole step in one launch: each top-level loop below runs after the one before.
        `scheme` and `constraint` are compile-time: one cached variant per choice, compiled on
        first use. Returns the next CFL step, or -1 if the state went unstable (see _scan)."""
        dt = ti.cast(dt_, self.fp)
        self._clear_grid(scheme)
        self._p2g(dt, scheme)
        if ti.static(self.pore_mode):
            self._pore_forces()
        if ti.static(constraint):
            self._constraint()
        if ti.static(drag.of(scheme).particle):
            self._particle_drag(scheme)
        self._grid_update(dt, scheme)
        self._g2p_velocity(dt, al)
        if ti.static(self.update == "musl"):
            self._p2g_momentum()
            self._grid_remap()
            self._g2p_musl(dt, al)
        if ti.static(al != 0):
            self._anti_lock(al, dt)
        if ti.static(self.pore_smoothing):
            self._pore_smooth()
        if ti.static(drag.of(scheme).particle):
            self._drag_rate()
        return self._scan(cfl_h)

    @ti.kernel
    def _estimate_drag_kernel(self, scheme: ti.template()):
        """The particle schemes' drag rate of the current state (before a step has run)."""
        self._clear_grid(scheme)
        self._p2g(0.0, scheme)
        if ti.static(self.pore_mode):
            self._pore_forces()
        self._particle_drag(scheme)
        self._drag_rate()

    def _estimate_drag(self):
        if self.multiphase and drag.get(self.scheme).particle:
            self._estimate_drag_kernel(drag.code(self.scheme))

    @ti.kernel
    def _emit(self, t: ti.f64):
        """A source's next batches appear (their positions and velocities were set at seeding)."""
        for p in range(self.n):
            if self.t_emit[p] >= 0 and self.t_emit[p] <= t:
                self.active[p] = 1
                self.t_emit[p] = -1.0

    @ti.kernel
    def _scan_kernel(self, cfl_h: ti.f64) -> ti.f64:
        return self._scan(cfl_h)

    @ti.kernel
    def _diagnose(self):
        ti.loop_config(serialize=True)
        for ph, k in ti.ndrange(*self.diag.shape):
            self.diag[ph, k] = 0.0
        ti.loop_config(serialize=self.serial_p)
        for p in range(self.n):
            if self.active[p] == 1:
                ph = self.pid[p]
                m = self.mass[p]
                vp = self.v[p]
                self.diag[ph, 0] += m
                self.diag[ph, 1] += m * vp[0]
                self.diag[ph, 2] += m * vp[1]
                self.diag[ph, 3] += 0.5 * m * vp.dot(vp)
                self.diag[ph, 4] += 1.0

    # =====================================================================================
    # stepping
    def _check_alive(self):
        if self.generation != runtime.generation():
            raise RuntimeError(
                "Taichi was re-initialised (another precision or arch) after this "
                "Simulation was built; build it again"
            )

    def max_speeds(self) -> np.ndarray:
        self._scan_kernel(1.0)
        return self._phase_table()[:, len(DIAG) + 3].copy()

    def choose_dt(self) -> StepInfo:
        """The step: the scene's fixed dt, or the smallest of the registered limits."""
        fixed = self.scenario.time.dt
        if fixed is not None:
            return StepInfo(fixed, "fixed")
        best = StepInfo(math.inf, "none")
        for lim in self.dt_limits:
            dt = lim.limit(self)
            if dt < best.dt:
                best = StepInfo(dt, lim.name)
        if not math.isfinite(best.dt):  # nothing moves and nothing limits: one output interval
            best = StepInfo(self.scenario.time.output_every, "output")
        return best

    def step(self, dt: float | None = None) -> StepInfo:
        """Advance one step (dt from choose_dt unless given); raises SimulationUnstable."""
        return self._step(StepInfo(dt, "given") if dt is not None else self.choose_dt())

    def _step(self, info: StepInfo) -> StepInfo:
        self._check_alive()
        dt = info.dt
        code = drag.code(self.scheme)
        self.schemes_compiled.add(self.scheme)
        if self.has_surcharge:
            self._set_load_scale(self.time, dt)
        self.anti_locking_compiled.add(self.anti_locking)
        if self._emit_pending and self.time >= self._emit_pending[0] - TIME_EPS:
            while self._emit_pending and self.time >= self._emit_pending[0] - TIME_EPS:
                self._emit_pending.pop(0)
            self._emit(self.time + TIME_EPS)
        self._cfl_before = self._cfl_dt  # the CFL limit this step had (for _check_stable)
        self._cfl_dt = self._substep(
            dt, self.scenario.time.cfl * self.h, code, bool(self.volume_constraint), self._al_code()
        )
        self.time += dt
        self.steps += 1
        self.last_dt = info
        self._check_stable(dt)
        return info

    def _check_stable(self, dt: float) -> None:
        """NaN, a collapsed volume or a runaway speed stops the run, naming where and what to try."""
        if self._cfl_dt >= 0:
            return
        raise _unstable(self, dt)

    def advance(self, steps: int | None = None, until: float | None = None, callback=None) -> None:
        """Step `steps` times, or until `time >= until` (the last step is shortened to land on it)."""
        if steps is None and until is None:
            raise ValueError("advance needs steps or until")
        done = 0
        while (steps is None or done < steps) and (
            until is None or self.time < until - TIME_EPS * max(abs(until), 1.0)
        ):
            info = self.choose_dt()
            if until is not None and self.time + info.dt > until:
                info = StepInfo(until - self.time, info.limit, shortened=True)
            self._step(info)
            done += 1
            if callback:
                callback(self)

    # =====================================================================================
    # reading the state
    def diagnostics(self) -> dict[str, dict[str, float]]:
        """Per phase: mass, momentum, mass-averaged velocity, kinetic energy, count, outflow."""
        self._check_alive()
        self._diagnose()
        t = self._phase_table()
        d, out = t[:, : len(DIAG)], t[:, len(DIAG) : len(DIAG) + 3]
        res = {}
        for i, name in enumerate(self.phase_names):
            m = d[i, 0]
            res[name] = {
                "mass": m,
                "px": d[i, 1],
                "py": d[i, 2],
                "vx": d[i, 1] / m if m > 0 else 0.0,
                "vy": d[i, 2] / m if m > 0 else 0.0,
                "ke": d[i, 3],
                "count": int(round(d[i, 4])),
                "outflow_mass": out[i, 0],
                "outflow_px": out[i, 1],
                "outflow_py": out[i, 2],
            }
        return res

    def _phase_table(self) -> np.ndarray:
        """Per phase, in one kernel (a to_numpy per field would compile a kernel per field):
        diag (DIAG), outflow (mass, px, py), speed, bad, clamped."""
        t = np.zeros((self.nphase, len(DIAG) + 6), dtype=self.np_fp)
        self._read_phases(t)
        return t

    @ti.kernel
    def _read_phases(self, t: ti.types.ndarray()):
        nd = ti.static(len(DIAG))
        for ph in range(t.shape[0]):
            for k in ti.static(range(nd)):
                t[ph, k] = self.diag[ph, k]
            for k in ti.static(range(3)):
                t[ph, nd + k] = self.outflow[ph, k]
            t[ph, nd + 3] = self.speed[ph]
            t[ph, nd + 4] = ti.cast(self.bad[ph], self.fp)
            t[ph, nd + 5] = ti.cast(self.clamped[ph], self.fp)

    def clamp_counts(self) -> dict[str, int]:
        c = self._phase_table()[:, len(DIAG) + 5]
        return {name: int(c[i]) for i, name in enumerate(self.phase_names)}

    PARTICLE_ARRAYS = (
        "x",
        "v",
        "mass",
        "volume",
        "pressure",
        "stress",
        "plastic_strain",
        "J",
        "active",
    )

    def particles(
        self, phase: str | int, include_inactive: bool = False, fields=PARTICLE_ARRAYS
    ) -> dict[str, np.ndarray]:
        """numpy copies of one phase's particle arrays (active particles unless asked); `fields`
        names the ones to read back (observers that sample every output read only what they use)."""
        self._check_alive()
        i = phase if isinstance(phase, int) else self.phase_names.index(phase)
        a, b = int(self.offsets[i]), int(self.offsets[i + 1])
        # one kernel copies every particle array of the phase (a to_numpy per field would
        # compile a kernel per field)
        out = np.zeros((b - a, len(EXPORT_COLUMNS)), dtype=self.np_fp)
        if b > a:
            self._export_particles(out, a)
        col = {name: k for k, name in enumerate(EXPORT_COLUMNS)}
        act = out[:, col["active"]] == 1
        keep = slice(None) if include_inactive else act
        read = {
            "x": lambda: out[:, 0:2],
            "v": lambda: out[:, 2:4],
            "mass": lambda: out[:, col["mass"]],
            "volume": lambda: out[:, col["volume"]],
            "pressure": lambda: out[:, col["pressure"]],
            "stress": lambda: out[:, col["s00"] : col["s11"] + 1].reshape(-1, 2, 2),
            "plastic_strain": lambda: out[:, col["plastic_strain"]],
            "J": lambda: out[:, col["J"]],
            "active": lambda: act,
            # the elastic volumetric strain eps_v - eps_vp (expansion positive): a fluid's
            # pressure measure, p = -K e (with tension_cutoff, its expansion is pore space the
            # fluid holds unfilled); not in PARTICLE_ARRAYS, so snapshots do not carry it
            "volumetric_strain": lambda: out[:, col["volumetric_strain"]],
        }
        return {k: np.array(read[k]()[keep]) for k in fields}

    @ti.kernel
    def _export_particles(self, out: ti.types.ndarray(), a: ti.i32):
        """Particles a .. a + len(out) into out's EXPORT_COLUMNS."""
        for r in range(out.shape[0]):
            p = a + r
            out[r, 0] = self.x[p][0]
            out[r, 1] = self.x[p][1]
            out[r, 2] = self.v[p][0]
            out[r, 3] = self.v[p][1]
            out[r, 4] = self.mass[p]
            out[r, 5] = self.vol0[p] * self.J[p]
            out[r, 6] = self.pressure[p]
            s = self.sigma[p]
            out[r, 7] = s[0, 0]
            out[r, 8] = s[0, 1]
            out[r, 9] = s[1, 0]
            out[r, 10] = s[1, 1]
            out[r, 11] = self.xi[p]
            out[r, 12] = self.J[p]
            out[r, 13] = ti.cast(self.active[p], self.fp)
            out[r, 14] = self.eps_v[p] - self.eps_vp[p]

    def nodal(self, phase: str | int, ghosts: bool = False) -> dict[str, np.ndarray]:
        """One phase's nodal fields of the last step on the (nx+1) x (ny+1) nodes of the box (or
        the whole grid with its ghost nodes): mass, velocity; with several phases also the
        volume fraction phi and the interaction force."""
        i = phase if isinstance(phase, int) else self.phase_names.index(phase)
        sl = (
            (i, slice(None), slice(None))
            if ghosts
            else (i, slice(PAD, PAD + self.nx + 1), slice(PAD, PAD + self.ny + 1))
        )
        g = np.zeros(self.gm.shape[1:] + (6,), dtype=self.np_fp)
        self._export_nodal(g, i)
        out = {"mass": g[..., 0][sl[1:]], "velocity": g[..., 1:3][sl[1:]]}
        if self.multiphase:
            out["phi"] = g[..., 3][sl[1:]]
            out["drag_force"] = g[..., 4:6][sl[1:]]
        return {k: np.array(v) for k, v in out.items()}

    @ti.kernel
    def _export_nodal(self, g: ti.types.ndarray(), ph: ti.i32):
        """One phase's nodes into g[i, j]: mass, velocity, and with several phases the volume
        fraction (a pore fluid's share of the pore space) and the interaction force."""
        for i, j in ti.ndrange(g.shape[0], g.shape[1]):
            g[i, j, 0] = self.gm[ph, i, j]
            g[i, j, 1] = self.gv[ph, i, j][0]
            g[i, j, 2] = self.gv[ph, i, j][1]
            if ti.static(self.multiphase):
                vint = self.node_int[i, j]
                phi = ti.cast(0.0, self.fp)
                if vint > 0:
                    phi = self.gvol[ph, i, j] / vint
                if ti.static(self.pore_mode):
                    if self.pore_fluid[ph] == 1:
                        phi *= self.gn[i, j]
                g[i, j, 3] = phi
                g[i, j, 4] = self.gdrag[ph, i, j][0]
                g[i, j, 5] = self.gdrag[ph, i, j][1]

    def saturation(self) -> np.ndarray:
        """Nodal saturation s = sum of the phases' volume fractions (box nodes, last step)."""
        return sum(self.nodal(i)["phi"] for i in range(self.nphase))


# how an unstable run names the limit its step broke (physics.md sections 1, 2, 4)
LIMIT_WORDS = {
    "cfl": "the CFL limit cfl h / (c + |v|)",
    "viscous": "the viscous limit cfl h^2 / (4 nu)",
    "drag": "the drag limit cfl / (D (1/m_a + 1/m_b))",
}


def _unstable(sim: Simulation, dt: float) -> SimulationUnstable:
    """The error for a step that left some particle non-finite, runaway or collapsed: the phase,
    step and time; what went wrong, counted from the particles; the time-step limits of the
    state the step started from that dt broke (none when dt kept to them all); and a step
    that would be stable."""
    i = int(np.argmax(sim._phase_table()[:, len(DIAG) + 4]))
    name = sim.phase_names[i]
    a, b = int(sim.offsets[i]), int(sim.offsets[i + 1])
    act = sim.active.to_numpy()[a:b] == 1
    v, J = sim.v.to_numpy()[a:b][act], sim.J.to_numpy()[a:b][act]
    with np.errstate(all="ignore"):
        speed = np.sqrt((v * v).sum(axis=1))
    finite = np.isfinite(speed) & np.isfinite(J)
    fast = finite & (speed > sim.runaway_speed[i])
    collapsed = finite & ~fast & (J <= 0)
    what = []
    if (~finite).sum():
        what.append(f"{(~finite).sum()} particle(s) not finite (NaN or Inf)")
    if fast.sum():
        what.append(
            f"{fast.sum()} particle(s) faster than the runaway limit "
            f"{sim.runaway_speed[i]:.3g} (fastest {speed[fast].max():.3g})"
        )
    if collapsed.sum():
        what.append(f"{collapsed.sum()} particle(s) with a collapsed volume (J <= 0)")
    before = getattr(sim, "_cfl_before", math.inf)
    limits = {
        "cfl": before if 0 <= before < NO_LIMIT_FOUND else math.inf,
        "viscous": _viscous_limit(sim),
        "drag": _drag_limit(sim),
    }
    # a stable step: the CFL step at the speeds a sound run reaches, and the other limits
    stable = min(
        sim.scenario.time.cfl * sim.h / (sim.wave_speeds[i] + sim.speed_scale),
        limits["viscous"],
        limits["drag"],
    )
    broken = [k for k, lim in limits.items() if dt > lim * (1 + LIMIT_SLACK)]
    if broken:
        worst = max(broken, key=lambda k: dt / limits[k])
        why = f"dt = {dt:.3g} exceeds {LIMIT_WORDS[worst]} = {limits[worst]:.3g}" + "".join(
            f", and {LIMIT_WORDS[k]} = {limits[k]:.3g}" for k in broken if k != worst
        )
        hint = f"try time.dt <= {stable:.3g}, or time.dt: auto"
    else:
        worst = None
        why = f"dt = {dt:.3g} kept to every time-step limit ({sim.last_dt.limit})"
        hint = (
            f"try a smaller time.cfl, numerics.update: musl, numerics.damping, or "
            f"time.dt <= {stable:.3g}"
        )
    return SimulationUnstable(
        f"unstable: phase '{name}' at step {sim.steps}, t = {sim.time:.6g} (dt = {dt:.3g}): "
        f"{'; '.join(what) or 'a non-finite state'}; {why}; {hint}",
        name,
        sim.steps,
        sim.time,
        stable,
        worst,
    )


def _cfl_limit(sim: Simulation) -> float:
    """CFL: dt <= cfl h / (c + |v|) over every moving particle, c its phase's P-wave speed."""
    return sim._cfl_dt if sim._cfl_dt < NO_LIMIT_FOUND else math.inf


def _drag_limit(sim: Simulation) -> float:
    """Explicit (particle-based) drag: dt <= cfl / (D (1/m_a + 1/m_b)); node-based schemes are
    integrated exactly and set no limit."""
    if not sim.multiphase or not drag.get(sim.scheme).particle:
        return math.inf
    rate = float(sim.drag_rate[None])
    return sim.scenario.time.cfl / rate if rate > 0 else math.inf


def _viscous_limit(sim: Simulation) -> float:
    """Explicit viscous diffusion: dt <= cfl h^2 / (2 d nu), nu = mu_v / rho, d = 2."""
    best = math.inf
    for i, ph in enumerate(sim.scenario.phases):
        mat = ph.material
        if ph.fixed or sim.counts[i] == 0 or mat.viscosity <= 0:
            continue
        nu = mat.viscosity / mat.density
        best = min(best, sim.scenario.time.cfl * sim.h**2 / (4.0 * nu))
    return best

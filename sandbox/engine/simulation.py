"""The multiphase MPM stepper (docs/theory/two-phase-mpm.md).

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

import numpy as np
import taichi as ti

from sandbox.engine import interaction as ia
from sandbox.engine import runtime
from sandbox.engine.antilocking import AntiLocking
from sandbox.engine.boundaries import Boundaries
from sandbox.engine.grid import N_MIN, PAD, WALL, reach, support  # noqa: F401 (re-exported)
from sandbox.engine.interaction.constraint import Constraint
from sandbox.engine.interaction.drag import Drag
from sandbox.engine.interaction.fractions import VolumeFractions
from sandbox.engine.interaction.pore_pressure import PorePressure
from sandbox.engine.loads import Loads
from sandbox.engine.materials import Materials, wave_speed
from sandbox.engine.readout import DIAG, Readout
from sandbox.engine.seeding import seed_phase
from sandbox.engine.shapes import make_stencil
from sandbox.engine.stability import (  # noqa: F401 (SimulationUnstable, StepInfo, DtLimit re-exported)
    RUNAWAY_FACTOR,
    TIME_EPS,
    DtLimit,
    SimulationUnstable,
    Stability,
    StepInfo,
    _cfl_limit,
    _drag_limit,
    _viscous_limit,
)
from sandbox.engine.state import PHASE_INTS, State, phase_reals
from sandbox.engine.stencil import Stencil
from sandbox.engine.transfers import Transfers
from sandbox.methods import drag
from sandbox.methods import materials as laws
from sandbox.model import SIDES, Scenario

PARALLEL_MIN = int(os.environ.get("SANDBOX_PARALLEL_MIN", "20000"))


@ti.data_oriented
class Simulation(
    State,
    Loads,
    Stencil,
    Transfers,
    Boundaries,
    VolumeFractions,
    Drag,
    Constraint,
    PorePressure,
    Materials,
    AntiLocking,
    Stability,
    Readout,
):
    """One scene, built from a Scenario: fields allocated here, kernels compiled on first use.

    Building (the compile-time flags, the fields), the live settings, the step and advance live
    here; each physical concept is a mixin in its own module (engine/docs/model.md, "Where the
    code is"), and the step is still one kernel (_substep) that inlines their Taichi functions.
    """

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
        # what the laws in use compile (methods/materials/: each law declares it)
        self.has_plastic = any(laws.compiles(m, "return_mapping") for m in self.models_used)
        # a hyperelastic phase carries its deformation gradient; other scenes allocate no F
        # and compile none of its code
        self.has_hyper = any(laws.compiles(m, "deformation_gradient") for m in self.models_used)
        self.has_shear = any(ph.material.shear_modulus > 0 for ph in scn.phases if not ph.fixed)
        self.has_viscosity = any(ph.material.viscosity > 0 for ph in scn.phases if not ph.fixed)
        self.has_gravity = any(g != 0.0 for g in scn.gravity)
        # fluids whose pressure stops at zero instead of going into tension (tension_cutoff)
        self.has_cutoff = any(
            laws.get(ph.material.model).fluid and ph.material.tension_cutoff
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
            if laws.get(ph.material.model).fluid and not ph.fixed and ph.porosity == 0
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
        self.mat_viscosity = ti.field(fp, shape=P)
        # each law's own coefficients (methods/materials/: neo_hookean's lambda = K - 2G/3,
        # elastoplastic's Drucker-Prager alpha, k, beta), a field mat_<name> each
        self._coefficients = laws.coefficient_names()  # (the registry as this scene was built)
        for name in self._coefficients:
            setattr(self, f"mat_{name}", ti.field(fp, shape=P))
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

        # --- interaction (docs/theory/fractions-and-drag.md and
        # docs/theory/seepage.md#the-pore-pressure): only scenes with more than one phase ---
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

        # --- anti-locking (docs/theory/anti-locking.md): a phase's elastic volumetric strain
        # averaged per cell (cell_average) or projected through the nodes (jbar); switchable between
        # steps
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
        self._load_laws()

        self._phase_fields = (
            tuple(getattr(self, name) for name in phase_reals(self._coefficients)),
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

    @property
    def compiled_effects(self) -> list[str]:
        eff = [f"shape:{self.shape}", f"update:{self.update}", f"transfer:{self.transfer}"]
        eff += [f"material:{m}" for m in self.models_used]
        eff += [e for m in laws.names() if m in self.models_used for e in laws.get(m).compiles]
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

"""The one place where Taichi is initialised (`ti.init` is called here and nowhere
else).

A Simulation asks for an (arch, precision) pair; Taichi is (re)initialised when that pair
changes, and for a new Simulation when nothing built in the current program is alive any more
(`ensure_for`: then the kernel cache knows the scene's kernels again). Re-initialising
invalidates every field made before, so each Simulation remembers the generation it was built
in and refuses to run after a re-init; fields made outside a Simulation are kept alive across
the next Simulation's build only if their owner is registered with `hold`.
"""

from __future__ import annotations

import gc
import os
import weakref

import taichi as ti

from sandbox.engine import frontend_cache
from sandbox.model import ARCHES

# "used": something was built in this program since it was initialised
_state = {"key": None, "generation": 0, "used": False}
_live: "weakref.WeakSet" = weakref.WeakSet()  # what holds fields of the current program


class ArchUnavailable(ValueError):
    """The --arch asked for cannot start here: Taichi would fall back to the CPU (and say so
    only in a warning, while the run's record named the arch asked for)."""


def arch_unavailable(arch: str) -> str | None:
    """The one line saying that `arch` does not start on this machine, or None (it does, or
    it is the CPU). Starts Taichi on `arch` to find out, as a run on it would."""
    try:
        ensure(arch)
    except ArchUnavailable as err:
        return str(err)
    return None


def fp_type(precision: str):
    return ti.f64 if precision == "f64" else ti.f32


def ensure(arch: str = "cpu", precision: str = "f64", fresh: bool = False) -> int:
    """Initialise Taichi for (arch, precision) if it is not already (or, with fresh, again:
    that frees every field made before); return the generation.
    SANDBOX_THREADS caps the CPU threads; SANDBOX_KERNEL_PROFILER=1 turns Taichi's kernel
    profiler on (ti.profiler.print_kernel_profiler_info() then says where the time goes);
    SANDBOX_OPT_LEVEL sets Taichi's opt_level (the tests use 0: faster compiles, slower steps)."""
    key = (arch, precision)
    frontend_cache.apply()
    if _state["key"] != key or fresh:
        if arch not in ARCHES:
            raise ValueError(f"unknown arch {arch!r}; expected one of {', '.join(ARCHES)}")
        threads = os.environ.get("SANDBOX_THREADS")
        kwargs = {"cpu_max_num_threads": int(threads)} if threads else {}
        if os.environ.get("SANDBOX_KERNEL_PROFILER", "0") == "1":
            kwargs["kernel_profiler"] = True
        level = os.environ.get("SANDBOX_OPT_LEVEL")
        if level is not None:
            # Taichi's opt_level: 0 compiles a scene's step in about half the time and steps
            # about 20% slower (README, "Tests"); the test suite, compile-bound, runs with 0
            try:
                kwargs["opt_level"] = int(level)
            except ValueError:
                raise ValueError(
                    f"SANDBOX_OPT_LEVEL: expected an integer, found {level!r}"
                ) from None
        cache = os.environ.get("SANDBOX_OFFLINE_CACHE", "1") != "0"  # Taichi's kernel cache
        # 1 GB rather than Taichi's 100 MB: the test suite's kernels alone fill 100 MB, and the
        # oldest, evicted, were compiled again later in the same run
        # another arch than the CPU starts quiet: Taichi's fall-back warning is replaced by
        # ArchUnavailable's one line
        ti.init(
            arch=getattr(ti, arch),
            default_fp=fp_type(precision),
            offline_cache=cache,
            offline_cache_max_size_of_files=2**30,
            log_level=ti.WARN if arch == "cpu" else ti.ERROR,
            **kwargs,
        )
        ti.set_logging_level(ti.WARN)
        started = ti.lang.impl.current_cfg().arch
        if arch != "cpu" and started in (ti.x64, ti.arm64):
            _state["key"] = None  # a later ensure starts Taichi again
            raise ArchUnavailable(
                f"--arch {arch}: Taichi cannot start {arch} on this machine (it falls back to "
                f"the CPU); use --arch cpu"
            )
        _state["key"] = key
        _state["generation"] += 1
        _state["used"] = False
        _live.clear()
    return _state["generation"]


def hold(owner) -> None:
    """`owner` keeps fields of the current Taichi program (a Simulation, mpm88's module, a
    window): no `ensure_for` re-initialises Taichi while it is alive."""
    _live.add(owner)
    _state["used"] = True


def ensure_for(owner, arch: str = "cpu", precision: str = "f64") -> int:
    """`ensure` for a new Simulation `owner`, in a fresh Taichi program whenever nothing built
    in the current one is alive any more; return the generation.

    Why: Taichi's kernel cache (in memory and on disk) knows a kernel by its code and by the
    ids of the fields it touches, and those ids only repeat in a fresh program. A scene built
    again in the same program (a second run of the same variant: a test, a lesson's second
    run, a study's repeat) is otherwise compiled again from scratch; in a fresh program it is
    a cache hit. A fresh program also frees the fields of the Simulations before it."""
    if _state["key"] == (arch, precision) and _state["used"]:
        if len(_live):
            gc.collect()  # a Simulation in a reference cycle
        if not len(_live):
            ensure(arch, precision, fresh=True)
    gen = ensure(arch, precision)
    hold(owner)
    return gen


def generation() -> int:
    return _state["generation"]

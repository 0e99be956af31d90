"""A learner's own node-based drag scheme, from a file beside the scene
(docs/write-a-scheme.md):

    interaction: {scheme: my_schemes.py:harmonic, drag: 1.0e4}

my_schemes.py holds a function of the nodal quantities of a pair of phases a, b at one node,

    def harmonic(phi_a, phi_b, m_a, m_b, mu, vol):
        return mu * vol * 2 * phi_a * phi_b / (phi_a + phi_b + 1e-12)

returning the nodal drag factor D [kg/s] (the drag on a is D (v_b - v_a)): phi the volume
fractions, m the nodal masses, mu the pair's drag coefficient, vol the node's volume (its
shape-function integral: h^2 inside, less at a wall). Its body is compiled as a Taichi
function (ti.func): arithmetic, ti.min / ti.max / ti.sqrt / ti.exp and if; no Python objects.
The engine integrates it as it does bang-bang and SVF at the nodes (exactly, whatever D).

Loading the scene runs the file, as a lesson script does: so the file must sit beside the
scene (a bare name, no folders, no URLs), and `sandbox validate` names it. With a hydraulic
conductivity, mu takes the mixture (bang-bang) form n^2 gamma_w / k.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import math
import numbers
import re
import sys
from pathlib import Path

from sandbox.methods import drag

PARAMETERS = ("phi_a", "phi_b", "m_a", "m_b", "mu", "vol")
SPEC = re.compile(r"^(?P<file>[A-Za-z_][A-Za-z0-9_]*\.py):(?P<func>[A-Za-z_][A-Za-z0-9_]*)$")
WHAT = "FILE.py:FUNCTION, FILE a Python file beside the scene"
_LOADED: dict[str, str] = {}  # scheme name -> the digest of the file it was loaded from


class SchemeFileError(ValueError):
    """A user scheme that cannot be loaded: the message is the rest of one line."""


def is_spec(name: str) -> bool:
    """Whether a scheme name has the FILE.py:FUNCTION form (a file, not a shipped name)."""
    return isinstance(name, str) and ":" in name


def load(spec: str, scene_dir: Path | None) -> drag.Scheme:
    """Run FILE beside the scene, check FUNCTION, register the scheme under `spec`; returns it.
    SchemeFileError, with what was expected and what was found, otherwise."""
    m = SPEC.match(spec)
    if m is None:
        raise SchemeFileError(
            f"expected {WHAT} (a bare file name: no folders, no URLs), found {spec!r}"
        )
    if scene_dir is None:
        raise SchemeFileError(
            f"expected a scene read from a file ({m['file']} sits beside it), "
            f"found a scene built in memory"
        )
    path = scene_dir / m["file"]
    if not path.is_file():
        raise SchemeFileError(
            f"expected {m['file']} beside the scene ({scene_dir}), found no such file"
        )
    text = path.read_bytes()
    digest = hashlib.sha256(text).hexdigest()
    if spec in _LOADED:
        if _LOADED[spec] != digest:
            raise SchemeFileError(
                f"{m['file']} changed since this process loaded it (its "
                f"compiled step would be stale): run again"
            )
        return drag.get(spec)
    name = f"sandbox_user_scheme_{m['file'][:-3]}_{digest[:12]}"
    module_spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[name] = module  # inspect.getsource (Taichi's compiler) finds it there
    try:
        module_spec.loader.exec_module(module)
    except Exception as exc:  # a learner's file may raise anything (noqa BLE001)
        del sys.modules[name]
        line = exc.lineno if isinstance(exc, SyntaxError) else _line(exc, path)
        where = f"{m['file']}:{line}" if line else m["file"]
        raise SchemeFileError(
            f"{where}: expected a file that runs, found {type(exc).__name__}: {exc}"
        ) from None
    fn = getattr(module, m["func"], None)
    if fn is None or not inspect.isfunction(fn):
        found = "nothing of that name" if fn is None else f"a {type(fn).__name__}"
        raise SchemeFileError(f"expected a function {m['func']} in {m['file']}, found {found}")
    params = tuple(inspect.signature(fn).parameters)
    if params != PARAMETERS:
        raise SchemeFileError(
            f"expected {m['func']}({', '.join(PARAMETERS)}), found {m['func']}({', '.join(params)})"
        )
    _try(fn, m["func"], m["file"], path)
    doc = (inspect.getdoc(fn) or "").split("\n")[0]
    scheme = drag.Scheme(
        spec,
        "node",
        svf=False,
        factor=fn,
        source=str(path),
        summary=doc or f"{m['func']} from {m['file']}",
    )
    drag.register(scheme)
    _LOADED[spec] = digest
    return scheme


def _try(fn, func: str, file: str, path: Path) -> None:
    """Call the function in Python at a half-filled node before Taichi compiles it: a body that
    raises, or gives no number (Taichi's compiler aborts the process on some), or a negative
    or non-finite factor, is a SchemeFileError."""
    at = "at phi_a = phi_b = 0.5, m_a = m_b = mu = vol = 1"
    try:
        d = fn(0.5, 0.5, 1.0, 1.0, 1.0, 1.0)
    except Exception as exc:  # noqa: BLE001
        line = _line(exc, path)
        where = f"{file}:{line}" if line else file
        raise SchemeFileError(
            f"{where}: expected {func} to give a number {at}, found {type(exc).__name__}: {exc}"
        ) from None
    if isinstance(d, bool) or not isinstance(d, numbers.Real):
        raise SchemeFileError(
            f"expected {func} to give a number {at}, found {type(d).__name__} {d!r:.60}"
        )
    if not (d >= 0 and math.isfinite(d)):
        raise SchemeFileError(f"expected {func} to give a drag factor >= 0 {at}, found {d!r}")


def _line(exc: BaseException, path: Path) -> int | None:
    """The line of the learner's file where an exception arose, if it did there."""
    tb = exc.__traceback__
    line = None
    while tb is not None:
        if Path(tb.tb_frame.f_code.co_filename) == path:
            line = tb.tb_lineno
        tb = tb.tb_next
    return line

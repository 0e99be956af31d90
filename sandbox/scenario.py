"""YAML scenario files -> validated, immutable `Scenario` objects (see sandbox/model.py).

Every mistake in a document is collected (not just the first) and reported as one line
`FILE: key.path: expected WHAT, found WHAT`, so a learner can fix a file in one pass.

    load_scenario("dam_break")                          # a shipped scenario, by name
    load_scenario("my.yaml", ["time.end=2", "phases.fluid.material.density=1.2"])
"""

from __future__ import annotations

import ast
import copy
import dataclasses
import difflib
import math
import os
import re
import reprlib
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import yaml

from sandbox.methods import materials, observers

from .model import (
    ANTI_LOCKING,
    ANTI_LOCKING_ALIASES,
    ANTI_LOCKING_METHODS,
    BOUNDARY_KINDS,
    COLOR_BY,
    EXPRESSION_NAMES,
    METHOD_IN_USE,
    PHI_AT_PARTICLE,
    PRECISIONS,
    RELATIVE_PERMEABILITY,
    SCHEMES,
    SHAPES,
    SIDES,
    TRANSFERS,
    UPDATES,
    WALL_KINDS,
    Body,
    Domain,
    Emit,
    Geostatic,
    Initial,
    Interaction,
    Material,
    Numerics,
    Pair,
    Phase,
    PorosityError,
    Render,
    Scenario,
    Surcharge,
    Time,
    coupling_porosity,
)

__all__ = [
    "ScenarioError",
    "load_scenario",
    "load_scenario_text",
    "scenario_from_dict",
    "apply_overrides",
    "list_scenarios",
    "scenario_dirs",
    "find_scenario",
]

NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")
PHASE_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
BODY_SHAPES = ("box", "circle", "polygon")


class ScenarioError(Exception):
    """A scenario could not be loaded; `.errors` holds one line per problem."""

    def __init__(self, errors: Sequence[str]):
        # one problem per line, whatever a YAML message or a --set value contained (any line
        # break: a carriage return or a record separator in a value breaks a line too)
        self.errors = [" ".join(str(e).splitlines()) for e in errors]
        super().__init__("\n".join(self.errors))

    def __str__(self) -> str:
        return "\n".join(self.errors)


# ----------------------------------------------------------------------------- YAML reading


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads `1e-3`, `1E5`, `-2.5e+4` as floats (YAML 1.1 needs a dot),
    and reports a scalar its tag cannot read (`!!float x`, `!!int`, `!!bool maybe`) as a YAML
    error at its place: PyYAML's own constructors raise ValueError, IndexError, KeyError or
    AttributeError there."""

    def construct_object(self, node, deep=False):
        try:
            return super().construct_object(node, deep)
        except (ValueError, TypeError, IndexError, KeyError, AttributeError, OverflowError):
            kind = str(node.tag).rsplit(":", 1)[-1]
            found = _short(repr(node.value[:60])) if isinstance(node.value, str) else "a collection"
            raise yaml.constructor.ConstructorError(
                None,
                None,
                f"expected a value its tag ({kind}) can read, found {found}",
                node.start_mark,
            ) from None


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+
                    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?)$""",
        re.X,
    ),
    list("-+0123456789."),
)

# Python refuses to read integers of more digits than this (int_max_str_digits); a document's
# integer that long is refused as bad input, with its place, rather than escaping as ValueError
_MAX_INT_DIGITS = 4300


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    digits = sum(c.isdigit() for c in node.value)
    if digits > _MAX_INT_DIGITS:
        raise yaml.constructor.ConstructorError(
            None,
            None,
            f"expected an integer of at most {_MAX_INT_DIGITS} digits, found one of {digits}",
            node.start_mark,
        )
    return yaml.SafeLoader.construct_yaml_int(loader, node)


_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def _yaml_error_line(source: str, exc: yaml.YAMLError, text: str = "") -> str:
    if isinstance(exc, yaml.reader.ReaderError):
        # raised before parsing starts, with a character position rather than a mark
        before = text[: exc.position]
        line, column = before.count("\n") + 1, len(before) - (before.rfind("\n") + 1) + 1
        what = f"#x{exc.character:04x}" if isinstance(exc.character, int) else repr(exc.character)
        return (
            f"{source}:{line}:{column}: YAML syntax error: unacceptable character {what}: "
            f"{exc.reason}"
        )
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or getattr(exc, "context", None) or str(exc)
    where = f"{source}:{mark.line + 1}:{mark.column + 1}" if mark is not None else source
    return f"{where}: YAML syntax error: {problem}"


def _too_deep(source: str) -> ScenarioError:
    return ScenarioError(
        [
            f"{source}: expected collections nested at most a few hundred levels "
            f"deep, found deeper nesting (too deep to read)"
        ]
    )


def _duplicate_keys(node: yaml.Node, path: str, out: list[str], seen: set[int]) -> None:
    """Report keys given twice in one mapping (PyYAML silently keeps the last one)."""
    if id(node) in seen:  # an alias: its anchor was checked already
        return
    seen.add(id(node))
    if isinstance(node, yaml.MappingNode):
        first_line: dict[str, int] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag.endswith(":merge"):
                continue
            key, line = key_node.value, key_node.start_mark.line + 1
            key_path = _join(path, key)
            if key in first_line:
                out.append(
                    f"{key_path}: duplicate key: expected each key once in a mapping, "
                    f"found {key!r} at lines {first_line[key]} and {line}"
                )
            else:
                first_line[key] = line
            _duplicate_keys(value_node, key_path, out, seen)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _duplicate_keys(item, f"{path}[{i}]", out, seen)


def _read_yaml(text: str, source: str) -> tuple[Any, list[str]]:
    """Parse one YAML document; return (data, duplicate-key errors). Syntax errors raise."""
    loader = None
    try:
        loader = _Loader(text)  # the reader refuses control characters here already
        node = loader.get_single_node()
        duplicates: list[str] = []
        if node is not None:
            _duplicate_keys(node, "", duplicates, set())
        data = loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as exc:
        raise ScenarioError([_yaml_error_line(source, exc, text)]) from None
    except RecursionError:  # PyYAML composes nested collections recursively
        raise _too_deep(source) from None
    finally:
        if loader is not None:
            loader.dispose()
    return data, [f"{source}: {line}" for line in duplicates]


def _parse_value(text: str) -> Any:
    """A --set value, read as a YAML scalar or flow collection with the number-aware loader."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)


# ----------------------------------------------------------------------------- messages


def _join(path: str, key: Any) -> str:
    return f"{path}.{key}" if path else str(key)


def _short(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


class _BoundedRepr(reprlib.Repr):
    """repr for messages, whose cost does not grow with the value: YAML aliases can build a
    list of a billion items from a few lines (each level repeating the one before), and a
    full repr of that never finishes. Integers too long to print are described by length."""

    def __init__(self):
        super().__init__()
        self.maxlevel, self.maxlist, self.maxtuple, self.maxdict = 3, 6, 6, 6
        self.maxset = self.maxfrozenset = self.maxdeque = 6
        self.maxstring, self.maxlong, self.maxother = 40, 40, 40

    def repr_int(self, x, level):
        if x.bit_length() > 128:
            return f"an integer of {len(str(abs(x))) if x.bit_length() < 14000 else 'many'} digits"
        return super().repr_int(x, level)


_bounded_repr = _BoundedRepr().repr


def describe(value: Any) -> str:
    """A brief description of a found value for error messages: `'abc' (a string)`."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if isinstance(value, (int, float)):
        return _short(_bounded_repr(value))
    if isinstance(value, str):
        return f"{_short(repr(value[:60]))} (a string)"
    if isinstance(value, list):
        if not value:
            return "[] (an empty list)"
        return f"{_short(_bounded_repr(value))} (a list of {len(value)})"
    if isinstance(value, dict):
        if not value:
            return "{} (an empty mapping)"
        return _short(
            "a mapping with keys "
            + ", ".join(
                _short(_bounded_repr(k) if not isinstance(k, str) else k) for k in list(value)[:8]
            ),
            60,
        )
    return f"{_short(_bounded_repr(value))} (a {type(value).__name__})"


def _did_you_mean(word: str, options: Sequence[str]) -> str:
    match = difflib.get_close_matches(str(word), list(options), n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""


def _fmt(x: float) -> str:
    return f"{x:g}"


# ----------------------------------------------------------------------------- value checks
# Each check is called as check(validator, path, value) and returns the normalised value, or
# BAD after recording an error; `.what` describes what it expects (used for missing keys too).


class _Bad:
    def __repr__(self) -> str:
        return "<invalid>"


BAD: Any = _Bad()
REQUIRED: Any = object()  # a key with no default
OPTIONAL: Any = object()  # a key left out of the result when absent (the section fills it)


def _is_number(value: Any) -> bool:
    # bool is an int subclass in Python, but `true` is never a number in a scenario
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _finite(value: Any) -> float | None:
    """The value as a finite float, or None: not a number, nan, infinite, or an integer beyond
    the range of a float (float() of that raises OverflowError)."""
    if not _is_number(value):
        return None
    try:
        x = float(value)
    except OverflowError:
        return None
    return x if math.isfinite(x) else None


class _Number:
    def __init__(self, lo=None, hi=None, lo_open=False, hi_open=False):
        self.lo, self.hi, self.lo_open, self.hi_open = lo, hi, lo_open, hi_open
        if lo is not None and hi is not None:
            self.what = (
                f"a number in {'(' if lo_open else '['}{_fmt(lo)}, "
                f"{_fmt(hi)}{')' if hi_open else ']'}"
            )
        elif lo is not None:
            self.what = f"a number {'>' if lo_open else '>='} {_fmt(lo)}"
        elif hi is not None:
            self.what = f"a number {'<' if hi_open else '<='} {_fmt(hi)}"
        else:
            self.what = "a finite number"

    def ok(self, x: float) -> bool:
        if not math.isfinite(x):
            return False
        if self.lo is not None and (x < self.lo or (self.lo_open and x == self.lo)):
            return False
        return not (self.hi is not None and (x > self.hi or (self.hi_open and x == self.hi)))

    def __call__(self, v: "_Validator", path: str, value: Any) -> Any:
        x = _finite(value)
        if x is None or not self.ok(x):
            return v.expected(path, self.what, value)
        return x


class _Integer:
    def __init__(self, lo=None, hi=None):
        self.lo, self.hi = lo, hi
        if lo is not None and hi is not None:
            self.what = f"an integer from {lo} to {hi}"
        elif lo is not None:
            self.what = f"an integer >= {lo}"
        else:
            self.what = "an integer"

    def __call__(self, v: "_Validator", path: str, value: Any) -> Any:
        if (
            not isinstance(value, int)
            or isinstance(value, bool)
            or (self.lo is not None and value < self.lo)
            or (self.hi is not None and value > self.hi)
        ):
            return v.expected(path, self.what, value)
        return value


class _Bool:
    what = "true or false"

    def __call__(self, v: "_Validator", path: str, value: Any) -> Any:
        return value if isinstance(value, bool) else v.expected(path, self.what, value)


class _String:
    def __init__(self, pattern: re.Pattern | None = None, what: str = "a string"):
        self.pattern, self.what = pattern, what

    def __call__(self, v: "_Validator", path: str, value: Any) -> Any:
        if not isinstance(value, str) or (self.pattern and not self.pattern.match(value)):
            return v.expected(path, self.what, value)
        return value


class _Choice:
    def __init__(self, choices: Sequence[str], aliases: Mapping[str, str] | None = None):
        self.choices, self.aliases = tuple(choices), dict(aliases or {})
        self.what = "one of " + ", ".join(self.choices)

    def __call__(self, v: "_Validator", path: str, value: Any) -> Any:
        if isinstance(value, str):
            value = self.aliases.get(value, value)
            if value in self.choices:
                return value
            return v.error(
                path,
                f"expected {self.what}, found {describe(value)}"
                f"{_did_you_mean(value, self.choices)}",
            )
        return v.expected(path, self.what, value)


class _SchemeName:
    """A drag scheme of the registry (methods/drag/), or a learner's FILE.py:FUNCTION beside the
    scene, which is loaded (run) and registered here (methods/drag/user.py)."""

    what = "one of " + ", ".join(SCHEMES) + ", or FILE.py:FUNCTION"

    def __call__(self, v: "_Validator", path: str, value: Any) -> Any:
        from sandbox.methods import drag
        from sandbox.methods.drag import user

        if not isinstance(value, str):
            return v.expected(path, self.what, value)
        if value in drag.names() and not user.is_spec(value):
            return value
        if not user.is_spec(value):
            return v.error(
                path,
                f"expected {self.what}, found {describe(value)}{_did_you_mean(value, SCHEMES)}",
            )
        src = Path(v.source)
        try:
            user.load(value, src.resolve().parent if src.is_file() else None)
        except user.SchemeFileError as exc:
            return v.error(path, str(exc))
        return value


class _Maybe:
    """`check`, or null meaning 'not given'."""

    def __init__(self, check):
        self.check, self.what = check, f"{check.what} (or nothing)"

    def __call__(self, v: "_Validator", path: str, value: Any) -> Any:
        return None if value is None else self.check(v, path, value)


class _Pair:
    """A two-item list such as [x, y], each item checked by `item`."""

    def __init__(self, item, names=("x", "y")):
        self.item = item
        self.what = f"[{names[0]}, {names[1]}], each {item.what}"

    def __call__(self, v: "_Validator", path: str, value: Any) -> Any:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            return v.expected(path, self.what, value)
        out = [self.item(v, f"{path}[{i}]", x) for i, x in enumerate(value)]
        return BAD if BAD in out else out


class _Section:
    """A check written as a validator method (a nested mapping or a cross-checked value)."""

    def __init__(self, what: str, method: str):
        self.what, self.method = what, method

    def __call__(self, v: "_Validator", path: str, value: Any) -> Any:
        return getattr(v, self.method)(path, value)


class _Custom:
    def __init__(self, what: str, fn: Callable[[_Validator, str, Any], Any]):
        self.what, self.fn = what, fn

    def __call__(self, v: _Validator, path: str, value: Any) -> Any:
        return self.fn(v, path, value)


# ----------------------------------------------------------------------------- velocity expressions

_EXPR_NAMES = EXPRESSION_NAMES  # the names a velocity expression may use (model.py)
_EXPR_NODES = (
    ast.Expression,
    ast.BinOp,
    ast.UnaryOp,
    ast.Compare,
    ast.Call,
    ast.Name,
    ast.Load,
    ast.Constant,
    ast.operator,
    ast.unaryop,
    ast.cmpop,
)


class _FloatConstants(ast.NodeTransformer):
    # float arithmetic overflows quickly instead of building huge ints (think 9**9**9)
    def visit_Constant(self, node: ast.Constant) -> ast.Constant:
        if isinstance(node.value, int) and not isinstance(node.value, bool):
            return ast.copy_location(ast.Constant(float(node.value)), node)
        return node


def expression_ok(text: str, x: np.ndarray, y: np.ndarray) -> bool:
    """Whether `text` is a safe numpy expression in x and y that is finite at the given points."""
    if "__" in text:
        return False
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        # ValueError: a NUL character (Python 3.10); the others: nesting too deep to parse
        return False
    for node in ast.walk(tree):
        if not isinstance(node, _EXPR_NODES):
            return False
        if isinstance(node, ast.Name) and node.id not in _EXPR_NAMES and node.id not in ("x", "y"):
            return False
        if isinstance(node, ast.Call) and (node.keywords or not isinstance(node.func, ast.Name)):
            return False
        if isinstance(node, ast.Constant) and not _is_number(node.value):
            return False
    try:
        # an integer constant beyond a float's range makes float() raise OverflowError
        tree = ast.fix_missing_locations(_FloatConstants().visit(tree))
        with np.errstate(all="ignore"):
            result = eval(
                compile(tree, "<velocity>", "eval"),  # noqa: S307 (names whitelisted)
                {"__builtins__": {}},
                {**_EXPR_NAMES, "x": x, "y": y},
            )
            result = np.asarray(result)
            if np.iscomplexobj(result) or result.dtype.kind not in "biuf":
                return False
            np.broadcast_to(result, x.shape)
            return bool(np.all(np.isfinite(result.astype(float))))
    except Exception:  # noqa: BLE001 (any failure means the expression is not usable)
        return False


def _sample_points(bbox: tuple[float, float, float, float] | None) -> tuple[np.ndarray, np.ndarray]:
    """A 3 x 3 grid of points well inside the body (or the unit square when it is unknown)."""
    x0, y0, x1, y1 = bbox if bbox is not None else (0.0, 0.0, 1.0, 1.0)
    f = np.array([0.3, 0.5, 0.7])
    with np.errstate(all="ignore"):  # a body far too large overflows; it is refused anyway
        return np.meshgrid(x0 + f * (x1 - x0), y0 + f * (y1 - y0))


class _Velocity:
    what = "a number or an expression in x and y"

    def __init__(self, bbox):
        self.x, self.y = _sample_points(bbox)

    def __call__(self, v: "_Validator", path: str, value: Any) -> Any:
        x = _finite(value)
        if x is not None:
            return x
        if isinstance(value, str) and expression_ok(value, self.x, self.y):
            return value
        return v.expected(path, self.what, value)


# ----------------------------------------------------------------------------- schema

_POS = _Number(0, lo_open=True)
_NONNEG = _Number(0)
_ANY = _Number()

_DOMAIN = {
    "size": (_Pair(_POS, ("Lx", "Ly")), REQUIRED),
    # a bound that no 2-D grid on one machine reaches, and cells / size then stays a float
    "cells": (_Pair(_Integer(1, 1_000_000), ("nx", "ny")), REQUIRED),
}
_TIME = {
    "end": (_POS, REQUIRED),
    "dt": (_Section("'auto' or a number > 0", "dt"), "auto"),
    "cfl": (_Number(0, 1, lo_open=True), 0.3),
    "output_every": (_POS, OPTIONAL),
}
_NUMERICS = {
    "shape": (_Choice(SHAPES), "linear"),
    "particles_per_cell": (_Integer(1, 8), 2),
    "update": (_Choice(UPDATES), "musl"),
    "transfer": (_Choice(TRANSFERS), "flip"),
    "flip_ratio": (_Number(0, 1), 0.99),
    "precision": (_Choice(PRECISIONS), "f64"),
    "seed_jitter": (_Number(0, 0.5), 0.0),
    "seed": (_Integer(0), 0),
    "damping": (_NONNEG, 0.0),
}
_BOUNDARY_KIND = _Choice(BOUNDARY_KINDS, aliases={"no-slip": "no_slip"})
_WALL_KIND = _Choice(WALL_KINDS, aliases={"no-slip": "no_slip"})
_SIDE_WHAT = (
    "a boundary kind ("
    + ", ".join(BOUNDARY_KINDS)
    + ") or a mapping phase -> "
    + " or ".join(WALL_KINDS)
)
# a material's keys, from the laws' registry (sandbox/methods/materials/): every law's common
# ones, and each law's own
_KIND_CHECK = {
    "positive": _POS,
    "nonnegative": _NONNEG,
    "bool": _Bool(),
    "angle": _Number(0, 90, hi_open=True),
}


def _param_spec(params) -> dict:
    return {
        p.name: (_KIND_CHECK[p.kind], REQUIRED if p.default == materials.REQUIRED else p.default)
        for p in params
    }


_MATERIAL_COMMON = _param_spec(materials.COMMON)


def _material_extra() -> dict[str, dict]:
    """Each law's own keys, the registry read now (a law registered since is in it)."""
    return {name: _param_spec(materials.get(name).parameters) for name in materials.names()}


_POINT = _Pair(_ANY)
_BODY_GEOMETRY = {
    "box": {"min": (_POINT, REQUIRED), "max": (_POINT, REQUIRED)},
    "circle": {"center": (_POINT, REQUIRED), "radius": (_POS, REQUIRED)},
    "polygon": {"vertices": (_Section("a list of at least 3 points [x, y]", "vertices"), REQUIRED)},
}
_OPEN_FRACTION = _Number(0, 1, lo_open=True, hi_open=True)
_PAIRS_WHAT = (
    "a list of pairs {phases: [a, b], drag: ...} or "
    "{phases: [a, b], hydraulic_conductivity: ..., porosity: ...}"
)
_COUPLING_WHAT = "drag, or hydraulic_conductivity and porosity"
_INTERACTION = {
    "scheme": (_SchemeName(), "none"),
    "drag": (_NONNEG, 0.0),
    "hydraulic_conductivity": (_Maybe(_POS), None),
    "porosity": (_Maybe(_OPEN_FRACTION), None),
    "volume_constraint": (_Bool(), True),
    "pairs": (_Section(_PAIRS_WHAT, "pairs"), None),
    "constraint_modulus": (_Maybe(_POS), None),
    "phi_at_particle": (_Maybe(_Choice(PHI_AT_PARTICLE)), None),  # None: the scheme's own
    "pore_pressure": (_Bool(), True),
    "pore_pressure_smoothing": (_Bool(), False),
    "relative_permeability": (_Choice(RELATIVE_PERMEABILITY), "linear"),
}
_PAIR_FIELDS = {  # one item of interaction.pairs; the coupling is checked after
    "phases": (_Section("two different phase names [a, b]", "pair_phases"), REQUIRED),
    "drag": (_Maybe(_NONNEG), None),
    "hydraulic_conductivity": (_Maybe(_POS), None),
    "porosity": (_Maybe(_OPEN_FRACTION), None),
}
_RENDER = {
    "color_by": (_Choice(COLOR_BY), "phase"),
    "size": (_Pair(_Integer(16, 4096), ("w", "h")), [768, 384]),
    "fps": (_Integer(1, 120), 30),
    "grid_lines": (_Bool(), False),
    "color_range": (_Maybe(_Pair(_ANY, ("lo", "hi"))), None),
}
_TOP = {
    "name": (
        _String(NAME_RE, "a name of letters, digits, '_' and '-' (starting with a letter or '_')"),
        REQUIRED,
    ),
    "description": (_String(), ""),
    "domain": (_Section("a mapping with size and cells", "domain"), REQUIRED),
    "time": (_Section("a mapping with at least end", "time"), REQUIRED),
    "gravity": (_Pair(_ANY, ("gx", "gy")), [0.0, -9.81]),
    "numerics": (_Section("a mapping", "numerics"), None),
    "boundaries": (
        _Section(
            "a boundary kind or a mapping side -> kind (or side -> phase -> kind)", "boundaries"
        ),
        None,
    ),
    "phases": (_Section("a non-empty list of phases", "phases"), REQUIRED),
    "interaction": (_Section("a mapping", "interaction"), None),
    "initial": (_Section("a mapping with geostatic", "initial"), None),
    "anti_locking": (
        _Section("true, false or one of " + ", ".join(ANTI_LOCKING), "anti_locking"),
        False,
    ),
    "anti_locking_method": (_Choice(ANTI_LOCKING_METHODS, ANTI_LOCKING_ALIASES), "auto"),
    "anti_locking_stabilization": (_Number(0, 1), 0.3),
    "render": (_Section("a mapping", "render"), None),
    "metrics": (_Section("a mapping observer -> parameters", "metrics"), None),
}
# an observer parameter's check by its kind (a phase's name: a string until the phases are
# known, then _phase_name_check)
_PARAM_CHECKS = {"number": _ANY, "phase": _String(), "window": _Pair(_Number(0), ("t0", "t1"))}


# ----------------------------------------------------------------------------- validation


class _Validator:
    """Walks a plain-data document, collecting errors and building the resolved dict."""

    def __init__(self, source: str, origins: Mapping[str, str] | None = None):
        self.source = source
        self.origins = dict(origins or {})  # canonical key path -> "--set K=V"
        self.errors: list[str] = []
        self.warnings: list[str] = []  # a scene that runs, with a known limit: said, not refused
        self.phase_names: list[str] | None = None

    # -- reporting
    def error(self, path: str, message: str) -> Any:
        prefix = self.source
        origin = self._origin(path)
        if origin is not None:
            label, set_path = origin
            prefix = f"{prefix}: {label}"
            path = "" if path == set_path else path
        self.errors.append(f"{prefix}: {path}: {message}" if path else f"{prefix}: {message}")
        return BAD

    def warn(self, path: str, message: str) -> None:
        """A line like an error's (file, the --set that made it, key path), kept as a warning."""
        n = len(self.errors)
        self.error(path, message)
        self.warnings.append(self.errors.pop(n))

    def expected(self, path: str, what: str, found: Any) -> Any:
        return self.error(path, f"expected {what}, found {describe(found)}")

    def _origin(self, path: str) -> tuple[str, str] | None:
        """The --set that put the value at `path` there, if one did (the most specific)."""
        best = None
        for set_path, label in self.origins.items():
            if path == set_path or path.startswith((set_path + ".", set_path + "[")):
                if best is None or len(set_path) > len(best[1]):
                    best = (label, set_path)
        return best

    # -- mappings
    def fields(
        self,
        path: str,
        value: Any,
        spec: Mapping[str, tuple],
        *,
        ignore=(),
        foreign=(),
        unknown: str = "unknown key",
        takes: str = "valid keys",
        what: str = "a mapping",
    ) -> Any:
        """Check a mapping against `spec` (key -> (check, default)); return the resolved dict.

        Keys in `foreign` belong to a sibling variant (another model or shape): they get the
        list of valid keys rather than a misleading near-match.
        """
        if value is None:
            value = {}
        if not isinstance(value, dict):
            return self.expected(path, what, value)
        valid = [*ignore, *spec]
        for key in value:
            if key in spec or key in ignore:
                continue
            hint = "" if key in foreign else _did_you_mean(key, valid)
            listing = ", ".join(valid) or "nothing"
            self.error(_join(path, key), unknown + (hint or f" ({takes}: {listing})"))
        out: dict[str, Any] = {}
        for key, (check, default) in spec.items():
            key_path = _join(path, key)
            if key in value:
                out[key] = check(self, key_path, value[key])
            elif default is REQUIRED:
                out[key] = self.error(
                    key_path, f"expected {check.what}, found no value (required key missing)"
                )
            elif default is not OPTIONAL:
                out[key] = check(self, key_path, default)
        return out

    def nonempty_list(self, path: str, value: Any, what: str) -> Any:
        if not isinstance(value, list) or not value:
            return self.expected(path, what, value)
        return value

    # -- sections
    def document(self, data: Any) -> Any:
        if not isinstance(data, dict):
            return self.error(
                "", f"expected a mapping of scenario keys at the top level, found {describe(data)}"
            )
        out = self.fields("", data, _TOP)
        self.bodies_inside(out.get("domain"), out.get("phases"))
        self.boundary_phases(out.get("boundaries"))
        self.coupling_porosities(out.get("phases"), out.get("interaction"))
        self.phase_seeding(out.get("numerics"), out.get("phases"))
        return out

    def phase_seeding(self, numerics: Any, phases: Any) -> None:
        """A phase's own particles_per_cell needs a stencil that does not depend on the
        particle's size: GIMP's half-width h / (2 ppc) is one for the whole grid."""
        if not isinstance(numerics, dict) or not isinstance(phases, list):
            return
        shape, ppc = numerics.get("shape"), numerics.get("particles_per_cell")
        if shape != "gimp" or not isinstance(ppc, int):
            return
        for i, ph in enumerate(phases):
            own = ph.get("particles_per_cell") if isinstance(ph, dict) else None
            if isinstance(own, int) and own != ppc:
                self.error(
                    f"phases[{i}].particles_per_cell",
                    f"expected {ppc} (numerics.particles_per_cell) under numerics.shape "
                    f"gimp, whose particle half-width is one for all phases, found "
                    f"{own}; use shape linear or quadratic for a phase seeded apart",
                )

    def domain(self, path: str, value: Any) -> Any:
        out = self.fields(path, value, _DOMAIN)
        if out is BAD or BAD in (out["size"], out["cells"]):
            return out
        (lx, ly), (nx, ny) = out["size"], out["cells"]
        hx, hy = lx / nx, ly / ny
        if abs(hx - hy) > 1e-9 * max(hx, hy):
            self.error(
                _join(path, "cells"),
                f"expected square cells (size/cells equal on both "
                f"axes), found h = {_fmt(hx)} x {_fmt(hy)}",
            )
        return out

    def dt(self, path: str, value: Any) -> Any:
        if value == "auto":
            return "auto"
        x = _finite(value)
        if x is not None and _POS.ok(x):
            return x
        return self.expected(path, "'auto' or a number > 0", value)

    def time(self, path: str, value: Any) -> Any:
        out = self.fields(path, value, _TIME)
        if out is BAD:
            return out
        end = out["end"]
        if "output_every" not in out:
            out["output_every"] = BAD if end is BAD else end / 100.0
        elif BAD not in (end, out["output_every"]) and out["output_every"] > end:
            self.error(
                _join(path, "output_every"),
                f"expected a number <= time.end ({_fmt(end)}), found {out['output_every']!r}",
            )
        return out

    def numerics(self, path: str, value: Any) -> Any:
        out = self.fields(path, value, _NUMERICS)
        # APIC's affine matrix is the velocity gradient, its B D^-1 exact only for splines; on
        # linear hats D_p is singular where a particle sits on a node, and the stress suite's
        # impact collapsed a particle (J < 0) at step 98 (tests/engine/test_stress.py)
        if isinstance(out, dict) and out.get("transfer") == "apic" and out.get("shape") == "linear":
            shape, transfer = _join(path, "shape"), _join(path, "transfer")
            if self._origin(shape) is not None and self._origin(transfer) is None:
                # the --set that made the combination is the one to name
                self.error(
                    shape,
                    "linear needs transfer flip or pic: apic (numerics."
                    "transfer) collapses particles on linear hats; with apic "
                    "use quadratic or gimp",
                )
            else:
                self.error(
                    transfer,
                    "apic needs shape quadratic or gimp (it collapses "
                    "particles on linear hats); with linear use flip",
                )
        return out

    def boundaries(self, path: str, value: Any) -> Any:
        if value is None or isinstance(value, str):
            kind = "slip" if value is None else _BOUNDARY_KIND(self, path, value)
            return BAD if kind is BAD else {side: kind for side in SIDES}
        if not isinstance(value, dict):
            return self.expected(
                path,
                "a boundary kind (" + ", ".join(BOUNDARY_KINDS) + ") or a mapping side -> kind",
                value,
            )
        side = _Custom(_SIDE_WHAT, _Validator.side)
        return self.fields(path, value, {s: (side, "slip") for s in SIDES})

    def side(self, path: str, value: Any) -> Any:
        """One side: a kind for every phase, or a mapping phase -> slip / no_slip (the phase
        names are checked once the phases are, in boundary_phases)."""
        if not isinstance(value, dict):
            if isinstance(value, str) or value is None:
                return _BOUNDARY_KIND(self, path, value)
            return self.expected(path, _SIDE_WHAT, value)
        if not value:
            return self.expected(path, _SIDE_WHAT, value)
        out = {}
        for name, kind in value.items():
            kind_path = _join(path, name)
            if kind == "open":
                side = path.rsplit(".", 1)[-1]
                out[name] = self.error(
                    kind_path,
                    f"expected {' or '.join(WALL_KINDS)}, found "
                    f"'open' (an open side is open to every "
                    f"phase: write {side}: open)",
                )
            else:
                out[name] = _WALL_KIND(self, kind_path, kind)
        return BAD if BAD in out.values() else out

    def boundary_phases(self, boundaries: Any) -> None:
        """The phases a per-phase side names must be the scenario's."""
        names = self.phase_names
        if names is None or not isinstance(boundaries, dict):
            return
        for side, kinds in boundaries.items():
            for name in kinds if isinstance(kinds, dict) else ():
                if name not in names:
                    hint = _did_you_mean(name, names) if isinstance(name, str) else ""
                    self.error(
                        f"boundaries.{side}.{name}",
                        f"expected the name of a phase "
                        f"({', '.join(names)}), found "
                        f"{describe(name)}{hint}",
                    )

    def coupling_porosities(self, phases: Any, interaction: Any) -> None:
        """Each pair coupled by a hydraulic conductivity: its porosity is its porous phase's
        (a porosity given with the conductivity must equal it), or the given one where neither
        phase is porous (model.coupling_porosity)."""
        if (
            self.phase_names is None
            or not isinstance(interaction, dict)
            or any(
                not isinstance(p, dict) or not isinstance(p.get("porosity"), float) for p in phases
            )
        ):
            return
        pairs = interaction.get("pairs")
        if not isinstance(pairs, list) or any(
            not isinstance(q, dict) or q.get("phases", BAD) is BAD for q in pairs
        ):
            return
        entries = {frozenset(q["phases"]): (i, q) for i, q in enumerate(pairs)}
        reported: set[str] = set()
        for a in range(len(phases)):
            for b in range(a + 1, len(phases)):
                found = entries.get(frozenset((phases[a]["name"], phases[b]["name"])))
                if found is not None:
                    i, q = found
                    where = f"interaction.pairs[{i}]"
                else:
                    q, where = interaction, "interaction"
                k, n = q.get("hydraulic_conductivity"), q.get("porosity")
                if (found is not None and q.get("drag") is not None) or k is None or BAD in (k, n):
                    continue  # coupled by drag, or already refused
                pair = tuple((phases[j]["name"], j, phases[j]["porosity"]) for j in (a, b))
                try:
                    coupling_porosity(pair, n, _join(where, "porosity"), where)
                except PorosityError as exc:
                    if exc.path not in reported:
                        reported.add(exc.path)
                        self.error(exc.path, exc.message)

    def phases(self, path: str, value: Any) -> Any:
        if self.nonempty_list(path, value, "a non-empty list of phases") is BAD:
            return BAD
        out, first_index = [], {}
        for i, item in enumerate(value):
            phase = self.phase(f"{path}[{i}]", item)
            out.append(phase)
            name = phase.get("name", BAD) if isinstance(phase, dict) else BAD
            if name is BAD:
                continue
            if name in first_index:
                self.error(
                    f"{path}[{i}].name",
                    f"expected a phase name not used before, found "
                    f"{name!r} (also the name of phases"
                    f"[{first_index[name]}])",
                )
            else:
                first_index[name] = i
        names_ok = all(isinstance(p, dict) and p.get("name", BAD) is not BAD for p in out)
        self.phase_names = list(first_index) if names_ok else None
        return out

    def phase(self, path: str, value: Any) -> Any:
        return self.fields(
            path,
            value,
            {
                "name": (
                    _String(
                        PHASE_NAME_RE,
                        "a phase name of letters, digits and '_' (starting with a letter or '_')",
                    ),
                    REQUIRED,
                ),
                "fixed": (_Bool(), False),
                "porosity": (_Number(0, 1, hi_open=True), 0.0),
                # its own seeding density; None: numerics.particles_per_cell (model.Phase)
                "particles_per_cell": (_Maybe(_Integer(1, 8)), None),
                "surcharge": (_Section("a mapping with pressure (and ramp)", "surcharge"), None),
                "emit": (_Section("a mapping with every and end (and start)", "emit"), None),
                "material": (
                    _Section("a mapping with model, density, bulk_modulus, ...", "material"),
                    REQUIRED,
                ),
                "bodies": (_Section("a non-empty list of bodies", "bodies"), REQUIRED),
            },
        )

    def surcharge(self, path: str, value: Any) -> Any:
        if value is None:
            return None
        return self.fields(
            path,
            value,
            {"pressure": (_NONNEG, REQUIRED), "ramp": (_NONNEG, 0.0)},
            what="a mapping with pressure (and ramp)",
        )

    def initial(self, path: str, value: Any) -> Any:
        return self.fields(
            path,
            value,
            {
                "geostatic": (
                    _Section(
                        "a mapping with phases and duration (and damping, ramp, speed)", "geostatic"
                    ),
                    None,
                )
            },
            what="a mapping with geostatic",
        )

    def geostatic(self, path: str, value: Any) -> Any:
        """The settling phase before t = 0 (model.Geostatic)."""
        if value is None:
            return None
        out = self.fields(
            path,
            value,
            {
                "phases": (
                    _Section("a non-empty list of phase names", "geostatic_phases"),
                    REQUIRED,
                ),
                "duration": (_POS, REQUIRED),
                "damping": (_NONNEG, 10.0),
                "ramp": (_NONNEG, 0.0),
                "speed": (_NONNEG, 0.0),
            },
            what="a mapping with phases and duration (and damping, ramp, speed)",
        )
        if isinstance(out, dict):
            ramp, duration = out.get("ramp"), out.get("duration")
            if isinstance(ramp, float) and isinstance(duration, float) and ramp > duration:
                self.error(
                    _join(path, "ramp"),
                    f"expected a time <= duration ({_fmt(duration)}), found {_fmt(ramp)}",
                )
        return out

    def geostatic_phases(self, path: str, value: Any) -> Any:
        if self.nonempty_list(path, value, "a non-empty list of phase names") is BAD:
            return BAD
        check = self._phase_name_check() if self.phase_names is not None else _String()
        names = [check(self, f"{path}[{i}]", x) for i, x in enumerate(value)]
        for i, name in enumerate(names):
            if name is not BAD and name in names[:i]:
                self.error(f"{path}[{i}]", f"expected each phase once, found {name!r} again")
        return BAD if BAD in names else names

    MAX_BATCHES = 10_000

    def emit(self, path: str, value: Any) -> Any:
        if value is None:
            return None
        out = self.fields(
            path,
            value,
            {"every": (_POS, REQUIRED), "end": (_NONNEG, REQUIRED), "start": (_NONNEG, 0.0)},
            what="a mapping with every and end (and start)",
        )
        if out is BAD or not isinstance(out, dict):
            return out
        start, end, every = out.get("start"), out.get("end"), out.get("every")
        if all(isinstance(v, float) for v in (start, end, every)):
            if end < start:
                return self.error(
                    _join(path, "end"),
                    f"expected a time >= start ({_fmt(start)}), found {_fmt(end)}",
                )
            if (end - start) / every + 1 > self.MAX_BATCHES:
                return self.error(
                    _join(path, "every"),
                    f"expected at most "
                    f"{self.MAX_BATCHES} batches from start to end, found "
                    f"{int((end - start) / every) + 1} (every {_fmt(every)})",
                )
        return out

    def required_choice(self, path: str, value: dict, key: str, options) -> Any:
        """value[key], which must be one of options (the key that selects a variant's schema)."""
        check = _Choice(options)
        if key in value:
            return check(self, _join(path, key), value[key])
        return self.error(
            _join(path, key), f"expected {check.what}, found no value (required key missing)"
        )

    def material(self, path: str, value: Any) -> Any:
        if not isinstance(value, dict):
            return self.expected(path, "a mapping with model, density, bulk_modulus, ...", value)
        extra = _material_extra()
        model = self.required_choice(path, value, "model", tuple(extra))
        if model is BAD:
            # without a model only the common keys can be checked; accept any model's keys
            loose = {k: (c, OPTIONAL) for m in extra for k, (c, _) in extra[m].items()}
            self.fields(path, value, {**_MATERIAL_COMMON, **loose}, ignore=("model",))
            return BAD
        spec = {**_MATERIAL_COMMON, **extra[model]}
        foreign = {k for m in extra for k in extra[m]} - set(spec)
        out = self.fields(
            path,
            value,
            spec,
            ignore=("model",),
            foreign=foreign,
            unknown=f"not a parameter of model {model!r}",
            takes=f"model {model!r} takes",
        )
        law = materials.get(model)
        if law.check is not None:  # the law's cross-parameter rules
            given = {k: (None if v is BAD else v) for k, v in out.items()}
            for key, message in law.check(given):
                self.error(_join(path, key) if key else path, message)
        return {"model": model, **out}

    def bodies(self, path: str, value: Any) -> Any:
        if self.nonempty_list(path, value, "a non-empty list of bodies") is BAD:
            return BAD
        return [self.body(f"{path}[{j}]", item) for j, item in enumerate(value)]

    def body(self, path: str, value: Any) -> Any:
        if not isinstance(value, dict):
            return self.expected(
                path, "a mapping with shape (" + ", ".join(BODY_SHAPES) + ") and its keys", value
            )
        shape = self.required_choice(path, value, "shape", BODY_SHAPES)
        if shape is BAD:
            # without a shape only the keys can be checked; accept any shape's keys
            geometry = {
                k: (c, OPTIONAL) for s in BODY_SHAPES for k, (c, _) in _BODY_GEOMETRY[s].items()
            }
            self.fields(path, value, geometry, ignore=("shape", "velocity"))
            return BAD
        spec = _BODY_GEOMETRY[shape]
        foreign = {k for s in BODY_SHAPES for k in _BODY_GEOMETRY[s]} - set(spec)
        # velocity is checked below, once the body's extent (for sample points) is known
        out = self.fields(
            path,
            value,
            spec,
            ignore=("shape", "velocity"),
            foreign=foreign,
            unknown=f"unknown key for shape {shape!r}",
            takes=f"shape {shape!r} takes",
        )
        out = {"shape": shape, **out}
        if shape == "box" and BAD not in (out["min"], out["max"]):
            if not all(lo < hi for lo, hi in zip(out["min"], out["max"])):
                self.error(
                    _join(path, "max"),
                    f"expected a point above min on both axes, found "
                    f"min = {out['min']} and max = {out['max']}",
                )
                out["max"] = BAD
        bbox = None if BAD in out.values() else _make_body(out).bbox()
        out["velocity"] = _Pair(_Velocity(bbox), ("vx", "vy"))(
            self, _join(path, "velocity"), value.get("velocity", [0.0, 0.0])
        )
        return out

    def vertices(self, path: str, value: Any) -> Any:
        what = "a list of at least 3 points [x, y]"
        if not isinstance(value, list) or len(value) < 3:
            return self.expected(path, what, value)
        points = [_POINT(self, f"{path}[{i}]", p) for i, p in enumerate(value)]
        if BAD in points:
            return BAD
        # in units of the largest coordinate, so that no product overflows
        pts = np.array(points, dtype=float)
        scale = float(np.abs(pts).max()) or 1.0
        xs, ys = (pts / scale).T
        area = 0.5 * abs(np.dot(xs, np.roll(ys, -1)) - np.dot(ys, np.roll(xs, -1)))
        extent = max(xs.max() - xs.min(), ys.max() - ys.min())
        if not area > 1e-12 * extent * extent:
            with np.errstate(over="ignore"):
                found = area * scale * scale
            return self.error(
                path,
                f"expected a polygon with nonzero area, found area "
                f"{_fmt(found)} (the vertices are on one line)",
            )
        return points

    def bodies_inside(self, domain: Any, phases: Any) -> None:
        if (
            not isinstance(domain, dict)
            or domain.get("size", BAD) is BAD
            or not isinstance(phases, list)
        ):
            return
        lx, ly = domain["size"]
        tx, ty = 1e-12 * lx, 1e-12 * ly
        for i, phase in enumerate(phases):
            bodies = phase.get("bodies") if isinstance(phase, dict) else None
            for j, body in enumerate(bodies if isinstance(bodies, list) else []):
                if not isinstance(body, dict) or BAD in body.values():
                    continue
                x0, y0, x1, y1 = _make_body(body).bbox()
                if x0 < -tx or y0 < -ty or x1 > lx + tx or y1 > ly + ty:
                    self.error(
                        f"phases[{i}].bodies[{j}]",
                        f"expected a body inside the domain [0, {_fmt(lx)}] x "
                        f"[0, {_fmt(ly)}], found bounds [{_fmt(x0)}, {_fmt(x1)}] x "
                        f"[{_fmt(y0)}, {_fmt(y1)}]",
                    )

    def interaction(self, path: str, value: Any) -> Any:
        out = self.fields(path, value, _INTERACTION)
        if out is BAD:
            return out
        if out["hydraulic_conductivity"] is None and out["porosity"] is not None:
            # (the conductivity without porosity: checked per pair, coupling_porosities)
            self.error(
                path,
                "expected hydraulic_conductivity and porosity together, "
                "found porosity without hydraulic_conductivity",
            )
        kr, scheme = out["relative_permeability"], out["scheme"]
        if kr == "cubic" and scheme not in (BAD, "svf_node"):
            # only the node-based SVF drag factor carries k_r (engine/docs/seepage.md)
            self.error(
                _join(path, "relative_permeability"),
                f"expected linear with scheme {scheme!r} (cubic needs scheme svf_node), "
                f"found 'cubic'",
            )
        return out

    def pairs(self, path: str, value: Any) -> Any:
        if value is None:
            return []
        if not isinstance(value, list):
            return self.expected(path, _PAIRS_WHAT, value)
        out, first_index = [], {}
        for i, item in enumerate(value):
            item_path = f"{path}[{i}]"
            pair = self.fields(
                item_path, item, _PAIR_FIELDS, what="a mapping with phases and " + _COUPLING_WHAT
            )
            out.append(pair)
            if pair is BAD:
                continue
            self._coupling(item_path, pair)
            names = pair["phases"]
            if names is BAD:
                continue
            key = frozenset(names)
            if key in first_index:
                self.error(
                    _join(item_path, "phases"),
                    f"expected each pair of phases once, found {names[0]!r} and "
                    f"{names[1]!r} again (also {path}[{first_index[key]}])",
                )
            else:
                first_index[key] = i
        return out

    def _coupling(self, path: str, pair: Mapping[str, Any]) -> None:
        """Exactly one of: drag, or hydraulic_conductivity with porosity."""
        drag = pair["drag"] is not None
        k, n = pair["hydraulic_conductivity"] is not None, pair["porosity"] is not None
        if drag and (k or n):
            others = " and ".join(
                key for key, given in (("hydraulic_conductivity", k), ("porosity", n)) if given
            )
            self.error(
                path, f"expected {_COUPLING_WHAT} (not both), found drag together with {others}"
            )
        elif n and not k:  # (k without n: checked with the phases, coupling_porosities)
            self.error(
                path,
                "expected hydraulic_conductivity and porosity together, "
                "found porosity without hydraulic_conductivity",
            )
        elif not (drag or k):
            self.error(path, f"expected {_COUPLING_WHAT}, found none of them")

    def pair_phases(self, path: str, value: Any) -> Any:
        what = "two different phase names [a, b]"
        if not isinstance(value, list) or len(value) != 2:
            return self.expected(path, what, value)
        check = self._phase_name_check() if self.phase_names is not None else _String()
        names = [check(self, f"{path}[{i}]", x) for i, x in enumerate(value)]
        if BAD in names:
            return BAD
        if names[0] == names[1]:
            return self.error(path, f"expected {what}, found {names[0]!r} twice")
        return names

    def anti_locking(self, path: str, value: Any) -> Any:
        """true / false (the method from anti_locking_method, resolved in _build), or a method
        named directly (the older form: none, cell_average, jbar, ...; an older name of one,
        ANTI_LOCKING_ALIASES, becomes its one name)."""
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value in ANTI_LOCKING:
            return value
        if isinstance(value, str) and value in ANTI_LOCKING_ALIASES:
            return ANTI_LOCKING_ALIASES[value]
        hint = _did_you_mean(value, ANTI_LOCKING) if isinstance(value, str) else ""
        return self.error(
            path,
            f"expected true, false or one of {', '.join(ANTI_LOCKING)}, "
            f"found {describe(value)}{hint}",
        )

    def render(self, path: str, value: Any) -> Any:
        out = self.fields(path, value, _RENDER)
        rng = out.get("color_range") if isinstance(out, dict) else None
        if isinstance(rng, list) and BAD not in rng and not rng[0] < rng[1]:
            self.error(
                _join(path, "color_range"),
                f"expected [lo, hi] with lo < hi, found [{_fmt(rng[0])}, {_fmt(rng[1])}]",
            )
        return out

    def metrics(self, path: str, value: Any) -> Any:
        if value is None:
            return {}
        if isinstance(value, list):  # shorthand: a list of observer names
            entries: dict[str, Any] = {}
            for i, name in enumerate(value):
                if not isinstance(name, str):
                    self.expected(f"{path}[{i}]", "an observer name", name)
                elif name in entries:
                    self.error(f"{path}[{i}]", f"expected each observer once, found {name!r} again")
                else:
                    entries[name] = None
            value = entries
        if not isinstance(value, dict):
            return self.expected(
                path, "a mapping observer -> parameters (or a list of observer names)", value
            )
        out = {}
        for name, params in value.items():
            name_path = _join(path, name)
            if name not in observers.names():
                self.error(
                    name_path,
                    "unknown observer"
                    + (
                        _did_you_mean(name, observers.names())
                        or f" (observers: {', '.join(observers.names())})"
                    ),
                )
                continue
            entry = observers.get(name)
            found = len(self.phase_names) if self.phase_names is not None else None
            if found is not None and found < entry.min_phases:
                self.error(
                    name_path,
                    f"expected a scene of {entry.min_phases} or more phases ({entry.why}), "
                    f"found {found}",
                )
            spec = {
                p.name: (self._param_check(p.kind), REQUIRED if p.required else OPTIONAL)
                for p in entry.params
            }
            out[name] = self.fields(
                name_path,
                params,
                spec,
                unknown="unknown parameter",
                takes=f"{name!r} takes",
                what="a mapping of parameters (or nothing)",
            )
            if not isinstance(out[name], dict):
                continue
            named = [(k, out[name].get(k, BAD)) for k in entry.distinct]
            for i, (key, phase) in enumerate(named):
                for first, other in named[:i]:
                    if BAD not in (phase, other) and phase == other:
                        self.error(
                            _join(name_path, key),
                            f"expected a phase other than {first} ({other!r}), found {phase!r}",
                        )
            for p in entry.params:
                win = out[name].get(p.name) if p.kind == "window" else None
                if isinstance(win, list) and BAD not in win and not win[0] < win[1]:
                    self.error(
                        _join(name_path, p.name),
                        f"expected [t0, t1] with t0 < t1, found [{_fmt(win[0])}, {_fmt(win[1])}]",
                    )
        return out

    # -- warnings: combinations that run but are known to go wrong (the stress suite measured
    # them, tests/engine/test_stress.py), each naming what works; checked on a valid document only
    def scene_warnings(self, r: Mapping[str, Any]) -> None:
        ppc = r["numerics"]["particles_per_cell"]
        method = _anti_locking(r["anti_locking"], r["anti_locking_method"])
        for i, ph in enumerate(r["phases"]):
            mat = ph["material"]
            if ph["fixed"]:
                continue
            shear = mat.get("shear_modulus", 0.0)
            if (
                method in ("cell_average", "auto")
                and mat["model"] == "elastic"
                and shear > 0
                and mat["bulk_modulus"] / shear >= CELL_GAIN_KG
                and r["numerics"]["damping"] == 0
            ):
                self.warn(
                    "anti_locking_method",
                    f"the cell average on an elastic solid this close to incompressible "
                    f"(phases[{i}], {ph['name']!r}, K/G = "
                    f"{mat['bulk_modulus'] / shear:.3g}) gains energy without damping "
                    f"(+52% over 1 s at K/G = 500, x36 at 1e4 on linear hats); use "
                    f"anti_locking_method bbar (its energy-consistent form) or jbar",
                )
            own = ph.get("particles_per_cell")
            if mat["model"] == "fluid" and (own or ppc) == 1 and any(g != 0 for g in r["gravity"]):
                self.warn(
                    f"phases[{i}].particles_per_cell" if own else "numerics.particles_per_cell",
                    f"one particle per cell lets a fluid (phases[{i}], {ph['name']!r}) "
                    f"compact under its own weight (a water column 0.5 m tall sank 72 mm "
                    f"in 0.4 s at 64 x 64 cells, 99 mm in 1 s at 32 x 32, where its "
                    f"static sink is 8 mm); use 2 (2 x 2 per cell) or more",
                )
            if mat["model"] == "elastic":
                c = wave_speed_of(mat)
                for j, body in enumerate(ph["bodies"]):
                    speed = _body_speed(body)
                    if c > 0 and speed > IMPACT_SPEED_SHARE * c:
                        self.warn(
                            f"phases[{i}].bodies[{j}].velocity",
                            f"speed {_fmt(speed)} is {speed / c:.2g} of the P-wave speed "
                            f"{_fmt(c)} of {ph['name']!r}: an impact this fast strains "
                            f"it by tens of percent, past the small-strain elastic law, "
                            f"which then gains energy; use model neo_hookean",
                        )

    def _param_check(self, kind: str):
        """An observer parameter's check, by its kind (methods/observers.py)."""
        if kind == "phase" and self.phase_names is not None:
            return self._phase_name_check()
        return _PARAM_CHECKS[kind]

    def _phase_name_check(self) -> _Custom:
        """A check that a value names one of the phases (known once `phases` is checked)."""
        names = self.phase_names
        what = "the name of a phase (" + ", ".join(names) + ")"

        def phase_name(v: _Validator, path: str, value: Any) -> Any:
            if isinstance(value, str) and value in names:
                return value
            hint = _did_you_mean(value, names) if isinstance(value, str) else ""
            return v.error(path, f"expected {what}, found {describe(value)}{hint}")

        return _Custom(what, phase_name)


# from this K/G up an undamped elastic solid gains energy under the cell average (the stress
# suite's near-incompressible block, tests/engine/test_stress.py CELL_GAINS; K/G <= 100 holds)
CELL_GAIN_KG = 500.0
# an elastic body's initial speed above this share of its P-wave speed gets a warning: at 0.5
# the stress suite's impact compressed the block by 30 to 70% and gained 2 to 31% of its energy
IMPACT_SPEED_SHARE = 0.2


_MATERIAL_FIELDS = {f.name for f in dataclasses.fields(Material)} - {"params"}


def _material(mat: Mapping[str, Any]) -> Material:
    """A resolved material: its law's own parameters that Material has no field for (a law
    registered since: methods/materials/) go into params."""
    own = tuple((k, v) for k, v in mat.items() if k not in _MATERIAL_FIELDS)
    return Material(**{k: v for k, v in mat.items() if k in _MATERIAL_FIELDS}, params=own)


def wave_speed_of(mat: Mapping[str, Any]) -> float:
    """sqrt((K + 4G/3) / rho) of a resolved material (the laws' registry's wave_speed)."""
    return materials.wave_speed(mat["bulk_modulus"], mat.get("shear_modulus", 0.0), mat["density"])


def _body_speed(body: Mapping[str, Any]) -> float:
    """A resolved body's largest initial speed (an expression at its validation points)."""
    x, y = _sample_points(_make_body(body).bbox())
    comps = []
    for value in body["velocity"]:
        if isinstance(value, str):
            tree = ast.fix_missing_locations(
                _FloatConstants().visit(ast.parse(value.strip(), mode="eval"))
            )
            with np.errstate(all="ignore"):
                value = eval(
                    compile(tree, "<velocity>", "eval"),  # noqa: S307 (checked names)
                    {"__builtins__": {}},
                    {**_EXPR_NAMES, "x": x, "y": y},
                )
        comps.append(np.broadcast_to(np.asarray(value, dtype=float), x.shape))
    with np.errstate(all="ignore"):  # a speed beyond a float is inf, and warned about
        return float(np.hypot(*comps).max())


# ----------------------------------------------------------------------------- building


class _ReadOnlyDict(dict):
    """A dict that refuses changes, so a frozen Scenario stays frozen (still JSON-friendly)."""

    def _refuse(self, *args, **kwargs):
        raise TypeError("scenario mappings are read-only; use --set or dataclasses.replace")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _refuse
    __ior__ = _refuse

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(frozenset(self.items()))

    def __reduce__(self):
        return (type(self), (dict(self),))

    def __deepcopy__(self, memo):
        return type(self)(copy.deepcopy(dict(self), memo))


def _make_body(d: Mapping[str, Any]) -> Body:
    def point(key):
        return tuple(d[key]) if d.get(key) is not None else None

    vertices = d.get("vertices")
    return Body(
        shape=d["shape"],
        min=point("min"),
        max=point("max"),
        center=point("center"),
        radius=d.get("radius"),
        vertices=tuple(tuple(p) for p in vertices) if vertices is not None else None,
        velocity=tuple(d.get("velocity", (0.0, 0.0))),
    )


_METHOD = METHOD_IN_USE


def _anti_locking(value, method: str) -> str:
    """The method in use: true takes anti_locking_method's, false is none; a name stays."""
    if isinstance(value, bool):
        return _METHOD[method] if value else "none"
    return value


def _initial(d: Mapping[str, Any]) -> Initial:
    g = d["geostatic"]
    return Initial(geostatic=Geostatic(**{**g, "phases": tuple(g["phases"])}) if g else None)


def _build(r: Mapping[str, Any], source: str) -> Scenario:
    """The frozen dataclasses from a validated resolved dict."""
    t = r["time"]
    phases = tuple(
        Phase(
            name=p["name"],
            material=_material(p["material"]),
            bodies=tuple(_make_body(b) for b in p["bodies"]),
            fixed=p["fixed"],
            porosity=p["porosity"],
            particles_per_cell=p["particles_per_cell"],
            surcharge=Surcharge(**p["surcharge"]) if p["surcharge"] else None,
            emit=Emit(**p["emit"]) if p["emit"] else None,
        )
        for p in r["phases"]
    )
    pairs = tuple(
        Pair(
            phases=tuple(q["phases"]),
            drag=q["drag"],
            hydraulic_conductivity=q["hydraulic_conductivity"],
            porosity=q["porosity"],
        )
        for q in r["interaction"]["pairs"]
    )
    return Scenario(
        name=r["name"],
        description=r["description"],
        domain=Domain(size=tuple(r["domain"]["size"]), cells=tuple(r["domain"]["cells"])),
        time=Time(
            end=t["end"],
            dt=None if t["dt"] == "auto" else t["dt"],
            cfl=t["cfl"],
            output_every=t["output_every"],
        ),
        gravity=tuple(r["gravity"]),
        numerics=Numerics(**r["numerics"]),
        boundaries=_ReadOnlyDict(
            {
                side: _ReadOnlyDict(kind) if isinstance(kind, dict) else kind
                for side, kind in r["boundaries"].items()
            }
        ),
        phases=phases,
        interaction=Interaction(**{**r["interaction"], "pairs": pairs}),
        anti_locking=_anti_locking(r["anti_locking"], r["anti_locking_method"]),
        anti_locking_method=_METHOD[r["anti_locking_method"]],
        anti_locking_stabilization=r["anti_locking_stabilization"],
        initial=_initial(r["initial"]),
        render=Render(
            color_by=r["render"]["color_by"],
            size=tuple(r["render"]["size"]),
            fps=r["render"]["fps"],
            grid_lines=r["render"]["grid_lines"],
            color_range=tuple(r["render"]["color_range"])
            if r["render"]["color_range"] is not None
            else None,
        ),
        metrics=_ReadOnlyDict({k: _ReadOnlyDict(v) for k, v in r["metrics"].items()}),
        source=source,
        resolved=copy.deepcopy(dict(r)),
    )


def _validate(
    data: Any, source: str, origins: Mapping[str, str] | None = None, earlier: Sequence[str] = ()
) -> Scenario:
    v = _Validator(source, origins)
    resolved = v.document(data)
    errors = [*earlier, *v.errors]
    if errors:
        raise ScenarioError(errors)
    v.scene_warnings(resolved)
    scn = _build(resolved, source)
    return dataclasses.replace(scn, warnings=(*v.warnings, *_regime_warnings(scn)))


def _regime_warnings(scn: Scenario) -> list[str]:
    """A warning for each seepage pair out of the Darcy regime (engine/interaction's
    seepage_regime: its drag relaxes in more than a tenth of its transit time)."""
    from sandbox.engine.interaction import regime_line, seepage_regime

    return [
        f"{scn.source}: interaction.hydraulic_conductivity: {regime_line(r)}"
        for r in seepage_regime(scn)
        if not r["darcy"]
    ]


def scenario_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Scenario:
    """Validate a plain-data dict (as YAML would give) into a Scenario."""
    try:
        return _validate(data, source)
    except RecursionError:
        raise _too_deep(source) from None


# ----------------------------------------------------------------------------- --set overrides


class _SetError(Exception):
    pass


def _is_index(part: str) -> bool:
    # ASCII digits only: str.isdigit() also holds for '²' and other digits int() refuses, and
    # a number too long to read as an index is no index either
    return part.isascii() and part.isdigit() and len(part) < 20


def _list_index(items: list, part: str, path: str) -> int:
    """A list item by index, or (for lists of named mappings such as phases) by name."""
    if _is_index(part):
        index = int(part)
        if index >= len(items):
            raise _SetError(f"{path} has no item {index} (it has {len(items)}, numbered from 0)")
        return index
    names = [item.get("name") for item in items if isinstance(item, dict)]
    for i, item in enumerate(items):
        if isinstance(item, dict) and item.get("name") == part:
            return i
    named = [str(n) for n in names if n is not None]
    if not named:
        raise _SetError(f"expected an item number for {path}, found {part!r}")
    hint = _did_you_mean(part, named) or f" (names: {', '.join(named)})"
    raise _SetError(f"no item of {path} is named {part!r}{hint}")


def _set_path(data: dict, parts: Sequence[str], value: Any) -> tuple[str, list[str]]:
    """Set data[parts...] = value in place; return the key path in message form and the paths
    of the sections it had to create (errors found there are the --set's too)."""
    node: Any = data
    path = ""
    created: list[str] = []
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, dict):
            path = _join(path, part)
            if last:
                node[part] = value
            elif node.get(part) is None:  # a missing (or empty) section is created
                if _is_index(parts[i + 1]):  # ... but not a list, whose items are not there
                    raise _SetError(f"{path} has no item {parts[i + 1]} (it has none)")
                node[part] = {}
                created.append(path)
            node = node[part]
        elif isinstance(node, list):
            index = _list_index(node, part, path)
            path = f"{path}[{index}]"
            if last:
                node[index] = value
            node = node[index]
        else:
            raise _SetError(f"cannot set {part!r} inside {path}, which is {describe(node)}")
    return path, created


def _apply(data: Any, overrides: Sequence[str], source: str | None):
    """(new data, error lines, {key path: '--set K=V'}) after applying the overrides."""
    prefix = f"{source}: " if source else ""
    data = copy.deepcopy(data)
    errors: list[str] = []
    origins: dict[str, str] = {}
    if isinstance(overrides, (str, bytes)):
        overrides = [overrides]  # one override, not a list of characters
    for text in overrides:
        label = f"--set {text}"
        key, sep, raw = str(text).partition("=")
        parts = [p.strip() for p in key.split(".")]
        if not sep:
            errors.append(
                f"{prefix}{label}: expected KEY=VALUE (such as time.end=2.0), found no '='"
            )
            continue
        if not all(parts):
            errors.append(
                f"{prefix}{label}: expected a dotted key path (such as "
                f"numerics.shape), found {key.strip()!r}"
            )
            continue
        try:
            value = _parse_value(raw)
        except yaml.YAMLError as exc:
            problem = getattr(exc, "problem", None) or str(exc)
            errors.append(f"{prefix}{label}: cannot read the value {raw!r} as YAML: {problem}")
            continue
        if not isinstance(data, dict):
            errors.append(f"{prefix}{label}: cannot set a key: the document is not a mapping")
            continue
        try:
            path, created = _set_path(data, parts, value)
            origins[path] = label
            for section in created:
                origins.setdefault(section, label)
        except _SetError as exc:
            errors.append(f"{prefix}{label}: {exc}")
    return data, errors, origins


def apply_overrides(
    data: Mapping[str, Any], overrides: Sequence[str], *, source: str | None = None
) -> dict:
    """A deep copy of `data` with each `dotted.key.path=value` set; ScenarioError if any fails."""
    new, errors, _ = _apply(data, overrides, source)
    if errors:
        raise ScenarioError(errors)
    return new


# ----------------------------------------------------------------------------- loading


def load_scenario_text(
    text: str, source: str = "<string>", overrides: Sequence[str] = ()
) -> Scenario:
    """Parse and validate a YAML document (then apply --set overrides)."""
    data, errors = _read_yaml(text, source)
    if not isinstance(data, dict):
        raise ScenarioError(
            [
                *errors,
                f"{source}: expected a mapping of scenario keys at the "
                f"top level, found {describe(data)}",
            ]
        )
    try:  # copying and checking walk the document recursively too
        data, set_errors, origins = _apply(data, overrides, source)
        return _validate(data, source, origins, [*errors, *set_errors])
    except RecursionError:
        raise _too_deep(source) from None


def scenario_dirs() -> list[Path]:
    """Folders holding shipped scenarios: the project's scenarios/, else the packaged copy."""
    here = Path(__file__).resolve().parent
    candidates = [here.parent / "scenarios", here / "scenarios_data"]
    return [d for d in candidates if d.is_dir()]


def _shipped() -> dict[str, Path]:
    found: dict[str, Path] = {}
    for folder in scenario_dirs():
        for path in sorted(folder.glob("*.yaml")) + sorted(folder.glob("*.yml")):
            found.setdefault(path.stem, path)  # the first folder wins
    return found


def find_scenario(source: str | os.PathLike) -> Path:
    """The file for a path or a shipped scenario's name; ScenarioError if there is none."""
    path = Path(source)
    text = str(source)
    if path.is_file():
        return path
    if path.exists():
        raise ScenarioError([f"{text}: expected a YAML file, found a directory"])
    is_bare_name = (
        os.sep not in text and "/" not in text and path.suffix.lower() not in (".yaml", ".yml")
    )
    if not is_bare_name:
        raise ScenarioError([f"{text}: file not found"])
    shipped = _shipped()
    if text in shipped:
        return shipped[text]
    close = difflib.get_close_matches(text, list(shipped), n=3, cutoff=0.6)
    if close:
        hint = "did you mean " + ", ".join(repr(c) for c in close) + "?"
    elif shipped:
        hint = "shipped scenarios: " + ", ".join(sorted(shipped))
    else:
        hint = "no scenarios are shipped"
    raise ScenarioError(
        [f"{text}: file not found, and no shipped scenario is named {text!r} ({hint})"]
    )


def load_scenario(source: str | os.PathLike, overrides: Sequence[str] = ()) -> Scenario:
    """Load a scenario from a YAML file or a shipped scenario's name, with --set overrides."""
    path = find_scenario(source)
    name = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ScenarioError([f"{name}: cannot read the file: it is not UTF-8 text"]) from None
    except OSError as exc:
        raise ScenarioError([f"{name}: cannot read the file: {exc.strerror or exc}"]) from None
    return load_scenario_text(text, name, overrides)


def list_scenarios() -> list[tuple[str, str]]:
    """(name, description) of each shipped scenario, sorted by name."""
    out = []
    for name, path in _shipped().items():
        try:
            description = load_scenario(path).description.strip()
        except ScenarioError as exc:
            description = f"(invalid: {exc.errors[0]})"
        out.append((name, description))
    return sorted(out)

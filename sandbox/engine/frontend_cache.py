"""Memoise three pure steps of Taichi 1.7.4's Python frontend, so that a scene built again in
the same process does not pay them again.

Why: Taichi turns every kernel and every `ti.func` it inlines into IR from the Python source,
at every build of a Simulation (its kernels are the Simulation's own: `ti.data_oriented`), even
when the compiled kernel then comes from the offline cache. Profiled on a scene built the
third time (dam_break, kernel cache warm), more than half of that time went to three steps
whose results depend on nothing but their inputs:

- `ASTTransformerContext.get_pos_info(node)`: the source-position text ("File ..., line ...",
  the line and a row of carets) that Taichi computes for every statement and expression it
  transforms, for error messages; it wraps each line with `textwrap` (about 9,000 calls a
  build);
- `getsourcelines(func)`, and `textwrap.fill` of each source line, in `_get_tree_and_ctx`,
  once per function per call site.

Each is replaced by the same function behind a cache keyed on everything its result depends
on: the same text comes back, so error messages and the IR are unchanged (the AST itself is
still parsed afresh each time: Taichi's transformer writes into it). The patch is applied only
to the pinned Taichi version it was written against; another version runs unpatched.
SANDBOX_FRONTEND_CACHE=0 turns it off.
"""

from __future__ import annotations

import functools
import os
import textwrap as _textwrap
import types

PATCHED_VERSION = (1, 7, 4)
_applied = {"done": False}


def _pos_info_key(ctx, node):
    """Everything ASTTransformerContext.get_pos_info reads (taichi 1.7.4)."""
    first = node.lineno - 1
    if node.lineno == node.end_lineno:
        last = node.lineno
    elif node.__class__.__name__ in ("For", "While", "FunctionDef", "If"):
        last = max(node.body[0].lineno - 1, node.lineno)
    else:
        last = node.end_lineno
    last = max(last, node.end_lineno)
    return (
        ctx.file,
        ctx.lineno_offset,
        ctx.func.func.__name__,
        ctx.indent,
        node.__class__.__name__,
        node.lineno,
        node.end_lineno,
        node.col_offset,
        node.end_col_offset,
        getattr(node, "body", None) and node.body[0].lineno,
        tuple(ctx.src[first:last]),
    )


def apply() -> bool:
    """Install the caches once; True if they are in place."""
    if _applied["done"]:
        return True
    if os.environ.get("SANDBOX_FRONTEND_CACHE", "1") == "0":
        return False
    import taichi as ti

    if tuple(ti.__version__) != PATCHED_VERSION:
        return False
    from taichi.lang import kernel_impl
    from taichi.lang.ast import ast_transformer_utils as atu

    original_pos_info = atu.ASTTransformerContext.get_pos_info
    pos_cache: dict = {}

    def get_pos_info(self, node):
        try:
            key = _pos_info_key(self, node)
        except (AttributeError, IndexError, TypeError):
            return original_pos_info(self, node)
        text = pos_cache.get(key)
        if text is None:
            text = pos_cache[key] = original_pos_info(self, node)
        return text

    original_lines = kernel_impl.getsourcelines

    @functools.wraps(original_lines)
    def getsourcelines(func):
        code = getattr(func, "__code__", None)
        if code is None:
            return original_lines(func)
        key = (code.co_filename, code.co_firstlineno, code.co_name, id(code))
        hit = _lines_cache.get(key)
        if hit is None or hit[0] is not code:
            hit = _lines_cache[key] = (code, original_lines(func))
        src, start = hit[1]
        return list(src), start

    _lines_cache: dict = {}
    # kernel_impl uses textwrap.fill (per source line) and textwrap.dedent: a module of the
    # same names whose two functions are cached, everything else textwrap's own
    shim = types.ModuleType("textwrap")
    shim.__dict__.update({k: v for k, v in vars(_textwrap).items() if not k.startswith("__")})
    shim.fill = functools.lru_cache(maxsize=None)(_textwrap.fill)
    shim.dedent = functools.lru_cache(maxsize=None)(_textwrap.dedent)

    atu.ASTTransformerContext.get_pos_info = get_pos_info
    kernel_impl.getsourcelines = getsourcelines
    kernel_impl.textwrap = shim
    _applied["done"] = True
    return True

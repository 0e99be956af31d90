"""A test that needs a tool the machine may lack (Xvfb, chromium, Playwright, JupyterLab, the
notebook extra): skipped with the reason on a developer's machine, and failed with it where
CI is set (CI=true), since CI installs them (.ci/run) and a skip there would hide that they
never ran. pytest prints each skip's reason in its summary (-rs, pyproject.toml)."""

from __future__ import annotations

import importlib
import os

import pytest


def in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def missing(reason: str) -> None:
    """Skip (or, in CI, fail) for `reason`, which says what is missing and how to install it."""
    if in_ci():
        pytest.fail(f"{reason}; CI is set, where it must be installed", pytrace=False)
    pytest.skip(reason, allow_module_level=True)  # (the whole module, where it is called there)


def module(name: str, reason: str):
    """The module `name`, imported; where it cannot be, missing(reason)."""
    try:
        return importlib.import_module(name)
    except ImportError:
        missing(reason)

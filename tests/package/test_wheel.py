"""The wheel carries every module and data file the code reads: setuptools' own build_py (the
step whose output a wheel is made of) run on a copy of the build inputs, its file list checked
against the checkout. .ci/wheel_check builds the real wheel and runs it in a fresh environment;
this is the cheap check of the same list (under a second)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# what a build reads: the package and the two data folders it maps in (pyproject.toml)
INPUTS = ("pyproject.toml", "setup.py", "README.md", "sandbox", "scenarios", "lessons")


def _files(folder: Path) -> set[Path]:
    return {
        p.relative_to(folder)
        for p in folder.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"
    }


def expected() -> set[str]:
    """Every file under sandbox/ (the modules, and the data they read: the observation csv
    files, the engine's docs), every shipped scene as sandbox/scenarios_data/NAME.yaml and
    every lesson as sandbox/lessons_data/NN_name.py, where scenario.scenario_dirs and
    lesson.lesson_dirs look for them in an installed package."""
    out = {f"sandbox/{p.as_posix()}" for p in _files(ROOT / "sandbox")}
    out |= {f"sandbox/scenarios_data/{p.name}" for p in (ROOT / "scenarios").glob("*.yaml")}
    out |= {f"sandbox/lessons_data/{p.name}" for p in (ROOT / "lessons").glob("*.py")}
    return out


def built(tmp: Path, setup: str | None = None) -> set[str]:
    """The files build_py puts in the wheel, built from a copy of the inputs in `tmp` (with
    `setup` as its setup.py where given)."""
    src, lib = tmp / "src", tmp / "lib"
    src.mkdir()
    for name in INPUTS:
        (shutil.copytree if (ROOT / name).is_dir() else shutil.copy)(ROOT / name, src / name)
    if setup is not None:
        (src / "setup.py").write_text(setup)
    res = subprocess.run(
        [sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(lib)],
        cwd=src,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return {p.as_posix() for p in _files(lib)}


def test_every_module_and_data_file_is_in_the_wheel(tmp_path):
    want, got = expected(), built(tmp_path)
    # the check reads the tree (not an empty pass): the engine's packages and its data are in it
    assert {
        "sandbox/engine/interaction/drag.py",
        "sandbox/methods/materials/__init__.py",
        "sandbox/data/martin_moyce_1952.csv",
        "sandbox/engine/docs/model.md",
        "sandbox/scenarios_data/dam_break.yaml",
        "sandbox/lessons_data/01_two_phases.py",
    } <= want
    missing = sorted(want - got)
    assert not missing, f"not in the wheel: {missing}"


@pytest.mark.parametrize("folder", ["sandbox/engine/interaction", "sandbox/data"])
def test_the_check_sees_a_package_left_out(tmp_path, folder):
    """A package the discovery misses (excluded in the copy's setup.py) is missing, by name."""
    setup = (ROOT / "setup.py").read_text()
    needle = 'exclude=["*__pycache__"]'
    assert needle in setup
    name = folder.replace("/", ".")
    missing = expected() - built(
        tmp_path, setup.replace(needle, f'exclude=["*__pycache__", "{name}"]')
    )
    assert missing and all(m.startswith(folder + "/") for m in missing), sorted(missing)

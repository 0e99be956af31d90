"""The package list, found rather than written by hand (pyproject.toml holds everything else):
every folder under sandbox/ (setuptools' find_namespace_packages, so that the data folders
sandbox/data and sandbox/engine/docs are packages too), and the shipped scenes and lessons,
which live at the top level in scenarios/ and lessons/ and install as sandbox.scenarios_data
and sandbox.lessons_data (pyproject.toml's package-dir)."""

from setuptools import find_namespace_packages, setup

setup(
    packages=find_namespace_packages(include=["sandbox", "sandbox.*"], exclude=["*__pycache__"])
    + ["sandbox.scenarios_data", "sandbox.lessons_data"]
)

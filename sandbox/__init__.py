"""Multiphase MPM teaching sandbox (Taichi)."""

__version__ = "0.1.0"

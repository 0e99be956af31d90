"""The simulation engine: Taichi lives here (and in render kernels) and nowhere else."""
from sandbox.engine.simulation import DtLimit, Simulation, SimulationUnstable, StepInfo

__all__ = ["Simulation", "SimulationUnstable", "StepInfo", "DtLimit"]

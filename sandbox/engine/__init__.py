"""The simulation engine: Taichi lives here (and in render kernels) and nowhere else.

The Simulation and its companions load on first use, so that the Taichi-free parts of the engine
(grid.py, interaction.py: what the snapshot layer repeats in numpy) import without starting
Taichi (`sandbox render` of saved snapshots never does)."""

__all__ = ["Simulation", "SimulationUnstable", "StepInfo", "DtLimit"]


def __getattr__(name):
    if name in __all__:
        from sandbox.engine import simulation

        return getattr(simulation, name)
    raise AttributeError(f"module 'sandbox.engine' has no attribute {name!r}")

"""Event-driven molecular dynamics of the Minimal Capillary Model (numba).

Polydisperse hard discs in a periodic box with hysteretic capillary bridges (staircase
potential), Andersen thermostat or free cooling.  Independent of the analytic core.

>>> from wetgran.md import Simulation
>>> sim = Simulation(n=256, phi=0.4, temperature=0.5)   # doctest: +SKIP
>>> sim.run(events=100_000); sim.observables()["compressibility"]   # doctest: +SKIP
"""
from .blocks import BlockRecorder
from .bridge_model import BRIDGE_MODELS, DEFAULT_BRIDGE, resolve_bridge
from .simulation import MAX_BONDS, CompressionError, MDState, Simulation
from .trajectory import TrajectoryRecorder

__all__ = ["Simulation", "MDState", "MAX_BONDS", "CompressionError", "BRIDGE_MODELS", "DEFAULT_BRIDGE",
           "resolve_bridge", "TrajectoryRecorder", "BlockRecorder"]

"""Compile the engine's numba kernels into their on-disk cache ahead of first use.

Every kernel is jitted with ``cache=True`` (:mod:`wetgran._jit`), so it is compiled once per
machine and loaded from ``__pycache__`` afterwards.  The first simulation of a fresh install
would otherwise wait for that compilation (minutes on a 2-core machine: the event loop is
specialised per bridge model and per measurement hook).  :func:`compile_kernels` runs a few
tiny computations that reach every kernel through the public API -- the theory's bond
integral; dry, constant force and square well; thermostat changes; event and time limits; the pair histogram, g(s), clusters, psi_6, the slab
profile and the sub-box densities; the spatial re-sort and a state round trip -- and returns
the wall time per step [s].  ``make setup`` calls it (``python -m wetgran.md.warmup``), so
that neither the app's first live run nor the test suite pays the compilation.

With ``NUMBA_DISABLE_JIT=1`` nothing is compiled and the steps only run the Python.
"""
from __future__ import annotations

import sys
import time


def compile_kernels(verbose: bool = False) -> dict:
    """Reach every kernel once; {step: wall seconds}."""
    from . import Simulation
    from .analysis import Clusters, Hexatic, PairCorrelation, SlabProfile, SubboxDensity
    from ..tolerances import MD_RESORT_MIN_N

    out = {}

    def step(name, fn):
        t0 = time.perf_counter()
        fn()
        out[name] = time.perf_counter() - t0
        if verbose:
            print(f"  {name}: {out[name]:.1f} s", file=sys.stderr, flush=True)

    def models():
        for kw in (dict(dry=True), dict(), dict(bridge="square-well")):
            sim = Simulation(n=64, phi=0.6, temperature=0.3, seed=1, **kw)
            sim.run(events=2000)
            sim.run(time=0.2)
            sim.advance(0.05)
            sim.observables()
            sim.snapshot()
            Simulation.from_state(sim.state()).run(events=100)

    def analysis():
        sim = Simulation(n=64, phi=0.6, temperature=0.3, seed=1)
        sim.run(events=500)
        Clusters().compute(sim)
        Hexatic().compute(sim)
        PairCorrelation(0.3, 30).compute(sim)
        sim.start_pair_histogram(0.3, 30)
        sim.run(events=500)
        sim.pair_histogram()
        sim.stop_pair_histogram()
        SlabProfile().compute(sim)
        SubboxDensity().compute(sim)

    def resort():
        sim = Simulation(n=MD_RESORT_MIN_N, phi=0.5, temperature=0.5, seed=1, dry=True)
        sim.run(events=60 * MD_RESORT_MIN_N)
        wet = Simulation(n=MD_RESORT_MIN_N, phi=0.6, temperature=0.3, seed=1)
        wet.run(events=40 * MD_RESORT_MIN_N)

    def theory():
        import numpy as np
        import wetgran as wg
        wg.pressure(np.linspace(0.1, 0.7, 7), 0.25, 0.07)
        wg.critical_point(0.07)

    def thermostat():
        sim = Simulation(n=64, phi=0.6, temperature=0.3, seed=1)
        sim.set_thermostat_rate(2.0)
        sim.set_temperature(0.25)
        sim.run(events=200)

    step("theory", theory)
    step("bridge models", models)
    step("thermostat changes", thermostat)
    step("analysis", analysis)
    step("spatial re-sort", resort)
    return out


def main(argv=None) -> int:
    t0 = time.perf_counter()
    print("compiling the MD kernels into their cache ...", file=sys.stderr, flush=True)
    compile_kernels(verbose=True)
    print(f"done in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

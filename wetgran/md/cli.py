"""``wetgran md``: run the event-driven MD engine and print its observables.

The project's CLI calls :func:`register` with its argparse sub-parsers object and then
``args.func(args)``.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

from ..tolerances import MD_N_STEPS

# Keys printed (in this order) when --json is not given.
_SUMMARY = ("n", "phi", "bridge", "n_steps", "temperature", "temperature_sum", "pressure", "compressibility",
            "bridges_per_particle", "events", "events_physical", "collisions", "ruptures", "events_per_second",
            "physical_events_per_second",
            "energy_drift", "max_overlap")


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``md`` sub-command to an argparse sub-parsers object."""
    p = subparsers.add_parser(
        "md",
        help="event-driven MD of the Minimal Capillary Model (hard discs + hysteretic bridges)",
        description="Run the event-driven MD engine (wetgran.md) and print its observables. "
                    "Units: mean diameter 1, bridge energy E_cb 1, mass 1; temperature T means "
                    "m<v_x^2> = T (per degree of freedom).")
    p.add_argument("--n", type=int, default=1024, help="number of discs (default 1024)")
    p.add_argument("--phi", type=float, default=0.5, help="packing fraction in (0, 0.89] (default 0.5)")
    p.add_argument("--dry", action="store_true", help="no capillary bridges (elastic hard discs)")
    p.add_argument("--temperature", type=float, default=1.0,
                   help="target temperature T = m<v_x^2> in units of E_cb (default 1)")
    p.add_argument("--events", type=int, default=2_000_000,
                   help="events to measure over (default 2e6; with --time, whichever comes first)")
    p.add_argument("--time", type=float, default=None, help="simulated time to measure over")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--json", action="store_true", help="print one JSON object (all observables)")
    p.add_argument("--s-crit", dest="s_crit", type=float, default=0.07,
                   help="bridge rupture separation in (0, 0.2] (default 0.07)")
    p.add_argument("--bridge", choices=("constant-force", "square-well"), default=None,
                   help="bridge model: constant-force (default, the paper's model: force E_cb/s_crit "
                        "between contact and rupture) or square-well (hysteretic square well, a "
                        "different model; also implied by --n-steps 1)")
    p.add_argument("--n-steps", dest="n_steps", type=int, default=None,
                   help="steps of the staircase that writes the constant force (default "
                        f"{MD_N_STEPS}, the converged staircase; must be 1 or omitted with --bridge square-well)")
    p.add_argument("--thermostat-rate", dest="thermostat_rate", type=float, default=1.0,
                   help="Andersen kicks per particle per unit time (default 1)")
    p.add_argument("--free-cooling", dest="free_cooling", action="store_true",
                   help="no thermostat (NVE when --dry)")
    p.add_argument("--delta", type=float, default=0.06,
                   help="polydispersity in [0, 0.2): diameters uniform in 1 +- delta/2 (default 0.06)")
    p.add_argument("--mass-scaling", dest="mass_scaling", action="store_true",
                   help="masses proportional to d^2")
    p.add_argument("--equilibrate-events", dest="equilibrate_events", type=int, default=None,
                   help="events run before measuring (default: 20 per particle; 0 with --restart)")
    p.add_argument("--gsd", default=None, metavar="PATH",
                   help="write a HOOMD-blue GSD trajectory of the measurement run (OVITO, freud, HOOMD read it); "
                        "the last frame holds the engine state for a bitwise --restart")
    p.add_argument("--blocks", type=int, default=10,
                   help="blocks of the measurement window for the stationarity columns (default 10; with --gsd "
                        "the blocks are the GSD chunks); the totals are over the whole window either way")
    p.add_argument("--gsd-every", dest="gsd_every", type=float, default=None, metavar="DT",
                   help="with --gsd: a frame every DT time units (default: first and last frame only)")
    p.add_argument("--restart", default=None, metavar="PATH",
                   help="continue from the last frame of a GSD file (system and model from the file; "
                        "the model options above are ignored); with --gsd PATH the same file is appended to")
    p.epilog = ("JSON key stationarity: the window's block series, drifts in units of their errors and the "
                "verdict (wetgran.md.blocks; wetgran.stats). "
                "JSON keys: time = simulated time since creation; time_measured = simulated time of the "
                "measurement window; wall_time = wall-clock seconds "
                "in the kernels. Requests beyond this machine (memory, or more than a day of running) are "
                "refused at once (wetgran.md.limits).")
    p.set_defaults(func=main)
    return p


def print_result(obs: dict, keys, as_json: bool) -> None:
    """Print ``obs`` (NaN/inf as null) as one JSON object, or the ``keys`` as an aligned table."""
    obs = _clean(obs)
    if as_json:
        print(json.dumps(obs, allow_nan=False))
    else:
        for k in keys:
            print(f"{k:>22s}  {obs[k]}")


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    return x


def _check(args):
    """Argument checks, including the machine's limits (before anything is allocated)."""
    from . import limits
    if args.events is not None and args.events < 0:
        raise ValueError(f"events must be an integer >= 0, got {args.events}")
    if args.time is not None and not (math.isfinite(args.time) and args.time >= 0):
        raise ValueError(f"time must be in [0, inf), got {args.time}")
    eq = args.equilibrate_events
    if eq is not None and eq < 0:
        raise ValueError(f"equilibrate_events must be an integer >= 0, got {eq}")
    if not (1 <= args.blocks <= 10_000):
        raise ValueError(f"blocks must be an integer in [1, 10000], got {args.blocks}")
    if args.gsd_every is not None:
        if args.gsd is None:
            raise ValueError("gsd_every needs --gsd PATH")
        if not (math.isfinite(args.gsd_every) and args.gsd_every > 0):
            raise ValueError(f"gsd_every must be in (0, inf), got {args.gsd_every}")
    if args.restart is None:
        if args.n >= 2:
            limits.check_memory(args.n)
            limits.check_run(args.n, args.phi, args.temperature, events=20 * args.n if eq is None else eq,
                             init=True, name="n" if eq is None else "equilibrate_events")
            limits.check_run(args.n, args.phi, args.temperature, events=args.events, time=args.time)
    return eq


def _measure(sim, args, rec):
    """The measurement run, with GSD frames at its start, every --gsd-every and at its end;
    ``rec`` (a :class:`~wetgran.md.blocks.BlockRecorder`) samples every block's end."""
    from .trajectory import TrajectoryWriter
    if args.gsd is None:
        b = args.blocks
        for k in range(b):
            ev = None if args.events is None else args.events // b + (1 if k < args.events % b else 0)
            dt = None if args.time is None else args.time / b
            if ev == 0 and dt is None:
                continue
            sim.run(events=ev, time=dt)
            rec.record()
        return
    append = args.restart is not None and os.path.abspath(args.restart) == os.path.abspath(args.gsd)
    ev_left = args.events
    every = args.gsd_every
    with TrajectoryWriter(args.gsd, "a" if append else "w") as w:
        if not append:
            w.append(sim)   # frame 0 (always with the engine state)
        k = 0
        while True:
            # chunk k covers [k every, (k+1) every) of the window; counted, not summed, so that
            # round-off in the clock cannot add a sliver of a chunk
            if args.time is None:
                dt, last = every, every is None
            else:
                step = every or args.time
                dt = min(step, args.time - k * step)
                last = (k + 1) * step >= args.time * (1 - 1e-12)
            ev = sim.run(events=ev_left, time=dt)
            k += 1
            ev_left -= ev
            rec.record()
            done = last or ev_left <= 0
            w.append(sim, state=done)   # the last frame carries the engine state (bitwise restart)
            if done:
                return


def main(args) -> int:
    """Run the simulation described by ``args``; print results.  Exit code 2 on bad input."""
    try:
        eq = _check(args)
        from .simulation import Simulation
        t0 = time.perf_counter()
        if args.restart is not None:
            sim = Simulation.from_gsd(args.restart)
        else:
            sim = Simulation(n=args.n, phi=args.phi, temperature=args.temperature,
                             s_crit=args.s_crit, n_steps=args.n_steps, bridge=args.bridge, dry=args.dry,
                             delta=args.delta, mass_scaling=args.mass_scaling,
                             thermostat_rate=args.thermostat_rate, free_cooling=args.free_cooling,
                             seed=args.seed)
        t_init = time.perf_counter() - t0
        if eq is None:
            eq = 0 if args.restart is not None else 20 * sim.n
        sim.run(events=eq)
        sim.reset_measurements()
        from .blocks import BlockRecorder
        rec = BlockRecorder(sim)
        _measure(sim, args, rec)
    except (ValueError, RuntimeError, OSError) as exc:  # CompressionError and LimitError are ValueErrors
        print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
        raise SystemExit(2)
    obs = sim.observables_json()
    obs["stationarity"] = _clean(rec.summary())
    obs["init_seconds"] = t_init
    obs["init_method"] = sim.init_method
    print_result(obs, _SUMMARY, args.json)
    return 0


if __name__ == "__main__":  # pragma: no cover - convenience: python -m wetgran.md.cli
    parser = argparse.ArgumentParser(prog="wetgran")
    sub = parser.add_subparsers(dest="command", required=True)
    register(sub)
    ns = parser.parse_args()
    sys.exit(ns.func(ns))

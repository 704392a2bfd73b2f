"""``wetgran md``: run the event-driven MD engine and print its observables.

The project's CLI calls :func:`register` with its argparse sub-parsers object and then
``args.func(args)``.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time

from ..tolerances import MD_N_STEPS

# Keys printed (in this order) when --json is not given.
_SUMMARY = ("n", "phi", "bridge", "n_steps", "temperature", "temperature_sum", "pressure", "compressibility",
            "bridges_per_particle", "events", "collisions", "ruptures", "events_per_second",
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
                   help="events run before measuring (default: 20 per particle)")
    p.set_defaults(func=main)
    return p


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    return x


def main(args) -> int:
    """Run the simulation described by ``args``; print results.  Exit code 2 on bad input."""
    from .simulation import Simulation

    try:
        if args.events is not None and args.events < 0:
            raise ValueError(f"events must be an integer >= 0, got {args.events}")
        if args.time is not None and not (math.isfinite(args.time) and args.time >= 0):
            raise ValueError(f"time must be in [0, inf), got {args.time}")
        eq = args.equilibrate_events
        if eq is not None and eq < 0:
            raise ValueError(f"equilibrate_events must be an integer >= 0, got {eq}")
        t0 = time.perf_counter()
        sim = Simulation(n=args.n, phi=args.phi, temperature=args.temperature,
                         s_crit=args.s_crit, n_steps=args.n_steps, bridge=args.bridge, dry=args.dry,
                         delta=args.delta, mass_scaling=args.mass_scaling,
                         thermostat_rate=args.thermostat_rate, free_cooling=args.free_cooling,
                         seed=args.seed)
        t_init = time.perf_counter() - t0
    except (ValueError, RuntimeError) as exc:  # CompressionError is a ValueError
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2)
    sim.run(events=20 * sim.n if eq is None else eq)
    sim.reset_measurements()
    sim.run(events=args.events, time=args.time)
    obs = sim.observables_json()
    obs["init_seconds"] = t_init
    obs["init_method"] = sim.init_method
    obs = _clean(obs)
    if args.json:
        print(json.dumps(obs, allow_nan=False))
    else:
        for k in _SUMMARY:
            print(f"{k:>22s}  {obs[k]}")
    return 0


if __name__ == "__main__":  # pragma: no cover - convenience: python -m wetgran.md.cli
    parser = argparse.ArgumentParser(prog="wetgran")
    sub = parser.add_subparsers(dest="command", required=True)
    register(sub)
    ns = parser.parse_args()
    sys.exit(ns.func(ns))

"""``wetgran coexist``: a slab run of the driven wet discs and its coexistence state."""
from __future__ import annotations

import csv
import math
import sys

from ..tolerances import MD_N_STEPS
from .cli import print_result

#: keys printed (in this order) without --json, and always present in the JSON
KEYS = ("phi_gas", "phi_gas_err", "phi_dense", "phi_dense_err", "temperature_gas", "temperature_dense",
        "pressure_normal", "pressure_normal_err", "pressure_normal_gas", "pressure_normal_dense", "balanced",
        "psi6_dense", "interface_width", "n", "aspect", "bridge", "n_steps", "separated")


def register(subparsers):
    p = subparsers.add_parser(
        "coexist", help="slab run: coexisting gas and dense phase of the driven wet discs",
        description="Start a dense lattice slab in contact with a dilute gas in an elongated periodic box, "
                    "run it under the Andersen thermostat and measure, in the slab's centre-of-mass frame, "
                    "the packing-fraction profile and its plateaus, each phase's temperature, the normal and "
                    "tangential pressure and the dense phase's hexatic order. The state's temperature is the "
                    "gas's T_x = m<v_x^2> (T_sum = <m v.v> is reported too). Units: d = 1, E_cb = 1, m = 1.")
    p.add_argument("--temperature", type=float, required=True, help="thermostat target T_x = m<v_x^2> [E_cb]")
    p.add_argument("--s-crit", dest="s_crit", type=float, default=0.07, help="rupture length [d] in (0, 0.2] (default 0.07)")
    p.add_argument("--n", type=int, default=4096, help="number of discs (>= 256, default 4096)")
    p.add_argument("--aspect", type=float, default=4.0, help="box aspect Lx/Ly in [2, 6] (default 4)")
    p.add_argument("--phi", type=float, default=0.4, help="mean packing fraction of the box (default 0.4)")
    p.add_argument("--time", type=float, default=200.0, help="measured simulated time (default 200)")
    p.add_argument("--equilibrate", type=float, default=None, help="simulated time run first (default time/4)")
    p.add_argument("--equilibrate-max", dest="equilibrate_max", type=float, default=None,
                   help="equilibrate (at least --equilibrate) until the normal pressure is uniform across the "
                        "slab (mechanical balance), at most this simulated time")
    p.add_argument("--blocks", type=int, default=8, help="blocks for the error bars (default 8)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--bridge", choices=("constant-force", "square-well"), default=None,
                   help="bridge model (default constant-force, the paper's model)")
    p.add_argument("--n-steps", dest="n_steps", type=int, default=None,
                   help=f"constant-force staircase steps (default {MD_N_STEPS})")
    p.add_argument("--thermostat-rate", dest="thermostat_rate", type=float, default=1.0,
                   help="Andersen kicks per particle per unit time (default 1)")
    p.add_argument("--profile-out", dest="profile_out", default=None, help="CSV of the profile phi(x), T_x(x)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=main)
    return p


def main(args) -> int:
    from .coexist import equilibrate_balanced, is_balanced, measure, slab_simulation

    try:
        if not (math.isfinite(args.time) and args.time > 0):
            raise ValueError(f"time must be in (0, inf), got {args.time}")
        sim = slab_simulation(n=args.n, temperature=args.temperature, s_crit=args.s_crit, aspect=args.aspect,
                              phi=args.phi, seed=args.seed, bridge=args.bridge, n_steps=args.n_steps,
                              thermostat_rate=args.thermostat_rate)
        eq = args.equilibrate
        extra = {}
        if args.equilibrate_max is not None:
            if not (math.isfinite(args.equilibrate_max) and args.equilibrate_max > 0):
                raise ValueError(f"equilibrate_max must be in (0, inf), got {args.equilibrate_max}")
            t_eq, ok, _ = equilibrate_balanced(sim, min_time=eq or 0.0, max_time=args.equilibrate_max)
            extra = {"time_equilibrate": t_eq, "balanced_before": ok}
            eq = 0.0
        res = measure(sim, time=args.time, equilibrate=eq, blocks=args.blocks)
    except (ValueError, RuntimeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2)
    d = {**res.to_dict(), "balanced": is_balanced(res), **extra}
    if args.profile_out:
        with open(args.profile_out, "w", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(["x", "phi", "phi_err", "temperature_x", "pressure_xx", "pressure_yy"])
            for row in zip(res.profile_x, res.profile_phi, res.profile_phi_err, res.profile_tx, res.profile_pxx,
                           res.profile_pyy):
                w.writerow([f"{v:.6g}" for v in row])
    print_result(d, KEYS, args.json)
    return 0

"""Command line interface: ``python -m wetgran {state,critical,isotherm,spinodal,binodal,critical-line,reproduce,md}``.

The JSON outputs are a contract read by other tools (see README).  Bad input exits with
code 2 and a one-line message naming the parameter and its valid range; NaN is never
printed (null instead).
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys

import numpy as np

from .constants import PHI_J, S_CRIT_MAX
from .domain import CONVENTIONS

STATE_KEYS = ["phi", "temperature", "s_crit", "convention", "g_c", "K_sites", "K", "K_frozen", "g_c_wet",
              "n_free", "n_frozen", "pressure", "pressure_dry"]


class CliError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # exit code 2 with a one-line message
        self.exit(2, f"error: {message}\n")


def _clean(x):
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


def _dump(obj):
    return json.dumps(_clean(obj), allow_nan=False, indent=2)


def _common(p, phi=False, temperature=False, s_crit=True):
    if phi:
        p.add_argument("--phi", type=float, required=True, help=f"packing fraction in (phi_min(s_crit), {PHI_J:.4f})")
    if temperature:
        p.add_argument("--temperature", "-T", type=float, required=True, help="granular temperature [E_cb], > 0")
    if s_crit:
        p.add_argument("--s-crit", type=float, default=0.07, help=f"rupture length [d] in (0, {S_CRIT_MAX:g}] (default 0.07)")
    p.add_argument("--convention", default="literal", help=f"temperature convention: {' or '.join(CONVENTIONS)} (default literal)")
    p.add_argument("--self-consistent", action="store_true", help="appendix extension: self-consistent K (SelfConsistentK)")


def _write_csv(args, header, rows):
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow(["" if (isinstance(v, float) and not math.isfinite(v)) else (f"{v:.12g}" if isinstance(v, float) else v) for v in r])
    text = buf.getvalue()
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text)
        print(f"wrote {len(rows)} rows to {args.out}", file=sys.stderr)
    else:
        sys.stdout.write(text)


def cmd_state(args):
    from .eos import state

    st = state(args.phi, args.temperature, args.s_crit, args.convention, args.self_consistent)
    d = st.to_dict()
    out = {k: d[k] for k in STATE_KEYS}
    out["self_consistent"] = bool(args.self_consistent)
    if args.json:
        print(_dump(out))
    else:
        units = dict(phi="-", temperature="E_cb", s_crit="d", g_c="-", K_sites="-", K="-", K_frozen="-", g_c_wet="-",
                     n_free="1/d^2", n_frozen="1/d^2", pressure="E_cb/d^2", pressure_dry="E_cb/d^2", convention="")
        for k in STATE_KEYS:
            v = out[k]
            print(f"{k:>13} = {v:.8g} [{units[k]}]" if isinstance(v, float) else f"{k:>13} = {v}")


def cmd_critical(args):
    from .phase import critical_point

    cp = critical_point(args.s_crit, args.convention, args.self_consistent)
    out = {"s_crit": cp.s_crit, "convention": cp.convention, "found": cp.found, "T_c": cp.T_c, "phi_c": cp.phi_c,
           "P_c": cp.P_c}
    if args.json:
        print(_dump(out))
    elif cp.found:
        print(f"critical point at s_crit = {cp.s_crit:g} ({cp.convention}{', self-consistent' if args.self_consistent else ''}): "
              f"T_c = {cp.T_c:.6f} E_cb, phi_c = {cp.phi_c:.6f}, P_c = {cp.P_c:.6g} E_cb/d^2")
    else:
        print(f"no critical point at s_crit = {cp.s_crit:g} ({cp.convention}): {cp.note}")


def cmd_isotherm(args):
    from .eos import state
    from .limits import phi_valid_range

    a, b = phi_valid_range(args.s_crit)
    lo = args.phi_min if args.phi_min is not None else a + 1e-4
    hi = args.phi_max if args.phi_max is not None else min(b, PHI_J - 1e-3)
    if not (a <= lo < hi <= b):
        raise CliError(f"--phi-min/--phi-max must satisfy {a:.6f} <= phi_min < phi_max <= {b:.6f} "
                       f"(the theory's domain at s_crit = {args.s_crit:g})")
    if args.points < 2:
        raise CliError("--points must be >= 2")
    phi = np.linspace(lo, hi, args.points)
    st = state(phi, args.temperature, args.s_crit, args.convention, args.self_consistent)
    keys = ["phi", "pressure", "pressure_dry", "K", "K_sites", "K_frozen", "g_c", "g_c_wet", "n_free"]
    rows = [[float(getattr(st, k)[i]) for k in keys] for i in range(phi.size)]
    _write_csv(args, keys, rows)


def cmd_spinodal(args):
    from .phase import spinodal

    sp = spinodal(args.s_crit, args.convention, args.self_consistent, n_points=args.points)
    if not sp.exists:
        print(f"no unstable branch at s_crit = {args.s_crit:g} ({args.convention}): {sp.critical.note}", file=sys.stderr)
    rows = [[float(t), float(a), float(b)] for t, a, b in zip(sp.temperature, sp.phi_low, sp.phi_high)]
    _write_csv(args, ["temperature", "phi_low", "phi_high"], rows)


def cmd_binodal(args):
    from .phase import binodal

    if args.points < 2:
        raise CliError("--points must be >= 2")
    b = binodal(args.s_crit, args.convention, args.self_consistent, n_points=args.points, t_min=args.t_min)
    if args.json:
        print(_dump(b.to_dict()))
        return
    print(f"# binodal at s_crit = {b.critical.s_crit:g} ({b.critical.convention}"
          f"{', self-consistent' if args.self_consistent else ''}) -- {b.label}")
    if not b.found:
        print(f"# found: false -- {b.note}")
        return
    print(f"# {b.note}")
    print("temperature,phi_gas,phi_dense,pressure_coex")
    for row in zip(b.temperature, b.phi_gas, b.phi_dense, b.pressure):
        print(",".join(f"{float(v):.10g}" for v in row))


def cmd_critical_line(args):
    from .phase import critical_line

    if args.points < 1:
        raise CliError("--points must be >= 1")
    if not (0 < args.s_min < args.s_max <= S_CRIT_MAX) and args.points > 1:
        raise CliError(f"--s-min/--s-max must satisfy 0 < s_min < s_max <= {S_CRIT_MAX:g}")
    s = np.linspace(args.s_min, args.s_max, args.points)
    rows = []
    for cp in critical_line(s, args.convention, args.self_consistent):
        rows.append([cp.s_crit, int(cp.found), cp.T_c if cp.found else float("nan"), cp.phi_c if cp.found else float("nan"),
                     cp.P_c if cp.found else float("nan"), cp.s_bar if cp.found else float("nan")])
    _write_csv(args, ["s_crit", "found", "T_c", "phi_c", "P_c", "s_bar"], rows)


def shipped_results():
    """The simulation tables shipped with a checkout (validation/results next to the package),
    or None where absent (an installed package)."""
    from pathlib import Path

    folder = Path(__file__).resolve().parents[1] / "validation" / "results"
    return folder if folder.is_dir() else None


def cmd_reproduce(args):
    from .reproduce import format_table, reproduce

    sims = args.simulations if args.simulations is not None else shipped_results()
    rows = reproduce(None if sims in ("", "none") else sims)
    print(_dump(rows) if args.json else format_table(rows))


def build_parser():
    p = _Parser(prog="python -m wetgran", description="Equation of state of driven wet granular matter (2D), "
                "Fingerle & Herminghaus, PRE 77, 011306 (2008). Units: d = 1, E_cb = 1.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    s = sub.add_parser("state", help="every quantity of the theory at (phi, T, s_crit)")
    _common(s, phi=True, temperature=True)
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_state)
    c = sub.add_parser("critical", help="critical point (T_c, phi_c, P_c) at s_crit")
    _common(c)
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_critical)
    i = sub.add_parser("isotherm", help="CSV of P(phi) and K(phi) at fixed T")
    _common(i, temperature=True)
    i.add_argument("--phi-min", type=float, default=None)
    i.add_argument("--phi-max", type=float, default=None)
    i.add_argument("--points", type=int, default=200)
    i.add_argument("--out", default=None, help="CSV file (default: stdout)")
    i.set_defaults(func=cmd_isotherm)
    sp = sub.add_parser("spinodal", help="CSV of both spinodal branches")
    _common(sp)
    sp.add_argument("--points", type=int, default=40)
    sp.add_argument("--out", default=None)
    sp.set_defaults(func=cmd_spinodal)
    b = sub.add_parser("binodal", help="equal-area (Maxwell) construction on P(v): the equilibrium analogue of "
                       "the binodal (the system is driven)")
    _common(b)
    b.add_argument("--points", type=int, default=40, help="temperatures from --t-min to T_c (>= 2, default 40)")
    b.add_argument("--t-min", type=float, default=None, help="lowest temperature [E_cb], > 0 and < T_c (default 0.01)")
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=cmd_binodal)
    cl = sub.add_parser("critical-line", help="CSV of T_c, phi_c against s_crit")
    _common(cl, s_crit=False)
    cl.add_argument("--s-min", type=float, default=0.005)
    cl.add_argument("--s-max", type=float, default=0.15)
    cl.add_argument("--points", type=int, default=30)
    cl.add_argument("--out", default=None)
    cl.set_defaults(func=cmd_critical_line)
    r = sub.add_parser("reproduce", help="table of the paper's numeric claims against this implementation")
    r.add_argument("--json", action="store_true")
    r.add_argument("--simulations", default=None, metavar="PATH",
                   help="folder of the validation studies' summary tables (or the study-2 table itself) that the claims "
                        "about simulations are checked against (default: the checkout's validation/results, when "
                        "present; 'none': leave them unchecked)")
    r.set_defaults(func=cmd_reproduce)
    for mod in ("md.cli", "md.coexist_cli", "sweep.cli"):  # subcommands contributed by sub-packages
        try:
            register = __import__(f"wetgran.{mod}", fromlist=["register"]).register
        except ImportError as exc:
            if exc.name not in (f"wetgran.{mod.split('.')[0]}", f"wetgran.{mod}"):
                raise
            continue
        register(sub)
    return p


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if hasattr(args, "convention") and args.convention not in CONVENTIONS:
        print(f"error: convention must be one of {', '.join(CONVENTIONS)}; got {args.convention!r}", file=sys.stderr)
        return 2
    try:
        rv = args.func(args)
    except (ValueError, CliError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return int(rv or 0)

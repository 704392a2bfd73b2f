"""``python -m wetgran sweep``: a grid of MD runs on dask.distributed, resumable CSV or Parquet output.

List syntax for grid options: ``0.1,0.2,0.4`` (values), ``0.1:0.5:5`` (start:stop:count,
inclusive linspace); ``--seeds`` also takes ``0-3`` (inclusive range); ``--n-seeds 4`` = 0..3.

Exit status: 0 every point ok; 1 some points failed (their rows say why; a rerun retries them);
2 bad input, found before any run (a grid, an ``--out`` that cannot be written, an unreachable
scheduler); 3 the sweep stopped part-way (the scheduler lost, ``--out`` no longer writable):
the rows written are kept and the same command finishes the sweep.  Errors are one line on stderr.
"""
from __future__ import annotations

import contextlib
import logging
import sys

import numpy as np

from .engine import GridError, SweepAborted, expand_grid, run_sweep

_AXES = [("phi", "phi", "packing fraction(s) in (0, 0.89]", True),
         ("temperature", "temperature", "thermostat target temperature(s) m<v_x^2> [E_cb]", True),
         ("s_crit", "s-crit", "rupture length(s) [d] in (0, 0.2] (default 0.07)", False),
         ("n", "n", "number(s) of discs (default 256)", False),
         ("thermostat_rate", "thermostat-rate", "Andersen kicks per particle per unit time (default 1)", False),
         ("delta", "delta", "polydispersity(ies) in [0, 0.2) (default 0.06)", False)]


def parse_list(text: str, name: str, integer: bool = False) -> list:
    """Parse ``a,b,c`` or ``start:stop:count``; raises GridError with the option name."""
    text = str(text).strip()
    if not text:
        raise GridError(f"--{name} is empty")
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise GridError(f"--{name}: range must be start:stop:count, got {text!r}")
            a, b, c = float(parts[0]), float(parts[1]), parts[2]
            if not c.strip().isdigit() or int(c) < 1:
                raise GridError(f"--{name}: count in start:stop:count must be an integer >= 1, got {c!r}")
            vals = [float(x) for x in np.linspace(a, b, int(c))]
            vals = [round(v, 12) for v in vals]
        else:
            vals = [float(x) for x in text.split(",") if x.strip() != ""]
    except ValueError:
        raise GridError(f"--{name} must be a comma list or start:stop:count of numbers, got {text!r}") from None
    if not vals:
        raise GridError(f"--{name} is empty")
    if integer:
        if any(v != int(v) for v in vals):
            raise GridError(f"--{name} must be integers, got {text!r}")
        vals = [int(v) for v in vals]
    return vals


def parse_seeds(text: str) -> list[int]:
    """``0,1,5`` (list), ``0-3`` (inclusive range) or ``0:9:10``."""
    text = str(text).strip()
    if "-" in text[1:] and "," not in text and ":" not in text:
        a, b = text.split("-", 1)
        try:
            a, b = int(a), int(b)
        except ValueError:
            raise GridError(f"--seeds range must be A-B of integers, got {text!r}") from None
        if a < 0 or b < a:
            raise GridError(f"--seeds range A-B needs 0 <= A <= B, got {text!r}")
        return list(range(a, b + 1))
    return parse_list(text, "seeds", integer=True)


def build_points(args) -> list[dict]:
    grid = {}
    for dest, opt, _, _ in _AXES:
        v = getattr(args, dest)
        if v is not None:
            grid[dest] = parse_list(v, opt, integer=(dest == "n"))
    if args.n_seeds is not None:
        if args.n_seeds < 1:
            raise GridError(f"--n-seeds must be >= 1, got {args.n_seeds}")
        grid["seed"] = list(range(args.n_seeds))
    else:
        grid["seed"] = parse_seeds(args.seeds)
    fixed = {"events": args.events, "blocks": args.blocks, "equilibrate": args.equilibrate,
             "dry": bool(args.dry), "free_cooling": bool(args.free_cooling)}
    if not args.dry:
        if args.bridge is not None:
            fixed["bridge"] = args.bridge
        if args.n_steps is not None:
            fixed["n_steps"] = args.n_steps
    if args.dry and args.s_crit is not None:
        raise GridError("--s-crit has no meaning with --dry")
    if args.dry and args.free_cooling:
        fixed["thermostat_rate"] = 0.0
        grid.pop("thermostat_rate", None)
    return expand_grid(grid, fixed, task="md")


class _OnlyCritical(logging.Filter):
    def filter(self, record):
        return record.levelno >= logging.CRITICAL


@contextlib.contextmanager
def _quiet_dask():
    """dask's own log lines (a lost scheduler: reconnect attempts, tracebacks) kept off stderr
    while the sweep runs; the command reports a failure in one line of its own."""
    names = ("distributed", "tornado", "asyncio")
    f = _OnlyCritical()
    touched = []
    for log in [logging.getLogger(n) for n in names] + [logging.getLogger()]:
        for h in log.handlers:
            h.addFilter(f)
            touched.append(h)
    try:
        yield
    finally:
        for h in touched:
            h.removeFilter(f)


def cmd_sweep(args) -> int:
    try:
        points = build_points(args)
        if args.list:
            import json
            for p in points:
                print(json.dumps(p))
            print(f"{len(points)} points", file=sys.stderr)
            return 0
        if args.workers < 1:
            raise GridError("--workers must be >= 1")
        import distributed  # noqa: F401 - its log handlers exist before they are quietened
        with _quiet_dask():
            res = run_sweep(points, args.out, "md", scheduler=args.scheduler, n_workers=args.workers,
                            threads_per_worker=args.threads_per_worker, resume=not args.no_resume,
                            progress=not args.no_progress, connect_timeout=args.connect_timeout)
    except SweepAborted as exc:   # after some runs: their rows are kept, a rerun finishes the sweep
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except (GridError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (OSError, TimeoutError) as exc:  # e.g. scheduler unreachable
        msg = " ".join(str(exc).split()) or type(exc).__name__
        print(f"error: cannot use the scheduler {args.scheduler}: {msg}" if args.scheduler else f"error: {msg}",
              file=sys.stderr)
        return 2
    print(f"sweep: {res.ok} finished, {res.skipped} skipped (already in {res.path}), {res.failed} failed, "
          f"{res.wall_time:.1f} s on {res.n_workers} worker(s)", file=sys.stderr)
    for e in res.errors[:5]:
        print(f"  failed {e}", file=sys.stderr)
    return 1 if res.failed else 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "sweep", help="grid of MD runs on dask.distributed (resumable CSV or Parquet, one row per run)",
        description="Run a grid of MD simulations (phi x temperature x s_crit x n x thermostat_rate x delta x seeds) "
                    "on dask.distributed: a LocalCluster by default, --scheduler ADDRESS for an existing cluster. "
                    "Rows are written to --out as runs finish; finished points are skipped on restart. "
                    "Grids beyond this machine (memory of N x workers, a run longer than a day, a sweep longer "
                    "than a week) are refused at once (wetgran.md.limits). "
                    "Lists: a,b,c or start:stop:count.")
    for dest, opt, hlp, req in _AXES:
        p.add_argument(f"--{opt}", dest=dest, default=None, required=req, help=hlp)
    p.add_argument("--seeds", default="0", help="seeds: a list 0,1,5 or a range A-B (default 0)")
    p.add_argument("--n-seeds", type=int, default=None, help="seeds 0..N-1 (instead of --seeds)")
    p.add_argument("--events", type=int, default=200_000, help="measured events per run (default 200000)")
    p.add_argument("--blocks", type=int, default=10, help="measurement blocks for the error bars (default 10)")
    p.add_argument("--equilibrate", type=int, default=50_000, help="events discarded before measuring (default 50000)")
    p.add_argument("--bridge", choices=("constant-force", "square-well"), default=None,
                   help="bridge model (default constant-force, the paper's model; square-well is a different model)")
    p.add_argument("--n-steps", type=int, default=None,
                   help="steps of the constant-force staircase (default: the converged wetgran.tolerances.MD_N_STEPS)")
    p.add_argument("--dry", action="store_true", help="dry hard discs (no bridges)")
    p.add_argument("--free-cooling", action="store_true", help="no thermostat (NVE when --dry)")
    p.add_argument("--out", default="sweep.csv",
                   help="results file, resumed: Parquet when the name ends in .parquet, CSV (appended) otherwise "
                        "(default sweep.csv)")
    p.add_argument("--scheduler", default=None, help="address of an existing dask scheduler (default: LocalCluster)")
    p.add_argument("--connect-timeout", type=float, default=10.0, help="seconds to reach --scheduler (default 10)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("--threads-per-worker", type=int, default=1)
    p.add_argument("--no-resume", action="store_true", help="start the results file afresh")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--list", action="store_true", help="print the grid points (JSON lines) and exit")
    p.set_defaults(func=cmd_sweep)

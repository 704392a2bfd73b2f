"""Run every validation study (resumable) and write the summary tables and the cost table.

    python -m validation.run_all            # full studies (about an hour on 2 cores)
    python -m validation.run_all --tiny     # seconds: a smoke test of the whole pipeline
    python -m validation.run_all s1 s4      # only some studies

Raw sweep rows go to validation/results/raw/<study>.csv, summaries to
validation/results/<study>.csv, the cost table to validation/results/cost.csv; then
``python -m validation.plots`` draws docs/img/val-*.png.
"""
from __future__ import annotations

import argparse
import sys

from . import common
from .cost import write_cost
from .studies import STUDIES


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m validation.run_all")
    ap.add_argument("studies", nargs="*", help=f"subset of {', '.join(STUDIES)} (default all)")
    ap.add_argument("--tiny", action="store_true", help="tiny versions (smoke test)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--analyze", action="store_true", help="only rewrite the summary tables from the raw rows")
    ap.add_argument("--root", default=None, help="results folder (default validation/results)")
    args = ap.parse_args(argv)
    size = "tiny" if args.tiny else "full"
    for k in args.studies or STUDIES:
        if k not in STUDIES:
            print(f"error: unknown study {k!r}; choose from {', '.join(STUDIES)}", file=sys.stderr)
            return 2
        st = STUDIES[k]
        if args.analyze:
            raw = common.paths(st.NAME, size, args.root)[0]
            if raw.exists():
                common.reanalyze(st, size, args.root)
            continue
        res, table = common.run(st, size, root=args.root, n_workers=args.workers)
        print(f"{st.NAME}: {res.ok} ran, {res.skipped} skipped, {res.failed} failed", file=sys.stderr, flush=True)
        for e in res.errors[:3]:
            print("  ", e, file=sys.stderr)
    write_cost(size, root=args.root)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Cost of the in-kernel near-contact pair histogram against the plain event loop, and
against the snapshot (KD-tree) g(s) it replaces; not a test, prints a table.

    .venv/bin/python benchmarks/bench_pairhist.py [--quick] [--json out.json]

For each system the same trajectory (same seed, after the same equilibration) is run for a
fixed simulated time with the histogram off and on (the trajectories are bitwise identical,
tests/test_md_pairhist.py), in CPU seconds (process_time, so a loaded machine does not
distort the ratio much; still, repeat on a quiet machine for absolute numbers).  The
snapshot column is the cost of one ``Simulation.g_of_s`` sample (KD-tree over all pairs)
per unit simulated time at the spacing dt = 0.3 of the old study 2.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from wetgran.md import Simulation  # noqa: E402

SYSTEMS = [  # (label, kwargs, simulated time)
    ("dry phi=0.097 N=2048 (study 2)", dict(n=2048, phi=0.097, dry=True, delta=0.0, free_cooling=True), 300.0),
    ("dry phi=0.3 N=1024", dict(n=1024, phi=0.3, dry=True, delta=0.0, free_cooling=True), 60.0),
    ("dry phi=0.6 N=1024", dict(n=1024, phi=0.6, dry=True, delta=0.0, free_cooling=True), 10.0),
    ("wet phi=0.5 T=0.3 N=1024 (driven)", dict(n=1024, phi=0.5, temperature=0.3, s_crit=0.07), 20.0),
]


def cpu_run(sim, t):
    c = time.process_time()
    ev = sim.run(time=t)
    return ev, time.process_time() - c


def measure(kw, t, bins=60, s_max=0.3, seed=1, repeats=2):
    out = {}
    best_off = best_on = float("inf")
    for _ in range(repeats):
        a = Simulation(seed=seed, **kw)
        a.run(events=50 * a.n)
        b = Simulation(seed=seed, **kw)
        b.run(events=50 * b.n)
        b.start_pair_histogram(s_max, bins)
        ev, c_off = cpu_run(a, t)
        ev2, c_on = cpu_run(b, t)
        assert ev == ev2
        best_off, best_on = min(best_off, c_off), min(best_on, c_on)
    h = b.pair_histogram()
    c = time.process_time()
    k = 5
    for _ in range(k):
        a._near_pairs(s_max)
    snap = (time.process_time() - c) / k
    out.update(events=ev, events_per_particle_time=ev / (a.n * t), rate_off=ev / best_off, rate_on=ev / best_on,
               ratio=best_on / best_off, segments_per_event=h["segments"] / ev,
               snapshot_cpu_per_time=snap / 0.3, loop_cpu_per_time=best_off / t)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    w = Simulation(n=64, phi=0.3, dry=True, free_cooling=True, seed=0)
    w.start_pair_histogram(0.2, 4)
    w.run(time=1.0)
    rows = []
    systems = SYSTEMS[:1] if args.quick else SYSTEMS
    for label, kw, t in systems:
        for bins in ((60,) if args.quick else (30, 60, 120)):
            m = measure(kw, t if not args.quick else t / 3, bins=bins)
            rows.append(dict(system=label, bins=bins, **m))
    print("| system | bins (s_max 0.3) | events/(N t) | plain loop [Mev/s] | with histogram [Mev/s] | cost ratio | "
          "pair flights/event | snapshot KD-tree every 0.3 / loop |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['system']} | {r['bins']} | {r['events_per_particle_time']:.2f} | {r['rate_off'] / 1e6:.2f} | "
              f"{r['rate_on'] / 1e6:.2f} | {r['ratio']:.2f} | {r['segments_per_event']:.2f} | "
              f"{r['snapshot_cpu_per_time'] / r['loop_cpu_per_time']:.2f} |")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Events per CPU second against the cell lists' hysteresis margin (not a test).

    .venv/bin/python benchmarks/cell_margin.py [--n 4096] [--rounds 6] [--events 1500000]

For each workload of ``bench_md.py`` (dry discs at phi = 0.5, T = 0.5; constant-force
bridges with the default n_steps at phi = 0.75, T_x = 0.2; s_crit = 0.07, polydispersity 0.06,
Andersen rate 1, seed 1), one simulation per margin is built from the same seed and warmed up
by 30 events per disc; the margins' windows of ``--events`` events then alternate (order
reversed every other round), so that the machine's drifts hit all of them alike.  Prints per
margin the cell width, the median physical events per CPU second (JIT compile and set-up
excluded), its median ratio to margin 0 in the same round, and the share of cell crossings
among all events.  The margin changes no physics (tests/test_md_margin.py).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from wetgran.md import Simulation  # noqa: E402
from wetgran.md import _kernels as K  # noqa: E402

WORKLOADS = {"dry": dict(phi=0.5, temperature=0.5, dry=True),
             "constant force": dict(phi=0.75, temperature=0.2, dry=False)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=4096)
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--events", type=int, default=1_500_000)
    ap.add_argument("--margins", default="0,0.05,0.1,0.15,0.2")
    ap.add_argument("--workloads", default="dry,constant force")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    margins = [float(m) for m in a.margins.split(",")]
    if margins[0] != 0.0:
        margins.insert(0, 0.0)
    out = {"n": a.n, "events": a.events, "rounds": a.rounds, "workloads": {}}
    for wl in a.workloads.split(","):
        sims = {}
        for m in margins:
            sim = Simulation(n=a.n, s_crit=0.07, delta=0.06, thermostat_rate=1.0, seed=1, cell_margin=m,
                             **WORKLOADS[wl])
            sim.run(events=30 * a.n)
            sims[m] = sim
        rate = {m: [] for m in margins}
        share = {m: [] for m in margins}
        for r in range(a.rounds):
            for m in (margins if r % 2 == 0 else margins[::-1]):
                sim = sims[m]
                sim.reset_measurements()
                t0 = time.process_time()
                sim.run(events=a.events)
                dt = time.process_time() - t0
                o = sim.observables()
                rate[m].append(o["events_physical"] / dt)
                share[m].append(o["cell_crossings"] / max(1, o["events_physical"] + o["cell_crossings"]))
        print(f"\n{wl}, N = {a.n}, {a.rounds} rounds of {a.events} events per margin")
        print("| margin [d] | cell width [d] | physical events/CPU-s | ratio to margin 0 (quartiles) | cell crossings |")
        print("|---:|---:|---:|---:|---:|")
        res = {}
        for m in margins:
            ratios = sorted(x / y for x, y in zip(rate[m], rate[0.0]))
            q = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else [ratios[0]] * 3
            w = float(sims[m]._st.fpar[K.F_WX])
            print(f"| {m} | {w:.3f} | {statistics.median(rate[m]):.3g} | {statistics.median(ratios):.3f} "
                  f"({q[0]:.2f}-{q[2]:.2f}) | {statistics.median(share[m]):.1%} |", flush=True)
            res[str(m)] = {"cell_width": w, "rates": rate[m], "ratio_median": statistics.median(ratios),
                           "crossing_share": statistics.median(share[m])}
        out["workloads"][wl] = res
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()

"""Storage in spatial order during the run (wetgran.md.order): speed against the renumbering
interval, from a state whose storage order has fully decayed (not a test).

    .venv/bin/python benchmarks/resort.py [--n 4096,65536] [--every 0,5,20,80] [--windows 4]

Each workload (``bench_md.WORKLOADS``: dry phi 0.5 T 0.5, constant force phi 0.75 T 0.2) is set up,
warmed by 30 events per disc, and its discs renumbered by a random permutation: the user order of a
state that has diffused for long (a run of thousands of time units).  Every window then runs
``max(2e6, 40 N)`` events from that state with the renumbering interval ``every`` events per disc
(0: the event loop straight on the user order, as below ``MD_RESORT_MIN_N``), in one call or, with
``--call E``, in calls of E events per disc (each renumbering and restoring, as ``Simulation.run``
does: the charge of short calls), the variants in alternating windows so that the machine's load
affects all alike.  Printed: physical events (all
but cell crossings) per CPU second, median over windows, and the median of the per-round ratios
to ``every = 0``; ``--fresh`` adds the un-shuffled (Morton-ordered) state without renumbering.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from benchmarks.bench_md import WORKLOADS, warm_up  # noqa: E402
from wetgran.md import Simulation  # noqa: E402
from wetgran.md import _kernels as K  # noqa: E402
from wetgran.md import order  # noqa: E402


def state(n, model, seed=1, shuffle=True):
    kw, phi, T = next((k, p, t) for name, k, p, t in WORKLOADS if name == model)
    sim = Simulation(n=n, phi=phi, temperature=T, s_crit=0.07, seed=seed, **kw)
    sim.run(events=30 * n)
    if shuffle:
        order.permute(sim._st, np.random.default_rng(seed).permutation(n))
    return sim


def window(sim, events, every, call=None):
    """One window of ``events`` events: in one call, or in calls of ``call`` events per disc
    (each renumbering and restoring when ``every`` > 0, as ``Simulation.run`` does)."""
    st = sim._st
    n = sim.n
    per_call = events if call is None else max(1, int(call * n))
    c = st.cnt.copy()
    c0 = time.process_time()
    done = 0
    while done < events:
        m = min(per_call, events - done)
        if every == 0:
            K.run_kernel(*st.args(), m, np.inf)
        else:
            order.run_in_spatial_order(st, np.zeros(K.PH_HDR), m, np.inf, every=every)
        done += m
    cpu = time.process_time() - c0
    d = st.cnt - c
    return (d[K.C_EVENTS] - d[K.C_CELL]) / cpu, d[K.C_CELL] / max(d[K.C_EVENTS], 1)


def measure(n, model, everies, windows, fresh=False, call=None):
    shuffled = state(n, model)
    variants = [(f"every {e:g}", e) for e in everies]
    events = max(2_000_000, 40 * n)
    rates = {k: [] for k, _ in variants}
    fresh_sim = state(n, model, shuffle=False) if fresh else None
    if fresh:
        rates["fresh, no renumbering"] = []
    for _ in range(windows):
        for k, e in variants:
            # every window starts from the same decayed order: a new copy of the shuffled state
            rates[k].append(window(Simulation.from_state(shuffled.state()), events, e, call)[0])
        if fresh:
            rates["fresh, no renumbering"].append(window(fresh_sim, events, 0, call)[0])
    base = rates.get("every 0")
    out = {"n": n, "model": model, "events_per_window": events, "windows": windows,
           "events_per_disc_per_call": call, "variants": {}}
    for k, r in rates.items():
        row = {"physical_per_cpu_s": statistics.median(r)}
        if base:
            row["ratio_to_every_0"] = statistics.median(x / b for x, b in zip(r, base))
        out["variants"][k] = row
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", default="4096,65536")
    ap.add_argument("--models", default="dry,constant force")
    ap.add_argument("--every", default="0,5,20,80")
    ap.add_argument("--windows", type=int, default=4)
    ap.add_argument("--fresh", action="store_true")
    ap.add_argument("--call", type=float, default=None,
                    help="events per disc per call (default: the whole window in one call)")
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    warm_up()
    w = Simulation(n=64, phi=0.4, temperature=0.5, seed=0)
    order.run_in_spatial_order(w._st, np.zeros(K.PH_HDR), 1000, np.inf, every=1.0)   # compile
    res = {"load_avg_start": os.getloadavg(), "results": []}
    for n in (int(x) for x in a.n.split(",")):
        for model in a.models.split(","):
            r = measure(n, model, [float(x) for x in a.every.split(",")], a.windows, a.fresh, a.call)
            res["results"].append(r)
            for k, v in r["variants"].items():
                ratio = v.get("ratio_to_every_0")
                print(f"N {n:6d} {model:15s} call {a.call} {k:24s} {v['physical_per_cpu_s']:.3e}"
                      + (f"  x{ratio:.3f}" if ratio is not None else ""), flush=True)
    res["load_avg_end"] = os.getloadavg()
    print("load average start/end:", res["load_avg_start"], res["load_avg_end"])
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

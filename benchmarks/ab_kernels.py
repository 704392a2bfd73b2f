"""Interleaved A/B of two versions of the MD kernels in one process (not a test).

    git show HEAD~1:wetgran/md/_kernels.py > /tmp/k_base.py
    .venv/bin/python benchmarks/ab_kernels.py /tmp/k_base.py 4096:dry 4096:cf 65536:dry

The base file is loaded as a module of its own (``_kernels_base``, cached in /tmp/wg-ab); the
checkout's ``wetgran.md._kernels`` is the new one.  For each workload (dry: phi 0.5, T 0.5;
cf: constant force, default n_steps, phi 0.75, T 0.2; s_crit 0.07, seed 1) one state is made and
warmed up, each kernel gets its own copy with its own heap layout (``heap_build``: a sorted heap
is valid for any sift), and the two run alternating windows of max(1e6, 20 N) events, so that the
machine's load hits both alike.  Prints the best and the median physical events per CPU second.
REPS (environment) sets the number of windows per kernel (default 8); WARM_TIME a further
warm-up in time units (the wet states form their bridges over a few time units).  EXTRA (a
comma-separated list of further kernel files) adds variants to the same rotation.  Besides
the medians it prints the median and quartiles of the ratios of each window to the base
window next to it (the machine's speed drifts by 10-30 % over minutes; adjacent windows see
the same speed).
"""
from __future__ import annotations

import os
import shutil
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from wetgran.md import Simulation  # noqa: E402
from wetgran.md import _kernels as KN  # noqa: E402


def load_base(path, folder="/tmp/wg-ab", name="_kernels_base"):
    os.makedirs(folder, exist_ok=True)
    dst = os.path.join(folder, name + ".py")
    if not os.path.exists(dst) or open(dst).read() != open(path).read():
        shutil.copy(path, dst)
    if folder not in sys.path:
        sys.path.insert(0, folder)
    import importlib
    return importlib.import_module(name)


def warm_state(n, model):
    """A state of workload ``model`` ("dry": phi 0.5, T 0.5; "cf": constant force, default
    n_steps, phi 0.75, T 0.2; s_crit 0.07, seed 1) after 30 events per disc (and WARM_TIME)."""
    kw = dict(dry=True) if model == "dry" else dict(bridge="constant-force")
    phi, T = (0.5, 0.5) if model == "dry" else (0.75, 0.2)
    sim = Simulation(n=n, phi=phi, temperature=T, s_crit=0.07, seed=1, **kw)
    sim.run(events=30 * n)
    if float(os.environ.get("WARM_TIME", "0")) > 0:   # equilibrate further (bridges form)
        sim.run(time=float(os.environ["WARM_TIME"]))
    return sim._st


def alternate(runs, reps, events):
    """``runs``: name -> (kernel module, state).  Runs each for ``events`` events in
    alternating order, ``reps`` times; returns name -> physical events per CPU second."""
    names = list(runs)
    res = {name: [] for name in names}
    for rep in range(reps):
        k = rep % len(names)
        order = names[k:] + names[:k]          # each kernel in each place of the rotation
        for name in (order if rep % 2 == 0 else order[::-1]):
            K, s = runs[name]
            c0 = s.cnt.copy()
            t0 = time.process_time()
            K.run_kernel(*s.args(), events, np.inf)
            dt = time.process_time() - t0
            d = s.cnt - c0
            res[name].append((d[KN.C_EVENTS] - d[KN.C_CELL]) / dt)
    return res


def main(argv):
    KB = load_base(argv[0])
    kernels = [("base", KB), ("new", KN)]
    for x, path in enumerate(p for p in os.environ.get("EXTRA", "").split(",") if p):
        kernels.append((os.path.basename(path).rsplit(".", 1)[0], load_base(path, name=f"_kernels_x{x}")))
    reps = int(os.environ.get("REPS", "8"))
    for arg in argv[1:]:
        n, model = int(arg.split(":")[0]), arg.split(":")[1]
        st = warm_state(n, model)
        runs = {}
        for name, K in kernels:
            s = st.copy()
            K.heap_build(s.heap, s.hpos, s.etime)
            runs[name] = (K, s)
            w = st.copy()
            K.heap_build(w.heap, w.hpos, w.etime)
            K.run_kernel(*w.args(), 1000, np.inf)   # compile outside the timing
        K_bridges = 2 * st.cnt[KN.C_NBONDS] / n
        res = alternate(runs, reps, max(1_000_000, 20 * n))
        mb, mn = np.median(res["base"]), np.median(res["new"])
        print(f"{n} {model}: base {max(res['base']):.4g} new {max(res['new']):.4g} physical events/CPU-s (best); "
              f"medians {mb:.4g} / {mn:.4g}, ratio {mn / mb:.3f}; K {K_bridges:.2f} at the start; "
              f"load {os.getloadavg()[0]:.1f}", flush=True)
        for name in list(res)[1:]:
            r = np.array(res[name]) / np.array(res["base"])
            q1, q2, q3 = np.percentile(r, [25, 50, 75])
            print(f"    {name}: median {np.median(res[name]):.4g}, window/base-window ratio median {q2:.3f} "
                  f"(quartiles {q1:.3f}-{q3:.3f}, {len(r)} pairs)", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])

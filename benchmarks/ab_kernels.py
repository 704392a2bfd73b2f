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
warm-up in time units (the wet states form their bridges over a few time units).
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


def load_base(path, folder="/tmp/wg-ab"):
    os.makedirs(folder, exist_ok=True)
    dst = os.path.join(folder, "_kernels_base.py")
    if not os.path.exists(dst) or open(dst).read() != open(path).read():
        shutil.copy(path, dst)
    sys.path.insert(0, folder)
    import _kernels_base
    return _kernels_base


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
        for name in (names if rep % 2 == 0 else names[::-1]):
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
    reps = int(os.environ.get("REPS", "8"))
    for arg in argv[1:]:
        n, model = int(arg.split(":")[0]), arg.split(":")[1]
        st = warm_state(n, model)
        runs = {}
        for name, K in (("base", KB), ("new", KN)):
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


if __name__ == "__main__":
    main(sys.argv[1:])

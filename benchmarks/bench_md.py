"""Benchmarks of the event-driven MD engine (wetgran.md); not a test, prints tables.

    .venv/bin/python benchmarks/bench_md.py            # everything (a few minutes)
    .venv/bin/python benchmarks/bench_md.py --quick    # small sizes only
    .venv/bin/python benchmarks/bench_md.py --plot     # also write docs/img/md-*.png

1. Events per second against N for dry and wet (s_crit = 0.07, T = 0.5) systems at
   phi = 0.5, after warming up (JIT compile and equilibration excluded).
   ``profile``: the time per event split into prediction, queue (heap) and the rest;
   ``order`` (not in the default set): the rate after set-up and after 100 time units.
2. Frame cost: ``advance(1/30)`` (+ ``snapshot()``) for N = 500.
3. Accuracy against cost of the staircase (``n_steps``): the separation histogram of
   bridged pairs in a driven run against the constant-force Boltzmann factor
   exp(-E_cb s / (T s_crit)), and the cost per unit simulated time.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from wetgran.md import Simulation  # noqa: E402


def warm_up():
    s = Simulation(n=64, phi=0.4, temperature=0.5, seed=0)
    s.run(events=1000)
    s.advance(0.1)


#: the benchmark workloads: (name, Simulation keywords, phi, T)
WORKLOADS = (("dry", dict(dry=True), 0.5, 0.5),
             ("constant force", dict(bridge="constant-force"), 0.75, 0.2),
             ("square well", dict(bridge="square-well"), 0.5, 0.5))


def events_per_second(n, model="dry", events=None, seed=1, repeats=3):
    """Physical events (everything but cell crossings) per CPU second, best of ``repeats``
    windows after a warm-up of 30 events per disc (JIT compile and set-up excluded)."""
    kw, phi, T = next((k, p, t) for name, k, p, t in WORKLOADS if name == model)
    t0 = time.perf_counter()
    sim = Simulation(n=n, phi=phi, temperature=T, s_crit=0.07, seed=seed, **kw)
    t_init = time.perf_counter() - t0
    sim.run(events=30 * n)
    events = events or max(2_000_000, 40 * n)
    best = None
    for _ in range(repeats):   # best of `repeats`: the machine is shared
        sim.reset_measurements()
        t0 = time.perf_counter()
        c0 = time.process_time()
        sim.run(events=events)
        cpu = time.process_time() - c0
        wall = time.perf_counter() - t0
        if best is None or cpu < best[0]:
            best = (cpu, wall, sim.observables())
    cpu, wall, o = best
    return {
        "n": n, "model": model, "dry": model == "dry", "phi": phi, "T_target": T, "n_steps": sim.n_steps,
        "init_s": t_init, "events": o["events"], "events_physical": o["events_physical"],
        "wall_s": wall, "cpu_s": cpu,
        "physical_per_cpu_s": o["events_physical"] / cpu, "events_per_s": o["events"] / cpu,
        "events_per_wall_s": o["events"] / wall, "collisions_per_s": o["collisions"] / cpu,
        "cell_fraction": o["cell_crossings"] / o["events"],
        "stale_per_event": o["stale_events"] / o["events"], "events_per_time": o["events_per_time"],
        "K": o["bridges_per_particle"], "T": o["temperature"], "Z": o["compressibility"],
    }


_PROFILE_KERNELS = {}


def _profile_kernels():
    """Two benchmark-only loops (not part of the engine, so not cached): many predictions on a
    frozen state, and many heap updates with given keys."""
    if not _PROFILE_KERNELS:
        import numba

        from wetgran._jit import jit_options
        from wetgran.md import _kernels as K

        @numba.njit(**{k_: v for k_, v in jit_options(cache=False).items() if k_ != "nopython"})
        def predicts(order, reps, pos, vel, tloc, diam, cell, head, nxt, bpart, bstep, nb, ecount,
                     etime, etype, epart, estamp, fpar, ipar):
            s = 0.0
            for _ in range(reps):
                for i in order:
                    K.predict(i, 0.0, pos, vel, tloc, diam, cell, head, nxt, bpart, bstep, nb, ecount,
                              etime, etype, epart, estamp, fpar, ipar)
                    s += etime[i]
            return s

        @numba.njit(**{k_: v for k_, v in jit_options(cache=False).items() if k_ != "nopython"})
        def heap_updates(idx, keys, heap, hpos, etime, nh):
            hkey = np.empty(nh)
            for p in range(nh):
                hkey[p] = etime[heap[p]]
            for m in range(idx.shape[0]):
                K.heap_update_key(idx[m], keys[m], heap, hpos, hkey, nh)
            return hkey[0]

        _PROFILE_KERNELS.update(predicts=predicts, heap_updates=heap_updates)
    return _PROFILE_KERNELS


def profile_split(n, model, samples=2_000_000, seed=1):
    """Time per event split into prediction, queue (heap) and the rest (processing, event
    bookkeeping).  Prediction: ``predict`` of every particle in random order on the frozen
    state; queue: ``heap_update_key`` of random slots to times drawn uniformly below the 90th
    percentile of the scheduled times; each times the number per event of the event loop
    (2 per pair event, 1 per kick, cell crossing or stale entry; +1 heap update per kick).
    CPU time, JIT compile excluded."""
    from wetgran.md import _kernels as K
    k = _profile_kernels()
    kw, phi, T = next((k_, p, t) for name, k_, p, t in WORKLOADS if name == model)
    sim = Simulation(n=n, phi=phi, temperature=T, s_crit=0.07, seed=seed, **kw)
    sim.run(events=30 * n)
    st = sim._st
    rng = np.random.default_rng(0)
    order = rng.permutation(n)
    ev_arrays = (st.etime.copy(), st.etype.copy(), st.epart.copy(), st.estamp.copy())
    a = (st.pos, st.vel, st.tloc, st.diam, st.cell, st.head, st.nxt, st.bpart, st.bstep, st.nb,
         st.ecount) + ev_arrays + (st.fpar, st.ipar)
    k["predicts"](order[:4], 1, *a)
    reps = max(1, samples // n)
    c0 = time.process_time()
    k["predicts"](order, reps, *a)
    t_pred = (time.process_time() - c0) / (reps * n)
    idx = rng.integers(0, n, samples)
    finite = st.etime[np.isfinite(st.etime)]
    keys = rng.uniform(0.0, np.percentile(finite, 90), samples)
    k["heap_updates"](idx[:4], keys[:4], st.heap.copy(), st.hpos.copy(), st.etime, n + 1)
    c0 = time.process_time()
    k["heap_updates"](idx, keys, st.heap.copy(), st.hpos.copy(), st.etime, n + 1)
    t_heap = (time.process_time() - c0) / samples
    sim.reset_measurements()
    c0 = time.process_time()
    sim.run(events=samples)
    t_ev = (time.process_time() - c0) / samples
    c = st.cnt
    pair = int(c[K.C_COLL] + c[K.C_IN] + c[K.C_OUT] + c[K.C_REFL] + c[K.C_RUPT])
    ev = int(c[K.C_EVENTS])
    n_pred = (2 * pair + c[K.C_THERMO] + c[K.C_CELL] + c[K.C_STALE]) / ev
    n_heap = n_pred + c[K.C_THERMO] / ev
    return {"n": n, "model": model, "ns_per_event": 1e9 * t_ev, "predicts_per_event": float(n_pred),
            "ns_per_predict": 1e9 * t_pred, "heap_updates_per_event": float(n_heap),
            "ns_per_heap_update": 1e9 * t_heap,
            "ns_rest": 1e9 * (t_ev - n_pred * t_pred - n_heap * t_heap)}


def order_decay(n=65536, t_long=130.0, events=2_000_000, windows=6, seed=1):
    """Physical events per CPU second of a dry N = ``n`` state right after set-up (Morton order)
    and of a copy aged by ``t_long`` time units of diffusion (the order decays; the engine never
    re-sorts).  The two are run in alternating windows in one process, so that the machine's
    load affects both alike; medians of ``windows`` windows each."""
    sim = Simulation(n=n, phi=0.5, temperature=0.5, s_crit=0.07, seed=seed, dry=True)
    sim.run(events=30 * n)
    fresh = Simulation.from_state(sim.state())
    aged = Simulation.from_state(sim.state())
    aged.run(time=t_long)

    def window(s):
        c = s._st.cnt.copy()
        c0 = time.process_time()
        s.run(events=events)
        d = s._st.cnt - c
        return (d[0] - d[8]) / (time.process_time() - c0)

    rf, ra = [], []
    for _ in range(windows):
        rf.append(window(fresh))
        ra.append(window(aged))
    return {"n": n, "fresh": float(np.median(rf)), "after": float(np.median(ra)), "t_long": t_long}


def frame_cost(n=500, phi=0.5, frames=300, dt=1 / 30):
    sim = Simulation(n=n, phi=phi, temperature=0.5, seed=2)
    sim.run(events=30 * n)
    adv, snap, evs = [], [], []
    for _ in range(30):   # warm the caches
        sim.advance(dt)
        sim.snapshot()
    cpu = []
    for _ in range(frames):
        t0 = time.perf_counter()
        c0 = time.process_time()
        evs.append(sim.advance(dt))
        c1 = time.process_time()
        t1 = time.perf_counter()
        sim.snapshot()
        t2 = time.perf_counter()
        adv.append(t1 - t0)
        snap.append(t2 - t1)
        cpu.append(c1 - c0)
    adv = np.array(adv) * 1e3
    snap = np.array(snap) * 1e3
    return {"n": n, "dt": dt, "events_per_frame": float(np.mean(evs)),
            "advance_cpu_ms_mean": float(np.mean(cpu) * 1e3),
            "advance_ms_median": float(np.median(adv)), "advance_ms_max": float(adv.max()),
            "snapshot_ms_median": float(np.median(snap)), "snapshot_ms_max": float(snap.max())}


def staircase_accuracy(n_steps, n=500, phi=0.3, T=0.5, s_crit=0.07, t_run=300.0,
                       sample_dt=0.05, bins=14, seed=3):
    sim = Simulation(n=n, phi=phi, temperature=T, s_crit=s_crit, n_steps=n_steps,
                     thermostat_rate=2.0, seed=seed)
    sim.run(time=20.0)
    sim.reset_measurements()
    edges = np.linspace(0.0, s_crit, bins + 1)
    hist = np.zeros(bins)
    nsamp = int(round(t_run / sample_dt))
    nblocks = 5
    wall = 0.0
    blocks = []
    tot = {"events": 0, "time_measured": 0.0}
    for b in range(nblocks):
        sim.reset_measurements()
        for _ in range(nsamp // nblocks):
            t0 = time.process_time()
            sim.advance(sample_dt)
            wall += time.process_time() - t0
            bp = sim.bond_pairs()
            if len(bp):
                hist += np.histogram(sim.separations(bp), bins=edges)[0]
        ob = sim.observables()
        blocks.append((ob["temperature"], ob["bridges_per_particle"], ob["compressibility"]))
        tot["events"] += ob["events"]
        tot["time_measured"] += ob["time_measured"]
    blocks = np.array(blocks)
    mean = blocks.mean(0)
    err = blocks.std(0, ddof=1) / np.sqrt(nblocks)
    o = {"temperature": mean[0], "bridges_per_particle": mean[1], "compressibility": mean[2],
         "events": tot["events"], "time_measured": tot["time_measured"]}
    sc = 0.5 * (edges[1:] + edges[:-1])
    sig = float(np.mean(sim._st.diam))
    # density of s per unit "radial shell" (divide out the 2 pi r of 2D)
    dens = hist / (sig + sc)
    dens /= dens.sum() * (edges[1] - edges[0])
    # reference: exp(-E_cb s/(T s_crit)) with the *measured* temperature
    ref = np.exp(-sc / (o["temperature"] * s_crit))
    ref /= ref.sum() * (edges[1] - edges[0])
    rel = dens / ref - 1
    return {"n_steps": n_steps, "max_rel_dev": float(np.max(np.abs(rel))),
            "l1_dev": float(np.sum(np.abs(dens - ref)) * (edges[1] - edges[0]) / 2),
            "wall_per_time": wall / o["time_measured"], "events_per_time": o["events"] / o["time_measured"],
            "T": o["temperature"], "K": o["bridges_per_particle"], "Z": o["compressibility"],
            "T_err": float(err[0]), "K_err": float(err[1]), "Z_err": float(err[2]),
            "samples": int(hist.sum()), "s": sc.tolist(), "density": dens.tolist(), "ref": ref.tolist()}


def machine():
    """The CPU the numbers were taken on (rates differ by 2-3x between the machines of this project)."""
    info = {"cores": os.cpu_count()}
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                elif line.startswith("cache size"):
                    info["cache"] = line.split(":", 1)[1].strip()
                if "cpu" in info and "cache" in info:
                    break
        for idx in range(4):
            base = f"/sys/devices/system/cpu/cpu0/cache/index{idx}"
            with open(base + "/level") as fh:
                level = fh.read().strip()
            with open(base + "/type") as fh:
                kind = {"Data": "d", "Instruction": "i"}.get(fh.read().strip(), "")
            with open(base + "/size") as fh:
                info[f"L{level}{kind}"] = fh.read().strip()
    except OSError:
        pass
    return info


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--plot", action="store_true")
    ap.add_argument("--json", default=None, help="write all results to this JSON file")
    ap.add_argument("--sections", default="events,profile,frame,staircase",
                    help="comma-separated subset of events,profile,order,frame,staircase")
    ap.add_argument("--before", default=None,
                    help="JSON of an earlier run: drawn dashed in the events chart")
    ap.add_argument("--merge", default=None, help="start from the results in this JSON file")
    a = ap.parse_args(argv)
    sections = set(a.sections.split(","))
    warm_up()
    sizes = [1024, 4096] if a.quick else [1024, 4096, 16384, 65536]
    res = {"events": [], "frame": None, "staircase": []}
    if a.merge:
        with open(a.merge) as fh:
            res.update(json.load(fh))
    res["machine"] = machine()
    print("machine: " + ", ".join(f"{k} {v}" for k, v in res["machine"].items()) + "\n", flush=True)
    if "events" in sections:
        res["events"] = []
        _events(res, sizes)
    if "profile" in sections:
        res["profile"] = []
        _profile(res, sizes)
    if "order" in sections:
        r = order_decay()
        res["order"] = r
        print(f"\n## Order decay, dry N = {r['n']}: {r['fresh']:.3g} physical events/CPU-s after set-up, "
              f"{r['after']:.3g} after {r['t_long']:.0f} time units", flush=True)
    if "frame" in sections:
        _frame(res)
    if "staircase" in sections:
        res["staircase"] = []
        _staircase(res, a.quick)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1)
    if a.plot:
        before = None
        if a.before:
            with open(a.before) as fh:
                before = json.load(fh)
        plot(res, before=before)
    return res


def _events(res, sizes):
    print("## Physical events per CPU second (s_crit = 0.07; dry and square well phi = 0.5, T = 0.5; "
          "constant force phi = 0.75, T = 0.2, n_steps = default)\n")
    print(f"(load average before: {os.getloadavg()[0]:.1f}; best of 3 windows of max(2e6, 40 N) events)\n")
    print("| N | model | n_steps | physical events/CPU-s | all events/CPU-s | cell crossings | stale/event | "
          "physical events per time unit | K | init s |")
    print("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in sizes:
        for model, *_ in WORKLOADS:
            r = events_per_second(n, model)
            res["events"].append(r)
            print(f"| {n} | {model} | {r['n_steps'] if model != 'dry' else '-'} | {r['physical_per_cpu_s']:.3g} | "
                  f"{r['events_per_s']:.3g} | {100 * r['cell_fraction']:.0f}% | {r['stale_per_event']:.2f} | "
                  f"{r['events_per_time']:.3g} | {r['K']:.2f} | {r['init_s']:.1f} |", flush=True)
    _size_ratios(res["events"], sizes)


def _size_ratios(rows, sizes):
    """The largest size's physical rate over N = 4096's (or the smallest's), per model, and the bookkeeping share
    (cell crossings among all events) at each size: the large-N goals' two figures."""
    lo, hi = (4096 if 4096 in sizes else min(sizes)), max(sizes)
    if lo == hi:
        return
    by = {(r["n"], r["model"]): r for r in rows}
    print(f"\nN = {hi} rate / N = {lo} rate (physical events per CPU second), and cell crossings among all "
          "events:\n")
    for model, *_ in WORKLOADS:
        a, b = by.get((lo, model)), by.get((hi, model))
        if a and b:
            print(f"- {model}: {b['physical_per_cpu_s'] / a['physical_per_cpu_s']:.2f}; crossings "
                  f"{100 * a['cell_fraction']:.1f} % at {lo}, {100 * b['cell_fraction']:.1f} % at {hi}", flush=True)


def _profile(res, sizes):
    print("\n## Time per event: prediction, queue, the rest (CPU ns; see profile_split)\n")
    print("| N | model | ns/event | predictions/event x ns | heap updates/event x ns | rest ns |")
    print("|---:|---|---:|---:|---:|---:|")
    for n in sorted({sizes[min(1, len(sizes) - 1)], sizes[-1]}):
        for model in ("dry", "constant force"):
            r = profile_split(n, model)
            res["profile"].append(r)
            print(f"| {n} | {model} | {r['ns_per_event']:.0f} | {r['predicts_per_event']:.2f} x "
                  f"{r['ns_per_predict']:.0f} = {r['predicts_per_event'] * r['ns_per_predict']:.0f} | "
                  f"{r['heap_updates_per_event']:.2f} x {r['ns_per_heap_update']:.0f} = "
                  f"{r['heap_updates_per_event'] * r['ns_per_heap_update']:.0f} | {r['ns_rest']:.0f} |", flush=True)


def _frame(res):
    f = frame_cost()
    res["frame"] = f
    print("\n## Frame cost, N = 500, phi = 0.5, wet, advance(1/30)\n")
    print(f"events/frame {f['events_per_frame']:.0f}; advance CPU mean {f['advance_cpu_ms_mean']:.3f} ms; advance median {f['advance_ms_median']:.3f} ms, "
          f"max {f['advance_ms_max']:.3f} ms; snapshot median {f['snapshot_ms_median']:.3f} ms, "
          f"max {f['snapshot_ms_max']:.3f} ms", flush=True)


def _staircase(res, quick):
    print("\n## Staircase accuracy (N = 500, phi = 0.3, T = 0.5, s_crit = 0.07, thermostat 2)\n")
    print("| n_steps | max rel. dev. vs exp | L1 dev. vs exp | L1 dev. vs n_steps=32 | events/time | "
          "CPU ms/time | ms per 1/30 frame | T | K | Z | pair samples |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    steps = [1, 2, 4, 8, 16, 32]
    for ns in steps:
        r = staircase_accuracy(ns, t_run=100.0 if quick else 300.0)
        res["staircase"].append(r)
    fine = np.array(res["staircase"][-1]["density"])
    ds = 0.07 / len(fine)
    for r in res["staircase"]:
        r["l1_vs_finest"] = float(np.sum(np.abs(np.array(r["density"]) - fine)) * ds / 2)
        print(f"| {r['n_steps']} | {r['max_rel_dev']:.3f} | {r['l1_dev']:.4f} | {r['l1_vs_finest']:.4f} | "
              f"{r['events_per_time']:.0f} | {1e3 * r['wall_per_time']:.2f} | {1e3 * r['wall_per_time'] / 30:.2f} | "
              f"{r['T']:.3f} | {r['K']:.3f} +- {r['K_err']:.3f} | {r['Z']:.3f} +- {r['Z_err']:.3f} | "
              f"{r['samples']} |", flush=True)


def plot(res, outdir=os.path.join(os.path.dirname(__file__), "..", "docs", "img"), before=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(outdir, exist_ok=True)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for k, (model, *_) in enumerate(WORKLOADS):
        for data, style, tag in ((res, "o-", ""), (before, "s--", " (before)")):
            rows = [r for r in (data or {}).get("events", [])
                    if r.get("model", "dry" if r["dry"] else "wet") == model]
            if rows:
                ax.semilogx([r["n"] for r in rows],
                            [r.get("physical_per_cpu_s", r["events_per_s"]) / 1e6 for r in rows],
                            style, color=f"C{k}", alpha=1.0 if not tag else 0.5, label=model + tag)
    ax.axhline(0.174, color="gray", ls=":", label="DynamO dry N = 4096 (1.74e5)")
    ax.set_xlabel("N")
    ax.set_ylabel("physical events per CPU second  [1e6]")
    ax.set_ylim(0, None)
    ax.legend(fontsize=7, loc="lower left", ncol=2)
    ax.set_title("wetgran.md, one core (numba)\ndry, square well: phi 0.5, T 0.5; constant force: phi 0.75, T 0.2",
                 fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, "md-events-per-second.png"), dpi=120)
    plt.close(fig)
    if not res.get("staircase"):
        return
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.5))
    for r in res["staircase"]:
        a1.plot(np.array(r["s"]) / 0.07, r["density"], "o-", ms=3, label=f"n_steps={r['n_steps']}")
    r = res["staircase"][-1]
    a1.plot(np.array(r["s"]) / 0.07, r["ref"], "k--", label="exp(-E s/(T s_crit))")
    a1.set_xlabel("s / s_crit")
    a1.set_ylabel("bridged-pair density p(s)")
    a1.legend(fontsize=7)
    ns = [r["n_steps"] for r in res["staircase"]]
    a2.loglog(ns, [r["l1_dev"] for r in res["staircase"]], "o-", label="L1 dev. from exp(-E s/(T s_crit))")
    a2.loglog(ns[:-1], [r["l1_vs_finest"] for r in res["staircase"][:-1]], "s-",
              label=f"L1 dev. from n_steps={ns[-1]}")
    a2b = a2.twinx()
    a2b.loglog(ns, [r["events_per_time"] for r in res["staircase"]], "^-", color="C3")
    a2b.set_ylabel("events per unit time (N=500)", color="C3")
    a2.set_xlabel("n_steps")
    a2.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, "md-staircase.png"), dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()

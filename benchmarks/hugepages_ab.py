"""Interleaved A/B of one kernel on two copies of one state (not a test; prints two lines).

    .venv/bin/python benchmarks/hugepages_ab.py 65536 dry      # or: 4096 cf

"plain": the state's arrays as numpy allocates them (on a machine whose transparent huge
pages are ``madvise``, numpy asks for huge pages only for allocations of at least 4 MiB, so
the per-disc arrays at N = 65536 sit on 4 KiB pages); "arena": the same arrays as views into
one 2 MiB-aligned allocation, which numpy does madvise.  Prints AnonHugePages of the process
before and after the copy, and the medians of REPS (default 6) alternating windows of
max(1e6, 20 N) events: physical events per CPU second.  Workloads as in ab_kernels.py.
"""
import os
import sys
from dataclasses import fields

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, HERE)

from ab_kernels import alternate, warm_state  # noqa: E402

from wetgran.md import _kernels as K  # noqa: E402


def anon_huge_kb():
    """This process's anonymous memory on transparent huge pages [kB]."""
    with open("/proc/self/smaps_rollup") as f:
        for line in f:
            if line.startswith("AnonHugePages"):
                return int(line.split()[1])
    return -1


def arena_copy(st):
    """A copy of MDState ``st`` whose arrays are views into one 2 MiB-aligned allocation
    (each array on its own 4 KiB-aligned stretch); returns (state, the allocation)."""
    arrs = {f.name: getattr(st, f.name) for f in fields(st)}
    page = 4096
    total = sum((a.nbytes + page - 1) // page * page for a in arrs.values()) + (4 << 20)
    big = np.zeros(max(total, 8 << 20), dtype=np.uint8)
    off = (-big.ctypes.data) % (2 << 20)
    out = {}
    for name, a in arrs.items():
        v = big[off:off + a.nbytes].view(a.dtype).reshape(a.shape)
        v[...] = a
        out[name] = v
        off += (a.nbytes + page - 1) // page * page
    return type(st)(**out), big


def main(n, model, reps):
    st = warm_state(n, model)
    h0 = anon_huge_kb()
    arena, _keep = arena_copy(st)
    runs = {"plain": (K, st.copy()), "arena": (K, arena)}
    print(f"AnonHugePages {h0} -> {anon_huge_kb()} kB after the arena copy", flush=True)
    res = alternate(runs, reps, max(1_000_000, 20 * n))
    mp, ma = np.median(res["plain"]), np.median(res["arena"])
    same = np.array_equal(runs["plain"][1].pos, runs["arena"][1].pos)
    print(f"{n} {model}: plain {mp:.4g} arena {ma:.4g} physical events/CPU-s (medians of {reps}), "
          f"ratio {ma / mp:.3f}; same trajectory: {same}; load {os.getloadavg()[0]:.1f}", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]), sys.argv[2], int(os.environ.get("REPS", "6")))

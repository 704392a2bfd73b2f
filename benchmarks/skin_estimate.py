"""How many bookkeeping events would neighbour lists with a skin need?

A neighbour-list engine (Smallenburg, Eur. Phys. J. E 45, 22 (2022)) replaces cell crossings by
one "leave the skin" event per particle each time it moves farther than r_s from where its list
was built; the list then holds every disc whose list centre lies within sigma + 2 r_s.  This
script measures both sides of that trade on ``bench_md.py``'s dry workload (N = 4096,
phi = 0.5, T = 0.5, Andersen rate 1) from a real trajectory, without building the engine:

* skin exits per disc per time unit, from first passages of the sampled positions (every
  ``dt``) out of a circle of radius r_s around the last exit point (sampling misses a few
  excursions, so these are lower bounds of the exit rate);
* candidates per prediction: discs within sigma_max + 2 r_s of a disc (from the positions),
  against the cell engine's 3 x 3 cells;
* the cell engine's own crossings per disc per time unit and candidates per prediction.

``--margin`` measures a cheaper variant of the same trade, on the same trajectory: cells with
a hysteresis margin delta.  A disc keeps its cell until it is delta beyond the cell's edge
(the engine would predict that crossing in place of the edge's), so that a disc rattling
across an edge is not moved back and forth; for the 3 x 3 stencil to stay complete the cells
must then be at least sigma_max + 2 delta wide.  Per delta: crossings per disc per time unit
(counted on the sampled, unwrapped positions, per axis, as the engine counts them), their
share of all events, and the candidates per prediction of the wider cells.

    .venv/bin/python benchmarks/skin_estimate.py [--margin]
"""
from __future__ import annotations

import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from wetgran.md import Simulation  # noqa: E402
from wetgran.md import _kernels as K  # noqa: E402
from wetgran.md.state import _cells_for  # noqa: E402


def margin_table(U, Lx, Ly, w_min, n, t_run, phys_rate, deltas=(0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3)):
    """Crossings of cells with a hysteresis margin delta, from unwrapped positions U (frames, n, 2)."""
    print("\n| delta [d] | cell width [d] | crossings per disc per time unit | share of all events | "
          "candidates per prediction | candidates / delta = 0 |")
    print("|---:|---:|---:|---:|---:|---:|")
    base = None
    for delta in deltas:
        ncx, ncy = _cells_for(Lx, w_min + 2 * delta), _cells_for(Ly, w_min + 2 * delta)   # as the engine
        crossings = 0
        for axis, (L, nc) in enumerate(((Lx, ncx), (Ly, ncy))):
            w = L / nc
            u = U[:, :, axis]
            lo = np.floor(u[0] / w) * w              # each disc's cell's lower edge (unwrapped)
            for k in range(1, u.shape[0]):
                up = u[k] > lo + w + delta
                down = u[k] < lo - delta
                while up.any() or down.any():        # a sampled step may cross more than one
                    crossings += int(up.sum() + down.sum())
                    lo = lo + w * up - w * down
                    up = u[k] > lo + w + delta
                    down = u[k] < lo - delta
        rate = crossings / (n * t_run)
        cand = 9 * n / (ncx * ncy) - 1
        base = base or cand
        print(f"| {delta} | {Lx / ncx:.3f} | {rate:.3f} | {rate / (rate + phys_rate):.1%} | {cand:.2f} | "
              f"{cand / base:.2f} |", flush=True)


def main(n=4096, phi=0.5, T=0.5, t_run=20.0, dt=0.01, radii=(0.1, 0.2, 0.3, 0.5, 0.75, 1.0), margin=False):
    sim = Simulation(n=n, phi=phi, temperature=T, seed=1, dry=True)
    sim.run(events=30 * n)
    Lx, Ly = sim.box
    st = sim._st
    sim.reset_measurements()
    frames = []
    for _ in range(int(round(t_run / dt))):
        sim.advance(dt)
        frames.append(st.pos.copy())
    o = sim.observables()
    cross_rate = o["cell_crossings"] / (n * o["time_measured"])
    phys_rate = o["events_physical"] / (n * o["time_measured"])
    coll_rate = 2 * o["collisions"] / (n * o["time_measured"])
    # unwrap the periodic positions
    X = np.array(frames)
    d = np.diff(X, axis=0)
    d[..., 0] -= Lx * np.round(d[..., 0] / Lx)
    d[..., 1] -= Ly * np.round(d[..., 1] / Ly)
    U = np.concatenate([X[:1], X[:1] + np.cumsum(d, axis=0)])
    dmax = float(st.diam.max())
    ncells = st.head.shape[0]
    cand_cells = 9 * n / ncells - 1
    rho = n / (Lx * Ly)
    print(f"dry N = {n}, phi = {phi}, T = {T}: {coll_rate:.2f} collisions and {cross_rate:.2f} cell crossings "
          f"per disc per time unit; mean free path {np.sqrt(np.pi * T / 2) / coll_rate:.3f} d; "
          f"cells {Lx / st.ipar[K.I_NCX]:.3f} d wide, {cand_cells:.1f} candidates per prediction; "
          f"{phys_rate:.2f} physical events per disc per time unit, cell crossings "
          f"{cross_rate / (cross_rate + phys_rate):.1%} of all events\n")
    if margin:
        # the engine's minimum cell width without a margin: the widest disc (dry)
        return margin_table(U, Lx, Ly, dmax, n, t_run, phys_rate)
    print("| r_s [d] | skin exits per disc per time unit (>=) | exits / cell crossings | candidates per prediction | candidates / cells' |")
    print("|---:|---:|---:|---:|---:|")
    for rs in radii:
        exits = 0
        centre = U[0].copy()
        for k in range(1, U.shape[0]):
            out = np.sum((U[k] - centre) ** 2, axis=1) > rs * rs
            exits += int(out.sum())
            centre[out] = U[k][out]
        rate = exits / (n * t_run)
        cand = rho * np.pi * (dmax + 2 * rs) ** 2 - 1   # ideal-gas count; g(r) ~ 1 beyond a diameter
        print(f"| {rs} | {rate:.2f} | {rate / cross_rate:.2f} | {cand:.1f} | {cand / cand_cells:.2f} |", flush=True)


if __name__ == "__main__":
    main(margin="--margin" in sys.argv[1:])

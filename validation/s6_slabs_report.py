"""Study 6b's table: per run of :mod:`validation.s6_slabs`, the verdict of its whole history.

Each run's chunk rows are judged by :class:`wetgran.md.slab_history.SlabHistory` over the second
half of its age: separated (density contrast against its honest error), room (gas and slab in
interface widths, reported apart), stationary (no drift of the plateaus, P_xx or T_gas), and the
window's means with honest errors.  A row is a binodal point only when it is separated,
stationary and has room (``binodal_point``); every row states its age.  ``binodal_at`` lists
every chunk age (from the third chunk on) at which the run, judged the same way over the second
half of that age, would have been a binodal point (``;``-separated, empty when none): a verdict
that holds at one age and not at the next is a slow drift caught by a short window, not a
steady state.

The table is the simulated binodal, ``results/coexistence.csv`` (one row per run).  Its
temperature columns name their phase: ``T_x`` is the gas's m<v_x^2> of a separated (or undecided) run
and the box's of a one-phase run (``T_x_kind`` says which), ``T_sum`` the same phase's <m v.v>; ``T_dense`` and
``T_dense_sum`` the dense phase's (the chunks record the box's T_x only, so a one-phase row has
no ``T_sum``).  ``dense_phase`` is
:func:`wetgran.md.coexist.classify_dense` of the window's |psi_6| and lateral diffusion.
``largest_cluster_final`` and ``clusters_final`` describe the bridge graph of the run's checkpoint
(:class:`wetgran.md.analysis.Clusters`), i.e. of its state at its final age (empty when the
checkpoint is missing or has another age): a slab is one bridge cluster holding most of the discs,
a box of many clusters, each far smaller than the box, shows no slab even where it is dense in places.
``profile_spread`` (with its honest error) is the window's mean spread of the profile over the box's
length (:func:`wetgran.md.slab_history.profile_spread`): it grows in a box whose domains grow, with no
single slab for the tanh fit to find.

    python -m validation.s6_slabs_report          # writes results/coexistence.csv
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import pandas as pd

from wetgran.md.coexist import classify_dense
from wetgran.md.slab_history import SlabHistory

from .s6_slabs import ASPECT, CHECKPOINTS, CHUNKS_CSV, RESULTS, read_chunks

TABLE = RESULTS / "coexistence.csv"
KEYS = ("run", "n", "aspect", "phi_mean", "T_target", "start", "seed", "thermostat_rate", "bridge", "n_steps",
        "s_crit")
COLUMNS = ("age", "window_start", "chunks", "separated", "contrast", "contrast_err", "room", "gas_room",
           "slab_room", "interface_width", "stationary", "phi_gas", "phi_gas_err", "phi_dense", "phi_dense_err",
           "T_x", "T_x_err", "T_sum", "T_x_kind", "T_gas", "T_gas_err", "T_gas_sum", "T_box", "T_box_err",
           "T_dense", "T_dense_err", "T_dense_sum", "dense_phase", "P_xx", "P_xx_err",
           "psi6_dense", "dense_diffusion", "K", "phi_gas_drift_sigma", "phi_dense_drift_sigma",
           "P_xx_drift_sigma", "T_gas_drift_sigma", "profile_spread", "profile_spread_err",
           "largest_cluster_final", "clusters_final")


def box_length(n: int, phi_mean: float, aspect: float = ASPECT, delta: float = 0.06) -> float:
    """Lx [d] of the slab box (the discs' diameters 1 +- delta/2 uniformly spread, as
    :func:`wetgran.md.coexist.slab_simulation` makes them)."""
    import math
    import numpy as np
    diam = 1.0 + delta * ((np.arange(n) + 0.5) / n - 0.5)
    area = float(np.sum(np.pi * diam ** 2 / 4.0)) / phi_mean
    return aspect * math.sqrt(area / aspect)


def _verdict(rr: list) -> tuple[dict, bool]:
    first = rr[0]
    res = SlabHistory().compute(rr, box_length(int(first["n"]), float(first["phi_mean"]),
                                               float(first["aspect"]))).result
    return res, bool(res["separated"] is True and res["room"] and res["stationary"] is True)


def final_clusters(run: str, age: float, checkpoints: Path | None = None) -> dict:
    """``largest_cluster_final`` (discs in the largest bridge cluster over N [-]) and
    ``clusters_final`` (number of clusters, single discs included [-]) of run ``run``'s checkpoint,
    when it is at age ``age`` [time units]; NaN otherwise."""
    from wetgran.md import Simulation
    from wetgran.md.analysis import Clusters
    ck = Path(checkpoints if checkpoints is not None else CHECKPOINTS) / f"{run}.npz"
    nan = {"largest_cluster_final": math.nan, "clusters_final": math.nan}
    if not ck.exists():
        return nan
    sim = Simulation.load(ck)
    if abs(sim.time - age) > 1e-6 * max(1.0, age):
        return nan
    c = Clusters().compute(sim)
    return {"largest_cluster_final": c.largest_fraction, "clusters_final": c.num_clusters}


def binodal_ages(rr: list, first_chunks: int = 3) -> list[float]:
    """The chunk ages [time units] at which run ``rr`` (its chunk rows in order), cut there, is a
    binodal point; ages before its ``first_chunks``-th chunk are not judged."""
    rr = sorted(rr, key=lambda r: float(r["t_end"]))
    return [float(rr[k - 1]["t_end"]) for k in range(first_chunks, len(rr) + 1) if _verdict(rr[:k])[1]]


def table(path: Path | None = None, checkpoints: Path | None = None) -> pd.DataFrame:
    """One row per run of the chunk table ``path`` (the study's by default), with the end-state
    bridge clusters of the checkpoints in ``checkpoints`` (the study's by default)."""
    rows = read_chunks(path if path is not None else CHUNKS_CSV)
    out = []
    by_run: dict = {}
    for r in rows:
        by_run.setdefault(r["run"], []).append(r)
    for run, rr in by_run.items():
        first = rr[0]
        res, point = _verdict(rr)
        row = {k: first[k] for k in KEYS}
        sep = res["separated"] is True
        kind = "box" if res["separated"] is False else "gas"     # (undecided: its gas, as a separated run's)
        # (the chunks record the box's T_x only: a one-phase row has no T_sum)
        res.update(T_x=res[f"T_{kind}"], T_x_err=res[f"T_{kind}_err"], T_sum=res.get(f"T_{kind}_sum", math.nan),
                   T_x_kind=kind,
                   dense_phase=classify_dense(res["psi6_dense"], res["dense_diffusion"], sep),
                   **final_clusters(run, float(res["age"]), checkpoints))
        row.update({k: res.get(k) for k in COLUMNS})
        row["binodal_point"] = point
        row["binodal_at"] = ";".join(f"{a:g}" for a in binodal_ages(rr))
        out.append(row)
    return pd.DataFrame(out, columns=list(KEYS) + list(COLUMNS) + ["binodal_point", "binodal_at"])


def main(argv=None) -> int:
    t = table()
    t.to_csv(TABLE, index=False, float_format="%.6g")
    print(t.to_string(index=False, max_cols=14))
    return 0


if __name__ == "__main__":
    sys.exit(main())

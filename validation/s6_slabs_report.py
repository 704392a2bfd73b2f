"""Study 6b's table: per run of :mod:`validation.s6_slabs`, the verdict of its whole history.

Each run's chunk rows are judged by :class:`wetgran.md.slab_history.SlabHistory` over the second
half of its age: separated (density contrast against its honest error), room (gas and slab in
interface widths, reported apart), stationary (no drift of the plateaus, P_xx or T_gas), and the
window's means with honest errors.  A row is a binodal point only when it is separated,
stationary and has room (``binodal_point``); every row states its age.

    python -m validation.s6_slabs_report          # writes results/s6_slabs.csv
"""
from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from wetgran.md.slab_history import SlabHistory

from .s6_slabs import ASPECT, CHUNKS_CSV, RESULTS, read_chunks

TABLE = RESULTS / "s6_slabs.csv"
KEYS = ("run", "n", "aspect", "phi_mean", "T_target", "start", "seed", "thermostat_rate", "bridge", "n_steps",
        "s_crit")
COLUMNS = ("age", "window_start", "chunks", "separated", "contrast", "contrast_err", "room", "gas_room",
           "slab_room", "interface_width", "stationary", "phi_gas", "phi_gas_err", "phi_dense", "phi_dense_err",
           "T_gas", "T_gas_err", "T_gas_sum", "T_dense", "T_dense_err", "T_dense_sum", "P_xx", "P_xx_err",
           "psi6_dense", "dense_diffusion", "K", "phi_gas_drift_sigma", "phi_dense_drift_sigma",
           "P_xx_drift_sigma", "T_gas_drift_sigma")


def box_length(n: int, phi_mean: float, aspect: float = ASPECT, delta: float = 0.06) -> float:
    """Lx [d] of the slab box (the discs' diameters 1 +- delta/2 uniformly spread, as
    :func:`wetgran.md.coexist.slab_simulation` makes them)."""
    import math
    import numpy as np
    diam = 1.0 + delta * ((np.arange(n) + 0.5) / n - 0.5)
    area = float(np.sum(np.pi * diam ** 2 / 4.0)) / phi_mean
    return aspect * math.sqrt(area / aspect)


def table(path: Path | None = None) -> pd.DataFrame:
    rows = read_chunks(path if path is not None else CHUNKS_CSV)
    out = []
    by_run: dict = {}
    for r in rows:
        by_run.setdefault(r["run"], []).append(r)
    for run, rr in by_run.items():
        first = rr[0]
        res = SlabHistory().compute(rr, box_length(int(first["n"]), float(first["phi_mean"]),
                                                   float(first["aspect"]))).result
        row = {k: first[k] for k in KEYS}
        row.update({k: res.get(k) for k in COLUMNS})
        row["binodal_point"] = bool(res["separated"] is True and res["room"] and res["stationary"] is True)
        out.append(row)
    return pd.DataFrame(out, columns=list(KEYS) + list(COLUMNS) + ["binodal_point"])


def main(argv=None) -> int:
    t = table()
    t.to_csv(TABLE, index=False, float_format="%.6g")
    print(t.to_string(index=False, max_cols=14))
    return 0


if __name__ == "__main__":
    sys.exit(main())

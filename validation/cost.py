"""Cost table (study 6): events and wall time per study, on one core and on the LocalCluster.

Columns of results/cost.csv: study; runs; events (all events of all runs, equilibration
included); events_per_run; cpu_wall_s (sum of the per-run wall times: the study run
serially on one core of this machine); cluster_wall_s (elapsed wall time of the sweep(s) on
the 2-worker LocalCluster, summed over resumed invocations); workers; speedup
(cpu_wall_s / cluster_wall_s); events_per_s (events / cpu_wall_s, one core).
"""
from __future__ import annotations

import pandas as pd

from . import common
from .studies import STUDIES


def _events(study, df):
    if "events_equilibrate" in df and "measured_events" in df:
        return df["measured_events"] + df["events_equilibrate"]
    return df["events"]


def write_cost(size="full", root=None):
    rows = []
    cost_log = None
    for st in STUDIES.values():
        raw, _, log = common.paths(st.NAME, size, root)
        if not raw.exists():
            continue
        df = pd.read_csv(raw)
        df = df[df["status"] == "ok"]
        if cost_log is None and log.exists():
            cost_log = pd.read_csv(log)
        ev = _events(st, df)
        cl = cost_log[cost_log["study"] == st.NAME] if cost_log is not None else None
        cluster = float(cl["elapsed_s"].sum()) if cl is not None and len(cl) else float("nan")
        cpu = float(df["wall_time"].sum())
        rows.append(dict(study=st.NAME, runs=len(df), events=int(ev.sum()), events_per_run=int(ev.mean()) if len(df) else 0,
                         cpu_wall_s=cpu, cluster_wall_s=cluster,
                         workers=int(cl["workers"].max()) if cl is not None and len(cl) else 0,
                         speedup=cpu / cluster if cluster > 0 else float("nan"),
                         events_per_s=float(ev.sum()) / cpu if cpu > 0 else float("nan")))
    t = pd.DataFrame(rows)
    if len(t):
        tot = dict(study="total", runs=int(t["runs"].sum()), events=int(t["events"].sum()),
                   events_per_run=int(t["events"].sum() / max(1, t["runs"].sum())), cpu_wall_s=t["cpu_wall_s"].sum(),
                   cluster_wall_s=t["cluster_wall_s"].sum(), workers=int(t["workers"].max()))
        tot["speedup"] = tot["cpu_wall_s"] / tot["cluster_wall_s"]
        tot["events_per_s"] = tot["events"] / tot["cpu_wall_s"]
        t = pd.concat([t, pd.DataFrame([tot])], ignore_index=True)
    _, summary, _ = common.paths("cost", size, root)
    t.to_csv(summary, index=False, float_format="%.6g")
    return t

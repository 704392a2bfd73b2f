"""Long-run integrity of the engine: at least 1e9 events at a dense wet state.

State (:data:`STATE`): N = 2048 (large enough for the engine's spatial re-sort during a call),
phi = 0.75, thermostat target 0.12, constant-force bridges on the staircase n_steps =
``MD_N_STEPS``, s_crit = 0.07, polydispersity 0.06, Andersen thermostat at rate 1, seed 0.
The run is made of calls of :data:`CHUNK_EVENTS` events; after each call one row records

* ``max_overlap`` [d]: the largest overlap of any pair (hard cores: round-off only);
* ``energy_error`` [E_cb]: E_total - E_0, where E_total = kinetic + bridge potential + dissipated -
  thermostat work is a constant of the dynamics, and ``energy_error_rel`` [-]: the same over the
  energy turned over (dissipated + |thermostat work|), the scale its round-off grows with;
* ``events_identity`` [-]: events minus the sum of the per-type counts (collisions, step
  crossings in and out, reflections, ruptures, thermostat kicks, cell crossings): 0;
* ``bonds_identity`` [-]: bridges now minus bridges at the start minus (formations - ruptures): 0;
* momentum, kinetic temperature T_x [E_cb] and K (bridges per disc), the wall time.

At :data:`MID` events a GSD frame holding the engine state is written; once the run has reached
its end, it is continued from that frame with the same calls and the end state compared array by
array (``restart_bitwise``).  Resumable: the state after each call is saved
(``results/integrity_checkpoint.npz``) with the rows (``results/raw/integrity.csv``).

    nice -n 19 python -m validation.integrity [--hours H]     # run or resume, then the restart check
    python -m validation.integrity --report                   # the summary (results/integrity.json)

Units: d = 1, E_cb = 1, m = 1.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from wetgran.tolerances import MD_N_STEPS

from . import campaign

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
ROWS = RESULTS / "raw" / "integrity.csv"
CHECKPOINT = RESULTS / "integrity_checkpoint.npz"
MID_GSD = RESULTS / "integrity_mid.gsd"
SUMMARY = RESULTS / "integrity.json"

STATE = dict(n=2048, phi=0.75, temperature=0.12, s_crit=0.07, delta=0.06, thermostat_rate=1.0, seed=0,
             bridge="constant-force", n_steps=MD_N_STEPS)
TOTAL_EVENTS = 1_000_000_000
CHUNK_EVENTS = 20_000_000
MID = TOTAL_EVENTS // 2
FIELDS = ("call", "events_done", "bonds0", "time", "wall_s", "max_overlap", "energy_error", "energy_error_rel",
          "events_identity", "bonds_identity", "momentum_x", "momentum_y", "T_x", "K", "bridges")
#: the per-type counters whose sum is the event count (wetgran.md.Simulation.observables)
_TYPES = ("collisions", "steps_in", "steps_out", "reflections", "ruptures", "thermostat_kicks", "cell_crossings")


def new_sim():
    from wetgran.md import Simulation
    return Simulation(**STATE)


def row(sim, call: int, events_done: int, bonds0: int, wall: float) -> dict:
    """One row of the checks after ``call`` (see the module docstring)."""
    o = sim.observables()
    turnover = o["dissipated_energy"] + abs(o["thermostat_work"])
    err = o["energy_total"] - o["energy_initial"]
    return dict(call=call, events_done=events_done, bonds0=bonds0, time=o["time"], wall_s=wall, max_overlap=o["max_overlap"],
                energy_error=err, energy_error_rel=err / turnover if turnover > 0 else math.nan,
                events_identity=o["events"] - sum(o[k] for k in _TYPES),
                bonds_identity=o["bridges"] - bonds0 - (o["bridge_formations"] - o["ruptures"]),
                momentum_x=o["momentum"][0], momentum_y=o["momentum"][1], T_x=o["temperature_instant"],
                K=o["bridges_per_particle_instant"], bridges=o["bridges"])


def _read_rows() -> list[dict]:
    return campaign.read_rows(ROWS, last="bridges")      # (a torn last line is dropped)


def _append(r: dict) -> None:
    ROWS.parent.mkdir(parents=True, exist_ok=True)
    campaign.append([r], ROWS, FIELDS)


def _save(sim, call: int) -> None:
    """The state after ``call`` (written after its row: the rows always reach the checkpoint)."""
    nxt = CHECKPOINT.with_suffix(".next.npz")
    np.savez(nxt, integrity_call=np.int64(call), **sim.state())
    nxt.replace(CHECKPOINT)


def _load():
    from wetgran.md import Simulation
    with np.load(CHECKPOINT) as f:
        call = int(f["integrity_call"])
        return Simulation.from_state({k: f[k] for k in f.files if k != "integrity_call"}), call


def _state_arrays(sim) -> dict:
    return {k: np.asarray(v) for k, v in sim.state().items()}


def run(hours: float | None = None) -> bool:
    """Advance (or resume) the run to TOTAL_EVENTS; True when it got there."""
    rows = _read_rows()
    if rows and CHECKPOINT.exists():
        sim, call = _load()
        if len(rows) != call:           # killed between a row and its checkpoint: that call is redone
            rows = [r for r in rows if int(r["call"]) <= call]
            campaign.write_all(rows, ROWS, FIELDS)
        done, bonds0 = int(rows[-1]["events_done"]), int(rows[0]["bonds0"])
    else:
        if ROWS.exists():
            ROWS.unlink()
        sim, call, done = new_sim(), 0, 0
        bonds0 = int(sim.observables()["bridges"])
    t0 = time.time()
    while done < TOTAL_EVENTS:
        if hours is not None and time.time() - t0 > 3600 * hours:
            return False
        w0 = time.perf_counter()
        sim.run(events=CHUNK_EVENTS)
        wall = time.perf_counter() - w0
        call, done = call + 1, done + CHUNK_EVENTS
        r = row(sim, call, done, bonds0, wall)
        _append(r)
        _save(sim, call)
        if done == MID:
            sim.write_gsd(MID_GSD, mode="w", state=True)
        print(f"integrity: {done:.3g} events, overlap {r['max_overlap']:.2e}, energy {r['energy_error_rel']:.2e}",
              flush=True)
    return True


def restart_check() -> dict:
    """Continue from the GSD frame at MID with the same calls; compare with the end state."""
    from wetgran.md import Simulation
    sim = Simulation.from_gsd(MID_GSD, frame=0)
    w0 = time.perf_counter()
    for _ in range((TOTAL_EVENTS - MID) // CHUNK_EVENTS):
        sim.run(events=CHUNK_EVENTS)
    end = _state_arrays(_load()[0])
    again = _state_arrays(sim)
    differ = sorted(k for k in end if k in again and not np.array_equal(end[k], again[k]))
    return {"restart_bitwise": not differ, "restart_arrays_compared": len(end), "restart_arrays_differing": differ,
            "restart_wall_s": time.perf_counter() - w0}


def summary(restart: dict | None = None) -> dict:
    rows = _read_rows()
    f = {k: np.array([float(r[k]) for r in rows]) for k in FIELDS}
    out = {"state": STATE, "chunk_events": CHUNK_EVENTS, "calls": len(rows),
           "events": int(f["events_done"][-1]) if rows else 0,
           "time": float(f["time"][-1]) if rows else 0.0,
           "wall_s": float(f["wall_s"].sum()) if rows else 0.0,
           "max_overlap": float(f["max_overlap"].max()) if rows else None,
           "energy_error_rel_max": float(np.abs(f["energy_error_rel"]).max()) if rows else None,
           "energy_error_max": float(np.abs(f["energy_error"]).max()) if rows else None,
           "events_identity_max": int(np.abs(f["events_identity"]).max()) if rows else None,
           "bonds_identity_max": int(np.abs(f["bonds_identity"]).max()) if rows else None,
           "momentum_max": float(np.hypot(f["momentum_x"], f["momentum_y"]).max()) if rows else None}
    if restart is None and SUMMARY.exists():
        old = json.loads(SUMMARY.read_text())
        restart = {k: v for k, v in old.items() if k.startswith("restart_")} or None
    if restart:
        out.update(restart)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m validation.integrity", description=__doc__.split("\n")[0])
    ap.add_argument("--hours", type=float, default=None, help="stop after this many hours (resumable)")
    ap.add_argument("--report", action="store_true", help="write the summary of the rows so far and stop")
    a = ap.parse_args(argv)
    if a.hours is not None and not a.hours > 0:
        ap.error(f"--hours must be > 0, got {a.hours}")
    restart = None
    if not a.report and run(a.hours):
        restart = restart_check()
    out = summary(restart)
    SUMMARY.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Study 0a: the run-length chart -- observables against the age of a run.

Each state is one run from creation (age 0) to ``AGE_MAX`` time units [d sqrt(m/E_cb)], with
block means saved along the way (block edges :data:`BLOCK_EDGES`: short blocks at first, then
every 10 time units), so that every other study can choose its run length from it and say
whether its states are stationary at the age it measures them.

Model: constant-force bridges (the paper's model) on the converged staircase
``n_steps = wetgran.tolerances.MD_N_STEPS``, s_crit = 0.07, polydispersity 0.06, N = 512,
Andersen thermostat at rate 1 per particle per unit time; lattice-born starts (``init="auto"``)
and, at phi = 0.8, amorphous (random insertion + growth) starts.  :data:`RATE_STATES` adds runs
at thermostat rate 5 whose targets give about the T_x of a rate-1 state (chosen from 60-unit
runs: at phi 0.75 rate-5 targets 0.235 and 0.285 against the rate-1 targets 0.3 and 0.5, T_x
0.20-0.21 and 0.23; at phi 0.8 targets 0.2 and 0.22 bracket the rate-1 target 0.25, T_x
0.19-0.20), to ask whether T_x alone fixes the state (:mod:`validation.s0_rate_report`); their
run names end in ``_r5``.

Resumable and interruptible: each run keeps an engine checkpoint (bitwise restart,
:meth:`wetgran.md.Simulation.save`) under ``results/age_checkpoints/`` (kept in git with the rows, so that any checkout resumes), and
the block rows go to ``results/raw/s0_age_blocks.csv``; the run that is youngest in units of
its seed's pace is advanced next by one chunk of :data:`CHUNK` time units, so that a stopped
campaign leaves every state at a known age.  Seed 1 advances at half of seed 0's pace.

    nice -n 19 python -m validation.s0_age --workers 2 [--until 2000] [--hours 2]
    python -m validation.s0_age --status

Columns of a block row: run, phi, T_target, init, seed, n, thermostat_rate, bridge, n_steps,
s_crit, t_start, t_end (the block's window [time units]), K (time-averaged bridges per disc),
K_end (instantaneous at t_end), T_x (m<v_x^2>) and T_sum (2 T_x) [E_cb], P, P_xx, P_yy, P_xy
(pressure and its tensor; P_xy the shear stress) [E_cb/d^2], lcf_end (largest bridge cluster's
fraction of the discs at t_end), psi6_end (global hexatic order |Psi_6| at t_end, freud),
formations, ruptures, events, collisions, max_overlap [d], wall_s.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from wetgran.tolerances import MD_N_STEPS

from . import campaign as campaign_

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
BLOCKS_CSV = RESULTS / "raw" / "s0_age_blocks.csv"
CHECKPOINTS = RESULTS / "age_checkpoints"

N = 512
RATE = 1.0
S_CRIT = 0.07
DELTA = 0.06
AGE_MAX = 2000.0
CHUNK = 100.0
#: block edges [time units]: short blocks while the start relaxes, then every 10
BLOCK_EDGES = tuple([0.0, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0] + [float(t) for t in range(20, 100001, 10)])
#: pace of each seed: seed s is advanced when its age x PACE[s] is the smallest
PACE = {0: 1.0, 1: 2.0}

STATES = ([(0.75, t, "auto") for t in (0.05, 0.12, 0.25, 0.3, 0.5)]
          + [(phi, t, "auto") for phi in (0.6, 0.8, 0.85) for t in (0.12, 0.25)]
          + [(0.8, t, "random") for t in (0.12, 0.25)])
#: (phi, rate-5 target, target of the rate-1 state of about the same T_x)
RATE_PAIRS = ((0.75, 0.235, 0.3), (0.75, 0.285, 0.5), (0.8, 0.22, 0.25), (0.8, 0.2, 0.25))
#: (phi, T_target, init, thermostat rate): the rate-5 states of :data:`RATE_PAIRS`
RATE_STATES = [(phi, t5, "auto", 5.0) for phi, t5, _ in RATE_PAIRS]
SEEDS = (0, 1)

FIELDS = ("run", "phi", "T_target", "init", "seed", "n", "thermostat_rate", "bridge", "n_steps", "s_crit",
          "t_start", "t_end", "K", "K_end", "T_x", "T_sum", "P", "P_xx", "P_yy", "P_xy", "lcf_end", "psi6_end",
          "formations", "ruptures", "events", "collisions", "max_overlap", "wall_s")


def run_id(phi, t, init, seed, rate=RATE) -> str:
    return f"phi{phi:g}_T{t:g}_{init}_s{seed}" + ("" if rate == RATE else f"_r{rate:g}")


def runs():
    """Every run of the study: dicts with run, phi, T_target, init, seed, rate."""
    states = [(phi, t, init, RATE) for (phi, t, init) in STATES] + list(RATE_STATES)
    return [dict(run=run_id(phi, t, init, s, rate), phi=phi, T_target=t, init=init, seed=s, rate=rate)
            for s in SEEDS for (phi, t, init, rate) in states]


def _new_sim(r):
    from wetgran.md import Simulation
    return Simulation(n=N, phi=r["phi"], temperature=r["T_target"], s_crit=S_CRIT, delta=DELTA,
                      thermostat_rate=r.get("rate", RATE), seed=r["seed"], bridge="constant-force", n_steps=MD_N_STEPS,
                      init=r["init"])


def advance(r: dict, ckpt: str | None, target: float, out_ckpt: str) -> list[dict]:
    """Advance run ``r`` from its checkpoint (or from creation) to age ``target``, block by
    block; save the end state to ``out_ckpt``; return the block rows.  Runs in a worker."""
    from wetgran.md import Simulation
    from wetgran.md.analysis import Hexatic
    sim = Simulation.load(ckpt) if ckpt else _new_sim(r)
    rows = []
    edges = [e for e in BLOCK_EDGES if e > sim.time + 1e-9 and e <= target + 1e-9]
    for e in edges:
        t0, w0 = sim.time, time.perf_counter()
        sim.reset_measurements()
        sim.run(time=e - sim.time)
        o = sim.observables()
        _, sizes = sim.clusters()
        pt = o["pressure_tensor"]
        rows.append(dict(run=r["run"], phi=r["phi"], T_target=r["T_target"], init=r["init"], seed=r["seed"], n=N,
                         thermostat_rate=r.get("rate", RATE), bridge=o["bridge"], n_steps=o["n_steps"], s_crit=S_CRIT,
                         t_start=t0, t_end=sim.time, K=o["bridges_per_particle"],
                         K_end=o["bridges_per_particle_instant"], T_x=o["temperature"], T_sum=o["temperature_sum"],
                         P=o["pressure"], P_xx=pt[0][0], P_yy=pt[1][1], P_xy=pt[0][1],
                         lcf_end=float(sizes.max() / sim.n), psi6_end=Hexatic().compute(sim).order,
                         formations=o["bridge_formations"], ruptures=o["ruptures"], events=o["events"],
                         collisions=o["collisions"], max_overlap=o["max_overlap"],
                         wall_s=time.perf_counter() - w0))
    sim.save(out_ckpt)
    return rows


# ------------------------------------------------------------------ the campaign
def _pace(r: dict) -> float:
    return PACE[r["seed"]]


def _spec() -> campaign_.Campaign:
    # built at call time from the module's names (the tests shrink them)
    return campaign_.Campaign("s0_age", runs, advance, FIELDS, BLOCKS_CSV, CHECKPOINTS, CHUNK, _pace)


def read_blocks(path: Path | None = None) -> list[dict]:
    """The block rows; a torn last line (a write cut short) is dropped."""
    return campaign_.read_rows(Path(path) if path is not None else BLOCKS_CSV)


def ages(repair: bool = True) -> dict[str, float]:
    """Age [time units] of every run's checkpoint (see :func:`validation.campaign.ages`)."""
    return campaign_.ages(_spec(), repair)


def campaign(workers: int = 2, until: float = AGE_MAX, hours: float | None = None) -> None:
    campaign_.run(_spec(), workers, until, hours)


def main(argv=None) -> int:
    return campaign_.main(_spec, argv, prog="python -m validation.s0_age", workers=2, until=AGE_MAX)


if __name__ == "__main__":
    sys.exit(main())

"""Study 6b: coexistence in long slab boxes, fixed-length runs with their profile history.

Each run is one slab box followed from creation to ``AGE_MAX`` time units with no early stop;
every chunk of :data:`CHUNK` time units is measured by :func:`wetgran.md.coexist.measure`
(profile phi(x) in the slab's frame, its two-interface tanh fit, per-phase temperatures, normal
and tangential pressure, |psi_6| and mobility of the dense phase, :data:`BLOCKS` blocks per
chunk), so that separation, stationarity and the room for the interfaces are decided afterwards
from the whole history (``s6_slabs_report``), never by the run itself.

Model: constant-force bridges (the paper's model) on the converged staircase
``n_steps = wetgran.tolerances.MD_N_STEPS``, s_crit = 0.07, polydispersity 0.06, Andersen
thermostat at rate 1 per particle per unit time, mean packing fraction :data:`PHI_MEAN`,
aspect Lx/Ly = 6 (N = 2048: 166 x 28 d; N = 4096: 235 x 39 d).  Three starts: ``slab`` (a
disordered dense slab at phi 0.70 next to a gas at 0.03, which dissolves above the critical
point), ``mixed`` (a homogeneous fluid at the mean packing fraction, which condenses
inside the spinodal) and ``loose`` (a dense slab started at phi :data:`PHI_LOOSE`, below the
coexisting liquid's density, so that the dense branch is approached from below as well as from
the ``slab`` start's 0.70 above): near the top each state is reached from both sides.

Resumable and interruptible through :mod:`validation.campaign` (checkpoints under
``results/slab_checkpoints/``, kept in git with the rows; rows in ``results/raw/s6_slabs_chunks.csv``).

    nice -n 19 python -m validation.s6_slabs --workers 1 [--until 4000] [--hours 2]
    python -m validation.s6_slabs --status

Columns of a chunk row: run, n, aspect, phi_mean, T_target, start, seed, thermostat_rate,
bridge, n_steps, s_crit, t_start, t_end [time units]; phi_gas, phi_gas_err, phi_dense,
phi_dense_err (tanh plateaus, errors over the chunk's blocks) [-]; T_gas, T_gas_sum, T_dense,
T_dense_sum (T_x = m<v_x^2> and T_sum = <m v.v> of each phase), T_box [E_cb]; P_xx, P_xx_err,
P_yy [E_cb/d^2]; xi (tanh width), half_width (slab half-width h) [d]; psi6_dense,
dense_diffusion [d^2/time]; K (bridges per disc); profile (phi of each 1-d bin across the box in
the slab's frame, ';'-joined); events, wall_s.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

from wetgran.tolerances import MD_N_STEPS

from . import campaign as campaign_

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
CHUNKS_CSV = RESULTS / "raw" / "s6_slabs_chunks.csv"
CHECKPOINTS = RESULTS / "slab_checkpoints"

RATE = 1.0
S_CRIT = 0.07
DELTA = 0.06
ASPECT = 6.0
PHI_MEAN = 0.35
AGE_MAX = 4000.0
CHUNK = 100.0
BLOCKS = 4
#: (N, T_target, start, seed): every temperature at both sizes from a slab; at the top two
#: temperatures a second seed and the homogeneous (condensing) start at N = 2048; above them
#: (target 0.45, where a box of N = 1024 still held a density contrast) a slab and a homogeneous
#: start at N = 2048; hotter still (targets 0.55, 0.7 and 1.0) a slab each at N = 2048, to look for the
#: temperature at which a slab dissolves and so bound the top from above; a loose slab at the
#: binodal point's target 0.3 and at the top's 0.45
#: (N = 2048), to reach the dense branch from below; a homogeneous start at the two lowest
#: targets (N = 2048), to see whether the fluid condenses where the slabs hold the longest; the
#: hottest slab at N = 4096 as well, so that the upper end of the top is bounded at the largest size
#: (run to age 9000, beyond AGE_MAX: it dissolved only by about 4600, docs/validation.md, study 6b);
#: homogeneous starts colder than every slab (targets 0.12 and 0.18, box T_x 0.117 and 0.161:
#: T_sum below and just above the paper's T_c = 0.273), to see whether the fluid condenses there
T_GRID = (0.25, 0.3, 0.34, 0.38)
T_TOP = (0.34, 0.38)
T_ABOVE = 0.45
T_HOT = (0.55, 0.7, 1.0)
T_LOOSE = (0.3, 0.45)
T_MIXED_LOW = (0.25, 0.3)
T_MIXED_COLD = (0.12, 0.18)
#: the loose start's dense slab [-] (the coexisting liquid is at 0.63-0.69 at targets 0.25-0.45)
PHI_LOOSE = 0.58
STATES = ([(2048, t, "slab", 0) for t in T_GRID]
          + [(2048, t, "slab", 1) for t in T_TOP]
          + [(2048, t, "mixed", 0) for t in T_TOP]
          + [(4096, t, "slab", 0) for t in T_GRID]
          + [(2048, T_ABOVE, "slab", 0), (2048, T_ABOVE, "mixed", 0)]
          + [(2048, t, "slab", 0) for t in T_HOT]
          + [(2048, t, "loose", 0) for t in T_LOOSE]
          + [(2048, t, "mixed", 0) for t in T_MIXED_LOW]
          + [(4096, T_HOT[-1], "slab", 0)]
          + [(2048, t, "mixed", 0) for t in T_MIXED_COLD])
#: the pace of each size (a run is advanced when its age x pace is the smallest): N = 4096 costs
#: twice as much per time unit, so it advances at half the pace
PACE = {2048: 1.0, 4096: 2.0}

FIELDS = ("run", "n", "aspect", "phi_mean", "T_target", "start", "seed", "thermostat_rate", "bridge",
          "n_steps", "s_crit", "t_start", "t_end", "phi_gas", "phi_gas_err", "phi_dense", "phi_dense_err",
          "T_gas", "T_gas_sum", "T_dense", "T_dense_sum", "T_box", "P_xx", "P_xx_err", "P_yy", "xi",
          "half_width", "psi6_dense", "dense_diffusion", "K", "profile", "events", "wall_s")


def run_id(n, t, start, seed) -> str:
    return f"N{n}_T{t:g}_{start}_s{seed}"


def runs():
    """Every run of the study: dicts with run, n, T_target, start, seed."""
    return [dict(run=run_id(n, t, start, s), n=n, T_target=t, start=start, seed=s)
            for (n, t, start, s) in STATES]


def new_sim(r):
    """The run's initial state (see the module docstring)."""
    from wetgran.md import Simulation
    from wetgran.md.coexist import slab_simulation
    if r["start"] in ("slab", "loose"):
        extra = {"phi_slab": PHI_LOOSE} if r["start"] == "loose" else {}
        return slab_simulation(n=r["n"], temperature=r["T_target"], s_crit=S_CRIT, aspect=ASPECT,
                               phi=PHI_MEAN, seed=r["seed"], bridge="constant-force", n_steps=MD_N_STEPS,
                               delta=DELTA, thermostat_rate=RATE, **extra)
    if r["start"] == "mixed":
        return Simulation(n=r["n"], phi=PHI_MEAN, temperature=r["T_target"], s_crit=S_CRIT, delta=DELTA,
                          thermostat_rate=RATE, aspect=ASPECT, seed=r["seed"], bridge="constant-force",
                          n_steps=MD_N_STEPS)
    raise ValueError(f"start must be 'slab', 'loose' or 'mixed', got {r['start']!r}")


def _f(x) -> float:
    x = float(x)
    return x if math.isfinite(x) else float("nan")


def advance(r: dict, ckpt: str | None, target: float, out_ckpt: str) -> list[dict]:
    """Advance run ``r`` from its checkpoint (or from creation) to age ``target`` chunk by chunk,
    measuring each chunk; save the end state to ``out_ckpt``; return the chunk rows."""
    from wetgran.md import Simulation
    from wetgran.md.coexist import measure
    sim = Simulation.load(ckpt) if ckpt else new_sim(r)
    rows = []
    while sim.time < target - 1e-9:
        t0, w0 = sim.time, time.perf_counter()
        span = min(CHUNK, target - sim.time)
        m = measure(sim, time=span, equilibrate=0.0, blocks=BLOCKS)
        o = sim.observables()
        rows.append(dict(
            run=r["run"], n=sim.n, aspect=ASPECT, phi_mean=PHI_MEAN, T_target=r["T_target"], start=r["start"],
            seed=r["seed"], thermostat_rate=RATE, bridge=o["bridge"], n_steps=o["n_steps"], s_crit=S_CRIT,
            t_start=t0, t_end=sim.time, phi_gas=_f(m.phi_gas), phi_gas_err=_f(m.phi_gas_err),
            phi_dense=_f(m.phi_dense), phi_dense_err=_f(m.phi_dense_err), T_gas=_f(m.temperature_gas),
            T_gas_sum=_f(m.temperature_gas_sum), T_dense=_f(m.temperature_dense),
            T_dense_sum=_f(m.temperature_dense_sum), T_box=_f(m.temperature), P_xx=_f(m.pressure_normal),
            P_xx_err=_f(m.pressure_normal_err), P_yy=_f(m.pressure_tangential), xi=_f(m.interface_width),
            half_width=_f(m.slab_half_width), psi6_dense=_f(m.psi6_dense), dense_diffusion=_f(m.dense_diffusion),
            K=_f(m.bridges_per_particle), profile=";".join(f"{v:.4f}" for v in m.profile_phi),
            events=int(m.events), wall_s=time.perf_counter() - w0))
    sim.save(out_ckpt)
    return rows


# ------------------------------------------------------------------ the campaign
def _pace(r: dict) -> float:
    return PACE[r["n"]]


def _spec() -> campaign_.Campaign:
    return campaign_.Campaign("s6_slabs", runs, advance, FIELDS, CHUNKS_CSV, CHECKPOINTS, CHUNK, _pace)


def read_chunks(path: Path | None = None) -> list[dict]:
    return campaign_.read_rows(Path(path) if path is not None else CHUNKS_CSV)


def ages(repair: bool = True) -> dict[str, float]:
    return campaign_.ages(_spec(), repair)


def campaign(workers: int = 1, until: float = AGE_MAX, hours: float | None = None) -> None:
    campaign_.run(_spec(), workers, until, hours)


def main(argv=None) -> int:
    return campaign_.main(_spec, argv, prog="python -m validation.s6_slabs", workers=1, until=AGE_MAX)


if __name__ == "__main__":
    sys.exit(main())

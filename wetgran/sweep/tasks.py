"""Task functions run by the sweep workers, one call per grid point.

Every task takes a ``params`` dict and returns a flat dict of results (numbers, strings,
bools).  They are module-level functions so that any dask worker can import them.

* :func:`md_run` -- a driven (Andersen thermostat) or NVE run of the MD engine: equilibrate,
  then ``blocks`` measurement blocks; block-averaged observables with their standard errors.
* :func:`md_free_cooling` -- free cooling from a hot state until the bridge network freezes.
* :func:`_echo_task` -- a stand-in used ONLY by the unit tests of the sweep machinery.

Further tasks are added by name with :func:`register_task` (the validation studies' tasks:
``validation.tasks``) or named as ``"module:function"``; :data:`TASKS` resolves both.
"""
from __future__ import annotations

import importlib
import math
import os
import time
from collections.abc import Mapping

import numpy as np

from .. import stats
from ..tolerances import MD_N_STEPS

#: observables averaged over blocks (time-weighted) and given a standard error ``<name>_err``
BLOCK_MEAN = ("temperature", "temperature_sum", "pressure", "compressibility", "bridges_per_particle")
#: observables summed over blocks (event counters)
BLOCK_SUM = ("events", "collisions", "bridge_formations", "steps_in", "steps_out", "reflections", "ruptures",
             "thermostat_kicks", "cell_crossings", "stale_events", "time_measured")
#: observables taken from the state at the end of the run
FINAL = ("time", "temperature_instant", "bridges_per_particle_instant", "bridges", "bond_overflows",
         "kinetic_energy", "potential_energy", "dissipated_energy", "thermostat_work", "energy_drift", "max_overlap")

#: MD parameters a grid may set, with defaults (passed to wetgran.md.Simulation)
#: (bridge: "constant-force" with the converged staircase MD_N_STEPS, the paper's model; dry
#: points are normalised to bridge = "none" by the grid expansion)
MD_DEFAULTS = dict(n=256, phi=0.5, temperature=1.0, s_crit=0.07, seed=0, dry=False, delta=0.06,
                   thermostat_rate=1.0, free_cooling=False, bridge="constant-force", n_steps=MD_N_STEPS,
                   mass_scaling=False)
#: run-control parameters of md_run, with defaults
RUN_DEFAULTS = dict(events=200_000, blocks=10, equilibrate=50_000)


_ENGINE_HASH = None


def engine_hash() -> str:
    """12-hex SHA-1 of the MD engine's sources (wetgran/md/*.py) as loaded by this process."""
    global _ENGINE_HASH
    if _ENGINE_HASH is None:
        import hashlib
        from pathlib import Path

        import wetgran.md as md
        h = hashlib.sha1()
        for f in sorted(Path(md.__file__).parent.glob("*.py")):
            h.update(f.name.encode())
            h.update(f.read_bytes())
        _ENGINE_HASH = h.hexdigest()[:12]
    return _ENGINE_HASH


def make_sim(p):
    """The :class:`wetgran.md.Simulation` of a grid point ``p`` (every key of MD_DEFAULTS)."""
    return _make_sim(p)


def model_used(sim) -> dict:
    """The bridge model a run actually used, as result columns (``bridge_used``, ``n_steps_used``)."""
    return _model(sim)


def _make_sim(p):
    from wetgran.md import Simulation
    kw = {k: p[k] for k in MD_DEFAULTS}
    if kw["free_cooling"] and not kw["thermostat_rate"]:
        kw["thermostat_rate"] = 0.0
    if kw["dry"]:
        kw["bridge"], kw["n_steps"] = None, None
    if p.get("init", "auto") != "auto":
        kw["init"] = p["init"]     # not in MD_DEFAULTS: old rows' keys stay valid
    return Simulation(**kw)


def model_params(params: dict) -> dict:
    """``bridge`` and ``n_steps`` of a grid point, resolved from what the point *gives*.

    Dry points get ``bridge = "none"`` (``n_steps`` 1, unused); wet points the named model
    (default constant force) with its default staircase (MD_N_STEPS, or 1 for the square well).
    Raises ValueError for a contradictory pair (e.g. square-well with n_steps 8).
    """
    from wetgran.md.bridge_model import resolve_bridge
    if bool(params.get("dry", MD_DEFAULTS["dry"])):
        return {"bridge": "none", "n_steps": 1}
    b, k = resolve_bridge(params.get("bridge"), params.get("n_steps"))
    return {"bridge": b, "n_steps": k}


def _model(sim) -> dict:
    """The bridge model a run actually used (recorded in every result row)."""
    return {"bridge_used": sim.bridge, "n_steps_used": sim.n_steps}


def _cluster_stats(sim, sizes=None):
    """Cluster statistics of the bridge network (``sizes``: the cluster sizes of the current
    state when already known)."""
    if sizes is None:
        _, sizes = sim.clusters()
    return {"n_clusters": int(sizes.size), "largest_cluster_fraction": float(sizes.max() / sim.n),
            "mean_cluster_size": float(np.sum(sizes**2) / np.sum(sizes))}  # weight-averaged size


def local_density_spread(sim, cell: float = 4.0) -> float:
    """Standard deviation of the coarse-grained packing fraction on a grid of ~``cell`` d squares.

    Disc areas are binned by centre; a homogeneous fluid gives a small spread, cluster
    segregation (dense clusters + gas) a large one.
    """
    snap = sim.snapshot()
    Lx, Ly = snap["box"]
    mx, my = max(1, int(Lx // cell)), max(1, int(Ly // cell))
    pos = snap["positions"]
    ix = np.minimum((pos[:, 0] / Lx * mx).astype(int), mx - 1)
    iy = np.minimum((pos[:, 1] / Ly * my).astype(int), my - 1)
    area = np.bincount(ix * my + iy, weights=np.pi * snap["diameters"] ** 2 / 4, minlength=mx * my)
    return float(np.std(area / (Lx * Ly / (mx * my))))


def md_run(params: dict) -> dict:
    """One MD run: equilibrate, then measure in ``blocks`` blocks.

    Run length by events (``equilibrate`` events, then ``events`` events) or, when
    ``measure_time`` is given, by simulated time (``equilibrate_time`` then ``measure_time``
    time units) -- the fair choice when comparing bridge models whose event rates differ.
    Returns the window means of :data:`BLOCK_MEAN` with honest errors ``*_err`` (standard
    error of the block means times sqrt(g), their statistical inefficiency), the window's
    counters :data:`BLOCK_SUM`, the final-state values :data:`FINAL`, the shear stress
    ``pressure_xy`` with its error, cluster statistics of the bridge network and the global
    hexatic order ``psi6`` (wet runs; the largest cluster fraction also per block, with its
    error), the block series and stationarity columns of
    :meth:`wetgran.md.blocks.BlockRecorder.summary` (``age_start``, ``age``, ``*_drift``,
    ``*_drift_sigma``, ``K_balance``, ``stationary``, ...), the initialisation method, the
    bridge model used and the engine's events_per_second.
    """
    p = {**MD_DEFAULTS, **RUN_DEFAULTS, **params, **model_params(params)}
    t0 = time.perf_counter()
    sim = _make_sim(p)
    t_init = time.perf_counter() - t0
    by_time = p.get("measure_time") is not None
    ev_eq = 0
    if by_time:
        if p.get("equilibrate_time"):
            ev_eq = sim.run(time=float(p["equilibrate_time"]))
    elif p["equilibrate"]:
        ev_eq = sim.run(events=int(p["equilibrate"]))
    blocks = int(p["blocks"])
    per = max(1, int(p["events"]) // blocks)
    from wetgran.md.blocks import BlockRecorder
    sim.reset_measurements()
    rec = BlockRecorder(sim)
    t1 = time.perf_counter()
    for _ in range(blocks):
        if by_time:
            sim.run(time=float(p["measure_time"]) / blocks)
        else:
            sim.run(events=per)
        rec.record()
    series = rec.series()
    t_meas = time.perf_counter() - t1
    whole = sim.observables()
    summary = rec.summary()

    def err(k):
        """The honest error of observable k's block means (the summary's; K of a dry run: 0)."""
        key = f"{k}_honest_err"
        return summary[key] if key in summary else stats.honest_error(series[k])
    out = {}
    for k, name in (("T_x", "temperature"), ("P", "pressure"), ("K", "bridges_per_particle")):
        out[name], out[name + "_err"] = whole[name], err(k)
    out["temperature_sum"], out["temperature_sum_err"] = 2 * out["temperature"], 2 * out["temperature_err"]
    out["compressibility"] = whole["compressibility"]
    out["compressibility_err"] = out["compressibility"] * out["pressure_err"] / abs(out["pressure"]) \
        if out["pressure"] else float("nan")
    for k in BLOCK_SUM:
        out[k] = whole[k]
    last = whole
    for k in FINAL:
        out[k] = last[k]
    pt = np.asarray(whole["pressure_tensor"])
    out["pressure_xx"], out["pressure_yy"], out["pressure_xy"] = float(pt[0, 0]), float(pt[1, 1]), float(pt[0, 1])
    out["pressure_xy_err"] = err("P_xy")
    out.update(summary)
    out["box_x"], out["box_y"] = last["box"]
    out["phi_actual"] = last["phi"]
    out["init_method"] = getattr(sim, "init_method", "")
    if not p["dry"]:
        out.update(_cluster_stats(sim, rec.cluster_sizes))
        w = np.diff(np.r_[series["t_start"][:1], series["t_end"]])
        out["largest_cluster_fraction_mean"] = stats.mean_sem(series["lcf"], w)[0]
        out["largest_cluster_fraction_err"] = err("lcf")
        from wetgran.md.analysis import Hexatic
        out["psi6"] = Hexatic().compute(sim).order
    out["phi_local_std"] = local_density_spread(sim)
    out["engine_hash"] = engine_hash()
    out.update(_model(sim))
    out["events_equilibrate"] = int(ev_eq if by_time else p["equilibrate"])
    out["events_per_second"] = out["events"] / t_meas if t_meas > 0 else float("nan")
    out["events_per_time"] = out["events"] / out["time_measured"] if out["time_measured"] > 0 else float("nan")
    out["wall_init"] = t_init
    return out


def md_free_cooling(params: dict) -> dict:
    """Free cooling of a wet system from ``temperature`` (default 50 E_cb) until it freezes.

    The run proceeds in chunks of ``chunk`` events per particle (or, with ``chunk_time``, of that
    many time units: the fair window for staircases whose event rate grows with n_steps; the
    constant-force staircase makes 16 times more events per time unit than the square well, so an
    event-based window would be 16 times shorter in time).  It is *frozen* when, over
    the last ``window`` chunks, there was no rupture and the instantaneous bridge
    coordination changed by less than ``tol`` (relative), or stops at ``max_events``
    (``frozen`` = False).  Returns the final K (bridges per particle), its mean over the last
    window with the spread, T at the end, cluster statistics and event counts.
    """
    p = {**MD_DEFAULTS, "temperature": 50.0, "free_cooling": True, "thermostat_rate": 0.0,
         "chunk": 20, "window": 5, "tol": 2e-3, "max_events": 20_000_000, **params, **model_params(params)}
    p["free_cooling"] = True
    sim = _make_sim(p)
    n = sim.n
    chunk = int(p["chunk"]) * n
    chunk_time = p.get("chunk_time")
    hist_k, hist_r = [], []
    frozen = False
    total = 0
    t_half = float("nan")
    while total < int(p["max_events"]):
        sim.reset_measurements()
        total += sim.run(time=float(chunk_time)) if chunk_time else sim.run(events=chunk)
        o = sim.observables()
        hist_k.append(o["bridges_per_particle_instant"])
        hist_r.append(o["ruptures"])
        if math.isnan(t_half) and o["temperature_instant"] < 0.5:
            t_half = sim.time
        wdw = int(p["window"])
        if len(hist_k) > wdw:
            ks = np.array(hist_k[-wdw - 1:])
            if sum(hist_r[-wdw:]) == 0 and (ks.max() - ks.min()) <= float(p["tol"]) * max(ks.mean(), 1e-12):
                frozen = True
                break
    o = sim.observables()
    ks = np.array(hist_k[-int(p["window"]):])
    out = {"K_final": float(hist_k[-1]), "K_window_mean": float(ks.mean()), "K_window_spread": float(ks.max() - ks.min()),
           "frozen": frozen, "events": total, "chunks": len(hist_k), "time": sim.time,
           "temperature_final": o["temperature_instant"], "time_to_T_half": t_half,
           "energy_drift": o["energy_drift"], "max_overlap": o["max_overlap"], "bond_overflows": o["bond_overflows"],
           "engine_hash": engine_hash(), **_model(sim)}
    out.update(_cluster_stats(sim))
    return out


def _echo_task(params: dict) -> dict:
    """Stand-in task for the unit tests of the sweep machinery ONLY (not a simulation).

    Returns ``x = phi * temperature`` and the worker's pid; ``fail=True`` raises, ``sleep``
    waits that many seconds.
    """
    if params.get("sleep"):
        time.sleep(float(params["sleep"]))
    if params.get("fail"):
        raise RuntimeError("echo task asked to fail")
    return {"x": float(params.get("phi", 0.0)) * float(params.get("temperature", 0.0)), "pid": os.getpid()}


#: environment variable carrying the registered tasks ("name=module:function;...") to the
#: worker processes a sweep starts
TASKS_ENV = "WETGRAN_SWEEP_TASKS"


def _resolve_ref(ref: str):
    module, _, name = ref.partition(":")
    if not module or not name:
        raise KeyError(ref)
    try:
        obj = importlib.import_module(module)
    except ImportError as exc:
        raise KeyError(f"{ref} ({exc})") from None
    for part in name.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            raise KeyError(ref)
    if not callable(obj):
        raise KeyError(ref)
    return obj


class TaskTable(Mapping):
    """The tasks a sweep can run, by name: the generic ones of this module, the ones added by
    :func:`register_task` (in this process, or in the process that started this worker:
    :data:`TASKS_ENV`), and any ``"module:function"`` reference (imported on first use)."""

    def __init__(self, builtin: dict):
        self._tasks = dict(builtin)

    def _env(self) -> dict:
        out = {}
        for item in os.environ.get(TASKS_ENV, "").split(";"):
            name, _, ref = item.partition("=")
            if name and ref:
                out[name] = ref
        return out

    def __getitem__(self, name):
        if name in self._tasks:
            return self._tasks[name]
        ref = self._env().get(name, name if isinstance(name, str) and ":" in name else None)
        if ref is None:
            raise KeyError(name)
        fn = _resolve_ref(ref)
        self._tasks[name] = fn
        return fn

    def __contains__(self, name):
        try:
            self[name]
        except KeyError:
            return False
        return True

    def __iter__(self):
        return iter(dict.fromkeys([*self._tasks, *self._env()]))

    def __len__(self):
        return len(list(iter(self)))

    def register(self, name: str, task) -> None:
        """Run ``task`` (a function params -> dict, or a ``"module:function"`` reference) as
        ``name``; a module-level function is also announced to the sweep's worker processes
        (through :data:`TASKS_ENV`), which import it from its module."""
        if not isinstance(name, str) or not name or any(c in name for c in ";=:"):
            raise ValueError(f"task name must be a non-empty string without ';', '=' or ':', got {name!r}")
        if isinstance(task, str):
            ref = task
            fn = _resolve_ref(ref)
        elif callable(task):
            fn = task
            mod, qual = getattr(task, "__module__", None), getattr(task, "__qualname__", "")
            ref = f"{mod}:{qual}" if mod and mod != "__main__" and "<" not in qual else None
        else:
            raise ValueError(f"task {name!r} must be a function or a 'module:function' reference")
        if name in self._tasks and self._tasks[name] is not fn:
            raise ValueError(f"task {name!r} is already registered as another function")
        self._tasks[name] = fn
        if ref is not None:
            env = {**self._env(), name: ref}
            os.environ[TASKS_ENV] = ";".join(f"{k}={v}" for k, v in env.items())


#: every task by name (generic ones here; study tasks register themselves, e.g. validation.tasks)
TASKS = TaskTable({"md": md_run, "free_cooling": md_free_cooling, "_echo": _echo_task})


def register_task(name: str, task) -> None:
    """Make ``task`` runnable by the sweep as ``name`` (:meth:`TaskTable.register`)."""
    TASKS.register(name, task)

"""Task functions run by the sweep workers, one call per grid point.

Every task takes a ``params`` dict and returns a flat dict of results (numbers, strings,
bools).  They are module-level functions so that any dask worker can import them.

* :func:`md_run` -- a driven (Andersen thermostat) or NVE run of the MD engine: equilibrate,
  then ``blocks`` measurement blocks; block-averaged observables with their standard errors.
* :func:`md_free_cooling` -- free cooling from a hot state until the bridge network freezes.
* :func:`md_contact_slope` -- dry g(s) near contact and the slope Z = -g'(0)/(phi g(0)^2) (snapshots).
* :func:`md_contact_slope_hist` -- the same from the in-kernel time-averaged pair histogram.
* :func:`_echo_task` -- a stand-in used ONLY by the unit tests of the sweep machinery.
"""
from __future__ import annotations

import math
import os
import time

import numpy as np

from .. import stats
from ..tolerances import MD_N_STEPS

#: observables averaged over blocks (time-weighted) and given a standard error ``<name>_err``
BLOCK_MEAN = ("temperature", "temperature_sum", "pressure", "compressibility", "bridges_per_particle")
#: observables summed over blocks (event counters)
BLOCK_SUM = ("events", "collisions", "bridge_formations", "steps_in", "steps_out", "reflections", "ruptures",
             "thermostat_kicks", "cell_crossings", "stale_events", "elapsed", "time_measured")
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


def _block_stats(values, weights):
    """(time-weighted mean, honest error SEM x sqrt(g)) of block means (:mod:`wetgran.stats`)."""
    mean, _ = stats.mean_sem(values, weights)
    v = np.asarray(values, float)
    return mean, stats.honest_error(v[np.isfinite(v)])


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


def _cluster_stats(sim):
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
    w = np.diff(np.r_[series["t_start"][:1], series["t_end"]])
    out = {}
    for k, name in (("T_x", "temperature"), ("P", "pressure"), ("K", "bridges_per_particle")):
        out[name], out[name + "_err"] = whole[name], _block_stats(series[k], w)[1]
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
    out["pressure_xy_err"] = _block_stats(series["P_xy"], w)[1]
    out.update(rec.summary())
    out["box_x"], out["box_y"] = last["box"]
    out["phi_actual"] = last["phi"]
    out["init_method"] = getattr(sim, "init_method", "")
    if not p["dry"]:
        out.update(_cluster_stats(sim))
        out["largest_cluster_fraction_mean"], out["largest_cluster_fraction_err"] = _block_stats(series["lcf"], w)
        from wetgran.md.hexatic import global_psi6
        out["psi6"] = global_psi6(sim)
    out["phi_local_std"] = local_density_spread(sim)
    out["engine_hash"] = engine_hash()
    out.update(_model(sim))
    out["events_equilibrate"] = int(ev_eq if by_time else p["equilibrate"])
    out["events_per_second"] = out["events"] / t_meas if t_meas > 0 else float("nan")
    out["events_per_time"] = out["events"] / out["elapsed"] if out["elapsed"] > 0 else float("nan")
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


def fit_contact_slope(s, g, counts, phi, s_fit, g0=None):
    """Weighted quadratic fit of ln g(s) on s < s_fit: returns (g0, g'(0), Z = -g'(0)/(phi g0^2)).

    With ``g0`` given (e.g. the contact value from the pressure) the intercept is fixed and only
    slope and curvature are fitted, which removes the intercept-slope correlation.
    """
    s = np.asarray(s, float)
    g = np.asarray(g, float)
    c = np.asarray(counts, float)
    sel = (s < s_fit) & (c > 0)
    w = np.sqrt(c[sel])  # relative Poisson error of g is 1/sqrt(count): weight of ln g
    y = np.log(g[sel])
    if g0 is None:
        A = np.vstack([np.ones(sel.sum()), s[sel], s[sel] ** 2]).T
        coef, *_ = np.linalg.lstsq(A * w[:, None], y * w, rcond=None)
        g0 = math.exp(coef[0])
        slope = coef[1]
    else:
        A = np.vstack([s[sel], s[sel] ** 2]).T
        coef, *_ = np.linalg.lstsq(A * w[:, None], (y - math.log(g0)) * w, rcond=None)
        slope = coef[0]
    dg0 = slope * g0
    return g0, dg0, -dg0 / (phi * g0 * g0)


def md_contact_slope(params: dict) -> dict:
    """Dry g(s) near contact from ``samples`` snapshots ``dt`` apart, in ``blocks`` blocks.

    Z = -g'(0)/(phi g(0)^2) (DefinitionZ) per block from a weighted quadratic fit of ln g(s)
    on s < ``s_fit``, two ways: ``Z`` with a free intercept, ``Z_fixed`` with g(0) fixed to the
    block's contact value from the pressure, g_c = (P/(nT) - 1)/(2 phi) (exact for hard discs,
    monodisperse); mean and SEM over blocks.
    """
    p = {**MD_DEFAULTS, "dry": True, "free_cooling": True, "delta": 0.0, "temperature": 1.0, "equilibrate": 100_000,
         "samples": 2000, "blocks": 10, "dt": 0.3, "s_max": 0.4, "bins": 40, "s_fit": 0.25, **params}
    p["dry"] = True
    p.update(model_params(p))
    sim = _make_sim(p)
    sim.run(events=int(p["equilibrate"]))
    n = sim.n
    edges = np.linspace(0.0, p["s_max"], int(p["bins"]) + 1)
    sc = 0.5 * (edges[1:] + edges[:-1])
    Lx, Ly = sim.box
    phi = sim.phi
    per = max(1, int(p["samples"]) // int(p["blocks"]))
    sum_sig = (n - 1) * float(np.sum(sim._st.diam))
    ideal1 = np.pi * np.diff(edges) / (Lx * Ly) * (n * (n - 1) * sc + sum_sig)
    hist_tot = np.zeros(sc.size)
    zs, zfs, g0s, gvs, comps = [], [], [], [], []
    events = 0
    for _ in range(int(p["blocks"])):
        sim.reset_measurements()
        hist = np.zeros(sc.size)
        for _ in range(per):
            events += sim.advance(float(p["dt"]))
            _, s = sim._near_pairs(float(p["s_max"]))
            hist += np.histogram(s, bins=edges)[0]
        o = sim.observables()
        gv = (o["compressibility"] - 1.0) / (2.0 * phi)
        g0, _, z = fit_contact_slope(sc, hist / (ideal1 * per), hist, phi, float(p["s_fit"]))
        _, _, zf = fit_contact_slope(sc, hist / (ideal1 * per), hist, phi, float(p["s_fit"]), g0=gv)
        zs.append(z)
        zfs.append(zf)
        g0s.append(g0)
        gvs.append(gv)
        comps.append(o["compressibility"])
        hist_tot += hist
    nb = len(zs)
    g_all = hist_tot / (ideal1 * per * nb)

    o = sim.observables()
    out = {"Z": float(np.mean(zs)), "Z_err": stats.sem(zs), "Z_fixed": float(np.mean(zfs)), "Z_fixed_err": stats.sem(zfs),
           "g0_fit": float(np.mean(g0s)), "g0_fit_err": stats.sem(g0s), "compressibility": float(np.mean(comps)),
           "compressibility_err": stats.sem(comps), "temperature": o["temperature"],
           "g_c_virial": float(np.mean(gvs)), "g_c_virial_err": stats.sem(gvs), "phi_actual": phi,
           "pairs_counted": int(hist_tot.sum()), "events": events + int(p["equilibrate"]),
           "energy_drift": o["energy_drift"], "max_overlap": o["max_overlap"], "engine_hash": engine_hash(),
           "g_of_s": " ".join(f"{x:.5f}" for x in g_all)}
    return out


def md_contact_slope_hist(params: dict) -> dict:
    """Dry g(s) near contact from the in-kernel pair histogram
    (:meth:`wetgran.md.Simulation.start_pair_histogram`), in ``blocks`` blocks of ``block_time``
    time units each; no snapshots.

    Two estimators of g(s): the exact time average (``pair_time``, bin centres; columns
    ``Z_time*``) and the pair flux through the bin edges (``crossings``; columns ``Z*``, the
    primary one: Poisson counts, lower variance).  For each, Z = -g'(0)/(phi g(0)^2)
    (DefinitionZ) per block from the weighted quadratic fit of ln g(s) on s < ``s_fit`` [d],
    free (``Z``, ``Z_time``) and with g(0) fixed to the block's contact value from the pressure
    (``Z_fixed``, ``Z_time_fixed``; g_c = (P/(nT) - 1)/(2 phi), exact for monodisperse hard discs,
    gpwgpp); mean and SEM over blocks.  The raw block data are returned as space-separated
    strings (``block_pair_time`` and ``block_crossings``: blocks x bins resp. blocks x (bins + 1),
    ``block_time``, ``block_gc``, ``block_temperature``, ``ideal``) so that fit range, bin width
    (by merging bins) and the error analysis can be redone offline.  ``cpu_s``: process CPU time.
    """
    p = {**MD_DEFAULTS, "dry": True, "free_cooling": True, "delta": 0.0, "temperature": 1.0, "equilibrate": 200_000,
         "blocks": 20, "block_time": 100.0, "s_max": 0.3, "bins": 60, "s_fit": 0.25, **params}
    p["dry"] = True
    p.update(model_params(p))
    c0 = time.process_time()
    sim = _make_sim(p)
    sim.run(events=int(p["equilibrate"]))
    sim.start_pair_histogram(float(p["s_max"]), int(p["bins"]))
    phi = sim.phi
    s_fit = float(p["s_fit"])
    keep = {k: [] for k in ("pt", "cr", "tm", "gc", "temp", "Z", "Z_fixed", "g0", "Z_time", "Z_time_fixed", "g0_time")}
    events = 0
    for _ in range(int(p["blocks"])):
        sim.reset_measurements()
        events += sim.run(time=float(p["block_time"]))
        h = sim.pair_histogram()
        o = sim.observables()
        gv = (o["compressibility"] - 1.0) / (2.0 * phi)
        e = h["edges"][1:]
        ge = h["g_edges"][1:]
        ce = h["crossings"][1:]
        g0, _, z = fit_contact_slope(e, ge, ce, phi, s_fit)
        _, _, zf = fit_contact_slope(e, ge, ce, phi, s_fit, g0=gv)
        g0t, _, zt = fit_contact_slope(h["s"], h["g"], h["pair_time"], phi, s_fit)
        _, _, ztf = fit_contact_slope(h["s"], h["g"], h["pair_time"], phi, s_fit, g0=gv)
        for k, v in (("pt", h["pair_time"]), ("cr", np.nan_to_num(h["crossings"])), ("tm", h["time"]), ("gc", gv),
                     ("temp", o["temperature"]), ("Z", z), ("Z_fixed", zf), ("g0", g0), ("Z_time", zt),
                     ("Z_time_fixed", ztf), ("g0_time", g0t)):
            keep[k].append(v)

    def txt(x):
        return " ".join(f"{v:.10g}" for v in np.ravel(x))

    o = sim.observables()
    out = {}
    for k in ("Z", "Z_fixed", "Z_time", "Z_time_fixed"):
        out[k], out[k + "_err"] = float(np.mean(keep[k])), stats.sem(keep[k])
    out.update({"g0_fit": float(np.mean(keep["g0"])), "g0_fit_err": stats.sem(keep["g0"]),
                "g0_time_fit": float(np.mean(keep["g0_time"])), "g0_time_fit_err": stats.sem(keep["g0_time"]),
                "g_c_virial": float(np.mean(keep["gc"])), "g_c_virial_err": stats.sem(keep["gc"]),
                "temperature": o["temperature"], "phi_actual": phi, "events": events + int(p["equilibrate"]),
                "sim_time": float(np.sum(keep["tm"])), "cpu_s": time.process_time() - c0,
                "energy_drift": o["energy_drift"], "max_overlap": o["max_overlap"], "engine_hash": engine_hash(),
                "ideal": txt(h["ideal"]), "block_time": txt(keep["tm"]), "block_gc": txt(keep["gc"]),
                "block_temperature": txt(keep["temp"]), "block_pair_time": txt(keep["pt"]),
                "block_crossings": txt(keep["cr"])})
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


#: parameters of a coexistence (slab) run, with defaults (wetgran.md.coexist)
COEXIST_DEFAULTS = dict(n=4096, temperature=0.1, s_crit=0.07, aspect=4.0, phi=0.4, seed=0, thermostat_rate=1.0,
                        delta=0.06, time=200.0, equilibrate=None, blocks=8, dt_sample=1.0, equilibrate_max=None,
                        phi_slab=0.70)


def md_coexist(params: dict) -> dict:
    """One slab run (wetgran.md.coexist): the coexistence state, without the profile arrays
    (the profile is returned as space-separated strings ``profile_phi`` / ``profile_phi_err``)."""
    from wetgran.md.coexist import balance, equilibrate_balanced, is_balanced, measure, slab_simulation
    p = {**COEXIST_DEFAULTS, **params}
    model = model_params({k: v for k, v in params.items() if k in ("bridge", "n_steps")})
    sim = slab_simulation(n=int(p["n"]), temperature=float(p["temperature"]), s_crit=float(p["s_crit"]),
                          aspect=float(p["aspect"]), phi=float(p["phi"]), seed=int(p["seed"]),
                          bridge=model["bridge"], n_steps=model["n_steps"], delta=float(p["delta"]),
                          thermostat_rate=float(p["thermostat_rate"]), phi_slab=float(p["phi_slab"]))
    eq = p["equilibrate"]
    extra = {}
    if p["equilibrate_max"] not in (None, ""):
        # equilibrate until the normal pressure is uniform (mechanical balance), then measure
        t_eq, ok, hist = equilibrate_balanced(sim, min_time=float(eq or 0.0), max_time=float(p["equilibrate_max"]))
        extra = {"time_equilibrate_run": t_eq, "balanced_before": ok,
                 "equilibration_history": " ".join(f"{t:.0f}:{pd:.4f}:{pg:.4f}:{b:.4f}" for t, pd, pg, b in hist)}
        eq = 0.0
    res = measure(sim, time=float(p["time"]), equilibrate=None if eq in (None, "") else float(eq),
                  blocks=int(p["blocks"]), dt_sample=float(p["dt_sample"]))
    d = res.to_dict(profile=True)
    out = {k: v for k, v in d.items() if not isinstance(v, list)}
    out.update(extra)
    out["pressure_balance"] = balance(res)
    out["balanced"] = is_balanced(res)
    out["profile_pxx"] = " ".join(f"{v:.5f}" for v in d["profile_pxx"])
    out["box_x"], out["box_y"] = d["box"]
    out["profile_phi"] = " ".join(f"{v:.5f}" for v in d["profile_phi"])
    out["profile_phi_err"] = " ".join(f"{v:.5f}" for v in d["profile_phi_err"])
    out["profile_tx"] = " ".join(f"{v:.5f}" for v in d["profile_tx"])
    out["profile_dx"] = d["profile_x"][1] - d["profile_x"][0]
    out["engine_hash"] = engine_hash()
    out.update(_model(sim))
    return out


def md_subbox(params: dict) -> dict:
    """Binder cumulants of sub-box densities (wetgran.md.coexist.subbox_cumulants) in a square box
    started homogeneous at ``phi``: one column per division ``U_<d>``, ``U_<d>_err``, ``L_<d>``."""
    from wetgran.md import Simulation
    from wetgran.md.coexist import subbox_cumulants
    p = {"n": 4096, "phi": 0.4, "temperature": 1.0, "s_crit": 0.07, "seed": 0, "thermostat_rate": 1.0,
         "delta": 0.06, "time": 200.0, "equilibrate": 50.0, "blocks": 5, "divisions": "4 8", **params}
    model = model_params({k: v for k, v in params.items() if k in ("bridge", "n_steps")})
    sim = Simulation(n=int(p["n"]), phi=float(p["phi"]), temperature=float(p["temperature"]),
                     s_crit=float(p["s_crit"]), seed=int(p["seed"]), thermostat_rate=float(p["thermostat_rate"]),
                     delta=float(p["delta"]), bridge=model["bridge"], n_steps=model["n_steps"])
    divs = [int(v) for v in str(p["divisions"]).split()]
    r = subbox_cumulants(sim, divs, time=float(p["time"]), equilibrate=float(p["equilibrate"]),
                         blocks=int(p["blocks"]))
    out = {"measured_temperature": r.temperature, "temperature_err": r.temperature_err,
           "temperature_sum": r.temperature_sum, "phi_actual": r.phi, "events": r.events,
           "engine_hash": engine_hash(), **_model(sim)}
    for d, L, u, e, m2 in zip(divs, r.sizes, r.cumulant, r.cumulant_err, r.m2):
        out[f"L_{d}"], out[f"U_{d}"], out[f"U_{d}_err"], out[f"m2_{d}"] = L, u, e, m2
    return out


TASKS = {"md": md_run, "free_cooling": md_free_cooling, "contact_slope": md_contact_slope,
         "contact_slope_hist": md_contact_slope_hist, "coexist": md_coexist,
         "subbox": md_subbox, "_echo": _echo_task}

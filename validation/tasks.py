"""The validation studies' sweep tasks, one call per grid point (run by wetgran.sweep workers).

* :func:`md_contact_slope` -- dry g(s) near contact and the slope Z = -g'(0)/(phi g(0)^2) (snapshots;
  study 2).
* :func:`md_contact_slope_hist` -- the same from the in-kernel time-averaged pair histogram (study 2).
* :func:`md_coexist` -- one slab run of a coexistence state (study 6).
* :func:`md_subbox` -- Binder cumulants of sub-box densities (study 7).

Importing this module registers them with the sweep engine under the names the raw tables
(``results/raw/*.csv``, column ``task``) carry: ``contact_slope``, ``contact_slope_hist``,
``coexist``, ``subbox`` (:data:`STUDY_TASKS`), so that the points' keys, and thus resuming,
are unchanged; ``"validation.tasks:md_coexist"`` names the same function without registration.
"""
from __future__ import annotations

import math
import time

import numpy as np

from wetgran import stats
from wetgran.sweep.tasks import MD_DEFAULTS, engine_hash, make_sim, model_params, model_used, register_task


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
    sim = make_sim(p)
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
    sim = make_sim(p)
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
    out.update(model_used(sim))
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
           "engine_hash": engine_hash(), **model_used(sim)}
    for d, L, u, e, m2 in zip(divs, r.sizes, r.cumulant, r.cumulant_err, r.m2):
        out[f"L_{d}"], out[f"U_{d}"], out[f"U_{d}_err"], out[f"m2_{d}"] = L, u, e, m2
    return out


#: the study tasks by the names the raw tables carry
STUDY_TASKS = {"contact_slope": md_contact_slope, "contact_slope_hist": md_contact_slope_hist,
               "coexist": md_coexist, "subbox": md_subbox}

for _name, _task in STUDY_TASKS.items():
    register_task(_name, _task)

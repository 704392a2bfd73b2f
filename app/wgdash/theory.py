"""Cached theory curves for the dashboard (pure functions of the public ``wetgran`` API).

Everything here is a read-only cache of results: the dicts of numpy arrays returned are
never mutated by the views (they copy what they send), so sharing them between browser
sessions is safe.  No physics lives here; it only decides *which* points to evaluate.
"""
from __future__ import annotations

import math
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache

import numpy as np

import wetgran as wg

# --------------------------------------------------------------------------- domain
S_RANGE = (0.005, 0.15)      # s_crit slider [d]
T_RANGE = (0.05, 2.0)        # T slider [E_cb]
PHI_RANGE = (0.05, 0.90)     # phi slider [-]
S_STEP = 0.001
T_STEP = 0.001
PHI_STEP = 0.001
S_ZERO = 1e-4                # the s_crit -> 0 limit of K_sites
#: critical line grid (Fig. 15); s_crit in [d]
S_LINE = np.round(np.linspace(S_RANGE[0], S_RANGE[1], 14), 4)


def snap(value, step, lo, hi):
    """Clamp to [lo, hi] and round to the slider step (so caches hit)."""
    v = min(max(float(value), lo), hi)
    return round(round(v / step) * step, 6)


@lru_cache(maxsize=512)
def phi_lower(s_crit):
    """Lowest phi the phi slider may reach at this s_crit: max(0.05, phi_min(s_crit)) rounded up."""
    pm = float(wg.phi_min(s_crit))
    return max(PHI_RANGE[0], math.ceil((pm + 1e-4) / PHI_STEP) * PHI_STEP)


def clamp_state(s_crit, T, phi):
    """Valid (s_crit, T, phi) and a message naming what was clamped ('' if nothing)."""
    s = snap(s_crit, S_STEP, *S_RANGE)
    t = snap(T, T_STEP, *T_RANGE)
    lo = phi_lower(s)
    p = snap(phi, PHI_STEP, lo, PHI_RANGE[1])
    msgs = []
    if abs(s - float(s_crit)) > 1e-9:
        msgs.append(f"s_crit clamped to {s:g} (range {S_RANGE[0]}–{S_RANGE[1]} d)")
    if abs(t - float(T)) > 1e-9:
        msgs.append(f"T clamped to {t:g} (range {T_RANGE[0]}–{T_RANGE[1]} E_cb)")
    if abs(p - float(phi)) > 1e-9:
        why = (f"below phi_min(s_crit={s:g}) = {float(wg.phi_min(s)):.4f} K_sites exceeds 6 and the "
               "theory does not apply" if float(phi) < lo else "range 0.05–0.90")
        msgs.append(f"phi clamped to {p:g} ({why})")
    return s, t, p, "; ".join(msgs)


# --------------------------------------------------------------------------- grids
@lru_cache(maxsize=512)
def phi_grid(s_crit, n=240):
    """phi from the lower bound to 0.9, denser towards jamming (where P is steep)."""
    lo = phi_lower(s_crit)
    u = np.linspace(0.0, 1.0, n)
    a, b = np.log(wg.PHI_J - lo), np.log(wg.PHI_J - PHI_RANGE[1])
    lin = np.linspace(lo, PHI_RANGE[1], n)
    log = wg.PHI_J - np.exp(a + (b - a) * u)
    return np.unique(np.round(np.sort(np.concatenate([lin, log])), 6))


T_GRID = np.geomspace(T_RANGE[0], T_RANGE[1], 120)
FAMILY_FACTORS = (0.7, 0.85, 1.0, 1.15, 1.4, 1.8)


def _pos(p):
    """Pressure for a log axis: non-positive values become NaN (a gap in the line)."""
    p = np.asarray(p, dtype=float)
    return np.where(p > 0, p, np.nan)


# --------------------------------------------------------------------------- safety
_STATE_FIELDS = ("pressure", "pressure_dry", "K", "K_frozen", "K_sites")


def safe_state(phi, T, s_crit, convention, self_consistent, order=8):
    """wg.state on a (T x phi) broadcast; where the core rejects a point (ValueError) the
    columns it owns become NaN instead of failing the whole view.  Returns a dict."""
    try:
        st = wg.state(phi, T, s_crit, convention, self_consistent, order)
        return {k: np.asarray(getattr(st, k), float) for k in _STATE_FIELDS}
    except ValueError:
        pass
    phi_b, T_b = np.broadcast_arrays(np.asarray(phi, float), np.asarray(T, float))
    out = {k: np.full(phi_b.shape, np.nan) for k in _STATE_FIELDS}
    flat_p, flat_t = phi_b.ravel(), T_b.ravel()
    for i in range(flat_p.size):
        try:
            st = wg.state(flat_p[i], flat_t[i], s_crit, convention, self_consistent, order)
        except ValueError:
            continue
        for k in _STATE_FIELDS:
            out[k].ravel()[i] = float(getattr(st, k))
    return out


@lru_cache(maxsize=1024)
def safe_critical_point(s_crit, convention, self_consistent):
    """wg.critical_point, or a not-found point naming the error (cached: the coarse and refined
    phase data, the critical line and the header's verdict ask for the same points)."""
    try:
        return wg.critical_point(s_crit, convention, self_consistent)
    except ValueError as exc:
        return wg.CriticalPoint(float(s_crit), convention, bool(self_consistent), False, None, None, None,
                                note=f"critical-point search failed in wetgran: {exc}")


# --------------------------------------------------------------------------- phase
@lru_cache(maxsize=1024)
def phase(s_crit, convention, self_consistent, n_points=40):
    """Critical point and spinodal (phi-T dome plus P along it)."""
    cp = safe_critical_point(s_crit, convention, self_consistent)
    out = {"cp": cp, "dome_phi": np.empty(0), "dome_T": np.empty(0), "dome_P": np.empty(0)}
    if cp.found:
        try:
            sp = wg.spinodal(s_crit, convention, self_consistent, n_points=n_points, critical=cp)
        except ValueError:
            return out
        if sp.exists:
            ph, t = sp.curve()
            out["dome_phi"], out["dome_T"] = ph, t
            out["dome_P"] = _pos(safe_state(ph, t, s_crit, convention, self_consistent)["pressure"])
    return out


_PHASE_DONE: dict = {}


def phase_best(s_crit, convention, self_consistent, coarse):
    """The refined phase data if it was computed before, else a coarse (16-point spinodal)
    one while a slider drags, else the refined one (40 points)."""
    key = (s_crit, convention, bool(self_consistent))
    if key in _PHASE_DONE:
        return _PHASE_DONE[key]
    if coarse:
        return phase(*key, 16)
    out = phase(*key, 40)
    if len(_PHASE_DONE) > 4096:
        _PHASE_DONE.clear()
    _PHASE_DONE[key] = out
    return out


def family_temperatures(cp):
    """Isotherm temperatures around T_c, or around E_cb/4 without a critical point."""
    base = cp.T_c if cp.found else 0.25
    return tuple(round(base * f, 5) for f in FAMILY_FACTORS)


@lru_cache(maxsize=1024)
def isotherms(s_crit, convention, self_consistent, temps, order=8):
    """P(phi) for each T in temps (tuple): dict phi, P (len(temps), n)."""
    phi = phi_grid(s_crit, 160 if order < 8 else 240)
    T = np.asarray(temps, dtype=float)
    st = safe_state(phi[None, :], T[:, None], s_crit, convention, self_consistent, order)
    return {"phi": phi, "P": _pos(st["pressure"])}


@lru_cache(maxsize=4096)
def isotherm_selected(s_crit, convention, self_consistent, T, order=8):
    phi = phi_grid(s_crit, 160 if order < 8 else 240)
    st = safe_state(phi, T, s_crit, convention, self_consistent, order)
    return {"phi": phi, "P": _pos(st["pressure"]), "P_dry": wg.pressure_dry(phi, T),
            "P_ideal": wg.pressure_ideal(phi, T)}


@lru_cache(maxsize=4096)
def temperature_scan(phi, s_crit, convention, self_consistent, order=8):
    """K, K_frozen, K_sites and P/P_dry against T at fixed phi."""
    st = safe_state(phi, T_GRID, s_crit, convention, self_consistent, order)
    return {"T": T_GRID, "K": st["K"], "K_frozen": st["K_frozen"], "K_sites": st["K_sites"],
            "ratio": st["pressure"] / st["pressure_dry"]}


@lru_cache(maxsize=512)
def ksites_curve(s_crit):
    phi = np.linspace(phi_lower(s_crit), PHI_RANGE[1], 200)
    phi0 = np.linspace(PHI_RANGE[0], PHI_RANGE[1], 200)
    return {"phi": phi, "K_sites": np.asarray(wg.k_sites(phi, s_crit), float),
            "phi0": phi0, "K_sites0": np.asarray(wg.k_sites(phi0, S_ZERO), float)}


@lru_cache(maxsize=2048)
def gab_curve(phi, s_crit):
    s_max = max(0.3, 3.0 * s_crit)
    s = np.linspace(0.0, s_max, 300)
    a, b = np.asarray(wg.g_A(s, phi), float), np.asarray(wg.g_B(s, phi), float)
    return {"s": s, "g_A": a, "g_B": b, "g": a + b, "g_c": float(wg.contact_value(phi))}


def readout(phi, T, s_crit, convention, self_consistent):
    """Every quantity of ``wetgran state`` at the point (floats)."""
    try:
        d = wg.state(phi, T, s_crit, convention, self_consistent).to_dict()
    except ValueError as exc:
        nan = float("nan")
        d = {k: nan for k in ("g_c", "K_sites", "K", "K_frozen", "g_c_wet", "n_free", "n_frozen", "pressure",
                              "pressure_dry")}
        d.update(phi=phi, temperature=T, s_crit=s_crit, convention=convention, self_consistent=self_consistent,
                 error=str(exc))
    d["pressure_ideal"] = float(wg.pressure_ideal(phi, T))
    d["pressure_ratio"] = d["pressure"] / d["pressure_dry"]
    return d


# --------------------------------------------------------------------------- critical line
_EXEC = ThreadPoolExecutor(max_workers=2, thread_name_prefix="wgdash-theory")
_FUTURES: dict = {}
_LOCK = threading.Lock()


def _critical_line(convention, self_consistent):
    cps = [safe_critical_point(float(s), convention, self_consistent) for s in S_LINE]
    nan = float("nan")
    return {
        "s": np.array([c.s_crit for c in cps]),
        "T_c": np.array([c.T_c if c.found else nan for c in cps]),
        "phi_c": np.array([c.phi_c if c.found else nan for c in cps]),
        "found": np.array([c.found for c in cps]),
    }


def critical_line_future(convention, self_consistent):
    """Future of the critical line on S_LINE (computed once per reading, in a worker thread)."""
    key = (convention, bool(self_consistent))
    with _LOCK:
        fut = _FUTURES.get(key)
        if fut is None:
            fut = _FUTURES[key] = _EXEC.submit(_critical_line, *key)
    return fut


def submit(fn, *args):
    return _EXEC.submit(fn, *args)


def scaling_line():
    """phi_c(s_crit) from s_crit = 4 (sqrt(phi_J/phi_c) - 1), drawn over the s_crit range."""
    s = np.linspace(S_RANGE[0], S_RANGE[1], 60)
    phi_c = wg.PHI_J / (1.0 + s / 4.0) ** 2
    assert np.allclose(wg.s_bar_scaling(phi_c), s)
    return {"s": s, "phi_c": phi_c}


_REPRO = {}


def reproduce_future():
    with _LOCK:
        fut = _REPRO.get("f")
        if fut is None:
            def run():
                from wetgran.reproduce import reproduce

                from .paths import results_dir
                folder = results_dir()
                return reproduce(folder if folder.is_dir() else None)
            fut = _REPRO["f"] = _EXEC.submit(run)
    return fut


def warm_up():
    """Start the slow, shared computations in the worker thread (server start)."""
    for conv in wg.CONVENTIONS:
        critical_line_future(conv, False)
    reproduce_future()
    for conv in wg.CONVENTIONS:
        critical_line_future(conv, True)


_PHASE_FUTS: dict = {}


def phase_future(s_crit, convention, self_consistent, n_points=40):
    """Future of :func:`phase` in the worker thread (bounded memo of futures)."""
    key = (s_crit, convention, bool(self_consistent), n_points)
    with _LOCK:
        fut = _PHASE_FUTS.get(key)
        if fut is None:
            if len(_PHASE_FUTS) > 2048:
                _PHASE_FUTS.clear()
            fut = _PHASE_FUTS[key] = _EXEC.submit(phase, *key)
    return fut


# --------------------------------------------------------------------------- prefetch
#: s_crit slider steps on each side of the shown value whose phase data are computed ahead
PREFETCH_STEPS = 0 if os.environ.get("WGDASH_PREFETCH") == "0" else 2
_PREFETCH = ThreadPoolExecutor(max_workers=1, thread_name_prefix="wgdash-prefetch")
_PREFETCHING: set = set()


def _prefetch_one(key):
    try:
        phase_best(*key, coarse=False)
    except Exception:  # noqa: BLE001 - a failed guess only costs the cache entry
        pass
    finally:
        with _LOCK:
            _PREFETCHING.discard(key)


def prefetch_phase(s_crit, convention):
    """Compute the refined phase data of the neighbouring s_crit slider values in the
    background (a new s_crit costs 60-300 ms; with this a key press or a short drag
    finds them ready).  Only for the plain reading: self-consistent data have their own
    worker.  Returns the keys submitted."""
    out = []
    for k in range(1, PREFETCH_STEPS + 1):
        for s in (s_crit + k * S_STEP, s_crit - k * S_STEP):
            s = snap(s, S_STEP, *S_RANGE)
            key = (s, convention, False)
            with _LOCK:
                if key in _PHASE_DONE or key in _PREFETCHING:
                    continue
                _PREFETCHING.add(key)
            _PREFETCH.submit(_prefetch_one, key)
            out.append(key)
    return out

"""The machine's limits applied to sweep grids (see :mod:`wetgran.md.limits` for the numbers).

:func:`check_point` is called by ``expand_grid`` for every point (memory of its N, run time
of its equilibration + measurement), :func:`check_points` by ``run_sweep`` before anything is
submitted (the concurrent workers' memory, the whole grid's time on the workers).
"""
from __future__ import annotations

from ..md import limits


def _events_and_time(p: dict, task: str):
    """(events, simulated time) a point asks for (None where not bounded that way)."""
    if task == "md":
        if p.get("measure_time") is not None:
            return None, float(p["measure_time"]) + float(p.get("equilibrate_time") or 0.0)
        return float(p.get("events", 0)) + float(p.get("equilibrate", 0)), None
    if task == "free_cooling":
        return float(p.get("max_events", 20_000_000)), None
    if task == "contact_slope":
        return float(p.get("equilibrate", 100_000)), float(p.get("samples", 2000)) * float(p.get("dt", 0.3))
    ev = p.get("events")
    t = p.get("time")
    return (None if ev is None else float(ev)), (None if t is None else float(t))


def point_seconds(p: dict, task: str) -> float:
    """Estimated wall time of one grid point [s] (initialisation included)."""
    if "n" not in p:
        return 0.0
    ev, t = _events_and_time(p, task)
    if ev is not None and t is not None and task == "contact_slope":   # equilibration, then samples
        return (limits.run_seconds(p["n"], p.get("phi", 0.5), p.get("temperature", 1.0), events=ev, init=True)
                + limits.run_seconds(p["n"], p.get("phi", 0.5), p.get("temperature", 1.0), time=t))
    return limits.run_seconds(p["n"], p.get("phi", 0.5), p.get("temperature", 1.0), events=ev, time=t, init=True)


def check_point(p: dict, task: str) -> None:
    """Raise LimitError (a ValueError) if one point exceeds the machine (memory or one day)."""
    if "n" not in p:
        return
    limits.check_memory(int(p["n"]))
    t = point_seconds(p, task)
    if t > limits.MAX_RUN_SECONDS:
        ev, tt = _events_and_time(p, task)
        name = ("measure_time" if task == "md" else "time") if tt is not None and ev is None else "events"
        raise limits.LimitError(
            f"{name}: the point n = {p['n']}, phi = {p.get('phi')} would take at least {t / 3600:.3g} h "
            f"(initialisation + {ev if ev is not None else 'time-limited'} events at {limits.EVENT_RATE:.0e} events/s), "
            f"more than the {limits.MAX_RUN_SECONDS / 3600:.0f} h one run may take on this machine; shorten it")


def check_points(points: list[dict], task: str, workers: int, time: bool = True) -> None:
    """Raise LimitError if the grid's concurrent memory or (``time``) its total time on the
    workers exceeds the machine."""
    ns = [int(p["n"]) for p in points if "n" in p]
    if not ns:
        return
    w = min(max(1, workers), len(points))
    if not time:
        limits.check_memory(max(ns), w)
        return
    limits.check_sweep([point_seconds(p, task) for p in points], max(ns), w)

"""Hard limits of the MD engine on this machine: impossible requests are refused at once.

Every entry point (``Simulation``, ``Simulation.run``/``advance``, ``wetgran md``, the sweep
grid expansion and ``run_sweep``/``wetgran sweep``) calls the checks below *before*
allocating or running anything, so that a request this machine cannot serve fails in well
under a second with a :class:`LimitError` (a ``ValueError``) that names the parameter, the
limit and why, instead of running until it is killed.

The machine is read, not assumed: :func:`machine_cores` (the cores this process may run on,
``os.sched_getaffinity`` / ``os.cpu_count``) and :func:`machine_memory_gib` (the RAM,
MemTotal of /proc/meminfo or ``os.sysconf``, capped by a cgroup memory limit), each
overridden by an argument or by the environment variables :data:`CORES_ENV`
(``WETGRAN_CORES``) and :data:`MEMORY_ENV` (``WETGRAN_MEMORY_GIB``), e.g. for a machine
shared with other work.

**Memory** of one simulation [bytes] = :data:`BASE_BYTES` + N x :data:`BYTES_PER_PARTICLE`.
The per-particle arrays of the state (``wetgran.md.state.MDState``: positions, velocities,
local times, diameters, masses, cell links, 2 x 10 bond slots, event counters, 6 heap
arrays) are about 330 bytes; the peak RSS measured while initialising, running and
measuring (KD-tree of ``observables``, copies of ``snapshot``) was 420-530 bytes per
particle at phi = 0.3 (N = 2e5 and 1e6) and 670 at phi = 0.5 (N = 1e5, LS growth); 1000
leaves room for temporaries.  One run may use :func:`memory_budget_bytes`
(:data:`MEMORY_FRACTION`, two thirds, of the RAM); a sweep's concurrent workers share it.
With 24 GiB of RAM this gives N <= 1.7e7.

**Run time** of one request [s] >= t_init + events / :data:`EVENT_RATE`, with
:data:`EVENT_RATE` = 1e6 events/s, the engine's measured single-core rate (dry: 1.76e6 at
N = 1000, 9.5e5 at N = 65536; wet about half, docs/performance-md.md), so the estimate is
optimistic for large or wet systems and only requests that cannot finish are refused.
t_init = N x :data:`INIT_SECONDS_PER_PARTICLE` for the packing fraction's initial-state
method (measured: random insertion 2.5e-6 s per particle at N = 1e6; insertion + LS growth
1.3e-4 at phi = 0.5, N = 1e5; lattice + LS growth 2.3e-4 at phi = 0.8, 4e-3 at phi = 0.89,
N = 2000-8000; the table takes a half to a quarter of each, a lower bound).  A run given in simulated time is
converted to events with a lower bound of the event rate per particle:
:data:`EVENTS_PER_COLLISION_MIN` x the Enskog collision frequency
omega_E = 2 n g_c sqrt(pi T/m) (n the number density, g_c = (1 - 7 phi/16)/(1 - phi)^2);
study 0's runs had 0.44-88 events per particle per omega_E.  One request may take at most
:data:`MAX_RUN_SECONDS` (one day: longer runs are split into restarts from a GSD frame or
``save``/``load``), a sweep at most :data:`MAX_SWEEP_SECONDS` (a week) on its workers.
"""
from __future__ import annotations

import functools
import math
import os

#: environment variable overriding the number of cores [-]
CORES_ENV = "WETGRAN_CORES"
#: environment variable overriding the RAM [GiB]
MEMORY_ENV = "WETGRAN_MEMORY_GIB"
#: share of the RAM one run (or all concurrent sweep workers together) may use [-]
MEMORY_FRACTION: float = 2.0 / 3.0
#: interpreter, numpy/scipy/numba and compiled kernels (measured RSS 0.21 GB) [bytes]
BASE_BYTES: float = 0.3e9
#: memory per particle, peak over initialisation, run and observables [bytes]
BYTES_PER_PARTICLE: float = 1000.0
#: engine rate used for the time estimate [events / s of one core]
EVENT_RATE: float = 1.0e6
#: initialisation cost by packing fraction: (phi upper bound, seconds per particle)
INIT_SECONDS_PER_PARTICLE: tuple = ((0.35, 1e-6), (0.70, 5e-5), (0.86, 1e-4), (math.inf, 1e-3))
#: lower bound of events per particle per Enskog collision time (for time-based runs) [-]
EVENTS_PER_COLLISION_MIN: float = 0.3
#: longest single request [s]
MAX_RUN_SECONDS: float = 24 * 3600.0
#: longest sweep (sum of its runs / workers) [s]
MAX_SWEEP_SECONDS: float = 7 * 24 * 3600.0


class LimitError(ValueError):
    """A request beyond what this machine can give (memory or run time)."""


def _override(value, env: str, kind, arg: str):
    """``value`` (the argument ``arg``), else the environment variable ``env``, as a positive
    ``kind``; None if neither is set."""
    source = arg
    if value is None:
        value, source = os.environ.get(env), env
        if value in (None, ""):
            return None
    try:
        x = kind(value)
    except (TypeError, ValueError):
        x = None
    if x is None or not (x > 0) or not math.isfinite(x):
        raise ValueError(f"{source}: the {'number of cores' if kind is int else 'memory in GiB'} must be a positive "
                         f"{'integer' if kind is int else 'number'}, got {value!r}")
    return x


@functools.lru_cache(maxsize=1)
def _detected_memory_gib() -> float:
    total = None
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    total = float(line.split()[1]) * 1024.0
                    break
    except (OSError, ValueError, IndexError):
        total = None
    if total is None:
        try:
            total = float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
        except (AttributeError, OSError, ValueError):
            total = 8.0 * 2**30          # unknown platform: a small machine
    for f in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            with open(f) as fh:
                cap = float(fh.read().strip())
        except (OSError, ValueError):
            continue
        if 0 < cap < total:
            total = cap
    return total / 2**30


def machine_cores(cores: int | None = None) -> int:
    """Cores for the engine [-]: ``cores``, else $WETGRAN_CORES, else those this process may
    run on (``os.sched_getaffinity``, else ``os.cpu_count()``)."""
    c = _override(cores, CORES_ENV, int, "cores")
    if c is not None:
        return c
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def machine_memory_gib(memory_gib: float | None = None) -> float:
    """RAM of the machine [GiB]: ``memory_gib``, else $WETGRAN_MEMORY_GIB, else MemTotal of
    /proc/meminfo (``os.sysconf`` elsewhere), capped by a cgroup memory limit."""
    m = _override(memory_gib, MEMORY_ENV, float, "memory_gib")
    return m if m is not None else _detected_memory_gib()


def memory_budget_bytes(memory_gib: float | None = None) -> float:
    """Bytes one run (or all concurrent sweep workers together) may use [bytes]:
    :data:`MEMORY_FRACTION` of :func:`machine_memory_gib`."""
    return MEMORY_FRACTION * machine_memory_gib(memory_gib) * 2**30


def _fmt_s(s: float) -> str:
    if s >= 2 * 86400:
        return f"{s / 86400:.3g} days"
    if s >= 3600:
        return f"{s / 3600:.3g} h"
    return f"{s:.3g} s"


def memory_bytes(n: int) -> float:
    """Estimated peak memory of one simulation of ``n`` discs [bytes]."""
    return BASE_BYTES + float(n) * BYTES_PER_PARTICLE


def max_n(workers: int = 1, memory_gib: float | None = None) -> int:
    """Largest N whose memory fits the budget with ``workers`` runs at once [-] (0 if none)."""
    return max(0, int((memory_budget_bytes(memory_gib) / max(1, workers) - BASE_BYTES) / BYTES_PER_PARTICLE))


def init_seconds(n: int, phi: float) -> float:
    """Estimated initialisation time [s] (random insertion / LS growth / lattice)."""
    for hi, per in INIT_SECONDS_PER_PARTICLE:
        if phi <= hi:
            return float(n) * per
    return float(n) * INIT_SECONDS_PER_PARTICLE[-1][1]  # pragma: no cover


def events_per_time_min(n: int, phi: float, temperature: float) -> float:
    """Lower bound of the events per unit simulated time of the whole system [1/time]."""
    phi = min(max(float(phi), 0.0), 0.89)
    g_c = (1 - 7 * phi / 16) / (1 - phi) ** 2
    omega = 2 * (4 * phi / math.pi) * g_c * math.sqrt(math.pi * max(float(temperature), 0.0))
    return EVENTS_PER_COLLISION_MIN * omega * float(n)


def run_seconds(n: int, phi: float = 0.5, temperature: float = 1.0, events: float | None = None,
                time: float | None = None, init: bool = False, events_per_time: float | None = None) -> float:
    """Estimated wall time [s] of ``events`` events and/or ``time`` time units (whichever ends
    first), plus the initialisation when ``init``.  ``events_per_time`` [1/time]: a measured
    rate of this system (default: the lower bound :func:`events_per_time_min`)."""
    ev = math.inf if events is None else float(events)
    if time is not None:
        rate = events_per_time if events_per_time else events_per_time_min(n, phi, temperature)
        ev = min(ev, float(time) * rate)
    elif events is None:
        ev = 0.0
    return (init_seconds(n, phi) if init else 0.0) + ev / EVENT_RATE


def check_memory(n: int, workers: int = 1, name: str = "n", memory_gib: float | None = None) -> None:
    """Raise :class:`LimitError` if ``workers`` runs of ``n`` discs do not fit in memory
    (the machine's, or ``memory_gib`` [GiB] of RAM)."""
    need = memory_bytes(n) * max(1, workers)
    budget = memory_budget_bytes(memory_gib)
    if need > budget:
        per = f" x {workers} workers" if workers > 1 else ""
        raise LimitError(
            f"{name} = {n} needs about {need / 1e9:.3g} GB of memory ({BYTES_PER_PARTICLE:.0f} bytes per disc{per}), "
            f"more than the {budget / 2**30:.3g} GiB a run may use on this machine "
            f"({machine_memory_gib(memory_gib):.3g} GiB RAM, shared; {MEMORY_ENV} overrides): "
            f"{name} must be <= {max_n(workers, memory_gib)}")


def check_run(n: int, phi: float = 0.5, temperature: float = 1.0, events: float | None = None,
              time: float | None = None, init: bool = False, events_per_time: float | None = None,
              name: str | None = None) -> float:
    """Raise :class:`LimitError` if the run would take longer than :data:`MAX_RUN_SECONDS`.

    Returns the estimate [s].  ``name`` is the parameter the message blames (default:
    ``events`` or ``time``, whichever limits the run, or ``n`` for the initialisation).
    """
    t = run_seconds(n, phi, temperature, events, time, init, events_per_time)
    if t <= MAX_RUN_SECONDS:
        return t
    t_init = init_seconds(n, phi) if init else 0.0
    if name is None:
        if t_init > MAX_RUN_SECONDS:
            name = "n"
        elif time is not None and (events is None or run_seconds(n, phi, temperature, None, time, False,
                                                                   events_per_time) <= events / EVENT_RATE):
            name = "time"
        else:
            name = "events"
    ev = (t - t_init) * EVENT_RATE
    raise LimitError(
        f"{name}: this run (n = {n}, about {ev:.3g} events{f' + initialisation {_fmt_s(t_init)}' if t_init else ''}) "
        f"would take at least {_fmt_s(t)} at the engine's {EVENT_RATE:.0e} events/s, more than the "
        f"{_fmt_s(MAX_RUN_SECONDS)} one request may run on this machine ({machine_cores()} cores); "
        f"at most {max(0.0, (MAX_RUN_SECONDS - t_init) * EVENT_RATE):.3g} events: split it into restarts "
        f"(Simulation.save/load, or --gsd then --restart)")


def check_sweep(seconds: list[float], n_max: int, workers: int) -> None:
    """Raise :class:`LimitError` if a sweep's runs (estimated ``seconds`` each) or its largest
    ``n_max`` on ``workers`` concurrent workers exceed the machine."""
    check_memory(n_max, workers, name="n")
    total = float(sum(seconds)) / max(1, workers)
    if total > MAX_SWEEP_SECONDS:
        raise LimitError(
            f"grid: {len(seconds)} runs would take at least {_fmt_s(total)} on {workers} worker(s), more than the "
            f"{_fmt_s(MAX_SWEEP_SECONDS)} a sweep may run on this machine; split the grid (sweeps resume)")


def check_new(n: int, phi: float, temperature: float) -> None:
    """The checks of a new simulation (``Simulation(...)``): memory and initialisation time."""
    check_memory(n)
    check_run(n, phi, temperature, events=0, init=True)


def check_continue(sim, events: int | None = None, time: float | None = None) -> None:
    """The check of ``sim.run(events, time)`` / ``sim.advance(time)``, with the system's own
    measured events per unit time when it has run long enough (>= N events)."""
    st = sim._st
    from . import _kernels as K
    ev_tot, t_tot = float(st.cnt[K.C_TOTAL]), float(st.acc[K.A_TTOT])
    rate = ev_tot / t_tot if ev_tot >= sim.n and t_tot > 0 else None
    if events is None and time is None:
        return
    check_run(sim.n, sim.phi, sim.temperature_target, events, time, events_per_time=rate)

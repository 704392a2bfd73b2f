"""The :class:`Simulation` front end of the event-driven MD engine.

Units: mean diameter d = 1, bridge energy E_cb = 1, mass m = 1 (mean mass with
``mass_scaling``).  Temperature T is k_B T per degree of freedom, i.e. m<v_x^2> = T.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import fields

import numpy as np

from . import _kernels as K
from . import order as _order
from . import pairhist as _pairhist
from .bridge_model import bridge_of, resolve_bridge
from .initial import (INITS, PHI_LATTICE, PHI_RSA, CompressionError, initial_positions, ls_grow,  # noqa: F401
                      maxwell, morton_order)
from .state import MAX_BONDS, MDState, _check_int, _check_range, _new_state, _seed_rng_state  # noqa: F401
from . import limits

PHI_MAX = 0.89
_STATE_VERSION = 1


def _nan_to_none(x):
    if isinstance(x, dict):
        return {k: _nan_to_none(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_nan_to_none(v) for v in x]
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.ndarray):
        return _nan_to_none(x.tolist())
    return x


class Simulation:
    """Event-driven MD of polydisperse hard discs with hysteretic capillary bridges.

    Parameters
    ----------
    n : int
        Number of discs (>= 2, and large enough that the periodic box is at least three
        cells of one maximal diameter wide and more than twice the bridge range).
    phi : float
        Packing fraction in (0, 0.89].
    temperature : float
        Target (and initial) temperature T > 0, meaning m<v_x^2> = T.
    s_crit : float
        Rupture separation of a bridge in (0, 0.2] (units of the mean diameter).
    n_steps : int or None
        Number of equal steps of the staircase that writes the constant-force potential
        E_cb s/s_crit [-]: >= 2 for ``bridge="constant-force"`` (default
        :data:`wetgran.tolerances.MD_N_STEPS`, the converged staircase); 1 for the square well.
    dry : bool
        No bridges (elastic hard discs).
    delta : float
        Polydispersity in [0, 0.2): diameters uniform in [1 - delta/2, 1 + delta/2].
    mass_scaling : bool
        Masses proportional to d^2 (normalised to mean 1) instead of equal masses.
    thermostat_rate : float
        Andersen kicks per particle per unit time (> 0 unless ``free_cooling``).
    free_cooling : bool
        No thermostat (NVE for ``dry``; cooling by ruptures otherwise).
    aspect : float
        Box aspect ratio Lx/Ly in [1/6, 6].
    seed : int
        Seed (>= 0) of the initial state and of the in-kernel random-number generator.
    bridge : str
        ``"constant-force"`` (default: the paper's model, constant force E_cb/s_crit between
        contact and rupture) or ``"square-well"`` (the hysteretic square well, a different
        model); see :mod:`wetgran.md.bridge_model`.  Ignored (reported as ``"none"``) when dry.
    init : str
        Homogeneous start above phi = 0.70: ``"auto"`` (perturbed triangular lattice + growth)
        or ``"random"`` (random insertion + Lubachevsky-Stillinger growth with swaps: an
        amorphous, not lattice-born start; may jam above phi ~ 0.84).
    cell_margin : float or None
        Hysteresis margin of the cell lists [d], in [0, 0.5]: a disc changes cell only once it
        is this far beyond its cell's edge, so that a disc rattling across an edge is not
        moved back and forth (fewer cell-crossing events, more candidates per prediction).
        Trajectories are exact for any margin.  None: :data:`wetgran.tolerances.MD_CELL_MARGIN_DRY`
        or ``MD_CELL_MARGIN_WET`` (both 0).  A box with fewer than 3 cells of the wider width
        along a side gets no margin (it is searched whole); ``observables()["cell_margin"]``
        reports the margin in use.
    """

    def __init__(self, n: int = 1024, phi: float = 0.5, temperature: float = 1.0,
                 s_crit: float = 0.07, n_steps: int | None = None, dry: bool = False,
                 delta: float = 0.06, mass_scaling: bool = False,
                 thermostat_rate: float = 1.0, free_cooling: bool = False,
                 aspect: float = 1.0, seed: int = 0, *, bridge: str | None = None,
                 init: str = "auto", cell_margin: float | None = None, _state: MDState | None = None):
        if _state is not None:
            self._st = _state
            self._wall = 0.0
            return
        n = _check_int("n", n, 2)
        phi = _check_range("phi", phi, 0.0, PHI_MAX, True, False, f"(0, {PHI_MAX}]")
        temperature = _check_range("temperature", temperature, 0.0, None, True, False, "(0, inf)")
        s_crit = _check_range("s_crit", s_crit, 0.0, 0.2, True, False, "(0, 0.2]")
        if n_steps is not None:
            n_steps = _check_int("n_steps", n_steps, 1)
        _, n_steps = resolve_bridge(bridge, n_steps)
        delta = _check_range("delta", delta, 0.0, 0.2, False, True, "[0, 0.2)")
        aspect = _check_range("aspect", aspect, 1 / 6, 6.0, False, False, "[1/6, 6]")
        seed = _check_int("seed", seed, 0)
        if cell_margin is not None:
            cell_margin = _check_range("cell_margin", cell_margin, 0.0, 0.5, False, False, "[0, 0.5]")
        limits.check_new(n, phi, temperature)   # memory and initialisation time (LimitError)
        if free_cooling:
            rate = float(thermostat_rate) if thermostat_rate is not None else 0.0
        else:
            rate = _check_range("thermostat_rate", thermostat_rate, 0.0, None, True, False,
                                "(0, inf) (use free_cooling=True for no thermostat)")
        dry = bool(dry)

        gen = np.random.default_rng(seed)
        # diameters: stratified uniform sample in [1-delta/2, 1+delta/2] (mean exactly 1)
        diam = 1.0 + delta * ((np.arange(n) + 0.5) / n - 0.5)
        diam = gen.permutation(diam)
        if mass_scaling:
            mass = diam**2 / np.mean(diam**2)
        else:
            mass = np.ones(n)
        area = float(np.sum(np.pi * diam**2 / 4.0)) / phi
        Lx = math.sqrt(area * aspect)
        Ly = area / Lx
        dmax = float(diam.max())
        reach = dmax + (0.0 if dry else s_crit)
        nmin_side = max(3 * dmax, 2 * reach) * (1 + 1e-5)
        if min(Lx, Ly) < nmin_side:
            # smallest n for this phi/aspect/delta
            need = nmin_side**2 * max(aspect, 1.0 / aspect) * phi / (np.pi / 4 * np.mean(diam**2))
            raise ValueError(
                f"n too small for phi={phi}: the periodic box side must be at least "
                f"max(3 d_max, 2 (d_max + s_crit)) = {nmin_side:.3f}; need n >= {int(math.ceil(need))}, got {n}")

        if init not in INITS:
            raise ValueError(f"init must be one of {', '.join(repr(i) for i in INITS)}, got {init!r}")
        pos, lam0, method = initial_positions(gen, diam, Lx, Ly, phi, init)
        vel = maxwell(gen, mass, temperature)
        meta = np.array([0.0, phi, delta, rate, float(mass_scaling), float(bool(free_cooling)),
                         float(dry), temperature, float(seed)])
        rng_state = _seed_rng_state(gen)
        if lam0 < 1.0:
            lattice = phi > PHI_LATTICE and init == "auto"
            slow = math.sqrt(max(phi - 0.012, 0.0) / phi) if lattice and phi > 0.86 else None
            pos = ls_grow(pos, vel, diam, mass, (Lx, Ly), lam0, temperature, gen,
                                rate=0.005 if lattice else 0.02, swaps=200 if lattice else 10,
                                slow_from=slow)
        # spatial (Morton) order of the particle indices: neighbours close in memory
        order = morton_order(pos, Lx, Ly, dmax)
        pos, vel, diam, mass = pos[order], vel[order], diam[order], mass[order]
        self._st = _new_state(pos, vel, diam, mass, (Lx, Ly), s_crit=s_crit, n_steps=n_steps,
                              dry=dry, temperature=temperature, rate_pp=rate,
                              free_cooling=free_cooling, rng_state=rng_state, meta=meta,
                              cell_margin=cell_margin)
        self._st.meta[0] = self.energy_total()
        self.init_method = method
        self._wall = 0.0

    # ------------------------------------------------------------------ initialisation
    # --------------------------------------------------------------------- factories
    @classmethod
    def from_arrays(cls, positions, velocities, diameters, box, *, masses=None, bonds=None,
                    bond_steps=None, s_crit=0.07, n_steps=None, dry=False, temperature=1.0,
                    thermostat_rate=1.0, free_cooling=True, seed=0, bridge=None,
                    cell_margin=None) -> "Simulation":
        """A simulation from explicit arrays (few-body tests, custom set-ups).

        ``bonds`` is an (M,2) list of bridged pairs, ``bond_steps`` their step intervals
        (default 0: near contact).  No overlap check is made beyond ``max_overlap``.
        ``cell_margin`` [d] as for the constructor.
        """
        pos = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        n = pos.shape[0]
        _check_int("n", n, 2)
        s_crit = _check_range("s_crit", s_crit, 0.0, 0.2, True, False, "(0, 0.2]")
        if n_steps is not None:
            n_steps = _check_int("n_steps", n_steps, 1)
        _, n_steps = resolve_bridge(bridge, n_steps)
        temperature = _check_range("temperature", temperature, 0.0, None, True, False, "(0, inf)")
        if cell_margin is not None:
            cell_margin = _check_range("cell_margin", cell_margin, 0.0, 0.5, False, False, "[0, 0.5]")
        if not free_cooling:
            thermostat_rate = _check_range("thermostat_rate", thermostat_rate, 0.0, None, True,
                                           False, "(0, inf)")
        diam = np.asarray(diameters, dtype=np.float64).reshape(n)
        mass = np.ones(n) if masses is None else np.asarray(masses, dtype=np.float64).reshape(n)
        Lx, Ly = float(box[0]), float(box[1])
        reach = float(diam.max()) + (0.0 if dry else s_crit)
        if min(Lx, Ly) <= 2 * reach:
            raise ValueError(f"box must be larger than 2 (d_max + s_crit) = {2 * reach} in both directions")
        gen = np.random.default_rng(seed)
        meta = np.array([0.0, float(np.sum(np.pi * diam**2 / 4) / (Lx * Ly)), 0.0,
                         float(thermostat_rate or 0.0), 0.0, float(bool(free_cooling)),
                         float(bool(dry)), temperature, float(seed)])
        st = _new_state(pos, np.asarray(velocities, dtype=np.float64).reshape(n, 2), diam, mass,
                        (Lx, Ly), s_crit=s_crit, n_steps=n_steps, dry=dry,
                        temperature=temperature, rate_pp=float(thermostat_rate or 0.0),
                        free_cooling=free_cooling, rng_state=_seed_rng_state(gen),
                        bonds=bonds, bond_steps=bond_steps, meta=meta, cell_margin=cell_margin)
        sim = cls(_state=st)
        sim._st.meta[0] = sim.energy_total()
        sim.init_method = "arrays"
        return sim

    # ------------------------------------------------------------------ properties
    @property
    def n(self) -> int:
        return int(self._st.ipar[K.I_N])

    @property
    def box(self) -> tuple[float, float]:
        return float(self._st.fpar[K.F_LX]), float(self._st.fpar[K.F_LY])

    @property
    def time(self) -> float:
        """Total simulated time since creation."""
        return float(self._st.acc[K.A_TTOT])

    @property
    def phi(self) -> float:
        Lx, Ly = self.box
        return float(np.sum(np.pi * self._st.diam**2 / 4) / (Lx * Ly))

    @property
    def dry(self) -> bool:
        return bool(self._st.ipar[K.I_WET] == 0)

    @property
    def n_steps(self) -> int:
        return int(self._st.ipar[K.I_NSTEPS])

    @property
    def bridge(self) -> str:
        """The bridge model: "constant-force", "square-well" or "none" (dry)."""
        return bridge_of(self.n_steps, self.dry)

    @property
    def s_crit(self) -> float:
        return float(self._st.fpar[K.F_SCRIT])

    @property
    def temperature_target(self) -> float:
        return float(self._st.fpar[K.F_T])

    @property
    def thermostat_rate(self) -> float:
        """Andersen kick rate per particle [1/time unit] (0 without a thermostat)."""
        return float(self._st.meta[3])

    # ------------------------------------------------------------------ running
    def run(self, events: int | None = None, time: float | None = None) -> int:
        """Run ``events`` events and/or up to ``time`` time units, whichever comes first.

        Returns the number of events processed.  Positions are synchronised at the end.
        """
        if events is None and time is None:
            raise ValueError("run() needs events or time")
        max_ev = np.iinfo(np.int64).max if events is None else _check_int("events", events, 0)
        t_end = np.inf if time is None else _check_range("time", time, 0.0, None, False, False, "[0, inf)")
        limits.check_continue(self, events, time)
        t0 = _time.perf_counter()
        nev = self._kernel(max_ev, t_end)
        self._wall += _time.perf_counter() - t0
        return int(nev)

    def advance(self, dt: float) -> int:
        """Run all events up to time t + dt; positions are synchronised at t + dt."""
        dt = float(dt)
        if not (dt >= 0.0 and dt < math.inf):
            raise ValueError(f"dt must be in [0, inf), got {dt!r}")
        limits.check_continue(self, None, dt)
        t0 = _time.perf_counter()
        nev = self._kernel(np.iinfo(np.int64).max, float(dt))
        self._wall += _time.perf_counter() - t0
        return int(nev)

    def set_temperature(self, temperature: float) -> None:
        """Change the thermostat's target temperature (takes effect at the next kicks)."""
        T = _check_range("temperature", temperature, 0.0, None, True, False, "(0, inf)")
        self._st.fpar[K.F_T] = T

    def set_thermostat_rate(self, thermostat_rate: float) -> None:
        """Change the Andersen kick rate per particle (0 switches the thermostat off)."""
        r = _check_range("thermostat_rate", thermostat_rate, 0.0, None, False, False, "[0, inf)")
        st = self._st
        st.fpar[K.F_RATE] = r * self.n
        st.meta[3] = r
        K.thermostat_reschedule(st.heap, st.hpos, st.etime, st.rng, st.fpar, st.ipar)

    def reset_measurements(self) -> None:
        """Start a new measurement window (pressure, temperature, K, event counts)."""
        a = self._st.acc
        for k in (K.A_KXX, K.A_KYY, K.A_KXY, K.A_VXX, K.A_VYY, K.A_VXY, K.A_BOND, K.A_TIME):
            a[k] = 0.0
        c = self._st.cnt
        for k in (K.C_EVENTS, K.C_COLL, K.C_FORM, K.C_IN, K.C_OUT, K.C_REFL, K.C_RUPT,
                  K.C_THERMO, K.C_CELL, K.C_STALE):
            c[k] = 0
        self._wall = 0.0
        if getattr(self, "_ph", None) is not None:
            _pairhist.reset(self._ph)

    # ------------------------------------------------------------------ pair histogram
    def _kernel(self, max_ev, t_end):
        ph = getattr(self, "_ph", None)
        if _order.should_sort(self._st, max_ev, t_end):
            nev, _ = _order.run_in_spatial_order(
                self._st, np.zeros(K.PH_HDR) if ph is None else ph, max_ev, t_end)
            return nev
        if ph is None:
            return K.run_kernel(*self._st.args(), max_ev, t_end)
        return K.run_kernel_ph(*self._st.args(), max_ev, t_end, ph, np.empty(0, dtype=np.int64))

    def start_pair_histogram(self, s_max: float = 0.3, bins: int = 60) -> None:
        """Accumulate the exact time-averaged near-contact pair histogram in the event loop
        from now on (s in [0, s_max) [d], ``bins`` equal bins); the trajectory is unchanged.
        ``reset_measurements()`` also restarts it.  See :mod:`wetgran.md.pairhist`."""
        self._ph = _pairhist.new_histogram(self._st, s_max, bins)

    def stop_pair_histogram(self) -> None:
        self._ph = None

    def pair_histogram(self) -> dict:
        """Time-averaged g(s) since start/reset: dict with ``s`` (bin centres [d]), ``g`` [-],
        ``pair_time`` (pair-time per bin [time]), ``mean_pairs`` [-], ``ideal`` [-], ``time``,
        ``edges``, ``segments``, and the flux estimator ``crossings``, ``g_edges`` at the edges
        (see :func:`wetgran.md.pairhist.result`)."""
        if getattr(self, "_ph", None) is None:
            raise ValueError("pair histogram is off: call start_pair_histogram(s_max, bins) first")
        st, n = self._st, self.n
        t = st.acc[K.A_TIME]
        w = None  # relative-velocity variance per component for the flux estimator (equal masses)
        if t > 0:
            m0 = float(st.mass[0])
            sv2 = (st.acc[K.A_KXX] + st.acc[K.A_KYY]) / t / m0   # <sum v^2> over the window
            p2 = float(np.sum(np.sum(st.vel, axis=0) ** 2))      # |sum v|^2 now (constant in NVE)
            w = (n * sv2 - p2) / (n * (n - 1))
            w = w if w > 1e-300 else None  # no relative motion: no flux
        return _pairhist.result(st, self._ph, w)

    # ------------------------------------------------------------------ observables
    def bond_pairs(self) -> np.ndarray:
        st = self._st
        i, m = np.nonzero(st.bpart >= 0)
        j = st.bpart[i, m]
        sel = i < j
        return np.stack([i[sel], j[sel]], axis=1).astype(np.int64)

    def bond_steps(self) -> np.ndarray:
        """Step interval k of each bond in :meth:`bond_pairs` order."""
        st = self._st
        i, m = np.nonzero(st.bpart >= 0)
        sel = i < st.bpart[i, m]
        return st.bstep[i[sel], m[sel]].copy()

    def kinetic_energy(self) -> float:
        st = self._st
        return float(0.5 * np.sum(st.mass[:, None] * st.vel * st.vel))

    def potential_energy(self) -> float:
        st = self._st
        mask = st.bpart >= 0
        return float(np.sum(st.bstep[mask]) / 2 * (st.fpar[K.F_ECB] / st.ipar[K.I_NSTEPS]))

    def energy_total(self) -> float:
        """kinetic + bridge potential + dissipated - thermostat work (a constant)."""
        a = self._st.acc
        return self.kinetic_energy() + self.potential_energy() + a[K.A_DISS] - a[K.A_WORK]

    def separations(self, pairs: np.ndarray) -> np.ndarray:
        """Surface separations s = r - (d_i + d_j)/2 of the given (M,2) pairs."""
        st = self._st
        pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        Lx, Ly = self.box
        d = st.pos[pairs[:, 0]] - st.pos[pairs[:, 1]]
        d[:, 0] -= Lx * np.round(d[:, 0] / Lx)
        d[:, 1] -= Ly * np.round(d[:, 1] / Ly)
        return np.sqrt((d * d).sum(1)) - 0.5 * (st.diam[pairs[:, 0]] + st.diam[pairs[:, 1]])

    def _near_pairs(self, s_max: float):
        from scipy.spatial import cKDTree
        st = self._st
        Lx, Ly = self.box
        p = np.empty_like(st.pos)
        p[:, 0] = np.mod(st.pos[:, 0], Lx)
        p[:, 1] = np.mod(st.pos[:, 1], Ly)
        p[p[:, 0] >= Lx, 0] = 0.0
        p[p[:, 1] >= Ly, 1] = 0.0
        tree = cKDTree(p, boxsize=(Lx, Ly))
        pairs = tree.query_pairs(float(st.diam.max()) + s_max, output_type="ndarray")
        return pairs, self.separations(pairs)

    def max_overlap(self) -> float:
        """Largest overlap (d_i + d_j)/2 - r over all pairs (0 if none)."""
        pairs, s = self._near_pairs(0.0)
        return float(max(0.0, -s.min())) if len(s) else 0.0

    def clusters(self) -> tuple[np.ndarray, np.ndarray]:
        """(labels (N,), sizes (n_clusters,)): connected components of the bridge graph,
        labelled in the order of their smallest disc index (:mod:`wetgran.md.clusters`)."""
        from .analysis import Clusters
        c = Clusters().compute(self)
        return c.labels.copy(), c.sizes.copy()

    def g_of_s(self, s_max: float = 0.5, bins: int = 50) -> tuple[np.ndarray, np.ndarray]:
        """Near-contact pair correlation g(s) of the surface separation s [d] of the current
        configuration (the simulation is not advanced).

        Normalised with the exact ideal-gas count of pairs in each shell (area
        2 pi r dr with r = (d_i + d_j)/2 + s), so g -> 1 at large s.  Returns (bin centres, g).
        A time average over configurations: :meth:`advance_sampling_g_of_s` or the in-kernel
        :meth:`start_pair_histogram`.
        """
        from .analysis import PairCorrelation
        g = PairCorrelation(s_max, bins).compute(self)
        return g.bin_centers, g.g

    def advance_sampling_g_of_s(self, samples: int, dt: float = 0.5, s_max: float = 0.5,
                                bins: int = 50) -> tuple[np.ndarray, np.ndarray]:
        """g(s) averaged over ``samples`` configurations ``dt`` [time units] apart: samples the
        current configuration, then **advances the simulation** by ``dt`` before each further
        sample ((samples - 1) dt in all).  Returns (bin centres, g) as :meth:`g_of_s`."""
        from .analysis import PairCorrelation
        samples = _check_int("samples", samples, 1)
        g = PairCorrelation(s_max, bins).compute(self)
        for _ in range(samples - 1):
            self.advance(dt)
            g.compute(self, reset=False)
        return g.bin_centers, g.g

    def snapshot(self) -> dict:
        """Arrays for drawing: positions (N,2) in the box, diameters, box, bridges, clusters."""
        st = self._st
        Lx, Ly = self.box
        p = st.pos.copy()
        p[:, 0] = np.mod(p[:, 0], Lx)
        p[:, 1] = np.mod(p[:, 1], Ly)
        labels, sizes = self.clusters()
        return {
            "positions": p,
            "velocities": st.vel.copy(),
            "diameters": st.diam.copy(),
            "box": np.array([Lx, Ly]),
            "bridges": self.bond_pairs(),
            "cluster_labels": labels,
            "cluster_sizes": sizes,
            "bonds_per_particle": st.nb.copy(),
            "time": self.time,
        }

    def observables(self) -> dict:
        """Measurements over the current window (since creation or reset_measurements)."""
        st = self._st
        a = st.acc
        c = st.cnt
        n = self.n
        Lx, Ly = self.box
        A = Lx * Ly
        t = a[K.A_TIME]
        ke = self.kinetic_energy()
        kin_now = np.array([np.sum(st.mass * st.vel[:, 0] ** 2), np.sum(st.mass * st.vel[:, 1] ** 2),
                            np.sum(st.mass * st.vel[:, 0] * st.vel[:, 1])])
        if t > 0:
            kin = np.array([a[K.A_KXX], a[K.A_KYY], a[K.A_KXY]]) / t
            vir = np.array([a[K.A_VXX], a[K.A_VYY], a[K.A_VXY]]) / t
            bonds = a[K.A_BOND] / t
        else:
            kin = kin_now
            vir = np.full(3, np.nan)
            bonds = float(c[K.C_NBONDS])
        T = (kin[0] + kin[1]) / (2 * n)
        ptensor = (kin + vir) / A
        P = 0.5 * (ptensor[0] + ptensor[1])
        E = self.energy_total()
        E0 = st.meta[0]
        ev = int(c[K.C_EVENTS])
        obs = {
            "n": n,
            "phi": self.phi,
            "box": [Lx, Ly],
            "dry": bool(self.dry),
            "bridge": self.bridge,
            "n_steps": self.n_steps,
            "s_crit": self.s_crit,
            "cell_margin": float(st.fpar[K.F_MARGIN]),
            "temperature_target": self.temperature_target,
            "time": self.time,
            "time_measured": float(t),
            "temperature": float(T),
            "temperature_sum": float(2 * T),
            "temperature_instant": float((kin_now[0] + kin_now[1]) / (2 * n)),
            "pressure": float(P),
            "pressure_tensor": [[float(ptensor[0]), float(ptensor[2])],
                                [float(ptensor[2]), float(ptensor[1])]],
            "compressibility": float(P * A / (n * T)) if T > 0 else float("nan"),
            "bridges_per_particle": float(2 * bonds / n),
            "bridges_per_particle_instant": float(2 * c[K.C_NBONDS] / n),
            "bridges": int(c[K.C_NBONDS]),
            "events": ev,
            "events_total": int(c[K.C_TOTAL]),
            "collisions": int(c[K.C_COLL]),
            "bridge_formations": int(c[K.C_FORM]),
            "steps_in": int(c[K.C_IN]),
            "steps_out": int(c[K.C_OUT]),
            "reflections": int(c[K.C_REFL]),
            "ruptures": int(c[K.C_RUPT]),
            "thermostat_kicks": int(c[K.C_THERMO]),
            "cell_crossings": int(c[K.C_CELL]),
            "stale_events": int(c[K.C_STALE]),
            # physical events (collisions incl. formations, step crossings, reflections, ruptures,
            # thermostat kicks) apart from bookkeeping (cell crossings); stale heap entries
            # (re-predictions) are in neither
            "events_physical": ev - int(c[K.C_CELL]),
            "events_bookkeeping": int(c[K.C_CELL]),
            "events_per_time": float((ev - int(c[K.C_CELL])) / t) if t > 0 else float("nan"),
            "bond_overflows": int(c[K.C_OVERFLOW]),
            "kinetic_energy": ke,
            "potential_energy": self.potential_energy(),
            "dissipated_energy": float(a[K.A_DISS]),
            "thermostat_work": float(a[K.A_WORK]),
            "energy_total": E,
            "energy_initial": float(E0),
            "energy_drift": float((E - E0) / abs(E0)) if E0 != 0 else float("nan"),
            "momentum": (st.mass[:, None] * st.vel).sum(0).tolist(),
            "max_overlap": self.max_overlap(),
            "wall_time": self._wall,
            "events_per_second": float(ev / self._wall) if self._wall > 0 else float("nan"),
            "physical_events_per_second": float((ev - int(c[K.C_CELL])) / self._wall) if self._wall > 0
            else float("nan"),
        }
        return obs

    def observables_json(self) -> dict:
        """:meth:`observables` with NaN/inf replaced by None (JSON-safe)."""
        return _nan_to_none(self.observables())

    # ------------------------------------------------------------------ state I/O
    def state(self) -> dict:
        """The full state as a dict of numpy arrays (copies); see :meth:`from_state`."""
        d = {f.name: getattr(self._st, f.name).copy() for f in fields(self._st)}
        d["version"] = np.array([_STATE_VERSION])
        return d

    @classmethod
    def from_state(cls, state: dict) -> "Simulation":
        """Restore a simulation; running it again reproduces the trajectory bitwise."""
        kw = {f.name: np.array(state[f.name]).copy() for f in fields(MDState)}
        sim = cls(_state=MDState(**kw))
        sim.init_method = "restored"
        return sim

    def save(self, path) -> None:
        np.savez(path, **self.state())

    @classmethod
    def load(cls, path) -> "Simulation":
        with np.load(path) as f:
            return cls.from_state({k: f[k] for k in f.files})

    def write_gsd(self, path, mode: str = "a", state: bool = True) -> int:
        """Append a HOOMD-blue GSD frame (mode "a"; "w" overwrites); see :mod:`wetgran.md.trajectory`."""
        from .trajectory import write_gsd
        return write_gsd(self, path, mode=mode, state=state)

    @classmethod
    def from_gsd(cls, path, frame: int = -1, **overrides) -> "Simulation":
        """Continue from a GSD frame (bitwise if it holds the engine state); see :mod:`wetgran.md.trajectory`."""
        from .trajectory import from_gsd
        return from_gsd(cls, path, frame, **overrides)

    def __repr__(self) -> str:
        return (f"Simulation(n={self.n}, phi={self.phi:.4f}, dry={self.dry}, "
                f"bridge={self.bridge!r}, n_steps={self.n_steps}, s_crit={self.s_crit}, time={self.time:.4g})")

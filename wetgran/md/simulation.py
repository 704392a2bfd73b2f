"""The :class:`Simulation` front end of the event-driven MD engine.

Units: mean diameter d = 1, bridge energy E_cb = 1, mass m = 1 (mean mass with
``mass_scaling``).  Temperature T is k_B T per degree of freedom, i.e. m<v_x^2> = T.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, fields

import numpy as np

from ..domain import in_interval
from . import _kernels as K
from .bridge_model import bridge_of, resolve_bridge

#: Capacity of the per-particle bond lists.  In 2D at most 7 discs (diameter ratio
#: <= 1.22, s_crit <= 0.2) fit within bridge range of a disc, so 10 is never reached.
MAX_BONDS = 10

PHI_MAX = 0.89
#: Random insertion directly up to this packing fraction; above, insertion at this
#: fraction with shrunken discs (or a perturbed triangular lattice above PHI_LATTICE)
#: followed by Lubachevsky-Stillinger growth to the target.
PHI_RSA = 0.35
PHI_LATTICE = 0.70

_STATE_VERSION = 1


@dataclass
class MDState:
    """Structure-of-arrays state of the engine (everything needed to continue bitwise)."""

    pos: np.ndarray      # (N,2) positions at local times tloc
    vel: np.ndarray      # (N,2)
    tloc: np.ndarray     # (N,)
    diam: np.ndarray     # (N,)
    mass: np.ndarray     # (N,)
    cell: np.ndarray     # (N,) int64
    head: np.ndarray     # (ncells,) int64
    nxt: np.ndarray      # (N,) int64
    prv: np.ndarray      # (N,) int64
    bpart: np.ndarray    # (N, MAX_BONDS) int64 partner or -1
    bstep: np.ndarray    # (N, MAX_BONDS) int64 step interval k of the bond
    nb: np.ndarray       # (N,) int64 number of bonds
    ecount: np.ndarray   # (N,) int64 event counters
    heap: np.ndarray     # (N+1,) int64
    hpos: np.ndarray     # (N+1,) int64
    etime: np.ndarray    # (N+1,) float64
    etype: np.ndarray    # (N+1,) int64
    epart: np.ndarray    # (N+1,) int64
    estamp: np.ndarray   # (N+1,) int64
    rng: np.ndarray      # (1,) uint64 xorshift state
    fpar: np.ndarray     # float parameters (see _kernels.F_*)
    ipar: np.ndarray     # int parameters (see _kernels.I_*)
    acc: np.ndarray      # float accumulators (see _kernels.A_*)
    cnt: np.ndarray      # int counters (see _kernels.C_*)
    meta: np.ndarray     # float: [energy_initial, phi, delta, thermostat_rate_per_particle,
                         #         mass_scaling, free_cooling, dry, temperature, seed]

    def args(self):
        s = self
        return (s.pos, s.vel, s.tloc, s.diam, s.mass, s.cell, s.head, s.nxt, s.prv,
                s.bpart, s.bstep, s.nb, s.ecount, s.heap, s.hpos, s.etime, s.etype,
                s.epart, s.estamp, s.rng, s.fpar, s.ipar, s.acc, s.cnt)

    def predict_args(self):
        s = self
        return (s.pos, s.vel, s.tloc, s.diam, s.cell, s.head, s.nxt, s.bpart, s.bstep,
                s.nb, s.ecount, s.heap, s.hpos, s.etime, s.etype, s.epart, s.estamp,
                s.rng, s.fpar, s.ipar)

    def copy(self) -> "MDState":
        return MDState(**{f.name: getattr(self, f.name).copy() for f in fields(self)})


class CompressionError(ValueError):
    """The requested packing fraction could not be reached for this n / box (a ValueError:
    the parameter combination is invalid)."""


def _check_range(name, value, lo, hi, lo_open, hi_open, text):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number in {text}, got {value!r}") from None
    if not in_interval(v, lo, hi, lo_open, hi_open):
        raise ValueError(f"{name} must be in {text}, got {value!r}")
    return v


def _check_int(name, value, minimum):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _seed_rng_state(gen: np.random.Generator) -> np.ndarray:
    s = np.uint64(0)
    while s == 0:
        s = gen.integers(1, 2**63, dtype=np.uint64)
    return np.array([s], dtype=np.uint64)


def _cells_for(L: float, width_min: float) -> int:
    return max(1, int(L / (width_min * (1.0 + 1e-6))))


def _new_state(pos, vel, diam, mass, box, *, s_crit, n_steps, dry, temperature, rate_pp,
               free_cooling, rng_state, bonds=None, bond_steps=None, lam=1.0, grow=0.0,
               meta=None) -> MDState:
    n = pos.shape[0]
    Lx, Ly = float(box[0]), float(box[1])
    dmax = float(diam.max())
    ncx = _cells_for(Lx, dmax)
    ncy = _cells_for(Ly, dmax)
    fpar = np.zeros(K.NFPAR)
    fpar[K.F_LX] = Lx
    fpar[K.F_LY] = Ly
    fpar[K.F_SCRIT] = s_crit
    fpar[K.F_ECB] = 1.0
    fpar[K.F_T] = temperature
    fpar[K.F_RATE] = 0.0 if free_cooling else rate_pp * n
    fpar[K.F_WX] = Lx / ncx
    fpar[K.F_WY] = Ly / ncy
    fpar[K.F_GROW] = grow
    fpar[K.F_LAM] = lam
    ipar = np.zeros(K.NIPAR, dtype=np.int64)
    ipar[K.I_N] = n
    ipar[K.I_NSTEPS] = n_steps
    ipar[K.I_WET] = 0 if dry else 1
    ipar[K.I_NCX] = ncx
    ipar[K.I_NCY] = ncy
    ipar[K.I_MAXB] = MAX_BONDS
    pos = np.ascontiguousarray(pos, dtype=np.float64).copy()
    pos[:, 0] %= Lx
    pos[:, 1] %= Ly
    pos[pos[:, 0] >= Lx, 0] = 0.0   # x % L can round up to L
    pos[pos[:, 1] >= Ly, 1] = 0.0
    st = MDState(
        pos=pos,
        vel=np.ascontiguousarray(vel, dtype=np.float64).copy(),
        tloc=np.zeros(n),
        diam=np.ascontiguousarray(diam, dtype=np.float64).copy(),
        mass=np.ascontiguousarray(mass, dtype=np.float64).copy(),
        cell=np.zeros(n, dtype=np.int64),
        head=-np.ones(ncx * ncy, dtype=np.int64),
        nxt=-np.ones(n, dtype=np.int64),
        prv=-np.ones(n, dtype=np.int64),
        bpart=-np.ones((n, MAX_BONDS), dtype=np.int64),
        bstep=np.zeros((n, MAX_BONDS), dtype=np.int64),
        nb=np.zeros(n, dtype=np.int64),
        ecount=np.zeros(n, dtype=np.int64),
        heap=np.arange(n + 1, dtype=np.int64),
        hpos=np.arange(n + 1, dtype=np.int64),
        etime=np.full(n + 1, np.inf),
        etype=np.zeros(n + 1, dtype=np.int64),
        epart=-np.ones(n + 1, dtype=np.int64),
        estamp=np.zeros(n + 1, dtype=np.int64),
        rng=rng_state,
        fpar=fpar,
        ipar=ipar,
        acc=np.zeros(K.NACC),
        cnt=np.zeros(K.NCNT, dtype=np.int64),
        meta=np.zeros(9) if meta is None else np.asarray(meta, dtype=np.float64).copy(),
    )
    if bonds is not None and len(bonds):
        bonds = np.asarray(bonds, dtype=np.int64).reshape(-1, 2)
        steps = np.zeros(len(bonds), dtype=np.int64) if bond_steps is None else np.asarray(bond_steps, dtype=np.int64)
        for (i, j), k in zip(bonds, steps):
            if dry:
                raise ValueError("bonds given for a dry system")
            if not 0 <= k < n_steps:
                raise ValueError(f"bond_steps must be in [0, n_steps-1], got {k}")
            for a, b in ((i, j), (j, i)):
                m = st.nb[a]
                if m >= MAX_BONDS:
                    raise ValueError(f"particle {a} has more than {MAX_BONDS} bonds")
                st.bpart[a, m] = b
                st.bstep[a, m] = k
                st.nb[a] += 1
        st.cnt[K.C_NBONDS] = len(bonds)
    K.cells_build(st.pos, st.cell, st.head, st.nxt, st.prv, st.fpar, st.ipar)
    K.predict_all(*st.predict_args())
    return st


def _reduced_shortest(u, v):
    """Length of the shortest vector of the 2D lattices with bases (u[k], v[k])."""
    u = u.copy()
    v = v.copy()
    for _ in range(100):
        nu = (u * u).sum(1)
        nv = (v * v).sum(1)
        sw = nv < nu
        u[sw], v[sw] = v[sw].copy(), u[sw].copy()
        nu = (u * u).sum(1)
        m = np.round((u * v).sum(1) / nu)
        if not np.any(m):
            break
        v = v - m[:, None] * u
    return np.sqrt(np.minimum((u * u).sum(1), (v * v).sum(1)))


def _best_lattice(ns, Lx, Ly):
    """Best near-triangular lattice with exactly ``ns`` sites in the periodic box.

    Enumerates all lattices containing the box lattice with index ``ns`` (basis
    (Lx/a, 0), (-b Lx/(a d), Ly/d) with a d = ns, 0 <= b < d) and returns
    (quality, (a, d, b)), quality = shortest lattice vector / ideal triangular spacing.
    """
    a_tri = math.sqrt(2 * Lx * Ly / (math.sqrt(3) * ns))
    best = (-1.0, (1, ns, 0))
    for a in range(1, ns + 1):
        if ns % a:
            continue
        d = ns // a
        b = np.arange(d)
        u = np.stack([np.full(d, Lx / a), np.zeros(d)], 1)
        v = np.stack([-b * Lx / (a * d), np.full(d, Ly / d)], 1)
        short = _reduced_shortest(u, v)
        k = int(np.argmax(short))
        if short[k] > best[0]:
            best = (float(short[k]), (a, d, int(b[k])))
    return best[0] / a_tri, best[1]


def _lattice_sites(n, Lx, Ly, gen):
    """Sites of a near-perfect triangular lattice for ``n`` discs in the box.

    Chooses the number of sites ns >= n (a few vacancies at most) that maximises the
    attainable close-packing fraction 0.9069 q^2 n / ns, q the lattice quality, then
    removes ns - n random sites.
    """
    best = None
    for ns in range(n, n + max(8, min(int(0.04 * n), 60)) + 1):
        q, abd = _best_lattice(ns, Lx, Ly)
        score = q * q * n / ns
        if best is None or score > best[0]:
            best = (score, ns, abd)
        if q > 0.9995 and ns == n:
            break
    _, ns, (a, d, b) = best
    k1, k2 = np.meshgrid(np.arange(a), np.arange(d))
    k1 = k1.ravel()
    k2 = k2.ravel()
    x = np.mod(k1 / a - k2 * b / (a * d) + 0.25 / a, 1.0) * Lx
    y = (k2 + 0.5) / d * Ly
    sites = np.stack([x, y], 1)
    keep = np.sort(gen.choice(ns, size=n, replace=False))
    return sites[keep]


def _morton_order(pos, Lx, Ly, width):
    """Permutation sorting particles along a Z-order curve of cells ``width`` wide."""
    cx = np.clip((np.mod(pos[:, 0], Lx) / width).astype(np.int64), 0, 2**15 - 1)
    cy = np.clip((np.mod(pos[:, 1], Ly) / width).astype(np.int64), 0, 2**15 - 1)
    key = np.zeros(len(pos), dtype=np.int64)
    for b in range(15):
        key |= ((cx >> b) & 1) << (2 * b)
        key |= ((cy >> b) & 1) << (2 * b + 1)
    return np.argsort(key, kind="stable")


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
        Box aspect ratio Lx/Ly in [0.25, 4].
    seed : int
        Seed (>= 0) of the initial state and of the in-kernel random-number generator.
    bridge : str
        ``"constant-force"`` (default: the paper's model, constant force E_cb/s_crit between
        contact and rupture) or ``"square-well"`` (the hysteretic square well, a different
        model); see :mod:`wetgran.md.bridge_model`.  Ignored (reported as ``"none"``) when dry.
    """

    def __init__(self, n: int = 1024, phi: float = 0.5, temperature: float = 1.0,
                 s_crit: float = 0.07, n_steps: int | None = None, dry: bool = False,
                 delta: float = 0.06, mass_scaling: bool = False,
                 thermostat_rate: float = 1.0, free_cooling: bool = False,
                 aspect: float = 1.0, seed: int = 0, *, bridge: str | None = None,
                 _state: MDState | None = None):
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
        aspect = _check_range("aspect", aspect, 0.25, 4.0, False, False, "[0.25, 4]")
        seed = _check_int("seed", seed, 0)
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

        pos, lam0, method = self._initial_positions(gen, diam, Lx, Ly, phi)
        vel = self._maxwell(gen, mass, temperature)
        meta = np.array([0.0, phi, delta, rate, float(mass_scaling), float(bool(free_cooling)),
                         float(dry), temperature, float(seed)])
        rng_state = _seed_rng_state(gen)
        if lam0 < 1.0:
            lattice = phi > PHI_LATTICE
            slow = math.sqrt(max(phi - 0.012, 0.0) / phi) if lattice and phi > 0.86 else None
            pos = self._ls_grow(pos, vel, diam, mass, (Lx, Ly), lam0, temperature, gen,
                                rate=0.005 if lattice else 0.02, swaps=200 if lattice else 10,
                                slow_from=slow)
        # spatial (Morton) order of the particle indices: neighbours close in memory
        order = _morton_order(pos, Lx, Ly, dmax)
        pos, vel, diam, mass = pos[order], vel[order], diam[order], mass[order]
        self._st = _new_state(pos, vel, diam, mass, (Lx, Ly), s_crit=s_crit, n_steps=n_steps,
                              dry=dry, temperature=temperature, rate_pp=rate,
                              free_cooling=free_cooling, rng_state=rng_state, meta=meta)
        self._st.meta[0] = self.energy_total()
        self.init_method = method
        self._wall = 0.0

    # ------------------------------------------------------------------ initialisation
    @staticmethod
    def _maxwell(gen, mass, T):
        n = mass.shape[0]
        v = gen.standard_normal((n, 2)) * np.sqrt(T / mass)[:, None]
        p = (mass[:, None] * v).sum(0) / mass.sum()
        v -= p
        ksum = float((mass[:, None] * v * v).sum())
        if ksum > 0:
            v *= math.sqrt(2 * n * T / ksum)
        return v

    @staticmethod
    def _initial_positions(gen, diam, Lx, Ly, phi):
        n = diam.shape[0]
        if phi <= PHI_RSA:
            lam0, method = 1.0, "random insertion"
        elif phi <= PHI_LATTICE:
            lam0, method = math.sqrt(PHI_RSA / phi), "random insertion + LS growth"
        else:
            lam0, method = None, "perturbed triangular lattice + LS growth"
        if lam0 is not None:
            return Simulation._rsa(gen, diam, Lx, Ly, lam0), lam0, method
        # perturbed triangular lattice commensurate with the box (few vacancies)
        pos = _lattice_sites(n, Lx, Ly, gen)
        amp = 0.002
        pos = pos + gen.uniform(-amp, amp, size=pos.shape)
        pos[:, 0] %= Lx
        pos[:, 1] %= Ly
        pos[pos[:, 0] >= Lx, 0] = 0.0   # x % L can round up to L
        pos[pos[:, 1] >= Ly, 1] = 0.0
        ax = ay = math.sqrt(Lx * Ly / n)
        # largest scale without overlaps
        from scipy.spatial import cKDTree
        tree = cKDTree(pos, boxsize=(Lx, Ly))
        pairs = tree.query_pairs(1.5 * max(ax, ay) + float(diam.max()), output_type="ndarray")
        d = pos[pairs[:, 0]] - pos[pairs[:, 1]]
        d[:, 0] -= Lx * np.round(d[:, 0] / Lx)
        d[:, 1] -= Ly * np.round(d[:, 1] / Ly)
        r = np.sqrt((d * d).sum(1))
        sig = 0.5 * (diam[pairs[:, 0]] + diam[pairs[:, 1]])
        lam0 = min(1.0, 0.999 * float(np.min(r / sig)))
        return pos, lam0, method

    @staticmethod
    def _rsa(gen, diam, Lx, Ly, lam0):
        n = diam.shape[0]
        st = np.array([gen.integers(1, 2**63, dtype=np.uint64)], dtype=np.uint64)
        order = np.argsort(-diam, kind="stable")
        buf = np.zeros((n, 2))
        placed = K.rsa_kernel(buf, np.ascontiguousarray(diam[order] * lam0), Lx, Ly, st, 1000000)
        if placed < n:
            raise RuntimeError(f"random insertion failed after placing {placed} of {n} discs")
        pos = np.zeros((n, 2))
        pos[order] = buf
        return pos

    @staticmethod
    def _ls_grow(pos, vel, diam, mass, box, lam0, T, gen, rate=0.02, max_events=None, swaps=10,
                 chunk_cap=2000, slow_from=None):
        """Lubachevsky-Stillinger growth of the diameter scale from lam0 to 1 (dry, exact).

        Velocities are rescaled to T and diameter swaps attempted every half time unit.
        From the diameter scale ``slow_from`` on, the growth rate is divided by 5 and the
        swap effort multiplied by 10.  A chunk needing more than ``chunk_cap`` events per
        particle means the packing has jammed.
        """
        n = pos.shape[0]
        st = _new_state(pos, vel, diam, mass, box, s_crit=0.07, n_steps=1, dry=True,
                        temperature=T, rate_pp=0.0, free_cooling=True,
                        rng_state=_seed_rng_state(gen), lam=lam0, grow=rate)
        if max_events is None:
            max_events = 10000 * n + 10**6
        total = 0
        chunk_t = 0.5
        cap = chunk_cap * n
        rate_min = rate * 1e-3
        while st.fpar[K.F_LAM] < 1.0:
            remaining = (1.0 - st.fpar[K.F_LAM]) / rate
            last = remaining <= chunk_t
            dt = remaining if last else chunk_t
            if slow_from is not None and st.fpar[K.F_LAM] >= slow_from:
                # final approach to a dense target: grow slowly, swap a lot
                rate *= 0.2
                swaps *= 3
                st.fpar[K.F_GROW] = rate
                slow_from = None
                K.predict_all(*st.predict_args())
                continue
            done = K.run_kernel(*st.args(), cap, dt)
            total += done
            if done >= cap and rate > rate_min and total < max_events:
                # nearly jammed: slow down further and swap harder
                rate *= 0.3
                swaps = min(2 * swaps, 3000)
                st.fpar[K.F_GROW] = rate
                last = False
            elif done >= cap or total >= max_events:
                phi_now = float(np.sum(np.pi * diam**2 / 4)) * st.fpar[K.F_LAM] ** 2 / (box[0] * box[1])
                phi_target = phi_now / st.fpar[K.F_LAM] ** 2
                raise CompressionError(
                    f"phi={phi_target:.4g} cannot be reached for n={n}: compression (Lubachevsky-"
                    f"Stillinger growth with diameter swaps) jammed at phi={phi_now:.4f}; this "
                    f"periodic box fits no dense enough triangular crystal. Use phi <= "
                    f"{math.floor((phi_now - 0.002) * 1000) / 1000:.3f}, another n (e.g. 1000, 2000, 4096) "
                    f"or another aspect")
            if last:
                st.fpar[K.F_LAM] = 1.0
            # rescale velocities to T (growth heats the system), remove drift, re-predict
            v = st.vel
            m = st.mass    # swaps exchange masses together with diameters
            v -= (m[:, None] * v).sum(0) / m.sum()
            ks = float((m[:, None] * v * v).sum())
            v *= math.sqrt(2 * n * T / ks)
            if last:
                break
            # diameter swaps let the packing relax its size mismatch (no overlaps created)
            K.swap_sweep(st.pos, st.diam, st.mass, st.cell, st.head, st.nxt, st.fpar,
                         st.ipar, st.rng, swaps * n)
            st.ecount += 1
            K.predict_all(*st.predict_args())
        vel[:] = st.vel
        diam[:] = st.diam
        mass[:] = st.mass
        return st.pos.copy()

    # --------------------------------------------------------------------- factories
    @classmethod
    def from_arrays(cls, positions, velocities, diameters, box, *, masses=None, bonds=None,
                    bond_steps=None, s_crit=0.07, n_steps=None, dry=False, temperature=1.0,
                    thermostat_rate=1.0, free_cooling=True, seed=0, bridge=None) -> "Simulation":
        """A simulation from explicit arrays (few-body tests, custom set-ups).

        ``bonds`` is an (M,2) list of bridged pairs, ``bond_steps`` their step intervals
        (default 0: near contact).  No overlap check is made beyond ``max_overlap``.
        """
        pos = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        n = pos.shape[0]
        _check_int("n", n, 2)
        s_crit = _check_range("s_crit", s_crit, 0.0, 0.2, True, False, "(0, 0.2]")
        if n_steps is not None:
            n_steps = _check_int("n_steps", n_steps, 1)
        _, n_steps = resolve_bridge(bridge, n_steps)
        temperature = _check_range("temperature", temperature, 0.0, None, True, False, "(0, inf)")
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
                        bonds=bonds, bond_steps=bond_steps, meta=meta)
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

    # ------------------------------------------------------------------ running
    def run(self, events: int | None = None, time: float | None = None) -> int:
        """Run ``events`` events and/or up to ``time`` time units, whichever comes first.

        Returns the number of events processed.  Positions are synchronised at the end.
        """
        if events is None and time is None:
            raise ValueError("run() needs events or time")
        max_ev = np.iinfo(np.int64).max if events is None else _check_int("events", events, 0)
        t_end = np.inf if time is None else _check_range("time", time, 0.0, None, False, False, "[0, inf)")
        t0 = _time.perf_counter()
        nev = K.run_kernel(*self._st.args(), max_ev, t_end)
        self._wall += _time.perf_counter() - t0
        return int(nev)

    def advance(self, dt: float) -> int:
        """Run all events up to time t + dt; positions are synchronised at t + dt."""
        dt = float(dt)
        if not (dt >= 0.0 and dt < math.inf):
            raise ValueError(f"dt must be in [0, inf), got {dt!r}")
        t0 = _time.perf_counter()
        nev = K.run_kernel(*self._st.args(), np.iinfo(np.int64).max, float(dt))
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
        """(labels (N,), sizes (n_clusters,)): connected components of the bridge graph."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components
        n = self.n
        bp = self.bond_pairs()
        g = coo_matrix((np.ones(len(bp)), (bp[:, 0], bp[:, 1])), shape=(n, n))
        nc, labels = connected_components(g, directed=False)
        sizes = np.bincount(labels, minlength=nc)
        return labels.astype(np.int64), sizes

    def g_of_s(self, s_max: float = 0.5, bins: int = 50, samples: int = 1,
               dt: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
        """Near-contact pair correlation g(s) of the surface separation s.

        Normalised with the exact ideal-gas count of pairs in each shell (area
        2 pi r dr with r = (d_i + d_j)/2 + s), so g -> 1 at large s.  With ``samples`` > 1
        the system is advanced by ``dt`` between samples.  Returns (bin centres, g).
        """
        edges = np.linspace(0.0, s_max, bins + 1)
        hist = np.zeros(bins)
        st = self._st
        n = self.n
        for k in range(samples):
            if k:
                self.advance(dt)
            _, s = self._near_pairs(s_max)
            hist += np.histogram(s, bins=edges)[0]
        Lx, Ly = self.box
        sc = 0.5 * (edges[1:] + edges[:-1])
        ds = np.diff(edges)
        # sum over ordered pairs i != j of 2 pi (sigma_ij + s) ds / A, halved for unordered
        sum_sig = (n - 1) * float(np.sum(st.diam))
        ideal = np.pi * ds / (Lx * Ly) * (n * (n - 1) * sc + sum_sig) * samples
        return sc, hist / ideal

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
            "temperature_target": self.temperature_target,
            "time": self.time,
            "time_measured": float(t),
            "elapsed": float(t),     # alias of time_measured (simulated time), kept one release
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

    def __repr__(self) -> str:
        return (f"Simulation(n={self.n}, phi={self.phi:.4f}, dry={self.dry}, "
                f"bridge={self.bridge!r}, n_steps={self.n_steps}, s_crit={self.s_crit}, time={self.time:.4g})")

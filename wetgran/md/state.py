"""The engine's state: a structure-of-arrays dataclass and its construction.

:class:`MDState` holds everything the kernels need to continue a run bitwise; :func:`_new_state`
builds one from positions, velocities, diameters and masses (cell lists and the first event
predictions included).  Parameter checks shared by the front ends live here too.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..domain import in_interval
from ..tolerances import MD_CELL_MARGIN_DRY, MD_CELL_MARGIN_WET
from . import _kernels as K

#: Capacity of the per-particle bond lists.  In 2D at most 7 discs (diameter ratio
#: <= 1.22, s_crit <= 0.2) fit within bridge range of a disc, so 10 is never reached.
MAX_BONDS = 10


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


def cell_margin_for(dry: bool) -> float:
    """The cell hysteresis margin [d] a new state gets (wetgran.tolerances)."""
    return MD_CELL_MARGIN_DRY if dry else MD_CELL_MARGIN_WET


def _cells_for(L: float, width_min: float) -> int:
    return max(1, int(L / (width_min * (1.0 + 1e-6))))


def _new_state(pos, vel, diam, mass, box, *, s_crit, n_steps, dry, temperature, rate_pp,
               free_cooling, rng_state, bonds=None, bond_steps=None, lam=1.0, grow=0.0,
               meta=None, cell_margin=None) -> MDState:
    n = pos.shape[0]
    Lx, Ly = float(box[0]), float(box[1])
    dmax = float(diam.max())
    # cell hysteresis margin [d] (_kernels._cell_exit): cells at least d_max + 2 margin wide
    margin = cell_margin_for(dry) if cell_margin is None else float(cell_margin)
    ncx = _cells_for(Lx, dmax + 2 * margin)
    ncy = _cells_for(Ly, dmax + 2 * margin)
    if min(ncx, ncy) < 3:      # a box of fewer than 3 cells is searched whole: no margin needed
        margin = 0.0
        ncx, ncy = _cells_for(Lx, dmax), _cells_for(Ly, dmax)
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
    fpar[K.F_MARGIN] = margin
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



"""Numba kernels of the event-driven MD engine (pure functions on arrays).

Everything that runs per event lives here, in one module, so that numba's on-disk cache
(``cache=True`` through :data:`wetgran._jit.jit`) is invalidated as a whole when this file
changes (numba does not track cache dependencies across modules).

Scheme
------
* Delayed states: particle ``i``'s position ``pos[i]`` is valid at its local time
  ``tloc[i]``; only the particles taking part in an event are brought forward.
* One scheduled event per particle (its earliest predicted event) in an *indexed* binary
  min-heap of ``N + 1`` slots (slot ``N`` is the Andersen thermostat).  A pair event stores
  the partner's event counter at prediction time (``estamp``); when it is popped and the
  partner's counter has moved on, it is stale and the particle is simply re-predicted
  (lazy invalidation).  Cell crossings do not change a trajectory and do not bump counters.
* Cell lists (doubly linked) with cells at least one maximal hard-core diameter wide:
  unbonded pairs only interact at contact.  Bonded pairs are predicted through the
  per-particle bond lists, independently of cells.
* The event loop prefetches the data of the disc whose event most likely comes next (the heap
  root's earlier child): once the state outgrows a core's cache, a prediction otherwise
  waits for each of them in turn.
* Time is measured from the start of each ``run_kernel`` call: at its end all particles are
  synchronised to the final time and all times are shifted back to zero (keeps the clock
  small so that round-off stays at the 1e-16 level in long runs).

Staircase potential of a bridged pair (surface separation ``s``): with
``s_k = k * s_crit / n_steps`` the pair in *step interval* ``k`` (``s_k <= s < s_{k+1}``,
``k = 0 .. n_steps-1``) has energy ``U = k * E_cb / n_steps``.  Crossing ``s_{k+1}``
outwards costs ``E_cb / n_steps`` of radial kinetic energy (else: elastic reflection);
crossing ``s_n = s_crit`` ruptures the bridge and the whole ``E_cb`` is dissipated.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from wetgran._jit import jit, jit_inline

if numba.config.DISABLE_JIT:
    def prefetch(a, k):
        """Plain Python: nothing to prefetch."""
else:
    from llvmlite import ir
    from numba import types
    from numba.core import cgutils
    from numba.extending import intrinsic

    @intrinsic
    def prefetch(typingctx, a, k):
        """Ask the CPU to start loading element ``k`` of the C-contiguous array ``a`` (flat
        index) into its caches (``llvm.prefetch``: read, high locality); no effect on results,
        and no fault for any address."""
        if not isinstance(a, types.Array) or not isinstance(k, types.Integer):
            return None

        def codegen(context, builder, signature, args):
            ary = context.make_array(signature.args[0])(context, builder, args[0])
            idx = context.cast(builder, args[1], signature.args[1], types.intp)
            i8p = ir.IntType(8).as_pointer()
            i32 = ir.IntType(32)
            fn = cgutils.get_or_insert_function(
                builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]), "llvm.prefetch.p0")
            builder.call(fn, [builder.bitcast(builder.gep(ary.data, [idx]), i8p), i32(0), i32(3), i32(1)])
            return context.get_dummy_value()
        return types.void(a, k), codegen

# --- event types ---------------------------------------------------------------------
EV_NONE = 0
EV_CORE = 1     # hard-core contact (elastic; forms a bridge in wet mode)
EV_IN = 2       # bridged pair crosses a step inwards
EV_OUT = 3      # bridged pair reaches a step from inside (cross, reflect or rupture)
EV_CELL = 4     # cell crossing (partner field holds the direction 0:+x 1:-x 2:+y 3:-y)
EV_THERMO = 5   # Andersen kick (heap slot N)

# --- integer counters (cnt) ----------------------------------------------------------
C_EVENTS = 0
C_COLL = 1
C_FORM = 2
C_IN = 3
C_OUT = 4
C_REFL = 5
C_RUPT = 6
C_THERMO = 7
C_CELL = 8
C_STALE = 9
C_NBONDS = 10      # current number of bridges (not a window counter)
C_OVERFLOW = 11    # bridges not formed because a bond list was full (should stay 0)
C_TOTAL = 12       # cumulative events since creation (not a window counter)
NCNT = 16

# --- float accumulators (acc) ----------------------------------------------------------
A_KXX = 0     # time integral of sum m vx vx over the measurement window
A_KYY = 1
A_KXY = 2
A_VXX = 3     # sum over impulsive events of r_ij,x dp_i,x (window)
A_VYY = 4
A_VXY = 5
A_BOND = 6    # time integral of the number of bridges (window)
A_DISS = 7    # cumulative dissipated energy (ruptures), never reset
A_WORK = 8    # cumulative thermostat work, never reset
A_TIME = 9    # elapsed time of the measurement window
A_TTOT = 10   # total simulated time, never reset
A_CXX = 11    # scratch: current sum m vx vx
A_CYY = 12
A_CXY = 13
A_TLAST = 14  # scratch: time of the last kinetic-integral update
NACC = 16

# --- float parameters (fpar) -----------------------------------------------------------
F_LX = 0
F_LY = 1
F_SCRIT = 2
F_ECB = 3
F_T = 4
F_RATE = 5    # total thermostat rate (N * rate per particle); 0: no thermostat
F_WX = 6      # cell widths
F_WY = 7
F_GROW = 8    # Lubachevsky-Stillinger growth rate of the diameter scale (0 in production)
F_LAM = 9     # diameter scale at time 0 of the current segment (1 in production)
F_MARGIN = 10  # cell hysteresis margin: a disc changes cell this far beyond the edge [d]
NFPAR = 12

# --- integer parameters (ipar) ---------------------------------------------------------
I_N = 0
I_NSTEPS = 1
I_WET = 2
I_NCX = 3
I_NCY = 4
I_MAXB = 5
NIPAR = 8

INF = np.inf

# --- near-contact pair histogram (ph array: header, then the histogram) ----------------
PH_ON = 0      # 1.0: accumulate; 0.0: off (the trajectory never depends on it)
PH_SMAX = 1    # largest surface separation s_max [d]
PH_NBIN = 2    # number of bins on [0, s_max)
PH_TIME = 3    # accumulated time of the histogram window [time]
PH_HALF = 4    # half-width of the cell stencil searched for pairs [cells]
PH_SEGS = 5    # pair segments integrated (a cost counter)
PH_DMAX = 6    # largest diameter [d] (with s_max: the pair range searched)
PH_HDR = 8     # ph[PH_HDR + k], k < nbin: pair-time sum_pairs int dt [s in bin k] [time];
#                ph[PH_HDR + nbin + k], k = 0 .. nbin: crossings of edge s = k s_max/nbin (k >= 1;
#                both directions; k = 0, contact, is left to the collision counter)


# ===================================================================== random numbers
@jit
def rng_next(st):
    """xorshift64 (Marsaglia 13/7/17) on a saveable uint64 state array ``st[0]``."""
    x = st[0]
    x ^= x << np.uint64(13)
    x ^= x >> np.uint64(7)
    x ^= x << np.uint64(17)
    st[0] = x
    return x


@jit
def rng_uniform(st):
    """Uniform double in (0, 1] from the top 53 bits."""
    return (float(rng_next(st) >> np.uint64(11)) + 1.0) * (1.0 / 9007199254740992.0)


@jit
def rng_normal2(st):
    """Two independent standard normals (Box-Muller)."""
    u1 = rng_uniform(st)
    u2 = rng_uniform(st)
    r = math.sqrt(-2.0 * math.log(u1))
    a = 2.0 * math.pi * u2
    return r * math.cos(a), r * math.sin(a)


# ============================================================================ heap
@jit_inline
def heap_update_key(idx, key, heap, hpos, hkey, n):
    """Restore the heap property after slot ``idx``'s time changed to ``key`` (sift up or down).
    The heap stores its keys inline (``hkey[p] = etime[heap[p]]``): the sift compares contiguous
    keys instead of gathering ``etime`` at random particles (it matters once the state outgrows
    the cache)."""
    p = hpos[idx]
    while p > 0:
        q = (p - 1) >> 1
        kq = hkey[q]
        if kq > key:
            hq = heap[q]
            heap[p] = hq
            hkey[p] = kq
            hpos[hq] = p
            p = q
        else:
            break
    while True:
        c = 2 * p + 1
        if c >= n:
            break
        kc = hkey[c]
        if c + 1 < n:
            kc1 = hkey[c + 1]
            if kc1 < kc:
                c += 1
                kc = kc1
        if kc < key:
            hc = heap[c]
            heap[p] = hc
            hkey[p] = kc
            hpos[hc] = p
            p = c
        else:
            break
    heap[p] = idx
    hkey[p] = key
    hpos[idx] = p


@jit
def heap_build(heap, hpos, etime):
    order = np.argsort(etime, kind="mergesort")
    for p in range(order.shape[0]):
        heap[p] = order[p]
        hpos[order[p]] = p


# ===================================================================== cell lists
@jit
def cell_insert(i, c, cell, head, nxt, prv):
    cell[i] = c
    h = head[c]
    nxt[i] = h
    prv[i] = -1
    if h >= 0:
        prv[h] = i
    head[c] = i


@jit
def cell_remove(i, cell, head, nxt, prv):
    c = cell[i]
    p = prv[i]
    q = nxt[i]
    if p >= 0:
        nxt[p] = q
    else:
        head[c] = q
    if q >= 0:
        prv[q] = p
    nxt[i] = -1
    prv[i] = -1


@jit
def cells_build(pos, cell, head, nxt, prv, fpar, ipar):
    n = ipar[I_N]
    ncx = ipar[I_NCX]
    ncy = ipar[I_NCY]
    for c in range(head.shape[0]):
        head[c] = -1
    for i in range(n):
        cx = int(math.floor(pos[i, 0] / fpar[F_WX]))
        cy = int(math.floor(pos[i, 1] / fpar[F_WY]))
        if cx < 0:
            cx = 0
        if cx >= ncx:
            cx = ncx - 1
        if cy < 0:
            cy = 0
        if cy >= ncy:
            cy = ncy - 1
        cell_insert(i, cy * ncx + cx, cell, head, nxt, prv)


# ======================================================================== helpers
@jit
def min_image(d, L):
    if d > 0.5 * L:
        return d - L
    if d < -0.5 * L:
        return d + L
    return d


@jit
def find_bond(i, j, bpart, nb):
    for m in range(nb[i]):
        if bpart[i, m] == j:
            return m
    return -1


@jit
def bond_remove_slot(i, m, bpart, bstep, nb):
    last = nb[i] - 1
    bpart[i, m] = bpart[i, last]
    bstep[i, m] = bstep[i, last]
    bpart[i, last] = -1
    bstep[i, last] = 0
    nb[i] = last


# ====================================================================== prediction

@jit
def _neighbour_span(c, n):
    """First cell index and count of the periodic neighbour span of cell c among n cells along
    one axis: the 3 cells c-1, c, c+1, or all n cells when there are fewer than 3."""
    if n >= 3:
        return c - 1, 3
    return 0, n


@jit
def _cell_exit(x, v, c, w, d0, m):
    """Time until a particle at coordinate x with velocity v is the margin m beyond cell c
    (width w) along one axis, and the direction code d0 (upper wall) or d0 + 1 (lower wall);
    (INF, -1) at rest.  With m > 0 a disc that rattles across a cell edge keeps its cell
    until it is m beyond it (hysteresis); the cells are then at least d_max + 2 m wide, so
    that the 3 x 3 stencil still holds every disc a disc can touch."""
    if v > 0.0:
        tc = ((c + 1) * w + m - x) / v
        d = d0
    elif v < 0.0:
        tc = (c * w - m - x) / v
        d = d0 + 1
    else:
        return INF, -1
    return (tc if tc > 0.0 else 0.0), d


@jit_inline
def predict(i, t, pos, vel, tloc, diam, cell, head, nxt, bpart, bstep, nb, ecount,
            etime, etype, epart, estamp, fpar, ipar):
    """Earliest event of particle ``i`` from time ``t``; stores it in the event arrays."""
    Lx = fpar[F_LX]
    Ly = fpar[F_LY]
    ncx = ipar[I_NCX]
    ncy = ipar[I_NCY]
    dti = t - tloc[i]
    vxi = vel[i, 0]
    vyi = vel[i, 1]
    xi = pos[i, 0] + vxi * dti
    yi = pos[i, 1] + vyi * dti

    # --- cell crossing
    c = cell[i]
    cx = c % ncx
    cy = c // ncx
    wx = fpar[F_WX]
    wy = fpar[F_WY]
    best = INF
    btype = EV_NONE
    bpartner = -1
    cm = fpar[F_MARGIN]
    for axis in range(2):  # the x (directions 0, 1) and y (directions 2, 3) cell walls
        tc, d = _cell_exit(xi if axis == 0 else yi, vxi if axis == 0 else vyi,
                           cx if axis == 0 else cy, wx if axis == 0 else wy, 2 * axis, cm)
        if tc < best:
            best = tc
            btype = EV_CELL
            bpartner = d

    # --- bridged pairs (staircase)
    nst = ipar[I_NSTEPS]
    ds = fpar[F_SCRIT] / nst   # step width: step k's inner edge is at s = k ds
    for m in range(nb[i]):
        j = bpart[i, m]
        k = bstep[i, m]
        dtj = t - tloc[j]
        dx = min_image(xi - (pos[j, 0] + vel[j, 0] * dtj), Lx)
        dy = min_image(yi - (pos[j, 1] + vel[j, 1] * dtj), Ly)
        dvx = vxi - vel[j, 0]
        dvy = vyi - vel[j, 1]
        sig = 0.5 * (diam[i] + diam[j])
        r2 = dx * dx + dy * dy
        b = dx * dvx + dy * dvy
        v2 = dvx * dvx + dvy * dvy
        tau = INF
        typ = EV_NONE
        if b < 0.0:
            a = sig + k * ds
            disc = b * b - v2 * (r2 - a * a)
            if disc > 0.0:
                tau = (r2 - a * a) / (-b + math.sqrt(disc))
                if tau < 0.0:
                    tau = 0.0
                typ = EV_CORE if k == 0 else EV_IN
        if typ == EV_NONE and v2 > 0.0:
            cc = sig + (k + 1) * ds
            disc = b * b - v2 * (r2 - cc * cc)
            if disc < 0.0:
                disc = 0.0
            if b > 0.0:
                tau = (cc * cc - r2) / (b + math.sqrt(disc))
            else:
                tau = (-b + math.sqrt(disc)) / v2
            if tau < 0.0:
                tau = 0.0
            typ = EV_OUT
        if tau < best:
            best = tau
            btype = typ
            bpartner = j

    # --- hard-core contacts with neighbours (3x3 cells; all cells if fewer than 3)
    lam = fpar[F_LAM] + fpar[F_GROW] * t
    gam = fpar[F_GROW]
    # the stencil's cells walked with a wrap test instead of a modulo per cell (integer
    # division was a third of the prediction's time)
    sx, nxr = _neighbour_span(cx, ncx)
    sy, nyr = _neighbour_span(cy, ncy)
    if sx < 0:
        sx += ncx
    if sy < 0:
        sy += ncy
    ccy = sy
    for oy in range(nyr):
        row = ccy * ncx
        ccx = sx
        for ox in range(nxr):
            j = head[row + ccx]
            ccx += 1
            if ccx == ncx:
                ccx = 0
            while j >= 0:
                if j != i:
                    dtj = t - tloc[j]
                    dx = min_image(xi - (pos[j, 0] + vel[j, 0] * dtj), Lx)
                    dy = min_image(yi - (pos[j, 1] + vel[j, 1] * dtj), Ly)
                    dvx = vxi - vel[j, 0]
                    dvy = vyi - vel[j, 1]
                    sig0 = 0.5 * (diam[i] + diam[j])
                    sig = sig0 * lam
                    if gam == 0.0:
                        # fixed diameters (production): only an approaching pair can touch
                        B = dx * dvx + dy * dvy
                        A = 1.0
                        go = B < 0.0
                        if go:
                            A = dvx * dvx + dvy * dvy
                    else:
                        # Lubachevsky-Stillinger growth: contact distance sig0 (lam + gam t)
                        sdot = sig0 * gam
                        B = dx * dvx + dy * dvy - sig * sdot
                        A = dvx * dvx + dvy * dvy - sdot * sdot
                        go = B < 0.0 or A < 0.0
                    if go:
                        C = dx * dx + dy * dy - sig * sig
                        D = B * B - A * C
                        # tau = C / (-B + sqrt(D)) >= C / (-2 B) when A, C > 0 and B < 0: a pair
                        # that cannot touch before the best event so far needs no root
                        if D >= 0.0 and not (A > 0.0 and C > 0.0 and C >= -2.0 * B * best):
                            den = -B + math.sqrt(D)
                            if den > 0.0:
                                tau = C / den
                                if tau < 0.0:
                                    tau = 0.0
                                if tau < best:
                                    best = tau
                                    btype = EV_CORE
                                    bpartner = j
                j = nxt[j]
        ccy += 1
        if ccy == ncy:
            ccy = 0

    etime[i] = t + best
    etype[i] = btype
    epart[i] = bpartner
    if btype == EV_CORE or btype == EV_IN or btype == EV_OUT:
        estamp[i] = ecount[bpartner]
    else:
        estamp[i] = 0


@jit
def predict_all(pos, vel, tloc, diam, cell, head, nxt, bpart, bstep, nb, ecount,
                heap, hpos, etime, etype, epart, estamp, rng, fpar, ipar):
    """Predict every particle's event and the next thermostat kick from time 0; build heap."""
    n = ipar[I_N]
    for i in range(n):
        predict(i, 0.0, pos, vel, tloc, diam, cell, head, nxt, bpart, bstep, nb, ecount,
                etime, etype, epart, estamp, fpar, ipar)
    if fpar[F_RATE] > 0.0:
        etime[n] = -math.log(rng_uniform(rng)) / fpar[F_RATE]
    else:
        etime[n] = INF
    etype[n] = EV_THERMO
    epart[n] = -1
    heap_build(heap, hpos, etime)


# ============================================================ near-contact pair histogram
@jit_inline
def _ph_time_below(R2, r02, b, v2, T):
    """Time in [0, T] during which r^2(tau) = r02 + 2 b tau + v2 tau^2 < R2 (v2 > 0 and
    min r^2 < R2 < max(r^2(0), r^2(T)) assumed by the caller) [time]."""
    c = r02 - R2
    disc = b * b - v2 * c
    if disc <= 0.0:
        return 0.0
    sq = math.sqrt(disc)
    # roots tau_- <= tau_+ of v2 tau^2 + 2 b tau + c, in the cancellation-free form
    if b >= 0.0:
        q = -(b + sq)
        t1 = q / v2
        t2 = c / q if q != 0.0 else 0.0
    else:
        q = -b + sq
        t1 = c / q
        t2 = q / v2
    lo = t1 if t1 < t2 else t2
    hi = t2 if t1 < t2 else t1
    if lo < 0.0:
        lo = 0.0
    if hi > T:
        hi = T
    return hi - lo if hi > lo else 0.0


@jit_inline
def _ph_pair(i, j, t0, t1, pos, vel, tloc, diam, fpar, ipar, ph):
    """Add to ph the exact time the pair (i, j) spends in each surface-separation bin on
    its free flight from t0 to t1 (neither velocity changes in between): with
    r^2(tau) = |d0 + dv tau|^2 the time below each bin edge comes from the roots of a
    quadratic; the crossings of each edge are counted as well.  Periodic images: the minimum image at t0, or (for an axis with fewer than
    2 h + 3 cells, h the stencil half-width) every image within three box lengths."""
    T = t1 - t0
    if T <= 0.0:
        return
    Lx = fpar[F_LX]
    Ly = fpar[F_LY]
    smax = ph[PH_SMAX]
    nbin = int(ph[PH_NBIN])
    ds = smax / nbin
    sig = 0.5 * (diam[i] + diam[j])
    rmax = sig + smax
    rmax2 = rmax * rmax
    dti = t0 - tloc[i]
    dtj = t0 - tloc[j]
    dvx = vel[i, 0] - vel[j, 0]
    dvy = vel[i, 1] - vel[j, 1]
    dx0 = min_image((pos[i, 0] + vel[i, 0] * dti) - (pos[j, 0] + vel[j, 0] * dtj), Lx)
    dy0 = min_image((pos[i, 1] + vel[i, 1] * dti) - (pos[j, 1] + vel[j, 1] * dtj), Ly)
    v2 = dvx * dvx + dvy * dvy
    need = 2 * int(ph[PH_HALF]) + 3
    kx = 3 if ipar[I_NCX] < need else 0
    ky = 3 if ipar[I_NCY] < need else 0
    for ix in range(-kx, kx + 1):
        dx = dx0 + ix * Lx
        for iy in range(-ky, ky + 1):
            dy = dy0 + iy * Ly
            r02 = dx * dx + dy * dy
            b = dx * dvx + dy * dvy
            # closest approach on [0, T]
            if v2 > 0.0:
                ts = -b / v2
                if ts < 0.0:
                    ts = 0.0
                elif ts > T:
                    ts = T
            else:
                ts = 0.0
            rmin2 = r02 + ts * (2.0 * b + v2 * ts)
            if rmin2 >= rmax2:
                continue
            rT2 = r02 + T * (2.0 * b + v2 * T)
            rend2 = r02 if r02 > rT2 else rT2
            ph[PH_SEGS] += 1.0
            rmin = math.sqrt(rmin2) if rmin2 > 0.0 else 0.0
            k0 = int((rmin - sig) / ds) + 1  # first edge above the closest approach
            if k0 < 1:
                k0 = 1
            prev = 0.0
            xo = PH_HDR + nbin  # edge-crossing counts follow the pair-times
            for k in range(k0, nbin + 1):
                R = sig + k * ds
                R2 = R * R
                if R2 >= rend2:
                    f = T
                else:
                    f = _ph_time_below(R2, r02, b, v2, T)
                    # r^2 falls from r02 to rmin2, then rises to rT2: edge crossed inwards
                    # if below r0, outwards if below r(T)
                    ph[xo + k] += (1.0 if R2 < r02 else 0.0) + (1.0 if R2 < rT2 else 0.0)
                ph[PH_HDR + k - 1] += f - prev
                prev = f
                if f >= T:
                    break


@jit_inline
def _ph_near(i, j, t0, t1, pos, vel, tloc, fpar, rmax2):
    """Quick test (minimum image, no division): can the pair come within sqrt(rmax2) on
    [t0, t1]?  (rmax2 for the largest pair; _ph_pair then uses the pair's own range.)"""
    T = t1 - t0
    if T <= 0.0:
        return False
    dti = t0 - tloc[i]
    dtj = t0 - tloc[j]
    dx = min_image((pos[i, 0] + vel[i, 0] * dti) - (pos[j, 0] + vel[j, 0] * dtj), fpar[F_LX])
    dy = min_image((pos[i, 1] + vel[i, 1] * dti) - (pos[j, 1] + vel[j, 1] * dtj), fpar[F_LY])
    r02 = dx * dx + dy * dy
    if r02 < rmax2:
        return True
    dvx = vel[i, 0] - vel[j, 0]
    dvy = vel[i, 1] - vel[j, 1]
    b = dx * dvx + dy * dvy
    if b >= 0.0:
        return False
    v2 = dvx * dvx + dvy * dvy
    if -b >= v2 * T:  # still approaching at t1: the closest point is the end
        return r02 + T * (2.0 * b + v2 * T) < rmax2
    return r02 * v2 - b * b < rmax2 * v2


@jit_inline
def _ph_span(c, n, h):
    """First cell and count of the periodic stencil c-h .. c+h along one axis of n cells
    (all n cells when there are fewer than 2h+1)."""
    if n >= 2 * h + 1:
        s0 = c - h
        if s0 < 0:
            s0 += n
        return s0, 2 * h + 1
    return 0, n


@jit_inline
def _ph_path_extent(p, v, tl, t0, t1, origin):
    """(low, high) of one coordinate of a free path over [t0, t1], relative to ``origin``."""
    a = p + v * (t0 - tl) - origin
    b = p + v * (t1 - tl) - origin
    if a > b:
        a, b = b, a
    return a, b


@jit_inline
def _ph_cell_gap(a, w, lo, hi, m):
    """Gap along one axis between a path spanning [lo, hi] (local to its cell of width w) and
    the discs of the cell ``a`` cells away, which lie within the margin m of it (0 for the
    path's own cell and for overlaps)."""
    if a > 0:
        g = (a - 1) * w + (w - hi) - m
    elif a < 0:
        g = (-a - 1) * w + lo - m
    else:
        g = 0.0
    if g < 0.0:
        g = 0.0
    return g


@jit_inline
def _ph_neighbours(i, t, tseg, pos, vel, tloc, diam, cell, head, nxt, fpar, ipar, ph, only_above):
    """Integrate the pairs (i, j) with j in the cell stencil of i (j > i only if
    ``only_above``) over [max(tseg[i], tseg[j]), t].  The stencil is (2h+1)^2 cells without
    the corner cells that lie farther than the pair range from i's cell."""
    ncx = ipar[I_NCX]
    ncy = ipar[I_NCY]
    h = int(ph[PH_HALF])
    c = cell[i]
    cx = c % ncx
    cy = c // ncx
    sx, nxr = _ph_span(cx, ncx, h)
    sy, nyr = _ph_span(cy, ncy, h)
    full = ncx < 2 * h + 1 or ncy < 2 * h + 1
    wx = fpar[F_WX]
    wy = fpar[F_WY]
    rmax = ph[PH_SMAX] + ph[PH_DMAX]  # the largest pair range
    rmax2 = rmax * rmax
    ti = tseg[i]
    # i's path since ti, in coordinates local to its cell: cells farther from it than the
    # pair range are skipped
    ua, ub = _ph_path_extent(pos[i, 0], vel[i, 0], tloc[i], ti, t, cx * wx)
    va, vb = _ph_path_extent(pos[i, 1], vel[i, 1], tloc[i], ti, t, cy * wy)
    ccy = sy
    for oy in range(nyr):
        gy = _ph_cell_gap(oy - h, wy, va, vb, fpar[F_MARGIN])
        ccx = sx
        for ox in range(nxr):
            gx = _ph_cell_gap(ox - h, wx, ua, ub, fpar[F_MARGIN])
            if full or gx * gx + gy * gy < rmax2:
                j = head[ccy * ncx + ccx]
                while j >= 0:
                    if j != i and (j > i or not only_above):
                        t0 = tseg[j] if tseg[j] > ti else ti
                        if full or _ph_near(i, j, t0, t, pos, vel, tloc, fpar, rmax2):
                            _ph_pair(i, j, t0, t, pos, vel, tloc, diam, fpar, ipar, ph)
                    j = nxt[j]
            ccx += 1
            if ccx == ncx:
                ccx = 0
        ccy += 1
        if ccy == ncy:
            ccy = 0


@jit_inline
def _ph_particle(i, t, tseg, pos, vel, tloc, diam, cell, head, nxt, fpar, ipar, ph):
    """Integrate every pair (i, j), j in the cell stencil of i, over its last free flight
    [max(tseg[i], tseg[j]), t]; then start i's new segment at t.  Called before any change of
    i's velocity or cell, so that every pair segment is integrated exactly once."""
    _ph_neighbours(i, t, tseg, pos, vel, tloc, diam, cell, head, nxt, fpar, ipar, ph, False)
    tseg[i] = t


@jit
def _ph_flush(t, tseg, pos, vel, tloc, diam, cell, head, nxt, fpar, ipar, ph):
    """Integrate every open pair segment up to t (end of a kernel call); each pair once."""
    for i in range(ipar[I_N]):
        _ph_neighbours(i, t, tseg, pos, vel, tloc, diam, cell, head, nxt, fpar, ipar, ph, True)
    ph[PH_TIME] += t


# ====================================================================== run loop
@jit
def _virial_profile(acc, xm, wxx, wyy, Lx):
    """Optional x-profile of the impulse virial (slab runs): ``acc`` longer than NACC holds
    2 nb extra slots, [NACC, NACC+nb) for r_x dp_x and [NACC+nb, NACC+2nb) for r_y dp_y,
    binned by the pair's midpoint x in nb equal bins of the box (Irving-Kirkwood, midpoint)."""
    nbp = (acc.shape[0] - NACC) // 2
    xm = xm - Lx * math.floor(xm / Lx)
    b = int(xm / Lx * nbp)
    if b >= nbp:
        b = nbp - 1
    acc[NACC + b] += wxx
    acc[NACC + nbp + b] += wyy


@jit
def _kin_update(acc, cnt, t):
    dt = t - acc[A_TLAST]
    acc[A_KXX] += acc[A_CXX] * dt
    acc[A_KYY] += acc[A_CYY] * dt
    acc[A_KXY] += acc[A_CXY] * dt
    acc[A_BOND] += cnt[C_NBONDS] * dt
    acc[A_TLAST] = t


@jit
def run_kernel(pos, vel, tloc, diam, mass, cell, head, nxt, prv, bpart, bstep, nb, ecount,
               heap, hpos, etime, etype, epart, estamp, rng, fpar, ipar, acc, cnt,
               max_events, t_end):
    """The event loop without the pair histogram (see :func:`run_kernel_ph`)."""
    ph = np.zeros(PH_HDR)
    return run_kernel_ph(pos, vel, tloc, diam, mass, cell, head, nxt, prv, bpart, bstep, nb, ecount,
                         heap, hpos, etime, etype, epart, estamp, rng, fpar, ipar, acc, cnt,
                         max_events, t_end, ph, np.empty(0, dtype=np.int64))


@jit
def run_kernel_ph(pos, vel, tloc, diam, mass, cell, head, nxt, prv, bpart, bstep, nb, ecount,
                  heap, hpos, etime, etype, epart, estamp, rng, fpar, ipar, acc, cnt,
                  max_events, t_end, ph, uinv):
    """Process events until ``max_events`` have been done or the next one is after ``t_end``.

    ``uinv`` (int64, length N or 0): the storage index of each user disc while the discs are
    stored in another order (:func:`permute_state`); length 0 means storage order is user
    order.  The two places where the index order itself enters (the thermostat's choice of a
    disc and the order of the kinetic sums) go through it, so a renumbered state runs the
    user's trajectory bit for bit.

    With ``ph[PH_ON] = 1`` the exact time-integrated near-contact pair histogram is
    accumulated in ``ph`` (every pair's free flight between two events of either particle,
    see :func:`_ph_pair`); it only reads the trajectory, which is the same bitwise with it
    on or off.

    Time runs from 0 (all particles synchronised at 0 on entry).  On exit the particles are
    synchronised at the final time ``tf`` (``t_end`` if reached, else the time of the last
    event) and every time is shifted by ``-tf``.  Returns the number of events processed
    (stale heap entries are not counted).
    """
    n = ipar[I_N]
    nh = n + 1
    Lx = fpar[F_LX]
    Ly = fpar[F_LY]
    ncx = ipar[I_NCX]
    ncy = ipar[I_NCY]
    nst = ipar[I_NSTEPS]
    wet = ipar[I_WET] != 0
    maxb = ipar[I_MAXB]
    ecb = fpar[F_ECB]
    dE = ecb / nst
    gam = fpar[F_GROW]
    T = fpar[F_T]
    rate = fpar[F_RATE]
    hon = ph[PH_ON] != 0.0
    tseg = np.zeros(n if hon else 0)
    hkey = np.empty(nh)
    for p in range(nh):
        hkey[p] = etime[heap[p]]

    nu = uinv.shape[0]
    kxx = 0.0
    kyy = 0.0
    kxy = 0.0
    for k in range(n):
        i = k if nu == 0 else uinv[k]
        m = mass[i]
        kxx += m * vel[i, 0] * vel[i, 0]
        kyy += m * vel[i, 1] * vel[i, 1]
        kxy += m * vel[i, 0] * vel[i, 1]
    acc[A_CXX] = kxx
    acc[A_CYY] = kyy
    acc[A_CXY] = kxy
    acc[A_TLAST] = 0.0

    nev = 0
    t = 0.0
    reached_end = False
    while nev < max_events:
        idx = heap[0]
        te = hkey[0]
        if te > t_end or te == INF:
            reached_end = True
            break
        t = te
        p1 = -1
        thermo = idx == n
        # the next event is most likely the root's earlier child's: start loading that disc's
        # data, its bond lists and its stencil's three rows of list heads (from column cx - 1;
        # a row's wrap is not followed: only a hint) while this event is processed.  Only
        # loads: the trajectory is bitwise the same; 9-14 % more events/s at N = 65536, 1-8 %
        # at 4096 (docs/performance-md.md)
        if nh > 2:
            q = heap[1] if hkey[1] <= hkey[2] else heap[2]
            if q < n:
                prefetch(pos, 2 * q)
                prefetch(vel, 2 * q)
                prefetch(tloc, q)
                prefetch(etype, q)
                prefetch(epart, q)
                prefetch(diam, q)
                if wet:
                    prefetch(nb, q)
                    prefetch(bpart, q * maxb)
                    prefetch(bstep, q * maxb)
                cq = cell[q]
                nc = ncx * ncy
                for rr in range(3):
                    hc = cq + (rr - 1) * ncx - 1
                    if hc < 0:
                        hc += nc
                    elif hc >= nc:
                        hc -= nc
                    prefetch(head, hc)
        if thermo:
            # ---------------------------------------------------- Andersen thermostat
            u = rng_uniform(rng)
            i = int((1.0 - u) * n)
            if i >= n:
                i = n - 1
            if nu != 0:
                i = uinv[i]
            dti = t - tloc[i]
            pos[i, 0] += vel[i, 0] * dti
            pos[i, 1] += vel[i, 1] * dti
            tloc[i] = t
            if hon:
                _ph_particle(i, t, tseg, pos, vel, tloc, diam, cell, head, nxt, fpar, ipar, ph)
            _kin_update(acc, cnt, t)
            m = mass[i]
            ox = vel[i, 0]
            oy = vel[i, 1]
            g1, g2 = rng_normal2(rng)
            s = math.sqrt(T / m)
            nvx = s * g1
            nvy = s * g2
            vel[i, 0] = nvx
            vel[i, 1] = nvy
            acc[A_WORK] += 0.5 * m * ((nvx * nvx + nvy * nvy) - (ox * ox + oy * oy))
            acc[A_CXX] += m * (nvx * nvx - ox * ox)
            acc[A_CYY] += m * (nvy * nvy - oy * oy)
            acc[A_CXY] += m * (nvx * nvy - ox * oy)
            ecount[i] += 1
            cnt[C_THERMO] += 1
            nev += 1
            p0 = i
        else:
            i = idx
            typ = etype[i]
            p0 = i
            if typ == EV_CELL:
                # --------------------------------------------------------- cell crossing
                dti = t - tloc[i]
                pos[i, 0] += vel[i, 0] * dti
                pos[i, 1] += vel[i, 1] * dti
                tloc[i] = t
                if hon:
                    _ph_particle(i, t, tseg, pos, vel, tloc, diam, cell, head, nxt, fpar, ipar, ph)
                c = cell[i]
                cx = c % ncx
                cy = c // ncx
                d = epart[i]
                if d == 0:
                    cx += 1
                    if cx == ncx:
                        cx = 0
                        pos[i, 0] -= Lx
                elif d == 1:
                    cx -= 1
                    if cx < 0:
                        cx = ncx - 1
                        pos[i, 0] += Lx
                elif d == 2:
                    cy += 1
                    if cy == ncy:
                        cy = 0
                        pos[i, 1] -= Ly
                else:
                    cy -= 1
                    if cy < 0:
                        cy = ncy - 1
                        pos[i, 1] += Ly
                cell_remove(i, cell, head, nxt, prv)
                cell_insert(i, cy * ncx + cx, cell, head, nxt, prv)
                cnt[C_CELL] += 1
                nev += 1
            else:
                j = epart[i]
                if typ == EV_NONE or estamp[i] != ecount[j]:
                    # ------------------------------------------------------ stale: re-predict
                    cnt[C_STALE] += 1
                else:
                    # ------------------------------------------------------------------ pair event
                    dti = t - tloc[i]
                    pos[i, 0] += vel[i, 0] * dti
                    pos[i, 1] += vel[i, 1] * dti
                    tloc[i] = t
                    dtj = t - tloc[j]
                    pos[j, 0] += vel[j, 0] * dtj
                    pos[j, 1] += vel[j, 1] * dtj
                    tloc[j] = t
                    if hon:
                        _ph_particle(i, t, tseg, pos, vel, tloc, diam, cell, head, nxt,
                                     fpar, ipar, ph)
                        _ph_particle(j, t, tseg, pos, vel, tloc, diam, cell, head, nxt,
                                     fpar, ipar, ph)
                    _kin_update(acc, cnt, t)
                    dx = min_image(pos[i, 0] - pos[j, 0], Lx)
                    dy = min_image(pos[i, 1] - pos[j, 1], Ly)
                    r = math.sqrt(dx * dx + dy * dy)
                    nx = dx / r
                    ny = dy / r
                    ovxi = vel[i, 0]
                    ovyi = vel[i, 1]
                    ovxj = vel[j, 0]
                    ovyj = vel[j, 1]
                    vr = (ovxi - ovxj) * nx + (ovyi - ovyj) * ny
                    mi = mass[i]
                    mj = mass[j]
                    mu = mi * mj / (mi + mj)
                    dvr = 0.0
                    mb = find_bond(i, j, bpart, nb)
                    if typ == EV_CORE:
                        sdot = 0.5 * (diam[i] + diam[j]) * gam
                        if vr < sdot:
                            dvr = 2.0 * (sdot - vr)
                        cnt[C_COLL] += 1
                        if wet and mb < 0:
                            if nb[i] < maxb and nb[j] < maxb:
                                bpart[i, nb[i]] = j
                                bstep[i, nb[i]] = 0
                                nb[i] += 1
                                bpart[j, nb[j]] = i
                                bstep[j, nb[j]] = 0
                                nb[j] += 1
                                cnt[C_NBONDS] += 1
                                cnt[C_FORM] += 1
                            else:
                                cnt[C_OVERFLOW] += 1
                    elif typ == EV_IN:
                        if vr < 0.0 and mb >= 0:
                            vrn = -math.sqrt(vr * vr + 2.0 * dE / mu)
                            dvr = vrn - vr
                            mj2 = find_bond(j, i, bpart, nb)
                            bstep[i, mb] -= 1
                            bstep[j, mj2] -= 1
                            cnt[C_IN] += 1
                    else:  # EV_OUT
                        if vr > 0.0 and mb >= 0:
                            if 0.5 * mu * vr * vr > dE:
                                vrn = math.sqrt(vr * vr - 2.0 * dE / mu)
                                dvr = vrn - vr
                                mj2 = find_bond(j, i, bpart, nb)
                                k = bstep[i, mb] + 1
                                if k >= nst:
                                    bond_remove_slot(i, mb, bpart, bstep, nb)
                                    bond_remove_slot(j, mj2, bpart, bstep, nb)
                                    cnt[C_NBONDS] -= 1
                                    cnt[C_RUPT] += 1
                                    acc[A_DISS] += ecb
                                else:
                                    bstep[i, mb] = k
                                    bstep[j, mj2] = k
                                    cnt[C_OUT] += 1
                            else:
                                dvr = -2.0 * vr
                                cnt[C_REFL] += 1
                    if dvr != 0.0:
                        dpx = mu * dvr * nx
                        dpy = mu * dvr * ny
                        nvxi = ovxi + dpx / mi
                        nvyi = ovyi + dpy / mi
                        nvxj = ovxj - dpx / mj
                        nvyj = ovyj - dpy / mj
                        vel[i, 0] = nvxi
                        vel[i, 1] = nvyi
                        vel[j, 0] = nvxj
                        vel[j, 1] = nvyj
                        acc[A_VXX] += dx * dpx
                        acc[A_VYY] += dy * dpy
                        acc[A_VXY] += dx * dpy
                        if acc.shape[0] > NACC:
                            _virial_profile(acc, pos[j, 0] + 0.5 * dx, dx * dpx, dy * dpy, Lx)
                        acc[A_CXX] += (mi * (nvxi * nvxi - ovxi * ovxi)
                                       + mj * (nvxj * nvxj - ovxj * ovxj))
                        acc[A_CYY] += (mi * (nvyi * nvyi - ovyi * ovyi)
                                       + mj * (nvyj * nvyj - ovyj * ovyj))
                        acc[A_CXY] += (mi * (nvxi * nvyi - ovxi * ovyi)
                                       + mj * (nvxj * nvyj - ovxj * ovyj))
                    ecount[i] += 1
                    ecount[j] += 1
                    nev += 1
                    p1 = j
        # one prediction site for every kind of event: the particle(s) whose trajectory or
        # schedule changed get their next event (the inlined prediction appears once in the loop)
        for q in range(2):
            ip = p0 if q == 0 else p1
            if ip < 0:
                break
            predict(ip, t, pos, vel, tloc, diam, cell, head, nxt, bpart, bstep, nb, ecount,
                    etime, etype, epart, estamp, fpar, ipar)
            heap_update_key(ip, etime[ip], heap, hpos, hkey, nh)
        if thermo:
            etime[n] = t - math.log(rng_uniform(rng)) / rate
            heap_update_key(n, etime[n], heap, hpos, hkey, nh)

    tf = t
    if reached_end and t_end < INF:
        tf = t_end
    _kin_update(acc, cnt, tf)
    if hon:
        _ph_flush(tf, tseg, pos, vel, tloc, diam, cell, head, nxt, fpar, ipar, ph)
    acc[A_TIME] += tf
    acc[A_TTOT] += tf
    cnt[C_EVENTS] += nev
    cnt[C_TOTAL] += nev
    # synchronise and shift the clock back to zero
    for i in range(n):
        dti = tf - tloc[i]
        pos[i, 0] += vel[i, 0] * dti
        pos[i, 1] += vel[i, 1] * dti
        tloc[i] = 0.0
    for h in range(nh):
        etime[h] -= tf
    fpar[F_LAM] += gam * tf
    return nev


# ================================================================ storage order
@jit
def _gather_rows(a, perm, tmp):
    for k in range(perm.shape[0]):
        tmp[k] = a[perm[k]]
    for k in range(perm.shape[0]):
        a[k] = tmp[k]


@jit
def _rename_links(a, perm, inv, tmp):
    """Gather a per-disc array of disc indices (-1: none) and rename its entries."""
    for k in range(perm.shape[0]):
        v = a[perm[k]]
        tmp[k] = inv[v] if v >= 0 else v
    for k in range(perm.shape[0]):
        a[k] = tmp[k]


@jit
def permute_state(perm, pos, vel, tloc, diam, mass, cell, head, nxt, prv, bpart, bstep, nb,
                  ecount, heap, hpos, etime, etype, epart, estamp, ipar):
    """Renumber the discs in place: new index ``k`` holds the disc stored at ``perm[k]``.

    Every per-disc array is gathered and every stored disc index renamed: bond partners,
    pair-event partners, the cell lists' links and heads, the heap's slots.  The heap keeps
    its shape and each cell list its order, so the renumbered state takes every event in the
    same order and every sum in the same order: nothing but the storage changes.  O(N).
    """
    n = ipar[I_N]
    inv = np.empty(n, dtype=np.int64)
    for k in range(n):
        inv[perm[k]] = k
    t2 = np.empty((n, 2))
    _gather_rows(pos, perm, t2)
    _gather_rows(vel, perm, t2)
    t1 = np.empty(n)
    _gather_rows(tloc, perm, t1)
    _gather_rows(diam, perm, t1)
    _gather_rows(mass, perm, t1)
    _gather_rows(etime[:n], perm, t1)
    ti = np.empty(n, dtype=np.int64)
    _gather_rows(cell, perm, ti)
    _gather_rows(nb, perm, ti)
    _gather_rows(ecount, perm, ti)
    _gather_rows(etype[:n], perm, ti)
    _gather_rows(estamp[:n], perm, ti)
    _gather_rows(epart[:n], perm, ti)
    _rename_links(nxt, perm, inv, ti)
    _rename_links(prv, perm, inv, ti)
    tb = np.empty(bpart.shape, dtype=np.int64)
    _gather_rows(bpart, perm, tb)
    _gather_rows(bstep, perm, tb)
    for k in range(n):
        for m in range(nb[k]):
            bpart[k, m] = inv[bpart[k, m]]
        e = etype[k]
        if (e == EV_CORE or e == EV_IN or e == EV_OUT) and epart[k] >= 0:
            epart[k] = inv[epart[k]]
    for c in range(head.shape[0]):
        if head[c] >= 0:
            head[c] = inv[head[c]]
    for q in range(n + 1):                 # slot n (the thermostat) keeps its name
        if heap[q] < n:
            heap[q] = inv[heap[q]]
    for q in range(n + 1):
        hpos[heap[q]] = q


# ================================================================ initial states
@jit
def rsa_kernel(pos, diam, Lx, Ly, rng, max_trials):
    """Random sequential insertion of discs ``diam`` (in the given order) without overlap.

    Returns the number of discs placed (stops early after ``max_trials`` failed trials for
    one disc).  Uses a cell grid at least one maximal diameter wide.
    """
    n = diam.shape[0]
    dmax = 0.0
    for i in range(n):
        if diam[i] > dmax:
            dmax = diam[i]
    ncx = max(1, int(Lx / (dmax * 1.000001)))
    ncy = max(1, int(Ly / (dmax * 1.000001)))
    wx = Lx / ncx
    wy = Ly / ncy
    head = -np.ones(ncx * ncy, dtype=np.int64)
    nxt = -np.ones(n, dtype=np.int64)
    for i in range(n):
        placed = False
        for trial in range(max_trials):
            x = rng_uniform(rng) * Lx
            y = rng_uniform(rng) * Ly
            if x >= Lx:
                x -= Lx
            if y >= Ly:
                y -= Ly
            cx = min(int(x / wx), ncx - 1)
            cy = min(int(y / wy), ncy - 1)
            sx, nxr = _neighbour_span(cx, ncx)
            sy, nyr = _neighbour_span(cy, ncy)
            ok = True
            for oy in range(nyr):
                if not ok:
                    break
                ccy = (sy + oy) % ncy
                for ox in range(nxr):
                    ccx = (sx + ox) % ncx
                    j = head[ccy * ncx + ccx]
                    while j >= 0:
                        ddx = min_image(x - pos[j, 0], Lx)
                        ddy = min_image(y - pos[j, 1], Ly)
                        sg = 0.5 * (diam[i] + diam[j])
                        if ddx * ddx + ddy * ddy < sg * sg:
                            ok = False
                            break
                        j = nxt[j]
                    if not ok:
                        break
            if ok:
                pos[i, 0] = x
                pos[i, 1] = y
                c = cy * ncx + cx
                nxt[i] = head[c]
                head[c] = i
                placed = True
                break
        if not placed:
            return i
    return n


@jit
def _fits(i, skip, dnew, lam, pos, diam, cell, head, nxt, fpar, ipar):
    """True if disc ``i`` with diameter ``dnew`` overlaps no disc except ``i``/``skip``."""
    Lx = fpar[F_LX]
    Ly = fpar[F_LY]
    ncx = ipar[I_NCX]
    ncy = ipar[I_NCY]
    c = cell[i]
    cx = c % ncx
    cy = c // ncx
    sx, nxr = _neighbour_span(cx, ncx)
    sy, nyr = _neighbour_span(cy, ncy)
    for oy in range(nyr):
        ccy = (sy + oy) % ncy
        for ox in range(nxr):
            ccx = (sx + ox) % ncx
            k = head[ccy * ncx + ccx]
            while k >= 0:
                if k != i and k != skip:
                    dx = min_image(pos[i, 0] - pos[k, 0], Lx)
                    dy = min_image(pos[i, 1] - pos[k, 1], Ly)
                    sg = 0.5 * (dnew + diam[k]) * lam
                    if dx * dx + dy * dy < sg * sg:
                        return False
                k = nxt[k]
    return True


@jit
def swap_sweep(pos, diam, mass, cell, head, nxt, fpar, ipar, rng, attempts):
    """Monte Carlo swaps of the diameters (and masses) of random pairs, accepted when they
    create no overlap at the current diameter scale.  Used during compression only (all
    particles synchronised).  Returns the number of accepted swaps."""
    n = ipar[I_N]
    lam = fpar[F_LAM]
    acc = 0
    for a in range(attempts):
        i = int((1.0 - rng_uniform(rng)) * n)
        j = int((1.0 - rng_uniform(rng)) * n)
        if i == j or diam[i] == diam[j]:
            continue
        if _fits(i, j, diam[j], lam, pos, diam, cell, head, nxt, fpar, ipar) and \
                _fits(j, i, diam[i], lam, pos, diam, cell, head, nxt, fpar, ipar):
            d = diam[i]
            diam[i] = diam[j]
            diam[j] = d
            m = mass[i]
            mass[i] = mass[j]
            mass[j] = m
            acc += 1
    return acc


@jit
def thermostat_reschedule(heap, hpos, etime, rng, fpar, ipar):
    """Draw the next thermostat kick from time 0 (after a change of the rate)."""
    n = ipar[I_N]
    if fpar[F_RATE] > 0.0:
        etime[n] = -math.log(rng_uniform(rng)) / fpar[F_RATE]
    else:
        etime[n] = INF
    nh = n + 1
    hkey = np.empty(nh)       # the run kernel's inline keys, rebuilt for this one update
    for p in range(nh):
        hkey[p] = etime[heap[p]]
    heap_update_key(n, etime[n], heap, hpos, hkey, nh)

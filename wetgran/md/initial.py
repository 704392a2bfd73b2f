"""Initial configurations of the MD engine: random insertion, lattices, compression, slabs.

* :func:`initial_positions` -- homogeneous starts: random sequential insertion (phi <= PHI_RSA),
  insertion of shrunken discs + Lubachevsky-Stillinger growth (<= PHI_LATTICE), a perturbed
  triangular lattice + growth (denser);
* :func:`ls_grow` -- Lubachevsky-Stillinger growth of the diameter scale (dry, exact, with swaps);
* :func:`maxwell` -- Maxwellian velocities at T (zero momentum, exact kinetic energy);
* :func:`morton_order` -- the spatial order of the particle indices.
"""
from __future__ import annotations

import math

import numpy as np

from . import _kernels as K
from .order import morton_key
from .state import _new_state, _seed_rng_state

#: Random insertion directly up to this packing fraction; above, insertion at this
#: fraction with shrunken discs (or a perturbed triangular lattice above PHI_LATTICE)
#: followed by Lubachevsky-Stillinger growth to the target.
PHI_RSA = 0.35
PHI_LATTICE = 0.70


class CompressionError(ValueError):
    """The requested packing fraction could not be reached for this n / box (a ValueError:
    the parameter combination is invalid)."""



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


def morton_order(pos, Lx, Ly, width):
    """Permutation sorting particles along a Z-order curve of cells ``width`` wide."""
    cx = np.clip((np.mod(pos[:, 0], Lx) / width).astype(np.int64), 0, 2**15 - 1)
    cy = np.clip((np.mod(pos[:, 1], Ly) / width).astype(np.int64), 0, 2**15 - 1)
    return np.argsort(morton_key(cx, cy), kind="stable")


def maxwell(gen, mass, T):
    n = mass.shape[0]
    v = gen.standard_normal((n, 2)) * np.sqrt(T / mass)[:, None]
    p = (mass[:, None] * v).sum(0) / mass.sum()
    v -= p
    ksum = float((mass[:, None] * v * v).sum())
    if ksum > 0:
        v *= math.sqrt(2 * n * T / ksum)
    return v

#: homogeneous starts: "auto" (lattice above PHI_LATTICE) or "random" (insertion + growth at any phi)
INITS = ("auto", "random")


def initial_positions(gen, diam, Lx, Ly, phi, init="auto"):
    """Positions of a homogeneous start and the diameter scale lam0 to grow from (1: none)."""
    n = diam.shape[0]
    if phi <= PHI_RSA:
        lam0, method = 1.0, "random insertion"
    elif phi <= PHI_LATTICE or init == "random":
        lam0, method = math.sqrt(PHI_RSA / phi), "random insertion + LS growth"
    else:
        lam0, method = None, "perturbed triangular lattice + LS growth"
    if lam0 is not None:
        return rsa(gen, diam, Lx, Ly, lam0), lam0, method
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

def rsa(gen, diam, Lx, Ly, lam0):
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

def ls_grow(pos, vel, diam, mass, box, lam0, T, gen, rate=0.02, max_events=None, swaps=10,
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



def slab_positions(gen, diam, Lx, Ly, phi_slab, phi_gas, temperature=1.0):
    """A dense, disordered slab across the box (normal x, centred at Lx/2) next to a dilute gas.

    The slab is a hard-disc fluid packing at ``phi_slab`` (<= PHI_LATTICE: random insertion +
    Lubachevsky-Stillinger growth in its own periodic w x Ly box, so it is amorphous and free to
    find its own density once the bridges act); the gas fills the rest of the box by random
    sequential insertion at the packing fraction that conserves the number of discs
    (``phi_gas`` is the target; the slab width w follows from it).  No overlaps, no bridges.
    Returns (positions (N,2), slab half-width [d]).
    """
    n = diam.shape[0]
    area_mean = float(np.mean(np.pi * diam**2 / 4.0))
    A = Lx * Ly
    phi_mean = n * area_mean / A
    if not phi_gas < phi_mean < phi_slab:
        raise ValueError(f"phi (mean packing fraction) must lie between the gas ({phi_gas}) and slab "
                         f"({phi_slab}) start values, got {phi_mean:.4g}")
    if phi_slab > PHI_LATTICE:
        raise ValueError(f"phi_slab must be <= {PHI_LATTICE} (a fluid packing), got {phi_slab}")
    n_s = int(round((n / phi_gas - A / area_mean) / (1.0 / phi_gas - 1.0 / phi_slab)))
    n_s = min(max(n_s, 16), n)
    dmax = float(diam.max())
    idx = gen.permutation(n)
    slab_idx, gas_idx = idx[:n_s], idx[n_s:]
    ds = diam[slab_idx]
    width = float(np.sum(np.pi * ds**2 / 4.0)) / (phi_slab * Ly)
    if width > Lx - 4 * dmax:
        raise ValueError(f"the slab ({width:.1f} d) does not fit the box (Lx = {Lx:.1f} d): lower phi or raise aspect")
    sp, lam0, _ = initial_positions(gen, ds, width, Ly, phi_slab)
    if lam0 < 1.0:
        ds_work = ds.copy()
        sp = ls_grow(sp, maxwell(gen, np.ones(n_s), temperature), ds_work, np.ones(n_s), (width, Ly), lam0,
                     temperature, gen)
        ds = ds_work          # growth swaps diameters among the slab's discs
        diam = diam.copy()
        diam[slab_idx] = ds
    # open the periodic packing at x = 0 / width: removing neighbours creates no overlap
    sp = np.array(sp, float)
    sp[:, 0] = np.mod(sp[:, 0], width)
    pos = np.zeros((n, 2))
    pos[slab_idx, 0] = sp[:, 0] + Lx / 2 - width / 2
    pos[slab_idx, 1] = sp[:, 1]
    # gas: random sequential insertion outside the slab (periodic in both directions)
    lo, hi = Lx / 2 + width / 2 + 0.6 * dmax, Lx / 2 - width / 2 - 0.6 * dmax + Lx
    pa = pos[slab_idx].copy()
    pd_ = ds.copy()
    gas_set = set(gas_idx.tolist())
    order = [i for i in np.argsort(-diam, kind="stable") if i in gas_set]
    for i in order:
        for _ in range(100000):
            x = gen.uniform(lo, hi) % Lx
            y = gen.uniform(0.0, Ly)
            dx = pa[:, 0] - x
            dy = pa[:, 1] - y
            dx -= Lx * np.round(dx / Lx)
            dy -= Ly * np.round(dy / Ly)
            if np.all(dx * dx + dy * dy > (0.5 * (pd_ + diam[i])) ** 2 * (1 + 1e-9)):
                break
        else:
            raise RuntimeError("gas insertion failed: the gas region is too full")
        pos[i] = (x, y)
        pa = np.vstack([pa, [x, y]])
        pd_ = np.append(pd_, diam[i])
    pos[:, 0] %= Lx
    pos[:, 1] %= Ly
    return pos, diam, width / 2

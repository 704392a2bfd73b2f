"""Phase behaviour of the equation of state: spinodal, critical point, critical line, and the
equal-area (Maxwell) binodal as an equilibrium analogue.

Paper: the spinodal dP/dphi = 0 and the critical point where also d2P/dphi2 = 0
(Fig. chpEqStGraphicSchleife and its inset), the critical point against s_crit with the
scaling s_crit = 4 (sqrt(phi_J/phi_c) - 1) (Fig. chpEqStKritPkt).

The dry merged EOS has a weak loop at phi ~ 0.71 (the hard-disc ordering transition,
theory notes 8) that persists at all T.  The wet transition is searched only above the
*ordering band* (the dry loop widened by 3 merge widths m0), where the paper places it
("confined between phi_o and phi_J").  A wet critical point is a point where the slope
dP/dphi has an interior minimum in phi that touches zero: the top of an unstable region
that closes at finite T.  Where the unstable region only leans on the band's edge (it
merges with the ordering loop) or no region exists, ``found`` is False and ``note`` says why.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

from .constants import M0, PHI_J, PHI_O, number_density
from .contact import pressure_factor_dry_derivative
from .conventions import reading
from .domain import check_s_crit
from .eos import pressure
from .limits import phi_max, phi_min
from .tolerances import BINODAL_GL_NODES, BINODAL_PTOL, CRITICAL_XTOL, QUAD_ORDER

#: Temperature range scanned for critical points [E_cb].
T_SCAN = (0.01, 3.0)
#: Highest phi used in the search (g_c ~ 1/(phi_J - phi) makes P stiff beyond) [-].
PHI_SEARCH_MAX = PHI_J - 2e-4


@lru_cache(maxsize=1)
def ordering_band(widen=3.0):
    """(phi_a, phi_b) [-]: where the dry merged EOS has dP/dphi < 0, widened by ``widen`` m0."""
    phi = np.linspace(0.65, 0.78, 1301)
    slope = pressure_factor_dry_derivative(phi)
    neg = np.nonzero(slope < 0)[0]
    if neg.size == 0:
        return (PHI_O, PHI_O)
    f = lambda x: float(pressure_factor_dry_derivative(x))
    a = brentq(f, phi[neg[0] - 1], phi[neg[0]], xtol=1e-14)
    b = brentq(f, phi[neg[-1]], phi[neg[-1] + 1], xtol=1e-14)
    return (float(a - widen * M0), float(b + widen * M0))


@dataclass(frozen=True)
class CriticalPoint:
    """Critical point of the wet EOS: T_c [E_cb], phi_c [-], P_c [E_cb/d^2] (None if not found)."""

    s_crit: float
    convention: str
    self_consistent: bool
    found: bool
    T_c: float | None
    phi_c: float | None
    P_c: float | None
    note: str = ""

    def to_dict(self):
        return asdict(self)

    @property
    def s_bar(self):
        """Mean surface separation sqrt(phi_J/phi_c) - 1 [d] (Fig. chpEqStKritPkt)."""
        return None if not self.found else float(np.sqrt(PHI_J / self.phi_c) - 1.0)


class _Model:
    """P(phi, T) at fixed s_crit/convention with finite-difference phi-derivatives."""

    def __init__(self, s_crit, convention, self_consistent, order=QUAD_ORDER):
        self.args = (float(s_crit), convention, bool(self_consistent), order)

    def p(self, phi, T):
        s, c, sc, o = self.args
        return pressure(phi, T, s, c, sc, o)

    @staticmethod
    def _h(phi):
        return 2e-4 * np.minimum(1.0, (PHI_J - np.asarray(phi)) / 0.05)

    def slope_curv(self, phi, T):
        """(dP/dphi, d2P/dphi2) by central differences (5-point), vectorised."""
        phi = np.asarray(phi, dtype=float)
        h = self._h(phi)
        st = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
        pts = phi[..., None] + h[..., None] * st
        P = self.p(pts, np.asarray(T, dtype=float)[..., None])
        d1 = (P[..., 0] - 8 * P[..., 1] + 8 * P[..., 3] - P[..., 4]) / (12 * h)
        d2 = (-P[..., 0] + 16 * P[..., 1] - 30 * P[..., 2] + 16 * P[..., 3] - P[..., 4]) / (12 * h * h)
        return d1, d2


def _window(s_crit):
    """Search interval in phi: above the ordering band, inside the domain, with room for
    the 5-point stencil (half-width 2h) at the upper end."""
    lo = max(ordering_band()[1], phi_min(s_crit) + 1e-3)
    top = min(PHI_SEARCH_MAX, phi_max(s_crit))
    return lo, top - 3.0 * float(_Model._h(top)) - 1e-9


def _scan(model, lo, hi, n_phi=200, n_T=48):
    """dP/dphi on a (T, phi) grid; phi is uniform in log(phi_J - phi) so that the narrow
    loops near jamming at small s_crit (width ~ s_crit^2) are resolved."""
    u = np.linspace(np.log(PHI_J - lo), np.log(PHI_J - hi), n_phi)
    phi = PHI_J - np.exp(u)
    T = np.geomspace(*T_SCAN, n_T)
    P = model.p(phi[None, :], T[:, None])
    d1 = np.gradient(P, phi, axis=1)
    return phi, T, d1


def _interior_minima(row):
    """Indices of interior local minima of a 1D array."""
    i = np.arange(1, row.size - 1)
    return i[(row[i] <= row[i - 1]) & (row[i] <= row[i + 1])]


def _slope_minimum(model, T, phi_guess, lo, hi, width, n=9, zoom=4.0, iters=9):
    """(min dP/dphi, argmin) near phi_guess at temperature T, by vectorised zooming search."""
    c = float(phi_guess)
    w = float(width)
    for _ in range(iters):
        x = np.clip(np.linspace(c - w, c + w, n), lo, hi)
        f = model.slope_curv(x, T)[0]
        k = int(np.argmin(f))
        c = float(x[k])
        if 0 < k < n - 1:
            w /= zoom
    return float(f[k]), c


def _newton_critical(model, phi0, t0, lo, hi, t_bounds, max_iter=40):
    """2D Newton on F = (dP/dphi, d2P/dphi2) = 0 with a finite-difference Jacobian from one
    vectorised 5 x 3 stencil per iteration.  At the critical point the Jacobian
    [[P_2, dP_1/dT], [P_3, dP_2/dT]] (P_k the k-th phi-derivative) has P_2 = 0 and is
    regular (P_3 > 0, dP_1/dT > 0), so the iteration converges quadratically from the
    scan's bracket.  Returns (phi, T) or None."""
    phi, t = float(phi0), float(t0)
    st = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
    for _ in range(max_iter):
        h = float(model._h(phi))
        dt = 1e-4 * t
        pts = phi + h * st
        P = model.p(pts[None, :], np.array([t - dt, t, t + dt])[:, None])
        d1 = (P[:, 0] - 8 * P[:, 1] + 8 * P[:, 3] - P[:, 4]) / (12 * h)
        d2 = (-P[:, 0] + 16 * P[:, 1] - 30 * P[:, 2] + 16 * P[:, 3] - P[:, 4]) / (12 * h * h)
        d3 = (P[1, 4] - 2 * P[1, 3] + 2 * P[1, 1] - P[1, 0]) / (2 * h**3)
        J = np.array([[d2[1], (d1[2] - d1[0]) / (2 * dt)], [d3, (d2[2] - d2[0]) / (2 * dt)]])
        F = np.array([d1[1], d2[1]])
        try:
            step = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            return None
        lam = 1.0  # damp steps that leave the search box
        while lam > 1e-3 and not (lo <= phi + lam * step[0] <= hi and t_bounds[0] <= t + lam * step[1] <= t_bounds[1]):
            lam *= 0.5
        phi, t = phi + lam * step[0], t + lam * step[1]
        if abs(lam * step[0]) < 1e-11 and abs(lam * step[1]) < CRITICAL_XTOL * max(1.0, t):
            return phi, t
    return None


def critical_point(s_crit=0.07, convention="literal", self_consistent=False, order=QUAD_ORDER):
    """Wet critical point (T_c, phi_c, P_c) at this s_crit, solving dP/dphi = d2P/dphi2 = 0.

    s_crit [d] in (0, 0.2]; convention 'literal' or 'per-dof'; ``self_consistent`` selects
    the appendix extension (SelfConsistentK).  Returns :class:`CriticalPoint`.
    """
    s_crit = float(check_s_crit(s_crit))
    model = _Model(s_crit, convention, self_consistent, order)
    convention = reading(convention).name
    lo, hi = _window(s_crit)
    phi, T, d1 = _scan(model, lo, hi)
    # candidates: consecutive T rows where an interior slope minimum changes sign (- below, + above)
    best = None
    for j in range(T.size - 1):
        for i in _interior_minima(d1[j]):
            if d1[j, i] >= 0:
                continue
            row = d1[j + 1]
            k0, k1 = max(i - 4, 1), min(i + 5, row.size - 1)
            mins = [k for k in range(k0, k1) if row[k] <= row[k - 1] and row[k] <= row[k + 1]]
            up_positive = (not mins) or min(row[k] for k in mins) > 0
            if up_positive and (best is None or T[j] > best[0]):
                best = (T[j], T[j + 1], i)
    cp = dict(s_crit=s_crit, convention=convention, self_consistent=bool(self_consistent))
    if best is None:
        neg_edge = bool(np.any(d1[:, 0] < 0))
        note = ("no unstable branch above the ordering band"
                + (": the unstable region only leans on the ordering loop near phi_o" if neg_edge else ""))
        return CriticalPoint(**cp, found=False, T_c=None, phi_c=None, P_c=None, note=note)
    t_lo, t_hi, i0 = best
    phi0 = phi[i0]
    width = 1.5 * (phi[min(i0 + 1, phi.size - 1)] - phi[max(i0 - 1, 0)])
    sol = _newton_critical(model, phi0, np.sqrt(t_lo * t_hi), lo, hi, (0.5 * t_lo, 2.0 * t_hi))
    if sol is not None and t_lo * 0.9 <= sol[1] <= t_hi * 1.1 and abs(sol[0] - phi0) <= 4 * width:
        phi_c, t_c = sol
    else:  # robust fallback: brentq on the slope minimum in T
        def v(t):
            return _slope_minimum(model, t, phi0, lo, hi, width, iters=6)[0]

        if not (v(t_lo) < 0 < v(t_hi)):
            return CriticalPoint(**cp, found=False, T_c=None, phi_c=None, P_c=None,
                                 note="an unstable region exists above the ordering band but does not close at a "
                                      "critical point (it merges with the ordering loop or the domain edge)")
        t_c = brentq(v, t_lo, t_hi, xtol=CRITICAL_XTOL)
        _, phi_c = _slope_minimum(model, t_c, phi0, lo, hi, width, iters=16)
    p_c = float(model.p(phi_c, t_c))
    return CriticalPoint(**cp, found=True, T_c=float(t_c), phi_c=float(phi_c), P_c=p_c,
                         note="wet critical point above the ordering band")


@dataclass(frozen=True)
class Spinodal:
    """Spinodal dP/dphi = 0 below T_c: temperature [E_cb] and the low/high-density
    branches phi_low, phi_high [-] (equal-length arrays; the critical point closes them)."""

    critical: CriticalPoint
    temperature: np.ndarray
    phi_low: np.ndarray
    phi_high: np.ndarray

    @property
    def exists(self):
        return self.critical.found and self.temperature.size > 0

    def curve(self):
        """(phi, T) of the closed spinodal dome, low branch up, high branch down."""
        phi = np.concatenate([self.phi_low, self.phi_high[::-1]])
        T = np.concatenate([self.temperature, self.temperature[::-1]])
        return phi, T


def _bisect_roots(model, T, a, b, n_iter=48):
    """Vectorised bisection of dP/dphi(phi, T) = 0 on brackets [a, b] (sign change)."""
    fa = model.slope_curv(a, T)[0]
    for _ in range(n_iter):
        m = 0.5 * (a + b)
        fm = model.slope_curv(m, T)[0]
        same = np.sign(fm) == np.sign(fa)
        a = np.where(same, m, a)
        fa = np.where(same, fm, fa)
        b = np.where(same, b, m)
    return 0.5 * (a + b)


def spinodal(s_crit=0.07, convention="literal", self_consistent=False, n_points=40, t_min=None,
             critical=None, order=QUAD_ORDER):
    """Both branches of the wet spinodal, for n_points temperatures from t_min to T_c.

    Returns :class:`Spinodal` (empty arrays where no unstable branch exists).
    """
    cp = critical or critical_point(s_crit, convention, self_consistent, order)
    empty = np.empty(0)
    if not cp.found:
        return Spinodal(cp, empty, empty, empty)
    model = _Model(cp.s_crit, convention, self_consistent, order)
    t_min = max(T_SCAN[0], 0.2 * cp.T_c) if t_min is None else float(t_min)
    # denser near T_c where the dome closes like sqrt(T_c - T)
    u = np.linspace(0.0, 1.0, n_points)
    T = cp.T_c - (cp.T_c - t_min) * (1.0 - u) ** 2
    T = T[:-1] if n_points > 1 else T
    lo, hi = _window(cp.s_crit)
    phis = np.linspace(lo, hi, 400)
    d1 = model.slope_curv(phis[None, :], T[:, None])[0]
    a_l, b_l, a_h, b_h, keep = [], [], [], [], []
    ic = np.searchsorted(phis, cp.phi_c)
    for j in range(T.size):
        row = d1[j]
        neg = np.where(row < 0)[0]
        if neg.size == 0:
            continue
        # the unstable interval containing (or nearest to) phi_c
        k = neg[np.argmin(np.abs(neg - ic))]
        i0 = k
        while i0 - 1 >= 0 and row[i0 - 1] < 0:
            i0 -= 1
        i1 = k
        while i1 + 1 < row.size and row[i1 + 1] < 0:
            i1 += 1
        if i0 == 0 or i1 == row.size - 1:
            continue
        a_l.append(phis[i0 - 1]); b_l.append(phis[i0])
        a_h.append(phis[i1]); b_h.append(phis[i1 + 1])
        keep.append(j)
    if not keep:
        return Spinodal(cp, np.array([cp.T_c]), np.array([cp.phi_c]), np.array([cp.phi_c]))
    Tk = T[keep]
    low = _bisect_roots(model, Tk, np.array(a_l), np.array(b_l))
    high = _bisect_roots(model, Tk, np.array(a_h), np.array(b_h))
    return Spinodal(cp, np.append(Tk, cp.T_c), np.append(low, cp.phi_c), np.append(high, cp.phi_c))


def critical_line(s_crit_values, convention="literal", self_consistent=False, order=QUAD_ORDER):
    """Critical points for each s_crit [d]; returns a list of :class:`CriticalPoint`."""
    return [critical_point(s, convention, self_consistent, order) for s in np.atleast_1d(s_crit_values)]


def s_bar_scaling(phi_c):
    """The paper's scaling line: s_crit = 4 (sqrt(phi_J/phi_c) - 1) [d] (Fig. chpEqStKritPkt)."""
    return 4.0 * (np.sqrt(PHI_J / np.asarray(phi_c)) - 1.0)


#: What the Maxwell construction is (and is not): printed by the CLI and stored in Binodal.label.
BINODAL_LABEL = ("equilibrium analogue: equal-area (Maxwell) construction on P(v), v = 1/n; the system is driven "
                 "(no free energy, no detailed balance), so this is not a thermodynamic prediction of coexistence")


@dataclass(frozen=True)
class Binodal:
    """Equal-area (Maxwell) construction on the isotherms P(v), v = 1/n [d^2] -- the
    *equilibrium analogue* of a binodal.  The paper's system is driven (energy is fed by
    the thermostat and lost in bridge rupture), so there is no free energy and this is not a
    thermodynamic prediction; it is the curve an equilibrium fluid with the same EOS
    (FinalPressureExpression) would have, for comparison with simulated coexistence.

    Arrays of equal length, ordered by temperature, ending at the critical point:
    temperature [E_cb], phi_gas and phi_dense [-] (the coexisting packing fractions),
    pressure [E_cb/d^2] (P_coex), spinodal_low / spinodal_high [-] (the spinodal at the same T).
    ``found`` is False (empty arrays) where the reading has no wet loop; ``note`` says why,
    or where the curve was cut (e.g. the gas end leaves the theory's domain).
    """

    critical: CriticalPoint
    temperature: np.ndarray
    phi_gas: np.ndarray
    phi_dense: np.ndarray
    pressure: np.ndarray
    spinodal_low: np.ndarray
    spinodal_high: np.ndarray
    found: bool
    note: str
    label: str = BINODAL_LABEL

    @property
    def v_gas(self):
        """Area per particle 1/n of the gas end [d^2]."""
        return 1.0 / number_density(self.phi_gas)

    @property
    def v_dense(self):
        """Area per particle 1/n of the dense end [d^2]."""
        return 1.0 / number_density(self.phi_dense)

    def curve(self):
        """(phi, T) of the closed coexistence dome, gas branch up, dense branch down."""
        phi = np.concatenate([self.phi_gas, self.phi_dense[::-1]])
        T = np.concatenate([self.temperature, self.temperature[::-1]])
        return phi, T

    def to_dict(self):
        return {"s_crit": self.critical.s_crit, "convention": self.critical.convention,
                "self_consistent": self.critical.self_consistent, "found": self.found, "note": self.note,
                "label": self.label, "T_c": self.critical.T_c, "phi_c": self.critical.phi_c, "P_c": self.critical.P_c,
                "temperature": self.temperature.tolist(), "phi_gas": self.phi_gas.tolist(),
                "phi_dense": self.phi_dense.tolist(), "pressure": self.pressure.tolist()}


def _gl_integral(f, a, b, n):
    """int_a^b f(x) dx by n-node Gauss-Legendre (f vectorised)."""
    x, w = np.polynomial.legendre.leggauss(n)
    h = 0.5 * (b - a)
    return float(h * np.dot(w, f(0.5 * (a + b) + h * x)))


def _equal_area_residual(model, T, p_star, phi_g, phi_d, cuts, n):
    """int_{v_d}^{v_g} (P - p_star) dv = int_{phi_g}^{phi_d} (P(phi) - p_star) pi/(4 phi^2) dphi
    [E_cb], split at ``cuts`` (the spinodal points) so that every piece is smooth."""
    f = lambda x: (model.p(x, T) - p_star) / (number_density(x) * x)  # dv/dphi = -1/(n phi)
    knots = [phi_g] + [c for c in sorted(cuts) if phi_g < c < phi_d] + [phi_d]
    return sum(_gl_integral(f, a, b, n) for a, b in zip(knots[:-1], knots[1:]))


def _branch_root(model, T, p_star, a, b):
    """phi in [a, b] with P(phi, T) = p_star (P monotone on [a, b]), or None if not bracketed."""
    fa = float(model.p(a, T)) - p_star
    fb = float(model.p(b, T)) - p_star
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if fa * fb > 0:
        return None
    return brentq(lambda x: float(model.p(x, T)) - p_star, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps)


def _gas_bracket(model, T, phi_s1, lo):
    """[a, phi_s1]: the stable low-density branch below the spinodal point phi_s1, from the
    domain edge ``lo`` up; if P is not monotone there (the dry ordering loop near phi_o, or
    the literal reading's cluster-gas region next to phi_min), the branch starts above the
    highest point of negative slope below phi_s1."""
    grid = np.linspace(lo, phi_s1, 2001)
    slope = np.diff(model.p(grid, T))[:-2]  # the last steps reach the spinodal's flat top
    neg = np.nonzero(slope < 0)[0]
    return (lo if neg.size == 0 else float(grid[neg[-1] + 1])), bool(neg.size)


def binodal(s_crit=0.07, convention="per-dof", self_consistent=False, n_points=40, t_min=None, critical=None,
            order=QUAD_ORDER):
    """Equal-area (Maxwell) construction on P(v), v = 1/n, below the wet critical point -- the
    equilibrium analogue of the binodal (the system is driven; see :class:`Binodal`).

    For each temperature T [E_cb] from ``t_min`` (default: the lowest T of the critical-point
    scan, T_SCAN[0] = 0.01) up to T_c (spaced densely near T_c), solves
    P(phi_gas) = P(phi_dense) = P_coex and int_{v_dense}^{v_gas} (P - P_coex) dv = 0 with P the
    pressure of FinalPressureExpression at this s_crit [d] and convention ('literal' or
    'per-dof').  The construction is made on the wet loop that closes at the critical point
    (above the dry hard-disc ordering band, theory notes 8); the ordering loop near phi_o is
    never taken for it.  Temperatures whose gas end would leave the domain (phi < phi_min) are
    dropped (``note`` says so).  n_points >= 2.  Returns :class:`Binodal`.
    """
    if not (isinstance(n_points, (int, np.integer)) and n_points >= 2):
        raise ValueError(f"n_points must be an integer >= 2, got {n_points!r}")
    if t_min is not None and not (np.isfinite(t_min) and t_min > 0):
        raise ValueError(f"t_min must be > 0 [E_cb] (and below T_c), got {t_min!r}")
    cp = critical or critical_point(s_crit, convention, self_consistent, order)
    empty = np.empty(0)
    if not cp.found:
        return Binodal(cp, empty, empty, empty, empty, empty, empty, False,
                       f"no van der Waals loop at s_crit = {cp.s_crit:g} ({cp.convention}): {cp.note}; "
                       "no Maxwell construction (the dry ordering loop near phi_o is not the wet transition)")
    t_min = T_SCAN[0] if t_min is None else float(t_min)
    if t_min >= cp.T_c:
        raise ValueError(f"t_min must be below T_c = {cp.T_c:.6g} [E_cb], got {t_min!r}")
    sp = spinodal(cp.s_crit, convention, self_consistent, n_points=n_points, t_min=t_min, critical=cp, order=order)
    model = _Model(cp.s_crit, convention, self_consistent, order)
    dom_lo = phi_min(cp.s_crit) + 1e-6
    _, hi = _window(cp.s_crit)
    n_gl = BINODAL_GL_NODES
    rows, notes = [], []
    for T, s1, s2 in zip(sp.temperature[:-1], sp.phi_low[:-1], sp.phi_high[:-1]):
        T, s1, s2 = float(T), float(s1), float(s2)
        p_max, p_min = float(model.p(s1, T)), float(model.p(s2, T))
        g_lo, ordering = _gas_bracket(model, T, s1, dom_lo)

        def roots(p_star):
            pg = _branch_root(model, T, p_star, g_lo, s1)
            pd = _branch_root(model, T, p_star, s2, hi)
            return pg, pd

        def resid(p_star):
            pg, pd = roots(p_star)
            if pg is None or pd is None:
                return None
            return _equal_area_residual(model, T, p_star, pg, pd, (s1, s2), n_gl)

        # the residual falls monotonically with p_star (d/dp* = -(v_g - v_d) < 0)
        a = max(p_min, float(model.p(g_lo, T)))
        ra, rb = resid(a), resid(p_max)
        if ra is None or rb is None or ra < 0 or rb > 0:
            notes.append(f"T = {T:.4g}: no equal-area pressure with the gas end inside the domain"
                         + (" (gas branch bounded by a negative-slope region)" if ordering else ""))
            continue
        p_co = brentq(lambda p: resid(p), a, p_max, xtol=BINODAL_PTOL, rtol=4 * np.finfo(float).eps)
        pg, pd = roots(p_co)
        rows.append((T, pg, pd, p_co, s1, s2))
    if not rows:
        return Binodal(cp, empty, empty, empty, empty, empty, empty, False,
                       "a wet loop exists but no equal-area construction fits the domain; " + "; ".join(notes))
    arr = np.array(rows + [(cp.T_c, cp.phi_c, cp.phi_c, cp.P_c, cp.phi_c, cp.phi_c)])
    note = "equal-area construction on the wet loop, closing at the critical point"
    if notes:
        note += f"; {len(notes)} temperature(s) dropped: " + "; ".join(notes)
    return Binodal(cp, *(arr[:, k].copy() for k in range(6)), True, note)

"""Gas-liquid coexistence of the driven wet discs: slab runs and their profiles.

A dense disordered slab spanning an elongated periodic box (normal along x, aspect Lx/Ly in
[2, 6]) is started in contact with a dilute gas (:func:`slab_simulation`) and run under the Andersen
thermostat; :func:`measure` then samples, in the frame of the slab's centre of mass,

* the packing-fraction profile phi(x) (blocks -> standard errors); a two-interface tanh fit
  phi(x) = pg + (pd - pg)/2 [tanh((x - c + h)/xi) - tanh((x - c - h)/xi)] of each block gives
  the plateaus phi_gas = pg and phi_dense = pd (mean and standard error over blocks) and the
  interface width xi; ``separated`` when pd - pg exceeds
  :data:`wetgran.tolerances.SLAB_CONTRAST_MIN` (0.15) and 5 errors and both the slab
  (h) and the gas (Lx/2 - h) are wider than two interface widths;
* the kinetic temperature of each phase (T_x = m<v_x^2>, T_sum = <m v.v>): the dense phase
  dissipates more, so the two need not be equal; the state's T is the gas's;
* the normal (P_xx) and tangential (P_yy) pressure from the exact virial of the whole box:
  in a planar slab in mechanical balance P_xx is uniform and equals the normal pressure;
  P_yy is the tangential pressure averaged over the box;
* the hexatic order of the dense phase, |psi_6| (freud), and its mobility (lateral diffusion).

Results live in :class:`CoexistenceResult` (computed once, then read as attributes; plotting
is elsewhere).  Units: d = 1, E_cb = 1, m = 1.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..stats import sem
from ..tolerances import SLAB_CONTRAST_MIN
from .initial import maxwell, morton_order, slab_positions
from .state import _check_int, _check_range
from .analysis import SlabProfile, SubboxDensity, fit_tanh_profile

#: the aspect ratios Lx/Ly a coexistence box may have [-]
ASPECT_RANGE = (2.0, 6.0)
#: the start: disordered fluid slab and gas packing fractions [-] (the run relaxes both)
PHI_SLAB_START = 0.70
PHI_GAS_START = 0.03
#: mean packing fraction of the box [-] (inside the coexistence region at low T)
PHI_MEAN_DEFAULT = 0.4
#: heuristic classes of the dense phase by its global hexatic order |Psi_6|
PSI6_LIQUID_MAX = 0.3
PSI6_CRYSTAL_MIN = 0.7
#: a dense phase whose lateral diffusion coefficient is below this [d^2/time] is called arrested:
#: over a 300-time-unit measurement its discs move less than sqrt(2 D t) = 0.8 d
DENSE_MOBILE_MIN = 1e-3


def classify_dense(psi6: float, diffusion: float, separated: bool = True) -> str:
    """The dense phase in words: "wet liquid", "hexatic-like" or "crystal-like" by its global
    |Psi_6| (< PSI6_LIQUID_MAX, in between, >= PSI6_CRYSTAL_MIN), prefixed "arrested " when its
    lateral diffusion is below DENSE_MOBILE_MIN; "none" without a dense phase."""
    if not separated or not math.isfinite(psi6):
        return "none"
    phase = ("wet liquid" if psi6 < PSI6_LIQUID_MAX else
             "crystal-like" if psi6 >= PSI6_CRYSTAL_MIN else "hexatic-like")
    if math.isfinite(diffusion) and diffusion < DENSE_MOBILE_MIN:
        phase = "arrested " + phase
    return phase


@dataclass
class CoexistenceResult:
    """Measured coexistence state; NaN where a quantity is undefined (e.g. not separated)."""

    separated: bool
    phi_gas: float
    phi_gas_err: float
    phi_dense: float
    phi_dense_err: float
    phi_gas_drift: float            # second half minus first half of the measurement (steadiness)
    phi_dense_drift: float
    temperature_gas: float          # T_x = m<v_x^2> of the gas [E_cb]
    temperature_gas_err: float
    temperature_gas_sum: float      # T_sum = <m v.v> of the gas [E_cb]
    temperature_dense: float
    temperature_dense_err: float
    temperature_dense_sum: float
    temperature: float              # T_x of the whole box [E_cb]
    pressure_normal: float          # P_xx [E_cb/d^2]
    pressure_normal_err: float
    pressure_tangential: float      # P_yy, box average [E_cb/d^2]
    pressure_tangential_err: float
    psi6_dense: float               # |<psi_6>| over the dense plateau (global hexatic order)
    psi6_dense_local: float         # <|psi_6,j|> over the dense plateau
    dense_phase: str                # classify_dense: "wet liquid", "hexatic-like", "crystal-like" (each
                                    # maybe "arrested ..."), or "none"
    dense_diffusion: float          # lateral (y) diffusion coefficient of dense-phase discs [d^2/time]
    interface_width: float          # tanh width xi of the fitted profile [d]
    slab_half_width: float          # [d]
    bridges_per_particle: float
    n: int
    aspect: float
    box: list
    s_crit: float
    temperature_target: float
    thermostat_rate: float
    bridge: str
    n_steps: int
    seed: int
    time_measured: float
    time_equilibrate: float
    blocks: int
    events: int
    wall_s: float
    profile_x: list = field(repr=False, default_factory=list)
    profile_phi: list = field(repr=False, default_factory=list)
    profile_phi_err: list = field(repr=False, default_factory=list)
    profile_tx: list = field(repr=False, default_factory=list)
    pressure_normal_gas: float = float("nan")     # local P_xx averaged over the gas plateau
    pressure_normal_gas_err: float = float("nan")
    pressure_normal_dense: float = float("nan")   # ... and over the dense plateau
    pressure_normal_dense_err: float = float("nan")
    pressure_tangential_gas: float = float("nan")
    pressure_tangential_dense: float = float("nan")
    profile_pxx: list = field(repr=False, default_factory=list)
    profile_pyy: list = field(repr=False, default_factory=list)
    #: integral of the thermostat force density -rate rho u from the far gas to the slab centre
    #: [E_cb/d^2]: the P_xx jump a net outward (evaporating) or inward (condensing) flow supports
    thermostat_drag: float = float("nan")
    profile_momentum: list = field(repr=False, default_factory=list)

    def to_dict(self, profile: bool = False) -> dict:
        d = asdict(self)
        if not profile:
            for k in ("profile_x", "profile_phi", "profile_phi_err", "profile_tx", "profile_pxx", "profile_pyy",
                      "profile_momentum"):
                d.pop(k)
        return d


def check_aspect(aspect) -> float:
    lo, hi = ASPECT_RANGE
    return _check_range("aspect", aspect, lo, hi, False, False, f"[{lo:g}, {hi:g}]")


def slab_simulation(n: int = 4096, temperature: float = 0.1, s_crit: float = 0.07, aspect: float = 4.0,
                    phi: float = PHI_MEAN_DEFAULT, seed: int = 0, *, bridge: str | None = None,
                    n_steps: int | None = None, delta: float = 0.06, thermostat_rate: float = 1.0,
                    phi_slab: float = PHI_SLAB_START, phi_gas: float = PHI_GAS_START):
    """A :class:`~wetgran.md.Simulation` started from a disordered dense slab in contact with a gas.

    Parameters
    ----------
    n : int
        Number of discs (>= 256).
    temperature : float
        Thermostat target T_x = m<v_x^2> [E_cb], > 0.
    s_crit : float
        Rupture separation [d] in (0, 0.2].
    aspect : float
        Box aspect ratio Lx/Ly in [2, 6] (the slab normal is x).
    phi : float
        Mean packing fraction of the box [-], between the start values of gas and slab.
    bridge, n_steps :
        Bridge model (default the paper's constant force, converged staircase).
    """
    from .simulation import Simulation

    n = _check_int("n", n, 256)
    temperature = _check_range("temperature", temperature, 0.0, None, True, False, "(0, inf)")
    s_crit = _check_range("s_crit", s_crit, 0.0, 0.2, True, False, "(0, 0.2]")
    aspect = check_aspect(aspect)
    phi = _check_range("phi", phi, phi_gas, phi_slab, True, True, f"({phi_gas:g}, {phi_slab:g})")
    delta = _check_range("delta", delta, 0.0, 0.2, False, True, "[0, 0.2)")
    seed = _check_int("seed", seed, 0)
    thermostat_rate = _check_range("thermostat_rate", thermostat_rate, 0.0, None, True, False, "(0, inf)")
    gen = np.random.default_rng(seed)
    diam = gen.permutation(1.0 + delta * ((np.arange(n) + 0.5) / n - 0.5))
    mass = np.ones(n)
    area = float(np.sum(np.pi * diam**2 / 4.0)) / phi
    Ly = math.sqrt(area / aspect)
    Lx = aspect * Ly
    pos, diam, _ = slab_positions(gen, diam, Lx, Ly, phi_slab, phi_gas, temperature=1.0)
    vel = maxwell(gen, mass, temperature)
    order = morton_order(pos, Lx, Ly, float(diam.max()))
    sim = Simulation.from_arrays(pos[order], vel[order], diam[order], (Lx, Ly), masses=mass[order],
                                 s_crit=s_crit, n_steps=n_steps, bridge=bridge, temperature=temperature,
                                 thermostat_rate=thermostat_rate, free_cooling=False,
                                 seed=int(gen.integers(0, 2**31)))
    sim._st.meta[2] = delta
    sim._st.meta[8] = seed
    sim.init_method = f"fluid slab (phi {phi_slab:g}) + gas (phi ~{phi_gas:g}), aspect {aspect:g}"
    return sim


def _mean(x):
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(np.mean(x)) if x.size else float("nan")


def measure(sim, time: float = 200.0, equilibrate: float | None = None, blocks: int = 8,
            dt_sample: float = 1.0, bin_width: float = 1.0, psi6_every: int = 5,
            progress=None) -> CoexistenceResult:
    """Run a slab simulation and measure its coexistence state (see the module docstring).

    Parameters
    ----------
    time : float
        Measured simulated time [time units], split into ``blocks`` blocks.
    equilibrate : float
        Simulated time run first [time units] (default time/4).
    dt_sample : float
        Time between profile samples [time units].
    bin_width : float
        Width of the profile bins [d] (rounded to divide Lx).
    progress : callable(fraction) or None
    """
    import time as _time

    time = _check_range("time", time, 0.0, None, True, False, "(0, inf)")
    equilibrate = time / 4 if equilibrate is None else _check_range("equilibrate", equilibrate, 0.0, None,
                                                                    False, False, "[0, inf)")
    blocks = _check_int("blocks", blocks, 2)
    t0 = _time.perf_counter()
    st = sim._st
    n = sim.n
    Lx, Ly = sim.box
    sp = SlabProfile(bin_width)
    nb = sp.bins_for(Lx)
    bin_area = Ly * Lx / nb
    events = 0
    if equilibrate > 0:
        events += sim.run(time=equilibrate)
    from . import _kernels as K
    base_acc = st.acc
    st.acc = np.concatenate([base_acc[:K.NACC], np.zeros(2 * nb)])   # + virial x-profile slots
    shift_w = Lx / nb
    vxx_b, vyy_b, mom_b = [], [], []
    per_block = time / blocks
    samples = max(2, int(round(per_block / dt_sample)))
    dt = per_block / samples
    prof_b, kx_b, ky_b, cnt_b, pxx_b, pyy_b, k_b, psi_b, psil_b, dif_b = [], [], [], [], [], [], [], [], [], []
    t_b = []         # per-block T_x of the whole box
    done = 0
    for b in range(blocks):
        sim.reset_measurements()
        kx = np.zeros(nb)
        ky = np.zeros(nb)
        cnt = np.zeros(nb)
        psi_c = np.zeros(nb, complex)
        psi_a = np.zeros(nb)
        psi_n = np.zeros(nb)
        disp = np.zeros((n, 2))
        vxx = np.zeros(nb)
        vyy = np.zeros(nb)
        mom = np.zeros(nb)
        prev = None
        start_bins = None
        for k in range(samples):
            events += sim.advance(dt)
            p = st.pos
            sp.compute(sim, reset=(k == 0))
            c, ib = sp.centre, sp.bin_index
            # virial of this interval (lab-frame bins), moved into the slab frame
            sh = int(round((c - Lx / 2) / shift_w))
            vxx += np.roll(st.acc[K.NACC:K.NACC + nb], -sh)
            vyy += np.roll(st.acc[K.NACC + nb:], -sh)
            st.acc[K.NACC:] = 0.0
            v = st.vel
            kx += np.bincount(ib, weights=st.mass * v[:, 0] ** 2, minlength=nb)
            mom += np.bincount(ib, weights=st.mass * v[:, 0], minlength=nb)
            ky += np.bincount(ib, weights=st.mass * v[:, 1] ** 2, minlength=nb)
            cnt += np.bincount(ib, minlength=nb)
            if prev is not None:
                d = p - prev
                d[:, 0] -= Lx * np.round(d[:, 0] / Lx)
                d[:, 1] -= Ly * np.round(d[:, 1] / Ly)
                disp += d
            else:
                start_bins = ib.copy()
            prev = p.copy()
            if psi6_every and k % psi6_every == 0:
                psi = _psi6(p, Lx, Ly)
                if psi is not None:
                    psi_c += np.bincount(ib, weights=psi.real, minlength=nb) + 1j * np.bincount(ib, weights=psi.imag, minlength=nb)
                    psi_a += np.bincount(ib, weights=np.abs(psi), minlength=nb)
                    psi_n += np.bincount(ib, minlength=nb)
            done += 1
            if progress is not None:
                progress(done / (blocks * samples))
        o = sim.observables()
        mom_b.append(mom / (samples * bin_area))
        vxx_b.append(vxx / per_block)
        vyy_b.append(vyy / per_block)
        prof_b.append(sp.area / (samples * bin_area))
        kx_b.append(kx)
        ky_b.append(ky)
        cnt_b.append(cnt)
        pxx_b.append(o["pressure_tensor"][0][0])
        pyy_b.append(o["pressure_tensor"][1][1])
        k_b.append(o["bridges_per_particle"])
        psi_b.append((psi_c, psi_n))
        psil_b.append((psi_a, psi_n))
        dif_b.append((start_bins, disp, samples * dt))
        t_b.append(o["temperature"])
    st.acc = np.concatenate([st.acc[:K.NACC], base_acc[K.NACC:]])
    xc = sp.x
    prof_b = np.array(prof_b)
    mean_prof = prof_b.mean(0)
    sym = 0.5 * (mean_prof + mean_prof[::-1])   # the slab is centred: symmetrise about Lx/2
    fit = fit_tanh_profile(xc, sym, Lx)
    sep = False
    pg = pd_ = xi = h = float("nan")
    pg_e = pd_e = drift_g = drift_d = float("nan")
    dense_m = gas_m = np.zeros(nb, bool)
    if fit is not None:
        pgf, pdf, h, xi, cfit = (float(v) for v in fit)
        # per-block fits (started from the mean profile's) give the plateau values and their errors
        fb = [fit_tanh_profile(xc, 0.5 * (pb + pb[::-1]), Lx, p0=fit) for pb in prof_b]
        fb = np.array([f for f in fb if f is not None])
        if len(fb) >= 2:
            pg, pg_e, pd_, pd_e = _mean(fb[:, 0]), sem(fb[:, 0]), _mean(fb[:, 1]), sem(fb[:, 1])
            # steadiness: change of the plateaus over the measurement (last half minus first half of the blocks)
            hb = len(fb) // 2
            drift_g = float(fb[hb:, 0].mean() - fb[:hb, 0].mean())
            drift_d = float(fb[hb:, 1].mean() - fb[:hb, 1].mean())
        else:
            pg, pd_ = pgf, pdf
        r = np.abs(xc - cfit)
        dense_m = r < max(h - 2 * xi, 0.5 * h)
        gas_m = r > min(h + 2 * xi, 0.5 * (h + Lx / 2))
        gas_room = Lx / 2 - h
        contrast = pd_ - pg
        sep = bool(np.isfinite(pd_e) and contrast > max(SLAB_CONTRAST_MIN, 5 * math.hypot(pd_e, pg_e))
                   and xi < h / 2 and xi < gas_room / 2)
    kx_b, ky_b, cnt_b = np.array(kx_b), np.array(ky_b), np.array(cnt_b)

    def phase_T(m):
        if not m.any():
            return float("nan"), float("nan"), float("nan")
        c = cnt_b[:, m].sum(1)
        tx = kx_b[:, m].sum(1) / np.maximum(c, 1)
        ts = (kx_b[:, m] + ky_b[:, m]).sum(1) / np.maximum(c, 1)
        return _mean(tx), sem(tx), _mean(ts)

    tg, tg_e, tg_s = phase_T(gas_m)
    td, td_e, td_s = phase_T(dense_m)
    psi6 = psi6l = float("nan")
    if dense_m.any():
        num = sum(abs(c[dense_m].sum()) for c, _ in psi_b)
        den = sum(nn[dense_m].sum() for _, nn in psi_b)
        psi6 = float(num / den) if den > 0 else float("nan")
        num = sum(a[dense_m].sum() for a, _ in psil_b)
        psi6l = float(num / den) if den > 0 else float("nan")
    diff = float("nan")
    if dense_m.any():
        ds = []
        for sb, disp, tt in dif_b:
            sel = dense_m[sb]
            if sel.sum() > 10:
                dy = disp[sel, 1] - disp[sel, 1].mean()
                ds.append(float(np.mean(dy**2)) / (2 * tt))
        diff = _mean(ds)
    tx_prof = (kx_b.sum(0) / np.maximum(cnt_b.sum(0), 1))
    # local pressure tensor: kinetic (sampled sum m v v per bin) + virial (per unit time), per area
    pxx_prof_b = (kx_b / samples + np.array(vxx_b)) / bin_area
    pyy_prof_b = (ky_b / samples + np.array(vyy_b)) / bin_area

    def region(pb, m):
        if not m.any():
            return float("nan"), float("nan")
        v = pb[:, m].mean(1)
        return _mean(v), sem(v)

    # thermostat drag: the Andersen kicks exert -rate * (momentum density) on the mean flow; its
    # integral from the far gas (x = 0 or Lx) to the slab centre is the jump of P_xx it supports
    rate_pp = sim.thermostat_rate
    mom_mean = np.array(mom_b).mean(0)
    half = xc < Lx / 2
    dxb = Lx / nb
    drag = 0.5 * (-rate_pp * np.sum(mom_mean[half]) * dxb + rate_pp * np.sum(mom_mean[~half]) * dxb)
    pn_g, pn_g_e = region(pxx_prof_b, gas_m)
    pn_d, pn_d_e = region(pxx_prof_b, dense_m)
    pt_g, _ = region(pyy_prof_b, gas_m)
    pt_d, _ = region(pyy_prof_b, dense_m)
    o = sim.observables()
    return CoexistenceResult(
        separated=sep, phi_gas=pg, phi_gas_err=pg_e, phi_dense=pd_, phi_dense_err=pd_e,
        phi_gas_drift=drift_g, phi_dense_drift=drift_d,
        temperature_gas=tg, temperature_gas_err=tg_e, temperature_gas_sum=tg_s,
        temperature_dense=td, temperature_dense_err=td_e, temperature_dense_sum=td_s,
        temperature=_mean(t_b),
        pressure_normal=_mean(pxx_b), pressure_normal_err=sem(pxx_b),
        pressure_tangential=_mean(pyy_b), pressure_tangential_err=sem(pyy_b),
        psi6_dense=psi6, psi6_dense_local=psi6l, dense_phase=classify_dense(psi6, diff, sep), dense_diffusion=diff,
        interface_width=float(xi), slab_half_width=float(h), bridges_per_particle=_mean(k_b),
        n=n, aspect=float(Lx / Ly), box=[Lx, Ly], s_crit=sim.s_crit, temperature_target=sim.temperature_target,
        thermostat_rate=sim.thermostat_rate, bridge=sim.bridge, n_steps=sim.n_steps, seed=int(st.meta[8]),
        time_measured=float(time), time_equilibrate=float(equilibrate), blocks=blocks, events=int(events),
        wall_s=_time.perf_counter() - t0,
        profile_x=xc.tolist(), profile_phi=mean_prof.tolist(),
        profile_phi_err=(prof_b.std(0, ddof=1) / math.sqrt(blocks)).tolist(), profile_tx=tx_prof.tolist(),
        pressure_normal_gas=pn_g, pressure_normal_gas_err=pn_g_e, pressure_normal_dense=pn_d,
        pressure_normal_dense_err=pn_d_e, pressure_tangential_gas=pt_g, pressure_tangential_dense=pt_d,
        profile_pxx=pxx_prof_b.mean(0).tolist(), profile_pyy=pyy_prof_b.mean(0).tolist(),
        thermostat_drag=float(drag), profile_momentum=mom_mean.tolist())


def _psi6(pos, Lx, Ly):
    """Per-disc hexatic order psi_6,j (6 nearest neighbours), :mod:`wetgran.md.hexatic`."""
    from .hexatic import particle_psi6
    return particle_psi6(pos, Lx, Ly)


@dataclass
class SubboxResult:
    """Sub-box density statistics of a homogeneous-start run (Binder's block-density method).

    For each sub-box side ``size`` [d] (the box cut into (L/size)^2 squares), the packing
    fractions of all sub-boxes of all samples give m = phi_sub - <phi_sub> and the cumulant
    U = 1 - <m^4> / (3 <m^2>^2): 0 for Gaussian (one-phase) fluctuations, 2/3 for two sharp
    phases; the curves U(T) of two sizes cross near T_c.  Errors: standard error over blocks.
    """

    sizes: list
    cumulant: list
    cumulant_err: list
    m2: list
    temperature: float
    temperature_err: float
    temperature_sum: float
    phi: float
    n: int
    bridge: str
    n_steps: int
    time_measured: float
    events: int


def subbox_cumulants(sim, divisions=(4, 8), time: float = 200.0, equilibrate: float = 50.0, blocks: int = 5,
                     dt_sample: float = 1.0) -> SubboxResult:
    """Binder cumulants of the sub-box packing fraction for a square box cut into
    ``divisions`` x ``divisions`` sub-boxes (each entry one sub-box size); see :class:`SubboxResult`."""
    divisions = [int(_check_int("divisions", d, 2)) for d in divisions]
    time = _check_range("time", time, 0.0, None, True, False, "(0, inf)")
    blocks = _check_int("blocks", blocks, 2)
    Lx, Ly = sim.box
    events = sim.run(time=equilibrate) if equilibrate > 0 else 0
    per = time / blocks
    samples = max(2, int(round(per / dt_sample)))
    U_b = {d: [] for d in divisions}
    m2_b = {d: [] for d in divisions}
    T_b = []
    Ts_b = []
    sub = SubboxDensity(divisions)
    for _ in range(blocks):
        sim.reset_measurements()
        for k in range(samples):
            events += sim.advance(per / samples)
            sub.compute(sim, reset=(k == 0))
        o = sim.observables()
        T_b.append(o["temperature"])
        Ts_b.append(o["temperature_sum"])
        for d, u, m2 in zip(divisions, sub.cumulant, sub.m2):
            U_b[d].append(u)
            m2_b[d].append(m2)
    return SubboxResult(
        sizes=[Lx / d for d in divisions], cumulant=[_mean(U_b[d]) for d in divisions],
        cumulant_err=[sem(U_b[d]) for d in divisions], m2=[_mean(m2_b[d]) for d in divisions],
        temperature=_mean(T_b), temperature_err=sem(T_b), temperature_sum=_mean(Ts_b), phi=sim.phi, n=sim.n,
        bridge=sim.bridge, n_steps=sim.n_steps, time_measured=float(time), events=int(events))


#: mechanical balance of a slab: |P_xx(dense) - P_xx(gas)| below this many combined errors ...
BALANCE_SIGMA = 3.0
#: ... plus this absolute tolerance [E_cb/d^2]
BALANCE_ABS = 0.005


def balance(r: CoexistenceResult) -> float:
    """P_xx(dense plateau) - P_xx(gas plateau) [E_cb/d^2]: zero in a steady slab (momentum balance)."""
    return r.pressure_normal_dense - r.pressure_normal_gas


def is_balanced(r: CoexistenceResult) -> bool:
    """A separated slab whose normal pressure is uniform within errors (or no slab at all)."""
    if not r.separated:
        return True
    err = math.hypot(r.pressure_normal_dense_err, r.pressure_normal_gas_err)
    return bool(abs(balance(r)) <= BALANCE_SIGMA * err + BALANCE_ABS)


def equilibrate_balanced(sim, min_time: float = 100.0, max_time: float = 600.0, chunk: float = 100.0,
                         log=None) -> tuple[float, bool, list]:
    """Run a slab until its normal pressure is uniform (:func:`is_balanced`) on two consecutive
    chunks, at least ``min_time`` and at most ``max_time`` time units.  The dense phase of the
    driven wet discs is viscous: a slab started away from its steady density expands or
    contracts for hundreds of time units, and its P_xx stays above the gas's until it stops.
    Returns (time run, balanced, history of (time, phi_dense, phi_gas, P_xx dense - gas))."""
    t0 = sim.time
    hist = []
    ok_prev = False
    chunk = min(chunk, max_time)
    if min_time > chunk:
        sim.run(time=min_time - chunk)
    while True:
        r = measure(sim, time=chunk, equilibrate=0.0, blocks=4, psi6_every=0)
        ok = is_balanced(r)
        hist.append((sim.time - t0, r.phi_dense, r.phi_gas, balance(r)))
        if log is not None:
            log(hist[-1])
        if (ok and ok_prev) or sim.time - t0 >= max_time - 1e-9:
            return sim.time - t0, bool(ok and ok_prev), hist
        ok_prev = ok

"""Study 5: driven isotherms P(phi) at s_crit = 0.07 against the theory (both conventions).

Constant-force bridges (the paper's model, staircase n_steps = MD_N_STEPS = 16, converged by study
0), Andersen thermostat (rate 1 per particle per unit time), N = 512, polydispersity 0.06, two
seeds, 15 time units of equilibration and 30 measured in 10 blocks (the square-well runs of the
first validation are in results/s5_*_square_well.csv, a different model); thermostat targets T = 0.06, 0.12, 0.25 (= temperature_sum 0.12, 0.24, 0.5 against
the per-dof T_c = 0.2570).  The theory is evaluated at each run's *measured* temperature:
literal at T = m<v_x^2> (= MD ``temperature``), per-dof at T = <m v.v> (= ``temperature_sum``).
Columns of results/s5_isotherms.csv: T_target, phi; T_sim, T_sim_err; P_sim, P_sim_err;
K_sim, K_sim_err; P_literal, P_perdof (theory at the measured T), P_dry (n T_sim (1 + 2 phi g_c));
K_literal; dev_literal_sigma, dev_perdof_sigma ((P_sim - P_theory)/P_sim_err);
Z_dry_md (the MD's own dry P/(nT) at this phi, from results/s1_dry_eos.csv, log-linear
interpolation; NaN where not covered); wet/dry ratios that take the dry contact-value error
out of the comparison: R_sim = P_sim/(n T_sim Z_dry_md), R_sim_err, R_literal =
P_literal/P_dry, R_perdof = P_perdof/P_dry (P_dry = theory dry pressure at T_sim, i.e. the
true kinetic temperature); largest_cluster_fraction, n_clusters (bridge network at the end, seed mean); phi_local_std
(coarse-grained packing spread, 4 d cells; seed mean) and phi_local_std_dry (the same for
the dry fluid of study 1, interpolated: the homogeneous reference); P_xy_abs (seed mean of the
window's |shear stress| off-diagonal P_xy: a fluid's is noise, a solid's a static
stress); psi6 (global hexatic order at the end, where the rows carry it); age, window, K_net,
stationary (validation.common.run_length); runs, events, run_wall_s.
results/s5_checks.csv (same columns plus n, thermostat_rate): the dependence on thermostat
rate and system size at phi = 0.8, T_target = 0.12 and phi = 0.5, T_target = 0.25, and the
falling branch at N = 1024 (phi = 0.75, 0.83 at T_target = 0.12; 0.75, 0.8 at 0.4, rate 5).
"""
import numpy as np
import pandas as pd

import wetgran as wg
from wetgran.tolerances import MD_N_STEPS

from . import common

NAME = "s5_isotherms"
TASK = "md"
T_TARGET = [0.06, 0.12, 0.25]
PHI = [0.88, 0.87, 0.86, 0.85, 0.83, 0.8, 0.75, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1]
MEASURE_TIME = 30.0
EQUILIBRATE_TIME = 15.0


def _pt(n, phi, t, seed, rate=1.0, tm=MEASURE_TIME, init="auto"):
    p = dict(n=n, phi=phi, temperature=t, s_crit=0.07, seed=seed, dry=False, delta=0.06, thermostat_rate=rate,
             free_cooling=False, bridge="constant-force", n_steps=MD_N_STEPS, mass_scaling=False,
             measure_time=tm, equilibrate_time=tm / 2, blocks=10)
    if init != "auto":
        p["init"] = init
    return p


def points(size="full"):
    if size == "tiny":
        return [_pt(64, 0.8, 0.12, 0, tm=1.0)]
    return [_pt(512, p, t, s) for p in PHI for t in T_TARGET for s in (0, 1)]


def check_points(size="full"):
    if size == "tiny":
        return [_pt(64, 0.8, 0.12, 0, rate=3.0, tm=1.0)]
    pts = []
    for phi, t in ((0.8, 0.12), (0.5, 0.25)):
        for n, rate in ((512, 0.3), (512, 3.0), (256, 1.0), (1024, 1.0)):
            pts += [_pt(n, phi, t, s, rate) for s in (0, 1)]
    # the falling branch (dP/dphi < 0) at N = 1024: both ends, cold (rate 1) and hot (rate 5)
    for phi in (0.75, 0.83):
        pts += [_pt(1024, phi, 0.12, s, 1.0) for s in (0, 1)]
    for phi in (0.75, 0.8):
        pts += [_pt(1024, phi, 0.4, 0, 5.0)]
    return pts


def _dry_md(phi, col="Z_sim", log=True):
    p = common.RESULTS / "s1_dry_eos.csv"
    if not p.exists():
        return np.full(np.shape(phi), np.nan)
    d = pd.read_csv(p).sort_values("phi")
    if col not in d:
        return np.full(np.shape(phi), np.nan)
    y = np.log(d[col]) if log else d[col]
    z = np.interp(phi, d["phi"], y, left=np.nan, right=np.nan)
    return np.exp(z) if log else z


def _theory(t):
    phi = t["phi"].to_numpy()
    T = t["T_sim"].to_numpy()
    lit = wg.state(phi, wg.reading("literal").theory_temperature(T), 0.07, "literal")
    per = wg.state(phi, wg.reading("per-dof").theory_temperature(T), 0.07, "per-dof")
    t["P_literal"] = np.asarray(lit.pressure, float)
    t["P_perdof"] = np.asarray(per.pressure, float)
    t["P_dry"] = np.asarray(wg.pressure_dry(phi, T), float)
    t["K_literal"] = np.asarray(lit.K, float)
    t["dev_literal_sigma"] = (t["P_sim"] - t["P_literal"]) / t["P_sim_err"]
    t["dev_perdof_sigma"] = (t["P_sim"] - t["P_perdof"]) / t["P_sim_err"]
    t["Z_dry_md"] = _dry_md(phi)
    pdry_md = wg.number_density(phi) * T * t["Z_dry_md"]
    t["R_sim"] = t["P_sim"] / pdry_md
    t["R_sim_err"] = t["P_sim_err"] / pdry_md
    t["R_literal"] = t["P_literal"] / t["P_dry"]
    t["R_perdof"] = t["P_perdof"] / t["P_dry"]
    t["phi_local_std_dry"] = _dry_md(phi, "phi_local_std", log=False)
    return t


def analyze(raw: pd.DataFrame, by=("temperature", "phi")) -> pd.DataFrame:
    raw = raw.copy()
    raw["events_total"] = common.events_total(raw)
    t = common.group(raw, list(by), ["measured_temperature", "pressure", "bridges_per_particle"])
    t = t.rename(columns={"temperature": "T_target", "measured_temperature": "T_sim",
                          "measured_temperature_err": "T_sim_err", "pressure": "P_sim", "pressure_err": "P_sim_err",
                          "bridges_per_particle": "K_sim", "bridges_per_particle_err": "K_sim_err"})
    raw["abs_pressure_xy"] = raw["pressure_xy"].abs()   # static shear stress of either sign
    ecols = ["largest_cluster_fraction", "n_clusters", "phi_local_std", "abs_pressure_xy"] + \
        (["psi6"] if "psi6" in raw else [])
    extra = raw.groupby(list(by))[ecols].mean().reset_index().rename(columns={"abs_pressure_xy": "P_xy_abs"})
    if "psi6" not in extra:
        extra["psi6"] = float("nan")
    extra = extra.rename(columns={"temperature": "T_target"})
    t = t.merge(extra, on=[c if c != "temperature" else "T_target" for c in by])
    t = _theory(t)
    lead = [c if c != "temperature" else "T_target" for c in by]
    t["T_sum"] = 2 * t["T_sim"]
    cols = lead + ["bridge", "n_steps", "T_sim", "T_sim_err", "T_sum", "P_sim", "P_sim_err", "K_sim", "K_sim_err", "P_literal", "P_perdof", "P_dry",
                   "K_literal", "dev_literal_sigma", "dev_perdof_sigma", "Z_dry_md", "R_sim", "R_sim_err", "R_literal",
                   "R_perdof", "largest_cluster_fraction", "n_clusters",
                   "phi_local_std", "phi_local_std_dry", "P_xy_abs", "psi6", "age", "window", "K_net", "stationary",
                   "runs", "events", "run_wall_s"]
    return t[cols]


def hot_points(size="full"):
    if size == "tiny":
        return [_pt(64, 0.8, 0.5, 0, rate=5.0, tm=1.0)]
    pts = [_pt(512, p, t, 0, rate=5.0) for p in (0.88, 0.87, 0.86, 0.85, 0.83, 0.8, 0.75, 0.7, 0.6) for t in (0.4, 0.7)]
    # up to which T the falling branch between phi 0.75 and 0.80 goes on (it is there at target 0.7,
    # not at 1.0): around its end with a second seed, and target 0.85 between them
    near = (0.7, 0.75, 0.8, 0.83)
    pts += [_pt(512, p, t, 0, rate=5.0) for p in near for t in (1.0, 1.6)]
    pts += [_pt(512, p, t, 1, rate=5.0) for p in near for t in (0.7, 1.0)]
    return pts + [_pt(512, p, 0.85, s, rate=5.0) for p in near for s in (0, 1)]


class Hot:
    """Hotter isotherms (thermostat targets 0.4, 0.7 at rate 5, one seed; and 0.7, 0.85, 1.0, 1.6
    around the end of the falling branch at phi 0.70-0.83, two seeds except at 1.6): where the MD
    loop ends."""

    NAME = "s5_hot"
    TASK = "md"
    points = staticmethod(hot_points)
    analyze = staticmethod(analyze)


def branch_points(size="full"):
    if size == "tiny":
        return [_pt(64, 0.8, 0.4, 0, rate=5.0, tm=1.0)]
    return [_pt(1024, p, t, s, 5.0) for p in (0.83, 0.8, 0.75, 0.7) for t in (0.25, 0.4, 0.55) for s in (0, 1)]


class Branch:
    """The falling branch at N = 1024, two seeds, rate 5: up to which temperature dP/dphi < 0."""

    NAME = "s5_branch"
    TASK = "md"
    points = staticmethod(branch_points)
    analyze = staticmethod(analyze)


def size_points(size="full"):
    if size == "tiny":
        return [_pt(64, 0.8, 0.7, 0, rate=5.0, tm=1.0)]
    return ([_pt(2048, p, t, s, rate=5.0) for p in (0.75, 0.8) for t in (0.7, 0.85) for s in (0, 1)]
            + [_pt(8192, p, 0.7, s, rate=5.0) for p in (0.75, 0.8) for s in (0, 1)])


class Size:
    """The end of the falling branch (study 5h, N = 512) at N = 2048: targets 0.7 (falling at
    N = 512) and 0.85 (rising there), phi 0.75 and 0.80, two seeds, rate 5; and at N = 8192 at
    target 0.7 (same phi and seeds)."""

    NAME = "s5_size"
    TASK = "md"
    points = staticmethod(size_points)

    @staticmethod
    def analyze(raw):
        return analyze(raw, by=("temperature", "phi", "n"))


class Checks:
    """The thermostat-rate / system-size check as a study of its own (results/s5_checks.csv)."""

    NAME = "s5_checks"
    TASK = "md"
    points = staticmethod(check_points)

    @staticmethod
    def analyze(raw):
        return analyze(raw, by=("phi", "temperature", "n", "thermostat_rate"))


def init_points(size="full"):
    if size == "tiny":
        return [_pt(64, 0.8, 0.12, 0, tm=1.0, init="random")]
    return [_pt(512, p, t, s, init="random") for p in (0.75, 0.8, 0.85) for t in (0.12, 0.25) for s in (0, 1)]


class Init:
    """Dense states (phi >= 0.72) started from random insertion + compression instead of a
    lattice (issue: does the isotherm depend on the start?); compare with results/s5_isotherms.csv."""

    NAME = "s5_init"
    TASK = "md"
    points = staticmethod(init_points)
    analyze = staticmethod(analyze)

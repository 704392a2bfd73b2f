"""The critical-point analysis of the coexistence runs (validation/critical_md.py).

References: synthetic binodals built from the exact power law with known T_c, beta and a
linear rectilinear diameter (the fit must give them back), and two synthetic cumulant lines
with a known crossing.
"""
import numpy as np
import pandas as pd
import pytest

from validation.critical_md import BETA_ISING, binder_crossing, fit_diameter, fit_order_parameter


@pytest.mark.parametrize("beta", [BETA_ISING, 0.32])
def test_order_parameter_fit_recovers_t_c(beta):
    Tc, B = 1.7, 0.9
    T = np.array([0.8, 1.0, 1.2, 1.4, 1.55, 1.62])
    dphi = B * (Tc - T) ** beta
    err = np.full(T.size, 1e-4)
    fixed = fit_order_parameter(T, dphi, err, beta=beta)
    assert fixed["T_c"] == pytest.approx(Tc, rel=1e-5)
    free = fit_order_parameter(T, dphi, err, beta=None)
    assert free["T_c"] == pytest.approx(Tc, rel=1e-3) and free["beta"] == pytest.approx(beta, rel=1e-2)
    # a wrong exponent does not fit: chi2 per dof far above 1
    other = fit_order_parameter(T, dphi, err, beta=0.5 if beta < 0.3 else BETA_ISING)
    assert other["chi2_dof"] > 10


def test_rectilinear_diameter_at_t_c():
    T = np.array([0.5, 1.0, 1.5])
    diam = 0.35 + 0.02 * (2.0 - T)
    phi_c, err = fit_diameter(T, diam, np.full(3, 1e-3), 2.0, 0.0)
    assert phi_c == pytest.approx(0.35, abs=1e-9) and err > 0


def test_binder_crossing_of_two_lines():
    T = np.array([1.0, 1.5, 2.0, 2.5])
    rows = []
    for t in T:
        rows.append({"temperature": t, "measured_temperature": t, "U_4": 0.6 - 0.2 * (t - 1.8),
                     "U_8": 0.6 - 0.5 * (t - 1.8), "U_4_err": 0.01, "U_8_err": 0.01})
    tc, err, _ = binder_crossing(pd.DataFrame(rows), 4, 8)
    assert tc == pytest.approx(1.8, abs=1e-9) and err > 0
    none, _, _ = binder_crossing(pd.DataFrame(rows[:1] + rows[1:2]), 4, 8)
    assert none is None


def test_two_state_solve_is_exact():
    from validation.critical_md import two_state_tc
    Tc, B, beta = 0.3, 0.8, 0.125
    T = np.array([0.2, 0.28])
    dphi = B * (Tc - T) ** beta
    diam = 0.33 + 0.5 * (Tc - T)
    tc, pc = two_state_tc(T, dphi, diam, beta)
    assert tc == pytest.approx(Tc, rel=1e-10) and pc == pytest.approx(0.33, abs=1e-10)


def test_target_to_gas_interpolates_and_extrapolates_linearly():
    """Exact for a linear (T_target, T_x) relation: T_x = 0.8 T_target + 0.01."""
    from validation.critical_md import target_to_gas
    c = pd.DataFrame({"T_target": [0.3, 0.2, 0.45], "T_x": [0.25, 0.17, 0.37]})
    for t in (0.1, 0.25, 0.33, 0.6):
        assert target_to_gas(t, c) == pytest.approx(0.8 * t + 0.01, abs=1e-12)


def test_binder_methods_use_the_largest_box_and_each_pair_of_sizes():
    """Synthetic cumulants crossing at target 0.40 (pair 4/8) and 0.42 (pair 8/16) at N = 4096; rows
    of a smaller box with no crossing must be ignored; T_c maps through T_x = 0.8 T_target + 0.01."""
    from validation.critical_md import binder_methods
    rows = []
    for t in (0.3, 0.35, 0.45, 0.5):
        rows.append({"temperature": t, "measured_temperature": 0.7 * t, "n": 4096, "phi": 0.33,
                     "U_4": 0.5 - 2.0 * (t - 0.4), "U_8": 0.5 - 1.0 * (t - 0.4),
                     "U_16": 0.5 - 1.0 * (t - 0.4) + 2.0 * (t - 0.42),
                     "U_4_err": 0.01, "U_8_err": 0.01, "U_16_err": 0.01})
        rows.append({"temperature": t, "measured_temperature": 0.7 * t, "n": 1024, "phi": 0.33,
                     "U_4": 0.1, "U_8": 0.3, "U_4_err": 0.01, "U_8_err": 0.01})
    coex = pd.DataFrame({"T_target": [0.2, 0.5], "T_x": [0.17, 0.41]})
    m = binder_methods(pd.DataFrame(rows), coex, 2.0)
    assert [e["method"] for e in m] == ["Binder cumulant crossing (sub-boxes L/4 and L/8)",
                                        "Binder cumulant crossing (sub-boxes L/8 and L/16)"]
    assert all(e["n"] == 4096 for e in m)
    assert m[0]["T_c_target"] == pytest.approx(0.4, abs=1e-9)
    assert m[0]["T_c"] == pytest.approx(0.8 * 0.4 + 0.01, abs=1e-9) and m[0]["T_c_sum"] == pytest.approx(2 * m[0]["T_c"])
    # U_8 - U_16 = -2 (t - 0.42) crosses zero at t = 0.42
    assert m[1]["T_c_target"] == pytest.approx(0.42, abs=1e-9)


def _coex_csv(folder, rows):
    cols = ["s_crit", "T_target", "T_x", "T_x_err", "T_sum", "phi_gas", "phi_gas_err", "phi_dense", "phi_dense_err",
            "dense_diffusion", "separated", "balanced", "n", "bridge", "n_steps", "thermostat_rate"]
    pd.DataFrame([dict(zip(cols, r)) for r in rows]).to_csv(folder / "coexistence.csv", index=False)


def test_reached_needs_balanced_states_and_a_fit_that_describes_them(tmp_path):
    """Synthetic binodal from the exact law (T_c = 0.3, beta = 1/8, diameter 0.35): three balanced mobile
    states give T_c back and count as reached; marking one unbalanced leaves an exactly determined
    two-state solve, which does not."""
    from validation.critical_md import analyze
    Tc, B = 0.3, 0.8

    def row(T, bal="1/1", sep="1/1"):
        w = B * (Tc - T) ** BETA_ISING if T < Tc else 0.0
        return [0.07, T + 0.05, T, 1e-4, 2 * T, 0.35 - w / 2, 1e-4, 0.35 + w / 2, 1e-4, 0.01, sep, bal, 1024,
                "constant-force", 16, 1.0]

    rows = [row(0.2), row(0.25), row(0.28), row(0.32, sep="0/1")]
    _coex_csv(tmp_path, rows)
    out = analyze(tmp_path, binder=False)
    fit = out["methods"][0]
    assert fit["T_c"] == pytest.approx(Tc, abs=1e-4) and fit["acceptable"] and out["reached"]
    rows[2] = row(0.28, bal="0/1")
    _coex_csv(tmp_path, rows)
    out = analyze(tmp_path, binder=False)
    assert out["excluded_unbalanced_T_x"] == [0.28]
    assert out["methods"][0]["points"] == 2 and not out["reached"]
    assert out["bracket_T_x"] == [0.28, 0.32]


def test_a_crossing_within_the_errors_is_not_a_crossing():
    """Two one-phase cumulants near zero whose difference changes sign by less than BINDER_SIGMA errors."""
    from validation.critical_md import BINDER_SIGMA
    rows = [{"temperature": t, "measured_temperature": t, "U_4": u4, "U_8": u8, "U_4_err": 0.05, "U_8_err": 0.05}
            for t, u4, u8 in ((0.38, -0.02, 0.13), (0.45, 0.01, -0.04))]
    tc, _, _ = binder_crossing(pd.DataFrame(rows), 4, 8)
    assert tc is None and BINDER_SIGMA >= 1

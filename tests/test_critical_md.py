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


_COLS = ["run", "n", "aspect", "phi_mean", "T_target", "start", "seed", "thermostat_rate", "bridge", "n_steps",
         "s_crit", "age", "separated", "stationary", "room", "gas_room", "binodal_point", "T_x", "T_x_err", "T_sum",
         "phi_gas", "phi_gas_err", "phi_dense", "phi_dense_err", "dense_diffusion", "dense_phase"]


def _row(T, start="slab", seed=0, n=2048, stationary=True, room=True, Tc=0.3, B=0.8, mobile=0.01):
    """A verdict row of a synthetic binodal: the exact law dphi = B (T_c - T)^(1/8), diameter 0.35,
    gas T_sum = 2 T_x; above T_c one phase at the mean packing fraction 0.35."""
    sep = T < Tc
    w = B * (Tc - T) ** BETA_ISING if sep else 0.0
    return dict(zip(_COLS, [f"N{n}_T{T}_{start}_s{seed}", n, 6.0, 0.35, T + 0.05, start, seed, 1.0,
                            "constant-force", 16, 0.07, 2000.0, sep, stationary, room, 4.0,
                            bool(sep and stationary and room), T, 1e-4, 2 * T if sep else float("nan"),
                            0.35 - w / 2, 1e-4, 0.35 + w / 2, 1e-4, mobile, "wet liquid" if sep else "none"]))


def _write(folder, rows):
    pd.DataFrame(rows, columns=_COLS).to_csv(folder / "coexistence.csv", index=False)


def test_bound_and_fit_from_stationary_slabs_with_room(tmp_path):
    """Four stationary binodal points of the exact law (T_c = 0.3) and a slab dissolved at 0.32: the
    beta = 1/8 fit gives T_c back in T_x and 2 T_c in T_sum; the bound is [0.29, 0.32] and the top is
    reached; an ageing run and a run without room are listed, not used."""
    from validation.critical_md import analyze
    rows = [_row(t) for t in (0.2, 0.24, 0.27, 0.29)] + [_row(0.32)]
    rows += [_row(0.295, stationary=False), _row(0.296, room=False)]
    _write(tmp_path, rows)
    out = analyze(tmp_path, binder=False)
    (s,) = out["sizes"]
    fixed, free = s["methods"]
    assert fixed["T_c"] == pytest.approx(0.3, abs=1e-4) and fixed["T_c_sum"] == pytest.approx(0.6, abs=2e-4)
    assert fixed["phi_c"] == pytest.approx(0.35, abs=1e-4) and fixed["acceptable"]
    assert free["beta"] == pytest.approx(BETA_ISING, rel=0.05)
    assert s["bracket_T_x"] == [0.29, 0.32] and out["reached"] and out["bracket_T_x"] == [0.29, 0.32]
    # T_sum: the gas's 2 T_x at the lower end, the isotropic one-phase box's 2 T_x at the upper end;
    # the control parameter: the rows' targets (T_x + 0.05 in _row)
    assert out["bracket_T_sum"] == pytest.approx([0.58, 0.64])
    assert out["bracket_T_target"] == pytest.approx([0.34, 0.37])
    assert sorted(r["T_x"] for r in s["not_used"]) == [0.295, 0.296]


def test_no_stationary_run_gives_no_bound_and_a_homogeneous_start_is_no_upper_end(tmp_path):
    """Every separated slab still ageing, a homogeneous start that stays one phase: no bound at all;
    the slab and the homogeneous start at one target are reported side by side, disagreeing."""
    from validation.critical_md import analyze
    rows = [_row(t, stationary=False) for t in (0.2, 0.25)] + [_row(0.25, start="mixed", Tc=0.2)]
    _write(tmp_path, rows)
    out = analyze(tmp_path, binder=False)
    assert out["bracket_T_x"] == [None, None] and not out["reached"] and "no stationary run" in out["bound"]
    (pair,) = out["both_sides"]
    assert pair["T_target"] == pytest.approx(0.30) and not pair["agree"]
    assert all("note" in m for m in out["sizes"][0]["methods"])      # 0 points: no fit


def test_lower_end_is_the_hottest_size_and_the_upper_end_the_largest_box(tmp_path):
    """A small box dissolves its slab below the large box's binodal point: the overall lower end is
    the large box's point, the upper end the large box's own (none here)."""
    from validation.critical_md import analyze
    rows = [_row(0.2, n=2048), _row(0.26, n=2048, Tc=0.25), _row(0.27, n=4096)]
    _write(tmp_path, rows)
    out = analyze(tmp_path, binder=False)
    assert out["bracket_T_x"] == [0.27, None]
    assert [s["bracket_T_x"] for s in out["sizes"]] == [[0.2, 0.26], [0.27, None]]


def test_paper_comparison_in_both_temperatures():
    """0.273(5) against a bound [0.25, 0.30] in T_x (inside) and [0.50, open] in T_sum (below it)."""
    from validation.critical_md import paper_comparison
    p = paper_comparison([0.25, 0.30], [0.50, None])
    assert p["as_T_x"].startswith("inside") and p["as_T_sum"].startswith("below")
    assert paper_comparison([0.2, 0.26], [None, None])["as_T_x"].startswith("above")


def test_a_crossing_within_the_errors_is_not_a_crossing():
    """Two one-phase cumulants near zero whose difference changes sign by less than BINDER_SIGMA errors."""
    from validation.critical_md import BINDER_SIGMA
    rows = [{"temperature": t, "measured_temperature": t, "U_4": u4, "U_8": u8, "U_4_err": 0.05, "U_8_err": 0.05}
            for t, u4, u8 in ((0.38, -0.02, 0.13), (0.45, 0.01, -0.04))]
    tc, _, _ = binder_crossing(pd.DataFrame(rows), 4, 8)
    assert tc is None and BINDER_SIGMA >= 1


def test_a_binder_crossing_below_a_separated_slab_is_flagged_and_not_an_estimate(tmp_path):
    """Cumulants crossing at target 0.40 map (T_x = T_target - 0.05 for these rows) to gas T_x 0.35,
    below a slab separated at gas T_x 0.37 (still ageing): flagged outside, never acceptable."""
    from validation.critical_md import analyze
    _write(tmp_path, [_row(0.2), _row(0.37, stationary=False, Tc=0.5)])
    rows = [{"status": "ok", "s_crit": 0.07, "temperature": t, "measured_temperature": 0.7 * t, "n": 4096,
             "phi": 0.33, "U_4": 0.5 - 2.0 * (t - 0.4), "U_8": 0.5 - 1.0 * (t - 0.4), "U_4_err": 0.01, "U_8_err": 0.01}
            for t in (0.3, 0.35, 0.45, 0.5)]
    pd.DataFrame(rows).to_csv(tmp_path / "binder.csv", index=False)
    (m,) = [m for m in analyze(tmp_path)["methods"] if m["method"].startswith("Binder")]
    assert m["T_c"] == pytest.approx(0.35, abs=1e-9)
    assert m["inside_bracket"] is False and m["below_separated_T_x"] == pytest.approx(0.37) and not m["acceptable"]


def test_both_sides_compares_the_dense_density_reached_from_above_and_below(tmp_path):
    """A slab started denser and one started looser than the liquid at one target: both separated
    and stationary, so they agree on the verdict; their dense densities agree only when within
    BOTH_SIDES_SIGMA combined errors (errors 1e-4 in _row: 0.0002 apart agrees, 0.01 does not)."""
    from validation.critical_md import analyze
    base = _row(0.25)
    near = dict(_row(0.25, start="loose"), phi_dense=base["phi_dense"] + 2e-4)
    far = dict(_row(0.2, start="loose"), phi_dense=_row(0.2)["phi_dense"] - 0.01)
    _write(tmp_path, [base, near, _row(0.2), far])
    out = analyze(tmp_path, binder=False)
    by_t = {p["T_target"]: p for p in out["both_sides"]}
    assert by_t[0.30]["agree"] and by_t[0.30]["dense_agree"] is True
    assert by_t[0.25]["agree"] and by_t[0.25]["dense_agree"] is False
    assert [len(by_t[0.30][k]) for k in ("slab", "loose", "mixed")] == [1, 1, 0]

"""Simulation on the main views (app/wgdash/mdresults.py, simlayer.py), without a browser,
from the synthetic tables of ``test_ui_support.write_synthetic_results`` (the reference
values are the rows written there)."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest
import wetgran as wg

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "app"))

from test_ui_support import write_synthetic_results  # noqa: E402
from wgdash import mdresults as mr  # noqa: E402


@pytest.fixture
def results(tmp_path):
    return write_synthetic_results(tmp_path / "results")


def test_only_constant_force_rows_are_read(results):
    rows = mr.read_rows("s5_isotherms.csv", results)
    assert len(rows) == 4 and all(r["bridge"] == "constant-force" for r in rows)
    assert len(mr.read_rows("s4_k_vs_t.csv", results)) == 2          # the unlabelled row is left out
    assert mr.read_rows("absent.csv", results) == []


def test_old_square_well_tables_without_bridge_column_are_left_out(tmp_path):
    (tmp_path / "s5_isotherms.csv").write_text("T_target,phi,T_sim,P_sim\n0.1,0.5,0.1,0.3\n")
    assert mr.read_rows("s5_isotherms.csv", tmp_path) == []
    assert mr.isotherm(0.07, 0.1, "literal", tmp_path) == ([], None, False)


def test_missing_columns_and_bad_cells_are_tolerated(tmp_path):
    (tmp_path / "s5_isotherms.csv").write_text("T_target,phi,T_sim,P_sim,bridge\n"
                                               "0.1,0.5,0.1,nan,constant-force\n0.1,abc,0.1,0.3,constant-force\n"
                                               "0.1,0.6,0.1,0.4,constant-force\n")
    rows, T, matched = mr.isotherm(0.07, 0.1, "literal", tmp_path)
    assert [r["phi"] for r in rows] == [0.6] and rows[0]["P_err"] == 0.0 and rows[0]["N"] == "512"
    (tmp_path / "critical_point_md.json").write_text("{not json")
    assert mr.critical_points(0.07, "literal", tmp_path) == []


def test_isotherm_matches_the_selected_T_or_takes_the_nearest(results):
    rows, T, matched = mr.isotherm(0.07, 0.15, "literal", results)
    assert matched and T == pytest.approx((0.148 + 0.149) / 2) and [r["phi"] for r in rows] == [0.5, 0.8]
    rows, T, matched = mr.isotherm(0.07, 0.2, "literal", results)
    assert not matched and T == pytest.approx(0.1485)               # nearer than 0.2905
    rows, T, matched = mr.isotherm(0.07, 0.58, "per-dof", results)   # per-dof: theory T = 2 m<v_x^2>
    assert matched and T == pytest.approx(2 * 0.2905)
    assert mr.isotherm(0.1, 0.15, "literal", results)[0] == []       # the tables are at s_crit = 0.07


def test_temperature_points_at_the_selected_phi(results):
    pts = mr.temperature_points(0.75, 0.07, "literal", results)
    assert [p["T"] for p in pts] == [0.099, 0.198] and [p["K"] for p in pts] == [4.5, 3.9]
    pts = mr.temperature_points(0.8, 0.07, "per-dof", results)
    assert [p["T"] for p in pts] == pytest.approx([0.298, 0.582])
    assert [p["ratio"] for p in pts] == [0.28, 0.33]


def test_binodal_and_critical_point(results):
    b = mr.binodal(0.07, "per-dof", results)
    assert sorted((r["branch"], r["T"]) for r in b) == [("dense", 0.2), ("dense", 0.24), ("gas", 0.2), ("gas", 0.24)]
    assert {r["N"] for r in b} == {"4096"} and {r["seeds"] for r in b} == {"4"}
    c = mr.critical_points(0.07, "literal", results)
    assert len(c) == 1 and c[0]["T"] == 0.13 and c[0]["phi"] == 0.5
    assert mr.critical_points(0.07, "per-dof", results)[0]["T"] == pytest.approx(0.26)
    assert mr.critical_points(0.1, "literal", results) == []
    assert c[0]["method"].endswith("top of the binodal reached")


def test_an_unreached_top_is_labelled_an_estimate_with_its_bracket(results):
    """critical_point_md.json with reached = false: each method's point says so, with the bracket
    in the selected reading's T (per-dof: twice the file's m<v_x^2>)."""
    (results / "critical_point_md.json").write_text(
        '{"s_crit": 0.07, "bridge": "constant-force", "n_steps": 16, "reached": false, "bracket_T_x": [0.28, 0.356], '
        '"methods": [{"method": "two-state solve", "T_c": 0.282, "T_c_err": 0.003, "phi_c": 0.32, "phi_c_err": 0.004}]}')
    c = mr.critical_points(0.07, "literal", results)
    assert c[0]["method"] == "two-state solve; top not reached: 0.280 < T_c < 0.356" and c[0]["reached"] is False
    assert mr.critical_points(0.07, "per-dof", results)[0]["method"].endswith("0.560 < T_c < 0.712")
    (results / "critical_point_md.json").write_text(
        '{"s_crit": 0.07, "bridge": "constant-force", "reached": false, "bracket_T_x": [0.262, null], '
        '"methods": [{"method": "m", "T_c": 0.265, "phi_c": 0.3}]}')
    assert mr.critical_points(0.07, "literal", results)[0]["method"] == "m; top not reached: T_c > 0.262"


def test_the_switch_shows_and_hides_the_shipped_points(results, monkeypatch):
    monkeypatch.setenv(mr.RESULTS_ENV, str(results))
    from wgdash import create_app

    app = create_app()
    d = app.dash
    d.phi_w.value = 0.8
    d.T_w.value = 0.15
    d.conv_w.value = "literal"
    src = d.simlayer.sources
    assert src["md_iso"].data["x"] == [0.5, 0.8]
    assert src["md_iso"].data["y_lo"] == pytest.approx([0.38, 2.4])
    assert src["md_iso"].data["N"] == ["512", "512"] and src["md_iso"].data["n_steps"] == ["8", "8"]
    assert d.simlayer.iso_note.text == f"MD (constant force, N 512, rate 1): T = {(0.148 + 0.149) / 2:.3f} (the selected T)"
    assert len(src["md_binodal"].data["x"]) == 4 and len(src["md_cp"].data["x"]) == 1
    assert src["md_ratio"].data["y"] == [0.28, 0.33]
    shown = [r for n in ("md_iso", "md_binodal", "md_cp", "md_ratio") for r in d.simlayer.renderers[n]]
    assert shown and all(r.visible for r in shown)
    assert not any(r.visible for r in d.simlayer.renderers["meas_iso"])    # no measurement yet: hidden
    d.sim_w.value = False
    assert not any(r.visible for r in d.simlayer.shipped)
    d.sim_w.value = True
    assert all(r.visible for r in shown)
    app.live.stop()


def test_an_estimate_outside_the_bracket_is_not_drawn(results):
    """critical_md marks an estimate that contradicts the runs' bracket (inside_bracket = false)."""
    (results / "critical_point_md.json").write_text(
        '{"s_crit": 0.07, "bridge": "constant-force", "n_steps": 16, "reached": false, "bracket_T_x": [0.248, 0.273], '
        '"methods": [{"method": "a", "T_c": 0.30, "phi_c": 0.3, "inside_bracket": false}, '
        '{"method": "b", "T_c": 0.26, "phi_c": 0.3, "inside_bracket": true}]}')
    assert [c["method"].split(";")[0] for c in mr.critical_points(0.07, "literal", results)] == ["b"]


def test_an_arrested_dense_phase_is_not_a_binodal_point(results):
    """coexistence.csv rows whose dense phase is arrested keep the gas point only; a run that is
    not separated gives no point, and one that still ages says so."""
    p = results / "coexistence.csv"
    lines = p.read_text().splitlines()
    lines[0] += ",dense_phase"
    lines[1] += ",arrested wet liquid"
    lines[2] += ",wet liquid"
    p.write_text("\n".join(lines) + "\n")
    b = mr.binodal(0.07, "literal", results)
    assert sorted((r["branch"], r["T"]) for r in b) == [("dense", 0.12), ("gas", 0.1), ("gas", 0.12)]
    assert {r["T"]: r["stationarity"] for r in b} == {0.1: "yes", 0.12: "no (still ageing)"}
    lines[1] = lines[1].replace(",True,True,True,", ",False,True,True,")
    p.write_text("\n".join(lines) + "\n")
    assert [r["T"] for r in mr.binodal(0.07, "literal", results)] == [0.12, 0.12]


def _write_hot_tables(results):
    """Two more isotherm tables shaped like validation/'s s5_hot (N = 512, rate 5, no n
    column) and s5_branch (N = 1024, rate 5); the values are made up."""
    head = "T_target,phi,T_sim,T_sim_err,P_sim,P_sim_err,K_sim,K_sim_err,P_dry,R_sim,R_sim_err,runs,events,bridge,n_steps\n"
    (results / "s5_hot.csv").write_text(head +
        "0.7,0.75,0.424,0.001,3.30,0.04,3.1,0.01,4.8,0.68,0.01,1,5900000,constant-force,16\n"
        "0.7,0.8,0.401,0.001,2.91,0.04,3.5,0.01,7.3,0.40,0.01,1,6500000,constant-force,16\n")
    (results / "s5_branch.csv").write_text(head +
        "0.55,0.75,0.354,0.0005,2.24,0.05,3.2,0.01,4.0,0.55,0.01,2,22000000,constant-force,16\n"
        "0.55,0.8,0.343,0.0004,2.02,0.03,3.6,0.01,6.2,0.33,0.01,2,25000000,constant-force,16\n")


def test_the_hotter_isotherm_tables_are_read_with_their_size_and_rate(results):
    """s5_hot and s5_branch join the isotherms: the nearest one of all three tables is shown,
    each point naming its N and thermostat rate (the study's fixed parameters, as its module
    says: validation/s5_isotherms.py hot_points / branch_points)."""
    rows, T, matched = mr.isotherm(0.07, 0.41, "literal", results)
    assert rows == [] or T != pytest.approx(0.4125)                  # not there before
    _write_hot_tables(results)
    rows, T, matched = mr.isotherm(0.07, 0.41, "literal", results)
    assert matched and T == pytest.approx((0.424 + 0.401) / 2) and [r["phi"] for r in rows] == [0.75, 0.8]
    assert {(r["N"], r["rate"]) for r in rows} == {("512", "5")}
    rows, T, matched = mr.isotherm(0.07, 0.35, "literal", results)
    assert matched and [r["P"] for r in rows] == [2.24, 2.02] and {(r["N"], r["rate"]) for r in rows} == {("1024", "5")}
    rows, T, _ = mr.isotherm(0.07, 0.15, "literal", results)        # study 5's own isotherm still wins at its T
    assert {(r["N"], r["rate"]) for r in rows} == {("512", "1")}
    pts = mr.temperature_points(0.8, 0.07, "literal", results)       # K(T) and P/P_dry: every table at phi
    assert [p["T"] for p in pts] == [0.149, 0.291, 0.343, 0.401] and [p["ratio"] for p in pts] == [0.28, 0.33, 0.33, 0.40]
    assert [p["rate"] for p in pts] == ["1", "1", "5", "5"]
    assert mr.critical_points(0.07, "literal", results)[0]["rate"] == "–"   # the synthetic JSON names none


def test_the_header_verdicts_quote_the_shipped_tables(tmp_path):
    """The header's numbers (wgdash.reading.simulation_verdict) come from the tables at run time:
    reference values are the rows written here; without tables the lines
    carry no number."""
    from wgdash import reading

    (tmp_path / "s5_isotherms.csv").write_text(
        "T_target,phi,T_sim,P_sim,R_sim,R_perdof,bridge\n"
        "0.1,0.1,0.1,0.01,0.31,12.6,constant-force\n0.1,0.5,0.1,-0.02,-0.05,41.4,constant-force\n"
        "0.1,0.88,0.1,3.0,0.90,2.2,constant-force\n"        # the jamming wall: not the fluid's largest ratio
        "0.1,0.3,0.1,0.5,0.95,99.0,square-well\n")          # another model: left out
    (tmp_path / "critical_point_md.json").write_text(
        '{"bridge": "constant-force", "highest_separated_T_x": 0.2}')
    f = mr.verdict_figures(tmp_path)
    assert f == {"perdof_ratio": (2.2, 41.4), "md_ratio_max": 0.31, "coexist_T_x": 0.2,
                 "coexist_stationary": True}
    per = reading.simulation_verdict("per-dof", tmp_path)
    times = 2 * 0.2 / wg.critical_point(0.07, "per-dof").T_c
    assert f"P 2-41 × the dry pressure where the MD's is at most 0.31 of it" in per and f"{times:.1f} × this" in per
    assert "while the MD holds two phases up to T_x = 0.200 (stationary slabs)" in \
        reading.simulation_verdict("literal", tmp_path)
    # the hottest two-phase slab is quoted with its own verdict and age, above a binodal point
    (tmp_path / "critical_point_md.json").write_text(
        '{"bridge": "constant-force", "highest_separated_T_x": 0.2, '
        '"highest_separated_any": {"T_x": 0.34, "age": 600.0, "stationary": false}}')
    assert mr.verdict_figures(tmp_path)["coexist_T_x"] == 0.34
    assert mr.verdict_figures(tmp_path)["binodal_T_x"] == 0.2
    assert ("holds two phases up to T_x = 0.340 (slabs not yet shown stationary, age 600; stationary two-phase "
            "slabs up to T_x = 0.200)") in reading.simulation_verdict("literal", tmp_path)
    # the per-dof line quotes the same slab with the same verdict (a young slab is no steady coexistence)
    assert (f"{2 * 0.34 / wg.critical_point(0.07, 'per-dof').T_c:.1f} × this reading's T_c (slabs not yet shown "
            "stationary, age 600;") in reading.simulation_verdict("per-dof", tmp_path)
    (tmp_path / "critical_point_md.json").write_text(
        '{"bridge": "constant-force", "highest_separated_T_x": 0.34, '
        '"highest_separated_any": {"T_x": 0.34, "age": 900.0, "stationary": true}}')
    assert "holds two phases up to T_x = 0.340 (stationary slabs, age 900)" in \
        reading.simulation_verdict("literal", tmp_path)
    empty = tmp_path / "none"
    empty.mkdir()
    assert not any(ch.isdigit() for ch in reading.simulation_verdict("per-dof", empty).replace("T_c", ""))
    assert "coexists" not in reading.simulation_verdict("literal", empty)

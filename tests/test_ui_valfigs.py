"""The Validation tab's live figures (app/wgdash/valfigs.py), from synthetic result tables:
each figure holds exactly the constant-force rows of its table, every MD point hovers N,
thermostat rate, seeds, run length and stationarity, and a point not shown stationary is
hollow.  The figures are the Bokeh models HoloViews renders; one browser check at the end."""
from __future__ import annotations

import csv
import sys
from pathlib import Path

import panel as pn
import pytest
from bokeh.models import ColumnDataSource, HoverTool, MultiLine, Scatter

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "app"))

from wgdash import paths  # noqa: E402
from wgdash import validation as v  # noqa: E402
from wgdash import valfigs as vf  # noqa: E402

from test_ui_support import ARTIFACTS, show_tab, write_synthetic_results  # noqa: E402

#: K(T) rows of a synthetic s4 table (phi 0.75 from the study's fixed parameters):
#: (T_sim, K_sim, stationary); one square-well row must be left out
K_ROWS = [(round(0.05 * (i + 1), 4), round(4.5 - 0.3 * i, 4), st) for i, st in
          enumerate(["yes", "yes", "no (1 of 2)", "untested", "yes", "no (2 of 2)", "yes", "yes"])]


@pytest.fixture
def results(tmp_path, monkeypatch):
    folder = write_synthetic_results(tmp_path / "results")
    lines = ["T_target,T_sim,T_sim_err,K_sim,K_sim_err,runs,events,age,stationary,bridge,n_steps"]
    lines += [f"{t:g},{t:g},0.001,{k:g},0.02,2,5000000,{40 + 10 * i},{st},constant-force,16"
              for i, (t, k, st) in enumerate(K_ROWS)]
    lines.append("0.6,0.6,0.001,1.0,0.02,2,5000000,40,yes,square-well,1")
    (folder / "s4_k_vs_t.csv").write_text("\n".join(lines) + "\n")
    monkeypatch.setenv(paths.RESULTS_ENV, str(folder))
    return folder


def _table(folder, name):
    with open(folder / name, newline="") as fh:
        return [r for r in csv.DictReader(fh) if r.get("bridge") == "constant-force"]


def _md_source(fig):
    """The CDS of the figure's MD points (the scatter whose source has the hover fields)."""
    srcs = [r.data_source for r in fig.renderers if isinstance(r.glyph, Scatter)
            and "stationarity" in r.data_source.data]
    assert len(srcs) == 1, srcs
    return srcs[0], [r for r in fig.renderers if r.data_source is srcs[0]][0]


def _hover_labels(fig):
    return {label for t in fig.select(HoverTool) for label, _ in (t.tooltips or [])}


def test_isotherm_figure_holds_exactly_the_tables_rows(results):
    fig = vf.render(vf.isotherm_figure("s5_isotherms.csv"), "val_iso_s5")
    src, _ = _md_source(fig)
    rows = _table(results, "s5_isotherms.csv")
    got = sorted(zip(src.data["phi"], src.data["P"]))
    assert got == sorted((float(r["phi"]), float(r["P_sim"])) for r in rows)
    assert len(got) == 4                          # the square-well row is not drawn
    # N and the thermostat rate are the study's fixed parameters (mdresults.STUDY_PARAMS), the rest the rows'
    assert set(src.data["N"]) == {"512"} and set(src.data["rate"]) == {"1"}
    assert set(src.data["seeds"]) == {"2"} and set(src.data["n_steps"]) == {"8"}
    assert {"N", "thermostat rate", "seeds", "run length (age)", "stationary"} <= _hover_labels(fig)
    # one theory path per isotherm and reading (two T_target values, literal and per-dof)
    lines = [r for r in fig.renderers if isinstance(r.glyph, MultiLine)]
    assert len(lines) == 2 and all(len(r.data_source.data["xs"]) == 2 for r in lines)
    assert fig.name == "val_iso_s5"


def test_k_figure_points_are_the_rows_and_ageing_ones_hollow(results):
    fig = vf.render(vf.temperature_figure("K"), "val_k_T")
    src, renderer = _md_source(fig)
    d = src.data
    assert sorted(zip(d["T"], d["K"])) == sorted((t, k) for t, k, _ in K_ROWS)
    by_T = {round(t, 6): (f, st) for t, f, st in zip(d["T"], d["filled"], d["stationarity"])}
    for t, _, st in K_ROWS:
        filled, shown = by_T[round(t, 6)]
        assert shown == st
        assert filled == (1.0 if st == "yes" else 0.0), (t, st)
    alpha = renderer.glyph.fill_alpha                 # the glyph's fill opacity is that column
    assert list(d[getattr(alpha, "field", None) or alpha["field"]]) == list(d["filled"])
    assert set(d["age"]) == {str(40 + 10 * i) for i in range(len(K_ROWS))}
    assert {"N", "thermostat rate", "seeds", "run length (age)", "stationary"} <= _hover_labels(fig)


def test_temperature_series_need_enough_temperatures(results):
    assert list(vf.temperature_series("K")) == [0.75]      # the isotherms' phi have 2 T each
    assert vf.temperature_figure("ratio") is None
    lines = (results / "s4_k_vs_t.csv").read_text().splitlines()
    (results / "s4_k_vs_t.csv").write_text("\n".join(lines[:vf.MIN_T]) + "\n")     # MIN_T - 1 rows
    assert vf.temperature_figure("K") is None


def test_phase_figure_binodal_points_hollow_while_ageing(results):
    fig, note = vf.phase_figure()
    fig = vf.render(fig, "val_phase")
    src, _ = _md_source(fig)
    d = src.data
    rows = list(csv.DictReader(open(results / "coexistence.csv")))
    want = sorted((float(r[f"phi_{b}"]), float(r["T_x"])) for r in rows for b in ("gas", "dense"))
    assert sorted(zip(d["phi"], d["T"])) == want
    for T, filled, st in zip(d["T"], d["filled"], d["stationarity"]):
        steady = T == pytest.approx(0.10)           # the first row is stationary with room, the second ages
        assert filled == (1.0 if steady else 0.0) and (st == "yes") == steady
        assert steady or "ageing" in st
    assert "2 long-slab runs" in note and "2 of them separated" in note
    # the MD critical-point estimate of critical_point_md.json, at its T_x
    cps = [r.data_source.data for r in fig.renderers if "method" in r.data_source.data]
    assert len(cps) == 1 and list(cps[0]["phi"]) == [0.5] and list(cps[0]["T"]) == [pytest.approx(0.13)]


def test_phase_figure_draws_a_given_binodal_in_the_mds_temperature(results):
    import numpy as np

    bare = vf.render(vf.phase_figure()[0], "val_phase")
    g, dn, T = np.array([0.1, 0.2]), np.array([0.8, 0.7]), np.array([0.1, 0.2])
    fig = vf.render(vf.phase_figure(binodals={"per-dof": (g, dn, T)})[0], "val_phase")
    before = [r for r in bare.renderers if isinstance(r.glyph, MultiLine)]
    lines = [r for r in fig.renderers if isinstance(r.glyph, MultiLine)]
    assert len(lines) == len(before) + 1
    ys = np.concatenate([np.asarray(y) for r in lines for y in r.data_source.data["ys"]])
    assert np.any(np.isclose(ys, 0.05)) and np.any(np.isclose(ys, 0.10))    # per-dof T / 2


def test_tab_shows_live_figures_in_place_of_their_images(results):
    col = v.validation_tab()
    assert len(col) == 1                      # nothing is built until the tab is shown
    col.fill()
    panes = [o for c in col if isinstance(c, pn.Column) for o in c]
    names = [p.object.name for p in panes if isinstance(p, pn.pane.Bokeh)]
    assert names == ["val_k_T", "val_iso_s5", "val_phase"]
    images = {Path(p.object).name for p in panes if isinstance(p, pn.pane.PNG)}
    assert not images & {"val-k-vs-t.png", "val-isotherms.png", "val-phase-diagram.png"}
    assert "val-dry-eos.png" in images        # a study without a live figure keeps its image
    src = [s for p in panes if isinstance(p, pn.pane.Bokeh) for s in p.object.select(ColumnDataSource)
           if "stationarity" in s.data]
    assert sum(len(s.data["stationarity"]) for s in src) == len(K_ROWS) + 4 + 4


@pytest.mark.ui
def test_validation_tab_draws_the_live_figures_in_the_browser(read_page):
    """The Validation tab of the shared server's page (tests/conftest.py, on the synthetic
    tables) draws its live figures with hover naming what each MD number needs."""
    page, errors, _, _ = read_page
    since = len(errors)
    show_tab(page, "Validation")
    page.wait_for_function("() => ['val_iso_s5', 'val_phase'].every((n) => "
                           "!!Bokeh.documents[0].get_model_by_name(n))", timeout=90_000)
    hover = page.evaluate("""() => { const out = [];
      for (const m of Bokeh.documents[0].all_models) {
        if (m.type === 'HoverTool' || (m.constructor && m.constructor.__name__ === 'HoverTool')) {
          const t = m.tooltips; if (Array.isArray(t)) out.push(...t.map((x) => x[0])); } }
      return out; }""")
    assert {"N", "thermostat rate", "seeds", "run length (age)", "stationary"} <= set(hover)
    rows = page.evaluate("""() => { let n = 0;
      for (const name of ['val_iso_s5', 'val_phase']) {
        for (const r of Bokeh.documents[0].get_model_by_name(name).renderers) {
          const d = r.data_source ? r.data_source.data : null; if (!d) continue;
          const v = d instanceof Map ? d.get('stationarity') : d['stationarity'];
          if (v && v.length) n += v.length; } }
      return n; }""")
    assert rows == 4 + 4          # the isotherm rows and the two separated runs' gas and dense points
    page.screenshot(path=str(ARTIFACTS / "app-validation.png"), full_page=True)
    assert not errors[since:], errors[since:]

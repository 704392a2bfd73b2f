"""The validation pipeline (validation/) end to end on tiny grids, and the shipped result tables."""
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # the validation scripts live at the repository root, not in the package
    sys.path.insert(0, str(ROOT))

from validation import common  # noqa: E402
from validation.cost import write_cost  # noqa: E402
from validation.run_all import STUDIES  # noqa: E402

RESULTS = ROOT / "validation" / "results"




@pytest.mark.slow
def test_tiny_pipeline(tmp_path, client):
    shipped = RESULTS / "s2_contact_slope_hist_systematics.csv"
    before = shipped.read_bytes() if shipped.exists() else None
    for st in STUDIES.values():
        res, table = common.run(st, "tiny", root=tmp_path, client=client, progress=False)
        assert res.failed == 0, res.errors
        assert len(table) >= 1 and table.iloc[:, :3].notna().all().all()
    cost = write_cost("tiny", root=tmp_path)
    assert set(cost["study"]) == {st.NAME for st in STUDIES.values()} | {"total"}
    assert (cost["events"] > 0).all()
    s4 = pd.read_csv(tmp_path / "s4_k_vs_t-tiny.csv")
    # the per-dof theory at T = temperature_sum has the same bond factors as literal at T
    assert s4["K_literal"].iloc[0] == pytest.approx(s4["K_perdof"].iloc[0], rel=1e-10)
    assert s4["T_sim_err"].notna().all()
    # a study's extra tables go to the run's own folder, never over the shipped ones
    assert (tmp_path / "s2_contact_slope_hist_systematics.csv").exists()
    assert (shipped.read_bytes() if shipped.exists() else None) == before


def test_mean_sem():
    assert common.mean_sem([1.0], [0.1]) == (1.0, 0.1)
    m, e = common.mean_sem([1.0, 3.0], [0.1, 0.1])
    assert m == 2.0 and e == pytest.approx(1.0)


def test_temperature_mapping():
    """MD temperature = m<v_x^2> (literal); temperature_sum = <m v.v> = 2 temperature (per-dof)."""
    from wetgran.md import Simulation
    sim = Simulation(n=64, phi=0.3, temperature=0.7, dry=True, free_cooling=True, seed=3)
    sim.run(events=2000)
    o = sim.observables()
    assert o["temperature_sum"] == pytest.approx(2 * o["temperature"], rel=1e-12)
    assert o["temperature_instant"] * 2 == pytest.approx(2 * sim.kinetic_energy() / sim.n, rel=1e-12)


@pytest.mark.parametrize("name,cols", [
    ("s1_dry_eos", ["phi", "Z_sim", "Z_sim_err", "Z_theory", "gc_sim", "gc_theory", "dev_pct"]),
    ("s2_contact_slope", ["phi", "Z_sim", "Z_sim_err", "Z_AO", "Z_corr"]),
    ("s3_sticky", ["phi", "s_crit", "K_sim", "K_sim_err", "K_sites_theory"]),
    ("s4_k_vs_t", ["T_sim", "T_sim_err", "K_sim", "K_sim_err", "K_literal"]),
    ("s5_isotherms", ["T_target", "phi", "T_sim", "P_sim", "P_sim_err", "P_literal", "P_perdof"]),
    ("s5_checks", ["phi", "n", "thermostat_rate", "P_sim", "P_literal"]),
    ("s5_hot", ["T_target", "phi", "T_sim", "P_sim", "R_sim", "R_literal"]),
    ("s5_branch", ["T_target", "phi", "T_sim", "P_sim", "P_sim_err"]),
    ("s5_size", ["T_target", "phi", "n", "T_sim", "P_sim", "P_sim_err", "R_sim"]),
    ("cost", ["study", "runs", "events", "cpu_wall_s", "cluster_wall_s"]),
])
def test_shipped_tables(name, cols):
    path = RESULTS / f"{name}.csv"
    if not path.exists():
        pytest.skip(f"{path.name} not produced yet")
    t = pd.read_csv(path)
    assert len(t) >= 1 and set(cols) <= set(t.columns)


def test_the_docs_show_the_tables_the_shipped_results_give():
    """Every table ``python -m validation.report`` makes from validation/results stands verbatim
    in docs/validation.md, so the doc's numbers are the shipped tables' (a table pasted from
    another study, or left from an earlier run, fails here)."""
    from validation import report
    doc = (ROOT / "docs" / "validation.md").read_text()
    sections = report.sections()
    assert {"s1", "s5", "s5c", "s5h", "s5b", "cost"} <= set(sections)
    missing = [key for key, text in sections.items()
               for table in text.split("\n\n") if table.strip().startswith("|") and table.strip() not in doc]
    assert missing == []


def test_time_measured_reads_old_and_new_tables():
    """Raw tables written before the rename carry ``elapsed``, newer ones ``time_measured``."""
    old = pd.DataFrame({"elapsed": [2.0, 3.0]})
    new = pd.DataFrame({"time_measured": [4.0, 5.0]})
    both = pd.DataFrame({"time_measured": [4.0, None], "elapsed": [None, 3.0]})
    assert list(common.time_measured(old)) == [2.0, 3.0]
    assert list(common.time_measured(new)) == [4.0, 5.0]
    assert list(common.time_measured(both)) == [4.0, 3.0]
    assert common.time_measured(pd.DataFrame({"x": [1]})).isna().all()

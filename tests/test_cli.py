"""The CLI contract (JSON keys, CSV, exit codes, never NaN)."""
import csv
import io
import json
import subprocess
import sys

import pytest

from wetgran.cli import main

STATE_KEYS = {"phi", "temperature", "s_crit", "convention", "g_c", "K_sites", "K", "K_frozen", "g_c_wet",
              "n_free", "n_frozen", "pressure", "pressure_dry"}


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_state_json(capsys):
    rc, out, _ = run(capsys, "state", "--phi", "0.8", "--temperature", "0.2", "--s-crit", "0.07", "--json")
    assert rc == 0
    d = json.loads(out)
    assert STATE_KEYS <= set(d)
    import wetgran as wg
    assert d["pressure"] == pytest.approx(float(wg.pressure(0.8, 0.2, 0.07)), rel=1e-14)


def test_state_self_consistent_and_convention(capsys):
    rc, out, _ = run(capsys, "state", "--phi", "0.6", "--temperature", "0.2", "--convention", "per-dof",
                     "--self-consistent", "--json")
    d = json.loads(out)
    assert rc == 0 and d["convention"] == "per-dof" and d["self_consistent"] is True


def test_critical_json_found_and_not_found(capsys):
    rc, out, _ = run(capsys, "critical", "--s-crit", "0.07", "--json")
    d = json.loads(out)
    assert rc == 0 and set(d) == {"s_crit", "convention", "found", "T_c", "phi_c", "P_c"}
    assert d["found"] is False and d["T_c"] is None
    rc, out, _ = run(capsys, "critical", "--s-crit", "0.07", "--convention", "per-dof", "--json")
    d = json.loads(out)
    assert d["found"] is True and 0.1 < d["T_c"] < 0.5


@pytest.mark.parametrize("argv, word", [
    (["state", "--phi", "0", "--temperature", "1"], "phi"),
    (["state", "--phi", "0.95", "--temperature", "1"], "phi"),
    (["state", "--phi", "0.5", "--temperature", "0"], "temperature"),
    (["state", "--phi", "0.5", "--temperature", "1", "--s-crit", "0"], "s_crit"),
    (["state", "--phi", "0.5", "--temperature", "1", "--s-crit", "0.3"], "s_crit"),
    (["state", "--phi", "0.5", "--temperature", "1", "--convention", "foo"], "convention"),
    (["critical", "--s-crit", "-1"], "s_crit"),
    (["state", "--phi", "abc", "--temperature", "1"], "phi"),
])
def test_bad_input_exit_code_2(capsys, argv, word):
    try:
        rc = main(argv)
    except SystemExit as e:  # argparse type errors
        rc = e.code
    _, err = capsys.readouterr()
    assert rc == 2
    assert word in err and err.count("\n") == 1 and "Traceback" not in err


def test_isotherm_csv(capsys, tmp_path):
    rc, out, _ = run(capsys, "isotherm", "--temperature", "0.3", "--points", "20")
    rows = list(csv.DictReader(io.StringIO(out)))
    assert rc == 0 and len(rows) == 20 and "pressure" in rows[0]
    f = tmp_path / "iso.csv"
    run(capsys, "isotherm", "--temperature", "0.3", "--points", "5", "--out", str(f))
    assert len(f.read_text().splitlines()) == 6


def test_spinodal_and_critical_line_csv(capsys):
    rc, out, _ = run(capsys, "spinodal", "--convention", "per-dof", "--points", "6")
    rows = list(csv.DictReader(io.StringIO(out)))
    assert rc == 0 and len(rows) >= 3 and float(rows[0]["phi_low"]) < float(rows[0]["phi_high"])
    rc, out, _ = run(capsys, "critical-line", "--points", "3", "--s-min", "0.02", "--s-max", "0.1")
    rows = list(csv.DictReader(io.StringIO(out)))
    assert rc == 0 and len(rows) == 3
    # literal reading: a wet branch only at small s_crit (notes 7: none at 0.07 and above)
    assert rows[0]["found"] == "1" and float(rows[0]["T_c"]) > 0.1
    assert rows[2]["found"] == "0" and rows[2]["T_c"] == ""
    assert "nan" not in out.lower()


def test_reproduce_json(capsys):
    rc, out, _ = run(capsys, "reproduce", "--json")
    rows = json.loads(out)
    ids = {r["id"] for r in rows}
    need = {"K_A", "K_sites_contact_limit", "Z_AO", "Z_1", "Z_2", "Z_3", "Z_corr", "determinant", "T_c",
            "T_c_self_consistent", "phi_c_scaling", "high_T_limit", "low_T_limit"}
    assert rc == 0 and need <= ids
    for r in rows:
        assert set(r) == {"id", "description", "paper", "computed", "status", "note"}
        assert r["status"] in {"reproduced", "differs", "erratum"}
    assert "NaN" not in out
    # the checkout's shipped tables are passed by default: the simulated Z is checked
    assert next(r for r in rows if r["id"] == "Z_sim")["computed"] is not None


def test_reproduce_takes_the_simulation_table():
    """reproduce(simulations): a folder, the table's path, a DataFrame; none: 'unchecked'."""
    import pandas as pd

    from wetgran.cli import shipped_results
    from wetgran.reproduce import Z_SIM_TABLE, _z_sim_row

    bare = _z_sim_row(2.127)
    assert bare["status"] == "unchecked" and bare["computed"] is None and "no simulation table given" in bare["note"]
    folder = shipped_results()
    if folder is None or not (folder / Z_SIM_TABLE).exists():
        pytest.skip("no shipped study-2 table")
    by_dir, by_file = _z_sim_row(2.127, folder), _z_sim_row(2.127, folder / Z_SIM_TABLE)
    by_frame = _z_sim_row(2.127, pd.read_csv(folder / Z_SIM_TABLE))
    assert by_dir == by_file and by_dir["computed"] == pytest.approx(by_frame["computed"], rel=1e-12)
    assert by_dir["status"] in {"reproduced", "differs"} and by_dir["computed"] > 2
    missing = _z_sim_row(2.127, folder / "no_such_table.csv")
    assert missing["status"] == "unchecked" and "not readable" in missing["note"]
    assert _z_sim_row(2.127, [{"method": "other"}])["status"] == "unchecked"


def test_reproduce_without_tables(capsys):
    rc, out, _ = run(capsys, "reproduce", "--json", "--simulations", "none")
    z = next(r for r in json.loads(out) if r["id"] == "Z_sim")
    assert rc == 0 and z["status"] == "unchecked" and "no simulation table given" in z["note"]


def test_module_entry_point():
    p = subprocess.run([sys.executable, "-m", "wetgran", "state", "--phi", "0.5", "--temperature", "1", "--json"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and json.loads(p.stdout)["phi"] == 0.5
    p = subprocess.run([sys.executable, "-m", "wetgran", "state", "--phi", "0.5", "--temperature", "-1"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "temperature" in p.stderr


def test_isotherm_respects_domain(capsys):
    # default range follows phi_valid_range(s_crit) (here phi_max < phi_J - 1e-3); bad ranges exit 2
    rc, out, _ = run(capsys, "isotherm", "--temperature", "0.2", "--s-crit", "0.005", "--points", "4")
    assert rc == 0 and len(out.splitlines()) == 5
    rc, _, err = run(capsys, "isotherm", "--temperature", "0.2", "--phi-min", "0.01")
    assert rc == 2 and "phi_min" in err

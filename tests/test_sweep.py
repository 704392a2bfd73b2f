"""The sweep machinery (wetgran.sweep): grids, keys, resumable CSV, LocalCluster runs, CLI.

The machinery tests use the stand-in ``_echo`` task (not a simulation); one test runs a
tiny real MD sweep on an in-process LocalCluster.
"""
import csv
import json

import pytest

from wetgran.cli import main
from wetgran.sweep import GridError, ResultWriter, expand_grid, point_key, run_point, run_sweep
from wetgran.sweep.cli import parse_list, parse_seeds
from validation.tasks import fit_contact_slope
from wetgran.sweep.tasks import TASKS, TASKS_ENV, register_task




def rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_expand_grid_product_and_defaults():
    pts = expand_grid({"phi": [0.2, 0.4, 0.2], "seed": [0, 1]}, {"temperature": 0.5})
    assert len(pts) == 4  # duplicate 0.2 dropped
    assert all(p["s_crit"] == 0.07 and p["n"] == 256 and p["temperature"] == 0.5 for p in pts)
    assert {(p["phi"], p["seed"]) for p in pts} == {(0.2, 0), (0.2, 1), (0.4, 0), (0.4, 1)}


@pytest.mark.parametrize("grid,fixed,msg", [
    ({"phi": [0.95]}, {}, "phi must be in"),
    ({"phi": []}, {}, "empty"),
    ({"phi": ["x"]}, {}, "must be a number"),
    ({"seed": [1.5]}, {}, "integer"),
    ({"temperature": [-1.0]}, {}, "temperature must be in"),
    ({"s_crit": [0.0]}, {}, "s_crit must be in"),
    ({"phi": [0.5]}, {"phi": 0.4}, "both"),
    ({"phi": [0.5], "n": [4]}, {}, "n too small"),
    ({"phi": [0.5]}, {"events": 5, "blocks": 10}, "must not exceed"),
    ({"phi": [0.5]}, {"thermostat_rate": 0.0}, "thermostat_rate must be > 0"),
])
def test_bad_grids(grid, fixed, msg):
    with pytest.raises(GridError, match=msg):
        expand_grid(grid, fixed)


def test_unknown_task_and_too_large():
    with pytest.raises(GridError, match="unknown task"):
        expand_grid({"phi": [0.1]}, task="nope")
    with pytest.raises(GridError, match="more than"):
        expand_grid({"seed": list(range(400)), "n": list(range(300, 600))}, task="_echo")


def test_point_key_stable_and_distinct():
    a = point_key({"phi": 0.2, "temperature": 0.5}, "md")
    assert a == point_key({"temperature": 0.5, "phi": 0.2}, "md")
    assert a != point_key({"phi": 0.2, "temperature": 0.5}, "_echo")
    assert a != point_key({"phi": 0.2000001, "temperature": 0.5}, "md")
    assert len(a) == 16


def test_run_point_captures_errors():
    r = run_point("_echo", {"phi": 0.5, "fail": True}, "k")
    assert r["status"] == "error" and "RuntimeError" in r["error"] and r["wall_time"] >= 0
    r = run_point("_echo", {"phi": 0.5, "temperature": 2.0}, "k")
    assert r["status"] == "ok" and r["x"] == 1.0


def test_writer_widens_header(tmp_path):
    p = str(tmp_path / "r.csv")
    w = ResultWriter(p)
    w.add({"key": "a", "status": "ok", "x": 1.0})
    w.add({"key": "b", "status": "error", "x": float("nan"), "y": 2})
    got = rows(p)
    assert [r["key"] for r in got] == ["a", "b"] and got[1]["y"] == "2" and got[0]["y"] == "" and got[1]["x"] == ""
    assert ResultWriter(p).done_keys() == {"a"}
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    with pytest.raises(GridError, match="not a sweep results file"):
        ResultWriter(str(tmp_path / "bad.csv"))


def test_sweep_resumes_and_reruns_failures(tmp_path, client):
    out = str(tmp_path / "s.csv")
    pts = expand_grid({"phi": [0.1, 0.2, 0.3], "temperature": [1.0, 2.0]}, task="_echo")
    res = run_sweep(pts, out, "_echo", client=client, progress=False)
    assert (res.ok, res.skipped, res.failed) == (6, 0, 0)
    got = rows(out)
    assert len(got) == 6 and {r["status"] for r in got} == {"ok"}
    assert {(float(r["phi"]), float(r["temperature"]), float(r["x"])) for r in got} == \
        {(p["phi"], p["temperature"], p["phi"] * p["temperature"]) for p in pts}
    # restart with a bigger grid: finished points skipped
    pts2 = pts + [{"phi": 0.4, "temperature": 1.0}, {"phi": 0.5, "temperature": 1.0, "fail": True}]
    res = run_sweep(pts2, out, "_echo", client=client, progress=False)
    assert (res.ok, res.skipped, res.failed) == (1, 6, 1) and "echo task asked to fail" in res.errors[0]
    assert len(rows(out)) == 8
    # failed points are rerun (and their row replaced) on the next restart
    res = run_sweep(pts2, out, "_echo", client=client, progress=False)
    assert (res.ok, res.skipped, res.failed) == (0, 7, 1)
    assert len(rows(out)) == 8
    res = run_sweep(pts, out, "_echo", client=client, progress=False, resume=False)
    assert res.ok == 6 and len(rows(out)) == 6


def test_tiny_md_sweep_on_local_cluster(tmp_path, client):
    out = str(tmp_path / "md.csv")
    pts = expand_grid({"phi": [0.2, 0.5], "seed": [0, 1]},
                      {"n": 32, "temperature": 1.0, "events": 4000, "blocks": 4, "equilibrate": 500})
    res = run_sweep(pts, out, "md", client=client, progress=False)
    assert res.failed == 0 and res.ok == 4
    got = rows(out)
    for r in got:
        assert r["status"] == "ok" and int(r["measured_events"]) == 4000
        assert float(r["pressure"]) > 0 and float(r["pressure_err"]) >= 0
        assert 0 < float(r["measured_temperature"]) and float(r["max_overlap"]) < 1e-9
        assert float(r["bridges_per_particle"]) >= 0 and r["init_method"]
    # the same seed reproduces the same run
    again = run_point("md", pts[0], "x")
    first = next(r for r in got if r["key"] == point_key(pts[0], "md"))
    assert float(first["pressure"]) == pytest.approx(again["pressure"], rel=1e-12)


def test_sweep_own_local_cluster_is_closed(tmp_path, monkeypatch):
    """run_sweep with no client starts (and closes) its own LocalCluster."""
    import distributed
    made = []

    class Spy(distributed.LocalCluster):
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            made.append(self)

    monkeypatch.setattr(distributed, "LocalCluster", Spy)
    out = str(tmp_path / "own.csv")
    res = run_sweep(expand_grid({"phi": [0.1, 0.2]}, task="_echo"), out, "_echo", n_workers=1,
                    processes=False, progress=False)
    assert res.ok == 2 and res.n_workers == 1
    assert len(made) == 1 and made[0].status.name == "closed"


def test_study_tasks_keep_the_names_of_the_raw_tables():
    # the task names in validation/results/raw/*.csv resolve to validation.tasks' functions
    import validation.tasks as vt

    for name, fn in vt.STUDY_TASKS.items():
        assert name in TASKS and TASKS[name] is fn
    assert set(vt.STUDY_TASKS) == {"contact_slope", "contact_slope_hist", "coexist", "subbox"}
    assert TASKS["validation.tasks:md_coexist"] is vt.md_coexist
    assert "validation.tasks:no_such_task" not in TASKS and "no.such.module:f" not in TASKS
    assert "md" in TASKS and "contact_slope" in list(TASKS)
    # the shipped raw rows name only resolvable tasks
    from pathlib import Path

    import pandas as pd
    for f in sorted((Path(__file__).resolve().parents[1] / "validation" / "results" / "raw").glob("*.csv")):
        names = pd.read_csv(f, usecols=lambda c: c == "task")
        for t in (names["task"].dropna().unique() if "task" in names else ()):
            assert t in TASKS, (f.name, t)


def test_registered_task_reaches_worker_processes(tmp_path, monkeypatch):
    """A task registered by name runs on a LocalCluster of worker processes (which import it
    from its module, announced through TASKS_ENV), under that name and as "module:function"."""
    monkeypatch.delenv(TASKS_ENV, raising=False)
    monkeypatch.setattr(TASKS, "_tasks", dict(TASKS._tasks))
    register_task("echo_named", "wetgran.sweep.tasks:_echo_task")
    assert "echo_named=wetgran.sweep.tasks:_echo_task" in __import__("os").environ[TASKS_ENV]
    with pytest.raises(ValueError, match="already registered"):
        register_task("echo_named", run_point)
    with pytest.raises(ValueError, match="task name"):
        register_task("a:b", run_point)
    out = str(tmp_path / "named.csv")
    res = run_sweep(expand_grid({"phi": [0.1, 0.2]}, task="echo_named"), out, "echo_named", n_workers=1,
                    processes=True, progress=False)
    assert res.ok == 2 and res.failed == 0
    assert {r["task"] for r in rows(out)} == {"echo_named"}
    res = run_sweep([{"phi": 0.3}], out, "wetgran.sweep.tasks:_echo_task", n_workers=1, processes=False, progress=False)
    assert res.ok == 1


def test_parse_lists():
    assert parse_list("0.1,0.2", "phi") == [0.1, 0.2]
    assert parse_list("0.1:0.5:5", "phi") == [0.1, 0.2, 0.3, 0.4, 0.5]
    assert parse_seeds("0-3") == [0, 1, 2, 3] and parse_seeds("7") == [7] and parse_seeds("1,5") == [1, 5]
    for bad in ("", "a,b", "0.1:0.5", "0.1:0.5:x"):
        with pytest.raises(GridError):
            parse_list(bad, "phi")
    with pytest.raises(GridError):
        parse_seeds("3-1")


def test_fit_contact_slope_recovers_exponential():
    import numpy as np
    s = np.linspace(0.005, 0.395, 40)
    phi, g0, z = 0.1, 1.1, 2.0
    g = g0 * np.exp(-z * phi * g0 * s)
    g0f, dgf, zf = fit_contact_slope(s, g, np.full(40, 1e6), phi, 0.25)
    assert g0f == pytest.approx(g0, rel=1e-9) and zf == pytest.approx(z, rel=1e-6)


@pytest.mark.parametrize("argv,msg", [
    (["--phi", "0.95", "--temperature", "1"], "phi must be in"),
    (["--phi", "0.3", "--temperature", "x"], "--temperature"),
    (["--phi", "0.3", "--temperature", "1", "--seeds", "3-1"], "seeds"),
    (["--phi", "0.3", "--temperature", "1", "--dry", "--s-crit", "0.05"], "--dry"),
    (["--phi", "0.3", "--temperature", "1", "--workers", "0", "--out", "x.csv"], "--workers"),
])
def test_cli_bad_input(capsys, argv, msg):
    rc = main(["sweep", *argv])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: ") and msg in err and err.count("\n") == 1


def test_cli_list_and_run(capsys, tmp_path, client):
    rc = main(["sweep", "--phi", "0.2:0.3:2", "--temperature", "1", "--n-seeds", "2", "--list"])
    out = capsys.readouterr().out.splitlines()
    assert rc == 0 and len(out) == 4 and json.loads(out[0])["phi"] == 0.2
    path = str(tmp_path / "c.csv")
    argv = ["sweep", "--phi", "0.3", "--temperature", "1", "--n", "32", "--events", "2000", "--blocks", "2",
            "--equilibrate", "100", "--dry", "--free-cooling", "--no-progress", "--out", path,
            "--scheduler", client.scheduler.address]
    assert main(argv) == 0
    assert main(argv) == 0  # resumed: nothing to do
    err = capsys.readouterr().err
    assert "0 finished, 1 skipped" in err
    got = rows(path)
    assert len(got) == 1 and got[0]["dry"] == "True" and got[0]["status"] == "ok"


def test_writer_formats_numpy_scalars(tmp_path):
    import numpy as np
    p = str(tmp_path / "n.csv")
    w = ResultWriter(p)
    w.add({"key": "a", "status": "ok", "x": np.float64(0.1), "i": np.int64(3), "b": np.bool_(True)})
    r = rows(p)[0]
    assert (r["x"], r["i"], r["b"]) == ("0.1", "3", "True")


def test_cli_existing_scheduler(tmp_path, client, capsys):
    path = str(tmp_path / "sch.csv")
    addr = client.scheduler.address
    rc = main(["sweep", "--phi", "0.2,0.3", "--temperature", "1", "--n", "32", "--events", "1000", "--blocks", "2",
               "--equilibrate", "0", "--no-progress", "--scheduler", addr, "--out", path])
    assert rc == 0 and len(rows(path)) == 2
    assert "on 1 worker(s)" in capsys.readouterr().err


def test_cli_unreachable_scheduler(tmp_path, capsys):
    rc = main(["sweep", "--phi", "0.2", "--temperature", "1", "--n", "32", "--no-progress",
               "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "1", "--out", str(tmp_path / "u.csv")])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: ") and err.count("\n") == 1


def test_fit_contact_slope_fixed_intercept():
    import numpy as np
    s = np.linspace(0.005, 0.395, 40)
    g = 1.3 * np.exp(-2.1 * 0.2 * 1.3 * s + 0.4 * s**2)
    *_, z = fit_contact_slope(s, g, np.full(40, 1e6), 0.2, 0.25, g0=1.3)
    assert z == pytest.approx(2.1, rel=1e-9)

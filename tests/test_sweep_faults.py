"""Sweeps that lose nothing when a process dies (real processes, loopback only).

Faults: a worker killed in the middle of a run; the coordinating ``python -m wetgran sweep``
killed while rows are written (CSV and Parquet), and a torn last CSV line; the scheduler
killed mid-sweep; a results file that cannot be written (at the start, or part-way).
Reference: the table of an uninterrupted run of the same command (fixed seeds, so equal
values; the wall_time, worker and finished_at columns differ by nature).  The machinery
tests use the stand-in ``_echo`` task; the command-line tests run tiny MD points (n 64).
"""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from wetgran.cli import main
from wetgran.sweep import ResultWriter, expand_grid, point_key, run_sweep
from wetgran.sweep.results import load_results, read_csv_rows

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DASK = os.path.join(os.path.dirname(sys.executable), "dask")
VOLATILE = {"wall_time", "worker", "finished_at", "wall_init", "events_per_second"}
# ten tiny MD points of ~0.06 s each on an idle machine (~1 s loaded): the coordinator is
# killed within a poll (0.05 s) of its first row, well before the last
GRID = ["--phi", "0.3", "--temperature", "1", "--n", "64", "--events", "60000", "--blocks", "2",
        "--equilibrate", "100", "--seeds", "0-9", "--no-progress"]
N_POINTS = 10
WAIT = 600.0   # a loaded 2-core machine: worker start-up and the numba cache take long


def wait_for(cond, timeout, what, proc=None):
    """Poll ``cond`` until it is true; fail after ``timeout`` s (or if ``proc`` ends first)."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        v = cond()
        if v:
            return v
        if proc is not None and proc.poll() is not None:
            v = cond()
            if v:
                return v
            pytest.fail(f"process ended (rc {proc.returncode}) before {what}")
        time.sleep(0.05)
    pytest.fail(f"timed out after {timeout:g} s waiting for {what}")


class Procs:
    """Subprocesses of one test, each in its own session; all killed (by group) at the end."""

    def __init__(self, tmp_path):
        self.tmp = tmp_path
        self.started = []

    def start(self, argv, name, **kw):
        out = open(self.tmp / f"{name}.out", "wb")
        err = open(self.tmp / f"{name}.err", "wb")
        p = subprocess.Popen(argv, cwd=ROOT, stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                             start_new_session=True, **kw)
        p.out_path, p.err_path = self.tmp / f"{name}.out", self.tmp / f"{name}.err"
        out.close()
        err.close()
        self.started.append(p)
        return p

    def kill(self, p):
        """SIGKILL the process and everything it started (its session's process group)."""
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        p.wait(timeout=60)

    def sweep(self, out, *extra, name="sweep"):
        return self.start([sys.executable, "-m", "wetgran", "sweep", *GRID, "--out", str(out), *extra], name)

    def scheduler(self, name="scheduler"):
        sf = self.tmp / f"{name}.json"
        p = self.start([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                        "--scheduler-file", str(sf)], name)
        wait_for(lambda: sf.exists() and sf.stat().st_size > 0, WAIT, "the scheduler file", p)
        p.address = wait_for(lambda: _json_address(sf), 60, "the scheduler address", p)
        return p

    def worker(self, address, name="worker"):
        return self.start([DASK, "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                           "--host", "127.0.0.1"], name)

    def close(self):
        for p in self.started:
            if p.poll() is None:
                self.kill(p)


def _json_address(path):
    import json
    try:
        return json.loads(path.read_text())["address"]
    except (ValueError, KeyError):
        return None


@pytest.fixture
def procs(tmp_path):
    ps = Procs(tmp_path)
    yield ps
    ps.close()


def n_rows(path):
    """Complete rows now in a results file (CSV or Parquet; 0 while it is not there)."""
    path = str(path)
    if not os.path.exists(path):
        return 0
    if path.endswith(".parquet"):
        from wetgran.sweep.results import _read_parquet_table
        return _read_parquet_table(path).num_rows   # must always be a valid table
    return len(read_csv_rows(path)[1])


def _norm(v):
    if v is None or (isinstance(v, float) and math.isnan(v)) or v == "":
        return None
    if isinstance(v, bool):
        return v
    if hasattr(v, "item"):
        v = v.item()
    if isinstance(v, (int, float)):
        return float(v)
    return str(v)


def table(path):
    """{key: {column: value}} of a results file, volatile columns left out; each key once."""
    df = load_results(str(path))
    assert df["key"].is_unique, "a point written twice"
    cols = [c for c in df.columns if c not in VOLATILE]
    return {r["key"]: {c: _norm(r[c]) for c in cols} for r in df[cols].to_dict("records")}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The table of an uninterrupted run of the command-line grid."""
    d = tmp_path_factory.mktemp("reference")
    ps = Procs(d)
    try:
        p = ps.sweep(d / "ref.csv", "--workers", "1", name="ref")
        assert p.wait(timeout=WAIT) == 0, (d / "ref.err").read_text()
    finally:
        ps.close()
    ref = table(d / "ref.csv")
    assert len(ref) == N_POINTS and all(r["status"] == "ok" for r in ref.values())
    return ref


def one_line_error(p):
    err = p.err_path.read_text()
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err, err
    return err


# ---------------------------------------------------------------- torn lines (no processes)

def _write_rows(path, k):
    w = ResultWriter(str(path))
    for i in range(k):
        w.add({"key": f"k{i}", "task": "_echo", "status": "ok", "error": "", "x": 0.125 * (i + 1),
               "note": 'a "quoted", text'})
    return [r["key"] for r in w.rows]


def test_torn_last_line_is_dropped_and_repaired(tmp_path):
    p = tmp_path / "t.csv"
    _write_rows(p, 3)
    data = p.read_bytes()
    last = data.rindex(b"\n", 0, len(data) - 1) + 1
    p.write_bytes(data[:last + 8])                     # cut in the middle of the last row
    with pytest.warns(RuntimeWarning, match="1 incomplete row"):
        df = load_results(str(p))
    assert list(df["key"]) == ["k0", "k1"] and list(df["x"]) == [0.125, 0.25]
    w = ResultWriter(str(p))                           # resume: dropped and rewritten
    assert w.repaired == 1 and w.done_keys() == {"k0", "k1"}
    assert p.read_bytes() == data[:last]
    w.add({"key": "k2", "task": "_echo", "status": "ok", "error": "", "x": 0.375, "note": 'a "quoted", text'})
    assert p.read_bytes() == data                      # recomputed: as if never torn
    # a whole value cut (right field count, no newline), a short row with its newline,
    # an unterminated quote: none of them is data
    for tail in (data[last:-3], b"k9,_echo,ok\n", b'k9,_echo,ok,,0.5,"a quo'):
        p.write_bytes(data + tail)
        with pytest.warns(RuntimeWarning):
            assert list(load_results(str(p))["key"]) == ["k0", "k1", "k2"]
        w = ResultWriter(str(p))
        assert w.repaired == 1 and len(w.rows) == 3 and p.read_bytes() == data
    with open(p, "ab") as fh:                          # a clean file: nothing to repair, no warning
        fh.write(b"")
    assert ResultWriter(str(p)).repaired == 0


def test_failed_append_leaves_no_torn_row(tmp_path, monkeypatch):
    p = tmp_path / "a.csv"
    _write_rows(p, 2)
    before = p.read_bytes()
    real_write = os.write

    def short_then_full(fd, data):   # the disk fills up after a few bytes of the row
        real_write(fd, bytes(data[:5]))
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "write", short_then_full)
    w = ResultWriter(str(p))
    with pytest.raises(OSError, match="No space"):
        w.add({"key": "k2", "task": "_echo", "status": "ok", "error": "", "x": 1.0, "note": ""})
    monkeypatch.setattr(os, "write", real_write)
    assert p.read_bytes() == before


def test_parquet_read_while_a_sweep_rewrites_it(tmp_path):
    """A reader (a dashboard, a polling test) never sees a mix of two versions of the table."""
    from wetgran.sweep.results import ParquetResultWriter
    p = str(tmp_path / "live.parquet")
    w = ParquetResultWriter(p)
    w.add({"key": "k0", "status": "ok", "x": 0.0})
    stop = threading.Event()

    def rewrite():
        i = 1
        while not stop.is_set():
            w.add({"key": f"k{i}", "status": "ok", "x": float(i), "s": "a" * (i % 50)})
            i += 1

    t = threading.Thread(target=rewrite, daemon=True)
    t.start()
    try:
        reads, t_end = 0, time.monotonic() + 2.0
        while time.monotonic() < t_end:
            df = load_results(p)
            assert list(df["key"]) == [f"k{i}" for i in range(len(df))]
            reads += 1
    finally:
        stop.set()
        t.join(60)
    assert reads > 5 and len(w.rows) > 5


# ---------------------------------------------------------------- a worker killed mid-run

@pytest.mark.slow
def test_worker_killed_mid_run_is_rerun_elsewhere(tmp_path):
    from distributed import Client, LocalCluster
    out = str(tmp_path / "w.csv")
    slow = {"phi": 0.5, "temperature": 1.0, "sleep": 6.0}
    pts = expand_grid({"phi": [0.1, 0.2, 0.3], "temperature": [1.0, 2.0]}, task="_echo") + [slow]
    slow_key = f"sweep-_echo-{point_key(slow, '_echo')}"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=50) as cluster, Client(cluster) as client:
        client.wait_for_workers(2, timeout=WAIT)
        done = {}
        t = threading.Thread(target=lambda: done.update(res=run_sweep(pts, out, "_echo", client=client,
                                                                      progress=False)), daemon=True)
        t.start()

        def running_slow():   # a worker busy importing may not answer at once: ask again
            ex = client.run(lambda dask_worker: [str(ts.key) for ts in dask_worker.state.executing],
                            on_error="ignore")
            return next((addr for addr, keys in ex.items() if slow_key in keys), None)

        addr = wait_for(running_slow, WAIT, "the slow point to start")
        pid = client.run(os.getpid, workers=[addr])[addr]
        os.kill(pid, signal.SIGKILL)
        t.join(WAIT)
        assert not t.is_alive()
    res = done["res"]
    assert (res.ok, res.failed) == (len(pts), 0)
    got = table(out)
    assert sorted(got) == sorted(point_key(p, "_echo") for p in pts)   # every point exactly once
    df = load_results(out)
    row = df[df["key"] == point_key(slow, "_echo")].iloc[0]
    assert row["status"] == "ok" and int(row["pid"]) != pid and row["x"] == 0.5


def test_run_that_kills_its_workers_becomes_an_error_row():
    from distributed.scheduler import KilledWorker

    from wetgran.sweep.engine import SweepAborted, _row_of

    class Fut:
        def __init__(self, exc):
            self.exc = exc

        def result(self):
            raise self.exc

    from types import SimpleNamespace
    row = _row_of(Fut(KilledWorker("sweep-md-k", SimpleNamespace(address="tcp://127.0.0.1:1"), 3)), "md", "k",
                  {"phi": 0.3},
                  client=None, scheduler=None, written=0, todo=1, out="o.csv")
    assert row["key"] == "k" and row["status"] == "error" and row["error"].startswith("KilledWorker: ")
    assert "tcp://127.0.0.1:1" in row["error"] and row["phi"] == 0.3
    row = _row_of(Fut(KilledWorker("sweep-md-k", "no address", 3)), "md", "k", {}, client=None, scheduler=None,
                  written=0, todo=1, out="o.csv")   # an exception whose text cannot be made
    assert row["status"] == "error" and row["error"].startswith("KilledWorker")
    with pytest.raises(SweepAborted, match="lost the scheduler tcp://x after 2 of 5 runs"):
        _row_of(Fut(OSError("gone")), "md", "k", {}, client=None, scheduler="tcp://x", written=2, todo=5,
                out="o.csv")


# ---------------------------------------------------------------- the coordinator killed

@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_coordinator_killed_then_rerun_equals_uninterrupted(tmp_path, procs, reference, suffix):
    out = tmp_path / f"k{suffix}"
    p = procs.sweep(out, "--workers", "1", name="killed")
    wait_for(lambda: n_rows(out) >= 1, WAIT, "a row", p)
    os.kill(p.pid, signal.SIGKILL)   # the coordinator first, then what it had started
    procs.kill(p)
    k = n_rows(out)                 # a Parquet file read back whole here
    assert 1 <= k < N_POINTS, "the sweep ended before it was killed; make its points longer"
    if suffix == ".csv":            # and a torn last line, as a kill in the middle of a write leaves
        data = out.read_bytes()
        last = data.rindex(b"\n", 0, len(data) - 1) + 1
        out.write_bytes(data[:last + (len(data) - last) // 2])
        with pytest.warns(RuntimeWarning, match="incomplete row"):
            assert len(load_results(str(out))) == k - 1
    p2 = procs.sweep(out, "--workers", "1", name="resumed")
    assert p2.wait(timeout=WAIT) == 0, p2.err_path.read_text()
    assert f"{N_POINTS - k + (suffix == '.csv')} finished" in p2.err_path.read_text()
    assert table(out) == reference


# ---------------------------------------------------------------- the scheduler killed

@pytest.mark.slow
def test_scheduler_lost_exits_with_one_line_then_rerun_completes(tmp_path, procs, reference):
    out = tmp_path / "s.csv"
    s = procs.scheduler("s1")
    procs.worker(s.address, "w1")
    p = procs.sweep(out, "--scheduler", s.address, "--connect-timeout", "5", name="lost")
    wait_for(lambda: n_rows(out) >= 1, WAIT, "a row", p)
    procs.kill(s)
    assert p.wait(timeout=WAIT) == 3
    err = one_line_error(p)
    assert "lost the scheduler" in err and "rerun" in err
    k = n_rows(out)
    assert 1 <= k < N_POINTS
    for q in list(procs.started):
        if q is not p:
            procs.kill(q)
    s2 = procs.scheduler("s2")
    procs.worker(s2.address, "w2")
    p2 = procs.sweep(out, "--scheduler", s2.address, name="rerun")
    assert p2.wait(timeout=WAIT) == 0, p2.err_path.read_text()
    assert table(out) == reference


# ---------------------------------------------------------------- an output that cannot be written

def test_unwritable_out_exits_2_before_any_run(tmp_path, monkeypatch, capsys):
    import distributed

    def no_cluster(*a, **k):
        raise AssertionError("a cluster was started")

    monkeypatch.setattr(distributed, "LocalCluster", no_cluster)
    monkeypatch.setattr(distributed, "Client", no_cluster)
    afile = tmp_path / "afile"
    afile.write_text("x")
    (tmp_path / "adir").mkdir()
    for out, msg in ((afile / "r.csv", "is not a folder"), (afile / "r.parquet", "is not a folder"),
                     (tmp_path / "adir", "is a folder")):
        rc = main(["sweep", *GRID, "--out", str(out)])
        err = capsys.readouterr().err
        assert rc == 2 and err.startswith("error: ") and msg in err and err.count("\n") == 1, err


def _limit_fsize(n):
    def pre():
        import resource
        resource.setrlimit(resource.RLIMIT_FSIZE, (n, n))
    return pre


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_file_size_limit_at_start_exits_2(tmp_path, suffix):
    out = tmp_path / f"f{suffix}"
    # stderr to a pipe: under the limit a file could not take the message either
    p = subprocess.run([sys.executable, "-m", "wetgran", "sweep", *GRID, "--out", str(out)], cwd=ROOT,
                       capture_output=True, text=True, timeout=WAIT, preexec_fn=_limit_fsize(0),
                       start_new_session=True)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "Traceback" not in p.stderr, p.stderr
    assert p.stderr.startswith("error: cannot write --out")
    assert not out.exists() and not (tmp_path / f"f{suffix}.tmp").exists()


_MIDWAY = """
import resource, sys
from wetgran.sweep.engine import SweepAborted, expand_grid, run_sweep
out, limit = sys.argv[1], int(sys.argv[2])
pts = expand_grid({"phi": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], "temperature": [1.0, 2.0]}, task="_echo")
resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
try:
    run_sweep(pts, out, "_echo", n_workers=1, processes=False, progress=False)
except SweepAborted as exc:
    print(exc, file=sys.stderr)
    sys.exit(3)
"""


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_file_size_limit_midway_loses_no_row(tmp_path, procs, client, suffix):
    out = tmp_path / f"m{suffix}"
    pts = expand_grid({"phi": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], "temperature": [1.0, 2.0]}, task="_echo")
    run_sweep(pts[:3], str(out), "_echo", client=client, progress=False)
    before = table(out)
    room = 400 if suffix == ".csv" else 60   # a few more CSV rows; Parquet compresses well
    p = procs.start([sys.executable, "-c", _MIDWAY, str(out), str(out.stat().st_size + room)], "midway")
    assert p.wait(timeout=WAIT) == 3, p.err_path.read_text()
    assert "cannot write" in p.err_path.read_text()
    after = table(out)                       # valid, with every row written before
    k = len(after)
    assert {key: after[key] for key in before} == before and 3 <= k < len(pts)
    if suffix == ".csv":
        assert read_csv_rows(str(out))[3] == 0   # no torn row
    res = run_sweep(pts, str(out), "_echo", client=client, progress=False)
    assert (res.ok, res.skipped) == (len(pts) - k, k)
    assert sorted(table(out)) == sorted(point_key(q, "_echo") for q in pts)

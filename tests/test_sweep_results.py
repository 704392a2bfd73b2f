"""Sweep results as CSV or Parquet: both resumable, load_results reads either.

References: the rows written (values and types must come back as given); the resume rule
of the CSV writer (finished keys skipped, failed ones rerun) applied to Parquet.  The
machinery runs the stand-in ``_echo`` task (not a simulation).
"""
import math

import pandas as pd
import pytest

from wetgran.sweep import expand_grid, load_results, run_sweep
from wetgran.sweep.results import ParquetResultWriter


def test_parquet_writer_types_widening_and_replacement(tmp_path):
    p = str(tmp_path / "r.parquet")
    w = ParquetResultWriter(p)
    w.add({"key": "a", "status": "ok", "x": 1.5, "n": 3, "dry": True, "label": "lattice"})
    w.add({"key": "b", "status": "error", "error": "boom", "x": float("nan")})
    w.add({"key": "c", "status": "ok", "x": 2.0, "extra": "1 2 3", "mixed": 1})
    w.add({"key": "d", "status": "ok", "x": 3.0, "mixed": "one"})     # a column of int and str
    df = load_results(p)
    assert list(df["key"]) == ["a", "b", "c", "d"]
    assert df["x"].dtype == float and math.isnan(df["x"][1]) and df["x"][0] == 1.5
    assert df["n"][0] == 3 and df["dry"][0] is True or df["dry"][0] == True  # noqa: E712
    assert df["label"][0] == "lattice" and df["extra"][2] == "1 2 3"
    assert list(df["mixed"][2:]) == ["1", "one"]   # stored as strings, not lost
    assert ParquetResultWriter(p).done_keys() == {"a", "c", "d"}
    w2 = ParquetResultWriter(p)
    w2.add({"key": "b", "status": "ok", "x": 4.0})  # a rerun replaces the failed row
    df = load_results(p)
    assert len(df) == 4 and df.set_index("key")["x"]["b"] == 4.0
    assert not (tmp_path / "r.parquet.tmp").exists()


def test_bad_parquet_files_are_refused(tmp_path):
    bad = tmp_path / "bad.parquet"
    bad.write_text("not parquet")
    with pytest.raises(ValueError, match="not a Parquet file"):
        ParquetResultWriter(str(bad))
    other = tmp_path / "other.parquet"
    pd.DataFrame({"a": [1]}).to_parquet(other)
    with pytest.raises(ValueError, match="no key/status"):
        ParquetResultWriter(str(other))


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_sweep_resumes_in_either_format(tmp_path, client, suffix):
    out = str(tmp_path / f"s{suffix}")
    pts = expand_grid({"phi": [0.1, 0.2, 0.3], "temperature": [1.0, 2.0]}, task="_echo")
    res = run_sweep(pts, out, "_echo", client=client, progress=False)
    assert (res.ok, res.skipped, res.failed) == (6, 0, 0)
    pts2 = pts + [{"phi": 0.4, "temperature": 1.0}, {"phi": 0.5, "temperature": 1.0, "fail": True}]
    res = run_sweep(pts2, out, "_echo", client=client, progress=False)
    assert (res.ok, res.skipped, res.failed) == (1, 6, 1)
    res = run_sweep(pts2, out, "_echo", client=client, progress=False)
    assert (res.ok, res.skipped, res.failed) == (0, 7, 1)
    df = load_results(out)
    assert len(df) == 8 and (df["status"] == "ok").sum() == 7
    ok = df[df["status"] == "ok"]
    assert all(ok["x"] == ok["phi"] * ok["temperature"])
    if suffix == ".parquet":
        import pyarrow.parquet as pq
        assert pq.read_table(out).num_rows == 8   # a real Parquet file


def test_throttled_rewrites_lose_nothing_at_close(tmp_path, monkeypatch):
    from wetgran.sweep import results
    monkeypatch.setattr(results, "REWRITE_ALL_ROWS", 2)
    monkeypatch.setattr(results, "REWRITE_INTERVAL", 1e9)
    p = str(tmp_path / "t.parquet")
    w = ParquetResultWriter(p)
    for k in range(5):
        w.add({"key": f"k{k}", "status": "ok", "x": float(k)})
    assert len(load_results(p)) == 2     # the rows after the second wait for close()
    w.close()
    assert list(load_results(p)["x"]) == [0.0, 1.0, 2.0, 3.0, 4.0]

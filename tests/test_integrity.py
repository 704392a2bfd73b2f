"""The long-run integrity check (validation/integrity.py) on a short run of the same code.

References: exact identities of the engine's bookkeeping (events = sum of the per-type counts,
bridges = start + formations - ruptures, E_total constant up to round-off, no overlap beyond
round-off) and bitwise determinism (a run continued from its middle GSD frame ends in the same
state; a run killed between a row and its checkpoint resumes to the same rows).
"""
import csv

import pytest

from validation import integrity


@pytest.fixture
def small(tmp_path, monkeypatch):
    monkeypatch.setattr(integrity, "STATE", dict(integrity.STATE, n=300))
    monkeypatch.setattr(integrity, "TOTAL_EVENTS", 40_000)
    monkeypatch.setattr(integrity, "CHUNK_EVENTS", 10_000)
    monkeypatch.setattr(integrity, "MID", 20_000)
    for name, rel in (("ROWS", "raw/integrity.csv"), ("CHECKPOINT", "ckpt.npz"), ("MID_GSD", "mid.gsd"),
                      ("SUMMARY", "integrity.json")):
        monkeypatch.setattr(integrity, name, tmp_path / rel)
    return tmp_path


def _rows(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def test_identities_hold_and_the_middle_restart_is_bitwise(small):
    assert integrity.run()
    rows = _rows(integrity.ROWS)
    assert [int(r["events_done"]) for r in rows] == [10_000, 20_000, 30_000, 40_000]
    assert all(int(r["events_identity"]) == 0 and int(r["bonds_identity"]) == 0 for r in rows)
    assert all(float(r["max_overlap"]) < 1e-9 for r in rows)
    assert all(abs(float(r["energy_error_rel"])) < 1e-10 for r in rows)
    restart = integrity.restart_check()
    assert restart["restart_bitwise"] and restart["restart_arrays_compared"] > 5
    s = integrity.summary(restart)
    assert s["events"] == 40_000 and s["calls"] == 4 and s["restart_bitwise"]


def test_a_kill_between_row_and_checkpoint_resumes_to_the_same_rows(small, monkeypatch):
    assert integrity.run()
    full = _rows(integrity.ROWS)
    for p in (integrity.ROWS, integrity.CHECKPOINT):
        p.unlink()
    saves = []
    real = integrity._save

    def dying_save(sim, call):
        if call == 3:
            raise KeyboardInterrupt       # the row of call 3 is written, its checkpoint is not
        saves.append(call)
        real(sim, call)

    monkeypatch.setattr(integrity, "_save", dying_save)
    with pytest.raises(KeyboardInterrupt):
        integrity.run()
    assert len(_rows(integrity.ROWS)) == 3 and saves == [1, 2]
    monkeypatch.setattr(integrity, "_save", real)
    assert integrity.run()
    again = _rows(integrity.ROWS)
    keys = [k for k in integrity.FIELDS if k != "wall_s"]
    assert [[r[k] for k in keys] for r in again] == [[r[k] for k in keys] for r in full]

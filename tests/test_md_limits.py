"""Hard limits (wetgran.md.limits): every entry point refuses what this machine cannot give.

References: the estimates' own formulas in wetgran.md.limits (memory = BASE + N x
BYTES_PER_PARTICLE against two thirds of the RAM, here fixed to 24 GiB through
WETGRAN_MEMORY_GIB so that the cases do not depend on the machine; time = events /
EVENT_RATE against one day),
so each case is chosen one clear step beyond (or within) a limit.  No timing asserts: the
point is that the refusal happens before anything is allocated or run (the messages and
exit codes are checked; a run would take hours).
"""
import subprocess
import sys

import pytest

from wetgran.md import Simulation, limits
from wetgran.sweep import GridError, expand_grid, run_sweep


@pytest.fixture(autouse=True)
def machine_24gib(monkeypatch):
    # (inherited by the command-line subprocesses below)
    monkeypatch.setenv(limits.MEMORY_ENV, "24")
    monkeypatch.setenv(limits.CORES_ENV, "2")


def test_memory_limit_is_the_budget():
    n = limits.max_n()
    assert limits.memory_bytes(n) <= limits.memory_budget_bytes() < limits.memory_bytes(n + 1)
    assert limits.memory_budget_bytes() == pytest.approx(16 * 2**30)
    limits.check_memory(n)
    with pytest.raises(limits.LimitError, match=rf"n = {n + 1} needs .* GiB .* n must be <= {n}"):
        limits.check_memory(n + 1)
    assert limits.max_n(2) < n / 2   # concurrent sweep workers share the budget
    assert 1e6 < n < 1e8             # the 24 GiB machine: millions of discs, not hundreds of millions


def test_limits_come_from_the_machine_with_overrides(monkeypatch):
    import os

    monkeypatch.delenv(limits.MEMORY_ENV)
    monkeypatch.delenv(limits.CORES_ENV)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert limits.machine_cores() == cores
    with open("/proc/meminfo") as fh:
        total = next(float(line.split()[1]) for line in fh if line.startswith("MemTotal:")) / 2**20
    assert 0 < limits.machine_memory_gib() <= total * (1 + 1e-12)
    # the argument wins over the environment, the environment over the machine
    monkeypatch.setenv(limits.MEMORY_ENV, "3")
    monkeypatch.setenv(limits.CORES_ENV, "64")
    assert limits.machine_memory_gib() == 3.0 and limits.machine_cores() == 64
    assert limits.machine_memory_gib(48) == 48.0 and limits.machine_cores(4) == 4
    assert limits.max_n(memory_gib=48) > 2 * limits.max_n() > 0
    n = limits.max_n()
    with pytest.raises(limits.LimitError, match=rf"^n = {n + 1} needs .* 2 GiB a run may use .*\(3 GiB RAM, "
                                                rf"shared; WETGRAN_MEMORY_GIB overrides\): n must be <= {n}$"):
        limits.check_memory(n + 1)
    limits.check_memory(n + 1, memory_gib=4)
    with pytest.raises(limits.LimitError, match=r"\(64 cores\)"):
        limits.check_run(1000, events=1e15)
    for bad in ("0", "-2", "many", "nan"):
        monkeypatch.setenv(limits.MEMORY_ENV, bad)
        with pytest.raises(ValueError, match=r"^WETGRAN_MEMORY_GIB: the memory in GiB must be a positive number"):
            limits.machine_memory_gib()
    with pytest.raises(ValueError, match=r"^cores: the number of cores must be a positive integer"):
        limits.machine_cores(0)


def test_time_limit_is_one_day_of_events():
    ok = limits.MAX_RUN_SECONDS * limits.EVENT_RATE * 0.99
    limits.check_run(1000, events=ok)
    with pytest.raises(limits.LimitError, match=r"^events: .* more than the 24 h"):
        limits.check_run(1000, events=ok * 1.1)
    # time-based runs: converted with the lower bound of the event rate
    t_bad = 1.1 * limits.MAX_RUN_SECONDS * limits.EVENT_RATE / limits.events_per_time_min(1000, 0.5, 1.0)
    with pytest.raises(limits.LimitError, match=r"^time: "):
        limits.check_run(1000, 0.5, 1.0, time=t_bad)
    # events limit first: the shorter of the two counts
    limits.check_run(1000, 0.5, 1.0, events=1000, time=t_bad)


def test_simulation_refuses_before_allocating():
    with pytest.raises(limits.LimitError, match=r"n = 100000000 needs about 100 GB"):
        Simulation(n=100_000_000)
    sim = Simulation(n=64, phi=0.3, seed=1)
    sim.run(events=2000)
    with pytest.raises(ValueError, match=r"^events: "):
        sim.run(events=10**13)
    with pytest.raises(ValueError, match=r"^time: "):
        sim.run(time=1e12)
    with pytest.raises(ValueError, match=r"^time: "):
        sim.advance(1e12)
    assert sim.run(events=100) == 100   # still usable


@pytest.mark.parametrize("argv, word", [
    (["md", "--n", "100000000"], "n = 100000000"),
    (["md", "--n", "1000", "--events", "100000000000000"], "events: "),
    (["md", "--n", "1000", "--equilibrate-events", "100000000000000"], "equilibrate_events: "),
    (["sweep", "--phi", "0.5", "--temperature", "1", "--n", "100000000", "--no-progress"], "n = 100000000"),
    (["sweep", "--phi", "0.5", "--temperature", "1", "--events", "100000000000000"], "events: "),
])
def test_cli_exits_2_with_one_line(argv, word):
    r = subprocess.run([sys.executable, "-m", "wetgran"] + argv, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and word in lines[0], r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_sweep_grid_and_run_sweep_limits(tmp_path):
    with pytest.raises(GridError, match=r"n = 100000000"):
        expand_grid({"phi": [0.5]}, {"n": 100_000_000})
    with pytest.raises(GridError, match=r"^events: "):
        expand_grid({"phi": [0.5]}, {"events": 10**14})
    with pytest.raises(GridError, match=r"^measure_time: "):
        expand_grid({"phi": [0.5]}, {"measure_time": 1e12})
    # two workers of 9e6 discs do not fit together (one does): refused before the file is touched
    n = int(0.55 * limits.max_n())
    pts = expand_grid({"seed": [0, 1]}, {"n": n, "phi": 0.3, "events": 10, "blocks": 2, "equilibrate": 0})
    out = tmp_path / "s.csv"
    with pytest.raises(GridError, match=r"x 2 workers"):
        run_sweep(pts, str(out), n_workers=2, progress=False)
    assert not out.exists()
    # each run under a day, all together more than a week on 2 workers
    ev = int(0.8 * limits.MAX_RUN_SECONDS * limits.EVENT_RATE)
    pts = expand_grid({"seed": list(range(20))}, {"n": 256, "events": ev})
    with pytest.raises(GridError, match=r"^grid: 20 runs .* more than the 7 days"):
        run_sweep(pts, str(out), n_workers=2, progress=False)

"""GSD trajectories: write, read back, g(r), restart.

References: the engine's own arrays (positions, bonds) for the read-back; the engine's
g_of_s on the same configurations for freud's RDF (two independent pair counters must
agree); the in-memory bitwise restart (Simulation.from_state) for the GSD restart.
"""
import numpy as np
import pytest

gsd_hoomd = pytest.importorskip("gsd.hoomd")

from wetgran.md import Simulation  # noqa: E402


@pytest.fixture(scope="module")
def wet():
    sim = Simulation(n=200, phi=0.4, temperature=0.3, seed=3)
    sim.run(events=20_000)
    return sim


def _engine_centred(sim):
    st = sim.state()
    L = np.array(sim.box)
    return (np.mod(st["pos"], L) - L / 2).astype(np.float32)


def test_write_and_read_back(tmp_path, wet):
    p = str(tmp_path / "t.gsd")
    sims = [Simulation.from_state(wet.state())]
    sims[0].write_gsd(p, mode="w")
    expected = [(_engine_centred(sims[0]), sims[0].bond_pairs(), sims[0].state())]
    sims[0].run(events=3000)
    sims[0].write_gsd(p, state=False)
    expected.append((_engine_centred(sims[0]), sims[0].bond_pairs(), sims[0].state()))
    with gsd_hoomd.open(p, "r") as f:
        assert len(f) == 2
        for fr, (pos, bonds, st) in zip(f, expected):
            Lx, Ly = wet.box
            assert np.allclose(fr.configuration.box, [Lx, Ly, 0, 0, 0, 0], rtol=1e-7, atol=0)
            assert fr.configuration.dimensions == 2
            assert fr.particles.N == wet.n and list(fr.particles.types) == ["disc"]
            assert np.array_equal(fr.particles.position[:, :2], pos) and not fr.particles.position[:, 2].any()
            assert np.all(np.abs(fr.particles.position[:, :2]) <= np.array([Lx, Ly], np.float32) / 2)
            assert len(bonds) > 0 and fr.bonds.N == len(bonds)
            assert np.array_equal(fr.bonds.group.astype(np.int64), bonds)
            assert list(fr.bonds.types) == ["bridge"]
            assert np.array_equal(fr.particles.diameter, st["diam"].astype(np.float32))
            assert np.array_equal(fr.particles.velocity[:, :2], st["vel"].astype(np.float32))
            assert np.array_equal(fr.log["wetgran/position"], np.mod(st["pos"], np.array(wet.box)))
            assert fr.configuration.step == st["cnt"][12]
        assert f[0].log["wetgran/has_state"][0] == 1 and f[1].log["wetgran/has_state"][0] == 0


def test_freud_rdf_agrees_with_engine_g_of_s(tmp_path):
    # monodisperse dry discs: r = 1 + s, so freud's g(r) and the engine's g(s) bin the same pairs
    sim = Simulation(n=400, phi=0.3, dry=True, delta=0.0, temperature=1.0, seed=5)
    sim.run(events=20_000)
    p = str(tmp_path / "rdf.gsd")
    bins, s_max, frames = 12, 0.3, 25
    g_eng = np.zeros(bins)
    for k in range(frames):
        sim.advance(0.4)
        sim.write_gsd(p, state=False)
        g_eng += sim.g_of_s(s_max=s_max, bins=bins)[1] / frames
    import freud
    rdf = freud.density.RDF(bins=bins, r_max=1.0 + s_max, r_min=1.0)
    with gsd_hoomd.open(p, "r") as f:
        assert len(f) == frames
        for fr in f:
            box = freud.box.Box.from_box(fr.configuration.box, dimensions=2)
            rdf.compute(system=(box, fr.particles.position), reset=False)
    # errors: Poisson on the pair counts of each bin (unordered pairs = freud's ordered / 2)
    pairs = rdf.bin_counts / 2.0
    assert pairs.min() > 100
    err = rdf.rdf / np.sqrt(pairs)
    assert np.all(np.abs(rdf.rdf - g_eng) < 3 * err)
    # the same configurations, so the same pairs: freud normalises with N^2 pair slots (its
    # RDF of N = 400 points is 399/400 of the engine's exact N(N-1)); float32 positions may
    # move a pair across a bin edge (one pair in ~500 per bin = 2e-3)
    n = sim.n
    assert np.max(np.abs(rdf.rdf * n / (n - 1) / g_eng - 1.0)) < 2e-3
    assert g_eng[0] > 1.5  # sanity: contact peak of the dense-ish fluid


def test_gsd_restart_continues_the_same_trajectory(tmp_path, wet):
    p = str(tmp_path / "r.gsd")
    a = Simulation.from_state(wet.state())
    a.write_gsd(p, mode="w")
    mem = Simulation.from_state(a.state())
    disk = Simulation.from_gsd(p)
    for s in (a, mem, disk):
        s.run(events=30_000)
    sa, sm, sd = a.state(), mem.state(), disk.state()
    for k in sa:
        assert np.array_equal(sa[k], sm[k]), k
        assert np.array_equal(sa[k], sd[k]), k
    assert a.observables()["pressure"] == disk.observables()["pressure"]
    assert a.time == disk.time and a.observables()["thermostat_kicks"] > 0


def test_light_frame_rebuilds_the_physical_state(tmp_path, wet):
    p = str(tmp_path / "l.gsd")
    a = Simulation.from_state(wet.state())
    a.write_gsd(p, mode="w", state=False)   # frame 0 carries the state all the same
    assert Simulation.from_gsd(p).init_method == "restored from GSD (bitwise)"
    a.run(events=2000)
    a.write_gsd(p, state=False)
    b = Simulation.from_gsd(p)
    assert b.init_method == "rebuilt from GSD"
    assert np.array_equal(b.state()["pos"], np.mod(a.state()["pos"], np.array(a.box)))
    assert np.array_equal(b.bond_pairs(), a.bond_pairs()) and np.array_equal(b.bond_steps(), a.bond_steps())
    assert (b.s_crit, b.n_steps, b.dry, b.temperature_target, b.time) == (a.s_crit, a.n_steps, a.dry,
                                                                            a.temperature_target, a.time)
    b.run(events=20_000)
    o = b.observables()
    assert o["max_overlap"] < 1e-9 and o["thermostat_kicks"] > 0


def test_foreign_gsd_file_needs_the_model(tmp_path):
    # a file as another program writes it: schema fields only, no log/wetgran
    p = str(tmp_path / "foreign.gsd")
    fr = gsd_hoomd.Frame()
    fr.configuration.box = [10.0, 10.0, 0, 0, 0, 0]
    fr.configuration.dimensions = 2
    x = np.arange(25) % 5 * 2.0 - 4.5
    y = np.arange(25) // 5 * 2.0 - 4.5
    fr.particles.N = 25
    fr.particles.position = np.stack([x, y, np.zeros(25)], 1).astype(np.float32)
    fr.particles.velocity = np.random.default_rng(1).normal(size=(25, 3)).astype(np.float32)
    fr.particles.diameter = np.ones(25, np.float32)
    with gsd_hoomd.open(p, "w") as f:
        f.append(fr)
    sim = Simulation.from_gsd(p, dry=True, free_cooling=True)
    assert sim.n == 25 and sim.box == (10.0, 10.0) and sim.dry
    assert sim.run(events=1000) == 1000


def test_bad_requests(tmp_path, wet):
    p = str(tmp_path / "b.gsd")
    with pytest.raises(ValueError, match="path"):
        Simulation.from_gsd(p)
    wet.write_gsd(p, mode="w")
    with pytest.raises(ValueError, match=r"frame must be in \[-1, 0\]"):
        Simulation.from_gsd(p, frame=3)
    with pytest.raises(ValueError, match="overrides"):
        Simulation.from_gsd(p, temperature=2.0)
    with pytest.raises(ValueError, match="mode"):
        wet.write_gsd(p, mode="x")
    # a file whose frame 0 has no engine state cannot take one later (gsd fills keys from frame 0)
    q = str(tmp_path / "light0.gsd")
    fr = gsd_hoomd.Frame()
    fr.configuration.box = [10.0, 10.0, 0, 0, 0, 0]
    fr.particles.N = 1
    with gsd_hoomd.open(q, "w") as f:
        f.append(fr)
    with pytest.raises(ValueError, match="state: frame 0"):
        wet.write_gsd(q)


def _md(argv, capsys):
    import argparse
    from wetgran.md import cli
    p = argparse.ArgumentParser(prog="wetgran")
    cli.register(p.add_subparsers(dest="command", required=True))
    args = p.parse_args(["md"] + argv)
    assert args.func(args) == 0
    return capsys.readouterr().out


def test_cli_gsd_every_and_restart(tmp_path, capsys):
    p = str(tmp_path / "cli.gsd")
    base = ["--n", "100", "--phi", "0.35", "--temperature", "0.3", "--seed", "4", "--equilibrate-events", "2000"]
    _md(base + ["--time", "1.0", "--events", "10000000", "--gsd", p, "--gsd-every", "0.25", "--json"], capsys)
    with gsd_hoomd.open(p, "r") as f:
        times = [float(fr.log["wetgran/time"][0]) for fr in f]
        flags = [int(fr.log["wetgran/has_state"][0]) for fr in f]
    # frame 0 at the start of the measurement, then every 0.25 until 1.0 (state in the first and last)
    assert len(times) == 5 and np.allclose(np.diff(times), 0.25, rtol=0, atol=1e-9)
    assert flags == [1, 0, 0, 0, 1]
    # reference: the same continuation in-process from the file's last frame
    ref = Simulation.from_gsd(p)
    ref.run(events=0)
    ref.reset_measurements()
    ref.run(events=3000)
    _md(["--restart", p, "--gsd", p, "--events", "3000", "--json"], capsys)
    with gsd_hoomd.open(p, "r") as f:
        assert len(f) == 6
        last = f[-1].log
    st = ref.state()
    for k in ("pos", "vel", "rng", "acc", "cnt", "heap", "etime"):
        assert np.array_equal(last["wetgran/state/" + k], st[k]), k


def test_recorder_keeps_the_last_frames_and_writes_them(tmp_path, wet):
    """TrajectoryRecorder (the live panel's download): ring buffer of light frames; read back
    with gsd.hoomd (reference reader) the positions and bridges are the engine's at each frame."""
    from wetgran.md import TrajectoryRecorder

    sim = Simulation.from_state(wet.state())
    rec = TrajectoryRecorder(max_frames=3)
    expected = []
    for _ in range(5):
        sim.advance(0.5)
        rec.record(sim)
        expected.append((sim.time, _engine_centred(sim), sim.bond_pairs()))
    assert len(rec) == 3 and rec.time_span == pytest.approx(1.0)
    p = str(tmp_path / "rec.gsd")
    assert rec.write(p) == 3
    with gsd_hoomd.open(p, "r") as f:
        assert len(f) == 3
        for fr, (t, pos, bonds) in zip(f, expected[-3:]):
            assert float(fr.log["wetgran/time"][0]) == pytest.approx(t)
            assert np.allclose(fr.particles.position[:, :2], pos, atol=1e-4)
            assert np.array_equal(np.sort(fr.bonds.group, axis=1), np.sort(bonds, axis=1))
            assert int(fr.log["wetgran/has_state"][0]) == 0
    assert rec.to_bytes() == open(p, "rb").read()
    # a light frame restarts statistically: same physical state, same model
    back = Simulation.from_gsd(p)
    assert back.n == sim.n and back.s_crit == sim.s_crit and back.n_steps == sim.n_steps
    assert np.allclose(np.mod(back.state()["pos"], np.array(sim.box)), np.mod(sim.state()["pos"], np.array(sim.box)))
    other = Simulation(n=64, phi=0.3, temperature=0.3, seed=1)
    rec.record(other)                     # another simulation starts afresh
    assert len(rec) == 1
    with pytest.raises(ValueError, match="max_frames"):
        TrajectoryRecorder(0)
    with pytest.raises(ValueError, match="no frames"):
        TrajectoryRecorder(2).write(p)

"""wetgran against DynamO on the same dry-disc trajectory (not a test; needs a DynamO build).

    .venv/bin/python benchmarks/compare_dynamo.py --dynamo /path/to/dynamo/build [--n 4096]

Building DynamO (Debian 12, about 10 minutes on 2 cores): ``apt-get install cmake libeigen3-dev
libbz2-dev libboost-{program-options,filesystem,iostreams,system,test}-dev``; a checkout of DynamO
with its ``extern/stator`` submodule; ``cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && make -C
build -j2 dynarun dynamod``.

DynamO (https://github.com/toastedcrumpets/DynamO, a Release build of ``dynamod`` and
``dynarun``) is a 3D engine; the discs are run in it as an exact monolayer: every sphere at
z = 0 with v_z = 0, in a periodic box of height 4.05 d (DynamO's cell list takes at least four
cells of at least one diameter per dimension), so the trajectory is the 2D one. DynamO sizes its
cells itself (one particle per cell on average over the 3D box: about 1.85 d in the monolayer's
plane); the comparison leaves that as its author set it. Both engines start from the same
state (a wetgran monodisperse dry state at phi, T = 0.5, mixed for 30 collisions per disc),
with no thermostat (NVE), and run the same number of collisions. DynamO counts no cell
transitions (its ``Events`` are the collisions), so wetgran's cell crossings are left out too:
the rate is collisions per CPU second of the engine's process (DynamO: ``getrusage`` of the
child, including reading its XML; wetgran: ``process_time`` around ``run``, JIT compile
excluded). The runs alternate, ``--repeats`` each; the table gives the medians, the
run-to-run range, and the median of the ratios of each wetgran run to the DynamO run before
it. The simulated times per requested collisions agree to a fraction of a per cent (the script
prints both), which checks that the two ran the same physics.
"""
from __future__ import annotations

import argparse
import bz2
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from wetgran.md import Simulation  # noqa: E402

LZ = 4.05


def initial_state(n, phi, seed):
    sim = Simulation(n=n, phi=phi, temperature=0.5, dry=True, seed=seed, free_cooling=True,
                     delta=0.0)
    sim.run(events=30 * n)
    return sim


def write_dynamo_config(sim, folder, dynamod):
    """A dynamod hard-sphere template with wetgran's discs put in (z = 0, v_z = 0)."""
    tmpl = os.path.join(folder, "tmpl.xml")
    subprocess.run([dynamod, "-m", "0", "-C", "2", "-d", "0.5", "-o", tmpl, "--unwrapped"],
                   check=True, capture_output=True)
    if not os.path.exists(tmpl):      # older dynamod writes .bz2 only
        with bz2.open(tmpl + ".bz2") as f, open(tmpl, "wb") as g:
            g.write(f.read())
    tree = ET.parse(tmpl)
    root = tree.getroot()
    snap = sim.snapshot()
    Lx, Ly = snap["box"]
    diam = snap["diameters"]
    if not np.allclose(diam, diam[0]):
        raise SystemExit("the comparison uses monodisperse discs")
    scale = 1.0 / float(diam[0])       # DynamO's length unit: the sphere diameter
    size = root.find("Simulation/SimulationSize")
    size.set("x", repr(float(Lx * scale)))
    size.set("y", repr(float(Ly * scale)))
    size.set("z", repr(LZ))
    for hs in root.iter("Interaction"):
        if hs.get("Type") == "HardSphere":
            hs.set("Diameter", "1")
            hs.set("Elasticity", "1")
    pd = root.find("ParticleData")
    for pt in list(pd):
        pd.remove(pt)
    pos = (snap["positions"] - 0.5 * snap["box"]) * scale
    vel = snap["velocities"] * scale
    for i in range(len(pos)):
        pt = ET.SubElement(pd, "Pt", ID=str(i))
        ET.SubElement(pt, "P", x=repr(float(pos[i, 0])), y=repr(float(pos[i, 1])), z="0")
        ET.SubElement(pt, "V", x=repr(float(vel[i, 0])), y=repr(float(vel[i, 1])), z="0")
    cfg = os.path.join(folder, "config.xml")
    tree.write(cfg)
    return cfg


def run_dynamo(dynarun, cfg, collisions, folder):
    out = os.path.join(folder, "out.xml.bz2")
    data = os.path.join(folder, "data.xml.bz2")
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([dynarun, cfg, "-c", str(collisions), "-o", out, "--out-data-file", data],
                   check=True, capture_output=True)
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    misc = ET.parse(bz2.open(data)).getroot().find("Misc")
    dur = misc.find("Duration")
    return {"cpu_s": cpu, "collisions": int(dur.get("Events")), "time": float(dur.get("Time")),
            "rate": int(dur.get("Events")) / cpu}


def run_wetgran(state, collisions):
    sim = Simulation.from_state(state)
    sim.reset_measurements()
    c0 = time.process_time()
    sim.run(events=int(collisions * 1.32))       # collisions + cell crossings, about
    cpu = time.process_time() - c0
    o = sim.observables()
    return {"cpu_s": cpu, "collisions": o["collisions"], "time": o["time_measured"],
            "rate": o["collisions"] / cpu, "cell_fraction": o["cell_crossings"] / o["events"]}


def _span(runs):
    """The run-to-run range of the rates, as '(lo-hi)'."""
    rates = [r["rate"] for r in runs]
    return f"({min(rates):.2e}-{max(rates):.2e})"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dynamo", required=True, help="the DynamO build folder (dynamod, dynarun)")
    ap.add_argument("--n", default="4096", help="comma-separated disc numbers")
    ap.add_argument("--phi", type=float, default=0.5)
    ap.add_argument("--collisions", type=float, default=None, help="per run (default max(2e6, 200 N))")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    dynamod = os.path.join(a.dynamo, "dynamod")
    dynarun = os.path.join(a.dynamo, "dynarun")
    warm = initial_state(64, a.phi, 0)
    Simulation.from_state(warm.state()).run(events=1000)     # JIT compile outside the timing
    print(f"(load average before: {os.getloadavg()[0]:.1f}; medians of {a.repeats} alternating runs, NVE, phi = {a.phi})\n")
    print("| N | collisions per run | DynamO collisions/CPU-s | wetgran collisions/CPU-s | ratio of medians | median ratio in pairs | simulated time DynamO / wetgran | wetgran cell crossings |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in [int(x) for x in a.n.split(",")]:
        sim = initial_state(n, a.phi, a.seed)
        state = sim.state()
        coll = int(a.collisions or max(2e6, 200 * n))
        with tempfile.TemporaryDirectory() as folder:
            cfg = write_dynamo_config(sim, folder, dynamod)
            dyn, wg = [], []
            for _ in range(a.repeats):
                dyn.append(run_dynamo(dynarun, cfg, coll, folder))
                wg.append(run_wetgran(state, coll))
        # each wetgran run against the DynamO run just before it: a drift of the machine's speed
        # (seen here: 30 % within minutes) cancels in the pair
        pair = statistics.median(w["rate"] / d["rate"] for w, d in zip(wg, dyn))
        rd = statistics.median(r["rate"] for r in dyn)
        rw = statistics.median(r["rate"] for r in wg)
        print(f"| {n} | {coll:.2e} | {rd:.3e} {_span(dyn)} | {rw:.3e} {_span(wg)} | {rw / rd:.2f} "
              f"| {pair:.2f} "
              f"| {dyn[0]['time'] * coll / dyn[0]['collisions']:.3f} / {wg[0]['time'] * coll / wg[0]['collisions']:.3f} "
              f"| {wg[0]['cell_fraction']:.0%} |", flush=True)


if __name__ == "__main__":
    main()

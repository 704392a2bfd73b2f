"""Where a live frame's server time goes at N = 2000 (not a test; prints one line).

    .venv/bin/python benchmarks/frame_split.py

The live panel's frame without a browser: ``advance(0.1)`` (the panel's default MD time per
frame; constant-force bridges with the live n_steps, Andersen rate 1, seed 0, phi 0.8, T 0.3,
s_crit 0.07, polydispersity 0.06), ``snapshot()``, the panel's ``draw`` bookkeeping (colours
and bridges as bytes, compared with what the picture holds; the positions and what changed sent
as one message, ``wgdash.livecanvas``), and building the PATCH-DOC message from the document
events that produced.  Means over 30 frames after 10
warm-up frames.
"""
import os
import sys
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "app"))
import numpy as np  # noqa: E402
from bokeh.document import Document  # noqa: E402
from bokeh.protocol import Protocol  # noqa: E402

from wetgran.md import Simulation  # noqa: E402
from wetgran.tolerances import LIVE_N_STEPS  # noqa: E402
from wgdash.livecanvas import DiscCanvas, as_bytes  # noqa: E402


def main(n=2000, dt=0.1, frames=30, warm=10):
    sim = Simulation(n=n, phi=0.8, temperature=0.3, s_crit=0.07, bridge="constant-force",
                     n_steps=LIVE_N_STEPS, dry=False, delta=0.06, thermostat_rate=1.0, seed=0)
    sim.advance(1.0)
    doc, canvas = Document(), DiscCanvas()
    doc.add_root(canvas.get_root(doc))
    events = []
    doc.on_change(lambda ev: events.append(ev))
    proto = Protocol()
    sent = {"colours": None, "bonds": None}
    changed = {"colours": 0, "bonds": 0}
    tt = dict.fromkeys(("advance", "snapshot", "draw", "PATCH-DOC"), 0.0)
    for k in range(warm + frames):
        t0 = time.perf_counter()
        sim.advance(dt)
        t1 = time.perf_counter()
        snap = sim.snapshot()
        t2 = time.perf_counter()
        events.clear()
        lab, sizes = snap["cluster_labels"], snap["cluster_sizes"]
        colours = as_bytes(np.where(sizes[lab] > 1, lab % 20 + 1, 0), np.uint8)
        bonds = as_bytes(snap["bridges"], np.uint32)
        now = {}
        for key, v in (("colours", colours), ("bonds", bonds)):
            if v != sent[key]:
                sent[key] = now[key] = v
                changed[key] += k >= warm
        canvas.send_frame(k, snap["positions"], **now)
        t3 = time.perf_counter()
        msg = proto.create("PATCH-DOC", events)
        t4 = time.perf_counter()
        if k >= warm:
            for key, dt_ in zip(tt, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
                tt[key] += dt_
    parts = ", ".join(f"{key} {1e3 * v / frames:.2f}" for key, v in tt.items())
    nbytes = sum(len(b_.to_bytes()) for b_ in msg.buffers)
    print(f"N = {n}, MD time {dt} per frame: {parts} ms per frame; {len(snap['bridges'])} bridges; "
          f"colours changed in {changed['colours']}, bridges in {changed['bonds']} of {frames} frames; "
          f"{len(events)} events, {nbytes} B of buffers in the last message")


if __name__ == "__main__":
    main()

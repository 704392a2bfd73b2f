"""The server's cost of applying one patch from the browser to the dashboard's document,
with Bokeh's deserializer and with ``wgdash._compat.lazy_patch_references`` (the served app's).

    python benchmarks/incoming_patch.py [--repeats 300]

Patches: a source's data set to one number (as the live panel's acknowledgement of a
frame) and a slider's value, the two kinds the browser sends while it plays or a slider
moves.  Prints the median microseconds per ``Document.apply_json_patch`` for each,
alternating the two deserializers in rounds."""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "app"))

from bokeh.document import Document  # noqa: E402
from bokeh.models import ColumnDataSource, Slider  # noqa: E402
from bokeh.protocol import Protocol  # noqa: E402
from panel.io.state import set_curdoc  # noqa: E402

from wgdash import _compat, create_app  # noqa: E402


def _patch(browser, change):
    events = []
    browser.callbacks.on_change(events.append)
    change(browser)
    browser.callbacks.remove_on_change(events.append)
    return Protocol().create("PATCH-DOC", events).payload


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=4)
    a = ap.parse_args(argv)
    doc = Document()
    with set_curdoc(doc):
        create_app().server_doc(doc, title="bench")
    js = doc.to_json()
    server, browser = Document.from_json(js), Document.from_json(js)
    first = lambda d, cls, pred=lambda m: True: next(m for m in d.models if isinstance(m, cls) and pred(m))  # noqa: E731
    patches = {
        "one-number source data (a frame's acknowledgement)":
            _patch(browser, lambda d: setattr(first(d, ColumnDataSource), "data", {"n": [1]})),
        "slider value": _patch(browser, lambda d: setattr(first(d, Slider), "value", 0.21)),
    }
    res = {k: {False: [], True: []} for k in patches}
    for _ in range(a.rounds):
        for lazy in (False, True):
            (_compat.lazy_patch_references if lazy else _compat.eager_patch_references)()
            for k, p in patches.items():
                ts = []
                for _ in range(a.repeats):
                    t0 = time.perf_counter()
                    server.apply_json_patch(p)
                    ts.append(time.perf_counter() - t0)
                res[k][lazy].append(statistics.median(ts))
    _compat.eager_patch_references()
    print(f"dashboard document: {len(server.models)} models; median us per apply_json_patch "
          f"({a.rounds} alternating rounds of {a.repeats})")
    print("| patch | Bokeh's deserializer | lazy_patch_references | ratio |\n|---|---:|---:|---:|")
    for k in patches:
        e, z = 1e6 * statistics.median(res[k][False]), 1e6 * statistics.median(res[k][True])
        print(f"| {k} | {e:.0f} | {z:.0f} | {z / e:.2f} |")


if __name__ == "__main__":
    main()

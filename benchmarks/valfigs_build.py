"""Build time of each live figure of the Validation tab (app/wgdash/valfigs.py; not a test).

    .venv/bin/python benchmarks/valfigs_build.py [REPS]

Prints the import of the module (HoloViews and its Bokeh backend, Panel already loaded), then per figure the median
over REPS (default 5) of its data and theory (the loaders and the cached theory: the first pass
fills the caches) and of HoloViews' rendering into a Bokeh figure, which each browser session
pays; and, for scale, the same isotherm figure drawn with Bokeh directly (the glyphs HoloViews
makes: two multi-lines, a whisker, a scatter with a hover tool).  The theory's Maxwell binodal
(``valfigs.theory_binodals``) is timed once.  Ends with the load average (os.getloadavg).
"""
from __future__ import annotations

import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "app"))

import panel  # noqa: E402,F401  (the app has Panel and Bokeh loaded before the tab imports valfigs)

t0 = time.perf_counter()
from wgdash import valfigs as vf  # noqa: E402
IMPORT_S = time.perf_counter() - t0


def plain_bokeh_isotherms(table):
    """The isotherm figure of ``table`` drawn with Bokeh alone (for the comparison only)."""
    from bokeh.models import ColumnDataSource, HoverTool, Whisker
    from bokeh.plotting import figure

    import wetgran as wg
    from wgdash import theory as th

    fig = figure(width=vf.WIDTH, height=vf.HEIGHT, y_axis_type="log", title=table)
    groups = vf.isotherm_groups(table)
    for conv, dash in vf.READINGS:
        xs, ys, cs = [], [], []
        for i, (_, tx, _) in enumerate(groups):
            c = th.isotherm_selected(vf.S_CRIT, conv, False, th.snap(wg.reading(conv).theory_temperature(tx), 1e-4, 1e-4, 1e3))
            xs.append(c["phi"]), ys.append(c["P"]), cs.append(vf.COLORS[i])
        fig.multi_line(xs="xs", ys="ys", line_color="c", line_dash=dash, source=ColumnDataSource({"xs": xs, "ys": ys, "c": cs}))
    rows = [(i, r) for i, (_, _, g) in enumerate(groups) for r in g if r["P"] > 0]
    src = ColumnDataSource({"phi": [r["phi"] for _, r in rows], "P": [r["P"] for _, r in rows],
                            "lo": [r["P"] - min(r["P_err"], 0.9 * r["P"]) for _, r in rows],
                            "hi": [r["P"] + r["P_err"] for _, r in rows], "c": [vf.COLORS[i] for i, _ in rows],
                            "a": [1.0 if vf.steady(r) else 0.0 for _, r in rows],
                            **{k: [str(r[k]) for _, r in rows] for k, _ in vf.HOVER}})
    fig.add_layout(Whisker(base="phi", lower="lo", upper="hi", source=src, line_color="c"))
    pts = fig.scatter("phi", "P", source=src, line_color="c", fill_color="c", fill_alpha="a", size=8)
    fig.add_tools(HoverTool(renderers=[pts], tooltips=[(t, f"@{k}") for k, t in vf.HOVER]))
    return fig


def main(reps=5):
    print(f"import valfigs (HoloViews, Bokeh backend): {IMPORT_S:.2f} s")
    specs = [(name, build) for studies in vf.LIVE.values() for name, build in studies]
    specs.append(("val_phase", lambda folder: vf.phase_figure(folder)[0]))
    for name, build in specs:
        data, render = [], []
        for _ in range(reps + 1):
            t = time.perf_counter()
            obj = build(None)
            t1 = time.perf_counter()
            vf.render(obj, name)
            data.append(t1 - t), render.append(time.perf_counter() - t1)
        print(f"{name:18s} first data+theory {data[0]:5.2f} s, then {statistics.median(data[1:]):5.3f} s; "
              f"render median {statistics.median(render[1:]):5.3f} s (min {min(render[1:]):5.3f})")
    plain = []
    for _ in range(reps):
        t = time.perf_counter()
        plain_bokeh_isotherms("s5_hot.csv")
        plain.append(time.perf_counter() - t)
    print(f"s5_hot isotherms with Bokeh alone (data, theory and figure): median {statistics.median(plain):5.3f} s")
    t = time.perf_counter()
    b = vf.theory_binodals()
    print(f"theory Maxwell binodal ({', '.join(b) or 'no reading'}): {time.perf_counter() - t:.1f} s")
    print("load average (1, 5, 15 min): " + ", ".join(f"{x:.2f}" for x in os.getloadavg()) + f"; {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)

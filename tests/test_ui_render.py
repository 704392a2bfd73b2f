"""What keeps the dashboard's redraws cheap, tested without a browser: axis ranges fitted on
the server, text-only HTML updates, legend proxies, overlay-level state marks, and one
update per interaction (docs/performance-app.md explains each one's measured effect)."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from bokeh.document import Document
from bokeh.models import Range1d

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "app"))

from wgdash import plots  # noqa: E402
from wgdash._compat import TextHTML  # noqa: E402
from wgdash.plots import EOSPlots, StickyRange, nice_bounds  # noqa: E402


# ---------------------------------------------------------------- nice_bounds
@pytest.mark.parametrize("lo,hi,expected", [
    (0.31, 0.97, (0.2, 1.0)),        # step 0.2 (1-2-5 rule, about five ticks)
    (0.0, 63.2, (0.0, 80.0)),        # step 20
    (0.0, 0.21, (0.0, 0.25)),        # step 0.05
    (-3.3, 1.2, (-4.0, 2.0)),        # step 1
])
def test_nice_bounds_linear(lo, hi, expected):
    a, b = nice_bounds(lo, hi)
    assert (a, b) == pytest.approx(expected)


def test_nice_bounds_log_is_whole_decades():
    assert nice_bounds(3e-3, 2e4, log=True) == pytest.approx((1e-3, 1e5))
    a, b = nice_bounds(2.0, 3.0, log=True)            # inside one decade: still one decade wide
    assert (a, b) == pytest.approx((1.0, 10.0))


@pytest.mark.parametrize("seed", range(5))
def test_nice_bounds_contain_the_data(seed):
    rng = np.random.default_rng(seed)
    for _ in range(200):
        lo = rng.uniform(-100, 100)
        hi = lo + 10.0 ** rng.uniform(-6, 3)
        a, b = nice_bounds(lo, hi)
        assert a <= lo + 1e-12 * abs(lo) and hi <= b + 1e-12 * abs(hi)
        assert (b - a) <= 12 * (hi - lo)          # never absurdly wide
        x, y = 10.0 ** rng.uniform(-8, 2), 0.0
        y = x * 10.0 ** rng.uniform(0.01, 6)
        a, b = nice_bounds(x, y, log=True)
        assert a <= x and y <= b and math.log10(a).is_integer() and math.log10(b).is_integer()


def test_nice_bounds_degenerate_data_get_a_finite_width():
    a, b = nice_bounds(1.0, 1.0)
    assert a < 1.0 < b and math.isfinite(a) and math.isfinite(b)
    a, b = nice_bounds(0.0, 0.0)
    assert a < 0.0 < b


# ---------------------------------------------------------------- StickyRange
def test_sticky_range_moves_only_when_it_must():
    r = Range1d(0, 1)
    sr = StickyRange(r, fill=0.4)
    assert sr.fit([0.1, 0.9]) and (r.start, r.end) == pytest.approx((0.0, 1.0))
    assert (r.reset_start, r.reset_end) == (r.start, r.end)
    assert not sr.fit([0.2, 0.8])                  # inside and fills 60 %: unchanged
    assert sr.fit([0.2, 1.3])                      # left the range: refitted
    assert r.end >= 1.3
    assert sr.fit([0.50, 0.52])                    # fills < 40 %: refitted around the data
    assert r.start <= 0.50 and r.end >= 0.52 and r.end - r.start < 0.1


def test_sticky_range_ignores_non_finite_and_leaves_user_zoom_alone():
    r = Range1d(0, 1)
    sr = StickyRange(r)
    assert not sr.fit([np.nan, np.inf])            # nothing finite: nothing to fit
    sr.fit([0.0, 10.0])
    r.start, r.end = 2.0, 3.0                      # the user zoomed in the browser
    assert not sr.fit([50.0, 60.0])
    assert (r.start, r.end) == (2.0, 3.0)
    r.start, r.end = r.reset_start, r.reset_end    # ... and pressed reset
    assert sr.fit([50.0, 60.0]) and r.start <= 50.0 <= 60.0 <= r.end


def test_sticky_log_range_uses_positive_values_only():
    r = Range1d(1, 10)
    sr = StickyRange(r, log=True)
    assert sr.fit([-1.0, 0.0, 2e-3, 5e2])
    assert (r.start, r.end) == pytest.approx((1e-3, 1e3))


# ---------------------------------------------------------------- text-only HTML updates
def test_text_html_sends_only_its_text():
    """TextHTML changes `text` and nothing else.  (In the served app Panel's own HTML pane
    also re-sends `stylesheets`, which makes BokehJS lay out the whole page again; that
    needs the server's session state, so test_ui_app checks it on the served page.)"""
    doc = Document()
    pane = TextHTML("<b>a</b>", height=40, stylesheets=["td { color: red; }"])
    model = pane.get_root(doc)
    doc.add_root(model)
    events = []
    doc.on_change(lambda e: events.append(getattr(e, "attr", None)))
    pane.object = "<b>b</b>"
    assert events == ["text"]
    assert "b</b>" in model.text.replace("&lt;", "<").replace("&gt;", ">")
    pane.object = "<b>b</b>"                       # same object: nothing sent
    assert events == ["text"]


# ---------------------------------------------------------------- legends and marks
def _legend_renderers(fig):
    return [r for leg in fig.legend for item in leg.items for r in item.renderers]


def test_legend_entries_use_proxies_that_never_change():
    p = EOSPlots()
    data_sources = set(map(id, p.sources.values())) - {id(p.sources["iso_family_legend"])}
    for name, fig in p.figs.items():
        rs = _legend_renderers(fig)
        assert rs, name
        for r in rs:
            assert id(r.data_source) not in data_sources, (name, r.data_source.name)
            # the proxy finds its real renderer by name in the browser ...
            cbs = r.js_property_callbacks.get("change:visible", [])
            assert len(cbs) == 1, (name, r)
            target = cbs[0].args["name"]
            real = [q for q in fig.renderers if q.name == target]
            assert len(real) == 1, target
            # ... and does not reference it (else the legend would follow its data again)
            assert real[0] not in r.references()
            assert id(real[0].data_source) in data_sources


def test_state_marks_are_on_the_overlay_level():
    """Markers and lines of the selected state are overlays: moving them repaints only the
    overlay layer of figures whose curves did not change."""
    p = EOSPlots()
    marks = ["iso_state", "pd_state", "ks_T_state", "ratio_state", "ks_phi_state", "cl_state"]
    for fig in p.figs.values():
        for r in fig.renderers:
            if getattr(r, "data_source", None) is not None and r.data_source.name in marks:
                assert r.level == plots.MARK == "overlay"
    for span in (p.span_T3, p.span_T4, p.span_s, p.range_box):
        assert span.level == "overlay"


def test_dashboard_fits_ranges_to_what_it_shows():
    from wgdash import create_app

    d = create_app().dash
    S, F = d.plots.sources, d.plots.figs
    iso = np.concatenate([np.concatenate([np.asarray(y) for y in S["iso_family"].data["ys"]]),
                          np.asarray(S["iso_selected"].data["P"])])
    iso = iso[np.isfinite(iso) & (iso > 0)]
    y = F["isotherms"].y_range
    assert y.start <= iso.min() and iso.max() <= y.end
    g = np.asarray(S["gab"].data["g"])
    assert F["gab"].y_range.start <= g.min() and g.max() <= F["gab"].y_range.end
    ratio = np.asarray(S["ratio_T"].data["ratio"])
    ratio = ratio[np.isfinite(ratio)]
    assert F["ratio"].y_range.start <= min(0.0, ratio.min()) and max(1.0, ratio.max()) <= F["ratio"].y_range.end
    before = (y.start, y.end)
    d.T_w.value = d.T_w.value + 0.01                # a small step keeps the isotherm axis still
    assert (y.start, y.end) == before


# ---------------------------------------------------------------- one update per interaction
class _FakeDoc:
    session_context = True

    def __init__(self):
        self.next_tick = []

    def add_next_tick_callback(self, cb):
        self.next_tick.append(cb)

    def run(self):
        cbs, self.next_tick = self.next_tick, []
        for cb in cbs:
            cb()


def test_value_and_value_throttled_give_one_refined_update():
    from wgdash import create_app

    d = create_app().dash
    fake = _FakeDoc()
    d.doc = fake
    calls = []
    d.update = lambda coarse=False: calls.append(coarse)
    d.request(coarse=True)          # 'value' of a key press
    d.request(coarse=False)         # its 'value_throttled', before the next tick
    fake.run()
    assert calls == [False]
    d.request(coarse=True)          # a drag: a burst of 'value' only
    d.request(coarse=True)
    fake.run()
    assert calls == [False, True]


def test_prefetch_computes_the_neighbouring_s_crit_values():
    import time

    from wgdash import theory as th

    s = 0.093
    keys = th.prefetch_phase(s, "per-dof")
    expected = {(th.snap(s + d * th.S_STEP, th.S_STEP, *th.S_RANGE), "per-dof", False)
                for k in range(1, th.PREFETCH_STEPS + 1) for d in (k, -k)}
    assert set(keys) <= expected and th.PREFETCH_STEPS == 2
    deadline = time.time() + 60
    while time.time() < deadline and not expected <= set(th._PHASE_DONE):
        time.sleep(0.05)
    assert expected <= set(th._PHASE_DONE)
    # what was prefetched is what the dashboard would compute itself
    for key in expected:
        assert th._PHASE_DONE[key]["cp"].T_c == th.phase(*key, 40)["cp"].T_c
    assert th.prefetch_phase(s, "per-dof") == []       # nothing twice
    # the edge of the slider range: neighbours are clamped into it
    keys = th.prefetch_phase(th.S_RANGE[1], "literal")
    assert all(th.S_RANGE[0] <= k[0] <= th.S_RANGE[1] for k in keys)

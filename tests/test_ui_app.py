"""Browser tests of the dashboard (pytest-playwright + Debian chromium against `panel serve`).

Screenshots of the main views are written to test-artifacts/ (git-ignored)."""
from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest
from playwright.sync_api import expect

import pagejs

from test_ui_support import (ARTIFACTS, cds, console_watch, model_prop, open_app, press_slider,
                             readout, settle, show_tab, text_of, wait_changed, wait_true)

pytestmark = pytest.mark.ui

FIGURES = ["fig_isotherms", "fig_phase", "fig_ks_T", "fig_ratio", "fig_ks_phi", "fig_critical_line", "fig_gab"]
CURVES = ["iso_family", "iso_selected", "iso_dry", "iso_ideal", "pd_state", "ks_T", "ratio_T", "ks_phi",
          "ks_phi0", "cl_line", "cl_scaling", "gab"]


@pytest.fixture
def errors(page):
    return console_watch(page, ("error",))


@pytest.fixture
def warnings(page):
    """Console warnings and errors from page load on (BokehJS warns e.g. 'could not set initial ranges')."""
    return console_watch(page, ("warning", "error"))


@pytest.fixture(scope="session")
def browser_context_args(browser_context_args):
    return {**browser_context_args, "viewport": {"width": 1500, "height": 1100}}


class SharedPages:
    """Pages of the app, one per URL query, each opened once per test process for tests that
    leave nothing another could see: the parametrized slider tests, which compare each step with
    the page just before it (``step_pages``), and the tests that only play, pause and read the
    live panel, each restoring what else it changes (``live``).  ``open(query)`` gives
    (page, errors), ``errors()`` the page's console errors since that call."""

    def __init__(self, browser, url, context_args):
        self._browser, self._url, self._args, self._pages = browser, url, context_args, {}

    def open(self, query=""):
        if query not in self._pages:
            ctx = self._browser.new_context(**self._args)
            page = ctx.new_page()
            errors = console_watch(page, ("error",))
            open_app(page, self._url, query)
            self._pages[query] = (ctx, page, errors)
        _, page, errors = self._pages[query]
        since = len(errors)
        return page, lambda: errors[since:]

    def close(self):
        for ctx, _, _ in self._pages.values():
            ctx.close()


@pytest.fixture(scope="module")
def step_pages(browser, app_url, browser_context_args):
    """The slider tests' :class:`SharedPages` (one per test process)."""
    pages = SharedPages(browser, app_url, browser_context_args)
    yield pages
    pages.close()


@pytest.fixture(scope="module")
def live_pages(browser, app_url, browser_context_args):
    """The live-panel tests' :class:`SharedPages` (apart from the slider tests' pages)."""
    pages = SharedPages(browser, app_url, browser_context_args)
    yield pages
    pages.close()


@pytest.fixture
def live(live_pages):
    """(page, errors): the shared page at the default URL, its live panel shown and paused
    (each test that uses it restores the colouring, the marked disc, the window size and any
    replaced method); ``errors()``: its console errors from now on."""
    page, errors = live_pages.open()
    show_tab(page, "Live simulation")
    page.wait_for_selector(".wg-frame", timeout=30_000)
    play = page.locator(".wg-play button").first
    assert (play.text_content() or "").strip() == "Play", "the shared live page is left playing"
    return page, errors


def _tab(page, name):
    show_tab(page, name)


#: the About tab shows its text (which the server writes when the tab is first shown)
JS_ABOUT_SHOWN = pagejs.deep("""() => {
  const e = wgAll().find((x) => x.classList && x.classList.contains('wg-about'));
  return !!e && (e.shadowRoot ? e.shadowRoot.textContent : e.textContent).trim().length > 200;
}""")


def test_page_loads_and_every_plot_renders(read_page):
    page, errors, _, _ = read_page
    page.wait_for_function("() => { const m = Bokeh.documents[0].get_model_by_name('cl_line');"
                           " const d = m.data; const v = d instanceof Map ? d.get('s') : d['s']; return v && v.length > 0; }",
                           timeout=90_000)
    for name in CURVES:
        data = cds(page, name)
        assert data is not None, name
        first = next(iter(data.values()))
        assert len(first) > 0, f"{name} is empty"
    # each figure is in the document and has a drawn canvas
    for fig in FIGURES:
        assert page.evaluate("(n) => !!Bokeh.documents[0].get_model_by_name(n)", fig), fig
    canvases = page.locator("canvas")
    assert canvases.count() >= len(FIGURES)
    ro = readout(page)
    for key in ("phi", "temperature", "s_crit", "g_c", "K_sites", "K", "K_frozen", "g_c_wet", "n_free",
                "n_frozen", "pressure", "pressure_dry"):
        assert key in ro and ro[key] not in ("", "–"), key
    assert float(ro["phi"]) == pytest.approx(0.8)
    page.set_viewport_size({"width": 1500, "height": 2500})   # the template scrolls inside: show it all
    settle(page)
    page.screenshot(path=str(ARTIFACTS / "app-eos.png"), full_page=True)
    page.set_viewport_size({"width": 1500, "height": 1100})
    _tab(page, "Reproduction")
    page.wait_for_selector(".wg-repro-table tr[data-id]", timeout=60_000)
    assert page.locator(".wg-repro-table tr[data-id]").count() >= 5
    page.screenshot(path=str(ARTIFACTS / "app-reproduction.png"), full_page=True)
    _tab(page, "Validation")
    page.wait_for_selector(".wg-val-table tbody tr", timeout=60_000)
    assert page.locator(".wg-val-table").count() >= 4
    assert page.locator(".wg-val-table tbody tr").count() >= 20
    assert "±" in page.locator(".wg-val-table").first.inner_text()
    _tab(page, "About")
    page.wait_for_function(JS_ABOUT_SHOWN, timeout=30_000)       # the server fills it when shown
    settle(page)
    page.screenshot(path=str(ARTIFACTS / "app-about.png"))
    assert not errors, errors


#: (KaTeX elements, display equations, the text of the first display) in the About tab
JS_ABOUT_MATH = pagejs.deep("""() => {
  const e = wgAll().find((x) => x.classList && x.classList.contains('wg-about'));
  if (!e) return [0, 0, ''];
  const r = e.shadowRoot || e;
  const d = r.querySelector('.katex-display .katex-mathml annotation');
  return [r.querySelectorAll('.katex').length, r.querySelectorAll('.katex-display').length, d ? d.textContent : ''];
}""")


def test_about_tab_typesets_its_math_with_katex_from_the_server(read_page, app_url):
    """The About tab's equations are typeset by KaTeX, whose scripts and stylesheet come from
    the server's static files (no CDN, no $ left untypeset)."""
    page, errors, _, requests = read_page
    _tab(page, "About")
    page.wait_for_function(pagejs.deep("""() => {
      const e = wgAll().find((x) => x.classList && x.classList.contains('wg-about'));
      return !!e && !!(e.shadowRoot || e).querySelector('.katex-display'); }"""), timeout=30_000)
    n_math, n_display, pressure = page.evaluate(JS_ABOUT_MATH)
    assert n_math >= 20 and n_display >= 1, (n_math, n_display)
    assert pressure.startswith("P = n_{\\mathrm{free}}"), pressure
    assert "$" not in page.locator(".wg-about").first.inner_text()
    katex = [u for u in requests if "katex" in u.lower()]
    assert any(u.endswith("katex.min.js") for u in katex), katex
    assert all(u.startswith(app_url.rsplit("/", 1)[0] + "/static/") for u in katex), katex
    assert not errors, errors

@pytest.mark.parametrize("slider,key,sources,readout_key", [
    ("wg-slider-T", "PageUp", ["iso_selected", "pd_state", "ratio_state", "ks_T_state"], "temperature"),
    ("wg-slider-phi", "PageDown", ["pd_state", "ks_T", "ratio_T", "gab", "ks_phi_state"], "phi"),
    ("wg-slider-s", "PageUp", ["iso_family", "iso_selected", "pd_spinodal", "ks_phi", "ks_T", "cl_state"], "s_crit"),
])
def test_each_slider_changes_plots_and_readout(step_pages, slider, key, sources, readout_key):
    # per-dof: the reading with a spinodal at s_crit = 0.07, so every listed source must move
    page, errors = step_pages.open("?convention=per-dof")
    url0 = page.url
    before = {n: cds(page, n) for n in sources}
    ro0 = readout(page)
    press_slider(page, slider, key, times=3)
    for n in sources:
        wait_changed(page, lambda n=n: cds(page, n), before[n])
    wait_true(page, lambda: readout(page)[readout_key] != ro0[readout_key], what=readout_key)
    wait_true(page, lambda: readout(page)["pressure"] != ro0["pressure"], what="pressure")
    url_key = readout_key if readout_key != "temperature" else "T"
    wait_true(page, lambda: f"{url_key}=" in page.url and page.url != url0, what="URL")
    assert not errors(), errors()


def test_convention_changes_phase_diagram(page, app_url, errors):
    open_app(page, app_url, "?convention=per-dof&s_crit=0.07")
    assert len(cds(page, "pd_spinodal")["phi"]) > 0
    assert len(cds(page, "pd_critical")["phi"]) == 1
    page.screenshot(path=str(ARTIFACTS / "app-phase-per-dof.png"), full_page=True)
    page.locator(".wg-convention button", has_text="literal").click()
    page.wait_for_function("() => { const d = Bokeh.documents[0].get_model_by_name('pd_spinodal').data;"
                           " const v = d instanceof Map ? d.get('phi') : d['phi']; return v.length === 0; }",
                           timeout=20_000)
    # (each of these may come in a later patch than the spinodal's)
    wait_true(page, lambda: len(cds(page, "pd_critical")["phi"]) == 0, what="no critical point")
    wait_true(page, lambda: "No wet critical point" in model_prop(page, "pd_note", "text"), what="pd_note")
    wait_true(page, lambda: "No wet critical point" in (text_of(page, ".wg-cp") or ""), what=".wg-cp")
    wait_true(page, lambda: "convention=literal" in page.url, what="URL")
    page.screenshot(path=str(ARTIFACTS / "app-phase-literal.png"), full_page=True)
    assert not errors, errors


def test_self_consistent_toggle(page, app_url, errors):
    open_app(page, app_url, "?convention=per-dof&s_crit=0.07")
    info0 = text_of(page, ".wg-cp")
    cl0 = cds(page, "cl_line")
    page.locator(".wg-selfconsistent input").first.click()
    # the self-consistent spinodal and critical line are computed in a worker thread
    new = wait_changed(page, lambda: text_of(page, ".wg-cp"), info0, timeout=60)
    assert "self-consistent" in new and "T_c" in new
    wait_true(page, lambda: readout(page)["self_consistent"] == "yes", what="readout self_consistent")
    wait_changed(page, lambda: cds(page, "cl_line"), cl0, timeout=90)
    wait_true(page, lambda: "self_consistent=true" in page.url, what="URL")
    assert not errors, errors


def test_url_round_trip_and_clamping(page, app_url, errors):
    open_app(page, app_url, "?s_crit=0.1&T=0.5&phi=0.6&convention=literal")
    ro = readout(page)
    assert float(ro["s_crit"]) == pytest.approx(0.1)
    assert float(ro["temperature"]) == pytest.approx(0.5)
    assert float(ro["phi"]) == pytest.approx(0.6)
    assert ro["convention"] == "literal"
    # an invalid shared state is clamped to the theory's domain, and the app says why
    open_app(page, app_url, "?s_crit=0.15&phi=0.01&T=9")
    ro = readout(page)
    assert float(ro["phi"]) >= 0.1266
    assert float(ro["temperature"]) == pytest.approx(2.0)
    assert "clamped" in (text_of(page, ".wg-clamp") or "")
    assert not errors, errors


def test_url_shows_the_slider_values_rounded(page, app_url, errors):
    """After key presses on the sliders the URL's values are the shown ones, not the browser
    slider's float sums (0.30500000000000005 for T = 0.3 plus five steps of 0.001), and no
    URL on the way showed such a sum either (each is a browser history entry: a fix that wrote
    the sum first and then the rounded value would leave the sum in the history)."""
    from urllib.parse import parse_qs, urlparse

    open_app(page, app_url)
    page.evaluate("""() => { window.__wgurls = []; const push = history.pushState;
      history.pushState = function (s, t, u) { window.__wgurls.push(String(u)); return push.apply(this, arguments); }; }""")
    for css, key in (("wg-slider-T", "T"), ("wg-slider-phi", "phi"), ("wg-slider-s", "s_crit")):
        ro0 = readout(page)
        press_slider(page, css, "PageUp")
        press_slider(page, css, "ArrowRight", times=3)
        wait_changed(page, lambda: readout(page), ro0)
        wait_true(page, lambda: key in parse_qs(urlparse(page.url).query), what=f"{key} in the URL")
        shown = {"T": "temperature"}.get(key, key)
        # the URL is written by its own patch, which may come after the readout's (300 ms
        # after it on a busy machine): wait until the two agree
        wait_true(page, lambda: abs(float(parse_qs(urlparse(page.url).query)[key][0])
                                    - float(readout(page)[shown])) < 1e-9, what=f"{key} in the URL as shown")
        text = parse_qs(urlparse(page.url).query)[key][0]
        assert len(text.split(".")[-1]) <= 3, (key, text)      # the sliders' step is 0.001
    urls = page.evaluate("() => window.__wgurls")
    assert len(urls) >= 3, urls
    for u in urls:
        q = parse_qs(urlparse(u).query)
        assert all(len(q[k][0].split(".")[-1]) <= 3 for k in ("T", "phi", "s_crit") if k in q), u
    assert not errors, errors


def test_phi_bound_follows_s_crit(page, app_url, errors):
    open_app(page, app_url, "?s_crit=0.01&phi=0.06")
    press_slider(page, "wg-slider-s", "End")
    wait_true(page, lambda: float(readout(page)["s_crit"]) == pytest.approx(0.15), what="s_crit at its end")
    wait_true(page, lambda: float(readout(page)["phi"]) >= 0.1266, what="phi raised")  # phi_min(0.15) = 0.1267
    wait_true(page, lambda: "φ raised" in (text_of(page, ".wg-clamp") or ""), what="the clamp note")
    assert not errors, errors


def test_csv_download(read_page):
    page, _, _, _ = read_page
    with page.expect_download(timeout=30_000) as dl:
        page.locator(".wg-download a, .wg-download button").first.click()
    path = dl.value.path()
    text = open(path).read()
    assert text.startswith("# wetgran dashboard curves")
    assert "isotherm family" in text and "K_sites vs phi" in text and "g near contact" in text
    assert len(text.splitlines()) > 1000


def _frame(page):
    t = text_of(page, ".wg-frame")
    return int(t) if t is not None else None


def _play_then_pause(page, frames):
    """Play the live panel until ``frames`` more frames are shown, pause it, and wait until
    a frame already on its way when the pause arrived has come."""
    f0 = _frame(page)
    page.locator(".wg-play button").first.click()
    wait_changed(page, lambda: _frame(page) >= f0 + frames, False, timeout=60)
    _pause(page)


def _pause(page):
    """Pause the playing live panel and wait until a frame already on its way has come."""
    page.locator(".wg-play button").first.click()
    wait_true(page, lambda: "paused" in (text_of(page, ".wg-sim-state") or ""), what="paused")
    page.wait_for_timeout(500)


#: the live picture's disc count, and the first 40 of its drawn positions' coordinates
JS_LIVE_N = "() => window.__wg_live && window.__wg_live.pos ? window.__wg_live.n : -1"
JS_LIVE_POS = "() => Array.from(window.__wg_live.pos.slice(0, 40))"


def test_simulation_plays_and_pauses(page, app_url, errors):
    open_app(page, app_url)
    _tab(page, "Live simulation")
    page.wait_for_selector(".wg-frame", timeout=30_000)
    assert _frame(page) == 0
    wait_true(page, lambda: page.evaluate(JS_LIVE_N) == 500, what="500 discs in the picture")
    x0 = page.evaluate(JS_LIVE_POS)
    page.locator(".wg-play button").first.click()
    wait_changed(page, lambda: _frame(page) is not None and _frame(page) >= 10, False, timeout=30)
    assert page.evaluate(JS_LIVE_POS) != x0
    # the traces get a point every OBS_EVERY = 8 frames
    wait_true(page, lambda: len(cds(page, "sim_traces")["t"]) > 0, what="a trace point")
    page.locator(".wg-play button").first.click()
    wait_true(page, lambda: "paused" in (text_of(page, ".wg-sim-state") or ""), what="paused")
    page.wait_for_timeout(500)     # a frame already on its way when the pause arrived
    f1 = _frame(page)
    x1 = page.evaluate(JS_LIVE_POS)
    page.wait_for_timeout(1500)
    assert _frame(page) == f1
    assert page.evaluate(JS_LIVE_POS) == x1
    # the full-page screenshot (Playwright resizes the viewport twice for it) is taken once
    # paused.  Right after it, or anywhere, a pause can go unanswered when Panel's patch
    # writer leaves the reply queued (handled by wgdash._compat.dispatch_orphaned_writes)
    page.screenshot(path=str(ARTIFACTS / "app-live.png"), full_page=True)
    assert not errors, errors


def test_every_pause_is_answered(live):
    """Play, pause, twelve times: each pause is answered by the button's label and the status
    within 10 s.  Before wgdash._compat.dispatch_orphaned_writes, Panel's patch writer left
    the reply to 1 pause in 10-40 queued until the next click (once in each of four
    24-40-cycle runs without it; 120 of 120 answered with it)."""
    page, errors = live
    play = page.locator(".wg-play button").first
    for cycle in range(12):
        f0 = _frame(page)
        play.click()
        wait_changed(page, lambda: _frame(page) >= f0 + 5, False, timeout=60)
        play.click()
        wait_true(page, lambda: "paused" in (text_of(page, ".wg-sim-state") or "")
                  and (play.text_content() or "").strip() == "Play", timeout=10.0,
                  what=f"pause {cycle + 1} answered")
    assert not errors(), errors()


def test_live_frames_change_no_element_and_no_legend(live):
    """A live frame changes the disc canvas's pixels only: no element of the picture (its
    canvases, their size or style) and no trace legend's items (legend proxies) change, each
    of which makes the browser recalculate the page's styles.  The control: a resize of the
    window does change the canvases."""
    page, errors = live
    settle(page)                                # the tab's layout and first paint are done
    # a few frames first: the watched frames are those of a running picture whose canvases are
    # laid out (with two browser tests on 2 cores, its first frames can still set the canvases'
    # width and height, their style unchanged)
    _play_then_pause(page, 5)
    settle(page)

    def frames(n_frames):
        page.evaluate(pagejs.MUTATION_WATCH)
        _play_then_pause(page, n_frames)
        return page.evaluate("() => window.__wgmut")

    t0 = len(cds(page, "sim_traces")["t"])
    r0 = page.evaluate("() => window.__wg_live.received")
    laid = "() => [window.__wg_live.layouts, window.__wg_live.box_updates, window.__wg_live.layout_log]"
    laid0 = page.evaluate(laid)
    seen = frames(30)                           # >= 3 trace windows of 8 frames
    assert len(cds(page, "sim_traces")["t"]) >= t0 + 3
    assert page.evaluate("() => window.__wg_live.received") >= r0 + 30
    # (a legend's own stylesheet text, rewritten as it is by BokehJS on a repaint, aside; the
    # message adds how often the picture was laid out and sent a box, before and after, and the
    # last layouts' causes: box, after_layout, resize, area resized or shown, each with the frames
    # received by then and its size key "w h dpr box_x box_y")
    assert not {k: v for k, v in seen.items()
                if " canvas in " in k or ("bk-Legend" in k and k != "childList  style in bk-Legend")}, \
        (seen, laid0, page.evaluate(laid))
    page.evaluate(pagejs.MUTATION_WATCH)
    page.set_viewport_size({"width": 1300, "height": 1100})
    settle(page)
    page.wait_for_timeout(500)
    seen = page.evaluate("() => window.__wgmut")
    cause, _, key = page.evaluate("() => window.__wg_live.layout_log.at(-1)")
    page.set_viewport_size({"width": 1500, "height": 1100})
    page.evaluate("() => window.__wgmutobs.disconnect()")
    assert any(" canvas in " in k for k in seen), seen
    assert cause in ("after_layout", "resize", "area resized") and key.split()[3:] != ["1", "1"], (cause, key)
    assert not errors(), errors()


def test_live_hover_and_click_identify_a_disc(live):
    """Hovering a disc of the live picture shows its number and bond count; a click keeps it
    marked (its text stays when the mouse leaves) until the next click on it."""
    page, errors = live
    _play_then_pause(page, 10)
    box = page.evaluate(pagejs.SIM_CANVAS_BOX)
    k = page.evaluate("() => window.__wg_live.px_per_d / (window.devicePixelRatio || 1)")
    x, y = page.evaluate("() => [window.__wg_live.pos[20], window.__wg_live.pos[21]]")   # disc 10
    at = [box["x"] + x * k, box["y"] + box["height"] - y * k]
    tip = page.locator(".wg-disc-tip").first
    assert not tip.is_visible()
    page.mouse.move(at[0] - 2, at[1] - 2)
    page.mouse.move(at[0], at[1])
    wait_true(page, lambda: tip.is_visible() and "disc 10 " in (tip.text_content() or ""), what="disc tooltip")
    assert "bonds:" in tip.text_content()
    page.mouse.click(at[0], at[1])
    wait_true(page, lambda: page.evaluate("() => window.__wg_live.marked") == 10, what="disc marked")
    page.mouse.move(0, 0)
    page.wait_for_timeout(300)
    assert tip.is_visible() and "disc 10 " in tip.text_content()
    page.mouse.click(at[0], at[1])
    page.mouse.move(0, 0)
    wait_true(page, lambda: not tip.is_visible(), what="tooltip gone")
    assert not errors(), errors()


def test_live_canvas_shows_the_discs_bridges_and_colours(live):
    """The disc canvas's pixels: (almost) every disc filled with its colour at its position,
    in both colourings, and the bridges drawn between bonded discs (checked in the bond
    colours, none of which is red); the controls (the next palette colour, neighbouring discs
    without a bridge) stay far below.  While the simulation plays, the bridges and the
    colours are sent again as they change, and the bond colours match the bridges the
    picture holds."""
    page, errors = live
    wait_true(page, lambda: page.evaluate(JS_LIVE_N) == 500, what="500 discs in the picture")
    updates = "() => [window.__wg_live.bond_updates, window.__wg_live.colour_updates]"
    u0 = page.evaluate(updates)
    # bridges and clusters change as it runs, and are sent again (an aged state's clusters can
    # keep their members for a few time units: play until both have come, at most 60 s)
    page.locator(".wg-play button").first.click()
    wait_true(page, lambda: (lambda u: u[0] > u0[0] and u[1] > u0[1])(page.evaluate(updates)), timeout=60,
              what=f"bridges and colours sent again while playing (before: {u0})")
    _pause(page)
    page.mouse.move(0, 0)
    settle(page)
    got = page.evaluate(pagejs.LIVE_PIXELS)
    assert got["n"] == 500 and got["discs_ok"] >= 0.97 * 500, got
    assert got["discs_wrong_palette"] <= 0.3 * 500, got
    page.locator(".wg-colour button", has_text="bonds").first.click()
    wait_true(page, lambda: page.evaluate("() => window.__wg_live.palette.length") == 8, what="bond colours")
    settle(page)
    page.wait_for_timeout(300)
    got = page.evaluate(pagejs.LIVE_PIXELS)
    assert got["discs_ok"] >= 0.97 * 500 and got["discs_wrong_palette"] <= 0.3 * 500, got
    assert got["bridges"] > 300 and got["bridges_red"] >= 0.9 * got["bridges"], got
    assert got["control_pairs"] > 20 and got["control_red"] <= 0.2 * got["control_pairs"], got
    consistent = page.evaluate("""() => { const s = window.__wg_live, nb = new Uint16Array(s.n);
      for (const i of s.bonds) nb[i]++;
      return Array.from(nb).every((v, i) => Math.min(v, 7) === s.colours[i]); }""")
    assert consistent
    png = page.screenshot(clip=page.evaluate(pagejs.SIM_CANVAS_BOX))
    (ARTIFACTS / "app-live-discs-bonds.png").write_bytes(png)
    page.locator(".wg-colour button", has_text="cluster").first.click()      # the shared page's colouring
    wait_true(page, lambda: page.evaluate("() => window.__wg_live.palette.length") != 8, what="cluster colours")
    assert not errors(), errors()


#: BokehJS classes whose methods a page-side shim would replace: every own method and
#: accessor of their prototypes, as the page holds them, and the canvas's drawing calls
JS_PROTOTYPES_UNTOUCHED = r"""() => {
  const req = Bokeh.require, out = [];
  const classes = [["core/visuals/visual", "VisualProperties"], ["core/dom", "InlineStyleSheet"],
    ["models/renderers/glyph_renderer", "GlyphRendererView"], ["models/glyphs/glyph", "GlyphView"],
    ["models/glyphs/circle", "CircleView"], ["core/util/bitset", "BitSet"],
    ["models/plots/range_manager", "RangeManager"], ["models/plots/plot_canvas", "PlotView"]];
  for (const [mod, name] of classes) {
    const C = req(mod)[name];
    if (!C) { out.push(name + " missing"); continue; }
    for (const [key, d] of Object.entries(Object.getOwnPropertyDescriptors(C.prototype)))
      for (const f of [d.value, d.get, d.set]) if (typeof f === "function" && /__wg|window\./.test(String(f)))
        out.push(name + "." + key);
  }
  const P = CanvasRenderingContext2D.prototype;
  for (const key of ["arc", "fill", "stroke", "moveTo", "lineTo", "fillRect", "beginPath"])
    if (!/\[native code\]/.test(String(P[key]))) out.push("CanvasRenderingContext2D." + key);
  return {replaced: out, shim: window.__wg_paintshim === undefined ? null : window.__wg_paintshim};
}"""


def test_no_bokehjs_prototype_is_replaced_in_the_page(live):
    """The page runs BokehJS as shipped: no method of the classes a paint shim would replace
    holds the dashboard's code, and no shim ran.  The control: a method replaced in the page
    is found."""
    page, errors = live
    _play_then_pause(page, 5)
    assert page.evaluate(JS_PROTOTYPES_UNTOUCHED) == {"replaced": [], "shim": None}
    page.evaluate("""() => { const B = Bokeh.require("core/util/bitset").BitSet, f = B.prototype.select;
      B.prototype.select = function (a) { window.__wg_x = 1; return f.call(this, a); }; window.__wg_select = f; }""")
    try:
        assert page.evaluate(JS_PROTOTYPES_UNTOUCHED)["replaced"] == ["BitSet.select"]
    finally:   # the shared page runs BokehJS as shipped again
        page.evaluate("() => { Bokeh.require('core/util/bitset').BitSet.prototype.select = window.__wg_select; }")
    assert not errors(), errors()


def test_live_trajectory_download_is_a_gsd_of_the_shown_run(live, tmp_path):
    """"download trajectory (GSD)" in the live panel; the file opens with gsd.hoomd
    (the reference reader) and holds N = 500 discs, frames in time order, bridges as bonds."""
    gsd_hoomd = pytest.importorskip("gsd.hoomd")
    page, errors = live
    page.locator(".wg-play button").first.click()
    wait_changed(page, lambda: _frame(page) is not None and _frame(page) >= 12, False, timeout=30)
    page.locator(".wg-play button").first.click()
    with page.expect_download(timeout=30_000) as dl:
        page.locator(".wg-gsd a, .wg-gsd button").first.click()
    assert dl.value.suggested_filename == "wetgran-live.gsd"
    path = str(tmp_path / "live.gsd")
    dl.value.save_as(path)
    with gsd_hoomd.open(path, "r") as f:
        assert len(f) >= 4                       # one frame every RECORD_EVERY = 3 shown frames
        times = [float(fr.log["wetgran/time"][0]) for fr in f]
        assert times == sorted(times) and times[-1] > times[0]
        last = f[-1]
        assert last.particles.N == 500
        assert last.bonds.N > 0 and last.bonds.group.max() < 500
    assert not errors(), errors()


def test_two_sessions_are_independent(browser, app_url):
    ctx_a, ctx_b = browser.new_context(), browser.new_context()
    a, b = ctx_a.new_page(), ctx_b.new_page()
    try:
        open_app(a, app_url)
        open_app(b, app_url)
        ro_b = readout(b)
        press_slider(a, "wg-slider-T", "PageUp", times=4)
        ro_a = wait_changed(a, lambda: readout(a)["temperature"], ro_b["temperature"])
        assert ro_a != ro_b["temperature"]
        _tab(a, "Live simulation")
        _tab(b, "Live simulation")
        a.wait_for_selector(".wg-frame")
        b.wait_for_selector(".wg-frame")
        a.locator(".wg-play button").first.click()
        wait_changed(a, lambda: _frame(a) is not None and _frame(a) >= 10, False, timeout=30)
        b.wait_for_timeout(800)
        assert _frame(b) == 0
        _tab(b, "Equation of state")
        b.wait_for_selector(".wg-readout-table")
        assert readout(b) == ro_b
        a.locator(".wg-play button").first.click()
    finally:
        ctx_a.close()
        ctx_b.close()


def test_closing_a_session_stops_its_simulation(browser, app_url, served_app):
    import re
    import time

    ctx = browser.new_context()
    page = ctx.new_page()
    open_app(page, app_url)
    _tab(page, "Live simulation")
    page.wait_for_selector(".wg-frame")
    page.locator(".wg-play button").first.click()
    # more frames than the sessions of the earlier tests played, whose destroy lines may come now
    wait_changed(page, lambda: _frame(page) is not None and _frame(page) >= 60, False, timeout=90)
    f = _frame(page)
    pattern = r"wgdash: session destroyed, callback stopped after (\d+) frames"
    before = len(re.findall(pattern, served_app.log.read_text()))
    ctx.close()
    deadline = time.time() + 45
    new = []
    while time.time() < deadline and not any(n >= f for n in new):
        time.sleep(0.5)
        new = [int(n) for n in re.findall(pattern, served_app.log.read_text())[before:]]
    assert new, "the closed session was not destroyed"
    assert any(n >= f for n in new), (f, new)     # its callback ran up to the close, then stopped


JS_CL_READY = ("() => { const m = Bokeh.documents[0].get_model_by_name('cl_line'); const d = m.data;"
               " const v = d instanceof Map ? d.get('s') : d['s']; return v && v.length > 0; }")
# the parts built after the first paint (live panel, hidden close-up) are in the document
JS_DEFERRED_BUILT = ("() => ['sim_traces', 'fig_closeup'].every("
                     "(n) => Bokeh.documents[0].get_model_by_name(n) !== null)")

# properties whose change makes BokehJS lay out the page again (LayoutDOMView.connect_signals)
LAYOUT_PROPS = ["stylesheets", "css_classes", "width", "height", "min_width", "min_height", "max_width",
                "max_height", "margin", "width_policy", "height_policy", "sizing_mode", "aspect_ratio",
                "visible", "resizable"]


@pytest.mark.parametrize("slider", ["wg-slider-T", "wg-slider-phi", "wg-slider-s"])
def test_slider_step_changes_no_layout_property(step_pages, slider):
    """A slider step must only replace data, move marks and set text: a changed layout
    property (Panel's HTML pane re-sends its stylesheets, for one) re-lays-out the whole
    page, 25-45 ms per step (docs/performance-app.md)."""
    page, errors = step_pages.open()
    # the parts built after the first paint (live panel, close-up) first: their arrival lays out
    page.wait_for_function(JS_DEFERRED_BUILT, timeout=30_000)
    page.wait_for_timeout(1000)
    page.evaluate("() => { window.__wgev = []; if (!window.__wgev_on) { window.__wgev_on = true;"
                  " Bokeh.documents[0].on_change((e) => {"
                  " if (e.model && e.attr) window.__wgev.push([e.model.type, e.attr]); }); } }")
    ro0 = readout(page)
    press_slider(page, slider, "PageUp")
    wait_changed(page, lambda: readout(page), ro0)
    page.wait_for_timeout(800)
    events = page.evaluate("() => window.__wgev")
    assert any(attr == "data" for _, attr in events), events      # the step did arrive
    # (a glyph renderer's `visible` is no layout property: renderers are not layout models)
    bad = [(t, a) for t, a in events if a in LAYOUT_PROPS and t != "GlyphRenderer"]
    assert not bad, bad
    assert not errors(), errors()


def test_legend_entry_hides_its_curve(page, app_url, errors):
    open_app(page, app_url)
    # the legend shows a proxy renderer; clicking its entry hides the real (named) curve
    vis = lambda: page.evaluate("() => Bokeh.documents[0].get_model_by_name('fig_ks_T:K_frozen').visible")  # noqa: E731
    assert vis() is True
    item = page.locator(".bk-item", has_text="K_frozen").first
    item.click()
    wait_changed(page, vis, True)
    item.click()
    wait_changed(page, vis, False)
    assert not errors, errors


JS_VISIBLE = """(name) => { const out = [];
  for (const m of Bokeh.documents[0].all_models) {
    if (m.data_source && m.data_source.name === name && m.visible !== undefined) out.push(m.visible); }
  return out; }"""


def test_no_console_warnings_on_load(read_page):
    """No console warning or error from the load on, with every view drawn, in the first
    view and the live simulation's tab (and whatever the other tests of the shared page did
    before: they only read)."""
    page, _, warnings, _ = read_page
    _tab(page, "Equation of state")
    page.wait_for_function(JS_CL_READY, timeout=90_000)
    page.wait_for_function(JS_DEFERRED_BUILT, timeout=30_000)
    settle(page)                                # every view drawn: its warnings are in
    _tab(page, "Live simulation")
    page.wait_for_selector(".wg-frame", timeout=30_000)
    settle(page)
    # (chromium's own note when a test's screenshot reads the pixels of a WebGL canvas back)
    own = [w for w in warnings if "GL Driver Message" not in w or "GPU stall due to ReadPixels" not in w]
    assert not own, own


def test_out_of_domain_url_values_render_clamped(page, app_url, warnings):
    open_app(page, app_url, "?s_crit=9&T=-1&phi=abc&convention=nonsense")
    ro = readout(page)
    assert float(ro["s_crit"]) == pytest.approx(0.15)     # theory.S_RANGE[1]
    assert float(ro["temperature"]) == pytest.approx(0.05)  # theory.T_RANGE[0]
    assert float(ro["phi"]) == pytest.approx(0.8)          # phi=abc is ignored: the default
    assert ro["convention"] == "literal"                   # reading.DEFAULT_CONVENTION
    assert "clamped" in (text_of(page, ".wg-clamp") or "")
    for name in CURVES:
        assert len(next(iter(cds(page, name).values()))) > 0, name
    assert not [w for w in warnings if "error" in w], warnings


def test_simulation_switch_adds_and_removes_md_glyphs(page, app_url, errors):
    # the synthetic tables (test_ui_support.write_synthetic_results): isotherm T_x = 0.1485 at phi 0.5, 0.8
    open_app(page, app_url, "?phi=0.8&T=0.15&convention=literal&s_crit=0.07")
    assert cds(page, "md_iso")["x"] == [0.5, 0.8]
    assert len(cds(page, "md_binodal")["x"]) == 4 and len(cds(page, "md_cp")["x"]) == 1
    assert cds(page, "md_ratio")["y"] == [0.28, 0.33]
    assert all(page.evaluate(JS_VISIBLE, "md_iso"))
    page.locator(".wg-show-sim input").first.click()
    wait_changed(page, lambda: any(page.evaluate(JS_VISIBLE, "md_iso")), True)
    for name in ("md_iso", "md_binodal", "md_cp", "md_ks", "md_ratio"):
        wait_true(page, lambda: not any(page.evaluate(JS_VISIBLE, name)), what=name)
    page.locator(".wg-show-sim input").first.click()
    wait_changed(page, lambda: all(page.evaluate(JS_VISIBLE, "md_iso")), False)
    assert not errors, errors


def test_first_view_defers_the_live_panel_and_the_closeup(page, app_url, errors):
    """The first view has neither the live panel's figures nor the close-up figure (a faster first
    render). Both are built right after the first paint, without opening their views (the close-up
    stays hidden until chosen); the live panel still follows the sidebar and the close-up the T
    slider. (That create_app leaves them out: test_ui_logic.test_closeup_figure_is_built_when_first_shown.)"""
    open_app(page, app_url)
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('sim_traces') !== null", timeout=30_000)
    page.wait_for_function(f"() => ({JS_LIVE_N})() === 500", timeout=30_000)
    ro = readout(page)
    press_slider(page, "wg-slider-T", "PageUp", times=1)
    T1 = float(wait_changed(page, lambda: readout(page)["temperature"], ro["temperature"]))
    # the MD target (the dashed m<v_x^2> line) of the restarted simulation: T/2 under per-dof
    target = T1 / 2 if ro["convention"] == "per-dof" else T1
    _tab(page, "Live simulation")
    wait_changed(page, lambda: abs(cds(page, "sim_ref_T")["v"][0] - target) < 1e-9, False)
    page.locator(".wg-play button").first.click()
    wait_changed(page, lambda: _frame(page) is not None and _frame(page) >= 5, False, timeout=30)
    page.locator(".wg-play button").first.click()
    _tab(page, "Equation of state")
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('fig_closeup') !== null", timeout=30_000)
    assert model_prop(page, "fig_closeup", "visible") is False
    page.locator(".wg-iso-view button", has_text="close-up").click()
    page.wait_for_function("() => { const m = Bokeh.documents[0].get_model_by_name('cu_selected'); if (!m) return false;"
                           " const d = m.data; const v = d instanceof Map ? d.get('phi') : d['phi']; return v.length > 0; }",
                           timeout=30_000)
    # (the close-up's data and the views' visibility can come in separate patches, the data
    # before the switch)
    wait_true(page, lambda: model_prop(page, "fig_closeup", "visible") is True, what="close-up shown")
    wait_true(page, lambda: model_prop(page, "fig_isotherms", "visible") is False, what="log-P view hidden")
    p0 = cds(page, "cu_selected")["P"]
    press_slider(page, "wg-slider-T", "PageDown", times=1)
    assert wait_changed(page, lambda: cds(page, "cu_selected")["P"], p0) != p0
    assert not errors, errors


def test_closeup_shows_the_spinodal_points(page, app_url, errors):
    open_app(page, app_url, "?convention=per-dof&s_crit=0.07")
    page.locator(".wg-iso-view button", has_text="close-up").click()
    # (the close-up figure is built when it is first shown)
    page.wait_for_function("() => { const m = Bokeh.documents[0].get_model_by_name('cu_points'); if (!m) return false;"
                           " const d = m.data; const v = d instanceof Map ? d.get('phi') : d['phi']; return v.length > 0; }",
                           timeout=30_000)
    pts = cds(page, "cu_points")
    x0, x1 = page.evaluate(
        "() => { const r = Bokeh.documents[0].get_model_by_name('fig_closeup').x_range; return [r.start, r.end]; }")
    assert all(x0 < x < x1 for x in pts["phi"])
    page.screenshot(path=str(ARTIFACTS / "app-closeup.png"), full_page=True)
    page.locator(".wg-convention button", has_text="literal").click()
    page.wait_for_function("() => { const d = Bokeh.documents[0].get_model_by_name('cu_points').data;"
                           " const v = d instanceof Map ? d.get('phi') : d['phi']; return v.length === 0; }",
                           timeout=30_000)
    wait_true(page, lambda: "No wet critical point" in model_prop(page, "cu_note", "text"), what="cu_note")
    assert not errors, errors


def _meas_count(page):
    d = cds(page, "meas_iso")
    return len(d["x"]) if d else 0


def test_measure_point_with_error_bars_cancel_and_sessions_apart(browser, app_url):
    import time

    ctx_a, ctx_b = browser.new_context(), browser.new_context()
    a, b = ctx_a.new_page(), ctx_b.new_page()
    try:
        # a hot, dilute state: P > 0, so the point is on the log-P isotherm plot
        open_app(a, app_url, "?phi=0.5&T=1.5&convention=literal")
        open_app(b, app_url, "?phi=0.5&T=1.5&convention=literal")
        _tab(a, "Live simulation")
        a.locator(".wg-budget .noUi-handle").first.focus()
        a.locator(".wg-budget .noUi-handle").first.press("Home")      # capacity.BUDGET_RANGE[0] = 10 s
        expect(a.locator(".wg-budget .noUi-handle").first).to_have_attribute("aria-valuenow", re.compile(r"^10(\.0*)?$"))
        t0 = time.time()
        a.locator(".wg-measure button").first.click()
        a.wait_for_function("() => { const d = Bokeh.documents[0].get_model_by_name('meas_iso').data;"
                            " const v = d instanceof Map ? d.get('x') : d['x']; return v.length === 1; }",
                            timeout=60_000)
        took = time.time() - t0
        d = cds(a, "meas_iso")
        assert d["x"] == [0.5] and d["y_lo"][0] < d["y"][0] < d["y_hi"][0]
        wait_true(a, lambda: len(cds(a, "meas_ks")["x"]) == 1 and len(cds(a, "meas_ratio")["x"]) == 1,
                  what="meas_ks, meas_ratio")
        wait_true(a, lambda: "done" in (text_of(a, ".wg-meas-msg") or ""), what="done message")
        wait_true(a, lambda: a.locator(".wg-meas-table tbody tr").count() == 1, what="one table row")
        assert took < 10 + 30, took     # the 10 s budget, plus start-up and the browser's round trips
        # the other session has none of it
        assert _meas_count(b) == 0
        # a second one, cancelled
        a.locator(".wg-measure button").first.click()
        wait_true(a, lambda: "measuring" in (text_of(a, ".wg-meas-msg") or ""), what="the second run started")
        expect(a.locator(".wg-cancel button").first).to_be_enabled()
        a.locator(".wg-cancel button").first.click()
        wait_changed(a, lambda: "cancelled" in (text_of(a, ".wg-meas-msg") or ""), False, timeout=20)
        assert _meas_count(a) == 1
        with a.expect_download(timeout=30_000) as dl:
            a.locator(".wg-meas-download a, .wg-meas-download button").first.click()
        text = open(dl.value.path()).read()
        assert text.startswith("# wetgran dashboard: this session's MD measurements") and len(text.splitlines()) == 3
        a.screenshot(path=str(ARTIFACTS / "app-measure.png"), full_page=True)
    finally:
        ctx_a.close()
        ctx_b.close()


PULL_STYLESHEETS = """
import json, sys
import panel  # noqa: F401  (registers the Panel models the document holds)
import panel.models.katex  # noqa: F401  (the About tab's KaTeX model, which Panel loads lazily)
from bokeh.client import pull_session
from bokeh.models import ImportedStyleSheet
with pull_session(url=sys.argv[1]) as s:
    print(json.dumps(sorted({str(m.url) for m in s.document.models if isinstance(m, ImportedStyleSheet)})))
"""


def test_a_session_created_by_its_websocket_has_the_servers_stylesheets(app_url):
    """A session that Bokeh builds when a websocket connects without a page (here a Bokeh
    client; in a browser: a page whose session was discarded as unused before its JavaScript
    connected) never goes through Panel's page handler, which is where Panel rewrites its CDN
    stylesheet URLs to the server's. Before wgdash._compat.local_stylesheets every such
    session asked cdn.holoviz.org for its stylesheets (offline: the page unstyled)."""
    r = subprocess.run([sys.executable, "-c", PULL_STYLESHEETS, app_url], capture_output=True, text=True,
                       timeout=180)
    assert r.returncode == 0, r.stderr[-2000:]
    urls = json.loads(r.stdout.strip().splitlines()[-1])
    assert urls, "no stylesheets in the pulled document"
    assert not [u for u in urls if u.startswith("http")], urls
    assert all(u.startswith("static/extensions/panel/") for u in urls), urls


#: in one task of the page: the close-up chosen (the view selector's ``active``) and, right after,
#: a click on the live panel's Reset (a Bokeh event, as the disc canvas's frame messages are)
JS_CLOSEUP_WITH_AN_EVENT = pagejs.deep("""() => {
  const radio = [...Bokeh.documents[0].all_models].find((m) => m.css_classes && m.css_classes.includes('wg-iso-view'));
  const host = wgAll().find((e) => e.classList && e.classList.contains('wg-reset'));
  const button = host && (host.shadowRoot ?? host).querySelector('button');
  if (!radio || !button) return false;
  radio.active = 1;
  button.click();
  return true;
}""")


def test_closeup_chosen_together_with_a_bokeh_event(page, app_url, errors, served_app):
    """The view selector's change and a Bokeh event (here Reset's click; in use the disc canvas's
    frame messages) arrive together: Panel then processes the waiting change inside the event's
    callback, without the document lock (app/wgdash/doclock.py).  The close-up must still get its
    data and be shown, the simulation restarted, and the server must log no error (without
    ``under_lock`` it logged "_pending_writes should be non-None ..." and the close-up never got
    its data)."""
    open_app(page, app_url)
    _tab(page, "Live simulation")
    page.wait_for_function(f"() => ({JS_LIVE_N})() === 500", timeout=30_000)
    before = served_app.log.read_text().count("_pending_writes should be non-None")
    assert page.evaluate(JS_CLOSEUP_WITH_AN_EVENT)
    _tab(page, "Equation of state")
    page.wait_for_function("() => { const m = Bokeh.documents[0].get_model_by_name('cu_family'); if (!m) return false;"
                           " const d = m.data; const v = d instanceof Map ? d.get('xs') : d['xs']; return v.length > 0; }",
                           timeout=60_000)
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('fig_closeup').visible", timeout=30_000)
    assert model_prop(page, "fig_isotherms", "visible") is False
    assert served_app.log.read_text().count("_pending_writes should be non-None") == before
    assert not errors

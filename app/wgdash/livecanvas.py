"""The live panel's disc picture: a component of Panel's public custom-component API
(``panel.custom.JSComponent``) that draws on a canvas of its own.

What it is fed, and how: one message per frame (``send_frame``, Panel's ``_send_msg``, read
in the browser with ``model.on("msg:custom", ...)``), ``{"n": frame number, "pos": float32 x0,
y0, x1, y1, ...}``, each array's bytes sent as a binary buffer (Bokeh sends ``bytes`` so), with,
only in the frames where they changed, ``diameters`` (float32 per disc), ``box`` (Lx, Ly),
``colours`` (one uint8 palette index per disc), ``palette`` (CSS colours) and ``bonds`` (uint32
disc index pairs ``i0, j0, i1, j1, ...``).  Parameters would carry them too, but Panel's
parameter-to-model path costs about 4 ms of the server's CPU per change at N = 2000 (the
bridges change in every frame), the frame's message about 0.3 ms.  The browser answers each drawn frame with
``model.send_msg({drawn: n})`` after the canvas was painted (``on_drawn``: the server's
backpressure), and asks for everything with ``{ready: true}`` when it renders (``on_ready``:
the server then sends the whole state in its next message).

The canvas draws the discs to scale (filled with their palette colour, 0.5 px dark outline),
written by the script into one ``ImageData`` and put on the canvas at once (``fill_discs``:
Chromium without a GPU rasterizes canvas paths when it hands the canvas to the compositor,
40-90 ms per frame for 2,000 arcs), the bridges as 1 px segments (one path, without the bridges that cross a box edge, which drawn
in the box would span it) and the box's axes on a second canvas below it, drawn again only
when the box or the size changes.  Hovering a disc shows its number, diameter, bond count and
colour class; a click keeps that disc marked and its text shown until the next click.

``window.__wg_live`` holds what the page drew (frames received and drawn, discs and bridges of
the last drawing and the arrays it drew them from, the canvas and its device pixels per d, the
time per drawing, how often the picture was laid out and how many boxes it was sent) for the
tests and benchmarks.
"""
from __future__ import annotations

import numpy as np
import param
from panel.custom import JSComponent

ESM = r"""
const AXIS = {left: 46, bottom: 36, top: 8, right: 10};   // CSS px around the plot area

function nice_step(span, target) {
  const raw = span / Math.max(target, 1), p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

export function render({ model, el }) {
  const st = window.__wg_live = {received: 0, drawn: 0, last_n: 0, discs: 0, bridges: 0, draw_ms: 0,
                                 draw_ms_total: 0, ready: 0, colour_updates: 0, bond_updates: 0,
                                 layouts: 0, box_updates: 0, layout_log: []};
  const root = document.createElement("div");
  root.className = "wg-disc-root";
  root.style.cssText = "display:flex;flex-direction:column;width:100%;height:100%;font:12px sans-serif;color:#333";
  const title = document.createElement("div");
  title.className = "wg-disc-title";
  title.style.cssText = "flex:none;font-weight:bold;line-height:18px";      // wraps on a narrow window
  const area = document.createElement("div");                              // the axes and the picture
  area.style.cssText = "position:relative;flex:1 1 auto;min-height:0";
  const back = document.createElement("canvas"), front = document.createElement("canvas");
  back.className = "wg-disc-axes";
  front.className = "wg-disc-canvas";
  back.style.cssText = "position:absolute;left:0;top:0";
  front.style.cssText = "position:absolute";
  const tip = document.createElement("div");
  tip.className = "wg-disc-tip";
  tip.style.cssText = "position:absolute;display:none;pointer-events:none;background:#fff;border:1px solid #999;" +
                      "padding:2px 5px;white-space:nowrap;font-size:11px;z-index:2";
  area.append(back, front, tip);
  root.append(title, area);
  el.append(root);
  // willReadFrequently: a canvas drawn by the CPU.  Without a GPU Chromium otherwise backs a 2D
  // canvas with a software-emulated GPU surface and rasterizes a frame's 2,000 discs there when
  // it hands the canvas to the compositor (docs/performance-app.md)
  const bctx = back.getContext("2d", {willReadFrequently: true});
  const ctx = front.getContext("2d", {alpha: false, willReadFrequently: true});

  let pos = null, diam = new Float32Array(0), col = new Uint8Array(0), bonds = new Uint32Array(0);
  let nb = new Uint16Array(0), palette = [], box = [1, 1];
  let W = 0, H = 0, dpr = 1, scale = 1, pending = 0, queued = false, marked = -1, hovered = -1, stale = false;

  const buf = (v, T) => (v == null ? new T(0) : new T(v instanceof ArrayBuffer ? v : v.buffer));
  function read_diameters(v) { diam = buf(v, Float32Array); }
  function read_colours(v, p) {
    if (v != null) col = buf(v, Uint8Array);
    if (p != null) palette = Array.from(p);
    st.colours = col; st.palette = palette; st.colour_updates += 1;
  }
  function read_bonds(v) {
    if (v != null) bonds = buf(v, Uint32Array);
    nb = new Uint16Array(diam.length);
    for (let k = 0; k < bonds.length; k++) if (bonds[k] < nb.length) nb[bonds[k]]++;
    st.bonds = bonds; st.bond_updates += 1;
  }

  function size(c, pw, ph, cw, chh) {
    if (c.width !== pw) c.width = pw;
    if (c.height !== ph) c.height = ph;
    if (c.style.width !== cw + "px") c.style.width = cw + "px";
    if (c.style.height !== chh + "px") c.style.height = chh + "px";
  }

  let laid = "";
  function layout(cause) {
    const w = Math.max(area.clientWidth, 50), h = Math.max(area.clientHeight, 50);
    dpr = window.devicePixelRatio || 1;
    const key = [w, h, dpr, box[0], box[1]].join(" ");
    if (key === laid) return;          // the same size and box: the canvases stay as they are
    laid = key;
    // what laid the picture out, and at which size (the last 20: the live-frame test prints them)
    st.layout_log.push([cause, st.received, key]);
    if (st.layout_log.length > 20) st.layout_log.shift();
    const pw = Math.max(w - AXIS.left - AXIS.right, 10), ph = Math.max(h - AXIS.top - AXIS.bottom, 10);
    scale = Math.min(pw / box[0], ph / box[1]);                // CSS px per d, the same on both axes
    W = Math.max(1, Math.round(box[0] * scale)); H = Math.max(1, Math.round(box[1] * scale));
    st.layouts += 1;
    // a canvas is resized (which clears it and makes the page recalculate styles) only when its
    // pixel size changes: a new box that rounds to the same size keeps both canvases as they are
    size(back, Math.round(w * dpr), Math.round(h * dpr), w, h);
    size(front, Math.round(W * dpr), Math.round(H * dpr), W, H);
    front.style.left = AXIS.left + "px"; front.style.top = AXIS.top + "px";
    draw_axes(w, h);
    request();
  }

  function draw_axes(w, h) {
    bctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    bctx.clearRect(0, 0, w, h);
    bctx.strokeStyle = "#444"; bctx.fillStyle = "#333"; bctx.lineWidth = 1;
    bctx.font = "11px sans-serif";
    const x0 = AXIS.left, y0 = AXIS.top, x1 = x0 + W, y1 = y0 + H;
    bctx.strokeRect(x0 - 0.5, y0 - 0.5, W + 1, H + 1);
    bctx.beginPath();
    const sx = nice_step(box[0], W / 70), sy = nice_step(box[1], H / 45);
    bctx.textAlign = "center"; bctx.textBaseline = "top";
    for (let v = 0; v <= box[0] + 1e-9; v += sx) {
      const x = x0 + v * scale; bctx.moveTo(x, y1); bctx.lineTo(x, y1 + 5);
      bctx.fillText(String(+v.toFixed(6)), x, y1 + 7);
    }
    bctx.textAlign = "right"; bctx.textBaseline = "middle";
    for (let v = 0; v <= box[1] + 1e-9; v += sy) {
      const y = y1 - v * scale; bctx.moveTo(x0, y); bctx.lineTo(x0 - 5, y);
      bctx.fillText(String(+v.toFixed(6)), x0 - 7, y);
    }
    bctx.stroke();
    bctx.textAlign = "center"; bctx.textBaseline = "bottom";
    bctx.fillText("x [d]", x0 + W / 2, y1 + 34);
    bctx.save(); bctx.translate(12, y0 + H / 2); bctx.rotate(-Math.PI / 2);
    bctx.textBaseline = "middle"; bctx.fillText("y [d]", 0, 0); bctx.restore();
  }


  // The discs written into the canvas's pixels by this script (one ImageData, one putImageData)
  // rather than drawn as canvas paths: without a GPU Chromium rasterizes a 2D canvas's paths
  // when it hands the canvas to the compositor, 40-90 ms for 2,000 filled and outlined arcs on
  // the 2-core machine, against a few ms here (docs/performance-app.md).  Each disc: its palette
  // colour inside, a 0.5 px dark outline centred on its rim, anti-aliased by the pixel's
  // distance to the rim; later discs over earlier ones, as paths would be.
  let img = null, px = null, rgba = [], rgba_of = null;
  const OUTLINE = 0x33, WHITE = 0xffffffff;
  function packed(css) {             // "#rrggbb" -> the little-endian RGBA word of ImageData
    const m = /^#([0-9a-f]{6})$/i.exec(css || "");
    const v = m ? parseInt(m[1], 16) : 0x888888;
    return (0xff << 24 | (v & 0xff) << 16 | (v >> 8 & 0xff) << 8 | v >> 16) >>> 0;
  }
  function fill_discs(n, k, HH) {
    const PW = front.width;
    if (!img || img.width !== PW || img.height !== HH) {
      img = ctx.createImageData(PW, HH); px = new Uint32Array(img.data.buffer);
    }
    if (rgba_of !== palette) { rgba = palette.map(packed); rgba_of = palette; }
    const grey = packed("#888888"), lw = 0.5 * dpr, hl = 0.5 * lw;
    px.fill(WHITE);
    for (let i = 0; i < n; i++) {
      const f = rgba[col[i]] ?? rgba[rgba.length - 1] ?? grey;
      const fr = f & 0xff, fg = f >> 8 & 0xff, fb = f >> 16 & 0xff;
      const cx = pos[2 * i] * k, cy = HH - pos[2 * i + 1] * k, r = 0.5 * diam[i] * k, R = r + hl + 0.5;
      const x0 = Math.max(0, Math.floor(cx - R)), x1 = Math.min(PW - 1, Math.ceil(cx + R));
      const y0 = Math.max(0, Math.floor(cy - R)), y1 = Math.min(HH - 1, Math.ceil(cy + R));
      const rin = Math.max(r - hl - 0.5, 0), rin2 = rin * rin, R2 = R * R;
      for (let y = y0; y <= y1; y++) {
        const dy = y + 0.5 - cy, dy2 = dy * dy, row = y * PW;
        // the row's inside span (pixel centres within rin) in one fill, the rim pixels apart
        let ia = x1 + 1, ib = x1;
        if (dy2 < rin2) {
          const hw = Math.sqrt(rin2 - dy2);
          ia = Math.max(x0, Math.ceil(cx - hw - 0.5)); ib = Math.min(x1, Math.floor(cx + hw - 0.5));
          if (ib >= ia) { for (let x = row + ia, e = row + ib; x <= e; x++) px[x] = f; } else { ia = x1 + 1; ib = x1; }
        }
        for (let x = x0; x <= x1; x++) {
          if (x === ia) { x = ib; continue; }
          const dx = x + 0.5 - cx, d2 = dx * dx + dy2;
          if (d2 >= R2) continue;
          const t = Math.sqrt(d2) - r;                           // signed distance to the rim
          const a = Math.min(1, hl + 0.5 - t);                   // coverage of disc and outline
          const w = Math.max(0, Math.min(lw, hl + 0.5 - Math.abs(t), a));   // of the outline
          const p = px[row + x], b = 1 - a, u = a - w, o = OUTLINE * w;
          px[row + x] = (0xff000000 | (b * (p >> 16 & 0xff) + u * fb + o) << 16 |
                         (b * (p >> 8 & 0xff) + u * fg + o) << 8 | (b * (p & 0xff) + u * fr + o)) >>> 0;
        }
      }
    }
    ctx.putImageData(img, 0, 0);
    return n;
  }

  function draw() {
    queued = false;
    const t0 = performance.now();
    const n = diam.length, k = scale * dpr, HH = front.height;
    let drawn = 0, nbr = 0;
    // in a hidden tab nothing is drawn (the frame is still acknowledged); it is drawn when shown
    const shown = el.getClientRects().length > 0;
    if (!shown) stale = true;
    else {
      stale = false;
      ctx.setTransform(1, 0, 0, 1, 0, 0);
      if (!(pos && pos.length === 2 * n && col.length === n)) { ctx.fillStyle = "#ffffff"; ctx.fillRect(0, 0, front.width, HH); }
    }
    if (shown && pos && pos.length === 2 * n && col.length === n) {
      drawn = fill_discs(n, k, HH);
      const hx = 0.5 * box[0], hy = 0.5 * box[1];
      ctx.beginPath();
      for (let q = 0; q + 1 < bonds.length; q += 2) {
        const i = bonds[q], j = bonds[q + 1];
        if (i >= n || j >= n) continue;
        const xi = pos[2 * i], yi = pos[2 * i + 1], xj = pos[2 * j], yj = pos[2 * j + 1];
        if (Math.abs(xi - xj) >= hx || Math.abs(yi - yj) >= hy) continue;   // across a box edge
        ctx.moveTo(xi * k, HH - yi * k);
        ctx.lineTo(xj * k, HH - yj * k);
        nbr++;
      }
      ctx.strokeStyle = "#b00020";
      ctx.lineWidth = dpr;
      ctx.stroke();
      if (marked >= 0 && marked < n) {
        ctx.beginPath();
        ctx.arc(pos[2 * marked] * k, HH - pos[2 * marked + 1] * k, (0.5 * diam[marked] + 0.15) * k, 0, 2 * Math.PI);
        ctx.lineWidth = 2 * dpr; ctx.strokeStyle = "#000000"; ctx.stroke();
      }
    }
    st.n = n;
    if (shown) { st.discs = drawn; st.bridges = nbr; } st.pos = pos; st.diameters = diam; st.box = box;
    st.canvas = front; st.px_per_d = k;
    st.draw_ms = performance.now() - t0;
    st.draw_ms_total += st.draw_ms;
    if (marked >= 0) show_tip(marked);
    if (pending) {
      const n_drawn = pending;
      pending = 0;
      // acknowledged once painted: after the next animation frame
      requestAnimationFrame(() => { st.drawn += 1; model.send_msg({drawn: n_drawn}); });
    }
  }
  function request() { if (!queued) { queued = true; requestAnimationFrame(draw); } }

  function disc_at(ev) {
    if (!pos) return -1;
    const r = front.getBoundingClientRect();
    const x = (ev.clientX - r.left) / scale, y = (r.bottom - ev.clientY) / scale;
    let best = -1, bd = Infinity;
    for (let i = 0; i < diam.length; i++) {
      const dx = pos[2 * i] - x, dy = pos[2 * i + 1] - y, d2 = dx * dx + dy * dy;
      if (d2 < bd) { bd = d2; best = i; }
    }
    return best >= 0 && bd <= 0.25 * diam[best] * diam[best] ? best : -1;
  }
  function show_tip(i) {
    if (i < 0 || !pos || i >= diam.length) { tip.style.display = "none"; return; }
    tip.textContent = `disc ${i} · d ${diam[i].toFixed(3)} · bonds: ${nb[i] ?? 0} · colour ${col[i] ?? "-"}`;
    tip.style.display = "block";
    tip.style.left = (AXIS.left + pos[2 * i] * scale + 8) + "px";
    tip.style.top = (AXIS.top + H - pos[2 * i + 1] * scale + 8) + "px";
  }
  front.addEventListener("mousemove", (ev) => {
    hovered = disc_at(ev);
    if (marked < 0) show_tip(hovered);
  });
  front.addEventListener("mouseleave", () => { hovered = -1; if (marked < 0) show_tip(-1); });
  front.addEventListener("click", (ev) => {
    const i = disc_at(ev);
    marked = i === marked ? -1 : i;
    st.marked = marked;
    show_tip(marked >= 0 ? marked : hovered);
    request();
  });

  model.on("msg:custom", (msg) => {
    const get = (key) => (msg instanceof Map ? msg.get(key) : msg[key]);
    const d = get("diameters"), b = get("box"), c = get("colours"), p = get("palette"), bo = get("bonds");
    if (d != null) read_diameters(d);
    if (c != null || p != null) read_colours(c, p);
    if (bo != null || d != null) read_bonds(bo);
    if (b != null) { box = Array.from(b); st.box_updates += 1; layout("box"); }
    pos = buf(get("pos"), Float32Array);
    pending = get("n");
    st.received += 1;
    st.last_n = pending;
    request();
  });
  model.on("caption", () => { title.textContent = model.caption; });
  // shown again (a tab switch): draw what a hidden tab skipped
  new IntersectionObserver((es) => { if (stale && es.some((e) => e.isIntersecting)) { layout("shown"); request(); } }).observe(front);
  model.on("after_layout", () => layout("after_layout"));
  model.on("resize", () => layout("resize"));
  new ResizeObserver(() => layout("area resized")).observe(area);
  title.textContent = model.caption;
  st.ready += 1;
  model.send_msg({ready: true});
}
"""


class DiscCanvas(JSComponent):
    """The disc picture (module docstring)."""

    caption = param.String(default="")

    _esm = ESM

    def __init__(self, on_drawn=None, on_ready=None, **params):
        super().__init__(**params)
        self._on_drawn, self._on_ready = on_drawn, on_ready

    def send_frame(self, n, positions, **changed):
        """Send frame ``n``: its ``positions`` ((N, 2), as float32 bytes) and what ``changed``
        holds (``diameters``, ``colours``, ``bonds``: bytes as the module docstring says;
        ``box``, ``palette``: lists)."""
        pos = np.ascontiguousarray(positions, dtype=np.float32)
        self._send_msg({"n": int(n), "pos": pos.tobytes(), **changed})

    def _handle_msg(self, data):
        if not isinstance(data, dict):
            return
        if "drawn" in data and self._on_drawn is not None:
            self._on_drawn(data["drawn"])
        elif data.get("ready") and self._on_ready is not None:
            self._on_ready()


def as_bytes(a, dtype):
    """``a`` cast to ``dtype``, C-contiguous, as bytes (what a DiscCanvas message holds)."""
    return np.ascontiguousarray(a, dtype=dtype).tobytes()


__all__ = ["DiscCanvas", "ESM", "as_bytes"]

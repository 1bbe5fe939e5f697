"""A grid of line plots that the browser draws: Python sends the samples and the axes, a canvas paints them.

:class:`PanelCanvas` is an anywidget (its JavaScript is the string :data:`PAINTER` below, sent to the
page by the kernel: no file and no outside request). Python decides everything about a panel, its range,
its ticks and their labels (:func:`linear_ticks`, :func:`decade_ticks`), its title and the curves'
styles, and :meth:`PanelCanvas.show` sends it in one message, the samples as one float32 buffer
(:func:`envelope` thins them for display, keeping the peaks). The painter only draws what it is given, the
whole canvas at each message, and then counts the picture in the canvas's ``data-frame`` attribute (which
the browser tests watch).

The picture fits its container: at the size sent, or narrower where the container is (then the panels
narrow, the text keeping its size; where a panel, or its title at about 10 pt, would not fit, the grid takes
fewer columns and more rows). It is painted again, at the device's pixels, when the container's width or the
page's zoom changes.
"""

from __future__ import annotations

import anywidget
import numpy as np
import traitlets

__all__ = ["PanelCanvas", "envelope", "linear_ticks", "decade_ticks", "symlog", "PAINTER"]

PAINTER = r"""
const FONT = 14, TITLE = 15, LEFT = 70, RIGHT = 14, TOP = 30, BOTTOM = 46, TICKS = 26, GAP_X = 24, GAP_Y = 12;
const MIN_CELL = 240, SPILL = 20, SMALLEST = 13;  // the narrowest cell; how far a title may run into the next
// cell's margin; the smallest size a title may shrink to, to fit (about 10 pt)

function text(ctx, label, x, y, size, align, dry) {  // "10^5", "x_m1": the 5 raised, the m1 lowered, both smaller
  const s = String(label), parts = [], marks = /([_^])([A-Za-z0-9*−-]+)/g;
  let last = 0, m;
  while ((m = marks.exec(s))) {
    if (m.index > last) { parts.push([s.slice(last, m.index), 0]); }
    parts.push([m[2], m[1] === "^" ? -0.4 : 0.3]);
    last = marks.lastIndex;
  }
  if (last < s.length) { parts.push([s.slice(last), 0]); }
  const font = shift => `${shift ? Math.round(size * 0.75) : size}px sans-serif`;
  let whole = 0;
  for (const [piece, shift] of parts) { ctx.font = font(shift); whole += ctx.measureText(piece).width; }
  if (dry) { return whole; }  // measured, not drawn
  let at = align === "right" ? x - whole : align === "center" ? x - whole / 2 : x;
  ctx.textAlign = "left";
  for (const [piece, shift] of parts) {
    ctx.font = font(shift);
    ctx.fillText(piece, at, y + shift * size);
    at += ctx.measureText(piece).width;
  }
  return whole;
}

function titleRoom(i, cols, cellW) { return cellW - LEFT + (i % cols < cols - 1 ? SPILL : 0); }

function layout(ctx, scene, width) {
  // as many columns as the scene's, or fewer where a cell, or a title at its smallest, would not fit; and each
  // title's size: TITLE, or smaller to fit
  const measure = words => text(ctx, words, 0, 0, TITLE, "left", true);
  const long = scene.panels.map(p => p.title.reduce((sum, [words]) => sum + measure(words), 0));
  const fits = (cols, w, i) => w * SMALLEST / TITLE <= titleRoom(i, cols, width / cols);
  let cols = scene.cols;
  while (cols > 1 && (width / cols < MIN_CELL || !long.every((w, i) => fits(cols, w, i)))) { cols--; }
  const room = i => titleRoom(i, cols, width / cols);
  return { cols, sizes: long.map((w, i) => Math.max(SMALLEST, Math.min(TITLE, Math.floor(TITLE * room(i) / w)))) };
}

function paint(canvas, scene, room) {
  // the scene's size, or narrower to fit ``room`` (the container's width): the text keeps its size, the panels
  // narrow, and where a cell or its title would not fit, the grid takes fewer columns (and more rows, as tall)
  const ratio = window.devicePixelRatio || 1;
  const { panels, lines } = scene;
  const ctx = canvas.getContext("2d");
  const width = room > 0 ? Math.min(scene.width, Math.floor(room)) : scene.width;
  const { cols, sizes } = layout(ctx, scene, width), rows = Math.ceil(panels.length / cols);
  const cellH = scene.height / scene.rows, height = Math.round(cellH * rows), cellW = width / cols;
  if (canvas.width !== Math.round(width * ratio) || canvas.height !== Math.round(height * ratio)) {
    canvas.style.width = `${width}px`;  // (only on a new size: a resize makes the page lay itself out again)
    canvas.style.height = `${height}px`;
    canvas.width = Math.round(width * ratio);
    canvas.height = Math.round(height * ratio);
  }
  ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
  ctx.fillStyle = "white";
  ctx.fillRect(0, 0, width, height);
  const data = new Float32Array(scene.data.buffer, scene.data.byteOffset, scene.data.byteLength / 4);
  const boxes = panels.map((p, i) => {  // a panel without a time label needs room for its ticks only
    const x0 = (i % cols) * cellW + LEFT, y0 = Math.floor(i / cols) * cellH + TOP;
    return { x0, y0, w: cellW - LEFT - RIGHT - (i % cols < cols - 1 ? GAP_X : 0),
             h: cellH - TOP - (p.xlabel ? BOTTOM : TICKS) - (Math.floor(i / cols) < rows - 1 ? GAP_Y : 0) };
  });
  panels.forEach((p, i) => {
    const b = boxes[i];
    const X = v => b.x0 + (v - p.x[0]) / (p.x[1] - p.x[0]) * b.w;
    const Y = v => b.y0 + b.h - (v - p.y[0]) / (p.y[1] - p.y[0]) * b.h;
    ctx.lineWidth = 1;
    ctx.strokeStyle = "#e3e3e3";
    ctx.fillStyle = "#222";
    ctx.textBaseline = "middle";
    for (const [v, label] of p.yticks) {
      ctx.beginPath(); ctx.moveTo(b.x0, Y(v)); ctx.lineTo(b.x0 + b.w, Y(v)); ctx.stroke();
      text(ctx, label, b.x0 - 6, Y(v), FONT, "right");
    }
    ctx.textBaseline = "top";
    for (const [v, label] of p.xticks) {
      ctx.beginPath(); ctx.moveTo(X(v), b.y0); ctx.lineTo(X(v), b.y0 + b.h); ctx.stroke();
      text(ctx, label, X(v), b.y0 + b.h + 5, FONT, "center");
    }
    ctx.strokeStyle = "#888";
    ctx.strokeRect(b.x0, b.y0, b.w, b.h);
    if (p.xlabel) { text(ctx, p.xlabel, b.x0 + b.w / 2, b.y0 + b.h + 24, FONT, "center"); }
    ctx.save();
    ctx.translate(b.x0 - LEFT + 4, b.y0 + b.h / 2);
    ctx.rotate(-Math.PI / 2);
    text(ctx, p.ylabel, 0, 0, FONT, "center");
    ctx.restore();
    ctx.textBaseline = "alphabetic";
    let at = b.x0;
    for (const [words, colour] of p.title) {
      ctx.fillStyle = colour;
      at += text(ctx, words, at, b.y0 - 9, sizes[i], "left");
    }
    ctx.save();
    ctx.beginPath(); ctx.rect(b.x0, b.y0, b.w, b.h); ctx.clip();
    for (const mark of p.marks) {
      ctx.strokeStyle = "#d00"; ctx.lineWidth = 1.5; ctx.setLineDash([6, 4]);
      ctx.beginPath(); ctx.moveTo(X(mark), b.y0); ctx.lineTo(X(mark), b.y0 + b.h); ctx.stroke();
    }
    for (const line of lines.filter(l => l.panel === i)) {
      ctx.strokeStyle = line.colour; ctx.lineWidth = line.width;
      ctx.setLineDash(line.dash);
      ctx.beginPath();
      for (let k = 0; k < line.size; k++) {
        const x = X(data[line.start + k]), y = Y(data[line.start + line.size + k]);
        k ? ctx.lineTo(x, y) : ctx.moveTo(x, y);
      }
      ctx.stroke();
    }
    ctx.restore();
    ctx.setLineDash([]);
  });
  canvas.dataset.frame = String(Number(canvas.dataset.frame || 0) + 1);
}

export default {
  render({ model, el }) {
    const canvas = document.createElement("canvas");
    canvas.style.display = "block";
    el.appendChild(canvas);
    let room = 0, ratio = window.devicePixelRatio;  // the container's width and the pixel ratio, as last painted
    const draw = () => { const scene = model.get("scene"); if (scene && scene.panels) { paint(canvas, scene, room); } };
    // a new width of the container (the page resized, a side panel opened) or a zoom: paint again, to fit and sharp
    const fit = () => {
      const now = el.clientWidth;
      if (now > 0 && (Math.abs(now - room) >= 1 || window.devicePixelRatio !== ratio)) {
        room = now;
        ratio = window.devicePixelRatio;
        draw();
      }
    };
    const observer = new ResizeObserver(fit);
    observer.observe(el);
    window.addEventListener("resize", fit);
    model.on("change:scene", draw);
    room = el.clientWidth;
    draw();
    return () => { observer.disconnect(); window.removeEventListener("resize", fit); };
  },
};
"""


def envelope(t, y, max_points: int = 1600):
    """Min/max envelope of ``y`` for display: about ``max_points`` points, the peaks and both ends kept."""
    size = t.size
    if size <= max_points:
        return t, y
    per = int(np.ceil(2 * size / max_points))
    body = ((size - 2) // per) * per  # whole blocks between the first sample and a tail of 1 .. per samples
    tb, yb = t[1:1 + body].reshape(-1, per), y[1:1 + body].reshape(-1, per)
    i_min, i_max = np.argmin(yb, axis=1), np.argmax(yb, axis=1)
    rows = np.arange(tb.shape[0])[:, None]
    pick = np.column_stack([np.minimum(i_min, i_max), np.maximum(i_min, i_max)])
    return (np.concatenate([t[:1], tb[rows, pick].ravel(), t[1 + body:]]),
            np.concatenate([y[:1], yb[rows, pick].ravel(), y[1 + body:]]))


def symlog(y):
    """``sign(y) log10(1 + |y|)``: linear near zero, decades far from it (the scale of a run that diverged)."""
    y = np.asarray(y, dtype=float)
    return np.sign(y) * np.log10(1.0 + np.abs(y))


def linear_ticks(lo: float, hi: float, most: int = 6):
    """Limits around ``[lo, hi]`` (and a little more) that end on ticks, and the ticks ``[(value, label), ...]``:
    1, 2, 2.5 or 5 times a power of ten apart, about ``most`` of them."""
    if not hi > lo:
        lo, hi = lo - max(abs(lo), 1.0) * 0.1, hi + max(abs(hi), 1.0) * 0.1
    lo, hi = lo - 0.03 * (hi - lo), hi + 0.03 * (hi - lo)  # a curve at an end stays off the frame
    raw = (hi - lo) / (most - 1)
    power = 10.0 ** np.floor(np.log10(raw))
    step = next(m * power for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * power >= raw * (1 - 1e-9))
    first, last = np.floor(lo / step + 1e-9) * step, np.ceil(hi / step - 1e-9) * step
    values = first + step * np.arange(int(round((last - first) / step)) + 1)
    digits = max(0, -int(np.floor(np.log10(step) + 1e-9)) + (1 if step / power == 2.5 else 0))
    plain = 1e-3 <= max(abs(first), abs(last)) < 1e5 or first == last == 0
    ticks = [(float(v), (f"{v:.{digits}f}" if plain else f"{v:.3g}").replace("-", "−"))
             for v in np.round(values, digits + 2)]
    return (float(first), float(last)), [(v, "0" if label.strip("−0.") == "" else label) for v, label in ticks]


def decade_ticks(lo: float, hi: float, signed: bool = False, most: int = 5):
    """Ticks of a decade scale whose data run from ``lo`` to ``hi``: ``(limits, [(position, label), ...])``.

    ``signed=False``: positions are ``log10`` of positive data, the limits whole decades. ``signed=True``:
    positions are :func:`symlog` of data of either sign, with 0 and ``±10^k``, the limits the next decade
    beyond the data on each side (or a little past 0). Labels read ``10^k``: the painter raises the ``k`` (and
    lowers what follows a ``_``, in any text).
    """
    name = lambda k: "1" if k == 0 else f"10^{k}"  # noqa: E731
    if not signed:
        low, high = int(np.floor(lo)), max(int(np.ceil(hi)), int(np.floor(lo)) + 1)
        every = max(1, int(np.ceil((high - low) / (most - 1))))
        return (float(low), float(high)), [(float(k), name(k)) for k in range(low, high + 1, every)]
    up, down = max(int(np.ceil(hi - 1e-9)), 0), max(int(np.ceil(-lo - 1e-9)), 0)
    every = max(1, int(np.ceil(max(up, down) / (most - 1))))
    first = every if max(up, down) > 2 else 0  # over many decades, +-1 would crowd 0
    ticks = [(0.0, "0")]
    ticks += [(float(symlog(10.0 ** k)), name(k)) for k in range(first, up + 1, every) if hi > 0]
    ticks += [(-float(symlog(10.0 ** k)), "−" + name(k)) for k in range(first, down + 1, every) if lo < 0]
    ends = (-float(symlog(10.0 ** down)) if lo < 0 else -0.05 * max(hi, 1.0),
            float(symlog(10.0 ** up)) if hi > 0 else 0.05 * max(-lo, 1.0))
    return ends, sorted(t for t in ticks if ends[0] <= t[0] <= ends[1])


class PanelCanvas(anywidget.AnyWidget):
    """A ``rows`` x ``cols`` grid of line plots of ``width`` x ``height`` pixels at most, painted in the browser
    (narrower to fit a narrower container: give its layout ``max_width="100%"``)."""

    _esm = PAINTER
    scene = traitlets.Dict().tag(sync=True)

    def show(self, width: int, height: int, cols: int, panels: list, lines: list):
        """Send one picture: ``panels`` (dicts with ``title`` [(text, colour), ...], ``xlabel``, ``ylabel``,
        ``x`` and ``y`` limits, ``xticks``, ``yticks``, ``marks``) and ``lines`` (dicts with ``panel``, ``t``,
        ``y`` (in the panel's own units), ``colour``, ``dash`` (a canvas dash pattern) and ``width``)."""
        pieces, placed, start = [], [], 0
        for line in lines:
            t, y = np.asarray(line["t"], np.float32), np.asarray(line["y"], np.float32)
            pieces += [t, y]
            placed.append(dict({k: v for k, v in line.items() if k not in ("t", "y")}, start=start, size=int(t.size)))
            start += 2 * int(t.size)
        data = np.concatenate(pieces) if pieces else np.zeros(0, np.float32)
        rows = -(-len(panels) // cols)
        self.scene = dict(width=int(width), height=int(height), rows=rows, cols=cols, panels=panels, lines=placed,
                          data=memoryview(data.tobytes()))

    def curve(self, index: int):
        """The samples ``(t, y)`` of line ``index`` of the picture on display, as sent (float32, panel units)."""
        line = self.scene["lines"][index]
        start, size = line["start"], line["size"]
        data = np.frombuffer(self.scene["data"], np.float32)
        return data[start:start + size], data[start + size:start + 2 * size]

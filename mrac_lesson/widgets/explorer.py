"""The interactive explorer: sliders for Gamma, b_p and s_b whose figures answer at once.

``Explorer()`` builds an ipywidgets app around one matplotlib figure that
never leaves the kernel: every change of a control reruns
:func:`mrac_lesson.simulate` on the explorer's :class:`~mrac_lesson.spec.LoopSpec`
(default the lesson's example) with the controls' values, moves the existing
lines to the new data, renders the figure to PNG and hands the bytes to an
``ipywidgets.Image``. Nothing is rebuilt, no pyplot state is touched, and the
same code runs in JupyterLab, under nbval and headless in the tests. The lines
are drawn once by the functions of :mod:`mrac_lesson.plotting`.

Speed: text is what makes a matplotlib draw slow, so each panel's frame (axes,
ticks, labels) is kept as a bitmap per set of axis limits (:meth:`Explorer._compose`),
new limits are whole tick spacings (so nearby runs share frames), a change that
moves lines only draws lines, and the frames a reader may ask for next are drawn
ahead from the kernel's event loop (:meth:`Explorer._prepare_while_idle`): a
drag's next step at once, the views one control step away (the other sign
first) once the controls rest.

Figures: ``x_i`` against ``x_mi``; ``theta_hat`` with ``theta*`` dashed;
``V(t)`` with ``V(0)`` and the wrong-sign mixed term of ``04_wrong_sign``; ``u(t)``.
"""

from __future__ import annotations

import asyncio
import base64
import collections
import contextlib
import html
import itertools
import struct
import threading
import time
import warnings
import zlib

import ipywidgets as widgets
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox
from matplotlib.ticker import FuncFormatter, MaxNLocator, NullLocator, SymmetricalLogLocator

from . import plotting
from ..core.errors import MRACInputError, MRACWarning
from ..core.references import REFERENCE_KINDS
from ..core.simulation import simulate
from ..core.spec import LoopSpec, spec_from
from ..core.systems import SignDefiniteSet
from ..core.validation import as_positive_scalar

__all__ = ["Explorer", "BP_VALUES", "B_MINUS", "B_PLUS"]

#: The slider's admissible sets: b_p in B- = [-5, -0.1] or B+ = [0.1, 5].
B_MINUS, B_PLUS = SignDefiniteSet(-5.0, -0.1), SignDefiniteSet(0.1, 5.0)
#: Values of the b_p slider: B- and B+ in steps of 0.1 (zero excluded).
BP_VALUES = tuple(float(v) for v in np.round(np.concatenate([np.arange(-50, 0), np.arange(1, 51)]) * 0.1, 1))
#: Settings of the spec that the explorer's controls set (the others stay as in the spec).
CONTROLLED = ("Gamma", "b_p", "sign_b", "reference", "ref_amplitude", "ref_frequency", "t_final")
#: Controls whose neighbouring values are prepared first while idle, in this order (after the sign toggle):
#: the sliders whose next value changes the frame of several panels at once (the time axis, the size of
#: every signal). The other sliders' steps follow (a step of those changes one panel's frame now and then),
#: and the other kinds of command come last (a new kind changes every panel's frame, but is asked for less often).
NEIGHBOUR_ORDER = ("t_final", "ref_amplitude")
#: Frames kept, one bitmap per panel and set of axis limits (about 0.4 MB each at the default size).
FRAME_TILES = 48
#: Seconds the controls must rest before the frames of the neighbouring views are drawn ahead.
PREPARE_AFTER = 0.15
#: Seconds between two pieces of that work (each draws one panel's frame, a few tens of milliseconds).
PREPARE_PAUSE = 0.02


def _envelope(t, y, max_points: int = 1600):
    """Min/max envelope of ``y`` for display: about ``max_points`` points, peaks, first and last sample kept."""
    size = t.size
    if size <= max_points:
        return t, y
    per = int(np.ceil(2 * size / max_points))
    # whole blocks of `per` samples between the first sample and a tail of 1 .. per samples, both kept as they are
    body = ((size - 2) // per) * per
    tb = t[1:1 + body].reshape(-1, per)
    yb = y[1:1 + body].reshape(-1, per)
    i_min = np.argmin(yb, axis=1)
    i_max = np.argmax(yb, axis=1)
    first = np.minimum(i_min, i_max)
    second = np.maximum(i_min, i_max)
    rows = np.arange(tb.shape[0])
    t_out = np.column_stack([tb[rows, first], tb[rows, second]]).ravel()
    y_out = np.column_stack([yb[rows, first], yb[rows, second]]).ravel()
    return np.concatenate([t[:1], t_out, t[1 + body:]]), np.concatenate([y[:1], y_out, y[1 + body:]])


def _decade_above(value: float) -> float:
    """The power of ten at or above ``1.2 * value`` (the end of a symmetric-log axis), for ``value > 0``."""
    return float(10.0 ** np.ceil(np.log10(1.2 * value)))


#: Tick spacings of a linear axis, times a power of ten (the same steps as the limits of :func:`_sticky_ylim`).
TICK_STEPS = (1.0, 2.0, 2.5, 5.0, 10.0)


#: Ends of the time axis, times a power of ten (see :func:`_nice_ceiling`).
TIME_ENDS = (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)


def _round_up(value: float, mantissas) -> float:
    """The smallest of ``mantissas`` (increasing, ending at 10) times a power of ten that is >= ``value > 0``."""
    power = 10.0 ** np.floor(np.log10(value))
    return float(next(m for m in mantissas if m * power >= value * (1 - 1e-12)) * power)


def _tick_step(value: float) -> float:
    """The smallest of 1, 2, 2.5, 5 times a power of ten that is >= ``value`` (a tick spacing), for ``value > 0``."""
    return _round_up(value, TICK_STEPS)


def _sticky_ylim(ax, lo: float, hi: float, fresh: bool = False):
    """Set y-limits around ``[lo, hi]`` unless the current ones still fit well.

    Limits stay while the data fill at least 30 % of them, so that dragging a
    slider mostly moves lines and seldom redraws ticks; when the data leave
    them, the side they left by gets a quarter of the span as headroom
    (``fresh``: new limits in any case, without headroom: a new scale, a new
    figure). New limits are whole multiples of a tick spacing (about a quarter
    of the span: 1, 2, 2.5 or 5 times a power of ten), so the limits of nearby
    runs coincide and their frames recur (and are reused, see
    :meth:`Explorer._compose`); data that stay on one side of zero get a fifth
    of a spacing beyond it. On a symmetric-log axis the ends are whole decades,
    for the same reason.
    """
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return
    cur_lo, cur_hi = ax.get_ylim()
    span = hi - lo
    if not fresh and cur_lo <= lo and hi <= cur_hi and span >= 0.3 * (cur_hi - cur_lo):
        return
    if ax.get_yscale() == "symlog":
        ax.set_ylim(-_decade_above(-lo) if lo < 0 else -0.1, _decade_above(hi) if hi > 0 else 0.1)
        return
    if not span > 0:
        span = max(abs(hi), 1.0) * 0.2
    grow = 0.0 if fresh else 0.25 * span
    bottom = lo - 0.04 * span - (grow if lo < cur_lo else 0.0)
    top = hi + 0.04 * span + (grow if hi > cur_hi else 0.0)
    step = _tick_step((top - bottom) / 4)
    bottom = -0.2 * step if lo >= 0 > bottom else float(np.floor(bottom / step)) * step
    top = 0.2 * step if hi <= 0 < top else float(np.ceil(top / step)) * step
    ax.set_ylim(bottom, top)


def _nice_ceiling(value: float) -> float:
    """The smallest of 1, 1.5, 2, 3, 4, 5, 6, 8 times a power of ten that is >= ``value`` (an axis end).

    Dragging the horizon slider then changes the time axis only now and then, not at every step.
    """
    return _round_up(value, TIME_ENDS) if value > 0 else 1.0


def _set_scale(ax, scale: str):
    """Put the y axis of ``ax`` on ``scale`` ("linear" or "symlog", with the explorer's ticks)."""
    if scale == "symlog":
        ax.set_yscale("symlog", linthresh=1.0)
        ax.yaxis.set_major_locator(SymmetricalLogLocator(base=10, linthresh=1.0, subs=[1.0]))
        ax.yaxis.get_major_locator().set_params(numticks=5)
        ax.yaxis.set_minor_locator(NullLocator())  # minor ticks: many lines, little information
        ax.yaxis.set_major_formatter(FuncFormatter(_plain_symlog_label))
    else:
        ax.set_yscale("linear")
        ax.yaxis.set_major_locator(MaxNLocator(nbins=5, steps=TICK_STEPS))


def _slider_scale(control):
    """A slider's own even scale: ``(position of a value, value at a position, lowest and highest position, step)``.

    An option's index on a ``SelectionSlider``, the exponent on a ``FloatLogSlider``, the value itself on a
    ``FloatSlider``; one step of the slider is ``step`` along it.
    """
    if isinstance(control, widgets.SelectionSlider):
        options = list(control.options)
        return options.index, lambda p: options[int(round(p))], 0, len(options) - 1, 1
    if isinstance(control, widgets.FloatLogSlider):
        base = control.base
        return (lambda v: np.log10(v) / np.log10(base)), (lambda p: float(base ** p)), control.min, control.max, \
            control.step
    return float, float, control.min, control.max, control.step


def _at(control, position):
    """The value of ``control`` at ``position`` on its scale (:func:`_slider_scale`), ``None`` outside its range."""
    _, value_at, lo, hi, _ = _slider_scale(control)
    return value_at(position) if lo - 1e-9 <= position <= hi + 1e-9 else None


def _one_step_away(control):
    """The values of a slider one step below and above its value, within its range.

    A ``FloatSlider`` steps by ``step``, a ``FloatLogSlider`` by ``step`` in the exponent, a
    ``SelectionSlider`` to the neighbouring options; a ``Dropdown`` goes to any other option.
    """
    if isinstance(control, widgets.Dropdown):
        return [value for value in control.options if value != control.value]
    position, _, _, _, step = _slider_scale(control)
    here = position(control.value)
    return [value for value in (_at(control, here - step), _at(control, here + step)) if value is not None]


def _plain_symlog_label(value, _position=None) -> str:
    """Tick labels of a symmetric-log axis as plain text (``-1e+03``): mathtext is what makes a redraw slow."""
    if value == 0:
        return "0"
    return f"{value:.0e}".replace("e+0", "e").replace("e-0", "e-").replace("e+", "e") if abs(value) >= 1e4 \
        else f"{value:g}"


def _log_slider(value: float, lo: float, hi: float, step: float = 0.05, **kwargs):
    """A FloatLogSlider on ``[lo, hi]`` whose grid of exponents passes through ``log10(value)``.

    The browser snaps a slider's value to its grid and sends the snapped value
    back; with the default on the grid the lesson's example stays exact.
    """
    centre = np.log10(value)
    below = np.floor((centre - np.log10(lo)) / step + 1e-9)
    above = np.floor((np.log10(hi) - centre) / step + 1e-9)
    return widgets.FloatLogSlider(value=value, base=10, min=centre - below * step, max=centre + above * step,
                                  step=step, readout_format=".3g", **kwargs)


def _grid_cells(fig, axes):
    """For each axes of a grid, the rectangle of the canvas it owns, in whole pixels ``(x0, y0, x1, y1)``.

    A cell is the axes' box grown to the middle of each gap (to the figure's edge at the border); the
    cells tile the canvas exactly, so a cell's bitmap can be copied and put back without seams.
    """
    width, height = fig.canvas.get_width_height()
    boxes = {ax: ax.get_position() for ax in axes}
    xs = sorted({round(b.x0, 6) for b in boxes.values()})
    ys = sorted({round(b.y0, 6) for b in boxes.values()})
    cells = {}
    for ax, b in boxes.items():
        left = 0.0 if round(b.x0, 6) == xs[0] else 0.5 * (b.x0 + max(o.x1 for o in boxes.values() if o.x1 <= b.x0))
        right = 1.0 if round(b.x0, 6) == xs[-1] else 0.5 * (b.x1 + min(o.x0 for o in boxes.values() if o.x0 >= b.x1))
        bottom = 0.0 if round(b.y0, 6) == ys[0] else 0.5 * (b.y0 + max(o.y1 for o in boxes.values() if o.y1 <= b.y0))
        top = 1.0 if round(b.y0, 6) == ys[-1] else 0.5 * (b.y1 + min(o.y0 for o in boxes.values() if o.y0 >= b.y1))
        cells[ax] = (round(left * width), round(bottom * height), round(right * width), round(top * height))
    return cells


#: The widest tick labels the explorer's axes are laid out for, by side (the axis names stay clear of them).
WIDEST_TICK_LABEL = {"left": "\u22120.025", "right": "\u22120.0015"}


def _fix_axis_labels(fig, axes):
    """Pin every axis name of ``axes`` where matplotlib puts it now, clear of tick labels up to
    :data:`WIDEST_TICK_LABEL` wide (the first draw of the figure happens here).

    Otherwise each draw measures every tick label of the axes and its siblings to place the name (about a
    fifth of the time of a frame); pinned, a frame's drawing skips that pass.
    """
    canvas = fig.canvas
    canvas.draw()
    renderer = canvas.get_renderer()
    for ax in axes:
        box = ax.get_window_extent(renderer)
        for axis in (ax.xaxis, ax.yaxis):
            if not axis.label.get_text():
                continue
            if axis is ax.xaxis:  # below the tick labels, whose height does not change: where it is
                x, y_px = axis.label.get_position()
                axis.set_label_coords(x, (y_px - box.y0) / box.height)
                continue
            x_px, y = axis.label.get_position()
            labels = [t for t in axis.get_ticklabels() if t.get_visible() and t.get_text()]
            now = max((t.get_window_extent(renderer).width for t in labels), default=0.0)
            font = labels[0].get_fontproperties() if labels else axis.label.get_fontproperties()
            side = axis.get_label_position()
            widest, _, _ = renderer.get_text_width_height_descent(WIDEST_TICK_LABEL[side], font, ismath=False)
            shift = max(0.0, widest - now)
            right = side == "right"
            x_px = x_px + shift if right else x_px - shift
            axis.set_label_coords((x_px - box.x0) / box.width, y)


def _png_chunk(tag: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))


def png_bytes(rgba) -> bytes:
    """A PNG of the image ``rgba`` (height x width x 4 uint8): RGBA, filter none, deflate level 1.

    The figure is mostly flat colour, so the row filters a general encoder tries buy nothing here, and
    leaving the (opaque) alpha in costs less than taking it out; this writes the same pixels as Pillow's
    fastest setting in about a third of the time (a redraw's largest part).
    """
    height, width = rgba.shape[:2]
    rows = np.empty((height, 1 + 4 * width), np.uint8)  # each row: filter type 0, then R G B A ...
    rows[:, 0] = 0
    rows[:, 1:] = np.asarray(rgba, np.uint8).reshape(height, 4 * width)
    header = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)  # 8 bits, truecolour with alpha, no interlace
    return (b"\x89PNG\r\n\x1a\n" + _png_chunk(b"IHDR", header)
            + _png_chunk(b"IDAT", zlib.compress(rows, 1)) + _png_chunk(b"IEND", b""))


def _v_dot_held(result) -> bool:
    """True when the chain-rule V_dot stayed <= 0 along the run (to rounding)."""
    scale = max(1.0, float(np.max(np.abs(result.V_dot))))
    return bool(np.max(result.V_dot) <= 1e-9 * scale)


class Explorer:
    """Sliders for the lesson's loop and four live figures.

    Parameters
    ----------
    spec : LoopSpec, optional
        The loop to explore (default :data:`~mrac_lesson.spec.LESSON_EXAMPLE`); the controls start at its values
        and the reset button returns to them. ``Gamma`` must be diagonal (one slider per entry).
    width, height, dpi : float
        Size of the rendered figure in inches and its resolution.
    **changes
        Settings applied to ``spec`` first, as in :func:`mrac_lesson.simulate`.

    Attributes
    ----------
    controls : dict of ipywidgets
        ``gamma_0 ... gamma_n`` (log sliders), ``gamma_scale``, ``b_p``,
        ``sign_b``, ``reference``, ``ref_amplitude``, ``ref_frequency``,
        ``t_final`` and the ``reset`` button.
    status : ipywidgets.HTML
        The final tracking error, peak ``|u|``, whether ``V_dot <= 0`` held,
        or the time and cause of a stop (:attr:`status_line` is the same as plain text).
    image : ipywidgets.Image
        The figure, redrawn after every change.
    result : SimulationResult or None
        The run on display (``None`` after an invalid input).
    last_error : Exception or None
        An unexpected error of the last update (shown in the status, never raised).
    frames_drawn, frames_prepared : int
        Panel frames drawn because a view needed them, and drawn ahead while the controls rested.
    preparation_error : Exception or None
        An error met while drawing ahead (which then stops; the views are drawn when asked for).
    widget : ipywidgets.Widget
        The whole app; displaying the explorer displays it (with a PNG of the figure for viewers without a kernel).
    """

    def __init__(self, spec: LoopSpec | None = None, *, width=10.5, height=6.8, dpi=80, **changes):
        self.spec = spec_from(spec, changes)
        gamma = self.spec.Gamma_matrix
        if np.count_nonzero(gamma - np.diag(np.diag(gamma))):
            raise MRACInputError("Gamma", "the explorer sets Gamma with one slider per diagonal entry: give a "
                                          "diagonal Gamma")
        if self.spec.b_p not in BP_VALUES:
            raise MRACInputError("b_p", f"the explorer's slider takes b_p in [-5, -0.1] or [0.1, 5] in steps of "
                                        f"0.1, got {self.spec.b_p:g}")
        width = as_positive_scalar(width, "width")
        height = as_positive_scalar(height, "height")
        dpi = as_positive_scalar(dpi, "dpi")
        self.n = self.spec.order
        self.result = None
        self.last_error = None
        self.updates = 0
        self.status_line = ""
        self._holding = False
        self._lock = threading.RLock()  # held while the figure is drawn
        self._pending = None  # the next step of drawing ahead: (event loop, handle)
        self._generation = 0  # counts the redraws: drawing ahead for an older view stops
        self._update_waiting = False
        self.frames_prepared = 0
        self.frames_drawn = 0
        self.preparation_error = None
        self._build_controls()
        self._build_figure(width, height, dpi)
        self.status = widgets.HTML(layout=widgets.Layout(min_height="2.5em"))
        self.status.add_class("mrac-status")
        self.image = widgets.Image(format="png", layout=widgets.Layout(width=f"{int(width * dpi)}px"))
        self.image.add_class("mrac-figure")
        self.widget = self._layout()
        self.update()
        for name, control in self.controls.items():
            if name != "reset":
                control.observe(self._on_change, names="value")
        self.controls["reset"].on_click(lambda _button: self.reset())

    # construction ---------------------------------------------------------
    def _build_controls(self):
        slider = dict(continuous_update=True, style={"description_width": "7em"},
                      layout=widgets.Layout(width="24em"))
        spec = self.spec
        c = {}
        labels = [f"Γ x{i + 1}" for i in range(self.n)] + ["Γ r"]
        for i, (label, value) in enumerate(zip(labels, np.diag(spec.Gamma_matrix))):
            c[f"gamma_{i}"] = _log_slider(float(value), 0.01, 100.0, description=label, **slider)
        c["gamma_scale"] = _log_slider(1.0, 0.01, 100.0, description="Γ scale", **slider)
        c["b_p"] = widgets.SelectionSlider(options=BP_VALUES, value=spec.b_p, description="b_p (plant)", **slider)
        c["sign_b"] = widgets.ToggleButtons(options=[("+1", 1.0), ("-1", -1.0)], value=spec.sign_b,
                                            description="s_b (law)", tooltips=["s_b = +1", "s_b = -1"],
                                            style={"description_width": "7em", "button_width": "4em"})
        kind = spec.reference if isinstance(spec.reference, str) else "step"
        c["reference"] = widgets.Dropdown(options=REFERENCE_KINDS, value=kind, description="reference",
                                          style={"description_width": "7em"})
        c["ref_amplitude"] = widgets.FloatSlider(value=spec.ref_amplitude, min=0.1, max=3.0, step=0.1,
                                                 description="amplitude", **slider)
        c["ref_frequency"] = _log_slider(spec.ref_frequency, 0.01, 5.0, description="freq. (Hz)", **slider)
        c["t_final"] = widgets.FloatSlider(value=spec.t_final, min=2.0, max=60.0, step=1.0, description="t_final (s)",
                                           **slider)
        c["reset"] = widgets.Button(description="reset to the starting settings", icon="undo",
                                    layout=widgets.Layout(width="24em"))
        for name, control in c.items():
            control.add_class(f"mrac-{name.replace('_', '-')}")
        self.admissible = widgets.HTML()
        self.controls = c

    def _build_figure(self, width, height, dpi):
        # Fixed margins instead of a layout engine: a layout pass costs more than the whole simulation.
        fig = Figure(figsize=(width, height), dpi=dpi)
        fig.subplots_adjust(left=0.08, right=0.975, bottom=0.08, top=0.95, wspace=0.46, hspace=0.36)
        FigureCanvasAgg(fig)
        ax_track, ax_theta, ax_V, ax_u = fig.subplots(2, 2).ravel()
        ax_mixed = ax_V.twinx()
        first = simulate(self.spec)  # the lines are drawn once, from this run
        lines = {}
        lines["x"], lines["xm"] = plotting.plot_tracking(ax_track, first, states=None, legend=None)
        ax_track.set_ylabel("state (state units)")
        lines["theta"], lines["theta_star"] = plotting.plot_parameters(ax_theta, first, legend=None)
        lines["V"], lines["V0"] = [[line] for line in plotting.plot_lyapunov(ax_V, first, legend=None)]
        ax_V.set_title("Lyapunov function and mixed term")
        lines["mixed"] = plotting.plot_mixed_term(ax_mixed, first)
        lines["u"] = plotting.plot_control(ax_u, first)
        self._axes = (ax_track, ax_theta, ax_V, ax_mixed, ax_u)
        self._stop_marks = [ax.axvline(0.0, color="r", lw=1.0, alpha=0.7, visible=False)
                            for ax in (ax_track, ax_theta, ax_V, ax_u)]
        # legends outside the data area, so that they never cover a curve
        ax_track.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), fontsize="x-small", ncols=2 * self.n,
                        frameon=False, borderaxespad=0.1)
        ax_theta.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), fontsize="x-small", ncols=self.n + 1,
                        frameon=False, borderaxespad=0.1)
        ax_V.legend(handles=lines["V"] + lines["V0"] + lines["mixed"], loc="lower left", bbox_to_anchor=(0.0, 1.0),
                    fontsize="x-small", ncols=3, frameon=False, borderaxespad=0.1)
        # plain-text labels and fixed title places: mathtext and the title's placement pass slow a frame down
        ax_V.set_ylabel("V (energy units)")
        ax_u.set_ylabel("u (input units)")
        for ax in (ax_track, ax_theta, ax_V):
            ax.set_title("", y=1.0)
        ax_u.set_title(ax_u.get_title(), y=1.0)
        ax_V.set_zorder(ax_mixed.get_zorder() + 1)  # V and its legend above the mixed term
        ax_V.patch.set_visible(False)
        # the panels share one time axis: its tick labels and its name on the bottom row only
        for ax in (ax_track, ax_theta):
            ax.tick_params(labelbottom=False)
            ax.set_xlabel("")
        for ax in self._axes:
            _set_scale(ax, "linear")  # the explorer's ticks from the start, as after a return from symlog
            ax.xaxis.set_major_locator(MaxNLocator(nbins=6))
        # The frame (axes, ticks, labels) is kept as one bitmap per panel (a cell of the grid) for each set
        # of axis limits met, most recent last; a panel's legend never changes and is drawn once.
        self._panels = ((ax_track,), (ax_theta,), (ax_mixed, ax_V), (ax_u,))
        self._tiles = collections.OrderedDict()
        self._set_view(first, fresh=True)
        _fix_axis_labels(fig, self._axes)
        self.figure = fig
        self._lines = lines
        cells = _grid_cells(fig, [group[-1] for group in self._panels])
        self._cells = [Bbox.from_extents(*cells[group[-1]]) for group in self._panels]
        self._legends = [group[-1].get_legend() for group in self._panels]
        renderer = fig.canvas.get_renderer()
        fig.patch.draw(renderer)
        for legend in self._legends:
            if legend is not None:
                legend.draw(renderer)
        self._cell_backgrounds = [fig.canvas.copy_from_bbox(cell) for cell in self._cells]

    def _layout(self):
        c = self.controls
        gammas = widgets.VBox([c[f"gamma_{i}"] for i in range(self.n + 1)] + [c["gamma_scale"]])
        plant = widgets.VBox([c["b_p"], self.admissible, c["sign_b"]])
        command = widgets.VBox([c["reference"], c["ref_amplitude"], c["ref_frequency"], c["t_final"], c["reset"]])
        app = widgets.VBox([widgets.HBox([gammas, plant, command]), self.status, self.image])
        app.add_class("mrac-explorer")
        return app

    # state -------------------------------------------------------------------
    def parameters(self) -> dict:
        """The settings the controls give (keywords of :meth:`LoopSpec.replace`)."""
        return self._parameters_of(self._current_values())

    def _current_values(self) -> dict:
        """The value of each control, by name (the reset button has none)."""
        return {name: control.value for name, control in self.controls.items() if name != "reset"}

    def _parameters_of(self, values: dict) -> dict:
        """The settings given by ``values``, a value for each control by name."""
        gamma = [values[f"gamma_{i}"] * values["gamma_scale"] for i in range(self.n + 1)]
        return dict(Gamma=gamma, b_p=float(values["b_p"]), sign_b=float(values["sign_b"]),
                    reference=values["reference"], ref_amplitude=values["ref_amplitude"],
                    ref_frequency=values["ref_frequency"], t_final=values["t_final"])

    def _neighbours(self):
        """Settings one control step away from the current ones, the likeliest next first.

        The other sign, then the sliders of :data:`NEIGHBOUR_ORDER` one step down and up, then the other
        sliders one step down and up, then the other kinds of command: views a reader may ask for next,
        drawn while the kernel waits (:meth:`_prepare_while_idle`).
        """
        values = self._current_values()
        yield self._parameters_of(dict(values, sign_b=-values["sign_b"]))
        rest = [name for name in values if name not in NEIGHBOUR_ORDER + ("sign_b", "reference")]
        for name in NEIGHBOUR_ORDER + tuple(rest) + ("reference",):
            control = self.controls[name]
            if control.disabled:
                continue
            for value in _one_step_away(control):
                yield self._parameters_of(dict(values, **{name: value}))

    def _momentum(self, change):
        """The settings one more step on from ``change`` (a slider's move), where a drag goes next; else ``None``.

        A slider moved from ``old`` to ``new`` goes on as far again along its own scale (:func:`_slider_scale`:
        ``new + (new - old)``, the same factor on a log slider, the next option of a selection slider), if that
        is within its range.
        """
        if change is None:
            return None
        control, old, new = change["owner"], change["old"], change["new"]
        name = next((key for key, value in self.controls.items() if value is control), None)
        if name is None or control.disabled or old == new:
            return None
        if not isinstance(control, (widgets.SelectionSlider, widgets.FloatLogSlider, widgets.FloatSlider)):
            return None  # the sign toggle, the kind of command: no direction to go on in
        position = _slider_scale(control)[0]
        value = _at(control, 2 * position(new) - position(old))
        if value is None:
            return None
        return self._parameters_of(dict(self._current_values(), **{name: value}))

    def reset(self):
        """Put every control back to the explorer's starting spec and redraw once."""
        c = self.controls
        spec = self.spec
        with self._held():
            for i, value in enumerate(np.diag(spec.Gamma_matrix)):
                c[f"gamma_{i}"].value = float(value)
            c["gamma_scale"].value = 1.0
            for name in CONTROLLED[1:]:
                value = getattr(spec, name)
                c[name].value = value if name != "reference" or isinstance(value, str) else "step"
        self.update()

    @contextlib.contextmanager
    def _held(self):
        """Change several controls with a single redraw at the end."""
        self._holding = True
        try:
            yield
        finally:
            self._holding = False

    def _on_change(self, change):
        if not self._holding:
            self._refresh(change)

    def update(self):
        """Simulate with the current controls and redraw; never raises.

        Thread-safe: a kernel may deliver the widgets' messages on another thread than the cells'
        (JupyterLab's subshells), and one figure must never be drawn by two threads at once.
        """
        self._refresh(None)

    def _refresh(self, change):
        """Redraw after ``change`` (a traitlets change of one control, or ``None``), then draw ahead."""
        self._update_waiting = True  # drawing ahead gives way (a lock is not fair between threads)
        with self._lock:
            self._update_waiting = False
            self._update()
            self._prepare_while_idle(change)

    def _update(self):
        self.updates += 1
        self.last_error = None
        params = self.parameters()
        b_p = params["b_p"]
        kind, B = ("B+", B_PLUS) if b_p in B_PLUS else ("B-", B_MINUS)
        self.admissible.value = (f"<small>admissible set {kind} = [{B.b_lo:g}, {B.b_hi:g}] (zero excluded); "
                                 f"sgn b_p = {B.sign_b:+.0f}</small>")
        # the frequency does nothing to a step: the slider says so by being disabled
        self.controls["ref_frequency"].disabled = params["reference"] == "step"
        try:
            with warnings.catch_warnings(record=True) as caught:  # shown in the status line, not as warnings
                warnings.simplefilter("always", MRACWarning)
                self.result = simulate(self.spec.replace(**params))
                self._draw(self.result)
            notes = [str(w.message) for w in caught if issubclass(w.category, MRACWarning)]
            self.status_line = "  |  ".join([self.describe(self.result)] + notes)
            alarm = (not self.result.success or self.result.sign_mismatch or not _v_dot_held(self.result)
                     or bool(notes))
        except Exception as exc:  # shown in the status line: a student never sees a traceback
            self.result = None
            self._clear_lines()
            if isinstance(exc, MRACInputError):
                self.status_line = f"Invalid input: {exc}"
            else:
                self.last_error = exc
                self.status_line = f"Internal error: {type(exc).__name__}: {exc}"
            alarm = True
        colour = "#b00" if alarm else "inherit"
        self.status.value = f"<span style='color:{colour}'>{html.escape(self.status_line)}</span>"
        try:
            self._render()
        except Exception as exc:  # pragma: no cover - a drawing failure is reported, never raised
            self.last_error = exc
            self.status.value = f"<span style='color:#b00'>Internal error while drawing: {html.escape(str(exc))}</span>"

    @staticmethod
    def describe(result) -> str:
        """One plain-text status line for ``result``."""
        peak_u = float(np.max(np.abs(result.u)))
        if result.success:
            held = "yes" if _v_dot_held(result) else "no"
            warning = "  |  implemented sign opposite to sgn b_p" if result.sign_mismatch else ""
            return (f"final tracking error ‖e(T)‖ = {result.final_error_norm:.3e}  |  peak |u| = {peak_u:.3g}  |  "
                    f"V̇ ≤ 0 held: {held}{warning}")
        return f"{result.message}  |  {result.t.size} samples kept, peak |u| = {peak_u:.3g}"

    def _clear_lines(self):
        for group in ("x", "xm", "theta", "V", "mixed", "u"):
            for line in self._lines[group]:
                line.set_data([], [])
        for mark in self._stop_marks:
            mark.set_visible(False)

    def _draw(self, res):
        """Move the existing artists to the run ``res``; change axis limits only when the data leave them."""
        L = self._lines
        t = res.t
        for i in range(self.n):
            L["x"][i].set_data(*_envelope(t, res.x[:, i]))
            L["xm"][i].set_data(*_envelope(t, res.xm[:, i]))
        for k, line in enumerate(L["theta"]):
            line.set_data(*_envelope(t, res.theta[:, k]))
            L["theta_star"][k].set_ydata([res.theta_star[k]] * 2)
        L["V"][0].set_data(*_envelope(t, res.V))
        L["V0"][0].set_ydata([res.V[0]] * 2)
        L["mixed"][0].set_data(*_envelope(t, res.mixed_term))
        L["u"][0].set_data(*_envelope(t, res.u))
        for mark in self._stop_marks:
            mark.set_visible(res.t_stop is not None)
            if res.t_stop is not None:
                mark.set_xdata([res.t_stop] * 2)
        self._set_view(res)

    def _set_view(self, res, fresh: bool = False):
        """The scale and the limits of every panel for the run ``res`` (the frame; the lines are not touched).

        A diverged run is shown up to just past its stop, on a symmetric-log scale that shows the growth.
        The y-limits stay while they fit (:func:`_sticky_ylim`), unless ``fresh`` or the scale changes.
        """
        ax_track, ax_theta, ax_V, ax_mixed, ax_u = self._axes
        diverged = res.t_stop is not None
        x_end = _nice_ceiling(min(res.t_final, 1.15 * res.t_stop) if diverged else res.t_final)
        scale = "symlog" if diverged else "linear"
        fresh = set(self._axes) if fresh else set()
        for ax in self._axes:
            if ax.get_yscale() != scale:
                _set_scale(ax, scale)
                fresh.add(ax)
        # the last sample of a diverged run is past the bound, often by orders of magnitude (the growth
        # outruns any step): the limits leave it out and its line leaves the panel there, so that the
        # frames of nearby runs coincide
        n = res.t.size - 1 if diverged and res.t.size > 1 else res.t.size
        spans = [
            (ax_track, np.concatenate([res.x[:n].ravel(), res.xm[:n].ravel()])),
            (ax_theta, np.concatenate([res.theta[:n].ravel(), res.theta_star])),
            (ax_V, np.append(res.V[:n], 0.0)),
            (ax_mixed, np.append(res.mixed_term[:n], [-1e-3, 1e-3])),
            (ax_u, res.u[:n]),
        ]
        ranges = {}
        for ax, values in spans:
            ranges[ax] = (float(np.nanmin(values)), float(np.nanmax(values)))
            _sticky_ylim(ax, *ranges[ax], fresh=ax in fresh)
            if ax.get_xlim() != (0.0, x_end):
                ax.set_xlim(0.0, x_end)
        if diverged:
            self._reuse_symlog_frames(ranges)

    def _reuse_symlog_frames(self, ranges):
        """Give each symmetric-log panel the limits of a frame in the cache, when one fits the data as well.

        The runs of nearby settings diverge to quite different sizes, so their decades differ; a cached
        frame (same time axis) whose limits hold the data ``ranges`` (``{axes: (lo, hi)}``) and whose every
        end is within a factor of ten of the one :func:`_sticky_ylim` chose shows them as well, and costs
        nothing to draw. The most recently used such frame wins.
        """
        def near(have, want, data):
            (a, b), (c, d), (lo, hi) = have, want, data
            return a <= lo and hi <= b and abs(a) <= 10 * abs(c) and abs(b) <= 10 * abs(d)

        for index, group in enumerate(self._panels):
            want = [ax.get_ylim() for ax in group]
            xlim = group[0].get_xlim()
            for key in reversed(self._tiles):
                if key[:3] == (index, "symlog", xlim) and key[3:] != tuple(want) and all(
                        near(have, w, ranges[ax]) for have, w, ax in zip(key[3:], want, group)):
                    for ax, ylim in zip(group, key[3:]):
                        ax.set_ylim(ylim)
                    break

    def _view(self):
        """The current frame of every panel: scale and limits (restored by :meth:`_restore_view`)."""
        return [(ax.get_yscale(), ax.get_xlim(), ax.get_ylim()) for ax in self._axes]

    @contextlib.contextmanager
    def _showing(self, run):
        """Inside the block, the axes show the frame of ``run``; after it, the view on display again."""
        shown = self._view()
        try:
            self._set_view(run)
            yield
        finally:
            self._restore_view(shown)

    def _restore_view(self, view):
        for ax, (scale, xlim, ylim) in zip(self._axes, view):
            if ax.get_yscale() != scale:
                _set_scale(ax, scale)
            ax.set_xlim(xlim)
            ax.set_ylim(ylim)

    def _moving_artists(self):
        L = self._lines
        ax_track, ax_theta, ax_V, ax_mixed, ax_u = self._axes
        on_axes = [(ax_track, L["x"] + L["xm"]), (ax_theta, L["theta"] + L["theta_star"]), (ax_mixed, L["mixed"]),
                   (ax_V, L["V"] + L["V0"]), (ax_u, L["u"])]  # in the order of a full draw (V above the mixed term)
        on_axes += [(mark.axes, [mark]) for mark in self._stop_marks]
        return on_axes

    def _frame_key(self, index):
        """What the frame of panel ``index`` depends on: its scale and its axis limits."""
        group = self._panels[index]
        return (index, group[0].get_yscale(), group[0].get_xlim()) + tuple(ax.get_ylim() for ax in group)

    def _compose(self):
        """Put the frame and the moving lines of the current state on the canvas.

        Each panel's frame comes from :attr:`_tiles` when its scale and limits
        were met before; otherwise its cell is reset to the background (with
        the legend) and only its axes are drawn, with the lines hidden, and the
        bitmap is kept (the :data:`FRAME_TILES` most recent). Text is what
        makes a draw slow, so a slider that moves lines only draws lines, and
        going back to a view seen before (the sign toggle, the reset) costs no
        more.
        """
        canvas = self.figure.canvas
        moving = self._moving_artists()
        missing = []
        for index in range(len(self._panels)):
            key = self._frame_key(index)
            tile = self._tiles.get(key)
            if tile is None:
                missing.append((index, key))
            else:
                self._tiles.move_to_end(key)
                canvas.restore_region(tile)
        if missing:
            self._draw_tiles(missing)
            self.frames_drawn += len(missing)
        for ax, artists in moving:
            for artist in artists:
                if artist.get_visible():
                    ax.draw_artist(artist)

    def _draw_tiles(self, missing):
        """Draw the frames of the panels ``missing`` ((index, key) pairs) into their cells and keep them."""
        for index, key in missing:
            self._keep_tile(key, self._draw_cell(index, self._panels[index]))

    def _keep_tile(self, key, tile):
        self._tiles[key] = tile
        while len(self._tiles) > FRAME_TILES:
            self._tiles.popitem(last=False)

    def _draw_cell(self, index, axes, start=None):
        """Draw ``axes`` of panel ``index`` (lines and legends hidden) into its cell, over ``start`` (a bitmap
        of the cell; by default its background with the legend), and return the cell's bitmap."""
        canvas = self.figure.canvas
        renderer = canvas.get_renderer()
        hidden = [a for _, artists in self._moving_artists() for a in artists if a.get_visible()]
        hidden += [legend for legend in self._legends if legend is not None and legend.get_visible()]
        for artist in hidden:
            artist.set_visible(False)
        try:
            canvas.restore_region(self._cell_backgrounds[index] if start is None else start)
            for ax in axes:
                ax.draw(renderer)
            return canvas.copy_from_bbox(self._cells[index])
        finally:
            for artist in hidden:
                artist.set_visible(True)

    def _render(self):
        """Compose the figure (:meth:`_compose`) and put it, as a PNG, in the image widget."""
        self._compose()
        self.image.value = png_bytes(np.asarray(self.figure.canvas.buffer_rgba()))

    # drawing ahead -----------------------------------------------------------
    def _prepare_while_idle(self, change=None):
        """Draw the frames of the views a reader may ask for next, a panel at a time, between messages.

        Runs from the kernel's event loop (JupyterLab, Voila). After ``change`` (a slider's move), the
        settings one more step along it (:meth:`_momentum`) are prepared at once: a drag that goes on finds
        its frame drawn, and one that stops cost nothing visible. The views one control step away
        (:meth:`_neighbours`) follow once the controls have rested :data:`PREPARE_AFTER` seconds,
        one panel's frame at a time with a pause of :data:`PREPARE_PAUSE` after each: a control moved
        meanwhile waits for one panel's drawing at most, and cancels the rest. The frames go to the
        cache of :meth:`_compose`, so the sign toggle, a slider's next step or another reference finds
        its frame drawn. Without a running event loop (a script, the tests) nothing is drawn ahead.
        """
        self._generation += 1
        generation = self._generation
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            loop = None
        if self._pending is not None and self._pending[0] is loop:
            self._pending[1].cancel()
        self._pending = None
        if loop is None:
            return
        rested = loop.time() + PREPARE_AFTER
        momentum = self._momentum(change)
        work = self._preparations(momentum)

        def step():
            # a redraw since, or one waiting (on this thread or another), makes this work obsolete
            if self._update_waiting or generation != self._generation or not self._lock.acquire(blocking=False):
                if generation == self._generation:
                    self._pending = None  # still the latest work: it ends here
                return
            try:
                self._pending = None
                piece = next(work)
                if piece == "rest":  # the views one step away wait until the controls rest
                    self._pending = (loop, loop.call_at(max(rested, loop.time()), step))
                else:  # a pause after a drawing: a control's message needs a few turns of the event loop
                    self._pending = (loop, loop.call_later(PREPARE_PAUSE if piece else 0.005, step))
            except StopIteration:
                return
            except Exception as exc:  # only a cache: a failure costs speed, and is kept for whoever looks
                self.preparation_error = exc
            finally:
                self._lock.release()

        self._pending = (loop, loop.call_later(0.005, step) if momentum is not None else loop.call_at(rested, step))

    async def drawn_ahead(self, timeout: float = 30.0):
        """Wait, in the running event loop, until the drawing ahead after the last change has finished.

        Returns at once when nothing is being drawn ahead; raises ``TimeoutError`` after ``timeout`` seconds.
        """
        deadline = time.monotonic() + timeout
        while self._pending is not None:
            if time.monotonic() > deadline:
                raise TimeoutError(f"the explorer was still drawing ahead after {timeout:g} s")
            await asyncio.sleep(0.01)

    def _preparations(self, momentum=None):
        """Draw the missing frame tiles of ``momentum`` (settings, or ``None``), then ``"rest"``, then those
        of each view of :meth:`_neighbours`; yield after each piece of work (``True`` when it drew a frame,
        ``False`` when the view needed none).

        The tiles of the views on display and of the views prepared are kept as the most recently used
        ones, at most :data:`FRAME_TILES` in all (the likeliest views first), so a rest never evicts what
        it prepared or what is shown.
        """
        panels = range(len(self._panels))
        shown_keys = [self._frame_key(i) for i in panels]
        kept = set(shown_keys)
        for params in itertools.chain([momentum] if momentum is not None else [], ["rest"], self._neighbours()):
            if params == "rest":
                yield "rest"
                continue
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", MRACWarning)
                    run = simulate(self.spec.replace(**params))
                    run.V  # noqa: B018 - the diagnostics, here rather than inside a frame's drawing
            except MRACInputError:
                continue
            while True:
                with self._showing(run):
                    keys = [self._frame_key(i) for i in panels]
                    if len(kept | set(keys)) > FRAME_TILES:
                        return
                    missing = [(i, key) for i, key in zip(panels, keys) if key not in self._tiles]
                    if missing:
                        index, key = missing[0]
                        group = self._panels[index]
                        partial = self._draw_cell(index, group[:1])
                if missing:  # a panel of two axes (V and the mixed term) is two pieces of work
                    for ax in group[1:]:
                        yield True
                        with self._showing(run):
                            partial = self._draw_cell(index, [ax], partial)
                    self._keep_tile(key, partial)
                    self.frames_prepared += 1
                kept.update(keys)
                for key in keys + shown_keys:  # the shown view stays the most recent
                    if key in self._tiles:
                        self._tiles.move_to_end(key)
                yield bool(missing)
                if len(missing) <= 1:
                    break

    def _repr_mimebundle_(self, **kwargs):
        """The live widget, plus a PNG of the figure and the status line for viewers without a kernel."""
        bundle = self.widget._repr_mimebundle_(**kwargs)
        data = bundle[0] if isinstance(bundle, tuple) else bundle
        png = base64.b64encode(bytes(self.image.value)).decode("ascii")  # as a notebook stores a PNG
        data = dict(data, **{"image/png": png, "text/plain": self.status_line})
        return (data, bundle[1]) if isinstance(bundle, tuple) else data

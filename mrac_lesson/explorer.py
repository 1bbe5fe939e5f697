"""The interactive explorer: sliders for Gamma, b_p and s_b whose figures answer at once.

``Explorer()`` builds an ipywidgets app around one matplotlib figure that
never leaves the kernel: every change of a control reruns
:func:`mrac_lesson.simulate` on the explorer's :class:`~mrac_lesson.spec.LoopSpec`
(default the lesson's example) with the controls' values, moves the existing
lines to the new data, renders the figure to PNG and hands the bytes to an
``ipywidgets.Image``. Nothing is rebuilt, no pyplot state is touched, and the
same code runs in JupyterLab, under nbval and headless in the tests. The lines
are drawn once by the functions of :mod:`mrac_lesson.plotting`.

Figures: ``x_i`` against ``x_mi``; ``theta_hat`` with ``theta*`` dashed;
``V(t)`` with ``V(0)`` and the wrong-sign mixed term of ``04_wrong_sign``; ``u(t)``.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import warnings

import ipywidgets as widgets
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from matplotlib.ticker import FuncFormatter, MaxNLocator, SymmetricalLogLocator
from PIL import Image

from . import plotting
from .errors import MRACInputError, MRACWarning
from .references import REFERENCE_KINDS
from .simulation import simulate
from .spec import LoopSpec, spec_from
from .systems import SignDefiniteSet
from .validation import as_positive_scalar

__all__ = ["Explorer", "BP_VALUES", "B_MINUS", "B_PLUS"]

#: The slider's admissible sets: b_p in B- = [-5, -0.1] or B+ = [0.1, 5].
B_MINUS, B_PLUS = SignDefiniteSet(-5.0, -0.1), SignDefiniteSet(0.1, 5.0)
#: Values of the b_p slider: B- and B+ in steps of 0.1 (zero excluded).
BP_VALUES = tuple(float(v) for v in np.round(np.concatenate([np.arange(-50, 0), np.arange(1, 51)]) * 0.1, 1))
#: Settings of the spec that the explorer's controls set (the others stay as in the spec).
CONTROLLED = ("Gamma", "b_p", "sign_b", "reference", "ref_amplitude", "ref_frequency", "t_final")


def _envelope(t, y, max_points: int = 1600):
    """Min/max envelope of ``y`` for display: at most ``max_points`` points, peaks kept."""
    size = t.size
    if size <= max_points:
        return t, y
    per = int(np.ceil(2 * size / max_points))
    full = (size // per) * per
    tb = t[:full].reshape(-1, per)
    yb = y[:full].reshape(-1, per)
    i_min = np.argmin(yb, axis=1)
    i_max = np.argmax(yb, axis=1)
    first = np.minimum(i_min, i_max)
    second = np.maximum(i_min, i_max)
    rows = np.arange(tb.shape[0])
    t_out = np.column_stack([tb[rows, first], tb[rows, second]]).ravel()
    y_out = np.column_stack([yb[rows, first], yb[rows, second]]).ravel()
    return np.append(t_out, t[full:]), np.append(y_out, y[full:])


def _sticky_ylim(ax, lo: float, hi: float) -> bool:
    """Set y-limits around ``[lo, hi]`` unless the current ones still fit well; True when they changed.

    Limits stay while the data fill at least 40 % of them, so that dragging a
    slider mostly moves lines and seldom redraws ticks.
    """
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return False
    cur_lo, cur_hi = ax.get_ylim()
    span = hi - lo
    if cur_lo <= lo and hi <= cur_hi and span >= 0.4 * (cur_hi - cur_lo):
        return False
    if ax.get_yscale() == "symlog":
        ax.set_ylim(lo * 1.5 if lo < 0 else -0.1, hi * 1.5 if hi > 0 else 0.1)
        return True
    pad = 0.08 * span if span > 0 else max(abs(hi), 1.0) * 0.1
    ax.set_ylim(lo - pad, hi + pad)
    return True


def _nice_ceiling(value: float) -> float:
    """The smallest of 1, 1.5, 2, 3, 4, 5, 6, 8 times a power of ten that is >= ``value`` (an axis end).

    Dragging the horizon slider then changes the time axis only now and then, not at every step.
    """
    if not value > 0:
        return 1.0
    power = 10.0 ** np.floor(np.log10(value))
    for mantissa in (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0):
        if mantissa * power >= value * (1 - 1e-12):
            return float(mantissa * power)
    return float(10.0 * power)  # pragma: no cover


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
    """For each axes of a grid, the figure-coordinate rectangle it owns: its box grown to the middle of each gap."""
    boxes = {ax: ax.get_position() for ax in axes}
    xs = sorted({round(b.x0, 6) for b in boxes.values()})
    ys = sorted({round(b.y0, 6) for b in boxes.values()})
    cells = {}
    for ax, b in boxes.items():
        left = 0.0 if round(b.x0, 6) == xs[0] else 0.5 * (b.x0 + max(o.x1 for o in boxes.values() if o.x1 <= b.x0))
        right = 1.0 if round(b.x0, 6) == xs[-1] else 0.5 * (b.x1 + min(o.x0 for o in boxes.values() if o.x0 >= b.x1))
        bottom = 0.0 if round(b.y0, 6) == ys[0] else 0.5 * (b.y0 + max(o.y1 for o in boxes.values() if o.y1 <= b.y0))
        top = 1.0 if round(b.y0, 6) == ys[-1] else 0.5 * (b.y1 + min(o.y0 for o in boxes.values() if o.y0 >= b.y1))
        cells[ax] = (left, bottom, right - left, top - bottom)
    return cells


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
        fig.subplots_adjust(left=0.08, right=0.985, bottom=0.08, top=0.95, wspace=0.46, hspace=0.36)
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
        for ax in (ax_track, ax_theta, ax_V):
            ax.set_title("")
        ax_V.set_zorder(ax_mixed.get_zorder() + 1)  # V and its legend above the mixed term
        ax_V.patch.set_visible(False)
        self._groups = {ax_track: (ax_track,), ax_theta: (ax_theta,), ax_V: (ax_mixed, ax_V),
                        ax_mixed: (ax_mixed, ax_V), ax_u: (ax_u,)}
        self._cells = _grid_cells(fig, (ax_track, ax_theta, ax_V, ax_u))
        self._cells[ax_mixed] = self._cells[ax_V]
        for ax in self._axes:
            ax.xaxis.set_major_locator(MaxNLocator(nbins=6))
        self.figure = fig
        self._lines = lines
        self._background = None
        self._stale_background = True
        self._stale_axes = set()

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
        c = self.controls
        gamma = [c[f"gamma_{i}"].value * c["gamma_scale"].value for i in range(self.n + 1)]
        return dict(Gamma=gamma, b_p=float(c["b_p"].value), sign_b=float(c["sign_b"].value),
                    reference=c["reference"].value, ref_amplitude=c["ref_amplitude"].value,
                    ref_frequency=c["ref_frequency"].value, t_final=c["t_final"].value)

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

    def _on_change(self, _change):
        if not self._holding:
            self.update()

    # drawing -----------------------------------------------------------------
    def update(self):
        """Simulate with the current controls and redraw; never raises."""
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
        ax_track, ax_theta, ax_V, ax_mixed, ax_u = self._axes
        # A diverged run is shown up to just past its stop, on a symmetric-log scale that shows the growth.
        diverged = res.t_stop is not None
        x_end = _nice_ceiling(min(res.t_final, 1.15 * res.t_stop) if diverged else res.t_final)
        scale = "symlog" if diverged else "linear"
        for ax in self._axes:
            if ax.get_yscale() != scale:
                ax.set_yscale(scale, **({"linthresh": 1.0} if diverged else {}))
                if diverged:
                    ax.yaxis.set_major_locator(SymmetricalLogLocator(base=10, linthresh=1.0, subs=[1.0]))
                    ax.yaxis.get_major_locator().set_params(numticks=7)
                    ax.yaxis.set_major_formatter(FuncFormatter(_plain_symlog_label))
                else:
                    ax.yaxis.set_major_locator(MaxNLocator(nbins=5))
                ax.set_ylim(0.0, 1.0)  # forces _sticky_ylim to choose fresh limits
                self._stale_background = True
        spans = [
            (ax_track, np.concatenate([res.x.ravel(), res.xm.ravel()])),
            (ax_theta, np.concatenate([res.theta.ravel(), res.theta_star])),
            (ax_V, np.append(res.V, 0.0)),
            (ax_mixed, np.append(res.mixed_term, [-1e-3, 1e-3])),
            (ax_u, res.u),
        ]
        for ax, values in spans:
            if _sticky_ylim(ax, float(np.nanmin(values)), float(np.nanmax(values))):
                self._stale_axes.add(ax)
            if ax.get_xlim() != (0.0, x_end):
                ax.set_xlim(0.0, x_end)
                self._stale_axes.add(ax)
        for mark in self._stop_marks:
            mark.set_visible(res.t_stop is not None)
            if res.t_stop is not None:
                mark.set_xdata([res.t_stop] * 2)

    def _moving_artists(self):
        L = self._lines
        on_axes = [(self._axes[0], L["x"] + L["xm"]), (self._axes[1], L["theta"] + L["theta_star"]),
                   (self._axes[2], L["V"] + L["V0"]), (self._axes[3], L["mixed"]), (self._axes[4], L["u"])]
        on_axes += [(mark.axes, [mark]) for mark in self._stop_marks]
        return on_axes

    def _render(self):
        """Redraw into the PNG of the image widget.

        The frame (axes, ticks, labels, legends) is restored from a cached
        bitmap, so an update draws just the moving lines: text is what makes a
        full draw slow. When a panel's limits change, only that panel's cell
        of the grid is wiped and drawn again; the whole figure only when the
        scale changes (a run that stops is shown on a symmetric-log scale).
        """
        canvas = self.figure.canvas
        moving = self._moving_artists()
        visible = [(a, a.get_visible()) for _, artists in moving for a in artists]
        full = self._stale_background or self._background is None
        if full or self._stale_axes:
            for artist, _ in visible:
                artist.set_visible(False)
            if full:
                canvas.draw()
            else:
                # only the panels whose limits changed: wipe each one's cell and draw its axes again
                canvas.restore_region(self._background)
                renderer = canvas.get_renderer()
                groups = {self._groups[ax] for ax in self._stale_axes}
                for group in groups:
                    cell = Rectangle(self._cells[group[-1]][:2], *self._cells[group[-1]][2:], transform=self.figure.transFigure,
                                     facecolor=self.figure.get_facecolor(), edgecolor="none")
                    cell.set_figure(self.figure)
                    cell.draw(renderer)
                    for ax in group:
                        ax.draw(renderer)
            self._background = canvas.copy_from_bbox(self.figure.bbox)
            for artist, was in visible:
                artist.set_visible(was)
            self._stale_background = False
            self._stale_axes.clear()
        else:
            canvas.restore_region(self._background)
        for ax, artists in moving:
            for artist in artists:
                if artist.get_visible():
                    ax.draw_artist(artist)
        buffer = io.BytesIO()
        Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1).save(
            buffer, format="PNG", compress_level=1)
        self.image.value = buffer.getvalue()

    def _repr_mimebundle_(self, **kwargs):
        """The live widget, plus a PNG of the figure and the status line for viewers without a kernel."""
        bundle = self.widget._repr_mimebundle_(**kwargs)
        data = bundle[0] if isinstance(bundle, tuple) else bundle
        png = base64.b64encode(bytes(self.image.value)).decode("ascii")  # as a notebook stores a PNG
        data = dict(data, **{"image/png": png, "text/plain": self.status_line})
        return (data, bundle[1]) if isinstance(bundle, tuple) else data

"""The interactive explorer: sliders for Gamma, b_p and s_b whose figures answer at once.

``Explorer()`` builds an ipywidgets app around one matplotlib figure that
never leaves the kernel: every change of a control reruns
:func:`mrac_lesson.simulate` (lesson section 7's loop), moves the existing
lines to the new data, renders the figure to PNG and hands the bytes to an
``ipywidgets.Image``. Nothing is rebuilt, no pyplot state is touched, and the
same code runs in JupyterLab, under nbval and headless in the tests.

Figures: ``x_i`` against ``x_mi``; ``theta_hat`` with ``theta*`` dashed;
``V(t)`` with ``V(0)`` and the wrong-sign mixed term of section 6; ``u(t)``.
"""

from __future__ import annotations

import contextlib
import io

import ipywidgets as widgets
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from .closed_loop import default_gamma
from .errors import MRACInputError
from .plotting import TIME_LABEL, parameter_labels
from .references import REFERENCE_KINDS
from .simulation import simulate
from .systems import SignDefiniteSet

__all__ = ["Explorer", "BP_VALUES", "B_MINUS", "B_PLUS"]

#: The slider's admissible sets: b_p in B- = [-5, -0.1] or B+ = [0.1, 5].
B_MINUS, B_PLUS = SignDefiniteSet(-5.0, -0.1), SignDefiniteSet(0.1, 5.0)
#: Values of the b_p slider: B- and B+ in steps of 0.1 (zero excluded).
BP_VALUES = tuple(float(v) for v in np.round(np.concatenate([np.arange(-50, 0), np.arange(1, 51)]) * 0.1, 1))
LESSON = dict(bp=2.0, sign=1.0, reference="step", ref_amplitude=1.0, ref_frequency=0.2, t_final=20.0)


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


def _v_dot_held(result) -> bool:
    """True when the chain-rule V_dot stayed <= 0 along the run (to rounding)."""
    scale = max(1.0, float(np.max(np.abs(result.V_dot))))
    return bool(np.max(result.V_dot) <= 1e-9 * scale)


class Explorer:
    """Sliders for the lesson's loop and four live figures.

    Parameters
    ----------
    plant_a, model_a, bm, dt :
        Fixed parts of the loop, as in :func:`mrac_lesson.simulate` (default:
        the lesson's example).
    width, height, dpi :
        Size of the rendered figure in inches and its resolution.

    Attributes
    ----------
    controls : dict of ipywidgets
        ``gamma_0 ... gamma_n`` (log sliders), ``gamma_scale``, ``bp``,
        ``sign``, ``reference``, ``ref_amplitude``, ``ref_frequency``,
        ``t_final`` and the ``reset`` button.
    status : ipywidgets.HTML
        The final tracking error, peak ``|u|``, whether ``V_dot <= 0`` held,
        or the time and cause of a divergence.
    image : ipywidgets.Image
        The figure, redrawn after every change.
    result : SimulationResult or None
        The run on display (``None`` after an invalid input).
    last_error : Exception or None
        An unexpected error of the last update (shown in the status, never raised).
    widget : ipywidgets.Widget
        The whole app; displaying the explorer displays it.
    """

    def __init__(self, plant_a=(1.0, 1.2), model_a=(4.0, 4.0), bm=4.0, dt=0.002, width=10.5, height=6.8, dpi=80):
        self.fixed = dict(plant_a=tuple(plant_a), model_a=tuple(model_a), bm=float(bm), dt=float(dt))
        self.n = len(self.fixed["plant_a"])
        self.result = None
        self.last_error = None
        self.updates = 0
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
        c = {}
        labels = [f"Γ x{i + 1}" for i in range(self.n)] + ["Γ r"]
        for i, (label, value) in enumerate(zip(labels, default_gamma(self.n))):
            c[f"gamma_{i}"] = _log_slider(float(value), 0.01, 100.0, description=label, **slider)
        c["gamma_scale"] = _log_slider(1.0, 0.01, 100.0, description="Γ scale", **slider)
        c["bp"] = widgets.SelectionSlider(options=BP_VALUES, value=LESSON["bp"], description="b_p (plant)",
                                          **slider)
        c["sign"] = widgets.ToggleButtons(options=[("+1", 1.0), ("-1", -1.0)], value=1.0,
                                          description="s_b (law)", tooltips=["s_b = +1", "s_b = -1"],
                                          style={"description_width": "7em", "button_width": "4em"})
        c["reference"] = widgets.Dropdown(options=REFERENCE_KINDS, value="step", description="reference",
                                          style={"description_width": "7em"})
        c["ref_amplitude"] = widgets.FloatSlider(value=1.0, min=0.1, max=3.0, step=0.1, description="amplitude",
                                                 **slider)
        c["ref_frequency"] = _log_slider(0.2, 0.01, 5.0, description="freq. (Hz)", **slider)
        c["t_final"] = widgets.FloatSlider(value=20.0, min=2.0, max=60.0, step=1.0, description="t_final (s)",
                                           **slider)
        c["reset"] = widgets.Button(description="reset to the lesson's example", icon="undo",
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
        lines = {}
        lines["x"] = [ax_track.plot([], [], lw=1.4, label=f"$x_{i + 1}$")[0] for i in range(self.n)]
        lines["xm"] = [ax_track.plot([], [], "--", lw=1.2, color=lx.get_color(), label=f"$x_{{m{i + 1}}}$")[0]
                       for i, lx in enumerate(lines["x"])]
        ax_track.set(xlabel=TIME_LABEL, ylabel="state (state units)", title="Tracking: $x$ (solid), $x_m$ (dashed)")
        lines["theta"] = [ax_theta.plot([], [], lw=1.4, label=lab)[0] for lab in parameter_labels(self.n)]
        lines["theta_star"] = [ax_theta.axhline(0.0, ls="--", lw=1.0, color=l.get_color()) for l in lines["theta"]]
        ax_theta.set(xlabel=TIME_LABEL, ylabel="estimate (controller units)",
                     title=r"Estimates $\hat\theta$ (dashed: $\theta^*$)")
        lines["V"] = ax_V.plot([], [], lw=1.4, color="C0", label="$V(t)$")
        lines["V0"] = [ax_V.axhline(0.0, color="k", ls=":", lw=1.0, label="$V(0)$")]
        ax_V.set(xlabel=TIME_LABEL, ylabel="$V$ (energy units)", title="Lyapunov function and mixed term")
        ax_mixed = ax_V.twinx()
        lines["mixed"] = ax_mixed.plot([], [], lw=1.0, color="C3",
                                       label=r"$(b_p-|b_p|\hat s_b)\,\sigma_e\tilde\theta^T\omega$")
        ax_mixed.set_ylabel("mixed term (energy / s)", color="C3")
        lines["u"] = ax_u.plot([], [], lw=1.2, color="C2", label="$u(t)$")
        ax_u.set(xlabel=TIME_LABEL, ylabel="$u$ (input units)", title="Control")
        self._axes = (ax_track, ax_theta, ax_V, ax_mixed, ax_u)
        self._stop_marks = [ax.axvline(0.0, color="r", lw=1.0, alpha=0.7, visible=False)
                            for ax in (ax_track, ax_theta, ax_V, ax_u)]
        for ax, where in ((ax_track, "lower right"), (ax_theta, "center right")):
            ax.grid(True, alpha=0.4)
            ax.legend(loc=where, fontsize="small", ncols=2)
        ax_u.grid(True, alpha=0.4)
        ax_V.grid(True, alpha=0.4)
        ax_V.legend(handles=lines["V"] + lines["V0"] + lines["mixed"], loc="center right", fontsize="small")
        ax_V.set_zorder(ax_mixed.get_zorder() + 1)  # V and its legend above the mixed term
        ax_V.patch.set_visible(False)
        self.figure = fig
        self._lines = lines
        self._background = None
        self._stale_background = True

    def _layout(self):
        c = self.controls
        gammas = widgets.VBox([c[f"gamma_{i}"] for i in range(self.n + 1)] + [c["gamma_scale"]])
        plant = widgets.VBox([c["bp"], self.admissible, c["sign"]])
        command = widgets.VBox([c["reference"], c["ref_amplitude"], c["ref_frequency"], c["t_final"], c["reset"]])
        app = widgets.VBox([widgets.HBox([gammas, plant, command]), self.status, self.image])
        app.add_class("mrac-explorer")
        return app

    # state -------------------------------------------------------------------
    def parameters(self) -> dict:
        """Keyword arguments of :func:`mrac_lesson.simulate` for the current controls."""
        c = self.controls
        gamma = [c[f"gamma_{i}"].value * c["gamma_scale"].value for i in range(self.n + 1)]
        return dict(self.fixed, gamma=gamma, bp=float(c["bp"].value), sign=float(c["sign"].value),
                    reference=c["reference"].value, ref_amplitude=c["ref_amplitude"].value,
                    ref_frequency=c["ref_frequency"].value, t_final=c["t_final"].value)

    def reset(self):
        """Put every control back to the lesson's example and redraw once."""
        c = self.controls
        with self._held():
            for i, value in enumerate(default_gamma(self.n)):
                c[f"gamma_{i}"].value = float(value)
            c["gamma_scale"].value = 1.0
            for name, value in LESSON.items():
                c[name].value = value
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
        bp = params["bp"]
        kind, B = ("B+", B_PLUS) if bp in B_PLUS else ("B-", B_MINUS)
        self.admissible.value = (f"<small>admissible set {kind} = [{B.b_lo:g}, {B.b_hi:g}] (zero excluded); "
                                 f"sgn b_p = {B.sign_b:+.0f}</small>")
        try:
            self.result = simulate(**params)
        except Exception as exc:  # shown in the status line: a student never sees a traceback
            self.result = None
            self._clear_lines()
            if isinstance(exc, MRACInputError):
                self.status.value = f"<b style='color:#b00'>Invalid input</b>: {exc}"
            else:
                self.last_error = exc
                self.status.value = f"<b style='color:#b00'>Internal error</b>: {type(exc).__name__}: {exc}"
        else:
            self._draw(self.result)
            self.status.value = self.status_text(self.result)
        self._render()

    @staticmethod
    def status_text(result) -> str:
        """One status line for ``result`` (HTML)."""
        if result.success:
            held = "yes" if _v_dot_held(result) else "<b style='color:#b00'>no</b>"
            warning = (" &nbsp;|&nbsp; <b style='color:#b00'>implemented sign opposite to sgn b_p</b>"
                       if result.sign_mismatch else "")
            return (f"final tracking error ‖e(T)‖ = {result.final_error_norm:.3e} &nbsp;|&nbsp; "
                    f"peak |u| = {np.max(np.abs(result.u)):.3g} &nbsp;|&nbsp; V̇ ≤ 0 held: {held}{warning}")
        return (f"<b style='color:#b00'>{result.message}</b> &nbsp;|&nbsp; "
                f"{result.t.size} samples kept, peak |u| = {np.max(np.abs(result.u)):.3g}")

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
        x_end = min(res.t_final, 1.15 * res.t_stop) if diverged else res.t_final
        scale = "symlog" if diverged else "linear"
        for ax in self._axes:
            if ax.get_yscale() != scale:
                ax.set_yscale(scale, **({"linthresh": 1.0} if diverged else {}))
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
            self._stale_background |= _sticky_ylim(ax, float(np.min(values)), float(np.max(values)))
            if ax.get_xlim() != (0.0, x_end):
                ax.set_xlim(0.0, x_end)
                self._stale_background = True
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

        The frame (axes, ticks, labels, legends) is drawn only when a limit
        changed and is otherwise restored from a cached bitmap, so an update
        draws just the moving lines: text is what makes a full draw slow.
        """
        canvas = self.figure.canvas
        moving = self._moving_artists()
        if self._stale_background or self._background is None:
            visible = [(a, a.get_visible()) for _, artists in moving for a in artists]
            for artist, _ in visible:
                artist.set_visible(False)
            canvas.draw()
            self._background = canvas.copy_from_bbox(self.figure.bbox)
            for artist, was in visible:
                artist.set_visible(was)
            self._stale_background = False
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
        return self.widget._repr_mimebundle_(**kwargs)

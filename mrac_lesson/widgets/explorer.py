"""The interactive explorer: controls for Gamma, b_p, s_b and the command, and six panels the browser draws.

``Explorer()`` is an ipywidgets app: the controls, a status line and a
:class:`~mrac_lesson.widgets.canvas.PanelCanvas`. Every change of a control reruns
:func:`mrac_lesson.simulate` on the explorer's :class:`~mrac_lesson.spec.LoopSpec` (default the lesson's
example) with the controls' values, and sends the run to the page: each panel's limits and ticks, and its
samples, about two per pixel of the panel's width (:func:`envelope` keeps the peaks). The browser paints
them; nothing is drawn ahead or cached (a run takes a few milliseconds).

Panels: ``x_i`` against ``x_mi``; ``theta_hat`` with ``theta*``; ``u``; ``V`` with ``V(0)``; the mixed term
of ``04_wrong_sign`` (zero with the right sign); ``||e||`` on a log scale. A run that diverged is shown up to
just past its stop, marked, on a symmetric-log scale (:func:`~mrac_lesson.widgets.canvas.symlog`).
Displayed, the explorer also carries a PNG of the same panels
(:func:`mrac_lesson.plotting.explorer_figure`), which a reader without a kernel sees (the reading copy).

Every setting the explorer is given is one its controls hold: a slider's range widens to hold a value
outside it, and a command given as a function gets its own entry in the command menu. What no control can
hold (a ``b_p`` off the slider's grid, a full ``Gamma``, a figure size out of bounds) is refused with an
:class:`~mrac_lesson.errors.MRACInputError` naming the parameter.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import threading
import warnings

import ipywidgets as widgets
import numpy as np

from . import plotting
from .canvas import PanelCanvas, decade_ticks, linear_ticks, symlog
from ..core.errors import MRACInputError, MRACWarning
from ..core.references import REFERENCE_KINDS
from ..core.simulation import simulate
from ..core.spec import LoopSpec, spec_from
from ..core.systems import SignDefiniteSet
from ..core.validation import as_positive_scalar

__all__ = ["Explorer", "BP_VALUES", "B_MINUS", "B_PLUS", "SIGN_CHOICES", "SLIDERS", "FIGURE_BOUNDS", "envelope"]

#: The slider's admissible sets: b_p in B- = [-5, -0.1] or B+ = [0.1, 5].
B_MINUS, B_PLUS = SignDefiniteSet(-5.0, -0.1), SignDefiniteSet(0.1, 5.0)
#: Values of the b_p slider: B- and B+ in steps of 0.1 (zero excluded).
BP_VALUES = tuple(float(v) for v in np.round(np.concatenate([np.arange(-50, 0), np.arange(1, 51)]) * 0.1, 1))
#: The choices of the implemented sign s_b: (label, value of ``sign_b``). A new choice is one more line.
SIGN_CHOICES = (("+1", 1.0), ("-1", -1.0))
#: The sliders: name -> (label, scale, low, high, step); ``log`` sliders step in the exponent. The range widens
#: to hold a starting value outside it.
SLIDERS = {
    "gamma_scale": ("Γ scale", "log", 0.01, 100.0, 0.05),
    "ref_amplitude": ("amplitude", "linear", 0.1, 3.0, 0.1),
    "ref_frequency": ("freq. (Hz)", "log", 0.01, 5.0, 0.05),
    "t_final": ("t_final (s)", "linear", 2.0, 60.0, 1.0),
}
GAMMA_SLIDER = ("log", 0.01, 100.0, 0.05)
#: Bounds of the figure: its resolution in dots per inch, and its sides in pixels (width * dpi, height * dpi).
FIGURE_BOUNDS = {"dpi": (40.0, 300.0), "width": (600, 4000), "height": (400, 4000)}
#: Label of the command menu's entry for a command the spec gives as a function r(t).
OWN_COMMAND = "the spec's r(t)"
COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")
#: Each panel's name for its y axis, with units (the time axis is plotting.TIME_LABEL).
UNITS = ("x (state units)", "θ̂ (parameter units)", "u (input units)", "V (energy units)",
         "rate (energy units / s)", "‖e‖ (state units)")
DASHES = {"solid": [], "dash": [7, 4], "dot": [2, 3]}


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


def _slider(value: float, label: str, scale: str, lo: float, hi: float, step: float, **style):
    """A slider on ``[lo, hi]``, widened to hold ``value``, whose grid passes through ``value``.

    The browser snaps a slider's value to its grid (and sends the snapped value back): with the starting
    value on the grid, the explorer starts and resets on the very value it was given.
    """
    to = np.log10 if scale == "log" else float
    here, a, b = to(value), to(lo), to(hi)
    low = here - np.floor((here - a) / step + 1e-9) * step if here > a else here
    high = here + np.floor((b - here) / step + 1e-9) * step if here < b else here
    if scale == "log":  # 10 ** log10(value) may miss value by a hair: one more step keeps the value inside
        low, high = low - step * (10.0 ** low > value), high + step * (10.0 ** high < value)
    kind = widgets.FloatLogSlider if scale == "log" else widgets.FloatSlider
    return kind(min=low, max=high, step=step, value=value, description=label, readout_format=".3g", **style)


def _v_dot_held(result) -> bool:
    """True when the chain-rule V_dot stayed <= 0 along the run (to rounding)."""
    scale = max(1.0, float(np.max(np.abs(result.V_dot))))
    return bool(np.max(result.V_dot) <= 1e-9 * scale)


def _figure_size(width, height, dpi):
    """``(width, height, dpi)`` checked against :data:`FIGURE_BOUNDS`; an MRACInputError names what is out."""
    width, height = as_positive_scalar(width, "width"), as_positive_scalar(height, "height")
    dpi = as_positive_scalar(dpi, "dpi")
    d_lo, d_hi = FIGURE_BOUNDS["dpi"]
    if not d_lo <= dpi <= d_hi:
        raise MRACInputError("dpi", f"must lie in [{d_lo:g}, {d_hi:g}] dots per inch, got {dpi:g}")
    for name, inches in (("width", width), ("height", height)):
        p_lo, p_hi = FIGURE_BOUNDS[name]
        if not p_lo <= inches * dpi <= p_hi:
            raise MRACInputError(name, f"{name} * dpi must lie in [{p_lo}, {p_hi}] pixels, got {inches * dpi:.0f} "
                                       f"({inches:g} in at {dpi:g} dpi)")
    return width, height, dpi


class Explorer:
    """Controls for the lesson's loop and six live panels.

    Parameters
    ----------
    spec : LoopSpec, optional
        The loop to explore (default :data:`~mrac_lesson.spec.LESSON_EXAMPLE`); the controls start at its
        values and the reset button returns to them. ``Gamma`` must be diagonal (one slider per entry) and
        ``b_p`` a value of the b_p slider (:data:`BP_VALUES`).
    width, height, dpi : float
        Size of the figure in inches and its resolution (within :data:`FIGURE_BOUNDS`).
    **changes
        Settings applied to ``spec`` first, as in :func:`mrac_lesson.simulate`.

    Attributes
    ----------
    controls : dict of ipywidgets
        ``gamma_0 ... gamma_n`` (one per diagonal entry of Gamma), ``gamma_scale``, ``b_p``, ``sign_b``,
        ``reference``, ``ref_amplitude``, ``ref_frequency``, ``t_final`` and the ``reset`` button.
    status : ipywidgets.HTML
        The final tracking error, peak ``|u|``, whether ``V_dot <= 0`` held, or the time and cause of a
        stop; :attr:`status_line` is the same as plain text.
    figure : PanelCanvas
        The six panels, painted in the page; its ``scene`` is what it shows (:attr:`panels` names the curves).
    result : SimulationResult or None
        The run on display (``None`` after an invalid input).
    last_error : Exception or None
        An unexpected error of the last update (shown in the status, never raised).
    updates : int
        Runs made: one per change of a control, one per reset.
    widget : ipywidgets.Widget
        The whole app; displaying the explorer displays it, with a PNG of the panels for viewers without a kernel.
    """

    def __init__(self, spec: LoopSpec | None = None, *, width=13.0, height=7.2, dpi=80, **changes):
        self.spec = spec_from(spec, changes)
        gamma = self.spec.Gamma_matrix
        if np.count_nonzero(gamma - np.diag(np.diag(gamma))):
            raise MRACInputError("Gamma", "the explorer sets Gamma with one slider per diagonal entry: give a "
                                          "diagonal Gamma")
        if self.spec.b_p not in BP_VALUES:
            raise MRACInputError("b_p", f"the explorer's slider takes b_p in [-5, -0.1] or [0.1, 5] in steps of "
                                        f"0.1, got {self.spec.b_p:g}")
        self.width, self.height, self.dpi = _figure_size(width, height, dpi)
        self.n = self.spec.order
        self.result, self.last_error, self.updates, self.status_line = None, None, 0, ""
        self._holding = False
        self._lock = threading.RLock()  # widget messages may come on another thread (JupyterLab's subshells)
        self.controls = self._build_controls()
        self.admissible = widgets.HTML()
        self.status = widgets.HTML(layout=widgets.Layout(min_height="2.5em"))
        self.status.add_class("mrac-status")
        self.figure = PanelCanvas(layout=widgets.Layout(width=f"{round(self.width * self.dpi)}px"))
        self.figure.add_class("mrac-figure")
        self.widget = self._layout()
        self.update()
        for name, control in self.controls.items():
            if name != "reset":
                control.observe(self._on_change, names="value")
        self.controls["reset"].on_click(lambda _button: self.reset())

    # construction ---------------------------------------------------------
    def _build_controls(self) -> dict:
        style = dict(continuous_update=True, style={"description_width": "7em"}, layout=widgets.Layout(width="24em"))
        spec, c = self.spec, {}
        labels = [f"Γ x{i + 1}" for i in range(self.n)] + ["Γ r"]
        for i, (label, value) in enumerate(zip(labels, np.diag(spec.Gamma_matrix))):
            c[f"gamma_{i}"] = _slider(float(value), label, *GAMMA_SLIDER, **style)
        c["gamma_scale"] = _slider(1.0, *SLIDERS["gamma_scale"], **style)
        c["b_p"] = widgets.SelectionSlider(options=BP_VALUES, value=spec.b_p, description="b_p (plant)", **style)
        c["sign_b"] = widgets.ToggleButtons(options=SIGN_CHOICES, value=spec.sign_b, description="s_b (law)",
                                            style={"description_width": "7em", "button_width": "auto"})
        kinds = [(kind, kind) for kind in REFERENCE_KINDS]
        kinds += [] if isinstance(spec.reference, str) else [(OWN_COMMAND, spec.reference)]
        c["reference"] = widgets.Dropdown(options=kinds, value=spec.reference, description="reference",
                                          style={"description_width": "7em"})
        for name in ("ref_amplitude", "ref_frequency", "t_final"):
            c[name] = _slider(float(getattr(spec, name)), *SLIDERS[name], **style)
        c["reset"] = widgets.Button(description="reset to the starting settings", icon="undo",
                                    layout=widgets.Layout(width="24em"))
        for name, control in c.items():
            control.add_class(f"mrac-{name.replace('_', '-')}")
        return c

    def _layout(self):
        c = self.controls
        gammas = widgets.VBox([c[f"gamma_{i}"] for i in range(self.n + 1)] + [c["gamma_scale"]])
        plant = widgets.VBox([c["b_p"], self.admissible, c["sign_b"]])
        command = widgets.VBox([c["reference"], c["ref_amplitude"], c["ref_frequency"], c["t_final"], c["reset"]])
        app = widgets.VBox([widgets.HBox([gammas, plant, command]), self.status, self.figure])
        app.add_class("mrac-explorer")
        return app

    @property
    def panels(self) -> list:
        """``(panel, what, colour, dash)`` for each curve, in the order of :meth:`series`; panels 0-5 are the
        tracking, the estimates, ``u``, ``V``, the mixed term and ``||e||``."""
        n = self.n
        theta = [f"θ̂x{i + 1}" for i in range(n)] + ["θ̂r"]
        rows = [(0, f"x{i + 1}", COLOURS[i], "solid") for i in range(n)]
        rows += [(0, f"xm{i + 1}", COLOURS[i], "dash") for i in range(n)]
        rows += [(1, name, COLOURS[k], "solid") for k, name in enumerate(theta)]
        rows += [(1, name.replace("θ̂", "θ*"), COLOURS[k], "dash") for k, name in enumerate(theta)]
        return rows + [(2, "u", COLOURS[2], "solid"), (3, "V", COLOURS[0], "solid"), (3, "V(0)", "black", "dot"),
                       (4, "mixed term", COLOURS[3], "solid"), (5, "‖e‖", COLOURS[4], "solid")]

    def _titles(self):
        """Each panel's title as (text, colour) pieces: the curves' names in their colours, so no legend box
        covers a curve."""
        ink = "#222"

        def key(label, names):
            pieces = [(label, ink)]
            for i, name in enumerate(names):
                pieces += [(", " if i else "", ink), (name, COLOURS[i])]
            return pieces

        theta = [f"θ̂_x{i + 1}" for i in range(self.n)] + ["θ̂_r"]  # the painter lowers what follows _
        return [key("Tracking: ", [f"x_{i + 1}" for i in range(self.n)]) + [("; dashed: x_m", ink)],
                key("Estimates ", theta) + [("; dashed: θ*", ink)], [("Control u", ink)],
                [("Lyapunov function V; dotted: V(0)", ink)], [("Mixed term (0 with the right sign)", ink)],
                [("Tracking-error norm ‖e‖", ink)]]

    # state -------------------------------------------------------------------
    def parameters(self) -> dict:
        """The settings the controls give (keywords of :meth:`LoopSpec.replace`)."""
        v = {name: control.value for name, control in self.controls.items() if name != "reset"}
        gamma = [v[f"gamma_{i}"] * v["gamma_scale"] for i in range(self.n + 1)]
        return dict(Gamma=gamma, b_p=float(v["b_p"]), sign_b=v["sign_b"], reference=v["reference"],
                    ref_amplitude=v["ref_amplitude"], ref_frequency=v["ref_frequency"], t_final=v["t_final"])

    def reset(self):
        """Put every control back to the explorer's starting spec and redraw once."""
        c, spec = self.controls, self.spec
        with self._held():
            for i, value in enumerate(np.diag(spec.Gamma_matrix)):
                c[f"gamma_{i}"].value = float(value)
            c["gamma_scale"].value = 1.0
            for name in ("b_p", "sign_b", "reference", "ref_amplitude", "ref_frequency", "t_final"):
                c[name].value = getattr(spec, name)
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
        # a log slider's page sends back 10 ** log10(value), a hair off the value it was set to: no new run
        old, new = change["old"], change["new"]
        echo = isinstance(old, float) and isinstance(new, float) and abs(new - old) <= 1e-12 * abs(old)
        if not (self._holding or echo):
            self.update()

    def update(self):
        """Simulate with the current controls and redraw; never raises. One at a time, whatever the thread."""
        with self._lock:
            self._update()

    def _update(self):
        self.updates += 1
        self.last_error = None
        params = self.parameters()
        try:
            with warnings.catch_warnings(record=True) as caught:  # shown in the status line, not as warnings
                warnings.simplefilter("always", MRACWarning)
                self.result = simulate(self.spec.replace(**params))
            notes = [str(w.message) for w in caught if issubclass(w.category, MRACWarning)]
            self.status_line = "  |  ".join([self.describe(self.result)] + notes)
            alarm = not self.result.success or self.result.sign_mismatch or not _v_dot_held(self.result) or notes
        except Exception as exc:  # shown in the status line: a student never sees a traceback
            self.result = None
            invalid = isinstance(exc, MRACInputError)
            self.last_error = None if invalid else exc
            self.status_line = f"Invalid input: {exc}" if invalid else f"Internal error: {type(exc).__name__}: {exc}"
            alarm = True
        status = f"<span style='color:{'#b00' if alarm else 'inherit'}'>{html.escape(self.status_line)}</span>"
        try:  # the picture first: the page paints it before it lays out the texts below
            self._draw(self.result)
        except Exception as exc:  # pragma: no cover - a drawing failure is reported, never raised
            self.last_error = exc
            status = f"<span style='color:#b00'>Internal error while drawing: {html.escape(str(exc))}</span>"
        self.status.value = status
        kind, B = ("B+", B_PLUS) if params["b_p"] in B_PLUS else ("B-", B_MINUS)
        self.admissible.value = (f"<small>admissible set {kind} = [{B.b_lo:g}, {B.b_hi:g}] (zero excluded); "
                                 f"sgn b_p = {B.sign_b:+.0f}</small>")
        # the frequency does nothing to a step or to the spec's own r(t): the slider says so by being disabled
        self.controls["ref_frequency"].disabled = params["reference"] not in REFERENCE_KINDS[1:]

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

    def series(self, res) -> list:
        """What the panels show of the run ``res``: one ``(t, y)`` per trace (:attr:`panels`), before display.

        A diverged run ends at its last sample inside the bound (the one past it is often orders of magnitude
        further, the growth outrunning any step); ``theta*`` and ``V(0)`` are levels across the time axis.
        """
        stop = res.t_stop is not None
        keep = res.t.size - 1 if stop and res.t.size > 1 else res.t.size
        t, end = res.t[:keep], self.time_axis_end(res)
        level = lambda value: (np.array([0.0, end]), np.array([value, value]))  # noqa: E731
        columns = [res.x[:keep, i] for i in range(self.n)] + [res.xm[:keep, i] for i in range(self.n)]
        columns += [res.theta[:keep, k] for k in range(self.n + 1)]
        out = [(t, y) for y in columns] + [level(value) for value in res.theta_star]
        out += [(t, res.u[:keep]), (t, res.V[:keep]), level(res.V[0]), (t, res.mixed_term[:keep])]
        return out + [(t, np.maximum(np.linalg.norm(res.e[:keep], axis=1), 1e-16))]

    @staticmethod
    def time_axis_end(res) -> float:
        """The end of the time axis: the horizon, or just past the stop of a run that diverged."""
        return float(min(res.t_final, 1.15 * res.t_stop) if res.t_stop is not None else res.t_final)

    def _draw(self, res):
        """Send the run ``res`` (or empty panels, after an invalid input) to the page: one message."""
        diverged = res is not None and res.t_stop is not None
        series = self.series(res) if res is not None else [(np.empty(0), np.empty(0))] * len(self.panels)
        end = self.time_axis_end(res) if res is not None else 1.0
        xticks = [(v, label) for v, label in linear_ticks(0.0, end, 7)[1] if 0.0 <= v <= end * (1 + 1e-9)]
        points = int(2 * self.width * self.dpi / 3)  # two per pixel of a panel's width
        panels, lines = [], []
        for index, title in enumerate(self._titles()):
            scale = "log" if index == 5 else "symlog" if diverged else "linear"
            shape = {"log": np.log10, "symlog": symlog, "linear": np.asarray}[scale]
            members = [k for k, row in enumerate(self.panels) if row[0] == index]
            values = np.concatenate([shape(series[k][1]) for k in members])
            span = (float(values.min()), float(values.max())) if values.size else (0.0, 1.0)
            ylim, yticks = linear_ticks(*span) if scale == "linear" else decade_ticks(*span, signed=scale == "symlog")
            panels.append(dict(title=title, ylabel=UNITS[index], xlabel=plotting.TIME_LABEL if index >= 3 else "",
                               x=[0.0, end], y=list(ylim), xticks=xticks, yticks=yticks,
                               marks=[res.t_stop] if diverged else []))
            for k in members:
                _, _, colour, dash = self.panels[k]
                t, y = envelope(series[k][0], shape(series[k][1]), points)
                lines.append(dict(panel=index, t=t, y=y, colour=colour, dash=DASHES[dash],
                                  width=2.0 if dash == "solid" else 1.5))
        self.figure.show(round(self.width * self.dpi), round(self.height * self.dpi), 3, panels, lines)

    def _repr_mimebundle_(self, **kwargs):
        """The live app, plus a PNG of the panels and the status line for viewers without a kernel."""
        bundle = self.widget._repr_mimebundle_(**kwargs)
        data = bundle[0] if isinstance(bundle, tuple) else bundle
        if self.result is not None:
            buffer = io.BytesIO()
            # the same pixels, but never fewer inches than the default's: below that the panels' text crowds them out
            grow = max(1.0, 13.0 / self.width, 7.2 / self.height)
            plotting.explorer_figure(self.result, self.width * grow, self.height * grow, self.dpi / grow).savefig(
                buffer, format="png", dpi="figure")  # the figure's own pixels, whatever savefig.dpi says
            data = dict(data, **{"image/png": base64.b64encode(buffer.getvalue()).decode("ascii")})
        data = dict(data, **{"text/plain": self.status_line})
        return (data, bundle[1]) if isinstance(bundle, tuple) else data

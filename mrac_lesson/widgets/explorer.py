"""The interactive explorer (08): controls for Gamma, b_p, the law (s_b = +1 or -1, or the Nussbaum law of 13) and
the command; six live panels.

``Explorer()`` is an ipywidgets app: the controls (three columns, wrapping where the page is narrower), a
status line and a :class:`~mrac_lesson.widgets.canvas.PanelCanvas`. Every change of a control reruns
:func:`mrac_lesson.simulate` on the explorer's :class:`~mrac_lesson.spec.LoopSpec` (default the lesson's
example) and sends the run to the page: each panel's limits, ticks and samples, about two per pixel of its
width (:func:`~mrac_lesson.widgets.canvas.envelope`), painted by the browser; nothing is drawn ahead or cached.

Panels: ``x_i`` against ``x_mi``; ``theta_hat`` with ``theta*`` (the Nussbaum law: its applied ``N(kappa)
theta_hat``); ``u``; ``V`` with ``V(0)``; the mixed term of ``04_wrong_sign`` (the Nussbaum law: its own term of
V_dot); ``||e||`` on a log scale. A run that diverged is shown up to just past its stop, marked, on a
symmetric-log scale (:func:`~mrac_lesson.widgets.canvas.symlog`). Displayed while the reading copy is built, the
explorer also carries a PNG of the same panels (:func:`mrac_lesson.plotting.explorer_figure`), for its readers.

Every setting the explorer is given is one its controls hold: a slider's range widens to hold a value
outside it, and a command given as a function gets its own entry in the command menu. What no control can
hold (a ``b_p`` off the slider's grid, a full ``Gamma``, a figure size out of bounds) is refused with an
:class:`~mrac_lesson.errors.MRACInputError` naming the parameter; so is, in the status line, a ``b_p`` typed
off that grid into its number box.
"""

from __future__ import annotations

import base64
import html
import io
import threading
import warnings

import ipywidgets as widgets
import numpy as np

from . import plotting
from .. import flags
from .canvas import PanelCanvas, decade_ticks, envelope, linear_ticks, symlog
from ..core.errors import MRACInputError, MRACWarning
from ..core.references import REFERENCE_KINDS
from ..core.simulation import simulate
from ..core.spec import SIGN_CHOICES, LoopSpec, sign_settings, spec_from
from ..core.systems import SignDefiniteSet
from ..core.validation import as_positive_scalar

__all__ = ["Explorer", "BP_VALUES", "B_MINUS", "B_PLUS", "SIGN_CHOICES", "SLIDERS", "FIGURE_BOUNDS", "envelope"]

#: The slider's admissible sets: b_p in B- = [-5, -0.1] or B+ = [0.1, 5].
B_MINUS, B_PLUS = SignDefiniteSet(-5.0, -0.1), SignDefiniteSet(0.1, 5.0)
#: Values of the b_p slider: B- and B+ in steps of 0.1 (zero excluded).
BP_VALUES = tuple(float(v) for v in np.round(np.concatenate([np.arange(-50, 0), np.arange(1, 51)]) * 0.1, 1))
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


def _on_grid(b_p: float) -> float:
    """``b_p`` if it is a value of the b_p slider (:data:`BP_VALUES`); else an MRACInputError naming ``b_p``."""
    if b_p not in BP_VALUES:
        raise MRACInputError("b_p", f"the explorer's slider takes b_p in [-5, -0.1] or [0.1, 5] in steps of 0.1, got {b_p:g}")
    return float(b_p)


def _shown(res) -> int:
    """How many samples of ``res`` the panels show: all, or those inside the bound of a run that stopped."""
    return res.t.size - 1 if res.t_stop is not None and res.t.size > 1 else res.t.size


def _said(line: str, alarm=False) -> str:
    """A line as HTML: red for an alarm; lines 1.3 high (not the widget's 28 px: two fit the height kept)."""
    return f"<div style='color:{'#b00' if alarm else 'inherit'};line-height:1.3'>{html.escape(line)}</div>"


def _v_dot_held(result) -> bool:
    """True when the chain-rule V_dot stayed <= 0 along the run (to rounding)."""
    scale = max(1.0, float(np.max(np.abs(result.V_dot))))
    return bool(np.max(result.V_dot) <= 1e-9 * scale)


def _figure_size(width, height, dpi):
    """``(width, height, dpi)`` checked against :data:`FIGURE_BOUNDS`; an MRACInputError names what is out."""
    width, height, dpi = (as_positive_scalar(v, k) for v, k in ((width, "width"), (height, "height"), (dpi, "dpi")))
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
        Size of the figure in inches and its resolution (within :data:`FIGURE_BOUNDS`); the default, 1040 x 416
        pixels, leaves the controls, the status line and both rows of panels on one 720-pixel screen. A
        narrower container narrows the panels, or takes fewer of them per row.
    **changes
        Settings applied to ``spec`` first, as in :func:`mrac_lesson.simulate`.

    Attributes
    ----------
    controls : dict of ipywidgets
        ``gamma_0 ... gamma_n`` (one per diagonal entry of Gamma), ``gamma_scale``, ``b_p``, ``sign_b``,
        ``reference``, ``ref_amplitude``, ``ref_frequency``, ``t_final`` and the ``reset`` button.
    b_p_box : ipywidgets.FloatText
        The number beside the b_p slider, to type into: a value of its grid moves it; any other is refused.
    status : ipywidgets.HTML
        The final error, peak ``|u|``, whether ``V_dot <= 0`` held (the Nussbaum law: its final ``kappa``), or
        when and why a run stopped; :attr:`status_line` is the same as plain text.
    figure : PanelCanvas
        The six panels, painted in the page; its ``scene`` is what it shows (:attr:`panels` names the curves).
    result, last_error : SimulationResult or None, Exception or None
        The run on display (``None`` after an invalid input); an unexpected error of the last update (shown).
    updates : int
        Runs made: one per change of a control, one per reset.
    widget : ipywidgets.Widget
        The whole app, which displaying the explorer displays (in the reading copy, with the PNG).
    """

    def __init__(self, spec: LoopSpec | None = None, *, width=13.0, height=5.2, dpi=80, **changes):
        self.spec = spec_from(spec, changes)
        gamma = self.spec.Gamma_matrix
        if np.count_nonzero(gamma - np.diag(np.diag(gamma))):
            raise MRACInputError("Gamma", "the explorer sets Gamma with one slider per diagonal entry: give a "
                                          "diagonal Gamma")
        _on_grid(self.spec.b_p)
        self.width, self.height, self.dpi = _figure_size(width, height, dpi)
        self.n = self.spec.order
        self.result, self.last_error, self.updates, self.status_line, self._run_line = None, None, 0, "", ""
        self._holding, self._lock = False, threading.RLock()  # messages may come on another thread (subshells)
        self.controls = self._build_controls()
        self._start = {name: control.value for name, control in self.controls.items() if name != "reset"}
        self.admissible = widgets.HTML()
        # two lines kept for the status, so that a wrapped line moves nothing; the figure no wider than its container
        self.status = widgets.HTML(layout=widgets.Layout(min_height="2.6em")).add_class("mrac-status")
        self.figure = PanelCanvas(layout=widgets.Layout(width=f"{round(self.width * self.dpi)}px", max_width="100%"))
        self.figure.add_class("mrac-figure")
        self.widget = self._layout()
        self.update()
        for name in self._start:  # every control but the reset button
            self.controls[name].observe(self._on_change, names="value")
        self.controls["reset"].on_click(lambda _button: self.reset())
        self.b_p_box.observe(self._on_typed_b_p, names="value")

    # construction ---------------------------------------------------------
    def _build_controls(self) -> dict:
        # columns of 21 em: three side by side in 848 px (JupyterLab at 1280 px, its file browser open)
        width = lambda em, **more: widgets.Layout(width=f"{em}em", **more)  # noqa: E731
        label = {"description_width": "6em"}
        style = dict(continuous_update=True, style=label, layout=width(21))
        spec, c = self.spec, {}
        labels = [f"Γ x{i + 1}" for i in range(self.n)] + ["Γ r"]
        for i, (name, value) in enumerate(zip(labels, np.diag(spec.Gamma_matrix))):
            c[f"gamma_{i}"] = _slider(float(value), name, *GAMMA_SLIDER, **style)
        c["gamma_scale"] = _slider(1.0, *SLIDERS["gamma_scale"], **style)
        # the slider's own readout takes typing and ignores it (ipywidgets 8): a number box of its own instead
        c["b_p"] = widgets.SelectionSlider(options=BP_VALUES, value=spec.b_p, description="b_p (plant)", readout=False,
                                           **dict(style, layout=width(16.5)))
        self.b_p_box = widgets.FloatText(value=spec.b_p, step=0.1, continuous_update=False, layout=width(4.5))
        self.b_p_box.add_class("mrac-b-p-box")
        law = "nussbaum" if spec.nussbaum is not None else spec.sign_b  # the law: ŝ_b = +1 or -1, or Nussbaum's
        c["sign_b"] = widgets.ToggleButtons(options=SIGN_CHOICES, value=law, description="ŝ_b (law)",
                                            style=dict(label, button_width="auto"), layout=width(21, display="flex"))
        kinds = [(kind, kind) for kind in REFERENCE_KINDS]
        kinds += [] if isinstance(spec.reference, str) else [(OWN_COMMAND, spec.reference)]
        c["reference"] = widgets.Dropdown(options=kinds, value=spec.reference, description="reference", style=label,
                                          layout=width(21))
        for name in ("ref_amplitude", "ref_frequency", "t_final"):
            c[name] = _slider(float(getattr(spec, name)), *SLIDERS[name], **style)
        c["reset"] = widgets.Button(description="reset to the starting settings", icon="undo", layout=width(20.5))
        for name, control in c.items():
            control.add_class(f"mrac-{name.replace('_', '-')}")
        return c

    def _layout(self):
        c = self.controls
        gammas = widgets.VBox([c[f"gamma_{i}"] for i in range(self.n + 1)] + [c["gamma_scale"]])
        plant = widgets.VBox([widgets.HBox([c["b_p"], self.b_p_box]), self.admissible, c["sign_b"], c["reset"]])
        command = widgets.VBox([c["reference"], c["ref_amplitude"], c["ref_frequency"], c["t_final"]])
        controls = widgets.HBox([gammas, plant, command], layout=widgets.Layout(flex_flow="row wrap"))
        return widgets.VBox([controls, self.status, self.figure]).add_class("mrac-explorer")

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

    def _titles(self, nussbaum=False):
        """Each panel's title as (text, colour) pieces: the curves' names in their colours, so no legend box
        covers a curve. Under the Nussbaum law panel 1 shows the gains it applies, N(κ)θ̂, and panel 4 its V_dot term."""
        ink = "#222"

        def key(label, names):
            pieces = [(label, ink)]
            for i, name in enumerate(names):
                pieces += [(", " if i else "", ink), (name, COLOURS[i])]
            return pieces

        theta = [f"θ̂_x{i + 1}" for i in range(self.n)] + ["θ̂_r"]  # the painter lowers what follows _
        return [key("Tracking: ", [f"x_{i + 1}" for i in range(self.n)]) + [("; dashed: x_m", ink)],
                key("Applied N(κ)× " if nussbaum else "Estimates ", theta) + [("; dashed: θ*", ink)],
                [("Control u", ink)], [("Lyapunov function V; dotted: V(0)", ink)],
                [("Nussbaum term (b_p N(κ) − 1) κ̇/γ" if nussbaum else "Mixed term (0 with the right sign)", ink)],
                [("Tracking-error norm ‖e‖", ink)]]

    # state -------------------------------------------------------------------
    def parameters(self, values: dict | None = None) -> dict:
        """The settings the controls give (keywords of :meth:`LoopSpec.replace`), or would give with ``values``."""
        v = values or {name: control.value for name, control in self.controls.items() if name != "reset"}
        gamma = [v[f"gamma_{i}"] * v["gamma_scale"] for i in range(self.n + 1)]
        return dict(Gamma=gamma, b_p=float(v["b_p"]), **sign_settings(v["sign_b"], self.spec.nussbaum), reference=v["reference"],
                    ref_amplitude=v["ref_amplitude"], ref_frequency=v["ref_frequency"], t_final=v["t_final"])

    def reset(self):
        """Put every control back to the explorer's starting spec, with one run. The run goes to the page
        first: each control's move is a message of its own, and the picture would wait behind them."""
        with self._lock:
            self._holding = True  # (no run for each control's move)
            try:
                self._update(self._start)
                for name, value in self._start.items():
                    self.controls[name].value = value
            finally:
                self._holding = False

    def _on_change(self, change):
        # a log slider's page sends back 10 ** log10(value), a hair off the value it was set to: no new run
        old, new = change["old"], change["new"]
        echo = isinstance(old, float) and isinstance(new, float) and abs(new - old) <= 1e-12 * abs(old)
        if not (self._holding or echo):
            self.update()

    def _on_typed_b_p(self, change):
        """A number typed into the b_p box: the slider moves to it (one run), or it is refused by name."""
        slider = self.controls["b_p"]
        with self._lock:
            if self._holding or change["new"] == slider.value:
                return
            try:
                slider.value = _on_grid(change["new"])  # the slider's change makes the run
            except MRACInputError as exc:
                self.b_p_box.value = slider.value
                self.status_line = f"{self._run_line}  |  Invalid input: {exc}; the panels show b_p = {slider.value:g}"
                self.status.value = _said(self.status_line, alarm=True)

    def update(self):
        """Simulate with the current controls and redraw; never raises. One at a time, whatever the thread."""
        with self._lock:
            self._update()

    def _update(self, values=None):
        self.updates += 1
        self.last_error = None
        params = self.parameters(values)
        try:
            with warnings.catch_warnings(record=True) as caught:  # shown in the status line, not as warnings
                warnings.simplefilter("always", MRACWarning)
                self.result = simulate(self.spec.replace(**params))
            notes = [str(w.message) for w in caught if issubclass(w.category, MRACWarning)]
            self.status_line = "  |  ".join([self.describe(self.result)] + notes)
            held = self.result.spec.nussbaum is not None or _v_dot_held(self.result)
            alarm = not self.result.success or self.result.sign_mismatch or not held or notes
        except Exception as exc:  # shown in the status line: a student never sees a traceback
            self.result = None
            invalid = isinstance(exc, MRACInputError)
            self.last_error = None if invalid else exc
            self.status_line = f"Invalid input: {exc}" if invalid else f"Internal error: {type(exc).__name__}: {exc}"
            alarm = True
        self._run_line = self.status_line
        status = _said(self.status_line, alarm)
        try:  # the picture first: the page paints it before it lays out the texts below
            self._draw(self.result)
        except Exception as exc:  # pragma: no cover - a drawing failure is reported, never raised
            self.last_error = exc
            status = _said(f"Internal error while drawing: {exc}", alarm=True)
        self.status.value = status
        self.b_p_box.value = params["b_p"]
        kind, B = ("B+", B_PLUS) if params["b_p"] in B_PLUS else ("B-", B_MINUS)
        self.admissible.value = _said(f"admissible set {kind} = [{B.b_lo:g}, {B.b_hi:g}]; sgn b_p = {B.sign_b:+.0f}")
        # the frequency does nothing to a step or to the spec's own r(t): the slider says so by being disabled
        self.controls["ref_frequency"].disabled = params["reference"] not in REFERENCE_KINDS[1:]

    @staticmethod
    def describe(result) -> str:
        """One plain-text status line for ``result``."""
        peak_u = float(np.max(np.abs(result.u[:_shown(result)])))  # over the samples the panels show
        if not result.success:
            return f"{result.message}  |  peak |u| before the stop = {peak_u:.3g}"
        if result.spec.nussbaum is not None:  # its V_dot has the Nussbaum term: no sign, nothing to hold
            law = f"Nussbaum law, no sign used: κ(T) = {result.kappa[-1]:.3g}"
        else:
            law = f"V̇ ≤ 0 held: {'yes' if _v_dot_held(result) else 'no'}" + (
                "  |  implemented sign opposite to sgn b_p" if result.sign_mismatch else "")
        return f"final tracking error ‖e(T)‖ = {result.final_error_norm:.3e}  |  peak |u| = {peak_u:.3g}  |  {law}"

    def series(self, res) -> list:
        """What the panels show of the run ``res``: one ``(t, y)`` per trace (:attr:`panels`), before display;
        a diverged run up to its last sample inside the bound, ``theta*`` and ``V(0)`` as levels."""
        keep = _shown(res)
        t, end = res.t[:keep], self.time_axis_end(res)
        level = lambda value: (np.array([0.0, end]), np.array([value, value]))  # noqa: E731
        columns = [res.x[:keep, i] for i in range(self.n)] + [res.xm[:keep, i] for i in range(self.n)]
        columns += [res.applied_theta[:keep, k] for k in range(self.n + 1)]   # the gains u applies
        out = [(t, y) for y in columns] + [level(value) for value in res.theta_star]
        out += [(t, res.u[:keep]), (t, res.V[:keep]), level(res.V[0]), (t, res.sign_term[:keep])]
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
        for index, title in enumerate(self._titles(res is not None and res.spec.nussbaum is not None)):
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
        """The live app and the status line; in the reading copy a PNG of the panels too (a live page needs none)."""
        bundle = self.widget._repr_mimebundle_(**kwargs)
        data = bundle[0] if isinstance(bundle, tuple) else bundle
        if self.result is not None and flags.reading_copy():
            buffer = io.BytesIO()
            # the same pixels, but no fewer inches than the default's (the text would crowd) nor 80 dpi (too small)
            grow = max(1.0, 13.0 / self.width, 5.2 / self.height)
            plotting.explorer_figure(self.result, self.width * grow, self.height * grow, max(self.dpi / grow, 80.0)
                                     ).savefig(buffer, format="png", dpi="figure")  # its pixels, whatever savefig.dpi
            data = dict(data, **{"image/png": base64.b64encode(buffer.getvalue()).decode("ascii")})
        data = dict(data, **{"text/plain": self.status_line})
        return (data, bundle[1]) if isinstance(bundle, tuple) else data

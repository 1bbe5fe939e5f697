"""Figures of a run, drawn on axes the caller owns (no global pyplot state).

Each ``plot_*`` function takes an ``ax`` (a :class:`matplotlib.axes.Axes`)
and a :class:`~mrac_lesson.simulation.SimulationResult`, draws on it, labels
it and returns the artists it drew, so that a caller can restyle them or move
them to new data. :func:`lesson_figures` builds
the lesson's two figures as standalone :class:`~matplotlib.figure.Figure`
objects (for the command line); :func:`explorer_figure` draws the explorer's six panels as one (the picture
the explorer carries for readers without a kernel).
"""

from __future__ import annotations

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullLocator, SymmetricalLogLocator

__all__ = [
    "PROJECTOR_STYLE",
    "TIME_LABEL",
    "plot_tracking",
    "parameter_labels",
    "plot_parameters",
    "plot_lyapunov",
    "plot_mixed_term",
    "plot_sign_term",
    "plot_lyapunov_rate",
    "plot_control",
    "plot_error_norm",
    "lesson_figures",
    "explorer_figure",
]

#: Sizes legible on a 1280 x 720 projector: text at 12-14 pt for a figure shown at 100 dpi, thicker lines.
#: A notebook sets it once, at the top (``plt.style.use(ml.plotting.PROJECTOR_STYLE)``); the package's own
#: figures (the command line's, the explorer's) are drawn under it too.
PROJECTOR_STYLE = {
    "figure.figsize": (9.0, 4.5), "figure.dpi": 100, "savefig.dpi": 150, "figure.constrained_layout.use": True,
    "font.size": 13, "axes.titlesize": 14, "axes.labelsize": 13, "legend.fontsize": 12,
    "xtick.labelsize": 12, "ytick.labelsize": 12, "lines.linewidth": 2.0, "axes.grid": True, "grid.alpha": 0.4,
    "legend.framealpha": 0.9,
}

TIME_LABEL = "time t (s)"
STATE_UNITS = "(state units)"
MIXED_LABEL = r"mixed term $(b_p-|b_p|\hat s_b)\,\sigma_e\tilde\theta^T\omega$"


def _finish(ax, ylabel, title=None, legend="best"):
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.4)
    if legend:
        ax.legend(loc=legend)


def plot_tracking(ax, result, states=0, legend="best"):
    """Plant states ``x_i`` (solid) against the model states ``x_mi`` (dashed, same colour).

    ``states`` is one index or a sequence of them (``None``: every state).
    Returns ``(plant_lines, model_lines)``.
    """
    index = range(result.n) if states is None else np.atleast_1d(states).tolist()
    plant, model = [], []
    for k in index:
        (line,) = ax.plot(result.t, result.x[:, k], lw=1.4, label=f"$x_{k + 1}$ (plant)")
        plant.append(line)
        model += ax.plot(result.t, result.xm[:, k], "--", lw=1.2, color=line.get_color(),
                         label=f"$x_{{m{k + 1}}}$ (reference model)")
    names = ", ".join(f"$x_{k + 1}$" for k in index)
    _finish(ax, f"{names} {STATE_UNITS}", "Tracking: $x$ (solid), $x_m$ (dashed)", legend)
    return plant, model


def parameter_labels(n: int) -> list[str]:
    """TeX labels ``theta_x1 ... theta_xn, theta_r``."""
    return [rf"$\hat\theta_{{x{i}}}$" for i in range(1, n + 1)] + [r"$\hat\theta_r$"]


def plot_parameters(ax, result, show_star: bool = True, legend="best", applied: bool = False):
    """Estimates ``theta_hat(t)``, with the matching values ``theta*`` as dashed lines of the same colour.

    ``applied=True`` draws the gains the controller applies instead, ``result.applied_theta`` (the same as
    ``theta_hat`` but under the Nussbaum law: ``N(kappa) theta_hat`` in tracking, ``[N(kappa), 0]`` in
    regulation).
    Returns ``(estimate_lines, star_lines)``.
    """
    lines, stars = [], []
    gains = result.applied_theta if applied else result.theta
    for k, label in enumerate(parameter_labels(result.n)):
        (line,) = ax.plot(result.t, gains[:, k], lw=1.4, label=label)
        lines.append(line)
        if show_star:
            stars.append(ax.axhline(result.theta_star[k], color=line.get_color(), ls="--", lw=1.0))
    if show_star:  # one legend entry for the dashed lines, in grey: their colours are the estimates'
        ax.plot([], [], color="0.35", ls="--", lw=1.0, label=r"$\theta^*$ (dashed)")
    _finish(ax, "parameter estimate (parameter units)", r"Estimates $\hat\theta$ (dashed: $\theta^*$)", legend)
    return lines, stars


def plot_lyapunov(ax, result, legend="best"):
    """``V(t)`` with the level ``V(0)`` that the proof says it never exceeds. Returns ``[V_line, V0_line]``."""
    lines = ax.plot(result.t, result.V, lw=1.4, color="C0", label="$V(t)$")
    lines.append(ax.axhline(result.V[0], color="k", ls=":", lw=1.0, label="$V(0)$"))
    _finish(ax, "$V$ (energy units)", "Lyapunov function", legend)
    return lines


def plot_mixed_term(ax, result):
    """The mixed term of ``04_wrong_sign`` (zero with the right sign), in red. Returns ``[line]``."""
    lines = ax.plot(result.t, result.mixed_term, lw=1.0, color="C3", label=MIXED_LABEL)
    ax.set_ylabel("mixed term (energy units / s)", color="C3")
    return lines


def plot_sign_term(ax, result):
    """The term of ``V_dot`` the sign decides, ``result.sign_term``, in red: the mixed term of ``04_wrong_sign``
    (zero with the right sign), or under the Nussbaum law the term ``(b_p N(kappa) - 1) kappa_dot / gamma``
    of ``13_unknown_sign``. Returns ``[line]``."""
    label = (r"Nussbaum term $(b_pN(\kappa)-1)\dot\kappa/\gamma$" if result.spec.nussbaum is not None else
             "mixed term (0 with the right sign)")
    lines = ax.plot(result.t, result.sign_term, lw=1.0, color="C3", label=label)
    ax.set_ylabel("rate (energy units / s)")
    return lines


def plot_lyapunov_rate(ax, result):
    """Chain-rule ``V_dot`` with its two parts: ``-1/2 e^T Q e`` and the mixed term."""
    lines = ax.plot(result.t, result.V_dot, label=r"$\dot V$ (chain rule)")
    lines += ax.plot(result.t, result.dissipation, "--", label=r"$-\frac{1}{2}e^TQe$")
    # labelled by name only: written out, it would be the answer of 03's derive-V_dot exercise
    lines += ax.plot(result.t, result.mixed_term, ":", label="mixed term")
    _finish(ax, r"$\dot V$ (energy units / s)", "Rate of change of V")
    return lines


def plot_control(ax, result, legend=None):
    """Control signal ``u = theta_hat^T omega``. Returns ``[line]``."""
    lines = ax.plot(result.t, result.u, lw=1.2, color="C2", label="$u(t)$")
    _finish(ax, "$u$ (input units)", "Control", legend)
    return lines


def plot_error_norm(ax, result):
    """``||e(t)||`` on a log scale."""
    norm = np.hypot.reduce(result.e, axis=1)  # no overflow where e is huge (a diverging run)
    lines = ax.semilogy(result.t, np.maximum(norm, 1e-300), label=r"$\|e(t)\|$")
    _finish(ax, r"$\|e\|$ (state units)", "Tracking-error norm")
    return lines


def lesson_figures(result, dpi: int = 100):
    """The lesson's two figures: tracking of ``x_1``, and the parameter estimates.

    Returns ``(fig_tracking, fig_parameters)``, :class:`~matplotlib.figure.Figure`
    objects that are not registered with pyplot.
    """
    with matplotlib.rc_context(PROJECTOR_STYLE):
        fig_tracking = Figure(figsize=(9, 4.5), dpi=dpi)
        plot_tracking(fig_tracking.add_subplot(), result)
        fig_parameters = Figure(figsize=(9, 4.5), dpi=dpi)
        # the legend beside the axes: inside, it would cover a dashed theta* line
        plot_parameters(fig_parameters.add_subplot(), result, legend=None)
        fig_parameters.axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig_tracking, fig_parameters


def explorer_figure(result, width: float = 13.0, height: float = 5.2, dpi: float = 80):
    """The explorer's six panels for ``result`` as one :class:`~matplotlib.figure.Figure` (not registered with pyplot).

    Tracking, estimates, control (top row); ``V``, the mixed term, ``||e||`` (bottom row); under the Nussbaum
    law the applied gains ``N(kappa) theta_hat`` and its term of V_dot instead. Each legend sits
    above its panel, so that it covers no curve; the mixed term has a panel of its own (with the right sign
    it is zero at every t, and on a second axis of the ``V`` panel it would lie on ``V``). A run that diverged
    is shown up to just past its stop (a red dashed line) on symmetric-log axes.
    """
    stop = result.t_stop
    end = min(result.t_final, 1.15 * stop) if stop is not None else result.t_final
    with matplotlib.rc_context(PROJECTOR_STYLE):
        fig = Figure(figsize=(width, height), dpi=dpi, layout="constrained")
        axes = fig.subplots(2, 3).ravel()
        plot_tracking(axes[0], result, states=None, legend=None)
        plot_parameters(axes[1], result, legend=None, applied=True)   # as the live panels: the gains u applies
        plot_control(axes[2], result)
        plot_lyapunov(axes[3], result, legend=None)
        plot_sign_term(axes[4], result)
        nussbaum = result.spec.nussbaum is not None
        plot_error_norm(axes[5], result)[0].set_label(r"$\|e(t)\|$")
        axes[0].set_ylabel(f"$x$ {STATE_UNITS}")
        for k, (plant, model) in enumerate(zip(axes[0].lines[::2], axes[0].lines[1::2])):
            plant.set_label(f"$x_{k + 1}$")
            model.set_label(f"$x_{{m{k + 1}}}$")
        axes[1].set_ylabel(r"$N(\kappa)\hat\theta$ (parameter units)" if nussbaum else  # the live panels' words
                           r"$\hat\theta$ (parameter units)")
        inside = slice(0, max(result.t.size - 1, 1)) if stop is not None else slice(None)
        for ax in axes:
            ax.set_title("")
            ax.set_xlim(0.0, end)
            if stop is not None:
                ax.axvline(stop, color="r", ls="--", lw=1.2)
            if stop is not None and ax is not axes[5]:  # the growth in decades, the sample past the bound left out
                values = np.concatenate([line.get_ydata()[inside] if len(line.get_ydata()) > 2 else
                                         line.get_ydata() for line in ax.lines[:-1]])
                ax.set_yscale("symlog", linthresh=1.0)
                ax.yaxis.set_major_locator(SymmetricalLogLocator(base=10, linthresh=1.0, subs=[1.0]))
                ax.yaxis.get_major_locator().set_params(numticks=6)
                ax.yaxis.set_minor_locator(NullLocator())
                ax.set_ylim(min(values.min() * 1.5, -0.5), max(values.max() * 1.5, 0.5))
            handles = [line for line in ax.lines if not line.get_label().startswith("_")]
            ax.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncols=min(len(handles), 4),
                      frameon=False, borderaxespad=0.2, handlelength=1.6, columnspacing=0.8)
        for ax in axes[:3]:
            ax.set_xlabel("")
    return fig

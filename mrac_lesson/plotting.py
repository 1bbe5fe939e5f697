"""Figures of a run, drawn on axes the caller owns (no global pyplot state).

Each ``plot_*`` function takes an ``ax`` (a :class:`matplotlib.axes.Axes`)
and a :class:`~mrac_lesson.simulation.SimulationResult`, draws on it, labels
it and returns the lines it drew, so that a widget can later update them in
place. :func:`lesson_figures` builds the lesson's two figures as standalone
:class:`~matplotlib.figure.Figure` objects (for the command line).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

__all__ = [
    "TIME_LABEL",
    "plot_tracking",
    "parameter_labels",
    "plot_parameters",
    "plot_lyapunov",
    "plot_lyapunov_rate",
    "plot_control",
    "plot_error_norm",
    "lesson_figures",
]

TIME_LABEL = "time t (s)"
STATE_UNITS = "(state units)"


def _finish(ax, ylabel, title=None):
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.4)
    ax.legend(loc="best", fontsize="small")


def plot_tracking(ax, result, state: int = 0):
    """Plant state ``x_i`` (solid) against the model state ``x_mi`` (dashed)."""
    i = state + 1
    lines = ax.plot(result.t, result.x[:, state], label=f"$x_{i}$ (plant)")
    lines += ax.plot(result.t, result.xm[:, state], "--", label=f"$x_{{m{i}}}$ (reference model)")
    _finish(ax, f"$x_{i}$, $x_{{m{i}}}$ {STATE_UNITS}", "Tracking")
    return lines


def parameter_labels(n: int) -> list[str]:
    """TeX labels ``theta_x1 ... theta_xn, theta_r``."""
    return [rf"$\hat\theta_{{x{i}}}$" for i in range(1, n + 1)] + [r"$\hat\theta_r$"]


def plot_parameters(ax, result, show_star: bool = True):
    """Estimates ``theta_hat(t)``, with the matching values ``theta*`` as dashed lines of the same colour."""
    lines = []
    for k, label in enumerate(parameter_labels(result.n)):
        (line,) = ax.plot(result.t, result.theta[:, k], label=label)
        lines.append(line)
        if show_star:
            ax.axhline(result.theta_star[k], color=line.get_color(), ls="--", lw=1.0)
    _finish(ax, "parameter estimate (controller units)", r"Estimates $\hat\theta$ (dashed: $\theta^*$)")
    return lines


def plot_lyapunov(ax, result):
    """``V(t)`` with the level ``V(0)`` that the proof says it never exceeds."""
    lines = ax.plot(result.t, result.V, label="$V(t)$")
    lines.append(ax.axhline(result.V[0], color="k", ls=":", lw=1.0, label="$V(0)$"))
    _finish(ax, "$V$ (energy units)", "Lyapunov function")
    return lines


def plot_lyapunov_rate(ax, result):
    """Chain-rule ``V_dot`` with its two parts: ``-1/2 e^T Q e`` and the mixed term."""
    lines = ax.plot(result.t, result.V_dot, label=r"$\dot V$ (chain rule)")
    lines += ax.plot(result.t, result.dissipation, "--", label=r"$-\frac{1}{2}e^TQe$")
    lines += ax.plot(result.t, result.mixed_term, ":",
                     label=r"mixed term $(b_p-|b_p|\hat s_b)\sigma_e\tilde\theta^T\omega$")
    _finish(ax, r"$\dot V$ (energy units / s)", "Rate of change of V")
    return lines


def plot_control(ax, result):
    """Control signal ``u = theta_hat^T omega``."""
    lines = ax.plot(result.t, result.u, label="$u(t)$")
    _finish(ax, "$u$ (input units)", "Control")
    return lines


def plot_error_norm(ax, result):
    """``||e(t)||`` on a log scale."""
    norm = np.linalg.norm(result.e, axis=1)
    lines = ax.semilogy(result.t, np.maximum(norm, 1e-300), label=r"$\|e(t)\|$")
    _finish(ax, r"$\|e\|$ (state units)", "Tracking-error norm")
    return lines


def lesson_figures(result, dpi: int = 100):
    """The lesson's two figures: tracking of ``x_1``, and the parameter estimates.

    Returns ``(fig_tracking, fig_parameters)``, :class:`~matplotlib.figure.Figure`
    objects that are not registered with pyplot.
    """
    fig_tracking = Figure(figsize=(7, 4), dpi=dpi, layout="constrained")
    plot_tracking(fig_tracking.add_subplot(), result)
    fig_parameters = Figure(figsize=(7, 4), dpi=dpi, layout="constrained")
    plot_parameters(fig_parameters.add_subplot(), result)
    return fig_tracking, fig_parameters

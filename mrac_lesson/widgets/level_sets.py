"""The picture of the proof: level sets of ``V`` and a trajectory crossing them (``03_adaptive_law_and_proof``).

The lesson's Lyapunov function (its section 5, the proof of the theorem) is

    V = 1/2 e^T P e + |b_p|/2 theta_tilde^T Gamma^-1 theta_tilde .

Both parts are weighted squares, so in the plane of the two weighted sizes

    a = sqrt(e^T P e)                                  (the tracking error, measured by P)
    b = sqrt(|b_p| theta_tilde^T Gamma^-1 theta_tilde)    (the parameter error, measured by |b_p| Gamma^-1)

``V = (a^2 + b^2) / 2``: its level sets are quarter circles around the origin, of radius ``sqrt(2 V)``. The
proof's ``V_dot = -1/2 e^T Q e <= 0`` says that a trajectory of the loop, drawn in this plane, crosses them
inward or runs along one, never outward; its end on the ``b`` axis (``e = 0``, ``theta_tilde != 0``) is the
parameter error the theorem leaves. :func:`draw_level_sets` draws the circles and the trajectory of a
:class:`~mrac_lesson.simulation.SimulationResult` on an axes the caller owns; it never touches pyplot::

    fig, ax = plt.subplots()
    picture = draw_level_sets(ax, ml.simulate())
    picture.V.max() <= picture.V[0]          # True: V never rises along the drawn trajectory
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LevelSetPicture", "draw_level_sets", "weighted_sizes"]

#: Both axes are in the square root of V's energy units.
E_LABEL = "tracking error $\\sqrt{e^TPe}$ (\u221aenergy units)"
THETA_LABEL = "parameter error\n$\\sqrt{|b_p|\\,\\tilde\\theta^T\\Gamma^{-1}\\tilde\\theta}$ (\u221aenergy units)"


@dataclass(frozen=True, eq=False)
class LevelSetPicture:
    """What :func:`draw_level_sets` drew, and the numbers it drew from.

    Attributes
    ----------
    levels : ndarray
        The values of ``V`` whose level sets are drawn, increasing.
    contours : matplotlib.contour.QuadContourSet
        The level sets (quarter circles of radius ``sqrt(2 V)``).
    trajectory : matplotlib.lines.Line2D
        The run's path in the plane ``(a, b)``.
    start, end : matplotlib.lines.Line2D
        The markers at the first and last drawn samples.
    t, a, b : ndarray
        The drawn samples' times and weighted sizes ``a = sqrt(e^T P e)``,
        ``b = sqrt(|b_p| theta_tilde^T Gamma^-1 theta_tilde)``.
    """

    levels: np.ndarray
    contours: object
    trajectory: object
    start: object
    end: object
    t: np.ndarray
    a: np.ndarray
    b: np.ndarray

    @property
    def V(self) -> np.ndarray:
        """``V = (a^2 + b^2) / 2`` along the drawn trajectory."""
        return 0.5 * (self.a ** 2 + self.b ** 2)


def weighted_sizes(result) -> tuple[np.ndarray, np.ndarray]:
    """``(a, b)``: ``sqrt(e^T P e)`` and ``sqrt(|b_p| theta_tilde^T Gamma^-1 theta_tilde)`` at every sample.

    Computed from ``e`` and ``theta_tilde`` of ``result`` with its loop's ``P``, ``Gamma`` and ``b_p``, so that
    ``(a^2 + b^2) / 2`` is the lesson's ``V`` (the result's own ``V`` is not read).
    """
    loop = result.loop
    e = np.asarray(result.e, dtype=float)
    theta_tilde = np.asarray(result.theta_tilde, dtype=float)
    Gamma_inv = np.linalg.inv(loop.Gamma)
    with np.errstate(all="ignore"):
        a2 = np.einsum("ki,ij,kj->k", e, loop.P, e)
        b2 = abs(loop.plant.b_p) * np.einsum("ki,ij,kj->k", theta_tilde, Gamma_inv, theta_tilde)
    return np.sqrt(np.maximum(a2, 0.0)), np.sqrt(np.maximum(b2, 0.0))


def _default_levels(V, count: int) -> np.ndarray:
    """``count`` levels from the last drawn value of ``V`` up to ``V(0)``, evenly spaced."""
    low, high = float(V[-1]), float(V[0])
    if not high > low:  # V did not fall (a run that stayed put, or a wrong sign): levels up to the largest V
        low, high = float(np.min(V)), float(np.max(V))
    if not high > 0:
        raise ValueError("the run starts at V = 0 (e = 0 and theta_hat = theta*): there is nothing to draw")
    if high - low < 1e-9 * high:
        return np.array([high])
    return np.linspace(low, high, count)


def draw_level_sets(ax, result, levels=None, *, count: int = 6, t_max: float | None = None, arrows: int = 3,
                    view: str = "trajectory", colour: str = "C0", legend: bool = True) -> LevelSetPicture:
    """Draw level sets of ``V`` and the run's trajectory across them, on ``ax``.

    The lesson's ``V = 1/2 e^T P e + |b_p|/2 theta_tilde^T Gamma^-1 theta_tilde`` (section 5 of the lesson,
    the proof of the theorem) is ``(a^2 + b^2) / 2`` in the plane of ``a = sqrt(e^T P e)`` and
    ``b = sqrt(|b_p| theta_tilde^T Gamma^-1 theta_tilde)``, so its level sets are quarter circles. With the
    right sign the trajectory crosses them inward (``V_dot = -1/2 e^T Q e <= 0``); with a wrong one it may
    cross them outward.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes to draw on (the caller owns the figure).
    result : SimulationResult
        The run to draw.
    levels : sequence of float, optional
        The values of ``V`` to draw, positive (drawn in increasing order). Default: ``count`` levels evenly
        spaced from the last drawn ``V`` up to ``V(0)``.
    count : int
        How many levels to draw when ``levels`` is not given.
    t_max : float, optional
        Draw the trajectory up to this time only (a diverging run: up to before it leaves the picture).
    arrows : int
        How many arrows show the direction of time along the trajectory.
    view : {'trajectory', 'quarter'}
        ``'trajectory'``: the part of the plane the trajectory crosses (from the ``b`` axis, ``e = 0``, to a
        little beyond its largest ``a``); ``'quarter'``: the whole quarter plane from the origin (``V = 0``) to
        the largest level drawn.
    colour : str
        The trajectory's colour.
    legend : bool
        Put a legend beside the axes (outside, on the right, where it covers no curve).

    Returns
    -------
    LevelSetPicture
        The artists drawn and the drawn samples (``picture.V`` is ``V`` along them).
    """
    a, b = weighted_sizes(result)
    t = np.asarray(result.t, dtype=float)
    drawable = np.isfinite(a) & np.isfinite(b)
    if t_max is not None:
        drawable &= t <= t_max
    stops = np.flatnonzero(~drawable)
    count_drawn = int(stops[0]) if stops.size else drawable.size   # from t = 0 up to the first sample not drawn
    if count_drawn == 0:
        raise ValueError("no finite sample to draw (before t_max)")
    t, a, b = t[:count_drawn], a[:count_drawn], b[:count_drawn]
    V = 0.5 * (a ** 2 + b ** 2)
    if levels is None:
        levels = _default_levels(V, int(count))
    levels = np.sort(np.asarray(levels, dtype=float).ravel())
    if levels.size == 0 or not np.all(np.isfinite(levels)) or np.any(levels <= 0):
        raise ValueError(f"levels must be positive finite values of V; got {levels.tolist()}")

    if view not in ("trajectory", "quarter"):
        raise ValueError(f"view must be 'trajectory' or 'quarter', got {view!r}")
    radii = np.sqrt(2 * levels)
    if view == "quarter":
        x_max = y_max = 1.06 * max(radii.max(), a.max(), b.max())
        y_min = 0.0
    else:
        x_max = max(1.45 * a.max(), 0.3 * max(b.max(), radii.max()))   # wide enough when e stays near 0
        y_min = max(0.0, min(b.min(), radii.min()) - 0.18 * x_max)
        y_max = max(b.max(), radii.max()) + 0.08 * x_max
    grid_a, grid_b = np.linspace(0.0, x_max, 400), np.linspace(y_min, y_max, 400)
    A, B = np.meshgrid(grid_a, grid_b)
    contours = ax.contour(A, B, 0.5 * (A ** 2 + B ** 2), levels=levels, colors="0.45", linewidths=1.1)
    # each circle labelled near the bottom of the picture, or right of the run where it leaves it
    places = []
    y_label, x_label = y_min + 0.1 * (y_max - y_min), 0.5 * (a.max() + x_max) if view == "trajectory" else 0.78 * x_max
    for radius in radii:
        if y_label < radius <= np.hypot(x_label, y_label):
            places.append((float(np.sqrt(radius ** 2 - y_label ** 2)), y_label))
        elif radius > x_label and y_min < np.sqrt(radius ** 2 - x_label ** 2) < y_max:
            places.append((x_label, float(np.sqrt(radius ** 2 - x_label ** 2))))
    if places:
        ax.clabel(contours, fmt=lambda v: f"V = {v:.2f}", fontsize=12, inline=True, manual=places)
    (trajectory,) = ax.plot(a, b, color=colour, lw=2.4, label=f"the run, $t$ = 0 to {t[-1]:g} s")
    (start,) = ax.plot(a[:1], b[:1], "o", color=colour, ms=9, clip_on=False, label="$t=0$")
    (end,) = ax.plot(a[-1:], b[-1:], "s", color="k", ms=8, clip_on=False, label=f"$t={t[-1]:g}$ s")
    ax.plot([], [], color="0.45", lw=1.1, label="level sets of $V$")
    # arrows at equal steps of arc length, so they show where the trajectory moves, not where it rests
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(a), np.diff(b)))])
    for k in range(1, int(arrows) + 1):
        if arc[-1] <= 0:
            break
        i = int(np.searchsorted(arc, arc[-1] * k / (arrows + 1)))
        j = min(i + 1, a.size - 1)
        while j < a.size - 1 and np.hypot(a[j] - a[i], b[j] - b[i]) < 1e-3 * x_max:
            j += 1
        if j > i:
            ax.annotate("", xy=(a[j], b[j]), xytext=(a[i], b[i]),
                        arrowprops=dict(arrowstyle="-|>", color=colour, lw=2.0, mutation_scale=22))
    ax.set_xlim(0.0, x_max)
    ax.set_ylim(y_min, y_max)
    ax.set_aspect("equal")
    ax.set_xlabel(E_LABEL)
    ax.set_ylabel(THETA_LABEL)
    ax.set_title("Level sets of $V$ and the trajectory")
    if legend:
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))
    return LevelSetPicture(levels=levels, contours=contours, trajectory=trajectory, start=start, end=end,
                           t=t, a=a, b=b)

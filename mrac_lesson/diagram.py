"""The signal-flow block diagram of the sign-corrected MRAC loop (``03_adaptive_law_and_proof``).

:func:`draw_block_diagram` draws, on an :class:`~matplotlib.axes.Axes` the
caller owns, the loop that :func:`~mrac_lesson.dynamics.closed_loop_rhs`
integrates: the command ``r`` drives the reference model and, through the
regressor ``omega = [x; r]``, the controller ``u = theta_hat^T omega``; the
plant's state ``x`` and the model's ``x_m`` meet at the tracking error
``e = x - x_m``; ``sigma_e = e^T P b0`` and ``omega`` (the x and r wires,
joined at :data:`OMEGA_JUNCTION`) feed the adaptive law
``theta_hat_dot = -s_b Gamma omega sigma_e``, whose integral ``theta_hat`` sets
the controller's gains. The package never touches pyplot::

    fig, ax = plt.subplots(figsize=(10, 5.2))
    diagram = ml.diagram.draw_block_diagram(ax)
    sorted(diagram.blocks)    # ['adaptive law', 'controller', 'error', 'filtered error', 'plant', 'reference model']
"""

from __future__ import annotations

from dataclasses import dataclass, field

from matplotlib.patches import Circle, FancyBboxPatch

from .validation import as_sign

__all__ = ["BlockDiagram", "draw_block_diagram", "BLOCKS", "SIGNALS"]

#: The blocks the diagram draws, by name.
BLOCKS = ("reference model", "controller", "plant", "error", "filtered error", "adaptive law")
#: The signals the diagram draws, by name (each is one labelled wire, or a few wires carrying the same signal).
SIGNALS = ("r", "u", "x", "x_m", "e", "sigma_e", "omega", "theta_hat")

#: Where the x and r wires meet to form the regressor omega = [x; r] that feeds the adaptive law.
OMEGA_JUNCTION = (4.0, 1.85)

_BLOCK_STYLE = dict(boxstyle="round,pad=0.02,rounding_size=0.12", linewidth=1.3)
_COLOURS = {"reference model": "#dbe9f6", "controller": "#fde9d2", "plant": "#e3f1dc",
            "error": "#ffffff", "filtered error": "#efe6f5", "adaptive law": "#f9dede"}


@dataclass(frozen=True)
class BlockDiagram:
    """The artists :func:`draw_block_diagram` drew, by name, so that a caller can restyle or test them.

    Attributes
    ----------
    blocks : dict of str to matplotlib.patches.Patch
        One patch per block of :data:`BLOCKS`.
    block_text : dict of str to matplotlib.text.Text
        The text written in each block (its name and its equation).
    signals : dict of str to list of matplotlib.artist.Artist
        The wires (lines and arrows) of each signal of :data:`SIGNALS`.
    signal_labels : dict of str to matplotlib.text.Text
        The label of each signal, written beside one of its wires.
    sign_b : float or None
        The sign written in the adaptive law (``None``: the symbol ``s_b``).
    """

    blocks: dict = field(default_factory=dict)
    block_text: dict = field(default_factory=dict)
    signals: dict = field(default_factory=dict)
    signal_labels: dict = field(default_factory=dict)
    sign_b: float | None = None


def _law_title(sign_b) -> str:
    return "adaptive law" if sign_b is None else rf"adaptive law, $s_b = {int(sign_b):+d}$"


def _law_text(sign_b) -> str:
    integral = r"$\hat\theta = \int \dot{\hat\theta}\,dt$"
    if sign_b is None:
        return r"$\dot{\hat\theta} = -s_b\,\Gamma\,\omega\,\sigma_e$" + "\n" + integral
    written = r"-\Gamma\,\omega\,\sigma_e" if sign_b > 0 else r"+\Gamma\,\omega\,\sigma_e"
    return rf"$\dot{{\hat\theta}} = {written}$" + "\n" + integral


def draw_block_diagram(ax, sign_b=None) -> BlockDiagram:
    """Draw the signal-flow block diagram of the closed loop on ``ax`` and return its artists.

    Blocks: the reference model, the controller ``u = theta_hat^T omega``, the
    plant, the tracking error ``e = x - x_m`` (a summing junction), the
    filtered error ``sigma_e = e^T P b0`` and the adaptive law with its
    integrator. Signals: ``r``, ``u``, ``x``, ``x_m``, ``e``, ``sigma_e``,
    ``omega = [x; r]`` and ``theta_hat``. The plant's gain ``b_p`` appears only
    inside the plant: no wire carries it to the controller or the law.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes owned by the caller; the diagram fills it (limits 0-10 by 0-6, no ticks, equal aspect).
    sign_b : {None, +1, -1}, optional
        The implemented sign ``s_b``. ``None`` writes the law with the symbol
        ``s_b``; ``+1`` or ``-1`` writes the sign out.

    Returns
    -------
    BlockDiagram
        The patches, texts and wires drawn, by name (:data:`BLOCKS`, :data:`SIGNALS`).

    Raises
    ------
    MRACInputError
        When ``sign_b`` is neither ``None`` nor +1 / -1.
    """
    sign = None if sign_b is None else as_sign(sign_b, "sign_b")
    diagram = BlockDiagram(sign_b=sign)
    ax.set_xlim(0.0, 10.0)
    ax.set_ylim(0.0, 6.0)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)

    # ---- blocks: name -> (centre x, centre y, width, height, text)
    layout = {
        "reference model": (4.6, 5.05, 2.9, 1.0,
                            "reference model\n" + r"$\dot x_m = A_m x_m + b_m b_0 r$"),
        "controller": (2.6, 3.05, 2.2, 1.0, "controller\n" + r"$u = \hat\theta^T\omega$"),
        "plant": (5.6, 3.05, 2.5, 1.0, "plant\n" + r"$\dot x = A_p x + b_p b_0 u$"),
        "filtered error": (8.65, 1.6, 2.1, 0.9, "filtered error\n" + r"$\sigma_e = e^T P b_0$"),
        "adaptive law": (4.6, 0.85, 3.5, 1.1, _law_title(sign) + "\n" + _law_text(sign)),
    }
    for name, (cx, cy, w, h, text) in layout.items():
        patch = FancyBboxPatch((cx - w / 2, cy - h / 2), w, h, facecolor=_COLOURS[name], edgecolor="0.2",
                               **_BLOCK_STYLE)
        ax.add_patch(patch)
        diagram.blocks[name] = patch
        diagram.block_text[name] = ax.text(cx, cy, text, ha="center", va="center", fontsize=9.5, linespacing=1.5)
    junction = (8.65, 3.05)
    circle = Circle(junction, 0.28, facecolor=_COLOURS["error"], edgecolor="0.2", linewidth=1.3)
    ax.add_patch(circle)
    diagram.blocks["error"] = circle
    diagram.block_text["error"] = ax.text(*junction, r"$\Sigma$", ha="center", va="center", fontsize=11)
    ax.text(junction[0] - 0.42, junction[1] + 0.12, "+", ha="center", va="bottom", fontsize=10)
    ax.text(junction[0] + 0.12, junction[1] + 0.34, "−", ha="left", va="bottom", fontsize=11)
    ax.text(junction[0] + 0.34, junction[1] - 0.32, r"$e = x - x_m$", ha="left", va="top", fontsize=9)

    def wire(signal, points, arrow=True, dot_at=None):
        """A polyline through ``points``, arrowhead on the last segment, a junction dot at ``dot_at``."""
        artists = diagram.signals.setdefault(signal, [])
        xs, ys = zip(*points)
        if len(points) > 2:
            artists += ax.plot(xs[:-1], ys[:-1], color="0.15", lw=1.2, solid_capstyle="butt")
        start = points[-2]
        artists.append(ax.annotate("", xy=points[-1], xytext=start,
                                   arrowprops=dict(arrowstyle="-|>" if arrow else "-", color="0.15", lw=1.2,
                                                   shrinkA=0, shrinkB=0, mutation_scale=12)))
        if dot_at is not None:
            artists += ax.plot(*dot_at, "o", color="0.15", ms=3.5)

    def label(signal, xy, text, **kw):
        diagram.signal_labels[signal] = ax.text(*xy, text, fontsize=10.5, color="#17407a", **kw)

    # r: the source on the left, to the reference model and to the controller's regressor
    ax.text(0.25, 4.2, r"$r(t)$", ha="left", va="center", fontsize=11)
    wire("r", [(0.75, 4.2), (0.95, 4.2), (0.95, 5.05), (3.15, 5.05)], dot_at=(0.95, 4.2))
    wire("r", [(0.95, 4.2), (0.95, 3.25), (1.5, 3.25)], dot_at=(0.95, 3.25))
    wire("r", [(0.95, 3.25), (0.95, 1.85), (4.0, 1.85)], arrow=False)      # ... and on to the omega junction
    label("r", (1.05, 5.12), r"$r$", va="bottom")
    # u: controller -> plant
    wire("u", [(3.7, 3.05), (4.35, 3.05)])
    label("u", (3.95, 3.12), r"$u$", va="bottom")
    # x: plant -> error junction (+), back to the controller (omega) and down to the law (omega)
    wire("x", [(6.85, 3.05), (8.37, 3.05)], dot_at=(7.35, 3.05))
    wire("x", [(7.35, 3.05), (7.35, 2.2), (1.15, 2.2), (1.15, 2.85), (1.5, 2.85)], dot_at=(4.0, 2.2))
    wire("x", [(4.0, 2.2), (4.0, OMEGA_JUNCTION[1])], arrow=False)          # ... and down to the omega junction
    label("x", (7.55, 3.12), r"$x$", va="bottom")
    # x_m: reference model -> error junction (-)
    wire("x_m", [(6.05, 5.05), (8.65, 5.05), (8.65, 3.33)])
    label("x_m", (7.3, 5.12), r"$x_m$", va="bottom")
    # e: junction -> filtered error
    wire("e", [(8.65, 2.77), (8.65, 2.05)])
    label("e", (8.75, 2.4), r"$e$", va="center")
    # sigma_e: filtered error -> adaptive law
    wire("sigma_e", [(8.65, 1.15), (8.65, 0.85), (6.35, 0.85)])
    label("sigma_e", (7.1, 0.92), r"$\sigma_e$", va="bottom")
    # omega = [x; r]: the regressor, where the x and r wires meet, into the law
    wire("omega", [OMEGA_JUNCTION, (4.0, 1.4)], dot_at=OMEGA_JUNCTION)
    label("omega", (4.1, 1.62), r"$\omega = [x;\,r]$", va="center")
    # theta_hat: law -> controller
    wire("theta_hat", [(2.85, 0.85), (2.3, 0.85), (2.3, 2.55)])
    label("theta_hat", (2.2, 1.2), r"$\hat\theta$", ha="right", va="center")
    return diagram

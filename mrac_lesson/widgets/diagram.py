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

:func:`draw_block_wiring` draws the same loop as :mod:`mrac_lesson.block_diagram`
wires it with python-control: its blocks and the named signals ``ct.interconnect``
joins (``09_five_environments``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from matplotlib.patches import Circle, FancyBboxPatch

from ..core.validation import as_sign

__all__ = ["BlockDiagram", "draw_block_diagram", "BLOCKS", "SIGNALS", "BlockWiring", "draw_block_wiring",
           "WIRING_BLOCKS", "WIRING_SIGNALS"]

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



def _blank_canvas(ax):
    """A 10 x 6 drawing area with equal scales and no axes, for the block figures."""
    ax.set_xlim(0.0, 10.0)
    ax.set_ylim(0.0, 6.0)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)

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
    _blank_canvas(ax)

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
        diagram.block_text[name] = ax.text(cx, cy, text, ha="center", va="center", fontsize=11, linespacing=1.45)
    junction = (8.65, 3.05)
    circle = Circle(junction, 0.28, facecolor=_COLOURS["error"], edgecolor="0.2", linewidth=1.3)
    ax.add_patch(circle)
    diagram.blocks["error"] = circle
    diagram.block_text["error"] = ax.text(*junction, r"$\Sigma$", ha="center", va="center", fontsize=11)
    ax.text(junction[0] - 0.42, junction[1] + 0.12, "+", ha="center", va="bottom", fontsize=10)
    ax.text(junction[0] + 0.12, junction[1] + 0.34, "−", ha="left", va="bottom", fontsize=11)
    ax.text(junction[0] + 0.34, junction[1] - 0.32, r"$e = x - x_m$", ha="left", va="top", fontsize=11)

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
        diagram.signal_labels[signal] = ax.text(*xy, text, fontsize=12, color="#17407a", **kw)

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


# ---- the python-control wiring (09_five_environments) ---------------------------------------------------------

#: The blocks of :mod:`mrac_lesson.block_diagram`, as :func:`draw_block_wiring` draws them.
WIRING_BLOCKS = ("plant", "reference_model", "adaptive_law", "controller", "error")
#: The signals that connect them (the names given to ``ct.interconnect``).
WIRING_SIGNALS = ("r", "u", "x", "x_m", "e", "theta_hat")

_WIRING_COLOURS = {"reference_model": "#dbe9f6", "controller": "#fde9d2", "plant": "#e3f1dc",
                   "error": "#ffffff", "adaptive_law": "#f9dede"}


@dataclass(frozen=True)
class BlockWiring(BlockDiagram):
    """The artists :func:`draw_block_wiring` drew, and the connections they show.

    Attributes
    ----------
    sources : dict of str to str
        For each signal of :data:`WIRING_SIGNALS`, the block whose output it is (``'input'`` for ``r``).
    destinations : dict of str to tuple of str
        For each signal, the blocks whose input it is, as the arrows of the figure show them.
    """

    sources: dict = field(default_factory=dict)
    destinations: dict = field(default_factory=dict)


def draw_block_wiring(ax) -> BlockWiring:
    """Draw the loop as :mod:`mrac_lesson.block_diagram` wires it with python-control, on ``ax``.

    Five blocks, each labelled with its name in the interconnected system and
    the python-control object it is (``ct.ss``, ``ct.summing_junction``,
    ``ct.nlsys``), and the six signals ``r, u, x, x_m, e, theta_hat`` that
    ``ct.interconnect`` joins by name (``09_five_environments``). ``b_p``
    appears in the plant block only.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes owned by the caller; the figure fills it (limits 0-10 by 0-6, no ticks, equal aspect).

    Returns
    -------
    BlockWiring
        The patches, texts and wires drawn, by name, and which block each signal leaves and enters.
    """
    wiring = BlockWiring()
    _blank_canvas(ax)
    layout = {  # name -> (centre x, centre y, width, height, text)
        "reference_model": (5.2, 5.15, 3.4, 1.0,
                            "reference_model: ct.ss\n" + r"$\dot x_m = A_m x_m + b_m b_0 r$"),
        "controller": (2.4, 3.1, 2.2, 1.1, "controller: ct.nlsys\n(static)  " + r"$u = \hat\theta^T\omega$"),
        "plant": (5.7, 3.1, 2.6, 1.1, "plant: ct.ss\n" + r"$\dot x = A_p x + b_p b_0 u$"),
        "error": (8.75, 3.1, 2.3, 1.3, "error:\nct.summing_\njunction  " + r"$e = x - x_m$"),
        "adaptive_law": (5.7, 0.85, 4.2, 1.1, r"adaptive_law: ct.nlsys, state $\hat\theta$" + "\n"
                         + r"$\dot{\hat\theta} = -s_b\Gamma\omega\sigma_e,\ \sigma_e = e^T P b_0$"),
    }
    for name, (cx, cy, w, h, text) in layout.items():
        patch = FancyBboxPatch((cx - w / 2, cy - h / 2), w, h, facecolor=_WIRING_COLOURS[name], edgecolor="0.2",
                               **_BLOCK_STYLE)
        ax.add_patch(patch)
        wiring.blocks[name] = patch
        wiring.block_text[name] = ax.text(cx, cy, text, ha="center", va="center", fontsize=10.5, linespacing=1.35)

    def wire(signal, points, into=None, dot_at=None):
        """A polyline through ``points`` with an arrowhead into block ``into`` (``None``: ends on another wire)."""
        artists = wiring.signals.setdefault(signal, [])
        xs, ys = zip(*points)
        if len(points) > 2:
            artists += ax.plot(xs[:-1], ys[:-1], color="0.15", lw=1.2, solid_capstyle="butt")
        artists.append(ax.annotate("", xy=points[-1], xytext=points[-2],
                                   arrowprops=dict(arrowstyle="-|>" if into else "-", color="0.15", lw=1.2,
                                                   shrinkA=0, shrinkB=0, mutation_scale=12)))
        if dot_at is not None:
            artists += ax.plot(*dot_at, "o", color="0.15", ms=3.5)
        if into is not None:
            wiring.destinations[signal] = wiring.destinations.get(signal, ()) + (into,)

    def label(signal, xy, **kw):
        text = {"r": "$r$", "u": "$u$", "x": "$x$", "x_m": "$x_m$", "e": "$e$", "theta_hat": r"$\hat\theta$"}[signal]
        wiring.signal_labels[signal] = ax.text(*xy, text, fontsize=12, color="#17407a", **kw)

    # r: the interconnected system's input, to the model, the controller and the law
    ax.text(0.15, 4.2, "input", ha="left", va="top", fontsize=10, color="0.35")
    wire("r", [(0.15, 4.3), (0.8, 4.3), (0.8, 5.15), (3.5, 5.15)], into="reference_model", dot_at=(0.8, 4.3))
    wire("r", [(0.8, 4.3), (0.8, 3.4), (1.3, 3.4)], into="controller", dot_at=(0.8, 3.4))
    wire("r", [(0.8, 3.4), (0.8, 1.15), (3.6, 1.15)], into="adaptive_law")
    label("r", (0.3, 4.37), va="bottom")
    # u: controller -> plant
    wire("u", [(3.5, 3.1), (4.4, 3.1)], into="plant")
    label("u", (3.85, 3.17), va="bottom")
    # x: plant -> error, back to the controller and down to the law
    wire("x", [(7.0, 3.1), (7.75, 3.1)], into="error", dot_at=(7.35, 3.1))
    wire("x", [(7.35, 3.1), (7.35, 2.1), (1.05, 2.1), (1.05, 2.8), (1.3, 2.8)], into="controller",
         dot_at=(5.0, 2.1))
    wire("x", [(5.0, 2.1), (5.0, 1.4)], into="adaptive_law")
    label("x", (7.45, 2.55), va="center")
    # x_m: reference model -> error
    wire("x_m", [(6.9, 5.15), (8.7, 5.15), (8.7, 3.7)], into="error")
    label("x_m", (7.6, 5.22), va="bottom")
    # e: error -> law
    wire("e", [(8.7, 2.5), (8.7, 0.85), (7.8, 0.85)], into="adaptive_law")
    label("e", (8.8, 1.7), va="center")
    # theta_hat: law -> controller
    wire("theta_hat", [(3.6, 0.55), (2.4, 0.55), (2.4, 2.55)], into="controller")
    label("theta_hat", (2.3, 1.55), ha="right", va="center")
    wiring.sources.update({"r": "input", "u": "controller", "x": "plant", "x_m": "reference_model", "e": "error",
                           "theta_hat": "adaptive_law"})
    ax.text(9.95, 0.05, "ct.interconnect joins each input to the output of the same name",
            ha="right", va="bottom", fontsize=10, color="0.35")
    return wiring

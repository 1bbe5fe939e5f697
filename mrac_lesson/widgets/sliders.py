"""A light slider widget around one matplotlib figure (``10_admissible_set``, ``11_persistent_excitation``).

:class:`FigureSliders` redraws one figure whenever a control moves and shows it as a PNG image, so a notebook
read without a kernel (the reading copy) still shows the last drawing. The figure is drawn under the
projector style (:data:`~mrac_lesson.widgets.plotting.PROJECTOR_STYLE`) at 100 dpi, so its text has the
same size on screen as every other figure of the suite, whatever style the notebook set. The figure never
touches pyplot.

The sweeps' grid browser (:func:`mrac_lesson.topics.sweeps.grid_viewer`) and the excitation sliders
(:func:`mrac_lesson.topics.excitation.excitation_sliders`) are built on it.
"""

from __future__ import annotations

import base64
import io

from ..core.errors import MRACInputError

__all__ = ["FigureSliders"]


class FigureSliders:
    """Sliders that redraw one matplotlib figure, rendered to PNG.

    ``draw(fig, **values)`` is called with a cleared figure and the controls' values at every change.

    Parameters
    ----------
    draw : callable
        ``draw(fig, **values)``; may return a line of plain text, shown under the figure as :attr:`status_line`.
    controls : dict
        ``{keyword: ipywidgets control}``.
    figsize : (float, float)
        Inches; at the default 100 dpi, 9.5 inches are 950 pixels, about a notebook's width.
    dpi : int
        Pixels per inch of the PNG (100 keeps the style's 12-14 pt text at 12-14 pt on screen).
    layout : str or None
        The figure's layout engine.
    """

    def __init__(self, draw, controls: dict, *, figsize=(9.5, 3.6), dpi: int = 100,
                 layout: str | None = "constrained"):
        import ipywidgets as widgets
        import matplotlib
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from .plotting import PROJECTOR_STYLE

        if not callable(draw):
            raise MRACInputError("draw", "must be a function draw(fig, **values)")
        if not isinstance(controls, dict):
            raise MRACInputError("controls", "must be a dict {keyword: ipywidgets control}")
        self._draw = draw
        self._style = matplotlib.rc_context
        self._rc = PROJECTOR_STYLE
        self.controls = dict(controls)
        with matplotlib.rc_context(PROJECTOR_STYLE):
            self.figure = Figure(figsize=figsize, dpi=dpi, layout=layout)
        FigureCanvasAgg(self.figure)
        self.image = widgets.Image(format="png")
        self.status = widgets.Label()
        self.status_line = ""
        for control in self.controls.values():
            control.observe(self._on_change, names="value")
        self.widget = widgets.VBox([widgets.HBox(list(self.controls.values())), self.image, self.status])
        self.update()

    def values(self) -> dict:
        """The controls' current values."""
        return {name: control.value for name, control in self.controls.items()}

    def _on_change(self, _change):
        self.update()

    def update(self):
        """Redraw with the controls' current values (under the projector style)."""
        with self._style(self._rc):
            self.figure.clear()
            line = self._draw(self.figure, **self.values())
            buffer = io.BytesIO()
            self.figure.savefig(buffer, format="png", dpi=self.figure.dpi)
        self.status_line = "" if line is None else str(line)
        self.status.value = self.status_line
        self.image.value = buffer.getvalue()

    def _repr_mimebundle_(self, **kwargs):
        """The live widget, plus the PNG and the status line for viewers without a kernel."""
        bundle = self.widget._repr_mimebundle_(**kwargs)
        data = bundle[0] if isinstance(bundle, tuple) else bundle
        png = base64.b64encode(bytes(self.image.value)).decode("ascii")
        data = dict(data, **{"image/png": png, "text/plain": self.status_line or "FigureSliders"})
        return (data, bundle[1]) if isinstance(bundle, tuple) else data

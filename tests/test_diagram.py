"""The block diagram of the loop (mrac_lesson/widgets/diagram.py): every named block and signal is drawn on the caller's
axes, the law shows the sign it is given, and the package never touches pyplot."""

import subprocess
import sys

import pytest
from matplotlib.figure import Figure
from matplotlib.patches import Patch

import mrac_lesson as ml
from mrac_lesson.widgets.diagram import BLOCKS, SIGNALS, draw_block_diagram


def fresh_axes():
    return Figure(figsize=(10, 5.6)).add_subplot()


def test_every_named_block_and_signal_is_drawn_on_the_callers_axes():
    ax = fresh_axes()
    diagram = draw_block_diagram(ax)
    assert set(diagram.blocks) == set(BLOCKS) and set(diagram.block_text) == set(BLOCKS)
    assert set(diagram.signals) == set(SIGNALS) and set(diagram.signal_labels) == set(SIGNALS)
    for name, patch in diagram.blocks.items():
        assert isinstance(patch, Patch) and patch in ax.patches, name
        assert diagram.block_text[name] in ax.texts, name
    for name, artists in diagram.signals.items():
        assert artists, name
        assert all(a.axes is ax for a in artists), name
        assert diagram.signal_labels[name] in ax.texts, name
    assert ax.get_xlim() == (0.0, 10.0) and ax.get_ylim() == (0.0, 6.0)


def test_both_x_and_r_reach_the_omega_junction_that_feeds_the_law():
    from matplotlib.text import Annotation
    from mrac_lesson.widgets.diagram import OMEGA_JUNCTION

    diagram = draw_block_diagram(fresh_axes())
    ends = {name: [tuple(a.xy) for a in diagram.signals[name] if isinstance(a, Annotation)] for name in ("r", "x")}
    omega = [a for a in diagram.signals["omega"] if isinstance(a, Annotation)]
    assert tuple(omega[0].xyann) == OMEGA_JUNCTION, "the omega wire should start at the junction"
    assert OMEGA_JUNCTION in ends["r"], "an r wire must end at the omega junction (the law needs r for theta_r)"
    assert OMEGA_JUNCTION in ends["x"], "an x wire must end at the omega junction"
    assert abs(omega[0].xy[1] - (0.85 + 1.1 / 2)) < 1e-9, "the omega arrow should end on the law's top edge"


def test_the_blocks_carry_the_loops_equations():
    texts = {name: t.get_text() for name, t in draw_block_diagram(fresh_axes()).block_text.items()}
    assert "A_p x + b_p b_0 u" in texts["plant"]
    assert "A_m x_m + b_m b_0 r" in texts["reference model"]
    assert r"u = \hat\theta^T\omega" in texts["controller"]
    assert "e^T P b_0" in texts["filtered error"]
    assert r"-s_b\,\Gamma\,\omega\,\sigma_e" in texts["adaptive law"]
    assert [name for name, text in texts.items() if "b_p" in text] == ["plant"]     # the controller never sees b_p
    labels = {name: t.get_text() for name, t in draw_block_diagram(fresh_axes()).signal_labels.items()}
    assert labels["theta_hat"] == r"$\hat\theta$" and labels["sigma_e"] == r"$\sigma_e$" and labels["x_m"] == "$x_m$"
    assert "[x;" in labels["omega"]


@pytest.mark.parametrize("sign_b, written, title", [(1, r"-\Gamma", "s_b = +1"), (-1.0, r"+\Gamma", "s_b = -1")])
def test_the_law_shows_the_sign_it_is_given(sign_b, written, title):
    diagram = draw_block_diagram(fresh_axes(), sign_b=sign_b)
    law = diagram.block_text["adaptive law"].get_text()
    assert written in law and title in law and "s_b\\," not in law
    assert diagram.sign_b == float(sign_b)
    assert draw_block_diagram(fresh_axes()).sign_b is None


@pytest.mark.parametrize("bad", [0, 2, "left", [1, -1], float("nan")])
def test_a_sign_that_is_not_plus_or_minus_one_is_refused_by_name(bad):
    with pytest.raises(ml.MRACInputError) as info:
        draw_block_diagram(fresh_axes(), sign_b=bad)
    assert info.value.parameter == "sign_b"


def test_the_diagram_renders_without_pyplot():
    code = ("import sys, io\n"
            "import matplotlib\nmatplotlib.use('Agg')\n"
            "from matplotlib.figure import Figure\n"
            "from mrac_lesson.widgets.diagram import draw_block_diagram\n"
            "fig = Figure(figsize=(10, 5.6)); draw_block_diagram(fig.add_subplot(), sign_b=-1)\n"
            "fig.savefig(io.BytesIO(), format='png')\n"
            "assert 'matplotlib.pyplot' not in sys.modules, 'the package imported pyplot'\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)

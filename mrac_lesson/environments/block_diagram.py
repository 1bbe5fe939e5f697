"""The closed loop wired from blocks with python-control (the block-diagram environment of ``09_five_environments``).

The lesson builds its loop a second time as a Simulink model: state-space
blocks for the plant and the reference model, a summing junction for the
tracking error, and the adaptive law written out of gains, products and an
integrator. This module does the same with python-control (``import control as
ct``), block by block, connecting the blocks *by the names of the signals*
in the lesson's diagram (``03_adaptive_law_and_proof``):

==================  ==========================================  ===========================  ================
block               python-control object                       inputs                       outputs
==================  ==========================================  ===========================  ================
``plant``           ``ct.ss(A_p, b_p b0, I, 0)``                ``u``                        ``x``
``reference_model`` ``ct.ss(A_m, b_m b0, I, 0)``                ``r``                        ``x_m``
``error``           ``ct.summing_junction(x, -x_m)``            ``x``, ``x_m``               ``e``
``adaptive_law``    ``ct.nlsys``, state ``theta_hat``           ``r``, ``x``, ``e``          ``theta_hat``
``controller``      ``ct.nlsys``, static                        ``r``, ``x``, ``theta_hat``  ``u``
==================  ==========================================  ===========================  ================

A vector signal ``x`` of order ``n`` is the ``n`` channels ``x[0] .. x[n-1]``.
The adaptive law integrates ``theta_hat_dot = -s_b Gamma omega sigma_e`` with
``omega = [x; r]`` and ``sigma_e = e^T P b0``; the controller outputs
``u = theta_hat^T omega``. :func:`loop_system` connects the five blocks with
``ct.interconnect`` (external input ``r``; outputs ``x, x_m, e, u,
theta_hat``); :func:`simulate_block_diagram` runs it with
``ct.input_output_response``. The state of the interconnected system is
``[x, x_m, theta_hat]``, the package's ``z``, so runs compare sample by sample.

``mrac_lesson.diagram.draw_block_wiring`` draws this wiring.

python-control is imported by this module only: ``import mrac_lesson`` does not
import it (use ``from mrac_lesson import block_diagram``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import control as ct
import numpy as np

from ..core.closed_loop import ClosedLoop
from ..core.errors import MRACInputError
from ..core.references import sample_reference
from ..core.spec import LoopSpec, require_lesson_loop, spec_from

__all__ = ["BLOCKS", "SIGNALS", "METHOD", "RTOL", "ATOL", "names", "loop_blocks", "loop_system",
           "simulate_block_diagram", "BlockDiagramRun", "lyapunov_P"]

#: The blocks, in the order their states appear in the interconnected system.
BLOCKS = ("plant", "reference_model", "adaptive_law", "controller", "error")
#: The signals that connect them (the names of the lesson's diagram).
SIGNALS = ("r", "u", "x", "x_m", "e", "theta_hat")
#: The integrator used by :func:`simulate_block_diagram`: scipy's 8th-order Dormand-Prince pair, which is not
#: the RK45 of ``ml.simulate(solver="rk45")``, at tolerances tighter than the lesson's ode45 ones.
METHOD = "DOP853"
RTOL = 1e-10
ATOL = 1e-12


def names(signal: str, size: int) -> list:
    """The channels of a vector signal: ``names('x', 2) == ['x[0]', 'x[1]']``."""
    return [f"{signal}[{i}]" for i in range(size)]


def lyapunov_P(A_m, Q) -> np.ndarray:
    """``P`` of ``A_m^T P + P A_m = -Q`` by python-control: ``ct.lyap(A, Q)`` solves ``A X + X A^T + Q = 0``.

    So the first argument is ``A_m^T`` and ``Q`` is passed as it is (scipy's
    ``solve_continuous_lyapunov(a, q)`` solves ``a X + X a^T = q`` instead: it
    takes ``A_m^T`` and ``-Q``). ``ct.lyap(A_m, Q)`` would solve the transposed
    equation, whose solution is a different matrix.
    """
    P = ct.lyap(np.asarray(A_m, dtype=float).T, np.asarray(Q, dtype=float))
    return 0.5 * (P + P.T)


def _loop_of(spec) -> ClosedLoop:
    """The loop of ``spec``; the blocks wire the lesson's loop only, so a spec with an option on is refused."""
    if isinstance(spec, ClosedLoop):
        loop = spec
    elif spec is None or isinstance(spec, LoopSpec):
        loop = ClosedLoop(spec_from(spec, {}))
    else:
        raise MRACInputError("spec", f"must be a LoopSpec or a ClosedLoop, got {type(spec).__name__}")
    require_lesson_loop(loop.spec, "the block diagram (python-control)")
    return loop


@dataclass(frozen=True)
class LoopBlocks:
    """The five blocks of :func:`loop_blocks`, by name (see :data:`BLOCKS`)."""

    plant: object
    reference_model: object
    adaptive_law: object
    controller: object
    error: object

    def as_list(self) -> list:
        return [getattr(self, name) for name in BLOCKS]


def loop_blocks(spec=None, error_inputs=("x", "-x_m")) -> LoopBlocks:
    """The blocks of the loop of ``spec``, each a python-control system with named signals.

    The plant's gain ``b_p`` is in the plant block only; the adaptive law
    reads the implemented sign ``s_b``, ``Gamma`` and ``P b0`` (``P`` from
    :func:`lyapunov_P`, python-control's own Lyapunov solver).

    Parameters
    ----------
    spec : LoopSpec or ClosedLoop, optional
        Default: the lesson's example. A spec that switches on an option (``spec.OPTIONS``) is refused.
    error_inputs : pair of str
        The summing junction's inputs, ``('x', '-x_m')`` for ``e = x - x_m``.
        Another pair (``('x_m', '-x')``) wires a wrong loop, for the exercise
        of ``09_five_environments``.
    """
    loop = _loop_of(spec)
    n = loop.order
    m = n + 1
    A_p, b_p = loop.plant.A_p, loop.plant.b_p
    A_m, b_m = loop.model.A_m, loop.model.b_m
    b0 = np.zeros((n, 1))
    b0[-1, 0] = 1.0
    Pb0 = lyapunov_P(A_m, loop.Q) @ b0[:, 0]
    Gamma = np.array(loop.Gamma, dtype=float)
    sign_b = float(loop.sign_b)
    x, x_m, e, theta_hat = names("x", n), names("x_m", n), names("e", n), names("theta_hat", m)
    regressor = np.r_[1:m, 0]          # [r, x[0..n-1]] -> omega = [x; r]

    plant = ct.ss(A_p, b_p * b0, np.eye(n), np.zeros((n, 1)), inputs="u", outputs=x, states=x, name="plant")
    model = ct.ss(A_m, b_m * b0, np.eye(n), np.zeros((n, 1)), inputs="r", outputs=x_m, states=x_m,
                  name="reference_model")
    if len(error_inputs) != 2 or not all(isinstance(s, str) for s in error_inputs):
        raise MRACInputError("error_inputs", f"must be two signal names such as ('x', '-x_m'), got {error_inputs!r}")
    error = ct.summing_junction(inputs=list(error_inputs), output="e", dimension=n, name="error")

    def law_rhs(t, state, inputs, params):
        # inputs = [r, x[0..n-1], e[0..n-1]]:  theta_hat_dot = -s_b Gamma omega sigma_e
        omega = inputs[regressor]
        sigma_e = inputs[m:] @ Pb0
        return -sign_b * (Gamma @ omega) * sigma_e

    def law_output(t, state, inputs, params):
        return state

    def control_output(t, state, inputs, params):
        # inputs = [r, x[0..n-1], theta_hat[0..n]]:  u = theta_hat^T omega
        omega = inputs[regressor]
        return np.array([inputs[m:] @ omega])

    law = ct.nlsys(law_rhs, law_output, inputs=["r"] + x + e, outputs=theta_hat, states=theta_hat,
                   name="adaptive_law")
    controller = ct.nlsys(None, control_output, inputs=["r"] + x + theta_hat, outputs="u", name="controller")
    return LoopBlocks(plant, model, law, controller, error)


def loop_system(spec=None, error_inputs=("x", "-x_m")):
    """The five blocks of :func:`loop_blocks` connected by signal name with ``ct.interconnect``.

    Every input of a block is joined to the output of the same name; the
    external input is ``r`` and the outputs are ``x, x_m, e, u, theta_hat``
    (channel by channel). The state is ``[x, x_m, theta_hat]`` in this order.

    Returns
    -------
    control.InterconnectedSystem
    """
    blocks = loop_blocks(spec, error_inputs)
    n = blocks.plant.nstates
    outputs = names("x", n) + names("x_m", n) + names("e", n) + ["u"] + names("theta_hat", n + 1)
    return ct.interconnect(blocks.as_list(), inputs="r", outputs=outputs, name="mrac_loop")


@dataclass(frozen=True)
class BlockDiagramRun:
    """One run of the wired loop: the state on the spec's grid and the diagram's output signals."""

    t: np.ndarray
    z: np.ndarray              #: states [x, x_m, theta_hat], one row per sample
    signals: dict              #: output signal name -> samples ('x' and 'e' as (N, n) arrays, 'u' as (N,))
    success: bool
    message: str
    seconds: float
    method: str = METHOD
    rtol: float = RTOL
    atol: float = ATOL

    @property
    def e(self) -> np.ndarray:
        return self.signals["e"]


def simulate_block_diagram(spec=None, method=METHOD, rtol=RTOL, atol=ATOL, error_inputs=("x", "-x_m"),
                           **changes) -> BlockDiagramRun:
    """Simulate the wired loop with ``ct.input_output_response`` on the spec's time grid.

    The command ``r`` is sampled on the grid and given as the system's input
    (python-control interpolates it linearly between samples, which is exact
    for the step). The integrator is scipy's ``solve_ivp`` with ``method``,
    ``rtol``, ``atol`` (default :data:`METHOD` at :data:`RTOL`,
    :data:`ATOL`); its dense output gives the samples.

    Parameters
    ----------
    spec : LoopSpec, optional
        Default: the lesson's example; ``**changes`` are LoopSpec settings.
    """
    spec = spec_from(spec, changes)
    loop = _loop_of(spec)
    n = spec.order
    start = time.perf_counter()
    system = loop_system(loop, error_inputs)
    t = spec.time_grid()
    r = sample_reference(spec.command(), t)
    with np.errstate(all="ignore"):
        response = ct.input_output_response(system, t, r, spec.initial_state(), solve_ivp_method=method,
                                            solve_ivp_kwargs=dict(rtol=rtol, atol=atol), ignore_errors=True)
    seconds = time.perf_counter() - start
    z = np.asarray(response.states, dtype=float).T
    y = np.asarray(response.outputs, dtype=float).T
    labels = list(system.output_labels)

    def block(name, size):
        i = labels.index(names(name, size)[0])
        return y[:, i:i + size]
    signals = {"x": block("x", n), "x_m": block("x_m", n), "e": block("e", n), "u": y[:, labels.index("u")],
               "theta_hat": block("theta_hat", n + 1), "r": r}
    success = bool(response.success) and z.shape[0] == t.size and bool(np.all(np.isfinite(z)))
    if success:
        message = f"reached t_final = {spec.t_final:g} s"
    else:
        message = response.message or f"stopped at t = {response.time[-1]:.3f} s (the state is not finite)"
    return BlockDiagramRun(response.time, z, signals, success, message, seconds, method, rtol, atol)

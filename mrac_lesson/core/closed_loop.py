"""The adaptive controller and the closed loop it forms with a plant (``02_canonical_mrac_model``, ``03``).

:class:`AdaptiveController` holds what the controller knows: the implemented
sign ``sign_b``, the adaptation gain ``Gamma`` and the Lyapunov weight ``Q``.
:class:`ClosedLoop` joins it to a plant and a reference model, all read from
one :class:`~mrac_lesson.spec.LoopSpec`, solves the design equations once and
packs the parameters of :func:`~mrac_lesson.dynamics.closed_loop_rhs`: the
design's fields and the spec's options (``LoopSpec.kernel_options()``), by keyword.
With the Nussbaum law (``13_unknown_sign``) the controller implements no sign:
``sign_b`` is kept but not read, and there is no sign mismatch.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from .design import lyapunov_matrix, matching_parameters
from .dynamics import LoopParams, order_tag
from .spec import LoopSpec, spec_from
from .systems import CanonicalPlant, ReferenceModel, input_vector
from .values import ArrayValue

__all__ = ["AdaptiveController", "ClosedLoop"]


@dataclass(frozen=True, eq=False)
class AdaptiveController(ArrayValue):
    """Sign-corrected MRAC law ``theta_hat_dot = -s_b Gamma omega e^T P b0`` (``03_adaptive_law_and_proof``).

    Attributes
    ----------
    sign_b : {+1.0, -1.0}
        The implemented sign ``s_b``. The theorem needs ``s_b = sgn(b_p)``;
        the opposite value is the experiment of ``04_wrong_sign``.
    Gamma : (n + 1, n + 1) ndarray
        Adaptation gain, symmetric positive definite.
    Q : (n, n) ndarray
        Weight of the Lyapunov equation.
    """

    sign_b: float
    Gamma: np.ndarray
    Q: np.ndarray


@dataclass(frozen=True)
class ClosedLoop:
    """Plant, reference model and adaptive controller of one :class:`~mrac_lesson.spec.LoopSpec`, design solved.

    Two loops are equal when their specs are; a loop is hashable.

    Attributes
    ----------
    spec : LoopSpec
    plant : CanonicalPlant
    model : ReferenceModel
    controller : AdaptiveController
    theta_star : ndarray
        Matching parameters ``[theta_x*; theta_r*]`` (``02_canonical_mrac_model``).
    P : ndarray
        Solution of ``A_m^T P + P A_m = -Q`` (``03_adaptive_law_and_proof``).
    Pb0 : ndarray
        ``P b0``, so that ``sigma_e = e^T P b0``.
    params : LoopParams
        The parameters of :func:`~mrac_lesson.dynamics.closed_loop_rhs`.
    """

    spec: LoopSpec
    plant: CanonicalPlant = field(init=False, repr=False, compare=False)
    model: ReferenceModel = field(init=False, repr=False, compare=False)
    controller: AdaptiveController = field(init=False, repr=False, compare=False)
    P: np.ndarray = field(init=False, repr=False, compare=False)
    Pb0: np.ndarray = field(init=False, repr=False, compare=False)
    theta_star: np.ndarray = field(init=False, repr=False, compare=False)
    params: LoopParams = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        spec = spec_from(self.spec)
        object.__setattr__(self, "spec", spec)
        *design, fields = _design(*(getattr(spec, name) for name in DESIGN_SETTINGS))
        for name, value in zip(("plant", "model", "controller", "P", "Pb0", "theta_star"), design):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "params", LoopParams(**fields, **spec.kernel_options(),
                                                      order_tag=order_tag(spec.order)))

    @classmethod
    def from_spec(cls, spec: LoopSpec | None = None, **changes) -> "ClosedLoop":
        """The loop of ``spec`` (default the lesson's example) with ``changes`` applied: ``from_spec(b_p=3)``."""
        return cls(spec_from(spec, changes))

    @property
    def order(self) -> int:
        """Plant order ``n``; the augmented state has ``3n + 1`` entries (``spec.state_size``)."""
        return self.spec.order

    @property
    def sign_b(self) -> float:
        """The implemented sign ``s_b`` (the plant's true sign is ``plant.sgn_b_p``)."""
        return self.controller.sign_b

    @property
    def Gamma(self) -> np.ndarray:
        return self.controller.Gamma

    @property
    def Q(self) -> np.ndarray:
        return self.controller.Q

    @property
    def sign_mismatch(self) -> bool:
        """True when the implemented sign contradicts ``sgn(b_p)`` (``04_wrong_sign``); never with the Nussbaum law."""
        return self.spec.nussbaum is None and self.controller.sign_b != self.plant.sgn_b_p

    @property
    def theta_target(self) -> np.ndarray:
        """What the estimate's error is measured from: ``theta*`` for the lesson's law, ``b_p theta*`` for the
        Nussbaum law (whose ``theta_hat`` learns ``b_p`` times the matching parameters, ``13_unknown_sign``)."""
        return self.theta_star if self.spec.nussbaum is None else self.plant.b_p * self.theta_star

    def initial_state(self) -> np.ndarray:
        """Augmented initial state ``z(0) = [x(0), x_m(0), theta_hat(0)]`` of the spec."""
        return self.spec.initial_state()


#: The settings the design of a loop depends on (the options do not change it).
DESIGN_SETTINGS = ("a_p", "b_p", "a_m", "b_m", "sign_b", "Gamma", "Q")


@functools.lru_cache(maxsize=256)
def _design(a_p, b_p, a_m, b_m, sign_b, Gamma, Q):
    """Plant, model, controller, ``P``, ``P b0``, ``theta*`` and the design's fields of the kernel parameters.

    Solved once per distinct loop and kept (the objects are immutable): an explorer that returns to a
    setting, or a caller that reruns a loop, does not solve the design again.
    """
    n = len(a_p)
    spec = LoopSpec(a_p=a_p, b_p=b_p, a_m=a_m, b_m=b_m, sign_b=sign_b, Gamma=Gamma, Q=Q, x0=None)
    plant = CanonicalPlant(a_p, b_p)
    model = ReferenceModel(a_m, b_m)
    controller = AdaptiveController(sign_b, _frozen(spec.Gamma_matrix), _frozen(spec.Q_matrix))
    P = _frozen(lyapunov_matrix(model.A_m, controller.Q))
    Pb0 = _frozen(P @ input_vector(n))
    theta_star = _frozen(matching_parameters(plant.A_p, plant.b_p, model.A_m, model.b_m))
    fields = dict(A_p=_frozen(plant.A_p), b_p=plant.b_p, A_m=_frozen(model.A_m), b_m=model.b_m, Pb0=Pb0,
                  Gamma=controller.Gamma, sign_b=controller.sign_b)  # dynamics.DESIGN_FIELDS
    return plant, model, controller, P, Pb0, theta_star, fields


def _frozen(arr) -> np.ndarray:
    """A C-contiguous float64 copy that cannot be written (a loop's matrices never change)."""
    out = np.array(arr, dtype=float, order="C")
    out.setflags(write=False)
    return out

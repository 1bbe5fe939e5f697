"""The adaptive controller and the closed loop it forms with a plant (lesson sections 3-6).

:class:`AdaptiveController` holds what the controller knows: the implemented
sign ``sign_b`` (``s_hat`` of section 6), the adaptation gain ``Gamma`` and the
Lyapunov weight ``Q``. :class:`ClosedLoop` joins it to a plant and a reference
model, solves the design equations once and packs the parameters for
:func:`~mrac_lesson.dynamics.closed_loop_rhs`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .design import lyapunov_matrix, matching_parameters
from .errors import MRACInputError
from .systems import CanonicalPlant, ReferenceModel, input_vector
from .validation import as_finite_vector, as_sign, as_spd_matrix

__all__ = ["AdaptiveController", "ClosedLoop", "default_gamma", "default_x0"]


def default_gamma(n: int) -> np.ndarray:
    """The lesson's ``Gamma = diag(8, 8, 5)``, extended to order ``n`` as ``diag(8, ..., 8, 5)``."""
    return np.append(np.full(n, 8.0), 5.0)


def default_x0(n: int) -> np.ndarray:
    """The lesson's ``x(0) = (0.7, -0.4)``, padded with zeros (or cut) to order ``n``."""
    x0 = np.zeros(n)
    x0[: min(n, 2)] = (0.7, -0.4)[: min(n, 2)]
    return x0


@dataclass(frozen=True)
class AdaptiveController:
    """Sign-corrected MRAC law ``theta_hat_dot = -s_hat Gamma omega e^T P b0`` (section 4).

    Parameters
    ----------
    sign_b : {+1, -1}
        The implemented sign ``s_hat``. The lesson's theorem needs
        ``s_hat = sgn(b_p)``; the opposite value is allowed for the
        wrong-sign experiment of section 6.
    Gamma : (n + 1,) or (n + 1, n + 1) array_like
        Adaptation gain, symmetric positive definite (a vector means a diagonal).
    Q : (n, n) array_like or None
        Weight of the Lyapunov equation; ``None`` is the identity.
    """

    sign_b: float = 1.0
    Gamma: np.ndarray = None
    Q: np.ndarray = None

    def __post_init__(self):
        object.__setattr__(self, "sign_b", as_sign(self.sign_b, "sign"))


@dataclass(frozen=True)
class ClosedLoop:
    """Plant, reference model and adaptive controller, with the design solved.

    Attributes
    ----------
    theta_star : ndarray
        Matching parameters ``[theta_x*; theta_r*]`` (section 3).
    P : ndarray
        Solution of ``A_m^T P + P A_m = -Q`` (section 4).
    Pb0 : ndarray
        ``P b0``, so that ``sigma_e = e^T P b0``.
    params : tuple
        ``(A_p, b_p, A_m, b_m, Pb0, Gamma, sign_b)`` for the compiled right-hand side.
    """

    plant: CanonicalPlant
    model: ReferenceModel
    controller: AdaptiveController = field(default_factory=AdaptiveController)
    Gamma: np.ndarray = field(init=False, repr=False)
    Q: np.ndarray = field(init=False, repr=False)
    P: np.ndarray = field(init=False, repr=False)
    Pb0: np.ndarray = field(init=False, repr=False)
    theta_star: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        n = self.plant.order
        if self.model.order != n:
            raise MRACInputError(
                "model_a", f"the model has order {self.model.order} but the plant has order {n}: they must match"
            )
        gamma = default_gamma(n) if self.controller.Gamma is None else self.controller.Gamma
        object.__setattr__(self, "Gamma", as_spd_matrix(gamma, "gamma", n + 1))
        Q = np.eye(n) if self.controller.Q is None else as_spd_matrix(self.controller.Q, "Q", n)
        object.__setattr__(self, "Q", Q)
        P = lyapunov_matrix(self.model.A_m, Q)
        object.__setattr__(self, "P", P)
        object.__setattr__(self, "Pb0", np.ascontiguousarray(P @ input_vector(n)))
        object.__setattr__(
            self, "theta_star", matching_parameters(self.plant.A_p, self.plant.b_p, self.model.A_m, self.model.b_m)
        )

    @classmethod
    def from_coefficients(cls, plant_a=(1.0, 1.2), bp=2.0, model_a=(4.0, 4.0), bm=4.0, sign=1.0, gamma=None, Q=None):
        """Build the loop from the flat parameters of :func:`mrac_lesson.simulate`."""
        return cls(CanonicalPlant(plant_a, bp), ReferenceModel(model_a, bm), AdaptiveController(sign, gamma, Q))

    @property
    def order(self) -> int:
        """Plant order ``n``; the augmented state has ``3n + 1`` entries."""
        return self.plant.order

    @property
    def sign_b(self) -> float:
        """The implemented sign ``s_hat``."""
        return self.controller.sign_b

    @property
    def sign_mismatch(self) -> bool:
        """True when the implemented sign contradicts ``sgn(b_p)`` (section 6)."""
        return self.controller.sign_b != self.plant.sign_b

    @property
    def params(self) -> tuple:
        """Parameters of :func:`~mrac_lesson.dynamics.closed_loop_rhs`."""
        return (
            np.ascontiguousarray(self.plant.A_p),
            float(self.plant.b_p),
            np.ascontiguousarray(self.model.A_m),
            float(self.model.b_m),
            self.Pb0,
            np.ascontiguousarray(self.Gamma),
            float(self.controller.sign_b),
        )

    def initial_state(self, x0=None, xm0=None, theta0=None) -> np.ndarray:
        """Augmented initial state ``z(0) = [x(0), x_m(0), theta_hat(0)]`` (lesson section 7 defaults)."""
        n = self.order
        x0 = default_x0(n) if x0 is None else as_finite_vector(x0, "x0", n)
        xm0 = np.zeros(n) if xm0 is None else as_finite_vector(xm0, "xm0", n)
        theta0 = np.zeros(n + 1) if theta0 is None else as_finite_vector(theta0, "theta0", n + 1)
        return np.concatenate([x0, xm0, theta0])

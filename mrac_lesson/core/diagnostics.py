"""Lyapunov diagnostics along a simulated trajectory (``03_adaptive_law_and_proof``, ``04_wrong_sign``).

For a trajectory ``z(t)`` of the closed loop :func:`compute_diagnostics` returns

* ``V = 1/2 e^T P e + 1/2 |b_p| theta_tilde^T Gamma^-1 theta_tilde``,
* ``V_dot`` by the chain rule, ``grad V(z) . z_dot`` with ``z_dot`` from
  :func:`~mrac_lesson.dynamics.closed_loop_rhs`, i.e. from the equations
  actually integrated and not from the cancelled formula,
* the dissipation term ``-1/2 e^T Q e`` and the mixed term
  ``(b_p - |b_p| s_b) sigma_e theta_tilde^T omega``, so that
  ``V_dot = dissipation + mixed`` can be checked: the mixed term's coefficient
  is zero for the right sign and ``2 b_p`` for the wrong one;
* with a violation of ``12_beyond_the_theorem`` switched on (disturbance,
  saturation, actuator lag), the input the plant receives ``u_p`` and the one
  extra term ``b_p sigma_e (u_p - u)``: ``V_dot = dissipation + mixed + extra``;
* with sigma-modification (``sigma_mod``), the term the leakage adds,
  ``leakage_term = -sigma_mod |b_p| theta_tilde^T theta_hat``;
* with measurement noise (``noise``), the terms of the noise-free law at the same state and
  ``noise_term = grad V . (z_dot - z_dot without the noise)``, the rest;
* with the Nussbaum law of ``13_unknown_sign`` (``nussbaum``), ``V = 1/2 e^T P e + 1/2 theta_tilde^T
  Gamma^-1 theta_tilde`` with ``theta_tilde = theta_hat - b_p theta*`` (no ``|b_p|``, no mixed term) and
  ``nussbaum_term = (b_p N(kappa) - 1) kappa_dot / gamma``; in its regulation form ``V = x^2/2``,
  ``sigma_e = x`` and ``nussbaum_term = (-a_1 + b_p N(kappa)) kappa_dot / gamma``.

Along any run ``V_dot`` is the sum of the terms ``Diagnostics.V_dot_terms``
(:data:`~mrac_lesson.dynamics.V_DOT_TERMS`: ``dissipation + mixed_term +
extra_term + leakage_term + noise_term + nussbaum_term``). The signals and their names are those of
:data:`~mrac_lesson.dynamics.DiagnosticBuffers`: a term added there is
computed, checked for overflow and exposed here and on every result with no
other change.

The simulator knows ``b_p``; the controller never reads ``|b_p|``.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from .dynamics import V_DOT_TERMS, DiagnosticBuffers, announce_compile, lyapunov_terms_along
from .errors import MRACWarning
from .values import ArrayValue, read_only

__all__ = ["Diagnostics", "compute_diagnostics", "SIGNALS"]


#: The signals of the proof, by name (those of :data:`~mrac_lesson.dynamics.DiagnosticBuffers`).
SIGNALS = DiagnosticBuffers._fields


def _V_dot_terms(self) -> dict:
    """The terms whose sum is ``V_dot``, by name (:data:`~mrac_lesson.dynamics.V_DOT_TERMS`)."""
    return {name: getattr(self, name) for name in V_DOT_TERMS}


Diagnostics = dataclasses.make_dataclass(
    "Diagnostics", [(name, np.ndarray) for name in SIGNALS], bases=(ArrayValue,), frozen=True, eq=False,
    namespace={"__doc__": "Signals of the proof along a trajectory, one entry (or row) per sample: the fields "
                          "are the buffers of ``dynamics.DiagnosticBuffers``.",
               "V_dot_terms": property(_V_dot_terms, doc=_V_dot_terms.__doc__)})
Diagnostics.__module__ = __name__  # pickled and shown as mrac_lesson.core.diagnostics.Diagnostics


def compute_diagnostics(z, r, loop, d=None) -> Diagnostics:
    """Evaluate the proof's signals along ``z`` (samples by rows) with commands ``r``.

    ``V_dot`` is ``grad V . z_dot`` with ``dV/dx = P e``, ``dV/dx_m = -P e`` and
    ``dV/dtheta_hat = |b_p| Gamma^-1 theta_tilde``, where ``z_dot`` comes from
    :func:`~mrac_lesson.dynamics.closed_loop_rhs`. Signals that overflow
    float64 (a state near the overflow range) are reported with one
    :class:`~mrac_lesson.errors.MRACWarning` and are ``nan``, never ``inf``
    passed off as a number.

    Parameters
    ----------
    z : (N, 3n + 1) ndarray (3n + 2 with an actuator lag)
        Trajectory of the augmented state.
    r : (N,) ndarray
        Reference at the sample times.
    d : (N,) ndarray, optional
        The loop's signal at the sample times: the input disturbance, or the measurement noise when the
        spec's ``noise`` is on (default: none).
    loop : ClosedLoop
        The loop that produced ``z`` (gives ``P``, ``Q``, ``Gamma``, ``theta*``, ``b_p``).
    """
    z = np.ascontiguousarray(z, dtype=float)
    r = np.ascontiguousarray(r, dtype=float)
    N, n = z.shape[0], loop.order
    d = np.zeros(N) if d is None else np.ascontiguousarray(d, dtype=float)
    rows = {"z_dot": z.shape[1:], "theta_tilde": (n + 1,)}  # the others: one number per sample
    out = DiagnosticBuffers(**{name: np.empty((N,) + rows.get(name, ())) for name in SIGNALS})
    done = announce_compile(lyapunov_terms_along, "the Lyapunov diagnostics")
    with np.errstate(all="ignore"):
        b_p, nussbaum = loop.plant.b_p, loop.spec.nussbaum is not None
        weight = 1.0 if nussbaum else abs(b_p)                               # V's weight of theta_tilde
        coeff = 0.0 if nussbaum else b_p - abs(b_p) * loop.sign_b             # the mixed term's coefficient
        lyapunov_terms_along(z, r, d, loop.params, loop.P, loop.Q, np.linalg.inv(loop.Gamma),
                             np.ascontiguousarray(loop.theta_target), weight, coeff, out)
    done()
    finite_state = np.all(np.isfinite(z), axis=1)
    overflow = False
    for name in SIGNALS:
        if name in rows:
            continue  # z_dot and theta_tilde: finite where the state is
        values = getattr(out, name)
        bad = finite_state & ~np.isfinite(values)
        if bad.any():
            values[bad] = np.nan
            overflow = True
    if overflow:
        warnings.warn("the Lyapunov diagnostics overflow float64 at some samples; they are nan there "
                      "(the state is finite: the magnitudes are beyond what V can represent)", MRACWarning,
                      stacklevel=3)
    return Diagnostics(**{name: read_only(getattr(out, name)) for name in SIGNALS})

"""The loop's settings, once: :class:`LoopSpec` and the lesson's example :data:`LESSON_EXAMPLE`.

Every entry point (:func:`~mrac_lesson.simulate`, :func:`~mrac_lesson.simulate_batch`,
the polarity-flip run, the explorer and its reset button, the command line and
its help) takes its defaults from :data:`LESSON_EXAMPLE` and its keywords from
the fields of :class:`LoopSpec`, and every rule on those settings is checked
here, once, when a spec is made. Vary the example with :meth:`LoopSpec.replace`::

    >>> from mrac_lesson import LESSON_EXAMPLE
    >>> LESSON_EXAMPLE.replace(b_p=0.5).b_p
    0.5

The equations these settings feed are taught in ``02_canonical_mrac_model``
(plant, model, matching) and ``03_adaptive_law_and_proof`` (the law and ``P``); the
Nussbaum law, which replaces the sign ``s_b`` by a gain that searches for it
(setting ``nussbaum``, a :class:`Nussbaum`), in ``13_unknown_sign``.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import inspect
import types
import warnings
from dataclasses import dataclass, field

import numpy as np

from .errors import MRACInputError, MRACWarning
from .design import require_hurwitz
from .references import REFERENCE_KINDS, Reference, Step, as_disturbance, as_reference
from .systems import companion_matrix
from .validation import (as_bound, as_finite_scalar, as_finite_vector, as_gain, as_nonnegative_scalar,
                         as_positive_scalar, as_sign, as_spd_matrix, short_repr)

__all__ = ["LoopSpec", "LESSON_EXAMPLE", "SOLVERS", "DEFAULT_BOUND", "MAX_STEPS", "MAX_TRAJECTORY_BYTES",
           "spec_signature", "with_spec_signature", "spec_from", "check_keywords", "FIELDS", "FIELD_INFO", "OPTIONS",
           "KERNEL_OPTIONS", "require_lesson_loop", "Nussbaum", "NUSSBAUM_FUNCTIONS", "NUSSBAUM_LAWS",
           "SIGN_CHOICES", "sign_settings"]

SOLVERS = ("rk4", "rk45")
#: A run stops when a component of z exceeds this magnitude (or turns non-finite).
DEFAULT_BOUND = 1e10
#: Most steps one fixed-step run may take.
MAX_STEPS = 20_000_000
#: Largest trajectory (the samples and the signals derived from them) a run may allocate.
MAX_TRAJECTORY_BYTES = 2 * 1024 ** 3
#: Fewest samples per period of the fastest named command before the command counts as unresolved.
SAMPLES_PER_PERIOD = 20


def _setting(default, text: str, **cli):
    """A field of :class:`LoopSpec` with its help text (the command line's ``--help``) and, for the command line,
    ``vector=True`` (several numbers), ``choices=`` or ``metavar=``."""
    return field(default=default, metadata=dict(help=text, **cli))


def _option(text: str, check, kind: str, kernel: bool = True, kernel_off=None, kernel_value=float):
    """A field of :class:`LoopSpec` that switches on something beyond the lesson's loop; off (``None``) by default.

    ``check(value, name)`` is its rule: the clean value, or ``None`` for off (it is called on ``None`` too).
    ``kind`` is ``"violation"`` (a hypothesis of the theorem broken on purpose) or ``"law"`` (a modification of
    the adaptive law, or the Nussbaum law that replaces its sign). ``kernel``: the compiled right-hand side
    reads it from ``LoopParams`` under the same name, as ``kernel_value(value)`` when it is on (a float by
    default) and as ``kernel_off`` when it is off (see :meth:`LoopSpec.kernel_options`).
    """
    return field(default=None, metadata=dict(help=text, check=check, kind=kind, kernel=kernel,
                                             kernel_off=kernel_off, kernel_value=kernel_value))


def _positive_or_off(value, name):
    return None if value is None else as_positive_scalar(value, name)


def _nonnegative_or_off(value, name):
    return None if value is None else as_nonnegative_scalar(value, name) or None  # 0 is off


def _disturbance_or_off(value, name):
    if value is None or callable(value):
        return value  # a callable is checked on its samples (as_disturbance)
    return as_finite_scalar(value, name) or None  # 0 is no disturbance


#: The Nussbaum functions ``N(kappa)`` the law can use (``13_unknown_sign``). Only the first is a Nussbaum
#: function: ``kappa cos kappa`` has a running integral that swings both ways but an average that does not,
#: and ``kappa^2`` never changes sign; they are there to show what the proof needs.
NUSSBAUM_FUNCTIONS = ("kappa^2 cos kappa", "kappa cos kappa", "kappa^2")
#: The two forms of the Nussbaum law: ``"tracking"`` (the canonical loop of any order, following the reference
#: model) and ``"regulation"`` (``u = N(kappa) x``, ``kappa_dot = gamma x^2``: a first-order plant, ``r = 0``).
NUSSBAUM_LAWS = ("tracking", "regulation")
_NUSSBAUM_ENTRIES = ("gamma", "kappa0", "law", "function")


def _one_of(value, choices, entry: str) -> str:
    """``value`` if it is one of the names ``choices``, else an ``MRACInputError`` naming ``nussbaum``."""
    if isinstance(value, str) and value in choices:
        return value
    close = difflib.get_close_matches(str(value), choices, 1) if isinstance(value, str) else []
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise MRACInputError("nussbaum", f"its {entry} must be one of {', '.join(map(repr, choices))}, got "
                                     f"{short_repr(value)}{hint}")


@dataclass(frozen=True)
class Nussbaum:
    """The Nussbaum law, the value of the setting ``nussbaum`` (``13_unknown_sign``): the sign ``s_b`` of the
    lesson's law replaced by a gain ``N(kappa)`` that searches for it.

    ``"tracking"`` (any order, any command), with ``v = theta_hat^T omega``::

        u = N(kappa) v,   theta_hat_dot = -Gamma omega sigma_e,   kappa_dot = gamma sigma_e v

    (``V = 1/2 e^T P e + 1/2 theta_tilde^T Gamma^-1 theta_tilde`` with ``theta_tilde = theta_hat - b_p theta*``
    gives ``V_dot = -1/2 e^T Q e + (b_p N(kappa) - 1) kappa_dot / gamma``). ``"regulation"`` (a first-order
    plant ``x_dot = -a_1 x + b_p u`` with ``r = 0``; no estimate)::

        u = N(kappa) x,   kappa_dot = gamma x^2

    (``V = x^2/2`` gives ``V_dot = (-a_1 + b_p N(kappa)) kappa_dot / gamma``). Neither reads ``sign_b``.

    Attributes
    ----------
    gamma : float
        Rate of the search, positive (default 1).
    kappa0 : float
        ``kappa(0)`` (default 0).
    law : {'tracking', 'regulation'}
    function : str
        ``N(kappa)``, one of :data:`NUSSBAUM_FUNCTIONS` (default ``"kappa^2 cos kappa"``).
    """

    gamma: float = 1.0
    kappa0: float = 0.0
    law: str = "tracking"
    function: str = "kappa^2 cos kappa"

    def __post_init__(self):
        for entry, rule in (("gamma", as_positive_scalar), ("kappa0", as_finite_scalar)):
            value = getattr(self, entry)
            if isinstance(value, (bool, np.bool_)):
                raise MRACInputError("nussbaum", f"its {entry} must be a number, not {value}")
            try:
                object.__setattr__(self, entry, rule(value, "nussbaum") + 0.0)
            except MRACInputError as err:
                raise MRACInputError("nussbaum", f"its {entry} {err.problem}") from None
        object.__setattr__(self, "law", _one_of(self.law, NUSSBAUM_LAWS, "law"))
        object.__setattr__(self, "function", _one_of(self.function, NUSSBAUM_FUNCTIONS, "function"))

    def kernel_value(self) -> np.ndarray:
        """What the compiled kernels read: ``[gamma, law (0 tracking, 1 regulation), function (its index)]``."""
        out = np.array([self.gamma, NUSSBAUM_LAWS.index(self.law), NUSSBAUM_FUNCTIONS.index(self.function)])
        out.setflags(write=False)
        return out


def _nussbaum_or_off(value, name):
    """The rule of ``nussbaum``: ``None`` (off), a rate ``gamma > 0``, a dict of :class:`Nussbaum`'s entries, or one."""
    if value is None or isinstance(value, Nussbaum):
        return value
    if isinstance(value, dict):
        for key in value:
            if key not in _NUSSBAUM_ENTRIES:
                close = difflib.get_close_matches(str(key), _NUSSBAUM_ENTRIES, 1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise MRACInputError(name, f"has no entry {short_repr(key)}{hint}; its entries are "
                                           f"{', '.join(_NUSSBAUM_ENTRIES)}")
        return Nussbaum(**value)
    if isinstance(value, (bool, np.bool_)):
        raise MRACInputError(name, f"must be the search rate gamma > 0 (a number) or Nussbaum(...), not {value}; "
                                   "None switches the Nussbaum law off")
    if isinstance(value, str) and value in NUSSBAUM_LAWS + NUSSBAUM_FUNCTIONS:
        entry = "law" if value in NUSSBAUM_LAWS else "function"
        raise MRACInputError(name, f"takes the search rate gamma (a number) or Nussbaum(...): for {value!r} write "
                                   f"Nussbaum({entry}={value!r})")
    try:
        return Nussbaum(gamma=as_positive_scalar(value, name))
    except MRACInputError as err:
        raise MRACInputError(name, f"{err.problem} (the search rate gamma of kappa_dot; None switches the "
                                   "Nussbaum law off)") from None


def _noise_signal(value):
    """The measurement noise ``nu(t)`` as a validated signal (errors name ``noise``), or ``None``."""
    if value is None or isinstance(value, Reference):
        return value
    if callable(value):
        return as_reference(value, 1.0, None, parameter="noise")
    return Reference(Step(as_finite_scalar(value, "noise")), 1.0, True, None, "noise")


def _tuple(arr: np.ndarray):
    return tuple(float(v) for v in arr) if arr.ndim == 1 else tuple(_tuple(row) for row in arr)


@dataclass(frozen=True)
class LoopSpec:
    """Everything that defines one run of the sign-corrected MRAC loop; the default is the lesson's example.

    The last settings are the options (:data:`OPTIONS`), each off (``None``) by default and in the lesson's
    example: violations of the theorem's hypotheses and modifications of the adaptive law, taught in
    ``12_beyond_the_theorem``, and the Nussbaum law of ``13_unknown_sign`` (``nussbaum``), which replaces
    the sign ``s_b`` by a gain that searches for it.

    An unknown keyword is an ``MRACInputError`` naming it, with the closest setting (``LoopSpec(gamma=1)``:
    did you mean ``Gamma``?).

    Parameters
    ----------
    a_p : sequence of float
        Plant coefficients ``(a_1, ..., a_n)``: the last row of ``A_p`` is ``[-a_1, ..., -a_n]``. Example: ``(1, 1.2)``.
    b_p : float
        Plant input gain, nonzero; only the plant uses it, the controller never reads ``|b_p|``. Example: 2.
    a_m, b_m : sequence of float, float
        Reference model ``x_m_dot = A_m x_m + b_m b0 r``; ``A_m`` must be Hurwitz. Example: ``(4, 4)``, 4.
    sign_b : {+1, -1}
        The sign ``s_b`` the adaptive law implements. The theorem needs ``sign_b = sgn(b_p)``; the
        opposite is the wrong-sign experiment of ``04_wrong_sign``. The Nussbaum law (``nussbaum``) does not
        read it.
    Gamma : None, float, (n + 1,) or (n + 1, n + 1)
        Adaptation gain, symmetric positive definite (a vector is a diagonal). ``None``: ``diag(8, ..., 8, 5)``.
    Q : None, float, (n,) or (n, n)
        Weight of ``A_m^T P + P A_m = -Q``. ``None``: the identity.
    x0, xm0, theta0 : None or sequence of float
        Initial plant state (``None``: ``(0.7, -0.4)``, zero-padded for other orders), model state
        (zero) and estimate ``theta_hat(0)`` (zero).
    t_final, dt : float
        Horizon and fixed step in s (20 and 0.002). RK45 reports on the same grid.
    solver : {'rk4', 'rk45'}
        Fixed-step RK4 (the lesson's programs) or adaptive RK45 (rtol 1e-8, atol 1e-10).
    reference : {'step', 'sine', 'square', 'multisine'} or callable
        The command ``r(t)``; a callable may be vectorised or scalar-only.
    ref_amplitude, ref_frequency : float
        Amplitude of ``r`` (scales every kind, callables too) and frequency in Hz of the periodic kinds.
    bound : float
        A run stops when a component of the state exceeds it in magnitude (``inf``: only on non-finite values).
    """

    a_p: tuple = _setting((1.0, 1.2), "plant coefficients a1 ... an; last row of A_p = [-a1 ... -an]", vector=True)
    b_p: float = _setting(2.0, "plant gain b_p, nonzero")
    a_m: tuple = _setting((4.0, 4.0), "reference-model coefficients (A_m must be Hurwitz)", vector=True)
    b_m: float = _setting(4.0, "reference-model gain b_m")
    sign_b: float = _setting(1.0, "sign s_b implemented by the law, +1 or -1", metavar="{+1,-1}")
    Gamma: object = _setting(None, "adaptation gain: one number g (g I), n+1 diagonal entries, or (n+1)^2 entries "
                                   "row by row", vector=True)
    Q: object = _setting(None, "Lyapunov weight: one number, n diagonal entries, or n^2 entries row by row",
                         vector=True)
    x0: object = _setting(None, "plant initial state", vector=True)
    xm0: object = _setting(None, "model initial state", vector=True)
    theta0: object = _setting(None, "initial estimate theta_hat(0), n+1 values", vector=True)
    t_final: float = _setting(20.0, "horizon in s")
    dt: float = _setting(0.002, "RK4 step in s (RK45 reports on the same grid)")
    solver: str = _setting("rk4", "rk4 (fixed step) or rk45 (adaptive)", choices=SOLVERS)
    reference: object = _setting("step", "command r(t)", choices=REFERENCE_KINDS)
    ref_amplitude: float = _setting(1.0, "amplitude of r")
    ref_frequency: float = _setting(0.2, "frequency of r in Hz (periodic commands)")
    bound: float = _setting(DEFAULT_BOUND, "stop when a state exceeds this magnitude")
    # the options: each off (None) by default, each checked by its own rule, the kind says what it changes
    disturbance: object = _option("input disturbance d added to what the plant receives: a number (from Python "
                                  "also a callable d(t)); 0 is none", _disturbance_or_off, "violation",
                                  kernel=False)
    u_max: object = _option("actuator limit: the plant receives clip(u, -u_max, u_max)", _positive_or_off,
                            "violation", kernel_off=float("inf"))
    tau_a: object = _option("time constant in s of an unmodeled first-order actuator lag (one more state u_a, "
                            "from 0)", _positive_or_off, "violation")
    sigma_mod: object = _option("sigma-modification (leakage): theta_hat_dot gets the term -sigma_mod Gamma "
                                "theta_hat, which pulls the estimate back towards 0; a number >= 0, 0 is none",
                                _nonnegative_or_off, "law")
    noise: object = _option("measurement noise nu added to every component of the state the controller reads "
                            "(in u and in the law; the plant is not disturbed): a number (from Python also a "
                            "callable nu(t)); 0 is none", _disturbance_or_off, "violation",
                            kernel_value=lambda value: 1.0)
    nussbaum: object = _option("the Nussbaum law (13_unknown_sign) in place of the sign s_b: u = N(kappa) "
                               "theta_hat^T omega, N(kappa) = kappa^2 cos kappa, whose gain kappa searches for "
                               "the sign; the value is its rate gamma > 0 (from Python also Nussbaum(gamma, "
                               "kappa0, law, function))", _nussbaum_or_off, "law",
                               kernel_value=lambda value: value.kernel_value())
    _steps: int = field(init=False, repr=False, compare=False)
    _command: object = field(init=False, repr=False, compare=False)
    _disturbance: object = field(init=False, repr=False, compare=False)
    _noise: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731 - frozen dataclass
        put("a_p", _tuple(as_finite_vector(self.a_p, "a_p")))
        put("a_m", _tuple(as_finite_vector(self.a_m, "a_m")))
        n_p, n_m = len(self.a_p), len(self.a_m)
        if n_p != n_m:
            # name the one the caller moved away from the example
            odd = "a_p" if self.a_m == _EXAMPLE_COEFFS["a_m"] and self.a_p != _EXAMPLE_COEFFS["a_p"] else "a_m"
            raise MRACInputError(odd, f"the plant has order {n_p} (a_p) but the model has order {n_m} (a_m): "
                                      "they must match")
        n = n_p
        require_hurwitz(companion_matrix(self.a_m, "a_m"), "a_m")
        put("b_p", as_gain(self.b_p, "b_p"))
        put("b_m", as_finite_scalar(self.b_m, "b_m"))
        put("sign_b", as_sign(self.sign_b, "sign_b"))
        for name, size in (("Gamma", n + 1), ("Q", n)):
            value = getattr(self, name)
            if value is not None:
                put(name, _tuple(as_spd_matrix(value, name, size)))
        bound = as_bound(self.bound)
        put("bound", bound)
        for name in OPTIONS:  # each by the rule that sits with its field; None (off) stays None
            put(name, _FIELD_INFO[name]["check"](getattr(self, name), name))
        if self.noise is not None and self.disturbance is not None:
            raise MRACInputError("noise", "shares the loop's one signal channel with disturbance: set one of them "
                                          "(a disturbance enters the plant's input, noise the controller's reading)")
        put("_disturbance", as_disturbance(self.disturbance))  # a callable: checked here
        put("_noise", _noise_signal(self.noise))
        for name, size in (("x0", n), ("xm0", n), ("theta0", n + 1)):
            value = getattr(self, name)
            if value is not None:
                put(name, _tuple(as_finite_vector(value, name, size)))
        # a default spelled out is the default: LoopSpec(Gamma=[8, 8, 5]) == LESSON_EXAMPLE
        for name in ("Gamma", "Q", "x0", "xm0", "theta0"):
            if getattr(self, name) is not None and getattr(self, name) == _default_value(name, n):
                put(name, None)
        z0 = self.initial_state()
        blocks = [("x0", z0[:n]), ("xm0", z0[n:2 * n]), ("theta0", z0[2 * n:3 * n + 1])]
        if self.nussbaum is not None:
            blocks.append(("nussbaum", z0[-1:]))  # kappa(0)
        for name, block in blocks:
            if np.max(np.abs(block)) > bound:
                given = "" if getattr(self, name) is not None else " (the default)"
                raise MRACInputError(name, f"{_tuple(block)}{given} starts outside the bound |z| <= {bound:g} at "
                                           "which a run stops")
        put("t_final", as_positive_scalar(self.t_final, "t_final"))
        put("dt", as_positive_scalar(self.dt, "dt"))
        if self.dt > self.t_final:
            raise MRACInputError("dt", f"must not exceed t_final = {self.t_final:g}, got {self.dt:g}")
        steps = int(np.ceil(self.t_final / self.dt - 1e-9))
        if steps > MAX_STEPS:
            raise MRACInputError("dt", f"t_final / dt = {self.t_final:g} / {self.dt:g} gives {steps:,} steps, "
                                       f"more than {MAX_STEPS:,}: use a larger dt or a shorter t_final")
        size = (steps + 1) * self.bytes_per_sample
        if size > MAX_TRAJECTORY_BYTES:
            raise MRACInputError("t_final", f"t_final / dt = {self.t_final:g} / {self.dt:g} = {steps:,} steps would "
                                            f"need {size / 1024 ** 3:.1f} GiB for the trajectory (limit "
                                            f"{MAX_TRAJECTORY_BYTES / 1024 ** 3:.0f} GiB): use a larger dt or a "
                                            "shorter t_final")
        put("_steps", steps)
        if not isinstance(self.solver, str) or self.solver not in SOLVERS:  # an array's "in" is ambiguous
            raise MRACInputError("solver", f"must be one of {', '.join(SOLVERS)}, got {short_repr(self.solver)}")
        if isinstance(self.reference, str) and self.reference not in REFERENCE_KINDS:
            raise MRACInputError("reference", f"must be one of {', '.join(REFERENCE_KINDS)} or a callable r(t), "
                                              f"got {short_repr(self.reference)}")
        put("ref_amplitude", as_finite_scalar(self.ref_amplitude, "ref_amplitude"))
        put("ref_frequency", as_positive_scalar(self.ref_frequency, "ref_frequency"))
        command = as_reference(self.reference, self.ref_amplitude, self.ref_frequency)  # a callable: checked here
        put("_command", command)
        if self.nussbaum is not None and self.nussbaum.law == "regulation":
            self._check_regulation()
        f_max = command.highest_frequency
        if f_max and f_max * self.h * SAMPLES_PER_PERIOD > 1.0:
            warnings.warn(f"parameter 'ref_frequency': the command's fastest component ({f_max:g} Hz) gets only "
                          f"{1.0 / (f_max * self.h):.1f} samples per period at dt = {self.h:g} s: r(t) is not "
                          f"resolved (use dt <= {1.0 / (SAMPLES_PER_PERIOD * f_max):.3g} s)", MRACWarning,
                          stacklevel=_user_stacklevel())

    def _check_regulation(self):
        """Refuse what the proof of the Nussbaum regulation law (``u = N(kappa) x``, ``V = x^2/2``) does not cover."""
        why = "the Nussbaum regulation law u = N(kappa) x"
        if self.order != 1:
            raise MRACInputError("a_p", f"{why} is for a first-order plant (one coefficient a_1), got order "
                                        f"{self.order}: use Nussbaum(law='tracking') for order {self.order}")
        if self.ref_amplitude != 0.0:
            raise MRACInputError("ref_amplitude", f"{why} drives x to 0 and has no command: set ref_amplitude=0 "
                                                  "(r = 0), or use Nussbaum(law='tracking') to follow one")
        for name in ("xm0", "theta0"):
            if getattr(self, name) is not None:
                what = "model state (x_m stays 0)" if name == "xm0" else "estimate"
                raise MRACInputError(name, f"{why} has no {what}: leave {name} unset")
        if self.sigma_mod is not None:
            raise MRACInputError("sigma_mod", f"{why} has no estimate to leak: leave sigma_mod unset")

    # derived values ------------------------------------------------------------------------------------------
    @property
    def order(self) -> int:
        """Plant order ``n``; the augmented state ``z = [x, x_m, theta_hat]`` has ``3n + 1`` entries (and the
        options' states, ``state_size``)."""
        return len(self.a_p)

    @property
    def steps(self) -> int:
        """Number of fixed steps from 0 to ``t_final``."""
        return self._steps

    @property
    def h(self) -> float:
        """The step actually taken: ``dt`` when it divides ``t_final``, else the largest step below it that does."""
        return self.t_final / self._steps

    @property
    def bytes_per_sample(self) -> int:
        """Memory of one kept sample: the state, its derivative and the signals of the proof (float64).

        ``z``, ``z_dot``, ``theta_tilde`` and 15 numbers: ``t``, ``r``, ``d``, ``nu`` and the 11 scalar buffers of
        ``dynamics.DiagnosticBuffers`` (a test keeps the count equal to the record's).
        """
        n = self.order
        return 8 * (2 * self.state_size + (n + 1) + 15)

    @property
    def state_size(self) -> int:
        """Entries of ``z``: ``3n + 1``, plus one for the actuator lag's state ``u_a`` and one for the Nussbaum
        gain ``kappa`` (last)."""
        return 3 * self.order + 1 + (self.tau_a is not None) + (self.nussbaum is not None)

    def time_grid(self) -> np.ndarray:
        """Sample times ``0, h, 2h, ..., t_final``."""
        return np.linspace(0.0, self.t_final, self._steps + 1)

    @property
    def Gamma_matrix(self) -> np.ndarray:
        """``Gamma`` as a matrix; the default extends the lesson's ``diag(8, 8, 5)`` as ``diag(8, ..., 8, 5)``."""
        return np.array(_default_value("Gamma", self.order) if self.Gamma is None else self.Gamma)

    @property
    def Q_matrix(self) -> np.ndarray:
        """``Q`` as a matrix (default the identity)."""
        return np.array(_default_value("Q", self.order) if self.Q is None else self.Q)

    def initial_state(self) -> np.ndarray:
        """``z(0) = [x(0), x_m(0), theta_hat(0)]`` (then ``u_a(0) = 0`` with a lag, ``kappa(0)`` with the Nussbaum
        law); ``x(0)`` defaults to the lesson's ``(0.7, -0.4)``, zero-padded."""
        n = self.order
        blocks = [getattr(self, name) if getattr(self, name) is not None else _default_value(name, n)
                  for name in ("x0", "xm0", "theta0")]
        if self.tau_a is not None:
            blocks.append((0.0,))  # u_a(0) = 0
        if self.nussbaum is not None:
            blocks.append((self.nussbaum.kappa0,))
        return np.concatenate([np.array(block, dtype=float) for block in blocks])

    def command(self):
        """The validated command ``r(t)`` (a :class:`~mrac_lesson.references.Reference`)."""
        return self._command

    def disturbance_signal(self):
        """The validated disturbance ``d(t)`` (a :class:`~mrac_lesson.references.Reference`), or ``None``."""
        return self._disturbance

    def noise_signal(self):
        """The validated measurement noise ``nu(t)`` (a :class:`~mrac_lesson.references.Reference`), or ``None``."""
        return self._noise

    def channel_signal(self):
        """The one signal the kernels receive beside ``r`` (their ``d``): the disturbance, the noise, or ``None``.

        The kernels read it as a disturbance of the plant's input, or, with ``noise`` on, as noise on the
        state the controller reads; the two are never on together.
        """
        return self._noise if self._noise is not None else self._disturbance

    @property
    def options_on(self) -> tuple:
        """The options of :data:`OPTIONS` this spec switches on, by setting name (``()`` for the lesson's loop)."""
        return tuple(name for name in OPTIONS if getattr(self, name) is not None)

    @property
    def violations(self) -> tuple:
        """The theorem's hypotheses this spec breaks on purpose (``12_beyond_the_theorem``), by setting name."""
        return tuple(name for name in self.options_on if _FIELD_INFO[name]["kind"] == "violation")

    def kernel_options(self) -> dict:
        """The options as the compiled right-hand side reads them (fields of ``dynamics.LoopParams``).

        An option that is off is its field's ``kernel_off`` value: ``None`` for most, so that numba compiles
        the loop without a trace of it (``u_max``: ``inf``, no limit).
        """
        return {name: _FIELD_INFO[name]["kernel_off"] if getattr(self, name) is None
                else _FIELD_INFO[name]["kernel_value"](getattr(self, name)) for name in KERNEL_OPTIONS}

    @property
    def sign_mismatch(self) -> bool:
        """True when the implemented sign contradicts ``sgn(b_p)`` (``04_wrong_sign``); never with the Nussbaum law,
        which implements no sign."""
        return self.nussbaum is None and self.sign_b != (1.0 if self.b_p > 0 else -1.0)

    @property
    def V_bounded(self) -> bool:
        """Whether the exact loop keeps ``V(t) <= V(0)`` by the lesson's proof: the right sign, no Nussbaum law
        (whose ``V`` may rise while its gain searches)."""
        return self.nussbaum is None and not self.sign_mismatch

    # variation -------------------------------------------------------------------------------------------------
    def replace(self, **changes) -> "LoopSpec":
        """A copy with some settings changed; an unknown keyword is an ``MRACInputError`` naming it."""
        check_keywords(changes)
        return dataclasses.replace(self, **changes) if changes else self

    def changes(self) -> dict:
        """The settings that differ from :data:`LESSON_EXAMPLE` (for messages and the command line)."""
        return {name: getattr(self, name) for name in FIELDS if getattr(self, name) != getattr(LESSON_EXAMPLE, name)}


FIELDS = tuple(f.name for f in dataclasses.fields(LoopSpec) if f.init)


def _checked_init(init):
    """The dataclass's ``__init__``, refusing an unknown keyword (or too many values) as every entry point does."""
    @functools.wraps(init)
    def __init__(self, *args, **kwargs):
        check_keywords(kwargs)
        if len(args) > len(FIELDS):
            raise MRACInputError("spec", f"LoopSpec takes at most {len(FIELDS)} settings in order "
                                         f"({', '.join(FIELDS)}), got {len(args)} values: name them instead")
        init(self, *args, **kwargs)
    return __init__


LoopSpec.__init__ = _checked_init(LoopSpec.__init__)
_FIELD_INFO = {f.name: f.metadata for f in dataclasses.fields(LoopSpec) if f.init}
#: Each setting's entry, as written with its field in :class:`LoopSpec` (read-only): its ``help`` text; for the
#: command line ``vector`` (several numbers), ``choices`` or ``metavar``; for an option its ``check``, ``kind``,
#: ``kernel`` and ``kernel_off`` (see ``_option``).
FIELD_INFO = types.MappingProxyType({name: types.MappingProxyType(dict(info)) for name, info in _FIELD_INFO.items()})
#: The options: settings that switch on something beyond the lesson's loop, off (``None``) by default.
#: Kind ``"violation"``: a hypothesis of the theorem broken on purpose; kind ``"law"``: a modification of the
#: adaptive law. An environment that runs the lesson's loop only refuses them (:func:`require_lesson_loop`).
OPTIONS = tuple(name for name, info in _FIELD_INFO.items() if "kind" in info)
#: The options the compiled right-hand side reads from its parameters (the disturbance travels as samples).
KERNEL_OPTIONS = tuple(name for name in OPTIONS if _FIELD_INFO[name]["kernel"])

if "Parameters" in (LoopSpec.__doc__ or ""):  # (python -OO drops docstrings, dataclass writes its own)
    LoopSpec.__doc__ = LoopSpec.__doc__.rstrip() + "\n" + "".join(  # the options' entries, from each field's help
        f"    {name} : None or float\n        "
        f"{'A violation' if _FIELD_INFO[name]['kind'] == 'violation' else 'A modification of the law'}: "
        f"{_FIELD_INFO[name]['help']}.\n" for name in OPTIONS)


def _default_value(name: str, n: int) -> tuple:
    """What ``None`` stands for in the order-dependent settings, as the tuple a spec stores."""
    if name == "Gamma":
        return _tuple(np.diag(np.append(np.full(n, 8.0), 5.0)))
    if name == "Q":
        return _tuple(np.eye(n))
    if name == "x0":
        x0 = np.zeros(n)
        x0[: min(n, 2)] = (0.7, -0.4)[: min(n, 2)]
        return _tuple(x0)
    return _tuple(np.zeros(n + 1 if name == "theta0" else n))
_EXAMPLE_COEFFS = {"a_p": (1.0, 1.2), "a_m": (4.0, 4.0)}


def _user_stacklevel() -> int:
    """Stack level of the first frame outside this package (so a warning points at the reader's line)."""
    frame, level = inspect.currentframe(), 1
    package = __name__.rsplit(".", 1)[0]
    while frame is not None:
        module = frame.f_globals.get("__name__", "")
        if level > 1 and not module.startswith(package) and not module.startswith("dataclasses"):
            return level - 1
        frame, level = frame.f_back, level + 1
    return 2


def check_keywords(changes, allowed=FIELDS, entry: str = "LoopSpec") -> None:
    """Refuse a keyword that is not a setting, with the same message from every entry point."""
    for name in changes:
        if name not in allowed:
            key = lambda text: str(text).lower().replace("_", "").replace("-", "")  # noqa: E731
            close = [f for f in allowed if key(f) == key(name)] or difflib.get_close_matches(str(name), allowed, 1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise MRACInputError(str(name), f"is not a setting of {entry}{hint}; the settings are "
                                            f"{', '.join(allowed)}")


def require_lesson_loop(spec: LoopSpec, environment: str, implements=()) -> None:
    """Refuse a spec that switches on an option ``environment`` does not implement (all of them but ``implements``).

    The one guard of the environments that run the lesson's loop only (the plain script, the symbolic and
    block-diagram environments, the cross-check). It reads the options from the fields of :class:`LoopSpec`
    (:data:`OPTIONS`), so an option added there is refused here with no change.
    """
    missing = [name for name in spec.options_on if name not in implements]
    if missing:
        raise MRACInputError(missing[0], f"{environment} runs the lesson's loop only, without the options "
                                         f"({', '.join(OPTIONS)}): leave {' and '.join(missing)} unset there "
                                         "(ml.simulate runs every option)")


#: The laws a sign control offers, as (label, choice): the lesson's law with ``s_b = +1`` or ``-1``, and the
#: Nussbaum law, which needs no sign (``13_unknown_sign``). :func:`sign_settings` gives a choice's settings.
SIGN_CHOICES = (("+1", 1.0), ("-1", -1.0), ("unknown (Nussbaum)", "nussbaum"))


def sign_settings(choice, nussbaum=None) -> dict:
    """The settings (keywords of :meth:`LoopSpec.replace`) of a choice of :data:`SIGN_CHOICES`.

    ``+1`` or ``-1``: the lesson's law with that sign (and no Nussbaum law); ``"nussbaum"``: the Nussbaum law
    (``nussbaum``, default :class:`Nussbaum`'s defaults), which reads no sign.
    """
    if isinstance(choice, str) and choice == "nussbaum":
        return {"nussbaum": Nussbaum() if nussbaum is None else nussbaum}
    return {"sign_b": as_sign(choice, "sign_b"), "nussbaum": None}


def spec_from(spec=None, changes=None) -> LoopSpec:
    """``spec`` (default :data:`LESSON_EXAMPLE`) with ``changes`` applied: the common start of every entry point."""
    if spec is None:
        spec = LESSON_EXAMPLE
    elif not isinstance(spec, LoopSpec):
        raise MRACInputError("spec", f"must be a LoopSpec (for instance LESSON_EXAMPLE.replace(...)), "
                                     f"got {short_repr(spec)}")
    return spec.replace(**(changes or {}))


def spec_signature(extra=(), exclude=()) -> inspect.Signature:
    """A signature ``(spec=None, *, <extra>, a_p=..., b_p=..., ...)`` with the example's values as defaults."""
    params = [inspect.Parameter("spec", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None)]
    params += list(extra)
    params += [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=getattr(LESSON_EXAMPLE, name))
               for name in FIELDS if name not in exclude]
    return inspect.Signature(params)


def with_spec_signature(extra=(), exclude=()):
    """Give a ``(spec=None, **changes)`` entry point the explicit signature of :func:`spec_signature`.

    ``help()`` and Jupyter's ``?`` then show every setting with the example's value.
    """
    def decorate(function):
        function.__signature__ = spec_signature(extra, exclude)
        return function
    return decorate


#: The lesson's second-order example: plant (1, 1.2) with b_p = 2, model (4, 4) with b_m = 4, s_b = +1,
#: Gamma = diag(8, 8, 5), Q = I, x(0) = (0.7, -0.4), a unit step, RK4 with dt = 0.002 s for 20 s.
LESSON_EXAMPLE = LoopSpec()

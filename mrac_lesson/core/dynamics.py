"""The closed-loop right-hand side, the one place where the loop's equations live, and every compiled kernel.

Augmented state (``02_canonical_mrac_model``)::

    z = [x (n), x_m (n), theta_hat (n + 1)]

Equations implemented by :func:`closed_loop_rhs` (derived in ``02`` and ``03_adaptive_law_and_proof``):

* regressor and control law:  ``omega = [x; r]``,  ``u = theta_hat^T omega``
* plant:                      ``x_dot  = A_p x + b_p b0 u``
* reference model:            ``x_m_dot = A_m x_m + b_m b0 r``
* filtered error:             ``sigma_e = e^T P b0``,  ``e = x - x_m``
* adaptive law:               ``theta_hat_dot = -s_b Gamma omega sigma_e``

``s_b`` is the *implemented* sign (``sign_b``); the true ``b_p`` only enters
the plant row. A modification of the law, off by default, adds one term:

* sigma-modification (leakage):  ``- sigma_mod Gamma theta_hat`` (``sigma_mod = None``: off).

The Nussbaum law of ``13_unknown_sign`` (``nussbaum``, off by default) replaces the sign by a gain
``N(kappa)`` with one more state ``kappa``, last in ``z``:

* tracking:    ``u = N(kappa) v``, ``v = theta_hat^T omega``, ``theta_hat_dot = -Gamma omega sigma_e``,
  ``kappa_dot = gamma sigma_e v``;
* regulation:  ``u = N(kappa) x_1``, ``kappa_dot = gamma x_1^2`` (``theta_hat`` held), a first-order plant.

Beyond the theorem (``12_beyond_the_theorem``), three violations of its
hypotheses, each off by default, change only what the plant receives,
``x_dot = A_p x + b_p b0 u_p`` with ``u_p`` from :func:`plant_input`:

* actuator saturation:  ``sat(u) = clip(u, -u_max, u_max)`` (``u_max = inf``: off);
* actuator lag:         ``u_a_dot = (sat(u) - u_a) / tau_a``, one more state at
  the end of ``z = [x, x_m, theta_hat, u_a]`` (``tau_a = None``: off, no state);
* input disturbance:    ``u_p = (u_a or sat(u)) + d(t)``.

The controller's ``u = theta_hat^T omega`` and the adaptive law are unchanged by them. A fourth, measurement
noise (``noise``), changes what the controller reads instead: ``x + nu(t)`` in every component, in ``u``
and in the law. The kernels receive one signal beside ``r``, ``d``: the disturbance, or the noise when
``noise`` is on (the two are never on together).
Every integrator, the diagnostics, the batch runner and the widgets call this
function; it is compiled with numba and also callable from plain Python.

The kernels use numpy's error model (a division by zero gives inf, it does not
raise): every division here is by a positive step or is guarded, and it makes
the loop about a third faster.

Every compiled kernel of the package lives in this file: numba's on-disk cache
is invalidated per source file, so a kernel that calls :func:`closed_loop_rhs`
from another file could keep running an old copy of it after an edit.

The loop's parameters travel as the named tuple :class:`LoopParams` (numba
reads it by field name). Its fields are the design's and the options of
:class:`~mrac_lesson.spec.LoopSpec` that the kernels read
(``spec.KERNEL_OPTIONS``), under the same names, so a new option of the law is
a field of the spec, one line of :func:`closed_loop_rhs` (off: ``None``, and
:func:`scaled_by` compiles it away) and one term of
:func:`lyapunov_terms_along`'s ``V_dot`` bookkeeping (a field of
:data:`DiagnosticBuffers`); every record, sweep and front end follows.
"""

from __future__ import annotations

import os
import sys
import time
from collections import namedtuple

from . import numba_cache

import numpy as np
from numba import njit, prange, types
from numba.extending import overload

from .spec import KERNEL_OPTIONS

__all__ = [
    "LoopParams",
    "BatchParams",
    "BATCH_STATS",
    "BATCH_PER_RUN",
    "DESIGN_FIELDS",
    "DiagnosticBuffers",
    "V_DOT_TERMS",
    "closed_loop_rhs",
    "plant_input",
    "measured",
    "nussbaum_value",
    "kappa_index",
    "scaled_by",
    "run_params",
    "order_tag",
    "lag_states",
    "saturate",
    "rk4_run",
    "rk4_batch",
    "lyapunov_terms_along",
    "announce_compile",
    "in_jupyter_kernel",
    "notice",
    "STOP_OK",
    "STOP_NONFINITE",
    "STOP_BOUND",
]

CACHE = numba_cache.CACHE

STOP_OK = 0
STOP_NONFINITE = 1
STOP_BOUND = 2

#: The fields of :data:`LoopParams` that the design of one loop gives (``ClosedLoop`` solves it once).
DESIGN_FIELDS = ("A_p", "b_p", "A_m", "b_m", "Pb0", "Gamma", "sign_b")
#: Parameters of one loop, built by keyword: the design (float64 C-contiguous arrays and floats), then the
#: options the kernels read (``spec.KERNEL_OPTIONS``, from ``LoopSpec.kernel_options()``: ``u_max = inf``,
#: ``tau_a = None`` and ``sigma_mod = None`` are the theorem's loop), then ``order_tag``, a tuple of ``n``
#: zeros: its length, the plant order, is part of the *type*, so numba compiles one kernel per order with
#: loops of known length (about 1.4 times faster than loops over a run-time ``n``); make it with
#: :func:`order_tag`.
LoopParams = namedtuple("LoopParams", DESIGN_FIELDS + KERNEL_OPTIONS + ("order_tag",))
#: The per-run fields of a sweep: stacked along a first axis in :data:`BatchParams`.
BATCH_PER_RUN = ("A_p", "b_p", "Gamma", "sign_b", "r_scale")
#: Parameters of a sweep: the fields of :data:`LoopParams` but ``order_tag`` (given beside it: numba's
#: parallel loop cannot take a tuple inside a tuple) and the command's scale ``r_scale``; those of
#: :data:`BATCH_PER_RUN` hold one entry per run, the others (the reference model, the options) are shared.
BatchParams = namedtuple("BatchParams", LoopParams._fields[:-1] + ("r_scale",))
#: Columns of the ``stats`` array a sweep fills, one row per run (``last_over``: the last sample with
#: ``max |e_i| > settle_tol``, -1 if none).
BATCH_STATS = ("n_kept", "code", "peak_e", "peak_u", "h_rho", "last_over")
#: Buffers of :func:`lyapunov_terms_along`, one row per sample: the signals of the proof, by name (the
#: diagnostics and the results take their names from here).
DiagnosticBuffers = namedtuple("DiagnosticBuffers",
                               ["z_dot", "u", "sigma_e", "theta_tilde", "V", "V_dot", "dissipation", "mixed_term",
                                "u_p", "extra_term", "leakage_term", "noise_term", "nussbaum_term"])
#: The terms whose sum is ``V_dot`` along any run: ``dissipation`` and every buffer named ``*_term``.
V_DOT_TERMS = tuple(name for name in DiagnosticBuffers._fields if name == "dissipation" or name.endswith("_term"))


@njit(cache=CACHE, inline="always", error_model="numpy")
def saturate(u, u_max):
    """``sat(u) = clip(u, -u_max, u_max)``; a ``nan`` passes through (so a divergence is still seen)."""
    if u > u_max:
        return u_max
    if u < -u_max:
        return -u_max
    return u


def _input_of(z, u, d, u_max, tau_a, n):
    """``u_p`` given the type of ``tau_a`` (compiled only, see :func:`plant_input`)."""
    raise NotImplementedError


def _lag_rate(z, u, u_max, tau_a, n, dz):
    """``u_a_dot`` into ``dz`` given the type of ``tau_a`` (compiled only, see :func:`lag_rate`)."""
    raise NotImplementedError


# The actuator lag is switched on by the *type* of ``params.tau_a`` (None: off, a float: on), so that numba
# compiles the theorem's loop without a trace of it: a branch on a float, even one never taken, made the
# compiled loop several times slower.
@overload(_input_of)
def _input_of_impl(z, u, d, u_max, tau_a, n):
    if isinstance(tau_a, types.NoneType):
        def through_limit(z, u, d, u_max, tau_a, n):
            return saturate(u, u_max) + d
        return through_limit

    def through_lag(z, u, d, u_max, tau_a, n):
        return z[3 * n + 1] + d
    return through_lag


@overload(_lag_rate)
def _lag_rate_impl(z, u, u_max, tau_a, n, dz):
    if isinstance(tau_a, types.NoneType):
        def no_lag(z, u, u_max, tau_a, n, dz):
            return None
        return no_lag

    def rate(z, u, u_max, tau_a, n, dz):
        dz[3 * n + 1] = (saturate(u, u_max) - z[3 * n + 1]) / tau_a
    return rate


def scaled_by(option, value):
    """``option * value`` for an option that is on (a float), ``0.0`` for one that is off (``None``).

    Compiled, the choice is made from the *type* of ``option``, like the actuator lag's: a loop with the
    option off carries no trace of it (``x - 0.0`` is ``x``, and the unused ``value`` is dropped), so its
    numbers and its speed are those of the loop without the option.
    """
    return 0.0 if option is None else option * value


@overload(scaled_by)
def _scaled_by_impl(option, value):
    if isinstance(option, types.NoneType):
        return lambda option, value: 0.0
    return lambda option, value: option * value


def measured(value, d, noise):
    """A state component as the controller reads it: ``value + d`` with measurement noise on (``d`` is then
    ``nu``), ``value`` itself without (compiled: exactly ``value``, by the type of ``noise``)."""
    return value if noise is None else value + d


@overload(measured, inline="always")
def _measured_impl(value, d, noise):
    if isinstance(noise, types.NoneType):
        return lambda value, d, noise: value
    return lambda value, d, noise: value + d


def input_part(d, noise):
    """The part of the signal ``d`` the plant's input receives: all of it, or nothing when it is noise."""
    return d if noise is None else 0.0


@overload(input_part, inline="always")
def _input_part_impl(d, noise):
    if isinstance(noise, types.NoneType):
        return lambda d, noise: d
    return lambda d, noise: 0.0


@njit(cache=CACHE, error_model="numpy")
def nussbaum_value(kappa, code):
    """``N(kappa)`` of :data:`~mrac_lesson.spec.NUSSBAUM_FUNCTIONS` number ``code``: 0 ``kappa^2 cos kappa``,
    1 ``kappa cos kappa``, 2 ``kappa^2`` (left to LLVM to inline: its branches upset numba's own inliner)."""
    if code == 0.0:
        return kappa * kappa * np.cos(kappa)
    if code == 1.0:
        return kappa * np.cos(kappa)
    return kappa * kappa


def nussbaum_states(nussbaum):
    """Entries the Nussbaum law adds to ``z``: 0 without it, 1 (``kappa``) with it (compiled: a constant)."""
    return 0 if nussbaum is None else 1


@overload(nussbaum_states, inline="always")
def _nussbaum_states_impl(nussbaum):
    if isinstance(nussbaum, types.NoneType):
        return lambda nussbaum: 0
    return lambda nussbaum: 1


def kappa_index(n, tau_a):
    """Where ``kappa`` sits in ``z``: after ``[x, x_m, theta_hat]`` and the lag's ``u_a``."""
    return 3 * n + 1 + lag_states(tau_a)


@overload(kappa_index, inline="always")
def _kappa_index_impl(n, tau_a):
    return lambda n, tau_a: 3 * n + 1 + lag_states(tau_a)


def _law_control(z, v, d, params, nussbaum):
    """``u`` from ``v = theta_hat^T omega`` (compiled only, see :func:`closed_loop_rhs`)."""
    raise NotImplementedError


def _law_gain(sign_b, sigma_e, nussbaum):
    """The factor of ``Gamma omega`` in ``theta_hat_dot`` (compiled only)."""
    raise NotImplementedError


def _law_rate(z, v, sigma_e, d, params, dz, nussbaum):
    """``kappa_dot`` into ``dz`` with the Nussbaum law (compiled only)."""
    raise NotImplementedError


# The Nussbaum law, like the actuator lag, is switched on by the *type* of ``params.nussbaum`` (None: off; an
# array [gamma, law, function]: on), so that the lesson's loop compiles without a trace of it.
@overload(_law_control, inline="always")
def _law_control_impl(z, v, d, params, nussbaum):
    if isinstance(nussbaum, types.NoneType):
        return lambda z, v, d, params, nussbaum: v

    def nussbaum_control(z, v, d, params, nussbaum):
        gain = nussbaum_value(z[kappa_index(len(params.order_tag), params.tau_a)], nussbaum[2])
        regulation = nussbaum[1]  # 1: u = N(kappa) x_1; 0: u = N(kappa) v (no branch: numba inlines this whole)
        return gain * ((1.0 - regulation) * v + regulation * measured(z[0], d, params.noise))
    return nussbaum_control


@overload(_law_gain, inline="always")
def _law_gain_impl(sign_b, sigma_e, nussbaum):
    if isinstance(nussbaum, types.NoneType):
        return lambda sign_b, sigma_e, nussbaum: -sign_b * sigma_e

    def nussbaum_gain(sign_b, sigma_e, nussbaum):
        return -sigma_e * (1.0 - nussbaum[1])  # tracking: -sigma_e, no sign; regulation (1): theta_hat held
    return nussbaum_gain


@overload(_law_rate, inline="always")
def _law_rate_impl(z, v, sigma_e, d, params, dz, nussbaum):
    if isinstance(nussbaum, types.NoneType):
        def no_kappa(z, v, sigma_e, d, params, dz, nussbaum):
            return None
        return no_kappa

    def kappa_rate(z, v, sigma_e, d, params, dz, nussbaum):
        x_1 = measured(z[0], d, params.noise)
        regulation = nussbaum[1]  # 1: kappa_dot = gamma x_1^2; 0: gamma sigma_e v
        dz[kappa_index(len(params.order_tag), params.tau_a)] = nussbaum[0] * (
            (1.0 - regulation) * sigma_e * v + regulation * x_1 * x_1)
    return kappa_rate


@njit(cache=CACHE, inline="always", error_model="numpy")
def row_times(M, i, v, m):
    """``(M v)_i = sum_j M[i, j] v[j]`` over ``j < m`` (``m`` from the plant order: a loop of known length)."""
    acc = 0.0
    for j in range(m):
        acc += M[i, j] * v[j]
    return acc


@njit(cache=CACHE, inline="always", error_model="numpy")
def dot(a, b):
    """``a . b`` of two vectors of the same length (a plain loop, like every product in the kernels)."""
    acc = 0.0
    for i in range(a.shape[0]):
        acc += a[i] * b[i]
    return acc


def order_tag(n: int) -> tuple:
    """The ``order_tag`` field of :data:`LoopParams` for a plant of order ``n``."""
    return (0,) * int(n)


def lag_states(tau_a):
    """Entries the actuator lag adds to ``z``: 0 without a lag (``tau_a`` None), 1 with one (compiled: a constant)."""
    return 0 if tau_a is None else 1


@overload(lag_states)
def _lag_states_impl(tau_a):
    if isinstance(tau_a, types.NoneType):
        return lambda tau_a: 0
    return lambda tau_a: 1


@njit(cache=CACHE, inline="always", error_model="numpy")
def plant_input(z, u, d, params):
    """What the plant receives, ``u_p = (u_a if tau_a else sat(u)) + d`` (``12_beyond_the_theorem``).

    ``u_p = u`` when every violation is off (``u_max = inf``, ``tau_a = None``, ``d = 0``).
    """
    return _input_of(z, u, d, params.u_max, params.tau_a, len(params.order_tag))


@njit(cache=CACHE, inline="always", error_model="numpy")
def lag_rate(z, u, params, dz):
    """With an actuator lag, write ``u_a_dot = (sat(u) - u_a) / tau_a`` into ``dz`` (nothing without one)."""
    _lag_rate(z, u, params.u_max, params.tau_a, len(params.order_tag), dz)


# Inlined by numba into every kernel. Left to LLVM, it would be inlined only while it is small: with an option of
# the law on (sigma_mod) it would not be, and the run would take ten times as long; inlined here, an option costs
# what its arithmetic costs. Each kernel calls it from one place (rk4_run's four stages and its last sample run
# through one loop), so that it is compiled once per kernel: four call sites took twice the compile time or more.
@njit(cache=CACHE, inline="always", error_model="numpy")
def closed_loop_rhs(z, r, params, dz, d=0.0):
    """Write ``z_dot`` of the closed loop into ``dz`` and return ``(u, sigma_e)``.

    Implements the plant, the reference model, the control law and the
    sign-corrected adaptive law (see the module docstring), the
    violations and the modification of the law of ``12_beyond_the_theorem``
    and the Nussbaum law of ``13_unknown_sign`` when ``params`` switches them on.
    ``sigma_e`` is the one the law uses (from the state it reads: with noise, ``x + nu``).

    Parameters
    ----------
    z : (3n + 1,) float64 array
        Augmented state ``[x, x_m, theta_hat]`` (``[x, x_m, theta_hat, u_a]``, 3n + 2 entries, with an
        actuator lag; ``kappa`` last with the Nussbaum law).
    r : float
        Reference command ``r(t)`` at this instant.
    params : LoopParams
    dz : float64 array like ``z``
        Output buffer for ``z_dot``.
    d : float
        Input disturbance ``d(t)`` at this instant (default 0); the measurement noise ``nu(t)`` when
        ``params.noise`` is on.
    """
    A_p, b_p, A_m, b_m, Pb0, Gamma, sign_b = params.A_p, params.b_p, params.A_m, params.b_m, params.Pb0, \
        params.Gamma, params.sign_b
    n = len(params.order_tag)
    x = z[:n]
    x_m = z[n:2 * n]
    theta_hat = z[2 * n:3 * n + 1]
    # omega = [x; r],  u = theta_hat^T omega,  sigma_e = e^T P b0  (x as read: x + nu with noise)
    v = theta_hat[n] * r
    sigma_e = 0.0
    for i in range(n):
        x_i = measured(x[i], d, params.noise)
        v += theta_hat[i] * x_i
        sigma_e += (x_i - x_m[i]) * Pb0[i]
    u = _law_control(z, v, d, params, params.nussbaum)  # v itself; N(kappa) v with the Nussbaum law
    # x_dot = A_p x + b_p b0 u,  x_m_dot = A_m x_m + b_m b0 r
    for i in range(n):
        acc_p = 0.0
        acc_m = 0.0
        for j in range(n):
            acc_p += A_p[i, j] * x[j]
            acc_m += A_m[i, j] * x_m[j]
        dz[i] = acc_p
        dz[n + i] = acc_m
    dz[n - 1] += b_p * plant_input(z, u, input_part(d, params.noise), params)
    dz[2 * n - 1] += b_m * r
    lag_rate(z, u, params, dz)  # u_a_dot = (sat(u) - u_a) / tau_a, with an actuator lag
    # theta_hat_dot = -s_b Gamma omega sigma_e  (- sigma_mod Gamma theta_hat, with sigma-modification;
    # no s_b with the Nussbaum law)
    gain = _law_gain(sign_b, sigma_e, params.nussbaum)
    for i in range(n + 1):
        acc = Gamma[i, n] * r
        for j in range(n):
            acc += Gamma[i, j] * measured(x[j], d, params.noise)
        dz[2 * n + i] = gain * acc - scaled_by(params.sigma_mod, row_times(Gamma, i, theta_hat, n + 1))
    _law_rate(z, v, sigma_e, d, params, dz, params.nussbaum)  # kappa_dot, with the Nussbaum law
    return u, sigma_e


@njit(cache=CACHE, error_model="numpy")
def rk4_run(z0, r_grid, r_scale, d_grid, h, steps, params, bound, settle_tol, out):
    """Classical fourth-order Runge-Kutta of the closed loop (the lesson's integrator), ``steps`` steps of ``h``.

    ``r_grid`` holds ``r`` on the half-step grid (``2 * steps + 1`` values),
    multiplied by ``r_scale``; ``d_grid`` the disturbance ``d`` on the same
    grid (zeros when there is none). With ``out`` of ``steps + 1`` rows every
    sample is kept; with 2 rows only the last two (a sweep). The run stops at
    the first sample with a component that is not finite or beyond ``bound``.

    Returns
    -------
    n_kept : int
        Samples that passed the check (rows ``0 .. n_kept - 1`` of a full ``out``); after a stop the rejected
        sample is in row ``n_kept`` of a full ``out``, or in the row other than ``last`` of a 2-row one.
    code : int
        ``STOP_OK``, ``STOP_NONFINITE`` or ``STOP_BOUND``.
    last : int
        Row of ``out`` holding the last kept sample.
    peak_e, peak_u : float
        Largest ``|e_i|`` and ``|u|`` over the kept samples.
    h_rho : float
        Largest ``h rho`` met, where ``rho = ||k3 - k2|| / ||h (k2 - k1) / 2||`` estimates the loop's fastest
        rate along the run (the stages differ by ``h/2 (k2 - k1)``, their slopes by ``k3 - k2``): RK4 is
        accurate for ``h rho`` well below 1 and unstable beyond about 2.8.
    last_over : int
        The last kept sample with ``max_i |e_i| > settle_tol`` (-1 if none): the run has settled from the
        next sample on.
    """
    n = len(params.order_tag)
    m = 3 * n + 1 + lag_states(params.tau_a) + nussbaum_states(params.nussbaum)
    keep_all = out.shape[0] > 2
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    tmp = np.empty(m)
    z = z0.copy()
    z_next = np.empty(m)
    half = 0.5 * h
    sixth = h / 6.0
    for i in range(m):  # element loops, not slice assignments: numba compiles a slice's shape check for seconds
        out[0, i] = z0[i]
    peak_e = 0.0
    for i in range(n):
        peak_e = max(peak_e, abs(z0[i] - z0[n + i]))
    last_over = 0 if peak_e > settle_tol else -1
    peak_u = 0.0
    h_rho2 = 0.0
    for k in range(steps + 1):
        # the four stages in one loop, so that the right-hand side (inlined) is compiled once, not four times;
        # at the last sample only the first stage, for its u
        for i in range(m):
            tmp[i] = z[i]
        for stage in range(4 if k < steps else 1):   # k1 at t, k2 and k3 at t + h/2, k4 at t + h
            node = 2 * k + (stage + 1) // 2     # the index of that time on the half-step grid
            slope = k1 if stage == 0 else k2 if stage == 1 else k3 if stage == 2 else k4
            u, _ = closed_loop_rhs(tmp, r_scale * r_grid[node], params, slope, d_grid[node])
            if stage == 0:
                peak_u = max(peak_u, abs(u))
            if stage < 3:                       # the point of the next stage: z + h/2 k1, z + h/2 k2, z + h k3
                weight = h if stage == 2 else half
                for i in range(m):
                    tmp[i] = z[i] + weight * slope[i]
        if k == steps:
            break
        d21 = 0.0
        d32 = 0.0
        s11 = 0.0
        szz = 0.0
        ok = True
        for i in range(m):
            v = z[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            z_next[i] = v
            ok = ok and abs(v) <= bound
            a = k2[i] - k1[i]
            b = k3[i] - k2[i]
            d21 += a * a
            d32 += b * b
            s11 += k1[i] * k1[i]
            szz += z[i] * z[i]
        # the estimate only when the stages differ by more than rounding (h |k1| > 1e-8 |z|): at a steady
        # state the slopes are rounding noise and their ratio means nothing
        if d32 > h_rho2 * d21 and d21 > 1e-300 and h * h * s11 > 1e-16 * szz:
            h_rho2 = d32 / d21
        row = k + 1 if keep_all else (k + 1) % 2
        for i in range(m):
            out[row, i] = z_next[i]
        if not ok:
            code = STOP_BOUND
            for i in range(m):
                if not np.isfinite(z_next[i]):
                    code = STOP_NONFINITE
            return k + 1, code, (k if keep_all else k % 2), peak_e, peak_u, 2.0 * np.sqrt(h_rho2), last_over
        e_max = 0.0
        for i in range(n):
            e_max = max(e_max, abs(z_next[i] - z_next[n + i]))
        peak_e = max(peak_e, e_max)
        if e_max > settle_tol:
            last_over = k + 1
        z, z_next = z_next, z
    return steps + 1, STOP_OK, (steps if keep_all else steps % 2), peak_e, peak_u, 2.0 * np.sqrt(h_rho2), last_over


def run_params(batch, order_tag, j):
    """The :data:`LoopParams` of run ``j`` of a sweep: the fields of :data:`BATCH_PER_RUN` at ``j``, the rest shared."""
    return LoopParams(order_tag=order_tag, **{name: getattr(batch, name)[j] if name in BATCH_PER_RUN
                                              else getattr(batch, name) for name in LoopParams._fields[:-1]})


@overload(run_params)
def _run_params_impl(batch, order_tag, j):
    # numba cannot loop over a record's fields: the compiled version is written out from the same list, by keyword
    fields = ", ".join(f"{name}=batch.{name}[j]" if name in BATCH_PER_RUN else f"{name}=batch.{name}"
                       for name in LoopParams._fields[:-1])
    scope = {"LoopParams": LoopParams}
    exec(f"def run_params(batch, order_tag, j):\n    return LoopParams({fields}, order_tag=order_tag)\n",
         scope)  # noqa: S102 - the names of our own record
    return scope["run_params"]


@njit(cache=CACHE, parallel=True, error_model="numpy")
def rk4_batch(z0, r_grid, d_grid, h, steps, batch, order_tag, bound, settle_tol, z_final, z_rejected, stats):
    """:func:`rk4_run` for many loops in parallel, keeping the last state, the peaks and ``h rho`` of each.

    Run ``j`` uses row ``j`` of ``z0`` and of the per-run fields of ``batch``
    (a :class:`BatchParams`), and the plant order's ``order_tag``. Its last
    kept state goes into ``z_final[j]``, the state it rejected (after a stop)
    into ``z_rejected[j]``, and ``stats[j]`` receives the columns of
    :data:`BATCH_STATS`. (The outputs are
    plain arrays: numba's parallel loop loses writes made through a tuple's fields.)
    """
    runs = z0.shape[0]
    m = z0.shape[1]
    for j in prange(runs):
        params = run_params(batch, order_tag, j)
        ring = np.empty((2, m))
        kept, code, last, pe, pu, hr, lo = rk4_run(z0[j], r_grid, batch.r_scale[j], d_grid, h, steps, params,
                                                   bound, settle_tol, ring)
        for i in range(m):
            z_final[j, i] = ring[last, i]
            z_rejected[j, i] = ring[1 - last, i]
        stats[j, 0] = kept
        stats[j, 1] = code
        stats[j, 2] = pe
        stats[j, 3] = pu
        stats[j, 4] = hr
        stats[j, 5] = lo


def _rhs_passes(noise):
    """How many times the diagnostics evaluate the right-hand side at a sample (compiled only): once without
    measurement noise; with it, twice: as the controller reads the state (``x + nu``), then noise-free."""
    raise NotImplementedError


@overload(_rhs_passes, inline="always")
def _rhs_passes_impl(noise):
    passes = 1 if isinstance(noise, types.NoneType) else 2
    return lambda noise: passes


def _nussbaum_terms(k, z, params, z_dot, dz0, v0, sigma0, u0, u_p0, out, nussbaum):
    """The Nussbaum law's terms at sample ``k`` (compiled only; nothing without the law)."""
    raise NotImplementedError


@overload(_nussbaum_terms)
def _nussbaum_terms_impl(k, z, params, z_dot, dz0, v0, sigma0, u0, u_p0, out, nussbaum):
    if isinstance(nussbaum, types.NoneType):
        def none(k, z, params, z_dot, dz0, v0, sigma0, u0, u_p0, out, nussbaum):
            out.nussbaum_term[k] = 0.0
        return none

    def terms(k, z, params, z_dot, dz0, v0, sigma0, u0, u_p0, out, nussbaum):
        n = len(params.order_tag)
        kappa = z[k, kappa_index(n, params.tau_a)]
        gain = nussbaum_value(kappa, nussbaum[2])
        if nussbaum[1] == 1.0:
            # regulation: V = x^2/2, V_dot = x x_dot = (-a_1 + b_p N) x^2 + b_p x (u_p - u); sigma_e is x
            x = z[k, 0]
            out.sigma_e[k] = x
            out.V[k] = 0.5 * x * x
            out.V_dot[k] = x * z_dot[0]
            out.dissipation[k] = 0.0
            out.mixed_term[k] = 0.0
            out.leakage_term[k] = 0.0
            out.extra_term[k] = params.b_p * x * (u_p0 - u0)
            out.noise_term[k] = x * (z_dot[0] - dz0[0])
            out.nussbaum_term[k] = (params.A_p[0, 0] + params.b_p * gain) * x * x
        else:
            # tracking: (b_p N(kappa) - 1) sigma_e v = (b_p N - 1) kappa_dot / gamma
            out.nussbaum_term[k] = (params.b_p * gain - 1.0) * sigma0 * v0
    return terms


@njit(cache=CACHE, error_model="numpy")
def lyapunov_terms_along(z, r, d, params, P, Q, Gamma_inv, theta_ref, weight, coeff, out):
    """The Lyapunov signals of ``03_adaptive_law_and_proof``, ``04_wrong_sign`` and ``13_unknown_sign`` at every
    sample.

    For each row ``z[k]`` it evaluates :func:`closed_loop_rhs` (giving ``z_dot``,
    ``u`` and ``sigma_e``), then ``theta_tilde = theta_hat - theta_ref``,
    ``V = 1/2 e^T P e + 1/2 weight theta_tilde^T Gamma^-1 theta_tilde``, the
    chain-rule ``V_dot = (P e) . e_dot + weight (Gamma^-1 theta_tilde) . theta_hat_dot``,
    ``dissipation = -1/2 e^T Q e``, ``mixed = coeff sigma_e theta_tilde^T omega``, the
    plant's input ``u_p`` (:func:`plant_input`) and ``extra = b_p sigma_e (u_p - u)``, the term a
    violation of ``12_beyond_the_theorem`` adds, ``leakage = -sigma_mod weight theta_tilde^T theta_hat``,
    the term sigma-modification adds, and the Nussbaum law's ``(b_p N(kappa) - 1) sigma_e v``
    (``V_dot`` is the sum of :data:`V_DOT_TERMS`), into the buffers of ``out`` (a
    :class:`DiagnosticBuffers`); ``d`` holds the disturbance (or the noise) at the samples.

    The lesson's law: ``theta_ref = theta*``, ``weight = |b_p|``, ``coeff = b_p - |b_p| s_b``. The Nussbaum
    law: ``theta_ref = b_p theta*``, ``weight = 1``, ``coeff = 0``; its regulation form has ``V = x^2/2``
    and ``sigma_e = x``. With measurement noise, ``sigma_e`` is the true ``e^T P b0`` and the terms are those
    of the noise-free law at the same state, and ``noise_term`` is the rest: ``grad V . (z_dot - z_dot
    without noise)``. :func:`mrac_lesson.diagnostics.compute_diagnostics` is the Python front end.
    """
    n = P.shape[0]
    m = n + 1
    e = np.empty(n)
    dz0 = np.empty(z.shape[1])
    passes = _rhs_passes(params.noise)
    for k in range(z.shape[0]):
        z_dot = out.z_dot[k]
        u = u0 = sigma0 = 0.0
        # one call of the right-hand side (inlined: compiled once): z_dot, u as the controller reads the state;
        # with noise a second pass, the noise-free rates dz0 and (u0, sigma0) at the same state (nu = 0)
        for noise_free in range(passes):
            rates = dz0 if noise_free else z_dot
            u0, sigma0 = closed_loop_rhs(z[k], r[k], params, rates, 0.0 if noise_free else d[k])
            if not noise_free:
                u = u0
        if passes == 1:   # without noise the noise-free rates are z_dot itself
            for i in range(z_dot.shape[0]):
                dz0[i] = z_dot[i]
        out.u[k] = u
        out.u_p[k] = plant_input(z[k], u, input_part(d[k], params.noise), params)
        out.sigma_e[k] = sigma0
        u_p0 = plant_input(z[k], u0, input_part(d[k], params.noise), params)
        out.extra_term[k] = params.b_p * sigma0 * (u_p0 - u0)
        theta_tilde = out.theta_tilde[k]
        for i in range(n):
            e[i] = z[k, i] - z[k, n + i]
        for i in range(m):
            theta_tilde[i] = z[k, 2 * n + i] - theta_ref[i]
        ePe = 0.0
        eQe = 0.0
        Pe_edot = 0.0
        Pe_dnoise = 0.0
        for i in range(n):
            Pe_i = 0.0
            Qe_i = 0.0
            for j in range(n):
                Pe_i += P[i, j] * e[j]
                Qe_i += Q[i, j] * e[j]
            ePe += e[i] * Pe_i
            eQe += e[i] * Qe_i
            Pe_edot += Pe_i * (z_dot[i] - z_dot[n + i])
            Pe_dnoise += Pe_i * ((z_dot[i] - dz0[i]) - (z_dot[n + i] - dz0[n + i]))
        tGt = 0.0
        tG_thdot = 0.0
        tG_dnoise = 0.0
        t_omega = theta_tilde[n] * r[k]
        v0 = z[k, 3 * n] * r[k]
        for i in range(m):
            Gt_i = 0.0
            for j in range(m):
                Gt_i += Gamma_inv[i, j] * theta_tilde[j]
            tGt += theta_tilde[i] * Gt_i
            tG_thdot += Gt_i * z_dot[2 * n + i]
            tG_dnoise += Gt_i * (z_dot[2 * n + i] - dz0[2 * n + i])
        for i in range(n):
            t_omega += theta_tilde[i] * z[k, i]
            v0 += z[k, 2 * n + i] * z[k, i]
        out.V[k] = 0.5 * ePe + 0.5 * weight * tGt
        out.V_dot[k] = Pe_edot + weight * tG_thdot
        out.dissipation[k] = -0.5 * eQe
        out.mixed_term[k] = coeff * sigma0 * t_omega
        out.leakage_term[k] = scaled_by(params.sigma_mod, -weight * dot(theta_tilde, z[k, 2 * n:3 * n + 1]))
        out.noise_term[k] = Pe_dnoise + weight * tG_dnoise
        _nussbaum_terms(k, z, params, z_dot, dz0, v0, sigma0, u0, u_p0, out, params.nussbaum)


def _cached_on_disk(kernel) -> bool:
    """Whether numba's on-disk cache holds an index for ``kernel`` (then the first call loads, not compiles)."""
    try:
        return os.path.exists(kernel._cache._cache_file._index_path)
    except AttributeError:  # uncached kernels, or another numba layout
        return False


def in_jupyter_kernel() -> bool:
    """Whether this process is a Jupyter kernel (its stderr is ipykernel's stream, shown as an error in red)."""
    return type(sys.stderr).__module__.startswith("ipykernel")


def notice(text: str, end: str = "\n") -> None:
    """One line of progress: on stderr, except in a Jupyter kernel, where stderr reads as an error and stdout is used.

    Progress never fails a run: a stream whose reader has gone (``2>&1 | head -1``) is sent to the null
    device, so that nothing more is written there (nor reported as an error at exit), and the run goes on.
    """
    stream = sys.stdout if in_jupyter_kernel() else sys.stderr
    try:
        print(text, file=stream, end=end, flush=True)
    except BrokenPipeError:
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, stream.fileno())
            os.close(devnull)
        except (OSError, ValueError, AttributeError):
            pass
    except (OSError, ValueError):  # a closed stream
        pass


def announce_compile(kernel, what: str):
    """Call before a kernel's first use in a process: says in one line when compiling starts and how long it took.

    Returns a function to call once the kernel has run. Numba compiles on the
    first call in a new environment (about 2-6 s) and loads from its cache
    afterwards, silently. Where no cache folder is writable (``numba_cache.CACHE``
    is False) every new process compiles, and the line says so.
    """
    if kernel.signatures:
        return lambda: None
    cached = _cached_on_disk(kernel)
    if not cached:
        later = ("cached afterwards" if numba_cache.CACHE else
                 "no cache folder is writable, so each new process compiles again")
        notice(f"mrac_lesson: compiling {what} (first use in this environment, a few seconds; {later})")
    start = time.perf_counter()

    def done():
        elapsed = time.perf_counter() - start
        if not cached or elapsed > 2.5:  # a cache load takes about a second; more means it compiled
            notice(f"mrac_lesson: {what} ready in {elapsed:.1f} s")
    return done

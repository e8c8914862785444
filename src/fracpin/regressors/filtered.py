r"""Acceleration-free filtered regressor :math:`(W, y)` for parameter identification.

With the generalised momentum :math:`p = M(q)\\dot q = Y_p(q, \\dot q)\\,\theta`
and :math:`\beta = C(q, \\dot q)^T \\dot q - g(q) = Y_b(q, \\dot q)\\,\theta`,
the rigid-body dynamics read :math:`\tau = \\dot p - \beta`. Any linear
filter :math:`H` (here the fractional low-pass
:math:`\\lambda/(s^\alpha + \\lambda)`, one per order of a bank) therefore gives

.. math::

    y = H[\tau] = H[\\dot Y_p - Y_b]\\,\theta = W \theta,

and no joint acceleration is ever needed.

Sampling. Samples come at :math:`t_k = k\\,dt`. Over the period
:math:`[t_{k-1}, t_k]` the filter input is held constant (zero-order hold):

- :math:`\\dot Y_p \approx (Y_p(t_k) - Y_p(t_{k-1}))/dt`, exact for the mean of
  :math:`\\dot p` over the period;
- :math:`Y_b` is taken at the period's midpoint by the trapezoid
  :math:`(Y_b(t_{k-1}) + Y_b(t_k))/2`;
- the torque is the one *applied over that period*, i.e. the command
  computed at :math:`t_{k-1}` and held.

The same :class:`~fracpin.fractional.FilterBank` filters both, so
:math:`W_k \theta^* - y_k` is only the (second-order) quadrature error of the
hold: on the paper's case about :math:`10^{-8}` of :math:`|y|` at
:math:`dt = 2\\cdot10^{-4}` s. ``W_k`` and ``y_k`` refer to time :math:`t_k`.
Only regressors of the configuration are differenced, never ``q`` itself, so
continuous joints (cos/sin coordinates) need no special care.

Prefilter. For :math:`\alpha < 1`, :math:`s\,H(s)` grows like
:math:`s^{1-\alpha}` (improper), so differencing the momentum amplifies
sensor noise the more the smaller the order. A strictly proper low-pass
:math:`L(s) = (\omega_c/(s+\omega_c))^2` (:class:`~fracpin.fractional.prefilter.Prefilter`)
is applied to *both* the regressor and the torque after the fractional filter
(``W = H L[\dot Y_p - Y_b]``, ``y = H L[\tau]``; linear filters commute), so
:math:`s H L` decays for every order and :math:`W\theta^* = y` holds as
before. Its corner defaults to :math:`\omega_c = \lambda` (numerically, in
rad/s: the corner of the :math:`\alpha = 1` filter); ``prefilter=None``
turns it off (the paper's filter alone).

Armature and friction. Identified (``armature="identify"``, ``friction=...``),
they are columns of the regressors: the armature in the momentum,
:math:`p = (M + I_a)\dot q`, friction :math:`F(\dot q)` in beta
(:math:`\beta = C^T\dot q - g - F`), so friction is filtered directly, by the
same trapezoid as beta, except the Coulomb term: its period mean is the exact
mean of :math:`\sigma(\dot q)` for a velocity linear over the period
(:func:`~fracpin.regressors.joint_terms.coulomb_sign_mean`), so a zero crossing inside a
period costs no more than a smooth stretch. A known rotor inertia :math:`I_a` (``robot.armature``
with ``armature="known"``, not part of the regressors) adds
:math:`I_a \ddot q = \frac{d}{dt}(I_a \dot q)` to the torque; its filtered
value is removed from ``y`` the same way, from the velocity difference over
the period.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..fractional import FilterBank
from ..fractional.prefilter import Prefilter
from ..robots.robot import Robot, require_robot
from ..types import FloatArray
from ..validation import as_orders, as_vector, check_choice, positive_scalar
from .momentum_kernel import filter_input_columns, filter_input_matrix
from .parametrization import projector, resolve_model, selected_columns
from .regressor import Regressor


def prefilter_cutoff(prefilter: float | str | None, lam: float) -> float | None:
    r"""Return the prefilter's corner [rad/s] (``None``: no prefilter) from the option.

    Args:
        prefilter: ``"auto"`` (the corner is ``lam``), a corner [rad/s] > 0, or ``None``.
        lam: The fractional filter's :math:`\lambda`.

    Raises:
        ParameterError: Anything else.
    """
    if prefilter is None:
        return None
    if isinstance(prefilter, str):
        check_choice(prefilter, ("auto",), "prefilter")
        return float(lam)
    return positive_scalar(prefilter, "prefilter")


class FilteredRegressor:
    r"""Filtered regressor ``W`` and filtered torque ``y`` for a bank of fractional orders.

    Args:
        robot: Robot model (only its kinematics matter: ``W`` is linear in the parameters).
        parametrization: Parameters ``theta`` that ``W`` multiplies: ``None`` or
            ``"base"`` (the robot's base parameters), ``"standard"``, or any
            Parametrization.
        alphas: One fractional order or a sequence of orders, each in (0, 1].
        lam: Filter constant :math:`\\lambda` of :math:`\\lambda/(s^\alpha+\\lambda)` [1/s^alpha].
        dt: Sample period [s].
        regressor: A :class:`~fracpin.regressors.regressor.Regressor` of ``robot`` to share
            (built if ``None``).
        friction: Friction columns (``None``, ``"viscous"``, ``"coulomb"``,
            ``"viscous+coulomb"``), for the regressor built here.
        armature: ``"known"`` (removed from ``y`` as a known term) or ``"identify"``.
        filter_options: Extra keyword arguments for
            :class:`~fracpin.fractional.FilterBank` (method, tolerance...).
        prefilter: Corner :math:`\omega_c` [rad/s] of the prefilter applied to both
            ``W`` and ``y``; ``"auto"`` (default): :math:`\omega_c = \lambda`;
            ``None``: no prefilter.
        prefilter_order: Number of first-order sections of the prefilter (>= 1).

    Example:
        >>> fr = FilteredRegressor(robot, None, alphas=[1.0, 0.5], lam=120.0, dt=2e-4)
        >>> W, y = fr.update(q, v, tau_held_over_last_period)   # (2, nv, dim), (2, nv)
    """

    def __init__(
        self,
        robot: Robot,
        parametrization: Any,
        alphas: float | Sequence[float],
        lam: float,
        dt: float,
        *,
        regressor: Regressor | None = None,
        friction: str | None = None,
        armature: str = "known",
        filter_options: Mapping[str, Any] | None = None,
        prefilter: float | str | None = "auto",
        prefilter_order: int = 2,
    ) -> None:

        self.robot = require_robot(robot, "FilteredRegressor")
        self.nq = int(robot.nq)
        self.nv = int(robot.nv)
        self.alphas = as_orders(alphas)
        self.lam = positive_scalar(lam, "lam")
        self.dt = positive_scalar(dt, "dt")
        self.regressor, self.parametrization = resolve_model(
            robot, parametrization, friction=friction, armature=armature, regressor=regressor
        )
        regressor = self.regressor
        # one call sharing the kinematics when the Regressor offers it
        self._momentum_beta = getattr(
            regressor, "momentum_beta_trusted", getattr(regressor, "momentum_beta", None)
        )
        self.dim = int(self.parametrization.dim)
        self._project = projector(self.parametrization)
        options = {"shape": (self.nv, self.dim + 1), **dict(filter_options or {})}
        self.bank = FilterBank(self.alphas, self.lam, self.dt, **options)
        self.cutoff = prefilter_cutoff(prefilter, self.lam)
        self.prefilter = (
            None if self.cutoff is None else Prefilter(self.cutoff, self.dt, prefilter_order)
        )
        self._input = np.zeros((self.nv, self.dim + 1))
        # a column selection (base parameters) or a projection matrix: one compiled
        # call for the projection and the differences (momentum_kernel.filter_input_*)
        self._columns = selected_columns(self.parametrization)
        matrix = getattr(self.parametrization, "projection", None)
        self._matrix = (
            np.ascontiguousarray(matrix, dtype=float)
            if self._columns is None and isinstance(matrix, np.ndarray) and matrix.ndim == 2
            else None
        )
        self._compiled = self._momentum_beta is not None and (
            self._columns is not None or self._matrix is not None
        )
        self._last = np.zeros((self.nv, self.dim))
        self._started = False
        self._previous: FloatArray | None = None
        known = np.asarray(robot.armature, dtype=float)
        terms = regressor.terms
        self._armature = known.copy() if np.any(known) and not terms.armature else None
        self._previous_v = np.zeros(self.nv)
        self._coulomb = "coulomb" in terms.friction
        self._nrigid = regressor.nrigid
        self._correction = np.zeros((self.nv, regressor.nparams))
        self._zero_W = np.zeros((len(self.alphas), self.nv, self.dim))
        self._zero_y = np.zeros((len(self.alphas), self.nv))
        self._output = np.zeros((len(self.alphas), self.nv * (self.dim + 1)))

    @property
    def n_orders(self) -> int:
        """Number of fractional orders in the bank."""
        return len(self.alphas)

    def reset(self) -> None:
        """Put the filters back at rest and forget the previous sample."""
        self.bank.reset()
        if self.prefilter is not None:
            self.prefilter.reset()
        self._previous = None
        self._started = False

    def update(
        self, q: ArrayLike, v: ArrayLike, tau_applied: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Advance the filters to the time of this sample.

        Args:
            q: Configuration at this sample, shape (nq,).
            v: Velocity at this sample, shape (nv,) [rad/s].
            tau_applied: Torque applied (held) over the period that ends at this
                sample, shape (nv,) [N m]; ignored at the first sample.

        Returns:
            ``(W, y)`` at this sample: ``W`` of shape (n_orders, nv, dim) and
            ``y`` of shape (n_orders, nv) [N m]. Both are zero at the first
            sample (filters at rest).
        """
        q_ = as_vector(q, self.nq, "q")
        v_ = as_vector(v, self.nv, "v")
        tau = as_vector(tau_applied, self.nv, "tau_applied")
        W, y = self.update_trusted(q_, v_, tau)
        return W.copy(), y.copy()

    def update_trusted(
        self, q: FloatArray, v: FloatArray, tau_applied: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """:meth:`update` without input checks, for callers that validated already.

        ``W`` and ``y`` are views of this object's buffers, overwritten by the next call.
        """
        if self._compiled:
            return self._update_compiled(q, v, tau_applied)
        project = self._project
        if self._momentum_beta is not None:
            momentum_std, beta_std = self._momentum_beta(q, v)
        else:
            momentum_std, beta_std = self.regressor.momentum(q, v), self.regressor.beta(q, v)
        momentum = project(momentum_std)
        beta = project(beta_std)
        momentum *= 1.0 / self.dt
        beta *= 0.5
        # u = (Y_p,k - Y_p,k-1)/dt - (Y_b,k + Y_b,k-1)/2 = (Y_p/dt - Y_b/2)_k - (Y_p/dt + Y_b/2)_k-1
        previous = self._previous
        self._previous = momentum + beta
        previous_v = self._previous_v
        self._previous_v = v.copy()  # the caller may reuse its velocity buffer
        if previous is None:
            return self._restart()
        u = self._input
        head = u[:, : self.dim]
        np.subtract(momentum, beta, out=head)
        head -= previous
        if self._coulomb:
            # exact mean of the Coulomb sign over the period (linear velocity), not its trapezoid
            head += project(self._coulomb_correction(previous_v, v))
        return self._filter(v, previous_v, tau_applied)

    def outputs(self, index: int) -> tuple[FloatArray, FloatArray]:
        """``(W, y)`` of order ``index`` at the last sample: views of this object's buffer."""
        bank = self._output.reshape(len(self.alphas), self.nv, self.dim + 1)
        return bank[index, :, : self.dim], bank[index, :, self.dim]

    def _restart(self) -> tuple[FloatArray, FloatArray]:
        """First sample: filters at rest, zero outputs."""
        self.bank.reset()
        if self.prefilter is not None:
            self.prefilter.reset()
        return self._zero_W.copy(), self._zero_y.copy()

    def _filter(
        self, v: FloatArray, previous_v: FloatArray, tau_applied: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Complete the input (torque, known armature), filter it, split it into ``W, y``."""
        u = self._input
        u[:, self.dim] = tau_applied
        if self._armature is not None:
            u[:, self.dim] -= self._armature * (v - previous_v) * (1.0 / self.dt)
        out = self.bank.step_trusted(u, self._output)
        if self.prefilter is not None:
            out = self.prefilter.step_inplace(out)  # the bank's buffer, rewritten next step
        return out[..., : self.dim], out[..., self.dim]

    def _update_compiled(
        self, q: FloatArray, v: FloatArray, tau_applied: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """:meth:`update_trusted` for a column selection or a projection matrix, fewer calls.

        Bit for bit the numpy path for a column selection; a projection matrix
        sums in another order (rounding).
        """
        assert self._momentum_beta is not None
        momentum, beta = self._momentum_beta(q, v)
        first = not self._started
        head, inv_dt = self._input[:, : self.dim], 1.0 / self.dt
        if self._columns is not None:
            filter_input_columns(momentum, beta, self._columns, inv_dt, self._last, head, first)
        else:
            assert self._matrix is not None
            filter_input_matrix(momentum, beta, self._matrix, inv_dt, self._last, head, first)
        previous_v = self._previous_v
        self._previous_v = v.copy()
        if first:
            self._started = True
            return self._restart()
        if self._coulomb:  # the exact period mean of the Coulomb sign, as the numpy path
            head += self._project(self._coulomb_correction(previous_v, v))
        return self._filter(v, previous_v, tau_applied)

    def _coulomb_correction(self, previous_v: FloatArray, v: FloatArray) -> FloatArray:
        """Standard columns of the Coulomb period mean minus its trapezoid (rigid ones zero)."""
        correction = self._correction
        correction[:, self._nrigid :] = self.regressor.terms.period_correction(previous_v, v)
        return correction


__all__ = [
    "FilteredRegressor",
]

r"""What the adaptive controllers share: parametrization, estimate, regressor, Lyapunov function.

Both adaptive laws apply the Slotine–Li torque

.. math::

    \tau = Y(q, \dot q, \dot q_r, \ddot q_r)\,\hat\theta - K_D s

with :math:`Y` projected onto the chosen parametrization, and both are
analysed with :math:`V = \tfrac12 s^T M s + \tfrac12 \tilde\theta^T P^{-1}
\tilde\theta`, :math:`\tilde\theta = \hat\theta - \theta^*`. The mass matrix
in :math:`V` is the *plant's*, :math:`s^T M s = s^T Y_p(q, s)\,\theta^*`
(momentum regressor), so ``V`` needs only the true parameters, not the plant.

Friction and armature. With ``friction=...`` and/or ``armature="identify"``
they are parameters like the rigid-body ones: columns of every regressor
(:mod:`fracpin.regressors.joint_terms`), regrouped into the base parameters, adapted by
the same law. A known rotor inertia :math:`I_a` (``robot.armature`` with
``armature="known"``) is not in the regressors; the controllers add the known
term :math:`I_a \ddot q_r` to the torque and :math:`s^T I_a s` to
:math:`s^T M s`. :meth:`AdaptiveControllerBase.predict` gives the torque the
current estimate predicts for any motion (feedforward, validation).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import FracpinError, ParameterError, SimulationDiverged
from ..regressors.parametrization import (
    StandardParameters,
    projector,
    resolve_model,
    selected_columns,
)
from ..regressors.regressor import Regressor
from ..robots.robot import Robot, require_robot
from ..types import Diagnostics, FloatArray
from ..validation import as_gain, as_vector, positive_scalar
from .natural_gain import NaturalGain
from .sampling import closed_loop_rate, period_hint, warn_if_coarse
from .tracking import SlidingSurface, TrackingState, feedback_torque


class AdaptiveControllerBase:
    r"""State and helpers common to :class:`SlotineLiController` and the composite controller.

    Args:
        robot: The controller's model (kinematics, and parameters for ``theta0=None``).
        Lambda: Sliding-surface gain [1/s].
        KD: Damping gain [N m s/rad].
        Gamma: Adaptation gain :math:`\Gamma`, SPD of size ``dim``.
        parametrization: See :func:`resolve_parametrization`.
        theta0: Initial estimate, shape (dim,) (``None``: the model's own parameters).
        theta_true: True parameters, shape (dim,), for the ``theta_error`` and ``V``
            diagnostics only (never used by the control law).
        dt: Control period [s].
        friction: Friction parameters: ``None``, ``"viscous"``, ``"coulomb"`` or
            ``"viscous+coulomb"`` (``"+offset"``: a constant torque per joint).
        armature: ``"known"`` (``robot.armature`` as a known term) or
            ``"identify"`` (one parameter per joint, started at ``robot.armature``).
    """

    def __init__(
        self,
        robot: Robot,
        Lambda: ArrayLike,
        KD: ArrayLike,
        Gamma: ArrayLike,
        *,
        parametrization: Any = None,
        theta0: ArrayLike | None = None,
        theta_true: ArrayLike | None = None,
        dt: float,
        friction: str | None = None,
        armature: str = "known",
    ) -> None:
        self.robot = require_robot(robot, type(self).__name__)
        self.nv = int(robot.nv)
        self.surface = SlidingSurface(robot, Lambda)
        self.Lambda = self.surface.Lambda
        self.KD = as_gain(KD, self.nv, "KD")
        self.dt = positive_scalar(dt, "dt")
        warn_if_coarse(self.KD, robot, self.dt, type(self).__name__)
        self.regressor: Regressor
        self.regressor, self.parametrization = resolve_model(
            robot, parametrization, friction=friction, armature=armature
        )
        self.dim = int(self.parametrization.dim)
        self.project = projector(self.parametrization)
        # base parameters: the Slotine–Li regressor's columns by one flat gather (take),
        # transposed so that the result is laid out as Y[:, columns] (the same products)
        columns = selected_columns(self.parametrization)
        self._gather = (
            None
            if columns is None
            else columns[:, None] + self.regressor.nparams * np.arange(self.nv)[None, :]
        )
        self.Gamma = as_gain(Gamma, self.dim, "Gamma")
        if theta0 is None:
            # the model's own parameters (armature too, when identified); friction: zero
            start = self.parametrization.from_standard(self.regressor.standard_parameters())
            self.theta0 = np.asarray(start, dtype=float).copy()
        else:
            self.theta0 = as_vector(theta0, self.dim, "theta0").copy()
        self.theta_true = (
            None if theta_true is None else as_vector(theta_true, self.dim, "theta_true").copy()
        )
        self._theta = self.theta0.copy()
        self._last: Diagnostics = {}
        known = np.asarray(getattr(robot, "armature", np.zeros(self.nv)), dtype=float)
        identified = self.regressor.terms.armature
        self.armature: FloatArray | None = (
            known.copy() if np.any(known) and not identified else None
        )
        self._KD = np.ascontiguousarray(self.KD)
        self._armature_or_none = np.zeros(0) if self.armature is None else self.armature.copy()

    @property
    def friction(self) -> str | None:
        """The friction kinds identified (``"viscous+coulomb"``...), or ``None``."""
        return self.regressor.terms.options()["friction"]

    @property
    def parameter_names(self) -> list[str]:
        """Name of every parameter of ``theta`` (rigid-body, then friction and armature)."""
        return list(self.parametrization.names)

    @property
    def theta(self) -> FloatArray:
        r"""Current estimate :math:`\hat\theta` (a copy), shape (dim,)."""
        return self._theta.copy()

    @property
    def diagnostics(self) -> Diagnostics:
        """Quantities of the last step (see :mod:`fracpin.types`)."""
        return dict(self._last)

    def reset(self) -> None:
        """Return the estimate to ``theta0`` and forget the last step."""
        self._theta = self.theta0.copy()
        self._last = {}

    def predict(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> FloatArray:
        r"""Return the torque the current estimate predicts for a motion [N m].

        :math:`\hat\tau = Y(q, v, a)\,\hat\theta + I_a a` (the known armature,
        if any): rigid body, and friction and armature when identified. No
        feedback term; the controller's state does not change.

        Args:
            q: Configuration ``(nq,)``.
            v: Velocity ``(nv,)`` [rad/s].
            a: Acceleration ``(nv,)`` [rad/s^2].

        Returns:
            The torque ``(nv,)``.
        """
        Y = self.project(self.regressor.torque(q, v, a))
        tau = Y @ self._theta
        if self.armature is not None:
            tau += self.armature * np.asarray(a, dtype=float)
        return np.asarray(tau, dtype=float)

    def predict_acceleration(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> FloatArray | None:
        r"""Return the acceleration the current estimate predicts under ``tau`` [rad/s^2].

        :math:`\hat M^{-1}(\tau - \hat h)` with :math:`\hat M e_j = Y(q, 0, e_j)\hat\theta
        - Y(q, 0, 0)\hat\theta` and :math:`\hat h = Y(q, v, 0)\hat\theta` (friction and
        armature included when identified; plus the known armature): the forward
        dynamics of the estimate, :meth:`predict`'s inverse. ``nv + 2`` regressor calls.

        Returns:
            The acceleration ``(nv,)``, or None when :math:`\hat M` is not positive
            definite (an estimate far from any arm).
        """
        zero = np.zeros(self.nv)
        theta = self._theta
        gravity = self.project(self.regressor.torque(q, zero, zero)) @ theta
        columns = np.eye(self.nv)
        M = np.empty((self.nv, self.nv))
        for j in range(self.nv):
            M[:, j] = self.project(self.regressor.torque(q, zero, columns[j])) @ theta - gravity
        if self.armature is not None:
            M[np.diag_indices(self.nv)] += self.armature
        bias = self.project(self.regressor.torque(q, v, zero)) @ theta
        try:
            factor = np.linalg.cholesky(0.5 * (M + M.T))
        except np.linalg.LinAlgError:
            return None
        rhs = np.asarray(tau, dtype=float) - bias
        return np.asarray(np.linalg.solve(factor.T, np.linalg.solve(factor, rhs)), dtype=float)

    def sl_regressor(self, ref: TrackingState) -> FloatArray:
        r"""Slotine–Li regressor :math:`Y(q, \dot q, \dot q_r, \ddot q_r)`, shape (nv, dim).

        Valid until the next call: the standard regressor is the
        :class:`~fracpin.regressors.regressor.Regressor`'s own buffer (the
        gather and the projection copy it; a custom ``project`` may not).
        """
        Y = self.regressor.slotine_li_trusted(ref.q, ref.v, ref.v_r, ref.a_r, ref.halves)
        if self._gather is not None:
            return Y.take(self._gather).T  # = Y[:, columns] (Fortran order), faster
        return self.project(Y)

    def torque(self, Y: FloatArray, ref: TrackingState, t: float) -> FloatArray:
        r"""Return :math:`Y\hat\theta + I_a \ddot q_r - K_D s` [N m].

        Raises:
            SimulationDiverged: The torque or the estimate is not finite (the
                loop diverged); the message says when and what to change
                (:func:`~fracpin.controllers.sampling.period_hint`).
        """
        tau = np.empty(self.nv)
        try:  # one compiled pass (float64 vectors: the controller's own arrays)
            finite = feedback_torque(
                Y, self._theta, self._KD, ref.s, ref.a_r, self._armature_or_none, tau
            )
        except TypeError:  # another layout or type: numpy
            tau = Y @ self._theta - self.KD @ ref.s
            if self.armature is not None:
                tau += self.armature * ref.a_r
            finite = bool(tau @ tau < math.inf and self._theta @ self._theta < math.inf)
        if not finite:
            self._diverged(t, ref, tau)
        return np.asarray(tau, dtype=float)

    def _diverged(self, t: float, ref: TrackingState, tau: FloatArray) -> None:
        """Raise :class:`SimulationDiverged` for a non-finite torque or estimate at ``t``."""
        rate = None
        if np.all(np.isfinite(ref.q)):
            try:
                rate = closed_loop_rate(self.KD, [self.robot.mass_matrix(ref.q)])
            except (FracpinError, ValueError):
                rate = None
        hint = period_hint(rate, self.dt, int(getattr(self, "delay", 0)))
        what = "torque" if not np.all(np.isfinite(tau)) else "parameter estimate"
        raise SimulationDiverged(
            f"the control loop diverged at t = {t:.6g} s: the {what} is not finite"
            f" (|s| = {float(np.linalg.norm(ref.s)):.3g}); {hint}",
            time=t,
            state_norm=float(np.sqrt(ref.q @ ref.q + ref.v @ ref.v)),
            hint=hint,
            result=None,
        )

    def natural_gain(self, R: FloatArray | None = None) -> NaturalGain:
        """Return the :class:`~fracpin.controllers.natural_gain.NaturalGain` of this controller.

        Args:
            R: Weight of the identification error (``None``: identity).

        Raises:
            ParameterError: The parametrization is not the standard one, or
                ``theta0`` is not strictly physically consistent.
        """
        if not isinstance(self.parametrization, StandardParameters):
            raise ParameterError(
                "gain='natural' keeps each body's pseudo-inertia positive definite, so it needs"
                " the 10 standard parameters of every body: pass parametrization='standard'"
                f" (got {self.parametrization!r})",
                name="parametrization",
                value=self.parametrization,
                expected="'standard'",
            )
        names = self.parametrization.names[10 * self.robot.nbodies :]
        adaptation = NaturalGain(
            self.Gamma,
            self.robot.nbodies,
            self.dt,
            signed=[name.endswith(".offset") for name in names],
            R=R,
        )
        adaptation.check(self.theta0)
        return adaptation

    def record(
        self,
        ref: TrackingState,
        P_inv: FloatArray | Callable[[FloatArray, FloatArray], float],
        **extra: FloatArray | float,
    ) -> None:
        """Store the diagnostics of this step (with ``theta_error`` and ``V`` if known).

        ``P_inv`` is the metric of ``V``'s parameter term, or a divergence
        ``D(theta_true, theta)`` (the natural law's Bregman divergence).
        """
        last: Diagnostics = {"e": ref.e, "s": ref.s, **extra}
        if self.theta_true is not None:
            error = self._theta - self.theta_true
            Y_p = self.project(self.regressor.momentum_trusted(ref.q, ref.s))  # ref is checked
            kinetic = float(ref.s @ (Y_p @ self.theta_true))
            if self.armature is not None:
                kinetic += float(ref.s @ (self.armature * ref.s))
            last["theta_error"] = error
            if callable(P_inv):
                last["V"] = 0.5 * kinetic + P_inv(self.theta_true, self._theta)
            else:
                last["V"] = 0.5 * kinetic + 0.5 * float(error @ P_inv @ error)
        self._last = last


__all__ = ["AdaptiveControllerBase"]

r"""Fractional-order composite adaptive controller (eq. 26).

.. math::

    \tau = Y\hat\theta - K_D s,\qquad
    \dot{\hat\theta} = -P\,[\,Y^T s + W^T R\, e_i\,],\qquad e_i = W\hat\theta - y,

where :math:`(W, y)` is the acceleration-free filtered regressor of
:class:`~fracpin.regressors.filtered.FilteredRegressor` with the fractional
low-pass :math:`\lambda_f/(s^\alpha + \lambda_f)`. The identification term is
integrated implicitly (:class:`~fracpin.controllers.gain.AdaptationGain`), so the
update is stable for any gain and ``dt``.

Why the law is stable, and why switching the order keeps it so. Each order's
filter is linear and is applied to both sides of :math:`\tau = \dot p - \beta`,
so every order of the bank satisfies :math:`W_j\theta^* = y_j` and therefore
:math:`e_i = W_j\tilde\theta` whatever order :math:`j` is used. With the
plant :math:`M\dot s + C s = Y\tilde\theta - K_D s` and
:math:`V = \tfrac12 s^T M s + \tfrac12\tilde\theta^T\Gamma^{-1}\tilde\theta`
(constant gain, :math:`\dot M - 2C` skew),

.. math::

    \dot V = -s^T K_D s - \tilde\theta^T W_j^T R W_j\tilde\theta
           = -s^T K_D s - e_i^T R e_i \le 0

for every :math:`j`. The same :math:`V` decreases along every mode of the
switched system, i.e. it is a *common* Lyapunov function, so any switching
signal :math:`j(t)` (in particular the PE-driven one of
:class:`~fracpin.controllers.order_selection.OrderSelector`) keeps
:math:`s \in L_2 \cap L_\infty`, :math:`\tilde\theta` bounded and
:math:`s \to 0`. For the least-squares gain,
:math:`V = \tfrac12 s^T M s + \tfrac12\tilde\theta^T P^{-1}\tilde\theta` and
:math:`\dot V = -s^T K_D s - \tfrac12 e_i^T R e_i` (no forgetting), again for
every :math:`j`. The dwell time is not needed for stability; it only avoids
chattering between orders of nearly equal excitation.

What the implementation adds, and where it stands with respect to this
argument. (1) The prefilter :math:`L` of
:class:`~fracpin.regressors.filtered.FilteredRegressor` is applied to both
sides, so :math:`W_j\theta^* = y_j` and the argument are unchanged. (2) The
law is integrated by the midpoint scheme of
:class:`~fracpin.controllers.gain.AdaptationGain`: each step is the exact flow
of the continuous law for the data frozen at the period's midpoint, whose
average still satisfies :math:`\bar W\theta^* = \bar y`, so the
identification part contracts :math:`\tilde\theta^T\Gamma^{-1}\tilde\theta`
for every gain and ``dt``. (3) The order is chosen by excitation against
the residual each order carries (:class:`~fracpin.controllers.order_selection.OrderSelector`),
a switching signal like any other. (4) Under sensor noise the regressor is
noisy while ``y`` (the applied torque) is exact: least squares is then an
errors-in-variables problem, biased however long it runs. Instrumental
variables (Gautier's IDIM-IV: the regressor of the desired motion as the
instrument) remove that bias offline, but the law
:math:`\dot{\hat\theta} = -P Z^T(W\hat\theta - y)` has :math:`Z^T W` not
symmetric, so :math:`\dot V` loses its sign: it is not used online (the
prefilter, which lowers the noise bandwidth, is).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError
from ..regressors.filtered import FilteredRegressor
from ..robots.robot import Robot
from ..types import FloatArray
from ..validation import (
    as_gain,
    as_orders,
    as_vector,
    check_choice,
    check_order,
    finite_scalar,
    positive_scalar,
)
from .adaptive_base import AdaptiveControllerBase
from .fused_step import FusedStep
from .gain import GAIN_KINDS, AdaptationGain
from .natural_gain import NaturalGain
from .order_selection import OrderSelector
from .state_prediction import StatePredictor
from .torque_history import TorqueHistory
from .tracking import TrackingState


class CompositeAdaptiveController(AdaptiveControllerBase):
    r"""Composite adaptive controller with a fractional filter (one order or a bank).

    Args:
        robot: The controller's model (kinematics; its parameters for ``theta0=None``).
        Lambda: Sliding-surface gain :math:`\Lambda` [1/s].
        KD: Damping gain :math:`K_D` [N m s/rad].
        Gamma: Adaptation gain :math:`\Gamma` (constant gain, or :math:`P(0)`).
        lam_f: Filter constant :math:`\lambda_f` [1/s^alpha].
        alpha: One fractional order in (0, 1] (default 1: Slotine and Li 1989).
        alphas: A bank of orders, chosen online by persistent excitation
            (give ``alpha`` or ``alphas``, not both).
        dt: Control period [s]; ``update`` must be called every ``dt``.
        R: Weight of the identification error (SPD, size nv; default identity).
        gain: ``"least_squares"`` (default; Slotine and Li's
            :math:`\tfrac{d}{dt}P^{-1} = W^T R W`, from :math:`P(0) = \Gamma`) or
            ``"constant"`` (:math:`P = \Gamma`, the paper's choice). Least squares is the
            default, in the library and in ``fracpin simulate``, because it converges
            fast whatever the scale of :math:`\Gamma` (on the paper's case all four
            parameters within 0.5 % by 1 s), while the constant gain converges slowly
            and non-monotonically in :math:`\Gamma` (in the high-gain regime a larger
            :math:`\Gamma` converges slower; after 10 s θ1 is still ~40 % off at α = 1).
            ``"natural"``: the log-det metric of Lee, Wensing and Park (2018) in place of
            :math:`P^{-1}` (:class:`~fracpin.controllers.natural_gain.NaturalGain`): every
            body's pseudo-inertia stays positive definite, friction and armature >= 0.
            Needs ``parametrization="standard"`` and a consistent ``theta0``; body
            :math:`i`'s gain is the mean diagonal of :math:`\Gamma` over its 10 columns;
            ``forgetting``, ``gain_bound`` and ``integration`` do not apply.
        forgetting: Bounded-gain forgetting rate [1/s] (least squares; 0: off).
        gain_bound: Bound on :math:`\operatorname{tr}P` with forgetting
            (default :math:`\operatorname{tr}\Gamma`).
        parametrization: ``None`` (base parameters), ``"standard"`` or any Parametrization.
        theta0: Initial estimate (``None``: the model's own parameters).
        theta_true: True parameters, for the ``theta_error`` and ``V`` diagnostics only.
        dwell_time: Shortest time between two changes of order [s].
        pe_forgetting: Forgetting rate of the PE information matrices [1/s].
        filter_options: Extra keyword arguments for the :class:`~fracpin.fractional.FilterBank`.
        prefilter: Corner of the prefilter of ``W`` and ``y`` [rad/s]: ``"auto"``
            (:math:`\lambda_f`), a value, or ``None`` (the paper's filter alone).
        order_criterion: How the bank's order is chosen: ``"noise"`` (excitation
            against the residual each order carries) or ``"excitation"`` (raw PE).
        integration: Adaptation step: ``"midpoint"`` (second order) or
            ``"implicit_euler"`` (first order).
        friction: Friction parameters to identify: ``None``, ``"viscous"``,
            ``"coulomb"``, ``"viscous+coulomb"`` (``"+offset"``: a constant per joint).
        armature: ``"known"`` or ``"identify"`` (rotor inertias as parameters).
        delay: Delay [samples] of the measured state given to :meth:`update`,
            known to the model (e.g. ``fp.sensors.Sensor(delay=...)``): the
            filters pair each state with the torque applied over the period that
            ended at its sample (:class:`~fracpin.controllers.torque_history.TorqueHistory`).
        predict_state: With a delay, the tracking law and the adaptation's
            tracking term use the state predicted now from the late one and the
            torques held since (:class:`~fracpin.controllers.state_prediction.StatePredictor`,
            with the estimate's dynamics, :meth:`predict_acceleration`). Off by
            default: it can destabilise a light-wristed arm early on (see that
            module for what it does on UR5 and Panda).

    Example:
        >>> ctrl = CompositeAdaptiveController(
        ...     robot, Lambda=20.0, KD=300.0, Gamma=1.0, lam_f=120.0, alphas=[1.0, 0.7, 0.5],
        ...     dt=2e-4, gain="least_squares")
        >>> tau = ctrl.update(t, q, v, q_d, v_d, a_d)
        >>> ctrl.diagnostics["alpha"], ctrl.diagnostics["pe"]
    """

    def __init__(
        self,
        robot: Robot,
        Lambda: ArrayLike,
        KD: ArrayLike,
        Gamma: ArrayLike,
        lam_f: float,
        alpha: float | None = None,
        alphas: Sequence[float] | None = None,
        *,
        dt: float,
        R: ArrayLike | None = None,
        gain: str = "least_squares",
        forgetting: float = 0.0,
        gain_bound: float | None = None,
        parametrization: Any = None,
        theta0: ArrayLike | None = None,
        theta_true: ArrayLike | None = None,
        dwell_time: float = 0.5,
        pe_forgetting: float = 1.0,
        filter_options: Mapping[str, Any] | None = None,
        prefilter: float | str | None = "auto",
        order_criterion: str = "noise",
        integration: str = "midpoint",
        friction: str | None = None,
        armature: str = "known",
        delay: int = 0,
        predict_state: bool = False,
    ) -> None:
        super().__init__(
            robot,
            Lambda,
            KD,
            Gamma,
            parametrization=parametrization,
            theta0=theta0,
            theta_true=theta_true,
            dt=dt,
            friction=friction,
            armature=armature,
        )
        if alpha is not None and alphas is not None:
            raise ParameterError(
                "give either alpha (one order) or alphas (a bank), not both",
                name="alphas",
                value=alphas,
                expected="alpha or alphas",
            )
        orders: float | Sequence[float] = 1.0
        if alpha is not None:
            orders = check_order(alpha, "alpha")
        elif alphas is not None:
            orders = as_orders(alphas, "alphas")
        self.lam_f = positive_scalar(lam_f, "lam_f")
        self.R = np.eye(self.nv) if R is None else as_gain(R, self.nv, "R")
        self._R_is_identity = bool(np.array_equal(self.R, np.eye(self.nv)))
        check_choice(gain, (*GAIN_KINDS, "natural"), "gain")
        self.adaptation: AdaptationGain | NaturalGain
        if gain == "natural":
            self.adaptation = self.natural_gain(None if self._R_is_identity else self.R)
        else:
            self.adaptation = AdaptationGain(
                self.Gamma,
                gain,
                self.dt,
                R=None if self._R_is_identity else self.R,
                forgetting=forgetting,
                gain_bound=gain_bound,
                integration=integration,
            )
        self.gain = gain
        self.filtered = FilteredRegressor(
            robot,
            self.parametrization,
            orders,
            self.lam_f,
            self.dt,
            regressor=self.regressor,
            filter_options=filter_options,
            prefilter=prefilter,
        )
        self.alphas = list(self.filtered.alphas)
        self.selector = OrderSelector(
            self.alphas,
            self.dim,
            self.dt,
            dwell_time=dwell_time,
            pe_forgetting=pe_forgetting,
            criterion=order_criterion,
        )
        self.history = TorqueHistory(self.nv, delay)
        self.delay = self.history.delay
        self.predictor = (
            StatePredictor(robot, self.dt, self.predict_acceleration)
            if self.delay and predict_state
            else None
        )
        self._no_torque = np.zeros(self.nv)
        self._fused = FusedStep(self)

    def __repr__(self) -> str:
        return (
            f"CompositeAdaptiveController({self.robot.name!r}, dim={self.dim},"
            f" alphas={self.alphas}, gain={self.gain!r}, dt={self.dt:g})"
        )

    @property
    def P(self) -> FloatArray:
        """Current adaptation gain :math:`P` (computed from :math:`P^{-1}`)."""
        return np.asarray(np.linalg.inv(self.adaptation.P_inv), dtype=float)

    @property
    def alpha(self) -> float:
        """Fractional order in use."""
        return self.selector.alpha

    def reset(self) -> None:
        r"""Back to ``theta0``, :math:`P = \Gamma`, filters at rest, first order."""
        super().reset()
        self.adaptation.reset()
        self.filtered.reset()
        self.selector.reset()
        self.history.reset()

    def notify_applied_torque(self, tau: ArrayLike) -> None:
        """Record the torque actually held from the last update to the next sample.

        Part of the controller protocol (:class:`~fracpin.types.TorqueFeedback`):
        :func:`~fracpin.simulate` calls it after every update with the torque
        the plant applied (after saturation); a loop on hardware calls it with
        what the drives report. Without it, the filters take the command.

        Args:
            tau: Torque applied over the coming period, shape (nv,) [N m].

        Raises:
            DimensionError: ``tau`` is not of shape (nv,).
            ParameterError: Called before the first :meth:`update`.
        """
        self.history.replace_last(tau)

    def update(
        self,
        t: float,
        q: ArrayLike,
        v: ArrayLike,
        q_d: ArrayLike,
        v_d: ArrayLike,
        a_d: ArrayLike,
    ) -> FloatArray:
        """Filter, pick the order, advance the estimate, return the torque [N m].

        See :class:`~fracpin.types.Controller`.
        """
        if not (type(t) is float and math.isfinite(t)):
            t = finite_scalar(t, "t")
        held = self.history.held_since() if self.predictor is not None else None
        if held:  # late state: the tracking law takes it now, the filters as measured
            q_m, v_m = as_vector(q, self.surface.nq, "q"), as_vector(v, self.nv, "v")
            q_now, v_now = self.predictor.predict(q_m, v_m, held)  # type: ignore[union-attr]
            ref = self.surface(q_now, v_now, q_d, v_d, a_d)
        else:
            ref = self.surface(q, v, q_d, v_d, a_d)
            q_m, v_m = ref.q, ref.v
        Y = self.sl_regressor(ref)
        fused = self._fused
        if fused.available and fused.ready():  # the same kernels in one call (fused_step)
            tau = fused(ref, Y, Y.T @ ref.s, t)
            index = self.selector.index
            W, y = self.filtered.outputs(index)
        else:
            tau, W, y, index = self._staged_step(t, ref, Y, q_m, v_m)
        theta = self._theta
        self.history.push(tau)
        e_i = self.adaptation.residual  # W theta - y, when a compiled implicit step ran
        self.record(
            ref,
            self.adaptation.divergence
            if isinstance(self.adaptation, NaturalGain)
            else self.adaptation.P_inv,
            e_i=e_i.copy() if e_i.size else W @ theta - y,
            pe=self.selector.pe.copy(),
            alpha=self.alphas[index],
            order_index=float(index),
        )
        return tau

    def _staged_step(
        self, t: float, ref: TrackingState, Y: FloatArray, q_m: FloatArray, v_m: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray, int]:
        """Filters, order selection, adaptation and torque, object by object.

        Returns:
            ``(tau, W, y)`` of the order in use, and its index.
        """
        tau_prev = self.history.paired()
        if tau_prev is None:  # no torque yet for this (delayed) sample: restart the filters
            self.filtered.reset()
            tau_prev = self._no_torque
        W_all, y_all = self.filtered.update_trusted(q_m, v_m, tau_prev)
        residual = None
        selector = self.selector
        if len(self.alphas) > 1 and selector.criterion == "noise" and selector.samples_next():
            residual = np.einsum("jnd,d->jn", W_all, self._theta) - y_all  # a priori
        index = selector.update(t, W_all, residual)
        W = W_all[index]
        y = y_all[index]
        self._theta = self.adaptation.step(self._theta, Y.T @ ref.s, W, y)
        return self.torque(Y, ref, t), W, y, index


__all__ = ["CompositeAdaptiveController"]

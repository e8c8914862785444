r"""Joint sensors: seeded noise, encoder quantization, a delay in samples, velocity by differences.

:class:`Sensor` turns the plant's true state at each control sample into what
the controller measures:

1. position :math:`\tilde q = \operatorname{quant}(q \oplus n_q)`, with Gaussian
   noise :math:`n_q \sim \mathcal N(0, \sigma_q^2)` in the joint's tangent space
   and rounding to the encoder resolution ``quantization`` [rad or m a count]
   (of the angle, for continuous joints);
2. velocity: ``"measured"``, :math:`\tilde v = v + n_v`,
   :math:`n_v \sim \mathcal N(0, \sigma_v^2)`; or ``"differentiated"``, the
   backward difference :math:`(\tilde q_k \ominus \tilde q_{k-1})/dt` of the
   measured positions (arms that only have encoders; zero at the first sample);
3. a delay of ``delay`` whole samples: the controller gets at :math:`t_k` what
   was measured at :math:`t_{k-d}` (before :math:`t_0`, the first measurement).

The noise comes from ``numpy.random.default_rng(seed)``, restarted by
:meth:`Sensor.reset`, so a seeded sensor gives bit-identical runs. A
controller that knows the delay pairs each delayed state with the torque that
produced it: :class:`~fracpin.CompositeAdaptiveController` ``(..., delay=d)``.

Example:
    >>> sensor = Sensor(noise_q=1e-4, noise_v=1e-3, delay=1, seed=0)
    >>> result = fp.simulate(model, ctrl, traj, duration=5.0, dt=1e-3, plant=plant,
    ...                      sensor=sensor)
    >>> result.extras["q_measured"]
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError
from ..types import FloatArray, JointState, RobotLike
from ..validation import as_float, check_choice, check_count, positive_scalar
from .plant import joint_values


class Sensor:
    r"""Joint position and velocity sensing with noise, quantization, delay.

    Args:
        noise_q: Standard deviation of the position noise :math:`\sigma_q`
            [rad or m], a scalar or one a joint.
        noise_v: Standard deviation of the velocity noise :math:`\sigma_v`
            [rad/s or m/s] (``velocity="measured"`` only).
        delay: Delay of the measurements, in whole control samples (>= 0).
        quantization: Encoder resolution [rad or m a count], a scalar or one a
            joint; ``None``: none.
        velocity: ``"measured"`` (a velocity sensor) or ``"differentiated"``
            (from the measured positions).
        seed: Seed of the noise (``numpy.random.default_rng``).

    Raises:
        ParameterError: A negative value, a delay that is not a whole number,
            velocity noise with differentiated velocity.
    """

    def __init__(
        self,
        noise_q: ArrayLike = 0.0,
        noise_v: ArrayLike = 0.0,
        delay: int = 0,
        quantization: ArrayLike | None = None,
        velocity: str = "measured",
        seed: int = 0,
    ) -> None:
        self.velocity = check_choice(velocity, ("measured", "differentiated"), "velocity")
        self.delay = check_count(delay, "delay")
        self.seed = check_count(seed, "seed")
        self._noise_q = _scalar_or_vector(noise_q, "noise_q")
        self._noise_v = _scalar_or_vector(noise_v, "noise_v")
        self._quantization = (
            None
            if quantization is None
            else _scalar_or_vector(quantization, "quantization", positive=True)
        )
        if self.velocity == "differentiated" and np.any(self._noise_v):
            raise ParameterError(
                "noise_v has no meaning with velocity='differentiated' (the velocity comes from"
                " the noisy positions): give noise_q only",
                name="noise_v", value=noise_v, expected="0 with differentiated velocity",
            )  # fmt: skip
        self._robot: RobotLike | None = None
        self._rng = np.random.default_rng(self.seed)
        self._queue: deque[JointState] = deque()
        self._previous_q: FloatArray | None = None
        self._dt = 1.0

    def __repr__(self) -> str:
        return (
            f"Sensor(noise_q={self._noise_q.tolist()}, noise_v={self._noise_v.tolist()},"
            f" delay={self.delay}, quantization="
            f"{None if self._quantization is None else self._quantization.tolist()},"
            f" velocity={self.velocity!r}, seed={self.seed})"
        )

    @property
    def is_ideal(self) -> bool:
        """True when the sensor passes the true state through unchanged."""
        return (
            self.delay == 0 and self._quantization is None and self.velocity == "measured"
            and not np.any(self._noise_q) and not np.any(self._noise_v)
        )  # fmt: skip

    def reset(self, robot: RobotLike, q: ArrayLike, v: ArrayLike, dt: float) -> None:
        """Start a run: the noise restarts from ``seed``, the delay line holds nothing.

        Args:
            robot: The robot measured (its ``integrate``/``difference`` and ``nv``).
            q: Initial configuration (nq,) (before :math:`t_0` the robot rests there).
            v: Initial velocity (nv,).
            dt: Control period [s] (for differentiated velocity).
        """
        nv = int(robot.nv)
        self._robot = robot
        self._dt = positive_scalar(dt, "dt")
        self._sigma_q = joint_values(self._noise_q, nv, "noise_q")
        self._sigma_v = joint_values(self._noise_v, nv, "noise_v")
        self._step = (
            None if self._quantization is None
            else joint_values(self._quantization, nv, "quantization")
        )  # fmt: skip
        self._vector_space = int(robot.nq) == nv
        neutral = getattr(robot, "neutral", None)
        # encoders count from the joint's zero; a robot without neutral() counts from q0
        self._zero = np.asarray(neutral() if callable(neutral) else q, dtype=float).copy()
        self._rng = np.random.default_rng(self.seed)
        self._queue = deque()
        self._previous_q = None

    def measure(self, q: ArrayLike, v: ArrayLike) -> JointState:
        """What the controller gets at this sample from the true state ``(q, v)``.

        Args:
            q: True configuration now, shape (nq,).
            v: True velocity now, shape (nv,).

        Returns:
            The measurement of ``delay`` samples ago (new arrays).

        Raises:
            ParameterError: :meth:`reset` was not called.
        """
        robot = self._robot
        if robot is None:
            raise ParameterError(
                "call Sensor.reset(robot, q0, v0, dt) before measure (simulate does it)",
                name="sensor", value=self, expected="reset first",
            )  # fmt: skip
        q_true = np.asarray(q, dtype=float)
        noise = (
            self._sigma_q * self._rng.standard_normal(self._sigma_q.size)
            if np.any(self._sigma_q) else None
        )  # fmt: skip
        q_meas = self._position(robot, q_true, noise)
        if self.velocity == "measured":
            v_meas = np.array(v, dtype=float)
            if np.any(self._sigma_v):
                v_meas += self._sigma_v * self._rng.standard_normal(self._sigma_v.size)
        elif self._previous_q is None:
            v_meas = np.zeros(self._sigma_v.size)
        else:
            v_meas = np.asarray(robot.difference(self._previous_q, q_meas), dtype=float) / self._dt
        self._previous_q = q_meas
        queue = self._queue
        queue.append(JointState(q_meas, v_meas))
        if len(queue) > self.delay + 1:
            queue.popleft()
        oldest = queue[0]
        return JointState(oldest.q.copy(), oldest.v.copy())

    def _position(self, robot: RobotLike, q: FloatArray, noise: FloatArray | None) -> FloatArray:
        step = self._step
        if self._vector_space:
            q_meas = q if noise is None else q + noise
            return q_meas.copy() if step is None else np.round(q_meas / step) * step
        if step is None:
            return q.copy() if noise is None else np.asarray(robot.integrate(q, noise), dtype=float)
        counts = np.asarray(robot.difference(self._zero, q), dtype=float)
        if noise is not None:
            counts = counts + noise
        return np.asarray(robot.integrate(self._zero, np.round(counts / step) * step), dtype=float)

    def describe(self) -> dict[str, Any]:
        """The sensor's settings, JSON-able (recorded in a run's metadata)."""
        return {
            "noise_q": self._noise_q.tolist(),
            "noise_v": self._noise_v.tolist(),
            "delay": self.delay,
            "quantization": None if self._quantization is None else self._quantization.tolist(),
            "velocity": self.velocity,
            "seed": self.seed,
        }


def _scalar_or_vector(value: ArrayLike, name: str, positive: bool = False) -> FloatArray:
    """A scalar or 1-D array of finite values >= 0 (> 0 if ``positive``), checked."""
    array = np.array(as_float(value, name), dtype=float)
    bad = array <= 0.0 if positive else array < 0.0
    if array.ndim > 1 or not np.all(np.isfinite(array)) or np.any(bad):
        raise ParameterError(
            f"{name} must be a finite scalar or one value a joint, {'> 0' if positive else '>= 0'},"
            f" got {value!r}",
            name=name, value=value, expected="> 0" if positive else ">= 0",
        )  # fmt: skip
    return array


__all__ = ["Sensor"]

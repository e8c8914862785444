"""The plant's fast dynamics: direct Pinocchio calls and the RK4 integrator.

:func:`plant_dynamics` picks the cheapest correct forward-dynamics and
configuration-integration functions of a plant; :func:`make_rk4_step` builds one
classical Runge–Kutta 4 step with constant torque from them, on a vector
space or on the joint manifold.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..types import FloatArray, RobotLike


def plant_dynamics(
    plant: RobotLike, q0: FloatArray, v0: FloatArray
) -> tuple[Callable[..., FloatArray], Callable[[FloatArray, FloatArray], FloatArray] | None]:
    r"""Forward dynamics and manifold integration, bypassing wrappers when safe.

    If ``plant.model`` is a Pinocchio model and ``pinocchio.aba`` on it gives
    ``plant.forward_dynamics`` at a test point, call ``aba`` directly (no
    per-call argument checks). Integration: ``None`` means plain addition
    (vector-space configuration, checked against ``plant.integrate``).

    Args:
        plant: The simulated robot (forward dynamics and integration).
        q0: Initial configuration, shape ``(nq,)`` [rad or m].
        v0: Initial velocity, shape ``(nv,)`` [rad/s or m/s].

    Returns:
        ``(forward, integrate)``: ``forward(q, v, tau)`` gives the joint
        acceleration [rad/s² or m/s²]; ``integrate(q, dq)`` gives
        :math:`q \oplus dq`, or is ``None`` when that is plain addition.
    """
    forward: Callable[..., FloatArray] = plant.forward_dynamics
    rng = np.random.default_rng(0)
    v_test = v0 + rng.uniform(-1.0, 1.0, v0.shape)
    tau_test = rng.uniform(-1.0, 1.0, v0.shape)
    model = getattr(plant, "model", None)
    try:
        import pinocchio as pin

        if isinstance(model, pin.Model):
            data = model.createData()

            def aba(q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
                return pin.aba(model, data, q, v, tau)

            reference = np.asarray(plant.forward_dynamics(q0, v_test, tau_test), dtype=float)
            if np.allclose(aba(q0, v_test, tau_test), reference, rtol=1e-10, atol=1e-10):
                forward = aba
    except ImportError:  # pragma: no cover - pinocchio is a dependency
        pass
    step = 1e-3 * v_test
    integrated = np.asarray(plant.integrate(q0, step), dtype=float)
    # Continuous joints (nq != nv) live on a manifold: never add v to q there.
    vector_space = q0.shape == step.shape and np.allclose(
        integrated, q0 + step, rtol=0.0, atol=1e-15
    )
    return forward, (None if vector_space else plant.integrate)


def make_rk4_step(
    forward: Callable[..., FloatArray],
    integrate: Callable[[FloatArray, FloatArray], FloatArray] | None,
    nv: int,
    h: float,
) -> Callable[[FloatArray, FloatArray, FloatArray], tuple[FloatArray, FloatArray]]:
    r"""Return ``step(q, v, tau) -> (q, v)``: one classical RK4 step with constant torque.

    On a vector space the state is stacked as ``x = (q, v)`` so each stage is
    one array operation (small-array NumPy calls dominate the cost). On a
    manifold, stages move ``q`` along the stage velocity from the step's start
    (``integrate(q, c h v_i)``), exact for the abelian groups of revolute,
    continuous and prismatic joints.

    Args:
        forward: ``forward(q, v, tau)`` -> joint acceleration [rad/s² or m/s²].
        integrate: ``integrate(q, dq)`` -> :math:`q \oplus dq`, or ``None``
            for plain addition (vector-space configuration).
        nv: Velocity dimension.
        h: Step length [s].

    Returns:
        ``step(q, v, tau) -> (q, v)``, the state after one step of ``h`` [s]
        with the torque ``tau`` [N·m or N] held constant.
    """
    half = 0.5 * h
    if integrate is None:
        n = nv
        h_half = np.full(2 * n, half)
        h_full = np.full(2 * n, h)
        weights = np.array([1.0, 2.0, 2.0, 1.0]) * (h / 6.0)
        k = np.empty((4, 2 * n))
        k0, k1, k2, k3 = k

        def step_vector(
            q: FloatArray, v: FloatArray, tau: FloatArray
        ) -> tuple[FloatArray, FloatArray]:
            x = np.concatenate((q, v))
            k0[:n] = v
            k0[n:] = forward(q, v, tau)
            x2 = x + h_half * k0
            k1[:n] = x2[n:]
            k1[n:] = forward(x2[:n], x2[n:], tau)
            x3 = x + h_half * k1
            k2[:n] = x3[n:]
            k2[n:] = forward(x3[:n], x3[n:], tau)
            x4 = x + h_full * k2
            k3[:n] = x4[n:]
            k3[n:] = forward(x4[:n], x4[n:], tau)
            x = x + weights @ k
            return x[:n], x[n:]

        return step_vector

    def step_manifold(
        q: FloatArray, v: FloatArray, tau: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        a1 = forward(q, v, tau)
        v2 = v + half * a1
        a2 = forward(integrate(q, half * v), v2, tau)
        v3 = v + half * a2
        a3 = forward(integrate(q, half * v2), v3, tau)
        v4 = v + h * a3
        a4 = forward(integrate(q, h * v3), v4, tau)
        q_next = integrate(q, (h / 6.0) * (v + 2.0 * (v2 + v3) + v4))
        v_next = v + (h / 6.0) * (a1 + 2.0 * (a2 + a3) + a4)
        return q_next, v_next

    return step_manifold


__all__ = ["make_rk4_step", "plant_dynamics"]

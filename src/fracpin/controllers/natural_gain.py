r"""The natural (log-det) adaptation law: the estimate stays physically consistent.

With the standard parametrization (10 parameters per body, then friction and
armature columns), the composite law's Euclidean metric :math:`P^{-1}` is
replaced by the Hessian of the log-det potential :math:`\psi` of Lee, Wensing
and Park (2018) (:class:`~fracpin.controllers.log_det_potential.LogDetPotential`:
:math:`-\log\det J_i / \gamma_i` per body, Euclidean on the other columns). The law is

.. math::

    \frac{d}{dt}\nabla\psi(\hat\theta) = \nabla^2\psi(\hat\theta)\,\dot{\hat\theta}
        = -\bigl(Y^T s + W^T R\, e\bigr),\qquad e = W\hat\theta - y .

Per body it reads :math:`\dot J_i = -\gamma_i J_i G_i J_i`, with :math:`G_i`
the symmetric 4x4 matrix whose trace pairing with :math:`J_i(\delta)` is the
gradient's: :math:`\operatorname{tr}(G_i J_i(\delta)) = g_i^T\delta`, because
:math:`\nabla^2(-\log\det J)[\delta, \epsilon]
= \operatorname{tr}(J^{-1}J(\delta)J^{-1}J(\epsilon))`.
Equivalently :math:`\tfrac{d}{dt}J_i^{-1} = \gamma_i G_i`: the law is linear in
the dual coordinates :math:`J^{-1}`.

Stability. With :math:`\theta^*` the true, strictly consistent parameters,
take :math:`V = \tfrac12 s^T M s + D_\psi(\theta^*\,\|\,\hat\theta)`, the
Bregman divergence
:math:`D_\psi(a\|b) = \psi(a) - \psi(b) - \nabla\psi(b)^T(a - b) \ge 0`
(per body :math:`\tfrac{1}{\gamma_i}[-\log\det(J_i^* J_i^{-1})
+ \operatorname{tr}(J_i^{-1}J_i^*) - 4]`).
Since :math:`\tfrac{d}{dt}D_\psi(\theta^*\|\hat\theta)
= (\nabla^2\psi\,\dot{\hat\theta})^T\tilde\theta`,
:math:`\tilde\theta = \hat\theta - \theta^*`, :math:`e = W\tilde\theta`, and
:math:`\tfrac{d}{dt}\tfrac12 s^TMs = s^TY\tilde\theta - s^TK_Ds`,

.. math::

    \dot V = -s^T K_D s - e^T R\, e \le 0 ,

as for the constant gain. :math:`V` bounded bounds :math:`D_\psi`, which grows
without bound as any :math:`J_i` nears singularity: the estimate stays in the
open consistent set. A non-negative friction or armature column is kept
:math:`\ge 0` by the projection below (a Bregman projection onto a convex set
that holds :math:`\theta^*`, which does not increase :math:`D_\psi(\theta^*\|\cdot)`).

Discretisation: the implicit (Bregman proximal) Euler step with this sample's data,

.. math::

    \hat\theta_{k} = \arg\min_\theta\; dt\,\bigl[b^T\theta + \tfrac12 (W\theta - y)^T R
        (W\theta - y)\bigr] + D_\psi(\theta\,\|\,\hat\theta_{k-1}),\qquad b = Y^Ts,

solved by Newton's method from :math:`\hat\theta_{k-1}` with a backtracking line
search that accepts only points where every :math:`J_i \succ 0` (so every
:math:`J_i` is positive definite by construction), then the non-negative
friction/armature entries are clipped at 0. Its optimality condition is
:math:`\nabla\psi(\hat\theta_k) - \nabla\psi(\hat\theta_{k-1}) = -dt\,(b + W^TR e_k)`,
the law above with the rate at the step's end; the three-point property of the
proximal step gives :math:`D_\psi(\theta^*\|\hat\theta_k) \le D_\psi(\theta^*\|\hat\theta_{k-1})
- dt\,(s^TY\tilde\theta_k + e_k^TRe_k) - D_\psi(\hat\theta_k\|\hat\theta_{k-1})`,
the discrete form of the argument, for every gain and ``dt`` (the identification
term is stiff: an explicit or exponential-map step of :math:`\dot J = -\gamma JGJ`
would need :math:`dt\,\gamma\,\|W\|^2` small). This is the constant-gain family:
the metric is :math:`\nabla^2\psi`, not a least-squares :math:`P` (no information
matrix is accumulated).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..regressors.pseudo_inertia import pseudo_inertia_adjoint
from ..types import FloatArray
from ..validation import as_gain, positive_scalar
from .log_det_potential import LogDetPotential, inverse

__all__ = ["NaturalGain"]

_MAX_ITERATIONS = 40


def _log_dets(chol: np.ndarray) -> FloatArray:
    """``log det J`` of each body from its Cholesky factor ``(nbodies, 4, 4)``."""
    return np.asarray(2.0 * np.log(np.einsum("nii->ni", chol)).sum(axis=1), dtype=float)


class NaturalGain(LogDetPotential):
    r"""The natural law's proximal step (the interface of ``AdaptationGain``) on :math:`\psi`.

    Args:
        Gamma: :math:`\Gamma`, SPD ``(dim, dim)`` (see
            :class:`~fracpin.controllers.log_det_potential.LogDetPotential`).
        nbodies: Number of bodies (the first ``10 * nbodies`` entries of ``theta``).
        dt: Control period [s].
        signed: One flag per column after the bodies: True where the parameter
            may take either sign (a friction offset), False where it is kept >= 0.
        R: Weight of the identification error, SPD ``nv x nv`` (``None``: identity).
    """

    kind = "natural"

    def __init__(
        self,
        Gamma: ArrayLike,
        nbodies: int,
        dt: float,
        *,
        signed: Sequence[bool] | None = None,
        R: ArrayLike | None = None,
    ) -> None:
        super().__init__(Gamma, nbodies, signed=signed)
        self.dt = positive_scalar(dt, "dt")
        self.R = None if R is None else as_gain(R, np.shape(R)[0], "R")
        self._theta: FloatArray | None = None
        self.iterations = 0
        """Newton iterations of the last step."""
        self.residual = np.zeros(0)
        r"""Always empty: the controller computes :math:`W\hat\theta - y` itself."""

    def reset(self) -> None:
        """Forget the last estimate (the metric is a function of the estimate only)."""
        self._theta = None
        self.iterations = 0

    @property
    def P_inv(self) -> FloatArray:
        r"""The metric :math:`\nabla^2\psi` at the last estimate (``Gamma^-1`` before any step)."""
        if self._theta is None:
            return inverse(self.Gamma)
        return self.hessian(self._theta)

    def step(self, theta: FloatArray, Yts: FloatArray, W: FloatArray, y: FloatArray) -> FloatArray:
        r"""Return :math:`\hat\theta_k` from :math:`\hat\theta_{k-1}` (the proximal step).

        Args:
            theta: Current estimate (strictly consistent), shape (dim,).
            Yts: :math:`Y^T s` at this sample, shape (dim,).
            W: Filtered regressor at this sample, shape (nv, dim) (``(0, dim)``: none).
            y: Filtered torque at this sample, shape (nv,) [N m].

        Returns:
            A new array: every pseudo-inertia positive definite, the
            non-negative columns >= 0.
        """
        dt = self.dt
        n = 10 * self.nbodies
        start = np.array(theta, dtype=float)
        RW = W if self.R is None else self.R @ W
        # (R^-1/dt + W B^-1 W^T) of the Woodbury solve; R^-1 / dt
        inner0 = np.eye(W.shape[0]) / dt if self.R is None else inverse(self.R) / dt
        J0 = self.pseudo_inertias(start)
        A0 = inverse(J0)
        logdet0 = _log_dets(np.linalg.cholesky(J0))
        e0 = W @ start - y
        linear = dt * (Yts + RW.T @ e0)

        def objective(x: FloatArray) -> float:
            """F(x) - F(start), or inf outside the consistent set."""
            J = self.pseudo_inertias(x)
            try:
                chol = np.linalg.cholesky(J)
            except np.linalg.LinAlgError:
                return float("inf")
            logdet = _log_dets(chol)
            d = x - start
            Wd = W @ d
            data = linear @ d + 0.5 * dt * (Wd @ (RW @ d))
            traces = np.einsum("nij,nji->n", A0, J - J0)
            bodies = float(self.weights @ (traces - logdet + logdet0))
            return float(data + bodies + 0.5 * d[n:] @ (self.extra_metric * d[n:]))

        x = start
        A = A0
        self.iterations = 0
        scale = float(self.gamma_bodies.max())
        for _ in range(_MAX_ITERATIONS):
            grad = linear + dt * (RW.T @ (W @ (x - start)))
            grad[:n] += (self.weights[:, None] * pseudo_inertia_adjoint(A0 - A)).ravel()
            grad[n:] += self.extra_metric * (x[n:] - start[n:])
            try:
                direction = -self._solve(self.blocks(A), W, inner0, grad)
            except np.linalg.LinAlgError:  # numerically singular (extreme data): stop here
                break
            decrement = float(-grad @ direction) * scale  # in the barrier's own scale
            if not decrement > 1e-300:
                break
            self.iterations += 1
            # near the solution a full Newton step is taken if it stays consistent;
            # farther, Armijo backtracking; every accepted point is consistent
            near = decrement < 1e-2
            here = 0.0 if near else objective(x)
            t = 1.0
            while t > 1e-12:
                trial = x + t * direction
                value = objective(trial)
                if value < np.inf and (near or value <= here - 0.25 * t * decrement / scale):
                    break
                t *= 0.5
            else:  # no progress possible (rounding): keep the last consistent iterate
                break
            x = trial
            A = inverse(self.pseudo_inertias(x))
            if near and decrement < 1e-10:  # the next decrement would be ~1e-20: converged
                break
        if self.bounded.size:
            x[self.bounded] = np.maximum(x[self.bounded], 0.0)
        self._theta = x.copy()
        return x

    def _solve(
        self, blocks: FloatArray, W: FloatArray, inner0: FloatArray, rhs: FloatArray
    ) -> FloatArray:
        """Solve ``(B + dt W^T R W) x = rhs``, ``B`` block diagonal, by the Woodbury identity."""
        n = 10 * self.nbodies

        def apply_inverse(X: FloatArray) -> FloatArray:
            out = np.empty_like(X)
            per_body = X[:n].reshape(self.nbodies, 10, -1)
            out[:n] = np.linalg.solve(blocks, per_body).reshape(n, -1)
            out[n:] = X[n:] / self.extra_metric[:, None]
            return out

        z = apply_inverse(rhs[:, None])[:, 0]
        if W.shape[0] == 0:
            return z
        BW = apply_inverse(np.ascontiguousarray(W.T))  # B^-1 W^T
        return np.asarray(z - BW @ np.linalg.solve(inner0 + W @ BW, W @ z), dtype=float)

r"""The natural (log-det) adaptation law: the estimate stays physically consistent.

With the standard parametrization (10 parameters per body, then friction and
armature columns), the composite law's Euclidean metric :math:`P^{-1}` is
replaced by the Hessian of the potential (Lee, Wensing and Park, 2018)

.. math::

    \psi(\theta) = \sum_i \frac{1}{\gamma_i}\bigl(-\log\det J_i(\pi_i)\bigr)
                 + \tfrac12\, x^T\Gamma_x^{-1} x,

where :math:`J_i` is body :math:`i`'s pseudo-inertia
(:mod:`fracpin.regressors.pseudo_inertia`), :math:`\gamma_i` the mean diagonal
of :math:`\Gamma` over the body's 10 columns [1/J] and :math:`\Gamma_x` the
diagonal of :math:`\Gamma` over the friction/armature columns :math:`x`. The law is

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

from ..errors import ParameterError
from ..regressors.pseudo_inertia import PSEUDO_INERTIA_BASIS, pseudo_inertia_adjoint
from ..types import FloatArray
from ..validation import as_gain, positive_scalar

__all__ = ["NaturalGain"]

_BASIS = np.ascontiguousarray(PSEUDO_INERTIA_BASIS.reshape(10, 16))
_MAX_ITERATIONS = 40


def _inverse(matrix: FloatArray) -> FloatArray:
    """Inverse of a matrix or of a stack of matrices, as float64."""
    return np.asarray(np.linalg.inv(matrix), dtype=float)


class NaturalGain:
    r"""The natural law's metric and its proximal step (the interface of ``AdaptationGain``).

    Args:
        Gamma: :math:`\Gamma`, SPD ``(dim, dim)``: body :math:`i` uses the mean
            of its 10 diagonal entries, :math:`\gamma_i` [1/J]; the other columns
            their diagonal entries (a Euclidean metric).
        nbodies: Number of bodies (the first ``10 * nbodies`` entries of ``theta``).
        dt: Control period [s].
        signed: One flag per column after the bodies: True where the parameter
            may take either sign (a friction offset), False where it is kept >= 0
            (viscous, Coulomb, armature). Default: all kept >= 0.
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
        gamma = np.asarray(Gamma, dtype=float)
        self.dim = int(gamma.shape[0])
        self.Gamma = as_gain(gamma, self.dim, "Gamma")
        self.nbodies = int(nbodies)
        self.dt = positive_scalar(dt, "dt")
        extra = self.dim - 10 * self.nbodies
        if self.nbodies < 1 or extra < 0:
            raise ParameterError(
                f"the natural law needs 10 standard parameters per body first: {self.dim}"
                f" parameters cannot hold {self.nbodies} bodies",
                name="nbodies",
                value=self.nbodies,
                expected=f"1 <= nbodies <= {self.dim // 10}",
            )
        diagonal = np.diag(self.Gamma)
        self.gamma_bodies = diagonal[: 10 * self.nbodies].reshape(-1, 10).mean(axis=1)
        self._weights = 1.0 / self.gamma_bodies
        self._extra_metric = 1.0 / diagonal[10 * self.nbodies :]
        flags = np.zeros(extra, bool) if signed is None else np.asarray(signed, dtype=bool)
        if flags.shape != (extra,):
            raise ParameterError(
                f"signed needs one flag per column after the bodies ({extra}), got {flags.shape}",
                name="signed",
                value=flags.shape,
                expected=(extra,),
            )
        self._bounded = 10 * self.nbodies + np.flatnonzero(~flags)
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
            return np.asarray(np.linalg.inv(self.Gamma), dtype=float)
        return self.hessian(self._theta)

    def pseudo_inertias(self, theta: ArrayLike) -> FloatArray:
        """Return every body's pseudo-inertia, ``(nbodies, 4, 4)``."""
        bodies = np.asarray(theta, dtype=float)[: 10 * self.nbodies].reshape(-1, 10)
        return np.asarray((bodies @ _BASIS).reshape(-1, 4, 4), dtype=float)

    def check(self, theta: ArrayLike, name: str = "theta0") -> None:
        """Raise :class:`~fracpin.errors.ParameterError` unless ``theta`` is strictly consistent.

        Every pseudo-inertia must be positive definite and every non-negative
        column >= 0 (the law starts inside the set it keeps).
        """
        values = np.asarray(theta, dtype=float)
        smallest = np.linalg.eigvalsh(self.pseudo_inertias(values))[:, 0]
        bad = np.flatnonzero(~(smallest > 0.0))
        if bad.size:
            raise ParameterError(
                f"the natural adaptation law starts from a physically consistent estimate, but"
                f" {name} gives body {int(bad[0])} a pseudo-inertia with smallest eigenvalue"
                f" {smallest[bad[0]]:.3g}; start from a physical model (theta0=None: the"
                " model's own parameters)",
                name=name,
                value=smallest.tolist(),
                expected="positive definite pseudo-inertias",
            )
        if np.any(values[self._bounded] < 0.0):
            raise ParameterError(
                f"{name} has negative friction or armature entries; the natural law keeps them"
                " >= 0",
                name=name,
                value=values[self._bounded].tolist(),
                expected=">= 0",
            )

    def gradient(self, theta: ArrayLike) -> FloatArray:
        r"""Return :math:`\nabla\psi(\theta)`, shape ``(dim,)``."""
        values = np.asarray(theta, dtype=float)
        A = _inverse(self.pseudo_inertias(values))
        out = np.empty(self.dim)
        out[: 10 * self.nbodies] = (-self._weights[:, None] * pseudo_inertia_adjoint(A)).ravel()
        out[10 * self.nbodies :] = self._extra_metric * values[10 * self.nbodies :]
        return out

    def hessian(self, theta: ArrayLike) -> FloatArray:
        r"""Return :math:`\nabla^2\psi(\theta)`, shape ``(dim, dim)`` (block diagonal)."""
        out = np.zeros((self.dim, self.dim))
        for i, block in enumerate(self._blocks(_inverse(self.pseudo_inertias(theta)))):
            out[10 * i : 10 * i + 10, 10 * i : 10 * i + 10] = block
        n = 10 * self.nbodies
        out[n:, n:] = np.diag(self._extra_metric)
        return out

    def _blocks(self, A: FloatArray) -> FloatArray:
        r"""Body blocks :math:`\operatorname{tr}(A J(e_a) A J(e_b))/\gamma_i`, ``(nb, 10, 10)``."""
        AE = np.einsum("nij,kjl->nkil", A, PSEUDO_INERTIA_BASIS)  # A J(e_k)
        return np.einsum("naij,nbji->nab", AE, AE) * self._weights[:, None, None]

    def divergence(self, a: ArrayLike, b: ArrayLike) -> float:
        r"""Return the Bregman divergence :math:`D_\psi(a\|b) \ge 0` (``inf``: ``a`` outside)."""
        Ja = self.pseudo_inertias(a)
        Jb_inv = _inverse(self.pseudo_inertias(b))
        sign, logdet = np.linalg.slogdet(Ja @ Jb_inv)
        if np.any(sign <= 0):
            return float("inf")
        traces = np.einsum("nij,nji->n", Jb_inv, Ja)
        n = 10 * self.nbodies
        dx = np.asarray(a, dtype=float)[n:] - np.asarray(b, dtype=float)[n:]
        bodies = float(self._weights @ (traces - logdet - 4.0))
        return bodies + 0.5 * float(dx @ (self._extra_metric * dx))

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
        inner0 = np.eye(W.shape[0]) / dt if self.R is None else _inverse(self.R) / dt
        J0 = self.pseudo_inertias(start)
        A0 = _inverse(J0)
        logdet0 = 2.0 * np.log(np.einsum("nii->ni", np.linalg.cholesky(J0))).sum(axis=1)
        e0 = W @ start - y
        linear = dt * (Yts + RW.T @ e0)

        def objective(x: FloatArray) -> float:
            """F(x) - F(start), or inf outside the consistent set."""
            J = self.pseudo_inertias(x)
            try:
                chol = np.linalg.cholesky(J)
            except np.linalg.LinAlgError:
                return float("inf")
            logdet = 2.0 * np.log(np.einsum("nii->ni", chol)).sum(axis=1)
            d = x - start
            Wd = W @ d
            data = linear @ d + 0.5 * dt * (Wd @ (RW @ d))
            traces = np.einsum("nij,nji->n", A0, J - J0)
            bodies = float(self._weights @ (traces - logdet + logdet0))
            return float(data + bodies + 0.5 * d[n:] @ (self._extra_metric * d[n:]))

        x = start
        A = A0
        self.iterations = 0
        scale = float(self.gamma_bodies.max())
        for _ in range(_MAX_ITERATIONS):
            grad = linear + dt * (RW.T @ (W @ (x - start)))
            grad[:n] += (self._weights[:, None] * pseudo_inertia_adjoint(A0 - A)).ravel()
            grad[n:] += self._extra_metric * (x[n:] - start[n:])
            direction = -self._solve(self._blocks(A), W, inner0, grad)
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
            A = _inverse(self.pseudo_inertias(x))
            if near and decrement < 1e-10:  # the next decrement would be ~1e-20: converged
                break
        if self._bounded.size:
            x[self._bounded] = np.maximum(x[self._bounded], 0.0)
        self._theta = x.copy()
        return x

    def _solve(
        self,
        blocks: FloatArray,
        W: FloatArray,
        inner0: FloatArray,
        rhs: FloatArray,
    ) -> FloatArray:
        """Solve ``(B + dt W^T R W) x = rhs``, ``B`` block diagonal, by the Woodbury identity."""
        n = 10 * self.nbodies

        def apply_inverse(X: FloatArray) -> FloatArray:
            out = np.empty_like(X)
            per_body = X[:n].reshape(self.nbodies, 10, -1)
            out[:n] = np.linalg.solve(blocks, per_body).reshape(n, -1)
            out[n:] = X[n:] / self._extra_metric[:, None]
            return out

        z = apply_inverse(rhs[:, None])[:, 0]
        if W.shape[0] == 0:
            return z
        BW = apply_inverse(np.ascontiguousarray(W.T))  # B^-1 W^T
        return np.asarray(z - BW @ np.linalg.solve(inner0 + W @ BW, W @ z), dtype=float)

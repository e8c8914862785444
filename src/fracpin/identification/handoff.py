r"""From an identification to the controller's start: :math:`\hat\theta(0)` and :math:`P(0)`.

The composite adaptive controller (:class:`fracpin.CompositeAdaptiveController`)
starts from an estimate ``theta0`` and a gain ``Gamma`` (:math:`P(0)`). With
the least-squares gain its information matrix grows as
:math:`\frac{d}{dt}P^{-1} = W^TRW`, so a controller that had filtered the
identification log itself (``R`` the identity) would hold

.. math:: P^{-1} = \Gamma^{-1} + \sum_k W_k^T W_k\,dt .

:func:`controller_start` gives exactly that start, from the log's normal
matrix :math:`\sum_k W_k^TW_k` projected onto the controller's
parametrization: ``theta0`` is the consistent estimate in that
parametrization, and ``Gamma`` is :math:`(w\,dt\sum_k W_k^TW_k + \epsilon\,I)^{-1}`,
with a weight :math:`w \le 1` to trust the log less than the controller's own
data and a small ridge :math:`\epsilon` for the directions the log did not
excite (there the gain stays large: the controller learns them fast). The
covariance of the base estimate is
:math:`\hat\sigma^2\kappa\,(\sum W^TW)^{-1} = \hat\sigma^2\kappa\,dt\,P(0)` (for
:math:`w = 1`), so :math:`P(0)` is the estimate's covariance in the
controller's units.

Example:
    >>> ident = fp.identify(robot, "log.csv")
    >>> start = controller_start(ident)
    >>> ctrl = fp.CompositeAdaptiveController(start.robot, Lambda=5.0, KD=20.0,
    ...     Gamma=start.Gamma, theta0=start.theta0, lam_f=30.0, dt=1e-3,
    ...     gain="least_squares")
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..regressors.parametrization import resolve_parametrization
from ..robots.robot import Robot
from ..types import FloatArray
from ..validation import positive_scalar
from .offline import IdentificationResult

__all__ = ["ControllerStart", "controller_start"]


@dataclass(frozen=True)
class ControllerStart:
    r"""Start of an adaptive controller from an identification.

    Attributes:
        robot: The identified model (consistent inertias, identified armature):
            give it to the controller as its model.
        theta0: Initial estimate in ``parametrization``.
        Gamma: Initial gain :math:`P(0)` (SPD).
        parametrization: The controller's parametrization (base parameters by default).
        information: :math:`w\,dt\sum W^TW` in that parametrization.
    """

    robot: Robot
    theta0: FloatArray
    Gamma: FloatArray
    parametrization: Any
    information: FloatArray


def controller_start(
    result: IdentificationResult,
    *,
    parametrization: Any = None,
    weight: float = 1.0,
    ridge: float = 1e-8,
) -> ControllerStart:
    r"""Return ``theta0`` and ``Gamma`` for a controller from an identification.

    Args:
        result: The identification.
        parametrization: The controller's (``None``/``"base"``, ``"standard"`` or
            a Parametrization of the identified robot).
        weight: Trust in the log, in (0, 1]: the information is scaled by it.
        ridge: Relative ridge :math:`\epsilon / \max\operatorname{eig}` added to
            the information before inversion (> 0).

    Returns:
        The controller's start.

    Raises:
        ParameterError: ``weight`` outside (0, 1] or ``ridge`` not positive.
    """
    weight = positive_scalar(weight, "weight")
    if weight > 1.0:
        raise ParameterError(
            f"weight must lie in (0, 1], got {weight}",
            name="weight",
            value=weight,
            expected="(0, 1]",
        )
    ridge = positive_scalar(ridge, "ridge")
    robot = result.identified_robot()
    par = resolve_parametrization(robot, parametrization)
    nparams = 10 * robot.nbodies
    eye = np.eye(nparams)
    E = np.stack([np.asarray(par.project(eye[i][None, :]), dtype=float)[0] for i in range(nparams)])
    rigid = result.information[:nparams, :nparams]
    information = weight * result.dt * (E.T @ rigid @ E)
    information = 0.5 * (information + information.T)
    top = max(float(np.linalg.eigvalsh(information)[-1]), 1e-300)
    gain = np.linalg.inv(information + ridge * top * np.eye(information.shape[0]))
    theta0 = np.asarray(par.from_standard(result.standard), dtype=float)
    return ControllerStart(
        robot=robot,
        theta0=theta0,
        Gamma=0.5 * (gain + gain.T),
        parametrization=par,
        information=information,
    )

r"""Regressors: the dynamics linear in the inertial parameters, and their filtered form.

- :class:`Regressor` (:mod:`.regressor`): exact ``Y`` with
  :math:`Y\pi = M a + C v + g`, the Slotine–Li, momentum and :math:`\beta` regressors.
- :mod:`.parametrization`: standard, base (identifiable) and linear
  parametrizations :math:`\theta = T\pi`.
- :class:`FilteredRegressor` (:mod:`.filtered`): the acceleration-free
  :math:`(W, y)` with :math:`W\theta = y`, for every order of a filter bank.
"""

from .filtered import FilteredRegressor
from .parametrization import (
    BaseParameters,
    LinearParametrization,
    Parametrization,
    StandardParameters,
)
from .regressor import Regressor

__all__ = [
    "BaseParameters",
    "FilteredRegressor",
    "LinearParametrization",
    "Parametrization",
    "Regressor",
    "StandardParameters",
]

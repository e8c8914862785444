"""Identification: exciting trajectories and physical parameters from identified ones.

- :func:`optimize_excitation` (:mod:`.excitation`): a Fourier series that
  minimises the condition number of the stacked regressor within the limits.
- :func:`physical_parameters`, :func:`perturbed_robot` (:mod:`.physical`):
  standard parameters from base ones, and physically valid wrong models.
"""

from .excitation import ExcitationResult, optimize_excitation
from .physical import PhysicalEstimate, perturbed_robot, physical_parameters

__all__ = [
    "ExcitationResult",
    "PhysicalEstimate",
    "optimize_excitation",
    "perturbed_robot",
    "physical_parameters",
]

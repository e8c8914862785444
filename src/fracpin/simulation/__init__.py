"""Closed-loop simulation: the loop, the plant, the record of a run and its files.

- :func:`simulate` (:mod:`.simulator`): a sampled controller driving a plant.
- :mod:`.setup`: the checked arguments of a run; :mod:`.plant`: RK4 on the
  joint manifold; :mod:`.recorder`: one row per step; :mod:`.divergence`:
  runaway runs caught with a hint; :mod:`.progress`: the progress bar.
- :class:`SimulationResult` (:mod:`.result`): arrays, metadata, ``.npz`` files.
"""

from .result import SimulationResult
from .simulator import simulate

__all__ = ["SimulationResult", "simulate"]

"""Controllers: computed torque, Slotine–Li adaptive, composite fractional adaptive.

All follow the :class:`~fracpin.types.Controller` protocol:
``reset()``, ``update(t, q, v, q_d, v_d, a_d) -> tau``, ``theta``,
``diagnostics``. None of them takes a joint acceleration.
"""

from __future__ import annotations

from ..types import Controller, Diagnostics
from .adaptive_base import AdaptiveControllerBase
from .composite import CompositeAdaptiveController
from .computed_torque import ComputedTorqueController
from .gain import AdaptationGain
from .natural_gain import NaturalGain
from .order_selection import OrderSelector
from .slotine_li import SlotineLiController
from .tracking import SlidingSurface, TrackingState

__all__ = [
    "AdaptationGain",
    "AdaptiveControllerBase",
    "CompositeAdaptiveController",
    "ComputedTorqueController",
    "Controller",
    "Diagnostics",
    "NaturalGain",
    "OrderSelector",
    "SlidingSurface",
    "SlotineLiController",
    "TrackingState",
]

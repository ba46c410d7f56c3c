"""FullCar: a 7-DOF full-car ride model for studying how tyre pressure changes a car's ride.

The library is numpy + scipy only; the dashboard in ``app/`` is built on it.
"""

from .model import SIGNAL_UNITS, SIGNALS, Modes, modes, output_matrices, state_space
from .road import BUMP_SHAPES, Bump, Profile, RandomRoad, RoadFeature
from .simulation import Response, Scenario, simulate
from .tyre import ContactPatch, MagicFormula, MeasuredTable, Proportional, tyre_stiffness
from .vehicle import CORNERS, GRAVITY, Vehicle

__version__ = "0.1.0"

__all__ = [
    "BUMP_SHAPES", "CORNERS", "GRAVITY", "SIGNALS", "SIGNAL_UNITS", "Bump", "ContactPatch",
    "MagicFormula", "MeasuredTable", "Modes", "Profile", "Proportional", "RandomRoad",
    "Response", "RoadFeature", "Scenario", "Vehicle", "__version__", "modes",
    "output_matrices", "simulate", "state_space", "tyre_stiffness",
]

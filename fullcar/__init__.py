"""FullCar: a 7-DOF full-car ride model for studying how tyre pressure changes a car's ride.

The library is numpy + scipy only; the dashboard in ``app/`` is built on it.
"""

from .analysis.comfort import Comfort, ride_comfort, wk_response, wk_weight
from .analysis.frequency import FrequencyResponse, frequency_response
from .analysis.metrics import (
    crest_factor,
    energy_delta_pct,
    energy_table,
    highpass,
    peak,
    rms,
    signal_energy,
    to_db,
)
from .analysis.spectral import Spectrogram, spectrogram
from .analysis.sweep import sweep
from .errors import FullCarInputError
from .estimation.detectability import Detectability, detectability
from .estimation.estimate import Estimation, PressureEstimate, estimate_pressures
from .model.equations import (
    SIGNAL_SPECS,
    SIGNAL_UNITS,
    SIGNALS,
    Modes,
    modes,
    output_matrices,
    state_space,
)
from .model.road import BUMP_SHAPES, Bump, Profile, RandomRoad, RoadFeature
from .model.tyre import ContactPatch, MagicFormula, MeasuredTable, Proportional, tyre_stiffness
from .model.vehicle import CORNERS, GRAVITY, Vehicle
from .recordings.compare import Comparison, compare
from .recordings.events import Event, find_events
from .recordings.recording import (
    ReadOptions,
    Recording,
    RecordingError,
    read_recording,
    read_with_options,
)
from .simulation import Response, Scenario, simulate, warm_up

__version__ = "0.1.0"

__all__ = [
    "BUMP_SHAPES",
    "CORNERS",
    "GRAVITY",
    "SIGNALS",
    "SIGNAL_SPECS",
    "SIGNAL_UNITS",
    "Bump",
    "Comfort",
    "Comparison",
    "ContactPatch",
    "Detectability",
    "Estimation",
    "Event",
    "FrequencyResponse",
    "FullCarInputError",
    "MagicFormula",
    "MeasuredTable",
    "Modes",
    "PressureEstimate",
    "Profile",
    "Proportional",
    "RandomRoad",
    "ReadOptions",
    "Recording",
    "RecordingError",
    "Response",
    "RoadFeature",
    "Scenario",
    "Spectrogram",
    "Vehicle",
    "__version__",
    "compare",
    "crest_factor",
    "detectability",
    "energy_delta_pct",
    "energy_table",
    "estimate_pressures",
    "find_events",
    "frequency_response",
    "highpass",
    "modes",
    "output_matrices",
    "peak",
    "read_recording",
    "read_with_options",
    "ride_comfort",
    "rms",
    "signal_energy",
    "simulate",
    "spectrogram",
    "state_space",
    "sweep",
    "to_db",
    "tyre_stiffness",
    "warm_up",
    "wk_response",
    "wk_weight",
]

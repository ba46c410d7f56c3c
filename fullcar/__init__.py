"""FullCar: a 7-DOF full-car ride model for studying how tyre pressure changes a car's ride.

The library does all the physics and signal work with no UI imports (numpy, scipy, numba for
the solver's compiled loops, pandas for reading recordings); the dashboard in ``app/`` and the
``fullcar`` command are built on it. Every name below is importable from ``fullcar``; the
subpackages hold the modules (``fullcar.model``, ``fullcar.solver``, ``fullcar.analysis``,
``fullcar.recordings``, ``fullcar.estimation``, ``fullcar.seed``, ``fullcar.cli``).

Describe a car and a drive (:mod:`fullcar.model`, :mod:`fullcar.simulation`)
    Vehicle, CORNERS, GRAVITY — the seed's Table 1 car, editable and validated
    Scenario — a car, its tyre pressures, a speed and a road
    tyre_stiffness, Proportional, MagicFormula, MeasuredTable, ContactPatch — pressure → stiffness
    Bump, BUMP_SHAPES, Profile, RandomRoad, RoadFeature — roads

Simulate (:mod:`fullcar.simulation`, engine in :mod:`fullcar.solver`)
    simulate, Response, warm_up — batched over scenarios; unilateral tyres and stops exact
    SIGNALS, SIGNAL_SPECS, SIGNAL_UNITS — the named output signals

The linear model (:mod:`fullcar.model.equations`, :mod:`fullcar.analysis.frequency`)
    state_space, output_matrices, modes, Modes, frequency_response, FrequencyResponse

Analyse a signal (:mod:`fullcar.analysis`)
    signal_energy, energy_delta_pct, energy_table, to_db, rms, peak, crest_factor, highpass
    spectrogram, Spectrogram — the seed's STFT
    ride_comfort, Comfort, wk_weight, wk_response — ISO 2631-1
    sweep — grids of scenarios, locally or on Dask

Measured drives (:mod:`fullcar.recordings`)
    read_recording, read_with_options, ReadOptions, Recording, RecordingError
    find_events, Event — bump crossings; compare, Comparison — a recording against the model
    CarStore, LibraryCar — the library's named cars (kept, listed, trashed, restored)

Estimate from a drive (:mod:`fullcar.estimation`)
    estimate_pressures, Estimation, PressureEstimate, detectability, Detectability
    calibrate, Calibration, CalibratedParameter — the car fitted to drives at known pressures

Errors
    FullCarInputError — every refusal of a user's input (RecordingError is one)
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
from .estimation.calibration import CalibratedParameter, Calibration, calibrate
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
from .recordings.cars import CarStore, LibraryCar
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
    "CalibratedParameter",
    "Calibration",
    "CarStore",
    "Comfort",
    "Comparison",
    "ContactPatch",
    "Detectability",
    "Estimation",
    "Event",
    "FrequencyResponse",
    "FullCarInputError",
    "LibraryCar",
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
    "calibrate",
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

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

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:   # the names as the type checker and the reader see them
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

_SOURCES = {
    "Comfort": ".analysis.comfort",
    "ride_comfort": ".analysis.comfort",
    "wk_response": ".analysis.comfort",
    "wk_weight": ".analysis.comfort",
    "FrequencyResponse": ".analysis.frequency",
    "frequency_response": ".analysis.frequency",
    "crest_factor": ".analysis.metrics",
    "energy_delta_pct": ".analysis.metrics",
    "energy_table": ".analysis.metrics",
    "highpass": ".analysis.metrics",
    "peak": ".analysis.metrics",
    "rms": ".analysis.metrics",
    "signal_energy": ".analysis.metrics",
    "to_db": ".analysis.metrics",
    "Spectrogram": ".analysis.spectral",
    "spectrogram": ".analysis.spectral",
    "sweep": ".analysis.sweep",
    "FullCarInputError": ".errors",
    "CalibratedParameter": ".estimation.calibration",
    "Calibration": ".estimation.calibration",
    "calibrate": ".estimation.calibration",
    "Detectability": ".estimation.detectability",
    "detectability": ".estimation.detectability",
    "Estimation": ".estimation.estimate",
    "PressureEstimate": ".estimation.estimate",
    "estimate_pressures": ".estimation.estimate",
    "Modes": ".model.equations",
    "SIGNALS": ".model.equations",
    "SIGNAL_SPECS": ".model.equations",
    "SIGNAL_UNITS": ".model.equations",
    "modes": ".model.equations",
    "output_matrices": ".model.equations",
    "state_space": ".model.equations",
    "BUMP_SHAPES": ".model.road",
    "Bump": ".model.road",
    "Profile": ".model.road",
    "RandomRoad": ".model.road",
    "RoadFeature": ".model.road",
    "ContactPatch": ".model.tyre",
    "MagicFormula": ".model.tyre",
    "MeasuredTable": ".model.tyre",
    "Proportional": ".model.tyre",
    "tyre_stiffness": ".model.tyre",
    "CORNERS": ".model.vehicle",
    "GRAVITY": ".model.vehicle",
    "Vehicle": ".model.vehicle",
    "CarStore": ".recordings.cars",
    "LibraryCar": ".recordings.cars",
    "Comparison": ".recordings.compare",
    "compare": ".recordings.compare",
    "Event": ".recordings.events",
    "find_events": ".recordings.events",
    "ReadOptions": ".recordings.recording",
    "Recording": ".recordings.recording",
    "RecordingError": ".recordings.recording",
    "read_recording": ".recordings.recording",
    "read_with_options": ".recordings.recording",
    "Response": ".simulation",
    "Scenario": ".simulation",
    "simulate": ".simulation",
    "warm_up": ".simulation",
}
"""Where each public name lives: :func:`__getattr__` imports its module on first use."""


def __getattr__(name: str) -> Any:
    """The public name ``name``, its module imported now (PEP 562). Why lazily: importing
    every module here made ``import fullcar`` cost ~1–2 s of CPU (scipy.signal, scipy.stats,
    numba, pandas), paid by every server start before it could answer, by the compile
    child, and by every ``fullcar`` command — most of which need a few of them (issue 34)."""
    module = _SOURCES.get(name)
    if module is None:   # a subpackage or module (fullcar.simulation), as an eager import had
        try:
            return importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module 'fullcar' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value    # the next lookup is a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

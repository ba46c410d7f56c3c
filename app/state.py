"""The dashboard's settings and computation, with no widgets: testable without a server.

``Settings`` holds every control as a param with bounds, units and a doc (the help text);
``VehicleSettings`` holds Table 1; ``compute`` turns them into one batched ``simulate()`` of
the cases on screen and the numbers every view draws.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass

import numpy as np
import param

import fullcar
from fullcar.analysis.frequency import case_responses
from fullcar.analysis.metrics import DEFAULT_LOW_BAND_HZ, energy_table
from fullcar.analysis.spectral import DEFAULT_F_MAX, DEFAULT_OVERLAP, DEFAULT_WINDOW_S, spectrogram
from fullcar.model.road import BUMP_SHAPES, wheels_met
from fullcar.model.vehicle import CORNERS, VehicleField, vehicle_fields
from fullcar.recordings.compare import Comparison, compare
from fullcar.seed.cases import table3_cases
from fullcar.solver.contact import CONTACT_MODELS

PRESSURE_BOUNDS = (0.8, 3.5)
MAX_RUN_S = 600.0
"""Longest run (s) one dashboard update simulates: 5 cases × 600 k samples at 1 kHz."""
SCENARIO_PARAMS = ("pressure_FL", "pressure_FR", "pressure_RL", "pressure_RR", "drive",
                   "speed_kmh", "road", "bump_shape", "bump_height", "bump_length",
                   "bump_width", "bump_offset", "iso_class", "road_length", "road_seed",
                   "contact", "tyre_law", "p_fz1", "contact_patch", "signal",
                   "window_s",
                   "overlap", "f_max", "low_band_hz")


class Settings(param.Parameterized):
    """Every setting of a view; each has its unit in the label and a help text."""

    pressure_FL = param.Number(2.3, bounds=PRESSURE_BOUNDS, step=0.05, label="FL pressure (bar)",
                               doc="Front-left tyre gauge pressure; the seed's standard is "
                                   "2.3 bar.")
    pressure_FR = param.Number(2.3, bounds=PRESSURE_BOUNDS, step=0.05, label="FR pressure (bar)",
                               doc="Front-right tyre gauge pressure.")
    pressure_RL = param.Number(2.3, bounds=PRESSURE_BOUNDS, step=0.05, label="RL pressure (bar)",
                               doc="Rear-left tyre gauge pressure.")
    pressure_RR = param.Number(2.3, bounds=PRESSURE_BOUNDS, step=0.05, label="RR pressure (bar)",
                               doc="Rear-right tyre gauge pressure.")
    drive: param.Selector[str] = param.Selector(
        objects=["RHD", "LHD"], default="RHD", label="Driving side",
        doc="Right-hand drive (the seed's British car): the driver's wheel is "
        "FR. Left-hand drive swaps driver and passenger in Table 3.")
    speed_kmh = param.Number(fullcar.simulation.DEFAULT_SPEED_KMH, bounds=(1.0, 120.0), step=0.5,
                             label="Speed (km/h)",
                             doc="Constant speed over the bump; the seed does not give it.")
    road: param.Selector[str] = param.Selector(
        objects=["bump", "random road (ISO 8608)"], default="bump",
        label="Road",
        doc="The seed's bump (shape and size below), or an ISO 8608 random "
        "road of the class below under both tracks (independent left "
        "and right profiles, the rear wheels on the front's track).")
    iso_class: param.Selector[str] = param.Selector(objects=list("ABCDEFGH"), default="C",
                               label="ISO 8608 class",
                               doc="Road class A (very good) … H (very poor): the displacement "
                                   "PSD G_d(0.1 cycles/m) = 16·4^k × 10⁻⁶ m³ (waviness 2).")
    road_length = param.Number(60.0, bounds=(5.0, 500.0), step=5.0, label="Road length (m)",
                               doc="Length of the random road; the run lasts while the car "
                                   "crosses it.")
    road_seed = param.Integer(0, bounds=(0, 10_000), label="Road seed",
                              doc="The random road's realisation (the same seed, the same "
                                  "road for every case on screen).")
    bump_shape: param.Selector[str] = param.Selector(objects=list(BUMP_SHAPES), default="half-sine",
                                label="Bump shape", doc="The seed gives no shape; half-sine "
                                "is the natural default (MODEL.md).")
    bump_height = param.Number(0.05, bounds=(0.005, 0.2), step=0.005, label="Bump height (m)",
                               doc="The seed's bump: 0.050 m.")
    bump_length = param.Number(0.45, bounds=(0.05, 5.0), step=0.05, label="Bump length (m)",
                               doc="Along the road; the seed's bump: 0.45 m.")
    bump_width = param.Number(5.8, bounds=(0.1, 10.0), step=0.1, label="Bump width (m)",
                              doc="Across the road; the seed's bump: 5.80 m (under both tracks).")
    bump_offset = param.Number(0.0, bounds=(-3.0, 3.0), step=0.05, label="Bump offset (m)",
                               doc="Lateral position of the bump's centre, left positive.")
    contact: param.Selector[str] = param.Selector(
        objects=list(CONTACT_MODELS), default="unilateral",
        label="Tyre contact",
        doc="Unilateral (default): a tyre only pushes, so a wheel leaves "
        "the road where its load would go below zero and lands where "
        "the road catches up. Linear: the seed's tyre, which may pull "
        "the wheel down (MODEL.md, 'Tyre contact').")
    tyre_law: param.Selector[str] = param.Selector(
        objects=["magic-formula", "proportional"], default="magic-formula",
        label="Tyre-pressure law",
        doc="Magic Formula 6.1 pressure term (default) or k_t ∝ p.")
    p_fz1 = param.Number(0.7097, bounds=(0.0, 2.0), step=0.01, label="p_Fz1 (–)",
                         doc="Magic Formula PFZ1: stiffness change per relative pressure change "
                             "(TNO example tyre: 0.7097).")
    contact_patch = param.Boolean(False, label="Contact-patch smoothing",
                                  doc="Average the road over the tyre's contact length "
                                      "(longer at low pressure). Off in the seed.")
    signal: param.Selector[str] = param.Selector(
        objects=list(fullcar.SIGNALS), default="body_acc_FL",
        label="Output signal",
        doc="The seed's sensor is body_acc_FL: the body over the front-left "
        "shock absorber.")
    window_s = param.Number(DEFAULT_WINDOW_S, bounds=(0.05, 4.0), step=0.05,
                            label="STFT window (s)", doc="Hann window length.")
    overlap = param.Number(DEFAULT_OVERLAP, bounds=(0.0, 0.95), step=0.05,
                           label="STFT overlap (–)", doc="Fraction of the window shared by "
                           "neighbouring slices; 0.75 makes the energy scaling exact.")
    f_max = param.Number(DEFAULT_F_MAX, bounds=(5.0, 200.0), step=5.0, label="STFT f max (Hz)",
                         doc="Highest frequency shown.")
    low_band_hz = param.Number(DEFAULT_LOW_BAND_HZ, bounds=(0.5, 50.0), step=0.5,
                               label="Low band edge (Hz)",
                               doc="Energy below this is the 'low band'; the seed leaves it "
                                   "open. 5 Hz splits body modes from wheel hop.")

    def pressures(self) -> tuple[float, float, float, float]:
        return (self.pressure_FL, self.pressure_FR, self.pressure_RL, self.pressure_RR)

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in SCENARIO_PARAMS}


class VehicleSettingsBase(param.Parameterized):
    """Table 1, editable; ``vehicle()`` validates through :class:`fullcar.Vehicle`."""

    def vehicle(self) -> fullcar.Vehicle:
        return fullcar.Vehicle(**{f.name: getattr(self, f.name) for f in vehicle_fields()})

    def load(self, vehicle: fullcar.Vehicle) -> None:
        self.param.update(**vehicle.to_dict())


def _vehicle_parameter(f: VehicleField) -> param.Number:
    return param.Number(f.default, bounds=(f.lower, f.upper),
                        label=f"{f.name} {f.label} ({f.unit})",
                        doc=f"{f.label} ({f.unit}); Table 1: {f.default:g}")


# One parameter per Vehicle field, defaults, units and bounds from fullcar.model.vehicle:
# Table 1 is typed once, in the library, and a new Vehicle field appears here by itself.
VehicleSettings = type("VehicleSettings", (VehicleSettingsBase,),
                       {f.name: _vehicle_parameter(f) for f in vehicle_fields()})


@dataclass
class Result:
    """Everything the views draw for one setting. Arrays are full-rate."""

    t: np.ndarray
    fs: float
    signal: str
    unit: str
    traces: dict[str, np.ndarray]
    table: list[dict]
    deltas: dict[str, tuple[float, float]]
    reported: dict[str, float | None]
    spectrograms: dict[str, fullcar.Spectrogram | None]
    modes: list[dict]
    warnings: list[str]
    scenarios: dict[str, fullcar.Scenario]
    comparison: Comparison | None = None
    measured_error: str | None = None
    frf: dict | None = None
    recording_name: str | None = None
    event: fullcar.Event | None = None


@functools.lru_cache(maxsize=16)
def _random_road(iso_class: str, length: float, seed: int) -> fullcar.RandomRoad:
    return fullcar.RandomRoad(iso_class, length=length, seed=seed)


def road_of(s: Settings) -> fullcar.RoadFeature:
    """The road the settings describe: the bump, or the (cached) ISO 8608 random road."""
    if s.road == "bump":
        return fullcar.Bump(shape=s.bump_shape, height=s.bump_height, length=s.bump_length,
                            width=s.bump_width, offset=s.bump_offset)
    return _random_road(s.iso_class, float(s.road_length), int(s.road_seed))


def scenarios_on_screen(s: Settings, vehicle: fullcar.Vehicle) -> dict[str, fullcar.Scenario]:
    """Table 3's A–D and the current setting, sharing speed, bump, law and smoothing."""
    law = fullcar.MagicFormula(s.p_fz1) if s.tyre_law == "magic-formula" \
        else fullcar.Proportional()
    road = road_of(s)
    contact = fullcar.ContactPatch() if s.contact_patch else None
    common = dict(vehicle=vehicle, speed_kmh=s.speed_kmh, road=road, tyre_law=law,
                  contact_patch=contact, contact=s.contact)
    # Table 3's "standard" is the car's nominal pressure; the low pressure stays 1.5 bar.
    out = {c.label: fullcar.Scenario(pressures=c.pressures, name=c.label, **common)
           for c in table3_cases(s.drive, standard_bar=vehicle.p_nom_bar)}
    out["current"] = fullcar.Scenario(pressures=s.pressures(), name="current", **common)
    return out


@functools.lru_cache(maxsize=8)
def _table3_run(cases: tuple[fullcar.Scenario, ...], duration: float, signal: str) -> dict:
    """Table 3's cases simulated once per (cases, time base, signal): a pressure slider moves
    only the current setting. Arrays are read-only so a cached run cannot be changed."""
    r = fullcar.simulate(list(cases), outputs=[signal], duration=duration)
    out = {"y": r[signal], "lift_off": r.lift_off, "airborne_s": r.airborne_s}
    for value in out.values():
        value.flags.writeable = False
    return out


def compute(s: Settings, vehicle: fullcar.Vehicle, recording: fullcar.Recording | None = None,
            offset_s: float = 0.0, align: bool = True,
            event: fullcar.Event | None = None, noise_rms: float | None = None) -> Result:
    """One batched simulation of every case on screen, then the analysis of each; with a
    recording, its comparison with the current setting (on ``event`` alone when given;
    ``noise_rms`` its noise floor, when the caller has measured it already)."""
    sc = scenarios_on_screen(s, vehicle)
    labels = list(sc)
    # Bound the work before it starts: the run a setting implies, per case on screen.
    duration = float(np.max(fullcar.simulation.default_durations(list(sc.values()))))
    if duration > MAX_RUN_S:
        raise ValueError(f"this setting implies a {duration:,.0f} s run per case; the "
                         f"dashboard simulates at most {MAX_RUN_S:g} s — raise the speed or "
                         "shorten the road (the library has no such limit)")
    met = wheels_met(sc["current"].road, vehicle.wheel_y)
    if not met.any():   # every response would be zero and every energy change 0/0
        raise ValueError("no wheel meets the road feature: "
                         f"{_lateral_words(sc['current'].road)}; the wheels run at "
                         + ", ".join(f"{c} {y:+.2f} m" for c, y in zip(CORNERS,
                                                                        vehicle.wheel_y))
                         + " (left positive) — widen it or move it under a wheel")
    # Whole half-seconds, so a pressure change rarely changes the time base and Table 3's
    # cases (unchanged by a pressure slider) come from the cache.
    duration = float(np.ceil(duration * 2) / 2)
    cases = _table3_run(tuple(sc[label] for label in labels[:-1]), duration, s.signal)
    r = fullcar.simulate([sc["current"]], outputs=[s.signal], duration=duration)
    y = np.vstack([cases["y"], r[s.signal]])
    traces = dict(zip(labels, y))
    table = energy_table(y, r.fs, labels, baseline=0, low_band_hz=s.low_band_hz)
    deltas = {row["case"]: (row["delta_pct"], row["delta_low_pct"]) for row in table}
    reported = {c.label: c.reported_delta_pct for c in table3_cases(s.drive)}
    f_max = min(s.f_max, r.fs / 2)
    stft = {"window_s": s.window_s, "overlap": s.overlap}
    specs = {"baseline": spectrogram(y[0], r.fs, **stft, f_max=f_max),
             "current": spectrogram(y[-1], r.fs, **stft, f_max=f_max),
             "measured": None}
    modes = fullcar.modes(vehicle, sc["current"].tyre_stiffness).table()
    warnings = list(r.warnings())
    warnings += table3_contact_facts(labels[:-1], cases["lift_off"], cases["airborne_s"],
                                     s.contact)
    result = Result(t=r.t, fs=r.fs, signal=s.signal, unit=fullcar.SIGNAL_UNITS[s.signal],
                    traces=traces, table=table, deltas=deltas, reported=reported,
                    spectrograms=specs, modes=modes, warnings=warnings, scenarios=sc,
                    frf={**case_responses(sc, s.signal),
                         "modes_hz": [row["frequency_hz"] for row in modes],
                         "mode_names": [str(row["mode"]) for row in modes]})
    if recording is not None:
        result.recording_name, result.event = recording.name, event
        try:
            c = compare(recording, y[-1], r.fs, offset_s=offset_s, align=align,
                        window_s=s.window_s, event=event, noise_rms=noise_rms)
            result.comparison = c
            result.spectrograms["measured"] = spectrogram(c.measured, c.fs, **stft,
                                                          f_max=min(f_max, c.fs / 2))
        except ValueError as exc:
            result.measured_error = f"{recording.name}: {exc}"
    return result


def _lateral_words(road: fullcar.RoadFeature) -> str:
    width, offset = getattr(road, "width", None), getattr(road, "offset", 0.0)
    if width is None:
        return "it covers no wheel's path"
    return f"it is {width:.2f} m wide at offset {offset:+.2f} m"


def table3_contact_facts(labels: list[str], lift_off: np.ndarray, airborne_s: np.ndarray,
                         contact: str) -> list[str]:
    """One sentence on which Table 3 cases leave the road (or pull, linear) and for how long."""
    cases = [label for label, lifted in zip(labels, lift_off) if lifted.any()]
    if not cases:
        return []
    longest = 1000 * float(np.max(airborne_s))
    if contact == "unilateral":
        return [f"Table 3 cases {', '.join(cases)}: wheels leave the road (longest flight "
                f"{longest:.0f} ms)."]
    return [f"Table 3 cases {', '.join(cases)}: the linear tyre pulls a wheel down for up to "
            f"{longest:.0f} ms (a real tyre would leave the road)."]


def scenario_json(s: Settings, vehicle: fullcar.Vehicle) -> str:
    """The current setting and car as JSON (what a shared link reproduces, plus the car)."""
    return json.dumps({"settings": s.to_dict(), "vehicle": vehicle.to_dict(),
                       "fullcar": fullcar.__version__}, indent=2)


def corner_labels(drive: str) -> dict[str, str]:
    """FL → 'FL (passenger)' etc. for the driving side."""
    driver = "FR" if drive == "RHD" else "FL"
    return {c: c + (" (driver)" if c == driver else " (passenger)" if c[0] == "F" else "")
            for c in CORNERS}

"""A session's computation: a snapshot of its settings → one batched ``simulate()`` of the cases
on screen and the numbers every view draws (:class:`Result`). No widgets: testable without a
server, and safe to run in a worker thread (it reads only its snapshot).
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

import fullcar
from app.session.settings import Settings
from fullcar.analysis.frequency import case_responses
from fullcar.analysis.metrics import energy_table
from fullcar.analysis.spectral import spectrogram
from fullcar.model.road import wheels_met
from fullcar.model.vehicle import CORNERS
from fullcar.recordings.compare import Comparison, compare
from fullcar.seed.cases import table3_cases

_log = logging.getLogger("fullcar.dashboard")

MAX_RUN_S = 600.0
"""Longest run (s) one dashboard update simulates: 5 cases × 600 k samples at 1 kHz."""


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
    windows: dict[str, float] = field(default_factory=dict)
    """Each case's own run (s) its RMS and crest factor are taken over (:func:`own_windows`)."""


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
    own = fullcar.simulation.default_durations(list(sc.values()))
    duration = float(np.max(own))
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
    windows = own_windows(labels, own, y, r.fs, table)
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
                    windows=windows,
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


def own_windows(labels: list[str], own_s: np.ndarray, y: np.ndarray, fs: float,
                table: list[dict]) -> dict[str, float]:
    """Each case's RMS and crest factor over its own run — its default duration
    (:func:`fullcar.simulation.default_durations`: the crossing and the settling), rounded
    up to whole half-seconds — rewritten into ``table``'s rows; the windows (s) by case.

    Why: the simulation's time base is the slowest case's, so an RMS over it (a mean over
    the samples) fell for case A when only the current setting slowed down (2.00 → 1.85
    m/s²). A case's energy and peak are sums and maxima of a response that has settled in
    its own window; they stay on the common run (what the seed's Figure 7 compares)."""
    windows = {}
    for k, (label, row) in enumerate(zip(labels, table)):
        n = min(int(round(float(np.ceil(own_s[k] * 2) / 2) * fs)) + 1, y.shape[1])
        part = y[k, :n]
        rms = float(np.sqrt(np.mean(part ** 2)))
        row.update(rms=rms, crest_factor=row["peak"] / rms if rms > 0 else float("nan"))
        windows[label] = (n - 1) / fs
    return windows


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



class Snapshot(NamedTuple):
    """What one update reads, copied from the session, so a worker never sees a setting change
    under it: :func:`compute`'s arguments, in its order."""

    settings: Settings
    vehicle: fullcar.Vehicle
    recording: fullcar.Recording | None = None
    offset_s: float = 0.0
    align: bool = True
    event: fullcar.Event | None = None
    noise_rms: float | None = None


def compute_or_error(snapshot: Snapshot | tuple) -> Result | str:
    """compute() for a snapshot, or the sentence that says why not. Never raises: it runs in
    a worker thread when served."""
    settings, vehicle, recording, offset_s, align, event, noise_rms = snapshot
    try:
        return compute(settings, vehicle, recording, offset_s=offset_s, align=align,
                       event=event, noise_rms=noise_rms)
    except ValueError as exc:  # an implausible setting: say so, keep the last views
        return f"Not simulated: {exc}"
    except MemoryError:
        return ("Not simulated: this setting needs more memory than the server has free; "
                "shorten the road or raise the speed, and try again.")
    except Exception as exc:  # a bug, not the user's doing: say so plainly, log it
        _log.exception("dashboard update failed")
        return (f"Not simulated: an internal error ({type(exc).__name__}); the views show "
                "the last setting. Please report it with the scenario JSON (Downloads).")

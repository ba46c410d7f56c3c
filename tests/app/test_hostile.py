"""Random and hostile parameters: a finite result or a ValueError, never NaN, a hang or a crash.

The budget here is small so CI stays quick; FULLCAR_FUZZ_EXAMPLES raises it for a longer run
(e.g. FULLCAR_FUZZ_EXAMPLES=5000 pytest tests/app/test_hostile.py
tests/recordings/test_recording.py).
"""

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fullcar

EXAMPLES = int(os.environ.get("FULLCAR_FUZZ_EXAMPLES", "60"))
COUNTS = {"simulated": 0, "refused": 0}
TABLE1 = fullcar.Vehicle().to_dict()
FIELDS = list(TABLE1)
# Scalings of Table 1: mostly plausible to odd (×0.2 … ×5), often absurd (10⁻³ … 10³),
# sometimes garbage — so that most examples reach a simulation, and the rest the refusals.
def _mostly(good: st.SearchStrategy, bad: st.SearchStrategy) -> st.SearchStrategy:
    """``good`` three times in four, else ``bad`` (one_of would merge repeated branches)."""
    return st.integers(0, 3).flatmap(lambda k: good if k < 3 else bad)


factors = _mostly(st.floats(min_value=-0.7, max_value=0.7).map(lambda e: 10.0 ** e),
                  st.one_of(st.floats(min_value=-3, max_value=3).map(lambda e: 10.0 ** e),
                            st.floats(allow_nan=True, allow_infinity=True)))


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.dictionaries(st.sampled_from(FIELDS), factors, max_size=6).map(
           lambda d: {k: TABLE1[k] * v if TABLE1[k] else v for k, v in d.items()}),
       # Four plausible pressures three times in four, else any floats (NaN, inf, negative).
       _mostly(st.lists(st.floats(min_value=0.5, max_value=4.0), min_size=4, max_size=4),
               st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=4,
                        max_size=4)),
       _mostly(st.floats(min_value=0.5, max_value=200.0),
               st.floats(allow_nan=True, allow_infinity=True)),
       st.floats(min_value=1.0, max_value=5e3))
def test_random_vehicle_and_scenario_give_finite_results_or_an_input_error(fields, pressures,
                                                                           speed, fs):
    # Only the documented FullCarInputError may escape: numpy's LinAlgError (a ValueError)
    # or any other exception is a bug and fails the test.
    try:
        sc = fullcar.Scenario(vehicle=fullcar.Vehicle(**fields), pressures=tuple(pressures),
                              speed_kmh=speed)
        r = fullcar.simulate(sc, fs=fs, duration=2.0, outputs=["body_acc_FL", "heave"])
    except fullcar.FullCarInputError as exc:
        assert type(exc) in (fullcar.FullCarInputError, fullcar.RecordingError)
        COUNTS["refused"] += 1
        return
    assert np.all(np.isfinite(r["body_acc_FL"])) and np.all(np.isfinite(r["heave"]))
    COUNTS["simulated"] += 1


def test_the_parameter_fuzz_really_simulates():
    # Runs after the fuzz (file order): a fuzz whose examples are all refused tests nothing
    # but the refusals. Measured: 28–38 of 60 simulate (5–20 before the draws were weighted).
    print("parameter fuzz:", COUNTS)
    assert COUNTS["simulated"] >= EXAMPLES // 5, COUNTS


def test_absurd_sizes_are_refused_with_a_message():
    with pytest.raises(ValueError, match="GiB"):
        fullcar.simulate([fullcar.Scenario()] * 2000, fs=20000.0, duration=30.0)
    with pytest.raises(ValueError, match="limit"):
        fullcar.simulate(fullcar.Scenario(), fs=1e6, duration=100.0)


@settings(max_examples=max(EXAMPLES // 3, 10), deadline=None,
          suppress_health_check=list(HealthCheck))
@given(st.floats(min_value=0.005, max_value=0.4), st.floats(min_value=0.05, max_value=3.0),
       st.floats(min_value=2.0, max_value=150.0), st.sampled_from([100.0, 400.0, 1000.0, 3000.0]),
       st.floats(min_value=0.0, max_value=2000.0), st.floats(min_value=0.0, max_value=5e6),
       st.floats(min_value=0.005, max_value=0.2), st.sampled_from(list(fullcar.BUMP_SHAPES)))
def test_contact_model_under_harsh_drives(height, length, speed, fs, ct, k_stop, travel, shape):
    """Harsh bumps, fast drives, stiff stops: a finite result whose contact facts are
    consistent (no tensile load, flights within the run), or a FullCarInputError."""
    v = fullcar.Vehicle(ctf=ct, ctr=ct, k_stop_f=k_stop, k_stop_r=k_stop, bump_travel_f=travel,
                        bump_travel_r=travel, rebound_travel_f=travel, rebound_travel_r=travel)
    sc = fullcar.Scenario(vehicle=v, road=fullcar.Bump(shape=shape, height=height,
                                                       length=length), speed_kmh=speed)
    try:
        r = fullcar.simulate(sc, fs=fs, duration=3.0, outputs=["body_acc_FL", "tyre_force_RR"])
    except fullcar.FullCarInputError:
        return
    assert np.all(np.isfinite(r["body_acc_FL"])) and np.all(np.isfinite(r["tyre_force_RR"]))
    assert np.all(r.min_tyre_load >= 0)
    assert np.all((r.airborne_s >= 0) & (r.airborne_s <= r.t[-1] + 1e-9))
    # A flying wheel carries no load: its dynamic tyre force is exactly −F0 there.
    f0 = v.static_wheel_loads()[3]
    assert np.all(r["tyre_force_RR"][0] >= -f0 - 1e-6 * f0)

"""Two-slope dampers (MODEL.md, "Dampers: compression and rebound") against the independent
integrator on the scalar equations (tests/reference.py), and the symmetric case as the seed's."""

import numpy as np
import pytest

import fullcar
from tests.reference import reference_body_acc_fl

TWO_AND_A_HALF = fullcar.Vehicle(cf_rebound=2.5 * 3924.0, cr_rebound=2.5 * 2943.0)


@pytest.mark.parametrize("speed_kmh", [10.0, 25.0])
@pytest.mark.parametrize("contact", ["unilateral", "linear"])
@pytest.mark.parametrize("pressures", [(2.3, 2.3, 2.3, 2.3), (1.5, 1.5, 2.3, 2.3)])
def test_rebound_at_two_and_a_half_times_compression_against_solve_ivp(speed_kmh, contact,
                                                                       pressures):
    sc = fullcar.Scenario(vehicle=TWO_AND_A_HALF, pressures=pressures, speed_kmh=speed_kmh,
                          contact=contact)
    duration = 0.5 + (TWO_AND_A_HALF.wheelbase + 0.45) / (speed_kmh / 3.6) + 1.5
    errors = []
    for fs in (1000.0, 4000.0):
        r = fullcar.simulate(sc, fs=fs, duration=duration, outputs=["body_acc_FL"])
        ref = reference_body_acc_fl(sc, r.t, unilateral=contact == "unilateral")
        errors.append(np.abs(r["body_acc_FL"][0] - ref).max() / np.abs(ref).max())
    # Measured at 1 kHz: 0.3e-4 … 1.0e-3 of the peak (25 km/h, linear tyre), the goal
    # 5e-3. The error is the first-order hold of the sampled road, not the switching: it falls
    # as h² (×1/16 at 4 kHz, measured 15.4–16.1); a slope switched at a sample boundary
    # instead of at v = 0 would leave an O(h) error (×1/4).
    assert errors[0] <= 2.5e-3, f"max error {errors[0]:.3g} of the peak at 1 kHz"
    assert errors[1] <= errors[0] / 10, f"1 kHz {errors[0]:.3g}, 4 kHz {errors[1]:.3g}"


def test_the_slopes_change_the_response_and_a_swapped_slope_is_seen():
    # With rebound at 2.5× compression the seed's bump response changes by ~60 % of its
    # peak; the slopes swapped (compression 2.5× rebound) is another car again.
    base = fullcar.simulate(fullcar.Scenario(), duration=3.0)["body_acc_FL"][0]
    two = fullcar.simulate(fullcar.Scenario(vehicle=TWO_AND_A_HALF),
                           duration=3.0)["body_acc_FL"][0]
    swapped = fullcar.Vehicle(cf=2.5 * 3924.0, cr=2.5 * 2943.0, cf_rebound=3924.0,
                              cr_rebound=2943.0)
    other = fullcar.simulate(fullcar.Scenario(vehicle=swapped), duration=3.0)["body_acc_FL"][0]
    peak = np.abs(base).max()
    assert np.abs(two - base).max() > 0.3 * peak
    assert np.abs(other - two).max() > 0.3 * peak


def test_a_symmetric_damper_given_twice_is_the_seeds_damper():
    # cf_rebound = cf is the seed's symmetric damper: the same run as None, bit for bit.
    v = fullcar.Vehicle(cf_rebound=3924.0, cr_rebound=2943.0)
    names = ["body_acc_FL", "wheel_acc_RR", "tyre_force_FR", "susp_defl_RL"]
    a = fullcar.simulate(fullcar.Scenario(vehicle=v), duration=3.0, outputs=names)
    b = fullcar.simulate(fullcar.Scenario(), duration=3.0, outputs=names)
    for name in names:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_a_batch_mixing_symmetric_and_two_slope_cars_gives_each_its_own_run():
    cars = [fullcar.Vehicle(), TWO_AND_A_HALF, fullcar.Vehicle(cr_rebound=8000.0)]
    batch = fullcar.simulate([fullcar.Scenario(vehicle=v) for v in cars], duration=2.5)
    for j, v in enumerate(cars):
        alone = fullcar.simulate(fullcar.Scenario(vehicle=v), duration=2.5)
        np.testing.assert_allclose(batch["body_acc_FL"][j], alone["body_acc_FL"][0],
                                   rtol=0, atol=1e-9)


def test_rebound_coefficients_are_validated_and_kept_in_json():
    with pytest.raises(fullcar.FullCarInputError, match="cf_rebound"):
        fullcar.Vehicle(cf_rebound=-1.0)
    with pytest.raises(fullcar.FullCarInputError, match="cr_rebound"):
        fullcar.Vehicle(cr_rebound=float("nan"))
    assert fullcar.Vehicle.from_json(TWO_AND_A_HALF.to_json()) == TWO_AND_A_HALF
    assert fullcar.Vehicle.from_json(fullcar.Vehicle().to_json()).cf_rebound is None
    np.testing.assert_array_equal(TWO_AND_A_HALF.damper_rebound,
                                  [9810.0, 9810.0, 7357.5, 7357.5])


def test_a_rerun_takes_the_coasts_modes_from_the_cache_and_equals_a_fresh_run(monkeypatch):
    # A small run keeps each coasting state's modes beside its pieces, one entry per scenario
    # (fullcar.solver.piecewise.MODE_CACHE); a re-run in another order loads them into the
    # slots its cached pieces take, instead of an eigendecomposition each — the results as
    # a fresh run's. Some kept, some not: the middle two cases first, then all four.
    from fullcar.solver import pieces, piecewise, systems
    table3 = [(2.3, 2.3, 2.3, 2.3), (1.5, 2.3, 2.3, 2.3), (2.3, 1.5, 2.3, 2.3),
              (1.5, 1.5, 2.3, 2.3)]
    scen = [fullcar.Scenario(vehicle=TWO_AND_A_HALF, pressures=p) for p in table3]
    loaded = []
    start = piecewise.PiecewiseRun._start_pool

    def counting(self, *args):
        start(self, *args)
        loaded.append(int(self._modes_loaded.sum()))
    monkeypatch.setattr(piecewise.PiecewiseRun, "_start_pool", counting)

    def clear():
        pieces.PIECE_CACHE.clear()
        piecewise.MODE_CACHE.clear()
        systems.SYSTEM_CACHE.clear()
    clear()
    fresh = fullcar.simulate(scen, duration=4.0)
    assert len(piecewise.MODE_CACHE) == len(scen)
    again = fullcar.simulate(scen[::-1], duration=4.0)
    clear()
    fullcar.simulate(scen[1:3], duration=4.0)
    mixed = fullcar.simulate(scen, duration=4.0)
    assert loaded[0] == 0 and loaded[1] >= len(scen) and 2 <= loaded[3] < loaded[1]
    for name in ("body_acc_FL", "wheel_acc_FR", "tyre_force_RL"):
        np.testing.assert_allclose(again[name][::-1], fresh[name], rtol=0, atol=1e-12,
                                   err_msg=name)
        np.testing.assert_allclose(mixed[name], fresh[name], rtol=0, atol=1e-12,
                                   err_msg=name)
    np.testing.assert_array_equal(again.lift_offs[::-1], fresh.lift_offs)


@pytest.mark.parametrize("rebound", [
    {"cf_rebound": 2.5 * 3924.0, "cr_rebound": 2.5 * 2943.0},
    {"cf_rebound": 2.5 * 3924.0},                      # the rear dampers' rows disabled
])
def test_two_slope_dampers_without_stops_carry_eight_guard_rows_with_sixteens_results(
        monkeypatch, rebound):
    # Without stops a chunk carries the tyres' and the dampers' guards alone, rows 4–7 the
    # dampers' (contact.kinds_in_use), each with its state bit 12–15. The same cars with stops
    # whose travel is never reached carry all sixteen, and a chunk with such a car beside them
    # does too: every run the same. Asymmetric pressures, so a left damper's row taken for
    # the right's (or for a stop's bit) would show.
    from fullcar.solver import piecewise
    rows = []
    init = piecewise.PiecewiseRun.__init__

    def spying(self, *args, **kwargs):
        init(self, *args, **kwargs)
        rows.append(self.g.index.tolist())
    monkeypatch.setattr(piecewise.PiecewiseRun, "__init__", spying)
    far = {f"{kind}_travel_{axle}": 1.0 for kind in ("bump", "rebound") for axle in "fr"}
    bare = fullcar.Vehicle(**rebound)
    stops = fullcar.Vehicle(**rebound, k_stop_f=1e5, k_stop_r=2e5, **far)
    table3 = [(2.3, 2.3, 2.3, 2.3), (1.5, 2.3, 2.3, 2.3), (2.3, 1.5, 2.3, 2.3),
              (1.5, 1.5, 2.3, 2.3)]

    def run(cars):
        return fullcar.simulate([fullcar.Scenario(vehicle=v, pressures=p, speed_kmh=12.0)
                                 for v, p in zip(cars, table3 * 2)], duration=4.0)
    compact = run([bare] * 4)
    full = run([stops] * 4)
    mixed = run([bare] * 4 + [stops])
    assert rows == [[0, 1, 2, 3, 12, 13, 14, 15], list(range(16)), list(range(16))]
    assert compact.lift_offs.sum() > 0 and full.stop_hits.sum() == 0
    for name in ("body_acc_FL", "pitch_acc", "roll_acc", "wheel_acc_FR", "tyre_force_RL",
                 "susp_defl_RR"):
        scale = np.abs(compact[name]).max()
        for other in (full[name], mixed[name][:4]):
            np.testing.assert_allclose(other, compact[name], rtol=0, atol=1e-12 * scale,
                                       err_msg=name)
    for other in (full, mixed):
        np.testing.assert_array_equal(other.lift_offs[:4], compact.lift_offs)
        np.testing.assert_allclose(other.airborne_s[:4], compact.airborne_s, atol=1e-12)
        np.testing.assert_allclose(other.min_tyre_load[:4], compact.min_tyre_load,
                                   rtol=1e-12)

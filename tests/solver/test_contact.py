"""The unilateral tyre (and suspension stops) against independent integrators and analysis."""

import numpy as np
import pytest

import fullcar
from tests.reference import reference_body_acc_fl, static_loads

TABLE3 = [(2.3, 2.3, 2.3, 2.3), (1.5, 2.3, 2.3, 2.3), (2.3, 1.5, 2.3, 2.3), (1.5, 1.5, 2.3, 2.3)]


@pytest.mark.parametrize("speed_kmh", [10.0, 20.0, 30.0])
@pytest.mark.parametrize("ct", [0.0, 500.0])
def test_unilateral_against_solve_ivp_table3(speed_kmh, ct):
    vehicle = fullcar.Vehicle(ctf=ct, ctr=ct)
    scenarios = [fullcar.Scenario(vehicle=vehicle, pressures=p, speed_kmh=speed_kmh)
                 for p in TABLE3]
    duration = 0.5 + (vehicle.wheelbase + 0.45) / (speed_kmh / 3.6) + 0.6
    r = fullcar.simulate(scenarios, fs=1000.0, duration=duration, outputs=["body_acc_FL"])
    assert r.lift_off.all(), "the seed's bump should lift every wheel at these speeds"
    for j, sc in enumerate(scenarios):
        ref = reference_body_acc_fl(sc, r.t)
        peak = np.abs(ref).max()
        err = np.abs(r["body_acc_FL"][j] - ref).max()
        # Measured: 0.4e-4 (10 km/h) … 3.4e-4 (30 km/h) of the peak, the first-order hold of
        # the sampled road; the goal is 2e-3. The linear tyre is 8–50 % off here.
        assert err <= 1e-3 * peak, f"case {j}: max error {err:.3g} vs peak {peak:.3g} m/s²"


def test_unilateral_against_solve_ivp_when_the_road_changes_after_a_landing():
    # A bump (8 cm, 0.45 m, as 12 straight pieces), then 0.5 m on, a 1 cm ramp over 0.5 m:
    # the rear wheels land while the road under them still changes, so the closed form
    # that carries an all-on-road stretch (fullcar.solver._kernels.walk._scan) runs across
    # the start of the linear solution's tail, where the output rows stop holding linear
    # values. Measured: 2.4e-4 of the peak; with that stretch cut at the wrong sample
    # (its blocks not split at the tail's start), 4.3e-3.
    xs = np.linspace(0.0, 0.45, 13)
    prof = fullcar.Profile(distance=(*xs, 0.95, 1.45),
                           height=(*(0.08 * np.sin(np.pi * xs / 0.45)), 0.0, 0.01))
    sc = fullcar.Scenario(road=prof, speed_kmh=20.0)
    duration = sc.t_start + (sc.vehicle.wheelbase + 1.45) / sc.speed + 0.6
    r = fullcar.simulate(sc, fs=1000.0, duration=duration, outputs=["body_acc_FL"])
    assert r.lift_offs[0].all(), "every wheel should leave the road over this bump"
    ref = reference_body_acc_fl(sc, r.t)
    err = np.abs(r["body_acc_FL"][0] - ref).max()
    assert err <= 1e-3 * np.abs(ref).max(), err


def test_small_bump_never_leaves_the_road_and_equals_the_linear_model():
    sc = fullcar.Scenario(road=fullcar.Bump(height=0.01, length=0.45), speed_kmh=15.0)
    r = fullcar.simulate([sc, sc.with_(contact="linear")], outputs=["body_acc_FL",
                                                                    "tyre_force_RR"])
    assert not r.lift_off.any() and (r.min_tyre_load > 1000).all()
    for name in r.names:
        np.testing.assert_array_equal(r[name][0], r[name][1])


def test_wheel_dropped_off_a_step_flies_and_lands_at_the_analytic_time():
    # A soft, undamped suspension (k = 1 N/m): the flying wheel's only force is −F0, so it
    # falls at a = F0/m_u and lands where the road (D below) meets the tyre's free radius,
    # z = −D + F0/k_t: after √(2 (D − F0/k_t) / a).
    v = fullcar.Vehicle(kf=1.0, kr=1.0, cf=0.0, cr=0.0)
    depth, fs = 0.05, 10_000.0
    drop = fullcar.Profile(distance=(0.0, 1e-4), height=(0.0, -depth), width=1.0,
                           offset=v.wf / 2)
    sc = fullcar.Scenario(vehicle=v, road=drop, speed_kmh=10.0)
    r = fullcar.simulate(sc, fs=fs, duration=0.6, outputs=["tyre_force_FL", "wheel_disp_FL"])
    f0 = static_loads(v)[0]
    a = f0 / v.mf
    flight = np.sqrt(2 * (depth - f0 / sc.tyre_stiffness[0]) / a)
    off = np.flatnonzero(r["tyre_force_FL"][0] == -f0)   # a flying wheel carries no load
    first_run = off[:np.argmax(np.diff(off) > 1)] if np.any(np.diff(off) > 1) else off
    t_lift, t_land = r.t[first_run[0]], r.t[first_run[-1]]
    assert abs((t_land - t_lift) - flight) <= 2 / fs, (t_land - t_lift, flight)
    z = r["wheel_disp_FL"][0, first_run]
    # The 1 N/m spring's own force over the 30 mm fall: 7e-6 of a (measured).
    np.testing.assert_allclose(np.diff(z, 2) * fs ** 2, -a, rtol=2e-5)
    assert r.lift_offs[0, 0] >= 1 and r.lift_offs[0, 1:].sum() == 0
    assert r.airborne_s[0, 0] >= flight - 1 / fs


def test_bump_stop_adds_its_stiffness_in_a_slow_ramp():
    # Quasi-static: the wheel's tyre force balances the suspension force, so the slope of
    # tyre force against deflection is k_f below the stop's travel and k_f + k_stop beyond.
    k_stop, travel = 2e5, 0.006
    v = fullcar.Vehicle(k_stop_f=k_stop, k_stop_r=k_stop, bump_travel_f=travel)
    ramp = fullcar.Bump(shape="trapezoid", height=0.15, length=10.0, ramp=5.0, width=1.0,
                        offset=v.wf / 2)
    sc = fullcar.Scenario(vehicle=v, road=ramp, speed_kmh=1.0)
    r = fullcar.simulate(sc, fs=200.0, duration=19.0, outputs=["tyre_force_FL",
                                                               "susp_defl_FL"])
    up = slice(int(1.0 * r.fs), int(18.0 * r.fs))                 # the rising ramp
    defl, force = r["susp_defl_FL"][0, up], r["tyre_force_FL"][0, up]
    below = defl < travel - 1e-3
    beyond = defl > travel + 1e-3
    assert below.sum() > 50 and beyond.sum() > 50 and r.stop_hits[0, 0] == 1
    slope_below = np.polyfit(defl[below], force[below], 1)[0]
    slope_beyond = np.polyfit(defl[beyond], force[beyond], 1)[0]
    assert slope_below == pytest.approx(v.kf, rel=0.02)
    assert slope_beyond == pytest.approx(v.kf + k_stop, rel=0.02)
    without = fullcar.simulate(sc.with_(vehicle=v.replace(k_stop_f=0.0, k_stop_r=0.0)),
                               fs=200.0, duration=19.0, outputs=["susp_defl_FL"])
    assert without.stop_hits.sum() == 0
    assert np.max(without["susp_defl_FL"]) > np.max(r["susp_defl_FL"]) + 1e-3


def _late_stop_scenarios():
    # A 3 cm step under the left track only and a 2 mm rebound travel: the FR stop engages
    # ~0.1 s after the road's last change (the front wheels' step; the rear never reach it
    # in 1 s), so the walk starts in the stretch where the outputs' linear tail is left to
    # the piecewise run and written up to the walk's first sample.
    v = fullcar.Vehicle(k_stop_f=1e5, k_stop_r=1e5, bump_travel_f=0.2, rebound_travel_f=0.002)
    step = fullcar.Profile(distance=(0.0, 1e-4), height=(0.0, 0.03), width=1.0,
                           offset=v.wf / 2)
    sc = fullcar.Scenario(vehicle=v, road=step, speed_kmh=10.0)
    return [sc, sc.with_(pressures=(1.5, 2.3, 2.3, 2.3)), sc.with_(contact="linear",
                                                                   vehicle=fullcar.Vehicle())]


@pytest.mark.parametrize("case", ["table3", "late_stop"])
def test_forced_direct_path_matches_the_closed_form_path(monkeypatch, case):
    # The stretches on the road use the closed form; on the fallback (no modal basis) they
    # are stepped like the flights. Both are exact, so they agree to rounding.
    if case == "table3":
        sc = [fullcar.Scenario(pressures=p, vehicle=fullcar.Vehicle(ctf=300.0, ctr=300.0))
              for p in TABLE3[:2]]
        duration = 2.5
    else:
        sc, duration = _late_stop_scenarios(), 1.0
    names = ["body_acc_FL", "wheel_acc_RR", "wheel_acc_FL", "susp_defl_FL"]
    r1 = fullcar.simulate(sc, duration=duration, outputs=names)
    if case == "late_stop":
        assert r1.stop_hits[:2, 1].min() >= 1 and r1.stop_hits[2].sum() == 0
    monkeypatch.setattr(fullcar.solver.linear, "_COND_LIMIT", 0.0)
    r2 = fullcar.simulate(sc, duration=duration, outputs=names)
    for name in r1.names:
        scale = np.abs(r1[name]).max()
        np.testing.assert_allclose(r2[name], r1[name], atol=1e-8 * scale, err_msg=name)
    np.testing.assert_allclose(r2.airborne_s, r1.airborne_s, atol=1e-9)
    np.testing.assert_array_equal(r2.stop_hits, r1.stop_hits)


def test_contact_setting_is_validated():
    with pytest.raises(ValueError, match=r"Scenario\.contact must be one of unilateral, linear"):
        fullcar.Scenario(contact="sticky")
    with pytest.raises(ValueError, match="k_stop_f must be ≥ 0"):
        fullcar.Vehicle(k_stop_f=-1.0)
    with pytest.raises(ValueError, match=r"bump_travel_r must be ≥ 0\.001"):
        fullcar.Vehicle(bump_travel_r=0.0)


@pytest.mark.parametrize("cars, guard_index, states", [
    # tyres and stops (guard rows 0–11 = guards 0–11)
    ({"k_stop_f": 1e5, "k_stop_r": 2e5}, list(range(12)),
     [0b0000_0000_0110, 0b0001_0010_0011, 0b1000_0100_1110, 0]),
    # two-slope dampers without stops: rows 4–7 are guards 12–15, the dampers' bits
    ({"cf_rebound": 9000.0, "cr_rebound": 7000.0}, [0, 1, 2, 3, 12, 13, 14, 15],
     [0b0110_0000_0000_1111, 0b1001_0000_0000_0101, 0b1111_0000_0000_0011,
      0b0001_0000_0000_1110]),
])
def test_contact_state_systems_are_the_base_plus_one_difference_per_guard(cars, guard_index,
                                                                          states):
    # The solver builds any contact state from the all-on-road system and one difference per
    # flipped guard (each guard row's by its state bit); here against piece_system of that
    # state directly.
    from fullcar.solver.contact import piece_system
    from fullcar.solver.pieces import PieceTables
    v = fullcar.Vehicle(ctf=300.0, **cars)
    scen = [fullcar.Scenario(vehicle=v, pressures=p) for p in TABLE3]
    kt = np.stack([s.tyre_stiffness for s in scen])
    names = ["body_acc_FL", "wheel_acc_RR", "tyre_force_FR", "susp_defl_RL"]
    pieces = PieceTables([v] * 4, kt, names, 1000.0, guard_index=np.array(guard_index))
    states = np.array(states)
    for shift in range(4):   # every scenario in every state, states mixed in one batch
        mixed = np.roll(states, shift)
        direct = piece_system([v] * 4, kt, mixed, names)
        summed = pieces.system(np.arange(4), mixed)
        for key in ("a", "b", "b_rate", "f", "c", "d", "d_rate", "e"):
            ref = getattr(direct, key)
            np.testing.assert_allclose(getattr(summed, key), ref,
                                       atol=1e-12 * max(np.abs(ref).max(), 1.0), err_msg=key)


@pytest.mark.parametrize("height, length, ct, contact", [
    (0.01, 0.45, 0.0, "unilateral"),    # never leaves the road: the minimum is a dip
    (0.01, 0.10, 0.0, "unilateral"),    # a short bump: the rear tyres' minimum comes after
                                        # the road's last change, in the free decay
    (0.02, 0.45, 500.0, "unilateral"),  # damped tyres, near lift-off
    (0.05, 0.45, 0.0, "unilateral"),    # the seed's bump: every wheel flies
    (0.08, 0.45, 500.0, "unilateral"),
    (0.05, 0.45, 0.0, "linear"),        # the tyre pulls: its time below zero and the count
    (0.01, 0.10, 0.0, "linear"),        # linear tyres' rows are filled only as far as the
                                        # bound says too: the rear minimum in the free decay
])
def test_contact_statistics_equal_those_read_off_the_whole_tyre_forces(height, length, ct,
                                                                      contact):
    # The statistics come from the solver's guard rows, which stop once a bound certifies
    # that the rest cannot matter; the tyre-force outputs run the whole record. F0 plus the
    # dynamic force is the total load, so both must tell the same minimum, time off and count.
    vehicle = fullcar.Vehicle(ctf=ct, ctr=ct)
    speeds = (8.0, 15.0, 27.0, 40.0)
    scenarios = [fullcar.Scenario(vehicle=vehicle, road=fullcar.Bump(height=height,
                                                                     length=length),
                                  speed_kmh=v, pressures=(1.6, 2.3, 2.0, 2.9), contact=contact)
                 for v in speeds]
    names = [f"tyre_force_{c}" for c in ("FL", "FR", "RL", "RR")]
    r = fullcar.simulate(scenarios, fs=1000.0, duration=12.0, outputs=names)
    f0 = vehicle.static_wheel_loads()
    load = f0[None, :, None] + np.stack([r[n] for n in names], axis=1)      # (N, 4, T)
    tol = 1e-6 * f0.max()
    if contact == "unilateral":
        np.testing.assert_allclose(r.min_tyre_load, np.maximum(load.min(axis=2), 0.0),
                                   atol=tol)
    else:
        pulls = load < 0
        np.testing.assert_allclose(r.min_tyre_load, load.min(axis=2), atol=tol)
        np.testing.assert_allclose(r.airborne_s, pulls.sum(axis=2) / r.fs, atol=1.5 / r.fs)
        assert (r.lift_offs == (pulls[:, :, 1:] & ~pulls[:, :, :-1]).sum(axis=2)
                + pulls[:, :, 0]).all()


def test_scenarios_with_different_cars_in_one_batch_match_each_alone():
    # Vehicle parameters are stacked once per distinct car (fullcar.model.vehicle.vehicle_table):
    # a batch mixing cars must give each the result it gets alone.
    light = fullcar.Vehicle(ms=900.0, ctf=300.0)
    stiff = fullcar.Vehicle(kf=40_000.0, k_stop_f=2e5, bump_travel_f=0.02)
    batch = [fullcar.Scenario(), fullcar.Scenario(vehicle=light), fullcar.Scenario(vehicle=stiff),
             fullcar.Scenario(vehicle=light, speed_kmh=22.0)]
    together = fullcar.simulate(batch, duration=4.0, outputs=["body_acc_FL", "susp_defl_FL"])
    for j, sc in enumerate(batch):
        alone = fullcar.simulate([sc], duration=4.0, outputs=["body_acc_FL", "susp_defl_FL"])
        for name in together.names:
            np.testing.assert_allclose(together[name][j], alone[name][0], rtol=0,
                                       atol=1e-9 * np.abs(alone[name][0]).max())
        np.testing.assert_array_equal(together.lift_offs[j], alone.lift_offs[0])


def test_a_rerun_from_cached_systems_and_contact_states_equals_a_fresh_run():
    # Small runs keep the systems and contact states they built (fullcar.solver.systems' and
    # fullcar.solver.pieces' caches) and a re-run starts from them; in another order, so each
    # must reach its own row's systems and slots.
    from fullcar.solver import pieces, systems
    v = fullcar.Vehicle(ctf=300.0)
    scen = [fullcar.Scenario(vehicle=v, pressures=p) for p in TABLE3]
    pieces.PIECE_CACHE.clear()
    systems.SYSTEM_CACHE.clear()
    fresh = fullcar.simulate(scen, fs=500.0, duration=3.0)
    # One entry per scenario, each with the all-on-road state and a flight at least.
    assert len(pieces.PIECE_CACHE) == len(scen)
    kept = pieces.PIECE_CACHE._entries.values()     # (the cache has no listing of its own)
    assert all(states.size >= 2 and flat.shape[0] == states.size for states, flat in kept)
    again = fullcar.simulate(scen[::-1], fs=500.0, duration=3.0)
    assert fresh.lift_off.any()
    for name in ("body_acc_FL", "wheel_acc_FR", "tyre_force_RL"):
        np.testing.assert_allclose(again[name][::-1], fresh[name], rtol=0, atol=1e-12,
                                   err_msg=name)
    np.testing.assert_array_equal(again.lift_offs[::-1], fresh.lift_offs)
    np.testing.assert_allclose(again.airborne_s[::-1], fresh.airborne_s, atol=1e-15)
    # Some seen, some not: the two middle cases from the cache, the outer ones built.
    pieces.PIECE_CACHE.clear()
    systems.SYSTEM_CACHE.clear()
    fullcar.simulate(scen[1:3], fs=500.0, duration=3.0)
    mixed = fullcar.simulate(scen, fs=500.0, duration=3.0)
    np.testing.assert_allclose(mixed["body_acc_FL"], fresh["body_acc_FL"], rtol=0, atol=1e-12)


@pytest.mark.parametrize("rebound", [None, 2.5])
def test_a_pool_or_slot_table_that_fills_up_grows_and_the_walk_resumes(monkeypatch, rebound):
    # The walk builds contact states into a pool sized for a few per scenario and stops when
    # it is full; the driver grows it and resumes. Room for one state only (and slot tables
    # of one) forces a stop at nearly every new state: the result must not change. With
    # two-slope dampers (rebound 2.5× compression) the pool holds each state's modes too.
    from fullcar.solver import piecewise as switching
    slopes = {} if rebound is None else {"cf_rebound": rebound * 3924.0,
                                         "cr_rebound": rebound * 2943.0}
    v = fullcar.Vehicle(ctf=300.0, k_stop_f=2e5, k_stop_r=2e5, bump_travel_f=0.02,
                        bump_travel_r=0.02, **slopes)
    scen = [fullcar.Scenario(vehicle=v, pressures=p, road=fullcar.Bump(height=0.08),
                             speed_kmh=20.0) for p in TABLE3]
    roomy = fullcar.simulate(scen, fs=500.0, duration=3.0)
    assert (roomy.stop_hits > 0).any() and roomy.lift_off.any()
    from fullcar.solver import pieces
    pieces.PIECE_CACHE.clear()      # nothing from the first run's cache: all built again
    for name in ("_POOL_PER_SCENARIO", "_SLOTS", "_POOL_TWO_SLOPE", "_SLOTS_TWO_SLOPE"):
        monkeypatch.setattr(switching, name, 1)
    grown = []
    grow = switching.PiecewiseRun._grow
    monkeypatch.setattr(switching.PiecewiseRun, "_grow",
                        lambda self: (grown.append(1), grow(self))[1])
    tight = fullcar.simulate(scen, fs=500.0, duration=3.0)
    assert len(grown) >= 4
    for name in ("body_acc_FL", "susp_defl_RR", "tyre_force_FL"):
        np.testing.assert_allclose(tight[name], roomy[name], rtol=0,
                                   atol=1e-9 * np.abs(roomy[name]).max(), err_msg=name)
    np.testing.assert_array_equal(tight.stop_hits, roomy.stop_hits)

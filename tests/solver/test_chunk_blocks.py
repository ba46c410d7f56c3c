"""Chunks run one after another take their systems from blocks built at once; chunks on
threads build their own: the same outputs, bit for bit."""

import numpy as np
import pytest

import fullcar
import fullcar.simulation as simulation


@pytest.mark.parametrize("block", [20, 256])
def test_systems_built_in_blocks_give_the_threads_outputs(monkeypatch, block):
    monkeypatch.setattr(simulation, "_SYSTEM_BLOCK", block)
    cases = [fullcar.Scenario(pressures=(p, 2.3, 2.3, q)) for p in np.linspace(1.3, 3.0, 10)
             for q in (1.6, 2.3, 2.9, 3.2, 2.0, 1.4, 2.6)]                  # 70 > CACHED_RUNS
    kw = dict(fs=500.0, duration=3.0, outputs=["body_acc_FL", "tyre_force_FR"], chunk_size=9)
    one = fullcar.simulate(cases, workers=1, **kw)
    two = fullcar.simulate(cases, workers=2, **kw)
    for name in kw["outputs"]:
        assert np.array_equal(one[name], two[name])
    assert np.array_equal(one.airborne_s, two.airborne_s)
    assert np.array_equal(one.lift_offs, two.lift_offs)


def test_scenarios_sharing_car_and_tyres_share_one_build_with_each_its_own_rows():
    # Three distinct tyre-stiffness rows among ten scenarios of one car, out of order: each
    # scenario gets its own system, equal to a build of every scenario bit for bit.
    from fullcar.solver import systems
    car = fullcar.Vehicle()
    pressures = [(1.5, 2.3, 2.3, 2.3), (2.8, 2.3, 2.3, 2.0), (2.3, 2.3, 2.3, 2.3)]
    order = [2, 0, 1, 1, 2, 0, 0, 2, 1, 2]
    kt = np.stack([fullcar.Scenario(pressures=pressures[i]).tyre_stiffness for i in order])
    names = ["body_acc_FL", "tyre_force_RR"]
    shared = systems.car_systems([car] * len(order), kt, names)
    alone = systems.build([car] * len(order), kt, names)
    for field in ("a", "b", "b_rate", "c", "d", "d_rate", "lam", "vec", "vinv"):
        assert np.array_equal(getattr(shared, field), getattr(alone, field)), field
    for field in ("h", "j", "r", "g0", "enabled"):
        assert np.array_equal(getattr(shared.guards, field), getattr(alone.guards, field))
    assert systems._shared([car] * len(order), kt) is not None     # it was shared
    # Cars that are other objects, or rows mostly distinct: built as they are.
    assert systems._shared([car, fullcar.Vehicle()] * 5, kt) is None
    assert systems._shared([car] * 3, kt[[0, 1, 2]]) is None

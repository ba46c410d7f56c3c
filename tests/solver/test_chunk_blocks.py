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

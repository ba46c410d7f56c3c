"""The seed explorer: its variants against MODEL.md's independent figures, and the roll-arm
setting (the seed's eq. (3) as printed) against the scalar equations."""

import numpy as np
import pytest

import fullcar
from fullcar.seed.explorer import explorer_markdown, seed_explorer
from tests.reference import accelerations


@pytest.fixture(scope="module")
def rows():
    return {r["variant"]: r for r in seed_explorer()}


def test_variants_near_and_far_from_the_seed(rows, capsys):
    # MODEL.md ("What the model says about the seed's claim"), linear tyre at 15 km/h:
    # eq. (3) as printed gives B ≈ +32 %, C ≈ +22 %, D negative; the softened tyre's own
    # deflection ≈ +27 %; the defaults are negative, two thirds as much with the unilateral tyre.
    eq3 = rows["eq. (3) as printed"]["delta_linear"]
    assert eq3["B"] == pytest.approx(32, abs=2) and eq3["C"] == pytest.approx(22, abs=2)
    assert eq3["D"] < 0
    soft = rows["softened tyre's deflection"]["delta_linear"]
    assert soft["B"] == pytest.approx(27, abs=2)
    default = rows["model defaults"]
    assert all(v < 0 for v in default["delta"].values())
    assert all(v < 0 for v in default["delta_linear"].values())
    ratio = default["delta"]["B"] / default["delta_linear"]["B"]
    assert ratio == pytest.approx(2 / 3, abs=0.1)
    assert rows["softened tyre's deflection"]["near"] == {"B": True, "C": True, "D": True}
    assert rows["eq. (3) as printed"]["near"] == {"B": True, "C": False, "D": False}
    assert not any(rows["model defaults"]["near"].values())
    table = explorer_markdown(list(rows.values()))
    assert "| **seed reported** | +30.5 % | +27.0 % | +28.2 %" in table
    assert table.count("\n") == len(rows) + 3


def test_roll_arm_setting_matches_the_scalar_equations_as_printed():
    v = fullcar.Vehicle(roll_arm=1.0)
    kt = v.nominal_tyre_stiffness
    a, _ = fullcar.state_space(v, kt)
    rng = np.random.default_rng(3)
    q, qd = rng.normal(size=7), rng.normal(size=7)
    ref = accelerations(v, kt, q, qd, np.zeros(4), arm=1.0)
    np.testing.assert_allclose(a[7:] @ np.concatenate([q, qd]), ref, rtol=1e-12)
    # The wheels stay where they are on the road: a strip under the left track still lifts
    # FL and RL only.
    strip = fullcar.Bump(width=0.3, offset=v.wf / 2, height=0.02)
    r = fullcar.simulate(fullcar.Scenario(vehicle=v, road=strip), outputs=["road_FL",
                                                                          "road_FR"])
    assert r["road_FL"].max() > 0.019 and r["road_FR"].max() == 0.0
    with pytest.raises(ValueError, match="roll_arm"):
        fullcar.Vehicle(roll_arm=1.5)
    with pytest.raises(ValueError, match=r"Vehicle.l1 must be ≤ 10 m \(a physical bound\)"):
        fullcar.Vehicle(l1=300.0)

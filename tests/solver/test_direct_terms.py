"""direct_terms against zeroing the unwritten tail and then add_direct: bit for bit, with
the road level before and after its span of change (u read once there) or changing
throughout."""

import numpy as np
import pytest

from fullcar.solver._kernels.direct import direct_terms
from fullcar.solver._kernels.linear import add_direct, change_span


def _road(rng, level: tuple[int, int] | None) -> np.ndarray:
    """(3, 4, 40) inputs: random throughout (level None), or level but for samples
    lo+1 … hi (a bump's run: u[k] = u[0] up to lo, u[k] = u[T−1] after hi)."""
    u = rng.standard_normal((3, 4, 40))
    if level is not None:
        lo, hi = level
        u[:, :, :lo + 1] = u[:, :, :1]
        u[:, :, hi + 1:] = u[:, :, -1:]
        u[1, 2] = 0.0              # a wheel the feature never reaches
    return u


@pytest.mark.parametrize("level", [None, (5, 20), (0, 38), (12, 12)])
@pytest.mark.parametrize("p_from, k_from", [(0, 7), (2, 0), (3, 40), (5, 40), (1, 99),
                                            (0, 22), (2, 15)])
def test_direct_terms_equal_zeroing_then_add_direct(p_from, k_from, level):
    rng = np.random.default_rng(p_from + k_from)
    y = rng.standard_normal((3, 5, 40))
    d = rng.standard_normal((3, 5, 4)) * (rng.random((3, 5, 4)) < 0.6)   # some zero terms
    d[0, 1] = 0.0                                                          # a row of none
    u = _road(rng, level)
    want = y.copy()
    want[:, p_from:, k_from:] = 0.0
    add_direct(want, d, u)
    got = y.copy()
    got[:, p_from:, k_from:] = np.nan     # unwritten: whatever is there is not read
    direct_terms(got, d, u, p_from, k_from, *change_span(u))
    assert np.array_equal(got, want)


def test_a_level_road_throughout():
    rng = np.random.default_rng(7)
    u = np.broadcast_to(rng.standard_normal((3, 4, 1)), (3, 4, 30)).copy()
    assert change_span(u) == (-1, -1)
    y = rng.standard_normal((3, 5, 30))
    d = rng.standard_normal((3, 5, 4))
    want = y.copy()
    want[:, 2:, 10:] = 0.0
    add_direct(want, d, u)
    got = y.copy()
    direct_terms(got, d, u, 2, 10, -1, -1)
    assert np.array_equal(got, want)

"""direct_terms against zeroing the unwritten tail and then add_direct: bit for bit."""

import numpy as np
import pytest

from fullcar.solver._kernels.direct import direct_terms
from fullcar.solver._kernels.linear import add_direct


@pytest.mark.parametrize("p_from, k_from", [(0, 7), (2, 0), (3, 40), (5, 40), (1, 99)])
def test_direct_terms_equal_zeroing_then_add_direct(p_from, k_from):
    rng = np.random.default_rng(p_from + k_from)
    y = rng.standard_normal((3, 5, 40))
    d = rng.standard_normal((3, 5, 4)) * (rng.random((3, 5, 4)) < 0.6)   # some zero terms
    u = rng.standard_normal((3, 4, 40))
    want = y.copy()
    want[:, p_from:, k_from:] = 0.0
    add_direct(want, d, u)
    got = y.copy()
    got[:, p_from:, k_from:] = np.nan     # unwritten: whatever is there is not read
    direct_terms(got, d, u, p_from, k_from)
    assert np.array_equal(got, want)

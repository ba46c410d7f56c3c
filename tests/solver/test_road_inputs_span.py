"""A large call's road inputs, evaluated once per distinct input and shared, against
wheel_inputs of every scenario, and the change span against the scan of the whole array."""

import numpy as np
import pytest

import fullcar
from fullcar.model.road import wheel_inputs
from fullcar.solver._kernels.linear import change_span
from fullcar.solver.road_inputs import road_inputs_and_span


def _args(speeds, roads):
    car = fullcar.Vehicle()
    n = len(roads)
    return (roads, np.tile(car.wheel_y, (n, 1)), np.asarray(speeds, float), np.full(n, 0.5),
            np.full(n, car.wheelbase), np.arange(3001) / 1000.0)


@pytest.mark.parametrize("speeds, roads", [
    ([4.0] * 20, [fullcar.Bump()] * 20),                                 # one distinct input
    ([4.0, 6.0] * 10, [fullcar.Bump()] * 20),                            # two
    ([4.0] * 10 + [5.0] * 10, [fullcar.Bump()] * 10 + [fullcar.Bump(height=0.03)] * 10),
    (list(np.linspace(3.0, 9.0, 20)), [fullcar.Bump()] * 20),            # all distinct
    ([4.0] * 3, [fullcar.Bump()] * 3),                                   # small: the cache's
])
def test_shared_inputs_equal_each_scenario_s(speeds, roads):
    args = _args(speeds, roads)
    u, span = road_inputs_and_span(*args)
    want = wheel_inputs(*args)
    assert np.array_equal(u, want)
    assert span == change_span(want)


def test_level_road_has_no_span():
    args = _args([4.0] * 12, [fullcar.Bump(offset=40.0, width=1.0)] * 12)   # meets no wheel
    u, span = road_inputs_and_span(*args)
    assert span == (-1, -1) and not u.any()


def test_a_run_s_next_chunk_with_the_same_inputs_gets_the_same_array():
    last: dict = {}
    args = _args([4.0] * 20, [fullcar.Bump()] * 20)
    u1, span1 = road_inputs_and_span(*args, last=last)
    u2, span2 = road_inputs_and_span(*args, last=last)
    assert u2 is u1 and span2 == span1
    other = _args([4.0] * 19, [fullcar.Bump()] * 19)       # a shorter last chunk: its rows
    u3, _ = road_inputs_and_span(*other, last=last)
    assert np.shares_memory(u3, u1) and u3.flags.c_contiguous
    assert np.array_equal(u3, wheel_inputs(*other))
    longer = _args([4.0] * 25, [fullcar.Bump()] * 25)      # more scenarios: made anew
    u5, _ = road_inputs_and_span(*longer, last=last)
    assert not np.shares_memory(u5, u1) and np.array_equal(u5, wheel_inputs(*longer))
    assert road_inputs_and_span(*args, last=last)[0].base is u5    # then the 20 are its rows
    two = _args([4.0, 6.0] * 5, [fullcar.Bump()] * 10)     # two inputs: the pattern must match
    u6, _ = road_inputs_and_span(*two, last=last)
    assert np.array_equal(u6, wheel_inputs(*two))
    faster = _args([5.0] * 20, [fullcar.Bump()] * 20)
    u4, span4 = road_inputs_and_span(*faster, last=last)
    assert np.array_equal(u4, wheel_inputs(*faster)) and span4 == change_span(u4)


class _Racing(dict):
    """A memo another thread updates just after this one has read it (``race`` is called
    once, right after the first read)."""

    race = None

    def get(self, key, default=None):
        value = super().get(key, default)
        race, self.race = self.race, None
        if race is not None:
            race()
        return value

    def __getitem__(self, key):
        return self.get(key)


def test_a_memo_updated_by_another_thread_between_reads_gives_this_chunk_s_inputs():
    # simulate's threads share the memo: a chunk that found its key must get its own array,
    # not the one another chunk put there a moment later.
    mine = _args([4.0] * 20, [fullcar.Bump()] * 20)
    theirs = _args([6.0] * 20, [fullcar.Bump()] * 20)
    last = _Racing()
    road_inputs_and_span(*mine, last=last)
    last.race = lambda: road_inputs_and_span(*theirs, last=last)
    u, span = road_inputs_and_span(*mine, last=last)
    want = wheel_inputs(*mine)
    assert np.array_equal(u, want) and span == change_span(want)

"""The dashboard's update path under random settings: every setting the widgets allow (and
vehicle values from plausible to absurd) ends in finite views or a "Not simulated: …" message
that names the problem, never an internal error and never an exception out of the watcher.

Budget: FULLCAR_FUZZ_EXAMPLES (default 60) / 2 examples; each is a full dashboard update."""

import os

import numpy as np
import param
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.dashboard import Dashboard
from app.session.settings import Settings, VehicleSettings

EXAMPLES = max(8, int(os.environ.get("FULLCAR_FUZZ_EXAMPLES", "60")) // 2)
DASH = Dashboard()   # one dashboard, many updates: state left by one example must not break
SIMULATED = {"views": 0, "refused": 0}


def _strategy(p: param.Parameter) -> st.SearchStrategy:
    if isinstance(p, param.Boolean):
        return st.booleans()
    if isinstance(p, param.Selector):
        return st.sampled_from(list(p.objects))
    lo, hi = p.bounds
    if isinstance(p, param.Integer):
        return st.integers(min_value=lo, max_value=hi)
    return st.floats(min_value=lo, max_value=hi)


SETTING_NAMES = [n for n, p in Settings.param.objects().items()
                 if n != "name" and isinstance(p, param.Number | param.Selector | param.Boolean)
                 and (not isinstance(p, param.Number) or None not in (p.bounds or (None,)))]
VEHICLE_NAMES = [n for n, p in VehicleSettings.param.objects().items()
                 if n != "name" and isinstance(p, param.Number)]


@st.composite
def vehicle_values(draw) -> dict:
    names = draw(st.lists(st.sampled_from(VEHICLE_NAMES), max_size=3, unique=True))
    out = {}
    for n in names:
        p = VehicleSettings.param[n]
        value = p.default * 10.0 ** draw(st.floats(min_value=-2, max_value=2)) if p.default \
            else draw(st.floats(min_value=0, max_value=1e4))
        lo, hi = p.bounds or (None, None)   # what the widget lets a user type
        out[n] = min(max(value, lo if lo is not None else -np.inf),
                     hi if hi is not None else np.inf)
    return out


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.fixed_dictionaries({}, optional={n: _strategy(Settings.param[n])
                                           for n in SETTING_NAMES}),
       vehicle_values())
def test_any_setting_gives_finite_views_or_a_plain_refusal(setting, vehicle):
    defaults = {k: v for k, v in VehicleSettings().param.values().items() if k != "name"}
    DASH.session.vehicle_settings.param.update(**defaults | vehicle)
    # Each example starts from the defaults (a refused setting left behind would make the
    # next examples refusals too); the watcher runs the update, and nothing escapes it.
    base = {k: v for k, v in Settings().param.values().items() if k != "name"}
    DASH.session.settings.param.update(**base | setting)
    DASH.updater.update()
    if DASH.error_pane.visible:
        text = DASH.error_pane.object
        assert text.startswith("Not simulated: ") and "internal error" not in text, text
        SIMULATED["refused"] += 1
    else:
        r = DASH.session.result
        for name, y in r.traces.items():
            assert np.all(np.isfinite(y)), name
        for case, pair in r.deltas.items():   # the energy-delta bars, and the table's numbers
            assert np.all(np.isfinite(pair)), (case, pair,
                                               str(DASH.session.settings.param.values()))
        SIMULATED["views"] += 1


def test_the_fuzz_really_simulated():
    # Runs after the fuzz (file order). Measured in six runs of 30: 20 to 26 reach the
    # views (most refusals are bumps that meet no wheel); a third is far below that, so
    # this fails only if the fuzz stopped simulating.
    print("dashboard fuzz:", SIMULATED)
    assert SIMULATED["views"] >= EXAMPLES // 3, SIMULATED

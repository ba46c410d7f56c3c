"""The dashboard's state without a server: a change → the sources hold the right numbers."""

import csv
import json
import re

import numpy as np
import pytest

import fullcar
from app.dashboard import Dashboard
from app.session import settings as fullcar_state
from app.views.decimation import minmax_decimate
from tests.app.loops import run_fresh


@pytest.fixture
def dash():
    return Dashboard()


def _energy(scenarios, signal="body_acc_FL", duration=None):
    r = fullcar.simulate(scenarios, outputs=[signal], duration=duration)
    return fullcar.signal_energy(r[signal], r.fs), r


def assert_trace_is(dash, name: str, reference: np.ndarray) -> None:
    """The traces' plot keeps trace ``name`` as ``reference`` (full rate) and draws samples
    of it (decimated for the screen), each at its own time."""
    t_full, y_full = dash.ride.traces.full[name]
    np.testing.assert_allclose(y_full, reference, rtol=1e-9, atol=1e-12)
    drawn = dash.ride.traces.sources[name].data
    at = np.searchsorted(t_full, np.asarray(drawn["t"]))
    np.testing.assert_array_equal(t_full[at], drawn["t"])
    np.testing.assert_allclose(drawn["y"], reference[at], rtol=1e-9, atol=1e-12)


def test_pressure_change_updates_traces_and_bars_with_the_right_numbers(dash):
    dash.session.settings.pressure_FL = 1.7
    e, r = _energy([fullcar.Scenario(), fullcar.Scenario(pressures=(1.7, 2.3, 2.3, 2.3))],
                   duration=dash.session.result.t[-1])
    bars = dash.ride.energy.source.data["delta"]
    assert bars[6] == pytest.approx(100 * (e[1] / e[0] - 1), rel=1e-9)
    assert_trace_is(dash, "current", r["body_acc_FL"][1])


def test_table3_bars_and_seed_markers(dash):
    e, _ = _energy([fullcar.Scenario(pressures=p) for p in
                    [(2.3,) * 4, (1.5, 2.3, 2.3, 2.3), (2.3, 1.5, 2.3, 2.3), (1.5, 1.5, 2.3, 2.3)]])
    bars = dash.ride.energy.source.data["delta"]
    np.testing.assert_allclose(bars[0:6:2], 100 * (e[1:] / e[0] - 1), rtol=1e-9)
    rep = dict(zip([x[0] for x in dash.ride.energy.reported.data["x"]],
                   dash.ride.energy.reported.data["delta"]))
    assert rep == {"B": 30.5, "C": 27.0, "D": 28.2}


def test_presets_and_driving_side(dash):
    dash.controls.apply_preset("B")
    assert dash.session.settings.pressures() == (1.5, 2.3, 2.3, 2.3)  # RHD: passenger is FL
    dash.session.settings.drive = "LHD"
    dash.controls.apply_preset("B")
    assert dash.session.settings.pressures() == (2.3, 1.5, 2.3, 2.3)  # LHD: passenger is FR
    assert "driver" in dash.controls.pressure_sliders["FL"].label
    # The preset buttons' tooltips name the wheels they deflate on this side too.
    tips = {b.label: b.description for b in dash.controls.presets.objects}
    assert "(FR)" in tips["B"] and "(FL)" in tips["C"]
    dash.controls.apply_preset("A")
    assert dash.session.settings.pressures() == (2.3,) * 4


def test_bump_and_signal_settings_reach_the_simulation(dash):
    dash.session.settings.param.update(bump_height=0.02, speed_kmh=30.0, signal="heave_acc")
    r = fullcar.simulate(fullcar.Scenario(speed_kmh=30.0, road=fullcar.Bump(height=0.02)),
                         outputs=["heave_acc"], duration=dash.session.result.t[-1])
    assert_trace_is(dash, "A", r["heave_acc"][0])
    assert "heave_acc" in dash.ride.traces.figure.yaxis.axis_label


def test_vehicle_edit_changes_modes_and_invalid_values_are_refused(dash):
    before = dash.frequency.modes_pane.object
    dash.session.vehicle_settings.ms = 1400.0
    assert dash.frequency.modes_pane.object != before
    with pytest.raises(ValueError):
        dash.session.vehicle_settings.ms = -3.0


def test_spectrograms_share_one_colour_scale(dash):
    top = max(10 * np.log10(dash.session.result.spectrograms[k].energy.max())
              for k in ("baseline", "current"))
    assert dash.spectrograms.plot.mapper.high == pytest.approx(top)
    assert dash.spectrograms.plot.mapper.low == pytest.approx(top - 60)


def test_example_recording_and_garbage_upload(dash):
    assert not dash.ride.traces.items["measured"].visible   # no recording: not in the legend
    rec = dash.uploads.load_example()
    assert rec is not None and dash.session.result.comparison is not None
    assert len(dash.ride.traces.sources["measured"].data["y"]) > 100
    assert dash.ride.traces.items["measured"].visible
    assert dash.session.result.comparison.metrics["correlation"] > 0.8
    assert dash.uploads.add("junk.csv", b"\x00\x01\x02") is None
    assert dash.uploads.message.startswith("junk.csv: this is not a text file")
    assert dash.uploads.recording is rec  # the good one stays active


def test_downloads(dash):
    rows = list(csv.reader(dash.downloads.signals()))
    assert rows[0][0] == "t (s)" and len(rows) == dash.session.result.t.size + 1
    energy = list(csv.reader(dash.downloads.energy()))
    assert energy[0][-1] == "seed_reported_delta_pct" and energy[2][0] == "B"
    scenario = json.load(dash.downloads.scenario())
    assert scenario["settings"]["pressure_FL"] == 2.3 and scenario["vehicle"]["ms"] == 1136


def test_csv_cells_are_escaped():
    from fullcar.cli.commands import csv_safe
    assert csv_safe("=HYPERLINK(1)") == "'=HYPERLINK(1)" and csv_safe("-x") == "'-x"
    assert csv_safe(-1.5) == -1.5 and csv_safe("B") == "B"


def test_estimate_and_sweep_views(dash):
    dash.estimate_view.estimate()
    assert "first" in dash.estimate_view.pane.object  # no recording yet
    dash.uploads.load_example()  # synthetic: 2.3 bar at 14 km/h
    dash.session.settings.speed_kmh = 14.0
    dash.estimate_view.estimate()
    est = dash.session.estimation
    assert abs(est["FL"].value - 2.3) < 0.15
    assert len(dash.ride.traces.sources["fitted"].data["y"]) > 100
    assert dash.ride.traces.items["fitted"].visible
    dash.sweeps.run()
    heat = dash.sweeps.heat.data
    assert len(heat["delta"]) == 169
    i = [k for k, (a, b) in enumerate(zip(heat["fl"], heat["fr"])) if a == 2.2 and b == 2.2]
    e, _ = _energy([fullcar.Scenario(speed_kmh=14.0),
                    fullcar.Scenario(speed_kmh=14.0, pressures=(2.2, 2.2, 2.3, 2.3))])
    assert heat["delta"][i[0]] == pytest.approx(100 * (e[1] / e[0] - 1), rel=1e-6)
    assert len(dash.sweeps.speed["B"].data["delta"]) == 11
    dash.session.settings.pressure_FL = 1.6
    assert dash.sweeps.marker.data["fl"] == [1.6]


def test_library_shared_between_sessions(dash):
    other = Dashboard()  # a second session on the same server (same data directory)
    dash.uploads.load_example()
    dash.library.case.value = "A"
    dash.library.date.value = "2026-12-01"
    dash.library.pressures["FL"].value = 2.3
    dash.library.save_active()
    assert "Saved as #1" in dash.library.message.object
    dash.library.save_active()
    assert "Already in the library as #1" in dash.library.message.object
    other.library.refresh()
    assert list(other.library.entries.options.values()) == [1]
    other.library.entries.value = 1
    other.library.open_selected()
    assert other.uploads.recording is not None and other.session.result.comparison is not None
    rows = list(csv.reader(other.library._export_list()))
    assert rows[1][1] == "example_drive.csv" and rows[1][rows[0].index("case")] == "A"
    assert other.library._export_original().read() == \
        (dash.uploads.active_bytes()[1])
    other.library.delete_selected()
    assert other.library.entries.options == {}


def test_vehicle_json_load_and_contact_patch(dash):
    class Event:
        new = fullcar.Vehicle(ms=1300.0).to_json().encode()
    dash.controls.load_vehicle(Event())
    assert dash.session.vehicle_settings.ms == 1300.0
    assert dash.session.result.scenarios["A"].vehicle.ms == 1300.0
    Event.new = b'{"ms": 1000, "wings": 2}'
    dash.controls.load_vehicle(Event())
    assert dash.error_pane.visible and "wings" in dash.error_pane.object
    before = dash.session.result.table[0]["energy"]
    dash.session.settings.contact_patch = True
    assert dash.session.result.scenarios["current"].contact_patch is not None
    assert dash.session.result.table[0]["energy"] < before  # the patch smooths the bump's edges


def test_frequency_view_draws_the_library_response_and_the_bump_spectrum(dash):
    from fullcar.analysis.frequency import FRF_HZ, road_energy_share
    dash.session.settings.pressure_FL = 1.5
    src = dash.frequency.plot.sources
    fr = fullcar.frequency_response([fullcar.Scenario(), fullcar.Scenario(
        pressures=(1.5, 2.3, 2.3, 2.3))], FRF_HZ)
    mag = np.abs(fr["body_acc_FL"][:, 0])
    np.testing.assert_allclose(src["A"].data["mag"], mag[0], rtol=1e-12)
    np.testing.assert_allclose(src["current"].data["mag"], mag[1], rtol=1e-12)
    change = np.array(dash.frequency.plot.ratio.data["change"])
    at = np.argmin(np.abs(FRF_HZ - 8.5))
    assert change[at] == pytest.approx(-27, abs=2)          # MODEL.md: ≈ −27 % at 8.5 Hz
    assert len(dash.frequency.plot.modes.data["f"]) == 7
    # The half-sine's energy spectrum, closed form: |Z| ∝ |cos(π f T) / (1 − 4 f² T²)|.
    bump = fullcar.Bump()
    duration = bump.length / (15.0 / 3.6)
    share = road_energy_share(bump, 15.0, FRF_HZ)
    x = FRF_HZ * duration
    ref = np.abs(np.cos(np.pi * x) / np.where(np.abs(1 - 4 * x ** 2) < 1e-12, 1e-12,
                                               1 - 4 * x ** 2)) ** 2
    ref = 100 * ref / ref.max()
    np.testing.assert_allclose(share, ref, atol=0.5)


def test_random_road_choice_reaches_every_case(dash):
    dash.session.settings.param.update(road="random road (ISO 8608)", iso_class="D",
                                       road_length=40.0, road_seed=7, speed_kmh=30.0)
    scen = dash.session.result.scenarios
    roads = {sc.road for sc in scen.values()}
    assert len(roads) == 1                      # one road for every case on screen
    road = roads.pop()
    assert isinstance(road, fullcar.RandomRoad)
    assert (road.iso_class, road.length, road.seed) == ("D", 40.0, 7)
    e, _ = _energy([fullcar.Scenario(road=road, speed_kmh=30.0)])
    row = next(r for r in dash.session.result.table if r["case"] == "A")
    assert row["energy"] == pytest.approx(e[0], rel=1e-9)
    assert "road" in fullcar_state.SCENARIO_PARAMS and "iso_class" in fullcar_state.SCENARIO_PARAMS


def test_seed_explorer_card(dash):
    assert "Not computed yet" in dash.seed_view.table.object
    dash.session.settings.speed_kmh = 20.0
    dash.seed_view.run()
    text = dash.seed_view.table.object
    assert text.startswith("At 20 km/h, RHD")
    from fullcar.seed.explorer import seed_explorer
    rows = {r["variant"]: r for r in seed_explorer(speed_kmh=20.0)}
    line = next(x for x in text.splitlines() if x.startswith("| eq. (3) as printed"))
    assert f"{rows['eq. (3) as printed']['delta_linear']['B']:+.1f} %" in line


def test_frequency_view_phase(dash):
    from fullcar.analysis.frequency import FRF_HZ
    h = fullcar.frequency_response(fullcar.Scenario(), FRF_HZ)["body_acc_FL"][0, 0]
    phase = np.array(dash.frequency.plot.sources["A"].data["phase"])
    np.testing.assert_allclose(np.exp(1j * np.radians(phase)), h / np.abs(h), atol=1e-9)


def test_a_bad_upload_limit_turns_uploads_off_with_a_message(monkeypatch):
    monkeypatch.setenv("FULLCAR_UPLOAD_LIMIT_MB", "inf")
    d = Dashboard()                          # the page still builds and simulates
    assert d.session.result is not None
    assert d.uploads.add("x.csv", b"t,a\n0,1\n1,2\n") is None
    from app.views.text import md_text
    assert md_text("FULLCAR_UPLOAD_LIMIT_MB must be a number of MiB") in d.uploads.message


def test_an_update_that_fails_says_so_and_keeps_the_last_views(dash, monkeypatch):
    import app.session.compute as compute_module  # where the update's compute() is called
    before = dash.session.result

    def out_of_memory(*args, **kwargs):
        raise MemoryError
    monkeypatch.setattr(compute_module, "compute", out_of_memory)
    dash.session.settings.pressure_FL = 1.7            # no exception escapes the watcher
    assert dash.error_pane.visible and "memory" in dash.error_pane.object
    assert dash.session.result is before


def test_work_per_update_is_bounded_before_it_starts(dash):
    before = dash.session.result
    dash.session.settings.param.update(road="random road (ISO 8608)", road_length=500.0,
                                       speed_kmh=1.0)
    assert dash.error_pane.visible and "at most 600 s" in dash.error_pane.object
    assert dash.session.result is before                 # nothing was simulated
    dash.session.settings.speed_kmh = 30.0
    assert not dash.error_pane.visible and dash.session.result is not before


def test_a_refused_drop_leaves_the_widgets_value(dash):
    dash.uploads.dropper.value = {"garbage.csv": b"\x00\x01 not text", "ok.csv":
                                  b"time,acc\n" + b"".join(f"{i / 100:.2f},9.8{i % 9}\n".encode()
                                                          for i in range(400))}
    assert list(dash.uploads.dropper.value) == ["ok.csv"]
    assert dash.uploads.recording is not None and dash.uploads.recording.name == "ok.csv"


def _served(start, busy) -> None:
    """``start()`` as in a served session (app/session/jobs.py: the work in a worker thread,
    what it gives on the event loop's next tick), asserting it left the loop free (``busy()``
    right after), then the loop kept running until ``busy()`` is false."""
    import asyncio

    from panel.io.state import set_curdoc

    async def session() -> None:
        loop = asyncio.get_running_loop()

        class ServedDocument:   # what the job runner reads of a served Document
            session_context = True

            def add_next_tick_callback(self, callback) -> None:
                loop.call_soon(callback)

        with set_curdoc(ServedDocument()):
            start()
            assert busy()                  # returned at once: the work runs in a worker
            for _ in range(1200):
                await asyncio.sleep(0.05)
                if not busy():
                    return
        raise AssertionError("the job did not finish")
    run_fresh(session())


def test_heavy_work_runs_off_the_event_loop_and_fills_the_views(dash):
    _served(dash.sweeps.run, lambda: dash.sweeps.button.disabled)
    assert len(dash.sweeps.heat.data["delta"]) == 169 and not dash.sweeps.button.disabled
    _served(dash.seed_view.run, lambda: dash.seed_view.button.disabled)
    assert dash.seed_view.table.object.startswith("At 15 km/h")


def test_heavy_work_that_fails_says_so(dash, monkeypatch):
    from app.views.sweeps import SweepsView

    def refuse(*args):
        raise ValueError("too big")
    monkeypatch.setattr(SweepsView, "calculate", staticmethod(refuse))
    _served(dash.sweeps.run, lambda: dash.sweeps.button.disabled)
    assert dash.error_pane.visible and "Sweep not computed: too big" in dash.error_pane.object
    assert not dash.sweeps.button.disabled



def test_a_bump_under_no_wheel_is_refused_in_plain_words(dash):
    # Found by tests/app/test_dashboard_fuzz.py: a 0.1 m bump centred between the wheels meets
    # none, every response is zero and every energy change 0/0 (NaN bars, no word said).
    before = dash.session.result
    dash.session.settings.param.update(bump_width=0.1, bump_offset=0.0)
    assert dash.error_pane.visible and "no wheel meets the road feature" in \
        dash.error_pane.object and "0.10 m wide" in dash.error_pane.object
    assert dash.session.result is before
    dash.session.settings.bump_offset = 0.75            # under the left wheels: simulated again
    assert not dash.error_pane.visible and np.isfinite(dash.session.result.deltas["D"]).all()


def test_the_vehicle_form_is_derived_from_the_vehicle():
    # Table 1 is typed once (fullcar.vehicle); a field added there appears in the form.
    from dataclasses import fields

    from app.session.settings import VehicleSettings
    names = {f.name for f in fields(fullcar.Vehicle)}
    assert set(VehicleSettings.param) - {"name"} == names
    assert VehicleSettings().vehicle() == fullcar.Vehicle()
    p = VehicleSettings.param["ms"]
    assert p.bounds == (1.0, 20_000.0) and "kg" in p.label
    assert VehicleSettings.param["cf"].bounds[0] == 0.0   # no damper allowed


def test_an_importer_bug_is_reported_as_ours_not_as_the_files(dash, monkeypatch):
    def broken(*_args, **_kwargs):
        raise TypeError("planted bug")
    # A bug inside one of the importer's stages, where the dashboard cannot see it.
    monkeypatch.setattr(fullcar.recordings.recording, "place_samples", broken)
    assert dash.uploads.add("fine.csv", b"t,a\n0,1\n0.01,2\n") is None
    msg = dash.uploads.message
    assert "internal error (TypeError)" in msg and "not a problem of the file" in msg
    assert dash.session.result is not None                      # the dashboard goes on


def test_the_import_options_project_a_tilted_mount_on_gravity(dash):
    from tests.recordings.test_recording import _tilted_three_axes
    data, _ = _tilted_three_axes(25.0, n=1500)
    u = dash.uploads
    assert u.add("tilted.csv", data) is not None           # auto: projected by default
    assert u.recording.acc_column.startswith("vertical (projection of ax")
    assert "column" not in u.options() and "vertical" not in u.options()   # auto, as used
    u.vertical.value = "axis"
    u.acc_column.value = "az (m/s^2)"
    u.reimport_active()
    assert u.recording.acc_column == "az (m/s^2)"                  # one axis, as chosen
    u.vertical.value = "gravity"
    u.reimport_active()
    assert u.recording.acc_column.startswith("vertical (projection of ax")
    assert u.acc_column.value == u.recording.acc_column            # shown, though no column
    assert re.search(r"the mount is tilted 2[45]\.\d°", u.message)   # 25° in the data
    assert dash.session.result.comparison is not None                      # the views took it
    assert u.options() == {**{k: v for k, v in u.options().items() if k != "vertical"},
                           "vertical": "gravity"} and "column" not in u.options()


def test_a_drives_crossings_are_listed_chosen_and_give_their_speed(dash):
    from tests.drives import drive, phone_csv
    t, acc = drive((10.0, 15.0, 20.0), (12.0, 31.0, 47.0), fs=100.0)
    name = '<b onmouseover="x()">drive</b>.csv'
    assert dash.uploads.add(name, phone_csv(t, acc, tilt_deg=0.0)) is not None
    found = dash.measured.events.found
    assert found is not None and len(found.events) >= 3
    table = dash.measured.events.table.object
    assert "<b" not in table and "&lt;b" in table            # the file's name is text
    assert table.count("\n| ") >= 3 and "km/h" in table
    whole_lag = dash.session.result.comparison.lag_s
    k = min(range(len(found.events)), key=lambda i: abs(found.events[i].t - 31.0))
    dash.measured.events.select.value = k
    c = dash.session.result.comparison
    ev = found.events[k]
    t_start = dash.session.result.scenarios["current"].t_start       # the simulated arrival
    assert c.lag_s + t_start == pytest.approx(ev.t, abs=0.1)  # aligned on this crossing
    assert c.metrics["overlap_s"] <= ev.window[1] - ev.window[0] + 2 / c.fs
    assert "the crossing at 31." in dash.ride.metrics_pane.object
    assert not dash.measured.events.use_speed.disabled
    dash.measured.events.use_speed.clicks += 1
    assert dash.session.settings.speed_kmh == pytest.approx(round(ev.speed_kmh, 1))
    assert dash.session.result.scenarios["current"].speed_kmh == \
        pytest.approx(dash.session.settings.speed_kmh)
    dash.measured.events.select.value = -1                             # the whole recording again
    assert dash.session.result.comparison.metrics["overlap_s"] > ev.window[1] - ev.window[0]
    # The whole file is aligned by cross-correlation on one of its crossings, any one.
    assert min(abs(whole_lag + t_start - e.t) for e in found.events) < 0.1


def test_the_estimate_card_fits_every_crossing_and_says_the_detectable_drop(dash):
    from tests.drives import drive, phone_csv
    t, acc = drive((10.0, 15.0, 20.0), (12.0, 31.0, 47.0), fs=100.0)
    dash.uploads.add("drive.csv", phone_csv(t, acc, tilt_deg=0.0))
    dash.session.settings.bump_height = 0.02
    view = dash.estimate_view
    assert view.rate.value == 100.0                                  # from the recording
    # The sensor's noise: the high-passed recording's RMS where no crossing is.
    quiet = dash.measured.events.found.quiet
    hp = fullcar.highpass(dash.uploads.recording.acc, 100.0)
    assert view.noise.value == pytest.approx(float(np.sqrt(np.mean(hp[quiet] ** 2))))
    view.crossings.value = "all"
    dash.estimate_view.estimate()
    text = dash.estimate_view.pane.object
    est = dash.session.estimation
    assert est.events_used == len(dash.measured.events.found.events) >= 3
    assert f"{est.events_used} crossings" in text and "speed #3" in text
    assert "noise floor" in text and "FL " in text
    dash.estimate_view.detect()
    assert "Detectability" in view.detect_pane.object and "FMVSS 138 warns at 0.57" in \
        view.detect_pane.object
    assert len(view.source.data["speed"]) >= 9
    drops = view.source.data["drop"]
    assert all(d > 0 for d in drops)
    assert view.spans["UN R141"].location == pytest.approx(0.2 * 2.3)


def test_the_road_card_shows_the_chosen_roads_settings(dash):
    from app.views.controls import ROAD_SETTINGS
    features = dash.sidebar_cards[1].objects[2]          # Speed and road: its third row
    def names():
        return {w.objects[0].name if hasattr(w, "objects") else w.name for w in features}
    bump_labels = {dash.session.settings.param[n].label for n in ROAD_SETTINGS["bump"]}
    assert names() == bump_labels
    dash.session.settings.road = "random road (ISO 8608)"
    assert names() == {dash.session.settings.param[n].label for n in ROAD_SETTINGS["random"]}
    dash.session.settings.road = "bump"
    assert names() == bump_labels


def test_a_slider_move_does_not_search_the_recording_again(dash, monkeypatch):
    # The crossings and the noise floor are found once per recording, not on every update.
    dash.uploads.load_example()
    import sys

    import fullcar.recordings.events
    compare_module = sys.modules["fullcar.recordings.compare"]   # (fullcar.compare is the function)
    calls = []
    real = fullcar.recordings.events.search_events
    monkeypatch.setattr(compare_module, "search_events",
                        lambda *a, **k: calls.append(1) or real(*a, **k))
    dash.session.settings.pressure_FL = 1.9
    assert dash.session.result.comparison is not None and calls == []
    assert np.isfinite(dash.session.result.comparison.metrics["noise_rms"])


def test_recording_controls_appear_once_there_is_a_recording(dash):
    # A new session's page leaves out what means nothing without a recording (which one,
    # its offset and alignment, the crossings): fewer models to build and lay out.
    def shown(widget) -> bool:
        return any(widget is w for w in _walk(page))
    page = dash.__panel__()
    assert not shown(dash.uploads.offset_s) and not shown(dash.measured.events.select)
    assert shown(dash.uploads.dropper)
    dash.uploads.load_example()
    assert shown(dash.uploads.offset_s) and shown(dash.uploads.align)
    assert shown(dash.measured.events.select) and shown(dash.measured.events.use_speed)


def _walk(layout):
    for obj in getattr(layout, "objects", []):
        yield obj
        yield from _walk(obj)


def test_served_updates_draw_the_plots_at_once_and_the_text_once_the_setting_rests(dash):
    # While a slider is dragged (served: the latest-wins path, Updater.finish) the plots
    # take every update and the text panes only the one the setting rests on, TEXT_REST_MS
    # later: re-rendering their Markdown was most of the server's work per update, and the
    # browser lays each changed pane out again before it sends the slider's next value.
    import time

    from app.session.compute import compute_or_error
    from app.session.updater import TEXT_REST_MS

    class Doc:   # the served document's timer, kept to be fired by hand
        def __init__(self) -> None:
            self.timers: list = []

        def add_timeout_callback(self, callback, ms):
            self.timers.append((callback, ms))

    def outcome(pressure_bar: float):
        snapshot = list(dash.session.snapshot())
        snapshot[0].pressure_FL = pressure_bar   # (a copy: the dashboard does not see it)
        return compute_or_error(tuple(snapshot))

    table_before = dash.ride.table_pane.object
    doc, first, second = Doc(), outcome(1.5), outcome(1.2)
    dash.updater.computing = True
    dash.updater.finish(first, time.perf_counter(), doc)
    assert dash.session.result is first and dash.session.text_result is not first
    assert dash.ride.traces.sources["current"].data["y"].max() == pytest.approx(
        minmax_decimate(first.t, first.traces["current"])[1].max())
    assert dash.ride.table_pane.object == table_before
    assert [ms for _cb, ms in doc.timers] == [TEXT_REST_MS]
    dash.updater.finish(second, time.perf_counter(), doc)   # moved on before the first rested
    doc.timers[0][0]()
    assert dash.session.text_result is not first and dash.ride.table_pane.object == table_before
    doc.timers[1][0]()
    assert dash.session.text_result is second and dash.ride.table_pane.object != table_before
    assert dash.session.status.startswith("simulated and analysed in")


def test_a_sliders_moves_reach_the_setting_without_panels_hold(dash):
    # Panel holds each change from the browser 50 ms (Syncable._debounce) before callbacks
    # see it; the dashboard merges a drag's moves itself, so its sliders skip the hold
    # (app/views/controls.py LiveSlider): served, each move is scheduled at once.
    import panel as pn
    from panel.io.state import state

    class ServedDocument:   # what _server_change reads of a served Document
        session_context = True

        def __init__(self) -> None:
            self.delays: list[int] = []

        def add_timeout_callback(self, _callback, delay_ms: int) -> None:
            self.delays.append(delay_ms)

    sliders = pn.Column(*dash.sidebar_cards).select(pn.widgets.FloatSlider)
    assert len(sliders) >= 9   # the four pressures, the speed and the bump's
    plain = pn.widgets.FloatSlider(start=0, end=1)
    doc = ServedDocument()
    try:
        for slider in [*sliders, plain]:
            slider._server_change(doc, "ref", None, "value", 0.0, 0.5)
            slider._events.clear()
    finally:
        state._change_callbacks.pop(doc, None)
    assert doc.delays == [0] * len(sliders) + [50]   # Panel's own slider: the hold

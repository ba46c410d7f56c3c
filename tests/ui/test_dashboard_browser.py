"""The dashboard in a real browser (headless Chromium) against `panel serve app/`."""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pytest

from tests.ui.conftest import ARTIFACTS, DashboardPage

pytestmark = pytest.mark.ui
RECORDINGS = Path(__file__).resolve().parents[3] / "shared" / "data" / "recordings"
NOISE = ("favicon",)  # a missing favicon is not the app's error


def _slider_value(page, corner: str) -> float:
    """The value a pressure slider shows in its title: 'FL (passenger) pressure (bar): 2.30'."""
    title = page.locator(f".slider-pressure_{corner} .bk-slider-title").first.inner_text()
    return float(re.search(r":\s*(\d+(?:\.\d+)?)", title).group(1))


def _wait_slider(page, corner: str, value: float, timeout: float = 15000) -> None:
    """Wait until a pressure slider's title shows ``value`` (bar)."""
    page.locator(f".slider-pressure_{corner} .bk-slider-title",
                 has_text=re.compile(rf":\s*{value:.2f}\b")).first.wait_for(timeout=timeout)


def _real_errors(errors: list[str]) -> list[str]:
    return [e for e in errors if not any(n in e for n in NOISE)]


def _drag_slider(page, css_class: str, dx: float) -> None:
    handle = page.locator(f".{css_class} .noUi-handle").first
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + dx, y, steps=8)
    page.mouse.up()


def test_page_loads_without_console_errors_and_screenshot(dashboard: DashboardPage):
    page = dashboard.page
    assert page.get_by_text("FullCar").first.is_visible()
    assert len(dashboard.source("trace_A", "y")) > 100
    assert len(dashboard.source("energy_bars", "delta")) == 8   # B, C, D, current × 2 bands
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "dashboard.png"), full_page=True)
    assert (ARTIFACTS / "dashboard.png").stat().st_size > 10_000
    # The spectrograms are made when their tab opens, with the current setting's data.
    dashboard.open_tab("Spectrograms", "spec_baseline")
    page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('spec_baseline')"
                           ".data.x.length === 1", timeout=15000)
    assert _real_errors(dashboard.errors) == []


def test_moving_a_pressure_slider_changes_traces_and_energy_bars(dashboard: DashboardPage):
    before_y = dashboard.source("trace_current", "y")
    before_bars = dashboard.source("energy_bars", "delta")
    _drag_slider(dashboard.page, "slider-pressure_FL", -120)
    dashboard.wait_source_change("trace_current", "y", before_y)
    dashboard.wait_source_change("energy_bars", "delta", before_bars)
    bars = dashboard.source("energy_bars", "delta")
    assert bars[-2] != 0.0  # the current setting's full-band delta moved off zero
    assert bars[:6] == before_bars[:6]  # B, C, D do not depend on the sliders
    assert _slider_value(dashboard.page, "FL") < 2.3
    assert _real_errors(dashboard.errors) == []


def test_preset_d_sets_both_front_to_1_5(dashboard: DashboardPage):
    before = dashboard.source("energy_bars", "delta")
    dashboard.page.locator(".preset-D button").click()
    dashboard.wait_source_change("energy_bars", "delta", before)
    _wait_slider(dashboard.page, "FR", 1.5)
    assert [_slider_value(dashboard.page, c) for c in ("FL", "FR", "RL", "RR")] == \
        [1.5, 1.5, 2.3, 2.3]
    bars = dashboard.source("energy_bars", "delta")
    # The current setting is now case D: its bars equal D's.
    assert bars[6] == pytest.approx(bars[4]) and bars[7] == pytest.approx(bars[5])


def _upload(page, path: Path) -> None:
    page.locator(".recording-dropper input[type=file]").first.set_input_files(str(path))


def test_uploading_a_real_recording_shows_its_trace_and_spectrogram(dashboard: DashboardPage):
    if not RECORDINGS.is_dir():
        pytest.skip(f"real recordings not found at {RECORDINGS}")
    _upload(dashboard.page, RECORDINGS / "phyphox-iphone-car" / "Accelerometer.csv")
    dashboard.page.wait_for_function(
        "() => Bokeh.documents[0].get_model_by_name('trace_measured').data.y.length > 0",
        timeout=30000)
    dashboard.page.get_by_text("Accelerometer.csv").first.wait_for(timeout=10000)
    assert dashboard.page.get_by_text(re.compile("Measured vs current setting")).count() == 1
    ARTIFACTS.mkdir(exist_ok=True)
    dashboard.page.screenshot(path=str(ARTIFACTS / "dashboard-measured.png"), full_page=True)
    dashboard.open_tab("Spectrograms", "spec_measured")
    assert len(dashboard.source("spec_measured", "x")) == 1


def test_garbage_upload_shows_an_error_and_the_app_keeps_working(dashboard: DashboardPage,
                                                                 tmp_path):
    bad = tmp_path / "garbage.csv"
    bad.write_bytes(b"\x89PNG\x00\x00 not a recording \x00\xff")
    _upload(dashboard.page, bad)
    dashboard.page.get_by_text(re.compile("garbage.csv: this is not a text file")).wait_for(
        timeout=20000)
    before = dashboard.source("energy_bars", "delta")
    dashboard.page.locator(".preset-B button").click()
    dashboard.wait_source_change("energy_bars", "delta", before)


def test_two_sessions_do_not_share_settings(browser, server):
    a = DashboardPage(browser.new_context().new_page(), server)
    b = DashboardPage(browser.new_context().new_page(), server)
    before = a.source("energy_bars", "delta")
    a.page.locator(".preset-D button").click()
    a.wait_source_change("energy_bars", "delta", before)
    # B changes a setting of its own and sees it drawn: anything A's change leaked into B
    # would have arrived before.
    before_b = b.source("energy_bars", "delta")
    b.page.locator(".preset-C button").click()
    b.wait_source_change("energy_bars", "delta", before_b)
    _wait_slider(b.page, "FR", 1.5)
    assert _slider_value(a.page, "FL") == 1.5
    assert _slider_value(b.page, "FL") == 2.3
    bars_b = b.source("energy_bars", "delta")
    assert bars_b[6] == pytest.approx(bars_b[2]) and bars_b[6] != pytest.approx(bars_b[4])


def test_new_sessions_start_in_pages_made_ahead_and_work(browser, server):
    # app/server/spare.py: the server makes the next session's page (its Bokeh models, in their
    # Document) while it idles, and Bokeh gives that Document to the next session of this app.
    # Served as the README says, sessions after the first are given one (the server's log
    # says so), and each works on its own: a preset in one is drawn there only.
    from app.server.spare import MADE_AHEAD

    log = ARTIFACTS / "panel-serve.log"

    def made_ahead() -> int:
        return log.read_text().count(MADE_AHEAD)
    before = made_ahead()
    pages = [DashboardPage(browser.new_context().new_page(), server) for _ in range(2)]
    deadline = time.monotonic() + 15   # the log line is written as the session starts
    while made_ahead() < before + 2 and time.monotonic() < deadline:
        pages[0].page.wait_for_timeout(100)
    assert made_ahead() >= before + 2
    a, b = pages
    before_a = a.source("energy_bars", "delta")
    a.page.locator(".preset-B button").click()
    a.wait_source_change("energy_bars", "delta", before_a)
    _wait_slider(a.page, "FL", 1.5)
    assert _slider_value(b.page, "FL") == 2.3


def test_a_copied_link_reproduces_the_setting(browser, server):
    page = browser.new_context().new_page()
    page.goto(server + "/app?pressure_FL=1.5&speed_kmh=20.0&bump_shape=plank")
    page.wait_for_function("() => window.Bokeh && Bokeh.documents.length > 0 && "
                           "Bokeh.documents[0].get_model_by_name('trace_current')", timeout=30000)
    _wait_slider(page, "FL", 1.5)
    # and moving a control writes the setting back into the address bar
    page.locator(".preset-C button").click()
    page.wait_for_function("() => window.location.search.includes('pressure_FR=1.5')",
                           timeout=15000)


def test_a_drag_adds_one_history_entry_not_one_per_step(dashboard: DashboardPage):
    # The address follows the setting once the views have caught up (app/session/address.py):
    # Panel's Location pushes a history entry per change, which made the Back button walk
    # back through every value a dragged slider passed.
    page = dashboard.page
    before = page.evaluate("() => history.length")
    handle = page.locator(".slider-pressure_FL .noUi-handle").first
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    for i in range(1, 25):   # 24 steps at a hand's pace, each its own value on the server
        page.mouse.move(x - 4 * i, y)
        page.wait_for_timeout(40)
    page.mouse.up()
    value = _slider_value(page, "FL")
    page.wait_for_function(
        "(v) => Math.abs(parseFloat(new URLSearchParams(window.location.search)"
        ".get('pressure_FL')) - v) < 0.001", arg=value, timeout=15000)
    assert value < 2.0
    assert page.evaluate("() => history.length") - before <= 3


def test_estimate_and_sweeps_in_the_browser(dashboard: DashboardPage):
    page = dashboard.page
    page.get_by_text("Load the example recording").click()
    page.wait_for_function(
        "() => Bokeh.documents[0].get_model_by_name('trace_measured').data.y.length > 0",
        timeout=30000)
    page.get_by_text("Estimate pressures", exact=True).first.click()   # its card opens
    page.locator(".estimate-button button").click()
    page.wait_for_function(
        "() => Bokeh.documents[0].get_model_by_name('trace_fitted').data.y.length > 0",
        timeout=30000)
    page.get_by_text(re.compile(r"Estimated from example_drive\.csv")).wait_for(timeout=10000)
    dashboard.open_tab("Sweeps", "sweep_heat")
    page.locator(".sweep-compute button").click()
    # The heat map and the speed sweep arrive in their own messages: wait for both.
    page.wait_for_function(
        "() => Bokeh.documents[0].get_model_by_name('sweep_heat').data.delta.length === 169"
        " && Bokeh.documents[0].get_model_by_name('sweep_speed_B').data.delta.length > 0",
        timeout=60000)
    assert len(dashboard.source("sweep_speed_B", "delta")) == 11
    assert _real_errors(dashboard.errors) == []


def test_frequency_response_view_follows_the_pressure(dashboard: DashboardPage):
    page = dashboard.page
    dashboard.open_tab("Frequency response", "frf_current")
    page.wait_for_function(
        "() => Bokeh.documents[0].get_model_by_name('frf_current').data.mag.length > 100",
        timeout=30000)
    before = dashboard.source("frf_ratio", "change")
    page.locator(".preset-B button").click()
    dashboard.wait_source_change("frf_ratio", "change", before)
    change = dashboard.source("frf_ratio", "change")
    f = dashboard.source("frf_ratio", "f")
    at = min(range(len(f)), key=lambda i: abs(f[i] - 8.5))
    assert change[at] == pytest.approx(-27, abs=2)
    assert len(dashboard.source("frf_modes", "f")) == 7


def test_a_sweep_in_one_session_does_not_block_another(browser, server):
    a = DashboardPage(browser.new_context().new_page(), server)
    b = DashboardPage(browser.new_context().new_page(), server)
    a.open_tab("Sweeps", "sweep_heat")
    a.page.locator(".sweep-compute button").click()
    # While A's 169 + 44 simulations run in a thread, B's preset still updates its bars.
    a.page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('sweep_heat')"
                             ".data.delta.length === 0", timeout=20000)
    before = b.source("energy_bars", "delta")
    b.page.locator(".preset-D button").click()
    b.wait_source_change("energy_bars", "delta", before, timeout=10000)
    swept = a.page.evaluate("() => Bokeh.documents[0].get_model_by_name('sweep_heat')"
                            ".data.delta.length")
    a.page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('sweep_heat')"
                             ".data.delta.length === 169", timeout=90000)
    assert swept in (0, 169)


def test_a_slider_moves_from_the_keyboard(dashboard: DashboardPage):
    page = dashboard.page
    before = dashboard.source("energy_bars", "delta")
    handle = page.locator(".slider-pressure_FL .noUi-handle").first
    handle.focus()
    for _ in range(3):
        page.keyboard.press("ArrowLeft")
    dashboard.wait_source_change("energy_bars", "delta", before)
    assert _slider_value(page, "FL") < 2.3


def test_a_drives_crossings_are_listed_and_one_is_compared(dashboard: DashboardPage, tmp_path):
    import fullcar
    from tests.drives import drive, phone_csv
    t, acc = drive((10.0, 15.0, 20.0), (12.0, 31.0, 47.0), fs=100.0)
    path = tmp_path / "minute drive.csv"
    path.write_bytes(phone_csv(t, acc, tilt_deg=25.0))
    events = fullcar.find_events(fullcar.read_recording(path))
    # The 10 km/h crossing: its speed differs from the dashboard's 15 km/h default.
    k = min(range(len(events)), key=lambda i: abs(events[i].t - 12.0))
    page = dashboard.page
    _upload(page, path)
    page.locator(".events-table", has_text=re.compile(r"\d+ crossings in minute drive")
                 ).first.wait_for(timeout=30000)
    labels = page.locator(".event-choice select option").all_inner_texts()
    assert len(labels) == len(events) + 1 and labels[0] == "the whole recording"
    page.locator(".event-choice select").select_option(label=labels[k + 1])
    page.get_by_text(re.compile(r"the crossing at 12\.\d\d s")).first.wait_for(timeout=20000)
    page.locator(".use-event-speed button").click()
    speed = round(events[k].speed_kmh, 1)
    page.wait_for_function(
        "(v) => Math.abs(parseFloat(new URLSearchParams(window.location.search)"
        ".get('speed_kmh')) - v) < 0.01", arg=speed, timeout=15000)
    assert _real_errors(dashboard.errors) == []


def test_the_detectability_card_draws_its_curve(dashboard: DashboardPage):
    page = dashboard.page
    page.get_by_text("Detectability", exact=True).first.click()
    page.locator(".detect-button button").first.click()
    page.wait_for_function("() => { const s = Bokeh.documents[0].get_model_by_name("
                           "'detect_curve'); return s && s.data.drop.length >= 9; }",
                           timeout=30000)
    page.get_by_text(re.compile(r"FMVSS 138 warns at 0\.57")).first.wait_for(timeout=10000)
    drops = dashboard.source("detect_curve", "drop")
    assert all(d > 0 for d in drops)
    assert dashboard.source("detect_curve", "drop_double") == [2 * d for d in drops]
    assert _real_errors(dashboard.errors) == []


def test_the_legend_hides_the_current_trace(dashboard: DashboardPage):
    # The current setting's legend item shows a stand-in (app/views/plots.py stand_in); a click on
    # it hides the real trace, and a second shows it again.
    page = dashboard.page
    # No recording loaded (this page's session): the legend does not list one.
    assert page.get_by_text("current setting", exact=True).first.is_visible()
    assert not page.get_by_text("fitted to measured", exact=True).first.is_visible()
    visible = ("() => Bokeh.documents[0].get_model_by_name('trace_current_line').visible")
    assert page.evaluate(visible) is True
    item = page.get_by_text("current setting", exact=True).first
    item.click()
    page.wait_for_function(f"() => !({visible[6:]})", timeout=10000)
    item.click()
    page.wait_for_function(visible, timeout=10000)


IN_VIEW_JS = """() => { const d = Bokeh.documents[0]; const f = d.get_model_by_name('traces');
  const t = d.get_model_by_name('trace_current').data.t; let n = 0;
  for (const x of t) { if (x >= f.x_range.start && x <= f.x_range.end) n++; }
  return {start: f.x_range.start, end: f.x_range.end, drawn: t.length, in_view: n}; }"""


def test_a_box_zoom_draws_every_sample_of_its_window(dashboard: DashboardPage):
    # Traces are drawn at the screen's resolution (app/views/decimation.py): the whole 3 s at
    # 1 kHz in at most 1,200 samples; a zoom draws its window again, sample for sample.
    from app.session.compute import compute
    from app.session.settings import Settings, VehicleSettings
    from app.views.decimation import DISPLAY_POINTS

    page = dashboard.page
    t = compute(Settings(), VehicleSettings().vehicle()).t   # the default setting's samples
    before = page.evaluate(IN_VIEW_JS)
    assert before["drawn"] <= DISPLAY_POINTS < t.size
    traces = page.locator(".bk-Figure").first
    traces.locator("[title='Box Zoom']").click()
    box = traces.bounding_box()
    y = box["y"] + box["height"] * 0.5
    page.mouse.move(box["x"] + box["width"] * 0.40, y - 60)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] * 0.50, y + 60, steps=6)
    page.mouse.up()
    page.wait_for_function(f"() => ({IN_VIEW_JS})().start > {before['start'] + 0.5}",
                           timeout=10000)
    window = page.evaluate(IN_VIEW_JS)
    want = int(np.count_nonzero((t >= window["start"]) & (t <= window["end"])))
    assert 100 < want < DISPLAY_POINTS
    page.wait_for_function(f"() => ({IN_VIEW_JS})().in_view === {want}", timeout=10000)
    traces.locator("[title='Reset']").click()
    page.wait_for_function(f"() => ({IN_VIEW_JS})().start < {window['start'] - 0.5} && "
                           f"({IN_VIEW_JS})().drawn <= {DISPLAY_POINTS}", timeout=10000)
    traces.locator("[title='Pan']").click()   # as the page came (drags pan)

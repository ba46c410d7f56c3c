"""The dashboard: controls in a sidebar, views in the main area, one update path.

One change, as data: widget → ``Settings`` param → :func:`app.session.compute.compute` (one batched
``simulate()`` of every case on screen, then the analysis) → each view's sources updated in
place, inside one ``hold()``.
"""

from __future__ import annotations

import asyncio
import functools
import io
import math
import time
from collections.abc import Callable

import panel as pn
import param
from panel.io import hold

import fullcar
from app.session.address import Address
from app.session.compute import Result, compute_or_error
from app.session.jobs import run_off_loop
from app.session.settings import SCENARIO_PARAMS, Settings, VehicleSettings, corner_labels
from app.views.estimate import EstimateView, estimate_text
from app.views.events import EventChooser
from app.views.exports import energy_csv, scenario_json, signals_csv
from app.views.layout import (
    INTRO,
    download_buttons,
    lazy_card,
    page_shell,
    preset_description,
    preset_row,
    pressures_card,
    result_panes,
    ride_column,
    road_card,
    setting_widget,
    slider_for,
    vehicle_contents,
    view_tabs,
)
from app.views.library import LibraryView
from app.views.plots import EnergyBars, FrequencyPlot, SpectrogramPanel, TracesPlot
from app.views.seed import SeedView
from app.views.sweeps import SweepViews
from app.views.text import md_text
from app.views.uploads import Uploads
from fullcar.recordings.compare import quiet_noise_rms
from fullcar.seed.cases import table3_cases
from fullcar.seed.explorer import seed_explorer

LAZY_TABS = ("Spectrograms", "Frequency response", "Sweeps", "Seed explorer")
TEXT_REST_MS = 250
"""How long a served setting rests before the text panes follow it (ms; the plots follow every
update): their Markdown was ~15 of the server's ~23 ms per update during a drag (py-spy), and
the browser lays each changed pane out again before it sends the slider's next value."""


class Dashboard(pn.viewable.Viewer):
    """One session's dashboard. Everything here is per session: nothing is shared."""

    status = param.String(default="", doc="Timing of the last update, for the curious.")
    result = param.ClassSelector(class_=Result, default=None, allow_None=True,
                                 doc="What the plots show for the current setting.")
    text_result = param.ClassSelector(
        class_=Result, default=None, allow_None=True,
        doc="What the text panes show: the result, once the setting has rested while served.")
    estimation = param.ClassSelector(class_=fullcar.Estimation, default=None,
                                     allow_None=True, doc="The last pressure estimate.")
    estimate_message = param.String(default="", doc="Why there is no estimate, in words.")
    last_compute_ms = param.Number(default=float("nan"), doc="The last update's work (ms).")

    def __init__(self, **params) -> None:
        super().__init__(**params)
        self.settings = Settings()
        self.vehicle_settings = VehicleSettings()
        self.uploads = Uploads()
        self.library = LibraryView(self.uploads)
        self.traces = TracesPlot()
        self.energy = EnergyBars()
        # The text panes: pure formatting functions of the rested result (app/views/layout.py).
        self.modes_pane, self.warning_pane, self.table_pane, self.metrics_pane = \
            result_panes(self.param.text_result)
        self.estimate_view = EstimateView()
        self.estimate_view.pane.object = pn.bind(estimate_text, self.param.estimation,
                                                 self.param.estimate_message)
        self.estimate_view.button.on_click(self._estimate_in_thread)
        self.estimate_view.detect_button.on_click(self._detect_in_thread)
        self._computing = self._stale = False   # the served, latest-wins update (_changed)
        self._timing = ""   # the last update's, for the status line (_show_text)
        self._address: Address | None = None   # the scenario in the page's URL (sync_url)
        self.error_pane = pn.pane.Alert("", alert_type="danger", visible=False,
                                        sizing_mode="stretch_width",
                                        css_classes=["model-error"])
        self.settings.param.watch(self._changed, list(SCENARIO_PARAMS))
        self.vehicle_settings.param.watch(self._changed, list(self.vehicle_settings.param)[1:])
        self.events = EventChooser(self.settings)
        self._noise_rms: float | None = None   # the active recording's, found with its events
        # (registered first: the events are found before the update that uses them)
        self.uploads.param.watch(self._on_recording, ["revision"])
        self.uploads.param.watch(self._changed, ["revision"])
        self.events.select.param.watch(self._changed, "value")
        self.uploads.offset_s.param.watch(self._changed, "value")
        self.uploads.align.param.watch(self._changed, "value")
        self.settings.param.watch(self._relabel, ["drive"])
        self._build_controls()
        self.update()

    # -- views built when first shown (their tab opened, or a test asks) --------------------
    # Each is filled with the current result when made; _push keeps it current after.
    @functools.cached_property
    def spectrograms(self) -> SpectrogramPanel:
        panel = SpectrogramPanel()
        if self.result is not None:
            panel.update(self.result.spectrograms)
        return panel

    @functools.cached_property
    def frequency(self) -> FrequencyPlot:
        plot = FrequencyPlot()
        if self.result is not None and self.result.frf is not None:
            plot.update(self.result.frf)
        return plot

    @functools.cached_property
    def sweeps(self) -> SweepViews:
        views = SweepViews()
        # Heavy work runs off the event loop, so the other sessions keep answering.
        views.button.on_click(self._sweeps_in_thread)
        views.mark(self.settings.pressure_FL, self.settings.pressure_FR)
        return views

    @functools.cached_property
    def seed_view(self) -> SeedView:
        view = SeedView()
        view.button.on_click(self._seed_explorer_in_thread)
        return view

    def _built(self, view: str) -> bool:
        return view in self.__dict__

    # -- controls -------------------------------------------------------------------------
    def _build_controls(self) -> None:
        s = self.settings
        self.pressure_sliders = {c: slider_for(s.param[f"pressure_{c}"], f"pressure_{c}")
                                 for c in fullcar.CORNERS}
        self.presets = preset_row(table3_cases(s.drive), self.apply_preset)
        self._relabel()
        widget = functools.partial(setting_widget, s)
        pressures = pressures_card(list(self.pressure_sliders.values()), self.presets,
                                   widget("drive"))
        road = road_card(s, widget)
        # Collapsed cards are filled when first opened (app/views/layout.py): a new session's page
        # then builds only what it shows.
        tyre = lazy_card("Tyre model", lambda: [widget("contact"), widget("tyre_law"),
                                                widget("p_fz1"), widget("contact_patch")])
        analysis = lazy_card("Analysis", lambda: [widget("signal"), widget("window_s"),
                                                  widget("overlap"), widget("f_max"),
                                                  widget("low_band_hz")])
        self.vehicle_file = pn.widgets.FileInput(accept=".json", label="Load vehicle JSON")
        self.vehicle_file.param.watch(self._load_vehicle, "value")

        vehicle = lazy_card("Vehicle (Table 1)", lambda: vehicle_contents(
            self.vehicle_settings, self.vehicle_file))
        # Filled by fill(): on a served page once it has loaded (below the first screen, and
        # the drop zone's library is the costliest widget to build in the browser).
        self.measured_card = pn.Card(title="Measured recordings", sizing_mode="stretch_width")
        self._measured = [self.uploads.widgets(), *self.events.widgets()]
        estimate = lazy_card("Estimate pressures", self.estimate_view.widgets)
        downloads = lazy_card("Downloads", lambda: download_buttons([
            (self._signals_csv, "fullcar_signals.csv", "Signals (CSV)"),
            (self._energy_csv, "fullcar_energy.csv", "Energy table (CSV)"),
            (self._scenario_json, "fullcar_scenario.json", "Scenario (JSON)")]))
        detect = lazy_card("Detectability", self.estimate_view.detect_widgets)
        self.sidebar_cards = [pressures, road, tyre, analysis, vehicle, self.measured_card,
                              estimate, detect,
                              lazy_card("Recordings library", self.library.contents), downloads]

    def _on_recording(self, *_events) -> None:
        rec = self.uploads.recording
        self.events.refresh(rec, md_text(rec.name) if rec is not None else "")
        found = self.events.found   # (searched once per recording, not per update)
        noise = quiet_noise_rms(rec, fullcar.highpass(rec.acc, rec.fs), found.quiet) if found \
            else math.nan
        self._noise_rms = noise if math.isfinite(noise) else None
        self.estimate_view.prefill(rec, self._noise_rms)

    def _relabel(self, *_events) -> None:
        labels = corner_labels(self.settings.drive)
        for c, w in self.pressure_sliders.items():
            w.label = f"{labels[c]} pressure (bar)"
        # The presets' wheels follow the driving side too (B is the passenger's wheel).
        for button, case in zip(self.presets.objects, table3_cases(self.settings.drive)):
            button.description = preset_description(case)

    def apply_preset(self, label: str) -> None:
        """Table 3 case A–D for the current driving side (A is also the reset)."""
        case = {c.label: c for c in table3_cases(self.settings.drive,
                                                 standard_bar=self.vehicle_settings.p_nom_bar)
                }[label]
        self.settings.param.update(**{f"pressure_{c}": p for c, p in
                                      zip(fullcar.CORNERS, case.pressures)})

    def _load_vehicle(self, event) -> None:
        if not event.new:
            return
        try:
            v = fullcar.Vehicle.from_json(event.new, source=self.vehicle_file.filename or
                                          "vehicle JSON")
        except ValueError as exc:
            self._show_error(str(exc))
            return
        self.vehicle_settings.load(v)

    # -- updating -------------------------------------------------------------------------
    def _changed(self, *_events) -> None:
        """A setting changed. Without a server (tests, notebooks) the views follow at once.
        Served, the work runs in a worker thread and the latest setting wins: while one
        update computes, further changes (a slider being dragged) only mark the views stale,
        and the next update starts from the setting as it is then — no queue builds up, the
        event loop keeps answering, and the released value is always the last one drawn."""
        doc = pn.state.curdoc
        if doc is None or doc.session_context is None:
            self.update()
            return
        self._stale = True
        if not self._computing:
            self._start_update(doc)

    def _show_error(self, text: str) -> None:
        """Show a message that may carry user text (file names, values), as literal text."""
        self.error_pane.param.update(object=md_text(text), visible=True)

    def _snapshot(self) -> tuple:
        """What one update reads, copied, so a worker never sees a setting change under it."""
        values = {k: v for k, v in self.settings.param.values().items() if k != "name"}
        return (Settings(**values), self.vehicle_settings.vehicle(), self.uploads.recording,
                float(self.uploads.offset_s.value or 0.0), bool(self.uploads.align.value),
                self.events.chosen(), self._noise_rms)

    def _start_update(self, doc) -> None:
        self._computing, self._stale = True, False
        try:
            snapshot = self._snapshot()
        except ValueError as exc:   # an implausible vehicle value
            self._computing = False
            self._show_error(f"Not simulated: {exc}")
            return
        t0 = time.perf_counter()
        loop = asyncio.get_running_loop()
        job = loop.run_in_executor(None, compute_or_error, snapshot)

        def done(fut) -> None:
            doc.add_next_tick_callback(lambda: self._finish(fut.result(), t0, doc))
        job.add_done_callback(done)

    def _finish(self, outcome: Result | str, t0: float, doc) -> None:
        try:
            self._apply(outcome, t0, text_now=False)
        finally:
            self._computing = False
            if self._stale:
                self._start_update(doc)
            else:   # caught up: the text, and the address (sync_url), follow once it rests
                shown = self.result
                doc.add_timeout_callback(
                    lambda: self._show_text() if self.result is shown else None, TEXT_REST_MS)
                if self._address is not None:
                    self._address.follow_soon(doc)

    def update(self) -> None:
        """Recompute and push every view's data inside one hold(), now (on this thread)."""
        t0 = time.perf_counter()
        try:
            snapshot = self._snapshot()
        except ValueError as exc:
            self._show_error(f"Not simulated: {exc}")
            return
        self._apply(compute_or_error(snapshot), t0)

    def _apply(self, outcome: Result | str, t0: float, text_now: bool = True) -> None:
        """The plots take ``outcome``; the text too unless ``text_now`` is false (_finish)."""
        if isinstance(outcome, str):
            self._show_error(outcome)
            return
        t1 = time.perf_counter()
        with hold():
            self.result = outcome
            self._push(outcome)
        self.last_compute_ms = (t1 - t0) * 1e3
        self._timing = (f"simulated and analysed in {self.last_compute_ms:.1f} ms, "
                        f"plots in {(time.perf_counter() - t1) * 1e3:.1f} ms")
        if text_now:
            self._show_text()

    def _show_text(self) -> None:
        """The text panes and the status line take the latest result, in one message."""
        with hold():
            self.param.update(text_result=self.result, status=self._timing)

    def _push_lazy(self, result: Result) -> None:
        """The views that exist only once their tab has been opened."""
        if self._built("sweeps"):
            self.sweeps.mark(self.settings.pressure_FL, self.settings.pressure_FR)
        if self._built("spectrograms"):
            self.spectrograms.update(result.spectrograms)
        if result.frf is not None and self._built("frequency"):
            self.frequency.update(result.frf)

    def _push(self, result: Result) -> None:
        traces = dict(result.traces)
        c = result.comparison
        if c is not None:
            traces["measured"], traces["measured_t"] = c.measured, c.t
        else:
            self.traces.clear_measured()
        self.traces.update(result.t, traces, f"{result.signal} ({result.unit})")
        self.energy.update(result.deltas, result.reported)
        self._push_lazy(result)
        self.error_pane.visible = False

    # -- beyond the seed: sweeps and estimation --------------------------------------------
    def compute_sweeps(self) -> None:
        """Fill the sweep views at the current speed, bump, car and law."""
        if self.result is None:
            return
        try:
            self.sweeps.compute(self.result.scenarios["current"], self.settings.drive,
                                self.settings.signal)
        except ValueError as exc:
            self._show_error(f"Sweep not computed: {exc}")

    async def _in_thread(self, work, show, fail: str, busy) -> None:
        if not callable(busy):   # a button: disabled while the work runs
            button = busy

            def busy(flag: bool) -> None:
                button.disabled = flag
        await run_off_loop(work, show, lambda message: self._show_error(f"{fail}: {message}"),
                           busy)

    async def _sweeps_in_thread(self, _event=None) -> None:
        if self.result is None:
            return
        base, drive, signal = self.result.scenarios["current"], self.settings.drive, \
            self.settings.signal

        def busy(flag: bool) -> None:
            self.sweeps.button.disabled = flag
            self.sweeps.progress.param.update(value=-1, active=flag, visible=flag)
        await self._in_thread(lambda: SweepViews.calculate(base, drive, signal),
                              self.sweeps.show, "Sweep not computed", busy)

    async def _seed_explorer_in_thread(self, _event=None) -> None:
        speed, drive = self.settings.speed_kmh, self.settings.drive
        vehicle = self.vehicle_settings.vehicle()
        await self._in_thread(
            lambda: seed_explorer(speed_kmh=speed, drive=drive, vehicle=vehicle),
            lambda rows: self.seed_view.show(rows, speed, drive),
            "Seed explorer not computed", self.seed_view.button)

    def compute_seed_explorer(self) -> None:
        """Fill the seed explorer at the current speed, driving side and car."""
        try:
            self.seed_view.compute(self.settings.speed_kmh, self.settings.drive,
                                   self.vehicle_settings.vehicle())
        except ValueError as exc:
            self._show_error(f"Seed explorer not computed: {exc}")

    def _estimate_inputs(self):
        """(work, show) for an estimate of the active recording, or None (and a message)."""
        rec = self.uploads.recording
        if rec is None or self.result is None:
            self.estimate_message = "Upload a recording (or load the example) first."
            return None
        work = self.estimate_view.estimate_job(rec, self.result.scenarios["current"],
                                               self.settings.signal, self.events.chosen())

        def show(est) -> None:
            self.traces.show_fitted(est.t, est.fitted)
            self.estimate_view.prefill(rec, est.noise_rms)
            self.param.update(estimation=est, estimate_message="")
        return work, show

    def _detect_inputs(self):
        """(work, show) for the detectability curve at the current setting, or None."""
        if self.result is None:
            return None
        speed, view = self.settings.speed_kmh, self.estimate_view
        return (view.detect_job(self.result.scenarios["current"], self.settings.signal),
                lambda curve: view.show_detect(curve, speed))

    def detect(self) -> None:
        """The detectability curve at the current setting, now (on this thread)."""
        job = self._detect_inputs()
        if job is not None:
            job[1](job[0]())

    async def _detect_in_thread(self, _event=None) -> None:
        job = self._detect_inputs()
        if job is not None:
            await self._in_thread(job[0], job[1], "Detectability not computed",
                                  self.estimate_view.detect_button)

    def estimate(self) -> None:
        """Fit the chosen wheels' pressures to the active recording; overlay the fitted trace."""
        job = self._estimate_inputs()
        if job is not None:
            try:
                job[1](job[0]())
            except ValueError as exc:
                self.estimate_message = f"Not estimated: {md_text(exc)}"

    async def _estimate_in_thread(self, _event=None) -> None:
        job = self._estimate_inputs()
        if job is not None:
            await self._in_thread(job[0], job[1], "Not estimated", self.estimate_view.button)

    # -- downloads ------------------------------------------------------------------------
    def _signals_csv(self) -> io.StringIO:
        return io.StringIO(signals_csv(self.result))

    def _energy_csv(self) -> io.StringIO:
        return io.StringIO(energy_csv(self.result))

    def _scenario_json(self) -> io.StringIO:
        return io.StringIO(scenario_json(self.settings, self.vehicle_settings.vehicle()))

    # -- layout ---------------------------------------------------------------------------
    def sync_url(self) -> None:
        """Carry the scenario in the URL's query string (:class:`app.session.address.Address`)."""
        if pn.state.location is not None:
            self._address = Address(self.settings, pn.state.location)

    def tab_contents(self, title: str) -> list:
        """The objects of a view tab (building its views on first use)."""
        if title == "Spectrograms":
            return [pn.Row(*self.spectrograms.figures.values(), sizing_mode="stretch_width")]
        if title == "Frequency response":
            return [pn.pane.Bokeh(self.frequency.magnitude, sizing_mode="stretch_width"),
                    pn.pane.Bokeh(self.frequency.phase, sizing_mode="stretch_width"),
                    pn.pane.Bokeh(self.frequency.change, sizing_mode="stretch_width"),
                    pn.pane.Markdown("### Modes of the current car"), self.modes_pane]
        if title == "Sweeps":
            return [self.sweeps.panel()]
        return [self.seed_view.panel()]

    def _tab_opened(self, event) -> None:
        if event.new == 0:
            return
        column = self._tab_columns[event.new - 1]
        if len(column.objects):
            return
        title = LAZY_TABS[event.new - 1]
        with hold():
            column.objects = self.tab_contents(title)

    def __panel__(self) -> pn.viewable.Viewable:
        shell = page_shell()
        self.fill(shell)
        return shell

    def fill(self, shell: pn.Row, later: Callable[[Callable[[], None]], None] | None = None
             ) -> None:
        """The sidebar and the views, into the page's root (:func:`app.views.layout.page_shell`).
        With ``later`` (Panel's ``pn.state.onload``, app/main.py), the measured recordings'
        card is filled by the callback it is given: a new session's first view has the plots
        and the controls of its first screen, and the drop zone follows once the page has
        loaded."""
        shell.objects = [pn.Column(*self.sidebar_cards, width=340,
                                   css_classes=["fullcar-sidebar"]), self._views()]
        if later is None:
            self._fill_measured()
        else:
            later(self._fill_measured)

    def _fill_measured(self) -> None:
        if not self.measured_card.objects:
            self.measured_card.objects = self._measured

    def _views(self) -> pn.Column:
        """The main column: the title, the messages and the view tabs."""
        status = pn.pane.Str(self.param.status, styles={"color": "#777", "font-size": "11px"},
                             height=24, sizing_mode="stretch_width",
                             css_classes=["update-status"])
        ride = ride_column(self.traces.figure, self.energy.figure,
                           [self.table_pane, self.metrics_pane, self.estimate_view.pane], status)
        self.tabs, self._tab_columns = view_tabs(("Time & energy", ride), LAZY_TABS)
        self.tabs.param.watch(self._tab_opened, "active")
        return pn.Column(pn.pane.Markdown(INTRO, sizing_mode="stretch_width"), self.error_pane,
                         self.warning_pane, self.tabs, sizing_mode="stretch_width")

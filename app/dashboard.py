"""The dashboard: a session, its updater and its views, arranged in a page — controls in a
sidebar, views in the main area.

One change, as data: widget → a param of the :class:`~app.session.session.Session` →
:class:`~app.session.updater.Updater` (:func:`app.session.compute.compute`: one batched
``simulate()`` of every case on screen, then the analysis) → :attr:`Session.result` → each
view, which follows it, updates its sources in place, inside one ``hold()``. Heavy views
(sweeps, estimate, detectability, seed explorer) run their work through the session's one job
runner (:func:`app.session.jobs.run_job`). This module only builds and arranges.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import panel as pn
from panel.io import hold

from app.session.address import Address
from app.session.session import Session
from app.session.updater import Updater
from app.views.calibrate import CalibrateView
from app.views.controls import SettingsControls
from app.views.estimate import EstimateView
from app.views.exports import DownloadsView
from app.views.layout import intro, lazy_card, page_shell, view_tabs
from app.views.library import LibraryView
from app.views.measured import MeasuredView
from app.views.overview import DriveOverview
from app.views.ride import RideView
from app.views.seed import SeedView
from app.views.spectra import FrequencyView, SpectrogramsView
from app.views.sweeps import SweepsView
from app.views.text import md_text
from app.views.uploads import Uploads

LAZY_TABS = {"Spectrograms": "spectrograms", "Frequency response": "frequency",
             "Sweeps": "sweeps", "Seed explorer": "seed_view"}
"""The view tabs after the first, each built when first opened: its title → its view."""


class Dashboard(pn.viewable.Viewer):
    """One session's dashboard. Everything here is per session: nothing is shared."""

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.session = Session()
        # Registered first: every other watcher of a setting runs after the update it causes.
        self.updater = Updater(self.session)
        self.uploads = Uploads()
        self.measured = MeasuredView(self.uploads, session=self.session)
        self.library = LibraryView(self.uploads)
        self.estimate_view = EstimateView(session=self.session)
        self.calibrate_view = CalibrateView(self.uploads, session=self.session)
        self.ride = RideView(session=self.session)
        self.overview = DriveOverview(self.measured.mark, self.ride.add_under,
                                      session=self.session)
        self.controls = SettingsControls(session=self.session)
        self.downloads = DownloadsView(session=self.session)
        error = self.session.param.error
        self.error_pane = pn.pane.Alert(pn.bind(md_text, error), alert_type="danger",
                                        visible=pn.bind(bool, error),
                                        sizing_mode="stretch_width", css_classes=["model-error"])
        self.sidebar_cards = [
            *self.controls.cards, self.measured.card,
            lazy_card("Estimate pressures", self.estimate_view.widgets),
            lazy_card("Detectability", self.estimate_view.detect_widgets),
            lazy_card("Calibrate the car", self.calibrate_view.widgets),
            lazy_card("Recordings library", self.library.contents),
            lazy_card("Downloads", self.downloads.contents)]
        self.updater.update()

    # -- views built when first shown (their tab opened, or a test asks) --------------------
    # Each is filled with the session's result when made and follows it after.
    @functools.cached_property
    def spectrograms(self) -> SpectrogramsView:
        return SpectrogramsView(session=self.session)

    @functools.cached_property
    def frequency(self) -> FrequencyView:
        return FrequencyView(session=self.session)

    @functools.cached_property
    def sweeps(self) -> SweepsView:
        return SweepsView(session=self.session)

    @functools.cached_property
    def seed_view(self) -> SeedView:
        return SeedView(session=self.session)

    # -- the page -------------------------------------------------------------------------
    def sync_url(self) -> None:
        """Carry the scenario in the URL's query string (:class:`app.session.address.Address`);
        it follows the setting once an update has caught up with it."""
        if pn.state.location is not None:
            self.updater.address = Address(self.session.settings, pn.state.location)

    def tab_contents(self, title: str) -> list:
        """The objects of a view tab after the first (building its view on first use)."""
        return getattr(self, LAZY_TABS[title]).contents()

    def _tab_opened(self, event: Any) -> None:
        if event.new == 0:
            return
        column = self._tab_columns[event.new - 1]
        if len(column.objects):
            return
        with hold():
            column.objects = self.tab_contents(list(LAZY_TABS)[event.new - 1])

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
            self.measured.fill()
        else:
            later(self.measured.fill)

    def _views(self) -> pn.Column:
        """The main column: the title, the messages and the view tabs."""
        self.tabs, self._tab_columns = view_tabs(("Time & energy", self.ride.__panel__()),
                                                 tuple(LAZY_TABS))
        self.tabs.param.watch(self._tab_opened, "active")
        return pn.Column(pn.pane.Markdown(intro(), sizing_mode="stretch_width"), self.error_pane,
                         self.ride.warning_pane, self.tabs, sizing_mode="stretch_width")

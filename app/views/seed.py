"""The dashboard's "Seed explorer" card: which assumption would bring the model near the seed's
reported figures, at the current speed, driving side and car (fullcar.seed.explorer, computed
on request by the session's job runner: 80 simulations)."""

from __future__ import annotations

from typing import Any

import panel as pn
import param
from param.parameters import NoNone

from app.session.jobs import run_job
from app.session.session import Session
from app.views.layout import disabling
from fullcar.seed.explorer import NEAR_PCT, explorer_markdown, seed_explorer


class SeedView(pn.viewable.Viewer):
    """A button, the explorer's table and a line saying what it was computed for."""

    session = param.ClassSelector(class_=Session, allow_None=NoNone,
                                  doc="The session whose setting is explored.")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.button = pn.widgets.Button(label="Compute the seed explorer", color="primary",
                                        css_classes=["seed-compute"])
        self.table = pn.pane.Markdown(
            "Not computed yet: each variant changes one assumption the seed leaves open (tyre "
            "contact, contact patch, tyre damping, band, signal, a long speed hump, eq. (3) as "
            "printed) and reruns Table 3 with both tyre models.",
            sizing_mode="stretch_width", css_classes=["seed-table"])
        self.button.on_click(lambda _event: self.run())

    def run(self) -> None:
        """Fill the explorer at the current speed, driving side and car."""
        s = self.session
        speed, drive = s.settings.speed_kmh, s.settings.drive
        fail = "Seed explorer not computed"
        try:
            vehicle = s.vehicle_settings.vehicle()
        except ValueError as exc:   # an implausible car: refused as the explorer would
            s.fail(f"{fail}: {exc}")
            return
        run_job(lambda: seed_explorer(speed_kmh=speed, drive=drive, vehicle=vehicle),
                lambda rows: self.draw(rows, speed, drive), lambda why: s.fail(f"{fail}: {why}"),
                disabling(self.button))

    def draw(self, rows: list[dict], speed_kmh: float, drive: str) -> None:
        """The explorer's table for rows computed at ``speed_kmh`` and ``drive``."""
        self.table.object = (
            f"At {speed_kmh:g} km/h, {drive}, over the seed's bump; 'near the seed' marks a "
            f"delta within ±{NEAR_PCT:g} points of the seed's (either tyre). The defaults never "
            "change to match the seed.\n\n" + explorer_markdown(rows, drive))

    def contents(self) -> list:
        """The tab's objects."""
        return [self.__panel__()]

    def __panel__(self) -> pn.Column:
        return pn.Column(self.button, self.table, sizing_mode="stretch_width")

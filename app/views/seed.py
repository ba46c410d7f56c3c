"""The dashboard's "Seed explorer" card: which assumption would bring the model near the seed's
reported figures, at the current speed, driving side and car (fullcar.study, computed on
request: 80 simulations)."""

from __future__ import annotations

import panel as pn

import fullcar
from fullcar.seed.explorer import NEAR_PCT, explorer_markdown, seed_explorer


class SeedView:
    """A button, the explorer's table and a line saying what it was computed for."""

    def __init__(self) -> None:
        self.button = pn.widgets.Button(label="Compute the seed explorer", color="primary",
                                        css_classes=["seed-compute"])
        self.table = pn.pane.Markdown(
            "Not computed yet: each variant changes one assumption the seed leaves open (tyre "
            "contact, contact patch, tyre damping, band, signal, a long speed hump, eq. (3) as "
            "printed) and reruns Table 3 with both tyre models.",
            sizing_mode="stretch_width", css_classes=["seed-table"])

    def compute(self, speed_kmh: float, drive: str, vehicle: fullcar.Vehicle) -> list[dict]:
        rows = seed_explorer(speed_kmh=speed_kmh, drive=drive, vehicle=vehicle)
        self.show(rows, speed_kmh, drive)
        return rows

    def show(self, rows: list[dict], speed_kmh: float, drive: str) -> None:
        """The explorer's table for rows computed at ``speed_kmh`` and ``drive``."""
        self.table.object = (
            f"At {speed_kmh:g} km/h, {drive}, over the seed's bump; 'near the seed' marks a "
            f"delta within ±{NEAR_PCT:g} points of the seed's (either tyre). The defaults never "
            "change to match the seed.\n\n" + explorer_markdown(rows, drive))

    def panel(self) -> pn.Column:
        return pn.Column(self.button, self.table, sizing_mode="stretch_width")

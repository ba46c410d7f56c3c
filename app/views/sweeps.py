"""Sweep views: the energy change over FL × FR pressure, and against speed for Table 3.

Computed on request (a sweep is hundreds of scenarios, too many for every slider move) by the
session's job runner (:func:`app.session.jobs.run_job`: in a worker when served), with progress
shown; the current setting's marker follows each update without recomputing.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import panel as pn
import param
from bokeh.models import ColumnDataSource, LinearColorMapper
from bokeh.models.annotations import ColorBar
from bokeh.palettes import RdBu11
from param.parameters import NoNone

import fullcar
from app.session.compute import MAX_RUN_S
from app.session.jobs import run_job
from app.session.session import Session
from app.views.plots import CASE_COLOURS, figure, set_data
from fullcar.analysis.sweep import sweep
from fullcar.seed.cases import table3_cases

HEATMAP_PRESSURES = np.round(np.linspace(1.0, 3.4, 13), 2)
SPEEDS_KMH = np.array([5, 7.5, 10, 12.5, 15, 20, 25, 30, 40, 50, 60], dtype=float)


class SweepsView(pn.viewable.Viewer):
    """The two sweep figures, their sources, a compute button and a progress bar."""

    session = param.ClassSelector(class_=Session, allow_None=NoNone,
                                  doc="The session whose setting is swept.")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.mapper = LinearColorMapper(palette=list(reversed(RdBu11)), low=-50, high=50)
        self.heat = ColumnDataSource(data={"fl": [], "fr": [], "delta": []}, name="sweep_heat")
        self.marker = ColumnDataSource(data={"fl": [2.3], "fr": [2.3]}, name="sweep_marker")
        step = float(HEATMAP_PRESSURES[1] - HEATMAP_PRESSURES[0])
        self.heat_fig = figure(height=320, sizing_mode="stretch_width",
                               title="Energy change against all-standard (%), FL × FR",
                               x_axis_label="FL pressure (bar)", y_axis_label="FR pressure (bar)",
                               tools="hover,save", tooltips=[("FL", "@fl"), ("FR", "@fr"),
                                                             ("Δ", "@delta{+0.0} %")],
                               name="sweep_heatmap")
        self.heat_fig.rect("fl", "fr", width=step, height=step, source=self.heat,
                           fill_color={"field": "delta", "transform": self.mapper},
                           line_color=None)
        self.heat_fig.scatter("fl", "fr", source=self.marker, marker="x", size=16,
                              line_width=3, color="black", legend_label="current setting")
        self.heat_fig.add_layout(ColorBar(color_mapper=self.mapper, width=10,
                                          title="Δ energy (%)"), "right")
        self.speed = {c: ColumnDataSource(data={"v": [], "delta": []}, name=f"sweep_speed_{c}")
                      for c in ("B", "C", "D")}
        self.speed_fig = figure(height=320, sizing_mode="stretch_width",
                                title="Energy change against A by speed (%)",
                                x_axis_label="speed (km/h)", y_axis_label="Δ energy (%)",
                                tools="save,hover", name="sweep_speed")
        for c, src in self.speed.items():
            self.speed_fig.line("v", "delta", source=src, color=CASE_COLOURS[c], line_width=2,
                                legend_label=c)
            self.speed_fig.scatter("v", "delta", source=src, color=CASE_COLOURS[c], size=6)
        self.speed_fig.line([0, 60], [0, 0], color="#999", line_dash="dashed")
        self.button = pn.widgets.Button(label="Compute the sweep views", color="primary",
                                        css_classes=["sweep-compute"])
        self.progress = pn.indicators.Progress(value=0, max=100, visible=False,
                                               sizing_mode="stretch_width")
        self.note = pn.pane.Markdown("Not computed yet: the heat map needs 169 simulations and "
                                     "the speed curves 44.", sizing_mode="stretch_width")
        self.button.on_click(lambda _event: self.run())
        settings = self.session.settings
        self.mark(settings.pressure_FL, settings.pressure_FR)
        self.session.param.watch(
            lambda _event: self.mark(settings.pressure_FL, settings.pressure_FR), "result")

    def mark(self, fl: float, fr: float) -> None:
        set_data(self.marker, {"fl": [fl], "fr": [fr]})

    def run(self) -> None:
        """Fill both figures at the current setting (its speed, road, car, law and tyre
        contact), unless nothing is simulated yet."""
        s = self.session
        if s.result is None:
            return
        base, drive, signal = s.result.scenarios["current"], s.settings.drive, s.settings.signal
        run_job(lambda: SweepsView.calculate(base, drive, signal), self.draw,
                lambda why: s.fail(f"Sweep not computed: {why}"), self._busy)

    def _busy(self, flag: bool) -> None:
        self.button.disabled = flag
        self.progress.param.update(value=-1, active=flag, visible=flag)

    @staticmethod
    def calculate(base: fullcar.Scenario, drive: str, signal: str) -> dict:
        """The sweeps' numbers, no widgets touched (so it may run off the event loop)."""
        standard = base.vehicle.p_nom_bar
        ref = base.with_(pressures=(standard,) * 4)
        if ref.default_duration() > MAX_RUN_S:
            raise ValueError(f"this setting implies a {ref.default_duration():,.0f} s run; at "
                             f"most {MAX_RUN_S:g} s — raise the speed or shorten the road")
        g = sweep(ref, {"pressure_FL": HEATMAP_PRESSURES, "pressure_FR": HEATMAP_PRESSURES},
                  signal=signal, chunk_size=50)
        cases = table3_cases(drive, standard_bar=standard)
        scen = [ref.with_(pressures=c.pressures, speed_kmh=float(v))
                for v in SPEEDS_KMH for c in cases]
        duration = max(s.default_duration() for s in scen[:len(cases)])
        if duration > MAX_RUN_S:   # the slowest speed of the sweep sets the run
            raise ValueError(f"the sweep's slowest speed ({SPEEDS_KMH[0]:g} km/h) implies a "
                             f"{duration:,.0f} s run; at most {MAX_RUN_S:g} s — shorten the "
                             "road")
        r = fullcar.simulate(scen, outputs=[signal], duration=duration)
        e = fullcar.signal_energy(r[signal], r.fs).reshape(SPEEDS_KMH.size, len(cases))
        delta = 100 * (e / e[:, :1] - 1)
        flips = [f"{c.label}: {SPEEDS_KMH[k]:g}→{SPEEDS_KMH[k + 1]:g} km/h"
                 for j, c in enumerate(cases[1:], start=1)
                 for k in np.flatnonzero(np.diff(np.sign(delta[:, j])) != 0)]
        return {"heat": {"fl": g["pressure_FL"].to_numpy(), "fr": g["pressure_FR"].to_numpy(),
                         "delta": g["delta_pct"].to_numpy()},
                "speed": {c.label: delta[:, j] for j, c in enumerate(cases) if j > 0},
                "note": (f"At {base.speed_kmh:g} km/h over the current road, {signal}. "
                         + ("The sign of the change flips between " + "; ".join(flips) + "."
                            if flips else "No sign change over 5–60 km/h."))}

    def draw(self, result: dict) -> None:
        """Push :meth:`calculate`'s numbers into the figures (on the session's event loop)."""
        heat = result["heat"]
        lim = float(np.nanmax(np.abs(heat["delta"]))) or 1.0
        self.mapper.update(low=-lim, high=lim)
        self.heat.data = heat
        for label, delta in result["speed"].items():
            self.speed[label].data = {"v": SPEEDS_KMH, "delta": delta}
        self.progress.param.update(value=100, visible=False)
        self.note.object = result["note"]

    def contents(self) -> list:
        """The tab's objects."""
        return [self.__panel__()]

    def __panel__(self) -> pn.Column:
        return pn.Column(pn.Row(self.button, self.progress),
                         pn.Row(pn.pane.Bokeh(self.heat_fig, sizing_mode="stretch_width"),
                                pn.pane.Bokeh(self.speed_fig, sizing_mode="stretch_width"),
                                sizing_mode="stretch_width"),
                         self.note, sizing_mode="stretch_width")

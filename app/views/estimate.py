"""The Estimate card: fit the tyres (and the drive) to the active recording, and say how
small a pressure drop a drive at the current setting can reveal.

The work (:meth:`EstimateView.estimate_job`, :meth:`EstimateView.detect_job`) is built from
the widgets and the session on the session's thread and run by the session's job runner
(:func:`app.session.jobs.run_job`: in a worker when served); what it gives is formatted by pure
functions (:func:`estimate_markdown`, :func:`detect_markdown`) that tests call.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any, Literal

import panel as pn
import param
from bokeh.models import ColumnDataSource, Range1d
from bokeh.models.annotations import Span
from bokeh.plotting import figure
from param.parameters import NoNone

import fullcar
from app.session.jobs import run_job
from app.session.session import Session
from app.views.layout import disabling
from app.views.text import md_lines, md_text
from app.views.verdicts import estimate_verdict, metric
from fullcar.estimation.detectability import Detectability, detectability_curve

FIT_CHOICES = {"speed": "speed", "bump height": "bump_height", "bump length": "bump_length"}
DETECT_SPEEDS_KMH = (5, 7.5, 10, 12.5, 15, 20, 25, 30, 40)
"""Speeds of the detectability curve (km/h)."""


def estimate_markdown(est: fullcar.Estimation, name: str, used: str = "") -> str:
    """The estimate in words: the verdict first, then pressures, the fitted drive, the noise
    floor and misfit, the crossings used (``used``: which, in words); ``name`` (the
    recording's) shown as text."""
    parts = [f"{w} {e.value:.2f} bar (95 %: {e.interval[0]:.2f}–{e.interval[1]:.2f})"
             for w, e in est.estimates.items()]
    for k, v in enumerate(est.speeds):
        label = "speed" if len(est.speeds) == 1 else f"speed #{k + 1}"
        parts.append(f"{label} {v.value:.2f} km/h ({v.interval[0]:.2f}–{v.interval[1]:.2f})")
    for key, v in est.drive.items():
        parts.append(f"{key.replace('_', ' ')} {1000 * v.value:.1f} mm "
                     f"({1000 * v.interval[0]:.1f}–{1000 * v.interval[1]:.1f})")
    noise = (f"{metric('noise floor')} {est.noise_rms:.3g} m/s² where the road is quiet, "
             f"{metric('misfit', 'residual')} {est.misfit:.2f}× it"
             if est.noise_rms is not None and est.misfit is not None
             else "no quiet stretch to measure the noise on")
    crossings = f"{est.events_used} crossing{'s' if est.events_used > 1 else ''}"
    car = f"; car: {md_text(est.car)}" if est.car else ""
    text = (f"{estimate_verdict(est)}\n\n"
            f"**Estimated from {md_text(name)}** ({crossings}{car}; other settings from the "
            "current scenario)" + (f" {used}" if used else "") + ": "
            + f"{metric('interval', '95 %')} intervals; " + "; ".join(parts)
            + f". {metric('residual', 'Residual RMS')} {est.residual_rms:.3g} m/s², {noise}, "
            f"{metric('lag')} {est.lag_s:.3f} s.")
    if est.warnings:
        text += "\n" + md_lines(est.warnings)
    return text


def estimate_text(est: fullcar.Estimation | None, message: str, used: str = "",
                  busy: bool = False) -> str:
    """What the estimate pane shows: that it is working, a message (why there is none), else
    the estimate (``used``: which crossing it fitted, in words)."""
    if busy:
        return "*Estimating… a fit takes a few seconds; the result appears here.*"
    if message or est is None:
        return message
    return estimate_markdown(est, est.recording_name, used)


def used_words(chosen: fullcar.Event | None, listed: Sequence[fullcar.Event],
               strongest: fullcar.Event | None, every: bool) -> tuple[
                   Sequence[fullcar.Event] | None, str]:
    """The crossings to fit and what to say about them: every listed one (``every``), the
    one chosen under Compare, else the table's most confident one — always one the table
    lists, never one the fit finds elsewhere in the drive; None (align anywhere) only when
    the table lists none."""
    def where(ev: fullcar.Event) -> str:
        k = next((i for i, e in enumerate(listed) if e is ev), None)
        return f"#{k + 1} at {ev.t:.2f} s" if k is not None else f"at {ev.t:.2f} s"
    if every:
        if not listed:
            return None, ""
        return list(listed), f"on every listed crossing (first: {where(listed[0])})"
    if chosen is not None:
        return [chosen], f"on crossing {where(chosen)}, the one chosen under Compare"
    if strongest is not None:
        return [strongest], (f"on crossing {where(strongest)}, the table's most confident "
                             "(choose another under Compare)")
    return None, ("with no crossing in the table: aligned wherever the model best matches "
                  "the whole recording (mark one on the drive's overview)")


def detect_markdown(d: Detectability) -> str:
    """One line: the smallest drop a drive reveals, beside the regulations' thresholds."""
    regs = "; ".join(f"{k} warns at {v:.2f} bar ({'revealed' if d.reveals(k) else 'not'})"
                     for k, v in d.thresholds_bar.items())
    crossings = f"{d.events} crossing{'s' if d.events > 1 else ''}"
    return (f"**Detectability** at {d.speed_kmh:g} km/h, {crossings}, sensor noise "
            f"{d.noise_rms:.3g} m/s² at {d.fs:g} Hz: a drop of {d.min_drop_bar:.3f} bar from "
            f"{d.base_bar:.2f} bar in {d.wheel} is detected with 95 % confidence and 95 % "
            f"power (σ {d.std_bar:.3f} bar). {regs}.")


class EstimateView(pn.viewable.Viewer):
    """The Estimate card and the Detectability card: their widgets, their work and panes."""

    session = param.ClassSelector(class_=Session, allow_None=NoNone,
                                  doc="The session whose recording is fitted.")

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.wheels = pn.widgets.MultiChoice(label="Wheels to estimate",
                                             options=list(fullcar.CORNERS), value=["FL"])
        self.fit = pn.widgets.MultiChoice(label="Also fit", options=FIT_CHOICES,
                                          value=["speed"], css_classes=["estimate-fit"])
        self.crossings = pn.widgets.Select(
            label="Crossings", value="one", css_classes=["estimate-crossings"],
            options={"the one chosen above (else the strongest)": "one",
                     "every crossing found, fitted together": "all"})
        self.button = pn.widgets.Button(label="Estimate pressures", color="primary",
                                        css_classes=["estimate-button"])
        # Under its button, where the user is looking (the sidebar scrolls on its own).
        self.pane = pn.pane.Markdown(pn.bind(estimate_text, self.session.param.estimation,
                                             self.session.param.estimate_message,
                                             self.session.param.estimate_note,
                                             self.session.param.estimate_busy),
                                     sizing_mode="stretch_width", min_height=40,
                                     css_classes=["estimate-result"])
        # Shown to four digits (the measured floor's full float read 0.23239326149580647);
        # the value kept whole, so detectability uses the recording's number exactly.
        self.noise = pn.widgets.FloatInput(label="Sensor noise (m/s² RMS)", value=0.05,
                                           start=1e-4, end=100.0, step=0.01, format="0.[0000]")
        self.rate = pn.widgets.FloatInput(label="Sensor rate (Hz)", value=100.0, start=10.0,
                                          end=20_000.0, step=10.0)
        self.events = pn.widgets.IntInput(label="Crossings per drive", value=1, start=1,
                                          end=1000)
        self.detect_button = pn.widgets.Button(label="How small a drop can a drive reveal?",
                                               css_classes=["detect-button"])
        self.detect_pane = pn.pane.Markdown("", sizing_mode="stretch_width",
                                            css_classes=["detect-result"])
        self.source = ColumnDataSource({"speed": [], "drop": [], "drop_half": [],
                                        "drop_double": []}, name="detect_curve")
        self.spans = {k: Span(dimension="width", line_dash="dashed", line_color=c, location=0)
                      for k, c in (("FMVSS 138", "#D55E00"), ("UN R141", "#009E73"))}
        self.button.on_click(lambda _event: self.estimate())
        self.detect_button.on_click(lambda _event: self.detect())
        # The detectability's sensor follows the active recording (its rate, its noise).
        self.session.param.watch(
            lambda *_events: self.prefill(self.session.recording, self.session.noise_rms),
            ["recording", "noise_rms"])

    @functools.cached_property
    def plot(self) -> figure:
        """The detectable drop against speed, the regulations' thresholds dashed (made when
        its card is first opened)."""
        # A short title: the sidebar's card is ~320 px wide (the long one was cut off).
        fig = figure(height=260, sizing_mode="stretch_width", tools="save",
                     x_axis_label="speed (km/h)", y_axis_label="smallest drop (bar)",
                     title="Detectable drop; dashed: FMVSS 138, UN R141",
                     y_range=Range1d(start=0, end=1))
        fig.line("speed", "drop", source=self.source, line_width=2, color="#0072B2",
                 legend_label="the sensor's noise")
        fig.scatter("speed", "drop", source=self.source, size=5, color="#0072B2")
        # The drop is proportional to the noise (Fisher): half and twice it, exactly.
        fig.line("speed", "drop_half", source=self.source, line_dash="dotted", color="#56B4E9",
                 legend_label="half the noise")
        fig.line("speed", "drop_double", source=self.source, line_dash="dotdash",
                 color="#CC79A7", legend_label="twice the noise")
        fig.legend.location = "top_right"
        fig.legend.label_text_font_size = "9px"
        for span in self.spans.values():
            fig.add_layout(span)
        return fig

    def prefill(self, recording: fullcar.Recording | None, noise_rms: float | None) -> None:
        """The detectability's sensor from the active recording: its rate, its noise."""
        if recording is not None:
            self.rate.value = float(min(max(recording.fs, 10.0), 20_000.0))
        if noise_rms:
            self.noise.value = float(noise_rms)

    def estimate_job(self, rec: fullcar.Recording, base: fullcar.Scenario, signal: str,
                     events: Sequence[fullcar.Event] | Literal["all"] | None
                     ) -> Callable[[], fullcar.Estimation]:
        wheels = list(self.wheels.value) or ["FL"]
        fit = tuple(self.fit.value)
        if not isinstance(base.road, fullcar.Bump):
            fit = tuple(f for f in fit if not f.startswith("bump_"))

        def work() -> fullcar.Estimation:
            return fullcar.estimate_pressures(rec, base, wheels=wheels, fit=fit,
                                              events=events, signal=signal)
        return work

    def detect_job(self, base: fullcar.Scenario, signal: str
                   ) -> Callable[[], list[Detectability]]:
        wheel = (list(self.wheels.value) or ["FL"])[0]
        speeds = sorted({*DETECT_SPEEDS_KMH, round(float(base.speed_kmh), 1)})
        nan = float("nan")   # a cleared field: refused by name, below
        noise = float(self.noise.value) if self.noise.value is not None else nan
        rate = float(self.rate.value) if self.rate.value is not None else nan
        events = int(self.events.value) if self.events.value is not None else 0

        def work() -> list[Detectability]:
            return detectability_curve(base, wheel, speeds, noise_rms=noise, fs=rate,
                                       events=events, signal=signal)
        return work

    def estimate(self) -> None:
        """Fit the chosen wheels' pressures to the active recording (at the current setting,
        on the chosen crossing); the session takes the estimate, the traces its fitted
        trace."""
        s = self.session
        rec = s.recording
        if rec is None or s.result is None:
            s.estimate_message = "Upload a recording (or load the example) first."
            return
        listed = list(s.crossings)
        strongest = max((e for e in listed if e.confidence > 0), key=lambda e: e.confidence,
                        default=None)
        events, used = used_words(s.event, listed, strongest, self.crossings.value == "all")
        work = self.estimate_job(rec, s.result.scenarios["current"], s.settings.signal,
                                 events)

        def show(est: fullcar.Estimation) -> None:
            self.prefill(rec, est.noise_rms)
            s.param.update(estimation=est, estimate_message="", estimate_note=used,
                           estimate_fitted=list(events) if events else [])

        def busy(flag: bool) -> None:
            disabling(self.button)(flag)
            self.button.loading = flag
            s.estimate_busy = flag
        def refuse(why: str) -> None:
            s.fail(f"Not estimated: {why}")   # above the views, and beside the button
            s.estimate_message = f"Not estimated: {md_text(why)}"
        run_job(work, show, refuse, busy)

    def detect(self) -> None:
        """The detectability curve at the current setting."""
        s = self.session
        if s.result is None:
            return
        speed = s.settings.speed_kmh
        run_job(self.detect_job(s.result.scenarios["current"], s.settings.signal),
                lambda curve: self.show_detect(curve, speed),
                lambda why: s.fail(f"Detectability not computed: {why}"),
                disabling(self.detect_button))

    def show_detect(self, curve: list[Detectability], speed_kmh: float) -> None:
        here = min(curve, key=lambda d: abs(d.speed_kmh - speed_kmh))
        self.detect_pane.object = detect_markdown(here)
        drops = [d.min_drop_bar for d in curve]
        self.source.data = {"speed": [d.speed_kmh for d in curve], "drop": drops,
                            "drop_half": [0.5 * d for d in drops],
                            "drop_double": [2.0 * d for d in drops]}
        for k, span in self.spans.items():
            span.location = here.thresholds_bar[k]
        # The thresholds' lines inside the range, whatever the curve's own reach.
        top = max([*[2.0 * d for d in drops], *here.thresholds_bar.values()])
        self.plot.y_range.update(start=0.0, end=1.1 * top)

    def widgets(self) -> list:
        """The estimate's controls and, under its button, its result: where the user looks
        after the click (the fitted trace joins the traces plot and the drive's overview)."""
        return [self.wheels, self.fit, self.crossings, self.button, self.pane]

    def __panel__(self) -> pn.Column:
        return pn.Column(*self.widgets())

    def detect_widgets(self) -> list:
        """The detectability card's contents."""
        return [self.noise, self.rate, self.events, self.detect_button, self.detect_pane,
                pn.pane.Bokeh(self.plot, sizing_mode="stretch_width")]

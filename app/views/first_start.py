"""The page a session gets while the server compiles the solver, once after an install
(:mod:`app.server.kernels`): what is happening and for how long, a progress bar, a preview
with the linear solver once its stage is done, and a reload into the Dashboard when the
solver is ready."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource
from bokeh.plotting import figure

import fullcar
from app.server.kernels import Progress
from app.views.text import md_text
from fullcar.compiling import EXPECTED_COMPILE_S, EXPECTED_FUNCTIONS
from fullcar.seed.cases import table3_cases

PREVIEW_SIGNAL = "body_acc_FL"
"""The seed's signal: the front-left suspension's vertical acceleration (m/s²)."""
PREVIEW_FS_HZ = 500.0
"""The preview's sampling rate (Hz): the seed's bump's energy lies below ~14 Hz."""
COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd")


def linear_preview() -> dict[str, Any]:
    """Table 3's cases A–D at the seed's speed and bump with ``contact="linear"`` (the
    linear solver only: a tyre may pull on the road), for the page shown while the contact
    solver compiles. Returns ``t`` (T,) s, ``cases`` [(label, description, body_acc_FL (T,)
    m/s², energy change against A %, whether a tyre pulled)]."""
    cases = table3_cases()
    response = fullcar.simulate(
        [fullcar.Scenario(pressures=c.pressures, contact="linear", name=c.label)
         for c in cases], fs=PREVIEW_FS_HZ, outputs=[PREVIEW_SIGNAL])
    y = response[PREVIEW_SIGNAL]
    energy = fullcar.signal_energy(y, PREVIEW_FS_HZ)
    delta = fullcar.energy_delta_pct(energy, energy[0])
    pulled = np.any(np.asarray(response.min_tyre_load) < 0, axis=1)
    return {"t": response.t, "cases": [
        (c.label, c.description, y[i], float(delta[i]), bool(pulled[i]))
        for i, c in enumerate(cases)]}


def status_text(p: Progress) -> str:
    """The progress in words (Markdown, no user text)."""
    if p.stage == "failed":
        return f"**The solver could not start:** {md_text(p.message)}. See the server's log."
    if p.stage == "ready":
        return "**Ready**: opening the dashboard…"
    extra = f" ({md_text(p.message)})" if p.message else ""
    return (f"{p.functions} of about {EXPECTED_FUNCTIONS} functions compiled, "
            f"{p.elapsed_s:.0f} s of about {EXPECTED_COMPILE_S:.0f} s{extra}.")


def preview_pane(preview: dict[str, Any]) -> pn.Column:
    """The linear preview: the four cases' traces and their energy changes, labelled as such."""
    fig = figure(height=280, sizing_mode="stretch_width", title="Preview: front-left body "
                 "acceleration, Table 3's cases, linear tyres", x_axis_label="time (s)",
                 y_axis_label="body_acc_FL (m/s²)", toolbar_location=None)
    rows = []
    for (label, description, y, delta, pulled), colour in zip(preview["cases"], COLOURS):
        fig.line("t", "y", source=ColumnDataSource({"t": preview["t"], "y": np.asarray(y)}),
                 color=colour, legend_label=label)
        rows.append(f"| {label} | {description} | {delta:+.1f} % | "
                    f"{'yes: not valid here' if pulled else 'no'} |")
    table = "\n".join(["| case | setting | energy vs A | a tyre pulled on the road |",
                       "|---|---|---|---|", *rows])
    if all(case[4] for case in preview["cases"]):
        table += ("\n\nIn every case a tyre pulled on the road: at this bump the wheels leave "
                  "it, so these figures are the linear model's, not the car's.")
    return pn.Column(
        pn.pane.Markdown(
            "**A preview while the contact solver compiles**, from the linear solver: here a "
            "tyre may pull the wheel down where a real one leaves the road, so a case marked "
            "*yes* below is not valid as shown. The dashboard replaces this with the exact "
            "(unilateral) results when it is ready."),
        pn.pane.Bokeh(fig, sizing_mode="stretch_width"), pn.pane.Markdown(table),
        sizing_mode="stretch_width")


def first_start_page(progress: Callable[[], Progress], reload: Callable[[], None],
                     on_end: Callable[[Callable[[], None]], None] | None = None
                     ) -> tuple[pn.Column, Callable[[], None]]:
    """The page, drawn from ``progress()`` now, and its update (to run once the browser has
    the page, then once a second: it reads ``progress()``); the update calls ``reload()``
    once the solver is ready (the browser then loads the Dashboard). Only the update does:
    a reload set while the page is made, or before the browser has it, never reaches the
    browser (:func:`app.server.sessions.when_connected`), and the page would stay on
    "Ready". ``on_end(let_go)``, where given, is to run ``let_go()`` at the session's end:
    the page is made before the start freezes its objects (it stays alive), the preview
    after (it is let go)."""
    bar = pn.indicators.Progress(value=0, max=100, width=420, bar_color="primary")
    words = pn.pane.Markdown(status_text(progress()), sizing_mode="stretch_width")
    preview = pn.Column(sizing_mode="stretch_width")
    page = pn.Column(
        pn.pane.Markdown(
            "# FullCar is compiling its solver\n"
            "numba turns the solver into machine code for this computer once after an "
            f"install: about {EXPECTED_COMPILE_S:.0f} s on 2 cores. Later starts load it in "
            "about a second. This page opens the dashboard by itself when it is ready."),
        bar, words, preview, sizing_mode="stretch_width", max_width=1100, margin=20)
    shown = {"preview": False, "reloaded": False}

    def draw(p: Progress) -> None:
        bar.value = int(round(100 * p.fraction))
        words.object = status_text(p)
        if p.preview is not None and not shown["preview"]:
            shown["preview"] = True
            preview.objects = [preview_pane(p.preview)]

    def update() -> None:
        p = progress()
        draw(p)
        if p.stage == "ready" and not shown["reloaded"]:
            shown["reloaded"] = True
            reload()

    draw(progress())
    if on_end is not None:
        on_end(lambda: setattr(preview, "objects", []))
    return page, update

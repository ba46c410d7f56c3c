"""Bokeh figures built once per session and updated in place (:func:`set_data`).

Each view owns its figure and its ColumnDataSources; ``update`` only replaces data, so a slider
change never re-creates a figure, and only the columns that changed go to the browser. Traces
are drawn at the screen's resolution over the time window in view (app/views/decimation.py); every
number computed (energies, metrics) uses the full-rate data.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

import numpy as np
from bokeh.events import RangesUpdate
from bokeh.models import (
    AllIndices,
    ColumnDataSource,
    CustomJS,
    FactorRange,
    HoverTool,
    LinearColorMapper,
    Range1d,
    UnionRenderers,
)
from bokeh.models.annotations import ColorBar, Legend, LegendItem
from bokeh.models.plots import Plot
from bokeh.models.renderers import GlyphRenderer
from bokeh.palettes import RdBu11, Viridis256
from bokeh.plotting import figure as _figure
from bokeh.transform import factor_cmap

from app.views.decimation import window_decimate
from fullcar.analysis.metrics import to_db
from fullcar.analysis.spectral import Spectrogram


def figure(**kwargs):
    """A Bokeh figure without the toolbar's logo: it links to an outside site, which a lab's
    offline server cannot reach (a stray click then fills the console with errors)."""
    fig = _figure(**kwargs)
    fig.toolbar.logo = None
    return fig


CASE_COLOURS = {"A": "#000000", "B": "#0072B2", "C": "#009E73", "D": "#CC79A7",
                "current": "#D55E00", "measured": "#595959", "fitted": "#56B4E9"}
"""Okabe & Ito's colour-blind-safe palette (Color Universal Design, 2008); the measured trace
dark grey, not Okabe & Ito's orange, which sat beside the current setting's vermilion as two
similar oranges."""
DB_RANGE = 60.0
"""Dynamic range (dB) of the shared spectrogram colour scale below the loudest cell."""
DIFF_DB = 10.0
"""The difference spectrogram's scale: ±10 dB (a pressure change moves cells by a few dB)."""
DIFF_PALETTE = RdBu11[::-1]
"""Blue: less energy than the baseline, red: more (ColorBrewer's RdBu, low to high)."""


def lean(fig: Plot) -> None:
    """Fewer Bokeh models per renderer, for a new session to make, send and build (each is
    ~1 ms of the server's time and more of the browser's): no separate glyphs for
    unselected or muted data (nothing on these figures selects, and legends hide rather than
    mute), and one stateless index filter and one selection policy shared by the figure's
    renderers and sources instead of one each."""
    renderers = [r for r in fig.renderers if isinstance(r, GlyphRenderer)]
    if not renderers:
        return
    every, union = AllIndices(), UnionRenderers()
    for r in renderers:
        r.update(nonselection_glyph=None, muted_glyph=None)
        r.view.filter = every
        if isinstance(r.data_source, ColumnDataSource):
            r.data_source.selection_policy = union


def stand_in(fig: Plot, renderer: GlyphRenderer) -> GlyphRenderer:
    """A copy of ``renderer``'s glyph over a blank source that never changes, added to
    ``fig``, its visibility linked to ``renderer``'s: for a legend item that must not follow
    the renderer's data (``click_policy="hide"`` on it hides the real one).

    Why: BokehJS re-renders a legend's items (their HTML, a canvas per glyph) on any change
    that reaches them through their renderers, data included, and lays the legend out again;
    an item of the current setting's trace rebuilt the legend on every update of a drag.
    Measured 2026-12-18 while the FL pressure was dragged: per update ~20 legend canvases and
    labels removed and added; with the legends merely hidden (CSS), 9.4 12.5 11.8 /
    9.4 11.4 10.8 / 9.0 10.8 12.0 updates/s against 8.1 10.3 10.6 / 8.4 10.1 10.7 /
    8.8 10.1 10.3 shown (bench_live's Playwright drag, interleaved)."""
    if not renderer.name:
        raise ValueError("stand_in: the renderer needs a name (the link finds it by name)")
    source = renderer.data_source
    columns = source.data if isinstance(source, ColumnDataSource) else {}
    # One row of NaN: nothing drawn in the plot or counted in its ranges, and a row for the
    # legend to draw its swatch from (it draws none for an empty source).
    blank = ColumnDataSource(data={k: [np.nan] for k in columns})
    copy = GlyphRenderer(data_source=blank, glyph=renderer.glyph.clone())
    fig.renderers.append(copy)
    # Found by name when clicked, not held: a reference (js_link's) would lead the legend's
    # watch back to the renderer's data.
    copy.js_on_change("visible", CustomJS(args={"name": renderer.name}, code=(
        "const r = cb_obj.document.get_model_by_name(name); "
        "if (r != null) { r.visible = cb_obj.visible; }")))
    return copy


def set_data(source: ColumnDataSource, data: Mapping) -> bool:
    """Give ``source`` the columns ``data``, sending the browser only those that changed;
    returns whether anything was sent.

    Why: in a served document Bokeh sends a source's whole ``data`` on every assignment,
    equal or not (Python-side, without a document, an equal assignment is silent, which is
    what an in-process test sees). Measured while a pressure slider was dragged
    (2026-12-18): every update re-sent the four Table 3 cases' unchanged traces and the
    empty ones, 240 kB of the 250 kB per update, and the browser rebuilt each line.
    Changed columns of an unchanged set of names go as Bokeh's column update (only those
    columns); a new set of names replaces the data."""
    old = source.data
    changed = [k for k in data if k not in old or not _same(old[k], data[k])]
    renamed = set(old) != set(data)
    if renamed or len(changed) == len(data):
        source.data = dict(data)
    elif changed:
        source.data.update({k: data[k] for k in changed})
    return renamed or bool(changed)


def _same(a, b) -> bool:
    """Whether two columns hold the same values (arrays by value, NaN equal to NaN)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape:
            return False
        try:
            return bool(np.array_equal(a, b, equal_nan=True))
        except TypeError:   # not numbers (factors): NaN cannot occur
            return bool(np.array_equal(a, b))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


RECORDING_TRACES = ("measured", "fitted")
"""The traces that exist only while a recording is loaded (and fitted)."""


class TracesPlot:
    """Time traces: baseline (A), the Table 3 cases, the current setting and the measured.

    Each trace is kept at full rate and drawn at the screen's resolution over the time window
    in view: a zoom or pan (Bokeh's ``RangesUpdate``, sent once the gesture ends; the reset
    tool sends one too) draws the new window again (:func:`app.views.decimation.window_decimate`),
    down to every sample."""

    names = ("A", "B", "C", "D", "current", "measured", "fitted")

    def __init__(self) -> None:
        self.figure = figure(height=300, sizing_mode="stretch_width", title="Time traces",
                             x_axis_label="time (s)", y_axis_label="acceleration (m/s²)",
                             tools="pan,xwheel_zoom,box_zoom,reset,save", name="traces")
        self.sources = {n: ColumnDataSource(data={"t": [], "y": []}, name=f"trace_{n}")
                        for n in self.names}
        self.full: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        """Each trace shown, at full rate: (t (s), y), shape (n,) each."""
        self.window: tuple[float, float] | None = None
        """The time window in view (s), ``None`` before the first zoom or pan."""
        self.items: dict[str, LegendItem] = {}
        """Each trace's legend item; a recording's and its fit's are listed only while shown."""
        for n in self.names:
            width = 2.5 if n in ("current", *RECORDING_TRACES) else 1.2
            alpha = 1.0 if n in ("current", *RECORDING_TRACES, "A") else 0.6
            label = {"A": "A baseline", "current": "current setting", "measured": "measured",
                     "fitted": "fitted to measured"}.get(n, n)
            line = self.figure.line("t", "y", source=self.sources[n], color=CASE_COLOURS[n],
                                    line_width=width, alpha=alpha, name=f"trace_{n}_line")
            # The current setting's trace changes on every update of a drag: its item shows
            # a stand-in, so the legend is not rebuilt then (stand_in).
            shown = stand_in(self.figure, line) if n == "current" else line
            self.items[n] = LegendItem(label=label, renderers=[shown],
                                       visible=n not in RECORDING_TRACES)
        self.figure.add_layout(Legend(items=list(self.items.values()), click_policy="hide",
                                      location="top_right"))
        self.figure.add_tools(HoverTool(tooltips=[("t", "@t{0.000} s"), ("a", "@y{0.00}")]))
        self.figure.on_event(RangesUpdate, self._viewed)
        lean(self.figure)

    def update(self, t: np.ndarray, traces: dict[str, np.ndarray], y_label: str) -> None:
        for n in self.names:
            if n in traces and traces[n] is not None:
                self._show(n, traces.get(f"{n}_t", t), traces[n])
            elif n not in RECORDING_TRACES:
                self._show(n, None, None)
        self.figure.yaxis.axis_label = y_label

    def clear_measured(self) -> None:
        self._show("measured", None, None)
        self._show("fitted", None, None)

    def show_fitted(self, t: np.ndarray, y: np.ndarray) -> None:
        self._show("fitted", t, y)

    def _show(self, name: str, t: np.ndarray | None, y: np.ndarray | None) -> None:
        """Keep trace ``name`` at full rate and draw it over the window in view (``None``:
        no trace)."""
        if name in RECORDING_TRACES:   # (the legend is laid out again only when this changes)
            self.items[name].visible = t is not None and y is not None
        if t is None or y is None:
            self.full.pop(name, None)
            set_data(self.sources[name], {"t": [], "y": []})
            return
        self.full[name] = (np.asarray(t), np.asarray(y))
        tt, yy = window_decimate(*self.full[name], self.window)
        set_data(self.sources[name], {"t": tt, "y": yy})

    def _viewed(self, event: RangesUpdate) -> None:
        """A zoom, pan or reset has ended: every trace drawn again for the new window."""
        if event.x0 is None or event.x1 is None:
            return
        self.window = (float(event.x0), float(event.x1))
        for name, (t, y) in list(self.full.items()):
            self._show(name, t, y)


class SpectrogramPanel:
    """Baseline, current and measured spectrograms: one colour scale, linked axes."""

    titles: ClassVar[dict[str, str]] = {"baseline": "Baseline (A)",
                                        "current": "Current setting", "measured": "Measured"}

    def __init__(self) -> None:
        self.mapper = LinearColorMapper(palette=Viridis256, low=-60, high=0)
        self.x_range = Range1d(start=0, end=1)
        self.y_range = Range1d(start=0, end=50)
        self.figures = {}
        self.sources = {}
        for key, title in self.titles.items():
            fig = figure(height=260, sizing_mode="stretch_width", title=title,
                         x_range=self.x_range, y_range=self.y_range, x_axis_label="time (s)",
                         y_axis_label="frequency (Hz)", tools="pan,box_zoom,reset,save",
                         name=f"spectrogram_{key}")
            src = ColumnDataSource(data={"image": [], "x": [], "y": [], "dw": [], "dh": []},
                                   name=f"spec_{key}")
            fig.image(image="image", x="x", y="y", dw="dw", dh="dh", source=src,
                      color_mapper=self.mapper)
            self.figures[key] = fig
            self.sources[key] = src
        bar = ColorBar(color_mapper=self.mapper, title="dB re 1 (m/s²)²·s", width=10)
        self.figures["measured"].add_layout(bar, "right")
        # Current − baseline in dB, on a diverging scale centred on 0: where the pressure
        # change adds energy (red) and where it removes it (blue).
        self.diff_mapper = LinearColorMapper(palette=DIFF_PALETTE, low=-DIFF_DB, high=DIFF_DB)
        fig = figure(height=260, sizing_mode="stretch_width", title="Current − baseline (dB)",
                     x_range=self.x_range, y_range=self.y_range, x_axis_label="time (s)",
                     y_axis_label="frequency (Hz)", tools="pan,box_zoom,reset,save",
                     name="spectrogram_difference")
        self.diff_source = ColumnDataSource(data={"image": [], "x": [], "y": [], "dw": [],
                                                  "dh": []}, name="spec_difference")
        fig.image(image="image", x="x", y="y", dw="dw", dh="dh", source=self.diff_source,
                  color_mapper=self.diff_mapper)
        fig.add_layout(ColorBar(color_mapper=self.diff_mapper, width=10,
                                title="Δ dB, current − baseline"), "right")
        self.figures["difference"] = fig

    def update(self, specs: Mapping[str, Spectrogram | None]) -> None:
        """``specs`` maps baseline/current/measured to a fullcar Spectrogram (or None)."""
        levels = []
        for spec in specs.values():
            if spec is not None:
                levels.append(float(to_db(spec.energy.max())))
        top = max(levels) if levels else 0.0
        self.mapper.update(low=top - DB_RANGE, high=top)
        t_max, f_max = 1.0, 50.0
        for key, src in self.sources.items():
            spec = specs.get(key)
            if spec is None or spec.energy.size == 0:
                set_data(src, {"image": [], "x": [], "y": [], "dw": [], "dh": []})
                continue
            if key != "measured":
                t_max, f_max = max(t_max, spec.t[-1]), spec.f[-1]
            # An image equal to the one shown (the baseline's and the measured one's while a
            # pressure moves, unless the loudest level does) is not sent again (set_data).
            db = to_db(spec.energy[0])
            dt = spec.t[1] - spec.t[0] if spec.t.size > 1 else spec.window_s
            df = spec.f[1] - spec.f[0] if spec.f.size > 1 else 1.0
            set_data(src, {"image": [np.maximum(db, top - DB_RANGE - 1)],
                           "x": [spec.t[0] - dt / 2], "y": [spec.f[0] - df / 2],
                           "dw": [dt * spec.t.size], "dh": [df * spec.f.size]})
        self._difference(specs.get("baseline"), specs.get("current"), top)
        self.x_range.update(start=0, end=t_max)
        self.y_range.update(start=0, end=f_max)

    def _difference(self, base: Spectrogram | None, cur: Spectrogram | None, top: float
                    ) -> None:
        """The current setting's spectrogram minus the baseline's (dB, both floored
        :data:`DB_RANGE` below the louder, so silent cells differ by 0, not by ±200 dB)."""
        if base is None or cur is None or base.energy.shape != cur.energy.shape \
                or base.energy.size == 0:
            set_data(self.diff_source, {"image": [], "x": [], "y": [], "dw": [], "dh": []})
            return
        floor = top - DB_RANGE
        diff = np.maximum(to_db(cur.energy[0]), floor) - np.maximum(to_db(base.energy[0]), floor)
        dt = cur.t[1] - cur.t[0] if cur.t.size > 1 else cur.window_s
        df = cur.f[1] - cur.f[0] if cur.f.size > 1 else 1.0
        set_data(self.diff_source, {"image": [diff], "x": [cur.t[0] - dt / 2],
                                    "y": [cur.f[0] - df / 2], "dw": [dt * cur.t.size],
                                    "dh": [df * cur.f.size]})


class EnergyBars:
    """Energy change against case A per case, full and low band, with the seed's values."""

    cases = ("B", "C", "D", "current")
    bands = ("full", "low")

    def __init__(self) -> None:
        factors = [(c, b) for c in self.cases for b in self.bands]
        self.source = ColumnDataSource(data={"x": factors, "delta": [0.0] * len(factors),
                                             "band": [b for _, b in factors]},
                                       name="energy_bars")
        self.reported = ColumnDataSource(data={"x": [], "delta": []}, name="energy_reported")
        # No legend: the axis names each bar's band under it, the title the seed's markers
        # (a legend of these renderers would be rebuilt on every update, see stand_in).
        self.figure = figure(x_range=FactorRange(factors=factors), height=300,
                             sizing_mode="stretch_width",
                             title="Energy change against A (%); diamonds: the seed's "
                                   "reported value",
                             y_axis_label="Δ energy (%)", tools="save", name="energy")
        self.figure.vbar(x="x", top="delta", width=0.85, source=self.source,
                         fill_color=factor_cmap("x", palette=["#0072B2", "#56B4E9"],
                                                factors=list(self.bands), start=1, end=2),
                         line_color=None)
        self.figure.y_range.range_padding = 0.15
        self.figure.scatter(x="x", y="delta", source=self.reported, marker="diamond", size=14,
                            color="#D55E00", line_color="#000000")
        self.figure.add_tools(HoverTool(tooltips=[("case", "@x"), ("Δ", "@delta{+0.0} %")]))
        self.figure.xgrid.grid_line_color = None
        lean(self.figure)

    def update(self, deltas: dict[str, tuple[float, float]],
               reported: dict[str, float | None]) -> None:
        vals = []
        for c in self.cases:
            full, low = deltas.get(c, (np.nan, np.nan))
            vals += [full, low]
        set_data(self.source, {**self.source.data, "delta": vals})
        xs = [(c, "full") for c in self.cases[:-1] if reported.get(c) is not None]
        set_data(self.reported, {"x": xs, "delta": [reported[c] for c, _ in xs]})


class FrequencyPlot:
    """|H| of the chosen signal to the FL road input for A–D and the current setting (log
    axes, the current car's undamped natural frequencies marked), and below it the current
    setting's change against A beside the bump's own energy spectrum at the current speed."""

    cases = ("A", "B", "C", "D", "current")

    def __init__(self) -> None:
        self.sources = {c: ColumnDataSource(data={"f": [], "mag": [], "phase": []},
                                            name=f"frf_{c}") for c in self.cases}
        self.modes = ColumnDataSource(data={"f": [], "top": [], "bottom": [], "mode": []},
                                      name="frf_modes")
        self.magnitude = figure(height=280, sizing_mode="stretch_width", x_axis_type="log",
                                y_axis_type="log", title="Frequency response to the FL road "
                                "input (all tyres on the road); dotted: the car's modes",
                                x_axis_label="f (Hz)", y_axis_label="|H| ((m/s²)/m)",
                                tools="pan,wheel_zoom,box_zoom,reset,save", name="frf")
        for c in self.cases:
            self.magnitude.line("f", "mag", source=self.sources[c], color=CASE_COLOURS[c],
                                line_width=2.5 if c == "current" else 1.5, legend_label=c)
        self.magnitude.segment(x0="f", x1="f", y0="bottom", y1="top", source=self.modes,
                               color="#999999", line_dash="dotted")
        # Each mode line named at its top (heave, pitch, roll, the wheel hops).
        self.magnitude.text(x="f", y="top", text="mode", source=self.modes, angle=1.5708,
                            text_font_size="9px", text_color="#444444", text_align="right",
                            text_baseline="bottom", x_offset=-2)
        self.magnitude.add_tools(HoverTool(tooltips=[("f", "@f{0.00} Hz"), ("|H|", "@mag")]))
        self.magnitude.add_layout(self.magnitude.legend[0], "right")
        self.phase = figure(height=180, sizing_mode="stretch_width", x_axis_type="log",
                            x_range=self.magnitude.x_range, x_axis_label="f (Hz)",
                            y_axis_label="phase (°)", tools="save", name="frf_phase",
                            title="Phase of the same responses (°)")
        for c in self.cases:
            self.phase.line("f", "phase", source=self.sources[c], color=CASE_COLOURS[c],
                            line_width=2.5 if c == "current" else 1.5)
        self.ratio = ColumnDataSource(data={"f": [], "change": []}, name="frf_ratio")
        self.bump = ColumnDataSource(data={"f": [], "share": []}, name="frf_bump")
        self.change = figure(height=200, sizing_mode="stretch_width", x_axis_type="log",
                             x_range=self.magnitude.x_range, x_axis_label="f (Hz)",
                             y_axis_label="%", tools="save", name="frf_change",
                             title="Current against A: |H| change (%), and the bump's energy "
                                   "spectrum at this speed (% of its peak)")
        self.change.varea(x="f", y1=0, y2="share", source=self.bump, color="#cccccc",
                          alpha=0.6, legend_label="bump energy (% of peak)")
        self.change.line("f", "change", source=self.ratio, color=CASE_COLOURS["current"],
                         line_width=2, legend_label="|H| change, current vs A")
        self.change.add_layout(self.change.legend[0], "right")
        for fig in (self.magnitude, self.phase, self.change):
            lean(fig)

    def update(self, frf: dict) -> None:
        f = frf["f"]
        blank = np.full_like(f, np.nan)
        for c in self.cases:
            mag, phase = frf["magnitude"].get(c), frf["phase_deg"].get(c)
            set_data(self.sources[c], {"f": f, "mag": blank if mag is None else mag,
                                       "phase": blank if phase is None else phase})
        top = float(np.nanmax([np.nanmax(m) for m in frf["magnitude"].values()]))
        bottom = float(np.nanmin([np.nanmin(m) for m in frf["magnitude"].values()]))
        modes = frf["modes_hz"]
        set_data(self.modes, {"f": modes, "top": [top] * len(modes),
                              "bottom": [bottom] * len(modes), "mode": frf["mode_names"]})
        set_data(self.ratio, {"f": f, "change": frf["change_pct"]})
        set_data(self.bump, {"f": f, "share": frf["bump_share_pct"]})


def modes_markdown(rows: list[dict]) -> str:
    """The current car's modes as a Markdown table: the undamped natural frequency
    (det(K − ω²M) = 0), the damped frequency Im λ/2π, the damping ratio and |λ|/2π."""
    out = ("| mode | undamped natural (Hz) | damped, Im λ/2π (Hz) | damping ratio ζ | "
           "\\|λ\\|/2π (Hz) |\n|---|---:|---:|---:|---:|\n")
    for r in rows:
        out += (f"| {r['mode']} | {r['frequency_hz']:.2f} | {r['damped_frequency_hz']:.2f} | "
                f"{r['damping_ratio']:.2f} | {r['pole_frequency_hz']:.2f} |\n")
    return out

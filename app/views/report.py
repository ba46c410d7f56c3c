"""A one-click report of the current study, and the signals CSV a spreadsheet reads right.

The report is one self-contained HTML file (no script, no outside resource: it opens
offline and can be archived): the scenario, the recording's name and a hash of its samples,
the crossing compared, the comparison's and the estimate's text with their verdicts, the
energy table and two plots drawn as inline SVG. User text is escaped (``html.escape``); the
Markdown parts are our own formatting functions' output, which escapes user text already
(:func:`app.views.text.md_text`), rendered with markdown-it with raw HTML left as the
functions made it (tooltip spans only).

The CSV carries the measured and fitted traces beside the simulated ones on the
simulation's clock (blank where a trace has no sample), in UTF-8 with a byte-order mark:
without it, spreadsheet programs read "m/s²" as "m/sÂ²".
"""

from __future__ import annotations

import hashlib
import html
import io
from collections.abc import Mapping

import numpy as np
from markdown_it import MarkdownIt

import fullcar
from app.session.compute import Result
from app.views.exports import measured_markdown, rows_markdown
from app.views.plots import CASE_COLOURS
from fullcar.export import csv_safe, csv_writer

BOM = "\ufeff"
"""UTF-8's byte-order mark: spreadsheet programs then decode the file as UTF-8."""


def recording_hash(rec: fullcar.Recording) -> str:
    """SHA-256 of the recording's samples (its time and vertical acceleration as float64):
    the same data gives the same hash whatever file it came in."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(rec.t, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(rec.acc, dtype=np.float64).tobytes())
    return h.hexdigest()


def _on(t: np.ndarray, t_trace: np.ndarray, y: np.ndarray) -> list:
    """``y`` (at ``t_trace``) read at the times ``t``: linear between samples, blank outside."""
    out = np.interp(t, t_trace, y)
    inside = (t >= t_trace[0] - 1e-9) & (t <= t_trace[-1] + 1e-9)
    return [float(f"{v:.9g}") if ok else "" for v, ok in zip(out, inside)]


def signals_table(r: Result, est: fullcar.Estimation | None) -> str:
    """Time, every case's trace, and the measured and fitted traces (high-passed, on the
    simulation's clock) when there are any; CSV text without the BOM."""
    buf = io.StringIO()
    w = csv_writer(buf)
    names = list(r.traces)
    extra: dict[str, list] = {}
    if r.comparison is not None and r.comparison.t.size > 1:
        extra["measured, high-passed"] = _on(r.t, r.comparison.t, r.comparison.measured)
    if est is not None and est.t.size > 1:
        extra["fitted to measured"] = _on(r.t, est.t, est.fitted)
    w.writerow([csv_safe(x) for x in ["t (s)", *[f"{r.signal} {n} ({r.unit})" for n in names],
                                      *[f"{r.signal} {n} ({r.unit})" for n in extra]]])
    for k in range(r.t.size):
        w.writerow([round(float(r.t[k]), 6), *[float(f"{r.traces[n][k]:.9g}") for n in names],
                    *[col[k] for col in extra.values()]])
    return buf.getvalue()


def signals_bytes(r: Result | None, est: fullcar.Estimation | None) -> io.BytesIO:
    """:func:`signals_table` as UTF-8 with a byte-order mark, for the download."""
    text = signals_table(r, est) if r is not None else \
        "no simulated signals: the setting was not simulated\n"
    return io.BytesIO((BOM + text).encode("utf-8"))


def svg_lines(series: Mapping[str, tuple[np.ndarray, np.ndarray]], title: str,
              x_label: str, y_label: str, width: int = 760, height: int = 260) -> str:
    """A line plot as inline SVG: each (t, y) series in its case colour, axes labelled."""
    left, right, top, bottom = 60, 150, 28, 40
    pw, ph = width - left - right, height - top - bottom
    xs = np.concatenate([np.asarray(t, float) for t, _ in series.values()] or [np.zeros(1)])
    ys = np.concatenate([np.asarray(y, float) for _, y in series.values()] or [np.zeros(1)])
    x0, x1 = float(np.nanmin(xs)), float(np.nanmax(xs)) or 1.0
    y0, y1 = float(np.nanmin(ys)), float(np.nanmax(ys))
    if y1 <= y0:
        y0, y1 = y0 - 1.0, y1 + 1.0
    sx = pw / (x1 - x0 if x1 > x0 else 1.0)
    sy = ph / (y1 - y0)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'role="img" aria-label="{html.escape(title)}" font-family="sans-serif" '
           'font-size="11">',
           f'<text x="{left}" y="16" font-size="13">{html.escape(title)}</text>',
           f'<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" '
           'stroke="#999"/>']
    for k, (name, (t, y)) in enumerate(series.items()):
        t, y = np.asarray(t, float), np.asarray(y, float)
        step = max(1, t.size // 1500)   # at most ~1500 points a line: the file stays small
        pts = " ".join(f"{left + (a - x0) * sx:.1f},{top + ph - (b - y0) * sy:.1f}"
                       for a, b in zip(t[::step], y[::step]) if np.isfinite(b))
        colour = CASE_COLOURS.get(name, "#333333")
        out.append(f'<polyline fill="none" stroke="{colour}" stroke-width="1.3" '
                   f'points="{pts}"/>')
        out.append(f'<text x="{left + pw + 10}" y="{top + 14 + 16 * k}" fill="{colour}">'
                   f'{html.escape(name)}</text>')
    out += [f'<text x="{left}" y="{height - 8}">{html.escape(x_label)}: {x0:.3g} … '
            f'{x1:.3g}</text>',
            f'<text x="8" y="{top + ph / 2}" transform="rotate(-90 8 {top + ph / 2})">'
            f'{html.escape(y_label)}: {y0:.3g} … {y1:.3g}</text>', "</svg>"]
    return "\n".join(out)


_MD = MarkdownIt("commonmark").enable("table")


def report_html(r: Result | None, settings: Mapping[str, object],
                recording: fullcar.Recording | None, est: fullcar.Estimation | None,
                estimate_text: str) -> str:
    """The current study as one self-contained HTML page."""
    if r is None:
        return "<!doctype html><meta charset='utf-8'><p>Nothing simulated yet.</p>"
    rows = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(str(v))}</td></tr>"
                   for k, v in settings.items())
    rec = "<p>No recording.</p>"
    if recording is not None:
        where = (f"the crossing at {r.event.t:.2f} s (window {r.event.window[0]:.2f}–"
                 f"{r.event.window[1]:.2f} s)" if r.event is not None
                 else "the whole recording")
        rec = (f"<p>Recording <b>{html.escape(recording.name)}</b>, {recording.fs:g} Hz, "
               f"{recording.duration:.1f} s; SHA-256 of its samples "
               f"<code>{recording_hash(recording)}</code>; compared on {where}.</p>")
    series = {n: (r.t, y) for n, y in r.traces.items()}
    if r.comparison is not None:
        series["measured"] = (r.comparison.t, r.comparison.measured)
    if est is not None:
        series["fitted"] = (est.t, est.fitted)
    plots = svg_lines(series, "Time traces", "time (s)", f"{r.signal} ({r.unit})")
    parts = ["<!doctype html>", "<html lang='en'><head><meta charset='utf-8'>",
             "<title>FullCar study</title><style>body{font-family:sans-serif;max-width:980px;"
             "margin:1em auto;color:#222}table{border-collapse:collapse}td,th{border:1px solid"
             " #ccc;padding:2px 6px;text-align:left}</style></head><body>",
             f"<h1>FullCar study</h1><p>fullcar {html.escape(fullcar.__version__)}</p>",
             "<h2>Scenario</h2><table>", rows, "</table>",
             "<h2>Recording</h2>", rec,
             "<h2>Comparison</h2>", _MD.render(measured_markdown(r)),
             "<h2>Estimate</h2>", _MD.render(estimate_text) if estimate_text
             else "<p>No estimate.</p>",
             "<h2>Energy</h2>", _MD.render(rows_markdown(r)),
             "<h2>Plots</h2>", plots, "</body></html>"]
    return "\n".join(parts)

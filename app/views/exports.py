"""What the dashboard gives to read or download, as pure functions of a result: the energy
table and the comparison as Markdown, the signals and the energy table as CSV (cells escaped by
:mod:`fullcar.export`). ``None`` (nothing simulated yet) gives a one-line explanation. The
Downloads card (:class:`DownloadsView`) offers the CSVs and the scenario of the session."""

from __future__ import annotations

import io
import json

import numpy as np
import panel as pn
import param
from param.parameters import NoNone

import fullcar
from app.session.compute import Result
from app.session.session import Session
from app.session.settings import Settings
from app.views.layout import download_buttons
from app.views.plots import modes_markdown
from app.views.text import md_lines, md_text
from app.views.verdicts import comparison_verdict, metric
from fullcar.export import csv_safe, csv_writer
from fullcar.recordings.compare import Comparison


def seed_note(speed_kmh: float) -> str:
    """The one line under the energy bars: what the diamonds are, at which speed, and why the
    model's bars differ (docs/model.md, "What the model says about the seed's claim")."""
    near = " (near 5 km/h it raises it slightly)" if speed_kmh < 8 else ""
    return (f"◆ The seed's reported Δ (Hamed et al., Table 3), at a speed the seed does not "
            f"state; the bars: this model at {speed_kmh:g} km/h. Why they differ: here a "
            f"softer front tyre lowers the body's energy{near}, and no documented assumption "
            "gives the seed's +27…+30 % for all three cases — the Seed explorer tab tries the "
            "ones the seed leaves open.")



def rows_markdown(result: Result | None) -> str:
    """The energy table (full and low band, the seed's reported Δ, RMS, peak) in Markdown."""
    if result is None:
        return ""
    head = "| case | energy (m/s²)²·s | Δ full | Δ low | seed Δ | RMS | peak |\n" \
           "|---|---:|---:|---:|---:|---:|---:|\n"
    body = ""
    for row in result.table:
        rep = result.reported.get(row["case"])
        seed = "—" if rep is None else f"{rep:+.1f} %"
        body += (f"| {row['case']} | {row['energy']:.4g} | {row['delta_pct']:+.1f} % | "
                 f"{row['delta_low_pct']:+.1f} % | {seed} | {row['rms']:.3g} | "
                 f"{row['peak']:.3g} |\n")
    runs = ", ".join(f"{k} {v:g} s" for k, v in result.windows.items())
    foot = (f"\nΔ against A over the common run; RMS over each case's own run ({runs}), so "
            "a case's RMS does not change with another's setting.\n" if runs else "")
    speed = result.scenarios["current"].speed_kmh if "current" in result.scenarios else 15.0
    return head + body + foot + "\n" + seed_note(float(speed)) + "\n"


def signals_csv(r: Result | None) -> str:
    """Time and every case's trace of the shown signal, one row per sample."""
    if r is None:   # every setting so far was refused: nothing to give
        return "no simulated signals: the setting was not simulated\n"
    buf = io.StringIO()
    w = csv_writer(buf)
    names = list(r.traces)
    w.writerow([csv_safe(x) for x in ["t (s)", *[f"{r.signal} {n} ({r.unit})"
                                                   for n in names]]])
    for k in range(r.t.size):
        w.writerow([round(float(r.t[k]), 6), *[float(f"{r.traces[n][k]:.9g}") for n in names]])
    return buf.getvalue()


def energy_csv(result: Result | None) -> str:
    """The energy table with the seed's reported deltas, one row per case."""
    if result is None:
        return "no energy table: the setting was not simulated\n"
    buf = io.StringIO()
    w = csv_writer(buf)
    keys = ["case", "energy", "energy_low", "delta_pct", "delta_low_pct", "rms", "peak",
            "crest_factor"]
    w.writerow([*keys, "seed_reported_delta_pct"])
    for row in result.table:
        rep = result.reported.get(row["case"])
        w.writerow([csv_safe(row[k]) for k in keys] + ["" if rep is None else rep])
    return buf.getvalue()


def comparison_markdown(c: Comparison, name: str, event: fullcar.Event | None) -> str:
    """The comparison's metrics in a sentence, each name with its tooltip
    (:mod:`app.views.verdicts`), then the verdict (``name``, the recording's, shown as
    text)."""
    m = c.metrics
    where = (f"the crossing at {event.t:.2f} s" if event is not None else "the whole recording")
    noise = m.get("noise_rms", float("nan"))
    above = (f", {m['energy_ratio_above_noise']:.3g} {metric('above noise')} (its "
             f"{metric('noise floor')} {noise:.3g} m/s²)"
             if np.isfinite(noise) else f", {metric('noise floor')} not measured")
    verdict = comparison_verdict(c, "this crossing" if event is not None
                                 else "the whole recording")
    return (f"**Measured vs current setting** ({md_text(name)}, {where}; high-passed at "
            f"0.5 Hz, common rate {c.fs:g} Hz, {metric('lag')} {c.lag_s:.3f} s, overlap "
            f"{m['overlap_s']:.2f} s): {metric('explained')} "
            f"{100 * m.get('explained', float('nan')):.0f} %, {metric('RMS error')} "
            f"{m['rms_error']:.3g} m/s², {metric('correlation')} {m['correlation']:.3f}, "
            f"{metric('peak ratio')} {m['peak_ratio']:.3g}, {metric('energy ratio')} "
            f"{m['energy_ratio']:.3g}{above} ({metric('low band')} "
            f"{m['energy_ratio_low']:.3g}), mean {metric('spectrogram difference')} "
            f"{m['spectrogram_difference_db']:.1f} dB.\n\n{verdict}")


def measured_markdown(result: Result | None) -> str:
    """The comparison with the measured recording, why there is none, or how to get one."""
    if result is None:
        return ""
    if result.comparison is not None:
        return comparison_markdown(result.comparison, result.recording_name or "recording",
                                   result.event)
    if result.measured_error:
        return md_text(result.measured_error)
    return "No measured recording: drop a CSV in the sidebar or load the example."


def warnings_markdown(result: Result | None) -> str:
    """The model's facts for the current setting as a bullet list (" " when none)."""
    return md_lines(list(result.warnings)) if result is not None and result.warnings else " "


def modes_text(result: Result | None) -> str:
    """The current car's modes table, or nothing before the first result."""
    return modes_markdown(result.modes) if result is not None else ""


def has_warnings(result: Result | None) -> bool:
    """Whether the model's facts pane is shown."""
    return bool(result is not None and result.warnings)


def scenario_json(s: Settings, vehicle: fullcar.Vehicle) -> str:
    """The current setting and car as JSON (what a shared link reproduces, plus the car)."""
    return json.dumps({"settings": s.to_dict(), "vehicle": vehicle.to_dict(),
                       "fullcar": fullcar.__version__}, indent=2)


class DownloadsView(pn.viewable.Viewer):
    """The Downloads card: the session's signals and energy table (CSV), its scenario (JSON)."""

    session = param.ClassSelector(class_=Session, allow_None=NoNone,
                                  doc="The session whose result is given.")

    def signals(self) -> io.StringIO:
        """The shown signal of every case, one row per sample (CSV)."""
        return io.StringIO(signals_csv(self.session.result))

    def energy(self) -> io.StringIO:
        """The energy table with the seed's reported deltas (CSV)."""
        return io.StringIO(energy_csv(self.session.result))

    def scenario(self) -> io.StringIO:
        """The current setting and car (JSON)."""
        return io.StringIO(scenario_json(self.session.settings,
                                         self.session.vehicle_settings.vehicle()))

    def signals_file(self) -> io.BytesIO:
        """What the Signals button gives: the simulated traces with the measured and fitted
        ones beside them, UTF-8 with a byte-order mark (app/views/report.py)."""
        from app.views.report import signals_bytes  # (report.py uses this module's text)
        return signals_bytes(self.session.result, self.session.estimation)

    def report(self) -> io.StringIO:
        """The current study as one self-contained HTML page (app/views/report.py)."""
        from app.views.estimate import estimate_text
        from app.views.report import report_html
        s = self.session
        text = estimate_text(s.estimation, s.estimate_message, s.estimate_note)
        values = {k: v for k, v in s.settings.param.values().items() if k != "name"}
        return io.StringIO(report_html(s.result, values, s.recording, s.estimation, text))

    def contents(self) -> list:
        """The card's download buttons: the report first (one click for the whole study)."""
        return download_buttons([(self.report, "fullcar_report.html", "Report (HTML)"),
                                 (self.signals_file, "fullcar_signals.csv", "Signals (CSV)"),
                                 (self.energy, "fullcar_energy.csv", "Energy table (CSV)"),
                                 (self.scenario, "fullcar_scenario.json", "Scenario (JSON)")])

    def __panel__(self) -> pn.Column:
        return pn.Column(*self.contents())

"""What the dashboard gives to read or download, as pure functions of a result: the energy
table as Markdown, the signals and the energy table as CSV (cells escaped by
:mod:`fullcar.export`). ``None`` (nothing simulated yet) gives a one-line explanation."""

from __future__ import annotations

import io

from app.state import Result
from fullcar.export import csv_safe, csv_writer


def rows_markdown(result: Result) -> str:
    """The energy table (full and low band, the seed's reported Δ, RMS, peak) in Markdown."""
    head = "| case | energy (m/s²)²·s | Δ full | Δ low | seed Δ | RMS | peak |\n" \
           "|---|---:|---:|---:|---:|---:|---:|\n"
    body = ""
    for row in result.table:
        rep = result.reported.get(row["case"])
        seed = "—" if rep is None else f"{rep:+.1f} %"
        body += (f"| {row['case']} | {row['energy']:.4g} | {row['delta_pct']:+.1f} % | "
                 f"{row['delta_low_pct']:+.1f} % | {seed} | {row['rms']:.3g} | "
                 f"{row['peak']:.3g} |\n")
    return head + body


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

"""LabVIEW Measurement files (LVM, NI's text format): each channel's own sample interval.

An LVM file's second header block gives, per channel, ``Samples`` (how many) and
``Delta_X`` (the interval, s) — channels of one file may be sampled at different rates, their
columns then of different lengths (empty fields at the tail). A column the user wrote as
"time" is one more channel (its Delta_X 1: indexed by sample). So the time base of an LVM
file is not a column: it is the chosen channels' Delta_X, and only channels sharing it are
read together (NI, "Specification of the LabVIEW Measurement File (.lvm)").
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

import numpy as np

from .layout import split_fields
from .options import ReadOptions
from .table import Table


@dataclass(frozen=True)
class LvmChannels:
    """Per channel name: ``delta_x`` (s) and ``samples`` from the file's header block."""

    delta_x: dict[str, float]
    samples: dict[str, int]


def lvm_channels(head_lines: list[str], names: list[str], delimiter: str) -> LvmChannels | None:
    """The channels' Delta_X and Samples when the file is an LVM file (its first line
    "LabVIEW Measurement"), else None. ``names``: the header's columns, the X_Value column
    first as LabVIEW writes it."""
    if not head_lines or not head_lines[0].strip().startswith("LabVIEW Measurement"):
        return None
    rows: dict[str, list[str]] = {}
    for line in head_lines:
        parts = split_fields(line, delimiter)
        if parts and parts[0] in ("Delta_X", "Samples"):
            rows[parts[0]] = [p for p in parts[1:] if p != ""]   # the last block's wins
    channels = [n for n in names if n not in ("X_Value", "Comment")]
    try:
        delta = [float(v) for v in rows.get("Delta_X", [])]
        samples = [int(float(v)) for v in rows.get("Samples", [])]
    except ValueError:
        return None
    if len(delta) != len(channels) or len(samples) != len(channels):
        return None
    return LvmChannels(dict(zip(channels, delta)), dict(zip(channels, samples)))


def apply_lvm(table: Table, lvm: LvmChannels, options: ReadOptions, label: str,
              warnings: list[str]) -> tuple[Table, ReadOptions]:
    """The table cut to the channels that share the vertical's Delta_X (the one given by
    ``column=``, else those named as accelerations, else the most common interval), their
    rows to its Samples, and the options with that rate and no time column. A ``time_column``
    the user gave is kept as it is (the file's own column then sets the time)."""
    if options.time_column is not None:
        return table, options
    known = [n for n in table.names if n in lvm.delta_x and lvm.delta_x[n] < 1.0]
    if not known:
        return table, options
    if isinstance(options.column, str) and options.column in known:
        delta = lvm.delta_x[options.column]
    else:
        accel = [n for n in known if re.search(r"acc", n, re.I)]
        pool = accel or known
        values, counts = np.unique([lvm.delta_x[n] for n in pool], return_counts=True)
        delta = float(values[np.argmax(counts)])
    keep = [i for i, n in enumerate(table.names) if lvm.delta_x.get(n) == delta]
    rows = max(lvm.samples[table.names[i]] for i in keep)
    left = [n for n in table.names if lvm.delta_x.get(n) != delta]
    warnings.append(
        f"LabVIEW LVM: {', '.join(repr(table.names[i]) for i in keep)} sampled every "
        f"{delta * 1e3:.4g} ms (Delta_X: {1 / delta:.6g} Hz), {rows} samples"
        + (f"; {', '.join(repr(n) for n in left)} at other intervals left out (give "
           "time_column= to read by a column of the file)" if left else "") + ".")
    cut = Table([table.names[i] for i in keep], [table.units[i] for i in keep],
                [table.columns[i][:rows] for i in keep])
    fs = options.fs if options.fs is not None else 1.0 / delta
    return cut, replace(options, time_column="none", fs=fs)

"""What a library entry keeps besides its bytes: the user's test metadata, the import options
and the parsed recording's summary, each checked or made in one place
(:class:`fullcar.recordings.store.RecordingStore` stores them)."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import fields
from typing import Any

from ..errors import InputError
from .events import find_events
from .recording import ReadOptions, Recording

METADATA_FIELDS = ("date", "vehicle", "pressure_FL", "pressure_FR", "pressure_RL",
                   "pressure_RR", "speed_kmh", "bump", "case", "notes")
"""What a user records about a test drive (all optional)."""
IMPORT_OPTIONS = tuple(f.name for f in fields(ReadOptions) if f.name != "max_bytes")
"""The import options a library entry keeps (:class:`fullcar.ReadOptions`' fields)."""


def check_metadata(metadata: dict[str, Any] | None) -> dict[str, Any]:
    """The test metadata a user gave, checked: only :data:`METADATA_FIELDS` (an unknown one
    refused naming it), pressures and speed as numbers, text fields cut at 2,000 characters."""
    meta = dict(metadata or {})
    unknown = sorted(set(meta) - set(METADATA_FIELDS))
    if unknown:
        raise InputError(f"unknown metadata field(s) {', '.join(unknown)}; expected some of "
                         f"{', '.join(METADATA_FIELDS)}")
    for key in ("pressure_FL", "pressure_FR", "pressure_RL", "pressure_RR", "speed_kmh"):
        if meta.get(key) not in (None, ""):
            try:
                meta[key] = float(meta[key])
            except (TypeError, ValueError):
                raise InputError(f"metadata {key} must be a number, got {meta[key]!r}") from None
    for key in ("date", "vehicle", "bump", "case", "notes"):
        if key in meta and meta[key] is not None:
            meta[key] = str(meta[key])[:2000]
    return meta


def check_options(options: ReadOptions | Mapping[str, Any] | None) -> ReadOptions:
    """The options validated as one :class:`ReadOptions` (an unknown or bad one refused
    naming the field); the store keeps what differs from the defaults."""
    if isinstance(options, ReadOptions):
        return options
    if options and "max_bytes" in options:
        raise InputError("max_bytes is not an import option a library entry keeps")
    return ReadOptions.from_mapping(options)


def summarise(rec: Recording) -> dict[str, Any]:
    """What the library keeps and shows of a parsed recording, its bump crossings
    (:func:`fullcar.find_events`, default settings) included."""
    try:
        events = [dataclasses.asdict(ev) for ev in find_events(rec)]
    except InputError:   # a rate too low for the event band: a recording without events
        events = []
    return {"fs": rec.fs, "duration_s": rec.duration, "samples": int(rec.t.size),
            "acc_column": rec.acc_column, "channels": list(rec.channels),
            "warnings": list(rec.warnings),
            "time_unit": rec.metadata.get("time_unit"), "acc_unit": rec.metadata.get("acc_unit"),
            "events": json.loads(json.dumps(events, default=float))}

"""One browser session's state, as params: what is set, what it computed, what went wrong.

No widgets: the views hold the session (``session = param.ClassSelector(class_=Session)``),
write into it what their widgets set and draw what it holds; :class:`app.session.updater.Updater`
turns its inputs into its :attr:`Session.result`. Panel's "Structure with a DataStore" shape.
"""

from __future__ import annotations

from typing import Any

import param
from param.parameters import NoNone

import fullcar
from app.session.compute import Result, Snapshot
from app.session.settings import Settings, VehicleSettings, VehicleSettingsBase

MEASURED_INPUTS = ("recording", "offset_s", "align", "event", "noise_rms")
"""The session's params, besides the settings and the car, that an update reads."""


class Session(param.Parameterized):
    """One browser session's settings, measured inputs and results. Nothing is shared."""

    settings = param.ClassSelector(class_=Settings, allow_None=NoNone, constant=True,
                                   doc="Every setting of the views (Settings).")
    vehicle_settings = param.ClassSelector(class_=VehicleSettingsBase, allow_None=NoNone,
                                           constant=True,
                                           doc="The car, Table 1 editable (VehicleSettings).")
    recording = param.Parameter(default=None,
                                doc="The active fullcar.Recording (the uploads' choice), or None.")
    offset_s = param.Number(default=0.0, doc="Manual time offset of the recording (s).")
    align = param.Boolean(default=True, doc="Align the recording by cross-correlation.")
    event = param.ClassSelector(class_=fullcar.Event, default=None, allow_None=True,
                                doc="The crossing the comparison is windowed on; None: all.")
    noise_rms = param.Number(default=None, allow_None=True,
                             doc="The active recording's noise floor (m/s² RMS), if measured.")
    result = param.ClassSelector(class_=Result, default=None, allow_None=True,
                                 doc="What the plots show for the current setting.")
    text_result = param.ClassSelector(
        class_=Result, default=None, allow_None=True,
        doc="What the text panes show: the result, once the setting has rested while served.")
    status = param.String(default="", doc="Timing of the last update, for the curious.")
    last_compute_ms = param.Number(default=float("nan"), doc="The last update's work (ms).")
    error = param.String(default="", doc="Why the last thing asked was not done, as plain "
                                         "text (shown literally); empty: nothing to say.")
    estimation = param.ClassSelector(class_=fullcar.Estimation, default=None,
                                     allow_None=True, doc="The last pressure estimate.")
    estimate_message = param.String(default="", doc="Why there is no estimate (Markdown).")
    estimate_note = param.String(default="", doc="Which crossing the estimate fitted, in "
                                                 "words (Markdown), set with the estimate.")
    crossings = param.List(default=[], item_type=fullcar.Event,
                           doc="The crossings listed for the active recording (its table's, "
                               "then any the user marked), in the table's order.")
    estimate_fitted = param.List(default=[], item_type=fullcar.Event,
                                 doc="The crossings the last estimate fitted.")
    estimate_busy = param.Boolean(default=False, doc="An estimate is being computed.")

    def __init__(self, **params: Any) -> None:
        params.setdefault("settings", Settings())
        params.setdefault("vehicle_settings", VehicleSettings())
        super().__init__(**params)

    def snapshot(self) -> Snapshot:
        """What one update reads, copied, so a worker never sees a setting change under it.
        Raises ValueError for an implausible car."""
        values = {k: v for k, v in self.settings.param.values().items() if k != "name"}
        return Snapshot(Settings(**values), self.vehicle_settings.vehicle(), self.recording,
                        self.offset_s, self.align, self.event, self.noise_rms)

    def fail(self, text: str) -> None:
        """Say why something was not done (the page shows ``text`` as literal text)."""
        self.error = text

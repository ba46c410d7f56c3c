"""The Calibrate card: the car fitted to the session's recordings made at gauged pressures
(:func:`fullcar.calibrate`), shown with its intervals and what the drives cannot fix, the
first crossing before and after, *Use this car* and the car as vehicle JSON; *Save to library
as …* keeps it by name in the library's cars (:class:`fullcar.CarStore`, with the recordings'
names and SHA-256 and the crossings, who and when), whose list below has its own *Use this
car*.

The work is built from the widgets on the session's thread and run by the session's job
runner (:func:`app.session.jobs.run_job`: in a worker when served); what it gives is
formatted by a pure function (:func:`calibration_markdown`) that tests call. The library's
reads and writes run the same way, off the event loop when served.
"""

from __future__ import annotations

import hashlib
import io
import json
import sqlite3
from collections.abc import Callable
from typing import Any

import panel as pn
import param
from bokeh.models import ColumnDataSource
from bokeh.plotting import figure
from param.parameters import NoNone

import fullcar
from app.session.jobs import run_job
from app.session.session import Session
from app.views.layout import disabling
from app.views.library import session_user
from app.views.text import md_lines, md_text
from app.views.uploads import Uploads
from fullcar.estimation.calibration import CAR_PARAMETERS
from fullcar.recordings.cars import CarStore, LibraryCar, calibrated_origin

AUTO = "what the drives determine (auto)"


def parse_pressures(text: str, name: str) -> tuple[float, float, float, float]:
    """Four gauge pressures (bar) from "2.3 2.3 2.3 2.3" (spaces, commas or semicolons);
    ValueError naming the recording and what was expected."""
    parts = [p for p in text.replace(",", " ").replace(";", " ").split() if p]
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 4 or not all(0.5 <= v <= 6.0 for v in values):
        raise ValueError(f"{name}: the gauged pressures must be four numbers in bar, FL FR RL "
                         f"RR, each 0.5–6 (e.g. 2.3 2.3 2.3 2.3), got {text!r}")
    return values[0], values[1], values[2], values[3]


def calibration_markdown(cal: fullcar.Calibration) -> str:
    """The calibration in words: each parameter's change and 95 % interval, the crossings'
    speeds, what the drives leave undetermined, the misfit verdict and the warnings; user
    text (the recordings' names) shown as text."""
    rows = ["| parameter | base | calibrated | 95 % interval | change |",
            "|---|---:|---:|---:|---:|"]
    for r in cal.table():
        rows.append(f"| {r['name']} | {r['base']:.4g} | {r['value']:.4g} | "
                    f"{r['low']:.4g} – {r['high']:.4g} | {r['change_pct']:+.1f} % |")
    speeds = ", ".join(f"{s.value:.1f}" for s in cal.speeds)
    text = (f"**{md_text(cal.name)}**\n\n" + "\n".join(rows)
            + f"\n\nCrossings' speeds (km/h): {speeds}.")
    if cal.misfit is not None:
        text += " " + md_text(cal.misfit.words("The calibrated model"))
    notes = [*cal.undetermined, *cal.warnings]
    if notes:
        text += "\n" + md_lines(notes)
    return text


def vehicle_json(cal: fullcar.Calibration) -> str:
    """The calibrated car as a vehicle file with its ``calibration`` note (as ``fullcar
    calibrate -o`` writes it)."""
    data: dict[str, Any] = cal.vehicle.to_dict()
    data["calibration"] = {"name": cal.name, "recordings": cal.recordings,
                           "crossings": cal.crossings, "parameters": cal.table(),
                           "undetermined": cal.undetermined}
    return json.dumps(data, indent=2) + "\n"


def car_label(car: LibraryCar) -> str:
    """A library car in the card's list: its name, where it came from, who added it when."""
    prefix = f"the library's car '{car.name}', "
    origin = car.words[len(prefix):] if car.words.startswith(prefix) else "set by hand"
    return f"{car.name} · {origin} · {car.added_at[:10]} by {car.added_by}"


class CalibrateView(pn.viewable.Viewer):
    """The Calibrate card: which recordings, their gauged pressures, the known mass, what to
    fit; the result, its before/after plot, *Use this car* and *Save vehicle JSON*."""

    session = param.ClassSelector(class_=Session, allow_None=NoNone,
                                  doc="The session whose car is calibrated.")
    calibration = param.ClassSelector(class_=fullcar.Calibration, default=None,
                                      allow_None=True, doc="The last calibration.")

    def __init__(self, uploads: Uploads, cars: CarStore | None = None, **params: Any) -> None:
        super().__init__(**params)
        self.uploads = uploads
        self._cars = cars
        self._shas: list[str | None] = []          # the calibration's recordings' SHA-256
        self._pending_shas: list[str | None] = []  # … of the one being computed
        self.library_vehicle: fullcar.Vehicle | None = None
        """The library car last used (held: estimates name it while it lives)."""
        self.recordings = pn.widgets.MultiChoice(label="Recordings (made at gauged pressures)",
                                                 options=[], css_classes=["calibrate-recordings"])
        self.pressure_rows = pn.Column(sizing_mode="stretch_width")
        self._pressures: dict[str, pn.widgets.TextInput] = {}
        self.mass = pn.widgets.FloatInput(label="Sprung mass from a weighbridge (kg)",
                                          value=self.session.vehicle_settings.vehicle().ms,
                                          start=1.0, end=20_000.0, step=10.0)
        self.fit = pn.widgets.MultiChoice(label="Fit", options=[AUTO, *CAR_PARAMETERS],
                                          value=[AUTO])
        self.button = pn.widgets.Button(label="Calibrate the car", color="primary",
                                        css_classes=["calibrate-button"])
        self.pane = pn.pane.Markdown("", sizing_mode="stretch_width",
                                     css_classes=["calibrate-result"])
        self.use = pn.widgets.Button(label="Use this car", disabled=True,
                                     css_classes=["calibrate-use"])
        self.save = pn.widgets.FileDownload(callback=self._json, filename="calibrated_car.json",
                                            label="Save vehicle JSON", disabled=True)
        self.car_name = pn.widgets.TextInput(label="Save to library as", disabled=True,
                                             placeholder="a name, e.g. lab Polo, March",
                                             css_classes=["calibrate-car-name"])
        self.replace = pn.widgets.Checkbox(label="replace a library car of that name",
                                           value=False)
        self.keep = pn.widgets.Button(label="Save to library", disabled=True,
                                      css_classes=["calibrate-keep"])
        self.cars = pn.widgets.Select(label="The library's cars", options={},
                                      css_classes=["calibrate-cars"])
        self.use_library = pn.widgets.Button(label="Use this car", disabled=True,
                                             css_classes=["calibrate-use-library"])
        self.trash_library = pn.widgets.Button(label="Move to trash", disabled=True,
                                               button_type="danger",
                                               css_classes=["calibrate-trash-library"],
                                               description="Move the chosen car to the "
                                               "library's trash (fullcar library car-restore "
                                               "NAME brings it back)")
        self.refresh_button = pn.widgets.Button(label="↻", width=40,
                                                description="Read the library's cars again")
        self.library_note = pn.pane.Markdown("", sizing_mode="stretch_width",
                                             css_classes=["calibrate-library-note"])
        self.source = ColumnDataSource({"t": [], "measured": [], "before": [], "after": []})
        self.button.on_click(lambda _event: self.run())
        self.use.on_click(lambda _event: self.use_car())
        self.keep.on_click(lambda _event: self.save_to_library())
        self.use_library.on_click(lambda _event: self.use_library_car())
        self.trash_library.on_click(lambda _event: self.trash_library_car())
        self.refresh_button.on_click(lambda _event: self.refresh_cars())
        self.cars.param.watch(lambda _e: self._enable_library_buttons(), "value")
        self.recordings.param.watch(self._on_choice, "value")
        uploads.param.watch(self._on_uploads, ["revision"])
        self._on_uploads()

    def _on_uploads(self, *_events: object) -> None:
        self.recordings.options = list(self.uploads.param.active.objects or [])

    def _on_choice(self, *_events: object) -> None:
        rows = []
        for name in self.recordings.value:
            box = self._pressures.setdefault(name, pn.widgets.TextInput(
                label=f"{name}: gauged pressures FL FR RL RR (bar)",
                value=" ".join(f"{p:g}" for p in self.session.settings.pressures())))
            rows.append(box)
        self.pressure_rows.objects = rows

    def calibrate_job(self) -> Callable[[], fullcar.Calibration]:
        """The calibration of the chosen recordings at the current setting's road and speed,
        read now (ValueError for a missing or malformed choice)."""
        s = self.session
        names = list(self.recordings.value)
        if not names:
            raise ValueError("choose the recordings to calibrate on (upload them first)")
        if s.result is None:
            raise ValueError("the current setting has no result to start from")
        recs = [self.uploads.recordings()[n] for n in names]
        # The originals' SHA-256, as the recordings library keys them (Uploads keeps the
        # bytes as uploaded; a name without them is noted as unknown).
        originals = [self.uploads.original(n) for n in names]
        self._pending_shas = [hashlib.sha256(b).hexdigest() if b is not None else None
                              for b in originals]
        pressures = [parse_pressures(self._pressures[n].value or "", n) for n in names]
        if self.mass.value is None:
            raise ValueError("the sprung mass is needed (the overall scale is not observable)")
        base_car = s.vehicle_settings.vehicle().replace(ms=float(self.mass.value))
        base = s.result.scenarios["current"].with_(vehicle=base_car, name="calibration")
        scenarios = [base.with_(pressures=p) for p in pressures]
        fit = "auto" if AUTO in self.fit.value or not self.fit.value else \
            [f for f in self.fit.value if f != AUTO]
        signal = s.settings.signal

        def work() -> fullcar.Calibration:
            return fullcar.calibrate(recs, base, fit, scenarios=scenarios, signal=signal)
        return work

    def run(self) -> None:
        """Calibrate (in a worker when served); the card shows the result."""
        try:
            work = self.calibrate_job()
        except ValueError as exc:
            self.session.fail(f"Not calibrated: {exc}")
            return
        run_job(work, self.show_calibration,
                lambda why: self.session.fail(f"Not calibrated: {why}"), disabling(self.button))

    def show_calibration(self, cal: fullcar.Calibration) -> None:
        self.calibration = cal
        self.pane.object = calibration_markdown(cal)
        self.source.data = {"t": cal.t, "measured": cal.measured, "before": cal.before,
                            "after": cal.after}
        self.use.disabled = self.save.disabled = False
        self.car_name.disabled = self.keep.disabled = False
        same = len(self._pending_shas) == len(cal.recordings)
        self._shas = list(self._pending_shas) if same else [None] * len(cal.recordings)

    def use_car(self) -> None:
        """The calibrated car becomes the session's (the Vehicle card and every view follow)."""
        if self.calibration is not None:
            self.session.vehicle_settings.load(self.calibration.vehicle)

    # -- the library's cars -----------------------------------------------------------------
    def _store(self) -> CarStore:
        """The library's cars (opened on first use; ValueError saying why it cannot be)."""
        if self._cars is None:
            try:
                self._cars = CarStore()
            except (OSError, sqlite3.Error) as exc:
                raise ValueError(f"the library is unavailable ({exc})") from None
        return self._cars

    def _say(self, text: str) -> None:
        self.library_note.object = text

    def save_to_library(self) -> None:
        """Keep the calibrated car in the library under the name typed (off the event loop);
        a taken name is refused naming the car unless *replace* is ticked."""
        cal, name, who = self.calibration, self.car_name.value or "", session_user()
        if cal is None:
            self.session.fail("Not saved: calibrate the car first")
            return
        origin = calibrated_origin(cal, self._shas)
        replace = bool(self.replace.value)

        def work() -> LibraryCar:
            return self._store().add(name, cal.vehicle, origin=origin, who=who,
                                     replace=replace)

        def saved(car: LibraryCar) -> None:
            self._say(f"Kept in the library as **{md_text(car.name)}**: {md_text(car.words)}.")
            self.refresh_cars(select=car.name)
        run_job(work, saved, self._refused("Not saved"), disabling(self.keep))

    def _refused(self, what: str) -> Callable[[str], None]:
        def refuse(why: str) -> None:
            self._say(f"{what}: {md_text(why)}")
            self.session.fail(f"{what}: {why}")
        return refuse

    def refresh_cars(self, select: str | None = None) -> None:
        """Read the library's cars again (off the event loop) into the list."""
        def work() -> list[LibraryCar]:
            return self._store().list()

        def show(cars: list[LibraryCar]) -> None:
            self.cars.options = {car_label(c): c.name for c in cars}
            names = [c.name for c in cars]
            if select in names:
                self.cars.value = select
            elif self.cars.value not in names:
                self.cars.value = names[0] if names else None
            self._enable_library_buttons()
        run_job(work, show, self._refused("The library's cars are not shown"),
                disabling(self.refresh_button))

    def use_library_car(self) -> None:
        """The chosen library car becomes the session's, as *Use this car* does (read off the
        event loop); estimates then name it as the library's car."""
        name = self.cars.value
        if not name:
            self.session.fail("Choose a car from the library first")
            return

        def work() -> fullcar.Vehicle:
            try:
                return self._store().get(name)
            except KeyError as exc:   # deleted meanwhile, from another session or the shell
                raise ValueError(exc.args[0]) from None

        def use(vehicle: fullcar.Vehicle) -> None:
            self.library_vehicle = vehicle
            self.session.vehicle_settings.load(vehicle)
            self._say(f"Using the library's car **{md_text(name)}**.")
        run_job(work, use, self._refused("Not used"), disabling(self.use_library))

    def _enable_library_buttons(self) -> None:
        self.use_library.disabled = self.trash_library.disabled = not self.cars.value

    def trash_library_car(self) -> None:
        """Move the chosen library car to the library's trash (off the event loop): kept there,
        restorable (``fullcar library car-restore NAME``), logged with who did it."""
        name, who = self.cars.value, session_user()
        if not name:
            self.session.fail("Choose a car from the library first")
            return

        def work() -> str:
            try:
                self._store().delete(name, who=who)
            except KeyError as exc:   # deleted meanwhile, from another session or the shell
                raise ValueError(exc.args[0]) from None
            return name

        def trashed(gone: str) -> None:
            self._say(f"**{md_text(gone)}** is in the library's trash now (`fullcar library "
                      "car-restore` brings it back).")
            self.refresh_cars()
        def busy(flag: bool) -> None:   # after the job: enabled only if a car is chosen
            self.trash_library.disabled = flag or not self.cars.value
        run_job(work, trashed, self._refused("Not moved to the trash"), busy)

    def _json(self) -> io.StringIO:
        return io.StringIO(vehicle_json(self.calibration) if self.calibration else "{}")

    def plot(self) -> figure:
        """The first crossing: measured, the base car's fit and the calibrated car's."""
        fig = figure(height=220, sizing_mode="stretch_width", tools="save,box_zoom,reset",
                     x_axis_label="time (s)", y_axis_label="body_acc_FL (m/s²)",
                     title="First crossing: measured, before and after calibration")
        fig.line("t", "measured", source=self.source, color="#555555", legend_label="measured")
        fig.line("t", "before", source=self.source, color="#E69F00", line_dash="dashed",
                 legend_label="base car")
        fig.line("t", "after", source=self.source, color="#0072B2", line_width=2,
                 legend_label="calibrated")
        fig.legend.label_text_font_size = "9px"
        return fig

    def widgets(self) -> list:
        """The card's contents."""
        self.refresh_cars()
        return [self.recordings, self.pressure_rows, self.mass, self.fit, self.button,
                self.pane, pn.pane.Bokeh(self.plot(), sizing_mode="stretch_width"),
                pn.Row(self.use, self.save), pn.Row(self.car_name, self.keep), self.replace,
                pn.Row(self.cars, self.refresh_button),
                pn.Row(self.use_library, self.trash_library), self.library_note]

    def __panel__(self) -> pn.Column:
        return pn.Column(*self.widgets())


"""A session's settings, as params with bounds, units and a doc (the help text), no widgets.

``Settings`` holds every control of the views; ``VehicleSettings`` holds Table 1, one param per
:class:`fullcar.Vehicle` field. :mod:`app.session.compute` turns them into what the views draw.
"""

from __future__ import annotations

import param

import fullcar
from fullcar.analysis.metrics import DEFAULT_LOW_BAND_HZ
from fullcar.analysis.spectral import DEFAULT_F_MAX, DEFAULT_OVERLAP, DEFAULT_WINDOW_S
from fullcar.model.road import BUMP_SHAPES
from fullcar.model.vehicle import CORNERS, VehicleField, vehicle_fields
from fullcar.solver.contact import CONTACT_MODELS

PRESSURE_BOUNDS = (0.8, 3.5)
SCENARIO_PARAMS = ("pressure_FL", "pressure_FR", "pressure_RL", "pressure_RR", "drive",
                   "speed_kmh", "road", "bump_shape", "bump_height", "bump_length",
                   "bump_width", "bump_offset", "iso_class", "road_length", "road_seed",
                   "contact", "tyre_law", "p_fz1", "contact_patch", "signal",
                   "window_s",
                   "overlap", "f_max", "low_band_hz")


class Settings(param.Parameterized):
    """Every setting of a view; each has its unit in the label and a help text."""

    pressure_FL = param.Number(2.3, bounds=PRESSURE_BOUNDS, step=0.05, label="FL pressure (bar)",
                               doc="Front-left tyre gauge pressure; the seed's standard is "
                                   "2.3 bar.")
    pressure_FR = param.Number(2.3, bounds=PRESSURE_BOUNDS, step=0.05, label="FR pressure (bar)",
                               doc="Front-right tyre gauge pressure.")
    pressure_RL = param.Number(2.3, bounds=PRESSURE_BOUNDS, step=0.05, label="RL pressure (bar)",
                               doc="Rear-left tyre gauge pressure.")
    pressure_RR = param.Number(2.3, bounds=PRESSURE_BOUNDS, step=0.05, label="RR pressure (bar)",
                               doc="Rear-right tyre gauge pressure.")
    drive: param.Selector[str] = param.Selector(
        objects=["RHD", "LHD"], default="RHD", label="Driving side",
        doc="Right-hand drive (the seed's British car): the driver's wheel is "
        "FR. Left-hand drive swaps driver and passenger in Table 3.")
    speed_kmh = param.Number(fullcar.simulation.DEFAULT_SPEED_KMH, bounds=(1.0, 120.0), step=0.5,
                             label="Speed (km/h)",
                             doc="Constant speed over the bump; the seed does not give it.")
    road: param.Selector[str] = param.Selector(
        objects=["bump", "random road (ISO 8608)"], default="bump",
        label="Road",
        doc="The seed's bump (shape and size below), or an ISO 8608 random "
        "road of the class below under both tracks (independent left "
        "and right profiles, the rear wheels on the front's track).")
    iso_class: param.Selector[str] = param.Selector(objects=list("ABCDEFGH"), default="C",
                               label="ISO 8608 class",
                               doc="Road class A (very good) … H (very poor): the displacement "
                                   "PSD G_d(0.1 cycles/m) = 16·4^k × 10⁻⁶ m³ (waviness 2).")
    road_length = param.Number(60.0, bounds=(5.0, 500.0), step=5.0, label="Road length (m)",
                               doc="Length of the random road; the run lasts while the car "
                                   "crosses it.")
    road_seed = param.Integer(0, bounds=(0, 10_000), label="Road seed",
                              doc="The random road's realisation (the same seed, the same "
                                  "road for every case on screen).")
    bump_shape: param.Selector[str] = param.Selector(objects=list(BUMP_SHAPES), default="half-sine",
                                label="Bump shape", doc="The seed gives no shape; half-sine "
                                "is the natural default (docs/model.md).")
    bump_height = param.Number(0.05, bounds=(0.005, 0.2), step=0.005, label="Bump height (m)",
                               doc="The seed's bump: 0.050 m.")
    bump_length = param.Number(0.45, bounds=(0.05, 5.0), step=0.05, label="Bump length (m)",
                               doc="Along the road; the seed's bump: 0.45 m.")
    bump_width = param.Number(5.8, bounds=(0.1, 10.0), step=0.1, label="Bump width (m)",
                              doc="Across the road; the seed's bump: 5.80 m (under both tracks).")
    bump_offset = param.Number(0.0, bounds=(-3.0, 3.0), step=0.05, label="Bump offset (m)",
                               doc="Lateral position of the bump's centre, left positive.")
    contact: param.Selector[str] = param.Selector(
        objects=list(CONTACT_MODELS), default="unilateral",
        label="Tyre contact",
        doc="Unilateral (default): a tyre only pushes, so a wheel leaves "
        "the road where its load would go below zero and lands where "
        "the road catches up. Linear: the seed's tyre, which may pull "
        "the wheel down (docs/model.md, 'Tyre contact').")
    tyre_law: param.Selector[str] = param.Selector(
        objects=["magic-formula", "proportional"], default="magic-formula",
        label="Tyre-pressure law",
        doc="Magic Formula 6.1 pressure term (default) or k_t ∝ p.")
    p_fz1 = param.Number(0.7097, bounds=(0.0, 2.0), step=0.01, label="p_Fz1 (–)",
                         doc="Magic Formula PFZ1: stiffness change per relative pressure change "
                             "(TNO example tyre: 0.7097).")
    contact_patch = param.Boolean(False, label="Contact-patch smoothing",
                                  doc="Average the road over the tyre's contact length "
                                      "(longer at low pressure). Off in the seed.")
    signal: param.Selector[str] = param.Selector(
        objects=list(fullcar.SIGNALS), default="body_acc_FL",
        label="Output signal",
        doc="The seed's sensor is body_acc_FL: the body over the front-left "
        "shock absorber.")
    window_s = param.Number(DEFAULT_WINDOW_S, bounds=(0.05, 4.0), step=0.05,
                            label="STFT window (s)", doc="Hann window length.")
    overlap = param.Number(DEFAULT_OVERLAP, bounds=(0.0, 0.95), step=0.05,
                           label="STFT overlap (–)", doc="Fraction of the window shared by "
                           "neighbouring slices; 0.75 makes the energy scaling exact.")
    f_max = param.Number(DEFAULT_F_MAX, bounds=(5.0, 200.0), step=5.0, label="STFT f max (Hz)",
                         doc="Highest frequency shown.")
    low_band_hz = param.Number(DEFAULT_LOW_BAND_HZ, bounds=(0.5, 50.0), step=0.5,
                               label="Low band edge (Hz)",
                               doc="Energy below this is the 'low band'; the seed leaves it "
                                   "open. 5 Hz splits body modes from wheel hop.")

    def pressures(self) -> tuple[float, float, float, float]:
        return (self.pressure_FL, self.pressure_FR, self.pressure_RL, self.pressure_RR)

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in SCENARIO_PARAMS}


class VehicleSettingsBase(param.Parameterized):
    """Table 1, editable; ``vehicle()`` validates through :class:`fullcar.Vehicle`."""

    def vehicle(self) -> fullcar.Vehicle:
        return fullcar.Vehicle(**{f.name: getattr(self, f.name) for f in vehicle_fields()})

    def load(self, vehicle: fullcar.Vehicle) -> None:
        self.param.update(**vehicle.to_dict())


def _vehicle_parameter(f: VehicleField) -> param.Number:
    # An optional field (a damper's rebound slope) is None where the seed has nothing: the
    # form's box is then empty, and emptying it goes back to the seed's model.
    table1 = "none (as compression)" if f.default is None else f"{f.default:g}"
    return param.Number(f.default, bounds=(f.lower, f.upper), allow_None=f.default is None,
                        label=f"{f.name} {f.label} ({f.unit})",
                        doc=f"{f.label} ({f.unit}); Table 1: {table1}")


# One parameter per Vehicle field, defaults, units and bounds from fullcar.model.vehicle:
# Table 1 is typed once, in the library, and a new Vehicle field appears here by itself.
VehicleSettings = type("VehicleSettings", (VehicleSettingsBase,),
                       {f.name: _vehicle_parameter(f) for f in vehicle_fields()})



def corner_labels(drive: str) -> dict[str, str]:
    """FL → 'FL (passenger)' etc. for the driving side."""
    driver = "FR" if drive == "RHD" else "FL"
    return {c: c + (" (driver)" if c == driver else " (passenger)" if c[0] == "F" else "")
            for c in CORNERS}

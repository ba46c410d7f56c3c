"""The seed's test cases (Table 3) and its reported results, for showing beside the model's.

Hamed, Tesfa, Gu and Ball (University of Huddersfield): a 2003 VW Polo, right-hand drive, so
the driver's wheel is FR and the passenger's FL (docs/model.md). The reported energy increases are
the abstract's and the results section's: +27 % (driver wheel), +30.5 % (passenger wheel),
+28.2 % (both front); the conclusion swaps driver and passenger (erratum 4).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InputError

STANDARD_PRESSURE_BAR = 2.3
LOW_PRESSURE_BAR = 1.5


@dataclass(frozen=True)
class Case:
    """One Table 3 case: its letter, description, pressures (bar, FL FR RL RR) and the seed's
    reported total-energy change (%) against case A, or None for A itself."""

    label: str
    description: str
    pressures: tuple[float, float, float, float]
    reported_delta_pct: float | None


def table3_cases(drive: str = "RHD", standard_bar: float = STANDARD_PRESSURE_BAR,
                 low_bar: float = LOW_PRESSURE_BAR) -> list[Case]:
    """Table 3's cases A–D for a right-hand-drive ("RHD", the seed's car: driver FR) or a
    left-hand-drive ("LHD": driver FL) car."""
    if drive not in ("RHD", "LHD"):
        raise InputError(f"drive must be 'RHD' or 'LHD', got {drive!r}")
    s, low = standard_bar, low_bar
    passenger_fl = drive == "RHD"
    passenger = (low, s, s, s) if passenger_fl else (s, low, s, s)
    driver = (s, low, s, s) if passenger_fl else (low, s, s, s)
    return [
        Case("A", "all standard", (s, s, s, s), None),
        Case("B", f"passenger wheel ({'FL' if passenger_fl else 'FR'}) at {low:g} bar",
             passenger, 30.5),
        Case("C", f"driver wheel ({'FR' if passenger_fl else 'FL'}) at {low:g} bar", driver, 27.0),
        Case("D", f"both front at {low:g} bar", (low, low, s, s), 28.2),
    ]

"""Flight logs: one CSV row per vehicle per log period, true state and autopilot status.

Columns: ``sysid, time_s, north_m, east_m, down_m, vn_m_s, ve_m_s, vd_m_s, roll_deg,
pitch_deg, yaw_deg, mode, armed, landed_state, battery``. Positions are the simulator's
truth in the local NED frame (origin at the start position on the ground); ``mode`` is the
autopilot's mode name (HOLD, TAKEOFF, ...). Read it back with :func:`read_flight_log`.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import IO

from .vehicle import SimulatedVehicle

COLUMNS = (
    "sysid",
    "time_s",
    "north_m",
    "east_m",
    "down_m",
    "vn_m_s",
    "ve_m_s",
    "vd_m_s",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "mode",
    "armed",
    "landed_state",
    "battery",
)


class FlightLog:
    """Append the flights of one or more vehicles to a CSV file.

    Parameters
    ----------
    path : str or Path
        The file (created, or truncated).
    rate : float
        Rows per simulated second per vehicle.

    Use :meth:`attach` for each vehicle, and :meth:`close` (or ``with``) at the end.
    """

    def __init__(self, path: str | Path, rate: float = 10.0):
        if rate <= 0:
            raise ValueError(f"flight log rate must be positive, got {rate}")
        self.path = Path(path)
        self.period = 1.0 / rate
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[str] = self.path.open("w", newline="")
        self._writer = csv.writer(self._file)
        self._writer.writerow(COLUMNS)
        self._next: dict[int, float] = {}

    def attach(self, vehicle: SimulatedVehicle, sysid: int) -> None:
        self._next[sysid] = 0.0

        def listener(v: SimulatedVehicle) -> None:
            if v.time + 1e-9 >= self._next[sysid]:
                self._next[sysid] = v.time + self.period
                self.write(v, sysid)

        vehicle.listeners.append(listener)

    def write(self, vehicle: SimulatedVehicle, sysid: int) -> None:
        s = vehicle.state
        ap = vehicle.autopilot
        roll, pitch, yaw = s.euler()
        self._writer.writerow(
            (
                sysid,
                f"{s.time:.3f}",
                *(f"{x:.4f}" for x in s.position),
                *(f"{x:.4f}" for x in s.velocity),
                *(f"{math.degrees(a):.2f}" for a in (roll, pitch, yaw)),
                ap.mode.name,
                int(ap.armed),
                ap.landed_state.name,
                f"{s.battery_charge:.4f}",
            )
        )

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()

    def __enter__(self) -> FlightLog:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_flight_log(path: str | Path) -> list[dict[str, str]]:
    """The rows of a flight log as dictionaries keyed by :data:`COLUMNS`."""
    with Path(path).open(newline="") as f:
        reader = csv.DictReader(f)
        if tuple(reader.fieldnames or ()) != COLUMNS:
            raise ValueError(f"{path}: not a pantomime flight log (columns {reader.fieldnames})")
        return list(reader)

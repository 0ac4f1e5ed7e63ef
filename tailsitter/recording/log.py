"""FlightLog: every control tick's state, command and telemetry in preallocated columns.

Column names carry units and frames (``north_m``, ``delta_e_rad``, ``p_body_rad_s``); commands
end in ``_cmd`` before the unit. ``attitude_eta1..4`` is the paper's scalar-last quaternion of
the body relative to NED; ``throttle`` is the actual propeller speed over its maximum.

Rows are control ticks: the state at the tick's time and the command the policy returned
for it. Appending is a handful of float stores, so logging every tick costs
little; the columns become numpy arrays without copying row by row.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from tailsitter.aero.hover import aileron_elevator_from_elevons
from tailsitter.state import Command, VehicleState

STATE_COLUMNS = (
    "time_s",
    "north_m",
    "east_m",
    "altitude_m",
    "v_north_m_s",
    "v_east_m_s",
    "v_down_m_s",
    "attitude_eta1",
    "attitude_eta2",
    "attitude_eta3",
    "attitude_eta4",
    "p_body_rad_s",
    "q_body_rad_s",
    "r_body_rad_s",
    "elevon_left_rad",
    "elevon_right_rad",
    "rudder_rad",
    "delta_a_rad",
    "delta_e_rad",
    "thrust_n",
    "propeller_speed_rad_s",
    "throttle",
)
COMMAND_COLUMNS = ("throttle_cmd", "elevon_left_cmd_rad", "elevon_right_cmd_rad", "rudder_cmd_rad")


class FlightLog:
    """Columns of floats, one row per control tick, capacity fixed up front."""

    def __init__(
        self, capacity: int, max_propeller_speed_rad_s: float, telemetry_names: tuple[str, ...] = ()
    ):
        self.names: tuple[str, ...] = STATE_COLUMNS + COMMAND_COLUMNS + telemetry_names
        self._max_speed = max_propeller_speed_rad_s
        self._telemetry_names = telemetry_names
        self._data = np.full((capacity, len(self.names)), np.nan)
        self.rows = 0

    @property
    def capacity(self) -> int:
        return int(self._data.shape[0])

    def append(self, state: VehicleState, command: Command, telemetry: Mapping[str, float]) -> None:
        if self.rows >= self.capacity:
            raise IndexError("flight log is full")
        da, de = aileron_elevator_from_elevons(state.elevon_left_rad, state.elevon_right_rad)
        row = [
            state.time_s,
            *state.position_ned_m[:2].tolist(),
            state.altitude_m,
            *state.velocity_ned_m_s.tolist(),
            *state.attitude.tolist(),
            *state.body_rates_rad_s.tolist(),
            state.elevon_left_rad,
            state.elevon_right_rad,
            state.rudder_rad,
            da,
            de,
            state.thrust_n,
            state.propeller_speed_rad_s,
            state.propeller_speed_rad_s / self._max_speed,
            command.throttle,
            command.elevon_left_rad,
            command.elevon_right_rad,
            command.rudder_rad,
        ]
        row.extend(telemetry.get(name, float("nan")) for name in self._telemetry_names)
        self._data[self.rows] = row
        self.rows += 1

    @property
    def max_propeller_speed_rad_s(self) -> float:
        """What the ``throttle`` column divides the propeller speed by (the designed vehicle's
        maximum, which model error may make differ from the flown one's)."""
        return self._max_speed

    @property
    def buffer(self) -> NDArray[np.float64]:
        """The whole preallocated table (rows past :attr:`rows` unwritten), for a writer that
        fills rows itself (:mod:`tailsitter.compiled_flight`) and then sets :attr:`rows`."""
        return self._data

    def column(self, name: str) -> NDArray[np.float64]:
        """The recorded values of one column (a view: rows so far)."""
        return self._data[: self.rows, self.names.index(name)]

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.column(name)

    def table(self) -> NDArray[np.float64]:
        """All rows so far, columns in ``names`` order."""
        return self._data[: self.rows]

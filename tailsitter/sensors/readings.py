"""What the sensors are given (the truth at a control tick) and what they return.

Frames as everywhere (:mod:`tailsitter.state`): NED inertial, FRD body, the paper's
scalar-last quaternion of the body relative to NED. A reading is ``None`` at a tick where
that sensor has no new sample.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from tailsitter import quaternion as quat

if TYPE_CHECKING:
    from tailsitter.state import VehicleState

Vector = NDArray[np.float64]


@dataclasses.dataclass(frozen=True, eq=False)
class TruthSample:
    """The true motion at ``time_s``. ``specific_force_body_m_s2`` is what an ideal
    accelerometer reads, body axes: the mean acceleration over the last control period less
    gravity, ``A(q) (dv/T - g)`` (the delta-velocity an IMU integrates; -g, i.e. (0, 0, -9.81)
    in NED rotated into the body, at rest)."""

    time_s: float
    position_ned_m: Vector
    velocity_ned_m_s: Vector
    attitude: Vector
    body_rates_rad_s: Vector
    specific_force_body_m_s2: Vector


def truth_sample(state: VehicleState, previous: VehicleState | None, gravity_ned_m_s2: Vector) -> TruthSample:
    """What the sensors sample at the tick of ``state``, ``previous`` the state of the tick
    before (None at a run's first tick). The specific force is the mean acceleration over the
    ticks between, ``(v - v_prev) / (t - t_prev)``, less gravity (``gravity_ned_m_s2``, NED,
    m/s^2: (0, 0, g)), in body axes at the tick: the delta-velocity an IMU integrates between
    samples. With no earlier tick (or no time since it) the acceleration is taken as zero: the
    vehicle standing, or released at rest, reads -g rotated into the body. One function for
    :class:`~tailsitter.avionics.Avionics` and the environments' readings, so both read the
    same accelerometer."""
    if previous is None or state.time_s <= previous.time_s:
        acceleration = np.zeros(3)
    else:
        acceleration = (state.velocity_ned_m_s - previous.velocity_ned_m_s) / (state.time_s - previous.time_s)
    return TruthSample(
        time_s=state.time_s,
        position_ned_m=state.position_ned_m,
        velocity_ned_m_s=state.velocity_ned_m_s,
        attitude=state.attitude,
        body_rates_rad_s=state.body_rates_rad_s,
        specific_force_body_m_s2=quat.attitude_matrix(state.attitude) @ (acceleration - gravity_ned_m_s2),
    )


@dataclasses.dataclass(frozen=True, eq=False)
class ImuReading:
    time_s: float
    gyro_rad_s: Vector  # body rates, FRD
    accel_m_s2: Vector  # specific force, FRD


@dataclasses.dataclass(frozen=True, eq=False)
class GnssReading:
    """A fix that arrives at ``time_s`` and describes the vehicle at ``valid_at_s`` (latency)."""

    time_s: float
    valid_at_s: float
    position_ned_m: Vector  # relative to the run's origin (a local tangent plane)
    velocity_ned_m_s: Vector


@dataclasses.dataclass(frozen=True, eq=False)
class BarometerReading:
    time_s: float
    pressure_pa: float


@dataclasses.dataclass(frozen=True, eq=False)
class MagnetometerReading:
    time_s: float
    field_body_ut: Vector  # FRD, microtesla


@dataclasses.dataclass(frozen=True, eq=False)
class Readings:
    """Everything the sensors produced at one control tick."""

    imu: ImuReading | None = None
    gnss: GnssReading | None = None
    barometer: BarometerReading | None = None
    magnetometer: MagnetometerReading | None = None

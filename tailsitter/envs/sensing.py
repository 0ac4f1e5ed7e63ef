"""The sensor readings as observations (``sensors=True``): the vehicle's seeded
:class:`~tailsitter.sensors.SensorSuite`, sampled once per control tick from the truth.

Each reading is held between its samples, as the recorded telemetry holds it. Every sensor
samples at an episode's first tick (each rate divides the control rate, which the loader
checks, so tick 0 is a sample tick of each), the GNSS included: its latency is a history of
the truth that starts with the first state, so its fixes over the first ``latency_s``
describe that state, and later ones the state ``latency_s`` earlier. An observation is thus
always a reading; the zeros it starts from stand only until that first sample, so that an
observation is finite whatever. The accelerometer's truth is
:func:`tailsitter.sensors.truth_sample`'s, as :meth:`tailsitter.avionics.Avionics.truth` takes
it (zero acceleration at an episode's first tick).
"""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np
from numpy.typing import NDArray

from tailsitter.sensors import SensorSuite, SensorSuiteSpec, truth_sample
from tailsitter.state import VehicleState

# Observation name -> the suite's telemetry columns it gathers (units in both).
SENSOR_OBSERVATIONS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("imu_gyro_rad_s", ("imu_gyro_p_rad_s", "imu_gyro_q_rad_s", "imu_gyro_r_rad_s")),
    ("imu_accel_m_s2", ("imu_accel_x_m_s2", "imu_accel_y_m_s2", "imu_accel_z_m_s2")),
    ("gnss_position_ned_m", ("gnss_north_m", "gnss_east_m", "gnss_down_m")),
    ("gnss_velocity_ned_m_s", ("gnss_vel_north_m_s", "gnss_vel_east_m_s", "gnss_vel_down_m_s")),
    ("baro_pressure_pa", ("baro_pressure_pa",)),
    ("magnetometer_ut", ("mag_x_ut", "mag_y_ut", "mag_z_ut")),
)
# Every sensor observation (name, size), in the order the observation has them.
SENSOR_SIZES: tuple[tuple[str, int], ...] = tuple(
    (name, len(columns)) for name, columns in SENSOR_OBSERVATIONS
)


class SensorReadings:
    """The suite of one episode (seeded per episode) and its latest readings."""

    def __init__(self, spec: SensorSuiteSpec, control_rate_hz: float, gravity_m_s2: float):
        self._spec = spec
        self._rate_hz = control_rate_hz
        self._gravity = np.array([0.0, 0.0, gravity_m_s2])
        self._suite: SensorSuite | None = None
        self._previous: VehicleState | None = None
        self._latest: OrderedDict[str, NDArray[np.float64]] = OrderedDict(
            (name, np.zeros(size)) for name, size in SENSOR_SIZES
        )

    def start(self, seed: int, state: VehicleState) -> None:
        """A new episode: a suite seeded with ``seed`` (its own streams per sensor), sampled at
        the first state."""
        self._suite = SensorSuite(self._spec, control_rate_hz=self._rate_hz, seed=seed)
        self._previous = None
        for value in self._latest.values():
            value[:] = 0.0
        self.sample(state)

    def sample(self, state: VehicleState) -> None:
        """This tick's readings (once per control tick)."""
        if self._suite is None:
            raise RuntimeError("no episode started")
        truth = truth_sample(state, self._previous, self._gravity)
        self._previous = state
        columns = self._suite.telemetry(self._suite.sample(truth))
        for name, keys in SENSOR_OBSERVATIONS:
            values = [columns[k] for k in keys]
            if all(math.isfinite(v) for v in values):  # NaN: no sample yet, keep the zeros
                self._latest[name] = np.array(values)

    def observations(self) -> OrderedDict[str, NDArray[np.float64]]:
        """Copies of the latest readings, by observation name."""
        return OrderedDict((name, value.copy()) for name, value in self._latest.items())

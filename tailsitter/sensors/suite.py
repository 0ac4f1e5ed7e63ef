"""All of a vehicle's sensors, sampled together at every control tick.

Each sensor draws from its own stream, ``seeding.stream(seed, "sensors.<name>")``, so adding
or changing one sensor never changes another's numbers.
"""

from __future__ import annotations

import math

from tailsitter import seeding
from tailsitter.sensors.barometer import Barometer
from tailsitter.sensors.gnss import Gnss
from tailsitter.sensors.imu import Imu
from tailsitter.sensors.magnetometer import Magnetometer
from tailsitter.sensors.readings import Readings, TruthSample
from tailsitter.sensors.specs import SensorSuiteSpec

TELEMETRY_COLUMNS: tuple[str, ...] = (
    "imu_gyro_p_rad_s",
    "imu_gyro_q_rad_s",
    "imu_gyro_r_rad_s",
    "imu_accel_x_m_s2",
    "imu_accel_y_m_s2",
    "imu_accel_z_m_s2",
    "gnss_north_m",
    "gnss_east_m",
    "gnss_down_m",
    "gnss_vel_north_m_s",
    "gnss_vel_east_m_s",
    "gnss_vel_down_m_s",
    "gnss_valid_at_s",
    "baro_pressure_pa",
    "mag_x_ut",
    "mag_y_ut",
    "mag_z_ut",
)


class SensorSuite:
    """The IMU, GNSS, barometer and magnetometer of ``spec`` at ``control_rate_hz``, seeded.

    Call :meth:`sample` once per control tick (it counts the ticks from 0 at construction or
    :meth:`reset`); a reset run is bit-identical to a fresh one. ``spec.check_rates`` raises a
    :class:`~tailsitter.errors.FieldError` (key relative to ``sensors``) on rates that do not
    divide the control rate.
    """

    def __init__(self, spec: SensorSuiteSpec, *, control_rate_hz: float, seed: int) -> None:
        spec.check_rates(control_rate_hz)
        self.spec = spec
        self.control_rate_hz = control_rate_hz
        self.imu = Imu(spec.imu, control_rate_hz, seeding.stream(seed, "sensors.imu"))
        self.gnss = Gnss(spec.gnss, control_rate_hz, seeding.stream(seed, "sensors.gnss"))
        self.barometer = Barometer(spec.barometer, control_rate_hz, seeding.stream(seed, "sensors.barometer"))
        self.magnetometer = Magnetometer(
            spec.magnetometer, control_rate_hz, seeding.stream(seed, "sensors.magnetometer")
        )
        self._tick = 0
        self._latest: dict[str, float] = dict.fromkeys(TELEMETRY_COLUMNS, math.nan)

    def reset(self) -> None:
        """Back to the state at construction: tick 0, every sensor reset, telemetry NaN."""
        self.imu.reset()
        self.gnss.reset()
        self.barometer.reset()
        self.magnetometer.reset()
        self._tick = 0
        self._latest = dict.fromkeys(TELEMETRY_COLUMNS, math.nan)

    @property
    def tick(self) -> int:
        """The control tick the next :meth:`sample` call is."""
        return self._tick

    def sample(self, truth: TruthSample) -> Readings:
        """What every sensor produced at this control tick (None where none is due)."""
        tick = self._tick
        self._tick += 1
        return Readings(
            imu=self.imu.sample(truth, tick),
            gnss=self.gnss.sample(truth, tick),
            barometer=self.barometer.sample(truth, tick),
            magnetometer=self.magnetometer.sample(truth, tick),
        )

    def telemetry(self, readings: Readings) -> dict[str, float]:
        """The latest value of every reading as named columns (:data:`TELEMETRY_COLUMNS`, units
        in the names), held between samples; NaN before a sensor's first sample."""
        latest = self._latest
        if readings.imu is not None:
            p, q, r = readings.imu.gyro_rad_s.tolist()
            x, y, z = readings.imu.accel_m_s2.tolist()
            latest["imu_gyro_p_rad_s"], latest["imu_gyro_q_rad_s"], latest["imu_gyro_r_rad_s"] = p, q, r
            latest["imu_accel_x_m_s2"], latest["imu_accel_y_m_s2"], latest["imu_accel_z_m_s2"] = x, y, z
        if readings.gnss is not None:
            n, e, d = readings.gnss.position_ned_m.tolist()
            vn, ve, vd = readings.gnss.velocity_ned_m_s.tolist()
            latest["gnss_north_m"], latest["gnss_east_m"], latest["gnss_down_m"] = n, e, d
            latest["gnss_vel_north_m_s"], latest["gnss_vel_east_m_s"], latest["gnss_vel_down_m_s"] = (
                vn,
                ve,
                vd,
            )
            latest["gnss_valid_at_s"] = readings.gnss.valid_at_s
        if readings.barometer is not None:
            latest["baro_pressure_pa"] = readings.barometer.pressure_pa
        if readings.magnetometer is not None:
            mx, my, mz = readings.magnetometer.field_body_ut.tolist()
            latest["mag_x_ut"], latest["mag_y_ut"], latest["mag_z_ut"] = mx, my, mz
        return dict(latest)

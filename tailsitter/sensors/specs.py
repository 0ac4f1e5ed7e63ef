"""Sensor parameters, read from the ``[sensors]`` tables of a vehicle file (where each number
cites its datasheet). Units in every name; densities are one-sided, per root hertz.

Every rate must divide the control rate (the sensors are sampled at control ticks), the
IMU's must equal it (its truth is the mean acceleration over a control period: the
delta-velocity a faster IMU integrates between two ticks) and the GNSS latency must be a
whole number of control periods: :meth:`SensorSuiteSpec.check_rates`.
"""

from __future__ import annotations

import dataclasses

from tailsitter import schema
from tailsitter.errors import FieldError


@dataclasses.dataclass(frozen=True)
class ImuSpec:
    """Gyroscope and accelerometer: white noise (density), bias random walk (density of its
    rate), a constant bias per run drawn from N(0, sigma^2), range saturation, sample rate."""

    rate_hz: float = schema.spec(gt=0.0)
    gyro_noise_density_rad_s_rt_hz: float = schema.spec(ge=0.0)
    gyro_bias_random_walk_rad_s2_rt_hz: float = schema.spec(ge=0.0)
    gyro_bias_sigma_rad_s: float = schema.spec(ge=0.0)
    gyro_range_rad_s: float = schema.spec(gt=0.0)
    accel_noise_density_m_s2_rt_hz: float = schema.spec(ge=0.0)
    accel_bias_random_walk_m_s3_rt_hz: float = schema.spec(ge=0.0)
    accel_bias_sigma_m_s2: float = schema.spec(ge=0.0)
    accel_range_m_s2: float = schema.spec(gt=0.0)


@dataclasses.dataclass(frozen=True)
class GnssSpec:
    """Position error: a first-order Gauss-Markov process per axis (sigma, correlation time)
    plus white noise; velocity: white noise; fixes every 1/rate_hz, ``latency_s`` old."""

    rate_hz: float = schema.spec(gt=0.0, le=50.0)
    latency_s: float = schema.spec(ge=0.0, le=1.0)
    horizontal_sigma_m: float = schema.spec(ge=0.0)
    vertical_sigma_m: float = schema.spec(ge=0.0)
    correlation_time_s: float = schema.spec(gt=0.0)
    position_white_sigma_m: float = schema.spec(ge=0.0)
    velocity_sigma_m_s: float = schema.spec(ge=0.0)


@dataclasses.dataclass(frozen=True)
class BarometerSpec:
    """Static pressure (ISA from ``sea_level_pressure_pa`` at the run's origin): white noise
    plus a drift, a random walk of the pressure offset."""

    rate_hz: float = schema.spec(gt=0.0)
    noise_sigma_pa: float = schema.spec(ge=0.0)
    drift_random_walk_pa_rt_s: float = schema.spec(ge=0.0)
    origin_pressure_pa: float = schema.spec(101325.0, gt=0.0)


@dataclasses.dataclass(frozen=True)
class MagnetometerSpec:
    """The Earth's field (NED, uT, at the flying site) in body axes, plus a constant
    (hard-iron) bias per run drawn from N(0, sigma^2) and white noise."""

    rate_hz: float = schema.spec(gt=0.0)
    field_ned_ut: tuple[float, float, float] = schema.spec(ge=-100.0, le=100.0)
    noise_sigma_ut: float = schema.spec(ge=0.0)
    bias_sigma_ut: float = schema.spec(ge=0.0)


@dataclasses.dataclass(frozen=True)
class SensorSuiteSpec:
    imu: ImuSpec
    gnss: GnssSpec
    barometer: BarometerSpec
    magnetometer: MagnetometerSpec

    def check_rates(self, control_rate_hz: float) -> None:
        """Raise :class:`FieldError` (key relative to ``sensors``) unless every rate divides
        the control rate and the latency is a whole number of control periods."""
        if abs(self.imu.rate_hz - control_rate_hz) > 1e-9 * control_rate_hz:
            # The accelerometer's truth is the mean acceleration over a control period.
            raise FieldError("imu.rate_hz", f"must equal the control rate {control_rate_hz:g} Hz")
        for name in ("gnss", "barometer", "magnetometer"):
            rate = getattr(self, name).rate_hz
            ratio = control_rate_hz / rate
            if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
                raise FieldError(f"{name}.rate_hz", f"must divide the control rate {control_rate_hz:g} Hz")
        ticks = self.gnss.latency_s * control_rate_hz
        if abs(ticks - round(ticks)) > 1e-6:
            raise FieldError(
                "gnss.latency_s", f"must be a whole number of control periods (1/{control_rate_hz:g} s)"
            )

"""The inertial measurement unit: three-axis gyroscope and accelerometer.

Per axis, ``reading = clip(true + b_const + b_walk + w, +-range)``: ``b_const`` a constant bias
drawn once per run from N(0, sigma^2); ``b_walk`` a random walk,
``b_{k+1} = b_k + K sqrt(dt) n_k``; ``w`` white noise of standard deviation
``N sqrt(rate)`` (a one-sided density N sampled at the rate, band-limited to the Nyquist
frequency: the IEEE Std 952-1997 angle/velocity random walk and the Kalibr "IMU noise model"
convention, sigma_d = sigma / sqrt(dt)). N and K are the spec's densities, dt = 1/rate.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from tailsitter.sensors.readings import ImuReading, TruthSample, Vector
from tailsitter.sensors.specs import ImuSpec


def ticks_per_sample(control_rate_hz: float, rate_hz: float) -> int:
    """Control ticks between two samples of a sensor at ``rate_hz``; it must divide the
    control rate (as :meth:`SensorSuiteSpec.check_rates` checks), else ``ValueError``."""
    ratio = control_rate_hz / rate_hz
    every = round(ratio)
    if every < 1 or abs(ratio - every) > 1e-9 * ratio:
        raise ValueError(
            f"the sensor rate {rate_hz:g} Hz must divide the control rate {control_rate_hz:g} Hz"
        )
    return every


class Imu:
    """A seeded IMU sampled at control ticks: due every ``control_rate / rate`` ticks.

    ``rng`` is this sensor's own stream (``seeding.stream(seed, "sensors.imu")``); its state at
    construction is kept, so :meth:`reset` gives a run bit-identical to a fresh one. Every
    sample draws the same 12 normals whatever the parameters, so setting a noise term to zero
    leaves the others' numbers unchanged.
    """

    def __init__(self, spec: ImuSpec, control_rate_hz: float, rng: np.random.Generator) -> None:
        self.spec = spec
        self._every = ticks_per_sample(control_rate_hz, spec.rate_hz)
        self._rng = rng
        self._initial_state: Mapping[str, Any] = rng.bit_generator.state
        dt = 1.0 / spec.rate_hz
        self._gyro_white = spec.gyro_noise_density_rad_s_rt_hz * math.sqrt(spec.rate_hz)
        self._accel_white = spec.accel_noise_density_m_s2_rt_hz * math.sqrt(spec.rate_hz)
        self._gyro_step = spec.gyro_bias_random_walk_rad_s2_rt_hz * math.sqrt(dt)
        self._accel_step = spec.accel_bias_random_walk_m_s3_rt_hz * math.sqrt(dt)
        self._gyro_const = np.zeros(3)
        self._accel_const = np.zeros(3)
        self._gyro_walk = np.zeros(3)
        self._accel_walk = np.zeros(3)
        self.reset()

    def reset(self) -> None:
        """Back to the state at construction: the same constant biases, the walks at zero."""
        self._rng.bit_generator.state = self._initial_state
        const = self._rng.standard_normal(6)
        self._gyro_const = self.spec.gyro_bias_sigma_rad_s * const[:3]
        self._accel_const = self.spec.accel_bias_sigma_m_s2 * const[3:]
        self._gyro_walk = np.zeros(3)
        self._accel_walk = np.zeros(3)

    @property
    def white_sigma_gyro_rad_s(self) -> float:
        """Standard deviation of one sample's white gyro noise, density * sqrt(rate), rad/s."""
        return self._gyro_white

    @property
    def white_sigma_accel_m_s2(self) -> float:
        """Standard deviation of one sample's white accelerometer noise, m/s^2."""
        return self._accel_white

    @property
    def gyro_bias_rad_s(self) -> Vector:
        """The gyro bias in the latest reading (constant + random walk), body FRD, rad/s."""
        return self._gyro_const + self._gyro_walk

    @property
    def accel_bias_m_s2(self) -> Vector:
        """The accelerometer bias in the latest reading (constant + random walk), FRD, m/s^2."""
        return self._accel_const + self._accel_walk

    def sample(self, truth: TruthSample, tick: int) -> ImuReading | None:
        """The reading at control tick ``tick``, or None when no sample is due."""
        if tick % self._every:
            return None
        z = self._rng.standard_normal(12)
        # The walk steps first, so the bias properties are the ones in this reading.
        self._gyro_walk += self._gyro_step * z[6:9]
        self._accel_walk += self._accel_step * z[9:12]
        gyro = truth.body_rates_rad_s + self._gyro_const + self._gyro_walk + self._gyro_white * z[0:3]
        accel = (
            truth.specific_force_body_m_s2 + self._accel_const + self._accel_walk + self._accel_white * z[3:6]
        )
        g_max = self.spec.gyro_range_rad_s
        a_max = self.spec.accel_range_m_s2
        return ImuReading(
            time_s=truth.time_s,
            gyro_rad_s=np.clip(gyro, -g_max, g_max, out=gyro),
            accel_m_s2=np.clip(accel, -a_max, a_max, out=accel),
        )

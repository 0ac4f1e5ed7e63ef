"""The magnetometer: the Earth's field at the flying site in body axes, ``A(q) B_ned``, plus a
constant hard-iron bias drawn once per run from N(0, sigma^2) and white noise, microtesla."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from tailsitter.quaternion import attitude_matrix
from tailsitter.sensors.imu import ticks_per_sample
from tailsitter.sensors.readings import MagnetometerReading, TruthSample, Vector
from tailsitter.sensors.specs import MagnetometerSpec


class Magnetometer:
    """A seeded magnetometer sampled at control ticks (every ``control_rate / rate``);
    :meth:`reset` restores the state at construction (the same bias)."""

    def __init__(self, spec: MagnetometerSpec, control_rate_hz: float, rng: np.random.Generator) -> None:
        self.spec = spec
        self._every = ticks_per_sample(control_rate_hz, spec.rate_hz)
        self._rng = rng
        self._initial_state: Mapping[str, Any] = rng.bit_generator.state
        self._field_ned = np.array(spec.field_ned_ut, dtype=float)
        self._bias = np.zeros(3)
        self.reset()

    def reset(self) -> None:
        self._rng.bit_generator.state = self._initial_state
        self._bias = self.spec.bias_sigma_ut * self._rng.standard_normal(3)

    @property
    def bias_ut(self) -> Vector:
        """The constant hard-iron bias of this run, body FRD, uT."""
        return self._bias.copy()

    def sample(self, truth: TruthSample, tick: int) -> MagnetometerReading | None:
        """The reading at control tick ``tick``, or None when no sample is due."""
        if tick % self._every:
            return None
        noise = self.spec.noise_sigma_ut * self._rng.standard_normal(3)
        field = attitude_matrix(truth.attitude) @ self._field_ned
        return MagnetometerReading(time_s=truth.time_s, field_body_ut=field + self._bias + noise)

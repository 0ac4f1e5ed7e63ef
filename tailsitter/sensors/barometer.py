"""The barometer: static pressure from the ISA troposphere, white noise and a drifting offset.

``p = p0 (1 - 2.25577e-5 h)^5.25588`` with h the height above the run's origin in metres
(h = -down) and p0 the pressure there: the ICAO Standard Atmosphere (ICAO Doc 7488/3, 1993;
L/T0 = 0.0065 / 288.15 per m, g0 M / (R L) = 5.25588). The offset is a random walk,
``d_{k+1} = d_k + D sqrt(dt) n_k`` (D the spec's Pa per root second).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from tailsitter.sensors.imu import ticks_per_sample
from tailsitter.sensors.readings import BarometerReading, TruthSample
from tailsitter.sensors.specs import BarometerSpec

ISA_LAPSE_PER_M = 2.25577e-5  # L / T0 = 0.0065 K/m / 288.15 K, 1/m (ICAO Doc 7488)
ISA_EXPONENT = 5.25588  # g0 M / (R* L), dimensionless (ICAO Doc 7488)


def isa_pressure_pa(height_m: float, origin_pressure_pa: float) -> float:
    """ISA troposphere pressure ``height_m`` above a point at ``origin_pressure_pa``, Pa."""
    return origin_pressure_pa * float(max(1.0 - ISA_LAPSE_PER_M * height_m, 0.0) ** ISA_EXPONENT)


def pressure_altitude_m(pressure_pa: float, origin_pressure_pa: float) -> float:
    """The inverse of :func:`isa_pressure_pa`: height above the origin from pressure, m (a
    pressure at or below zero, which no barometer reads, maps to the model's top, 1/K)."""
    ratio = max(pressure_pa / origin_pressure_pa, 0.0)
    return (1.0 - float(ratio ** (1.0 / ISA_EXPONENT))) / ISA_LAPSE_PER_M


class Barometer:
    """A seeded barometer sampled at control ticks (every ``control_rate / rate``);
    :meth:`reset` restores the state at construction (drift back at zero)."""

    def __init__(self, spec: BarometerSpec, control_rate_hz: float, rng: np.random.Generator) -> None:
        self.spec = spec
        self._every = ticks_per_sample(control_rate_hz, spec.rate_hz)
        self._rng = rng
        self._initial_state: Mapping[str, Any] = rng.bit_generator.state
        self._step = spec.drift_random_walk_pa_rt_s * math.sqrt(1.0 / spec.rate_hz)
        self._drift = 0.0
        self.reset()

    def reset(self) -> None:
        self._rng.bit_generator.state = self._initial_state
        self._drift = 0.0

    @property
    def drift_pa(self) -> float:
        """The offset in the latest reading, Pa."""
        return self._drift

    def sample(self, truth: TruthSample, tick: int) -> BarometerReading | None:
        """The reading at control tick ``tick``, or None when no sample is due."""
        if tick % self._every:
            return None
        walk, white = self._rng.standard_normal(2).tolist()
        self._drift += self._step * walk
        height = -float(truth.position_ned_m[2])
        pressure = isa_pressure_pa(height, self.spec.origin_pressure_pa)
        return BarometerReading(
            time_s=truth.time_s, pressure_pa=pressure + self._drift + self.spec.noise_sigma_pa * white
        )

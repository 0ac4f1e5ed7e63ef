"""The GNSS receiver: position and velocity fixes in the run's local NED frame, with latency.

Position error per axis: a first-order Gauss-Markov process (sigma: horizontal for N and E,
vertical for D; correlation time tau) sampled exactly at the fix interval dt,
``x' = e x + sigma sqrt(1 - e^2) n`` with ``e = exp(-dt/tau)`` (Gelb, Applied Optimal
Estimation, 1974, Table 3.8-1; Brown & Hwang, 4th ed., Sec. 2.9), started in its stationary
distribution N(0, sigma^2), plus white noise. Velocity error: white noise. A fix that arrives
at ``time_s`` describes the truth ``latency_s`` earlier.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from tailsitter.sensors.imu import ticks_per_sample
from tailsitter.sensors.readings import GnssReading, TruthSample, Vector
from tailsitter.sensors.specs import GnssSpec


class Gnss:
    """A seeded receiver sampled at control ticks; ``sample`` must be called at every tick
    (it keeps the last ``latency`` ticks of truth), and returns a fix every
    ``control_rate / rate`` ticks. :meth:`reset` restores the state drawn at construction."""

    def __init__(self, spec: GnssSpec, control_rate_hz: float, rng: np.random.Generator) -> None:
        self.spec = spec
        self._every = ticks_per_sample(control_rate_hz, spec.rate_hz)
        latency = spec.latency_s * control_rate_hz
        self.latency_ticks = round(latency)
        if abs(latency - self.latency_ticks) > 1e-6:
            raise ValueError(f"the latency {spec.latency_s:g} s is not a whole number of control periods")
        self._rng = rng
        self._initial_state: Mapping[str, Any] = rng.bit_generator.state
        dt = 1.0 / spec.rate_hz
        self._decay = math.exp(-dt / spec.correlation_time_s)
        self._sigma = np.array([spec.horizontal_sigma_m, spec.horizontal_sigma_m, spec.vertical_sigma_m])
        # sigma sqrt(1 - e^2), with expm1 for a short step against tau.
        self._drive = self._sigma * math.sqrt(-math.expm1(-2.0 * dt / spec.correlation_time_s))
        self._history: collections.deque[TruthSample] = collections.deque(maxlen=self.latency_ticks + 1)
        self._error = np.zeros(3)
        self.reset()

    def reset(self) -> None:
        """Back to the state at construction: the same initial error, an empty history."""
        self._rng.bit_generator.state = self._initial_state
        self._error = self._sigma * self._rng.standard_normal(3)
        self._history.clear()

    @property
    def correlated_error_m(self) -> Vector:
        """The Gauss-Markov part of the latest fix's position error, NED, m."""
        return self._error.copy()

    def sample(self, truth: TruthSample, tick: int) -> GnssReading | None:
        """The fix arriving at control tick ``tick``, or None when none is due."""
        self._history.append(truth)
        if tick % self._every:
            return None
        # The oldest sample: L ticks ago once the history is full, else the first one.
        valid = self._history[0]
        z = self._rng.standard_normal(9)
        self._error *= self._decay
        self._error += self._drive * z[0:3]
        spec = self.spec
        return GnssReading(
            time_s=truth.time_s,
            valid_at_s=valid.time_s,
            position_ned_m=valid.position_ned_m + self._error + spec.position_white_sigma_m * z[3:6],
            velocity_ned_m_s=valid.velocity_ned_m_s + spec.velocity_sigma_m_s * z[6:9],
        )

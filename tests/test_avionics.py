"""The avionics between plant and controller (tailsitter.avionics): what the sensors are
given, which state the controller sees, what is recorded, determinism."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pytest

from tailsitter import quaternion as quat
from tailsitter.avionics import Avionics
from tailsitter.params import VehicleParams
from tailsitter.state import Command, VehicleState

G = 9.81


class Recorder:
    """A policy that remembers the states it was given."""

    rate_hz = 100.0

    def __init__(self) -> None:
        self.seen: list[VehicleState] = []

    def reset(self) -> None:
        self.seen = []

    def act(self, time_s: float, state: VehicleState) -> Command:
        self.seen.append(state)
        return Command(0.5)

    def telemetry(self) -> Mapping[str, float]:
        return {"inner_x": 1.0}


def _state(t: float, north: float = 0.0, v_north: float = 0.0) -> VehicleState:
    return VehicleState(
        t, np.array([north, 0.0, -10.0]), np.array([v_north, 0.0, 0.0]), quat.vertical(0.0), np.zeros(3),
        0.01, -0.02, 0.03, 3.0, 700.0, np.array([1.0, 2.0, 0.0]),
    )  # fmt: skip


def _avionics(pogo: VehicleParams, source: str = "truth", seed: int = 3) -> tuple[Avionics, Recorder]:
    inner = Recorder()
    assert pogo.sensors is not None
    avionics = Avionics(
        inner,
        pogo.sensors,
        seed=seed,
        gravity_m_s2=G,
        state_source=source,  # type: ignore[arg-type]
    )
    return avionics, inner


def test_the_accelerometer_truth_is_the_mean_acceleration_less_gravity(pogo: VehicleParams) -> None:
    """Standing nose-up, belly north (body x up, y east, z north): at rest an accelerometer
    reads +g along x; accelerating north at 2 m/s^2 (0.02 m/s over a 10 ms tick) it reads
    (g, 0, 2). The first tick of a run is taken at rest."""
    avionics, _ = _avionics(pogo)
    first = avionics.truth(_state(0.0))
    assert first.specific_force_body_m_s2 == pytest.approx([G, 0.0, 0.0], abs=1e-12)
    avionics.act(0.0, _state(0.0))
    moving = avionics.truth(_state(0.01, v_north=0.02))
    assert moving.specific_force_body_m_s2 == pytest.approx([G, 0.0, 2.0], abs=1e-9)


def test_the_controller_sees_truth_or_the_estimate(pogo: VehicleParams) -> None:
    """truth: the very state. estimate: the estimator's motion, the plant's actuator states,
    and the told mean wind at the estimated height (never the true air)."""
    avionics, inner = _avionics(pogo, "truth")
    state = _state(0.0)
    avionics.act(0.0, state)
    assert inner.seen[-1] is state
    avionics, inner = _avionics(pogo, "estimate")
    avionics.act(0.0, state)
    seen = inner.seen[-1]
    estimator = avionics.estimator
    assert estimator is not None
    assert seen.position_ned_m.tolist() == estimator.position_ned_m.tolist()
    assert seen.attitude.tolist() == estimator.attitude.tolist()
    assert seen.body_rates_rad_s.tolist() == estimator.body_rates_rad_s.tolist()
    assert (seen.elevon_left_rad, seen.elevon_right_rad, seen.rudder_rad) == (0.01, -0.02, 0.03)
    assert (seen.thrust_n, seen.propeller_speed_rad_s) == (3.0, 700.0)
    assert seen.wind_ned_m_s.tolist() == [1.0, 2.0, 0.0]


def test_telemetry_holds_readings_estimate_and_errors_with_fixed_names(pogo: VehicleParams) -> None:
    avionics, _ = _avionics(pogo, "estimate")
    names = None
    for k in range(30):
        avionics.act(k * 0.01, _state(k * 0.01))
        telemetry = dict(avionics.telemetry())
        if names is None:
            names = tuple(telemetry)
        assert tuple(telemetry) == names
    assert names is not None
    for name in ("inner_x", "imu_gyro_p_rad_s", "gnss_north_m", "baro_pressure_pa", "mag_x_ut"):
        assert name in names
    for name in ("est_north_m", "est_error_north_m", "est_error_attitude_deg"):
        assert name in names
    assert np.isfinite(telemetry["est_error_attitude_deg"])


def test_same_seed_same_estimate_and_reset_replays(pogo: VehicleParams) -> None:
    def run(avionics: Avionics) -> list[list[float]]:
        out = []
        for k in range(60):
            avionics.act(k * 0.01, _state(k * 0.01, north=0.01 * k, v_north=1.0))
            out.append(list(avionics.telemetry().values()))
        return out

    a, _ = _avionics(pogo, "estimate", seed=5)
    b, _ = _avionics(pogo, "estimate", seed=5)
    c, _ = _avionics(pogo, "estimate", seed=6)
    first = run(a)
    np.testing.assert_array_equal(first, run(b))
    a.reset()
    np.testing.assert_array_equal(first, run(a))
    assert not np.array_equal(np.array(first), np.array(run(c)), equal_nan=True)

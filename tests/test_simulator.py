"""The plant in MuJoCo: gravity, trim, the applied wrench, actuators, contacts, determinism."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from tailsitter import VehicleParams
from tailsitter import quaternion as quat
from tailsitter.aero.hover import (
    HoverCoefficients,
    aileron_elevator_from_elevons,
    hover_wrench,
    propeller_torque,
)
from tailsitter.plant.mjcb import ControlCallback, installed
from tailsitter.plant.model import build_model
from tailsitter.plant.simulator import DivergenceError, Simulator
from tailsitter.state import Command, InitialState

DT = 0.001


def _airborne(throttle: float = 0.0, surfaces: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> InitialState:
    return InitialState(
        position_ned_m=(0.0, 0.0, -20.0), on_ground=False, throttle=throttle, surfaces_rad=surfaces
    )


def _trim(p: VehicleParams) -> tuple[float, float]:
    """(throttle, delta_a) for thrust = weight and zero rolling moment, from Eqs. 1-7 by hand."""
    throttle = math.sqrt(p.weight_n / p.max_thrust_n)
    omega = throttle * p.propeller.max_speed_rad_s
    mp = propeller_torque(
        p.propeller.torque_coefficient,
        p.environment.air_density_kg_m3,
        omega,
        p.propeller.diameter_m,
    )
    _, moment_per_rad = hover_wrench(p, omega, 1.0, 0.0, 0.0)
    _, no_aileron = hover_wrench(p, omega, 0.0, 0.0, 0.0)
    delta_a = mp / (moment_per_rad[0] - no_aileron[0])  # Ma(delta_a) = +Mp, linear in delta_a
    return throttle, delta_a


def test_free_fall_with_the_motor_off(pogo: VehicleParams) -> None:
    sim = Simulator(pogo, initial=_airborne())
    n = 1000
    state = sim.step(Command(throttle=0.0), n)
    fallen = state.position_ned_m[2] - (-20.0)
    g = pogo.environment.gravity_m_s2
    # Semi-implicit Euler (v += g dt, then x += v dt) gives exactly g dt^2 n (n + 1) / 2 ...
    assert fallen == pytest.approx(g * DT**2 * n * (n + 1) / 2, rel=1e-9)
    # ... which is g t^2 / 2 to first order in dt: the difference is g t dt / 2.
    t = n * DT
    assert abs(fallen - g * t**2 / 2) <= g * t * DT / 2 * (1 + 1e-9)
    assert state.velocity_ned_m_s == pytest.approx([0.0, 0.0, g * t], rel=1e-9)
    assert state.attitude == pytest.approx(quat.vertical(0.0), abs=1e-12)  # no torque, no rotation


def test_trimmed_hover_stays_put(pogo: VehicleParams) -> None:
    """Thrust = weight, ailerons trimmed against the propeller torque, held for 5 s.

    Gravity and thrust cancel exactly and the surface loads have no net force at pure
    aileron, so the centre of mass may only move by round-off: 1e-9 m (the body origin moves
    by ~1e-8 m as the surfaces settle, momentum being conserved). The one imbalance is the
    servos' sag under the surfaces' own weight (the PID holds about 7e-5 rad short of the
    setpoint, 0.15 % of the trim deflection), which leaves a rolling moment about the
    vertical thrust axis; it spins the aircraft slowly about that axis without tilting it.
    """
    throttle, delta_a = _trim(pogo)
    surfaces = (-delta_a, delta_a, 0.0)
    sim = Simulator(pogo, initial=_airborne(throttle, surfaces))
    body = sim.handles.airframe_body
    start = sim.data.subtree_com[body].copy()
    state = sim.step(Command(throttle, *surfaces), 5000)
    mujoco.mj_forward(sim.model, sim.data)
    assert sim.data.subtree_com[body] == pytest.approx(start, abs=1e-9)
    assert state.velocity_ned_m_s == pytest.approx([0.0, 0.0, 0.0], abs=1e-8)
    nose = quat.body_to_ned(state.attitude)[:, 0]
    assert nose == pytest.approx([0.0, 0.0, -1.0], abs=1e-9)  # still pointing straight up
    ixx = pogo.mass.inertia_kg_m2[0]
    mp = abs(hover_wrench(pogo, throttle * pogo.propeller.max_speed_rad_s, 0, 0, 0)[1][0])
    bound = 0.002 * mp / ixx * 5.0  # 0.2 % of the propeller torque for 5 s
    assert abs(state.body_rates_rad_s[0]) < bound
    assert state.body_rates_rad_s[1:] == pytest.approx([0.0, 0.0], abs=1e-9)


CASES = [
    (0.6, (0.0, 0.0, 0.0)),
    (0.8, (0.1, 0.1, 0.0)),  # elevator
    (0.8, (-0.1, 0.1, 0.0)),  # aileron
    (0.8, (0.0, 0.0, 0.2)),  # rudder
    (0.9, (0.05, -0.12, -0.3)),  # all at once
]


@pytest.mark.parametrize(("throttle", "surfaces"), CASES)
def test_mujoco_applies_the_hover_wrench(
    pogo: VehicleParams, throttle: float, surfaces: tuple[float, float, float]
) -> None:
    """The generalised force MuJoCo applies on the free joint (mj_inverse of its own forward
    accelerations) is hover_wrench of the motor state and the servo angles it reads."""
    sim = Simulator(pogo, initial=_airborne(throttle, surfaces))
    # A tilted, yawed attitude so that the body-to-world rotation is exercised.
    attitude = quat.compose(quat.from_axis_angle((1, 2, 3), 0.7), quat.vertical(0.4))
    sim.data.qpos[3:7] = quat.to_mujoco(attitude)
    m, d = sim.model, sim.data
    assert sim._callback is not None
    with installed(sim._callback):
        mujoco.mj_forward(m, d)
    mujoco.mj_inverse(m, d)
    state = sim.state()
    world_force, body_torque = d.qfrc_inverse[0:3], d.qfrc_inverse[3:6]
    rot = d.xmat[sim.handles.airframe_body].reshape(3, 3)
    delta_a, delta_e = aileron_elevator_from_elevons(state.elevon_left_rad, state.elevon_right_rad)
    force, moment = hover_wrench(pogo, state.propeller_speed_rad_s, delta_a, delta_e, state.rudder_rad)
    assert rot.T @ world_force == pytest.approx(force, rel=1e-9, abs=1e-12)
    assert body_torque == pytest.approx(moment, rel=1e-9, abs=1e-12)


def test_same_inputs_give_bit_identical_trajectories(pogo: VehicleParams) -> None:
    def run(sim: Simulator) -> np.ndarray:
        rows = []
        for k in range(300):
            cmd = Command(0.8 + 0.1 * math.sin(k / 7), 0.1 * math.sin(k / 5), -0.1 * math.cos(k / 3), 0.05)
            sim.step(cmd, 5)
            rows.append(np.concatenate([sim.data.qpos, sim.data.qvel, sim.data.act]))
        return np.array(rows)

    first = Simulator(pogo, initial=_airborne(0.7))
    a = run(first)
    b = run(Simulator(pogo, initial=_airborne(0.7)))
    first.reset(_airborne(0.7))
    c = run(first)
    assert np.array_equal(a, b)
    assert np.array_equal(a, c)


class _Sentinel:
    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.calls += 1


class _Exploding:
    previous: ControlCallback | None = None

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        raise RuntimeError("boom")


def test_callback_is_restored_after_an_exception(pogo: VehicleParams) -> None:
    sentinel = _Sentinel()
    model, _ = build_model(pogo)
    data = mujoco.MjData(model)
    mujoco.set_mjcb_control(sentinel)
    try:
        with pytest.raises(RuntimeError, match="boom"), installed(_Exploding()):
            mujoco.mj_step(model, data)
        assert mujoco.get_mjcb_control() is sentinel
        # And after a normal simulator step.
        Simulator(pogo, initial=_airborne(0.7)).step(Command(0.7), 3)
        assert mujoco.get_mjcb_control() is sentinel
    finally:
        mujoco.set_mjcb_control(None)


def test_callback_acts_only_on_its_own_model(pogo: VehicleParams) -> None:
    """While installed, another model's steps go to the callback it replaced."""
    sentinel = _Sentinel()
    other = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>"
    )
    other_data = mujoco.MjData(other)
    sim = Simulator(pogo, initial=_airborne(0.7))
    assert sim._callback is not None
    mujoco.set_mjcb_control(sentinel)
    try:
        with installed(sim._callback):
            mujoco.mj_step(other, other_data, 4)
            assert sentinel.calls == 4
            before = sim.data.xfrc_applied.copy()
            mujoco.mj_step(sim.model, sim.data, 2)
            assert sentinel.calls == 4  # our model: our callback only
            assert not np.array_equal(before, sim.data.xfrc_applied)
        assert mujoco.get_mjcb_control() is sentinel
    finally:
        mujoco.set_mjcb_control(None)


def test_motor_lag_is_first_order(pogo: VehicleParams) -> None:
    """filterexact: thrust fraction = c (1 - exp(-t / tau)) exactly at the step boundaries."""
    sim = Simulator(pogo, initial=_airborne(0.0))
    tau = pogo.propeller.motor_time_constant_s
    for k in range(1, 6):
        state = sim.step(Command(0.9), 20)
        expected = 0.81 * (1 - math.exp(-k * 20 * DT / tau))
        assert state.thrust_n / pogo.max_thrust_n == pytest.approx(expected, rel=1e-12)
    # The propeller speed the aerodynamics uses is consistent with Eq. 1.
    rho, d = pogo.environment.air_density_kg_m3, pogo.propeller.diameter_m
    n = state.propeller_speed_rad_s / (2 * math.pi)
    assert state.thrust_n == pytest.approx(pogo.propeller.thrust_coefficient * rho * n**2 * d**4, rel=1e-12)


def _servo_response(pogo: VehicleParams, step_rad: float, seconds: float) -> np.ndarray:
    """Right elevon angle after a commanded step, per physics step, gravity off (no hinge load)."""
    sim = Simulator(pogo, initial=_airborne(0.0))
    sim.model.opt.gravity[:] = 0.0
    angles = [sim.step(Command(0.0, 0.0, step_rad, 0.0)).elevon_right_rad for _ in range(int(seconds / DT))]
    return np.array(angles)


def test_servo_small_step_has_the_servo_time_constant(pogo: VehicleParams) -> None:
    """For any linear lag with unit gain, the area between the step and the response is its
    mean delay; the PD loop has kv / kp = tau. Tolerance: one step of time discretisation."""
    y = _servo_response(pogo, 0.02, 0.5)  # small enough never to reach the rate limit
    assert y[-1] == pytest.approx(0.02, rel=1e-6)
    mean_delay = float(np.sum(1.0 - y / 0.02) * DT)
    assert mean_delay == pytest.approx(pogo.servo.time_constant_s, abs=DT)


def test_servo_large_step_is_rate_limited(pogo: VehicleParams) -> None:
    """A 0.4 rad step: the setpoint ramps at the rate limit r for 0.4 / r s; through the lag
    the surface's speed approaches r as r (1 - exp(-t / tau)) and never exceeds it."""
    y = _servo_response(pogo, 0.4, 0.5)
    rate = np.diff(y) / DT
    r, tau = pogo.servo.rate_limit_rad_s, pogo.servo.time_constant_s
    assert rate.max() <= r
    assert rate.max() == pytest.approx(r * (1 - math.exp(-0.4 / r / tau)), rel=0.05)
    limited = _servo_response(pogo, 10.0, 0.5)  # beyond the throw: clamped to the limit
    assert limited[-1] == pytest.approx(pogo.elevons.deflection_limit_rad, rel=1e-3)


def test_stands_on_its_feet_and_takes_off(pogo: VehicleParams) -> None:
    sim = Simulator(pogo, initial=InitialState(throttle=0.0))  # on the ground, motor stopped
    start = sim.state()
    resting = sim.step(Command(0.0), 2000)
    # The contacts settle by less than a millimetre and the aircraft stays upright and still.
    assert resting.position_ned_m == pytest.approx(start.position_ned_m, abs=1e-3)
    assert quat.body_to_ned(resting.attitude)[:, 0] == pytest.approx([0, 0, -1], abs=1e-4)
    assert np.linalg.norm(resting.velocity_ned_m_s) < 1e-4
    normal = 0.0
    for i in range(sim.data.ncon):
        wrench = np.zeros(6)
        mujoco.mj_contactForce(sim.model, sim.data, i, wrench)
        normal += wrench[0]
    assert normal == pytest.approx(pogo.weight_n, rel=1e-3)
    # Thrust of 1.3 x weight from a spinning start: up at 0.3 g, s = 0.3 g t^2 / 2.
    throttle = math.sqrt(1.3 * pogo.weight_n / pogo.max_thrust_n)
    sim.reset(InitialState(throttle=throttle))
    climbed = sim.step(Command(throttle), 1000).altitude_m - start.altitude_m
    assert climbed == pytest.approx(0.3 * pogo.environment.gravity_m_s2 / 2, rel=0.02)


def test_lands_upright_and_comes_to_rest(pogo: VehicleParams) -> None:
    sim = Simulator(pogo)
    ground = sim.state().altitude_m
    sim.reset(InitialState(position_ned_m=(0.0, 0.0, -(ground + 0.2)), on_ground=False))
    state = sim.step(Command(0.0), 3000)
    assert state.altitude_m == pytest.approx(ground, abs=1e-3)
    assert np.linalg.norm(state.velocity_ned_m_s) < 1e-3
    assert quat.body_to_ned(state.attitude)[:, 0] == pytest.approx([0, 0, -1], abs=1e-3)


def test_non_finite_command_is_refused(pogo: VehicleParams) -> None:
    sim = Simulator(pogo, initial=_airborne(0.5))
    with pytest.raises(DivergenceError, match="non-finite command"):
        sim.step(Command(float("nan")), 1)


def test_hover_coefficients_used_by_the_callback_are_the_papers(pogo: VehicleParams) -> None:
    # Tie the callback's per-unit coefficients to Eq. 13 at Vs = 1 m/s, 1 rad, by hand.
    k = HoverCoefficients.from_vehicle(pogo)
    force, _ = hover_wrench(pogo, 700.0, 0.0, 1.0, 0.0)
    thrust = force[0]
    assert -force[2] == pytest.approx(2 * k.elevon_force * k.vs2_per_thrust * thrust, rel=1e-12)


def test_steady_wind_is_relative_motion_in_the_full_model(pogo: VehicleParams) -> None:
    """Hovering in air moving north at 3 m/s loads the airframe like drifting 3 m/s south in
    still air."""
    throttle = math.sqrt(pogo.weight_n / pogo.max_thrust_n)
    windy = Simulator(pogo, aero="full", initial=_airborne(throttle), wind_ned_m_s=(3.0, 0.0, 0.0))
    drifting = Simulator(
        pogo,
        aero="full",
        initial=InitialState(
            position_ned_m=(0.0, 0.0, -20.0),
            velocity_ned_m_s=(-3.0, 0.0, 0.0),
            on_ground=False,
            throttle=throttle,
        ),
    )
    for sim in (windy, drifting):
        assert sim._callback is not None
        with installed(sim._callback):
            mujoco.mj_forward(sim.model, sim.data)
    assert windy.data.xfrc_applied == pytest.approx(drifting.data.xfrc_applied, rel=1e-12, abs=1e-12)
    assert np.abs(windy.data.xfrc_applied).max() > 0.1  # and the wind does push


@pytest.mark.parametrize("backend", ["python", "native"])
def test_simulators_in_threads_fly_as_they_do_alone(pogo: VehicleParams, backend: str) -> None:
    """mj_step releases the GIL: without one lock over the process-global callback, two
    simulators stepping in two threads installed and restored it out of order and some steps
    ran without aerodynamics (3 of 10 runs differed). Each threaded run equals its run alone."""
    import threading

    def fly(throttle: float) -> np.ndarray:
        sim = Simulator(pogo, initial=_airborne(throttle), backend=backend)  # type: ignore[arg-type]
        for _ in range(200):
            sim.step(Command(throttle, 0.1, -0.05, 0.02), 5)
        return np.concatenate([sim.data.qpos, sim.data.qvel])

    alone = [fly(0.7), fly(0.8)]
    for _ in range(3):
        results: list[np.ndarray] = [np.empty(0), np.empty(0)]

        def worker(out: list[np.ndarray], i: int, throttle: float) -> None:
            out[i] = fly(throttle)

        threads = [threading.Thread(target=worker, args=(results, i, t)) for i, t in enumerate((0.7, 0.8))]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        for got, expected in zip(results, alone, strict=True):
            assert np.array_equal(got, expected)

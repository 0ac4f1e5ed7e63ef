"""The compiled hover callback against its specification, the Python one: the same
``xfrc_applied`` bit for bit over thousands of random states, the same flight bit for bit,
the models it must leave alone left alone, and its numbers read from each model copy."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from tailsitter import VehicleParams
from tailsitter.aero.hover import HoverCoefficients
from tailsitter.params import with_overrides
from tailsitter.plant import native
from tailsitter.plant.callback import HoverAeroCallback
from tailsitter.plant.simulator import Simulator
from tailsitter.runner import run
from tailsitter.scenario import load_scenario
from tailsitter.state import InitialState

HOVERING = InitialState(position_ned_m=(0.0, 0.0, -5.0), throttle=0.75)  # 5 m up, on the thrust


def _both(sim: Simulator) -> tuple[HoverAeroCallback, object]:
    model, data = sim.model, sim.data
    python = HoverAeroCallback(model, data, sim.handles, HoverCoefficients.from_vehicle(sim.params))
    kernel = native.hover_kernel(native.struct_offsets(model, data))
    return python, kernel.ctypes


def _wrench(sim: Simulator, callback: object) -> np.ndarray:
    sim.data.xfrc_applied[:] = 0.0
    if isinstance(callback, HoverAeroCallback):
        callback(sim.model, sim.data)
    else:
        callback(sim.model._address, sim.data._address)  # type: ignore[operator]
    wrench: np.ndarray = sim.data.xfrc_applied.copy()
    return wrench


@pytest.mark.parametrize("mass_kg", [0.35, 0.5])
def test_the_kernel_gives_the_python_wrench_bit_for_bit(pogo: VehicleParams, mass_kg: float) -> None:
    """5000 random states (attitude, deflections past their limits, thrust from negative to
    above full): 0 ULP apart. Two vehicles: the numbers come from each model."""
    sim = Simulator(with_overrides(pogo, {"mass.mass_kg": mass_kg}, "--set"), backend="native")
    python, kernel = _both(sim)
    m, d = sim.model, sim.data
    rng = np.random.default_rng(2006)
    nonzero = 0
    for _ in range(5000):
        d.qpos[:] = rng.normal(size=m.nq)
        d.act[:] = rng.uniform(-0.2, 1.2, size=m.na)
        mujoco.mj_kinematics(m, d)
        expected, got = _wrench(sim, python), _wrench(sim, kernel)
        assert np.array_equal(expected.view(np.uint64), got.view(np.uint64))
        nonzero += bool(np.any(expected != 0.0))
    assert nonzero > 4000  # the surfaces loaded, not a comparison of zeros (thrust < 0: none)


def test_a_flight_is_bit_identical_on_either_backend() -> None:
    """Every logged signal of 10 s of the Fig. 4 flight, native against Python."""

    def flight(backend: str) -> dict[str, np.ndarray]:
        sets = ["simulation.duration_s=10", f"simulation.backend={backend}"]
        result = run(load_scenario("fig4_hover", sets), None)
        assert result.summary["backend"] == backend
        return result.columns

    a, b = flight("native"), flight("python")
    assert a.keys() == b.keys()
    for name in a:
        assert np.array_equal(a[name], b[name], equal_nan=True), name


def test_models_without_the_marker_are_left_alone(pogo: VehicleParams) -> None:
    """A model of the user's (no marker numeric) and one whose marker is wrong: untouched."""
    sim = Simulator(pogo, backend="native")
    _, kernel = _both(sim)
    other = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>"
    )
    data = mujoco.MjData(other)
    data.xfrc_applied[:] = 7.0
    kernel(other._address, data._address)  # type: ignore[operator]
    assert np.all(data.xfrc_applied == 7.0)
    sim.model.numeric_data[0] = 0.0  # the marker gone: not ours any more
    sim.data.act[:] = 1.0
    sim.data.qpos[7:10] = 0.2
    mujoco.mj_kinematics(sim.model, sim.data)
    assert not np.any(_wrench(sim, kernel))


def test_model_copies_carry_their_own_numbers(pogo: VehicleParams) -> None:
    """mujoco.batch steps copies of the model: a copy carries the vehicle's numbers."""
    sim = Simulator(pogo, backend="native")
    python, kernel = _both(sim)
    duplicate = copy.copy(sim.model)
    assert duplicate._address != sim.model._address
    assert np.array_equal(duplicate.numeric_data, sim.model.numeric_data)
    assert duplicate.numeric_data[0] == native.MAGIC
    data = mujoco.MjData(duplicate)
    data.act[:] = 0.8
    data.qpos[:] = sim.data.qpos
    data.qpos[7:10] = (0.1, -0.2, 0.3)
    mujoco.mj_kinematics(duplicate, data)
    kernel(duplicate._address, data._address)  # type: ignore[operator]
    sim.data.act[:] = 0.8
    sim.data.qpos[7:10] = (0.1, -0.2, 0.3)
    mujoco.mj_kinematics(sim.model, sim.data)
    assert np.array_equal(data.xfrc_applied, _wrench(sim, python))


def test_rollout_threads_fly_the_native_aerodynamics(pogo: VehicleParams) -> None:
    """mujoco.rollout on two threads with the compiled callback installed: every trajectory
    equals stepping the same model alone with the callback, bit for bit, and differs from the
    one without aerodynamics (the Python adapters, filtering on their own MjData, would apply
    none there)."""
    from mujoco import rollout

    from tailsitter.plant.mjcb import NativeCallback, installed

    sim = Simulator(pogo, initial=HOVERING, backend="native")
    m, d = sim.model, sim.data
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    start = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, start, spec)
    controls = np.array([[0.75, a, -a, 0.1] for a in (0.0, 0.1, -0.2, 0.3)])[:, None, :]  # 4 x 1 x nu
    nstep = 300
    kernel = NativeCallback(native.hover_kernel(native.struct_offsets(m, d)).ctypes)
    with installed(kernel):
        states, _ = rollout.rollout(m, [mujoco.MjData(m), mujoco.MjData(m)], start, controls, nstep=nstep)
    bare, _ = rollout.rollout(m, mujoco.MjData(m), start, controls, nstep=nstep)
    for i in range(len(controls)):
        alone = mujoco.MjData(m)
        mujoco.mj_setState(m, alone, start, spec)
        alone.ctrl[:] = controls[i, 0]
        with installed(kernel):
            mujoco.mj_step(m, alone, nstep)
        final = np.empty_like(start)
        mujoco.mj_getState(m, alone, final, spec)
        assert np.array_equal(states[i, -1], final)
        assert not np.array_equal(bare[i, -1], final)


def test_the_offsets_name_the_fields_themselves(pogo: VehicleParams) -> None:
    """Found on one simulator, the offsets read each field's own address out of another
    vehicle's fresh model and data (an empty array's slot would hold a neighbour's)."""
    import ctypes

    first = Simulator(pogo)
    offsets = native.struct_offsets(first.model, first.data)
    other = Simulator(with_overrides(pogo, {"mass.mass_kg": 0.5}, "--set"))
    m, d = other.model, mujoco.MjData(other.model)

    def stored(address: int, offset: int) -> int:
        return int.from_bytes(ctypes.string_at(address + offset, 8), "little")

    assert stored(m._address, offsets.numeric_adr) == m.numeric_adr.ctypes.data
    assert stored(m._address, offsets.numeric_data) == m.numeric_data.ctypes.data
    assert stored(m._address, offsets.actuator_gainprm) == m.actuator_gainprm.ctypes.data
    for name in ("qpos", "act", "xmat", "xfrc_applied"):
        assert stored(d._address, getattr(offsets, name)) == getattr(d, name).ctypes.data, name
    assert int.from_bytes(ctypes.string_at(m._address + offsets.nnumeric, 4), "little") == m.nnumeric

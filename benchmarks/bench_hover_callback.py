"""Cost of the hover aerodynamics callback, as a ratio against bare MuJoCo stepping.

The callback both ways: the Python specification and the compiled kernel
(``simulation.backend``, :mod:`tailsitter.plant.native`).

Both runs fly the same 45 s trimmed hover at 1 kHz (thrust = weight, ailerons against the
propeller torque). The bare run has no callback: a constant applied moment stands in for
the trim ailerons, so that it hovers too. Each figure is the best of ``--repeats`` runs.

    python benchmarks/bench_hover_callback.py
"""

from __future__ import annotations

import argparse
import contextlib
import math
import time

import mujoco
import numpy as np

from tailsitter import load_vehicle
from tailsitter.aero.hover import hover_wrench
from tailsitter.params import VehicleParams
from tailsitter.plant.mjcb import installed
from tailsitter.plant.simulator import Simulator
from tailsitter.state import Command, InitialState

STEPS = 45_000  # 45 s at 1 kHz


def hover_trim(p: VehicleParams) -> tuple[Command, InitialState, float]:
    throttle = math.sqrt(p.weight_n / p.max_thrust_n)
    omega = throttle * p.propeller.max_speed_rad_s
    _, base = hover_wrench(p, omega, 0.0, 0.0, 0.0)
    _, per_rad = hover_wrench(p, omega, 1.0, 0.0, 0.0)
    delta_a = -base[0] / (per_rad[0] - base[0])
    surfaces = (-delta_a, delta_a, 0.0)
    initial = InitialState(
        position_ned_m=(0.0, 0.0, -50.0), on_ground=False, throttle=throttle, surfaces_rad=surfaces
    )
    return Command(throttle, *surfaces), initial, -float(base[0])


def mj_step_seconds(sim: Simulator, with_callback: bool, restore_every: int = STEPS) -> float:
    """Seconds per physics step over ``STEPS`` steps, one mj_step call per step from Python.

    Every ``restore_every`` steps the state goes back to where it started (untimed), for a
    vehicle that would drift off its trim uncontrolled; by default, one uninterrupted run.
    """
    m, d = sim.model, sim.data
    qpos, qvel, act = d.qpos.copy(), d.qvel.copy(), d.act.copy()
    callback = sim._installed  # the backend's: Python adapter or compiled kernel
    if with_callback:
        assert callback is not None
    elapsed = 0.0
    with installed(callback) if with_callback and callback is not None else contextlib.nullcontext():
        for _ in range(STEPS // restore_every):
            d.qpos[:], d.qvel[:], d.act[:] = qpos, qvel, act
            start = time.perf_counter()
            for _ in range(restore_every):
                mujoco.mj_step(m, d)
            elapsed += time.perf_counter() - start
    return elapsed / (STEPS // restore_every * restore_every)


def _per_step_simulator(sim: Simulator, command: Command, substeps: int) -> float:
    """Seconds per physics step through Simulator.step at a 1 kHz / substeps control rate."""
    start = time.perf_counter()
    for _ in range(STEPS // substeps):
        sim.step(command, substeps)
    return (time.perf_counter() - start) / STEPS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    params = load_vehicle("pogo")
    command, initial, prop_torque = hover_trim(params)

    def fresh(aero: str, backend: str = "native") -> Simulator:
        sim = Simulator(params, aero=aero, initial=initial, backend=backend)  # type: ignore[arg-type]
        sim.step(command, 1)  # ctrl set, first forward done
        if aero == "none":
            rot = sim.data.xmat[sim.handles.airframe_body].reshape(3, 3)
            sim.data.xfrc_applied[sim.handles.airframe_body, 3:] = rot @ np.array([prop_torque, 0, 0])
        return sim

    bare = min(mj_step_seconds(fresh("none"), False) for _ in range(args.repeats))
    python = min(mj_step_seconds(fresh("hover", "python"), True) for _ in range(args.repeats))
    compiled = min(mj_step_seconds(fresh("hover", "native"), True) for _ in range(args.repeats))
    bare_sim = min(_per_step_simulator(fresh("none"), command, 10) for _ in range(args.repeats))
    python_sim = min(_per_step_simulator(fresh("hover", "python"), command, 10) for _ in range(args.repeats))
    native_sim = min(_per_step_simulator(fresh("hover", "native"), command, 10) for _ in range(args.repeats))
    print(f"45 s hover at 1 kHz, mujoco {mujoco.__version__}, best of {args.repeats}")
    rows = (
        ("bare mj_step (no callback)", bare),
        ("mj_step + hover callback, Python", python),
        ("mj_step + hover callback, native", compiled),
        ("Simulator.step, 100 Hz, no aero", bare_sim),
        ("Simulator.step, 100 Hz, hover, Python", python_sim),
        ("Simulator.step, 100 Hz, hover, native", native_sim),
    )
    for label, seconds in rows:
        print(f"  {label:38s} {seconds * 1e6:7.2f} us/step   {seconds / bare:5.2f} x bare")


if __name__ == "__main__":
    main()

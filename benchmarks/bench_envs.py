"""Environment steps per second at 100 Hz control, against bare MuJoCo stepping of the same model.

Bare: the Pogo model with no aerodynamics, no policy and no environment, 10 physics steps
(one control tick) per ``mujoco.mj_step`` call. Plant: :meth:`Simulator.step` of the task's
simulator (the aerodynamics callback, the state read back), one tick per call, restarted
every second. Environment:
``env.step`` of :func:`tailsitter.envs.load` (the action mapped, the plant, the safety
monitor, observation, reward and termination), a constant hover-throttle action, an episode
that ends (out of the arena, a crash) reset inside the timing. All from one run, as ticks
(environment steps) per second and as a fraction of bare, the best of a few repeats.

    python benchmarks/bench_envs.py --steps 5000 --action surfaces
"""

from __future__ import annotations

import argparse
import math
import time

import mujoco
import numpy as np

from tailsitter import envs, load_vehicle
from tailsitter.plant.simulator import Simulator
from tailsitter.state import Command, InitialState

SUBSTEPS = 10  # 100 Hz control over 1 ms physics steps


def bare_ticks_per_s(ticks: int) -> float:
    """Control ticks per second of the bare Pogo model at hover thrust (no callback, so no
    torques: it climbs or sinks slowly), restarted every second outside the timing."""
    params = load_vehicle("pogo")
    throttle = math.sqrt(params.weight_n / params.max_thrust_n)
    start_state = InitialState(position_ned_m=(0.0, 0.0, -50.0), on_ground=False, throttle=throttle)
    sim = Simulator(params, aero="none", initial=start_state)
    wall = 0.0
    for first in range(0, ticks, 100):
        sim.reset(start_state)
        start = time.perf_counter()
        for _ in range(min(100, ticks - first)):
            mujoco.mj_step(sim.model, sim.data, SUBSTEPS)
        wall += time.perf_counter() - start
    return ticks / wall


def plant_ticks_per_s(env: envs.PogoEnvironment, ticks: int) -> float:
    """Ticks per second of the environment's own simulator on a fixed hover-throttle command,
    restarted every second outside the timing (untrimmed, the propeller torque spins it up)."""
    sim = env.physics.simulator
    throttle = math.sqrt(sim.params.weight_n / sim.params.max_thrust_n)
    start_state = InitialState(position_ned_m=(0.0, 0.0, -50.0), on_ground=False, throttle=throttle)
    command = Command(throttle)
    wall = 0.0
    for first in range(0, ticks, 100):
        sim.reset(start_state)
        start = time.perf_counter()
        for _ in range(min(100, ticks - first)):
            sim.step(command, SUBSTEPS)
        wall += time.perf_counter() - start
    return ticks / wall


def env_steps_per_s(env: envs.PogoEnvironment, steps: int) -> tuple[float, int]:
    """(steps per second, episodes begun) of ``env`` on the hover-throttle action."""
    plant = env.task.plant
    action = np.array([2.0 * math.sqrt(plant.weight_n / plant.max_thrust_n) - 1.0, 0.0, 0.0, 0.0])
    env.reset()
    episodes = 1
    start = time.perf_counter()
    for _ in range(steps):
        if env.step(action).last():
            env.reset()
            episodes += 1
    return steps / (time.perf_counter() - start), episodes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000, help="environment steps per configuration")
    parser.add_argument("--action", default="surfaces", choices=envs.ACTION_MODES)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--vector", type=int, default=4, help="copies in Gymnasium's vector envs (0: skip)")
    args = parser.parse_args()
    configs = [
        ("hover", "hover"),
        ("hover", "full"),
        ("attitude_recovery", "hover"),
        ("transition", "full"),
    ]
    built = {(task, aero): envs.load(task, seed=0, aero=aero, action=args.action) for task, aero in configs}
    for env in built.values():  # compile the native kernels before timing
        env_steps_per_s(env, 10)
    print(f"mujoco {mujoco.__version__}, {args.steps} steps per row, action={args.action!r}, 100 Hz control")
    print(f"  best of {args.repeats}, each row's bare measured beside it (the machine may be shared)")
    for (task, aero), env in built.items():
        bare = plant = rate = 0.0
        for _ in range(args.repeats):
            bare = max(bare, bare_ticks_per_s(args.steps))
            plant = max(plant, plant_ticks_per_s(env, args.steps))
            rate = max(rate, env_steps_per_s(env, args.steps)[0])
        label = f"{task} ({aero})"
        print(
            f"  {label:26s} bare {bare:6.0f} ticks/s   plant {plant:6.0f} ({plant / bare:5.3f} of bare)   "
            f"env {rate:6.0f} steps/s ({rate / bare:5.3f} of bare, {rate / 100.0:4.0f}x real time)"
        )
    if args.vector:
        vector_rows(args.vector, args.steps, args.repeats)


def vector_rows(copies: int, steps: int, repeats: int) -> None:
    """``hover`` (hover model) through Gymnasium's own vector environments, ``copies`` at a
    time: in this process one after the other (``sync``) and one per subprocess (``async``,
    its pipes against the 2 cores)."""
    import gymnasium

    import tailsitter.envs.gym  # noqa: F401  # registers the ids

    hover = 0.5  # normalised throttle 0.5 is 0.75, about the hover thrust
    for mode in ("sync", "async"):
        env = gymnasium.make_vec("tailsitter/Hover-v0", num_envs=copies, vectorization_mode=mode)
        env.reset(seed=0)
        action = np.zeros((copies, 4))
        action[:, 0] = hover
        best, bare = 0.0, 0.0
        for _ in range(repeats):
            bare = max(bare, bare_ticks_per_s(steps))
            start = time.perf_counter()
            for _ in range(max(1, steps // copies)):
                env.step(action)
            best = max(best, copies * max(1, steps // copies) / (time.perf_counter() - start))
        env.close()
        print(
            f"  hover (hover), make_vec {mode:5s} x{copies}  bare {bare:6.0f} ticks/s   "
            f"env {best:6.0f} steps/s ({best / bare:5.3f} of bare)"
        )


if __name__ == "__main__":
    main()

"""Batch throughput: ``run_batch`` of ``fig4_hover`` flights against bare batched stepping.

Bare: the same number of Pogo models with no aerodynamics and no policy, stepped in the
same pattern (10 physics steps per control tick, the copies shared out among the threads of
one pool each tick). Batch: :func:`tailsitter.batch.run_batch` (compiled aerodynamics, one Python policy
per copy per tick). Both as physics steps per second, and their ratio, from one run.

    python benchmarks/bench_batch.py --copies 16 --threads 2
"""

from __future__ import annotations

import argparse
import concurrent.futures
import time

import mujoco

from tailsitter import load_vehicle
from tailsitter.batch import run_batch
from tailsitter.plant.simulator import Simulator
from tailsitter.runner import run
from tailsitter.scenario import load_scenario
from tailsitter.state import InitialState


def bare_steps_per_s(copies: int, threads: int, seconds: float, substeps: int = 10) -> float:
    """Physics steps per second of ``copies`` bare Pogo models (hovering start, no callback)
    stepped ``substeps`` at a time, all copies per round, on ``threads`` threads."""
    params = load_vehicle("pogo")
    sims = [
        Simulator(
            params, aero="none", initial=InitialState(position_ned_m=(0.0, 0.0, -50.0), on_ground=False)
        )
        for _ in range(copies)
    ]
    rounds = round(seconds / (substeps * sims[0].timestep_s))
    shares = [sims[i::threads] for i in range(threads)]

    def step(share: list[Simulator]) -> None:
        for s in share:
            mujoco.mj_step(s.model, s.data, substeps)

    with concurrent.futures.ThreadPoolExecutor(max_workers=threads) as pool:
        start = time.perf_counter()
        for _ in range(rounds):
            list(pool.map(step, shares))
        wall = time.perf_counter() - start
    return copies * rounds * substeps / wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=16)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per copy")
    args = parser.parse_args()
    scenario = load_scenario("fig4_hover", [f"simulation.duration_s={args.seconds}"])
    bare = bare_steps_per_s(args.copies, args.threads, args.seconds)
    batch = run_batch(scenario, args.copies, threads=args.threads)
    start = time.perf_counter()
    single = run(scenario, None)
    single_rate = single.summary["physics_steps"] / (time.perf_counter() - start)
    print(
        f"mujoco {mujoco.__version__}, {args.copies} copies of fig4_hover ({args.seconds:g} s), "
        f"{args.threads} threads"
    )
    print(f"  bare batched stepping      {bare / 1e6:7.3f} Msteps/s")
    print(
        f"  run_batch                  {batch.steps_per_s / 1e6:7.3f} Msteps/s   "
        f"{batch.steps_per_s / bare:6.3f} of bare"
    )
    print(
        f"  one run() (outputs off)    {single_rate / 1e6:7.3f} Msteps/s   {single_rate / bare:6.3f} of bare"
    )


if __name__ == "__main__":
    main()
